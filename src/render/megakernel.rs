//! The megakernel architecture: one dispatch per sample pass; each invocation
//! walks a pixel's ray tree depth first with a stack of pending
//! `RayWorkItem`s and traces each hit's shadow rays right after its shading,
//! from the main loop (SHADOW_SLOTS: SceneFeatures::shadow_slots), then takes
//! the batch's next pixel (persistent lanes: MEGAKERNEL_PIXELS_PER_LANE)
//! (shaders/megakernel.comp, over the same shaders/common as the wavefront).

use super::batches::SamplePass;
use super::*;
use crate::vk::Recorder;

/// Batch pixels per invocation of the dispatch, on average: the lanes take
/// pixels from a counter until the batch runs out, so a subgroup's lanes stay
/// busy while their paths end at different depths. (Any number of lanes
/// makes the same image; fewer than the device runs at once leave it idle.)
const MEGAKERNEL_PIXELS_PER_LANE: u32 = 4;

struct Megakernel {
    set: DescriptorSet,
    features: SceneFeatures,
    width: u32,
    rows: u32,
    max_groups: u32,
}

/// Workgroups of persistent lanes for a batch of `pixels`, in the
/// megakernel's workgroups (`kernel`'s local size).
fn lane_groups(kernel: &ComputePipeline, pixels: u32, max_groups: u32) -> u32 {
    kernel
        .groups_for(pixels.div_ceil(MEGAKERNEL_PIXELS_PER_LANE))
        .clamp(1, max_groups.max(1))
}

impl SamplePass for Megakernel {
    fn name(&self) -> &'static str {
        Kernel::Megakernel.name()
    }

    fn rows(&self) -> u32 {
        self.rows
    }

    fn set(&self) -> &DescriptorSet {
        &self.set
    }

    fn record(&self, pipelines: &Pipelines, rec: &mut Recorder<'_>, push: &GpuPush, _first: bool) {
        rec.compute_barrier();
        let kernel = pipe(pipelines, Kernel::Megakernel, self.features);
        rec.dispatch(
            Kernel::Megakernel.name(),
            kernel,
            &self.set,
            bytemuck::bytes_of(push),
            [
                lane_groups(kernel, self.width * push.rows, self.max_groups),
                1,
                1,
            ],
        );
        rec.compute_barrier();
    }
}

pub(super) fn render(
    r: &mut Renderer,
    scene: &GpuScene,
    opts: &RenderOptions,
    progress: &mut dyn FnMut(&Progress),
) -> Result<RenderReport> {
    let start = Instant::now();
    let features = opts.features(scene);
    r.ensure(Kernel::Megakernel, features)?;
    let (w, h) = (opts.width, opts.height);
    let info = &r.device.info;
    // The film is 16 bytes a pixel, the AOVs 48: no buffer may pass the range.
    let per_pixel = if opts.aov { AOV_BYTES } else { 16 };
    let max_rows_by_buffer = info.max_buffer_bytes() / (w as u64 * per_pixel);
    // A batch's pixel index and the lanes' counter past it are u32s.
    let max_rows_by_index = (u32::MAX / 2) as u64 / w as u64;
    let mut rows = (h as u64).min(max_rows_by_buffer).min(max_rows_by_index) as u32;
    let max_groups = info.max_compute_work_group_count[0];
    if let Some(cap) = opts.max_batch_rows {
        rows = rows.min(cap.max(1));
    }
    let c = r.common(scene, opts, rows)?;
    let arch = Megakernel {
        set: r.descriptor_set(scene, &c.bindings())?,
        features,
        width: w,
        rows,
        max_groups,
    };
    let mut report = RenderReport::new(w, h, rows, opts.aov);
    batches::run(r, &c, &arch, opts, &mut report, progress)?;
    report.wall = start.elapsed();
    Ok(report)
}
