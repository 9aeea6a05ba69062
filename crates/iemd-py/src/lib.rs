//! Python bindings: type conversion and error mapping only.
use pyo3::prelude::*;

#[pymodule]
fn _iemd(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}
