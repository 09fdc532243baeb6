//! `vkwave render`: its options (args.rs, by concern), the radiosity solve
//! before the render (radiosity.rs), and the command as named steps: plan
//! the options, then for each frame load, name the outputs, upload, render,
//! write, summarise.

pub(super) mod args;
mod radiosity;

use super::*;
pub(super) use args::RenderArgs;
use radiosity::{radiosity_scene, solve_radiosity};
use std::sync::Arc;
use vkwave::farm::Tile;
use vkwave::render::{AdaptiveOptions, DenoiseMethod, GpuScene, RenderReport, Renderer};
use vkwave::scene::env::EnvMap;

/// `vkwave render`: plan, then for each frame load, render, write, report.
pub(super) fn run(args: RenderArgs) -> anyhow::Result<()> {
    let plan = Plan::new(&args)?;
    let mut renderer: Option<Renderer> = None;
    let mut previous: Option<GpuScene> = None;
    let sequence = Instant::now();
    let mut first_frame = None;
    for &frame in &plan.frames {
        let t0 = Instant::now();
        let loaded = load_frame(&args, &plan, frame)?;
        let out = plan_outputs(&args, &plan, frame)?;
        let r = match &mut renderer {
            Some(r) => r,
            None => renderer.insert(open_renderer(&args.dev)?),
        };
        let upload_start = Instant::now();
        let (mut gs, refitted) = upload(r, previous.take(), &loaded.scene, args.integrator.accel)?;
        let upload_ms = upload_start.elapsed().as_secs_f64() * 1e3;
        if plan.integrator == Integrator::Radiosity {
            let seed = args.sampling.seed;
            solve_radiosity(r, &mut gs, &loaded.scene, &args.radiosity, seed)?;
        }
        let opts = render_options(&args, &plan, &loaded, r);
        let report = render_frame(r, &gs, &opts, &out)?;
        write_images(&args, &plan, &loaded, &out, &opts, &report)?;
        if args.output.cost {
            write_cost(r, &gs, &out.path, opts.width, opts.height)?;
        }
        summarise(&args, &plan, &out, &opts, &report, t0);
        check_validation(r)?;
        if let Some(f) = frame {
            let total = t0.elapsed().as_secs_f64();
            eprintln!(
                "frame {f} (t = {:.4} s): load {:.0} ms, {} {upload_ms:.0} ms, render GPU {:.1} ms, {total:.2} s in all",
                f as f32 / args.scene.fps,
                loaded.load_ms,
                if refitted {
                    "BVH refit and moved buffers"
                } else {
                    "upload and build"
                },
                gpu_ms(&report),
            );
            first_frame.get_or_insert(total);
        }
        previous = Some(gs);
    }
    if plan.frames.len() > 1 {
        let all = sequence.elapsed().as_secs_f64();
        let first = first_frame.unwrap_or(0.0);
        eprintln!(
            "{} frames in {all:.2} s: the first {first:.2} s (device, pipelines), then {:.2} s a frame",
            plan.frames.len(),
            (all - first) / (plan.frames.len() - 1) as f64
        );
    }
    Ok(())
}

/// What the options ask for, checked once before the first frame.
struct Plan {
    /// The animation frames to render (`None`: the scene as loaded).
    frames: Vec<Option<u32>>,
    integrator: Integrator,
    tile: Option<Tile>,
    denoise: Option<DenoiseOptions>,
    adaptive: Option<AdaptiveOptions>,
    time_limit: Option<Duration>,
    /// Samples per pixel (the cap, under a time limit).
    spp: u32,
    /// The --env map and its path (for the farm key).
    env: Option<Arc<EnvMap>>,
    env_name: Option<String>,
}

