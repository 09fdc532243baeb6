//! Descriptor set layouts and sets (each set owns the small pools its
//! per-layout sets came from).

use crate::error::{Error, Result, VkContext};
use crate::vk::{Buffer, Device};
use ash::vk;
use std::sync::{Arc, Mutex};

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

/// What one binding of a set holds: a buffer range, or a texel view of one
/// (one-element arrays: what a descriptor write points at).
#[derive(Clone, Copy)]
enum Resource {
    Buffer([vk::DescriptorBufferInfo; 1]),
    Texels([vk::BufferView; 1]),
}

/// The buffers of a descriptor set, by binding, for every layout that
/// uses a subset of them: each pipeline's layout holds only the bindings
/// its kernel declares (ComputePipeline::set_layout), and the set made for
/// a layout, from a small pool of its own, is kept for the next dispatch.
pub struct DescriptorSet {
    device: Arc<Device>,
    buffers: Vec<(u32, vk::DescriptorType, Resource)>,
    made: Mutex<
        Vec<(
            vk::DescriptorSetLayout,
            vk::DescriptorPool,
            vk::DescriptorSet,
        )>,
    >,
}

impl DescriptorSet {
    /// The buffers for every binding of `layout` (the kernels' whole
    /// layout, of which each pipeline uses a part). `buffers` must name
    /// each binding of the layout.
    pub fn new(
        device: &Arc<Device>,
        layout: &DescriptorSetLayout,
        buffers: &[(u32, &Buffer)],
    ) -> Result<DescriptorSet> {
        let mut list = Vec::new();
        for &(b, ty) in &layout.bindings {
            let Some((_, buffer)) = buffers.iter().find(|&&(x, _)| x == b) else {
                return Err(Error::Invalid(format!(
                    "descriptor binding {b} has no buffer"
                )));
            };
            let resource = match ty {
                vk::DescriptorType::UNIFORM_TEXEL_BUFFER
                | vk::DescriptorType::STORAGE_TEXEL_BUFFER => {
                    Resource::Texels([buffer.texel_view()?])
                }
                _ => Resource::Buffer([buffer.descriptor()]),
            };
            list.push((b, ty, resource));
        }
        Ok(DescriptorSet {
            device: Arc::clone(device),
            buffers: list,
            made: Mutex::new(Vec::new()),
        })
    }

    /// The set for `layout` (a pipeline's), made on first use: each of its
    /// bindings must be one of this set's, of the same type.
    pub fn for_layout(&self, layout: &DescriptorSetLayout) -> Result<vk::DescriptorSet> {
        let mut made = self.made.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(&(_, _, set)) = made.iter().find(|(l, _, _)| *l == layout.raw) {
            return Ok(set);
        }
        let mut infos = Vec::new();
        for &(b, ty) in &layout.bindings {
            match self.buffers.iter().find(|(x, _, _)| *x == b) {
                Some(&(_, t, info)) if t == ty => infos.push((b, ty, info)),
                Some(&(_, t, _)) => {
                    return Err(Error::Invalid(format!(
                        "descriptor binding {b} is a {t:?} in the set and a {ty:?} in the pipeline's layout"
                    )))
                }
                None => {
                    return Err(Error::Invalid(format!(
                        "descriptor binding {b} has no buffer"
                    )))
                }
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
        let raw = &self.device.raw;
        let pool_info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(1)
            .pool_sizes(&sizes);
        let pool =
            unsafe { raw.create_descriptor_pool(&pool_info, None) }.vk("vkCreateDescriptorPool")?;
        let layouts = [layout.raw];
        let alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(pool)
            .set_layouts(&layouts);
        let set = match unsafe { raw.allocate_descriptor_sets(&alloc) } {
            Ok(s) => s[0],
            Err(result) => {
                unsafe { raw.destroy_descriptor_pool(pool, None) };
                return Err(Error::Vk {
                    call: "vkAllocateDescriptorSets",
                    result,
                });
            }
        };
        let writes: Vec<vk::WriteDescriptorSet> = infos
            .iter()
            .map(|(b, ty, r)| {
                let w = vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(*b)
                    .descriptor_type(*ty);
                match r {
                    Resource::Buffer(info) => w.buffer_info(info),
                    Resource::Texels(view) => w.texel_buffer_view(view),
                }
            })
            .collect();
        unsafe { raw.update_descriptor_sets(&writes, &[]) };
        made.push((layout.raw, pool, set));
        Ok(set)
    }
}

impl Drop for DescriptorSet {
    fn drop(&mut self) {
        let made = self.made.get_mut().unwrap_or_else(|e| e.into_inner());
        for &(_, pool, _) in made.iter() {
            unsafe { self.device.raw.destroy_descriptor_pool(pool, None) };
        }
    }
}
