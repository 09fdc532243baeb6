//! Tiers 2-4 on the Vulkan device, every test under the validation layers with
//! synchronization validation (a message fails the test): GPU against the CPU
//! reference, scenes with known answers, both kernel layouts agreeing, batches,
//! and proof that the validation sink catches a deliberate misuse.

mod common;

use common::with_gpu;
use glam::Vec3;
use vkwave::accel::{trace_cost, AccelKind, GpuGeometry};
use vkwave::gpu_types::*;
use vkwave::render::{Arch, Integrator, Kernel, RenderOptions};
use vkwave::scene::{builtin, Camera, Light, LightKind, Material, Scene, Triangle};

/// Tolerance on t between GPU and CPU: relative 1e-4 (the same float ops, but
/// the GPU compiler may contract multiply-adds).
const T_TOL: f32 = 1e-4;

/// 3000 triangles and 40 spheres in [-5, 5]^3.
fn soup(seed: u64) -> Scene {
    common::soup(seed, 3000, 40, 5.0, 0.6..0.6001, 0.1..0.7)
}

/// Rays from [-8, 8]^3 aimed into [-4, 4]^3.
fn random_rays(seed: u64, n: usize) -> Vec<GpuRay> {
    common::random_rays(seed, n, 8.0, Some(4.0))
        .into_iter()
        .map(|(o, d)| common::ray_towards(o, o + d))
        .collect()
}

/// Compares GPU hits with the CPU reference traversal of the same bytes,
/// and the traversal's work: the same nodes fetched and primitives tested
/// show the GPU walks the structure in the CPU twin's order.
fn compare(scene: &Scene, rays: &[GpuRay], any_hit: bool) {
    compare_in(scene, rays, any_hit, AccelKind::Bvh)
}

fn compare_in(scene: &Scene, rays: &[GpuRay], any_hit: bool, accel: AccelKind) {
    let g = GpuGeometry::build_with(scene, accel);
    let kernel = if any_hit {
        Kernel::TraceAny
    } else {
        Kernel::TraceClosest
    };
    let res = with_gpu(|gpu| {
        let gs = gpu.upload_with(scene, accel).expect("upload");
        gpu.trace_with(&gs, rays, kernel).expect("trace on the GPU")
    });
    let gpu_hits = &res.hits;
    assert_eq!(gpu_hits.len(), rays.len());
    let mut same = 0;
    let mut same_cost = 0;
    let mut hits = 0;
    for ((ray, gh), gc) in rays.iter().zip(gpu_hits).zip(&res.cost) {
        let (ch, overflow, cc) = trace_cost(
            &g,
            ray.origin.into(),
            ray.dir.into(),
            ray.tmin,
            ray.tmax,
            any_hit,
        );
        assert!(!overflow);
        same_cost += (cc == *gc) as usize;
        if any_hit {
            if (gh.prim != NO_HIT) == ch.is_hit() {
                same += 1;
            }
            continue;
        }
        if gh.prim == ch.prim && gh.inst == ch.inst {
            same += 1;
            if ch.is_hit() {
                hits += 1;
                let rel = (gh.t - ch.t).abs() / ch.t.abs().max(1e-3);
                assert!(
                    rel <= T_TOL,
                    "t differs: gpu {} cpu {} (prim {})",
                    gh.t,
                    ch.t,
                    ch.prim
                );
            }
        }
    }
    let frac = same as f64 / rays.len() as f64;
    assert!(
        frac >= 0.999,
        "{accel:?}: only {:.4}% of rays agree",
        frac * 100.0
    );
    let frac = same_cost as f64 / rays.len() as f64;
    assert!(
        frac >= 0.99,
        "{accel:?}: only {:.4}% of rays did the same traversal work",
        frac * 100.0
    );
    if !any_hit {
        assert!(
            hits > rays.len() / 10,
            "too few hits ({hits}) for the comparison to mean anything"
        );
    }
}

#[test]
fn gpu_closest_hits_match_cpu_on_random_rays() {
    compare(&soup(1), &random_rays(2, 20000), false);
}

#[test]
fn gpu_any_hit_matches_cpu_occlusion() {
    compare(&soup(3), &random_rays(4, 20000), true);
}

#[test]
fn gpu_two_level_bvh_matches_its_cpu_twin() {
    // Instances under rotation, non-uniform scale and mirroring: the same
    // hits (primitive and instance), the same work at both levels.
    let scene = common::instanced_scene(21);
    compare(&scene, &random_rays(22, 20000), false);
    compare(&scene, &random_rays(23, 20000), true);
}

