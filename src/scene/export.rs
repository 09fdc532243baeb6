//! A scene as JSON for other renderers (the reference comparison in
//! tests/reference/ builds a Mitsuba 3 scene from it): the camera, the
//! triangle meshes grouped by material, spheres, lights and materials, in
//! scene units and linear rgb, with the base colour textures (their images
//! as base64 RGBA8, the triangles' first uv set). Shapes, planes and the
//! other texture slots are not exported (counted in `unexported_shapes` and
//! each material's `other_textures`). An
//! instanced scene is exported flattened (`Scene::flattened` first: its
//! mesh triangles are in object space).

use super::{LightKind, Scene};
use serde_json::{json, Value};

pub fn to_json(scene: &Scene) -> Value {
    let cam = scene.camera_or_default();
    let v3 = |v: glam::Vec3| json!([v.x, v.y, v.z]);
    let materials: Vec<Value> = scene
        .materials
        .iter()
        .enumerate()
        .map(|(i, m)| {
            let mine = || scene.triangles.iter().filter(|t| t.material as usize == i);
            let tris: Vec<Value> = mine()
                .map(|t| json!([v3(t.p[0]), v3(t.p[1]), v3(t.p[2])]))
                .collect();
            // TEXCOORD slot 0 per corner, beside the triangles.
            let uvs: Vec<Value> = mine()
                .map(|t| json!(t.uv.map(|uv| [uv.x, uv.y])))
                .collect();
            let texture = m.base_color_texture.as_ref().map(|t| {
                json!({
                    "image": t.image,
                    "nearest": t.nearest,
                    "wrap": t.wrap.map(|w| format!("{w:?}").to_lowercase()),
                    "transform": t.transform,
                    "tex_coord": t.tex_coord,
                })
            });
            json!({
                "name": m.name,
                "base_color": [m.base_color.x, m.base_color.y, m.base_color.z],
                "alpha": m.base_color.w,
                "emission": v3(m.emission),
                "metallic": m.metallic,
                "roughness": m.roughness,
                "ior": m.ior,
                "dispersion": m.dispersion,
                "thin": m.thin,
                // The medium inside a solid (None: clear): its extinction
                // per unit and single-scattering albedo.
                "medium": (!m.thin && m.transmission > 0.0 && m.attenuation_distance.is_finite()).then(|| {
                    json!({
                        "sigma_t": v3(m.extinction()),
                        "albedo": v3(if m.scatters_inside() { m.scatter_albedo } else { glam::Vec3::ZERO }),
                        "g": m.scatter_anisotropy,
                    })
                }),
                "transmission": m.transmission,
                "specular": m.specular,
                "diffuse_transmission": m.diffuse_transmission.factor,
                "diffuse_transmission_color": v3(m.diffuse_transmission.color),
                "double_sided": m.double_sided,
                "triangles": tris,
                "uvs": uvs,
                "base_color_texture": texture,
                "other_textures": m.texture_slots().iter().skip(1).filter(|t| t.0.is_some()).count(),
            })
        })
        .collect();
    let spheres: Vec<Value> = scene
        .spheres
        .iter()
        .map(|s| json!({"center": v3(s.center), "radius": s.radius, "material": s.material}))
        .collect();
    let lights: Vec<Value> = scene
        .lights
        .iter()
        .map(|l| {
            let kind = match l.kind {
                LightKind::Point => "point",
                LightKind::Spot { .. } => "spot",
                LightKind::Directional => "directional",
            };
            json!({"type": kind, "position": v3(l.position), "direction": v3(l.direction),
                   "intensity": v3(l.intensity)})
        })
        .collect();
    json!({
        "name": scene.name,
        "camera": {
            "eye": v3(cam.eye),
            "target": v3(cam.target),
            "up": v3(cam.up),
            "yfov_degrees": cam.yfov.to_degrees(),
            "aspect": cam.aspect,
        },
        "background": v3(scene.background),
        "materials": materials,
        "spheres": spheres,
        "images": scene.images.iter().map(|img| {
            use base64::Engine;
            json!({
                "name": img.name,
                "width": img.width,
                "height": img.height,
                // sRGB-encoded RGBA8 rows, top first.
                "rgba8_base64": base64::engine::general_purpose::STANDARD.encode(&img.rgba8),
            })
        }).collect::<Vec<_>>(),
        "lights": lights,
        "unexported_shapes": scene.shapes.len() + scene.planes.len(),
    })
}
