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

#[derive(Clone, Debug)]
pub struct Bvh {
    pub nodes: Vec<GpuBvhNode>,
    /// Leaf order: `order[slot]` is the input primitive index.
    pub order: Vec<u32>,
    pub stats: BvhStats,
    /// The binary build tree, kept for [`Bvh::refit`].
    tree: Vec<BuildNode>,
}

#[derive(Clone, Copy, Debug)]
enum Kind {
    Leaf { first: u32, count: u32 },
    Inner { left: usize, right: usize },
}

#[derive(Clone, Copy, Debug)]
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
        Bvh::build_with_leaf(bounds, MAX_LEAF)
    }

    /// [`Bvh::build`] with leaves of at most `max_leaf` primitives where
    /// they can be split (a two-level BVH's top level takes 1: an instance
    /// costs a transform and a whole traversal, so each gets its own box).
    pub fn build_with_leaf(bounds: &[Aabb], max_leaf: usize) -> Bvh {
        let start = Instant::now();
        let centroids: Vec<Vec3> = bounds.iter().map(|b| b.center()).collect();
        let mut order: Vec<u32> = (0..bounds.len() as u32).collect();
        let (build, max_depth) = if bounds.is_empty() {
            (Vec::new(), 0)
        } else {
            let input = Input {
                bounds,
                centroids: &centroids,
                max_leaf: max_leaf.max(1),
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
            tree: build,
        }
    }

    /// The box around every primitive (empty for an empty tree).
    pub fn bounds(&self) -> Aabb {
        self.tree.first().map_or(Aabb::EMPTY, |n| n.bounds)
    }

    /// The boxes of the build tree's nodes `depth` levels below the root
    /// (and of the leaves above that): together they cover every
    /// primitive, more tightly than the root's box.
    pub fn frontier(&self, depth: usize) -> Vec<Aabb> {
        let mut out = Vec::new();
        if self.tree.is_empty() {
            return out;
        }
        let mut work = vec![(0usize, 0usize)];
        while let Some((i, d)) = work.pop() {
            match self.tree[i].kind {
                Kind::Inner { left, right } if d < depth => {
                    work.push((left, d + 1));
                    work.push((right, d + 1));
                }
                _ => out.push(self.tree[i].bounds),
            }
        }
        out
    }

    /// Refits to new bounds of the same primitives (an animation frame of
    /// constant topology): the build tree and leaf order stay, every node's
    /// box is recomputed bottom-up (children follow their parents in the
    /// tree, so one backward sweep does it), and the wide nodes are laid
    /// out and quantised again. O(n), no SAH search; the tree's quality
    /// degrades as primitives move away from where it was built (its SAH
    /// cost is in the stats).
    pub fn refit(&mut self, bounds: &[Aabb]) {
        assert_eq!(
            bounds.len(),
            self.stats.prims,
            "a refit keeps the primitives"
        );
        let start = Instant::now();
        for i in (0..self.tree.len()).rev() {
            let b = match self.tree[i].kind {
                Kind::Leaf { first, count } => self.order[first as usize..(first + count) as usize]
                    .iter()
                    .fold(Aabb::EMPTY, |b, &p| b.union(&bounds[p as usize])),
                Kind::Inner { left, right } => {
                    debug_assert!(left > i && right > i);
                    self.tree[left].bounds.union(&self.tree[right].bounds)
                }
            };
            self.tree[i].bounds = b;
        }
        let (nodes, leaves, sah_cost, stack_need) = flatten(&self.tree);
        self.stats = BvhStats {
            nodes: nodes.len(),
            leaves,
            sah_cost,
            stack_need,
            build_ms: start.elapsed().as_secs_f64() * 1e3,
            ..self.stats.clone()
        };
        self.nodes = nodes;
    }
}

/// Subtrees over at least this many primitives are built on two threads.
const PARALLEL_MIN: usize = 16 * 1024;

struct Input<'a> {
    bounds: &'a [Aabb],
    centroids: &'a [Vec3],
    max_leaf: usize,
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
        choose_split(range, input, &nb, &cb)
    };
    let mid = match split {
        Some(m) => Some(m),
        // No useful SAH split but too many for a leaf: object median.
        None if count > input.max_leaf && !deep_enough => Some(count / 2),
        None => None,
    };
    (nb, mid)
}

