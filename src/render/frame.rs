//! Per-render resources: the frame uniform, film, AOV and statistics
//! buffers, descriptor sets, and the end of each pass and batch.

use super::*;

/// Bytes of the AOV buffer per batch pixel (AOV_ROWS vec4s).
pub(super) const AOV_BYTES: u64 = AOV_ROWS as u64 * 16;

/// Per-render buffers common to both architectures.
pub(super) struct Common {
    pub(super) frame: Buffer,
    pub(super) accum: Buffer,
    pub(super) stats: Buffer,
    /// Two vec4 per batch pixel when AOVs are recorded.
    pub(super) aov: Option<Buffer>,
    /// Environment map texels and sampling distribution, kept for the
    /// render: the kernels read it by address (GpuFrame::env_addr).
    pub(super) _env: Option<Buffer>,
    /// The fog's density grid, kept for the render: the kernels read it by
    /// address (GpuFrame::fog_grid_addr).
    pub(super) _fog_grid: Option<Buffer>,
    /// Adaptive sampling's live flags and list (two u32 per batch pixel).
    pub(super) adaptive: Option<Buffer>,
    pub(super) adaptive_opts: Option<AdaptiveOptions>,
    /// Caustic photons: the records, the hash grid's heads (cleared every
    /// pass), and the photon pass's pipeline variant.
    pub(super) photons: Option<Photons>,
}

pub(super) struct Photons {
    pub(super) _records: Buffer,
    pub(super) heads: Buffer,
    pub(super) count: u32,
    pub(super) variant: Variant,
}

/// Records per photon traced: a photon is stored where it lands after a
/// delta scattering, and most end at their first (diffuse) hit.
const PHOTON_RECORDS_PER_PHOTON: u64 = 2;

impl Common {
    /// The per-render bindings both architectures use.
    pub(super) fn bindings(&self) -> Vec<(Binding, &Buffer)> {
        let mut b = vec![
            (Binding::Frame, &self.frame),
            (Binding::Accum, &self.accum),
            (Binding::Stats, &self.stats),
        ];
        if let Some(aov) = &self.aov {
            b.push((Binding::Aov, aov));
        }
        if let Some(a) = &self.adaptive {
            b.push((Binding::Adaptive, a));
        }
        b
    }

    /// Clears what a batch accumulates into (the stats are cleared per pass).
    pub(super) fn clear(&self, rec: &mut crate::vk::command::Recorder) {
        rec.fill_zero(&self.accum);
        if let Some(aov) = &self.aov {
            rec.fill_zero(aov);
        }
    }
}

impl Renderer {
    /// A descriptor set with `list` bound (it must hold the uniform Frame
    /// binding) and every other binding on the dummy buffer.
    pub(super) fn set_with(&self, list: &[(Binding, &Buffer)]) -> Result<DescriptorSet> {
        let list: Vec<(u32, &Buffer)> = list.iter().map(|(b, buf)| (*b as u32, *buf)).collect();
        self.set_in(bindings::LayoutKind::Render, &list)
    }

    /// The descriptor set layout of `kind`.
    pub(super) fn layout(&self, kind: bindings::LayoutKind) -> &DescriptorSetLayout {
        &self.layouts[kind as usize]
    }

    /// A set of `kind`'s layout with `list` bound (binding numbers) and
    /// every other binding on the dummy buffer.
    pub(super) fn set_in(
        &self,
        kind: bindings::LayoutKind,
        list: &[(u32, &Buffer)],
    ) -> Result<DescriptorSet> {
        let mut all = list.to_vec();
        for (n, _) in kind.layout() {
            if !all.iter().any(|(x, _)| *x == n) {
                all.push((n, &self.dummy));
            }
        }
        DescriptorSet::new(&self.device, self.layout(kind), &all)
    }

    pub(super) fn storage(&self, name: &str, bytes: u64) -> Result<Buffer> {
        Buffer::storage(&self.device, name, bytes)
    }

