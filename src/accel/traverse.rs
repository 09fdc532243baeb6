//! CPU reference traversal over the flattened GPU nodes: the twin of
//! `shaders/common/traverse.glsl`, step for step (same quantised slab test,
//! same child order and stack discipline, same leaf handling), used by tests
//! to check the GPU and the builder.

use super::intersect::{intersect_sphere, intersect_triangle, safe_inverse, SphereMethod};
use super::shapes::intersect_shape;
use super::{AccelKind, GpuGeometry, BVH_STACK_SIZE};
use crate::gpu_types::*;
use glam::Vec3;

/// A ray's hit: `prim` is a primitive reference, or NO_HIT.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f32,
    pub prim: u32,
    pub u: f32,
    pub v: f32,
    /// The instance record (two-level BVH) whose mesh was hit, or NO_INST.
    pub inst: u32,
}

impl Hit {
    pub fn miss(tmax: f32) -> Hit {
        Hit {
            t: tmax,
            prim: NO_HIT,
            u: 0.0,
            v: 0.0,
            inst: NO_INST,
        }
    }

    pub fn is_hit(&self) -> bool {
        self.prim != NO_HIT
    }
}

fn v3(a: [f32; 4]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

fn intersect_prim(g: &GpuGeometry, r: u32, o: Vec3, d: Vec3, tmin: f32, hit: &mut Hit) -> bool {
    let kind = r >> PRIM_KIND_SHIFT;
    let index = (r & PRIM_INDEX_MASK) as usize;
    let found = if kind == PRIM_TRIANGLE {
        let t = &g.triangles[index];
        intersect_triangle(Vec3::from(t.v0), v3(t.e1), v3(t.e2), o, d, tmin, hit.t)
    } else if kind == PRIM_SPHERE {
        let s = &g.spheres[index];
        intersect_sphere(
            Vec3::from(s.center),
            s.radius,
            o,
            d,
            tmin,
            hit.t,
            SphereMethod::Algebraic,
        )
        .map(|t| (t, 0.0, 0.0))
    } else {
        intersect_shape(
            &g.shapes[index],
            &g.polygon_verts,
            o,
            d,
            tmin,
            hit.t,
            SphereMethod::Algebraic,
        )
        .map(|t| (t, 0.0, 0.0))
    };
    if let Some((t, u, v)) = found {
        *hit = Hit {
            t,
            prim: r,
            u,
            v,
            inst: NO_INST,
        };
        true
    } else {
        false
    }
}

/// Tests leaf slot `slot` with the ray's range cut to (tmin, tmax) (tmax at
/// most `hit.t`); on a hit inside it, `hit` becomes that hit.
pub(crate) fn test_slot(
    g: &GpuGeometry,
    slot: u32,
    o: Vec3,
    d: Vec3,
    tmin: f32,
    tmax: f32,
    hit: &mut Hit,
) -> bool {
    let mut h = *hit;
    h.t = tmax.min(hit.t);
    let found = intersect_prim(g, g.prim_ref(slot as usize), o, d, tmin, &mut h);
    if found {
        *hit = h;
    }
    found
}

/// The sort key of a missed child (traverse.glsl: MISS), beyond any tmax.
const MISS: f32 = 3.0e38;

/// Work counters of one traversal (the cost heatmap's and the bench's).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TraceCost {
    /// Inner nodes fetched (each tests up to BVH_WIDTH boxes).
    pub nodes: u32,
    /// Primitives tested.
    pub prims: u32,
}

/// The slab test of a node's (up to) four quantised child boxes at once, as
/// traverse.glsl does it: with `a = 2^e / d` and `b = (origin - o) / d` per
/// axis, a plane `q` is at `t = q a + b`; the near plane on each axis is the
/// lo plane for a positive direction and the hi plane for a negative one, so
/// an unused child (lo 255 > hi 0) is never entered. Returns each child's
/// entry distance, or None where the ray misses it.
pub fn child_hits(
    n: &GpuBvhNode,
    o: Vec3,
    inv_d: Vec3,
    tmin: f32,
    tmax: f32,
) -> [Option<f32>; BVH_WIDTH] {
    let mut t_enter = [tmin; BVH_WIDTH];
    let mut t_exit = [tmax; BVH_WIDTH];
    for axis in 0..3 {
        let a = (n.exp(axis) as f32).exp2() * inv_d[axis];
        let b = (n.origin[axis] - o[axis]) * inv_d[axis];
        let neg = inv_d[axis] < 0.0;
        for i in 0..BVH_WIDTH {
            let (lo, hi) = n.q(i, axis);
            let (qn, qf) = if neg { (hi, lo) } else { (lo, hi) };
            t_enter[i] = t_enter[i].max(qn as f32 * a + b);
            t_exit[i] = t_exit[i].min(qf as f32 * a + b);
        }
    }
    std::array::from_fn(|i| (t_enter[i] <= t_exit[i]).then_some(t_enter[i]))
}

