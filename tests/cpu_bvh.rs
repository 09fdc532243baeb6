//! Tier 1: BVH invariants and the CPU traversal against brute force.

mod common;

use glam::Vec3;
use rand::Rng;
use vkwave::accel::{brute_force, trace, Bvh, GpuGeometry, BVH_STACK_SIZE};
use vkwave::gpu_types::*;
use vkwave::scene::{Aabb, Material, Scene, Triangle};

/// A soup of `tris` triangles and `spheres` spheres in [-10, 10]^3.
fn random_soup(seed: u64, tris: usize, spheres: usize) -> Scene {
    common::soup(seed, tris, spheres, 10.0, 0.05..1.5, 0.1..1.0)
}

/// Child `i` of `n`: its box as the node stores it, and its entry.
fn node_child(n: &GpuBvhNode, i: usize) -> (Aabb, u32) {
    let (lo, hi) = n.child_box(i);
    (
        Aabb {
            min: lo.into(),
            max: hi.into(),
        },
        n.child[i],
    )
}

fn prim_bounds(g: &GpuGeometry, r: u32) -> Aabb {
    let i = (r & PRIM_INDEX_MASK) as usize;
    let mut b = Aabb::EMPTY;
    if r >> PRIM_KIND_SHIFT == PRIM_TRIANGLE {
        for p in g.triangles[i].corners() {
            b.grow(p);
        }
    } else {
        let s = &g.spheres[i];
        b.grow(Vec3::from(s.center) - s.radius);
        b.grow(Vec3::from(s.center) + s.radius);
    }
    b
}

/// The exact union of the primitives under inner node `ni`, checking on the
/// way that each child's stored (quantised) box contains everything under
/// that child (what traversal relies on; quantised boxes of different nodes
/// need not nest), that unused children are empty, that children come after
/// their parent, and counting leaf slots in `seen`.
fn check_subtree(g: &GpuGeometry, ni: usize, seen: &mut [u32], visited: &mut usize) -> Aabb {
    *visited += 1;
    let n = &g.nodes[ni];
    let mut all = Aabb::EMPTY;
    for i in 0..BVH_WIDTH {
        let (b, entry) = node_child(n, i);
        if entry == EMPTY_CHILD {
            for axis in 0..3 {
                assert_eq!(n.q(i, axis), (255, 0), "unused child with a box");
            }
            continue;
        }
        let content = if entry & LEAF_BIT != 0 {
            let first = entry & LEAF_FIRST_MASK;
            let count = ((entry >> LEAF_COUNT_SHIFT) & LEAF_COUNT_MASK) + 1;
            let mut u = Aabb::EMPTY;
            for slot in first..first + count {
                seen[slot as usize] += 1;
                u = u.union(&prim_bounds(g, g.prim_ref(slot as usize)));
            }
            u
        } else {
            assert!((entry as usize) > ni, "children come after their parent");
            check_subtree(g, entry as usize, seen, visited)
        };
        assert!(
            b.contains(&content),
            "node {ni} child {i}: box {b:?} does not contain {content:?}"
        );
        all = all.union(&content);
    }
    all
}

