use std::fmt::Write;
use std::path::Path;

use super::number::format_number;
use super::{FORMAT_VERSION, MAGIC};
use crate::geometry::{Affine3, Bounds3, Vector3};
use crate::paths::written_path;
use crate::scene::model::{Color, CsgNode, LightKind, Scene};

/// Writes `scene` as `.csd` text. Paths of the sources are written relative
/// to `directory`, the folder the `.csd` will live in.
pub fn write_csd(scene: &Scene, directory: Option<&Path>) -> String {
    let mut out = String::with_capacity(256 + scene.primitive_count() * 420);
    let _ = writeln!(out, "V {MAGIC} {FORMAT_VERSION}");
    let _ = writeln!(
        out,
        "# compiled scene description; docs/csd-format.md describes every line"
    );
    if let Some(source) = &scene.source {
        let _ = writeln!(out, "S {}", written_path(directory, source));
    }
    for include in &scene.includes {
        let _ = writeln!(out, "I {}", written_path(directory, include));
    }

    // Global information.
    let camera = &scene.camera;
    out.push('C');
    push_vector(&mut out, camera.position);
    push_vector(&mut out, camera.target);
    push_numbers(&mut out, &[camera.focal_length]);
    out.push('\n');
    out.push('A');
    push_numbers(&mut out, &[scene.ambient.intensity]);
    push_color(&mut out, scene.ambient.color);
    out.push('\n');
    out.push('B');
    push_color(&mut out, scene.background);
    out.push('\n');
    if let Some(fog) = scene.fog {
        out.push('F');
        push_numbers(&mut out, &[fog.distance]);
        out.push('\n');
    }

    // Lights.
    for light in &scene.lights {
        let kind = match light.kind {
            LightKind::Point => "point",
            LightKind::Beam { .. } => "beam",
            LightKind::Spot { .. } => "spot",
        };
        let _ = write!(out, "L {kind} {}", u8::from(light.fill));
        push_numbers(&mut out, &[light.intensity]);
        push_color(&mut out, light.color);
        push_vector(&mut out, light.position);
        match light.kind {
            LightKind::Point => {}
            LightKind::Beam { toward } => push_vector(&mut out, toward),
            LightKind::Spot {
                toward,
                concentration,
                angle_degrees,
            } => {
                push_vector(&mut out, toward);
                push_numbers(&mut out, &[concentration, angle_degrees]);
            }
        }
        out.push('\n');
    }

    // Materials, numbered from 0 in order.
    for material in &scene.materials {
        let kind = if material.transparency.is_some() {
            "transparent"
        } else {
            "opaque"
        };
        let _ = write!(out, "M {kind}");
        push_numbers(
            &mut out,
            &[material.specular, material.diffuse, material.roughness],
        );
        let _ = write!(out, " {}", u8::from(material.pure));
        push_color(&mut out, material.color);
        if let Some(transparency) = material.transparency {
            push_numbers(
                &mut out,
                &[transparency.half_distance, transparency.refractive_index],
            );
        }
        out.push('\n');
    }

    // Objects: each CSG tree in postfix, closed by its `O` line.
    for object in &scene.objects {
        push_node(&mut out, object);
        out.push('O');
        push_bounds(&mut out, &object.bounds());
        out.push('\n');
    }
    out
}

fn push_node(out: &mut String, node: &CsgNode) {
    match node {
        CsgNode::Leaf(primitive) => {
            let _ = write!(out, "P {} {}", primitive.shape.name(), primitive.material);
            push_affine(out, &primitive.world_from_object);
            push_affine(out, &primitive.object_from_world);
            push_bounds(out, &primitive.bounds);
            out.push('\n');
        }
        CsgNode::Branch {
            operator,
            left,
            right,
            bounds,
        } => {
            push_node(out, left);
            push_node(out, right);
            out.push(operator.symbol());
            push_bounds(out, bounds);
            out.push('\n');
        }
    }
}

fn push_numbers(out: &mut String, values: &[f64]) {
    for value in values {
        out.push(' ');
        out.push_str(&format_number(*value));
    }
}

fn push_vector(out: &mut String, vector: Vector3) {
    push_numbers(out, &vector.to_array());
}

fn push_color(out: &mut String, color: Color) {
    push_numbers(out, &color.to_array());
}

fn push_affine(out: &mut String, transform: &Affine3) {
    push_numbers(out, &transform.to_row_major());
}

fn push_bounds(out: &mut String, bounds: &Bounds3) {
    push_numbers(out, &bounds.to_array());
}
