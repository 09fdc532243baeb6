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

/// (binding, type) for the descriptor set layout.
pub fn layout() -> Vec<(u32, DescriptorType)> {
    ALL.iter()
        .map(|&b| {
            let ty = if b == Binding::Frame {
                DescriptorType::UNIFORM_BUFFER
            } else {
                DescriptorType::STORAGE_BUFFER
            };
            (b as u32, ty)
        })
        .collect()
}
