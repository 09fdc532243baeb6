//! `vkwave render`'s options, grouped by concern (each group its own
//! heading in `--help`).

use super::super::{parse_grey_or_rgb, parse_rgb, DeviceArgs};
use super::radiosity::RadiosityArgs;
use std::path::PathBuf;
use vkwave::accel::AccelKind;
use vkwave::film::Tonemap;
use vkwave::render::{Arch, DenoiseMethod, DenoiseOptions, Integrator};

#[derive(clap::Args)]
/// Every option of `vkwave render`.
pub(in crate::cli) struct RenderArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    #[command(flatten)]
    pub output: OutputArgs,
    #[command(flatten)]
    pub sampling: SamplingArgs,
    #[command(flatten)]
    pub integrator: IntegratorArgs,
    #[command(flatten)]
    pub denoise: DenoiseArgs,
    #[command(flatten)]
    pub farm: FarmArgs,
    #[command(flatten)]
    pub(super) radiosity: RadiosityArgs,
    #[command(flatten)]
    pub dev: DeviceArgs,
}

/// What to render: the scene, its camera, variant and animation frames.
#[derive(clap::Args)]
pub(in crate::cli) struct SceneArgs {
    /// Built-in scene name (see `vkwave scenes`) or a .gltf / .glb / .toml path.
    pub scene: String,
    /// Which of a glTF file's cameras to render through: its index in the
    /// file's cameras, or its name (default: the first a node uses).
    #[arg(long)]
    pub camera: Option<String>,
    /// Which KHR_materials_variants variant of a glTF file to render: its
    /// name or index (default: the file's default materials).
    #[arg(long)]
    pub variant: Option<String>,
    /// Refuse a scene with no geometry (a valid glTF may have none; it
    /// renders the background with a warning otherwise).
    #[arg(long)]
    pub strict: bool,
    /// Which of a glTF file's animations --frame and --frames play: its
    /// index or name (default: the first).
    #[arg(long, value_name = "N|NAME")]
    pub animation: Option<String>,
    /// Render the animation at time N / --fps.
    #[arg(long, value_name = "N", conflicts_with = "frames")]
    pub frame: Option<u32>,
    /// Render frames A to B (both included) in one process, reusing the
    /// device and the pipelines; -o must hold a #### pattern (the frame
    /// number, zero-padded to the #s).
    #[arg(long, value_name = "A..B", value_parser = super::parse_frames)]
    pub frames: Option<(u32, u32)>,
    /// Frames per second of --frame and --frames.
    #[arg(long, default_value_t = 24.0)]
    pub fps: f32,
}

/// The files written and how the PNG is displayed.
#[derive(clap::Args)]
#[command(next_help_heading = "Output")]
pub(in crate::cli) struct OutputArgs {
    /// Output file; `.png` or `.exr`. Default: <scene>.png
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// PNG tonemapper (EXR output stays linear).
    #[arg(long, value_enum, default_value_t = Tonemap::Clamp)]
    pub tonemap: Tonemap,
    /// PNG exposure in stops: radiance is scaled by 2^EXPOSURE.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub exposure: f32,
    /// Write the image so far every N samples (to the output file).
    #[arg(long, value_name = "N")]
    pub checkpoint: Option<u32>,
    /// Also write first-hit AOVs as linear EXR next to the output:
    /// <stem>.albedo.exr, <stem>.normal.exr, <stem>.depth.exr (through
    /// perfect mirrors and smooth glass: what they show).
    #[arg(long)]
    pub aov: bool,
    /// Also write the traversal-cost heatmap of the camera rays at the
    /// pixel centres: <stem>.cost.exr (nodes fetched, primitives tested,
    /// their sum) and <stem>.cost.png (false colour).
    #[arg(long)]
    pub cost: bool,
}

/// Image size and the samples its pixels take.
#[derive(clap::Args)]
#[command(next_help_heading = "Sampling")]
pub(in crate::cli) struct SamplingArgs {
    /// Image width in pixels.
    #[arg(long, default_value_t = 512)]
    pub width: u32,
    /// Default: from the width and the camera's aspect ratio.
    #[arg(long)]
    pub height: Option<u32>,
    /// Samples per pixel (default 16; with --time, the most a pixel gets,
    /// default unlimited).
    #[arg(long)]
    pub spp: Option<u32>,
    /// Render progressively for this many seconds, then write the image.
    #[arg(long)]
    pub time: Option<f64>,
    /// Seed of the random sequence; the same seed gives the same image on
    /// both architectures.
    #[arg(long, default_value_t = 0)]
    pub seed: u32,
    /// Clamp each sample's radiance to at most L in its largest channel
    /// (hue kept): removes fireflies, but loses energy (biased). Off by
    /// default.
    #[arg(long, value_name = "L")]
    pub clamp: Option<f32>,
    /// Adaptive sampling: a pixel stops taking samples (--spp is then the
    /// most it gets) once the standard error of its mean luminance,
    /// relative to the mean, is under REL_ERROR for it and its
    /// neighbours (0.05: 5 %). Writes the spp map as <stem>.spp.exr.
    #[arg(long, value_name = "REL_ERROR", allow_negative_numbers = true)]
    pub adaptive: Option<f32>,
    /// With --adaptive: samples every pixel takes before the first check
    /// (default: the square root of --spp, at least 2 and at most 32).
    #[arg(long, value_name = "N", requires = "adaptive")]
    pub adaptive_min_spp: Option<u32>,
    /// Guided upscaling: trace the paths at 1/F of the width and height
    /// (F = 2 or 4), camera rays at full resolution for the albedo,
    /// normal and depth guides, and rebuild the full image by
    /// joint-bilateral upsampling of the illumination (docs/denoising.md: Guided
    /// upscaling). With --denoise, the small image is denoised first.
    #[arg(long, value_name = "F")]
    pub upscale: Option<u32>,
}

