//! Binned-SAH BVH builder over primitive bounds, flattened to [`GpuBvhNode`]s
//! (two child boxes per 64-byte node: a ray tests both children with one node
//! fetch, and leaves never cost a fetch of their own).

use crate::gpu_types::GpuBvhNode;
use crate::scene::Aabb;
use glam::Vec3;
use std::time::Instant;

/// Traversal stack size in `shaders/common/types.glsl` (a test checks they
/// match). Nearest-first traversal pushes at most one node per level, so a tree
/// no deeper than this can never overflow the stack.
pub const BVH_STACK_SIZE: usize = 64;
/// Centroid bins per axis.
const BINS: usize = 16;
/// Leaves hold at most this many primitives unless they cannot be split.
pub const MAX_LEAF: usize = 8;
/// SAH constants: cost of one node visit and of one primitive test.
const C_TRAVERSAL: f32 = 1.0;
const C_INTERSECT: f32 = 1.0;

#[derive(Clone, Debug, Default, PartialEq)]
pub struct BvhStats {
    pub prims: usize,
    /// GPU nodes (each holds two children).
    pub nodes: usize,
    pub leaves: usize,
    /// Deepest level of a leaf (the root's children are at depth 1).
    pub max_depth: usize,
    /// SAH cost of the tree (node visits + primitive tests per random ray, scaled by C_*).
    pub sah_cost: f32,
    pub build_ms: f64,
}

pub struct Bvh {
    pub nodes: Vec<GpuBvhNode>,
    /// Leaf order: `order[slot]` is the input primitive index.
    pub order: Vec<u32>,
    pub stats: BvhStats,
}

enum Kind {
    Leaf { first: u32, count: u32 },
    Inner { left: usize, right: usize },
}

struct BuildNode {
    bounds: Aabb,
    kind: Kind,
}

#[derive(Clone, Copy)]
struct Bin {
    bounds: Aabb,
    count: u32,
}

impl Bvh {
    /// Builds over `bounds` (one box per primitive). Empty boxes are allowed
    /// and end up in leaves that no ray can reach.
    pub fn build(bounds: &[Aabb]) -> Bvh {
        let start = Instant::now();
        let centroids: Vec<Vec3> = bounds.iter().map(|b| b.center()).collect();
        let mut order: Vec<u32> = (0..bounds.len() as u32).collect();
        let (build, max_depth) = if bounds.is_empty() {
            (Vec::new(), 0)
        } else {
            let input = Input {
                bounds,
                centroids: &centroids,
            };
            build_parallel(&input, &mut order, 0, 0)
        };
        let (nodes, leaves, sah_cost) = flatten(&build);
        Bvh {
            stats: BvhStats {
                prims: bounds.len(),
                nodes: nodes.len(),
                leaves,
                max_depth,
                sah_cost,
                build_ms: start.elapsed().as_secs_f64() * 1e3,
            },
            nodes,
            order,
        }
    }
}

/// Subtrees over at least this many primitives are built on two threads.
const PARALLEL_MIN: usize = 16 * 1024;

struct Input<'a> {
    bounds: &'a [Aabb],
    centroids: &'a [Vec3],
}

/// The bounds of `range` and where to split it (an offset into `range`, which
/// is partitioned), or None for a leaf.
fn split_node(input: &Input<'_>, range: &mut [u32], depth: usize) -> (Aabb, Option<usize>) {
    let mut nb = Aabb::EMPTY;
    let mut cb = Aabb::EMPTY;
    for &p in range.iter() {
        nb = nb.union(&input.bounds[p as usize]);
        cb.grow(input.centroids[p as usize]);
    }
    let count = range.len();
    let deep_enough = depth + 1 >= BVH_STACK_SIZE;
    let split = if deep_enough || count <= 1 {
        None
    } else {
        choose_split(range, input.bounds, input.centroids, &nb, &cb)
    };
    let mid = match split {
        Some(m) => Some(m),
        // No useful SAH split but too many for a leaf: object median.
        None if count > MAX_LEAF && !deep_enough => Some(count / 2),
        None => None,
    };
    (nb, mid)
}

