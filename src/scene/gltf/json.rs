//! The JSON layer under the glTF loader, run before the `gltf` crate sees a
//! file: it accepts what the specification allows and the crate's own
//! deserialisation refuses, and it refuses, with an error naming the object,
//! what the crate would panic on.
//!
//! - Integer properties written as floats (`"count": 24.0`) become integers
//!   (JSON has one number type; the crate's serde types want integers).
//! - Every index between top-level arrays is checked (scene nodes, node
//!   children / mesh / camera / skin, primitive attributes / indices /
//!   material / morph targets, accessor and image buffer views, buffer view
//!   buffers, texture sources and samplers, material textures), and every
//!   image must have a `uri` or a `bufferView` (and a `mimeType` with the
//!   latter), and every accessor a count of at least 1, as the specification
//!   says.
//! - `extensionsRequired` naming an extension vkwave does not implement is an
//!   error naming it; other unknown extensions are ignored with one warning
//!   each.
//! - A `.glb` container is split into its JSON and BIN chunks with every
//!   length checked.
//! - Each texture's image is chosen among its sources: `EXT_texture_webp`
//!   first, then the plain `source` (the fallback), then `MSFT_texture_dds`
//!   and `KHR_texture_basisu` (an image that does not decode is dropped
//!   later, with a warning: mod.rs, load_images). A texture with no image at
//!   all is dropped from the materials that use it, with a warning.
//! - A scene without `nodes` gets an empty array (an empty scene is
//!   valid); a KHR_lights_punctual light of an unknown type becomes one of
//!   intensity 0, which the loader skips, with a warning.
//! - Animation channels without a target node are taken out (the crate
//!   requires a node): KHR_animation_pointer's are kept aside to be played
//!   (pointer.rs), others dropped with a warning; animations keep their
//!   indices. That animations are not played when no time is asked for
//!   (`playing`) is said once.

use serde_json::{Map, Number, Value};

/// Extensions the loader implements (the `gltf` crate features it enables).
pub const SUPPORTED_EXTENSIONS: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_materials_emissive_strength",
    "KHR_materials_ior",
    "KHR_materials_specular",
    "KHR_materials_transmission",
    "KHR_materials_volume",
    "KHR_texture_transform",
    "KHR_node_visibility",
    "EXT_mesh_gpu_instancing",
    "KHR_mesh_quantization",
    "KHR_materials_unlit",
    "KHR_materials_clearcoat",
    "KHR_materials_sheen",
    "KHR_materials_anisotropy",
    "KHR_materials_iridescence",
    "KHR_materials_diffuse_transmission",
    "KHR_materials_volume_scatter",
    // Decoded with meshoptimizer (compression.rs: decode_meshopt).
    "EXT_meshopt_compression",
    // Decoded with draco-core (draco.rs).
    "KHR_draco_mesh_compression",
    // The default materials, or the one `--variant` names.
    "KHR_materials_variants",
    // Accepted: the IOR at 587.6 nm is used, with a warning (no spectral
    // transport).
    "KHR_materials_dispersion",
    // As the metallic-roughness model with KHR_materials_specular
    // (materials.rs: apply_spec_gloss).
    "KHR_materials_pbrSpecularGlossiness",
    "EXT_texture_webp",
    "MSFT_texture_dds",
    // Transcoded with the basisu crate (images.rs: decode_ktx2).
    "KHR_texture_basisu",
    // Channels that target a JSON pointer are played (pointer.rs) with
    // the node channels (anim.rs) at the time asked for.
    "KHR_animation_pointer",
];

/// Texture image extensions, in the order a source is chosen (a plain
/// `source`, PNG or JPEG, is preferred to a GPU-compressed one: it is at
/// least as good, and a CPU renderer gains nothing from the compression).
/// DDS (the `image` crate reads uncompressed and DXT1/3/5 files only) and
/// KTX2 (Basis Universal ETC1S and UASTC LDR transcode, UASTC HDR does not)
/// may not decode; like any image that does not, that leaves the
/// material's factors with a warning.
const TEXTURE_SOURCES: &[&str] = &[
    "EXT_texture_webp",
    "", // the plain `source`
    "MSFT_texture_dds",
    "KHR_texture_basisu",
];

