//! Tier 1: glTF beyond plain meshes, from small files the tests write:
//! morph targets, skins, animation pointers; material extensions
//! (specular-glossiness, clearcoat, sheen, anisotropy, iridescence,
//! diffuse transmission, variants), extension texture slots and their uv sets; compressed
//! geometry (EXT_meshopt_compression, KHR_draco_mesh_compression).

use glam::Vec3;
use serde_json::{json, Value};
use vkwave::scene::Scene;

mod common;

use common::gltf_builder::{doc, glb, load_err, load_ok, quad_doc, write, Parts, QUAD};

/// KHR_materials_pbrSpecularGlossiness becomes the metallic-roughness model
/// with a specular layer of F0 = the specular factor; its texture's
/// glossiness (alpha) becomes a roughness texture.
#[test]
fn specular_glossiness_materials_convert_to_metallic_roughness() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let img = common::gltf_builder::png_data_uri(2, 1, &[9, 9, 9, 255, 9, 9, 9, 0]);
    let d = quad_doc(
        &mut p,
        json!({
            "materials": [{"extensions": {"KHR_materials_pbrSpecularGlossiness": {
                "diffuseFactor": [0.8, 0.2, 0.2, 1.0], "specularFactor": [0.04, 0.04, 0.04],
                "glossinessFactor": 0.25, "specularGlossinessTexture": {"index": 0}}}}],
            "textures": [{"source": 0}],
            "images": [{"uri": img}],
            "extensionsUsed": ["KHR_materials_pbrSpecularGlossiness"]
        }),
    );
    let mut d = d;
    d["meshes"][0]["primitives"][0]["material"] = json!(0);
    let s = load_ok(dir.path(), "specgloss.gltf", &d, &p.bin);
    let m = &s.materials[0];
    assert_eq!(m.base_color, glam::Vec4::new(0.8, 0.2, 0.2, 1.0));
    assert_eq!(m.metallic, 0.0);
    assert!((m.specular_color * 0.04 - Vec3::splat(0.04)).length() < 1e-6);
    let t = m.metallic_roughness_texture.expect("a roughness texture");
    assert_eq!(m.roughness, 1.0);
    let g: Vec<u8> = s.images[t.image as usize]
        .rgba8
        .chunks(4)
        .map(|px| px[1])
        .collect();
    // Glossiness 0.25 x alpha 1 -> roughness 0.75; x alpha 0 -> 1.
    assert_eq!(g, vec![191, 255]);
    // The texture's rgb is the specular colour texture, on the original image.
    let sc = m.specular_color_texture.expect("a specular colour texture");
    assert_eq!(sc.image, 0);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
}

/// KHR_materials_clearcoat: weight, roughness and their textures (with
/// KHR_texture_transform) reach the material, and its normal texture.
#[test]
fn clearcoat_materials_load_their_factors_and_textures() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let img = common::gltf_builder::png_data_uri(1, 1, &[255, 128, 0, 255]);
    let mut d = quad_doc(
        &mut p,
        json!({
            "materials": [{"extensions": {"KHR_materials_clearcoat": {
                "clearcoatFactor": 0.8, "clearcoatRoughnessFactor": 0.25,
                "clearcoatTexture": {"index": 0, "extensions": {"KHR_texture_transform": {"scale": [2.0, 2.0]}}},
                "clearcoatRoughnessTexture": {"index": 0, "texCoord": 1},
                "clearcoatNormalTexture": {"index": 0}}}}],
            "textures": [{"source": 0}],
            "images": [{"uri": img}],
            "extensionsUsed": ["KHR_materials_clearcoat", "KHR_texture_transform"]
        }),
    );
    d["meshes"][0]["primitives"][0]["material"] = json!(0);
    let s = load_ok(dir.path(), "clearcoat.gltf", &d, &p.bin);
    let m = &s.materials[0];
    assert_eq!((m.clearcoat.weight, m.clearcoat.roughness), (0.8, 0.25));
    let t = m.clearcoat.texture.expect("clearcoat texture");
    assert_eq!(t.transform[0][0], 2.0);
    assert_eq!(
        m.clearcoat.roughness_texture.expect("roughness").tex_coord,
        1
    );
    assert!(m.clearcoat.normal_texture.is_some());
    // The quad has no uvs, so there is no tangent frame for the coat's
    // normal map, and a warning says so.
    assert!(
        s.warnings.iter().any(|w| w.contains("no tangent frame")),
        "{:?}",
        s.warnings
    );
}

