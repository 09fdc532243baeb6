//! The fog (a homogeneous medium filling the scene) against answers known
//! in closed form, in both architectures: a furnace (a box that emits 1
//! inward, filled with a medium that scatters all it extinguishes: every
//! ray sees 1, whatever the phase function and the extinction), Beer-Lambert
//! attenuation through a pure absorber, and the errors of what the fog
//! cannot do.

mod common;

use common::{render_both_archs, with_gpu};
use glam::Vec3;
use vkwave::render::{Arch, Integrator, RenderOptions};
use vkwave::scene::grid::DensityGrid;
use vkwave::scene::{Camera, Fog, Material, Scene, Triangle};

/// A square of side 2 at distance 1 from the origin, facing it, on the
/// side of axis `axis` given by `sign` (the triangles' normals point to
/// the origin).
fn wall(axis: usize, sign: f32, material: u32) -> [Triangle; 2] {
    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
    let corner = |a: f32, b: f32| {
        let mut p = [0.0f32; 3];
        p[axis] = sign;
        p[u] = a;
        p[v] = b;
        Vec3::from_array(p)
    };
    let (p00, p10, p11, p01) = (
        corner(-1.0, -1.0),
        corner(1.0, -1.0),
        corner(1.0, 1.0),
        corner(-1.0, 1.0),
    );
    let t = |a, b, c| Triangle::flat([a, b, c], material);
    // Counter-clockwise seen from the origin when sign < 0.
    if sign < 0.0 {
        [t(p00, p10, p11), t(p00, p11, p01)]
    } else {
        [t(p00, p11, p10), t(p00, p01, p11)]
    }
}

/// The furnace: a closed box [-1, 1]^3 of black walls that emit radiance 1
/// inward, the camera near its centre.
fn furnace(fog: Fog) -> Scene {
    let mut triangles = Vec::new();
    for axis in 0..3 {
        for sign in [-1.0, 1.0] {
            triangles.extend(wall(axis, sign, 0));
        }
    }
    let mut glow = Material::emissive("glow", Vec3::ZERO, Vec3::ONE);
    glow.double_sided = true;
    // No specular layer: black walls that reflect nothing.
    glow.specular = 0.0;
    Scene {
        name: "fog furnace".into(),
        camera: Some(Camera {
            eye: Vec3::new(0.1, -0.2, 0.05),
            target: Vec3::new(0.5, 0.3, -1.0),
            up: Vec3::Y,
            yfov: 70f32.to_radians(),
            aspect: Some(1.0),
            ortho: None,
        }),
        triangles,
        materials: vec![glow],
        fog: Some(fog),
        ..Default::default()
    }
}

fn path(size: u32, spp: u32, max_depth: u32) -> RenderOptions {
    RenderOptions {
        width: size,
        height: size,
        spp,
        seed: 3,
        integrator: Integrator::Path,
        max_depth,
        ..Default::default()
    }
}

fn mean_rgb(r: &vkwave::render::RenderReport) -> Vec3 {
    let (w, h) = (r.film.width, r.film.height);
    let mut sum = glam::DVec3::ZERO;
    for y in 0..h {
        for x in 0..w {
            sum += r.film.radiance(x, y).as_dvec3();
        }
    }
    (sum / (w * h) as f64).as_vec3()
}

/// With any g, extinction and colour of the fog, the furnace shows 1
/// everywhere: the distance sampling's weights, the phase function's
/// sampling and density, next-event estimation through the fog (the walls
/// are emitters it samples) and their MIS all have to be right. (The fogs
/// are thin enough that paths longer than the depth limit of 16 lose under
/// 0.3 %; at an extinction of 2, isotropic, they lose 1.3 %, and at depth 8
/// 16 %.) One channel of the last fog is clear: distances drawn by it
/// pass every ray.
#[test]
fn a_furnace_full_of_scattering_fog_shows_its_walls_radiance() {
    with_gpu(|gpu| {
        for (sigma_t, g) in [
            (Vec3::splat(1.5), 0.0),
            (Vec3::new(0.3, 0.9, 2.0), 0.6),
            (Vec3::new(0.8, 0.0, 0.4), -0.4),
        ] {
            let fog = Fog {
                sigma_t,
                albedo: Vec3::ONE,
                g,
                bounds: None,
                density: None,
            };
            furnace_shows_one(gpu, fog);
        }
    });
}

/// The furnace full of `fog` (which scatters all it extinguishes), in both
/// architectures at 128 spp, depth 16: the image mean within 1 % of 1 in
/// every channel, and no NaN sample.
fn furnace_shows_one(gpu: &mut common::Gpu, fog: Fog) {
    let what = format!(
        "sigma_t {}, g {}, grid {}",
        fog.sigma_t,
        fog.g,
        fog.density.is_some()
    );
    let gs = gpu.upload(&furnace(fog)).unwrap();
    let (mk, wf) = render_both_archs(gpu, &gs, &path(24, 128, 16));
    for (arch, r) in [("megakernel", &mk), ("wavefront", &wf)] {
        let m = mean_rgb(r);
        eprintln!("{arch}, {what}: mean {m}");
        assert!(
            (m - Vec3::ONE).abs().max_element() < 0.01,
            "{arch}, {what}: mean {m}, expected 1"
        );
        assert_eq!(r.nan_samples, 0, "{arch}: NaN samples");
    }
}

