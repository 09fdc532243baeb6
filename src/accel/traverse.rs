//! CPU reference traversal over the flattened GPU nodes: the twin of
//! `shaders/common/traverse.glsl`, step for step (same stack discipline, same
//! leaf handling), used by tests to check the GPU and the builder.

use super::intersect::{
    intersect_aabb, intersect_sphere, intersect_triangle, safe_inverse, SphereMethod,
};
use super::shapes::intersect_shape;
use super::{GpuGeometry, BVH_STACK_SIZE};
use crate::gpu_types::*;
use glam::Vec3;

/// A ray's hit: `prim` is a primitive reference, or NO_HIT.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f32,
    pub prim: u32,
    pub u: f32,
    pub v: f32,
}

impl Hit {
    pub fn miss(tmax: f32) -> Hit {
        Hit {
            t: tmax,
            prim: NO_HIT,
            u: 0.0,
            v: 0.0,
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
        *hit = Hit { t, prim: r, u, v };
        true
    } else {
        false
    }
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
    let mut hit = Hit::miss(tmax);
    let inv_d = safe_inverse(d);
    let mut stack = [0u32; BVH_STACK_SIZE];
    let mut sp = 0usize;
    let mut node = 0usize;
    let mut overflow = false;
    let leaf = |first: u32, count: u32, hit: &mut Hit| {
        let mut found = false;
        for i in first..first + count {
            if intersect_prim(g, g.prim_refs[i as usize], o, d, tmin, hit) {
                found = true;
                if any_hit {
                    return true;
                }
            }
        }
        found
    };
    loop {
        let n = &g.nodes[node];
        let tl = intersect_aabb(n.l_min.into(), n.l_max.into(), o, inv_d, tmin, hit.t);
        let tr = intersect_aabb(n.r_min.into(), n.r_max.into(), o, inv_d, tmin, hit.t);
        let mut hl = tl.is_some();
        let mut hr = tr.is_some();
        let (tl, tr) = (tl.unwrap_or(0.0), tr.unwrap_or(0.0));
        if hl && n.l_count > 0 {
            if leaf(n.l_child, n.l_count, &mut hit) && any_hit {
                return (hit, overflow);
            }
            hl = false;
        }
        if hr && n.r_count > 0 {
            if leaf(n.r_child, n.r_count, &mut hit) && any_hit {
                return (hit, overflow);
            }
            hr = false;
            hl = hl && tl <= hit.t;
        }
        if hl && hr {
            let left_first = tl <= tr;
            let (near, far) = if left_first {
                (n.l_child, n.r_child)
            } else {
                (n.r_child, n.l_child)
            };
            if sp < BVH_STACK_SIZE {
                stack[sp] = far;
                sp += 1;
            } else {
                overflow = true;
            }
            node = near as usize;
        } else if hl {
            node = n.l_child as usize;
        } else if hr {
            node = n.r_child as usize;
        } else {
            if sp == 0 {
                break;
            }
            sp -= 1;
            node = stack[sp] as usize;
        }
    }
    if planes_hit(g, o, d, tmin, any_hit, &mut hit) && any_hit {
        return (hit, overflow);
    }
    (hit, overflow)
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
    for i in 0..g.triangles.len() {
        intersect_prim(g, prim_ref(PRIM_TRIANGLE, i as u32), o, d, tmin, &mut hit);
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
