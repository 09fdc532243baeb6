//! The host-side scene model (glam): camera, triangles, analytic spheres,
//! materials and lights, with the checks that keep bad input off the GPU.

pub mod builtin;
pub mod camera;
pub mod env;
pub mod export;
pub mod forest;
pub mod gltf;
pub mod grid;
mod material;
pub mod toml_scene;
mod validate;

pub use material::*;

pub use camera::{Camera, CameraFrame};

use crate::error::{Error, Result};
use glam::{Vec3, Vec4};
use std::path::Path;

/// A scene path's extension, lower case.
fn extension(path: &Path) -> Option<String> {
    path.extension()
        .and_then(|e| e.to_str())
        .map(str::to_lowercase)
}

/// What a loader is asked for besides the file.
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// A glTF camera by index into the file's cameras, or by name (the
    /// first one a node uses, otherwise).
    pub camera: Option<String>,
    /// A KHR_materials_variants variant by name or index (the default
    /// materials otherwise).
    pub variant: Option<String>,
    /// A glTF animation by index or name (default: the first); played at
    /// `time`.
    pub animation: Option<String>,
    /// Seconds into the animation (None: the file's static pose).
    pub time: Option<f32>,
}

impl Scene {
    /// Whether the scene has no geometry at all (only its background shows).
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
            && self.spheres.is_empty()
            && self.shapes.is_empty()
            && self.planes.is_empty()
    }

    /// Whether anything in the scene emits light: a punctual light, an
    /// emissive material in use, or a background that is not black.
    pub fn has_light(&self) -> bool {
        let used_emissive = |m: u32| {
            self.materials
                .get(m as usize)
                .is_some_and(|m| m.is_emissive())
        };
        !self.lights.is_empty()
            || self.background.max_element() > 0.0
            || self.triangles.iter().any(|t| used_emissive(t.material))
            || self.spheres.iter().any(|s| used_emissive(s.material))
            || self.shapes.iter().any(|s| used_emissive(s.material))
            || self.planes.iter().any(|p| used_emissive(p.material))
    }
}

/// One triangle in world space with per-vertex shading normals, texture
/// coordinates and tangents (xyz, w = bitangent sign; all zero when none).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle {
    pub p: [Vec3; 3],
    pub n: [Vec3; 3],
    pub material: u32,
    pub uv: [glam::Vec2; 3],
    /// TEXCOORD_1 (zero when the mesh has none).
    pub uv1: [glam::Vec2; 3],
    pub tangent: [Vec4; 3],
    /// Vertex colours (glTF COLOR_0, linear rgba), multiplying the base
    /// colour; white when the mesh has none.
    pub color: [Vec4; 3],
}

impl Triangle {
    /// A triangle whose shading normals are its geometric normal (flat shading).
    pub fn flat(p: [Vec3; 3], material: u32) -> Triangle {
        let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero();
        Triangle {
            p,
            n: [n; 3],
            material,
            uv: [glam::Vec2::ZERO; 3],
            uv1: [glam::Vec2::ZERO; 3],
            tangent: [Vec4::ZERO; 3],
            color: [Vec4::ONE; 3],
        }
    }

    pub fn area(&self) -> f32 {
        0.5 * (self.p[1] - self.p[0])
            .cross(self.p[2] - self.p[0])
            .length()
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    pub center: Vec3,
    pub radius: f32,
    pub material: u32,
}

/// Canonical analytic shapes in object space (see shaders/common/shapes.glsl).
#[derive(Clone, Debug, PartialEq)]
pub enum ShapeKind {
    /// Unit sphere: an ellipsoid under a non-uniform scale.
    Ellipsoid,
    /// [-1, 1]^3.
    Box,
    /// Radius 1 about +y, y in [-1, 1], capped.
    Cylinder,
    /// Apex (0, 1, 0), base radius 1 at y = -1, capped.
    Cone,
    /// Unit disk in y = 0 with a hole of radius `inner`.
    Disk { inner: f32 },
    /// Polygon in y = 0: outer ring and holes, (x, z) per vertex; even-odd rule.
    Polygon {
        rings: Vec<Vec<glam::Vec2>>,
        convex: bool,
    },
}

/// An analytic primitive: a canonical shape under an affine transform.
#[derive(Clone, Debug, PartialEq)]
pub struct Shape {
    pub name: String,
    pub kind: ShapeKind,
    pub object_to_world: glam::Mat4,
    pub material: u32,
}

/// An infinite plane dot(normal, p) = offset (not in the BVH).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    pub normal: Vec3,
    pub offset: f32,
    pub material: u32,
}

