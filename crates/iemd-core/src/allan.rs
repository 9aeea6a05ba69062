//! Allan deviation of rate data and the five IEEE Std 952 noise coefficients.
//!
//! # Conventions
//!
//! Input is *rate* (frequency-type) data `y_i`, i = 0..N-1, in deg/s, sampled at
//! `fs` Hz; tau = m / fs seconds with m an integer number of samples. The angle
//! (phase-type) series is the cumulative sum with a leading zero,
//!
//! ```text
//! x_0 = 0,   x_k = sum_{i<k} y_i / fs      (k = 0..N, deg)
//! ```
//!
//! exactly as allantools' `frequency2phase` builds it.
//!
//! **Overlapping Allan variance** (IEEE Std 1139, NIST SP 1065 eq. 11):
//!
//! ```text
//! sigma^2(tau) = 1 / (2 tau^2 (N - 2m + 1)) * sum_{k=0}^{N-2m} (x_{k+2m} - 2 x_{k+m} + x_k)^2
//! ```
//!
//! with `N - 2m + 1` terms. Because `x` is built once, each tau costs O(N) (one
//! pass of three loads, a multiply and an add per term); the whole set costs
//! O(N * #taus). The mean of `y` is removed before the cumulative sum: the second
//! difference annihilates a linear `x`, so the result is unchanged in exact
//! arithmetic, and the running sum stays small, which keeps rounding error at
//! the level of the noise rather than of the bias times N.
//!
//! **Non-overlapping Allan variance** ([`adev`]): the same sum taken with stride
//! m, floor(N/m) - 1 terms; kept for the classical NBS-14 checks.
//!
//! **Confidence interval**: sigma^2 * edf / sigma_hat^2 is taken as chi-squared
//! with `edf` equivalent degrees of freedom, the white-FM approximation of
//! Howe, Allan and Barnes (1981) (NIST SP 1065 table 5, with `M = N + 1` phase
//! points):
//!
//! ```text
//! edf = (3 (M - 1) / (2 m) - 2 (M - 2) / M) * 4 m^2 / (4 m^2 + 5)
//! ```
//!
//! clamped below at 1, so the interval for a confidence `c` is
//! `[sigma_hat sqrt(edf / chi2_{(1+c)/2}), sigma_hat sqrt(edf / chi2_{(1-c)/2})]`.
//!
//! **Noise coefficients** (IEEE Std 952-1997 annex C): least squares on
//!
//! ```text
//! sigma^2(tau) = sum_{n=-2..2} C_n tau^n
//! Q = sqrt(C_-2 / 3)   angle (quantisation) noise,   deg
//! N = sqrt(C_-1)       angle random walk,            deg/s^0.5 -> deg/h^0.5 (x 60)
//! B = sqrt(C_0)/0.6643 bias instability,             deg/s     -> deg/h     (x 3600)
//! K = sqrt(3 C_1)      rate random walk,             deg/s^1.5 -> deg/h^1.5 (x 216000)
//! R = sqrt(2 C_2)      rate ramp,                    deg/s^2   -> deg/h^2   (x 3600^2)
//! ```
//!
//! See [`fit_coefficients`] for the weighting and how a negative `C_n` is handled,
//! and [`slope_readings`] for the graphical readings.
//!
//! **Band limit.** The five terms describe the sensor's noise over the band
//! it passes. Most MEMS gyros low-pass their output on chip (a digital
//! low-pass filter with a corner of a fraction of the output rate, an
//! MPU-6050's 20 Hz at 100 Hz, say): below about two periods of the corner
//! the clusters average noise that the filter has already smoothed, and the
//! curve lies below the white-noise line, rising from the shortest tau (with
//! a 2nd-order 20 Hz Butterworth at 100 Hz: 0.107, 0.151, 0.137 deg/s at
//! 0.01, 0.02, 0.04 s where the unfiltered noise gives 0.302, 0.214, 0.151).
//! No term of the model does that, and the shortest taus weigh most in the
//! fit (their degrees of freedom), so fitted through them N came out 0.59
//! deg/h^0.5 and B 559 deg/h for a sensor of 1.8 and about 100. So the fit
//! and the +1/2 reading start past that part of the curve ([`band_start`]):
//! from the shortest tau on, a point is left out while sigma^2 tau grows by
//! more than [`BAND_RISE`] = 1.25 times per octave to the next one, up to
//! tau = [`BAND_TAU_MAX`] = 1 s, and then the point where the rise ends (the
//! knee, still below the white line). Within one octave of tau, sigma^2 tau
//! is constant for white noise, halves for quantisation noise and doubles
//! for flicker noise, so the first octaves of a sensor that shows its white
//! noise (every MEMS gyro at these taus) rise only where the band ends; the
//! same filtered noise then gives N 1.73 and B 111 deg/h, its unfiltered
//! form 1.80 and 104 (3dm-10a, 30 min at 100 Hz, octave taus: the fit from
//! 0.08 s instead of 0.01 s; without the knee's point, from 0.04 s, N 1.67
//! and B 121). The shortest tau fitted is reported (`from_tau_s`).

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use statrs::distribution::{ChiSquared, ContinuousCDF, Normal};

