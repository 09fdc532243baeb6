//! The kernels that are not renders: traversal alone on ray sets (the
//! bench, --cost), the BSDF probe and the validation layers' misuse probe
//! (tests).

use super::*;

impl Renderer {
    /// The traversal work of the closest-hit camera ray through each pixel
    /// centre of a `width` x `height` image (the cost heatmap).
    pub fn traversal_cost(
        &mut self,
        scene: &GpuScene,
        width: u32,
        height: u32,
    ) -> Result<Vec<crate::accel::TraceCost>> {
        let rays = camera_rays(&scene.camera, width, height);
        Ok(self.trace_with(scene, &rays, Kernel::TraceClosest)?.cost)
    }

    /// Traces explicit rays (closest hit, or any hit) and returns one hit each.
    pub fn trace_rays(
        &mut self,
        scene: &GpuScene,
        rays: &[GpuRay],
        any_hit: bool,
    ) -> Result<Vec<GpuHit>> {
        let kernel = if any_hit {
            Kernel::TraceAny
        } else {
            Kernel::TraceClosest
        };
        Ok(self.trace_with(scene, rays, kernel)?.hits)
    }

    /// Traces explicit rays with one of the trace kernels (TraceClosest,
    /// TraceAny, TraceClosestGeometric): hits, geometric normals facing the
    /// rays (zero on a miss), and the kernel's GPU time.
    pub fn trace_with(
        &mut self,
        scene: &GpuScene,
        rays: &[GpuRay],
        kernel: Kernel,
    ) -> Result<TraceResult> {
        if !matches!(
            kernel,
            Kernel::TraceClosest | Kernel::TraceAny | Kernel::TraceClosestGeometric
        ) {
            return Err(Error::Invalid(format!(
                "{} is not a trace kernel",
                kernel.name()
            )));
        }
        let features = scene.features();
        self.ensure(kernel, features)?;
        let info = &self.device.info;
        let per_batch = (info.max_buffer_bytes() / std::mem::size_of::<GpuRay>() as u64)
            .min(info.max_compute_work_group_count[0] as u64 * 64)
            .max(1) as usize;
        let frame_buf = self.frame_buffer(&scene.frame(1, 1, 1, 0))?;
        let stats = self.storage("stats", std::mem::size_of::<GpuStats>() as u64)?;
        let mut out = TraceResult {
            hits: Vec::with_capacity(rays.len()),
            normals: Vec::with_capacity(rays.len()),
            cost: Vec::with_capacity(rays.len()),
            subgroup_nodes: Vec::with_capacity(rays.len()),
            gpu_ns: 0.0,
        };
        for chunk in rays.chunks(per_batch) {
            let hit_bytes = (chunk.len() * std::mem::size_of::<GpuHit>()) as u64;
            let normal_bytes = chunk.len() as u64 * 16;
            let ray_buf = self.ctx.upload("rays", bytemuck::cast_slice(chunk))?;
            let hit_buf = self.storage("hits", hit_bytes)?;
            let normal_buf = self.storage("hit normals", normal_bytes)?;
            let set = self.descriptor_set(
                scene,
                &[
                    (Binding::Frame, &frame_buf),
                    (Binding::Stats, &stats),
                    (Binding::Rays, &ray_buf),
                    (Binding::Hits, &hit_buf),
                    (Binding::Probe, &normal_buf),
                ],
            )?;
            let push = GpuPush {
                count: chunk.len() as u32,
                ..Default::default()
            };
            let mut rec = self.ctx.record()?;
            rec.fill_zero(&stats);
            rec.compute_barrier();
            let p = pipe(&self.pipelines, kernel, features);
            rec.dispatch(
                kernel.name(),
                p,
                &set,
                bytemuck::bytes_of(&push),
                [p.groups_for(chunk.len() as u32), 1, 1],
            );
            let times = rec.submit_and_wait()?;
            out.gpu_ns += times
                .iter()
                .filter(|t| t.name == kernel.name())
                .map(|t| t.ns)
                .sum::<f64>();
            let bytes = self.ctx.download(&hit_buf, hit_bytes)?;
            out.hits
                .extend_from_slice(bytemuck::cast_slice::<u8, GpuHit>(&bytes));
            let bytes = self.ctx.download(&normal_buf, normal_bytes)?;
            for n in bytemuck::cast_slice::<u8, [f32; 4]>(&bytes) {
                out.normals.push(glam::Vec3::new(n[0], n[1], n[2]));
                let w = n[3].to_bits();
                out.cost.push(crate::accel::TraceCost {
                    nodes: w & 0x7FF,
                    prims: (w >> 11) & 0x3FF,
                });
                out.subgroup_nodes.push(w >> 21);
            }
            check_faults(&self.read_stats(&stats)?, kernel.name())?;
        }
        Ok(out)
    }

