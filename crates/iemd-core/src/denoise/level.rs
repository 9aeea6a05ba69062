//! The noise a candidate removes: a white level sigma (per-sample standard
//! deviation) and, with a sensor noise model, its drift spectrum.
//!
//! White level, three sources ([`Source`]):
//! * `imf1_median`: sigma = (median |IMF_1| / 0.6745) / beta, beta the same
//!   ratio on unit white noise ([`crate::noise`]). Within 5% on swings,
//!   drives, steps, tones and still records; robust to the signal that mode
//!   mixing puts into IMF_1. It fails on motion that fills the finest scale
//!   (a walk): 10-40x too high there.
//! * `still_windows`: the stillest stretches of the record. IMF_1 is cut into
//!   windows of [`crate::noise::WINDOW`] samples; sigma = q_0.1(window RMS) / gamma, gamma
//!   the same 10% quantile on unit white noise (calibrated, so white noise
//!   gives sigma back). Where the record has still stretches (the first
//!   seconds of a walk, stops in a drive) they hold the lowest windows. On
//!   stationary noise it agrees with `imf1_median`.
//! * `noise_model`: sigma = N_s sqrt(fs) from the user's model
//!   ([`crate::noise_model`]) with its drift spectrum (drift is noise), and
//!   `noise_model_white`: the same sigma without it (drift is kept, as a
//!   blind estimate keeps it); then no level is read from the record.
//!
//! Band-limited noise (a gyro's on-chip low-pass): IMF_1's band (fs/4 to
//! fs/2) then holds less noise than the band below the filter, so both
//! record levels read low (0.146 for a sensor of 0.3 behind a 2nd-order
//! low-pass at fs/5), and every candidate leaves noise in. Without a model,
//! where the stillest windows' whiteness ([`crate::noise::still_whiteness`])
//! is below [`crate::noise::BAND_LIMITED_WHITENESS`], both are raised to at
//! least the density of the band below the filter
//! ([`crate::noise::still_band_level`], `still_band`; the halves of the
//! cross-validation likewise, each from its own samples): the gates then
//! take the filter's band as the noise it is, and above it, where the
//! density is overstated, a gate passes nothing a motion below the filter
//! needs. Measured on `benches/quality.py`'s low-passed records (3 seeds,
//! blind, against the best peer, a 5 Hz Butterworth low-pass): `3dm-10a`
//! static, swing and drive 1.338, 1.394, 1.344 -> 0.481, 0.805, 0.727,
//! `consumer` 1.073, 1.096, 1.074 -> 0.937, 0.952, 0.949 (the band level
//! 0.273-0.274 for a sensor of 0.3); no other record changed (every other
//! record's whiteness is 0.96 or more). A noise model does better on the
//! `3dm-10a` ones (0.337, 0.744, 0.531): it knows the drift too. On a 10 deg/s swing
//! in white noise of 0.3 through scipy's 2nd-order Butterworth at 40, 30
//! and 20 Hz (2 seeds): 0.047-0.069 deg/s, against 0.047-0.050 given the
//! true white level and 0.088-0.090 for a 5 Hz low-pass; at 10 Hz, where
//! the band's upper bins are past the corner, 0.094-0.102 (raw 0.137).
//! A persistent vibration in the band is motion, not noise: the band level
//! is the least over its bins (a 5 deg/s tone at 6 Hz: 0.27-0.30 against
//! 11.7 for their mean, the denoised record 0.135 against raw 0.30).
//!
//! The finest scale's bound ([`cap_to_finest`]): white noise of variance
//! sigma^2 puts 6 sigma^2 into every squared second difference and motion
//! only adds to it, so where the record's finest scale is white its robust
//! level ([`crate::noise::finest_scale`], medians over 8-sample windows)
//! bounds the white level. Both record levels are capped at [`FINE_CAP`] =
//! 1.5 times it where its whiteness is at least
//! [`crate::noise::BAND_LIMITED_WHITENESS`] (with a model too, for the
//! model's check), and below that mark the noise is not taken as
//! band-limited. What it mends: jumps and flat stretches, which IMF_1's
//! envelopes overshoot at (a step's jump; a stretch without extrema, where a
//! gyro saturated or held its output), so that both IMF_1 levels read far
//! above the noise: a 1 Hz square wave of 20 deg/s in noise of 0.3 read
//! 6.0 and came out 8x worse than raw, a 300 deg/s swing clipped at 250
//! read 110-320 and came out 28x worse; capped, 0.70x and 0.57x raw. The
//! cap is loose by design (the medians of white noise are within 2% at
//! 1,000 windows): on every record of `benches/quality.py` it changes
//! nothing. Where it does not apply: motion that fills the finest scale
//! (the bound is then loose), noise a low-pass filtered (its second
//! differences hold less than its band; the whiteness tells).
//!
//! The middle band's bound ([`bound_by_band`]): the same holds at every
//! frequency, white noise's density is flat and motion only adds, so the
//! least density over the middle band of the stillest windows
//! ([`crate::noise::still_band_level`], fs/32 to fs/8: `mid_band`) bounds
//! the white level too, where the motion in the finest scale is
//! persistent and no window is still there: a vibration at fs/4 or a tone
//! near fs/2 fills IMF_1 and its second differences alike. Both record
//! levels are capped at [`FINE_CAP`] times it, for records long enough for
//! 16 stillest windows (about 10,000 samples), the band-limited ones too
//! (whose levels are raised to it first). Measured on white noise of 0.0235
//! deg/s (a tactical-grade gyro at 200 Hz) under a swing and 2 deg/s at 50
//! Hz, or 3 deg/s at 90 Hz: the record levels read 1.9-2.4 and 2.8-3.5, and
//! the denoised records came out 6.9x and 3.7x worse than raw; capped,
//! 0.12x and 0.07x raw. On every record of `benches/quality.py` it changes
//! nothing.
//!
//! The finest scale's power ([`power_level`], `risk_level`; blind): the
//! levels above are robust, medians or the stillest windows, so that motion
//! does not raise them, and so they also leave out what the noise puts in a
//! few samples: spikes, heavy tails, a stretch where the noise is louder.
//! Where the mean of the finest scale's squared third differences,
//! `finest_power`, exceeds both the stillest windows' level and its own
//! median over windows (`finest_scale`) by more than [`POWER_EXCESS`] =
//! 1.25 in power, and the excess is white (its third-to-second difference
//! ratio e within [`EXCESS_WHITENESS`] of 1: spikes and white noise read
//! 1, jumps 0.9, smooth motion less, a tone at fs/2 1.2; the median
//! condition leaves out what fills every window, such a tone or a
//! vibration, and a record too short to tell e from 0.9 or 1 is left out:
//! the imucal turns of 717 samples read e = 0.96), the choice weighs its
//! risks at that power ([`super::choice`]). The candidates' own levels are
//! not changed. What would break it: motion that puts white, impulsive
//! energy in the finest scale (knocks, a gyro struck); it is then smoothed
//! as noise is. On the walks of `../shared/data` the finest scale's power
//! is 5-10x the levels, but its whiteness is 0.47-0.76: not met.
//!
//! With a model both model sources become candidates; without one both
//! record levels do, and the
//! cross-validation decides: an over-estimated level over-smooths, which the
//! prediction error of the held-out samples sees.
//!
//! Noise density of a series at fs_x Hz, in per-sample variance units (white
//! noise has the flat density sigma^2 at every frequency):
//! N(f) = sigma^2 + fs_x (S_drift(f) + S_lines(f)), S_drift the model's
//! two-sided drift PSD and S_lines that of its spectral lines at the bins of
//! the spectrum that asks ([`crate::noise_model`]; both zero without a
//! model). Cost: O(N) (a selection per quantile).

