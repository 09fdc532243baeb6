//! Rendering on the GPU: the [`Renderer`] owns the device context, the shared
//! descriptor layout and every pipeline (each created once, on first use);
//! [`GpuScene`] holds a scene's uploaded buffers. Architectures differ only in
//! which kernels they dispatch (`megakernel.rs`, `wavefront.rs`), all of them
//! over the same `shaders/common`, inside one batch / sample-pass loop
//! (`batches.rs`).

mod adaptive;
mod batches;
pub mod bindings;
mod denoise;
mod megakernel;
mod radiosity;
mod scene_upload;
mod upscale;
mod wavefront;

pub use adaptive::{AdaptiveOptions, DEFAULT_MAX_MIN_SPP};
pub use denoise::{DenoiseOptions, Denoised, DENOISE_PASSES, MAX_DENOISE_ITERATIONS};
pub use radiosity::{SELECT_PASS as RADIOSITY_SELECT_PASS, SHOOT_PASS as RADIOSITY_SHOOT_PASS};
pub use scene_upload::{check_limits, GpuScene};
pub use upscale::{GUIDE_PREFIX, MAX_GUIDE_SPP, UPSCALE_FACTORS, UPSCALE_PASS};
pub use wavefront::{Plan as WavefrontPlan, QUEUE_FACTOR};

/// The wavefront batch and queue sizes for an image on a device (one shadow
/// ray per hit), as `render` would choose them.
pub fn wavefront_plan(
    info: &crate::vk::DeviceInfo,
    width: u32,
    height: u32,
    shadow_per_hit: u32,
    budget: u64,
) -> Result<WavefrontPlan> {
    wavefront::plan(info, width, height, shadow_per_hit, budget, None)
}

use crate::error::{Error, Result};
use crate::film::{Aovs, Film};
use crate::gpu_types::*;
use crate::scene::env::EnvMap;
use crate::vk::command::PassTime;
use crate::vk::{
    Buffer, CommandContext, ComputePipeline, DescriptorSet, DescriptorSetLayout, Device,
};
use ash::vk;
use bindings::Binding;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Every compute kernel, one per shader variant of `build.rs`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Kernel {
    Megakernel,
    WfGenerate,
    WfArgs,
    WfExtend,
    WfShade,
    WfShadeNaive,
    WfShadow,
    WfAccumulate,
    TraceClosest,
    TraceAny,
    TraceClosestGeometric,
    MisuseProbe,
    BsdfProbe,
    GgxAlbedo,
    Adaptive,
    Upscale,
    RadiositySelect,
    RadiosityShoot,
    DenoisePrepare,
    DenoisePrefilter,
    DenoiseAtrous,
    DenoiseFinish,
}

impl Kernel {
    pub const ALL: [Kernel; 22] = [
        Kernel::Megakernel,
        Kernel::WfGenerate,
        Kernel::WfArgs,
        Kernel::WfExtend,
        Kernel::WfShade,
        Kernel::WfShadeNaive,
        Kernel::WfShadow,
        Kernel::WfAccumulate,
        Kernel::TraceClosest,
        Kernel::TraceAny,
        Kernel::TraceClosestGeometric,
        Kernel::MisuseProbe,
        Kernel::BsdfProbe,
        Kernel::GgxAlbedo,
        Kernel::Adaptive,
        Kernel::Upscale,
        Kernel::RadiositySelect,
        Kernel::RadiosityShoot,
        Kernel::DenoisePrepare,
        Kernel::DenoisePrefilter,
        Kernel::DenoiseAtrous,
        Kernel::DenoiseFinish,
    ];

    /// A rough rank of cold compile cost (from `vkwave warmup --cold`),
    /// for starting the longest compiles first.
    fn compile_weight(self) -> u32 {
        match self {
            Kernel::Megakernel => 4,
            Kernel::WfShade | Kernel::WfShadeNaive | Kernel::BsdfProbe => 3,
            Kernel::RadiosityShoot => 2,
            Kernel::WfExtend
            | Kernel::WfShadow
            | Kernel::TraceClosest
            | Kernel::TraceAny
            | Kernel::TraceClosestGeometric => 1,
            _ => 0,
        }
    }

    /// The pass name: debug label, timestamp scope and error reports.
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Megakernel => "megakernel",
            Kernel::WfGenerate => "generate",
            Kernel::WfArgs => "indirect args",
            Kernel::WfExtend => "extend",
            Kernel::WfShade => "shade",
            Kernel::WfShadeNaive => "shade (naive appends)",
            Kernel::WfShadow => "shadow",
            Kernel::WfAccumulate => "accumulate",
            Kernel::TraceClosest => "trace closest",
            Kernel::TraceAny => "trace any",
            Kernel::TraceClosestGeometric => "trace closest (geometric sphere test)",
            Kernel::MisuseProbe => "misuse probe",
            Kernel::BsdfProbe => "bsdf probe",
            Kernel::GgxAlbedo => "ggx albedo table",
            Kernel::Adaptive => "adaptive",
            Kernel::Upscale => upscale::UPSCALE_PASS,
            Kernel::RadiositySelect => radiosity::SELECT_PASS,
            Kernel::RadiosityShoot => radiosity::SHOOT_PASS,
            Kernel::DenoisePrepare => denoise::PREPARE,
            Kernel::DenoisePrefilter => denoise::PREFILTER,
            Kernel::DenoiseAtrous => denoise::ATROUS,
            Kernel::DenoiseFinish => denoise::FINISH,
        }
    }

    /// The kernel's SPIR-V (build.rs).
    pub fn spirv(self) -> &'static [u8] {
        use crate::shaders::*;
        match self {
            Kernel::Megakernel => MEGAKERNEL,
            Kernel::WfGenerate => WF_GENERATE,
            Kernel::WfArgs => WF_ARGS,
            Kernel::WfExtend => WF_EXTEND,
            Kernel::WfShade => WF_SHADE,
            Kernel::WfShadeNaive => WF_SHADE_NAIVE,
            Kernel::WfShadow => WF_SHADOW,
            Kernel::WfAccumulate => WF_ACCUMULATE,
            Kernel::TraceClosest => TRACE_CLOSEST,
            Kernel::TraceAny => TRACE_ANY,
            Kernel::TraceClosestGeometric => TRACE_CLOSEST_GEOMETRIC,
            Kernel::MisuseProbe => MISUSE_PROBE,
            Kernel::BsdfProbe => BSDF_PROBE,
            Kernel::GgxAlbedo => GGX_ALBEDO,
            Kernel::Adaptive => ADAPTIVE,
            Kernel::Upscale => UPSCALE,
            Kernel::RadiositySelect => RADIOSITY_SELECT,
            Kernel::RadiosityShoot => RADIOSITY_SHOOT,
            Kernel::DenoisePrepare => DENOISE_PREPARE,
            Kernel::DenoisePrefilter => DENOISE_PREFILTER,
            Kernel::DenoiseAtrous => DENOISE_ATROUS,
            Kernel::DenoiseFinish => DENOISE_FINISH,
        }
    }
}

/// How a frame's work is split into dispatches. Both run the same integrator
/// from `shaders/common` and make the same image for the same seed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Arch {
    /// One dispatch per sample pass: each invocation walks its pixel's ray
    /// tree with a small stack, tracing shadow rays inline.
    Megakernel,
    /// Passes per depth (generate, extend, shade, shadow) over GPU queues of
    /// shadow, reflected and refracted rays, with indirect dispatches.
    Wavefront,
}

