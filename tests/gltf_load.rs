//! Tier 1: glTF loading from small files the tests write (external .bin,
//! data URI, .glb), and every malformed-input error naming what is wrong.

use base64::Engine as _;
use glam::Vec3;
use serde_json::{json, Value};
use vkwave::scene::{LightKind, Scene};

mod common;

use common::gltf_builder::{doc, glb, load_err, load_ok, quad_doc, write, Parts, QUAD};

#[test]
fn indexed_triangles_with_node_hierarchy_and_normals() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let pos = p.vec3(&QUAD);
    let nrm = p.vec3(&[[0.6, 0.0, 0.8]; 4]);
    let idx = p.indices(&[0, 1, 2, 0, 2, 3]);
    let meshes = json!([{"name": "quad", "primitives": [{"attributes": {"POSITION": pos, "NORMAL": nrm}, "indices": idx, "material": 0}]}]);
    // Parent translates by (10, 0, 0); child scales x by 2.
    let nodes = json!([{"translation": [10.0, 0.0, 0.0], "children": [1]}, {"scale": [2.0, 1.0, 1.0], "mesh": 0}]);
    let extra = json!({"materials": [{"name": "warm", "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.4, 0.2, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.5},
        "emissiveFactor": [1.0, 0.5, 0.25], "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 4.0}}}],
        "extensionsUsed": ["KHR_materials_emissive_strength"]});
    let path = write(
        dir.path(),
        "quad.gltf",
        &doc(&p, meshes, nodes, extra),
        &p.bin,
    );
    let s = Scene::load(path.to_str().unwrap()).unwrap();
    assert_eq!(s.triangles.len(), 2);
    let t = &s.triangles[0];
    assert_eq!(t.p[1], Vec3::new(12.0, 0.0, 0.0));
    // Inverse transpose of scale (2,1,1) applied to (0.6, 0, 0.8), normalised.
    let expected = Vec3::new(0.3, 0.0, 0.8).normalize();
    assert!((t.n[0] - expected).length() < 1e-5, "{:?}", t.n[0]);
    let m = &s.materials[0];
    assert_eq!(m.base_color.truncate(), Vec3::new(0.8, 0.4, 0.2));
    assert_eq!(m.emission, Vec3::new(4.0, 2.0, 1.0));
    assert_eq!(m.roughness, 0.5);
    assert!(s.camera.is_none());
    // The default camera frames the bounds.
    let cam = s.camera_or_default();
    assert!(cam.validate().is_ok());
}

#[test]
fn strips_fans_flat_normals_and_skipped_points() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let strip = p.vec3(&[
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
    ]);
    let fan = p.vec3(&[
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        [-1.0, 1.0, 0.0],
    ]);
    let meshes = json!([{"primitives": [
        {"attributes": {"POSITION": strip}, "mode": 5},
        {"attributes": {"POSITION": fan}, "mode": 6},
        {"attributes": {"POSITION": strip}, "mode": 0}
    ]}]);
    let path = write(
        dir.path(),
        "modes.gltf",
        &doc(&p, meshes, json!([{"mesh": 0}]), json!({})),
        &p.bin,
    );
    let s = Scene::load(path.to_str().unwrap()).unwrap();
    assert_eq!(s.triangles.len(), 2 + 3);
    assert_eq!(s.warnings.len(), 1, "{:?}", s.warnings);
    assert!(s.warnings[0].contains("Points"));
    // Strip winding alternates so both triangles face the same way.
    for t in &s.triangles {
        let n = (t.p[1] - t.p[0]).cross(t.p[2] - t.p[0]);
        assert!(n.z > 0.0, "consistent winding");
        assert_eq!(t.n[0], Vec3::Z, "flat normal when the mesh has none");
    }
    // No material: the glTF default material (metallic 1, roughness 1).
    assert_eq!(s.materials.len(), 1);
    assert_eq!(s.materials[0].metallic, 1.0);
}

#[test]
fn camera_and_punctual_lights_in_radiometric_units() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let pos = p.vec3(&QUAD);
    let meshes = json!([{"primitives": [{"attributes": {"POSITION": pos}}]}]);
    let nodes = json!([
        {"children": [1, 2, 3, 4], "mesh": 0},
        {"camera": 0, "translation": [0.0, 0.0, 5.0]},
        {"extensions": {"KHR_lights_punctual": {"light": 0}}, "translation": [1.0, 2.0, 3.0]},
        {"extensions": {"KHR_lights_punctual": {"light": 1}}, "rotation": [-std::f32::consts::FRAC_1_SQRT_2, 0.0, 0.0, std::f32::consts::FRAC_1_SQRT_2]},
        {"extensions": {"KHR_lights_punctual": {"light": 2}}}
    ]);
    let extra = json!({
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "aspectRatio": 1.5, "znear": 0.1}}],
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": [
            {"type": "point", "color": [1.0, 0.5, 0.0], "intensity": 683.0, "range": 10.0},
            {"type": "directional", "intensity": 6.83},
            {"type": "spot", "intensity": 68.3, "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.5}}
        ]}}
    });
    let path = write(
        dir.path(),
        "lights.gltf",
        &doc(&p, meshes, nodes, extra),
        &p.bin,
    );
    let s = Scene::load(path.to_str().unwrap()).unwrap();
    let cam = s.camera.unwrap();
    assert_eq!(cam.eye, Vec3::new(0.0, 0.0, 5.0));
    assert!((cam.target - Vec3::new(0.0, 0.0, 4.0)).length() < 1e-6);
    assert_eq!(cam.yfov, 0.8);
    assert_eq!(cam.aspect, Some(1.5));
    assert_eq!(s.lights.len(), 3);
    let point = &s.lights[0];
    assert_eq!(point.kind, LightKind::Point);
    assert_eq!(point.position, Vec3::new(1.0, 2.0, 3.0));
    assert!(
        (point.intensity - Vec3::new(1.0, 0.5, 0.0)).length() < 1e-6,
        "683 cd -> 1 W/sr"
    );
    assert_eq!(point.range, Some(10.0));
    let sun = &s.lights[1];
    assert_eq!(sun.kind, LightKind::Directional);
    assert!(
        (sun.direction - Vec3::NEG_Y).length() < 1e-5,
        "rotated -Z points down: {:?}",
        sun.direction
    );
    assert!((sun.intensity.x - 0.01).abs() < 1e-6);
    assert_eq!(
        s.lights[2].kind,
        LightKind::Spot {
            inner: 0.2,
            outer: 0.5
        }
    );
}

