//! Environment maps: an equirectangular (latitude-longitude) image of the
//! radiance arriving from every direction, loaded from Radiance HDR or
//! OpenEXR, with the 2-D distribution the path tracer samples it by
//! (luminance x sin(theta) per texel, a marginal CDF over rows and a
//! conditional CDF per row, as in pbrt's infinite area light).
//!
//! Mapping (y up, as glTF): texel column u in [0, 1) is the azimuth with
//! u = 0.5 looking down -z, row v in [0, 1] the polar angle from +y:
//! d = (sin(theta) sin(phi), cos(theta), -sin(theta) cos(phi)),
//! theta = pi v, phi = 2 pi (u - 0.5). shaders/common/env.glsl is the twin.

use crate::error::{Error, Result};
use glam::Vec3;
use std::f32::consts::PI;
use std::path::Path;

#[derive(Clone, Debug)]
pub struct EnvMap {
    pub width: u32,
    pub height: u32,
    /// Row-major, top row (+y) first, linear rgb radiance.
    pub texels: Vec<[f32; 4]>,
}

/// The sampling distribution of an EnvMap, in the layout the GPU reads
/// (binding EnvDist): marginal CDF over rows (height + 1 values), the
/// conditional CDF of each row (height x (width + 1)), then the density of
/// each texel on the unit square (width x height).
#[derive(Clone, Debug)]
pub struct EnvDistribution {
    pub data: Vec<f32>,
}

/// Relative floor on texel weights: every direction keeps a density > 0, so
/// bilinear radiance next to a black texel is still reachable by sampling.
const WEIGHT_FLOOR: f32 = 1e-4;

fn luminance(c: [f32; 4]) -> f32 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

impl EnvMap {
    /// Loads `.hdr` or `.exr`; refuses non-finite or negative texels, naming
    /// the first.
    pub fn load(path: &Path) -> Result<EnvMap> {
        let err = |detail: String| Error::Image {
            path: path.to_path_buf(),
            detail,
        };
        let img = image::open(path)
            .map_err(|e| err(format!("cannot read the environment map: {e}")))?
            .to_rgb32f();
        let (width, height) = img.dimensions();
        let texels: Vec<[f32; 4]> = img.pixels().map(|p| [p[0], p[1], p[2], 0.0]).collect();
        let env = EnvMap {
            width,
            height,
            texels,
        };
        env.validate().map_err(err)?;
        Ok(env)
    }

    pub fn validate(&self) -> std::result::Result<(), String> {
        if self.width == 0 || self.height == 0 {
            return Err("the environment map is empty".into());
        }
        if self.texels.len() != (self.width * self.height) as usize {
            return Err("texel count does not match the size".into());
        }
        if let Some(i) = self
            .texels
            .iter()
            .position(|t| t[..3].iter().any(|c| !c.is_finite() || *c < 0.0))
        {
            return Err(format!(
                "texel ({}, {}) is {:?}: radiance must be finite and >= 0",
                i as u32 % self.width,
                i as u32 / self.width,
                &self.texels[i][..3]
            ));
        }
        Ok(())
    }

    /// A map of `width` x `height` texels from `f(direction at texel centre)`.
    pub fn from_fn(width: u32, height: u32, f: impl Fn(Vec3) -> Vec3) -> EnvMap {
        let mut texels = Vec::with_capacity((width * height) as usize);
        for y in 0..height {
            for x in 0..width {
                let u = (x as f32 + 0.5) / width as f32;
                let v = (y as f32 + 0.5) / height as f32;
                let c = f(direction(u, v));
                texels.push([c.x, c.y, c.z, 0.0]);
            }
        }
        EnvMap {
            width,
            height,
            texels,
        }
    }

