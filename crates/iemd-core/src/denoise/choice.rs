//! The `iemd` choice: which candidate denoises this record, decided by a risk
//! estimate that never sees the truth.
//!
//! Risk: even/odd two-fold cross-validation. A candidate denoises the even
//! samples (a record at fs/2, with its own decomposition, noise levels and
//! calibration) and predicts the odd ones by band-limited half-sample
//! interpolation ([`fractional_shift`]), and vice versa; its risk is the
//! mean squared prediction error over both folds. For noise of variance
//! sigma^2 the risk is about sigma^2 + the estimate's mean squared error, so
//! the order of the risks is the order of the errors, over-smoothing and
//! under-smoothing alike. Only the candidates the rule below may pick are
//! cross-validated (the band's eligible members, and with a model the
//! eligible drift-rejecting ones); the halves are decomposed beside the
//! record's decomposition, the candidates run on them after the record's
//! Stein pass.
//!
//! Rule (`decide`): the cross-validation needs no noise level, but it
//! cannot see the finest scale, and where the motion changes faster than
//! the halves resolve (a hand-turned rotation, a walk) its risks differ by
//! less than their own scatter. So every candidate is also applied to the
//! record and given Stein's unbiased risk estimate (`sure`) at the white
//! level sigma (the model's, else the stillest windows'): mean((x - y)^2) -
//! sigma^2 + 2 sigma^2 df / n, df the trace of the candidate's map with its
//! decisions held fixed (`Applied::df`; exact for `raw` and `mean`, the
//! gains' sum for the gates, the passed noise share for the IMF-wise ones,
//! the smoother's mean response for `ar_rts`; for the `wavelet`, whose gains
//! follow a pilot estimate of the same samples, that dependence too: held
//! fixed, its gains' sum was a half to a third of the divergence, and the
//! optimistic estimate took it on rate steps at twice the error of interval
//! thresholding, [`wavelet`]). The eligible candidates are
//! those whose estimate is within [`SURE_BAND`] = 4 standard errors,
//! sigma^2 sqrt(2 / n), of the least and no worse than `raw`'s (sigma^2),
//! and that pass the guard below; the least cross-validated risk among them
//! wins (b), `raw` if none is eligible. The least that sets the band is
//! taken over the candidates without hard decisions (gates, the `wavelet`,
//! `ar_rts`, `mean`, `raw`): a kept interval, a dropped IMF or the slow IMFs' cut can
//! flip wholesale with the noise, the degrees of freedom leave those jumps
//! out, and in coloured noise (a consumer gyro's bias wander) the IMF-wise
//! share of passed noise is too low too, so their estimates are optimistic;
//! they may join the band, never set it (with the simulator's constant bias
//! counted as truth, `quality.py --calibrated`, this took the blind geomean
//! from 0.77 to 0.75 and a swing from 4.1 to 1.0 times the best peer). Each
//! measure covers the other's blind spot: Stein's estimate sees the whole
//! band but trusts sigma (too high a level favours smoothing); the
//! cross-validation trusts no level. Measured
//! over `benches/quality.py`'s 219 blind records: least cross-validated
//! risk alone, 28 records worse than raw; least Stein risk alone, none, but
//! case ratios geomean 0.93; the band, none and 0.80, flat for bands of 2
//! to 10 standard errors. With the noise model (198 records): the former
//! rule (least cross-validated risk, guard, drift preference on that risk
//! alone) 5 worse than raw and 0.87; this one none and 0.85.
//!
//! Ties: the cross-validated risks of two candidates that differ only in
//! how they treat a slow line or a few jumps can differ by less than their
//! scatter, while Stein's estimate, on twice the samples and without the
//! halves' interpolation, tells them apart. So both risks are summed over
//! [`CV_BLOCKS`] = 32 consecutive blocks, and two candidates' difference gets
//! the paired standard error of its block sums (`paired_se`). A member i
//! of the band replaces the cross-validation's choice c when its
//! cross-validated risk is within [`CV_TIE_SE`] = 1 paired standard error
//! of c's and its Stein risk is below c's by more than [`SURE_SWITCH_SE`] =
//! 2 (the least such Stein risk wins). The paired errors cancel the noise
//! the two outputs share, so they are far smaller than the band's
//! sigma^2 sqrt(2 / n).
//! Measured over `benches/quality.py`, blind: rate steps 0.54 -> 0.44 times
//! the best peer (interval thresholding, whose Stein risk is lower by 4-5
//! standard errors, over a short-time gate the cross-validation could not
//! reject), real-noise swings 1.12 -> 0.97 (`ar_rts` over `stft_1024`, 5.6
//! standard errors on one seed), bursts (consumer) 0.970 -> 0.969; every
//! other case within 0.0005 of its ratio, with the noise model too.
//!
//! Short records (fewer than 2 x 32 x [`MIN_BLOCK`] = 4,096 samples, whose
//! test blocks would hold fewer than 64 samples, too short against the
//! correlation of two outputs' difference): the blocks are taken in G =
//! n / 128 runs of consecutive blocks (at least [`MIN_GROUPS`] = 4, else the
//! plain choice), and on so few runs the scatter of Stein's difference
//! along the record is mostly where the motion is (a turn in one run), not
//! noise: it gets instead the noise's standard error with the two outputs
//! held fixed, 2 sigma sqrt(sum (y_i - y_c)^2) / n (`difference_se`). Only
//! the candidates that set the band may take over there: the hard
//! decisions' Stein risks are optimistic (on the 501-sample Fusion stills an
//! interval threshold had replaced the exact `mean` so). Measured, blind:
//! the imucal stills 0.494 -> 0.474 of the best peer, the imucal turns
//! 0.889 -> 0.885 (3dm-10a) and 0.951 -> 0.948 (consumer), with the model
//! 0.885 -> 0.878 and 0.947 -> 0.943; no other case moved.
//!
//! When the halves do not hold the motion: c's cross-validated risk is
//! about sigma^2 + its error on the halves + the half-sample
//! interpolation's error on the motion itself, which for motion faster than
//! fs/4 resolves (a hand-turned rotation, a walk's heel strikes) can exceed
//! the noise many times over (a 7 s imucal turn: 1.36 to 25 against sigma^2
//! = 0.09). The candidates' order there is the order in which the halves'
//! versions of the motion interpolate, not that of their errors (on one such
//! turn the cross-validation preferred interval thresholding by 4 paired
//! standard errors at 1.27 times the `wavelet`'s true error). So when the
//! least cross-validated risk in the band exceeds sigma^2 plus that
//! candidate's own Stein risk by more than [`CV_EXCESS`] = 0.5 sigma^2, the
//! least Stein risk among the band's candidates that set it is taken as c
//! (the tie rule then runs from it). Measured over `benches/quality.py`
//! against the rule without it (and without the short records' tie rule):
//! the imucal turns 0.915 -> 0.889 blind and 0.915 -> 0.885 with the model
//! (3dm-10a), 0.971 -> 0.951 blind (consumer; 0.946 -> 0.947 with the
//! model), the walks 0.862 -> 0.851, 0.913 -> 0.900 and 0.850 -> 0.839
//! blind; no other case moved in the third decimal. The margin: at
//! 0.25 the same but for one case in the third decimal; at 1 the turns kept
//! half the gain; at 0 (Stein's risk always ranks) the Fusion stills went
//! from 0.000 to 1.42 times the best peer and the real-noise drive from
//! 0.916 to 1.078.
//!
//! Noise the robust level understates (blind): sigma is read robustly (the
//! stillest windows), so that motion does not raise it, but Stein's
//! estimate needs the noise's variance. Where the noise has spikes, heavy
//! tails or a level that rises during the record, that variance is well
//! above sigma: every smoother then seems to remove motion, and the gates
//! and the `wavelet`, whose decisions follow the outliers themselves (a
//! spike passes a gate as motion, which their degrees of freedom leave
//! out), get risks far too low. So where the finest scale's power exceeds
//! the robust levels by a white excess ([`super::level::power_level`],
//! `risk_level`), sigma is that power and only the linear smoothers
//! (`ar_rts`, `mean`, `raw`) set the band: their Stein risk (Mallows' C_p)
//! is unbiased for any white noise of that variance. The others may join the
//! band, and the cross-validation, which needs neither a level nor Gaussian
//! noise (a spike in the held-out samples is unpredictable by every
//! candidate alike, one in the other half is spread by those that keep it),
//! picks. Measured (`benches/robustness.py`, a swing in noise of 0.3, 3
//! seeds), as a share of the raw error: 0.1% spikes of 20 deg/s 0.91 ->
//! 0.08-0.10, Student-t(3) noise 0.57-0.74 -> 0.05-0.07, the noise tripled
//! halfway 0.76-0.77 -> 0.15-0.18 (the `ar_rts` peer's figures, or
//! slightly better; before, 8-11x and 4-5x the peer's error). With sigma
//! raised but the band as before, the spikes came out 0.88x raw (the test).
//! No record of `benches/quality.py` and no real recording of
//! `../shared/data` (walks, turns, stills, the fast-foav record) meets the
//! rule: every row of the former is unchanged.
//!
//! The one exception, which only a user's noise model can trigger: without
//! a model the record's slow wander (bias instability, rate random walk) is
//! predictable from neighbouring samples and smooth, so both risks keep it
//! as signal; with a model it is noise, and a candidate that rejects it (the
//! record's `mean`, or a `spectral` gate or the `wavelet` whose noise
//! density holds the model's drift PSD) pays for that in risk: the held-out samples and the
//! record hold the drift. The eligible drift-rejecting candidate r of least
//! cross-validated risk is taken instead of b when each of its two risks
//! exceeds b's by no more than 2 D_t, D_t the drift variance that the model
//! predicts a tracking estimate can follow over the record
//! ([`crate::noise_model`], the trackable drift variance).
//! Why 2 D_t: write the estimates as motion m plus error, b = m + d + e_b (it
//! follows the drift d), r = m + e_r. The risks hold sigma^2 plus the error
//! against m + d: risk(r) - risk(b) = |e_r|^2 + |d|^2 - |e_b|^2, while the
//! errors against the motion alone differ by |e_r|^2 - |e_b|^2 - |d|^2; so r
//! is the better estimate exactly while the risk excess is below 2 |d|^2,
//! whose expectation is 2 D_t.
//!
//! The model's spectral lines (a spur of the sensor, [`crate::noise_model`])
//! are noise that a gate at the model's white level alone (`@noise_model_white`)
//! follows, and its counterpart at the model's full density rejects. The
//! same argument, for the lines: when b is such a gate, its counterpart
//! replaces it when each of its two risks exceeds b's by no more than 2 L,
//! L the lines' variance below fs/2 (before the drift rule, and only between
//! the two forms of one gate: a candidate of another kind differs from b in
//! more than the lines; measured, letting any line-rejecting candidate take
//! over replaced `ar_rts` on a real-noise swing, 0.97 -> 1.39 times the best
//! peer).
//!
//! The guard, on the record itself: the even/odd halves hold only what lies
//! below fs/4, so motion that fills the finest scale (a walk) looks to the
//! cross-validation like noise that any candidate may remove, and a level
//! read from such a record is far too high. So a candidate is eligible only
//! when the part it removed from the record, mean((x - y)^2), is no more
//! than [`REMOVED_POWER_LIMIT`] = 2 times the noise power sigma^2 (plus
//! twice D_t with a model): a denoiser that removes more than the noise
//! holds has removed motion.
//!
//! Why no motion well above the noise can come out flat: `mean` (or any
//! near-constant output) is one candidate among the others, never a shortcut.
//! Its risk exceeds that of a candidate that follows the motion by about the
//! motion's variance about its mean minus what that candidate gets wrong; so
//! `mean` is chosen only when the motion's variance is below the best
//! candidate's error (blind: no allowance beyond the band of Stein risks,
//! a few sigma^2 / sqrt(n), and its own Stein risk, the record's variance less
//! sigma^2, must be that small too) or below it plus 2 D_t on both risks
//! (with a model):
//! motion of a variance well above the noise level and the model's drift
//! never comes out constant. Steps, ramps, sweeps and bursts are
//! tested exactly so (`denoise::tests`).
//!
//! Determinism: each candidate and each fold is sequential code summed in a
//! fixed order; the candidates on the record (dealt to two threads), the two
//! folds (and, in the parent, the record's decomposition beside its `ar_rts`
//! fit and the halves) may run on different threads, with the same result.

