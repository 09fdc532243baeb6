//! glTF 2.0 loading (`.gltf` with external or data-URI buffers and images,
//! `.glb`): meshes through the node hierarchy, metallic-roughness materials
//! with KHR_materials_specular / _transmission / _ior / _volume /
//! _emissive_strength, textures (base colour, metallic-roughness, normal,
//! emissive; samplers; KHR_texture_transform), alphaMode MASK, TEXCOORD_0 and
//! TANGENT (MikkTSpace tangents generated when a normal-mapped mesh has
//! none, as the spec asks), the first camera, KHR_lights_punctual.
//!
//! Every accessor is bounds-checked against its buffer view and buffer before a
//! byte is read, so a malformed file is an error naming the accessor, never a
//! panic. Lights are converted from photometric to radiometric units by
//! dividing by 683 lm/W (candela -> W/sr, lux -> W/m^2), as Blender's importer does.

use super::{
    Camera, Image, Instance, Instancing, Light, LightKind, Material, Placement, Scene, TextureRef,
    Triangle, Wrap,
};
use crate::error::{Error, Result};
use glam::{Mat4, Vec2, Vec3, Vec4};
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::Mode;
use std::path::Path;

/// The most elements one accessor may have (32M: a 512 MiB read).
const MAX_ACCESSOR_ELEMENTS: usize = 1 << 25;

/// Luminous efficacy used to turn glTF's photometric light units into watts.
pub const LUMENS_PER_WATT: f32 = 683.0;

struct Loader<'a> {
    path: &'a Path,
    /// The camera asked for (--camera): its index in the file's cameras.
    camera: Option<usize>,
    document: &'a gltf::Document,
    buffers: Vec<gltf::buffer::Data>,
    scene: Scene,
    default_material: Option<u32>,
    warnings: Vec<String>,
    /// Every node's global transform (skin joints may be anywhere).
    globals: Vec<Mat4>,
    /// The nodes' local transforms and morph weights at the animation time
    /// asked for (LoadOptions::time), instead of the file's static pose.
    anim: Option<super::gltf_anim::AnimatedPose>,
    /// How many times the scene places each mesh (nodes using it); a rigid
    /// mesh placed more than once is stored once and instanced.
    uses: Vec<usize>,
    /// The instanced meshes in object space, by glTF mesh index.
    shared: std::collections::HashMap<usize, u32>,
    shared_meshes: Vec<Vec<Triangle>>,
    instances: Vec<Instance>,
}

/// The file's own pose of a mesh on one node: morph target weights
/// (`node.weights`, else `mesh.weights`, else 0) and, for a skinned node,
/// each joint's matrix (its global transform times its inverse bind matrix).
#[derive(Default)]
struct Pose {
    weights: Vec<f32>,
    joints: Option<Vec<Mat4>>,
}

/// The bytes and media type of a data URI (after its `data:`), base64 or
/// percent-encoded.
fn data_uri<'u>(
    rest: &'u str,
    what: &str,
) -> std::result::Result<(Vec<u8>, Option<&'u str>), String> {
    let (header, data) = rest
        .split_once(',')
        .ok_or_else(|| format!("{what}: a data URI without a comma"))?;
    let bytes = if header.ends_with(";base64") {
        use base64::Engine as _;
        base64::engine::general_purpose::STANDARD
            .decode(data.trim())
            .map_err(|e| format!("{what}: bad base64 in its data URI: {e}"))?
    } else {
        super::gltf_json::percent_decode(data).into_bytes()
    };
    Ok((bytes, header.split(';').next().filter(|m| !m.is_empty())))
}

/// The file's buffers: data URIs, files beside it, the GLB BIN chunk, and
/// EXT_meshopt_compression fallback buffers (no uri, nothing stored: zeros
/// here, filled by decode_meshopt from the compressed views).
fn load_buffers(
    document: &gltf::Document,
    base: &Path,
    mut blob: Option<Vec<u8>>,
) -> std::result::Result<Vec<gltf::buffer::Data>, String> {
    let mut out = Vec::new();
    for b in document.buffers() {
        let what = format!("buffers[{}]", b.index());
        let fallback = b
            .extension_value("EXT_meshopt_compression")
            .and_then(|e| e.get("fallback"))
            .and_then(serde_json::Value::as_bool)
            .unwrap_or(false);
        let mut data = match b.source() {
            gltf::buffer::Source::Uri(uri) => match uri.strip_prefix("data:") {
                Some(rest) => data_uri(rest, &what)?.0,
                None => {
                    let file = base.join(super::gltf_json::percent_decode(uri));
                    std::fs::read(&file)
                        .map_err(|e| format!("{what}: cannot read {}: {e}", file.display()))?
                }
            },
            gltf::buffer::Source::Bin => match blob.take() {
                Some(bin) => bin,
                None if fallback => {
                    if b.length() > MAX_FALLBACK_BYTES {
                        return Err(format!(
                            "{what}: a meshopt fallback buffer of {} bytes, more than the {MAX_FALLBACK_BYTES} vkwave allocates",
                            b.length()
                        ));
                    }
                    vec![0; b.length()]
                }
                None => {
                    return Err(format!(
                        "{what} has no uri and the file has no (other) GLB binary chunk"
                    ))
                }
            },
        };
        if data.len() < b.length() {
            return Err(format!(
                "{what}: byteLength is {} but it holds {} bytes",
                b.length(),
                data.len()
            ));
        }
        while data.len() % 4 != 0 {
            data.push(0);
        }
        out.push(gltf::buffer::Data(data));
    }
    Ok(out)
}

/// The first bytes of every KTX2 file.
const KTX2_IDENTIFIER: &[u8] = &[
    0xAB, 0x4B, 0x54, 0x58, 0x20, 0x32, 0x30, 0xBB, 0x0D, 0x0A, 0x1A, 0x0A,
];

/// The largest KTX2 image vkwave transcodes, in texels.
const MAX_KTX2_TEXELS: u64 = 1 << 26;

/// A KTX2 / Basis Universal image (KHR_texture_basisu: ETC1S or UASTC),
/// level 0 transcoded to RGBA8 with the `basisu` crate (a pure-Rust port of
/// the reference transcoder), inside a panic guard; the texels are what the
/// file stores (sRGB or linear as the material's slot reads them, as for a
/// PNG).
fn decode_ktx2(bytes: &[u8], name: &str) -> std::result::Result<(u32, u32, Vec<u8>), String> {
    let fail = |why: String| {
        format!(
            "{name} (KTX2, {} bytes) does not decode: {why}",
            bytes.len()
        )
    };
    let out = std::panic::catch_unwind(|| -> std::result::Result<_, String> {
        let t = basisu::Transcoder::new(bytes).map_err(|e| format!("{e:?}"))?;
        let (w, h) = t.base_dimensions();
        if w == 0 || h == 0 || w as u64 * h as u64 > MAX_KTX2_TEXELS {
            return Err(format!("{w} x {h} texels"));
        }
        let rgba = t
            .transcode(0, basisu::TargetFormat::Rgba32, basisu::DecodeFlags::NONE)
            .map_err(|e| format!("{e:?}"))?;
        if rgba.len() != 4 * w as usize * h as usize {
            return Err(format!("{} bytes for {w} x {h} texels", rgba.len()));
        }
        Ok((w, h, rgba))
    });
    match out {
        Ok(r) => r.map_err(fail),
        Err(_) => Err(fail("the transcoder failed on it".into())),
    }
}

/// The largest EXT_meshopt_compression fallback buffer vkwave allocates.
const MAX_FALLBACK_BYTES: usize = 1 << 31;

