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
//!
//! This file reads the file and walks the node tree (cameras and lights
//! here); the parts: json.rs (the JSON pre-pass: variants, references,
//! extensions), buffers.rs (buffers and accessors), compression.rs and
//! draco.rs (EXT_meshopt_compression, KHR_draco_mesh_compression),
//! images.rs (images and KTX2), materials.rs, mesh.rs (primitives into
//! triangles, tangents, instancing), skin.rs (skins and morph targets),
//! anim.rs (animation).

use super::{
    Camera, Image, Instance, Instancing, Light, LightKind, Material, Placement, Scene, TextureRef,
    Triangle, Wrap,
};
use crate::error::{Error, Result};
use glam::{Mat4, Vec2, Vec3, Vec4};
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::Mode;
use std::path::{Path, PathBuf};

mod anim;
mod buffers;
mod compression;
mod draco;
mod images;
mod json;
mod materials;
mod mesh;
mod pointer;
mod skin;

pub use buffers::assemble;
use buffers::*;
use compression::*;
use materials::*;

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
    anim: Option<anim::AnimatedPose>,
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
    let File {
        document,
        buffers,
        mut warnings,
    } = read_file(path, opts)?;
    let camera = pick_camera(&document, opts.camera.as_deref()).map_err(&err)?;
    let anim = animated_pose(&document, &buffers, opts, &mut warnings).map_err(&err)?;
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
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
    let base = path.parent().unwrap_or(Path::new("."));
    let undecoded = loader.load_images(base)?;
    loader.load_materials(&undecoded);
    loader.load_scene()?;
    if let (Some(i), None) = (loader.camera, &loader.scene.camera) {
        return Err(err(format!(
            "camera {i} is not used by any node of the scene"
        )));
    }
    loader.scene.warnings = std::mem::take(&mut loader.warnings);
    loader.scene.validate()?;
    Ok(loader.scene)
}

/// A glTF file read and decoded, before any scene is made of it.
struct File {
    /// Draco primitives rewritten as plain accessors.
    document: gltf::Document,
    /// Every buffer's bytes, EXT_meshopt_compression views decoded.
    buffers: Vec<gltf::buffer::Data>,
    /// The JSON pre-pass's and the decoders' warnings.
    warnings: Vec<String>,
}

/// Reads the file: the JSON pre-pass (variants, what vkwave does not
/// support), the crate's validation, the buffers, meshopt and Draco.
fn read_file(path: &Path, opts: &super::LoadOptions) -> Result<File> {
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
    let prepared =
        json::prepare(&bytes, opts.variant.as_deref(), opts.time.is_some()).map_err(&err)?;
    let root = parse_root(&prepared.json).map_err(&err)?;
    let mut document = gltf::Document::from_json_without_validation(root);
    let base = path.parent().unwrap_or(Path::new("."));
    check_uris(&document, base).map_err(&err)?;
    let mut warnings = prepared.warnings;
    let mut buffers = load_buffers(&document, base, prepared.blob, &mut warnings).map_err(&err)?;
    decode_meshopt(&document, &mut buffers).map_err(&err)?;
    // KHR_animation_pointer values at the time asked for are written into
    // the JSON, and the document made again from it.
    let mut json = prepared.json;
    if let (Some(t), false) = (opts.time, prepared.pointers.is_empty()) {
        if let Some(a) = anim::pick(&document, opts.animation.as_deref()).map_err(&err)? {
            if let Some(patched) =
                pointer::apply(&json, &document, &buffers, &prepared.pointers, a, t)
                    .map_err(&err)?
            {
                document = gltf::Document::from_json_without_validation(
                    parse_root(&patched)
                        .map_err(|e| err(format!("after KHR_animation_pointer: {e}")))?,
                );
                json = patched;
            }
        }
    }
    // Draco primitives are rewritten as plain accessors, and the document
    // made again from that JSON.
    let document = if draco::used(&document) {
        let json = draco::decode(&json, &mut buffers, &mut warnings).map_err(&err)?;
        let root: gltf::json::Root = gltf::json::deserialize::from_slice(&json)
            .map_err(|e| err(format!("cannot parse the decoded Draco primitives: {e}")))?;
        gltf::Document::from_json_without_validation(root)
    } else {
        document
    };
    Ok(File {
        document,
        buffers,
        warnings,
    })
}

/// Parses the JSON and runs the crate's validation, less the rules stricter
/// than the specification: an accessor without a buffer view is valid
/// (zeros, or a sparse accessor's substitutions over zeros), and so is a
/// primitive without POSITION (skipped, as viewers do).
fn parse_root(json: &[u8]) -> std::result::Result<gltf::json::Root, String> {
    use gltf::json::validation::{Error as Invalid, Validate};
    let root: gltf::json::Root =
        gltf::json::deserialize::from_slice(json).map_err(|e| format!("cannot parse: {e}"))?;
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
        return Err(format!("invalid glTF: {}", list.join("; ")));
    }
    Ok(root)
}