/// How rays are traced: integrator, architecture, acceleration structure,
/// what lights the scene.
#[derive(clap::Args, Clone)]
#[command(next_help_heading = "Integrator")]
pub(in crate::cli) struct IntegratorArgs {
    /// Integrator. Default: path for glTF files, whitted otherwise.
    #[arg(long, value_enum)]
    pub integrator: Option<Integrator>,
    /// Render architecture. Default: the faster one on the device (see docs/architecture.md).
    #[arg(long, value_enum)]
    pub arch: Option<Arch>,
    /// Acceleration structure the rays traverse (the same image from
    /// each; see docs/acceleration.md).
    #[arg(long, value_enum, default_value_t = AccelKind::Bvh)]
    pub accel: AccelKind,
    /// Store every instance's triangles separately (one single-level
    /// structure) instead of each mesh once under a two-level BVH: for
    /// comparison; refused when the copies would not fit.
    #[arg(long)]
    pub flatten: bool,
    /// Background radiance of rays that miss, linear R,G,B (overrides the
    /// scene's; default black for glTF). The path tracer samples it as a
    /// light.
    #[arg(long, value_parser = parse_rgb)]
    pub background: Option<glam::Vec3>,
    /// Fill the scene with a homogeneous medium (fog, haze, smoke): its
    /// extinction per scene unit, one number or R,G,B (1 / SIGMA_T is the
    /// mean free path; overrides a scene file's [fog]). The path tracer
    /// scatters in it (docs/media.md); the default integrator with it.
    #[arg(long, value_name = "SIGMA_T", value_parser = parse_grey_or_rgb, allow_negative_numbers = true)]
    pub fog: Option<glam::Vec3>,
    /// With --fog: its single-scattering albedo, one number or R,G,B in
    /// [0, 1] (1: it scatters all it extinguishes, 0: it only absorbs).
    #[arg(long, value_name = "ALBEDO", value_parser = parse_grey_or_rgb, requires = "fog", default_value = "1", allow_negative_numbers = true)]
    pub fog_albedo: glam::Vec3,
    /// With --fog: the Henyey-Greenstein asymmetry g in (-1, 1) (0:
    /// isotropic; > 0: forward scattering, as haze).
    #[arg(
        long,
        value_name = "G",
        requires = "fog",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    pub fog_g: f32,
    /// With --fog: the box it fills, MIN_X,MIN_Y,MIN_Z,MAX_X,MAX_Y,MAX_Z
    /// (default: all of space, where directional lights and the
    /// environment are dark).
    #[arg(long, value_name = "BOX", requires = "fog", value_parser = parse_box, allow_negative_numbers = true)]
    pub fog_bounds: Option<(glam::Vec3, glam::Vec3)>,
    /// With --fog: a density grid (a Mitsuba .vol file, docs/media.md) that
    /// scales SIGMA_T point by point over the fog's box (--fog-bounds, else
    /// the file's own box): smoke, a cloud, a plume.
    #[arg(long, value_name = "FILE.vol", requires = "fog", value_parser = parse_grid)]
    pub fog_grid: Option<std::sync::Arc<vkwave::scene::grid::DensityGrid>>,
    /// Caustic photons for the path tracer: every sample pass traces
    /// PHOTONS photons from the lights through smooth mirrors and glass and
    /// gathers those that land near the path's vertices, in place of the
    /// light paths the path tracer finds by chance (docs/caustics.md).
    /// Without a number: one for every two pixels, at least 4096.
    #[arg(long, value_name = "PHOTONS", num_args = 0..=1)]
    pub caustics: Option<Option<u32>>,
    /// With --caustics: the first pass's gather radius in scene units
    /// (default: 2% of the radius of the scene's bounding sphere at 8192
    /// photons a pass, as 1 / sqrt(photons) otherwise); it shrinks as
    /// n^(-1/6) over the passes.
    #[arg(long, value_name = "R", requires = "caustics")]
    pub caustic_radius: Option<f32>,
    /// Equirectangular environment map (.hdr or .exr, linear radiance,
    /// +y up, centre column looking down -z); the path tracer
    /// importance-samples it.
    #[arg(long)]
    pub env: Option<PathBuf>,
    /// Ray tree depth: 1 is direct light only; Whitted: each glass hit
    /// branches into a reflected and a refracted ray; path: the longest
    /// path before the last light sample.
    #[arg(long, default_value_t = vkwave::render::DEFAULT_MAX_DEPTH)]
    pub max_depth: u32,
    /// Wavefront memory budget for queues and per-pixel buffers, MiB.
    #[arg(long, default_value_t = vkwave::render::DEFAULT_WAVE_MIB)]
    pub wave_size: u64,
}

