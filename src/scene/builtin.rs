//! Built-in scenes, by name (NAMES).

use super::{Camera, Light, LightKind, Material, Scene, Sphere, Triangle};
use glam::Vec3;

/// Names accepted by [`by_name`], with a line about each.
pub const NAMES: &[&str] = &[
    "cornell",
    "cornell-glass",
    "spheres",
    "materials",
    "primitives",
    "heavy",
    "stadium",
    "forest",
];
pub const DESCRIPTIONS: &[(&str, &str)] = &[
    (
        "cornell",
        "the Cornell box (original dimensions, scaled to 0.01): area light under the ceiling, red left wall, green right wall, a short and a tall block",
    ),
    (
        "cornell-glass",
        "the Cornell box with a perfect mirror sphere and a smooth glass sphere (ior 1.5) in place of the blocks: delta lobes and a caustic, with a Mitsuba 3 reference",
    ),
    (
        "spheres",
        "the classic picture: a mirror, a glass and a gold-mirror sphere among diffuse ones on a checkered floor, under a point, a spot and a directional light",
    ),
    (
        "materials",
        "material-heavy: 64 spheres with 64 materials (procedural marble with up to 40 noise octaves, glossy, mirror, glass) under two point lights and an area light",
    ),
    (
        "primitives",
        "every primitive type (sphere, ellipsoid, box, cylinder, cone, disk with a hole, convex and concave polygons, infinite plane), some mirrored, some glass, under an area light",
    ),
    (
        "heavy",
        "a procedural terrain of 1,002,528 smooth-shaded triangles with spheres, sun and an area light",
    ),
    (
        "stadium",
        "the teapot in a stadium: a 1 m torus knot of 115,200 smooth triangles on the centre spot of a 300 m bowl of 8,000 large ones, in the sun (where uniform grids fail)",
    ),
    (
        "forest",
        "12,100 instances of four plant meshes (16k to 73k triangles each, stored once) on rolling ground, turned, leant, non-uniformly scaled and half of them mirrored: about 4 x 10^8 triangles through the two-level BVH",
    ),
];

pub fn by_name(name: &str) -> Option<Scene> {
    match name {
        "cornell" => Some(cornell()),
        "cornell-glass" => Some(cornell_glass()),
        "spheres" => Some(spheres()),
        "materials" => Some(materials()),
        "primitives" => Some(primitives()),
        "heavy" => Some(heavy()),
        "stadium" => Some(stadium()),
        "forest" => Some(super::forest::forest()),
        _ => None,
    }
}

/// Every primitive type, from the TOML in `src/scene/primitives.toml`.
pub fn primitives() -> Scene {
    let mut s = super::toml_scene::from_str(
        include_str!("primitives.toml"),
        std::path::Path::new("<built-in primitives>"),
    )
    .expect("the built-in primitives scene parses");
    s.name = "primitives".into();
    if let Some(c) = &mut s.camera {
        c.aspect = Some(16.0 / 9.0);
    }
    s
}

/// Appends quad a-b-c-d (in order around its edge) as two flat triangles whose
/// normal points towards `towards` (a point on the side the face should face).
pub fn push_quad(out: &mut Vec<Triangle>, q: [Vec3; 4], material: u32, towards: Vec3) {
    let n = (q[1] - q[0]).cross(q[2] - q[0]);
    let centre = (q[0] + q[1] + q[2] + q[3]) * 0.25;
    let q = if n.dot(towards - centre) < 0.0 {
        [q[0], q[3], q[2], q[1]]
    } else {
        q
    };
    out.push(Triangle::flat([q[0], q[1], q[2]], material));
    out.push(Triangle::flat([q[0], q[2], q[3]], material));
}