/// KHR_materials_variants: the default materials, or those a variant maps
/// (picked by name or index); an unknown variant is an error listing them.
#[test]
fn material_variants_pick_mapped_materials() {
    use vkwave::scene::LoadOptions;
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let mut d = quad_doc(
        &mut p,
        json!({
            "materials": [{"name": "default"}, {"name": "red"}, {"name": "blue"}],
            "extensions": {"KHR_materials_variants": {"variants": [{"name": "Red"}, {"name": "Blue"}]}},
            "extensionsUsed": ["KHR_materials_variants", "KHR_materials_dispersion"]
        }),
    );
    d["meshes"][0]["primitives"][0]["material"] = json!(0);
    d["meshes"][0]["primitives"][0]["extensions"] = json!({"KHR_materials_variants": {"mappings": [
        {"material": 1, "variants": [0]}, {"material": 2, "variants": [1]}]}});
    d["materials"][2]["extensions"] = json!({"KHR_materials_dispersion": {"dispersion": 0.5}});
    d["materials"][1]["extensions"] = json!({"KHR_materials_dispersion": {"dispersion": -1.0}});
    let path = write(dir.path(), "variants.gltf", &d, &p.bin);
    let load = |variant: Option<&str>| {
        Scene::load_with(
            path.to_str().unwrap(),
            &LoadOptions {
                variant: variant.map(String::from),
                ..Default::default()
            },
        )
    };
    let material_of = |s: &Scene| s.materials[s.triangles[0].material as usize].name.clone();
    let s = load(None).unwrap();
    assert_eq!(material_of(&s), "default");
    assert!(
        s.warnings.iter().any(|w| w.contains("Red, Blue")),
        "{:?}",
        s.warnings
    );
    let red = load(Some("Red")).unwrap();
    assert_eq!(material_of(&red), "red");
    assert!(
        red.warnings
            .iter()
            .any(|w| w.contains("material 'red'") && w.contains("dispersion -1")),
        "{:?}",
        red.warnings
    );
    let blue = load(Some("1")).unwrap();
    assert_eq!(material_of(&blue), "blue");
    // KHR_materials_dispersion is read (and rendered by the path tracer).
    assert_eq!(
        blue.materials[blue.triangles[0].material as usize].dispersion,
        0.5
    );
    assert!(
        !blue.warnings.iter().any(|w| w.contains("material 'blue'")),
        "{:?}",
        blue.warnings
    );
    let e = load(Some("Green")).unwrap_err().to_string();
    assert!(
        e.contains("no material variant 'Green'") && e.contains("Red, Blue"),
        "{e}"
    );
}

/// EXT_meshopt_compression (the output of gltfpack -c): positions
/// (ATTRIBUTES) and indices (TRIANGLES) compressed by meshoptimizer into
/// buffer 0, decoded into the views of a fallback buffer that holds no data;
/// a corrupt stream is an error naming the view.
#[test]
fn meshopt_compressed_buffers_decode() {
    use common::gltf_builder::{f32s, u32s};
    let dir = tempfile::tempdir().unwrap();
    let positions: Vec<[f32; 3]> = QUAD.to_vec();
    let indices: Vec<u32> = vec![0, 1, 2, 0, 2, 3];
    let vb = meshopt::encoding::encode_vertex_buffer(&positions).unwrap();
    let ib = meshopt::encoding::encode_index_buffer(&indices, 4).unwrap();
    let mut bin = vb.clone();
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let ib_at = bin.len();
    bin.extend_from_slice(&ib);
    let raw_pos = f32s(&positions.concat());
    let raw_idx = u32s(&indices);
    let doc = |ib_bytes: usize| {
        json!({
            "asset": {"version": "2.0"},
            "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
            "accessors": [
                {"bufferView": 0, "componentType": 5126, "type": "VEC3", "count": 4,
                 "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0]},
                {"bufferView": 1, "componentType": 5125, "type": "SCALAR", "count": 6}
            ],
            "bufferViews": [
                {"buffer": 1, "byteOffset": 0, "byteLength": raw_pos.len(), "byteStride": 12,
                 "extensions": {"EXT_meshopt_compression": {"buffer": 0, "byteOffset": 0,
                    "byteLength": vb.len(), "byteStride": 12, "count": 4, "mode": "ATTRIBUTES"}}},
                {"buffer": 1, "byteOffset": raw_pos.len(), "byteLength": raw_idx.len(),
                 "extensions": {"EXT_meshopt_compression": {"buffer": 0, "byteOffset": ib_at,
                    "byteLength": ib_bytes, "byteStride": 4, "count": 6, "mode": "TRIANGLES"}}}
            ],
            "buffers": [
                {"uri": "data.bin", "byteLength": bin.len()},
                {"byteLength": raw_pos.len() + raw_idx.len(),
                 "extensions": {"EXT_meshopt_compression": {"fallback": true}}}
            ],
            "extensionsUsed": ["EXT_meshopt_compression"],
            "extensionsRequired": ["EXT_meshopt_compression"]
        })
    };
    std::fs::write(dir.path().join("data.bin"), &bin).unwrap();
    let path = dir.path().join("packed.gltf");
    std::fs::write(&path, serde_json::to_vec(&doc(ib.len())).unwrap()).unwrap();
    let s = Scene::load(path.to_str().unwrap()).expect("a meshopt file loads");
    assert_eq!(s.triangles.len(), 2);
    assert_eq!(
        s.triangles[0].p,
        [Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0)]
    );
    assert_eq!(s.triangles[1].p[2], Vec3::Y);
    // A truncated index stream.
    std::fs::write(&path, serde_json::to_vec(&doc(3)).unwrap()).unwrap();
    let e = Scene::load(path.to_str().unwrap()).unwrap_err().to_string();
    assert!(
        e.contains("bufferViews[1].extensions.EXT_meshopt_compression")
            && e.contains("does not decode"),
        "{e}"
    );
}

