//! Splitting a render over processes or machines and putting it back
//! together: tiles (row bands) of one image and sample passes of the same
//! pixels with different seeds; the EXR metadata (`vkwave.*` attributes)
//! that lets `vkwave merge` check a set before trusting it. No scheduler is
//! known here: a Kubernetes Indexed Job or a Slurm array (deploy/) passes the
//! work unit as `--tile I/N` or `--seed`.
//!
//! A tile's pixels are bit-identical to the same pixels of a whole-image
//! render with the same seed: random numbers are keyed on the global pixel
//! and sample index, and the wavefront sums radiance in fixed point
//! (queue.glsl: radiance_add), so neither the batch nor the scheduling of a
//! pass changes a bit.

use crate::error::{Error, Result};
use crate::film::Film;
use crate::scene::Scene;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Tile `index` of `count` row bands (`--tile I/N`): rows
/// [index H / N, (index + 1) H / N).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tile {
    pub index: u32,
    pub count: u32,
}

impl Tile {
    /// Parses "I/N" (0 <= I < N).
    pub fn parse(s: &str) -> Result<Tile> {
        let bad = || {
            Error::Invalid(format!(
                "--tile {s} (expected I/N with 0 <= I < N, e.g. 3/16)"
            ))
        };
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: u32 = i.trim().parse().map_err(|_| bad())?;
        let count: u32 = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Tile { index, count })
    }

    /// (first row, rows) of this tile in an image `height` rows high.
    pub fn rows(&self, height: u32) -> (u32, u32) {
        let at = |k: u32| (k as u64 * height as u64 / self.count as u64) as u32;
        (at(self.index), at(self.index + 1) - at(self.index))
    }
}

/// How an EXR's pixels were made: what `vkwave merge` compares.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RenderMeta {
    /// The whole image's size.
    pub width: u32,
    pub height: u32,
    /// This file's rows.
    pub first_row: u32,
    pub rows: u32,
    pub tile: Tile,
    pub seed: u32,
    /// Samples per pixel: the fewest and the most any pixel of the file
    /// took (equal unless adaptive sampling or a time limit varied them).
    pub spp_min: u32,
    pub spp_max: u32,
    /// A hash of the scene and of every option that changes the pixels
    /// but the seed and spp (render_key).
    pub key: String,
    /// The seeds averaged into this file (`merge --average`), or the seed.
    pub seeds: Vec<u32>,
}

/// FNV-1a (64-bit), the crate's content hash (render keys, radiosity mesh
/// fingerprints, the refit check's images); also a fmt::Write, so large
/// scenes hash without a string.
pub(crate) struct Fnv(pub(crate) u64);

impl Fnv {
    pub(crate) fn new() -> Fnv {
        Fnv(0xcbf29ce484222325)
    }

    pub(crate) fn bytes(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x100000001b3);
        }
    }

    pub(crate) fn floats(&mut self, v: &[f32]) {
        for x in v {
            self.bytes(&x.to_bits().to_le_bytes());
        }
    }
}

impl std::fmt::Write for Fnv {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        self.bytes(s.as_bytes());
        Ok(())
    }
}

/// The key two renders must share for their pixels to be merged: the
/// scene (geometry, materials, lights, camera, background) and `options`
/// (integrator, architecture, depth, ...: what the caller says changes
/// pixels, the seed and spp excepted), hashed.
pub fn render_key(scene: &Scene, options: &str) -> String {
    let mut h = Fnv::new();
    for t in &scene.triangles {
        for v in t.p.iter().chain(&t.n) {
            h.floats(&v.to_array());
        }
        for v in &t.uv {
            h.floats(&v.to_array());
        }
        h.bytes(&t.material.to_le_bytes());
    }
    let _ = write!(
        h,
        "{:?}{:?}{:?}{:?}{:?}{:?}{:?}{:?}{:?}",
        scene.instancing,
        scene.spheres,
        scene.shapes,
        scene.planes,
        scene.materials,
        scene.lights,
        scene.camera,
        scene.lens,
        scene.background
    );
    for img in &scene.images {
        let _ = write!(h, "{}x{}", img.width, img.height);
        h.bytes(&img.rgba8);
    }
    let _ = write!(h, "|{options}");
    format!("{:016x}", h.0)
}