impl Plan {
    fn new(args: &RenderArgs) -> anyhow::Result<Plan> {
        let s = &args.scene;
        if !(s.fps.is_finite() && s.fps > 0.0) {
            anyhow::bail!("--fps {} must be a positive number", s.fps);
        }
        let frames: Vec<Option<u32>> = match (s.frame, s.frames) {
            (Some(f), _) => vec![Some(f)],
            (None, Some((a, b))) => (a..=b).map(Some).collect(),
            (None, None) => vec![None],
        };
        if s.frames.is_some()
            && !args
                .output
                .output
                .as_ref()
                .is_some_and(|o| o.to_string_lossy().contains('#'))
        {
            anyhow::bail!(
                "--frames writes one image per frame: give -o a #### pattern (e.g. -o shot_####.png)"
            );
        }
        let integrator = args.integrator.integrator_for(&s.scene);
        if integrator != Integrator::Radiosity && args.radiosity.given() {
            anyhow::bail!(
                "the radiosity options (--patch-size, --radiosity-*) need --integrator radiosity"
            );
        }
        let farm = &args.farm;
        let tile = match (&farm.tile, farm.tiles, &farm.tile_index_env) {
            (Some(t), _, _) => Some(Tile::parse(t)?),
            (None, Some(n), Some(var)) => {
                let v = std::env::var(var).map_err(|_| {
                    anyhow::anyhow!("--tile-index-env {var}: the variable is not set")
                })?;
                Some(Tile::parse(&format!("{}/{n}", v.trim()))?)
            }
            _ => None,
        };
        let denoise = args.denoise.denoise.map(|method| DenoiseOptions {
            method,
            iterations: args.denoise.denoise_iterations,
            ..Default::default()
        });
        if let Some(d) = &denoise {
            d.check()?;
        }
        let sampling = &args.sampling;
        let adaptive = sampling.adaptive.map(|threshold| AdaptiveOptions {
            threshold,
            min_spp: sampling.adaptive_min_spp,
        });
        if !args.output.exposure.is_finite() {
            anyhow::bail!("--exposure {} is not a finite number", args.output.exposure);
        }
        let time_limit = match sampling.time {
            Some(t) if !(t.is_finite() && t > 0.0) => {
                anyhow::bail!("--time {t} must be a positive number of seconds")
            }
            Some(t) => Some(Duration::from_secs_f64(t)),
            None => None,
        };
        // With a time limit and no --spp, the clock alone decides.
        let spp = sampling
            .spp
            .unwrap_or(if time_limit.is_some() { 1 << 20 } else { 16 });
        let env_path = &args.integrator.env;
        let env = match env_path {
            Some(p) => Some(Arc::new(EnvMap::load(p)?)),
            None => None,
        };
        Ok(Plan {
            frames,
            integrator,
            tile,
            denoise,
            adaptive,
            time_limit,
            spp,
            env,
            env_name: env_path.as_ref().map(|p| p.display().to_string()),
        })
    }
}

/// One frame's scene, ready to upload.
struct Frame {
    /// Flattened and meshed for radiosity where asked.
    scene: Scene,
    /// What lights the misses: --env, or the studio for an unlit scene.
    env: Option<Arc<EnvMap>>,
    height: u32,
    load_ms: f64,
}