#[test]
fn glb_and_data_uri_load_like_the_gltf() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let pos = p.vec3(&QUAD);
    let idx = p.indices(&[0, 1, 2, 0, 2, 3]);
    let meshes = json!([{"primitives": [{"attributes": {"POSITION": pos}, "indices": idx}]}]);
    let mut d = doc(&p, meshes, json!([{"mesh": 0}]), json!({}));
    let reference =
        Scene::load(write(dir.path(), "ref.gltf", &d, &p.bin).to_str().unwrap()).unwrap();

    // data URI
    let mut du = d.clone();
    du["buffers"][0]["uri"] = json!(format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&p.bin)
    ));
    let path = dir.path().join("embedded.gltf");
    std::fs::write(&path, serde_json::to_vec(&du).unwrap()).unwrap();
    let embedded = Scene::load(path.to_str().unwrap()).unwrap();
    assert_eq!(embedded.triangles, reference.triangles);

    // .glb
    d["buffers"][0].as_object_mut().unwrap().remove("uri");
    let glb = glb(&d, &p.bin);
    let path = dir.path().join("binary.glb");
    std::fs::write(&path, glb).unwrap();
    let binary = Scene::load(path.to_str().unwrap()).unwrap();
    assert_eq!(binary.triangles, reference.triangles);
}

#[test]
fn accessor_out_of_range_names_the_accessor() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let pos = p.vec3(&QUAD);
    p.accessors[pos]["count"] = json!(400); // reads far past the view
    p.accessors[pos]["name"] = json!("corners");
    let meshes = json!([{"primitives": [{"attributes": {"POSITION": pos}}]}]);
    let e = load_err(
        dir.path(),
        "bad.gltf",
        &doc(&p, meshes, json!([{"mesh": 0}]), json!({})),
        &p.bin,
    );
    assert!(
        e.contains("accessor 0 'corners'") && e.contains("POSITION"),
        "{e}"
    );
    assert!(e.contains("bad.gltf"), "names the file: {e}");
}

#[test]
fn buffer_view_past_the_buffer_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let pos = p.vec3(&QUAD);
    let meshes = json!([{"primitives": [{"attributes": {"POSITION": pos}}]}]);
    let mut d = doc(&p, meshes, json!([{"mesh": 0}]), json!({}));
    d["bufferViews"][0]["byteLength"] = json!(4096);
    d["buffers"][0]["byteLength"] = json!(4096);
    // The file on disk is shorter than the buffer claims.
    let e = load_err(dir.path(), "short.gltf", &d, &p.bin);
    assert!(e.contains("buffer"), "{e}");
}

#[test]
fn index_out_of_range_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let pos = p.vec3(&QUAD);
    let idx = p.indices(&[0, 1, 7]);
    let meshes = json!([{"primitives": [{"attributes": {"POSITION": pos}, "indices": idx}]}]);
    let e = load_err(
        dir.path(),
        "idx.gltf",
        &doc(&p, meshes, json!([{"mesh": 0}]), json!({})),
        &p.bin,
    );
    assert!(e.contains("index 7") && e.contains("accessor 1"), "{e}");
}

#[test]
fn non_finite_transform_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let pos = p.vec3(&QUAD);
    let meshes = json!([{"primitives": [{"attributes": {"POSITION": pos}}]}]);
    // 1e39 overflows f32 to infinity.
    let nodes = json!([{"name": "broken", "translation": [1e39, 0.0, 0.0], "mesh": 0}]);
    let e = load_err(
        dir.path(),
        "inf.gltf",
        &doc(&p, meshes, nodes, json!({})),
        &p.bin,
    );
    assert!(
        e.contains("node 0 'broken'") && e.contains("non-finite"),
        "{e}"
    );
}

#[test]
fn nan_vertex_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let pos = p.vec3(&QUAD);
    let nan = f32::NAN.to_le_bytes();
    p.bin[12..16].copy_from_slice(&nan); // x of vertex 1
    let meshes = json!([{"primitives": [{"attributes": {"POSITION": pos}}]}]);
    let d = doc(&p, meshes, json!([{"mesh": 0}]), json!({}));
    let e = load_err(dir.path(), "nan.gltf", &d, &p.bin);
    assert!(e.contains("vertex 1") && e.contains("not finite"), "{e}");
}

#[test]
fn missing_and_garbage_files_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nope.gltf");
    let e = Scene::load(missing.to_str().unwrap())
        .unwrap_err()
        .to_string();
    assert!(e.contains("nope.gltf"), "{e}");
    let garbage = dir.path().join("garbage.gltf");
    std::fs::write(&garbage, b"{ this is not json").unwrap();
    let e = Scene::load(garbage.to_str().unwrap())
        .unwrap_err()
        .to_string();
    assert!(e.contains("garbage.gltf") && e.contains("parse"), "{e}");
    let e = Scene::load("not-a-scene").unwrap_err().to_string();
    assert!(e.contains("cornell"), "lists the built-ins: {e}");
}

