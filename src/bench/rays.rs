//! The trace kernel alone on ray sets: camera rays, diffuse bounces
//! (sorted and not), shadow rays; the traversal table.

use super::*;

/// One cosine-distributed bounce from each camera ray's hit (an incoherent
/// ray set like a path tracer's second segment), from a fixed hash so every
/// run and every peer gets the same rays.
pub(super) fn diffuse_rays(camera: &[GpuRay], hits: &TraceResult) -> Vec<GpuRay> {
    let hash = |mut x: u32| {
        x ^= x >> 16;
        x = x.wrapping_mul(0x7feb_352d);
        x ^= x >> 15;
        x = x.wrapping_mul(0x846c_a68b);
        x ^= x >> 16;
        (x >> 8) as f32 / (1u32 << 24) as f32
    };
    camera
        .iter()
        .zip(&hits.hits)
        .zip(&hits.normals)
        .enumerate()
        .filter(|(_, ((_, h), _))| h.prim != crate::gpu_types::NO_HIT)
        .map(|(i, ((ray, h), n))| {
            let o = glam::Vec3::from(ray.origin) + glam::Vec3::from(ray.dir) * h.t;
            let (u1, u2) = (hash(2 * i as u32), hash(2 * i as u32 + 1));
            let (r, phi) = (u1.sqrt(), std::f32::consts::TAU * u2);
            let (t, b) = n.any_orthonormal_pair();
            let d = t * (r * phi.cos()) + b * (r * phi.sin()) + *n * (1.0 - u1).max(0.0).sqrt();
            GpuRay {
                // Off the surface by a relative 1e-4 of the hit distance.
                origin: (o + *n * (1e-4 * h.t.max(1.0))).to_array(),
                tmin: 0.0,
                dir: d.to_array(),
                tmax: 1e30,
            }
        })
        .collect()
}

/// `rays` ordered by direction octant, then by the Morton code of the origin
/// in the rays' bounding box (10 bits per axis): the binning a wavefront
/// could do between passes, to measure what coherence buys the traversal.
pub(super) fn sort_rays(rays: &[GpuRay]) -> Vec<GpuRay> {
    let mut lo = glam::Vec3::splat(f32::MAX);
    let mut hi = glam::Vec3::splat(f32::MIN);
    for r in rays {
        lo = lo.min(r.origin.into());
        hi = hi.max(r.origin.into());
    }
    let scale = 1023.0 / (hi - lo).max(glam::Vec3::splat(1e-12));
    let spread = |v: u32| {
        let mut x = v as u64 & 0x3FF;
        x = (x | (x << 16)) & 0x0300_00FF;
        x = (x | (x << 8)) & 0x0300_F00F;
        x = (x | (x << 4)) & 0x030C_30C3;
        x = (x | (x << 2)) & 0x0924_9249;
        x
    };
    let key = |r: &GpuRay| {
        let c = ((glam::Vec3::from(r.origin) - lo) * scale).as_uvec3();
        let octant = (r.dir[0] < 0.0) as u64
            | ((r.dir[1] < 0.0) as u64) << 1
            | ((r.dir[2] < 0.0) as u64) << 2;
        octant << 30 | spread(c.x) | spread(c.y) << 1 | spread(c.z) << 2
    };
    let mut out = rays.to_vec();
    out.sort_by_key(key);
    out
}

/// Median Mrays/s of `rays` traced with each of `kernels`, from the kernel's
/// GPU time; the kernels take turns run by run (after a warm-up each), like
/// the variants. Also returns the last run of the first kernel.
pub(super) fn trace_mrays<const N: usize>(
    r: &mut Renderer,
    gs: &GpuScene,
    rays: &[GpuRay],
    runs: usize,
    kernels: [Kernel; N],
) -> Result<([f64; N], TraceResult)> {
    let mut first = None;
    for k in kernels {
        let res = r.trace_with(gs, rays, k)?; // warm-up
        first.get_or_insert(res);
    }
    let mut v: [Vec<f64>; N] = std::array::from_fn(|_| Vec::new());
    for _ in 0..runs {
        for (i, &k) in kernels.iter().enumerate() {
            let res = r.trace_with(gs, rays, k)?;
            v[i].push(rays.len() as f64 / res.gpu_ns * 1e3);
        }
    }
    let first = first.ok_or_else(|| Error::Invalid("no trace kernel".into()))?;
    Ok((v.map(|mut x| median(&mut x)), first))
}

