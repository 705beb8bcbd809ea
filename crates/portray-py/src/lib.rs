//! `portray._core`: the only place where Rust meets Python. It converts
//! arguments and results, releases the interpreter lock around long work
//! and maps core errors to the Python exceptions of `portray.errors`; the
//! computing itself stays in `portray-core`.
#![forbid(unsafe_code)]

mod convert;
mod errors;
mod images;
mod rendering;

use std::path::{Path, PathBuf};

use portray_core::csd;
use portray_core::render;
use portray_core::scene::{self, Scene};
use pyo3::exceptions::PyUnicodeDecodeError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

/// A compiled scene held in Rust; Python sees it through `to_dict` and
/// `to_csd`, and later the renderer takes it without copying.
#[pyclass(frozen, module = "portray._core")]
pub struct CompiledScene {
    pub scene: Scene,
    /// The renderer's world, built at the first render and kept, so that
    /// rendering the scene part by part builds it once.
    pub world: std::sync::OnceLock<render::World>,
}

impl CompiledScene {
    pub fn new(scene: Scene) -> CompiledScene {
        CompiledScene {
            scene,
            world: std::sync::OnceLock::new(),
        }
    }

    pub fn world(&self) -> &render::World {
        self.world.get_or_init(|| render::World::new(&self.scene))
    }
}

#[pymethods]
impl CompiledScene {
    /// The scene as plain Python values (see `portray.scene.model`).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        convert::scene_to_dict(py, &self.scene)
    }

    /// `to_dict` without its `objects`: the camera, lights, materials and
    /// the rest that do not grow with the primitives, for `portray plan`
    /// and `render --explain`.
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        convert::summary_to_dict(py, &self.scene)
    }

    /// The `.csd` text, with source paths relative to `directory`.
    #[pyo3(signature = (directory=None))]
    fn to_csd(&self, py: Python<'_>, directory: Option<PathBuf>) -> String {
        py.allow_threads(|| csd::write_csd(&self.scene, directory.as_deref()))
    }

    /// The binary `.csd`, with source paths relative to `directory`.
    #[pyo3(signature = (directory=None))]
    fn to_csd_binary<'py>(
        &self,
        py: Python<'py>,
        directory: Option<PathBuf>,
    ) -> Bound<'py, PyBytes> {
        let bytes = py.allow_threads(|| csd::write_binary_csd(&self.scene, directory.as_deref()));
        PyBytes::new(py, &bytes)
    }

    /// Writes the `.csd` to the file at `path` (created, or emptied), as
    /// text or (`binary`) in the binary form, with source paths relative
    /// to `directory`, and gives the number of bytes written; the file's
    /// bytes are never all in memory (a large scene's text is hundreds of
    /// megabytes). `portray.compiler` gives it the atomic writer's
    /// temporary. Failing to write raises `OSError` with its errno.
    #[pyo3(signature = (path, directory=None, binary=false))]
    fn write_csd(
        &self,
        py: Python<'_>,
        path: PathBuf,
        directory: Option<PathBuf>,
        binary: bool,
    ) -> PyResult<u64> {
        py.allow_threads(|| {
            let mut file = std::fs::File::create(&path)?;
            if binary {
                // The binary writer's blocks are small: a buffer gathers them.
                let mut buffered = std::io::BufWriter::with_capacity(1 << 22, file);
                csd::write_binary_csd_to(&self.scene, directory.as_deref(), &mut buffered)
            } else {
                csd::write_csd_to(&self.scene, directory.as_deref(), &mut file)
            }
        })
        .map_err(|error| errors::os_error(py, &error))
    }

    #[getter]
    fn primitive_count(&self) -> usize {
        self.scene.primitive_count()
    }

    #[getter]
    fn object_count(&self) -> usize {
        self.scene.objects.len()
    }

    /// The colours the spectra are made from: linear RGB of each material,
    /// each light, the ambient light and the background.
    fn colors<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        convert::colors_to_dict(py, &self.scene)
    }

    /// The same scene moved by a similarity transform, camera and lights
    /// with it (see `Scene::transformed`); for invariance tests.
    #[pyo3(signature = (scale=1.0, rotate=(0.0, 0.0, 0.0), translate=(0.0, 0.0, 0.0)))]
    fn transformed(
        &self,
        scale: f64,
        rotate: (f64, f64, f64),
        translate: (f64, f64, f64),
    ) -> PyResult<CompiledScene> {
        let rotation = portray_core::geometry::Vector3::new(rotate.0, rotate.1, rotate.2);
        let translation =
            portray_core::geometry::Vector3::new(translate.0, translate.1, translate.2);
        if !(scale > 0.0 && scale.is_finite()) {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "the scale must be positive and finite, not {scale}"
            )));
        }
        self.scene
            .transformed(scale, rotation, translation)
            .map(CompiledScene::new)
            .ok_or_else(|| {
                pyo3::exceptions::PyValueError::new_err(
                    "the transformed scene does not fit in 64-bit floats",
                )
            })
    }

    /// Each object's CSG structure with shape names for leaves.
    fn structures(&self) -> Vec<String> {
        self.scene
            .objects
            .iter()
            .map(|object| object.structure())
            .collect()
    }
}

/// Compiles the scene file at `path`; messages name it `display`.
#[pyfunction]
fn compile_file(py: Python<'_>, path: PathBuf, display: String) -> PyResult<CompiledScene> {
    let result = py.allow_threads(|| scene::compile_file(&path, &display));
    result
        .map(CompiledScene::new)
        .map_err(|error| errors::scene_error(py, &error))
}

