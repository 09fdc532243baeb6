//! The lecture's primitives: CPU analytic cases, then GPU hits against the CPU
//! reference on thousands of random rays per primitive (hit/miss, t, normal),
//! under transforms with rotation and non-uniform scale.

mod common;

use glam::{Mat4, Quat, Vec2, Vec3};
use rand::Rng;
use vkwave::accel::intersect::SphereMethod;
use vkwave::accel::{shapes, trace, GpuGeometry};
use vkwave::gpu_types::*;
use vkwave::render::Kernel;
use vkwave::scene::{Material, Plane, Scene, Shape, ShapeKind, Sphere};

fn one_shape(kind: ShapeKind, m: Mat4) -> Scene {
    Scene {
        name: "shape".into(),
        materials: vec![Material::diffuse("m", Vec3::splat(0.5))],
        shapes: vec![Shape {
            name: "s".into(),
            kind,
            object_to_world: m,
            material: 0,
        }],
        ..Default::default()
    }
}

fn cpu_hit(scene: &Scene, o: Vec3, d: Vec3) -> Option<(f32, Vec3)> {
    let g = GpuGeometry::build(scene);
    let (h, _) = trace(&g, o, d, 0.0, 1e30, false);
    h.is_hit().then(|| {
        let s = &g.shapes[0];
        let mut n = shapes::world_normal(s, o + h.t * d);
        if n.dot(d) > 0.0 {
            n = -n;
        }
        (h.t, n)
    })
}

#[test]
fn box_cylinder_cone_disk_analytic_cases() {
    let id = Mat4::IDENTITY;
    // Box [-1,1]^3 from +z: enters at z = 1, normal +z; from inside: exits.
    let b = one_shape(ShapeKind::Box, id);
    let (t, n) = cpu_hit(&b, Vec3::new(0.2, 0.3, 5.0), -Vec3::Z).unwrap();
    assert!(common::close(t, 4.0, 1e-4) && n == Vec3::Z);
    let (t, _) = cpu_hit(&b, Vec3::ZERO, Vec3::X).unwrap();
    assert!(common::close(t, 1.0, 1e-4));
    assert!(cpu_hit(&b, Vec3::new(1.5, 0.0, 5.0), -Vec3::Z).is_none());
    // Cylinder: side from +x, cap from +y, miss above the cap's rim.
    let c = one_shape(ShapeKind::Cylinder, id);
    let (t, n) = cpu_hit(&c, Vec3::new(3.0, 0.5, 0.0), -Vec3::X).unwrap();
    assert!(common::close(t, 2.0, 1e-4) && (n - Vec3::X).length() < 1e-5);
    let (t, n) = cpu_hit(&c, Vec3::new(0.3, 4.0, 0.2), -Vec3::Y).unwrap();
    assert!(common::close(t, 3.0, 1e-4) && (n - Vec3::Y).length() < 1e-5);
    assert!(cpu_hit(&c, Vec3::new(3.0, 1.5, 0.0), -Vec3::X).is_none());
    // Cone: apex at y = 1, radius 0.5 at y = 0: a ray along -x at y = 0 hits x = 0.5.
    let k = one_shape(ShapeKind::Cone, id);
    let (t, n) = cpu_hit(&k, Vec3::new(3.0, 0.0, 0.0), -Vec3::X).unwrap();
    assert!(common::close(t, 2.5, 1e-4), "{t}");
    // Side normal tilts up: (x, k^2 (1 - y), z) = (0.5, 0.25, 0) normalised.
    assert!(
        (n - Vec3::new(0.5, 0.25, 0.0).normalize()).length() < 1e-4,
        "{n:?}"
    );
    let (t, n) = cpu_hit(&k, Vec3::new(0.2, -4.0, 0.1), Vec3::Y).unwrap();
    assert!(
        common::close(t, 3.0, 1e-4) && (n + Vec3::Y).length() < 1e-5,
        "base cap"
    );
    assert!(
        cpu_hit(&k, Vec3::new(3.0, 1.2, 0.0), -Vec3::X).is_none(),
        "above the apex"
    );
    // Disk with a hole: ring hit, hole miss, outside miss.
    let d = one_shape(ShapeKind::Disk { inner: 0.5 }, id);
    assert!(cpu_hit(&d, Vec3::new(0.7, 2.0, 0.0), -Vec3::Y).is_some());
    assert!(cpu_hit(&d, Vec3::new(0.2, 2.0, 0.0), -Vec3::Y).is_none());
    assert!(cpu_hit(&d, Vec3::new(1.2, 2.0, 0.0), -Vec3::Y).is_none());
}

