//! The denoiser: decompose -> screen -> candidates -> choice -> reconstruct,
//! and the paper's three schemes. One file per part: [`schemes`] (`paper`,
//! `ar`, `emd`), [`level`] (the noise each candidate removes), one per
//! candidate ([`spectral`], [`stft`], [`wavelet`], [`interval`]), and
//! [`choice`] (the risk estimate and the rule).
//!
//! Schemes ([`Scheme`]):
//! * `paper` (scheme 3, literally): EMD; Bhattacharyya j and ACF k
//!   ([`crate::screen`]); IMF_1..IMF_j dropped; each mixed IMF_{j+1}..IMF_k
//!   modelled by AR(p), p by the least-squares BIC over 1..=p_max, then a Kalman
//!   RTS smoother (or causal filter) with the AR part and R refitted jointly by
//!   maximum likelihood at that order ([`crate::kalman::fit_ar_plus_noise`]);
//!   signal IMFs and the residue kept. y' = sum filtered mixed + sum signal + r.
//! * `ar` (scheme 1): the whole signal as AR(p) + white(R), p and R by maximum
//!   likelihood and the state-space BIC, then the smoother (or filter).
//! * `emd` (scheme 2, traditional EMD denoising): drop the leading IMFs whose
//!   energy is not significantly above the white-noise energy W_k sigma^2
//!   ([`crate::noise`]): IMF_k is noise while E_k <= W_k sigma^2 (1 + 2.5
//!   sqrt(2 / nu_k)), nu_k its number of extrema (about its degrees of freedom;
//!   a 2.5 sigma bound on the chi-square spread of a noise IMF's energy); the
//!   first significant IMF and all after it are kept.
//! * `iemd` (the default): the robust form, a choice per record among
//!   candidates, EMD supplying the noise model. Why it looks the way it does,
//!   each point measured: (a) the literal j and k boundaries misplace the
//!   noise/signal split (on a swept sine they delete the sweep), and a
//!   narrowband mixed IMF is explained by its AR model with R near 0, so the
//!   Kalman step removes almost nothing; (b) a strong tone is spread by EMD
//!   over several IMFs whose artefacts cancel in the sum, so per-IMF
//!   processing breaks the cancellation and some candidate must work on the
//!   whole signal; (c) an ungated Wiener gain leaks chance noise ("musical
//!   noise"), so every gain is gated by a significance margin; (d) no single
//!   candidate wins on every kind of record. The candidates:
//!     - `spectral_m` ([`spectral`]): a gated Wiener gain on the whole
//!       signal's smoothed periodogram (m = 5 and 33 bins): tones, swings,
//!       slow ramps and sweeps (the half-sample symmetric extension leaks
//!       nothing from the ends);
//!     - `stft_L` ([`stft`]): the same gate in short-time Fourier frames of
//!       L = 64, 256, 1024 samples: drives, bursts, steps, walks;
//!     - `wavelet` ([`wavelet`]): a translation-invariant wavelet Wiener
//!       filter on the whole signal (a pilot by soft thresholding, then
//!       Wiener gains per coefficient): ramps, slow sweeps and hand-turned
//!       rotations, where a gate's fixed resolution smears the slow part;
//!       at one level only (the stillest windows', or the model's density);
//!     - `interval_threshold` ([`interval`]): EMD interval thresholding,
//!       steps and bursts;
//!     - `ar_rts` (scheme 1: tones and swings, where its Wiener-like
//!       smoother keeps the slow wander best) and `emd` (scheme 2); the
//!       literal `paper` scheme is not a candidate (it removes swings and
//!       sweeps with Cauchy sifting, and costs an AR fit per mixed IMF);
//!     - `mean`: the record's mean; `raw`: the input, so the choice is never
//!       worse than doing nothing by the risk estimate.
//!
//!   Each gate-based candidate runs at each white level available
//!   ([`level`]): blind, the median of |IMF_1| and the stillest windows of
//!   IMF_1 (a walk's first seconds); with a sensor noise model, its level
//!   and drift spectrum only. The choice ([`choice`]): the least even/odd
//!   cross-validated risk among the candidates whose Stein unbiased risk on
//!   the record is within a few standard errors of the least (where the
//!   cross-validation cannot tell two apart, the one of significantly lower
//!   Stein risk); with a noise
//!   model a drift-rejecting candidate (`mean`, `spectral` or `wavelet` at
//!   the model's density) is preferred while both its risks exceed those of that choice
//!   by no more than twice the drift variance the model predicts a tracking
//!   estimate could follow over the record. No shortcut decides before the
//!   risk estimates, so no motion well above the noise comes out flat
//!   ([`choice`] says why).
//!   Screening (j, k, the distances and ACF variances) is computed and
//!   reported in every scheme as diagnostics.
//!
//! A noise model ([`crate::noise_model`], `denoise.noise`) is checked
//! against the record: its white level may not exceed twice the record's
//! (the record cannot be quieter than its sensor), nor fall below a
//! twentieth of its stillest windows' level (a model of another sensor, rate
//! or unit); either is an error, never a silent fallback. The record's level
//! for the first test is the largest of its median-|IMF_1| level and
//! sqrt(m sigma^2(m)) at m = 2, 4, 8, 16 samples (sigma^2 the Allan variance
//! of the record in per-sample units, `band_level`): for white noise of
//! per-sample sigma each is sigma, while a sensor that low-passes its output
//! on chip has lost noise in IMF_1's band only (fs/4 to fs/2), so there the
//! IMF_1 level reads low (0.146 for 0.30 deg/s white noise through a 20 Hz
//! low-pass at 100 Hz) and m = 8 already gives 0.28: the model of that
//! sensor, whose Allan fit starts past the filter's band ([`crate::allan`]),
//! is its own and must pass. Motion only raises the record's levels.
//!
//! Cost: one EMD of the record plus, for `iemd`, one EMD of each half and the
//! white-noise calibration (cached), every candidate applied to the record
//! for its Stein risk (the band's outputs kept, so the winner is not
//! recomputed), and the few candidates the rule may pick applied to each
//! half; the gates are O(N log N) each, the AR fits one FFT plus a Whittle
//! scan and a few exact passes of O(N_fit p), N_fit <= `ml_max_samples`.
//! Threads ([`crate::parallel::join`]): beside the record's decomposition
//! and screening run what needs neither, the two halves' decompositions
//! side by side and the record's `ar_rts` fit (the largest candidate:
//! alone after the decomposition it left the second core idle); the
//! candidates on the record are then dealt to two threads, and the two
//! folds of the cross-validation run side by side. The gates at the two
//! white levels share one forward transform, and the call's FFT plans
//! ([`crate::fft`]) serve every stage and thread. Each part is sequential
//! code, so the result does not depend on the number of threads. Measured
//! (`benches/pipeline.py`, one axis of 1 h at 100 Hz): 5.5 EMDs of that
//! record before these layouts, 3.1-3.9 after; callgrind, 9.2e9 instructions
//! before, 7.5e9 after (the shared transforms and plans, and the Kalman
//! passes with fixed-size state).
//! Memory: the IMFs of the record and of both halves (2 n_imfs N), the kept
//! outputs of the band (a few N), the record's `ar_rts` output (N), plus
//! each running decomposition's buffers (about 10 N). A record of more than
//! `denoise.low_memory_above` samples (default 2^21) is denoised in the
//! low-memory way ([`low_memory`]): every decomposition keeps IMF_1 in memory
//! and the other IMFs in an anonymous temporary file ([`crate::emd::store`]),
//! which each stage reads back one IMF at a time, and the parts above (and the
//! axes in [`denoise_axes`]) run one after another, so one decomposition runs
//! at a time, the candidates run one after another on one thread, no
//! candidate's output is kept (the winner is applied again) and each
//! candidate and the screening plan their FFTs afresh (a planner keeps every
//! plan, and a plan of the record's length holds about its size in
//! twiddles). The
//! arithmetic is the same, so is the output, bit for bit; the
//! price is the lost parallelism and a few sequential reads of the file.