use crate::error::{Error, check_finite};

/// ADEV floor of flicker rate noise per unit B: sqrt(2 ln 2 / pi) (IEEE Std 952).
pub const FLICKER_FLOOR: f64 = 0.6643;

/// Default confidence of the interval: one sigma of a normal distribution.
pub const DEFAULT_CONFIDENCE: f64 = 0.683;

const SQRT_S_PER_H: f64 = 60.0;
const S_PER_H: f64 = 3600.0;

/// Which averaging times to evaluate, as sample counts m (tau = m / fs).
///
/// Every set is limited to `1 <= m <= (N - 1) / 2`, so each tau has at least
/// two terms.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TauSet {
    /// m = 1, 2, 4, 8, ...
    Octave,
    /// m = 1, 2, 5, 10, 20, 50, ... (1-2-5 per decade).
    Decade,
    /// `n` points log-spaced from m = 1 to the largest m, rounded to integers
    /// and deduplicated (so fewer than `n` at short records).
    Log(usize),
    /// Every m from 1 to the largest: O(N^2) in total, for short records only.
    All,
    /// Explicit sample counts, used as given (sorted, deduplicated).
    Samples(Vec<usize>),
}

impl TauSet {
    /// Parses `octave`, `decade`, `all` or a number of log-spaced points.
    pub fn parse(s: &str) -> Result<Self, Error> {
        match s.trim().to_ascii_lowercase().as_str() {
            "octave" => Ok(TauSet::Octave),
            "decade" => Ok(TauSet::Decade),
            "all" => Ok(TauSet::All),
            other => match other.parse::<usize>() {
                Ok(n) if n >= 1 => Ok(TauSet::Log(n)),
                _ => Err(Error::Config {
                    field: "taus",
                    value: s.to_string(),
                    reason: "expected octave, decade, all or a positive number of log-spaced points",
                }),
            },
        }
    }

    /// The sample counts m of this set for a record of `n` samples, ascending.
    pub fn samples(&self, n: usize) -> Result<Vec<usize>, Error> {
        if n < 3 {
            return Err(Error::TooShort {
                len: n,
                min: 3,
                what: "Allan deviation",
            });
        }
        let m_max = (n - 1) / 2;
        let mut ms: Vec<usize> = match self {
            TauSet::Octave => std::iter::successors(Some(1usize), |m| m.checked_mul(2))
                .take_while(|&m| m <= m_max)
                .collect(),
            TauSet::Decade => {
                let mut v = Vec::new();
                let mut decade = 1usize;
                'outer: loop {
                    for k in [1, 2, 5] {
                        let m = k * decade;
                        if m > m_max {
                            break 'outer;
                        }
                        v.push(m);
                    }
                    decade *= 10;
                }
                v
            }
            TauSet::Log(points) => {
                let points = (*points).max(1);
                if points == 1 || m_max == 1 {
                    vec![1]
                } else {
                    let step = (m_max as f64).ln() / (points - 1) as f64;
                    (0..points)
                        .map(|i| ((i as f64 * step).exp().round() as usize).clamp(1, m_max))
                        .collect()
                }
            }
            TauSet::All => (1..=m_max).collect(),
            TauSet::Samples(v) => {
                if let Some(&bad) = v.iter().find(|&&m| m == 0 || m > m_max) {
                    return Err(Error::Config {
                        field: "taus",
                        value: bad.to_string(),
                        reason: "each averaging length m must satisfy 1 <= m <= (N - 1) / 2",
                    });
                }
                v.clone()
            }
        };
        ms.sort_unstable();
        ms.dedup();
        if ms.is_empty() {
            return Err(Error::Config {
                field: "taus",
                value: format!("{self:?}"),
                reason: "no averaging time fits the record",
            });
        }
        Ok(ms)
    }
}

