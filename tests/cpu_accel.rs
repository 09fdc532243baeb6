//! Tier 1: every acceleration structure (BVH, uniform grid, octree, kd-tree)
//! on the CPU, over the very bytes the GPU reads: closest and any hit against
//! brute force on random soups and on the degenerate cases each structure is
//! known to get wrong, plus each one's build invariants.

mod common;

use glam::{IVec3, Mat4, Quat, Vec3};
use rand::Rng;
use vkwave::accel::grid::GridView;
use vkwave::accel::kdtree::{self, KdNode};
use vkwave::accel::octree::{self, OctreeNode};
use vkwave::accel::{brute_force, trace_cost, AccelKind, GpuGeometry};
use vkwave::gpu_types::*;
use vkwave::scene::{builtin, Aabb, Material, Scene, Shape, ShapeKind, Triangle};

/// A soup of `tris` triangles (half-sizes from `size`) and `spheres`
/// spheres in [-10, 10]^3.
fn soup(seed: u64, tris: usize, spheres: usize, size: (f32, f32)) -> Scene {
    common::soup(seed, tris, spheres, 10.0, size.0..size.1, 0.1..1.0)
}

/// Closest hits of `rays` through `accel` against brute force: the same
/// primitive at the same t (or, on an exact tie in t, another primitive at
/// it), any-hit agreeing on occlusion, no stack overflow. Returns the hits.
fn check_rays(scene: &Scene, accel: AccelKind, rays: &[(Vec3, Vec3)], tmax: f32) -> usize {
    let g = GpuGeometry::build_with(scene, accel);
    let mut hits = 0;
    for &(o, d) in rays {
        let (h, overflow, _) = trace_cost(&g, o, d, 0.0, tmax, false);
        let b = brute_force(&g, o, d, 0.0, tmax);
        assert!(!overflow, "{accel:?}: stack overflow, ray {o:?} {d:?}");
        assert!(
            h.prim == b.prim || (b.is_hit() && h.t == b.t),
            "{accel:?} on '{}': ray {o:?} {d:?} hit {:?} at {}, brute force {:?} at {}",
            scene.name,
            h.prim,
            h.t,
            b.prim,
            b.t
        );
        if b.is_hit() {
            hits += 1;
            assert_eq!(h.t, b.t, "{accel:?}: ray {o:?} {d:?}");
        }
        let (any, _, _) = trace_cost(&g, o, d, 0.0, tmax, true);
        assert_eq!(
            any.is_hit(),
            b.is_hit(),
            "{accel:?} any-hit: ray {o:?} {d:?}"
        );
    }
    hits
}

fn random_rays(seed: u64, n: usize, half: f32) -> Vec<(Vec3, Vec3)> {
    common::random_rays(seed, n, half, None)
}

/// Rays along the six axis directions from random origins.
fn axis_rays(seed: u64, n: usize, half: f32) -> Vec<(Vec3, Vec3)> {
    let mut r = common::rng(seed);
    let dirs = [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z];
    (0..n)
        .map(|i| (common::random_vec3(&mut r, half), dirs[i % 6]))
        .collect()
}

const OTHERS: [AccelKind; 3] = [AccelKind::Grid, AccelKind::Octree, AccelKind::Kdtree];

#[test]
fn every_structure_matches_brute_force_on_random_soups() {
    for (seed, tris, spheres) in [(1, 1, 0), (2, 40, 3), (3, 3000, 40), (4, 0, 60)] {
        let scene = soup(seed, tris, spheres, (0.05, 1.5));
        // Origins inside the scene and outside it.
        let mut rays = random_rays(seed + 100, 1500, 9.0);
        rays.extend(random_rays(seed + 200, 1500, 16.0));
        for accel in AccelKind::ALL {
            let hits = check_rays(&scene, accel, &rays, 1e30);
            assert!(
                tris + spheres < 100 || hits > 300,
                "{accel:?}: only {hits} hits"
            );
        }
    }
}

