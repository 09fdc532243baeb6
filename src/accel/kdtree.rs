//! kd-tree (axis-aligned BSP) built by the surface area heuristic over
//! binned split candidates: per node and axis, KD_BINS bins of the node's
//! extent count where the primitives' bounds inside the node start and end,
//! and every bin boundary is a candidate plane, costed as
//! `C_T + C_I (A_l n_l + A_r n_r) / A` with an empty-side bonus. That is
//! O(N) per level, O(N log N) in all; Wald & Havran's exact event sweep finds
//! slightly better planes at O(N log N) with a larger constant. A
//! triangle's bounds inside a node are those of the triangle clipped to the
//! node ("perfect splits", Havran), not its box cut to the node's: a long
//! thin triangle then stops following every split it does not cross. A node
//! becomes a leaf when no plane beats `C_I n`, or at depth
//! `min(KD_MAX_DEPTH, 8 + 1.3 log2 N)` (Havran's rule). Subtrees over 4,096
//! primitives build their two children on two threads.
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
use super::traverse::{test_slot, Hit, Query, TraceCost};
use super::{finish, slab, AccelKind, AccelStats, GpuGeometry};
use crate::gpu_types::{GpuKdHeader, GpuKdNode};
use crate::scene::Aabb;
use glam::Vec3;
use std::time::Instant;

pub const KD_MAX_DEPTH: usize = 40;
/// A path from the root pushes at most one far child per level.
pub const KD_STACK_SIZE: usize = KD_MAX_DEPTH + 1;
/// The axis field of a leaf.
pub const KD_LEAF: u32 = 3;
pub const KD_HEADER_WORDS: usize = std::mem::size_of::<GpuKdHeader>() / 4;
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
        let w = KD_HEADER_WORDS + 2 * i;
        let GpuKdNode { w0, w1 } =
            bytemuck::pod_read_unaligned(bytemuck::cast_slice(&words[w..w + 2]));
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
    let h: GpuKdHeader =
        bytemuck::pod_read_unaligned(bytemuck::cast_slice(&words[..KD_HEADER_WORDS]));
    Aabb {
        min: h.min.into(),
        max: h.max.into(),
    }
}

fn clip(a: &Aabb, b: &Aabb) -> Aabb {
    Aabb {
        min: a.min.max(b.min),
        max: a.max.min(b.max),
    }
}

/// The best binned SAH plane of a node: (cost, axis, position).
fn best_split(clipped: &[Aabb], node: &Aabb) -> Option<(f32, usize, f32)> {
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
        for c in clipped {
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

/// The bounds of triangle `t` clipped to `b` ("perfect splits": the box of
/// the part of the triangle inside the node, Sutherland-Hodgman against its
/// six planes, not the triangle's box cut to the node's), grown by a relative
/// 2^-20 against the clipping's rounding and cut to `b`; empty when the
/// triangle misses the box.
pub fn clip_triangle(t: &[Vec3; 3], b: &Aabb) -> Aabb {
    let mut poly = [Vec3::ZERO; 10];
    let mut tmp = [Vec3::ZERO; 10];
    poly[..3].copy_from_slice(t);
    let mut n = 3;
    let grow = (b.max - b.min).max_element() * (1.0 / 1048576.0)
        + b.min.abs().max(b.max.abs()).max_element() * (1.0 / 1048576.0);
    for axis in 0..3 {
        for (plane, keep_above) in [(b.min[axis] - grow, true), (b.max[axis] + grow, false)] {
            let inside = |p: Vec3| {
                if keep_above {
                    p[axis] >= plane
                } else {
                    p[axis] <= plane
                }
            };
            let mut m = 0;
            for i in 0..n {
                let (p, q) = (poly[i], poly[(i + 1) % n]);
                let (pi, qi) = (inside(p), inside(q));
                if pi {
                    tmp[m] = p;
                    m += 1;
                }
                if pi != qi {
                    let f = (plane - p[axis]) / (q[axis] - p[axis]);
                    let mut x = p + (q - p) * f;
                    x[axis] = plane;
                    tmp[m] = x;
                    m += 1;
                }
            }
            n = m;
            poly[..n].copy_from_slice(&tmp[..n]);
            if n == 0 {
                return Aabb::EMPTY;
            }
        }
    }
    let mut out = Aabb::EMPTY;
    for p in &poly[..n] {
        out.grow(*p);
    }
    let out = Aabb {
        min: out.min - Vec3::splat(grow),
        max: out.max + Vec3::splat(grow),
    };
    clip(&out, b)
}

/// What the builder reads: every primitive's bounds, and the triangles'
/// corners (primitive i < tris.len() is triangle i).
struct Input<'a> {
    bounds: &'a [Aabb],
    tris: &'a [[Vec3; 3]],
    depth_limit: usize,
}

impl Input<'_> {
    /// Primitive `p`'s bounds inside node box `b` (empty: it misses `b`).
    fn clipped(&self, p: u32, b: &Aabb) -> Aabb {
        let pb = &self.bounds[p as usize];
        if b.contains(pb) {
            return *pb;
        }
        match self.tris.get(p as usize) {
            Some(t) => clip_triangle(t, b),
            None => clip(pb, b),
        }
    }
}