/// A subtree built in parallel: the split nodes near the root, each with
/// its two halves, down to the serially built subtrees. Laid out into one
/// vector once at the end (`assemble`), so no node is copied per level.
enum Sub {
    Serial(Vec<BuildNode>),
    Split(Aabb, Box<Sub>, Box<Sub>),
}

impl Sub {
    fn len(&self) -> usize {
        match self {
            Sub::Serial(v) => v.len(),
            Sub::Split(_, l, r) => 1 + l.len() + r.len(),
        }
    }

    /// Appends the subtree root first (children after their parent, the
    /// left subtree before the right), child indices made absolute.
    fn assemble(self, out: &mut Vec<BuildNode>) {
        match self {
            Sub::Serial(v) => {
                let base = out.len();
                out.extend(v.into_iter().map(|mut n| {
                    if let Kind::Inner { left, right } = &mut n.kind {
                        *left += base;
                        *right += base;
                    }
                    n
                }));
            }
            Sub::Split(bounds, l, r) => {
                let me = out.len();
                out.push(BuildNode {
                    bounds,
                    kind: Kind::Leaf { first: 0, count: 0 },
                });
                let left = out.len();
                l.assemble(out);
                let right = out.len();
                r.assemble(out);
                out[me].kind = Kind::Inner { left, right };
            }
        }
    }
}

/// Builds the subtree over `order` (whose first slot is `first` overall):
/// its nodes with the root first, and its deepest level. Large subtrees
/// split across threads.
fn build_parallel(
    input: &Input<'_>,
    order: &mut [u32],
    first: usize,
    depth: usize,
) -> (Vec<BuildNode>, usize) {
    let (sub, depth) = build_sub(input, order, first, depth);
    let mut nodes = Vec::with_capacity(sub.len());
    sub.assemble(&mut nodes);
    (nodes, depth)
}

