//! The host-side scene model (glam): camera, triangles, analytic spheres,
//! materials and lights, with the checks that keep bad input off the GPU.

pub mod builtin;
pub mod camera;
pub mod env;
pub mod export;
pub mod forest;
pub mod gltf;
pub mod toml_scene;

pub use camera::{Camera, CameraFrame};

use crate::error::{Error, Result};
use glam::{Vec3, Vec4};
use std::path::Path;

/// The material model shared by built-in scenes and glTF (metallic-roughness).
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub name: String,
    /// Linear rgb and alpha.
    pub base_color: Vec4,
    /// Emitted radiance, linear rgb (glTF emissive factor x emissive strength).
    pub emission: Vec3,
    pub metallic: f32,
    pub roughness: f32,
    pub ior: f32,
    pub transmission: f32,
    /// KHR_materials_specular: strength of the dielectric specular layer
    /// (0 makes a pure Lambert surface) and its colour (linear rgb).
    pub specular: f32,
    pub specular_color: Vec3,
    /// A transmissive surface without volume (glTF: transmission without
    /// KHR_materials_volume): light passes through without bending. Solid
    /// dielectrics (thin = false) refract in and out.
    pub thin: bool,
    /// KHR_materials_unlit: the base colour (times its texture and vertex
    /// colour) is the radiance seen, with no shading; the surface neither
    /// reflects nor emits light onto others.
    pub unlit: bool,
    /// glTF alphaMode BLEND: rays pass through with probability 1 - alpha
    /// (stochastic transparency, in closest- and any-hit traversal).
    pub alpha_blend: bool,
    /// KHR_materials_volume: Beer-Lambert absorption inside a solid
    /// dielectric, the colour white light has after `attenuation_distance`.
    pub attenuation_color: Vec3,
    pub attenuation_distance: f32,
    /// glTF alphaMode MASK: surfaces where alpha < cutoff are cut out.
    pub alpha_cutoff: Option<f32>,
    /// The glTF TEXCOORD_n sets the triangles' two uv slots carry for this
    /// material ([0, 1] unless its textures name others); TextureRef's
    /// tex_coord names a slot.
    pub uv_sets: [u32; 2],
    /// Textures: base colour (sRGB, times base_color), metallic-roughness
    /// (linear; B metallic, G roughness), normal map (tangent space), emissive
    /// (sRGB, times emission).
    pub base_color_texture: Option<TextureRef>,
    pub metallic_roughness_texture: Option<TextureRef>,
    pub normal_texture: Option<TextureRef>,
    pub emissive_texture: Option<TextureRef>,
    /// Normal map strength (glTF normalTexture.scale).
    pub normal_scale: f32,
    /// KHR_materials_specular's textures: strength (alpha) and colour (sRGB
    /// rgb), multiplying `specular` and `specular_color`.
    pub specular_texture: Option<TextureRef>,
    pub specular_color_texture: Option<TextureRef>,
    /// KHR_materials_transmission's texture (red), multiplying `transmission`.
    pub transmission_texture: Option<TextureRef>,
    /// KHR_materials_clearcoat (weight 0: none).
    pub clearcoat: Clearcoat,
    /// KHR_materials_sheen (black: none).
    pub sheen: Sheen,
    /// KHR_materials_anisotropy (strength 0: none).
    pub anisotropy: Anisotropy,
    /// KHR_materials_iridescence (factor 0: none).
    pub iridescence: Iridescence,
    /// Emits and is shaded from both sides.
    pub double_sided: bool,
    /// Procedural modulation of the base colour, evaluated per shading point.
    pub procedural: Procedural,
}

/// KHR_materials_clearcoat: a GGX dielectric coat (ior 1.5) of this weight
/// and roughness over the whole material; the textures multiply them (red
/// and green channels, as the extension says).
/// The coat has a normal texture of its own (tangent space, as the base's).
#[derive(Clone, Debug, PartialEq)]
pub struct Clearcoat {
    pub weight: f32,
    pub roughness: f32,
    pub texture: Option<TextureRef>,
    pub roughness_texture: Option<TextureRef>,
    pub normal_texture: Option<TextureRef>,
    pub normal_scale: f32,
}

