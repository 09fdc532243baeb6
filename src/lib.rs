//! vkwave: a ray tracer on plain Vulkan compute.
pub mod shaders {
    //! SPIR-V of every shader variant, compiled by `build.rs`.
    include!(concat!(env!("OUT_DIR"), "/shaders.rs"));
}
