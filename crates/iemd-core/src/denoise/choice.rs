//! The `iemd` choice: which candidate denoises this record, decided by a risk
//! estimate that never sees the truth.
//!
//! Risk: even/odd two-fold cross-validation. Each candidate denoises the even
//! samples (a record at fs/2, with its own decomposition, noise levels and
//! calibration) and predicts the odd ones by band-limited half-sample
//! interpolation ([`fractional_shift`]), and vice versa; its risk is the
//! mean squared prediction error over both folds. For noise of variance
//! sigma^2 the risk is about sigma^2 + the estimate's mean squared error, so
//! the order of the risks is the order of the errors, over-smoothing and
//! under-smoothing alike.
//!
//! Rule (`choose`): the candidate of least risk, with one exception that
//! only a user's noise model can trigger. Without a model the record's slow
//! wander (bias instability, rate random walk) is predictable from
//! neighbouring samples, so the cross-validation keeps it as signal; with a
//! model it is noise, and a candidate that rejects it (the record's `mean`,
//! or a `spectral` gate whose noise density holds the model's drift PSD)
//! pays for that in risk: the held-out samples hold the drift. Such a
//! drift-rejecting candidate r is taken when its risk exceeds the least risk
//! (candidate b) by no more than 2 D_t, D_t the drift variance that the model
//! predicts a tracking estimate can follow over the record
//! ([`crate::noise_model`], the trackable drift variance).
//! Why 2 D_t: write the estimates as motion m plus error, b = m + d + e_b (it
//! follows the drift d), r = m + e_r. The risks hold sigma^2 plus the error
//! against m + d: risk(r) - risk(b) = |e_r|^2 + |d|^2 - |e_b|^2, while the
//! errors against the motion alone differ by |e_r|^2 - |e_b|^2 - |d|^2; so r
//! is the better estimate exactly while the risk excess is below 2 |d|^2,
//! whose expectation is 2 D_t. Without a model D_t = 0: the least risk.
//!
//! A guard on the record itself: the even/odd halves hold only what lies
//! below fs/4, so motion that fills the finest scale (a walk) looks to the
//! cross-validation like noise that any candidate may remove, and a level
//! read from such a record is far too high. So the chosen candidate is
//! applied to the record and kept only when the part it removed, mean((x -
//! y)^2), is no more than [`REMOVED_POWER_LIMIT`] = 2 times the noise power
//! sigma^2 (sigma: the model's level, else the stillest windows' level, which
//! motion raises least; plus twice D_t with a model); else the next
//! candidate in order of risk is tried, down to `raw`, which removes nothing.
//! A denoiser that removes more than the noise holds has removed motion.
//!
//! Why no motion well above the noise can come out flat: `mean` (or any
//! near-constant output) is one candidate among the others, never a shortcut.
//! Its risk exceeds that of a candidate that follows the motion by about the
//! motion's variance about its mean minus what that candidate gets wrong; so
//! `mean` is chosen only when the motion's variance is below the best
//! candidate's error (blind: no allowance) or below it plus 2 D_t (with a
//! model): motion of a variance well above the noise level and the model's
//! drift never comes out constant. Steps, ramps, sweeps and bursts are
//! tested exactly so (`denoise::tests`).
//!
//! Determinism: each fold is sequential code summed in a fixed order; the two
//! folds (and, in the parent, the record's decomposition) may run on
//! different threads, with the same result.

use realfft::RealFftPlanner;
use rustfft::{FftPlanner, num_complex::Complex};

use crate::config::Config;
use crate::emd::store::StoredDecomposition;
use crate::error::Error;
use crate::kalman::NoiseFit;
use crate::model;
use crate::noise::{Calibration, calibration};
use crate::noise_model::NoiseModel;
use crate::screen::Class;

use super::level::{Noise, NoiseEstimates, Source};
use super::schemes::{ar_scheme, emd_scheme};
use super::{Candidate, interval, spectral, stft};

/// Smoothing half-widths of the `spectral` candidates (bins).
pub const SPECTRAL_HALF_WIDTHS: [usize; 2] = [2, 16];

/// What a candidate computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    /// Whole-signal gate, smoothing half-width h.
    Spectral(usize),
    /// Short-time gate, window length L.
    Stft(usize),
    /// The slow IMFs and the residue kept as they are (the trailing IMFs whose
    /// energy exceeds [`SLOW_SNR`] times their noise energy W_k sigma^2), the
    /// whole-signal gate of half-width h on the rest.
    SlowSpectral(usize),
    IntervalThreshold,
    ArRts,
    Emd,
    Mean,
    Raw,
}

/// A candidate: what it computes and with which white level.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Cand {
    pub kind: Kind,
    pub source: Source,
}