pub mod choice;
pub mod interval;
pub mod level;
pub mod schemes;
pub mod spectral;
pub mod stft;
pub mod wavelet;

use serde::{Deserialize, Serialize};

use crate::config::{Config, Scheme};
use crate::emd::store::StoredDecomposition;
use crate::emd::{ImfDiagnostics, decompose_stored};
use crate::error::Error;
use crate::fft::Plans;
use crate::gaps::Gap;
use crate::kalman::NoiseFit;
use crate::model::{ArModel, Checks, Family, Whiteness};
use std::sync::Arc;

use crate::noise::{Calibration, calibration};
use crate::noise_model::{NoiseModel, per_axis};
use crate::screen::{Class, Screening, screen_stored_with};

pub use choice::fractional_shift;
use level::{NoiseEstimates, NoiseLevel, Source};

/// Fewest samples the denoiser accepts.
pub const MIN_SAMPLES: usize = 64;

/// The model of one mixed IMF (scheme `paper`), with every check reported.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MixedModel {
    /// 1-based IMF index.
    pub imf: usize,
    /// Zero-mean and normality checks (not gating).
    pub checks: Checks,
    /// Family from the ACF/PACF cut-offs (paper Table 1).
    pub family: Family,
    /// Least-squares AR model at the BIC order, and the BIC of each order 1..
    pub least_squares: ArModel,
    pub bic: Vec<f64>,
    /// Yule-Walker (Levinson-Durbin) model of the same order.
    pub yule_walker: ArModel,
    /// Whiteness of the least-squares residual.
    pub whiteness: Whiteness,
    /// The state-space model used by the Kalman step: AR part and R by maximum
    /// likelihood at the BIC order.
    pub kalman: Option<NoiseFit>,
}

