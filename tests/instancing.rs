//! The two-level BVH (src/accel/two_level.rs) on the CPU: hits through the
//! instances against brute force over the same records and against the
//! same scene flattened (every instance's triangles copied into world
//! space), under rotation, non-uniform scale and mirroring; the scene
//! model's rules for instances; the built-in forest's size.

mod common;

use glam::{Mat4, Vec3};
use vkwave::accel::{brute_force, trace, trace_cost, GpuGeometry, BVH_STACK_SIZE};
use vkwave::gpu_types::*;
use vkwave::scene::{forest, Instance, Scene};

/// The flattened scene's triangle index of an instanced hit: the world
/// triangles come first, then each instance's copy of its mesh, in order.
fn flat_index(scene: &Scene, g: &GpuGeometry, prim: u32, inst: u32) -> u32 {
    let index = prim & PRIM_INDEX_MASK;
    if prim >> PRIM_KIND_SHIFT != PRIM_TRIANGLE || inst == NO_INST {
        return prim;
    }
    let k = g.instance_record(inst).info[3] as usize;
    let meshes = &scene.instancing.meshes;
    let before: usize = scene.instancing.instances[..k]
        .iter()
        .map(|i| meshes[i.mesh as usize].len())
        .sum();
    let mesh = &meshes[scene.instancing.instances[k].mesh as usize];
    prim_ref(
        PRIM_TRIANGLE,
        (scene.world_triangle_count() + before + (index as usize - mesh.start)) as u32,
    )
}

fn rays(seed: u64, n: usize) -> Vec<(Vec3, Vec3)> {
    let mut r = common::rng(seed);
    (0..n)
        .map(|k| {
            // Half from outside the scene, half from inside it.
            let o = common::random_vec3(&mut r, if k % 2 == 0 { 12.0 } else { 6.0 });
            let d = (common::random_vec3(&mut r, 5.0) - o).normalize();
            (o, d)
        })
        .collect()
}

#[test]
fn instanced_hits_match_brute_force_and_the_flattened_scene() {
    let scene = common::instanced_scene(1);
    scene.validate().unwrap();
    let g = GpuGeometry::build(&scene);
    assert!(g.tlas_nodes > 0, "an instanced scene gets a two-level BVH");
    assert_eq!(g.instances.len(), scene.instancing.instances.len() + 1);
    assert!(g.stats.stack_need <= BVH_STACK_SIZE);
    let flat_scene = scene.flattened().unwrap();
    assert_eq!(
        flat_scene.triangles.len() as u64,
        scene.placed_triangle_count()
    );
    let flat = GpuGeometry::build(&flat_scene);
    assert_eq!(flat.tlas_nodes, 0);
    let (mut hits, mut same_prim, mut inside) = (0, 0, 0);
    let all = rays(2, 20000);
    for &(o, d) in &all {
        let (h, overflow) = trace(&g, o, d, 0.0, 1e30, false);
        assert!(!overflow);
        let b = brute_force(&g, o, d, 0.0, 1e30);
        assert_eq!(h.is_hit(), b.is_hit(), "traversal and brute force: {o} {d}");
        let (f, _) = trace(&flat, o, d, 0.0, 1e30, false);
        assert_eq!(h.is_hit(), f.is_hit(), "instanced and flattened: {o} {d}");
        if !h.is_hit() {
            continue;
        }
        hits += 1;
        inside += (h.inst != NO_INST) as usize;
        // The same primitive tests in the same space: the same t.
        assert_eq!(h.t, b.t, "traversal and brute force t");
        // Object space against world space: rounding only (relative to
        // the scene's scale, some units, for hits near the origin).
        let rel = (h.t - f.t).abs() / f.t.max(1.0);
        assert!(rel < 1e-4, "t {} instanced, {} flattened", h.t, f.t);
        same_prim += (flat_index(&scene, &g, h.prim, h.inst) == f.prim) as usize;
        // Any-hit finds something wherever closest-hit does.
        assert!(trace(&g, o, d, 0.0, 1e30, true).0.is_hit());
    }
    assert!(hits > all.len() / 4, "{hits} hits: too few to mean much");
    assert!(inside > hits / 3, "{inside} of {hits} hits in instances");
    assert!(
        same_prim as f64 >= 0.999 * hits as f64,
        "the flattened copy of the hit triangle: {same_prim} of {hits}"
    );
}

#[test]
fn any_hit_through_instances_matches_closest_hit_occlusion() {
    let scene = common::instanced_scene(3);
    let g = GpuGeometry::build(&scene);
    for (o, d) in rays(4, 5000) {
        for tmax in [0.5f32, 3.0, 1e30] {
            let (c, _) = trace(&g, o, d, 0.0, tmax, false);
            let (a, overflow) = trace(&g, o, d, 0.0, tmax, true);
            assert!(!overflow);
            assert_eq!(c.is_hit(), a.is_hit(), "occlusion of {o} {d} up to {tmax}");
            if a.is_hit() {
                assert!(a.t < tmax);
            }
        }
    }
}