use crate::fft::Plans;
use rustfft::num_complex::Complex;

use crate::config::Config;
use crate::emd::store::StoredDecomposition;
use crate::error::Error;
use crate::kalman::NoiseFit;
use crate::model;
use crate::noise::Calibration;
use crate::noise_model::NoiseModel;
use crate::screen::Class;

use super::level::{Noise, NoiseEstimates, Source};
use super::schemes::{ar_scheme, emd_scheme};
use super::{Candidate, interval, spectral, stft, wavelet};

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
    /// The translation-invariant wavelet Wiener filter on the whole signal.
    Wavelet,
    ArRts,
    Emd,
    Mean,
    Raw,
}

impl Kind {
    /// A gate on the whole signal, whose outputs at several levels (or
    /// half-widths) can come from one forward transform.
    fn is_gate(self) -> bool {
        self.shares_transform(self)
    }

    /// Whether gates of kinds `self` and `other` share their forward
    /// transform ([`apply_levels`]).
    pub(crate) fn shares_transform(self, other: Kind) -> bool {
        match (self, other) {
            (Kind::Spectral(_), Kind::Spectral(_)) => true,
            (Kind::SlowSpectral(_), Kind::SlowSpectral(_)) => true,
            (Kind::Stft(a), Kind::Stft(b)) => a == b,
            _ => false,
        }
    }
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
            Kind::Spectral(_)
                | Kind::Stft(_)
                | Kind::SlowSpectral(_)
                | Kind::IntervalThreshold
                | Kind::Wavelet
        )
    }

    pub fn name(self) -> String {
        let base = match self.kind {
            Kind::Spectral(h) => format!("spectral_{}", 2 * h + 1),
            Kind::Stft(l) => format!("stft_{l}"),
            Kind::SlowSpectral(h) => format!("slow+spectral_{}", 2 * h + 1),
            Kind::IntervalThreshold => "interval_threshold".into(),
            Kind::Wavelet => "wavelet".into(),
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

    /// Whether its Stein risk is trustworthy enough to set the band (module
    /// doc): no hard decision that the noise can flip wholesale (a kept
    /// interval, a dropped IMF, the slow IMFs' cut), whose jumps the
    /// degrees of freedom leave out.
    /// With `linear`, only the linear smoothers (module doc, "Noise the
    /// robust level understates").
    fn sets_the_band(self, linear: bool) -> bool {
        if linear {
            return matches!(self.kind, Kind::ArRts | Kind::Mean | Kind::Raw);
        }
        matches!(
            self.kind,
            Kind::Spectral(_)
                | Kind::Stft(_)
                | Kind::Wavelet
                | Kind::ArRts
                | Kind::Mean
                | Kind::Raw
        )
    }

    /// Rejects the model's drift as noise (module doc).
    fn drift_rejecting(self) -> bool {
        self.source == Source::NoiseModel && matches!(self.kind, Kind::Spectral(_) | Kind::Wavelet)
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
    // The wavelet, the costliest gate, at one level: the stillest windows'
    // blind (the level Stein's estimate reads), the model's density with a
    // model (at the two blind levels its risks differed by under 0.1%).
    out.push(Cand {
        kind: Kind::Wavelet,
        source: if with_model {
            Source::NoiseModel
        } else {
            Source::StillWindows
        },
    });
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
    /// Degrees of freedom: the trace of d y / d x with the candidate's data-driven
    /// decisions (gates, kept intervals, fitted model) held fixed; n for `raw`,
    /// 1 for `mean`. What [`sure`] charges for the noise a candidate passes.
    pub df: f64,
}

/// Everything a candidate may read about one series.
pub(crate) struct Inputs<'a> {
    pub x: &'a [f64],
    pub fs: f64,
    pub d: &'a StoredDecomposition,
    pub cal: &'a Calibration,
    pub levels: &'a NoiseEstimates,
    pub model: Option<&'a NoiseModel>,
    /// `ar_rts` on `x`, when it was computed already (beside the record's
    /// decomposition: it needs none).
    pub ar: Option<&'a (Vec<f64>, Option<NoiseFit>)>,
}

/// Share of white noise an IMF-wise estimate passes, when it keeps the share
/// `kept(k)` of IMF_k and the whole residue: 1 - sum_k W_k (1 - kept(k)), W_k
/// the share of the noise's variance in IMF_k, within [0, 1].
fn noise_share(cal: &Calibration, n_imfs: usize, kept: impl Fn(usize) -> f64) -> f64 {
    let dropped: f64 = (0..n_imfs)
        .map(|k| cal.energy_of(k) * (1.0 - kept(k)))
        .sum();
    (1.0 - dropped).clamp(0.0, 1.0)
}

/// Degrees of freedom of the AR + white-noise estimate: the smoother's
/// frequency response S / (S + R) averaged over frequency (S the AR part's
/// spectrum), or the causal filter's gain on the current sample, times n.
fn ar_df(fit: Option<&NoiseFit>, n: usize, smoother: bool) -> f64 {
    let Some(fit) = fit else {
        return n as f64;
    };
    let m = &fit.model;
    if m.r <= 0.0 {
        return n as f64;
    }
    if !smoother {
        return n as f64 * m.steady_state().gain();
    }
    const GRID: usize = 2048;
    let mean: f64 = (0..GRID)
        .map(|i| {
            let w = std::f64::consts::PI * (i as f64 + 0.5) / GRID as f64;
            let a =
                m.ar.phi
                    .iter()
                    .enumerate()
                    .fold(Complex::new(1.0, 0.0), |a, (j, p)| {
                        let ph = -w * (j + 1) as f64;
                        a - Complex::new(ph.cos(), ph.sin()) * *p
                    });
            let spec = m.ar.sigma2 / a.norm_sqr();
            spec / (spec + m.r)
        })
        .sum::<f64>()
        / GRID as f64;
    n as f64 * mean
}

/// The noise candidate `c` removes from `inp`'s series.
fn noise_of<'a>(c: Cand, inp: &Inputs<'a>) -> Noise<'a> {
    Noise {
        sigma: inp.levels.of(c.source),
        model: if c.source == Source::NoiseModel {
            inp.model
        } else {
            None
        },
        fs: inp.fs,
    }
}

