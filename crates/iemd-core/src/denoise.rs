//! The denoiser: decompose -> screen -> model -> filter -> reconstruct, and the
//! paper's three schemes.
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
//! * `iemd` (the default): the robust form. Why it looks the way it does:
//!   measured on simulated 100 Hz records, (a) the literal j and k boundaries
//!   misplace the noise/signal split (on a swept sine they delete the sweep), and
//!   a narrowband mixed IMF is explained by its AR model with R near 0, so the
//!   Kalman step removes almost nothing; (b) per-IMF processing of a strong tone,
//!   which EMD spreads over several IMFs whose artefacts cancel in the sum,
//!   breaks the cancellation, so one candidate must work on the whole signal;
//!   (c) no single candidate wins on every kind of record. So `iemd` chooses per
//!   record among
//!     - `interval_threshold`: EMD interval thresholding (Kopsinis and
//!       McLaughlin 2009): each zero-crossing interval of IMF_k is kept when its
//!       extremum exceeds T_k = C sqrt(2 W_k sigma^2 ln N) (C = 1), else zeroed;
//!       the residue is kept. It localises steps and bursts;
//!     - `ar_rts`: scheme 1 on the whole signal (tones, swings);
//!     - `emd`: the significance-gated partial reconstruction above;
//!     - `paper`: scheme 3 as above (on still records its screening removes
//!       almost everything, which is then right);
//!     - `mean`: the record's mean, the best estimate of a still record whose
//!       noise is white;
//!     - `raw`: the input itself, so the choice is never worse than doing nothing
//!       by the risk estimate;
//!
//!   First, a still-record test: the record's own overlapping Allan deviation
//!   (octave taus) is fitted by the IEEE 952 model sum C_n tau^n
//!   ([`crate::allan`]), and chi^2 = sum_tau edf/2 ((sigma_hat^2 - model)/model)^2
//!   is compared with chi^2(#taus - #terms). When the model explains the curve
//!   (p >= 1e-3) the record holds sensor noise about a constant rate only: its
//!   slow wander is bias instability and rate random walk, which a
//!   cross-validation would keep as signal (it is predictable from
//!   neighbouring samples), so `mean` is chosen outright. On simulated records
//!   chi^2/dof is 0.5-0.8 static or at a constant rate and above 600 for swing,
//!   sweep and vehicle; 1-2.6 on the still imucal poses and 81 on their turns.
//!
//!   Otherwise the choice is made by a risk estimate that never sees the truth: even/odd two-fold cross
//!   validation. Each candidate denoises the even samples (at fs/2) and predicts
//!   the odd ones by band-limited half-sample interpolation (FFT of the
//!   half-sample-symmetric extension), and vice versa; the candidate with the
//!   smallest mean squared prediction error is applied to the whole record.
//!   Screening (j, k, the distances and ACF variances) is computed and reported
//!   in every scheme as diagnostics.
//!
//! Cost: one EMD of the record plus, for `iemd`, one EMD of each half and the
//! white-noise calibration (cached); the AR fits are O(N_fit p_max^2 grid) with
//! N_fit <= `ml_max_samples`; everything else is O(N log N). What does not need
//! the record's decomposition (the cross-validation, the whole-signal AR fit)
//! runs beside it, and the two cross-validation halves run side by side
//! ([`crate::parallel::join`]); each is sequential code, so the result does not
//! depend on the number of threads. Memory: the record's IMFs (n_imfs N) and,
//! while the cross-validation runs, those of both halves, plus each running
//! decomposition's buffers (about 10 N). A record of more than
//! `denoise.low_memory_above` samples (default 2^21) is denoised in the
//! low-memory way ([`low_memory`]): every decomposition keeps IMF_1 in memory
//! and the other IMFs in an anonymous temporary file ([`crate::emd::store`]),
//! which each stage reads back one IMF at a time, and the parts above (and the
//! axes in [`denoise_axes`]) run one after another, so one decomposition runs
//! at a time. The arithmetic is the same, so is the output, bit for bit; the
//! price is the lost parallelism and a few sequential reads of the file.

use rustfft::{FftPlanner, num_complex::Complex};
use serde::{Deserialize, Serialize};

