//! Python bindings of `iemd_core`: type conversion and error mapping only.
//! Options arrive as the JSON of a `Config` (the Python layer maps keyword
//! arguments onto it).
//!
//! Arrays: inputs are float64 numpy arrays of any strides (negative and
//! Fortran-ordered included). A series whose samples are contiguous in memory
//! is read in place (zero-copy); any other series is copied into a contiguous
//! buffer by `ndarray`'s strided iteration (never `as_slice` on a strided
//! view). Results are handed to numpy without a copy (`from_vec`,
//! `from_owned_array`).
//!
//! Threads: every call that does work in proportion to N runs inside
//! `py.detach`, the GIL released, including the strided copies and the
//! packing of IMFs into one array; only the creation of the numpy objects
//! holds it. The one exception is the push of a small block into a stream
//! (`stream.rs` says why).

mod error;
mod stream;

use iemd_core::{Config, Decomposition};
use std::borrow::Cow;

use numpy::ndarray::{Array2, ArrayView1, ArrayView2, Axis};
use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use error::Error;

type Imfs<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>);

fn parse_config(config_json: &str) -> Result<Config, Error> {
    let mut de = serde_json::Deserializer::from_str(config_json);
    let cfg: Config = serde_path_to_error::deserialize(&mut de)?;
    cfg.validate()?;
    Ok(cfg)
}

/// IMFs packed into one (n_imfs, N) C-ordered array, and the residue; built
/// without the GIL, handed to numpy by [`packed_to_numpy`].
type Packed = (Array2<f64>, Vec<f64>);

fn pack(imfs: Vec<Vec<f64>>, residue: Vec<f64>) -> Result<Packed, String> {
    let n = residue.len();
    let rows = imfs.len();
    let mut flat = Vec::with_capacity(rows * n);
    imfs.iter().for_each(|imf| flat.extend_from_slice(imf));
    let imfs = Array2::from_shape_vec((rows, n), flat)
        .map_err(|e| format!("internal failure: IMFs of unequal length: {e}"))?;
    Ok((imfs, residue))
}

fn pack_decomposition(d: Decomposition) -> Result<Packed, String> {
    pack(d.imfs, d.residue)
}

fn packed_to_numpy(py: Python<'_>, (imfs, residue): Packed) -> Imfs<'_> {
    (
        PyArray2::from_owned_array(py, imfs),
        PyArray1::from_vec(py, residue),
    )
}

/// A series as a slice: borrowed when its samples are contiguous, else copied.
fn series<'a>(v: ArrayView1<'a, f64>) -> Cow<'a, [f64]> {
    match v.to_slice() {
        Some(s) => Cow::Borrowed(s),
        None => Cow::Owned(v.iter().copied().collect()),
    }
}

/// The rows of a 2-D view, each borrowed when contiguous, else copied.
fn rows_of<'a>(v: ArrayView2<'a, f64>) -> Vec<Cow<'a, [f64]>> {
    (0..v.nrows())
        .map(|i| series(v.index_axis_move(Axis(0), i)))
        .collect()
}

fn as_refs<'a>(rows: &'a [Cow<'_, [f64]>]) -> Vec<&'a [f64]> {
    rows.iter().map(|r| r.as_ref()).collect()
}

/// An internal failure (a bug, never the caller's input) as a RuntimeError.
fn internal(msg: String) -> PyErr {
    PyRuntimeError::new_err(msg)
}

/// EMD of one series. `x`: 1-D float64 array (any strides); `config_json`: the
/// JSON of an iemd Config. Returns (imfs of shape (n_imfs, N), residue of
/// shape (N,)). Use `iemd.decompose`, which takes keyword options.
#[pyfunction]
fn decompose<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    config_json: &str,
) -> PyResult<Imfs<'py>> {
    let cfg = parse_config(config_json)?;
    let view = x.as_array();
    let packed = py.detach(|| {
        let s = series(view);
        iemd_core::decompose(&s, &cfg.emd)
            .map_err(Error::from)
            .map(pack_decomposition)
    })?;
    Ok(packed_to_numpy(py, packed.map_err(internal)?))
}

