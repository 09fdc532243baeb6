//! Rendering on the GPU: the [`Renderer`] owns the device context, the shared
//! descriptor layout and every pipeline (each created once, on first use);
//! [`GpuScene`] holds a scene's uploaded buffers. Architectures differ only in
//! which kernels they dispatch; all of them include the same `shaders/common`.

pub mod bindings;
mod scene_upload;

pub use scene_upload::{check_limits, GpuScene};

use crate::error::{Error, Result};
use crate::film::Film;
use crate::gpu_types::*;
use crate::vk::command::PassTime;
use crate::vk::{
    Buffer, CommandContext, ComputePipeline, DescriptorSet, DescriptorSetLayout, Device,
};
use ash::vk;
use bindings::Binding;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Every compute kernel, one per shader variant of `build.rs`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernel {
    Megakernel,
    RaycastPrimary,
    RaycastShadow,
    TraceClosest,
    TraceAny,
    MisuseProbe,
}

impl Kernel {
    pub const ALL: [Kernel; 6] = [
        Kernel::Megakernel,
        Kernel::RaycastPrimary,
        Kernel::RaycastShadow,
        Kernel::TraceClosest,
        Kernel::TraceAny,
        Kernel::MisuseProbe,
    ];

    /// The pass name: debug label, timestamp scope and error reports.
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Megakernel => "megakernel",
            Kernel::RaycastPrimary => "raycast primary",
            Kernel::RaycastShadow => "raycast shadow",
            Kernel::TraceClosest => "trace closest",
            Kernel::TraceAny => "trace any",
            Kernel::MisuseProbe => "misuse probe",
        }
    }

    fn spirv(self) -> &'static [u8] {
        use crate::shaders::*;
        match self {
            Kernel::Megakernel => MEGAKERNEL,
            Kernel::RaycastPrimary => RAYCAST_PRIMARY,
            Kernel::RaycastShadow => RAYCAST_SHADOW,
            Kernel::TraceClosest => TRACE_CLOSEST,
            Kernel::TraceAny => TRACE_ANY,
            Kernel::MisuseProbe => MISUSE_PROBE,
        }
    }

    fn index(self) -> usize {
        Kernel::ALL.iter().position(|&k| k == self).unwrap()
    }
}

/// How a frame's work is split into dispatches.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Arch {
    /// One dispatch per sample pass: camera ray, closest hit, shading with
    /// inline shadow rays.
    #[default]
    Megakernel,
    /// Two dispatches per sample pass over the same code: primary rays into a
    /// hit-record buffer, then shading with shadow rays. The benchmark uses it
    /// to time each ray type on its own.
    TwoPass,
}

#[derive(Clone, Debug)]
pub struct RenderOptions {
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    pub seed: u32,
    pub arch: Arch,
    /// Caps the rows per batch (tests use it to force several batches).
    pub max_batch_rows: Option<u32>,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: 512,
            height: 512,
            spp: 16,
            seed: 0,
            arch: Arch::Megakernel,
            max_batch_rows: None,
        }
    }
}

/// GPU time summed over every dispatch of one pass name.
#[derive(Clone, Debug, PartialEq)]
pub struct PassTotal {
    pub name: String,
    pub ns: f64,
    pub dispatches: u32,
}

#[derive(Clone, Debug)]
pub struct RenderReport {
    pub film: Film,
    pub primary_rays: u64,
    pub shadow_rays: u64,
    pub nan_samples: u64,
    pub batches: u32,
    pub rows_per_batch: u32,
    pub pass_times: Vec<PassTotal>,
    pub wall: Duration,
}

impl RenderReport {
    /// Total GPU ns of the passes whose name is in `names`.
    pub fn gpu_ns(&self, names: &[&str]) -> f64 {
        self.pass_times
            .iter()
            .filter(|p| names.contains(&p.name.as_str()))
            .map(|p| p.ns)
            .sum()
    }
}

fn add_times(totals: &mut Vec<PassTotal>, times: Vec<PassTime>) {
    for t in times {
        match totals.iter_mut().find(|p| p.name == t.name) {
            Some(p) => {
                p.ns += t.ns;
                p.dispatches += 1;
            }
            None => totals.push(PassTotal {
                name: t.name,
                ns: t.ns,
                dispatches: 1,
            }),
        }
    }
}

pub struct Renderer {
    pub device: Arc<Device>,
    ctx: CommandContext,
    layout: DescriptorSetLayout,
    pipelines: Vec<Option<ComputePipeline>>,
}

