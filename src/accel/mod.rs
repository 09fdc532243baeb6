//! Acceleration structures: the SAH BVH builder, the GPU geometry layout it
//! flattens into, CPU twins of the GLSL intersection routines and a CPU
//! reference traversal over the very same bytes the GPU reads.

pub mod bvh;
pub mod grid;
pub mod intersect;
pub mod kdtree;
pub mod octree;
pub mod reach;
pub mod shapes;
pub mod traverse;
pub mod two_level;

pub use bvh::{Bvh, BvhStats, BVH_STACK_SIZE};
pub use traverse::{brute_force, child_hits, trace, trace_cost, TraceCost};
pub use two_level::TwoLevelStats;

use crate::gpu_types::*;
use crate::scene::{Aabb, Scene};
use glam::Vec3;

/// Which acceleration structure the primitives go into (`--accel`). Every
/// kind is traversed by the same GLSL `trace()` (a specialization constant
/// picks the loop), so the megakernel and the wavefront run unchanged.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum AccelKind {
    /// 4-wide quantised SAH BVH (the default).
    #[default]
    Bvh,
    /// Uniform grid with 3D-DDA traversal.
    Grid,
    /// Adaptive octree, front-to-back stack traversal.
    Octree,
    /// SAH kd-tree (axis-aligned BSP), interval stack traversal.
    Kdtree,
}

impl AccelKind {
    pub const ALL: [AccelKind; 4] = [
        AccelKind::Bvh,
        AccelKind::Grid,
        AccelKind::Octree,
        AccelKind::Kdtree,
    ];

    pub fn name(self) -> &'static str {
        match self {
            AccelKind::Bvh => "bvh",
            AccelKind::Grid => "grid",
            AccelKind::Octree => "octree",
            AccelKind::Kdtree => "kdtree",
        }
    }

    /// The shaders' ACCEL_KIND specialization constant (types.glsl: ACCEL_*).
    pub fn index(self) -> u32 {
        self as u32
    }
}

/// What every structure reports about its build.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct AccelStats {
    pub kind: AccelKind,
    pub prims: usize,
    /// Nodes (BVH, octree, kd-tree) or cells (grid).
    pub nodes: usize,
    /// Leaves (cells for the grid), empty ones included.
    pub leaves: usize,
    /// Primitive references stored (a primitive can be in several cells or
    /// leaves of a grid, an octree or a kd-tree; exactly one BVH leaf).
    pub refs: usize,
    /// Deepest leaf (0 for the grid).
    pub max_depth: usize,
    /// Bytes of the structure itself (nodes or cells, and references).
    pub bytes: u64,
    pub build_ms: f64,
}

impl AccelStats {
    pub fn refs_per_prim(&self) -> f64 {
        self.refs as f64 / self.prims.max(1) as f64
    }
}

/// Pads a built structure's `words` to whole uvec4 rows and completes its
/// report (`bytes`, `build_ms` since `start`).
pub(crate) fn finish(
    mut words: Vec<u32>,
    stats: AccelStats,
    start: std::time::Instant,
) -> (Vec<u32>, AccelStats) {
    while words.len() % 4 != 0 {
        words.push(0);
    }
    let stats = AccelStats {
        bytes: words.len() as u64 * 4,
        build_ms: start.elapsed().as_secs_f64() * 1e3,
        ..stats
    };
    (words, stats)
}

/// The slab test of `o + t d` against [lo, hi], clipped to [tmin, tmax]; as
/// the shaders do it (per-axis near / far by multiplication with 1/d).
#[inline]
pub(crate) fn slab(lo: Vec3, hi: Vec3, o: Vec3, inv_d: Vec3, tmin: f32, tmax: f32) -> (f32, f32) {
    let a = (lo - o) * inv_d;
    let b = (hi - o) * inv_d;
    let near = a.min(b);
    let far = a.max(b);
    (near.max_element().max(tmin), far.min_element().min(tmax))
}

