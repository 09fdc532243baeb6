//! The `forest` built-in: four procedural plant meshes of 16k to 73k
//! triangles, each stored once and placed 12,100 times over rolling ground
//! (about 4 x 10^8 triangles shown), for the two-level BVH. Every placement
//! turns about the vertical, leans a few degrees, scales non-uniformly and,
//! for half of them, mirrors. [`forest_with`] makes a square patch of the
//! same forest of any size (the bench flattens small ones to compare).

use super::{Camera, Instance, Instancing, Light, LightKind, Material, Scene, Triangle};
use glam::{Mat4, Quat, Vec2, Vec3};
use std::f32::consts::TAU;

/// Trees along each side of the full forest (110^2 = 12,100 instances).
pub const FOREST_SIDE: usize = 110;
/// Metres between neighbouring trees.
const SPACING: f32 = 4.0;

/// The full forest.
pub fn forest() -> Scene {
    forest_with(FOREST_SIDE)
}

/// Ground height at (x, z): gentle hills.
fn ground(x: f32, z: f32) -> f32 {
    1.6 * (x * 0.021).sin() * (z * 0.017).cos() + 0.7 * (x * 0.063 + 1.3).sin() * (z * 0.051).sin()
}

/// A small deterministic hash to [0, 1).
fn hash(i: u32, salt: u32) -> f32 {
    let mut h = i.wrapping_mul(0x9E37_79B9) ^ salt.wrapping_mul(0x85EB_CA6B);
    h ^= h >> 15;
    h = h.wrapping_mul(0x2C1B_3C6D);
    h ^= h >> 12;
    h = h.wrapping_mul(0x297A_2D39);
    h ^= h >> 15;
    (h >> 8) as f32 / (1u32 << 24) as f32
}

/// Triangles of the parametric surface `f(u, v)` over [0, 1]^2 on a
/// `segs` x `rings` grid (u periodic when `closed`), with smooth normals from
/// central differences, wound so the geometric normal agrees with them.
fn surface(
    out: &mut Vec<Triangle>,
    segs: usize,
    rings: usize,
    material: u32,
    f: &dyn Fn(f32, f32) -> Vec3,
) {
    let h = 1e-3;
    let normal = |u: f32, v: f32| {
        let du = f(u + h, v) - f(u - h, v);
        let dv = f(u, (v + h).min(1.0)) - f(u, (v - h).max(0.0));
        let n = du.cross(dv);
        if n.length_squared() > 1e-20 {
            n.normalize()
        } else {
            // A pole: straight along the axis, up or down.
            let c = f(u, v) - f(u, 0.5);
            Vec3::Y * c.y.signum()
        }
    };
    let at = |i: usize, j: usize| {
        let (u, v) = (i as f32 / segs as f32, j as f32 / rings as f32);
        (f(u, v), normal(u, v))
    };
    for j in 0..rings {
        for i in 0..segs {
            let q = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)];
            for tri in [[0, 1, 2], [0, 2, 3]] {
                let p = tri.map(|k| q[k].0);
                if (p[1] - p[0]).cross(p[2] - p[0]).length_squared() < 1e-16 {
                    continue; // collapsed at a pole
                }
                let mut t = Triangle::flat(p, material);
                t.n = tri.map(|k| q[k].1);
                if (p[1] - p[0])
                    .cross(p[2] - p[0])
                    .dot(t.n[0] + t.n[1] + t.n[2])
                    < 0.0
                {
                    t.p.swap(1, 2);
                    t.n.swap(1, 2);
                }
                out.push(t);
            }
        }
    }
}

/// A tapered cylinder from `a` to `b` (radii `ra`, `rb`).
fn limb(out: &mut Vec<Triangle>, a: Vec3, b: Vec3, ra: f32, rb: f32, material: u32) {
    let axis = (b - a).normalize();
    let side = axis.any_orthonormal_vector();
    let up = axis.cross(side);
    surface(out, 24, 8, material, &|u, v| {
        let r = ra + (rb - ra) * v;
        let ang = TAU * u;
        a + (b - a) * v + (side * ang.cos() + up * ang.sin()) * r
    });
}

