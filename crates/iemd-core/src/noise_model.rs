//! A sensor's noise model, as the user knows it: the IEEE Std 952 angle random
//! walk N, bias instability B and rate random walk K of a static calibration
//! record (the `iemd allan --json` report, or a datasheet).
//!
//! Units are the Allan report's: N in deg/h^0.5, B in deg/h, K in deg/h^1.5,
//! for rates in deg/s. Converted to seconds: N_s = N / 60 deg/s^0.5,
//! B_s = B / 3600 deg/s, K_s = K / 3600^1.5 deg/s^1.5.
//!
//! Power spectral density of the rate error (two-sided, the convention in
//! which sigma^2(tau) = N^2 / tau; IEEE 952 Annex C):
//!
//! S(f) = N_s^2 + B_s^2 / (2 pi f) + K_s^2 / (2 pi f)^2,
//!
//! so white noise of per-sample standard deviation sigma at fs Hz has
//! N_s^2 = sigma^2 / fs: the white level of a record is sigma = N_s sqrt(fs).
//! The drift part, in the per-sample variance units of a series at fs_x Hz
//! (where white noise has the flat density sigma^2), is fs_x (S(f) - N_s^2).
//!
//! Drift variance over a record of T seconds: the variance about the
//! record's mean of the drift terms, approximated by their power between 1/T
//! and fs/2 (one-sided: twice the two-sided integral):
//!
//! D = B_s^2 / pi ln(fs T / 2) + K_s^2 / (2 pi^2) (T - 2 / fs).
//!
//! Trackable drift variance over a record: the part of D that an estimate
//! which follows the record's slow wander (any denoiser that keeps what is
//! predictable from neighbouring samples) can follow at all, the drift power
//! a Wiener filter against the white floor would pass:
//!
//! D_t = 2 int_{1/T}^{fs/2} S_d(f)^2 / (S_d(f) + N_s^2) df,
//!
//! S_d the drift PSD; evaluated by the trapezoidal rule on 512 log-spaced
//! frequencies. Drift far below the white floor (the high-frequency tail of
//! the flicker) counts for almost nothing: no estimate follows it.
//!
//! Spectral lines: a static record may hold narrow-band components that are
//! not motion (a MEMS drive or a supply's spur, a fan's vibration), which no
//! Allan coefficient describes. [`spectral_lines`] finds them in a static
//! record; each [`SpectralLine`] is a band [f_lo, f_hi) Hz and the variance
//! V it holds above the noise floor, (deg/s)^2. Where in the band the power
//! lies is not known: a stable spur is a pure tone, a wandering one fills
//! the band. So for a spectrum of bins w Hz apart, a line counts wholly in
//! every bin within w of its band: two-sided density V / (2 w) there
//! ([`NoiseModel::line_psd`]; a gate with bins far finer than the band
//! closes over it, one with coarser bins sees V spread over a bin). It is
//! noise like the drift: it joins N(f), and the choice lets a gate that
//! rejects the lines replace its white-level form within twice their
//! variance ([`NoiseModel::line_variance`]; a tracking estimate follows a
//! line above the floor whole, so its whole variance counts;
//! `denoise::choice`).
//!
//! Detection ([`spectral_lines`]): a Welch estimate of the one-sided PSD
//! (Hann segments of L samples, L the largest power of two up to n / 8 and at
//! most 2^14, at most [`LINE_SEGMENTS`] segments spread evenly over the
//! record, hop at least L / 2; degrees of freedom nu = 1.8 per segment, below
//! Welch's 1.89 for Hann at 50% overlap, so the test errs towards no line);
//! the floor at each bin is the median over the [`LINE_HALF_WIDTH`] bins on
//! either side, which follows the smooth slopes of flicker and random walk
//! and ignores a narrow peak. A bin is part of a line when its power exceeds
//! floor / med * q, med the median and q the upper [`LINE_ALPHA`] / M
//! quantile of chi^2_nu / nu, M the bins tested (Bonferroni: white or
//! coloured noise alone shows a line with probability about LINE_ALPHA).
//! Tested bins run from 2 LINE_HALF_WIDTH to L/2 - LINE_HALF_WIDTH: lower
//! frequencies are the drift's. Passing bins at most 2 apart form one line,
//! widened over the neighbouring bins still above twice the floor (the
//! window's skirt); its variance is the sum of power above the floor over
//! the band, times the bin width. Cost: O(n) to copy and window, at most
//! LINE_SEGMENTS FFTs of L samples, O(L W) for the medians.
//!
//! Accepted files ([`parse`]), all JSON:
//! * the report of `iemd allan --json` (schema `iemd.allan/1`): one model per
//!   axis, from each axis's `coefficients`; its `units` must be the report's;
//! * an object `{"n_deg_per_sqrt_h": N, "b_deg_per_h": B, "k_deg_per_h_1p5": K}`
//!   (B and K optional or null: not identified, taken as 0; a `units` object,
//!   when present, must name the same units), which is also what the Python
//!   `iemd.noise_coefficients` returns (its other keys are allowed); with
//!   lists as values (one entry per axis), or a list of such objects.
//!
//! Either form may hold `lines`, a list of `{"f_lo_hz", "f_hi_hz",
//! "variance"}` per axis (the Allan report's `axes[].lines`; in the plain
//! form with per-axis lists, a list of such lists).
//!
//! Values must be finite and not negative, and N greater than 0; a line
//! needs 0 <= f_lo_hz < f_hi_hz and a variance of 0 or more; anything else is
//! an error naming the field.

