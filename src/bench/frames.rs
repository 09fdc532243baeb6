//! Whole frames: every architecture at one depth, taking turns, summarised
//! into medians.

use super::*;

pub(super) const VARIANTS: [(&str, Arch, bool); 3] = [
    ("megakernel", Arch::Megakernel, false),
    ("wavefront", Arch::Wavefront, false),
    ("wavefront-naive", Arch::Wavefront, true),
];

pub(super) fn options(
    o: &BenchOptions,
    integrator: Integrator,
    arch: Arch,
    naive: bool,
    depth: u32,
) -> RenderOptions {
    RenderOptions {
        width: o.size,
        height: o.size,
        spp: o.spp,
        seed: 1,
        arch,
        integrator,
        max_depth: depth,
        naive_appends: naive,
        ..Default::default()
    }
}

/// Runs every variant at one depth: a warm-up each, then `runs` rounds that
/// take the variants in turn, so slow drift of the machine's speed hits all
/// of them alike and their ratios stay fair.
pub(super) fn measure_depth(
    r: &mut Renderer,
    gs: &GpuScene,
    o: &BenchOptions,
    integrator: Integrator,
    variants: &[(&str, Arch, bool)],
    depth: u32,
) -> Result<Vec<Measurement>> {
    let mut reports: Vec<Vec<RenderReport>> = variants.iter().map(|_| Vec::new()).collect();
    let opts = |arch, naive| options(o, integrator, arch, naive, depth);
    for &(_, arch, naive) in variants {
        r.render(gs, &opts(arch, naive), &mut |_| {})?;
    }
    for _ in 0..o.runs {
        for (i, &(_, arch, naive)) in variants.iter().enumerate() {
            reports[i].push(r.render(gs, &opts(arch, naive), &mut |_| {})?);
        }
    }
    Ok(variants
        .iter()
        .zip(&reports)
        .map(|(&(name, arch, _), reps)| summarize(gs, name, arch, depth, reps))
        .collect())
}

pub(super) fn summarize(
    gs: &GpuScene,
    name: &str,
    arch: Arch,
    depth: u32,
    reports: &[RenderReport],
) -> Measurement {
    let med =
        |f: &dyn Fn(&RenderReport) -> f64| median(&mut reports.iter().map(f).collect::<Vec<_>>());
    let frame_ms = med(&|x| x.gpu_ns_all() / 1e6);
    let last = reports.last().unwrap();
    let per_s = |n: u64| n as f64 / (frame_ms * 1e3);
    let mut pass_ms = BTreeMap::new();
    if arch == Arch::Wavefront {
        for p in &last.pass_times {
            pass_ms
                .entry(p.name.clone())
                .or_insert_with(|| med(&|x| x.gpu_ns(&[p.name.as_str()]) / 1e6));
        }
    }
    let extend0 = med(&|x| x.gpu_ns_at("extend", 0));
    let shadow_ns = med(&|x| x.gpu_ns(&["shadow"]));
    Measurement {
        scene: gs.name.clone(),
        variant: name.into(),
        max_depth: depth,
        frame_ms,
        mrays_total: per_s(last.total_rays()),
        primary_rays: last.primary_rays,
        shadow_rays: last.shadow_rays,
        reflect_rays: last.reflect_rays,
        refract_rays: last.refract_rays,
        mrays_primary: per_s(last.primary_rays),
        mrays_shadow: per_s(last.shadow_rays),
        mrays_reflect: per_s(last.reflect_rays),
        mrays_refract: per_s(last.refract_rays),
        pass_ms,
        isolated_primary_mrays: if extend0 > 0.0 {
            last.primary_rays as f64 / extend0 * 1e3
        } else {
            0.0
        },
        isolated_shadow_mrays: if shadow_ns > 0.0 {
            last.shadow_rays as f64 / shadow_ns * 1e3
        } else {
            0.0
        },
        occupancy: last.occupancy.clone(),
        batches: last.batches,
    }
}
