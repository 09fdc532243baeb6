//! Tier 1: ray-sphere (algebraic and geometric) and ray-triangle against
//! analytic answers, including grazing rays, rays from inside and behind.

mod common;

use glam::Vec3;
use vkwave::accel::intersect::*;

const METHODS: [SphereMethod; 2] = [SphereMethod::Algebraic, SphereMethod::Geometric];

#[test]
fn sphere_hit_twice_from_outside() {
    for m in METHODS {
        let (t0, t1) =
            sphere_roots(Vec3::ZERO, 1.0, Vec3::new(0.0, 0.0, 5.0), -Vec3::Z, m).unwrap();
        assert!(
            common::close(t0, 4.0, 1e-6) && common::close(t1, 6.0, 1e-6),
            "{m:?}: {t0} {t1}"
        );
        let t = intersect_sphere(
            Vec3::ZERO,
            1.0,
            Vec3::new(0.0, 0.0, 5.0),
            -Vec3::Z,
            0.0,
            f32::MAX,
            m,
        );
        assert!(common::close(t.unwrap(), 4.0, 1e-6));
    }
}

#[test]
fn sphere_off_centre_chord() {
    // Ray at height 0.6 through a unit sphere: half chord 0.8.
    for m in METHODS {
        let t = intersect_sphere(
            Vec3::ZERO,
            1.0,
            Vec3::new(-3.0, 0.6, 0.0),
            Vec3::X,
            0.0,
            100.0,
            m,
        )
        .unwrap();
        assert!(common::close(t, 3.0 - 0.8, 1e-5), "{m:?}: {t}");
    }
}

#[test]
fn sphere_miss() {
    for m in METHODS {
        assert!(sphere_roots(Vec3::ZERO, 1.0, Vec3::new(0.0, 1.5, 5.0), -Vec3::Z, m).is_none());
        assert!(intersect_sphere(
            Vec3::ZERO,
            1.0,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::Y,
            0.0,
            1e9,
            m
        )
        .is_none());
    }
}

#[test]
fn sphere_grazing_ray_touches_once() {
    for m in METHODS {
        // Tangent at y = 1 (within float rounding either a double root or a miss
        // by a hair; just above must miss, just below must hit twice).
        let above = sphere_roots(Vec3::ZERO, 1.0, Vec3::new(-5.0, 1.0001, 0.0), Vec3::X, m);
        assert!(above.is_none(), "{m:?}");
        let (t0, t1) =
            sphere_roots(Vec3::ZERO, 1.0, Vec3::new(-5.0, 0.9999, 0.0), Vec3::X, m).unwrap();
        assert!(
            common::close(t0, 5.0, 1e-2) && common::close(t1, 5.0, 1e-2) && t0 <= t1,
            "{m:?} {t0} {t1}"
        );
    }
}

#[test]
fn sphere_ray_from_inside_hits_far_side() {
    for m in METHODS {
        let t = intersect_sphere(
            Vec3::ZERO,
            2.0,
            Vec3::new(0.5, 0.0, 0.0),
            Vec3::X,
            0.0,
            1e9,
            m,
        )
        .unwrap();
        assert!(common::close(t, 1.5, 1e-6), "{m:?}: {t}");
    }
}

#[test]
fn sphere_behind_the_ray_is_not_hit() {
    for m in METHODS {
        let (t0, t1) = sphere_roots(Vec3::ZERO, 1.0, Vec3::new(0.0, 0.0, 5.0), Vec3::Z, m).unwrap();
        assert!(t0 < 0.0 && t1 < 0.0);
        assert!(intersect_sphere(
            Vec3::ZERO,
            1.0,
            Vec3::new(0.0, 0.0, 5.0),
            Vec3::Z,
            0.0,
            1e9,
            m
        )
        .is_none());
    }
}

#[test]
fn sphere_unnormalised_direction_gives_parametric_t() {
    for m in METHODS {
        let t = intersect_sphere(
            Vec3::ZERO,
            1.0,
            Vec3::new(0.0, 0.0, 5.0),
            Vec3::new(0.0, 0.0, -2.0),
            0.0,
            1e9,
            m,
        )
        .unwrap();
        assert!(common::close(t, 2.0, 1e-6), "{m:?}: {t}");
    }
}