use serde_json::Value;

use crate::error::Error;

const S_PER_H: f64 = 3600.0;

/// A narrow band of a static record's spectrum that holds more than its
/// noise floor (module doc).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpectralLine {
    /// Lower edge of the band, Hz.
    pub f_lo_hz: f64,
    /// Upper edge of the band, Hz.
    pub f_hi_hz: f64,
    /// Variance the band holds above the floor, (input unit)^2: (deg/s)^2
    /// for gyro rates.
    pub variance: f64,
}

/// N, B, K of one axis, in the units of the Allan report, and the spectral
/// lines of its static record.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseModel {
    /// Angle random walk N, deg/h^0.5 (> 0).
    pub n_deg_per_sqrt_h: f64,
    /// Bias instability B, deg/h (0: none).
    #[serde(default)]
    pub b_deg_per_h: f64,
    /// Rate random walk K, deg/h^1.5 (0: none).
    #[serde(default)]
    pub k_deg_per_h_1p5: f64,
    /// Spectral lines (none: an empty list).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub lines: Vec<SpectralLine>,
}

impl NoiseModel {
    /// Checks every field: finite, not negative, N > 0.
    pub fn validate(&self) -> Result<(), Error> {
        let check = |field: &'static str, v: f64, positive: bool| {
            if v.is_finite() && (v > 0.0 || (!positive && v == 0.0)) {
                Ok(())
            } else {
                Err(bad(
                    field,
                    v.to_string(),
                    if positive {
                        "must be a finite number greater than 0"
                    } else {
                        "must be a finite number, 0 or more"
                    },
                ))
            }
        };
        check("n_deg_per_sqrt_h", self.n_deg_per_sqrt_h, true)?;
        check("b_deg_per_h", self.b_deg_per_h, false)?;
        check("k_deg_per_h_1p5", self.k_deg_per_h_1p5, false)?;
        for (i, l) in self.lines.iter().enumerate() {
            let field = |f: &str| format!("lines[{i}].{f}");
            let fine = |v: f64| v.is_finite() && v >= 0.0;
            if !fine(l.f_lo_hz) {
                return Err(bad_at(
                    field("f_lo_hz"),
                    l.f_lo_hz.to_string(),
                    "must be a finite number, 0 or more",
                ));
            }
            if !(fine(l.f_hi_hz) && l.f_hi_hz > l.f_lo_hz) {
                return Err(bad_at(
                    field("f_hi_hz"),
                    l.f_hi_hz.to_string(),
                    "must be a finite number above f_lo_hz",
                ));
            }
            if !fine(l.variance) {
                return Err(bad_at(
                    field("variance"),
                    l.variance.to_string(),
                    "must be a finite number, 0 or more",
                ));
            }
        }
        Ok(())
    }

    /// Two-sided PSD of the spectral lines at the bin centred on `f` Hz of a
    /// spectrum whose bins lie `width` Hz apart, (deg/s)^2 / Hz: the
    /// variance V of each line whose band lies within `width` of `f`, as if
    /// it all fell in this bin, V / (2 width) (module doc).
    pub fn line_psd(&self, f: f64, width: f64) -> f64 {
        let f = f.abs();
        self.lines
            .iter()
            .filter(|l| f + width > l.f_lo_hz && f - width < l.f_hi_hz)
            .map(|l| l.variance / (2.0 * width))
            .sum()
    }

    /// Variance of the lines that lie below `fs / 2` (the part of each band
    /// below it), (deg/s)^2.
    pub fn line_variance(&self, fs: f64) -> f64 {
        let nyq = fs / 2.0;
        self.lines
            .iter()
            .filter(|l| l.f_lo_hz < nyq)
            .map(|l| l.variance * ((nyq.min(l.f_hi_hz) - l.f_lo_hz) / (l.f_hi_hz - l.f_lo_hz)))
            .sum()
    }

    /// White level: the per-sample standard deviation of the white noise at
    /// `fs` Hz, N_s sqrt(fs), in deg/s.
    pub fn white_sigma(&self, fs: f64) -> f64 {
        self.n_deg_per_sqrt_h / 60.0 * fs.sqrt()
    }

    /// Two-sided drift PSD B_s^2 / (2 pi f) + K_s^2 / (2 pi f)^2 at `f` Hz,
    /// (deg/s)^2 / Hz; infinite at f = 0.
    pub fn drift_psd(&self, f: f64) -> f64 {
        let b = self.b_deg_per_h / S_PER_H;
        let k = self.k_deg_per_h_1p5 / S_PER_H.powf(1.5);
        let w = 2.0 * std::f64::consts::PI * f;
        b * b / w + k * k / (w * w)
    }

    /// Expected variance of the drift about the mean of a record of
    /// `duration` seconds at `fs` Hz, (deg/s)^2 (module doc).
    pub fn drift_variance(&self, duration: f64, fs: f64) -> f64 {
        let b = self.b_deg_per_h / S_PER_H;
        let k = self.k_deg_per_h_1p5 / S_PER_H.powf(1.5);
        let pi = std::f64::consts::PI;
        let span = (fs * duration / 2.0).max(1.0);
        b * b / pi * span.ln() + k * k / (2.0 * pi * pi) * (duration - 2.0 / fs).max(0.0)
    }

    /// Trackable drift variance D_t over `duration` seconds at `fs` Hz,
    /// (deg/s)^2 (module doc). O(1): 512 evaluations.
    pub fn trackable_drift_variance(&self, duration: f64, fs: f64) -> f64 {
        let (lo, hi) = (1.0 / duration.max(1e-9), fs / 2.0);
        if !(hi > lo) {
            return 0.0;
        }
        let white = (self.n_deg_per_sqrt_h / 60.0).powi(2);
        let points = 512;
        let (a, b) = (lo.ln(), hi.ln());
        let step = (b - a) / (points - 1) as f64;
        // int g(f) df = int g(e^u) e^u du.
        let g = |u: f64| {
            let f = u.exp();
            let sd = self.drift_psd(f);
            sd * sd / (sd + white) * f
        };
        let mut sum = 0.5 * (g(a) + g(b));
        for i in 1..points - 1 {
            sum += g(a + i as f64 * step);
        }
        2.0 * sum * step
    }
}