#[test]
fn mesh_without_position_is_skipped_with_a_warning() {
    // Valid glTF (POSITION is optional; viewers skip such primitives).
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let nrm = p.vec3(&QUAD);
    let pos = p.vec3(&QUAD);
    let meshes = json!([{"name": "blob", "primitives": [
        {"attributes": {"NORMAL": nrm}},
        {"attributes": {"POSITION": pos}, "mode": 6}
    ]}]);
    let s = load_ok(
        dir.path(),
        "nopos.gltf",
        &doc(&p, meshes, json!([{"mesh": 0}]), json!({})),
        &p.bin,
    );
    assert_eq!(s.triangles.len(), 2);
    assert!(
        s.warnings
            .iter()
            .any(|w| w.contains("POSITION") && w.contains("'blob' primitive 0")),
        "{:?}",
        s.warnings
    );
}

#[test]
fn integer_properties_written_as_floats_load() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let mut d = quad_doc(&mut p, json!({}));
    d["accessors"][0]["count"] = json!(4.0);
    d["accessors"][1]["componentType"] = json!(5125.0);
    d["meshes"][0]["primitives"][0]["indices"] = json!(1.0);
    d["nodes"][0]["mesh"] = json!(0.0);
    let s = load_ok(dir.path(), "floats.gltf", &d, &p.bin);
    assert_eq!(s.triangles.len(), 2);
}

#[test]
fn scenes_without_scene_render_scene_zero_and_no_scene_is_empty() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let mut d = quad_doc(&mut p, json!({}));
    d.as_object_mut().unwrap().remove("scene");
    let s = load_ok(dir.path(), "first.gltf", &d, &p.bin);
    assert_eq!(s.triangles.len(), 2);
    d.as_object_mut().unwrap().remove("scenes");
    let s = load_ok(dir.path(), "none.gltf", &d, &p.bin);
    assert!(s.is_empty());
    assert!(
        s.warnings.iter().any(|w| w.contains("no scene")),
        "{:?}",
        s.warnings
    );
    // A scene whose nodes have no mesh: valid, empty, said.
    let mut d = quad_doc(&mut p, json!({}));
    d["nodes"] = json!([{"name": "empty"}]);
    let s = load_ok(dir.path(), "nomesh.gltf", &d, &p.bin);
    assert!(s.is_empty());
    assert!(
        s.warnings.iter().any(|w| w.contains("no triangles")),
        "{:?}",
        s.warnings
    );
}

#[test]
fn dangling_indices_are_errors_naming_the_property() {
    // Each of these made the gltf crate panic (or would): checked first.
    let dir = tempfile::tempdir().unwrap();
    type Edit = dyn Fn(&mut Value);
    let cases: &[(&str, &Edit, &str)] = &[
        (
            "position.gltf",
            &|d| d["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(99),
            "meshes[0].primitives[0].attributes.POSITION is 99",
        ),
        (
            "indices.gltf",
            &|d| d["meshes"][0]["primitives"][0]["indices"] = json!(7),
            "meshes[0].primitives[0].indices is 7",
        ),
        (
            "node.gltf",
            &|d| d["scenes"][0]["nodes"] = json!([3]),
            "scenes[0].nodes[0] is 3",
        ),
        (
            "child.gltf",
            &|d| d["nodes"][0]["children"] = json!([0, 5]),
            "nodes[0].children[1] is 5",
        ),
        (
            "view.gltf",
            &|d| d["accessors"][0]["bufferView"] = json!(9),
            "accessors[0].bufferView is 9",
        ),
        (
            "image.gltf",
            &|d| {
                d["images"] = json!([{"name": "nowhere", "mimeType": "image/png"}]);
                d["textures"] = json!([{"source": 0}]);
            },
            "images[0] 'nowhere' has neither a uri nor a bufferView",
        ),
        // Found by tests/gltf_fuzz.rs (each panicked inside the gltf crate):
        (
            "count0.gltf",
            &|d| d["accessors"][0]["count"] = json!(0),
            "accessors[0].count is 0",
        ),
        (
            "nomime.gltf",
            &|d| {
                d["images"] = json!([{"bufferView": 0}]);
                d["textures"] = json!([{"source": 0}]);
            },
            "images[0] has a bufferView but no mimeType",
        ),
        (
            "nulluri.gltf",
            &|d| {
                d["images"] = json!([{"uri": null}]);
                d["textures"] = json!([{"source": 0}]);
            },
            "images[0] '' has neither a uri nor a bufferView",
        ),
        (
            "huge.gltf",
            &|d| {
                d["accessors"][0]
                    .as_object_mut()
                    .unwrap()
                    .remove("bufferView");
                d["accessors"][0]["count"] = json!(2147483648u64);
            },
            "more than the 33554432 vkwave reads",
        ),
        (
            "shared.gltf",
            &|d| d["nodes"] = json!([{"children": [2]}, {"children": [2]}, {"mesh": 0}]),
            "nodes[2] has two parents",
        ),
        (
            "cycle.gltf",
            &|d| d["nodes"] = json!([{"children": [1]}, {"children": [0], "mesh": 0}]),
            "own ancestor",
        ),
        (
            "texture.gltf",
            &|d| {
                d["materials"] =
                    json!([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 4}}}])
            },
            "materials[0].pbrMetallicRoughness.baseColorTexture.index is 4",
        ),
        (
            "required.gltf",
            &|d| {
                d["extensionsUsed"] = json!(["EXT_made_up"]);
                d["extensionsRequired"] = json!(["EXT_made_up"]);
            },
            "requires extension 'EXT_made_up'",
        ),
    ];
    for (name, edit, expect) in cases {
        let mut p = Parts::new();
        let mut d = quad_doc(&mut p, json!({}));
        edit(&mut d);
        let e = load_err(dir.path(), name, &d, &p.bin);
        assert!(e.contains(expect) && e.contains(name), "{name}: {e}");
    }
}