/// A lumpy blob: a sphere of radius `r` at `c`, squashed by `stretch`,
/// displaced by a few octaves of sines with phases from `seed`.
fn blob(
    out: &mut Vec<Triangle>,
    c: Vec3,
    r: f32,
    stretch: Vec3,
    seed: u32,
    segs: usize,
    material: u32,
) {
    let ph: Vec<f32> = (0..6).map(|k| TAU * hash(seed, k)).collect();
    surface(out, segs, segs / 2, material, &|u, v| {
        let (theta, phi) = (TAU * u, std::f32::consts::PI * v);
        let d = Vec3::new(phi.sin() * theta.cos(), -phi.cos(), phi.sin() * theta.sin());
        let bump = 0.12 * (5.0 * theta + ph[0]).sin() * (4.0 * phi + ph[1]).sin()
            + 0.06 * (11.0 * theta + ph[2]).sin() * (9.0 * phi + ph[3]).sin()
            + 0.03 * (23.0 * theta + ph[4]).sin() * (19.0 * phi + ph[5]).sin();
        c + d * stretch * r * (1.0 + bump * phi.sin())
    });
}

/// Materials: 0 bark, 1 needles, 2 leaves, 3 oak leaves, 4 bush, 5 ground.
fn materials() -> Vec<Material> {
    vec![
        Material::diffuse("bark", Vec3::new(0.16, 0.10, 0.06)),
        Material::diffuse("needles", Vec3::new(0.05, 0.16, 0.07)),
        Material::diffuse("leaves", Vec3::new(0.12, 0.30, 0.06)),
        Material::diffuse("oak leaves", Vec3::new(0.20, 0.28, 0.07)),
        Material::diffuse("bush", Vec3::new(0.22, 0.34, 0.10)),
        Material::diffuse("ground", Vec3::new(0.20, 0.17, 0.10)),
    ]
}

/// The four species, in object space (ground at y = 0): conifer (18,432
/// triangles), broadleaf (37,639), oak (72,956) and bush (16,128).
fn species() -> Vec<Vec<Triangle>> {
    let mut conifer = Vec::new();
    limb(&mut conifer, Vec3::ZERO, Vec3::Y * 7.0, 0.25, 0.06, 0);
    for k in 0..6 {
        let (y0, y1) = (1.2 + 0.95 * k as f32, 3.4 + 0.95 * k as f32);
        let r0 = 2.0 * (1.0 - k as f32 / 7.0);
        let seed = 11 + k;
        let ph = TAU * hash(seed, 1);
        surface(&mut conifer, 64, 24, 1, &|u, v| {
            let ang = TAU * u;
            // A skirt of branch tips: jagged rim, drooping between them.
            let jag = 1.0 + 0.18 * (13.0 * ang + ph).sin() * v.powf(0.5);
            let r = r0 * (1.0 - v) * jag;
            Vec3::new(
                r * ang.cos(),
                y0 + (y1 - y0) * v - 0.25 * (1.0 - v) * jag,
                r * ang.sin(),
            )
        });
    }
    let mut broadleaf = Vec::new();
    limb(&mut broadleaf, Vec3::ZERO, Vec3::Y * 3.2, 0.3, 0.18, 0);
    for (k, dir) in [
        Vec3::new(1.0, 1.4, 0.2),
        Vec3::new(-0.8, 1.5, 0.6),
        Vec3::new(0.1, 1.3, -1.0),
    ]
    .iter()
    .enumerate()
    {
        let a = Vec3::Y * (2.4 + 0.3 * k as f32);
        limb(&mut broadleaf, a, a + *dir * 1.1, 0.14, 0.06, 0);
    }
    for (k, (c, r)) in [
        (Vec3::new(0.0, 5.0, 0.0), 2.2),
        (Vec3::new(1.3, 4.4, 0.4), 1.5),
        (Vec3::new(-1.1, 4.5, 0.8), 1.5),
        (Vec3::new(0.2, 4.3, -1.3), 1.4),
    ]
    .iter()
    .enumerate()
    {
        blob(
            &mut broadleaf,
            *c,
            *r,
            Vec3::new(1.0, 0.85, 1.0),
            40 + k as u32,
            96,
            2,
        );
    }
    let mut oak = Vec::new();
    limb(&mut oak, Vec3::ZERO, Vec3::Y * 2.6, 0.55, 0.35, 0);
    for k in 0..5 {
        let ang = TAU * k as f32 / 5.0 + 0.4;
        let a = Vec3::Y * 2.2;
        let b = a + Vec3::new(2.2 * ang.cos(), 1.6, 2.2 * ang.sin());
        limb(&mut oak, a, b, 0.22, 0.1, 0);
        blob(
            &mut oak,
            b + Vec3::Y * 0.6,
            1.7,
            Vec3::new(1.1, 0.8, 1.1),
            60 + k,
            112,
            3,
        );
    }
    blob(
        &mut oak,
        Vec3::Y * 4.8,
        2.3,
        Vec3::new(1.2, 0.7, 1.2),
        70,
        96,
        3,
    );
    let mut bush = Vec::new();
    blob(
        &mut bush,
        Vec3::Y * 0.5,
        0.8,
        Vec3::new(1.3, 0.8, 1.3),
        90,
        128,
        4,
    );
    vec![conifer, broadleaf, oak, bush]
}

