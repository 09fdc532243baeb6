//! Tier 3 (the binary): glTF files the tests write, rendered through the
//! CLI under validation: lighting of unlit models, empty files, orthographic
//! cameras, vertex colours, uv sets, unlit and blended materials.

use std::path::Path;

mod common;

use common::{assert_fails_cleanly, render_file, stderr, vkwave};

/// A square of half size `half` in the z = 0 plane facing +z: the parts
/// holding it, its POSITION accessor and its index accessor.
fn square_parts(half: f32) -> (common::gltf_builder::Parts, usize, usize) {
    let mut parts = common::gltf_builder::Parts::new();
    let pos = parts.vec3(&[
        [-half, -half, 0.0],
        [half, -half, 0.0],
        [half, half, 0.0],
        [-half, half, 0.0],
    ]);
    let idx = parts.indices(&[0, 1, 2, 0, 2, 3]);
    (parts, pos, idx)
}

/// A glTF file `name` in `dir` of one primitive (`attributes`, `idx`,
/// material 0 when `extra` defines materials), seen by an orthographic
/// camera (xmag = ymag = 1) on the +z axis at `camera_z` (none when None),
/// with `extra` top-level keys.
fn square_file(
    dir: &Path,
    name: &str,
    parts: &common::gltf_builder::Parts,
    attributes: serde_json::Value,
    idx: usize,
    camera_z: Option<f32>,
    extra: serde_json::Value,
) -> std::path::PathBuf {
    use serde_json::json;
    let mut prim = json!({"attributes": attributes, "indices": idx});
    if extra.get("materials").is_some() {
        prim["material"] = json!(0);
    }
    let mut extra = extra;
    let nodes = match camera_z {
        Some(z) => {
            extra["scenes"] = json!([{"nodes": [0, 1]}]);
            extra["cameras"] = json!([{"type": "orthographic",
                "orthographic": {"xmag": 1.0, "ymag": 1.0, "znear": 0.1, "zfar": 100.0}}]);
            json!([{"mesh": 0}, {"camera": 0, "translation": [0.0, 0.0, z]}])
        }
        None => json!([{"mesh": 0}]),
    };
    let d = common::gltf_builder::doc(parts, json!([{"primitives": [prim]}]), nodes, extra);
    common::gltf_builder::write(dir, name, &d, &parts.bin)
}

/// A 2 x 2 square seen by an orthographic camera 3 away, in `material`
/// made KHR_materials_unlit.
fn unlit_square(dir: &Path, name: &str, mut material: serde_json::Value) -> std::path::PathBuf {
    let (parts, pos, idx) = square_parts(1.0);
    material["extensions"] = serde_json::json!({"KHR_materials_unlit": {}});
    let extra = serde_json::json!({
        "extensionsUsed": ["KHR_materials_unlit"],
        "materials": [material]
    });
    let attrs = serde_json::json!({"POSITION": pos});
    square_file(dir, name, &parts, attrs, idx, Some(3.0), extra)
}

/// The material of a white Lambertian (no metal, specularFactor 0).
fn lambert_material(pbr_extra: serde_json::Value) -> serde_json::Value {
    let mut pbr = serde_json::json!({"metallicFactor": 0.0});
    if let serde_json::Value::Object(m) = pbr_extra {
        for (k, v) in m {
            pbr[k] = v;
        }
    }
    serde_json::json!({
        "extensionsUsed": ["KHR_materials_specular"],
        "materials": [{"pbrMetallicRoughness": pbr,
                       "extensions": {"KHR_materials_specular": {"specularFactor": 0.0}}}]
    })
}

