//! The path tracer on scenes with known answers, under both architectures
//! (which must agree): white furnaces, single-sided emitters, absorption.

mod common;

use common::{render, sphere_in_furnace};
use glam::Vec3;
use vkwave::render::{Arch, Integrator, RenderOptions};
use vkwave::scene::{
    Camera, Clearcoat, DiffuseTransmission, Light, LightKind, Material, Scene, Sphere, Triangle,
};

fn path_opts(arch: Arch, size: u32, spp: u32) -> RenderOptions {
    RenderOptions {
        width: size,
        height: size,
        spp,
        seed: 5,
        arch,
        integrator: Integrator::Path,
        ..Default::default()
    }
}

/// A square camera at z = 3 looking at the origin, `yfov` degrees.
fn camera_on_z(yfov: f32) -> Camera {
    Camera {
        eye: Vec3::new(0.0, 0.0, 3.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        yfov: yfov.to_radians(),
        aspect: Some(1.0),
        ortho: None,
    }
}

/// Mean and standard deviation of the red radiance over the pixels well
/// inside the furnace sphere's disc, in a `size` x `size` render.
fn sphere_pixel_stats(r: &vkwave::render::RenderReport, size: u32) -> (f64, f64) {
    let c = size as f32 / 2.0 - 0.5;
    let radius = size as f32 * 9.0 / 32.0;
    let mut v = Vec::new();
    for y in 0..size {
        for x in 0..size {
            let (dx, dy) = (x as f32 - c, y as f32 - c);
            if dx * dx + dy * dy < radius * radius {
                v.push(r.film.radiance(x, y).x as f64);
            }
        }
    }
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64;
    (mean, var.sqrt())
}

/// A white, energy-conserving sphere in a uniform white environment is
/// invisible: every pixel has the environment's radiance.
fn assert_furnace(m: Material) {
    let scene = sphere_in_furnace(m.clone());
    let mut images = Vec::new();
    for arch in [Arch::Megakernel, Arch::Wavefront] {
        let r = render(&scene, &path_opts(arch, 32, 64));
        assert_eq!(r.nan_samples, 0);
        // Pixels whose centre ray hits the sphere (the camera looks at it).
        let (mean, _) = sphere_pixel_stats(&r, 32);
        eprintln!("{} ({}): mean radiance {mean:.4}", m.name, arch.name());
        assert!(
            (mean - 1.0).abs() < 0.01,
            "{} ({}): mean radiance {mean} in a furnace of 1",
            m.name,
            arch.name()
        );
        images.push(r);
    }
    let worst = images[0]
        .film
        .pixels
        .iter()
        .zip(&images[1].film.pixels)
        .map(|(a, b)| (a[0] - b[0]).abs().max((a[1] - b[1]).abs()))
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-4, "architectures differ by {worst}");
}

#[test]
fn white_furnace_diffuse_sphere() {
    assert_furnace(Material::lambert("white lambert", Vec3::ONE));
}

#[test]
fn white_furnace_rough_metal_sphere() {
    assert_furnace(Material {
        metallic: 1.0,
        roughness: 0.6,
        ..Material::diffuse("white rough metal", Vec3::ONE)
    });
}

/// The default glTF material (a Lambert base under the dielectric specular
/// layer of ior 1.5) with a white base reflects all the light at every
/// roughness: the base is scaled by what the layer does not reflect.
#[test]
fn white_furnace_default_gltf_material_sphere() {
    for roughness in [0.0, 0.5, 1.0] {
        assert_furnace(Material {
            roughness,
            ..Material::diffuse(
                &format!("white dielectric, roughness {roughness}"),
                Vec3::ONE,
            )
        });
    }
}

/// A uniform background is reached by BSDF sampling alone (no next-event
/// samples of it, which only add variance through the MIS weights): a white
/// dielectric sphere in a white furnace is nearly noise-free. With
/// uniform-sphere light samples its pixel deviation at 64 spp was about
/// 0.033; by BSDF sampling alone about 0.007.
#[test]
fn a_uniform_background_is_sampled_by_the_bsdf_alone() {
    let m = Material {
        roughness: 0.5,
        ..Material::diffuse("white plastic", Vec3::ONE)
    };
    let r = render(&sphere_in_furnace(m), &path_opts(Arch::Wavefront, 32, 64));
    let (mean, sd) = sphere_pixel_stats(&r, 32);
    eprintln!("white plastic furnace: mean {mean:.4}, pixel deviation {sd:.4}");
    assert!((mean - 1.0).abs() < 0.01, "mean {mean}");
    assert!(sd < 0.015, "pixel deviation {sd} at 64 spp");
}

/// KHR_materials_clearcoat over a white Lambert base: still invisible.
#[test]
fn white_furnace_clearcoated_lambert_sphere() {
    assert_furnace(Material {
        clearcoat: Clearcoat {
            weight: 1.0,
            roughness: 0.2,
            ..Default::default()
        },
        ..Material::lambert("white lambert under a clearcoat", Vec3::ONE)
    });
}

