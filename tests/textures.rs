//! Textures end to end: glTF images and samplers, sRGB decoding,
//! KHR_texture_transform, normal maps with given and generated (MikkTSpace)
//! tangents, and alphaMode MASK cut-outs for camera and shadow rays. The
//! first-hit AOVs (albedo, shading normal) show what the shaders computed.

mod common;

use common::gltf_builder::{doc, glb, png_bytes, png_data_uri, write, Parts};
use glam::{Vec2, Vec3, Vec4};
use serde_json::{json, Value};
use vkwave::film::Aovs;
use vkwave::render::{Integrator, RenderOptions, RenderReport};
use vkwave::scene::{Camera, Image, Light, LightKind, Material, Scene, TextureRef, Triangle};

const SIZE: u32 = 32;

fn render(scene: &Scene, integrator: Integrator) -> RenderReport {
    common::render(
        scene,
        &RenderOptions {
            width: SIZE,
            height: SIZE,
            spp: 4,
            integrator,
            aov: true,
            ..Default::default()
        },
    )
}

fn aov_at(a: &Aovs, x: u32, y: u32) -> (Vec3, Vec3) {
    let i = (y * SIZE + x) as usize;
    (Vec3::from(a.albedo[i]), Vec3::from(a.normal[i]))
}

/// A glTF file with one quad facing +z (x, y in [-1, 1]; uv (0, 0) at the
/// top-left vertex, v down the image), a camera on +z that it fills, and
/// `material` with `images` (each a 1-D list of RGBA8 rows) as data URIs.
fn quad_gltf(
    dir: &std::path::Path,
    material: Value,
    images: &[(u32, u32, Vec<u8>)],
    tangents: bool,
    sampler: Value,
) -> Scene {
    let (d, bin) = quad_doc(material, images, tangents, sampler);
    let path = write(dir, "quad.gltf", &d, &bin);
    Scene::load(path.to_str().unwrap()).unwrap()
}

fn quad_doc(
    material: Value,
    images: &[(u32, u32, Vec<u8>)],
    tangents: bool,
    sampler: Value,
) -> (Value, Vec<u8>) {
    let mut p = Parts::new();
    let pos = p.vec3(&[
        [-1.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
        [1.0, -1.0, 0.0],
        [-1.0, -1.0, 0.0],
    ]);
    let nrm = p.vec3(&[[0.0, 0.0, 1.0]; 4]);
    let uv = p.floats(&[0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0], "VEC2", 2);
    // TEXCOORD_1 is TEXCOORD_0 mirrored in u and halved in v: uv1(uv).
    let uv1 = p.floats(&[1.0, 0.25, 0.0, 0.25, 0.0, 0.75, 1.0, 0.75], "VEC2", 2);
    let idx = p.indices(&[0, 3, 2, 0, 2, 1]);
    let mut attributes =
        json!({"POSITION": pos, "NORMAL": nrm, "TEXCOORD_0": uv, "TEXCOORD_1": uv1});
    if tangents {
        let t = p.floats(&[1.0, 0.0, 0.0, 1.0].repeat(4), "VEC4", 4);
        attributes["TANGENT"] = json!(t);
    }
    let meshes =
        json!([{"primitives": [{"attributes": attributes, "indices": idx, "material": 0}]}]);
    let nodes = json!([{"mesh": 0}, {"camera": 0, "translation": [0.0, 0.0, 3.0]}]);
    let extra = json!({
        "scenes": [{"nodes": [0, 1]}],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 30f32.to_radians(), "znear": 0.1, "aspectRatio": 1.0}}],
        "materials": [material],
        "images": images.iter().map(|(w, h, px)| json!({"uri": png_data_uri(*w, *h, px)})).collect::<Vec<_>>(),
        "samplers": [sampler],
        "textures": (0..images.len()).map(|i| json!({"source": i, "sampler": 0})).collect::<Vec<_>>(),
    });
    (doc(&p, meshes, nodes, extra), p.bin)
}

const NEAREST_REPEAT: &str =
    r#"{"magFilter": 9728, "minFilter": 9728, "wrapS": 10497, "wrapT": 10497}"#;

fn checker() -> (u32, u32, Vec<u8>) {
    // red, green / blue, mid grey (sRGB 128 -> linear 0.2158)
    (
        2,
        2,
        vec![
            255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 128, 128, 128, 255,
        ],
    )
}

#[test]
fn base_colour_texture_is_srgb_decoded_and_placed_by_uv() {
    let dir = tempfile::tempdir().unwrap();
    let material = json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}});
    let sampler: Value = serde_json::from_str(NEAREST_REPEAT).unwrap();
    let scene = quad_gltf(dir.path(), material, &[checker()], false, sampler);
    assert_eq!(scene.images.len(), 1);
    let r = render(&scene, Integrator::Whitted);
    let a = r.aov.as_ref().unwrap();
    let grey = 0.2158;
    for (x, y, want) in [
        (8, 8, Vec3::X),
        (24, 8, Vec3::Y),
        (8, 24, Vec3::Z),
        (24, 24, Vec3::splat(grey)),
    ] {
        let (albedo, _) = aov_at(a, x, y);
        assert!(
            common::close3(albedo, want, 0.01),
            "pixel ({x}, {y}): albedo {albedo}, expected {want}"
        );
    }
}