/// Phase functions at the edge of the allowed range (|g| = 0.9999, as
/// peaked as a phase function gets) stay finite: no sample is NaN or
/// infinite (the plain form of Henyey-Greenstein's denominator cancels to
/// zero at the peak in single precision), and the furnace still shows 1.
#[test]
fn nearly_singular_phase_functions_stay_finite() {
    with_gpu(|gpu| {
        for g in [0.9999, -0.9999] {
            let fog = Fog {
                sigma_t: Vec3::splat(1.0),
                albedo: Vec3::ONE,
                g,
                bounds: None,
                density: None,
            };
            let gs = gpu.upload(&furnace(fog)).unwrap();
            let (mk, wf) = render_both_archs(gpu, &gs, &path(16, 64, 16));
            for (arch, r) in [("megakernel", &mk), ("wavefront", &wf)] {
                assert_eq!(r.nan_samples, 0, "{arch}, g {g}: NaN or infinite samples");
                let m = mean_rgb(r);
                assert!(
                    (m - Vec3::ONE).abs().max_element() < 0.03,
                    "{arch}, g {g}: mean {m}, expected 1"
                );
            }
        }
    });
}

/// The pixel centres of a square `size` view with tan(half fov) `tan`, as
/// the image-plane offsets of their rays: (x, y) for a ray (x, y, -1) in
/// the camera's frame.
fn pixel_offsets(size: u32, tan: f64) -> impl Iterator<Item = (f64, f64)> {
    let at = move |i: u32| ((i as f64 + 0.5) / size as f64 * 2.0 - 1.0) * tan;
    (0..size).flat_map(move |y| (0..size).map(move |x| (at(x), at(y))))
}

/// Simpson's rule for f over [a, b] with n (even) intervals.
fn simpson(a: f64, b: f64, n: u32, f: impl Fn(f64) -> f64) -> f64 {
    let h = (b - a) / n as f64;
    let sum: f64 = (0..=n)
        .map(|k| {
            let w = if k == 0 || k == n {
                1.0
            } else if k % 2 == 1 {
                4.0
            } else {
                2.0
            };
            w * f(a + k as f64 * h)
        })
        .sum();
    sum * h / 3.0
}

/// A pure absorber (albedo 0) in front of a lamp at z = -4 facing +z, much
/// wider than the view, the eye at the origin looking down -z: each pixel
/// sees the lamp's radiance times exp(-sigma_t d), d the length of its ray
/// inside the fog (`thickness` along the axis, so thickness / cos), per
/// channel. Both architectures, the image mean against the mean over the
/// pixel centres, within 2 %.
fn check_beer_lambert(fog: Fog, thickness: f32, spp: u32) {
    let lamp = Material::emissive("lamp", Vec3::ZERO, Vec3::ONE);
    let (a, b, c, d) = (
        Vec3::new(-10.0, -10.0, -4.0),
        Vec3::new(10.0, -10.0, -4.0),
        Vec3::new(10.0, 10.0, -4.0),
        Vec3::new(-10.0, 10.0, -4.0),
    );
    let yfov = 40f32.to_radians();
    let scene = Scene {
        name: "lamp in absorbing fog".into(),
        camera: Some(Camera {
            eye: Vec3::ZERO,
            target: Vec3::new(0.0, 0.0, -1.0),
            up: Vec3::Y,
            yfov,
            aspect: Some(1.0),
            ortho: None,
        }),
        triangles: vec![Triangle::flat([a, b, c], 0), Triangle::flat([a, c, d], 0)],
        materials: vec![lamp],
        fog: Some(fog.clone()),
        ..Default::default()
    };
    let size = 16u32;
    let mut expected = Vec3::ZERO;
    for (px, py) in pixel_offsets(size, (yfov as f64 / 2.0).tan()) {
        let len = thickness * (1.0 + px * px + py * py).sqrt() as f32;
        expected += (-fog.sigma_t * len).exp();
    }
    expected /= (size * size) as f32;
    mean_is_near(
        &scene,
        path(size, spp, 4),
        expected,
        0.02,
        &format!("{fog:?}"),
    );
}

/// Renders `scene` with `opts` in both architectures and checks the image
/// mean is within `tol` (relative, per channel) of `expected`.
fn mean_is_near(scene: &Scene, opts: RenderOptions, expected: Vec3, tol: f32, what: &str) {
    with_gpu(|gpu| {
        let gs = gpu.upload(scene).unwrap();
        let (mk, wf) = render_both_archs(gpu, &gs, &opts);
        for (arch, r) in [("megakernel", &mk), ("wavefront", &wf)] {
            let m = mean_rgb(r);
            eprintln!("{arch}, {what}: mean {m}, expected {expected}");
            let rel = (m - expected).abs() / expected;
            assert!(
                rel.max_element() < tol,
                "{arch}, {what}: mean {m}, expected {expected}"
            );
        }
    });
}

#[test]
fn an_absorbing_fog_attenuates_by_beer_lambert() {
    let fog = Fog {
        sigma_t: Vec3::new(0.1, 0.25, 0.5),
        albedo: Vec3::ZERO,
        g: 0.0,
        bounds: None,
        density: None,
    };
    check_beer_lambert(fog, 4.0, 256);
}

