//! glTF 2.0 loading (`.gltf` with external or data-URI buffers, `.glb`): meshes
//! through the node hierarchy, materials, the first camera, KHR_lights_punctual.
//!
//! Every accessor is bounds-checked against its buffer view and buffer before a
//! byte is read, so a malformed file is an error naming the accessor, never a
//! panic. Lights are converted from photometric to radiometric units by
//! dividing by 683 lm/W (candela -> W/sr, lux -> W/m^2), as Blender's importer does.

use super::{Camera, Light, LightKind, Material, Scene, Triangle};
use crate::error::{Error, Result};
use glam::{Mat3, Mat4, Vec3, Vec4};
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::Mode;
use std::path::Path;

/// Luminous efficacy used to turn glTF's photometric light units into watts.
pub const LUMENS_PER_WATT: f32 = 683.0;

struct Loader<'a> {
    path: &'a Path,
    buffers: Vec<gltf::buffer::Data>,
    scene: Scene,
    default_material: Option<u32>,
    warnings: Vec<String>,
}

pub fn load(path: &Path) -> Result<Scene> {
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
    let gltf = gltf::Gltf::open(path).map_err(|e| err(format!("cannot parse: {e}")))?;
    let base = path.parent().unwrap_or(Path::new("."));
    let document = gltf.document;
    let buffers = gltf::import_buffers(&document, Some(base), gltf.blob)
        .map_err(|e| err(format!("cannot load buffers: {e}")))?;
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut loader = Loader {
        path,
        buffers,
        scene: Scene {
            name,
            ..Scene::default()
        },
        default_material: None,
        warnings: Vec::new(),
    };
    for m in document.materials() {
        let mat = convert_material(&m);
        loader.scene.materials.push(mat);
    }
    let gscene = document
        .default_scene()
        .or_else(|| document.scenes().next())
        .ok_or_else(|| err("the file has no scene".into()))?;
    for node in gscene.nodes() {
        loader.visit(&node, Mat4::IDENTITY, 0)?;
    }
    loader.scene.warnings = std::mem::take(&mut loader.warnings);
    if loader.scene.triangles.is_empty() {
        return Err(err("the scene has no triangles to render".into()));
    }
    loader.scene.validate()?;
    Ok(loader.scene)
}

fn convert_material(m: &gltf::Material<'_>) -> Material {
    let pbr = m.pbr_metallic_roughness();
    let strength = m.emissive_strength().unwrap_or(1.0);
    Material {
        name: m
            .name()
            .map(String::from)
            .unwrap_or_else(|| format!("material {}", m.index().unwrap_or(0))),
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
    }
}

