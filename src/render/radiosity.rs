//! The radiosity solver on the device and the display's buffers.
//!
//! Progressive refinement (Cohen et al. 1988): the state buffer starts with
//! every element's emitted exitance as its radiosity and unshot radiosity;
//! the punctual lights shoot once; then each iteration is two passes in one
//! submission, "radiosity select" (one workgroup picks the shooting patch
//! with the most unshot power) and "radiosity shoot" (every element gathers
//! from it: form factor x visibility x reflectance). Shots are recorded
//! `shots_per_submit` at a time; the host reads the control block between
//! submissions for progress and to stop at epsilon, and the device itself
//! stops picking shooters once the unshot power is below that level.

use super::*;
use crate::radiosity::{RadiosityMesh, RadiosityOptions, RadiosityProgress, RadiositySolution};
use glam::Vec3;

pub const SELECT_PASS: &str = "radiosity select";
pub const SHOOT_PASS: &str = "radiosity shoot";

/// The display buffers attached to a GpuScene.
pub struct RadiosityDisplay {
    pub(super) map: Buffer,
    pub(super) values: Buffer,
    /// Show elements flat instead of Gouraud-interpolated vertices.
    pub flat: bool,
}

use crate::radiosity::lum;

impl Renderer {
    /// Solves radiosity for `mesh` (made from the scene `scene` was uploaded
    /// from) until the unshot power is below `epsilon` of the emitted or
    /// `max_iterations` shots were taken. `progress` is called between
    /// submissions.
    pub fn solve_radiosity(
        &mut self,
        scene: &GpuScene,
        mesh: &RadiosityMesh,
        opts: &RadiosityOptions,
        progress: &mut dyn FnMut(&RadiosityProgress),
    ) -> Result<RadiositySolution> {
        opts.check()?;
        let start = Instant::now();
        let solve = self.start_solve(scene, mesh, opts)?;
        let (mut gpu_ns, mut rays) = (0.0, 0u64);
        // The punctual lights shoot first.
        if scene.light_count > 0 {
            let mut rec = self.ctx.record()?;
            solve.shoot(&self.pipelines, &mut rec, true);
            gpu_ns += rec.submit_and_wait()?.iter().map(|t| t.ns).sum::<f64>();
            rays += solve.n as u64 * scene.light_count as u64;
        }
        // What the lights delivered joins the emitted power (it is the light
        // that entered the scene); the stop level is epsilon of the total.
        let (_, rows) = self.read_solve(&solve)?;
        let mut received = Vec3::ZERO;
        for (e, row) in mesh.elements.iter().zip(rows.chunks_exact(3)) {
            received += Vec3::from_slice(&row[2][..3]) * e.area;
        }
        let emitted = solve.emitted + received;
        let stop = (lum(emitted) * opts.epsilon as f64) as f32;
        {
            let mut rec = self.ctx.record()?;
            let raw = solve.state.raw;
            rec.pass("radiosity stop level", |dev, cmd| unsafe {
                dev.cmd_update_buffer(cmd, raw, 3 * 16 + 12, bytemuck::bytes_of(&stop));
            });
            rec.compute_barrier();
            rec.submit_and_wait()?;
        }
        let shots = self.shoot_until(&solve, opts, emitted, stop, progress)?;
        let (c, rows) = self.read_solve(&solve)?;
        let col = |k: usize| -> Vec<Vec3> {
            rows.chunks_exact(3)
                .map(|r| Vec3::from_slice(&r[k][..3]))
                .collect()
        };
        Ok(RadiositySolution {
            radiosity: col(0),
            unshot: col(1),
            received: col(2),
            iterations: c.iterations,
            shot_power: Vec3::from_slice(&c.shot_total[..3]),
            emitted_power: emitted,
            gpu_ns: gpu_ns + shots.0,
            rays: rays + shots.1,
            wall: start.elapsed(),
        })
    }

