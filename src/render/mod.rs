//! Rendering on the GPU: the [`Renderer`] owns the device context, the shared
//! descriptor layout and every pipeline (each created once, on first use);
//! [`GpuScene`] holds a scene's uploaded buffers. Architectures differ only in
//! which kernels they dispatch (`megakernel.rs`, `wavefront.rs`), all of them
//! over the same `shaders/common`, inside one batch / sample-pass loop
//! (`batches.rs`).

mod adaptive;
mod batches;
pub mod bindings;
mod denoise;
mod features;
mod frame;
mod ggx;
mod megakernel;
mod neural;
mod options;
mod pipelines;
mod probes;
mod radiosity;
mod report;
mod scene_upload;
pub mod spectral;
mod upscale;
mod wavefront;

pub use adaptive::{AdaptiveOptions, DEFAULT_MAX_MIN_SPP};
pub use denoise::{
    DenoiseMethod, DenoiseOptions, Denoised, DENOISE_PASSES, MAX_DENOISE_ITERATIONS,
};
pub use features::*;
use frame::*;
pub use ggx::*;
pub use neural::{
    architecture as neural_architecture, Network, Tensor, MIN_ALBEDO as NEURAL_MIN_ALBEDO,
    NEURAL_PASSES,
};
pub use options::*;
pub use pipelines::*;
pub use probes::*;
pub use radiosity::{SELECT_PASS as RADIOSITY_SELECT_PASS, SHOOT_PASS as RADIOSITY_SHOOT_PASS};
pub use report::*;
pub use scene_upload::{check_limits, GpuScene};
pub use upscale::{GUIDE_PREFIX, MAX_GUIDE_SPP, UPSCALE_FACTORS, UPSCALE_PASS};
pub use wavefront::{Plan as WavefrontPlan, QUEUE_FACTOR};

/// The wavefront batch and queue sizes for an image on a device (one shadow
/// ray per hit), as `render` would choose them.
pub fn wavefront_plan(
    info: &crate::vk::DeviceInfo,
    width: u32,
    height: u32,
    shadow_per_hit: u32,
    budget: u64,
) -> Result<WavefrontPlan> {
    wavefront::plan(info, width, height, shadow_per_hit, budget, None)
}

use crate::error::{Error, Result};
use crate::film::{Aovs, Film};
use crate::gpu_types::*;
use crate::scene::env::EnvMap;
use crate::vk::command::PassTime;
use crate::vk::{
    Buffer, CommandContext, ComputePipeline, DescriptorSet, DescriptorSetLayout, Device,
};
use ash::vk;
use bindings::Binding;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;
use std::time::{Duration, Instant};

pub struct Renderer {
    pub device: Arc<Device>,
    ctx: CommandContext,
    /// One descriptor set layout per bindings::LayoutKind, in its order.
    layouts: Vec<DescriptorSetLayout>,
    pipelines: Pipelines,
    /// The same pipelines by module: variants that freeze to the same
    /// words share one (Renderer::ensure).
    modules: Modules,
    /// Every pipeline created so far, in creation order, with its time
    /// (vkCreateComputePipelines plus the first dispatch: the driver's
    /// shader compile).
    created: Vec<(Kernel, SceneFeatures, Duration)>,
    /// Told before each pipeline `prepare` compiles (the CLI's progress line).
    compile_hook: Option<CompileHook>,
    /// Bound to every binding a kernel does not use.
    dummy: Buffer,
    /// GGX albedo table for the BSDF's multiple scattering (ggx_albedo.comp).
    ggx_table: Buffer,
}

impl Renderer {
    pub fn new(device: &Arc<Device>) -> Result<Renderer> {
        let ctx = CommandContext::new(device)?;
        let layouts = bindings::LayoutKind::ALL
            .iter()
            .map(|k| DescriptorSetLayout::new(device, &k.layout()))
            .collect::<Result<Vec<_>>>()?;
        let dummy = Buffer::storage(device, "unused binding", 16)?;
        let ggx_table = Buffer::storage(device, "ggx albedo", 16)?;
        let mut r = Renderer {
            device: Arc::clone(device),
            ctx,
            layouts,
            pipelines: Pipelines::new(),
            modules: Modules::new(),
            created: Vec::new(),
            compile_hook: None,
            dummy,
            ggx_table,
        };
        r.ggx_table = r.ggx_albedo_table()?;
        Ok(r)
    }

    /// How long one submission may run before it fails as stuck.
    pub fn set_timeout(&mut self, timeout: Duration) {
        self.ctx.timeout = timeout;
    }

    pub fn upload(&mut self, scene: &crate::scene::Scene) -> Result<GpuScene> {
        GpuScene::new(&mut self.ctx, scene)
    }

    /// Moves `gs` to `scene`, an animation frame of the scene it was
    /// uploaded from, by a BVH refit and re-uploading what moved
    /// (GpuScene::refit); false when `scene` is not such a frame.
    pub fn refit(&mut self, gs: &mut GpuScene, scene: &crate::scene::Scene) -> Result<bool> {
        gs.refit(&mut self.ctx, scene)
    }