/// Loads the scene at `frame`'s time and prepares it for the integrator.
fn load_frame(args: &RenderArgs, plan: &Plan, frame: Option<u32>) -> anyhow::Result<Frame> {
    let t0 = Instant::now();
    let s = &args.scene;
    let loaded = Scene::load_with(&s.scene, &load_options(args, frame))?;
    let load_ms = t0.elapsed().as_secs_f64() * 1e3;
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    let radiosity_on = plan.integrator == Integrator::Radiosity;
    let background = args.integrator.background;
    // Radiosity meshes every placed copy; --flatten asks for them.
    let loaded = if (args.integrator.flatten || radiosity_on) && loaded.is_instanced() {
        loaded.flattened()?
    } else {
        loaded
    };
    let loaded = if radiosity_on {
        let lit_by_environment =
            plan.env.is_some() || background.is_some_and(|b| b.max_element() > 0.0);
        radiosity_scene(&loaded, lit_by_environment)
    } else {
        loaded
    };
    if s.strict && loaded.is_empty() {
        anyhow::bail!("'{}' has no geometry to render (--strict)", s.scene);
    }
    // A scene that brings no light (most downloadable glTF models), or
    // whose only emitters light nothing else (a glowing sign, a screen),
    // would render black: light it with the built-in studio.
    let unlit = if plan.env.is_none() && background.is_none() && !radiosity_on {
        unlit_reason(&loaded)
    } else {
        None
    };
    let env = if let Some(reason) = unlit {
        eprintln!(
            "note: '{}' {reason}; lighting it with the built-in studio environment (--background 0,0,0 renders it unlit)",
            s.scene
        );
        Some(Arc::new(EnvMap::studio()))
    } else {
        plan.env.clone()
    };
    let width = args.sampling.width;
    let height = args.sampling.height.unwrap_or_else(|| {
        let aspect = loaded.camera_or_default().aspect.unwrap_or(1.0).max(1e-3);
        ((width as f32 / aspect).round() as u32).max(1)
    });
    Ok(Frame {
        scene: loaded,
        env,
        height,
        load_ms,
    })
}

/// Rays [`unlit_reason`] traces from a scene's emitters.
const REACH_RAYS: u32 = 1024;

/// Why `scene` would render black without an environment, if it would: it
/// has no lights at all, or its only lights are emissive surfaces and under
/// 1% of their power reaches a surface that does not emit (as in a glowing
/// sign on an unlit wall: a rasterising viewer's environment lights it).
pub(super) fn unlit_reason(scene: &Scene) -> Option<String> {
    if !scene.has_light() {
        return Some("has no lights".into());
    }
    let analytic_emitters = scene
        .shapes
        .iter()
        .map(|s| s.material)
        .chain(scene.planes.iter().map(|p| p.material))
        .any(|m| {
            scene
                .materials
                .get(m as usize)
                .is_some_and(|m| m.is_emissive())
        });
    if !scene.lights.is_empty() || scene.background.max_element() > 0.0 || analytic_emitters {
        return None;
    }
    let geometry = vkwave::accel::GpuGeometry::build(scene);
    let reach = vkwave::accel::reach::emitter_reach(scene, &geometry, REACH_RAYS)?;
    (reach.fraction() < 0.01).then(|| {
        format!(
            "has no lights but emissive surfaces, and {} of {} rays leaving them reach a surface that does not emit",
            reach.reached, reach.rays
        )
    })
}

/// The camera, variant and animation time a frame is loaded with.
fn load_options(args: &RenderArgs, frame: Option<u32>) -> vkwave::scene::LoadOptions {
    let s = &args.scene;
    vkwave::scene::LoadOptions {
        camera: s.camera.clone(),
        variant: s.variant.clone(),
        animation: s.animation.clone(),
        time: frame.map(|f| f as f32 / s.fps),
    }
}

/// Where a frame's image goes, in which format, shown how.
struct Outputs {
    path: PathBuf,
    format: image::ImageFormat,
    display: Display,
}

/// Names the frame's output files and checks every one can be written
/// before anything is rendered.
fn plan_outputs(args: &RenderArgs, plan: &Plan, frame: Option<u32>) -> anyhow::Result<Outputs> {
    let o = &args.output;
    let output = o.output.clone().unwrap_or_else(|| {
        let stem = Path::new(&args.scene.scene)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "render".into());
        PathBuf::from(format!("{stem}.png"))
    });
    let output = match frame {
        Some(f) => frame_path(&output, f),
        None => output,
    };
    let format = Film::check_output_path(&output)?;
    let keep_noisy = args.denoise.keep_noisy;
    if plan.tile.is_some() {
        if format != image::ImageFormat::OpenExr {
            anyhow::bail!(
                "--tile writes the tile's rows with their place in the image as EXR: use -o NAME.exr (then vkwave merge OUT.png TILES...)"
            );
        }
        if o.aov || o.cost || o.checkpoint.is_some() || keep_noisy {
            anyhow::bail!(
                "--tile does not combine with --aov, --cost, --checkpoint or --keep-noisy"
            );
        }
    }
    let mut extra = Vec::new();
    if o.aov {
        extra.extend(Film::aov_paths(&output));
    }
    if o.cost {
        extra.extend(vkwave::film::cost_paths(&output));
    }
    if keep_noisy {
        extra.push(vkwave::film::noisy_path(&output));
    }
    if let Some(a) = &plan.adaptive {
        a.check(plan.spp)?;
        extra.push(vkwave::film::spp_path(&output));
    }
    for p in &extra {
        Film::check_output_path(p)?;
    }
    Ok(Outputs {
        path: output,
        format,
        display: Display {
            tonemap: o.tonemap,
            exposure: o.exposure,
        },
    })
}