/// A whole-signal candidate's output: every IMF of class `class`.
fn whole_signal(inp: &Inputs, y: Vec<f64>, df: f64, class: Class) -> Applied {
    Applied {
        y,
        model: None,
        classes: vec![class; inp.d.n_imfs()],
        df,
    }
}

/// [`apply`] of gates that share their forward transform ([`Kind::shares_transform`]:
/// the record's spectrum for every `Spectral(h)`, its short-time frames of
/// length l for `Stft(l)`, and for `SlowSpectral(h)` the spectrum of the
/// record less its slow part, one per distinct slow part) at once
/// ([`spectral::gate_levels`], [`stft::gate_levels`]), in the order of
/// `cands`: the same outputs as one [`apply`] each, bit for bit.
pub(crate) fn apply_levels(
    cands: &[Cand],
    inp: &Inputs,
    plans: &Plans,
) -> Result<Vec<Applied>, Error> {
    let noises: Vec<Noise> = cands.iter().map(|&c| noise_of(c, inp)).collect();
    let signal = |(y, df)| whole_signal(inp, y, df, Class::Signal);
    Ok(match cands[0].kind {
        Kind::Spectral(_) => {
            let gates: Vec<(usize, Noise)> = cands
                .iter()
                .zip(&noises)
                .map(|(c, &n)| match c.kind {
                    Kind::Spectral(h) => (h, n),
                    _ => unreachable!("one transform's gates"),
                })
                .collect();
            spectral::gate_levels(inp.x, &gates, plans)
                .into_iter()
                .map(signal)
                .collect()
        }
        Kind::Stft(l) => stft::gate_levels(inp.x, &noises, l, plans)
            .into_iter()
            .map(signal)
            .collect(),
        Kind::SlowSpectral(_) => {
            let n = inp.x.len() as f64;
            let n_imfs = inp.d.n_imfs();
            // Each candidate's slow part starts at an IMF; those that start
            // at the same one gate the same rest.
            let energy = imf_energies(inp.d)?;
            let froms: Vec<usize> = cands
                .iter()
                .map(|c| slow_from(&energy, inp.cal, inp.levels.of(c.source)))
                .collect();
            let mut out: Vec<Option<Applied>> = (0..cands.len()).map(|_| None).collect();
            for (i, &from) in froms.iter().enumerate() {
                if out[i].is_some() {
                    continue;
                }
                let same: Vec<usize> = (i..cands.len()).filter(|&j| froms[j] == from).collect();
                let slow_y = slow_sum(inp.d, from)?;
                let rest: Vec<f64> = inp.x.iter().zip(&slow_y).map(|(a, b)| a - b).collect();
                let gates: Vec<(usize, Noise)> = same
                    .iter()
                    .map(|&j| match cands[j].kind {
                        Kind::SlowSpectral(h) => (h, noises[j]),
                        _ => unreachable!("one transform's gates"),
                    })
                    .collect();
                // The slow IMFs pass their noise whole; the gate, its share of the rest.
                let slow = 1.0 - noise_share(inp.cal, n_imfs, |k| if k < from { 1.0 } else { 0.0 });
                for (&j, (fast, fast_df)) in
                    same.iter().zip(spectral::gate_levels(&rest, &gates, plans))
                {
                    let mut y = slow_y.clone();
                    y.iter_mut().zip(&fast).for_each(|(a, b)| *a += b);
                    out[j] = Some(signal((y, n * slow + fast_df * (1.0 - slow))));
                }
            }
            out.into_iter()
                .map(|a| a.expect("one output per candidate"))
                .collect()
        }
        _ => unreachable!("only the gates share their transforms"),
    })
}

