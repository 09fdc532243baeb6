//! Physical device discovery and selection, the logical device, its compute
//! queue and the gpu-allocator instance that every buffer comes from.

use crate::error::{Error, Result, VkContext};
use crate::vk::Instance;
use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};
use std::mem::ManuallyDrop;
use std::sync::{Arc, Mutex, MutexGuard};

/// What vkwave needs to know about a physical device: identity and the limits
/// that shape batching and dispatches.

#[derive(Clone, Debug)]
pub struct DeviceInfo {
    pub index: usize,
    pub handle: vk::PhysicalDevice,
    pub name: String,
    pub device_type: vk::PhysicalDeviceType,
    pub api_version: u32,
    pub driver: String,
    pub queue_family: u32,
    pub timestamp_valid_bits: u32,
    pub timestamp_period_ns: f32,
    pub max_storage_buffer_range: u64,
    /// maxTexelBufferElements: the most texels one texel-buffer view holds.
    pub max_texel_buffer_elements: u32,
    pub max_memory_allocation_size: u64,
    pub max_compute_work_group_count: [u32; 3],
    /// maxComputeWorkGroupSize, maxComputeWorkGroupInvocations and
    /// maxComputeSharedMemorySize: each pipeline's workgroup is checked
    /// against them when it is made (vk::spirv::workgroup_needs).
    pub max_compute_work_group_size: [u32; 3],
    pub max_compute_work_group_invocations: u32,
    pub max_compute_shared_memory_size: u32,
    pub max_push_constants_size: u32,
    pub max_per_stage_storage_buffers: u32,
    pub subgroup_size: u32,
    pub subgroup_arithmetic: bool,
    /// Buffer device addresses (Vulkan 1.2's bufferDeviceAddress feature):
    /// the kernels read the acceleration structure through them.
    pub buffer_device_address: bool,
    pub device_local_bytes: u64,
    /// VK_KHR_portability_subset is listed (a layered implementation such
    /// as MoltenVK): the spec requires enabling it.
    pub portability_subset: bool,
}

impl DeviceInfo {
    /// Mesa's lavapipe (its device is named "llvmpipe (LLVM ...)").
    pub fn is_lavapipe(&self) -> bool {
        self.name.to_lowercase().contains("llvmpipe")
    }

    /// Whether kernel `name`'s workgroup (`needs`) fits this device: its
    /// size per axis, its invocations and its shared memory; an error
    /// naming the kernel and the limit otherwise (Vulkan guarantees only
    /// 128 x 128 x 64, 128 invocations and 16 KiB).
    pub fn check_workgroup(
        &self,
        name: &str,
        needs: crate::vk::spirv::WorkgroupNeeds,
    ) -> Result<(), String> {
        let [x, y, z] = needs.size;
        let max = self.max_compute_work_group_size;
        if x > max[0] || y > max[1] || z > max[2] {
            return Err(format!(
                "kernel '{name}' runs workgroups of {x} x {y} x {z}, over {}'s maxComputeWorkGroupSize {} x {} x {}",
                self.name, max[0], max[1], max[2]
            ));
        }
        let invocations = x as u64 * y as u64 * z as u64;
        if invocations > self.max_compute_work_group_invocations as u64 {
            return Err(format!(
                "kernel '{name}' runs {invocations} invocations a workgroup, over {}'s maxComputeWorkGroupInvocations {}",
                self.name, self.max_compute_work_group_invocations
            ));
        }
        if needs.shared_bytes > self.max_compute_shared_memory_size {
            return Err(format!(
                "kernel '{name}' needs {} bytes of shared memory, over {}'s maxComputeSharedMemorySize {}",
                needs.shared_bytes, self.name, self.max_compute_shared_memory_size
            ));
        }
        Ok(())
    }

