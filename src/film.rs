//! The film: per-pixel mean radiance in linear float, tonemapped (clamp, ACES
//! or filmic, after an exposure in stops) to 8-bit sRGB PNG, or written as
//! linear OpenEXR; and the first-hit AOVs (albedo, shading normal, distance)
//! as EXR files for denoisers and compositors. Files are written to a
//! temporary name in the same folder and renamed into place, so a failure
//! never leaves a half-written image.

use crate::error::{Error, Result};
use glam::Vec3;
use std::path::{Path, PathBuf};

/// How linear radiance becomes display values in a PNG.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Tonemap {
    /// Clip at 1 (exact for values in range).
    #[default]
    Clamp,
    /// The ACES filmic curve (Narkowicz's fit of the RRT + ODT).
    Aces,
    /// Hable's "Uncharted 2" filmic curve, white point 11.2.
    Filmic,
}

/// Tonemapping of a PNG: `exposure` in stops (radiance times 2^exposure),
/// then the curve, then the sRGB transfer function.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Display {
    pub tonemap: Tonemap,
    pub exposure: f32,
}

fn hable(x: f32) -> f32 {
    let (a, b, c, d, e, f) = (0.15, 0.50, 0.10, 0.20, 0.02, 0.30);
    ((x * (a * x + c * b) + d * e) / (x * (a * x + b) + d * f)) - e / f
}

impl Display {
    /// Display value in [0, 1] (before sRGB encoding) of linear value x.
    pub fn map(&self, x: f32) -> f32 {
        let x = (x * self.exposure.exp2()).max(0.0);
        let y = match self.tonemap {
            Tonemap::Clamp => x,
            Tonemap::Aces => (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14),
            Tonemap::Filmic => hable(2.0 * x) / hable(11.2),
        };
        y.clamp(0.0, 1.0)
    }
}

/// Arbitrary output values, per pixel (row-major, top row first), averaged
/// over the pixel's samples. They describe each sample's guide vertex: the
/// camera ray's hit, or, past perfect mirrors (and, for the path tracer,
/// smooth glass), the first surface the chain of them shows
/// (shaders/common/integrator.glsl: record_aov).
#[derive(Clone, Debug)]
pub struct Aovs {
    /// Base colour at the guide vertex times the specular chain's weight
    /// (0 where camera rays miss).
    pub albedo: Vec<[f32; 3]>,
    /// World-space shading normal at the guide vertex, facing its ray.
    pub normal: Vec<[f32; 3]>,
    /// Length of the ray segment that reached the guide vertex (for a camera
    /// hit: the distance from the camera; infinity when no sample had one).
    pub depth: Vec<f32>,
    /// Mean of the samples' radiance luminance and of its square.
    pub moments: Vec<[f32; 2]>,
    /// Fraction of the samples that had a guide vertex (1 - misses).
    pub coverage: Vec<f32>,
    /// Fraction of the samples whose guide vertex emits light.
    pub emitter: Vec<f32>,
}

impl Aovs {
    /// `n` pixels of nothing hit.
    pub fn new(n: usize) -> Aovs {
        Aovs {
            albedo: vec![[0.0; 3]; n],
            normal: vec![[0.0; 3]; n],
            depth: vec![f32::INFINITY; n],
            moments: vec![[0.0; 2]; n],
            coverage: vec![0.0; n],
            emitter: vec![0.0; n],
        }
    }

    /// The per-sample variance of pixel i's luminance (unbiased, from the
    /// moments of `samples` samples; 0 for one sample).
    pub fn variance(&self, i: usize, samples: f32) -> f32 {
        let [m1, m2] = self.moments[i];
        if samples < 2.0 {
            return 0.0;
        }
        ((m2 - m1 * m1) * samples / (samples - 1.0)).max(0.0)
    }
}

#[derive(Clone, Debug)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    /// Row-major, top row first: mean linear rgb radiance; w = samples taken.
    pub pixels: Vec<[f32; 4]>,
}