/// Loads quad_doc with `extra` (its materials and extensions), one 1 x 1
/// image of `texel` as texture 0 and material 0 on the quad, which must load
/// without warnings.
fn load_textured_quad(name: &str, texel: [u8; 4], mut extra: Value) -> Scene {
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    extra["textures"] = json!([{"source": 0}]);
    extra["images"] = json!([{"uri": common::gltf_builder::png_data_uri(1, 1, &texel)}]);
    let mut d = quad_doc(&mut p, extra);
    d["meshes"][0]["primitives"][0]["material"] = json!(0);
    let s = load_ok(dir.path(), name, &d, &p.bin);
    assert!(s.warnings.is_empty(), "{name}: {:?}", s.warnings);
    s
}

/// KHR_materials_sheen: colour, roughness and their textures.
#[test]
fn sheen_materials_load_their_factors_and_textures() {
    let s = load_textured_quad(
        "sheen.gltf",
        [255, 255, 255, 128],
        json!({
            "materials": [{"extensions": {"KHR_materials_sheen": {
                "sheenColorFactor": [0.9, 0.5, 0.1], "sheenRoughnessFactor": 0.4,
                "sheenColorTexture": {"index": 0}, "sheenRoughnessTexture": {"index": 0}}}}],
            "extensionsUsed": ["KHR_materials_sheen"]
        }),
    );
    let m = &s.materials[0];
    assert_eq!(m.sheen.color, Vec3::new(0.9, 0.5, 0.1));
    assert_eq!(m.sheen.roughness, 0.4);
    assert!(m.sheen.color_texture.is_some() && m.sheen.roughness_texture.is_some());
}

/// KHR_materials_diffuse_transmission: factor, colour and their textures
/// (the colour's sRGB, the factor's linear); the defaults are 0 and white,
/// and a factor over 1 is clamped, as the extension's range says.
#[test]
fn diffuse_transmission_materials_load_their_factors_and_textures() {
    let s = load_textured_quad(
        "dt.gltf",
        [255, 255, 255, 128],
        json!({
            "materials": [
                {"extensions": {"KHR_materials_diffuse_transmission": {
                    "diffuseTransmissionFactor": 0.7,
                    "diffuseTransmissionColorFactor": [0.9, 0.5, 0.1],
                    "diffuseTransmissionTexture": {"index": 0},
                    "diffuseTransmissionColorTexture": {"index": 0}}}},
                {"extensions": {"KHR_materials_diffuse_transmission": {}}},
                {"extensions": {"KHR_materials_diffuse_transmission": {"diffuseTransmissionFactor": 3.0}}}
            ],
            "extensionsUsed": ["KHR_materials_diffuse_transmission"]
        }),
    );
    let dt = &s.materials[0].diffuse_transmission;
    assert_eq!(dt.factor, 0.7);
    assert_eq!(dt.color, Vec3::new(0.9, 0.5, 0.1));
    assert!(dt.texture.is_some() && dt.color_texture.is_some());
    let srgb: Vec<bool> = s.materials[0]
        .texture_slots()
        .iter()
        .filter(|(t, _)| t.is_some())
        .map(|(_, srgb)| *srgb)
        .collect();
    assert_eq!(srgb, [false, true], "factor linear, colour sRGB");
    let plain = &s.materials[1].diffuse_transmission;
    assert_eq!((plain.factor, plain.color), (0.0, Vec3::ONE));
    assert_eq!(s.materials[2].diffuse_transmission.factor, 1.0);
}

/// KHR_materials_volume_scatter on a solid (transmission + volume): the
/// multiscatter colour becomes the single-scattering albedo (higher: the
/// medium's multiple scattering darkens it), the anisotropy is kept; on a
/// thin sheet (no volume) it is a warning naming the material, and nothing
/// scatters.
#[test]
fn volume_scatter_materials_load_their_albedo_and_anisotropy() {
    let solid = json!({
        "KHR_materials_transmission": {"transmissionFactor": 1.0},
        "KHR_materials_volume": {"thicknessFactor": 1.0, "attenuationDistance": 0.5,
                                 "attenuationColor": [0.5, 0.8, 0.6]},
        "KHR_materials_volume_scatter": {"multiscatterColor": [0.2, 0.5, 0.8], "scatterAnisotropy": 0.4}
    });
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let mut d = quad_doc(
        &mut p,
        json!({
            "materials": [
                {"name": "jade", "extensions": solid},
                {"name": "sheet", "extensions": {
                    "KHR_materials_transmission": {"transmissionFactor": 1.0},
                    "KHR_materials_volume_scatter": {"multiscatterColor": [0.5, 0.5, 0.5]}}}
            ],
            "extensionsUsed": ["KHR_materials_transmission", "KHR_materials_volume", "KHR_materials_volume_scatter"]
        }),
    );
    d["meshes"][0]["primitives"][0]["material"] = json!(0);
    let s = load_ok(dir.path(), "vs.gltf", &d, &p.bin);
    let jade = &s.materials[0];
    assert!(jade.scatters_inside());
    assert_eq!(jade.scatter_anisotropy, 0.4);
    let a = jade.scatter_albedo;
    assert!(
        a.x > 0.2 && a.y > 0.5 && a.z > 0.8 && a.z < 1.0 && a.x < a.y && a.y < a.z,
        "{a}"
    );
    assert!(!s.materials[1].scatters_inside());
    assert!(
        s.warnings
            .iter()
            .any(|w| w.contains("material 'sheet'") && w.contains("needs a volume")),
        "{:?}",
        s.warnings
    );
}