/// A glTF with no lights (like most downloadable models) is lit by the
/// built-in studio environment, with a note saying so; `--background 0,0,0`
/// keeps it unlit (black).
#[test]
fn a_model_without_lights_is_lit_by_the_studio() {
    let dir = tempfile::tempdir().unwrap();
    let (parts, pos, idx) = square_parts(1.0);
    let attrs = serde_json::json!({"POSITION": pos});
    let model = square_file(
        dir.path(),
        "unlit.gltf",
        &parts,
        attrs,
        idx,
        None,
        serde_json::json!({}),
    );
    let size = ["--width", "16", "--spp", "16"];
    let (lit, err) = render_file(&model, &dir.path().join("lit.exr"), &size);
    assert!(
        err.contains("has no lights") && err.contains("studio"),
        "{err}"
    );
    // The centre pixel sees the square: the default material (white-ish,
    // rough) under the studio reflects a clearly visible amount.
    let c = lit.get_pixel(8, 8);
    assert!(c[0] > 0.1 && c[0] < 1.5, "centre radiance {c:?}");
    let args = [&size[..], &["--background", "0,0,0"]].concat();
    let (dark, err) = render_file(&model, &dir.path().join("dark.exr"), &args);
    assert!(!err.contains("has no lights"), "{err}");
    assert!(dark
        .pixels()
        .all(|p| p[0] == 0.0 && p[1] == 0.0 && p[2] == 0.0));
}

/// A model whose only emitters light nothing else (here a square whose
/// left half glows, as a sign or a screen does) is lit by the studio too:
/// its base colour shows beside the glow, where it rendered black. The
/// Cornell box, lit by its lamp alone, is not.
#[test]
fn a_model_whose_glow_lights_nothing_is_lit_by_the_studio() {
    use serde_json::json;
    let dir = tempfile::tempdir().unwrap();
    let (mut parts, pos, idx) = square_parts(1.0);
    let uv = parts.floats(&[0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0], "VEC2", 2);
    let glow = [255u8, 255, 255, 255, 0, 0, 0, 255];
    let extra = json!({
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.1, 0.1, 1.0], "metallicFactor": 0.0},
                       "emissiveFactor": [1.0, 1.0, 0.0], "emissiveTexture": {"index": 0}}],
        "images": [{"uri": common::gltf_builder::png_data_uri(2, 1, &glow)}],
        "samplers": [{"magFilter": 9728, "minFilter": 9728}],
        "textures": [{"source": 0, "sampler": 0}],
    });
    let attrs = json!({"POSITION": pos, "TEXCOORD_0": uv});
    let model = square_file(
        dir.path(),
        "sign.gltf",
        &parts,
        attrs,
        idx,
        Some(3.0),
        extra,
    );
    let size = ["--width", "16", "--spp", "16"];
    let (img, err) = render_file(&model, &dir.path().join("sign.exr"), &size);
    assert!(
        err.contains("0 of 1024 rays") && err.contains("studio"),
        "{err}"
    );
    let (glowing, lit) = (img.get_pixel(4, 8), img.get_pixel(12, 8));
    assert!(
        glowing[0] > 0.9 && glowing[2] < 0.2,
        "glowing half {glowing:?}"
    );
    assert!(
        lit[0] > 0.1 && lit[0] > 2.0 * lit[1],
        "lit red half {lit:?}"
    );
    let cornell = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes/cornell.gltf");
    let (_, err) = render_file(&cornell, &dir.path().join("cornell.exr"), &size);
    assert!(!err.contains("studio"), "{err}");
}

/// A valid glTF with no scene renders the background with a warning and
/// exits 0; --strict refuses it and writes nothing.
#[test]
fn an_empty_gltf_renders_the_background_unless_strict() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("empty.gltf");
    std::fs::write(&model, br#"{"asset": {"version": "2.0"}}"#).unwrap();
    let out = dir.path().join("empty.exr");
    let args = |strict: bool| {
        let mut a = vec![
            "render",
            model.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--width",
            "8",
            "--spp",
            "1",
            "--background",
            "0.25,0.5,1",
            "--validate",
        ];
        if strict {
            a.push("--strict");
        }
        a
    };
    let o = vkwave(&args(false));
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("no scene"), "{}", stderr(&o));
    let img = image::open(&out).unwrap().to_rgb32f();
    assert!(img
        .pixels()
        .all(|p| (p[2] - 1.0).abs() < 1e-6 && (p[0] - 0.25).abs() < 1e-6));
    std::fs::remove_file(&out).unwrap();
    assert_fails_cleanly(&args(true), &out, "no geometry");
}

