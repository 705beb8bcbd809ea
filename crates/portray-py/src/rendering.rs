//! `render`: runs the core renderer into a bytearray on a worker thread
//! while this thread, holding the interpreter lock only briefly, reports
//! progress and watches for Ctrl-C, which cancels the render within a
//! tile's time.

use std::sync::{Condvar, Mutex};
use std::time::Duration;

use portray_core::render::{
    self as core_render, Blur, Counters, RenderControl, RenderError, RenderSettings,
    SettingsRequest, SpectralInput, Stillness, TimeSlice,
};
use portray_core::scene::Sequence;
use pyo3::exceptions::{PyKeyboardInterrupt, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyByteArray, PyDict};

use crate::{errors, CompiledScene};

/// `portray.RenderSettings` as the core asks for it, read from its
/// attributes.
#[derive(FromPyObject)]
pub struct Settings {
    #[pyo3(attribute)]
    width: i64,
    #[pyo3(attribute)]
    height: i64,
    #[pyo3(attribute("bands"), from_py_with = "band_count")]
    bands: usize,
    #[pyo3(attribute)]
    aa_threshold: Option<f64>,
    #[pyo3(attribute)]
    aa_depth: i64,
    #[pyo3(attribute)]
    max_depth: i64,
    #[pyo3(attribute)]
    depth_threshold: f64,
    #[pyo3(attribute)]
    threads: i64,
    #[pyo3(attribute)]
    tile_size: i64,
    #[pyo3(attribute)]
    region: Option<(i64, i64, i64, i64)>,
    #[pyo3(attribute)]
    without: Vec<String>,
    #[pyo3(attribute)]
    spp: i64,
    #[pyo3(attribute)]
    spp_error: Option<f64>,
    #[pyo3(attribute)]
    time_samples: Option<i64>,
    spp_lab_error: Option<f64>,
    #[pyo3(attribute)]
    light_samples: i64,
}

fn band_count(layout: &Bound<'_, PyAny>) -> PyResult<usize> {
    layout.getattr("count")?.extract()
}

impl Settings {
    /// The core's settings, or `SettingsError` (the one check of them:
    /// `SettingsRequest::check`).
    pub(crate) fn check(self, py: Python<'_>) -> PyResult<RenderSettings> {
        let request = SettingsRequest {
            width: self.width,
            height: self.height,
            bands: self.bands,
            aa_threshold: self.aa_threshold,
            aa_depth: self.aa_depth,
            max_depth: self.max_depth,
            depth_threshold: self.depth_threshold,
            threads: self.threads,
            tile_size: self.tile_size,
            region: self.region,
            without: self.without,
            spp: self.spp,
            spp_error: self.spp_error,
            time_samples: self.time_samples,
            spp_lab_error: self.spp_lab_error,
            light_samples: self.light_samples,
        };
        request
            .check()
            .map_err(|error| errors::settings_error(py, &error))
    }
}

/// Checks `portray.RenderSettings` (from its `__post_init__`); raises
/// `SettingsError`.
#[pyfunction]
pub fn check_settings(py: Python<'_>, settings: Settings) -> PyResult<()> {
    settings.check(py).map(|_| ())
}