/// The Cornell box in a forward-scattering haze: the two architectures
/// trace the same paths with the same numbers.
#[test]
fn both_architectures_render_the_same_fog() {
    let mut scene = vkwave::scene::builtin::cornell();
    scene.fog = Some(Fog {
        sigma_t: Vec3::new(0.0015, 0.002, 0.0025),
        albedo: Vec3::splat(0.9),
        g: 0.4,
        bounds: None,
        density: None,
    });
    with_gpu(|gpu| {
        let gs = gpu.upload(&scene).unwrap();
        let (mk, wf) = render_both_archs(gpu, &gs, &path(32, 8, 8));
        let (a, b) = (mean_rgb(&mk), mean_rgb(&wf));
        assert!(a.min_element() > 0.0, "a lit image: {a}");
        assert!(
            ((a - b).abs() / a).max_element() < 1e-3,
            "megakernel {a}, wavefront {b}"
        );
        let no_fog = vkwave::scene::builtin::cornell();
        let plain = gpu.upload(&no_fog).unwrap();
        let clear = gpu.render(&plain, &path(32, 8, 8), &mut |_| {}).unwrap();
        // The haze veils the room: pixel by pixel the image differs from
        // the clear one far beyond 8 spp of noise.
        let (mut diff, mut sum) = (0.0f64, 0.0f64);
        for y in 0..32 {
            for x in 0..32 {
                let (f, c) = (mk.film.radiance(x, y), clear.film.radiance(x, y));
                diff += (f - c).length_squared() as f64;
                sum += c.length() as f64;
            }
        }
        let rel = (diff / 1024.0).sqrt() / (sum / 1024.0);
        assert!(
            rel > 0.3,
            "the haze changes the image: relative RMS difference {rel}"
        );
    });
}

#[test]
fn fog_needs_the_path_tracer_and_sane_parameters() {
    let fog = Fog {
        sigma_t: Vec3::splat(0.002),
        albedo: Vec3::ONE,
        g: 0.0,
        bounds: None,
        density: None,
    };
    with_gpu(|gpu| {
        let mut scene = vkwave::scene::builtin::cornell();
        scene.fog = Some(fog.clone());
        let gs = gpu.upload(&scene).unwrap();
        let whitted = RenderOptions {
            integrator: Integrator::Whitted,
            arch: Arch::Megakernel,
            ..path(8, 1, 4)
        };
        let e = gpu.render(&gs, &whitted, &mut |_| {}).unwrap_err();
        assert!(e.to_string().contains("path tracer only"), "{e}");
        let up = RenderOptions {
            upscale: Some(2),
            ..path(8, 1, 4)
        };
        let e = gpu.render(&gs, &up, &mut |_| {}).unwrap_err();
        assert!(e.to_string().contains("--upscale"), "{e}");
        for (bad, needle) in [
            (
                Fog {
                    g: 1.0,
                    ..fog.clone()
                },
                "g 1",
            ),
            (
                Fog {
                    albedo: Vec3::splat(1.5),
                    ..fog.clone()
                },
                "albedo",
            ),
            (
                Fog {
                    sigma_t: Vec3::new(f32::NAN, 0.0, 0.0),
                    ..fog.clone()
                },
                "sigma_t",
            ),
            (
                Fog {
                    sigma_t: Vec3::ZERO,
                    ..fog.clone()
                },
                "sigma_t",
            ),
        ] {
            let opts = RenderOptions {
                fog: Some(bad.clone()),
                ..path(8, 1, 4)
            };
            let e = gpu.render(&gs, &opts, &mut |_| {}).unwrap_err();
            assert!(e.to_string().contains(needle), "{bad:?}: {e}");
            scene.fog = Some(bad.clone());
            let e = gpu.upload(&scene).err().expect("refused at upload");
            assert!(e.to_string().contains(needle), "{bad:?}: {e}");
        }
    });
}

/// The command line: `--fog` makes the path tracer the default and renders
/// a haze; a scene file's [fog] does the same; what the fog cannot do is
/// an error naming it, with no output file.
#[test]
fn the_command_line_renders_fog_and_refuses_what_it_cannot_do() {
    use common::{assert_fails_cleanly, Cli};
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fog.exr");
    let o = Cli::render("cornell", &out)
        .opt("--fog", "0.0015,0.002,0.0025")
        .opt("--fog-albedo", "0.9")
        .opt("--fog-g", "0.4")
        .opt("--width", 16)
        .opt("--spp", 2)
        .arg("--validate")
        .ok();
    let said = common::stderr(&o);
    assert!(said.contains("path"), "the path tracer by default: {said}");
    assert!(out.exists());
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/scenes/fog.toml");
    let beam = dir.path().join("beam.exr");
    let o = Cli::render(scene, &beam)
        .opt("--width", 16)
        .opt("--spp", 1)
        .ok();
    assert!(
        common::stderr(&o).contains("path"),
        "{}",
        common::stderr(&o)
    );
    let bad = dir.path().join("bad.png");
    let b = bad.to_str().unwrap();
    assert_fails_cleanly(
        &[
            "render",
            "cornell",
            "--fog",
            "0.01",
            "--integrator",
            "whitted",
            "-o",
            b,
        ],
        &bad,
        "path tracer only",
    );
    assert_fails_cleanly(
        &[
            "render", "cornell", "--fog", "0.01", "--fog-g", "1.5", "-o", b,
        ],
        &bad,
        "g 1.5",
    );
    assert_fails_cleanly(
        &["render", "cornell", "--fog", "-0.01", "-o", b],
        &bad,
        "--fog",
    );
    assert_fails_cleanly(
        &["render", "cornell", "--fog-g", "0.5", "-o", b],
        &bad,
        "--fog",
    );
}

/// A point light in front of the eye.
fn point_light() -> vkwave::scene::Light {
    vkwave::scene::Light {
        kind: vkwave::scene::LightKind::Point,
        position: Vec3::new(0.6, 0.3, -3.0),
        direction: Vec3::NEG_Z,
        intensity: Vec3::splat(5.0),
        range: None,
    }
}