fn bad(field: &'static str, value: String, reason: &'static str) -> Error {
    bad_at(field.to_string(), value, reason)
}

fn bad_at(field: String, value: String, reason: &'static str) -> Error {
    Error::NoiseModel {
        field,
        value,
        reason,
    }
}

const UNITS: [(&str, &str); 3] = [("n", "deg/h^0.5"), ("b", "deg/h"), ("k", "deg/h^1.5")];
const FIELDS: [&str; 3] = ["n_deg_per_sqrt_h", "b_deg_per_h", "k_deg_per_h_1p5"];
/// Keys of an Allan report's coefficients (and of the Python
/// `noise_coefficients` dict) that the model does not use.
const OTHER_KEYS: [&str; 8] = [
    "q_deg",
    "r_deg_per_h2",
    "c",
    "n_taus",
    "from_tau_s",
    "readings",
    "column",
    "units",
];

/// Parses a noise model file (module doc): one model per axis, in order.
pub fn parse(text: &str) -> Result<Vec<NoiseModel>, Error> {
    let v: Value = serde_json::from_str(text).map_err(|e| {
        bad(
            "(file)",
            format!("line {} column {}", e.line(), e.column()),
            "is not valid JSON",
        )
    })?;
    let models = from_value(&v)?;
    if models.is_empty() {
        return Err(bad("(file)", "[]".into(), "holds no noise model"));
    }
    Ok(models)
}