impl Arch {
    /// The default for an integrator on a device, from the benchmark on
    /// lavapipe (docs/benchmark.md): the path tracer's paths diverge from the first
    /// bounce, and the wavefront's compaction makes it 20-34% faster on every
    /// scene; Whitted's shallow, coherent ray trees gain little from it, and
    /// on a CPU device the queue traffic between passes costs about what the
    /// traversal does, so the megakernel is faster there on small scenes
    /// (0.95-1.6x). No GPU has been measured yet, so every device gets the
    /// measured winner.
    pub fn default_for(info: &crate::vk::DeviceInfo, integrator: Integrator) -> Arch {
        let _ = info;
        match integrator {
            Integrator::Path => Arch::Wavefront,
            Integrator::Whitted | Integrator::Radiosity => Arch::Megakernel,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Arch::Megakernel => "megakernel",
            Arch::Wavefront => "wavefront",
        }
    }
}

/// Which optional geometry a scene has and which integrator runs: picks the
/// specialization constants (SCENE_HAS_SHAPES, SCENE_HAS_PLANES,
/// INTEGRATOR_PATH, SCENE_HAS_TEXTURES, SCENE_HAS_MASKS, ACCEL_KIND,
/// INTEGRATOR_RADIOSITY) of the pipelines, so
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
    /// The BSDF lobes some material of the scene uses (MATERIAL_FEATURES).
    pub materials: MaterialFeatures,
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
    pub const ALL: MaterialFeatures = MaterialFeatures(127);
    const NAMES: [(u32, &'static str); 7] = [
        (Self::METAL, "metal"),
        (Self::GLASS, "glass"),
        (Self::SPECULAR, "specular"),
        (Self::COAT, "coat"),
        (Self::SHEEN, "sheen"),
        (Self::IRIDESCENCE, "iridescence"),
        (Self::ANISOTROPY, "anisotropy"),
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
fn unpack_half2(w: u32) -> [f32; 2] {
    [
        half::f16::from_bits(w as u16).to_f32(),
        half::f16::from_bits((w >> 16) as u16).to_f32(),
    ]
}

/// The name of each specialization constant in the shaders
/// (bindings.glsl), at its constant_id: SceneFeatures::constants gives
/// their values in this order (tests/layout.rs checks the SPIR-V's SpecIds).
pub const SPEC_CONSTANTS: [&str; 9] = [
    "SCENE_HAS_SHAPES",
    "SCENE_HAS_PLANES",
    "INTEGRATOR_PATH",
    "SCENE_HAS_TEXTURES",
    "SCENE_HAS_MASKS",
    "ACCEL_KIND",
    "INTEGRATOR_RADIOSITY",
    "SCENE_HAS_INSTANCES",
    "MATERIAL_FEATURES",
];

/// The pipelines made so far, by kernel and specialization.
pub(crate) type Pipelines = std::collections::HashMap<Variant, ComputePipeline>;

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
            (self.shapes, "shapes"),
            (self.planes, "planes"),
            (self.textures, "textures"),
            (self.masks, "masks"),
            (self.instances, "instances"),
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
    };

    /// The specialization constants, by constant_id: the values of
    /// [`SPEC_CONSTANTS`] in that order.
    pub fn constants(self) -> [u32; 9] {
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
    let mut list = arch_kernels(opts.arch, opts.naive_appends, opts.features(scene));
    let plain = SceneFeatures::default();
    if opts.adaptive.is_some() {
        list.push((Kernel::Adaptive, plain));
    }
    if opts.denoise.is_some() || opts.upscale.is_some() {
        list.extend(DENOISE_KERNELS.iter().map(|&k| (k, plain)));
    }
    if opts.upscale.is_some() {
        list.push((Kernel::Upscale, plain));
    }
    list
}

/// The denoiser's kernels, in dispatch order.
pub(crate) const DENOISE_KERNELS: [Kernel; 4] = [
    Kernel::DenoisePrepare,
    Kernel::DenoisePrefilter,
    Kernel::DenoiseAtrous,
    Kernel::DenoiseFinish,
];

/// Renderer::set_compile_hook's callback.
type CompileHook = Box<dyn FnMut(&CompileProgress) + Send>;

/// What [`Renderer::prepare`] reports before each pipeline it compiles, and
/// once more when all are done (`done == total`, `variant` the last one).
pub struct CompileProgress {
    /// The pipeline about to be compiled.
    pub variant: Variant,
    /// Pipelines already compiled in this call, and how many it will compile.
    pub done: usize,
    pub total: usize,
    /// Since the call began.
    pub elapsed: Duration,
}

/// The light transport algorithm (`--integrator`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Integrator {
    /// Classic Whitted ray tracing: direct light with shadow rays, ideal
    /// mirror reflection and dielectric refraction.
    Whitted,
    /// Unidirectional path tracing: next-event estimation with multiple
    /// importance sampling, GGX materials, Russian roulette.
    Path,
    /// Progressive-refinement radiosity: diffuse inter-reflection solved
    /// per surface element on the device (Renderer::solve_radiosity), shown
    /// by camera rays with Gouraud interpolation.
    Radiosity,
}

impl Integrator {
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Whitted => "whitted",
            Integrator::Path => "path",
            Integrator::Radiosity => "radiosity",
        }
    }
}

/// The default ray tree depth limit.
pub const DEFAULT_MAX_DEPTH: u32 = 8;

#[derive(Clone, Debug)]
pub struct RenderOptions {
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    pub seed: u32,
    pub arch: Arch,
    pub integrator: Integrator,
    /// Overrides the scene's background radiance (linear rgb).
    pub background: Option<glam::Vec3>,
    /// An environment map (replaces the background radiance).
    pub env: Option<Arc<EnvMap>>,
    /// Record first-hit AOVs (albedo, shading normal, distance).
    pub aov: bool,
    /// Stop taking samples when this much time has passed (`spp` is then the
    /// most a pixel gets); with several batches each gets an equal share of
    /// what is left when it starts.
    pub time_limit: Option<Duration>,
    /// Hand the image so far to the progress callback every this many
    /// samples (Progress::snapshot).
    pub checkpoint_every: Option<u32>,
    /// Ray tree depth limit, 1..=MAX_DEPTH_LIMIT (1: camera rays only).
    pub max_depth: u32,
    /// Caps the rows per batch (tests use it to force several batches).
    pub max_batch_rows: Option<u32>,
    /// Wavefront memory budget for queues and per-pixel buffers, in bytes.
    pub wave_bytes: u64,
    /// Wavefront: one global atomic per queued item instead of one per subgroup.
    pub naive_appends: bool,
    /// Wavefront: caps the shadow queue (tests use it to force overflows).
    pub shadow_queue_items: Option<u32>,
    /// Per-sample radiance clamp (`--clamp`): a sample whose largest channel
    /// is above this is scaled down to it. Removes fireflies, loses energy
    /// (biased); None: off.
    pub clamp: Option<f32>,
    /// Denoise the finished image on the device (RenderReport::denoised; the
    /// AOVs it needs are recorded whether or not `aov` asks for them).
    pub denoise: Option<DenoiseOptions>,
    /// Adaptive sampling: converged pixels stop before `spp` (the film's
    /// per-pixel sample count is the spp map; the moments it needs are
    /// recorded whether or not `aov` asks for AOVs).
    pub adaptive: Option<AdaptiveOptions>,
    /// Guided upscaling by this factor (2 or 4): paths at 1/factor of the
    /// width and height, a full-resolution guide pass, joint-bilateral
    /// upsampling (render/upscale.rs).
    pub upscale: Option<u32>,
    /// The guide pass of upscaling: camera rays record their first hit's
    /// AOVs and what they see emitted, and go no further.
    pub guide_only: bool,
    /// Render only rows first .. first + count of the image (a tile,
    /// farm::Tile); the film keeps the whole image's size, its other rows
    /// black. The pixels are those a whole render makes, bit for bit.
    pub tile_rows: Option<(u32, u32)>,
}

impl RenderOptions {
    /// The pipeline specialization for rendering `scene` with these options.
    pub fn features(&self, scene: &GpuScene) -> SceneFeatures {
        SceneFeatures {
            path: self.integrator == Integrator::Path,
            radiosity: self.integrator == Integrator::Radiosity,
            ..scene.features()
        }
    }

