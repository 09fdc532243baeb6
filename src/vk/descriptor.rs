//! Descriptor set layouts and sets (each set owns the small pool it came from).

use crate::error::{Error, Result, VkContext};
use crate::vk::{Buffer, Device};
use ash::vk;
use std::sync::Arc;

pub struct DescriptorSetLayout {
    device: Arc<Device>,
    pub raw: vk::DescriptorSetLayout,
    pub bindings: Vec<(u32, vk::DescriptorType)>,
}

impl DescriptorSetLayout {
    /// A compute-stage layout with one descriptor per (binding, type).
    pub fn new(
        device: &Arc<Device>,
        bindings: &[(u32, vk::DescriptorType)],
    ) -> Result<DescriptorSetLayout> {
        let vk_bindings: Vec<_> = bindings
            .iter()
            .map(|&(b, ty)| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(b)
                    .descriptor_type(ty)
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::COMPUTE)
            })
            .collect();
        let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&vk_bindings);
        let raw = unsafe { device.raw.create_descriptor_set_layout(&info, None) }
            .vk("vkCreateDescriptorSetLayout")?;
        Ok(DescriptorSetLayout {
            device: Arc::clone(device),
            raw,
            bindings: bindings.to_vec(),
        })
    }
}

impl Drop for DescriptorSetLayout {
    fn drop(&mut self) {
        unsafe {
            self.device
                .raw
                .destroy_descriptor_set_layout(self.raw, None)
        };
    }
}

pub struct DescriptorSet {
    device: Arc<Device>,
    pool: vk::DescriptorPool,
    pub raw: vk::DescriptorSet,
}

impl DescriptorSet {
    /// Allocates one set of `layout` and points every binding at its buffer.
    /// `buffers` must name each binding of the layout exactly once.
    pub fn new(
        device: &Arc<Device>,
        layout: &DescriptorSetLayout,
        buffers: &[(u32, &Buffer)],
    ) -> Result<DescriptorSet> {
        for &(b, _) in &layout.bindings {
            if !buffers.iter().any(|&(x, _)| x == b) {
                return Err(Error::Invalid(format!(
                    "descriptor binding {b} has no buffer"
                )));
            }
        }
        let mut sizes: Vec<vk::DescriptorPoolSize> = Vec::new();
        for &(_, ty) in &layout.bindings {
            match sizes.iter_mut().find(|s| s.ty == ty) {
                Some(s) => s.descriptor_count += 1,
                None => sizes.push(vk::DescriptorPoolSize {
                    ty,
                    descriptor_count: 1,
                }),
            }
        }
        let pool_info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(1)
            .pool_sizes(&sizes);
        let pool = unsafe { device.raw.create_descriptor_pool(&pool_info, None) }
            .vk("vkCreateDescriptorPool")?;
        let layouts = [layout.raw];
        let alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(pool)
            .set_layouts(&layouts);
        let raw = match unsafe { device.raw.allocate_descriptor_sets(&alloc) } {
            Ok(s) => s[0],
            Err(result) => {
                unsafe { device.raw.destroy_descriptor_pool(pool, None) };
                return Err(Error::Vk {
                    call: "vkAllocateDescriptorSets",
                    result,
                });
            }
        };
        let set = DescriptorSet {
            device: Arc::clone(device),
            pool,
            raw,
        };
        set.write(layout, buffers);
        Ok(set)
    }

    /// Re-points bindings at other buffers (the set must not be in use).
    pub fn write(&self, layout: &DescriptorSetLayout, buffers: &[(u32, &Buffer)]) {
        let infos: Vec<[vk::DescriptorBufferInfo; 1]> =
            buffers.iter().map(|(_, b)| [b.descriptor()]).collect();
        let writes: Vec<vk::WriteDescriptorSet> = buffers
            .iter()
            .zip(&infos)
            .filter_map(|((binding, _), info)| {
                let ty = layout
                    .bindings
                    .iter()
                    .find(|(b, _)| b == binding)
                    .map(|(_, t)| *t)?;
                Some(
                    vk::WriteDescriptorSet::default()
                        .dst_set(self.raw)
                        .dst_binding(*binding)
                        .descriptor_type(ty)
                        .buffer_info(info),
                )
            })
            .collect();
        unsafe { self.device.raw.update_descriptor_sets(&writes, &[]) };
    }
}

impl Drop for DescriptorSet {
    fn drop(&mut self) {
        unsafe { self.device.raw.destroy_descriptor_pool(self.pool, None) };
    }
}
