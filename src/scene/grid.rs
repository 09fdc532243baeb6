//! Density grids for heterogeneous fog: a regular 3D grid of non-negative
//! scalars, read from Mitsuba's binary `.vol` format (docs/media.md says
//! what the bytes are), looked up as the device looks it up (cell-centred
//! trilinear interpolation, clamped at the edges: the convention of GPU
//! textures and of Mitsuba 3's `gridvolume`).

use glam::Vec3;
use std::path::Path;

/// The most cells a grid may have (a 512^3 grid, 512 MiB of f32).
pub const MAX_GRID_CELLS: u64 = 512 * 512 * 512;

/// A density grid: `data[(z * ny + y) * nx + x]` is the value at the centre
/// of cell (x, y, z) of the grid's unit cube, x the fastest.
#[derive(Clone, PartialEq)]
pub struct DensityGrid {
    pub size: [u32; 3],
    pub data: Vec<f32>,
    /// The box the file names (its min and max corners); a scene places the
    /// grid in the box it gives, else in this one.
    pub file_bounds: Option<(Vec3, Vec3)>,
}

impl std::fmt::Debug for DensityGrid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "DensityGrid({}x{}x{}, max {})",
            self.size[0],
            self.size[1],
            self.size[2],
            self.max()
        )
    }
}

const HEADER_BYTES: usize = 48;

impl DensityGrid {
    /// A grid of `size` cells holding `data` (x fastest), checked.
    pub fn new(size: [u32; 3], data: Vec<f32>) -> Result<DensityGrid, String> {
        let g = DensityGrid {
            size,
            data,
            file_bounds: None,
        };
        g.check()?;
        Ok(g)
    }

    /// What is wrong with the grid, if anything: an empty or oversized
    /// grid, a value count that is not its cell count, a value that is
    /// negative or not finite (naming the first such cell), or no positive
    /// value at all.
    pub fn check(&self) -> Result<(), String> {
        let [nx, ny, nz] = self.size;
        if nx == 0 || ny == 0 || nz == 0 {
            return Err(format!(
                "the grid is {nx} x {ny} x {nz}: every side needs a cell"
            ));
        }
        let cells = nx as u64 * ny as u64 * nz as u64;
        if cells > MAX_GRID_CELLS {
            return Err(format!(
                "the grid is {nx} x {ny} x {nz} ({cells} cells): at most {MAX_GRID_CELLS}"
            ));
        }
        if self.data.len() as u64 != cells {
            return Err(format!(
                "{} values for a {nx} x {ny} x {nz} grid ({cells} cells)",
                self.data.len()
            ));
        }
        if let Some(i) = self.data.iter().position(|v| !v.is_finite() || *v < 0.0) {
            let (x, y, z) = (i as u32 % nx, i as u32 / nx % ny, i as u32 / (nx * ny));
            return Err(format!(
                "cell ({x}, {y}, {z}) holds {}: densities must be finite and >= 0",
                self.data[i]
            ));
        }
        if self.max() <= 0.0 {
            return Err("every cell is 0 (no fog: leave it out)".into());
        }
        Ok(())
    }

    /// The largest value: the density a ray's tracking takes as its bound.
    pub fn max(&self) -> f32 {
        self.data.iter().fold(0.0f32, |m, &v| m.max(v))
    }

    /// The value at `u` in the grid's unit cube: cell-centred trilinear
    /// interpolation, clamped to the edge cells (as the shaders do:
    /// medium.glsl, fog_density); 0 outside the cube.
    pub fn lookup(&self, u: Vec3) -> f32 {
        if u.cmplt(Vec3::ZERO).any() || u.cmpgt(Vec3::ONE).any() {
            return 0.0;
        }
        let n = glam::UVec3::from_array(self.size);
        let x = u * n.as_vec3() - 0.5;
        let f = x.floor();
        let w = x - f;
        let hi = n.as_ivec3() - 1;
        let i0 = f.as_ivec3().clamp(glam::IVec3::ZERO, hi);
        let i1 = (f.as_ivec3() + 1).clamp(glam::IVec3::ZERO, hi);
        let at = |x: i32, y: i32, z: i32| {
            self.data[((z as u32 * n.y + y as u32) * n.x + x as u32) as usize]
        };
        let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
        let row = |y: i32, z: i32| lerp(at(i0.x, y, z), at(i1.x, y, z), w.x);
        let plane = |z: i32| lerp(row(i0.y, z), row(i1.y, z), w.y);
        lerp(plane(i0.z), plane(i1.z), w.z)
    }