    /// Shadow rays one path vertex (or Whitted hit) can make: one per
    /// punctual light, one for the emitters, one for the environment when
    /// the path tracer samples it (it does when it is not black).
    pub fn shadow_rays_per_hit(&self, scene: &GpuScene) -> u32 {
        let env_nee = self.integrator == Integrator::Path
            && (self.env.is_some()
                || self.background.unwrap_or(scene.background).max_element() > 0.0);
        scene.light_count + (scene.emitter_count > 0) as u32 + env_nee as u32
    }
}

/// Default wavefront memory budget (`--wave-size`, MiB).
pub const DEFAULT_WAVE_MIB: u64 = 256;

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: 512,
            height: 512,
            spp: 16,
            seed: 0,
            arch: Arch::Megakernel,
            integrator: Integrator::Whitted,
            background: None,
            env: None,
            aov: false,
            time_limit: None,
            checkpoint_every: None,
            max_depth: DEFAULT_MAX_DEPTH,
            max_batch_rows: None,
            wave_bytes: DEFAULT_WAVE_MIB << 20,
            naive_appends: false,
            shadow_queue_items: None,
            clamp: None,
            denoise: None,
            adaptive: None,
            upscale: None,
            guide_only: false,
            tile_rows: None,
        }
    }
}

/// What a render reports after each sample pass.
pub struct Progress<'a> {
    /// Sample passes done and planned (one pass = one sample of one batch
    /// of rows); with a time limit the plan is the `spp` maximum.
    pub passes: u64,
    pub passes_total: u64,
    /// Samples per pixel taken so far in the current batch.
    pub samples: u32,
    pub batch: u32,
    pub batches: u32,
    /// Rays traced so far, every kind.
    pub rays: u64,
    pub elapsed: Duration,
    /// The image so far (rows not yet rendered are black), when a checkpoint
    /// (RenderOptions::checkpoint_every) is due.
    pub snapshot: Option<&'a Film>,
}

/// Which sample pass of which batch just ended (Renderer::end_pass).
struct PassEnd {
    samples: u32,
    spp: u32,
    first_row: u32,
    rows: u32,
    name: &'static str,
}

/// Paces a render: time budgets per batch, progress reports, checkpoints.
/// Shared by both architectures' sample loops.
struct Pacer<'a> {
    start: Instant,
    time_limit: Option<Duration>,
    checkpoint_every: Option<u32>,
    batches: u32,
    passes_total: u64,
    passes: u64,
    batch: u32,
    batch_deadline: Option<Instant>,
    progress: &'a mut dyn FnMut(&Progress),
}

impl<'a> Pacer<'a> {
    fn new(
        opts: &RenderOptions,
        batches: u32,
        progress: &'a mut dyn FnMut(&Progress),
    ) -> Pacer<'a> {
        Pacer {
            start: Instant::now(),
            time_limit: opts.time_limit,
            checkpoint_every: opts.checkpoint_every.filter(|&k| k > 0),
            batches,
            passes_total: batches as u64 * opts.spp as u64,
            passes: 0,
            batch: 0,
            batch_deadline: None,
            progress,
        }
    }

    /// Starts batch `b` of `batches` (with its share of the time left).
    fn begin_batch(&mut self, b: u32) {
        self.batch = b;
        self.batch_deadline = self.time_limit.map(|limit| {
            let left = limit.saturating_sub(self.start.elapsed());
            Instant::now() + left / (self.batches - b).max(1)
        });
    }

    /// Whether the image so far should be handed out after `samples`.
    fn checkpoint_due(&self, samples: u32, spp: u32) -> bool {
        self.checkpoint_every
            .is_some_and(|k| samples % k == 0 && samples < spp)
    }

    /// Reports a finished pass; false when the batch's time is up.
    fn after_pass(&mut self, samples: u32, rays: u64, snapshot: Option<&Film>) -> bool {
        self.passes += 1;
        (self.progress)(&Progress {
            passes: self.passes,
            passes_total: self.passes_total,
            samples,
            batch: self.batch,
            batches: self.batches,
            rays,
            elapsed: self.start.elapsed(),
            snapshot,
        });
        self.batch_deadline.is_none_or(|d| Instant::now() < d)
    }
}

/// GPU time summed over every dispatch of one pass name (at one depth, for
/// the wavefront's per-depth passes).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PassTotal {
    pub name: String,
    pub depth: Option<u32>,
    pub ns: f64,
    pub dispatches: u32,
}

/// Wavefront queue occupancy at one depth, summed over batches and samples.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct DepthOccupancy {
    pub rays_in: u64,
    pub shadow: u64,
    pub reflect_out: u64,
    pub refract_out: u64,
}

#[derive(Clone, Debug)]
pub struct RenderReport {
    pub film: Film,
    pub primary_rays: u64,
    pub shadow_rays: u64,
    pub reflect_rays: u64,
    pub refract_rays: u64,
    pub nan_samples: u64,
    pub batches: u32,
    pub rows_per_batch: u32,
    /// Wavefront: batches re-run at half the rows because a queue overflowed.
    pub splits: u32,
    pub occupancy: Vec<DepthOccupancy>,
    pub pass_times: Vec<PassTotal>,
    pub wall: Duration,
    /// First-hit AOVs, when RenderOptions::aov asked for them.
    pub aov: Option<Aovs>,
    /// The denoised image, when RenderOptions::denoise asked for it (`film`
    /// keeps the raw accumulation); its passes are in `pass_times`.
    pub denoised: Option<Film>,
}

impl RenderReport {
    pub fn total_rays(&self) -> u64 {
        self.primary_rays + self.shadow_rays + self.reflect_rays + self.refract_rays
    }

    /// Total GPU ns of every pass.
    pub fn gpu_ns_all(&self) -> f64 {
        self.pass_times.iter().map(|p| p.ns).sum()
    }

    /// GPU ns of pass `name` at `depth`.
    pub fn gpu_ns_at(&self, name: &str, depth: u32) -> f64 {
        self.pass_times
            .iter()
            .filter(|p| p.name == name && p.depth == Some(depth))
            .map(|p| p.ns)
            .sum()
    }

    /// Total GPU ns of the passes whose name is in `names`.
    pub fn gpu_ns(&self, names: &[&str]) -> f64 {
        self.pass_times
            .iter()
            .filter(|p| names.contains(&p.name.as_str()))
            .map(|p| p.ns)
            .sum()
    }
}

fn add_times(totals: &mut Vec<PassTotal>, times: Vec<PassTime>) {
    for t in times {
        match totals
            .iter_mut()
            .find(|p| p.name == t.name && p.depth == t.depth)
        {
            Some(p) => {
                p.ns += t.ns;
                p.dispatches += 1;
            }
            None => totals.push(PassTotal {
                name: t.name,
                depth: t.depth,
                ns: t.ns,
                dispatches: 1,
            }),
        }
    }
}

pub struct Renderer {
    pub device: Arc<Device>,
    ctx: CommandContext,
    layout: DescriptorSetLayout,
    pipelines: Pipelines,
    /// Every pipeline created so far, in creation order, with its time
    /// (vkCreateComputePipelines plus the first dispatch: the driver's
    /// shader compile).
    created: Vec<(Kernel, SceneFeatures, Duration)>,
    /// Told before each pipeline `prepare` compiles (the CLI's progress line).
    compile_hook: Option<CompileHook>,
    /// Bound to every binding a kernel does not use.
    dummy: Buffer,
    /// GGX albedo table for the BSDF's multiple scattering (ggx_albedo.comp).
    ggx_table: Buffer,
}

/// Bytes of the AOV buffer per batch pixel (AOV_ROWS vec4s).
const AOV_BYTES: u64 = AOV_ROWS as u64 * 16;