/// Allan deviation of one axis at a set of averaging times (columns of equal length).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AllanDeviation {
    /// Sampling rate of the input, Hz.
    pub fs: f64,
    /// Number of input samples.
    pub n_samples: usize,
    /// Averaging length in samples.
    pub m: Vec<usize>,
    /// Averaging time tau = m / fs, s.
    pub tau: Vec<f64>,
    /// Allan deviation, in the units of the input (deg/s for gyro rates).
    pub adev: Vec<f64>,
    /// Number of second-difference terms in each estimate.
    pub n_terms: Vec<usize>,
    /// Equivalent degrees of freedom (white-FM model).
    pub edf: Vec<f64>,
    /// Lower confidence bound of `adev`.
    pub ci_low: Vec<f64>,
    /// Upper confidence bound of `adev`.
    pub ci_high: Vec<f64>,
    /// Confidence level of the bounds (e.g. 0.683).
    pub confidence: f64,
}

fn validate(y: &[f64], fs: f64) -> Result<(), Error> {
    if y.is_empty() {
        return Err(Error::EmptyInput);
    }
    if !(fs.is_finite() && fs > 0.0) {
        return Err(Error::SampleRate(fs));
    }
    check_finite(y, None)
}

/// Angle series in samples of y / `scale`: x_0 = 0, x_k = sum_{i<k} (y_i /
/// scale - mean y / scale). O(N), N+1 values. (The 1/fs factor cancels
/// against tau = m/fs and is applied by the callers.)
fn phase_in_samples(y: &[f64], scale: f64) -> Vec<f64> {
    let mean = y.iter().map(|v| v / scale).sum::<f64>() / y.len() as f64;
    let mut x = Vec::with_capacity(y.len() + 1);
    let mut acc = 0.0;
    x.push(0.0);
    for &v in y {
        acc += v / scale - mean;
        x.push(acc);
    }
    x
}

/// A power of two near the largest |y|, by which `y` is divided before the
/// squares are summed (and the deviations multiplied after): exact in
/// floating point, so the result is unchanged where nothing overflows or
/// underflows, while values near 1e-160 (whose squares fall below the normal
/// range and lose digits) or 1e160 (whose squares overflow) keep full
/// precision. 1 for a series of zeros; at least 2^-1022 (the smallest normal
/// power, which `powi` still forms exactly), so subnormal data are scaled up.
fn power_of_two_scale(y: &[f64]) -> f64 {
    let top = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if top > 0.0 && top.is_finite() {
        2f64.powi((top.log2().floor() as i32).clamp(-1022, 1023))
    } else {
        1.0
    }
}

/// Sum of squared second differences of `x` at lag m with stride `stride`, and the
/// number of terms. O(#terms).
fn second_difference_sum(x: &[f64], m: usize, stride: usize) -> (f64, usize) {
    let n_terms = (x.len() - 2 * m - 1) / stride + 1;
    let mut s = 0.0;
    if stride == 1 {
        let (x0, x1, x2) = (
            &x[..n_terms],
            &x[m..m + n_terms],
            &x[2 * m..2 * m + n_terms],
        );
        // Four partial sums: breaks the add dependency chain (about 3x faster at
        // 1e7 samples) and adds pairwise-like accuracy.
        let mut acc = [0.0f64; 4];
        let mut it0 = x0.chunks_exact(4);
        let mut it1 = x1.chunks_exact(4);
        let mut it2 = x2.chunks_exact(4);
        for ((a, b), c) in (&mut it0).zip(&mut it1).zip(&mut it2) {
            for j in 0..4 {
                let d = c[j] - 2.0 * b[j] + a[j];
                acc[j] += d * d;
            }
        }
        for ((a, b), c) in it0
            .remainder()
            .iter()
            .zip(it1.remainder())
            .zip(it2.remainder())
        {
            let d = c - 2.0 * b + a;
            acc[0] += d * d;
        }
        s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    } else {
        for k in (0..n_terms).map(|i| i * stride) {
            let d = x[k + 2 * m] - 2.0 * x[k + m] + x[k];
            s += d * d;
        }
    }
    (s, n_terms)
}