impl Renderer {
    pub fn new(device: &Arc<Device>) -> Result<Renderer> {
        let ctx = CommandContext::new(device)?;
        let layout = DescriptorSetLayout::new(device, &bindings::layout())?;
        Ok(Renderer {
            device: Arc::clone(device),
            ctx,
            layout,
            pipelines: Kernel::ALL.iter().map(|_| None).collect(),
        })
    }

    /// Creates the kernel's pipeline if this renderer has not yet (lavapipe
    /// compiles it through LLVM here: seconds, so only once per process).
    pub fn ensure(&mut self, kernel: Kernel) -> Result<&ComputePipeline> {
        let i = kernel.index();
        if self.pipelines[i].is_none() {
            let p = ComputePipeline::new(
                &self.device,
                kernel.name(),
                kernel.spirv(),
                self.layout.raw,
                std::mem::size_of::<GpuPush>() as u32,
            )?;
            self.pipelines[i] = Some(p);
        }
        Ok(self.pipelines[i].as_ref().unwrap())
    }

    /// How long one submission may run before it fails as stuck.
    pub fn set_timeout(&mut self, timeout: Duration) {
        self.ctx.timeout = timeout;
    }

    /// Pipeline creation times so far, by kernel.
    pub fn pipeline_times(&self) -> Vec<(&'static str, Duration)> {
        Kernel::ALL
            .iter()
            .zip(&self.pipelines)
            .filter_map(|(k, p)| p.as_ref().map(|p| (k.name(), p.create_time)))
            .collect()
    }

    pub fn upload(&mut self, scene: &crate::scene::Scene) -> Result<GpuScene> {
        GpuScene::new(&mut self.ctx, scene)
    }

    fn storage(&self, name: &str, bytes: u64) -> Result<Buffer> {
        Buffer::storage(&self.device, name, bytes)
    }

    fn frame_buffer(&self, frame: &GpuFrame) -> Result<Buffer> {
        let mut b = Buffer::new(
            &self.device,
            "frame",
            std::mem::size_of::<GpuFrame>() as u64,
            vk::BufferUsageFlags::UNIFORM_BUFFER,
            MemoryLocation::CpuToGpu,
        )?;
        b.write(bytemuck::bytes_of(frame))?;
        Ok(b)
    }

    fn descriptor_set(
        &self,
        scene: &GpuScene,
        extra: &[(Binding, &Buffer)],
    ) -> Result<DescriptorSet> {
        let mut list: Vec<(u32, &Buffer)> = scene.bindings();
        for (b, buf) in extra {
            list.push((*b as u32, buf));
        }
        DescriptorSet::new(&self.device, &self.layout, &list)
    }

