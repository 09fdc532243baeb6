//! Adaptive sampling (`--adaptive THRESHOLD`): before every sample pass the
//! `adaptive` kernel (shaders/adaptive.comp) lists the batch pixels that take
//! its sample. After `min_spp` samples, and then every `check_every` passes,
//! a pixel stops when the standard error of its mean luminance, relative to
//! that mean, is under the threshold for it and its 8 neighbours; the error
//! comes from the per-pixel moments the AOV buffer accumulates. In the
//! wavefront only listed pixels generate camera rays (every queue shrinks);
//! in the megakernel the other invocations exit at once. A batch ends when no
//! pixel is left. Each pixel's samples are the same whichever architecture
//! takes them (the RNG follows pixel and sample index), so both give the same
//! spp map up to float rounding at the threshold.

use crate::error::{Error, Result};

/// The default minimum spp is at most this (a `--time` render's `spp` is
/// 2^20, whose square root would put the first check out of reach).
pub const DEFAULT_MAX_MIN_SPP: u32 = 32;

/// Adaptive sampling's settings; `RenderOptions::spp` is the most a pixel gets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveOptions {
    /// Relative standard error of a pixel's mean luminance under which it
    /// stops (0.05: within 5 % at one sigma).
    pub threshold: f32,
    /// Samples every pixel takes before the first check; None: the square
    /// root of `spp`, at least 2 and at most DEFAULT_MAX_MIN_SPP.
    pub min_spp: Option<u32>,
}

impl Default for AdaptiveOptions {
    fn default() -> Self {
        AdaptiveOptions {
            threshold: 0.05,
            min_spp: None,
        }
    }
}

/// What the adaptive pass does before a sample pass (its `pc.count`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Step {
    /// The batch's first pass: every pixel is live.
    Start = 0,
    /// The live set stays.
    Keep = 1,
    /// Converged pixels (and their converged neighbourhoods) stop.
    Check = 2,
}

impl AdaptiveOptions {
    pub fn check(&self, spp: u32) -> Result<()> {
        if !(self.threshold.is_finite() && self.threshold >= 0.0) {
            return Err(Error::Invalid(format!(
                "--adaptive {} (the relative error must be a number >= 0)",
                self.threshold
            )));
        }
        if let Some(m) = self.min_spp {
            if m == 0 || m > spp {
                return Err(Error::Invalid(format!(
                    "--adaptive-min-spp {m} (must be 1..=--spp {spp})"
                )));
            }
        }
        Ok(())
    }

    /// Samples every pixel takes before the first convergence check.
    pub fn min_spp(&self, spp: u32) -> u32 {
        self.min_spp
            .unwrap_or_else(|| ((spp as f64).sqrt().ceil() as u32).clamp(2, DEFAULT_MAX_MIN_SPP))
            .clamp(1, spp)
    }

    /// Passes between convergence checks.
    pub fn check_every(&self, spp: u32) -> u32 {
        (self.min_spp(spp) / 2).max(1)
    }

    /// What the adaptive pass does before sample pass `s` (0-based) of `spp`.
    pub(super) fn step(&self, s: u32, spp: u32) -> Step {
        let min = self.min_spp(spp);
        if s == 0 {
            Step::Start
        } else if s >= min && (s - min) % self.check_every(spp) == 0 {
            Step::Check
        } else {
            Step::Keep
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedule() {
        let a = AdaptiveOptions::default();
        assert_eq!(a.min_spp(4), 2);
        assert_eq!(a.min_spp(64), 8);
        assert_eq!(a.min_spp(1), 1);
        assert_eq!(a.min_spp(1 << 20), DEFAULT_MAX_MIN_SPP);
        assert_eq!(a.check_every(64), 4);
        let steps: Vec<Step> = (0..16).map(|s| a.step(s, 16)).collect();
        assert_eq!(steps[0], Step::Start);
        assert!(steps[1..4].iter().all(|&s| s == Step::Keep));
        let checks: Vec<u32> = (0..16).filter(|&s| a.step(s, 16) == Step::Check).collect();
        assert_eq!(checks, vec![4, 6, 8, 10, 12, 14]);
        assert!(a.check(16).is_ok());
        let bad = AdaptiveOptions {
            threshold: f32::NAN,
            ..a
        };
        assert!(bad.check(16).is_err());
        let bad = AdaptiveOptions {
            min_spp: Some(32),
            ..a
        };
        assert!(bad.check(16).is_err());
    }
}