#[test]
fn unknown_extensions_are_ignored_with_one_warning_each() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let mut d = quad_doc(
        &mut p,
        json!({"extensionsUsed": ["EXT_one", "EXT_two", "KHR_texture_transform"]}),
    );
    d["nodes"][0]["extensions"] = json!({"EXT_one": {"whatever": 1}});
    let s = load_ok(dir.path(), "ext.gltf", &d, &p.bin);
    assert_eq!(s.triangles.len(), 2);
    for e in ["EXT_one", "EXT_two"] {
        assert_eq!(
            s.warnings.iter().filter(|w| w.contains(e)).count(),
            1,
            "{:?}",
            s.warnings
        );
    }
    assert!(!s
        .warnings
        .iter()
        .any(|w| w.contains("KHR_texture_transform")));
}

#[test]
fn broken_glb_containers_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let mut d = quad_doc(&mut p, json!({}));
    d["buffers"][0].as_object_mut().unwrap().remove("uri");
    let good = glb(&d, &p.bin);
    let path = dir.path().join("good.glb");
    std::fs::write(&path, &good).unwrap();
    assert_eq!(
        Scene::load(path.to_str().unwrap()).unwrap().triangles.len(),
        2
    );
    for cut in [6, 13, 30, good.len() - 5] {
        let path = dir.path().join(format!("cut{cut}.glb"));
        std::fs::write(&path, &good[..cut]).unwrap();
        let e = Scene::load(path.to_str().unwrap()).unwrap_err().to_string();
        assert!(e.contains(&format!("cut{cut}.glb")), "{e}");
    }
}

#[test]
fn gpu_instancing_places_every_instance_and_hidden_nodes_are_skipped() {
    use common::gltf_builder::f32s;
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let pos = p.vec3(&QUAD);
    let idx = p.indices(&[0, 1, 2, 0, 2, 3]);
    let t = p.add(
        &f32s(&[0.0, 0.0, 0.0, 10.0, 0.0, 0.0, 0.0, 20.0, 0.0]),
        5126,
        "VEC3",
        3,
    );
    // Instance 2 turned a quarter about z: its +x edge points along +y.
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let r = p.add(
        &f32s(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, h, h]),
        5126,
        "VEC4",
        3,
    );
    let s = p.add(
        &f32s(&[1.0, 1.0, 1.0, 2.0, 2.0, 2.0, 1.0, 1.0, 1.0]),
        5126,
        "VEC3",
        3,
    );
    let meshes = json!([{"primitives": [{"attributes": {"POSITION": pos}, "indices": idx}]}]);
    let nodes = json!([
        {"children": [1, 2]},
        {"mesh": 0, "extensions": {"EXT_mesh_gpu_instancing":
            {"attributes": {"TRANSLATION": t, "ROTATION": r, "SCALE": s}}}},
        {"mesh": 0, "translation": [0.0, 0.0, 5.0],
         "extensions": {"KHR_node_visibility": {"visible": false}}}
    ]);
    let d = doc(
        &p,
        meshes,
        nodes,
        json!({"extensionsUsed": ["EXT_mesh_gpu_instancing", "KHR_node_visibility"],
               "extensionsRequired": ["EXT_mesh_gpu_instancing"]}),
    );
    let instanced = load_ok(dir.path(), "inst.gltf", &d, &p.bin);
    assert!(instanced.warnings.is_empty(), "{:?}", instanced.warnings);
    // The mesh is stored once and placed three times (a two-level BVH);
    // the hidden node adds none.
    assert_eq!(instanced.triangles.len(), 2);
    assert_eq!(instanced.instancing.meshes, vec![0..2]);
    assert_eq!(instanced.instancing.instances.len(), 3);
    let scene = instanced.flattened().unwrap();
    assert_eq!(scene.triangles.len(), 6);
    let corner = |i: usize| scene.triangles[2 * i].p[1]; // QUAD[1] = (1, 0, 0)
    assert!((corner(0) - Vec3::new(1.0, 0.0, 0.0)).length() < 1e-5);
    assert!(
        (corner(1) - Vec3::new(12.0, 0.0, 0.0)).length() < 1e-5,
        "{}",
        corner(1)
    );
    assert!(
        (corner(2) - Vec3::new(0.0, 21.0, 0.0)).length() < 1e-5,
        "{}",
        corner(2)
    );
    assert!(scene
        .triangles
        .iter()
        .all(|t| t.p.iter().all(|q| q.z.abs() < 1e-5)));
}

