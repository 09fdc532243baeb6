//! `--accels` and `--instancing`: the same rays through structures built
//! different ways, taking turns.

use super::*;

/// `--accels`: every structure on `scene`, built and uploaded side by side,
/// the same camera, diffuse and shadow rays traced through each (rays from
/// the first structure's hits), the structures taking turns run by run.
pub(super) fn accel_tests(
    r: &mut Renderer,
    scene: &Scene,
    o: &BenchOptions,
    log: &mut dyn FnMut(&str),
) -> Result<Vec<AccelTest>> {
    let mut uploaded = Vec::new();
    for &a in &o.accels {
        log(&format!("{}: building the {}", scene.name, a.name()));
        uploaded.push(r.upload_with(scene, a)?);
    }
    log(&format!(
        "{}: tracing through {} structures",
        scene.name,
        uploaded.len()
    ));
    let raced = race(r, scene, &uploaded, o)?;
    Ok(uploaded
        .iter()
        .zip(raced)
        .map(|(gs, t)| AccelTest {
            scene: gs.name.clone(),
            stats: gs.accel.clone(),
            camera_mrays: t.mrays[0],
            diffuse_mrays: t.mrays[1],
            shadow_mrays: t.mrays[2],
            diffuse_nodes_per_ray: t.work.0,
            diffuse_prims_per_ray: t.work.1,
        })
        .collect())
}

/// One uploaded scene's figures in [`race`]: camera, diffuse and shadow
/// Mrays/s (medians), and nodes / primitives per diffuse ray.
pub(super) struct Raced {
    mrays: [f64; 3],
    work: (f64, f64),
}

/// The same camera, diffuse and shadow rays (from the first upload's hits;
/// shadow rays towards `scene`'s light) through each of `uploaded` (the
/// same scene stored different ways), taking turns run by run.
pub(super) fn race(
    r: &mut Renderer,
    scene: &Scene,
    uploaded: &[GpuScene],
    o: &BenchOptions,
) -> Result<Vec<Raced>> {
    let Some(first) = uploaded.first() else {
        return Ok(Vec::new());
    };
    let camera = crate::render::camera_rays(&first.camera, o.size, o.size);
    let camera_hits = r.trace_with(first, &camera, Kernel::TraceClosest)?;
    let diffuse = diffuse_rays(&camera, &camera_hits);
    let shadow = shadow_rays(scene, &camera, &camera_hits);
    let sets = [
        (camera, Kernel::TraceClosest),
        (diffuse, Kernel::TraceClosest),
        (shadow, Kernel::TraceAny),
    ];
    let mut mrays = vec![[Vec::new(), Vec::new(), Vec::new()]; uploaded.len()];
    let mut work = vec![(0.0, 0.0); uploaded.len()];
    for run in 0..=o.runs {
        for (i, gs) in uploaded.iter().enumerate() {
            for (k, (rays, kernel)) in sets.iter().enumerate() {
                if rays.is_empty() {
                    continue;
                }
                let res = r.trace_with(gs, rays, *kernel)?;
                if run == 0 {
                    // The warm-up run counts the work.
                    if k == 1 {
                        let n = res.cost.len().max(1) as f64;
                        work[i] = (
                            res.cost.iter().map(|c| c.nodes as f64).sum::<f64>() / n,
                            res.cost.iter().map(|c| c.prims as f64).sum::<f64>() / n,
                        );
                    }
                    continue;
                }
                mrays[i][k].push(rays.len() as f64 / res.gpu_ns * 1e3);
            }
        }
    }
    Ok(mrays
        .into_iter()
        .zip(work)
        .map(|(m, work)| Raced {
            mrays: m.map(|mut v| median(&mut v)),
            work,
        })
        .collect())
}

/// `--instancing`: each forest patch through its two-level BVH and
/// flattened (every instance's triangles copied into one single-level
/// BVH), on the same rays, taking turns; then the full forest, which only
/// the two-level BVH can hold.
pub(super) fn instancing_tests(
    r: &mut Renderer,
    o: &BenchOptions,
    log: &mut dyn FnMut(&str),
) -> Result<Vec<InstancingTest>> {
    use crate::scene::forest;
    let mut out = Vec::new();
    let mut sides = o.instancing_sides.clone();
    sides.retain(|&s| s != forest::FOREST_SIDE);
    sides.push(forest::FOREST_SIDE);
    for side in sides {
        let scene = forest::forest_with(side);
        let mut layouts = vec![("two-level", scene.clone())];
        if side != forest::FOREST_SIDE {
            layouts.push(("flattened", scene.flattened()?));
        }
        let mut uploaded = Vec::new();
        for (name, s) in &layouts {
            log(&format!("{}: building the {name} BVH", scene.name));
            uploaded.push(r.upload(s)?);
        }
        log(&format!("{}: tracing", scene.name));
        let raced = race(r, &scene, &uploaded, o)?;
        for (((layout, s), gs), t) in layouts.iter().zip(&uploaded).zip(raced) {
            out.push(InstancingTest {
                scene: scene.name.clone(),
                layout: layout.to_string(),
                instances: scene.instancing.instances.len(),
                stored_triangles: s.triangles.len(),
                placed_triangles: scene.placed_triangle_count(),
                build_ms: gs.accel.build_ms,
                bytes: gs.bytes,
                camera_mrays: t.mrays[0],
                diffuse_mrays: t.mrays[1],
                shadow_mrays: t.mrays[2],
                diffuse_nodes_per_ray: t.work.0,
                diffuse_prims_per_ray: t.work.1,
            });
        }
    }
    Ok(out)
}
