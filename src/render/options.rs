//! What a render is asked for: architecture, integrator, RenderOptions, and
//! their checks against the device.

use super::*;

/// How a frame's work is split into dispatches. Both run the same integrator
/// from `shaders/common` and make the same image for the same seed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Arch {
    /// One dispatch per sample pass: each invocation walks its pixel's ray
    /// tree with a small stack, tracing each hit's shadow rays after it.
    Megakernel,
    /// Passes per depth (generate, extend, shade, shadow) over GPU queues of
    /// shadow, reflected and refracted rays, with indirect dispatches.
    Wavefront,
}

impl Arch {
    /// The default for an integrator on a device, from the benchmark
    /// (docs/benchmark.md): the megakernel for every integrator. Whitted's
    /// shallow, coherent ray trees gain little from the wavefront's
    /// compaction, whose queue traffic on a CPU device costs about what the
    /// traversal does; and since the megakernel's lanes take new pixels as
    /// their paths end (persistent lanes), the path tracer's lanes stay busy
    /// without the queues too: on lavapipe 25.0.7 at 256 and 512 pixels,
    /// 8 spp, wavefront / megakernel GPU time 0.96-1.20 on cornell,
    /// 1.01-1.04 with glass, 1.5-1.75 on spheres, 1.4-2.3 on the textured
    /// and shape scenes (12 scenes, none slower than 0.96); SwiftShader's
    /// megakernel was faster too. No GPU has been measured yet, so every
    /// device gets the measured winner.
    pub fn default_for(info: &crate::vk::DeviceInfo, integrator: Integrator) -> Arch {
        let _ = (info, integrator);
        Arch::Megakernel
    }

    pub fn name(self) -> &'static str {
        match self {
            Arch::Megakernel => "megakernel",
            Arch::Wavefront => "wavefront",
        }
    }
}

/// The light transport algorithm (`--integrator`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Integrator {
    /// Classic Whitted ray tracing: direct light with shadow rays, ideal
    /// mirror reflection and dielectric refraction.
    Whitted,
    /// Unidirectional path tracing: next-event estimation with multiple
    /// importance sampling, GGX materials, Russian roulette.
    Path,
    /// Progressive-refinement radiosity: diffuse inter-reflection solved
    /// per surface element on the device (Renderer::solve_radiosity), shown
    /// by camera rays with Gouraud interpolation.
    Radiosity,
}

impl Integrator {
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Whitted => "whitted",
            Integrator::Path => "path",
            Integrator::Radiosity => "radiosity",
        }
    }
}

/// Caustic photons (shaders/common/photons.glsl): every sample pass traces
/// `photons` photons from the lights through delta scatterings, and the path
/// tracer gathers the ones that land near its vertices (radius r_1 at the
/// first pass, shrinking as r_n^2 = r_1^2 n^(-1/3)) instead of sampling
/// those light paths itself.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Caustics {
    /// Photons traced per sample pass.
    pub photons: u32,
    /// The first pass's gather radius in scene units (None:
    /// Caustics::default_radius).
    pub radius: Option<f32>,
}

impl Caustics {
    /// The default first-pass radius at DEFAULT_RADIUS_PHOTONS photons a
    /// pass, as a fraction of the radius of the scene's bounding sphere.
    pub const DEFAULT_RADIUS_FRACTION: f32 = 0.02;
    pub const DEFAULT_RADIUS_PHOTONS: u32 = 8192;

    /// The first pass's radius without --caustic-radius, for a scene whose
    /// bounding sphere has radius `scene_radius`: DEFAULT_RADIUS_FRACTION of
    /// it at DEFAULT_RADIUS_PHOTONS photons, and as 1 / sqrt(photons)
    /// otherwise, so that a gather finds about as many photons whatever the
    /// count (with the default count, one per two pixels, a radius of the
    /// same size in pixels at every resolution, and the same time per
    /// gather).
    pub fn default_radius(&self, scene_radius: f32) -> f32 {
        Self::DEFAULT_RADIUS_FRACTION
            * scene_radius
            * (Self::DEFAULT_RADIUS_PHOTONS as f32 / self.photons.max(1) as f32).sqrt()
    }
    /// The most photons a pass may trace.
    pub const MAX_PHOTONS: u32 = 1 << 21;

    /// The default photon count of a pass for an image of `pixels`: one
    /// for every two pixels, at least 4096 (docs/caustics.md: on the
    /// glass Cornell box at 128 x 128, 4x fewer photons lose 10-20 % in
    /// error, 4x more gain 2-6 % for up to 1.4x the time).
    pub fn default_photons(pixels: u64) -> u32 {
        (pixels / 2).clamp(4096, Self::MAX_PHOTONS as u64) as u32
    }

