//! The TOML scene format: what glTF cannot say — camera with depth of field,
//! analytic primitives with transforms, punctual and area lights, materials by
//! name — plus glTF files included by relative path with a transform.
//! `tests/scenes/` holds a documented example of every feature; docs/scene-files.md
//! shows how to write one. Unknown keys, keys that do not apply to an object's
//! type, NaN or infinite numbers, negative sizes, polygons with fewer than 3
//! vertices or off their plane are errors naming the object and its line.

use super::{
    Camera, DiffuseTransmission, Lens, Light, LightKind, Material, Plane, Procedural, Scene, Shape,
    ShapeKind, Sphere, Triangle,
};
use crate::error::{Error, Result};
use glam::{EulerRot, Mat4, Quat, Vec2, Vec3};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use toml::Spanned;

mod lights;
mod objects;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    camera: Option<Spanned<CameraDef>>,
    background: Option<[f32; 3]>,
    fog: Option<Spanned<FogDef>>,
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

/// A homogeneous medium filling the scene (Scene::fog).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FogDef {
    /// Extinction per scene unit, one value or per channel.
    sigma_t: Rgb,
    /// Single-scattering albedo (default 1: no absorption).
    albedo: Option<Rgb>,
    /// Henyey-Greenstein asymmetry (default 0: isotropic).
    g: Option<f32>,
    /// The box it fills (both or neither; default: all of space, or the
    /// grid file's box).
    min: Option<[f32; 3]>,
    max: Option<[f32; 3]>,
    /// A density grid (a Mitsuba .vol file, relative to the scene file)
    /// that scales sigma_t over the box.
    grid: Option<String>,
}

/// One number for every channel, or three.
#[derive(Deserialize, Clone, Copy)]
#[serde(untagged)]
enum Rgb {
    Grey(f32),
    Channels([f32; 3]),
}

impl Rgb {
    fn vec3(self) -> Vec3 {
        match self {
            Rgb::Grey(x) => Vec3::splat(x),
            Rgb::Channels(c) => Vec3::from_array(c),
        }
    }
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
    /// Scattering inside a solid dielectric: its medium's single-scattering
    /// albedo (the share of the attenuation that scatters) and
    /// Henyey-Greenstein asymmetry.
    scatter_albedo: Option<[f32; 3]>,
    scatter_anisotropy: Option<f32>,
    /// KHR_materials_dispersion's 20 / Abbe number (0: none; flint glass
    /// about 0.5, crown glass 0.3).
    dispersion: Option<f32>,
    /// Strength of the dielectric specular layer (0: pure Lambert).
    specular: Option<f32>,
    /// A transmissive sheet without volume (no bending), not a solid.
    thin: Option<bool>,
    /// The share of the diffuse base's scattering that leaves through the
    /// surface (KHR_materials_diffuse_transmission), and its colour.
    diffuse_transmission: Option<f32>,
    diffuse_transmission_color: Option<[f32; 3]>,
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
    /// Refuses a NaN or infinite number anywhere in `table`.
    fn check_finite(&self, offset: usize, what: &str, table: &toml::Table) -> Result<()> {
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
                return Err(self.err(offset, what, format!("'{k}' is not a finite number")));
            }
        }
        Ok(())
    }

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

/// The files loading the TOML scene at `path` reads: the file, then each
/// included glTF file and the files it reads (each once).
pub fn files(path: &Path) -> Result<Vec<PathBuf>> {
    let source = std::fs::read_to_string(path).map_err(|e| Error::Io {
        path: path.to_path_buf(),
        source: e,
    })?;
    let ctx = Ctx {
        path,
        source: &source,
    };
    let file: File = toml::from_str(&source).map_err(|e| {
        let at = e.span().map(|s| s.start).unwrap_or(0);
        ctx.err(at, "invalid scene file", e.message())
    })?;
    let base = path.parent().unwrap_or(Path::new("."));
    let mut out = vec![path.to_path_buf()];
    if let Some(rel) = file.fog.as_ref().and_then(|f| f.get_ref().grid.as_ref()) {
        out.push(base.join(rel));
    }
    for o in &file.objects {
        if let (Some(rel), "gltf") = (o.get_ref().path.as_ref(), o.get_ref().kind.as_str()) {
            for f in super::gltf::files(&base.join(rel))? {
                if !out.contains(&f) {
                    out.push(f);
                }
            }
        }
    }
    Ok(out)
}