#[test]
fn every_structure_matches_brute_force_on_degenerate_scenes() {
    let m = vec![Material::diffuse("m", Vec3::ONE)];
    // Everything in the plane z = 0 (a flat box for every structure).
    let mut r = common::rng(11);
    let flat = Scene {
        name: "flat".into(),
        materials: m.clone(),
        triangles: (0..800)
            .map(|_| {
                let c = common::random_vec3(&mut r, 10.0) * Vec3::new(1.0, 1.0, 0.0);
                let p = [0, 1, 2]
                    .map(|_| c + common::random_vec3(&mut r, 0.5) * Vec3::new(1.0, 1.0, 0.0));
                Triangle::flat(p, 0)
            })
            .collect(),
        ..Default::default()
    };
    let mut rays = random_rays(12, 2000, 12.0);
    // Straight down onto the plane, and lying in it.
    rays.extend(
        random_rays(13, 500, 10.0)
            .into_iter()
            .map(|(o, _)| (o * Vec3::new(1.0, 1.0, 0.0) + Vec3::Z * 3.0, -Vec3::Z)),
    );
    rays.extend(random_rays(14, 300, 10.0).into_iter().map(|(o, d)| {
        (
            o * Vec3::new(1.0, 1.0, 0.0),
            (d * Vec3::new(1.0, 1.0, 0.0)).normalize_or(Vec3::X),
        )
    }));
    // One huge triangle through a cloud of tiny ones.
    let mut huge = soup(15, 2000, 0, (0.01, 0.05));
    huge.name = "huge among tiny".into();
    huge.triangles.push(Triangle::flat(
        [
            Vec3::new(-40.0, -40.0, 0.3),
            Vec3::new(40.0, -40.0, -0.2),
            Vec3::new(0.0, 60.0, 0.1),
        ],
        0,
    ));
    // Identical triangles stacked on each other.
    let same = Scene {
        name: "identical".into(),
        materials: m.clone(),
        triangles: vec![Triangle::flat([Vec3::ZERO, Vec3::X, Vec3::Y], 0); 300],
        ..Default::default()
    };
    for scene in [&flat, &huge, &same] {
        let mut all = rays.clone();
        all.extend(axis_rays(16, 1200, 11.0));
        all.extend(random_rays(17, 300, 0.6));
        for accel in AccelKind::ALL {
            check_rays(scene, accel, &all, 1e30);
        }
    }
}

#[test]
fn rays_in_split_planes_and_cell_faces_match_brute_force() {
    // Origins exactly on the structures' own planes (kd split planes, octree
    // mid planes, grid cell faces), directions in and across them.
    let scene = soup(21, 1500, 10, (0.05, 1.0));
    let mut r = common::rng(22);
    for accel in OTHERS {
        let g = GpuGeometry::build_with(&scene, accel);
        let mut planes: Vec<(usize, f32)> = Vec::new();
        match accel {
            AccelKind::Kdtree => {
                for i in 0..g.accel_stats.nodes {
                    if let KdNode::Inner { axis, split, .. } = KdNode::read(&g.accel_words, i) {
                        planes.push((axis, split));
                    }
                }
            }
            AccelKind::Octree => {
                for i in 0..g.accel_stats.nodes.min(200) {
                    let n = OctreeNode::read(&g.accel_words, i);
                    if !n.is_leaf() {
                        for a in 0..3 {
                            planes.push((a, n.center()[a]));
                        }
                    }
                }
            }
            _ => {
                let v = GridView::new(&g.accel_words);
                for a in 0..3 {
                    for k in 0..=v.res[a] {
                        planes.push((a, v.min[a] + k as f32 * v.cell[a]));
                    }
                }
            }
        }
        assert!(!planes.is_empty(), "{accel:?}: no planes");
        let mut rays = Vec::new();
        for i in 0..1500 {
            let (a, s) = planes[r.random_range(0..planes.len())];
            let mut o = common::random_vec3(&mut r, 11.0);
            o[a] = s;
            let mut d = common::random_vec3(&mut r, 1.0);
            if i % 2 == 0 {
                d[a] = 0.0; // in the plane
            }
            if i % 7 == 0 {
                d = Vec3::ZERO;
                d[(a + 1) % 3] = 1.0; // in the plane, along an axis
            }
            rays.push((o, d.normalize_or(Vec3::X)));
        }
        check_rays(&scene, accel, &rays, 1e30);
    }
}