    /// Renders `scene` to a film. `progress(done, total)` is called after each
    /// sample pass of each batch.
    pub fn render(
        &mut self,
        scene: &GpuScene,
        opts: &RenderOptions,
        progress: &mut dyn FnMut(u64, u64),
    ) -> Result<RenderReport> {
        let start = Instant::now();
        if opts.width == 0 || opts.height == 0 || opts.width > 16384 || opts.height > 16384 {
            return Err(Error::Invalid(format!(
                "image size {}x{} (each side must be 1..=16384)",
                opts.width, opts.height
            )));
        }
        if opts.spp == 0 {
            return Err(Error::Invalid("--spp must be at least 1".into()));
        }
        let kernels: &[Kernel] = match opts.arch {
            Arch::Megakernel => &[Kernel::Megakernel],
            Arch::TwoPass => &[Kernel::RaycastPrimary, Kernel::RaycastShadow],
        };
        for &k in kernels {
            self.ensure(k)?;
        }
        let (w, h) = (opts.width, opts.height);
        let info = &self.device.info;
        let per_pixel = if opts.arch == Arch::TwoPass {
            std::mem::size_of::<GpuHitRecord>() as u64
        } else {
            16
        };
        let max_rows_by_buffer = info.max_buffer_bytes() / (w as u64 * per_pixel);
        if max_rows_by_buffer == 0 {
            return Err(Error::OverLimits(format!(
                "one row of {w} pixels needs {} bytes, over the device's {} byte buffer limit",
                w as u64 * per_pixel,
                info.max_buffer_bytes()
            )));
        }
        let max_rows_by_groups = info.max_compute_work_group_count[1] as u64 * 8;
        let mut rows = (h as u64).min(max_rows_by_buffer).min(max_rows_by_groups) as u32;
        if let Some(cap) = opts.max_batch_rows {
            rows = rows.min(cap.max(1));
        }
        if w.div_ceil(8) > info.max_compute_work_group_count[0] {
            return Err(Error::OverLimits(format!(
                "image width {w} needs more workgroups than the device allows"
            )));
        }
        let frame = scene.frame(w, h, opts.spp, opts.seed);
        let frame_buf = self.frame_buffer(&frame)?;
        let accum = self.storage("accum", rows as u64 * w as u64 * 16)?;
        let stats = self.storage("stats", std::mem::size_of::<GpuStats>() as u64)?;
        let hit_records = if opts.arch == Arch::TwoPass {
            self.storage("hit records", rows as u64 * w as u64 * per_pixel)?
        } else {
            self.storage("hit records (unused)", 16)?
        };
        let rays = self.storage("rays (unused)", 16)?;
        let hits = self.storage("hits (unused)", 16)?;
        let set = self.descriptor_set(
            scene,
            &[
                (Binding::Frame, &frame_buf),
                (Binding::Accum, &accum),
                (Binding::Stats, &stats),
                (Binding::Rays, &rays),
                (Binding::Hits, &hits),
                (Binding::HitRecords, &hit_records),
            ],
        )?;
        let mut film = Film::new(w, h);
        let mut totals = Vec::new();
        let (mut primary, mut shadow, mut nans) = (0u64, 0u64, 0u64);
        let batches = h.div_ceil(rows);
        let total_steps = batches as u64 * opts.spp as u64;
        let mut done = 0;
        for b in 0..batches {
            let first_row = b * rows;
            let batch_rows = rows.min(h - first_row);
            for s in 0..opts.spp {
                let push = GpuPush {
                    sample_index: s,
                    first_row,
                    rows: batch_rows,
                    count: 0,
                };
                let groups = [w.div_ceil(8), batch_rows.div_ceil(8), 1];
                let mut rec = self.ctx.record()?;
                if s == 0 {
                    rec.fill_zero(&accum);
                    rec.fill_zero(&stats);
                    rec.compute_barrier();
                }
                for (i, &k) in kernels.iter().enumerate() {
                    if i > 0 {
                        rec.compute_barrier();
                    }
                    let p = self.pipelines[k.index()].as_ref().unwrap();
                    rec.dispatch(k.name(), p, &set, bytemuck::bytes_of(&push), groups);
                }
                rec.compute_barrier();
                add_times(&mut totals, rec.submit_and_wait()?);
                done += 1;
                progress(done, total_steps);
            }
            let bytes = self
                .ctx
                .download(&accum, batch_rows as u64 * w as u64 * 16)?;
            let data: &[[f32; 4]] = bytemuck::cast_slice(&bytes);
            for (i, px) in data.iter().enumerate() {
                let n = px[3].max(1.0);
                film.pixels[first_row as usize * w as usize + i] =
                    [px[0] / n, px[1] / n, px[2] / n, px[3]];
            }
            let st = self.read_stats(&stats)?;
            if st.stack_overflows > 0 {
                return Err(Error::GpuFault {
                    pass: kernels
                        .iter()
                        .map(|k| k.name())
                        .collect::<Vec<_>>()
                        .join(" + "),
                    detail: format!(
                        "the BVH traversal stack overflowed {} times (tree deeper than {})",
                        st.stack_overflows,
                        crate::accel::BVH_STACK_SIZE
                    ),
                });
            }
            primary += st.primary_rays as u64;
            shadow += st.shadow_rays as u64;
            nans += st.nan_samples as u64;
        }
        Ok(RenderReport {
            film,
            primary_rays: primary,
            shadow_rays: shadow,
            nan_samples: nans,
            batches,
            rows_per_batch: rows,
            pass_times: totals,
            wall: start.elapsed(),
        })
    }

    fn read_stats(&mut self, stats: &Buffer) -> Result<GpuStats> {
        let bytes = self
            .ctx
            .download(stats, std::mem::size_of::<GpuStats>() as u64)?;
        Ok(*bytemuck::from_bytes(&bytes))
    }

