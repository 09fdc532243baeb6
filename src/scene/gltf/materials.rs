//! Materials: metallic-roughness with every supported KHR_materials_*
//! extension, specular-glossiness, texture references and transforms, uv
//! slots.

use super::*;

/// glTF textures may name any TEXCOORD_n; the triangles carry two uv
/// slots. The sets a material's textures name get the slots in increasing
/// order (so sets 0 and 1 keep their own), `uv_sets` records which, and each
/// texture's tex_coord becomes its slot. A material whose textures name more
/// than two sets samples the rest from slot 0, with a warning.
pub(super) fn assign_uv_slots(mat: &mut Material, warnings: &mut Vec<String>) {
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

pub(super) fn wrap_mode(w: gltf::texture::WrappingMode) -> Wrap {
    match w {
        gltf::texture::WrappingMode::ClampToEdge => Wrap::Clamp,
        gltf::texture::WrappingMode::MirroredRepeat => Wrap::Mirror,
        gltf::texture::WrappingMode::Repeat => Wrap::Repeat,
    }
}

/// KHR_texture_transform as a 2 x 3 matrix: translation * rotation * scale.
pub(super) fn transform_matrix(offset: [f32; 2], rotation: f32, scale: [f32; 2]) -> [[f32; 3]; 2] {
    let (s, c) = rotation.sin_cos();
    [
        [c * scale[0], s * scale[1], offset[0]],
        [-s * scale[0], c * scale[1], offset[1]],
    ]
}

pub(super) fn texture_ref(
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
pub(super) fn normal_transform(
    n: &gltf::material::NormalTexture<'_>,
) -> Option<([[f32; 3]; 2], Option<u32>)> {
    let v = n.extension_value("KHR_texture_transform")?;
    json_transform(&serde_json::json!({ "extensions": { "KHR_texture_transform": v } }))
}

/// A textureInfo as a TextureRef (sampler, texCoord, KHR_texture_transform).
pub(super) fn info_ref(i: gltf::texture::Info<'_>) -> TextureRef {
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
pub(super) fn apply_spec_gloss(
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
pub(super) fn json_texture_ref(
    doc: &gltf::Document,
    info: Option<&serde_json::Value>,
) -> Option<TextureRef> {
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
pub(super) fn json_transform(info: &serde_json::Value) -> Option<([[f32; 3]; 2], Option<u32>)> {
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
pub(super) fn apply_clearcoat(mat: &mut Material, m: &gltf::Material<'_>, doc: &gltf::Document) {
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
pub(super) fn apply_anisotropy_iridescence(
    mat: &mut Material,
    m: &gltf::Material<'_>,
    doc: &gltf::Document,
) {
    let num = |v: &serde_json::Value, k: &str| v.get(k).and_then(|x| x.as_f64()).map(|x| x as f32);
    if let Some(a) = m.extension_value("KHR_materials_anisotropy") {
        mat.anisotropy.strength = num(a, "anisotropyStrength").unwrap_or(0.0).clamp(0.0, 1.0);
        mat.anisotropy.rotation = num(a, "anisotropyRotation").unwrap_or(0.0);
        mat.anisotropy.texture = json_texture_ref(doc, a.get("anisotropyTexture"));
    }
    if let Some(ir) = m.extension_value("KHR_materials_iridescence") {
        let d = crate::scene::Iridescence::default();
        mat.iridescence = crate::scene::Iridescence {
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

/// KHR_materials_diffuse_transmission, read from its JSON: the factor
/// (times the texture's alpha) and the colour (times the colour texture's
/// rgb), defaults 0 and white.
pub(super) fn apply_diffuse_transmission(
    mat: &mut Material,
    m: &gltf::Material<'_>,
    doc: &gltf::Document,
) {
    let Some(dt) = m.extension_value("KHR_materials_diffuse_transmission") else {
        return;
    };
    let d = crate::scene::DiffuseTransmission::default();
    let c = |i: usize| {
        dt.get("diffuseTransmissionColorFactor")
            .and_then(|v| v.get(i))
            .and_then(|x| x.as_f64())
            .map_or(d.color[i], |x| x as f32)
    };
    mat.diffuse_transmission = crate::scene::DiffuseTransmission {
        factor: dt
            .get("diffuseTransmissionFactor")
            .and_then(|x| x.as_f64())
            .map_or(d.factor, |x| x as f32)
            .clamp(0.0, 1.0),
        color: Vec3::new(c(0), c(1), c(2)),
        texture: json_texture_ref(doc, dt.get("diffuseTransmissionTexture")),
        color_texture: json_texture_ref(doc, dt.get("diffuseTransmissionColorTexture")),
    };
}

pub(super) fn convert_material(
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
        dispersion: 0.0,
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
        scatter_albedo: Vec3::ZERO,
        scatter_anisotropy: 0.0,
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
        diffuse_transmission: Default::default(),
    };
    apply_clearcoat(&mut mat, m, doc);
    apply_diffuse_transmission(&mut mat, m, doc);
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
    if let Some(v) = m.extension_value("KHR_materials_volume_scatter") {
        let g = v
            .get("scatterAnisotropy")
            .and_then(|x| x.as_f64())
            .unwrap_or(0.0) as f32;
        let c = |i: usize| {
            v.get("multiscatterColor")
                .and_then(|a| a.get(i))
                .and_then(|x| x.as_f64())
                .unwrap_or(0.0) as f32
        };
        let ms = Vec3::new(c(0), c(1), c(2));
        if !(ms.is_finite() && g.is_finite()) {
            warnings.push(format!(
                "material '{}': KHR_materials_volume_scatter has a non-finite value; not scattering",
                mat.name
            ));
        } else {
            mat.scatter_anisotropy = g.clamp(-0.99, 0.99);
            mat.scatter_albedo = ms.map(|a| single_scatter_albedo(a, mat.scatter_anisotropy));
            if mat.thin || !mat.attenuation_distance.is_finite() || mat.transmission <= 0.0 {
                warnings.push(format!(
                    "material '{}': KHR_materials_volume_scatter needs a volume (transmission, KHR_materials_volume's thickness and attenuation distance); not scattering",
                    mat.name
                ));
            }
        }
    }
    if let Some(d) = m.extension_value("KHR_materials_dispersion") {
        let dispersion = d.get("dispersion").and_then(|x| x.as_f64()).unwrap_or(0.0) as f32;
        if dispersion.is_finite() && dispersion >= 0.0 {
            mat.dispersion = dispersion;
        } else {
            warnings.push(format!(
                "material '{}': KHR_materials_dispersion's dispersion {dispersion} is not a finite number >= 0; not dispersive",
                mat.name
            ));
        }
    }
    mat
}

impl<'a> Loader<'a> {
    pub(super) fn material_index(&mut self, m: &gltf::Material<'_>) -> u32 {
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
    pub(super) fn emits(&mut self, mesh: &gltf::Mesh<'_>) -> bool {
        mesh.primitives().any(|p| {
            let m = self.material_index(&p.material());
            self.scene.materials[m as usize].is_emissive()
        })
    }
}

/// The single-scattering albedo whose medium's multiple scattering gives the
/// colour `multiscatter` (KHR_materials_volume_scatter, OpenPBR's
/// approximation): the multiscatter albedo is (1 - s)(1 - 0.139 s) /
/// (1 + 1.17 s) with s^2 = (1 - albedo) / (1 - g albedo); this solves the
/// quadratic for s, then for the albedo.
pub(crate) fn single_scatter_albedo(multiscatter: f32, g: f32) -> f32 {
    let a = multiscatter.clamp(0.0, 1.0);
    // 0.139 s^2 - (1.139 + 1.17 a) s + (1 - a) = 0, the root in [0, 1].
    let b = 1.139 + 1.17 * a;
    let s = (b - (b * b - 4.0 * 0.139 * (1.0 - a)).max(0.0).sqrt()) / (2.0 * 0.139);
    let s2 = s * s;
    ((1.0 - s2) / (1.0 - g * s2)).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::single_scatter_albedo;

    /// The inverse of OpenPBR's multiple-scattering albedo, checked against
    /// the forward formula at several albedos and asymmetries.
    #[test]
    fn the_single_scatter_albedo_inverts_the_multiscatter_colour() {
        for g in [-0.5f32, 0.0, 0.3, 0.8] {
            assert_eq!(single_scatter_albedo(0.0, g), 0.0);
            assert!((single_scatter_albedo(1.0, g) - 1.0).abs() < 1e-6);
            for a in [0.05f32, 0.3, 0.6, 0.9, 0.99] {
                let s = ((1.0 - a) / (1.0 - g * a)).sqrt();
                let ms = (1.0 - s) * (1.0 - 0.139 * s) / (1.0 + 1.17 * s);
                let back = single_scatter_albedo(ms, g);
                assert!(
                    (back - a).abs() < 1e-4,
                    "g {g}, albedo {a}: multiscatter {ms}, back {back}"
                );
                // Multiple scattering darkens: the single-scattering albedo
                // is the higher.
                assert!(back >= ms);
            }
        }
    }
}