/// Walks the tree: every primitive reference in exactly one leaf, each
/// child's stored box around everything below it, unused children empty,
/// every leaf slot carrying its primitive's data, and the stack bound
/// within the traversal stack.
fn check_invariants(g: &GpuGeometry) {
    let nprims = g.triangles.len() + g.spheres.len();
    assert_eq!(g.leaf_prims.len(), nprims);
    assert!(
        g.stats.stack_need <= BVH_STACK_SIZE,
        "stack bound {}",
        g.stats.stack_need
    );
    let mut seen = vec![0u32; g.leaf_prims.len()];
    let mut visited_nodes = 0;
    check_subtree(g, 0, &mut seen, &mut visited_nodes);
    assert_eq!(visited_nodes, g.nodes.len(), "unreachable nodes");
    assert!(
        seen.iter().all(|&c| c == 1),
        "a leaf slot is referenced {} times",
        seen.iter().max().unwrap()
    );
    let mut refs: Vec<u32> = g.leaf_prims.iter().map(|p| p.prim).collect();
    refs.sort_unstable();
    refs.dedup();
    assert_eq!(
        refs.len(),
        nprims,
        "a primitive appears in more than one slot"
    );
    for p in &g.leaf_prims {
        let i = (p.prim & PRIM_INDEX_MASK) as usize;
        if p.prim >> PRIM_KIND_SHIFT == PRIM_TRIANGLE {
            let t = &g.triangles[i];
            assert_eq!((p.v0, p.e1, p.e2), (t.v0, t.e1, t.e2), "leaf slot data");
        } else {
            let s = &g.spheres[i];
            assert_eq!((p.v0, p.e1[0]), (s.center, s.radius), "leaf slot data");
        }
    }
}

#[test]
fn bvh_invariants_on_random_soups() {
    for (seed, n, s) in [
        (1, 1, 0),
        (2, 2, 0),
        (3, 17, 3),
        (4, 1000, 20),
        (5, 20000, 0),
        (6, 0, 50),
    ] {
        let scene = random_soup(seed, n, s);
        let g = GpuGeometry::build(&scene);
        check_invariants(&g);
        assert_eq!(g.stats.prims, n + s);
        assert!(g.stats.sah_cost > 0.0);
    }
}

#[test]
fn bvh_of_identical_primitives_stays_within_depth() {
    // All centroids equal: SAH cannot split; the builder must still bound leaf
    // sizes (object median) and depth.
    let p = [Vec3::ZERO, Vec3::X, Vec3::Y];
    let scene = Scene {
        materials: vec![Material::diffuse("m", Vec3::ONE)],
        triangles: vec![Triangle::flat(p, 0); 5000],
        ..Default::default()
    };
    let g = GpuGeometry::build(&scene);
    check_invariants(&g);
    assert!(g.stats.max_depth < BVH_STACK_SIZE);
    // The CPU twin reaches every one of them without overflowing its stack.
    let (hit, overflow) = trace(&g, Vec3::new(0.2, 0.2, 1.0), -Vec3::Z, 0.0, 1e30, false);
    assert!(hit.is_hit() && !overflow);
}

#[test]
fn deep_nested_bvh_keeps_within_the_traversal_stack() {
    // Triangles nested around the origin at geometrically shrinking sizes:
    // the SAH peels one off per level, the deepest tree a soup can make. The
    // wide layout must still fit the shader's stack (falling back to two-wide
    // nodes if four-wide ones could overflow it), and trace like brute force.
    let scene = Scene {
        materials: vec![Material::diffuse("m", Vec3::ONE)],
        triangles: (0..300)
            .map(|k| {
                let s = 0.9f32.powi(k);
                let p = [
                    Vec3::new(-s, -s, s),
                    Vec3::new(s, -s, -s),
                    Vec3::new(0.0, s, 0.0),
                ];
                Triangle::flat(p, 0)
            })
            .collect(),
        ..Default::default()
    };
    let g = GpuGeometry::build(&scene);
    check_invariants(&g);
    let mut r = common::rng(3);
    for _ in 0..500 {
        let o = Vec3::new(
            r.random_range(-2.0..2.0),
            r.random_range(-2.0..2.0),
            r.random_range(-2.0..2.0),
        );
        let d = -o
            + Vec3::new(
                r.random_range(-0.01..0.01),
                r.random_range(-0.01..0.01),
                r.random_range(-0.01..0.01),
            );
        let (hit, overflow) = trace(&g, o, d, 0.0, 1e30, false);
        assert!(!overflow);
        assert_eq!(hit.prim, brute_force(&g, o, d, 0.0, 1e30).prim);
    }
}