use crate::config::{Config, DenoiseConfig, Scheme};
use crate::emd::store::StoredDecomposition;
use crate::emd::{ImfDiagnostics, decompose_stored};
use crate::error::Error;
use crate::gaps::Gap;
use crate::kalman::{NoiseFit, fit_ar_plus_noise, run};
use crate::model::{self, ArModel, Checks, Family, Whiteness};
use crate::noise::{Calibration, calibration, sigma_from_imf1};
use crate::screen::{Class, Screening, screen_stored};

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
    /// Even/odd cross-validated mean squared prediction error.
    pub cv_risk: f64,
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
    /// were, mixed otherwise; signal for every IMF under `ar_rts` and `raw`,
    /// which drop none; noise for every IMF under `mean`).
    pub classes: Vec<Class>,
    /// Models of the mixed IMFs (scheme `paper`).
    pub models: Vec<MixedModel>,
    /// Whole-signal model (schemes `ar`, and `iemd` when it chose `ar_rts`).
    pub signal_model: Option<NoiseFit>,
    /// Noise level sigma read from IMF_1 (schemes `emd`, `iemd`).
    pub noise_sigma: Option<f64>,
    /// `iemd`: the p-value of the still-record test (None when the record is
    /// too short for it), the candidates with their cross-validated risks (not
    /// computed for a still record), and the one chosen.
    pub still_p_value: Option<f64>,
    pub candidates: Vec<Candidate>,
    pub chosen: Option<String>,
    /// Runs of non-finite input samples filled by interpolation before
    /// denoising (`denoise.fill_gaps`; empty when there were none).
    pub gaps_filled: Vec<Gap>,
}

/// Denoises one axis sampled at `fs` Hz.
pub fn denoise(x: &[f64], fs: f64, cfg: &Config) -> Result<Denoised, Error> {
    denoise_with(x, fs, cfg, true)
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
    let (x, gaps) = crate::gaps::fill(x, cfg.denoise.fill_gaps, None)?;
    if x.len() < MIN_SAMPLES {
        return Err(Error::TooShort {
            len: x.len(),
            min: MIN_SAMPLES,
            what: "denoising",
        });
    }
    let mut d = denoise_checked(&x, cfg, keep_imfs)?;
    d.report.gaps_filled = gaps;
    Ok(d)
}

/// Denoises each axis, in parallel across axes (one after another for a long
/// record, [`low_memory`]); the result equals calling [`denoise`] on each.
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
    let filled = crate::gaps::fill_axes(axes, cfg.denoise.fill_gaps)?;
    if axes[0].len() < MIN_SAMPLES {
        return Err(Error::TooShort {
            len: axes[0].len(),
            min: MIN_SAMPLES,
            what: "denoising",
        });
    }
    let refs: Vec<&[f64]> = filled.iter().map(|(x, _)| x.as_ref()).collect();
    let out = crate::parallel::map_if(!low_memory(axes[0].len(), cfg), &refs, |x| {
        denoise_checked(x, cfg, keep_imfs)
    });
    let mut out = out.into_iter().collect::<Result<Vec<_>, _>>()?;
    for (d, (_, gaps)) in out.iter_mut().zip(filled) {
        d.report.gaps_filled = gaps;
    }
    Ok(out)
}

/// What a scheme computes without the decomposition of the record, beside it.
enum Side {
    None,
    /// Scheme `ar`: the estimate and the model.
    Ar(Vec<f64>, Option<NoiseFit>),
    /// Schemes `emd` and `iemd`: the candidate to apply, the still-record
    /// p-value and the cross-validated candidates (`iemd`).
    Choice {
        kind: Kind,
        still_p_value: Option<f64>,
        candidates: Vec<Candidate>,
    },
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
) -> Result<(StoredDecomposition, Screening), Error> {
    let d = decompose_stored(x, &cfg.emd, imf_budget(x.len(), lean))?;
    let s = screen_stored(x, &d.imfs, &cfg.screen)?;
    Ok((d, s))
}

