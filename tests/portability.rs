//! A second Vulkan implementation: Google's SwiftShader (Chromium's, Debian
//! package `chromium`; `.ci/install` installs it), listed before lavapipe.
//! vkwave still picks lavapipe by default, and on SwiftShader (subgroups of
//! 4, 30 storage buffers per stage: the kernels bind at most 19) the
//! wavefront path tracer (raw and denoised) and Whitted's wavefront render
//! the Cornell box as lavapipe does, under the validation layers.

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
    // Measured: path 4.6e-4 (a few paths sent elsewhere by rounding),
    // Whitted 1.0e-7, the path tracer denoised (a-trous) 3.4e-4.
    for (integrator, spp, denoise, max_rmse) in [
        ("path", "8", false, 0.01),
        ("whitted", "2", false, 1e-5),
        ("path", "4", true, 0.01),
    ] {
        let mut images = Vec::new();
        for device in ["swiftshader", "llvmpipe"] {
            let out = d.join(format!("{integrator}-{denoise}-{device}.exr"));
            let mut args = vec![
                "render",
                "cornell",
                "--device",
                device,
                "--integrator",
                integrator,
                "--arch",
                "wavefront",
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
            images.push(pixels(&out));
        }
        // The same seed: the same paths up to float rounding, which sends a
        // few of them elsewhere.
        let n = images[1].len() as f64 * 3.0;
        let mean = |im: &[[f32; 3]]| im.iter().flatten().map(|&x| x as f64).sum::<f64>() / n;
        let (a, b) = (mean(&images[0]), mean(&images[1]));
        let se = images[0]
            .iter()
            .flatten()
            .zip(images[1].iter().flatten())
            .map(|(&x, &y)| (x as f64 - y as f64).powi(2))
            .sum::<f64>();
        let rmse = (se / n).sqrt() / b;
        assert!(b > 0.05, "{integrator}: lavapipe's image is lit ({b})");
        assert!((a - b).abs() < 0.01 * b, "{integrator}: means {a} / {b}");
        assert!(
            rmse < max_rmse,
            "{integrator}: relative RMSE {rmse} between the two"
        );
    }
}