#[test]
fn accessors_without_views_are_zero_and_sparse_ones_substitute() {
    use common::gltf_builder::{f32s, u32s};
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let pos = p.vec3(&QUAD);
    let idx = p.indices(&[0, 1, 2, 0, 2, 3]);
    // Sparse: vertex 2 of the quad moves to (5, 5, 0).
    let sidx = p.add(&u32s(&[2]), 5125, "SCALAR", 1);
    let sval = p.add(&f32s(&[5.0, 5.0, 0.0]), 5126, "VEC3", 1);
    let (sidx_view, sval_view) = (
        p.accessors[sidx]["bufferView"].clone(),
        p.accessors[sval]["bufferView"].clone(),
    );
    p.accessors[pos]["sparse"] = json!({"count": 1,
        "indices": {"bufferView": sidx_view, "componentType": 5125},
        "values": {"bufferView": sval_view}});
    // NORMAL with no buffer view at all: zeros (then flat normals are used).
    p.accessors
        .push(json!({"componentType": 5126, "type": "VEC3", "count": 4}));
    let zero_normals = p.accessors.len() - 1;
    let meshes = json!([{"primitives": [{"attributes": {"POSITION": pos, "NORMAL": zero_normals}, "indices": idx}]}]);
    let d = doc(&p, meshes, json!([{"mesh": 0}]), json!({}));
    let s = load_ok(dir.path(), "sparse.gltf", &d, &p.bin);
    assert_eq!(s.triangles.len(), 2);
    assert_eq!(s.triangles[0].p[2], Vec3::new(5.0, 5.0, 0.0));
    assert_eq!(s.triangles[0].p[1], Vec3::new(1.0, 0.0, 0.0));
    // Zero normals fall back to the face normal.
    assert!(
        (s.triangles[0].n[0] - Vec3::Z).length() < 1e-6,
        "{:?}",
        s.triangles[0].n
    );
    // A POSITION accessor with no view: every vertex at the origin, so the
    // triangles are degenerate and skipped; the file still loads.
    let mut p = Parts::new();
    p.accessors
        .push(json!({"componentType": 5126, "type": "VEC3", "count": 3,
                            "min": [0.0, 0.0, 0.0], "max": [0.0, 0.0, 0.0]}));
    let meshes = json!([{"primitives": [{"attributes": {"POSITION": 0}}]}]);
    let mut d = doc(&p, meshes, json!([{"mesh": 0}]), json!({}));
    d.as_object_mut().unwrap().remove("buffers");
    d.as_object_mut().unwrap().remove("bufferViews");
    let s = load_ok(dir.path(), "zeros.gltf", &d, &p.bin);
    assert!(s.triangles.is_empty());
}

#[test]
fn quantized_attributes_load_as_the_spec_maps_them() {
    // KHR_mesh_quantization: u16 positions (not normalized), i8 normalized
    // normals, u8 normalized uvs.
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let mut pos_bytes = Vec::new();
    for v in [[0u16, 0, 0], [2, 0, 0], [2, 2, 0], [0, 2, 0]] {
        for c in v {
            pos_bytes.extend(c.to_le_bytes());
        }
        pos_bytes.extend([0, 0]); // 4-byte element alignment
    }
    let pos = p.add(&pos_bytes, 5123, "VEC3", 4);
    p.views[pos]["byteStride"] = json!(8);
    p.accessors[pos]["min"] = json!([0, 0, 0]);
    p.accessors[pos]["max"] = json!([2, 2, 0]);
    let nrm = p.add(
        &[0, 0, 127, 0, 0, 0, 127, 0, 0, 0, 127, 0, 0, 0, 127, 0],
        5120,
        "VEC3",
        4,
    );
    p.views[nrm]["byteStride"] = json!(4);
    p.accessors[nrm]["normalized"] = json!(true);
    let uv = p.add(&[0, 0, 255, 0, 255, 255, 0, 255], 5121, "VEC2", 4);
    p.accessors[uv]["normalized"] = json!(true);
    let idx = p.indices(&[0, 1, 2, 0, 2, 3]);
    let meshes = json!([{"primitives": [{"attributes": {"POSITION": pos, "NORMAL": nrm, "TEXCOORD_0": uv}, "indices": idx}]}]);
    let d = doc(
        &p,
        meshes,
        json!([{"mesh": 0, "scale": [0.5, 0.5, 0.5]}]),
        json!({"extensionsUsed": ["KHR_mesh_quantization"], "extensionsRequired": ["KHR_mesh_quantization"]}),
    );
    let s = load_ok(dir.path(), "quant.gltf", &d, &p.bin);
    assert_eq!(s.triangles.len(), 2);
    assert_eq!(s.triangles[0].p[2], Vec3::new(1.0, 1.0, 0.0));
    assert!((s.triangles[0].n[0] - Vec3::Z).length() < 1e-6);
    assert_eq!(s.triangles[0].uv[1], glam::Vec2::new(1.0, 0.0));
}

#[test]
fn buffer_uris_percent_encoded_absolute_and_file_load_and_missing_ones_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let d0 = quad_doc(&mut p, json!({}));
    std::fs::write(dir.path().join("my data.bin"), &p.bin).unwrap();
    let abs = dir.path().join("my data.bin");
    let abs = abs.to_str().unwrap().replace(' ', "%20");
    for (name, uri) in [
        ("pct.gltf", "my%20data.bin".to_string()),
        ("abs.gltf", abs.clone()),
        ("file.gltf", format!("file://{abs}")),
    ] {
        let mut d = d0.clone();
        d["buffers"][0]["uri"] = json!(uri);
        let path = dir.path().join(name);
        std::fs::write(&path, serde_json::to_vec(&d).unwrap()).unwrap();
        let s = Scene::load(path.to_str().unwrap()).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(s.triangles.len(), 2, "{name}");
    }
    let mut d = d0.clone();
    d["buffers"][0]["uri"] = json!("elsewhere.bin");
    let e = load_err(dir.path(), "missing.gltf", &d, &p.bin);
    assert!(
        e.contains("buffers[0]") && e.contains("elsewhere.bin") && e.contains("does not exist"),
        "{e}"
    );
}

