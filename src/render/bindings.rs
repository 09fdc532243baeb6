//! The descriptor layouts: set 0 of the renderer's kernels (the Rust side
//! of `shaders/common/bindings.glsl`), and the denoiser's and the
//! upscaler's own small ones. Each binding is one row: its variant, its
//! number and its GLSL block name (tests/layout.rs checks all three against
//! every kernel's SPIR-V).

use ash::vk::DescriptorType;

/// Makes a binding enum from rows `Variant = number => "GlslBlock"`, with
/// `ALL` (in row order) and `glsl_block()`.
macro_rules! binding_enum {
    ($(#[$meta:meta])* pub enum $name:ident {
        $($(#[$vmeta:meta])* $variant:ident = $n:literal => $block:literal,)*
    }) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        #[repr(u32)]
        pub enum $name {
            $($(#[$vmeta])* $variant = $n,)*
        }

        impl $name {
            /// Every binding, in number order.
            pub const ALL: &'static [$name] = &[$($name::$variant,)*];

            /// The buffer block's name in GLSL.
            pub fn glsl_block(self) -> &'static str {
                match self {
                    $($name::$variant => $block,)*
                }
            }

            /// (number, descriptor type from `ty`, GLSL block) of each.
            fn table(ty: impl Fn($name) -> DescriptorType) -> Vec<(u32, DescriptorType, &'static str)> {
                Self::ALL.iter().map(|&b| (b as u32, ty(b), b.glsl_block())).collect()
            }
        }
    };
}

binding_enum! {
    /// The renderer's bindings (shaders/common/bindings.glsl). Numbers 3, 4,
    /// 6, 29 and 30 were the triangles, their normals, the materials, the
    /// triangle extras and the textures, 28 the environment map and 32 and
    /// 33 the radiosity display's map and values, which the kernels now read
    /// through device addresses (GpuFrame's geom_addr, shade_addr,
    /// texture_addr, env_addr, radiosity_addr; the GGX tables too, which
    /// only their own kernel binds, at 27).
    pub enum Binding {
        Frame = 0 => "FrameBlock",
        Nodes = 1 => "NodeBuf",
        LeafPrims = 2 => "LeafPrimBuf",
        Spheres = 5 => "SphereBuf",
        Lights = 7 => "LightBuf",
        Emitters = 8 => "EmitterBuf",
        Accum = 9 => "AccumBuf",
        Stats = 10 => "StatsBuf",
        Rays = 11 => "RayBuf",
        Hits = 12 => "HitBuf",
        QueueInA = 13 => "QueueInA",
        QueueInB = 14 => "QueueInB",
        ReflectQueue = 15 => "ReflectQueue",
        RefractQueue = 16 => "RefractQueue",
        ShadowRayQueue = 17 => "ShadowRayQueue",
        Counters = 18 => "CounterBuf",
        DispatchArgs = 19 => "ArgsBuf",
        Radiance = 20 => "RadianceBuf",
        DepthStats = 21 => "DepthStatsBuf",
        Shapes = 22 => "ShapeBuf",
        Planes = 23 => "PlaneBuf",
        PolygonVerts = 24 => "PolygonVertBuf",
        Probe = 25 => "ProbeBuf",
        Aov = 26 => "AovBuf",
        GgxAlbedo = 27 => "GgxAlbedoBuf",
        Adaptive = 31 => "AdaptiveBuf",
        RadiosityElements = 34 => "RadiosityElementBuf",
        RadiosityShooters = 35 => "RadiosityShooterBuf",
        RadiosityState = 36 => "RadiosityStateBuf",
        /// Nodes and LeafPrims again, as uniform texel buffers (RGBA32UI
        /// rows): what the traversal reads.
        NodeTexels = 37 => "node_texels",
        LeafTexels = 38 => "leaf_texels",
    }
}

/// Every binding of the renderer's layout.
pub const ALL: &[Binding] = Binding::ALL;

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
    Neural,
}

impl LayoutKind {
    pub const ALL: [LayoutKind; 4] = [
        LayoutKind::Render,
        LayoutKind::Denoise,
        LayoutKind::Upscale,
        LayoutKind::Neural,
    ];

    /// (binding number, descriptor type, GLSL block name) of each binding.
    pub fn bindings(self) -> Vec<(u32, DescriptorType, &'static str)> {
        match self {
            LayoutKind::Render => Binding::table(|b| match b {
                Binding::Frame => DescriptorType::UNIFORM_BUFFER,
                Binding::NodeTexels | Binding::LeafTexels => DescriptorType::UNIFORM_TEXEL_BUFFER,
                _ => DescriptorType::STORAGE_BUFFER,
            }),
            LayoutKind::Denoise => DenoiseBinding::table(|_| DescriptorType::STORAGE_BUFFER),
            LayoutKind::Upscale => UpscaleBinding::table(|_| DescriptorType::STORAGE_BUFFER),
            LayoutKind::Neural => NeuralBinding::table(|_| DescriptorType::STORAGE_BUFFER),
        }
    }

    /// The push-constant range of its kernels, in bytes: GpuPush's size, or
    /// GpuNeuralPush's, which carries the layer's buffer addresses.
    pub fn push_bytes(self) -> usize {
        match self {
            LayoutKind::Neural => std::mem::size_of::<crate::gpu_types::GpuNeuralPush>(),
            _ => std::mem::size_of::<crate::gpu_types::GpuPush>(),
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

binding_enum! {
    /// The denoiser's bindings (shaders/denoise/denoise.glsl).
    pub enum DenoiseBinding {
        /// Mean radiance and sample count.
        ColorIn = 0 => "ColorIn",
        /// Albedo and depth (film.rs: Aovs).
        AlbedoIn = 1 => "AlbedoIn",
        /// Normal and coverage.
        NormalIn = 2 => "NormalIn",
        /// Luminance moments and emitter fraction.
        MomentsIn = 3 => "MomentsIn",
        /// Demodulated illumination and its variance: each a-trous pass
        /// reads one and writes the other.
        IllumIn = 4 => "IllumIn",
        IllumOut = 5 => "IllumOut",
        /// Shading normal and depth.
        Guide = 6 => "GuideBuf",
        /// Depth gradient, demodulation albedo, filtered flag.
        Gradient = 7 => "GradBuf",
        ColorOut = 8 => "ColorOut",
        /// Per level: 3x3 means of the luminance and the variance.
        Prefiltered = 9 => "Prefiltered",
    }
}

binding_enum! {
    /// The upscaler's bindings (shaders/upscale.comp): the low-resolution
    /// render's four buffers, the full-resolution guide pass's colour,
    /// albedo and normal, the output.
    pub enum UpscaleBinding {
        LowColor = 0 => "LowColor",
        LowAlbedo = 1 => "LowAlbedo",
        LowNormal = 2 => "LowNormal",
        LowMoments = 3 => "LowMoments",
        GuideColor = 4 => "GuideColor",
        GuideAlbedo = 5 => "GuideAlbedo",
        GuideNormal = 6 => "GuideNormal",
        ColorOut = 7 => "ColorOut",
    }
}

binding_enum! {
    /// The neural denoiser's bindings (shaders/denoise/neural.glsl): the
    /// render and its AOVs as the a-trous filter reads them, the denoised
    /// colour. The tensors and weights go by device address
    /// (GpuNeuralPush).
    pub enum NeuralBinding {
        ColorIn = 0 => "NnColorIn",
        AlbedoIn = 1 => "NnAlbedoIn",
        NormalIn = 2 => "NnNormalIn",
        MomentsIn = 3 => "NnMomentsIn",
        ColorOut = 4 => "NnColorOut",
    }
}
