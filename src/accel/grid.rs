//! Uniform grid: the scene box cut into cells of one size, each listing every
//! primitive whose bounds overlap it, traversed cell by cell along the ray with
//! the 3D-DDA of Amanatides & Woo (1987).
//!
//! Resolution: about `GRID_LAMBDA * N` cells over the box, shared out in
//! proportion to its sides (Cleary & Wyvill's density heuristic: side
//! `r_a = e_a * cbrt(lambda N / V)`), each axis 1..=GRID_MAX_RES.
//!
//! A primitive in several cells is tested against the current cell's t-range
//! only (t_max clipped to the cell's exit), so a hit beyond the cell is never
//! reported from it: the first cell that yields a hit yields the closest one,
//! and traversal stops there.
//!
//! Layout (u32 words, read as uvec4 rows on the GPU; types.glsl GRID_*):
//!
//! | words | content |
//! |---|---|
//! | 0..3 | box min (f32 x, y, z), word offset of the cell table |
//! | 4..7 | cell size (f32 x, y, z), word offset of the references |
//! | 8..11 | 1 / cell size (f32 x, y, z), cell count |
//! | 12..15 | resolution (u32 x, y, z), 0 |
//! | 16.. | cell c's references are `refs[start[c] .. start[c + 1]]` (cells + 1 words; cell `x + rx (y + ry z)`) |
//! | then | references: leaf slots (u32) |

use super::intersect::safe_inverse;
use super::traverse::{test_slot, Hit, Query, TraceCost};
use super::{finish, slab, AccelKind, AccelStats, GpuGeometry};
use crate::gpu_types::GpuGridHeader;
use crate::scene::Aabb;
use glam::{IVec3, Vec3};
use std::time::Instant;

/// Cells per primitive. Measured with `vkwave bench --accels grid` (diffuse
/// bounce rays, 256^2, lavapipe 25.0.7, one run per lambda) at lambda 1 / 2 /
/// 4 / 8 / 16: cornell 6.5 / 5.2 / 4.7 / 2.9 / 3.1 Mrays/s, spheres 4.2 /
/// 5.0 / 3.6 / 4.3 / 3.0, heavy 0.52 / 0.51 / 0.39 / 0.34 / 0.20. On a CPU
/// driver a cell step (two words and the DDA) costs about as much as a
/// primitive test, so fewer, fuller cells win; 2 is best or near it on each
/// and keeps memory at 1.8 references per primitive on heavy (4: 2.0, 16: 2.9).
pub const GRID_LAMBDA: f32 = 2.0;
/// Most cells along one axis.
pub const GRID_MAX_RES: i32 = 1024;
/// Most cells in all.
pub const GRID_MAX_CELLS: usize = 1 << 24;
pub const GRID_HEADER_WORDS: usize = std::mem::size_of::<GpuGridHeader>() / 4;

/// The grid's box: the primitives' bounds grown by 1e-4 of its largest side,
/// so that a hit on the outermost surfaces lies inside the last cell.
pub fn grid_box(bounds: &[Aabb]) -> Aabb {
    let b = bounds.iter().fold(Aabb::EMPTY, |a, b| a.union(b));
    if b.is_empty() {
        return Aabb {
            min: Vec3::ZERO,
            max: Vec3::ONE,
        };
    }
    let e = (b.max - b.min).max_element().max(1e-20) * 1e-4
        + b.min.abs().max(b.max.abs()).max_element() * 1e-6;
    Aabb {
        min: b.min - Vec3::splat(e),
        max: b.max + Vec3::splat(e),
    }
}

