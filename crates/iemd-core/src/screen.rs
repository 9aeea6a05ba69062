//! Screening of the IMFs (paper section 3): where the noise IMFs end (the
//! Bhattacharyya distance j) and where the signal IMFs begin (the ACF variance
//! k).
//!
//! * Densities: a Gaussian kernel density estimate of the centred signal and of
//!   each IMF on one common grid of G points (default 512) spanning all the
//!   series plus three bandwidths; each series is linearly binned onto the grid
//!   and the bin counts are convolved with the sampled kernel by FFT (rustfft),
//!   so a density costs O(N + G log G). Bandwidth per series: Silverman,
//!   0.9 min(sd, IQR/1.349) N^-1/5, or Scott, 1.06 sd N^-1/5 (the IQR from a
//!   selection, O(N)). Each density is normalised to sum p dx = 1.
//! * L(i) = -ln( sum_g sqrt(p_x(g) p_i(g)) dx ), i = 1..n, and
//!   j = argmax_{i=1..n-1} |L(i+1) - L(i)| (1-based): IMF_1..IMF_j are noise.
//!   The signal is centred first: a large mean rate would otherwise set every
//!   distance apart.
//! * ACF: the biased, normalised autocorrelation of each IMF, rho_k = c_k / c_0
//!   with c_k = sum_t (x_t - m)(x_{t+k} - m); its variance over the lags 1..=M
//!   (M = N - 1 unless `acf_max_lag` is set) is below the threshold (default
//!   0.01) for noise-like IMFs. k = the last IMF below the threshold (0 when
//!   none is): IMF_{j+1}..IMF_k are mixed, IMF_{k+1}..IMF_n signal.
//!   The variance needs only sum rho_k and sum rho_k^2. With X the DFT of the
//!   centred IMF zero-padded to L >= 2N - 1 (no wrap-around), |X_f|^2 is the DFT
//!   of c over lags -(N-1)..N-1, so over all lags sum_{k=1}^{N-1} c_k =
//!   (|X_0|^2 - c_0) / 2 and (Parseval) sum_{k=1}^{N-1} c_k^2 =
//!   ((1/L) sum_f |X_f|^4 - c_0^2) / 2: one real forward FFT (realfft) per IMF and no inverse. With `acf_max_lag`
//!   the ACF itself is formed (forward and inverse FFT). L is the smallest even
//!   5-smooth length >= 2N - 1. Cost O(N log N) per IMF.

use crate::fft::{Plans, fft_len};
use rustfft::{FftPlanner, num_complex::Complex};
use serde::{Deserialize, Serialize};

use crate::config::{Bandwidth, ScreenConfig};
use crate::emd::store::ImfStore;
use crate::error::Error;

/// What screening found; every intermediate value is kept.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Screening {
    /// Bhattacharyya distance L(i) between the signal's density and IMF_i's.
    pub bhattacharyya: Vec<f64>,
    /// Noise boundary j: IMF_1..IMF_j are noise (0 when there are < 2 IMFs).
    pub j: usize,
    /// Variance of each IMF's normalised ACF over the lags used.
    pub acf_variance: Vec<f64>,
    /// Lags 1..=acf_lags entered the ACF variance.
    pub acf_lags: usize,
    /// Signal boundary k: IMF_{k+1}..IMF_n are signal.
    pub k: usize,
}

/// Class of an IMF after screening.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Class {
    Noise,
    Mixed,
    Signal,
}

impl Screening {
    /// Class of IMF i (0-based): noise for i < j, mixed for j <= i < k, else signal.
    pub fn class(&self, i: usize) -> Class {
        if i < self.j {
            Class::Noise
        } else if i < self.k {
            Class::Mixed
        } else {
            Class::Signal
        }
    }
}

/// The IMFs as screening reads them: a function that calls its argument with
/// (index, IMF) for every IMF in order, as often as it is called.
type Each<'a> = &'a dyn Fn(Visit) -> Result<(), Error>;

/// What [`Each`] calls per IMF.
type Visit<'v> = &'v mut dyn FnMut(usize, &[f64]);

