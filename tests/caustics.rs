//! Caustic photons (`--caustics`, shaders/common/photons.glsl): the path
//! tracer with photons converges to the image the path tracer alone
//! converges to (the photons stand for exactly the light paths it stops
//! counting), against an independent renderer (Mitsuba 3's reference of the
//! glass-and-mirror Cornell box) and against the plain path tracer on a
//! scene lit only by a mirror; both architectures make the same image; and
//! what photons cannot do is refused with a message.

mod common;

use common::{assert_fails_cleanly, render_both_archs, with_gpu};
use glam::Vec3;
use vkwave::render::{Arch, Caustics, Integrator, RenderOptions, RenderReport};
use vkwave::scene::{Camera, Material, Scene, Triangle};

fn path(size: u32, spp: u32, max_depth: u32, photons: Option<u32>) -> RenderOptions {
    RenderOptions {
        width: size,
        height: size,
        spp,
        seed: 5,
        integrator: Integrator::Path,
        max_depth,
        caustics: photons.map(|photons| Caustics {
            photons,
            radius: None,
        }),
        ..Default::default()
    }
}

fn mean_rgb(r: &RenderReport) -> [f64; 3] {
    mean_of(&rgb(r))
}

fn mean_of(pixels: &[[f32; 3]]) -> [f64; 3] {
    let n = pixels.len() as f64;
    let mut m = [0.0; 3];
    for p in pixels {
        for c in 0..3 {
            m[c] += p[c] as f64 / n;
        }
    }
    m
}

/// Fails unless each channel of `got` is within `tol` (relative) of `want`.
fn assert_means_close(what: &str, got: [f64; 3], want: [f64; 3], tol: f64) {
    for c in 0..3 {
        let rel = (got[c] - want[c]).abs() / want[c];
        assert!(
            rel < tol,
            "{what}: channel {c} mean {} against {}",
            got[c],
            want[c]
        );
    }
}

/// Relative RMSE of `a` against `b` over all pixels and channels.
fn rel_rmse(a: &RenderReport, b: &[[f32; 3]]) -> f64 {
    let (mut sq, mut sum) = (0.0f64, 0.0f64);
    for (p, q) in a.film.pixels.iter().zip(b) {
        for c in 0..3 {
            sq += ((p[c] - q[c]) as f64).powi(2);
            sum += q[c] as f64;
        }
    }
    let n = 3.0 * b.len() as f64;
    (sq / n).sqrt() / (sum / n)
}

fn rgb(r: &RenderReport) -> Vec<[f32; 3]> {
    r.film.pixels.iter().map(|p| [p[0], p[1], p[2]]).collect()
}

/// A square of half side `half` at height y, facing up or down.
fn square(y: f32, half: f32, up: bool, material: u32) -> [Triangle; 2] {
    let (a, b, c, d) = (
        Vec3::new(-half, y, -half),
        Vec3::new(-half, y, half),
        Vec3::new(half, y, half),
        Vec3::new(half, y, -half),
    );
    let t = |p, q, r| Triangle::flat([p, q, r], material);
    if up {
        [t(a, b, c), t(a, c, d)]
    } else {
        [t(a, c, b), t(a, d, c)]
    }
}

/// A floor lit only through a mirror: a small lamp at height 1 that emits
/// upwards, into a perfect mirror at height 2 that faces down. Every bit of
/// light on the floor is a caustic (floor, mirror, lamp), which the path
/// tracer finds only when a floor sample happens to reflect into the lamp.
fn mirror_lit_floor() -> Scene {
    let mut triangles = Vec::new();
    triangles.extend(square(0.0, 1.0, true, 0));
    triangles.extend(square(2.0, 1.0, false, 1));
    triangles.extend(square(1.0, 0.25, true, 2));
    Scene {
        name: "mirror-lit floor".into(),
        camera: Some(Camera {
            // Below the lamp, looking down: the floor fills the view (no
            // lamp, directly or in the mirror).
            eye: Vec3::new(0.0, 0.8, 1.2),
            target: Vec3::new(0.0, 0.0, -0.3),
            up: Vec3::Y,
            yfov: 50f32.to_radians(),
            aspect: Some(1.0),
            ortho: None,
        }),
        triangles,
        materials: vec![
            Material::lambert("floor", Vec3::new(0.8, 0.6, 0.4)),
            Material {
                metallic: 1.0,
                roughness: 0.0,
                ..Material::diffuse("mirror", Vec3::ONE)
            },
            Material {
                specular: 0.0,
                ..Material::emissive("lamp", Vec3::ZERO, Vec3::new(20.0, 20.0, 16.0))
            },
        ],
        ..Default::default()
    }
}

