//! Specialization: the scene features a pipeline variant is compiled for
//! (SceneFeatures, MaterialFeatures), their specialization constants, and
//! which variants a render needs.

use super::*;

/// Which optional geometry a scene has and which integrator runs: picks the
/// specialization constants (SCENE_HAS_SHAPES, SCENE_HAS_PLANES,
/// INTEGRATOR_PATH, SCENE_HAS_TEXTURES, SCENE_HAS_MASKS, ACCEL_KIND,
/// INTEGRATOR_RADIOSITY, SCENE_HAS_INSTANCES, MATERIAL_FEATURES,
/// SCENE_HAS_ENV_MAP, SCENE_HAS_SPHERES, ROWS_IN_STORAGE, RECORD_AOV) of the pipelines, so
/// scenes without shapes, planes, textures or cut-outs run without that code
/// and each integrator is compiled alone.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct SceneFeatures {
    pub shapes: bool,
    pub planes: bool,
    pub path: bool,
    pub textures: bool,
    pub masks: bool,
    /// The structure traversal walks (ACCEL_KIND).
    pub accel: crate::accel::AccelKind,
    /// The radiosity integrator (INTEGRATOR_RADIOSITY).
    pub radiosity: bool,
    /// A two-level BVH (SCENE_HAS_INSTANCES).
    pub instances: bool,
    /// An environment map (--env; SCENE_HAS_ENV_MAP): without one, the
    /// kernels hold none of its lookups and sampling (the environment is
    /// then a constant background).
    pub env_map: bool,
    /// Spheres (SCENE_HAS_SPHERES).
    pub spheres: bool,
    /// The traversal reads its node and leaf rows from storage buffers
    /// instead of texel buffers (ROWS_IN_STORAGE): the scene's rows are
    /// more than the device's texel buffers hold.
    pub storage_rows: bool,
    /// The BSDF lobes some material of the scene uses (MATERIAL_FEATURES).
    pub materials: MaterialFeatures,
    /// The render records AOVs (RECORD_AOV): without, the kernels hold none
    /// of their writes.
    pub aov: bool,
    /// A medium fills the scene (SCENE_HAS_FOG; the path tracer).
    pub fog: bool,
    /// Caustic photons (SCENE_HAS_CAUSTICS; the path tracer): the kernels
    /// gather them and leave the paths they stand for alone.
    pub caustics: bool,
    /// An emitter is an ellipsoid, cylinder or cone
    /// (SCENE_HAS_CURVED_EMITTERS): the kernels sample their surfaces
    /// (lights.glsl: emitter_point); without, they hold none of that code.
    pub curved_emitters: bool,
    /// The fog's density varies by a grid (SCENE_HAS_FOG_GRID; with fog).
    pub fog_grid: bool,
    /// The megakernel's shadow-ray slots per hit (SHADOW_SLOTS; 0 in every
    /// other kernel): see [`megakernel_shadow_slots`].
    pub shadow_slots: u32,
}

/// The most shadow rays one megakernel hit may hold for the main loop's
/// trace (48 bytes each, per invocation).
pub const MAX_SHADOW_SLOTS: u32 = 64;

/// The megakernel's SHADOW_SLOTS for hits that make at most `per_hit`
/// shadow rays: a power of two (so that scenes with a few lights more or
/// less share a pipeline), or 0 past [`MAX_SHADOW_SLOTS`], where each
/// shadow ray is traced inside shade() as it is made (megakernel.comp says
/// what that costs).
pub fn megakernel_shadow_slots(per_hit: u32) -> u32 {
    let n = per_hit.max(1).next_power_of_two();
    if n <= MAX_SHADOW_SLOTS {
        n
    } else {
        0
    }
}

/// Which parts of the principled BSDF a scene's materials use: the
/// MATERIAL_FEATURES specialization constant (bindings.glsl: MAT_*). The
/// shaders compile only those, so a plain scene's kernels hold no coat,
/// sheen or thin-film code (compile time, and registers), and a scene of
/// Lambertian materials none of the GGX lobes. Every part a material turns
/// on with a non-zero factor is here, and textures only scale factors, so
/// a part that is off is zero everywhere: leaving its code out changes no
/// result. The default (every part) is what kernels without a scene use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MaterialFeatures(pub u32);

