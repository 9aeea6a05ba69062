//! Python bindings of `iemd_core`: type conversion and error mapping only.
//! Options arrive as the JSON of a `Config` (the Python layer maps keyword
//! arguments onto it); the GIL is released while Rust works.

mod error;

use iemd_core::{Config, Decomposition};
use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

use error::Error;

type Imfs<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>);

fn parse_config(config_json: &str) -> Result<Config, Error> {
    let cfg: Config = serde_json::from_str(config_json)?;
    cfg.validate()?;
    Ok(cfg)
}

/// IMFs as one (n_imfs, N) C-ordered array and the residue.
fn to_numpy(py: Python<'_>, d: Decomposition) -> PyResult<Imfs<'_>> {
    let n = d.residue.len();
    let rows = d.imfs.len();
    let mut flat = Vec::with_capacity(rows * n);
    d.imfs.iter().for_each(|imf| flat.extend_from_slice(imf));
    let imfs = Array2::from_shape_vec((rows, n), flat).map_err(|e| {
        PyRuntimeError::new_err(format!("internal failure: IMFs of unequal length: {e}"))
    })?;
    Ok((
        PyArray2::from_owned_array(py, imfs),
        PyArray1::from_vec(py, d.residue),
    ))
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
    let d = match x.as_slice() {
        Ok(s) => py.detach(|| iemd_core::decompose(s, &cfg.emd)),
        // Not contiguous: read the strided view into a contiguous copy.
        Err(_) => {
            let v = x.as_array().to_vec();
            py.detach(|| iemd_core::decompose(&v, &cfg.emd))
        }
    }
    .map_err(Error::from)?;
    to_numpy(py, d)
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
    let n = view.ncols();
    let ds = match x.as_slice() {
        Ok(s) if n > 0 => {
            let axes: Vec<&[f64]> = s.chunks(n).collect();
            py.detach(|| iemd_core::decompose_axes(&axes, &cfg.emd))
        }
        _ => {
            let owned: Vec<Vec<f64>> = view.rows().into_iter().map(|r| r.to_vec()).collect();
            let axes: Vec<&[f64]> = owned.iter().map(Vec::as_slice).collect();
            py.detach(|| iemd_core::decompose_axes(&axes, &cfg.emd))
        }
    }
    .map_err(Error::from)?;
    ds.into_iter().map(|d| to_numpy(py, d)).collect()
}

/// The default iemd Config as JSON.
#[pyfunction]
fn default_config_json() -> PyResult<String> {
    serde_json::to_string(&Config::default()).map_err(|e| Error::from(e).into())
}

#[pymodule]
fn _iemd(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(decompose, m)?)?;
    m.add_function(wrap_pyfunction!(decompose_axes, m)?)?;
    m.add_function(wrap_pyfunction!(default_config_json, m)?)?;
    Ok(())
}
