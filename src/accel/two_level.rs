//! The two-level BVH of an instanced scene: a bottom-level BVH per mesh
//! (and one over the world-space primitives), each built in its own object
//! space, and a top-level BVH over the instances' world boxes.
//!
//! Everything lives in the ordinary BVH buffers, so traversal reads one node
//! format at both levels. The node buffer holds, in order:
//!
//! ```text
//! [top-level nodes T][instance records: 2 node slots each][world BLAS][mesh 0 BLAS][mesh 1 BLAS]...
//! ```
//!
//! A top-level leaf's `first` is the node index of its instance's record
//! (`T + 2 k` for the k-th record; records are in top-level leaf order, so
//! a leaf of several instances names consecutive records). A record
//! ([`GpuInstance`]) holds the world-to-object and object-to-world
//! transforms and the root entry of its mesh's bottom-level BVH. The
//! bottom-level trees' inner entries are offset to their place in the
//! buffer and their leaves to their mesh's run of leaf slots (the leaf
//! primitive array is the world primitives, then each mesh's triangles, in
//! each tree's leaf order). Triangle indices are the scene's own, so
//! materials, uvs and normals are stored once per mesh triangle.
//!
//! Traversal (traverse.glsl: trace_bvh; the CPU twin in traverse.rs) walks
//! the top level with the world ray; at an instance leaf it remembers the
//! stack depth, moves the ray into object space (the direction is not
//! normalised, so t is the same along both) and walks the mesh's tree on
//! the same stack; when the stack falls back to the remembered depth the
//! world ray comes back.

use super::bvh::Bvh;
use crate::gpu_types::*;
use crate::scene::{Aabb, Scene};
use rayon::prelude::*;
use std::time::Instant;

/// What the two-level build reports.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct TwoLevelStats {
    pub instances: usize,
    pub meshes: usize,
    /// Triangles stored (world and mesh triangles, each once).
    pub stored_triangles: usize,
    /// Triangles the scene shows (every instance's mesh counted).
    pub placed_triangles: u64,
    pub tlas_nodes: usize,
    pub blas_nodes: usize,
    pub tlas_ms: f64,
    pub blas_ms: f64,
}

/// A built two-level BVH: the node buffer (nodes and records), the leaf
/// order over the unique primitives (input indices into `bounds`), the
/// instance records, and the combined report.
pub(crate) struct Built {
    pub nodes: Vec<GpuBvhNode>,
    pub order: Vec<u32>,
    pub instances: Vec<GpuInstance>,
    pub tlas_nodes: usize,
    pub stack_need: usize,
    pub sah_cost: f32,
    pub max_depth: usize,
    pub leaves: usize,
    pub stats: TwoLevelStats,
}

fn rows(m: glam::Mat4) -> [[f32; 4]; 3] {
    std::array::from_fn(|i| m.row(i).to_array())
}

/// Moves a flattened tree's entries to where it sits: inner children by
/// `node_base`, leaf `first`s by `slot_base`.
fn relocate(nodes: &mut [GpuBvhNode], node_base: u32, slot_base: u32) {
    for n in nodes {
        for c in n.child.iter_mut().filter(|c| **c != EMPTY_CHILD) {
            *c = if *c & LEAF_BIT != 0 {
                (*c & !LEAF_FIRST_MASK) | ((*c & LEAF_FIRST_MASK) + slot_base)
            } else {
                *c + node_base
            };
        }
    }
}