/// The scene's geometry in GPU layout, its acceleration structure built:
/// what `render` uploads.
#[derive(Clone, Debug, Default)]
pub struct GpuGeometry {
    pub accel: AccelKind,
    /// BVH nodes (the BVH only).
    pub nodes: Vec<GpuBvhNode>,
    /// The grid's, octree's or kd-tree's cells / nodes and references as u32
    /// words (src/accel/{grid,octree,kdtree}.rs describe each layout); a
    /// multiple of four long. Uploaded to the node binding instead of `nodes`.
    pub accel_words: Vec<u32>,
    pub accel_stats: AccelStats,
    /// BVH leaf order: one slot per primitive, with the data traversal
    /// tests it against and its reference (kind << 28 | index).
    pub leaf_prims: Vec<GpuLeafPrim>,
    pub triangles: Vec<GpuTriangle>,
    pub normals: Vec<GpuTriNormals>,
    pub spheres: Vec<GpuSphere>,
    pub shapes: Vec<GpuShape>,
    /// Polygon vertices: (x, z, next vertex of the ring as u32 bits, 0).
    pub polygon_verts: Vec<[f32; 4]>,
    /// Infinite planes, tested after the BVH.
    pub planes: Vec<GpuPlane>,
    pub stats: BvhStats,
    /// The BVH itself (with its build tree), for refits; None for the
    /// other structures and the two-level BVH.
    pub bvh: Option<Bvh>,
    /// Two-level BVH (an instanced scene): the top-level node count (the
    /// records follow it in `nodes`), the records, and the build's report.
    /// `tlas_nodes` is 0 for a single-level structure.
    pub tlas_nodes: usize,
    pub instances: Vec<GpuInstance>,
    /// Each mesh's range of `triangles` (the scene's instancing meshes).
    pub meshes: Vec<std::ops::Range<usize>>,
    pub two_level: Option<TwoLevelStats>,
}

/// GPU form of a shape; polygon vertices are appended to `verts`.
pub fn gpu_shape(s: &crate::scene::Shape, verts: &mut Vec<[f32; 4]>) -> GpuShape {
    use crate::scene::ShapeKind;
    let w2o = s.object_to_world.inverse();
    let row = |i: usize| {
        let r = w2o.row(i);
        [r.x, r.y, r.z, r.w]
    };
    let mut out = GpuShape {
        w2o: [row(0), row(1), row(2)],
        info: [0, s.material, 0, 0],
        params: [0.0; 4],
    };
    out.info[0] = match &s.kind {
        ShapeKind::Ellipsoid => SHAPE_ELLIPSOID,
        ShapeKind::Box => SHAPE_BOX,
        ShapeKind::Cylinder => SHAPE_CYLINDER,
        ShapeKind::Cone => SHAPE_CONE,
        ShapeKind::Disk { inner } => {
            out.params[0] = *inner;
            SHAPE_DISK
        }
        ShapeKind::Polygon { rings, convex } => {
            let first = verts.len();
            for ring in rings {
                let start = verts.len() - first;
                for (i, p) in ring.iter().enumerate() {
                    let next = start + (i + 1) % ring.len();
                    verts.push([p.x, p.y, f32::from_bits(next as u32), 0.0]);
                }
            }
            out.info[2] = first as u32;
            out.info[3] = (verts.len() - first) as u32;
            out.params[1] = if *convex { 1.0 } else { 0.0 };
            SHAPE_POLYGON
        }
    };
    out
}

fn v4(v: Vec3, w: f32) -> [f32; 4] {
    [v.x, v.y, v.z, w]
}

/// Grows a box by a relative 2^-20 of its coordinates' magnitude.
fn pad(b: Aabb) -> Aabb {
    let m = b.min.abs().max(b.max.abs()).max_element().max(1e-6) * (1.0 / 1048576.0);
    Aabb {
        min: b.min - Vec3::splat(m),
        max: b.max + Vec3::splat(m),
    }
}

