//! kd-tree (axis-aligned BSP) built by the surface area heuristic over
//! binned split candidates: per node and axis, KD_BINS bins of the node's
//! extent count where the primitives' bounds (clipped to the node) start and
//! end, and every bin boundary is a candidate plane, costed as
//! `C_T + C_I (A_l n_l + A_r n_r) / A` with an empty-side bonus. That is
//! O(N) per level, O(N log N) in all; Wald & Havran's exact event sweep finds
//! slightly better planes at O(N log N) with a larger constant. A node
//! becomes a leaf when no plane beats `C_I n`, or at depth
//! `min(KD_MAX_DEPTH, 8 + 1.3 log2 N)` (Havran's rule).
//!
//! A primitive goes left if its clipped bounds start below the plane and
//! right if they end at or above it, so one that lies in the plane is on the
//! right, and one that touches it from below is on both sides.
//!
//! Traversal: the classic interval stack (Jansen; Havran's TA_rec_B), front
//! child first. A ray parallel to the split plane goes to the side its origin
//! is on, and to both when it lies in the plane.
//!
//! Layout (u32 words; types.glsl KD_*): words 0..7 scene box min (f32 x, y,
//! z), node base (8), box max (f32 x, y, z), word offset of the references;
//! node i at words 8 + 2 i: an inner node is (split position f32, axis |
//! right child << 2), its left child is i + 1; a leaf is (word index of its
//! first reference, KD_LEAF | count << 2).

use super::intersect::safe_inverse;
use super::traverse::{test_slot, Hit, TraceCost};
use super::{push_vec3, slab, word_f, AccelKind, AccelStats, GpuGeometry};
use crate::scene::Aabb;
use glam::Vec3;
use std::time::Instant;

pub const KD_MAX_DEPTH: usize = 40;
/// A path from the root pushes at most one far child per level.
pub const KD_STACK_SIZE: usize = KD_MAX_DEPTH + 1;
/// The axis field of a leaf.
pub const KD_LEAF: u32 = 3;
pub const KD_HEADER_WORDS: usize = 8;
const KD_BINS: usize = 32;
const C_TRAVERSAL: f32 = 1.0;
const C_INTERSECT: f32 = 1.5;
/// Cost factor of a split with an empty side (cuts off empty space).
const EMPTY_BONUS: f32 = 0.8;

/// One node as stored.
#[derive(Clone, Copy, Debug)]
pub enum KdNode {
    Inner {
        axis: usize,
        split: f32,
        left: usize,
        right: usize,
    },
    Leaf {
        first: usize,
        count: usize,
    },
}

impl KdNode {
    pub fn read(words: &[u32], i: usize) -> KdNode {
        let (w0, w1) = (
            words[KD_HEADER_WORDS + 2 * i],
            words[KD_HEADER_WORDS + 2 * i + 1],
        );
        if w1 & 3 == KD_LEAF {
            KdNode::Leaf {
                first: w0 as usize,
                count: (w1 >> 2) as usize,
            }
        } else {
            KdNode::Inner {
                axis: (w1 & 3) as usize,
                split: f32::from_bits(w0),
                left: i + 1,
                right: (w1 >> 2) as usize,
            }
        }
    }
}

/// The scene box of a built tree.
pub fn tree_box(words: &[u32]) -> Aabb {
    let v = |w: usize| Vec3::new(word_f(words, w), word_f(words, w + 1), word_f(words, w + 2));
    Aabb {
        min: v(0),
        max: v(4),
    }
}

fn clip(a: &Aabb, b: &Aabb) -> Aabb {
    Aabb {
        min: a.min.max(b.min),
        max: a.max.min(b.max),
    }
}

