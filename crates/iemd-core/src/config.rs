//! The one configuration of the library, shared by the Rust API, the CLI
//! (`--config FILE`, `iemd config --print-default`) and the Python keyword
//! arguments. Every field has a documented default; unknown fields are an
//! error, so a misspelt option never passes silently.

use serde::{Deserialize, Serialize};

use crate::error::Error;

/// Top-level configuration: one section per pipeline stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    /// Empirical mode decomposition.
    pub emd: EmdConfig,
    /// Screening of the IMFs (Bhattacharyya j, ACF k).
    pub screen: ScreenConfig,
    /// The denoiser: scheme, models, filter.
    pub denoise: DenoiseConfig,
    /// The streaming denoiser ([`crate::stream`]).
    pub stream: StreamConfig,
}

impl Config {
    /// Checks every section; returns the first out-of-range value.
    pub fn validate(&self) -> Result<(), Error> {
        self.emd.validate()?;
        self.screen.validate()?;
        self.denoise.validate()?;
        self.stream.validate()
    }
}

/// Denoising scheme (the paper's three, by name, and the robust default).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Scheme {
    /// Robust IEMD: per-record choice among EMD-based and whole-signal candidates.
    #[default]
    Iemd,
    /// Scheme 3 of the paper, followed literally (Bhattacharyya j, ACF k, AR + Kalman on the mixed IMFs).
    Paper,
    /// Scheme 2: traditional EMD denoising (drop the leading noise IMFs).
    Emd,
    /// Scheme 1: AR model + Kalman smoother on the whole signal.
    Ar,
}

impl std::str::FromStr for Scheme {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self, Error> {
        match s {
            "iemd" => Ok(Scheme::Iemd),
            "paper" => Ok(Scheme::Paper),
            "emd" => Ok(Scheme::Emd),
            "ar" => Ok(Scheme::Ar),
            _ => Err(bad(
                "denoise.scheme",
                s,
                "must be one of iemd, paper, emd, ar",
            )),
        }
    }
}

/// Denoiser settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DenoiseConfig {
    /// Scheme. Default `iemd`.
    pub scheme: Scheme,
    /// RTS smoother (offline, default true) or the causal Kalman filter (false).
    pub smoother: bool,
    /// Largest AR order tried (orders 1..=p_max by BIC). Default 10.
    pub ar_max_order: usize,
    /// Samples entering the maximum-likelihood fit of R (the start of the
    /// record; autocovariances use all of it). Default 60,000.
    pub ml_max_samples: usize,
    /// Interval threshold factor C in T_k = C sqrt(2 W_k sigma^2 ln N). Default 1.0.
    pub threshold_c: f64,
    /// Length of the white-noise records of the EMD noise calibration (the
    /// record's length when shorter). Default 32,768.
    pub calibration_len: usize,
    /// White-noise realisations of the calibration. Default 2.
    pub calibration_runs: usize,
    /// Longest run of non-finite samples (NaN, inf: dropped samples) filled by
    /// linear interpolation before denoising ([`crate::gaps`]); the filled
    /// gaps are listed in the report. A longer run is an error naming it.
    /// Default `None`: any non-finite sample is an error.
    pub fill_gaps: Option<usize>,
    /// Records of more samples than this are denoised in the low-memory way
    /// ([`crate::denoise::low_memory`]): the IMFs but IMF_1 in an anonymous
    /// temporary file, the denoiser's parts and the axes one after another.
    /// The output is the same. Default 2,097,152 (2^21: 5.8 h at 100 Hz, 1.9 h
    /// at 300 Hz).
    pub low_memory_above: usize,
    /// The sensor's noise model (N, B, K in the Allan report's units,
    /// [`crate::noise_model`]): one entry for every axis, or one per axis.
    /// With it the white level and the drift spectrum come from the model,
    /// not from the record. Default `None`: estimated from the record.
    pub noise: Option<Vec<crate::noise_model::NoiseModel>>,
}

impl Default for DenoiseConfig {
    fn default() -> Self {
        DenoiseConfig {
            scheme: Scheme::Iemd,
            smoother: true,
            ar_max_order: 10,
            ml_max_samples: 60_000,
            threshold_c: 1.0,
            calibration_len: 32_768,
            calibration_runs: 2,
            fill_gaps: None,
            low_memory_above: 1 << 21,
            noise: None,
        }
    }
}