impl MaterialFeatures {
    /// Metallic factor above 0.
    pub const METAL: u32 = 1;
    /// Transmission above 0 (glass, thin or solid).
    pub const GLASS: u32 = 2;
    /// A dielectric specular layer (specular factor above 0).
    pub const SPECULAR: u32 = 4;
    /// KHR_materials_clearcoat.
    pub const COAT: u32 = 8;
    /// KHR_materials_sheen.
    pub const SHEEN: u32 = 16;
    /// KHR_materials_iridescence.
    pub const IRIDESCENCE: u32 = 32;
    /// KHR_materials_anisotropy.
    pub const ANISOTROPY: u32 = 64;
    /// KHR_materials_diffuse_transmission.
    pub const DIFFUSE_TRANSMISSION: u32 = 128;
    /// KHR_materials_dispersion on a solid dielectric (the path tracer's
    /// paths take a wavelength there: spectral.glsl).
    pub const DISPERSION: u32 = 256;
    /// A medium that scatters inside a solid dielectric (the path tracer's
    /// medium vertices: medium.glsl).
    pub const SCATTERING: u32 = 512;
    pub const ALL: MaterialFeatures = MaterialFeatures(1023);
    const NAMES: [(u32, &'static str); 10] = [
        (Self::METAL, "metal"),
        (Self::GLASS, "glass"),
        (Self::SPECULAR, "specular"),
        (Self::COAT, "coat"),
        (Self::SHEEN, "sheen"),
        (Self::IRIDESCENCE, "iridescence"),
        (Self::ANISOTROPY, "anisotropy"),
        (Self::DIFFUSE_TRANSMISSION, "translucent"),
        (Self::DISPERSION, "dispersive"),
        (Self::SCATTERING, "scattering"),
    ];

    /// The parts `materials` use (as the device reads them).
    pub fn of(materials: &[GpuMaterial]) -> MaterialFeatures {
        let mut bits = 0;
        for m in materials {
            let f = |u: u32| f32::from_bits(u);
            let (rg, ba) = (unpack_half2(m.sheen[0]), unpack_half2(m.sheen[1]));
            for (on, bit) in [
                (m.params[0] > 0.0, Self::METAL),
                (m.params[3] > 0.0, Self::GLASS),
                (m.specular[3] > 0.0, Self::SPECULAR),
                (f(m.coat[0]) > 0.0, Self::COAT),
                (rg[0] > 0.0 || rg[1] > 0.0 || ba[0] > 0.0, Self::SHEEN),
                (m.flags[3] & MATERIAL_IRIDESCENT != 0, Self::IRIDESCENCE),
                (m.flags[3] & MATERIAL_ANISOTROPIC != 0, Self::ANISOTROPY),
                (
                    unpack_half2(m.dtrans[0])[0] > 0.0,
                    Self::DIFFUSE_TRANSMISSION,
                ),
                (unpack_half2(m.flags[2])[1] > 0.0, Self::DISPERSION),
                (
                    unpack_half2(m.medium[0]) != [0.0; 2] || unpack_half2(m.medium[1])[0] > 0.0,
                    Self::SCATTERING,
                ),
            ] {
                if on {
                    bits |= bit;
                }
            }
        }
        MaterialFeatures(bits)
    }
}

impl Default for MaterialFeatures {
    fn default() -> Self {
        MaterialFeatures::ALL
    }
}

/// The two halves of a packHalf2x16 word, as f32.
pub(super) fn unpack_half2(w: u32) -> [f32; 2] {
    [
        half::f16::from_bits(w as u16).to_f32(),
        half::f16::from_bits((w >> 16) as u16).to_f32(),
    ]
}

/// The name of each specialization constant in the shaders
/// (bindings.glsl), at its constant_id: SceneFeatures::constants gives
/// their values in this order (tests/layout.rs checks the SPIR-V's SpecIds).
pub const SPEC_CONSTANTS: [&str; 18] = [
    "SCENE_HAS_SHAPES",
    "SCENE_HAS_PLANES",
    "INTEGRATOR_PATH",
    "SCENE_HAS_TEXTURES",
    "SCENE_HAS_MASKS",
    "ACCEL_KIND",
    "INTEGRATOR_RADIOSITY",
    "SCENE_HAS_INSTANCES",
    "MATERIAL_FEATURES",
    "SCENE_HAS_ENV_MAP",
    "SCENE_HAS_SPHERES",
    "ROWS_IN_STORAGE",
    "RECORD_AOV",
    "SCENE_HAS_FOG",
    "SCENE_HAS_CAUSTICS",
    "SHADOW_SLOTS",
    "SCENE_HAS_CURVED_EMITTERS",
    "SCENE_HAS_FOG_GRID",
];

/// The pipelines made so far, by kernel and specialization.
pub(crate) type Pipelines = std::collections::HashMap<Variant, std::sync::Arc<ComputePipeline>>;

/// The pipelines made so far, by kernel and module (pipelines::module_hash):
/// variants whose frozen modules are the same words share one.
pub(crate) type Modules =
    std::collections::HashMap<(Kernel, (u64, u64)), std::sync::Arc<ComputePipeline>>;

impl std::fmt::Display for SceneFeatures {
    /// The integrator, the optional geometry, the material parts and the
    /// structure, e.g. `path+textures[metal,coat]/bvh`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // The specialization of kernels that read no scene (denoiser,
        // tables, adaptive sampling).
        if *self == SceneFeatures::default() {
            return write!(f, "any scene");
        }
        let integrator = if self.radiosity {
            "radiosity"
        } else if self.path {
            "path"
        } else {
            "whitted"
        };
        write!(f, "{integrator}")?;
        for (on, name) in [
            (self.spheres, "spheres"),
            (self.shapes, "shapes"),
            (self.planes, "planes"),
            (self.textures, "textures"),
            (self.masks, "masks"),
            (self.instances, "instances"),
            (self.env_map, "env"),
            (self.storage_rows, "storage-rows"),
            (self.aov, "aov"),
            (self.fog, "fog"),
            (self.caustics, "caustics"),
            (self.curved_emitters, "curved-lights"),
            (self.fog_grid, "fog-grid"),
        ] {
            if on {
                write!(f, "+{name}")?;
            }
        }
        if self.materials != MaterialFeatures::ALL {
            let names: Vec<&str> = MaterialFeatures::NAMES
                .iter()
                .filter(|(bit, _)| self.materials.0 & bit != 0)
                .map(|(_, n)| *n)
                .collect();
            let names = if names.is_empty() {
                "lambert".to_string()
            } else {
                names.join(",")
            };
            write!(f, "[{names}]")?;
        }
        write!(f, "/{}", self.accel.name())
    }
}

