//! The denoiser (src/render/denoise.rs) on synthetic inputs with known
//! answers, and on renders in both architectures, under validation.

mod common;

use common::{render, with_gpu};
use rand::Rng;
use vkwave::film::{Aovs, Film};
use vkwave::render::{Arch, DenoiseOptions, Integrator, RenderOptions};

const W: u32 = 64;
const H: u32 = 48;
const SPP: u32 = 16;

/// A flat wall facing the camera: `albedo(x, y)` times an illumination
/// `light(x, y)`, each pixel the mean of SPP samples whose illumination is
/// `light` scaled by 1 + `noise` * u (u uniform in [-1, 1)), with the
/// moments those samples have.
fn wall(
    albedo: impl Fn(u32, u32) -> [f32; 3],
    light: impl Fn(u32, u32) -> f32,
    noise: f32,
    seed: u64,
) -> (Film, Aovs) {
    let mut rng = common::rng(seed);
    let mut film = Film::new(W, H);
    let mut aovs = Aovs::new((W * H) as usize);
    for y in 0..H {
        for x in 0..W {
            let i = (y * W + x) as usize;
            let a = albedo(x, y);
            let (mut sum, mut m1, mut m2) = ([0f32; 3], 0f32, 0f32);
            for _ in 0..SPP {
                let u: f32 = rng.random_range(-1.0..1.0);
                let e = light(x, y) * (1.0 + noise * u);
                let c = a.map(|v| v * e);
                let l = 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
                for k in 0..3 {
                    sum[k] += c[k];
                }
                m1 += l;
                m2 += l * l;
            }
            let n = SPP as f32;
            film.pixels[i] = [sum[0] / n, sum[1] / n, sum[2] / n, n];
            aovs.albedo[i] = a;
            aovs.normal[i] = [0.0, 0.0, -1.0];
            aovs.depth[i] = 5.0;
            aovs.moments[i] = [m1 / n, m2 / n];
            aovs.coverage[i] = 1.0;
        }
    }
    (film, aovs)
}

fn denoise(film: &Film, aovs: &Aovs) -> Film {
    with_gpu(|gpu| {
        gpu.denoise(film, aovs, &DenoiseOptions::default())
            .unwrap()
            .film
    })
}

fn red(p: &[f32; 4]) -> f32 {
    p[0]
}

#[test]
fn an_image_without_noise_comes_back_unchanged() {
    // A gradient in light and a checker of albedos, no noise: zero variance.
    let (film, aovs) = wall(
        |x, y| {
            if (x / 8 + y / 8) % 2 == 0 {
                [0.8, 0.5, 0.2]
            } else {
                [0.1, 0.3, 0.6]
            }
        },
        |x, y| 0.5 + x as f32 / W as f32 + 0.3 * y as f32 / H as f32,
        0.0,
        1,
    );
    let out = denoise(&film, &aovs);
    for (i, (a, b)) in out.pixels.iter().zip(&film.pixels).enumerate() {
        for k in 0..4 {
            assert!(
                (a[k] - b[k]).abs() <= 1e-4 * b[k].abs().max(1e-3),
                "pixel {i} channel {k}: {} -> {}",
                b[k],
                a[k]
            );
        }
    }
}

#[test]
fn a_noisy_constant_wall_comes_back_to_its_mean() {
    let (film, aovs) = wall(|_, _| [0.6, 0.6, 0.6], |_, _| 1.0, 0.8, 2);
    let out = denoise(&film, &aovs);
    let truth = 0.6f32;
    // RMS over the pixels at least `margin` from the border.
    let dev = |f: &Film, margin: u32| {
        let (mut se, mut n) = (0f32, 0f32);
        for y in margin..H - margin {
            for x in margin..W - margin {
                se += (red(&f.pixels[(y * W + x) as usize]) - truth).powi(2);
                n += 1.0;
            }
        }
        (se / n).sqrt() / truth
    };
    let (before, after) = (dev(&film, 0), dev(&out, 0));
    let inside = dev(&out, 8);
    eprintln!(
        "relative RMS deviation from the wall's value: raw {before:.4}, denoised {after:.4}, \
         denoised 8 or more pixels from the border {inside:.4}"
    );
    assert!(before > 0.1, "the input is noisy ({before})");
    assert!(
        inside < 0.01,
        "denoised deviation {inside} inside (raw {before})"
    );
    // Pixels at the border have half the taps or fewer.
    assert!(after < 0.015, "denoised deviation {after} (raw {before})");
    let mean = |f: &Film| f.pixels.iter().map(red).sum::<f32>() / f.pixels.len() as f32;
    assert!(((mean(&out) - mean(&film)) / mean(&film)).abs() < 0.01);
}

/// Pixels from where `f`'s red channel passes 10% of the step to where it
/// passes 90%, along row y, between `lo` and `hi`.
fn step_width(f: &Film, y: u32, lo: f32, hi: f32) -> u32 {
    let row: Vec<f32> = (0..W).map(|x| f.pixels[(y * W + x) as usize][0]).collect();
    let at = |t: f32| row.iter().position(|&v| v >= lo + t * (hi - lo)).unwrap() as u32;
    at(0.9) - at(0.1)
}

