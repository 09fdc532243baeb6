//! The denoiser: an edge-avoiding à-trous wavelet filter (Dammertz et al.
//! 2010) with the spatial weights of SVGF (Schied et al. 2017), run as
//! compute passes (`shaders/denoise/`) over the whole image after its last
//! sample pass. It filters illumination, not radiance: each pixel is divided
//! by its albedo AOV first and multiplied back after, so texture and colour
//! edges stay sharp. Taps are weighted by the shading normal, by depth
//! against the pixel's own depth gradient, and by luminance in units of the
//! standard deviation, estimated from the samples' first and second moments
//! and filtered along with the image. Before each level, a prefilter pass
//! takes 3x3 means of luminance and variance, which the level compares. Pixels that see an emitter or
//! the environment keep their radiance and give none to their neighbours.
//!
//! Through mirrors and smooth glass the AOVs describe what the mirror or
//! pane shows (integrator.glsl: record_aov), so the filter follows the
//! reflected or refracted picture, not the surface it is seen in.

use super::*;

/// The denoise passes, in order, with their pass names.
pub(super) const PREPARE: &str = "denoise prepare";
pub(super) const PREFILTER: &str = "denoise prefilter";
pub(super) const ATROUS: &str = "denoise a-trous";
pub(super) const FINISH: &str = "denoise finish";
/// Every denoise pass name (RenderReport::gpu_ns of these: the filter's time).
pub const DENOISE_PASSES: [&str; 4] = [PREPARE, PREFILTER, ATROUS, FINISH];

/// Which denoiser runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum DenoiseMethod {
    /// The edge-avoiding a-trous wavelet filter (this module).
    #[default]
    Atrous,
    /// The U-Net of neural.rs, trained on vkwave's renders.
    Neural,
}

/// The denoiser and the a-trous filter's parameters. SVGF uses 5 levels,
/// luminance 4, normal 128, depth 1; these defaults were measured on the
/// Cornell box at 4, 16 and 64 spp against the Mitsuba reference
/// (docs/denoising.md).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct DenoiseOptions {
    pub method: DenoiseMethod,
    /// À-trous levels; level k spaces its taps 2^k pixels apart, so 5 levels
    /// reach 2 + 4 + ... + 32 = 62 pixels.
    pub iterations: u32,
    /// Luminance edge-stopping: a tap whose illumination differs from the
    /// centre's by this many standard deviations weighs 1/e.
    pub sigma_luminance: f32,
    /// Normal edge-stopping: the weight is max(0, n_p . n_q)^sigma_normal.
    pub sigma_normal: f32,
    /// Depth edge-stopping, in steps of the pixel's depth gradient.
    pub sigma_depth: f32,
    /// Level k's luminance tolerance is sigma_luminance * level_falloff^k:
    /// the wider levels, whose taps lie farther away, are stricter.
    pub level_falloff: f32,
}

impl Default for DenoiseOptions {
    fn default() -> Self {
        DenoiseOptions {
            method: DenoiseMethod::default(),
            iterations: 5,
            sigma_luminance: 3.0,
            sigma_normal: 16.0,
            sigma_depth: 2.0,
            level_falloff: 0.7,
        }
    }
}

/// Most à-trous levels (taps 2^9 = 512 pixels apart).
pub const MAX_DENOISE_ITERATIONS: u32 = 10;

impl DenoiseOptions {
    pub fn check(&self) -> Result<()> {
        if self.iterations == 0 || self.iterations > MAX_DENOISE_ITERATIONS {
            return Err(Error::Invalid(format!(
                "denoise iterations {} (must be 1..={MAX_DENOISE_ITERATIONS})",
                self.iterations
            )));
        }
        for (name, v) in [
            ("luminance", self.sigma_luminance),
            ("normal", self.sigma_normal),
            ("depth", self.sigma_depth),
            ("level falloff", self.level_falloff),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::Invalid(format!(
                    "denoise sigma {name} {v} (must be a positive number)"
                )));
            }
        }
        Ok(())
    }
}

/// The AOVs as the denoise and upscale passes read them, one vec4 per
/// pixel each: (albedo, depth), (normal, coverage), (m1, m2, emitter, 0).
pub(super) fn aov_rows(aovs: &Aovs) -> [Vec<[f32; 4]>; 3] {
    let n = aovs.albedo.len();
    let rows = |f: &dyn Fn(usize) -> [f32; 4]| -> Vec<[f32; 4]> { (0..n).map(f).collect() };
    [
        rows(&|i| {
            let a = aovs.albedo[i];
            [a[0], a[1], a[2], aovs.depth[i]]
        }),
        rows(&|i| {
            let v = aovs.normal[i];
            [v[0], v[1], v[2], aovs.coverage[i]]
        }),
        rows(&|i| {
            let m = aovs.moments[i];
            [m[0], m[1], aovs.emitter[i], 0.0]
        }),
    ]
}

/// What [`Renderer::denoise`] returns.
#[derive(Clone, Debug)]
pub struct Denoised {
    pub film: Film,
    /// GPU time of each denoise pass.
    pub pass_times: Vec<PassTime>,
}

