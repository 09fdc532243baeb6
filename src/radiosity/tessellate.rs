//! Analytic primitives as triangles, for radiosity, which solves on a mesh:
//! spheres, ellipsoids, boxes, cylinders, cones, disks and convex polygons
//! become triangle meshes with their exact normals at the vertices (so the
//! display's Gouraud interpolation looks round); infinite planes and concave
//! or holed polygons are left as they are, occluding but unlit, with a
//! warning.

use crate::scene::{Scene, Shape, ShapeKind, Triangle};
use glam::{Mat3, Mat4, Vec2, Vec3};
use std::f32::consts::{PI, TAU};

/// Segments around a tessellated circle; rings of a sphere are half that.
const SEGMENTS: u32 = 32;

/// The scene radiosity solves and shows: `scene` with its spheres and
/// analytic shapes replaced by triangles. What could not be meshed is named
/// in the returned scene's warnings. An instanced scene's placed copies
/// are meshed one by one: it panics on one too large to flatten, so flatten
/// it first ([`Scene::flattened`] says why it cannot).
pub fn prepare(scene: &Scene) -> Scene {
    let mut out = if scene.is_instanced() {
        scene
            .flattened()
            .expect("an instanced scene small enough to flatten (Scene::flattened first)")
    } else {
        scene.clone()
    };
    out.spheres.clear();
    out.shapes.clear();
    let mut tris = Vec::new();
    for s in &scene.spheres {
        let m = Mat4::from_translation(s.center) * Mat4::from_scale(Vec3::splat(s.radius));
        sphere(&mut tris, m, s.material);
    }
    let mut kept = Vec::new();
    for shape in &scene.shapes {
        if !tessellate_shape(&mut tris, shape) {
            kept.push(shape.clone());
        }
    }
    if !kept.is_empty() {
        out.warnings.push(format!(
            "radiosity cannot mesh {} concave or holed polygon(s) ({}): they occlude but stay black",
            kept.len(),
            kept.iter()
                .map(|s| s.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    out.shapes = kept;
    if !scene.planes.is_empty() {
        out.warnings.push(format!(
            "radiosity does not mesh infinite planes: {} plane(s) occlude but stay black",
            scene.planes.len()
        ));
    }
    out.triangles.extend(tris);
    out
}

/// A triangle with per-vertex normals, wound so its geometric normal faces
/// the normals' side.
fn push(out: &mut Vec<Triangle>, p: [Vec3; 3], n: [Vec3; 3], material: u32) {
    let ng = (p[1] - p[0]).cross(p[2] - p[0]);
    if ng.length_squared().is_nan() || ng.length_squared() <= 0.0 {
        return;
    }
    let (p, n) = if ng.dot(n[0] + n[1] + n[2]) < 0.0 {
        ([p[0], p[2], p[1]], [n[0], n[2], n[1]])
    } else {
        (p, n)
    };
    let mut t = Triangle::flat(p, material);
    t.n = n;
    out.push(t);
}

/// A parametric surface over (u, v) in [0, 1]^2 in object space, under the
/// affine `m`: `f` gives (point, normal) in object space.
fn grid(
    out: &mut Vec<Triangle>,
    m: Mat4,
    material: u32,
    (nu, nv): (u32, u32),
    f: impl Fn(f32, f32) -> (Vec3, Vec3),
) {
    let normal_m = Mat3::from_mat4(m).inverse().transpose();
    let at = |i: u32, j: u32| {
        let (p, n) = f(i as f32 / nu as f32, j as f32 / nv as f32);
        (m.transform_point3(p), (normal_m * n).normalize_or_zero())
    };
    for j in 0..nv {
        for i in 0..nu {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            push(out, [a.0, b.0, c.0], [a.1, b.1, c.1], material);
            push(out, [a.0, c.0, d.0], [a.1, c.1, d.1], material);
        }
    }
}

/// The unit sphere under `m`.
fn sphere(out: &mut Vec<Triangle>, m: Mat4, material: u32) {
    grid(out, m, material, (SEGMENTS, SEGMENTS / 2), |u, v| {
        let (phi, theta) = (u * TAU, v * PI);
        let n = Vec3::new(
            theta.sin() * phi.cos(),
            theta.cos(),
            theta.sin() * phi.sin(),
        );
        (n, n)
    });
}

/// A disk (annulus) in y = `y` of radii inner .. outer, facing `up`.
fn disk(out: &mut Vec<Triangle>, m: Mat4, material: u32, inner: f32, y: f32, up: f32) {
    grid(out, m, material, (SEGMENTS, 1), |u, v| {
        let r = inner + (1.0 - inner) * v;
        let phi = u * TAU;
        (
            Vec3::new(r * phi.cos(), y, r * phi.sin()),
            Vec3::new(0.0, up, 0.0),
        )
    });
}

/// False when the shape cannot be meshed here (a concave or holed polygon).
fn tessellate_shape(out: &mut Vec<Triangle>, s: &Shape) -> bool {
    let m = s.object_to_world;
    let mat = s.material;
    match &s.kind {
        ShapeKind::Ellipsoid => sphere(out, m, mat),
        ShapeKind::Box => {
            for axis in 0..3 {
                for sign in [-1.0f32, 1.0] {
                    let mut n = Vec3::ZERO;
                    n[axis] = sign;
                    let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
                    grid(out, m, mat, (1, 1), |u, v| {
                        let mut p = n;
                        p[a] = 2.0 * u - 1.0;
                        p[b] = 2.0 * v - 1.0;
                        (p, n)
                    });
                }
            }
        }
        ShapeKind::Cylinder => {
            grid(out, m, mat, (SEGMENTS, 1), |u, v| {
                let phi = u * TAU;
                let n = Vec3::new(phi.cos(), 0.0, phi.sin());
                (n + Vec3::new(0.0, 2.0 * v - 1.0, 0.0), n)
            });
            disk(out, m, mat, 0.0, 1.0, 1.0);
            disk(out, m, mat, 0.0, -1.0, -1.0);
        }
        ShapeKind::Cone => {
            // Apex (0, 1, 0), base radius 1 at y = -1: the side's normal
            // leans up by the half-angle (slope 1/2).
            grid(out, m, mat, (SEGMENTS, 1), |u, v| {
                let phi = u * TAU;
                let r = 1.0 - v;
                let n = Vec3::new(2.0 * phi.cos(), 1.0, 2.0 * phi.sin()).normalize();
                (Vec3::new(r * phi.cos(), 2.0 * v - 1.0, r * phi.sin()), n)
            });
            disk(out, m, mat, 0.0, -1.0, -1.0);
        }
        ShapeKind::Disk { inner } => {
            // One-sided patches: lit on the side the disk's +y faces.
            disk(out, m, mat, *inner, 0.0, 1.0);
        }
        ShapeKind::Polygon { rings, convex } => {
            if rings.len() != 1 || !*convex || rings[0].len() < 3 {
                return false;
            }
            let ring: Vec<Vec2> = rings[0].clone();
            let up = Vec3::Y;
            let normal_m = Mat3::from_mat4(m).inverse().transpose();
            let n = (normal_m * up).normalize_or_zero();
            let p = |q: Vec2| m.transform_point3(Vec3::new(q.x, 0.0, q.y));
            for k in 1..ring.len() - 1 {
                push(out, [p(ring[0]), p(ring[k]), p(ring[k + 1])], [n; 3], mat);
            }
        }
    }
    true
}