/// At --max-depth 3 the floor's light is the one-mirror caustic alone. The
/// path tracer at 4096 spp and the photons at 256 spp agree on its mean
/// (within 3 %: the path tracer's own noise there is about 1 %), the photon
/// image is far closer to the path tracer's converged one than the path
/// tracer at the same 256 spp, and the two architectures agree.
#[test]
fn photons_make_the_mirror_caustic_the_path_tracer_converges_to() {
    with_gpu(|gpu| {
        let gs = gpu.upload(&mirror_lit_floor()).unwrap();
        let mut run = |o: &RenderOptions| gpu.render(&gs, o, &mut |_| {}).unwrap();
        let reference = run(&RenderOptions {
            arch: Arch::Wavefront,
            ..path(32, 4096, 3, None)
        });
        let plain = run(&RenderOptions {
            arch: Arch::Wavefront,
            ..path(32, 256, 3, None)
        });
        let (mk, wf) = render_both_archs(gpu, &gs, &path(32, 256, 3, Some(16384)));
        let want = mean_rgb(&reference);
        assert!(
            want[0] > 0.01,
            "the floor is lit through the mirror: {want:?}"
        );
        let reference = rgb(&reference);
        let plain_err = rel_rmse(&plain, &reference);
        for (arch, r) in [("megakernel", &mk), ("wavefront", &wf)] {
            assert_eq!(r.photons_lost, 0, "{arch}: photon records full");
            assert!(r.photons_stored > 0, "{arch}: photons stored");
            let got = mean_rgb(r);
            assert_means_close(arch, got, want, 0.03);
            let err = rel_rmse(r, &reference);
            eprintln!(
                "{arch}: mean {got:.4?} against {want:.4?}; relative RMSE: photons {err:.4}, path tracer {plain_err:.4} at 256 spp"
            );
            assert!(
                err < 0.5 * plain_err,
                "{arch}: relative RMSE {err:.4} with photons, {plain_err:.4} without"
            );
        }
        let diff = rel_rmse(&mk, &rgb(&wf));
        assert!(diff < 1e-4, "architectures differ by {diff}");
    });
}

/// The glass-and-mirror Cornell box against Mitsuba 3's 16384-spp path
/// traced reference (tests/reference/compare_mitsuba.py): at 64 spp the
/// photons' image has each channel's mean within 1 % and a relative RMSE
/// under half the path tracer's at 64 spp (0.318 in
/// tests/reference/compare_mitsuba_cornell-glass.json; with photons about
/// 0.12): the caustic under the glass and the fireflies of the light seen
/// in the spheres from the walls are the photons' now.
#[test]
fn photons_agree_with_mitsuba_on_the_glass_cornell_box() {
    let path_ = format!(
        "{}/tests/reference/cornell-glass_mitsuba_128.exr",
        env!("CARGO_MANIFEST_DIR")
    );
    let reference = image::open(&path_).unwrap().to_rgb32f();
    let reference: Vec<[f32; 3]> = reference.pixels().map(|p| p.0).collect();
    let want = mean_of(&reference);
    with_gpu(|gpu| {
        let gs = gpu
            .upload(&vkwave::scene::builtin::cornell_glass())
            .unwrap();
        let r = gpu
            .render(
                &gs,
                &RenderOptions {
                    arch: Arch::Wavefront,
                    ..path(128, 64, 8, Some(8192))
                },
                &mut |_| {},
            )
            .unwrap();
        assert_means_close("cornell-glass", mean_rgb(&r), want, 0.01);
        let err = rel_rmse(&r, &reference);
        eprintln!("cornell-glass, 64 spp with photons: relative RMSE {err:.4}");
        let path_tracer_64 = 0.3177;
        assert!(err < 0.5 * path_tracer_64, "relative RMSE {err:.4}");
    });
}