    /// Runs the path tracer's BSDF for material `material` of `scene` on
    /// `queries` (shaders/probe/bsdf.comp) and returns them with the answers
    /// filled in. For the BSDF tests.
    pub fn probe_bsdf(
        &mut self,
        scene: &GpuScene,
        material: u32,
        queries: &[GpuBsdfProbe],
    ) -> Result<Vec<GpuBsdfProbe>> {
        if queries.is_empty() {
            return Ok(Vec::new());
        }
        let features = scene.features();
        self.ensure(Kernel::BsdfProbe, features)?;
        let frame_buf = self.frame_buffer(&scene.frame(1, 1, 1, 0))?;
        let stats = self.storage("stats", std::mem::size_of::<GpuStats>() as u64)?;
        let per_batch = (self.device.info.max_buffer_bytes()
            / std::mem::size_of::<GpuBsdfProbe>() as u64)
            .min(self.device.info.max_compute_work_group_count[0] as u64 * 64)
            as usize;
        let mut out = Vec::with_capacity(queries.len());
        for chunk in queries.chunks(per_batch.max(1)) {
            let bytes = std::mem::size_of_val(chunk) as u64;
            let io = self.ctx.upload("bsdf probe", bytemuck::cast_slice(chunk))?;
            let set = self.descriptor_set(
                scene,
                &[
                    (Binding::Frame, &frame_buf),
                    (Binding::Stats, &stats),
                    (Binding::Probe, &io),
                ],
            )?;
            let push = GpuPush {
                sample_index: material,
                count: chunk.len() as u32,
                ..Default::default()
            };
            let mut rec = self.ctx.record()?;
            let p = pipe(&self.pipelines, Kernel::BsdfProbe, features);
            rec.dispatch(
                Kernel::BsdfProbe.name(),
                p,
                &set,
                bytemuck::bytes_of(&push),
                [p.groups_for(chunk.len() as u32), 1, 1],
            );
            rec.submit_and_wait()?;
            let back = self.ctx.download(&io, bytes)?;
            out.extend_from_slice(bytemuck::cast_slice::<u8, GpuBsdfProbe>(&back));
        }
        Ok(out)
    }

    /// For the validation test only: clears a buffer with a transfer write and
    /// then dispatches a kernel that reads it with no barrier between, a
    /// read-after-write hazard that synchronization validation must report.
    #[doc(hidden)]
    pub fn misuse_unsynchronized_writes(&mut self, scene: &GpuScene) -> Result<()> {
        self.ensure(Kernel::MisuseProbe, SceneFeatures::ALL)?;
        let frame_buf = self.frame_buffer(&scene.frame(1, 1, 1, 0))?;
        let stats = self.storage("stats", std::mem::size_of::<GpuStats>() as u64)?;
        let set = self.descriptor_set(
            scene,
            &[(Binding::Frame, &frame_buf), (Binding::Stats, &stats)],
        )?;
        let raw = stats.raw;
        let mut rec = self.ctx.record()?;
        rec.pass("misuse fill", |d, cmd| unsafe {
            d.cmd_fill_buffer(cmd, raw, 0, vk::WHOLE_SIZE, 0)
        });
        // Deliberately no barrier here.
        rec.dispatch(
            "misuse probe",
            pipe(&self.pipelines, Kernel::MisuseProbe, SceneFeatures::ALL),
            &set,
            &[0u8; 32],
            [1, 1, 1],
        );
        rec.submit_and_wait()?;
        Ok(())
    }
}

/// What [`Renderer::trace_with`] returns.
#[derive(Clone, Debug)]
pub struct TraceResult {
    pub hits: Vec<GpuHit>,
    /// Geometric normal at each hit, facing the ray; zero on a miss.
    pub normals: Vec<glam::Vec3>,
    /// Each ray's traversal work (saturating at 2047 nodes, 1023 primitives).
    pub cost: Vec<crate::accel::TraceCost>,
    /// The most nodes any ray of each ray's subgroup fetched: what its SIMD
    /// vector paid (SIMD use = sum of nodes / sum of these).
    pub subgroup_nodes: Vec<u32>,
    pub gpu_ns: f64,
}

/// Camera rays through the pixel centres of a `width` x `height` image, row
/// by row from the top.
pub fn camera_rays(camera: &crate::scene::Camera, width: u32, height: u32) -> Vec<GpuRay> {
    let cam = camera.frame(width as f32 / height.max(1) as f32);
    (0..width * height)
        .map(|i| {
            let (x, y) = (i % width, i / width);
            let (o, d) = cam.ray(x as f32 + 0.5, y as f32 + 0.5, width, height);
            GpuRay {
                origin: o.to_array(),
                tmin: 0.0,
                dir: d.to_array(),
                tmax: 1e30,
            }
        })
        .collect()
}
