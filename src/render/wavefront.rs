//! The wavefront architecture: per sample pass, `generate` fills the camera-ray
//! queue, then per depth `indirect args` -> `extend` (closest hit) -> `shade`
//! (radiance, and appends to the shadow / reflect / refract queues) ->
//! `indirect args` -> `shadow` (any hit); the reflect and refract queues are the
//! next depth's rays; `accumulate` ends the pass. Queue counts stay on the GPU:
//! a one-thread kernel writes the VkDispatchIndirectCommands, and every depth
//! of a sample pass is one submission.
//!
//! Queues are allocated once, at their largest size for the batch; a batch
//! whose ray tree overflows a queue (the GPU counts it) is rendered again as
//! two batches of half the rows.

use super::batches::SamplePass;
use super::*;
use crate::vk::Recorder;

/// Ray queue capacity per batch pixel (each of reflect and refract).
pub const QUEUE_FACTOR: u64 = 2;
const ROW_BYTES: u64 = 16;
const WORKGROUP: u64 = 64;

/// Bytes of the per-pass radiance buffer per pixel: three 64-bit fixed-point
/// channels and a flag (queue.glsl: RADIANCE_WORDS).
const RADIANCE_BYTES: u64 = 32;

/// Batch and queue sizes for one render.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Plan {
    pub rows: u32,
    /// Items per ray queue.
    pub capacity: u32,
    pub shadow_capacity: u32,
}

/// Sizes batches so every buffer stays under the device's storage-buffer range
/// and indirect dispatch limits, and the total under `budget` bytes.
pub fn plan(
    info: &crate::vk::DeviceInfo,
    width: u32,
    height: u32,
    shadow_per_hit: u32,
    budget: u64,
    max_rows: Option<u32>,
) -> Result<Plan> {
    let item = std::mem::size_of::<RayWorkItem>() as u64;
    let s = shadow_per_hit.max(1) as u64;
    let k = QUEUE_FACTOR;
    let max_buf = info.max_buffer_bytes();
    let max_items = info.max_compute_work_group_count[0] as u64 * WORKGROUP;
    // accum + radiance + hits (2k) + four ray queues (k each) + shadow (2 k s)
    let per_pixel =
        ROW_BYTES + RADIANCE_BYTES + 2 * k * ROW_BYTES + 4 * k * item + 2 * k * s * item;
    let mut pixels = (budget / per_pixel)
        .min(max_buf / (k * item))
        .min(max_buf / (2 * k * ROW_BYTES))
        .min(max_items / (2 * k));
    pixels = pixels.max(width as u64);
    let mut rows = (pixels / width as u64).clamp(1, height as u64) as u32;
    if let Some(cap) = max_rows {
        rows = rows.min(cap.max(1));
    }
    let batch = rows as u64 * width as u64;
    let capacity = k * batch;
    if capacity * item > max_buf || 2 * capacity > max_items {
        return Err(Error::OverLimits(format!(
            "a wavefront batch of one {width}-pixel row needs ray queues of {} bytes, over the device's {max_buf} byte buffer limit",
            capacity * item
        )));
    }
    let shadow_capacity = (2 * k * s * batch).min(max_buf / item).min(max_items);
    Ok(Plan {
        rows,
        capacity: capacity as u32,
        shadow_capacity: shadow_capacity as u32,
    })
}

struct Queues {
    radiance: Buffer,
    hits: Buffer,
    reflect: [Buffer; 2],
    refract: [Buffer; 2],
    shadow: Buffer,
    counters: Buffer,
    args: Buffer,
    depth_stats: Buffer,
}

