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
    /// Adaptive sampling against uniform 256 spp (`--adaptive`): these
    /// thresholds, each with up to ADAPTIVE_MAX_SPP spp (empty: skipped).
    pub adaptive_thresholds: Vec<f32>,
    /// The two-level BVH against the same scene flattened (`--instancing`):
    /// forest patches of these sides (side^2 instances), both ways, then
    /// the full forest two-level only (empty: skipped).
    pub instancing_sides: Vec<usize>,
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
            adaptive_thresholds: Vec::new(),
            instancing_sides: Vec::new(),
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

/// One (scene, variant, depth) measurement: medians over the runs.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct Measurement {
    pub scene: String,
    pub variant: String,
    pub max_depth: u32,
    pub frame_ms: f64,
    pub mrays_total: f64,
    pub primary_rays: u64,
    pub shadow_rays: u64,
    pub reflect_rays: u64,
    pub refract_rays: u64,
    /// Rays of each type per second of the whole frame's GPU time.
    pub mrays_primary: f64,
    pub mrays_shadow: f64,
    pub mrays_reflect: f64,
    pub mrays_refract: f64,
    /// Wavefront: GPU ms per pass name, summed over depths.
    pub pass_ms: BTreeMap<String, f64>,
    /// Wavefront: primary rays per second of the depth-0 extend pass alone,
    /// shadow rays per second of the shadow passes alone.
    pub isolated_primary_mrays: f64,
    pub isolated_shadow_mrays: f64,
    pub occupancy: Vec<DepthOccupancy>,
    pub batches: u32,
}

#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct SceneInfo {
    pub scene: String,
    pub triangles: usize,
    pub spheres: usize,
    pub bvh_build_ms: f64,
    pub bvh_nodes: usize,
    pub bvh_depth: usize,
    pub sah_cost: f32,
}

/// Camera rays against a scene with the algebraic and the geometric
/// ray-sphere test (trace kernel alone, GPU time).
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct SphereTest {
    pub scene: String,
    pub spheres_and_ellipsoids: usize,
    pub algebraic_mrays: f64,
    pub geometric_mrays: f64,
}

/// Closest- or any-hit throughput of the trace kernel alone on one ray set
/// (GPU time of the kernel, median over the runs), with the traversal's work
/// per ray counted on the GPU.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct TraversalTest {
    pub scene: String,
    /// "camera" (pixel centres), "diffuse" (cosine-distributed bounces from
    /// the camera rays' hits: incoherent), "diffuse any-hit" (the same rays,
    /// occlusion only).
    pub rays: String,
    pub count: usize,
    pub mrays: f64,
    /// Inner nodes fetched and primitives tested per ray.
    pub nodes_per_ray: f64,
    pub prims_per_ray: f64,
    /// Node fetches that did work, of those the SIMD vectors paid for
    /// (sum of nodes / sum of each ray's subgroup maximum).
    pub simd_use: f64,
}

/// One acceleration structure on one scene: its build, and the trace
/// kernel's throughput on the same three ray sets as every other structure
/// (median over the runs, the structures taking turns run by run).
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct AccelTest {
    pub scene: String,
    pub stats: AccelStats,
    /// Closest hit of camera rays (pixel centres).
    pub camera_mrays: f64,
    /// Closest hit of one cosine bounce from each camera hit (incoherent).
    pub diffuse_mrays: f64,
    /// Any hit of a shadow ray from each camera hit to the scene's light.
    pub shadow_mrays: f64,
    /// Work per diffuse ray: nodes or cells visited, primitives tested.
    pub diffuse_nodes_per_ray: f64,
    pub diffuse_prims_per_ray: f64,
}

/// `--instancing`: one forest patch stored one way.
#[derive(Clone, Debug, serde::Serialize)]
pub struct InstancingTest {
    pub scene: String,
    /// "two-level" or "flattened".
    pub layout: String,
    pub instances: usize,
    /// Triangles stored (each mesh once, or every copy).
    pub stored_triangles: usize,
    /// Triangles shown.
    pub placed_triangles: u64,
    /// BVH build (both levels), ms.
    pub build_ms: f64,
    /// Every scene buffer uploaded (geometry, structure, materials).
    pub bytes: u64,
    pub camera_mrays: f64,
    pub diffuse_mrays: f64,
    pub shadow_mrays: f64,
    pub diffuse_nodes_per_ray: f64,
    pub diffuse_prims_per_ray: f64,
}

/// How long one architecture's path tracer takes to bring the Cornell box
/// (128 x 128, max depth 8) within `target` relative RMSE of the Mitsuba 3
/// reference: samples per pixel doubled until it does.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct Convergence {
    pub variant: String,
    pub target: f64,
    /// (spp, relative RMSE, GPU ms) of each render tried.
    pub curve: Vec<(u32, f64, f64)>,
    pub spp: u32,
    pub gpu_ms: f64,
}

/// One render of the adaptive-sampling comparison: the Cornell box (path
/// tracer, wavefront) uniform, or adaptive at a threshold, against the
/// reference.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct AdaptiveTest {
    pub scene: String,
    pub arch: String,
    /// 0 for the uniform render.
    pub threshold: f32,
    /// The most a pixel gets (the uniform render: what every pixel gets).
    pub max_spp: u32,
    pub mean_spp: f64,
    pub rel_rmse: f64,
    pub rel_rmse_off_emitters: f64,
    /// GPU time of the whole render (the adaptive pass included).
    pub gpu_ms: f64,
    /// The uniform render: the fewest samples, as a fraction of uniform
    /// sampling's, that any per-pixel allocation needs for the same squared
    /// error off the light, mean(sigma)^2 / mean(sigma^2) (sigma: a pixel's
    /// per-sample luminance deviation; the optimum takes n ~ sigma).
    pub best_fraction: Option<f64>,
}

/// `--integrators radiosity`: one solver setting on the built-in Cornell box
/// (128 x 128), against the Mitsuba 3 reference off the light, and the
/// path tracer's time to the same error.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct RadiosityTest {
    pub patch_size: f32,
    pub epsilon: f32,
    pub elements: usize,
    pub shooters: usize,
    pub iterations: u32,
    pub solve_gpu_ms: f64,
    /// The whole solve on the host's clock (meshing, uploads, readbacks).
    pub solve_wall_ms: f64,
    /// Visibility rays of the form factors per second of solve GPU time.
    pub mrays: f64,
    /// GPU time of one displayed frame (RADIOSITY_DISPLAY_SPP spp).
    pub display_ms: f64,
    /// Mean luminance off the light over the reference's.
    pub mean_ratio: f64,
    pub rel_rmse_off_emitters: f64,
    /// The path tracer's first power-of-two spp at or under this error off
    /// the light, and its GPU time (0: not reached by PATH_MAX_SPP).
    pub path_spp: u32,
    pub path_ms: f64,
    /// The fewest shots (of 1, 2, 4, ..) whose image, with the ambient
    /// term, has its mean off the light within 3% of the reference's, and
    /// that solve's GPU time (the default setting only; 0: not measured).
    pub shots_to_mean: u32,
    pub ms_to_mean: f64,
}

/// Samples per pixel of the radiosity display in the bench (anti-aliasing).
pub const RADIOSITY_DISPLAY_SPP: u32 = 4;
/// The path tracer's curve in the radiosity comparison stops here.
const PATH_MAX_SPP: u32 = 4096;

/// Adaptive renders take up to this many spp in the comparison.
pub const ADAPTIVE_MAX_SPP: u32 = 1024;
/// ... and are compared with uniform sampling at this many.
pub const ADAPTIVE_UNIFORM_SPP: u32 = 256;

/// One row of the denoiser's quality table: a render of a reference scene
/// at `spp`, raw or denoised, against the reference.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct DenoiseTest {
    pub scene: String,
    pub size: u32,
    pub spp: u32,
    /// "raw", "denoised", "adaptive", "upscaled x2" (`spp` at half the
    /// width and height), "upscaled x2, 4x spp", each also "+ denoised"
    /// (adaptive: up to 4 spp, the threshold tuned for a mean of `spp`).
    pub method: String,
    /// Adaptive sampling's threshold (0: uniform).
    pub threshold: f32,
    pub mean_spp: f64,
    /// Relative RMSE over every pixel, and over the pixels that do not see
    /// an emitter (normalised by those pixels' mean).
    pub rel_rmse: f64,
    pub rel_rmse_off_emitters: f64,
    /// SSIM of the displayed luminance, every pixel and off the emitters.
    pub ssim: f64,
    pub ssim_off_emitters: f64,
    /// GPU time of the render (sample passes and, denoised, the filter).
    pub gpu_ms: f64,
    /// GPU time of the denoise passes alone.
    pub denoise_ms: f64,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct BenchReport {
    pub device: String,
    pub driver: String,
    pub size: u32,
    pub spp: u32,
    pub runs: usize,
    pub pipeline_ms: Vec<(String, f64)>,
    pub scenes: Vec<SceneInfo>,
    pub results: Vec<Measurement>,
    /// The path tracer (max depth `path_depth`), megakernel and wavefront.
    pub path_results: Vec<Measurement>,
    pub path_depth: u32,
    pub convergence: Vec<Convergence>,
    pub sphere_tests: Vec<SphereTest>,
    pub traversal: Vec<TraversalTest>,
    /// `--accels`: every structure on every scene.
    pub accel_tests: Vec<AccelTest>,
    /// `--instancing`: the two-level BVH against flattened copies.
    pub instancing_tests: Vec<InstancingTest>,
    /// `--denoise`: the denoiser's quality table.
    pub denoise_tests: Vec<DenoiseTest>,
    /// `--adaptive`: uniform 256 spp, then adaptive at each threshold.
    pub adaptive_tests: Vec<AdaptiveTest>,
    /// `--integrators radiosity`: the solver against the path tracer.
    pub radiosity_tests: Vec<RadiosityTest>,
    /// The ray sets of `traversal`, for peers to trace the very same rays
    /// (written by [`BenchReport::write`] as `rays-<scene>-<set>.bin`).
    #[serde(skip)]
    pub ray_sets: Vec<(String, String, Vec<GpuRay>)>,
}