/// [`parse`] of an already parsed JSON value.
pub fn from_value(v: &Value) -> Result<Vec<NoiseModel>, Error> {
    match v {
        Value::Array(items) => items
            .iter()
            .map(|it| match it {
                Value::Object(_) => one_axis(it).map(|m| vec![m]),
                _ => Err(bad(
                    "(file)",
                    short(it),
                    "a list must hold one object per axis",
                )),
            })
            .collect::<Result<Vec<_>, _>>()
            .map(|v| v.into_iter().flatten().collect()),
        Value::Object(o) if o.contains_key("schema") => allan_report(v),
        Value::Object(o) => {
            let n = o.get(FIELDS[0]);
            if let Some(Value::Array(list)) = n {
                // Per-axis lists (the 2-D form of the Python noise_coefficients).
                check_keys(o)?;
                check_units(o.get("units"))?;
                (0..list.len())
                    .map(|i| {
                        let pick = |f: &'static str| match o.get(f) {
                            None | Some(Value::Null) => Ok(Value::Null),
                            Some(Value::Array(a)) if a.len() == list.len() => Ok(a[i].clone()),
                            Some(other) => Err(bad(
                                f,
                                short(other),
                                "must be a list as long as n_deg_per_sqrt_h's",
                            )),
                        };
                        let lines = match o.get("lines") {
                            None | Some(Value::Null) => Value::Null,
                            Some(Value::Array(a)) if a.len() == list.len() => a[i].clone(),
                            Some(other) => {
                                return Err(bad(
                                    "lines",
                                    short(other),
                                    "must be a list of per-axis line lists, as long as n_deg_per_sqrt_h's",
                                ));
                            }
                        };
                        model_of(pick(FIELDS[0])?, pick(FIELDS[1])?, pick(FIELDS[2])?, &lines)
                    })
                    .collect()
            } else {
                one_axis(v).map(|m| vec![m])
            }
        }
        _ => Err(bad(
            "(file)",
            short(v),
            "must be a JSON object (an Allan report or N, B, K) or a list of them",
        )),
    }
}

fn short(v: &Value) -> String {
    let s = v.to_string();
    if s.len() > 40 {
        format!("{}...", &s[..40])
    } else {
        s
    }
}

fn check_keys(o: &serde_json::Map<String, Value>) -> Result<(), Error> {
    for k in o.keys() {
        if !FIELDS.contains(&k.as_str()) && !OTHER_KEYS.contains(&k.as_str()) && k != "lines" {
            return Err(bad(
                "(file)",
                k.clone(),
                "is not a noise model field (n_deg_per_sqrt_h, b_deg_per_h, k_deg_per_h_1p5)",
            ));
        }
    }
    Ok(())
}

fn check_units(units: Option<&Value>) -> Result<(), Error> {
    let Some(u) = units else { return Ok(()) };
    for (key, want) in UNITS {
        match u.get(key) {
            None => {}
            Some(Value::String(s)) if s == want => {}
            Some(other) => {
                return Err(bad(
                    match key {
                        "n" => "units.n",
                        "b" => "units.b",
                        _ => "units.k",
                    },
                    short(other),
                    "must be the Allan report's unit (n: deg/h^0.5, b: deg/h, k: deg/h^1.5)",
                ));
            }
        }
    }
    Ok(())
}

fn one_axis(v: &Value) -> Result<NoiseModel, Error> {
    let o = v.as_object().expect("caller passes an object");
    check_keys(o)?;
    check_units(o.get("units"))?;
    let get = |f: &str| o.get(f).cloned().unwrap_or(Value::Null);
    model_of(
        get(FIELDS[0]),
        get(FIELDS[1]),
        get(FIELDS[2]),
        &get("lines"),
    )
}

/// The spectral lines of a `lines` value (null: none).
fn lines_of(v: &Value) -> Result<Vec<SpectralLine>, Error> {
    match v {
        Value::Null => Ok(Vec::new()),
        Value::Array(items) => items
            .iter()
            .enumerate()
            .map(|(i, it)| {
                let o = it.as_object().ok_or_else(|| {
                    bad_at(
                        format!("lines[{i}]"),
                        short(it),
                        "must be an object {f_lo_hz, f_hi_hz, variance}",
                    )
                })?;
                for k in o.keys() {
                    if !["f_lo_hz", "f_hi_hz", "variance"].contains(&k.as_str()) {
                        return Err(bad_at(
                            format!("lines[{i}]"),
                            k.clone(),
                            "is not a line field (f_lo_hz, f_hi_hz, variance)",
                        ));
                    }
                }
                let num = |f: &str| match o.get(f) {
                    Some(Value::Number(x)) => x.as_f64().ok_or_else(|| {
                        bad_at(format!("lines[{i}].{f}"), x.to_string(), "is not a number")
                    }),
                    None | Some(Value::Null) => Err(bad_at(
                        format!("lines[{i}].{f}"),
                        "missing".into(),
                        "is required",
                    )),
                    Some(other) => Err(bad_at(
                        format!("lines[{i}].{f}"),
                        short(other),
                        "must be a number",
                    )),
                };
                Ok(SpectralLine {
                    f_lo_hz: num("f_lo_hz")?,
                    f_hi_hz: num("f_hi_hz")?,
                    variance: num("variance")?,
                })
            })
            .collect(),
        other => Err(bad("lines", short(other), "must be a list of lines")),
    }
}