impl Default for Clearcoat {
    fn default() -> Clearcoat {
        Clearcoat {
            weight: 0.0,
            roughness: 0.0,
            texture: None,
            roughness_texture: None,
            normal_texture: None,
            normal_scale: 1.0,
        }
    }
}

/// KHR_materials_anisotropy: the base's GGX lobes (metal, dielectric
/// layer, transmission) stretched along a direction in the tangent frame,
/// `rotation` radians from the tangent towards the bitangent. Roughness
/// along it is mix(alpha, 1, strength^2), across it alpha. The texture's
/// red-green is a tangent-space direction (rotated by `rotation`) and its
/// blue multiplies the strength.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Anisotropy {
    pub strength: f32,
    pub rotation: f32,
    pub texture: Option<TextureRef>,
}

/// KHR_materials_iridescence: a thin film of index `ior` and thickness
/// (nm) from `thickness_min` to `thickness_max` (by the thickness
/// texture's green; `thickness_max` without one) over the base's specular
/// reflections, blended in by `factor` (times the texture's red).
#[derive(Clone, Debug, PartialEq)]
pub struct Iridescence {
    pub factor: f32,
    pub ior: f32,
    pub thickness_min: f32,
    pub thickness_max: f32,
    pub texture: Option<TextureRef>,
    pub thickness_texture: Option<TextureRef>,
}

impl Default for Iridescence {
    fn default() -> Iridescence {
        Iridescence {
            factor: 0.0,
            ior: 1.3,
            thickness_min: 100.0,
            thickness_max: 400.0,
            texture: None,
            thickness_texture: None,
        }
    }
}

/// How many texture slots a material has (Material::texture_slots).
pub const MATERIAL_TEXTURE_SLOTS: usize = 15;

/// A material's texture fields, borrowed with `&` or `&mut`, in slot order.
macro_rules! texture_fields {
    ($m:ident, $($borrow:tt)+) => {
        [
            $($borrow)+ $m.base_color_texture,
            $($borrow)+ $m.metallic_roughness_texture,
            $($borrow)+ $m.normal_texture,
            $($borrow)+ $m.emissive_texture,
            $($borrow)+ $m.clearcoat.texture,
            $($borrow)+ $m.clearcoat.roughness_texture,
            $($borrow)+ $m.sheen.color_texture,
            $($borrow)+ $m.sheen.roughness_texture,
            $($borrow)+ $m.specular_texture,
            $($borrow)+ $m.specular_color_texture,
            $($borrow)+ $m.transmission_texture,
            $($borrow)+ $m.clearcoat.normal_texture,
            $($borrow)+ $m.anisotropy.texture,
            $($borrow)+ $m.iridescence.texture,
            $($borrow)+ $m.iridescence.thickness_texture,
        ]
    };
}

/// Which slots hold sRGB colour (base colour, emissive, sheen colour,
/// specular colour); the rest are linear.
const SLOT_SRGB: [bool; MATERIAL_TEXTURE_SLOTS] = [
    true, false, false, true, false, false, true, false, false, true, false, false, false, false,
    false,
];

/// KHR_materials_sheen: the colour (linear rgb) and roughness of a Charlie
/// sheen lobe over the base; the colour texture (sRGB) multiplies the
/// colour, the roughness texture's alpha the roughness.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Sheen {
    pub color: Vec3,
    pub roughness: f32,
    pub color_texture: Option<TextureRef>,
    pub roughness_texture: Option<TextureRef>,
}

/// How texture coordinates leave [0, 1].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Wrap {
    #[default]
    Repeat,
    Clamp,
    Mirror,
}

/// A material's use of an image: sampler and KHR_texture_transform.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureRef {
    /// Index into Scene::images.
    pub image: u32,
    pub wrap: [Wrap; 2],
    /// Nearest-texel magnification (glTF magFilter NEAREST); else bilinear.
    pub nearest: bool,
    /// uv' = [row0; row1] * (u, v, 1).
    pub transform: [[f32; 3]; 2],
    /// Which of the triangle's two uv slots it samples, 0 or 1
    /// (Material::uv_sets says which TEXCOORD_n each carries). The glTF
    /// loader first stores the file's set here, then assigns the slots.
    pub tex_coord: u32,
}