    pub fn type_name(&self) -> &'static str {
        match self.device_type {
            vk::PhysicalDeviceType::DISCRETE_GPU => "discrete GPU",
            vk::PhysicalDeviceType::INTEGRATED_GPU => "integrated GPU",
            vk::PhysicalDeviceType::VIRTUAL_GPU => "virtual GPU",
            vk::PhysicalDeviceType::CPU => "CPU",
            _ => "other",
        }
    }

    /// Preference order when nothing is asked for: discrete, integrated,
    /// virtual, CPU; among CPU implementations lavapipe (llvmpipe) before
    /// the others (SwiftShader runs vkwave's passes 3-20x slower).
    fn rank(&self) -> (u32, u32) {
        let kind = match self.device_type {
            vk::PhysicalDeviceType::DISCRETE_GPU => 0,
            vk::PhysicalDeviceType::INTEGRATED_GPU => 1,
            vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
            vk::PhysicalDeviceType::CPU => 3,
            _ => 4,
        };
        (kind, u32::from(!self.is_lavapipe()))
    }

    /// The largest buffer vkwave binds as one storage buffer on this device.
    pub fn max_buffer_bytes(&self) -> u64 {
        self.max_storage_buffer_range
            .min(self.max_memory_allocation_size)
    }

    /// Whether `bytes` of 16-byte rows fit one RGBA32UI texel-buffer view
    /// (maxTexelBufferElements).
    pub fn texel_rows_fit(&self, bytes: u64) -> bool {
        bytes.div_ceil(16) <= self.max_texel_buffer_elements as u64
    }
}

/// Lists every physical device that has a compute queue.
pub fn enumerate(instance: &Instance) -> Result<Vec<DeviceInfo>> {
    let raw = &instance.raw;
    let handles = unsafe { raw.enumerate_physical_devices() }.vk("vkEnumeratePhysicalDevices")?;
    let mut out = Vec::new();
    for (index, &handle) in handles.iter().enumerate() {
        let mut subgroup = vk::PhysicalDeviceSubgroupProperties::default();
        let mut driver = vk::PhysicalDeviceDriverProperties::default();
        let mut props2 = vk::PhysicalDeviceProperties2::default()
            .push_next(&mut subgroup)
            .push_next(&mut driver);
        unsafe { raw.get_physical_device_properties2(handle, &mut props2) };
        let props = props2.properties;
        let families = unsafe { raw.get_physical_device_queue_family_properties(handle) };
        // Prefer a compute queue with timestamps; any compute queue will do.
        let family = families
            .iter()
            .enumerate()
            .filter(|(_, f)| f.queue_flags.contains(vk::QueueFlags::COMPUTE))
            .max_by_key(|(_, f)| f.timestamp_valid_bits > 0);
        let Some((family_index, family)) = family else {
            continue;
        };
        let memory = unsafe { raw.get_physical_device_memory_properties(handle) };
        let device_local_bytes = memory.memory_heaps[..memory.memory_heap_count as usize]
            .iter()
            .filter(|h| h.flags.contains(vk::MemoryHeapFlags::DEVICE_LOCAL))
            .map(|h| h.size)
            .max()
            .unwrap_or(0);
        let name = props
            .device_name_as_c_str()
            .map(|c| c.to_string_lossy().into_owned())
            .unwrap_or_else(|_| "unnamed".into());
        // driverInfo (Mesa's "Mesa 25.0.7-2~bpo12+1 (LLVM 15.0.6)"), else
        // driverName and driverVersion (SwiftShader leaves driverInfo empty).
        let text = |c: std::result::Result<&std::ffi::CStr, _>| {
            c.map(|c: &std::ffi::CStr| c.to_string_lossy().trim().to_string())
                .unwrap_or_default()
        };
        let driver_name = match (
            text(driver.driver_info_as_c_str()),
            text(driver.driver_name_as_c_str()),
        ) {
            (info, _) if !info.is_empty() => info,
            (_, name) => {
                let v = props.driver_version;
                let version = format!(
                    "{}.{}.{}",
                    vk::api_version_major(v),
                    vk::api_version_minor(v),
                    vk::api_version_patch(v)
                );
                if name.is_empty() {
                    version
                } else {
                    format!("{name} {version}")
                }
            }
        };
        let l = &props.limits;
        let buffer_device_address = props.api_version >= vk::API_VERSION_1_2 && {
            let mut v12 = vk::PhysicalDeviceVulkan12Features::default();
            let mut f2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut v12);
            unsafe { raw.get_physical_device_features2(handle, &mut f2) };
            v12.buffer_device_address == vk::TRUE
        };
        out.push(DeviceInfo {
            index,
            handle,
            name,
            device_type: props.device_type,
            api_version: props.api_version,
            driver: driver_name,
            queue_family: family_index as u32,
            timestamp_valid_bits: family.timestamp_valid_bits,
            timestamp_period_ns: l.timestamp_period,
            max_storage_buffer_range: l.max_storage_buffer_range as u64,
            max_texel_buffer_elements: l.max_texel_buffer_elements,
            max_memory_allocation_size: {
                let mut m3 = vk::PhysicalDeviceMaintenance3Properties::default();
                let mut p2 = vk::PhysicalDeviceProperties2::default().push_next(&mut m3);
                unsafe { raw.get_physical_device_properties2(handle, &mut p2) };
                m3.max_memory_allocation_size
            },
            max_compute_work_group_count: l.max_compute_work_group_count,
            max_compute_work_group_size: l.max_compute_work_group_size,
            max_compute_work_group_invocations: l.max_compute_work_group_invocations,
            max_compute_shared_memory_size: l.max_compute_shared_memory_size,
            max_push_constants_size: l.max_push_constants_size,
            max_per_stage_storage_buffers: l.max_per_stage_descriptor_storage_buffers,
            subgroup_size: subgroup.subgroup_size,
            subgroup_arithmetic: subgroup
                .supported_operations
                .contains(vk::SubgroupFeatureFlags::ARITHMETIC | vk::SubgroupFeatureFlags::BASIC)
                && subgroup
                    .supported_stages
                    .contains(vk::ShaderStageFlags::COMPUTE),
            buffer_device_address,
            device_local_bytes,
            portability_subset: unsafe { raw.enumerate_device_extension_properties(handle) }
                .unwrap_or_default()
                .iter()
                .any(|e| {
                    e.extension_name_as_c_str()
                        .is_ok_and(|n| n == ash::khr::portability_subset::NAME)
                }),
        });
    }
    Ok(out)
}