    /// The part of the grid that holds its non-zero values, with one cell
    /// of zeros around it where the grid has them, and the part of
    /// `bounds` (the box the whole grid fills) it covers: the same field,
    /// since trilinear lookups inside the part read only its cells and
    /// the field outside it is 0. Rays then track only through that box
    /// (the smoke of tests/scenes/smoke.vol fills a sixth of its grid).
    pub fn crop_to_support(&self, bounds: (Vec3, Vec3)) -> (DensityGrid, (Vec3, Vec3)) {
        let [nx, ny, nz] = self.size;
        let (mut lo, mut hi) = ([u32::MAX; 3], [0u32; 3]);
        for z in 0..nz {
            for y in 0..ny {
                for x in 0..nx {
                    if self.data[((z * ny + y) * nx + x) as usize] > 0.0 {
                        for (k, c) in [x, y, z].into_iter().enumerate() {
                            lo[k] = lo[k].min(c);
                            hi[k] = hi[k].max(c);
                        }
                    }
                }
            }
        }
        // (check() holds a positive value, so lo <= hi.)
        let lo = [0, 1, 2].map(|k| lo[k].saturating_sub(1));
        let hi = [0, 1, 2].map(|k| (hi[k] + 1).min(self.size[k] - 1));
        let size = [0, 1, 2].map(|k| hi[k] - lo[k] + 1);
        let mut data = Vec::with_capacity(size.iter().product::<u32>() as usize);
        for z in lo[2]..=hi[2] {
            for y in lo[1]..=hi[1] {
                let row = ((z * ny + y) * nx) as usize;
                data.extend_from_slice(&self.data[row + lo[0] as usize..=row + hi[0] as usize]);
            }
        }
        let n = glam::UVec3::from_array(self.size).as_vec3();
        let cell = (bounds.1 - bounds.0) / n;
        let part = (
            bounds.0 + cell * glam::UVec3::from_array(lo).as_vec3(),
            bounds.0 + cell * (glam::UVec3::from_array(hi).as_vec3() + 1.0),
        );
        let g = DensityGrid {
            size,
            data,
            file_bounds: None,
        };
        (g, part)
    }

