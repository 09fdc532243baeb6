//! The film: per-pixel mean radiance in linear float, tonemapped to 8-bit sRGB
//! PNG or written as linear OpenEXR. Files are written to a temporary name in
//! the same folder and renamed into place, so a failure never leaves a
//! half-written image.

use crate::error::{Error, Result};
use glam::Vec3;
use std::path::{Path, PathBuf};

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

    /// 8-bit sRGB, clamped (exposure 1).
    pub fn to_srgb8(&self) -> Vec<u8> {
        self.pixels
            .iter()
            .flat_map(|p| {
                [0, 1, 2].map(|c| (srgb_encode(p[c]) * 255.0 + 0.5).clamp(0.0, 255.0) as u8)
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

    /// Writes `.png` (tonemapped sRGB) or `.exr` (linear float), chosen by the
    /// extension.
    pub fn write(&self, path: &Path) -> Result<()> {
        let format = Film::check_output_path(path)?;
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
        let result = match format {
            image::ImageFormat::Png => {
                image::RgbImage::from_raw(self.width, self.height, self.to_srgb8())
                    .ok_or_else(|| img_err("image size mismatch".into()))?
                    .save_with_format(&tmp, format)
            }
            _ => {
                let data: Vec<f32> = self
                    .pixels
                    .iter()
                    .flat_map(|p| [p[0], p[1], p[2]])
                    .collect();
                image::Rgb32FImage::from_raw(self.width, self.height, data)
                    .ok_or_else(|| img_err("image size mismatch".into()))?
                    .save_with_format(&tmp, format)
            }
        };
        if let Err(e) = result {
            let _ = std::fs::remove_file(&tmp);
            return Err(img_err(e.to_string()));
        }
        std::fs::rename(&tmp, path).map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            img_err(e.to_string())
        })
    }
}