/// A square patch of the forest, `side` trees along each side (side^2
/// instances), centred on the origin, with ground under it and the camera
/// on a rise looking across it.
pub fn forest_with(side: usize) -> Scene {
    let meshes_tris = species();
    let half = 0.5 * SPACING * side as f32 + 6.0;
    // The ground: world triangles, 2 per cell of a 96 x 96 grid.
    let mut triangles = Vec::new();
    let cells = 96;
    surface(&mut triangles, cells, cells, 5, &|u, v| {
        let (x, z) = (-half + 2.0 * half * u, half - 2.0 * half * v);
        Vec3::new(x, ground(x, z), z)
    });
    let mut meshes = Vec::with_capacity(meshes_tris.len());
    for m in meshes_tris {
        let start = triangles.len();
        triangles.extend(m);
        meshes.push(start..triangles.len());
    }
    let mut instances = Vec::with_capacity(side * side);
    for iz in 0..side {
        for ix in 0..side {
            let i = (iz * side + ix) as u32;
            let jitter = Vec2::new(hash(i, 1) - 0.5, hash(i, 2) - 0.5) * (0.8 * SPACING);
            let x = -0.5 * SPACING * (side as f32 - 1.0) + ix as f32 * SPACING + jitter.x;
            let z = -0.5 * SPACING * (side as f32 - 1.0) + iz as f32 * SPACING + jitter.y;
            let pick = hash(i, 3);
            let mesh = if pick < 0.35 {
                0
            } else if pick < 0.65 {
                1
            } else if pick < 0.8 {
                2
            } else {
                3
            };
            let s = 0.7 + 0.6 * hash(i, 4);
            let squash = 0.85 + 0.3 * hash(i, 5);
            let mirror = if hash(i, 6) < 0.5 { -1.0 } else { 1.0 };
            let turn = Quat::from_rotation_y(TAU * hash(i, 7));
            let lean = Quat::from_rotation_x(0.09 * (hash(i, 8) - 0.5))
                * Quat::from_rotation_z(0.09 * (hash(i, 9) - 0.5));
            let object_to_world = Mat4::from_translation(Vec3::new(x, ground(x, z) - 0.1, z))
                * Mat4::from_quat(lean * turn)
                * Mat4::from_scale(Vec3::new(mirror * s * squash, s, s / squash));
            instances.push(Instance {
                mesh,
                object_to_world,
            });
        }
    }
    let eye = Vec3::new(-0.42 * half, 0.0, 0.42 * half);
    let eye = eye + Vec3::Y * (ground(eye.x, eye.z) + 9.0 + 0.02 * half);
    Scene {
        name: if side == FOREST_SIDE {
            "forest".into()
        } else {
            format!("forest {side}x{side}")
        },
        camera: Some(Camera {
            eye,
            target: Vec3::new(0.1 * half, -0.05 * half, -0.1 * half),
            up: Vec3::Y,
            yfov: 50f32.to_radians(),
            aspect: Some(16.0 / 9.0),
            ortho: None,
        }),
        triangles,
        materials: materials(),
        lights: vec![Light {
            kind: LightKind::Directional,
            position: Vec3::ZERO,
            direction: Vec3::new(0.45, -0.55, -0.7).normalize(),
            intensity: Vec3::new(2.8, 2.5, 2.1),
            range: None,
        }],
        background: Vec3::new(0.45, 0.6, 0.85),
        instancing: Instancing { meshes, instances },
        ..Default::default()
    }
}