/// The table cells [`race`] measured: camera, diffuse and shadow Mrays/s,
/// nodes and primitives per diffuse ray, and the diffuse rate against a
/// baseline's ("-" without one), ending the row.
fn race_cells(mrays: [f64; 3], work: (f64, f64), baseline_diffuse: Option<f64>) -> String {
    let ratio = baseline_diffuse
        .map(|b| sig3(mrays[1] / b.max(1e-9)))
        .unwrap_or_else(|| "-".into());
    format!(
        "{} | {} | {} | {:.1} | {:.1} | {} |",
        sig3(mrays[0]),
        sig3(mrays[1]),
        sig3(mrays[2]),
        work.0,
        work.1,
        ratio
    )
}

/// `x` with two decimals, or three significant digits below 0.1 (a grid on
/// the stadium runs at thousandths of a Mray/s).
fn sig3(x: f64) -> String {
    if x >= 0.1 || x == 0.0 {
        format!("{x:.2}")
    } else {
        let digits = (2 - x.abs().log10().floor() as i32).clamp(2, 9) as usize;
        format!("{x:.digits$}")
    }
}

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

const VARIANTS: [(&str, Arch, bool); 3] = [
    ("megakernel", Arch::Megakernel, false),
    ("wavefront", Arch::Wavefront, false),
    ("wavefront-naive", Arch::Wavefront, true),
];

