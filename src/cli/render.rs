//! `vkwave render`: its options and the command.

use super::*;

#[derive(clap::Args)]
/// Every option of `vkwave render`.
pub(super) struct RenderArgs {
    /// Built-in scene name (see `vkwave scenes`) or a .gltf / .glb / .toml path.
    pub(super) scene: String,
    /// Output file; `.png` or `.exr`. Default: <scene>.png
    #[arg(short, long)]
    output: Option<PathBuf>,
    #[arg(long, default_value_t = 512)]
    width: u32,
    /// Default: from the width and the camera's aspect ratio.
    #[arg(long)]
    height: Option<u32>,
    /// Samples per pixel (default 16; with --time, the most a pixel gets,
    /// default unlimited).
    #[arg(long)]
    spp: Option<u32>,
    /// Render progressively for this many seconds, then write the image.
    #[arg(long)]
    time: Option<f64>,
    /// Write the image so far every N samples (to the output file).
    #[arg(long, value_name = "N")]
    checkpoint: Option<u32>,
    /// Seed of the random sequence; the same seed gives the same image on
    /// both architectures.
    #[arg(long, default_value_t = 0)]
    seed: u32,
    /// Render architecture. Default: the faster one on the device (see docs/architecture.md).
    #[arg(long, value_enum)]
    arch: Option<Arch>,
    /// Integrator. Default: path for glTF files, whitted otherwise.
    #[arg(long, value_enum)]
    integrator: Option<Integrator>,
    /// Acceleration structure the rays traverse (the same image from
    /// each; see docs/acceleration.md).
    #[arg(long, value_enum, default_value_t = AccelKind::Bvh)]
    accel: AccelKind,
    /// Store every instance's triangles separately (one single-level
    /// structure) instead of each mesh once under a two-level BVH: for
    /// comparison; refused when the copies would not fit.
    #[arg(long)]
    flatten: bool,
    /// Background radiance of rays that miss, linear R,G,B (overrides the
    /// scene's; default black for glTF). The path tracer samples it as a
    /// light.
    #[arg(long, value_parser = parse_rgb)]
    background: Option<glam::Vec3>,
    /// Equirectangular environment map (.hdr or .exr, linear radiance,
    /// +y up, centre column looking down -z); the path tracer
    /// importance-samples it.
    #[arg(long)]
    env: Option<PathBuf>,
    /// Ray tree depth: 1 is direct light only; Whitted: each glass hit
    /// branches into a reflected and a refracted ray; path: the longest
    /// path before the last light sample.
    #[arg(long, default_value_t = vkwave::render::DEFAULT_MAX_DEPTH)]
    max_depth: u32,
    /// Wavefront memory budget for queues and per-pixel buffers, MiB.
    #[arg(long, default_value_t = vkwave::render::DEFAULT_WAVE_MIB)]
    wave_size: u64,
    /// PNG tonemapper (EXR output stays linear).
    #[arg(long, value_enum, default_value_t = Tonemap::Clamp)]
    tonemap: Tonemap,
    /// PNG exposure in stops: radiance is scaled by 2^EXPOSURE.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    exposure: f32,
    /// Also write first-hit AOVs as linear EXR next to the output:
    /// <stem>.albedo.exr, <stem>.normal.exr, <stem>.depth.exr (through
    /// perfect mirrors and smooth glass: what they show).
    #[arg(long)]
    aov: bool,
    /// Denoise the image on the device before writing it (an edge-avoiding
    /// a-trous filter guided by the AOVs and a per-pixel variance; see
    /// docs/denoising.md). Checkpoints stay raw.
    #[arg(long)]
    denoise: bool,
    /// Clamp each sample's radiance to at most L in its largest channel
    /// (hue kept): removes fireflies, but loses energy (biased). Off by
    /// default.
    #[arg(long, value_name = "L")]
    clamp: Option<f32>,
    /// Adaptive sampling: a pixel stops taking samples (--spp is then the
    /// most it gets) once the standard error of its mean luminance,
    /// relative to the mean, is under REL_ERROR for it and its
    /// neighbours (0.05: 5 %). Writes the spp map as <stem>.spp.exr.
    #[arg(long, value_name = "REL_ERROR", allow_negative_numbers = true)]
    adaptive: Option<f32>,
    /// With --adaptive: samples every pixel takes before the first check
    /// (default: the square root of --spp, at least 2 and at most 32).
    #[arg(long, value_name = "N", requires = "adaptive")]
    adaptive_min_spp: Option<u32>,
    /// Guided upscaling: trace the paths at 1/F of the width and height
    /// (F = 2 or 4), camera rays at full resolution for the albedo,
    /// normal and depth guides, and rebuild the full image by
    /// joint-bilateral upsampling of the illumination (docs/denoising.md: Guided
    /// upscaling). With --denoise, the small image is denoised first.
    #[arg(long, value_name = "F")]
    upscale: Option<u32>,
    /// With --denoise, also write the raw image as <stem>.noisy.exr.
    #[arg(long, requires = "denoise")]
    keep_noisy: bool,
    /// With --denoise: a-trous levels (taps 1, 2, 4, .. pixels apart).
    #[arg(long, default_value_t = DenoiseOptions::default().iterations, requires = "denoise")]
    denoise_iterations: u32,
    /// Which of a glTF file's cameras to render through: its index in the
    /// file's cameras, or its name (default: the first a node uses).
    #[arg(long)]
    camera: Option<String>,
    /// Which KHR_materials_variants variant of a glTF file to render: its
    /// name or index (default: the file's default materials).
    #[arg(long)]
    variant: Option<String>,
    /// Refuse a scene with no geometry (a valid glTF may have none; it
    /// renders the background with a warning otherwise).
    #[arg(long)]
    strict: bool,
    /// Also write the traversal-cost heatmap of the camera rays at the
    /// pixel centres: <stem>.cost.exr (nodes fetched, primitives tested,
    /// their sum) and <stem>.cost.png (false colour).
    #[arg(long)]
    cost: bool,
    /// Which of a glTF file's animations --frame and --frames play: its
    /// index or name (default: the first).
    #[arg(long, value_name = "N|NAME")]
    animation: Option<String>,
    /// Render the animation at time N / --fps.
    #[arg(long, value_name = "N", conflicts_with = "frames")]
    frame: Option<u32>,
    /// Render frames A to B (both included) in one process, reusing the
    /// device and the pipelines; -o must hold a #### pattern (the frame
    /// number, zero-padded to the #s).
    #[arg(long, value_name = "A..B", value_parser = parse_frames)]
    frames: Option<(u32, u32)>,
    /// Frames per second of --frame and --frames.
    #[arg(long, default_value_t = 24.0)]
    fps: f32,
    /// Render only tile I of N (row bands, I from 0): writes an EXR of the
    /// tile's rows, placed in the whole image, with what `vkwave merge`
    /// checks. Its pixels are bit-identical to a whole render's.
    #[arg(long, value_name = "I/N", conflicts_with = "tiles")]
    tile: Option<String>,
    /// With --tile-index-env: the number of tiles.
    #[arg(long, value_name = "N", requires = "tile_index_env")]
    tiles: Option<u32>,
    /// With --tiles N: read the tile index from this environment
    /// variable (JOB_COMPLETION_INDEX, SLURM_ARRAY_TASK_ID).
    #[arg(long, value_name = "VAR", requires = "tiles")]
    tile_index_env: Option<String>,
    #[command(flatten)]
    radiosity: RadiosityArgs,
    #[command(flatten)]
    dev: DeviceArgs,
}