/// Builds the subtree over `order` (whose first slot is `first` overall):
/// its nodes with the root first and child indices local to the returned
/// vector, and its deepest level. Large subtrees split across threads.
fn build_parallel(
    input: &Input<'_>,
    order: &mut [u32],
    first: usize,
    depth: usize,
) -> (Vec<BuildNode>, usize) {
    if order.len() < PARALLEL_MIN {
        return build_serial(input, order, first, depth);
    }
    let (nb, mid) = split_node(input, order, depth);
    let Some(mid) = mid else {
        return build_serial(input, order, first, depth);
    };
    let (lo, hi) = order.split_at_mut(mid);
    let ((ln, ld), (rn, rd)) = rayon::join(
        || build_parallel(input, lo, first, depth + 1),
        || build_parallel(input, hi, first + mid, depth + 1),
    );
    let mut nodes = Vec::with_capacity(1 + ln.len() + rn.len());
    nodes.push(BuildNode {
        bounds: nb,
        kind: Kind::Inner {
            left: 1,
            right: 1 + ln.len(),
        },
    });
    // Children follow the root: the left subtree at 1, the right after it.
    for sub in [ln, rn] {
        let base = nodes.len();
        nodes.extend(sub.into_iter().map(|mut n| {
            if let Kind::Inner { left, right } = &mut n.kind {
                *left += base;
                *right += base;
            }
            n
        }));
    }
    (nodes, ld.max(rd))
}

/// The same on one thread, with an explicit work list instead of recursion.
fn build_serial(
    input: &Input<'_>,
    order: &mut [u32],
    first: usize,
    depth0: usize,
) -> (Vec<BuildNode>, usize) {
    let mut build = vec![BuildNode {
        bounds: Aabb::EMPTY,
        kind: Kind::Leaf { first: 0, count: 0 },
    }];
    let mut max_depth = depth0;
    // (node index, start, end within `order`, depth); nodes are filled in place.
    let mut work = vec![(0usize, 0usize, order.len(), depth0)];
    while let Some((ni, lo, hi, depth)) = work.pop() {
        max_depth = max_depth.max(depth);
        let (nb, mid) = split_node(input, &mut order[lo..hi], depth);
        build[ni].bounds = nb;
        match mid {
            Some(m) => {
                let left = build.len();
                let right = left + 1;
                for _ in 0..2 {
                    build.push(BuildNode {
                        bounds: Aabb::EMPTY,
                        kind: Kind::Leaf { first: 0, count: 0 },
                    });
                }
                build[ni].kind = Kind::Inner { left, right };
                work.push((right, lo + m, hi, depth + 1));
                work.push((left, lo, lo + m, depth + 1));
            }
            None => {
                build[ni].kind = Kind::Leaf {
                    first: (first + lo) as u32,
                    count: (hi - lo) as u32,
                };
            }
        }
    }
    (build, max_depth)
}

/// Binned SAH over the three axes. Partitions `range` and returns the split
/// position when splitting beats a leaf (or the range is too big for one).
fn choose_split(
    range: &mut [u32],
    bounds: &[Aabb],
    centroids: &[Vec3],
    node_bounds: &Aabb,
    cb: &Aabb,
) -> Option<usize> {
    let count = range.len();
    let extent = cb.max - cb.min;
    let parent_area = node_bounds.surface_area().max(f32::MIN_POSITIVE);
    let mut best: Option<(f32, usize, usize)> = None; // (cost, axis, split bin)
    for axis in 0..3 {
        if extent[axis].is_nan() || extent[axis] <= 0.0 {
            continue;
        }
        let scale = BINS as f32 / extent[axis];
        let bin_of = |c: Vec3| (((c[axis] - cb.min[axis]) * scale) as usize).min(BINS - 1);
        let mut bins = [Bin {
            bounds: Aabb::EMPTY,
            count: 0,
        }; BINS];
        for &p in range.iter() {
            let b = &mut bins[bin_of(centroids[p as usize])];
            b.count += 1;
            b.bounds = b.bounds.union(&bounds[p as usize]);
        }
        // Sweep from the right to get the right-side areas and counts.
        let mut right_area = [0.0f32; BINS];
        let mut right_count = [0u32; BINS];
        let mut acc = Aabb::EMPTY;
        let mut n = 0;
        for i in (1..BINS).rev() {
            acc = acc.union(&bins[i].bounds);
            n += bins[i].count;
            right_area[i] = acc.surface_area();
            right_count[i] = n;
        }
        let mut acc = Aabb::EMPTY;
        let mut n = 0;
        for i in 0..BINS - 1 {
            acc = acc.union(&bins[i].bounds);
            n += bins[i].count;
            let (nl, nr) = (n, right_count[i + 1]);
            if nl == 0 || nr == 0 {
                continue;
            }
            let cost = C_TRAVERSAL
                + C_INTERSECT * (acc.surface_area() * nl as f32 + right_area[i + 1] * nr as f32)
                    / parent_area;
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, axis, i));
            }
        }
    }
    let (cost, axis, split_bin) = best?;
    let leaf_cost = C_INTERSECT * count as f32;
    if cost >= leaf_cost && count <= MAX_LEAF {
        return None;
    }
    let scale = BINS as f32 / extent[axis];
    let left_of = |p: u32| {
        let c = centroids[p as usize];
        (((c[axis] - cb.min[axis]) * scale) as usize).min(BINS - 1) <= split_bin
    };
    // In-place partition.
    let mut i = 0;
    let mut j = count;
    while i < j {
        if left_of(range[i]) {
            i += 1;
        } else {
            j -= 1;
            range.swap(i, j);
        }
    }
    (i > 0 && i < count).then_some(i)
}