/// The same textured quad as a .glb whose image lives in a buffer view, and
/// with the image in an external file.
#[test]
fn glb_and_external_images_load_like_data_uris() {
    let dir = tempfile::tempdir().unwrap();
    let material = json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}});
    let sampler: Value = serde_json::from_str(NEAREST_REPEAT).unwrap();
    let reference = quad_gltf(
        dir.path(),
        material.clone(),
        &[checker()],
        false,
        sampler.clone(),
    );
    let (mut d, mut bin) = quad_doc(material, &[checker()], false, sampler);
    let (w, h, px) = checker();
    let png = png_bytes(w, h, &px);
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let view = d["bufferViews"].as_array().unwrap().len();
    d["bufferViews"]
        .as_array_mut()
        .unwrap()
        .push(json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": png.len()}));
    bin.extend_from_slice(&png);
    d["images"] = json!([{"bufferView": view, "mimeType": "image/png"}]);
    d["buffers"] = json!([{"byteLength": bin.len()}]);
    let path = dir.path().join("quad.glb");
    std::fs::write(&path, glb(&d, &bin)).unwrap();
    let scene = Scene::load(path.to_str().unwrap()).unwrap();
    assert_eq!(scene.images, reference.images);
    assert_eq!(scene.triangles, reference.triangles);
    // And as an external file beside the .gltf.
    std::fs::write(dir.path().join("checker.png"), &png).unwrap();
    let (mut d, bin) = quad_doc(
        json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}),
        &[checker()],
        false,
        serde_json::from_str(NEAREST_REPEAT).unwrap(),
    );
    d["images"] = json!([{"uri": "checker.png"}]);
    let path = write(dir.path(), "external.gltf", &d, &bin);
    let scene = Scene::load(path.to_str().unwrap()).unwrap();
    assert_eq!(scene.images[0].rgba8, reference.images[0].rgba8);
}

#[test]
fn texture_transform_offsets_and_wraps() {
    let dir = tempfile::tempdir().unwrap();
    let material = json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0,
        "extensions": {"KHR_texture_transform": {"offset": [0.5, 0.0]}}}}});
    let sampler: Value = serde_json::from_str(NEAREST_REPEAT).unwrap();
    let scene = quad_gltf(dir.path(), material, &[checker()], false, sampler);
    let r = render(&scene, Integrator::Whitted);
    let a = r.aov.as_ref().unwrap();
    // Shifted half a texture to the right in uv: the columns swap (repeat).
    assert!(common::close3(aov_at(a, 8, 8).0, Vec3::Y, 0.01));
    assert!(common::close3(aov_at(a, 24, 8).0, Vec3::X, 0.01));
}

/// TEXCOORD_1 of quad_doc's quad at its TEXCOORD_0 `uv`.
fn uv1(uv: Vec2) -> Vec2 {
    Vec2::new(1.0 - uv.x, 0.25 + 0.5 * uv.y)
}

/// The texture coordinates (TEXCOORD_0) seen at image point (x, y) in
/// pixels: the camera 3 from the quad with a 30-degree field of view sees
/// x, y in +-3 tan 15 degrees; uv (0, 0) is the quad's top-left corner.
fn uv_at(x: f32, y: f32) -> Vec2 {
    let half = 3.0 * 15f32.to_radians().tan();
    let world = |p: f32| (2.0 * p / SIZE as f32 - 1.0) * half;
    Vec2::new((world(x) + 1.0) / 2.0, (1.0 + world(y)) / 2.0)
}

