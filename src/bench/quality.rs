//! Image quality against references: the denoiser's table, adaptive
//! sampling against uniform, the path tracer's time to an RMSE.

use super::*;
use crate::film::Film;
use crate::render::{DenoiseMethod, DenoiseOptions};

/// The Mitsuba 3 reference of the built-in Cornell box (128 x 128, 16384 spp,
/// max depth 9 = vkwave's 8), made by tests/reference/compare_mitsuba.py.
pub(super) const CORNELL_REFERENCE: &[u8] =
    include_bytes!("../../tests/reference/cornell_mitsuba_128.exr");

/// The Mitsuba 3 reference of the built-in `cornell-glass` (a mirror and a
/// glass sphere; the same size, samples and depth), made by
/// `compare_mitsuba.py --scene cornell-glass`.
pub(super) const CORNELL_GLASS_REFERENCE: &[u8] =
    include_bytes!("../../tests/reference/cornell-glass_mitsuba_128.exr");

/// The Mitsuba 3 reference of `tests/scenes/textured_lambert.toml` (the
/// textured scene with Lambertian materials; the same size, samples and
/// depth), made by `compare_mitsuba.py --scene
/// tests/scenes/textured_lambert.toml`.
pub(super) const TEXTURED_REFERENCE: &[u8] =
    include_bytes!("../../tests/reference/textured_lambert_mitsuba_128.exr");

/// The built-in Cornell reference as rgb pixels, and its size.
pub(super) fn cornell_reference() -> Result<(u32, Vec<[f32; 3]>)> {
    exr_reference(CORNELL_REFERENCE, "cornell")
}

/// A built-in reference EXR as rgb pixels, and its size.
pub(super) fn exr_reference(bytes: &[u8], what: &str) -> Result<(u32, Vec<[f32; 3]>)> {
    let img = image::load_from_memory_with_format(bytes, image::ImageFormat::OpenExr)
        .map_err(|e| Error::Invalid(format!("the built-in {what} reference: {e}")))?
        .to_rgb32f();
    Ok((img.width(), img.pixels().map(|p| p.0).collect()))
}

/// Raw and denoised path-traced Cornell boxes (the blocks, and the mirror
/// and glass spheres of `cornell-glass`) and the Lambertian textured scene
/// at each of `spp` against their Mitsuba references (wavefront, max depth 8, seed 7). The emitter mask is
/// the pixels any camera sample of a 64-spp render saw the light in.
pub(super) fn denoise_quality(r: &mut Renderer, spp: &[u32]) -> Result<Vec<DenoiseTest>> {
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
pub(super) fn denoise_quality_of(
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
        let rep = r.render(
            &gs,
            &RenderOptions {
                aov: true,
                ..uniform.clone()
            },
            &mut |_| {},
        )?;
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
            if kind.is_empty() {
                out.push(q.neural_row(r, rep)?);
            }
        }
    }
    Ok(out)
}

/// The denoise table's scenes at `size` x `size` against references of
/// vkwave's own at `ref_spp` (seed 1; the renders use seed 7): raw, a-trous
/// and neural at each of `spp`, and a second reference (seed 2) against
/// the first, whose error is the references' own noise times sqrt(2).
pub(super) fn denoise_quality_at(
    r: &mut Renderer,
    size: u32,
    spp: &[u32],
    ref_spp: u32,
) -> Result<Vec<DenoiseTest>> {
    let textured = Scene::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/scenes/textured_lambert.toml"
    ))?;
    let mut out = Vec::new();
    for scene in [
        crate::scene::builtin::cornell(),
        crate::scene::builtin::cornell_glass(),
        textured,
    ] {
        let gs = r.upload(&scene)?;
        let (base, off) = cornell_setup(r, &gs, size)?;
        let reference = own_reference(r, &gs, &base, ref_spp)?;
        let q = |n: u32| Quality {
            scene: &gs.name,
            size,
            spp: n,
            reference: &reference,
            off: Some(&off),
        };
        let second = r.render(
            &gs,
            &RenderOptions {
                spp: ref_spp,
                seed: 2,
                ..base.clone()
            },
            &mut |_| {},
        )?;
        out.push(q(ref_spp).row(
            "reference, seed 2".into(),
            &second.film,
            second.film.mean_spp(),
            0.0,
            second.gpu_ns_all() / 1e6,
            0.0,
        ));
        for &n in spp {
            let rep = r.render(
                &gs,
                &RenderOptions {
                    spp: n,
                    aov: true,
                    denoise: Some(Default::default()),
                    ..base.clone()
                },
                &mut |_| {},
            )?;
            out.extend(q(n).rows(&rep, "", 0.0));
            out.push(q(n).neural_row(r, &rep)?);
        }
    }
    Ok(out)
}