/// The Cornell box from the original measurements (Cornell University Program
/// of Computer Graphics), millimetres scaled by 0.01; Lambertian surfaces. Camera at (278, 273, -800)
/// looking down +z; x = 0 (green) is on the right of the image.
pub fn cornell() -> Scene {
    let mut scene = cornell_room("cornell");
    let v = |x: f32, y: f32, z: f32| Vec3::new(x, y, z) * 0.01;
    let white = 0;
    // short block and tall block, from their top faces
    for top in [
        [
            v(130.0, 165.0, 65.0),
            v(82.0, 165.0, 225.0),
            v(240.0, 165.0, 272.0),
            v(290.0, 165.0, 114.0),
        ],
        [
            v(423.0, 330.0, 247.0),
            v(265.0, 330.0, 296.0),
            v(314.0, 330.0, 456.0),
            v(472.0, 330.0, 406.0),
        ],
    ] {
        push_block(&mut scene.triangles, top, white);
    }
    scene
}

/// The Cornell box with a perfect mirror sphere (metallic, white: a
/// reflectance of exactly 1) at the back left and a smooth glass sphere
/// (ior 1.5, no tint) at the front right in place of the blocks, as in
/// Jensen's photon-mapping pictures: a scene of delta lobes and caustics
/// for the denoiser's reference (tests/reference/cornell-glass_mitsuba_128.exr).
pub fn cornell_glass() -> Scene {
    let mut scene = cornell_room("cornell-glass");
    let mirror = scene.materials.len() as u32;
    scene.materials.push(Material {
        metallic: 1.0,
        roughness: 0.0,
        ..Material::diffuse("mirror", Vec3::ONE)
    });
    scene.materials.push(Material {
        roughness: 0.0,
        transmission: 1.0,
        ior: 1.5,
        ..Material::diffuse("glass", Vec3::ONE)
    });
    let v = |x: f32, y: f32, z: f32| Vec3::new(x, y, z) * 0.01;
    scene.spheres = vec![
        Sphere {
            center: v(370.0, 100.0, 360.0),
            radius: 1.0,
            material: mirror,
        },
        Sphere {
            center: v(180.0, 100.0, 170.0),
            radius: 1.0,
            material: mirror + 1,
        },
    ];
    scene
}

/// The Cornell box's walls and light (cornell() adds the blocks).
fn cornell_room(name: &str) -> Scene {
    let s = 0.01;
    let v = |x: f32, y: f32, z: f32| Vec3::new(x, y, z) * s;
    let materials = vec![
        Material::lambert("white", Vec3::new(0.725, 0.71, 0.68)),
        Material::lambert("red", Vec3::new(0.63, 0.065, 0.05)),
        Material::lambert("green", Vec3::new(0.14, 0.45, 0.091)),
        Material {
            specular: 0.0,
            ..Material::emissive("light", Vec3::splat(0.78), Vec3::new(17.0, 12.0, 4.0))
        },
    ];
    let (white, red, green, light) = (0, 1, 2, 3);
    let inside = v(278.0, 274.0, 280.0);
    let mut t = Vec::new();
    // floor, ceiling, back wall
    push_quad(
        &mut t,
        [
            v(552.8, 0.0, 0.0),
            v(0.0, 0.0, 0.0),
            v(0.0, 0.0, 559.2),
            v(549.6, 0.0, 559.2),
        ],
        white,
        inside,
    );
    push_quad(
        &mut t,
        [
            v(556.0, 548.8, 0.0),
            v(556.0, 548.8, 559.2),
            v(0.0, 548.8, 559.2),
            v(0.0, 548.8, 0.0),
        ],
        white,
        inside,
    );
    push_quad(
        &mut t,
        [
            v(549.6, 0.0, 559.2),
            v(0.0, 0.0, 559.2),
            v(0.0, 548.8, 559.2),
            v(556.0, 548.8, 559.2),
        ],
        white,
        inside,
    );
    // right wall (x = 0, green) and left wall (x ~ 552, red)
    push_quad(
        &mut t,
        [
            v(0.0, 0.0, 559.2),
            v(0.0, 0.0, 0.0),
            v(0.0, 548.8, 0.0),
            v(0.0, 548.8, 559.2),
        ],
        green,
        inside,
    );
    push_quad(
        &mut t,
        [
            v(552.8, 0.0, 0.0),
            v(549.6, 0.0, 559.2),
            v(556.0, 548.8, 559.2),
            v(556.0, 548.8, 0.0),
        ],
        red,
        inside,
    );
    // the light, 0.8 mm under the ceiling, facing down
    push_quad(
        &mut t,
        [
            v(343.0, 548.0, 227.0),
            v(343.0, 548.0, 332.0),
            v(213.0, 548.0, 332.0),
            v(213.0, 548.0, 227.0),
        ],
        light,
        v(278.0, 0.0, 280.0),
    );
    Scene {
        name: name.into(),
        camera: Some(Camera {
            eye: v(278.0, 273.0, -800.0),
            target: v(278.0, 273.0, 0.0),
            up: Vec3::Y,
            // 35 mm lens on a 25 mm film: 2 atan(12.5 / 35)
            yfov: 2.0 * (12.5f32 / 35.0).atan(),
            aspect: Some(1.0),
            ortho: None,
        }),
        triangles: t,
        spheres: Vec::new(),
        materials,
        lights: Vec::new(),
        background: Vec3::ZERO,
        warnings: Vec::new(),
        ..Default::default()
    }
}

