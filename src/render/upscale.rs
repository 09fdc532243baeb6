//! Guided upscaling (`--upscale F`): the paths are traced at 1/F of the width
//! and height (1/F^2 of the samples), and a guide pass at full resolution
//! traces camera rays only, recording each first hit's AOVs (albedo, normal,
//! depth, coverage, emitter fraction) and the emission and background it
//! sees (FRAME_GUIDE_ONLY; mirror chains go on to the surface they show).
//! `shaders/upscale.comp` then rebuilds every full-resolution pixel: its own
//! albedo times the illumination of the low-resolution pixels around it,
//! joint-bilateral weighted by distance, normal and depth against its own
//! guides, plus what it sees directly. Texture, silhouettes and lights come
//! back at full resolution; only the illumination is interpolated. With
//! `--denoise` the low-resolution image is denoised first.

use super::denoise::aov_rows;
use super::*;

/// The upscale pass's name (RenderReport::gpu_ns of it: its time).
pub const UPSCALE_PASS: &str = "upscale";
/// Upscaling factors `--upscale` takes.
pub const UPSCALE_FACTORS: [u32; 2] = [2, 4];
/// Passes of the guide render are reported under their names with this
/// prefix.
pub const GUIDE_PREFIX: &str = "guide: ";
/// The guide pass takes as many samples per pixel as the paths did, up to
/// this: its coverage of the lamp's edge is what the output shows there, so
/// it needs about as many samples as a full-resolution render would take
/// (its rays are camera rays only).
pub const MAX_GUIDE_SPP: u32 = 256;
const SIGMA_NORMAL: f32 = 16.0;
const SIGMA_DEPTH: f32 = 0.05;

/// Checks an upscaling factor against the image size and the other options.
pub(super) fn check(opts: &RenderOptions, factor: u32) -> Result<()> {
    if !UPSCALE_FACTORS.contains(&factor) {
        return Err(Error::Invalid(format!(
            "--upscale {factor} (must be 2 or 4)"
        )));
    }
    if opts.width % factor != 0 || opts.height % factor != 0 {
        return Err(Error::Invalid(format!(
            "--upscale {factor} needs a width and height divisible by {factor} (the image is {}x{})",
            opts.width, opts.height
        )));
    }
    if opts.checkpoint_every.is_some() {
        return Err(Error::Invalid(
            "--checkpoint does not combine with --upscale (the image is only rebuilt at the end)"
                .into(),
        ));
    }
    Ok(())
}

impl Renderer {
    /// Renders `opts` at 1/factor of its size, a full-resolution guide pass,
    /// and upsamples (the raw image, and the denoised one when asked).
    pub(super) fn render_upscaled(
        &mut self,
        scene: &GpuScene,
        opts: &RenderOptions,
        factor: u32,
        progress: &mut dyn FnMut(&Progress),
    ) -> Result<RenderReport> {
        let start = Instant::now();
        let low_opts = RenderOptions {
            width: opts.width / factor,
            height: opts.height / factor,
            upscale: None,
            aov: true,
            ..opts.clone()
        };
        let mut low = self.render(scene, &low_opts, progress)?;
        let taken = low.film.spp_map().into_iter().max().unwrap_or(1);
        let guide_opts = RenderOptions {
            spp: taken.clamp(1, MAX_GUIDE_SPP),
            upscale: None,
            aov: true,
            denoise: None,
            adaptive: None,
            clamp: None,
            time_limit: None,
            checkpoint_every: None,
            guide_only: true,
            // One dispatch per sample: the wavefront's per-depth passes
            // would run empty after the camera rays (same shader code, same
            // image).
            arch: Arch::Megakernel,
            ..opts.clone()
        };
        let guide = self.render(scene, &guide_opts, &mut |_| {})?;
        let low_aovs = low.aov.take().expect("AOVs recorded for upscaling");
        let guide_aovs = guide.aov.as_ref().expect("AOVs recorded for the guide");
        // The raw image and, when there is one, the denoised one: one
        // submission, the guides uploaded once.
        let mut films = vec![&low.film];
        films.extend(low.denoised.as_ref());
        let (mut out, t) = self.upscale(&films, &low_aovs, &guide.film, guide_aovs, factor)?;
        add_times(&mut low.pass_times, t);
        if low.denoised.is_some() {
            low.denoised = out.pop();
        }
        low.film = out.pop().expect("one upscaled image per input");
        low.pass_times
            .extend(guide.pass_times.iter().map(|p| PassTotal {
                name: format!("{GUIDE_PREFIX}{}", p.name),
                ..p.clone()
            }));
        low.primary_rays += guide.primary_rays;
        low.shadow_rays += guide.shadow_rays;
        low.reflect_rays += guide.reflect_rays;
        low.refract_rays += guide.refract_rays;
        low.nan_samples += guide.nan_samples;
        low.aov = opts.aov.then(|| guide.aov.clone()).flatten();
        low.wall = start.elapsed();
        Ok(low)
    }