/// Compiles scene text; relative includes start from `directory`.
#[pyfunction]
fn compile_text(
    py: Python<'_>,
    text: String,
    display: String,
    directory: PathBuf,
) -> PyResult<CompiledScene> {
    let result = py.allow_threads(|| scene::compile_text(&text, &display, &directory));
    result
        .map(CompiledScene::new)
        .map_err(|error| errors::scene_error(py, &error))
}

/// Reads a binary `.csd` in memory (not a file: `portray.load` reads
/// files); relative source paths start from `directory`.
#[pyfunction]
#[pyo3(signature = (data, display, directory=None))]
fn read_csd_binary(
    py: Python<'_>,
    data: Vec<u8>,
    display: String,
    directory: Option<PathBuf>,
) -> PyResult<CompiledScene> {
    let result = py.allow_threads(|| {
        csd::read_binary_csd(&data, &display, directory.as_deref().map(Path::new))
    });
    result
        .map(CompiledScene::new)
        .map_err(|error| errors::csd_error(py, &error))
}

/// Reads `.csd` text (not a file: `portray.load` reads files); relative
/// source paths start from `directory`.
#[pyfunction]
#[pyo3(signature = (text, display, directory=None))]
fn read_csd_text(
    py: Python<'_>,
    text: String,
    display: String,
    directory: Option<PathBuf>,
) -> PyResult<CompiledScene> {
    let result =
        py.allow_threads(|| csd::read_csd(&text, &display, directory.as_deref().map(Path::new)));
    result
        .map(CompiledScene::new)
        .map_err(|error| errors::csd_error(py, &error))
}

/// Reads the `.csd` file at `path` (absolute: relative source paths start
/// from its folder), text or binary as its first bytes say, never all in
/// memory (a large scene's file is hundreds of megabytes); messages name
/// it `display`. Failing to
/// open or read it raises `OSError` with its errno and strerror, as
/// Python's own reading would; bytes that are not UTF-8 raise
/// `UnicodeDecodeError`, which `portray.scene.loader` words as a `CsdError`
/// naming the line.
#[pyfunction]
fn read_csd_file(py: Python<'_>, path: PathBuf, display: String) -> PyResult<CompiledScene> {
    let result = py.allow_threads(|| csd::read_csd_file(&path, &display, path.parent()));
    match result {
        Ok(scene) => Ok(CompiledScene::new(scene)),
        Err(csd::CsdFileError::Csd(error)) => Err(errors::csd_error(py, &error)),
        Err(csd::CsdFileError::NotUtf8 { line, byte }) => Err(PyUnicodeDecodeError::new_err((
            "utf-8",
            PyBytes::new(py, &[byte]).unbind(),
            0,
            1,
            format!("the byte 0x{byte:02X} on line {line}"),
        ))),
        Err(csd::CsdFileError::Io(error)) => Err(errors::os_error(py, &error)),
    }
}

#[pymodule]
fn _core(module: &Bound<'_, PyModule>) -> PyResult<()> {
    module.add("__version__", portray_core::VERSION)?;
    module.add("CSD_FORMAT_VERSION", csd::FORMAT_VERSION)?;
    module.add_class::<CompiledScene>()?;
    module.add_class::<images::ErrorDiffusion>()?;
    module.add_function(wrap_pyfunction!(compile_file, module)?)?;
    module.add_function(wrap_pyfunction!(compile_text, module)?)?;
    module.add_function(wrap_pyfunction!(read_csd_text, module)?)?;
    module.add_function(wrap_pyfunction!(read_csd_file, module)?)?;
    module.add_function(wrap_pyfunction!(read_csd_binary, module)?)?;
    module.add(
        "CSD_BINARY_MAGIC",
        PyBytes::new(module.py(), &csd::BINARY_MAGIC),
    )?;
    module.add_function(wrap_pyfunction!(rendering::check_settings, module)?)?;
    module.add_function(wrap_pyfunction!(rendering::render, module)?)?;
    module.add_function(wrap_pyfunction!(images::device_codes, module)?)?;
    module.add_function(wrap_pyfunction!(images::rle_encode, module)?)?;
    module.add_function(wrap_pyfunction!(images::rle_decode, module)?)?;
    module.add_function(wrap_pyfunction!(images::nearest_entries, module)?)?;
    module.add_function(wrap_pyfunction!(images::error_diffusion, module)?)?;
    module.add_function(wrap_pyfunction!(images::table_inverse, module)?)?;
    module.add(
        "MIRROR_ROUGHNESS",
        portray_core::scene::model::SMOOTHEST_ROUGHNESS,
    )?;
    module.add("SHORTCUTS", render::Shortcuts::NAMES.to_vec())?;
    // The core's limits, which the plan's account and the command line's
    // checks name.
    for (name, value) in [
        ("MAX_BANDS", render::MAX_BANDS),
        ("MAX_DEPTH", render::MAX_DEPTH as usize),
        ("MAX_AA_DEPTH", render::MAX_AA_DEPTH as usize),
        ("MAX_THREADS", render::MAX_THREADS),
        ("SCAN_MOST_OBJECTS", render::SCAN_MOST_OBJECTS),
        ("BEAM_BUFFER_MOST_BEAMS", render::BEAM_BUFFER_MOST_BEAMS),
        ("LIGHT_BUFFER_RESOLUTION", render::LIGHT_BUFFER_RESOLUTION),
        (
            "LIGHT_BUFFER_MOST_OBJECTS",
            render::LIGHT_BUFFER_MOST_OBJECTS,
        ),
        ("LIGHT_BUFFER_MOST_LIGHTS", render::LIGHT_BUFFER_MOST_LIGHTS),
    ] {
        module.add(name, value)?;
    }
    Ok(())
}