/// Applies `cands` in their order and hands each output to `take` with its
/// position. With `share`, a gate is computed together with the later
/// candidates of its kind (its other levels, [`apply_levels`]: one forward
/// transform for all), whose outputs wait for their turn; without it (the
/// low-memory way) one candidate at a time, each planning its FFTs afresh (a
/// plan of the record's length holds twiddles of about its size, and a
/// planner keeps every plan it made). The same outputs either way.
fn apply_in_turn(
    cands: &[Cand],
    inp: &Inputs,
    cfg: &Config,
    plans: &Plans,
    share: bool,
    mut take: impl FnMut(usize, Applied) -> Result<(), Error>,
) -> Result<(), Error> {
    let mut early: Vec<(usize, Applied)> = Vec::new();
    for (pos, &cand) in cands.iter().enumerate() {
        let r = if let Some(at) = early.iter().position(|(j, _)| *j == pos) {
            early.swap_remove(at).1
        } else if cand.kind.is_gate() && share {
            let same: Vec<usize> = (pos..cands.len())
                .filter(|&j| cands[j].kind.shares_transform(cand.kind))
                .collect();
            let group: Vec<Cand> = same.iter().map(|&j| cands[j]).collect();
            let mut outs = apply_levels(&group, inp, plans)?.into_iter();
            let first = outs.next().expect("one output per level");
            early.extend(same[1..].iter().copied().zip(outs));
            first
        } else if share {
            apply(cand, inp, cfg, plans)?
        } else {
            apply(cand, inp, cfg, &Plans::new())?
        };
        take(pos, r)?;
    }
    Ok(())
}

pub(crate) fn apply(c: Cand, inp: &Inputs, cfg: &Config, plans: &Plans) -> Result<Applied, Error> {
    let dc = &cfg.denoise;
    let n_imfs = inp.d.n_imfs();
    let n = inp.x.len() as f64;
    let sigma = inp.levels.of(c.source);
    let noise = noise_of(c, inp);
    let whole = |(y, df), class| whole_signal(inp, y, df, class);
    Ok(match c.kind {
        // Whole-signal filters drop no IMF.
        Kind::Spectral(h) => whole(spectral::gate(inp.x, &noise, h, plans), Class::Signal),
        Kind::Stft(l) => whole(stft::gate(inp.x, &noise, l, plans), Class::Signal),
        Kind::SlowSpectral(h) => {
            let (mut y, from) = slow_part(inp.d, inp.cal, sigma)?;
            let rest: Vec<f64> = inp.x.iter().zip(&y).map(|(a, b)| a - b).collect();
            let (fast, fast_df) = spectral::gate(&rest, &noise, h, plans);
            y.iter_mut().zip(&fast).for_each(|(a, b)| *a += b);
            // The slow IMFs pass their noise whole; the gate, its share of the rest.
            let slow = 1.0 - noise_share(inp.cal, n_imfs, |k| if k < from { 1.0 } else { 0.0 });
            whole((y, n * slow + fast_df * (1.0 - slow)), Class::Signal)
        }
        Kind::IntervalThreshold => {
            let t = interval::interval_threshold(inp.d, inp.cal, sigma, dc.threshold_c)?;
            Applied {
                df: n * noise_share(inp.cal, n_imfs, |k| t.kept_share[k]),
                y: t.y,
                model: None,
                classes: t.classes,
            }
        }
        Kind::Wavelet => {
            let budget = super::imf_budget(2 * inp.x.len(), super::low_memory(inp.x.len(), cfg));
            whole(wavelet::filter(inp.x, &noise, budget)?, Class::Signal)
        }
        Kind::ArRts => {
            let (y, model) = match inp.ar {
                Some((y, model)) => (y.clone(), model.clone()),
                None => ar_scheme(inp.x, dc),
            };
            let df = ar_df(model.as_ref(), inp.x.len(), dc.smoother);
            Applied {
                y,
                model,
                classes: vec![Class::Signal; n_imfs],
                df,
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
                df: n * noise_share(inp.cal, n_imfs, |k| if k < keep_from { 0.0 } else { 1.0 }),
            }
        }
        Kind::Mean => whole((vec![model::mean(inp.x); inp.x.len()], 1.0), Class::Noise),
        Kind::Raw => whole((inp.x.to_vec(), n), Class::Signal),
    })
}

/// Energy over noise energy above which a trailing IMF is slow motion.
pub const SLOW_SNR: f64 = 30.0;

/// The residue plus the trailing IMFs (from the last backwards) whose energy
/// exceeds `SLOW_SNR` W_k sigma^2, and the index of the first IMF kept.
fn slow_part(
    d: &StoredDecomposition,
    cal: &Calibration,
    sigma: f64,
) -> Result<(Vec<f64>, usize), Error> {
    let from = slow_from(&imf_energies(d)?, cal, sigma);
    Ok((slow_sum(d, from)?, from))
}

/// The mean square of each IMF.
fn imf_energies(d: &StoredDecomposition) -> Result<Vec<f64>, Error> {
    let n = d.residue.len() as f64;
    let mut energy = Vec::with_capacity(d.n_imfs());
    d.imfs
        .for_each(|_, imf| energy.push(imf.iter().map(|v| v * v).sum::<f64>() / n))?;
    Ok(energy)
}

/// The first IMF of [`slow_part`] at `sigma`, from the IMFs' [`imf_energies`].
fn slow_from(energy: &[f64], cal: &Calibration, sigma: f64) -> usize {
    let mut from = energy.len();
    while from > 0 && energy[from - 1] > SLOW_SNR * cal.energy_of(from - 1) * sigma * sigma {
        from -= 1;
    }
    from
}

/// The residue plus IMF_from.. (0-based), added in order.
fn slow_sum(d: &StoredDecomposition, from: usize) -> Result<Vec<f64>, Error> {
    let mut y = d.residue.clone();
    d.imfs.for_each(|k, imf| {
        if k >= from {
            super::schemes::sum_into(&mut y, imf);
        }
    })?;
    Ok(y)
}