/// A reference of vkwave's own: `base` at `spp` with another seed (rgb
/// pixels), for scenes without an independent one.
pub(super) fn own_reference(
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
pub(super) struct Quality<'a> {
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
        [
            (raw_name, &rep.film, all_ms - dn_ms, 0.0),
            (denoised_name, denoised, all_ms, dn_ms),
        ]
        .into_iter()
        .map(|(method, film, ms, d)| self.row(method, film, mean_spp, threshold, ms, d))
        .collect()
    }

    /// One row: `film` against the reference.
    fn row(
        &self,
        method: String,
        film: &Film,
        mean_spp: f64,
        threshold: f32,
        gpu_ms: f64,
        denoise_ms: f64,
    ) -> DenoiseTest {
        let r = self.reference;
        DenoiseTest {
            scene: self.scene.to_string(),
            size: self.size,
            spp: self.spp,
            method,
            threshold,
            mean_spp,
            rel_rmse: crate::quality::relative_rmse(film, r, None),
            rel_rmse_off_emitters: crate::quality::relative_rmse(film, r, self.off),
            rel_rmse_tonemapped: crate::quality::relative_rmse_tonemapped(film, r, None),
            ssim: crate::quality::ssim(film, r, None),
            ssim_off_emitters: crate::quality::ssim(film, r, self.off),
            gpu_ms,
            denoise_ms,
        }
    }

    /// The row of the neural denoiser on `rep`'s raw image (a render made
    /// with AOVs), after the render's own rows.
    fn neural_row(
        &self,
        r: &mut Renderer,
        rep: &crate::render::RenderReport,
    ) -> Result<DenoiseTest> {
        let aovs = rep.aov.as_ref().expect("AOVs recorded for the bench");
        let neural = DenoiseOptions {
            method: DenoiseMethod::Neural,
            ..Default::default()
        };
        let out = r.denoise(&rep.film, aovs, &neural)?;
        let ms: f64 = out.pass_times.iter().map(|p| p.ns).sum::<f64>() / 1e6;
        let raw_ms = (rep.gpu_ns_all() - rep.gpu_ns(&crate::render::DENOISE_PASSES)) / 1e6;
        Ok(self.row(
            "neural".into(),
            &out.film,
            rep.film.mean_spp(),
            0.0,
            raw_ms + ms,
            ms,
        ))
    }
}

/// The textured example scene (tests/scenes/textured.toml) at 16 spp, raw,
/// denoised, upscaled x2 and upscaled + denoised, against a 2048-spp render
/// of vkwave's own (no independent reference: it measures what filtering
/// and upscaling lose against more samples, texture detail above all).
pub(super) fn texture_quality(r: &mut Renderer) -> Result<Vec<DenoiseTest>> {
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
                aov: upscale.is_none(),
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
        if upscale.is_none() {
            out.push(q.neural_row(r, &rep)?);
        }
    }
    Ok(out)
}