/// An orthographic camera sees a square of half size 0.5 under ymag 1 over
/// the middle half of the image, at any distance, with one depth everywhere
/// on it (rays are parallel).
#[test]
fn orthographic_cameras_render_parallel_rays() {
    let dir = tempfile::tempdir().unwrap();
    let (parts, pos, idx) = square_parts(0.5);
    let attrs = serde_json::json!({"POSITION": pos});
    let model = square_file(
        dir.path(),
        "ortho.gltf",
        &parts,
        attrs,
        idx,
        Some(40.0),
        serde_json::json!({}),
    );
    let out = dir.path().join("ortho.exr");
    let args = [
        "--width",
        "16",
        "--spp",
        "4",
        "--aov",
        "--background",
        "0,0,0",
    ];
    render_file(&model, &out, &args);
    let depth = image::open(dir.path().join("ortho.depth.exr"))
        .unwrap()
        .to_rgb32f();
    for y in 0..16 {
        for x in 0..16 {
            let z = depth.get_pixel(x, y)[0];
            let inside = (4..12).contains(&x) && (4..12).contains(&y);
            if inside {
                assert!((z - 40.0).abs() < 1e-3, "({x}, {y}): depth {z}");
            } else if !(3..13).contains(&x) || !(3..13).contains(&y) {
                assert!(
                    z.is_infinite() || z > 1e6,
                    "({x}, {y}) outside the square: {z}"
                );
            }
        }
    }
}

/// COLOR_0 multiplies the base colour and is interpolated: a white
/// Lambertian square (specularFactor 0) whose left vertices are red and
/// right vertices green, in a uniform white environment, reflects red on
/// the left, green on the right and an even mix in the middle.
#[test]
fn vertex_colors_tint_the_base_colour() {
    let dir = tempfile::tempdir().unwrap();
    let (mut parts, pos, idx) = square_parts(1.0);
    // unorm8 RGBA (normalized), as exporters write it.
    let col = parts.add(
        &[
            255, 0, 0, 255, 0, 255, 0, 255, 0, 255, 0, 255, 255, 0, 0, 255,
        ],
        5121,
        "VEC4",
        4,
    );
    parts.accessors[col]["normalized"] = serde_json::json!(true);
    let attrs = serde_json::json!({"POSITION": pos, "COLOR_0": col});
    let extra = lambert_material(serde_json::json!({}));
    let model = square_file(
        dir.path(),
        "colors.gltf",
        &parts,
        attrs,
        idx,
        Some(3.0),
        extra,
    );
    let args = ["--width", "16", "--spp", "64", "--background", "1,1,1"];
    let (img, _) = render_file(&model, &dir.path().join("colors.exr"), &args);
    let at = |x: u32| img.get_pixel(x, 8).0;
    let (left, mid, right) = (at(0), at(8), at(15));
    // Pixel centres at x = 0.5 and 15.5 of 16: 1/32 from the edges.
    assert!(
        left[0] > 0.85 && left[1] < 0.15 && left[2] < 0.05,
        "left {left:?}"
    );
    assert!(
        right[1] > 0.85 && right[0] < 0.15 && right[2] < 0.05,
        "right {right:?}"
    );
    assert!(
        (mid[0] - mid[1]).abs() < 0.12 && mid[0] > 0.35,
        "middle {mid:?}"
    );
}

