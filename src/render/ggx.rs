//! The GGX albedo tables the BSDF reads (energy compensation), computed on
//! the device once per renderer.

use super::*;

/// Nodes per axis of the GGX albedo table (principled.glsl: GGX_TABLE_N).
pub const GGX_TABLE_N: usize = 32;

/// 2 * integral over [0, 1] of f(mu) mu dmu for f sampled at the nodes
/// i / (len - 1), by the trapezoid rule: the albedo a cosine-distributed
/// (uniform diffuse) illumination sees.
pub(super) fn cosine_average(f: &[f32]) -> f32 {
    let h = 1.0 / (f.len() - 1) as f32;
    let integral: f32 = f
        .windows(2)
        .enumerate()
        .map(|(i, w)| 0.5 * h * (w[0] * i as f32 * h + w[1] * (i + 1) as f32 * h))
        .sum();
    (2.0 * integral).min(1.0)
}

/// The metal's multiple-scattering lobe is (1 - E(mu_o)) (1 - E(mu_i)) / ..,
/// so its cosine-weighted density over mu_i is (1 - E(mu_i)) mu_i: per
/// alpha node j (rows of `e`, n mu nodes each), the CDF over the n - 1 mu
/// bins of that, taken at each bin's midpoint (principled.glsl: ms_sample);
/// a row with no loss (E = 1) is cosine-distributed. n values per row,
/// from 0 to 1.
pub(super) fn ms_cdfs(e: &[f32], n: usize) -> Vec<f32> {
    let h = 1.0 / (n - 1) as f32;
    e.chunks_exact(n)
        .flat_map(|row| {
            let w: Vec<f32> = row
                .windows(2)
                .enumerate()
                .map(|(i, pair)| {
                    let loss = (1.0 - 0.5 * (pair[0] + pair[1])).max(0.0);
                    loss * (i as f32 + 0.5) * h
                })
                .collect();
            let total: f32 = w.iter().sum();
            let w: Vec<f32> = if total > 1e-6 {
                w
            } else {
                (0..n - 1).map(|i| (i as f32 + 0.5) * h).collect()
            };
            let total: f32 = w.iter().sum();
            let mut cdf = vec![0.0f32; n];
            for i in 0..n - 1 {
                cdf[i + 1] = cdf[i] + w[i] / total;
            }
            cdf[n - 1] = 1.0;
            cdf
        })
        .collect()
}

impl Renderer {
    /// The GGX albedo tables the BSDF reads (principled.glsl), unpacked to
    /// f32: E(mu_i, alpha_j) at [j * N + i] and E_avg(alpha_j) at [N * N + j]
    /// (white, F = 1); then, from offset N * N + N, the same two for the
    /// Schlick f90 weight (F = (1 - wo.h)^5): E_s and E_s,avg. The device
    /// holds each (E, E_s) pair as one half2 word.
    pub fn ggx_albedo(&mut self) -> Result<Vec<f32>> {
        let n = GGX_TABLE_N;
        let bytes = self
            .ctx
            .download(&self.ggx_table, ((n * n + n) * 4) as u64)?;
        let words: &[u32] = bytemuck::cast_slice(&bytes);
        let half =
            |w: u32, hi: bool| half::f16::from_bits((w >> if hi { 16 } else { 0 }) as u16).to_f32();
        Ok([false, true]
            .into_iter()
            .flat_map(|hi| words.iter().map(move |&w| half(w, hi)))
            .collect())
    }

    /// Tabulates E(mu, alpha) and E_s(mu, alpha) on the device (f32), puts
    /// each one's cosine-weighted average E_avg(alpha) = 2 * integral of
    /// E(mu) mu dmu (trapezoid rule over the mu nodes) after its table, and
    /// uploads the (E, E_s) pairs packed as half2 words, then the sheen
    /// albedo E_sh(mu, r) of the Charlie lobe.
    pub(super) fn ggx_albedo_table(&mut self) -> Result<Buffer> {
        let n = GGX_TABLE_N;
        self.ensure(Kernel::GgxAlbedo, SceneFeatures::default())?;
        let table = self.storage("ggx albedo (f32)", (3 * n * n * 4) as u64)?;
        let frame = self.frame_buffer(&GpuFrame::default())?;
        let set = self.set_with(&[(Binding::Frame, &frame), (Binding::GgxAlbedo, &table)])?;
        let mut rec = self.ctx.record()?;
        let kernel = pipe(&self.pipelines, Kernel::GgxAlbedo, SceneFeatures::default());
        rec.dispatch(
            Kernel::GgxAlbedo.name(),
            kernel,
            &set,
            &[0u8; std::mem::size_of::<GpuPush>()],
            [kernel.groups_for((n * n) as u32), 1, 1],
        );
        rec.submit_and_wait()?;
        let bytes = self.ctx.download(&table, (3 * n * n * 4) as u64)?;
        let f: &[f32] = bytemuck::cast_slice(&bytes);
        let with_avg = |t: &[f32]| -> Vec<f32> {
            let avg = (0..n).map(|j| cosine_average(&t[j * n..(j + 1) * n]));
            t.iter().copied().chain(avg).collect()
        };
        let (e, es) = (with_avg(&f[..n * n]), with_avg(&f[n * n..2 * n * n]));
        let mut packed: Vec<u32> = e
            .iter()
            .zip(&es)
            .map(|(&a, &b)| {
                half::f16::from_f32(a).to_bits() as u32
                    | (half::f16::from_f32(b).to_bits() as u32) << 16
            })
            .collect();
        // Then the sheen table E_sh(mu, r) and its averages as f32 bits
        // (principled.glsl), and the metal's multiple-scattering sampling
        // CDFs.
        packed.extend(with_avg(&f[2 * n * n..]).iter().map(|x| x.to_bits()));
        packed.extend(ms_cdfs(&f[..n * n], n).iter().map(|x| x.to_bits()));
        self.ctx.upload("ggx albedo", bytemuck::cast_slice(&packed))
    }
}