#[test]
fn sphere_far_away_methods_agree() {
    // Far from the origin the algebraic discriminant loses digits; both must
    // still find the sphere and agree to float precision of the distance.
    let c = Vec3::new(0.0, 0.0, -1000.0);
    let o = Vec3::new(0.0, 0.3, 0.0);
    let a = intersect_sphere(c, 1.0, o, -Vec3::Z, 0.0, 1e9, SphereMethod::Algebraic).unwrap();
    let g = intersect_sphere(c, 1.0, o, -Vec3::Z, 0.0, 1e9, SphereMethod::Geometric).unwrap();
    let exact = 1000.0 - (1.0f32 - 0.09).sqrt();
    assert!(common::close(g, exact, 1e-5), "geometric {g} vs {exact}");
    assert!(common::close(a, exact, 1e-4), "algebraic {a} vs {exact}");
}

fn tri() -> (Vec3, Vec3, Vec3) {
    let v0 = Vec3::new(0.0, 0.0, 0.0);
    (v0, Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0))
}

#[test]
fn triangle_hit_barycentrics() {
    let (v0, e1, e2) = tri();
    let (t, u, v) =
        intersect_triangle(v0, e1, e2, Vec3::new(0.25, 0.5, 2.0), -Vec3::Z, 0.0, 1e9).unwrap();
    assert!(
        common::close(t, 2.0, 1e-6) && common::close(u, 0.25, 1e-6) && common::close(v, 0.5, 1e-6)
    );
    // From behind (the test is two-sided).
    let (t, _, _) =
        intersect_triangle(v0, e1, e2, Vec3::new(0.25, 0.25, -3.0), Vec3::Z, 0.0, 1e9).unwrap();
    assert!(common::close(t, 3.0, 1e-6));
}

#[test]
fn triangle_misses_outside_and_behind() {
    let (v0, e1, e2) = tri();
    assert!(intersect_triangle(v0, e1, e2, Vec3::new(0.6, 0.6, 1.0), -Vec3::Z, 0.0, 1e9).is_none());
    assert!(
        intersect_triangle(v0, e1, e2, Vec3::new(-0.01, 0.5, 1.0), -Vec3::Z, 0.0, 1e9).is_none()
    );
    // Triangle behind the ray origin.
    assert!(intersect_triangle(v0, e1, e2, Vec3::new(0.2, 0.2, 1.0), Vec3::Z, 0.0, 1e9).is_none());
    // Closer hit already known.
    assert!(intersect_triangle(v0, e1, e2, Vec3::new(0.2, 0.2, 1.0), -Vec3::Z, 0.0, 0.5).is_none());
}

#[test]
fn triangle_grazing_parallel_ray_misses() {
    let (v0, e1, e2) = tri();
    assert!(intersect_triangle(v0, e1, e2, Vec3::new(-1.0, 0.2, 0.0), Vec3::X, 0.0, 1e9).is_none());
    // Nearly parallel but crossing the plane inside the triangle: hits.
    let d = Vec3::new(1.0, 0.0, -1e-3).normalize();
    let hit = intersect_triangle(v0, e1, e2, Vec3::new(-0.5, 0.2, 0.7e-3), d, 0.0, 1e9);
    let (t, u, _) = hit.expect("nearly parallel ray through the triangle");
    assert!(u > 0.1 && u < 0.3 && t > 0.0);
}

#[test]
fn triangle_edge_and_vertex_hits() {
    let (v0, e1, e2) = tri();
    assert!(intersect_triangle(v0, e1, e2, Vec3::new(0.5, 0.0, 1.0), -Vec3::Z, 0.0, 1e9).is_some());
    assert!(intersect_triangle(v0, e1, e2, Vec3::new(0.0, 0.0, 1.0), -Vec3::Z, 0.0, 1e9).is_some());
}

#[test]
fn aabb_slab_with_axis_parallel_rays() {
    let inv = safe_inverse(Vec3::X);
    // Origin exactly on the y-slab plane: no NaN, still a hit.
    let t = intersect_aabb(
        Vec3::ZERO,
        Vec3::ONE,
        Vec3::new(-1.0, 0.0, 0.5),
        inv,
        0.0,
        1e9,
    );
    assert_eq!(t, Some(1.0));
    assert!(intersect_aabb(
        Vec3::ZERO,
        Vec3::ONE,
        Vec3::new(-1.0, 1.5, 0.5),
        inv,
        0.0,
        1e9
    )
    .is_none());
    // Box at +inf (the empty child) is never hit.
    let inf = Vec3::splat(f32::INFINITY);
    for d in [Vec3::X, -Vec3::X, Vec3::new(1.0, -1.0, 0.3)] {
        assert!(intersect_aabb(inf, inf, Vec3::ZERO, safe_inverse(d), 0.0, 1e30).is_none());
    }
}