/// Renders `scene`; returns the XYZ image as float32 in the machine's byte order (a bytearray)
/// (rows from the top, X Y Z per pixel) and a dict of work counters.
#[pyfunction]
#[pyo3(signature = (
    scene, *, xyz_weights, materials, lights, ambient, background, settings, progress=None,
))]
#[allow(clippy::too_many_arguments)]
pub fn render<'py>(
    py: Python<'py>,
    scene: &Bound<'py, CompiledScene>,
    xyz_weights: [Vec<f64>; 3],
    materials: Vec<Vec<f64>>,
    lights: Vec<Vec<f64>>,
    ambient: Vec<f64>,
    background: Vec<f64>,
    settings: Settings,
    progress: Option<PyObject>,
) -> PyResult<(Bound<'py, PyByteArray>, Bound<'py, PyDict>)> {
    let input = SpectralInput {
        xyz_weights,
        materials,
        lights,
        ambient,
        background,
    };
    let settings = settings.check(py)?;
    let compiled = scene.get();
    core_render::validate(&compiled.scene, &input, &settings)
        .map_err(|error| PyValueError::new_err(error.to_string()))?;
    let region = settings.region();
    let values = region.width as usize * region.height as usize * 3;
    let control = RenderControl::default();
    let mut counters = Counters::default();
    // Rendered straight into the bytearray (writable, so numpy takes it
    // without a copy), four bytes a value in the machine's byte order: no
    // image of the core's own to allocate and copy. Nothing else holds the
    // bytearray while it is filled without the interpreter lock.
    let buffer = PyByteArray::new_with(py, values * 4, |bytes| {
        counters = render_into_bytes(py, bytes, &control, &progress, |xyz| {
            core_render::render_into(
                || compiled.world(),
                &compiled.scene,
                &input,
                &settings,
                &control,
                xyz,
            )
        })?;
        Ok(())
    })?;
    report_done(py, &control, &progress)?;
    Ok((buffer, counters_dict(py, &counters)?))
}

/// Tells `progress` that every tile is done.
fn report_done(
    py: Python<'_>,
    control: &RenderControl,
    progress: &Option<PyObject>,
) -> PyResult<()> {
    if let Some(callback) = progress {
        let total = control
            .tiles_total
            .load(std::sync::atomic::Ordering::Relaxed);
        callback.call1(py, (total, total))?;
    }
    Ok(())
}

/// Renders `xyz` (float32 in the machine's byte order, as a byte slice)
/// with `render`, watched by [`render_watched`]: straight into the bytes
/// when they are aligned for float32, as a bytearray's are.
fn render_into_bytes(
    py: Python<'_>,
    bytes: &mut [u8],
    control: &RenderControl,
    progress: &Option<PyObject>,
    render: impl FnOnce(&mut [f32]) -> Result<Counters, RenderError> + Send,
) -> PyResult<Counters> {
    match bytemuck::try_cast_slice_mut::<u8, f32>(bytes) {
        Ok(xyz) => render_watched(py, control, progress, || render(xyz)),
        // A bytearray is allocated with an alignment for any value, but
        // if not: render apart and copy.
        Err(_) => {
            let mut xyz = vec![0.0f32; bytes.len() / 4];
            let counters = render_watched(py, control, progress, || render(&mut xyz))?;
            for (chunk, value) in bytes.chunks_exact_mut(4).zip(&xyz) {
                chunk.copy_from_slice(&value.to_ne_bytes());
            }
            Ok(counters)
        }
    }
}