/// The risk estimate of one `iemd` candidate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    pub name: String,
    /// Even/odd cross-validated mean squared prediction error; only for the
    /// candidates the rule may pick (the band's eligible members and, with a
    /// model, the eligible drift-rejecting ones), else None.
    pub cv_risk: Option<f64>,
    /// Stein's unbiased estimate of the mean squared error on the record, at
    /// the white level (the model's, else the stillest windows').
    pub sure_risk: Option<f64>,
}

/// Everything the denoiser computed for one axis: the series and the report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Denoised {
    /// The denoised series, same length as the input.
    pub denoised: Vec<f64>,
    /// The decomposition of the input: IMF_1 first, and the residue.
    pub imfs: Vec<Vec<f64>>,
    pub residue: Vec<f64>,
    /// Everything else: screening, classes, models, the `iemd` choice.
    pub report: Report,
}

/// What the denoiser found besides the series: what the CLI's `--json` report
/// and the Python result's `report` hold, per axis. Units: the input's (deg/s
/// for gyro rates); noise_sigma is the white-noise standard deviation per sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    pub scheme: Scheme,
    pub n_imfs: usize,
    /// Sifting diagnostics of each IMF.
    pub diagnostics: Vec<ImfDiagnostics>,
    /// Noise boundary j and signal boundary k (1-based, screening), and the
    /// screening statistics.
    pub j: usize,
    pub k: usize,
    pub bhattacharyya: Vec<f64>,
    pub acf_variance: Vec<f64>,
    pub acf_lags: usize,
    /// Class of each IMF as the scheme used it (`paper`: the screening's;
    /// `emd`: noise or signal; `iemd`: as the chosen candidate used them: for
    /// interval thresholding noise when no interval was kept, signal when all
    /// were, mixed otherwise; signal for every IMF under the whole-signal
    /// candidates (`spectral`, `stft`, `ar_rts`, `raw`), which drop none;
    /// noise for every IMF under `mean`).
    pub classes: Vec<Class>,
    /// Models of the mixed IMFs (scheme `paper`).
    pub models: Vec<MixedModel>,
    /// Whole-signal model (schemes `ar`, and `iemd` when it chose `ar_rts`).
    pub signal_model: Option<NoiseFit>,
    /// White noise level sigma (per sample) that the scheme or the chosen
    /// candidate used (schemes `emd`, `iemd`; None for `paper` and `ar`, and
    /// for the candidates that use none), and where it came from.
    pub noise_sigma: Option<f64>,
    pub noise_level: Option<NoiseLevel>,
    /// Every white level estimated (schemes `emd`, `iemd`): from IMF_1's
    /// median, from its stillest windows, and from the noise model.
    pub noise_estimates: Option<NoiseEstimates>,
    /// `iemd` with a noise model: the trackable drift variance D_t it
    /// predicts over the record ([`crate::noise_model`]), the choice's
    /// allowance for drift-rejecting candidates ([`choice`]).
    pub drift_variance: Option<f64>,
    /// `iemd`: the candidates with their cross-validated risks, and the one
    /// chosen.
    pub candidates: Vec<Candidate>,
    pub chosen: Option<String>,
    /// Runs of non-finite input samples filled by interpolation before
    /// denoising (`denoise.fill_gaps`; empty when there were none).
    pub gaps_filled: Vec<Gap>,
    /// Schemes `emd`, `iemd`: how white the noise of the record's stillest
    /// stretches is at the sample scale, 1 for white noise
    /// ([`crate::noise::still_whiteness`]); None when the record has too few
    /// windows to tell.
    #[serde(default)]
    pub noise_whiteness: Option<f64>,
    /// What the user should know about this result, one sentence each (the
    /// CLI prints them, Python issues them as warnings). Today one: blind,
    /// noise whose whiteness is below
    /// [`crate::noise::BAND_LIMITED_WHITENESS`] (a gyro's on-chip low-pass),
    /// whose level is then read from the band below the filter
    /// ([`level::bound_by_band`]) and which a noise model can do better on.
    #[serde(default)]
    pub warnings: Vec<String>,
}