    /// A clear-day map for tests and previews: uniform `sky` radiance above
    /// the horizon, black below, plus a disc sun of radiance `sun` around
    /// unit direction `sun_dir`, of angular radius acos(`sun_cos`).
    pub fn sun_and_sky(
        width: u32,
        height: u32,
        sky: Vec3,
        sun_dir: Vec3,
        sun_cos: f32,
        sun: Vec3,
    ) -> EnvMap {
        EnvMap::from_fn(width, height, |d| {
            let above = if d.y > 0.0 { sky } else { Vec3::ZERO };
            if d.dot(sun_dir) > sun_cos {
                above + sun
            } else {
                above
            }
        })
    }

    /// The built-in neutral "studio" environment for scenes that bring no
    /// light of their own (most downloadable glTF models): a grey gradient
    /// from a dim floor (0.1) to a brighter ceiling (0.5), a large soft key
    /// light up and to the front-left (radiance 10, 30 degrees across, smooth
    /// falloff) and a weaker fill from the right (2, 40 degrees). A white
    /// Lambertian surface facing up or towards the key reflects about 0.85,
    /// one facing away from it about 0.3 (quadrature): a typical PBR model
    /// reads well at exposure 0, with its shape shown by the key.
    pub fn studio() -> EnvMap {
        let key = Vec3::new(-0.45, 0.75, 0.5).normalize();
        let fill = Vec3::new(0.8, 0.3, 0.3).normalize();
        let soft = |d: Vec3, axis: Vec3, cos_edge: f32| {
            let c = d.dot(axis);
            ((c - cos_edge) / (1.0 - cos_edge))
                .clamp(0.0, 1.0)
                .powf(0.5)
        };
        EnvMap::from_fn(256, 128, |d| {
            let t = (d.y * 0.5 + 0.5).clamp(0.0, 1.0);
            let base = 0.1 + (0.5 - 0.1) * t * t * (3.0 - 2.0 * t);
            let lum = base
                + 10.0 * soft(d, key, 15f32.to_radians().cos())
                + 2.0 * soft(d, fill, 20f32.to_radians().cos());
            Vec3::splat(lum)
        })
    }

    /// Irradiance on a surface facing +y: the integral of radiance x cos(theta)
    /// over the upper hemisphere, by midpoint quadrature on an `n` x `2n`
    /// (theta, phi) grid, summed in f64.
    pub fn irradiance_up(&self, n: usize) -> Vec3 {
        let dt = std::f64::consts::FRAC_PI_2 / n as f64;
        let dp = std::f64::consts::PI / n as f64;
        let mut sum = glam::DVec3::ZERO;
        for i in 0..n {
            let theta = (i as f64 + 0.5) * dt;
            for j in 0..2 * n {
                let phi = (j as f64 + 0.5) * dp;
                let d = Vec3::new(
                    (theta.sin() * phi.cos()) as f32,
                    theta.cos() as f32,
                    (theta.sin() * phi.sin()) as f32,
                );
                sum += self.radiance(d).as_dvec3() * (theta.cos() * theta.sin() * dt * dp);
            }
        }
        sum.as_vec3()
    }

    /// Radiance towards direction `d` (unit), bilinear between texel centres
    /// (wrapping in u, clamped in v), as env.glsl computes it.
    pub fn radiance(&self, d: Vec3) -> Vec3 {
        let (u, v) = uv(d);
        let x = u * self.width as f32 - 0.5;
        let y = (v * self.height as f32 - 0.5).clamp(0.0, (self.height - 1) as f32);
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let w = self.width as i64;
        let texel = |xi: i64, yi: i64| {
            let xi = xi.rem_euclid(w) as u32;
            let yi = (yi.max(0) as u32).min(self.height - 1);
            let t = self.texels[(yi * self.width + xi) as usize];
            Vec3::new(t[0], t[1], t[2])
        };
        let (x0, y0) = (x0 as i64, y0 as i64);
        let top = texel(x0, y0).lerp(texel(x0 + 1, y0), fx);
        let bottom = texel(x0, y0 + 1).lerp(texel(x0 + 1, y0 + 1), fx);
        top.lerp(bottom, fy)
    }

