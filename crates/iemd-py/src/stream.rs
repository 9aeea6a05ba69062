//! `iemd._iemd.Stream`: the streaming denoiser of `iemd_core::stream` as a
//! Python class. Use `iemd.Stream`, which maps keyword options onto the
//! configuration and takes single samples and any real dtype.
//!
//! Blocks arrive as 2-D float64 arrays of shape (rows, axes), any strides: a
//! C-contiguous block is read in place, any other is copied in row order. The
//! GIL is released while the stream works on a block of at least
//! [`DETACH_VALUES`] values and in `finish`. A push of a few samples keeps it:
//! releasing and taking it back costs more than a sample, and while another
//! thread runs Python it can cost up to the interpreter's switch interval
//! (5 ms) per push. Such a push that completes an inline fit's window holds
//! it for the fit (10-15 ms per axis at 100 Hz: a few Whittle scans of one block's periodogram);
//! with `refit = "thread"` the fit runs on its own thread, which never needs
//! the GIL.

use std::borrow::Cow;

use iemd_core::Stream;
use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::error::Error;
use crate::{internal, parse_config};

/// Blocks of at least this many values are pushed with the GIL released.
const DETACH_VALUES: usize = 2048;

/// A streaming denoiser of `axes` axes at `fs` Hz with the settings of the
/// JSON of an iemd Config (its `stream` section, `denoise.ar_max_order` and
/// `denoise.noise`). Use `iemd.Stream`.
#[pyclass(module = "iemd._iemd", name = "Stream")]
pub struct PyStream {
    inner: Stream,
}

/// The rows of a (rows, axes) output block, handed to numpy without a copy.
fn block(mut out: Vec<f64>, rows: usize, axes: usize) -> PyResult<Array2<f64>> {
    out.truncate(rows * axes);
    Array2::from_shape_vec((rows, axes), out)
        .map_err(|e| internal(format!("internal failure: stream output: {e}")))
}

#[pymethods]
impl PyStream {
    #[new]
    fn new(axes: usize, fs: f64, config_json: &str) -> PyResult<Self> {
        let cfg = parse_config(config_json)?;
        let inner = Stream::new(axes, fs, &cfg).map_err(Error::from)?;
        Ok(PyStream { inner })
    }

    /// Pushes a (rows, axes) float64 block (any strides); returns the rows
    /// that became ready, shape (k, axes). A block with a non-finite value is
    /// refused whole (ValueError naming the sample's index and axis) and
    /// leaves the stream as it was.
    fn push<'py>(
        &mut self,
        py: Python<'py>,
        block_in: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let view = block_in.as_array();
        let axes = self.inner.axes();
        if view.ncols() != axes {
            return Err(Error::from(iemd_core::Error::SampleWidth {
                axes,
                got: view.ncols(),
            })
            .into());
        }
        let rows = view.nrows();
        let release = rows * axes >= DETACH_VALUES;
        let stream = &mut self.inner;
        let mut work = move || -> Result<(Vec<f64>, usize), Error> {
            let input = match view.as_slice() {
                Some(s) => Cow::Borrowed(s),
                None => Cow::Owned(view.iter().copied().collect()),
            };
            let mut out = vec![0.0; input.len()];
            let k = stream.push_block(&input, &mut out)?;
            Ok((out, k))
        };
        let (out, k) = if release { py.detach(work)? } else { work()? };
        Ok(PyArray2::from_owned_array(py, block(out, k, axes)?))
    }

    /// Ends the stream: the last min(lag, pushed) rows, shape (k, axes), each
    /// smoothed with every sample after it. Later pushes raise ValueError; a
    /// second finish returns no rows.
    fn finish<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let axes = self.inner.axes();
        let stream = &mut self.inner;
        let out = py.detach(move || stream.finish());
        let rows = out.len() / axes;
        Ok(PyArray2::from_owned_array(py, block(out, rows, axes)?))
    }

    /// Number of axes.
    #[getter]
    fn axes(&self) -> usize {
        self.inner.axes()
    }

    /// Sampling rate, Hz.
    #[getter]
    fn fs(&self) -> f64 {
        self.inner.fs()
    }

    /// The lag in samples.
    #[getter]
    fn lag(&self) -> usize {
        self.inner.lag()
    }

    /// Samples pushed so far.
    #[getter]
    fn pushed(&self) -> u64 {
        self.inner.pushed()
    }

    /// Models that have taken over so far, per axis.
    #[getter]
    fn refits(&self) -> Vec<u64> {
        (0..self.inner.axes())
            .map(|a| self.inner.refits(a))
            .collect()
    }

    /// The model in use on each axis: None during the warm-up, else a dict
    /// with phi (AR coefficients, x_t = sum phi_i x_{t-i} + a_t), sigma2
    /// (var a_t), r (white noise variance) and mean.
    fn models<'py>(&self, py: Python<'py>) -> PyResult<Vec<Option<Bound<'py, PyDict>>>> {
        (0..self.inner.axes())
            .map(|a| {
                let Some((mean, m)) = self.inner.model(a) else {
                    return Ok(None);
                };
                let d = PyDict::new(py);
                d.set_item("phi", PyArray1::from_slice(py, &m.ar.phi))?;
                d.set_item("sigma2", m.ar.sigma2)?;
                d.set_item("r", m.r)?;
                d.set_item("mean", mean)?;
                Ok(Some(d))
            })
            .collect()
    }
}