/// Denoises one axis sampled at `fs` Hz.
pub fn denoise(x: &[f64], fs: f64, cfg: &Config) -> Result<Denoised, Error> {
    denoise_with(x, fs, cfg, true)
}

/// The noise model of each of `n_axes` axes (`denoise.noise`).
fn models_of(cfg: &Config, n_axes: usize) -> Result<Vec<Option<NoiseModel>>, Error> {
    match &cfg.denoise.noise {
        None => Ok(vec![None; n_axes]),
        // Each model was validated with the configuration (`Config::validate`).
        Some(models) => Ok(per_axis(models, n_axes)?.into_iter().map(Some).collect()),
    }
}

/// [`denoise`], with the record's IMFs and residue in the result only when
/// `keep_imfs` holds; otherwise `imfs` and `residue` come back empty, and the
/// IMFs of a long record are never read back into memory (what the command
/// line does unless it plots them).
pub fn denoise_with(x: &[f64], fs: f64, cfg: &Config, keep_imfs: bool) -> Result<Denoised, Error> {
    cfg.validate()?;
    if !(fs.is_finite() && fs > 0.0) {
        return Err(Error::SampleRate(fs));
    }
    if x.is_empty() {
        return Err(Error::EmptyInput);
    }
    let model = models_of(cfg, 1)?.remove(0);
    let (x, gaps) = crate::gaps::fill(x, cfg.denoise.fill_gaps, None)?;
    if x.len() < MIN_SAMPLES {
        return Err(Error::TooShort {
            len: x.len(),
            min: MIN_SAMPLES,
            what: "denoising",
        });
    }
    let mut d = denoise_checked(&x, fs, cfg, model.as_ref(), None, keep_imfs, None)?;
    d.report.gaps_filled = gaps;
    Ok(d)
}

