//! The `vkwave` command line: a thin layer over the library. One module per
//! command with its options (render, bench, merge, scenes, info and warmup); this
//! one holds the command enum, the device options and what they share.

use anyhow::Context as _;
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};
use vkwave::accel::AccelKind;
use vkwave::film::{Display, Film, Tonemap};
use vkwave::render::{Arch, DenoiseOptions, Integrator, RenderOptions};
use vkwave::scene::Scene;
use vkwave::vk::instance::InstanceOptions;

mod bench;
mod info;
mod merge;
mod render;
mod scenes;
mod serve;
mod stage;

#[derive(Parser)]
#[command(
    name = "vkwave",
    version,
    about = "A ray tracer on plain Vulkan compute"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Args, Clone)]
#[command(next_help_heading = "Device")]
struct DeviceArgs {
    /// Device index or part of its name (see `vkwave info`); default: discrete
    /// GPU, then integrated, then CPU.
    #[arg(long, env = "VKWAVE_DEVICE")]
    device: Option<String>,
    /// Turn on the Vulkan validation layers (with synchronization validation).
    #[arg(long)]
    validate: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Render a built-in scene, a glTF file or a TOML scene to PNG (sRGB) or EXR (linear).
    Render(Box<render::RenderArgs>),
    /// Assemble tiles (`render --tile`) into the image, or average sample
    /// passes of the same pixels made with different seeds (--average).
    /// Refuses a missing, repeated or mismatched input, and names it.
    Merge(merge::MergeArgs),
    /// Compile the kernels that renders of these scenes use (both
    /// integrators, both architectures) into the driver's shader cache, so
    /// that later renders start at once; prints each pipeline's compile time.
    Warmup(info::WarmupArgs),
    /// List the Vulkan devices and the limits that matter to vkwave.
    Info(info::InfoArgs),
    /// List the built-in scenes, or print one scene as JSON (--dump).
    Scenes(scenes::ScenesArgs),
    /// Copy a scene file and every file it reads (buffers, images, included
    /// glTF files) into a folder, for a render farm's shared storage; prints
    /// the staged scene's path.
    Stage(stage::StageArgs),
    /// Benchmark: frame time and ray throughput from GPU timestamps. The
    /// default run is quick (cornell, spheres, heavy at 512 x 512, Whitted
    /// depth 8, the path tracer, traversal alone, the Cornell convergence
    /// run); --full is the whole table. Options override either.
    Bench(bench::BenchArgs),
    /// Watch a scene render in the browser: serves a page on 127.0.0.1
    /// that shows the image as samples accumulate, with orbit / pan / zoom,
    /// the render settings, the AOVs and a save button (docs/serve.md).
    Serve(serve::ServeArgs),
}

fn instance_options(dev: &DeviceArgs) -> InstanceOptions {
    InstanceOptions {
        validation: dev.validate,
        echo_messages: true,
    }
}

pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let input = match &cli.command {
        Command::Render(args) => format!(" rendering '{}'", args.scene.scene),
        Command::Serve(args) => format!(" serving '{}'", args.scene),
        Command::Scenes(scenes::ScenesArgs { dump: Some(s) }) => format!(" loading '{s}'"),
        _ => String::new(),
    };
    // Last resort: a panic (a bug, or a decoder's) becomes one line naming
    // the input and a non-zero exit, not a backtrace; outputs are written to
    // a temporary name and renamed, so none is left half-written.
    // (RUST_BACKTRACE keeps Rust's own report, for debugging.)
    if std::env::var_os("RUST_BACKTRACE").is_none() {
        std::panic::set_hook(Box::new(|_| {}));
    }
    match std::panic::catch_unwind(|| run(cli)) {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(e)) => {
            eprintln!("error: {}", error_chain(&e));
            ExitCode::FAILURE
        }
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            eprintln!("error: internal error{input}: {what} (please report this input)");
            ExitCode::from(2)
        }
    }
}

/// The error and its causes as one line, each cause once: a library error
/// that already prints its cause (an I/O error after the path) is not
/// followed by that cause again.
fn error_chain(e: &anyhow::Error) -> String {
    let mut msg = e.to_string();
    for cause in e.chain().skip(1) {
        let c = cause.to_string();
        if !msg.ends_with(&c) {
            msg += ": ";
            msg += &c;
        }
    }
    msg
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Render(args) => render::run(*args),
        Command::Merge(args) => merge::run(args),
        Command::Warmup(args) => info::warmup(args),
        Command::Info(args) => info::info(&args.dev),
        Command::Scenes(args) => scenes::run(args),
        Command::Stage(args) => stage::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Serve(args) => serve::run(args),
    }
}

/// Parses `R,G,B` (three finite, non-negative numbers).
fn parse_rgb(s: &str) -> Result<glam::Vec3, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!(
            "'{s}' is not R,G,B (three comma-separated numbers)"
        ));
    }
    let mut v = [0.0f32; 3];
    for (i, p) in parts.iter().enumerate() {
        let x: f32 = p
            .parse()
            .map_err(|_| format!("'{p}' in '{s}' is not a number"))?;
        if !x.is_finite() || x < 0.0 {
            return Err(format!("'{p}' in '{s}' must be finite and >= 0"));
        }
        v[i] = x;
    }
    Ok(glam::Vec3::from(v))
}

/// One number for every channel, or R,G,B (each finite and >= 0).
fn parse_grey_or_rgb(s: &str) -> Result<glam::Vec3, String> {
    if s.contains(',') {
        return parse_rgb(s);
    }
    let x: f32 = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a number or R,G,B"))?;
    if !x.is_finite() || x < 0.0 {
        return Err(format!("'{s}' must be finite and >= 0"));
    }
    Ok(glam::Vec3::splat(x))
}

fn check_validation(r: &vkwave::render::Renderer) -> anyhow::Result<()> {
    let n = r.device.instance.sink().len();
    if n > 0 {
        anyhow::bail!("the validation layers reported {n} message(s) (printed above)");
    }
    Ok(())
}

/// The render's progress line while pipelines compile: a cold driver
/// compile takes seconds per kernel, which would otherwise look like a hang.
fn report_compile(p: &vkwave::render::CompileProgress) {
    let (kernel, features) = p.variant;
    if p.done == p.total {
        eprintln!(
            "compiled {} pipeline(s) in {:.1} s",
            p.total,
            p.elapsed.as_secs_f64()
        );
    } else {
        eprintln!(
            "compiling pipeline {}/{}: {} ({features}), {:.1} s so far",
            p.done + 1,
            p.total,
            kernel.name(),
            p.elapsed.as_secs_f64()
        );
    }
}

/// Runs `f` on a new, empty driver shader cache when `cold` (a fresh
/// machine's first run), with pipelines compiled one at a time so that each
/// one's time is its own compile; the cache folder is removed after.
fn maybe_cold<T>(cold: bool, f: impl FnOnce() -> anyhow::Result<T>) -> anyhow::Result<T> {
    if !cold {
        return f();
    }
    let dir = std::env::temp_dir().join(format!("vkwave-cold-cache-{}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    // Read by Mesa when the instance is created, inside f; no other thread
    // runs yet.
    std::env::set_var("MESA_SHADER_CACHE_DIR", &dir);
    std::env::set_var("VKWAVE_COMPILE_THREADS", "1");
    let result = f();
    let _ = std::fs::remove_dir_all(&dir);
    result
}