/// A 1 x 1 white PNG: the image of a texture that has none, so the `gltf`
/// crate sees a valid document (no material uses that texture any more).
const PLACEHOLDER_PNG: &str = "data:image/png;base64,iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAAC0lEQVR4nGP4DwQACfsD/fteaysAAAAASUVORK5CYII=";

/// A file's JSON, made acceptable to the `gltf` crate, and its GLB binary
/// chunk.
pub struct Prepared {
    pub json: Vec<u8>,
    pub blob: Option<Vec<u8>>,
    pub warnings: Vec<String>,
    /// The KHR_animation_pointer channels taken out of the animations
    /// (played by pointer.rs when an animation time is asked for).
    pub pointers: Vec<PointerChannel>,
}

/// An animation channel that targets a JSON pointer (KHR_animation_pointer).
#[derive(Clone, Debug)]
pub struct PointerChannel {
    pub animation: usize,
    /// Its index in the file's channels.
    pub channel: usize,
    pub sampler: usize,
    pub pointer: String,
}

const GLB_MAGIC: &[u8; 4] = b"glTF";
const CHUNK_JSON: u32 = 0x4E4F_534A;
const CHUNK_BIN: u32 = 0x004E_4942;

/// Prepares the bytes of a `.gltf` or `.glb` file, with the primitives'
/// materials of KHR_materials_variants variant `variant` (a name or an
/// index), if one is named.
pub fn prepare(bytes: &[u8], variant: Option<&str>, playing: bool) -> Result<Prepared, String> {
    let (json, blob) = if bytes.starts_with(GLB_MAGIC) {
        split_glb(bytes)?
    } else {
        (bytes, None)
    };
    let mut root: Value =
        serde_json::from_slice(json).map_err(|e| format!("cannot parse the JSON: {e}"))?;
    if !root.is_object() {
        return Err("the JSON is not an object".into());
    }
    integral_floats_to_integers(&mut root);
    file_uris_to_paths(&mut root);
    let mut warnings = Vec::new();
    check_extensions(&root, &mut warnings)?;
    check_references(&root)?;
    choose_texture_sources(&mut root, &mut warnings)?;
    fill_empty_scenes(&mut root);
    neutralise_unknown_lights(&mut root, &mut warnings);
    let pointers = take_pointer_channels(&mut root, &mut warnings, playing);
    apply_variant(&mut root, variant, &mut warnings)?;
    // Every required extension is one vkwave implements (checked above);
    // the gltf crate refuses those it does not know itself.
    if let Some(m) = root.as_object_mut() {
        m.remove("extensionsRequired");
    }
    let json = serde_json::to_vec(&root).map_err(|e| e.to_string())?;
    Ok(Prepared {
        json,
        blob: blob.map(<[u8]>::to_vec),
        warnings,
        pointers,
    })
}

/// A scene without `nodes` is valid (an empty scene; the crate wants the
/// array): it gets an empty one, and renders the background with the
/// loader's warning.
fn fill_empty_scenes(root: &mut Value) {
    for s in elements_mut(root.get_mut("scenes")) {
        if let Some(s) = s.as_object_mut() {
            s.entry("nodes").or_insert_with(|| Value::Array(Vec::new()));
        }
    }
}

/// A KHR_lights_punctual light of a type the extension does not define
/// (the validator warns, the crate refuses) becomes a light of intensity 0,
/// which the loader skips (its index stays, for the nodes that name it),
/// with a warning naming it.
fn neutralise_unknown_lights(root: &mut Value, warnings: &mut Vec<String>) {
    let lights = root
        .get_mut("extensions")
        .and_then(|e| e.get_mut("KHR_lights_punctual"))
        .and_then(|l| l.get_mut("lights"));
    for (i, l) in elements_mut(lights).enumerate() {
        let Some(l) = l.as_object_mut() else { continue };
        let kind = l.get("type").and_then(Value::as_str).unwrap_or("");
        if matches!(kind, "point" | "spot" | "directional") {
            continue;
        }
        warnings.push(format!(
            "extensions.KHR_lights_punctual.lights[{i}] has type {}, which the extension does not define: skipped",
            l.get("type").map_or("(none)".to_string(), Value::to_string)
        ));
        l.retain(|k, _| k == "name");
        l.insert("type".into(), Value::from("point"));
        l.insert("intensity".into(), Value::from(0.0));
    }
}

