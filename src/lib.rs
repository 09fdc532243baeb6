//! vkwave: a ray tracer on plain Vulkan compute, with a megakernel and (later) a
//! wavefront architecture over the same GLSL.

pub mod accel;
pub mod bench;
pub mod error;
pub mod farm;
pub mod film;
pub mod gpu_types;
pub mod quality;
pub mod radiosity;
pub mod render;
pub mod scene;
pub mod vk;

pub mod shaders {
    //! SPIR-V of every shader variant, compiled by `build.rs`.
    include!(concat!(env!("OUT_DIR"), "/shaders.rs"));
}

pub use error::{Error, Result};