fn model_of(n: Value, b: Value, k: Value, lines: &Value) -> Result<NoiseModel, Error> {
    let num = |field: &'static str, v: Value, required: bool| -> Result<f64, Error> {
        match v {
            Value::Null if required => Err(bad(field, "missing".into(), "is required")),
            Value::Null => Ok(0.0),
            Value::Number(x) => x
                .as_f64()
                .ok_or_else(|| bad(field, x.to_string(), "is not a number")),
            other => Err(bad(field, short(&other), "must be a number")),
        }
    };
    let m = NoiseModel {
        n_deg_per_sqrt_h: num(FIELDS[0], n, true)?,
        b_deg_per_h: num(FIELDS[1], b, false)?,
        k_deg_per_h_1p5: num(FIELDS[2], k, false)?,
        lines: lines_of(lines)?,
    };
    m.validate()?;
    Ok(m)
}

fn allan_report(v: &Value) -> Result<Vec<NoiseModel>, Error> {
    let schema = v.get("schema").and_then(Value::as_str).unwrap_or("");
    if schema != "iemd.allan/1" {
        return Err(bad(
            "schema",
            schema.to_string(),
            "must be iemd.allan/1 (the report of iemd allan --json)",
        ));
    }
    check_units(v.get("units"))?;
    let axes = v
        .get("axes")
        .and_then(Value::as_array)
        .ok_or_else(|| bad("axes", "missing".into(), "the Allan report has no axes"))?;
    axes.iter()
        .map(|a| {
            let c = a.get("coefficients").ok_or_else(|| {
                bad(
                    "axes[].coefficients",
                    "missing".into(),
                    "each axis needs its coefficients",
                )
            })?;
            let get = |f: &str| c.get(f).cloned().unwrap_or(Value::Null);
            let lines = a.get("lines").cloned().unwrap_or(Value::Null);
            model_of(get(FIELDS[0]), get(FIELDS[1]), get(FIELDS[2]), &lines)
        })
        .collect()
}

/// Welch segments of [`spectral_lines`]: at most this many.
pub const LINE_SEGMENTS: usize = 64;
/// Bins on either side of a bin over which its floor is the median.
pub const LINE_HALF_WIDTH: usize = 16;
/// Probability that noise without lines shows one (Bonferroni over the bins).
pub const LINE_ALPHA: f64 = 0.01;