/// Sets each texture's `source` to the image vkwave should decode (see
/// TEXTURE_SOURCES). A texture
/// with no source at all (an extension vkwave does not know, or none) gets
/// a placeholder image and every textureInfo naming it is removed from the
/// materials, with one warning per texture.
fn choose_texture_sources(root: &mut Value, warnings: &mut Vec<String>) -> Result<(), String> {
    let images = len(root, "images");
    let mut sourceless = Vec::new();
    let Some(textures) = root.get_mut("textures").and_then(Value::as_array_mut) else {
        return Ok(());
    };
    for (i, t) in textures.iter_mut().enumerate() {
        let Some(t) = t.as_object_mut() else { continue };
        let mut chosen = None;
        for &ext in TEXTURE_SOURCES {
            let (v, what) = if ext.is_empty() {
                (t.get("source"), format!("textures[{i}].source"))
            } else {
                (
                    t.get("extensions")
                        .and_then(|e| e.get(ext))
                        .and_then(|e| e.get("source")),
                    format!("textures[{i}].extensions.{ext}.source"),
                )
            };
            index(v, images, &what, "images")?;
            let Some(image) = v.and_then(Value::as_u64) else {
                continue;
            };
            if chosen.is_none() {
                chosen = Some((image, ext));
            }
        }
        match chosen {
            Some((image, _)) => {
                t.insert("source".into(), Value::from(image));
            }
            None => {
                warnings.push(format!(
                    "textures[{i}] has no image vkwave can read; the materials that use it use their factors"
                ));
                sourceless.push(i);
            }
        }
    }
    if !sourceless.is_empty() {
        let placeholder = images;
        for &i in &sourceless {
            textures[i]["source"] = Value::from(placeholder);
        }
        let list = root
            .as_object_mut()
            .expect("the root is an object")
            .entry("images")
            .or_insert_with(|| Value::Array(Vec::new()));
        if let Some(a) = list.as_array_mut() {
            a.push(serde_json::json!({"uri": PLACEHOLDER_PNG, "name": "vkwave placeholder"}));
        }
        for m in elements_mut(root.get_mut("materials")) {
            drop_texture_infos(m, &sourceless);
        }
    }
    Ok(())
}

/// The names of a document's KHR_materials_variants variants, in order
/// (`variant I` for one without a name).
fn variant_names(root: &Value) -> Vec<String> {
    elements(
        root.get("extensions")
            .and_then(|e| e.get("KHR_materials_variants"))
            .and_then(|v| v.get("variants")),
    )
    .enumerate()
    .map(|(i, v)| {
        v.get("name")
            .and_then(Value::as_str)
            .map_or_else(|| format!("variant {i}"), String::from)
    })
    .collect()
}

/// The cameras (index, name) and material variants of a `.gltf` or `.glb`
/// file's bytes: what `--camera` and `--variant` can name.
pub fn choices(bytes: &[u8]) -> Result<super::Choices, String> {
    let json = if bytes.starts_with(GLB_MAGIC) {
        split_glb(bytes)?.0
    } else {
        bytes
    };
    let root: Value =
        serde_json::from_slice(json).map_err(|e| format!("cannot parse the JSON: {e}"))?;
    let cameras = elements(root.get("cameras"))
        .enumerate()
        .map(|(i, c)| (i, c.get("name").and_then(Value::as_str).map(String::from)))
        .collect();
    Ok(super::Choices {
        cameras,
        variants: variant_names(&root),
    })
}