    /// [`Renderer::upload`] into the acceleration structure `accel`.
    pub fn upload_with(
        &mut self,
        scene: &crate::scene::Scene,
        accel: crate::accel::AccelKind,
    ) -> Result<GpuScene> {
        GpuScene::with_accel(&mut self.ctx, scene, accel)
    }

    /// Renders `scene` to a film. `progress` is called after each sample pass
    /// of each batch.
    pub fn render(
        &mut self,
        scene: &GpuScene,
        opts: &RenderOptions,
        progress: &mut dyn FnMut(&Progress),
    ) -> Result<RenderReport> {
        self.check_options(opts)?;
        if let Some(fog) = opts.fog_for(scene) {
            fog.check()
                .map_err(|e| Error::Invalid(format!("fog: {e}")))?;
            if opts.integrator != Integrator::Path {
                return Err(Error::Invalid(format!(
                    "the fog scatters light in the path tracer only: render with --integrator path, not {}",
                    opts.integrator.name()
                )));
            }
            if opts.upscale.is_some() {
                return Err(Error::Invalid(
                    "--upscale with fog: the guide pass sees surfaces, not the fog in front of them; render at full resolution".into(),
                ));
            }
            if opts.integrator == Integrator::Path && scene.has_scattering_solids() {
                return Err(Error::Invalid(
                    "fog with solids that scatter inside (scatter_albedo / KHR_materials_volume_scatter): a ray in both media is not traced yet; render the one or the other".into(),
                ));
            }
        }
        if let Some(c) = &opts.caustics {
            self.check_caustics(scene, opts, c)?;
        }
        self.prepare(&render_pipelines(opts, scene))?;
        if opts.integrator == Integrator::Radiosity && !scene.has_radiosity() {
            return Err(Error::Invalid(
                "the radiosity integrator shows a solution: solve one (Renderer::solve_radiosity) or load one, and attach it to the scene first".into(),
            ));
        }
        if let Some(f) = opts.upscale {
            return self.render_upscaled(scene, opts, f, progress);
        }
        if opts.adaptive.is_some() && !opts.aov {
            // Adaptive sampling reads the moments in the AOV buffer.
            let with_aov = RenderOptions {
                aov: true,
                ..opts.clone()
            };
            let mut report = self.render(scene, &with_aov, progress)?;
            report.aov = None;
            return Ok(report);
        }
        let Some(dn) = opts.denoise else {
            return match opts.arch {
                Arch::Megakernel => megakernel::render(self, scene, opts, progress),
                Arch::Wavefront => wavefront::render(self, scene, opts, progress),
            };
        };
        dn.check()?;
        let with_aov = RenderOptions {
            aov: true,
            denoise: None,
            ..opts.clone()
        };
        let mut report = self.render(scene, &with_aov, progress)?;
        let aovs = report.aov.as_ref().expect("AOVs recorded for the denoiser");
        let out = self.denoise(&report.film, aovs, &dn)?;
        add_times(&mut report.pass_times, out.pass_times);
        report.denoised = Some(out.film);
        if !opts.aov {
            report.aov = None;
        }
        Ok(report)
    }
}

impl Renderer {
    /// Refuses a caustic-photon render that cannot be one, naming why.
    fn check_caustics(&self, scene: &GpuScene, opts: &RenderOptions, c: &Caustics) -> Result<()> {
        c.check().map_err(Error::Invalid)?;
        let refuse = |why: String| Err(Error::Invalid(format!("--caustics: {why}")));
        if opts.integrator != Integrator::Path {
            return refuse(format!(
                "the photons replace light paths of the path tracer: render with --integrator path, not {}",
                opts.integrator.name()
            ));
        }
        if opts.fog_for(scene).is_some() {
            return refuse(
                "photons are not traced through fog yet; render the fog without them".into(),
            );
        }
        if scene.has_scattering_solids() {
            return refuse("photons are not traced through the media of solids that scatter inside (scatter_albedo / KHR_materials_volume_scatter) yet; render them without photons".into());
        }
        if opts.upscale.is_some() {
            return refuse("not with --upscale yet (its guide pass is not measured with photons); render at full resolution".into());
        }
        if opts.max_depth < 3 {
            return refuse(format!(
                "a caustic path is camera, surface, specular surface, light: it needs --max-depth 3 or more (got {})",
                opts.max_depth
            ));
        }
        if !(scene.photon_power > 0.0 && scene.photon_power.is_finite()) {
            return refuse("the scene has no light that casts photons (emissive surfaces and punctual lights do; the background and environment do not)".into());
        }
        let width = Kernel::Photon.local_size_x();
        if c.photons.div_ceil(width) > self.device.info.max_compute_work_group_count[0] {
            return refuse(format!(
                "{} photons per pass is more than {} x {width}, the device's dispatch limit",
                c.photons, self.device.info.max_compute_work_group_count[0]
            ));
        }
        Ok(())
    }
}

/// Opens Vulkan, picks a device (`wanted`, else `VKWAVE_DEVICE`, else the best
/// kind) and makes a renderer on it.
pub fn open(
    wanted: Option<&str>,
    options: crate::vk::instance::InstanceOptions,
) -> Result<Renderer> {
    let instance = crate::vk::Instance::new(options)?;
    let device = Device::open(instance, wanted)?;
    Renderer::new(&device)
}