impl Renderer {
    /// The colour, albedo, normal and moments buffers both denoisers read
    /// (one vec4 per pixel each: aov_rows), named `<what> color`, ...
    pub(super) fn upload_denoise_inputs(
        &mut self,
        what: &str,
        film: &Film,
        aovs: &Aovs,
    ) -> Result<[Buffer; 4]> {
        let [albedo, normal, moments] = aov_rows(aovs);
        Ok([
            self.ctx
                .upload(&format!("{what} color"), bytemuck::cast_slice(&film.pixels))?,
            self.ctx
                .upload(&format!("{what} albedo"), bytemuck::cast_slice(&albedo))?,
            self.ctx
                .upload(&format!("{what} normal"), bytemuck::cast_slice(&normal))?,
            self.ctx
                .upload(&format!("{what} moments"), bytemuck::cast_slice(&moments))?,
        ])
    }

    /// Denoises `film` guided by `aovs` (of the same render) on the device.
    /// The input is not changed; the result has the same sample counts.
    pub fn denoise(&mut self, film: &Film, aovs: &Aovs, o: &DenoiseOptions) -> Result<Denoised> {
        o.check()?;
        let (w, h) = (film.width, film.height);
        let n = w as usize * h as usize;
        if aovs.albedo.len() != n || film.pixels.len() != n {
            return Err(Error::Invalid(format!(
                "denoise: a {w}x{h} film needs {n} pixels of AOVs, got {}",
                aovs.albedo.len()
            )));
        }
        if o.method == DenoiseMethod::Neural {
            return self.denoise_neural(film, aovs);
        }
        let bytes = n as u64 * 16;
        let limit = self.device.info.max_buffer_bytes();
        if bytes > limit {
            return Err(Error::OverLimits(format!(
                "denoising a {w}x{h} image needs {} MiB per buffer, over the device's {} MiB",
                bytes >> 20,
                limit >> 20
            )));
        }
        for k in super::DENOISE_KERNELS {
            self.ensure(k, SceneFeatures::default())?;
        }
        let [color_in, albedo_in, normal_in, moments_in] =
            self.upload_denoise_inputs("denoise", film, aovs)?;
        let illum = [
            self.storage("denoise illumination a", bytes)?,
            self.storage("denoise illumination b", bytes)?,
        ];
        let guide = self.storage("denoise guide", bytes)?;
        let grad = self.storage("denoise gradient", bytes)?;
        let color_out = self.storage("denoise output", bytes)?;
        let prefiltered = self.storage("denoise prefiltered", bytes)?;
        use bindings::DenoiseBinding as D;
        let common = [
            (D::ColorIn, &color_in),
            (D::AlbedoIn, &albedo_in),
            (D::NormalIn, &normal_in),
            (D::MomentsIn, &moments_in),
            (D::Guide, &guide),
            (D::Gradient, &grad),
            (D::ColorOut, &color_out),
            (D::Prefiltered, &prefiltered),
        ];
        // Set k reads illumination buffer k and writes the other.
        let sets = [0usize, 1].map(|k| {
            let mut list: Vec<(u32, &Buffer)> =
                common.iter().map(|&(b, buf)| (b as u32, buf)).collect();
            list.push((D::IllumIn as u32, &illum[k]));
            list.push((D::IllumOut as u32, &illum[1 - k]));
            self.set_in(bindings::LayoutKind::Denoise, &list)
        });
        let [set_a, set_b] = sets;
        let sets = [set_a?, set_b?];
        let mut push = GpuDenoisePush {
            width: w,
            height: h,
            step: 1,
            pad: 0,
            sigma_luminance: o.sigma_luminance,
            sigma_normal: o.sigma_normal,
            sigma_depth: o.sigma_depth,
            level_scale: 1.0,
        };
        let groups = [w.div_ceil(8), h.div_ceil(8), 1];
        let f = SceneFeatures::default();
        let mut rec = self.ctx.record()?;
        // Prepare writes buffer 0 (set 1 writes illum[0]).
        rec.dispatch(
            PREPARE,
            pipe(&self.pipelines, Kernel::DenoisePrepare, f),
            &sets[1],
            bytemuck::bytes_of(&push),
            groups,
        );
        let mut current = 0;
        for k in 0..o.iterations {
            rec.compute_barrier();
            rec.dispatch(
                PREFILTER,
                pipe(&self.pipelines, Kernel::DenoisePrefilter, f),
                &sets[current],
                bytemuck::bytes_of(&push),
                groups,
            );
            rec.compute_barrier();
            push.step = 1 << k;
            push.level_scale = o.level_falloff.powi(k as i32);
            rec.dispatch(
                ATROUS,
                pipe(&self.pipelines, Kernel::DenoiseAtrous, f),
                &sets[current],
                bytemuck::bytes_of(&push),
                groups,
            );
            current = 1 - current;
        }
        rec.compute_barrier();
        rec.dispatch(
            FINISH,
            pipe(&self.pipelines, Kernel::DenoiseFinish, f),
            &sets[current],
            bytemuck::bytes_of(&push),
            groups,
        );
        let pass_times = rec.submit_and_wait()?;
        self.download_denoised(&color_out, w, h, pass_times)
    }

    /// Reads a denoiser's output buffer (one vec4 per pixel) back as a film.
    pub(super) fn download_denoised(
        &mut self,
        color_out: &Buffer,
        w: u32,
        h: u32,
        pass_times: Vec<PassTime>,
    ) -> Result<Denoised> {
        let out = self.ctx.download(color_out, w as u64 * h as u64 * 16)?;
        let mut film = Film::new(w, h);
        film.pixels
            .copy_from_slice(bytemuck::cast_slice::<u8, [f32; 4]>(&out));
        Ok(Denoised { film, pass_times })
    }
}