/// KHR_materials_variants: with `variant` named (by name, else by index),
/// each primitive whose mappings list that variant takes the mapped
/// material; without it the default materials stay, and a warning lists
/// the variants. An unknown variant is an error listing the file's.
fn apply_variant(
    root: &mut Value,
    variant: Option<&str>,
    warnings: &mut Vec<String>,
) -> Result<(), String> {
    let names = variant_names(root);
    let Some(want) = variant else {
        if !names.is_empty() {
            warnings.push(format!(
                "the file has material variants ({}); the default materials are rendered (--variant NAME picks one)",
                names.join(", ")
            ));
        }
        return Ok(());
    };
    let k = names
        .iter()
        .position(|n| n == want)
        .or_else(|| want.parse::<usize>().ok().filter(|&i| i < names.len()))
        .ok_or_else(|| {
            format!(
                "no material variant '{want}' (the file has: {})",
                if names.is_empty() {
                    "none".into()
                } else {
                    names.join(", ")
                }
            )
        })?;
    let materials = len(root, "materials");
    for (mi, mesh) in elements_mut(root.get_mut("meshes")).enumerate() {
        for (pi, prim) in elements_mut(mesh.get_mut("primitives")).enumerate() {
            let mapped = elements(
                prim.get("extensions")
                    .and_then(|e| e.get("KHR_materials_variants"))
                    .and_then(|v| v.get("mappings")),
            )
            .find(|m| elements(m.get("variants")).any(|v| v.as_u64() == Some(k as u64)))
            .and_then(|m| m.get("material").cloned());
            if let Some(material) = mapped {
                let what = format!("meshes[{mi}].primitives[{pi}]: variant '{want}' material");
                index(Some(&material), materials, &what, "materials")?;
                prim["material"] = material;
            }
        }
    }
    Ok(())
}

/// Takes the animation channels that target no node out of the animations
/// (the crate requires one): KHR_animation_pointer's `"path": "pointer"`
/// channels are returned, to be played (pointer.rs); others, which have no
/// target at all, are dropped with a warning. An animation left without
/// channels stays (empty), so that animations keep their indices. Unless
/// `playing`, says once that animations are not played.
fn take_pointer_channels(
    root: &mut Value,
    warnings: &mut Vec<String>,
    playing: bool,
) -> Vec<PointerChannel> {
    let mut pointers = Vec::new();
    let Some(anims) = root.get_mut("animations").and_then(Value::as_array_mut) else {
        return pointers;
    };
    if anims.is_empty() {
        return pointers;
    }
    if !playing {
        warnings.push(format!(
            "the file's {} animation(s) are not played (--frame or --frames plays them): vkwave renders its static pose",
            anims.len()
        ));
    }
    let mut dropped = 0;
    for (ai, a) in anims.iter_mut().enumerate() {
        let Some(ch) = a.get_mut("channels").and_then(Value::as_array_mut) else {
            continue;
        };
        let mut kept = Vec::new();
        for (ci, c) in std::mem::take(ch).into_iter().enumerate() {
            let target = c.get("target");
            let has_node = target
                .and_then(|t| t.get("node"))
                .is_some_and(|n| !n.is_null());
            let path = target.and_then(|t| t.get("path")).and_then(Value::as_str);
            if path == Some("pointer") {
                let pointer = target
                    .and_then(|t| t.get("extensions"))
                    .and_then(|e| e.get("KHR_animation_pointer"))
                    .and_then(|p| p.get("pointer"))
                    .and_then(Value::as_str);
                let sampler = c.get("sampler").and_then(Value::as_u64);
                match (pointer, sampler) {
                    (Some(p), Some(s)) => pointers.push(PointerChannel {
                        animation: ai,
                        channel: ci,
                        sampler: s as usize,
                        pointer: p.to_string(),
                    }),
                    _ => dropped += 1,
                }
            } else if has_node {
                kept.push(c);
            } else {
                dropped += 1;
            }
        }
        *ch = kept;
    }
    if dropped > 0 {
        warnings.push(format!(
            "{dropped} animation channel(s) have no target node and no KHR_animation_pointer pointer: not played"
        ));
    }
    pointers
}

/// Removes every textureInfo (an object under a key ending in "Texture",
/// with an `index`) that names one of `textures`, anywhere below `v`.
fn drop_texture_infos(v: &mut Value, textures: &[usize]) {
    let Some(o) = v.as_object_mut() else { return };
    o.retain(|k, x| {
        let names = x.get("index").and_then(Value::as_u64);
        !(k.ends_with("Texture") && names.is_some_and(|i| textures.contains(&(i as usize))))
    });
    for x in o.values_mut() {
        drop_texture_infos(x, textures);
    }
}

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(b.get(at..at + 4)?.try_into().ok()?))
}