/// Every `iemd` candidate applied to the whole record `x` (each by name, with
/// the seconds it took), for benchmarks and diagnosis: what the choice picks
/// among. Blind unless `denoise.noise` holds a model (the first one). The
/// first two entries, with empty outputs, are the stages before the
/// candidates: `"decompose+screen"` and `"calibration+levels"`.
#[doc(hidden)]
pub fn candidate_outputs(
    x: &[f64],
    fs: f64,
    cfg: &Config,
) -> Result<Vec<(String, Vec<f64>, f64)>, Error> {
    use std::time::Instant;
    cfg.validate()?;
    let model = models_of(cfg, 1)?.remove(0);
    let lean = low_memory(x.len(), cfg);
    let plans = Plans::new();
    let t0 = Instant::now();
    let (d, _) = decompose_and_screen(x, cfg, lean, &plans)?;
    let t1 = Instant::now();
    let (cal, mut levels) = record_levels(x, &d, cfg, model.as_ref(), fs)?;
    band_limited_levels(x, &d, &mut levels)?;
    level::power_level(&mut levels, x.len());
    let t2 = Instant::now();
    let mut out = vec![
        (
            "decompose+screen".to_string(),
            Vec::new(),
            (t1 - t0).as_secs_f64(),
        ),
        (
            "calibration+levels".to_string(),
            Vec::new(),
            (t2 - t1).as_secs_f64(),
        ),
    ];
    let inp = choice::Inputs {
        x,
        fs,
        d: &d,
        cal: &cal,
        levels: &levels,
        model: model.as_ref(),
        ar: None,
    };
    for c in choice::candidates(model.is_some()) {
        let t = Instant::now();
        let y = choice::apply(c, &inp, cfg, &plans)?.y;
        out.push((c.name(), y, t.elapsed().as_secs_f64()));
    }
    Ok(out)
}

/// Denoises each axis, in parallel across axes (one after another for a long
/// record, [`low_memory`]); the result equals calling [`denoise`] on each
/// (with that axis's noise model when `denoise.noise` holds one per axis).
pub fn denoise_axes(axes: &[&[f64]], fs: f64, cfg: &Config) -> Result<Vec<Denoised>, Error> {
    denoise_axes_with(axes, fs, cfg, true)
}

/// [`denoise_axes`], with the IMFs and residues in the result only when
/// `keep_imfs` holds (see [`denoise_with`]).
pub fn denoise_axes_with(
    axes: &[&[f64]],
    fs: f64,
    cfg: &Config,
    keep_imfs: bool,
) -> Result<Vec<Denoised>, Error> {
    cfg.validate()?;
    if !(fs.is_finite() && fs > 0.0) {
        return Err(Error::SampleRate(fs));
    }
    let models = models_of(cfg, axes.len())?;
    let filled = crate::gaps::fill_axes(axes, cfg.denoise.fill_gaps)?;
    if axes[0].len() < MIN_SAMPLES {
        return Err(Error::TooShort {
            len: axes[0].len(),
            min: MIN_SAMPLES,
            what: "denoising",
        });
    }
    let items: Vec<(usize, &[f64])> = filled
        .iter()
        .enumerate()
        .map(|(i, (x, _))| (i, x.as_ref()))
        .collect();
    // The axes have one length: outside the low-memory way they share one set
    // of FFT plans (a plan's twiddles are computed once, not once an axis).
    let lean = low_memory(axes[0].len(), cfg);
    let shared = (!lean).then(Plans::new);
    let out = crate::parallel::map_if(!lean, &items, |&(i, x)| {
        let axis = (axes.len() > 1).then_some(i);
        denoise_checked(
            x,
            fs,
            cfg,
            models[i].as_ref(),
            axis,
            keep_imfs,
            shared.as_ref(),
        )
    });
    let mut out = out.into_iter().collect::<Result<Vec<_>, _>>()?;
    for (d, (_, gaps)) in out.iter_mut().zip(filled) {
        d.report.gaps_filled = gaps;
    }
    Ok(out)
}