/// A built subtree with indices local to it: node 0 is its root, leaves
/// point into its own `refs`.
struct Sub {
    nodes: Vec<[u32; 2]>,
    refs: Vec<u32>,
    leaves: usize,
    max_depth: usize,
}

/// Subtrees over at least this many primitives build their children on two
/// threads.
const PARALLEL_PRIMS: usize = 4096;

/// A node's split: axis, plane, left primitives, right primitives.
type Split = (usize, f32, Vec<u32>, Vec<u32>);

/// The split of a node, if one beats a leaf and separates something;
/// otherwise the node's primitives, for a leaf.
fn split_node(input: &Input, b: &Aabb, prims: Vec<u32>, depth: usize) -> Result<Split, Vec<u32>> {
    // The primitives' bounds within this node; ones that miss it drop out.
    let (prims, clipped): (Vec<u32>, Vec<Aabb>) = prims
        .into_iter()
        .map(|p| (p, input.clipped(p, b)))
        .filter(|(_, c)| !c.is_empty())
        .unzip();
    let n = prims.len();
    if n <= 1 || depth >= input.depth_limit {
        return Err(prims);
    }
    let Some((_, axis, s)) =
        best_split(&clipped, b).filter(|&(cost, _, _)| cost < C_INTERSECT * n as f32)
    else {
        return Err(prims);
    };
    let (mut l, mut r) = (Vec::new(), Vec::new());
    for (&p, c) in prims.iter().zip(&clipped) {
        if c.min[axis] < s {
            l.push(p);
        }
        if c.max[axis] >= s {
            r.push(p);
        }
    }
    if l.len() == n && r.len() == n {
        return Err(prims);
    }
    Ok((axis, s, l, r))
}

fn halves(b: &Aabb, axis: usize, s: f32) -> (Aabb, Aabb) {
    let (mut lb, mut rb) = (*b, *b);
    lb.max[axis] = s;
    rb.min[axis] = s;
    (lb, rb)
}

fn push_leaf(out: &mut Sub, prims: Vec<u32>, depth: usize) {
    out.nodes
        .push([out.refs.len() as u32, KD_LEAF | (prims.len() as u32) << 2]);
    out.refs.extend_from_slice(&prims);
    out.leaves += 1;
    out.max_depth = out.max_depth.max(depth);
}

/// Builds a subtree on this thread, appending to `out` in depth-first order
/// (a node's left child right after it, its right child patched in).
fn build_into(input: &Input, b: Aabb, prims: Vec<u32>, depth: usize, out: &mut Sub) {
    match split_node(input, &b, prims, depth) {
        Err(prims) => push_leaf(out, prims, depth),
        Ok((axis, s, l, r)) => {
            let i = out.nodes.len();
            out.nodes.push([s.to_bits(), axis as u32]);
            let (lb, rb) = halves(&b, axis, s);
            build_into(input, lb, l, depth + 1, out);
            out.nodes[i][1] |= (out.nodes.len() as u32) << 2;
            build_into(input, rb, r, depth + 1, out);
        }
    }
}