    pub fn distribution(&self) -> EnvDistribution {
        let (w, h) = (self.width as usize, self.height as usize);
        let mean_lum = self.texels.iter().map(|&t| luminance(t)).sum::<f32>() / (w * h) as f32;
        let floor = WEIGHT_FLOOR * mean_lum.max(1e-12);
        // Radiance is bilinear between texel centres, so over texel (x, y)'s
        // area it mixes the 3 x 3 texels around it: weighting by their maximum
        // keeps radiance / pdf bounded (no fireflies beside a sharp sun).
        let lum: Vec<f32> = self.texels.iter().map(|&t| luminance(t)).collect();
        let mut weights = vec![0f32; w * h];
        for y in 0..h {
            let sin_theta = (PI * (y as f32 + 0.5) / h as f32).sin();
            for x in 0..w {
                let mut m = 0f32;
                for dy in -1i64..=1 {
                    let yy = (y as i64 + dy).clamp(0, h as i64 - 1) as usize;
                    for dx in -1i64..=1 {
                        let xx = (x as i64 + dx).rem_euclid(w as i64) as usize;
                        m = m.max(lum[yy * w + xx]);
                    }
                }
                weights[y * w + x] = (m + floor) * sin_theta;
            }
        }
        let total: f64 = weights.iter().map(|&x| x as f64).sum();
        let mean = (total / (w * h) as f64) as f32;
        let mut marginal = Vec::with_capacity(h + 1);
        let mut conditional = Vec::with_capacity(h * (w + 1));
        marginal.push(0.0f32);
        let mut acc = 0f64;
        for y in 0..h {
            let row = &weights[y * w..(y + 1) * w];
            let row_sum: f64 = row.iter().map(|&x| x as f64).sum();
            acc += row_sum;
            marginal.push((acc / total) as f32);
            let mut racc = 0f64;
            conditional.push(0.0);
            for &x in row {
                racc += x as f64;
                conditional.push((racc / row_sum) as f32);
            }
            *conditional.last_mut().unwrap() = 1.0;
        }
        *marginal.last_mut().unwrap() = 1.0;
        let mut data = marginal;
        data.extend(conditional);
        data.extend(weights.iter().map(|&x| x / mean));
        EnvDistribution { data }
    }
}

impl EnvDistribution {
    /// The CPU twin of env.glsl's env_sample: a direction for u in [0,1)^2
    /// and its solid-angle density.
    pub fn sample(&self, width: u32, height: u32, u: [f32; 2]) -> (Vec3, f32) {
        let (w, h) = (width as usize, height as usize);
        let find = |base: usize, n: usize, x: f32| {
            let (mut lo, mut hi) = (0usize, n - 1);
            while lo < hi {
                let mid = (lo + hi).div_ceil(2);
                if self.data[base + mid] <= x {
                    lo = mid;
                } else {
                    hi = mid - 1;
                }
            }
            lo
        };
        let row = find(0, h, u[0]);
        let (c0, c1) = (self.data[row], self.data[row + 1]);
        let v = (row as f32 + ((u[0] - c0) / (c1 - c0).max(1e-30)).clamp(0.0, 1.0)) / h as f32;
        let cbase = h + 1 + row * (w + 1);
        let col = find(cbase, w, u[1]);
        let (d0, d1) = (self.data[cbase + col], self.data[cbase + col + 1]);
        let uu = (col as f32 + ((u[1] - d0) / (d1 - d0).max(1e-30)).clamp(0.0, 1.0)) / w as f32;
        let density = self.data[h + 1 + h * (w + 1) + row * w + col];
        let sin_theta = (PI * v).sin();
        let pdf = if sin_theta > 1e-7 {
            density / (2.0 * PI * PI * sin_theta)
        } else {
            0.0
        };
        (direction(uu, v), pdf)
    }
}