impl TextureRef {
    pub const IDENTITY: [[f32; 3]; 2] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

    pub fn new(image: u32) -> TextureRef {
        TextureRef {
            image,
            wrap: [Wrap::Repeat; 2],
            nearest: false,
            transform: TextureRef::IDENTITY,
            tex_coord: 0,
        }
    }
}

/// An 8-bit RGBA image as decoded from a file (no colour conversion: views
/// say whether it is sRGB).
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    pub name: String,
    pub width: u32,
    pub height: u32,
    pub rgba8: Vec<u8>,
}

/// Procedural patterns (the "material-heavy" case: costly per-hit evaluation).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Procedural {
    #[default]
    None,
    /// Marble veins from fractal value noise with this many octaves.
    Marble { octaves: u32 },
}

impl Material {
    /// Every texture slot, with whether it holds sRGB colour, in the order
    /// the GPU's views are laid out (scene_upload.rs, types.glsl).
    pub fn texture_slots(&self) -> [(Option<&TextureRef>, bool); MATERIAL_TEXTURE_SLOTS] {
        let fields = texture_fields!(self, &);
        std::array::from_fn(|i| (fields[i].as_ref(), SLOT_SRGB[i]))
    }

    /// The texture slots, mutably, in the same order.
    pub fn texture_slots_mut(&mut self) -> [&mut Option<TextureRef>; MATERIAL_TEXTURE_SLOTS] {
        texture_fields!(self, &mut)
    }

    pub fn diffuse(name: &str, rgb: Vec3) -> Material {
        Material {
            name: name.into(),
            base_color: rgb.extend(1.0),
            emission: Vec3::ZERO,
            metallic: 0.0,
            roughness: 1.0,
            ior: 1.5,
            transmission: 0.0,
            specular: 1.0,
            specular_color: Vec3::ONE,
            thin: false,
            unlit: false,
            alpha_blend: false,
            attenuation_color: Vec3::ONE,
            attenuation_distance: f32::INFINITY,
            alpha_cutoff: None,
            base_color_texture: None,
            metallic_roughness_texture: None,
            normal_texture: None,
            emissive_texture: None,
            normal_scale: 1.0,
            uv_sets: [0, 1],
            specular_texture: None,
            specular_color_texture: None,
            transmission_texture: None,
            clearcoat: Clearcoat::default(),
            sheen: Sheen::default(),
            anisotropy: Anisotropy::default(),
            iridescence: Iridescence::default(),
            double_sided: true,
            procedural: Procedural::None,
        }
    }

    /// A pure Lambertian reflector: no specular layer (glTF
    /// KHR_materials_specular with specularFactor 0).
    pub fn lambert(name: &str, rgb: Vec3) -> Material {
        Material {
            specular: 0.0,
            ..Material::diffuse(name, rgb)
        }
    }

    pub fn emissive(name: &str, rgb: Vec3, radiance: Vec3) -> Material {
        Material {
            emission: radiance,
            double_sided: false,
            ..Material::diffuse(name, rgb)
        }
    }