/// Linear to sRGB transfer function.
pub fn srgb_encode(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

impl Film {
    pub fn new(width: u32, height: u32) -> Film {
        Film {
            width,
            height,
            pixels: vec![[0.0; 4]; width as usize * height as usize],
        }
    }

    pub fn radiance(&self, x: u32, y: u32) -> Vec3 {
        let p = self.pixels[(y * self.width + x) as usize];
        Vec3::new(p[0], p[1], p[2])
    }

    /// Mean radiance over all pixels.
    pub fn mean(&self) -> Vec3 {
        let sum: Vec3 = self
            .pixels
            .iter()
            .map(|p| Vec3::new(p[0], p[1], p[2]))
            .sum();
        sum / self.pixels.len().max(1) as f32
    }

    /// 8-bit sRGB, clamped (exposure 0).
    pub fn to_srgb8(&self) -> Vec<u8> {
        self.to_srgb8_with(&Display::default())
    }

    /// 8-bit sRGB through `display`'s exposure and tonemapper.
    pub fn to_srgb8_with(&self, display: &Display) -> Vec<u8> {
        self.pixels
            .iter()
            .flat_map(|p| {
                [0, 1, 2]
                    .map(|c| (srgb_encode(display.map(p[c])) * 255.0 + 0.5).clamp(0.0, 255.0) as u8)
            })
            .collect()
    }

    /// Checks, before any work, that `path` names a `.png` or `.exr` file in an
    /// existing folder.
    pub fn check_output_path(path: &Path) -> Result<image::ImageFormat> {
        let img_err = |detail: String| Error::Image {
            path: path.to_path_buf(),
            detail,
        };
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_lowercase)
            .unwrap_or_default();
        let format = match ext.as_str() {
            "png" => image::ImageFormat::Png,
            "exr" => image::ImageFormat::OpenExr,
            other => {
                return Err(img_err(format!(
                    "unknown output format '.{other}' (use .png or .exr)"
                )))
            }
        };
        let dir = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        if !dir.is_dir() {
            return Err(img_err(format!("folder {} does not exist", dir.display())));
        }
        if path.file_name().is_none() {
            return Err(img_err("no file name".into()));
        }
        Ok(format)
    }

    /// Writes `.png` (sRGB, clamped) or `.exr` (linear float), chosen by the
    /// extension.
    pub fn write(&self, path: &Path) -> Result<()> {
        self.write_with(path, &Display::default())
    }

    /// Writes `.png` (tonemapped by `display`, sRGB) or `.exr` (linear float,
    /// `display` ignored), chosen by the extension.
    pub fn write_with(&self, path: &Path, display: &Display) -> Result<()> {
        let format = Film::check_output_path(path)?;
        match format {
            image::ImageFormat::Png => save_atomically(path, |tmp| {
                image::RgbImage::from_raw(self.width, self.height, self.to_srgb8_with(display))
                    .ok_or_else(|| "image size mismatch".to_string())?
                    .save_with_format(tmp, format)
                    .map_err(|e| e.to_string())
            }),
            _ => {
                let data: Vec<[f32; 3]> = self.pixels.iter().map(|p| [p[0], p[1], p[2]]).collect();
                write_exr_rgb(path, self.width, self.height, &data)
            }
        }
    }

    /// The paths `write_aovs` writes next to `path`: `<stem>.albedo.exr`,
    /// `<stem>.normal.exr`, `<stem>.depth.exr` and `<stem>.moments.exr`
    /// (mean sample luminance, mean squared luminance, emitter fraction: what
    /// the denoisers estimate noise from and keep raw).
    pub fn aov_paths(path: &Path) -> [PathBuf; 4] {
        ["albedo.exr", "normal.exr", "depth.exr", "moments.exr"].map(|k| beside(path, k))
    }

    /// Samples each pixel took (the film's fourth channel): the spp map of
    /// an adaptive render.
    pub fn spp_map(&self) -> Vec<u32> {
        self.pixels.iter().map(|p| p[3] as u32).collect()
    }

    /// Mean samples per pixel over the film (0 for an empty film).
    pub fn mean_spp(&self) -> f64 {
        let total: f64 = self.pixels.iter().map(|p| p[3] as f64).sum();
        total / self.pixels.len().max(1) as f64
    }

    /// Writes the spp map as `<stem>.spp.exr` next to `path` (spp_path).
    pub fn write_spp(&self, path: &Path) -> Result<PathBuf> {
        let out = spp_path(path);
        let data: Vec<[f32; 3]> = self.pixels.iter().map(|p| [p[3]; 3]).collect();
        write_exr_rgb(&out, self.width, self.height, &data)?;
        Ok(out)
    }

    /// Writes the AOVs as linear EXR files next to `path` (see `aov_paths`);
    /// depth is written to all three channels.
    pub fn write_aovs(&self, aovs: &Aovs, path: &Path) -> Result<()> {
        let [albedo, normal, depth, moments] = Film::aov_paths(path);
        write_exr_rgb(&albedo, self.width, self.height, &aovs.albedo)?;
        write_exr_rgb(&normal, self.width, self.height, &aovs.normal)?;
        let d: Vec<[f32; 3]> = aovs.depth.iter().map(|&z| [z; 3]).collect();
        write_exr_rgb(&depth, self.width, self.height, &d)?;
        let m: Vec<[f32; 3]> = (aovs.moments.iter().zip(&aovs.emitter))
            .map(|(m, &e)| [m[0], m[1], e])
            .collect();
        write_exr_rgb(&moments, self.width, self.height, &m)
    }
}