#[test]
fn cameras_are_picked_by_index_or_name_and_orthographic_ones_load() {
    use vkwave::scene::LoadOptions;
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let mut d = quad_doc(
        &mut p,
        json!({"cameras": [
            {"name": "persp", "type": "perspective", "perspective": {"yfov": 0.5, "znear": 0.1}},
            {"name": "top", "type": "orthographic",
             "orthographic": {"xmag": 2.0, "ymag": 1.0, "znear": 0.1, "zfar": 100.0}},
            {"name": "unused", "type": "perspective", "perspective": {"yfov": 0.5, "znear": 0.1}}
        ]}),
    );
    d["nodes"] = json!([
        {"children": [1, 2, 3]},
        {"mesh": 0},
        {"camera": 0, "translation": [0.0, 0.0, 5.0]},
        {"camera": 1, "translation": [0.0, 0.0, 9.0]}
    ]);
    d["scenes"] = json!([{"nodes": [0]}]);
    let path = write(dir.path(), "cams.gltf", &d, &p.bin);
    let load = |camera: Option<&str>| {
        Scene::load_with(
            path.to_str().unwrap(),
            &LoadOptions {
                camera: camera.map(String::from),
                ..Default::default()
            },
        )
    };
    let first = load(None).unwrap().camera.unwrap();
    assert_eq!(first.ortho, None);
    assert_eq!(first.eye, Vec3::new(0.0, 0.0, 5.0));
    for pick in ["1", "top"] {
        let c = load(Some(pick)).unwrap().camera.unwrap();
        assert_eq!(c.ortho, Some(1.0), "{pick}");
        assert_eq!(c.aspect, Some(2.0), "{pick}");
        assert_eq!(c.eye, Vec3::new(0.0, 0.0, 9.0), "{pick}");
    }
    let e = load(Some("side")).unwrap_err().to_string();
    assert!(
        e.contains("no camera 'side'") && e.contains("1 'top'"),
        "{e}"
    );
    let e = load(Some("unused")).unwrap_err().to_string();
    assert!(e.contains("camera 2 is not used"), "{e}");
}

/// Normals that point against the winding (a mesh exported inside out)
/// are named in a warning: shading falls back to the flat face normal
/// there, which would otherwise look like faceting for no stated reason.
#[test]
fn normals_against_the_winding_are_named() {
    let dir = tempfile::tempdir().unwrap();
    for (z, warned) in [(1.0, false), (-1.0, true)] {
        let mut p = Parts::new();
        let mut d = quad_doc(&mut p, json!({}));
        let n = p.vec3(&[[0.0, 0.0, z]; 4]);
        d["accessors"] = json!(p.accessors);
        d["bufferViews"] = json!(p.views);
        d["buffers"][0]["byteLength"] = json!(p.bin.len());
        d["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = json!(n);
        let s = load_ok(dir.path(), "normals.gltf", &d, &p.bin);
        let found = s
            .warnings
            .iter()
            .any(|w| w.contains("against their winding"));
        assert_eq!(found, warned, "normal z {z}: {:?}", s.warnings);
    }
}

#[test]
fn meshes_used_by_several_nodes_are_instanced_unless_they_emit() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let pos = p.vec3(&QUAD);
    let idx = p.indices(&[0, 1, 2, 0, 2, 3]);
    let meshes = json!([
        {"primitives": [{"attributes": {"POSITION": pos}, "indices": idx, "material": 0}]},
        {"primitives": [{"attributes": {"POSITION": pos}, "indices": idx, "material": 1}]}
    ]);
    let materials = json!([
        {"name": "grey"},
        {"name": "lamp", "emissiveFactor": [1.0, 1.0, 1.0]}
    ]);
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let nodes = json!([
        {"mesh": 0},
        {"mesh": 0, "translation": [3.0, 0.0, 0.0], "scale": [1.0, 2.0, -1.0]},
        {"mesh": 0, "rotation": [0.0, 0.0, h, h], "translation": [0.0, 5.0, 0.0]},
        {"mesh": 1, "translation": [0.0, 0.0, 4.0]},
        {"mesh": 1, "translation": [0.0, 0.0, 8.0]}
    ]);
    let mut d = doc(&p, meshes, nodes, json!({}));
    d["materials"] = materials;
    d["scenes"] = json!([{"nodes": [0, 1, 2, 3, 4]}]);
    let s = load_ok(dir.path(), "shared.gltf", &d, &p.bin);
    // The grey quad once in object space, placed three times; the lamp,
    // an emitter, copied twice into world space (lights are sampled from
    // world triangles).
    assert_eq!(s.instancing.instances.len(), 3);
    assert_eq!(s.instancing.meshes.len(), 1);
    assert_eq!(s.world_triangle_count(), 4);
    assert_eq!(s.triangles.len(), 6);
    assert!(s.triangles[..4].iter().all(|t| t.material == 1));
    assert_eq!(s.placed_triangle_count(), 10);
    // The copies sit where the nodes put them.
    let flat = s.flattened().unwrap();
    let b = flat.bounds();
    assert!(
        (b.max.y - 6.0).abs() < 1e-5 && (b.max.x - 4.0).abs() < 1e-5,
        "{b:?}"
    );
    assert_eq!(s.bounds(), b);
}