/// KHR_draco_mesh_compression (Blender's and glTF-Transform's Draco
/// export): the primitive's accessors have no buffer view, the geometry is
/// a Draco stream in a view; it decodes to the same triangles (Draco may
/// renumber the vertices, so each vertex is checked by its uv), and a
/// corrupt stream is an error naming the primitive.
#[test]
fn draco_compressed_primitives_decode() {
    let dir = tempfile::tempdir().unwrap();
    let uvs: Vec<[f32; 2]> = QUAD.iter().map(|p| [p[0], 1.0 - p[1]]).collect();
    let (stream, pos_id, uv_id) =
        common::gltf_builder::draco_mesh(&QUAD, Some(&uvs), &[0, 1, 2, 0, 2, 3]);
    let doc = |stream: &[u8]| {
        let mut bin = stream.to_vec();
        while bin.len() % 4 != 0 {
            bin.push(0);
        }
        let d = json!({
            "asset": {"version": "2.0"},
            "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
            "meshes": [{"primitives": [{
                "attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2,
                "extensions": {"KHR_draco_mesh_compression": {
                    "bufferView": 0,
                    "attributes": {"POSITION": pos_id, "TEXCOORD_0": uv_id.unwrap()}}}}]}],
            "accessors": [
                {"componentType": 5126, "type": "VEC3", "count": 4,
                 "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0]},
                {"componentType": 5126, "type": "VEC2", "count": 4},
                {"componentType": 5125, "type": "SCALAR", "count": 6}
            ],
            "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": stream.len()}],
            "buffers": [{"byteLength": bin.len()}],
            "extensionsUsed": ["KHR_draco_mesh_compression"],
            "extensionsRequired": ["KHR_draco_mesh_compression"]
        });
        glb(&d, &bin)
    };
    let path = dir.path().join("draco.glb");
    std::fs::write(&path, doc(&stream)).unwrap();
    let s = Scene::load(path.to_str().unwrap()).expect("a Draco file loads");
    assert_eq!(s.triangles.len(), 2);
    let mut area = 0.0;
    for t in &s.triangles {
        area += 0.5 * (t.p[1] - t.p[0]).cross(t.p[2] - t.p[0]).length();
        for k in 0..3 {
            // Within what the encoder's default quantization keeps.
            let p = t.p[k];
            assert!(
                (t.uv[k].x - p.x).abs() < 1e-3 && (t.uv[k].y - (1.0 - p.y)).abs() < 1e-3,
                "vertex {p} has uv {}",
                t.uv[k]
            );
            assert!(
                QUAD.iter().any(|q| (Vec3::from(*q) - p).length() < 1e-3),
                "{p}"
            );
        }
    }
    assert!((area - 1.0).abs() < 1e-3, "area {area}");
    // A truncated stream.
    std::fs::write(&path, doc(&stream[..stream.len() / 2])).unwrap();
    let e = Scene::load(path.to_str().unwrap()).unwrap_err().to_string();
    assert!(
        e.contains("meshes[0].primitives[0].extensions.KHR_draco_mesh_compression")
            && e.contains("does not decode"),
        "{e}"
    );
}

/// KHR_materials_anisotropy, _iridescence, the clearcoat's normal texture,
/// KHR_materials_specular's and _transmission's textures: factors and
/// textures load (no "not rendered" warning), and a specular-glossiness
/// texture's rgb becomes the specular colour texture.
#[test]
fn anisotropy_iridescence_and_the_extension_textures_load() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let img = common::gltf_builder::png_data_uri(1, 1, &[255, 128, 255, 200]);
    let t = |texcoord: u32| json!({"index": 0, "texCoord": texcoord});
    let mut d = quad_doc(
        &mut p,
        json!({
            "materials": [{"extensions": {
                "KHR_materials_anisotropy": {"anisotropyStrength": 0.7, "anisotropyRotation": 0.5,
                    "anisotropyTexture": t(0)},
                "KHR_materials_iridescence": {"iridescenceFactor": 0.8, "iridescenceIor": 1.6,
                    "iridescenceThicknessMinimum": 50.0, "iridescenceThicknessMaximum": 600.0,
                    "iridescenceTexture": t(0), "iridescenceThicknessTexture": t(1)},
                "KHR_materials_clearcoat": {"clearcoatFactor": 1.0,
                    "clearcoatNormalTexture": {"index": 0, "scale": 0.5}},
                "KHR_materials_specular": {"specularTexture": t(0), "specularColorTexture": t(1)},
                "KHR_materials_transmission": {"transmissionFactor": 0.5, "transmissionTexture": t(0)}
            }}, {"extensions": {"KHR_materials_pbrSpecularGlossiness": {
                "specularFactor": [0.04, 0.02, 0.01], "glossinessFactor": 0.5,
                "specularGlossinessTexture": {"index": 0}}}}],
            "textures": [{"source": 0}],
            "images": [{"uri": img}],
            "extensionsUsed": ["KHR_materials_anisotropy", "KHR_materials_iridescence",
                "KHR_materials_clearcoat", "KHR_materials_specular",
                "KHR_materials_transmission", "KHR_materials_pbrSpecularGlossiness"]
        }),
    );
    with_two_uv_sets(&mut d, &mut p);
    let s = load_ok(dir.path(), "extensions.gltf", &d, &p.bin);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let m = &s.materials[0];
    assert_eq!((m.anisotropy.strength, m.anisotropy.rotation), (0.7, 0.5));
    assert!(m.anisotropy.texture.is_some());
    let ir = &m.iridescence;
    assert_eq!(
        (ir.factor, ir.ior, ir.thickness_min, ir.thickness_max),
        (0.8, 1.6, 50.0, 600.0)
    );
    assert_eq!(ir.thickness_texture.as_ref().unwrap().tex_coord, 1);
    assert!(ir.texture.is_some());
    assert_eq!(m.clearcoat.normal_scale, 0.5);
    assert!(m.clearcoat.normal_texture.is_some());
    assert!(m.specular_texture.is_some());
    assert_eq!(m.specular_color_texture.as_ref().unwrap().tex_coord, 1);
    assert!(m.transmission_texture.is_some());
    let sg = &s.materials[1];
    assert_eq!(sg.specular_color_texture.as_ref().unwrap().image, 0);
    assert!(
        (sg.specular_color - Vec3::new(1.0, 0.5, 0.25))
            .abs()
            .max_element()
            < 1e-6
    );
    // Anisotropy needs a tangent frame: MikkTSpace made one from the uvs.
    assert!(s.triangles.iter().all(|t| t.tangent[0].w != 0.0));
}