/// Picks a device: `wanted` is an index or a case-insensitive part of the name;
/// without it, the best kind (discrete GPU first, CPU last).
pub fn select<'a>(devices: &'a [DeviceInfo], wanted: Option<&str>) -> Result<&'a DeviceInfo> {
    if devices.is_empty() {
        return Err(Error::NoDevice);
    }
    let Some(wanted) = wanted.map(str::trim).filter(|w| !w.is_empty()) else {
        return Ok(devices.iter().min_by_key(|d| (d.rank(), d.index)).unwrap());
    };
    let found = match wanted.parse::<usize>() {
        Ok(i) => devices.iter().find(|d| d.index == i),
        Err(_) => {
            let w = wanted.to_lowercase();
            devices.iter().find(|d| d.name.to_lowercase().contains(&w))
        }
    };
    found.ok_or_else(|| Error::DeviceNotFound {
        wanted: wanted.to_string(),
        available: devices
            .iter()
            .map(|d| format!("{}: {}", d.index, d.name))
            .collect::<Vec<_>>()
            .join(", "),
    })
}

/// The logical device with one compute queue and the memory allocator.
pub struct Device {
    pub instance: Arc<Instance>,
    pub info: DeviceInfo,
    pub raw: ash::Device,
    pub queue: vk::Queue,
    pub debug_utils: Option<ash::ext::debug_utils::Device>,
    allocator: ManuallyDrop<Mutex<Allocator>>,
}