impl Queues {
    fn new(r: &Renderer, plan: &Plan, width: u32) -> Result<Queues> {
        let item = std::mem::size_of::<RayWorkItem>() as u64;
        let cap = plan.capacity as u64;
        let batch = plan.rows as u64 * width as u64;
        let q = |name: &str| r.storage(name, cap * item);
        Ok(Queues {
            radiance: r.storage("radiance", batch * RADIANCE_BYTES)?,
            hits: r.storage(
                "extend hits",
                2 * cap * std::mem::size_of::<GpuHit>() as u64,
            )?,
            reflect: [q("ReflectQueue 0")?, q("ReflectQueue 1")?],
            refract: [q("RefractQueue 0")?, q("RefractQueue 1")?],
            shadow: r.storage("ShadowRayQueue", plan.shadow_capacity as u64 * item)?,
            counters: r.storage("queue counters", 16 * 4)?,
            args: r.storage("indirect args", 8 * 4)?,
            depth_stats: r.storage("queue occupancy", MAX_DEPTH_LIMIT as u64 * 16)?,
        })
    }
}

/// Byte offsets of the VkDispatchIndirectCommands in the args buffer
/// (ARGS_EXTEND / ARGS_SHADOW in types.glsl, which count uints).
const ARGS_EXTEND: u64 = 0;
const ARGS_SHADOW: u64 = 16;

/// One wavefront pass after a barrier: a one-thread dispatch, or an indirect
/// one from the args buffer at `indirect`. The pipeline's name is the pass name.
fn step(
    rec: &mut Recorder<'_>,
    pipeline: &ComputePipeline,
    set: &DescriptorSet,
    push: &GpuPush,
    indirect: Option<(&Buffer, u64)>,
) {
    rec.compute_barrier();
    let name = pipeline.name.clone();
    match indirect {
        Some((args, offset)) => {
            rec.dispatch_indirect(&name, pipeline, set, bytemuck::bytes_of(push), args, offset)
        }
        None => rec.dispatch(&name, pipeline, set, bytemuck::bytes_of(push), [1, 1, 1]),
    }
}

/// The wavefront's part of a sample pass: its kernels, queues and the two
/// descriptor sets of the ping-pong queue pairs.
struct Wavefront {
    shade: Kernel,
    features: SceneFeatures,
    queues: Queues,
    sets: [DescriptorSet; 2],
    plan: Plan,
    pixels_per_row: u32,
    max_depth: u32,
}

impl SamplePass for Wavefront {
    fn name(&self) -> &'static str {
        "wavefront"
    }

    fn rows(&self) -> u32 {
        self.plan.rows
    }

    fn set(&self) -> &DescriptorSet {
        &self.sets[0]
    }

    fn base_push(&self) -> GpuPush {
        GpuPush {
            capacity: self.plan.capacity,
            shadow_capacity: self.plan.shadow_capacity,
            ..Default::default()
        }
    }

    fn record(&self, pipelines: &Pipelines, rec: &mut Recorder<'_>, push: &GpuPush, first: bool) {
        let q = &self.queues;
        let mut push = *push;
        if first {
            rec.fill_zero(&q.radiance);
            rec.fill_zero(&q.depth_stats);
        }
        rec.fill_zero(&q.counters);
        rec.compute_barrier();
        let pipe = |k: Kernel| pipe(pipelines, k, self.features);
        let groups = (push.rows * self.pixels_per_row).div_ceil(WORKGROUP as u32);
        rec.dispatch(
            Kernel::WfGenerate.name(),
            pipe(Kernel::WfGenerate),
            &self.sets[0],
            bytemuck::bytes_of(&push),
            [groups, 1, 1],
        );
        for d in 0..self.max_depth {
            let set = &self.sets[(d % 2) as usize];
            push.depth = d;
            rec.set_depth(Some(d));
            // args -> extend -> shade -> args -> shadow, each after a barrier.
            push.count = 0;
            step(rec, pipe(Kernel::WfArgs), set, &push, None);
            step(
                rec,
                pipe(Kernel::WfExtend),
                set,
                &push,
                Some((&q.args, ARGS_EXTEND)),
            );
            step(
                rec,
                pipe(self.shade),
                set,
                &push,
                Some((&q.args, ARGS_EXTEND)),
            );
            push.count = 1;
            step(rec, pipe(Kernel::WfArgs), set, &push, None);
            step(
                rec,
                pipe(Kernel::WfShadow),
                set,
                &push,
                Some((&q.args, ARGS_SHADOW)),
            );
        }
        rec.set_depth(None);
        rec.compute_barrier();
        rec.dispatch(
            Kernel::WfAccumulate.name(),
            pipe(Kernel::WfAccumulate),
            &self.sets[0],
            bytemuck::bytes_of(&push),
            [groups, 1, 1],
        );
        rec.compute_barrier();
    }

    fn after_batch(&self, r: &mut Renderer, report: &mut RenderReport) -> Result<()> {
        let bytes = r
            .ctx
            .download(&self.queues.depth_stats, self.max_depth as u64 * 16)?;
        let occ: &[[u32; 4]] = bytemuck::cast_slice(&bytes);
        for (o, v) in report.occupancy.iter_mut().zip(occ) {
            o.rays_in += v[0] as u64;
            o.shadow += v[1] as u64;
            o.reflect_out += v[2] as u64;
            o.refract_out += v[3] as u64;
        }
        Ok(())
    }
}

