//! A second Vulkan implementation: Google's SwiftShader (Chromium's, Debian
//! package `chromium`; `.ci/install` installs it), listed before lavapipe.
//! vkwave still picks lavapipe by default, and on SwiftShader (subgroups of
//! 4, 30 storage buffers per stage: the kernels bind at most 15) the path
//! tracer (raw and denoised) and Whitted in both architectures, and
//! radiosity (its solve and its display megakernel), render the Cornell box
//! as lavapipe does, under the validation layers.

mod common;

use std::path::Path;
use std::process::Command;

const SWIFTSHADER_ICD: &str = "/usr/lib/chromium/vk_swiftshader_icd.json";
const LAVAPIPE_ICD: &str = "/usr/share/vulkan/icd.d/lvp_icd.json";

/// vkwave with both implementations listed, SwiftShader first.
fn vkwave_both(args: &[&str]) -> std::process::Output {
    for icd in [SWIFTSHADER_ICD, LAVAPIPE_ICD] {
        assert!(
            Path::new(icd).exists(),
            "{icd} is missing: SwiftShader comes with Debian's chromium package, lavapipe with mesa-vulkan-drivers (bash .ci/install installs both)"
        );
    }
    Command::new(env!("CARGO_BIN_EXE_vkwave"))
        .args(args)
        .env(
            "VK_ICD_FILENAMES",
            format!("{SWIFTSHADER_ICD}:{LAVAPIPE_ICD}"),
        )
        .env_remove("VKWAVE_DEVICE")
        .output()
        .unwrap()
}

fn ok(args: &[&str]) -> String {
    let o = vkwave_both(args);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{args:?}: {err}");
    assert!(
        !err.contains("VUID") && !err.contains("validation"),
        "{args:?}: validation messages: {err}"
    );
    err
}

fn pixels(path: &Path) -> Vec<[f32; 3]> {
    vkwave::farm::read_exr(path).unwrap().pixels
}

#[test]
fn lavapipe_is_the_default_and_swiftshader_renders_the_same_pictures() {
    let o = vkwave_both(&["info"]);
    let info = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success());
    let default = info.lines().find(|l| l.starts_with('*')).unwrap_or("");
    assert!(
        info.contains("SwiftShader") && default.contains("llvmpipe"),
        "both listed, lavapipe the default:\n{info}"
    );
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let err = ok(&[
        "render",
        "cornell",
        "--width",
        "8",
        "--spp",
        "1",
        "-o",
        d.join("default.exr").to_str().unwrap(),
    ]);
    assert!(err.contains("device: llvmpipe"), "{err}");
    // Measured (relative RMSE between the two): wavefront path 4.6e-4 (a
    // few paths sent elsewhere by rounding), megakernel path 4.6e-4,
    // Whitted 1.0e-7 / 5.7e-8, the path tracer denoised (a-trous) 3.4e-4,
    // radiosity 1.5e-5.
    for (integrator, arch, spp, denoise, max_rmse) in [
        ("path", "wavefront", "8", false, 0.01),
        ("whitted", "wavefront", "2", false, 1e-5),
        ("path", "wavefront", "4", true, 0.01),
        ("path", "megakernel", "8", false, 0.01),
        ("whitted", "megakernel", "2", false, 1e-5),
        ("radiosity", "megakernel", "2", false, 1e-3),
    ] {
        let what = format!(
            "{integrator} {arch}{}",
            if denoise { " denoised" } else { "" }
        );
        let mut images = Vec::new();
        for device in ["swiftshader", "llvmpipe"] {
            let out = d.join(format!("{integrator}-{arch}-{denoise}-{device}.exr"));
            let mut args = vec![
                "render",
                "cornell",
                "--device",
                device,
                "--integrator",
                integrator,
                "--arch",
                arch,
                "--width",
                "48",
                "--spp",
                spp,
                "--seed",
                "5",
                "--validate",
                "-o",
                out.to_str().unwrap(),
            ];
            if denoise {
                args.push("--denoise");
            }
            let err = ok(&args);
            assert!(
                err.to_lowercase().contains(&format!("device: {device}")),
                "{err}"
            );
            // No kernel near a minute to compile on either (SwiftShader's
            // megakernel took over 15 before its spec constants were
            // frozen and its shadow rays traced from the main loop; 2 s
            // now). A regression guard, not a speed figure.
            let compiled: Vec<&str> = err.lines().filter(|l| l.starts_with("compiled ")).collect();
            assert!(
                device == "llvmpipe" || !compiled.is_empty(),
                "{what}: SwiftShader (no disk cache) compiles every pipeline: {err}"
            );
            for line in compiled {
                let secs: f64 = line
                    .rsplit(" in ")
                    .next()
                    .and_then(|t| t.trim_end_matches(" s").parse().ok())
                    .unwrap_or_else(|| panic!("{what}: unreadable '{line}'"));
                assert!(secs < 60.0, "{what} on {device}: {line}");
            }
            images.push(pixels(&out));
        }
        // The same seed: the same paths up to float rounding, which sends a
        // few of them elsewhere.
        let (rmse, a, b) = compare(&images[0], &images[1]);
        assert!(b > 0.05, "{what}: lavapipe's image is lit ({b})");
        assert!((a - b).abs() < 0.01 * b, "{what}: means {a} / {b}");
        assert!(
            rmse < max_rmse,
            "{what}: relative RMSE {rmse} between the two"
        );
    }
}