impl Cand {
    fn uses_level(self) -> bool {
        matches!(
            self.kind,
            Kind::Spectral(_) | Kind::Stft(_) | Kind::SlowSpectral(_) | Kind::IntervalThreshold
        )
    }

    pub fn name(self) -> String {
        let base = match self.kind {
            Kind::Spectral(h) => format!("spectral_{}", 2 * h + 1),
            Kind::Stft(l) => format!("stft_{l}"),
            Kind::SlowSpectral(h) => format!("slow+spectral_{}", 2 * h + 1),
            Kind::IntervalThreshold => "interval_threshold".into(),
            Kind::ArRts => "ar_rts".into(),
            Kind::Emd => "emd".into(),
            Kind::Mean => "mean".into(),
            Kind::Raw => "raw".into(),
        };
        if self.uses_level() {
            format!("{base}@{}", self.source.name())
        } else {
            base
        }
    }

    /// The white level it used, if any.
    pub fn level_source(self) -> Option<Source> {
        (self.uses_level() || self.kind == Kind::Emd).then_some(self.source)
    }

    /// Rejects the model's drift as noise (module doc).
    fn drift_rejecting(self) -> bool {
        self.source == Source::NoiseModel && matches!(self.kind, Kind::Spectral(_))
            || self.kind == Kind::Mean
    }
}

/// The candidates: with a model, every level-using one at the model's level,
/// with and without its drift spectrum; blind, at both record levels.
pub(crate) fn candidates(with_model: bool) -> Vec<Cand> {
    let sources: &[Source] = if with_model {
        &[Source::NoiseModel, Source::NoiseModelWhite]
    } else {
        &[Source::Imf1Median, Source::StillWindows]
    };
    let mut out = Vec::new();
    for &source in sources {
        for h in SPECTRAL_HALF_WIDTHS {
            out.push(Cand {
                kind: Kind::Spectral(h),
                source,
            });
        }
        for h in SPECTRAL_HALF_WIDTHS {
            out.push(Cand {
                kind: Kind::SlowSpectral(h),
                source,
            });
        }
        for l in stft::WINDOWS {
            out.push(Cand {
                kind: Kind::Stft(l),
                source,
            });
        }
        out.push(Cand {
            kind: Kind::IntervalThreshold,
            source,
        });
    }
    for kind in [Kind::ArRts, Kind::Emd, Kind::Mean, Kind::Raw] {
        out.push(Cand {
            kind,
            source: Source::Imf1Median,
        });
    }
    out
}

/// What applying a candidate gives.
pub(crate) struct Applied {
    pub y: Vec<f64>,
    pub model: Option<NoiseFit>,
    pub classes: Vec<Class>,
}

/// Everything a candidate may read about one series.
pub(crate) struct Inputs<'a> {
    pub x: &'a [f64],
    pub fs: f64,
    pub d: &'a StoredDecomposition,
    pub cal: &'a Calibration,
    pub levels: &'a NoiseEstimates,
    pub model: Option<&'a NoiseModel>,
}

pub(crate) fn apply(
    c: Cand,
    inp: &Inputs,
    cfg: &Config,
    planner: &mut RealFftPlanner<f64>,
) -> Result<Applied, Error> {
    let dc = &cfg.denoise;
    let n_imfs = inp.d.n_imfs();
    let sigma = inp.levels.of(c.source);
    let noise = Noise {
        sigma,
        model: if c.source == Source::NoiseModel {
            inp.model
        } else {
            None
        },
        fs: inp.fs,
    };
    let whole = |y: Vec<f64>, class: Class| Applied {
        y,
        model: None,
        classes: vec![class; n_imfs],
    };
    Ok(match c.kind {
        // Whole-signal filters drop no IMF.
        Kind::Spectral(h) => whole(spectral::gate(inp.x, &noise, h, planner), Class::Signal),
        Kind::Stft(l) => whole(stft::gate(inp.x, &noise, l, planner), Class::Signal),
        Kind::SlowSpectral(h) => {
            let mut y = slow_part(inp.d, inp.cal, sigma)?;
            let rest: Vec<f64> = inp.x.iter().zip(&y).map(|(a, b)| a - b).collect();
            let fast = spectral::gate(&rest, &noise, h, planner);
            y.iter_mut().zip(&fast).for_each(|(a, b)| *a += b);
            whole(y, Class::Signal)
        }
        Kind::IntervalThreshold => {
            let (y, classes) = interval::interval_threshold(inp.d, inp.cal, sigma, dc.threshold_c)?;
            Applied {
                y,
                model: None,
                classes,
            }
        }
        Kind::ArRts => {
            let (y, model) = ar_scheme(inp.x, dc);
            Applied {
                y,
                model,
                classes: vec![Class::Signal; n_imfs],
            }
        }
        Kind::Emd => {
            let (y, keep_from) = emd_scheme(inp.d, inp.cal, inp.levels.imf1_median)?;
            Applied {
                y,
                model: None,
                classes: (0..n_imfs)
                    .map(|i| {
                        if i < keep_from {
                            Class::Noise
                        } else {
                            Class::Signal
                        }
                    })
                    .collect(),
            }
        }
        Kind::Mean => whole(vec![model::mean(inp.x); inp.x.len()], Class::Noise),
        Kind::Raw => whole(inp.x.to_vec(), Class::Signal),
    })
}