/// Gives quad_doc's quad material 0 and the same uvs as TEXCOORD_0 and
/// TEXCOORD_1.
fn with_two_uv_sets(d: &mut Value, p: &mut Parts) {
    let uv = [0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0];
    let (uv0, uv1) = (p.floats(&uv, "VEC2", 2), p.floats(&uv, "VEC2", 2));
    d["accessors"] = json!(p.accessors);
    d["bufferViews"] = json!(p.views);
    d["buffers"][0]["byteLength"] = json!(p.bin.len());
    let prim = &mut d["meshes"][0]["primitives"][0];
    prim["material"] = json!(0);
    prim["attributes"]["TEXCOORD_0"] = json!(uv0);
    prim["attributes"]["TEXCOORD_1"] = json!(uv1);
}

/// Texture coordinate sets above 1: the sets a material's textures name get
/// the triangles' two uv slots (0 and 2 here: TEXCOORD_2 rides in slot 1);
/// a material naming three sets keeps two and says which textures fall back.
#[test]
fn texture_coordinate_sets_above_one_reach_the_uv_slots() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let img = common::gltf_builder::png_data_uri(1, 1, &[255, 255, 255, 255]);
    let mut d = quad_doc(
        &mut p,
        json!({
            "materials": [
                {"pbrMetallicRoughness": {"baseColorTexture": {"index": 0, "texCoord": 2}},
                 "emissiveTexture": {"index": 0}},
                {"pbrMetallicRoughness": {"baseColorTexture": {"index": 0, "texCoord": 3},
                    "metallicRoughnessTexture": {"index": 0, "texCoord": 1}},
                 "emissiveTexture": {"index": 0, "texCoord": 2}}],
            "textures": [{"source": 0}],
            "images": [{"uri": img}]
        }),
    );
    let sets: Vec<usize> = (0..4)
        .map(|k| {
            let v = k as f32 * 10.0;
            p.floats(&[v, v + 1.0].repeat(4), "VEC2", 2)
        })
        .collect();
    d["accessors"] = json!(p.accessors);
    d["bufferViews"] = json!(p.views);
    d["buffers"][0]["byteLength"] = json!(p.bin.len());
    let mut prim = d["meshes"][0]["primitives"][0].clone();
    for (k, a) in sets.iter().enumerate() {
        prim["attributes"][format!("TEXCOORD_{k}")] = json!(a);
    }
    prim["material"] = json!(0);
    let mut second = prim.clone();
    second["material"] = json!(1);
    d["meshes"][0]["primitives"] = json!([prim, second]);
    let s = load_ok(dir.path(), "sets.gltf", &d, &p.bin);
    let (m0, m1) = (&s.materials[0], &s.materials[1]);
    assert_eq!(m0.uv_sets, [0, 2]);
    assert_eq!(m0.base_color_texture.unwrap().tex_coord, 1);
    assert_eq!(m0.emissive_texture.unwrap().tex_coord, 0);
    // Triangles of material 0 carry TEXCOORD_0 and TEXCOORD_2.
    let t0 = s.triangles.iter().find(|t| t.material == 0).unwrap();
    assert_eq!((t0.uv[0].x, t0.uv1[0].x), (0.0, 20.0));
    // Material 1 names sets 1, 2 and 3: it keeps 1 and 2, and set 3's
    // texture samples slot 0 (TEXCOORD_1), with a warning.
    assert_eq!(m1.uv_sets, [1, 2]);
    assert_eq!(m1.base_color_texture.unwrap().tex_coord, 0);
    assert_eq!(m1.metallic_roughness_texture.unwrap().tex_coord, 0);
    assert_eq!(m1.emissive_texture.unwrap().tex_coord, 1);
    let t1 = s.triangles.iter().find(|t| t.material == 1).unwrap();
    assert_eq!((t1.uv[0].x, t1.uv1[0].x), (10.0, 20.0));
    assert!(
        s.warnings
            .iter()
            .any(|w| w.contains("TEXCOORD sets [1, 2, 3]")),
        "{:?}",
        s.warnings
    );
}

