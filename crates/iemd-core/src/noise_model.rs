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
//! Accepted files ([`parse`]), all JSON:
//! * the report of `iemd allan --json` (schema `iemd.allan/1`): one model per
//!   axis, from each axis's `coefficients`; its `units` must be the report's;
//! * an object `{"n_deg_per_sqrt_h": N, "b_deg_per_h": B, "k_deg_per_h_1p5": K}`
//!   (B and K optional or null: not identified, taken as 0; a `units` object,
//!   when present, must name the same units), which is also what the Python
//!   `iemd.noise_coefficients` returns (its other keys are allowed); with
//!   lists as values (one entry per axis), or a list of such objects.
//!
//! Values must be finite and not negative, and N greater than 0; anything
//! else is an error naming the field.

use serde_json::Value;

use crate::error::Error;

const S_PER_H: f64 = 3600.0;

/// N, B, K of one axis, in the units of the Allan report.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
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
        check("k_deg_per_h_1p5", self.k_deg_per_h_1p5, false)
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
    Error::NoiseModel {
        field: field.to_string(),
        value,
        reason,
    }
}

const UNITS: [(&str, &str); 3] = [("n", "deg/h^0.5"), ("b", "deg/h"), ("k", "deg/h^1.5")];
const FIELDS: [&str; 3] = ["n_deg_per_sqrt_h", "b_deg_per_h", "k_deg_per_h_1p5"];
/// Keys of an Allan report's coefficients (and of the Python
/// `noise_coefficients` dict) that the model does not use.
const OTHER_KEYS: [&str; 7] = [
    "q_deg",
    "r_deg_per_h2",
    "c",
    "n_taus",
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
                        model_of(pick(FIELDS[0])?, pick(FIELDS[1])?, pick(FIELDS[2])?)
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
        if !FIELDS.contains(&k.as_str()) && !OTHER_KEYS.contains(&k.as_str()) {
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
    model_of(get(FIELDS[0]), get(FIELDS[1]), get(FIELDS[2]))
}

fn model_of(n: Value, b: Value, k: Value) -> Result<NoiseModel, Error> {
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
            model_of(get(FIELDS[0]), get(FIELDS[1]), get(FIELDS[2]))
        })
        .collect()
}

/// The model of each of `n_axes` axes: one model serves every axis, else
/// there must be one per axis.
pub fn per_axis(models: &[NoiseModel], n_axes: usize) -> Result<Vec<NoiseModel>, Error> {
    match models.len() {
        1 => Ok(vec![models[0]; n_axes]),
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
            ..b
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