/// A textureInfo's texCoord picks the uv set: TEXCOORD_0 and _2 put the
/// whole square on the red texel of a 2 x 1 texture, TEXCOORD_1 and _3 on
/// the green one (sets above 1 reach the GPU's two uv slots through the
/// material's uv_sets).
#[test]
fn every_uv_set_places_the_texture() {
    use common::gltf_builder::png_data_uri;
    let dir = tempfile::tempdir().unwrap();
    let render = |set: u32| {
        let (mut parts, pos, idx) = square_parts(1.0);
        let uv0 = parts.floats(&[0.25, 0.5].repeat(4), "VEC2", 2);
        let uv1 = parts.floats(&[0.75, 0.5].repeat(4), "VEC2", 2);
        let uv2 = parts.floats(&[0.25, 0.5].repeat(4), "VEC2", 2);
        let uv3 = parts.floats(&[0.75, 0.5].repeat(4), "VEC2", 2);
        let attrs = serde_json::json!({"POSITION": pos, "TEXCOORD_0": uv0, "TEXCOORD_1": uv1,
            "TEXCOORD_2": uv2, "TEXCOORD_3": uv3});
        let mut extra = lambert_material(
            serde_json::json!({"baseColorTexture": {"index": 0, "texCoord": set}}),
        );
        extra["images"] =
            serde_json::json!([{"uri": png_data_uri(2, 1, &[255, 0, 0, 255, 0, 255, 0, 255])}]);
        extra["samplers"] = serde_json::json!([{"magFilter": 9728}]);
        extra["textures"] = serde_json::json!([{"source": 0, "sampler": 0}]);
        let name = format!("uv{set}.gltf");
        let model = square_file(dir.path(), &name, &parts, attrs, idx, Some(3.0), extra);
        let args = ["--width", "8", "--spp", "16", "--background", "1,1,1"];
        let (img, err) = render_file(&model, &dir.path().join(format!("uv{set}.exr")), &args);
        assert!(!err.contains("TEXCOORD"), "{err}");
        img.get_pixel(4, 4).0
    };
    for set in [0, 2] {
        let red = render(set);
        assert!(red[0] > 0.85 && red[1] < 0.1, "TEXCOORD_{set}: {red:?}");
    }
    for set in [1, 3] {
        let green = render(set);
        assert!(
            green[1] > 0.85 && green[0] < 0.1,
            "TEXCOORD_{set}: {green:?}"
        );
    }
}

/// KHR_materials_unlit: the base colour is what is seen, whatever the light
/// (none, or a bright white environment), in both architectures.
#[test]
fn unlit_materials_show_their_base_colour() {
    let dir = tempfile::tempdir().unwrap();
    let material = serde_json::json!({
        "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.1, 0.1, 1.0]}
    });
    let model = unlit_square(dir.path(), "unlit.gltf", material);
    for (arch, bg) in [
        ("wavefront", "0,0,0"),
        ("megakernel", "0,0,0"),
        ("wavefront", "4,4,4"),
    ] {
        let args = [
            "--width",
            "8",
            "--spp",
            "4",
            "--arch",
            arch,
            "--background",
            bg,
        ];
        let (img, err) = render_file(&model, &dir.path().join("unlit.exr"), &args);
        assert!(!err.contains("not supported"), "{err}");
        let c = img.get_pixel(4, 4).0;
        let want = [0.8, 0.1, 0.1];
        assert!(
            c.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-5),
            "{arch} under {bg}: {c:?}"
        );
    }
}

/// alphaMode BLEND is stochastic transparency: an unlit red square of alpha
/// 0.25 in front of a blue background averages to a quarter red and three
/// quarters blue.
#[test]
fn blended_surfaces_are_stochastically_transparent() {
    let dir = tempfile::tempdir().unwrap();
    let material = serde_json::json!({
        "alphaMode": "BLEND",
        "pbrMetallicRoughness": {"baseColorFactor": [1.0, 0.0, 0.0, 0.25]}
    });
    let model = unlit_square(dir.path(), "blend.gltf", material);
    for arch in ["wavefront", "megakernel"] {
        let args = [
            "--width",
            "4",
            "--spp",
            "256",
            "--arch",
            arch,
            "--background",
            "0,0,1",
        ];
        let (img, err) = render_file(&model, &dir.path().join("blend.exr"), &args);
        assert!(!err.contains("opaque"), "{err}");
        let n = (img.width() * img.height()) as f32;
        let mean = |c: usize| img.pixels().map(|p| p[c]).sum::<f32>() / n;
        let (r, b) = (mean(0), mean(2));
        assert!(
            (r - 0.25).abs() < 0.03 && (b - 0.75).abs() < 0.03,
            "{arch}: red {r}, blue {b}"
        );
    }
}
