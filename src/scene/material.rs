//! Materials: the principled BSDF's parameters with every glTF extension
//! vkwave reads (clearcoat, sheen, anisotropy, iridescence, specular,
//! transmission, diffuse transmission, volume), texture references,
//! images, procedural marble.

use super::*;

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
    /// KHR_materials_dispersion: 20 / the Abbe number V_d (0: the IOR is
    /// the same at every wavelength). The path tracer refracts each path at
    /// one wavelength, with n(lambda) = ior + (ior - 1) dispersion / 20
    /// (523655 / lambda^2 - 1.5168), lambda in nm (shaders/common/spectral.glsl).
    pub dispersion: f32,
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
    /// Scattering inside a solid dielectric: the single-scattering albedo
    /// of its medium (0: the attenuation only absorbs, as
    /// KHR_materials_volume has it; above 0 that share of the extinction
    /// the attenuation gives scatters instead, with a Henyey-Greenstein
    /// phase function of asymmetry `scatter_anisotropy`). glTF:
    /// KHR_materials_volume_scatter (its multiscatter colour converted);
    /// the path tracer scatters, the other integrators absorb.
    pub scatter_albedo: Vec3,
    pub scatter_anisotropy: f32,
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
    /// KHR_materials_diffuse_transmission (factor 0: none).
    pub diffuse_transmission: DiffuseTransmission,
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

/// KHR_materials_diffuse_transmission: the share `factor` of the light
/// that the dielectric base scatters diffusely leaves through the surface
/// to the other side instead of back (a Lambertian transmission lobe of
/// colour `color`, the reflected one keeping the base colour): leaves,
/// paper, lamp shades, wax. The texture's alpha multiplies the factor, the
/// colour texture's rgb (sRGB) the colour. Metal and specular transmission
/// take their shares first, as the extension says.
#[derive(Clone, Debug, PartialEq)]
pub struct DiffuseTransmission {
    pub factor: f32,
    pub color: Vec3,
    pub texture: Option<TextureRef>,
    pub color_texture: Option<TextureRef>,
}

impl Default for DiffuseTransmission {
    fn default() -> DiffuseTransmission {
        DiffuseTransmission {
            factor: 0.0,
            color: Vec3::ONE,
            texture: None,
            color_texture: None,
        }
    }
}

/// How many texture slots a material has (Material::texture_slots).
pub const MATERIAL_TEXTURE_SLOTS: usize = 17;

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
            $($borrow)+ $m.diffuse_transmission.texture,
            $($borrow)+ $m.diffuse_transmission.color_texture,
        ]
    };
}

/// Which slots hold sRGB colour (base colour, emissive, sheen colour,
/// specular colour, diffuse transmission colour); the rest are linear.
const SLOT_SRGB: [bool; MATERIAL_TEXTURE_SLOTS] = [
    true, false, false, true, false, false, true, false, false, true, false, false, false, false,
    false, false, true,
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
            dispersion: 0.0,
            transmission: 0.0,
            specular: 1.0,
            specular_color: Vec3::ONE,
            thin: false,
            unlit: false,
            alpha_blend: false,
            attenuation_color: Vec3::ONE,
            attenuation_distance: f32::INFINITY,
            scatter_albedo: Vec3::ZERO,
            scatter_anisotropy: 0.0,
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
            diffuse_transmission: DiffuseTransmission::default(),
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

    /// The extinction per unit length inside the material's volume
    /// (KHR_materials_volume: exp(-sigma d) is the attenuation colour at the
    /// attenuation distance); 0 without an attenuation. Beer-Lambert
    /// absorption, or the scattering medium's sigma_t.
    pub fn extinction(&self) -> Vec3 {
        if self.attenuation_distance.is_finite() {
            -self.attenuation_color.max(Vec3::splat(1e-6)).map(f32::ln) / self.attenuation_distance
        } else {
            Vec3::ZERO
        }
    }

    /// Whether light scatters inside this material's volume (a solid
    /// dielectric with attenuation and a scattering albedo).
    pub fn scatters_inside(&self) -> bool {
        self.transmission > 0.0
            && !self.thin
            && self.attenuation_distance.is_finite()
            && self.scatter_albedo.max_element() > 0.0
    }

    pub fn is_emissive(&self) -> bool {
        self.emission.max_element() > 0.0
    }
}