/// EXT_meshopt_compression: each compressed buffer view is decoded (with
/// meshoptimizer, through the `meshopt` crate) into the bytes the view
/// names in its own buffer (the fallback), so accessors read it as usual.
/// Every parameter meshoptimizer asserts on is checked first.
fn decode_meshopt(
    document: &gltf::Document,
    buffers: &mut [gltf::buffer::Data],
) -> std::result::Result<(), String> {
    for view in document.views() {
        let Some(ext) = view.extension_value("EXT_meshopt_compression") else {
            continue;
        };
        let what = format!(
            "bufferViews[{}].extensions.EXT_meshopt_compression",
            view.index()
        );
        let num = |k: &str| ext.get(k).and_then(serde_json::Value::as_u64);
        let text = |k: &str| ext.get(k).and_then(serde_json::Value::as_str);
        let (Some(src), Some(length), Some(stride), Some(count)) = (
            num("buffer"),
            num("byteLength"),
            num("byteStride"),
            num("count"),
        ) else {
            return Err(format!(
                "{what} needs buffer, byteLength, byteStride and count"
            ));
        };
        let (src, offset, length, stride, count) = (
            src as usize,
            num("byteOffset").unwrap_or(0) as usize,
            length as usize,
            stride as usize,
            count as usize,
        );
        let mode = text("mode").unwrap_or("");
        let filter = text("filter").unwrap_or("NONE");
        let out_len = count
            .checked_mul(stride)
            .filter(|&n| n <= view.length())
            .ok_or_else(|| {
                format!(
                    "{what}: {count} x {stride} bytes do not fit the view's {} bytes",
                    view.length()
                )
            })?;
        let ok_stride = match mode {
            "ATTRIBUTES" => stride > 0 && stride <= 256 && stride % 4 == 0,
            "TRIANGLES" => (stride == 2 || stride == 4) && count % 3 == 0,
            "INDICES" => stride == 2 || stride == 4,
            _ => return Err(format!("{what}: unknown mode '{mode}'")),
        };
        let ok_filter = match (mode, filter) {
            (_, "NONE") => true,
            ("ATTRIBUTES", "OCTAHEDRAL") => stride == 4 || stride == 8,
            ("ATTRIBUTES", "QUATERNION") => stride == 8,
            ("ATTRIBUTES", "EXPONENTIAL") => true,
            _ => false,
        };
        if !ok_stride || !ok_filter {
            return Err(format!(
                "{what}: mode {mode} with filter {filter} and byteStride {stride} (count {count}) is not valid"
            ));
        }
        let encoded = buffers
            .get(src)
            .and_then(|b| b.0.get(offset..offset.checked_add(length)?))
            .ok_or_else(|| format!("{what}: bytes {offset}..+{length} are past buffer {src}"))?
            .to_vec();
        let mut decoded = vec![0u8; out_len];
        let dst = decoded.as_mut_ptr().cast::<std::ffi::c_void>();
        // SAFETY: `decoded` holds count x stride bytes and `encoded` its
        // length; meshoptimizer's decoders are safe on untrusted input and
        // the parameters it asserts on were checked above.
        let rc = unsafe {
            use meshopt::ffi;
            match mode {
                "ATTRIBUTES" => {
                    ffi::meshopt_decodeVertexBuffer(dst, count, stride, encoded.as_ptr(), length)
                }
                "TRIANGLES" => {
                    ffi::meshopt_decodeIndexBuffer(dst, count, stride, encoded.as_ptr(), length)
                }
                _ => ffi::meshopt_decodeIndexSequence(dst, count, stride, encoded.as_ptr(), length),
            }
        };
        if rc != 0 {
            return Err(format!(
                "{what}: the compressed data does not decode (meshoptimizer error {rc})"
            ));
        }
        // SAFETY: as above; the filters rewrite count x stride bytes in place.
        unsafe {
            use meshopt::ffi;
            match filter {
                "OCTAHEDRAL" => ffi::meshopt_decodeFilterOct(dst, count, stride),
                "QUATERNION" => ffi::meshopt_decodeFilterQuat(dst, count, stride),
                "EXPONENTIAL" => ffi::meshopt_decodeFilterExp(dst, count, stride),
                _ => {}
            }
        }
        let target = &mut buffers[view.buffer().index()].0;
        let at = view.offset();
        target
            .get_mut(at..at + out_len)
            .ok_or_else(|| {
                format!(
                    "{what}: its view runs past buffer {}",
                    view.buffer().index()
                )
            })?
            .copy_from_slice(&decoded);
    }
    Ok(())
}

/// Every node's global transform (from `animated` local transforms when
/// given): its ancestors' local transforms times its
/// own (the JSON pre-pass has rejected cycles and nodes with two parents).
fn global_transforms(document: &gltf::Document, animated: Option<&[Mat4]>) -> Vec<Mat4> {
    let local: Vec<Mat4> = match animated {
        Some(a) => a.to_vec(),
        None => document
            .nodes()
            .map(|n| Mat4::from_cols_array_2d(&n.transform().matrix()))
            .collect(),
    };
    let mut has_parent = vec![false; local.len()];
    for node in document.nodes() {
        for c in node.children() {
            has_parent[c.index()] = true;
        }
    }
    let mut global = local.clone();
    let mut stack: Vec<gltf::Node<'_>> = document
        .nodes()
        .filter(|n| !has_parent[n.index()])
        .collect();
    while let Some(node) = stack.pop() {
        for c in node.children() {
            global[c.index()] = global[node.index()] * local[c.index()];
            stack.push(c);
        }
    }
    global
}

pub fn load(path: &Path) -> Result<Scene> {
    load_with(path, &super::LoadOptions::default())
}

/// [`load`] with options: `opts.camera` picks the camera (an index into the
/// file's cameras, or a name); without it, the first camera a node uses.
pub fn load_with(path: &Path, opts: &super::LoadOptions) -> Result<Scene> {
    let err = |detail: String| Error::Gltf {
        path: path.to_path_buf(),
        detail,
    };
    if !path.exists() {
        return Err(Error::Io {
            path: path.to_path_buf(),
            source: std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"),
        });
    }
    let bytes = std::fs::read(path).map_err(|e| Error::Io {
        path: path.to_path_buf(),
        source: e,
    })?;
    let prepared = super::gltf_json::prepare(&bytes, opts.variant.as_deref(), opts.time.is_some())
        .map_err(&err)?;
    let root: gltf::json::Root = gltf::json::deserialize::from_slice(&prepared.json)
        .map_err(|e| err(format!("cannot parse: {e}")))?;
    // The crate's validation, less the rules stricter than the
    // specification: an accessor without a buffer view is valid (zeros, or
    // a sparse accessor's substitutions over zeros), and so is a primitive
    // without POSITION (skipped, as viewers do).
    {
        use gltf::json::validation::{Error as Invalid, Validate};
        let mut errors = Vec::new();
        root.validate(&root, gltf::json::Path::new, &mut |path, e| {
            errors.push((path(), e))
        });
        errors.retain(|(p, e)| {
            let p = p.as_str();
            let lenient = (p.starts_with("accessors[") && p.ends_with("].bufferView"))
                || p.ends_with(".attributes[\"POSITION\"]");
            !(matches!(e, Invalid::Missing) && lenient)
        });
        if !errors.is_empty() {
            let list: Vec<String> = errors.iter().map(|(p, e)| format!("{p}: {e}")).collect();
            return Err(err(format!("invalid glTF: {}", list.join("; "))));
        }
    }
    let gltf = gltf::Gltf {
        blob: prepared.blob,
        document: gltf::Document::from_json_without_validation(root),
    };
    let base = path.parent().unwrap_or(Path::new("."));
    let document = gltf.document;
    // Name a missing external file (the crate's error names none).
    let json = document.as_json();
    let uris = json
        .buffers
        .iter()
        .enumerate()
        .map(|(i, b)| (format!("buffers[{i}]"), b.uri.as_deref()))
        .chain(
            json.images
                .iter()
                .enumerate()
                .map(|(i, im)| (format!("images[{i}]"), im.uri.as_deref())),
        );
    for (what, uri) in uris {
        let Some(uri) = uri.filter(|u| !u.starts_with("data:")) else {
            continue;
        };
        let file = base.join(super::gltf_json::percent_decode(uri));
        if !file.is_file() {
            return Err(err(format!(
                "{what}: uri '{uri}' names {}, which does not exist",
                file.display()
            )));
        }
    }
    let mut buffers = load_buffers(&document, base, gltf.blob).map_err(&err)?;
    decode_meshopt(&document, &mut buffers).map_err(&err)?;
    let mut warnings = prepared.warnings;
    // Draco primitives are rewritten as plain accessors, and the document
    // made again from that JSON.
    let document = if super::gltf_draco::used(&document) {
        let json =
            super::gltf_draco::decode(&prepared.json, &mut buffers, &mut warnings).map_err(&err)?;
        let root: gltf::json::Root = gltf::json::deserialize::from_slice(&json)
            .map_err(|e| err(format!("cannot parse the decoded Draco primitives: {e}")))?;
        gltf::Document::from_json_without_validation(root)
    } else {
        document
    };
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let camera = match &opts.camera {
        None => None,
        Some(want) => {
            let found = document.cameras().find(|c| {
                want.parse::<usize>().ok() == Some(c.index()) || c.name() == Some(want.as_str())
            });
            let Some(c) = found else {
                let list: Vec<String> = document
                    .cameras()
                    .map(|c| format!("{} '{}'", c.index(), c.name().unwrap_or("")))
                    .collect();
                return Err(err(format!(
                    "no camera '{want}' (the file has: {})",
                    if list.is_empty() {
                        "none".into()
                    } else {
                        list.join(", ")
                    }
                )));
            };
            Some(c.index())
        }
    };
    let anim = match opts.time {
        None if opts.animation.is_some() => {
            return Err(err(
                "--animation plays at a time: give --frame or --frames too".into(),
            ))
        }
        None => None,
        Some(t) if !t.is_finite() => return Err(err(format!("animation time {t} is not finite"))),
        Some(t) => match super::gltf_anim::pick(&document, opts.animation.as_deref())
            .map_err(&err)?
        {
            Some(i) => Some(super::gltf_anim::evaluate(&document, &buffers, i, t).map_err(&err)?),
            None => {
                warnings
                    .push("the file has no animations: every frame shows its static pose".into());
                None
            }
        },
    };
    let mut loader = Loader {
        path,
        camera,
        document: &document,
        buffers,
        scene: Scene {
            name,
            ..Scene::default()
        },
        default_material: None,
        warnings,
        globals: global_transforms(&document, anim.as_ref().map(|a| &a.locals[..])),
        anim,
        uses: vec![0; document.meshes().len()],
        shared: Default::default(),
        shared_meshes: Vec::new(),
        instances: Vec::new(),
    };
    // Images that a texture reaches only through DDS / KTX2 may fail to
    // decode: their textures are then dropped (the factors remain).
    let mut undecoded = Vec::new();
    for img in document.images() {
        match loader.decode_image(&img, base) {
            Ok(image) => loader.scene.images.push(image),
            Err(e) if prepared.fallible_images.contains(&img.index()) => {
                loader
                    .warnings
                    .push(format!("{e}; the textures using it are ignored"));
                undecoded.push(img.index() as u32);
                loader.scene.images.push(Image {
                    name: "undecoded".into(),
                    width: 1,
                    height: 1,
                    rgba8: vec![255; 4],
                });
            }
            Err(e) => return Err(err(e)),
        }
    }
    for m in document.materials() {
        let mut mat = convert_material(&m, &document, &mut loader.warnings);
        if let Some(sg) = m.pbr_specular_glossiness() {
            apply_spec_gloss(&mut mat, &sg, &mut loader.scene.images);
        }
        for t in mat.texture_slots_mut() {
            if t.is_some_and(|t| undecoded.contains(&t.image)) {
                *t = None;
            }
        }
        assign_uv_slots(&mut mat, &mut loader.warnings);
        loader.scene.materials.push(mat);
    }
    // A file with scenes but no `scene` renders scene 0; a file without
    // scenes, or whose scene has no geometry, is valid and renders the
    // background (Scene::is_empty; the CLI's --strict refuses it).
    match document
        .default_scene()
        .or_else(|| document.scenes().next())
    {
        Some(gscene) => {
            // Mesh uses over the scene's node tree (a node may sit in it
            // once only: glTF forbids cycles and shared children).
            let mut stack: Vec<gltf::Node<'_>> = gscene.nodes().collect();
            let mut seen = vec![false; document.nodes().len()];
            while let Some(n) = stack.pop() {
                if std::mem::replace(&mut seen[n.index()], true) {
                    continue;
                }
                if let Some(m) = n.mesh() {
                    loader.uses[m.index()] += 1;
                }
                stack.extend(n.children());
            }
            for node in gscene.nodes() {
                loader.visit(&node, Mat4::IDENTITY, 0, true)?;
            }
            loader.finish_instancing();
            if loader.scene.triangles.is_empty() {
                loader
                    .warnings
                    .push("the scene has no triangles: only the background is rendered".into());
            }
        }
        None => loader
            .warnings
            .push("the file has no scene: only the background is rendered".into()),
    }
    if let (Some(i), None) = (loader.camera, &loader.scene.camera) {
        return Err(err(format!(
            "camera {i} is not used by any node of the scene"
        )));
    }
    loader.scene.warnings = std::mem::take(&mut loader.warnings);
    loader.scene.validate()?;
    Ok(loader.scene)
}

