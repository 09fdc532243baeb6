//! A made-up report with rows in every table, for the report's and the
//! charts' tests.

use super::*;

/// A report with two rows in every table, the numbers made up.
pub(super) fn sample_report() -> BenchReport {
    let m = |scene: &str, variant: &str, depth: u32, ms: f64| Measurement {
        scene: scene.into(),
        variant: variant.into(),
        max_depth: depth,
        frame_ms: ms,
        mrays_total: 10.0 / ms,
        primary_rays: 1000,
        shadow_rays: 900,
        reflect_rays: 80,
        refract_rays: 70,
        mrays_primary: 1.5,
        mrays_shadow: 1.25,
        mrays_reflect: 0.125,
        mrays_refract: 0.0625,
        pass_ms: [("extend", 2.5), ("shade", 1.5), ("generate", 0.25)]
            .into_iter()
            .map(|(k, v)| (k.to_string(), v * ms / 10.0))
            .collect(),
        isolated_primary_mrays: 3.5,
        isolated_shadow_mrays: 4.5,
        occupancy: vec![
            DepthOccupancy {
                rays_in: 100,
                shadow: 90,
                reflect_out: 9,
                refract_out: 8,
            },
            DepthOccupancy {
                rays_in: 17,
                shadow: 12,
                reflect_out: 1,
                refract_out: 0,
            },
        ],
        batches: 1,
    };
    let scenes = ["cornell", "spheres"];
    let mut results = Vec::new();
    let mut path_results = Vec::new();
    for (i, s) in scenes.iter().enumerate() {
        for d in [1, 8] {
            for (j, v) in ["megakernel", "wavefront", "wavefront-naive"]
                .iter()
                .enumerate()
            {
                results.push(m(s, v, d, 10.0 + i as f64 + j as f64 * 0.5 + d as f64));
            }
        }
        path_results.push(m(s, "megakernel", 8, 20.0 + i as f64));
        path_results.push(m(s, "wavefront", 8, 22.0 + i as f64));
    }
    let accel = |kind: AccelKind, ms: f64| AccelStats {
        kind,
        prims: 1000,
        nodes: 500,
        leaves: 250,
        refs: 1200,
        max_depth: 20,
        bytes: 3 << 20,
        build_ms: ms,
    };
    BenchReport {
        device: "llvmpipe (LLVM 15.0.6, 256 bits)".into(),
        driver: "Mesa 25.0.7".into(),
        size: 64,
        spp: 1,
        runs: 3,
        pipeline_ms: vec![("trace".into(), 812.0), ("shade".into(), 3140.0)],
        scenes: scenes
            .iter()
            .map(|s| SceneInfo {
                scene: s.to_string(),
                triangles: 36,
                spheres: 2,
                bvh_build_ms: 0.4,
                bvh_nodes: 71,
                bvh_depth: 9,
                sah_cost: 12.25,
            })
            .collect(),
        results,
        path_results,
        path_depth: 8,
        convergence: ["megakernel", "wavefront"]
            .iter()
            .map(|v| Convergence {
                variant: v.to_string(),
                target: 0.05,
                curve: vec![(1, 0.5, 10.0), (2, 0.25, 20.0), (4, 0.04, 40.0)],
                spp: 4,
                gpu_ms: 40.0,
            })
            .collect(),
        sphere_tests: scenes
            .iter()
            .map(|s| SphereTest {
                scene: s.to_string(),
                spheres_and_ellipsoids: 7,
                algebraic_mrays: 10.0,
                geometric_mrays: 11.0,
            })
            .collect(),
        traversal: ["camera", "diffuse"]
            .iter()
            .map(|r| TraversalTest {
                scene: "cornell".into(),
                rays: r.to_string(),
                count: 4096,
                mrays: 12.5,
                nodes_per_ray: 8.25,
                prims_per_ray: 3.5,
                simd_use: 0.625,
            })
            .collect(),
        accel_tests: [(AccelKind::Bvh, 1.0), (AccelKind::Grid, 2.0)]
            .iter()
            .map(|&(k, ms)| AccelTest {
                scene: "cornell".into(),
                stats: accel(k, ms),
                camera_mrays: 10.0 / ms,
                diffuse_mrays: 5.0 / ms,
                shadow_mrays: 0.05 / ms,
                diffuse_nodes_per_ray: 9.5,
                diffuse_prims_per_ray: 4.5,
            })
            .collect(),
        instancing_tests: ["two-level", "flattened"]
            .iter()
            .enumerate()
            .map(|(i, l)| InstancingTest {
                scene: "forest-4".into(),
                layout: l.to_string(),
                instances: 16,
                stored_triangles: 1000 * (1 + 15 * i),
                placed_triangles: 16000,
                build_ms: 5.0 + i as f64,
                bytes: 1 << (20 + i),
                camera_mrays: 4.0,
                diffuse_mrays: 2.0 + i as f64,
                shadow_mrays: 3.0,
                diffuse_nodes_per_ray: 20.0,
                diffuse_prims_per_ray: 6.0,
            })
            .collect(),
        denoise_tests: [("raw", 0.0), ("adaptive", 0.015)]
            .iter()
            .map(|&(method, threshold)| DenoiseTest {
                scene: "cornell".into(),
                size: 128,
                spp: 4,
                method: method.into(),
                threshold,
                mean_spp: 4.0,
                rel_rmse: 0.25,
                rel_rmse_off_emitters: 0.125,
                rel_rmse_tonemapped: 0.1875,
                ssim: 0.5,
                ssim_off_emitters: 0.625,
                gpu_ms: 33.0,
                denoise_ms: 1.5,
            })
            .collect(),
        adaptive_tests: [(0.0, Some(0.75)), (0.05, None)]
            .iter()
            .map(|&(threshold, best_fraction)| AdaptiveTest {
                scene: "cornell".into(),
                arch: "wavefront".into(),
                threshold,
                max_spp: 256,
                mean_spp: 100.0,
                rel_rmse: 0.03,
                rel_rmse_off_emitters: 0.02,
                rel_rmse_tonemapped: 0.015,
                gpu_ms: 500.0 - 200.0 * threshold as f64,
                best_fraction,
            })
            .collect(),
        radiosity_tests: [0, 4]
            .iter()
            .map(|&shots| RadiosityTest {
                patch_size: 0.05,
                epsilon: 0.01,
                elements: 4000,
                shooters: 250,
                iterations: 300,
                solve_gpu_ms: 900.0,
                solve_wall_ms: 1500.0,
                mrays: 50.0,
                display_ms: 2.5,
                mean_ratio: 0.98,
                rel_rmse_off_emitters: 0.04,
                path_spp: shots * 16,
                path_ms: 300.0,
                shots_to_mean: shots,
                ms_to_mean: 12.0,
            })
            .collect(),
        caustics_tests: [(64, 0, 0.0), (64, 8192, 0.25)]
            .iter()
            .map(|&(spp, photons, same)| CausticsTest {
                spp,
                photons,
                rel_rmse: if photons > 0 { 0.1 } else { 0.3 },
                rel_rmse_tonemapped: 0.08,
                mean_ratio: 0.996,
                gpu_ms: 1500.0,
                photon_ms: 120.0,
                path_rmse_same_time: same,
            })
            .collect(),
        ray_sets: Vec::new(),
    }
}