impl Loader<'_> {
    fn err(&self, detail: String) -> Error {
        Error::Gltf {
            path: self.path.to_path_buf(),
            detail,
        }
    }

    fn visit(&mut self, node: &gltf::Node<'_>, parent: Mat4, depth: usize) -> Result<()> {
        let node_name = match node.name() {
            Some(n) => format!("node {} '{n}'", node.index()),
            None => format!("node {}", node.index()),
        };
        if depth > 256 {
            return Err(self.err(format!("{node_name}: node hierarchy deeper than 256")));
        }
        let local = Mat4::from_cols_array_2d(&node.transform().matrix());
        if !local.is_finite() {
            return Err(self.err(format!("{node_name} has a non-finite transform")));
        }
        let world = parent * local;
        if let Some(mesh) = node.mesh() {
            self.add_mesh(&mesh, world, &node_name)?;
        }
        if let Some(cam) = node.camera() {
            if self.scene.camera.is_none() {
                match cam.projection() {
                    gltf::camera::Projection::Perspective(p) => {
                        let eye = world.transform_point3(Vec3::ZERO);
                        let towards = world.transform_vector3(-Vec3::Z).normalize_or_zero();
                        let up = world.transform_vector3(Vec3::Y).normalize_or_zero();
                        let camera = Camera {
                            eye,
                            target: eye + towards,
                            up,
                            yfov: p.yfov(),
                            aspect: p.aspect_ratio(),
                        };
                        camera
                            .validate()
                            .map_err(|e| self.err(format!("{node_name}: {e}")))?;
                        self.scene.camera = Some(camera);
                    }
                    gltf::camera::Projection::Orthographic(_) => self.warnings.push(format!(
                        "{node_name}: orthographic cameras are not supported; using a default camera"
                    )),
                }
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
            self.visit(&child, world, depth + 1)?;
        }
        Ok(())
    }

    /// Checks that `accessor` lies within its view and buffer and has the
    /// expected component type, before any read.
    fn check_accessor(
        &self,
        accessor: &gltf::Accessor<'_>,
        what: &str,
        types: &[DataType],
        dims: Dimensions,
    ) -> Result<()> {
        let name = match accessor.name() {
            Some(n) => format!("accessor {} '{n}' ({what})", accessor.index()),
            None => format!("accessor {} ({what})", accessor.index()),
        };
        if accessor.dimensions() != dims || !types.contains(&accessor.data_type()) {
            return Err(self.err(format!(
                "{name} is {:?} of {:?}, expected {dims:?} of one of {types:?}",
                accessor.dimensions(),
                accessor.data_type()
            )));
        }
        if accessor.sparse().is_some() {
            return Err(self.err(format!("{name}: sparse accessors are not supported")));
        }
        let Some(view) = accessor.view() else {
            return Err(self.err(format!("{name} has no buffer view")));
        };
        let buffer = view.buffer().index();
        let data_len = self.buffers.get(buffer).map(|b| b.len()).unwrap_or(0);
        let view_end = view.offset() as u64 + view.length() as u64;
        if view_end > data_len as u64 {
            return Err(self.err(format!(
                "{name}: buffer view {} covers bytes {}..{view_end} of buffer {buffer}, which has {data_len} bytes",
                view.index(),
                view.offset()
            )));
        }
        let elem = accessor.size() as u64;
        let stride = view.stride().map(|s| s as u64).unwrap_or(elem);
        let count = accessor.count() as u64;
        if count > 0 {
            let end = accessor.offset() as u64 + stride * (count - 1) + elem;
            if end > view.length() as u64 {
                return Err(self.err(format!(
                    "{name}: {count} elements of {elem} bytes (stride {stride}) from offset {} need {end} bytes, but buffer view {} has {}",
                    accessor.offset(),
                    view.index(),
                    view.length()
                )));
            }
        }
        Ok(())
    }

    fn material_index(&mut self, m: &gltf::Material<'_>) -> u32 {
        if let Some(i) = m.index() {
            return i as u32;
        }
        // The glTF default material (metallic 1, roughness 1, white).
        *self.default_material.get_or_insert_with(|| {
            let mut mat = convert_material(m);
            mat.name = "glTF default".into();
            self.scene.materials.push(mat);
            (self.scene.materials.len() - 1) as u32
        })
    }

    fn add_mesh(&mut self, mesh: &gltf::Mesh<'_>, world: Mat4, node_name: &str) -> Result<()> {
        let mesh_name = mesh.name().unwrap_or("unnamed");
        let normal_matrix = Mat3::from_mat4(world).inverse().transpose();
        let det = Mat3::from_mat4(world).determinant();
        if det.abs() < 1e-20 || !normal_matrix.is_finite() {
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
            let Some(pos_acc) = prim.get(&gltf::Semantic::Positions) else {
                return Err(self.err(format!("{label} has no POSITION attribute")));
            };
            self.check_accessor(
                &pos_acc,
                &format!("POSITION of {label}"),
                &[DataType::F32],
                Dimensions::Vec3,
            )?;
            let normal_acc = prim.get(&gltf::Semantic::Normals);
            if let Some(n) = &normal_acc {
                self.check_accessor(
                    n,
                    &format!("NORMAL of {label}"),
                    &[DataType::F32],
                    Dimensions::Vec3,
                )?;
            }
            if let Some(ix) = prim.indices() {
                self.check_accessor(
                    &ix,
                    &format!("indices of {label}"),
                    &[DataType::U8, DataType::U16, DataType::U32],
                    Dimensions::Scalar,
                )?;
            }
            let buffers = &self.buffers;
            let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
            let positions: Vec<Vec3> = reader
                .read_positions()
                .ok_or_else(|| self.err(format!("{label}: POSITION could not be read")))?
                .map(|p| world.transform_point3(Vec3::from(p)))
                .collect();
            if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
                return Err(self.err(format!(
                    "{label}: vertex {i} is not finite after the node transform (accessor {})",
                    pos_acc.index()
                )));
            }
            let normals: Option<Vec<Vec3>> = match (&normal_acc, reader.read_normals()) {
                (Some(_), Some(it)) => Some(
                    it.map(|n| (normal_matrix * Vec3::from(n)).normalize_or_zero())
                        .collect(),
                ),
                _ => None,
            };
            if let Some(n) = &normals {
                if n.len() != positions.len() {
                    return Err(self.err(format!(
                        "{label}: NORMAL has {} elements but POSITION has {}",
                        n.len(),
                        positions.len()
                    )));
                }
            }
            let indices: Vec<u32> = match reader.read_indices() {
                Some(ix) => ix.into_u32().collect(),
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
            let material = self.material_index(&prim.material());
            let flip = det < 0.0;
            for [a, b, c] in tris {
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
                        tri.n = sn;
                    }
                }
                self.scene.triangles.push(tri);
            }
        }
        Ok(())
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