#[test]
fn every_structure_traces_analytic_shapes_and_the_built_in_scenes() {
    let mut shapes = Scene {
        name: "shapes".into(),
        materials: vec![Material::diffuse("m", Vec3::ONE)],
        ..Default::default()
    };
    let mut r = common::rng(31);
    let kinds = [
        ShapeKind::Box,
        ShapeKind::Ellipsoid,
        ShapeKind::Cylinder,
        ShapeKind::Cone,
        ShapeKind::Disk { inner: 0.3 },
    ];
    for i in 0..60 {
        let m = Mat4::from_scale_rotation_translation(
            Vec3::new(
                r.random_range(0.2..1.5),
                r.random_range(0.2..1.5),
                r.random_range(0.2..1.5),
            ),
            Quat::from_euler(glam::EulerRot::XYZ, r.random(), r.random(), r.random()),
            common::random_vec3(&mut r, 8.0),
        );
        shapes.shapes.push(Shape {
            name: format!("s{i}"),
            kind: kinds[i % kinds.len()].clone(),
            object_to_world: m,
            material: 0,
        });
    }
    let rays = random_rays(32, 2000, 10.0);
    for accel in AccelKind::ALL {
        assert!(check_rays(&shapes, accel, &rays, 1e30) > 200);
    }
    for scene in [
        builtin::cornell(),
        builtin::spheres(),
        builtin::primitives(),
    ] {
        let b = scene.bounds();
        let half = (b.max - b.min).max_element() * 0.6;
        let c = b.center();
        let rays: Vec<(Vec3, Vec3)> = random_rays(33, 1500, half)
            .into_iter()
            .map(|(o, d)| (o + c, d))
            .collect();
        for accel in AccelKind::ALL {
            check_rays(&scene, accel, &rays, 1e30);
        }
    }
}

/// Every primitive's bounds, as the structures are built over them.
fn prim_bounds(g: &GpuGeometry, scene: &Scene) -> Vec<Aabb> {
    let mut out = Vec::new();
    for t in &g.triangles {
        let mut b = Aabb::EMPTY;
        for p in t.corners() {
            b.grow(p);
        }
        out.push(b);
    }
    for s in &g.spheres {
        out.push(Aabb {
            min: Vec3::from(s.center) - s.radius,
            max: Vec3::from(s.center) + s.radius,
        });
    }
    for s in &scene.shapes {
        out.push(s.world_bounds());
    }
    out
}

fn shrink(b: &Aabb, e: f32) -> Aabb {
    Aabb {
        min: b.min + e,
        max: b.max - e,
    }
}

