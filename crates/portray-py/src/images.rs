//! The per-pixel image tools of `portray_core::images`: bytes in, bytes
//! out, the interpreter lock released while they run.

use portray_core::images::device_codes::{CodeSearch, DeviceCodes, GamutMethod, HighlightMethod};
use portray_core::images::table_inverse::Table;
use portray_core::images::{palette, rle};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use std::sync::Mutex;

use crate::errors;

fn colors_from(bytes: &[u8], what: &str) -> PyResult<Vec<[f32; 3]>> {
    Ok(values_of(bytes, 12, what, "float32 RGB triples")?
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

/// `bytes` cut into values of `size` bytes each, or an error naming `what`
/// when they do not divide (`values`: what a value is, for the message).
fn values_of<'a>(
    bytes: &'a [u8],
    size: usize,
    what: &str,
    values: &str,
) -> PyResult<std::slice::ChunksExact<'a, u8>> {
    if bytes.len() % size != 0 {
        return Err(PyValueError::new_err(format!(
            "{what}: {} bytes is not a whole number of {values}",
            bytes.len()
        )));
    }
    Ok(bytes.chunks_exact(size))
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

/// Error diffusion of a picture that comes a band of rows at a time
/// (`rows`, from the top): the error carried between bands, so the bands'
/// indices are what `error_diffusion` gives the whole picture.
#[pyclass(frozen, module = "portray._core")]
pub struct ErrorDiffusion {
    // Behind a lock: the object is shared with Python, which may call it
    // from any thread.
    diffusion: Mutex<palette::ErrorDiffusion>,
    palette: Vec<[f32; 3]>,
}

#[pymethods]
impl ErrorDiffusion {
    #[new]
    fn new(width: usize, palette: &[u8]) -> PyResult<Self> {
        if width == 0 {
            return Err(PyValueError::new_err(
                "a picture is at least one pixel wide",
            ));
        }
        Ok(Self {
            diffusion: Mutex::new(palette::ErrorDiffusion::new(width)),
            palette: palette_from(palette)?,
        })
    }

    /// The indices of the next whole rows (float32 RGB triples).
    fn rows<'py>(&self, py: Python<'py>, pixels: &[u8]) -> PyResult<Bound<'py, PyBytes>> {
        let pixels = colors_from(pixels, "pixels")?;
        let indices = py.allow_threads(|| {
            let mut diffusion = self
                .diffusion
                .lock()
                .unwrap_or_else(|poisoned| poisoned.into_inner());
            let width = diffusion.width();
            if pixels.len() % width != 0 {
                return Err(format!(
                    "{} pixels do not make rows of {width}",
                    pixels.len()
                ));
            }
            Ok(diffusion.rows(&pixels, &self.palette))
        });
        indices
            .map(|indices| PyBytes::new(py, &indices))
            .map_err(PyValueError::new_err)
    }
}

