//! Shared test support: one validated Vulkan renderer per test process (lavapipe
//! compiles each pipeline through LLVM once, so sharing keeps the suite fast),
//! handed out one test at a time so every validation message is attributed to
//! the test that caused it.

#![allow(dead_code)]

pub mod gltf_builder;

use std::sync::{Mutex, MutexGuard, OnceLock};
use vkwave::render::Renderer;
use vkwave::vk::instance::InstanceOptions;

static GPU: OnceLock<Mutex<Renderer>> = OnceLock::new();

fn renderer() -> &'static Mutex<Renderer> {
    GPU.get_or_init(|| {
        let options = InstanceOptions {
            validation: true,
            echo_messages: false,
        };
        match vkwave::render::open(None, options) {
            Ok(mut r) => {
                // A shader stuck in a loop fails its test, naming the pass.
                r.set_timeout(std::time::Duration::from_secs(120));
                Mutex::new(r)
            }
            Err(e) => panic!(
                "GPU tests need a Vulkan device and the validation layers: {e}\n\
                 (hint: {})",
                vkwave::error::INSTALL_HINT
            ),
        }
    })
}

/// The shared renderer, locked for one test.
pub struct Gpu {
    guard: MutexGuard<'static, Renderer>,
}

impl std::ops::Deref for Gpu {
    type Target = Renderer;
    fn deref(&self) -> &Renderer {
        &self.guard
    }
}

impl std::ops::DerefMut for Gpu {
    fn deref_mut(&mut self) -> &mut Renderer {
        &mut self.guard
    }
}

/// Runs `f` with the shared renderer, then fails if the validation layers
/// reported anything while it ran.
pub fn with_gpu<T>(f: impl FnOnce(&mut Gpu) -> T) -> T {
    let m = renderer();
    let guard = m.lock().unwrap_or_else(|e| e.into_inner());
    let mut gpu = Gpu { guard };
    // Drop what an earlier, panicked test may have left.
    let stale = gpu.device.instance.sink().take();
    drop(stale);
    let out = f(&mut gpu);
    let messages = gpu.device.instance.sink().take();
    if !messages.is_empty() {
        let text: Vec<String> = messages.iter().map(|m| m.to_string()).collect();
        panic!(
            "{} validation message(s):\n{}",
            messages.len(),
            text.join("\n")
        );
    }
    out
}

/// A small deterministic random source for test inputs.
pub fn rng(seed: u64) -> rand::rngs::StdRng {
    use rand::SeedableRng;
    rand::rngs::StdRng::seed_from_u64(seed)
}

/// A point with each coordinate uniform in [-half, half).
pub fn random_vec3(r: &mut rand::rngs::StdRng, half: f32) -> glam::Vec3 {
    use rand::Rng;
    let x = r.random_range(-half..half);
    let y = r.random_range(-half..half);
    let z = r.random_range(-half..half);
    glam::Vec3::new(x, y, z)
}

/// A random soup of triangles and spheres (one grey material), every centre
/// in the cube of half side `half`: `tris` triangles whose corners lie
/// within a half-size drawn from `tri_size` of their centre, and `spheres`
/// spheres with radii from `radius`.
pub fn soup(
    seed: u64,
    tris: usize,
    spheres: usize,
    half: f32,
    tri_size: std::ops::Range<f32>,
    radius: std::ops::Range<f32>,
) -> vkwave::scene::Scene {
    use rand::Rng;
    use vkwave::scene::{Material, Scene, Sphere, Triangle};
    let mut r = rng(seed);
    let mut scene = Scene {
        name: "soup".into(),
        materials: vec![Material::diffuse("grey", glam::Vec3::splat(0.5))],
        ..Default::default()
    };
    for _ in 0..tris {
        let c = random_vec3(&mut r, half);
        let s = r.random_range(tri_size.clone());
        let p = [0, 1, 2].map(|_| c + random_vec3(&mut r, s));
        scene.triangles.push(Triangle::flat(p, 0));
    }
    for _ in 0..spheres {
        scene.spheres.push(Sphere {
            center: random_vec3(&mut r, half),
            radius: r.random_range(radius.clone()),
            material: 0,
        });
    }
    scene
}