/// Energy over noise energy above which a trailing IMF is slow motion.
pub const SLOW_SNR: f64 = 30.0;

/// The residue plus the trailing IMFs (from the last backwards) whose energy
/// exceeds `SLOW_SNR` W_k sigma^2.
fn slow_part(d: &StoredDecomposition, cal: &Calibration, sigma: f64) -> Result<Vec<f64>, Error> {
    let n = d.residue.len() as f64;
    let mut energy = Vec::with_capacity(d.n_imfs());
    d.imfs
        .for_each(|_, imf| energy.push(imf.iter().map(|v| v * v).sum::<f64>() / n))?;
    let mut from = energy.len();
    while from > 0 && energy[from - 1] > SLOW_SNR * cal.energy_of(from - 1) * sigma * sigma {
        from -= 1;
    }
    let mut y = d.residue.clone();
    d.imfs.for_each(|k, imf| {
        if k >= from {
            super::schemes::sum_into(&mut y, imf);
        }
    })?;
    Ok(y)
}

/// The decision: the candidates in the rule's order of preference and every
/// candidate's risk.
pub(crate) struct Choice {
    pub order: Vec<Cand>,
    pub candidates: Vec<Candidate>,
    /// The drift allowance D_t used (with a model).
    pub drift_variance: Option<f64>,
}

/// The rule of the module doc, given each candidate's risk and D_t.
pub(crate) fn rule(cands: &[Cand], risks: &[f64], drift_variance: Option<f64>) -> usize {
    let argmin = |keep: &dyn Fn(usize) -> bool| {
        (0..cands.len())
            .filter(|&i| keep(i) && risks[i].is_finite())
            .min_by(|&a, &b| risks[a].total_cmp(&risks[b]))
    };
    let raw = cands.iter().position(|c| c.kind == Kind::Raw).unwrap_or(0);
    let best = argmin(&|_| true).unwrap_or(raw);
    match (drift_variance, argmin(&|i| cands[i].drift_rejecting())) {
        (Some(d), Some(r)) if risks[r] <= risks[best] + 2.0 * d => r,
        _ => best,
    }
}

/// The candidates in the order the rule prefers them: the chosen one first,
/// then by increasing risk (NaN last).
pub(crate) fn preference(cands: &[Cand], risks: &[f64], drift_variance: Option<f64>) -> Vec<usize> {
    let first = rule(cands, risks, drift_variance);
    let mut rest: Vec<usize> = (0..cands.len()).filter(|&i| i != first).collect();
    rest.sort_by(|&a, &b| {
        let key = |i: usize| {
            if risks[i].is_nan() {
                f64::INFINITY
            } else {
                risks[i]
            }
        };
        key(a).total_cmp(&key(b))
    });
    std::iter::once(first).chain(rest).collect()
}

/// Power ratio over the noise level that a candidate's removed part
/// mean((x - y)^2) may not exceed on the record (module doc).
pub const REMOVED_POWER_LIMIT: f64 = 2.0;

/// Whether the part `x - y` a candidate removed is no more than noise: its
/// mean power at most [`REMOVED_POWER_LIMIT`] `sigma^2` plus the drift it may
/// remove (`drift`, 0 blind).
pub(crate) fn admissible(x: &[f64], y: &[f64], sigma: f64, drift: f64) -> bool {
    let removed = x.iter().zip(y).map(|(a, b)| (a - b) * (a - b)).sum::<f64>() / x.len() as f64;
    removed <= REMOVED_POWER_LIMIT * sigma * sigma + 2.0 * drift
}

/// Cross-validates every candidate on `x` (at `fs`) and applies the rule.
pub(crate) fn choose(
    x: &[f64],
    fs: f64,
    cfg: &Config,
    model: Option<&NoiseModel>,
    lean: bool,
) -> Result<Choice, Error> {
    let cands = candidates(model.is_some());
    let risks = cross_validate(x, fs, &cands, cfg, model, lean)?;
    let drift_variance = model.map(|m| m.trackable_drift_variance(x.len() as f64 / fs, fs));
    let order = preference(&cands, &risks, drift_variance)
        .into_iter()
        .map(|i| cands[i])
        .collect();
    Ok(Choice {
        order,
        candidates: cands
            .iter()
            .zip(&risks)
            .map(|(c, &r)| Candidate {
                name: c.name(),
                cv_risk: r,
            })
            .collect(),
        drift_variance,
    })
}