    pub fn is_emissive(&self) -> bool {
        self.emission.max_element() > 0.0
    }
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
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_lowercase);
        match ext.as_deref() {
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

    /// Rejects what would make the GPU compute garbage: non-finite numbers,
    /// bad radii, material indices out of range, degenerate cameras.
    pub fn validate(&self) -> Result<()> {
        let err = |detail: String| Error::Scene {
            scene: self.name.clone(),
            detail,
        };
        let finite3 = |v: Vec3| v.is_finite();
        let nmat = self.materials.len() as u32;
        for (i, img) in self.images.iter().enumerate() {
            if img.rgba8.len() != img.width as usize * img.height as usize * 4 || img.width == 0 {
                return Err(err(format!(
                    "image {i} '{}' has {} bytes for {}x{} RGBA8 texels",
                    img.name,
                    img.rgba8.len(),
                    img.width,
                    img.height
                )));
            }
        }
        for m in &self.materials {
            let numbers = [
                m.metallic,
                m.roughness,
                m.ior,
                m.transmission,
                m.specular,
                m.normal_scale,
                m.base_color.x,
                m.base_color.y,
                m.base_color.z,
                m.base_color.w,
                m.clearcoat.weight,
                m.clearcoat.roughness,
                m.clearcoat.normal_scale,
                m.sheen.roughness,
                m.anisotropy.strength,
                m.anisotropy.rotation,
                m.iridescence.factor,
                m.iridescence.ior,
                m.iridescence.thickness_min,
                m.iridescence.thickness_max,
            ];
            if !numbers.iter().all(|x| x.is_finite())
                || !finite3(m.emission)
                || !finite3(m.specular_color)
                || !finite3(m.attenuation_color)
                || !finite3(m.sheen.color)
            {
                return Err(err(format!("material '{}' has a non-finite value", m.name)));
            }
            for t in m.texture_slots().into_iter().filter_map(|(t, _)| t) {
                if t.image as usize >= self.images.len() {
                    return Err(err(format!(
                        "material '{}' uses image {} but the scene has {}",
                        m.name,
                        t.image,
                        self.images.len()
                    )));
                }
                if !t.transform.iter().flatten().all(|x| x.is_finite()) {
                    return Err(err(format!(
                        "material '{}' has a non-finite texture transform",
                        m.name
                    )));
                }
            }
        }
        for (i, t) in self.triangles.iter().enumerate() {
            if !t.p.iter().all(|&p| finite3(p))
                || !t.n.iter().all(|&n| finite3(n))
                || !t.uv.iter().all(|uv| uv.is_finite())
                || !t.tangent.iter().all(|tg| tg.is_finite())
            {
                return Err(err(format!(
                    "triangle {i} has a non-finite vertex, normal, uv or tangent"
                )));
            }
            if t.material >= nmat {
                return Err(err(format!(
                    "triangle {i} uses material {} but the scene has {nmat}",
                    t.material
                )));
            }
        }
        for (i, s) in self.spheres.iter().enumerate() {
            if !finite3(s.center) || !s.radius.is_finite() || s.radius <= 0.0 {
                return Err(err(format!(
                    "sphere {i} has centre {:?} and radius {} (need finite, radius > 0)",
                    s.center, s.radius
                )));
            }
            if s.material >= nmat {
                return Err(err(format!(
                    "sphere {i} uses material {} of {nmat}",
                    s.material
                )));
            }
        }
        for (i, s) in self.shapes.iter().enumerate() {
            s.validate()
                .map_err(|d| err(format!("shape {i} '{}': {d}", s.name)))?;
            if s.material >= nmat {
                return Err(err(format!(
                    "shape {i} '{}' uses material {} of {nmat}",
                    s.name, s.material
                )));
            }
        }
        for (i, p) in self.planes.iter().enumerate() {
            if !p.normal.is_finite() || !p.offset.is_finite() || p.normal.length_squared() < 1e-12 {
                return Err(err(format!("plane {i} has an invalid normal or offset")));
            }
            if p.material >= nmat {
                return Err(err(format!(
                    "plane {i} uses material {} of {nmat}",
                    p.material
                )));
            }
        }
        self.validate_instancing().map_err(err)?;
        let lens_ok = self.lens.radius.is_finite()
            && self.lens.radius >= 0.0
            && self.lens.focus_distance.is_finite()
            && self.lens.focus_distance > 0.0;
        if !lens_ok {
            return Err(err(format!(
                "lens radius {} and focus distance {} (need radius >= 0, focus > 0)",
                self.lens.radius, self.lens.focus_distance
            )));
        }
        for m in &self.materials {
            let nums = [m.metallic, m.roughness, m.ior, m.transmission];
            if !m.base_color.is_finite()
                || !m.emission.is_finite()
                || nums.iter().any(|x| !x.is_finite())
                || m.emission.min_element() < 0.0
            {
                return Err(err(format!("material '{}' has an invalid value", m.name)));
            }
        }
        for (i, l) in self.lights.iter().enumerate() {
            if !finite3(l.position) || !finite3(l.direction) || !finite3(l.intensity) {
                return Err(err(format!("light {i} has a non-finite value")));
            }
            if l.kind != LightKind::Point && l.direction.length_squared() < 1e-12 {
                return Err(err(format!("light {i} has no direction")));
            }
        }
        if let Some(c) = &self.camera {
            c.validate().map_err(err)?;
        }
        Ok(())
    }
}

