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

/// Below this whiteness ([`still_whiteness`]) the noise is band-limited.
/// Measured on the records of `benches/quality.py` (3 seeds, `3dm-10a` and
/// `consumer`): every record of white simulated noise or of the real
/// fast-foav noise 0.988-1.011, those through a 2nd-order low-pass at fs/5
/// 0.561-0.582; on a swing in white noise through scipy's 2nd-order
/// Butterworth at fs/5, fs/3.3 and fs/2.5: 0.57, 0.72 and 0.87; on 200,000
/// samples of fast-foav's static record, 1.00-1.01.
pub const BAND_LIMITED_WHITENESS: f64 = 0.9;

/// Fewest windows [`still_whiteness`] reads.
pub const MIN_STILL_WINDOWS: usize = 16;

/// How white the noise of a record's stillest stretches is at the sample
/// scale: in the [`QUANTILE`] of [`WINDOW`]-sample windows of least IMF_1
/// RMS (the `still_windows` level's), r = sum (D^3 x)^2 / sum (D^2 x)^2 /
/// (10/3), D the first difference taken within each window of the record x.
/// White noise of any level gives 1 (E (D^3 x)^2 = 20 sigma^2, E (D^2 x)^2 =
/// 6 sigma^2), slow motion adds nothing measurable to either difference,
/// and noise that a low-pass filter (a gyro's on-chip filter) has taken from
/// the finest scale gives less. None with fewer than [`MIN_STILL_WINDOWS`]
/// windows to read (or no difference at all). `imf1` is x's first IMF.
/// Cost O(N) and a selection.
///
/// Why the stillest windows: over a whole record, motion that fills the
/// finest scale lowers the ratio as a filter does (0.50-0.57 over the
/// Gait-Tracking walks with white noise added; a 10 Hz oscillation over two
/// thirds of a record takes it below 0.5 while the still third reads 1,
/// `denoise::tests`). The walks (4,135-7,033 samples), the imucal turns and
/// stills and the Fusion stills (412-741) are too short for 16 windows.
pub fn still_whiteness(x: &[f64], imf1: &[f64]) -> Option<f64> {
    let levels = window_levels(imf1);
    let k = (levels.len() as f64 * QUANTILE) as usize;
    if k < MIN_STILL_WINDOWS || x.len() < levels.len() * WINDOW {
        return None;
    }
    let mut order: Vec<usize> = (0..levels.len()).collect();
    order.select_nth_unstable_by(k - 1, |&a, &b| levels[a].total_cmp(&levels[b]));
    // In window order, so the sums do not depend on the selection's order.
    let mut chosen = order[..k].to_vec();
    chosen.sort_unstable();
    let (mut d2, mut d3) = (0.0, 0.0);
    for w in chosen {
        let v = &x[w * WINDOW..(w + 1) * WINDOW];
        for t in 3..WINDOW {
            let s2 = v[t] - 2.0 * v[t - 1] + v[t - 2];
            let s3 = v[t] - 3.0 * v[t - 1] + 3.0 * v[t - 2] - v[t - 3];
            d2 += s2 * s2;
            d3 += s3 * s3;
        }
    }
    (d2 > 0.0).then(|| d3 / d2 / (10.0 / 3.0))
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
