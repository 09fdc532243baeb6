//! Adaptive octree: a cube around the scene split at its centre into eight children,
//! recursively, while a node holds more than OCTREE_MAX_LEAF primitives, is
//! shallower than OCTREE_MAX_DEPTH, and splitting it lowers the expected
//! primitive tests of a ray through it ([`worth_splitting`]). A primitive is in every child its
//! bounds overlap (closed boxes); empty children are not stored.
//!
//! Traversal is front to back with a stack: a node's box is slab-tested, and
//! the children the ray passes through are found parametrically (Revelles et
//! al. 2000): the child it enters first from the side of each mid plane at
//! its entry, then one bit flipped per mid plane crossed inside the node, in
//! the order of crossing; they are pushed farthest first. A node that starts
//! beyond the closest hit so far is skipped when popped.
//!
//! Layout (u32 words; types.glsl OCTREE_*): words 0..3 node count, word
//! offset of the references, 0, 0; node i at words 4 + 8 i: box min (f32 x,
//! y, z), info0, box max (f32 x, y, z), info1. (Stored as corners, not as
//! centre and half size: children then share their faces exactly, so a ray
//! lying in a mid plane cannot fall between two of them; the mid plane is
//! `(min + max) / 2` in the builder and in traversal alike.) An inner
//! node has info0 = child mask (bit k: child k exists; k's bit a set = upper
//! half on axis a), info1 = its first child's index (the children that exist
//! are consecutive, in k order). A leaf has info0 = OCTREE_LEAF | count,
//! info1 = the word index of its first reference.

use super::intersect::safe_inverse;
use super::traverse::{test_slot, Hit, Query, TraceCost};
use super::{finish, slab, AccelKind, AccelStats, GpuGeometry};
use crate::gpu_types::GpuOctreeNode;
use crate::scene::Aabb;
use glam::Vec3;
use std::time::Instant;

pub const OCTREE_MAX_DEPTH: usize = 12;
/// Leaves hold up to this many primitives. 16 rather than 8: half the
/// memory and build time (heavy: 81 -> 38 MiB, 4.4 instead of 7.4
/// references per primitive; lavapipe binds at most 128 MiB per buffer) at
/// the same throughput within this VM's noise (bench --accels octree, two
/// rounds each, diffuse rays: cornell 2.4 / 2.4 -> 3.1 / 4.1 Mrays/s,
/// spheres 2.1 / 2.8 -> 2.0 / 2.5, heavy 0.52 / 0.53 -> 0.49 / 0.60).
pub const OCTREE_MAX_LEAF: usize = 16;
pub const OCTREE_LEAF: u32 = 1 << 31;
/// A node pushes at most three children more than it pops.
pub const OCTREE_STACK_SIZE: usize = 3 * OCTREE_MAX_DEPTH + 2;
pub const OCTREE_HEADER_WORDS: usize = 4;
pub const OCTREE_NODE_WORDS: usize = std::mem::size_of::<GpuOctreeNode>() / 4;

/// Closed-box overlap.
pub fn overlaps(a: &Aabb, b: &Aabb) -> bool {
    a.min.cmple(b.max).all() && a.max.cmpge(b.min).all()
}

/// Child `k`'s box of `b` (split at its centre).
pub fn child_box(b: &Aabb, k: usize) -> Aabb {
    let c = b.center();
    let mut out = *b;
    for a in 0..3 {
        if k >> a & 1 == 1 {
            out.min[a] = c[a];
        } else {
            out.max[a] = c[a];
        }
    }
    out
}

/// One node as stored.
#[derive(Clone, Copy, Debug)]
pub struct OctreeNode {
    pub min: Vec3,
    pub max: Vec3,
    pub info0: u32,
    pub info1: u32,
}

impl OctreeNode {
    pub fn read(words: &[u32], i: usize) -> OctreeNode {
        let w = OCTREE_HEADER_WORDS + OCTREE_NODE_WORDS * i;
        let n: GpuOctreeNode =
            bytemuck::pod_read_unaligned(bytemuck::cast_slice(&words[w..w + OCTREE_NODE_WORDS]));
        OctreeNode {
            min: n.min.into(),
            info0: n.info0,
            max: n.max.into(),
            info1: n.info1,
        }
    }

