//! Image error against a reference: relative RMSE over every pixel or over a
//! mask (the pixels that do not see an emitter, where a visible light's
//! edge would otherwise dominate the figure), and SSIM of the displayed
//! luminance.

use crate::film::{srgb_encode, Film};

/// sqrt(mean((x - ref)^2)) / mean(ref) over every channel of the pixels
/// where `mask` is true (every pixel when it is None).
pub fn relative_rmse(film: &Film, reference: &[[f32; 3]], mask: Option<&[bool]>) -> f64 {
    relative_rmse_of(film, reference, mask, |x| x)
}

/// [`relative_rmse`] after Reinhard's x / (1 + x) on every channel of both
/// images: an error in display terms, where one sub-pixel highlight or
/// firefly (a glint off a tiny metal instance in the sun) adds at most
/// its pixel's share instead of deciding the whole figure.
pub fn relative_rmse_tonemapped(film: &Film, reference: &[[f32; 3]], mask: Option<&[bool]>) -> f64 {
    relative_rmse_of(film, reference, mask, |x| x / (1.0 + x.max(0.0)))
}

fn relative_rmse_of(
    film: &Film,
    reference: &[[f32; 3]],
    mask: Option<&[bool]>,
    map: impl Fn(f64) -> f64,
) -> f64 {
    let (mut se, mut sum, mut n) = (0f64, 0f64, 0f64);
    for (i, (p, r)) in film.pixels.iter().zip(reference).enumerate() {
        if mask.is_some_and(|m| !m[i]) {
            continue;
        }
        for c in 0..3 {
            let (x, y) = (map(p[c] as f64), map(r[c] as f64));
            se += (x - y) * (x - y);
            sum += y;
        }
        n += 3.0;
    }
    if n == 0.0 {
        return 0.0;
    }
    (se / n).sqrt() / (sum / n).max(1e-30)
}

/// Displayed luminance: sRGB encoding of the clamped linear value.
fn display_luma(p: [f32; 3]) -> f64 {
    let y = 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
    srgb_encode(y) as f64
}

/// Mean SSIM (Wang et al. 2004) of the displayed luminance (clamp, sRGB) in
/// 7 x 7 windows, over windows whose centre is in `mask` (all when None).
pub fn ssim(film: &Film, reference: &[[f32; 3]], mask: Option<&[bool]>) -> f64 {
    let (w, h) = (film.width as usize, film.height as usize);
    let x: Vec<f64> = film
        .pixels
        .iter()
        .map(|p| display_luma([p[0], p[1], p[2]]))
        .collect();
    let y: Vec<f64> = reference.iter().map(|&p| display_luma(p)).collect();
    let (c1, c2) = (0.01f64.powi(2), 0.03f64.powi(2));
    let r = 3usize;
    let (mut total, mut count) = (0f64, 0f64);
    for cy in r..h.saturating_sub(r) {
        for cx in r..w.saturating_sub(r) {
            if mask.is_some_and(|m| !m[cy * w + cx]) {
                continue;
            }
            let (mut sx, mut sy, mut sxx, mut syy, mut sxy) = (0f64, 0f64, 0f64, 0f64, 0f64);
            for py in cy - r..=cy + r {
                for px in cx - r..=cx + r {
                    let (a, b) = (x[py * w + px], y[py * w + px]);
                    sx += a;
                    sy += b;
                    sxx += a * a;
                    syy += b * b;
                    sxy += a * b;
                }
            }
            let n = ((2 * r + 1) * (2 * r + 1)) as f64;
            let (mx, my) = (sx / n, sy / n);
            let vx = (sxx / n - mx * mx).max(0.0);
            let vy = (syy / n - my * my).max(0.0);
            let cov = sxy / n - mx * my;
            total += ((2.0 * mx * my + c1) * (2.0 * cov + c2))
                / ((mx * mx + my * my + c1) * (vx + vy + c2));
            count += 1.0;
        }
    }
    if count == 0.0 {
        1.0
    } else {
        total / count
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 10 x 10 grey image against itself with 1% noise everywhere, then
    /// with one glint (a pixel 1000x too bright) as well: the HDR figure
    /// jumps by orders of magnitude, the tonemapped one by about the
    /// pixel's share of the image.
    #[test]
    fn one_hot_pixel_decides_the_hdr_error_but_not_the_tonemapped_one() {
        let reference = vec![[0.5f32; 3]; 100];
        let mut film = Film::new(10, 10);
        for (i, p) in film.pixels.iter_mut().enumerate() {
            let v = 0.5 * (1.0 + 0.01 * if i % 2 == 0 { 1.0 } else { -1.0 });
            *p = [v, v, v, 1.0];
        }
        let (hdr, tm) = (
            relative_rmse(&film, &reference, None),
            relative_rmse_tonemapped(&film, &reference, None),
        );
        assert!((hdr - 0.01).abs() < 1e-6, "{hdr}");
        // d/dx x / (1 + x) at 0.5 is 1 / 2.25; over the mapped mean 1 / 3.
        assert!((tm - 0.01 * 0.5 / 2.25 * 3.0).abs() < 1e-5, "{tm}");
        film.pixels[37] = [500.0, 500.0, 500.0, 1.0];
        let (hot_hdr, hot_tm) = (
            relative_rmse(&film, &reference, None),
            relative_rmse_tonemapped(&film, &reference, None),
        );
        assert!(hot_hdr > 50.0 * hdr, "{hot_hdr}");
        // The glint's tonemapped error is about 1 - 1/3 on one pixel of 100.
        assert!(hot_tm < 0.25 && hot_tm > 0.15, "{hot_tm}");
    }
}