fn options(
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
fn measure_depth(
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

fn summarize(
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

/// One cosine-distributed bounce from each camera ray's hit (an incoherent
/// ray set like a path tracer's second segment), from a fixed hash so every
/// run and every peer gets the same rays.
fn diffuse_rays(camera: &[GpuRay], hits: &TraceResult) -> Vec<GpuRay> {
    let hash = |mut x: u32| {
        x ^= x >> 16;
        x = x.wrapping_mul(0x7feb_352d);
        x ^= x >> 15;
        x = x.wrapping_mul(0x846c_a68b);
        x ^= x >> 16;
        (x >> 8) as f32 / (1u32 << 24) as f32
    };
    camera
        .iter()
        .zip(&hits.hits)
        .zip(&hits.normals)
        .enumerate()
        .filter(|(_, ((_, h), _))| h.prim != crate::gpu_types::NO_HIT)
        .map(|(i, ((ray, h), n))| {
            let o = glam::Vec3::from(ray.origin) + glam::Vec3::from(ray.dir) * h.t;
            let (u1, u2) = (hash(2 * i as u32), hash(2 * i as u32 + 1));
            let (r, phi) = (u1.sqrt(), std::f32::consts::TAU * u2);
            let (t, b) = n.any_orthonormal_pair();
            let d = t * (r * phi.cos()) + b * (r * phi.sin()) + *n * (1.0 - u1).max(0.0).sqrt();
            GpuRay {
                // Off the surface by a relative 1e-4 of the hit distance.
                origin: (o + *n * (1e-4 * h.t.max(1.0))).to_array(),
                tmin: 0.0,
                dir: d.to_array(),
                tmax: 1e30,
            }
        })
        .collect()
}

/// `rays` ordered by direction octant, then by the Morton code of the origin
/// in the rays' bounding box (10 bits per axis): the binning a wavefront
/// could do between passes, to measure what coherence buys the traversal.
fn sort_rays(rays: &[GpuRay]) -> Vec<GpuRay> {
    let mut lo = glam::Vec3::splat(f32::MAX);
    let mut hi = glam::Vec3::splat(f32::MIN);
    for r in rays {
        lo = lo.min(r.origin.into());
        hi = hi.max(r.origin.into());
    }
    let scale = 1023.0 / (hi - lo).max(glam::Vec3::splat(1e-12));
    let spread = |v: u32| {
        let mut x = v as u64 & 0x3FF;
        x = (x | (x << 16)) & 0x0300_00FF;
        x = (x | (x << 8)) & 0x0300_F00F;
        x = (x | (x << 4)) & 0x030C_30C3;
        x = (x | (x << 2)) & 0x0924_9249;
        x
    };
    let key = |r: &GpuRay| {
        let c = ((glam::Vec3::from(r.origin) - lo) * scale).as_uvec3();
        let octant = (r.dir[0] < 0.0) as u64
            | ((r.dir[1] < 0.0) as u64) << 1
            | ((r.dir[2] < 0.0) as u64) << 2;
        octant << 30 | spread(c.x) | spread(c.y) << 1 | spread(c.z) << 2
    };
    let mut out = rays.to_vec();
    out.sort_by_key(key);
    out
}

/// Median Mrays/s of `rays` traced with each of `kernels`, from the kernel's
/// GPU time; the kernels take turns run by run (after a warm-up each), like
/// the variants. Also returns the last run of the first kernel.
fn trace_mrays<const N: usize>(
    r: &mut Renderer,
    gs: &GpuScene,
    rays: &[GpuRay],
    runs: usize,
    kernels: [Kernel; N],
) -> Result<([f64; N], TraceResult)> {
    let mut first = None;
    for k in kernels {
        let res = r.trace_with(gs, rays, k)?; // warm-up
        first.get_or_insert(res);
    }
    let mut v: [Vec<f64>; N] = std::array::from_fn(|_| Vec::new());
    for _ in 0..runs {
        for (i, &k) in kernels.iter().enumerate() {
            let res = r.trace_with(gs, rays, k)?;
            v[i].push(rays.len() as f64 / res.gpu_ns * 1e3);
        }
    }
    let first = first.ok_or_else(|| Error::Invalid("no trace kernel".into()))?;
    Ok((v.map(|mut x| median(&mut x)), first))
}

/// A shadow ray from each camera hit towards the scene's first punctual
/// light (a directional one: along its direction, unbounded), or the centre
/// of its emitters, or straight up when it has neither.
fn shadow_rays(scene: &Scene, camera: &[GpuRay], hits: &TraceResult) -> Vec<GpuRay> {
    use crate::scene::LightKind;
    let emitters = scene
        .triangles
        .iter()
        .filter(|t| {
            scene
                .materials
                .get(t.material as usize)
                .is_some_and(|m| m.emission.max_element() > 0.0)
        })
        .fold((glam::Vec3::ZERO, 0.0f32), |(c, n), t| {
            (c + (t.p[0] + t.p[1] + t.p[2]) / 3.0, n + 1.0)
        });
    camera
        .iter()
        .zip(&hits.hits)
        .zip(&hits.normals)
        .filter(|((_, h), _)| h.prim != crate::gpu_types::NO_HIT)
        .map(|((ray, h), n)| {
            let p = glam::Vec3::from(ray.origin) + glam::Vec3::from(ray.dir) * h.t;
            let (dir, dist) = match scene.lights.first() {
                Some(l) if l.kind == LightKind::Directional => (-l.direction.normalize(), 1e30),
                Some(l) => (
                    (l.position - p).normalize_or_zero(),
                    (l.position - p).length(),
                ),
                None if emitters.1 > 0.0 => {
                    let c = emitters.0 / emitters.1;
                    ((c - p).normalize_or_zero(), (c - p).length())
                }
                None => (glam::Vec3::Y, 1e30),
            };
            let o = p + *n * (1e-4 * h.t.max(1.0)) * n.dot(dir).signum();
            GpuRay {
                origin: o.to_array(),
                tmin: 0.0,
                dir: dir.to_array(),
                tmax: if dist < 1e30 {
                    dist * (1.0 - 1e-4)
                } else {
                    1e30
                },
            }
        })
        .collect()
}

/// `--accels`: every structure on `scene`, built and uploaded side by side,
/// the same camera, diffuse and shadow rays traced through each (rays from
/// the first structure's hits), the structures taking turns run by run.
fn accel_tests(
    r: &mut Renderer,
    scene: &Scene,
    o: &BenchOptions,
    log: &mut dyn FnMut(&str),
) -> Result<Vec<AccelTest>> {
    let mut uploaded = Vec::new();
    for &a in &o.accels {
        log(&format!("{}: building the {}", scene.name, a.name()));
        uploaded.push(r.upload_with(scene, a)?);
    }
    log(&format!(
        "{}: tracing through {} structures",
        scene.name,
        uploaded.len()
    ));
    let raced = race(r, scene, &uploaded, o)?;
    Ok(uploaded
        .iter()
        .zip(raced)
        .map(|(gs, t)| AccelTest {
            scene: gs.name.clone(),
            stats: gs.accel.clone(),
            camera_mrays: t.mrays[0],
            diffuse_mrays: t.mrays[1],
            shadow_mrays: t.mrays[2],
            diffuse_nodes_per_ray: t.work.0,
            diffuse_prims_per_ray: t.work.1,
        })
        .collect())
}

/// One uploaded scene's figures in [`race`]: camera, diffuse and shadow
/// Mrays/s (medians), and nodes / primitives per diffuse ray.
struct Raced {
    mrays: [f64; 3],
    work: (f64, f64),
}

/// The same camera, diffuse and shadow rays (from the first upload's hits;
/// shadow rays towards `scene`'s light) through each of `uploaded` (the
/// same scene stored different ways), taking turns run by run.
fn race(
    r: &mut Renderer,
    scene: &Scene,
    uploaded: &[GpuScene],
    o: &BenchOptions,
) -> Result<Vec<Raced>> {
    let Some(first) = uploaded.first() else {
        return Ok(Vec::new());
    };
    let camera = crate::render::camera_rays(&first.camera, o.size, o.size);
    let camera_hits = r.trace_with(first, &camera, Kernel::TraceClosest)?;
    let diffuse = diffuse_rays(&camera, &camera_hits);
    let shadow = shadow_rays(scene, &camera, &camera_hits);
    let sets = [
        (camera, Kernel::TraceClosest),
        (diffuse, Kernel::TraceClosest),
        (shadow, Kernel::TraceAny),
    ];
    let mut mrays = vec![[Vec::new(), Vec::new(), Vec::new()]; uploaded.len()];
    let mut work = vec![(0.0, 0.0); uploaded.len()];
    for run in 0..=o.runs {
        for (i, gs) in uploaded.iter().enumerate() {
            for (k, (rays, kernel)) in sets.iter().enumerate() {
                if rays.is_empty() {
                    continue;
                }
                let res = r.trace_with(gs, rays, *kernel)?;
                if run == 0 {
                    // The warm-up run counts the work.
                    if k == 1 {
                        let n = res.cost.len().max(1) as f64;
                        work[i] = (
                            res.cost.iter().map(|c| c.nodes as f64).sum::<f64>() / n,
                            res.cost.iter().map(|c| c.prims as f64).sum::<f64>() / n,
                        );
                    }
                    continue;
                }
                mrays[i][k].push(rays.len() as f64 / res.gpu_ns * 1e3);
            }
        }
    }
    Ok(mrays
        .into_iter()
        .zip(work)
        .map(|(m, work)| Raced {
            mrays: m.map(|mut v| median(&mut v)),
            work,
        })
        .collect())
}

/// `--instancing`: each forest patch through its two-level BVH and
/// flattened (every instance's triangles copied into one single-level
/// BVH), on the same rays, taking turns; then the full forest, which only
/// the two-level BVH can hold.
fn instancing_tests(
    r: &mut Renderer,
    o: &BenchOptions,
    log: &mut dyn FnMut(&str),
) -> Result<Vec<InstancingTest>> {
    use crate::scene::forest;
    let mut out = Vec::new();
    let mut sides = o.instancing_sides.clone();
    sides.retain(|&s| s != forest::FOREST_SIDE);
    sides.push(forest::FOREST_SIDE);
    for side in sides {
        let scene = forest::forest_with(side);
        let mut layouts = vec![("two-level", scene.clone())];
        if side != forest::FOREST_SIDE {
            layouts.push(("flattened", scene.flattened()?));
        }
        let mut uploaded = Vec::new();
        for (name, s) in &layouts {
            log(&format!("{}: building the {name} BVH", scene.name));
            uploaded.push(r.upload(s)?);
        }
        log(&format!("{}: tracing", scene.name));
        let raced = race(r, &scene, &uploaded, o)?;
        for (((layout, s), gs), t) in layouts.iter().zip(&uploaded).zip(raced) {
            out.push(InstancingTest {
                scene: scene.name.clone(),
                layout: layout.to_string(),
                instances: scene.instancing.instances.len(),
                stored_triangles: s.triangles.len(),
                placed_triangles: scene.placed_triangle_count(),
                build_ms: gs.accel.build_ms,
                bytes: gs.bytes,
                camera_mrays: t.mrays[0],
                diffuse_mrays: t.mrays[1],
                shadow_mrays: t.mrays[2],
                diffuse_nodes_per_ray: t.work.0,
                diffuse_prims_per_ray: t.work.1,
            });
        }
    }
    Ok(out)
}

/// The traversal table of one scene: camera rays, diffuse bounces, and the
/// bounces as occlusion queries.
fn traversal_tests(
    r: &mut Renderer,
    gs: &GpuScene,
    o: &BenchOptions,
    ray_sets: &mut Vec<(String, String, Vec<GpuRay>)>,
) -> Result<Vec<TraversalTest>> {
    let camera = crate::render::camera_rays(&gs.camera, o.size, o.size);
    let ([mrays], camera_hits) = trace_mrays(r, gs, &camera, o.runs, [Kernel::TraceClosest])?;
    let diffuse = diffuse_rays(&camera, &camera_hits);
    let test = |rays: &str, count, mrays, res: &TraceResult| {
        let n = res.cost.len().max(1) as f64;
        let nodes: u64 = res.cost.iter().map(|c| c.nodes as u64).sum();
        let prims: u64 = res.cost.iter().map(|c| c.prims as u64).sum();
        let paid: u64 = res.subgroup_nodes.iter().map(|&m| m as u64).sum();
        TraversalTest {
            scene: gs.name.clone(),
            rays: rays.into(),
            count,
            mrays,
            nodes_per_ray: nodes as f64 / n,
            prims_per_ray: prims as f64 / n,
            simd_use: nodes as f64 / paid.max(1) as f64,
        }
    };
    let mut out = vec![test("camera", camera.len(), mrays, &camera_hits)];
    if !diffuse.is_empty() {
        let ([closest], res) = trace_mrays(r, gs, &diffuse, o.runs, [Kernel::TraceClosest])?;
        out.push(test("diffuse", diffuse.len(), closest, &res));
        let sorted = sort_rays(&diffuse);
        let ([closest], res) = trace_mrays(r, gs, &sorted, o.runs, [Kernel::TraceClosest])?;
        out.push(test("diffuse, sorted", sorted.len(), closest, &res));
        let ([any], res) = trace_mrays(r, gs, &diffuse, o.runs, [Kernel::TraceAny])?;
        out.push(test("diffuse any-hit", diffuse.len(), any, &res));
    }
    ray_sets.push((gs.name.clone(), "camera".into(), camera));
    ray_sets.push((gs.name.clone(), "diffuse".into(), diffuse));
    Ok(out)
}

pub fn run(r: &mut Renderer, o: &BenchOptions, log: &mut dyn FnMut(&str)) -> Result<BenchReport> {
    if o.runs == 0 {
        return Err(Error::Invalid("--runs must be at least 1".into()));
    }
    let mut scenes = Vec::new();
    let mut results = Vec::new();
    let mut path_results = Vec::new();
    let mut sphere_tests = Vec::new();
    let mut traversal = Vec::new();
    let mut accel_results = Vec::new();
    let mut ray_sets = Vec::new();
    for name in &o.scenes {
        log(&format!("{name}: loading and building the BVH"));
        let scene = Scene::load(name)?;
        let gs = r.upload(&scene)?;
        scenes.push(SceneInfo {
            scene: gs.name.clone(),
            triangles: gs.triangle_count,
            spheres: gs.sphere_count,
            bvh_build_ms: gs.bvh.build_ms,
            bvh_nodes: gs.bvh.nodes,
            bvh_depth: gs.bvh.max_depth,
            sah_cost: gs.bvh.sah_cost,
        });
        let round = scene.spheres.len()
            + scene
                .shapes
                .iter()
                .filter(|s| s.kind == crate::scene::ShapeKind::Ellipsoid)
                .count();
        log(&format!("{name}: traversal (camera and diffuse rays)"));
        traversal.extend(traversal_tests(r, &gs, o, &mut ray_sets)?);
        if !o.accels.is_empty() {
            accel_results.extend(accel_tests(r, &scene, o, log)?);
        }
        if round > 0 && o.sphere_methods {
            log(&format!("{name}: algebraic vs geometric sphere test"));
            let ([algebraic_mrays, geometric_mrays], _) = trace_mrays(
                r,
                &gs,
                &crate::render::camera_rays(&gs.camera, o.size, o.size),
                o.runs,
                [Kernel::TraceClosest, Kernel::TraceClosestGeometric],
            )?;
            sphere_tests.push(SphereTest {
                scene: gs.name.clone(),
                spheres_and_ellipsoids: round,
                algebraic_mrays,
                geometric_mrays,
            });
        }
        let variants: Vec<(&str, Arch, bool)> = VARIANTS
            .iter()
            .copied()
            .filter(|v| o.naive || !v.2)
            .collect();
        if o.traversal_only {
            continue;
        }
        if o.integrators.contains(&Integrator::Whitted) {
            for &depth in &o.depths {
                log(&format!("{name}: whitted, max depth {depth}"));
                results.extend(measure_depth(
                    r,
                    &gs,
                    o,
                    Integrator::Whitted,
                    &variants,
                    depth,
                )?);
            }
        }
        if o.integrators.contains(&Integrator::Path) {
            log(&format!("{name}: path, max depth {}", o.path_depth));
            path_results.extend(measure_depth(
                r,
                &gs,
                o,
                Integrator::Path,
                &VARIANTS[..2],
                o.path_depth,
            )?);
        }
    }
    let mut convergence = Vec::new();
    if o.integrators.contains(&Integrator::Path) && o.rmse_target > 0.0 && !o.traversal_only {
        log(&format!(
            "cornell: time to relative RMSE {} against Mitsuba 3",
            o.rmse_target
        ));
        convergence = converge(r, o.rmse_target)?;
    }
    let mut denoise_tests = Vec::new();
    if !o.denoise_spp.is_empty() {
        log("cornell, cornell-glass, textured_lambert: denoiser quality against the Mitsuba 3 references");
        denoise_tests = denoise_quality(r, &o.denoise_spp)?;
        log("textured: denoised and upscaled against a 2048-spp render");
        denoise_tests.extend(texture_quality(r)?);
    }
    let mut adaptive_tests = Vec::new();
    if !o.adaptive_thresholds.is_empty() {
        log("cornell: adaptive sampling against uniform sampling");
        adaptive_tests = adaptive_sweep(r, &o.adaptive_thresholds)?;
    }
    let mut instancing = Vec::new();
    if !o.instancing_sides.is_empty() {
        instancing = instancing_tests(r, o, log)?;
    }
    let mut radiosity_tests = Vec::new();
    if o.integrators.contains(&Integrator::Radiosity) && !o.traversal_only {
        log("cornell: radiosity against the path tracer");
        radiosity_tests = radiosity_bench(r)?;
    }
    let info = &r.device.info;
    Ok(BenchReport {
        device: format!("{} ({})", info.name, info.type_name()),
        driver: info.driver.clone(),
        size: o.size,
        spp: o.spp,
        runs: o.runs,
        pipeline_ms: r
            .created_pipelines()
            .iter()
            .map(|(k, f, d)| (format!("{} ({f})", k.name()), d.as_secs_f64() * 1e3))
            .collect(),
        scenes,
        results,
        path_results,
        path_depth: o.path_depth,
        convergence,
        sphere_tests,
        traversal,
        accel_tests: accel_results,
        instancing_tests: instancing,
        denoise_tests,
        adaptive_tests,
        radiosity_tests,
        ray_sets,
    })
}

/// The Mitsuba 3 reference of the built-in Cornell box (128 x 128, 16384 spp,
/// max depth 9 = vkwave's 8), made by tests/reference/compare_mitsuba.py.
const CORNELL_REFERENCE: &[u8] = include_bytes!("../tests/reference/cornell_mitsuba_128.exr");

/// The Mitsuba 3 reference of the built-in `cornell-glass` (a mirror and a
/// glass sphere; the same size, samples and depth), made by
/// `compare_mitsuba.py --scene cornell-glass`.
const CORNELL_GLASS_REFERENCE: &[u8] =
    include_bytes!("../tests/reference/cornell-glass_mitsuba_128.exr");

/// The Mitsuba 3 reference of `tests/scenes/textured_lambert.toml` (the
/// textured scene with Lambertian materials; the same size, samples and
/// depth), made by `compare_mitsuba.py --scene
/// tests/scenes/textured_lambert.toml`.
const TEXTURED_REFERENCE: &[u8] =
    include_bytes!("../tests/reference/textured_lambert_mitsuba_128.exr");

/// The built-in Cornell reference as rgb pixels, and its size.
fn cornell_reference() -> Result<(u32, Vec<[f32; 3]>)> {
    exr_reference(CORNELL_REFERENCE, "cornell")
}

/// A built-in reference EXR as rgb pixels, and its size.
fn exr_reference(bytes: &[u8], what: &str) -> Result<(u32, Vec<[f32; 3]>)> {
    let img = image::load_from_memory_with_format(bytes, image::ImageFormat::OpenExr)
        .map_err(|e| Error::Invalid(format!("the built-in {what} reference: {e}")))?
        .to_rgb32f();
    Ok((img.width(), img.pixels().map(|p| p.0).collect()))
}

/// Raw and denoised path-traced Cornell boxes (the blocks, and the mirror
/// and glass spheres of `cornell-glass`) and the Lambertian textured scene
/// at each of `spp` against their Mitsuba references (wavefront, max depth 8, seed 7). The emitter mask is
/// the pixels any camera sample of a 64-spp render saw the light in.
fn denoise_quality(r: &mut Renderer, spp: &[u32]) -> Result<Vec<DenoiseTest>> {
    let mut out = Vec::new();
    let textured = Scene::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/scenes/textured_lambert.toml"
    ))?;
    for (scene, bytes) in [
        (crate::scene::builtin::cornell(), CORNELL_REFERENCE),
        (
            crate::scene::builtin::cornell_glass(),
            CORNELL_GLASS_REFERENCE,
        ),
        (textured, TEXTURED_REFERENCE),
    ] {
        out.extend(denoise_quality_of(r, &scene, bytes, spp)?);
    }
    Ok(out)
}

/// [`denoise_quality`] on one scene against its Mitsuba reference.
fn denoise_quality_of(
    r: &mut Renderer,
    scene: &Scene,
    reference: &[u8],
    spp: &[u32],
) -> Result<Vec<DenoiseTest>> {
    let (size, reference) = exr_reference(reference, &scene.name)?;
    let gs = r.upload(scene)?;
    let (base, off) = cornell_setup(r, &gs, size)?;
    let mut out = Vec::new();
    for &n in spp {
        let uniform = RenderOptions {
            spp: n,
            denoise: Some(Default::default()),
            ..base.clone()
        };
        let rep = r.render(&gs, &uniform, &mut |_| {})?;
        let (adaptive, threshold) = adaptive_at_mean_spp(r, &gs, &uniform, n)?;
        // Upscaled x2: a quarter of the path samples at n spp, as many as
        // the full-resolution render at 4 n.
        let up = |spp: u32| RenderOptions {
            spp,
            upscale: Some(2),
            ..uniform.clone()
        };
        let upscaled = r.render(&gs, &up(n), &mut |_| {})?;
        let upscaled4 = r.render(&gs, &up(4 * n), &mut |_| {})?;
        for (rep, kind, t) in [
            (&rep, "", 0.0),
            (&adaptive, "adaptive", threshold),
            (&upscaled, "upscaled x2", 0.0),
            (&upscaled4, "upscaled x2, 4x spp", 0.0),
        ] {
            let q = Quality {
                scene: &gs.name,
                size,
                spp: n,
                reference: &reference,
                off: Some(&off),
            };
            out.extend(q.rows(rep, kind, t));
        }
    }
    Ok(out)
}

/// A reference of vkwave's own: `base` at `spp` with another seed (rgb
/// pixels), for scenes without an independent one.
fn own_reference(
    r: &mut Renderer,
    gs: &GpuScene,
    base: &RenderOptions,
    spp: u32,
) -> Result<Vec<[f32; 3]>> {
    let opts = RenderOptions {
        spp,
        seed: 1,
        ..base.clone()
    };
    let film = r.render(gs, &opts, &mut |_| {})?.film;
    Ok(film.pixels.iter().map(|p| [p[0], p[1], p[2]]).collect())
}

/// What one render of a quality table is measured against.
struct Quality<'a> {
    scene: &'a str,
    size: u32,
    spp: u32,
    reference: &'a [[f32; 3]],
    /// The pixels off the emitters (None: all).
    off: Option<&'a [bool]>,
}

