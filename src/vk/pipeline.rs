//! Compute pipelines from SPIR-V, with their pipeline layout (one descriptor
//! set plus push constants). Creation time is kept: lavapipe compiles each
//! pipeline through LLVM here, which is the dominant start-up cost.

use crate::error::{Error, Result, VkContext};
use crate::vk::{DescriptorSetLayout, Device};
use ash::vk;
use std::sync::Arc;
use std::time::{Duration, Instant};

pub struct ComputePipeline {
    device: Arc<Device>,
    pub name: String,
    pub raw: vk::Pipeline,
    pub layout: vk::PipelineLayout,
    /// The layout of its descriptor set: the bindings its SPIR-V declares,
    /// no others (vk::spirv), so that no kernel needs more per stage than
    /// it reads.
    pub set_layout: DescriptorSetLayout,
    /// Wall time of vkCreateComputePipelines (shader compilation in the driver).
    pub create_time: Duration,
    /// The module's LocalSize: what a dispatch's group count is counted in.
    pub local_size: [u32; 3],
}

impl ComputePipeline {
    /// The pipeline of a compute module whose specialization constants are
    /// already frozen into it (`vk::spirv::freeze_specialization` says
    /// why): no specialization info is passed.
    pub fn new(
        device: &Arc<Device>,
        name: &str,
        words: &[u32],
        push_constant_bytes: u32,
    ) -> Result<ComputePipeline> {
        let bindings = crate::vk::spirv::buffer_bindings(words)
            .ok_or_else(|| Error::Invalid(format!("SPIR-V of '{name}' is malformed")))?;
        let set_layout = DescriptorSetLayout::new(device, &bindings)?;
        let needs = crate::vk::spirv::workgroup_needs(words)
            .ok_or_else(|| Error::Invalid(format!("SPIR-V of '{name}' has no LocalSize")))?;
        device
            .info
            .check_workgroup(name, needs)
            .map_err(Error::OverLimits)?;
        let module_info = vk::ShaderModuleCreateInfo::default().code(words);
        let raw_dev = &device.raw;
        let module = unsafe { raw_dev.create_shader_module(&module_info, None) }
            .vk("vkCreateShaderModule")?;
        let set_layouts = [set_layout.raw];
        let ranges = [vk::PushConstantRange::default()
            .stage_flags(vk::ShaderStageFlags::COMPUTE)
            .offset(0)
            .size(push_constant_bytes)];
        let mut layout_info = vk::PipelineLayoutCreateInfo::default().set_layouts(&set_layouts);
        if push_constant_bytes > 0 {
            layout_info = layout_info.push_constant_ranges(&ranges);
        }
        let layout = match unsafe { raw_dev.create_pipeline_layout(&layout_info, None) } {
            Ok(l) => l,
            Err(result) => {
                unsafe { raw_dev.destroy_shader_module(module, None) };
                return Err(Error::Vk {
                    call: "vkCreatePipelineLayout",
                    result,
                });
            }
        };
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(module)
            .name(c"main");
        let info = [vk::ComputePipelineCreateInfo::default()
            .stage(stage)
            .layout(layout)];
        let start = Instant::now();
        let created =
            unsafe { raw_dev.create_compute_pipelines(vk::PipelineCache::null(), &info, None) };
        let create_time = start.elapsed();
        unsafe { raw_dev.destroy_shader_module(module, None) };
        let raw = match created {
            Ok(p) => p[0],
            Err((_, result)) => {
                unsafe { raw_dev.destroy_pipeline_layout(layout, None) };
                return Err(Error::Vk {
                    call: "vkCreateComputePipelines",
                    result,
                });
            }
        };
        device.set_name(raw, name);
        Ok(ComputePipeline {
            device: Arc::clone(device),
            name: name.to_string(),
            raw,
            layout,
            set_layout,
            create_time,
            local_size: needs.size,
        })
    }

    /// Workgroups for `invocations` along x (the module's local size, read
    /// from its SPIR-V, so a dispatch follows the shader's layout line).
    pub fn groups_for(&self, invocations: u32) -> u32 {
        invocations.div_ceil(self.local_size[0].max(1))
    }
}

impl Drop for ComputePipeline {
    fn drop(&mut self) {
        unsafe {
            self.device.raw.destroy_pipeline(self.raw, None);
            self.device.raw.destroy_pipeline_layout(self.layout, None);
        }
    }
}