/// The JSON chunk and the optional BIN chunk of a GLB container.
fn split_glb(b: &[u8]) -> Result<(&[u8], Option<&[u8]>), String> {
    let version = u32_at(b, 4).ok_or("GLB header is truncated")?;
    if version != 2 {
        return Err(format!("GLB version {version} (only 2 exists)"));
    }
    let total = u32_at(b, 8).ok_or("GLB header is truncated")? as usize;
    if total > b.len() {
        return Err(format!(
            "GLB header says {total} bytes, the file has {}",
            b.len()
        ));
    }
    let mut at = 12;
    let mut json = None;
    let mut bin = None;
    while at + 8 <= total {
        let len = u32_at(b, at).ok_or("GLB chunk header is truncated")? as usize;
        let kind = u32_at(b, at + 4).ok_or("GLB chunk header is truncated")?;
        let start = at + 8;
        let end = start
            .checked_add(len)
            .filter(|&e| e <= total)
            .ok_or_else(|| format!("GLB chunk at byte {at} ({len} bytes) runs past the file"))?;
        match kind {
            CHUNK_JSON if json.is_none() => json = Some(&b[start..end]),
            CHUNK_BIN if json.is_some() && bin.is_none() => bin = Some(&b[start..end]),
            CHUNK_JSON | CHUNK_BIN => {
                return Err(format!("GLB chunk at byte {at} is out of order"));
            }
            _ => {} // unknown chunks are skipped, as the specification says
        }
        at = end.div_ceil(4) * 4;
    }
    let json = json.ok_or("GLB has no JSON chunk")?;
    Ok((json, bin))
}

/// Replaces every float with an integral value (that fits i64 exactly) by
/// that integer: floats are still accepted wherever floats are expected.
fn integral_floats_to_integers(v: &mut Value) {
    match v {
        Value::Number(n) if n.is_f64() => {
            if let Some(f) = n.as_f64() {
                if f.fract() == 0.0 && f.abs() < 9.007_199_254_740_992e15 {
                    *n = Number::from(f as i64);
                }
            }
        }
        Value::Array(a) => a.iter_mut().for_each(integral_floats_to_integers),
        Value::Object(m) => m.values_mut().for_each(integral_floats_to_integers),
        _ => {}
    }
}

/// `file:` URIs of buffers and images become the paths they name (the
/// `gltf` crate reads every non-data URI as a relative path).
fn file_uris_to_paths(root: &mut Value) {
    for key in ["buffers", "images"] {
        for item in elements_mut(root.get_mut(key)) {
            if let Some(Value::String(uri)) = item.get_mut("uri") {
                if let Some(rest) = uri.strip_prefix("file://") {
                    // file:///abs/path, or file://localhost/abs/path
                    let path = rest.strip_prefix("localhost").unwrap_or(rest);
                    *uri = path.to_string();
                } else if let Some(rest) = uri.strip_prefix("file:") {
                    *uri = rest.to_string();
                }
            }
        }
    }
}