/// Helper threads for compiling `n` pipelines: one per core beyond this
/// thread's (VKWAVE_COMPILE_THREADS caps the whole count, 1 turns helpers
/// off), none when the driver's shader cache, which carries their work
/// back, is switched off.
fn compile_helpers(n: usize) -> usize {
    let cache_off = ["MESA_SHADER_CACHE_DISABLE", "MESA_DISK_CACHE_DISABLE"]
        .iter()
        .any(|v| std::env::var(v).is_ok_and(|x| x == "1" || x.eq_ignore_ascii_case("true")));
    if cache_off || n < 2 {
        return 0;
    }
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    let threads = std::env::var("VKWAVE_COMPILE_THREADS")
        .ok()
        .and_then(|s| s.parse::<usize>().ok())
        .unwrap_or(cores)
        .clamp(1, 8);
    threads.min(n) - 1
}

/// How long one pipeline's compile (its warm-up dispatch) may take before it
/// fails as stuck. Cold compiles on lavapipe take up to seconds per kernel;
/// this is far past any of them, and shorter than a CI run.
pub const COMPILE_TIMEOUT: Duration = Duration::from_secs(20 * 60);

/// Nodes per axis of the GGX albedo table (principled.glsl: GGX_TABLE_N).
pub const GGX_TABLE_N: usize = 32;

/// 2 * integral over [0, 1] of f(mu) mu dmu for f sampled at the nodes
/// i / (len - 1), by the trapezoid rule: the albedo a cosine-distributed
/// (uniform diffuse) illumination sees.
fn cosine_average(f: &[f32]) -> f32 {
    let h = 1.0 / (f.len() - 1) as f32;
    let integral: f32 = f
        .windows(2)
        .enumerate()
        .map(|(i, w)| 0.5 * h * (w[0] * i as f32 * h + w[1] * (i + 1) as f32 * h))
        .sum();
    (2.0 * integral).min(1.0)
}

/// The metal's multiple-scattering lobe is (1 - E(mu_o)) (1 - E(mu_i)) / ..,
/// so its cosine-weighted density over mu_i is (1 - E(mu_i)) mu_i: per
/// alpha node j (rows of `e`, n mu nodes each), the CDF over the n - 1 mu
/// bins of that, taken at each bin's midpoint (principled.glsl: ms_sample);
/// a row with no loss (E = 1) is cosine-distributed. n values per row,
/// from 0 to 1.
fn ms_cdfs(e: &[f32], n: usize) -> Vec<f32> {
    let h = 1.0 / (n - 1) as f32;
    e.chunks_exact(n)
        .flat_map(|row| {
            let w: Vec<f32> = row
                .windows(2)
                .enumerate()
                .map(|(i, pair)| {
                    let loss = (1.0 - 0.5 * (pair[0] + pair[1])).max(0.0);
                    loss * (i as f32 + 0.5) * h
                })
                .collect();
            let total: f32 = w.iter().sum();
            let w: Vec<f32> = if total > 1e-6 {
                w
            } else {
                (0..n - 1).map(|i| (i as f32 + 0.5) * h).collect()
            };
            let total: f32 = w.iter().sum();
            let mut cdf = vec![0.0f32; n];
            for i in 0..n - 1 {
                cdf[i + 1] = cdf[i] + w[i] / total;
            }
            cdf[n - 1] = 1.0;
            cdf
        })
        .collect()
}

/// Per-render buffers common to both architectures.
struct Common {
    frame: Buffer,
    accum: Buffer,
    stats: Buffer,
    /// Two vec4 per batch pixel when AOVs are recorded.
    aov: Option<Buffer>,
    /// Environment map texels and sampling distribution.
    env: Option<Buffer>,
    /// Adaptive sampling's live flags and list (two u32 per batch pixel).
    adaptive: Option<Buffer>,
    adaptive_opts: Option<AdaptiveOptions>,
}

impl Common {
    /// The per-render bindings both architectures use.
    fn bindings(&self) -> Vec<(Binding, &Buffer)> {
        let mut b = vec![
            (Binding::Frame, &self.frame),
            (Binding::Accum, &self.accum),
            (Binding::Stats, &self.stats),
        ];
        if let Some(aov) = &self.aov {
            b.push((Binding::Aov, aov));
        }
        if let Some(env) = &self.env {
            b.push((Binding::Env, env));
        }
        if let Some(a) = &self.adaptive {
            b.push((Binding::Adaptive, a));
        }
        b
    }

    /// Clears what a batch accumulates into (the stats are cleared per pass).
    fn clear(&self, rec: &mut crate::vk::command::Recorder) {
        rec.fill_zero(&self.accum);
        if let Some(aov) = &self.aov {
            rec.fill_zero(aov);
        }
    }
}

/// GPU counters summed over a batch's sample passes on the host in u64: the
/// GPU's u32 counters are cleared every pass, so long renders cannot wrap them.
#[derive(Clone, Copy, Debug, Default)]
struct StatTotals {
    primary: u64,
    shadow: u64,
    reflect: u64,
    refract: u64,
    nan: u64,
}

impl StatTotals {
    fn add(&mut self, st: &GpuStats) {
        self.primary += st.primary_rays as u64;
        self.shadow += st.shadow_rays as u64;
        self.reflect += st.reflect_rays as u64;
        self.refract += st.refract_rays as u64;
        self.nan += st.nan_samples as u64;
    }

    fn rays(&self) -> u64 {
        self.primary + self.shadow + self.reflect + self.refract
    }
}

impl Renderer {
    pub fn new(device: &Arc<Device>) -> Result<Renderer> {
        let ctx = CommandContext::new(device)?;
        let layout = DescriptorSetLayout::new(device, &bindings::layout())?;
        let dummy = Buffer::storage(device, "unused binding", 16)?;
        let ggx_table = Buffer::storage(device, "ggx albedo", 16)?;
        let mut r = Renderer {
            device: Arc::clone(device),
            ctx,
            layout,
            pipelines: Pipelines::new(),
            created: Vec::new(),
            compile_hook: None,
            dummy,
            ggx_table,
        };
        r.ggx_table = r.ggx_albedo_table()?;
        Ok(r)
    }

    /// The GGX albedo tables the BSDF reads (principled.glsl), unpacked to
    /// f32: E(mu_i, alpha_j) at [j * N + i] and E_avg(alpha_j) at [N * N + j]
    /// (white, F = 1); then, from offset N * N + N, the same two for the
    /// Schlick f90 weight (F = (1 - wo.h)^5): E_s and E_s,avg. The device
    /// holds each (E, E_s) pair as one half2 word.
    pub fn ggx_albedo(&mut self) -> Result<Vec<f32>> {
        let n = GGX_TABLE_N;
        let bytes = self
            .ctx
            .download(&self.ggx_table, ((n * n + n) * 4) as u64)?;
        let words: &[u32] = bytemuck::cast_slice(&bytes);
        let half =
            |w: u32, hi: bool| half::f16::from_bits((w >> if hi { 16 } else { 0 }) as u16).to_f32();
        Ok([false, true]
            .into_iter()
            .flat_map(|hi| words.iter().map(move |&w| half(w, hi)))
            .collect())
    }