/// One fold of the cross-validation: a half of the record, decomposed, with
/// its calibration and levels, and the other half it predicts.
pub(crate) struct Fold {
    train: Vec<f64>,
    test: Vec<f64>,
    /// Where the test samples sit, in train samples (+1/2 or -1/2).
    shift: f64,
    d: StoredDecomposition,
    cal: std::sync::Arc<Calibration>,
    levels: NoiseEstimates,
}

/// The two folds of the even/odd cross-validation (the record at fs/2):
/// decomposed beside the record's decomposition, or, in the low-memory way,
/// built one at a time when the cross-validation needs them and dropped after.
pub(crate) struct Halves {
    folds: Option<[Fold; 2]>,
}

/// Fold `which` of `x` (at `fs`): 0 fits on the even samples and predicts the
/// odd ones at +1/2, 1 fits on the odd and predicts the even at -1/2. No
/// candidate reads the screening: the half is only decomposed.
fn fold(
    x: &[f64],
    which: usize,
    fs: f64,
    cfg: &Config,
    model: Option<&NoiseModel>,
    lean: bool,
) -> Result<Fold, Error> {
    let even = || x.iter().step_by(2).copied().collect::<Vec<f64>>();
    let odd = || x.iter().skip(1).step_by(2).copied().collect::<Vec<f64>>();
    let (train, test, shift) = if which == 0 {
        (even(), odd(), 0.5)
    } else {
        (odd(), even(), -0.5)
    };
    let d = crate::emd::decompose_stored(&train, &cfg.emd, super::imf_budget(train.len(), lean))?;
    // The halves keep the record's per-sample white level (decimation does
    // not change it): the model's level is that of the full rate, fs.
    let (cal, levels) = super::record_levels(&train, &d, cfg, model, fs)?;
    Ok(Fold {
        train,
        test,
        shift,
        d,
        cal,
        levels,
    })
}

/// The halves of `x` (at `fs`), both decomposed side by side; in the
/// low-memory way (`lean`) none yet ([`Halves`]).
pub(crate) fn halves(
    x: &[f64],
    fs: f64,
    cfg: &Config,
    model: Option<&NoiseModel>,
    lean: bool,
) -> Result<Halves, Error> {
    if lean {
        return Ok(Halves { folds: None });
    }
    let (f1, f2) = crate::parallel::join(
        || fold(x, 0, fs, cfg, model, lean),
        || fold(x, 1, fs, cfg, model, lean),
    );
    Ok(Halves {
        folds: Some([f1?, f2?]),
    })
}

/// Power ratio over the noise level that a candidate's removed part
/// mean((x - y)^2) may not exceed on the record (module doc).
pub const REMOVED_POWER_LIMIT: f64 = 2.0;

/// The mean power of the part `x - y` a candidate removed, mean((x - y)^2),
/// what both the guard and Stein's estimate read: its share from each of
/// [`CV_BLOCKS`] consecutive blocks of the record (they sum to it), for the
/// paired standard errors of Stein's estimates ([`decide`]).
pub(crate) fn removed_blocks(x: &[f64], y: &[f64]) -> Shares {
    let n = x.len();
    std::array::from_fn(|k| {
        let (lo, hi) = (k * n / CV_BLOCKS, (k + 1) * n / CV_BLOCKS);
        x[lo..hi]
            .iter()
            .zip(&y[lo..hi])
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            / n as f64
    })
}

/// Whether the part a candidate removed (mean power `removed`) is no more
/// than noise: at most [`REMOVED_POWER_LIMIT`] `sigma^2` plus the drift it may
/// remove (`drift`, 0 blind).
pub(crate) fn admissible(removed: f64, sigma: f64, drift: f64) -> bool {
    removed <= REMOVED_POWER_LIMIT * sigma * sigma + 2.0 * drift
}

/// Stein's unbiased estimate of the mean squared error of an estimate y of a
/// record's signal, for white noise of variance sigma^2 and y with `df`
/// degrees of freedom over `n` samples, `removed` = mean((x - y)^2):
/// removed - sigma^2 + 2 sigma^2 df / n.
pub(crate) fn sure(removed: f64, df: f64, sigma: f64, n: usize) -> f64 {
    removed - sigma * sigma + 2.0 * sigma * sigma * df / n as f64
}

/// Width of the band of Stein risks, in standard errors sigma^2 sqrt(2 / n),
/// within which the cross-validation ranks (module doc).
pub const SURE_BAND: f64 = 4.0;

/// Blocks of the cross-validation's test halves over which the prediction
/// errors are summed, so that two candidates' risks can be compared with the
/// standard error of their paired difference (`paired_se`).
pub const CV_BLOCKS: usize = 32;

/// Fewest test samples per block for the tie rule of `decide`: a block must
/// be long against the correlation of two candidates' error difference (the
/// finest short-time gate has 64-sample windows) for the block sums to be
/// nearly independent; shorter records keep the plain cross-validated choice.
pub const MIN_BLOCK: usize = 64;

/// Fewest runs of blocks (`paired_se`) for the tie rule: a record of
/// fewer than 2 MIN_GROUPS [`MIN_BLOCK`] samples keeps the plain choice.
pub const MIN_GROUPS: usize = 4;

/// How far, in sigma^2, the least cross-validated risk in the band may exceed
/// sigma^2 plus that candidate's Stein risk before the halves are taken as
/// not holding the motion and Stein's risks rank instead (module doc).
pub const CV_EXCESS: f64 = 0.5;

/// Standard error of the difference of two Stein risks from the noise alone,
/// outputs `a` and `b` held fixed: the removed powers differ by
/// mean((b - a)(2 x - a - b)), whose noise part 2 mean(e (b - a)) has the
/// standard error 2 sigma sqrt(sum (a - b)^2) / n.
pub(crate) fn difference_se(a: &[f64], b: &[f64], sigma: f64) -> f64 {
    let d2: f64 = a.iter().zip(b).map(|(p, q)| (p - q) * (p - q)).sum();
    2.0 * sigma * d2.sqrt() / a.len() as f64
}

/// Within this many paired standard errors of the least cross-validated risk,
/// the cross-validation is taken as unable to tell two candidates apart.
pub const CV_TIE_SE: f64 = 1.0;

/// How many paired standard errors lower Stein's estimate must be for a tie
/// to go to another candidate than the cross-validation's choice.
pub const SURE_SWITCH_SE: f64 = 2.0;

/// Each block's share of a risk ([`CV_BLOCKS`] blocks).
pub(crate) type Shares = [f64; CV_BLOCKS];

/// What [`decide`] reads, per candidate: the Stein risk (None where not
/// computed), eligibility under the guard, the cross-validated risk (NaN
/// where not cross-validated) and, for the tie rule, the blocks' shares of
/// the cross-validated risk and of the removed power.
#[derive(Clone, Copy)]
pub(crate) struct Risks<'a> {
    pub sure: &'a [Option<f64>],
    pub ok: &'a [bool],
    pub cv: &'a [f64],
    pub blocks: Option<(&'a [Shares], &'a [Shares])>,
    /// The outputs kept (the band's), for the noise's standard error of two
    /// Stein risks' difference on records too short for the blocks.
    pub outputs: Option<&'a [Option<&'a [f64]>]>,
    /// Only the linear smoothers set the band (`risk_level`).
    pub linear_band: bool,
}