use serde::{Deserialize, Serialize};

use crate::noise::{Calibration, quantile, sigma_from_imf1, window_levels};
use crate::noise_model::NoiseModel;

/// Where a white level came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Hash)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    Imf1Median,
    StillWindows,
    /// The model's white level and drift spectrum.
    NoiseModel,
    /// The model's white level alone: the drift is left in as signal.
    NoiseModelWhite,
}

impl Source {
    pub fn name(self) -> &'static str {
        match self {
            Source::Imf1Median => "imf1_median",
            Source::StillWindows => "still_windows",
            Source::NoiseModel => "noise_model",
            Source::NoiseModelWhite => "noise_model_white",
        }
    }
}

/// The white levels of one series.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NoiseEstimates {
    pub imf1_median: f64,
    pub still_windows: f64,
    /// From the noise model, when there is one.
    pub noise_model: Option<f64>,
    /// Blind, band-limited noise ([`crate::noise::still_whiteness`] below
    /// [`crate::noise::BAND_LIMITED_WHITENESS`]): the level of the band
    /// below the filter ([`crate::noise::still_band_level`]), to which the
    /// two record levels above have been raised.
    #[serde(default)]
    pub still_band: Option<f64>,
    /// The level of the record's finest scale
    /// ([`crate::noise::FineScale::level`]), when it can be read.
    #[serde(default)]
    pub finest_scale: Option<f64>,
    /// Its whiteness ([`crate::noise::FineScale::whiteness`]): at
    /// [`crate::noise::BAND_LIMITED_WHITENESS`] or more the two record
    /// levels above are at most [`FINE_CAP`] times `finest_scale`, and the
    /// noise is not taken as band-limited.
    #[serde(default)]
    pub finest_whiteness: Option<f64>,
    /// The least noise density over the middle band of the stillest
    /// windows ([`crate::noise::still_band_level`]), as a level, for records
    /// long enough for their stillest windows: the two record levels above
    /// are at most [`FINE_CAP`] times it unless the noise is band-limited
    /// (then they are raised to it, `still_band`).
    #[serde(default)]
    pub mid_band: Option<f64>,
    /// The finest scale's power as a level, outliers and all
    /// ([`crate::noise::FineScale::power`]), when it can be read.
    #[serde(default)]
    pub finest_power: Option<f64>,
    /// Its whiteness ([`crate::noise::FineScale::power_whiteness`]).
    #[serde(default)]
    pub finest_power_whiteness: Option<f64>,
    /// Blind, where the finest scale's power exceeds `still_windows`
    /// by a white excess (spikes, heavy tails, a noise level that changes;
    /// [`power_level`]): `finest_power`, the level at which the choice
    /// weighs the candidates' risks.
    #[serde(default)]
    pub risk_level: Option<f64>,
}