    /// Tabulates E(mu, alpha) and E_s(mu, alpha) on the device (f32), puts
    /// each one's cosine-weighted average E_avg(alpha) = 2 * integral of
    /// E(mu) mu dmu (trapezoid rule over the mu nodes) after its table, and
    /// uploads the (E, E_s) pairs packed as half2 words, then the sheen
    /// albedo E_sh(mu, r) of the Charlie lobe.
    fn ggx_albedo_table(&mut self) -> Result<Buffer> {
        let n = GGX_TABLE_N;
        self.ensure(Kernel::GgxAlbedo, SceneFeatures::default())?;
        let table = self.storage("ggx albedo (f32)", (3 * n * n * 4) as u64)?;
        let frame = self.frame_buffer(&GpuFrame::default())?;
        let set = self.set_with(&[(Binding::Frame, &frame), (Binding::GgxAlbedo, &table)])?;
        let mut rec = self.ctx.record()?;
        rec.dispatch(
            Kernel::GgxAlbedo.name(),
            pipe(&self.pipelines, Kernel::GgxAlbedo, SceneFeatures::default()),
            &set,
            &[0u8; std::mem::size_of::<GpuPush>()],
            [(n * n).div_ceil(64) as u32, 1, 1],
        );
        rec.submit_and_wait()?;
        let bytes = self.ctx.download(&table, (3 * n * n * 4) as u64)?;
        let f: &[f32] = bytemuck::cast_slice(&bytes);
        let with_avg = |t: &[f32]| -> Vec<f32> {
            let avg = (0..n).map(|j| cosine_average(&t[j * n..(j + 1) * n]));
            t.iter().copied().chain(avg).collect()
        };
        let (e, es) = (with_avg(&f[..n * n]), with_avg(&f[n * n..2 * n * n]));
        let mut packed: Vec<u32> = e
            .iter()
            .zip(&es)
            .map(|(&a, &b)| {
                half::f16::from_f32(a).to_bits() as u32
                    | (half::f16::from_f32(b).to_bits() as u32) << 16
            })
            .collect();
        // Then the sheen table E_sh(mu, r) and its averages as f32 bits
        // (principled.glsl), and the metal's multiple-scattering sampling
        // CDFs.
        packed.extend(with_avg(&f[2 * n * n..]).iter().map(|x| x.to_bits()));
        packed.extend(ms_cdfs(&f[..n * n], n).iter().map(|x| x.to_bits()));
        self.ctx.upload("ggx albedo", bytemuck::cast_slice(&packed))
    }

    /// Creates the kernel's pipeline for scenes with `features` if this
    /// renderer has not yet (lavapipe compiles it through LLVM here, so only
    /// once per process).
    ///
    /// Mesa 25's lavapipe compiles a compute shader to machine code at its
    /// first dispatch, not at pipeline creation (seconds for the path
    /// tracer's kernels without a warm shader cache), which would land in the
    /// first sample pass's GPU time and eat a `--time` budget. So each new
    /// pipeline is dispatched once, with no workgroups, here; its
    /// `create_time` includes that.
    pub fn ensure(&mut self, kernel: Kernel, features: SceneFeatures) -> Result<&ComputePipeline> {
        if !self.pipelines.contains_key(&(kernel, features)) {
            let mut p = ComputePipeline::new(
                &self.device,
                kernel.name(),
                kernel.spirv(),
                self.layout.raw,
                std::mem::size_of::<GpuPush>() as u32,
                &features.constants(),
            )?;
            let start = Instant::now();
            let frame = self.frame_buffer(&GpuFrame::default())?;
            let set = self.set_with(&[(Binding::Frame, &frame)])?;
            // The driver compiles here, which is not a stuck shader: the
            // submission gets the compile limit, not the pass timeout.
            let pass_timeout = self.ctx.timeout;
            self.ctx.timeout = pass_timeout.max(COMPILE_TIMEOUT);
            let mut rec = self.ctx.record()?;
            rec.dispatch(
                "pipeline warm-up",
                &p,
                &set,
                &[0u8; std::mem::size_of::<GpuPush>()],
                [0, 0, 0],
            );
            let waited = rec.submit_and_wait();
            self.ctx.timeout = pass_timeout;
            waited?;
            p.create_time += start.elapsed();
            self.created.push((kernel, features, p.create_time));
            self.pipelines.insert((kernel, features), p);
        }
        Ok(&self.pipelines[&(kernel, features)])
    }

    /// Whether the pipeline of `kernel` for `features` exists already.
    pub fn has_pipeline(&self, kernel: Kernel, features: SceneFeatures) -> bool {
        self.pipelines.contains_key(&(kernel, features))
    }

    /// Calls `hook` before each pipeline that [`Renderer::prepare`] compiles.
    pub fn set_compile_hook(&mut self, hook: impl FnMut(&CompileProgress) + Send + 'static) {
        self.compile_hook = Some(Box::new(hook));
    }

    /// Creates every pipeline of `list` that does not exist yet, telling the
    /// compile hook before each one.
    ///
    /// Lavapipe compiles a pipeline through LLVM on its device's one queue
    /// thread, one at a time. With two or more to make and cores to spare,
    /// helper threads open devices of their own on the same physical
    /// device and compile from the same work list (largest kernels first);
    /// the driver's disk shader cache carries what they compiled to this
    /// device, whose own creation of those pipelines is then a cache hit.
    /// Helpers only ever save time: one that fails leaves its share to
    /// this thread.
    pub fn prepare(&mut self, list: &[Variant]) -> Result<()> {
        let mut todo: Vec<Variant> = Vec::new();
        for &(k, f) in list {
            if !self.has_pipeline(k, f) && !todo.contains(&(k, f)) {
                todo.push((k, f));
            }
        }
        if todo.is_empty() {
            return Ok(());
        }
        // Longest first, so the last one to finish is short.
        todo.sort_by_key(|(k, _)| std::cmp::Reverse(k.compile_weight()));
        let start = Instant::now();
        let total = todo.len();
        let hook = std::sync::Mutex::new(self.compile_hook.take());
        let tell = |variant: Variant, done: usize| {
            if let Some(h) = hook.lock().unwrap_or_else(|e| e.into_inner()).as_mut() {
                h(&CompileProgress {
                    variant,
                    done,
                    total,
                    elapsed: start.elapsed(),
                });
            }
        };
        let next = std::sync::atomic::AtomicUsize::new(0);
        let take = || {
            let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            todo.get(i).map(|&v| (i, v))
        };
        let helpers = compile_helpers(total);
        let device_index = self.device.info.index;
        let result = std::thread::scope(|scope| {
            for _ in 0..helpers {
                scope.spawn(|| {
                    let options = crate::vk::instance::InstanceOptions {
                        validation: false,
                        echo_messages: false,
                    };
                    let Ok(mut helper) = open(Some(&device_index.to_string()), options) else {
                        return;
                    };
                    while let Some((i, v)) = take() {
                        tell(v, i);
                        if helper.ensure(v.0, v.1).is_err() {
                            return;
                        }
                    }
                });
            }
            while let Some((i, v)) = take() {
                tell(v, i);
                self.ensure(v.0, v.1)?;
            }
            Ok::<(), Error>(())
        });
        // The helpers' share, from the disk cache now that they are closed.
        let finished = result.and_then(|()| {
            todo.iter()
                .try_for_each(|&(k, f)| self.ensure(k, f).map(|_| ()))
        });
        if finished.is_ok() {
            tell(todo[total - 1], total);
        }
        self.compile_hook = hook.into_inner().unwrap_or_else(|e| e.into_inner());
        finished
    }

    /// A descriptor set with `list` bound (it must hold the uniform Frame
    /// binding) and every other binding on the dummy buffer.
    fn set_with(&self, list: &[(Binding, &Buffer)]) -> Result<DescriptorSet> {
        let mut all: Vec<(u32, &Buffer)> = list.iter().map(|(b, buf)| (*b as u32, *buf)).collect();
        for b in bindings::ALL {
            if !all.iter().any(|(x, _)| *x == b as u32) {
                all.push((b as u32, &self.dummy));
            }
        }
        DescriptorSet::new(&self.device, &self.layout, &all)
    }

    /// How long one submission may run before it fails as stuck.
    pub fn set_timeout(&mut self, timeout: Duration) {
        self.ctx.timeout = timeout;
    }

    /// Every pipeline created so far, in order, with its creation time
    /// (driver compile, first dispatch included).
    pub fn created_pipelines(&self) -> &[(Kernel, SceneFeatures, Duration)] {
        &self.created
    }

    pub fn upload(&mut self, scene: &crate::scene::Scene) -> Result<GpuScene> {
        GpuScene::new(&mut self.ctx, scene)
    }

