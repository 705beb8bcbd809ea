//! The resolved scene as plain Python values: dicts, lists, tuples, floats.

use portray_core::geometry::{Affine3, Bounds3, Vector3};
use portray_core::scene::{Color, CsgNode, LightKind, Scene};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

fn vector(value: Vector3) -> (f64, f64, f64) {
    (value.x, value.y, value.z)
}

fn color(value: Color) -> (f64, f64, f64) {
    (value.red, value.green, value.blue)
}

fn affine(value: &Affine3) -> Vec<f64> {
    value.to_row_major().to_vec()
}

fn bounds(value: &Bounds3) -> Option<Vec<f64>> {
    (!value.is_empty()).then(|| value.to_array().to_vec())
}

pub fn scene_to_dict<'py>(py: Python<'py>, scene: &Scene) -> PyResult<Bound<'py, PyDict>> {
    let result = summary_to_dict(py, scene)?;
    let objects = PyList::empty(py);
    for object in &scene.objects {
        objects.append(node_to_dict(py, object)?)?;
    }
    result.set_item("objects", objects)?;
    Ok(result)
}

/// [`scene_to_dict`] without `objects`: what does not grow with the
/// primitives (a million of them would be millions of Python values).
pub fn summary_to_dict<'py>(py: Python<'py>, scene: &Scene) -> PyResult<Bound<'py, PyDict>> {
    let result = PyDict::new(py);
    let camera = PyDict::new(py);
    camera.set_item("position", vector(scene.camera.position))?;
    camera.set_item("target", vector(scene.camera.target))?;
    camera.set_item("focal_length", scene.camera.focal_length)?;
    let lens = match scene.camera.lens {
        Some(lens) => {
            let item = PyDict::new(py);
            item.set_item("f_number", lens.f_number)?;
            item.set_item("focus", vector(lens.focus))?;
            Some(item)
        }
        None => None,
    };
    camera.set_item("lens", lens)?;
    result.set_item("camera", camera)?;

    let ambient = PyDict::new(py);
    ambient.set_item("intensity", scene.ambient.intensity)?;
    ambient.set_item("color", color(scene.ambient.color))?;
    result.set_item("ambient", ambient)?;
    result.set_item("background", color(scene.background))?;
    result.set_item("fog", scene.fog.map(|fog| fog.distance))?;

    let lights = PyList::empty(py);
    for light in &scene.lights {
        let item = PyDict::new(py);
        let (kind, toward, concentration, angle) = match light.kind {
            LightKind::Point => ("point", None, None, None),
            LightKind::Sphere { .. } => ("sphere", None, None, None),
            LightKind::Rectangle { toward, .. } => ("rectangle", Some(vector(toward)), None, None),
            LightKind::Beam { toward } => ("beam", Some(vector(toward)), None, None),
            LightKind::Spot {
                toward,
                concentration,
                angle_degrees,
            } => (
                "spot",
                Some(vector(toward)),
                Some(concentration),
                Some(angle_degrees),
            ),
        };
        item.set_item("kind", kind)?;
        item.set_item("fill", light.fill)?;
        item.set_item("intensity", light.intensity)?;
        item.set_item("color", color(light.color))?;
        item.set_item("position", vector(light.position))?;
        item.set_item("toward", toward)?;
        item.set_item("concentration", concentration)?;
        item.set_item("angle", angle)?;
        let (radius, width, height) = match light.kind {
            LightKind::Sphere { radius } => (Some(radius), None, None),
            LightKind::Rectangle { width, height, .. } => (None, Some(width), Some(height)),
            _ => (None, None, None),
        };
        item.set_item("radius", radius)?;
        item.set_item("width", width)?;
        item.set_item("height", height)?;
        lights.append(item)?;
    }
    result.set_item("lights", lights)?;

    let materials = PyList::empty(py);
    for material in &scene.materials {
        let item = PyDict::new(py);
        item.set_item("specular", material.specular)?;
        item.set_item("diffuse", material.diffuse)?;
        item.set_item("roughness", material.roughness)?;
        item.set_item("pure", material.pure)?;
        item.set_item("color", color(material.color))?;
        let transparency = material
            .transparency
            .map(|t| (t.half_distance, t.refractive_index));
        item.set_item("transparency", transparency)?;
        item.set_item("glossy", material.glossy)?;
        materials.append(item)?;
    }
    result.set_item("materials", materials)?;
    result.set_item(
        "source",
        scene
            .source
            .as_ref()
            .map(|path| path.to_string_lossy().into_owned()),
    )?;
    let includes: Vec<String> = scene
        .includes
        .iter()
        .map(|path| path.to_string_lossy().into_owned())
        .collect();
    result.set_item("includes", includes)?;
    Ok(result)
}

fn node_to_dict<'py>(py: Python<'py>, node: &CsgNode) -> PyResult<Bound<'py, PyDict>> {
    let item = PyDict::new(py);
    match node {
        CsgNode::Leaf(primitive) => {
            item.set_item("shape", primitive.shape.name())?;
            item.set_item("material", primitive.material)?;
            item.set_item("world_from_object", affine(&primitive.world_from_object))?;
            item.set_item("object_from_world", affine(&primitive.object_from_world))?;
            item.set_item("bounds", bounds(&primitive.bounds))?;
        }
        CsgNode::Branch {
            operator,
            left,
            right,
            bounds: node_bounds,
        } => {
            item.set_item("operator", operator.symbol().to_string())?;
            item.set_item("left", node_to_dict(py, left)?)?;
            item.set_item("right", node_to_dict(py, right)?)?;
            item.set_item("bounds", bounds(node_bounds))?;
        }
    }
    Ok(item)
}

pub fn colors_to_dict<'py>(py: Python<'py>, scene: &Scene) -> PyResult<Bound<'py, PyDict>> {
    let result = PyDict::new(py);
    let materials: Vec<(f64, f64, f64)> = scene
        .materials
        .iter()
        .map(|material| color(material.color))
        .collect();
    let lights: Vec<(f64, f64, f64)> = scene
        .lights
        .iter()
        .map(|light| color(light.color))
        .collect();
    result.set_item("materials", materials)?;
    result.set_item("lights", lights)?;
    result.set_item("ambient", color(scene.ambient.color))?;
    result.set_item("background", color(scene.background))?;
    Ok(result)
}