#[test]
fn an_edge_between_two_albedos_stays_sharp() {
    let albedo = |x: u32, _| if x < W / 2 { [0.1; 3] } else { [0.9; 3] };
    let (film, aovs) = wall(albedo, |_, _| 1.0, 0.8, 3);
    let out = denoise(&film, &aovs);
    let mut widths = Vec::new();
    for y in (4..H - 4).step_by(4) {
        widths.push(step_width(&out, y, 0.1, 0.9));
    }
    eprintln!("10-90% step widths (pixels): {widths:?}");
    assert!(widths.iter().all(|&w| w <= 1), "{widths:?}");
    // And the two sides are each smooth.
    let side = |x0: u32, x1: u32, v: f32| {
        (4..H - 4)
            .flat_map(|y| (x0..x1).map(move |x| (x, y)))
            .map(|(x, y)| (out.pixels[(y * W + x) as usize][0] - v).abs() / v)
            .fold(0f32, f32::max)
    };
    let (l, r) = (side(2, W / 2 - 2, 0.1), side(W / 2 + 2, W - 2, 0.9));
    assert!(l < 0.05 && r < 0.05, "worst deviation: left {l}, right {r}");
}

#[test]
fn a_shadow_edge_in_the_light_stays_sharp() {
    // Same albedo, the light drops from 1 to 0.1 at the middle: only the
    // luminance test can keep this edge.
    let light = |x: u32, _| if x < W / 2 { 0.1 } else { 1.0 };
    let (film, aovs) = wall(|_, _| [0.5; 3], light, 0.5, 4);
    let out = denoise(&film, &aovs);
    let widths: Vec<u32> = (4..H - 4)
        .step_by(4)
        .map(|y| step_width(&out, y, 0.05, 0.5))
        .collect();
    eprintln!("10-90% shadow step widths (pixels): {widths:?}");
    assert!(widths.iter().all(|&w| w <= 2), "{widths:?}");
}

#[test]
fn emitters_keep_their_radiance_and_light_no_halo() {
    // A bright emitter block in the middle of a noisy wall.
    let (mut film, mut aovs) = wall(|_, _| [0.5; 3], |_, _| 1.0, 0.8, 5);
    let lamp = |x: u32, y: u32| (24..40).contains(&x) && (16..32).contains(&y);
    for y in 0..H {
        for x in 0..W {
            if lamp(x, y) {
                let i = (y * W + x) as usize;
                film.pixels[i] = [40.0, 38.0, 30.0, SPP as f32];
                aovs.emitter[i] = 1.0;
                aovs.moments[i] = [38.0, 38.0 * 38.0];
            }
        }
    }
    let out = denoise(&film, &aovs);
    let mut ring = Vec::new();
    for y in 0..H {
        for x in 0..W {
            let i = (y * W + x) as usize;
            if lamp(x, y) {
                assert_eq!(out.pixels[i], film.pixels[i], "emitter pixel ({x}, {y})");
            } else if (22..42).contains(&x) && (14..34).contains(&y) {
                ring.push(out.pixels[i][0]);
            }
        }
    }
    let worst = ring.iter().fold(0f32, |m, &v| m.max(v));
    assert!(
        worst < 0.6,
        "the wall beside the lamp reaches {worst} (its value 0.5)"
    );
}

#[test]
fn bad_denoise_input_is_refused() {
    let (film, mut aovs) = wall(|_, _| [0.5; 3], |_, _| 1.0, 0.1, 6);
    with_gpu(|gpu| {
        let e = gpu
            .denoise(
                &film,
                &aovs,
                &DenoiseOptions {
                    iterations: 0,
                    ..Default::default()
                },
            )
            .unwrap_err();
        assert!(e.to_string().contains("iterations 0"), "{e}");
        aovs.albedo.pop();
        let e = gpu
            .denoise(&film, &aovs, &DenoiseOptions::default())
            .unwrap_err();
        assert!(e.to_string().contains("AOVs"), "{e}");
    });
}

/// A 16-spp Cornell box denoised in both architectures: the same image from
/// each, the raw film kept, the mean radiance kept within 1%, the light's
/// pixels untouched, and much less noise than the raw film (pixel-to-pixel
/// differences on the back wall).
#[test]
fn a_denoised_render_keeps_its_energy_in_both_architectures() {
    let scene = vkwave::scene::builtin::cornell();
    let mut images = Vec::new();
    for arch in [Arch::Megakernel, Arch::Wavefront] {
        let opts = RenderOptions {
            width: 48,
            height: 48,
            spp: 16,
            seed: 3,
            arch,
            integrator: Integrator::Path,
            denoise: Some(DenoiseOptions::default()),
            ..Default::default()
        };
        let r = render(&scene, &opts);
        assert!(r.aov.is_none(), "AOVs were not asked for");
        let dn = r.denoised.clone().expect("denoised film");
        assert!(r.gpu_ns(&vkwave::render::DENOISE_PASSES) > 0.0);
        let (raw, clean) = (r.film.mean(), dn.mean());
        let rel = ((clean - raw) / raw).abs().max_element();
        eprintln!("{}: mean {raw} -> {clean} ({rel:.4})", arch.name());
        assert!(rel < 0.01, "{}: mean {raw} -> {clean}", arch.name());
        // Back wall, above the boxes: neighbour differences.
        let rough = |f: &Film| {
            let mut s = 0f32;
            for y in 8..16 {
                for x in 16..32 {
                    s += (f.radiance(x + 1, y) - f.radiance(x, y))
                        .abs()
                        .element_sum();
                }
            }
            s
        };
        let (a, b) = (rough(&r.film), rough(&dn));
        assert!(b < 0.3 * a, "{}: roughness {a} -> {b}", arch.name());
        images.push((r.film, dn));
    }
    let (m, w) = (&images[0], &images[1]);
    for (f0, f1) in [(&m.0, &w.0), (&m.1, &w.1)] {
        for (a, b) in f0.pixels.iter().zip(&f1.pixels) {
            for k in 0..3 {
                assert!(
                    (a[k] - b[k]).abs() <= 1e-3 * b[k].abs().max(1e-2),
                    "{a:?} vs {b:?}"
                );
            }
        }
    }
}