/// Base colour and emission textures under KHR_texture_transform, each
/// with a transform of its own (offset, rotation, scale, all three with the
/// texCoord override to TEXCOORD_1), against the texel a CPU sample of the
/// same 4 x 4 image picks through the spec's matrix: the albedo AOV shows
/// the base colour, the beauty (no lights, a black background) the
/// emission. Only pixels whose footprint, a quarter pixel wider on each
/// side, falls in one texel count.
#[test]
fn transformed_base_colour_and_emission_sample_where_the_cpu_does() {
    let dir = tempfile::tempdir().unwrap();
    let texels: Vec<[u8; 4]> = (0..16u8)
        .map(|i| [40 + 13 * i, 250 - 11 * i, (i % 4) * 60 + 20, 255])
        .collect();
    let image = (4, 4, texels.concat());
    let decode = |c: u8| {
        let c = c as f32 / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    let quarter = std::f32::consts::FRAC_PI_4;
    let cases = [
        json!({"offset": [0.3, -0.2]}),
        json!({"rotation": quarter}),
        json!({"scale": [1.5, 0.75]}),
        json!({"offset": [0.1, 0.6], "rotation": -0.4, "scale": [1.25, 2.0], "texCoord": 1}),
    ];
    // The emission takes the next case's transform, so the two slots differ.
    for (i, base_tt) in cases.iter().enumerate() {
        let emit_tt = &cases[(i + 1) % cases.len()];
        let material = json!({
            "pbrMetallicRoughness": {"baseColorTexture": {"index": 0,
                "extensions": {"KHR_texture_transform": base_tt}}},
            "emissiveTexture": {"index": 0, "extensions": {"KHR_texture_transform": emit_tt}},
            "emissiveFactor": [1.0, 1.0, 1.0],
        });
        let sampler: Value = serde_json::from_str(NEAREST_REPEAT).unwrap();
        let scene = quad_gltf(
            dir.path(),
            material,
            std::slice::from_ref(&image),
            false,
            sampler,
        );
        let r = render(&scene, Integrator::Whitted);
        let a = r.aov.as_ref().unwrap();
        // The texel index the spec's transform picks at image point (x, y).
        let texel = |tt: &Value, x: f32, y: f32| {
            let f = |k: &str, i: usize, d: f32| {
                tt[k]
                    .get(i)
                    .and_then(|v| v.as_f64())
                    .map_or(d, |v| v as f32)
            };
            let mut uv = uv_at(x, y);
            if tt.get("texCoord").is_some() {
                uv = uv1(uv);
            }
            let (sin, cos) = tt["rotation"].as_f64().unwrap_or(0.0).sin_cos();
            let (sin, cos) = (sin as f32, cos as f32);
            let (su, sv) = (f("scale", 0, 1.0) * uv.x, f("scale", 1, 1.0) * uv.y);
            let s = cos * su + sin * sv + f("offset", 0, 0.0);
            let t = -sin * su + cos * sv + f("offset", 1, 0.0);
            let wrap = |c: f32| (c * 4.0).floor().rem_euclid(4.0) as usize;
            wrap(s) + 4 * wrap(t)
        };
        let mut checked = [0; 2];
        for y in 0..SIZE {
            for x in 0..SIZE {
                let (fx, fy) = (x as f32, y as f32);
                for (slot, tt) in [base_tt, emit_tt].into_iter().enumerate() {
                    let corners = [
                        (-0.25, -0.25),
                        (1.25, -0.25),
                        (-0.25, 1.25),
                        (1.25, 1.25),
                        (0.5, 0.5),
                    ]
                    .map(|(dx, dy)| texel(tt, fx + dx, fy + dy));
                    if corners.iter().any(|&c| c != corners[0]) {
                        continue;
                    }
                    let px = texels[corners[0]];
                    let want = Vec3::new(decode(px[0]), decode(px[1]), decode(px[2]));
                    let got = if slot == 0 {
                        aov_at(a, x, y).0
                    } else {
                        r.film.radiance(x, y)
                    };
                    assert!(
                        common::close3(got, want, 0.01),
                        "case {i}, {} at pixel ({x}, {y}): {got}, the CPU's texel {} is {want}",
                        ["base colour", "emission"][slot],
                        corners[0]
                    );
                    checked[slot] += 1;
                }
            }
        }
        assert!(
            checked.iter().all(|&n| n > 200),
            "case {i}: pixels checked {checked:?}"
        );
    }
}

fn normal_texel(n: Vec3) -> Vec<u8> {
    let c = (n.normalize() * 0.5 + 0.5) * 255.0;
    vec![c.x.round() as u8, c.y.round() as u8, c.z.round() as u8, 255]
}

/// The shading normal at the centre of the quad whose normal map is one texel
/// holding tangent-space normal `ts`, with the normal texture's `extra`
/// properties (scale, KHR_texture_transform), tangents given or generated.
fn mapped_normal(dir: &std::path::Path, ts: Vec3, extra: Value, tangents: bool) -> Vec3 {
    let sampler: Value = serde_json::from_str(NEAREST_REPEAT).unwrap();
    let mut normal_texture = json!({"index": 0});
    normal_texture
        .as_object_mut()
        .unwrap()
        .extend(extra.as_object().unwrap().clone());
    let material = json!({ "normalTexture": normal_texture });
    let scene = quad_gltf(
        dir,
        material,
        &[(1, 1, normal_texel(ts))],
        tangents,
        sampler,
    );
    assert!(
        scene.triangles.iter().all(|t| t.tangent[0].w != 0.0),
        "tangents given or generated"
    );
    let r = render(&scene, Integrator::Path);
    aov_at(r.aov.as_ref().unwrap(), 16, 16).1
}

/// The shading normal AOV of a quad whose normal map holds one tangent-space
/// normal: +X of the map is +u (world +x), +Y is up the image (world +y).
#[test]
fn normal_maps_tilt_the_shading_normal_with_given_and_generated_tangents() {
    let dir = tempfile::tempdir().unwrap();
    for tangents in [true, false] {
        for (ts, scale, world) in [
            (Vec3::new(0.6, 0.0, 0.8), 1.0, Vec3::new(0.6, 0.0, 0.8)),
            (Vec3::new(0.0, 0.6, 0.8), 1.0, Vec3::new(0.0, 0.6, 0.8)),
            (
                Vec3::new(0.6, 0.0, 0.8),
                0.5,
                Vec3::new(0.3, 0.0, 0.8).normalize(),
            ),
        ] {
            let n = mapped_normal(dir.path(), ts, json!({ "scale": scale }), tangents);
            assert!(
                common::close3(n, world, 0.02),
                "tangents given {tangents}, map {ts}, scale {scale}: shading normal {n}, expected {world}"
            );
        }
    }
}

/// A normal texture under KHR_texture_transform: the tangent frame turns
/// with the texture (as the Khronos Sample Renderer does since its TBN fix),
/// so the bumps stay bumps. Rotating the uvs by 90 degrees puts the map's +x
/// (increasing s) along increasing v, which is world -y on this quad; a
/// mirrored s puts it along world -x; scale and offset alone change nothing.
#[test]
fn normal_maps_follow_the_texture_transform() {
    let dir = tempfile::tempdir().unwrap();
    let quarter = std::f32::consts::FRAC_PI_2;
    let x = Vec3::new(0.6, 0.0, 0.8);
    let y = Vec3::new(0.0, 0.6, 0.8);
    for tangents in [true, false] {
        for (ts, tt, world) in [
            (x, json!({"rotation": quarter}), Vec3::new(0.0, -0.6, 0.8)),
            (y, json!({"rotation": quarter}), Vec3::new(0.6, 0.0, 0.8)),
            (x, json!({"scale": [-1.0, 1.0]}), Vec3::new(-0.6, 0.0, 0.8)),
            (y, json!({"scale": [1.0, -1.0]}), Vec3::new(0.0, -0.6, 0.8)),
            (x, json!({"scale": [3.0, 2.0], "offset": [0.3, 0.1]}), x),
        ] {
            let extra = json!({"extensions": {"KHR_texture_transform": tt.clone()}});
            let n = mapped_normal(dir.path(), ts, extra, tangents);
            assert!(
                common::close3(n, world, 0.02),
                "tangents given {tangents}, map {ts}, transform {tt}: shading normal {n}, expected {world}"
            );
        }
    }
}

fn quad(centre: Vec3, half: f32, material: u32, up: bool) -> Vec<Triangle> {
    let c = |dx: f32, dz: f32| centre + Vec3::new(dx * half, 0.0, dz * half);
    let (a, b, cc, d) = (c(-1.0, -1.0), c(1.0, -1.0), c(1.0, 1.0), c(-1.0, 1.0));
    let uv = |p: Vec3| Vec2::new((p.x - centre.x) / (2.0 * half) + 0.5, 0.5);
    let tri = |p: [Vec3; 3]| Triangle {
        uv: p.map(uv),
        tangent: [Vec4::ZERO; 3],
        ..Triangle::flat(p, material)
    };
    if up {
        vec![tri([a, cc, b]), tri([a, d, cc])]
    } else {
        vec![tri([a, b, cc]), tri([a, cc, d])]
    }
}

/// A black, alpha-masked quad whose left half (alpha 0) is cut out hangs
/// between a point light and a white floor. Seen from below the quad, the
/// floor is lit where the shadow rays pass the cut-out and dark under the
/// opaque half; seen from above, camera rays pass the cut-out too.
#[test]
fn alpha_masked_quads_let_camera_and_shadow_rays_through() {
    let image = Image {
        name: "half".into(),
        width: 2,
        height: 1,
        rgba8: vec![0, 0, 0, 0, 0, 0, 0, 255],
    };
    let mask = Material {
        alpha_cutoff: Some(0.5),
        base_color_texture: Some(TextureRef {
            nearest: true,
            ..TextureRef::new(0)
        }),
        ..Material::lambert("mask", Vec3::ONE)
    };
    let mut triangles = quad(Vec3::ZERO, 50.0, 0, true);
    triangles.extend(quad(Vec3::new(0.0, 1.0, 0.0), 1.0, 1, false));
    let scene_from = |eye_y: f32| Scene {
        name: "mask".into(),
        camera: Some(Camera {
            eye: Vec3::new(0.0, eye_y, 0.0),
            target: Vec3::new(0.0, 0.0, 0.0001),
            up: Vec3::Z,
            yfov: 60f32.to_radians(),
            aspect: Some(1.0),
            ortho: None,
        }),
        triangles: triangles.clone(),
        materials: vec![Material::lambert("floor", Vec3::ONE), mask.clone()],
        images: vec![image.clone()],
        lights: vec![Light {
            kind: LightKind::Point,
            position: Vec3::new(0.0, 3.0, 0.0),
            direction: Vec3::ZERO,
            intensity: Vec3::splat(10.0),
            range: None,
        }],
        ..Default::default()
    };
    for integrator in [Integrator::Whitted, Integrator::Path] {
        // Below the quad: only shadow rays meet it.
        let r = render(&scene_from(0.5), integrator);
        let w = r.film.width;
        let (mut left, mut right) = (0.0, 0.0);
        for y in 8..24 {
            for x in 0..w {
                let l = r.film.radiance(x, y).x;
                // Image x grows towards world -x for this camera (right = towards x up).
                let world_x_positive = x < w / 2;
                if world_x_positive {
                    right += l;
                } else {
                    left += l;
                }
            }
        }
        // Lit floor: I cos / (pi d^2) = 10 / (9 pi) = 0.35 per pixel.
        assert!(
            left > 0.3 * 16.0 * 16.0 && right < 0.02 * left,
            "{}: floor under the cut-out {left}, under the opaque half {right}",
            integrator.name()
        );
        // Above the quad: camera rays see the floor's albedo through the cut-out.
        let r = render(&scene_from(3.0), integrator);
        let a = r.aov.as_ref().unwrap();
        let through = aov_at(a, 20, 16).0;
        let opaque = aov_at(a, 11, 16).0;
        assert!(
            common::close3(through, Vec3::ONE, 1e-3),
            "through the cut-out: albedo {through}"
        );
        assert!(
            common::close3(opaque, Vec3::ZERO, 1e-3),
            "on the opaque half: albedo {opaque}"
        );
    }
}

/// An image whose bytes do not decode (a damaged PNG, a format nothing
/// names), or that lies in a buffer with no data, is left out with a warning
/// naming it, and its textures with it: the material keeps its factors, as
/// viewers do. A data URI that is not one is still an error.
#[test]
fn an_undecodable_image_is_a_warning_and_its_textures_are_dropped() {
    let dir = tempfile::tempdir().unwrap();
    let material = json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0},
        "baseColorFactor": [0.5, 0.25, 1.0, 1.0]}});
    let sampler: Value = serde_json::from_str(NEAREST_REPEAT).unwrap();
    let (mut d, bin) = quad_doc(material, &[checker()], false, sampler);
    let views = d["bufferViews"].as_array().unwrap().len();
    d["buffers"]
        .as_array_mut()
        .unwrap()
        .push(json!({"byteLength": 16}));
    d["bufferViews"]
        .as_array_mut()
        .unwrap()
        .push(json!({"buffer": 1, "byteLength": 16}));
    for (name, image, said) in [
        (
            "png",
            json!({"uri": "data:image/png;base64,bm90IGEgcG5n"}),
            "does not decode",
        ),
        (
            "unknown",
            json!({"uri": "data:application/octet-stream;base64,bm90IGEgcG5n"}),
            "does not decode",
        ),
        (
            "absent",
            json!({"bufferView": views, "mimeType": "image/png"}),
            "no uri",
        ),
    ] {
        d["images"] = json!([image]);
        let path = write(dir.path(), &format!("{name}.gltf"), &d, &bin);
        let s = Scene::load(path.to_str().unwrap()).expect("loads with a warning");
        assert!(
            s.warnings
                .iter()
                .any(|w| w.contains("images[0]") && w.contains(said) && w.contains("ignored")),
            "{name}: {:?}",
            s.warnings
        );
        let m = &s.materials[0];
        assert!(m.base_color_texture.is_none(), "{name}: the texture stays");
        assert_eq!(m.base_color, Vec4::new(0.5, 0.25, 1.0, 1.0));
    }
    d["images"] = json!([{"uri": "data:image/png;base64"}]);
    let path = write(dir.path(), "broken.gltf", &d, &bin);
    let e = Scene::load(path.to_str().unwrap())
        .expect_err("must be refused")
        .to_string();
    assert!(e.contains("broken.gltf") && e.contains("images[0]"), "{e}");
}