/// White-FM equivalent degrees of freedom of the overlapping ADEV (module doc),
/// for `n` rate samples (n + 1 phase points) at averaging length m; at least 1.
pub fn edf_white_fm(n: usize, m: usize) -> f64 {
    let big_m = (n + 1) as f64;
    let m = m as f64;
    let edf = (3.0 * (big_m - 1.0) / (2.0 * m) - 2.0 * (big_m - 2.0) / big_m) * 4.0 * m * m
        / (4.0 * m * m + 5.0);
    edf.max(1.0)
}

/// Quantile of the chi-squared distribution with `dof` degrees of freedom.
///
/// Up to 100 dof: bisection on ln x of statrs' chi-squared CDF (regularised
/// incomplete gamma) to 1e-13 relative, about 60 CDF calls. statrs 0.18's own
/// `inverse_cdf` is not used because it returns NaN in the tails at small dof
/// (seen: p = 0.025, dof = 1). Above 100 dof the Wilson-Hilferty cube-root
/// normal approximation is used, whose relative error there is below 1e-4 (far
/// below the width of any interval it yields), which avoids slow CDF series at
/// the millions of dof that long records reach.
pub fn chi2_quantile(p: f64, dof: f64) -> f64 {
    let z = Normal::new(0.0, 1.0).expect("unit normal").inverse_cdf(p);
    let h = 2.0 / (9.0 * dof);
    let wilson_hilferty = dof * (1.0 - h + z * h.sqrt()).max(1e-3).powi(3);
    if dof > 100.0 {
        return wilson_hilferty;
    }
    let dist = ChiSquared::new(dof).expect("dof is finite and positive");
    let (mut lo, mut hi) = (wilson_hilferty.ln() - 1.0, wilson_hilferty.ln() + 1.0);
    while dist.cdf(lo.exp()) > p && lo > -700.0 {
        lo -= 2.0;
    }
    while dist.cdf(hi.exp()) < p && hi < 700.0 {
        hi += 2.0;
    }
    while hi - lo > 1e-13 {
        let mid = 0.5 * (lo + hi);
        if dist.cdf(mid.exp()) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (0.5 * (lo + hi)).exp()
}

fn confidence_bounds(adev: f64, edf: f64, confidence: f64) -> (f64, f64) {
    let lo_p = 0.5 * (1.0 + confidence);
    let hi_p = 0.5 * (1.0 - confidence);
    (
        adev * (edf / chi2_quantile(lo_p, edf)).sqrt(),
        adev * (edf / chi2_quantile(hi_p, edf)).sqrt(),
    )
}

/// Overlapping Allan deviation of rate data `y` at `fs` Hz, with 68.3 % confidence
/// bounds. Cost O(N * #taus) time, N + 1 values of memory (module doc for formulas).
pub fn oadev(y: &[f64], fs: f64, taus: &TauSet) -> Result<AllanDeviation, Error> {
    oadev_with_confidence(y, fs, taus, DEFAULT_CONFIDENCE)
}

/// [`oadev`] with a chosen confidence level in (0, 1).
pub fn oadev_with_confidence(
    y: &[f64],
    fs: f64,
    taus: &TauSet,
    confidence: f64,
) -> Result<AllanDeviation, Error> {
    allan_impl(y, fs, taus, confidence, true)
}

/// Non-overlapping (classical) Allan deviation: stride m, floor(N/m) - 1 terms.
/// Confidence bounds use edf = number of terms (independent differences for white FM).
pub fn adev(y: &[f64], fs: f64, taus: &TauSet) -> Result<AllanDeviation, Error> {
    allan_impl(y, fs, taus, DEFAULT_CONFIDENCE, false)
}

fn allan_impl(
    y: &[f64],
    fs: f64,
    taus: &TauSet,
    confidence: f64,
    overlapping: bool,
) -> Result<AllanDeviation, Error> {
    validate(y, fs)?;
    if !(confidence > 0.0 && confidence < 1.0) {
        return Err(Error::Config {
            field: "confidence",
            value: confidence.to_string(),
            reason: "must lie strictly between 0 and 1",
        });
    }
    let ms = taus.samples(y.len())?;
    let scale = power_of_two_scale(y);
    let x = phase_in_samples(y, scale);
    let n = y.len();
    let mut out = AllanDeviation {
        fs,
        n_samples: n,
        m: Vec::with_capacity(ms.len()),
        tau: Vec::with_capacity(ms.len()),
        adev: Vec::with_capacity(ms.len()),
        n_terms: Vec::with_capacity(ms.len()),
        edf: Vec::with_capacity(ms.len()),
        ci_low: Vec::with_capacity(ms.len()),
        ci_high: Vec::with_capacity(ms.len()),
        confidence,
    };
    // The averaging times are independent passes over the phase: run side
    // by side (each sum keeps its own order, so the result does not depend on
    // the number of threads).
    let sums = crate::parallel::map(&ms, |&m| {
        second_difference_sum(&x, m, if overlapping { 1 } else { m })
    });
    for (m, (s, n_terms)) in ms.into_iter().zip(sums) {
        // x is in samples: sigma^2 = s / (fs^2 tau^2 2 n) = s / (2 m^2 n).
        let mf = m as f64;
        let dev = scale * (s / (2.0 * mf * mf * n_terms as f64)).sqrt();
        let edf = if overlapping {
            edf_white_fm(n, m)
        } else {
            n_terms as f64
        };
        let (lo, hi) = confidence_bounds(dev, edf, confidence);
        out.m.push(m);
        out.tau.push(mf / fs);
        out.adev.push(dev);
        out.n_terms.push(n_terms);
        out.edf.push(edf);
        out.ci_low.push(lo);
        out.ci_high.push(hi);
    }
    Ok(out)
}

/// [`oadev`] of several axes, in parallel across axes (see [`crate::parallel`]).
pub fn oadev_axes(axes: &[&[f64]], fs: f64, taus: &TauSet) -> Result<Vec<AllanDeviation>, Error> {
    if let Some((axis, a)) = axes
        .iter()
        .enumerate()
        .find(|(_, a)| a.len() != axes[0].len())
    {
        return Err(Error::AxisLength {
            first: axes[0].len(),
            axis,
            len: a.len(),
        });
    }
    let results = crate::parallel::map(axes, |a| oadev(a, fs, taus));
    results
        .into_iter()
        .enumerate()
        .map(|(i, r)| {
            r.map_err(|e| match e {
                Error::NonFinite { index, value, .. } => Error::NonFinite {
                    index,
                    axis: Some(i),
                    value,
                },
                other => other,
            })
        })
        .collect()
}

/// The five IEEE Std 952 coefficients. `None` means the term is not identified
/// (its least-squares C_n came out negative, so the term was dropped).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NoiseCoefficients {
    /// Quantisation noise Q, deg.
    pub q_deg: Option<f64>,
    /// Angle random walk N, deg/h^0.5.
    pub n_deg_per_sqrt_h: Option<f64>,
    /// Bias instability B, deg/h.
    pub b_deg_per_h: Option<f64>,
    /// Rate random walk K, deg/h^1.5.
    pub k_deg_per_h_1p5: Option<f64>,
    /// Rate ramp R, deg/h^2.
    pub r_deg_per_h2: Option<f64>,
    /// The fitted C_-2..C_2 in input units ((deg/s)^2 s^n); `None` where dropped.
    pub c: [Option<f64>; 5],
    /// Number of taus used in the fit.
    pub n_taus: usize,
    /// The shortest tau (s) in the fit: the shorter ones are the band-limited
    /// start of the curve (module doc, "Band limit").
    #[serde(default)]
    pub from_tau_s: f64,
}