/// Renders a frame from its time slices (`portray.motion`): `scenes` in
/// time order, and for each its spectra (`materials[k]`, `lights[k]`,
/// `ambient[k]`, `background[k]` the slice's); the same as [`render`] of
/// the one scene when there is one. Returns what [`render`] returns.
#[pyfunction]
#[pyo3(signature = (
    scenes, *, xyz_weights, materials, lights, ambient, background, settings, progress=None,
))]
#[allow(clippy::too_many_arguments)]
pub fn render_slices<'py>(
    py: Python<'py>,
    scenes: Vec<Bound<'py, CompiledScene>>,
    xyz_weights: [Vec<f64>; 3],
    materials: Vec<Vec<Vec<f64>>>,
    lights: Vec<Vec<Vec<f64>>>,
    ambient: Vec<Vec<f64>>,
    background: Vec<Vec<f64>>,
    settings: Settings,
    progress: Option<PyObject>,
) -> PyResult<(Bound<'py, PyByteArray>, Bound<'py, PyDict>)> {
    let count = scenes.len();
    if [
        materials.len(),
        lights.len(),
        ambient.len(),
        background.len(),
    ] != [count; 4]
    {
        return Err(PyValueError::new_err(
            "each time slice needs its materials, lights, ambient and background spectra",
        ));
    }
    let inputs: Vec<SpectralInput> = materials
        .into_iter()
        .zip(lights)
        .zip(ambient)
        .zip(background)
        .map(
            |(((materials, lights), ambient), background)| SpectralInput {
                xyz_weights: xyz_weights.clone(),
                materials,
                lights,
                ambient,
                background,
            },
        )
        .collect();
    let settings = settings.check(py)?;
    let compiled: Vec<&CompiledScene> = scenes.iter().map(|scene| scene.get()).collect();
    for (scene, input) in compiled.iter().zip(&inputs) {
        core_render::validate(&scene.scene, input, &settings)
            .map_err(|error| PyValueError::new_err(error.to_string()))?;
    }
    let slices: Vec<TimeSlice<'_>> = compiled
        .iter()
        .zip(&inputs)
        .map(|(scene, input)| TimeSlice {
            scene: &scene.scene,
            input,
        })
        .collect();
    let region = settings.region();
    let values = region.width as usize * region.height as usize * 3;
    let control = RenderControl::default();
    let mut counters = Counters::default();
    let buffer = PyByteArray::new_with(py, values * 4, |bytes| {
        counters = render_into_bytes(py, bytes, &control, &progress, |xyz| {
            core_render::render_slices_into(
                |slice| compiled[slice].world(),
                &slices,
                &settings,
                &control,
                xyz,
            )
        })?;
        Ok(())
    })?;
    report_done(py, &control, &progress)?;
    Ok((buffer, counters_dict(py, &counters)?))
}

/// A sequence as Python passes and takes it: (frames, rate, shutter degrees).
type SequenceTuple = (u32, f64, f64);

/// Frame `frame` of the scene file at `path` as `count` time slices
/// (`portray.motion.frame_slices`): the compiled scenes, their times, the
/// sequence, when the shutter opens and for how long, whether the scene is
/// animated, and why there is one slice (`None`: it is blurred).
#[pyfunction]
#[pyo3(signature = (path, display, frame, count, sequence=None))]
#[allow(clippy::type_complexity)]
pub fn compile_frame_slices(
    py: Python<'_>,
    path: std::path::PathBuf,
    display: String,
    frame: u32,
    count: u32,
    sequence: Option<SequenceTuple>,
) -> PyResult<(
    Vec<CompiledScene>,
    Vec<f64>,
    SequenceTuple,
    f64,
    f64,
    bool,
    Option<&'static str>,
)> {
    let sequence = sequence.map(|(frames, rate, shutter_degrees)| Sequence {
        frames,
        rate,
        shutter_degrees,
    });
    let result =
        py.allow_threads(|| core_render::frame_slices(&path, &display, frame, sequence, count));
    let slices = result.map_err(|error| errors::scene_error(py, &error))?;
    let why = match slices.blur {
        Blur::On => None,
        Blur::Off(Stillness::Static) => Some("static"),
        Blur::Off(Stillness::ClosedShutter) => Some("closed shutter"),
        Blur::Off(Stillness::OneSample) => Some("one time sample"),
        Blur::Off(Stillness::Still) => Some("still"),
    };
    let sequence = slices.sequence;
    Ok((
        slices.scenes.into_iter().map(CompiledScene::new).collect(),
        slices.times,
        (sequence.frames, sequence.rate, sequence.shutter_degrees),
        slices.opening,
        slices.exposure,
        slices.animated,
        why,
    ))
}