    /// A message naming what is wrong, if anything.
    pub fn check(&self) -> std::result::Result<(), String> {
        if self.photons == 0 || self.photons > Self::MAX_PHOTONS {
            return Err(format!(
                "--caustics {}: photons per pass must be in 1..={}",
                self.photons,
                Self::MAX_PHOTONS
            ));
        }
        if let Some(r) = self.radius {
            if !(r.is_finite() && r > 0.0) {
                return Err(format!(
                    "--caustic-radius {r}: the gather radius must be a positive number"
                ));
            }
        }
        Ok(())
    }
}

/// The default ray tree depth limit.
pub const DEFAULT_MAX_DEPTH: u32 = 8;

#[derive(Clone, Debug)]
pub struct RenderOptions {
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    pub seed: u32,
    pub arch: Arch,
    pub integrator: Integrator,
    /// Overrides the scene's background radiance (linear rgb).
    pub background: Option<glam::Vec3>,
    /// An environment map (replaces the background radiance).
    pub env: Option<Arc<EnvMap>>,
    /// Overrides the scene's fog (a homogeneous medium filling the scene;
    /// the path tracer only).
    pub fog: Option<crate::scene::Fog>,
    /// Caustic photons for the path tracer (docs/caustics.md).
    pub caustics: Option<Caustics>,
    /// Record first-hit AOVs (albedo, shading normal, distance).
    pub aov: bool,
    /// Stop taking samples when this much time has passed (`spp` is then the
    /// most a pixel gets); with several batches each gets an equal share of
    /// what is left when it starts.
    pub time_limit: Option<Duration>,
    /// Hand the image so far to the progress callback every this many
    /// samples (Progress::snapshot).
    pub checkpoint_every: Option<u32>,
    /// Ray tree depth limit, 1..=MAX_DEPTH_LIMIT (1: camera rays only).
    pub max_depth: u32,
    /// Caps the rows per batch (tests use it to force several batches).
    pub max_batch_rows: Option<u32>,
    /// Wavefront memory budget for queues and per-pixel buffers, in bytes.
    pub wave_bytes: u64,
    /// Wavefront: one global atomic per queued item instead of one per subgroup.
    pub naive_appends: bool,
    /// Wavefront: caps the shadow queue (tests use it to force overflows).
    pub shadow_queue_items: Option<u32>,
    /// Per-sample radiance clamp (`--clamp`): a sample whose largest channel
    /// is above this is scaled down to it. Removes fireflies, loses energy
    /// (biased); None: off.
    pub clamp: Option<f32>,
    /// Denoise the finished image on the device (RenderReport::denoised; the
    /// AOVs it needs are recorded whether or not `aov` asks for them).
    pub denoise: Option<DenoiseOptions>,
    /// Adaptive sampling: converged pixels stop before `spp` (the film's
    /// per-pixel sample count is the spp map; the moments it needs are
    /// recorded whether or not `aov` asks for AOVs).
    pub adaptive: Option<AdaptiveOptions>,
    /// Guided upscaling by this factor (2 or 4): paths at 1/factor of the
    /// width and height, a full-resolution guide pass, joint-bilateral
    /// upsampling (render/upscale.rs).
    pub upscale: Option<u32>,
    /// The guide pass of upscaling: camera rays record their first hit's
    /// AOVs and what they see emitted, and go no further.
    pub guide_only: bool,
    /// Render only rows first .. first + count of the image (a tile,
    /// farm::Tile); the film keeps the whole image's size, its other rows
    /// black. The pixels are those a whole render makes, bit for bit.
    pub tile_rows: Option<(u32, u32)>,
    /// The sample number of the render's first pass: a progressive viewer
    /// (`vkwave serve`) renders a pixel's samples in several calls, each
    /// continuing the sequence where the last one stopped, so that their
    /// sum is the image one call of all the samples makes.
    pub first_sample: u32,
}

impl RenderOptions {
    /// The pipeline specialization for rendering `scene` with these options.
    pub fn features(&self, scene: &GpuScene) -> SceneFeatures {
        SceneFeatures {
            path: self.integrator == Integrator::Path,
            radiosity: self.integrator == Integrator::Radiosity,
            env_map: self.env.is_some(),
            aov: self.records_aov(),
            fog: self.integrator == Integrator::Path && self.fog_for(scene).is_some(),
            fog_grid: self.integrator == Integrator::Path
                && self.fog_for(scene).is_some_and(|f| f.density.is_some()),
            caustics: self.integrator == Integrator::Path && self.caustics.is_some(),
            shadow_slots: match (self.arch, self.integrator) {
                (Arch::Megakernel, _) if !scene.deferred_shadows() => 0,
                (Arch::Megakernel, Integrator::Radiosity) => 1,
                (Arch::Megakernel, _) => megakernel_shadow_slots(self.shadow_rays_per_hit(scene)),
                (Arch::Wavefront, _) => 0,
            },
            ..scene.features()
        }
    }

