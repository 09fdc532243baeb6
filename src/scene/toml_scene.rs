//! The TOML scene format: what glTF cannot say — camera with depth of field,
//! analytic primitives with transforms, punctual and area lights, materials by
//! name — plus glTF files included by relative path with a transform.
//! `tests/scenes/` holds a documented example of every feature; docs/scene-files.md
//! shows how to write one. Unknown keys, keys that do not apply to an object's
//! type, NaN or infinite numbers, negative sizes, polygons with fewer than 3
//! vertices or off their plane are errors naming the object and its line.

use super::{
    Camera, Lens, Light, LightKind, Material, Plane, Procedural, Scene, Shape, ShapeKind, Sphere,
    Triangle,
};
use crate::error::{Error, Result};
use glam::{EulerRot, Mat4, Quat, Vec2, Vec3};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use toml::Spanned;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    camera: Option<Spanned<CameraDef>>,
    background: Option<[f32; 3]>,
    #[serde(default)]
    materials: BTreeMap<String, Spanned<MaterialDef>>,
    #[serde(default)]
    lights: Vec<Spanned<LightDef>>,
    #[serde(default)]
    objects: Vec<Spanned<ObjectDef>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraDef {
    position: [f32; 3],
    look_at: [f32; 3],
    up: Option<[f32; 3]>,
    /// Vertical field of view, degrees.
    fov: Option<f32>,
    /// Lens diameter (0: pinhole).
    aperture: Option<f32>,
    focus_distance: Option<f32>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MaterialDef {
    base_color: Option<[f32; 3]>,
    alpha: Option<f32>,
    metallic: Option<f32>,
    roughness: Option<f32>,
    emission: Option<[f32; 3]>,
    emission_strength: Option<f32>,
    transmission: Option<f32>,
    ior: Option<f32>,
    /// Strength of the dielectric specular layer (0: pure Lambert).
    specular: Option<f32>,
    /// A transmissive sheet without volume (no bending), not a solid.
    thin: Option<bool>,
    /// Beer-Lambert absorption inside a solid dielectric: the colour white
    /// light has after `attenuation_distance` scene units.
    attenuation_color: Option<[f32; 3]>,
    attenuation_distance: Option<f32>,
    /// Cut-out: surfaces with alpha below this are not there.
    alpha_cutoff: Option<f32>,
    double_sided: Option<bool>,
    /// Procedural marble with this many noise octaves.
    marble_octaves: Option<u32>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LightDef {
    #[serde(rename = "type")]
    kind: String,
    name: Option<String>,
    position: Option<[f32; 3]>,
    direction: Option<[f32; 3]>,
    /// Point / spot: W/sr; directional: W/m^2.
    intensity: Option<[f32; 3]>,
    range: Option<f32>,
    inner_angle: Option<f32>,
    outer_angle: Option<f32>,
    /// Area lights: emitted radiance.
    radiance: Option<[f32; 3]>,
    corner: Option<[f32; 3]>,
    edge_u: Option<[f32; 3]>,
    edge_v: Option<[f32; 3]>,
    center: Option<[f32; 3]>,
    normal: Option<[f32; 3]>,
    radius: Option<f32>,
    double_sided: Option<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectDef {
    #[serde(rename = "type")]
    kind: String,
    name: Option<String>,
    material: Option<String>,
    translate: Option<[f32; 3]>,
    /// Euler angles in degrees, applied X then Y then Z.
    rotate: Option<[f32; 3]>,
    scale: Option<[f32; 3]>,
    center: Option<[f32; 3]>,
    radius: Option<f32>,
    radii: Option<[f32; 3]>,
    size: Option<[f32; 3]>,
    height: Option<f32>,
    normal: Option<[f32; 3]>,
    point: Option<[f32; 3]>,
    inner_radius: Option<f32>,
    vertices: Option<Vec<[f32; 3]>>,
    holes: Option<Vec<Vec<[f32; 3]>>>,
    convex: Option<bool>,
    path: Option<String>,
}

/// Which keys each object type takes (besides type, name, material and the transform).
const OBJECT_KEYS: &[(&str, &[&str])] = &[
    ("sphere", &["center", "radius"]),
    ("ellipsoid", &["center", "radii"]),
    ("box", &["center", "size"]),
    ("cylinder", &["center", "radius", "height"]),
    ("cone", &["center", "radius", "height"]),
    ("disk", &["center", "normal", "radius", "inner_radius"]),
    ("plane", &["point", "normal"]),
    ("polygon", &["vertices", "holes", "convex"]),
    ("gltf", &["path"]),
];

const LIGHT_KEYS: &[(&str, &[&str])] = &[
    ("point", &["position", "intensity", "range"]),
    (
        "spot",
        &[
            "position",
            "direction",
            "intensity",
            "range",
            "inner_angle",
            "outer_angle",
        ],
    ),
    ("directional", &["direction", "intensity"]),
    (
        "quad",
        &["corner", "edge_u", "edge_v", "radiance", "double_sided"],
    ),
    (
        "disk",
        &["center", "normal", "radius", "radiance", "double_sided"],
    ),
    ("sphere", &["center", "radius", "radiance"]),
];

struct Ctx<'a> {
    path: &'a Path,
    source: &'a str,
}

impl Ctx<'_> {
    fn line(&self, offset: usize) -> usize {
        self.source[..offset.min(self.source.len())]
            .matches('\n')
            .count()
            + 1
    }

    fn err(&self, offset: usize, what: &str, detail: impl std::fmt::Display) -> Error {
        Error::Scene {
            scene: format!("{}:{}", self.path.display(), self.line(offset)),
            detail: format!("{what}: {detail}"),
        }
    }
}

/// One light or object being read: where it is, for every error about it.
struct Entry<'a> {
    ctx: &'a Ctx<'a>,
    at: usize,
    what: String,
}