/// glTF textures may name any TEXCOORD_n; the triangles carry two uv
/// slots. The sets a material's textures name get the slots in increasing
/// order (so sets 0 and 1 keep their own), `uv_sets` records which, and each
/// texture's tex_coord becomes its slot. A material whose textures name more
/// than two sets samples the rest from slot 0, with a warning.
fn assign_uv_slots(mat: &mut Material, warnings: &mut Vec<String>) {
    let mut sets: Vec<u32> = mat
        .texture_slots()
        .iter()
        .filter_map(|(t, _)| t.map(|t| t.tex_coord))
        .collect();
    sets.sort_unstable();
    sets.dedup();
    mat.uv_sets = match sets.as_slice() {
        [] | [0] | [1] | [0, 1] => [0, 1],
        [a] => [*a, *a],
        [a, b, rest @ ..] => {
            if !rest.is_empty() {
                warnings.push(format!(
                    "material '{}': its textures use TEXCOORD sets {sets:?}; two are carried per vertex, so the textures on {rest:?} sample TEXCOORD_{a}",
                    mat.name
                ));
            }
            [*a, *b]
        }
    };
    let uv_sets = mat.uv_sets;
    for t in mat.texture_slots_mut().into_iter().flatten() {
        t.tex_coord = if t.tex_coord == uv_sets[1] && uv_sets[1] != uv_sets[0] {
            1
        } else {
            0
        };
    }
}

fn wrap_mode(w: gltf::texture::WrappingMode) -> Wrap {
    match w {
        gltf::texture::WrappingMode::ClampToEdge => Wrap::Clamp,
        gltf::texture::WrappingMode::MirroredRepeat => Wrap::Mirror,
        gltf::texture::WrappingMode::Repeat => Wrap::Repeat,
    }
}

/// KHR_texture_transform as a 2 x 3 matrix: translation * rotation * scale.
fn transform_matrix(offset: [f32; 2], rotation: f32, scale: [f32; 2]) -> [[f32; 3]; 2] {
    let (s, c) = rotation.sin_cos();
    [
        [c * scale[0], s * scale[1], offset[0]],
        [-s * scale[0], c * scale[1], offset[1]],
    ]
}