#[test]
fn concave_polygon_with_hole_and_convex_polygon() {
    // An L shape (concave) with a square hole in its long arm.
    let l = vec![
        Vec2::new(0.0, 0.0),
        Vec2::new(3.0, 0.0),
        Vec2::new(3.0, 1.0),
        Vec2::new(1.0, 1.0),
        Vec2::new(1.0, 3.0),
        Vec2::new(0.0, 3.0),
    ];
    let hole = vec![
        Vec2::new(1.8, 0.3),
        Vec2::new(2.2, 0.3),
        Vec2::new(2.2, 0.7),
        Vec2::new(1.8, 0.7),
    ];
    let s = one_shape(
        ShapeKind::Polygon {
            rings: vec![l.clone(), hole],
            convex: false,
        },
        Mat4::IDENTITY,
    );
    let at = |x: f32, z: f32| cpu_hit(&s, Vec3::new(x, 1.0, z), -Vec3::Y).is_some();
    assert!(at(0.5, 0.5) && at(0.5, 2.5) && at(2.7, 0.5));
    assert!(!at(2.0, 2.0), "the notch of the L");
    assert!(!at(2.0, 0.5), "the hole");
    assert!(!at(-0.1, 0.5));
    let tri = one_shape(
        ShapeKind::Polygon {
            rings: vec![vec![
                Vec2::new(0.0, 0.0),
                Vec2::new(2.0, 0.0),
                Vec2::new(0.0, 2.0),
            ]],
            convex: true,
        },
        Mat4::IDENTITY,
    );
    assert!(cpu_hit(&tri, Vec3::new(0.5, 1.0, 0.5), -Vec3::Y).is_some());
    assert!(cpu_hit(&tri, Vec3::new(1.5, 1.0, 1.5), -Vec3::Y).is_none());
}

#[test]
fn ellipsoid_normals_use_the_inverse_transpose() {
    // Sphere scaled by (2, 1, 1): at the point (sqrt 2, sqrt(1/2), 0) the
    // surface normal is along (x / 4, y, 0), not along the point.
    let e = one_shape(
        ShapeKind::Ellipsoid,
        Mat4::from_scale(Vec3::new(2.0, 1.0, 1.0)),
    );
    let p = Vec3::new(2f32.sqrt(), 0.5f32.sqrt(), 0.0);
    let o = p + Vec3::new(0.0, 0.0, 3.0);
    let (t, n) = cpu_hit(&e, o, -Vec3::Z).unwrap();
    assert!(common::close(t, 3.0, 1e-4), "{t}");
    let _ = n; // faces the ray (+z) at this point
    let g = GpuGeometry::build(&e);
    let n = shapes::world_normal(&g.shapes[0], p);
    let expected = Vec3::new(p.x / 4.0, p.y, 0.0).normalize();
    assert!((n - expected).length() < 1e-5, "{n:?} vs {expected:?}");
}

fn random_transform(r: &mut rand::rngs::StdRng) -> Mat4 {
    let axis = Vec3::new(
        r.random_range(-1.0..1.0),
        r.random_range(-1.0..1.0),
        r.random_range(-1.0..1.0),
    )
    .normalize_or(Vec3::Y);
    Mat4::from_scale_rotation_translation(
        Vec3::new(
            r.random_range(0.5..2.0),
            r.random_range(0.5..2.0),
            r.random_range(0.5..2.0),
        ),
        Quat::from_axis_angle(axis, r.random_range(0.0..std::f32::consts::TAU)),
        Vec3::new(
            r.random_range(-1.0..1.0),
            r.random_range(-1.0..1.0),
            r.random_range(-1.0..1.0),
        ),
    )
}