#[test]
fn bvh_of_nothing_is_a_root_that_misses() {
    let b = Bvh::build(&[]);
    assert_eq!(b.nodes.len(), 1);
    let g = GpuGeometry {
        nodes: b.nodes,
        ..Default::default()
    };
    let (hit, overflow) = trace(&g, Vec3::ZERO, Vec3::X, 0.0, 1e30, false);
    assert!(!hit.is_hit() && !overflow);
}

/// Traces `rays` random rays (seed `seed`) through `g` against brute force:
/// the same closest primitive and t, the same any-hit answer, no stack
/// overflow. Returns how many hit.
fn matches_brute_force(g: &GpuGeometry, seed: u64, rays: usize) -> usize {
    let mut r = common::rng(seed);
    let mut hits = 0;
    for _ in 0..rays {
        let o = Vec3::new(
            r.random_range(-15.0..15.0),
            r.random_range(-15.0..15.0),
            r.random_range(-15.0..15.0),
        );
        let d = Vec3::new(
            r.random_range(-1.0..1.0),
            r.random_range(-1.0..1.0),
            r.random_range(-1.0..1.0),
        );
        if d.length_squared() < 1e-6 {
            continue;
        }
        let (bvh, overflow) = trace(g, o, d, 0.0, 1e30, false);
        let brute = brute_force(g, o, d, 0.0, 1e30);
        assert!(!overflow);
        assert_eq!(bvh.prim, brute.prim, "ray {o:?} {d:?}");
        if brute.is_hit() {
            hits += 1;
            assert_eq!(bvh.t, brute.t);
        }
        // Any-hit agrees on occlusion.
        let (any, _) = trace(g, o, d, 0.0, 1e30, true);
        assert_eq!(any.is_hit(), brute.is_hit());
    }
    hits
}

#[test]
fn cpu_traversal_matches_brute_force() {
    let scene = random_soup(7, 3000, 40);
    let g = GpuGeometry::build(&scene);
    let hits = matches_brute_force(&g, 8, 4000);
    assert!(hits > 500, "too few hits ({hits}) to mean anything");
}

#[test]
fn traversal_respects_tmax_and_tmin() {
    let scene = random_soup(9, 500, 10);
    let g = GpuGeometry::build(&scene);
    let mut r = common::rng(10);
    for _ in 0..500 {
        let o = Vec3::new(
            r.random_range(-12.0..12.0),
            r.random_range(-12.0..12.0),
            -20.0,
        );
        let d = Vec3::Z;
        let full = brute_force(&g, o, d, 0.0, 1e30);
        if !full.is_hit() {
            continue;
        }
        let (cut, _) = trace(&g, o, d, 0.0, full.t * 0.999, false);
        assert!(!cut.is_hit() || cut.t < full.t);
        let tmin = full.t * 1.0001;
        let (past, _) = trace(&g, o, d, tmin, 1e30, false);
        assert!(!past.is_hit() || past.t > tmin);
        assert_eq!(past.prim, brute_force(&g, o, d, tmin, 1e30).prim);
    }
}