/// Morph targets at the file's pose: `mesh.weights`, overridden by
/// `node.weights`, scale each target's POSITION and NORMAL deltas.
#[test]
fn morph_targets_deform_by_mesh_weights_and_node_weights_override_them() {
    use common::gltf_builder::f32s;
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let pos = p.vec3(&QUAD);
    let nrm = p.vec3(&[[0.0, 0.0, 1.0]; 4]);
    let idx = p.indices(&[0, 1, 2, 0, 2, 3]);
    // Target 0 lifts vertex 2 by 1 and tilts every normal towards +x;
    // target 1 lifts every vertex by 10.
    let lift2 = p.vec3(&[[0.0; 3], [0.0; 3], [0.0, 0.0, 1.0], [0.0; 3]]);
    let tilt = p.add(&f32s(&[1.0, 0.0, -1.0].repeat(4)), 5126, "VEC3", 4);
    let lift_all = p.vec3(&[[0.0, 0.0, 10.0]; 4]);
    let meshes = json!([{
        "primitives": [{"attributes": {"POSITION": pos, "NORMAL": nrm}, "indices": idx,
                        "targets": [{"POSITION": lift2, "NORMAL": tilt}, {"POSITION": lift_all}]}],
        "weights": [0.5, 0.0]
    }]);
    let nodes = json!([
        {"mesh": 0},
        {"mesh": 0, "translation": [5.0, 0.0, 0.0], "weights": [0.0, 0.1]}
    ]);
    let d = doc(&p, meshes, nodes, json!({"scenes": [{"nodes": [0, 1]}]}));
    let s = load_ok(dir.path(), "morph.gltf", &d, &p.bin);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    assert_eq!(s.triangles.len(), 4);
    // Node 0, mesh weights: vertex 2 up by 0.5, normals (0.5, 0, 0.5).
    assert!((s.triangles[0].p[2] - Vec3::new(1.0, 1.0, 0.5)).length() < 1e-6);
    assert!((s.triangles[0].p[1] - Vec3::new(1.0, 0.0, 0.0)).length() < 1e-6);
    let n = s.triangles[0].n[0];
    assert!(
        (n - Vec3::new(1.0, 0.0, 1.0).normalize()).length() < 1e-5,
        "{n}"
    );
    // Node 1, its own weights: every vertex up by 1, normals untouched.
    assert!((s.triangles[2].p[2] - Vec3::new(6.0, 1.0, 1.0)).length() < 1e-5);
    assert!((s.triangles[2].p[0] - Vec3::new(5.0, 0.0, 1.0)).length() < 1e-5);
    assert!((s.triangles[2].n[0] - Vec3::Z).length() < 1e-6);
}

/// A skinned quad at the file's pose: two joints, joint 1 moved 2 up z from
/// its bind pose; vertex 2 follows joint 1, vertex 3 half each (u8 weights
/// 128 + 128, normalised), the rest joint 0. The skinned node's own
/// transform is ignored, as the spec says.
fn skinned_quad(joint_of_vertex_2: u8) -> (Value, Vec<u8>) {
    use common::gltf_builder::f32s;
    let mut p = Parts::new();
    let pos = p.vec3(&QUAD);
    let idx = p.indices(&[0, 1, 2, 0, 2, 3]);
    let joints = p.add(
        &[
            0,
            0,
            0,
            0,
            0,
            0,
            0,
            0,
            joint_of_vertex_2,
            0,
            0,
            0,
            0,
            1,
            0,
            0,
        ],
        5121,
        "VEC4",
        4,
    );
    let weights = p.add(
        &[255, 0, 0, 0, 255, 0, 0, 0, 255, 0, 0, 0, 128, 128, 0, 0],
        5121,
        "VEC4",
        4,
    );
    p.accessors[weights]["normalized"] = json!(true);
    let mut ibm = glam::Mat4::IDENTITY.to_cols_array().to_vec();
    ibm.extend(glam::Mat4::from_translation(Vec3::new(0.0, -1.0, 0.0)).to_cols_array());
    let ibm = p.add(&f32s(&ibm), 5126, "MAT4", 2);
    let meshes = json!([{"primitives": [{"attributes": {"POSITION": pos, "JOINTS_0": joints, "WEIGHTS_0": weights}, "indices": idx}]}]);
    let nodes = json!([
        {"mesh": 0, "skin": 0, "translation": [100.0, 0.0, 0.0]},
        {"children": [2]},
        {"translation": [0.0, 1.0, 2.0]}
    ]);
    let d = doc(
        &p,
        meshes,
        nodes,
        json!({"skins": [{"joints": [1, 2], "inverseBindMatrices": ibm}],
               "scenes": [{"nodes": [0, 1]}]}),
    );
    (d, p.bin)
}