/// A block from its top quad, extruded down to y = 0 (top and four sides).
fn push_block(out: &mut Vec<Triangle>, top: [Vec3; 4], material: u32) {
    let centre = (top[0] + top[1] + top[2] + top[3]) * 0.25 * Vec3::new(1.0, 0.5, 1.0);
    let up = centre + Vec3::Y * 10.0;
    push_quad(out, top, material, up);
    for i in 0..4 {
        let a = top[i];
        let b = top[(i + 1) % 4];
        let a0 = Vec3::new(a.x, 0.0, a.z);
        let b0 = Vec3::new(b.x, 0.0, b.z);
        let mid = (a + b) * 0.5;
        let outward = mid + (Vec3::new(mid.x, centre.y, mid.z) - centre) * 2.0;
        push_quad(out, [a, b, b0, a0], material, outward);
    }
}

/// Spheres of several materials on a checkered floor.
pub fn spheres() -> Scene {
    let mut materials = vec![
        Material::diffuse("checker light", Vec3::splat(0.8)),
        Material::diffuse("checker dark", Vec3::splat(0.1)),
        Material::diffuse("red plastic", Vec3::new(0.7, 0.08, 0.06)),
        Material {
            metallic: 1.0,
            roughness: 0.0,
            ..Material::diffuse("gold mirror", Vec3::new(1.0, 0.78, 0.34))
        },
        Material {
            metallic: 1.0,
            roughness: 0.0,
            ..Material::diffuse("mirror", Vec3::splat(0.95))
        },
        Material {
            transmission: 1.0,
            roughness: 0.0,
            ior: 1.5,
            ..Material::diffuse("glass", Vec3::splat(1.0))
        },
        Material {
            roughness: 0.35,
            ..Material::diffuse("blue gloss", Vec3::new(0.1, 0.2, 0.7))
        },
    ];
    materials[2].roughness = 0.5;
    let mut t = Vec::new();
    let n = 12;
    let size = 1.0;
    let half = n as f32 * size * 0.5;
    for i in 0..n {
        for j in 0..n {
            let x0 = -half + i as f32 * size;
            let z0 = -half + j as f32 * size;
            let q = [
                Vec3::new(x0, 0.0, z0),
                Vec3::new(x0 + size, 0.0, z0),
                Vec3::new(x0 + size, 0.0, z0 + size),
                Vec3::new(x0, 0.0, z0 + size),
            ];
            push_quad(&mut t, q, ((i + j) % 2) as u32, Vec3::new(0.0, 10.0, 0.0));
        }
    }
    let spheres = vec![
        Sphere {
            center: Vec3::new(-2.4, 1.0, 0.0),
            radius: 1.0,
            material: 2,
        },
        Sphere {
            center: Vec3::new(0.0, 1.0, -1.2),
            radius: 1.0,
            material: 4,
        },
        Sphere {
            center: Vec3::new(2.4, 1.0, 0.0),
            radius: 1.0,
            material: 5,
        },
        Sphere {
            center: Vec3::new(-0.9, 0.5, 1.8),
            radius: 0.5,
            material: 3,
        },
        Sphere {
            center: Vec3::new(1.0, 0.4, 2.0),
            radius: 0.4,
            material: 6,
        },
    ];
    Scene {
        name: "spheres".into(),
        camera: Some(Camera {
            eye: Vec3::new(0.0, 2.6, 8.5),
            target: Vec3::new(0.0, 0.8, 0.0),
            up: Vec3::Y,
            yfov: 40f32.to_radians(),
            aspect: Some(4.0 / 3.0),
            ortho: None,
        }),
        triangles: t,
        spheres,
        materials,
        lights: vec![
            Light {
                kind: LightKind::Point,
                position: Vec3::new(-4.0, 6.0, 4.0),
                direction: Vec3::ZERO,
                intensity: Vec3::new(30.0, 28.0, 25.0),
                range: None,
            },
            Light {
                kind: LightKind::Spot {
                    inner: 15f32.to_radians(),
                    outer: 25f32.to_radians(),
                },
                position: Vec3::new(3.0, 6.0, 3.0),
                direction: (Vec3::new(1.2, 0.0, 0.5) - Vec3::new(3.0, 6.0, 3.0)).normalize(),
                intensity: Vec3::new(40.0, 40.0, 60.0),
                range: None,
            },
            Light {
                kind: LightKind::Directional,
                position: Vec3::ZERO,
                direction: Vec3::new(0.3, -1.0, -0.6).normalize(),
                intensity: Vec3::splat(0.6),
                range: None,
            },
        ],
        background: Vec3::new(0.05, 0.06, 0.08),
        warnings: Vec::new(),
        ..Default::default()
    }
}