/// Scene XYZ (native-order float32 or float64 triples, `value_bytes` 4 or
/// 8) as `bits`-bit device codes (bytes up to 8 bits, else native-order
/// 16-bit values): through the row-major 3 x 3 matrix `matrix`, gamut
/// mapping with the Y row `luminance`, and each channel's ascending code
/// thresholds (native-order float64, `2**bits - 1` of them).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub fn device_codes<'py>(
    py: Python<'py>,
    xyz: &[u8],
    value_bytes: usize,
    matrix: [f64; 9],
    luminance: [f64; 3],
    gamut: &str,
    highlights: &str,
    thresholds: Vec<Bound<'py, PyBytes>>,
    bits: u32,
) -> PyResult<Bound<'py, PyBytes>> {
    let gamut = match gamut {
        "desaturate" => GamutMethod::Desaturate,
        "clip" => GamutMethod::Clip,
        other => {
            return Err(PyValueError::new_err(format!(
                "gamut method {other:?}: expected desaturate or clip"
            )))
        }
    };
    let highlights = match highlights {
        "desaturate" => HighlightMethod::Desaturate,
        "scale" => HighlightMethod::Scale,
        "clip" => HighlightMethod::Clip,
        other => {
            return Err(PyValueError::new_err(format!(
                "highlight method {other:?}: expected desaturate, scale or clip"
            )))
        }
    };
    if !(1..=16).contains(&bits) {
        return Err(PyValueError::new_err(format!(
            "codes of 1 to 16 bits, not {bits}"
        )));
    }
    let count = (1usize << bits) - 1;
    if thresholds.len() != 3 {
        return Err(PyValueError::new_err(format!(
            "thresholds for 3 channels, not {}",
            thresholds.len()
        )));
    }
    let mut channels = Vec::with_capacity(3);
    for bytes in &thresholds {
        let values = float64s(bytes.as_bytes(), "thresholds")?;
        let search = (values.len() == count)
            .then(|| CodeSearch::new(values))
            .flatten()
            .ok_or_else(|| {
                PyValueError::new_err(format!(
                    "each channel needs {count} ascending code thresholds"
                ))
            })?;
        channels.push(search);
    }
    let channels: [CodeSearch; 3] = channels.try_into().ok().expect("three channels");
    let triple = 3 * value_bytes;
    if !(value_bytes == 4 || value_bytes == 8) || xyz.len() % triple != 0 {
        return Err(PyValueError::new_err(format!(
            "{} bytes are not whole triples of {value_bytes}-byte floats",
            xyz.len()
        )));
    }
    let device = DeviceCodes {
        device_from_xyz: [
            [matrix[0], matrix[1], matrix[2]],
            [matrix[3], matrix[4], matrix[5]],
            [matrix[6], matrix[7], matrix[8]],
        ],
        luminance,
        gamut,
        highlights,
        channels,
    };
    let codes = py.allow_threads(|| {
        let value = |bytes: &[u8]| -> f64 {
            if value_bytes == 4 {
                f64::from(f32::from_ne_bytes(bytes.try_into().expect("4 bytes")))
            } else {
                f64::from_ne_bytes(bytes.try_into().expect("8 bytes"))
            }
        };
        let codes = device.all_codes(xyz.chunks_exact(triple).map(|color| {
            [
                value(&color[..value_bytes]),
                value(&color[value_bytes..2 * value_bytes]),
                value(&color[2 * value_bytes..]),
            ]
        }));
        if bits <= 8 {
            codes.iter().map(|&code| code as u8).collect::<Vec<u8>>()
        } else {
            bytemuck::cast_slice::<u16, u8>(&codes).to_vec()
        }
    });
    Ok(PyBytes::new(py, &codes))
}

/// For each wanted colour (native-order float64 cube-root XYZ triples in
/// `targets`), the code values in [0, 1] nearest it in a device's 3-D table
/// (`size`³ XYZ triples, red slowest, in `table`), searched from the
/// matching triple of `starts`: float64 triples, native order.
#[pyfunction]
pub fn table_inverse<'py>(
    py: Python<'py>,
    size: usize,
    table: &[u8],
    targets: &[u8],
    starts: &[u8],
) -> PyResult<Bound<'py, PyBytes>> {
    let values = float64s(table, "table")?;
    let table = Table::new(size, &values).ok_or_else(|| {
        PyValueError::new_err(format!(
            "a table of side {size} needs {} values, not {}",
            3 * size.pow(3),
            values.len()
        ))
    })?;
    let targets = float64s(targets, "targets")?;
    let starts = float64s(starts, "starts")?;
    if targets.len() % 3 != 0 || starts.len() != targets.len() {
        return Err(PyValueError::new_err(format!(
            "{} target and {} start values are not matching triples",
            targets.len(),
            starts.len()
        )));
    }
    let codes = py.allow_threads(|| {
        let triple = |values: &[f64]| [values[0], values[1], values[2]];
        targets
            .chunks_exact(3)
            .zip(starts.chunks_exact(3))
            .flat_map(|(target, start)| table.inverse(triple(target), triple(start)))
            .flat_map(f64::to_ne_bytes)
            .collect::<Vec<u8>>()
    });
    Ok(PyBytes::new(py, &codes))
}

fn float64s(bytes: &[u8], what: &str) -> PyResult<Vec<f64>> {
    Ok(values_of(bytes, 8, what, "float64 values")?
        .map(|value| f64::from_ne_bytes(value.try_into().expect("8 bytes")))
        .collect())
}