#[test]
fn white_furnace_smooth_glass_sphere() {
    // Radiance scaling by 1 / eta^2 going in and eta^2 coming out cancels.
    assert_furnace(Material {
        transmission: 1.0,
        roughness: 0.0,
        ..Material::diffuse("clear glass", Vec3::ONE)
    });
}

fn facing_quad(z: f32, normal_towards_camera: bool, material: u32) -> Vec<Triangle> {
    let (a, b, c, d) = (
        Vec3::new(-1.0, -1.0, z),
        Vec3::new(1.0, -1.0, z),
        Vec3::new(1.0, 1.0, z),
        Vec3::new(-1.0, 1.0, z),
    );
    if normal_towards_camera {
        vec![
            Triangle::flat([a, b, c], material),
            Triangle::flat([a, c, d], material),
        ]
    } else {
        vec![
            Triangle::flat([a, c, b], material),
            Triangle::flat([a, d, c], material),
        ]
    }
}

/// A single-sided emitter is seen from its front only; a double-sided one
/// from both sides.
#[test]
fn emission_follows_sidedness() {
    let le = Vec3::new(2.0, 1.0, 0.5);
    for (double_sided, front) in [(false, true), (false, false), (true, false)] {
        let m = Material {
            double_sided,
            ..Material::emissive("emitter", Vec3::ZERO, le)
        };
        let scene = Scene {
            name: "emitter".into(),
            camera: Some(Camera {
                eye: Vec3::new(0.0, 0.0, 3.0),
                target: Vec3::ZERO,
                up: Vec3::Y,
                yfov: 20f32.to_radians(),
                aspect: Some(1.0),
                ortho: None,
            }),
            triangles: facing_quad(0.0, front, 0),
            materials: vec![m],
            ..Default::default()
        };
        let r = render(&scene, &path_opts(Arch::Wavefront, 8, 4));
        let centre = r.film.radiance(4, 4);
        let expect = if double_sided || front {
            le
        } else {
            Vec3::ZERO
        };
        assert!(
            (centre - expect).abs().max_element() < 1e-4,
            "double_sided {double_sided}, front {front}: {centre} (expected {expect})"
        );
    }
}

/// KHR_materials_diffuse_transmission: a translucent sheet (no specular
/// layer) between the camera and a point light lets through dt / pi times
/// its transmission colour of the irradiance from behind, and reflects
/// (1 - dt) / pi times its base colour of the light in front: every pixel
/// against the closed form I cos / d^2 at its point (an orthographic camera,
/// direct light only), in both architectures; Whitted's direct light lets
/// the light from behind through as well, in its diffuse weight (0.96 of
/// the path tracer's: its Phong highlight keeps F0 = 0.04).
#[test]
fn a_translucent_sheet_lets_the_light_behind_it_through() {
    let (dt, base, color) = (0.6f32, Vec3::new(0.8, 0.3, 0.2), Vec3::new(0.2, 0.9, 0.5));
    let intensity = Vec3::splat(2.0);
    let sheet = Material {
        diffuse_transmission: DiffuseTransmission {
            factor: dt,
            color,
            ..Default::default()
        },
        ..Material::lambert("leaf", base)
    };
    let size = 16u32;
    let half = 0.8f32;
    for light_z in [-1.0f32, 1.0] {
        let scene = Scene {
            name: "translucent sheet".into(),
            camera: Some(Camera {
                ortho: Some(half),
                ..camera_on_z(30.0)
            }),
            triangles: facing_quad(0.0, true, 0),
            materials: vec![sheet.clone()],
            lights: vec![Light {
                kind: LightKind::Point,
                position: Vec3::new(0.0, 0.0, light_z),
                direction: Vec3::NEG_Z,
                intensity,
                range: None,
            }],
            ..Default::default()
        };
        let behind = light_z < 0.0;
        let opts = RenderOptions {
            max_depth: 1,
            ..path_opts(Arch::Megakernel, size, 16)
        };
        let (mk, wf) = common::with_gpu(|gpu| {
            let gs = gpu.upload(&scene).unwrap();
            common::render_both_archs(gpu, &gs, &opts)
        });
        let mut runs = vec![("path megakernel", mk, 1.0), ("path wavefront", wf, 1.0)];
        if behind {
            let whitted = RenderOptions {
                integrator: Integrator::Whitted,
                ..opts.clone()
            };
            runs.push(("whitted", render(&scene, &whitted), 0.96));
        }
        let f = if behind {
            color * (dt / std::f32::consts::PI)
        } else {
            base * ((1.0 - dt) / std::f32::consts::PI)
        };
        for (what, r, scale) in &runs {
            let mut checked = 0;
            for y in 0..size {
                for x in 0..size {
                    let px = (2.0 * (x as f32 + 0.5) / size as f32 - 1.0) * half;
                    let py = (1.0 - 2.0 * (y as f32 + 0.5) / size as f32) * half;
                    if px * px + py * py > 0.36 {
                        continue;
                    }
                    let d = (px * px + py * py + 1.0).sqrt();
                    let expect = f * intensity * (*scale / (d * d * d));
                    let got = r.film.radiance(x, y);
                    assert!(
                        (got - expect).abs().max_element() <= 0.02 * expect.max_element(),
                        "{what}, light {}: pixel ({x}, {y}) {got}, expected {expect}",
                        if behind { "behind" } else { "in front" }
                    );
                    checked += 1;
                }
            }
            assert!(checked > 50);
        }
    }
}