impl<'a> Entry<'a> {
    /// Light or object `i` of type `kind`, named in errors as
    /// "{noun} {i} ({kind} '{name}')".
    fn new(
        ctx: &'a Ctx<'a>,
        at: usize,
        noun: &str,
        i: usize,
        kind: &str,
        name: Option<&String>,
    ) -> Self {
        let name = name.map(|n| format!(" '{n}'")).unwrap_or_default();
        Entry {
            ctx,
            at,
            what: format!("{noun} {i} ({kind}{name})"),
        }
    }

    fn err(&self, detail: impl std::fmt::Display) -> Error {
        self.ctx.err(self.at, &self.what, detail)
    }

    fn need(&self, v: Option<[f32; 3]>, key: &str) -> Result<Vec3> {
        v.map(v3).ok_or_else(|| self.err(format!("needs '{key}'")))
    }

    fn positive(&self, v: Option<f32>, key: &str) -> Result<f32> {
        match v {
            Some(r) if r > 0.0 => Ok(r),
            Some(r) => Err(self.err(format!("{key} = {r} must be > 0"))),
            None => Err(self.err(format!("needs '{key}'"))),
        }
    }

    /// Every key set in `table` must be in `common` or in the keys that
    /// `types` lists for `kind`; an unknown kind is an error too.
    fn check_keys(
        &self,
        kind: &str,
        table: &toml::Table,
        types: &[(&str, &[&str])],
        common: &[&str],
        noun: &str,
    ) -> Result<()> {
        let allowed = types
            .iter()
            .find(|(k, _)| *k == kind)
            .map(|(_, a)| *a)
            .ok_or_else(|| {
                let names: Vec<&str> = types.iter().map(|k| k.0).collect();
                self.err(format!(
                    "unknown {noun} type (one of: {})",
                    names.join(", ")
                ))
            })?;
        let suffix = if noun == "light" { " light" } else { "" };
        for k in table.keys() {
            if !common.contains(&k.as_str()) && !allowed.contains(&k.as_str()) {
                return Err(self.err(format!("'{k}' does not apply to a {kind}{suffix}")));
            }
        }
        Ok(())
    }
}

fn v3(a: [f32; 3]) -> Vec3 {
    Vec3::from(a)
}

/// Loads a TOML scene file; included glTF paths are relative to its folder.
pub fn load(path: &Path) -> Result<Scene> {
    let source = std::fs::read_to_string(path).map_err(|e| Error::Io {
        path: path.to_path_buf(),
        source: e,
    })?;
    from_str(&source, path)
}