/// The external files a glTF document's buffers and images name (not
/// data URIs), relative to `base`: (what names it, its uri, the file).
fn external_uris(document: &gltf::Document, base: &Path) -> Vec<(String, String, PathBuf)> {
    let json = document.as_json();
    json.buffers
        .iter()
        .enumerate()
        .map(|(i, b)| (format!("buffers[{i}]"), b.uri.as_deref()))
        .chain(
            json.images
                .iter()
                .enumerate()
                .map(|(i, im)| (format!("images[{i}]"), im.uri.as_deref())),
        )
        .filter_map(|(what, uri)| {
            let uri = uri.filter(|u| !u.starts_with("data:"))?;
            Some((what, uri.to_string(), base.join(json::percent_decode(uri))))
        })
        .collect()
}

/// What a viewer can pick in the glTF file at `path`: its cameras and its
/// material variants (what LoadOptions::camera and ::variant name).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Choices {
    /// Each camera's index in the file's cameras and its name, if any.
    pub cameras: Vec<(usize, Option<String>)>,
    /// The KHR_materials_variants variants' names, in order.
    pub variants: Vec<String>,
}

/// Reads [`Choices`] from the file at `path` (its JSON only).
pub fn choices(path: &Path) -> Result<Choices> {
    let bytes = std::fs::read(path).map_err(|e| Error::Io {
        path: path.to_path_buf(),
        source: e,
    })?;
    json::choices(&bytes).map_err(|detail| Error::Gltf {
        path: path.to_path_buf(),
        detail,
    })
}

/// The files loading the glTF file at `path` reads: the file itself, then
/// every external buffer and image it names (each once).
pub fn files(path: &Path) -> Result<Vec<PathBuf>> {
    let err = |detail: String| Error::Gltf {
        path: path.to_path_buf(),
        detail,
    };
    let bytes = std::fs::read(path).map_err(|e| Error::Io {
        path: path.to_path_buf(),
        source: e,
    })?;
    let prepared = json::prepare(&bytes, None, false).map_err(&err)?;
    let root = parse_root(&prepared.json).map_err(&err)?;
    let document = gltf::Document::from_json_without_validation(root);
    let base = path.parent().unwrap_or(Path::new("."));
    check_uris(&document, base).map_err(&err)?;
    let mut out = vec![path.to_path_buf()];
    for (_, _, file) in external_uris(&document, base) {
        if !out.contains(&file) {
            out.push(file);
        }
    }
    Ok(out)
}

/// Names a missing external buffer or image file (the crate's error names
/// none).
fn check_uris(document: &gltf::Document, base: &Path) -> std::result::Result<(), String> {
    for (what, uri, file) in external_uris(document, base) {
        if !file.is_file() {
            return Err(format!(
                "{what}: uri '{uri}' names {}, which does not exist",
                file.display()
            ));
        }
    }
    Ok(())
}

/// The camera --camera names (its index or name), as an index into the
/// file's cameras; `None` when none is named.
fn pick_camera(
    document: &gltf::Document,
    want: Option<&str>,
) -> std::result::Result<Option<usize>, String> {
    let Some(want) = want else {
        return Ok(None);
    };
    let found = document
        .cameras()
        .find(|c| want.parse::<usize>().ok() == Some(c.index()) || c.name() == Some(want));
    match found {
        Some(c) => Ok(Some(c.index())),
        None => {
            let list: Vec<String> = document
                .cameras()
                .map(|c| format!("{} '{}'", c.index(), c.name().unwrap_or("")))
                .collect();
            Err(format!(
                "no camera '{want}' (the file has: {})",
                if list.is_empty() {
                    "none".into()
                } else {
                    list.join(", ")
                }
            ))
        }
    }
}

/// The nodes' pose at the animation time asked for (`opts.time`, the
/// animation `opts.animation` or the first); `None` for the static pose.
fn animated_pose(
    document: &gltf::Document,
    buffers: &[gltf::buffer::Data],
    opts: &super::LoadOptions,
    warnings: &mut Vec<String>,
) -> std::result::Result<Option<anim::AnimatedPose>, String> {
    match opts.time {
        None if opts.animation.is_some() => {
            Err("--animation plays at a time: give --frame or --frames too".into())
        }
        None => Ok(None),
        Some(t) if !t.is_finite() => Err(format!("animation time {t} is not finite")),
        Some(t) => match anim::pick(document, opts.animation.as_deref())? {
            Some(i) => Ok(Some(anim::evaluate(document, buffers, i, t)?)),
            None => {
                warnings
                    .push("the file has no animations: every frame shows its static pose".into());
                Ok(None)
            }
        },
    }
}

impl<'a> Loader<'a> {
    fn err(&self, detail: String) -> Error {
        Error::Gltf {
            path: self.path.to_path_buf(),
            detail,
        }
    }