/// EMD of each row of a 2-D float64 array of shape (n_axes, N) (any strides),
/// the rows in parallel. Returns one (imfs, residue) pair per row. Use
/// `iemd.decompose_axes`, which takes the time axis and keyword options.
#[pyfunction]
fn decompose_axes<'py>(
    py: Python<'py>,
    x: PyReadonlyArray2<'py, f64>,
    config_json: &str,
) -> PyResult<Vec<Imfs<'py>>> {
    let cfg = parse_config(config_json)?;
    let view = x.as_array();
    let packed = py.detach(|| {
        let rows = rows_of(view);
        iemd_core::decompose_axes(&as_refs(&rows), &cfg.emd)
            .map_err(Error::from)
            .map(|ds| {
                ds.into_iter()
                    .map(pack_decomposition)
                    .collect::<Result<Vec<_>, _>>()
            })
    })?;
    Ok(packed
        .map_err(internal)?
        .into_iter()
        .map(|p| packed_to_numpy(py, p))
        .collect())
}

/// The default iemd Config as JSON.
#[pyfunction]
fn default_config_json() -> PyResult<String> {
    serde_json::to_string(&Config::default()).map_err(|e| Error::from(e).into())
}

fn tau_set(taus: &str, samples: Option<Vec<usize>>) -> Result<iemd_core::TauSet, Error> {
    Ok(match samples {
        Some(m) => iemd_core::TauSet::Samples(m),
        None => iemd_core::TauSet::parse(taus)?,
    })
}

/// Overlapping Allan deviation of each row of a (n_axes, N) float64 array at
/// `fs` Hz. `taus`: "octave", "decade", "all" or a number of log-spaced points;
/// `samples`, when given, the averaging lengths m instead. Returns a dict: tau,
/// m, n_terms, edf (n_taus,), adev, ci_low, ci_high (n_axes, n_taus). Use
/// `iemd.allan`.
#[pyfunction]
#[pyo3(signature = (x, fs, taus, samples=None))]
fn allan<'py>(
    py: Python<'py>,
    x: PyReadonlyArray2<'py, f64>,
    fs: f64,
    taus: &str,
    samples: Option<Vec<usize>>,
) -> PyResult<Bound<'py, PyDict>> {
    let set = tau_set(taus, samples)?;
    let view = x.as_array();
    if view.nrows() == 0 {
        return Err(Error::from(iemd_core::Error::EmptyInput).into());
    }
    let res = py
        .detach(|| iemd_core::allan::oadev_axes(&as_refs(&rows_of(view)), fs, &set))
        .map_err(Error::from)?;
    let d = PyDict::new(py);
    let first = &res[0];
    d.set_item("tau", PyArray1::from_slice(py, &first.tau))?;
    d.set_item(
        "m",
        PyArray1::from_vec(py, first.m.iter().map(|&m| m as u64).collect()),
    )?;
    d.set_item(
        "n_terms",
        PyArray1::from_vec(py, first.n_terms.iter().map(|&m| m as u64).collect()),
    )?;
    d.set_item("edf", PyArray1::from_slice(py, &first.edf))?;
    let stack = |f: &dyn Fn(&iemd_core::AllanDeviation) -> &Vec<f64>| -> PyResult<Bound<'py, PyArray2<f64>>> {
        let k = first.tau.len();
        let flat: Vec<f64> = res.iter().flat_map(|r| f(r).iter().copied()).collect();
        let a = Array2::from_shape_vec((res.len(), k), flat)
            .map_err(|e| PyRuntimeError::new_err(format!("internal failure: {e}")))?;
        Ok(PyArray2::from_owned_array(py, a))
    };
    d.set_item("adev", stack(&|r| &r.adev)?)?;
    d.set_item("ci_low", stack(&|r| &r.ci_low)?)?;
    d.set_item("ci_high", stack(&|r| &r.ci_high)?)?;
    d.set_item("confidence", first.confidence)?;
    Ok(d)
}

