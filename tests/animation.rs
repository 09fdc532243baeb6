//! glTF animation (src/scene/gltf/anim.rs, --frame, --frames): the scene of
//! tests/scenes/animated.gltf at several times has each channel's expected
//! value (LINEAR translation, slerped rotation, STEP scale and light,
//! LINEAR morph weights, a CUBICSPLINE camera); animations are picked by
//! index or name; a frame range renders one file per frame in one process
//! (later frames refit the BVH and re-upload what moved), each the same as
//! that frame rendered alone.

mod common;

use common::vkwave;
use glam::Vec3;
use std::path::Path;
use vkwave::scene::{LoadOptions, Scene};

const FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/scenes/animated.gltf");

fn at(time: Option<f32>, animation: Option<&str>) -> vkwave::Result<Scene> {
    Scene::load_with(
        FILE,
        &LoadOptions {
            time,
            animation: animation.map(String::from),
            ..Default::default()
        },
    )
}

/// The centroid and the extent along y of material `m`'s triangles.
fn part(s: &Scene, m: u32) -> (Vec3, f32, f32) {
    let ps: Vec<Vec3> = s
        .triangles
        .iter()
        .filter(|t| t.material == m)
        .flat_map(|t| t.p)
        .collect();
    let c = ps.iter().copied().sum::<Vec3>() / ps.len() as f32;
    let lo = ps.iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
    let hi = ps.iter().map(|p| p.y).fold(f32::NEG_INFINITY, f32::max);
    (c, lo, hi)
}

fn close(a: f32, b: f32, what: &str) {
    assert!(common::close(a, b, 1e-4), "{what}: {a} vs {b}");
}

#[test]
fn channels_play_with_their_interpolation() {
    for (t, red_x, blue_size, lift, eye_z, light_y) in [
        (0.0f32, -1.5f32, 0.8f32, 0.0f32, 8.0f32, 4.0f32),
        (
            0.25,
            -0.75,
            0.8,
            0.2,
            8.0 - 2.0 * (3.0 * 0.0625 - 2.0 * 0.015625),
            4.0,
        ),
        (0.5, 0.0, 1.6, 0.4, 7.0, 6.0),
        (1.0, 1.5, 1.6, 0.8, 6.0, 6.0),
        (3.0, 1.5, 1.6, 0.8, 6.0, 6.0),
    ] {
        let s = at(Some(t), None).unwrap();
        let (red, _, _) = part(&s, 1);
        close(red.x, red_x, &format!("t {t}: red cube x (LINEAR)"));
        let (_, lo, hi) = part(&s, 2);
        close(
            hi - lo,
            blue_size,
            &format!("t {t}: blue cube height (STEP scale)"),
        );
        let (_, _, top) = part(&s, 3);
        close(
            top - 0.01,
            lift,
            &format!("t {t}: green quad's lifted edge (LINEAR weights)"),
        );
        let cam = s.camera.unwrap();
        close(
            cam.eye.z,
            eye_z,
            &format!("t {t}: camera z (CUBICSPLINE, flat tangents)"),
        );
        close(
            s.lights[0].position.y,
            light_y,
            &format!("t {t}: light y (STEP)"),
        );
    }
    // The quarter turn about y, slerped: at 0.5 the cube is turned 45
    // degrees, so its footprint's corner reaches 0.4 sqrt 2 from its axis.
    let s = at(Some(0.5), None).unwrap();
    let reach = s
        .triangles
        .iter()
        .filter(|t| t.material == 2)
        .flat_map(|t| t.p)
        .map(|p| (p - Vec3::new(0.0, p.y, -1.5)).length())
        .fold(0.0f32, f32::max);
    close(
        reach,
        0.8 * 2f32.sqrt(),
        "blue cube's corner at 45 degrees (scale 2)",
    );
    // Without a time: the file's static pose, and a warning.
    let s = at(None, None).unwrap();
    close(part(&s, 1).0.x, -1.5, "static pose");
    assert!(
        s.warnings.iter().any(|w| w.contains("not played")),
        "{:?}",
        s.warnings
    );
    // By name and index; bad picks are errors naming what exists.
    close(
        part(&at(Some(1.0), Some("move")).unwrap(), 1).0.x,
        1.5,
        "by name",
    );
    close(
        part(&at(Some(1.0), Some("0")).unwrap(), 1).0.x,
        1.5,
        "by index",
    );
    let e = at(Some(1.0), Some("walk")).unwrap_err().to_string();
    assert!(
        e.contains("no animation 'walk'") && e.contains("0 'move'"),
        "{e}"
    );
    let e = at(None, Some("move")).unwrap_err().to_string();
    assert!(e.contains("--frame"), "{e}");
    let e = at(Some(f32::NAN), None).unwrap_err().to_string();
    assert!(e.contains("not finite"), "{e}");
    let e = Scene::load_with(
        "cornell",
        &LoadOptions {
            time: Some(0.0),
            ..Default::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("animation"), "{e}");
}

#[test]
fn a_frame_range_renders_each_frame_as_alone() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let pattern = d.join("shot_##.exr");
    let common = ["--width", "48", "--spp", "2", "--fps", "4", "--validate"];
    let mut args = vec![
        "render",
        FILE,
        "--frames",
        "1..3",
        "-o",
        pattern.to_str().unwrap(),
    ];
    args.extend(common);
    let o = vkwave(&args);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{e}");
    assert!(e.contains("3 frames in"), "{e}");
    // Frames after the first move the uploaded scene: a BVH refit.
    assert_eq!(e.matches("BVH refit").count(), 2, "{e}");
    let frames: Vec<_> = (1..=3)
        .map(|f| vkwave::farm::read_exr(&d.join(format!("shot_{f:02}.exr"))).unwrap())
        .collect();
    assert_ne!(frames[0].pixels, frames[2].pixels, "the animation moves");
    // Frame 2 alone, in its own process: the same bits.
    let alone = d.join("alone.exr");
    let mut args = vec![
        "render",
        FILE,
        "--frame",
        "2",
        "-o",
        alone.to_str().unwrap(),
    ];
    args.extend(common);
    let o = vkwave(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        vkwave::farm::read_exr(&alone).unwrap().pixels,
        frames[1].pixels
    );
    // A range needs a pattern; frames need a glTF file.
    let o = vkwave(&[
        "render",
        FILE,
        "--frames",
        "0..1",
        "-o",
        d.join("x.png").to_str().unwrap(),
    ]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("#### pattern"));
    let o = vkwave(&[
        "render",
        "cornell",
        "--frame",
        "1",
        "-o",
        d.join("x.png").to_str().unwrap(),
    ]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("animation"));
    let o = vkwave(&[
        "render",
        FILE,
        "--frames",
        "3..1",
        "-o",
        d.join("x_#.png").to_str().unwrap(),
    ]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("empty"));
    assert!(!Path::new(&d.join("x.png")).exists());
}