impl DenoiseConfig {
    /// Checks the ranges of every field.
    pub fn validate(&self) -> Result<(), Error> {
        if !(1..=40).contains(&self.ar_max_order) {
            return Err(bad(
                "denoise.ar_max_order",
                self.ar_max_order,
                "must lie in 1..=40",
            ));
        }
        if self.ml_max_samples < 64 {
            return Err(bad(
                "denoise.ml_max_samples",
                self.ml_max_samples,
                "must be at least 64",
            ));
        }
        check_fraction("denoise.threshold_c", self.threshold_c)?;
        if self.calibration_len < 256 {
            return Err(bad(
                "denoise.calibration_len",
                self.calibration_len,
                "must be at least 256",
            ));
        }
        if !(1..=64).contains(&self.calibration_runs) {
            return Err(bad(
                "denoise.calibration_runs",
                self.calibration_runs,
                "must lie in 1..=64",
            ));
        }
        if let Some(models) = &self.noise {
            if models.is_empty() {
                return Err(bad(
                    "denoise.noise",
                    "[]",
                    "must hold at least one model (or be null)",
                ));
            }
            models.iter().try_for_each(|m| m.validate())?;
        }
        Ok(())
    }
}

/// Where a stream refits its model ([`crate::stream`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum RefitMode {
    /// In the push that completes the refit window: that push takes the
    /// fit's time (bounded by the window length), no thread is started.
    #[default]
    Inline,
    /// On a `std` thread started at that push; the push `handover` later
    /// waits for it only if it has not finished by then.
    Thread,
}

/// Streaming denoiser settings (times in seconds, rounded to samples at the
/// stream's rate). The white level is taken from `denoise.noise` when given,
/// and the AR orders tried are 1..=`denoise.ar_max_order`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StreamConfig {
    /// Fixed lag L: the output for sample t is returned by the push of
    /// sample t + L. 0 is a causal filter. Default 0.
    pub lag: f64,
    /// Recent samples kept: a fit before the first block of `fit_samples`
    /// uses them, and each model is run over them as it takes over. Default
    /// 90 s.
    pub window: f64,
    /// Time between refits. Default 30 s.
    pub refit_every: f64,
    /// Samples before the first model: until it takes over, the output is
    /// the input delayed by the lag. Models follow at 2, 4, 8, ... times
    /// this until the step is `refit_every`. Default 2 s.
    pub warmup: f64,
    /// Delay between the end of the fitted samples and the new model taking
    /// over (the time a threaded refit has). Default 0.5 s.
    pub handover: f64,
    /// Length of the linear cross-fade from the old model's output to the
    /// new one's. Default 0.5 s.
    pub blend: f64,
    /// Memory of the autocovariances the AR part is fitted to: an
    /// exponential weight of this time constant over all the samples so far
    /// (the window gives the likelihood that sets R and the order). Default
    /// 600 s.
    pub memory: f64,
    /// Length of the blocks whose average periodogram the fits use (at most
    /// the window). Default 8192.
    pub fit_samples: usize,
    /// Inline or on a thread. Default inline.
    pub refit: RefitMode,
    /// Run faster and slower variants of each model beside it, weighted by
    /// the evidence of their innovations, so that motion the model has not
    /// seen (a turn after a still start, a step) is followed and the
    /// stretches smoother than the fit's window (the holds between steps)
    /// are smoothed more, and guard the output against coming out far worse
    /// than the input ([`crate::stream`]). false: the fitted model's
    /// fixed-lag smoother alone. Default true.
    pub ladder: bool,
}

impl Default for StreamConfig {
    fn default() -> Self {
        StreamConfig {
            lag: 0.0,
            window: 90.0,
            refit_every: 30.0,
            warmup: 2.0,
            handover: 0.5,
            blend: 0.5,
            memory: 600.0,
            fit_samples: 8192,
            refit: RefitMode::Inline,
            ladder: true,
        }
    }
}