/// KHR_materials_volume under diffuse transmission: a translucent slab
/// (its front and back faces) absorbs along what its diffusely transmitted
/// rays travel inside it, so a red-absorbing volume turns the light that
/// comes through cyan, and a clear one lets every channel through alike.
#[test]
fn a_translucent_solid_absorbs_inside() {
    let slab = |attenuation_color: Vec3| {
        let m = Material {
            diffuse_transmission: DiffuseTransmission {
                factor: 1.0,
                ..Default::default()
            },
            attenuation_color,
            attenuation_distance: 0.25,
            ..Material::lambert("wax", Vec3::ONE)
        };
        let mut triangles = facing_quad(0.0, true, 0);
        triangles.extend(facing_quad(-0.5, false, 0));
        Scene {
            name: "translucent slab".into(),
            camera: Some(Camera {
                ortho: Some(0.5),
                ..camera_on_z(30.0)
            }),
            triangles,
            materials: vec![m],
            lights: vec![Light {
                kind: LightKind::Point,
                position: Vec3::new(0.0, 0.0, -1.5),
                direction: Vec3::NEG_Z,
                intensity: Vec3::splat(4.0),
                range: None,
            }],
            ..Default::default()
        }
    };
    let opts = RenderOptions {
        max_depth: 3,
        ..path_opts(Arch::Wavefront, 8, 64)
    };
    let mean = |r: &vkwave::render::RenderReport| {
        r.film
            .pixels
            .iter()
            .map(|p| Vec3::new(p[0], p[1], p[2]))
            .sum::<Vec3>()
            / r.film.pixels.len() as f32
    };
    let clear = mean(&render(&slab(Vec3::ONE), &opts));
    let red_absorbed = mean(&render(&slab(Vec3::new(0.2, 1.0, 1.0)), &opts));
    assert!(
        clear.min_element() > 0.01,
        "the slab lets light through: {clear}"
    );
    assert!(
        (clear.x - clear.y).abs() < 1e-5 * clear.y && (clear.y - clear.z).abs() < 1e-5 * clear.y,
        "clear: {clear}"
    );
    // Green and blue as before; red through at least 0.5 / 0.25 = 2
    // attenuation lengths: at most 0.2^2 of it.
    assert!(
        (red_absorbed.y - clear.y).abs() < 1e-5 * clear.y
            && red_absorbed.x < 0.04 * clear.x
            && red_absorbed.x > 0.0,
        "red-absorbing: {red_absorbed} against clear {clear}"
    );
}