/// `n` random rays (origin, direction; not unit), origins in the cube of
/// half side `half`: aimed at a point of the cube of half side `aim` when
/// given, in a direction uniform over the cube's otherwise.
pub fn random_rays(
    seed: u64,
    n: usize,
    half: f32,
    aim: Option<f32>,
) -> Vec<(glam::Vec3, glam::Vec3)> {
    let mut r = rng(seed);
    (0..n)
        .map(|_| {
            let o = random_vec3(&mut r, half);
            let d = match aim {
                Some(a) => random_vec3(&mut r, a) - o,
                None => random_vec3(&mut r, 1.0),
            };
            (
                o,
                if d.length_squared() < 1e-6 {
                    glam::Vec3::X
                } else {
                    d
                },
            )
        })
        .collect()
}

/// Whether `a` is within `tol` of `b`, relative to 1 + |b|.
pub fn close(a: f32, b: f32, tol: f32) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

/// Whether every component of `a` is within `tol` of `b`'s.
pub fn close3(a: glam::Vec3, b: glam::Vec3, tol: f32) -> bool {
    (a - b).abs().max_element() <= tol
}

/// The unbounded ray from `origin` towards `target` (unit direction).
pub fn ray_towards(origin: glam::Vec3, target: glam::Vec3) -> vkwave::gpu_types::GpuRay {
    vkwave::gpu_types::GpuRay {
        origin: origin.to_array(),
        tmin: 0.0,
        dir: (target - origin).normalize().to_array(),
        tmax: 1e30,
    }
}

/// Uploads `scene` and renders it with `opts` on the shared renderer.
pub fn render(
    scene: &vkwave::scene::Scene,
    opts: &vkwave::render::RenderOptions,
) -> vkwave::render::RenderReport {
    with_gpu(|gpu| {
        let gs = gpu.upload(scene).unwrap();
        gpu.render(&gs, opts, &mut |_| {}).unwrap()
    })
}

/// An instanced scene for the two-level BVH's tests: world triangles (a
/// floor), spheres and a box shape, and three meshes (a random soup, a
/// smooth-shaded tube, a single triangle) placed 48 times under random
/// rotations, non-uniform scales (some mirroring) and translations over
/// [-6, 6]^3. A grey world; mesh triangles use a second material.
pub fn instanced_scene(seed: u64) -> vkwave::scene::Scene {
    use glam::{Mat4, Quat, Vec3};
    use rand::Rng;
    use vkwave::scene::{
        Instance, Instancing, Material, Scene, Shape, ShapeKind, Sphere, Triangle,
    };
    let mut r = rng(seed);
    let mut s = Scene {
        name: "instanced".into(),
        materials: vec![
            Material::diffuse("grey", Vec3::splat(0.5)),
            Material::diffuse("orange", Vec3::new(0.8, 0.4, 0.1)),
        ],
        ..Default::default()
    };
    let floor = [
        Vec3::new(-9.0, -6.5, -9.0),
        Vec3::new(9.0, -6.5, -9.0),
        Vec3::new(9.0, -6.5, 9.0),
        Vec3::new(-9.0, -6.5, 9.0),
    ];
    s.triangles
        .push(Triangle::flat([floor[0], floor[2], floor[1]], 0));
    s.triangles
        .push(Triangle::flat([floor[0], floor[3], floor[2]], 0));
    for _ in 0..6 {
        s.spheres.push(Sphere {
            center: random_vec3(&mut r, 6.0),
            radius: r.random_range(0.2..0.8),
            material: 0,
        });
    }
    s.shapes.push(Shape {
        name: "box".into(),
        kind: ShapeKind::Box,
        object_to_world: Mat4::from_translation(Vec3::new(2.0, -5.0, 1.0))
            * Mat4::from_scale(Vec3::new(1.0, 0.5, 2.0)),
        material: 0,
    });
    let mut meshes = Vec::new();
    // Mesh 0: a soup of 200 triangles in [-1, 1]^3.
    let start = s.triangles.len();
    for _ in 0..200 {
        let c = random_vec3(&mut r, 0.8);
        let p = [0, 1, 2].map(|_| c + random_vec3(&mut r, 0.25));
        s.triangles.push(Triangle::flat(p, 1));
    }
    meshes.push(start..s.triangles.len());
    // Mesh 1: a smooth tube, radius 0.5, y in [-1, 1].
    let start = s.triangles.len();
    let (around, along) = (24, 6);
    let at = |i: usize, j: usize| {
        let a = std::f32::consts::TAU * i as f32 / around as f32;
        (
            Vec3::new(
                0.5 * a.cos(),
                -1.0 + 2.0 * j as f32 / along as f32,
                0.5 * a.sin(),
            ),
            Vec3::new(a.cos(), 0.0, a.sin()),
        )
    };
    for j in 0..along {
        for i in 0..around {
            let q = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)];
            for tri in [[0, 2, 1], [0, 3, 2]] {
                let mut t = Triangle::flat(tri.map(|k| q[k].0), 1);
                t.n = tri.map(|k| q[k].1);
                s.triangles.push(t);
            }
        }
    }
    meshes.push(start..s.triangles.len());
    // Mesh 2: one triangle.
    let start = s.triangles.len();
    s.triangles.push(Triangle::flat(
        [
            Vec3::new(-1.0, 0.0, -1.0),
            Vec3::new(1.0, 0.0, -1.0),
            Vec3::new(0.0, 0.0, 1.0),
        ],
        1,
    ));
    meshes.push(start..s.triangles.len());
    let mut instances = Vec::new();
    for k in 0..48u32 {
        let axis = random_vec3(&mut r, 1.0).normalize_or(Vec3::Y);
        let rot = Quat::from_axis_angle(axis, r.random_range(0.0..std::f32::consts::TAU));
        let mut scale = Vec3::new(
            r.random_range(0.3..1.6),
            r.random_range(0.3..1.6),
            r.random_range(0.3..1.6),
        );
        if k % 3 == 0 {
            scale.x = -scale.x;
        }
        instances.push(Instance {
            mesh: k % 3,
            object_to_world: Mat4::from_translation(random_vec3(&mut r, 6.0))
                * Mat4::from_quat(rot)
                * Mat4::from_scale(scale),
        });
    }
    s.instancing = Instancing { meshes, instances };
    s
}