impl SceneFeatures {
    pub const ALL: SceneFeatures = SceneFeatures {
        shapes: true,
        planes: true,
        path: false,
        textures: true,
        masks: true,
        accel: crate::accel::AccelKind::Bvh,
        radiosity: false,
        instances: false,
        materials: MaterialFeatures::ALL,
        env_map: true,
        spheres: true,
        storage_rows: false,
        aov: true,
        fog: false,
        caustics: false,
        shadow_slots: 0,
        curved_emitters: true,
        fog_grid: false,
    };

    /// The specialization constants, by constant_id: the values of
    /// [`SPEC_CONSTANTS`] in that order.
    pub fn constants(self) -> [u32; 18] {
        [
            self.shapes as u32,
            self.planes as u32,
            self.path as u32,
            self.textures as u32,
            self.masks as u32,
            self.accel.index(),
            self.radiosity as u32,
            self.instances as u32,
            self.materials.0,
            self.env_map as u32,
            self.spheres as u32,
            self.storage_rows as u32,
            self.aov as u32,
            self.fog as u32,
            self.caustics as u32,
            self.shadow_slots,
            self.curved_emitters as u32,
            self.fog_grid as u32,
        ]
    }
}

/// A pipeline: a kernel specialised for a scene's features.
pub type Variant = (Kernel, SceneFeatures);

/// The sample-pass kernels of `arch` for `features` (what one frame
/// dispatches; megakernel.rs and wavefront.rs create these).
pub fn arch_kernels(arch: Arch, naive_appends: bool, features: SceneFeatures) -> Vec<Variant> {
    let kernels: &[Kernel] = match (arch, naive_appends) {
        (Arch::Megakernel, _) => &[Kernel::Megakernel],
        (Arch::Wavefront, naive) => &[
            Kernel::WfGenerate,
            Kernel::WfArgs,
            Kernel::WfExtend,
            if naive {
                Kernel::WfShadeNaive
            } else {
                Kernel::WfShade
            },
            Kernel::WfShadow,
            Kernel::WfAccumulate,
        ],
    };
    kernels.iter().map(|&k| (k, features)).collect()
}

/// Every pipeline a render of `scene` under `opts` uses: the sample-pass
/// kernels, then adaptive sampling, denoising and upscaling where `opts`
/// asks for them (those do not depend on the scene).
pub fn render_pipelines(opts: &RenderOptions, scene: &GpuScene) -> Vec<Variant> {
    let features = opts.features(scene);
    let mut list = arch_kernels(opts.arch, opts.naive_appends, features);
    if features.caustics {
        list.push(photon_variant(features));
    }
    let plain = SceneFeatures::default();
    if opts.adaptive.is_some() {
        list.push((Kernel::Adaptive, plain));
    }
    let neural = opts
        .denoise
        .is_some_and(|d| d.method == super::DenoiseMethod::Neural);
    if neural {
        list.extend(NEURAL_KERNELS.iter().map(|&k| (k, plain)));
    }
    if (opts.denoise.is_some() && !neural) || opts.upscale.is_some() {
        list.extend(DENOISE_KERNELS.iter().map(|&k| (k, plain)));
    }
    if opts.upscale.is_some() {
        list.push((Kernel::Upscale, plain));
    }
    list
}

/// The photon pass's name (timestamps, reports).
pub const PHOTON_PASS: &str = "photons";

/// The photon pass of a render with `features`: the same specialization
/// (geometry, structure, materials) without the AOV writes it never makes,
/// so a render with and without AOVs shares it.
pub(crate) fn photon_variant(features: SceneFeatures) -> Variant {
    (
        Kernel::Photon,
        SceneFeatures {
            aov: false,
            shadow_slots: 0,
            ..features
        },
    )
}

/// The neural denoiser's kernels.
pub(crate) const NEURAL_KERNELS: [Kernel; 4] = [
    Kernel::NeuralConv,
    Kernel::NeuralInput,
    Kernel::NeuralPool,
    Kernel::NeuralOutput,
];

/// The denoiser's kernels, in dispatch order.
pub(crate) const DENOISE_KERNELS: [Kernel; 4] = [
    Kernel::DenoisePrepare,
    Kernel::DenoisePrefilter,
    Kernel::DenoiseAtrous,
    Kernel::DenoiseFinish,
];