/// `light` in an unbounded fog, the eye at the origin looking down -z
/// (`yfov` radians) at nothing but the fog.
fn light_in_fog(light: vkwave::scene::Light, fog: Fog, yfov: f32) -> Scene {
    // Geometry the camera does not see (a scene needs some).
    let behind = Triangle::flat(
        [
            Vec3::new(0.0, 0.0, 50.0),
            Vec3::new(1.0, 0.0, 50.0),
            Vec3::new(0.0, 1.0, 50.0),
        ],
        0,
    );
    Scene {
        name: "a light in the fog".into(),
        camera: Some(Camera {
            eye: Vec3::ZERO,
            target: Vec3::NEG_Z,
            up: Vec3::Y,
            yfov,
            aspect: Some(1.0),
            ortho: None,
        }),
        triangles: vec![behind],
        materials: vec![Material::lambert("black", Vec3::ZERO)],
        lights: vec![light],
        fog: Some(fog),
        ..Default::default()
    }
}

/// The denoisers filter the fog: a sample that scatters in it records the
/// scattering point as its guide vertex (AOVs), so a pixel that sees
/// nothing but fog is filtered, not kept raw as background is.
#[test]
fn the_denoisers_filter_what_the_fog_scatters() {
    let fog = Fog {
        sigma_t: Vec3::splat(0.3),
        albedo: Vec3::splat(0.9),
        g: 0.2,
        bounds: None,
        density: None,
    };
    let scene = light_in_fog(point_light(), fog, 60f32.to_radians());
    with_gpu(|gpu| {
        let gs = gpu.upload(&scene).unwrap();
        // The wavefront records the same AOVs (tests/path.rs compares the
        // architectures'); its fog kernels are shared with the tests above,
        // where this megakernel variant was 10 s of its own to compile.
        let opts = RenderOptions {
            denoise: Some(vkwave::render::DenoiseOptions::default()),
            arch: Arch::Wavefront,
            ..path(32, 4, 4)
        };
        let r = gpu.render(&gs, &opts, &mut |_| {}).unwrap();
        let denoised = r.denoised.as_ref().expect("a denoised film");
        // Roughness: the mean absolute difference of horizontal neighbours,
        // relative to the mean, away from the light's glow.
        let rough = |f: &vkwave::film::Film| {
            let (mut d, mut m) = (0.0f64, 0.0f64);
            for y in 0..32 {
                for x in 0..12 {
                    let (a, b) = (f.radiance(x, y).x as f64, f.radiance(x + 1, y).x as f64);
                    d += (a - b).abs();
                    m += a;
                }
            }
            d / m
        };
        let (raw, smooth) = (rough(&r.film), rough(denoised));
        assert!(
            smooth < 0.5 * raw,
            "denoised roughness {smooth} against raw {raw}"
        );
    });
}

/// Henyey-Greenstein, as medium.glsl has it: cos_theta = dot(wo, wi), wo
/// pointing back along the arriving ray.
fn hg(cos_theta: f64, g: f64) -> f64 {
    let denom = 1.0 + g * g + 2.0 * g * cos_theta;
    (1.0 - g * g) / (4.0 * std::f64::consts::PI * denom * denom.sqrt())
}

/// Single scattering from a point light in an unbounded fog, the camera's
/// rays leaving to infinity (`--max-depth 1`: the camera rays' segments
/// only, each lit through one equiangular sample per light): every pixel
/// against the integral over its centre ray, by Simpson's rule in the angle
/// the light sees the ray at. Then a spot light whose cone the rays cross,
/// whose samples are kept inside the cone.
#[test]
fn single_scattering_from_point_and_spot_lights_matches_the_integral() {
    use vkwave::scene::{Light, LightKind};
    let (sigma_t, albedo, g) = (0.4f64, 0.7f64, 0.3f64);
    let fog = Fog {
        sigma_t: Vec3::splat(sigma_t as f32),
        albedo: Vec3::splat(albedo as f32),
        g: g as f32,
        bounds: None,
        density: None,
    };
    let yfov = 30f64.to_radians();
    let point = point_light();
    // A spot above the view shining down across it, 15 degrees wide: the
    // camera rays cross its cone.
    let spot = Light {
        kind: LightKind::Spot {
            inner: 14f32.to_radians(),
            outer: 15f32.to_radians(),
        },
        position: Vec3::new(-0.2, 3.0, -4.0),
        direction: Vec3::NEG_Y,
        intensity: Vec3::splat(40.0),
        range: None,
    };
    let size = 12u32;
    for light in [point, spot] {
        let scene = light_in_fog(light, fog.clone(), yfov as f32);
        let c = light.position.as_dvec3();
        let axis = light.direction.as_dvec3();
        let cone = |x: glam::DVec3| -> f64 {
            match light.kind {
                LightKind::Spot { inner, outer } => {
                    let cd = (x - c).normalize().dot(axis);
                    let (ci, co) = ((inner as f64).cos(), (outer as f64).cos());
                    let s = ((cd - co) / (ci - co)).clamp(0.0, 1.0);
                    s * s * (3.0 - 2.0 * s)
                }
                _ => 1.0,
            }
        };
        let mut expected = 0.0f64;
        for (px, py) in pixel_offsets(size, (yfov / 2.0).tan()) {
            let w = glam::DVec3::new(px, py, -1.0).normalize();
            let delta = c.dot(w);
            let d = (c - delta * w).length();
            let a = (-delta / d).atan();
            expected += simpson(a, std::f64::consts::FRAC_PI_2 - 1e-9, 4000, |th| {
                let t = delta + d * th.tan();
                let p = t * w;
                let to = c - p;
                let dist = to.length();
                (-sigma_t * (t + dist)).exp()
                    * sigma_t
                    * albedo
                    * hg((-w).dot(to / dist), g)
                    * cone(p)
                    * light.intensity.x as f64
                    / d
            });
        }
        expected /= (size * size) as f64;
        single_scattering_mean_is(&scene, size, expected, 0.02, &format!("{:?}", light.kind));
    }
}