/// Valid files the `gltf` crate alone refuses (issue: the last mile): each
/// loads with a warning naming what was left out, or fails naming the one
/// object that cannot be loaded.
#[test]
fn buffers_without_data_fail_only_what_reads_them() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    // A second buffer with no uri and no GLB chunk, which nothing reads.
    let mut d = quad_doc(&mut p, json!({}));
    d["buffers"]
        .as_array_mut()
        .unwrap()
        .push(json!({"byteLength": 64}));
    let s = load_ok(dir.path(), "unused.gltf", &d, &p.bin);
    assert_eq!(s.triangles.len(), 2);
    assert!(
        s.warnings
            .iter()
            .any(|w| w.contains("buffers[1]") && w.contains("no uri")),
        "{:?}",
        s.warnings
    );
    // An accessor of the scene's mesh in it: refused, naming the accessor.
    let views = d["bufferViews"].as_array().unwrap().len();
    let accessors = d["accessors"].as_array().unwrap().len();
    d["bufferViews"]
        .as_array_mut()
        .unwrap()
        .push(json!({"buffer": 1, "byteLength": 48}));
    d["accessors"]
        .as_array_mut()
        .unwrap()
        .push(json!({"bufferView": views, "componentType": 5126, "count": 4, "type": "VEC3"}));
    d["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = json!(accessors);
    let e = load_err(dir.path(), "used.gltf", &d, &p.bin);
    assert!(
        e.contains(&format!("accessor {accessors}"))
            && e.contains("NORMAL")
            && e.contains("buffers[1]"),
        "{e}"
    );
    // The same accessor used only by a mesh no node places: loads.
    d["meshes"][0]["primitives"][0]["attributes"]
        .as_object_mut()
        .unwrap()
        .remove("NORMAL");
    let mut unused_mesh = d["meshes"][0].clone();
    unused_mesh["primitives"][0]["attributes"]["NORMAL"] = json!(accessors);
    d["meshes"].as_array_mut().unwrap().push(unused_mesh);
    let s = load_ok(dir.path(), "unplaced.gltf", &d, &p.bin);
    assert_eq!(s.triangles.len(), 2);
}

#[test]
fn an_empty_scene_object_renders_the_background() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let mut d = quad_doc(&mut p, json!({}));
    d["scenes"] = json!([{"name": "nothing here"}]);
    let s = load_ok(dir.path(), "empty.gltf", &d, &p.bin);
    assert!(s.is_empty());
    assert!(
        s.warnings.iter().any(|w| w.contains("no triangles")),
        "{:?}",
        s.warnings
    );
}

#[test]
fn lights_of_an_unknown_type_are_skipped_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let mut d = quad_doc(
        &mut p,
        json!({"extensionsUsed": ["KHR_lights_punctual"],
            "extensions": {"KHR_lights_punctual": {"lights": [
                {"type": "area", "intensity": 5.0, "width": 2.0},
                {"type": "point", "intensity": 20.0},
                {"intensity": 3.0}]}}}),
    );
    d["nodes"] = json!([
        {"mesh": 0},
        {"translation": [0.0, 2.0, 0.0], "extensions": {"KHR_lights_punctual": {"light": 0}}},
        {"translation": [0.0, 3.0, 0.0], "extensions": {"KHR_lights_punctual": {"light": 1}}},
        {"translation": [0.0, 4.0, 0.0], "extensions": {"KHR_lights_punctual": {"light": 2}}}
    ]);
    d["scenes"] = json!([{"nodes": [0, 1, 2, 3]}]);
    let s = load_ok(dir.path(), "lights.gltf", &d, &p.bin);
    assert_eq!(s.lights.len(), 1, "{:?}", s.lights);
    assert_eq!(s.lights[0].kind, LightKind::Point);
    assert_eq!(s.lights[0].position, Vec3::new(0.0, 3.0, 0.0));
    for (i, ty) in [(0, "\"area\""), (2, "(none)")] {
        assert!(
            s.warnings
                .iter()
                .any(|w| w.contains(&format!("lights[{i}]")) && w.contains(ty)),
            "light {i}: {:?}",
            s.warnings
        );
    }
}

