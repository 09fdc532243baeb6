//! The host-side scene model (glam): camera, triangles, analytic spheres,
//! materials and lights, with the checks that keep bad input off the GPU.

pub mod builtin;
pub mod camera;
pub mod gltf;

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
    /// Emits and is shaded from both sides.
    pub double_sided: bool,
    /// Procedural modulation of the base colour, evaluated per shading point.
    pub procedural: Procedural,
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
    pub fn diffuse(name: &str, rgb: Vec3) -> Material {
        Material {
            name: name.into(),
            base_color: rgb.extend(1.0),
            emission: Vec3::ZERO,
            metallic: 0.0,
            roughness: 1.0,
            ior: 1.5,
            transmission: 0.0,
            double_sided: true,
            procedural: Procedural::None,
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

/// One triangle in world space with per-vertex shading normals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle {
    pub p: [Vec3; 3],
    pub n: [Vec3; 3],
    pub material: u32,
}

impl Triangle {
    /// A triangle whose shading normals are its geometric normal (flat shading).
    pub fn flat(p: [Vec3; 3], material: u32) -> Triangle {
        let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero();
        Triangle {
            p,
            n: [n; 3],
            material,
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
    pub materials: Vec<Material>,
    pub lights: Vec<Light>,
    /// Radiance of rays that leave the scene.
    pub background: Vec3,
    /// What the loader skipped or replaced (unsupported modes, cameras, ...).
    pub warnings: Vec<String>,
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
    /// Loads a built-in scene by name or a glTF file (`.gltf` / `.glb`) by path.
    pub fn load(name_or_path: &str) -> Result<Scene> {
        if let Some(scene) = builtin::by_name(name_or_path) {
            return Ok(scene);
        }
        let path = Path::new(name_or_path);
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_lowercase);
        match ext.as_deref() {
            Some("gltf") | Some("glb") => gltf::load(path),
            _ if !path.exists() => Err(Error::Scene {
                scene: name_or_path.into(),
                detail: format!(
                    "no such file, and not a built-in scene (built-ins: {})",
                    builtin::NAMES.join(", ")
                ),
            }),
            _ => Err(Error::Scene {
                scene: name_or_path.into(),
                detail: "unknown scene format (expected .gltf or .glb)".into(),
            }),
        }
    }

    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for t in &self.triangles {
            for p in t.p {
                b.grow(p);
            }
        }
        for s in &self.spheres {
            b.grow(s.center - Vec3::splat(s.radius));
            b.grow(s.center + Vec3::splat(s.radius));
        }
        b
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
        for (i, t) in self.triangles.iter().enumerate() {
            if !t.p.iter().all(|&p| finite3(p)) || !t.n.iter().all(|&n| finite3(n)) {
                return Err(err(format!(
                    "triangle {i} has a non-finite vertex or normal"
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
