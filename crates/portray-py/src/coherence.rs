//! `SequenceRenderer`: the core's frame-to-frame coherent renderer of a
//! sequence (portray_core::render::coherence), frame after frame.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, TryLockError};

use portray_core::render::{self as core_render, Frame, RenderControl, RenderError, SpectralInput};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyByteArray, PyDict};

use crate::rendering::{counters_dict, Settings};
use crate::CompiledScene;

/// One frame as Python gives it: the scene, its spectra (as `render`
/// takes them) and its settings.
type FrameArguments<'py> = (
    Bound<'py, CompiledScene>,
    [Vec<f64>; 3],
    Vec<Vec<f64>>,
    Vec<Vec<f64>>,
    Vec<f64>,
    Vec<f64>,
    Settings,
);

/// Renders the frames of a sequence in order, each bit for bit as
/// `render` renders it alone, tracing again only the pixels whose rays may
/// meet something that changed since the frame before.
#[pyclass(module = "portray._core")]
pub struct SequenceRenderer {
    /// Taken while a frame renders (without the interpreter lock); a
    /// second caller meanwhile is refused rather than waiting for it.
    inner: Mutex<core_render::SequenceRenderer>,
    frames: usize,
    next: AtomicUsize,
}

#[pymethods]
impl SequenceRenderer {
    /// `frames`: `(scene, xyz_weights, materials, lights, ambient,
    /// background, settings)` for each frame, in order.
    #[new]
    fn new(py: Python<'_>, frames: Vec<FrameArguments<'_>>) -> PyResult<Self> {
        let mut checked = Vec::with_capacity(frames.len());
        for (scene, xyz_weights, materials, lights, ambient, background, settings) in frames {
            checked.push(Frame {
                scene: scene.get().scene.clone(),
                input: SpectralInput {
                    xyz_weights,
                    materials,
                    lights,
                    ambient,
                    background,
                },
                settings: settings.check(py)?,
            });
        }
        let inner = py
            .allow_threads(|| core_render::SequenceRenderer::new(checked))
            .map_err(|error| PyValueError::new_err(error.to_string()))?;
        Ok(SequenceRenderer {
            frames: inner.frame_count(),
            inner: Mutex::new(inner),
            next: AtomicUsize::new(0),
        })
    }

    /// How many frames the sequence has.
    fn __len__(&self) -> usize {
        self.frames
    }

    /// The index (from 0) of the frame `render_next` renders.
    #[getter]
    fn next_frame(&self) -> usize {
        self.next.load(Ordering::Relaxed)
    }

    /// Renders the next frame: its XYZ as float32 in the machine's byte
    /// order (a bytearray, rows from the top), its work counters, and a dict
    /// of what coherence did (`frame`, `traced_pixels`, `whole`,
    /// `world_reused`).
    fn render_next<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(
        Bound<'py, PyByteArray>,
        Bound<'py, PyDict>,
        Bound<'py, PyDict>,
    )> {
        let mut guard = match self.inner.try_lock() {
            Ok(guard) => guard,
            Err(TryLockError::Poisoned(poisoned)) => poisoned.into_inner(),
            Err(TryLockError::WouldBlock) => {
                return Err(PyRuntimeError::new_err(
                    "the sequence is rendering a frame already",
                ))
            }
        };
        let inner = &mut *guard;
        let control = RenderControl::default();
        let (xyz, report) = py
            .allow_threads(|| {
                inner
                    .render_next(&control)
                    .map(|(xyz, report)| (bytemuck::cast_slice::<f32, u8>(xyz).to_vec(), report))
            })
            .map_err(|error| match error {
                RenderError::Invalid(message) => PyValueError::new_err(message),
                RenderError::Cancelled => PyRuntimeError::new_err("the render was cancelled"),
            })?;
        self.next.store(inner.next_frame(), Ordering::Relaxed);
        drop(guard);
        let buffer = PyByteArray::new(py, &xyz);
        let done = PyDict::new(py);
        done.set_item("frame", report.frame)?;
        done.set_item("traced_pixels", report.traced_pixels)?;
        done.set_item("whole", report.whole)?;
        done.set_item("world_reused", report.world_reused)?;
        Ok((buffer, counters_dict(py, &report.counters)?, done))
    }
}