/// Opens the device the options name, with the compile progress lines.
pub(super) fn open_renderer(dev: &DeviceArgs) -> anyhow::Result<Renderer> {
    let mut r = vkwave::render::open(dev.device.as_deref(), instance_options(dev))?;
    eprintln!(
        "device: {} ({})",
        r.device.info.name,
        r.device.info.type_name()
    );
    r.set_compile_hook(report_compile);
    Ok(r)
}

/// Uploads the scene, or, for a later frame of the same scene, refits the
/// previous frame's BVH and uploads only what moved (then `true`); prints
/// the scene line.
pub(super) fn upload(
    r: &mut Renderer,
    previous: Option<GpuScene>,
    loaded: &Scene,
    accel: AccelKind,
) -> anyhow::Result<(GpuScene, bool)> {
    let refit = match previous {
        Some(mut g) => r.refit(&mut g, loaded)?.then_some(g),
        None => None,
    };
    let refitted = refit.is_some();
    let gs = match refit {
        Some(g) => g,
        None => r.upload_with(loaded, accel)?,
    };
    let a = &gs.accel;
    eprintln!(
        "scene '{}': {} triangles, {} spheres, {} lights, {} emissive triangles; {}, {:.1} MiB, built in {:.0} ms",
        gs.name,
        gs.triangle_count,
        gs.sphere_count,
        gs.light_count,
        gs.emitter_count,
        describe_accel(&gs, accel),
        a.bytes as f64 / 1048576.0,
        a.build_ms
    );
    Ok((gs, refitted))
}

/// The acceleration structure's shape, in a few words and numbers.
fn describe_accel(gs: &GpuScene, accel: AccelKind) -> String {
    let a = &gs.accel;
    match (accel, &gs.two_level) {
        (AccelKind::Bvh, Some(t)) => format!(
            "two-level BVH: {} instances of {} meshes ({} triangles placed), {} top-level and {} bottom-level nodes (top {:.0} ms, meshes {:.0} ms)",
            t.instances, t.meshes, t.placed_triangles, t.tlas_nodes, t.blas_nodes, t.tlas_ms, t.blas_ms
        ),
        (AccelKind::Bvh, None) => format!(
            "BVH {} nodes, depth {}, SAH cost {:.1}",
            a.nodes, a.max_depth, gs.bvh.sah_cost
        ),
        (AccelKind::Grid, _) => format!(
            "grid {} cells, {:.2} references per primitive",
            a.nodes,
            a.refs_per_prim()
        ),
        _ => format!(
            "{} {} nodes, {} leaves, depth {}, {:.2} references per primitive",
            accel.name(),
            a.nodes,
            a.leaves,
            a.max_depth,
            a.refs_per_prim()
        ),
    }
}