#[test]
fn grid_and_octree_cells_hold_exactly_the_primitives_their_boxes_overlap() {
    let scene = soup(41, 2500, 30, (0.05, 2.0));
    // Grid: every cell lists the primitives whose bounds overlap its box
    // (up to a rounding margin at the faces), each once.
    let g = GpuGeometry::build_with(&scene, AccelKind::Grid);
    let bounds = prim_bounds(&g, &scene);
    let v = GridView::new(&g.accel_words);
    let eps = (v.cell.max_element()) * 1e-4;
    let mut seen = vec![0usize; bounds.len()];
    for z in 0..v.res.z {
        for y in 0..v.res.y {
            for x in 0..v.res.x {
                let c = IVec3::new(x, y, z);
                let cb = v.cell_box(c);
                let refs = v.refs(&g.accel_words, v.cell_index(c));
                let mut sorted = refs.to_vec();
                sorted.sort_unstable();
                sorted.dedup();
                assert_eq!(sorted.len(), refs.len(), "cell {c} lists a primitive twice");
                for (p, b) in bounds.iter().enumerate() {
                    let listed = sorted.binary_search(&(p as u32)).is_ok();
                    if octree::overlaps(b, &shrink(&cb, -eps)) {
                        // might be listed; must be if clearly inside
                        if octree::overlaps(b, &shrink(&cb, eps)) {
                            assert!(
                                listed,
                                "cell {c}: primitive {p} overlaps it but is not listed"
                            );
                        }
                    } else {
                        assert!(
                            !listed,
                            "cell {c}: primitive {p} is listed but does not overlap"
                        );
                    }
                    seen[p] += listed as usize;
                }
            }
        }
    }
    assert!(seen.iter().all(|&n| n > 0), "a primitive in no cell");
    assert_eq!(seen.iter().sum::<usize>(), g.accel_stats.refs);
    // Octree: every leaf holds exactly the primitives overlapping its box;
    // every node is reachable; a child's box is inside its parent's.
    let g = GpuGeometry::build_with(&scene, AccelKind::Octree);
    let words = &g.accel_words;
    let mut reached = vec![false; g.accel_stats.nodes];
    let mut in_leaves = vec![0usize; bounds.len()];
    let mut stack = vec![(0usize, Aabb::EMPTY, 0usize)];
    let mut leaf_area = 0.0f64;
    while let Some((i, parent, depth)) = stack.pop() {
        reached[i] = true;
        let n = OctreeNode::read(words, i);
        let b = n.bounds();
        let e = (b.max - b.min).max_element() * 1e-5;
        if i > 0 {
            assert!(
                shrink(&parent, -e).contains(&b),
                "node {i} outside its parent"
            );
        }
        assert!(depth <= octree::OCTREE_MAX_DEPTH);
        if n.is_leaf() {
            leaf_area += 1.0;
            let refs = n.refs(words);
            for (p, pb) in bounds.iter().enumerate() {
                let listed = refs.contains(&(p as u32));
                if octree::overlaps(pb, &shrink(&b, e)) {
                    assert!(
                        listed,
                        "leaf {i}: primitive {p} overlaps it but is not listed"
                    );
                } else if !octree::overlaps(pb, &shrink(&b, -e)) {
                    assert!(!listed, "leaf {i}: primitive {p} listed but outside");
                }
                in_leaves[p] += listed as usize;
            }
            assert!(
                refs.len() <= octree::OCTREE_MAX_LEAF || depth == octree::OCTREE_MAX_DEPTH || {
                    // a leaf over the limit only where splitting would copy
                    // more than it separates
                    let counts = (0..8).map(|k| {
                        let cb = octree::child_box(&b, k);
                        refs.iter()
                            .filter(|&&p| octree::overlaps(&bounds[p as usize], &cb))
                            .count()
                    });
                    !octree::worth_splitting(refs.len(), counts)
                },
                "leaf {i} holds {} primitives at depth {depth}",
                refs.len()
            );
        } else {
            for k in 0..8 {
                if let Some(c) = n.child(k) {
                    stack.push((c, octree::child_box(&b, k), depth + 1));
                } else {
                    // A missing child has nothing in it.
                    let cb = shrink(&octree::child_box(&b, k), e);
                    assert!(
                        !bounds.iter().any(|pb| octree::overlaps(pb, &cb)),
                        "node {i}: child {k} dropped but not empty"
                    );
                }
            }
        }
    }
    assert!(leaf_area > 0.0);
    assert!(reached.iter().all(|&r| r), "unreachable octree nodes");
    assert!(in_leaves.iter().all(|&n| n > 0), "a primitive in no leaf");
}

