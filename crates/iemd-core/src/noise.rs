//! The white-noise model of an EMD: what sifting does to white noise of a given
//! length, and the noise level of a record read from its first IMF.
//!
//! * Calibration: decompose `runs` realisations of unit-variance white noise of
//!   length L = min(N, `calibration_len`) with the record's own EMD settings;
//!   W_k = mean over runs of mean(IMF_k^2) (the expected noise energy of IMF_k per
//!   unit noise variance), and beta = mean of (median |IMF_1| / 0.6745), the
//!   factor by which sifting scales the robust noise level of IMF_1. Published
//!   constants (Flandrin's 2.01^-k) do not fit a given sifting, hence the
//!   calibration. W_k beyond the calibrated IMFs continues the last calibrated
//!   ratio W_k / W_{k-1}. Seeds are fixed, so the result is deterministic; it is
//!   cached per (L, EMD settings) for the life of the process. Cost: `runs` EMDs
//!   of L samples, once.
//!   gamma, the 10% quantile of IMF_1's RMS over 64-sample windows, is
//!   calibrated the same way (the still-windows level).
//! * Noise level of a record: sigma = (median |IMF_1| / 0.6745) / beta. The median
//!   is robust to the signal that mode mixing puts into IMF_1 (its plain energy
//!   can be inflated 4x on a swept sine).

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

use serde::{Deserialize, Serialize};

use crate::config::EmdConfig;
use crate::emd::decompose;
use crate::simulate::Gaussian;

/// What sifting does to unit-variance white noise of one length.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    /// Length of the calibration records.
    pub len: usize,
    /// W_k, k = 1..: mean energy of IMF_k per unit noise variance.
    pub energy: Vec<f64>,
    /// beta: (median |IMF_1| / 0.6745) of unit white noise.
    pub mad_ratio: f64,
    /// gamma: the 10% quantile of the RMS of IMF_1 over windows of 64 samples,
    /// for unit white noise (the `still_windows` level,
    /// [`crate::denoise::level`]).
    pub still_ratio: f64,
}

impl Calibration {
    /// W_k for IMF k (0-based index), extrapolated past the calibrated IMFs.
    pub fn energy_of(&self, k: usize) -> f64 {
        let e = &self.energy;
        if k < e.len() {
            return e[k];
        }
        let n = e.len();
        // Mean ratio over the last three calibrated steps, at most 0.9: the last
        // IMFs of a finite record carry end effects.
        let back = n.saturating_sub(4);
        let ratio = if n >= 2 && e[back] > 0.0 {
            (e[n - 1] / e[back])
                .powf(1.0 / (n - 1 - back) as f64)
                .min(0.9)
        } else {
            0.5
        };
        e[n - 1] * ratio.powi((k + 1 - n) as i32)
    }
}

/// Median of |x|. O(N) by selection.
pub fn median_abs(x: &[f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    let mut a: Vec<f64> = x.iter().map(|v| v.abs()).collect();
    let mid = a.len() / 2;
    let (_, m, _) = a.select_nth_unstable_by(mid, f64::total_cmp);
    *m
}

/// Samples per window of the still-windows level.
pub const WINDOW: usize = 64;
/// Quantile of the window levels taken as the still level.
pub const QUANTILE: f64 = 0.1;

/// RMS of each whole window of [`WINDOW`] samples.
pub fn window_levels(imf1: &[f64]) -> Vec<f64> {
    imf1.chunks_exact(WINDOW)
        .map(|w| (w.iter().map(|v| v * v).sum::<f64>() / WINDOW as f64).sqrt())
        .collect()
}

/// The [`QUANTILE`] of `v` (lower order statistic); 0 when empty.
pub fn quantile(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let i = ((v.len() as f64 * QUANTILE) as usize).min(v.len() - 1);
    *v.select_nth_unstable_by(i, f64::total_cmp).1
}

fn calibrate_uncached(len: usize, runs: usize, emd: &EmdConfig) -> Calibration {
    let mut sums: Vec<f64> = Vec::new();
    let mut counts: Vec<usize> = Vec::new();
    let mut mad = 0.0;
    let mut still = 0.0;
    for run in 0..runs {
        // Stream 7 of sensor axis 7: no simulated record uses it.
        let mut g = Gaussian::new(0x1E3D_0000 + run as u64, 7, 7);
        let x: Vec<f64> = (0..len).map(|_| g.next()).collect();
        let d = decompose(&x, emd).expect("white noise decomposes");
        for (k, imf) in d.imfs.iter().enumerate() {
            if sums.len() <= k {
                sums.push(0.0);
                counts.push(0);
            }
            sums[k] += imf.iter().map(|v| v * v).sum::<f64>() / len as f64;
            counts[k] += 1;
        }
        mad += d.imfs.first().map_or(1.0, |i1| median_abs(i1) / 0.6745);
        still += d
            .imfs
            .first()
            .map_or(0.0, |i1| quantile(&mut window_levels(i1)));
    }
    Calibration {
        len,
        energy: sums
            .iter()
            .zip(&counts)
            .map(|(s, &c)| s / c as f64)
            .collect(),
        mad_ratio: mad / runs as f64,
        still_ratio: still / runs as f64,
    }
}

/// The calibration for records of `n` samples (cached).
pub fn calibration(n: usize, max_len: usize, runs: usize, emd: &EmdConfig) -> Arc<Calibration> {
    type Cell = Arc<OnceLock<Arc<Calibration>>>;
    static CACHE: OnceLock<Mutex<HashMap<String, Cell>>> = OnceLock::new();
    let len = n.min(max_len).max(64);
    let key = format!("{len}/{runs}/{emd:?}");
    let cell = CACHE
        .get_or_init(|| Mutex::new(HashMap::new()))
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .entry(key)
        .or_default()
        .clone();
    // Computed outside the map's lock, once: a second caller for the same key
    // (another axis, the other cross-validation half) waits for the first.
    cell.get_or_init(|| Arc::new(calibrate_uncached(len, runs.max(1), emd)))
        .clone()
}

/// Noise level sigma of a record from its first IMF.
pub fn sigma_from_imf1(imf1: &[f64], cal: &Calibration) -> f64 {
    (median_abs(imf1) / 0.6745) / cal.mad_ratio.max(f64::MIN_POSITIVE)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn calibration_recovers_the_noise_level_of_white_noise() {
        let emd = EmdConfig::default();
        let cal = calibration(4096, 4096, 2, &emd);
        assert!(cal.energy.len() >= 8);
        // IMF energies of white noise fall roughly by half per IMF and sum to about 1.
        let total: f64 = cal.energy.iter().sum();
        assert!((0.8..1.2).contains(&total), "total {total}");
        assert!(cal.energy[2] < cal.energy[1] && cal.energy[1] < cal.energy[0]);
        let mut g = Gaussian::new(77, 0, 0);
        let x: Vec<f64> = (0..4096).map(|_| 3.0 * g.next()).collect();
        let d = decompose(&x, &emd).unwrap();
        let s = sigma_from_imf1(&d.imfs[0], &cal);
        assert!((s - 3.0).abs() < 0.15, "sigma {s}");
        assert!(cal.energy_of(40) < cal.energy_of(39));
    }
}