const EMPTY_CHILD: ([f32; 3], [f32; 3], u32, u32) = ([f32::INFINITY; 3], [f32::INFINITY; 3], 0, 0);

/// Lays the binary build tree out as two-box nodes, depth first; returns
/// (nodes, leaf count, SAH cost).
fn flatten(build: &[BuildNode]) -> (Vec<GpuBvhNode>, usize, f32) {
    let mut nodes = Vec::new();
    if build.is_empty() {
        nodes.push(make_node(EMPTY_CHILD, EMPTY_CHILD));
        return (nodes, 0, 0.0);
    }
    let root_area = build[0].bounds.surface_area().max(f32::MIN_POSITIVE);
    let mut leaves = 0;
    let mut sah = 0.0;
    for n in build {
        let rel = n.bounds.surface_area() / root_area;
        match n.kind {
            Kind::Leaf { count, .. } => {
                leaves += 1;
                sah += C_INTERSECT * count as f32 * rel;
            }
            Kind::Inner { .. } => sah += C_TRAVERSAL * rel,
        }
    }
    let child = |i: usize, gpu_index: u32| {
        let b = &build[i];
        match b.kind {
            Kind::Leaf { first, count } => (
                b.bounds.min.to_array(),
                b.bounds.max.to_array(),
                first,
                count,
            ),
            Kind::Inner { .. } => (
                b.bounds.min.to_array(),
                b.bounds.max.to_array(),
                gpu_index,
                0,
            ),
        }
    };
    match build[0].kind {
        Kind::Leaf { .. } => {
            nodes.push(make_node(child(0, 0), EMPTY_CHILD));
        }
        Kind::Inner { .. } => {
            // Each inner build node becomes one GPU node; assign indices in DFS order.
            let mut stack = vec![(0usize, 0usize)]; // (build node, gpu slot)
            nodes.push(GpuBvhNode::default());
            while let Some((bi, slot)) = stack.pop() {
                let Kind::Inner { left, right } = build[bi].kind else {
                    unreachable!()
                };
                let mut slot_of = |c: usize, stack: &mut Vec<(usize, usize)>| -> u32 {
                    if matches!(build[c].kind, Kind::Inner { .. }) {
                        nodes.push(GpuBvhNode::default());
                        let s = nodes.len() - 1;
                        stack.push((c, s));
                        s as u32
                    } else {
                        0
                    }
                };
                let ls = slot_of(left, &mut stack);
                let rs = slot_of(right, &mut stack);
                nodes[slot] = make_node(child(left, ls), child(right, rs));
            }
        }
    }
    (nodes, leaves, sah)
}

fn make_node(l: ([f32; 3], [f32; 3], u32, u32), r: ([f32; 3], [f32; 3], u32, u32)) -> GpuBvhNode {
    GpuBvhNode {
        l_min: l.0,
        l_max: l.1,
        l_child: l.2,
        l_count: l.3,
        r_min: r.0,
        r_max: r.1,
        r_child: r.2,
        r_count: r.3,
    }
}