/// A 2 x 2 lossless WebP of `rgba`, as a data URI.
fn webp_data_uri(rgba: &[u8]) -> String {
    use base64::Engine as _;
    let mut bytes = Vec::new();
    image::codecs::webp::WebPEncoder::new_lossless(&mut bytes)
        .encode(rgba, 2, 2, image::ExtendedColorType::Rgba8)
        .unwrap();
    format!(
        "data:image/webp;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&bytes)
    )
}

/// The quad's base colour texture 0 with `images` and `texture` replacing
/// the document's: the scene, and the albedo seen at the top-left quarter.
fn albedo_with_texture(images: Value, texture: Value) -> (Scene, Vec3) {
    let dir = tempfile::tempdir().unwrap();
    let material = json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0},
        "baseColorFactor": [0.5, 0.5, 0.5, 1.0]}});
    let sampler: Value = serde_json::from_str(NEAREST_REPEAT).unwrap();
    let (mut d, bin) = quad_doc(material, &[checker()], false, sampler);
    d["images"] = images;
    d["textures"] = json!([texture]);
    d["extensionsUsed"] = json!([
        "EXT_texture_webp",
        "KHR_texture_basisu",
        "MSFT_texture_dds",
        "EXT_unknown_image"
    ]);
    let path = write(dir.path(), "sources.gltf", &d, &bin);
    let scene = Scene::load(path.to_str().unwrap()).expect("a valid file loads");
    let r = render(&scene, Integrator::Whitted);
    let albedo = aov_at(r.aov.as_ref().unwrap(), 8, 8).0;
    (scene, albedo)
}

