//! Binned-SAH BVH builder over primitive bounds, collapsed into 4-wide
//! [`GpuBvhNode`]s with 8-bit quantised child boxes (64 bytes: one fetch tests
//! four boxes, and leaves never cost a node fetch of their own). Lavapipe pays
//! per dword per lane for every storage-buffer read, so dwords per box and
//! trips per ray are what the layout minimises.

use crate::gpu_types::{leaf_entry, GpuBvhNode, BVH_WIDTH, EMPTY_CHILD, LEAF_COUNT_MASK};
use crate::scene::Aabb;
use glam::Vec3;
use std::time::Instant;

/// Traversal stack size in `shaders/common/types.glsl` (a test checks they
/// match). The flattened tree's worst case is computed at build time
/// (`BvhStats::stack_need`); a 4-wide layout that could exceed this falls
/// back to 2-wide nodes, where nearest-first traversal pushes at most one
/// entry per level of a tree no deeper than `MAX_BUILD_DEPTH`.
pub const BVH_STACK_SIZE: usize = 64;
/// Deepest binary build level; the rest of the stack is left for the
/// sub-range nodes of leaves too big for one leaf entry.
const MAX_BUILD_DEPTH: usize = BVH_STACK_SIZE - 8;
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
    /// GPU nodes (each holds up to BVH_WIDTH children).
    pub nodes: usize,
    pub leaves: usize,
    /// Deepest level of a leaf in the binary build tree (the root's children
    /// are at depth 1).
    pub max_depth: usize,
    /// SAH cost of the tree (node visits + primitive tests per random ray, scaled by C_*).
    pub sah_cost: f32,
    /// Upper bound on the traversal stack entries a ray can need.
    pub stack_need: usize,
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
        let (nodes, leaves, sah_cost, stack_need) = flatten(&build);
        Bvh {
            stats: BvhStats {
                prims: bounds.len(),
                nodes: nodes.len(),
                leaves,
                max_depth,
                sah_cost,
                stack_need,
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
    let deep_enough = depth + 1 >= MAX_BUILD_DEPTH;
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

/// Lays the binary build tree out as BVH_WIDTH-wide nodes (see
/// [`collapse`]); falls back to two-wide nodes where four-wide ones could
/// need more than BVH_STACK_SIZE traversal stack entries (only for
/// pathologically deep trees). Returns (nodes, leaves, SAH cost, stack bound).
fn flatten(build: &[BuildNode]) -> (Vec<GpuBvhNode>, usize, f32, usize) {
    if build.is_empty() {
        let nodes = vec![quantize(&[])];
        return (nodes, 0, 0.0, 0);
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
    let (mut nodes, mut need) = collapse(build, BVH_WIDTH);
    if need > BVH_STACK_SIZE {
        (nodes, need) = collapse(build, 2);
    }
    (nodes, leaves, sah, need)
}

/// What a wide node's child slot will hold while the tree is laid out.
enum Pending {
    /// An inner node of the binary build tree.
    Build(usize),
    /// A leaf's slot range with its bounds; over LEAF_COUNT_MASK + 1
    /// primitives it becomes an inner node over sub-ranges.
    Range(u32, u32, Aabb),
}

/// Collapses the binary tree into `width`-wide nodes, depth first (children
/// after their parent): each wide node takes its binary node's two children
/// and keeps opening the inner child of largest surface area until it has
/// `width` children (the usual SAH-greedy collapse). Returns the nodes and an
/// upper bound on the traversal stack entries a ray can need.
fn collapse(build: &[BuildNode], width: usize) -> (Vec<GpuBvhNode>, usize) {
    let as_pending = |i: usize| match build[i].kind {
        Kind::Inner { .. } => Pending::Build(i),
        Kind::Leaf { first, count } => Pending::Range(first, count, build[i].bounds),
    };
    let mut nodes = vec![GpuBvhNode::default()];
    // (wide slot, what it holds); each wide slot's children get later slots.
    let mut work = vec![(0usize, as_pending(0))];
    // (wide slot, its inner children's slots): for the stack bound.
    let mut inner_children: Vec<(usize, usize, Vec<usize>)> = Vec::new();
    while let Some((slot, item)) = work.pop() {
        let children: Vec<Pending> = match item {
            Pending::Build(ni) => {
                let Kind::Inner { left, right } = build[ni].kind else {
                    unreachable!("only inner nodes are pending as Build")
                };
                let mut ch = vec![left, right];
                while ch.len() < width {
                    let widest = ch
                        .iter()
                        .enumerate()
                        .filter(|(_, &c)| matches!(build[c].kind, Kind::Inner { .. }))
                        .max_by(|a, b| {
                            let area = |i: usize| build[i].bounds.surface_area();
                            area(*a.1).total_cmp(&area(*b.1))
                        })
                        .map(|(i, &c)| (i, c));
                    let Some((i, c)) = widest else { break };
                    let Kind::Inner { left, right } = build[c].kind else {
                        unreachable!()
                    };
                    ch[i] = left;
                    ch.push(right);
                }
                ch.into_iter().map(as_pending).collect()
            }
            Pending::Range(first, count, b) => {
                let max = LEAF_COUNT_MASK + 1;
                if count <= max {
                    vec![Pending::Range(first, count, b)]
                } else {
                    let parts = (width as u32).min(count.div_ceil(max));
                    let per = count.div_ceil(parts);
                    (0..parts)
                        .map(|k| k * per)
                        .filter(|&off| off < count)
                        .map(|off| Pending::Range(first + off, per.min(count - off), b))
                        .collect()
                }
            }
        };
        let mut entries = Vec::with_capacity(children.len());
        let mut inner = Vec::new();
        for c in children {
            let (bounds, entry) = match c {
                Pending::Range(first, count, b) if count <= LEAF_COUNT_MASK + 1 => {
                    (b, leaf_entry(first, count))
                }
                Pending::Range(_, _, b) => {
                    nodes.push(GpuBvhNode::default());
                    let s = nodes.len() - 1;
                    work.push((s, c));
                    inner.push(s);
                    (b, s as u32)
                }
                Pending::Build(i) => {
                    nodes.push(GpuBvhNode::default());
                    let s = nodes.len() - 1;
                    work.push((s, c));
                    inner.push(s);
                    (build[i].bounds, s as u32)
                }
            };
            entries.push((bounds, entry));
        }
        nodes[slot] = quantize(&entries);
        inner_children.push((slot, entries.len(), inner));
    }
    // Entering the nearest child pushes the other hit children: at most
    // (children - 1) entries per node on the way down.
    let mut need = vec![0usize; nodes.len()];
    inner_children.sort_by_key(|c| std::cmp::Reverse(c.0));
    for (slot, count, inner) in &inner_children {
        let below = inner.iter().map(|&c| need[c]).max().unwrap_or(0);
        need[*slot] = count.saturating_sub(1) + below;
    }
    (nodes, need[0])
}

/// A node over `children` (box, entry); unused slots get EMPTY_CHILD and an
/// empty quantised box. Each child box is rounded outwards: the f32 planes
/// `origin + q * 2^e` enclose it.
fn quantize(children: &[(Aabb, u32)]) -> GpuBvhNode {
    let mut n = GpuBvhNode {
        child: [EMPTY_CHILD; 4],
        ..Default::default()
    };
    let valid = |b: &Aabb| b.min.cmple(b.max).all();
    let mut nb = Aabb::EMPTY;
    for (b, _) in children.iter().filter(|(b, _)| valid(b)) {
        nb = nb.union(b);
    }
    for axis in 0..3 {
        let (o, ext) = if valid(&nb) {
            (nb.min[axis], nb.max[axis] - nb.min[axis])
        } else {
            (0.0, 0.0)
        };
        let mut e: i32 = if ext > 0.0 {
            ((ext / 255.0).log2().ceil() as i32).clamp(-126, 127)
        } else {
            -126
        };
        let planes = loop {
            let s = (e as f32).exp2();
            let mut planes = Vec::with_capacity(children.len());
            let mut ok = true;
            for (b, _) in children {
                if !valid(b) {
                    planes.push((255u32, 0u32));
                    continue;
                }
                let (lo_f, hi_f) = (b.min[axis], b.max[axis]);
                let mut lo = (((lo_f - o) / s).floor().max(0.0) as u32).min(255);
                let mut hi = (((hi_f - o) / s).ceil().max(0.0) as u32).min(255);
                while lo > 0 && o + lo as f32 * s > lo_f {
                    lo -= 1;
                }
                while hi < 255 && o + (hi as f32) * s < hi_f {
                    hi += 1;
                }
                ok &= o + lo as f32 * s <= lo_f && o + hi as f32 * s >= hi_f;
                planes.push((lo, hi));
            }
            if ok || e >= 127 {
                break planes;
            }
            e += 1;
        };
        n.origin[axis] = o;
        n.exps |= ((e as i8) as u8 as u32) << (8 * axis);
        let (mut wlo, mut whi) = (0u32, 0u32);
        for i in 0..4 {
            let (lo, hi) = planes.get(i).copied().unwrap_or((255, 0));
            wlo |= lo << (8 * i);
            whi |= hi << (8 * i);
        }
        n.q[2 * axis] = wlo;
        n.q[2 * axis + 1] = whi;
    }
    for (i, (_, entry)) in children.iter().enumerate() {
        n.child[i] = *entry;
    }
    n
}