/// Per octave of tau, the growth of sigma^2 tau above which the start of the
/// curve is band-limited (module doc, "Band limit").
pub const BAND_RISE: f64 = 1.25;

/// The longest tau (s) taken as the start of the curve.
pub const BAND_TAU_MAX: f64 = 1.0;

/// The first of the points (tau, sigma^2), ascending in tau, past the
/// band-limited start of the curve (module doc, "Band limit"); at most
/// `len - 2`, so two points always remain.
pub fn band_start(tau: &[f64], var: &[f64]) -> usize {
    let mut i = 0;
    while i + 2 < tau.len() && tau[i + 1] <= BAND_TAU_MAX {
        let octaves = (tau[i + 1] / tau[i]).log2();
        let growth = (var[i + 1] * tau[i + 1]) / (var[i] * tau[i]);
        if octaves > 0.0 && growth.powf(1.0 / octaves) > BAND_RISE {
            i += 1;
        } else {
            break;
        }
    }
    // The point where the rise ends is still below the white line (the knee).
    if i > 0 && i + 2 < tau.len() { i + 1 } else { i }
}

/// Readings off the ADEV curve the way they are taken by eye (IEEE Std 952 annex C).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SlopeReadings {
    /// N: the -1/2 line through the point whose local slope is nearest -1/2,
    /// read at tau = 1 s; deg/h^0.5. `None` if no local slope is within 0.25 of -1/2.
    pub n_deg_per_sqrt_h: Option<f64>,
    /// The tau (s) of the point the -1/2 line goes through.
    pub n_tau_s: Option<f64>,
    /// B = minimum ADEV / 0.6643, deg/h (`None` only without a positive ADEV).
    pub b_deg_per_h: Option<f64>,
    /// False when the minimum is the longest tau and the curve is still falling
    /// there (local slope below -1/4): the floor is not reached and the value is
    /// only an upper bound of B.
    pub b_floor_reached: bool,
    /// The tau (s) of the minimum.
    pub b_tau_s: Option<f64>,
    /// K: the +1/2 line through the point whose local slope is nearest +1/2,
    /// read at tau = 3 s; deg/h^1.5. `None` if no local slope is within 0.25 of +1/2.
    pub k_deg_per_h_1p5: Option<f64>,
    /// The tau (s) of the point the +1/2 line goes through.
    pub k_tau_s: Option<f64>,
}