impl Quality<'_> {
    /// The raw and denoised rows of a render made with `denoise`: `kind`
    /// names the method ("" is plain sampling; "upscaled .." counts path
    /// samples per output pixel, a quarter of the traced pixels').
    fn rows(
        &self,
        rep: &crate::render::RenderReport,
        kind: &str,
        threshold: f32,
    ) -> Vec<DenoiseTest> {
        let all_ms = rep.gpu_ns_all() / 1e6;
        let dn_ms = rep.gpu_ns(&crate::render::DENOISE_PASSES) / 1e6;
        let denoised = rep.denoised.as_ref().expect("denoise asked for");
        let share = if kind.starts_with("upscaled") {
            0.25
        } else {
            1.0
        };
        let mean_spp = share * rep.film.mean_spp();
        let names = if kind.is_empty() {
            ["raw".to_string(), "denoised".to_string()]
        } else {
            [kind.to_string(), format!("{kind} + denoised")]
        };
        let [raw_name, denoised_name] = names;
        let r = self.reference;
        [
            (raw_name, &rep.film, all_ms - dn_ms, 0.0),
            (denoised_name, denoised, all_ms, dn_ms),
        ]
        .into_iter()
        .map(|(method, film, ms, d)| DenoiseTest {
            scene: self.scene.to_string(),
            size: self.size,
            spp: self.spp,
            method,
            threshold,
            mean_spp,
            rel_rmse: crate::quality::relative_rmse(film, r, None),
            rel_rmse_off_emitters: crate::quality::relative_rmse(film, r, self.off),
            ssim: crate::quality::ssim(film, r, None),
            ssim_off_emitters: crate::quality::ssim(film, r, self.off),
            gpu_ms: ms,
            denoise_ms: d,
        })
        .collect()
    }
}

