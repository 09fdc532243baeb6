//! The crate's error type: every failure names what went wrong and where
//! (which Vulkan call, which buffer and how large, which pass, which file).

use ash::vk;
use std::path::PathBuf;

/// The packages that give a Debian/Ubuntu machine a Vulkan loader, the CPU
/// driver (lavapipe) and the validation layers.
pub const INSTALL_HINT: &str = "install a Vulkan driver and the loader; on Debian/Ubuntu: \
     sudo apt-get install -y libvulkan1 mesa-vulkan-drivers vulkan-validationlayers";

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("no Vulkan loader could be opened ({0}); {INSTALL_HINT}")]
    NoLoader(String),
    #[error("no Vulkan device with a compute queue was found; {INSTALL_HINT}")]
    NoDevice,
    #[error("no Vulkan device matches '{wanted}'; available: {available}")]
    DeviceNotFound { wanted: String, available: String },
    #[error("device '{device}' lacks {what}")]
    Unsupported { device: String, what: String },
    #[error("the validation layer VK_LAYER_KHRONOS_validation is not installed; {INSTALL_HINT}")]
    NoValidationLayer,
    #[error("{call} failed: {result:?}")]
    Vk {
        call: &'static str,
        result: vk::Result,
    },
    #[error("out of device memory allocating buffer '{name}' ({size} bytes): {detail}")]
    OutOfMemory {
        name: String,
        size: u64,
        detail: String,
    },
    #[error("allocating buffer '{name}' ({size} bytes) failed: {detail}")]
    Alloc {
        name: String,
        size: u64,
        detail: String,
    },
    #[error("the device was lost while running {passes}")]
    DeviceLost { passes: String },
    #[error("{passes} did not finish within {seconds} s (a shader stuck in a loop?)")]
    Timeout { passes: String, seconds: u64 },
    #[error("GPU fault in {pass}: {detail}")]
    GpuFault { pass: String, detail: String },
    #[error("scene is over the device's limits: {0}")]
    OverLimits(String),
    #[error("scene '{scene}': {detail}")]
    Scene { scene: String, detail: String },
    #[error("glTF file {path}: {detail}")]
    Gltf { path: PathBuf, detail: String },
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("writing image {path}: {detail}")]
    Image { path: PathBuf, detail: String },
    #[error("invalid argument: {0}")]
    Invalid(String),
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Attaches the Vulkan call's name to a raw `vk::Result`.
pub trait VkContext<T> {
    fn vk(self, call: &'static str) -> Result<T>;
}

impl<T> VkContext<T> for std::result::Result<T, vk::Result> {
    fn vk(self, call: &'static str) -> Result<T> {
        self.map_err(|result| Error::Vk { call, result })
    }
}