/// Coefficients and readings of one axis, with the Allan deviation they come from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NoiseReport {
    pub allan: AllanDeviation,
    pub coefficients: NoiseCoefficients,
    pub readings: SlopeReadings,
    /// Narrow-band components above the noise floor
    /// ([`crate::noise_model::spectral_lines`]): part of the sensor's noise
    /// when the record is static.
    #[serde(default)]
    pub lines: Vec<crate::noise_model::SpectralLine>,
}

/// Weighted least squares of sigma^2(tau) = sum_{n=-2..2} C_n tau^n on the
/// points of `av`, and the five coefficients (module doc for the conversions).
///
/// Weighting: the estimate sigma_hat^2 is roughly sigma^2 chi2(edf)/edf, so its
/// variance is 2 sigma^4 / edf; each point gets weight edf / sigma^4, i.e. the
/// fit minimises sum edf_i ((model_i - sigma_hat_i^2) / sigma_i^2)^2, relative
/// residuals counted by their degrees of freedom. sigma_i^2 is first the estimate
/// itself, then (three reweighting passes) the fitted model, which removes the
/// bias towards low estimates that data weights carry.
///
/// Negative terms: a term whose C_n is negative is dropped and the rest refitted
/// (most negative first), until every kept C_n is positive; dropped terms are
/// `None`. Cost: O(#taus) per pass; each solve is a 5x5 system.
pub fn fit_coefficients(av: &AllanDeviation) -> Result<NoiseCoefficients, Error> {
    let pts: Vec<(f64, f64, f64)> = av
        .tau
        .iter()
        .zip(&av.adev)
        .zip(&av.edf)
        .filter(|((_, a), _)| **a > 0.0)
        .map(|((&t, &a), &e)| (t, a * a, e))
        .collect();
    if av.tau.len() < 2 {
        // Octave taus need m = 1, 2 <= (n - 1) / 2; a longer record was given
        // fewer than two taus.
        return Err(if av.n_samples < 5 {
            Error::TooShort {
                len: av.n_samples,
                min: 5,
                what: "the noise-coefficient fit (two averaging times)",
            }
        } else {
            Error::Config {
                field: "taus",
                value: av.tau.len().to_string(),
                reason: "the noise-coefficient fit needs at least 2 averaging times",
            }
        });
    }
    if pts.len() < 2 {
        return Err(Error::FlatAllan {
            zero: av.tau.len() - pts.len(),
            taus: av.tau.len(),
        });
    }
    let tau: Vec<f64> = pts.iter().map(|p| p.0).collect();
    let var: Vec<f64> = pts.iter().map(|p| p.1).collect();
    let pts = &pts[band_start(&tau, &var)..];
    let mut active = [true; 5];
    let c = loop {
        let mut c = solve_weighted(pts, &active, None);
        for _ in 0..3 {
            c = solve_weighted(pts, &active, Some(&c));
        }
        let worst = (0..5)
            .filter(|&i| active[i])
            .min_by(|&a, &b| c[a].total_cmp(&c[b]));
        match worst {
            Some(i) if c[i] <= 0.0 => active[i] = false,
            _ => break c,
        }
        if !active.iter().any(|&a| a) {
            break c;
        }
    };
    let cn: [Option<f64>; 5] = std::array::from_fn(|i| (active[i] && c[i] > 0.0).then_some(c[i]));
    Ok(NoiseCoefficients {
        q_deg: cn[0].map(|v| (v / 3.0).sqrt()),
        n_deg_per_sqrt_h: cn[1].map(|v| v.sqrt() * SQRT_S_PER_H),
        b_deg_per_h: cn[2].map(|v| v.sqrt() / FLICKER_FLOOR * S_PER_H),
        k_deg_per_h_1p5: cn[3].map(|v| (3.0 * v).sqrt() * S_PER_H * SQRT_S_PER_H),
        r_deg_per_h2: cn[4].map(|v| (2.0 * v).sqrt() * S_PER_H * S_PER_H),
        c: cn,
        n_taus: pts.len(),
        from_tau_s: pts[0].0,
    })
}

