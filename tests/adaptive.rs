//! Adaptive sampling (src/render/adaptive.rs, shaders/adaptive.comp): where
//! it stops and where it goes on, that both architectures take the same
//! samples, and that with nothing converged it is uniform sampling; under
//! validation.

mod common;

use common::{render, with_gpu};
use glam::Vec3;
use vkwave::render::{AdaptiveOptions, Arch, Integrator, RenderOptions};
use vkwave::scene::{Camera, Light, LightKind, Material, Scene, Sphere};

/// A Lambert sphere lit from the camera's side in front of a constant grey
/// background: flat regions (the background, the middle of the sphere) and
/// a silhouette whose pixels are part sphere, part background.
fn sphere_on_grey() -> Scene {
    Scene {
        name: "sphere on grey".into(),
        camera: Some(Camera {
            eye: Vec3::new(0.0, 0.0, 3.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            yfov: 45f32.to_radians(),
            aspect: Some(1.0),
            ortho: None,
        }),
        spheres: vec![Sphere {
            center: Vec3::ZERO,
            radius: 0.8,
            material: 0,
        }],
        materials: vec![Material::lambert("white", Vec3::splat(0.8))],
        lights: vec![Light {
            kind: LightKind::Directional,
            position: Vec3::ZERO,
            direction: Vec3::new(0.2, -0.3, -1.0).normalize(),
            intensity: Vec3::splat(3.0),
            range: None,
        }],
        background: Vec3::splat(0.2),
        ..Default::default()
    }
}

fn adaptive(threshold: f32, min_spp: u32) -> Option<AdaptiveOptions> {
    Some(AdaptiveOptions {
        threshold,
        min_spp: Some(min_spp),
    })
}

/// Background pixels whose whole neighbourhood is background stop at the
/// minimum; pixels on the silhouette (a noisy mix of sphere and background
/// under the per-sample jitter) take every sample; most of the sphere's flat
/// middle stops early too. Read from the spp map (the film's sample counts)
/// and the coverage AOV.
#[test]
fn flat_regions_stop_early_and_noisy_ones_keep_sampling() {
    let (size, spp, min) = (48u32, 64u32, 8u32);
    for arch in [Arch::Megakernel, Arch::Wavefront] {
        let r = render(
            &sphere_on_grey(),
            &RenderOptions {
                width: size,
                height: size,
                spp,
                seed: 2,
                arch,
                aov: true,
                adaptive: adaptive(0.02, min),
                ..Default::default()
            },
        );
        let map = r.film.spp_map();
        let cover = &r.aov.as_ref().expect("AOVs asked for").coverage;
        assert!(map.iter().all(|&n| (min..=spp).contains(&n)), "{arch:?}");
        let at = |x: i32, y: i32| (y * size as i32 + x) as usize;
        let (mut background, mut edge, mut middle) = (0, 0, Vec::new());
        for y in 1..size as i32 - 1 {
            for x in 1..size as i32 - 1 {
                let i = at(x, y);
                let all_background = (-1..=1)
                    .flat_map(|dy| (-1..=1).map(move |dx| (dx, dy)))
                    .all(|(dx, dy)| cover[at(x + dx, y + dy)] == 0.0);
                if all_background {
                    assert_eq!(map[i], min, "{arch:?}: background pixel ({x}, {y})");
                    background += 1;
                }
                if cover[i] > 0.2 && cover[i] < 0.8 {
                    assert_eq!(map[i], spp, "{arch:?}: silhouette pixel ({x}, {y})");
                    edge += 1;
                }
                let (dx, dy) = (x as f32 - 23.5, y as f32 - 23.5);
                if dx * dx + dy * dy < 36.0 {
                    middle.push(map[i]);
                }
            }
        }
        assert!(background > 500 && edge > 20, "{background} {edge}");
        let early = middle.iter().filter(|&&n| n < spp).count();
        assert!(
            early * 10 >= middle.len() * 9,
            "{arch:?}: only {early} of {} pixels in the sphere's middle stopped early",
            middle.len()
        );
    }
}

/// Both architectures take the same samples of the same pixels: the same
/// spp map exactly, and the same image up to float rounding.
#[test]
fn the_same_seed_gives_the_same_image_and_spp_map_in_both_architectures() {
    let scene = vkwave::scene::builtin::cornell();
    let reports: Vec<_> = [Arch::Megakernel, Arch::Wavefront]
        .map(|arch| {
            render(
                &scene,
                &RenderOptions {
                    width: 32,
                    height: 32,
                    spp: 32,
                    seed: 11,
                    arch,
                    integrator: Integrator::Path,
                    adaptive: adaptive(0.3, 4),
                    ..Default::default()
                },
            )
        })
        .into();
    let (mk, wf) = (&reports[0], &reports[1]);
    let (a, b) = (mk.film.spp_map(), wf.film.spp_map());
    assert_eq!(a, b, "the spp maps differ");
    let mean = a.iter().map(|&n| n as f64).sum::<f64>() / a.len() as f64;
    assert!(
        a.contains(&4) && a.contains(&32) && mean > 5.0 && mean < 31.0,
        "mean {mean} spp: the test should see pixels stop at once, and pixels take every sample"
    );
    assert_eq!(mk.primary_rays, wf.primary_rays);
    for (i, (p, q)) in mk.film.pixels.iter().zip(&wf.film.pixels).enumerate() {
        for c in 0..3 {
            assert!(
                (p[c] - q[c]).abs() <= 1e-4 * (1.0 + p[c].abs()),
                "pixel {i}: {p:?} vs {q:?}"
            );
        }
    }
}

/// With a threshold of 0 nothing converges: every pixel takes every sample,
/// and the image is the uniform render's (the wavefront's camera rays then
/// come from the live list, in several batches here).
#[test]
fn a_zero_threshold_is_uniform_sampling() {
    let scene = vkwave::scene::builtin::cornell();
    for arch in [Arch::Megakernel, Arch::Wavefront] {
        let base = RenderOptions {
            width: 24,
            height: 20,
            spp: 8,
            seed: 4,
            arch,
            integrator: Integrator::Path,
            max_batch_rows: Some(7),
            ..Default::default()
        };
        let uniform = render(&scene, &base);
        let adaptive = render(
            &scene,
            &RenderOptions {
                adaptive: adaptive(0.0, 2),
                ..base.clone()
            },
        );
        assert!(adaptive.film.spp_map().iter().all(|&n| n == 8), "{arch:?}");
        assert!(adaptive.aov.is_none(), "AOVs were not asked for");
        for (p, q) in uniform.film.pixels.iter().zip(&adaptive.film.pixels) {
            for c in 0..3 {
                assert!((p[c] - q[c]).abs() <= 1e-5 * (1.0 + p[c]), "{p:?} {q:?}");
            }
        }
    }
}

#[test]
fn bad_adaptive_options_are_refused() {
    with_gpu(|gpu| {
        let gs = gpu.upload(&sphere_on_grey()).unwrap();
        for (t, min, spp) in [
            (f32::NAN, 2, 16),
            (-0.1, 2, 16),
            (0.1, 0, 16),
            (0.1, 17, 16),
        ] {
            let opts = RenderOptions {
                width: 8,
                height: 8,
                spp,
                adaptive: adaptive(t, min),
                ..Default::default()
            };
            let e = gpu.render(&gs, &opts, &mut |_| {}).unwrap_err();
            assert!(e.to_string().contains("--adaptive"), "{e}");
        }
    });
}
