//! `vkwave bench`: frame time and ray throughput from GPU timestamps, median of
//! several runs after a warm-up, for every architecture in the same run.

use crate::error::{Error, Result};
use crate::render::{Arch, RenderOptions, RenderReport, Renderer};
use crate::scene::Scene;
use std::fmt::Write as _;
use std::path::Path;

#[derive(Clone, Debug)]
pub struct BenchOptions {
    pub scenes: Vec<String>,
    pub size: u32,
    pub runs: usize,
    pub spp: u32,
}

impl Default for BenchOptions {
    fn default() -> Self {
        BenchOptions {
            scenes: vec!["cornell".into(), "heavy".into()],
            size: 1024,
            runs: 5,
            spp: 1,
        }
    }
}

#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct SceneResult {
    pub scene: String,
    pub triangles: usize,
    pub spheres: usize,
    pub bvh_build_ms: f64,
    pub bvh_nodes: usize,
    pub bvh_leaves: usize,
    pub bvh_depth: usize,
    pub sah_cost: f32,
    /// Median GPU ms of one megakernel frame.
    pub frame_ms: f64,
    /// Megakernel: all rays (primary + shadow) per second of GPU time.
    pub mk_mrays: f64,
    /// Two-pass: primary rays per second of the primary pass alone.
    pub primary_mrays: f64,
    /// Two-pass: shadow rays per second of the shadow pass alone.
    pub shadow_mrays: f64,
    pub twopass_frame_ms: f64,
    pub primary_rays: u64,
    pub shadow_rays: u64,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct BenchReport {
    pub device: String,
    pub driver: String,
    pub size: u32,
    pub spp: u32,
    pub runs: usize,
    pub pipeline_ms: Vec<(String, f64)>,
    pub results: Vec<SceneResult>,
}

pub fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn render(
    r: &mut Renderer,
    s: &crate::render::GpuScene,
    o: &BenchOptions,
    arch: Arch,
) -> Result<RenderReport> {
    r.render(
        s,
        &RenderOptions {
            width: o.size,
            height: o.size,
            spp: o.spp,
            seed: 1,
            arch,
            max_batch_rows: None,
        },
        &mut |_, _| {},
    )
}

pub fn run(r: &mut Renderer, o: &BenchOptions, log: &mut dyn FnMut(&str)) -> Result<BenchReport> {
    if o.runs == 0 {
        return Err(Error::Invalid("--runs must be at least 1".into()));
    }
    let mut results = Vec::new();
    for name in &o.scenes {
        log(&format!("{name}: loading and building the BVH"));
        let scene = Scene::load(name)?;
        let gs = r.upload(&scene)?;
        let mut res = SceneResult {
            scene: name.clone(),
            triangles: gs.triangle_count,
            spheres: gs.sphere_count,
            bvh_build_ms: gs.bvh.build_ms,
            bvh_nodes: gs.bvh.nodes,
            bvh_leaves: gs.bvh.leaves,
            bvh_depth: gs.bvh.max_depth,
            sah_cost: gs.bvh.sah_cost,
            ..Default::default()
        };
        // Warm-up (also creates the pipelines).
        render(r, &gs, o, Arch::Megakernel)?;
        render(r, &gs, o, Arch::TwoPass)?;
        let (mut frame, mut mk, mut prim, mut shad, mut tp) =
            (vec![], vec![], vec![], vec![], vec![]);
        for run in 0..o.runs {
            log(&format!("{name}: run {}/{}", run + 1, o.runs));
            let m = render(r, &gs, o, Arch::Megakernel)?;
            let ns = m.gpu_ns(&["megakernel"]);
            frame.push(ns / 1e6);
            mk.push((m.primary_rays + m.shadow_rays) as f64 / ns * 1e3);
            let t = render(r, &gs, o, Arch::TwoPass)?;
            let pn = t.gpu_ns(&["raycast primary"]);
            let sn = t.gpu_ns(&["raycast shadow"]);
            prim.push(t.primary_rays as f64 / pn * 1e3);
            shad.push(t.shadow_rays as f64 / sn * 1e3);
            tp.push((pn + sn) / 1e6);
            res.primary_rays = t.primary_rays;
            res.shadow_rays = t.shadow_rays;
        }
        res.frame_ms = median(&mut frame);
        res.mk_mrays = median(&mut mk);
        res.primary_mrays = median(&mut prim);
        res.shadow_mrays = median(&mut shad);
        res.twopass_frame_ms = median(&mut tp);
        results.push(res);
    }
    let info = &r.device.info;
    Ok(BenchReport {
        device: format!("{} ({})", info.name, info.type_name()),
        driver: info.driver.clone(),
        size: o.size,
        spp: o.spp,
        runs: o.runs,
        pipeline_ms: r
            .pipeline_times()
            .into_iter()
            .map(|(n, d)| (n.to_string(), d.as_secs_f64() * 1e3))
            .collect(),
        results,
    })
}

impl BenchReport {
    /// The Markdown table the README shows.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "Device: {} — driver {}; {}x{}, {} spp per frame, median of {} runs after a warm-up; GPU timestamps.\n",
            self.device, self.driver, self.size, self.size, self.spp, self.runs
        );
        let _ = writeln!(s, "| scene | triangles | BVH build ms | BVH nodes | SAH cost | megakernel ms/frame | megakernel Mrays/s (all) | primary Mrays/s | shadow Mrays/s | two-pass ms/frame |");
        let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
        for r in &self.results {
            let _ = writeln!(
                s,
                "| {} | {} | {:.0} | {} | {:.1} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} |",
                r.scene,
                r.triangles,
                r.bvh_build_ms,
                r.bvh_nodes,
                r.sah_cost,
                r.frame_ms,
                r.mk_mrays,
                r.primary_mrays,
                r.shadow_mrays,
                r.twopass_frame_ms
            );
        }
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
        s
    }

    pub fn json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Writes bench.json and bench.md into `dir`.
    pub fn write(&self, dir: &Path) -> Result<()> {
        std::fs::create_dir_all(dir).map_err(|e| Error::Io {
            path: dir.to_path_buf(),
            source: e,
        })?;
        for (name, text) in [("bench.json", self.json()), ("bench.md", self.markdown())] {
            let p = dir.join(name);
            std::fs::write(&p, text).map_err(|e| Error::Io {
                path: p.clone(),
                source: e,
            })?;
        }
        Ok(())
    }
}