fn denoise_checked(x: &[f64], cfg: &Config, keep_imfs: bool) -> Result<Denoised, Error> {
    let dc = &cfg.denoise;
    let lean = low_memory(x.len(), cfg);
    // The decomposition and screening of the record, and beside them what does
    // not need them (the whole-signal AR fit, the cross-validation).
    let (record, side) = crate::parallel::join_if(
        !lean,
        || decompose_and_screen(x, cfg, lean),
        || match dc.scheme {
            Scheme::Paper => Ok(Side::None),
            Scheme::Ar => {
                let (y, m) = ar_scheme(x, dc);
                Ok(Side::Ar(y, m))
            }
            Scheme::Emd => Ok(Side::Choice {
                kind: Kind::Emd,
                still_p_value: None,
                candidates: Vec::new(),
            }),
            Scheme::Iemd => choose(x, cfg, lean),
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
        still_p_value: None,
        candidates: Vec::new(),
        chosen: None,
        gaps_filled: Vec::new(),
    };
    let denoised = match side? {
        Side::None => {
            let (y, models) = paper_scheme(&d, &screening, dc)?;
            report.models = models;
            y
        }
        Side::Ar(y, m) => {
            report.signal_model = m;
            y
        }
        Side::Choice {
            kind,
            still_p_value,
            candidates,
        } => {
            if dc.scheme == Scheme::Iemd {
                report.still_p_value = still_p_value;
                report.candidates = candidates;
                report.chosen = Some(kind.name().to_string());
            }
            let cal = calibration(x.len(), dc.calibration_len, dc.calibration_runs, &cfg.emd);
            let r = apply(kind, x, &d, &screening, &cal, cfg)?;
            report.classes = r.classes;
            report.signal_model = r.model;
            report.noise_sigma = Some(sigma_of(&d, &cal)?);
            r.y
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

/// The `iemd` choice: `mean` for a still record, else the candidate with the
/// smallest cross-validated risk.
fn choose(x: &[f64], cfg: &Config, lean: bool) -> Result<Side, Error> {
    let still_p_value = still_p_value(x);
    if still_p_value.is_some_and(|p| p >= STILL_P) {
        return Ok(Side::Choice {
            kind: Kind::Mean,
            still_p_value,
            candidates: Vec::new(),
        });
    }
    let kinds = [
        Kind::IntervalThreshold,
        Kind::ArRts,
        Kind::Emd,
        Kind::Paper,
        Kind::Mean,
        Kind::Raw,
    ];
    let risks = cross_validate(x, &kinds, cfg, lean)?;
    let best = (0..kinds.len())
        .min_by(|&a, &b| risks[a].total_cmp(&risks[b]))
        .unwrap_or(kinds.len() - 1);
    Ok(Side::Choice {
        kind: kinds[best],
        still_p_value,
        candidates: kinds
            .iter()
            .zip(&risks)
            .map(|(k, &r)| Candidate {
                name: k.name().to_string(),
                cv_risk: r,
            })
            .collect(),
    })
}

fn sum_into(y: &mut [f64], v: &[f64]) {
    y.iter_mut().zip(v).for_each(|(a, b)| *a += b);
}

/// Scheme 3, literally.
fn paper_scheme(
    d: &StoredDecomposition,
    s: &Screening,
    dc: &DenoiseConfig,
) -> Result<(Vec<f64>, Vec<MixedModel>), Error> {
    let mut y = d.residue.clone();
    let mut models = Vec::new();
    d.imfs.for_each(|i, imf| match s.class(i) {
        Class::Noise => {}
        Class::Signal => sum_into(&mut y, imf),
        Class::Mixed => {
            let (m, filtered) = model_mixed(i, imf, dc);
            sum_into(&mut y, &filtered);
            models.push(m);
        }
    })?;
    Ok((y, models))
}

/// Models and filters one mixed IMF (0-based index `i`).
fn model_mixed(i: usize, imf: &[f64], dc: &DenoiseConfig) -> (MixedModel, Vec<f64>) {
    let pmax = dc.ar_max_order.min(imf.len() / 4).max(1);
    let checks = model::checks(imf);
    let gamma = model::autocovariance(imf, 40.min(imf.len() - 1));
    let acf: Vec<f64> = if gamma[0] > 0.0 {
        gamma[1..].iter().map(|g| g / gamma[0]).collect()
    } else {
        vec![0.0; gamma.len() - 1]
    };
    let (_, pacf) = model::levinson_durbin(&gamma);
    let family = model::identify(&acf, &pacf, imf.len());
    let (ls, neq) = model::least_squares(imf, pmax);
    let bic: Vec<f64> = ls
        .iter()
        .map(|(p, m)| model::bic(neq, m.sigma2, *p))
        .collect();
    let best = (0..ls.len()).min_by(|&a, &b| bic[a].total_cmp(&bic[b]));
    let (p, least_squares) = match best {
        Some(b) => ls[b].clone(),
        None => (
            1,
            ArModel {
                phi: vec![0.0],
                sigma2: gamma[0],
            },
        ),
    };
    let yw = model::yule_walker(imf, p);
    let yule_walker = yw.last().cloned().unwrap_or(ArModel {
        phi: vec![0.0; p],
        sigma2: gamma[0],
    });
    let whiteness = model::whiteness(
        &model::residuals(imf, &least_squares),
        20.min(imf.len() / 4).max(1),
    );
    let kalman = fit_ar_plus_noise(imf, p, p, dc.ml_max_samples);
    let filtered = match &kalman {
        Some(fit) => filter_with(fit, imf, dc.smoother),
        None => imf.to_vec(),
    };
    (
        MixedModel {
            imf: i + 1,
            checks,
            family,
            least_squares,
            bic,
            yule_walker,
            whiteness,
            kalman,
        },
        filtered,
    )
}

fn filter_with(fit: &NoiseFit, y: &[f64], smoother: bool) -> Vec<f64> {
    let ss = fit.model.steady_state();
    let yc: Vec<f64> = y.iter().map(|v| v - fit.mean).collect();
    let f = run(&ss, &yc, smoother);
    let est = if smoother {
        f.smoothed.unwrap_or(f.filtered)
    } else {
        f.filtered
    };
    est.iter().map(|v| v + fit.mean).collect()
}

/// Scheme 1: the whole signal as AR + white noise.
fn ar_scheme(x: &[f64], dc: &DenoiseConfig) -> (Vec<f64>, Option<NoiseFit>) {
    match fit_ar_plus_noise(x, 1, dc.ar_max_order, dc.ml_max_samples) {
        Some(fit) => (filter_with(&fit, x, dc.smoother), Some(fit)),
        None => (x.to_vec(), None),
    }
}

fn sigma_of(d: &StoredDecomposition, cal: &Calibration) -> Result<f64, Error> {
    if d.imfs.is_empty() {
        return Ok(0.0);
    }
    Ok(sigma_from_imf1(&d.imfs.get(0)?, cal))
}

/// Scheme 2: drop the leading IMFs not significantly above the noise energy.
/// Returns the estimate and the index of the first kept IMF.
fn emd_scheme(d: &StoredDecomposition, cal: &Calibration) -> Result<(Vec<f64>, usize), Error> {
    let sigma = sigma_of(d, cal)?;
    let n = d.residue.len() as f64;
    let mut keep_from = None;
    d.imfs.for_each(|k, imf| {
        if keep_from.is_none() {
            let e = imf.iter().map(|v| v * v).sum::<f64>() / n;
            let nu = d.diagnostics[k].extrema.max(1) as f64;
            if e > cal.energy_of(k) * sigma * sigma * (1.0 + 2.5 * (2.0 / nu).sqrt()) {
                keep_from = Some(k);
            }
        }
    })?;
    let keep_from = keep_from.unwrap_or(d.n_imfs());
    let mut y = d.residue.clone();
    d.imfs.for_each(|k, imf| {
        if k >= keep_from {
            sum_into(&mut y, imf);
        }
    })?;
    Ok((y, keep_from))
}

/// EMD interval thresholding (hard, per zero-crossing interval).
fn interval_threshold(
    d: &StoredDecomposition,
    cal: &Calibration,
    c: f64,
) -> Result<(Vec<f64>, Vec<Class>), Error> {
    let sigma = sigma_of(d, cal)?;
    let n = d.residue.len();
    let ln_n = (n as f64).ln();
    let mut y = d.residue.clone();
    let mut classes = Vec::with_capacity(d.n_imfs());
    d.imfs.for_each(|k, imf| {
        let t = c * (2.0 * cal.energy_of(k) * sigma * sigma * ln_n).sqrt();
        let mut kept = 0usize;
        let mut intervals = 0usize;
        let mut start = 0usize;
        // Intervals run between sign changes; each is kept or zeroed whole.
        let mut flush = |a: usize, b: usize, y: &mut [f64]| {
            let peak = imf[a..b].iter().fold(0.0f64, |m, v| m.max(v.abs()));
            intervals += 1;
            if peak > t {
                kept += 1;
                sum_into(&mut y[a..b], &imf[a..b]);
            }
        };
        for i in 1..n {
            if (imf[i] > 0.0) != (imf[i - 1] > 0.0) {
                flush(start, i, &mut y);
                start = i;
            }
        }
        flush(start, n, &mut y);
        classes.push(match kept {
            0 => Class::Noise,
            k if k == intervals => Class::Signal,
            _ => Class::Mixed,
        });
    })?;
    Ok((y, classes))
}

/// The `iemd` candidates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    IntervalThreshold,
    ArRts,
    Emd,
    Raw,
    Paper,
    Mean,
}

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Kind::IntervalThreshold => "interval_threshold",
            Kind::ArRts => "ar_rts",
            Kind::Emd => "emd",
            Kind::Raw => "raw",
            Kind::Paper => "paper",
            Kind::Mean => "mean",
        }
    }
}