/// The spectral lines of a static record `y` at `fs` Hz (module doc), by
/// frequency; none for records shorter than 2048 samples.
pub fn spectral_lines(y: &[f64], fs: f64) -> Vec<SpectralLine> {
    let n = y.len();
    if n < 2048 || !(fs > 0.0) {
        return Vec::new();
    }
    let l = (1usize << (n / 8).ilog2()).min(1 << 14);
    let half = l / 2;
    let avail = (n - l) / (l / 2) + 1;
    let k = avail.min(LINE_SEGMENTS);
    let window: Vec<f64> = (0..l)
        .map(|i| {
            let s = (std::f64::consts::PI * i as f64 / l as f64).sin();
            s * s
        })
        .collect();
    let w2: f64 = window.iter().map(|w| w * w).sum();
    let mut planner = realfft::RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(l);
    let (mut buf, mut spec) = (fft.make_input_vec(), fft.make_output_vec());
    let mut psd = vec![0.0f64; half + 1];
    for s in 0..k {
        let start = if k == 1 { 0 } else { s * (n - l) / (k - 1) };
        let seg = &y[start..start + l];
        let mean = seg.iter().sum::<f64>() / l as f64;
        for ((b, &v), &w) in buf.iter_mut().zip(seg).zip(&window) {
            *b = (v - mean) * w;
        }
        fft.process(&mut buf, &mut spec)
            .expect("buffers from the plan");
        for (p, c) in psd.iter_mut().zip(&spec) {
            *p += c.norm_sqr();
        }
    }
    // One-sided density, (unit)^2 / Hz.
    let scale = 2.0 / (fs * w2 * k as f64);
    psd.iter_mut().for_each(|p| *p *= scale);
    let df = fs / l as f64;
    let w = LINE_HALF_WIDTH;
    let (first, last) = (2 * w, half.saturating_sub(w));
    if first >= last {
        return Vec::new();
    }
    let nu = 1.8 * k as f64;
    let tests = last - first;
    let med = crate::allan::chi2_quantile(0.5, nu) / nu;
    let q = crate::allan::chi2_quantile(1.0 - LINE_ALPHA / tests as f64, nu) / nu;
    // The floor (mean noise density) of every bin from first - 4 to last + 4.
    let mut floor = vec![0.0f64; half + 1];
    let mut around = Vec::with_capacity(2 * w + 1);
    for j in first.saturating_sub(4)..(last + 4).min(half - w) {
        around.clear();
        around.extend_from_slice(&psd[j - w..=j + w]);
        let mid = around.len() / 2;
        let (_, m, _) = around.select_nth_unstable_by(mid, f64::total_cmp);
        floor[j] = *m / med;
    }
    let passes: Vec<usize> = (first..last).filter(|&j| psd[j] > q * floor[j]).collect();
    let mut lines = Vec::new();
    let mut i = 0;
    while i < passes.len() {
        let (mut lo, mut hi) = (passes[i], passes[i]);
        while i + 1 < passes.len() && passes[i + 1] <= hi + 3 {
            i += 1;
            hi = passes[i];
        }
        i += 1;
        // The window's skirt: neighbours still above twice the floor.
        let reach = |j: usize| floor[j] > 0.0 && psd[j] > 2.0 * floor[j];
        for _ in 0..4 {
            if lo > first.saturating_sub(4) && reach(lo - 1) {
                lo -= 1;
            }
            if hi + 1 < (last + 4).min(half - w) && reach(hi + 1) {
                hi += 1;
            }
        }
        let variance: f64 = (lo..=hi).map(|j| (psd[j] - floor[j]).max(0.0)).sum::<f64>() * df;
        lines.push(SpectralLine {
            f_lo_hz: (lo as f64 - 0.5) * df,
            f_hi_hz: (hi as f64 + 0.5) * df,
            variance,
        });
    }
    lines
}