/// The camera's thin lens (radius 0: pinhole).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lens {
    pub radius: f32,
    pub focus_distance: f32,
}

impl Default for Lens {
    fn default() -> Self {
        Lens {
            radius: 0.0,
            focus_distance: 1.0,
        }
    }
}

/// A homogeneous participating medium that fills the whole scene (fog,
/// haze, smoke in a room): rays attenuate and scatter along their whole
/// length, whatever surfaces they pass. The path tracer samples distances
/// in it and scatters by the Henyey-Greenstein phase function
/// (docs/media.md). With a density grid the medium is heterogeneous: the
/// extinction at a point is sigma_t times the grid's value there, the
/// grid stretched over `bounds`.
#[derive(Clone, Debug, PartialEq)]
pub struct Fog {
    /// Extinction coefficient per scene unit, per channel (absorption plus
    /// scattering); 1 / sigma_t is the mean free path.
    pub sigma_t: Vec3,
    /// Single-scattering albedo sigma_s / sigma_t, per channel, in [0, 1]:
    /// 1 scatters all it extinguishes, 0 only absorbs.
    pub albedo: Vec3,
    /// Henyey-Greenstein asymmetry, in (-1, 1): 0 isotropic, > 0 forward.
    pub g: f32,
    /// The box (min, max corners) the fog fills; None: all of space. A
    /// bounded fog lets directional lights and the environment in.
    pub bounds: Option<(Vec3, Vec3)>,
    /// A density grid over `bounds` (which it needs) that scales sigma_t
    /// point by point: smoke, clouds, a plume (medium.glsl tracks rays
    /// through it by delta and ratio tracking).
    pub density: Option<std::sync::Arc<grid::DensityGrid>>,
}

impl Fog {
    /// A homogeneous fog filling all of space.
    pub fn homogeneous(sigma_t: Vec3, albedo: Vec3, g: f32) -> Fog {
        Fog {
            sigma_t,
            albedo,
            g,
            bounds: None,
            density: None,
        }
    }

    /// The bound on the extinction in any channel anywhere: sigma_t's
    /// largest channel times the grid's largest value (1 without a grid).
    pub fn majorant(&self) -> f32 {
        self.sigma_t.max_element() * self.density.as_ref().map_or(1.0, |d| d.max())
    }

    /// What is wrong with these parameters, if anything (naming the
    /// parameter, not the fog).
    pub fn check(&self) -> std::result::Result<(), String> {
        if !self.sigma_t.is_finite() || self.sigma_t.min_element() < 0.0 {
            return Err(format!(
                "sigma_t {:?} must be finite and >= 0",
                self.sigma_t.to_array()
            ));
        }
        if self.sigma_t.max_element() <= 0.0 {
            return Err("sigma_t is 0 in every channel (no fog: leave it out)".into());
        }
        if !self.albedo.is_finite()
            || self.albedo.min_element() < 0.0
            || self.albedo.max_element() > 1.0
        {
            return Err(format!(
                "albedo {:?} must be in [0, 1]",
                self.albedo.to_array()
            ));
        }
        if !self.g.is_finite() || self.g.abs() >= 1.0 {
            return Err(format!("g {} must be in (-1, 1)", self.g));
        }
        if let Some((lo, hi)) = self.bounds {
            if !lo.is_finite() || !hi.is_finite() || lo.cmpge(hi).any() {
                return Err(format!(
                    "bounds min {:?} max {:?} must be finite, each min below its max",
                    lo.to_array(),
                    hi.to_array()
                ));
            }
        }
        if let Some(d) = &self.density {
            if self.bounds.is_none() {
                return Err("a density grid needs the box it fills (min and max)".into());
            }
            d.check().map_err(|e| format!("density grid: {e}"))?;
        }
        Ok(())
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    Point,
    /// Cone angles in radians from the axis.
    Spot {
        inner: f32,
        outer: f32,
    },
    Directional,
}

/// A punctual light in radiometric units: radiant intensity (W/sr) for point
/// and spot, irradiance (W/m^2) for directional.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    pub kind: LightKind,
    pub position: Vec3,
    /// Unit direction the light travels (spot, directional).
    pub direction: Vec3,
    pub intensity: Vec3,
    pub range: Option<f32>,
}