/// Every table's introduction (a phrase of it) and a row of it.
const SECTIONS: [(&str, &str); 15] = [
    ("Device: llvmpipe", "| cornell | 36 | 0 | 71 | 9 | 12.2 |"),
    (
        "Traversal alone",
        "| cornell | diffuse | 4096 | 12.50 | 8.25 | 3.50 | 62% |",
    ),
    (
        "Whitted: frame time",
        "| spheres | 8 | 19.0 | 19.5 | 20.0 |",
    ),
    (
        "Wavefront passes",
        "| spheres | 8 | 0.49 | 0.00 | 4.88 | 2.92 |",
    ),
    (
        "Queue occupancy",
        "- cornell: d0: 100/90/9/8, d1: 17/12/1/0",
    ),
    (
        "Path tracing (max depth 8",
        "| cornell | 20.0 | 22.0 | 1.10 |",
    ),
    (
        "Acceleration structures",
        "| cornell | grid | 2 | 3.0 | 500 | 1.20 | 5.00 | 2.50 | 0.0250 | 9.5 | 4.5 | 0.50 |",
    ),
    (
        "Instancing (`--instancing`)",
        "| forest-4 | flattened | 16 | 16000 | 16000 | 6 | 2.0 |",
    ),
    (
        "Time to reach a relative RMSE of 0.05",
        "| wavefront | 4 | 0.04 | 1: 0.500, 2: 0.250, 4: 0.040 |",
    ),
    (
        "Denoiser, adaptive sampling and upscaling",
        "| cornell | 128 | 4 | adaptive (0.015) | 4.0 | 0.2500 |",
    ),
    (
        "Adaptive sampling against uniform",
        "| cornell | wavefront | adaptive 0.05 | 256 | 100.0 |",
    ),
    (
        "Radiosity against the path tracer",
        "| 0.050 | 0.01 | 4000 | 250 | 300 | 900 | 1500 |",
    ),
    (
        "Caustic photons against the path tracer alone",
        "| 64 | 8192 | 0.1000 | 0.0800 | 0.9960 | 1500 | 120 | 0.2500 | 2.50x |",
    ),
    ("Ray-sphere test", "| spheres | 7 | 10.00 | 11.00 | 1.10 |"),
    ("Pipeline creation", "trace 812 ms, shade 3140 ms."),
];