/// Screens the IMFs of `x`.
pub fn screen(x: &[f64], imfs: &[Vec<f64>], cfg: &ScreenConfig) -> Screening {
    screen_each(x, imfs.len(), &in_memory(imfs), cfg, &Plans::new())
        .expect("IMFs in memory cannot fail to read")
}

/// [`screen`] of IMFs in an [`ImfStore`] (read twice); errors only when the
/// store's temporary file cannot be read.
pub fn screen_stored(x: &[f64], imfs: &ImfStore, cfg: &ScreenConfig) -> Result<Screening, Error> {
    screen_stored_with(x, imfs, cfg, &Plans::new())
}

/// [`screen_stored`] with the FFT plans of the caller (a denoising call's,
/// [`crate::fft`]).
pub(crate) fn screen_stored_with(
    x: &[f64],
    imfs: &ImfStore,
    cfg: &ScreenConfig,
    plans: &Plans,
) -> Result<Screening, Error> {
    screen_each(
        x,
        imfs.len(),
        &|f| imfs.for_each(|i, v| f(i, v)),
        cfg,
        plans,
    )
}

fn in_memory(imfs: &[Vec<f64>]) -> impl Fn(Visit) -> Result<(), Error> + '_ {
    move |f| {
        imfs.iter().enumerate().for_each(|(i, v)| f(i, v));
        Ok(())
    }
}

fn screen_each(
    x: &[f64],
    n_imfs: usize,
    each: Each,
    cfg: &ScreenConfig,
    plans: &Plans,
) -> Result<Screening, Error> {
    let n = x.len();
    let m = x.iter().sum::<f64>() / n.max(1) as f64;
    let xc: Vec<f64> = x.iter().map(|v| v - m).collect();
    let bhattacharyya = distances_each(&xc, n_imfs, each, cfg)?;
    let j = largest_jump(&bhattacharyya);
    let acf_lags = cfg
        .acf_max_lag
        .unwrap_or(usize::MAX)
        .min(n.saturating_sub(1));
    let mut acf_variance = Vec::with_capacity(n_imfs);
    each(&mut |_, imf| acf_variance.push(acf_variance_of(imf, acf_lags, plans)))?;
    let k = acf_variance
        .iter()
        .rposition(|&v| v < cfg.acf_threshold)
        .map_or(0, |i| i + 1);
    Ok(Screening {
        bhattacharyya,
        j,
        acf_variance,
        acf_lags,
        k,
    })
}

/// j = argmax_{i=1..n-1} |L(i+1) - L(i)| (1-based); 0 with fewer than two IMFs.
pub fn largest_jump(l: &[f64]) -> usize {
    (0..l.len().saturating_sub(1))
        .max_by(|&a, &b| (l[a + 1] - l[a]).abs().total_cmp(&(l[b + 1] - l[b]).abs()))
        .map_or(0, |i| i + 1)
}

/// Kernel bandwidth of one series by the configured rule.
pub fn bandwidth(x: &[f64], rule: Bandwidth) -> f64 {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    // Scaled by the largest deviation so that the squares neither overflow
    // (|x| > 1e154) nor underflow (|x| < 1e-154).
    let s = x.iter().fold(0.0f64, |a, v| a.max((v - m).abs()));
    let s = if s > 0.0 && s.is_finite() { s } else { 1.0 };
    let sd = s * (x.iter().map(|v| ((v - m) / s).powi(2)).sum::<f64>() / (n - 1.0).max(1.0)).sqrt();
    match rule {
        Bandwidth::Scott => 1.06 * sd * n.powf(-0.2),
        Bandwidth::Silverman => {
            let mut s = x.to_vec();
            // Quartiles by selection: O(N).
            let i1 = ((s.len() - 1) as f64 * 0.25) as usize;
            let i3 = ((s.len() - 1) as f64 * 0.75) as usize;
            let (_, &mut q1, above) = s.select_nth_unstable_by(i1, f64::total_cmp);
            // The upper quartile is among the values above the lower one.
            let q3 = if i3 > i1 {
                *above.select_nth_unstable_by(i3 - i1 - 1, f64::total_cmp).1
            } else {
                q1
            };
            let iqr = q3 - q1;
            let spread = if iqr > 0.0 { sd.min(iqr / 1.349) } else { sd };
            0.9 * spread * n.powf(-0.2)
        }
    }
}