/// A candidate's cross-validated risk and its share from each block.
pub(crate) struct CvRisk {
    pub risk: f64,
    pub blocks: Shares,
}

/// Standard error of the difference of two risks from their per-block
/// shares, the blocks taken in `groups` runs of consecutive blocks (block k
/// in run k groups / [`CV_BLOCKS`], each run's shares summed; all
/// [`CV_BLOCKS`] blocks apart where the record is long enough): the runs'
/// differences d_g, each summing at least [`MIN_BLOCK`] samples where the
/// tie rule uses them, are nearly independent, so Var(sum d_g) = G Var(d)
/// with the sample variance over the G runs.
pub(crate) fn paired_se(a: &Shares, b: &Shares, groups: usize) -> f64 {
    let mut d = [0.0; CV_BLOCKS];
    for k in 0..CV_BLOCKS {
        d[k * groups / CV_BLOCKS] += a[k] - b[k];
    }
    let d = &d[..groups];
    let mean = d.iter().sum::<f64>() / groups as f64;
    let var = d.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (groups - 1) as f64;
    (groups as f64 * var).sqrt()
}

/// The band's upper limit: [`SURE_BAND`] sigma^2 sqrt(2 / n) above the least
/// Stein risk of the candidates that set the band, and at most sigma^2.
fn band_limit(
    cands: &[Cand],
    sure_risk: &[Option<f64>],
    sigma: f64,
    n: usize,
    linear: bool,
) -> f64 {
    let least = (0..cands.len())
        .filter(|&i| cands[i].sets_the_band(linear))
        .filter_map(|i| sure_risk[i])
        .fold(f64::INFINITY, f64::min);
    let var = sigma * sigma;
    (least + SURE_BAND * var * (2.0 / n as f64).sqrt()).min(var)
}

/// The rule of the module doc on the candidates' Stein risks, eligibility
/// (`ok`, the guard) and cross-validated risks `cv`: the least
/// cross-validated risk among those eligible whose Stein risk is within
/// [`SURE_BAND`] sigma^2 sqrt(2 / n) of the least of those that set the band
/// and at most sigma^2 (b);
/// with per-block shares of both risks (`blocks`: cross-validated, Stein's
/// removed power) on a record of at least 2 [`CV_BLOCKS`] [`MIN_BLOCK`]
/// samples, the tie rule of the module doc may replace it by a member of
/// the band of significantly lower Stein risk;
/// with a drift allowance D_t > 0, the drift-rejecting eligible candidate of
/// least cross-validated risk (r) instead when both its risks exceed b's by
/// no more than 2 D_t; before that, with spectral lines in the model
/// (`line_variance` L > 0) and b a gate at the model's white level alone,
/// the same gate at the model's full density instead when both its risks
/// exceed b's by no more than 2 L. None (raw) if no candidate is eligible.
pub(crate) fn decide(
    cands: &[Cand],
    risks: &Risks,
    sigma: f64,
    n: usize,
    drift_variance: Option<f64>,
    line_variance: f64,
) -> Option<usize> {
    let Risks {
        sure: sure_risk,
        ok,
        cv,
        blocks,
        outputs,
        linear_band,
    } = *risks;
    let limit = band_limit(cands, sure_risk, sigma, n, linear_band);
    let usable = |i: usize| ok[i] && sure_risk[i].is_some() && cv[i].is_finite();
    let argmin_cv = |keep: &dyn Fn(usize) -> bool| {
        (0..cv.len())
            .filter(|&i| usable(i) && keep(i))
            .min_by(|&a, &b| cv[a].total_cmp(&cv[b]))
    };
    let in_band = |i: usize| sure_risk[i].is_some_and(|s| s <= limit);
    let c = argmin_cv(&in_band)?;
    let sure_of = |i: usize| sure_risk[i].unwrap_or(f64::INFINITY);
    let var = sigma * sigma;
    // The halves do not hold the motion: c's cross-validated risk exceeds
    // the noise and its own Stein risk by more than CV_EXCESS sigma^2, most
    // of it the interpolation's error on the motion. The band's unbiased
    // Stein risks rank instead (module doc).
    let c = if cv[c] - var - sure_of(c) > CV_EXCESS * var {
        (0..cv.len())
            .filter(|&i| usable(i) && in_band(i) && cands[i].sets_the_band(linear_band))
            .min_by(|&a, &b| sure_of(a).total_cmp(&sure_of(b)))
            .unwrap_or(c)
    } else {
        c
    };
    // The tie rule: within the cross-validation's noise of c, a candidate
    // whose Stein risk is significantly lower than c's is taken instead (the
    // least such Stein risk). On a record too short for CV_BLOCKS blocks of
    // MIN_BLOCK samples, the blocks are taken in `groups` runs, Stein's
    // difference gets the noise's standard error and only the candidates
    // that set the band may take over.
    let groups = (n / (2 * MIN_BLOCK)).min(CV_BLOCKS);
    let short = groups < CV_BLOCKS;
    let sure_se = |i: usize, sb: &[Shares]| match outputs.map(|o| (o[i], o[c])) {
        Some((Some(a), Some(b))) if short => difference_se(a, b, sigma),
        _ => paired_se(&sb[i], &sb[c], groups),
    };
    let b = match blocks {
        Some((cvb, sb)) if groups >= MIN_GROUPS => (0..cv.len())
            .filter(|&i| usable(i) && in_band(i) && (!short || cands[i].sets_the_band(linear_band)))
            .filter(|&i| cv[i] - cv[c] <= CV_TIE_SE * paired_se(&cvb[i], &cvb[c], groups))
            .filter(|&i| i == c || sure_of(i) < sure_of(c) - SURE_SWITCH_SE * sure_se(i, sb))
            .min_by(|&a, &b| sure_of(a).total_cmp(&sure_of(b)))
            .unwrap_or(c),
        _ => c,
    };
    // The model's spectral lines are noise that a gate at the model's white
    // level alone follows: its counterpart whose density holds them (the
    // same gate at the model's full density) replaces it when both its
    // risks exceed b's by at most 2 L, L the lines' variance (the drift
    // rule's argument below, for the lines; the two differ in the lines and
    // the drift alone).
    let counterpart = (0..cands.len()).find(|&i| {
        cands[b].source == Source::NoiseModelWhite
            && cands[i].kind == cands[b].kind
            && cands[i].source == Source::NoiseModel
            && usable(i)
    });
    let b = match counterpart {
        Some(r)
            if line_variance > 0.0
                && cv[r] <= cv[b] + 2.0 * line_variance
                && sure_of(r) <= sure_of(b) + 2.0 * line_variance =>
        {
            r
        }
        _ => b,
    };
    let Some(d) = drift_variance.filter(|&d| d > 0.0) else {
        return Some(b);
    };
    let allowance = 2.0 * d;
    match argmin_cv(&|i| cands[i].drift_rejecting()) {
        Some(r) if cv[r] <= cv[b] + allowance && sure_of(r) <= sure_of(b) + allowance => Some(r),
        _ => Some(b),
    }
}