#[test]
fn kdtree_split_planes_lie_inside_their_nodes_and_leaves_cover_their_primitives() {
    let scene = soup(51, 3000, 20, (0.05, 1.5));
    let g = GpuGeometry::build_with(&scene, AccelKind::Kdtree);
    let bounds = prim_bounds(&g, &scene);
    let words = &g.accel_words;
    let mut reached = vec![false; g.accel_stats.nodes];
    let mut in_leaves = vec![0usize; bounds.len()];
    let mut stack = vec![(0usize, kdtree::tree_box(words), 0usize)];
    let mut max_depth = 0;
    while let Some((i, b, depth)) = stack.pop() {
        reached[i] = true;
        max_depth = max_depth.max(depth);
        match KdNode::read(words, i) {
            KdNode::Inner {
                axis,
                split,
                left,
                right,
            } => {
                assert!(
                    split > b.min[axis] && split < b.max[axis],
                    "node {i}: split {split} on axis {axis} outside ({}, {})",
                    b.min[axis],
                    b.max[axis]
                );
                assert!(left > i && right > left, "node {i}: children order");
                let (mut lb, mut rb) = (b, b);
                lb.max[axis] = split;
                rb.min[axis] = split;
                stack.push((left, lb, depth + 1));
                stack.push((right, rb, depth + 1));
            }
            KdNode::Leaf { first, count } => {
                let refs = &words[first..first + count];
                // Every primitive that reaches into the leaf is in it: a
                // sphere whose bounds do, a triangle with a point inside
                // (its corners and a barycentric lattice of 231 points).
                let inner = shrink(&b, (b.max - b.min).max_element() * 1e-5);
                for (p, pb) in bounds.iter().enumerate() {
                    let listed = refs.contains(&(p as u32));
                    let reaches = match g.triangles.get(p) {
                        Some(t) => {
                            let v0 = Vec3::from(t.v0);
                            let (e1, e2) =
                                (Vec3::from_slice(&t.e1[..3]), Vec3::from_slice(&t.e2[..3]));
                            (0..=20).any(|a| {
                                (0..=20 - a).any(|c| {
                                    let q = v0 + e1 * (a as f32 / 20.0) + e2 * (c as f32 / 20.0);
                                    inner.min.cmplt(q).all() && q.cmplt(inner.max).all()
                                })
                            })
                        }
                        None => octree::overlaps(pb, &inner),
                    };
                    if reaches {
                        assert!(
                            listed,
                            "leaf {i}: primitive {p} reaches into it but is not listed"
                        );
                    }
                    in_leaves[p] += listed as usize;
                }
            }
        }
    }
    assert!(max_depth <= kdtree::KD_MAX_DEPTH);
    assert_eq!(max_depth, g.accel_stats.max_depth);
    assert!(reached.iter().all(|&r| r), "unreachable kd-tree nodes");
    assert!(in_leaves.iter().all(|&n| n > 0), "a primitive in no leaf");
    // The SAH actually splits (a real tree, not one leaf).
    assert!(g.accel_stats.leaves > 100, "{:?}", g.accel_stats);
}

#[test]
fn every_structure_reports_its_build() {
    let scene = soup(61, 5000, 0, (0.05, 0.5));
    for accel in AccelKind::ALL {
        let g = GpuGeometry::build_with(&scene, accel);
        let s = &g.accel_stats;
        assert_eq!(s.kind, accel);
        assert_eq!(s.prims, 5000);
        assert!(s.nodes > 1 && s.refs >= 5000 && s.bytes > 0, "{s:?}");
        assert!(s.build_ms >= 0.0);
        assert_eq!(
            g.node_bytes().len() % 16,
            0,
            "{accel:?}: not whole uvec4 rows"
        );
        if accel != AccelKind::Bvh {
            // Leaf slots in primitive order.
            for (i, p) in g.leaf_prims.iter().enumerate() {
                assert_eq!(p.prim, prim_ref(PRIM_TRIANGLE, i as u32));
            }
        }
    }
}

#[test]
fn every_structure_of_nothing_misses() {
    let empty = Scene::default();
    for accel in AccelKind::ALL {
        let g = GpuGeometry::build_with(&empty, accel);
        assert_eq!(g.node_bytes().len() % 16, 0);
        for d in [Vec3::X, -Vec3::Y, Vec3::new(0.3, 0.4, -0.5)] {
            let (h, overflow, _) = trace_cost(&g, Vec3::splat(0.5), d, 0.0, 1e30, false);
            assert!(!h.is_hit() && !overflow, "{accel:?}");
        }
    }
}

