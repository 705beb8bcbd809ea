//! Core errors become the exception classes of `portray.errors`, here and
//! nowhere else.

use portray_core::csd::CsdError;
use portray_core::scene::SceneError;
use pyo3::exceptions::{PyOSError, PyRuntimeError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

fn raise(py: Python<'_>, class: &str, message: &str, fields: PyResult<Bound<'_, PyDict>>) -> PyErr {
    let build = || -> PyResult<PyErr> {
        let module = py.import("portray.errors")?;
        let instance = module.getattr(class)?.call((message,), Some(&fields?))?;
        Ok(PyErr::from_value(instance))
    };
    build().unwrap_or_else(|error| {
        PyRuntimeError::new_err(format!("{message} (and portray.errors failed: {error})"))
    })
}

pub fn scene_error(py: Python<'_>, error: &SceneError) -> PyErr {
    let fields = (|| {
        let fields = PyDict::new(py);
        fields.set_item("file", &error.location.file)?;
        fields.set_item("line", error.location.line)?;
        fields.set_item("column", error.location.column)?;
        fields.set_item("problem", &error.message)?;
        let chain: Vec<(String, usize, usize)> = error
            .included_from
            .iter()
            .map(|location| (location.file.clone(), location.line, location.column))
            .collect();
        fields.set_item("included_from", chain)?;
        Ok(fields)
    })();
    raise(py, "SceneError", &error.to_string(), fields)
}

pub fn csd_error(py: Python<'_>, error: &CsdError) -> PyErr {
    let fields = (|| {
        let fields = PyDict::new(py);
        fields.set_item("file", &error.file)?;
        fields.set_item("line", error.line)?;
        fields.set_item("problem", &error.message)?;
        Ok(fields)
    })();
    raise(py, "CsdError", &error.to_string(), fields)
}

/// Render settings out of range: `SettingsError`.
pub fn settings_error(py: Python<'_>, error: &portray_core::render::RenderError) -> PyErr {
    raise(py, "SettingsError", &error.to_string(), Ok(PyDict::new(py)))
}

/// A damaged run-length stream: `ValueError`, which `portray.libimg` turns
/// into an error naming the file.
pub fn rle_error(error: &portray_core::images::rle::RleError) -> PyErr {
    pyo3::exceptions::PyValueError::new_err(error.to_string())
}

/// A failed read or write of a file: `OSError` with its errno and the
/// strerror Python itself would give, as Python's own reading would raise.
pub fn os_error(py: Python<'_>, error: &std::io::Error) -> PyErr {
    match error.raw_os_error() {
        Some(code) => match py
            .import("os")
            .and_then(|os| os.call_method1("strerror", (code,)))
        {
            Ok(reason) => PyOSError::new_err((code, reason.unbind())),
            Err(failure) => failure,
        },
        None => PyOSError::new_err(error.to_string()),
    }
}