/// The candidate the record gets, applied to it, and the report's candidate
/// list. Every candidate is applied to the record and given its [`sure`] at
/// the white level sigma (the model's, else the stillest windows') and the
/// guard [`admissible`]; only the eligible members of the band (and, with a
/// model, the eligible drift-rejecting candidates) are cross-validated on
/// the halves; [`decide`] picks; `raw` if it picks none.
pub(crate) fn pick(
    h: &Halves,
    inp: &Inputs,
    cfg: &Config,
    lean: bool,
    plans: &Plans,
) -> Result<(Cand, Applied, Vec<Candidate>, Option<f64>), Error> {
    let x = inp.x;
    let cands = candidates(inp.model.is_some());
    let drift_variance = inp
        .model
        .map(|m| m.trackable_drift_variance(x.len() as f64 / inp.fs, inp.fs));
    let line_variance = inp.model.map_or(0.0, |m| m.line_variance(inp.fs));
    // Blind noise whose power the robust level understates: its power, and
    // only the linear smoothers set the band (module doc).
    let linear = inp.levels.risk_level.is_some();
    let sigma =
        (inp.levels.risk_level.or(inp.levels.noise_model)).unwrap_or(inp.levels.still_windows);
    let drift = drift_variance.unwrap_or(0.0);
    let raw = Cand {
        kind: Kind::Raw,
        source: Source::Imf1Median,
    };
    // Every candidate on the record, one output at a time: its Stein risk at
    // the white level, and the guard. The outputs that may still win are
    // kept: the band's limit only falls as candidates come in, so one
    // outside it never returns (in the low-memory way none is kept and the
    // winner is applied again). Outside the low-memory way two workers share
    // the call's FFT plans and take jobs from one queue as they fall free: a
    // job is the gates of one forward transform ([`stein_jobs`]) or one other
    // candidate, the wavelet (the longest by far) first, so the two finish
    // close together whatever the machine.
    // Each worker keeps its own running band (the limit over a subset is
    // never below the limit over all, so no output the whole band holds is
    // dropped); each candidate is sequential code, so the risks do not depend
    // on the threads or on which worker took which job.
    let jobs = stein_jobs(&cands, !lean);
    let next = std::sync::atomic::AtomicUsize::new(0);
    let worker = |plans: &Plans| -> Result<Vec<(usize, Stein)>, Error> {
        let (mut ids, mut mine, mut out) = (Vec::new(), Vec::<Cand>::new(), Vec::<Stein>::new());
        while let Some(job) = jobs.get(next.fetch_add(1, std::sync::atomic::Ordering::Relaxed)) {
            let group: Vec<Cand> = job.iter().map(|&i| cands[i]).collect();
            let base = mine.len();
            ids.extend_from_slice(job);
            mine.extend_from_slice(&group);
            apply_in_turn(&group, inp, cfg, plans, !lean, |pos, r| {
                let blocks = removed_blocks(x, &r.y);
                let removed = blocks.iter().sum();
                let risk = sure(removed, r.df, sigma, x.len());
                let ok = admissible(removed, sigma, drift);
                out.push(Stein {
                    blocks,
                    risk,
                    ok,
                    kept: None,
                });
                if !lean {
                    let risks: Vec<Option<f64>> = out.iter().map(|s| Some(s.risk)).collect();
                    let limit = band_limit(&mine[..=base + pos], &risks, sigma, x.len(), linear);
                    for s in out.iter_mut() {
                        if s.risk > limit {
                            s.kept = None;
                        }
                    }
                    if ok && risk <= limit {
                        out.last_mut().expect("pushed above").kept = Some(r);
                    }
                }
                Ok(())
            })?;
        }
        Ok(ids.into_iter().zip(out).collect())
    };
    let mut done: Vec<(usize, Stein)> = if lean {
        worker(plans)?
    } else {
        let (a, b) = crate::parallel::join(|| worker(plans), || worker(plans));
        let mut a = a?;
        a.extend(b?);
        a
    };
    done.sort_by_key(|(i, _)| *i);
    let steins: Vec<Stein> = done.into_iter().map(|(_, s)| s).collect();
    let sure_risk: Vec<Option<f64>> = steins.iter().map(|s| Some(s.risk)).collect();
    let sure_blocks: Vec<Shares> = steins.iter().map(|s| s.blocks).collect();
    let ok: Vec<bool> = steins.iter().map(|s| s.ok).collect();
    let mut kept: Vec<Option<Applied>> = steins.into_iter().map(|s| s.kept).collect();
    // The cross-validation ranks only what the rule may pick.
    let limit = band_limit(&cands, &sure_risk, sigma, x.len(), linear);
    for (slot, s) in kept.iter_mut().zip(&sure_risk) {
        if !s.is_some_and(|s| s <= limit) {
            *slot = None;
        }
    }
    let ranked: Vec<usize> = (0..cands.len())
        .filter(|&i| {
            ok[i]
                && (sure_risk[i].is_some_and(|s| s <= limit)
                    || drift_variance.is_some() && cands[i].drift_rejecting())
        })
        .collect();
    let subset: Vec<Cand> = ranked.iter().map(|&i| cands[i]).collect();
    let mut risks = vec![f64::NAN; cands.len()];
    let mut blocks = vec![[0.0; CV_BLOCKS]; cands.len()];
    for (&i, r) in ranked
        .iter()
        .zip(cross_validate(h, inp, &subset, cfg, lean, plans)?)
    {
        risks[i] = r.risk;
        blocks[i] = r.blocks;
    }
    let outs: Vec<Option<&[f64]>> = kept
        .iter()
        .map(|k| k.as_ref().map(|a| a.y.as_slice()))
        .collect();
    let winner = decide(
        &cands,
        &Risks {
            sure: &sure_risk,
            ok: &ok,
            cv: &risks,
            blocks: Some((&blocks, &sure_blocks)),
            outputs: Some(&outs),
            linear_band: linear,
        },
        sigma,
        x.len(),
        drift_variance,
        line_variance,
    );
    let (cand, r) = match winner {
        Some(i) => match kept[i].take() {
            Some(r) => (cands[i], r),
            None => (cands[i], apply(cands[i], inp, cfg, plans)?),
        },
        None => (raw, apply(raw, inp, cfg, plans)?),
    };
    let list = cands
        .iter()
        .zip(&risks)
        .zip(&sure_risk)
        .map(|((k, &cv), &s)| Candidate {
            name: k.name(),
            cv_risk: cv.is_finite().then_some(cv),
            sure_risk: s,
        })
        .collect();
    Ok((cand, r, list, drift_variance))
}

/// The Stein pass's jobs over `cands` (indices, each once): with `share`,
/// the gates of one forward transform together ([`Kind::shares_transform`]:
/// every half-width and level of the whole-signal gate, a window's two
/// levels, the slow-part gates; [`apply_levels`]) and every other candidate
/// alone, the wavelet's job first, the rest in the candidates' order;
/// without it, one candidate a job in their order.
pub(crate) fn stein_jobs(cands: &[Cand], share: bool) -> Vec<Vec<usize>> {
    let mut jobs: Vec<Vec<usize>> = Vec::new();
    for (i, c) in cands.iter().enumerate() {
        match jobs
            .iter_mut()
            .find(|j| share && c.kind.shares_transform(cands[j[0]].kind))
        {
            Some(job) => job.push(i),
            None => jobs.push(vec![i]),
        }
    }
    if share {
        // A stable sort: the wavelet's job first, the others in their order.
        jobs.sort_by_key(|j| cands[j[0]].kind != Kind::Wavelet);
    }
    jobs
}