#[derive(Clone, Debug, Default)]
pub struct Scene {
    pub name: String,
    pub camera: Option<Camera>,
    pub triangles: Vec<Triangle>,
    pub spheres: Vec<Sphere>,
    pub shapes: Vec<Shape>,
    pub planes: Vec<Plane>,
    pub lens: Lens,
    pub materials: Vec<Material>,
    /// Images the materials' textures sample.
    pub images: Vec<Image>,
    pub lights: Vec<Light>,
    /// Radiance of rays that leave the scene.
    pub background: Vec3,
    /// A medium filling the scene (the path tracer only).
    pub fog: Option<Fog>,
    /// What the loader skipped or replaced (unsupported modes, cameras, ...).
    pub warnings: Vec<String>,
    /// Meshes stored once and placed many times (a two-level BVH); empty
    /// for a scene whose triangles are all in world space.
    pub instancing: Instancing,
}

/// Triangle meshes stored once and placed by transforms: the tail of
/// `Scene::triangles` from `meshes[0].start` on is object-space mesh
/// triangles, one contiguous range per mesh; everything before it is in
/// world space. Render builds a bottom-level BVH per mesh and a top-level
/// BVH over the instances' world boxes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Instancing {
    /// Each mesh's range of `Scene::triangles`, in order, ending at the end.
    pub meshes: Vec<std::ops::Range<usize>>,
    pub instances: Vec<Instance>,
}

/// One placement of a mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Instance {
    /// Index into `Instancing::meshes`.
    pub mesh: u32,
    pub object_to_world: glam::Mat4,
}

impl Instancing {
    pub fn is_empty(&self) -> bool {
        self.instances.is_empty() && self.meshes.is_empty()
    }
}

/// Axis-aligned bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    pub const EMPTY: Aabb = Aabb {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
    };

    pub fn is_empty(&self) -> bool {
        self.min.cmpgt(self.max).any()
    }

    pub fn grow(&mut self, p: Vec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }

    pub fn union(&self, o: &Aabb) -> Aabb {
        Aabb {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }

    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    pub fn surface_area(&self) -> f32 {
        if self.is_empty() {
            return 0.0;
        }
        let d = self.max - self.min;
        2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
    }

    pub fn contains(&self, o: &Aabb) -> bool {
        o.is_empty() || (self.min.cmple(o.min).all() && self.max.cmpge(o.max).all())
    }
}

impl Scene {
    /// Loads a built-in scene by name, or a glTF (`.gltf` / `.glb`) or TOML
    /// scene file by path.
    pub fn load(name_or_path: &str) -> Result<Scene> {
        Scene::load_with(name_or_path, &LoadOptions::default())
    }

    /// [`Scene::load`] with options (which of a glTF file's cameras).
    pub fn load_with(name_or_path: &str, opts: &LoadOptions) -> Result<Scene> {
        if let Some(scene) = builtin::by_name(name_or_path) {
            if opts.camera.is_some()
                || opts.variant.is_some()
                || opts.animation.is_some()
                || opts.time.is_some()
            {
                return Err(Error::Scene {
                    scene: name_or_path.into(),
                    detail: "--camera, --variant, --animation and --frame(s) pick a camera, a material variant and an animation time of a glTF file; built-in scenes have one camera and no variants or animations".into(),
                });
            }
            return Ok(scene);
        }
        let path = Path::new(name_or_path);
        match extension(path).as_deref() {
            Some("gltf") | Some("glb") => gltf::load_with(path, opts),
            Some("toml") if opts.animation.is_some() || opts.time.is_some() => Err(Error::Scene {
                scene: name_or_path.into(),
                detail: "--animation and --frame(s) play a glTF file's animations; a TOML scene has none".into(),
            }),
            Some("toml") => toml_scene::load(path),
            _ if !path.exists() => Err(Error::Scene {
                scene: name_or_path.into(),
                detail: format!(
                    "no such file, and not a built-in scene (built-ins: {})",
                    builtin::NAMES.join(", ")
                ),
            }),
            _ => Err(Error::Scene {
                scene: name_or_path.into(),
                detail: "unknown scene format (expected .gltf, .glb or .toml)".into(),
            }),
        }
    }