    /// Rebuilds full-resolution images from `lows` (images of one render at
    /// 1/factor of the size, e.g. raw and denoised, with that render's AOVs)
    /// and the full-resolution guide pass (`guide`, its film holding what
    /// the camera rays saw emitted), in one submission. The results' sample
    /// counts are those of the nearest low-resolution pixel.
    pub fn upscale(
        &mut self,
        lows: &[&Film],
        low_aovs: &Aovs,
        guide: &Film,
        guide_aovs: &Aovs,
        factor: u32,
    ) -> Result<(Vec<Film>, Vec<PassTime>)> {
        let (w, h) = (guide.width, guide.height);
        let Some(low) = lows.first() else {
            return Ok((Vec::new(), Vec::new()));
        };
        if lows
            .iter()
            .any(|l| (l.width, l.height) != (low.width, low.height))
        {
            return Err(Error::Invalid(
                "upscale: the low-resolution images differ in size".into(),
            ));
        }
        if low.width * factor != w || low.height * factor != h {
            return Err(Error::Invalid(format!(
                "upscale: a {}x{} image times {factor} is not the guide's {w}x{h}",
                low.width, low.height
            )));
        }
        let n = w as u64 * h as u64;
        let limit = self.device.info.max_buffer_bytes();
        if n * 16 > limit {
            return Err(Error::OverLimits(format!(
                "upscaling to {w}x{h} needs {} MiB per buffer, over the device's {} MiB",
                (n * 16) >> 20,
                limit >> 20
            )));
        }
        self.ensure(Kernel::Upscale, SceneFeatures::default())?;
        let [la, ln, lm] = aov_rows(low_aovs);
        // The guide's moments are not read: the upscaler's own emitter test
        // is the low render's (upscale.comp: usable).
        let [ga, gn, _] = aov_rows(guide_aovs);
        let mut up =
            |name: &str, rows: &[[f32; 4]]| self.ctx.upload(name, bytemuck::cast_slice(rows));
        let low_albedo = up("upscale low albedo", &la)?;
        let low_normal = up("upscale low normal", &ln)?;
        let low_moments = up("upscale low moments", &lm)?;
        let guide_color = up("upscale guide color", &guide.pixels)?;
        let guide_albedo = up("upscale guide albedo", &ga)?;
        let guide_normal = up("upscale guide normal", &gn)?;
        let colors = lows
            .iter()
            .map(|l| up("upscale low color", &l.pixels))
            .collect::<Result<Vec<_>>>()?;
        let outs = lows
            .iter()
            .map(|_| self.storage("upscale output", n * 16))
            .collect::<Result<Vec<_>>>()?;
        use bindings::UpscaleBinding as U;
        let sets = colors
            .iter()
            .zip(&outs)
            .map(|(color, out)| {
                let list = [
                    (U::LowColor, color),
                    (U::LowAlbedo, &low_albedo),
                    (U::LowNormal, &low_normal),
                    (U::LowMoments, &low_moments),
                    (U::GuideColor, &guide_color),
                    (U::GuideAlbedo, &guide_albedo),
                    (U::GuideNormal, &guide_normal),
                    (U::ColorOut, out),
                ]
                .map(|(b, buf)| (b as u32, buf));
                self.set_in(bindings::LayoutKind::Upscale, &list)
            })
            .collect::<Result<Vec<_>>>()?;
        let push = GpuUpscalePush {
            low_width: low.width,
            low_height: low.height,
            width: w,
            height: h,
            factor,
            pad: 0,
            sigma_normal: SIGMA_NORMAL,
            sigma_depth: SIGMA_DEPTH,
        };
        let mut rec = self.ctx.record()?;
        for set in &sets {
            rec.dispatch(
                UPSCALE_PASS,
                pipe(&self.pipelines, Kernel::Upscale, SceneFeatures::default()),
                set,
                bytemuck::bytes_of(&push),
                [w.div_ceil(8), h.div_ceil(8), 1],
            );
        }
        let times = rec.submit_and_wait()?;
        let mut films = Vec::with_capacity(outs.len());
        for out in &outs {
            let bytes = self.ctx.download(out, n * 16)?;
            let mut film = Film::new(w, h);
            film.pixels
                .copy_from_slice(bytemuck::cast_slice::<u8, [f32; 4]>(&bytes));
            films.push(film);
        }
        Ok((films, times))
    }
}