/// Beer-Lambert: a clear slab of thickness d with absorption colour c at
/// distance d transmits c (times the two interfaces' Fresnel transmittance).
#[test]
fn absorption_inside_a_solid_dielectric() {
    let c = Vec3::new(0.5, 0.8, 0.9);
    let glass = Material {
        transmission: 1.0,
        roughness: 0.0,
        ior: 1.5,
        attenuation_color: c,
        attenuation_distance: 1.0,
        ..Material::diffuse("tinted glass", Vec3::ONE)
    };
    let mut triangles = facing_quad(0.5, true, 0);
    triangles.extend(facing_quad(-0.5, false, 0));
    for t in &mut triangles {
        for p in &mut t.p {
            p.x *= 50.0;
            p.y *= 50.0;
        }
    }
    let scene = Scene {
        name: "absorbing slab".into(),
        camera: Some(Camera {
            eye: Vec3::new(0.0, 0.0, 3.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            yfov: 2f32.to_radians(),
            aspect: Some(1.0),
            ortho: None,
        }),
        triangles,
        materials: vec![glass],
        background: Vec3::ONE,
        ..Default::default()
    };
    let r = render(&scene, &path_opts(Arch::Megakernel, 4, 256));
    let got = r.film.mean();
    // Fresnel at normal incidence: R = 0.04 per face. Light straight through:
    // (1 - R)^2 c; multiple internal reflections add (1-R)^2 R^2 c^3 ...; the
    // reflected part sees the white background too (R + ...). Bounds suffice:
    let through = (1.0 - 0.04f32).powi(2) * c;
    let lo = through;
    let hi = through + Vec3::splat(0.04 + 0.01);
    assert!(
        got.cmpge(lo * 0.97).all() && got.cmple(hi * 1.03).all(),
        "slab transmits {got}, expected between {lo} and {hi}"
    );
}

/// A Lambert plane under an environment map with a small, very bright sun:
/// L = albedo / pi * integral of L_env cos(theta) over the upper hemisphere
/// (computed here from the map's own bilinear radiance). Importance sampling
/// of the map and MIS against the BSDF must both be unbiased for this to hold.
#[test]
fn lambert_plane_under_an_environment_map() {
    use vkwave::scene::env::EnvMap;
    // A smaller, brighter sun than the CPU test's, low in the west.
    let env = EnvMap::sun_and_sky(
        256,
        128,
        Vec3::new(0.4, 0.6, 0.9),
        Vec3::new(-0.6, 0.5, 0.4).normalize(),
        0.998,
        Vec3::new(900.0, 800.0, 600.0),
    );
    // Irradiance on the upward-facing plane by quadrature over the hemisphere.
    let e = env.irradiance_up(1024);
    let albedo = 0.6;
    let expect = e * albedo / std::f32::consts::PI;
    let s = 1000.0;
    let (a, b, c, d) = (
        Vec3::new(-s, 0.0, -s),
        Vec3::new(s, 0.0, -s),
        Vec3::new(s, 0.0, s),
        Vec3::new(-s, 0.0, s),
    );
    let scene = Scene {
        name: "plane under a sky".into(),
        camera: Some(Camera {
            eye: Vec3::new(0.0, 2.0, 0.0),
            target: Vec3::new(0.0, 0.0, -0.01),
            up: Vec3::Y,
            yfov: 30f32.to_radians(),
            aspect: Some(1.0),
            ortho: None,
        }),
        triangles: vec![Triangle::flat([a, c, b], 0), Triangle::flat([a, d, c], 0)],
        materials: vec![Material::lambert("grey", Vec3::splat(albedo))],
        ..Default::default()
    };
    let mut means = Vec::new();
    for arch in [Arch::Megakernel, Arch::Wavefront] {
        let opts = RenderOptions {
            env: Some(std::sync::Arc::new(env.clone())),
            ..path_opts(arch, 16, 64)
        };
        let r = render(&scene, &opts);
        let got = r.film.mean();
        eprintln!("{}: plane radiance {got}, expected {expect}", arch.name());
        let rel = ((got - expect) / expect).abs().max_element();
        assert!(rel < 0.015, "{}: {got} vs {expect} ({rel})", arch.name());
        means.push(got);
    }
    assert!((means[0] - means[1]).abs().max_element() < 1e-4 * means[0].max_element());
}

/// AOVs come out the same whether the image is one batch or many.
#[test]
fn aovs_are_the_same_across_batches_and_architectures() {
    let scene = vkwave::scene::builtin::cornell();
    let mut all = Vec::new();
    for arch in [Arch::Megakernel, Arch::Wavefront] {
        for rows in [None, Some(7)] {
            let opts = RenderOptions {
                aov: true,
                max_batch_rows: rows,
                ..path_opts(arch, 24, 2)
            };
            let r = render(&scene, &opts);
            if rows.is_some() {
                assert!(r.batches > 1);
            }
            all.push(r.aov.unwrap());
        }
    }
    for a in &all[1..] {
        for (i, (x, y)) in a.albedo.iter().zip(&all[0].albedo).enumerate() {
            let d = (Vec3::from(*x) - Vec3::from(*y)).abs().max_element();
            assert!(d < 1e-5, "albedo of pixel {i} differs by {d}");
        }
        for (i, (x, y)) in a.depth.iter().zip(&all[0].depth).enumerate() {
            let same = x == y || (x - y).abs() <= 1e-4 * y.abs().max(1.0);
            assert!(same, "depth of pixel {i}: {x} vs {y}");
        }
        for (x, y) in a.normal.iter().zip(&all[0].normal) {
            assert!((Vec3::from(*x) - Vec3::from(*y)).length() < 1e-4);
        }
        assert_eq!(a.coverage, all[0].coverage);
        assert_eq!(a.emitter, all[0].emitter);
        for (i, (x, y)) in a.moments.iter().zip(&all[0].moments).enumerate() {
            for k in 0..2 {
                let tol = 1e-4 * y[k].abs().max(1e-3);
                assert!(
                    (x[k] - y[k]).abs() <= tol,
                    "moments of pixel {i}: {x:?} vs {y:?}"
                );
            }
        }
    }
    // The light is seen directly: its pixels say so, and the walls' do not.
    let a = &all[0];
    let lit = a.emitter.iter().filter(|&&e| e > 0.99).count();
    assert!(lit > 0 && lit < a.emitter.len() / 4, "{lit} emitter pixels");
}

/// A perfect mirror's AOVs are those of what it reflects: a mirror sphere in
/// front of the camera reflects an emissive green quad behind the camera
/// (nothing else in the scene), so its centre pixel's albedo is green, its
/// normal the quad's (facing the reflected ray, +z towards -z), its distance
/// the reflected segment's (sphere at z = 1 to quad at z = 4), and it is an
/// emitter pixel. Pixels off the sphere see nothing: no coverage.
#[test]
fn a_mirror_shows_the_aovs_of_what_it_reflects() {
    let green = Vec3::new(0.1, 0.8, 0.2);
    let quad = |z: f32| {
        let c = [
            Vec3::new(-20.0, -20.0, z),
            Vec3::new(20.0, -20.0, z),
            Vec3::new(20.0, 20.0, z),
            Vec3::new(-20.0, 20.0, z),
        ];
        [
            Triangle::flat([c[0], c[2], c[1]], 1),
            Triangle::flat([c[0], c[3], c[2]], 1),
        ]
    };
    let scene = Scene {
        name: "mirror and quad".into(),
        camera: Some(camera_on_z(30.0)),
        spheres: vec![Sphere {
            center: Vec3::ZERO,
            radius: 1.0,
            material: 0,
        }],
        triangles: quad(4.0).to_vec(),
        materials: vec![
            Material {
                metallic: 1.0,
                roughness: 0.0,
                ..Material::diffuse("mirror", Vec3::ONE)
            },
            // Lambertian (no specular layer), so that its AOV albedo is its
            // base colour for both integrators.
            Material {
                double_sided: true,
                specular: 0.0,
                ..Material::emissive("green light", green, Vec3::splat(2.0))
            },
        ],
        ..Default::default()
    };
    for integrator in [Integrator::Path, Integrator::Whitted] {
        for arch in [Arch::Megakernel, Arch::Wavefront] {
            let opts = RenderOptions {
                aov: true,
                integrator,
                ..path_opts(arch, 16, 4)
            };
            let r = render(&scene, &opts);
            let a = r.aov.as_ref().unwrap();
            let what = format!("{} {}", integrator.name(), arch.name());
            let c = 8 * 16 + 8;
            let albedo = Vec3::from(a.albedo[c]);
            assert!(
                (albedo - green).abs().max_element() < 1e-3,
                "{what}: albedo {albedo}"
            );
            let n = Vec3::from(a.normal[c]);
            assert!((n - Vec3::NEG_Z).length() < 1e-3, "{what}: normal {n}");
            assert!(
                (a.depth[c] - 3.0).abs() < 0.05,
                "{what}: depth {}",
                a.depth[c]
            );
            assert_eq!((a.coverage[c], a.emitter[c]), (1.0, 1.0), "{what}");
            assert_eq!(
                (a.coverage[0], a.albedo[0]),
                (0.0, [0.0; 3]),
                "{what}: corner"
            );
        }
    }
}

/// The noise of a rough white metal in a white furnace (pixel standard
/// The noise of a rough white metal in a white furnace (pixel standard
/// deviation at `spp`, 64 x 64, seed 5): (roughness, mean, sd) for each.
fn furnace_noise(spp: u32) -> Vec<(f32, f64, f64)> {
    [0.3f32, 0.5, 0.8]
        .into_iter()
        .map(|r| {
            let m = Material {
                metallic: 1.0,
                roughness: r,
                ..Material::diffuse("white metal", Vec3::ONE)
            };
            let rep = render(&sphere_in_furnace(m), &path_opts(Arch::Wavefront, 64, spp));
            let (mean, sd) = sphere_pixel_stats(&rep, 64);
            (r, mean, sd)
        })
        .collect()
}

/// The furnace noise at 128 spp stays at what bounded VNDF sampling and
/// the tabulated multiple-scattering CDF give: 0.0054 / 0.0152 / 0.0240 at
/// roughness 0.3 / 0.5 / 0.8, where plain VNDF and cosine sampling gave
/// 0.0093 / 0.0229 / 0.0440 (reflections below the horizon are wasted
/// samples). The bounds leave 25% headroom.
#[test]
fn rough_metal_furnace_noise_stays_low() {
    for ((r, mean, sd), bound) in furnace_noise(128).into_iter().zip([0.007, 0.019, 0.030]) {
        eprintln!("roughness {r}: mean {mean:.4}, pixel sd {sd:.4}");
        assert!((mean - 1.0).abs() < 0.01, "roughness {r}: mean {mean}");
        assert!(sd < bound, "roughness {r}: pixel sd {sd:.4}, above {bound}");
    }
}

/// `clamp` caps every sample's largest channel, so no pixel's mean passes
/// it (the light does without it), in both architectures.
#[test]
fn the_sample_clamp_caps_every_pixel() {
    let scene = vkwave::scene::builtin::cornell();
    for arch in [Arch::Megakernel, Arch::Wavefront] {
        let peak = |clamp: Option<f32>| {
            let r = render(
                &scene,
                &RenderOptions {
                    clamp,
                    ..path_opts(arch, 16, 4)
                },
            );
            r.film
                .pixels
                .iter()
                .map(|p| p[0].max(p[1]).max(p[2]))
                .fold(0f32, f32::max)
        };
        let (free, capped) = (peak(None), peak(Some(0.5)));
        assert!(free > 1.0, "{}: the light is bright ({free})", arch.name());
        assert!(
            capped <= 0.5 + 1e-5,
            "{}: clamped peak {capped}",
            arch.name()
        );
    }
}

#[test]
fn path_tracer_agrees_with_the_mitsuba_references() {
    // The three Mitsuba 3 references (tests/reference/compare_mitsuba.py:
    // 128 x 128, 16384 spp, the same scenes exported): the Lambertian
    // Cornell box, the one with a perfect mirror and a glass sphere (delta
    // lobes, a caustic), and nearest-sampled tiled textures under a point
    // light. At 64 spp the image's mean is within 3% per channel and the
    // relative RMSE is that of 64 samples' noise (0.12, 0.33 and 0.08
    // measured; an integrator, a BSDF or a texture lookup that is off by a
    // few percent anywhere shows).
    for (scene, file, max_rmse) in [
        (
            vkwave::scene::builtin::cornell(),
            "cornell_mitsuba_128.exr",
            0.2,
        ),
        (
            vkwave::scene::builtin::cornell_glass(),
            "cornell-glass_mitsuba_128.exr",
            0.45,
        ),
        (
            Scene::load(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/tests/scenes/textured_lambert.toml"
            ))
            .unwrap(),
            "textured_lambert_mitsuba_128.exr",
            0.15,
        ),
    ] {
        let path = format!("{}/tests/reference/{file}", env!("CARGO_MANIFEST_DIR"));
        let reference = image::open(&path).unwrap().to_rgb32f();
        let opts = RenderOptions {
            max_depth: 8,
            ..path_opts(Arch::Wavefront, reference.width(), 64)
        };
        let img = render(&scene, &opts).film;
        let n = img.pixels.len() as f64;
        let mut mean = [0.0f64; 3];
        let mut ref_mean = [0.0f64; 3];
        let mut sq = 0.0f64;
        for (p, q) in img.pixels.iter().zip(reference.pixels()) {
            for c in 0..3 {
                mean[c] += p[c] as f64 / n;
                ref_mean[c] += q.0[c] as f64 / n;
                sq += ((p[c] - q.0[c]) as f64).powi(2) / (3.0 * n);
            }
        }
        for c in 0..3 {
            let rel = (mean[c] - ref_mean[c]).abs() / ref_mean[c];
            assert!(
                rel < 0.03,
                "{}: channel {c} mean {} against Mitsuba's {}",
                scene.name,
                mean[c],
                ref_mean[c]
            );
        }
        let grand = ref_mean.iter().sum::<f64>() / 3.0;
        let rmse = sq.sqrt() / grand;
        assert!(rmse < max_rmse, "{}: relative RMSE {rmse}", scene.name);
    }
}