/// The best binned SAH plane of a node: (cost, axis, position).
fn best_split(bounds: &[Aabb], node: &Aabb, prims: &[u32]) -> Option<(f32, usize, f32)> {
    let area = node.surface_area();
    if area <= 0.0 {
        return None;
    }
    let ext = node.max - node.min;
    let mut best: Option<(f32, usize, f32)> = None;
    for axis in 0..3 {
        if ext[axis] <= 0.0 {
            continue;
        }
        let scale = KD_BINS as f32 / ext[axis];
        let bin = |x: f32| (((x - node.min[axis]) * scale) as usize).min(KD_BINS - 1);
        let mut starts = [0u32; KD_BINS];
        let mut ends = [0u32; KD_BINS];
        for &p in prims {
            let c = clip(&bounds[p as usize], node);
            starts[bin(c.min[axis])] += 1;
            ends[bin(c.max[axis])] += 1;
        }
        let mut right: u32 = ends.iter().sum();
        let mut left = 0u32;
        for j in 1..KD_BINS {
            left += starts[j - 1];
            right -= ends[j - 1];
            let s = node.min[axis] + ext[axis] * j as f32 / KD_BINS as f32;
            let (mut lb, mut rb) = (*node, *node);
            lb.max[axis] = s;
            rb.min[axis] = s;
            let mut cost = C_TRAVERSAL
                + C_INTERSECT
                    * (lb.surface_area() * left as f32 + rb.surface_area() * right as f32)
                    / area;
            if left == 0 || right == 0 {
                cost *= EMPTY_BONUS;
            }
            if best.is_none_or(|b| cost < b.0) {
                best = Some((cost, axis, s));
            }
        }
    }
    best
}

struct Work {
    bounds: Aabb,
    prims: Vec<u32>,
    depth: usize,
    /// The inner node whose right child this is.
    parent: Option<usize>,
}

/// Builds the kd-tree over `bounds` (primitive i is leaf slot i).
pub fn build(bounds: &[Aabb]) -> (Vec<u32>, AccelStats) {
    let start = Instant::now();
    let root = super::grid::grid_box(bounds);
    let depth_limit =
        KD_MAX_DEPTH.min(8 + (1.3 * (bounds.len().max(1) as f32).log2()).round() as usize);
    let mut nodes: Vec<[u32; 2]> = Vec::new();
    let mut refs: Vec<u32> = Vec::new();
    let mut leaf_nodes = Vec::new();
    let (mut leaves, mut max_depth) = (0usize, 0usize);
    let mut work = vec![Work {
        bounds: root,
        prims: (0..bounds.len() as u32).collect(),
        depth: 0,
        parent: None,
    }];
    while let Some(w) = work.pop() {
        let i = nodes.len();
        nodes.push([0, 0]);
        if let Some(p) = w.parent {
            nodes[p][1] |= (i as u32) << 2;
        }
        let n = w.prims.len();
        let split = if n > 1 && w.depth < depth_limit {
            best_split(bounds, &w.bounds, &w.prims)
                .filter(|&(cost, _, _)| cost < C_INTERSECT * n as f32)
        } else {
            None
        };
        let parts = split.map(|(_, axis, s)| {
            let (mut l, mut r) = (Vec::new(), Vec::new());
            for &p in &w.prims {
                let c = clip(&bounds[p as usize], &w.bounds);
                if c.min[axis] < s {
                    l.push(p);
                }
                if c.max[axis] >= s {
                    r.push(p);
                }
            }
            (axis, s, l, r)
        });
        match parts {
            Some((axis, s, l, r)) if l.len() < n || r.len() < n => {
                nodes[i] = [s.to_bits(), axis as u32];
                let (mut lb, mut rb) = (w.bounds, w.bounds);
                lb.max[axis] = s;
                rb.min[axis] = s;
                work.push(Work {
                    bounds: rb,
                    prims: r,
                    depth: w.depth + 1,
                    parent: Some(i),
                });
                work.push(Work {
                    bounds: lb,
                    prims: l,
                    depth: w.depth + 1,
                    parent: None,
                });
            }
            _ => {
                leaves += 1;
                max_depth = max_depth.max(w.depth);
                nodes[i] = [refs.len() as u32, KD_LEAF | (n as u32) << 2];
                leaf_nodes.push(i);
                refs.extend_from_slice(&w.prims);
            }
        }
    }
    let refs_base = KD_HEADER_WORDS + 2 * nodes.len();
    for i in leaf_nodes {
        nodes[i][0] += refs_base as u32;
    }
    let mut words = Vec::with_capacity(refs_base + refs.len() + 4);
    push_vec3(&mut words, root.min);
    words.push(KD_HEADER_WORDS as u32);
    push_vec3(&mut words, root.max);
    words.push(refs_base as u32);
    for n in &nodes {
        words.extend_from_slice(n);
    }
    words.extend_from_slice(&refs);
    while words.len() % 4 != 0 {
        words.push(0);
    }
    let stats = AccelStats {
        kind: AccelKind::Kdtree,
        prims: bounds.len(),
        nodes: nodes.len(),
        leaves,
        refs: refs.len(),
        max_depth,
        bytes: words.len() as u64 * 4,
        build_ms: start.elapsed().as_secs_f64() * 1e3,
    };
    (words, stats)
}