/// The IEEE 952 coefficients and slope readings of each row of a (n_axes, N)
/// float64 array, as the JSON of a list of {"coefficients", "readings"}
/// (null = not identified). Use `iemd.noise_coefficients`.
#[pyfunction]
#[pyo3(signature = (x, fs, taus, samples=None))]
fn noise_coefficients_json(
    py: Python<'_>,
    x: PyReadonlyArray2<'_, f64>,
    fs: f64,
    taus: &str,
    samples: Option<Vec<usize>>,
) -> PyResult<String> {
    let set = tau_set(taus, samples)?;
    let view = x.as_array();
    if view.nrows() == 0 {
        return Err(Error::from(iemd_core::Error::EmptyInput).into());
    }
    let out = py.detach(|| {
        let rows = rows_of(view);
        let per_axis =
            iemd_core::parallel::map(&rows, |y| iemd_core::noise_coefficients(y, fs, &set));
        per_axis.into_iter().collect::<Result<Vec<_>, _>>()
    });
    let reports = out.map_err(Error::from)?;
    let value: Vec<serde_json::Value> = reports
        .iter()
        .map(|r| {
            serde_json::json!({"coefficients": r.coefficients, "readings": r.readings, "lines": r.lines})
        })
        .collect();
    serde_json::to_string(&value).map_err(|e| Error::from(e).into())
}

/// Columns (N, k) from k series of length N.
fn columns<'py>(py: Python<'py>, cols: &[Vec<f64>]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let n = cols.first().map_or(0, Vec::len);
    let k = cols.len();
    let a = Array2::from_shape_fn((n, k), |(i, j)| cols[j][i]);
    Ok(PyArray2::from_owned_array(py, a))
}

/// A seeded simulation (see `iemd_core::simulate`). `profile_json`: the JSON of
/// a Profile; the error models are those of `preset`; `fs` None = the preset's.
/// Returns a dict of arrays with axes in columns. Use `iemd.simulate`.
#[pyfunction]
#[pyo3(signature = (profile_json, preset, duration, fs, seed, axes))]
fn simulate<'py>(
    py: Python<'py>,
    profile_json: &str,
    preset: &str,
    duration: f64,
    fs: Option<f64>,
    seed: u64,
    axes: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let profile: iemd_core::Profile = serde_json::from_str(profile_json).map_err(Error::from)?;
    let p = iemd_core::preset(preset).map_err(Error::from)?;
    let sim = iemd_core::Simulation {
        profile,
        fs: fs.unwrap_or(p.fs_hz),
        gyro: p.gyro,
        accel: p.accel,
        duration_s: duration,
        axes,
        seed,
    };
    let out = py
        .detach(|| iemd_core::simulate(&sim))
        .map_err(Error::from)?;
    let d = PyDict::new(py);
    d.set_item("fs", out.fs)?;
    d.set_item("time", PyArray1::from_slice(py, &out.time))?;
    d.set_item("truth", columns(py, &out.truth_gyro)?)?;
    d.set_item("gyro", columns(py, &out.gyro)?)?;
    if let (Some(ta), Some(a)) = (&out.truth_accel, &out.accel) {
        d.set_item("truth_accel", columns(py, ta)?)?;
        d.set_item("accel", columns(py, a)?)?;
    }
    if let Some(nav) = &out.nav {
        d.set_item("position", columns(py, &nav.position_m)?)?;
        d.set_item("velocity", columns(py, &nav.velocity_m_per_s)?)?;
        d.set_item("attitude", columns(py, &nav.attitude_deg)?)?;
    }
    Ok(d)
}

/// One denoised axis: (denoised (N,), imfs (n_imfs, N), residue (N,), report JSON).
type DenoisedAxis<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    String,
);

/// Denoises each row of a (n_axes, N) float64 array sampled at `fs` Hz, the
/// rows in parallel. Returns per row (denoised, imfs, residue, report_json),
/// the report being `iemd_core::Report` as JSON; with `keep_imfs` false the
/// IMFs and residue are empty. Use `iemd.denoise` or `iemd.iemd`, which take
/// keyword options.
#[pyfunction]
#[pyo3(signature = (x, fs, config_json, keep_imfs = true))]
fn denoise_axes<'py>(
    py: Python<'py>,
    x: PyReadonlyArray2<'py, f64>,
    fs: f64,
    config_json: &str,
    keep_imfs: bool,
) -> PyResult<Vec<DenoisedAxis<'py>>> {
    let cfg = parse_config(config_json)?;
    let view = x.as_array();
    if view.nrows() == 0 {
        return Err(Error::from(iemd_core::Error::EmptyInput).into());
    }
    let out = py.detach(|| {
        let rows = rows_of(view);
        iemd_core::denoise_axes_with(&as_refs(&rows), fs, &cfg, keep_imfs)
            .map_err(Error::from)
            .map(|ds| {
                ds.into_iter()
                    .map(|d| {
                        let report = serde_json::to_string(&d.report)
                            .map_err(|e| format!("internal failure: report: {e}"))?;
                        Ok((d.denoised, pack(d.imfs, d.residue)?, report))
                    })
                    .collect::<Result<Vec<_>, String>>()
            })
    })?;
    Ok(out
        .map_err(internal)?
        .into_iter()
        .map(|(denoised, packed, report)| {
            let (imfs, residue) = packed_to_numpy(py, packed);
            (PyArray1::from_vec(py, denoised), imfs, residue, report)
        })
        .collect())
}