/// Texture images from extensions: EXT_texture_webp is decoded (and chosen
/// over the plain `source`, which is the fallback); a KTX2-only texture, a
/// DDS that does not decode and a texture whose only source is an unknown
/// extension load with a warning and leave the base colour factor.
#[test]
fn texture_sources_from_extensions_webp_and_ktx2_decode_and_the_rest_fall_back() {
    use base64::Engine as _;
    let red_webp = webp_data_uri(&[255, 0, 0, 255].repeat(4));
    let (w, h, px) = checker();
    let png = png_data_uri(w, h, &px);
    let sampler = json!(0);
    // WebP alone, no plain source.
    let (_, a) = albedo_with_texture(
        json!([{"uri": red_webp}]),
        json!({"sampler": sampler, "extensions": {"EXT_texture_webp": {"source": 0}}}),
    );
    assert!(
        common::close3(a, Vec3::new(0.5, 0.0, 0.0), 0.01),
        "webp: albedo {a}"
    );
    // WebP preferred over a PNG fallback (the checker's top-left is red too,
    // so the fallback is a green image here).
    let green = png_data_uri(2, 2, &[0, 255, 0, 255].repeat(4));
    let (_, a) = albedo_with_texture(
        json!([{"uri": green}, {"uri": red_webp}]),
        json!({"source": 0, "sampler": 0, "extensions": {"EXT_texture_webp": {"source": 1}}}),
    );
    assert!(
        common::close3(a, Vec3::new(0.5, 0.0, 0.0), 0.01),
        "webp over png: albedo {a}"
    );
    // A (truncated) KTX2 with a PNG fallback: the fallback, which is
    // preferred to a GPU-compressed image anyway.
    let ktx2 = "data:image/ktx2;base64,q0tUWCAyMLsNChoK";
    let (s, a) = albedo_with_texture(
        json!([{"uri": png}, {"uri": ktx2}]),
        json!({"source": 0, "sampler": 0, "extensions": {"KHR_texture_basisu": {"source": 1}}}),
    );
    assert!(
        common::close3(a, Vec3::new(0.5, 0.0, 0.0), 0.01),
        "ktx2 + png: albedo {a}"
    );
    assert!(s.materials[0].base_color_texture.is_some());
    // KTX2 alone, Basis Universal UASTC and ETC1S (tests/data/ktx2: red on
    // the left, green on the right): transcoded.
    for file in ["rg_uastc.ktx2", "rg_etc1s.ktx2"] {
        let bytes = std::fs::read(format!(
            "{}/tests/data/ktx2/{file}",
            env!("CARGO_MANIFEST_DIR")
        ))
        .unwrap();
        let uri = format!(
            "data:image/ktx2;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(bytes)
        );
        let (s, a) = albedo_with_texture(
            json!([{"uri": uri}]),
            json!({"sampler": 0, "extensions": {"KHR_texture_basisu": {"source": 0}}}),
        );
        assert!(
            !s.warnings.iter().any(|w| w.contains("KTX2")),
            "{file}: {:?}",
            s.warnings
        );
        assert_eq!((s.images[0].width, s.images[0].height), (8, 8), "{file}");
        assert!(
            common::close3(a, Vec3::new(0.5, 0.0, 0.0), 0.01),
            "{file}: albedo {a}"
        );
        let right = &s.images[0].rgba8[4 * 7..4 * 8];
        assert!(
            right[1] > 250 && right[0] < 5,
            "{file}: the right half is {right:?}"
        );
    }
    // A KTX2 that does not decode, a DDS that does not decode, an unknown
    // extension: factors.
    let dds = "data:image/vnd-ms.dds;base64,RERTIHwAAAAHEAAA";
    for (images, ext, says) in [
        (json!([{"uri": ktx2}]), "KHR_texture_basisu", "KTX2"),
        (json!([{"uri": dds}]), "MSFT_texture_dds", "does not decode"),
        (
            json!([{"uri": png}]),
            "EXT_unknown_image",
            "no image vkwave can read",
        ),
    ] {
        let (s, a) = albedo_with_texture(
            images,
            json!({"sampler": 0, "extensions": {ext: {"source": 0}}}),
        );
        assert!(
            common::close3(a, Vec3::splat(0.5), 0.01),
            "{ext}: albedo {a}"
        );
        assert!(s.materials[0].base_color_texture.is_none(), "{ext}");
        assert!(
            s.warnings.iter().any(|w| w.contains(says)),
            "{ext}: {:?}",
            s.warnings
        );
    }
}