impl Scene {
    /// The instancing's own rules: mesh ranges contiguous up to the end of
    /// the triangles, instances naming a mesh, finite and invertible
    /// transforms, and no emissive mesh (lights are sampled from world
    /// triangles: a loader keeps emissive meshes flat).
    fn validate_instancing(&self) -> std::result::Result<(), String> {
        let inst = &self.instancing;
        if inst.is_empty() {
            return Ok(());
        }
        let mut at = self.world_triangle_count();
        for (i, m) in inst.meshes.iter().enumerate() {
            if m.start != at || m.end < m.start || m.end > self.triangles.len() {
                return Err(format!(
                    "instanced mesh {i} covers triangles {m:?}; meshes must follow each other from {at} to the end ({})",
                    self.triangles.len()
                ));
            }
            if let Some(t) = self.triangles[m.clone()]
                .iter()
                .find(|t| self.materials[t.material as usize].is_emissive())
            {
                return Err(format!(
                    "instanced mesh {i} uses the emissive material '{}'; emitters must be world triangles (flatten the mesh)",
                    self.materials[t.material as usize].name
                ));
            }
            at = m.end;
        }
        if at != self.triangles.len() {
            return Err(format!(
                "instanced meshes end at triangle {at} of {}",
                self.triangles.len()
            ));
        }
        for (k, i) in inst.instances.iter().enumerate() {
            if i.mesh as usize >= inst.meshes.len() {
                return Err(format!(
                    "instance {k} names mesh {} of {}",
                    i.mesh,
                    inst.meshes.len()
                ));
            }
            if !i.object_to_world.is_finite() {
                return Err(format!("instance {k} has a non-finite transform"));
            }
            let m = i.object_to_world;
            let det = glam::Mat3::from_mat4(m).determinant();
            let scale = m.x_axis.truncate().length()
                + m.y_axis.truncate().length()
                + m.z_axis.truncate().length();
            if det.abs() <= 1e-12 * scale.powi(3).max(1e-30) || m.row(3) != glam::Vec4::W {
                return Err(format!(
                    "instance {k} has a singular or projective transform"
                ));
            }
        }
        Ok(())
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

    /// Rejects non-finite or singular transforms and degenerate shapes.
    pub fn validate(&self) -> Result<(), String> {
        if !self.object_to_world.is_finite() {
            return Err("non-finite transform".into());
        }
        let det = glam::Mat3::from_mat4(self.object_to_world).determinant();
        let scale = self.object_to_world.x_axis.truncate().length()
            + self.object_to_world.y_axis.truncate().length()
            + self.object_to_world.z_axis.truncate().length();
        let flat_ok = matches!(
            self.kind,
            ShapeKind::Disk { .. } | ShapeKind::Polygon { .. }
        );
        if !flat_ok && det.abs() <= 1e-12 * scale.powi(3).max(1e-30) {
            return Err("singular transform (a zero scale?)".into());
        }
        match &self.kind {
            ShapeKind::Disk { inner } if !(0.0..1.0).contains(inner) => Err(format!(
                "disk inner radius fraction {inner} must be in [0, 1)"
            )),
            ShapeKind::Polygon { rings, .. } => {
                if rings.is_empty() || rings.iter().any(|r| r.len() < 3) {
                    return Err("a polygon ring needs at least 3 vertices".into());
                }
                if rings.iter().flatten().any(|p| !p.is_finite()) {
                    return Err("non-finite polygon vertex".into());
                }
                Ok(())
            }
            _ => Ok(()),
        }
    }
}