/// The render's work counters as a dict, by name.
pub(crate) fn counters_dict<'py>(py: Python<'py>, c: &Counters) -> PyResult<Bound<'py, PyDict>> {
    let counters = PyDict::new(py);
    for (name, value) in [
        ("primary_rays", c.primary_rays),
        ("reflection_rays", c.reflection_rays),
        ("refraction_rays", c.refraction_rays),
        ("shadow_rays", c.shadow_rays),
        ("depth_culled", c.depth_culled),
        ("refined_pixels", c.refined_pixels),
        ("shadows_culled", c.shadows_culled),
        ("lights_behind", c.lights_behind),
        ("lights_outside_cone", c.lights_outside_cone),
        ("fill_unshadowed", c.fill_unshadowed),
        ("convex_skipped", c.convex_skipped),
        ("light_buffered", c.light_buffered),
        ("camera_buffered", c.camera_buffered),
        ("boxes_tested", c.boxes_tested),
        ("boxes_missed", c.boxes_missed),
        ("objects_tested", c.objects_tested),
        ("non_finite_samples", c.non_finite_samples),
        ("saturated_samples", c.saturated_samples),
        ("distributed_pixels", c.distributed_pixels),
        ("stopped_early", c.stopped_early),
        ("light_samples", c.light_samples),
        ("lobe_samples", c.lobe_samples),
    ] {
        counters.set_item(name, value)?;
    }
    Ok(counters)
}

/// Runs the render on a worker thread while this one, holding the
/// interpreter lock only briefly, reports progress and watches for Ctrl-C,
/// which cancels the render within a tile's time.
fn render_watched(
    py: Python<'_>,
    control: &RenderControl,
    progress: &Option<PyObject>,
    render: impl FnOnce() -> Result<Counters, RenderError> + Send,
) -> PyResult<Counters> {
    // The worker says when it is done, so that the end of a render is seen
    // at once without this thread waking to poll meanwhile (on two cores, a
    // thousand wake-ups a second take from the render).
    let finished = Finished::default();
    std::thread::scope(|scope| {
        let worker = scope.spawn(|| {
            // Said on the way out, a panic included.
            let _finished = finished.on_drop();
            render()
        });
        let stop = |error: PyErr| {
            control
                .cancel
                .store(true, std::sync::atomic::Ordering::Relaxed);
            error
        };
        loop {
            // Report progress and look for Ctrl-C every 100 ms.
            if py.allow_threads(|| finished.wait(Duration::from_millis(100))) {
                break;
            }
            // Cancel first, then wait: the worker stops within a tile.
            if let Err(error) = py.check_signals() {
                let error = stop(error);
                let _ = py.allow_threads(|| worker.join());
                return Err(error);
            }
            if let Some(callback) = progress {
                let done = control
                    .tiles_done
                    .load(std::sync::atomic::Ordering::Relaxed);
                let total = control
                    .tiles_total
                    .load(std::sync::atomic::Ordering::Relaxed);
                if let Err(error) = callback.call1(py, (done, total)) {
                    let error = stop(error);
                    let _ = py.allow_threads(|| worker.join());
                    return Err(error);
                }
            }
        }
        match py.allow_threads(|| worker.join()) {
            Ok(Ok(counters)) => Ok(counters),
            Ok(Err(RenderError::Cancelled)) => {
                Err(PyKeyboardInterrupt::new_err("render cancelled"))
            }
            Ok(Err(RenderError::Invalid(message))) => Err(PyValueError::new_err(message)),
            Err(_) => Err(pyo3::exceptions::PyRuntimeError::new_err(
                "the renderer panicked",
            )),
        }
    })
}

/// Whether the render's worker has finished, and a signal for the moment it
/// does.
#[derive(Default)]
struct Finished {
    flag: Mutex<bool>,
    signal: Condvar,
}

/// Sets [`Finished`] when dropped.
struct FinishedOnDrop<'a>(&'a Finished);

impl Finished {
    fn on_drop(&self) -> FinishedOnDrop<'_> {
        FinishedOnDrop(self)
    }

    /// Waits up to `timeout` for the worker; says whether it has finished.
    fn wait(&self, timeout: Duration) -> bool {
        let flag = self
            .flag
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        let (flag, _) = self
            .signal
            .wait_timeout_while(flag, timeout, |finished| !*finished)
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        *flag
    }
}

impl Drop for FinishedOnDrop<'_> {
    fn drop(&mut self) {
        *self
            .0
            .flag
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner()) = true;
        self.0.signal.notify_all();
    }
}