impl StreamConfig {
    /// Checks the ranges of every field that does not depend on the rate
    /// (the rest is checked by [`crate::stream::Stream::new`]).
    pub fn validate(&self) -> Result<(), Error> {
        let non_negative = |field, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(bad(
                    field,
                    v,
                    "must be a finite number of seconds, 0 or more",
                ))
            }
        };
        non_negative("stream.lag", self.lag)?;
        non_negative("stream.handover", self.handover)?;
        non_negative("stream.blend", self.blend)?;
        check_fraction("stream.window", self.window)?;
        check_fraction("stream.refit_every", self.refit_every)?;
        check_fraction("stream.warmup", self.warmup)?;
        check_fraction("stream.memory", self.memory)?;
        if self.warmup > self.window {
            return Err(bad(
                "stream.warmup",
                self.warmup,
                "must not exceed stream.window",
            ));
        }
        if self.handover + self.blend >= self.refit_every.min(self.warmup) {
            return Err(bad(
                "stream.handover",
                self.handover,
                "plus stream.blend must be shorter than stream.warmup and stream.refit_every",
            ));
        }
        if self.fit_samples < 64 {
            return Err(bad(
                "stream.fit_samples",
                self.fit_samples,
                "must be at least 64",
            ));
        }
        Ok(())
    }
}

/// Kernel bandwidth rule of the densities.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Bandwidth {
    /// 0.9 min(sd, IQR/1.349) N^-1/5.
    #[default]
    Silverman,
    /// 1.06 sd N^-1/5.
    Scott,
}

/// Screening settings (the paper's Bhattacharyya and ACF tests).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScreenConfig {
    /// Bandwidth rule of the kernel densities. Default Silverman.
    pub bandwidth: Bandwidth,
    /// Points of the common density grid. Default 512.
    pub kde_grid: usize,
    /// ACF variance below which an IMF is noise-like. Default 0.01 (the paper).
    pub acf_threshold: f64,
    /// Largest lag of the ACF variance; `None`: all lags 1..N-1. Default `None`.
    pub acf_max_lag: Option<usize>,
}

impl Default for ScreenConfig {
    fn default() -> Self {
        ScreenConfig {
            bandwidth: Bandwidth::Silverman,
            kde_grid: 512,
            acf_threshold: 0.01,
            acf_max_lag: None,
        }
    }
}

impl ScreenConfig {
    /// Checks the ranges of every field.
    pub fn validate(&self) -> Result<(), Error> {
        if !(16..=1 << 20).contains(&self.kde_grid) {
            return Err(bad(
                "screen.kde_grid",
                self.kde_grid,
                "must lie in 16..=1048576",
            ));
        }
        check_fraction("screen.acf_threshold", self.acf_threshold)?;
        if self.acf_max_lag == Some(0) {
            return Err(bad(
                "screen.acf_max_lag",
                0,
                "must be at least 1 (or null for all lags)",
            ));
        }
        Ok(())
    }
}

/// When the sifting of one IMF stops.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "rule", rename_all = "snake_case", deny_unknown_fields)]
pub enum StopRule {
    /// Rilling, Flandrin and Goncalves (2003): with the envelope mean m and
    /// amplitude a = (U - L)/2, sigma = |m|/a; stop when sigma < `theta1` on
    /// all but a fraction `alpha` of the samples and sigma < `theta2` on all
    /// of them, and |#extrema - #zero crossings| <= 1.
    Rilling {
        theta1: f64,
        theta2: f64,
        alpha: f64,
    },
    /// Huang et al. (1998) Cauchy-type criterion: stop when
    /// SD = sum (h_prev - h)^2 / sum h_prev^2 falls below `sd`.
    Cauchy { sd: f64 },
    /// Huang et al. (2003) S-number: stop when |#extrema - #zero crossings|
    /// <= 1 and both counts have stayed unchanged for `s` consecutive siftings.
    SNumber { s: usize },
    /// Exactly `siftings` siftings per IMF.
    Fixed { siftings: usize },
}