/// The textured example scene (tests/scenes/textured.toml) at 16 spp, raw,
/// denoised, upscaled x2 and upscaled + denoised, against a 2048-spp render
/// of vkwave's own (no independent reference: it measures what filtering
/// and upscaling lose against more samples, texture detail above all).
fn texture_quality(r: &mut Renderer) -> Result<Vec<DenoiseTest>> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/scenes/textured.toml");
    let scene = crate::scene::Scene::load(path)?;
    let gs = r.upload(&scene)?;
    let size = 128;
    let base = quality_options(size);
    let reference = own_reference(r, &gs, &base, 2048)?;
    let n = 16;
    let mut out = Vec::new();
    for upscale in [None, Some(2)] {
        let rep = r.render(
            &gs,
            &RenderOptions {
                spp: n,
                upscale,
                denoise: Some(Default::default()),
                ..base.clone()
            },
            &mut |_| {},
        )?;
        let q = Quality {
            scene: &gs.name,
            size,
            spp: n,
            reference: &reference,
            off: None,
        };
        out.extend(q.rows(
            &rep,
            if upscale.is_some() { "upscaled x2" } else { "" },
            0.0,
        ));
    }
    Ok(out)
}

/// An adaptive render of `opts` with up to 4 `n` spp whose threshold is
/// tuned (up to five renders; the spp a pixel needs goes as 1 / threshold^2)
/// until the mean spp is within 10% of `n`: adaptive sampling at the
/// uniform render's sample count. Returns the render closest to `n` and its
/// threshold.
fn adaptive_at_mean_spp(
    r: &mut Renderer,
    gs: &GpuScene,
    opts: &RenderOptions,
    n: u32,
) -> Result<(crate::render::RenderReport, f32)> {
    let mut threshold = 0.8 / (n as f32).sqrt();
    let mut best: Option<(f64, crate::render::RenderReport, f32)> = None;
    for _ in 0..5 {
        let rep = r.render(
            gs,
            &RenderOptions {
                spp: 4 * n,
                adaptive: Some(crate::render::AdaptiveOptions {
                    threshold,
                    min_spp: None,
                }),
                ..opts.clone()
            },
            &mut |_| {},
        )?;
        let mean = rep.film.mean_spp();
        let miss = (mean / n as f64).ln().abs();
        let step = ((mean / n as f64).sqrt() as f32).clamp(0.5, 2.0);
        if best.as_ref().is_none_or(|b| miss < b.0) {
            best = Some((miss, rep, threshold));
        }
        if miss < 0.1 {
            break;
        }
        threshold *= step;
    }
    let (_, rep, t) = best.expect("at least one render");
    Ok((rep, t))
}

/// The quality tables' render options: a `size` x `size` image, path
/// tracer, wavefront, max depth 8, seed 7.
fn quality_options(size: u32) -> RenderOptions {
    RenderOptions {
        width: size,
        height: size,
        seed: 7,
        arch: Arch::Wavefront,
        integrator: Integrator::Path,
        max_depth: 8,
        ..Default::default()
    }
}

/// The reference Cornell box's render options (quality_options) and its
/// emitter mask: the pixels no camera sample of a
/// 64-spp render saw the light in.
fn cornell_setup(r: &mut Renderer, gs: &GpuScene, size: u32) -> Result<(RenderOptions, Vec<bool>)> {
    let base = quality_options(size);
    let probe = r.render(
        gs,
        &RenderOptions {
            spp: 64,
            aov: true,
            ..base.clone()
        },
        &mut |_| {},
    )?;
    let off = probe
        .aov
        .as_ref()
        .expect("AOVs asked for")
        .emitter
        .iter()
        .map(|&e| e == 0.0)
        .collect();
    Ok((base, off))
}

/// Radiosity on the Cornell box at the default patch size and epsilon, and
/// at half the patch size and a tenth of the epsilon; then the path tracer
/// at 1, 2, 4, .. spp until it is as close to the reference off the light
/// as the closer of the two.
fn radiosity_bench(r: &mut Renderer) -> Result<Vec<RadiosityTest>> {
    use crate::radiosity::{default_patch_size, prepare, RadiosityMesh, RadiosityOptions};
    let (size, reference) = cornell_reference()?;
    let scene = prepare(&crate::scene::builtin::cornell());
    let mut gs = r.upload(&scene)?;
    let (base, off) = cornell_setup(r, &gs, size)?;
    let mean_off = |px: &mut dyn Iterator<Item = [f32; 3]>| -> f64 {
        let (mut sum, mut n) = (0.0, 0.0);
        for (p, &o) in px.zip(&off) {
            if o {
                sum += 0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64;
                n += 1.0;
            }
        }
        sum / n
    };
    let ref_mean = mean_off(&mut reference.iter().copied());
    let d = default_patch_size(&scene);
    let display = RenderOptions {
        spp: RADIOSITY_DISPLAY_SPP,
        integrator: Integrator::Radiosity,
        arch: Arch::Megakernel,
        ..base.clone()
    };
    let mut out = Vec::new();
    // The default setting's mesh, kept for the shots-to-mean sweep below.
    let mut default_mesh = None;
    for (patch_size, epsilon) in [(d, crate::radiosity::DEFAULT_EPSILON), (0.5 * d, 0.001)] {
        let start = std::time::Instant::now();
        let mesh = RadiosityMesh::build(&scene, patch_size)?;
        let opts = RadiosityOptions {
            patch_size: Some(patch_size),
            epsilon,
            ..Default::default()
        };
        let s = r.solve_radiosity(&gs, &mesh, &opts, &mut |_| {})?;
        let wall = start.elapsed();
        r.attach_radiosity(&mut gs, &mesh, &s, true, false)?;
        let rep = r.render(&gs, &display, &mut |_| {})?;
        out.push(RadiosityTest {
            patch_size,
            epsilon,
            elements: mesh.elements.len(),
            shooters: mesh.shooters.len(),
            iterations: s.iterations,
            solve_gpu_ms: s.gpu_ns / 1e6,
            solve_wall_ms: wall.as_secs_f64() * 1e3,
            mrays: s.rays as f64 / s.gpu_ns.max(1.0) * 1e3,
            display_ms: rep.gpu_ns_all() / 1e6,
            mean_ratio: mean_off(&mut rep.film.pixels.iter().map(|p| [p[0], p[1], p[2]]))
                / ref_mean,
            rel_rmse_off_emitters: crate::quality::relative_rmse(&rep.film, &reference, Some(&off)),
            ..Default::default()
        });
        default_mesh.get_or_insert(mesh);
    }
    // How soon the default setting's image has the right mean: solves of
    // 1, 2, 4, .. shots, each shown with the ambient term.
    let mesh = default_mesh.expect("the default setting ran first");
    let mut shots = 1;
    while shots <= out[0].iterations {
        let opts = RadiosityOptions {
            max_iterations: shots,
            ..Default::default()
        };
        let s = r.solve_radiosity(&gs, &mesh, &opts, &mut |_| {})?;
        r.attach_radiosity(&mut gs, &mesh, &s, true, false)?;
        let rep = r.render(&gs, &display, &mut |_| {})?;
        let px = &mut rep.film.pixels.iter().map(|p| [p[0], p[1], p[2]]);
        let ratio = mean_off(px) / ref_mean;
        if (ratio - 1.0).abs() < 0.03 {
            out[0].shots_to_mean = shots;
            out[0].ms_to_mean = s.gpu_ns / 1e6;
            break;
        }
        shots *= 2;
    }
    let goal = out
        .iter()
        .map(|t| t.rel_rmse_off_emitters)
        .fold(f64::INFINITY, f64::min);
    let mut spp = 1;
    while spp <= PATH_MAX_SPP {
        let rep = r.render(
            &gs,
            &RenderOptions {
                spp,
                ..base.clone()
            },
            &mut |_| {},
        )?;
        let e = crate::quality::relative_rmse(&rep.film, &reference, Some(&off));
        let ms = rep.gpu_ns_all() / 1e6;
        for t in out.iter_mut() {
            if t.path_spp == 0 && e <= t.rel_rmse_off_emitters {
                t.path_spp = spp;
                t.path_ms = ms;
            }
        }
        if e <= goal {
            break;
        }
        spp *= 2;
    }
    Ok(out)
}

/// Uniform sampling at ADAPTIVE_UNIFORM_SPP, then adaptive sampling at each
/// threshold with up to ADAPTIVE_MAX_SPP, on the reference Cornell box.
fn adaptive_sweep(r: &mut Renderer, thresholds: &[f32]) -> Result<Vec<AdaptiveTest>> {
    let (size, reference) = cornell_reference()?;
    let gs = r.upload(&crate::scene::builtin::cornell())?;
    let (base, off) = cornell_setup(r, &gs, size)?;
    let mut out = adaptive_runs(r, &gs, &base, thresholds, &reference, &off)?;
    // The spheres under a sky: where much of the image converges early.
    let gs = r.upload(&crate::scene::builtin::spheres())?;
    let base = quality_options(size);
    let reference = own_reference(r, &gs, &base, 4096)?;
    let all = vec![true; reference.len()];
    out.extend(adaptive_runs(r, &gs, &base, thresholds, &reference, &all)?);
    Ok(out)
}