fn texture_ref(
    texture: gltf::Texture<'_>,
    tex_coord: u32,
    transform: Option<(gltf::texture::TextureTransform<'_>, Option<u32>)>,
) -> TextureRef {
    let sampler = texture.sampler();
    let mut t = TextureRef::new(texture.source().index() as u32);
    t.wrap = [wrap_mode(sampler.wrap_s()), wrap_mode(sampler.wrap_t())];
    t.nearest = sampler.mag_filter() == Some(gltf::texture::MagFilter::Nearest);
    // The file's set; assign_uv_slots turns it into a slot.
    t.tex_coord = tex_coord;
    if let Some((tt, override_set)) = transform {
        t.transform = transform_matrix(tt.offset(), tt.rotation(), tt.scale());
        t.tex_coord = override_set.unwrap_or(tex_coord);
    }
    t
}

/// KHR_texture_transform of a normal texture (the gltf crate exposes it as
/// raw extension JSON there).
fn normal_transform(n: &gltf::material::NormalTexture<'_>) -> Option<([[f32; 3]; 2], Option<u32>)> {
    let v = n.extension_value("KHR_texture_transform")?;
    json_transform(&serde_json::json!({ "extensions": { "KHR_texture_transform": v } }))
}

/// A textureInfo as a TextureRef (sampler, texCoord, KHR_texture_transform).
fn info_ref(i: gltf::texture::Info<'_>) -> TextureRef {
    let tt = i.texture_transform().map(|t| {
        let set = t.tex_coord();
        (t, set)
    });
    texture_ref(i.texture(), i.tex_coord(), tt)
}

/// KHR_materials_pbrSpecularGlossiness in the metallic-roughness model with
/// KHR_materials_specular (the conversion of the Khronos glTF-Transform
/// tools): base colour = diffuse, metallic 0, roughness = 1 - glossiness,
/// F0 = the specular factor (specular colour = specular / 0.04 at ior 1.5,
/// f90 = 1). The specular-glossiness texture's alpha (glossiness) becomes a
/// metallic-roughness image of green = 1 - glossiness x its factor, added to
/// `images`; its rgb (sRGB specular colour) is the specular colour texture.
fn apply_spec_gloss(
    mat: &mut Material,
    sg: &gltf::material::PbrSpecularGlossiness<'_>,
    images: &mut Vec<Image>,
) {
    mat.base_color = Vec4::from(sg.diffuse_factor());
    mat.base_color_texture = sg.diffuse_texture().map(|i| info_ref(i));
    mat.metallic = 0.0;
    mat.ior = 1.5;
    mat.specular = 1.0;
    mat.specular_color = Vec3::from(sg.specular_factor()) / 0.04;
    let gloss = sg.glossiness_factor();
    mat.roughness = 1.0 - gloss;
    mat.metallic_roughness_texture = None;
    if let Some(i) = sg.specular_glossiness_texture() {
        let mut t = info_ref(i);
        if let Some(src) = images.get(t.image as usize) {
            let rgba8 = src
                .rgba8
                .chunks_exact(4)
                .flat_map(|px| {
                    let rough = 1.0 - gloss * px[3] as f32 / 255.0;
                    [0, (rough * 255.0).round() as u8, 0, 255]
                })
                .collect();
            images.push(Image {
                name: format!("{} (roughness from glossiness)", src.name),
                width: src.width,
                height: src.height,
                rgba8,
            });
            mat.specular_color_texture = Some(t);
            t.image = (images.len() - 1) as u32;
            mat.roughness = 1.0;
            mat.metallic_roughness_texture = Some(t);
        }
    }
}

/// A textureInfo given as extension JSON (the `gltf` crate parses only the
/// extensions it knows): its texture, texCoord and KHR_texture_transform.
fn json_texture_ref(doc: &gltf::Document, info: Option<&serde_json::Value>) -> Option<TextureRef> {
    let info = info?;
    let index = info.get("index")?.as_u64()? as usize;
    let texture = doc.textures().nth(index)?;
    let set = info.get("texCoord").and_then(|x| x.as_u64()).unwrap_or(0) as u32;
    let mut t = texture_ref(texture, set, None);
    if let Some((matrix, over)) = json_transform(info) {
        t.transform = matrix;
        if let Some(s) = over {
            t.tex_coord = s;
        }
    }
    Some(t)
}

/// KHR_texture_transform of a textureInfo's JSON: the matrix and the
/// texCoord it overrides, if any.
fn json_transform(info: &serde_json::Value) -> Option<([[f32; 3]; 2], Option<u32>)> {
    let v = info.get("extensions")?.get("KHR_texture_transform")?;
    let pair = |key: &str, d: f32| -> [f32; 2] {
        v.get(key)
            .and_then(|a| a.as_array())
            .map(|a| {
                [
                    a.first().and_then(|x| x.as_f64()).unwrap_or(d as f64) as f32,
                    a.get(1).and_then(|x| x.as_f64()).unwrap_or(d as f64) as f32,
                ]
            })
            .unwrap_or([d, d])
    };
    let rotation = v.get("rotation").and_then(|x| x.as_f64()).unwrap_or(0.0) as f32;
    let set = v.get("texCoord").and_then(|x| x.as_u64()).map(|x| x as u32);
    Some((
        transform_matrix(pair("offset", 0.0), rotation, pair("scale", 1.0)),
        set,
    ))
}

/// KHR_materials_clearcoat, read from its JSON: weight and roughness with
/// their textures, and the coat's own normal texture.
fn apply_clearcoat(mat: &mut Material, m: &gltf::Material<'_>, doc: &gltf::Document) {
    let Some(cc) = m.extension_value("KHR_materials_clearcoat") else {
        return;
    };
    let num = |k: &str| cc.get(k).and_then(|x| x.as_f64()).map(|x| x as f32);
    mat.clearcoat.weight = num("clearcoatFactor").unwrap_or(0.0).clamp(0.0, 1.0);
    mat.clearcoat.roughness = num("clearcoatRoughnessFactor")
        .unwrap_or(0.0)
        .clamp(0.0, 1.0);
    mat.clearcoat.texture = json_texture_ref(doc, cc.get("clearcoatTexture"));
    mat.clearcoat.roughness_texture = json_texture_ref(doc, cc.get("clearcoatRoughnessTexture"));
    mat.clearcoat.normal_texture = json_texture_ref(doc, cc.get("clearcoatNormalTexture"));
    mat.clearcoat.normal_scale = cc
        .get("clearcoatNormalTexture")
        .and_then(|t| t.get("scale"))
        .and_then(|x| x.as_f64())
        .unwrap_or(1.0) as f32;
}

/// KHR_materials_anisotropy and KHR_materials_iridescence, read from their
/// JSON (the `gltf` crate does not parse them).
fn apply_anisotropy_iridescence(mat: &mut Material, m: &gltf::Material<'_>, doc: &gltf::Document) {
    let num = |v: &serde_json::Value, k: &str| v.get(k).and_then(|x| x.as_f64()).map(|x| x as f32);
    if let Some(a) = m.extension_value("KHR_materials_anisotropy") {
        mat.anisotropy.strength = num(a, "anisotropyStrength").unwrap_or(0.0).clamp(0.0, 1.0);
        mat.anisotropy.rotation = num(a, "anisotropyRotation").unwrap_or(0.0);
        mat.anisotropy.texture = json_texture_ref(doc, a.get("anisotropyTexture"));
    }
    if let Some(ir) = m.extension_value("KHR_materials_iridescence") {
        let d = super::Iridescence::default();
        mat.iridescence = super::Iridescence {
            factor: num(ir, "iridescenceFactor")
                .unwrap_or(d.factor)
                .clamp(0.0, 1.0),
            ior: num(ir, "iridescenceIor").unwrap_or(d.ior).max(1.0),
            thickness_min: num(ir, "iridescenceThicknessMinimum")
                .unwrap_or(d.thickness_min)
                .max(0.0),
            thickness_max: num(ir, "iridescenceThicknessMaximum")
                .unwrap_or(d.thickness_max)
                .max(0.0),
            texture: json_texture_ref(doc, ir.get("iridescenceTexture")),
            thickness_texture: json_texture_ref(doc, ir.get("iridescenceThicknessTexture")),
        };
    }
}

fn convert_material(
    m: &gltf::Material<'_>,
    doc: &gltf::Document,
    warnings: &mut Vec<String>,
) -> Material {
    let pbr = m.pbr_metallic_roughness();
    let strength = m.emissive_strength().unwrap_or(1.0);
    let name = m
        .name()
        .map(String::from)
        .unwrap_or_else(|| format!("material {}", m.index().unwrap_or(0)));
    let base_color_texture = pbr.base_color_texture().map(|i| info_ref(i));
    let metallic_roughness_texture = pbr.metallic_roughness_texture().map(|i| info_ref(i));
    let emissive_texture = m.emissive_texture().map(|i| info_ref(i));
    let specular_texture = m
        .specular()
        .and_then(|s| s.specular_texture())
        .map(|i| info_ref(i));
    let specular_color_texture = m
        .specular()
        .and_then(|s| s.specular_color_texture())
        .map(|i| info_ref(i));
    let transmission_texture = m
        .transmission()
        .and_then(|t| t.transmission_texture())
        .map(|i| info_ref(i));
    let (normal_texture, normal_scale) = match m.normal_texture() {
        Some(n) => {
            let mut t = texture_ref(n.texture(), n.tex_coord(), None);
            if let Some((matrix, set)) = normal_transform(&n) {
                t.transform = matrix;
                if let Some(set) = set {
                    t.tex_coord = set;
                }
            }
            (Some(t), n.scale())
        }
        None => (None, 1.0),
    };
    let mut mat = Material {
        base_color_texture,
        metallic_roughness_texture,
        normal_texture,
        emissive_texture,
        normal_scale,
        name,
        base_color: Vec4::from(pbr.base_color_factor()),
        emission: Vec3::from(m.emissive_factor()) * strength,
        metallic: pbr.metallic_factor(),
        roughness: pbr.roughness_factor(),
        ior: m.ior().unwrap_or(1.5),
        transmission: m
            .transmission()
            .map(|t| t.transmission_factor())
            .unwrap_or(0.0),
        specular: m.specular().map(|s| s.specular_factor()).unwrap_or(1.0),
        specular_color: m
            .specular()
            .map(|s| Vec3::from(s.specular_color_factor()))
            .unwrap_or(Vec3::ONE),
        // Transmission without KHR_materials_volume (or with thickness 0) is a
        // thin-walled surface; with a volume it is a solid that refracts.
        thin: m.volume().is_none_or(|v| v.thickness_factor() <= 0.0),
        unlit: m.extension_value("KHR_materials_unlit").is_some(),
        alpha_blend: m.alpha_mode() == gltf::material::AlphaMode::Blend,
        attenuation_color: m
            .volume()
            .map(|v| Vec3::from(v.attenuation_color()))
            .unwrap_or(Vec3::ONE),
        attenuation_distance: m
            .volume()
            .map(|v| v.attenuation_distance())
            .unwrap_or(f32::INFINITY),
        alpha_cutoff: match m.alpha_mode() {
            gltf::material::AlphaMode::Mask => Some(m.alpha_cutoff().unwrap_or(0.5)),
            _ => None,
        },
        double_sided: m.double_sided(),
        procedural: Default::default(),
        uv_sets: [0, 1],
        specular_texture,
        specular_color_texture,
        transmission_texture,
        clearcoat: Default::default(),
        sheen: Default::default(),
        anisotropy: Default::default(),
        iridescence: Default::default(),
    };
    apply_clearcoat(&mut mat, m, doc);
    apply_anisotropy_iridescence(&mut mat, m, doc);
    if let Some(sh) = m.extension_value("KHR_materials_sheen") {
        let c = |i: usize| {
            sh.get("sheenColorFactor")
                .and_then(|v| v.get(i))
                .and_then(|x| x.as_f64())
                .unwrap_or(0.0) as f32
        };
        mat.sheen.color = Vec3::new(c(0), c(1), c(2));
        mat.sheen.roughness = sh
            .get("sheenRoughnessFactor")
            .and_then(|x| x.as_f64())
            .unwrap_or(0.0) as f32;
        mat.sheen.color_texture = json_texture_ref(doc, sh.get("sheenColorTexture"));
        mat.sheen.roughness_texture = json_texture_ref(doc, sh.get("sheenRoughnessTexture"));
    }
    if m.extension_value("KHR_materials_dispersion").is_some() {
        warnings.push(format!(
            "material '{}': KHR_materials_dispersion is not rendered (no spectral transport); its IOR, at 587.6 nm, is used for every wavelength",
            mat.name
        ));
    }
    mat
}

impl<'a> Loader<'a> {
    fn err(&self, detail: String) -> Error {
        Error::Gltf {
            path: self.path.to_path_buf(),
            detail,
        }
    }

    /// Adds `node` and its subtree. `visible` is false below a node that
    /// KHR_node_visibility hides: its meshes are not rendered (its cameras
    /// and lights still count).
    fn visit(
        &mut self,
        node: &gltf::Node<'_>,
        parent: Mat4,
        depth: usize,
        visible: bool,
    ) -> Result<()> {
        let node_name = match node.name() {
            Some(n) => format!("node {} '{n}'", node.index()),
            None => format!("node {}", node.index()),
        };
        if depth > 256 {
            return Err(self.err(format!("{node_name}: node hierarchy deeper than 256")));
        }
        let local = match &self.anim {
            Some(a) => a.locals[node.index()],
            None => Mat4::from_cols_array_2d(&node.transform().matrix()),
        };
        if !local.is_finite() {
            return Err(self.err(format!("{node_name} has a non-finite transform")));
        }
        let world = parent * local;
        let visible = visible
            && node
                .extension_value("KHR_node_visibility")
                .and_then(|v| v.get("visible"))
                .and_then(serde_json::Value::as_bool)
                .unwrap_or(true);
        if let (Some(mesh), true) = (node.mesh(), visible) {
            let pose = self.pose(node, &mesh, &node_name)?;
            let rigid = pose.joints.is_none();
            let placements: Vec<Mat4> = match node.extension_value("EXT_mesh_gpu_instancing") {
                Some(inst) if rigid => self
                    .instances(inst, &node_name)?
                    .iter()
                    .map(|m| world * *m)
                    .collect(),
                Some(_) => {
                    self.warnings.push(format!(
                        "{node_name}: EXT_mesh_gpu_instancing on a skinned mesh is not defined; one skinned copy is rendered"
                    ));
                    vec![world]
                }
                None => vec![world],
            };
            // A rigid mesh placed more than once is stored once (a two-level
            // BVH), unless it emits (lights are sampled from world
            // triangles), has morph targets (each node may weigh them its
            // own way), an animation is played (frames refit one
            // single-level tree) or a placement is not affine.
            let share = rigid
                && pose.weights.is_empty()
                && self.anim.is_none()
                && (placements.len() > 1 || self.uses[mesh.index()] > 1)
                && placements.iter().all(|m| m.row(3) == Vec4::W)
                && !self.emits(&mesh);
            if share {
                let id = self.shared_mesh(&mesh, &pose, &node_name)?;
                for (i, m) in placements.into_iter().enumerate() {
                    let p = Placement::new(m);
                    if p.det.abs() < 1e-20 || !p.normal.is_finite() {
                        self.warnings.push(format!(
                            "{node_name}: instance {i} of mesh {} has a singular transform and is skipped",
                            mesh.index()
                        ));
                        continue;
                    }
                    self.instances.push(Instance {
                        mesh: id,
                        object_to_world: m,
                    });
                }
            } else if placements.len() == 1 {
                self.add_mesh(&mesh, world, &node_name, &pose)?;
            } else {
                for (i, m) in placements.iter().enumerate() {
                    let name = format!("{node_name} instance {i}");
                    self.add_mesh(&mesh, *m, &name, &pose)?;
                }
            }
        }
        if let Some(cam) = node.camera() {
            let wanted = match self.camera {
                Some(i) => cam.index() == i,
                None => self.scene.camera.is_none(),
            };
            if wanted {
                let eye = world.transform_point3(Vec3::ZERO);
                let towards = world.transform_vector3(-Vec3::Z).normalize_or_zero();
                let up = world.transform_vector3(Vec3::Y).normalize_or_zero();
                let camera = match cam.projection() {
                    gltf::camera::Projection::Perspective(p) => Camera {
                        eye,
                        target: eye + towards,
                        up,
                        yfov: p.yfov(),
                        aspect: p.aspect_ratio(),
                        ortho: None,
                    },
                    gltf::camera::Projection::Orthographic(o) => Camera {
                        eye,
                        target: eye + towards,
                        up,
                        yfov: 45f32.to_radians(),
                        aspect: (o.ymag().abs() > 0.0).then(|| o.xmag().abs() / o.ymag().abs()),
                        ortho: Some(o.ymag().abs()),
                    },
                };
                camera
                    .validate()
                    .map_err(|e| self.err(format!("{node_name}: {e}")))?;
                self.scene.camera = Some(camera);
            }
        }
        if let Some(light) = node.light() {
            let position = world.transform_point3(Vec3::ZERO);
            let direction = world.transform_vector3(-Vec3::Z).normalize_or_zero();
            let color = Vec3::from(light.color());
            let intensity = color * light.intensity() / LUMENS_PER_WATT;
            let kind = match light.kind() {
                gltf::khr_lights_punctual::Kind::Point => LightKind::Point,
                gltf::khr_lights_punctual::Kind::Directional => LightKind::Directional,
                gltf::khr_lights_punctual::Kind::Spot {
                    inner_cone_angle,
                    outer_cone_angle,
                } => LightKind::Spot {
                    inner: inner_cone_angle.min(outer_cone_angle),
                    outer: outer_cone_angle,
                },
            };
            if kind != LightKind::Point && direction == Vec3::ZERO {
                return Err(self.err(format!("{node_name}: light has a degenerate orientation")));
            }
            self.scene.lights.push(Light {
                kind,
                position,
                direction,
                intensity,
                range: light.range().filter(|r| *r > 0.0),
            });
        }
        for child in node.children() {
            self.visit(&child, world, depth + 1, visible)?;
        }
        Ok(())
    }

    /// Decodes `img` to 8-bit RGBA: its bytes from a data URI, a file beside
    /// the glTF or a buffer view, in any format the `image` crate reads
    /// (PNG, JPEG, WebP, DDS, ...), recognised by content: the mimeType is
    /// only a hint, as files often get it wrong.
    fn decode_image(
        &self,
        img: &gltf::Image<'_>,
        base: &Path,
    ) -> std::result::Result<Image, String> {
        let name = match img.name() {
            Some(n) => format!("images[{}] '{n}'", img.index()),
            None => format!("images[{}]", img.index()),
        };
        let (bytes, mime): (std::borrow::Cow<'_, [u8]>, Option<&str>) = match img.source() {
            gltf::image::Source::View { view, mime_type } => (
                self.view_bytes(&view, 0, view.length(), &name)
                    .map_err(|e| e.to_string())?
                    .into(),
                Some(mime_type),
            ),
            gltf::image::Source::Uri { uri, mime_type } => match uri.strip_prefix("data:") {
                Some(rest) => {
                    let (bytes, mime) = data_uri(rest, &name)?;
                    (bytes.into(), mime.or(mime_type))
                }
                None => {
                    let file = base.join(super::gltf_json::percent_decode(uri));
                    let bytes = std::fs::read(&file)
                        .map_err(|e| format!("{name}: cannot read {}: {e}", file.display()))?;
                    (bytes.into(), mime_type)
                }
            },
        };
        if bytes.starts_with(KTX2_IDENTIFIER) || mime == Some("image/ktx2") {
            return decode_ktx2(&bytes, &name).map(|(width, height, rgba8)| Image {
                name: img.name().map(String::from).unwrap_or(name),
                width,
                height,
                rgba8,
            });
        }
        let hinted = match mime {
            Some("image/png") => Some(image::ImageFormat::Png),
            Some("image/jpeg") => Some(image::ImageFormat::Jpeg),
            Some("image/webp") => Some(image::ImageFormat::WebP),
            Some("image/vnd-ms.dds") => Some(image::ImageFormat::Dds),
            _ => None,
        };
        let decoded = match (image::guess_format(&bytes), hinted) {
            (Ok(f), _) | (Err(_), Some(f)) => image::load_from_memory_with_format(&bytes, f),
            (Err(e), None) => Err(e),
        }
        .map_err(|e| {
            format!(
                "{name} ({}, {} bytes) does not decode: {e}",
                mime.unwrap_or("no mimeType"),
                bytes.len()
            )
        })?;
        let rgba = decoded.to_rgba8();
        if rgba.width() == 0 || rgba.height() == 0 {
            return Err(format!("{name} has no pixels"));
        }
        Ok(Image {
            name: img.name().map(String::from).unwrap_or(name),
            width: rgba.width(),
            height: rgba.height(),
            rgba8: rgba.into_raw(),
        })
    }

    /// The pose `node` shows its mesh in: the file's, or the animation's at
    /// the time asked for (morph weights; skin joints follow the animated
    /// globals).
    fn pose(&self, node: &gltf::Node<'_>, mesh: &gltf::Mesh<'_>, node_name: &str) -> Result<Pose> {
        let animated = self
            .anim
            .as_ref()
            .and_then(|a| a.weights[node.index()].clone());
        let weights = animated.unwrap_or_else(|| {
            node.weights()
                .or(mesh.weights())
                .map(<[f32]>::to_vec)
                .unwrap_or_default()
        });
        if let Some(i) = weights.iter().position(|w| !w.is_finite()) {
            return Err(self.err(format!("{node_name}: morph weight {i} is not finite")));
        }
        let Some(skin) = node.skin() else {
            return Ok(Pose {
                weights,
                joints: None,
            });
        };
        let what = match skin.name() {
            Some(n) => format!("skin {} '{n}'", skin.index()),
            None => format!("skin {}", skin.index()),
        };
        let inverse_bind = match skin.inverse_bind_matrices() {
            Some(acc) => self.read_mat4s(&acc, &format!("inverseBindMatrices of {what}"))?,
            None => Vec::new(),
        };
        let joints: Vec<gltf::Node<'_>> = skin.joints().collect();
        if !inverse_bind.is_empty() && inverse_bind.len() < joints.len() {
            return Err(self.err(format!(
                "{what} has {} joints but {} inverse bind matrices",
                joints.len(),
                inverse_bind.len()
            )));
        }
        let joints = joints
            .iter()
            .enumerate()
            .map(|(k, j)| {
                let g = self.globals[j.index()];
                if !g.is_finite() {
                    return Err(self.err(format!(
                        "{what}: joint {k} (node {}) has a non-finite transform",
                        j.index()
                    )));
                }
                Ok(g * inverse_bind.get(k).copied().unwrap_or(Mat4::IDENTITY))
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Pose {
            weights,
            joints: Some(joints),
        })
    }

    /// Linear blend skinning matrices, one per vertex: the joint matrices
    /// weighted by JOINTS_n / WEIGHTS_n (every set the primitive has), the
    /// weights normalised to sum 1. None when the primitive has no JOINTS_0
    /// and WEIGHTS_0. A vertex with no weight keeps the node's transform.
    fn skin_matrices(
        &self,
        prim: &gltf::Primitive<'_>,
        joints: &[Mat4],
        count: usize,
        fallback: Mat4,
        label: &str,
    ) -> Result<Option<Vec<Mat4>>> {
        let mut out = vec![Mat4::ZERO; count];
        let mut total = vec![0.0f32; count];
        let mut sets = 0;
        while let (Some(ja), Some(wa)) = (
            prim.get(&gltf::Semantic::Joints(sets)),
            prim.get(&gltf::Semantic::Weights(sets)),
        ) {
            let j = self.read_floats(&ja, &format!("JOINTS_{sets} of {label}"))?;
            let w = self.read_floats(&wa, &format!("WEIGHTS_{sets} of {label}"))?;
            for (what, len) in [("JOINTS", j.len()), ("WEIGHTS", w.len())] {
                if len != count {
                    return Err(self.err(format!(
                        "{label}: {what}_{sets} has {len} elements but POSITION has {count}"
                    )));
                }
            }
            for v in 0..count {
                for k in 0..4 {
                    let wt = w[v][k];
                    if wt == 0.0 {
                        continue;
                    }
                    if !wt.is_finite() || wt < 0.0 {
                        return Err(
                            self.err(format!("{label}: WEIGHTS_{sets} of vertex {v} is {wt}"))
                        );
                    }
                    let ji = j[v][k] as usize;
                    let m = joints.get(ji).ok_or_else(|| {
                        self.err(format!(
                            "{label}: JOINTS_{sets} of vertex {v} names joint {ji}, but the skin has {}",
                            joints.len()
                        ))
                    })?;
                    out[v] += *m * wt;
                    total[v] += wt;
                }
            }
            sets += 1;
        }
        if sets == 0 {
            return Ok(None);
        }
        for (m, t) in out.iter_mut().zip(total) {
            *m = if t > 0.0 { *m * (1.0 / t) } else { fallback };
        }
        Ok(Some(out))
    }

    /// Adds the primitive's morph targets, each times its weight, to the
    /// object-space positions, normals and tangents (xyz).
    fn morph(
        &self,
        prim: &gltf::Primitive<'_>,
        weights: &[f32],
        label: &str,
        positions: &mut [Vec3],
        mut normals: Option<&mut Vec<Vec3>>,
        mut tangents: Option<&mut Vec<Vec4>>,
    ) -> Result<()> {
        let count = positions.len();
        for (i, target) in prim.morph_targets().enumerate() {
            let w = weights.get(i).copied().unwrap_or(0.0);
            if w == 0.0 {
                continue;
            }
            let deltas =
                |acc: Option<gltf::Accessor<'_>>, what: &str| -> Result<Option<Vec<Vec3>>> {
                    let Some(acc) = acc else { return Ok(None) };
                    let what = format!("morph target {i} {what} of {label}");
                    if acc.dimensions() != Dimensions::Vec3 {
                        return Err(self.err(format!(
                            "accessor {} ({what}) is {:?}, expected Vec3",
                            acc.index(),
                            acc.dimensions()
                        )));
                    }
                    let d = self.read_floats(&acc, &what)?;
                    if d.len() != count {
                        return Err(self.err(format!(
                            "{what} has {} elements but POSITION has {count}",
                            d.len()
                        )));
                    }
                    Ok(Some(
                        d.into_iter().map(|v| Vec3::new(v[0], v[1], v[2])).collect(),
                    ))
                };
            if let Some(d) = deltas(target.positions(), "POSITION")? {
                for (p, d) in positions.iter_mut().zip(d) {
                    *p += w * d;
                }
            }
            if let (Some(n), Some(d)) =
                (normals.as_deref_mut(), deltas(target.normals(), "NORMAL")?)
            {
                for (n, d) in n.iter_mut().zip(d) {
                    *n += w * d;
                }
            }
            if let (Some(t), Some(d)) = (
                tangents.as_deref_mut(),
                deltas(target.tangents(), "TANGENT")?,
            ) {
                for (t, d) in t.iter_mut().zip(d) {
                    *t += (w * d).extend(0.0);
                }
            }
        }
        Ok(())
    }

    fn document_accessor(&self, i: usize) -> Option<gltf::Accessor<'a>> {
        self.document.accessors().nth(i)
    }

    /// The instance transforms of an EXT_mesh_gpu_instancing extension
    /// object: T * R * S from its TRANSLATION, ROTATION (unit quaternion) and
    /// SCALE accessors, each optional, all of one count. Instances are
    /// flattened: each becomes a copy of the mesh's triangles.
    fn instances(&self, ext: &serde_json::Value, node_name: &str) -> Result<Vec<Mat4>> {
        let what = format!("{node_name}: EXT_mesh_gpu_instancing");
        let attr = |name: &str| -> Result<Option<Vec<Vec4>>> {
            let Some(v) = ext.get("attributes").and_then(|a| a.get(name)) else {
                return Ok(None);
            };
            let idx = v.as_u64().unwrap_or(u64::MAX) as usize;
            let acc = self
                .document_accessor(idx)
                .ok_or_else(|| self.err(format!("{what}: {name} accessor {v} does not exist")))?;
            let dims = if name == "ROTATION" {
                Dimensions::Vec4
            } else {
                Dimensions::Vec3
            };
            if acc.dimensions() != dims {
                return Err(self.err(format!(
                    "{what}: {name} accessor {idx} is {:?}, expected {dims:?}",
                    acc.dimensions()
                )));
            }
            let values = self.read_floats(&acc, &format!("{what} {name}"))?;
            Ok(Some(values.into_iter().map(Vec4::from).collect()))
        };
        let (t, r, sc) = (attr("TRANSLATION")?, attr("ROTATION")?, attr("SCALE")?);
        let counts: Vec<usize> = [&t, &r, &sc]
            .iter()
            .filter_map(|a| a.as_ref().map(Vec::len))
            .collect();
        let Some(&n) = counts.first() else {
            return Err(self.err(format!("{what} has no TRANSLATION, ROTATION or SCALE")));
        };
        if counts.iter().any(|&c| c != n) {
            return Err(self.err(format!("{what}: attribute counts differ ({counts:?})")));
        }
        (0..n)
            .map(|i| {
                let tr = t.as_ref().map_or(Vec3::ZERO, |t| t[i].truncate());
                let rot = r
                    .as_ref()
                    .map_or(glam::Quat::IDENTITY, |r| glam::Quat::from_vec4(r[i]));
                let s = sc.as_ref().map_or(Vec3::ONE, |s| s[i].truncate());
                let m = Mat4::from_scale_rotation_translation(s, rot.normalize(), tr);
                if m.is_finite() {
                    Ok(m)
                } else {
                    Err(self.err(format!("{what}: instance {i} has a non-finite transform")))
                }
            })
            .collect()
    }

    /// The bytes of `len` from `offset` in buffer view `view`, bounds-checked
    /// against the view and its buffer.
    fn view_bytes(
        &self,
        view: &gltf::buffer::View<'_>,
        offset: usize,
        len: usize,
        name: &str,
    ) -> Result<&[u8]> {
        let buffer = view.buffer().index();
        let data = self.buffers.get(buffer).map(|b| &b.0[..]).unwrap_or(&[]);
        let view_end = view.offset() as u64 + view.length() as u64;
        if view_end > data.len() as u64 {
            return Err(self.err(format!(
                "{name}: buffer view {} covers bytes {}..{view_end} of buffer {buffer}, which has {} bytes",
                view.index(),
                view.offset(),
                data.len()
            )));
        }
        let end = offset as u64 + len as u64;
        if end > view.length() as u64 {
            return Err(self.err(format!(
                "{name}: needs bytes {offset}..{end} of buffer view {}, which has {}",
                view.index(),
                view.length()
            )));
        }
        let start = view.offset() + offset;
        Ok(&data[start..start + len])
    }

    /// Reads any numeric accessor as floats (up to 4 components, the rest 0):
    /// float, or integer components converted as the spec says (normalized
    /// ones to [0, 1] / [-1, 1], others by value), which covers
    /// KHR_mesh_quantization; an accessor without a buffer view is zeros;
    /// sparse substitutions are applied. Every read is bounds-checked.
    fn read_floats(&self, acc: &gltf::Accessor<'_>, what: &str) -> Result<Vec<[f32; 4]>> {
        self.read_elements::<4>(acc, what)
    }

    /// A MAT4 accessor of floats (skin inverse bind matrices), column-major.
    fn read_mat4s(&self, acc: &gltf::Accessor<'_>, what: &str) -> Result<Vec<Mat4>> {
        if acc.dimensions() != Dimensions::Mat4 || acc.data_type() != DataType::F32 {
            return Err(self.err(format!(
                "accessor {} ({what}) is {:?} of {:?}, expected MAT4 of floats",
                acc.index(),
                acc.dimensions(),
                acc.data_type()
            )));
        }
        let m = self.read_elements::<16>(acc, what)?;
        if let Some(i) = m.iter().position(|c| c.iter().any(|x| !x.is_finite())) {
            return Err(self.err(format!(
                "accessor {} ({what}): matrix {i} is not finite",
                acc.index()
            )));
        }
        Ok(m.iter().map(Mat4::from_cols_array).collect())
    }

    /// [`Self::read_floats`] for elements of up to N components (matrices of
    /// floats too: their columns are not padded).
    fn read_elements<const N: usize>(
        &self,
        acc: &gltf::Accessor<'_>,
        what: &str,
    ) -> Result<Vec<[f32; N]>> {
        let name = match acc.name() {
            Some(n) => format!("accessor {} '{n}' ({what})", acc.index()),
            None => format!("accessor {} ({what})", acc.index()),
        };
        let dims = acc.dimensions().multiplicity();
        if dims > N {
            return Err(self.err(format!("{name} is {:?}, not a vector", acc.dimensions())));
        }
        let ty = acc.data_type();
        let comp = ty.size();
        let normalized = acc.normalized();
        let elem = dims * comp;
        let decode = |b: &[u8]| -> [f32; N] {
            let mut out = [0.0f32; N];
            for (c, o) in out.iter_mut().enumerate().take(dims) {
                let x = &b[c * comp..(c + 1) * comp];
                *o = match ty {
                    DataType::F32 => f32::from_le_bytes([x[0], x[1], x[2], x[3]]),
                    DataType::U8 if normalized => x[0] as f32 / 255.0,
                    DataType::U8 => x[0] as f32,
                    DataType::I8 if normalized => (x[0] as i8 as f32 / 127.0).max(-1.0),
                    DataType::I8 => x[0] as i8 as f32,
                    DataType::U16 if normalized => {
                        u16::from_le_bytes([x[0], x[1]]) as f32 / 65535.0
                    }
                    DataType::U16 => u16::from_le_bytes([x[0], x[1]]) as f32,
                    DataType::I16 if normalized => {
                        (i16::from_le_bytes([x[0], x[1]]) as f32 / 32767.0).max(-1.0)
                    }
                    DataType::I16 => i16::from_le_bytes([x[0], x[1]]) as f32,
                    DataType::U32 => u32::from_le_bytes([x[0], x[1], x[2], x[3]]) as f32,
                };
            }
            out
        };
        let count = acc.count();
        // With a buffer view the buffer bounds the count; without one (or
        // with a sparse count) only this limit does.
        if count > MAX_ACCESSOR_ELEMENTS {
            return Err(self.err(format!(
                "{name} has {count} elements, more than the {MAX_ACCESSOR_ELEMENTS} vkwave reads"
            )));
        }
        let mut out = vec![[0.0f32; N]; count];
        if let Some(view) = acc.view() {
            let stride = view.stride().unwrap_or(elem);
            if stride < elem {
                return Err(self.err(format!(
                    "{name}: byte stride {stride} is less than its {elem}-byte elements"
                )));
            }
            let len = stride * (count - 1) + elem;
            let bytes = self.view_bytes(&view, acc.offset(), len, &name)?;
            for (i, o) in out.iter_mut().enumerate() {
                *o = decode(&bytes[i * stride..i * stride + elem]);
            }
        }
        if let Some(sparse) = acc.sparse() {
            let n = sparse.count();
            let ix = sparse.indices();
            let isize = match ix.index_type() {
                gltf::accessor::sparse::IndexType::U8 => 1,
                gltf::accessor::sparse::IndexType::U16 => 2,
                gltf::accessor::sparse::IndexType::U32 => 4,
            };
            let what_ix = format!("{name} sparse indices");
            let ib = self.view_bytes(&ix.view(), ix.offset(), n * isize, &what_ix)?;
            let vals = sparse.values();
            let what_v = format!("{name} sparse values");
            let vb = self.view_bytes(&vals.view(), vals.offset(), n * elem, &what_v)?;
            for k in 0..n {
                let b = &ib[k * isize..(k + 1) * isize];
                let i = match isize {
                    1 => b[0] as usize,
                    2 => u16::from_le_bytes([b[0], b[1]]) as usize,
                    _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize,
                };
                let slot = out.get_mut(i).ok_or_else(|| {
                    self.err(format!(
                        "{name}: sparse index {i} is past its {count} elements"
                    ))
                })?;
                *slot = decode(&vb[k * elem..(k + 1) * elem]);
            }
        }
        Ok(out)
    }

    /// Reads an index accessor (unsigned integer scalars, sparse or not).
    fn read_indices(&self, acc: &gltf::Accessor<'_>, what: &str) -> Result<Vec<u32>> {
        if !matches!(
            acc.data_type(),
            DataType::U8 | DataType::U16 | DataType::U32
        ) || acc.dimensions() != Dimensions::Scalar
            || acc.normalized()
        {
            return Err(self.err(format!(
                "accessor {} ({what}) is {:?} of {:?}, expected unsigned integer scalars",
                acc.index(),
                acc.dimensions(),
                acc.data_type()
            )));
        }
        // u32 values above 2^24 do not survive f32: read those exactly.
        if acc.data_type() == DataType::U32 && acc.sparse().is_none() {
            if let Some(view) = acc.view() {
                let stride = view.stride().unwrap_or(4).max(4);
                let count = acc.count();
                let bytes = self.view_bytes(&view, acc.offset(), stride * (count - 1) + 4, what)?;
                return Ok((0..count)
                    .map(|i| {
                        let b = &bytes[i * stride..i * stride + 4];
                        u32::from_le_bytes([b[0], b[1], b[2], b[3]])
                    })
                    .collect());
            }
        }
        Ok(self
            .read_floats(acc, what)?
            .into_iter()
            .map(|v| v[0] as u32)
            .collect())
    }

    fn material_index(&mut self, m: &gltf::Material<'_>) -> u32 {
        if let Some(i) = m.index() {
            return i as u32;
        }
        // The glTF default material (metallic 1, roughness 1, white).
        if let Some(i) = self.default_material {
            return i;
        }
        let mut mat = convert_material(m, self.document, &mut self.warnings);
        mat.name = "glTF default".into();
        self.scene.materials.push(mat);
        let i = (self.scene.materials.len() - 1) as u32;
        self.default_material = Some(i);
        i
    }

    /// Whether a primitive of `mesh` has an emissive material.
    fn emits(&mut self, mesh: &gltf::Mesh<'_>) -> bool {
        mesh.primitives().any(|p| {
            let m = self.material_index(&p.material());
            self.scene.materials[m as usize].is_emissive()
        })
    }

    /// The shared (instanced) copy of `mesh` (rigid, without morph
    /// targets), in object space: made on first use.
    fn shared_mesh(&mut self, mesh: &gltf::Mesh<'_>, pose: &Pose, node_name: &str) -> Result<u32> {
        let key = mesh.index();
        if let Some(&id) = self.shared.get(&key) {
            return Ok(id);
        }
        let start = self.scene.triangles.len();
        self.add_mesh(mesh, Mat4::IDENTITY, node_name, pose)?;
        let triangles = self.scene.triangles.split_off(start);
        let id = self.shared_meshes.len() as u32;
        self.shared_meshes.push(triangles);
        self.shared.insert(key, id);
        Ok(id)
    }

    /// Appends the shared meshes after the world triangles and records the
    /// instances (Scene::instancing).
    fn finish_instancing(&mut self) {
        if self.instances.is_empty() {
            return;
        }
        let mut meshes = Vec::with_capacity(self.shared_meshes.len());
        for m in std::mem::take(&mut self.shared_meshes) {
            let start = self.scene.triangles.len();
            self.scene.triangles.extend(m);
            meshes.push(start..self.scene.triangles.len());
        }
        self.scene.instancing = Instancing {
            meshes,
            instances: std::mem::take(&mut self.instances),
        };
    }

    /// Adds `mesh` in `pose`: morphed, then placed by the node's `world`
    /// transform, or by linear blend skinning, which replaces it (glTF: the
    /// transform of a skinned mesh's node is ignored).
    fn add_mesh(
        &mut self,
        mesh: &gltf::Mesh<'_>,
        world: Mat4,
        node_name: &str,
        pose: &Pose,
    ) -> Result<()> {
        let mesh_name = mesh.name().unwrap_or("unnamed");
        let rigid = Placement::new(world);
        // Warnings gathered while `read` borrows self.
        let mut unskinned = Vec::new();
        if pose.joints.is_none() && (rigid.det.abs() < 1e-20 || !rigid.normal.is_finite()) {
            self.warnings.push(format!(
                "{node_name}: mesh '{mesh_name}' has a singular transform and is skipped"
            ));
            return Ok(());
        }
        for (pi, prim) in mesh.primitives().enumerate() {
            let label = format!("mesh {} '{mesh_name}' primitive {pi}", mesh.index());
            let mode = prim.mode();
            if !matches!(
                mode,
                Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
            ) {
                self.warnings
                    .push(format!("{label}: mode {mode:?} is not triangles; skipped"));
                continue;
            }
            // The spec allows a primitive without positions; viewers skip it.
            let Some(pos_acc) = prim.get(&gltf::Semantic::Positions) else {
                self.warnings
                    .push(format!("{label} has no POSITION attribute; skipped"));
                continue;
            };
            let material = self.material_index(&prim.material());
            let uv_sets = self.scene.materials[material as usize].uv_sets;
            // Attributes are read by read_floats: any numeric type
            // (KHR_mesh_quantization), sparse or without a buffer view.
            let read = |acc: &gltf::Accessor<'_>, what: &str, dims: Dimensions| {
                let what = format!("{what} of {label}");
                if acc.dimensions() != dims {
                    return Err(self.err(format!(
                        "accessor {} ({what}) is {:?}, expected {dims:?}",
                        acc.index(),
                        acc.dimensions()
                    )));
                }
                self.read_floats(acc, &what)
            };
            let mut positions: Vec<Vec3> = read(&pos_acc, "POSITION", Dimensions::Vec3)?
                .into_iter()
                .map(|p| Vec4::from(p).truncate())
                .collect();
            let mut normals: Option<Vec<Vec3>> = match prim.get(&gltf::Semantic::Normals) {
                Some(acc) => Some(
                    read(&acc, "NORMAL", Dimensions::Vec3)?
                        .into_iter()
                        .map(|n| Vec4::from(n).truncate())
                        .collect(),
                ),
                None => None,
            };
            let mut tangents: Option<Vec<Vec4>> = match prim.get(&gltf::Semantic::Tangents) {
                Some(acc) => Some(
                    read(&acc, "TANGENT", Dimensions::Vec4)?
                        .into_iter()
                        .map(Vec4::from)
                        .collect(),
                ),
                None => None,
            };
            for (what, len) in [
                ("NORMAL", normals.as_ref().map(Vec::len)),
                ("TANGENT", tangents.as_ref().map(Vec::len)),
            ] {
                if let Some(len) = len.filter(|&l| l != positions.len()) {
                    return Err(self.err(format!(
                        "{label}: {what} has {len} elements but POSITION has {}",
                        positions.len()
                    )));
                }
            }
            self.morph(
                &prim,
                &pose.weights,
                &label,
                &mut positions,
                normals.as_mut(),
                tangents.as_mut(),
            )?;
            let skinned = match &pose.joints {
                Some(joints) => {
                    let m = self.skin_matrices(&prim, joints, positions.len(), world, &label)?;
                    if m.is_none() {
                        unskinned.push(format!(
                            "{label}: its node has a skin but the primitive has no JOINTS_0 / WEIGHTS_0; it is placed by the node's transform"
                        ));
                    }
                    m
                }
                None => None,
            };
            let placed: Vec<Placement> = match skinned {
                Some(m) => m.into_iter().map(Placement::new).collect(),
                None => vec![rigid],
            };
            let at = |i: usize| &placed[if placed.len() == 1 { 0 } else { i }];
            for (i, p) in positions.iter_mut().enumerate() {
                *p = at(i).point.transform_point3(*p);
            }
            if let Some(n) = normals.as_mut() {
                for (i, n) in n.iter_mut().enumerate() {
                    *n = (at(i).normal * *n).normalize_or_zero();
                }
            }
            if let Some(t) = tangents.as_mut() {
                for (i, t) in t.iter_mut().enumerate() {
                    let v = (at(i).linear * t.truncate()).normalize_or_zero();
                    // A mirroring transform flips the bitangent's handedness.
                    let w = if t.w < 0.0 { -1.0 } else { 1.0 };
                    *t = v.extend(if at(i).det < 0.0 { -w } else { w });
                }
            }
            if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
                return Err(self.err(format!(
                    "{label}: vertex {i} is not finite after the node transform (accessor {})",
                    pos_acc.index()
                )));
            }
            // The two TEXCOORD sets the material's textures use (uv_sets).
            let uv_names = uv_sets.map(|n| format!("TEXCOORD_{n}"));
            let mut uv_slots = [None, None];
            for (slot, set) in uv_sets.into_iter().enumerate() {
                let Some(acc) = prim.get(&gltf::Semantic::TexCoords(set)) else {
                    continue;
                };
                let uv: Vec<Vec2> = read(&acc, &uv_names[slot], Dimensions::Vec2)?
                    .into_iter()
                    .map(|t| Vec2::new(t[0], t[1]))
                    .collect();
                if let Some(bad) = uv.iter().position(|uv| !uv.is_finite()) {
                    return Err(
                        self.err(format!("{label}: {} {bad} is not finite", uv_names[slot]))
                    );
                }
                uv_slots[slot] = Some(uv);
            }
            let [uvs, uvs1] = uv_slots;
            // COLOR_0 multiplies the base colour (vec3: alpha 1).
            let colors: Option<Vec<Vec4>> = match prim.get(&gltf::Semantic::Colors(0)) {
                Some(acc) => {
                    let dims = acc.dimensions();
                    if !matches!(dims, Dimensions::Vec3 | Dimensions::Vec4) {
                        return Err(self.err(format!(
                            "accessor {} (COLOR_0 of {label}) is {dims:?}, expected Vec3 or Vec4",
                            acc.index()
                        )));
                    }
                    let what = format!("COLOR_0 of {label}");
                    Some(
                        self.read_floats(&acc, &what)?
                            .into_iter()
                            .map(|c| {
                                let a = if dims == Dimensions::Vec3 { 1.0 } else { c[3] };
                                Vec4::new(c[0], c[1], c[2], a)
                            })
                            .collect(),
                    )
                }
                None => None,
            };
            if let Some(bad) = colors.iter().flatten().position(|c| !c.is_finite()) {
                return Err(self.err(format!("{label}: COLOR_0 {bad} is not finite")));
            }
            for (what, len) in [
                (uv_names[0].as_str(), uvs.as_ref().map(Vec::len)),
                ("COLOR_0", colors.as_ref().map(Vec::len)),
                (uv_names[1].as_str(), uvs1.as_ref().map(Vec::len)),
            ] {
                if let Some(len) = len {
                    if len != positions.len() {
                        return Err(self.err(format!(
                            "{label}: {what} has {len} elements but POSITION has {}",
                            positions.len()
                        )));
                    }
                }
            }
            let indices: Vec<u32> = match prim.indices() {
                Some(ix) => self.read_indices(&ix, &format!("indices of {label}"))?,
                None => (0..positions.len() as u32).collect(),
            };
            if let Some(bad) = indices.iter().find(|&&i| i as usize >= positions.len()) {
                return Err(self.err(format!(
                    "{label}: index {bad} is out of range for {} vertices (accessor {})",
                    positions.len(),
                    prim.indices().map(|a| a.index()).unwrap_or(0)
                )));
            }
            let tris = assemble(mode, &indices);
            let first_new = self.scene.triangles.len();
            // Triangles whose vertex normals point against their winding
            // (glTF: counter-clockwise is the front).
            let mut against = 0usize;
            for [a, b, c] in tris {
                let flip = at(a as usize).det < 0.0;
                let (b, c) = if flip { (c, b) } else { (b, c) };
                let p = [
                    positions[a as usize],
                    positions[b as usize],
                    positions[c as usize],
                ];
                let mut tri = Triangle::flat(p, material);
                if tri.area() <= 0.0 {
                    continue; // degenerate: can never be hit
                }
                if let Some(n) = &normals {
                    let sn = [n[a as usize], n[b as usize], n[c as usize]];
                    if sn.iter().all(|v| v.length_squared() > 0.0) {
                        let face = (p[1] - p[0]).cross(p[2] - p[0]);
                        if (sn[0] + sn[1] + sn[2]).dot(face) < 0.0 {
                            against += 1;
                        }
                        tri.n = sn;
                    }
                }
                if let Some(uv) = &uvs {
                    tri.uv = [uv[a as usize], uv[b as usize], uv[c as usize]];
                }
                if let Some(t) = &tangents {
                    tri.tangent = [t[a as usize], t[b as usize], t[c as usize]];
                }
                if let Some(uv) = &uvs1 {
                    tri.uv1 = [uv[a as usize], uv[b as usize], uv[c as usize]];
                }
                if let Some(col) = &colors {
                    tri.color = [col[a as usize], col[b as usize], col[c as usize]];
                }
                self.scene.triangles.push(tri);
            }
            let made = self.scene.triangles.len() - first_new;
            if made > 0 && 2 * against > made {
                self.warnings.push(format!(
                    "{label}: the normals of {against} of its {made} triangles point against their winding (glTF faces are counter-clockwise); where the two disagree, shading falls back to the flat face normal"
                ));
            }
            // A tangent frame is needed by normal maps (the base's or the
            // coat's) and by anisotropy's direction.
            let mat = &self.scene.materials[material as usize];
            let needs_tangents = mat.normal_texture.is_some()
                || mat.clearcoat.normal_texture.is_some()
                || mat.anisotropy.strength > 0.0;
            if needs_tangents && tangents.is_none() {
                if uvs.is_some() {
                    // The glTF spec: generate MikkTSpace tangents.
                    let mut geometry = MikkGeometry(&mut self.scene.triangles[first_new..]);
                    if !mikktspace::generate_tangents(&mut geometry) {
                        self.warnings.push(format!(
                            "{label}: MikkTSpace could not generate tangents; its normal maps and anisotropy direction are ignored"
                        ));
                    }
                } else {
                    self.warnings.push(format!(
                        "{label}: without {} there is no tangent frame: its normal maps are ignored and anisotropy follows an arbitrary direction",
                        uv_names[0]
                    ));
                }
            }
        }
        self.warnings.extend(unskinned);
        Ok(())
    }
}