/// Whether a record of `n` samples is denoised in the low-memory way: more
/// than `denoise.low_memory_above` samples. Its IMFs (all but IMF_1) are then
/// kept in a temporary file ([`crate::emd::store`]), the parts of the
/// denoiser run one after another, and the axes of a recording one at a time;
/// the output is the same, bit for bit.
pub fn low_memory(n: usize, cfg: &Config) -> bool {
    n > cfg.denoise.low_memory_above
}

/// Bytes of IMFs a decomposition of `n` samples keeps in memory: all of them,
/// or in the low-memory way only IMF_1 (read by every IMF-based scheme).
fn imf_budget(n: usize, lean: bool) -> usize {
    if lean { 8 * n } else { usize::MAX }
}

/// The decomposition of `x` and its screening.
fn decompose_and_screen(
    x: &[f64],
    cfg: &Config,
    lean: bool,
    plans: &Plans,
) -> Result<(StoredDecomposition, Screening), Error> {
    let d = decompose_stored(x, &cfg.emd, imf_budget(x.len(), lean))?;
    let s = screen_stored_with(x, &d.imfs, &cfg.screen, plans)?;
    Ok((d, s))
}

/// The white-noise calibration for a decomposed series `x` (decomposition
/// `d`) and its white levels ([`level`]), capped by its finest scale
/// ([`level::cap_to_finest`]); `fs` is the rate at which the model's level
/// is taken (the record's, also for its halves).
fn record_levels(
    x: &[f64],
    d: &StoredDecomposition,
    cfg: &Config,
    model: Option<&NoiseModel>,
    fs: f64,
) -> Result<(Arc<Calibration>, NoiseEstimates), Error> {
    let dc = &cfg.denoise;
    let cal = calibration(
        d.residue.len(),
        dc.calibration_len,
        dc.calibration_runs,
        &cfg.emd,
    );
    if d.imfs.is_empty() {
        let levels = NoiseEstimates::new(0.0, 0.0, model.map(|m| m.white_sigma(fs)));
        return Ok((cal, levels));
    }
    let mut levels = level::estimates(&d.imfs.get(0)?, &cal, model, fs);
    level::cap_to_finest(&mut levels, x);
    Ok((cal, levels))
}

/// The whiteness of the record's noise ([`crate::noise::still_whiteness`]);
/// without a model, below [`crate::noise::BAND_LIMITED_WHITENESS`], the
/// record levels are raised to the band below the filter; either way they
/// are capped by it ([`level::bound_by_band`]).
fn band_limited_levels(
    x: &[f64],
    d: &StoredDecomposition,
    levels: &mut NoiseEstimates,
) -> Result<Option<f64>, Error> {
    if d.imfs.is_empty() {
        return Ok(None);
    }
    // Both figures are read in the same windows, chosen once.
    let Some(windows) = crate::noise::stillest_windows(x, &d.imfs.get(0)?) else {
        return Ok(None);
    };
    let w = crate::noise::still_whiteness(x, &windows);
    // Jumps in every still window (a square wave's) take the sums' ratio
    // down as a filter does; the finest scale's medians do not see them.
    let limit = crate::noise::BAND_LIMITED_WHITENESS;
    let band_limited = levels.noise_model.is_none()
        && w.is_some_and(|w| w < limit)
        && levels.finest_whiteness.is_none_or(|f| f < limit);
    level::bound_by_band(levels, x, &windows, band_limited);
    Ok(w)
}