/// Binned Gaussian KDE of `x` on the grid `lo + g dx`, g = 0..G, as masses
/// p(lo + g dx) dx summing to 1.
fn kde_on_grid(
    x: &[f64],
    h: f64,
    lo: f64,
    dx: f64,
    g: usize,
    planner: &mut FftPlanner<f64>,
) -> Vec<f64> {
    // Linear binning.
    let mut counts = vec![0.0; g];
    for &v in x {
        let pos = (v - lo) / dx;
        // floor(pos) by a cast: `f64::floor` is a call into libm on the
        // baseline x86-64 target (no rounding instruction), 23 instructions a
        // sample. The same integer wherever it is used (|pos| below 2^53; a
        // cast saturates beyond, outside the grid either way).
        let i = pos as isize;
        let i = if (i as f64) > pos {
            i.saturating_sub(1)
        } else {
            i
        };
        let f = pos - i as f64;
        if i >= 0 && (i as usize) < g {
            counts[i as usize] += 1.0 - f;
        }
        let j = i.saturating_add(1);
        if j >= 0 && (j as usize) < g {
            counts[j as usize] += f;
        }
    }
    // Kernel sampled at the grid offsets; a bandwidth below the grid step
    // degenerates to the binning itself.
    let width = ((4.0 * h / dx).ceil() as usize).min(g);
    let nfft = (g + 2 * width + 1).next_power_of_two();
    let mut a: Vec<Complex<f64>> = counts.iter().map(|&c| Complex::new(c, 0.0)).collect();
    a.resize(nfft, Complex::new(0.0, 0.0));
    let mut k = vec![Complex::new(0.0, 0.0); nfft];
    if h > 0.0 && width > 0 {
        for o in 0..=width {
            let w = (-0.5 * (o as f64 * dx / h).powi(2)).exp();
            k[o] = Complex::new(w, 0.0);
            if o > 0 {
                k[nfft - o] = Complex::new(w, 0.0);
            }
        }
    } else {
        k[0] = Complex::new(1.0, 0.0);
    }
    let fwd = planner.plan_fft_forward(nfft);
    let inv = planner.plan_fft_inverse(nfft);
    fwd.process(&mut a);
    fwd.process(&mut k);
    for (x, y) in a.iter_mut().zip(&k) {
        *x *= y;
    }
    inv.process(&mut a);
    let mut p: Vec<f64> = a[..g].iter().map(|c| c.re.max(0.0)).collect();
    // Normalised to unit sum (probability mass per grid point, p(x) dx), not
    // unit integral: the density 1/dx of a series of tiny values (1e-300,
    // subnormals) would overflow.
    let total: f64 = p.iter().sum::<f64>();
    if total > 0.0 {
        p.iter_mut().for_each(|v| *v /= total);
    }
    p
}

/// L(i) for every IMF against the centred signal, on one common grid.
pub fn bhattacharyya_distances(xc: &[f64], imfs: &[Vec<f64>], cfg: &ScreenConfig) -> Vec<f64> {
    distances_each(xc, imfs.len(), &in_memory(imfs), cfg)
        .expect("IMFs in memory cannot fail to read")
}

/// [`bhattacharyya_distances`] reading the IMFs twice: for their bandwidths and
/// ranges (which fix the grid), then for their densities.
fn distances_each(
    xc: &[f64],
    n_imfs: usize,
    each: Each,
    cfg: &ScreenConfig,
) -> Result<Vec<f64>, Error> {
    if n_imfs == 0 || xc.len() < 2 {
        return Ok(vec![f64::NAN; n_imfs]);
    }
    let range = |s: &[f64], lo: &mut f64, hi: &mut f64| {
        for &v in s {
            *lo = lo.min(v);
            *hi = hi.max(v);
        }
    };
    let mut hs: Vec<f64> = vec![bandwidth(xc, cfg.bandwidth)];
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    range(xc, &mut lo, &mut hi);
    each(&mut |_, imf| {
        hs.push(bandwidth(imf, cfg.bandwidth));
        range(imf, &mut lo, &mut hi);
    })?;
    let hmax = hs.iter().cloned().fold(0.0, f64::max);
    lo -= 3.0 * hmax;
    hi += 3.0 * hmax;
    let g = cfg.kde_grid.max(16);
    let dx = if hi > lo {
        (hi - lo) / (g - 1) as f64
    } else {
        1.0
    };
    let mut planner = FftPlanner::new();
    let px = kde_on_grid(xc, hs[0], lo, dx, g, &mut planner);
    let mut out = Vec::with_capacity(n_imfs);
    each(&mut |i, imf| {
        let pi = kde_on_grid(imf, hs[i + 1], lo, dx, g, &mut planner);
        // Masses per grid point: sum sqrt(p_x p_i) dx with the dx inside.
        let bc: f64 = px.iter().zip(&pi).map(|(a, b)| (a * b).sqrt()).sum::<f64>();
        out.push(-bc.max(f64::MIN_POSITIVE).ln());
    })?;
    Ok(out)
}