/// A fog in a box: a pure absorber filling the slab -3 < z < -1 between the
/// eye and the lamp attenuates by exp(-sigma_t 2 / cos) per pixel; the rest
/// of space is clear.
#[test]
fn a_bounded_fog_attenuates_only_inside_its_box() {
    let fog = Fog {
        sigma_t: Vec3::new(0.2, 0.4, 0.8),
        albedo: Vec3::ZERO,
        g: 0.0,
        bounds: Some((
            Vec3::new(-100.0, -100.0, -3.0),
            Vec3::new(100.0, 100.0, -1.0),
        )),
        density: None,
    };
    check_beer_lambert(fog, 2.0, 64);
}

/// Sunlight in a box of fog: a directional light (which an unbounded fog
/// would blot out) scattered once towards the eye, which looks at the box
/// from outside; every pixel against the integral along its centre ray
/// through the box (Simpson's rule), the light attenuated on its way in
/// from the box's boundary.
#[test]
fn a_directional_light_lights_a_bounded_fog() {
    use glam::DVec3;
    use vkwave::scene::{Light, LightKind};
    let (sigma_t, albedo, g) = (0.6f64, 0.8f64, 0.3f64);
    let (lo, hi) = (DVec3::splat(-1.0), DVec3::splat(1.0));
    let fog = Fog {
        sigma_t: Vec3::splat(sigma_t as f32),
        albedo: Vec3::splat(albedo as f32),
        g: g as f32,
        bounds: Some((lo.as_vec3(), hi.as_vec3())),
        density: None,
    };
    let travels = DVec3::new(0.3, -1.0, 0.2).normalize();
    let sun = Light {
        kind: LightKind::Directional,
        position: Vec3::ZERO,
        direction: travels.as_vec3(),
        intensity: Vec3::splat(2.0),
        range: None,
    };
    let yfov = 50f64.to_radians();
    let eye = DVec3::new(0.2, 0.3, 4.0);
    let mut scene = light_in_fog(sun, fog, yfov as f32);
    scene.camera = Some(Camera {
        eye: eye.as_vec3(),
        target: Vec3::ZERO,
        up: Vec3::Y,
        yfov: yfov as f32,
        aspect: Some(1.0),
        ortho: None,
    });
    // The part of o + t d (d a unit vector), t >= 0, inside the box.
    let span = |o: DVec3, d: DVec3| -> (f64, f64) {
        let (a, b) = ((lo - o) / d, (hi - o) / d);
        let (n, f) = (a.min(b), a.max(b));
        (n.max_element().max(0.0), f.min_element())
    };
    // The camera's basis, as Camera::frame has it.
    let w = (DVec3::ZERO - eye).normalize();
    let right = w.cross(DVec3::Y).normalize();
    let up = right.cross(w);
    let size = 12u32;
    let mut expected = 0.0f64;
    for (px, py) in pixel_offsets(size, (yfov / 2.0).tan()) {
        let dir = (w + px * right + py * up).normalize();
        let (t0, t1) = span(eye, dir);
        if t1 <= t0 {
            continue;
        }
        expected += simpson(t0, t1, 2000, |t| {
            let (_, out) = span(eye + t * dir, -travels);
            (-sigma_t * (t - t0)).exp()
                * sigma_t
                * albedo
                * hg((-dir).dot(-travels), g)
                * 2.0
                * (-sigma_t * out).exp()
        });
    }
    expected /= (size * size) as f64;
    single_scattering_mean_is(&scene, size, expected, 0.03, "directional");
}

/// Renders `scene` (size x size, 1024 spp, max depth 1: single scattering)
/// in both architectures and checks the red channel's mean is within `tol`
/// (relative) of `expected`.
fn single_scattering_mean_is(scene: &Scene, size: u32, expected: f64, tol: f64, what: &str) {
    with_gpu(|gpu| {
        let gs = gpu.upload(scene).unwrap();
        let (mk, wf) = render_both_archs(gpu, &gs, &path(size, 1024, 1));
        for (arch, r) in [("megakernel", &mk), ("wavefront", &wf)] {
            let m = mean_rgb(r).x as f64;
            eprintln!("{arch}, {what}: mean {m}, expected {expected}");
            assert!(
                (m - expected).abs() < tol * expected,
                "{arch}, {what}: mean {m}, expected {expected}"
            );
        }
    });
}

