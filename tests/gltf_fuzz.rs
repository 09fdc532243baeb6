//! Mutation fuzzing of the glTF loader: valid files (.gltf with an external
//! buffer and a data-URI image, and .glb) are mutated (numbers, indices,
//! strings, deleted keys, duplicated elements, flipped and truncated bytes)
//! and every mutant must load or fail with an error; none may panic. Seeded
//! and bounded: about 15 s by default, VKWAVE_FUZZ_SECONDS=N for longer, and
//! VKWAVE_FUZZ_SEED to change the sequence. Some mutants that load are
//! rendered too (8 x 8, Whitted megakernel, under validation). A mutant that panics is written to
//! `vkwave-fuzz-<seed>/` in the temporary folder (with the buffer it
//! references) and named in the failure; it then belongs in
//! `dangling_indices_are_errors_naming_the_property` (tests/gltf_load.rs) or
//! beside it as a permanent regression case.

mod common;

use common::gltf_builder::{doc, glb, png_data_uri, Parts};
use rand::Rng;
use serde_json::{json, Value};
use std::time::{Duration, Instant};
use vkwave::render::{Arch, Integrator, RenderOptions};
use vkwave::scene::Scene;

/// A small but feature-rich valid document: two primitives, normals, uvs,
/// a morph target, a skinned mesh, a meshopt-compressed mesh (its
/// parameters are what meshoptimizer's C asserts guard, so mutants of them
/// must be caught before it runs), a Draco-compressed mesh, a KTX2 texture,
/// a textured material, a camera, a light,
/// a node hierarchy.
fn base() -> (Value, Vec<u8>) {
    let mut p = Parts::new();
    let quad = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
    ];
    let pos = p.vec3(&quad);
    let nrm = p.vec3(&[[0.0, 0.0, 1.0]; 4]);
    let uv = p.floats(&[0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0], "VEC2", 2);
    let idx = p.indices(&[0, 1, 2, 0, 2, 3]);
    let lift = p.vec3(&[[0.0, 0.0, 0.5]; 4]);
    let joints = p.add(
        &[0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0],
        5121,
        "VEC4",
        4,
    );
    let weights = p.floats(&[1.0, 0.0, 0.0, 0.0].repeat(4), "VEC4", 4);
    let times = p.floats(&[0.0, 1.0], "SCALAR", 1);
    let moves = p.floats(&[2.0, 0.0, 0.0, 2.0, 1.0, 0.0], "VEC3", 3);
    let colours = p.floats(&[1.0, 1.0, 1.0, 1.0, 0.2, 0.4, 0.6, 1.0], "VEC4", 4);
    let fovs = p.floats(&[0.0, 0.8, 0.1, -0.1, 0.6, 0.0], "SCALAR", 1);
    let mut ibm = glam::Mat4::IDENTITY.to_cols_array().to_vec();
    ibm.extend(glam::Mat4::from_translation(glam::Vec3::new(0.0, -1.0, 0.0)).to_cols_array());
    let ibm = p.floats(&ibm, "MAT4", 16);
    // The quad again, compressed with meshoptimizer into buffer 0 and
    // decoded into views of fallback buffer 1.
    let vb = meshopt::encoding::encode_vertex_buffer(&quad).unwrap();
    let ib = meshopt::encoding::encode_index_buffer(&[0, 1, 2, 0, 2, 3], 4).unwrap();
    let mut packed = Vec::new();
    for (bytes, stride, count, mode, raw) in
        [(&vb, 12, 4, "ATTRIBUTES", 48), (&ib, 4, 6, "TRIANGLES", 24)]
    {
        while p.bin.len() % 4 != 0 {
            p.bin.push(0);
        }
        let at = p.bin.len();
        p.bin.extend_from_slice(bytes);
        let fallback_at = if mode == "ATTRIBUTES" { 0 } else { 48 };
        p.views.push(
            json!({"buffer": 1, "byteOffset": fallback_at, "byteLength": raw,
            "extensions": {"EXT_meshopt_compression": {"buffer": 0, "byteOffset": at,
                "byteLength": bytes.len(), "byteStride": stride, "count": count, "mode": mode}}}),
        );
        let (component, ty) = if mode == "ATTRIBUTES" {
            (5126, "VEC3")
        } else {
            (5125, "SCALAR")
        };
        p.accessors.push(
            json!({"bufferView": p.views.len() - 1, "componentType": component,
            "type": ty, "count": count}),
        );
        packed.push(p.accessors.len() - 1);
    }
    p.accessors[packed[0]]["min"] = json!([0.0, 0.0, 0.0]);
    p.accessors[packed[0]]["max"] = json!([1.0, 1.0, 0.0]);
    // And compressed with Draco: a stream in a view of buffer 0, read
    // through accessors that have no buffer view.
    let uvs = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
    let (stream, pos_id, uv_id) =
        common::gltf_builder::draco_mesh(&quad, Some(&uvs), &[0, 1, 2, 0, 2, 3]);
    while p.bin.len() % 4 != 0 {
        p.bin.push(0);
    }
    p.views
        .push(json!({"buffer": 0, "byteOffset": p.bin.len(), "byteLength": stream.len()}));
    p.bin.extend_from_slice(&stream);
    let draco_view = p.views.len() - 1;
    p.accessors
        .push(json!({"componentType": 5126, "type": "VEC3", "count": 4,
        "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0]}));
    p.accessors
        .push(json!({"componentType": 5126, "type": "VEC2", "count": 4}));
    p.accessors
        .push(json!({"componentType": 5125, "type": "SCALAR", "count": 6}));
    let draco = p.accessors.len() - 3;
    // A KTX2 / Basis Universal image in a buffer view (byte mutations of the
    // .glb reach the transcoder).
    let ktx2 = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/ktx2/rg_etc1s.ktx2"
    ))
    .unwrap();
    while p.bin.len() % 4 != 0 {
        p.bin.push(0);
    }
    p.views
        .push(json!({"buffer": 0, "byteOffset": p.bin.len(), "byteLength": ktx2.len()}));
    p.bin.extend_from_slice(&ktx2);
    let ktx2_view = p.views.len() - 1;
    let meshes = json!([{"name": "quad", "weights": [0.5], "primitives": [
        {"attributes": {"POSITION": pos, "NORMAL": nrm, "TEXCOORD_0": uv}, "indices": idx, "material": 0,
         "targets": [{"POSITION": lift}]},
        {"attributes": {"POSITION": pos}, "mode": 5}
    ]}, {"name": "skinned", "primitives": [
        {"attributes": {"POSITION": pos, "JOINTS_0": joints, "WEIGHTS_0": weights}, "indices": idx}
    ]}, {"name": "packed", "primitives": [
        {"attributes": {"POSITION": packed[0]}, "indices": packed[1]}
    ]}, {"name": "draco", "primitives": [
        {"attributes": {"POSITION": draco, "TEXCOORD_0": draco + 1}, "indices": draco + 2,
         "material": 1,
         "extensions": {"KHR_draco_mesh_compression": {"bufferView": draco_view,
            "attributes": {"POSITION": pos_id, "TEXCOORD_0": uv_id.unwrap()}}}}
    ]}]);
    let nodes = json!([
        {"children": [1, 2, 3, 4, 5], "translation": [0.0, 0.0, -3.0]},
        {"mesh": 0, "rotation": [0.0, 0.0, 0.0, 1.0]},
        {"camera": 0, "translation": [0.5, 0.5, 4.0],
         "extensions": {"KHR_lights_punctual": {"light": 0}}},
        {"mesh": 1, "skin": 0},
        {"mesh": 2, "translation": [2.0, 0.0, 0.0]},
        {"mesh": 3, "translation": [-2.0, 0.0, 0.0]}
    ]);
    let texel = png_data_uri(
        2,
        2,
        &[
            255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 255, 255,
        ],
    );
    let mut d = doc(
        &p,
        meshes,
        nodes,
        json!({
            "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0},
                           "metallicFactor": 0.0, "roughnessFactor": 0.5}},
                          {"pbrMetallicRoughness": {"baseColorTexture": {"index": 1}}}],
            "textures": [{"source": 0, "sampler": 0},
                         {"extensions": {"KHR_texture_basisu": {"source": 1}}}],
            "samplers": [{"magFilter": 9728, "wrapS": 33648}],
            "images": [{"uri": texel}, {"bufferView": ktx2_view, "mimeType": "image/ktx2"}],
            "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}],
            "skins": [{"joints": [1, 2], "inverseBindMatrices": ibm}],
            "extensionsUsed": ["KHR_lights_punctual", "EXT_meshopt_compression",
                               "KHR_draco_mesh_compression", "KHR_texture_basisu"],
            "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 50.0}]}}
        }),
    );
    d["buffers"].as_array_mut().unwrap().push(
        json!({"byteLength": 72, "extensions": {"EXT_meshopt_compression": {"fallback": true}}}),
    );
    // An animation with a node channel and KHR_animation_pointer channels
    // (played on the mutants loaded at a time).
    d["animations"] = json!([{"channels": [
        {"sampler": 0, "target": {"node": 4, "path": "translation"}},
        {"sampler": 1, "target": {"path": "pointer", "extensions": {"KHR_animation_pointer":
            {"pointer": "/materials/0/pbrMetallicRoughness/baseColorFactor"}}}},
        {"sampler": 2, "target": {"path": "pointer", "extensions": {"KHR_animation_pointer":
            {"pointer": "/cameras/0/perspective/yfov"}}}}
    ], "samplers": [
        {"input": times, "output": moves},
        {"input": times, "output": colours, "interpolation": "STEP"},
        {"input": times, "output": fovs, "interpolation": "CUBICSPLINE"}
    ]}]);
    d["extensionsUsed"]
        .as_array_mut()
        .unwrap()
        .push(json!("KHR_animation_pointer"));
    (d, p.bin)
}