/// The power spectrum |X_f|^2, f = 0..=L/2, of the centred `x` zero-padded to
/// L = [`fft_len`](2N - 1), and L.
fn power_spectrum(x: &[f64], plans: &Plans) -> (Vec<f64>, usize) {
    let n = x.len();
    let m = x.iter().sum::<f64>() / n.max(1) as f64;
    let l = fft_len(2 * n.max(1) - 1);
    let fwd = plans.forward(l);
    let mut a = fwd.make_input_vec();
    // The ACF does not depend on the scale: dividing by the largest deviation
    // keeps the squared (and, for the variance, fourth-power) spectrum from
    // overflowing or underflowing.
    let s = x.iter().fold(0.0f64, |a, v| a.max((v - m).abs()));
    let s = if s > 0.0 && s.is_finite() { s } else { 1.0 };
    a.iter_mut().zip(x).for_each(|(o, &v)| *o = (v - m) / s);
    let mut spec = fwd.make_output_vec();
    fwd.process(&mut a, &mut spec)
        .expect("buffer lengths from the plan");
    (spec.iter().map(|c| c.norm_sqr()).collect(), l)
}

/// Biased normalised ACF rho(0..=maxlag) by FFT. O(N log N).
pub fn acf(x: &[f64], maxlag: usize, plans: &Plans) -> Vec<f64> {
    let n = x.len();
    let (power, l) = power_spectrum(x, plans);
    let inv = plans.inverse(l);
    let mut spec: Vec<Complex<f64>> = power.iter().map(|&p| Complex::new(p, 0.0)).collect();
    let mut c = inv.make_output_vec();
    inv.process(&mut spec, &mut c)
        .expect("buffer lengths from the plan");
    let c0 = c[0];
    (0..=maxlag.min(n.saturating_sub(1)))
        .map(|k| {
            if c0 > 0.0 {
                c[k] / c0
            } else if k == 0 {
                1.0
            } else {
                0.0
            }
        })
        .collect()
}