/// Decodes %XX escapes (as the `gltf` crate does for URIs).
pub fn percent_decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = |c: u8| (c as char).to_digit(16);
        if b[i] == b'%' && i + 2 < b.len() {
            if let (Some(h), Some(l)) = (hex(b[i + 1]), hex(b[i + 2])) {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

fn names(root: &Value, key: &str) -> Vec<String> {
    elements(root.get(key))
        .filter_map(|v| v.as_str().map(String::from))
        .collect()
}

fn check_extensions(root: &Value, warnings: &mut Vec<String>) -> Result<(), String> {
    for e in names(root, "extensionsRequired") {
        if !SUPPORTED_EXTENSIONS.contains(&e.as_str()) {
            return Err(format!(
                "the file requires extension '{e}', which vkwave does not support"
            ));
        }
    }
    for e in names(root, "extensionsUsed") {
        if !SUPPORTED_EXTENSIONS.contains(&e.as_str()) {
            warnings.push(format!(
                "extension '{e}' is not supported; the file is rendered without it"
            ));
        }
    }
    Ok(())
}

/// The elements of an optional array property (none when it is absent or
/// not an array).
fn elements(v: Option<&Value>) -> impl Iterator<Item = &Value> {
    v.and_then(Value::as_array).into_iter().flatten()
}

/// [`elements`], mutably.
fn elements_mut(v: Option<&mut Value>) -> impl Iterator<Item = &mut Value> {
    v.and_then(Value::as_array_mut).into_iter().flatten()
}

fn len(root: &Value, key: &str) -> usize {
    root.get(key).and_then(Value::as_array).map_or(0, Vec::len)
}

/// The object elements of the top-level array `key`, with their indices.
fn items<'a>(root: &'a Value, key: &str) -> impl Iterator<Item = (usize, &'a Map<String, Value>)> {
    elements(root.get(key))
        .enumerate()
        .filter_map(|(i, v)| v.as_object().map(|o| (i, o)))
}

/// Checks that `value`, where present, indexes `target` (of `count` items).
/// (A null is absent, as it is to serde's `Option`.)
fn index(value: Option<&Value>, count: usize, what: &str, target: &str) -> Result<(), String> {
    let Some(v) = value.filter(|v| !v.is_null()) else {
        return Ok(());
    };
    match v.as_u64() {
        Some(i) if (i as usize) < count => Ok(()),
        _ => Err(format!(
            "{what} is {v}, but the file has {count} {target} (valid: 0..{count})"
        )),
    }
}

/// A textureInfo's `index` (under `key` of `o`, if present).
fn texture_info(
    o: &Map<String, Value>,
    key: &str,
    textures: usize,
    what: &str,
) -> Result<(), String> {
    let t = o.get(key).and_then(Value::as_object);
    index(
        t.and_then(|t| t.get("index")),
        textures,
        &format!("{what}.{key}.index"),
        "textures",
    )
}

fn check_references(root: &Value) -> Result<(), String> {
    check_scene_references(root)?;
    check_node_trees(root)?;
    check_mesh_references(root)?;
    check_accessor_references(root)?;
    check_animation_references(root)?;
    check_image_references(root)
}

/// Animations: each channel's sampler (an index into its own animation's
/// samplers) and target node, each sampler's input and output accessors
/// and interpolation, each target path (the crate unwraps these).
fn check_animation_references(root: &Value) -> Result<(), String> {
    let (accessors, nodes) = (len(root, "accessors"), len(root, "nodes"));
    for (i, a) in items(root, "animations") {
        let samplers = a.get("samplers").and_then(Value::as_array);
        let count = samplers.map_or(0, Vec::len);
        for (k, s) in elements(a.get("samplers")).enumerate() {
            let what = format!("animations[{i}].samplers[{k}]");
            for key in ["input", "output"] {
                let v = s.get(key);
                if v.is_none() {
                    return Err(format!("{what} has no {key}"));
                }
                index(v, accessors, &format!("{what}.{key}"), "accessors")?;
            }
            match s.get("interpolation") {
                None => {}
                Some(Value::String(x))
                    if matches!(x.as_str(), "LINEAR" | "STEP" | "CUBICSPLINE") => {}
                Some(x) => {
                    return Err(format!(
                        "{what}.interpolation: {x} is not LINEAR, STEP or CUBICSPLINE"
                    ))
                }
            }
        }
        for (k, c) in elements(a.get("channels")).enumerate() {
            let what = format!("animations[{i}].channels[{k}]");
            let sampler = c.get("sampler");
            if sampler.is_none() {
                return Err(format!("{what} has no sampler"));
            }
            index(
                sampler,
                count,
                &format!("{what}.sampler"),
                "the animation's samplers",
            )?;
            let target = c.get("target");
            index(
                target.and_then(|t| t.get("node")),
                nodes,
                &format!("{what}.target.node"),
                "nodes",
            )?;
            match target.and_then(|t| t.get("path")) {
                Some(Value::String(x))
                    if matches!(x.as_str(), "translation" | "rotation" | "scale" | "weights" | "pointer") => {}
                x => {
                    return Err(format!(
                        "{what}.target.path: {} is not translation, rotation, scale, weights or pointer",
                        x.map_or("(none)".to_string(), Value::to_string)
                    ))
                }
            }
        }
    }
    Ok(())
}

/// The scene's and the nodes' indices (nodes, meshes, cameras, skins).
fn check_scene_references(root: &Value) -> Result<(), String> {
    let (nodes, meshes) = (len(root, "nodes"), len(root, "meshes"));
    index(root.get("scene"), len(root, "scenes"), "scene", "scenes")?;
    for (i, s) in items(root, "scenes") {
        for (k, n) in elements(s.get("nodes")).enumerate() {
            index(Some(n), nodes, &format!("scenes[{i}].nodes[{k}]"), "nodes")?;
        }
    }
    for (i, n) in items(root, "nodes") {
        let what = format!("nodes[{i}]");
        index(n.get("mesh"), meshes, &format!("{what}.mesh"), "meshes")?;
        index(
            n.get("camera"),
            len(root, "cameras"),
            &format!("{what}.camera"),
            "cameras",
        )?;
        index(
            n.get("skin"),
            len(root, "skins"),
            &format!("{what}.skin"),
            "skins",
        )?;
        for (k, c) in elements(n.get("children")).enumerate() {
            index(Some(c), nodes, &format!("{what}.children[{k}]"), "nodes")?;
        }
    }
    Ok(())
}

/// Nodes form disjoint strict trees (the specification): at most one
/// parent each, and no cycles. A shared child would be visited once per
/// path to it, exponentially often in a deep chain.
fn check_node_trees(root: &Value) -> Result<(), String> {
    let nodes = len(root, "nodes");
    let mut parent = vec![None::<usize>; nodes];
    for (i, n) in items(root, "nodes") {
        for c in elements(n.get("children")) {
            let c = c.as_u64().unwrap_or(0) as usize;
            if let Some(p) = parent[c] {
                return Err(format!(
                    "nodes[{c}] has two parents, nodes[{p}] and nodes[{i}] (glTF nodes form trees)"
                ));
            }
            parent[c] = Some(i);
        }
    }
    for start in 0..nodes {
        let (mut at, mut steps) = (start, 0);
        while let Some(p) = parent[at] {
            at = p;
            steps += 1;
            if steps > nodes {
                return Err(format!(
                    "nodes[{start}] is its own ancestor (a cycle of children)"
                ));
            }
        }
    }
    Ok(())
}

/// The primitives' attribute, index, material and morph target indices.
fn check_mesh_references(root: &Value) -> Result<(), String> {
    let (accessors, materials) = (len(root, "accessors"), len(root, "materials"));
    for (i, m) in items(root, "meshes") {
        for (p, prim) in elements(m.get("primitives")).enumerate() {
            let what = format!("meshes[{i}].primitives[{p}]");
            let Some(prim) = prim.as_object() else {
                return Err(format!("{what} is not an object"));
            };
            if let Some(attrs) = prim.get("attributes").and_then(Value::as_object) {
                for (name, a) in attrs {
                    index(
                        Some(a),
                        accessors,
                        &format!("{what}.attributes.{name}"),
                        "accessors",
                    )?;
                }
            }
            index(
                prim.get("indices"),
                accessors,
                &format!("{what}.indices"),
                "accessors",
            )?;
            index(
                prim.get("material"),
                materials,
                &format!("{what}.material"),
                "materials",
            )?;
            for (t, target) in elements(prim.get("targets")).enumerate() {
                for (name, a) in target.as_object().into_iter().flatten() {
                    index(
                        Some(a),
                        accessors,
                        &format!("{what}.targets[{t}].{name}"),
                        "accessors",
                    )?;
                }
            }
        }
    }
    Ok(())
}

/// Accessors' and buffer views' indices, and accessors of no elements.
fn check_accessor_references(root: &Value) -> Result<(), String> {
    let (views, buffers) = (len(root, "bufferViews"), len(root, "buffers"));
    for (i, a) in items(root, "accessors") {
        index(
            a.get("bufferView"),
            views,
            &format!("accessors[{i}].bufferView"),
            "bufferViews",
        )?;
        if a.get("count").and_then(Value::as_u64) == Some(0) {
            return Err(format!(
                "accessors[{i}].count is 0 (the specification requires at least 1)"
            ));
        }
        if let Some(sparse) = a.get("sparse").and_then(Value::as_object) {
            for part in ["indices", "values"] {
                let bv = sparse.get(part).and_then(|p| p.get("bufferView"));
                index(
                    bv,
                    views,
                    &format!("accessors[{i}].sparse.{part}.bufferView"),
                    "bufferViews",
                )?;
            }
        }
    }
    for (i, v) in items(root, "bufferViews") {
        index(
            v.get("buffer"),
            buffers,
            &format!("bufferViews[{i}].buffer"),
            "buffers",
        )?;
    }
    Ok(())
}

/// Images (a uri or a view with its mime type), textures' samplers and
/// the materials' texture references.
fn check_image_references(root: &Value) -> Result<(), String> {
    let views = len(root, "bufferViews");
    let (textures, samplers) = (len(root, "textures"), len(root, "samplers"));
    for (i, img) in items(root, "images") {
        let what = format!("images[{i}]");
        index(
            img.get("bufferView"),
            views,
            &format!("{what}.bufferView"),
            "bufferViews",
        )?;
        let has = |k: &str| img.get(k).is_some_and(|v| !v.is_null());
        if has("bufferView") && !has("mimeType") {
            return Err(format!(
                "{what} has a bufferView but no mimeType (the specification requires one)"
            ));
        }
        if !has("uri") && !has("bufferView") {
            let name = img.get("name").and_then(Value::as_str).unwrap_or("");
            return Err(format!(
                "{what} '{name}' has neither a uri nor a bufferView (the specification requires one)"
            ));
        }
    }
    for (i, t) in items(root, "textures") {
        index(
            t.get("sampler"),
            samplers,
            &format!("textures[{i}].sampler"),
            "samplers",
        )?;
    }
    for (i, m) in items(root, "materials") {
        let what = format!("materials[{i}]");
        if let Some(pbr) = m.get("pbrMetallicRoughness").and_then(Value::as_object) {
            for key in ["baseColorTexture", "metallicRoughnessTexture"] {
                texture_info(pbr, key, textures, &format!("{what}.pbrMetallicRoughness"))?;
            }
        }
        for key in ["normalTexture", "occlusionTexture", "emissiveTexture"] {
            texture_info(m, key, textures, &what)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integral_floats_become_integers_and_others_stay() {
        let mut v: Value =
            serde_json::from_str(r#"{"count": 24.0, "scale": [1.0, 0.5], "n": 3}"#).unwrap();
        integral_floats_to_integers(&mut v);
        assert_eq!(v["count"], Value::from(24));
        assert_eq!(v["scale"][0], Value::from(1));
        assert_eq!(v["scale"][1], Value::from(0.5));
        assert_eq!(v["n"], Value::from(3));
    }

    #[test]
    fn file_uris_and_percent_escapes() {
        let mut v: Value = serde_json::from_str(
            r#"{"buffers": [{"uri": "file:///tmp/a%20b.bin"}, {"uri": "file://localhost/x.bin"}, {"uri": "data:,"}]}"#,
        )
        .unwrap();
        file_uris_to_paths(&mut v);
        assert_eq!(v["buffers"][0]["uri"], "/tmp/a%20b.bin");
        assert_eq!(v["buffers"][1]["uri"], "/x.bin");
        assert_eq!(v["buffers"][2]["uri"], "data:,");
        assert_eq!(percent_decode("a%20b%zz%4"), "a b%zz%4");
    }

    #[test]
    fn truncated_and_lying_glb_headers_are_errors() {
        assert!(split_glb(b"glTF").is_err());
        let mut b = b"glTF".to_vec();
        b.extend(2u32.to_le_bytes());
        b.extend(1000u32.to_le_bytes());
        assert!(split_glb(&b).unwrap_err().contains("1000 bytes"));
        let mut b = b"glTF".to_vec();
        b.extend(2u32.to_le_bytes());
        b.extend(24u32.to_le_bytes());
        b.extend(100u32.to_le_bytes()); // chunk longer than the file
        b.extend(CHUNK_JSON.to_le_bytes());
        b.extend(b"{}  ");
        assert!(split_glb(&b).unwrap_err().contains("runs past"));
    }
}
