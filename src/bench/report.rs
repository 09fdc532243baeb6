//! The report: Markdown tables, JSON, and the files `--output` writes.

use super::*;

/// The table cells [`race`] measured: camera, diffuse and shadow Mrays/s,
/// nodes and primitives per diffuse ray, and the diffuse rate against a
/// baseline's ("-" without one), ending the row.
pub(super) fn race_cells(
    mrays: [f64; 3],
    work: (f64, f64),
    baseline_diffuse: Option<f64>,
) -> String {
    let ratio = baseline_diffuse
        .map(|b| sig3(mrays[1] / b.max(1e-9)))
        .unwrap_or_else(|| "-".into());
    format!(
        "{} | {} | {} | {:.1} | {:.1} | {} |",
        sig3(mrays[0]),
        sig3(mrays[1]),
        sig3(mrays[2]),
        work.0,
        work.1,
        ratio
    )
}

/// `x` with two decimals, or three significant digits below 0.1 (a grid on
/// the stadium runs at thousandths of a Mray/s).
pub(super) fn sig3(x: f64) -> String {
    if x >= 0.1 || x == 0.0 {
        format!("{x:.2}")
    } else {
        let digits = (2 - x.abs().log10().floor() as i32).clamp(2, 9) as usize;
        format!("{x:.digits$}")
    }
}

impl BenchReport {
    pub(super) fn find(&self, scene: &str, variant: &str, depth: u32) -> Option<&Measurement> {
        self.results
            .iter()
            .find(|m| m.scene == scene && m.variant == variant && m.max_depth == depth)
    }