    /// Traces explicit rays (closest hit, or any hit) and returns one hit each.
    pub fn trace_rays(
        &mut self,
        scene: &GpuScene,
        rays: &[GpuRay],
        any_hit: bool,
    ) -> Result<Vec<GpuHit>> {
        let kernel = if any_hit {
            Kernel::TraceAny
        } else {
            Kernel::TraceClosest
        };
        self.ensure(kernel)?;
        let info = &self.device.info;
        let per_batch = (info.max_buffer_bytes() / std::mem::size_of::<GpuRay>() as u64)
            .min(info.max_compute_work_group_count[0] as u64 * 64)
            .max(1) as usize;
        let frame = scene.frame(1, 1, 1, 0);
        let frame_buf = self.frame_buffer(&frame)?;
        let stats = self.storage("stats", 16)?;
        let accum = self.storage("accum (unused)", 16)?;
        let records = self.storage("hit records (unused)", 16)?;
        let mut out = Vec::with_capacity(rays.len());
        for chunk in rays.chunks(per_batch) {
            let ray_buf = self.ctx.upload("rays", bytemuck::cast_slice(chunk))?;
            let hit_buf =
                self.storage("hits", (chunk.len() * std::mem::size_of::<GpuHit>()) as u64)?;
            let set = self.descriptor_set(
                scene,
                &[
                    (Binding::Frame, &frame_buf),
                    (Binding::Accum, &accum),
                    (Binding::Stats, &stats),
                    (Binding::Rays, &ray_buf),
                    (Binding::Hits, &hit_buf),
                    (Binding::HitRecords, &records),
                ],
            )?;
            let push = GpuPush {
                count: chunk.len() as u32,
                ..Default::default()
            };
            let mut rec = self.ctx.record()?;
            rec.fill_zero(&stats);
            rec.compute_barrier();
            let p = self.pipelines[kernel.index()].as_ref().unwrap();
            rec.dispatch(
                kernel.name(),
                p,
                &set,
                bytemuck::bytes_of(&push),
                [(chunk.len() as u32).div_ceil(64), 1, 1],
            );
            rec.submit_and_wait()?;
            let bytes = self.ctx.download(
                &hit_buf,
                (chunk.len() * std::mem::size_of::<GpuHit>()) as u64,
            )?;
            out.extend_from_slice(bytemuck::cast_slice::<u8, GpuHit>(&bytes));
            let st = self.read_stats(&stats)?;
            if st.stack_overflows > 0 {
                return Err(Error::GpuFault {
                    pass: kernel.name().into(),
                    detail: format!(
                        "the BVH traversal stack overflowed {} times",
                        st.stack_overflows
                    ),
                });
            }
        }
        Ok(out)
    }

    /// For the validation test only: clears a buffer with a transfer write and
    /// then dispatches a kernel that reads it with no barrier between, a
    /// read-after-write hazard that synchronization validation must report.
    #[doc(hidden)]
    pub fn misuse_unsynchronized_writes(&mut self, scene: &GpuScene) -> Result<()> {
        self.ensure(Kernel::MisuseProbe)?;
        let frame_buf = self.frame_buffer(&scene.frame(1, 1, 1, 0))?;
        let stats = self.storage("stats", 16)?;
        let unused: Vec<Buffer> = (0..4)
            .map(|i| self.storage(&format!("unused {i}"), 16))
            .collect::<Result<_>>()?;
        let set = self.descriptor_set(
            scene,
            &[
                (Binding::Frame, &frame_buf),
                (Binding::Stats, &stats),
                (Binding::Accum, &unused[0]),
                (Binding::Rays, &unused[1]),
                (Binding::Hits, &unused[2]),
                (Binding::HitRecords, &unused[3]),
            ],
        )?;
        let mut rec = self.ctx.record()?;
        let p = self.pipelines[Kernel::MisuseProbe.index()]
            .as_ref()
            .unwrap();
        rec.pass("misuse fill", |d, cmd| unsafe {
            d.cmd_fill_buffer(cmd, stats.raw, 0, vk::WHOLE_SIZE, 0)
        });
        // Deliberately no barrier here.
        rec.dispatch("misuse probe", p, &set, &[0u8; 16], [1, 1, 1]);
        rec.submit_and_wait()?;
        Ok(())
    }
}

/// Opens Vulkan, picks a device (`wanted`, else `VKWAVE_DEVICE`, else the best
/// kind) and makes a renderer on it.
pub fn open(
    wanted: Option<&str>,
    options: crate::vk::instance::InstanceOptions,
) -> Result<Renderer> {
    let instance = crate::vk::Instance::new(options)?;
    let device = Device::open(instance, wanted)?;
    Renderer::new(&device)
}