/// Even/odd two-fold cross-validated risk of each candidate; the two folds run
/// in parallel, each summed in a fixed order.
fn cross_validate(
    x: &[f64],
    fs: f64,
    cands: &[Cand],
    cfg: &Config,
    model: Option<&NoiseModel>,
    lean: bool,
) -> Result<Vec<f64>, Error> {
    let even: Vec<f64> = x.iter().step_by(2).copied().collect();
    let odd: Vec<f64> = x.iter().skip(1).step_by(2).copied().collect();
    // Fold 1: fit on even, predict odd at +1/2; fold 2: fit on odd, predict even at -1/2.
    // One after the other for a long record: side by side, with their
    // screening and prediction buffers, they measured 2.2 GB at 1e7 samples
    // (benches/memory.sh), against 1.5 GB.
    let (r1, r2) = crate::parallel::join_if(
        !lean,
        || fold_errors(&even, &odd, 0.5, fs / 2.0, cands, cfg, model, lean),
        || fold_errors(&odd, &even, -0.5, fs / 2.0, cands, cfg, model, lean),
    );
    let (r1, r2) = (r1?, r2?);
    Ok(r1
        .iter()
        .zip(&r2)
        .map(|(a, b)| (a + b) / x.len() as f64)
        .collect())
}

/// Sum of squared prediction errors of each candidate fitted on `train` (at
/// `fs` Hz) and shifted by `shift` samples onto `test`.
#[allow(clippy::too_many_arguments)]
fn fold_errors(
    train: &[f64],
    test: &[f64],
    shift: f64,
    fs: f64,
    cands: &[Cand],
    cfg: &Config,
    model: Option<&NoiseModel>,
    lean: bool,
) -> Result<Vec<f64>, Error> {
    let dc = &cfg.denoise;
    // No candidate reads the screening: the halves are only decomposed.
    let d = crate::emd::decompose_stored(train, &cfg.emd, super::imf_budget(train.len(), lean))?;
    let cal = calibration(
        train.len(),
        dc.calibration_len,
        dc.calibration_runs,
        &cfg.emd,
    );
    // The halves keep the record's per-sample white level (decimation does
    // not change it): the model's level is that of the full rate, 2 fs.
    let levels = super::record_levels(&d, &cal, model, 2.0 * fs)?;
    let inp = Inputs {
        x: train,
        fs,
        d: &d,
        cal: &cal,
        levels: &levels,
        model,
    };
    let mut planner = FftPlanner::new();
    let mut real = RealFftPlanner::new();
    cands
        .iter()
        .map(|&c| {
            let est = apply(c, &inp, cfg, &mut real)?.y;
            let pred = fractional_shift(&est, shift, test.len(), &mut planner);
            Ok(test
                .iter()
                .zip(&pred)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>())
        })
        .collect()
}

/// Band-limited values of `v` at positions i + shift, i = 0..len, from the FFT of
/// its half-sample-symmetric extension (v, reversed v), which has no jump at the
/// ends. The Nyquist bin, whose phase a half-sample shift leaves undefined, is
/// dropped. O(M log M).
pub fn fractional_shift(
    v: &[f64],
    shift: f64,
    len: usize,
    planner: &mut FftPlanner<f64>,
) -> Vec<f64> {
    let m = v.len();
    let l = 2 * m;
    let mut a: Vec<Complex<f64>> = v
        .iter()
        .chain(v.iter().rev())
        .map(|&x| Complex::new(x, 0.0))
        .collect();
    planner.plan_fft_forward(l).process(&mut a);
    for (k, c) in a.iter_mut().enumerate() {
        let f = if k <= l / 2 {
            k as f64
        } else {
            k as f64 - l as f64
        };
        if l % 2 == 0 && k == l / 2 {
            *c = Complex::new(0.0, 0.0);
            continue;
        }
        let ph = 2.0 * std::f64::consts::PI * f * shift / l as f64;
        *c *= Complex::new(ph.cos(), ph.sin());
    }
    planner.plan_fft_inverse(l).process(&mut a);
    let scale = 1.0 / l as f64;
    (0..len)
        .map(|i| {
            // Positions past the end read the symmetric extension (index wraps
            // to its mirror image), never out of bounds.
            a[i.min(l - 1)].re * scale
        })
        .collect()
}