/// Where `--keep-noisy` writes the raw image of a denoised render:
/// `<stem>.noisy.exr` next to `path`.
pub fn noisy_path(path: &Path) -> PathBuf {
    beside(path, "noisy.exr")
}

/// Where `--adaptive` writes the spp map (samples each pixel took, in all
/// three channels): `<stem>.spp.exr` next to `path`.
pub fn spp_path(path: &Path) -> PathBuf {
    beside(path, "spp.exr")
}

/// The traversal-cost heatmap's files next to `path`: `<stem>.cost.exr` and
/// `<stem>.cost.png`.
pub fn cost_paths(path: &Path) -> [PathBuf; 2] {
    ["cost.exr", "cost.png"].map(|k| beside(path, k))
}

/// `<stem>.<suffix>` in `path`'s folder.
fn beside(path: &Path, suffix: &str) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "render".into());
    path.parent()
        .unwrap_or(Path::new(""))
        .join(format!("{stem}.{suffix}"))
}

/// A false-colour ramp for t in [0, 1]: black, blue, magenta, orange, yellow,
/// white (perceptually ordered, like the usual heat maps).
pub fn false_colour(t: f32) -> [u8; 3] {
    const STOPS: [[f32; 3]; 6] = [
        [0.0, 0.0, 0.0],
        [0.1, 0.1, 0.6],
        [0.7, 0.1, 0.6],
        [1.0, 0.5, 0.1],
        [1.0, 0.9, 0.2],
        [1.0, 1.0, 1.0],
    ];
    let x = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f32;
    let i = (x as usize).min(STOPS.len() - 2);
    let f = x - i as f32;
    std::array::from_fn(|c| ((STOPS[i][c] * (1.0 - f) + STOPS[i + 1][c] * f) * 255.0).round() as u8)
}

/// The traversal-cost heatmap as 8-bit RGB: nodes + primitives per pixel in
/// false colour, white at the image's 99th percentile (so a few extreme
/// pixels do not darken the rest); and that scale.
pub fn cost_rgb8(cost: &[crate::accel::TraceCost]) -> (Vec<u8>, u32) {
    let mut sums: Vec<u32> = cost.iter().map(|c| c.nodes + c.prims).collect();
    sums.sort_unstable();
    let max = sums.get(sums.len() * 99 / 100).copied().unwrap_or(0).max(1);
    let rgb = cost
        .iter()
        .flat_map(|c| false_colour((c.nodes + c.prims) as f32 / max as f32))
        .collect();
    (rgb, max)
}

