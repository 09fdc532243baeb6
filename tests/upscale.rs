//! Guided upscaling (src/render/upscale.rs, shaders/upscale.comp) on the
//! Cornell box: the lamp comes back sharp at full resolution, the room close
//! to a full-resolution render, both architectures agree, and bad requests
//! are refused; under validation. (tests/textures.rs: texture detail.)

mod common;

use common::{render, with_gpu};
use vkwave::render::{Arch, Integrator, RenderOptions};

fn opts(arch: Arch) -> RenderOptions {
    RenderOptions {
        width: 48,
        height: 48,
        spp: 32,
        seed: 9,
        arch,
        integrator: Integrator::Path,
        ..Default::default()
    }
}

/// The upscaled image keeps the full-resolution size and AOVs, the lamp's
/// pixels (every sample an emitter in the full-resolution guides) have the
/// full-resolution render's radiance within 1% (the emission is exact; the
/// little light the lamp's surface reflects is borrowed from the ceiling
/// around it), the room's mean is that of the
/// full-resolution render within 3%, and both architectures give the same
/// image.
#[test]
fn upscaled_cornell_box_matches_full_resolution() {
    let scene = vkwave::scene::builtin::cornell();
    let full = render(
        &scene,
        &RenderOptions {
            aov: true,
            ..opts(Arch::Megakernel)
        },
    );
    let aovs = full.aov.as_ref().unwrap();
    let mut images = Vec::new();
    for arch in [Arch::Megakernel, Arch::Wavefront] {
        let up = render(
            &scene,
            &RenderOptions {
                upscale: Some(2),
                aov: true,
                ..opts(arch)
            },
        );
        assert_eq!((up.film.width, up.film.height), (48, 48));
        let up_aovs = up.aov.as_ref().expect("full-resolution AOVs");
        assert_eq!(up_aovs.albedo.len(), 48 * 48);
        assert!(up.pass_times.iter().any(|p| p.name == "upscale"));
        let (mut lamp, mut room_up, mut room_full) = (0, 0.0f64, 0.0f64);
        for (i, (p, q)) in up.film.pixels.iter().zip(&full.film.pixels).enumerate() {
            if aovs.emitter[i] == 1.0 {
                lamp += 1;
                for c in 0..3 {
                    assert!(
                        (p[c] - q[c]).abs() <= 0.01 * q[c],
                        "lamp pixel {i}: {p:?} {q:?}"
                    );
                }
            } else if aovs.emitter[i] == 0.0 {
                room_up += (p[0] + p[1] + p[2]) as f64;
                room_full += (q[0] + q[1] + q[2]) as f64;
            }
        }
        assert!(lamp >= 4, "the test should see the lamp ({lamp} pixels)");
        let ratio = room_up / room_full;
        assert!(
            (ratio - 1.0).abs() < 0.03,
            "{arch:?}: room mean ratio {ratio}"
        );
        images.push(up.film);
    }
    for (p, q) in images[0].pixels.iter().zip(&images[1].pixels) {
        for c in 0..3 {
            assert!((p[c] - q[c]).abs() <= 1e-3 * (1.0 + p[c]), "{p:?} {q:?}");
        }
    }
}

#[test]
fn bad_upscaling_requests_are_refused() {
    with_gpu(|gpu| {
        let gs = gpu.upload(&vkwave::scene::builtin::cornell()).unwrap();
        for (o, needle) in [
            (
                RenderOptions {
                    upscale: Some(3),
                    ..opts(Arch::Megakernel)
                },
                "must be 2 or 4",
            ),
            (
                RenderOptions {
                    width: 50,
                    height: 48,
                    upscale: Some(4),
                    ..opts(Arch::Megakernel)
                },
                "divisible by 4",
            ),
            (
                RenderOptions {
                    upscale: Some(2),
                    checkpoint_every: Some(4),
                    ..opts(Arch::Megakernel)
                },
                "--checkpoint",
            ),
        ] {
            let e = gpu.render(&gs, &o, &mut |_| {}).unwrap_err();
            assert!(e.to_string().contains(needle), "{e}");
        }
    });
}
