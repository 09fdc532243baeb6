//! KHR_draco_mesh_compression: each compressed primitive is decoded with the
//! `draco-core` crate (a pure-Rust Draco decoder, bit-compatible with
//! Google's C++ library) and rewritten as an ordinary one. The decoded
//! attributes and indices go into one new buffer appended to the file's, and
//! the primitive's accessors are replaced by new ones over it (floats, or
//! unsigned shorts for JOINTS_n, and u32 indices), so everything after this
//! reads them as any other accessor.
//!
//! The decoder runs with ceilings on what one stream may produce and inside a
//! panic guard, so a corrupt stream is an error naming the mesh and
//! primitive, never a crash or an unbounded allocation.

use serde_json::{json, Value};

/// Ceilings on one primitive's decoded geometry (the `gltf` loader's own
/// accessor limit is 32M elements).
const MAX_POINTS: u64 = 1 << 25;
const MAX_FACES: u64 = 1 << 25;
const MAX_DECODED_BYTES: u64 = 1 << 30;

/// Components of an accessor `type` usable for a vertex attribute.
fn components(ty: &str) -> Option<usize> {
    match ty {
        "SCALAR" => Some(1),
        "VEC2" => Some(2),
        "VEC3" => Some(3),
        "VEC4" => Some(4),
        _ => None,
    }
}

/// The largest value of a normalized integer component type (0: a float).
fn normalized_max(component_type: u64) -> f32 {
    match component_type {
        5120 => 127.0,
        5121 => 255.0,
        5122 => 32767.0,
        5123 => 65535.0,
        _ => 0.0,
    }
}

/// One primitive's decoded data, appended to `out`.
struct Appended {
    /// (semantic, accessor JSON) for each decoded attribute.
    attributes: Vec<(String, Value)>,
    indices: Option<Value>,
}

/// Whether some primitive of `document` is Draco-compressed.
pub fn used(document: &gltf::Document) -> bool {
    document.meshes().any(|m| {
        m.primitives()
            .any(|p| p.extension_value("KHR_draco_mesh_compression").is_some())
    })
}

/// Decodes every Draco-compressed primitive of the document `json` and
/// returns the rewritten JSON. The decoded data become one new buffer,
/// pushed onto `buffers` (which holds one entry per buffer of `json`).
pub fn decode(
    json: &[u8],
    buffers: &mut Vec<gltf::buffer::Data>,
    warnings: &mut Vec<String>,
) -> Result<Vec<u8>, String> {
    let mut root: Value = serde_json::from_slice(json).map_err(|e| format!("cannot parse: {e}"))?;
    let compressed = |p: &Value| {
        p.get("extensions")
            .and_then(|e| e.get("KHR_draco_mesh_compression"))
            .is_some()
    };
    let buffer_index = buffers.len();
    let mut out: Vec<u8> = Vec::new();
    let mut new_views: Vec<Value> = Vec::new();
    let mut new_accessors: Vec<Value> = Vec::new();
    let view_base = root
        .get("bufferViews")
        .and_then(Value::as_array)
        .map_or(0, Vec::len);
    let accessor_base = root
        .get("accessors")
        .and_then(Value::as_array)
        .map_or(0, Vec::len);
    let mesh_count = root
        .get("meshes")
        .and_then(Value::as_array)
        .map_or(0, Vec::len);
    for mi in 0..mesh_count {
        let prim_count = root["meshes"][mi]
            .get("primitives")
            .and_then(Value::as_array)
            .map_or(0, Vec::len);
        for pi in 0..prim_count {
            let prim = &root["meshes"][mi]["primitives"][pi];
            if !compressed(prim) {
                continue;
            }
            let what =
                format!("meshes[{mi}].primitives[{pi}].extensions.KHR_draco_mesh_compression");
            let mut emit = |bytes: &[u8]| -> usize {
                while out.len() % 4 != 0 {
                    out.push(0);
                }
                let at = out.len();
                out.extend_from_slice(bytes);
                new_views.push(json!({
                    "buffer": buffer_index, "byteOffset": at, "byteLength": bytes.len()
                }));
                view_base + new_views.len() - 1
            };
            let decoded = decode_primitive(&root, prim, buffers, &what, &mut emit)?;
            let prim = &mut root["meshes"][mi]["primitives"][pi];
            let obj = prim
                .as_object_mut()
                .ok_or_else(|| format!("{what}: the primitive is not an object"))?;
            for (semantic, accessor) in decoded.attributes {
                new_accessors.push(accessor);
                obj.entry("attributes")
                    .or_insert_with(|| json!({}))
                    .as_object_mut()
                    .ok_or_else(|| format!("{what}: attributes is not an object"))?
                    .insert(semantic, json!(accessor_base + new_accessors.len() - 1));
            }
            match decoded.indices {
                Some(accessor) => {
                    new_accessors.push(accessor);
                    obj.insert(
                        "indices".into(),
                        json!(accessor_base + new_accessors.len() - 1),
                    );
                }
                None => {
                    obj.remove("indices");
                }
            }
            if obj.remove("targets").is_some() {
                warnings.push(format!(
                    "mesh {mi} primitive {pi}: the morph targets of a Draco-compressed primitive are not applied (Draco reorders its vertices)"
                ));
            }
            if let Some(ext) = obj.get_mut("extensions").and_then(Value::as_object_mut) {
                ext.remove("KHR_draco_mesh_compression");
            }
        }
    }
    let push_all = |root: &mut Value, key: &str, items: Vec<Value>| {
        let arr = root
            .as_object_mut()
            .map(|o| o.entry(key).or_insert_with(|| json!([])));
        if let Some(Value::Array(a)) = arr {
            a.extend(items);
        }
    };
    push_all(&mut root, "bufferViews", new_views);
    push_all(&mut root, "accessors", new_accessors);
    push_all(
        &mut root,
        "buffers",
        vec![json!({ "byteLength": out.len() })],
    );
    while out.len() % 4 != 0 {
        out.push(0);
    }
    buffers.push(gltf::buffer::Data(out));
    serde_json::to_vec(&root).map_err(|e| format!("cannot rewrite the Draco primitives: {e}"))
}

