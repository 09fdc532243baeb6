//! The batch / sample-pass loop both architectures run: batches of rows, per
//! batch `spp` sample passes (one submission each), the counters read and
//! checked between submissions, progress, time budgets and checkpoints; a
//! batch whose queues overflowed (the GPU flags it) is rendered again as two
//! halves. An architecture only says what one sample pass records.

use super::*;
use crate::vk::Recorder;
use std::collections::VecDeque;

/// One architecture's part of a render.
pub(super) trait SamplePass {
    /// The name fault reports give for a pass of this architecture.
    fn name(&self) -> &'static str;

    /// Rows per batch (the last batch may have fewer).
    fn rows(&self) -> u32;

    /// A descriptor set with the per-render buffers (the adaptive pass's).
    fn set(&self) -> &DescriptorSet;

    /// Push constants the driver completes per pass (sample, rows, depth).
    fn base_push(&self) -> GpuPush {
        GpuPush::default()
    }

    /// Records one sample pass (`push.sample_index`) of the batch in `push`,
    /// after the driver's clears (the batch's film at its first pass, the
    /// stats every pass). `first` is the batch's first pass.
    fn record(&self, pipelines: &Pipelines, rec: &mut Recorder<'_>, push: &GpuPush, first: bool);

    /// After a finished batch (the wavefront adds its queue occupancy).
    fn after_batch(&self, _r: &mut Renderer, _report: &mut RenderReport) -> Result<()> {
        Ok(())
    }
}

/// Renders `opts.height` rows (or the tile's, `opts.tile_rows`) in batches
/// of `arch.rows()` through `arch`.
pub(super) fn run(
    r: &mut Renderer,
    c: &Common,
    arch: &dyn SamplePass,
    opts: &RenderOptions,
    report: &mut RenderReport,
    progress: &mut dyn FnMut(&Progress),
) -> Result<()> {
    let w = opts.width;
    let (top, h) = opts.tile_rows.unwrap_or((0, opts.height));
    let rows = arch.rows();
    let mut work: VecDeque<(u32, u32)> = (0..h.div_ceil(rows))
        .map(|b| (top + b * rows, rows.min(h - b * rows)))
        .collect();
    let mut pacer = Pacer::new(opts, work.len() as u32, progress);
    let mut batch = 0;
    while let Some((first_row, batch_rows)) = work.pop_front() {
        let mut times = Vec::new();
        let mut overflowed = false;
        pacer.begin_batch(batch.min(pacer.batches - 1));
        let mut batch_stats = StatTotals::default();
        for s in 0..opts.spp {
            let push = GpuPush {
                sample_index: opts.first_sample.wrapping_add(s),
                first_row,
                rows: batch_rows,
                max_depth: opts.max_depth,
                ..arch.base_push()
            };
            let mut rec = r.ctx.record()?;
            if s == 0 {
                c.clear(&mut rec);
            }
            rec.fill_zero(&c.stats);
            if let Some(a) = &c.adaptive_opts {
                let step = a.step(s, opts.spp);
                record_adaptive(&r.pipelines, &mut rec, arch.set(), &push, step, w);
            }
            if let Some(p) = &c.photons {
                record_photons(&r.pipelines, &mut rec, arch.set(), &push, p);
            }
            arch.record(&r.pipelines, &mut rec, &push, s == 0);
            times.extend(rec.submit_and_wait()?);
            // Counters are read between submissions only, never between passes.
            let st = r.read_stats(&c.stats)?;
            if st.queue_overflows > 0 {
                overflowed = true;
                break;
            }
            let pass = PassEnd {
                samples: s + 1,
                spp: opts.spp,
                first_row,
                rows: batch_rows,
                name: arch.name(),
            };
            if !r.end_pass(c, report, &mut pacer, &mut batch_stats, &st, pass)? {
                break;
            }
            // Adaptive sampling: every pixel of the batch has converged.
            if c.adaptive_opts.is_some() && st.live_pixels == 0 {
                break;
            }
        }
        if overflowed {
            if batch_rows == 1 {
                return Err(Error::OverLimits(format!(
                    "the wavefront queues overflow even for one row of {w} pixels; raise --wave-size"
                )));
            }
            report.splits += 1;
            let half = batch_rows / 2;
            work.push_front((first_row + half, batch_rows - half));
            work.push_front((first_row, half));
            continue;
        }
        add_times(&mut report.pass_times, times);
        r.finish_batch(c, report, first_row, batch_rows, &batch_stats)?;
        arch.after_batch(r, report)?;
        batch += 1;
        report.batches += 1;
    }
    Ok(())
}

/// The photon pass before a sample pass (shaders/photon.comp): the hash
/// grid cleared, this pass's photons traced and stored. Every batch traces
/// the same photons for the same sample index, so batches and tiles of an
/// image make the pixels one whole render makes.
fn record_photons(
    pipelines: &Pipelines,
    rec: &mut Recorder<'_>,
    set: &DescriptorSet,
    push: &GpuPush,
    p: &super::frame::Photons,
) {
    rec.fill_zero(&p.heads);
    rec.compute_barrier();
    let kernel = pipe(pipelines, p.variant.0, p.variant.1);
    rec.dispatch(
        Kernel::Photon.name(),
        kernel,
        set,
        bytemuck::bytes_of(&GpuPush {
            count: p.count,
            ..*push
        }),
        [kernel.groups_for(p.count), 1, 1],
    );
    rec.compute_barrier();
}

/// The adaptive pass before a sample pass (shaders/adaptive.comp): lists the
/// batch pixels that take its sample.
fn record_adaptive(
    pipelines: &Pipelines,
    rec: &mut Recorder<'_>,
    set: &DescriptorSet,
    push: &GpuPush,
    step: adaptive::Step,
    width: u32,
) {
    let push = GpuPush {
        count: step as u32,
        ..*push
    };
    rec.compute_barrier();
    let kernel = pipe(pipelines, Kernel::Adaptive, SceneFeatures::default());
    rec.dispatch(
        Kernel::Adaptive.name(),
        kernel,
        set,
        bytemuck::bytes_of(&push),
        [kernel.groups_for(push.rows * width), 1, 1],
    );
}
