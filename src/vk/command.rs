//! Command recording and submission: one command pool, buffer and fence per
//! context; a [`Recorder`] wraps each named pass in a debug label and a
//! timestamp pair, and submission waits with a timeout that names the passes.

use crate::error::{Error, Result, VkContext};
use crate::vk::{Buffer, ComputePipeline, DescriptorSet, Device, TimestampPool};
use ash::vk;
use gpu_allocator::MemoryLocation;
use std::ffi::CString;
use std::sync::Arc;
use std::time::Duration;

/// Timestamp pairs available to one submission.
const MAX_TIMED_PASSES: u32 = 256;

/// How long a submission may run before it is reported as stuck. Overridden by
/// `VKWAVE_FENCE_TIMEOUT_S`.
pub fn default_timeout() -> Duration {
    let secs = std::env::var("VKWAVE_FENCE_TIMEOUT_S")
        .ok()
        .and_then(|s| s.parse::<u64>().ok())
        .unwrap_or(600);
    Duration::from_secs(secs)
}

pub struct CommandContext {
    pub device: Arc<Device>,
    pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    fence: vk::Fence,
    timestamps: Option<TimestampPool>,
    pub timeout: Duration,
}

/// GPU time of one named pass of a submission.
#[derive(Clone, Debug)]
pub struct PassTime {
    pub name: String,
    /// The depth the pass ran at, for per-depth passes (see `Recorder::set_depth`).
    pub depth: Option<u32>,
    pub ns: f64,
}

impl CommandContext {
    pub fn new(device: &Arc<Device>) -> Result<CommandContext> {
        let raw = &device.raw;
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(device.info.queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        let pool =
            unsafe { raw.create_command_pool(&pool_info, None) }.vk("vkCreateCommandPool")?;
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        let cmd = match unsafe { raw.allocate_command_buffers(&alloc) } {
            Ok(c) => c[0],
            Err(result) => {
                unsafe { raw.destroy_command_pool(pool, None) };
                return Err(Error::Vk {
                    call: "vkAllocateCommandBuffers",
                    result,
                });
            }
        };
        let fence = match unsafe { raw.create_fence(&vk::FenceCreateInfo::default(), None) } {
            Ok(f) => f,
            Err(result) => {
                unsafe { raw.destroy_command_pool(pool, None) };
                return Err(Error::Vk {
                    call: "vkCreateFence",
                    result,
                });
            }
        };
        let timestamps = match TimestampPool::new(device, MAX_TIMED_PASSES * 2) {
            Ok(t) => t,
            Err(e) => {
                unsafe {
                    raw.destroy_fence(fence, None);
                    raw.destroy_command_pool(pool, None);
                }
                return Err(e);
            }
        };
        Ok(CommandContext {
            device: Arc::clone(device),
            pool,
            cmd,
            fence,
            timestamps,
            timeout: default_timeout(),
        })
    }

    /// Begins recording a new submission.
    pub fn record(&mut self) -> Result<Recorder<'_>> {
        let raw = &self.device.raw;
        unsafe {
            raw.reset_command_buffer(self.cmd, vk::CommandBufferResetFlags::empty())
                .vk("vkResetCommandBuffer")?;
            raw.begin_command_buffer(
                self.cmd,
                &vk::CommandBufferBeginInfo::default()
                    .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
            )
            .vk("vkBeginCommandBuffer")?;
            if let Some(ts) = &self.timestamps {
                raw.cmd_reset_query_pool(self.cmd, ts.raw, 0, ts.capacity);
            }
        }
        Ok(Recorder {
            ctx: self,
            passes: Vec::new(),
            timed: 0,
            depth: None,
            error: None,
        })
    }