/// 64 spheres, each with its own material; most are procedural marble whose
/// noise octaves (and so shading cost) vary from sphere to sphere.
pub fn materials() -> Scene {
    let mut materials = vec![
        Material::diffuse("floor", Vec3::splat(0.6)),
        Material::emissive("panel", Vec3::splat(0.8), Vec3::new(8.0, 7.5, 7.0)),
    ];
    let mut spheres = Vec::new();
    let n = 8;
    for j in 0..n {
        for i in 0..n {
            let k = j * n + i;
            let hue = k as f32 / (n * n) as f32 * std::f32::consts::TAU;
            let colour = Vec3::new(
                0.55 + 0.45 * hue.cos(),
                0.55 + 0.45 * (hue + 2.1).cos(),
                0.55 + 0.45 * (hue + 4.2).cos(),
            );
            let mut m = Material::diffuse(&format!("sphere {k}"), colour);
            match k % 8 {
                3 => {
                    m.metallic = 1.0;
                    m.roughness = 0.0;
                }
                6 => {
                    m.transmission = 1.0;
                    m.ior = 1.3 + 0.05 * (k % 5) as f32;
                    m.roughness = 0.0;
                }
                5 => m.roughness = 0.3,
                _ => {
                    m.procedural = super::Procedural::Marble {
                        octaves: 8 + (k as u32 * 7) % 33,
                    };
                    m.roughness = 0.6;
                }
            }
            materials.push(m);
            spheres.push(Sphere {
                center: Vec3::new((i as f32 - 3.5) * 1.25, 0.5, (j as f32 - 3.5) * 1.25),
                radius: 0.5,
                material: (materials.len() - 1) as u32,
            });
        }
    }
    let mut t = Vec::new();
    push_quad(
        &mut t,
        [
            Vec3::new(-8.0, 0.0, -8.0),
            Vec3::new(8.0, 0.0, -8.0),
            Vec3::new(8.0, 0.0, 8.0),
            Vec3::new(-8.0, 0.0, 8.0),
        ],
        0,
        Vec3::Y,
    );
    push_quad(
        &mut t,
        [
            Vec3::new(-2.0, 6.0, -2.0),
            Vec3::new(2.0, 6.0, -2.0),
            Vec3::new(2.0, 6.0, 2.0),
            Vec3::new(-2.0, 6.0, 2.0),
        ],
        1,
        Vec3::ZERO,
    );
    let point = |p: Vec3, i: Vec3| Light {
        kind: LightKind::Point,
        position: p,
        direction: Vec3::ZERO,
        intensity: i,
        range: None,
    };
    Scene {
        name: "materials".into(),
        camera: Some(Camera {
            eye: Vec3::new(0.0, 7.5, 9.5),
            target: Vec3::new(0.0, 0.0, 0.3),
            up: Vec3::Y,
            yfov: 45f32.to_radians(),
            aspect: Some(1.0),
            ortho: None,
        }),
        triangles: t,
        spheres,
        materials,
        lights: vec![
            point(Vec3::new(-6.0, 5.0, 6.0), Vec3::new(25.0, 20.0, 15.0)),
            point(Vec3::new(6.0, 4.0, -2.0), Vec3::new(10.0, 14.0, 25.0)),
        ],
        background: Vec3::new(0.04, 0.04, 0.05),
        warnings: Vec::new(),
        ..Default::default()
    }
}

