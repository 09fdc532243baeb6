//! `vkwave bench`: its options and the command.

use super::*;

#[derive(clap::Args)]
/// Every option of `vkwave bench`.
pub(super) struct BenchArgs {
    /// Folder for bench.json, bench.md, bench.svg and the traversal ray
    /// sets (rays-<scene>-<set>.bin, for tests/reference/bench_peers.py).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Every built-in scene, Whitted depths 1,2,4,8, naive appends and
    /// the ray-sphere methods, at 1024 x 1024, median of 5.
    #[arg(long)]
    full: bool,
    /// Only the traversal table: the trace kernel on camera and diffuse
    /// rays (what tests/reference/bench_peers.py compares with Embree).
    #[arg(long)]
    traversal_only: bool,
    /// Scenes to run (comma separated).
    #[arg(long, value_delimiter = ',')]
    scenes: Option<Vec<String>>,
    #[arg(long)]
    size: Option<u32>,
    #[arg(long)]
    runs: Option<usize>,
    #[arg(long)]
    spp: Option<u32>,
    /// Whitted max depths to sweep (comma separated).
    #[arg(long, value_delimiter = ',')]
    depths: Option<Vec<u32>>,
    /// Skip the wavefront variant with one global atomic per queued item.
    #[arg(long)]
    no_naive: bool,
    /// Integrators to benchmark (comma separated): whitted sweeps
    /// --depths, path runs --path-depth; radiosity solves the Cornell
    /// box and compares it with the path tracer (not in the default
    /// run).
    #[arg(long, value_enum, value_delimiter = ',')]
    integrators: Option<Vec<Integrator>>,
    #[arg(long)]
    path_depth: Option<u32>,
    /// Acceleration structures to compare on every scene (comma
    /// separated: bvh,grid,octree,kdtree): build time, memory and trace
    /// throughput of each on the same rays (bench.md, bench-accel.svg).
    #[arg(long, value_enum, value_delimiter = ',')]
    accels: Option<Vec<AccelKind>>,
    /// The two-level BVH against flattened copies: forest patches of
    /// these sides (side x side instances, comma separated), each both
    /// ways on the same rays, then the full forest (12,100 instances)
    /// two-level only (docs/acceleration.md: Instancing uses 4,12).
    #[arg(long, value_delimiter = ',', value_name = "SIDES")]
    instancing: Option<Vec<usize>>,
    /// Relative RMSE against the Mitsuba reference that the Cornell
    /// convergence run must reach (0 skips it).
    #[arg(long)]
    rmse: Option<f64>,
    /// The denoiser's quality table: raw and denoised Cornell boxes
    /// against the Mitsuba reference at these sample counts (comma
    /// separated; docs/denoising.md uses 4,16,64,256).
    #[arg(long, value_delimiter = ',')]
    denoise: Option<Vec<u32>>,
    /// The path tracer with and without caustic photons on the glass
    /// Cornell box against its Mitsuba reference, at these sample counts
    /// (comma separated; docs/caustics.md uses 16,64,256).
    #[arg(long, value_delimiter = ',', value_name = "SPP")]
    caustics: Option<Vec<u32>>,
    /// With --caustics: photons a pass (default: the render's default
    /// for 128 x 128).
    #[arg(long, requires = "caustics")]
    caustic_photons: Option<u32>,
    /// With --denoise: the same scenes also at these sizes (square,
    /// comma separated), raw, a-trous and neural, against renders of
    /// vkwave's own at --denoise-reference-spp (the Mitsuba references
    /// are 128 x 128).
    #[arg(long, value_delimiter = ',', requires = "denoise")]
    denoise_sizes: Option<Vec<u32>>,
    /// With --denoise-sizes: samples per pixel of those references.
    #[arg(long, default_value_t = 1024, requires = "denoise_sizes")]
    denoise_reference_spp: u32,
    /// Start from an empty driver shader cache (as a fresh machine) and
    /// compile one pipeline at a time: the pipeline table then shows
    /// each kernel variant's cold compile time.
    #[arg(long)]
    cold: bool,
    /// Adaptive sampling against uniform sampling: the Cornell box at
    /// 256 uniform spp, then adaptive at these relative-error thresholds
    /// with up to 1024 spp (comma separated; docs/denoising.md: Adaptive sampling).
    #[arg(long, value_delimiter = ',', value_name = "REL_ERROR")]
    adaptive: Option<Vec<f32>>,
    #[command(flatten)]
    dev: DeviceArgs,
}

/// `vkwave bench`.
impl From<&BenchArgs> for vkwave::bench::BenchOptions {
    /// The quick or the full run, with what the options override.
    fn from(a: &BenchArgs) -> Self {
        let base = if a.full {
            vkwave::bench::BenchOptions::full()
        } else {
            vkwave::bench::BenchOptions::default()
        };
        vkwave::bench::BenchOptions {
            scenes: a.scenes.clone().unwrap_or(base.scenes),
            size: a.size.unwrap_or(base.size),
            runs: a.runs.unwrap_or(base.runs),
            spp: a.spp.unwrap_or(base.spp),
            depths: a.depths.clone().unwrap_or(base.depths),
            naive: base.naive && !a.no_naive,
            integrators: a.integrators.clone().unwrap_or(base.integrators),
            path_depth: a.path_depth.unwrap_or(base.path_depth),
            rmse_target: a.rmse.unwrap_or(base.rmse_target),
            sphere_methods: base.sphere_methods && !a.traversal_only,
            traversal_only: a.traversal_only,
            accels: a.accels.clone().unwrap_or_default(),
            denoise_spp: a.denoise.clone().unwrap_or_default(),
            denoise_sizes: a.denoise_sizes.clone().unwrap_or_default(),
            denoise_reference_spp: a.denoise_reference_spp,
            adaptive_thresholds: a.adaptive.clone().unwrap_or_default(),
            instancing_sides: a.instancing.clone().unwrap_or_default(),
            caustics_spp: a.caustics.clone().unwrap_or_default(),
            caustic_photons: a
                .caustic_photons
                .unwrap_or(vkwave::render::Caustics::default_photons(128 * 128)),
        }
    }
}

/// `vkwave bench`: runs the benchmarks, prints the tables, writes the files.
pub(super) fn run(args: BenchArgs) -> anyhow::Result<()> {
    let opts = vkwave::bench::BenchOptions::from(&args);
    maybe_cold(args.cold, || {
        let dev = &args.dev;
        let mut r = vkwave::render::open(dev.device.as_deref(), instance_options(dev))?;
        let report = vkwave::bench::run(&mut r, &opts, &mut |m| eprintln!("{m}"))?;
        println!("{}", report.markdown());
        if let Some(dir) = &args.output {
            report.write(dir)?;
            eprintln!("wrote {}/bench.json, bench.md and bench.svg", dir.display());
        }
        check_validation(&r)
    })
}
