//! The neural denoiser (src/render/neural.rs): the shaders against the CPU
//! reference of the same network, its effect on a render, the weight file's
//! errors, and the constants GLSL and Rust share.

mod common;

use common::render;
use vkwave::film::Film;
use vkwave::render::{
    DenoiseMethod, DenoiseOptions, Integrator, Network, RenderOptions, NEURAL_PASSES,
};

fn neural() -> Option<DenoiseOptions> {
    Some(DenoiseOptions {
        method: DenoiseMethod::Neural,
        ..Default::default()
    })
}

/// A path-traced Cornell box with AOVs, and its neural denoising on the
/// device.
fn cornell(width: u32, height: u32, spp: u32, seed: u32) -> vkwave::render::RenderReport {
    let opts = RenderOptions {
        width,
        height,
        spp,
        seed,
        integrator: Integrator::Path,
        aov: true,
        denoise: neural(),
        ..Default::default()
    };
    render(&vkwave::scene::builtin::cornell(), &opts)
}

#[test]
fn the_shaders_compute_the_cpu_network() {
    // Odd sizes: every pooling level has a ragged edge (27 -> 14 -> 7 -> 4).
    let r = cornell(27, 21, 4, 5);
    assert!(r.gpu_ns(&NEURAL_PASSES) > 0.0, "the neural passes ran");
    let gpu = r.denoised.clone().unwrap();
    let cpu = Network::builtin()
        .unwrap()
        .denoise_cpu(&r.film, r.aov.as_ref().unwrap());
    let mut worst = 0f32;
    let mut changed = 0;
    for (i, (g, c)) in gpu.pixels.iter().zip(&cpu.pixels).enumerate() {
        assert_eq!(g[3], c[3], "pixel {i}: sample count");
        for k in 0..3 {
            let e = (g[k] - c[k]).abs() / c[k].abs().max(1.0);
            worst = worst.max(e);
            assert!(
                e <= 1e-3,
                "pixel {i} channel {k}: device {} CPU {}",
                g[k],
                c[k]
            );
        }
        if (g[0] - r.film.pixels[i][0]).abs() > 1e-4 {
            changed += 1;
        }
    }
    eprintln!("largest relative difference {worst:e}; {changed} pixels changed");
    assert!(
        changed > gpu.pixels.len() / 2,
        "the network changed most pixels"
    );
}

/// Relative RMSE of `f` against `reference` over the pixels whose samples
/// never saw the lamp (which keeps its radiance and would dominate).
fn rel_rmse(f: &Film, reference: &Film, lamp: &[f32]) -> f64 {
    let (mut se, mut sum, mut n) = (0f64, 0f64, 0usize);
    for ((p, q), &e) in f.pixels.iter().zip(&reference.pixels).zip(lamp) {
        if e > 0.0 {
            continue;
        }
        for k in 0..3 {
            se += ((p[k] - q[k]) as f64).powi(2);
            sum += q[k] as f64;
        }
        n += 3;
    }
    (se / n as f64).sqrt() / (sum / n as f64)
}

#[test]
fn the_network_brings_a_noisy_render_closer_to_a_converged_one() {
    let (w, h) = (64, 64);
    let reference = render(
        &vkwave::scene::builtin::cornell(),
        &RenderOptions {
            width: w,
            height: h,
            spp: 256,
            seed: 11,
            integrator: Integrator::Path,
            ..Default::default()
        },
    );
    let noisy = cornell(w, h, 8, 3);
    let lamp = &noisy.aov.as_ref().unwrap().emitter;
    let raw = rel_rmse(&noisy.film, &reference.film, lamp);
    let dn = noisy.denoised.as_ref().unwrap();
    let clean = rel_rmse(dn, &reference.film, lamp);
    eprintln!("8 spp: raw {raw:.4}, neural {clean:.4} (against 256 spp)");
    assert!(clean < 0.5 * raw, "raw {raw:.4}, neural {clean:.4}");
    // Its energy: the image mean stays within 3 % of the raw one.
    let (a, b) = (noisy.film.mean(), dn.mean());
    let rel = ((b - a) / a).abs().max_element();
    assert!(rel < 0.03, "mean {a} -> {b}");
    // The lamp's pixels keep their radiance.
    for (i, &e) in lamp.iter().enumerate() {
        if e > 0.0 {
            assert_eq!(dn.pixels[i], noisy.film.pixels[i], "lamp pixel {i}");
        }
    }
}

#[test]
fn a_broken_weight_file_is_a_named_error() {
    let good = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/shaders/denoise/unet.vkwn"
    ))
    .unwrap();
    assert!(Network::parse(&good, "w").is_ok());
    let err = |bytes: &[u8]| Network::parse(bytes, "test.vkwn").unwrap_err().to_string();
    assert!(err(b"PK\x03\x04").contains("no VKWN magic"));
    let e = err(&good[..good.len() - 2]);
    assert!(e.contains("test.vkwn") && e.contains("layer 13"), "{e}");
    let mut v2 = good.clone();
    v2[4] = 2;
    assert!(err(&v2).contains("version 2"));
    // Layer 0 says 12 inputs.
    let mut shape = good.clone();
    shape[12] = 12;
    let e = err(&shape);
    assert!(e.contains("layer 0 is 12 -> 16"), "{e}");
    // A NaN among layer 0's weights (its first weight at byte 24).
    let mut nan = good.clone();
    nan[24..28].copy_from_slice(&f32::NAN.to_le_bytes());
    let e = err(&nan);
    assert!(e.contains("layer 0 weight 0 is NaN"), "{e}");
    let mut long = good;
    long.push(0);
    assert!(err(&long).contains("1 bytes after the last layer"));
}

#[test]
fn glsl_and_rust_share_the_constants() {
    let glsl = include_str!("../shaders/denoise/neural.glsl");
    let define = |name: &str| -> f32 {
        glsl.lines()
            .find_map(|l| {
                let mut w = l.split_whitespace();
                (w.next() == Some("#define") && w.next() == Some(name))
                    .then(|| w.next().unwrap().trim_end_matches('u').parse().unwrap())
            })
            .unwrap_or_else(|| panic!("#define {name} in neural.glsl"))
    };
    assert_eq!(define("NN_MIN_ALBEDO"), vkwave::render::NEURAL_MIN_ALBEDO);
    use vkwave::gpu_types::{NEURAL_FIRST, NEURAL_RELU, NEURAL_UPSAMPLE};
    assert_eq!(define("NN_UPSAMPLE"), NEURAL_UPSAMPLE as f32);
    assert_eq!(define("NN_FIRST"), NEURAL_FIRST as f32);
    assert_eq!(define("NN_RELU"), NEURAL_RELU as f32);
    let block = define("NN_BLOCK") as usize;
    // Every layer's outputs but the last are whole blocks (the last, 3
    // channels, is padded).
    for (l, (_, out)) in vkwave::render::neural_architecture().iter().enumerate() {
        assert!(out % block == 0 || l == 13, "layer {l}: {out} outputs");
    }
    let train = include_str!("denoiser/train.py");
    assert!(train.contains("MIN_ALBEDO = 0.02"));
    assert!(train.contains("LEVELS = (16, 32, 48, 64)"));
    assert!(train.contains("FEATURES = 11"));
}