/// Height of the heavy scene's terrain at (x, z).
fn terrain_height(x: f32, z: f32) -> f32 {
    let mut h = 0.0;
    let mut amp = 1.2;
    let mut freq = 0.25;
    for octave in 0..5 {
        let o = octave as f32 * 1.7;
        h += amp * ((x * freq + o).sin() * (z * freq * 1.3 - o).cos());
        amp *= 0.45;
        freq *= 2.1;
    }
    h + 0.02 * (x * x + z * z) * 0.1
}

/// A smooth-shaded procedural terrain of 708 x 708 quads (1,002,528 triangles).
pub fn heavy() -> Scene {
    const N: usize = 708;
    let extent = 20.0f32;
    let step = extent / N as f32;
    let materials = vec![
        Material {
            roughness: 0.9,
            ..Material::diffuse("grass", Vec3::new(0.18, 0.35, 0.08))
        },
        Material {
            roughness: 0.7,
            ..Material::diffuse("rock", Vec3::new(0.35, 0.3, 0.26))
        },
        Material {
            roughness: 0.3,
            ..Material::diffuse("snow", Vec3::splat(0.9))
        },
        Material {
            metallic: 1.0,
            roughness: 0.2,
            ..Material::diffuse("chrome", Vec3::splat(0.9))
        },
        Material::emissive("panel", Vec3::splat(0.8), Vec3::new(6.0, 5.0, 4.0)),
    ];
    let coord = |i: usize| -extent * 0.5 + i as f32 * step;
    let pos = |i: usize, j: usize| {
        let (x, z) = (coord(i), coord(j));
        Vec3::new(x, terrain_height(x, z), z)
    };
    let normal = |i: usize, j: usize| {
        let (x, z) = (coord(i), coord(j));
        let e = step;
        let dx = terrain_height(x + e, z) - terrain_height(x - e, z);
        let dz = terrain_height(x, z + e) - terrain_height(x, z - e);
        Vec3::new(-dx, 2.0 * e, -dz).normalize()
    };
    let mut verts = Vec::with_capacity((N + 1) * (N + 1));
    let mut norms = Vec::with_capacity((N + 1) * (N + 1));
    for j in 0..=N {
        for i in 0..=N {
            verts.push(pos(i, j));
            norms.push(normal(i, j));
        }
    }
    let idx = |i: usize, j: usize| j * (N + 1) + i;
    let mut t = Vec::with_capacity(N * N * 2 + 2);
    for j in 0..N {
        for i in 0..N {
            let (a, b, c, d) = (idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1));
            let h = (verts[a].y + verts[c].y) * 0.5;
            let slope = norms[a].y;
            let material = if h > 1.3 {
                2
            } else if slope < 0.8 {
                1
            } else {
                0
            };
            // counter-clockwise seen from above: normals point up
            for tri in [[a, c, b], [a, d, c]] {
                t.push(Triangle {
                    n: tri.map(|k| norms[k]),
                    ..Triangle::flat(tri.map(|k| verts[k]), material)
                });
            }
        }
    }
    let mut panel = Vec::new();
    push_quad(
        &mut panel,
        [
            Vec3::new(-3.0, 6.0, -3.0),
            Vec3::new(3.0, 6.0, -3.0),
            Vec3::new(3.0, 6.0, 3.0),
            Vec3::new(-3.0, 6.0, 3.0),
        ],
        4,
        Vec3::ZERO,
    );
    t.extend(panel);
    let spheres = (0..5)
        .map(|k| {
            let x = -6.0 + 3.0 * k as f32;
            let z = 2.0 - (k % 2) as f32 * 3.0;
            Sphere {
                center: Vec3::new(x, terrain_height(x, z) + 0.8, z),
                radius: 0.8,
                material: 3,
            }
        })
        .collect();
    Scene {
        name: "heavy".into(),
        camera: Some(Camera {
            eye: Vec3::new(0.0, 7.0, 13.0),
            target: Vec3::new(0.0, 0.0, 0.0),
            up: Vec3::Y,
            yfov: 50f32.to_radians(),
            aspect: Some(1.0),
            ortho: None,
        }),
        triangles: t,
        spheres,
        materials,
        lights: vec![Light {
            kind: LightKind::Directional,
            position: Vec3::ZERO,
            direction: Vec3::new(-0.5, -0.6, -0.4).normalize(),
            intensity: Vec3::new(2.4, 2.2, 1.9),
            range: None,
        }],
        background: Vec3::new(0.35, 0.45, 0.6),
        warnings: Vec::new(),
        ..Default::default()
    }
}

