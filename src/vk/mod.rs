//! The Vulkan layer: one file per object family. Every type owns its handle and
//! frees it in `Drop`; resources hold an `Arc<Device>`, the device holds an
//! `Arc<Instance>`, so destruction order is right by construction.

pub mod buffer;
pub mod command;
pub mod descriptor;
pub mod device;
pub mod instance;
pub mod pipeline;
pub mod query;
pub mod spirv;

pub use buffer::Buffer;
pub use command::{CommandContext, Recorder};
pub use descriptor::{DescriptorSet, DescriptorSetLayout};
pub use device::{Device, DeviceInfo};
pub use instance::{Instance, ValidationMessage, ValidationSink};
pub use pipeline::ComputePipeline;
pub use query::TimestampPool;
