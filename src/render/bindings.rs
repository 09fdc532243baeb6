//! Descriptor set 0, shared by every kernel: the Rust side of
//! `shaders/common/bindings.glsl`.

use ash::vk::DescriptorType;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum Binding {
    Frame = 0,
    Nodes = 1,
    LeafPrims = 2,
    Triangles = 3,
    TriNormals = 4,
    Spheres = 5,
    Materials = 6,
    Lights = 7,
    Emitters = 8,
    Accum = 9,
    Stats = 10,
    Rays = 11,
    Hits = 12,
    QueueInA = 13,
    QueueInB = 14,
    ReflectQueue = 15,
    RefractQueue = 16,
    ShadowRayQueue = 17,
    Counters = 18,
    DispatchArgs = 19,
    Radiance = 20,
    DepthStats = 21,
    Shapes = 22,
    Planes = 23,
    PolygonVerts = 24,
    Probe = 25,
    Aov = 26,
    GgxAlbedo = 27,
    Env = 28,
    TriExtra = 29,
    Textures = 30,
    Adaptive = 31,
    RadiosityMap = 32,
    RadiosityValues = 33,
    RadiosityElements = 34,
    RadiosityShooters = 35,
    RadiosityState = 36,
}

pub const ALL: [Binding; 37] = [
    Binding::Frame,
    Binding::Nodes,
    Binding::LeafPrims,
    Binding::Triangles,
    Binding::TriNormals,
    Binding::Spheres,
    Binding::Materials,
    Binding::Lights,
    Binding::Emitters,
    Binding::Accum,
    Binding::Stats,
    Binding::Rays,
    Binding::Hits,
    Binding::QueueInA,
    Binding::QueueInB,
    Binding::ReflectQueue,
    Binding::RefractQueue,
    Binding::ShadowRayQueue,
    Binding::Counters,
    Binding::DispatchArgs,
    Binding::Radiance,
    Binding::DepthStats,
    Binding::Shapes,
    Binding::Planes,
    Binding::PolygonVerts,
    Binding::Probe,
    Binding::Aov,
    Binding::GgxAlbedo,
    Binding::Env,
    Binding::TriExtra,
    Binding::Textures,
    Binding::Adaptive,
    Binding::RadiosityMap,
    Binding::RadiosityValues,
    Binding::RadiosityElements,
    Binding::RadiosityShooters,
    Binding::RadiosityState,
];

// Every binding but the frame uniform is a storage buffer; the device check
// (vk/device.rs) asks for this many per stage.
const _: () = assert!(ALL.len() - 1 == crate::vk::device::REQUIRED_STORAGE_BUFFERS as usize);

impl Binding {
    /// The block's name in `shaders/common/bindings.glsl` (tests/layout.rs
    /// checks every kernel's SPIR-V against it, number and type).
    pub fn glsl_block(self) -> &'static str {
        match self {
            Binding::Frame => "FrameBlock",
            Binding::Nodes => "NodeBuf",
            Binding::LeafPrims => "LeafPrimBuf",
            Binding::Triangles => "TriangleBuf",
            Binding::TriNormals => "TriNormalBuf",
            Binding::Spheres => "SphereBuf",
            Binding::Materials => "MaterialBuf",
            Binding::Lights => "LightBuf",
            Binding::Emitters => "EmitterBuf",
            Binding::Accum => "AccumBuf",
            Binding::Stats => "StatsBuf",
            Binding::Rays => "RayBuf",
            Binding::Hits => "HitBuf",
            Binding::QueueInA => "QueueInA",
            Binding::QueueInB => "QueueInB",
            Binding::ReflectQueue => "ReflectQueue",
            Binding::RefractQueue => "RefractQueue",
            Binding::ShadowRayQueue => "ShadowRayQueue",
            Binding::Counters => "CounterBuf",
            Binding::DispatchArgs => "ArgsBuf",
            Binding::Radiance => "RadianceBuf",
            Binding::DepthStats => "DepthStatsBuf",
            Binding::Shapes => "ShapeBuf",
            Binding::Planes => "PlaneBuf",
            Binding::PolygonVerts => "PolygonVertBuf",
            Binding::Probe => "ProbeBuf",
            Binding::Aov => "AovBuf",
            Binding::GgxAlbedo => "GgxAlbedoBuf",
            Binding::Env => "EnvBuf",
            Binding::TriExtra => "TriExtraBuf",
            Binding::Textures => "TextureBuf",
            Binding::Adaptive => "AdaptiveBuf",
            Binding::RadiosityMap => "RadiosityMapBuf",
            Binding::RadiosityValues => "RadiosityValueBuf",
            Binding::RadiosityElements => "RadiosityElementBuf",
            Binding::RadiosityShooters => "RadiosityShooterBuf",
            Binding::RadiosityState => "RadiosityStateBuf",
        }
    }
}

/// (binding, type) for the renderer's descriptor set layout.
pub fn layout() -> Vec<(u32, DescriptorType)> {
    LayoutKind::Render.layout()
}