impl Default for StopRule {
    /// Cauchy's SD criterion at 0.2 (Huang et al. 1998 advise 0.2-0.3; MATLAB's
    /// `emd` defaults to a relative tolerance of 0.2). It converges in 1-5
    /// siftings per IMF on noisy records, where Rilling's rule ran 9 of 17
    /// IMFs of one hour to the cap (613 passes); see [`crate::emd`].
    fn default() -> Self {
        StopRule::Cauchy { sd: 0.2 }
    }
}

/// Empirical mode decomposition settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EmdConfig {
    /// Sifting stop rule. Default: Cauchy's SD criterion at 0.2.
    pub stop: StopRule,
    /// Cap on the siftings of one IMF; on the cap the proto-IMF is accepted and
    /// the stop reason recorded. Default 50.
    pub max_siftings: usize,
    /// Most IMFs to extract (the rest stays in the residue); `None`: no limit.
    pub max_imfs: Option<usize>,
    /// Extrema mirrored at each end for the envelopes. Default 2 (Rilling 2003,
    /// PyEMD `nbsym=2`).
    pub mirror_extrema: usize,
}

impl Default for EmdConfig {
    fn default() -> Self {
        EmdConfig {
            stop: StopRule::default(),
            max_siftings: 50,
            max_imfs: None,
            mirror_extrema: 2,
        }
    }
}

fn bad(field: &'static str, value: impl ToString, reason: &'static str) -> Error {
    Error::Config {
        field,
        value: value.to_string(),
        reason,
    }
}

fn check_fraction(field: &'static str, v: f64) -> Result<(), Error> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(bad(field, v, "must be a finite number greater than 0"))
    }
}

impl EmdConfig {
    /// Checks the ranges of every field.
    pub fn validate(&self) -> Result<(), Error> {
        match self.stop {
            StopRule::Rilling {
                theta1,
                theta2,
                alpha,
            } => {
                check_fraction("emd.stop.theta1", theta1)?;
                check_fraction("emd.stop.theta2", theta2)?;
                if !(alpha.is_finite() && (0.0..1.0).contains(&alpha)) {
                    return Err(bad("emd.stop.alpha", alpha, "must lie in [0, 1)"));
                }
            }
            StopRule::Cauchy { sd } => check_fraction("emd.stop.sd", sd)?,
            StopRule::SNumber { s } => {
                if s == 0 {
                    return Err(bad("emd.stop.s", s, "must be at least 1"));
                }
            }
            StopRule::Fixed { siftings } => {
                if siftings == 0 {
                    return Err(bad("emd.stop.siftings", siftings, "must be at least 1"));
                }
            }
        }
        if self.max_siftings == 0 {
            return Err(bad(
                "emd.max_siftings",
                self.max_siftings,
                "must be at least 1",
            ));
        }
        if self.max_imfs == Some(0) {
            return Err(bad(
                "emd.max_imfs",
                0,
                "must be at least 1 (or null for no limit)",
            ));
        }
        if self.mirror_extrema == 0 || self.mirror_extrema > 16 {
            return Err(bad(
                "emd.mirror_extrema",
                self.mirror_extrema,
                "must lie in 1..=16",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_round_trips_through_json() {
        let c = Config::default();
        let s = serde_json::to_string(&c).unwrap();
        let back: Config = serde_json::from_str(&s).unwrap();
        assert_eq!(c, back);
        assert!(s.contains("\"rule\":\"cauchy\""));
    }

    #[test]
    fn partial_json_fills_defaults_and_unknown_fields_fail() {
        let c: Config = serde_json::from_str(r#"{"emd":{"max_siftings":7}}"#).unwrap();
        assert_eq!(c.emd.max_siftings, 7);
        assert_eq!(c.emd.mirror_extrema, 2);
        assert!(serde_json::from_str::<Config>(r#"{"emd":{"max_sifting":7}}"#).is_err());
    }

    #[test]
    fn validate_rejects_out_of_range() {
        let mut c = Config::default();
        c.emd.max_siftings = 0;
        assert!(matches!(
            c.validate(),
            Err(Error::Config {
                field: "emd.max_siftings",
                ..
            })
        ));
        let mut c = Config::default();
        c.emd.stop = StopRule::Rilling {
            theta1: f64::NAN,
            theta2: 0.5,
            alpha: 0.05,
        };
        assert!(c.validate().is_err());
    }
}
