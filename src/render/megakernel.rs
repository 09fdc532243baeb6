//! The megakernel architecture: one dispatch per sample pass; each invocation
//! walks its pixel's ray tree depth first with a stack of pending
//! `RayWorkItem`s and traces each hit's shadow rays right after its shading,
//! from the main loop (SHADOW_SLOTS: SceneFeatures::shadow_slots)
//! (shaders/megakernel.comp, over the same shaders/common as the wavefront).

use super::batches::SamplePass;
use super::*;
use crate::vk::Recorder;

struct Megakernel {
    set: DescriptorSet,
    features: SceneFeatures,
    width: u32,
    rows: u32,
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
        rec.dispatch(
            Kernel::Megakernel.name(),
            pipe(pipelines, Kernel::Megakernel, self.features),
            &self.set,
            bytemuck::bytes_of(push),
            [self.width.div_ceil(8), push.rows.div_ceil(8), 1],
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
    let max_rows_by_groups = info.max_compute_work_group_count[1] as u64 * 8;
    let mut rows = (h as u64).min(max_rows_by_buffer).min(max_rows_by_groups) as u32;
    if let Some(cap) = opts.max_batch_rows {
        rows = rows.min(cap.max(1));
    }
    let c = r.common(scene, opts, rows)?;
    let arch = Megakernel {
        set: r.descriptor_set(scene, &c.bindings())?,
        features,
        width: w,
        rows,
    };
    let mut report = RenderReport::new(w, h, rows, opts.aov);
    batches::run(r, &c, &arch, opts, &mut report, progress)?;
    report.wall = start.elapsed();
    Ok(report)
}