    /// The Markdown tables the README shows: one section per table, each
    /// present when its benchmark ran.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        for section in [
            Self::scenes_md,
            Self::traversal_md,
            Self::whitted_md,
            Self::passes_md,
            Self::occupancy_md,
            Self::path_md,
            Self::accel_md,
            Self::instancing_md,
            Self::convergence_md,
            Self::denoise_md,
            Self::adaptive_md,
            Self::radiosity_md,
            Self::caustics_md,
            Self::sphere_md,
            Self::pipelines_md,
        ] {
            section(self, &mut s);
        }
        s
    }

    /// The device line and each scene's BVH.
    fn scenes_md(&self, s: &mut String) {
        let _ = writeln!(
            s,
            "Device: {} — driver {}; {}x{}, {} spp per frame, median of {} runs after a warm-up; GPU timestamps.\n",
            self.device, self.driver, self.size, self.size, self.spp, self.runs
        );
        let _ = writeln!(
            s,
            "| scene | triangles | BVH build ms | BVH nodes | BVH depth | SAH cost |"
        );
        let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|");
        for c in &self.scenes {
            let _ = writeln!(
                s,
                "| {} | {} | {:.0} | {} | {} | {:.1} |",
                c.scene, c.triangles, c.bvh_build_ms, c.bvh_nodes, c.bvh_depth, c.sah_cost
            );
        }
    }

    /// The trace kernel alone on each ray set.
    fn traversal_md(&self, s: &mut String) {
        if !self.traversal.is_empty() {
            let _ = writeln!(s, "\nTraversal alone (trace kernel GPU time; camera rays at pixel centres, diffuse = one cosine-distributed bounce from each camera hit; work per ray counted on the GPU; SIMD use = node fetches that did work over those the subgroups paid for):\n");
            let _ = writeln!(
                s,
                "| scene | rays | count | Mrays/s | nodes / ray | primitives / ray | SIMD use |"
            );
            let _ = writeln!(s, "|---|---|---:|---:|---:|---:|---:|");
            for t in &self.traversal {
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {:.2} | {:.2} | {:.2} | {:.0}% |",
                    t.scene,
                    t.rays,
                    t.count,
                    t.mrays,
                    t.nodes_per_ray,
                    t.prims_per_ray,
                    100.0 * t.simd_use
                );
            }
        }
    }

    /// Whitted frames: every architecture at each depth.
    fn whitted_md(&self, s: &mut String) {
        let _ = writeln!(s, "\nWhitted: frame time and throughput (Mrays/s over the frame's GPU time, rays counted on the GPU):\n");
        let _ = writeln!(s, "| scene | depth | megakernel ms | wavefront ms | naive-append ms | wf / mk | mk Mrays/s | wf Mrays/s | primary | shadow | reflect | refract |");
        let _ = writeln!(
            s,
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
        );
        for c in &self.scenes {
            let mut depths: Vec<u32> = self
                .results
                .iter()
                .filter(|m| m.scene == c.scene)
                .map(|m| m.max_depth)
                .collect();
            depths.dedup();
            for d in depths {
                let (Some(mk), Some(wf)) = (
                    self.find(&c.scene, "megakernel", d),
                    self.find(&c.scene, "wavefront", d),
                ) else {
                    continue;
                };
                let naive = self
                    .find(&c.scene, "wavefront-naive", d)
                    .map(|n| format!("{:.1}", n.frame_ms))
                    .unwrap_or_else(|| "-".into());
                let _ = writeln!(
                    s,
                    "| {} | {} | {:.1} | {:.1} | {} | {:.2} | {:.2} | {:.2} | {} | {} | {} | {} |",
                    c.scene,
                    d,
                    mk.frame_ms,
                    wf.frame_ms,
                    naive,
                    wf.frame_ms / mk.frame_ms,
                    mk.mrays_total,
                    wf.mrays_total,
                    wf.primary_rays,
                    wf.shadow_rays,
                    wf.reflect_rays,
                    wf.refract_rays
                );
            }
        }
    }

    /// The wavefront's passes at the deepest depth.
    fn passes_md(&self, s: &mut String) {
        let _ = writeln!(s, "\nWavefront passes at the deepest depth (GPU ms, all depths summed) and isolated throughput:\n");
        let _ = writeln!(s, "| scene | depth | generate | indirect args | extend | shade | shadow | accumulate | primary Mrays/s (extend d0) | shadow Mrays/s (shadow pass) |");
        let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
        for c in &self.scenes {
            let Some(wf) = self
                .results
                .iter()
                .filter(|m| m.scene == c.scene && m.variant == "wavefront")
                .max_by_key(|m| m.max_depth)
            else {
                continue;
            };
            let p = |n: &str| wf.pass_ms.get(n).copied().unwrap_or(0.0);
            let _ = writeln!(
                s,
                "| {} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} |",
                c.scene,
                wf.max_depth,
                p("generate"),
                p("indirect args"),
                p("extend"),
                p("shade"),
                p("shadow"),
                p("accumulate"),
                wf.isolated_primary_mrays,
                wf.isolated_shadow_mrays
            );
        }
    }

    /// The wavefront's queue occupancy per depth.
    fn occupancy_md(&self, s: &mut String) {
        let _ = writeln!(s, "\nQueue occupancy per depth (wavefront, deepest run: rays in / shadow / reflected out / refracted out):\n");
        for c in &self.scenes {
            if let Some(wf) = self
                .results
                .iter()
                .filter(|m| m.scene == c.scene && m.variant == "wavefront")
                .max_by_key(|m| m.max_depth)
            {
                let occ: Vec<String> = wf
                    .occupancy
                    .iter()
                    .enumerate()
                    .map(|(d, o)| {
                        format!(
                            "d{d}: {}/{}/{}/{}",
                            o.rays_in, o.shadow, o.reflect_out, o.refract_out
                        )
                    })
                    .collect();
                let _ = writeln!(s, "- {}: {}", c.scene, occ.join(", "));
            }
        }
    }

    /// Path-traced frames, both architectures.
    fn path_md(&self, s: &mut String) {
        if !self.path_results.is_empty() {
            let _ = writeln!(s, "\nPath tracing (max depth {}, {} spp per frame; Msamples/s = pixel samples per second of GPU time; Mrays/s by ray type):\n", self.path_depth, self.spp);
            let _ = writeln!(s, "| scene | megakernel ms | wavefront ms | wf / mk | mk Msamples/s | wf Msamples/s | wf Mrays/s | primary | shadow | reflect | refract |");
            let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
            let px = (self.size as f64) * (self.size as f64) * self.spp as f64;
            for c in &self.scenes {
                let find = |v: &str| {
                    self.path_results
                        .iter()
                        .find(|m| m.scene == c.scene && m.variant == v)
                };
                let (Some(mk), Some(wf)) = (find("megakernel"), find("wavefront")) else {
                    continue;
                };
                let _ = writeln!(
                    s,
                    "| {} | {:.1} | {:.1} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} |",
                    c.scene,
                    mk.frame_ms,
                    wf.frame_ms,
                    wf.frame_ms / mk.frame_ms,
                    px / (mk.frame_ms * 1e3),
                    px / (wf.frame_ms * 1e3),
                    wf.mrays_total,
                    wf.mrays_primary,
                    wf.mrays_shadow,
                    wf.mrays_reflect,
                    wf.mrays_refract
                );
            }
        }
    }

    /// `--accels`: every structure on every scene.
    fn accel_md(&self, s: &mut String) {
        if !self.accel_tests.is_empty() {
            let _ = writeln!(s, "\nAcceleration structures (`--accels`): the same rays through each (camera = pixel centres, diffuse = one cosine bounce from each camera hit, shadow = any hit towards the light from each camera hit); trace kernel GPU time, median of {} runs, the structures taking turns; nodes = nodes or cells visited per diffuse ray, prims = primitives tested per diffuse ray:\n", self.runs);
            let _ = writeln!(s, "| scene | structure | build ms | MiB | nodes / cells | refs / prim | camera Mrays/s | diffuse Mrays/s | shadow Mrays/s | nodes / ray | prims / ray | diffuse vs BVH |");
            let _ = writeln!(
                s,
                "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
            );
            for t in &self.accel_tests {
                let bvh = self
                    .accel_tests
                    .iter()
                    .find(|b| b.scene == t.scene && b.stats.kind == AccelKind::Bvh);
                let _ = writeln!(
                    s,
                    "| {} | {} | {:.0} | {:.1} | {} | {:.2} | {}",
                    t.scene,
                    t.stats.kind.name(),
                    t.stats.build_ms,
                    t.stats.bytes as f64 / 1048576.0,
                    t.stats.nodes,
                    t.stats.refs_per_prim(),
                    race_cells(
                        [t.camera_mrays, t.diffuse_mrays, t.shadow_mrays],
                        (t.diffuse_nodes_per_ray, t.diffuse_prims_per_ray),
                        bvh.map(|b| b.diffuse_mrays)
                    )
                );
            }
        }
    }

    /// `--instancing`: two-level against flattened.
    fn instancing_md(&self, s: &mut String) {
        if !self.instancing_tests.is_empty() {
            let _ = writeln!(s, "\nInstancing (`--instancing`): forest patches through the two-level BVH and flattened (every instance's triangles copied into one BVH), the same rays, taking turns; median of {} runs; MiB = every scene buffer:\n", self.runs);
            let _ = writeln!(s, "| scene | layout | instances | triangles stored | triangles placed | build ms | MiB | camera Mrays/s | diffuse Mrays/s | shadow Mrays/s | nodes / ray | prims / ray | diffuse vs flattened |");
            let _ = writeln!(
                s,
                "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
            );
            for t in &self.instancing_tests {
                let flat = self
                    .instancing_tests
                    .iter()
                    .find(|f| f.scene == t.scene && f.layout == "flattened");
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} | {} | {:.0} | {:.1} | {}",
                    t.scene,
                    t.layout,
                    t.instances,
                    t.stored_triangles,
                    t.placed_triangles,
                    t.build_ms,
                    t.bytes as f64 / 1048576.0,
                    race_cells(
                        [t.camera_mrays, t.diffuse_mrays, t.shadow_mrays],
                        (t.diffuse_nodes_per_ray, t.diffuse_prims_per_ray),
                        flat.map(|f| f.diffuse_mrays)
                    )
                );
            }
        }
    }

    /// Each architecture's time to the RMSE target.
    fn convergence_md(&self, s: &mut String) {
        if !self.convergence.is_empty() {
            let _ = writeln!(s, "\nTime to reach a relative RMSE of {} against the Mitsuba 3 reference (cornell, 128x128, max depth 8; GPU time of the render that first reaches it):\n", self.convergence[0].target);
            let _ = writeln!(s, "| architecture | spp | GPU s | relative RMSE by spp |");
            let _ = writeln!(s, "|---|---:|---:|---|");
            for c in &self.convergence {
                let curve: Vec<String> = c
                    .curve
                    .iter()
                    .map(|(spp, e, _)| format!("{spp}: {e:.3}"))
                    .collect();
                let _ = writeln!(
                    s,
                    "| {} | {} | {:.2} | {} |",
                    c.variant,
                    c.spp,
                    c.gpu_ms / 1e3,
                    curve.join(", ")
                );
            }
        }
    }

    /// `--denoise`: the quality table.
    fn denoise_md(&self, s: &mut String) {
        if !self.denoise_tests.is_empty() {
            let _ = writeln!(s, "\nDenoiser, adaptive sampling and upscaling against references (square images of the size given, path tracer, max depth 8, wavefront, seed 7; at 128: cornell, cornell-glass and textured_lambert against Mitsuba 3 references, textured against a 2048-spp vkwave render; at other sizes (--denoise-sizes) against vkwave renders of --denoise-reference-spp, whose own error the row \"reference, seed 2\" shows times sqrt(2); \"denoised\": the a-trous filter, \"neural\": the network; relative RMSE and SSIM over all pixels and over the pixels that do not see the light, and relative RMSE after Reinhard's x / (1 + x), so that no one hot pixel decides it; mean spp: path samples per output pixel; GPU time of the render, and of the filter alone):\n");
            let _ = writeln!(s, "| scene | size | spp | image | mean spp | rel. RMSE | rel. RMSE off the light | rel. RMSE tonemapped | SSIM | SSIM off the light | GPU ms | filter ms |");
            let _ = writeln!(
                s,
                "|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|"
            );
            for t in &self.denoise_tests {
                let method = if t.threshold > 0.0 {
                    format!("{} ({:.3})", t.method, t.threshold)
                } else {
                    t.method.clone()
                };
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {method} | {:.1} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.0} | {:.1} |",
                    t.scene,
                    t.size,
                    t.spp,
                    t.mean_spp,
                    t.rel_rmse,
                    t.rel_rmse_off_emitters,
                    t.rel_rmse_tonemapped,
                    t.ssim,
                    t.ssim_off_emitters,
                    t.gpu_ms,
                    t.denoise_ms
                );
            }
        }
    }

    /// `--adaptive`: against uniform sampling.
    fn adaptive_md(&self, s: &mut String) {
        if !self.adaptive_tests.is_empty() {
            let _ = writeln!(s, "\nAdaptive sampling against uniform sampling (128x128, path tracer, max depth 8, seed 7; relative RMSE against cornell's Mitsuba 3 reference, and a 4096-spp vkwave render of spheres, which has no light in view; GPU time of the whole render, and against the same architecture's uniform render; tonemapped: after Reinhard's x / (1 + x)):\n");
            let _ = writeln!(s, "| scene | architecture | sampling | max spp | mean spp | rel. RMSE | rel. RMSE off the light | rel. RMSE tonemapped | GPU ms | time vs uniform |");
            let _ = writeln!(s, "|---|---|---|---:|---:|---:|---:|---:|---:|---:|");
            for t in &self.adaptive_tests {
                let uniform = self
                    .adaptive_tests
                    .iter()
                    .find(|u| u.scene == t.scene && u.arch == t.arch && u.threshold == 0.0)
                    .map_or(f64::NAN, |u| u.gpu_ms);
                let name = if t.threshold > 0.0 {
                    format!("adaptive {}", t.threshold)
                } else {
                    "uniform".to_string()
                };
                let _ = writeln!(
                    s,
                    "| {} | {} | {name} | {} | {:.1} | {:.4} | {:.4} | {:.4} | {:.0} | {:.2} |",
                    t.scene,
                    t.arch,
                    t.max_spp,
                    t.mean_spp,
                    t.rel_rmse,
                    t.rel_rmse_off_emitters,
                    t.rel_rmse_tonemapped,
                    t.gpu_ms,
                    t.gpu_ms / uniform
                );
            }
            for t in self
                .adaptive_tests
                .iter()
                .filter(|t| t.best_fraction.is_some())
            {
                let _ = writeln!(
                    s,
                    "\n{}, {}: the best any per-pixel allocation can need for uniform sampling's squared error off the light, mean(sigma)^2 / mean(sigma^2) from its per-pixel deviations: {:.2} of the samples.",
                    t.scene,
                    t.arch,
                    t.best_fraction.unwrap_or(f64::NAN)
                );
            }
        }
    }

    /// `--caustics`: the path tracer with and without photons.
    fn caustics_md(&self, s: &mut String) {
        if self.caustics_tests.is_empty() {
            return;
        }
        let _ = writeln!(s, "\nCaustic photons against the path tracer alone (the built-in cornell-glass, 128x128, wavefront, max depth 8, seed 7, against its Mitsuba 3 reference; relative RMSE over all pixels, and after Reinhard's x / (1 + x); median GPU ms of the render and of its photon passes; \"path tracer, same time\": the path tracer's rows fitted as RMSE = a / sqrt(GPU time), at the photon render's time):\n");
        let _ = writeln!(s, "| spp | photons a pass | rel. RMSE | rel. RMSE tonemapped | mean vs reference | GPU ms | photon pass ms | path tracer, same time | lower by |");
        let _ = writeln!(s, "|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
        for t in &self.caustics_tests {
            let (same, by) = if t.photons > 0 {
                (
                    format!("{:.4}", t.path_rmse_same_time),
                    format!("{:.2}x", t.path_rmse_same_time / t.rel_rmse.max(1e-12)),
                )
            } else {
                ("-".into(), "-".into())
            };
            let photons = if t.photons > 0 {
                t.photons.to_string()
            } else {
                "none".into()
            };
            let _ = writeln!(
                s,
                "| {} | {photons} | {:.4} | {:.4} | {:.4} | {:.0} | {} | {same} | {by} |",
                t.spp,
                t.rel_rmse,
                t.rel_rmse_tonemapped,
                t.mean_ratio,
                t.gpu_ms,
                if t.photons > 0 {
                    format!("{:.0}", t.photon_ms)
                } else {
                    "-".into()
                }
            );
        }
    }

    /// `--integrators radiosity`: against the path tracer.
    fn radiosity_md(&self, s: &mut String) {
        if !self.radiosity_tests.is_empty() {
            let _ = writeln!(s, "\nRadiosity against the path tracer (the built-in Cornell box, 128x128; relative to the Mitsuba 3 reference off the light; display: {RADIOSITY_DISPLAY_SPP} spp, megakernel, with the ambient term; path tracer: wavefront, max depth 8, seed 7, 1, 2, 4, .. spp):\n");
            let _ = writeln!(s, "| patch size | epsilon | elements | shooting patches | shots | solve GPU ms | solve wall ms | form-factor Mrays/s | display GPU ms | mean vs reference | rel. RMSE off the light | path tracer to the same error | mean within 3% after |");
            let _ = writeln!(
                s,
                "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---|"
            );
            for t in &self.radiosity_tests {
                let path = if t.path_spp > 0 {
                    format!("{} spp, {:.0} GPU ms", t.path_spp, t.path_ms)
                } else {
                    format!("not within {PATH_MAX_SPP} spp")
                };
                let _ = writeln!(
                    s,
                    "| {:.3} | {} | {} | {} | {} | {:.0} | {:.0} | {:.2} | {:.1} | {:.3} | {:.4} | {path} | {} |",
                    t.patch_size,
                    t.epsilon,
                    t.elements,
                    t.shooters,
                    t.iterations,
                    t.solve_gpu_ms,
                    t.solve_wall_ms,
                    t.mrays,
                    t.display_ms,
                    t.mean_ratio,
                    t.rel_rmse_off_emitters,
                    if t.shots_to_mean > 0 {
                        format!("{} shots, {:.0} GPU ms", t.shots_to_mean, t.ms_to_mean)
                    } else {
                        "-".to_string()
                    }
                );
            }
        }
    }

    /// The two ray-sphere tests.
    fn sphere_md(&self, s: &mut String) {
        if !self.sphere_tests.is_empty() {
            let _ = writeln!(s, "\nRay-sphere test, camera rays at pixel centres, closest hit only (trace kernel GPU time):\n");
            let _ = writeln!(s, "| scene | spheres + ellipsoids | algebraic Mrays/s | geometric Mrays/s | geometric / algebraic |");
            let _ = writeln!(s, "|---|---:|---:|---:|---:|");
            for t in &self.sphere_tests {
                let _ = writeln!(
                    s,
                    "| {} | {} | {:.2} | {:.2} | {:.2} |",
                    t.scene,
                    t.spheres_and_ellipsoids,
                    t.algebraic_mrays,
                    t.geometric_mrays,
                    t.geometric_mrays / t.algebraic_mrays
                );
            }
        }
    }

    /// Each pipeline's compile time.
    fn pipelines_md(&self, s: &mut String) {
        let p: Vec<String> = self
            .pipeline_ms
            .iter()
            .map(|(n, ms)| format!("{n} {ms:.0} ms"))
            .collect();
        let _ = writeln!(
            s,
            "\nPipeline creation (driver shader compile): {}.",
            p.join(", ")
        );
    }

    pub fn json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Writes bench.json, bench.md and bench.svg into `dir`.
    pub fn write(&self, dir: &Path) -> Result<()> {
        std::fs::create_dir_all(dir).map_err(|e| Error::Io {
            path: dir.to_path_buf(),
            source: e,
        })?;
        for (name, text) in [
            ("bench.json", self.json()),
            ("bench.md", self.markdown()),
            ("bench.svg", self.chart_svg()),
        ] {
            let p = dir.join(name);
            std::fs::write(&p, text).map_err(|e| Error::Io {
                path: p.clone(),
                source: e,
            })?;
        }
        if !self.accel_tests.is_empty() {
            let p = dir.join("bench-accel.svg");
            std::fs::write(&p, self.accel_chart_svg()).map_err(|e| Error::Io {
                path: p.clone(),
                source: e,
            })?;
        }
        // Raw GpuRay records (origin, tmin, dir, tmax: 8 little-endian f32).
        for (scene, set, rays) in &self.ray_sets {
            let p = dir.join(format!("rays-{scene}-{set}.bin"));
            std::fs::write(&p, bytemuck::cast_slice(rays)).map_err(|e| Error::Io {
                path: p.clone(),
                source: e,
            })?;
        }
        Ok(())
    }
}