    /// The frame uniform, with the renderer's GGX albedo tables' address
    /// (texture_addr.zw: every kernel that evaluates the BSDF reads them).
    pub(super) fn frame_buffer(&self, frame: &GpuFrame) -> Result<Buffer> {
        let mut frame = *frame;
        let ggx = self.ggx_table.device_address();
        frame.texture_addr[2] = ggx as u32;
        frame.texture_addr[3] = (ggx >> 32) as u32;
        let mut b = Buffer::new(
            &self.device,
            "frame",
            std::mem::size_of::<GpuFrame>() as u64,
            vk::BufferUsageFlags::UNIFORM_BUFFER,
            MemoryLocation::CpuToGpu,
        )?;
        b.write(bytemuck::bytes_of(&frame))?;
        Ok(b)
    }

    /// A set with the scene's buffers, `extra`, and the dummy everywhere else.
    pub(super) fn descriptor_set(
        &self,
        scene: &GpuScene,
        extra: &[(Binding, &Buffer)],
    ) -> Result<DescriptorSet> {
        let mut list: Vec<(u32, &Buffer)> = scene.bindings();
        for (b, buf) in extra {
            list.push((*b as u32, buf));
        }
        for &b in bindings::ALL {
            if !list.iter().any(|(x, _)| *x == b as u32) {
                list.push((b as u32, &self.dummy));
            }
        }
        DescriptorSet::new(
            &self.device,
            self.layout(bindings::LayoutKind::Render),
            &list,
        )
    }