/// Writes the traversal-cost heatmap of one ray per pixel (see
/// `cost_paths`): the EXR holds nodes fetched (r), primitives tested (g) and
/// their sum (b) per pixel; the PNG shows nodes + primitives in false colour,
/// white at the image's 99th percentile (so a few extreme pixels do not
/// darken the rest). Returns that scale.
pub fn write_cost(
    path: &Path,
    width: u32,
    height: u32,
    cost: &[crate::accel::TraceCost],
) -> Result<u32> {
    let [exr, png] = cost_paths(path);
    let data: Vec<[f32; 3]> = cost
        .iter()
        .map(|c| [c.nodes as f32, c.prims as f32, (c.nodes + c.prims) as f32])
        .collect();
    write_exr_rgb(&exr, width, height, &data)?;
    let (rgb, max) = cost_rgb8(cost);
    save_atomically(&png, |tmp| {
        image::RgbImage::from_raw(width, height, rgb)
            .ok_or_else(|| "image size mismatch".to_string())?
            .save_with_format(tmp, image::ImageFormat::Png)
            .map_err(|e| e.to_string())
    })?;
    Ok(max)
}

fn write_exr_rgb(path: &Path, width: u32, height: u32, data: &[[f32; 3]]) -> Result<()> {
    let format = Film::check_output_path(path)?;
    save_atomically(path, |tmp| {
        let flat: Vec<f32> = data.iter().flatten().copied().collect();
        image::Rgb32FImage::from_raw(width, height, flat)
            .ok_or_else(|| "image size mismatch".to_string())?
            .save_with_format(tmp, format)
            .map_err(|e| e.to_string())
    })
}

/// Runs `save` on a temporary file in `path`'s folder and renames it into
/// place; on any failure the temporary file is removed and nothing is left.
pub(crate) fn save_atomically(
    path: &Path,
    save: impl FnOnce(&Path) -> std::result::Result<(), String>,
) -> Result<()> {
    let img_err = |detail: String| Error::Image {
        path: path.to_path_buf(),
        detail,
    };
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let file_name = path
        .file_name()
        .ok_or_else(|| img_err("no file name".into()))?
        .to_string_lossy()
        .into_owned();
    let tmp: PathBuf = dir.join(format!(".{file_name}.{}.tmp", std::process::id()));
    if let Err(e) = save(&tmp) {
        let _ = std::fs::remove_file(&tmp);
        return Err(img_err(e));
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        img_err(e.to_string())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tonemappers_map_zero_to_zero_and_are_monotonic_and_bounded() {
        for tonemap in [Tonemap::Clamp, Tonemap::Aces, Tonemap::Filmic] {
            let d = Display {
                tonemap,
                exposure: 0.0,
            };
            assert!(d.map(0.0).abs() < 1e-6, "{tonemap:?}(0)");
            let mut prev = 0.0;
            for i in 1..200 {
                let y = d.map(i as f32 * 0.1);
                assert!(
                    y >= prev - 1e-6 && y <= 1.0,
                    "{tonemap:?} at {}",
                    i as f32 * 0.1
                );
                prev = y;
            }
        }
        // Filmic reaches white at its white point; ACES compresses highlights.
        let filmic = Display {
            tonemap: Tonemap::Filmic,
            exposure: 0.0,
        };
        assert!((filmic.map(11.2 / 2.0) - 1.0).abs() < 1e-4);
        let aces = Display {
            tonemap: Tonemap::Aces,
            exposure: 0.0,
        };
        assert!(aces.map(0.5) < 0.7 && aces.map(4.0) > 0.95);
        // One stop doubles the radiance before the curve.
        let up = Display {
            tonemap: Tonemap::Clamp,
            exposure: 1.0,
        };
        assert!((up.map(0.25) - 0.5).abs() < 1e-6);
    }
}