/// The library's render options for this frame.
fn render_options(args: &RenderArgs, plan: &Plan, loaded: &Frame, r: &Renderer) -> RenderOptions {
    let (s, i) = (&args.sampling, &args.integrator);
    RenderOptions {
        width: s.width,
        height: loaded.height,
        spp: plan.spp,
        seed: s.seed,
        arch: i
            .arch
            .unwrap_or_else(|| Arch::default_for(&r.device.info, plan.integrator)),
        integrator: plan.integrator,
        background: i.background,
        fog: i.fog(),
        caustics: i.caustics(s.width as u64 * loaded.height as u64),
        env: loaded.env.clone(),
        aov: args.output.aov,
        time_limit: plan.time_limit,
        checkpoint_every: args.output.checkpoint,
        max_depth: i.max_depth,
        max_batch_rows: None,
        wave_bytes: i.wave_size << 20,
        naive_appends: false,
        shadow_queue_items: None,
        clamp: s.clamp,
        denoise: plan.denoise,
        adaptive: plan.adaptive,
        upscale: s.upscale,
        guide_only: false,
        tile_rows: plan.tile.map(|t| t.rows(loaded.height)),
        first_sample: 0,
    }
}

/// Renders the frame with a progress bar (shown after half a second),
/// writing checkpoints as they come.
fn render_frame(
    r: &mut Renderer,
    gs: &GpuScene,
    opts: &RenderOptions,
    out: &Outputs,
) -> anyhow::Result<RenderReport> {
    let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden());
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {wide_bar} {msg} (eta {eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let started = Instant::now();
    let mut shown = false;
    let mut checkpoint_error = None;
    let report = r.render(gs, opts, &mut |p| {
        match opts.time_limit {
            Some(limit) => {
                bar.set_length(limit.as_millis() as u64);
                bar.set_position(p.elapsed.as_millis() as u64);
            }
            None => {
                bar.set_length(p.passes_total);
                bar.set_position(p.passes);
            }
        }
        let mrays = p.rays as f64 / p.elapsed.as_secs_f64().max(1e-9) / 1e6;
        let batch = if p.batches > 1 {
            format!(" (batch {}/{})", p.batch + 1, p.batches)
        } else {
            String::new()
        };
        bar.set_message(format!("{} spp{batch}, {mrays:.2} Mrays/s", p.samples));
        if let Some(film) = p.snapshot {
            if let Err(e) = film.write_with(&out.path, &out.display) {
                checkpoint_error.get_or_insert(e);
            }
        }
        if !shown && started.elapsed() > Duration::from_millis(500) {
            bar.set_draw_target(ProgressDrawTarget::stderr());
            shown = true;
        }
    })?;
    bar.finish_and_clear();
    if let Some(e) = checkpoint_error {
        return Err(e).context("writing a checkpoint");
    }
    Ok(report)
}

/// Writes the image (denoised where asked, with the raw one beside it on
/// --keep-noisy), the AOVs and the spp map.
fn write_images(
    args: &RenderArgs,
    plan: &Plan,
    loaded: &Frame,
    out: &Outputs,
    opts: &RenderOptions,
    report: &RenderReport,
) -> anyhow::Result<()> {
    let output = &out.path;
    let image = match &report.denoised {
        Some(clean) => {
            if args.denoise.keep_noisy {
                let noisy = vkwave::film::noisy_path(output);
                report
                    .film
                    .write(&noisy)
                    .with_context(|| format!("writing {}", noisy.display()))?;
                eprintln!("wrote the raw image {}", noisy.display());
            }
            clean
        }
        None => &report.film,
    };
    if out.format == image::ImageFormat::OpenExr {
        write_exr(args, plan, loaded, out, opts, image)?;
    } else {
        image
            .write_with(output, &out.display)
            .with_context(|| format!("writing {}", output.display()))?;
    }
    if let Some(aovs) = &report.aov {
        report.film.write_aovs(aovs, output)?;
        let paths: Vec<String> = Film::aov_paths(output)
            .iter()
            .map(|p| p.display().to_string())
            .collect();
        eprintln!("wrote AOVs {}", paths.join(", "));
    }
    if plan.adaptive.is_some() {
        let map = report.film.write_spp(output)?;
        eprintln!("wrote the spp map {}", map.display());
    }
    Ok(())
}

/// Writes an EXR with what `vkwave merge` checks (farm.rs): how it was
/// made, which rows it holds, the samples its pixels took.
fn write_exr(
    args: &RenderArgs,
    plan: &Plan,
    loaded: &Frame,
    out: &Outputs,
    opts: &RenderOptions,
    film: &Film,
) -> anyhow::Result<()> {
    let (i, s) = (&args.integrator, &args.sampling);
    let (width, height) = (opts.width, opts.height);
    let key = vkwave::farm::render_key(
        &loaded.scene,
        &format!(
            "{} {} depth {} {width}x{height} background {:?} env {:?} clamp {:?} accel {} camera {:?} variant {:?} radiosity {:?} denoise {:?} adaptive {:?} upscale {:?}",
            plan.integrator.name(),
            opts.arch.name(),
            i.max_depth,
            i.background,
            plan.env_name,
            s.clamp,
            i.accel.name(),
            args.scene.camera,
            args.scene.variant,
            args.radiosity,
            opts.denoise,
            opts.adaptive,
            s.upscale,
        ),
    );
    let (first, rows) = rendered_rows(opts);
    let spp = tile_spp(film, opts);
    let meta = vkwave::farm::RenderMeta {
        width,
        height,
        first_row: first,
        rows,
        tile: plan.tile.unwrap_or(Tile { index: 0, count: 1 }),
        seed: s.seed,
        spp_min: spp.clone().min().unwrap_or(0),
        spp_max: spp.max().unwrap_or(0),
        key,
        seeds: vec![s.seed],
    };
    vkwave::farm::write_exr(&out.path, film, &meta)
        .with_context(|| format!("writing {}", out.path.display()))
}

/// Writes the camera rays' traversal-cost heatmap (--cost).
fn write_cost(
    r: &mut Renderer,
    gs: &GpuScene,
    output: &Path,
    width: u32,
    height: u32,
) -> anyhow::Result<()> {
    let c = r.traversal_cost(gs, width, height)?;
    let max = vkwave::film::write_cost(output, width, height, &c)?;
    let n = c.len().max(1) as f64;
    let [exr, png] = vkwave::film::cost_paths(output);
    eprintln!(
        "wrote cost heatmap {}, {} (camera rays: {:.2} nodes and {:.2} primitives per ray on average; white = {} at the 99th percentile)",
        exr.display(),
        png.display(),
        c.iter().map(|c| c.nodes as f64).sum::<f64>() / n,
        c.iter().map(|c| c.prims as f64).sum::<f64>() / n,
        max
    );
    Ok(())
}

/// The GPU time of every pass of the render, ms.
fn gpu_ms(report: &RenderReport) -> f64 {
    report.gpu_ns_all() / 1e6
}

/// The first row and the row count the render made: the tile's, or all.
fn rendered_rows(opts: &RenderOptions) -> (u32, u32) {
    opts.tile_rows.unwrap_or((0, opts.height))
}

/// The samples each pixel of the rendered rows took.
fn tile_spp<'a>(film: &'a Film, opts: &RenderOptions) -> impl Iterator<Item = u32> + Clone + 'a {
    let (first, rows) = rendered_rows(opts);
    let w = opts.width as usize;
    film.pixels[first as usize * w..(first + rows) as usize * w]
        .iter()
        .map(|p| p[3] as u32)
}