    /// The mid planes (as `Aabb::center` computes them in the builder).
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    pub fn is_leaf(&self) -> bool {
        self.info0 & OCTREE_LEAF != 0
    }

    /// The box the traversal tests.
    pub fn bounds(&self) -> Aabb {
        Aabb {
            min: self.min,
            max: self.max,
        }
    }

    /// A leaf's references.
    pub fn refs<'a>(&self, words: &'a [u32]) -> &'a [u32] {
        let n = (self.info0 & !OCTREE_LEAF) as usize;
        &words[self.info1 as usize..self.info1 as usize + n]
    }

    /// An inner node's child `k`, if it exists.
    pub fn child(&self, k: usize) -> Option<usize> {
        let mask = self.info0 & 0xFF;
        (mask >> k & 1 == 1)
            .then(|| self.info1 as usize + (mask & ((1u32 << k) - 1)).count_ones() as usize)
    }
}

/// Whether a node of `n` primitives should become its children of `counts`
/// primitives: when that lowers the expected primitive tests of a ray
/// through it, counting a node visit as one test. A random ray through a
/// cube meets each child cube with probability 1/4 (surface area ratio), so
/// the split pays when `1 + sum(counts) / 4 < n`. It does not where the
/// primitives all span the centre (many bounds meet around one point, as at
/// a mesh vertex, where boxes overlap however small the cells get): split
/// regardless, those nodes would go down to the depth limit copying the
/// same primitives.
pub fn worth_splitting(n: usize, counts: impl Iterator<Item = usize>) -> bool {
    let total: usize = counts.sum();
    1.0 + total as f64 / 4.0 < n as f64
}

struct Work {
    node: usize,
    bounds: Aabb,
    prims: Vec<u32>,
    depth: usize,
}

/// Builds the octree over `bounds` (primitive i is leaf slot i).
pub fn build(bounds: &[Aabb]) -> (Vec<u32>, AccelStats) {
    let start = Instant::now();
    // A cube around the scene, so that cells stay cubes at every depth (a
    // flat box's children would get ever thinner than its primitives).
    let b = super::grid::grid_box(bounds);
    let half = Vec3::splat((b.max - b.min).max_element() * 0.5);
    let root = Aabb {
        min: b.center() - half,
        max: b.center() + half,
    };
    // Nodes as (centre, info0, half, info1), references apart until the end.
    let mut nodes: Vec<GpuOctreeNode> = vec![GpuOctreeNode::default()];
    let mut refs: Vec<u32> = Vec::new();
    let mut leaf_refs: Vec<(usize, usize)> = Vec::new(); // (node, first ref)
    let mut work = vec![Work {
        node: 0,
        bounds: root,
        prims: (0..bounds.len() as u32).collect(),
        depth: 0,
    }];
    let (mut leaves, mut max_depth) = (0usize, 0usize);
    let write = |n: &mut GpuOctreeNode, b: &Aabb, info0: u32, info1: u32| {
        *n = GpuOctreeNode {
            min: b.min.to_array(),
            info0,
            max: b.max.to_array(),
            info1,
        };
    };
    while let Some(w) = work.pop() {
        let mut children: Vec<(usize, Vec<u32>)> = Vec::new();
        if w.prims.len() > OCTREE_MAX_LEAF && w.depth < OCTREE_MAX_DEPTH {
            for k in 0..8 {
                let cb = child_box(&w.bounds, k);
                let list: Vec<u32> = w
                    .prims
                    .iter()
                    .copied()
                    .filter(|&p| overlaps(&bounds[p as usize], &cb))
                    .collect();
                if !list.is_empty() {
                    children.push((k, list));
                }
            }
            if !worth_splitting(w.prims.len(), children.iter().map(|(_, l)| l.len())) {
                children.clear();
            }
        }
        if children.is_empty() {
            leaves += 1;
            max_depth = max_depth.max(w.depth);
            leaf_refs.push((w.node, refs.len()));
            write(
                &mut nodes[w.node],
                &w.bounds,
                OCTREE_LEAF | w.prims.len() as u32,
                0,
            );
            refs.extend_from_slice(&w.prims);
            continue;
        }
        let first = nodes.len();
        let mask = children.iter().fold(0u32, |m, (k, _)| m | 1 << k);
        write(&mut nodes[w.node], &w.bounds, mask, first as u32);
        nodes.resize(first + children.len(), GpuOctreeNode::default());
        for (i, (k, list)) in children.into_iter().enumerate() {
            work.push(Work {
                node: first + i,
                bounds: child_box(&w.bounds, k),
                prims: list,
                depth: w.depth + 1,
            });
        }
    }
    let refs_base = OCTREE_HEADER_WORDS + OCTREE_NODE_WORDS * nodes.len();
    for (node, first) in leaf_refs {
        nodes[node].info1 = (refs_base + first) as u32;
    }
    let mut words = Vec::with_capacity(refs_base + refs.len() + 4);
    words.extend([nodes.len() as u32, refs_base as u32, 0, 0]);
    words.extend_from_slice(bytemuck::cast_slice(&nodes));
    words.extend_from_slice(&refs);
    finish(
        words,
        AccelStats {
            kind: AccelKind::Octree,
            prims: bounds.len(),
            nodes: nodes.len(),
            leaves,
            refs: refs.len(),
            max_depth,
            ..Default::default()
        },
        start,
    )
}

