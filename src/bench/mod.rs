//! `vkwave bench`: a scene suite x {megakernel, wavefront, wavefront with
//! naive appends} x ray-tree depth with the Whitted integrator, the path
//! tracer on the same scenes (samples and rays per second by type), and the
//! time each architecture takes to bring the Cornell box within a relative
//! RMSE of the Mitsuba 3 reference; timed with GPU timestamps (median of
//! several runs after a warm-up), every architecture in the same run; and the
//! trace kernel alone on camera and incoherent ray sets (the rays are written
//! out, so peers such as Embree can trace the very same ones:
//! tests/reference/bench_peers.py). The default run is quick; `full()` is the
//! whole table.

use crate::accel::{AccelKind, AccelStats};
use crate::error::{Error, Result};
use crate::gpu_types::GpuRay;
use crate::render::{
    Arch, DepthOccupancy, GpuScene, Integrator, Kernel, RenderOptions, RenderReport, Renderer,
    TraceResult,
};
use crate::scene::Scene;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

mod accel;
mod charts;
mod frames;
mod quality;
mod radiosity;
mod rays;
mod report;
mod results;
#[cfg(test)]
mod sample;

use accel::*;
use frames::*;
use quality::*;
use radiosity::*;
use rays::*;
pub use results::*;

#[derive(Clone, Debug)]
pub struct BenchOptions {
    pub scenes: Vec<String>,
    pub size: u32,
    pub runs: usize,
    pub spp: u32,
    pub depths: Vec<u32>,
    /// Also time the wavefront with one global atomic per queued item.
    pub naive: bool,
    /// Integrators to run: Whitted sweeps `depths`, path runs `path_depth`.
    pub integrators: Vec<Integrator>,
    pub path_depth: u32,
    /// Relative RMSE the convergence run on `cornell` must reach (0: skip).
    pub rmse_target: f64,
    /// Also compare the algebraic and geometric ray-sphere tests.
    pub sphere_methods: bool,
    /// Only the traversal table (no frames, no convergence run).
    pub traversal_only: bool,
    /// Acceleration structures to compare on each scene (`--accels`; empty:
    /// no comparison).
    pub accels: Vec<AccelKind>,
    /// The denoiser's quality table against the references (`--denoise`):
    /// these sample counts, raw and denoised (empty: skipped).
    pub denoise_spp: Vec<u32>,
    /// With `denoise_spp`: the same scenes also at these sizes (square),
    /// raw, a-trous and neural, against references of vkwave's own at
    /// `denoise_reference_spp` (`--denoise-sizes`; the Mitsuba ones are
    /// 128 x 128 only).
    pub denoise_sizes: Vec<u32>,
    pub denoise_reference_spp: u32,
    /// Adaptive sampling against uniform 256 spp (`--adaptive`): these
    /// thresholds, each with up to ADAPTIVE_MAX_SPP spp (empty: skipped).
    pub adaptive_thresholds: Vec<f32>,
    /// The two-level BVH against the same scene flattened (`--instancing`):
    /// forest patches of these sides (side^2 instances), both ways, then
    /// the full forest two-level only (empty: skipped).
    pub instancing_sides: Vec<usize>,
    /// The path tracer with and without caustic photons on the glass
    /// Cornell box against its Mitsuba reference (`--caustics`): these
    /// sample counts (empty: skipped), `caustic_photons` a pass.
    pub caustics_spp: Vec<u32>,
    pub caustic_photons: u32,
}