    /// Creates a device-local storage buffer holding `bytes` (staging copy).
    pub fn upload(&mut self, name: &str, bytes: &[u8]) -> Result<Buffer> {
        let device = Arc::clone(&self.device);
        let dst = Buffer::storage(&device, name, bytes.len() as u64)?;
        if bytes.is_empty() {
            return Ok(dst);
        }
        let mut staging = Buffer::new(
            &device,
            &format!("{name} (staging)"),
            bytes.len() as u64,
            vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::CpuToGpu,
        )?;
        staging.write(bytes)?;
        let mut rec = self.record()?;
        rec.pass(&format!("upload {name}"), |dev, cmd| unsafe {
            let region = [vk::BufferCopy::default().size(bytes.len() as u64)];
            dev.cmd_copy_buffer(cmd, staging.raw, dst.raw, &region);
        });
        rec.barrier(
            vk::PipelineStageFlags::TRANSFER,
            vk::AccessFlags::TRANSFER_WRITE,
            vk::PipelineStageFlags::COMPUTE_SHADER,
            vk::AccessFlags::SHADER_READ | vk::AccessFlags::SHADER_WRITE,
        );
        rec.submit_and_wait()?;
        Ok(dst)
    }

    /// Copies the first `bytes` bytes of a device buffer back to the host.
    pub fn download(&mut self, src: &Buffer, bytes: u64) -> Result<Vec<u8>> {
        let bytes = bytes.min(src.size);
        if bytes == 0 {
            return Ok(Vec::new());
        }
        let device = Arc::clone(&self.device);
        let staging = Buffer::new(
            &device,
            &format!("{} (readback)", src.name),
            bytes,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        let mut rec = self.record()?;
        rec.barrier(
            vk::PipelineStageFlags::COMPUTE_SHADER | vk::PipelineStageFlags::TRANSFER,
            vk::AccessFlags::SHADER_WRITE | vk::AccessFlags::TRANSFER_WRITE,
            vk::PipelineStageFlags::TRANSFER,
            vk::AccessFlags::TRANSFER_READ,
        );
        rec.pass(&format!("download {}", src.name), |dev, cmd| unsafe {
            let region = [vk::BufferCopy::default().size(bytes)];
            dev.cmd_copy_buffer(cmd, src.raw, staging.raw, &region);
        });
        rec.barrier(
            vk::PipelineStageFlags::TRANSFER,
            vk::AccessFlags::TRANSFER_WRITE,
            vk::PipelineStageFlags::HOST,
            vk::AccessFlags::HOST_READ,
        );
        rec.submit_and_wait()?;
        Ok(staging.read()?[..bytes as usize].to_vec())
    }
}

impl Drop for CommandContext {
    fn drop(&mut self) {
        unsafe {
            let _ = self.device.raw.device_wait_idle();
            self.device.raw.destroy_fence(self.fence, None);
            self.device.raw.destroy_command_pool(self.pool, None);
        }
    }
}

/// Records one submission. Dropping it without submitting discards the work.
pub struct Recorder<'a> {
    ctx: &'a mut CommandContext,
    passes: Vec<(String, Option<u32>)>,
    timed: u32,
    depth: Option<u32>,
    /// A descriptor set that could not be made for a dispatch: the
    /// submission fails with it.
    error: Option<Error>,
}