/// A material factor animated through KHR_animation_pointer renders its
/// value at each time, in a frame range (frames after the first re-upload
/// what changed) as in frames rendered alone: an unlit quad filling the
/// view, its base colour LINEAR from red at 0 s to blue at 2 s.
#[test]
fn a_pointer_animated_factor_renders_its_value_at_three_times() {
    use common::gltf_builder::{quad_doc, write, Parts};
    use serde_json::json;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut p = Parts::new();
    let times = p.floats(&[0.0, 2.0], "SCALAR", 1);
    let colours = p.floats(&[1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0], "VEC4", 4);
    let mut doc = quad_doc(
        &mut p,
        json!({
            "extensionsUsed": ["KHR_animation_pointer", "KHR_materials_unlit"],
            "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [1.0, 0.0, 0.0, 1.0]},
                "extensions": {"KHR_materials_unlit": {}}}],
            "cameras": [{"type": "orthographic", "orthographic": {"xmag": 0.2, "ymag": 0.2, "znear": 0.1, "zfar": 10.0}}],
            "animations": [{"channels": [{"sampler": 0, "target": {"path": "pointer",
                "extensions": {"KHR_animation_pointer": {"pointer": "/materials/0/pbrMetallicRoughness/baseColorFactor"}}}}],
                "samplers": [{"input": times, "output": colours}]}],
        }),
    );
    doc["meshes"][0]["primitives"][0]["material"] = json!(0);
    doc["nodes"] = json!([{"mesh": 0}, {"camera": 0, "translation": [0.5, 0.5, 2.0]}]);
    doc["scenes"] = json!([{"nodes": [0, 1]}]);
    let file = write(d, "factor.gltf", &doc, &p.bin);
    let file = file.to_str().unwrap();
    let common = [
        "--width",
        "16",
        "--height",
        "16",
        "--spp",
        "1",
        "--fps",
        "1",
        "--validate",
    ];
    let pattern = d.join("f_##.exr");
    let mut args = vec![
        "render",
        file,
        "--frames",
        "0..2",
        "-o",
        pattern.to_str().unwrap(),
    ];
    args.extend(common);
    let o = vkwave(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for (frame, want) in [
        (0, [1.0, 0.0, 0.0]),
        (1, [0.5, 0.0, 0.5]),
        (2, [0.0, 0.0, 1.0]),
    ] {
        let img = vkwave::farm::read_exr(&d.join(format!("f_{frame:02}.exr"))).unwrap();
        let mean = img
            .pixels
            .iter()
            .fold([0.0f32; 3], |a, p| [a[0] + p[0], a[1] + p[1], a[2] + p[2]])
            .map(|c| c / img.pixels.len() as f32);
        assert!(
            mean.iter().zip(want).all(|(m, w)| (m - w).abs() < 1e-3),
            "frame {frame}: mean {mean:?}, expected {want:?}"
        );
        if frame == 1 {
            let alone = d.join("alone.exr");
            let mut args = vec![
                "render",
                file,
                "--frame",
                "1",
                "-o",
                alone.to_str().unwrap(),
            ];
            args.extend(common);
            let o = vkwave(&args);
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            assert_eq!(vkwave::farm::read_exr(&alone).unwrap().pixels, img.pixels);
        }
    }
}