fn rays_at_origin(r: &mut rand::rngs::StdRng, n: usize, spread: f32) -> Vec<GpuRay> {
    (0..n)
        .map(|_| {
            let o = common::random_vec3(r, 1.0).normalize_or(Vec3::X) * 8.0;
            common::ray_towards(o, common::random_vec3(r, spread))
        })
        .collect()
}

/// GPU against CPU for a scene with one shape (or plane): hit/miss equal on
/// >= 99.9% of rays, t within 1e-4 relative, normals within 0.1 degree.
fn gpu_matches_cpu(scene: &Scene, rays: &[GpuRay], kernel: Kernel, method: SphereMethod) {
    let g = GpuGeometry::build(scene);
    let res = common::with_gpu(|gpu| {
        let gs = gpu.upload(scene).unwrap();
        gpu.trace_with(&gs, rays, kernel).unwrap()
    });
    let (mut agree, mut hits) = (0usize, 0usize);
    for (i, ray) in rays.iter().enumerate() {
        let (o, d) = (Vec3::from(ray.origin), Vec3::from(ray.dir));
        let (ch, _) = trace(&g, o, d, 0.0, 1e30, false);
        let ch_t = if method == SphereMethod::Geometric && !g.spheres.is_empty() {
            // CPU twin of the geometric variant for the plain-sphere case.
            let s = &g.spheres[0];
            vkwave::accel::intersect::intersect_sphere(
                Vec3::from(s.center),
                s.radius,
                o,
                d,
                0.0,
                1e30,
                method,
            )
        } else {
            ch.is_hit().then_some(ch.t)
        };
        let gh = &res.hits[i];
        if (gh.prim != NO_HIT) != ch_t.is_some() {
            continue;
        }
        agree += 1;
        if let Some(t) = ch_t {
            hits += 1;
            assert!(
                (gh.t - t).abs() <= 1e-4 * t.abs().max(1e-3),
                "t: gpu {} cpu {t}",
                gh.t
            );
            if !g.shapes.is_empty() {
                let mut n = shapes::world_normal(&g.shapes[0], o + t * d);
                if n.dot(d) > 0.0 {
                    n = -n;
                }
                assert!(
                    res.normals[i].dot(n) > 0.99999,
                    "normal: gpu {:?} cpu {n:?}",
                    res.normals[i]
                );
            }
        }
    }
    let frac = agree as f64 / rays.len() as f64;
    assert!(frac >= 0.999, "{:.3}% agree", frac * 100.0);
    assert!(hits > rays.len() / 20, "only {hits} hits");
    assert!(hits < rays.len(), "some rays should miss");
}

#[test]
fn every_shape_on_the_gpu_matches_the_cpu() {
    let mut r = common::rng(42);
    let star: Vec<Vec2> = (0..10)
        .map(|k| {
            let a = k as f32 / 10.0 * std::f32::consts::TAU;
            let rad = if k % 2 == 0 { 1.0 } else { 0.45 };
            Vec2::new(rad * a.cos(), rad * a.sin())
        })
        .collect();
    let hole: Vec<Vec2> = (0..4)
        .map(|k| {
            Vec2::new(
                if k % 3 == 0 { -0.15 } else { 0.15 },
                if k < 2 { -0.15 } else { 0.15 },
            )
        })
        .collect();
    let kinds = [
        ShapeKind::Ellipsoid,
        ShapeKind::Box,
        ShapeKind::Cylinder,
        ShapeKind::Cone,
        ShapeKind::Disk { inner: 0.3 },
        ShapeKind::Polygon {
            rings: vec![star.clone(), hole],
            convex: false,
        },
        ShapeKind::Polygon {
            rings: vec![(0..6)
                .map(|k| {
                    let a = k as f32 / 6.0 * std::f32::consts::TAU;
                    Vec2::new(a.cos(), a.sin())
                })
                .collect()],
            convex: true,
        },
    ];
    for kind in kinds {
        let scene = one_shape(kind.clone(), random_transform(&mut r));
        let rays = rays_at_origin(&mut r, 4000, 1.2);
        gpu_matches_cpu(&scene, &rays, Kernel::TraceClosest, SphereMethod::Algebraic);
        // The geometric sphere variant intersects ellipsoids through the same code path.
        if kind == ShapeKind::Ellipsoid {
            gpu_matches_cpu(
                &scene,
                &rays,
                Kernel::TraceClosestGeometric,
                SphereMethod::Algebraic,
            );
        }
    }
}