    /// Decodes every image. An image whose bytes do not decode (an unknown
    /// or damaged format, a DDS or KTX2 variant vkwave cannot read) is
    /// returned, for its textures to be dropped with a warning (the
    /// factors remain, as viewers do); a file that is wrong is refused.
    fn load_images(&mut self, base: &Path) -> Result<Vec<u32>> {
        let mut undecoded = Vec::new();
        for img in self.document.images() {
            match self.decode_image(&img, base) {
                Ok(image) => self.scene.images.push(image),
                Err(images::ImageError::Undecodable(e)) => {
                    self.warnings.push(format!(
                        "{}; the textures using it are ignored",
                        e.trim_end_matches('.')
                    ));
                    undecoded.push(img.index() as u32);
                    self.scene.images.push(Image {
                        name: "undecoded".into(),
                        width: 1,
                        height: 1,
                        rgba8: vec![255; 4],
                    });
                }
                Err(images::ImageError::Broken(e)) => return Err(self.err(e)),
            }
        }
        Ok(undecoded)
    }

    /// Converts every material, without the textures of `undecoded` images.
    fn load_materials(&mut self, undecoded: &[u32]) {
        for m in self.document.materials() {
            let mut mat = convert_material(&m, self.document, &mut self.warnings);
            if let Some(sg) = m.pbr_specular_glossiness() {
                apply_spec_gloss(&mut mat, &sg, &mut self.scene.images);
            }
            for t in mat.texture_slots_mut() {
                if t.is_some_and(|t| undecoded.contains(&t.image)) {
                    *t = None;
                }
            }
            assign_uv_slots(&mut mat, &mut self.warnings);
            self.scene.materials.push(mat);
        }
    }

    /// Adds the scene's node trees. A file with scenes but no `scene`
    /// renders scene 0; a file without scenes, or whose scene has no
    /// geometry, is valid and renders the background (Scene::is_empty; the
    /// CLI's --strict refuses it).
    fn load_scene(&mut self) -> Result<()> {
        let document = self.document;
        let Some(gscene) = document
            .default_scene()
            .or_else(|| document.scenes().next())
        else {
            self.warnings
                .push("the file has no scene: only the background is rendered".into());
            return Ok(());
        };
        // Mesh uses over the scene's node tree (a node may sit in it once
        // only: glTF forbids cycles and shared children).
        let mut stack: Vec<gltf::Node<'_>> = gscene.nodes().collect();
        let mut seen = vec![false; document.nodes().len()];
        while let Some(n) = stack.pop() {
            if std::mem::replace(&mut seen[n.index()], true) {
                continue;
            }
            if let Some(m) = n.mesh() {
                self.uses[m.index()] += 1;
            }
            stack.extend(n.children());
        }
        for node in gscene.nodes() {
            self.visit(&node, Mat4::IDENTITY, 0, true)?;
        }
        self.finish_instancing();
        if self.scene.triangles.is_empty() {
            self.warnings
                .push("the scene has no triangles: only the background is rendered".into());
        }
        Ok(())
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
            self.place_mesh(node, &mesh, world, &node_name)?;
        }
        if let Some(cam) = node.camera() {
            self.add_camera(&cam, world, &node_name)?;
        }
        if let Some(light) = node.light() {
            self.add_light(&light, world, &node_name)?;
        }
        for child in node.children() {
            self.visit(&child, world, depth + 1, visible)?;
        }
        Ok(())
    }

    /// Places `mesh` on `node`: once, at each EXT_mesh_gpu_instancing
    /// placement, or as instances of one shared copy (a two-level BVH).
    fn place_mesh(
        &mut self,
        node: &gltf::Node<'_>,
        mesh: &gltf::Mesh<'_>,
        world: Mat4,
        node_name: &str,
    ) -> Result<()> {
        let pose = self.pose(node, mesh, node_name)?;
        let rigid = pose.joints.is_none();
        let placements: Vec<Mat4> = match node.extension_value("EXT_mesh_gpu_instancing") {
            Some(inst) if rigid => self
                .instances(inst, node_name)?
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
            && !self.emits(mesh);
        if share {
            let id = self.shared_mesh(mesh, &pose, node_name)?;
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
            self.add_mesh(mesh, world, node_name, &pose)?;
        } else {
            for (i, m) in placements.iter().enumerate() {
                let name = format!("{node_name} instance {i}");
                self.add_mesh(mesh, *m, &name, &pose)?;
            }
        }
        Ok(())
    }

    /// Takes the node's camera when it is the one asked for (or the first).
    fn add_camera(&mut self, cam: &gltf::Camera<'_>, world: Mat4, node_name: &str) -> Result<()> {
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
        Ok(())
    }

    /// Adds the node's KHR_lights_punctual light, in watts.
    fn add_light(
        &mut self,
        light: &gltf::khr_lights_punctual::Light<'_>,
        world: Mat4,
        node_name: &str,
    ) -> Result<()> {
        let position = world.transform_point3(Vec3::ZERO);
        let direction = world.transform_vector3(-Vec3::Z).normalize_or_zero();
        let color = Vec3::from(light.color());
        let intensity = color * light.intensity() / LUMENS_PER_WATT;
        // A dark light adds nothing but shadow rays (and stands in for one
        // of an unknown type: json.rs, neutralise_unknown_lights).
        if intensity == Vec3::ZERO {
            return Ok(());
        }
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
        Ok(())
    }
}