/// The record's white level for the model check (module doc): the largest
/// of `imf1` and sqrt(m sigma^2(m)) over m = 2, 4, 8, 16 samples within the
/// record, sigma^2 its overlapping Allan variance in per-sample units.
/// O(N) per m.
fn band_level(x: &[f64], imf1: f64) -> f64 {
    let ms: Vec<usize> = [2, 4, 8, 16]
        .into_iter()
        .filter(|&m| 2 * m < x.len())
        .collect();
    if ms.is_empty() {
        return imf1;
    }
    // At fs = 1 a tau is m samples and the variance is per sample.
    crate::allan::oadev(x, 1.0, &crate::allan::TauSet::Samples(ms))
        .map(|a| {
            a.m.iter()
                .zip(&a.adev)
                .map(|(&m, &d)| d * (m as f64).sqrt())
                .fold(imf1, f64::max)
        })
        .unwrap_or(imf1)
}

/// A model whose white level the record contradicts is an error (module doc).
fn check_model(x: &[f64], levels: &NoiseEstimates, axis: Option<usize>) -> Result<(), Error> {
    let Some(model) = levels.noise_model else {
        return Ok(());
    };
    // The Allan passes run only where IMF_1 alone would refuse the model.
    let record = if model > 2.0 * levels.imf1_median && levels.imf1_median > 0.0 {
        band_level(x, levels.imf1_median)
    } else {
        levels.imf1_median
    };
    if model > 2.0 * record && record > 0.0 {
        return Err(Error::NoiseMismatch {
            axis,
            model,
            record,
            relation: "more than twice",
            reason: "a record cannot be quieter than its sensor: a model of another sensor, rate or unit?",
        });
    }
    if model < levels.still_windows / 20.0 {
        return Err(Error::NoiseMismatch {
            axis,
            model,
            record: levels.still_windows,
            relation: "less than a twentieth of",
            reason: "even the stillest stretches are far noisier than the model: another sensor, rate or unit?",
        });
    }
    Ok(())
}

