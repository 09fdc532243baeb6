//! `vkwave serve`: a progressive viewer in the browser. The render thread
//! (session.rs) renders bands of rows within a time budget and sums the
//! samples; an encoder thread makes JPEG frames; the HTTP side (http.rs,
//! axum on a small tokio runtime) serves one page (page.html, app.js) and
//! streams the frames to it as server-sent events. What the page may
//! change is typed and checked in settings.rs.

mod http;
mod session;
mod settings;

use super::render::args::IntegratorArgs;
use super::DeviceArgs;
use anyhow::Context as _;
use session::{Command, Session, Shared, Slot};
use settings::{Choices, Knobs, View};
use std::net::{IpAddr, SocketAddr};
use std::path::PathBuf;
use std::sync::Arc;
use vkwave::film::Tonemap;
use vkwave::render::{Arch, DenoiseMethod, Integrator};

/// When `vkwave serve` shows a restart's preview (ServeArgs::preview).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub(super) enum Preview {
    Auto,
    Always,
    Never,
}

/// Options of `vkwave serve`.
#[derive(clap::Args, Clone)]
pub(super) struct ServeArgs {
    /// Built-in scene name (see `vkwave scenes`) or a .gltf / .glb / .toml path.
    pub scene: String,
    /// Port to listen on (0: any free port; the address is printed).
    #[arg(long, default_value_t = 8080)]
    pub port: u16,
    /// Address to listen on. Anything but the loopback address lets every
    /// machine that reaches this one drive the renderer.
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: IpAddr,
    /// Render time per submission, ms: how soon a camera move shows.
    #[arg(long, default_value_t = 100)]
    pub budget_ms: u32,
    /// A restart's low-resolution preview (one sample at 1/2, 1/4 or 1/8 of
    /// the width and height): when a full sweep would take longer than
    /// the budget (auto), after every restart, or never.
    #[arg(long, value_enum, default_value = "auto")]
    pub preview: Preview,
    /// Folder the page's "save" writes PNG and EXR files to.
    #[arg(long, default_value = ".")]
    pub output_dir: PathBuf,
    /// Which of a glTF file's cameras to start with (index or name).
    #[arg(long)]
    pub camera: Option<String>,
    /// Which material variant to start with (name or index).
    #[arg(long)]
    pub variant: Option<String>,
    /// Image width in pixels.
    #[arg(long, default_value_t = 512, help_heading = "Sampling")]
    pub width: u32,
    /// Default: from the width and the camera's aspect ratio.
    #[arg(long, help_heading = "Sampling")]
    pub height: Option<u32>,
    /// Stop at this many samples per pixel (default: go on until stopped).
    #[arg(long, help_heading = "Sampling")]
    pub spp: Option<u32>,
    /// Seed of the random sequence.
    #[arg(long, default_value_t = 0, help_heading = "Sampling")]
    pub seed: u32,
    /// Clamp each sample's radiance to at most L in its largest channel.
    #[arg(long, value_name = "L", help_heading = "Sampling")]
    pub clamp: Option<f32>,
    #[command(flatten)]
    pub integrator: IntegratorArgs,
    /// Denoiser to start with (the page switches it).
    #[arg(long, value_enum, help_heading = "Denoising")]
    pub denoise: Option<DenoiseMethod>,
    /// Tonemapper to start with.
    #[arg(long, value_enum, default_value_t = Tonemap::Clamp, help_heading = "Output")]
    pub tonemap: Tonemap,
    /// Exposure in stops to start with.
    #[arg(
        long,
        default_value_t = 0.0,
        allow_negative_numbers = true,
        help_heading = "Output"
    )]
    pub exposure: f32,
    #[command(flatten)]
    pub dev: DeviceArgs,
}