/// One ray as every structure's CPU traversal takes it: origin, direction,
/// the near end of its interval (the far end is the hit's t), and whether
/// any hit ends it.
#[derive(Clone, Copy, Debug)]
pub struct Query {
    pub o: Vec3,
    pub d: Vec3,
    pub tmin: f32,
    pub any_hit: bool,
}

/// Closest hit in (tmin, tmax), or with `any_hit` the first hit found.
/// Returns the hit and whether the stack overflowed (it must never).
pub fn trace(
    g: &GpuGeometry,
    o: Vec3,
    d: Vec3,
    tmin: f32,
    tmax: f32,
    any_hit: bool,
) -> (Hit, bool) {
    let (hit, overflow, _) = trace_cost(g, o, d, tmin, tmax, any_hit);
    (hit, overflow)
}

/// [`trace`] with its work counters. Step for step the GLSL traversal: an
/// entry is an inner node or a leaf; an inner node's hit children are sorted
/// by entry distance, the nearest is taken next and the others are pushed
/// farthest first.
pub fn trace_cost(
    g: &GpuGeometry,
    o: Vec3,
    d: Vec3,
    tmin: f32,
    tmax: f32,
    any_hit: bool,
) -> (Hit, bool, TraceCost) {
    let mut hit = Hit::miss(tmax);
    let mut cost = TraceCost::default();
    let q = Query {
        o,
        d,
        tmin,
        any_hit,
    };
    let overflow = match g.accel {
        AccelKind::Bvh => trace_bvh(g, &q, &mut hit, &mut cost),
        AccelKind::Grid => {
            super::grid::trace(g, &q, &mut hit, &mut cost);
            false
        }
        AccelKind::Octree => super::octree::trace(g, &q, &mut hit, &mut cost),
        AccelKind::Kdtree => super::kdtree::trace(g, &q, &mut hit, &mut cost),
    };
    if any_hit && hit.is_hit() {
        return (hit, overflow, cost);
    }
    planes_hit(g, o, d, tmin, any_hit, &mut hit);
    (hit, overflow, cost)
}

/// The BVH's loop of [`trace_cost`]; returns whether the stack overflowed.
/// In a two-level BVH (src/accel/two_level.rs) a top-level leaf moves the
/// ray into its instance's object space and walks the mesh's tree on the
/// same stack; the world ray comes back when the stack falls back to the
/// depth it had at the instance.
fn trace_bvh(g: &GpuGeometry, q: &Query, hit: &mut Hit, cost: &mut TraceCost) -> bool {
    let Query {
        o: world_o,
        d: world_d,
        tmin,
        any_hit,
    } = *q;
    let two_level = g.tlas_nodes > 0;
    let (mut o, mut d) = (world_o, world_d);
    let mut inv_d = safe_inverse(d);
    let mut stack = [0u32; BVH_STACK_SIZE];
    let mut sp = 0usize;
    let mut entry = 0u32;
    let mut overflow = false;
    // Inside an instance: the stack depth it started at, and the hits' inst.
    let mut inside: Option<(usize, u32)> = None;
    loop {
        if entry & LEAF_BIT == 0 {
            let n = &g.nodes[entry as usize];
            cost.nodes += 1;
            // The shader's sorting network, comparator for comparator, so
            // ties (children that all contain the origin) order alike.
            let th = child_hits(n, o, inv_d, tmin, hit.t);
            let mut t = th.map(|t| t.unwrap_or(MISS));
            let mut c = n.child;
            for (i, j) in [(0, 1), (2, 3), (0, 2), (1, 3), (1, 2)] {
                if t[j] < t[i] {
                    t.swap(i, j);
                    c.swap(i, j);
                }
            }
            let hit_count = t.iter().filter(|&&t| t != MISS).count();
            if hit_count > 0 {
                let nearest = c[0];
                if sp + hit_count - 1 > BVH_STACK_SIZE {
                    overflow = true;
                } else {
                    for k in (1..hit_count).rev() {
                        stack[sp] = c[k];
                        sp += 1;
                    }
                }
                entry = nearest;
                continue;
            }
        } else if two_level && inside.is_none() {
            // A top-level leaf: consecutive instance records, two node
            // slots each; the rest of the leaf waits on the stack.
            let first = entry & LEAF_FIRST_MASK;
            let count = ((entry >> LEAF_COUNT_SHIFT) & LEAF_COUNT_MASK) + 1;
            if count > 1 {
                if sp == BVH_STACK_SIZE {
                    overflow = true;
                } else {
                    stack[sp] = leaf_entry(first + 2, count - 1);
                    sp += 1;
                }
            }
            let rec = g.instance_record(first);
            if rec.info[1] & INSTANCE_IDENTITY != 0 {
                inside = Some((sp, NO_INST));
            } else {
                (o, d) = to_object(rec, world_o, world_d);
                inv_d = safe_inverse(d);
                inside = Some((sp, first));
            }
            entry = rec.info[0];
            continue;
        } else {
            let first = entry & LEAF_FIRST_MASK;
            let count = ((entry >> LEAF_COUNT_SHIFT) & LEAF_COUNT_MASK) + 1;
            cost.prims += count;
            for slot in first..first + count {
                if intersect_prim(g, g.prim_ref(slot as usize), o, d, tmin, hit) {
                    hit.inst = inside.map_or(NO_INST, |i| i.1);
                    if any_hit {
                        return overflow;
                    }
                }
            }
        }
        if let Some((base, _)) = inside {
            if sp == base {
                inside = None;
                (o, d) = (world_o, world_d);
                inv_d = safe_inverse(d);
            }
        }
        if sp == 0 {
            break;
        }
        sp -= 1;
        entry = stack[sp];
    }
    overflow
}