/// A dispersive glass sphere (KHR_materials_dispersion, Abbe number 20) in
/// a white furnace stays white: each path's wavelength weights average to
/// one in every channel, and refraction at any IOR keeps the furnace's
/// radiance; both architectures make the same image.
#[test]
fn white_furnace_dispersive_glass_sphere() {
    let scene = sphere_in_furnace(Material {
        transmission: 1.0,
        roughness: 0.0,
        dispersion: 1.0,
        ..Material::diffuse("dispersive glass", Vec3::ONE)
    });
    let (mk, wf) = common::with_gpu(|gpu| {
        let gs = gpu.upload(&scene).unwrap();
        common::render_both_archs(gpu, &gs, &path_opts(Arch::Megakernel, 32, 128))
    });
    assert_eq!(mk.nan_samples, 0);
    let (c, radius) = (15.5f32, 9.0f32);
    let mut sum = Vec3::ZERO;
    let mut n = 0;
    for y in 0..32 {
        for x in 0..32 {
            let (dx, dy) = (x as f32 - c, y as f32 - c);
            if dx * dx + dy * dy < radius * radius {
                sum += mk.film.radiance(x, y);
                n += 1;
            }
        }
    }
    let mean = sum / n as f32;
    assert!(
        (mean - Vec3::ONE).abs().max_element() < 0.02,
        "mean radiance {mean} in a furnace of 1"
    );
    let worst = common::max_pixel_difference(&mk, &wf);
    assert!(worst < 1e-4, "architectures differ by {worst}");
}