/// Uniform and adaptive renders of one scene in both architectures, against
/// `reference`, `off` the pixels of the masked figures.
fn adaptive_runs(
    r: &mut Renderer,
    gs: &GpuScene,
    base: &RenderOptions,
    thresholds: &[f32],
    reference: &[[f32; 3]],
    off: &[bool],
) -> Result<Vec<AdaptiveTest>> {
    let mut out = Vec::new();
    for arch in [Arch::Megakernel, Arch::Wavefront] {
        for t in std::iter::once(None).chain(thresholds.iter().map(Some)) {
            let opts = RenderOptions {
                arch,
                spp: if t.is_some() {
                    ADAPTIVE_MAX_SPP
                } else {
                    ADAPTIVE_UNIFORM_SPP
                },
                adaptive: t.map(|&threshold| crate::render::AdaptiveOptions {
                    threshold,
                    min_spp: None,
                }),
                ..base.clone()
            };
            // The uniform render records the AOV moments too, as adaptive
            // sampling does: the same per-sample cost, and sigma per pixel.
            let with_aov = RenderOptions {
                aov: true,
                ..opts.clone()
            };
            let rep = r.render(gs, &with_aov, &mut |_| {})?;
            let best_fraction = match (t, &rep.aov) {
                (None, Some(a)) => {
                    let sigma: Vec<f64> = a
                        .moments
                        .iter()
                        .zip(off)
                        .filter(|(_, &o)| o)
                        .map(|(m, _)| ((m[1] - m[0] * m[0]) as f64).max(0.0).sqrt())
                        .collect();
                    let k = sigma.len().max(1) as f64;
                    let m1 = sigma.iter().sum::<f64>() / k;
                    let m2 = sigma.iter().map(|x| x * x).sum::<f64>() / k;
                    Some(m1 * m1 / m2.max(1e-30))
                }
                _ => None,
            };
            out.push(AdaptiveTest {
                best_fraction,
                scene: gs.name.clone(),
                arch: arch.name().into(),
                threshold: t.copied().unwrap_or(0.0),
                max_spp: opts.spp,
                mean_spp: rep.film.mean_spp(),
                rel_rmse: crate::quality::relative_rmse(&rep.film, reference, None),
                rel_rmse_off_emitters: crate::quality::relative_rmse(
                    &rep.film,
                    reference,
                    Some(off),
                ),
                gpu_ms: rep.gpu_ns_all() / 1e6,
            });
        }
    }
    Ok(out)
}

fn converge(r: &mut Renderer, target: f64) -> Result<Vec<Convergence>> {
    let (size, reference) = cornell_reference()?;
    let gs = r.upload(&crate::scene::builtin::cornell())?;
    let mut out = Vec::new();
    for &(name, arch, _) in &VARIANTS[..2] {
        let mut c = Convergence {
            variant: name.into(),
            target,
            ..Default::default()
        };
        let mut spp = 1;
        while spp <= 1 << 14 {
            let opts = RenderOptions {
                width: size,
                height: size,
                spp,
                seed: 7,
                arch,
                integrator: Integrator::Path,
                max_depth: 8,
                ..Default::default()
            };
            let rep = r.render(&gs, &opts, &mut |_| {})?;
            let e = crate::quality::relative_rmse(&rep.film, &reference, None);
            let ms = rep.gpu_ns_all() / 1e6;
            c.curve.push((spp, e, ms));
            if e <= target {
                c.spp = spp;
                c.gpu_ms = ms;
                break;
            }
            spp *= 2;
        }
        out.push(c);
    }
    Ok(out)
}

impl BenchReport {
    fn find(&self, scene: &str, variant: &str, depth: u32) -> Option<&Measurement> {
        self.results
            .iter()
            .find(|m| m.scene == scene && m.variant == variant && m.max_depth == depth)
    }