impl Default for BenchOptions {
    /// The quick default run (`vkwave bench`): under 3 minutes on a 2-core
    /// lavapipe machine.
    fn default() -> Self {
        BenchOptions {
            scenes: ["cornell", "spheres", "heavy"].map(String::from).to_vec(),
            size: 512,
            runs: 3,
            spp: 1,
            depths: vec![8],
            naive: false,
            integrators: vec![Integrator::Whitted, Integrator::Path],
            path_depth: 8,
            rmse_target: 0.05,
            sphere_methods: false,
            traversal_only: false,
            accels: Vec::new(),
            denoise_spp: Vec::new(),
            denoise_sizes: Vec::new(),
            denoise_reference_spp: 1024,
            adaptive_thresholds: Vec::new(),
            instancing_sides: Vec::new(),
            caustics_spp: Vec::new(),
            caustic_photons: crate::render::Caustics::default_photons(128 * 128),
        }
    }
}

impl BenchOptions {
    /// The whole table (`vkwave bench --full`): every built-in scene, four
    /// Whitted depths, naive appends, the ray-sphere methods, 1024 x 1024.
    pub fn full() -> Self {
        BenchOptions {
            scenes: ["cornell", "spheres", "materials", "primitives", "heavy"]
                .map(String::from)
                .to_vec(),
            size: 1024,
            runs: 5,
            depths: vec![1, 2, 4, 8],
            naive: true,
            sphere_methods: true,
            ..Default::default()
        }
    }
}

/// The median of `v` (sorted in place; 0 when empty).
pub fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Runs the benchmarks `o` asks for on `r`, reporting each step to `log`.
pub fn run(r: &mut Renderer, o: &BenchOptions, log: &mut dyn FnMut(&str)) -> Result<BenchReport> {
    if o.runs == 0 {
        return Err(Error::Invalid("--runs must be at least 1".into()));
    }
    let info = &r.device.info;
    let mut report = BenchReport {
        device: format!("{} ({})", info.name, info.type_name()),
        driver: info.driver.clone(),
        size: o.size,
        spp: o.spp,
        runs: o.runs,
        pipeline_ms: Vec::new(),
        scenes: Vec::new(),
        results: Vec::new(),
        path_results: Vec::new(),
        path_depth: o.path_depth,
        convergence: Vec::new(),
        sphere_tests: Vec::new(),
        traversal: Vec::new(),
        accel_tests: Vec::new(),
        instancing_tests: Vec::new(),
        denoise_tests: Vec::new(),
        adaptive_tests: Vec::new(),
        radiosity_tests: Vec::new(),
        caustics_tests: Vec::new(),
        ray_sets: Vec::new(),
    };
    for name in &o.scenes {
        bench_scene(r, o, name, &mut report, log)?;
    }
    studies(r, o, &mut report, log)?;
    report.pipeline_ms = r
        .created_pipelines()
        .iter()
        .map(|(k, f, d)| (format!("{} ({f})", k.name()), d.as_secs_f64() * 1e3))
        .collect();
    Ok(report)
}