/// Mean |a - b| over the images, relative to a's mean.
fn image_difference(a: &[[f32; 4]], b: &[[f32; 4]]) -> f32 {
    let diff: f32 = a
        .iter()
        .zip(b)
        .map(|(x, y)| (0..3).map(|c| (x[c] - y[c]).abs()).sum::<f32>())
        .sum();
    let mean: f32 = a.iter().map(|x| x[0] + x[1] + x[2]).sum();
    diff / mean.max(1e-9)
}

/// The extensions' textures multiply their factors where the GPU shades:
/// a texture that scales a factor to 0 (or to 1) renders what the factor
/// alone gives, with the same samples (KHR_materials_specular's strength
/// and colour, KHR_materials_transmission, KHR_materials_iridescence); a
/// flat clearcoat normal map renders as no map, and an anisotropy texture
/// of strength 0 as none. And the thin film and the anisotropy change the
/// picture where they are on.
///
/// Every case is a quad of one 3 x 3 grid, rendered twice: once with each
/// quad's factor-only material, once with its textured one. Both files hold
/// all eighteen materials, so both renders run one kernel variant (one
/// cold compile for the whole test, not one per material), and each
/// quad's pixels see the same samples in both.
#[test]
fn extension_textures_multiply_their_factors() {
    let dir = tempfile::tempdir().unwrap();
    let sampler: Value = serde_json::from_str(NEAREST_REPEAT).unwrap();
    // Images (and textures) 0, 1, 2.
    let (black, white, flat) = (0, 1, 2);
    let images = [
        (1, 1, vec![0, 0, 0, 0]),
        (1, 1, vec![255, 255, 255, 255]),
        (1, 1, normal_texel(Vec3::Z)),
    ];
    let base = json!({"pbrMetallicRoughness": {"baseColorFactor": [0.2, 0.3, 0.8, 1.0],
        "metallicFactor": 0.0, "roughnessFactor": 0.3}});
    let with = |ext: Value| {
        let mut m = base.clone();
        m["extensions"] = ext;
        m
    };
    let tex = |i: usize| json!({"index": i});
    let mut metal = base.clone();
    metal["pbrMetallicRoughness"]["metallicFactor"] = json!(1.0);
    let mut brushed = metal.clone();
    brushed["extensions"] = json!({"KHR_materials_anisotropy": {"anisotropyStrength": 1.0}});
    // (what, factor-only material, textured material, tolerance): "on"
    // cases must differ by more than theirs.
    let cases = [
        (
            "specular strength 0",
            with(json!({"KHR_materials_specular": {"specularFactor": 0.0}})),
            with(json!({"KHR_materials_specular": {"specularTexture": tex(black)}})),
            1e-5,
        ),
        (
            "specular colour black",
            with(json!({"KHR_materials_specular": {"specularColorFactor": [0.0, 0.0, 0.0]}})),
            with(json!({"KHR_materials_specular": {"specularColorTexture": tex(black)}})),
            1e-5,
        ),
        (
            "transmission 0",
            with(json!({"KHR_materials_transmission": {"transmissionFactor": 0.0}})),
            with(
                json!({"KHR_materials_transmission": {"transmissionFactor": 1.0, "transmissionTexture": tex(black)}}),
            ),
            1e-5,
        ),
        (
            "transmission 1",
            with(json!({"KHR_materials_transmission": {"transmissionFactor": 1.0}})),
            with(
                json!({"KHR_materials_transmission": {"transmissionFactor": 1.0, "transmissionTexture": tex(white)}}),
            ),
            1e-5,
        ),
        (
            "iridescence 0",
            with(json!({"KHR_materials_iridescence": {"iridescenceFactor": 0.0}})),
            with(
                json!({"KHR_materials_iridescence": {"iridescenceFactor": 1.0, "iridescenceTexture": tex(black)}}),
            ),
            1e-5,
        ),
        (
            "diffuse transmission 0",
            with(json!({"KHR_materials_diffuse_transmission": {"diffuseTransmissionFactor": 0.0}})),
            with(
                json!({"KHR_materials_diffuse_transmission": {"diffuseTransmissionFactor": 1.0, "diffuseTransmissionTexture": tex(black)}}),
            ),
            1e-5,
        ),
        (
            "diffuse transmission colour black",
            with(
                json!({"KHR_materials_diffuse_transmission": {"diffuseTransmissionFactor": 0.5, "diffuseTransmissionColorFactor": [0.0, 0.0, 0.0]}}),
            ),
            with(
                json!({"KHR_materials_diffuse_transmission": {"diffuseTransmissionFactor": 0.5, "diffuseTransmissionColorTexture": tex(black)}}),
            ),
            1e-5,
        ),
        (
            "flat coat normal",
            with(
                json!({"KHR_materials_clearcoat": {"clearcoatFactor": 1.0, "clearcoatRoughnessFactor": 0.2}}),
            ),
            with(
                json!({"KHR_materials_clearcoat": {"clearcoatFactor": 1.0, "clearcoatRoughnessFactor": 0.2, "clearcoatNormalTexture": tex(flat)}}),
            ),
            0.02,
        ),
        (
            "anisotropy 0",
            base.clone(),
            with(
                json!({"KHR_materials_anisotropy": {"anisotropyStrength": 0.9, "anisotropyTexture": tex(black)}}),
            ),
            0.03,
        ),
        (
            "iridescence on",
            base.clone(),
            with(
                json!({"KHR_materials_iridescence": {"iridescenceFactor": 1.0, "iridescenceIor": 1.8}}),
            ),
            0.05,
        ),
        // Its tangent, +x, is the axis frame_from gives this quad's +z
        // normal, so both pictures take the same random directions and
        // differ by the BSDF only.
        ("anisotropy on", metal, brushed, 0.05),
    ];
    let n = cases.len();
    assert!(n <= GRID_COLS * GRID_ROWS, "{n} cases for the grid");
    let materials: Vec<Value> = cases
        .iter()
        .map(|c| c.1.clone())
        .chain(cases.iter().map(|c| c.2.clone()))
        .collect();
    // Under the built-in studio (the CLI's light for a light-less file),
    // whose bright panels the quads reflect.
    let studio = std::sync::Arc::new(vkwave::scene::env::EnvMap::studio());
    let render_grid = |name: &str, first: usize| {
        let (d, bin) = quad_grid_doc(&materials, first, n, &images, sampler.clone());
        let scene = Scene::load(write(dir.path(), name, &d, &bin).to_str().unwrap()).unwrap();
        assert!(scene.warnings.is_empty(), "{:?}", scene.warnings);
        let opts = RenderOptions {
            width: GRID_COLS as u32 * SIZE,
            height: GRID_ROWS as u32 * SIZE,
            spp: 8,
            integrator: Integrator::Path,
            env: Some(studio.clone()),
            ..Default::default()
        };
        common::with_gpu(|gpu| {
            let gs = gpu.upload(&scene).unwrap();
            let film = gpu.render(&gs, &opts, &mut |_| {}).unwrap().film;
            (film.pixels, opts.features(&gs))
        })
    };
    let (plain, plain_features) = render_grid("plain.gltf", 0);
    let (textured, features) = render_grid("textured.gltf", n);
    assert_eq!(plain_features, features, "both renders run one variant");
    for (k, (what, _, _, tol)) in cases.iter().enumerate() {
        let (a, b) = (grid_cell(&plain, k), grid_cell(&textured, k));
        let sum = |x: &[[f32; 4]]| x.iter().map(|p| p[0] + p[1] + p[2]).sum::<f32>();
        for (img, which) in [(&a, "factor-only"), (&b, "textured")] {
            let mean = sum(img) / img.len() as f32;
            assert!(mean > 0.05, "{what}: the {which} quad is lit (mean {mean})");
        }
        let d = image_difference(&a, &b);
        let dm = (sum(&a) - sum(&b)).abs() / sum(&a);
        eprintln!("{what}: images differ by {d} per pixel, {dm} in the mean");
        if what.ends_with(" on") {
            assert!(d > *tol, "{what} changes nothing: {d}");
            continue;
        }
        // Anisotropy turns the shading frame (to the tangent), so the same
        // random numbers take other directions: its images agree in the
        // mean, not pixel by pixel.
        let got = if *what == "anisotropy 0" { dm } else { d };
        assert!(got <= *tol, "{what}: the images differ by {got}");
    }
}