const PREFIX: &str = "vkwave.";

/// Writes rows `meta.first_row ..` of `film` (`meta.rows` of them) as a
/// linear RGB EXR whose data window is those rows and whose display window
/// is the whole image (a viewer shows a tile in its place), with `meta` as
/// `vkwave.*` attributes. Written beside and renamed.
pub fn write_exr(path: &Path, film: &Film, meta: &RenderMeta) -> Result<()> {
    use exr::meta::attribute::{AttributeValue, IntegerBounds, Text};
    use exr::prelude::*;
    let (w, first, rows) = (
        film.width as usize,
        meta.first_row as usize,
        meta.rows as usize,
    );
    let pixels = &film.pixels[first * w..(first + rows) * w];
    let mut attrs = LayerAttributes::named("vkwave");
    attrs.layer_position = Vec2(0, meta.first_row as i32);
    let text = |s: String| AttributeValue::Text(Text::from(s.as_str()));
    for (k, v) in [
        (
            "tile",
            text(format!("{}/{}", meta.tile.index, meta.tile.count)),
        ),
        ("key", text(meta.key.clone())),
        (
            "seeds",
            text(
                meta.seeds
                    .iter()
                    .map(|s| s.to_string())
                    .collect::<Vec<_>>()
                    .join(","),
            ),
        ),
        ("seed", AttributeValue::I32(meta.seed as i32)),
        ("spp_min", AttributeValue::I32(meta.spp_min as i32)),
        ("spp_max", AttributeValue::I32(meta.spp_max as i32)),
    ] {
        attrs
            .other
            .insert(Text::from(format!("{PREFIX}{k}").as_str()), v);
    }
    let layer = Layer::new(
        (w, rows),
        attrs,
        Encoding::SMALL_LOSSLESS,
        SpecificChannels::rgb(|p: Vec2<usize>| {
            let px = pixels[p.y() * w + p.x()];
            (px[0], px[1], px[2])
        }),
    );
    let mut image = Image::from_layer(layer);
    image.attributes.display_window = IntegerBounds {
        position: Vec2(0, 0),
        size: Vec2(film.width as usize, film.height as usize),
    };
    crate::film::save_atomically(path, |tmp| {
        image.write().to_file(tmp).map_err(|e| e.to_string())
    })
}

/// An EXR written by [`write_exr`]: its metadata and its rows' rgb pixels.
pub struct ExrPart {
    pub path: PathBuf,
    pub meta: RenderMeta,
    pub pixels: Vec<[f32; 3]>,
}