/// The triangles of a prism along y (|y| <= 2) whose cross-section in x-z
/// is `v`, every face wound outwards.
fn prism(v: [(f32, f32); 3], material: u32) -> Vec<Triangle> {
    let centre = Vec3::new(
        (v[0].0 + v[1].0 + v[2].0) / 3.0,
        0.0,
        (v[0].1 + v[1].1 + v[2].1) / 3.0,
    );
    let p = |i: usize, y: f32| Vec3::new(v[i % 3].0, y, v[i % 3].1);
    let outward = |t: [Vec3; 3]| {
        let n = (t[1] - t[0]).cross(t[2] - t[0]);
        let mid = (t[0] + t[1] + t[2]) / 3.0;
        Triangle::flat(
            if n.dot(mid - centre) < 0.0 {
                [t[0], t[2], t[1]]
            } else {
                t
            },
            material,
        )
    };
    let mut tris = vec![
        outward([p(0, -2.0), p(1, -2.0), p(2, -2.0)]),
        outward([p(0, 2.0), p(1, 2.0), p(2, 2.0)]),
    ];
    for i in 0..3 {
        tris.push(outward([p(i, -2.0), p(i + 1, -2.0), p(i + 1, 2.0)]));
        tris.push(outward([p(i, -2.0), p(i + 1, 2.0), p(i, 2.0)]));
    }
    tris
}