    /// The fog this render has: the option's, else the scene's.
    pub fn fog_for(&self, scene: &GpuScene) -> Option<crate::scene::Fog> {
        self.fog.clone().or_else(|| scene.fog.clone())
    }

    /// Whether the render records AOVs: asked for, or read by the
    /// denoiser, adaptive sampling or upscaling (Renderer::render turns
    /// `aov` on for them).
    pub fn records_aov(&self) -> bool {
        self.aov || self.denoise.is_some() || self.adaptive.is_some() || self.upscale.is_some()
    }

    /// Shadow rays one path vertex (or Whitted hit) can make: one per
    /// punctual light, one for the emitters, one for the environment when
    /// the path tracer samples it (it does when it is not black).
    pub fn shadow_rays_per_hit(&self, scene: &GpuScene) -> u32 {
        let env_nee = self.integrator == Integrator::Path
            && (self.env.is_some()
                || self.background.unwrap_or(scene.background).max_element() > 0.0);
        // With fog, each segment also takes one equiangular sample per
        // punctual light (medium.glsl).
        let fog = self.integrator == Integrator::Path && self.fog_for(scene).is_some();
        scene.light_count * (1 + fog as u32) + (scene.emitter_count > 0) as u32 + env_nee as u32
    }
}

/// Default wavefront memory budget (`--wave-size`, MiB).
pub const DEFAULT_WAVE_MIB: u64 = 256;

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: 512,
            height: 512,
            spp: 16,
            seed: 0,
            arch: Arch::Megakernel,
            integrator: Integrator::Whitted,
            background: None,
            fog: None,
            caustics: None,
            env: None,
            aov: false,
            time_limit: None,
            checkpoint_every: None,
            max_depth: DEFAULT_MAX_DEPTH,
            max_batch_rows: None,
            wave_bytes: DEFAULT_WAVE_MIB << 20,
            naive_appends: false,
            shadow_queue_items: None,
            clamp: None,
            denoise: None,
            adaptive: None,
            upscale: None,
            guide_only: false,
            tile_rows: None,
            first_sample: 0,
        }
    }
}

impl Renderer {
    pub(super) fn check_options(&self, opts: &RenderOptions) -> Result<()> {
        if opts.width == 0 || opts.height == 0 || opts.width > 16384 || opts.height > 16384 {
            return Err(Error::Invalid(format!(
                "image size {}x{} (each side must be 1..=16384)",
                opts.width, opts.height
            )));
        }
        if opts.spp == 0 {
            return Err(Error::Invalid("--spp must be at least 1".into()));
        }
        if let Some(a) = &opts.adaptive {
            a.check(opts.spp)?;
        }
        if let Some(f) = opts.upscale {
            upscale::check(opts, f)?;
        }
        if let Some((first, rows)) = opts.tile_rows {
            if rows == 0 || first as u64 + rows as u64 > opts.height as u64 {
                return Err(Error::Invalid(format!(
                    "tile rows {first}..{} are not inside the image's {} rows",
                    first as u64 + rows as u64,
                    opts.height
                )));
            }
            // Their pixels depend on neighbours, which a tile does not have.
            for (on, what) in [
                (opts.adaptive.is_some(), "--adaptive"),
                (opts.denoise.is_some(), "--denoise"),
                (opts.upscale.is_some(), "--upscale"),
            ] {
                if on {
                    return Err(Error::Invalid(format!(
                        "{what} does not combine with tiles (it filters across tile edges); merge the tiles, then filter"
                    )));
                }
            }
        }
        if let Some(c) = opts.clamp {
            if !(c.is_finite() && c > 0.0) {
                return Err(Error::Invalid(format!(
                    "--clamp {c} (must be a positive number)"
                )));
            }
        }
        if opts.max_depth == 0 || opts.max_depth > MAX_DEPTH_LIMIT {
            return Err(Error::Invalid(format!(
                "--max-depth {} (must be 1..={MAX_DEPTH_LIMIT})",
                opts.max_depth
            )));
        }
        if opts.width.div_ceil(8) > self.device.info.max_compute_work_group_count[0] {
            return Err(Error::OverLimits(format!(
                "image width {} needs more workgroups than the device allows",
                opts.width
            )));
        }
        Ok(())
    }
}