impl GpuGeometry {
    /// Builds the BVH over every triangle and sphere of `scene` and lays the
    /// result out for the GPU.
    pub fn build(scene: &Scene) -> GpuGeometry {
        GpuGeometry::build_with(scene, AccelKind::Bvh)
    }

    /// [`GpuGeometry::build`] into the acceleration structure `accel`.
    pub fn build_with(scene: &Scene, accel: AccelKind) -> GpuGeometry {
        GpuGeometry::make(scene, accel, None)
    }

    /// The geometry of `scene`, whose primitives are those `bvh` was built
    /// over, moved (an animation frame): the BVH refitted, not rebuilt.
    pub fn refit(scene: &Scene, bvh: Bvh) -> GpuGeometry {
        GpuGeometry::make(scene, AccelKind::Bvh, Some(bvh))
    }

    fn make(scene: &Scene, accel: AccelKind, refit: Option<Bvh>) -> GpuGeometry {
        if scene.is_instanced() && (accel != AccelKind::Bvh || refit.is_some()) {
            // The grid, the octree and the kd-tree are single-level, and a
            // refit keeps a single-level tree: they take the placed copies.
            // (GpuScene flattens with its limit check before it gets here.)
            let flat = scene
                .flattened()
                .expect("an instanced scene small enough to flatten");
            return GpuGeometry::make(&flat, accel, refit);
        }
        let p = Primitives::of(scene);
        let (bounds, refs) = prim_bounds(scene, &p.triangles);
        let s = build_structure(scene, accel, refit, &bounds, &p.triangles);
        let leaf_prims = leaf_prims(&s.order, &refs, &p.triangles, &p.spheres);
        GpuGeometry {
            accel,
            nodes: s.nodes,
            accel_words: s.words,
            accel_stats: s.accel_stats,
            leaf_prims,
            triangles: p.triangles,
            normals: p.normals,
            spheres: p.spheres,
            shapes: p.shapes,
            polygon_verts: p.polygon_verts,
            planes: p.planes,
            stats: s.stats,
            bvh: s.kept,
            tlas_nodes: s.two_level.as_ref().map_or(0, |t| t.0),
            two_level: s.two_level.as_ref().map(|t| t.2.clone()),
            instances: s.two_level.map(|t| t.1).unwrap_or_default(),
            meshes: scene.instancing.meshes.clone(),
        }
    }

    /// The bytes the node binding gets: the BVH's nodes or the other
    /// structures' words.
    pub fn node_bytes(&self) -> &[u8] {
        match self.accel {
            AccelKind::Bvh => bytemuck::cast_slice(&self.nodes),
            _ => bytemuck::cast_slice(&self.accel_words),
        }
    }

    /// The instance record at node index `node` (two-level BVH).
    pub fn instance_record(&self, node: u32) -> &GpuInstance {
        &self.instances[(node as usize - self.tlas_nodes) / 2]
    }

    /// The primitive reference of leaf slot `slot`.
    pub fn prim_ref(&self, slot: usize) -> u32 {
        self.leaf_prims[slot].prim
    }

    /// Total bytes of the geometry buffers.
    pub fn bytes(&self) -> u64 {
        (self.node_bytes().len()
            + std::mem::size_of_val(&self.leaf_prims[..])
            + std::mem::size_of_val(&self.triangles[..])
            + std::mem::size_of_val(&self.normals[..])
            + std::mem::size_of_val(&self.spheres[..])
            + std::mem::size_of_val(&self.shapes[..])
            + std::mem::size_of_val(&self.polygon_verts[..])
            + std::mem::size_of_val(&self.planes[..])) as u64
    }
}

/// The scene's primitives in their GPU form.
struct Primitives {
    triangles: Vec<GpuTriangle>,
    normals: Vec<GpuTriNormals>,
    spheres: Vec<GpuSphere>,
    shapes: Vec<GpuShape>,
    polygon_verts: Vec<[f32; 4]>,
    planes: Vec<GpuPlane>,
}