/// A unit square at height `y`, facing +y when `up` (else -y).
fn square_y(y: f32, half: f32, material: u32, up: bool) -> Vec<Triangle> {
    let c = |x: f32, z: f32| Vec3::new(x * half, y, z * half);
    let (a, b, cc, d) = (c(-1.0, -1.0), c(1.0, -1.0), c(1.0, 1.0), c(-1.0, 1.0));
    if up {
        vec![
            Triangle::flat([a, cc, b], material),
            Triangle::flat([a, d, cc], material),
        ]
    } else {
        vec![
            Triangle::flat([a, b, cc], material),
            Triangle::flat([a, cc, d], material),
        ]
    }
}

/// emitter_reach: the share of the emitted power whose first hit does not
/// emit. A glowing panel alone, or facing only another emitter, lights
/// nothing; a one-sided panel facing away from a floor lights nothing, and
/// facing it, a big floor catches nearly all of it and a small one the
/// share its solid angle gives; the Cornell box's lamp lights its room.
#[test]
fn emitter_reach_is_the_share_of_emitted_power_that_meets_a_non_emitter() {
    use vkwave::accel::reach::emitter_reach;
    let glow = Material {
        emission: Vec3::ONE,
        double_sided: false,
        ..Material::lambert("glow", Vec3::splat(0.5))
    };
    let wall = Material::lambert("wall", Vec3::splat(0.5));
    let scene_of = |tris: Vec<Triangle>, glow: &Material| Scene {
        triangles: tris,
        materials: vec![glow.clone(), wall.clone()],
        ..Default::default()
    };
    let scene = |tris: Vec<Triangle>| scene_of(tris, &glow);
    let reach = |s: &Scene| emitter_reach(s, &GpuGeometry::build(s), 4096).unwrap();
    assert_eq!(reach(&scene(square_y(1.0, 0.5, 0, false))).reached, 0);
    // A no-emitter scene has no answer.
    assert!(emitter_reach(
        &scene(square_y(0.0, 1.0, 1, true)),
        &GpuGeometry::build(&scene(vec![])),
        16
    )
    .is_none());
    // Facing another emitter only.
    let mut tris = square_y(1.0, 0.5, 0, false);
    tris.extend(square_y(0.0, 50.0, 0, true));
    assert_eq!(reach(&scene(tris)).reached, 0);
    // Facing away from a floor, then facing it.
    for (down, want) in [(false, 0.0), (true, 0.99)] {
        let mut tris = square_y(1.0, 0.5, 0, !down);
        tris.extend(square_y(0.0, 100.0, 1, true));
        let f = reach(&scene(tris)).fraction();
        assert!(
            (f - want).abs() < 0.01,
            "panel facing the floor: {down}, fraction {f}"
        );
    }
    // A small floor 1 below a small panel: between the form factor of two
    // unit squares a unit apart (about 0.2) with a margin for the panel's
    // finite sampling.
    let mut tris = square_y(1.0, 0.5, 0, false);
    tris.extend(square_y(0.0, 0.5, 1, true));
    let f = reach(&scene(tris)).fraction();
    assert!((0.17..0.23).contains(&f), "unit squares a unit apart: {f}");
    // Two-sided: half of it goes up into nothing.
    let two_sided = Material {
        double_sided: true,
        ..glow.clone()
    };
    let mut tris = square_y(1.0, 0.5, 0, false);
    tris.extend(square_y(0.0, 100.0, 1, true));
    let f = reach(&scene_of(tris, &two_sided)).fraction();
    assert!((f - 0.5).abs() < 0.02, "two-sided panel over a floor: {f}");
    let cornell = builtin::cornell();
    let f = reach(&cornell).fraction();
    // (Its front is open: about a fifth leaves the box.)
    assert!(f > 0.7, "the Cornell box's lamp: {f}");
}