#[test]
fn skinned_meshes_take_their_joints_pose() {
    let dir = tempfile::tempdir().unwrap();
    let (d, bin) = skinned_quad(1);
    let s = load_ok(dir.path(), "skin.gltf", &d, &bin);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    assert_eq!(s.triangles.len(), 2);
    let [v0, v1, v2] = s.triangles[0].p;
    let v3 = s.triangles[1].p[2];
    for (got, want) in [
        (v0, Vec3::ZERO),
        (v1, Vec3::new(1.0, 0.0, 0.0)),
        (v2, Vec3::new(1.0, 1.0, 2.0)),
        (v3, Vec3::new(0.0, 1.0, 1.0)),
    ] {
        assert!(
            (got - want).length() < 1e-5,
            "vertex at {got}, expected {want}"
        );
    }
    // A joint index past the skin's joints is an error naming it.
    let (d, bin) = skinned_quad(5);
    let e = load_err(dir.path(), "bad-skin.gltf", &d, &bin);
    assert!(e.contains("JOINTS_0 of vertex 2 names joint 5"), "{e}");
}

/// The skinned quad with joint 1 animated (translation LINEAR, z 2 -> 4 over
/// a second): at 0.5 s the skin follows the animated joint, re-skinned on
/// the CPU (vertex 2 wholly, vertex 3 half).
#[test]
fn skins_follow_animated_joints() {
    use common::gltf_builder::f32s;
    let dir = tempfile::tempdir().unwrap();
    let (mut d, mut bin) = skinned_quad(1);
    let mut p = Parts::new();
    p.bin = std::mem::take(&mut bin);
    p.accessors = d["accessors"].as_array().unwrap().clone();
    p.views = d["bufferViews"].as_array().unwrap().clone();
    let times = p.add(&f32s(&[0.0, 1.0]), 5126, "SCALAR", 2);
    let values = p.add(&f32s(&[0.0, 1.0, 2.0, 0.0, 1.0, 4.0]), 5126, "VEC3", 2);
    d["accessors"] = json!(p.accessors);
    d["bufferViews"] = json!(p.views);
    d["buffers"][0]["byteLength"] = json!(p.bin.len());
    d["animations"] = json!([{
        "channels": [{"sampler": 0, "target": {"node": 2, "path": "translation"}}],
        "samplers": [{"input": times, "output": values, "interpolation": "LINEAR"}]
    }]);
    let path = write(dir.path(), "skin-anim.gltf", &d, &p.bin);
    let s = Scene::load_with(
        path.to_str().unwrap(),
        &vkwave::scene::LoadOptions {
            time: Some(0.5),
            ..Default::default()
        },
    )
    .unwrap();
    let v2 = s.triangles[0].p[2];
    let v3 = s.triangles[1].p[2];
    assert!((v2 - Vec3::new(1.0, 1.0, 3.0)).length() < 1e-5, "{v2}");
    assert!((v3 - Vec3::new(0.0, 1.0, 1.5)).length() < 1e-5, "{v3}");
}

/// KHR_animation_pointer channels have no target node, which the `gltf`
/// crate refuses: the file loads (its static pose), and a warning says that
/// animations are not played.
#[test]
fn animation_pointer_channels_load_and_animations_are_said_not_to_play() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let times = p.floats(&[0.0, 1.0], "SCALAR", 1);
    let values = p.floats(&[0.0, 0.0, 0.0, 1.0, 1.0, 1.0], "VEC3", 3);
    let mut d = quad_doc(&mut p, json!({}));
    d["accessors"] = json!(p.accessors);
    d["bufferViews"] = json!(p.views);
    d["buffers"][0]["byteLength"] = json!(p.bin.len());
    d["animations"] = json!([{
        "channels": [
            {"sampler": 0, "target": {"path": "pointer", "extensions": {"KHR_animation_pointer":
                {"pointer": "/nodes/0/translation"}}}},
            {"sampler": 0, "target": {"node": 0, "path": "translation"}}
        ],
        "samplers": [{"input": times, "output": values}]
    }, {
        "channels": [{"sampler": 0, "target": {"path": "pointer"}}],
        "samplers": [{"input": times, "output": values}]
    }]);
    d["extensionsUsed"] = json!(["KHR_animation_pointer"]);
    d["extensionsRequired"] = json!(["KHR_animation_pointer"]);
    let s = load_ok(dir.path(), "pointer.gltf", &d, &p.bin);
    assert_eq!(s.triangles.len(), 2);
    // The static pose: not the animation's.
    assert_eq!(s.triangles[0].p[0], Vec3::ZERO);
    assert!(
        s.warnings
            .iter()
            .any(|w| w.contains("2 animation(s) are not played")),
        "{:?}",
        s.warnings
    );
}