#[test]
fn instance_transforms_place_hits_where_the_copies_are() {
    // A ray straight down onto one instance of a unit triangle under a
    // rotation, a non-uniform scale and a mirror: the hit is at the
    // transformed point, t in world units.
    let mut scene = common::instanced_scene(5);
    let tri_mesh = 2;
    let m = Mat4::from_translation(Vec3::new(0.5, 2.0, -0.25))
        * Mat4::from_rotation_y(0.7)
        * Mat4::from_scale(Vec3::new(-3.0, 1.0, 0.5));
    scene.instancing.instances = vec![Instance {
        mesh: tri_mesh,
        object_to_world: m,
    }];
    scene.spheres.clear();
    let g = GpuGeometry::build(&scene);
    let target = m.transform_point3(Vec3::new(0.0, 0.0, -0.2));
    let o = target + Vec3::Y * 5.0;
    let (h, _) = trace(&g, o, -Vec3::Y, 0.0, 1e30, false);
    assert!(h.is_hit() && h.inst != NO_INST);
    assert!((h.t - 5.0).abs() < 1e-4, "t {}", h.t);
    // Just outside the placed triangle's edge: a miss (the floor below).
    let outside = m.transform_point3(Vec3::new(0.0, 0.0, -1.05));
    let (h, _) = trace(&g, outside + Vec3::Y * 5.0, -Vec3::Y, 0.0, 1e30, false);
    assert_eq!(h.inst, NO_INST, "outside the copy");
    // The work a ray does: top-level and mesh nodes both counted.
    let (_, _, cost) = trace_cost(&g, o, -Vec3::Y, 0.0, 1e30, false);
    assert!(cost.nodes >= 2 && cost.prims >= 1);
}

#[test]
fn the_scene_model_refuses_broken_instances() {
    let base = common::instanced_scene(7);
    let check = |f: &dyn Fn(&mut Scene), want: &str| {
        let mut s = base.clone();
        f(&mut s);
        let e = s.validate().expect_err(want).to_string();
        assert!(e.contains(want), "{e:?} should say {want:?}");
    };
    check(
        &|s| s.instancing.instances[3].mesh = 9,
        "instance 3 names mesh 9",
    );
    check(
        &|s| s.instancing.instances[4].object_to_world.x_axis.x = f32::NAN,
        "instance 4 has a non-finite transform",
    );
    check(
        &|s| s.instancing.instances[5].object_to_world = Mat4::from_scale(Vec3::new(1.0, 0.0, 1.0)),
        "instance 5 has a singular",
    );
    check(
        &|s| s.materials[1].emission = Vec3::ONE,
        "uses the emissive material 'orange'",
    );
    check(
        &|s| s.instancing.meshes[1].start += 1,
        "instanced mesh 1 covers",
    );
    // The bounds take in every placed copy.
    let mut far = base.clone();
    far.instancing.instances[0].object_to_world = Mat4::from_translation(Vec3::splat(100.0));
    assert!(far.bounds().max.x > 99.0);
}

#[test]
fn the_forest_is_big_enough_and_flattening_it_is_refused() {
    let f = forest::forest();
    f.validate().unwrap();
    assert!(f.instancing.instances.len() >= 10_000);
    for (i, m) in f.instancing.meshes.iter().enumerate() {
        assert!(
            (10_000..=100_000).contains(&m.len()),
            "mesh {i} has {} triangles",
            m.len()
        );
    }
    assert!(f.placed_triangle_count() > 100_000_000);
    let e = f.flattened().expect_err("too many copies").to_string();
    assert!(e.contains("two-level BVH"), "{e}");
    // A small patch flattens, with the placed count.
    let small = forest::forest_with(2);
    let flat = small.flattened().unwrap();
    assert_eq!(flat.triangles.len() as u64, small.placed_triangle_count());
    assert!(!flat.is_instanced());
    let g = GpuGeometry::build(&small);
    let mut r = common::rng(9);
    let fg = GpuGeometry::build(&flat);
    let cam = small.camera_or_default();
    for _ in 0..2000 {
        let d = (cam.target - cam.eye + common::random_vec3(&mut r, 8.0)).normalize();
        let (a, _) = trace(&g, cam.eye, d, 0.0, 1e30, false);
        let (b, _) = trace(&fg, cam.eye, d, 0.0, 1e30, false);
        assert_eq!(a.is_hit(), b.is_hit());
        if a.is_hit() {
            assert!((a.t - b.t).abs() <= 1e-4 * b.t, "t {} against {}", a.t, b.t);
        }
    }
}