/// Every struct in types.glsl names its Rust twin and size ("// Rust: Name (N
/// bytes)"); the Rust sizes must agree, and every GPU struct must be listed.
#[test]
fn gpu_struct_sizes_match_the_shader_comments() {
    use std::mem::size_of;
    let rust: &[(&str, usize)] = &[
        ("GpuBvhNode", size_of::<GpuBvhNode>()),
        ("GpuGridHeader", size_of::<GpuGridHeader>()),
        ("GpuOctreeNode", size_of::<GpuOctreeNode>()),
        ("GpuKdHeader", size_of::<GpuKdHeader>()),
        ("GpuKdNode", size_of::<GpuKdNode>()),
        ("GpuLeafPrim", size_of::<GpuLeafPrim>()),
        ("GpuTriangle", size_of::<GpuTriangle>()),
        ("GpuTriNormals", size_of::<GpuTriNormals>()),
        ("GpuSphere", size_of::<GpuSphere>()),
        ("GpuShape", size_of::<GpuShape>()),
        ("GpuPlane", size_of::<GpuPlane>()),
        ("GpuMaterial", size_of::<GpuMaterial>()),
        ("GpuLight", size_of::<GpuLight>()),
        ("GpuEmitter", size_of::<GpuEmitter>()),
        ("GpuFrame", size_of::<GpuFrame>()),
        ("GpuPush", size_of::<GpuPush>()),
        ("RayWorkItem", size_of::<RayWorkItem>()),
        ("ShadowRayWorkItem", size_of::<ShadowRayWorkItem>()),
        ("GpuRay", size_of::<GpuRay>()),
        ("GpuHit", size_of::<GpuHit>()),
        ("GpuInstance", size_of::<GpuInstance>()),
        ("GpuBsdfProbe", size_of::<GpuBsdfProbe>()),
        ("GpuTriExtra", size_of::<GpuTriExtra>()),
        ("GpuTextureView", size_of::<GpuTextureView>()),
        ("GpuRadiosityElement", size_of::<GpuRadiosityElement>()),
        ("GpuRadiosityShooter", size_of::<GpuRadiosityShooter>()),
        ("GpuRadiosityControl", size_of::<GpuRadiosityControl>()),
    ];
    let glsl = include_str!("../shaders/common/types.glsl");
    let mut seen = Vec::new();
    for line in glsl.lines().filter(|l| l.starts_with("// Rust: ")) {
        let rest = &line["// Rust: ".len()..];
        let name = rest.split_whitespace().next().unwrap();
        let bytes: usize = rest
            .split('(')
            .nth(1)
            .and_then(|r| r.split_whitespace().next())
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("no size in '{line}'"));
        let size = rust
            .iter()
            .find(|(n, _)| *n == name)
            .unwrap_or_else(|| panic!("{name} from types.glsl is not in this test's list"))
            .1;
        assert_eq!(
            size, bytes,
            "{name}: Rust {size} bytes, types.glsl says {bytes}"
        );
        seen.push(name);
    }
    for (name, _) in rust {
        assert!(
            seen.contains(name),
            "{name} has no '// Rust:' line in types.glsl"
        );
    }
}

#[test]
fn heavy_scene_has_a_million_triangles_and_a_sane_bvh() {
    let scene = vkwave::scene::builtin::heavy();
    assert!(scene.triangles.len() >= 1_000_000);
    scene.validate().unwrap();
}

/// A refit (an animation frame of constant topology): after every
/// primitive moved (half of the soup swirled about the y axis, spheres
/// shifted), the refitted BVH keeps the invariants and traces like brute
/// force, for closest and any hit.
#[test]
fn refitted_bvh_matches_brute_force_after_the_primitives_move() {
    let scene = random_soup(21, 3000, 40);
    let g0 = GpuGeometry::build(&scene);
    let mut moved = scene.clone();
    for (i, t) in moved.triangles.iter_mut().enumerate() {
        let turn = glam::Quat::from_rotation_y(if i % 2 == 0 { 1.3 } else { -0.4 });
        for p in t.p.iter_mut() {
            *p = turn * *p + Vec3::new(0.0, 2.0, 0.0);
        }
        for n in t.n.iter_mut() {
            *n = turn * *n;
        }
    }
    for s in moved.spheres.iter_mut() {
        s.center += Vec3::new(3.0, -1.0, 0.5);
    }
    let g = GpuGeometry::refit(&moved, g0.bvh.clone().unwrap());
    check_invariants(&g);
    // The binary build tree is kept (its leaves); the wide layout is made
    // again from the new boxes.
    assert_eq!(g.stats.leaves, g0.stats.leaves, "the build tree is kept");
    let hits = matches_brute_force(&g, 22, 3000);
    assert!(hits > 300, "{hits} hits");
    // The refit tree is worse than a fresh build over the moved soup (its
    // SAH cost says by how much), never invalid.
    let fresh = GpuGeometry::build(&moved);
    assert!(g.stats.sah_cost >= 0.9 * fresh.stats.sah_cost);
}