/// KHR_texture_transform on every textureInfo slot vkwave reads (core and
/// extension ones, each parsed on its own path): each slot gets its own
/// offset, rotation and scale, and a texCoord given by the transform's
/// override or by the textureInfo, and each must arrive in that slot's
/// TextureRef. The matrix follows the spec's worked example: offset [0, 1],
/// rotation 90 degrees and scale 0.5 map the unit uv square onto the
/// image's lower-left quadrant.
#[test]
fn every_texture_slot_keeps_its_own_transform_and_uv_set() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let img = common::gltf_builder::png_data_uri(1, 1, &[255, 255, 255, 255]);
    // (slot's place in Material::texture_slots, its rotation, scale,
    // offset, and how it names set 1: 0 none, 1 the override, 2 texCoord.)
    let params = |k: usize| {
        let k = k as f32;
        (
            0.05 * k,
            [1.0 + 0.1 * k, 2.0 - 0.1 * k],
            [0.1 + 0.01 * k, 0.2],
        )
    };
    let info = |k: usize| {
        let (rotation, scale, offset) = params(k);
        let mut tt = json!({"offset": offset, "rotation": rotation, "scale": scale});
        let mut info = json!({"index": 0});
        match k % 3 {
            1 => tt["texCoord"] = json!(1),
            2 => info["texCoord"] = json!(1),
            _ => {}
        }
        info["extensions"] = json!({"KHR_texture_transform": tt});
        info
    };
    let mut normal = info(2);
    normal["scale"] = json!(1.0);
    let material = json!({
        "pbrMetallicRoughness": {"baseColorTexture": info(0), "metallicRoughnessTexture": info(1)},
        "normalTexture": normal,
        "emissiveTexture": info(3),
        "emissiveFactor": [1.0, 1.0, 1.0],
        "extensions": {
            "KHR_materials_clearcoat": {"clearcoatFactor": 1.0, "clearcoatTexture": info(4),
                "clearcoatRoughnessTexture": info(5), "clearcoatNormalTexture": info(11)},
            "KHR_materials_sheen": {"sheenColorFactor": [1.0, 1.0, 1.0], "sheenColorTexture": info(6),
                "sheenRoughnessTexture": info(7)},
            "KHR_materials_specular": {"specularTexture": info(8), "specularColorTexture": info(9)},
            "KHR_materials_transmission": {"transmissionFactor": 0.5, "transmissionTexture": info(10)},
            "KHR_materials_anisotropy": {"anisotropyStrength": 0.5, "anisotropyTexture": info(12)},
            "KHR_materials_iridescence": {"iridescenceFactor": 1.0, "iridescenceTexture": info(13),
                "iridescenceThicknessTexture": info(14)},
            "KHR_materials_diffuse_transmission": {"diffuseTransmissionFactor": 0.5,
                "diffuseTransmissionTexture": info(15), "diffuseTransmissionColorTexture": info(16)}
        }
    });
    let mut d = quad_doc(
        &mut p,
        json!({
            "materials": [material],
            "textures": [{"source": 0}],
            "images": [{"uri": img}],
            "extensionsUsed": ["KHR_texture_transform", "KHR_materials_clearcoat", "KHR_materials_sheen",
                "KHR_materials_specular", "KHR_materials_transmission", "KHR_materials_anisotropy",
                "KHR_materials_iridescence", "KHR_materials_diffuse_transmission"]
        }),
    );
    with_two_uv_sets(&mut d, &mut p);
    let s = load_ok(dir.path(), "slots.gltf", &d, &p.bin);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let m = &s.materials[0];
    assert_eq!(m.uv_sets, [0, 1]);
    for (k, (t, _)) in m.texture_slots().iter().enumerate() {
        let t = t.unwrap_or_else(|| panic!("slot {k} has no texture"));
        let (rotation, scale, offset) = params(k);
        let (sin, cos) = rotation.sin_cos();
        let want = [
            [cos * scale[0], sin * scale[1], offset[0]],
            [-sin * scale[0], cos * scale[1], offset[1]],
        ];
        for (row, want_row) in t.transform.iter().zip(want) {
            for (got, w) in row.iter().zip(want_row) {
                assert!(
                    (got - w).abs() < 1e-6,
                    "slot {k}: {:?}, want {want:?}",
                    t.transform
                );
            }
        }
        assert_eq!(t.tex_coord, (k % 3 != 0) as u32, "slot {k}'s uv set");
    }
    // The spec's example, through the same matrix: the unit square's
    // corners land on the lower-left quadrant ([0, 0.5] x [0.5, 1]).
    let mut p = Parts::new();
    let tt =
        json!({"offset": [0.0, 1.0], "rotation": std::f32::consts::FRAC_PI_2, "scale": [0.5, 0.5]});
    let d = quad_doc(
        &mut p,
        json!({
            "materials": [{"emissiveTexture": {"index": 0, "extensions": {"KHR_texture_transform": tt}}}],
            "textures": [{"source": 0}],
            "images": [{"uri": common::gltf_builder::png_data_uri(1, 1, &[255, 255, 255, 255])}]
        }),
    );
    let s = load_ok(dir.path(), "example.gltf", &d, &p.bin);
    let t = s.materials[0].emissive_texture.unwrap().transform;
    for (u, v) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0), (0.5, 0.5)] {
        let st = [0, 1].map(|r| t[r][0] * u + t[r][1] * v + t[r][2]);
        assert!(
            (-1e-6..=0.5 + 1e-6).contains(&st[0]) && (0.5 - 1e-6..=1.0 + 1e-6).contains(&st[1]),
            "uv ({u}, {v}) -> {st:?}"
        );
    }
}
