//! The per-pixel image tools of `portray_core::images`: bytes in, bytes
//! out, the interpreter lock released while they run.

use portray_core::images::{palette, rle};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyBytes;

use crate::errors;

fn colors_from(bytes: &[u8], what: &str) -> PyResult<Vec<[f32; 3]>> {
    if bytes.len() % 12 != 0 {
        return Err(PyValueError::new_err(format!(
            "{what}: {} bytes is not a whole number of float32 RGB triples",
            bytes.len()
        )));
    }
    Ok(bytes
        .chunks_exact(12)
        .map(|triple| {
            let value = |index: usize| {
                f32::from_le_bytes(
                    triple[index * 4..index * 4 + 4]
                        .try_into()
                        .expect("4 bytes"),
                )
            };
            [value(0), value(1), value(2)]
        })
        .collect())
}

fn palette_from(bytes: &[u8]) -> PyResult<Vec<[f32; 3]>> {
    let palette = colors_from(bytes, "palette")?;
    if palette.is_empty() || palette.len() > 256 {
        return Err(PyValueError::new_err(format!(
            "a palette has 1 to 256 entries, not {}",
            palette.len()
        )));
    }
    Ok(palette)
}

/// Run-length codes rows of `width` bytes (LIBIMG row data).
#[pyfunction]
pub fn rle_encode<'py>(py: Python<'py>, pixels: &[u8], width: usize) -> Bound<'py, PyBytes> {
    let coded = py.allow_threads(|| rle::encode(pixels, width));
    PyBytes::new(py, &coded)
}

/// Decodes LIBIMG row data into `width * height` bytes.
#[pyfunction]
pub fn rle_decode<'py>(
    py: Python<'py>,
    data: &[u8],
    width: usize,
    height: usize,
) -> PyResult<Bound<'py, PyBytes>> {
    let result = py.allow_threads(|| rle::decode(data, width, height));
    result
        .map(|pixels| PyBytes::new(py, &pixels))
        .map_err(|error| errors::rle_error(&error))
}

/// The nearest palette entry of each colour (float32 RGB triples).
#[pyfunction]
pub fn nearest_entries<'py>(
    py: Python<'py>,
    colors: &[u8],
    palette: &[u8],
) -> PyResult<Bound<'py, PyBytes>> {
    let colors = colors_from(colors, "colours")?;
    let palette = palette_from(palette)?;
    let indices = py.allow_threads(|| palette::nearest_entries(&colors, &palette));
    Ok(PyBytes::new(py, &indices))
}

/// Floyd-Steinberg error diffusion of rows of `width` pixels onto `palette`.
#[pyfunction]
pub fn error_diffusion<'py>(
    py: Python<'py>,
    pixels: &[u8],
    width: usize,
    palette: &[u8],
) -> PyResult<Bound<'py, PyBytes>> {
    let pixels = colors_from(pixels, "pixels")?;
    let palette = palette_from(palette)?;
    if width == 0 || pixels.len() % width != 0 {
        return Err(PyValueError::new_err(format!(
            "{} pixels do not make rows of {width}",
            pixels.len()
        )));
    }
    let indices = py.allow_threads(|| palette::error_diffusion(&pixels, width, &palette));
    Ok(PyBytes::new(py, &indices))
}