impl Device {
    /// Creates the logical device for `info`. Requires subgroup arithmetic in
    /// compute shaders (used for aggregated counters).
    pub fn new(instance: Arc<Instance>, info: &DeviceInfo) -> Result<Arc<Device>> {
        if !info.subgroup_arithmetic {
            return Err(Error::Unsupported {
                device: info.name.clone(),
                what: "subgroup arithmetic operations in compute shaders".into(),
            });
        }
        let required = crate::render::required_storage_buffers();
        if info.max_per_stage_storage_buffers < required {
            return Err(Error::Unsupported {
                device: info.name.clone(),
                what: format!(
                    "{required} storage buffers per stage (it has {})",
                    info.max_per_stage_storage_buffers
                ),
            });
        }
        let priorities = [1.0f32];
        let queue_info = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(info.queue_family)
            .queue_priorities(&priorities)];
        if !info.buffer_device_address {
            return Err(Error::Unsupported {
                device: info.name.clone(),
                what: "buffer device addresses (Vulkan 1.2 bufferDeviceAddress)".into(),
            });
        }
        let features = vk::PhysicalDeviceFeatures::default();
        let mut v12 = vk::PhysicalDeviceVulkan12Features::default().buffer_device_address(true);
        let extensions: Vec<*const std::ffi::c_char> = if info.portability_subset {
            vec![ash::khr::portability_subset::NAME.as_ptr()]
        } else {
            Vec::new()
        };
        let create_info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queue_info)
            .enabled_features(&features)
            .enabled_extension_names(&extensions)
            .push_next(&mut v12);
        let raw = unsafe { instance.raw.create_device(info.handle, &create_info, None) }
            .vk("vkCreateDevice")?;
        let queue = unsafe { raw.get_device_queue(info.queue_family, 0) };
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: instance.raw.clone(),
            device: raw.clone(),
            physical_device: info.handle,
            debug_settings: Default::default(),
            buffer_device_address: true,
            allocation_sizes: Default::default(),
        });
        let allocator = match allocator {
            Ok(a) => a,
            Err(e) => {
                unsafe { raw.destroy_device(None) };
                return Err(Error::Alloc {
                    name: "allocator".into(),
                    size: 0,
                    detail: e.to_string(),
                });
            }
        };
        let debug_utils = instance
            .has_debug_utils()
            .then(|| ash::ext::debug_utils::Device::new(&instance.raw, &raw));
        Ok(Arc::new(Device {
            instance,
            info: info.clone(),
            raw,
            queue,
            debug_utils,
            allocator: ManuallyDrop::new(Mutex::new(allocator)),
        }))
    }

    /// Opens the device chosen by `wanted` (or the `VKWAVE_DEVICE` variable).
    pub fn open(instance: Arc<Instance>, wanted: Option<&str>) -> Result<Arc<Device>> {
        let devices = enumerate(&instance)?;
        let env = std::env::var("VKWAVE_DEVICE").ok();
        let wanted = wanted.or(env.as_deref());
        let info = select(&devices, wanted)?.clone();
        Device::new(instance, &info)
    }

    pub(crate) fn allocator(&self) -> MutexGuard<'_, Allocator> {
        self.allocator.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Names a Vulkan object for validation messages and capture tools.
    pub fn set_name<H: vk::Handle>(&self, handle: H, name: &str) {
        if let Some(du) = &self.debug_utils {
            if let Ok(cname) = std::ffi::CString::new(name) {
                let info = vk::DebugUtilsObjectNameInfoEXT::default()
                    .object_handle(handle)
                    .object_name(&cname);
                let _ = unsafe { du.set_debug_utils_object_name(&info) };
            }
        }
    }
}