/// Batches of rows trace the same photons for the same sample, so an image
/// rendered in four batches is the one rendered in one.
#[test]
fn batches_of_rows_make_the_same_caustics() {
    with_gpu(|gpu| {
        let gs = gpu
            .upload(&vkwave::scene::builtin::cornell_glass())
            .unwrap();
        let opts = path(32, 8, 8, Some(4096));
        let whole = gpu.render(&gs, &opts, &mut |_| {}).unwrap();
        let split = gpu
            .render(
                &gs,
                &RenderOptions {
                    max_batch_rows: Some(8),
                    ..opts.clone()
                },
                &mut |_| {},
            )
            .unwrap();
        assert_eq!(split.batches, 4);
        assert_eq!(whole.film.pixels, split.film.pixels);
    });
}

/// What photons cannot do is an error that says why: another integrator,
/// a depth too small for a caustic path, fog, upscaling, no photon count,
/// and a scene whose only light is its background.
#[test]
fn photons_refuse_what_they_cannot_do() {
    with_gpu(|gpu| {
        let gs = gpu
            .upload(&vkwave::scene::builtin::cornell_glass())
            .unwrap();
        let base = path(16, 1, 8, Some(1024));
        let fog = vkwave::scene::Fog {
            sigma_t: Vec3::splat(0.1),
            albedo: Vec3::ONE,
            g: 0.0,
            bounds: None,
            density: None,
        };
        for (opts, needle) in [
            (
                RenderOptions {
                    integrator: Integrator::Whitted,
                    ..base.clone()
                },
                "--integrator path",
            ),
            (
                RenderOptions {
                    max_depth: 2,
                    ..base.clone()
                },
                "--max-depth 3",
            ),
            (
                RenderOptions {
                    fog: Some(fog),
                    ..base.clone()
                },
                "fog",
            ),
            (
                RenderOptions {
                    upscale: Some(2),
                    ..base.clone()
                },
                "--upscale",
            ),
            (path(16, 1, 8, Some(0)), "photons per pass"),
        ] {
            let e = gpu.render(&gs, &opts, &mut |_| {}).unwrap_err().to_string();
            assert!(e.contains("--caustics") && e.contains(needle), "{e}");
        }
        let mut dark = mirror_lit_floor();
        dark.triangles.truncate(4);
        dark.background = Vec3::ONE;
        let gs = gpu.upload(&dark).unwrap();
        let e = gpu.render(&gs, &base, &mut |_| {}).unwrap_err().to_string();
        assert!(e.contains("no light that casts photons"), "{e}");
    });
}

/// The command line: --caustics makes the path tracer the default and
/// reports its photons; with Whitted it fails cleanly, writing nothing.
#[test]
fn the_command_line_renders_caustics_and_refuses_whitted() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("c.png");
    let o = common::Cli::render("cornell-glass", &out)
        .opt("--width", 16)
        .opt("--spp", 2)
        .opt("--caustics", 2048)
        .arg("--validate")
        .ok();
    let e = common::stderr(&o);
    assert!(
        e.contains("path") && e.contains("caustic photons: 2048 a pass"),
        "{e}"
    );
    assert!(out.exists());
    let bad = dir.path().join("w.png");
    assert_fails_cleanly(
        &[
            "render",
            "cornell-glass",
            "--integrator",
            "whitted",
            "--caustics",
            "--width",
            "16",
            "-o",
            bad.to_str().unwrap(),
        ],
        &bad,
        "--integrator path",
    );
}