/// A candidate's Stein pass on the record: the removed power's block shares,
/// the Stein risk, the guard, and its output while it may still win.
struct Stein {
    blocks: Shares,
    risk: f64,
    ok: bool,
    kept: Option<Applied>,
}

/// Even/odd two-fold cross-validated risk of each of `cands` on `x` (at
/// `fs`): the mean squared error of predicting each half from the other half
/// denoised. The two folds run in parallel, or (low-memory way) one after the
/// other, each built and dropped in turn; each is summed in a fixed order.
fn cross_validate(
    h: &Halves,
    inp: &Inputs,
    cands: &[Cand],
    cfg: &Config,
    lean: bool,
    plans: &Plans,
) -> Result<Vec<CvRisk>, Error> {
    if cands.is_empty() {
        return Ok(Vec::new());
    }
    let (x, fs, model) = (inp.x, inp.fs, inp.model);
    let band = inp.levels.still_band.is_some();
    let (r1, r2) = match &h.folds {
        Some([f1, f2]) => {
            let (r1, r2) = crate::parallel::join(
                || fold_errors(f1, fs / 2.0, cands, cfg, model, plans, true, band),
                || fold_errors(f2, fs / 2.0, cands, cfg, model, plans, true, band),
            );
            (r1?, r2?)
        }
        None => {
            let one = |which: usize| -> Result<Vec<Shares>, Error> {
                let f = fold(x, which, fs, cfg, model, lean)?;
                fold_errors(&f, fs / 2.0, cands, cfg, model, &Plans::new(), false, band)
            };
            (one(0)?, one(1)?)
        }
    };
    let n = x.len() as f64;
    Ok(r1
        .iter()
        .zip(&r2)
        .map(|(a, b)| {
            let blocks: Shares = std::array::from_fn(|k| (a[k] + b[k]) / n);
            CvRisk {
                risk: blocks.iter().sum(),
                blocks,
            }
        })
        .collect())
}

/// Sums of squared prediction errors of each candidate fitted on the fold's
/// half (at `fs` Hz) and shifted onto its test half, over each of
/// [`CV_BLOCKS`] consecutive blocks of the test half; `band_limited`: the
/// record's noise is band-limited and blind, so the half's levels are raised
/// as the record's were.
#[allow(clippy::too_many_arguments)]
fn fold_errors(
    f: &Fold,
    fs: f64,
    cands: &[Cand],
    cfg: &Config,
    model: Option<&NoiseModel>,
    plans: &Plans,
    share: bool,
    band_limited: bool,
) -> Result<Vec<Shares>, Error> {
    // The half's levels are bounded by its band as the record's were
    // (raised to it too where the record's noise is band-limited and
    // blind), from its own samples (its band's density per sample, which
    // decimation changes). A half too short for the band's level (fewer
    // than 16 still windows, records under about 20,000 samples) keeps its
    // own levels.
    let mut levels = f.levels.clone();
    if !f.d.imfs.is_empty()
        && let Some(w) = crate::noise::stillest_windows(&f.train, &f.d.imfs.get(0)?)
    {
        super::level::bound_by_band(&mut levels, &f.train, &w, band_limited);
    }
    let inp = Inputs {
        x: &f.train,
        fs,
        d: &f.d,
        cal: &f.cal,
        levels: &levels,
        model,
        ar: None,
    };
    // The half's maximum-likelihood fits (`ar_rts`) see the span of time the
    // record's fit sees: half its samples, at half the rate.
    let mut half_cfg = cfg.clone();
    half_cfg.denoise.ml_max_samples = (cfg.denoise.ml_max_samples / 2).max(64);
    let phases = shift_phases(f.train.len(), f.shift);
    let mut out = Vec::with_capacity(cands.len());
    apply_in_turn(cands, &inp, &half_cfg, plans, share, |_, r| {
        let pred = shift_by(&r.y, &phases, f.test.len(), plans);
        let m = f.test.len();
        out.push(std::array::from_fn(|k| {
            let (lo, hi) = (k * m / CV_BLOCKS, (k + 1) * m / CV_BLOCKS);
            f.test[lo..hi]
                .iter()
                .zip(&pred[lo..hi])
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
        }));
        Ok(())
    })?;
    Ok(out)
}

/// Band-limited values of `v` at positions i + shift, i = 0..len, from the FFT of
/// its half-sample-symmetric extension (v, reversed v), which has no jump at the
/// ends (v first extended by its mirror image about its last sample to a length
/// of a fast transform: `spectral::symmetric_spectrum`). The Nyquist bin,
/// whose phase a half-sample shift leaves undefined, is dropped. O(M log M).
pub fn fractional_shift(v: &[f64], shift: f64, len: usize, plans: &Plans) -> Vec<f64> {
    shift_by(v, &shift_phases(v.len(), shift), len, plans)
}

/// The phase factors of a shift by `shift` samples of a series of `m`
/// samples, applied to the bins 0..=m of its symmetric extension (the last
/// one dropped: [`fractional_shift`]); one table serves every series of
/// that length and shift.
fn shift_phases(m: usize, shift: f64) -> Vec<Complex<f64>> {
    // The transform is of the series extended to m' samples
    // ([`spectral::symmetric_spectrum`]).
    let m = spectral::extended_len(m);
    let l = 2 * m;
    (0..=m)
        .map(|k| {
            if k == m {
                return Complex::new(0.0, 0.0);
            }
            let ph = 2.0 * std::f64::consts::PI * k as f64 * shift / l as f64;
            Complex::new(ph.cos(), ph.sin())
        })
        .collect()
}

/// [`fractional_shift`] with its phase table ([`shift_phases`]).
fn shift_by(v: &[f64], phases: &[Complex<f64>], len: usize, plans: &Plans) -> Vec<f64> {
    let (mut buf, mut spec) = spectral::symmetric_spectrum(v, plans);
    let l = buf.len();
    let inv = plans.inverse(l);
    // Bins 0..=l/2 of a real series (the others are their conjugates, shifted
    // by the conjugate phase); the DC bin stays real, the Nyquist bin goes.
    let last = spec.len() - 1;
    for (k, (c, p)) in spec.iter_mut().zip(phases).enumerate() {
        if k == last {
            *c = Complex::new(0.0, 0.0);
            continue;
        }
        *c *= p;
    }
    spec[0].im = 0.0;
    inv.process(&mut spec, &mut buf)
        .expect("buffer lengths match the plan");
    let scale = 1.0 / l as f64;
    // Positions past the end read the symmetric extension (index wraps to its
    // mirror image), never out of bounds.
    (0..len).map(|i| buf[i.min(l - 1)] * scale).collect()
}