    /// Checks the state buffer against the device's limit, uploads the
    /// elements, the shooters and the initial state (B = unshot = emitted
    /// exitance, nothing received) and makes the pipelines and the set.
    fn start_solve(
        &mut self,
        scene: &GpuScene,
        mesh: &RadiosityMesh,
        opts: &RadiosityOptions,
    ) -> Result<Solve> {
        let features = SceneFeatures {
            path: false,
            ..scene.features()
        };
        self.ensure(Kernel::RadiositySelect, features)?;
        self.ensure(Kernel::RadiosityShoot, features)?;
        let n = mesh.elements.len();
        let info = &self.device.info;
        let state_bytes =
            (RADIOSITY_CONTROL_ROWS as u64 + RADIOSITY_STATE_ROWS as u64 * n as u64) * 16;
        if state_bytes > info.max_buffer_bytes() {
            return Err(Error::OverLimits(format!(
                "{n} radiosity elements need a {} MiB state buffer, over the {} MiB one buffer may hold on {}; use a larger --patch-size",
                state_bytes >> 20,
                info.max_buffer_bytes() >> 20,
                info.name
            )));
        }
        let frame = self.frame_buffer(&scene.frame(1, 1, 1, opts.seed))?;
        let elements = self
            .ctx
            .upload("radiosity elements", bytemuck::cast_slice(&mesh.elements))?;
        let shooters = self
            .ctx
            .upload("radiosity shooters", bytemuck::cast_slice(&mesh.shooters))?;
        let emitted = mesh.emitted_power();
        let emitted = Vec3::new(emitted[0] as f32, emitted[1] as f32, emitted[2] as f32);
        let mut init: Vec<[f32; 4]> = Vec::with_capacity(state_bytes as usize / 16);
        let control = GpuRadiosityControl {
            shooter: RADIOSITY_NO_SHOOTER,
            rays: opts.rays,
            ..Default::default()
        };
        init.extend_from_slice(bytemuck::cast_slice(bytemuck::bytes_of(&control)));
        for e in &mesh.emission {
            let v = e.extend(0.0).to_array();
            init.extend([v, v, [0.0; 4]]);
        }
        let state = self
            .ctx
            .upload("radiosity state", bytemuck::cast_slice(&init))?;
        let set = self.descriptor_set(
            scene,
            &[
                (Binding::Frame, &frame),
                (Binding::RadiosityElements, &elements),
                (Binding::RadiosityShooters, &shooters),
                (Binding::RadiosityState, &state),
            ],
        )?;
        Ok(Solve {
            _buffers: [frame, elements, shooters],
            state,
            state_bytes,
            set,
            n,
            shooter_count: mesh.shooters.len() as u32,
            features,
            emitted,
        })
    }

    /// Shoots, `shots_per_submit` at a time, until the unshot power is at
    /// `stop` or `max_iterations` shots were taken; returns the GPU time
    /// and the rays.
    fn shoot_until(
        &mut self,
        solve: &Solve,
        opts: &RadiosityOptions,
        emitted: Vec3,
        stop: f32,
        progress: &mut dyn FnMut(&RadiosityProgress),
    ) -> Result<(f64, u64)> {
        let (mut gpu_ns, mut rays) = (0.0, 0u64);
        let mut iterations = 0u32;
        let mut unshot = lum(emitted);
        let mut report = |it: u32, unshot: f64| {
            progress(&RadiosityProgress {
                iterations: it,
                max_iterations: opts.max_iterations,
                unshot_fraction: if lum(emitted) > 0.0 {
                    unshot / lum(emitted)
                } else {
                    0.0
                },
                epsilon: opts.epsilon,
            })
        };
        report(0, unshot);
        while iterations < opts.max_iterations && unshot > stop as f64 && lum(emitted) > 0.0 {
            let shots = opts.shots_per_submit.min(opts.max_iterations - iterations);
            let mut rec = self.ctx.record()?;
            for _ in 0..shots {
                rec.dispatch(
                    SELECT_PASS,
                    pipe(&self.pipelines, Kernel::RadiositySelect, solve.features),
                    &solve.set,
                    bytemuck::bytes_of(&radiosity_push(solve.shooter_count, false)),
                    [1, 1, 1],
                );
                rec.compute_barrier();
                solve.shoot(&self.pipelines, &mut rec, false);
            }
            gpu_ns += rec.submit_and_wait()?.iter().map(|t| t.ns).sum::<f64>();
            let bytes = self.ctx.download(&solve.state, 64)?;
            let c: GpuRadiosityControl = *bytemuck::from_bytes(&bytes);
            let done = c.iterations - iterations;
            rays += done as u64 * solve.n as u64 * opts.rays as u64;
            iterations = c.iterations;
            // The unshot total the last select saw, less what it then shot.
            unshot = if c.shooter == RADIOSITY_NO_SHOOTER {
                c.unshot[3] as f64
            } else {
                (c.unshot[3] - c.shot[3]).max(0.0) as f64
            };
            report(iterations, unshot);
            if done < shots {
                break;
            }
        }
        Ok((gpu_ns, rays))
    }

