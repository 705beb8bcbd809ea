//! `portray._core`: the only place where Rust meets Python. It converts
//! arguments, releases the interpreter lock around long work and maps core
//! errors to Python exceptions; the computing itself stays in `portray-core`.
#![forbid(unsafe_code)]

use pyo3::prelude::*;

#[pymodule]
fn _core(module: &Bound<'_, PyModule>) -> PyResult<()> {
    module.add("__version__", portray_core::VERSION)?;
    Ok(())
}