    /// Moves `gs` to `scene`, an animation frame of the scene it was
    /// uploaded from, by a BVH refit and re-uploading what moved
    /// (GpuScene::refit); false when `scene` is not such a frame.
    pub fn refit(&mut self, gs: &mut GpuScene, scene: &crate::scene::Scene) -> Result<bool> {
        gs.refit(&mut self.ctx, scene)
    }

    /// [`Renderer::upload`] into the acceleration structure `accel`.
    pub fn upload_with(
        &mut self,
        scene: &crate::scene::Scene,
        accel: crate::accel::AccelKind,
    ) -> Result<GpuScene> {
        GpuScene::with_accel(&mut self.ctx, scene, accel)
    }

    fn storage(&self, name: &str, bytes: u64) -> Result<Buffer> {
        Buffer::storage(&self.device, name, bytes)
    }

    fn frame_buffer(&self, frame: &GpuFrame) -> Result<Buffer> {
        let mut b = Buffer::new(
            &self.device,
            "frame",
            std::mem::size_of::<GpuFrame>() as u64,
            vk::BufferUsageFlags::UNIFORM_BUFFER,
            MemoryLocation::CpuToGpu,
        )?;
        b.write(bytemuck::bytes_of(frame))?;
        Ok(b)
    }

    /// A set with the scene's buffers, `extra`, and the dummy everywhere else.
    fn descriptor_set(
        &self,
        scene: &GpuScene,
        extra: &[(Binding, &Buffer)],
    ) -> Result<DescriptorSet> {
        let mut list: Vec<(u32, &Buffer)> = scene.bindings();
        for (b, buf) in extra {
            list.push((*b as u32, buf));
        }
        list.push((Binding::GgxAlbedo as u32, &self.ggx_table));
        for b in bindings::ALL {
            if !list.iter().any(|(x, _)| *x == b as u32) {
                list.push((b as u32, &self.dummy));
            }
        }
        DescriptorSet::new(&self.device, &self.layout, &list)
    }

    fn check_options(&self, opts: &RenderOptions) -> Result<()> {
        if opts.width == 0 || opts.height == 0 || opts.width > 16384 || opts.height > 16384 {
            return Err(Error::Invalid(format!(
                "image size {}x{} (each side must be 1..=16384)",
                opts.width, opts.height
            )));
        }
        if opts.spp == 0 {
            return Err(Error::Invalid("--spp must be at least 1".into()));
        }
        if let Some(a) = &opts.adaptive {
            a.check(opts.spp)?;
        }
        if let Some(f) = opts.upscale {
            upscale::check(opts, f)?;
        }
        if let Some((first, rows)) = opts.tile_rows {
            if rows == 0 || first as u64 + rows as u64 > opts.height as u64 {
                return Err(Error::Invalid(format!(
                    "tile rows {first}..{} are not inside the image's {} rows",
                    first as u64 + rows as u64,
                    opts.height
                )));
            }
            // Their pixels depend on neighbours, which a tile does not have.
            for (on, what) in [
                (opts.adaptive.is_some(), "--adaptive"),
                (opts.denoise.is_some(), "--denoise"),
                (opts.upscale.is_some(), "--upscale"),
            ] {
                if on {
                    return Err(Error::Invalid(format!(
                        "{what} does not combine with tiles (it filters across tile edges); merge the tiles, then filter"
                    )));
                }
            }
        }
        if let Some(c) = opts.clamp {
            if !(c.is_finite() && c > 0.0) {
                return Err(Error::Invalid(format!(
                    "--clamp {c} (must be a positive number)"
                )));
            }
        }
        if opts.max_depth == 0 || opts.max_depth > MAX_DEPTH_LIMIT {
            return Err(Error::Invalid(format!(
                "--max-depth {} (must be 1..={MAX_DEPTH_LIMIT})",
                opts.max_depth
            )));
        }
        if opts.width.div_ceil(8) > self.device.info.max_compute_work_group_count[0] {
            return Err(Error::OverLimits(format!(
                "image width {} needs more workgroups than the device allows",
                opts.width
            )));
        }
        Ok(())
    }

    fn common(&mut self, scene: &GpuScene, opts: &RenderOptions, rows: u32) -> Result<Common> {
        if opts.adaptive.is_some() {
            self.ensure(Kernel::Adaptive, SceneFeatures::default())?;
        }
        let mut frame = scene.frame(opts.width, opts.height, opts.spp, opts.seed);
        if let Some(bg) = opts.background {
            frame.background = [bg.x, bg.y, bg.z, 0.0];
        }
        frame.background[3] = opts.clamp.unwrap_or(0.0);
        let pixels = rows as u64 * opts.width as u64;
        if opts.aov {
            frame.counts[3] |= FRAME_AOV;
        }
        if let Some(a) = &opts.adaptive {
            debug_assert!(opts.aov, "adaptive sampling reads the AOV moments");
            frame.counts[3] |= FRAME_ADAPTIVE;
            frame.lens[3] = a.threshold;
        }
        if opts.guide_only {
            frame.counts[3] |= FRAME_GUIDE_ONLY;
        }
        if opts.integrator == Integrator::Radiosity
            && scene.radiosity.as_ref().is_some_and(|r| r.flat)
        {
            frame.counts[3] |= FRAME_RADIOSITY_FLAT;
        }
        // Where the wavefront's passes see each pixel at most once, their
        // radiance adds need no atomics (queue.glsl: radiance_add).
        if opts.integrator == Integrator::Path {
            frame.counts[3] |= FRAME_ONE_PATH;
        }
        if opts.shadow_rays_per_hit(scene) <= 1 {
            frame.counts[3] |= FRAME_ONE_LIGHT_SAMPLE;
        }
        let env = match &opts.env {
            Some(map) => {
                let bytes = map.texels.len() as u64 * 16;
                if bytes > self.device.info.max_buffer_bytes() {
                    return Err(Error::OverLimits(format!(
                        "the {}x{} environment map needs {} MiB, over the device's {} MiB per buffer",
                        map.width,
                        map.height,
                        bytes >> 20,
                        self.device.info.max_buffer_bytes() >> 20
                    )));
                }
                frame.env = [map.width, map.height, 1, 0];
                let mut data: Vec<f32> = bytemuck::cast_slice(&map.texels).to_vec();
                data.extend(map.distribution().data);
                Some(
                    self.ctx
                        .upload("environment", bytemuck::cast_slice(&data))?,
                )
            }
            None => None,
        };
        Ok(Common {
            env,
            frame: self.frame_buffer(&frame)?,
            accum: self.storage("accum", pixels * 16)?,
            stats: self.storage("stats", std::mem::size_of::<GpuStats>() as u64)?,
            aov: if opts.aov {
                Some(self.storage("aov", pixels * AOV_BYTES)?)
            } else {
                None
            },
            adaptive: match opts.adaptive {
                Some(_) => Some(self.storage("adaptive live pixels", pixels * 8)?),
                None => None,
            },
            adaptive_opts: opts.adaptive,
        })
    }

