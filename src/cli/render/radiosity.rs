//! `vkwave render --integrator radiosity`: its options, the scene it meshes,
//! and the solve (or load) before the render.

use super::super::*;

/// The radiosity integrator's options.
#[derive(clap::Args, Clone, Debug, Default)]
#[command(next_help_heading = "Radiosity")]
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
    /// Whether any radiosity option was given.
    pub(super) fn given(&self) -> bool {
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