/// The grid of quad_grid_doc: columns and rows.
const GRID_COLS: usize = 4;
const GRID_ROWS: usize = 3;

/// The cell of quad grid_cell's grid (quad_grid_doc, rendered at GRID_COLS x GRID_ROWS SIZE
/// square) that quad `k` covers, less a margin of background: SIZE - 8
/// pixels square, row by row.
fn grid_cell(pixels: &[[f32; 4]], k: usize) -> Vec<[f32; 4]> {
    let (w, s) = (GRID_COLS * SIZE as usize, SIZE as usize);
    let (x0, y0) = ((k % GRID_COLS) * s, (k / GRID_COLS) * s);
    (y0 + 4..y0 + s - 4)
        .flat_map(|y| (x0 + 4..x0 + s - 4).map(move |x| pixels[y * w + x]))
        .collect()
}

/// Up to twelve quads like quad_doc's (2 x 2, facing +z, tangents +x) in a
/// GRID_COLS x GRID_ROWS grid of 2.4-unit cells, row by row from the top
/// left, quad k with material `first + k` of `materials` (all of which the
/// file holds), and a camera on +z that sees exactly the grid, so at
/// GRID_COLS SIZE x GRID_ROWS SIZE each cell is SIZE pixels.
fn quad_grid_doc(
    materials: &[Value],
    first: usize,
    count: usize,
    images: &[(u32, u32, Vec<u8>)],
    sampler: Value,
) -> (Value, Vec<u8>) {
    let mut p = Parts::new();
    let nrm = p.vec3(&[[0.0, 0.0, 1.0]; 4]);
    let uv = p.floats(&[0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0], "VEC2", 2);
    let tangent = p.floats(&[1.0, 0.0, 0.0, 1.0].repeat(4), "VEC4", 4);
    let idx = p.indices(&[0, 3, 2, 0, 2, 1]);
    let meshes: Vec<Value> = (0..count)
        .map(|k| {
            let (cx, cy) = (
                (k % GRID_COLS) as f32 * 2.4 - 1.2 * (GRID_COLS - 1) as f32,
                1.2 * (GRID_ROWS - 1) as f32 - (k / GRID_COLS) as f32 * 2.4,
            );
            let pos = p.vec3(&[
                [cx - 1.0, cy + 1.0, 0.0],
                [cx + 1.0, cy + 1.0, 0.0],
                [cx + 1.0, cy - 1.0, 0.0],
                [cx - 1.0, cy - 1.0, 0.0],
            ]);
            let attributes =
                json!({"POSITION": pos, "NORMAL": nrm, "TEXCOORD_0": uv, "TANGENT": tangent});
            json!({"primitives": [{"attributes": attributes, "indices": idx, "material": first + k}]})
        })
        .collect();
    let yfov = 30f32.to_radians();
    let distance = 1.2 * GRID_ROWS as f32 / (yfov / 2.0).tan();
    let mut nodes: Vec<Value> = (0..count).map(|k| json!({"mesh": k})).collect();
    nodes.push(json!({"camera": 0, "translation": [0.0, 0.0, distance]}));
    let extra = json!({
        "scenes": [{"nodes": (0..=count).collect::<Vec<_>>()}],
        "cameras": [{"type": "perspective", "perspective": {"yfov": yfov, "znear": 0.1,
            "aspectRatio": GRID_COLS as f32 / GRID_ROWS as f32}}],
        "materials": materials,
        "images": images.iter().map(|(w, h, px)| json!({"uri": png_data_uri(*w, *h, px)})).collect::<Vec<_>>(),
        "samplers": [sampler],
        "textures": (0..images.len()).map(|i| json!({"source": i, "sampler": 0})).collect::<Vec<_>>(),
    });
    (
        doc(&p, Value::Array(meshes), Value::Array(nodes), extra),
        p.bin,
    )
}