    /// The Markdown tables the README shows.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "Device: {} — driver {}; {}x{}, {} spp per frame, median of {} runs after a warm-up; GPU timestamps.\n",
            self.device, self.driver, self.size, self.size, self.spp, self.runs
        );
        let _ = writeln!(
            s,
            "| scene | triangles | BVH build ms | BVH nodes | BVH depth | SAH cost |"
        );
        let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|");
        for c in &self.scenes {
            let _ = writeln!(
                s,
                "| {} | {} | {:.0} | {} | {} | {:.1} |",
                c.scene, c.triangles, c.bvh_build_ms, c.bvh_nodes, c.bvh_depth, c.sah_cost
            );
        }
        if !self.traversal.is_empty() {
            let _ = writeln!(s, "\nTraversal alone (trace kernel GPU time; camera rays at pixel centres, diffuse = one cosine-distributed bounce from each camera hit; work per ray counted on the GPU; SIMD use = node fetches that did work over those the subgroups paid for):\n");
            let _ = writeln!(
                s,
                "| scene | rays | count | Mrays/s | nodes / ray | primitives / ray | SIMD use |"
            );
            let _ = writeln!(s, "|---|---|---:|---:|---:|---:|---:|");
            for t in &self.traversal {
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {:.2} | {:.2} | {:.2} | {:.0}% |",
                    t.scene,
                    t.rays,
                    t.count,
                    t.mrays,
                    t.nodes_per_ray,
                    t.prims_per_ray,
                    100.0 * t.simd_use
                );
            }
        }
        let _ = writeln!(s, "\nWhitted: frame time and throughput (Mrays/s over the frame's GPU time, rays counted on the GPU):\n");
        let _ = writeln!(s, "| scene | depth | megakernel ms | wavefront ms | naive-append ms | wf / mk | mk Mrays/s | wf Mrays/s | primary | shadow | reflect | refract |");
        let _ = writeln!(
            s,
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
        );
        for c in &self.scenes {
            let mut depths: Vec<u32> = self
                .results
                .iter()
                .filter(|m| m.scene == c.scene)
                .map(|m| m.max_depth)
                .collect();
            depths.dedup();
            for d in depths {
                let (Some(mk), Some(wf)) = (
                    self.find(&c.scene, "megakernel", d),
                    self.find(&c.scene, "wavefront", d),
                ) else {
                    continue;
                };
                let naive = self
                    .find(&c.scene, "wavefront-naive", d)
                    .map(|n| format!("{:.1}", n.frame_ms))
                    .unwrap_or_else(|| "-".into());
                let _ = writeln!(
                    s,
                    "| {} | {} | {:.1} | {:.1} | {} | {:.2} | {:.2} | {:.2} | {} | {} | {} | {} |",
                    c.scene,
                    d,
                    mk.frame_ms,
                    wf.frame_ms,
                    naive,
                    wf.frame_ms / mk.frame_ms,
                    mk.mrays_total,
                    wf.mrays_total,
                    wf.primary_rays,
                    wf.shadow_rays,
                    wf.reflect_rays,
                    wf.refract_rays
                );
            }
        }
        let _ = writeln!(s, "\nWavefront passes at the deepest depth (GPU ms, all depths summed) and isolated throughput:\n");
        let _ = writeln!(s, "| scene | depth | generate | indirect args | extend | shade | shadow | accumulate | primary Mrays/s (extend d0) | shadow Mrays/s (shadow pass) |");
        let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
        for c in &self.scenes {
            let Some(wf) = self
                .results
                .iter()
                .filter(|m| m.scene == c.scene && m.variant == "wavefront")
                .max_by_key(|m| m.max_depth)
            else {
                continue;
            };
            let p = |n: &str| wf.pass_ms.get(n).copied().unwrap_or(0.0);
            let _ = writeln!(
                s,
                "| {} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} |",
                c.scene,
                wf.max_depth,
                p("generate"),
                p("indirect args"),
                p("extend"),
                p("shade"),
                p("shadow"),
                p("accumulate"),
                wf.isolated_primary_mrays,
                wf.isolated_shadow_mrays
            );
        }
        let _ = writeln!(s, "\nQueue occupancy per depth (wavefront, deepest run: rays in / shadow / reflected out / refracted out):\n");
        for c in &self.scenes {
            if let Some(wf) = self
                .results
                .iter()
                .filter(|m| m.scene == c.scene && m.variant == "wavefront")
                .max_by_key(|m| m.max_depth)
            {
                let occ: Vec<String> = wf
                    .occupancy
                    .iter()
                    .enumerate()
                    .map(|(d, o)| {
                        format!(
                            "d{d}: {}/{}/{}/{}",
                            o.rays_in, o.shadow, o.reflect_out, o.refract_out
                        )
                    })
                    .collect();
                let _ = writeln!(s, "- {}: {}", c.scene, occ.join(", "));
            }
        }
        if !self.path_results.is_empty() {
            let _ = writeln!(s, "\nPath tracing (max depth {}, {} spp per frame; Msamples/s = pixel samples per second of GPU time; Mrays/s by ray type):\n", self.path_depth, self.spp);
            let _ = writeln!(s, "| scene | megakernel ms | wavefront ms | wf / mk | mk Msamples/s | wf Msamples/s | wf Mrays/s | primary | shadow | reflect | refract |");
            let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
            let px = (self.size as f64) * (self.size as f64) * self.spp as f64;
            for c in &self.scenes {
                let find = |v: &str| {
                    self.path_results
                        .iter()
                        .find(|m| m.scene == c.scene && m.variant == v)
                };
                let (Some(mk), Some(wf)) = (find("megakernel"), find("wavefront")) else {
                    continue;
                };
                let _ = writeln!(
                    s,
                    "| {} | {:.1} | {:.1} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} |",
                    c.scene,
                    mk.frame_ms,
                    wf.frame_ms,
                    wf.frame_ms / mk.frame_ms,
                    px / (mk.frame_ms * 1e3),
                    px / (wf.frame_ms * 1e3),
                    wf.mrays_total,
                    wf.mrays_primary,
                    wf.mrays_shadow,
                    wf.mrays_reflect,
                    wf.mrays_refract
                );
            }
        }
        if !self.accel_tests.is_empty() {
            let _ = writeln!(s, "\nAcceleration structures (`--accels`): the same rays through each (camera = pixel centres, diffuse = one cosine bounce from each camera hit, shadow = any hit towards the light from each camera hit); trace kernel GPU time, median of {} runs, the structures taking turns; nodes = nodes or cells visited per diffuse ray, prims = primitives tested per diffuse ray:\n", self.runs);
            let _ = writeln!(s, "| scene | structure | build ms | MiB | nodes / cells | refs / prim | camera Mrays/s | diffuse Mrays/s | shadow Mrays/s | nodes / ray | prims / ray | diffuse vs BVH |");
            let _ = writeln!(
                s,
                "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
            );
            for t in &self.accel_tests {
                let bvh = self
                    .accel_tests
                    .iter()
                    .find(|b| b.scene == t.scene && b.stats.kind == AccelKind::Bvh);
                let _ = writeln!(
                    s,
                    "| {} | {} | {:.0} | {:.1} | {} | {:.2} | {}",
                    t.scene,
                    t.stats.kind.name(),
                    t.stats.build_ms,
                    t.stats.bytes as f64 / 1048576.0,
                    t.stats.nodes,
                    t.stats.refs_per_prim(),
                    race_cells(
                        [t.camera_mrays, t.diffuse_mrays, t.shadow_mrays],
                        (t.diffuse_nodes_per_ray, t.diffuse_prims_per_ray),
                        bvh.map(|b| b.diffuse_mrays)
                    )
                );
            }
        }
        if !self.instancing_tests.is_empty() {
            let _ = writeln!(s, "\nInstancing (`--instancing`): forest patches through the two-level BVH and flattened (every instance's triangles copied into one BVH), the same rays, taking turns; median of {} runs; MiB = every scene buffer:\n", self.runs);
            let _ = writeln!(s, "| scene | layout | instances | triangles stored | triangles placed | build ms | MiB | camera Mrays/s | diffuse Mrays/s | shadow Mrays/s | nodes / ray | prims / ray | diffuse vs flattened |");
            let _ = writeln!(
                s,
                "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
            );
            for t in &self.instancing_tests {
                let flat = self
                    .instancing_tests
                    .iter()
                    .find(|f| f.scene == t.scene && f.layout == "flattened");
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} | {} | {:.0} | {:.1} | {}",
                    t.scene,
                    t.layout,
                    t.instances,
                    t.stored_triangles,
                    t.placed_triangles,
                    t.build_ms,
                    t.bytes as f64 / 1048576.0,
                    race_cells(
                        [t.camera_mrays, t.diffuse_mrays, t.shadow_mrays],
                        (t.diffuse_nodes_per_ray, t.diffuse_prims_per_ray),
                        flat.map(|f| f.diffuse_mrays)
                    )
                );
            }
        }
        if !self.convergence.is_empty() {
            let _ = writeln!(s, "\nTime to reach a relative RMSE of {} against the Mitsuba 3 reference (cornell, 128x128, max depth 8; GPU time of the render that first reaches it):\n", self.convergence[0].target);
            let _ = writeln!(s, "| architecture | spp | GPU s | relative RMSE by spp |");
            let _ = writeln!(s, "|---|---:|---:|---|");
            for c in &self.convergence {
                let curve: Vec<String> = c
                    .curve
                    .iter()
                    .map(|(spp, e, _)| format!("{spp}: {e:.3}"))
                    .collect();
                let _ = writeln!(
                    s,
                    "| {} | {} | {:.2} | {} |",
                    c.variant,
                    c.spp,
                    c.gpu_ms / 1e3,
                    curve.join(", ")
                );
            }
        }
        if !self.denoise_tests.is_empty() {
            let t0 = &self.denoise_tests[0];
            let _ = writeln!(s, "\nDenoiser, adaptive sampling and upscaling against references ({}x{}, path tracer, max depth 8, wavefront, seed 7; cornell, cornell-glass and textured_lambert: Mitsuba 3 references, textured: a 2048-spp vkwave render; relative RMSE and SSIM over all pixels and over the pixels that do not see the light; mean spp: path samples per output pixel; GPU time of the render, and of the filter alone):\n", t0.size, t0.size);
            let _ = writeln!(s, "| scene | spp | image | mean spp | rel. RMSE | rel. RMSE off the light | SSIM | SSIM off the light | GPU ms | filter ms |");
            let _ = writeln!(s, "|---|---:|---|---:|---:|---:|---:|---:|---:|---:|");
            for t in &self.denoise_tests {
                let method = if t.threshold > 0.0 {
                    format!("{} ({:.3})", t.method, t.threshold)
                } else {
                    t.method.clone()
                };
                let _ = writeln!(
                    s,
                    "| {} | {} | {method} | {:.1} | {:.4} | {:.4} | {:.4} | {:.4} | {:.0} | {:.1} |",
                    t.scene,
                    t.spp,
                    t.mean_spp,
                    t.rel_rmse,
                    t.rel_rmse_off_emitters,
                    t.ssim,
                    t.ssim_off_emitters,
                    t.gpu_ms,
                    t.denoise_ms
                );
            }
        }
        if !self.adaptive_tests.is_empty() {
            let _ = writeln!(s, "\nAdaptive sampling against uniform sampling (128x128, path tracer, max depth 8, seed 7; relative RMSE against cornell's Mitsuba 3 reference, and a 4096-spp vkwave render of spheres, which has no light in view; GPU time of the whole render, and against the same architecture's uniform render):\n");
            let _ = writeln!(s, "| scene | architecture | sampling | max spp | mean spp | rel. RMSE | rel. RMSE off the light | GPU ms | time vs uniform |");
            let _ = writeln!(s, "|---|---|---|---:|---:|---:|---:|---:|---:|");
            for t in &self.adaptive_tests {
                let uniform = self
                    .adaptive_tests
                    .iter()
                    .find(|u| u.scene == t.scene && u.arch == t.arch && u.threshold == 0.0)
                    .map_or(f64::NAN, |u| u.gpu_ms);
                let name = if t.threshold > 0.0 {
                    format!("adaptive {}", t.threshold)
                } else {
                    "uniform".to_string()
                };
                let _ = writeln!(
                    s,
                    "| {} | {} | {name} | {} | {:.1} | {:.4} | {:.4} | {:.0} | {:.2} |",
                    t.scene,
                    t.arch,
                    t.max_spp,
                    t.mean_spp,
                    t.rel_rmse,
                    t.rel_rmse_off_emitters,
                    t.gpu_ms,
                    t.gpu_ms / uniform
                );
            }
            for t in self
                .adaptive_tests
                .iter()
                .filter(|t| t.best_fraction.is_some())
            {
                let _ = writeln!(
                    s,
                    "\n{}, {}: the best any per-pixel allocation can need for uniform sampling's squared error off the light, mean(sigma)^2 / mean(sigma^2) from its per-pixel deviations: {:.2} of the samples.",
                    t.scene,
                    t.arch,
                    t.best_fraction.unwrap_or(f64::NAN)
                );
            }
        }
        if !self.radiosity_tests.is_empty() {
            let _ = writeln!(s, "\nRadiosity against the path tracer (the built-in Cornell box, 128x128; relative to the Mitsuba 3 reference off the light; display: {RADIOSITY_DISPLAY_SPP} spp, megakernel, with the ambient term; path tracer: wavefront, max depth 8, seed 7, 1, 2, 4, .. spp):\n");
            let _ = writeln!(s, "| patch size | epsilon | elements | shooting patches | shots | solve GPU ms | solve wall ms | form-factor Mrays/s | display GPU ms | mean vs reference | rel. RMSE off the light | path tracer to the same error | mean within 3% after |");
            let _ = writeln!(
                s,
                "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---|"
            );
            for t in &self.radiosity_tests {
                let path = if t.path_spp > 0 {
                    format!("{} spp, {:.0} GPU ms", t.path_spp, t.path_ms)
                } else {
                    format!("not within {PATH_MAX_SPP} spp")
                };
                let _ = writeln!(
                    s,
                    "| {:.3} | {} | {} | {} | {} | {:.0} | {:.0} | {:.2} | {:.1} | {:.3} | {:.4} | {path} | {} |",
                    t.patch_size,
                    t.epsilon,
                    t.elements,
                    t.shooters,
                    t.iterations,
                    t.solve_gpu_ms,
                    t.solve_wall_ms,
                    t.mrays,
                    t.display_ms,
                    t.mean_ratio,
                    t.rel_rmse_off_emitters,
                    if t.shots_to_mean > 0 {
                        format!("{} shots, {:.0} GPU ms", t.shots_to_mean, t.ms_to_mean)
                    } else {
                        "-".to_string()
                    }
                );
            }
        }
        if !self.sphere_tests.is_empty() {
            let _ = writeln!(s, "\nRay-sphere test, camera rays at pixel centres, closest hit only (trace kernel GPU time):\n");
            let _ = writeln!(s, "| scene | spheres + ellipsoids | algebraic Mrays/s | geometric Mrays/s | geometric / algebraic |");
            let _ = writeln!(s, "|---|---:|---:|---:|---:|");
            for t in &self.sphere_tests {
                let _ = writeln!(
                    s,
                    "| {} | {} | {:.2} | {:.2} | {:.2} |",
                    t.scene,
                    t.spheres_and_ellipsoids,
                    t.algebraic_mrays,
                    t.geometric_mrays,
                    t.geometric_mrays / t.algebraic_mrays
                );
            }
        }
        let p: Vec<String> = self
            .pipeline_ms
            .iter()
            .map(|(n, ms)| format!("{n} {ms:.0} ms"))
            .collect();
        let _ = writeln!(
            s,
            "\nPipeline creation (driver shader compile): {}.",
            p.join(", ")
        );
        s
    }

    pub fn json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Frame time by depth, one line per (scene, variant), as SVG.
    pub fn chart_svg(&self) -> String {
        let (w, h, ml, mr, mt, mb) = (760.0, 440.0, 70.0, 220.0, 40.0, 50.0);
        let depths: Vec<u32> = {
            let mut d: Vec<u32> = self.results.iter().map(|m| m.max_depth).collect();
            d.sort_unstable();
            d.dedup();
            d
        };
        let max_ms = self.results.iter().map(|m| m.frame_ms).fold(1e-3, f64::max);
        let log_max = max_ms.log10().ceil();
        let log_min = self
            .results
            .iter()
            .map(|m| m.frame_ms)
            .fold(max_ms, f64::min)
            .max(1e-3)
            .log10()
            .floor();
        let span = (log_max - log_min).max(1.0);
        let px = |i: usize| {
            ml + (w - ml - mr)
                * if depths.len() > 1 {
                    i as f64 / (depths.len() - 1) as f64
                } else {
                    0.5
                }
        };
        let py = |ms: f64| mt + (h - mt - mb) * (1.0 - (ms.max(1e-3).log10() - log_min) / span);
        let mut s = format!("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n");
        let _ = writeln!(
            s,
            "<text x=\"{ml}\" y=\"22\" font-size=\"15\">Frame time by max depth — {}</text>",
            self.device
        );
        let _ = writeln!(
            s,
            "<line x1=\"{ml}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"black\"/>",
            h - mb,
            w - mr,
            h - mb
        );
        let _ = writeln!(
            s,
            "<line x1=\"{ml}\" y1=\"{mt}\" x2=\"{ml}\" y2=\"{}\" stroke=\"black\"/>",
            h - mb
        );
        for (i, d) in depths.iter().enumerate() {
            let _ = writeln!(
                s,
                "<text x=\"{:.1}\" y=\"{}\" text-anchor=\"middle\">{d}</text>",
                px(i),
                h - mb + 18.0
            );
        }
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{}\" text-anchor=\"middle\">max depth</text>",
            (ml + w - mr) / 2.0,
            h - 8.0
        );
        let mut e = log_min;
        while e <= log_max + 1e-9 {
            let ms = 10f64.powf(e);
            let _ = writeln!(s, "<line x1=\"{ml}\" y1=\"{y:.1}\" x2=\"{}\" y2=\"{y:.1}\" stroke=\"#ddd\"/><text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">{ms} ms</text>", w - mr, ml - 6.0, py(ms) + 4.0, y = py(ms));
            e += 1.0;
        }
        let colours = [
            "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b",
        ];
        let mut legend = 0;
        for (ci, c) in self.scenes.iter().enumerate() {
            for (vname, dash) in [
                ("megakernel", ""),
                ("wavefront", "6,3"),
                ("wavefront-naive", "2,3"),
            ] {
                let pts: Vec<String> = depths
                    .iter()
                    .enumerate()
                    .filter_map(|(i, &d)| {
                        self.find(&c.scene, vname, d)
                            .map(|m| format!("{:.1},{:.1}", px(i), py(m.frame_ms)))
                    })
                    .collect();
                if pts.is_empty() {
                    continue;
                }
                let col = colours[ci % colours.len()];
                let _ = writeln!(s, "<polyline fill=\"none\" stroke=\"{col}\" stroke-width=\"2\" stroke-dasharray=\"{dash}\" points=\"{}\"/>", pts.join(" "));
                let ly = mt + 16.0 * legend as f64;
                let _ = writeln!(s, "<line x1=\"{}\" y1=\"{ly}\" x2=\"{}\" y2=\"{ly}\" stroke=\"{col}\" stroke-width=\"2\" stroke-dasharray=\"{dash}\"/><text x=\"{}\" y=\"{}\">{} {vname}</text>", w - mr + 10.0, w - mr + 40.0, w - mr + 46.0, ly + 4.0, c.scene);
                legend += 1;
            }
        }
        s.push_str("</svg>\n");
        s
    }

    /// Diffuse-ray Mrays/s per scene and structure as grouped bars (log
    /// scale), the `--accels` chart.
    pub fn accel_chart_svg(&self) -> String {
        let mut scenes: Vec<&str> = Vec::new();
        for t in &self.accel_tests {
            if !scenes.contains(&t.scene.as_str()) {
                scenes.push(&t.scene);
            }
        }
        let kinds = AccelKind::ALL;
        let (w, h, ml, mt, mb) = (760.0, 400.0, 70.0, 50.0, 50.0);
        let max = self
            .accel_tests
            .iter()
            .map(|t| t.diffuse_mrays.max(t.camera_mrays))
            .fold(1e-3, f64::max);
        let min = self
            .accel_tests
            .iter()
            .map(|t| t.diffuse_mrays)
            .fold(max, f64::min)
            .max(1e-3);
        let (lo, hi) = (min.log10().floor(), max.log10().ceil());
        let span = (hi - lo).max(1.0);
        let py = |v: f64| mt + (h - mt - mb) * (1.0 - (v.max(1e-3).log10() - lo) / span);
        let group = (w - ml - 20.0) / scenes.len().max(1) as f64;
        let bar = group / (kinds.len() as f64 + 1.0);
        let colours = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd"];
        let mut s = format!("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n");
        let _ = writeln!(s, "<text x=\"{ml}\" y=\"20\" font-size=\"15\">Diffuse-bounce rays, Mrays/s by structure — {}</text>", self.device);
        let mut e = lo;
        while e <= hi + 1e-9 {
            let v = 10f64.powf(e);
            let _ = writeln!(s, "<line x1=\"{ml}\" y1=\"{y:.1}\" x2=\"{}\" y2=\"{y:.1}\" stroke=\"#ddd\"/><text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">{v}</text>", w - 20.0, ml - 6.0, py(v) + 4.0, y = py(v));
            e += 1.0;
        }
        for (gi, scene) in scenes.iter().enumerate() {
            let x0 = ml + group * gi as f64 + bar * 0.5;
            for (ki, k) in kinds.iter().enumerate() {
                let Some(t) = self
                    .accel_tests
                    .iter()
                    .find(|t| t.scene == *scene && t.stats.kind == *k)
                else {
                    continue;
                };
                let y = py(t.diffuse_mrays);
                let _ = writeln!(
                    s,
                    "<rect x=\"{:.1}\" y=\"{y:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"{}\"/>",
                    x0 + bar * ki as f64,
                    bar * 0.9,
                    h - mb - y,
                    colours[ki]
                );
            }
            let _ = writeln!(
                s,
                "<text x=\"{:.1}\" y=\"{}\" text-anchor=\"middle\">{scene}</text>",
                x0 + bar * kinds.len() as f64 * 0.5,
                h - mb + 18.0
            );
        }
        for (ki, k) in kinds.iter().enumerate() {
            let x = ml + 10.0 + 90.0 * ki as f64;
            let _ = writeln!(s, "<rect x=\"{x}\" y=\"30\" width=\"12\" height=\"12\" fill=\"{}\"/><text x=\"{}\" y=\"40\">{}</text>", colours[ki], x + 16.0, k.name());
        }
        s.push_str("</svg>\n");
        s
    }

    /// Writes bench.json, bench.md and bench.svg into `dir`.
    pub fn write(&self, dir: &Path) -> Result<()> {
        std::fs::create_dir_all(dir).map_err(|e| Error::Io {
            path: dir.to_path_buf(),
            source: e,
        })?;
        for (name, text) in [
            ("bench.json", self.json()),
            ("bench.md", self.markdown()),
            ("bench.svg", self.chart_svg()),
        ] {
            let p = dir.join(name);
            std::fs::write(&p, text).map_err(|e| Error::Io {
                path: p.clone(),
                source: e,
            })?;
        }
        if !self.accel_tests.is_empty() {
            let p = dir.join("bench-accel.svg");
            std::fs::write(&p, self.accel_chart_svg()).map_err(|e| Error::Io {
                path: p.clone(),
                source: e,
            })?;
        }
        // Raw GpuRay records (origin, tmin, dir, tmax: 8 little-endian f32).
        for (scene, set, rays) in &self.ray_sets {
            let p = dir.join(format!("rays-{scene}-{set}.bin"));
            std::fs::write(&p, bytemuck::cast_slice(rays)).map_err(|e| Error::Io {
                path: p.clone(),
                source: e,
            })?;
        }
        Ok(())
    }
}
