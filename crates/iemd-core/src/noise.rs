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
/// fast-foav noise 0.960-1.012 (the lowest on rate steps), those through a
/// 2nd-order low-pass at fs/5 0.506-0.530; on a swing in white noise through
/// scipy's 2nd-order Butterworth at fs/2.5, fs/3.3, fs/5 and fs/10: 0.85,
/// 0.68, 0.51-0.53 and 0.35-0.36; on 100,000-sample stretches of fast-foav's
/// static record, 0.996-0.999.
pub const BAND_LIMITED_WHITENESS: f64 = 0.9;

/// Fewest windows [`stillest_windows`] chooses.
pub const MIN_STILL_WINDOWS: usize = 16;

/// How white the noise of a record's stillest stretches is at the sample
/// scale: in its stillest windows (`windows`, from [`stillest_windows`]),
/// r = sum (D^3 x)^2 / sum (D^2 x)^2 / (10/3), D the first difference
/// taken within each window of the record x.
/// White noise of any level gives 1 (E (D^3 x)^2 = 20 sigma^2, E (D^2 x)^2 =
/// 6 sigma^2), slow motion adds nothing measurable to either difference,
/// and noise that a low-pass filter (a gyro's on-chip filter) has taken from
/// the finest scale gives less. None where no difference is nonzero. Cost
/// O(window samples).
///
/// Why the stillest windows: over a whole record, motion that fills the
/// finest scale lowers the ratio as a filter does (0.50-0.57 over the
/// Gait-Tracking walks with white noise added; a 10 Hz oscillation over two
/// thirds of a record takes it below 0.5 while the still third reads 1,
/// `denoise::tests`). The walks (4,135-7,033 samples), the imucal turns and
/// stills and the Fusion stills (412-741) are too short for 16 windows.
pub fn still_whiteness(x: &[f64], windows: &[usize]) -> Option<f64> {
    let (mut d2, mut d3) = (0.0, 0.0);
    for &w in windows {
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

/// The stillest [`WINDOW`]-sample windows of a record x whose first IMF is
/// `imf1`, by index: the [`QUANTILE`] of them whose neighbours' IMF_1 RMS
/// (the larger of the window before and the one after; the one there is at
/// an end) is least, in window order; None with fewer than
/// [`MIN_STILL_WINDOWS`] of them. What [`still_whiteness`] and
/// [`still_band_level`] read. Cost O(N) and a selection. The neighbours, not the window itself:
/// motion lasts over neighbouring windows, the noise of one window is nearly
/// independent of theirs, so what is read in the chosen windows is not
/// biased by their choice (chosen by their own IMF_1, the windows of a
/// 20 Hz low-passed noise gave its band level 15% low).
pub fn stillest_windows(x: &[f64], imf1: &[f64]) -> Option<Vec<usize>> {
    let levels = window_levels(imf1);
    let m = levels.len();
    let k = (m as f64 * QUANTILE) as usize;
    if k < MIN_STILL_WINDOWS || x.len() < m * WINDOW {
        return None;
    }
    Some(stillest_of(&levels, k))
}

/// The `k` windows (1 <= k <= levels.len()) whose neighbours' `levels` are
/// least, in window order ([`stillest_windows`]).
pub fn stillest_of(levels: &[f64], k: usize) -> Vec<usize> {
    let m = levels.len();
    let around: Vec<f64> = (0..m)
        .map(|w| {
            let before = if w > 0 { levels[w - 1] } else { 0.0 };
            let after = levels.get(w + 1).copied().unwrap_or(0.0);
            before.max(after)
        })
        .collect();
    let mut order: Vec<usize> = (0..m).collect();
    order.select_nth_unstable_by(k - 1, |&a, &b| {
        around[a].total_cmp(&around[b]).then(a.cmp(&b))
    });
    // In window order, so the sums do not depend on the selection's order.
    let mut chosen = order[..k].to_vec();
    chosen.sort_unstable();
    chosen
}

/// Bins of the 63-point first differences' spectrum that
/// [`still_band_level`] reads: 2/63 to 8/63 cycles per sample (3.2-12.7 Hz
/// at 100 Hz).
pub const BAND_BINS: std::ops::RangeInclusive<usize> = 2..=8;

/// The white level (per-sample standard deviation) of the band below an
/// on-chip low-pass: the least noise density over [`BAND_BINS`] of the
/// stillest windows (`windows`, from [`stillest_windows`]), as sigma. In
/// each window the first differences d (63 of them) are Hann-tapered (w) and
/// P_k = |sum_t w_t d_t e^{-i theta_k t}|^2, theta_k = 2 pi k / 63; for white
/// noise of variance sigma^2, E P_k = sigma^2 sum_s |w_{s-1} e^{i theta_k} -
/// w_s|^2 (w = 0 outside 0..63), so P_k over that sum, averaged over the
/// windows, is an unbiased estimate of sigma^2, and for coloured noise of
/// the density near theta_k.
///
/// Why the least over the bins: below the filter's corner the noise density
/// is flat, and motion only adds to it. A persistent motion in that band
/// (a vibration, a hand's tremor) is in every window, the stillest too; it
/// raises the bins it covers, and the mean over them took a 5 deg/s tone at
/// 6 Hz in white noise of 0.3 for noise of 11.7, the denoised record 2.6
/// times worse than the raw one (a 1 deg/s tremor at 6-12 Hz: 2.2, 3.2
/// times). The taper's main lobe spans 4 bins, so over 7 bins a tone leaves
/// some untouched. The least of 7 means is biased low by about a standard
/// error of one (3-5% at 10 minutes at 100 Hz), and where the filter's
/// corner is below the top bin it reads the density past the corner: too
/// low, the safe side. Why the differences: they take a slow motion's power
/// down by (2 sin(pi f / fs))^2 (6e-4 for a 0.4 Hz swing at 100 Hz), so the
/// taper's leakage from it stays under the noise at these bins. None without
/// windows or density. Cost O(window samples).
pub fn still_band_level(x: &[f64], windows: &[usize]) -> Option<f64> {
    let least = still_band_densities(x, windows)
        .into_iter()
        .fold(f64::INFINITY, f64::min);
    (least > 0.0 && least.is_finite()).then(|| least.sqrt())
}

/// The noise densities (per-sample variances) that [`still_band_level`]
/// takes the least of, one per bin of [`BAND_BINS`], averaged over
/// `windows`; empty without windows.
pub fn still_band_densities(x: &[f64], windows: &[usize]) -> Vec<f64> {
    if windows.is_empty() {
        return Vec::new();
    }
    const L: usize = WINDOW - 1;
    let w: Vec<f64> = (0..L)
        .map(|t| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * (t as f64 + 0.5) / L as f64).cos())
        .collect();
    let bins: Vec<(f64, f64, f64)> = BAND_BINS
        .map(|k| {
            let th = 2.0 * std::f64::consts::PI * k as f64 / L as f64;
            // sum_s |w_{s-1} e^{i th} - w_s|^2 over s = 0..=L.
            let norm: f64 = (0..=L)
                .map(|s| {
                    let prev = if s > 0 { w[s - 1] } else { 0.0 };
                    let cur = if s < L { w[s] } else { 0.0 };
                    prev * prev + cur * cur - 2.0 * prev * cur * th.cos()
                })
                .sum();
            (th.cos(), th.sin(), norm)
        })
        .collect();
    let mut sums = vec![0.0; bins.len()];
    for &win in windows {
        let v = &x[win * WINDOW..(win + 1) * WINDOW];
        for (sum, &(c, s, norm)) in sums.iter_mut().zip(&bins) {
            // e^{-i theta t} by rotation.
            let (mut er, mut ei) = (1.0, 0.0);
            let (mut re, mut im) = (0.0, 0.0);
            for t in 0..L {
                let d = w[t] * (v[t + 1] - v[t]);
                re += d * er;
                im += d * ei;
                (er, ei) = (er * c + ei * s, ei * c - er * s);
            }
            *sum += (re * re + im * im) / norm;
        }
    }
    sums.iter().map(|s| s / windows.len() as f64).collect()
}

/// Samples of second (and third) differences per window of [`finest_scale`].
pub const FINE_WINDOW: usize = 8;

/// Fewest windows from which [`finest_scale`] reads anything.
pub const MIN_FINE_WINDOWS: usize = 10;

/// On white Gaussian noise, the median over [`FINE_WINDOW`]-sample windows
/// of mean((D^2 x)^2) over its expectation 6 sigma^2, and of mean((D^3
/// x)^2) over 20 sigma^2: 0.8422 and 0.8181 (Monte Carlo, 10 runs of 4e6
/// samples, standard errors 3e-4; `finest_scale_is_calibrated_on_white_noise`
/// reads them back from seeded noise).
pub const FINE_MEDIAN_D2: f64 = 0.8422;
/// See [`FINE_MEDIAN_D2`].
pub const FINE_MEDIAN_D3: f64 = 0.8181;

/// What a record's finest scale says of its white level, read robustly
/// ([`finest_scale`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FineScale {
    /// sigma from the second differences: sqrt(median_w mean_w (D^2 x)^2 /
    /// (6 [`FINE_MEDIAN_D2`])).
    pub level: f64,
    /// (median_w mean_w (D^3 x)^2 / median_w mean_w (D^2 x)^2) / (10/3) /
    /// ([`FINE_MEDIAN_D3`] / [`FINE_MEDIAN_D2`]): 1 for white noise, less
    /// where a low-pass filter took noise off the finest scale (as
    /// [`still_whiteness`], whose sums this takes medians of).
    pub whiteness: f64,
    /// sigma from the mean over the same windows of the mean squared third
    /// differences, sqrt(mean_w mean_w (D^3 x)^2 / 20): the finest scale's
    /// power, outliers and all (the medians above leave them out).
    pub power: f64,
    /// (mean_w mean_w (D^3 x)^2 / 20) / (mean_w mean_w (D^2 x)^2 / 6): 1
    /// for white noise and for isolated spikes (a spike puts 6 and 20 times
    /// its square into the two), 0.9 for jumps (2 and 6 times), less for
    /// smooth motion.
    pub power_whiteness: f64,
}