/// A shadow ray from each camera hit towards the scene's first punctual
/// light (a directional one: along its direction, unbounded), or the centre
/// of its emitters, or straight up when it has neither.
pub(super) fn shadow_rays(scene: &Scene, camera: &[GpuRay], hits: &TraceResult) -> Vec<GpuRay> {
    use crate::scene::LightKind;
    let emitters = scene
        .triangles
        .iter()
        .filter(|t| {
            scene
                .materials
                .get(t.material as usize)
                .is_some_and(|m| m.emission.max_element() > 0.0)
        })
        .fold((glam::Vec3::ZERO, 0.0f32), |(c, n), t| {
            (c + (t.p[0] + t.p[1] + t.p[2]) / 3.0, n + 1.0)
        });
    camera
        .iter()
        .zip(&hits.hits)
        .zip(&hits.normals)
        .filter(|((_, h), _)| h.prim != crate::gpu_types::NO_HIT)
        .map(|((ray, h), n)| {
            let p = glam::Vec3::from(ray.origin) + glam::Vec3::from(ray.dir) * h.t;
            let (dir, dist) = match scene.lights.first() {
                Some(l) if l.kind == LightKind::Directional => (-l.direction.normalize(), 1e30),
                Some(l) => (
                    (l.position - p).normalize_or_zero(),
                    (l.position - p).length(),
                ),
                None if emitters.1 > 0.0 => {
                    let c = emitters.0 / emitters.1;
                    ((c - p).normalize_or_zero(), (c - p).length())
                }
                None => (glam::Vec3::Y, 1e30),
            };
            let o = p + *n * (1e-4 * h.t.max(1.0)) * n.dot(dir).signum();
            GpuRay {
                origin: o.to_array(),
                tmin: 0.0,
                dir: dir.to_array(),
                tmax: if dist < 1e30 {
                    dist * (1.0 - 1e-4)
                } else {
                    1e30
                },
            }
        })
        .collect()
}

/// The traversal table of one scene: camera rays, diffuse bounces, and the
/// bounces as occlusion queries.
pub(super) fn traversal_tests(
    r: &mut Renderer,
    gs: &GpuScene,
    o: &BenchOptions,
    ray_sets: &mut Vec<(String, String, Vec<GpuRay>)>,
) -> Result<Vec<TraversalTest>> {
    let camera = crate::render::camera_rays(&gs.camera, o.size, o.size);
    let ([mrays], camera_hits) = trace_mrays(r, gs, &camera, o.runs, [Kernel::TraceClosest])?;
    let diffuse = diffuse_rays(&camera, &camera_hits);
    let test = |rays: &str, count, mrays, res: &TraceResult| {
        let n = res.cost.len().max(1) as f64;
        let nodes: u64 = res.cost.iter().map(|c| c.nodes as u64).sum();
        let prims: u64 = res.cost.iter().map(|c| c.prims as u64).sum();
        let paid: u64 = res.subgroup_nodes.iter().map(|&m| m as u64).sum();
        TraversalTest {
            scene: gs.name.clone(),
            rays: rays.into(),
            count,
            mrays,
            nodes_per_ray: nodes as f64 / n,
            prims_per_ray: prims as f64 / n,
            simd_use: nodes as f64 / paid.max(1) as f64,
        }
    };
    let mut out = vec![test("camera", camera.len(), mrays, &camera_hits)];
    if !diffuse.is_empty() {
        let ([closest], res) = trace_mrays(r, gs, &diffuse, o.runs, [Kernel::TraceClosest])?;
        out.push(test("diffuse", diffuse.len(), closest, &res));
        let sorted = sort_rays(&diffuse);
        let ([closest], res) = trace_mrays(r, gs, &sorted, o.runs, [Kernel::TraceClosest])?;
        out.push(test("diffuse, sorted", sorted.len(), closest, &res));
        let ([any], res) = trace_mrays(r, gs, &diffuse, o.runs, [Kernel::TraceAny])?;
        out.push(test("diffuse any-hit", diffuse.len(), any, &res));
    }
    ray_sets.push((gs.name.clone(), "camera".into(), camera));
    ray_sets.push((gs.name.clone(), "diffuse".into(), diffuse));
    Ok(out)
}