/// One weighted least-squares solve over the active powers tau^-2..tau^2, by a
/// Householder QR (nalgebra) of the column-equilibrated weighted design. QR rather
/// than Cholesky of the normal equations: the powers of tau over several decades
/// make columns that are far from orthogonal even after equilibration, and the
/// normal equations would square that condition number, where QR works with it as
/// it is; the design is at most a few hundred rows by 5, so the cost is nothing
/// beside the Allan deviation it fits. Inactive terms are zero, and so is a term whose
/// column is numerically dependent on the ones before it (|R_jj|^2 <= 1e-13, the
/// columns having unit norm): it is dropped and the rest solved again.
fn solve_weighted(
    pts: &[(f64, f64, f64)],
    active: &[bool; 5],
    model: Option<&[f64; 5]>,
) -> [f64; 5] {
    let mut idx: Vec<usize> = (0..5).filter(|&i| active[i]).collect();
    // Row weights sqrt(edf) / sigma_i^2 (fit_coefficients) and the weighted powers.
    let w: Vec<f64> = pts
        .iter()
        .map(|&(t, s2, edf)| {
            let scale = match model {
                Some(c) => {
                    let m: f64 = (0..5).map(|i| c[i] * t.powi(i as i32 - 2)).sum();
                    if m > 0.0 { m } else { s2 }
                }
                None => s2,
            };
            edf.sqrt() / scale
        })
        .collect();
    let design = DMatrix::from_fn(pts.len(), 5, |r, i| w[r] * pts[r].0.powi(i as i32 - 2));
    let norms: Vec<f64> = design.column_iter().map(|col| col.norm()).collect();
    let rhs = DVector::from_iterator(pts.len(), pts.iter().zip(&w).map(|(p, w)| w * p.1));
    let mut c = [0.0; 5];
    while !idx.is_empty() {
        if idx.len() > pts.len() {
            // More terms than points: the last ones are dependent on the first.
            idx.truncate(pts.len());
        }
        let p = idx.len();
        let a = DMatrix::from_fn(pts.len(), p, |r, j| design[(r, idx[j])] / norms[idx[j]]);
        let qr = a.qr();
        let r = qr.r();
        if let Some(j) = (0..p).find(|&j| r[(j, j)] * r[(j, j)] <= 1e-13) {
            idx.remove(j);
            continue;
        }
        let mut qtb = rhs.clone();
        qr.q_tr_mul(&mut qtb);
        let Some(sol) = r.solve_upper_triangular(&qtb.rows(0, p)) else {
            break;
        };
        for (j, &i) in idx.iter().enumerate() {
            c[i] = sol[j] / norms[i];
        }
        break;
    }
    c
}