    /// Renders `scene` to a film. `progress` is called after each sample pass
    /// of each batch.
    pub fn render(
        &mut self,
        scene: &GpuScene,
        opts: &RenderOptions,
        progress: &mut dyn FnMut(&Progress),
    ) -> Result<RenderReport> {
        self.check_options(opts)?;
        self.prepare(&render_pipelines(opts, scene))?;
        if opts.integrator == Integrator::Radiosity && !scene.has_radiosity() {
            return Err(Error::Invalid(
                "the radiosity integrator shows a solution: solve one (Renderer::solve_radiosity) or load one, and attach it to the scene first".into(),
            ));
        }
        if let Some(f) = opts.upscale {
            return self.render_upscaled(scene, opts, f, progress);
        }
        if opts.adaptive.is_some() && !opts.aov {
            // Adaptive sampling reads the moments in the AOV buffer.
            let with_aov = RenderOptions {
                aov: true,
                ..opts.clone()
            };
            let mut report = self.render(scene, &with_aov, progress)?;
            report.aov = None;
            return Ok(report);
        }
        let Some(dn) = opts.denoise else {
            return match opts.arch {
                Arch::Megakernel => megakernel::render(self, scene, opts, progress),
                Arch::Wavefront => wavefront::render(self, scene, opts, progress),
            };
        };
        dn.check()?;
        let with_aov = RenderOptions {
            aov: true,
            denoise: None,
            ..opts.clone()
        };
        let mut report = self.render(scene, &with_aov, progress)?;
        let aovs = report.aov.as_ref().expect("AOVs recorded for the denoiser");
        let out = self.denoise(&report.film, aovs, &dn)?;
        add_times(&mut report.pass_times, out.pass_times);
        report.denoised = Some(out.film);
        if !opts.aov {
            report.aov = None;
        }
        Ok(report)
    }

    /// After a sample pass: faults become errors, the pass's counters join
    /// the batch's, progress is reported (with the image so far when a
    /// checkpoint is due). False when the batch's time is up.
    fn end_pass(
        &mut self,
        c: &Common,
        report: &mut RenderReport,
        pacer: &mut Pacer,
        batch_stats: &mut StatTotals,
        st: &GpuStats,
        pass: PassEnd,
    ) -> Result<bool> {
        check_faults(st, pass.name)?;
        batch_stats.add(st);
        let rays = report.total_rays() + batch_stats.rays();
        let snapshot = pacer.checkpoint_due(pass.samples, pass.spp);
        if snapshot {
            self.read_film_rows(c, report, pass.first_row, pass.rows)?;
        }
        Ok(pacer.after_pass(pass.samples, rays, snapshot.then_some(&report.film)))
    }

    /// Reads a batch's accumulated film rows into the report's film.
    fn read_film_rows(
        &mut self,
        c: &Common,
        report: &mut RenderReport,
        first_row: u32,
        batch_rows: u32,
    ) -> Result<()> {
        let w = report.film.width;
        let bytes = self
            .ctx
            .download(&c.accum, batch_rows as u64 * w as u64 * 16)?;
        let data: &[[f32; 4]] = bytemuck::cast_slice(&bytes);
        for (i, px) in data.iter().enumerate() {
            let n = px[3].max(1.0);
            report.film.pixels[first_row as usize * w as usize + i] =
                [px[0] / n, px[1] / n, px[2] / n, px[3]];
        }
        Ok(())
    }

    /// Reads a finished batch's film rows and AOVs, and adds its counters,
    /// into the report.
    fn finish_batch(
        &mut self,
        c: &Common,
        report: &mut RenderReport,
        first_row: u32,
        batch_rows: u32,
        totals: &StatTotals,
    ) -> Result<()> {
        let w = report.film.width;
        self.read_film_rows(c, report, first_row, batch_rows)?;
        if let (Some(buf), Some(aovs)) = (&c.aov, report.aov.as_mut()) {
            let bytes = self
                .ctx
                .download(buf, batch_rows as u64 * w as u64 * AOV_BYTES)?;
            let data: &[[f32; 12]] = bytemuck::cast_slice(&bytes);
            let first = first_row as usize * w as usize;
            for (i, px) in data.iter().enumerate() {
                let samples = report.film.pixels[first + i][3].max(1.0);
                let hits = px[7];
                let j = first + i;
                aovs.albedo[j] = [px[0] / samples, px[1] / samples, px[2] / samples];
                let n = glam::Vec3::new(px[4], px[5], px[6]).normalize_or_zero();
                aovs.normal[j] = n.to_array();
                aovs.depth[j] = if hits > 0.0 {
                    px[3] / hits
                } else {
                    f32::INFINITY
                };
                aovs.moments[j] = [px[8] / samples, px[9] / samples];
                aovs.coverage[j] = hits / samples;
                aovs.emitter[j] = px[10] / samples;
            }
        }
        report.primary_rays += totals.primary;
        report.shadow_rays += totals.shadow;
        report.reflect_rays += totals.reflect;
        report.refract_rays += totals.refract;
        report.nan_samples += totals.nan;
        Ok(())
    }

    fn read_stats(&mut self, stats: &Buffer) -> Result<GpuStats> {
        let bytes = self
            .ctx
            .download(stats, std::mem::size_of::<GpuStats>() as u64)?;
        Ok(*bytemuck::from_bytes(&bytes))
    }

    /// The traversal work of the closest-hit camera ray through each pixel
    /// centre of a `width` x `height` image (the cost heatmap).
    pub fn traversal_cost(
        &mut self,
        scene: &GpuScene,
        width: u32,
        height: u32,
    ) -> Result<Vec<crate::accel::TraceCost>> {
        let rays = camera_rays(&scene.camera, width, height);
        Ok(self.trace_with(scene, &rays, Kernel::TraceClosest)?.cost)
    }

    /// Traces explicit rays (closest hit, or any hit) and returns one hit each.
    pub fn trace_rays(
        &mut self,
        scene: &GpuScene,
        rays: &[GpuRay],
        any_hit: bool,
    ) -> Result<Vec<GpuHit>> {
        let kernel = if any_hit {
            Kernel::TraceAny
        } else {
            Kernel::TraceClosest
        };
        Ok(self.trace_with(scene, rays, kernel)?.hits)
    }

    /// Traces explicit rays with one of the trace kernels (TraceClosest,
    /// TraceAny, TraceClosestGeometric): hits, geometric normals facing the
    /// rays (zero on a miss), and the kernel's GPU time.
    pub fn trace_with(
        &mut self,
        scene: &GpuScene,
        rays: &[GpuRay],
        kernel: Kernel,
    ) -> Result<TraceResult> {
        if !matches!(
            kernel,
            Kernel::TraceClosest | Kernel::TraceAny | Kernel::TraceClosestGeometric
        ) {
            return Err(Error::Invalid(format!(
                "{} is not a trace kernel",
                kernel.name()
            )));
        }
        let features = scene.features();
        self.ensure(kernel, features)?;
        let info = &self.device.info;
        let per_batch = (info.max_buffer_bytes() / std::mem::size_of::<GpuRay>() as u64)
            .min(info.max_compute_work_group_count[0] as u64 * 64)
            .max(1) as usize;
        let frame_buf = self.frame_buffer(&scene.frame(1, 1, 1, 0))?;
        let stats = self.storage("stats", std::mem::size_of::<GpuStats>() as u64)?;
        let mut out = TraceResult {
            hits: Vec::with_capacity(rays.len()),
            normals: Vec::with_capacity(rays.len()),
            cost: Vec::with_capacity(rays.len()),
            subgroup_nodes: Vec::with_capacity(rays.len()),
            gpu_ns: 0.0,
        };
        for chunk in rays.chunks(per_batch) {
            let hit_bytes = (chunk.len() * std::mem::size_of::<GpuHit>()) as u64;
            let normal_bytes = chunk.len() as u64 * 16;
            let ray_buf = self.ctx.upload("rays", bytemuck::cast_slice(chunk))?;
            let hit_buf = self.storage("hits", hit_bytes)?;
            let normal_buf = self.storage("hit normals", normal_bytes)?;
            let set = self.descriptor_set(
                scene,
                &[
                    (Binding::Frame, &frame_buf),
                    (Binding::Stats, &stats),
                    (Binding::Rays, &ray_buf),
                    (Binding::Hits, &hit_buf),
                    (Binding::Probe, &normal_buf),
                ],
            )?;
            let push = GpuPush {
                count: chunk.len() as u32,
                ..Default::default()
            };
            let mut rec = self.ctx.record()?;
            rec.fill_zero(&stats);
            rec.compute_barrier();
            rec.dispatch(
                kernel.name(),
                pipe(&self.pipelines, kernel, features),
                &set,
                bytemuck::bytes_of(&push),
                [(chunk.len() as u32).div_ceil(64), 1, 1],
            );
            let times = rec.submit_and_wait()?;
            out.gpu_ns += times
                .iter()
                .filter(|t| t.name == kernel.name())
                .map(|t| t.ns)
                .sum::<f64>();
            let bytes = self.ctx.download(&hit_buf, hit_bytes)?;
            out.hits
                .extend_from_slice(bytemuck::cast_slice::<u8, GpuHit>(&bytes));
            let bytes = self.ctx.download(&normal_buf, normal_bytes)?;
            for n in bytemuck::cast_slice::<u8, [f32; 4]>(&bytes) {
                out.normals.push(glam::Vec3::new(n[0], n[1], n[2]));
                let w = n[3].to_bits();
                out.cost.push(crate::accel::TraceCost {
                    nodes: w & 0x7FF,
                    prims: (w >> 11) & 0x3FF,
                });
                out.subgroup_nodes.push(w >> 21);
            }
            check_faults(&self.read_stats(&stats)?, kernel.name())?;
        }
        Ok(out)
    }