/// An adaptive render of `opts` with up to 4 `n` spp whose threshold is
/// tuned (up to five renders; the spp a pixel needs goes as 1 / threshold^2)
/// until the mean spp is within 10% of `n`: adaptive sampling at the
/// uniform render's sample count. Returns the render closest to `n` and its
/// threshold.
pub(super) fn adaptive_at_mean_spp(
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
pub(super) fn quality_options(size: u32) -> RenderOptions {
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
pub(super) fn cornell_setup(
    r: &mut Renderer,
    gs: &GpuScene,
    size: u32,
) -> Result<(RenderOptions, Vec<bool>)> {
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

/// Uniform sampling at ADAPTIVE_UNIFORM_SPP, then adaptive sampling at each
/// threshold with up to ADAPTIVE_MAX_SPP, on the reference Cornell box.
pub(super) fn adaptive_sweep(r: &mut Renderer, thresholds: &[f32]) -> Result<Vec<AdaptiveTest>> {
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
pub(super) fn adaptive_runs(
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
                rel_rmse_tonemapped: crate::quality::relative_rmse_tonemapped(
                    &rep.film, reference, None,
                ),
                gpu_ms: rep.gpu_ns_all() / 1e6,
            });
        }
    }
    Ok(out)
}

pub(super) fn converge(r: &mut Renderer, target: f64) -> Result<Vec<Convergence>> {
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

/// The glass-and-mirror Cornell box (128 x 128, wavefront, max depth 8,
/// seed 7) at each of `spp`, by the path tracer alone and with `photons`
/// caustic photons a pass, against the Mitsuba 3 reference: error, mean,
/// median GPU time of `runs` renders (each the same image), and the path
/// tracer's error at the photon render's time, from a fit of its rows
/// (RMSE = a / sqrt(GPU time): the geometric mean of RMSE x sqrt(time)).
pub(super) fn caustics_quality(
    r: &mut Renderer,
    spp: &[u32],
    photons: u32,
    runs: usize,
) -> Result<Vec<CausticsTest>> {
    let (size, reference) = exr_reference(CORNELL_GLASS_REFERENCE, "cornell-glass")?;
    let gs = r.upload(&crate::scene::builtin::cornell_glass())?;
    let ref_mean =
        reference.iter().flatten().map(|&v| v as f64).sum::<f64>() / (3 * reference.len()) as f64;
    let mut out = Vec::new();
    for with in [false, true] {
        for &n in spp {
            let opts = RenderOptions {
                width: size,
                height: size,
                spp: n,
                seed: 7,
                arch: Arch::Wavefront,
                integrator: Integrator::Path,
                max_depth: 8,
                caustics: with.then_some(crate::render::Caustics {
                    photons,
                    radius: None,
                }),
                ..Default::default()
            };
            let mut times = Vec::new();
            let mut photon_times = Vec::new();
            let mut last = None;
            for _ in 0..runs.max(1) {
                let rep = r.render(&gs, &opts, &mut |_| {})?;
                times.push(rep.gpu_ns_all() / 1e6);
                photon_times.push(rep.gpu_ns(&[crate::render::PHOTON_PASS]) / 1e6);
                last = Some(rep);
            }
            let rep = last.expect("at least one run");
            let mean = rep
                .film
                .pixels
                .iter()
                .map(|p| (p[0] + p[1] + p[2]) as f64)
                .sum::<f64>()
                / (3 * rep.film.pixels.len()) as f64;
            out.push(CausticsTest {
                spp: n,
                photons: if with { photons } else { 0 },
                rel_rmse: crate::quality::relative_rmse(&rep.film, &reference, None),
                rel_rmse_tonemapped: crate::quality::relative_rmse_tonemapped(
                    &rep.film, &reference, None,
                ),
                mean_ratio: mean / ref_mean,
                gpu_ms: median(&mut times),
                photon_ms: median(&mut photon_times),
                path_rmse_same_time: 0.0,
            });
        }
    }
    let plain: Vec<&CausticsTest> = out.iter().filter(|t| t.photons == 0).collect();
    let log_a = plain
        .iter()
        .map(|t| (t.rel_rmse * t.gpu_ms.sqrt()).ln())
        .sum::<f64>()
        / plain.len().max(1) as f64;
    for t in out.iter_mut().filter(|t| t.photons > 0) {
        t.path_rmse_same_time = log_a.exp() / t.gpu_ms.sqrt();
    }
    Ok(out)
}