    /// Reads a Mitsuba `.vol` file: "VOL", version 3, encoding 1 (f32),
    /// the three sizes and the channel count (1) as little-endian i32, the
    /// bounding box as six f32, then the values, x fastest.
    pub fn read_vol(path: &Path) -> Result<DensityGrid, String> {
        let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
        Self::parse_vol(&bytes).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// [`read_vol`](Self::read_vol) of bytes in memory.
    pub fn parse_vol(bytes: &[u8]) -> Result<DensityGrid, String> {
        if bytes.len() < HEADER_BYTES {
            return Err(format!(
                "{} bytes: a .vol file has a {HEADER_BYTES}-byte header",
                bytes.len()
            ));
        }
        if &bytes[..3] != b"VOL" {
            return Err("not a .vol file (it does not start with \"VOL\")".into());
        }
        if bytes[3] != 3 {
            return Err(format!(".vol version {}: only version 3 is read", bytes[3]));
        }
        let int = |k: usize| i32::from_le_bytes(bytes[4 + 4 * k..8 + 4 * k].try_into().unwrap());
        let float =
            |k: usize| f32::from_le_bytes(bytes[24 + 4 * k..28 + 4 * k].try_into().unwrap());
        let encoding = int(0);
        if encoding != 1 {
            return Err(format!(
                "encoding {encoding}: only 1 (32-bit floats) is read"
            ));
        }
        let (sx, sy, sz, channels) = (int(1), int(2), int(3), int(4));
        if channels != 1 {
            return Err(format!("{channels} channels: a density grid has 1"));
        }
        if sx <= 0 || sy <= 0 || sz <= 0 {
            return Err(format!(
                "the grid is {sx} x {sy} x {sz}: every side needs a cell"
            ));
        }
        let size = [sx as u32, sy as u32, sz as u32];
        let cells = size.iter().map(|&s| s as u64).product::<u64>();
        if cells > MAX_GRID_CELLS {
            return Err(format!(
                "the grid is {sx} x {sy} x {sz} ({cells} cells): at most {MAX_GRID_CELLS}"
            ));
        }
        let want = HEADER_BYTES as u64 + cells * 4;
        if bytes.len() as u64 != want {
            return Err(format!(
                "{} bytes for a {sx} x {sy} x {sz} grid of floats: expected {want}{}",
                bytes.len(),
                if (bytes.len() as u64) < want {
                    " (truncated)"
                } else {
                    ""
                }
            ));
        }
        let lo = Vec3::new(float(0), float(1), float(2));
        let hi = Vec3::new(float(3), float(4), float(5));
        let file_bounds =
            (lo.is_finite() && hi.is_finite() && lo.cmplt(hi).all()).then_some((lo, hi));
        let data = bytes[HEADER_BYTES..]
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect();
        let g = DensityGrid {
            size,
            data,
            file_bounds,
        };
        g.check()?;
        Ok(g)
    }

    /// The grid as a `.vol` file's bytes, with `bounds` as its box.
    pub fn to_vol(&self, bounds: (Vec3, Vec3)) -> Vec<u8> {
        let mut out = Vec::with_capacity(HEADER_BYTES + self.data.len() * 4);
        out.extend_from_slice(b"VOL\x03");
        for v in [
            1,
            self.size[0] as i32,
            self.size[1] as i32,
            self.size[2] as i32,
            1,
        ] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        for v in bounds.0.to_array().into_iter().chain(bounds.1.to_array()) {
            out.extend_from_slice(&v.to_le_bytes());
        }
        for v in &self.data {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lookups_are_cell_centred_and_clamped() {
        // Mitsuba 3.9.1's gridvolume on the same 4 x 1 x 1 grid gives 0,
        // 0, 0.5, 1, 1.5, 3, 3 at these x.
        let g = DensityGrid::new([4, 1, 1], vec![0.0, 1.0, 2.0, 3.0]).unwrap();
        for (x, want) in [
            (0.0, 0.0),
            (0.125, 0.0),
            (0.25, 0.5),
            (0.375, 1.0),
            (0.5, 1.5),
            (0.875, 3.0),
            (1.0, 3.0),
        ] {
            let v = g.lookup(Vec3::new(x, 0.5, 0.5));
            assert!((v - want).abs() < 1e-6, "x {x}: {v}, expected {want}");
        }
        assert_eq!(g.lookup(Vec3::new(1.01, 0.5, 0.5)), 0.0);
    }

    #[test]
    fn cropping_to_the_support_keeps_the_field() {
        // Zeros around a few values, with a zero margin on some sides and
        // none on others.
        let (nx, ny, nz) = (9u32, 6u32, 5u32);
        let data = (0..nx * ny * nz)
            .map(|i| {
                let (x, y, z) = (i % nx, i / nx % ny, i / (nx * ny));
                if (3..6).contains(&x) && y >= 2 && z <= 2 {
                    1.0 + (i % 7) as f32
                } else {
                    0.0
                }
            })
            .collect();
        let g = DensityGrid::new([nx, ny, nz], data).unwrap();
        let bounds = (Vec3::new(-1.0, 0.0, 2.0), Vec3::new(3.5, 1.5, 4.0));
        let (c, part) = g.crop_to_support(bounds);
        assert_eq!(c.size, [5, 5, 4]);
        c.check().unwrap();
        for i in 0..4000u32 {
            let f = |k: u32| {
                (i.wrapping_mul(2654435761u32).rotate_left(k) >> 8) as f32 / (1u32 << 24) as f32
            };
            let p = bounds.0 + (bounds.1 - bounds.0) * Vec3::new(f(3), f(11), f(19));
            let whole = g.lookup((p - bounds.0) / (bounds.1 - bounds.0));
            let cropped = c.lookup((p - part.0) / (part.1 - part.0));
            assert!(
                (whole - cropped).abs() < 1e-5,
                "{p}: {whole} against {cropped}"
            );
        }
    }

    #[test]
    fn vol_files_round_trip_and_bad_ones_say_why() {
        let g = DensityGrid::new([2, 3, 2], (0..12).map(|i| i as f32).collect()).unwrap();
        let bytes = g.to_vol((Vec3::ZERO, Vec3::ONE));
        let back = DensityGrid::parse_vol(&bytes).unwrap();
        assert_eq!(back.data, g.data);
        assert_eq!(back.size, g.size);
        assert_eq!(back.file_bounds, Some((Vec3::ZERO, Vec3::ONE)));
        let err = |b: &[u8]| DensityGrid::parse_vol(b).unwrap_err();
        assert!(err(&bytes[..bytes.len() - 4]).contains("truncated"));
        assert!(err(&bytes[..20]).contains("header"));
        assert!(err(b"PLY\x03aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa").contains("VOL"));
        let mut bad = bytes.clone();
        bad[HEADER_BYTES + 4 * 5..HEADER_BYTES + 4 * 6].copy_from_slice(&f32::NAN.to_le_bytes());
        let e = err(&bad);
        assert!(e.contains("cell (1, 2, 0)") && e.contains("NaN"), "{e}");
        let mut bad = bytes.clone();
        bad[20..24].copy_from_slice(&3i32.to_le_bytes());
        assert!(err(&bad).contains("3 channels"));
        let zero = DensityGrid::new([1, 1, 1], vec![0.0]).unwrap_err();
        assert!(zero.contains("every cell is 0"), "{zero}");
    }
}