    /// The solve's control block and its per-element rows.
    fn read_solve(&mut self, solve: &Solve) -> Result<(GpuRadiosityControl, Vec<[f32; 4]>)> {
        let bytes = self.ctx.download(&solve.state, solve.state_bytes)?;
        let rows: &[[f32; 4]] = bytemuck::cast_slice(&bytes);
        let control: GpuRadiosityControl = *bytemuck::from_bytes(bytemuck::cast_slice(&rows[..4]));
        Ok((control, rows[4..].to_vec()))
    }

    /// Uploads what the radiosity integrator shows (vertex and element
    /// values of `solution`, with the ambient term when `ambient`) and
    /// attaches it to `scene`.
    pub fn attach_radiosity(
        &mut self,
        scene: &mut GpuScene,
        mesh: &RadiosityMesh,
        solution: &RadiositySolution,
        ambient: bool,
        flat: bool,
    ) -> Result<()> {
        if mesh.triangles.len() != scene.triangle_count {
            return Err(Error::Invalid(format!(
                "the radiosity mesh has {} triangles, the uploaded scene {} (mesh the scene radiosity::prepare made, and upload that)",
                mesh.triangles.len(),
                scene.triangle_count
            )));
        }
        let map = self
            .ctx
            .upload("radiosity map", bytemuck::cast_slice(&mesh.map_words()))?;
        let values = self.ctx.upload(
            "radiosity values",
            bytemuck::cast_slice(&solution.display_values(mesh, ambient)),
        )?;
        scene.radiosity = Some(RadiosityDisplay { map, values, flat });
        Ok(())
    }
}

/// One solve's device state.
struct Solve {
    /// The frame, elements and shooters the set binds, kept alive.
    _buffers: [Buffer; 3],
    /// The control block and three rows per element (radiosity, unshot,
    /// received).
    state: Buffer,
    state_bytes: u64,
    set: DescriptorSet,
    /// Elements.
    n: usize,
    shooter_count: u32,
    features: SceneFeatures,
    /// The emitters' power (the punctual lights' not yet added).
    emitted: Vec3,
}

impl Solve {
    /// One shoot pass (from the punctual lights, or from the control
    /// block's shooter) and the barrier after it.
    fn shoot(&self, pipelines: &Pipelines, rec: &mut crate::vk::Recorder<'_>, lights: bool) {
        let kernel = pipe(pipelines, Kernel::RadiosityShoot, self.features);
        rec.dispatch(
            SHOOT_PASS,
            kernel,
            &self.set,
            bytemuck::bytes_of(&radiosity_push(self.n as u32, lights)),
            [kernel.groups_for(self.n as u32), 1, 1],
        );
        rec.compute_barrier();
    }
}

/// The radiosity passes' push constants: a count, and whether the punctual
/// lights shoot.
fn radiosity_push(count: u32, lights: bool) -> GpuPush {
    GpuPush {
        count,
        depth: lights as u32,
        ..Default::default()
    }
}