/// Reads an EXR that [`write_exr`] wrote; one without vkwave's metadata,
/// or with metadata that does not add up, is an error naming the file.
pub fn read_exr(path: &Path) -> Result<ExrPart> {
    use exr::meta::attribute::{AttributeValue, Text};
    let bad = |detail: String| Error::Invalid(format!("{}: {detail}", path.display()));
    if !path.exists() {
        return Err(Error::Io {
            path: path.to_path_buf(),
            source: std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"),
        });
    }
    let image = exr::prelude::read_first_rgba_layer_from_file(
        path,
        |res, _| (res.width(), vec![[0.0f32; 3]; res.width() * res.height()]),
        |(w, px), p, (r, g, b, _a): (f32, f32, f32, f32)| px[p.y() * *w + p.x()] = [r, g, b],
    )
    .map_err(|e| bad(format!("not a readable EXR ({e})")))?;
    let layer = &image.layer_data;
    let other = &layer.attributes.other;
    let get = |k: &str| other.get(&Text::from(format!("{PREFIX}{k}").as_str()));
    let int = |k: &str| -> Result<u32> {
        match get(k) {
            Some(AttributeValue::I32(v)) if *v >= 0 => Ok(*v as u32),
            _ => Err(bad(format!(
                "no vkwave.{k} attribute: not an EXR written by vkwave render"
            ))),
        }
    };
    let text = |k: &str| -> Result<String> {
        match get(k) {
            Some(AttributeValue::Text(t)) => Ok(t.to_string()),
            _ => Err(bad(format!(
                "no vkwave.{k} attribute: not an EXR written by vkwave render"
            ))),
        }
    };
    let tile = Tile::parse(&text("tile")?).map_err(|e| bad(e.to_string()))?;
    let seeds = text("seeds")?
        .split(',')
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse::<u32>()
                .map_err(|_| bad(format!("vkwave.seeds '{s}'")))
        })
        .collect::<Result<Vec<_>>>()?;
    let display = image.attributes.display_window.size;
    let position = layer.attributes.layer_position;
    let (w, px) = &layer.channel_data.pixels;
    let meta = RenderMeta {
        width: display.x() as u32,
        height: display.y() as u32,
        first_row: position.y().max(0) as u32,
        rows: (px.len() / (*w).max(1)) as u32,
        tile,
        seed: int("seed")?,
        spp_min: int("spp_min")?,
        spp_max: int("spp_max")?,
        key: text("key")?,
        seeds,
    };
    if position.x() != 0 || *w as u32 != meta.width || meta.first_row + meta.rows > meta.height {
        return Err(bad(format!(
            "its pixels ({}x{} at ({}, {})) are not whole rows of its {}x{} image",
            w,
            meta.rows,
            position.x(),
            position.y(),
            meta.width,
            meta.height
        )));
    }
    Ok(ExrPart {
        path: path.to_path_buf(),
        meta,
        pixels: px.clone(),
    })
}

/// What two parts must share to be merged; the first difference, named.
fn mismatch(a: &RenderMeta, b: &RenderMeta, seeds_too: bool) -> Option<String> {
    if (a.width, a.height) != (b.width, b.height) {
        return Some(format!(
            "image size {}x{} against {}x{}",
            b.width, b.height, a.width, a.height
        ));
    }
    if a.key != b.key {
        return Some(format!(
            "scene or render options (key {} against {})",
            b.key, a.key
        ));
    }
    if (a.spp_min, a.spp_max) != (b.spp_min, b.spp_max) {
        return Some(format!(
            "spp {}..{} against {}..{}",
            b.spp_min, b.spp_max, a.spp_min, a.spp_max
        ));
    }
    if seeds_too && a.seeds != b.seeds {
        return Some(format!("seed {:?} against {:?}", b.seeds, a.seeds));
    }
    None
}

/// Assembles tiles into the whole image. Refuses a set with a tile
/// missing, one given twice, tiles of different splits, or tiles whose
/// size, scene, options, seed or spp differ, and says which.
pub fn merge_tiles(parts: &[ExrPart]) -> Result<(Film, RenderMeta)> {
    let first = parts
        .first()
        .ok_or_else(|| Error::Invalid("vkwave merge needs at least one tile".into()))?;
    let m0 = &first.meta;
    let n = m0.tile.count;
    let mut seen: Vec<Option<&Path>> = vec![None; n as usize];
    for p in parts {
        let m = &p.meta;
        let name = p.path.display();
        if m.tile.count != n {
            return Err(Error::Invalid(format!(
                "{name} is tile {}/{}, {} is tile {}/{n}: the tiles come from different splits",
                m.tile.index,
                m.tile.count,
                first.path.display(),
                m0.tile.index
            )));
        }
        if let Some(what) = mismatch(m0, m, true) {
            return Err(Error::Invalid(format!(
                "{name} does not match {}: {what}",
                first.path.display()
            )));
        }
        if let Some(other) = seen[m.tile.index as usize] {
            return Err(Error::Invalid(format!(
                "tile {}/{n} is given twice: {} and {name}",
                m.tile.index,
                other.display()
            )));
        }
        let want = m.tile.rows(m.height);
        if (m.first_row, m.rows) != want {
            return Err(Error::Invalid(format!(
                "{name} holds rows {}..{}, but tile {}/{n} is rows {}..{}",
                m.first_row,
                m.first_row + m.rows,
                m.tile.index,
                want.0,
                want.0 + want.1
            )));
        }
        seen[m.tile.index as usize] = Some(&p.path);
    }
    let missing: Vec<String> = (0..n)
        .filter(|&i| seen[i as usize].is_none())
        .map(|i| format!("{i}/{n}"))
        .collect();
    if !missing.is_empty() {
        return Err(Error::Invalid(format!(
            "tile(s) {} missing (given {} of {n})",
            missing.join(", "),
            parts.len()
        )));
    }
    let mut film = Film::new(m0.width, m0.height);
    for p in parts {
        let at = p.meta.first_row as usize * m0.width as usize;
        for (i, px) in p.pixels.iter().enumerate() {
            film.pixels[at + i] = [px[0], px[1], px[2], p.meta.spp_min as f32];
        }
    }
    let meta = RenderMeta {
        first_row: 0,
        rows: m0.height,
        tile: Tile { index: 0, count: 1 },
        ..m0.clone()
    };
    Ok((film, meta))
}