    pub(super) fn common(
        &mut self,
        scene: &GpuScene,
        opts: &RenderOptions,
        rows: u32,
    ) -> Result<Common> {
        if opts.adaptive.is_some() {
            self.ensure(Kernel::Adaptive, SceneFeatures::default())?;
        }
        let mut frame = scene.frame(opts.width, opts.height, opts.spp, opts.seed);
        if let Some(bg) = opts.background {
            frame.background = [bg.x, bg.y, bg.z, 0.0];
        }
        frame.background[3] = opts.clamp.unwrap_or(0.0);
        let mut fog_grid = None;
        if let Some(f) = opts.fog_for(scene) {
            frame.fog = [f.sigma_t.x, f.sigma_t.y, f.sigma_t.z, f.g];
            frame.fog_albedo = [f.albedo.x, f.albedo.y, f.albedo.z, 0.0];
            if let Some((lo, hi)) = f.bounds {
                frame.fog_min = [lo.x, lo.y, lo.z, 1.0];
                frame.fog_max = [hi.x, hi.y, hi.z, 0.0];
            }
            if let Some(whole) = f.density.as_ref().filter(|_| opts.features(scene).fog_grid) {
                // Only the part of the grid that holds the medium (the
                // same field): rays track through that box alone.
                let bounds = f.bounds.ok_or_else(|| {
                    Error::Invalid(
                        "fog: a density grid needs the box it fills (min and max)".into(),
                    )
                })?;
                let (grid, (lo, hi)) = whole.crop_to_support(bounds);
                frame.fog_min = [lo.x, lo.y, lo.z, 1.0];
                frame.fog_max = [hi.x, hi.y, hi.z, 0.0];
                let bytes = grid.data.len() as u64 * 4;
                if bytes > self.device.info.max_buffer_bytes() {
                    return Err(Error::Invalid(format!(
                        "fog: the density grid ({} x {} x {}, {} MiB) is over this device's {} MiB buffer limit",
                        grid.size[0],
                        grid.size[1],
                        grid.size[2],
                        bytes >> 20,
                        self.device.info.max_buffer_bytes() >> 20
                    )));
                }
                frame.fog_albedo[3] = f.majorant();
                let b = self
                    .ctx
                    .upload("fog density grid", bytemuck::cast_slice(&grid.data))?;
                frame.fog_grid_addr = scene_upload::address_pair(&b, &b);
                frame.fog_grid_size = [grid.size[0], grid.size[1], grid.size[2], 0];
                fog_grid = Some(b);
            }
        }
        let pixels = rows as u64 * opts.width as u64;
        if opts.aov {
            frame.counts[3] |= FRAME_AOV;
        }
        if let Some(a) = &opts.adaptive {
            debug_assert!(opts.aov, "adaptive sampling reads the AOV moments");
            frame.counts[3] |= FRAME_ADAPTIVE;
            frame.lens[3] = a.threshold;
        }
        if opts.guide_only {
            frame.counts[3] |= FRAME_GUIDE_ONLY;
        }
        if opts.integrator == Integrator::Radiosity
            && scene.radiosity.as_ref().is_some_and(|r| r.flat)
        {
            frame.counts[3] |= FRAME_RADIOSITY_FLAT;
        }
        // Where the wavefront's passes see each pixel at most once, their
        // radiance adds need no atomics (queue.glsl: radiance_add).
        if opts.integrator == Integrator::Path {
            frame.counts[3] |= FRAME_ONE_PATH;
        }
        if opts.shadow_rays_per_hit(scene) <= 1 {
            frame.counts[3] |= FRAME_ONE_LIGHT_SAMPLE;
        }
        let env = match &opts.env {
            Some(map) => {
                let bytes = map.texels.len() as u64 * 16;
                if bytes > self.device.info.max_buffer_bytes() {
                    return Err(Error::OverLimits(format!(
                        "the {}x{} environment map needs {} MiB, over the device's {} MiB per buffer",
                        map.width,
                        map.height,
                        bytes >> 20,
                        self.device.info.max_buffer_bytes() >> 20
                    )));
                }
                frame.env = [map.width, map.height, 1, 0];
                let mut data: Vec<f32> = bytemuck::cast_slice(&map.texels).to_vec();
                data.extend(map.distribution().data);
                Some(
                    self.ctx
                        .upload("environment", bytemuck::cast_slice(&data))?,
                )
            }
            None => None,
        };
        if let Some(e) = &env {
            frame.env_addr = scene_upload::address_pair(e, e);
        }
        let features = opts.features(scene);
        let photons = match opts.caustics.filter(|_| features.caustics) {
            Some(c) => {
                let records = c.photons as u64 * PHOTON_RECORDS_PER_PHOTON;
                let heads = (records.next_power_of_two()).max(1024);
                let limit = self.device.info.max_buffer_bytes();
                if records * 32 > limit || heads * 4 > limit {
                    return Err(Error::OverLimits(format!(
                        "--caustics {}: the photon records need {} MiB, over the device's {} MiB per buffer",
                        c.photons,
                        (records * 32) >> 20,
                        limit >> 20
                    )));
                }
                let records_buf = self.storage("photon records", records * 32)?;
                let heads_buf = self.storage("photon grid", heads * 4)?;
                frame.photon_addr = scene_upload::address_pair(&records_buf, &heads_buf);
                frame.photon_counts = [c.photons, records as u32, heads as u32 - 1, 0];
                let r = c
                    .radius
                    .unwrap_or_else(|| c.default_radius(scene.bounding_sphere[3]));
                frame.photon[0] = r * r;
                Some(Photons {
                    _records: records_buf,
                    heads: heads_buf,
                    count: c.photons,
                    variant: photon_variant(features),
                })
            }
            None => None,
        };
        Ok(Common {
            photons,
            _env: env,
            _fog_grid: fog_grid,
            frame: self.frame_buffer(&frame)?,
            accum: self.storage("accum", pixels * 16)?,
            stats: self.storage("stats", std::mem::size_of::<GpuStats>() as u64)?,
            aov: if opts.aov {
                Some(self.storage("aov", pixels * AOV_BYTES)?)
            } else {
                None
            },
            adaptive: match opts.adaptive {
                Some(_) => Some(self.storage("adaptive live pixels", pixels * 8)?),
                None => None,
            },
            adaptive_opts: opts.adaptive,
        })
    }