/// (u, v) of unit direction d.
pub fn uv(d: Vec3) -> (f32, f32) {
    let u = 0.5 + d.x.atan2(-d.z) / (2.0 * PI);
    let v = d.y.clamp(-1.0, 1.0).acos() / PI;
    (u.rem_euclid(1.0), v)
}

/// Unit direction of (u, v).
pub fn direction(u: f32, v: f32) -> Vec3 {
    let theta = PI * v;
    let phi = 2.0 * PI * (u - 0.5);
    Vec3::new(
        theta.sin() * phi.sin(),
        theta.cos(),
        -theta.sin() * phi.cos(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uv_and_direction_are_inverse() {
        for &(u, v) in &[(0.1, 0.2), (0.5, 0.5), (0.9, 0.7), (0.25, 0.99)] {
            let (u2, v2) = uv(direction(u, v));
            assert!((u - u2).abs() < 1e-5 && (v - v2).abs() < 1e-5);
        }
        assert!((direction(0.5, 0.5) - Vec3::new(0.0, 0.0, -1.0)).length() < 1e-6);
        assert!((direction(0.3, 0.0) - Vec3::Y).length() < 1e-6);
    }

    #[test]
    fn distribution_is_normalised_and_follows_luminance() {
        let env = EnvMap::from_fn(16, 8, |d| {
            if d.y > 0.5 {
                Vec3::splat(10.0)
            } else {
                Vec3::splat(0.1)
            }
        });
        let dist = env.distribution();
        let (w, h) = (16usize, 8usize);
        assert_eq!(dist.data.len(), h + 1 + h * (w + 1) + w * h);
        let marginal = &dist.data[..h + 1];
        assert_eq!(marginal[0], 0.0);
        assert_eq!(marginal[h], 1.0);
        assert!(marginal.windows(2).all(|p| p[1] >= p[0]));
        let density = &dist.data[h + 1 + h * (w + 1)..];
        let mean: f32 = density.iter().sum::<f32>() / (w * h) as f32;
        assert!(
            (mean - 1.0).abs() < 1e-5,
            "density on the unit square averages 1"
        );
        // The bright rows near the top (theta < 60 degrees, and the row below
        // them, which bilinear filtering reaches) take nearly all samples.
        assert!(
            marginal[4] > 0.98 && marginal[2] < 0.5,
            "marginal {marginal:?}"
        );
    }

    /// Importance-sampled irradiance on an upward plane equals quadrature of
    /// the bilinear radiance (the sampler's pdf is the density it samples).
    #[test]
    fn importance_sampling_is_unbiased_for_a_sun_and_sky() {
        let env = EnvMap::sun_and_sky(
            128,
            64,
            Vec3::new(0.3, 0.5, 1.0),
            Vec3::new(0.4, 0.8, -0.3).normalize(),
            0.995,
            Vec3::new(200.0, 180.0, 150.0),
        );
        let quad = env.irradiance_up(1024);
        let dist = env.distribution();
        let m = 512;
        let mut est = glam::DVec3::ZERO;
        for i in 0..m {
            for j in 0..m {
                let u = [(i as f32 + 0.5) / m as f32, (j as f32 + 0.5) / m as f32];
                let (d, pdf) = dist.sample(128, 64, u);
                if d.y > 0.0 && pdf > 0.0 {
                    est += (env.radiance(d) * d.y / pdf).as_dvec3();
                }
            }
        }
        let est = (est / (m * m) as f64).as_vec3();

        let rel = ((est - quad) / quad).abs().max_element();
        assert!(rel < 0.005, "sampled {est} vs quadrature {quad}");
    }

    #[test]
    fn bad_texels_are_refused_with_their_position() {
        let mut env = EnvMap::from_fn(4, 2, |_| Vec3::ONE);
        env.texels[5][1] = f32::NAN;
        let e = env.validate().unwrap_err();
        assert!(e.contains("(1, 1)"), "{e}");
    }
}