pub(super) fn render(
    r: &mut Renderer,
    scene: &GpuScene,
    opts: &RenderOptions,
    progress: &mut dyn FnMut(&super::Progress),
) -> Result<RenderReport> {
    let start = Instant::now();
    let features = opts.features(scene);
    let kernels = super::arch_kernels(Arch::Wavefront, opts.naive_appends, features);
    r.prepare(&kernels)?;
    let shade = kernels[3].0;
    let (w, h) = (opts.width, opts.height);
    let shadow_per_hit = opts.shadow_rays_per_hit(scene);
    let mut plan = plan(
        &r.device.info,
        w,
        h,
        shadow_per_hit,
        opts.wave_bytes,
        opts.max_batch_rows,
    )?;
    if let Some(cap) = opts.shadow_queue_items {
        plan.shadow_capacity = plan.shadow_capacity.min(cap.max(1));
    }
    if opts.aov {
        // The AOV buffer (48 bytes a pixel) must stay within the buffer range.
        let max_rows = (r.device.info.max_buffer_bytes() / (w as u64 * AOV_BYTES)).max(1) as u32;
        plan.rows = plan.rows.min(max_rows);
    }
    let c = r.common(scene, opts, plan.rows)?;
    let q = Queues::new(r, &plan, w)?;
    let mut shared = c.bindings();
    shared.extend([
        (Binding::Hits, &q.hits),
        (Binding::ShadowRayQueue, &q.shadow),
        (Binding::Counters, &q.counters),
        (Binding::DispatchArgs, &q.args),
        (Binding::Radiance, &q.radiance),
        (Binding::DepthStats, &q.depth_stats),
    ]);
    // Depth d writes pair d % 2 and reads pair (d + 1) % 2.
    let set_for = |out: usize| {
        let mut b = shared.to_vec();
        b.push((Binding::QueueInA, &q.reflect[1 - out]));
        b.push((Binding::QueueInB, &q.refract[1 - out]));
        b.push((Binding::ReflectQueue, &q.reflect[out]));
        b.push((Binding::RefractQueue, &q.refract[out]));
        r.descriptor_set(scene, &b)
    };
    let sets = [set_for(0)?, set_for(1)?];
    drop(shared);
    let arch = Wavefront {
        shade,
        features,
        queues: q,
        sets,
        plan,
        pixels_per_row: w,
        max_depth: opts.max_depth,
    };
    let mut report = RenderReport::new(w, h, plan.rows, opts.aov);
    report.occupancy = vec![DepthOccupancy::default(); opts.max_depth as usize];
    batches::run(r, &c, &arch, opts, &mut report, progress)?;
    report.wall = start.elapsed();
    Ok(report)
}