/// A world ray in an instance's object space, as traverse.glsl moves it:
/// the origin by the world-to-object rows, the direction by their linear
/// part (not normalised, so t is the same parameter in both spaces).
pub fn to_object(rec: &GpuInstance, o: Vec3, d: Vec3) -> (Vec3, Vec3) {
    let r = rec.w2o.map(glam::Vec4::from);
    let oo = Vec3::new(
        r[0].truncate().dot(o) + r[0].w,
        r[1].truncate().dot(o) + r[1].w,
        r[2].truncate().dot(o) + r[2].w,
    );
    let dd = Vec3::new(
        r[0].truncate().dot(d),
        r[1].truncate().dot(d),
        r[2].truncate().dot(d),
    );
    (oo, dd)
}

/// The infinite planes, after the BVH (as traverse.glsl does).
fn planes_hit(g: &GpuGeometry, o: Vec3, d: Vec3, tmin: f32, any_hit: bool, hit: &mut Hit) -> bool {
    let mut found = false;
    for (i, p) in g.planes.iter().enumerate() {
        let n = v3(p.normal_d);
        let dn = n.dot(d);
        if dn.abs() < 1e-30 {
            continue;
        }
        let t = (p.normal_d[3] - n.dot(o)) / dn;
        if t > tmin && t < hit.t {
            *hit = Hit {
                t,
                prim: prim_ref(PRIM_PLANE, i as u32),
                u: 0.0,
                v: 0.0,
                inst: NO_INST,
            };
            found = true;
            if any_hit {
                return true;
            }
        }
    }
    found
}

/// Closest hit by testing every primitive (the reference for `trace`).
pub fn brute_force(g: &GpuGeometry, o: Vec3, d: Vec3, tmin: f32, tmax: f32) -> Hit {
    let mut hit = Hit::miss(tmax);
    let world_triangles = g.meshes.first().map_or(g.triangles.len(), |m| m.start);
    for i in 0..world_triangles {
        intersect_prim(g, prim_ref(PRIM_TRIANGLE, i as u32), o, d, tmin, &mut hit);
    }
    // Every instance's mesh, in its object space.
    for (k, rec) in g.instances.iter().enumerate() {
        if rec.info[1] & INSTANCE_IDENTITY != 0 {
            continue;
        }
        let (oo, dd) = to_object(rec, o, d);
        for i in g.meshes[rec.info[2] as usize].clone() {
            if intersect_prim(g, prim_ref(PRIM_TRIANGLE, i as u32), oo, dd, tmin, &mut hit) {
                hit.inst = (g.tlas_nodes + 2 * k) as u32;
            }
        }
    }
    for i in 0..g.spheres.len() {
        intersect_prim(g, prim_ref(PRIM_SPHERE, i as u32), o, d, tmin, &mut hit);
    }
    for i in 0..g.shapes.len() {
        intersect_prim(g, prim_ref(PRIM_SHAPE, i as u32), o, d, tmin, &mut hit);
    }
    planes_hit(g, o, d, tmin, false, &mut hit);
    hit
}