/// Local log-log slope at each point: centred difference inside, one-sided at the ends.
fn local_slopes(tau: &[f64], adev: &[f64]) -> Vec<f64> {
    let n = tau.len();
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            if a == b {
                f64::NAN
            } else {
                (adev[b].ln() - adev[a].ln()) / (tau[b].ln() - tau[a].ln())
            }
        })
        .collect()
}

/// Graphical readings of N, B and K (see [`SlopeReadings`]). O(#taus).
pub fn slope_readings(av: &AllanDeviation) -> SlopeReadings {
    let ok: Vec<usize> = (0..av.tau.len()).filter(|&i| av.adev[i] > 0.0).collect();
    let tau: Vec<f64> = ok.iter().map(|&i| av.tau[i]).collect();
    let dev: Vec<f64> = ok.iter().map(|&i| av.adev[i]).collect();
    let slopes = local_slopes(&tau, &dev);
    // The +1/2 line is not read off the band-limited start of the curve, where
    // it rises from the shortest tau (module doc, "Band limit").
    let var: Vec<f64> = dev.iter().map(|d| d * d).collect();
    let start = band_start(&tau, &var);
    let nearest = |target: f64, from: usize| -> Option<usize> {
        (from..slopes.len())
            .filter(|&i| slopes[i].is_finite() && (slopes[i] - target).abs() < 0.25)
            .min_by(|&a, &b| {
                (slopes[a] - target)
                    .abs()
                    .total_cmp(&(slopes[b] - target).abs())
            })
    };
    let n_at = nearest(-0.5, 0);
    let k_at = nearest(0.5, start);
    let b_at = (0..dev.len()).min_by(|&a, &b| dev[a].total_cmp(&dev[b]));
    let floor_reached =
        b_at.is_some_and(|i| i + 1 < dev.len() || slopes[i].is_nan() || slopes[i] >= -0.25);
    SlopeReadings {
        // sigma = N / sqrt(tau): the line through (tau_i, sigma_i) gives N = sigma_i sqrt(tau_i).
        n_deg_per_sqrt_h: n_at.map(|i| dev[i] * tau[i].sqrt() * SQRT_S_PER_H),
        n_tau_s: n_at.map(|i| tau[i]),
        b_deg_per_h: b_at.map(|i| dev[i] / FLICKER_FLOOR * S_PER_H),
        b_floor_reached: floor_reached,
        b_tau_s: b_at.map(|i| tau[i]),
        // sigma = K sqrt(tau / 3): the value at tau = 3 s is K = sigma_i sqrt(3 / tau_i).
        k_deg_per_h_1p5: k_at.map(|i| dev[i] * (3.0 / tau[i]).sqrt() * S_PER_H * SQRT_S_PER_H),
        k_tau_s: k_at.map(|i| tau[i]),
    }
}

/// Allan deviation at `taus`, the five coefficients, the slope readings and
/// the spectral lines of rate data `y` (deg/s) at `fs` Hz. Cost O(N * #taus)
/// and at most 64 FFTs of up to 2^14 samples for the lines.
pub fn noise_coefficients(y: &[f64], fs: f64, taus: &TauSet) -> Result<NoiseReport, Error> {
    let allan = oadev(y, fs, taus)?;
    let coefficients = fit_coefficients(&allan)?;
    let readings = slope_readings(&allan);
    Ok(NoiseReport {
        allan,
        coefficients,
        readings,
        lines: crate::noise_model::spectral_lines(y, fs),
    })
}

#[cfg(test)]
pub(crate) mod tests;