/// The CPU twin of traverse.glsl's `trace_kdtree`. Returns whether the
/// stack overflowed (it must never).
pub fn trace(
    g: &GpuGeometry,
    o: Vec3,
    d: Vec3,
    tmin: f32,
    any_hit: bool,
    hit: &mut Hit,
    cost: &mut TraceCost,
) -> bool {
    let words = &g.accel_words;
    let b = tree_box(words);
    let inv_d = safe_inverse(d);
    let (mut t0, mut t1) = slab(b.min, b.max, o, inv_d, tmin, hit.t);
    if t0 > t1 {
        return false;
    }
    let mut stack = [(0usize, 0f32, 0f32); KD_STACK_SIZE];
    let mut sp = 0usize;
    let mut overflow = false;
    let mut node = 0usize;
    loop {
        // A node that starts beyond the closest hit so far is skipped.
        if t0 <= hit.t {
            match KdNode::read(words, node) {
                KdNode::Inner {
                    axis,
                    split,
                    left,
                    right,
                } => {
                    cost.nodes += 1;
                    let (oa, da) = (o[axis], d[axis]);
                    let mut push = |e: (usize, f32, f32)| {
                        if sp == KD_STACK_SIZE {
                            overflow = true;
                        } else {
                            stack[sp] = e;
                            sp += 1;
                        }
                    };
                    if da == 0.0 {
                        // Parallel to the plane: the origin's side, or both
                        // when the ray lies in it.
                        if oa < split {
                            node = left;
                        } else if oa > split {
                            node = right;
                        } else {
                            push((right, t0, t1));
                            node = left;
                        }
                        continue;
                    }
                    let ts = (split - oa) * inv_d[axis];
                    let below_first = oa < split || (oa == split && da <= 0.0);
                    let (near, far) = if below_first {
                        (left, right)
                    } else {
                        (right, left)
                    };
                    if ts > t1 || ts <= 0.0 {
                        node = near;
                    } else if ts < t0 {
                        node = far;
                    } else {
                        push((far, ts, t1));
                        node = near;
                        t1 = ts;
                    }
                    continue;
                }
                KdNode::Leaf { first, count } => {
                    cost.prims += count as u32;
                    for &slot in &words[first..first + count] {
                        if test_slot(g, slot, o, d, tmin, hit.t, hit) && any_hit {
                            return overflow;
                        }
                    }
                    // Everything left on the stack starts at or beyond t1.
                    if hit.is_hit() && hit.t <= t1 {
                        return overflow;
                    }
                }
            }
        }
        if sp == 0 {
            return overflow;
        }
        sp -= 1;
        (node, t0, t1) = stack[sp];
    }
}