/// Cells per axis for `n` primitives in `b`.
pub fn resolution(b: &Aabb, n: usize) -> IVec3 {
    let ext = b.max - b.min;
    // A flat box gets one cell across its thin side: measure its volume
    // with that side at a cell's size instead.
    let longest = ext.max_element();
    let cells = (GRID_LAMBDA * n.max(1) as f32).min(GRID_MAX_CELLS as f32);
    let mut res = IVec3::ONE;
    let mut cell = longest / cells.cbrt();
    for _ in 0..4 {
        let e = ext.max(Vec3::splat(cell));
        let per_unit = (cells / (e.x * e.y * e.z)).cbrt();
        res = (ext * per_unit)
            .round()
            .as_ivec3()
            .clamp(IVec3::ONE, IVec3::splat(GRID_MAX_RES));
        cell = longest / res.max_element() as f32;
    }
    while res.x as usize * res.y as usize * res.z as usize > GRID_MAX_CELLS {
        res = (res.as_vec3() * 0.9).as_ivec3().max(IVec3::ONE);
    }
    res
}

/// The grid's header and its geometry, as the traversal reads them.
pub struct GridView {
    pub min: Vec3,
    pub cell: Vec3,
    pub inv_cell: Vec3,
    pub res: IVec3,
    pub cells_base: usize,
    pub refs_base: usize,
}

impl GridView {
    pub fn new(words: &[u32]) -> GridView {
        let h: GpuGridHeader =
            bytemuck::pod_read_unaligned(bytemuck::cast_slice(&words[..GRID_HEADER_WORDS]));
        GridView {
            min: h.min.into(),
            cell: h.cell.into(),
            inv_cell: h.inv_cell.into(),
            res: IVec3::new(h.res[0] as i32, h.res[1] as i32, h.res[2] as i32),
            cells_base: h.cells_base as usize,
            refs_base: h.refs_base as usize,
        }
    }

    pub fn cell_count(&self) -> usize {
        self.res.x as usize * self.res.y as usize * self.res.z as usize
    }

    pub fn cell_index(&self, c: IVec3) -> usize {
        c.x as usize + self.res.x as usize * (c.y as usize + self.res.y as usize * c.z as usize)
    }

    /// The box of cell `c` (as the builder and the DDA see it).
    pub fn cell_box(&self, c: IVec3) -> Aabb {
        Aabb {
            min: self.min + c.as_vec3() * self.cell,
            max: self.min + (c + IVec3::ONE).as_vec3() * self.cell,
        }
    }

    /// The references of cell index `i`.
    pub fn refs<'a>(&self, words: &'a [u32], i: usize) -> &'a [u32] {
        let s = words[self.cells_base + i] as usize;
        let e = words[self.cells_base + i + 1] as usize;
        &words[self.refs_base + s..self.refs_base + e]
    }

    /// The cell holding point `p`, clamped into the grid.
    fn cell_of(&self, p: Vec3) -> IVec3 {
        ((p - self.min) * self.inv_cell)
            .floor()
            .as_ivec3()
            .clamp(IVec3::ZERO, self.res - IVec3::ONE)
    }
}