/// Which descriptor layout a kernel's bindings follow (a column of
/// kernel_table.rs): the renderer's ([`Binding`]), or the denoiser's or the
/// upscaler's own small one, whose buffers are all one vec4 per pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LayoutKind {
    Render,
    Denoise,
    Upscale,
}

impl LayoutKind {
    pub const ALL: [LayoutKind; 3] = [LayoutKind::Render, LayoutKind::Denoise, LayoutKind::Upscale];

    /// (binding number, descriptor type, GLSL block name) of each binding.
    pub fn bindings(self) -> Vec<(u32, DescriptorType, &'static str)> {
        let storage = |(n, block): (u32, &'static str)| (n, DescriptorType::STORAGE_BUFFER, block);
        match self {
            LayoutKind::Render => ALL
                .iter()
                .map(|&b| {
                    let ty = if b == Binding::Frame {
                        DescriptorType::UNIFORM_BUFFER
                    } else {
                        DescriptorType::STORAGE_BUFFER
                    };
                    (b as u32, ty, b.glsl_block())
                })
                .collect(),
            LayoutKind::Denoise => DenoiseBinding::ALL
                .iter()
                .map(|&b| storage((b as u32, b.glsl_block())))
                .collect(),
            LayoutKind::Upscale => UpscaleBinding::ALL
                .iter()
                .map(|&b| storage((b as u32, b.glsl_block())))
                .collect(),
        }
    }

    /// (binding, type) for vkCreateDescriptorSetLayout.
    pub fn layout(self) -> Vec<(u32, DescriptorType)> {
        self.bindings()
            .into_iter()
            .map(|(n, ty, _)| (n, ty))
            .collect()
    }
}

/// The denoiser's bindings (shaders/denoise/denoise.glsl).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DenoiseBinding {
    /// Mean radiance and sample count.
    ColorIn = 0,
    /// Albedo and depth (film.rs: Aovs).
    AlbedoIn = 1,
    /// Normal and coverage.
    NormalIn = 2,
    /// Luminance moments and emitter fraction.
    MomentsIn = 3,
    /// Demodulated illumination and its variance: each a-trous pass reads
    /// one and writes the other.
    IllumIn = 4,
    IllumOut = 5,
    /// Shading normal and depth.
    Guide = 6,
    /// Depth gradient, demodulation albedo, filtered flag.
    Gradient = 7,
    ColorOut = 8,
    /// Per level: 3x3 means of the luminance and the variance.
    Prefiltered = 9,
}

impl DenoiseBinding {
    pub const ALL: [DenoiseBinding; 10] = [
        DenoiseBinding::ColorIn,
        DenoiseBinding::AlbedoIn,
        DenoiseBinding::NormalIn,
        DenoiseBinding::MomentsIn,
        DenoiseBinding::IllumIn,
        DenoiseBinding::IllumOut,
        DenoiseBinding::Guide,
        DenoiseBinding::Gradient,
        DenoiseBinding::ColorOut,
        DenoiseBinding::Prefiltered,
    ];

    /// The buffer block's name in GLSL.
    pub fn glsl_block(self) -> &'static str {
        match self {
            DenoiseBinding::ColorIn => "ColorIn",
            DenoiseBinding::AlbedoIn => "AlbedoIn",
            DenoiseBinding::NormalIn => "NormalIn",
            DenoiseBinding::MomentsIn => "MomentsIn",
            DenoiseBinding::IllumIn => "IllumIn",
            DenoiseBinding::IllumOut => "IllumOut",
            DenoiseBinding::Guide => "GuideBuf",
            DenoiseBinding::Gradient => "GradBuf",
            DenoiseBinding::ColorOut => "ColorOut",
            DenoiseBinding::Prefiltered => "Prefiltered",
        }
    }
}

/// The upscaler's bindings (shaders/upscale.comp): the low-resolution
/// render's four buffers, the full-resolution guide pass's colour, albedo
/// and normal, the output.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum UpscaleBinding {
    LowColor = 0,
    LowAlbedo = 1,
    LowNormal = 2,
    LowMoments = 3,
    GuideColor = 4,
    GuideAlbedo = 5,
    GuideNormal = 6,
    ColorOut = 7,
}

impl UpscaleBinding {
    pub const ALL: [UpscaleBinding; 8] = [
        UpscaleBinding::LowColor,
        UpscaleBinding::LowAlbedo,
        UpscaleBinding::LowNormal,
        UpscaleBinding::LowMoments,
        UpscaleBinding::GuideColor,
        UpscaleBinding::GuideAlbedo,
        UpscaleBinding::GuideNormal,
        UpscaleBinding::ColorOut,
    ];

    /// The buffer block's name in GLSL.
    pub fn glsl_block(self) -> &'static str {
        match self {
            UpscaleBinding::LowColor => "LowColor",
            UpscaleBinding::LowAlbedo => "LowAlbedo",
            UpscaleBinding::LowNormal => "LowNormal",
            UpscaleBinding::LowMoments => "LowMoments",
            UpscaleBinding::GuideColor => "GuideColor",
            UpscaleBinding::GuideAlbedo => "GuideAlbedo",
            UpscaleBinding::GuideNormal => "GuideNormal",
            UpscaleBinding::ColorOut => "ColorOut",
        }
    }
}