fn denoise_checked(
    x: &[f64],
    fs: f64,
    cfg: &Config,
    model: Option<&NoiseModel>,
    axis: Option<usize>,
    keep_imfs: bool,
    shared: Option<&Plans>,
) -> Result<Denoised, Error> {
    let dc = &cfg.denoise;
    let lean = low_memory(x.len(), cfg);
    // The call's FFT plans, or the ones the caller shares between calls.
    let own;
    let plans = match shared {
        Some(p) => p,
        None => {
            own = Plans::new();
            &own
        }
    };
    // The decomposition and screening of the record, and beside them what does
    // not need them (the whole-signal AR fit: scheme `ar`, and the `ar_rts`
    // candidate of `iemd`; the cross-validation's halves).
    let (record, side) = crate::parallel::join_if(
        !lean,
        // The call's FFT plans, shared by the screening and the candidates;
        // in the low-memory way the screening's are its own, dropped after it
        // (a plan of the record's length holds twiddles of about its size).
        || {
            let own = lean.then(Plans::new);
            decompose_and_screen(x, cfg, lean, own.as_ref().unwrap_or(plans))
        },
        || match dc.scheme {
            Scheme::Ar => Ok(Side::Ar(schemes::ar_scheme(x, dc))),
            Scheme::Iemd => {
                // In the low-memory way the candidates run one at a time, `ar_rts`
                // among them: its output is not held from the start.
                let (h, ar) = crate::parallel::join_if(
                    !lean,
                    || choice::halves(x, fs, cfg, model, lean),
                    || (!lean).then(|| schemes::ar_scheme(x, dc)),
                );
                h.map(|h| Side::Halves(Box::new(h), ar))
            }
            Scheme::Paper | Scheme::Emd => Ok(Side::None),
        },
    );
    let (d, screening) = record?;
    let mut report = Report {
        scheme: dc.scheme,
        n_imfs: d.n_imfs(),
        diagnostics: d.diagnostics.clone(),
        j: screening.j,
        k: screening.k,
        bhattacharyya: screening.bhattacharyya.clone(),
        acf_variance: screening.acf_variance.clone(),
        acf_lags: screening.acf_lags,
        classes: (0..d.n_imfs()).map(|i| screening.class(i)).collect(),
        models: Vec::new(),
        signal_model: None,
        noise_sigma: None,
        noise_level: None,
        noise_estimates: None,
        noise_whiteness: None,
        warnings: Vec::new(),
        drift_variance: None,
        candidates: Vec::new(),
        chosen: None,
        gaps_filled: Vec::new(),
    };
    let side = side?;
    let denoised = match (dc.scheme, side) {
        (Scheme::Paper, _) => {
            let (y, models) = schemes::paper_scheme(&d, &screening, dc)?;
            report.models = models;
            y
        }
        (_, Side::Ar((y, m))) => {
            report.signal_model = m;
            y
        }
        (scheme, side) => {
            let (halves, ar) = match side {
                Side::Halves(h, ar) => (Some(h), ar),
                _ => (None, None),
            };
            let (cal, mut levels) = record_levels(x, &d, cfg, model, fs)?;
            report.noise_whiteness = band_limited_levels(x, &d, &mut levels)?;
            level::power_level(&mut levels, x.len());
            check_model(x, &levels, axis)?;
            let inp = choice::Inputs {
                x,
                fs,
                d: &d,
                cal: &cal,
                levels: &levels,
                model,
                ar: ar.as_ref(),
            };
            let (cand, r) = match halves {
                Some(h) => {
                    let (cand, r, list, drift) = choice::pick(&h, &inp, cfg, lean, plans)?;
                    report.drift_variance = drift;
                    report.chosen = Some(cand.name());
                    report.candidates = list;
                    (cand, r)
                }
                None => {
                    debug_assert_eq!(scheme, Scheme::Emd);
                    let cand = choice::Cand {
                        kind: choice::Kind::Emd,
                        source: Source::Imf1Median,
                    };
                    (cand, choice::apply(cand, &inp, cfg, plans)?)
                }
            };
            report.classes = r.classes;
            report.signal_model = r.model;
            if let Some(source) = cand.level_source() {
                let sigma = levels.of(source);
                report.noise_sigma = Some(sigma);
                report.noise_level = Some(NoiseLevel { sigma, source });
            }
            let y = r.y;
            // `still_band` is set only blind and below the mark (`band_limited_levels`).
            if let (Some(w), Some(band)) = (report.noise_whiteness, levels.still_band) {
                report.warnings.push(band_limited_warning(w, band));
            }
            report.noise_estimates = Some(levels);
            y
        }
    };
    let (imfs, residue) = if keep_imfs {
        (d.imfs.into_vecs()?, d.residue)
    } else {
        (Vec::new(), Vec::new())
    };
    Ok(Denoised {
        denoised,
        imfs,
        residue,
        report,
    })
}

/// The warning for blind denoising of band-limited noise (whiteness `w`,
/// the level `band` read from the band below the filter).
fn band_limited_warning(w: f64, band: f64) -> String {
    format!(
        "the noise of the record's stillest stretches is band-limited (whiteness {w:.2}, white \
         noise 1; a gyro's on-chip low-pass filter?): its white level is read from the band \
         below the filter ({band:.4} per sample); the noise model of a static recording of this \
         sensor at the same settings (`iemd allan --json`, then `--noise` / `noise=`) can do \
         better: with it the level and the drift are the sensor's"
    )
}

/// What a scheme computes without the decomposition of the record, beside it.
enum Side {
    None,
    /// Scheme `ar`: the estimate and the model.
    Ar((Vec<f64>, Option<NoiseFit>)),
    /// Scheme `iemd`: the cross-validation's halves, decomposed (boxed: two
    /// decompositions beside a pointer-sized alternative), and the `ar_rts`
    /// candidate on the record (not in the low-memory way).
    Halves(Box<choice::Halves>, Option<(Vec<f64>, Option<NoiseFit>)>),
}

#[cfg(test)]
mod tests;
