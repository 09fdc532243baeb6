//! `vkwave info` and `vkwave warmup`: the devices, and the pipelines a render compiles.

use super::*;

/// `vkwave info`'s options.
#[derive(clap::Args)]
pub(super) struct InfoArgs {
    #[command(flatten)]
    pub(super) dev: DeviceArgs,
}

/// `vkwave warmup`'s options.
#[derive(clap::Args)]
pub(super) struct WarmupArgs {
    /// Built-in scene names or scene files (default: cornell).
    scenes: Vec<String>,
    /// Measure instead: compile into a new, empty shader cache
    /// (MESA_SHADER_CACHE_DIR in a temporary folder, removed after), as
    /// on a fresh machine.
    #[arg(long)]
    cold: bool,
    /// Only this integrator (default: path and whitted).
    #[arg(long, value_enum)]
    integrator: Option<Integrator>,
    /// Only this architecture (default: both).
    #[arg(long, value_enum)]
    arch: Option<Arch>,
    #[command(flatten)]
    dev: DeviceArgs,
}

/// `vkwave warmup`: compiles the pipelines renders of the scenes use (the
/// path tracer's also as `vkwave serve` and denoised renders use them,
/// recording AOVs, with the a-trous filter), on an empty cache with --cold.
pub(super) fn warmup(args: WarmupArgs) -> anyhow::Result<()> {
    maybe_cold(args.cold, || {
        compile_pipelines(&args.scenes, args.integrator, args.arch, &args.dev)
    })
}

/// Compiles every pipeline a render of `scenes` uses and lists each one's
/// compile time.
fn compile_pipelines(
    scenes: &[String],
    integrator: Option<Integrator>,
    arch: Option<Arch>,
    dev: &DeviceArgs,
) -> anyhow::Result<()> {
    let start = Instant::now();
    let mut r = vkwave::render::open(dev.device.as_deref(), instance_options(dev))?;
    eprintln!(
        "device: {} ({})",
        r.device.info.name,
        r.device.info.type_name()
    );
    let names: Vec<String> = if scenes.is_empty() {
        vec!["cornell".into()]
    } else {
        scenes.to_vec()
    };
    let mut list = Vec::new();
    for name in &names {
        let scene = Scene::load(name)?;
        let gs = r.upload(&scene)?;
        let integrators =
            integrator.map_or(vec![Integrator::Path, Integrator::Whitted], |i| vec![i]);
        let archs = arch.map_or(vec![Arch::Wavefront, Arch::Megakernel], |a| vec![a]);
        for &integrator in &integrators {
            for &arch in &archs {
                let opts = RenderOptions {
                    integrator,
                    arch,
                    ..RenderOptions::default()
                };
                list.extend(vkwave::render::render_pipelines(&opts, &gs));
                // What `vkwave serve` and `--denoise` add: the path
                // tracer's variants that record AOVs, and the filter.
                if integrator == Integrator::Path {
                    let viewer = RenderOptions {
                        aov: true,
                        denoise: Some(vkwave::render::DenoiseOptions::default()),
                        ..opts
                    };
                    list.extend(vkwave::render::render_pipelines(&viewer, &gs));
                }
            }
        }
    }
    r.set_compile_hook(report_compile);
    r.prepare(&list)?;
    println!("{:<24} {:<40} {:>10}", "kernel", "variant", "compile s");
    let mut total = Duration::ZERO;
    for (k, f, t) in r.created_pipelines() {
        println!(
            "{:<24} {:<40} {:>10.2}",
            k.name(),
            f.to_string(),
            t.as_secs_f64()
        );
        total += *t;
    }
    println!(
        "{} pipelines, {:.2} s compiling, {:.2} s in all",
        r.created_pipelines().len(),
        total.as_secs_f64(),
        start.elapsed().as_secs_f64()
    );
    check_validation(&r)
}

pub(super) fn info(dev: &DeviceArgs) -> anyhow::Result<()> {
    let instance = vkwave::vk::Instance::new(instance_options(dev))?;
    let devices = vkwave::vk::device::enumerate(&instance)?;
    let chosen = vkwave::vk::device::select(&devices, dev.device.as_deref())?;
    for d in &devices {
        let mark = if d.index == chosen.index { "*" } else { " " };
        println!(
            "{mark} {}: {} ({}), Vulkan {}.{}.{}, driver {}",
            d.index,
            d.name,
            d.type_name(),
            ash::vk::api_version_major(d.api_version),
            ash::vk::api_version_minor(d.api_version),
            ash::vk::api_version_patch(d.api_version),
            d.driver
        );
        println!(
            "      maxStorageBufferRange {} MiB, maxMemoryAllocationSize {} MiB, device-local heap {} MiB",
            d.max_storage_buffer_range >> 20,
            d.max_memory_allocation_size >> 20,
            d.device_local_bytes >> 20
        );
        println!(
            "      subgroup size {}, subgroup arithmetic {}, timestamps {} bits at {} ns/tick, max workgroups {:?}",
            d.subgroup_size,
            d.subgroup_arithmetic,
            d.timestamp_valid_bits,
            d.timestamp_period_ns,
            d.max_compute_work_group_count
        );
        println!(
            "      largest triangle mesh per buffer: {} triangles; widest image batch row: {} px",
            d.max_buffer_bytes() / 48,
            d.max_buffer_bytes() / 16
        );
        let plan = vkwave::render::wavefront_plan(
            d,
            1024,
            1024,
            1,
            vkwave::render::DEFAULT_WAVE_MIB << 20,
        )?;
        println!(
            "      wavefront at 1024x1024 with --wave-size {} MiB: {} rows per batch, {} rays per queue, {} shadow rays",
            vkwave::render::DEFAULT_WAVE_MIB,
            plan.rows,
            plan.capacity,
            plan.shadow_capacity
        );
    }
    println!("(* = the device `render` uses with these options)");
    Ok(())
}