/// `vkwave render`: plan the outputs, load, render every frame, write, report.
pub(super) fn run(args: RenderArgs) -> anyhow::Result<()> {
    let RenderArgs {
        scene,
        output,
        width,
        height,
        spp,
        time,
        checkpoint,
        seed,
        arch,
        integrator,
        accel,
        flatten,
        background,
        env,
        max_depth,
        wave_size,
        tonemap,
        exposure,
        aov,
        denoise,
        clamp,
        adaptive,
        adaptive_min_spp,
        upscale,
        keep_noisy,
        denoise_iterations,
        camera,
        variant,
        strict,
        cost,
        animation,
        frame,
        frames,
        fps,
        tile,
        tiles,
        tile_index_env,
        radiosity,
        dev,
    } = args;
    if !(fps.is_finite() && fps > 0.0) {
        anyhow::bail!("--fps {fps} must be a positive number");
    }
    let frame_list: Vec<Option<u32>> = match (frame, frames) {
        (Some(f), _) => vec![Some(f)],
        (None, Some((a, b))) => (a..=b).map(Some).collect(),
        (None, None) => vec![None],
    };
    if frames.is_some()
        && !output
            .as_ref()
            .is_some_and(|o| o.to_string_lossy().contains('#'))
    {
        anyhow::bail!(
            "--frames writes one image per frame: give -o a #### pattern (e.g. -o shot_####.png)"
        );
    }
    let mut renderer: Option<vkwave::render::Renderer> = None;
    let mut previous: Option<vkwave::render::GpuScene> = None;
    let sequence = Instant::now();
    let mut first_frame = None;
    let tile = match (tile, tiles, tile_index_env) {
        (Some(t), _, _) => Some(vkwave::farm::Tile::parse(&t)?),
        (None, Some(n), Some(var)) => {
            let v = std::env::var(&var)
                .map_err(|_| anyhow::anyhow!("--tile-index-env {var}: the variable is not set"))?;
            Some(vkwave::farm::Tile::parse(&format!("{}/{n}", v.trim()))?)
        }
        _ => None,
    };
    let denoise = denoise.then_some(DenoiseOptions {
        iterations: denoise_iterations,
        ..Default::default()
    });
    if let Some(d) = &denoise {
        d.check()?;
    }
    let adaptive = adaptive.map(|threshold| vkwave::render::AdaptiveOptions {
        threshold,
        min_spp: adaptive_min_spp,
    });
    if !exposure.is_finite() {
        anyhow::bail!("--exposure {exposure} is not a finite number");
    }
    let time_limit = match time {
        Some(t) if !(t.is_finite() && t > 0.0) => {
            anyhow::bail!("--time {t} must be a positive number of seconds")
        }
        Some(t) => Some(Duration::from_secs_f64(t)),
        None => None,
    };
    // With a time limit and no --spp, the clock alone decides.
    let spp = spp.unwrap_or(if time_limit.is_some() { 1 << 20 } else { 16 });
    let env_name = env.as_ref().map(|p| p.display().to_string());
    let env = match env {
        Some(p) => Some(std::sync::Arc::new(vkwave::scene::env::EnvMap::load(&p)?)),
        None => None,
    };
    for frame in frame_list.iter().copied() {
        let t0 = Instant::now();
        let load_opts = vkwave::scene::LoadOptions {
            camera: camera.clone(),
            variant: variant.clone(),
            animation: animation.clone(),
            time: frame.map(|f| f as f32 / fps),
        };
        let loaded = Scene::load_with(&scene, &load_opts)?;
        let load_ms = t0.elapsed().as_secs_f64() * 1e3;
        for w in &loaded.warnings {
            eprintln!("warning: {w}");
        }
        let is_gltf = scene.ends_with(".gltf") || scene.ends_with(".glb");
        let integrator = integrator.unwrap_or(if is_gltf {
            Integrator::Path
        } else {
            Integrator::Whitted
        });
        let radiosity_on = integrator == Integrator::Radiosity;
        if !radiosity_on && radiosity.given() {
            anyhow::bail!(
                "the radiosity options (--patch-size, --radiosity-*) need --integrator radiosity"
            );
        }
        // Radiosity meshes every placed copy; --flatten asks for them.
        let loaded = if (flatten || radiosity_on) && loaded.is_instanced() {
            loaded.flattened()?
        } else {
            loaded
        };
        let loaded = if radiosity_on {
            radiosity_scene(
                &loaded,
                env.is_some() || background.is_some_and(|b| b.max_element() > 0.0),
            )
        } else {
            loaded
        };
        if strict && loaded.is_empty() {
            anyhow::bail!("'{scene}' has no geometry to render (--strict)");
        }
        // A scene that brings no light (most downloadable glTF models)
        // would render black: light it with the built-in studio.
        let env = if env.is_none() && background.is_none() && !loaded.has_light() && !radiosity_on {
            eprintln!(
            "note: '{scene}' has no lights; lighting it with the built-in studio environment (--background 0,0,0 renders it unlit)"
        );
            Some(std::sync::Arc::new(vkwave::scene::env::EnvMap::studio()))
        } else {
            env.clone()
        };
        let camera = loaded.camera_or_default();
        let height = height.unwrap_or_else(|| {
            let aspect = camera.aspect.unwrap_or(1.0).max(1e-3);
            ((width as f32 / aspect).round() as u32).max(1)
        });
        let output = output.clone().unwrap_or_else(|| {
            let stem = std::path::Path::new(&scene)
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
        if tile.is_some() {
            if format != image::ImageFormat::OpenExr {
                anyhow::bail!(
                "--tile writes the tile's rows with their place in the image as EXR: use -o NAME.exr (then vkwave merge OUT.png TILES...)"
            );
            }
            if aov || cost || checkpoint.is_some() || keep_noisy {
                anyhow::bail!(
                    "--tile does not combine with --aov, --cost, --checkpoint or --keep-noisy"
                );
            }
        }
        if aov {
            for p in Film::aov_paths(&output) {
                Film::check_output_path(&p)?;
            }
        }
        if cost {
            for p in vkwave::film::cost_paths(&output) {
                Film::check_output_path(&p)?;
            }
        }
        if keep_noisy {
            Film::check_output_path(&vkwave::film::noisy_path(&output))?;
        }
        if let Some(a) = &adaptive {
            a.check(spp)?;
            Film::check_output_path(&vkwave::film::spp_path(&output))?;
        }
        if renderer.is_none() {
            let r = vkwave::render::open(dev.device.as_deref(), instance_options(&dev))?;
            eprintln!(
                "device: {} ({})",
                r.device.info.name,
                r.device.info.type_name()
            );
            renderer = Some(r);
            renderer
                .as_mut()
                .expect("set above")
                .set_compile_hook(report_compile);
        }
        let r = renderer.as_mut().expect("opened above");
        let upload_start = Instant::now();
        // A later frame of the same scene: the BVH refitted, only
        // what moved uploaded again.
        let refit = match previous.take() {
            Some(mut g) => r.refit(&mut g, &loaded)?.then_some(g),
            None => None,
        };
        let refitted = refit.is_some();
        let mut gs = match refit {
            Some(g) => g,
            None => r.upload_with(&loaded, accel)?,
        };
        let upload_ms = upload_start.elapsed().as_secs_f64() * 1e3;
        let a = &gs.accel;
        let shape = match (accel, &gs.two_level) {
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
        };
        eprintln!(
        "scene '{}': {} triangles, {} spheres, {} lights, {} emissive triangles; {shape}, {:.1} MiB, built in {:.0} ms",
        gs.name,
        gs.triangle_count,
        gs.sphere_count,
        gs.light_count,
        gs.emitter_count,
        a.bytes as f64 / 1048576.0,
        a.build_ms
    );
        if radiosity_on {
            solve_radiosity(r, &mut gs, &loaded, &radiosity, seed)?;
        }
        let arch = arch.unwrap_or_else(|| Arch::default_for(&r.device.info, integrator));
        let opts = RenderOptions {
            width,
            height,
            spp,
            seed,
            arch,
            integrator,
            background,
            env,
            aov,
            time_limit,
            checkpoint_every: checkpoint,
            max_depth,
            max_batch_rows: None,
            wave_bytes: wave_size << 20,
            naive_appends: false,
            shadow_queue_items: None,
            clamp,
            denoise,
            adaptive,
            upscale,
            guide_only: false,
            tile_rows: tile.map(|t| t.rows(height)),
        };
        let display = Display { tonemap, exposure };
        // An EXR records how it was made, for `vkwave merge` (farm.rs).
        let key = (format == image::ImageFormat::OpenExr).then(|| {
        vkwave::farm::render_key(
            &loaded,
            &format!(
                "{} {} depth {max_depth} {width}x{height} background {background:?} env {env_name:?} clamp {clamp:?} accel {} camera {:?} variant {:?} radiosity {radiosity:?} denoise {:?} adaptive {:?} upscale {upscale:?}",
                integrator.name(),
                arch.name(),
                accel.name(),
                load_opts.camera,
                load_opts.variant,
                opts.denoise,
                opts.adaptive
            ),
        )
    });
        let write_output = |film: &Film| -> anyhow::Result<()> {
            let Some(key) = &key else {
                return film
                    .write_with(&output, &display)
                    .with_context(|| format!("writing {}", output.display()));
            };
            let (first, rows) = opts.tile_rows.unwrap_or((0, height));
            let w = width as usize;
            let spp = film.pixels[first as usize * w..(first + rows) as usize * w]
                .iter()
                .map(|p| p[3] as u32);
            let meta = vkwave::farm::RenderMeta {
                width,
                height,
                first_row: first,
                rows,
                tile: tile.unwrap_or(vkwave::farm::Tile { index: 0, count: 1 }),
                seed,
                spp_min: spp.clone().min().unwrap_or(0),
                spp_max: spp.max().unwrap_or(0),
                key: key.clone(),
                seeds: vec![seed],
            };
            vkwave::farm::write_exr(&output, film, &meta)
                .with_context(|| format!("writing {}", output.display()))
        };
        let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden());
        bar.set_style(
            ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {wide_bar} {msg} (eta {eta})",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        let started = Instant::now();
        let mut shown = false;
        let mut checkpoint_error = None;
        let report = r.render(&gs, &opts, &mut |p| {
            match time_limit {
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
                if let Err(e) = film.write_with(&output, &display) {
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
        if let Some(clean) = &report.denoised {
            if keep_noisy {
                let noisy = vkwave::film::noisy_path(&output);
                report
                    .film
                    .write(&noisy)
                    .with_context(|| format!("writing {}", noisy.display()))?;
                eprintln!("wrote the raw image {}", noisy.display());
            }
            write_output(clean)?;
        } else {
            write_output(&report.film)?;
        }
        if let Some(aovs) = &report.aov {
            report.film.write_aovs(aovs, &output)?;
            let [a, n, d] = Film::aov_paths(&output);
            eprintln!(
                "wrote AOVs {}, {}, {}",
                a.display(),
                n.display(),
                d.display()
            );
        }
        if adaptive.is_some() {
            let map = report.film.write_spp(&output)?;
            eprintln!("wrote the spp map {}", map.display());
        }
        if cost {
            let c = r.traversal_cost(&gs, width, height)?;
            let max = vkwave::film::write_cost(&output, width, height, &c)?;
            let n = c.len().max(1) as f64;
            let [exr, png] = vkwave::film::cost_paths(&output);
            eprintln!(
            "wrote cost heatmap {}, {} (camera rays: {:.2} nodes and {:.2} primitives per ray on average; white = {} at the 99th percentile)",
            exr.display(),
            png.display(),
            c.iter().map(|c| c.nodes as f64).sum::<f64>() / n,
            c.iter().map(|c| c.prims as f64).sum::<f64>() / n,
            max
        );
        }
        let gpu_ms: f64 = report.pass_times.iter().map(|p| p.ns).sum::<f64>() / 1e6;
        // The fewest samples a rendered pixel took (a tile's rows only).
        let (first, rows) = opts.tile_rows.unwrap_or((0, height));
        let taken = report.film.pixels[(first * width) as usize..((first + rows) * width) as usize]
            .iter()
            .map(|p| p[3] as u32)
            .min()
            .unwrap_or(0);
        eprintln!(
        "wrote {} ({}x{}, {} spp, {} {}, max depth {}): {} primary + {} shadow + {} reflected + {} refracted rays, GPU {:.1} ms, {} batch(es), total {:.2} s",
        output.display(),
        width,
        height,
        taken,
        integrator.name(),
        arch.name(),
        max_depth,
        report.primary_rays,
        report.shadow_rays,
        report.reflect_rays,
        report.refract_rays,
        gpu_ms,
        report.batches,
        t0.elapsed().as_secs_f64()
    );
        if let Some(a) = &adaptive {
            let mean = report.film.mean_spp();
            let most = report.film.spp_map().into_iter().max().unwrap_or(0);
            // Under --time, --spp is only a cap: compare with what the
            // busiest pixel took.
            let (base, of) = if time_limit.is_some() {
                (most, "the most any pixel took")
            } else {
                (spp, "--spp")
            };
            eprintln!(
            "adaptive (relative error {}, at least {} spp): {:.1} spp on average, at most {most}; {:.0} % of {base} spp ({of})",
            a.threshold,
            a.min_spp(spp),
            mean,
            100.0 * mean / base.max(1) as f64
        );
        }
        if let Some(f) = upscale {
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
            eprintln!(
                "denoised ({} a-trous levels): GPU {:.1} ms of the total",
                denoise_iterations,
                report.gpu_ns(&vkwave::render::DENOISE_PASSES) / 1e6
            );
        }
        if report.nan_samples > 0 {
            eprintln!(
                "warning: {} NaN/inf samples were dropped",
                report.nan_samples
            );
        }
        check_validation(r)?;
        if let Some(f) = frame {
            let total = t0.elapsed().as_secs_f64();
            eprintln!(
            "frame {f} (t = {:.4} s): load {load_ms:.0} ms, {} {:.0} ms, render GPU {gpu_ms:.1} ms, {total:.2} s in all",
                f as f32 / fps,
                if refitted {
                    "BVH refit and moved buffers"
                } else {
                    "upload and build"
                },
            upload_ms
        );
            first_frame.get_or_insert(total);
        }
        previous = Some(gs);
    }
    if frame_list.len() > 1 {
        let all = sequence.elapsed().as_secs_f64();
        let first = first_frame.unwrap_or(0.0);
        eprintln!(
            "{} frames in {all:.2} s: the first {first:.2} s (device, pipelines), then {:.2} s a frame",
            frame_list.len(),
            (all - first) / (frame_list.len() - 1) as f64
        );
    }
    Ok(())
}

/// The radiosity integrator's options.
#[derive(clap::Args, Clone, Debug, Default)]
pub(super) struct RadiosityArgs {
    /// Radiosity: the largest element edge in scene units (default: 1/24 of
    /// the scene's diagonal); shooting patches are 4 x 4 elements.
    #[arg(long, value_name = "SIZE")]
    patch_size: Option<f32>,
    /// Radiosity: stop when the unshot power is below this fraction of the
    /// emitted.
    #[arg(long, value_name = "FRACTION")]
    radiosity_epsilon: Option<f32>,
    /// Radiosity: stop after this many shots.
    #[arg(long, value_name = "N")]
    radiosity_iterations: Option<u32>,
    /// Radiosity: visibility rays per receiver and shooter (a square: 1, 4,
    /// 9, 16 ...; stratified over the shooter).
    #[arg(long, value_name = "N")]
    radiosity_rays: Option<u32>,
    /// Radiosity: show each element's own value (the mesh made visible)
    /// instead of Gouraud interpolation.
    #[arg(long)]
    radiosity_flat: bool,
    /// Radiosity: leave out the ambient term (the estimate of the light not
    /// yet shot that an unconverged solution is shown with).
    #[arg(long)]
    no_ambient: bool,
    /// Radiosity: write the solution to FILE (load it with --radiosity-load
    /// to render other views of the same scene without solving again).
    #[arg(long, value_name = "FILE")]
    radiosity_save: Option<PathBuf>,
    /// Radiosity: show a saved solution instead of solving.
    #[arg(long, value_name = "FILE", conflicts_with = "radiosity_save")]
    radiosity_load: Option<PathBuf>,
}

impl RadiosityArgs {
    fn given(&self) -> bool {
        self.patch_size.is_some()
            || self.radiosity_epsilon.is_some()
            || self.radiosity_iterations.is_some()
            || self.radiosity_rays.is_some()
            || self.radiosity_flat
            || self.no_ambient
            || self.radiosity_save.is_some()
            || self.radiosity_load.is_some()
    }
}

/// The scene radiosity meshes: analytic shapes tessellated, and what it
/// leaves out said.
pub(super) fn radiosity_scene(scene: &Scene, lit_by_environment: bool) -> Scene {
    let prepared = vkwave::radiosity::prepare(scene);
    for w in &prepared.warnings[scene.warnings.len()..] {
        eprintln!("warning: {w}");
    }
    if lit_by_environment {
        eprintln!(
            "warning: radiosity does not shoot from the environment or background: camera rays that miss see it, surfaces are not lit by it"
        );
    }
    if !prepared.has_light() {
        eprintln!(
            "warning: '{}' has no lights or emissive surfaces: its radiosity is black",
            scene.name
        );
    }
    prepared
}

/// Solves (or loads) the scene's radiosity and attaches it for display.
pub(super) fn solve_radiosity(
    r: &mut vkwave::render::Renderer,
    gs: &mut vkwave::render::GpuScene,
    scene: &Scene,
    args: &RadiosityArgs,
    seed: u32,
) -> anyhow::Result<()> {
    use vkwave::radiosity::{RadiosityMesh, RadiosityOptions, RadiositySolution};
    let patch_size = match (&args.radiosity_load, args.patch_size) {
        (Some(path), given) => {
            let saved = RadiositySolution::saved_patch_size(path)?;
            if given.is_some_and(|g| g != saved) {
                anyhow::bail!(
                    "{} was solved with --patch-size {saved}; leave --patch-size out to load it",
                    path.display()
                );
            }
            saved
        }
        (None, Some(p)) => p,
        (None, None) => vkwave::radiosity::default_patch_size(scene),
    };
    let mesh = RadiosityMesh::build(scene, patch_size)?;
    for w in &mesh.warnings {
        eprintln!("warning: {w}");
    }
    eprintln!(
        "radiosity: {} elements in {} shooting patches (patch size {:.4}), {} welded vertices",
        mesh.elements.len(),
        mesh.shooters.len(),
        patch_size,
        mesh.vertex_count
    );
    let solution = match &args.radiosity_load {
        Some(path) => {
            let s = RadiositySolution::load(&mesh, path)?;
            eprintln!(
                "radiosity: loaded {} ({} shots, unshot {:.2} % of the emitted power)",
                path.display(),
                s.iterations,
                100.0 * s.unshot_fraction(&mesh)
            );
            s
        }
        None => {
            let d = RadiosityOptions::default();
            let opts = RadiosityOptions {
                patch_size: Some(patch_size),
                epsilon: args.radiosity_epsilon.unwrap_or(d.epsilon),
                max_iterations: args.radiosity_iterations.unwrap_or(d.max_iterations),
                rays: args.radiosity_rays.unwrap_or(d.rays),
                seed,
                ..d
            };
            let bar = ProgressBar::new(1000);
            bar.set_style(
                ProgressStyle::with_template("{spinner} [{elapsed_precise}] {wide_bar} {msg}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            let s = r.solve_radiosity(gs, &mesh, &opts, &mut |p| {
                // Progress on a log scale from all unshot to epsilon.
                let goal = (p.epsilon as f64).max(1e-9).ln();
                let at = p.unshot_fraction.max(1e-12).ln();
                bar.set_position(((at / goal).clamp(0.0, 1.0) * 1000.0) as u64);
                bar.set_message(format!(
                    "radiosity: {} shots, unshot {:.2} % (goal {:.2} %)",
                    p.iterations,
                    100.0 * p.unshot_fraction,
                    100.0 * p.epsilon
                ));
            })?;
            bar.finish_and_clear();
            let ledger = s.ledger(&mesh);
            eprintln!(
                "radiosity: {} shots, unshot {:.2} % of the emitted power; GPU {:.1} ms, {:.2} M form-factor rays/s; absorbed {:.1} %, escaped {:.1} %",
                s.iterations,
                100.0 * s.unshot_fraction(&mesh),
                s.gpu_ns / 1e6,
                s.rays as f64 / (s.gpu_ns * 1e-9).max(1e-9) / 1e6,
                100.0 * ledger.absorbed / ledger.emitted.max(1e-30),
                100.0 * ledger.escaped / ledger.emitted.max(1e-30)
            );
            if let Some(path) = &args.radiosity_save {
                s.save(&mesh, path)?;
                eprintln!("radiosity: wrote the solution {}", path.display());
            }
            s
        }
    };
    r.attach_radiosity(gs, &mesh, &solution, !args.no_ambient, args.radiosity_flat)?;
    Ok(())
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