/// Where a ray down -z at `x` leaves the prism `v` (x-z) and lands on the
/// plane z = `screen`, at IOR `n`, with the share of it the two Fresnel
/// transmissions pass (the CPU reference of the prism test), or None if it
/// misses or is totally reflected inside.
fn through_prism(v: [(f32, f32); 3], x: f32, n: f32, screen: f32) -> Option<(f32, f32)> {
    use glam::Vec2;
    let centre = (Vec2::from(v[0]) + Vec2::from(v[1]) + Vec2::from(v[2])) / 3.0;
    let hit = |o: Vec2, d: Vec2| {
        let mut best: Option<(f32, Vec2)> = None;
        for i in 0..3 {
            let (a, b) = (Vec2::from(v[i]), Vec2::from(v[(i + 1) % 3]));
            let e = b - a;
            let den = d.perp_dot(e);
            if den.abs() < 1e-12 {
                continue;
            }
            let t = (a - o).perp_dot(e) / den;
            let s = (a - o).perp_dot(d) / den;
            if t > 1e-5 && (0.0..=1.0).contains(&s) && best.is_none_or(|(bt, _)| t < bt) {
                let mut nrm = Vec2::new(e.y, -e.x).normalize();
                if nrm.dot((a + b) / 2.0 - centre) < 0.0 {
                    nrm = -nrm;
                }
                best = Some((t, nrm));
            }
        }
        best
    };
    // Refraction of d through a surface of normal nrm (facing d) from IOR
    // eta_i to eta_t, with its unpolarised Fresnel transmittance.
    let refract = |d: Vec2, nrm: Vec2, eta_i: f32, eta_t: f32| {
        let cos_i = -d.dot(nrm);
        let eta = eta_i / eta_t;
        let k = 1.0 - eta * eta * (1.0 - cos_i * cos_i);
        if k < 0.0 {
            return None;
        }
        let cos_t = k.sqrt();
        let rs = (eta_i * cos_i - eta_t * cos_t) / (eta_i * cos_i + eta_t * cos_t);
        let rp = (eta_t * cos_i - eta_i * cos_t) / (eta_t * cos_i + eta_i * cos_t);
        Some((
            eta * d + (eta * cos_i - cos_t) * nrm,
            1.0 - 0.5 * (rs * rs + rp * rp),
        ))
    };
    let (o, d) = (Vec2::new(x, 5.0), Vec2::new(0.0, -1.0));
    let (t, n1) = hit(o, d)?;
    let (d, t1) = refract(d, n1, 1.0, n)?;
    let p = o + t * Vec2::new(0.0, -1.0);
    let (t, n2) = hit(p, d)?;
    let p = p + t * d;
    let (d, t2) = refract(d, -n2, n, 1.0)?;
    (d.y < 0.0).then(|| (p.x + (screen - p.y) / d.y * d.x, t1 * t2))
}