#[test]
fn markdown_has_every_table_with_its_rows() {
    let md = sample_report().markdown();
    let mut at = 0;
    for (intro, row) in SECTIONS {
        let found = md[at..]
            .find(intro)
            .unwrap_or_else(|| panic!("no section '{intro}' after byte {at}:\n{md}"));
        at += found;
        assert!(md.contains(row), "no row '{row}' in:\n{md}");
    }
    // The one-line result under the adaptive table.
    assert!(md.contains("cornell, wavefront: the best any per-pixel allocation"));
}

#[test]
fn an_empty_report_has_only_its_header_and_pipeline_line() {
    let mut r = sample_report();
    r.results.clear();
    r.path_results.clear();
    r.convergence.clear();
    r.sphere_tests.clear();
    r.traversal.clear();
    r.accel_tests.clear();
    r.instancing_tests.clear();
    r.denoise_tests.clear();
    r.adaptive_tests.clear();
    r.radiosity_tests.clear();
    r.caustics_tests.clear();
    let md = r.markdown();
    for (intro, _) in &SECTIONS[1..] {
        let always = [
            "Whitted: frame time",
            "Wavefront passes",
            "Queue occupancy",
            "Pipeline creation",
        ];
        assert_eq!(
            md.contains(intro),
            always.contains(intro),
            "'{intro}' in:\n{md}"
        );
    }
    // The charts of no data are drawn (empty), not an error.
    for svg in [r.chart_svg(), r.accel_chart_svg()] {
        assert!(svg.starts_with("<svg") && !svg.contains("chart:"), "{svg}");
    }
}

#[test]
fn charts_draw_every_series_with_its_legend() {
    let r = sample_report();
    let lines = r.chart_svg();
    assert!(!lines.contains("chart:"), "{lines}");
    for scene in ["cornell", "spheres"] {
        for variant in ["megakernel", "wavefront", "wavefront-naive"] {
            let label = format!("\n{scene} {variant}\n");
            assert!(lines.contains(&label), "{scene} {variant}");
        }
    }
    assert!(
        lines.contains("10 ms") && lines.contains("100 ms"),
        "decade ticks"
    );
    let bars = r.accel_chart_svg();
    assert!(!bars.contains("chart:"), "{bars}");
    // The structures measured, and no other, in the legend.
    for (kind, shown) in [("bvh", true), ("grid", true), ("octree", false)] {
        assert_eq!(bars.contains(&format!("\n{kind}\n")), shown, "{kind}");
    }
    // A bar and a legend swatch in each structure's colour.
    for colour in ["#1F77B4", "#D62728"] {
        let n = bars.matches(&format!("fill=\"{colour}\"")).count();
        assert_eq!(n, 2, "{colour}");
    }
}