/// A smooth dielectric sphere holding a medium that scatters all it
/// extinguishes (scatter_albedo 1), in a white furnace (uniform background
/// 1, the camera outside looking at it): the light that comes out is the
/// furnace's, 1 in every channel, at any extinction and asymmetry. The
/// boundary is index-matched (IOR 1, a smooth dielectric all the same):
/// behind an IOR of 1.5 the light scattered inside is trapped by total
/// internal reflection (a whispering gallery) for longer than the depth
/// limit allows, and the furnace shows 0.921, 0.960, 0.969 and 0.976 at
/// depths 4, 8, 12 and 16 for an extinction of 0.2; the Mitsuba comparison
/// (docs/media.md) checks that case at equal depth.
/// The medium's distance sampling and its coloured extinction's one-sample
/// MIS, the phase function, the medium vertices' continuations (which see
/// no light samples: their shadow rays would end on the sphere) and the
/// dielectric around them all have to be right; both architectures make
/// the same image.
#[test]
fn a_glass_sphere_full_of_a_white_medium_vanishes_in_a_furnace() {
    with_gpu(|gpu| {
        for (ior, sigma_t, g) in [
            (1.0f32, Vec3::splat(1.5), 0.0f32),
            (1.0, Vec3::new(0.4, 1.0, 2.0), 0.6),
            (1.0, Vec3::new(1.2, 0.0, 0.5), -0.3),
        ] {
            let m = Material {
                transmission: 1.0,
                roughness: 0.0,
                ior,
                attenuation_color: (-sigma_t).exp(),
                attenuation_distance: 1.0,
                scatter_albedo: Vec3::ONE,
                scatter_anisotropy: g,
                ..Material::diffuse("white medium in glass", Vec3::ONE)
            };
            assert!(m.scatters_inside());
            let scene = common::sphere_in_furnace(m);
            let gs = gpu.upload(&scene).unwrap();
            assert!(gs.has_scattering_solids());
            let (mk, wf) = render_both_archs(gpu, &gs, &path(24, 128, 16));
            for (arch, r) in [("megakernel", &mk), ("wavefront", &wf)] {
                assert_eq!(r.nan_samples, 0);
                let m = mean_rgb(r);
                eprintln!("ior {ior}, sigma_t {sigma_t}, g {g}, {arch}: mean {m}");
                assert!(
                    (m - Vec3::ONE).abs().max_element() < 0.01,
                    "ior {ior}, sigma_t {sigma_t}, g {g}, {arch}: mean {m} in a furnace of 1"
                );
            }
            let worst = common::max_pixel_difference(&mk, &wf);
            assert!(worst < 1e-4, "architectures differ by {worst}");
        }
    });
}

/// The medium absorbs what it does not scatter: with albedo a the sphere
/// in the furnace is darker than 1 and brighter than the same sphere with
/// albedo 0 (tinted glass, KHR_materials_volume's Beer-Lambert), which is
/// what it was before media scattered (the same variant without
/// MAT_SCATTERING).
#[test]
fn a_scattering_medium_lies_between_clear_and_absorbing() {
    let scene_with = |albedo: f32| {
        let m = Material {
            transmission: 1.0,
            roughness: 0.0,
            attenuation_color: Vec3::splat((-1.0f32).exp()),
            attenuation_distance: 1.0,
            scatter_albedo: Vec3::splat(albedo),
            ..Material::diffuse("medium", Vec3::ONE)
        };
        common::sphere_in_furnace(m)
    };
    let means: Vec<f32> = [0.0f32, 0.5]
        .iter()
        .map(|&a| {
            let r = common::render(&scene_with(a), &path(24, 64, 16));
            mean_rgb(&r).x
        })
        .collect();
    eprintln!("absorbing {}, half-scattering {}", means[0], means[1]);
    assert!(means[0] < means[1] && means[1] < 0.99, "{means:?}");
}

/// A density grid of `size` cells holding pseudo-random values in
/// [lo, hi] (a hash of the cell index: the same grid on every run).
fn random_grid(size: [u32; 3], lo: f32, hi: f32) -> std::sync::Arc<DensityGrid> {
    let cells = size.iter().product::<u32>();
    let data = (0..cells)
        .map(|i| {
            let h = i
                .wrapping_mul(2654435761)
                .rotate_left(13)
                .wrapping_mul(0x85eb_ca6b);
            lo + (hi - lo) * (h >> 8) as f32 / (1u32 << 24) as f32
        })
        .collect();
    std::sync::Arc::new(DensityGrid::new(size, data).unwrap())
}

/// The furnace filled with a heterogeneous medium (a density grid over the
/// whole box, values 0.05 to 1.2, so the extinction varies by 24x from
/// cell to cell) that scatters all it extinguishes: still 1 everywhere.
/// Delta tracking's real and null collisions and their weights (with a
/// coloured extinction, the spectral tracking's history-aware
/// probabilities), ratio tracking on the shadow rays and the equiangular
/// samples' transmittance all have to be unbiased for that. Both
/// architectures, no NaN. (A furnace cannot tell where rays scatter, since
/// its medium loses nothing: the absorber below checks the distances.)
/// Leaving the null collisions' weight out makes the coloured case (0.63,
/// 0.91, 1.47); shadow rays that see sigma_t without the grid make the grey
/// one 0.919.
#[test]
fn a_furnace_full_of_a_density_grid_shows_its_walls_radiance() {
    let grid = random_grid([7, 5, 6], 0.05, 1.2);
    with_gpu(|gpu| {
        for (sigma_t, g) in [(Vec3::splat(1.2), 0.0), (Vec3::new(0.3, 0.9, 1.6), 0.5)] {
            let fog = Fog {
                sigma_t,
                albedo: Vec3::ONE,
                g,
                bounds: Some((Vec3::splat(-1.0), Vec3::splat(1.0))),
                density: Some(grid.clone()),
            };
            furnace_shows_one(gpu, fog);
        }
    });
}