/// A primitive's triangles as MikkTSpace sees them (one face per triangle).
struct MikkGeometry<'a>(&'a mut [Triangle]);

impl mikktspace::Geometry for MikkGeometry<'_> {
    fn num_faces(&self) -> usize {
        self.0.len()
    }
    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }
    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.0[face].p[vert].to_array()
    }
    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.0[face].n[vert].to_array()
    }
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        // glTF's v runs down the image while its normal maps' +Y points up
        // it: MikkTSpace gets v flipped, so that the bitangent (w) follows
        // the spec's B = cross(N, T) w for an unmirrored layout.
        let uv = self.0[face].uv[vert];
        [uv.x, 1.0 - uv.y]
    }
    fn set_tangent_encoded(&mut self, tangent: [f32; 4], face: usize, vert: usize) {
        self.0[face].tangent[vert] = Vec4::from(tangent);
    }
}

/// Triangle index triples for a primitive mode.
pub fn assemble(mode: Mode, indices: &[u32]) -> Vec<[u32; 3]> {
    let n = indices.len();
    match mode {
        Mode::Triangles => indices
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect(),
        Mode::TriangleStrip if n >= 3 => (0..n - 2)
            .map(|i| {
                if i % 2 == 0 {
                    [indices[i], indices[i + 1], indices[i + 2]]
                } else {
                    [indices[i + 1], indices[i], indices[i + 2]]
                }
            })
            .collect(),
        Mode::TriangleFan if n >= 3 => (1..n - 1)
            .map(|i| [indices[0], indices[i], indices[i + 1]])
            .collect(),
        _ => Vec::new(),
    }
}