/// The children of an inner node the ray passes through, nearest first:
/// (child numbers, how many). `t0`, `t1`: the ray's interval in the node.
pub fn child_order(
    n: &OctreeNode,
    o: Vec3,
    d: Vec3,
    inv_d: Vec3,
    t0: f32,
    t1: f32,
) -> ([usize; 4], usize) {
    let mut tm = [f32::INFINITY; 3];
    let mut k = 0usize;
    let c = n.center();
    for a in 0..3 {
        let upper = if d[a] > 0.0 {
            tm[a] = (c[a] - o[a]) * inv_d[a];
            tm[a] <= t0
        } else if d[a] < 0.0 {
            tm[a] = (c[a] - o[a]) * inv_d[a];
            tm[a] > t0
        } else {
            o[a] >= c[a]
        };
        k |= (upper as usize) << a;
    }
    // The three mid planes by crossing distance (a three-comparator network).
    let mut ax = [0usize, 1, 2];
    for (i, j) in [(0, 1), (1, 2), (0, 1)] {
        if tm[ax[j]] < tm[ax[i]] {
            ax.swap(i, j);
        }
    }
    let mut out = [k, 0, 0, 0];
    let mut count = 1;
    for a in ax {
        if tm[a] > t0 && tm[a] < t1 {
            k ^= 1 << a;
            out[count] = k;
            count += 1;
        }
    }
    (out, count)
}

/// The CPU twin of traverse.glsl's `trace_octree`.
pub fn trace(g: &GpuGeometry, q: &Query, hit: &mut Hit, cost: &mut TraceCost) -> bool {
    let Query {
        o,
        d,
        tmin,
        any_hit,
    } = *q;
    let words = &g.accel_words;
    let inv_d = safe_inverse(d);
    let mut stack = [0usize; OCTREE_STACK_SIZE];
    let mut sp = 1usize; // the root
    let mut overflow = false;
    while sp > 0 {
        sp -= 1;
        let n = OctreeNode::read(words, stack[sp]);
        let (t0, t1) = slab(n.min, n.max, o, inv_d, tmin, hit.t);
        if t0 > t1 {
            continue;
        }
        cost.nodes += 1;
        if n.is_leaf() {
            let refs = n.refs(words);
            cost.prims += refs.len() as u32;
            for &slot in refs {
                if test_slot(g, slot, o, d, tmin, hit.t, hit) && any_hit {
                    return overflow;
                }
            }
            continue;
        }
        let (order, count) = child_order(&n, o, d, inv_d, t0, t1);
        for i in (0..count).rev() {
            if let Some(c) = n.child(order[i]) {
                if sp == OCTREE_STACK_SIZE {
                    overflow = true;
                } else {
                    stack[sp] = c;
                    sp += 1;
                }
            }
        }
    }
    overflow
}