/// Parses TOML scene text; `path` names it in errors and anchors relative paths.
pub fn from_str(source: &str, path: &Path) -> Result<Scene> {
    let ctx = Ctx { path, source };
    let file: File = toml::from_str(source).map_err(|e| {
        let at = e.span().map(|s| s.start).unwrap_or(0);
        ctx.err(at, "invalid scene file", e.message())
    })?;
    // The raw tables, to check which keys each entry sets.
    let raw: toml::Table =
        toml::from_str(source).map_err(|e| ctx.err(0, "invalid scene file", e.message()))?;
    if let Some(t) = raw.get("camera").and_then(|v| v.as_table()) {
        let at = file.camera.as_ref().map(|c| c.span().start).unwrap_or(0);
        ctx.check_finite(at, "camera", t)?;
    }
    let mut b = Builder {
        ctx: &ctx,
        scene: Scene {
            name: path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
            background: file.background.map(v3).unwrap_or(Vec3::ZERO),
            ..Scene::default()
        },
        material_index: BTreeMap::new(),
        default_material: None,
    };
    if !b.scene.background.is_finite() {
        return Err(ctx.err(0, "background", "not finite"));
    }
    if let Some(f) = &file.fog {
        let d = f.get_ref();
        let fog = super::Fog {
            sigma_t: d.sigma_t.vec3(),
            albedo: d.albedo.map_or(Vec3::ONE, Rgb::vec3),
            g: d.g.unwrap_or(0.0),
            bounds: match (d.min, d.max) {
                (Some(lo), Some(hi)) => Some((v3(lo), v3(hi))),
                (None, None) => None,
                _ => {
                    return Err(ctx.err(f.span().start, "fog", "give both min and max, or neither"))
                }
            },
            density: None,
        };
        let mut fog = fog;
        if let Some(rel) = &d.grid {
            let base = path.parent().unwrap_or(Path::new("."));
            let grid = super::grid::DensityGrid::read_vol(&base.join(rel))
                .map_err(|e| ctx.err(f.span().start, "fog: grid", e))?;
            if fog.bounds.is_none() {
                fog.bounds = grid.file_bounds;
            }
            fog.density = Some(std::sync::Arc::new(grid));
        }
        fog.check()
            .map_err(|e| ctx.err(f.span().start, "fog", &e))?;
        b.scene.fog = Some(fog);
    }
    if let Some(c) = &file.camera {
        let (camera, lens) = camera(&ctx, c)?;
        b.scene.camera = Some(camera);
        b.scene.lens = lens;
    }
    for (name, m) in &file.materials {
        let raw_t = raw
            .get("materials")
            .and_then(|v| v.get(name))
            .and_then(|v| v.as_table());
        if let Some(t) = raw_t {
            ctx.check_finite(m.span().start, &format!("material '{name}'"), t)?;
        }
        let mat = material(&ctx, m.span().start, name, m.get_ref())?;
        b.scene.materials.push(mat);
        let index = (b.scene.materials.len() - 1) as u32;
        b.material_index.insert(name.clone(), index);
    }
    let raw_lights = raw_list(&raw, "lights");
    for (i, l) in file.lights.iter().enumerate() {
        let raw_t = raw_lights.get(i).cloned().unwrap_or_default();
        b.light(i, l, &raw_t)?;
    }
    let raw_objects = raw_list(&raw, "objects");
    for (i, o) in file.objects.iter().enumerate() {
        let raw_t = raw_objects.get(i).cloned().unwrap_or_default();
        b.object(i, o, &raw_t)?;
    }
    let scene = b.scene;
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

/// The raw tables of the array `name` (lights, objects), in order.
fn raw_list(raw: &toml::Table, name: &str) -> Vec<toml::Table> {
    raw.get(name)
        .and_then(|v| v.as_array())
        .map(|a| a.iter().filter_map(|v| v.as_table().cloned()).collect())
        .unwrap_or_default()
}

/// The scene as it is read, and what the sections after the materials
/// refer to.
struct Builder<'a> {
    ctx: &'a Ctx<'a>,
    scene: Scene,
    /// Material names to indices.
    material_index: BTreeMap<String, u32>,
    /// The grey material of objects that name none, made on first use.
    default_material: Option<u32>,
}

/// The [camera] table: the camera and its thin lens.
fn camera(ctx: &Ctx<'_>, c: &Spanned<CameraDef>) -> Result<(Camera, Lens)> {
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
    let lens = Lens {
        radius: aperture * 0.5,
        focus_distance: focus,
    };
    Ok((camera, lens))
}