/// Builds the two levels over `world_bounds` (the world primitives' boxes,
/// input indices 0..) and the scene's meshes (mesh `m`'s triangle `i` has
/// input index `scene.triangles` index, as the world triangles do: the
/// caller's `bounds` cover every primitive, `world` lists the world ones).
pub(crate) fn build(scene: &Scene, bounds: &[Aabb], world: &[u32]) -> Built {
    let inst = &scene.instancing;
    // Bottom level: the world primitives, then each mesh, in parallel.
    let blas_start = Instant::now();
    let mut groups: Vec<Vec<u32>> = vec![world.to_vec()];
    groups.extend(
        inst.meshes
            .iter()
            .map(|m| (m.start as u32..m.end as u32).collect()),
    );
    let trees: Vec<Bvh> = groups
        .par_iter()
        .map(|g| {
            let b: Vec<Aabb> = g.iter().map(|&i| bounds[i as usize]).collect();
            Bvh::build(&b)
        })
        .collect();
    let blas_ms = blas_start.elapsed().as_secs_f64() * 1e3;
    // Top level: one entry per instance, and one for the world geometry
    // when there is any.
    let tlas_start = Instant::now();
    let has_world = !world.is_empty();
    let mut top_bounds = Vec::with_capacity(inst.instances.len() + 1);
    // (mesh group index into `trees`, transform, scene instance index)
    let mut top_items: Vec<(usize, glam::Mat4, u32)> = Vec::with_capacity(top_bounds.capacity());
    if has_world {
        top_bounds.push(trees[0].bounds());
        top_items.push((0, glam::Mat4::IDENTITY, NO_HIT));
    }
    // Each mesh's tree cut 3 levels down: up to 8 boxes that cover its
    // triangles (as intersected, padded).
    let frontiers: Vec<Vec<Aabb>> = trees[1..].iter().map(|t| t.frontier(3)).collect();
    for (k, i) in inst.instances.iter().enumerate() {
        // The union of those boxes moved to world space, padded against
        // the transform's rounding: tighter than the moved root box when
        // the instance turns (a box rotated 45 degrees about y grows by
        // up to sqrt 2 across).
        let moved = frontiers[i.mesh as usize].iter().fold(Aabb::EMPTY, |b, f| {
            b.union(&crate::scene::transform_box(f, &i.object_to_world))
        });
        top_bounds.push(super::pad(moved));
        top_items.push((1 + i.mesh as usize, i.object_to_world, k as u32));
    }
    let tlas = Bvh::build_with_leaf(&top_bounds, 1);
    let tlas_ms = tlas_start.elapsed().as_secs_f64() * 1e3;
    // Layout.
    let t = tlas.nodes.len();
    let records = top_items.len();
    let mut nodes = tlas.nodes.clone();
    let record_base = t as u32;
    for n in &mut nodes {
        for c in n.child.iter_mut().filter(|c| **c != EMPTY_CHILD) {
            if *c & LEAF_BIT != 0 {
                let first = *c & LEAF_FIRST_MASK;
                *c = (*c & !LEAF_FIRST_MASK) | (record_base + 2 * first);
            }
        }
    }
    nodes.resize(t + 2 * records, GpuBvhNode::default());
    let mut roots = Vec::with_capacity(trees.len());
    let mut order = Vec::with_capacity(bounds.len());
    for (tree, group) in trees.iter().zip(&groups) {
        let node_base = nodes.len() as u32;
        let slot_base = order.len() as u32;
        let mut tn = tree.nodes.clone();
        relocate(&mut tn, node_base, slot_base);
        nodes.extend_from_slice(&tn);
        order.extend(tree.order.iter().map(|&j| group[j as usize]));
        roots.push(node_base);
    }
    let mut instances = Vec::with_capacity(records);
    for (k, &item) in tlas.order.iter().enumerate() {
        let (group, o2w, index) = top_items[item as usize];
        let w2o = o2w.inverse();
        let mut flags = 0;
        if index == NO_HIT {
            flags |= INSTANCE_IDENTITY;
        }
        if glam::Mat3::from_mat4(o2w).determinant() < 0.0 {
            flags |= INSTANCE_MIRRORED;
        }
        let rec = GpuInstance {
            w2o: rows(w2o),
            o2w: rows(o2w),
            info: [
                roots[group],
                flags,
                if group == 0 { NO_HIT } else { group as u32 - 1 },
                index,
            ],
            pad: [0; 4],
        };
        let slots: &[GpuBvhNode; 2] = bytemuck::cast_ref(&rec);
        nodes[t + 2 * k] = slots[0];
        nodes[t + 2 * k + 1] = slots[1];
        instances.push(rec);
    }
    let blas_need = trees.iter().map(|b| b.stats.stack_need).max().unwrap_or(0);
    let blas_nodes: usize = trees.iter().map(|b| b.nodes.len()).sum();
    // A top-level leaf of several instances pushes the rest of itself.
    let stack_need = tlas.stats.stack_need + 1 + blas_need;
    Built {
        nodes,
        order,
        instances,
        tlas_nodes: t,
        stack_need,
        sah_cost: tlas.stats.sah_cost,
        max_depth: tlas.stats.max_depth
            + trees.iter().map(|b| b.stats.max_depth).max().unwrap_or(0),
        leaves: tlas.stats.leaves + trees.iter().map(|b| b.stats.leaves).sum::<usize>(),
        stats: TwoLevelStats {
            instances: inst.instances.len(),
            meshes: inst.meshes.len(),
            stored_triangles: scene.triangles.len(),
            placed_triangles: scene.placed_triangle_count(),
            tlas_nodes: t,
            blas_nodes,
            tlas_ms,
            blas_ms,
        },
    }
}