    /// Runs the path tracer's BSDF for material `material` of `scene` on
    /// `queries` (shaders/bsdf_probe.comp) and returns them with the answers
    /// filled in. For the BSDF tests.
    pub fn probe_bsdf(
        &mut self,
        scene: &GpuScene,
        material: u32,
        queries: &[GpuBsdfProbe],
    ) -> Result<Vec<GpuBsdfProbe>> {
        if queries.is_empty() {
            return Ok(Vec::new());
        }
        let features = scene.features();
        self.ensure(Kernel::BsdfProbe, features)?;
        let frame_buf = self.frame_buffer(&scene.frame(1, 1, 1, 0))?;
        let stats = self.storage("stats", std::mem::size_of::<GpuStats>() as u64)?;
        let per_batch = (self.device.info.max_buffer_bytes()
            / std::mem::size_of::<GpuBsdfProbe>() as u64)
            .min(self.device.info.max_compute_work_group_count[0] as u64 * 64)
            as usize;
        let mut out = Vec::with_capacity(queries.len());
        for chunk in queries.chunks(per_batch.max(1)) {
            let bytes = std::mem::size_of_val(chunk) as u64;
            let io = self.ctx.upload("bsdf probe", bytemuck::cast_slice(chunk))?;
            let set = self.descriptor_set(
                scene,
                &[
                    (Binding::Frame, &frame_buf),
                    (Binding::Stats, &stats),
                    (Binding::Probe, &io),
                ],
            )?;
            let push = GpuPush {
                sample_index: material,
                count: chunk.len() as u32,
                ..Default::default()
            };
            let mut rec = self.ctx.record()?;
            rec.dispatch(
                Kernel::BsdfProbe.name(),
                pipe(&self.pipelines, Kernel::BsdfProbe, features),
                &set,
                bytemuck::bytes_of(&push),
                [(chunk.len() as u32).div_ceil(64), 1, 1],
            );
            rec.submit_and_wait()?;
            let back = self.ctx.download(&io, bytes)?;
            out.extend_from_slice(bytemuck::cast_slice::<u8, GpuBsdfProbe>(&back));
        }
        Ok(out)
    }

    /// For the validation test only: clears a buffer with a transfer write and
    /// then dispatches a kernel that reads it with no barrier between, a
    /// read-after-write hazard that synchronization validation must report.
    #[doc(hidden)]
    pub fn misuse_unsynchronized_writes(&mut self, scene: &GpuScene) -> Result<()> {
        self.ensure(Kernel::MisuseProbe, SceneFeatures::ALL)?;
        let frame_buf = self.frame_buffer(&scene.frame(1, 1, 1, 0))?;
        let stats = self.storage("stats", std::mem::size_of::<GpuStats>() as u64)?;
        let set = self.descriptor_set(
            scene,
            &[(Binding::Frame, &frame_buf), (Binding::Stats, &stats)],
        )?;
        let raw = stats.raw;
        let mut rec = self.ctx.record()?;
        rec.pass("misuse fill", |d, cmd| unsafe {
            d.cmd_fill_buffer(cmd, raw, 0, vk::WHOLE_SIZE, 0)
        });
        // Deliberately no barrier here.
        rec.dispatch(
            "misuse probe",
            pipe(&self.pipelines, Kernel::MisuseProbe, SceneFeatures::ALL),
            &set,
            &[0u8; 32],
            [1, 1, 1],
        );
        rec.submit_and_wait()?;
        Ok(())
    }
}

impl RenderReport {
    fn new(width: u32, height: u32, rows: u32, aov: bool) -> RenderReport {
        let n = width as usize * height as usize;
        RenderReport {
            aov: aov.then(|| Aovs::new(n)),
            denoised: None,
            film: Film::new(width, height),
            primary_rays: 0,
            shadow_rays: 0,
            reflect_rays: 0,
            refract_rays: 0,
            nan_samples: 0,
            batches: 0,
            rows_per_batch: rows,
            splits: 0,
            occupancy: Vec::new(),
            pass_times: Vec::new(),
            wall: Duration::ZERO,
        }
    }
}

/// A pipeline made by [`Renderer::ensure`] (a free function, so that it can
/// borrow the pipelines while the command context records).
fn pipe(pipelines: &Pipelines, kernel: Kernel, features: SceneFeatures) -> &ComputePipeline {
    pipelines
        .get(&(kernel, features))
        .expect("pipeline created by ensure()")
}

/// What [`Renderer::trace_with`] returns.
#[derive(Clone, Debug)]
pub struct TraceResult {
    pub hits: Vec<GpuHit>,
    /// Geometric normal at each hit, facing the ray; zero on a miss.
    pub normals: Vec<glam::Vec3>,
    /// Each ray's traversal work (saturating at 2047 nodes, 1023 primitives).
    pub cost: Vec<crate::accel::TraceCost>,
    /// The most nodes any ray of each ray's subgroup fetched: what its SIMD
    /// vector paid (SIMD use = sum of nodes / sum of these).
    pub subgroup_nodes: Vec<u32>,
    pub gpu_ns: f64,
}

/// Camera rays through the pixel centres of a `width` x `height` image, row
/// by row from the top.
pub fn camera_rays(camera: &crate::scene::Camera, width: u32, height: u32) -> Vec<GpuRay> {
    let cam = camera.frame(width as f32 / height.max(1) as f32);
    (0..width * height)
        .map(|i| {
            let (x, y) = (i % width, i / width);
            let (o, d) = cam.ray(x as f32 + 0.5, y as f32 + 0.5, width, height);
            GpuRay {
                origin: o.to_array(),
                tmin: 0.0,
                dir: d.to_array(),
                tmax: 1e30,
            }
        })
        .collect()
}

/// Turns GPU-side fault counters into an error naming the passes.
fn check_faults(st: &GpuStats, passes: &str) -> Result<()> {
    if st.stack_overflows > 0 {
        return Err(Error::GpuFault {
            pass: passes.into(),
            detail: format!(
                "the BVH traversal stack overflowed {} times (tree deeper than {})",
                st.stack_overflows,
                crate::accel::BVH_STACK_SIZE
            ),
        });
    }
    if st.ray_stack_overflows > 0 {
        return Err(Error::GpuFault {
            pass: passes.into(),
            detail: format!(
                "the pending-ray stack overflowed {} times",
                st.ray_stack_overflows
            ),
        });
    }
    Ok(())
}

/// Opens Vulkan, picks a device (`wanted`, else `VKWAVE_DEVICE`, else the best
/// kind) and makes a renderer on it.
pub fn open(
    wanted: Option<&str>,
    options: crate::vk::instance::InstanceOptions,
) -> Result<Renderer> {
    let instance = crate::vk::Instance::new(options)?;
    let device = Device::open(instance, wanted)?;
    Renderer::new(&device)
}
