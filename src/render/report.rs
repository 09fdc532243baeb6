//! What a render reports: progress after each pass (and its pacing), pass
//! times, queue occupancy, ray counts, the GPU's fault counters.

use super::*;

/// What a render reports after each sample pass.
pub struct Progress<'a> {
    /// Sample passes done and planned (one pass = one sample of one batch
    /// of rows); with a time limit the plan is the `spp` maximum.
    pub passes: u64,
    pub passes_total: u64,
    /// Samples per pixel taken so far in the current batch.
    pub samples: u32,
    pub batch: u32,
    pub batches: u32,
    /// Rays traced so far, every kind.
    pub rays: u64,
    pub elapsed: Duration,
    /// The image so far (rows not yet rendered are black), when a checkpoint
    /// (RenderOptions::checkpoint_every) is due.
    pub snapshot: Option<&'a Film>,
}

/// Which sample pass of which batch just ended (Renderer::end_pass).
pub(super) struct PassEnd {
    pub(super) samples: u32,
    pub(super) spp: u32,
    pub(super) first_row: u32,
    pub(super) rows: u32,
    pub(super) name: &'static str,
}

/// Paces a render: time budgets per batch, progress reports, checkpoints.
/// Shared by both architectures' sample loops.
pub(super) struct Pacer<'a> {
    pub(super) start: Instant,
    pub(super) time_limit: Option<Duration>,
    pub(super) checkpoint_every: Option<u32>,
    pub(super) batches: u32,
    pub(super) passes_total: u64,
    pub(super) passes: u64,
    pub(super) batch: u32,
    pub(super) batch_deadline: Option<Instant>,
    pub(super) progress: &'a mut dyn FnMut(&Progress),
}

impl<'a> Pacer<'a> {
    pub(super) fn new(
        opts: &RenderOptions,
        batches: u32,
        progress: &'a mut dyn FnMut(&Progress),
    ) -> Pacer<'a> {
        Pacer {
            start: Instant::now(),
            time_limit: opts.time_limit,
            checkpoint_every: opts.checkpoint_every.filter(|&k| k > 0),
            batches,
            passes_total: batches as u64 * opts.spp as u64,
            passes: 0,
            batch: 0,
            batch_deadline: None,
            progress,
        }
    }

    /// Starts batch `b` of `batches` (with its share of the time left).
    pub(super) fn begin_batch(&mut self, b: u32) {
        self.batch = b;
        self.batch_deadline = self.time_limit.map(|limit| {
            let left = limit.saturating_sub(self.start.elapsed());
            Instant::now() + left / (self.batches - b).max(1)
        });
    }

    /// Whether the image so far should be handed out after `samples`.
    pub(super) fn checkpoint_due(&self, samples: u32, spp: u32) -> bool {
        self.checkpoint_every
            .is_some_and(|k| samples % k == 0 && samples < spp)
    }

    /// Reports a finished pass; false when the batch's time is up.
    pub(super) fn after_pass(&mut self, samples: u32, rays: u64, snapshot: Option<&Film>) -> bool {
        self.passes += 1;
        (self.progress)(&Progress {
            passes: self.passes,
            passes_total: self.passes_total,
            samples,
            batch: self.batch,
            batches: self.batches,
            rays,
            elapsed: self.start.elapsed(),
            snapshot,
        });
        self.batch_deadline.is_none_or(|d| Instant::now() < d)
    }
}

/// GPU time summed over every dispatch of one pass name (at one depth, for
/// the wavefront's per-depth passes).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PassTotal {
    pub name: String,
    pub depth: Option<u32>,
    pub ns: f64,
    pub dispatches: u32,
}

/// Wavefront queue occupancy at one depth, summed over batches and samples.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct DepthOccupancy {
    pub rays_in: u64,
    pub shadow: u64,
    pub reflect_out: u64,
    pub refract_out: u64,
}

#[derive(Clone, Debug)]
pub struct RenderReport {
    pub film: Film,
    pub primary_rays: u64,
    pub shadow_rays: u64,
    pub reflect_rays: u64,
    pub refract_rays: u64,
    pub nan_samples: u64,
    /// Caustic photons stored over all passes, and those that found the
    /// records full (lost: the render is darker in their caustics).
    pub photons_stored: u64,
    pub photons_lost: u64,
    pub batches: u32,
    pub rows_per_batch: u32,
    /// Wavefront: batches re-run at half the rows because a queue overflowed.
    pub splits: u32,
    pub occupancy: Vec<DepthOccupancy>,
    pub pass_times: Vec<PassTotal>,
    pub wall: Duration,
    /// First-hit AOVs, when RenderOptions::aov asked for them.
    pub aov: Option<Aovs>,
    /// The denoised image, when RenderOptions::denoise asked for it (`film`
    /// keeps the raw accumulation); its passes are in `pass_times`.
    pub denoised: Option<Film>,
}