fn build_sub(input: &Input<'_>, order: &mut [u32], first: usize, depth: usize) -> (Sub, usize) {
    let serial = |order: &mut [u32]| {
        let (nodes, d) = build_serial(input, order, first, depth);
        (Sub::Serial(nodes), d)
    };
    if order.len() < PARALLEL_MIN {
        return serial(order);
    }
    let (nb, mid) = split_node(input, order, depth);
    let Some(mid) = mid else {
        return serial(order);
    };
    let (lo, hi) = order.split_at_mut(mid);
    let ((ln, ld), (rn, rd)) = rayon::join(
        || build_sub(input, lo, first, depth + 1),
        || build_sub(input, hi, first + mid, depth + 1),
    );
    (Sub::Split(nb, Box::new(ln), Box::new(rn)), ld.max(rd))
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

/// Centroid bins of the three axes, filled in one pass over a range.
#[derive(Clone, Copy)]
struct Bins([[Bin; BINS]; 3]);

impl Bins {
    fn empty() -> Bins {
        Bins(
            [[Bin {
                bounds: Aabb::EMPTY,
                count: 0,
            }; BINS]; 3],
        )
    }

    fn add(
        &mut self,
        prims: &[u32],
        bounds: &[Aabb],
        centroids: &[Vec3],
        cb: &Aabb,
        scale: Vec3,
        nb: usize,
    ) {
        for &p in prims {
            let c = centroids[p as usize];
            let b = &bounds[p as usize];
            for axis in 0..3 {
                let i = (((c[axis] - cb.min[axis]) * scale[axis]) as usize).min(nb - 1);
                let bin = &mut self.0[axis][i];
                bin.count += 1;
                bin.bounds = bin.bounds.union(b);
            }
        }
    }

    fn merge(mut self, o: &Bins) -> Bins {
        for axis in 0..3 {
            for i in 0..BINS {
                let (a, b) = (&mut self.0[axis][i], &o.0[axis][i]);
                a.count += b.count;
                a.bounds = a.bounds.union(&b.bounds);
            }
        }
        self
    }
}

/// Bins per axis for a range of `count` primitives: BINS, and count / 2 (at
/// least 4) for ranges under 2 BINS, where sweeping mostly empty bins cost
/// more than binning (heavy: build 11% faster, SAH cost unchanged to 1e-5).
fn bins_for(count: usize) -> usize {
    (count / 2).clamp(4, BINS)
}

/// Ranges at least this long are binned on several threads.
const PARALLEL_BINNING: usize = 64 * 1024;

/// Binned SAH over the three axes. Partitions `range` and returns the split
/// position when splitting beats a leaf (or the range is too big for one).
fn choose_split(
    range: &mut [u32],
    input: &Input<'_>,
    node_bounds: &Aabb,
    cb: &Aabb,
) -> Option<usize> {
    use rayon::prelude::*;
    let (bounds, centroids) = (input.bounds, input.centroids);
    let count = range.len();
    let nb = bins_for(count);
    let extent = cb.max - cb.min;
    let parent_area = node_bounds.surface_area().max(f32::MIN_POSITIVE);
    // Flat axes get a zero scale (every centroid in bin 0) and are skipped.
    let scale = Vec3::from_array(std::array::from_fn(|a| {
        if extent[a].is_nan() || extent[a] <= 0.0 {
            0.0
        } else {
            nb as f32 / extent[a]
        }
    }));
    let bins = if count >= PARALLEL_BINNING {
        range
            .par_chunks(PARALLEL_BINNING / 4)
            .fold(Bins::empty, |mut acc, chunk| {
                acc.add(chunk, bounds, centroids, cb, scale, nb);
                acc
            })
            .reduce(Bins::empty, |a, b| a.merge(&b))
    } else {
        let mut b = Bins::empty();
        b.add(range, bounds, centroids, cb, scale, nb);
        b
    };
    let mut best: Option<(f32, usize, usize)> = None; // (cost, axis, split bin)
    for axis in 0..3 {
        if scale[axis] == 0.0 {
            continue;
        }
        let bins = &bins.0[axis];
        // Sweep from the right to get the right-side areas and counts.
        let mut right_area = [0.0f32; BINS];
        let mut right_count = [0u32; BINS];
        let mut acc = Aabb::EMPTY;
        let mut n = 0;
        for i in (1..nb).rev() {
            acc = acc.union(&bins[i].bounds);
            n += bins[i].count;
            right_area[i] = acc.surface_area();
            right_count[i] = n;
        }
        let mut acc = Aabb::EMPTY;
        let mut n = 0;
        for i in 0..nb - 1 {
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
    if cost >= leaf_cost && count <= input.max_leaf {
        return None;
    }
    let scale = scale[axis];
    let left_of = |p: u32| {
        let c = centroids[p as usize];
        (((c[axis] - cb.min[axis]) * scale) as usize).min(nb - 1) <= split_bin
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
#[derive(Clone, Copy)]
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
/// upper bound on the traversal stack entries a ray can need. (Fixed-size
/// arrays throughout: a million-triangle tree has a quarter of a million
/// wide nodes, and per-node allocations dominated the layout time.)
fn collapse(build: &[BuildNode], width: usize) -> (Vec<GpuBvhNode>, usize) {
    let as_pending = |i: usize| match build[i].kind {
        Kind::Inner { .. } => Pending::Build(i),
        Kind::Leaf { first, count } => Pending::Range(first, count, build[i].bounds),
    };
    // Per wide node: its children's boxes and entries, quantised on all
    // threads once the layout is known (quantize is most of the time).
    let mut nodes: Vec<([(Aabb, u32); BVH_WIDTH], usize)> =
        vec![([(Aabb::EMPTY, EMPTY_CHILD); BVH_WIDTH], 0)];
    // Per wide node: its child count and its inner children's slots, for
    // the stack bound.
    let mut shape: Vec<(usize, [u32; BVH_WIDTH], usize)> = vec![(0, [0; BVH_WIDTH], 0)];
    // (wide slot, what it holds); each wide slot's children get later slots.
    let mut work = vec![(0usize, as_pending(0))];
    while let Some((slot, item)) = work.pop() {
        let mut children = [Pending::Build(0); BVH_WIDTH];
        let mut n = 0;
        match item {
            Pending::Build(ni) => {
                let Kind::Inner { left, right } = build[ni].kind else {
                    unreachable!("only inner nodes are pending as Build")
                };
                let mut ch = [left, right, 0, 0];
                let mut len = 2;
                while len < width {
                    let widest = (0..len)
                        .filter(|&k| matches!(build[ch[k]].kind, Kind::Inner { .. }))
                        .max_by(|&a, &b| {
                            let area = |k: usize| build[ch[k]].bounds.surface_area();
                            area(a).total_cmp(&area(b))
                        });
                    let Some(k) = widest else { break };
                    let Kind::Inner { left, right } = build[ch[k]].kind else {
                        unreachable!()
                    };
                    ch[k] = left;
                    ch[len] = right;
                    len += 1;
                }
                for &c in &ch[..len] {
                    children[n] = as_pending(c);
                    n += 1;
                }
            }
            Pending::Range(first, count, b) => {
                let max = LEAF_COUNT_MASK + 1;
                if count <= max {
                    children[0] = Pending::Range(first, count, b);
                    n = 1;
                } else {
                    let parts = (width as u32).min(count.div_ceil(max));
                    let per = count.div_ceil(parts);
                    for off in (0..parts).map(|k| k * per).filter(|&off| off < count) {
                        children[n] = Pending::Range(first + off, per.min(count - off), b);
                        n += 1;
                    }
                }
            }
        }
        let mut entries = [(Aabb::EMPTY, EMPTY_CHILD); BVH_WIDTH];
        let (mut inner, mut n_inner) = ([0u32; BVH_WIDTH], 0);
        for (k, c) in children[..n].iter().enumerate() {
            entries[k] = match *c {
                Pending::Range(first, count, b) if count <= LEAF_COUNT_MASK + 1 => {
                    (b, leaf_entry(first, count))
                }
                _ => {
                    let b = match *c {
                        Pending::Build(i) => build[i].bounds,
                        Pending::Range(_, _, b) => b,
                    };
                    nodes.push(([(Aabb::EMPTY, EMPTY_CHILD); BVH_WIDTH], 0));
                    shape.push((0, [0; BVH_WIDTH], 0));
                    let s = nodes.len() - 1;
                    work.push((s, *c));
                    inner[n_inner] = s as u32;
                    n_inner += 1;
                    (b, s as u32)
                }
            };
        }
        nodes[slot] = (entries, n);
        shape[slot] = (n, inner, n_inner);
    }
    let nodes: Vec<GpuBvhNode> = {
        use rayon::prelude::*;
        nodes.par_iter().map(|(e, n)| quantize(&e[..*n])).collect()
    };
    // Entering the nearest child pushes the other hit children: at most
    // (children - 1) entries per node on the way down. Children come after
    // their parents, so one backwards sweep has every child's figure ready.
    let mut need = vec![0usize; nodes.len()];
    for slot in (0..nodes.len()).rev() {
        let (count, inner, n_inner) = shape[slot];
        let below = inner[..n_inner]
            .iter()
            .map(|&c| need[c as usize])
            .max()
            .unwrap_or(0);
        need[slot] = count.saturating_sub(1) + below;
    }
    (nodes, need[0])
}

/// ceil(log2(x)) for a finite x > 0, from its bits (log2 and exp2 through
/// libm were most of the layout time of a million-triangle tree).
fn ceil_log2(x: f32) -> i32 {
    let bits = x.to_bits();
    let exp = ((bits >> 23) & 0xff) as i32 - 127;
    if bits & 0x7f_ffff != 0 || exp == -127 {
        exp + 1
    } else {
        exp
    }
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
            ceil_log2(ext / 255.0).clamp(-126, 127)
        } else {
            -126
        };
        let planes = loop {
            // 2^e, exactly, from its bits (e in [-126, 127]).
            let s = f32::from_bits(((e + 127) as u32) << 23);
            let mut planes = [(255u32, 0u32); BVH_WIDTH];
            let mut ok = true;
            for (k, (b, _)) in children.iter().enumerate() {
                if !valid(b) {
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
                planes[k] = (lo, hi);
            }
            if ok || e >= 127 {
                break planes;
            }
            e += 1;
        };
        n.origin[axis] = o;
        n.exps |= ((e as i8) as u8 as u32) << (8 * axis);
        let (mut wlo, mut whi) = (0u32, 0u32);
        for (i, &(lo, hi)) in planes.iter().enumerate() {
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