#[test]
fn two_level_bvh_makes_the_flattened_image() {
    // The same scene through its two-level BVH and with every instance's
    // triangles copied into world space (and through the grid, which takes
    // the copies): the same image, for Whitted and the path tracer, up to
    // the rounding of object- against world-space intersection (a ray that
    // grazes an edge may go either way). The wavefront runs both
    // integrators; the megakernel, whose two-level traversal is the same
    // function at its own call sites, Whitted only (its default): the path
    // megakernel of this scene of every primitive kind is three more
    // variants of 6-8 s each to compile cold, and the path megakernel's
    // instances are compared with the wavefront's on the forest
    // (`architectures_make_the_same_image_on_every_builtin_scene`).
    let mut scene = common::instanced_scene(31);
    scene.camera = Some(Camera {
        eye: Vec3::new(0.0, 4.0, 16.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        yfov: 50f32.to_radians(),
        aspect: None,
        ortho: None,
    });
    scene.lights.push(Light {
        kind: LightKind::Directional,
        position: Vec3::ZERO,
        direction: Vec3::new(-0.3, -1.0, -0.4).normalize(),
        intensity: Vec3::splat(2.0),
        range: None,
    });
    scene.background = Vec3::new(0.3, 0.4, 0.5);
    let flat = scene.flattened().unwrap();
    for integrator in [Integrator::Whitted, Integrator::Path] {
        for arch in [Arch::Megakernel, Arch::Wavefront] {
            if arch == Arch::Megakernel && integrator == Integrator::Path {
                continue;
            }
            let opts = RenderOptions {
                integrator,
                width: 64,
                height: 48,
                ..small_opts(arch)
            };
            let (a, b, c) = with_gpu(|gpu| {
                let gs = gpu.upload(&scene).unwrap();
                assert!(gs.two_level.is_some());
                let a = gpu.render(&gs, &opts, &mut |_| {}).unwrap();
                let fs = gpu.upload(&flat).unwrap();
                assert!(fs.two_level.is_none());
                let b = gpu.render(&fs, &opts, &mut |_| {}).unwrap();
                let gg = gpu.upload_with(&scene, AccelKind::Grid).unwrap();
                let c = gpu.render(&gg, &opts, &mut |_| {}).unwrap();
                (a, b, c)
            });
            let what = format!("{} {}", integrator.name(), arch.name());
            for (other, name) in [(&b, "flattened"), (&c, "grid")] {
                let (mut sum, mut off) = (0.0f64, 0);
                for (pa, pb) in a.film.pixels.iter().zip(&other.film.pixels) {
                    let d = (0..3)
                        .map(|k| (pa[k] - pb[k]).abs() / (1.0 + pa[k].abs()))
                        .fold(0.0f32, f32::max);
                    sum += d as f64;
                    off += (d > 1e-3) as usize;
                }
                let n = a.film.pixels.len();
                let mean = sum / n as f64;
                assert!(
                    off * 100 <= n && mean < 1e-3,
                    "{what}: two-level against {name}: {off} of {n} pixels differ, mean {mean}"
                );
            }
            let lit = a.film.pixels.iter().filter(|p| p[0] > 0.05).count();
            assert!(
                lit > a.film.pixels.len() / 4,
                "{what}: the image is mostly dark"
            );
        }
    }
}

#[test]
fn gpu_grid_octree_and_kdtree_match_their_cpu_twins() {
    for accel in [AccelKind::Grid, AccelKind::Octree, AccelKind::Kdtree] {
        compare_in(&soup(5), &random_rays(6, 8000), false, accel);
        compare_in(&soup(7), &random_rays(8, 8000), true, accel);
        let scene = builtin::primitives();
        let rays = vkwave::render::camera_rays(&scene.camera_or_default(), 64, 36);
        compare_in(&scene, &rays, false, accel);
    }
}

#[test]
fn gpu_primary_hits_match_cpu_camera_rays() {
    let scene = builtin::cornell();
    let rays = vkwave::render::camera_rays(&scene.camera_or_default(), 96, 96);
    compare(&scene, &rays, false);
}

/// A Lambert plane under a point light: L = f I cos(theta) / d^2 at every pixel.
#[test]
fn lambert_plane_under_point_light_has_the_analytic_radiance() {
    let albedo = 0.5f32;
    let intensity = 10.0f32;
    let light_pos = Vec3::new(0.0, 2.0, 0.0);
    let mut triangles = Vec::new();
    builtin::push_quad(
        &mut triangles,
        [
            Vec3::new(-50.0, 0.0, -50.0),
            Vec3::new(50.0, 0.0, -50.0),
            Vec3::new(50.0, 0.0, 50.0),
            Vec3::new(-50.0, 0.0, 50.0),
        ],
        0,
        Vec3::Y,
    );
    let camera = Camera {
        eye: Vec3::new(0.0, 3.0, 3.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        yfov: 60f32.to_radians(),
        aspect: Some(1.0),
        ortho: None,
    };
    let scene = Scene {
        name: "lambert plane".into(),
        camera: Some(camera.clone()),
        triangles,
        materials: vec![Material::lambert("grey", Vec3::splat(albedo))],
        lights: vec![Light {
            kind: LightKind::Point,
            position: light_pos,
            direction: Vec3::ZERO,
            intensity: Vec3::splat(intensity),
            range: None,
        }],
        ..Default::default()
    };
    // 64 samples of the scrambled Sobol sequence per pixel integrate the smooth falloff
    // to about 1% (the two BRDFs differ by 4%).
    let (w, h, spp) = (32u32, 32u32, 64u32);
    for integrator in [Integrator::Whitted, Integrator::Path] {
        let report = common::render(
            &scene,
            &RenderOptions {
                width: w,
                height: h,
                spp,
                seed: 3,
                integrator,
                ..Default::default()
            },
        );
        // Whitted's BRDF at roughness 1: Lambert kd = 0.96 albedo plus a constant
        // Blinn-Phong lobe (exponent 0) of F0 = 0.04: f = (0.96 albedo + 0.04) / pi.
        // The path tracer's BSDF for a Lambert material (specular 0): albedo / pi.
        let f = match integrator {
            Integrator::Whitted => (0.96 * albedo + 0.04) / std::f32::consts::PI,
            Integrator::Path => albedo / std::f32::consts::PI,
            Integrator::Radiosity => unreachable!("this test runs Whitted and path"),
        };
        let frame = camera.frame(1.0);
        let mut max_rel = 0.0f32;
        let mut checked = 0;
        for y in 0..h {
            for x in 0..w {
                // Expected value: the pixel's average by 16 x 16 quadrature.
                let mut sum = 0.0;
                let mut all_hit = true;
                for sy in 0..16 {
                    for sx in 0..16 {
                        let d = frame.ray_dir(
                            x as f32 + (sx as f32 + 0.5) / 16.0,
                            y as f32 + (sy as f32 + 0.5) / 16.0,
                            w,
                            h,
                        );
                        if d.y >= -1e-3 {
                            all_hit = false;
                            continue;
                        }
                        let p = frame.eye + d * (-frame.eye.y / d.y);
                        let to_l = light_pos - p;
                        let cos = to_l.normalize().y;
                        sum += f * intensity * cos / to_l.length_squared();
                    }
                }
                if !all_hit {
                    continue;
                }
                let expected = sum / 256.0;
                let got = report.film.radiance(x, y);
                let rel = ((got.x - expected) / expected).abs();
                max_rel = max_rel.max(rel);
                assert!(
                    (got.x - got.y).abs() < 1e-6 && (got.y - got.z).abs() < 1e-6,
                    "grey in, grey out"
                );
                checked += 1;
            }
        }
        assert!(checked > 500, "only {checked} pixels see the plane");
        assert!(
            max_rel < 0.015,
            "{}: max relative error {max_rel}",
            integrator.name()
        );
    }
}

fn small_opts(arch: Arch) -> RenderOptions {
    RenderOptions {
        width: 48,
        height: 40,
        spp: 2,
        seed: 11,
        arch,
        ..Default::default()
    }
}

fn assert_same_image(
    a: &vkwave::render::RenderReport,
    b: &vkwave::render::RenderReport,
    what: &str,
) {
    assert_eq!(a.primary_rays, b.primary_rays, "{what}: primary rays");
    assert_eq!(
        a.shadow_rays, b.shadow_rays,
        "{what}: the same ray tree (shadow)"
    );
    assert_eq!(
        a.reflect_rays, b.reflect_rays,
        "{what}: the same ray tree (reflect)"
    );
    assert_eq!(
        a.refract_rays, b.refract_rays,
        "{what}: the same ray tree (refract)"
    );
    let mut worst = 0.0f32;
    for (pa, pb) in a.film.pixels.iter().zip(&b.film.pixels) {
        for c in 0..3 {
            worst = worst.max((pa[c] - pb[c]).abs() / (1.0 + pa[c].abs()));
        }
    }
    // Float rounding only: the wavefront sums a pixel's contributions with
    // atomics in whatever order they arrive.
    assert!(worst <= 1e-4, "{what}: images differ by {worst}");
}

#[test]
fn architectures_make_the_same_image_on_every_builtin_scene() {
    for integrator in [Integrator::Whitted, Integrator::Path] {
        for name in builtin::NAMES {
            let scene = builtin::by_name(name).unwrap();
            let mut opts = RenderOptions {
                integrator,
                ..small_opts(Arch::Megakernel)
            };
            if *name == "heavy" {
                opts.width = 24;
                opts.height = 24;
            }
            let (a, b) = with_gpu(|gpu| {
                let gs = gpu.upload(&scene).unwrap();
                common::render_both_archs(gpu, &gs, &opts)
            });
            let what = format!("{name} ({})", integrator.name());
            assert_same_image(&a, &b, &what);
            if *name == "spheres" || *name == "materials" {
                assert!(
                    a.reflect_rays > 0 && a.refract_rays > 0,
                    "{what} has mirrors and glass"
                );
            }
        }
    }
}

#[test]
fn every_acceleration_structure_makes_the_bvh_image() {
    // The same seed through each structure: the same primitives hit at the
    // same t, so the same image in both architectures (float rounding only).
    // Every scene path traced; Whitted (each pipeline is compiled per
    // structure, minutes on lavapipe) on the mirrors-and-glass scene and
    // the scene with every kind of primitive. Each
    // scene is uploaded once per structure. The wavefront renders every
    // scene through every structure. The megakernel, whose traversal is
    // the same function at its own call sites, renders the scene with every
    // kind of primitive (triangles, spheres, shapes, planes) with Whitted
    // only (its closest-hit and any-hit sites are the path tracer's too),
    // through the BVH and the kd-tree, the structure with the most
    // per-ray state (three stack arrays beside the megakernel's ray
    // stack): each megakernel variant here is 6-9 s to compile cold, and
    // the grid's and the octree's added 15 s to the suite for code the
    // wavefront's kernels already run.
    for name in builtin::NAMES {
        let scene = builtin::by_name(name).unwrap();
        if *name == "forest" {
            // Single-level structures take an instanced scene's copies:
            // the forest's would be 4 x 10^8 triangles, refused by name.
            with_gpu(|gpu| {
                for accel in &AccelKind::ALL[1..] {
                    let e = match gpu.upload_with(&scene, *accel) {
                        Err(e) => e.to_string(),
                        Ok(_) => panic!("the flattened forest cannot fit"),
                    };
                    assert!(
                        e.contains(accel.name()) && e.contains("two-level BVH"),
                        "{e}"
                    );
                }
            });
            continue;
        }
        let size = if *name == "heavy" { (16, 16) } else { (32, 24) };
        with_gpu(|gpu| {
            let uploaded = AccelKind::ALL.map(|accel| gpu.upload_with(&scene, accel).unwrap());
            let f = uploaded[0].features();
            let every_kind = f.spheres && f.shapes && f.planes;
            let integrators: &[Integrator] = if *name == "spheres" || every_kind {
                &[Integrator::Path, Integrator::Whitted]
            } else {
                &[Integrator::Path]
            };
            let archs: &[Arch] = if every_kind {
                &[Arch::Megakernel, Arch::Wavefront]
            } else {
                &[Arch::Wavefront]
            };
            for &integrator in integrators {
                for &arch in archs {
                    if arch == Arch::Megakernel && integrator == Integrator::Path {
                        continue;
                    }
                    let opts = RenderOptions {
                        integrator,
                        width: size.0,
                        height: size.1,
                        ..small_opts(arch)
                    };
                    let images: Vec<_> = AccelKind::ALL
                        .iter()
                        .zip(&uploaded)
                        .filter(|(accel, _)| {
                            arch == Arch::Wavefront
                                || matches!(accel, AccelKind::Bvh | AccelKind::Kdtree)
                        })
                        .map(|(accel, gs)| (*accel, gpu.render(gs, &opts, &mut |_| {}).unwrap()))
                        .collect();
                    assert_eq!(images[0].0, AccelKind::Bvh);
                    for (accel, img) in &images[1..] {
                        let what = format!(
                            "{name} ({}, {}): {} against bvh",
                            integrator.name(),
                            arch.name(),
                            accel.name()
                        );
                        assert_same_image(&images[0].1, img, &what);
                    }
                }
            }
        });
    }
}

#[test]
fn naive_appends_make_the_same_image() {
    let scene = builtin::spheres();
    let (a, b) = with_gpu(|gpu| {
        let gs = gpu.upload(&scene).unwrap();
        let a = gpu
            .render(&gs, &small_opts(Arch::Wavefront), &mut |_| {})
            .unwrap();
        let b = gpu
            .render(
                &gs,
                &RenderOptions {
                    naive_appends: true,
                    ..small_opts(Arch::Wavefront)
                },
                &mut |_| {},
            )
            .unwrap();
        (a, b)
    });
    assert_same_image(&a, &b, "naive appends");
}

#[test]
fn batches_split_rows_without_changing_the_image() {
    let scene = builtin::spheres();
    for arch in [Arch::Megakernel, Arch::Wavefront] {
        let (one, many) = with_gpu(|gpu| {
            let gs = gpu.upload(&scene).unwrap();
            let one = gpu.render(&gs, &small_opts(arch), &mut |_| {}).unwrap();
            let mut o = small_opts(arch);
            o.max_batch_rows = Some(7); // 40 rows: 5 full batches and one of 5
            let many = gpu.render(&gs, &o, &mut |_| {}).unwrap();
            (one, many)
        });
        assert_eq!(one.batches, 1);
        assert_eq!(many.batches, 6);
        assert_eq!(one.primary_rays, 48 * 40 * 2);
        assert_same_image(&one, &many, "batched");
    }
}

#[test]
fn wavefront_batches_fit_the_memory_budget() {
    let scene = builtin::spheres();
    let (mk, wf) = with_gpu(|gpu| {
        let gs = gpu.upload(&scene).unwrap();
        let opts = RenderOptions {
            width: 48,
            height: 40,
            spp: 2,
            seed: 5,
            ..Default::default()
        };
        let mk = gpu.render(&gs, &opts, &mut |_| {}).unwrap();
        let plan = vkwave::render::wavefront_plan(&gpu.device.info, 48, 40, 3, 1 << 30).unwrap();
        assert_eq!(
            plan.rows, 40,
            "a 1 GiB budget holds the whole image in one batch"
        );
        let small =
            vkwave::render::wavefront_plan(&gpu.device.info, 48, 40, 3, 48 * 40 * 400).unwrap();
        assert!(
            small.rows < 40
                && small.capacity as u64 == vkwave::render::QUEUE_FACTOR * 48 * small.rows as u64
        );
        let wf = gpu
            .render(
                &gs,
                &RenderOptions {
                    arch: Arch::Wavefront,
                    wave_bytes: 48 * 40 * 400,
                    ..opts
                },
                &mut |_| {},
            )
            .unwrap();
        (mk, wf)
    });
    assert!(wf.batches > 1, "the budget forces several batches");
    assert_same_image(&mk, &wf, "budgeted batches");
}

/// Where it defers them (every device but lavapipe; here forced), the
/// megakernel traces a hit's shadow rays from its main loop, from
/// SHADOW_SLOTS slots sized for the most one hit makes (a power of two up
/// to 64), and inline where they are made past that. Both ways, and
/// lavapipe's default (inline), the Whitted image and ray counts are the
/// wavefront's: 3 point lights (4 slots) and 70 (inline).
#[test]
fn the_megakernel_traces_every_shadow_ray_with_few_and_many_lights() {
    use vkwave::render::{megakernel_shadow_slots, MAX_SHADOW_SLOTS};
    assert_eq!(MAX_SHADOW_SLOTS, 64);
    for (per_hit, slots) in [
        (0, 1),
        (1, 1),
        (3, 4),
        (4, 4),
        (5, 8),
        (64, 64),
        (65, 0),
        (200, 0),
    ] {
        assert_eq!(megakernel_shadow_slots(per_hit), slots, "{per_hit} a hit");
    }
    for (lights, deferred, slots) in [(3u32, true, 4u32), (70, true, 0), (3, false, 0)] {
        let mut scene = builtin::materials();
        scene.lights.clear();
        for i in 0..lights {
            let a = i as f32 * 2.399;
            scene.lights.push(Light {
                kind: LightKind::Point,
                position: Vec3::new(3.0 * a.cos(), 4.0 + (i % 5) as f32 * 0.3, 3.0 * a.sin()),
                direction: Vec3::ZERO,
                intensity: Vec3::splat(24.0 / lights as f32),
                range: None,
            });
        }
        let opts = RenderOptions {
            width: 32,
            height: 24,
            ..small_opts(Arch::Megakernel)
        };
        let (a, b) = with_gpu(|gpu| {
            let mut gs = gpu.upload(&scene).unwrap();
            assert!(
                !gs.deferred_shadows(),
                "lavapipe traces them inline by default"
            );
            gs.set_deferred_shadows(deferred);
            assert_eq!(opts.features(&gs).shadow_slots, slots, "{lights} lights");
            common::render_both_archs(gpu, &gs, &opts)
        });
        let what = format!("{lights} point lights, {slots} slots");
        assert_same_image(&a, &b, &what);
        assert!(
            a.shadow_rays >= lights as u64 * 32 * 24,
            "{what}: a shadow ray per light at every hit ({})",
            a.shadow_rays
        );
        let mean: f32 =
            a.film.pixels.iter().map(|p| p[1]).sum::<f32>() / a.film.pixels.len() as f32;
        assert!(mean > 0.01, "{what}: lit ({mean})");
    }
}

#[test]
fn overflowing_queues_split_the_batch_and_lose_nothing() {
    // The shadow queue holds one item per pixel of the full batch, but the
    // spheres scene makes up to three shadow rays per hit: the GPU reports the
    // overflow and the batch is rendered again in halves until it fits.
    let scene = builtin::spheres();
    let (mk, wf) = with_gpu(|gpu| {
        let gs = gpu.upload(&scene).unwrap();
        let opts = RenderOptions {
            width: 48,
            height: 40,
            spp: 2,
            seed: 5,
            ..Default::default()
        };
        let mk = gpu.render(&gs, &opts, &mut |_| {}).unwrap();
        let wf = gpu
            .render(
                &gs,
                &RenderOptions {
                    arch: Arch::Wavefront,
                    shadow_queue_items: Some(48 * 40),
                    ..opts
                },
                &mut |_| {},
            )
            .unwrap();
        (mk, wf)
    });
    assert!(wf.splits > 0, "expected at least one split");
    assert!(wf.batches > 1);
    assert_same_image(&mk, &wf, "split after overflow");
    for o in &wf.occupancy {
        assert!(o.reflect_out <= o.rays_in && o.refract_out <= o.rays_in);
    }
}

fn quad_facing(centre: Vec3, half: f32, normal: Vec3, material: u32) -> Vec<Triangle> {
    let u = if normal.x.abs() < 0.9 {
        Vec3::X
    } else {
        Vec3::Y
    };
    let a = normal.cross(u).normalize() * half;
    let b = normal.cross(a).normalize() * half;
    let mut t = Vec::new();
    builtin::push_quad(
        &mut t,
        [
            centre - a - b,
            centre + a - b,
            centre + a + b,
            centre - a + b,
        ],
        material,
        centre + normal,
    );
    t
}

/// A gold mirror facing an emitter: each pixel sees the emitter's radiance
/// times the Fresnel term (Schlick, F0 = base colour) at its angle.
#[test]
fn mirror_returns_emitter_radiance_times_fresnel() {
    let f0 = Vec3::new(0.9, 0.6, 0.3);
    let le = Vec3::new(2.0, 3.0, 4.0);
    let mut triangles = quad_facing(Vec3::new(0.0, 0.0, -5.0), 50.0, Vec3::Z, 0);
    // The emitter behind the camera, facing the mirror.
    triangles.extend(quad_facing(Vec3::new(0.0, 0.0, 5.0), 200.0, -Vec3::Z, 1));
    let camera = Camera {
        eye: Vec3::ZERO,
        target: -Vec3::Z,
        up: Vec3::Y,
        yfov: 50f32.to_radians(),
        aspect: Some(1.0),
        ortho: None,
    };
    let scene = Scene {
        name: "mirror".into(),
        camera: Some(camera.clone()),
        triangles,
        materials: vec![
            Material {
                metallic: 1.0,
                roughness: 0.0,
                ..Material::diffuse("mirror", f0)
            },
            Material::emissive("emitter", Vec3::ZERO, le),
        ],
        ..Default::default()
    };
    let (w, h) = (24u32, 24u32);
    let report = common::render(
        &scene,
        &RenderOptions {
            width: w,
            height: h,
            spp: 1,
            arch: Arch::Wavefront,
            max_depth: 2,
            ..Default::default()
        },
    );
    let frame = camera.frame(1.0);
    let mut worst = 0.0f32;
    for y in 0..h {
        for x in 0..w {
            // spp 1: the single stratum spans the pixel; compare against the
            // pixel's mean Fresnel over its footprint (4x4 estimate).
            let mut expected = Vec3::ZERO;
            for k in 0..16 {
                let d = frame.ray_dir(
                    x as f32 + ((k % 4) as f32 + 0.5) / 4.0,
                    y as f32 + ((k / 4) as f32 + 0.5) / 4.0,
                    w,
                    h,
                );
                let cos = -d.z;
                let m = (1.0 - cos).clamp(0.0, 1.0);
                expected += (f0 + (Vec3::ONE - f0) * m.powi(5)) * le / 16.0;
            }
            let got = report.film.radiance(x, y);
            worst = worst.max(((got - expected) / expected).abs().max_element());
        }
    }
    assert!(worst < 0.01, "worst relative error {worst}");
    assert_eq!(report.reflect_rays, (w * h) as u64);
}

/// A clear glass slab in a uniform environment: reflected and transmitted
/// weights sum to one at every angle, so every pixel sees the environment.
#[test]
fn glass_slab_conserves_energy() {
    let bg = Vec3::new(0.5, 1.0, 2.0);
    let mut triangles = quad_facing(Vec3::new(0.0, 0.0, -3.0), 100.0, Vec3::Z, 0);
    triangles.extend(quad_facing(Vec3::new(0.0, 0.0, -3.5), 100.0, -Vec3::Z, 0));
    let camera = Camera {
        eye: Vec3::ZERO,
        target: Vec3::new(0.3, 0.0, -1.0),
        up: Vec3::Y,
        yfov: 80f32.to_radians(),
        aspect: Some(1.0),
        ortho: None,
    };
    let scene = Scene {
        name: "slab".into(),
        camera: Some(camera),
        triangles,
        materials: vec![Material {
            transmission: 1.0,
            ior: 1.5,
            roughness: 0.0,
            ..Material::diffuse("glass", Vec3::ONE)
        }],
        background: bg,
        ..Default::default()
    };
    for arch in [Arch::Megakernel, Arch::Wavefront] {
        let report = common::render(
            &scene,
            &RenderOptions {
                width: 16,
                height: 16,
                spp: 1,
                arch,
                max_depth: 12,
                ..Default::default()
            },
        );
        for p in &report.film.pixels {
            let got = Vec3::new(p[0], p[1], p[2]);
            // What is lost is the light still bouncing inside after 12 segments.
            assert!(
                ((got - bg) / bg).abs().max_element() < 2e-3,
                "{arch:?}: {got:?} vs {bg:?}"
            );
        }
        assert!(report.refract_rays > 0 && report.reflect_rays > 0);
    }
}

/// Inside glass, rays meeting the surface beyond the critical angle are totally
/// reflected: no refracted ray at all; nearly head-on, every ray refracts.
#[test]
fn total_internal_reflection_at_grazing_angles() {
    let mut triangles = quad_facing(Vec3::new(0.0, 1.0, 0.0), 1000.0, Vec3::Y, 0);
    triangles.extend(quad_facing(Vec3::new(0.0, -1.0, 0.0), 1000.0, -Vec3::Y, 0));
    let glass = Material {
        transmission: 1.0,
        ior: 1.5,
        roughness: 0.0,
        ..Material::diffuse("glass", Vec3::ONE)
    };
    let run = |target: Vec3, fov: f32| {
        let scene = Scene {
            name: "tir".into(),
            camera: Some(Camera {
                eye: Vec3::ZERO,
                target,
                up: Vec3::Z,
                yfov: fov.to_radians(),
                aspect: Some(1.0),
                ortho: None,
            }),
            triangles: triangles.clone(),
            materials: vec![glass.clone()],
            background: Vec3::ONE,
            ..Default::default()
        };
        common::render(
            &scene,
            &RenderOptions {
                width: 16,
                height: 16,
                spp: 1,
                arch: Arch::Wavefront,
                max_depth: 2,
                ..Default::default()
            },
        )
    };
    // The critical angle of n = 1.5 is 41.8 degrees from the normal. Looking
    // along the slab and a little up (+x, +0.3 y) with a 20-degree field of
    // view, every ray meets the top face at more than 60 degrees from its normal.
    let grazing = run(Vec3::new(1.0, 0.3, 0.0), 20.0);
    assert_eq!(
        grazing.occupancy[0].refract_out, 0,
        "TIR: no refraction at grazing angles"
    );
    assert_eq!(grazing.occupancy[0].reflect_out, 256);
    let head_on = run(Vec3::new(0.0, 1.0, 0.001), 20.0);
    assert_eq!(head_on.occupancy[0].refract_out, 256);
    assert_eq!(head_on.occupancy[0].reflect_out, 256);
}

#[test]
fn cornell_box_is_lit_as_expected() {
    let scene = builtin::cornell();
    let report = common::render(
        &scene,
        &RenderOptions {
            width: 64,
            height: 64,
            spp: 8,
            seed: 1,
            ..Default::default()
        },
    );
    let f = &report.film;
    let region = |x0: u32, x1: u32, y0: u32, y1: u32| {
        let mut s = Vec3::ZERO;
        for y in y0..y1 {
            for x in x0..x1 {
                s += f.radiance(x, y);
            }
        }
        s / ((x1 - x0) * (y1 - y0)) as f32
    };
    let light = region(29, 35, 8, 9); // the light seen directly, top centre
    assert!(light.x > 10.0 && light.y > 8.0, "light {light:?}");
    let left = region(3, 8, 25, 40);
    assert!(
        left.x > 2.0 * left.y && left.x > 0.02,
        "left wall should be red: {left:?}"
    );
    let right = region(56, 61, 25, 40);
    assert!(
        right.y > 1.5 * right.x && right.y > 0.02,
        "right wall should be green: {right:?}"
    );
    let ceiling = region(5, 59, 1, 3);
    assert!(
        ceiling.max_element() < 0.05,
        "direct light only: the ceiling is unlit, got {ceiling:?}"
    );
    let floor = region(10, 20, 60, 63);
    assert!(floor.max_element() > 0.02, "floor lit {floor:?}");
    assert_eq!(report.nan_samples, 0);
    assert!(report.shadow_rays > 0);
}

#[test]
fn validation_sink_catches_a_deliberate_misuse() {
    let scene = builtin::cornell();
    let messages = with_gpu(|gpu| {
        let gs = gpu.upload(&scene).unwrap();
        gpu.misuse_unsynchronized_writes(&gs).unwrap();
        gpu.device.instance.sink().take()
    });
    assert!(
        messages.iter().any(|m| m.id_name.contains("SYNC-HAZARD")),
        "expected a synchronization hazard, got: {messages:?}"
    );
}

#[test]
fn over_limit_scenes_are_refused_with_the_numbers() {
    let mut info = with_gpu(|gpu| gpu.device.info.clone());
    info.max_storage_buffer_range = 1 << 20;
    let tri = Triangle::flat([Vec3::ZERO, Vec3::X, Vec3::Y], 0);
    let scene = Scene {
        name: "big".into(),
        materials: vec![Material::diffuse("m", Vec3::ONE)],
        triangles: vec![tri; 30000],
        ..Default::default()
    };
    let e = vkwave::render::check_limits(&scene, &info)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("30000 triangles") && e.contains("1048576"),
        "{e}"
    );
    let small = Scene {
        triangles: vec![tri; 1000],
        ..scene
    };
    vkwave::render::check_limits(&small, &info).unwrap();
}

#[test]
fn bad_render_options_are_errors() {
    let scene = builtin::cornell();
    with_gpu(|gpu| {
        let gs = gpu.upload(&scene).unwrap();
        let mut o = small_opts(Arch::Megakernel);
        o.spp = 0;
        assert!(gpu.render(&gs, &o, &mut |_| {}).is_err());
        o.spp = 1;
        o.width = 0;
        assert!(gpu.render(&gs, &o, &mut |_| {}).is_err());
    });
}

#[test]
fn nan_in_a_scene_is_refused_before_upload() {
    let mut scene = builtin::cornell();
    scene.triangles[3].p[1].y = f32::NAN;
    let e = with_gpu(|gpu| {
        gpu.upload(&scene)
            .err()
            .expect("NaN must be refused")
            .to_string()
    });
    assert!(e.contains("triangle 3"), "{e}");
}