/// A pure absorber whose density a grid gives, between the eye and a lamp:
/// each pixel sees the lamp's radiance times exp(-sigma_t times the
/// integral of the density along its ray), the integral taken along each
/// pixel's centre ray by Simpson's rule over the grid's own interpolation
/// (DensityGrid::lookup, the shaders' twin). The grid varies along x and
/// along the rays (z) by up to 10x; the box is narrower than the view, so
/// some rays pass beside it. Ratio tracking is not what the camera rays
/// use (delta tracking is, with albedo 0 every real collision ends the
/// path): both must agree with the closed form. Both architectures, the
/// image mean against the mean over the pixel centres, within 2 %.
#[test]
fn a_density_grid_absorbs_by_its_integral_along_each_ray() {
    use glam::DVec3;
    let grid = random_grid([5, 2, 4], 0.1, 1.0);
    let (lo, hi) = (Vec3::new(-0.6, -2.0, -3.0), Vec3::new(1.0, 2.0, -1.0));
    let fog = absorbing_grid(&grid, Vec3::new(0.3, 0.6, 1.2), lo, hi);
    // The furnace's black glowing walls, as a far lamp (one material and
    // variant with the furnace test's).
    let mut scene = furnace(fog.clone());
    scene.name = "lamp behind a density grid".into();
    let far = 4.0f32;
    scene.triangles = wall(2, -1.0, 0)
        .into_iter()
        .map(|t| {
            let p = t.p.map(|p| p * Vec3::new(10.0, 10.0, far));
            Triangle::flat(p, 0)
        })
        .collect();
    let yfov = 40f64.to_radians();
    scene.camera = Some(Camera {
        eye: Vec3::ZERO,
        target: Vec3::new(0.0, 0.0, -1.0),
        up: Vec3::Y,
        yfov: yfov as f32,
        aspect: Some(1.0),
        ortho: None,
    });
    let (lo_d, hi_d) = (lo.as_dvec3(), hi.as_dvec3());
    let size = 16u32;
    let mut expected = glam::DVec3::ZERO;
    for (px, py) in pixel_offsets(size, (yfov / 2.0).tan()) {
        let dir = DVec3::new(px, py, -1.0).normalize();
        let (a, b) = ((lo_d - DVec3::ZERO) / dir, (hi_d - DVec3::ZERO) / dir);
        let (t0, t1) = (a.min(b).max_element().max(0.0), a.max(b).min_element());
        let optical = if t1 > t0 {
            simpson(t0, t1, 4000, |t| {
                let u = (t * dir - lo_d) / (hi_d - lo_d);
                grid.lookup(u.as_vec3()) as f64
            })
        } else {
            0.0
        };
        expected += (-fog.sigma_t.as_dvec3() * optical).exp();
    }
    let expected = (expected / (size * size) as f64).as_vec3();
    mean_is_near(&scene, path(size, 256, 4), expected, 0.02, "absorbing grid");
}

/// A fog that only absorbs, `sigma_t` scaled by `grid` over the box lo..hi.
fn absorbing_grid(grid: &std::sync::Arc<DensityGrid>, sigma_t: Vec3, lo: Vec3, hi: Vec3) -> Fog {
    Fog {
        sigma_t,
        albedo: Vec3::ZERO,
        g: 0.0,
        bounds: Some((lo, hi)),
        density: Some(grid.clone()),
    }
}

/// A density grid with no box to fill, or one that is not a grid, is an
/// error naming what is wrong, from the library, the scene file (with the
/// file and line) and the command line (no output file).
#[test]
fn density_grids_that_cannot_be_used_are_errors() {
    use common::assert_fails_cleanly;
    let grid = random_grid([2, 2, 2], 0.0, 1.0);
    let unboxed = Fog {
        density: Some(grid.clone()),
        ..Fog::homogeneous(Vec3::ONE, Vec3::ONE, 0.0)
    };
    let e = unboxed.check().unwrap_err();
    assert!(e.contains("needs the box"), "{e}");
    let dir = tempfile::tempdir().unwrap();
    let toml = |grid_line: &str| {
        let p = dir.path().join("smoke.toml");
        std::fs::write(
            &p,
            format!(
                "[camera]\nposition = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\n\n\
                 [fog]\nsigma_t = 1.0\n{grid_line}\n\n\
                 [[objects]]\ntype = \"plane\"\nnormal = [0.0, 1.0, 0.0]\n"
            ),
        )
        .unwrap();
        Scene::load(p.to_str().unwrap())
    };
    let e = toml("grid = \"missing.vol\"").unwrap_err().to_string();
    assert!(
        e.contains("smoke.toml:5") && e.contains("missing.vol"),
        "{e}"
    );
    let bad = dir.path().join("bad.vol");
    let mut bytes = grid.to_vol((Vec3::ZERO, Vec3::ONE));
    bytes.truncate(bytes.len() - 3);
    std::fs::write(&bad, &bytes).unwrap();
    let e = toml("grid = \"bad.vol\"").unwrap_err().to_string();
    assert!(e.contains("bad.vol") && e.contains("truncated"), "{e}");
    // The file's own box places the grid where the scene gives none.
    let good = dir.path().join("good.vol");
    let (lo, hi) = (Vec3::new(-1.0, 0.0, -2.0), Vec3::new(1.0, 3.0, 2.0));
    std::fs::write(&good, grid.to_vol((lo, hi))).unwrap();
    let s = toml("grid = \"good.vol\"").unwrap_or_else(|e| panic!("{e}"));
    let fog = s.fog.unwrap();
    assert_eq!(fog.bounds, Some((lo, hi)));
    assert_eq!(fog.density.unwrap().size, [2, 2, 2]);
    let out = dir.path().join("out.png");
    let o = out.to_str().unwrap();
    assert_fails_cleanly(
        &[
            "render",
            "cornell",
            "--fog",
            "1",
            "--fog-grid",
            bad.to_str().unwrap(),
            "-o",
            o,
        ],
        &out,
        "truncated",
    );
    assert_fails_cleanly(
        &[
            "render",
            "cornell",
            "--fog-grid",
            good.to_str().unwrap(),
            "-o",
            o,
        ],
        &out,
        "--fog",
    );
}