/// The lines that say what was rendered: rays, samples, times, and what
/// adaptive sampling, upscaling and denoising did.
fn summarise(
    args: &RenderArgs,
    plan: &Plan,
    out: &Outputs,
    opts: &RenderOptions,
    report: &RenderReport,
    t0: Instant,
) {
    let (width, height) = (opts.width, opts.height);
    // The fewest samples a rendered pixel took (a tile's rows only).
    let taken = tile_spp(&report.film, opts).min().unwrap_or(0);
    eprintln!(
        "wrote {} ({}x{}, {} spp, {} {}, max depth {}): {} primary + {} shadow + {} reflected + {} refracted rays, GPU {:.1} ms, {} batch(es), total {:.2} s",
        out.path.display(),
        width,
        height,
        taken,
        plan.integrator.name(),
        opts.arch.name(),
        opts.max_depth,
        report.primary_rays,
        report.shadow_rays,
        report.reflect_rays,
        report.refract_rays,
        gpu_ms(report),
        report.batches,
        t0.elapsed().as_secs_f64()
    );
    if let Some(a) = &plan.adaptive {
        let mean = report.film.mean_spp();
        let most = report.film.spp_map().into_iter().max().unwrap_or(0);
        // Under --time, --spp is only a cap: compare with what the
        // busiest pixel took.
        let (base, of) = if plan.time_limit.is_some() {
            (most, "the most any pixel took")
        } else {
            (plan.spp, "--spp")
        };
        eprintln!(
            "adaptive (relative error {}, at least {} spp): {:.1} spp on average, at most {most}; {:.0} % of {base} spp ({of})",
            a.threshold,
            a.min_spp(plan.spp),
            mean,
            100.0 * mean / base.max(1) as f64
        );
    }
    if let Some(c) = &opts.caustics {
        eprintln!(
            "caustic photons: {} a pass, {} stored in all{}; GPU {:.1} ms of the total to trace them",
            c.photons,
            report.photons_stored,
            if report.photons_lost > 0 {
                format!(
                    ", {} LOST (the records were full: their caustics are darker)",
                    report.photons_lost
                )
            } else {
                String::new()
            },
            report.gpu_ns(&[vkwave::render::PHOTON_PASS]) / 1e6
        );
    }
    if let Some(f) = opts.upscale {
        let guide: f64 = report
            .pass_times
            .iter()
            .filter(|p| p.name.starts_with(vkwave::render::GUIDE_PREFIX))
            .map(|p| p.ns)
            .sum();
        eprintln!(
            "upscaled x{f}: paths at {}x{}; GPU {:.1} ms for the full-resolution guide pass, {:.1} ms to upscale",
            width / f,
            height / f,
            guide / 1e6,
            report.gpu_ns(&[vkwave::render::UPSCALE_PASS]) / 1e6
        );
    }
    if report.denoised.is_some() {
        let ms = report.gpu_ns(&vkwave::render::DENOISE_PASSES) / 1e6
            + report.gpu_ns(&vkwave::render::NEURAL_PASSES) / 1e6;
        match args.denoise.denoise {
            Some(DenoiseMethod::Neural) => {
                eprintln!("denoised (neural): GPU {ms:.1} ms of the total")
            }
            _ => eprintln!(
                "denoised ({} a-trous levels): GPU {ms:.1} ms of the total",
                args.denoise.denoise_iterations
            ),
        }
    }
    if report.nan_samples > 0 {
        eprintln!(
            "warning: {} NaN/inf samples were dropped",
            report.nan_samples
        );
    }
}
/// `A..B` for --frames (both included, A <= B).
pub(super) fn parse_frames(s: &str) -> Result<(u32, u32), String> {
    let (a, b) = s
        .split_once("..")
        .ok_or_else(|| format!("'{s}' is not a range A..B"))?;
    let a: u32 = a
        .trim()
        .parse()
        .map_err(|_| format!("'{a}' is not a frame number"))?;
    let b: u32 = b
        .trim()
        .parse()
        .map_err(|_| format!("'{b}' is not a frame number"))?;
    if b < a {
        return Err(format!("{a}..{b} is empty (B must be at least A)"));
    }
    Ok((a, b))
}

/// `pattern` with its last run of '#' in the file name replaced by `frame`,
/// zero-padded to the run's length (shot_####.png, 7: shot_0007.png).
pub(super) fn frame_path(pattern: &Path, frame: u32) -> PathBuf {
    let name = pattern
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let Some(end) = name.rfind('#') else {
        return pattern.to_path_buf();
    };
    let start = name[..=end].trim_end_matches('#').len();
    let width = end + 1 - start;
    let named = format!("{}{frame:0width$}{}", &name[..start], &name[end + 1..]);
    pattern.with_file_name(named)
}