/// The settings the options start with, checked as the page's would be.
fn initial_knobs(args: &ServeArgs) -> anyhow::Result<Knobs> {
    let i = &args.integrator;
    let integrator = i.integrator_for(&args.scene);
    if integrator == Integrator::Radiosity {
        anyhow::bail!(
            "vkwave serve renders progressively; radiosity solves the scene once first: use `vkwave render --integrator radiosity`"
        );
    }
    if i.caustics.is_some() && integrator != Integrator::Path {
        anyhow::bail!(
            "--caustics: the photons replace light paths of the path tracer: serve with --integrator path, not {} (the viewer's other integrators then render without them)",
            integrator.name()
        );
    }
    if !(args.exposure.is_finite() && args.exposure.abs() <= settings::MAX_EXPOSURE) {
        anyhow::bail!(
            "--exposure {} must be a number of stops in -20..=20",
            args.exposure
        );
    }
    if args.spp == Some(0) {
        anyhow::bail!("--spp must be at least 1");
    }
    if !(10..=10_000).contains(&args.budget_ms) {
        anyhow::bail!("--budget-ms {} must be in 10..=10000", args.budget_ms);
    }
    Ok(Knobs {
        integrator,
        // Without --arch, Session::open puts the device's default here.
        arch: i.arch.unwrap_or(Arch::Megakernel),
        max_depth: i.max_depth,
        accel: i.accel,
        denoise: args.denoise,
        tonemap: args.tonemap,
        exposure: args.exposure,
        view: View::Beauty,
        camera: args.camera.clone(),
        variant: args.variant.clone(),
    })
}

/// The glTF file's cameras and variants (none for other scenes).
fn choices(scene: &str) -> anyhow::Result<Choices> {
    if !(scene.ends_with(".gltf") || scene.ends_with(".glb")) {
        return Ok(Choices::default());
    }
    let c = vkwave::scene::gltf::choices(std::path::Path::new(scene))?;
    Ok(Choices {
        camera_names: c.cameras.iter().map(|(_, n)| n.clone()).collect(),
        cameras: c
            .cameras
            .into_iter()
            .map(|(i, name)| {
                let label = match name {
                    Some(n) => format!("{i}: {n}"),
                    None => format!("camera {i}"),
                };
                (i.to_string(), label)
            })
            .collect(),
        variants: c.variants,
    })
}

/// `vkwave serve`: start the render thread, wait until its first band is
/// rendered, then serve until Ctrl-C or SIGTERM.
pub(super) fn run(args: ServeArgs) -> anyhow::Result<()> {
    if !args.output_dir.is_dir() {
        anyhow::bail!("--output-dir {}: no such folder", args.output_dir.display());
    }
    let choices = choices(&args.scene)?;
    let knobs = choices.canonical(initial_knobs(&args)?);
    let shared = Arc::new(Shared::new(knobs.clone(), choices));
    let slot = Arc::new(Slot::default());
    let (tx, rx) = std::sync::mpsc::channel::<Command>();
    let (ready_tx, ready_rx) = std::sync::mpsc::channel();
    let render = {
        let (args, shared, slot) = (args.clone(), Arc::clone(&shared), Arc::clone(&slot));
        std::thread::Builder::new()
            .name("render".into())
            .spawn(move || match Session::open(args, knobs, shared, slot) {
                Ok((session, ready)) => {
                    let _ = ready_tx.send(Ok(ready));
                    session.run(rx);
                }
                Err(e) => {
                    let _ = ready_tx.send(Err(e));
                }
            })
            .context("starting the render thread")?
    };
    let encoder = {
        let (shared, slot) = (Arc::clone(&shared), Arc::clone(&slot));
        std::thread::Builder::new()
            .name("encoder".into())
            .spawn(move || session::encode_frames(&slot, &shared))
            .context("starting the encoder thread")?
    };
    let ready = match ready_rx.recv() {
        Ok(Ok(r)) => r,
        Ok(Err(e)) => {
            slot.close();
            let _ = encoder.join();
            let _ = render.join();
            return Err(e);
        }
        Err(_) => anyhow::bail!("the render thread stopped before it was ready"),
    };
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("starting the HTTP runtime")?;
    let addr = SocketAddr::new(args.bind, args.port);
    let served = runtime.block_on(http::serve(addr, &ready, Arc::clone(&shared), tx.clone()));
    let _ = tx.send(Command::Quit);
    let _ = render.join();
    slot.close();
    let _ = encoder.join();
    runtime.shutdown_timeout(std::time::Duration::from_secs(1));
    served?;
    eprintln!("stopped");
    Ok(())
}