/// Averages whole-image sample passes of the same pixels made with
/// different seeds (`merge --average`), each weighted by its spp: the
/// result is what one render with the sum of their spp gives in
/// expectation. Refuses parts that are tiles, repeat a seed, vary their spp
/// per pixel, or differ in size, scene or options.
pub fn average(parts: &[ExrPart]) -> Result<(Film, RenderMeta)> {
    let first = parts
        .first()
        .ok_or_else(|| Error::Invalid("vkwave merge --average needs at least one image".into()))?;
    let m0 = &first.meta;
    let mut seeds: Vec<u32> = Vec::new();
    for p in parts {
        let m = &p.meta;
        let name = p.path.display();
        if m.rows != m.height {
            return Err(Error::Invalid(format!(
                "{name} is tile {}/{}: --average takes whole images (merge the tiles first)",
                m.tile.index, m.tile.count
            )));
        }
        if m.spp_min != m.spp_max {
            return Err(Error::Invalid(format!(
                "{name} has {}..{} spp per pixel (adaptive sampling or --time): --average needs one spp per image",
                m.spp_min, m.spp_max
            )));
        }
        let same = RenderMeta {
            spp_min: m0.spp_min,
            spp_max: m0.spp_max,
            ..m.clone()
        };
        if let Some(what) = mismatch(m0, &same, false) {
            return Err(Error::Invalid(format!(
                "{name} does not match {}: {what}",
                first.path.display()
            )));
        }
        if let Some(s) = m.seeds.iter().find(|s| seeds.contains(s)) {
            return Err(Error::Invalid(format!(
                "{name} repeats seed {s}: passes to average need different seeds"
            )));
        }
        seeds.extend(&m.seeds);
    }
    let total: u64 = parts.iter().map(|p| p.meta.spp_min as u64).sum();
    let mut film = Film::new(m0.width, m0.height);
    for (i, out) in film.pixels.iter_mut().enumerate() {
        let mut sum = [0.0f64; 3];
        for p in parts {
            let w = p.meta.spp_min as f64;
            for (acc, x) in sum.iter_mut().zip(p.pixels[i]) {
                *acc += x as f64 * w;
            }
        }
        let t = total.max(1) as f64;
        *out = [
            (sum[0] / t) as f32,
            (sum[1] / t) as f32,
            (sum[2] / t) as f32,
            total as f32,
        ];
    }
    let meta = RenderMeta {
        spp_min: total as u32,
        spp_max: total as u32,
        seed: seeds[0],
        seeds,
        ..m0.clone()
    };
    Ok((film, meta))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiles_cover_every_row_once() {
        for h in [1u32, 7, 100, 2160] {
            for n in [1u32, 3, 16] {
                let mut next = 0;
                for i in 0..n {
                    let (first, rows) = Tile { index: i, count: n }.rows(h);
                    assert_eq!(first, next);
                    next += rows;
                }
                assert_eq!(next, h);
            }
        }
        assert!(Tile::parse("3/16").is_ok());
        for bad in ["16/16", "1", "a/2", "0/0", "-1/4"] {
            assert!(Tile::parse(bad).is_err(), "{bad}");
        }
    }
}