/// Guided upscaling brings texture detail back at full resolution: a quad
/// with a one-texel-per-pixel red / blue checker, lit by a point light, at
/// 64 x 64 from paths traced at 32 x 32 (where each pixel averages four
/// texels to purple). The upscaled image is close to the full-resolution
/// render; blowing up the small render pixel by pixel is not.
#[test]
fn upscaling_restores_texture_detail() {
    let dir = tempfile::tempdir().unwrap();
    let n = 64u32;
    let texels: Vec<u8> = (0..n * n)
        .flat_map(|i| {
            if (i % n + i / n) % 2 == 0 {
                [255, 0, 0, 255]
            } else {
                [0, 0, 255, 255]
            }
        })
        .collect();
    let material = json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}});
    let sampler: Value = serde_json::from_str(NEAREST_REPEAT).unwrap();
    let mut scene = quad_gltf(dir.path(), material, &[(n, n, texels)], false, sampler);
    scene.lights.push(Light {
        kind: LightKind::Point,
        position: Vec3::new(0.6, 0.4, 1.5),
        direction: Vec3::ZERO,
        intensity: Vec3::splat(4.0),
        range: None,
    });
    let opts = RenderOptions {
        width: n,
        height: n,
        spp: 4,
        integrator: Integrator::Whitted,
        ..Default::default()
    };
    let full = common::render(&scene, &opts);
    let up = common::render(
        &scene,
        &RenderOptions {
            upscale: Some(2),
            ..opts.clone()
        },
    );
    let small = common::render(
        &scene,
        &RenderOptions {
            width: n / 2,
            height: n / 2,
            ..opts.clone()
        },
    );
    let mean: f32 = full.film.pixels.iter().map(|p| p[0] + p[2]).sum::<f32>();
    let error = |f: &dyn Fn(u32, u32) -> [f32; 4]| -> f32 {
        let mut e = 0.0;
        for y in 0..n {
            for x in 0..n {
                let (p, q) = (f(x, y), full.film.pixels[(y * n + x) as usize]);
                e += (p[0] - q[0]).abs() + (p[2] - q[2]).abs();
            }
        }
        e / mean
    };
    let up_error = error(&|x, y| up.film.pixels[(y * n + x) as usize]);
    let blown_up = error(&|x, y| small.film.pixels[(y / 2 * (n / 2) + x / 2) as usize]);
    assert!(
        up_error < 0.1 && blown_up > 0.4,
        "relative error against full resolution: upscaled {up_error}, blown up {blown_up}"
    );
}