impl Primitives {
    fn of(scene: &Scene) -> Primitives {
        let triangles: Vec<GpuTriangle> = scene
            .triangles
            .iter()
            .map(|t| GpuTriangle {
                v0: t.p[0].to_array(),
                material: t.material,
                e1: v4(t.p[1] - t.p[0], 0.0),
                e2: v4(t.p[2] - t.p[0], 0.0),
            })
            .collect();
        let normals = scene
            .triangles
            .iter()
            .map(|t| GpuTriNormals {
                n0: v4(t.n[0], 0.0),
                n1: v4(t.n[1], 0.0),
                n2: v4(t.n[2], 0.0),
            })
            .collect();
        let spheres: Vec<GpuSphere> = scene
            .spheres
            .iter()
            .map(|s| GpuSphere {
                center: s.center.to_array(),
                radius: s.radius,
                material: s.material,
                pad: [0; 3],
            })
            .collect();
        let mut polygon_verts = Vec::new();
        let shapes: Vec<GpuShape> = scene
            .shapes
            .iter()
            .map(|s| gpu_shape(s, &mut polygon_verts))
            .collect();
        let planes = scene
            .planes
            .iter()
            .map(|p| {
                let n = p.normal.normalize();
                let d = p.offset / p.normal.length();
                GpuPlane {
                    normal_d: [n.x, n.y, n.z, d],
                    info: [p.material, 0, 0, 0],
                }
            })
            .collect();
        Primitives {
            triangles,
            normals,
            spheres,
            shapes,
            polygon_verts,
            planes,
        }
    }
}

/// Every bounded primitive's box and reference (triangles, spheres, shapes,
/// in that order): what the structures are built over.
fn prim_bounds(scene: &Scene, triangles: &[GpuTriangle]) -> (Vec<Aabb>, Vec<u32>) {
    let mut bounds = Vec::with_capacity(triangles.len() + scene.spheres.len());
    let mut refs = Vec::with_capacity(bounds.capacity());
    // Boxes come from the GPU representation (v0, v0 + e1, v0 + e2), which
    // is what gets intersected, padded by a few ulps against rounding.
    for (i, t) in triangles.iter().enumerate() {
        let mut b = Aabb::EMPTY;
        for p in t.corners() {
            b.grow(p);
        }
        bounds.push(pad(b));
        refs.push(prim_ref(PRIM_TRIANGLE, i as u32));
    }
    for (i, s) in scene.spheres.iter().enumerate() {
        bounds.push(pad(Aabb {
            min: s.center - Vec3::splat(s.radius),
            max: s.center + Vec3::splat(s.radius),
        }));
        refs.push(prim_ref(PRIM_SPHERE, i as u32));
    }
    for (i, s) in scene.shapes.iter().enumerate() {
        bounds.push(pad(s.world_bounds()));
        refs.push(prim_ref(PRIM_SHAPE, i as u32));
    }
    (bounds, refs)
}

/// A built structure: BVH nodes or the other structures' words, the leaf
/// order, the statistics; the kept BVH (for refits) and the two-level
/// parts (TLAS node count, instances, statistics).
struct Structure {
    nodes: Vec<GpuBvhNode>,
    order: Vec<u32>,
    words: Vec<u32>,
    stats: BvhStats,
    accel_stats: AccelStats,
    kept: Option<Bvh>,
    two_level: Option<(usize, Vec<GpuInstance>, TwoLevelStats)>,
}

