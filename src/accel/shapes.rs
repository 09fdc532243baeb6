//! CPU twins of `shaders/common/shapes.glsl`: analytic shapes intersected in
//! object space, normals back by the inverse transpose.

use super::intersect::{intersect_sphere, quadratic_roots, safe_inverse, SphereMethod};
use crate::gpu_types::*;
use glam::{Vec2, Vec3};

pub fn point_to_object(s: &GpuShape, p: Vec3) -> Vec3 {
    let r = |i: usize| Vec3::from_slice(&s.w2o[i][..3]).dot(p) + s.w2o[i][3];
    Vec3::new(r(0), r(1), r(2))
}

pub fn dir_to_object(s: &GpuShape, d: Vec3) -> Vec3 {
    let r = |i: usize| Vec3::from_slice(&s.w2o[i][..3]).dot(d);
    Vec3::new(r(0), r(1), r(2))
}

pub fn normal_to_world(s: &GpuShape, n: Vec3) -> Vec3 {
    let row = |i: usize| Vec3::from_slice(&s.w2o[i][..3]);
    (n.x * row(0) + n.y * row(1) + n.z * row(2)).normalize()
}

fn polygon_inside(s: &GpuShape, verts: &[[f32; 4]], p: Vec2) -> bool {
    let first = s.info[2] as usize;
    let count = s.info[3] as usize;
    let vert = |i: usize| verts[first + i];
    if s.params[1] == 1.0 {
        let mut sign_seen = 0.0f32;
        for i in 0..count {
            let a = vert(i);
            let b = vert(a[2].to_bits() as usize);
            let c = (b[0] - a[0]) * (p.y - a[1]) - (b[1] - a[1]) * (p.x - a[0]);
            if c != 0.0 {
                if sign_seen != 0.0 && c.signum() != sign_seen {
                    return false;
                }
                sign_seen = c.signum();
            }
        }
        return true;
    }
    let mut inside = false;
    for i in 0..count {
        let a = vert(i);
        let b = vert(a[2].to_bits() as usize);
        if (a[1] > p.y) != (b[1] > p.y) {
            let x = a[0] + (p.y - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            if p.x < x {
                inside = !inside;
            }
        }
    }
    inside
}

/// Closest hit with the shape in (tmin, tbest), as a world-space parameter.
pub fn intersect_shape(
    s: &GpuShape,
    verts: &[[f32; 4]],
    wo: Vec3,
    wd: Vec3,
    tmin: f32,
    tbest: f32,
    method: SphereMethod,
) -> Option<f32> {
    let o = point_to_object(s, wo);
    let d = dir_to_object(s, wd);
    match s.info[0] {
        SHAPE_ELLIPSOID => intersect_sphere(Vec3::ZERO, 1.0, o, d, tmin, tbest, method),
        SHAPE_BOX => {
            let inv = safe_inverse(d);
            let t0 = (Vec3::splat(-1.0) - o) * inv;
            let t1 = (Vec3::splat(1.0) - o) * inv;
            let tn = t0.min(t1);
            let tf = t0.max(t1);
            let t_enter = tn.x.max(tn.y).max(tn.z);
            let t_exit = tf.x.min(tf.y).min(tf.z);
            if t_enter > t_exit {
                None
            } else if t_enter > tmin && t_enter < tbest {
                Some(t_enter)
            } else if t_exit > tmin && t_exit < tbest {
                Some(t_exit)
            } else {
                None
            }
        }
        SHAPE_DISK | SHAPE_POLYGON => {
            if d.y.abs() < 1e-30 {
                return None;
            }
            let t = -o.y / d.y;
            if !(t > tmin && t < tbest) {
                return None;
            }
            let p = o + t * d;
            let inside = if s.info[0] == SHAPE_DISK {
                let r2 = p.x * p.x + p.z * p.z;
                r2 <= 1.0 && r2 >= s.params[0] * s.params[0]
            } else {
                polygon_inside(s, verts, Vec2::new(p.x, p.z))
            };
            inside.then_some(t)
        }
        kind => {
            // Solved from the ray's closest approach to the axis, as
            // shapes.glsl does (a distant origin's c is a difference of
            // large squares).
            let a_xz = d.x * d.x + d.z * d.z;
            let t0 = if a_xz > 1e-4 * d.dot(d) {
                -(o.x * d.x + o.z * d.z) / a_xz
            } else {
                0.0
            };
            let oc = o + t0 * d;
            let (a, b, c) = if kind == SHAPE_CYLINDER {
                (
                    a_xz,
                    oc.x * d.x + oc.z * d.z,
                    oc.x * oc.x + oc.z * oc.z - 1.0,
                )
            } else {
                let k2 = 0.25;
                let w = 1.0 - oc.y;
                (
                    a_xz - k2 * d.y * d.y,
                    oc.x * d.x + oc.z * d.z + k2 * w * d.y,
                    oc.x * oc.x + oc.z * oc.z - k2 * w * w,
                )
            };
            let mut best = tbest;
            let mut found = false;
            if let Some((r0, r1)) = quadratic_roots(a, b, c) {
                for tc in [t0 + r0, t0 + r1] {
                    let y = o.y + tc * d.y;
                    if tc > tmin && tc < best && (-1.0..=1.0).contains(&y) {
                        best = tc;
                        found = true;
                    }
                }
            }
            for (i, cy) in [-1.0f32, 1.0].into_iter().enumerate() {
                if i == 1 && kind == SHAPE_CONE {
                    break;
                }
                if d.y.abs() < 1e-30 {
                    continue;
                }
                let tc = (cy - o.y) / d.y;
                let p = o + tc * d;
                if tc > tmin && tc < best && p.x * p.x + p.z * p.z <= 1.0 {
                    best = tc;
                    found = true;
                }
            }
            found.then_some(best)
        }
    }
}

/// Object-space normal at object-space point p (not normalised).
pub fn object_normal(s: &GpuShape, p: Vec3) -> Vec3 {
    match s.info[0] {
        SHAPE_ELLIPSOID => p,
        SHAPE_BOX => {
            let a = p.abs();
            if a.x >= a.y && a.x >= a.z {
                Vec3::new(p.x.signum(), 0.0, 0.0)
            } else if a.y >= a.z {
                Vec3::new(0.0, p.y.signum(), 0.0)
            } else {
                Vec3::new(0.0, 0.0, p.z.signum())
            }
        }
        SHAPE_DISK | SHAPE_POLYGON => Vec3::Y,
        SHAPE_CYLINDER => {
            let r2 = p.x * p.x + p.z * p.z;
            if 1.0 - p.y.abs() < (r2 - 1.0).abs() {
                Vec3::new(0.0, p.y.signum(), 0.0)
            } else {
                Vec3::new(p.x, 0.0, p.z)
            }
        }
        _ => {
            let r2 = p.x * p.x + p.z * p.z;
            let w = 1.0 - p.y;
            if (p.y + 1.0).abs() < (r2.sqrt() - 0.5 * w).abs() {
                Vec3::NEG_Y
            } else {
                Vec3::new(p.x, 0.25 * w, p.z)
            }
        }
    }
}

/// World-space unit normal of shape `s` at world point `p` (any side).
pub fn world_normal(s: &GpuShape, p: Vec3) -> Vec3 {
    normal_to_world(s, object_normal(s, point_to_object(s, p)))
}