/// The example scene with a smoke grid renders from the command line, and
/// `--fog-grid` puts the same grid in a scene from the command line.
#[test]
fn the_command_line_renders_a_smoke_grid() {
    use common::Cli;
    let dir = tempfile::tempdir().unwrap();
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/scenes/smoke.toml");
    let vol = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/scenes/smoke.vol");
    for (what, cli) in [
        ("scene file", Cli::render(scene, &dir.path().join("a.exr"))),
        (
            "--fog-grid",
            Cli::render(scene, &dir.path().join("b.exr"))
                .opt("--fog", 12)
                .opt("--fog-albedo", 0.9)
                .opt("--fog-g", 0.3)
                .opt("--fog-grid", vol)
                .arg("--fog-bounds=-1,0,-1,1,2,1"),
        ),
    ] {
        // The wavefront's kernels, which every_example_scene_loads_and_renders
        // (tests/toml_scenes.rs) compiles for this scene too.
        let o = cli
            .opt("--arch", "wavefront")
            .opt("--width", 24)
            .opt("--height", 24)
            .opt("--spp", 1)
            .ok();
        assert!(
            common::stderr(&o).contains("fog-grid"),
            "{what}: {}",
            common::stderr(&o)
        );
    }
    let a = vkwave::farm::read_exr(&dir.path().join("a.exr")).unwrap();
    let b = vkwave::farm::read_exr(&dir.path().join("b.exr")).unwrap();
    assert!(
        a.pixels == b.pixels,
        "the scene file's grid and --fog-grid's render alike"
    );
}

/// A floor lit by a point light through an absorbing density grid that the
/// camera rays do not cross: each pixel sees the floor's direct light times
/// the shadow ray's transmittance, exp(-sigma_t times the integral of the
/// density along it), the integral by Simpson's rule over the grid's
/// interpolation. Only ratio tracking (the shadow rays') stands between the
/// two: the absorber above checks delta tracking. Both architectures, the
/// image mean against the mean over the pixel centres, within 1.5 %.
#[test]
fn shadow_rays_through_a_density_grid_carry_its_transmittance() {
    use glam::DVec3;
    let grid = random_grid([6, 3, 5], 0.0, 1.0);
    let (lo, hi) = (Vec3::new(-2.0, 1.0, -2.0), Vec3::new(2.0, 3.0, 2.0));
    let fog = absorbing_grid(&grid, Vec3::new(0.4, 0.8, 1.6), lo, hi);
    let light = DVec3::new(0.3, 4.0, -0.2);
    let intensity = 6.0f64;
    let rho = 0.5f64;
    let mut floor = Material::diffuse("floor", Vec3::splat(rho as f32));
    floor.specular = 0.0;
    let (a, b, c, d) = (
        Vec3::new(-20.0, 0.0, -20.0),
        Vec3::new(-20.0, 0.0, 20.0),
        Vec3::new(20.0, 0.0, 20.0),
        Vec3::new(20.0, 0.0, -20.0),
    );
    let (eye, target) = (DVec3::new(0.0, 0.8, 3.0), DVec3::new(0.0, 0.0, 1.2));
    let yfov = 40f64.to_radians();
    let scene = Scene {
        name: "a floor in a density grid's shadow".into(),
        camera: Some(Camera {
            eye: eye.as_vec3(),
            target: target.as_vec3(),
            up: Vec3::Y,
            yfov: yfov as f32,
            aspect: Some(1.0),
            ortho: None,
        }),
        triangles: vec![Triangle::flat([a, b, c], 0), Triangle::flat([a, c, d], 0)],
        materials: vec![floor],
        lights: vec![vkwave::scene::Light {
            kind: vkwave::scene::LightKind::Point,
            position: light.as_vec3(),
            direction: Vec3::NEG_Y,
            intensity: Vec3::splat(intensity as f32),
            range: None,
        }],
        fog: Some(fog.clone()),
        ..Default::default()
    };
    let (lo_d, hi_d) = (lo.as_dvec3(), hi.as_dvec3());
    let w = (target - eye).normalize();
    let right = w.cross(DVec3::Y).normalize();
    let up = right.cross(w);
    let size = 16u32;
    let mut expected = DVec3::ZERO;
    for (px, py) in pixel_offsets(size, (yfov / 2.0).tan()) {
        let dir = (w + px * right + py * up).normalize();
        assert!(dir.y < 0.0, "every pixel sees the floor");
        let p = eye + dir * (-eye.y / dir.y);
        let to = light - p;
        let dist = to.length();
        let l = to / dist;
        let (s0, s1) = {
            let (a, b) = ((lo_d - p) / l, (hi_d - p) / l);
            (
                a.min(b).max_element().max(0.0),
                a.max(b).min_element().min(dist),
            )
        };
        let optical = if s1 > s0 {
            simpson(s0, s1, 2000, |t| {
                let u = (p + t * l - lo_d) / (hi_d - lo_d);
                grid.lookup(u.as_vec3()) as f64
            })
        } else {
            0.0
        };
        let direct = rho / std::f64::consts::PI * intensity * l.y / (dist * dist);
        expected += direct * (-fog.sigma_t.as_dvec3() * optical).exp();
    }
    let expected = (expected / (size * size) as f64).as_vec3();
    mean_is_near(&scene, path(size, 256, 1), expected, 0.015, "grid's shadow");
}