    /// After a sample pass: faults become errors, the pass's counters join
    /// the batch's, progress is reported (with the image so far when a
    /// checkpoint is due). False when the batch's time is up.
    pub(super) fn end_pass(
        &mut self,
        c: &Common,
        report: &mut RenderReport,
        pacer: &mut Pacer,
        batch_stats: &mut StatTotals,
        st: &GpuStats,
        pass: PassEnd,
    ) -> Result<bool> {
        check_faults(st, pass.name)?;
        batch_stats.add(st);
        if let Some(p) = &c.photons {
            batch_stats.add_photons(st.photons, p.count * PHOTON_RECORDS_PER_PHOTON as u32);
        }
        let rays = report.total_rays() + batch_stats.rays();
        let snapshot = pacer.checkpoint_due(pass.samples, pass.spp);
        if snapshot {
            self.read_film_rows(c, report, pass.first_row, pass.rows)?;
        }
        Ok(pacer.after_pass(pass.samples, rays, snapshot.then_some(&report.film)))
    }

    /// Reads a batch's accumulated film rows into the report's film.
    pub(super) fn read_film_rows(
        &mut self,
        c: &Common,
        report: &mut RenderReport,
        first_row: u32,
        batch_rows: u32,
    ) -> Result<()> {
        let w = report.film.width;
        let bytes = self
            .ctx
            .download(&c.accum, batch_rows as u64 * w as u64 * 16)?;
        let data: &[[f32; 4]] = bytemuck::cast_slice(&bytes);
        for (i, px) in data.iter().enumerate() {
            let n = px[3].max(1.0);
            report.film.pixels[first_row as usize * w as usize + i] =
                [px[0] / n, px[1] / n, px[2] / n, px[3]];
        }
        Ok(())
    }

    /// Reads a finished batch's film rows and AOVs, and adds its counters,
    /// into the report.
    pub(super) fn finish_batch(
        &mut self,
        c: &Common,
        report: &mut RenderReport,
        first_row: u32,
        batch_rows: u32,
        totals: &StatTotals,
    ) -> Result<()> {
        let w = report.film.width;
        self.read_film_rows(c, report, first_row, batch_rows)?;
        if let (Some(buf), Some(aovs)) = (&c.aov, report.aov.as_mut()) {
            let bytes = self
                .ctx
                .download(buf, batch_rows as u64 * w as u64 * AOV_BYTES)?;
            let data: &[[f32; 12]] = bytemuck::cast_slice(&bytes);
            let first = first_row as usize * w as usize;
            for (i, px) in data.iter().enumerate() {
                let samples = report.film.pixels[first + i][3].max(1.0);
                let hits = px[7];
                let j = first + i;
                aovs.albedo[j] = [px[0] / samples, px[1] / samples, px[2] / samples];
                let n = glam::Vec3::new(px[4], px[5], px[6]).normalize_or_zero();
                aovs.normal[j] = n.to_array();
                aovs.depth[j] = if hits > 0.0 {
                    px[3] / hits
                } else {
                    f32::INFINITY
                };
                aovs.moments[j] = [px[8] / samples, px[9] / samples];
                aovs.coverage[j] = hits / samples;
                aovs.emitter[j] = px[10] / samples;
            }
        }
        report.primary_rays += totals.primary;
        report.shadow_rays += totals.shadow;
        report.reflect_rays += totals.reflect;
        report.refract_rays += totals.refract;
        report.nan_samples += totals.nan;
        report.photons_stored += totals.photons;
        report.photons_lost += totals.photons_lost;
        Ok(())
    }

    pub(super) fn read_stats(&mut self, stats: &Buffer) -> Result<GpuStats> {
        let bytes = self
            .ctx
            .download(stats, std::mem::size_of::<GpuStats>() as u64)?;
        Ok(*bytemuck::from_bytes(&bytes))
    }
}