/// The model of each of `n_axes` axes: one model serves every axis, else
/// there must be one per axis.
pub fn per_axis(models: &[NoiseModel], n_axes: usize) -> Result<Vec<NoiseModel>, Error> {
    match models.len() {
        1 => Ok(vec![models[0].clone(); n_axes]),
        m if m == n_axes => Ok(models.to_vec()),
        m => Err(Error::NoiseModel {
            field: "(file)".into(),
            value: format!("{m} axes"),
            reason: "must hold one model, or one per denoised axis",
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn white_level_and_drift_follow_the_ieee_units() {
        // 1.8 deg/h^0.5 = 0.03 deg/s^0.5: 0.3 deg/s per sample at 100 Hz.
        let m = NoiseModel {
            n_deg_per_sqrt_h: 1.8,
            b_deg_per_h: 0.0,
            k_deg_per_h_1p5: 0.0,
            lines: Vec::new(),
        };
        assert!((m.white_sigma(100.0) - 0.3).abs() < 1e-12);
        assert_eq!(m.drift_variance(600.0, 100.0), 0.0);
        let b = NoiseModel {
            b_deg_per_h: 108.0,
            ..m
        };
        // B_s = 0.03 deg/s: D = 0.03^2 / pi ln(30000).
        let d = b.drift_variance(600.0, 100.0);
        assert!((d - 0.0009 / std::f64::consts::PI * 30000f64.ln()).abs() < 1e-12);
        // The trackable part is below D, and near it when the drift is far
        // above the white floor.
        let dt = b.trackable_drift_variance(600.0, 100.0);
        assert!(dt > 0.2 * d && dt < d, "{dt} vs {d}");
        let loud = NoiseModel {
            n_deg_per_sqrt_h: 1e-6,
            ..b.clone()
        };
        let dl = loud.trackable_drift_variance(600.0, 100.0);
        assert!((dl - d).abs() < 0.01 * d, "{dl} vs {d}");
        let psd = b.drift_psd(0.1);
        assert!((psd - 0.0009 / (0.2 * std::f64::consts::PI)).abs() < 1e-12);
    }

    #[test]
    fn parses_the_allan_report_and_plain_forms() {
        let report = r#"{"schema":"iemd.allan/1","units":{"n":"deg/h^0.5","b":"deg/h","k":"deg/h^1.5"},
            "axes":[{"column":"x","coefficients":{"n_deg_per_sqrt_h":1.8,"b_deg_per_h":null,"k_deg_per_h_1p5":3.0,"q_deg":null}},
                    {"column":"y","coefficients":{"n_deg_per_sqrt_h":2.0,"b_deg_per_h":5.0,"k_deg_per_h_1p5":null}}]}"#;
        let m = parse(report).unwrap();
        assert_eq!(m.len(), 2);
        assert_eq!(m[0].b_deg_per_h, 0.0);
        assert_eq!(m[0].k_deg_per_h_1p5, 3.0);
        assert_eq!(m[1].b_deg_per_h, 5.0);
        let plain = parse(r#"{"n_deg_per_sqrt_h": 0.5}"#).unwrap();
        assert_eq!(plain[0].n_deg_per_sqrt_h, 0.5);
        let lists = parse(r#"{"n_deg_per_sqrt_h":[1,2,3],"b_deg_per_h":[1,null,2],"readings":{}}"#)
            .unwrap();
        assert_eq!(lists.len(), 3);
        assert_eq!(lists[1].b_deg_per_h, 0.0);
        assert_eq!(per_axis(&plain, 3).unwrap().len(), 3);
        assert!(per_axis(&lists, 2).is_err());
    }

    use crate::emd::tests::gauss;

    #[test]
    fn a_spur_is_found_with_its_band_and_variance() {
        let fs = 100.0;
        let x: Vec<f64> = gauss(60_000, 3)
            .iter()
            .enumerate()
            .map(|(i, g)| {
                0.45 * g + 0.04 * (2.0 * std::f64::consts::PI * 5.03 * i as f64 / fs).sin()
            })
            .collect();
        let lines = spectral_lines(&x, fs);
        assert_eq!(lines.len(), 1, "{lines:?}");
        let l = lines[0];
        assert!(
            l.f_lo_hz < 5.03 && 5.03 < l.f_hi_hz && l.f_hi_hz - l.f_lo_hz < 0.1,
            "{l:?}"
        );
        // A sine of amplitude 0.04 has variance 8e-4.
        assert!((l.variance / 8e-4 - 1.0).abs() < 0.3, "{l:?}");
    }

    #[test]
    fn noise_without_lines_shows_none() {
        // White noise at three lengths, and white noise with a random-walk
        // wander and a flicker-like slope (coloured, smooth spectra): none
        // may show a line (each has probability about LINE_ALPHA).
        for seed in 0..4u64 {
            for n in [1000usize, 5000, 60_000, 400_000] {
                let g = gauss(n, 10 + seed);
                assert!(
                    spectral_lines(&g, 100.0).is_empty(),
                    "white, n {n}, seed {seed}"
                );
                let w = gauss(n, 20 + seed);
                let mut walk = 0.0;
                let coloured: Vec<f64> = g
                    .iter()
                    .zip(&w)
                    .map(|(a, b)| {
                        walk += 0.02 * b;
                        a + walk
                    })
                    .collect();
                assert!(
                    spectral_lines(&coloured, 100.0).is_empty(),
                    "walk, n {n}, seed {seed}"
                );
            }
        }
    }

    #[test]
    fn a_line_counts_wholly_in_each_bin_near_its_band() {
        let m = NoiseModel {
            n_deg_per_sqrt_h: 1.0,
            b_deg_per_h: 0.0,
            k_deg_per_h_1p5: 0.0,
            lines: vec![SpectralLine {
                f_lo_hz: 4.0,
                f_hi_hz: 6.0,
                variance: 0.01,
            }],
        };
        // Two-sided: 0.01 in one bin of 0.5 Hz and its mirror image, in every
        // bin within 0.5 Hz of the band.
        assert!((m.line_psd(5.0, 0.5) - 0.01).abs() < 1e-15);
        assert!((m.line_psd(-5.0, 0.5) - 0.01).abs() < 1e-15);
        assert!((m.line_psd(6.4, 0.5) - 0.01).abs() < 1e-15);
        assert_eq!(m.line_psd(6.5, 0.5), 0.0);
        assert_eq!(m.line_psd(3.5, 0.5), 0.0);
        assert!(
            (m.line_psd(1.0, 10.0) - 0.0005).abs() < 1e-15,
            "a coarse bin"
        );
        assert_eq!(m.line_variance(100.0), 0.01);
        assert!(
            (m.line_variance(10.0) - 0.005).abs() < 1e-15,
            "half the band lies below 5 Hz"
        );
        assert_eq!(m.line_variance(8.0), 0.0);
    }

    #[test]
    fn lines_are_read_from_every_form_and_checked() {
        let report = r#"{"schema":"iemd.allan/1","axes":[{"coefficients":{"n_deg_per_sqrt_h":1.8},
            "lines":[{"f_lo_hz":5.0,"f_hi_hz":5.1,"variance":0.001}]}]}"#;
        let m = parse(report).unwrap();
        assert_eq!(m[0].lines.len(), 1);
        assert_eq!(m[0].lines[0].variance, 0.001);
        let plain =
            parse(r#"{"n_deg_per_sqrt_h":1.8,"lines":[{"f_lo_hz":1,"f_hi_hz":2,"variance":0}]}"#)
                .unwrap();
        assert_eq!(plain[0].lines[0].f_hi_hz, 2.0);
        let lists = parse(
            r#"{"n_deg_per_sqrt_h":[1,2],"lines":[[],[{"f_lo_hz":1,"f_hi_hz":2,"variance":1}]]}"#,
        )
        .unwrap();
        assert!(lists[0].lines.is_empty() && lists[1].lines.len() == 1);
        assert!(
            parse(r#"{"n_deg_per_sqrt_h":1,"lines":null}"#).unwrap()[0]
                .lines
                .is_empty()
        );
        let msg = |s: &str| parse(s).unwrap_err().to_string();
        let line = |body: &str| format!(r#"{{"n_deg_per_sqrt_h":1,"lines":[{body}]}}"#);
        assert!(
            msg(&line(r#"{"f_lo_hz":1,"f_hi_hz":2,"variance":-1}"#)).contains("lines[0].variance")
        );
        assert!(
            msg(&line(r#"{"f_lo_hz":2,"f_hi_hz":2,"variance":1}"#)).contains("lines[0].f_hi_hz")
        );
        assert!(
            msg(&line(r#"{"f_lo_hz":-1,"f_hi_hz":2,"variance":1}"#)).contains("lines[0].f_lo_hz")
        );
        assert!(msg(&line(r#"{"f_lo_hz":1,"variance":1}"#)).contains("lines[0].f_hi_hz"));
        assert!(
            msg(&line(r#"{"f_lo_hz":1,"f_hi_hz":2,"variance":1,"q":3}"#))
                .contains("not a line field")
        );
        assert!(
            msg(&line(r#"{"f_lo_hz":"1","f_hi_hz":2,"variance":1}"#)).contains("must be a number")
        );
        assert!(msg(&line("3")).contains("lines[0]"));
        assert!(msg(r#"{"n_deg_per_sqrt_h":1,"lines":3}"#).contains("list of lines"));
        assert!(msg(r#"{"n_deg_per_sqrt_h":[1,2],"lines":[[]]}"#).contains("per-axis"));
    }

    #[test]
    fn bad_files_are_errors_naming_the_field() {
        let msg = |s: &str| parse(s).unwrap_err().to_string();
        assert!(msg("{}").contains("n_deg_per_sqrt_h"));
        assert!(msg(r#"{"n_deg_per_sqrt_h": -1}"#).contains("greater than 0"));
        assert!(msg(r#"{"n_deg_per_sqrt_h": 1, "b_deg_per_h": -2}"#).contains("b_deg_per_h"));
        assert!(msg(r#"{"n_deg_per_sqrt_h": "1"}"#).contains("must be a number"));
        assert!(msg(r#"{"n_deg_per_sqrt_h": 1, "n_deg_per_h": 1}"#).contains("n_deg_per_h"));
        assert!(msg(r#"{"n_deg_per_sqrt_h": 1, "units": {"n": "deg/s^0.5"}}"#).contains("units.n"));
        assert!(msg(r#"{"schema": "iemd.denoise/1"}"#).contains("iemd.allan/1"));
        assert!(msg("[1, 2]").contains("one object per axis"));
        assert!(msg("not json").contains("JSON"));
        assert!(msg("[]").contains("no noise model"));
    }
}
