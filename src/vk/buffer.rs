//! Buffers with their gpu-allocator memory. Device-local buffers are filled and
//! read through staging copies (see `CommandContext::upload` / `download`);
//! host-visible ones (uniforms, staging) are written and read in place.

use crate::error::{Error, Result, VkContext};
use crate::vk::Device;
use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// Smallest buffer created: zero-sized buffers are invalid in Vulkan, and empty
/// scene arrays (no spheres, no lights) still need something bound.
pub const MIN_BUFFER_BYTES: u64 = 16;

pub struct Buffer {
    device: Arc<Device>,
    pub raw: vk::Buffer,
    allocation: Option<Allocation>,
    pub size: u64,
    pub name: String,
    /// Its whole range as RGBA32UI texels, made on first use (texel_view).
    texel_view: std::sync::OnceLock<vk::BufferView>,
}

impl Buffer {
    /// Creates a buffer of at least `size` bytes. A storage buffer larger than
    /// the device's `maxStorageBufferRange` is refused with an error naming it.
    pub fn new(
        device: &Arc<Device>,
        name: &str,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
    ) -> Result<Buffer> {
        let size = size.max(MIN_BUFFER_BYTES);
        let info = &device.info;
        if usage.contains(vk::BufferUsageFlags::STORAGE_BUFFER) && size > info.max_buffer_bytes() {
            return Err(Error::OverLimits(format!(
                "buffer '{name}' needs {size} bytes but {} binds at most {} bytes per storage buffer",
                info.name,
                info.max_buffer_bytes()
            )));
        }
        let create = vk::BufferCreateInfo::default()
            .size(size)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        let raw = unsafe { device.raw.create_buffer(&create, None) }.vk("vkCreateBuffer")?;
        let requirements = unsafe { device.raw.get_buffer_memory_requirements(raw) };
        let allocation = device.allocator().allocate(&AllocationCreateDesc {
            name,
            requirements,
            location,
            linear: true,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        });
        let allocation = match allocation {
            Ok(a) => a,
            Err(e) => {
                unsafe { device.raw.destroy_buffer(raw, None) };
                let detail = e.to_string();
                return Err(match e {
                    gpu_allocator::AllocationError::OutOfMemory => Error::OutOfMemory {
                        name: name.into(),
                        size,
                        detail,
                    },
                    _ => Error::Alloc {
                        name: name.into(),
                        size,
                        detail,
                    },
                });
            }
        };
        let bound = unsafe {
            device
                .raw
                .bind_buffer_memory(raw, allocation.memory(), allocation.offset())
        };
        if let Err(result) = bound {
            let _ = device.allocator().free(allocation);
            unsafe { device.raw.destroy_buffer(raw, None) };
            return Err(Error::Vk {
                call: "vkBindBufferMemory",
                result,
            });
        }
        device.set_name(raw, name);
        Ok(Buffer {
            device: Arc::clone(device),
            raw,
            allocation: Some(allocation),
            size,
            name: name.to_string(),
            texel_view: std::sync::OnceLock::new(),
        })
    }

    /// A device-local storage buffer that can be copied to and from and hold
    /// indirect dispatch arguments.
    pub fn storage(device: &Arc<Device>, name: &str, size: u64) -> Result<Buffer> {
        Buffer::new(
            device,
            name,
            size,
            vk::BufferUsageFlags::STORAGE_BUFFER
                | vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER
                | vk::BufferUsageFlags::TRANSFER_DST
                | vk::BufferUsageFlags::TRANSFER_SRC
                | vk::BufferUsageFlags::INDIRECT_BUFFER
                | vk::BufferUsageFlags::SHADER_DEVICE_ADDRESS,
            MemoryLocation::GpuOnly,
        )
    }

    /// The buffer's device address (a storage buffer: Buffer::storage), for
    /// kernels that read it through a buffer reference.
    pub fn device_address(&self) -> u64 {
        let info = vk::BufferDeviceAddressInfo::default().buffer(self.raw);
        unsafe { self.device.raw.get_buffer_device_address(&info) }
    }

    /// Writes `bytes` at offset 0 of a host-visible buffer.
    pub fn write(&mut self, bytes: &[u8]) -> Result<()> {
        let name = self.name.clone();
        let slice = self
            .allocation
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .ok_or_else(|| Error::Invalid(format!("buffer '{name}' is not host-visible")))?;
        if bytes.len() > slice.len() {
            return Err(Error::Invalid(format!(
                "writing {} bytes into buffer '{name}' of {} bytes",
                bytes.len(),
                slice.len()
            )));
        }
        slice[..bytes.len()].copy_from_slice(bytes);
        Ok(())
    }

    /// The contents of a host-visible buffer.
    pub fn read(&self) -> Result<&[u8]> {
        self.allocation
            .as_ref()
            .and_then(|a| a.mapped_slice())
            .map(|s| &s[..self.size as usize])
            .ok_or_else(|| Error::Invalid(format!("buffer '{}' is not host-visible", self.name)))
    }

    /// A view of the whole buffer as RGBA32UI texels (a uniform texel
    /// buffer: Buffer::storage), made on first use and kept. Refused when
    /// its texels are more than the device's maxTexelBufferElements.
    pub fn texel_view(&self) -> Result<vk::BufferView> {
        if let Some(&v) = self.texel_view.get() {
            return Ok(v);
        }
        let texels = self.size / 16;
        if !self.device.info.texel_rows_fit(self.size) {
            return Err(Error::OverLimits(format!(
                "buffer '{}' is {texels} texels but {} views at most {} per texel buffer",
                self.name, self.device.info.name, self.device.info.max_texel_buffer_elements
            )));
        }
        let info = vk::BufferViewCreateInfo::default()
            .buffer(self.raw)
            .format(vk::Format::R32G32B32A32_UINT)
            .offset(0)
            .range(texels * 16);
        let view =
            unsafe { self.device.raw.create_buffer_view(&info, None) }.vk("vkCreateBufferView")?;
        match self.texel_view.set(view) {
            Ok(()) => Ok(view),
            Err(view) => {
                unsafe { self.device.raw.destroy_buffer_view(view, None) };
                Ok(*self.texel_view.get().expect("set"))
            }
        }
    }

    /// Descriptor info covering the whole buffer.
    pub fn descriptor(&self) -> vk::DescriptorBufferInfo {
        vk::DescriptorBufferInfo::default()
            .buffer(self.raw)
            .offset(0)
            .range(vk::WHOLE_SIZE)
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        if let Some(v) = self.texel_view.take() {
            unsafe { self.device.raw.destroy_buffer_view(v, None) };
        }
        if let Some(a) = self.allocation.take() {
            let _ = self.device.allocator().free(a);
        }
        unsafe { self.device.raw.destroy_buffer(self.raw, None) };
    }
}
