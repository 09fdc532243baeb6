//! CPU twins of `shaders/common/intersect.glsl`, operation for operation, so
//! CPU and GPU agree to float rounding.

use glam::Vec3;

/// Reciprocal direction with zero components replaced by +-1e-30 first.
pub fn safe_inverse(d: Vec3) -> Vec3 {
    const TINY: f32 = 1e-30;
    let f = |x: f32| {
        1.0 / if x.abs() > TINY {
            x
        } else if x < 0.0 {
            -TINY
        } else {
            TINY
        }
    };
    Vec3::new(f(d.x), f(d.y), f(d.z))
}

/// Slab test; `Some(t_enter)` on a hit within [tmin, tmax].
pub fn intersect_aabb(
    bmin: Vec3,
    bmax: Vec3,
    o: Vec3,
    inv_d: Vec3,
    tmin: f32,
    tmax: f32,
) -> Option<f32> {
    let t0 = (bmin - o) * inv_d;
    let t1 = (bmax - o) * inv_d;
    let tn = t0.min(t1);
    let tf = t0.max(t1);
    let t_enter = tn.x.max(tn.y).max(tn.z.max(tmin));
    let t_exit = tf.x.min(tf.y).min(tf.z.min(tmax));
    (t_enter <= t_exit).then_some(t_enter)
}

/// Moller-Trumbore: `Some((t, u, v))` for a hit with tmin < t < t_best.
pub fn intersect_triangle(
    v0: Vec3,
    e1: Vec3,
    e2: Vec3,
    o: Vec3,
    d: Vec3,
    tmin: f32,
    t_best: f32,
) -> Option<(f32, f32, f32)> {
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-30 {
        return None;
    }
    let inv_det = 1.0 / det;
    let s = o - v0;
    let u = s.dot(p) * inv_det;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv_det;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv_det;
    (t > tmin && t < t_best).then_some((t, u, v))
}

/// Which ray-sphere method to use (the GLSL picks one with SPHERE_GEOMETRIC).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SphereMethod {
    /// Solve |o + t d - c|^2 = r^2 as a quadratic (cancellation-free roots).
    Algebraic,
    /// Closest approach of the ray line to the centre, then half the chord.
    Geometric,
}

/// Both real roots (t0 <= t1) of a t^2 + 2 b t + c = 0, cancellation-free
/// (twin of `quadratic_roots` in intersect.glsl).
pub fn quadratic_roots(a: f32, b: f32, c: f32) -> Option<(f32, f32)> {
    if a.abs() < 1e-30 {
        if b.abs() < 1e-30 {
            return None;
        }
        let t = -c / (2.0 * b);
        return Some((t, t));
    }
    let disc = b * b - a * c;
    if disc < 0.0 {
        return None;
    }
    let q = -(b + if b >= 0.0 { 1.0 } else { -1.0 } * disc.sqrt());
    let ra = q / a;
    let rb = if q != 0.0 { c / q } else { ra };
    Some((ra.min(rb), ra.max(rb)))
}

/// Both roots of a ray-sphere intersection, nearest first, or None on a miss.
pub fn sphere_roots(c: Vec3, r: f32, o: Vec3, d: Vec3, method: SphereMethod) -> Option<(f32, f32)> {
    match method {
        SphereMethod::Geometric => {
            let dl = d.length();
            let dn = d / dl;
            let l = c - o;
            let tca = l.dot(dn);
            let closest = l - tca * dn;
            let d2 = closest.dot(closest);
            let r2 = r * r;
            if d2 > r2 {
                return None;
            }
            let thc = (r2 - d2).sqrt();
            Some(((tca - thc) / dl, (tca + thc) / dl))
        }
        SphereMethod::Algebraic => {
            let oc = o - c;
            quadratic_roots(d.dot(d), oc.dot(d), oc.dot(oc) - r * r)
        }
    }
}

/// Nearest root in (tmin, t_best).
pub fn intersect_sphere(
    c: Vec3,
    r: f32,
    o: Vec3,
    d: Vec3,
    tmin: f32,
    t_best: f32,
    method: SphereMethod,
) -> Option<f32> {
    let (t0, t1) = sphere_roots(c, r, o, d, method)?;
    if t0 > tmin && t0 < t_best {
        Some(t0)
    } else if t1 > tmin && t1 < t_best {
        Some(t1)
    } else {
        None
    }
}