/// Builds the grid over `bounds` (primitive i is leaf slot i).
pub fn build(bounds: &[Aabb]) -> (Vec<u32>, AccelStats) {
    let start = Instant::now();
    let b = grid_box(bounds);
    let res = resolution(&b, bounds.len());
    let cell = (b.max - b.min) / res.as_vec3();
    let inv_cell = res.as_vec3() / (b.max - b.min);
    let cells = res.x as usize * res.y as usize * res.z as usize;
    let mut words = Vec::with_capacity(GRID_HEADER_WORDS + cells + 1);
    let cells_base = GRID_HEADER_WORDS;
    let mut header = GpuGridHeader {
        min: b.min.to_array(),
        cells_base: cells_base as u32,
        cell: cell.to_array(),
        refs_base: 0, // below
        inv_cell: inv_cell.to_array(),
        cell_count: cells as u32,
        res: [res.x as u32, res.y as u32, res.z as u32],
        pad: 0,
    };
    words.resize(GRID_HEADER_WORDS, 0);
    let view = GridView {
        min: b.min,
        cell,
        inv_cell,
        res,
        cells_base,
        refs_base: 0,
    };
    // The cell range of each primitive's bounds: every cell its closed box
    // touches, by the same floor the DDA uses (bounds are padded, so a
    // surface on a cell face is in both cells).
    let range = |pb: &Aabb| (view.cell_of(pb.min), view.cell_of(pb.max));
    let mut count = vec![0u32; cells + 1];
    for pb in bounds {
        let (lo, hi) = range(pb);
        for z in lo.z..=hi.z {
            for y in lo.y..=hi.y {
                for x in lo.x..=hi.x {
                    count[view.cell_index(IVec3::new(x, y, z))] += 1;
                }
            }
        }
    }
    // Exclusive prefix sum: count[c] becomes cell c's start.
    let mut total = 0u32;
    for c in count.iter_mut() {
        let n = *c;
        *c = total;
        total += n;
    }
    words.extend_from_slice(&count);
    let refs_base = words.len();
    header.refs_base = refs_base as u32;
    words[..GRID_HEADER_WORDS].copy_from_slice(bytemuck::cast_slice(&[header]));
    words.resize(refs_base + total as usize, 0);
    let mut fill = count;
    for (i, pb) in bounds.iter().enumerate() {
        let (lo, hi) = range(pb);
        for z in lo.z..=hi.z {
            for y in lo.y..=hi.y {
                for x in lo.x..=hi.x {
                    let c = view.cell_index(IVec3::new(x, y, z));
                    words[refs_base + fill[c] as usize] = i as u32;
                    fill[c] += 1;
                }
            }
        }
    }
    finish(
        words,
        AccelStats {
            kind: AccelKind::Grid,
            prims: bounds.len(),
            nodes: cells,
            leaves: cells,
            refs: total as usize,
            max_depth: 0,
            ..Default::default()
        },
        start,
    )
}

/// The CPU twin of traverse.glsl's `trace_grid`.
pub fn trace(g: &GpuGeometry, q: &Query, hit: &mut Hit, cost: &mut TraceCost) {
    let Query {
        o,
        d,
        tmin,
        any_hit,
    } = *q;
    let words = &g.accel_words;
    let v = GridView::new(words);
    let inv_d = safe_inverse(d);
    let hi = v.min + v.res.as_vec3() * v.cell;
    let (t0, t1) = slab(v.min, hi, o, inv_d, tmin, hit.t);
    if t0 > t1 {
        return;
    }
    let mut c = v.cell_of(o + d * t0);
    let step = IVec3::new(
        (d.x > 0.0) as i32 - (d.x < 0.0) as i32,
        (d.y > 0.0) as i32 - (d.y < 0.0) as i32,
        (d.z > 0.0) as i32 - (d.z < 0.0) as i32,
    );
    // The ray parameter where it leaves cell c through each axis's face.
    let next = |c: IVec3, a: usize| {
        if step[a] == 0 {
            f32::INFINITY
        } else {
            let face = c[a] + (step[a] > 0) as i32;
            (v.min[a] + face as f32 * v.cell[a] - o[a]) * inv_d[a]
        }
    };
    let mut t_next = Vec3::new(next(c, 0), next(c, 1), next(c, 2));
    loop {
        let t_exit = t_next.min_element().min(t1);
        cost.nodes += 1;
        let refs = v.refs(words, v.cell_index(c));
        cost.prims += refs.len() as u32;
        let mut found = false;
        for &slot in refs {
            let tmax = if any_hit { hit.t } else { hit.t.min(t_exit) };
            if test_slot(g, slot, o, d, tmin, tmax, hit) {
                found = true;
                if any_hit {
                    return;
                }
            }
        }
        if found {
            return;
        }
        let a = if t_next.x <= t_next.y && t_next.x <= t_next.z {
            0
        } else if t_next.y <= t_next.z {
            1
        } else {
            2
        };
        if t_next[a] > t1 {
            return;
        }
        c[a] += step[a];
        if c[a] < 0 || c[a] >= v.res[a] {
            return;
        }
        t_next[a] = next(c, a);
    }
}