impl Drop for Device {
    fn drop(&mut self) {
        unsafe {
            let _ = self.raw.device_wait_idle();
            ManuallyDrop::drop(&mut self.allocator);
            self.raw.destroy_device(None);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn device(index: usize, name: &str, device_type: vk::PhysicalDeviceType) -> DeviceInfo {
        DeviceInfo {
            index,
            handle: vk::PhysicalDevice::null(),
            name: name.into(),
            device_type,
            api_version: vk::API_VERSION_1_3,
            driver: String::new(),
            queue_family: 0,
            timestamp_valid_bits: 64,
            timestamp_period_ns: 1.0,
            max_storage_buffer_range: 1 << 27,
            max_texel_buffer_elements: 1 << 27,
            max_memory_allocation_size: 1 << 30,
            max_compute_work_group_count: [65535; 3],
            max_compute_work_group_size: [1024, 1024, 64],
            max_compute_work_group_invocations: 1024,
            max_compute_shared_memory_size: 32768,
            max_push_constants_size: 128,
            max_per_stage_storage_buffers: 32,
            subgroup_size: 8,
            subgroup_arithmetic: true,
            buffer_device_address: true,
            device_local_bytes: 1 << 30,
            portability_subset: false,
        }
    }

    /// Without --device: the best kind first, and among CPU
    /// implementations lavapipe before SwiftShader whichever the loader
    /// lists first; --device picks by index or by part of the name.
    #[test]
    fn texel_rows_fit_the_texel_buffer_limit() {
        let mut d = device(0, "swiftshader", vk::PhysicalDeviceType::CPU);
        d.max_texel_buffer_elements = 65536;
        assert!(d.texel_rows_fit(65536 * 16));
        assert!(!d.texel_rows_fit(65536 * 16 + 1));
        assert!(d.texel_rows_fit(0));
    }

    #[test]
    fn a_workgroup_over_a_limit_is_refused_naming_the_kernel_and_the_limit() {
        use crate::vk::spirv::WorkgroupNeeds;
        // Vulkan's guaranteed minimums.
        let mut d = device(0, "small", vk::PhysicalDeviceType::INTEGRATED_GPU);
        d.max_compute_work_group_size = [128, 128, 64];
        d.max_compute_work_group_invocations = 128;
        d.max_compute_shared_memory_size = 16384;
        let needs = |size, shared_bytes| WorkgroupNeeds { size, shared_bytes };
        assert!(d.check_workgroup("k", needs([128, 1, 1], 16384)).is_ok());
        assert!(d.check_workgroup("k", needs([8, 16, 1], 0)).is_ok());
        let e = d
            .check_workgroup("select", needs([256, 1, 1], 0))
            .unwrap_err();
        assert!(
            e.contains("'select'") && e.contains("maxComputeWorkGroupSize 128"),
            "{e}"
        );
        let e = d.check_workgroup("k", needs([16, 16, 1], 0)).unwrap_err();
        assert!(
            e.contains("256 invocations") && e.contains("maxComputeWorkGroupInvocations 128"),
            "{e}"
        );
        let e = d
            .check_workgroup("k", needs([64, 1, 1], 16385))
            .unwrap_err();
        assert!(
            e.contains("16385 bytes") && e.contains("maxComputeSharedMemorySize 16384"),
            "{e}"
        );
    }

    #[test]
    fn the_default_device_is_the_fastest_kind_and_lavapipe_among_cpus() {
        let cpu = vk::PhysicalDeviceType::CPU;
        let swiftshader = device(0, "SwiftShader Device (Subzero)", cpu);
        let lavapipe = device(1, "llvmpipe (LLVM 15.0.6, 256 bits)", cpu);
        let both = [swiftshader.clone(), lavapipe.clone()];
        assert_eq!(select(&both, None).unwrap().index, 1);
        assert_eq!(select(&both, Some("swiftshader")).unwrap().index, 0);
        assert_eq!(select(&both, Some("0")).unwrap().index, 0);
        let gpu = device(2, "NVIDIA H100", vk::PhysicalDeviceType::DISCRETE_GPU);
        let all = [swiftshader, lavapipe, gpu];
        assert_eq!(select(&all, None).unwrap().index, 2);
        let e = select(&all, Some("radeon")).unwrap_err().to_string();
        assert!(e.contains("radeon") && e.contains("1: llvmpipe"), "{e}");
    }
}