struct Applied {
    y: Vec<f64>,
    model: Option<NoiseFit>,
    classes: Vec<Class>,
}

fn apply(
    kind: Kind,
    x: &[f64],
    d: &StoredDecomposition,
    screening: &Screening,
    cal: &Calibration,
    cfg: &Config,
) -> Result<Applied, Error> {
    let dc = &cfg.denoise;
    Ok(match kind {
        Kind::IntervalThreshold => {
            let (y, classes) = interval_threshold(d, cal, dc.threshold_c)?;
            Applied {
                y,
                model: None,
                classes,
            }
        }
        Kind::ArRts => {
            // A whole-signal filter drops no IMF.
            let (y, model) = ar_scheme(x, dc);
            Applied {
                y,
                model,
                classes: vec![Class::Signal; d.n_imfs()],
            }
        }
        Kind::Emd => {
            let (y, keep_from) = emd_scheme(d, cal)?;
            let classes = (0..d.n_imfs())
                .map(|i| {
                    if i < keep_from {
                        Class::Noise
                    } else {
                        Class::Signal
                    }
                })
                .collect();
            Applied {
                y,
                model: None,
                classes,
            }
        }
        Kind::Raw => Applied {
            y: x.to_vec(),
            model: None,
            classes: vec![Class::Signal; d.n_imfs()],
        },
        Kind::Paper => {
            let (y, _) = paper_scheme(d, screening, dc)?;
            Applied {
                y,
                model: None,
                classes: (0..d.n_imfs()).map(|i| screening.class(i)).collect(),
            }
        }
        Kind::Mean => {
            let m = model::mean(x);
            Applied {
                y: vec![m; x.len()],
                model: None,
                classes: vec![Class::Noise; d.n_imfs()],
            }
        }
    })
}