/// Parses TOML scene text; `path` names it in errors and anchors relative paths.
pub fn from_str(source: &str, path: &Path) -> Result<Scene> {
    let source = source.to_string();
    let ctx = Ctx {
        path,
        source: &source,
    };
    let file: File = toml::from_str(&source).map_err(|e| {
        let at = e.span().map(|s| s.start).unwrap_or(0);
        ctx.err(at, "invalid scene file", e.message())
    })?;
    // The raw tables, to check which keys each entry sets.
    let raw: toml::Table =
        toml::from_str(&source).map_err(|e| ctx.err(0, "invalid scene file", e.message()))?;
    let raw_list = |name: &str| -> Vec<toml::Table> {
        raw.get(name)
            .and_then(|v| v.as_array())
            .map(|a| a.iter().filter_map(|v| v.as_table().cloned()).collect())
            .unwrap_or_default()
    };
    let raw_objects = raw_list("objects");
    let raw_lights = raw_list("lights");
    let check_finite = |offset: usize, what: &str, table: &toml::Table| -> Result<()> {
        fn bad(v: &toml::Value) -> bool {
            match v {
                toml::Value::Float(f) => !f.is_finite(),
                toml::Value::Array(a) => a.iter().any(bad),
                toml::Value::Table(t) => t.values().any(bad),
                _ => false,
            }
        }
        for (k, v) in table {
            if bad(v) {
                return Err(ctx.err(offset, what, format!("'{k}' is not a finite number")));
            }
        }
        Ok(())
    };
    if let Some(t) = raw.get("camera").and_then(|v| v.as_table()) {
        check_finite(
            file.camera.as_ref().map(|c| c.span().start).unwrap_or(0),
            "camera",
            t,
        )?;
    }

    let mut scene = Scene {
        name: path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        background: file.background.map(v3).unwrap_or(Vec3::ZERO),
        ..Scene::default()
    };
    if !scene.background.is_finite() {
        return Err(ctx.err(0, "background", "not finite"));
    }
    if let Some(c) = &file.camera {
        let at = c.span().start;
        let c = c.get_ref();
        let camera = Camera {
            eye: v3(c.position),
            target: v3(c.look_at),
            up: c.up.map(v3).unwrap_or(Vec3::Y),
            yfov: c.fov.unwrap_or(45.0).to_radians(),
            aspect: None,
            ortho: None,
        };
        camera.validate().map_err(|e| ctx.err(at, "camera", e))?;
        let aperture = c.aperture.unwrap_or(0.0);
        let focus = c
            .focus_distance
            .unwrap_or_else(|| (camera.target - camera.eye).length());
        if aperture < 0.0 || focus <= 0.0 {
            return Err(ctx.err(at, "camera", "aperture must be >= 0 and focus_distance > 0"));
        }
        scene.lens = Lens {
            radius: aperture * 0.5,
            focus_distance: focus,
        };
        scene.camera = Some(camera);
    }
    let mut material_index = BTreeMap::new();
    for (name, m) in &file.materials {
        let at = m.span().start;
        if let Some(t) = raw
            .get("materials")
            .and_then(|v| v.get(name))
            .and_then(|v| v.as_table())
        {
            check_finite(at, &format!("material '{name}'"), t)?;
        }
        let m = m.get_ref();
        let unit = |x: Option<f32>, d: f32, key: &str| -> Result<f32> {
            let v = x.unwrap_or(d);
            if !(0.0..=1.0).contains(&v) {
                return Err(ctx.err(
                    at,
                    &format!("material '{name}'"),
                    format!("{key} = {v} is outside [0, 1]"),
                ));
            }
            Ok(v)
        };
        let base = m.base_color.map(v3).unwrap_or(Vec3::splat(0.8));
        let emission =
            m.emission.map(v3).unwrap_or(Vec3::ZERO) * m.emission_strength.unwrap_or(1.0);
        if base.min_element() < 0.0 || emission.min_element() < 0.0 {
            return Err(ctx.err(
                at,
                &format!("material '{name}'"),
                "colours must not be negative",
            ));
        }
        let ior = m.ior.unwrap_or(1.5);
        if ior < 1.0 {
            return Err(ctx.err(
                at,
                &format!("material '{name}'"),
                format!("ior = {ior} must be >= 1"),
            ));
        }
        scene.materials.push(Material {
            name: name.clone(),
            base_color: base.extend(unit(m.alpha, 1.0, "alpha")?),
            emission,
            metallic: unit(m.metallic, 0.0, "metallic")?,
            roughness: unit(m.roughness, 1.0, "roughness")?,
            ior,
            transmission: unit(m.transmission, 0.0, "transmission")?,
            specular: unit(m.specular, 1.0, "specular")?,
            thin: m.thin.unwrap_or(false),
            attenuation_color: {
                let c = m.attenuation_color.map(v3).unwrap_or(Vec3::ONE);
                if c.min_element() <= 0.0 || c.max_element() > 1.0 {
                    return Err(ctx.err(
                        at,
                        &format!("material '{name}'"),
                        "attenuation_color components must be in (0, 1]",
                    ));
                }
                c
            },
            attenuation_distance: match m.attenuation_distance {
                Some(d) if d <= 0.0 => {
                    return Err(ctx.err(
                        at,
                        &format!("material '{name}'"),
                        format!("attenuation_distance = {d} must be > 0"),
                    ))
                }
                Some(d) => d,
                None => f32::INFINITY,
            },
            alpha_cutoff: m
                .alpha_cutoff
                .map(|c| unit(Some(c), 0.5, "alpha_cutoff"))
                .transpose()?,
            double_sided: m.double_sided.unwrap_or(true),
            procedural: match m.marble_octaves {
                Some(o) if o > 64 => {
                    return Err(ctx.err(
                        at,
                        &format!("material '{name}'"),
                        "marble_octaves must be <= 64",
                    ))
                }
                Some(o) => Procedural::Marble { octaves: o },
                None => Procedural::None,
            },
            specular_color: Vec3::ONE,
            ..Material::diffuse(name, base)
        });
        material_index.insert(name.clone(), (scene.materials.len() - 1) as u32);
    }
    let mut default_material = None;

    for (i, l) in file.lights.iter().enumerate() {
        let at = l.span().start;
        let def = l.get_ref();
        let e = Entry::new(&ctx, at, "light", i, &def.kind, def.name.as_ref());
        let what = e.what.clone();
        let raw_t = raw_lights.get(i).cloned().unwrap_or_default();
        check_finite(at, &what, &raw_t)?;
        e.check_keys(&def.kind, &raw_t, LIGHT_KEYS, &["type", "name"], "light")?;
        let need = |v: Option<[f32; 3]>, key: &str| e.need(v, key);
        let positive = |v: Option<f32>, key: &str| e.positive(v, key);
        match def.kind.as_str() {
            "point" | "spot" | "directional" => {
                let intensity = need(def.intensity, "intensity")?;
                let kind = match def.kind.as_str() {
                    "point" => LightKind::Point,
                    "directional" => LightKind::Directional,
                    _ => {
                        let outer = def.outer_angle.unwrap_or(30.0);
                        let inner = def.inner_angle.unwrap_or(outer * 0.8);
                        if !(0.0 < outer && outer < 90.0 && 0.0 <= inner && inner <= outer) {
                            return Err(ctx.err(
                                at,
                                &what,
                                "need 0 <= inner_angle <= outer_angle < 90 degrees",
                            ));
                        }
                        LightKind::Spot {
                            inner: inner.to_radians(),
                            outer: outer.to_radians(),
                        }
                    }
                };
                let direction = if kind == LightKind::Point {
                    Vec3::ZERO
                } else {
                    let d = need(def.direction, "direction")?;
                    if d.length_squared() < 1e-12 {
                        return Err(ctx.err(at, &what, "direction is zero"));
                    }
                    d.normalize()
                };
                let position = if kind == LightKind::Directional {
                    Vec3::ZERO
                } else {
                    need(def.position, "position")?
                };
                scene.lights.push(Light {
                    kind,
                    position,
                    direction,
                    intensity,
                    range: def.range.filter(|r| *r > 0.0),
                });
            }
            area => {
                let radiance = need(def.radiance, "radiance")?;
                let mut m = Material::emissive(&format!("{what} emitter"), Vec3::ZERO, radiance);
                m.double_sided = def.double_sided.unwrap_or(false);
                scene.materials.push(m);
                let mi = (scene.materials.len() - 1) as u32;
                match area {
                    "quad" => {
                        let c = need(def.corner, "corner")?;
                        let u = need(def.edge_u, "edge_u")?;
                        let v = need(def.edge_v, "edge_v")?;
                        if u.cross(v).length_squared() < 1e-12 {
                            return Err(ctx.err(at, &what, "edge_u and edge_v are parallel"));
                        }
                        // Emits towards edge_u x edge_v.
                        scene
                            .triangles
                            .push(Triangle::flat([c, c + u, c + u + v], mi));
                        scene
                            .triangles
                            .push(Triangle::flat([c, c + u + v, c + v], mi));
                    }
                    "disk" => {
                        let c = need(def.center, "center")?;
                        let n = need(def.normal, "normal")?.normalize_or_zero();
                        if n == Vec3::ZERO {
                            return Err(ctx.err(at, &what, "normal is zero"));
                        }
                        let r = positive(def.radius, "radius")?;
                        // A 64-segment fan: sampled by area like any emissive triangle.
                        let a = n.any_orthonormal_vector() * r;
                        let b = n.cross(a);
                        let seg = 64;
                        for k in 0..seg {
                            let p = |k: usize| {
                                let th = k as f32 / seg as f32 * std::f32::consts::TAU;
                                c + a * th.cos() + b * th.sin()
                            };
                            let mut t = Triangle::flat([c, p(k), p(k + 1)], mi);
                            if t.n[0].dot(n) < 0.0 {
                                t = Triangle::flat([c, p(k + 1), p(k)], mi);
                            }
                            scene.triangles.push(t);
                        }
                    }
                    _ => {
                        let c = need(def.center, "center")?;
                        let r = positive(def.radius, "radius")?;
                        scene.spheres.push(Sphere {
                            center: c,
                            radius: r,
                            material: mi,
                        });
                    }
                }
            }
        }
    }

    for (i, o) in file.objects.iter().enumerate() {
        let at = o.span().start;
        let def = o.get_ref();
        let e = Entry::new(&ctx, at, "object", i, &def.kind, def.name.as_ref());
        let what = e.what.clone();
        let raw_t = raw_objects.get(i).cloned().unwrap_or_default();
        check_finite(at, &what, &raw_t)?;
        let common = ["type", "name", "material", "translate", "rotate", "scale"];
        e.check_keys(&def.kind, &raw_t, OBJECT_KEYS, &common, "object")?;
        let transform = {
            let s = def.scale.map(v3).unwrap_or(Vec3::ONE);
            if s.min_element().abs() < 1e-12 {
                return Err(ctx.err(at, &what, "scale has a zero component"));
            }
            let r = def.rotate.map(v3).unwrap_or(Vec3::ZERO) * (std::f32::consts::PI / 180.0);
            let q = Quat::from_euler(EulerRot::ZYX, r.z, r.y, r.x);
            Mat4::from_scale_rotation_translation(s, q, def.translate.map(v3).unwrap_or(Vec3::ZERO))
        };
        let material = match &def.material {
            Some(name) => *material_index
                .get(name)
                .ok_or_else(|| ctx.err(at, &what, format!("no material named '{name}'")))?,
            None if def.kind == "gltf" => 0,
            None => *default_material.get_or_insert_with(|| {
                scene
                    .materials
                    .push(Material::diffuse("default", Vec3::splat(0.8)));
                (scene.materials.len() - 1) as u32
            }),
        };
        let need = |v: Option<[f32; 3]>, key: &str| e.need(v, key);
        let positive = |v: Option<f32>, key: &str| e.positive(v, key);
        let name = def
            .name
            .clone()
            .unwrap_or_else(|| format!("{} {i}", def.kind));
        let centre = def.center.map(v3).unwrap_or(Vec3::ZERO);
        let shape = |kind: ShapeKind, local: Mat4| Shape {
            name: name.clone(),
            kind,
            object_to_world: transform * local,
            material,
        };
        match def.kind.as_str() {
            "sphere" => {
                let r = positive(def.radius, "radius")?;
                if def.rotate.is_none() && def.scale.is_none() {
                    let c = transform.transform_point3(centre);
                    scene.spheres.push(Sphere {
                        center: c,
                        radius: r,
                        material,
                    });
                } else {
                    scene.shapes.push(shape(
                        ShapeKind::Ellipsoid,
                        Mat4::from_scale_rotation_translation(
                            Vec3::splat(r),
                            Quat::IDENTITY,
                            centre,
                        ),
                    ));
                }
            }
            "ellipsoid" => {
                let radii = need(def.radii, "radii")?;
                if radii.min_element() <= 0.0 {
                    return Err(ctx.err(at, &what, "radii must be > 0"));
                }
                scene.shapes.push(shape(
                    ShapeKind::Ellipsoid,
                    Mat4::from_scale_rotation_translation(radii, Quat::IDENTITY, centre),
                ));
            }
            "box" => {
                let size = need(def.size, "size")?;
                if size.min_element() <= 0.0 {
                    return Err(ctx.err(at, &what, "size must be > 0 on every axis"));
                }
                scene.shapes.push(shape(
                    ShapeKind::Box,
                    Mat4::from_scale_rotation_translation(size * 0.5, Quat::IDENTITY, centre),
                ));
            }
            "cylinder" | "cone" => {
                let r = positive(def.radius, "radius")?;
                let h = positive(def.height, "height")?;
                // Canonical y in [-1, 1]: centre is the middle of the axis.
                let local = Mat4::from_scale_rotation_translation(
                    Vec3::new(r, h * 0.5, r),
                    Quat::IDENTITY,
                    centre,
                );
                let kind = if def.kind == "cylinder" {
                    ShapeKind::Cylinder
                } else {
                    ShapeKind::Cone
                };
                scene.shapes.push(shape(kind, local));
            }
            "disk" => {
                let r = positive(def.radius, "radius")?;
                let n = def.normal.map(v3).unwrap_or(Vec3::Y).normalize_or_zero();
                if n == Vec3::ZERO {
                    return Err(ctx.err(at, &what, "normal is zero"));
                }
                let inner = def.inner_radius.unwrap_or(0.0);
                if !(0.0..r).contains(&inner) {
                    return Err(ctx.err(
                        at,
                        &what,
                        format!("inner_radius = {inner} must be in [0, radius)"),
                    ));
                }
                let q = Quat::from_rotation_arc(Vec3::Y, n);
                scene.shapes.push(shape(
                    ShapeKind::Disk { inner: inner / r },
                    Mat4::from_scale_rotation_translation(Vec3::splat(r), q, centre),
                ));
            }
            "plane" => {
                let n = need(def.normal, "normal")?;
                if n.length_squared() < 1e-12 {
                    return Err(ctx.err(at, &what, "normal is zero"));
                }
                let p = transform.transform_point3(def.point.map(v3).unwrap_or(Vec3::ZERO));
                let nw = (glam::Mat3::from_mat4(transform).inverse().transpose() * n).normalize();
                scene.planes.push(Plane {
                    normal: nw,
                    offset: nw.dot(p),
                    material,
                });
            }
            "polygon" => {
                let verts: Vec<Vec3> = def
                    .vertices
                    .clone()
                    .unwrap_or_default()
                    .into_iter()
                    .map(v3)
                    .collect();
                if verts.len() < 3 {
                    return Err(ctx.err(
                        at,
                        &what,
                        format!("a polygon needs at least 3 vertices, has {}", verts.len()),
                    ));
                }
                // Newell's normal, then an in-plane basis.
                let mut n = Vec3::ZERO;
                for k in 0..verts.len() {
                    let (a, b) = (verts[k], verts[(k + 1) % verts.len()]);
                    n += Vec3::new(
                        (a.y - b.y) * (a.z + b.z),
                        (a.z - b.z) * (a.x + b.x),
                        (a.x - b.x) * (a.y + b.y),
                    );
                }
                if n.length_squared() < 1e-20 {
                    return Err(ctx.err(at, &what, "the vertices are collinear"));
                }
                let n = n.normalize();
                let origin = verts[0];
                let u = (verts[1] - origin).normalize_or_zero();
                let u = if u == Vec3::ZERO {
                    n.any_orthonormal_vector()
                } else {
                    (u - n * u.dot(n)).normalize()
                };
                let w = n.cross(u); // object z axis, so that (x, y, z) = (u, n, w) is right-handed
                let extent = verts
                    .iter()
                    .map(|p| (*p - origin).length())
                    .fold(0.0, f32::max)
                    .max(1e-6);
                let mut rings = Vec::new();
                let holes = def.holes.clone().unwrap_or_default();
                for (ri, ring) in std::iter::once(def.vertices.clone().unwrap_or_default())
                    .chain(holes)
                    .enumerate()
                {
                    if ring.len() < 3 {
                        return Err(ctx.err(
                            at,
                            &what,
                            format!("hole {} needs at least 3 vertices", ri - 1),
                        ));
                    }
                    let mut r2 = Vec::new();
                    for (vi, p) in ring.iter().enumerate() {
                        let d = v3(*p) - origin;
                        if d.dot(n).abs() > 1e-4 * extent {
                            return Err(ctx.err(at, &what, format!("vertex {vi} of ring {ri} is {:.3e} off the polygon's plane (not planar)", d.dot(n).abs())));
                        }
                        r2.push(Vec2::new(d.dot(u), d.dot(w)));
                    }
                    rings.push(r2);
                }
                let local = Mat4::from_cols(
                    u.extend(0.0),
                    n.extend(0.0),
                    w.extend(0.0),
                    origin.extend(1.0),
                );
                let convex = def.convex.unwrap_or(false);
                if convex && rings.len() > 1 {
                    return Err(ctx.err(at, &what, "a convex polygon cannot have holes"));
                }
                scene
                    .shapes
                    .push(shape(ShapeKind::Polygon { rings, convex }, local));
            }
            _ => {
                let rel = def
                    .path
                    .as_ref()
                    .ok_or_else(|| ctx.err(at, &what, "needs 'path'"))?;
                let file_path: PathBuf = path.parent().unwrap_or(Path::new(".")).join(rel);
                let sub = super::gltf::load(&file_path).map_err(|e| ctx.err(at, &what, e))?;
                include_gltf(
                    &mut scene,
                    sub,
                    transform,
                    def.material.as_ref().map(|_| material),
                );
            }
        }
    }
    if scene.triangles.is_empty()
        && scene.spheres.is_empty()
        && scene.shapes.is_empty()
        && scene.planes.is_empty()
    {
        return Err(ctx.err(0, "scene", "has no objects"));
    }
    scene.validate()?;
    Ok(scene)
}