    /// The files loading `name_or_path` reads (the scene file first, then
    /// the buffers, images and included files it names): what a render
    /// farm must copy where its tasks run. None for a built-in scene.
    pub fn files(name_or_path: &str) -> Result<Option<Vec<std::path::PathBuf>>> {
        if builtin::by_name(name_or_path).is_some() {
            return Ok(None);
        }
        let path = Path::new(name_or_path);
        match extension(path).as_deref() {
            Some("gltf") | Some("glb") => gltf::files(path).map(Some),
            Some("toml") => toml_scene::files(path).map(Some),
            // The loader's own error names what is wrong.
            _ => Scene::load(name_or_path).map(|_| None),
        }
    }

    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for t in &self.triangles[..self.world_triangle_count()] {
            for p in t.p {
                b.grow(p);
            }
        }
        for i in &self.instancing.instances {
            b = b.union(&self.instance_bounds(i));
        }
        for s in &self.spheres {
            b.grow(s.center - Vec3::splat(s.radius));
            b.grow(s.center + Vec3::splat(s.radius));
        }
        for s in &self.shapes {
            b = b.union(&s.world_bounds());
        }
        b
    }

    /// How many of `triangles` are in world space (the rest are instanced
    /// meshes' object-space triangles).
    pub fn world_triangle_count(&self) -> usize {
        self.instancing
            .meshes
            .first()
            .map_or(self.triangles.len(), |m| m.start.min(self.triangles.len()))
    }

    /// Whether some triangles are stored once and placed by instances.
    pub fn is_instanced(&self) -> bool {
        !self.instancing.is_empty()
    }

    /// Object-space bounds of mesh `mesh`.
    pub fn mesh_bounds(&self, mesh: u32) -> Aabb {
        let mut b = Aabb::EMPTY;
        for t in &self.triangles[self.instancing.meshes[mesh as usize].clone()] {
            for p in t.p {
                b.grow(p);
            }
        }
        b
    }

    /// World bounds of an instance: its mesh's box, transformed.
    pub fn instance_bounds(&self, i: &Instance) -> Aabb {
        transform_box(&self.mesh_bounds(i.mesh), &i.object_to_world)
    }

    /// Triangles the scene shows: the world ones plus every instance's mesh.
    pub fn placed_triangle_count(&self) -> u64 {
        let m = &self.instancing.meshes;
        self.world_triangle_count() as u64
            + self
                .instancing
                .instances
                .iter()
                .map(|i| m[i.mesh as usize].len() as u64)
                .sum::<u64>()
    }

    /// The scene with every instance's triangles copied into world space
    /// (what the grid, the octree, the kd-tree and radiosity take), in
    /// order: the world triangles, then each instance's mesh. Refused when
    /// the copies would be more triangles than a primitive reference can
    /// name, before anything is allocated.
    pub fn flattened(&self) -> Result<Scene> {
        if !self.is_instanced() {
            return Ok(self.clone());
        }
        let placed = self.placed_triangle_count();
        let limit = crate::gpu_types::LEAF_FIRST_MASK as u64 + 1;
        if placed > limit {
            return Err(Error::OverLimits(format!(
                "scene '{}': its {} instances place {placed} triangles; stored one by one (the grid, octree, kd-tree, radiosity and --flatten need that) they are more than the {limit} a primitive reference can name; use the two-level BVH (--accel bvh, without --flatten)",
                self.name,
                self.instancing.instances.len()
            )));
        }
        let world = self.world_triangle_count();
        let mut triangles = Vec::with_capacity(placed as usize);
        triangles.extend_from_slice(&self.triangles[..world]);
        for inst in &self.instancing.instances {
            let placed = Placement::new(inst.object_to_world);
            for t in &self.triangles[self.instancing.meshes[inst.mesh as usize].clone()] {
                triangles.push(placed.triangle(t));
            }
        }
        Ok(Scene {
            triangles,
            instancing: Instancing::default(),
            ..self.clone_without_triangles()
        })
    }

    /// A copy of everything but the triangles (which can be most of it).
    fn clone_without_triangles(&self) -> Scene {
        Scene {
            name: self.name.clone(),
            camera: self.camera.clone(),
            triangles: Vec::new(),
            spheres: self.spheres.clone(),
            shapes: self.shapes.clone(),
            planes: self.planes.clone(),
            lens: self.lens,
            materials: self.materials.clone(),
            images: self.images.clone(),
            lights: self.lights.clone(),
            background: self.background,
            fog: self.fog.clone(),
            warnings: self.warnings.clone(),
            instancing: self.instancing.clone(),
        }
    }

    /// The camera to render with: the scene's own, or one framing the bounds.
    pub fn camera_or_default(&self) -> Camera {
        self.camera
            .clone()
            .unwrap_or_else(|| Camera::framing(&self.bounds()))
    }
}