/// The denoiser.
#[derive(clap::Args)]
#[command(next_help_heading = "Denoising")]
pub(in crate::cli) struct DenoiseArgs {
    /// Denoise the image on the device before writing it: `atrous`, an
    /// edge-avoiding a-trous filter guided by the AOVs and a per-pixel
    /// variance, or `neural`, a U-Net trained on vkwave's renders (see
    /// docs/denoising.md). Checkpoints stay raw.
    #[arg(long, value_name = "METHOD", num_args = 0..=1, default_missing_value = "atrous")]
    pub denoise: Option<DenoiseMethod>,
    /// With --denoise, also write the raw image as <stem>.noisy.exr.
    #[arg(long, requires = "denoise")]
    pub keep_noisy: bool,
    /// With --denoise: a-trous levels (taps 1, 2, 4, .. pixels apart).
    #[arg(long, default_value_t = DenoiseOptions::default().iterations, requires = "denoise")]
    pub denoise_iterations: u32,
}

/// Rendering one tile of many (render farms, docs/render-farms.md).
#[derive(clap::Args)]
#[command(next_help_heading = "Render farm")]
pub(in crate::cli) struct FarmArgs {
    /// Render only tile I of N (row bands, I from 0): writes an EXR of the
    /// tile's rows, placed in the whole image, with what `vkwave merge`
    /// checks. Its pixels are bit-identical to a whole render's.
    #[arg(long, value_name = "I/N", conflicts_with = "tiles")]
    pub tile: Option<String>,
    /// With --tile-index-env: the number of tiles.
    #[arg(long, value_name = "N", requires = "tile_index_env")]
    pub tiles: Option<u32>,
    /// With --tiles N: read the tile index from this environment
    /// variable (JOB_COMPLETION_INDEX, SLURM_ARRAY_TASK_ID).
    #[arg(long, value_name = "VAR", requires = "tiles")]
    pub tile_index_env: Option<String>,
}

/// A density grid file, read and checked.
fn parse_grid(s: &str) -> Result<std::sync::Arc<vkwave::scene::grid::DensityGrid>, String> {
    vkwave::scene::grid::DensityGrid::read_vol(std::path::Path::new(s)).map(std::sync::Arc::new)
}

/// Six comma-separated numbers: a box's min and max corners.
fn parse_box(s: &str) -> Result<(glam::Vec3, glam::Vec3), String> {
    let v: Vec<f32> = s
        .split(',')
        .map(|p| {
            p.trim()
                .parse::<f32>()
                .map_err(|_| format!("'{p}' in '{s}' is not a number"))
        })
        .collect::<Result<_, _>>()?;
    if v.len() != 6 {
        return Err(format!(
            "'{s}' is not MIN_X,MIN_Y,MIN_Z,MAX_X,MAX_Y,MAX_Z (six numbers)"
        ));
    }
    Ok((
        glam::Vec3::new(v[0], v[1], v[2]),
        glam::Vec3::new(v[3], v[4], v[5]),
    ))
}

impl IntegratorArgs {
    /// The integrator for `scene`: --integrator, else the path tracer for
    /// glTF files, for fog (--fog, or a TOML scene's [fog] table: the fog
    /// scatters in the path tracer only) and for --caustics, else Whitted.
    pub fn integrator_for(&self, scene: &str) -> Integrator {
        let gltf = scene.ends_with(".gltf") || scene.ends_with(".glb");
        let fog = self.fog.is_some()
            || (scene.ends_with(".toml")
                && std::fs::read_to_string(scene)
                    .ok()
                    .and_then(|t| t.parse::<toml::Table>().ok())
                    .is_some_and(|t| t.contains_key("fog")));
        self.integrator
            .unwrap_or(if gltf || fog || self.caustics.is_some() {
                Integrator::Path
            } else {
                Integrator::Whitted
            })
    }

    /// The caustic photons --caustics asks for, for an image of `pixels`
    /// (checked by the renderer).
    pub fn caustics(&self, pixels: u64) -> Option<vkwave::render::Caustics> {
        self.caustics.map(|n| vkwave::render::Caustics {
            photons: n.unwrap_or_else(|| vkwave::render::Caustics::default_photons(pixels)),
            radius: self.caustic_radius,
        })
    }

    /// The fog --fog asks for (checked by the renderer).
    pub fn fog(&self) -> Option<vkwave::scene::Fog> {
        self.fog.map(|sigma_t| vkwave::scene::Fog {
            sigma_t,
            albedo: self.fog_albedo,
            g: self.fog_g,
            bounds: self
                .fog_bounds
                .or_else(|| self.fog_grid.as_ref().and_then(|g| g.file_bounds)),
            density: self.fog_grid.clone(),
        })
    }
}