/// The teapot in a stadium (Haines): a small dense mesh in a large sparse
/// one. The "teapot" is a (2, 3) torus knot tube, 1,200 x 48 quads, about a
/// metre across, on the centre spot; the stadium is a field and 20 tiers of
/// stands in an elliptical bowl 300 m long, under a roof ring. A uniform
/// grid sized for all the triangles puts the knot in a handful of cells.
pub fn stadium() -> Scene {
    let materials = vec![
        Material::diffuse("grass", Vec3::new(0.12, 0.32, 0.08)),
        Material::diffuse("concrete", Vec3::splat(0.55)),
        Material {
            metallic: 1.0,
            roughness: 0.25,
            ..Material::diffuse("copper", Vec3::new(0.95, 0.64, 0.54))
        },
        Material::diffuse("roof", Vec3::splat(0.8)),
    ];
    let mut t = Vec::new();
    // The field, 105 x 68 m.
    push_quad(
        &mut t,
        [
            Vec3::new(-52.5, 0.0, -34.0),
            Vec3::new(52.5, 0.0, -34.0),
            Vec3::new(52.5, 0.0, 34.0),
            Vec3::new(-52.5, 0.0, 34.0),
        ],
        0,
        Vec3::Y * 10.0,
    );
    // Stands: tier k is a riser and a tread around an ellipse.
    const SEGMENTS: usize = 100;
    const TIERS: usize = 20;
    let ring = |k: usize, i: usize, h: f32| {
        let a = std::f32::consts::TAU * i as f32 / SEGMENTS as f32;
        let grow = 2.5 * k as f32;
        Vec3::new((70.0 + grow) * a.cos(), h, (50.0 + grow) * a.sin())
    };
    for k in 0..TIERS {
        let (h0, h1) = (1.2 * k as f32, 1.2 * (k + 1) as f32);
        for i in 0..SEGMENTS {
            let j = i + 1;
            let inside = Vec3::new(0.0, h1 + 1.0, 0.0);
            push_quad(
                &mut t,
                [
                    ring(k, i, h0),
                    ring(k, j, h0),
                    ring(k, j, h1),
                    ring(k, i, h1),
                ],
                1,
                inside,
            );
            push_quad(
                &mut t,
                [
                    ring(k, i, h1),
                    ring(k, j, h1),
                    ring(k + 1, j, h1),
                    ring(k + 1, i, h1),
                ],
                1,
                inside + Vec3::Y * 100.0,
            );
        }
    }
    // A roof ring over the upper tiers.
    let top = 1.2 * TIERS as f32 + 6.0;
    for i in 0..SEGMENTS {
        push_quad(
            &mut t,
            [
                ring(TIERS, i, top),
                ring(TIERS, i + 1, top),
                ring(TIERS / 2, i + 1, top + 2.0),
                ring(TIERS / 2, i, top + 2.0),
            ],
            3,
            Vec3::ZERO,
        );
    }
    // The knot: a tube of radius r around the (2, 3) torus knot.
    const ALONG: usize = 1200;
    const AROUND: usize = 48;
    let centre = Vec3::new(0.0, 0.22, 0.0);
    let knot = |u: f32| {
        let (p, q) = (2.0f32, 3.0f32);
        let r = 0.3 * (2.0 + (q * u).cos());
        centre
            + Vec3::new(
                r * (p * u).cos(),
                0.3 * (q * u).sin() + 0.0,
                r * (p * u).sin(),
            ) * 0.5
    };
    let tube = 0.06;
    let mut verts = Vec::with_capacity(ALONG * AROUND);
    let mut norms = Vec::with_capacity(ALONG * AROUND);
    for i in 0..ALONG {
        let u = std::f32::consts::TAU * i as f32 / ALONG as f32;
        let c = knot(u);
        let tangent = (knot(u + 1e-3) - knot(u - 1e-3)).normalize();
        let side = tangent.cross(Vec3::Y).normalize();
        let up = side.cross(tangent);
        for j in 0..AROUND {
            let v = std::f32::consts::TAU * j as f32 / AROUND as f32;
            let n = side * v.cos() + up * v.sin();
            verts.push(c + n * tube);
            norms.push(n);
        }
    }
    let idx = |i: usize, j: usize| (i % ALONG) * AROUND + j % AROUND;
    for i in 0..ALONG {
        for j in 0..AROUND {
            let (a, b, c, d) = (idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1));
            for tri in [[a, b, c], [a, c, d]] {
                let mut tr = Triangle::flat(tri.map(|k| verts[k]), 2);
                tr.n = tri.map(|k| norms[k]);
                // Outward winding: the geometric normal along the shading one.
                if (tr.p[1] - tr.p[0]).cross(tr.p[2] - tr.p[0]).dot(tr.n[0]) < 0.0 {
                    tr.p.swap(1, 2);
                    tr.n.swap(1, 2);
                }
                t.push(tr);
            }
        }
    }
    Scene {
        name: "stadium".into(),
        camera: Some(Camera {
            eye: Vec3::new(0.0, 0.8, 2.0),
            target: Vec3::new(0.0, 0.75, 0.0),
            up: Vec3::Y,
            yfov: 55f32.to_radians(),
            aspect: Some(1.0),
            ortho: None,
        }),
        triangles: t,
        materials,
        lights: vec![Light {
            kind: LightKind::Directional,
            position: Vec3::ZERO,
            direction: Vec3::new(-0.4, -0.7, -0.5).normalize(),
            intensity: Vec3::new(2.6, 2.4, 2.1),
            range: None,
        }],
        background: Vec3::new(0.4, 0.55, 0.8),
        warnings: Vec::new(),
        ..Default::default()
    }
}