/// Builds a subtree, its two children on two threads while they are large;
/// below PARALLEL_PRIMS one thread appends the whole subtree in place.
fn build_node(input: &Input, b: Aabb, prims: Vec<u32>, depth: usize) -> Sub {
    let mut out = Sub {
        nodes: Vec::new(),
        refs: Vec::new(),
        leaves: 0,
        max_depth: 0,
    };
    if prims.len() < PARALLEL_PRIMS {
        build_into(input, b, prims, depth, &mut out);
        return out;
    }
    match split_node(input, &b, prims, depth) {
        Err(prims) => {
            push_leaf(&mut out, prims, depth);
            out
        }
        Ok((axis, s, l, r)) => {
            let (lb, rb) = halves(&b, axis, s);
            let (left, right) = rayon::join(
                || build_node(input, lb, l, depth + 1),
                || build_node(input, rb, r, depth + 1),
            );
            join(axis, s, left, right)
        }
    }
}

/// An inner node over two built subtrees: the left one right after it, the
/// right one after the left, indices and reference offsets moved along.
fn join(axis: usize, s: f32, left: Sub, right: Sub) -> Sub {
    let mut nodes = Vec::with_capacity(1 + left.nodes.len() + right.nodes.len());
    let right_at = 1 + left.nodes.len();
    nodes.push([s.to_bits(), axis as u32 | (right_at as u32) << 2]);
    let moved = |n: &[u32; 2], by_node: usize, by_ref: usize| {
        if n[1] & 3 == KD_LEAF {
            [n[0] + by_ref as u32, n[1]]
        } else {
            [n[0], (n[1] & 3) | ((n[1] >> 2) + by_node as u32) << 2]
        }
    };
    nodes.extend(left.nodes.iter().map(|n| moved(n, 1, 0)));
    nodes.extend(
        right
            .nodes
            .iter()
            .map(|n| moved(n, right_at, left.refs.len())),
    );
    let mut refs = left.refs;
    refs.extend_from_slice(&right.refs);
    Sub {
        nodes,
        refs,
        leaves: left.leaves + right.leaves,
        max_depth: left.max_depth.max(right.max_depth),
    }
}

/// Builds the kd-tree over `bounds` (primitive i is leaf slot i; the first
/// `tris.len()` are triangles with those corners, clipped exactly).
pub fn build(bounds: &[Aabb], tris: &[[Vec3; 3]]) -> (Vec<u32>, AccelStats) {
    let start = Instant::now();
    let root = super::grid::grid_box(bounds);
    let input = Input {
        bounds,
        tris,
        depth_limit: KD_MAX_DEPTH
            .min(8 + (1.3 * (bounds.len().max(1) as f32).log2()).round() as usize),
    };
    let sub = build_node(&input, root, (0..bounds.len() as u32).collect(), 0);
    let refs_base = KD_HEADER_WORDS + 2 * sub.nodes.len();
    let mut words = Vec::with_capacity(refs_base + sub.refs.len() + 4);
    words.extend_from_slice(bytemuck::cast_slice(&[GpuKdHeader {
        min: root.min.to_array(),
        nodes_base: KD_HEADER_WORDS as u32,
        max: root.max.to_array(),
        refs_base: refs_base as u32,
    }]));
    for n in &sub.nodes {
        if n[1] & 3 == KD_LEAF {
            words.extend([n[0] + refs_base as u32, n[1]]);
        } else {
            words.extend_from_slice(n);
        }
    }
    words.extend_from_slice(&sub.refs);
    finish(
        words,
        AccelStats {
            kind: AccelKind::Kdtree,
            prims: bounds.len(),
            nodes: sub.nodes.len(),
            leaves: sub.leaves,
            refs: sub.refs.len(),
            max_depth: sub.max_depth,
            ..Default::default()
        },
        start,
    )
}

/// The CPU twin of traverse.glsl's `trace_kdtree`. Returns whether the
/// stack overflowed (it must never).
pub fn trace(g: &GpuGeometry, q: &Query, hit: &mut Hit, cost: &mut TraceCost) -> bool {
    let Query {
        o,
        d,
        tmin,
        any_hit,
    } = *q;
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