/// Significance level of the still-record test.
const STILL_P: f64 = 1e-3;

/// p-value of the hypothesis that the record is sensor noise about a constant:
/// the IEEE 952 model fitted to its Allan deviation explains every tau (module
/// doc). Taus in samples (fs = 1): the fit's quality does not depend on the
/// unit of time. `None` when the record is too short for a fit with a degree of
/// freedom left. O(N).
fn still_p_value(x: &[f64]) -> Option<f64> {
    let rep = crate::allan::noise_coefficients(x, 1.0, &crate::allan::TauSet::Octave).ok()?;
    let c = rep.coefficients.c;
    let av = &rep.allan;
    let (mut chi2, mut used) = (0.0, 0usize);
    for ((&t, &a), &edf) in av.tau.iter().zip(&av.adev).zip(&av.edf) {
        let model: f64 = (0..5)
            .map(|n| c[n].unwrap_or(0.0) * t.powi(n as i32 - 2))
            .sum();
        if model > 0.0 && edf > 0.0 {
            chi2 += 0.5 * edf * ((a * a - model) / model).powi(2);
            used += 1;
        }
    }
    let terms = c.iter().filter(|v| v.is_some()).count();
    (used > terms).then(|| model::chi2_sf(chi2, (used - terms) as f64))
}

/// Even/odd two-fold cross-validated risk of each candidate; the two folds run
/// in parallel, each summed in a fixed order.
fn cross_validate(x: &[f64], kinds: &[Kind], cfg: &Config, lean: bool) -> Result<Vec<f64>, Error> {
    let even: Vec<f64> = x.iter().step_by(2).copied().collect();
    let odd: Vec<f64> = x.iter().skip(1).step_by(2).copied().collect();
    // Fold 1: fit on even, predict odd at +1/2; fold 2: fit on odd, predict even at -1/2.
    // One after the other for a long record: side by side, with their
    // screening and prediction buffers, they measured 2.2 GB at 1e7 samples
    // (benches/memory.sh), against 1.5 GB.
    let (r1, r2) = crate::parallel::join_if(
        !lean,
        || fold_errors(&even, &odd, 0.5, kinds, cfg, lean),
        || fold_errors(&odd, &even, -0.5, kinds, cfg, lean),
    );
    let (r1, r2) = (r1?, r2?);
    Ok(r1
        .iter()
        .zip(&r2)
        .map(|(a, b)| (a + b) / x.len() as f64)
        .collect())
}

/// Sum of squared prediction errors of each candidate fitted on `train` and
/// shifted by `shift` samples onto `test`.
fn fold_errors(
    train: &[f64],
    test: &[f64],
    shift: f64,
    kinds: &[Kind],
    cfg: &Config,
    lean: bool,
) -> Result<Vec<f64>, Error> {
    let dc = &cfg.denoise;
    let (d, screening) = decompose_and_screen(train, cfg, lean)?;
    let cal = calibration(
        train.len(),
        dc.calibration_len,
        dc.calibration_runs,
        &cfg.emd,
    );
    let mut planner = FftPlanner::new();
    kinds
        .iter()
        .map(|&kind| {
            let est = apply(kind, train, &d, &screening, &cal, cfg)?.y;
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

#[cfg(test)]
mod tests;