#[test]
fn both_sphere_methods_on_the_gpu_match_the_cpu() {
    let scene = Scene {
        name: "sphere".into(),
        materials: vec![Material::diffuse("m", Vec3::ONE)],
        spheres: vec![Sphere {
            center: Vec3::new(0.3, -0.2, 0.1),
            radius: 1.3,
            material: 0,
        }],
        ..Default::default()
    };
    let mut r = common::rng(7);
    let rays = rays_at_origin(&mut r, 4000, 2.0);
    gpu_matches_cpu(&scene, &rays, Kernel::TraceClosest, SphereMethod::Algebraic);
    gpu_matches_cpu(
        &scene,
        &rays,
        Kernel::TraceClosestGeometric,
        SphereMethod::Geometric,
    );
}

#[test]
fn infinite_plane_outside_the_bvh() {
    let scene = Scene {
        name: "plane".into(),
        materials: vec![Material::diffuse("m", Vec3::ONE)],
        planes: vec![Plane {
            normal: Vec3::new(0.2, 1.0, -0.1),
            offset: 0.4,
            material: 0,
        }],
        ..Default::default()
    };
    let mut r = common::rng(9);
    let rays = rays_at_origin(&mut r, 4000, 2.0);
    gpu_matches_cpu(&scene, &rays, Kernel::TraceClosest, SphereMethod::Algebraic);
}

/// Cylinders and cones seen from afar: the hit lies on the surface to well
/// within the distance offset_ray moves a ray off it (a few 1e-6 of the
/// coordinates), so a ray leaving the hit inwards (diffuse transmission
/// towards a light inside) does not hit the wall it leaves. The quadratic
/// is solved from the ray's closest approach to the axis; solved from the
/// distant origin, the near root was off by up to 1.5e-5 here, and 1.4% of
/// the rays of a paper lantern lit from inside found their light occluded.
#[test]
fn distant_rays_hit_cylinders_and_cones_on_their_surface() {
    let m = Mat4::from_scale_rotation_translation(
        Vec3::new(0.45, 0.6, 0.45),
        Quat::IDENTITY,
        Vec3::new(-1.3, 1.1, 0.0),
    );
    let inv = m.as_dmat4().inverse();
    let eye = Vec3::new(0.0, 1.6, 6.5);
    let mut r = common::rng(5);
    for kind in [ShapeKind::Cylinder, ShapeKind::Cone] {
        let scene = one_shape(kind.clone(), m);
        let (mut worst, mut hits) = (0.0f64, 0);
        for _ in 0..4000 {
            // Towards a random point of the shape's bounding box.
            let target = m.transform_point3(Vec3::new(
                r.random_range(-1.0..1.0),
                r.random_range(-0.9..0.9),
                r.random_range(-1.0..1.0),
            ));
            let d = (target - eye).normalize();
            let Some((t, _)) = cpu_hit(&scene, eye, d) else {
                continue;
            };
            let p = inv.transform_point3(eye.as_dvec3() + t as f64 * d.as_dvec3());
            if p.y.abs() > 0.999 {
                continue; // a cap
            }
            let radius = if kind == ShapeKind::Cone {
                0.5 * (1.0 - p.y)
            } else {
                1.0
            };
            // Off the side, in world units (the side's scale is 0.45).
            let off = ((p.x * p.x + p.z * p.z).sqrt() - radius).abs() * 0.45;
            worst = worst.max(off);
            hits += 1;
        }
        eprintln!("{kind:?}: {hits} side hits, farthest {worst:.2e} off the surface");
        assert!(hits > 1000, "{kind:?}: {hits} hits");
        assert!(worst < 2e-6, "{kind:?}: a hit {worst:.2e} off the surface");
    }
}