/// Builds (or refits) `accel` over `bounds`.
fn build_structure(
    scene: &Scene,
    accel: AccelKind,
    refit: Option<Bvh>,
    bounds: &[Aabb],
    triangles: &[GpuTriangle],
) -> Structure {
    let mut kept = None;
    let mut two_level = None;
    let (nodes, order, accel_words, stats, accel_stats) = match accel {
        AccelKind::Bvh if scene.is_instanced() => {
            let start = std::time::Instant::now();
            let world_tris = scene.world_triangle_count() as u32;
            let world: Vec<u32> = (0..world_tris)
                .chain(triangles.len() as u32..bounds.len() as u32)
                .collect();
            let built = two_level::build(scene, bounds, &world);
            let build_ms = start.elapsed().as_secs_f64() * 1e3;
            let stats = BvhStats {
                prims: bounds.len(),
                nodes: built.nodes.len(),
                leaves: built.leaves,
                max_depth: built.max_depth,
                sah_cost: built.sah_cost,
                stack_need: built.stack_need,
                build_ms,
            };
            let a = AccelStats {
                kind: accel,
                prims: bounds.len(),
                nodes: built.nodes.len(),
                leaves: built.leaves,
                refs: bounds.len(),
                max_depth: built.max_depth,
                bytes: std::mem::size_of_val(&built.nodes[..]) as u64,
                build_ms,
            };
            two_level = Some((built.tlas_nodes, built.instances, built.stats));
            (built.nodes, built.order, Vec::new(), stats, a)
        }
        AccelKind::Bvh => {
            let bvh = match refit {
                Some(mut b) => {
                    b.refit(bounds);
                    b
                }
                None => Bvh::build(bounds),
            };
            let a = AccelStats {
                kind: accel,
                prims: bounds.len(),
                nodes: bvh.stats.nodes,
                leaves: bvh.stats.leaves,
                refs: bounds.len(),
                max_depth: bvh.stats.max_depth,
                bytes: std::mem::size_of_val(&bvh.nodes[..]) as u64,
                build_ms: bvh.stats.build_ms,
            };
            // The nodes move out (a refit lays them out again); the kept
            // BVH holds the build tree and the leaf order.
            let mut bvh = bvh;
            let out = (
                std::mem::take(&mut bvh.nodes),
                bvh.order.clone(),
                Vec::new(),
                bvh.stats.clone(),
                a,
            );
            kept = Some(bvh);
            out
        }
        _ => {
            let (words, a) = match accel {
                AccelKind::Grid => grid::build(bounds),
                AccelKind::Octree => octree::build(bounds),
                _ => {
                    let corners: Vec<[Vec3; 3]> =
                        triangles.iter().map(GpuTriangle::corners).collect();
                    kdtree::build(bounds, &corners)
                }
            };
            let stats = BvhStats {
                prims: bounds.len(),
                build_ms: a.build_ms,
                ..Default::default()
            };
            let order = (0..bounds.len() as u32).collect();
            (Vec::new(), order, words, stats, a)
        }
    };
    Structure {
        nodes,
        order,
        words: accel_words,
        stats,
        accel_stats,
        kept,
        two_level,
    }
}

/// The leaf primitive records in leaf order: each triangle's and sphere's
/// data inline, shapes by reference only.
fn leaf_prims(
    order: &[u32],
    refs: &[u32],
    triangles: &[GpuTriangle],
    spheres: &[GpuSphere],
) -> Vec<GpuLeafPrim> {
    order
        .iter()
        .map(|&i| {
            let r = refs[i as usize];
            let index = (r & PRIM_INDEX_MASK) as usize;
            match r >> PRIM_KIND_SHIFT {
                PRIM_TRIANGLE => {
                    let t = &triangles[index];
                    GpuLeafPrim {
                        v0: t.v0,
                        prim: r,
                        e1: t.e1,
                        e2: t.e2,
                    }
                }
                PRIM_SPHERE => {
                    let s = &spheres[index];
                    GpuLeafPrim {
                        v0: s.center,
                        prim: r,
                        e1: [s.radius, 0.0, 0.0, 0.0],
                        e2: [0.0; 4],
                    }
                }
                _ => GpuLeafPrim {
                    prim: r,
                    ..Default::default()
                },
            }
        })
        .collect()
}