/// KHR_animation_pointer channels play at the time asked for, with the
/// node channels' interpolation: a material factor (LINEAR), a texture
/// transform the file does not state statically (made), a light's
/// intensity (STEP), the camera's field of view, and a node's visibility
/// (a boolean). Without a time the static pose loads.
#[test]
fn animation_pointers_play_material_texture_light_camera_and_visibility() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let times = p.floats(&[0.0, 2.0], "SCALAR", 1);
    let colours = p.floats(&[1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0], "VEC4", 4);
    let offsets = p.floats(&[0.0, 0.0, 0.5, 0.25], "VEC2", 2);
    let intensities = p.floats(&[10.0, 30.0], "SCALAR", 1);
    let fovs = p.floats(&[0.5, 1.0], "SCALAR", 1);
    let visible = p.floats(&[1.0, 0.0], "SCALAR", 1);
    let mut d = quad_doc(
        &mut p,
        json!({
            "extensionsUsed": ["KHR_animation_pointer", "KHR_lights_punctual", "KHR_texture_transform", "KHR_node_visibility"],
            "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 10.0}]}},
            "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [1.0, 0.0, 0.0, 1.0], "baseColorTexture": {"index": 0}}}],
            "textures": [{"source": 0}],
            "images": [{"uri": "data:image/png;base64,iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAAC0lEQVR4nGP4DwQACfsD/fteaysAAAAASUVORK5CYII="}],
            "cameras": [{"type": "perspective", "perspective": {"yfov": 0.5, "znear": 0.1}}],
        }),
    );
    d["meshes"][0]["primitives"][0]["material"] = json!(0);
    let mut second = d["meshes"][0].clone();
    second["primitives"][0]["material"] = json!(0);
    d["meshes"].as_array_mut().unwrap().push(second);
    d["nodes"] = json!([
        {"mesh": 0},
        {"translation": [0.0, 2.0, 0.0], "extensions": {"KHR_lights_punctual": {"light": 0}}},
        {"translation": [0.0, 0.0, 5.0], "camera": 0},
        {"mesh": 1, "translation": [5.0, 0.0, 0.0], "extensions": {"KHR_node_visibility": {"visible": true}}}
    ]);
    d["scenes"] = json!([{"nodes": [0, 1, 2, 3]}]);
    let pointer = |sampler: usize, ptr: &str| {
        json!({"sampler": sampler, "target": {"path": "pointer",
            "extensions": {"KHR_animation_pointer": {"pointer": ptr}}}})
    };
    let sampler = |output: usize, interp: &str| json!({"input": times, "output": output, "interpolation": interp});
    d["animations"] = json!([{"name": "everything", "channels": [
        pointer(0, "/materials/0/pbrMetallicRoughness/baseColorFactor"),
        pointer(1, "/materials/0/pbrMetallicRoughness/baseColorTexture/extensions/KHR_texture_transform/offset"),
        pointer(2, "/extensions/KHR_lights_punctual/lights/0/intensity"),
        pointer(3, "/cameras/0/perspective/yfov"),
        pointer(4, "/nodes/3/extensions/KHR_node_visibility/visible")
    ], "samplers": [
        sampler(colours, "LINEAR"), sampler(offsets, "LINEAR"), sampler(intensities, "STEP"),
        sampler(fovs, "LINEAR"), sampler(visible, "STEP")
    ]}]);
    let path = write(dir.path(), "pointers.gltf", &d, &p.bin);
    let at = |time: Option<f32>| {
        Scene::load_with(
            path.to_str().unwrap(),
            &vkwave::scene::LoadOptions {
                time,
                ..Default::default()
            },
        )
        .expect("the file loads")
    };
    let lm_per_w = {
        let s = at(None);
        10.0 / s.lights[0].intensity.x
    };
    for (time, colour, offset, intensity, fov, quads) in [
        (None, [1.0, 0.0, 0.0], [0.0, 0.0], 10.0, 0.5, 2),
        (Some(0.0), [1.0, 0.0, 0.0], [0.0, 0.0], 10.0, 0.5, 2),
        (Some(1.0), [0.5, 0.0, 0.5], [0.25, 0.125], 10.0, 0.75, 2),
        (Some(2.0), [0.0, 0.0, 1.0], [0.5, 0.25], 30.0, 1.0, 1),
    ] {
        let s = at(time);
        let m = &s.materials[0];
        assert!(
            (m.base_color.truncate() - Vec3::from(colour)).length() < 1e-5,
            "{time:?}: base colour {}",
            m.base_color
        );
        let t = m.base_color_texture.expect("the texture stays");
        assert!(
            (t.transform[0][2] - offset[0]).abs() < 1e-5
                && (t.transform[1][2] - offset[1]).abs() < 1e-5,
            "{time:?}: texture transform {:?}",
            t.transform
        );
        assert!(
            (s.lights[0].intensity.x * lm_per_w - intensity).abs() < 1e-3,
            "{time:?}: light {}",
            s.lights[0].intensity
        );
        let yfov = s.camera.as_ref().unwrap().yfov;
        assert!((yfov - fov).abs() < 1e-5, "{time:?}: yfov {yfov}");
        assert_eq!(s.triangles.len(), 2 * quads, "{time:?}: visible quads");
    }
}

/// Broken animations are errors naming the channel or sampler when they
/// are played (the fuzzer found the crate panicking on each of these once
/// mutants were loaded at a time).
#[test]
fn broken_animation_channels_are_named_errors() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = Parts::new();
    let times = p.floats(&[0.0, 1.0], "SCALAR", 1);
    let flat = p.floats(&[0.0, 0.0, 1.0, 1.0], "VEC2", 2);
    let moves = p.floats(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0], "VEC3", 3);
    let base = quad_doc(&mut p, json!({}));
    let cases = [
        (
            json!({"sampler": 3, "target": {"node": 0, "path": "translation"}}),
            json!({"input": times, "output": moves}),
            "channels[0].sampler",
        ),
        (
            json!({"sampler": 0, "target": {"node": 0, "path": "spin"}}),
            json!({"input": times, "output": moves}),
            "target.path",
        ),
        (
            json!({"sampler": 0, "target": {"node": 0, "path": "translation"}}),
            json!({"input": times, "output": moves, "interpolation": "SMOOTH"}),
            "interpolation",
        ),
        (
            json!({"sampler": 0, "target": {"node": 0, "path": "translation"}}),
            json!({"input": times, "output": flat}),
            "VEC3 floats",
        ),
        (
            json!({"sampler": 0, "target": {"node": 0, "path": "rotation"}}),
            json!({"input": moves, "output": moves}),
            "SCALAR floats",
        ),
    ];
    for (k, (channel, sampler, said)) in cases.into_iter().enumerate() {
        let mut d = base.clone();
        d["animations"] = json!([{"channels": [channel], "samplers": [sampler]}]);
        let path = write(dir.path(), &format!("anim{k}.gltf"), &d, &p.bin);
        let e = Scene::load_with(
            path.to_str().unwrap(),
            &vkwave::scene::LoadOptions {
                time: Some(0.5),
                ..Default::default()
            },
        )
        .expect_err("must be refused")
        .to_string();
        assert!(
            e.contains("animations[0]") && e.contains(said),
            "case {k}: {e}"
        );
    }
}