impl NoiseEstimates {
    /// The two record levels and the model's, before the finest scale, the
    /// band and the power have been read (every other field None).
    pub fn new(imf1_median: f64, still_windows: f64, noise_model: Option<f64>) -> Self {
        NoiseEstimates {
            imf1_median,
            still_windows,
            noise_model,
            still_band: None,
            finest_scale: None,
            finest_whiteness: None,
            mid_band: None,
            finest_power: None,
            finest_power_whiteness: None,
            risk_level: None,
        }
    }

    pub fn of(&self, s: Source) -> f64 {
        match s {
            Source::Imf1Median => self.imf1_median,
            Source::StillWindows => self.still_windows,
            Source::NoiseModel | Source::NoiseModelWhite => {
                self.noise_model.unwrap_or(self.imf1_median)
            }
        }
    }
}

/// The level used, and its source (the report's `noise_level`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NoiseLevel {
    pub sigma: f64,
    pub source: Source,
}

/// The record's white levels from its IMF_1, and the model's at `fs`.
pub fn estimates(
    imf1: &[f64],
    cal: &Calibration,
    model: Option<&NoiseModel>,
    fs: f64,
) -> NoiseEstimates {
    let imf1_median = sigma_from_imf1(imf1, cal);
    let mut w = window_levels(imf1);
    // Fewer than 10 windows: no quantile worth the name.
    let still_windows = if w.len() >= 10 && cal.still_ratio > 0.0 {
        quantile(&mut w) / cal.still_ratio
    } else {
        imf1_median
    };
    NoiseEstimates::new(imf1_median, still_windows, model.map(|m| m.white_sigma(fs)))
}

/// How far above the finest scale's level a record level may lie where that
/// scale is white (module doc).
pub const FINE_CAP: f64 = 1.5;

/// The record levels of `x` capped at [`FINE_CAP`] times the level of its
/// finest scale ([`crate::noise::finest_scale`]) where that scale is white
/// (module doc); both figures are kept in `levels`.
pub fn cap_to_finest(levels: &mut NoiseEstimates, x: &[f64]) {
    let Some(f) = crate::noise::finest_scale(x) else {
        return;
    };
    levels.finest_scale = Some(f.level);
    levels.finest_whiteness = Some(f.whiteness);
    levels.finest_power = Some(f.power);
    levels.finest_power_whiteness = Some(f.power_whiteness);
    if f.whiteness >= crate::noise::BAND_LIMITED_WHITENESS {
        let cap = FINE_CAP * f.level;
        levels.imf1_median = levels.imf1_median.min(cap);
        levels.still_windows = levels.still_windows.min(cap);
    }
}