/// Every (path to a) value in the tree.
fn paths(v: &Value, at: &mut Vec<Vec<Value>>, cur: &mut Vec<Value>) {
    at.push(cur.clone());
    match v {
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                cur.push(json!(i));
                paths(x, at, cur);
                cur.pop();
            }
        }
        Value::Object(m) => {
            for (k, x) in m {
                cur.push(json!(k));
                paths(x, at, cur);
                cur.pop();
            }
        }
        _ => {}
    }
}

fn get_mut<'a>(v: &'a mut Value, path: &[Value]) -> Option<&'a mut Value> {
    let mut cur = v;
    for k in path {
        cur = match k {
            Value::String(s) => cur.get_mut(s.as_str())?,
            Value::Number(n) => cur.get_mut(n.as_u64()? as usize)?,
            _ => return None,
        };
    }
    Some(cur)
}

const NUMBERS: &[f64] = &[
    -1.0,
    0.0,
    1.0,
    2.0,
    3.0,
    7.0,
    255.0,
    4096.0,
    65535.0,
    2147483648.0,
    4294967297.0,
    1e30,
    -1e30,
    0.5,
    5120.0,
    5121.0,
    5123.0,
    5125.0,
    5126.0,
    34962.0,
];

/// One JSON-level mutation.
fn mutate_json(d: &mut Value, r: &mut impl Rng) {
    let mut all = Vec::new();
    paths(d, &mut all, &mut Vec::new());
    let path = &all[r.random_range(0..all.len())];
    let Some(v) = get_mut(d, path) else { return };
    match r.random_range(0..7) {
        0 | 1 => *v = json!(NUMBERS[r.random_range(0..NUMBERS.len())]),
        2 => *v = json!(r.random_range(-3i64..40)),
        3 => {
            *v = [
                json!(null),
                json!("x"),
                json!([]),
                json!({}),
                json!(true),
                json!("data:,"),
            ][r.random_range(0..6)]
            .clone()
        }
        4 => {
            if let Value::Object(m) = v {
                if !m.is_empty() {
                    let k = m.keys().nth(r.random_range(0..m.len())).cloned().unwrap();
                    m.remove(&k);
                }
            }
        }
        5 => {
            if let Value::Array(a) = v {
                if !a.is_empty() {
                    let x = a[r.random_range(0..a.len())].clone();
                    a.push(x);
                }
            }
        }
        _ => {
            if let Value::String(s) = v {
                s.push_str(["#", "%20", "../", "\u{0}", "é"][r.random_range(0..5)]);
            }
        }
    }
}