/// Variance of rho(1..=maxlag) (population variance about its mean): over all
/// lags by Parseval (module doc), else from the ACF itself.
fn acf_variance_of(x: &[f64], maxlag: usize, plans: &Plans) -> f64 {
    let n = x.len();
    let maxlag = maxlag.min(n.saturating_sub(1));
    if maxlag == 0 {
        return 0.0;
    }
    if maxlag < n - 1 {
        let r = acf(x, maxlag, plans);
        let v = &r[1..];
        let m = v.iter().sum::<f64>() / v.len() as f64;
        return v.iter().map(|a| (a - m) * (a - m)).sum::<f64>() / v.len() as f64;
    }
    let (power, l) = power_spectrum(x, plans);
    // c_0 = (1/L) sum_f |X_f|^2 and (1/L) sum_f |X_f|^4 over the full spectrum:
    // the bins 1..L/2 - 1 stand for two each (real input), 0 and L/2 for one.
    let (mut s2, mut s4) = (0.0, 0.0);
    for (f, &p) in power.iter().enumerate() {
        let w = if f == 0 || f == l / 2 { 1.0 } else { 2.0 };
        s2 += w * p;
        s4 += w * p * p;
    }
    let c0 = s2 / l as f64;
    if !(c0 > 0.0) {
        return 0.0;
    }
    let sum_rho = 0.5 * (power[0] - c0) / c0;
    let sum_rho2 = (0.5 * (s4 / l as f64 - c0 * c0) / (c0 * c0)).max(0.0);
    let m = sum_rho / maxlag as f64;
    (sum_rho2 / maxlag as f64 - m * m).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn silverman_quartiles_are_those_of_the_sorted_series() {
        // Every length from 1 to 40 (the quartile indices coincide for the
        // shortest), values with ties: the selected quartiles against a sort.
        for n in 1..=40usize {
            let x: Vec<f64> = (0..n)
                .map(|i| ((i * 7919 + 13) % 17) as f64 * 0.3 - 2.0)
                .collect();
            let mut sorted = x.clone();
            sorted.sort_by(f64::total_cmp);
            let (i1, i3) = (
                ((n - 1) as f64 * 0.25) as usize,
                ((n - 1) as f64 * 0.75) as usize,
            );
            let iqr = sorted[i3] - sorted[i1];
            let m = x.iter().sum::<f64>() / n as f64;
            let sd =
                (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n as f64 - 1.0).max(1.0)).sqrt();
            let spread = if iqr > 0.0 { sd.min(iqr / 1.349) } else { sd };
            let expect = 0.9 * spread * (n as f64).powf(-0.2);
            let got = bandwidth(&x, Bandwidth::Silverman);
            assert!(
                (got - expect).abs() <= 1e-12 * expect.abs().max(1e-300),
                "n {n}: {got} vs {expect}"
            );
        }
    }

    #[test]
    fn acf_matches_direct_sum() {
        let x: Vec<f64> = (0..300)
            .map(|i| ((i * 31 % 17) as f64).sin() + 0.01 * i as f64)
            .collect();
        let r = acf(&x, 20, &Plans::new());
        let m = x.iter().sum::<f64>() / 300.0;
        let c = |k: usize| {
            (0..300 - k)
                .map(|t| (x[t] - m) * (x[t + k] - m))
                .sum::<f64>()
        };
        for k in 0..=20 {
            assert!((r[k] - c(k) / c(0)).abs() < 1e-12, "lag {k}");
        }
    }

    #[test]
    fn acf_variance_over_all_lags_matches_the_acf() {
        // The Parseval form (all lags) against the variance of the ACF itself,
        // on noise, a tone, and odd and even lengths.
        let plans = Plans::new();
        for n in [2usize, 3, 17, 300, 1001] {
            for tone in [false, true] {
                let x: Vec<f64> = (0..n)
                    .map(|i| {
                        let noise = ((i * 7919 + 13) % 1009) as f64 / 1009.0 - 0.5;
                        if tone {
                            (0.07 * i as f64).sin() + 0.1 * noise
                        } else {
                            noise
                        }
                    })
                    .collect();
                let r = acf(&x, n - 1, &plans);
                let v = &r[1..];
                let m = v.iter().sum::<f64>() / v.len() as f64;
                let direct = v.iter().map(|a| (a - m) * (a - m)).sum::<f64>() / v.len() as f64;
                let fast = acf_variance_of(&x, n - 1, &plans);
                assert!(
                    (fast - direct).abs() <= 1e-12 * direct.max(1e-3),
                    "n {n}, tone {tone}: {fast} vs {direct}"
                );
            }
        }
        assert_eq!(acf_variance_of(&[1.0], 0, &plans), 0.0);
        assert_eq!(acf_variance_of(&[2.0; 50], 49, &plans), 0.0);
    }

    #[test]
    fn kde_integrates_to_one_and_identical_series_have_zero_distance() {
        let x: Vec<f64> = (0..5000)
            .map(|i| ((i * 7919 % 1000) as f64 / 1000.0 - 0.5) * 2.0)
            .collect();
        let cfg = ScreenConfig::default();
        let d =
            bhattacharyya_distances(&x, &[x.clone(), x.iter().map(|v| v * 0.1).collect()], &cfg);
        assert!(d[0].abs() < 1e-9, "{d:?}");
        assert!(d[1] > 0.3, "{d:?}");
    }

    #[test]
    fn largest_jump_is_one_based() {
        assert_eq!(largest_jump(&[0.1, 0.2, 1.5, 1.6]), 2);
        assert_eq!(largest_jump(&[0.3]), 0);
    }
}
