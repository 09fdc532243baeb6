//! What the bench measures: one struct per table row, and the report.

use super::*;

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

/// One render of the caustic-photon comparison (`--caustics`): the
/// glass-and-mirror Cornell box (128 x 128, max depth 8, wavefront) by the
/// path tracer alone or with photons, against the Mitsuba 3 reference.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct CausticsTest {
    pub spp: u32,
    /// Photons a pass (0: the path tracer alone).
    pub photons: u32,
    pub rel_rmse: f64,
    pub rel_rmse_tonemapped: f64,
    /// Mean over the reference's mean (all pixels and channels).
    pub mean_ratio: f64,
    /// Median GPU ms of the render, and of its photon passes alone.
    pub gpu_ms: f64,
    pub photon_ms: f64,
    /// The path tracer's relative RMSE at this GPU time (its rows fitted
    /// as RMSE = a / sqrt(time)); 0 on the path tracer's own rows.
    pub path_rmse_same_time: f64,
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
    /// Relative RMSE after Reinhard's x / (1 + x), every pixel.
    pub rel_rmse_tonemapped: f64,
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
pub(super) const PATH_MAX_SPP: u32 = 4096;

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
    /// Relative RMSE after Reinhard's x / (1 + x) per channel, every pixel
    /// (quality::relative_rmse_tonemapped: a hot pixel cannot decide it).
    pub rel_rmse_tonemapped: f64,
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
    /// `--caustics`: the path tracer with and without caustic photons.
    pub caustics_tests: Vec<CausticsTest>,
    /// The ray sets of `traversal`, for peers to trace the very same rays
    /// (written by [`BenchReport::write`] as `rays-<scene>-<set>.bin`).
    #[serde(skip)]
    pub ray_sets: Vec<(String, String, Vec<GpuRay>)>,
}