/// A triangle's vertices, normals and tangents moved by an affine
/// transform (normals by the inverse transpose; a mirroring transform
/// flips the tangents' bitangent sign). Normals and tangents are not
/// renormalised: the shaders normalise after interpolating, so a copy
/// shades exactly as its instance does (which transforms the interpolated
/// object-space normal) also under non-uniform scale.
#[derive(Clone, Copy)]
pub struct Placement {
    /// Points: the transform itself.
    pub point: glam::Mat4,
    /// Normals: the inverse transpose of its linear part.
    pub normal: glam::Mat3,
    /// Tangents: its linear part.
    pub linear: glam::Mat3,
    /// The linear part's determinant (< 0: the transform mirrors).
    pub det: f32,
}

impl Placement {
    pub fn new(object_to_world: glam::Mat4) -> Placement {
        let linear = glam::Mat3::from_mat4(object_to_world);
        Placement {
            point: object_to_world,
            normal: linear.inverse().transpose(),
            linear,
            det: linear.determinant(),
        }
    }

    pub fn triangle(&self, t: &Triangle) -> Triangle {
        let mut out = *t;
        for k in 0..3 {
            out.p[k] = self.point.transform_point3(t.p[k]);
            out.n[k] = self.normal * t.n[k];
            if t.tangent[k] != Vec4::ZERO {
                let v = self.linear * t.tangent[k].truncate();
                let w = t.tangent[k].w;
                out.tangent[k] = v.extend(if self.det < 0.0 { -w } else { w });
            }
        }
        out
    }
}

/// The box around `b`'s eight corners moved by `m`.
pub fn transform_box(b: &Aabb, m: &glam::Mat4) -> Aabb {
    let mut out = Aabb::EMPTY;
    if b.is_empty() {
        return out;
    }
    for i in 0..8 {
        let c = Vec3::new(
            if i & 1 == 0 { b.min.x } else { b.max.x },
            if i & 2 == 0 { b.min.y } else { b.max.y },
            if i & 4 == 0 { b.min.z } else { b.max.z },
        );
        out.grow(m.transform_point3(c));
    }
    out
}

impl Shape {
    /// Object-space bounds of the canonical shape.
    pub fn object_bounds(&self) -> Aabb {
        match &self.kind {
            ShapeKind::Disk { .. } => Aabb {
                min: Vec3::new(-1.0, 0.0, -1.0),
                max: Vec3::new(1.0, 0.0, 1.0),
            },
            ShapeKind::Polygon { rings, .. } => {
                let mut b = Aabb::EMPTY;
                for p in rings.iter().flatten() {
                    b.grow(Vec3::new(p.x, 0.0, p.y));
                }
                b
            }
            _ => Aabb {
                min: Vec3::splat(-1.0),
                max: Vec3::splat(1.0),
            },
        }
    }

    /// World bounds: the transformed corners of the object bounds.
    pub fn world_bounds(&self) -> Aabb {
        transform_box(&self.object_bounds(), &self.object_to_world)
    }
}