/// A prism splits white light (KHR_materials_dispersion): an orthographic
/// camera looks through a 60-degree glass prism of Abbe number 20 at a
/// narrow white stripe, which the prism turns into a spectrum across the
/// image, red least deviated. Each channel's profile across the image is
/// checked against a CPU trace of the same rays (Snell's law and Fresnel
/// at each wavelength, spectral.rs's weights): its centroid to a quarter
/// of a pixel and its sum to 3% (measured: 0.01 px and 0.9%). Without dispersion the three channels fall on
/// one place.
#[test]
fn a_prism_splits_white_light_into_its_colours() {
    let phi = 75f32.to_radians();
    let v: [(f32, f32); 3] = std::array::from_fn(|k| {
        let a = phi + k as f32 * 2.0 * std::f32::consts::PI / 3.0;
        (a.cos(), a.sin())
    });
    let (size, half, screen, nd) = (64u32, 0.25f32, -2.5f32, 1.5f32);
    let stripe_x = through_prism(v, 0.0, nd, screen).unwrap().0;
    let stripe_w = 0.02f32;
    let le = 4.0f32;
    let stripe = {
        let (a, b) = (stripe_x - stripe_w / 2.0, stripe_x + stripe_w / 2.0);
        let q = |x: f32, y: f32| Vec3::new(x, y, screen);
        vec![
            Triangle::flat([q(a, -3.0), q(b, -3.0), q(b, 3.0)], 1),
            Triangle::flat([q(a, -3.0), q(b, 3.0), q(a, 3.0)], 1),
        ]
    };
    let px = |x: f32| (2.0 * x / size as f32 - 1.0) * half;
    for dispersion in [1.0f32, 0.0] {
        let mut triangles = prism(v, 0);
        triangles.extend(stripe.clone());
        let scene = Scene {
            name: "prism".into(),
            camera: Some(Camera {
                ortho: Some(half),
                ..camera_on_z(30.0)
            }),
            triangles,
            materials: vec![
                Material {
                    transmission: 1.0,
                    roughness: 0.0,
                    ior: nd,
                    dispersion,
                    ..Material::diffuse("flint", Vec3::ONE)
                },
                Material {
                    double_sided: true,
                    ..Material::emissive("stripe", Vec3::ZERO, Vec3::splat(le))
                },
            ],
            ..Default::default()
        };
        let (mk, wf) = common::with_gpu(|gpu| {
            let gs = gpu.upload(&scene).unwrap();
            common::render_both_archs(gpu, &gs, &path_opts(Arch::Megakernel, size, 256))
        });
        // The CPU reference: each column's expected radiance, over 16
        // positions in the pixel and 400 wavelengths.
        let mut expect = vec![Vec3::ZERO; size as usize];
        for (col, e) in expect.iter_mut().enumerate() {
            for s in 0..16 {
                let x = px(col as f32 + (s as f32 + 0.5) / 16.0);
                for k in 0..400 {
                    let l = vkwave::render::spectral::MIN_NM
                        + vkwave::render::spectral::RANGE_NM * (k as f32 + 0.5) / 400.0;
                    let n = vkwave::render::spectral::dispersive_ior(nd, dispersion, l);
                    if let Some((sx, tr)) = through_prism(v, x, n, screen) {
                        if (sx - stripe_x).abs() < stripe_w / 2.0 {
                            *e += vkwave::render::spectral::wavelength_weight(l) * (le * tr);
                        }
                    }
                }
            }
            *e /= 16.0 * 400.0;
        }
        for (arch, r) in [("megakernel", &mk), ("wavefront", &wf)] {
            assert_eq!(r.nan_samples, 0);
            let mut got = vec![Vec3::ZERO; size as usize];
            for y in 0..size {
                for (x, g) in got.iter_mut().enumerate() {
                    *g += r.film.radiance(x as u32, y) / size as f32;
                }
            }
            let centroid = |p: &[Vec3], c: usize| {
                let w: f32 = p.iter().map(|v| v[c]).sum();
                (
                    p.iter()
                        .enumerate()
                        .map(|(i, v)| i as f32 * v[c])
                        .sum::<f32>()
                        / w,
                    w,
                )
            };
            let mut at = [0.0f32; 3];
            for (c, at) in at.iter_mut().enumerate() {
                let ((cg, wg), (ce, we)) = (centroid(&got, c), centroid(&expect, c));
                eprintln!("dispersion {dispersion}, {arch}, channel {c}: centroid {cg:.2} px (CPU {ce:.2}), sum {wg:.4} (CPU {we:.4})");
                assert!(
                    (cg - ce).abs() < 0.25,
                    "dispersion {dispersion}, {arch}, channel {c}: centroid {cg} px, expected {ce}"
                );
                assert!(
                    (wg / we - 1.0).abs() < 0.03,
                    "dispersion {dispersion}, {arch}, channel {c}: sum {wg}, expected {we}"
                );
                *at = cg;
            }
            if dispersion > 0.0 {
                // Red is deviated least, blue most (the stripe is where the
                // d line lands from the middle column): a spectrum across
                // much of the image, red, green, blue in order.
                assert!(
                    at[0] > at[1] && at[1] > at[2] && at[0] - at[2] > 8.0,
                    "{arch}: red at {}, green at {}, blue at {} px",
                    at[0],
                    at[1],
                    at[2]
                );
            } else {
                assert!(
                    (at[0] - at[2]).abs() < 0.3,
                    "{arch}: red at {}, blue at {} px",
                    at[0],
                    at[2]
                );
            }
        }
    }
}