/// `opts` rendered by the megakernel, then by the wavefront, on the scene
/// `gs` (inside [`with_gpu`]): what the architecture-agreement tests compare.
pub fn render_both_archs(
    gpu: &mut Gpu,
    gs: &vkwave::render::GpuScene,
    opts: &vkwave::render::RenderOptions,
) -> (vkwave::render::RenderReport, vkwave::render::RenderReport) {
    use vkwave::render::{render_pipelines, Arch, RenderOptions};
    let with = |arch| RenderOptions {
        arch,
        ..opts.clone()
    };
    // Both architectures' pipelines in one list: compiled side by side.
    let mut list = render_pipelines(&with(Arch::Megakernel), gs);
    list.extend(render_pipelines(&with(Arch::Wavefront), gs));
    gpu.prepare(&list).unwrap();
    let mut run = |arch| gpu.render(gs, &with(arch), &mut |_| {}).unwrap();
    (run(Arch::Megakernel), run(Arch::Wavefront))
}

/// A unit sphere of material `m` at the origin in a uniform white
/// environment (radiance 1), seen from z = 3 with a 45-degree square
/// camera: the furnace tests' scene.
pub fn sphere_in_furnace(m: vkwave::scene::Material) -> vkwave::scene::Scene {
    use glam::Vec3;
    vkwave::scene::Scene {
        name: format!("furnace: {}", m.name),
        camera: Some(vkwave::scene::Camera {
            eye: Vec3::new(0.0, 0.0, 3.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            yfov: 45f32.to_radians(),
            aspect: Some(1.0),
            ortho: None,
        }),
        spheres: vec![vkwave::scene::Sphere {
            center: Vec3::ZERO,
            radius: 1.0,
            material: 0,
        }],
        materials: vec![m],
        background: Vec3::ONE,
        ..Default::default()
    }
}

/// The largest difference of any channel of any pixel between two renders
/// (the architecture-agreement tests' measure).
pub fn max_pixel_difference(
    a: &vkwave::render::RenderReport,
    b: &vkwave::render::RenderReport,
) -> f32 {
    (a.film.pixels.iter().zip(&b.film.pixels))
        .map(|(a, b)| (0..3).map(|i| (a[i] - b[i]).abs()).fold(0.0f32, f32::max))
        .fold(0.0f32, f32::max)
}

/// Runs the vkwave binary with `args` (on the default device: VKWAVE_DEVICE
/// is cleared).
pub fn vkwave(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_vkwave"))
        .args(args)
        .env_remove("VKWAVE_DEVICE")
        .output()
        .expect("run vkwave")
}

/// What a run of vkwave wrote to stderr.
pub fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// [`vkwave`], failing the test with the arguments and stderr unless it
/// succeeds.
pub fn vkwave_ok(args: &[&str]) -> std::process::Output {
    let o = vkwave(args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// A `vkwave` command line, built up option by option:
/// `Cli::render("cornell", &out).opt("--spp", 4).arg("--aov").ok()`.
pub struct Cli(Vec<String>);

impl Cli {
    /// `vkwave WORDS...`.
    pub fn new(words: &[&str]) -> Cli {
        Cli(words.iter().map(|w| w.to_string()).collect())
    }

    /// `vkwave render SCENE -o OUT`.
    pub fn render(scene: &str, out: &std::path::Path) -> Cli {
        Cli::new(&["render", scene, "-o"]).arg(out.display())
    }

    /// One more word.
    pub fn arg(mut self, word: impl std::fmt::Display) -> Cli {
        self.0.push(word.to_string());
        self
    }

    /// `NAME VALUE`.
    pub fn opt(self, name: &str, value: impl std::fmt::Display) -> Cli {
        self.arg(name).arg(value)
    }

    /// `--path` tracer at `width` pixels wide, `spp` samples, under the
    /// validation layers: the options most render tests share.
    pub fn path(self, width: u32, spp: u32) -> Cli {
        self.opt("--integrator", "path")
            .opt("--width", width)
            .opt("--spp", spp)
            .arg("--validate")
    }

    /// Runs it.
    pub fn run(&self) -> std::process::Output {
        let words: Vec<&str> = self.0.iter().map(String::as_str).collect();
        vkwave(&words)
    }

    /// Runs it with the environment variable `key` set to `value`, and
    /// fails the test unless it succeeds.
    pub fn ok_with_env(&self, key: &str, value: &str) -> std::process::Output {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_vkwave"))
            .args(&self.0)
            .env_remove("VKWAVE_DEVICE")
            .env(key, value)
            .output()
            .expect("run vkwave");
        assert!(o.status.success(), "{:?}: {}", self.0, stderr(&o));
        o
    }

    /// Runs it and fails the test, with what vkwave said, unless it succeeds.
    pub fn ok(&self) -> std::process::Output {
        let words: Vec<&str> = self.0.iter().map(String::as_str).collect();
        vkwave_ok(&words)
    }
}

/// Renders `model` to `out` under validation with `args`; the image and
/// what vkwave said.
pub fn render_file(
    model: &std::path::Path,
    out: &std::path::Path,
    args: &[&str],
) -> (image::Rgb32FImage, String) {
    let mut all = vec![
        "render",
        model.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--validate",
    ];
    all.extend_from_slice(args);
    let o = vkwave(&all);
    assert!(o.status.success(), "{}", stderr(&o));
    (image::open(out).unwrap().to_rgb32f(), stderr(&o))
}

/// Runs vkwave with `args` and checks it fails cleanly: an error naming
/// `needle`, no panic, no `out` and no temporary file left beside it.
pub fn assert_fails_cleanly(args: &[&str], out: &std::path::Path, needle: &str) {
    let o = vkwave(args);
    assert!(!o.status.success(), "must fail: {args:?}");
    let e = stderr(&o);
    assert!(
        e.contains("error:") && e.contains(needle),
        "message should name '{needle}': {e}"
    );
    assert!(!e.contains("panicked"), "no panics: {e}");
    assert!(!out.exists(), "no output file on failure");
    let leftovers: Vec<_> = std::fs::read_dir(out.parent().unwrap()).unwrap().collect();
    assert!(leftovers.iter().all(|f| {
        let name = f.as_ref().unwrap().file_name();
        !name.to_string_lossy().contains(".tmp")
    }));
}