/// The record levels bounded by the least density of the middle band of
/// `x`, read in its stillest windows ([`crate::noise::still_band_level`];
/// module doc): at most [`FINE_CAP`] times it, and with `band_limited`
/// (blind, band-limited noise) also at least it.
pub fn bound_by_band(
    levels: &mut NoiseEstimates,
    x: &[f64],
    windows: &[usize],
    band_limited: bool,
) {
    let Some(b) = crate::noise::still_band_level(x, windows) else {
        return;
    };
    levels.mid_band = Some(b);
    let cap = FINE_CAP * b;
    for level in [&mut levels.imf1_median, &mut levels.still_windows] {
        if band_limited {
            *level = level.max(b);
        }
        *level = level.min(cap);
    }
    if band_limited {
        levels.still_band = Some(b);
    }
}

/// The finest scale's power may exceed `still_windows`' square by this
/// factor before the excess is read ([`power_level`]).
pub const POWER_EXCESS: f64 = 1.25;
/// The least whiteness of the excess ([`power_level`]): midway between
/// jumps' 0.9 and white noise's and spikes' 1 (and as far above 1: a tone
/// at fs/2 reads 1.2).
pub const EXCESS_WHITENESS: f64 = 0.95;
/// The standard deviation of the finest scale's `power_whiteness` on white
/// noise times sqrt(N): 0.32 from seeded Gaussian noise of 1,000 to 60,000
/// samples (0.0102 at 1,000, 0.0013 at 60,000).
pub const POWER_WHITENESS_SD: f64 = 0.32;

/// Blind, the level at which the choice weighs risks (`risk_level`,
/// module doc): `finest_power` where its square P_3 exceeds both s^2 =
/// `still_windows`^2 and f^2 = `finest_scale`^2 (the same windows' median:
/// what fills every window, a tone near fs/2, raises it as much) by more
/// than [`POWER_EXCESS`], and the excess over s^2 is white, |e - 1| <= 1 -
/// [`EXCESS_WHITENESS`] with e = (P_3 - s^2) / (P_2 - s^2) (P_2 = P_3 /
/// `finest_power_whiteness`), e's standard error, about
/// [`POWER_WHITENESS_SD`] / sqrt(n) P_3 / (P_3 - s^2), at most a third of
/// that margin. `n` is the record's length.
pub fn power_level(levels: &mut NoiseEstimates, n: usize) {
    levels.risk_level = None;
    let (Some(p), Some(w), Some(f)) = (
        levels.finest_power,
        levels.finest_power_whiteness,
        levels.finest_scale,
    ) else {
        return;
    };
    if levels.noise_model.is_some() || !(w > 0.0) {
        return;
    }
    let (p3, s2) = (p * p, levels.still_windows * levels.still_windows);
    if !(p3 > POWER_EXCESS * s2.max(f * f)) {
        return;
    }
    let p2 = p3 / w;
    let e = (p3 - s2) / (p2 - s2);
    let se = POWER_WHITENESS_SD / (n as f64).sqrt() * p3 / (p3 - s2);
    let margin = 1.0 - EXCESS_WHITENESS;
    if (e - 1.0).abs() <= margin && 3.0 * se <= margin {
        levels.risk_level = Some(p);
    }
}

/// The noise one candidate removes from a series sampled at `fs` Hz.
#[derive(Debug, Clone, Copy)]
pub struct Noise<'a> {
    pub sigma: f64,
    pub model: Option<&'a NoiseModel>,
    pub fs: f64,
}

impl Noise<'_> {
    /// N(f) at the bin centred on `f` of a spectrum whose bins lie `width`
    /// Hz apart, per-sample variance units (module doc).
    pub fn density(&self, f: f64, width: f64) -> f64 {
        let white = self.sigma * self.sigma;
        match self.model {
            Some(m) if f > 0.0 => white + self.fs * (m.drift_psd(f) + m.line_psd(f, width)),
            Some(_) => f64::INFINITY,
            None => white,
        }
    }
}
