//! The CPU twin of `shaders/common/spectral.glsl`: the wavelength a path
//! refracted by a dispersive dielectric takes, its RGB sensor weight and
//! the IOR at it (KHR_materials_dispersion). The tests check the weights'
//! normalisation, which the shader's constants rest on; tests/path.rs
//! checks the shader against the geometry these give.

use glam::Vec3;

/// The range a path's wavelength is drawn from, uniformly (nm).
pub const MIN_NM: f32 = 380.0;
pub const RANGE_NM: f32 = 400.0;

/// The mean over the range of each linear sRGB colour matching function's
/// positive part (spectral.glsl divides by them).
const CHANNEL_MEANS: [f32; 3] = [0.440_456_67, 0.288_466_2, 0.273_240_4];

fn lobe(l: f32, mu: f32, below: f32, above: f32) -> f32 {
    let t = (l - mu) / if l < mu { below } else { above };
    (-0.5 * t * t).exp()
}

/// The CIE 1931 2-degree colour matching functions (Wyman, Sloan and
/// Shirley's multi-lobe fit).
pub fn cie_xyz(l: f32) -> Vec3 {
    Vec3::new(
        1.056 * lobe(l, 599.8, 37.9, 31.0) + 0.362 * lobe(l, 442.0, 16.0, 26.7)
            - 0.065 * lobe(l, 501.1, 20.4, 26.2),
        0.821 * lobe(l, 568.8, 46.9, 40.5) + 0.286 * lobe(l, 530.9, 16.3, 31.1),
        1.217 * lobe(l, 437.0, 11.8, 36.0) + 0.681 * lobe(l, 459.0, 26.0, 13.8),
    )
}

/// Each RGB channel's weight of wavelength `l` (nm) drawn uniformly over
/// the range: expected value 1 per channel.
pub fn wavelength_weight(l: f32) -> Vec3 {
    let c = cie_xyz(l);
    let rgb = Vec3::new(
        3.2406 * c.x - 1.5372 * c.y - 0.4986 * c.z,
        -0.9689 * c.x + 1.8758 * c.y + 0.0415 * c.z,
        0.0557 * c.x - 0.2040 * c.y + 1.0570 * c.z,
    );
    rgb.max(Vec3::ZERO) / Vec3::from_array(CHANNEL_MEANS)
}

/// KHR_materials_dispersion's IOR at `l` nm for IOR `ior` at 587.6 nm and
/// `dispersion` = 20 / the Abbe number.
pub fn dispersive_ior(ior: f32, dispersion: f32, l: f32) -> f32 {
    ior + (ior - 1.0) * (dispersion / 20.0) * (523_655.0 / (l * l) - 1.5168)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_channel_weighs_one_on_average_and_white_stays_white() {
        let n = 200_000;
        let mut sum = [0f64; 3];
        for i in 0..n {
            let w = wavelength_weight(MIN_NM + RANGE_NM * (i as f32 + 0.5) / n as f32);
            for (s, w) in sum.iter_mut().zip(w.to_array()) {
                *s += w as f64;
            }
        }
        let mean = sum.map(|s| s / n as f64);
        assert!(mean.iter().all(|m| (m - 1.0).abs() < 1e-4), "{mean:?}");
        // Short wavelengths are blue, long ones red.
        let (blue, red) = (wavelength_weight(450.0), wavelength_weight(640.0));
        assert!(
            blue.z > 3.0 * blue.x && red.x > 10.0 * red.z,
            "{blue} {red}"
        );
        assert!(wavelength_weight(MIN_NM).max_element() < 0.05);
    }

    #[test]
    fn the_ior_is_ior_at_the_d_line_and_falls_with_wavelength() {
        assert!((dispersive_ior(1.5, 0.4, 587.6) - 1.5).abs() < 1e-4);
        // V_d = 50 (dispersion 0.4): n_F - n_C = (n_d - 1) / V_d.
        let (f, c) = (
            dispersive_ior(1.5, 0.4, 486.1),
            dispersive_ior(1.5, 0.4, 656.3),
        );
        assert!((f - c - 0.5 / 50.0).abs() < 2e-4, "{f} {c}");
        assert_eq!(dispersive_ior(1.5, 0.0, 400.0), 1.5);
    }
}
