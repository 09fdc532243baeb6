//! The `vkwave` binary as a user runs it: renders that write correct files
//! (under --validate, which fails the run on any message), and bad input that
//! exits non-zero with a clear message and leaves no output file behind.

use std::path::Path;
use std::process::{Command, Output};

fn vkwave(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vkwave"))
        .args(args)
        .env_remove("VKWAVE_DEVICE")
        .output()
        .expect("run vkwave")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn render_cornell_png_under_validation() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cornell.png");
    let o = vkwave(&[
        "render",
        "cornell",
        "-o",
        out.to_str().unwrap(),
        "--width",
        "64",
        "--spp",
        "2",
        "--validate",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        !stderr(&o).contains("vulkan:"),
        "validation messages: {}",
        stderr(&o)
    );
    let img = image::open(&out).unwrap().to_rgb8();
    assert_eq!(
        img.dimensions(),
        (64, 64),
        "height follows the camera's 1:1 aspect"
    );
    let mean: f64 = img
        .pixels()
        .map(|p| p.0.iter().map(|&c| c as f64).sum::<f64>())
        .sum::<f64>()
        / (64.0 * 64.0 * 3.0);
    assert!(
        mean > 10.0 && mean < 200.0,
        "neither black nor washed out: mean {mean}"
    );
}

#[test]
fn render_exr_is_linear_float() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("spheres.exr");
    let o = vkwave(&[
        "render",
        "spheres",
        "-o",
        out.to_str().unwrap(),
        "--width",
        "40",
        "--spp",
        "1",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let img = image::open(&out).unwrap().to_rgb32f();
    assert_eq!(img.dimensions(), (40, 30));
    let max = img.pixels().flat_map(|p| p.0).fold(0.0f32, f32::max);
    assert!(max > 0.05, "has light: {max}");
}

fn assert_fails_cleanly(args: &[&str], out: &Path, needle: &str) {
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

#[test]
fn missing_scene_file_fails_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    assert_fails_cleanly(
        &["render", "no/such/file.gltf", "-o", out.to_str().unwrap()],
        &out,
        "file.gltf",
    );
}

#[test]
fn malformed_gltf_fails_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.gltf");
    std::fs::write(&bad, br#"{"asset": {"version": "2.0"}, "meshes": [{"primitives": []}], "accessors": [{"count": -1}]}"#).unwrap();
    let out = dir.path().join("x.png");
    assert_fails_cleanly(
        &["render", bad.to_str().unwrap(), "-o", out.to_str().unwrap()],
        &out,
        "bad.gltf",
    );
}

#[test]
fn unknown_output_format_fails_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.bmp");
    assert_fails_cleanly(
        &[
            "render",
            "cornell",
            "--width",
            "8",
            "--spp",
            "1",
            "-o",
            out.to_str().unwrap(),
        ],
        &out,
        ".bmp",
    );
}

#[test]
fn unknown_device_lists_the_devices() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    assert_fails_cleanly(
        &[
            "render",
            "cornell",
            "--device",
            "no-such-gpu",
            "-o",
            out.to_str().unwrap(),
        ],
        &out,
        "available",
    );
}

#[test]
fn scenes_and_info_list_what_is_there() {
    let o = vkwave(&["scenes"]);
    assert!(o.status.success());
    let s = String::from_utf8_lossy(&o.stdout);
    for name in ["cornell", "spheres", "heavy"] {
        assert!(s.contains(name), "{s}");
    }
    let o = vkwave(&["info"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(
        s.contains("maxStorageBufferRange") && s.contains('*'),
        "{s}"
    );
}