/// The white level and whiteness of a record `x` from the medians, over
/// consecutive windows of [`FINE_WINDOW`] samples, of the mean squared second
/// and third differences (`FineScale`). Windows whose second differences
/// are all 0 (the record exactly constant or straight there: clipped, held,
/// quantised) hold no noise and are left out; None with fewer than
/// [`MIN_FINE_WINDOWS`] windows left.
///
/// Why: white noise of variance sigma^2 puts 6 sigma^2 into each squared
/// second difference, and motion only adds to it, so where the finest scale
/// is white (`whiteness` near 1) no white level can exceed `level` by much.
/// The medians make it blind to what fills a minority of the windows: the
/// jumps of rate steps or of a square wave (a step touches 2 second
/// differences, 1 or 2 windows), the corners of a clipped swing, spikes;
/// IMF_1, whose envelopes overshoot at such jumps and across stretches
/// without extrema, can read 20-400 times the noise there (a 1 Hz square
/// wave of 20 deg/s, a 300 deg/s swing clipped at 250, in noise of 0.3;
/// `denoise::tests`). Motion that fills the finest scale (a walk, a tone near
/// fs/2) raises `level`: the bound is then loose, never too low. A
/// band-limited noise's second differences hold less than its in-band level
/// (a 2nd-order low-pass at fs/5: 0.07 for 0.3), which `whiteness` tells
/// (0.5 there). Cost O(N) and two selections.
pub fn finest_scale(x: &[f64]) -> Option<FineScale> {
    let n = x.len();
    let windows = n.saturating_sub(3) / FINE_WINDOW;
    if windows < MIN_FINE_WINDOWS {
        return None;
    }
    let (mut m2, mut m3) = (Vec::with_capacity(windows), Vec::with_capacity(windows));
    for w in 0..windows {
        let (mut s2, mut s3) = (0.0, 0.0);
        for t in w * FINE_WINDOW + 3..(w + 1) * FINE_WINDOW + 3 {
            let d2 = x[t] - 2.0 * x[t - 1] + x[t - 2];
            let d3 = x[t] - 3.0 * x[t - 1] + 3.0 * x[t - 2] - x[t - 3];
            s2 += d2 * d2;
            s3 += d3 * d3;
        }
        // A window in which the record is exactly straight (flat where it
        // is clipped or held) holds no noise to read.
        if s2 > 0.0 {
            m2.push(s2 / FINE_WINDOW as f64);
            m3.push(s3 / FINE_WINDOW as f64);
        }
    }
    if m2.len() < MIN_FINE_WINDOWS {
        return None;
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (p2, p3) = (mean(&m2) / 6.0, mean(&m3) / 20.0);
    let median = |v: &mut [f64]| *v.select_nth_unstable_by(v.len() / 2, f64::total_cmp).1;
    let (d2, d3) = (median(&mut m2), median(&mut m3));
    (d2.is_finite() && d3.is_finite() && p3.is_finite()).then(|| FineScale {
        level: (d2 / (6.0 * FINE_MEDIAN_D2)).sqrt(),
        whiteness: d3 / d2 / (10.0 / 3.0) / (FINE_MEDIAN_D3 / FINE_MEDIAN_D2),
        power: p3.sqrt(),
        power_whiteness: p3 / p2,
    })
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

    /// Seeded white noise of sd `sigma`.
    fn white_noise(n: usize, sigma: f64, seed: u64) -> Vec<f64> {
        let mut g = Gaussian::new(seed, 0, 0);
        (0..n).map(|_| sigma * g.next()).collect()
    }

    #[test]
    fn finest_scale_is_calibrated_on_white_noise() {
        for (seed, sigma) in [(1, 0.3), (2, 7.0)] {
            let x = white_noise(2_000_000, sigma, seed);
            let f = finest_scale(&x).unwrap();
            assert!(
                (f.level / sigma - 1.0).abs() < 0.005,
                "level {} for {sigma}",
                f.level
            );
            assert!(
                (f.whiteness - 1.0).abs() < 0.01,
                "whiteness {}",
                f.whiteness
            );
        }
    }

    #[test]
    fn finest_scale_ignores_jumps_and_flat_stretches_and_tells_a_low_pass() {
        let n = 60_000;
        let e = white_noise(n + 200, 0.3, 5);
        let t = |i: usize| i as f64 / 100.0;
        let pi2 = 2.0 * std::f64::consts::PI;
        // A 1 Hz square wave of 20: a jump of 40 every 50 samples.
        let square: Vec<f64> = (0..n)
            .map(|i| 20.0 * (pi2 * t(i)).sin().signum() + e[i])
            .collect();
        // A 300 deg/s swing clipped at 250: 38% of the record exactly constant.
        let clipped: Vec<f64> = (0..n)
            .map(|i| (300.0 * (pi2 * 0.2 * t(i)).sin() + e[i]).clamp(-250.0, 250.0))
            .collect();
        let sq = finest_scale(&square).unwrap();
        // The windows a jump touches (a fifth of them) lift the median a little.
        assert!(sq.level > 0.29 && sq.level < 0.36, "square wave: {sq:?}");
        assert!(sq.whiteness > 0.95, "square wave: {sq:?}");
        let cl = finest_scale(&clipped).unwrap();
        assert!((cl.level / 0.3 - 1.0).abs() < 0.05, "clipped: {cl:?}");
        assert!(cl.whiteness > 0.9, "clipped: {cl:?}");
        // A 2nd-order low-pass at fs/5: in-band 0.3, little at the finest scale.
        let low = crate::allan::tests::low_pass(&e, 20.0, 100.0)[200..].to_vec();
        let lp = finest_scale(&low).unwrap();
        assert!(lp.whiteness < 0.6 && lp.level < 0.1, "low-passed: {lp:?}");
        // Nothing to read in a constant or a straight line, or in 80 samples.
        assert_eq!(finest_scale(&[3.0; 1000]), None);
        let line: Vec<f64> = (0..1000).map(|i| 0.5 * i as f64).collect();
        assert_eq!(finest_scale(&line), None);
        assert_eq!(finest_scale(&e[..80]), None);
    }

    #[test]
    fn the_band_level_is_the_density_below_a_low_pass_and_ignores_slow_motion() {
        let n = 60_000;
        let mut g = Gaussian::new(41, 0, 0);
        let e: Vec<f64> = (0..n + 200).map(|_| 0.3 * g.next()).collect();
        let band = |x: &[f64]| {
            let imf1 = decompose(x, &EmdConfig::default()).unwrap().imfs.remove(0);
            stillest_windows(x, &imf1).and_then(|w| still_band_level(x, &w))
        };
        let plus_sine = |x: &[f64], amp: f64, hz: f64| -> Vec<f64> {
            let w = 2.0 * std::f64::consts::PI * hz / 100.0;
            x.iter()
                .enumerate()
                .map(|(t, v)| v + amp * (w * t as f64).sin())
                .collect()
        };
        let white = &e[200..];
        let b = band(white).unwrap();
        assert!((b / 0.3 - 1.0).abs() < 0.08, "white {b}");
        // A 2nd-order low-pass at fs/5 with unit gain: the band below it
        // keeps the density 0.3^2, though IMF_1's band lost most of it.
        let low = crate::allan::tests::low_pass(&e, 20.0, 100.0)[200..].to_vec();
        let b = band(&low).unwrap();
        assert!((b / 0.3 - 1.0).abs() < 0.1, "low-passed {b}");
        // A 10 deg/s swing at 0.4 Hz adds nothing to it.
        let s = band(&plus_sine(&low, 10.0, 0.4)).unwrap();
        assert!((s / b - 1.0).abs() < 0.05, "swing {s} against {b}");
        // A persistent 5 deg/s vibration at 6 Hz is in every window, the
        // stillest too: it raises the bins it covers, not the level.
        let v = band(&plus_sine(white, 5.0, 6.0)).unwrap();
        assert!((v / 0.3 - 1.0).abs() < 0.15, "vibration {v}");
        assert_eq!(band(&white[..6000]), None);
    }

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