/// One [materials.NAME] table, its values checked.
fn material(ctx: &Ctx<'_>, at: usize, name: &str, m: &MaterialDef) -> Result<Material> {
    let what = format!("material '{name}'");
    let err = |detail: String| ctx.err(at, &what, detail);
    let unit = |x: Option<f32>, d: f32, key: &str| -> Result<f32> {
        let v = x.unwrap_or(d);
        if !(0.0..=1.0).contains(&v) {
            return Err(err(format!("{key} = {v} is outside [0, 1]")));
        }
        Ok(v)
    };
    let base = m.base_color.map(v3).unwrap_or(Vec3::splat(0.8));
    let emission = m.emission.map(v3).unwrap_or(Vec3::ZERO) * m.emission_strength.unwrap_or(1.0);
    if base.min_element() < 0.0 || emission.min_element() < 0.0 {
        return Err(err("colours must not be negative".into()));
    }
    let ior = m.ior.unwrap_or(1.5);
    if ior < 1.0 {
        return Err(err(format!("ior = {ior} must be >= 1")));
    }
    let dispersion = m.dispersion.unwrap_or(0.0);
    if dispersion < 0.0 {
        return Err(err(format!("dispersion = {dispersion} must be >= 0")));
    }
    let base_color = base.extend(unit(m.alpha, 1.0, "alpha")?);
    let metallic = unit(m.metallic, 0.0, "metallic")?;
    let roughness = unit(m.roughness, 1.0, "roughness")?;
    let transmission = unit(m.transmission, 0.0, "transmission")?;
    let specular = unit(m.specular, 1.0, "specular")?;
    let diffuse_transmission = DiffuseTransmission {
        factor: unit(m.diffuse_transmission, 0.0, "diffuse_transmission")?,
        color: m.diffuse_transmission_color.map(v3).unwrap_or(Vec3::ONE),
        ..Default::default()
    };
    let dtc = diffuse_transmission.color;
    if dtc.min_element() < 0.0 || dtc.max_element() > 1.0 {
        return Err(err(
            "diffuse_transmission_color components must be in [0, 1]".into(),
        ));
    }
    let attenuation_color = m.attenuation_color.map(v3).unwrap_or(Vec3::ONE);
    if attenuation_color.min_element() <= 0.0 || attenuation_color.max_element() > 1.0 {
        return Err(err("attenuation_color components must be in (0, 1]".into()));
    }
    let attenuation_distance = match m.attenuation_distance {
        Some(d) if d <= 0.0 => return Err(err(format!("attenuation_distance = {d} must be > 0"))),
        Some(d) => d,
        None => f32::INFINITY,
    };
    let scatter_albedo = m.scatter_albedo.map(v3).unwrap_or(Vec3::ZERO);
    if scatter_albedo.min_element() < 0.0 || scatter_albedo.max_element() > 1.0 {
        return Err(err("scatter_albedo components must be in [0, 1]".into()));
    }
    let scatter_anisotropy = m.scatter_anisotropy.unwrap_or(0.0);
    if scatter_anisotropy.abs() >= 1.0 {
        return Err(err(format!(
            "scatter_anisotropy = {scatter_anisotropy} must be inside (-1, 1)"
        )));
    }
    if scatter_albedo.max_element() > 0.0
        && (transmission <= 0.0 || m.thin.unwrap_or(false) || !attenuation_distance.is_finite())
    {
        return Err(err(
            "scatter_albedo needs a solid that light enters: transmission > 0, not thin, and an attenuation_distance (the medium's extinction)".into(),
        ));
    }
    let alpha_cutoff = m
        .alpha_cutoff
        .map(|c| unit(Some(c), 0.5, "alpha_cutoff"))
        .transpose()?;
    let procedural = match m.marble_octaves {
        Some(o) if o > 64 => return Err(err("marble_octaves must be <= 64".into())),
        Some(o) => Procedural::Marble { octaves: o },
        None => Procedural::None,
    };
    Ok(Material {
        name: name.to_string(),
        base_color,
        emission,
        metallic,
        roughness,
        ior,
        dispersion,
        transmission,
        specular,
        thin: m.thin.unwrap_or(false),
        attenuation_color,
        attenuation_distance,
        scatter_albedo,
        scatter_anisotropy,
        alpha_cutoff,
        double_sided: m.double_sided.unwrap_or(true),
        procedural,
        specular_color: Vec3::ONE,
        diffuse_transmission,
        ..Material::diffuse(name, base)
    })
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