/// The bytes of buffer view `v`, bounds-checked.
fn view_bytes<'b>(
    root: &Value,
    v: u64,
    buffers: &'b [gltf::buffer::Data],
    what: &str,
) -> Result<&'b [u8], String> {
    let view = root
        .get("bufferViews")
        .and_then(|vs| vs.get(v as usize))
        .ok_or_else(|| format!("{what}: bufferView {v} does not exist"))?;
    let num = |k: &str| view.get(k).and_then(Value::as_u64);
    let buffer = num("buffer").ok_or_else(|| format!("{what}: bufferView {v} has no buffer"))?;
    let offset = num("byteOffset").unwrap_or(0);
    let length = num("byteLength").unwrap_or(0);
    buffers
        .get(buffer as usize)
        .and_then(|b| {
            let end = offset.checked_add(length)?;
            b.0.get(usize::try_from(offset).ok()?..usize::try_from(end).ok()?)
        })
        .ok_or_else(|| {
            format!("{what}: bufferView {v} (bytes {offset}..+{length}) runs past buffer {buffer}")
        })
}

fn decode_primitive(
    root: &Value,
    prim: &Value,
    buffers: &[gltf::buffer::Data],
    what: &str,
    emit: &mut dyn FnMut(&[u8]) -> usize,
) -> Result<Appended, String> {
    use draco_core::decode_limits::DecodeLimits;
    let ext = &prim["extensions"]["KHR_draco_mesh_compression"];
    let mode = prim.get("mode").and_then(Value::as_u64).unwrap_or(4);
    if mode != 4 && mode != 0 {
        return Err(format!(
            "{what}: Draco compresses triangles (mode 4) and points (mode 0), not mode {mode}"
        ));
    }
    let view = ext
        .get("bufferView")
        .and_then(Value::as_u64)
        .ok_or_else(|| format!("{what} has no bufferView"))?;
    let bytes = view_bytes(root, view, buffers, what)?;
    let map = ext
        .get("attributes")
        .and_then(Value::as_object)
        .ok_or_else(|| format!("{what} has no attributes"))?;
    let limits = DecodeLimits::default()
        .with_max_points(MAX_POINTS)
        .with_max_faces(MAX_FACES)
        .with_max_decoded_bytes(MAX_DECODED_BYTES);
    let decoded = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let mut buffer = draco_core::DecoderBuffer::new(bytes).with_limits(limits);
        let mut mesh = draco_core::Mesh::new();
        draco_core::MeshDecoder::new()
            .decode(&mut buffer, &mut mesh)
            .map(|()| mesh)
    }));
    let mesh = match decoded {
        Ok(Ok(mesh)) => mesh,
        Ok(Err(e)) => return Err(format!("{what}: the Draco stream does not decode: {e}")),
        Err(_) => return Err(format!("{what}: the Draco decoder failed on this stream")),
    };
    let points = mesh.num_points();
    let mut attributes = Vec::new();
    for (semantic, id) in map {
        let id = id
            .as_u64()
            .and_then(|i| u32::try_from(i).ok())
            .ok_or_else(|| format!("{what}: attribute {semantic} has no valid Draco id"))?;
        let att = mesh.attribute_by_unique_id(id).ok_or_else(|| {
            format!("{what}: attribute {semantic} names Draco id {id}, which the stream lacks")
        })?;
        // The accessor the primitive names describes the decoded format.
        let accessor = prim
            .get("attributes")
            .and_then(|a| a.get(semantic))
            .and_then(Value::as_u64)
            .and_then(|a| root.get("accessors")?.get(a as usize));
        let ty = accessor
            .and_then(|a| a.get("type"))
            .and_then(Value::as_str)
            .unwrap_or(match att.num_components() {
                1 => "SCALAR",
                2 => "VEC2",
                3 => "VEC3",
                _ => "VEC4",
            });
        let n = components(ty)
            .ok_or_else(|| format!("{what}: attribute {semantic} has accessor type {ty}"))?;
        let mut values = att.read_f32s(points, n);
        let integer = !matches!(
            att.data_type(),
            draco_core::DataType::Float32 | draco_core::DataType::Float64
        );
        let normalized = accessor
            .and_then(|a| a.get("normalized"))
            .and_then(Value::as_bool)
            .unwrap_or(false);
        let max = normalized_max(
            accessor
                .and_then(|a| a.get("componentType"))
                .and_then(Value::as_u64)
                .unwrap_or(5126),
        );
        if integer && normalized && max > 0.0 {
            for v in &mut values {
                *v = (*v / max).max(-1.0);
            }
        }
        let (component_type, data) = if semantic.starts_with("JOINTS_") {
            let mut data = Vec::with_capacity(values.len() * 2);
            for &v in &values {
                if !(0.0..=65535.0).contains(&v) || v.fract() != 0.0 {
                    return Err(format!("{what}: {semantic} holds {v}, not a joint index"));
                }
                data.extend_from_slice(&(v as u16).to_le_bytes());
            }
            (5123, data)
        } else {
            (5126, bytemuck::cast_slice::<f32, u8>(&values).to_vec())
        };
        let view = emit(&data);
        let mut acc = json!({
            "bufferView": view, "componentType": component_type, "type": ty, "count": points
        });
        if semantic == "POSITION" {
            if let Some(i) = values.iter().position(|v| !v.is_finite()) {
                return Err(format!(
                    "{what}: decoded POSITION of vertex {} is not finite",
                    i / n
                ));
            }
            // glTF requires POSITION's bounds; they are recomputed here.
            let (lo, hi) = bounds(&values, n);
            acc["min"] = json!(lo);
            acc["max"] = json!(hi);
        }
        attributes.push((semantic.clone(), acc));
    }
    let indices = if mode == 4 {
        let mut flat = Vec::with_capacity(mesh.num_faces() * 3);
        for f in mesh.faces() {
            for p in f {
                flat.push(p.0);
            }
        }
        let view = emit(bytemuck::cast_slice::<u32, u8>(&flat));
        Some(json!({
            "bufferView": view, "componentType": 5125, "type": "SCALAR", "count": flat.len()
        }))
    } else {
        None
    };
    Ok(Appended {
        attributes,
        indices,
    })
}

/// Per-component minimum and maximum of `n`-component values.
fn bounds(values: &[f32], n: usize) -> (Vec<f32>, Vec<f32>) {
    let mut lo = vec![f32::INFINITY; n];
    let mut hi = vec![f32::NEG_INFINITY; n];
    for v in values.chunks_exact(n) {
        for c in 0..n {
            lo[c] = lo[c].min(v[c]);
            hi[c] = hi[c].max(v[c]);
        }
    }
    if values.is_empty() {
        lo.fill(0.0);
        hi.fill(0.0);
    }
    (lo, hi)
}