/// One byte-level mutation: flips, overwrites or truncates.
fn mutate_bytes(b: &mut Vec<u8>, r: &mut impl Rng) {
    if b.is_empty() {
        return;
    }
    match r.random_range(0..3) {
        0 => {
            let i = r.random_range(0..b.len());
            b[i] ^= 1 << r.random_range(0..8);
        }
        1 => {
            let i = r.random_range(0..b.len());
            b[i] = [0, 0xFF, b'"', b'{', b'9', b','][r.random_range(0..6)];
        }
        _ => {
            let n = r.random_range(0..b.len());
            b.truncate(n);
        }
    }
}

#[test]
fn mutated_gltf_files_load_or_fail_cleanly() {
    let seconds: u64 = std::env::var("VKWAVE_FUZZ_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(15);
    let seed: u64 = std::env::var("VKWAVE_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20261215);
    let mut r = common::rng(seed);
    let dir = tempfile::tempdir().unwrap();
    let (base_doc, bin) = base();
    std::fs::write(dir.path().join("data.bin"), &bin).unwrap();
    let mut glb_doc = base_doc.clone();
    glb_doc["buffers"][0].as_object_mut().unwrap().remove("uri");
    // The base files are valid.
    let gltf_path = dir.path().join("base.gltf");
    std::fs::write(&gltf_path, serde_json::to_vec(&base_doc).unwrap()).unwrap();
    assert_eq!(
        Scene::load(gltf_path.to_str().unwrap())
            .unwrap()
            .triangles
            .len(),
        10
    );
    let base_scene = Scene::load(gltf_path.to_str().unwrap()).unwrap();
    assert_eq!(base_scene.images[1].width, 8, "the KTX2 image transcodes");
    let glb_path = dir.path().join("base.glb");
    std::fs::write(&glb_path, glb(&glb_doc, &bin)).unwrap();
    assert_eq!(
        Scene::load(glb_path.to_str().unwrap())
            .unwrap()
            .triangles
            .len(),
        10
    );

    // Mutants that load are rendered with the quick-to-compile Whitted
    // megakernel; the base scene first, so that pipeline creation (seconds
    // with a cold shader cache) is not taken from the fuzzing time.
    let opts = RenderOptions {
        width: 8,
        height: 8,
        spp: 1,
        integrator: Integrator::Whitted,
        arch: Arch::Megakernel,
        ..Default::default()
    };
    let render = |scene: &Scene| {
        common::with_gpu(|gpu| {
            let gs = gpu.upload(scene).map_err(|e| e.to_string())?;
            gpu.render(&gs, &opts, &mut |_| {})
                .map(|rep| rep.film)
                .map_err(|e| e.to_string())
        })
    };
    render(&Scene::load(gltf_path.to_str().unwrap()).unwrap()).expect("the base file renders");

    // Panics are caught per mutant, and reported together.
    std::panic::set_hook(Box::new(|_| {}));
    let start = Instant::now();
    let (mut tried, mut loaded, mut rendered) = (0, 0, 0);
    let mut panics = Vec::new();
    while start.elapsed() < Duration::from_secs(seconds) {
        tried += 1;
        let as_glb = r.random_bool(0.3);
        let mut d = if as_glb {
            glb_doc.clone()
        } else {
            base_doc.clone()
        };
        for _ in 0..r.random_range(1..4) {
            mutate_json(&mut d, &mut r);
        }
        let mut bytes = if as_glb {
            glb(&d, &bin)
        } else {
            serde_json::to_vec(&d).unwrap()
        };
        if r.random_bool(0.25) {
            mutate_bytes(&mut bytes, &mut r);
        }
        let name = format!("mutant{tried}.{}", if as_glb { "glb" } else { "gltf" });
        let path = dir.path().join(&name);
        std::fs::write(&path, &bytes).unwrap();
        let t0 = Instant::now();
        // Every other mutant is loaded at a time: its animation plays.
        let opts = vkwave::scene::LoadOptions {
            time: (tried % 2 == 1).then_some(0.5),
            ..Default::default()
        };
        let result = std::panic::catch_unwind(|| Scene::load_with(path.to_str().unwrap(), &opts));
        assert!(
            t0.elapsed() < Duration::from_secs(5),
            "{name} took {:?} to load",
            t0.elapsed()
        );
        match result {
            Err(p) => {
                let what = p
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default();
                let keep_dir = std::env::temp_dir().join(format!("vkwave-fuzz-{seed}"));
                std::fs::create_dir_all(&keep_dir).unwrap();
                std::fs::write(keep_dir.join("data.bin"), &bin).unwrap();
                let keep = keep_dir.join(&name);
                std::fs::write(&keep, &bytes).unwrap();
                panics.push(format!("{}: {what}", keep.display()));
            }
            Ok(Err(e)) => assert!(!e.to_string().is_empty()),
            Ok(Ok(scene)) => {
                loaded += 1;
                // Every 25th loadable mutant is rendered as well.
                if loaded % 25 == 1 && !scene.is_empty() {
                    let film = render(&scene);
                    if let Ok(film) = film {
                        assert!(film.pixels.iter().all(|p| p.iter().all(|c| c.is_finite())));
                        rendered += 1;
                    }
                }
            }
        }
    }
    let _ = std::panic::take_hook();
    eprintln!(
        "{tried} mutants: {loaded} loaded, {rendered} rendered, {} panicked",
        panics.len()
    );
    assert!(tried > 100, "only {tried} mutants in {seconds} s");
    assert!(
        loaded > 0,
        "no mutant loaded: the mutations are too destructive to test anything"
    );
    assert!(
        panics.is_empty(),
        "mutants that panicked:\n{}",
        panics.join("\n")
    );
}