/// (name, output, seconds) of each stage and candidate ([`candidate_outputs`]).
type Staged<'py> = Vec<(String, Bound<'py, PyArray1<f64>>, f64)>;

/// Every `iemd` candidate applied to the whole of `x` (benchmarks and
/// diagnosis): a list of (name, output, seconds), the first two entries the
/// stages before the candidates (empty outputs).
#[pyfunction]
fn candidate_outputs<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    fs: f64,
    config_json: &str,
) -> PyResult<Staged<'py>> {
    let cfg = parse_config(config_json)?;
    let v = series(x.as_array()).into_owned();
    let out = py
        .detach(|| iemd_core::denoise::candidate_outputs(&v, fs, &cfg))
        .map_err(Error::from)?;
    Ok(out
        .into_iter()
        .map(|(n, y, t)| (n, PyArray1::from_vec(py, y), t))
        .collect())
}

/// AR(order) fit of a 1-D float64 series, mean removed: method
/// "least_squares" (regression over t >= order) or "yule_walker" (biased
/// autocovariances, Levinson-Durbin). Returns (phi, sigma2) with
/// x_t = sum phi_i x_{t-i} + a_t. Use `iemd.ar_fit`.
#[pyfunction]
fn ar_fit(
    py: Python<'_>,
    x: PyReadonlyArray1<'_, f64>,
    order: usize,
    method: &str,
) -> PyResult<(Vec<f64>, f64)> {
    let least_squares = match method {
        "least_squares" => true,
        "yule_walker" => false,
        _ => {
            return Err(PyValueError::new_err(format!(
                "method must be \"least_squares\" or \"yule_walker\", got {method:?}"
            )));
        }
    };
    let view = x.as_array();
    let m = py.detach(|| {
        let v = series(view);
        iemd_core::error::check_finite(&v, None)?;
        if order == 0 || v.len() <= 2 * order + 1 {
            return Err(iemd_core::Error::TooShort {
                len: v.len(),
                min: 2 * order.max(1) + 2,
                what: "an AR fit of this order",
            });
        }
        Ok(if least_squares {
            iemd_core::model::least_squares(&v, order)
                .0
                .into_iter()
                .find(|(p, _)| *p == order)
                .map(|(_, m)| m)
        } else {
            iemd_core::model::yule_walker(&v, order).pop()
        })
    });
    let m = m
        .map_err(Error::from)?
        .ok_or_else(|| PyValueError::new_err("the normal equations are singular at this order"))?;
    Ok((m.phi, m.sigma2))
}

/// Parses and validates a noise model (any form `iemd_core::noise_model`
/// accepts, as JSON text); returns the per-axis models as JSON.
#[pyfunction]
fn parse_noise_json(text: &str) -> PyResult<String> {
    let models = iemd_core::noise_model::parse(text).map_err(Error::from)?;
    serde_json::to_string(&models).map_err(|e| Error::from(e).into())
}

#[pymodule]
fn _iemd(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(decompose, m)?)?;
    m.add_function(wrap_pyfunction!(decompose_axes, m)?)?;
    m.add_function(wrap_pyfunction!(default_config_json, m)?)?;
    m.add_function(wrap_pyfunction!(allan, m)?)?;
    m.add_function(wrap_pyfunction!(noise_coefficients_json, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(denoise_axes, m)?)?;
    m.add_function(wrap_pyfunction!(ar_fit, m)?)?;
    m.add_function(wrap_pyfunction!(parse_noise_json, m)?)?;
    m.add_function(wrap_pyfunction!(candidate_outputs, m)?)?;
    m.add_class::<stream::PyStream>()?;
    Ok(())
}