/// One scene of the suite: its BVH, the traversal table, the structures
/// and sphere tests when asked, then Whitted frames at each depth and
/// path-traced frames, every architecture taking turns.
fn bench_scene(
    r: &mut Renderer,
    o: &BenchOptions,
    name: &str,
    report: &mut BenchReport,
    log: &mut dyn FnMut(&str),
) -> Result<()> {
    log(&format!("{name}: loading and building the BVH"));
    let scene = Scene::load(name)?;
    let gs = r.upload(&scene)?;
    report.scenes.push(SceneInfo {
        scene: gs.name.clone(),
        triangles: gs.triangle_count,
        spheres: gs.sphere_count,
        bvh_build_ms: gs.bvh.build_ms,
        bvh_nodes: gs.bvh.nodes,
        bvh_depth: gs.bvh.max_depth,
        sah_cost: gs.bvh.sah_cost,
    });
    log(&format!("{name}: traversal (camera and diffuse rays)"));
    let traversal = traversal_tests(r, &gs, o, &mut report.ray_sets)?;
    report.traversal.extend(traversal);
    if !o.accels.is_empty() {
        report.accel_tests.extend(accel_tests(r, &scene, o, log)?);
    }
    let round = scene.spheres.len()
        + scene
            .shapes
            .iter()
            .filter(|s| s.kind == crate::scene::ShapeKind::Ellipsoid)
            .count();
    if round > 0 && o.sphere_methods {
        log(&format!("{name}: algebraic vs geometric sphere test"));
        let ([algebraic_mrays, geometric_mrays], _) = trace_mrays(
            r,
            &gs,
            &crate::render::camera_rays(&gs.camera, o.size, o.size),
            o.runs,
            [Kernel::TraceClosest, Kernel::TraceClosestGeometric],
        )?;
        report.sphere_tests.push(SphereTest {
            scene: gs.name.clone(),
            spheres_and_ellipsoids: round,
            algebraic_mrays,
            geometric_mrays,
        });
    }
    if o.traversal_only {
        return Ok(());
    }
    let variants: Vec<(&str, Arch, bool)> = VARIANTS
        .iter()
        .copied()
        .filter(|v| o.naive || !v.2)
        .collect();
    if o.integrators.contains(&Integrator::Whitted) && gs.fog.is_some() {
        log(&format!(
            "{name}: whitted skipped (the scene's fog scatters in the path tracer only)"
        ));
    } else if o.integrators.contains(&Integrator::Whitted) {
        for &depth in &o.depths {
            log(&format!("{name}: whitted, max depth {depth}"));
            let m = measure_depth(r, &gs, o, Integrator::Whitted, &variants, depth)?;
            report.results.extend(m);
        }
    }
    if o.integrators.contains(&Integrator::Path) {
        log(&format!("{name}: path, max depth {}", o.path_depth));
        let m = measure_depth(r, &gs, o, Integrator::Path, &VARIANTS[..2], o.path_depth)?;
        report.path_results.extend(m);
    }
    Ok(())
}

/// The studies after the suite, each when asked: convergence to the
/// reference, the denoiser's quality, adaptive sampling, instancing,
/// radiosity.
fn studies(
    r: &mut Renderer,
    o: &BenchOptions,
    report: &mut BenchReport,
    log: &mut dyn FnMut(&str),
) -> Result<()> {
    if o.integrators.contains(&Integrator::Path) && o.rmse_target > 0.0 && !o.traversal_only {
        log(&format!(
            "cornell: time to relative RMSE {} against Mitsuba 3",
            o.rmse_target
        ));
        report.convergence = converge(r, o.rmse_target)?;
    }
    if !o.denoise_spp.is_empty() {
        log("cornell, cornell-glass, textured_lambert: denoiser quality against the Mitsuba 3 references");
        report.denoise_tests = denoise_quality(r, &o.denoise_spp)?;
        log("textured: denoised and upscaled against a 2048-spp render");
        report.denoise_tests.extend(texture_quality(r)?);
        for &size in &o.denoise_sizes {
            log(&format!(
                "cornell, cornell-glass, textured_lambert at {size} x {size}: raw, a-trous and neural against {}-spp renders",
                o.denoise_reference_spp
            ));
            report.denoise_tests.extend(denoise_quality_at(
                r,
                size,
                &o.denoise_spp,
                o.denoise_reference_spp,
            )?);
        }
    }
    if !o.adaptive_thresholds.is_empty() {
        log("cornell: adaptive sampling against uniform sampling");
        report.adaptive_tests = adaptive_sweep(r, &o.adaptive_thresholds)?;
    }
    if !o.instancing_sides.is_empty() {
        report.instancing_tests = instancing_tests(r, o, log)?;
    }
    if !o.caustics_spp.is_empty() {
        log("cornell-glass: the path tracer with and without caustic photons against Mitsuba 3");
        report.caustics_tests = caustics_quality(r, &o.caustics_spp, o.caustic_photons, o.runs)?;
    }
    if o.integrators.contains(&Integrator::Radiosity) && !o.traversal_only {
        log("cornell: radiosity against the path tracer");
        report.radiosity_tests = radiosity_bench(r)?;
    }
    Ok(())
}