impl Recorder<'_> {
    pub fn device(&self) -> &Arc<Device> {
        &self.ctx.device
    }

    /// Tags the passes recorded from now on with a depth (None: no depth).
    pub fn set_depth(&mut self, depth: Option<u32>) {
        self.depth = depth;
    }

    /// Records `f` as the pass `name`: a debug label (seen by capture tools and
    /// validation messages) and a timestamp pair around it.
    pub fn pass(&mut self, name: &str, f: impl FnOnce(&ash::Device, vk::CommandBuffer)) {
        let cmd = self.ctx.cmd;
        let dev = &self.ctx.device;
        let label_text = match self.depth {
            Some(d) => format!("{name} (depth {d})"),
            None => name.to_string(),
        };
        let label = CString::new(label_text.replace('\0', " ")).unwrap_or_default();
        if let Some(du) = &dev.debug_utils {
            let info = vk::DebugUtilsLabelEXT::default().label_name(&label);
            unsafe { du.cmd_begin_debug_utils_label(cmd, &info) };
        }
        let timed = match &self.ctx.timestamps {
            Some(ts) if self.timed < ts.capacity / 2 => {
                let q = self.timed * 2;
                unsafe {
                    dev.raw
                        .cmd_write_timestamp(cmd, vk::PipelineStageFlags::TOP_OF_PIPE, ts.raw, q)
                };
                Some((ts.raw, q))
            }
            _ => None,
        };
        f(&dev.raw, cmd);
        if let Some((pool, q)) = timed {
            unsafe {
                dev.raw.cmd_write_timestamp(
                    cmd,
                    vk::PipelineStageFlags::BOTTOM_OF_PIPE,
                    pool,
                    q + 1,
                )
            };
            self.timed += 1;
        }
        if let Some(du) = &dev.debug_utils {
            unsafe { du.cmd_end_debug_utils_label(cmd) };
        }
        self.passes.push((name.to_string(), self.depth));
    }

    /// A compute dispatch as one named pass.
    pub fn dispatch(
        &mut self,
        name: &str,
        pipeline: &ComputePipeline,
        set: &DescriptorSet,
        push: &[u8],
        groups: [u32; 3],
    ) {
        let Some(set) = self.set_for(pipeline, set) else {
            return;
        };
        self.pass(name, |dev, cmd| unsafe {
            bind(dev, cmd, pipeline, set, push);
            dev.cmd_dispatch(cmd, groups[0], groups[1], groups[2]);
        });
    }

    /// An indirect compute dispatch (VkDispatchIndirectCommand at `offset` of
    /// `args`) as one named pass.
    pub fn dispatch_indirect(
        &mut self,
        name: &str,
        pipeline: &ComputePipeline,
        set: &DescriptorSet,
        push: &[u8],
        args: &Buffer,
        offset: u64,
    ) {
        let Some(set) = self.set_for(pipeline, set) else {
            return;
        };
        self.pass(name, |dev, cmd| unsafe {
            bind(dev, cmd, pipeline, set, push);
            dev.cmd_dispatch_indirect(cmd, args.raw, offset);
        });
    }

    /// `set` for `pipeline`'s layout; None (and the submission's error)
    /// when it cannot be made.
    fn set_for(
        &mut self,
        pipeline: &ComputePipeline,
        set: &DescriptorSet,
    ) -> Option<vk::DescriptorSet> {
        match set.for_layout(&pipeline.set_layout) {
            Ok(s) => Some(s),
            Err(e) => {
                self.error.get_or_insert(e);
                None
            }
        }
    }

    /// Zero-fills a buffer (a transfer write; put a barrier before its readers).
    /// Earlier reads and writes of any buffer by compute or transfer work are
    /// ordered before the fill.
    pub fn fill_zero(&mut self, buffer: &Buffer) {
        self.barrier(
            vk::PipelineStageFlags::COMPUTE_SHADER | vk::PipelineStageFlags::TRANSFER,
            vk::AccessFlags::SHADER_READ
                | vk::AccessFlags::SHADER_WRITE
                | vk::AccessFlags::TRANSFER_READ
                | vk::AccessFlags::TRANSFER_WRITE,
            vk::PipelineStageFlags::TRANSFER,
            vk::AccessFlags::TRANSFER_WRITE,
        );
        let name = format!("clear {}", buffer.name);
        let raw = buffer.raw;
        self.pass(&name, |dev, cmd| unsafe {
            dev.cmd_fill_buffer(cmd, raw, 0, vk::WHOLE_SIZE, 0)
        });
    }

    /// A global memory barrier.
    pub fn barrier(
        &mut self,
        src_stage: vk::PipelineStageFlags,
        src_access: vk::AccessFlags,
        dst_stage: vk::PipelineStageFlags,
        dst_access: vk::AccessFlags,
    ) {
        let mb = [vk::MemoryBarrier::default()
            .src_access_mask(src_access)
            .dst_access_mask(dst_access)];
        unsafe {
            self.ctx.device.raw.cmd_pipeline_barrier(
                self.ctx.cmd,
                src_stage,
                dst_stage,
                vk::DependencyFlags::empty(),
                &mb,
                &[],
                &[],
            )
        };
    }

    /// Orders earlier compute and transfer writes before later compute work
    /// and before indirect-dispatch argument reads.
    pub fn compute_barrier(&mut self) {
        self.barrier(
            vk::PipelineStageFlags::COMPUTE_SHADER | vk::PipelineStageFlags::TRANSFER,
            vk::AccessFlags::SHADER_WRITE | vk::AccessFlags::TRANSFER_WRITE,
            vk::PipelineStageFlags::COMPUTE_SHADER | vk::PipelineStageFlags::DRAW_INDIRECT,
            vk::AccessFlags::SHADER_READ
                | vk::AccessFlags::SHADER_WRITE
                | vk::AccessFlags::INDIRECT_COMMAND_READ,
        );
    }

    /// Submits, waits (with the context's timeout) and returns per-pass GPU times.
    pub fn submit_and_wait(self) -> Result<Vec<PassTime>> {
        let ctx = self.ctx;
        let raw = &ctx.device.raw;
        if let Some(e) = self.error {
            // Ended, so that the next recording can begin it again.
            unsafe { raw.end_command_buffer(ctx.cmd) }.vk("vkEndCommandBuffer")?;
            return Err(e);
        }
        let describe = || {
            let names: Vec<String> = self
                .passes
                .iter()
                .map(|(n, d)| match d {
                    Some(d) => format!("{n} (depth {d})"),
                    None => n.clone(),
                })
                .collect();
            let mut s = names.join(", ");
            if s.len() > 300 {
                s.truncate(300);
                s.push_str(", ...");
            }
            format!("passes [{s}]")
        };
        unsafe {
            raw.end_command_buffer(ctx.cmd).vk("vkEndCommandBuffer")?;
            raw.reset_fences(&[ctx.fence]).vk("vkResetFences")?;
            let cmds = [ctx.cmd];
            let submit = [vk::SubmitInfo::default().command_buffers(&cmds)];
            raw.queue_submit(ctx.device.queue, &submit, ctx.fence)
                .map_err(|result| lost_or(result, "vkQueueSubmit", &describe))?;
            match raw.wait_for_fences(&[ctx.fence], true, ctx.timeout.as_nanos() as u64) {
                Ok(()) => {}
                Err(vk::Result::TIMEOUT) => {
                    return Err(Error::Timeout {
                        passes: describe(),
                        seconds: ctx.timeout.as_secs(),
                    })
                }
                Err(result) => return Err(lost_or(result, "vkWaitForFences", &describe)),
            }
        }
        let mut times = Vec::new();
        if let Some(ts) = &ctx.timestamps {
            let spans = ts.read_spans_ns(self.timed * 2)?;
            for ((name, depth), ns) in self.passes.iter().zip(spans) {
                times.push(PassTime {
                    name: name.clone(),
                    depth: *depth,
                    ns,
                });
            }
        }
        Ok(times)
    }
}

/// Binds a compute pipeline, its descriptor set and push constants.
///
/// # Safety
/// `cmd` must be recording and the objects alive until it has executed.
unsafe fn bind(
    dev: &ash::Device,
    cmd: vk::CommandBuffer,
    pipeline: &ComputePipeline,
    set: vk::DescriptorSet,
    push: &[u8],
) {
    unsafe {
        dev.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, pipeline.raw);
        dev.cmd_bind_descriptor_sets(
            cmd,
            vk::PipelineBindPoint::COMPUTE,
            pipeline.layout,
            0,
            &[set],
            &[],
        );
        if !push.is_empty() {
            dev.cmd_push_constants(cmd, pipeline.layout, vk::ShaderStageFlags::COMPUTE, 0, push);
        }
    }
}

fn lost_or(result: vk::Result, call: &'static str, describe: &dyn Fn() -> String) -> Error {
    if result == vk::Result::ERROR_DEVICE_LOST {
        Error::DeviceLost { passes: describe() }
    } else {
        Error::Vk { call, result }
    }
}
