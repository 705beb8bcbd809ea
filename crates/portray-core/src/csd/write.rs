use std::io::{self, Write};
use std::path::Path;

use rayon::prelude::*;

use super::number::push_number;
use super::{FORMAT_VERSION, MAGIC};
use crate::geometry::{Affine3, Bounds3, Vector3};
use crate::paths::written_path;
use crate::scene::model::{Color, CsgNode, LightKind, Scene};

/// Objects formatted together by one task: large enough that the tasks'
/// overhead vanishes, small enough that the threads share the work.
const OBJECTS_A_TASK: usize = 2048;
/// Tasks formatted before their text is written out, so that the text
/// in memory at once stays near a few tens of megabytes however large the
/// scene (the whole text of a million primitives is 289 MB).
const TASKS_A_ROUND: usize = 32;

/// Writes `scene` as `.csd` text. Paths of the sources are written relative
/// to `directory`, the folder the `.csd` will live in.
///
/// The text is the same as [`write_csd_to`] writes.
pub fn write_csd(scene: &Scene, directory: Option<&Path>) -> String {
    let mut out = Vec::with_capacity(256 + scene.primitive_count() * 300);
    // Writing to a `Vec` cannot fail.
    let _ = write_csd_to(scene, directory, &mut out);
    // Only ASCII and the source paths (themselves `&str`) are written.
    String::from_utf8(out).unwrap_or_else(|error| String::from_utf8_lossy(error.as_bytes()).into())
}

/// Writes `scene` as `.csd` text to `writer` (unbuffered writes are fine:
/// the text goes out in blocks of megabytes) and gives the number of bytes
/// written. The objects are formatted on every thread of the pool, in
/// order; formatting numbers is most of the time a large scene takes.
///
/// # Errors
/// What `writer` fails with; what was written before stays written.
pub fn write_csd_to<W: Write>(
    scene: &Scene,
    directory: Option<&Path>,
    writer: &mut W,
) -> io::Result<u64> {
    let mut out: Vec<u8> = Vec::with_capacity(4096);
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
    out.push(b'C');
    push_vector(&mut out, camera.position);
    push_vector(&mut out, camera.target);
    push_numbers(&mut out, &[camera.focal_length]);
    out.push(b'\n');
    if let Some(lens) = camera.lens {
        out.push(b'K');
        push_numbers(&mut out, &[lens.f_number]);
        push_vector(&mut out, lens.focus);
        out.push(b'\n');
    }
    out.push(b'A');
    push_numbers(&mut out, &[scene.ambient.intensity]);
    push_color(&mut out, scene.ambient.color);
    out.push(b'\n');
    out.push(b'B');
    push_color(&mut out, scene.background);
    out.push(b'\n');
    if let Some(fog) = scene.fog {
        out.push(b'F');
        push_numbers(&mut out, &[fog.distance]);
        out.push(b'\n');
    }

    // Lights.
    for light in &scene.lights {
        let kind = match light.kind {
            LightKind::Point => "point",
            LightKind::Beam { .. } => "beam",
            LightKind::Spot { .. } => "spot",
            LightKind::Sphere { .. } => "sphere",
            LightKind::Rectangle { .. } => "rectangle",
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
            LightKind::Sphere { radius } => push_numbers(&mut out, &[radius]),
            LightKind::Rectangle {
                toward,
                width,
                height,
            } => {
                push_vector(&mut out, toward);
                push_numbers(&mut out, &[width, height]);
            }
        }
        out.push(b'\n');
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
        // The GLOSSY flag only when it is 1, so that every file of a scene
        // without glossy surfaces stays as it was.
        if material.glossy {
            out.extend_from_slice(b" 1");
        }
        out.push(b'\n');
    }

    writer.write_all(&out)?;
    let mut written = out.len() as u64;

    // Objects: each CSG tree in postfix, closed by its `O` line.
    for round in scene.objects.chunks(OBJECTS_A_TASK * TASKS_A_ROUND) {
        let texts: Vec<Vec<u8>> = round
            .par_chunks(OBJECTS_A_TASK)
            .map(|objects| {
                let mut text = Vec::with_capacity(objects.len() * 320);
                for object in objects {
                    push_node(&mut text, object);
                    text.push(b'O');
                    push_bounds(&mut text, &object.bounds());
                    text.push(b'\n');
                }
                text
            })
            .collect();
        for text in &texts {
            writer.write_all(text)?;
            written += text.len() as u64;
        }
    }
    writer.flush()?;
    Ok(written)
}

fn push_node(out: &mut Vec<u8>, node: &CsgNode) {
    match node {
        CsgNode::Leaf(primitive) => {
            let _ = write!(out, "P {} {}", primitive.shape.name(), primitive.material);
            push_affine(out, &primitive.world_from_object);
            push_affine(out, &primitive.object_from_world);
            push_bounds(out, &primitive.bounds);
            out.push(b'\n');
        }
        CsgNode::Branch {
            operator,
            left,
            right,
            bounds,
        } => {
            push_node(out, left);
            push_node(out, right);
            let mut symbol = [0; 4];
            out.extend_from_slice(operator.symbol().encode_utf8(&mut symbol).as_bytes());
            push_bounds(out, bounds);
            out.push(b'\n');
        }
    }
}

fn push_numbers(out: &mut Vec<u8>, values: &[f64]) {
    for value in values {
        out.push(b' ');
        push_number(out, *value);
    }
}

fn push_vector(out: &mut Vec<u8>, vector: Vector3) {
    push_numbers(out, &vector.to_array());
}

fn push_color(out: &mut Vec<u8>, color: Color) {
    push_numbers(out, &color.to_array());
}

fn push_affine(out: &mut Vec<u8>, transform: &Affine3) {
    push_numbers(out, &transform.to_row_major());
}

fn push_bounds(out: &mut Vec<u8>, bounds: &Bounds3) {
    push_numbers(out, &bounds.to_array());
}