impl RenderReport {
    pub fn total_rays(&self) -> u64 {
        self.primary_rays + self.shadow_rays + self.reflect_rays + self.refract_rays
    }

    /// Total GPU ns of every pass.
    pub fn gpu_ns_all(&self) -> f64 {
        self.pass_times.iter().map(|p| p.ns).sum()
    }

    /// GPU ns of pass `name` at `depth`.
    pub fn gpu_ns_at(&self, name: &str, depth: u32) -> f64 {
        self.pass_times
            .iter()
            .filter(|p| p.name == name && p.depth == Some(depth))
            .map(|p| p.ns)
            .sum()
    }

    /// Total GPU ns of the passes whose name is in `names`.
    pub fn gpu_ns(&self, names: &[&str]) -> f64 {
        self.pass_times
            .iter()
            .filter(|p| names.contains(&p.name.as_str()))
            .map(|p| p.ns)
            .sum()
    }
}

pub(super) fn add_times(totals: &mut Vec<PassTotal>, times: Vec<PassTime>) {
    for t in times {
        match totals
            .iter_mut()
            .find(|p| p.name == t.name && p.depth == t.depth)
        {
            Some(p) => {
                p.ns += t.ns;
                p.dispatches += 1;
            }
            None => totals.push(PassTotal {
                name: t.name,
                depth: t.depth,
                ns: t.ns,
                dispatches: 1,
            }),
        }
    }
}

/// GPU counters summed over a batch's sample passes on the host in u64: the
/// GPU's u32 counters are cleared every pass, so long renders cannot wrap them.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct StatTotals {
    pub(super) primary: u64,
    pub(super) shadow: u64,
    pub(super) reflect: u64,
    pub(super) refract: u64,
    pub(super) nan: u64,
    pub(super) photons: u64,
    pub(super) photons_lost: u64,
}

impl StatTotals {
    pub(super) fn add(&mut self, st: &GpuStats) {
        self.primary += st.primary_rays as u64;
        self.shadow += st.shadow_rays as u64;
        self.reflect += st.reflect_rays as u64;
        self.refract += st.refract_rays as u64;
        self.nan += st.nan_samples as u64;
    }

    /// A pass's photons, of which those past `capacity` records were lost.
    pub(super) fn add_photons(&mut self, stored: u32, capacity: u32) {
        self.photons += stored.min(capacity) as u64;
        self.photons_lost += stored.saturating_sub(capacity) as u64;
    }

    pub(super) fn rays(&self) -> u64 {
        self.primary + self.shadow + self.reflect + self.refract
    }
}

impl RenderReport {
    pub(super) fn new(width: u32, height: u32, rows: u32, aov: bool) -> RenderReport {
        let n = width as usize * height as usize;
        RenderReport {
            aov: aov.then(|| Aovs::new(n)),
            denoised: None,
            film: Film::new(width, height),
            primary_rays: 0,
            shadow_rays: 0,
            reflect_rays: 0,
            refract_rays: 0,
            nan_samples: 0,
            photons_stored: 0,
            photons_lost: 0,
            batches: 0,
            rows_per_batch: rows,
            splits: 0,
            occupancy: Vec::new(),
            pass_times: Vec::new(),
            wall: Duration::ZERO,
        }
    }
}

/// Turns GPU-side fault counters into an error naming the passes.
pub(super) fn check_faults(st: &GpuStats, passes: &str) -> Result<()> {
    if st.stack_overflows > 0 {
        return Err(Error::GpuFault {
            pass: passes.into(),
            detail: format!(
                "the BVH traversal stack overflowed {} times (tree deeper than {})",
                st.stack_overflows,
                crate::accel::BVH_STACK_SIZE
            ),
        });
    }
    if st.ray_stack_overflows > 0 {
        return Err(Error::GpuFault {
            pass: passes.into(),
            detail: format!(
                "the pending-ray stack or the megakernel's shadow-ray slots overflowed {} times",
                st.ray_stack_overflows
            ),
        });
    }
    Ok(())
}