/// lavapipe alone, its vectors `bits` wide (LP_NATIVE_VECTOR_WIDTH): 128
/// gives subgroups of 4, 256 (the default on AVX2) of 8, 512 of 16.
fn lavapipe_at(bits: u32, args: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_vkwave"))
        .args(args)
        .env("VK_ICD_FILENAMES", LAVAPIPE_ICD)
        .env("LP_NATIVE_VECTOR_WIDTH", bits.to_string())
        .env_remove("VKWAVE_DEVICE")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{bits} bits, {args:?}: {err}");
    assert!(
        !err.contains("VUID") && !err.contains("validation"),
        "{bits} bits, {args:?}: validation messages: {err}"
    );
    String::from_utf8_lossy(&o.stdout).into_owned() + &err
}

/// Relative RMSE of `a` against `b`, and their means.
fn compare(a: &[[f32; 3]], b: &[[f32; 3]]) -> (f64, f64, f64) {
    let n = b.len() as f64 * 3.0;
    let mean = |im: &[[f32; 3]]| im.iter().flatten().map(|&x| x as f64).sum::<f64>() / n;
    let se: f64 = a
        .iter()
        .flatten()
        .zip(b.iter().flatten())
        .map(|(&x, &y)| (x as f64 - y as f64).powi(2))
        .sum();
    let (ma, mb) = (mean(a), mean(b));
    ((se / n).sqrt() / mb, ma, mb)
}

#[test]
fn subgroups_of_4_8_and_16_render_the_same_pictures() {
    // The queues' and counters' subgroup arithmetic (ballots over a uvec4:
    // up to 128 lanes), the wavefront's compaction and adaptive sampling's
    // pixel lists, at three subgroup sizes of one implementation. Measured:
    // the same images to the bit (each pixel's samples are summed in the
    // same order whatever the lanes).
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cases: [(&str, &[&str], f64); 3] = [
        (
            "path-wavefront",
            &["--integrator", "path", "--arch", "wavefront", "--spp", "8"],
            0.01,
        ),
        (
            "whitted-megakernel",
            &[
                "--integrator",
                "whitted",
                "--arch",
                "megakernel",
                "--spp",
                "2",
            ],
            1e-5,
        ),
        (
            "path-adaptive",
            &[
                "--integrator",
                "path",
                "--arch",
                "wavefront",
                "--spp",
                "16",
                "--adaptive",
                "0.2",
            ],
            1e-3,
        ),
    ];
    let mut images = std::collections::HashMap::new();
    for bits in [128, 256, 512] {
        let info = lavapipe_at(bits, &["info"]);
        let lanes = bits / 32;
        assert!(
            info.contains(&format!("subgroup size {lanes},")),
            "{bits}-bit vectors: subgroups of {lanes}:\n{info}"
        );
        for (name, args, _) in &cases {
            let out = d.join(format!("{name}-{bits}.exr"));
            let mut all = vec![
                "render",
                "cornell",
                "--width",
                "48",
                "--seed",
                "5",
                "--validate",
            ];
            all.extend_from_slice(args);
            all.extend(["-o", out.to_str().unwrap()]);
            lavapipe_at(bits, &all);
            images.insert((*name, bits), pixels(&out));
        }
    }
    for (name, _, max_rmse) in &cases {
        let reference = &images[&(*name, 256)];
        for bits in [128, 512] {
            let (rmse, a, b) = compare(&images[&(*name, bits)], reference);
            eprintln!("{name}, {bits}-bit vectors against 256: relative RMSE {rmse:.2e}, means {a:.5} / {b:.5}");
            assert!(b > 0.05, "{name}: the image is lit ({b})");
            assert!(
                (a - b).abs() < 0.01 * b,
                "{name}, {bits} bits: means {a} / {b}"
            );
            assert!(
                rmse < *max_rmse,
                "{name}, {bits} bits: relative RMSE {rmse} against 256 bits"
            );
        }
    }
}