/// Appends a loaded glTF scene under `transform`; its materials are kept
/// unless `material` overrides them; its camera is used when the TOML has none.
fn include_gltf(scene: &mut Scene, sub: Scene, transform: Mat4, material: Option<u32>) {
    let base = scene.materials.len() as u32;
    let nm = glam::Mat3::from_mat4(transform).inverse().transpose();
    let flip = glam::Mat3::from_mat4(transform).determinant() < 0.0;
    for t in sub.triangles {
        let mut p = t.p.map(|p| transform.transform_point3(p));
        let mut n = t.n.map(|n| (nm * n).normalize_or_zero());
        let mut uv = t.uv;
        // Tangents are surface directions: they follow the linear part; a
        // mirroring transform flips the bitangent's handedness.
        let mut tangent = t.tangent.map(|tg| {
            let v = transform
                .transform_vector3(tg.truncate())
                .normalize_or_zero();
            v.extend(if flip { -tg.w } else { tg.w })
        });
        if flip {
            p.swap(1, 2);
            n.swap(1, 2);
            uv.swap(1, 2);
            tangent.swap(1, 2);
        }
        let (mut color, mut uv1) = (t.color, t.uv1);
        if flip {
            color.swap(1, 2);
            uv1.swap(1, 2);
        }
        scene.triangles.push(Triangle {
            p,
            n,
            material: material.unwrap_or(t.material + base),
            uv,
            tangent,
            color,
            uv1,
        });
    }
    let image_base = scene.images.len() as u32;
    scene.images.extend(sub.images);
    scene
        .materials
        .extend(sub.materials.into_iter().map(|mut m| {
            for t in [
                &mut m.base_color_texture,
                &mut m.metallic_roughness_texture,
                &mut m.normal_texture,
                &mut m.emissive_texture,
            ]
            .into_iter()
            .flatten()
            {
                t.image += image_base;
            }
            m
        }));
    for mut l in sub.lights {
        l.position = transform.transform_point3(l.position);
        l.direction = transform.transform_vector3(l.direction).normalize_or_zero();
        scene.lights.push(l);
    }
    if scene.camera.is_none() {
        scene.camera = sub.camera.map(|mut c| {
            c.eye = transform.transform_point3(c.eye);
            c.target = transform.transform_point3(c.target);
            c.up = transform.transform_vector3(c.up);
            c
        });
    }
    scene.warnings.extend(sub.warnings);
}
