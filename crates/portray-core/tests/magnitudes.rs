//! Magnitudes beyond what the tracer represents: seeded scenes and `.csd`
//! files with huge, tiny and overflowing numbers are refused with an error
//! or render a finite image, and never panic or recurse without end
//! (docs/scene-language.md, "Limits").

use std::path::{Path, PathBuf};

use portray_core::csd::{read_csd, write_csd};
use portray_core::render::{render, Counters, RenderControl, RenderSettings};
use portray_core::scene::limits::{
    placement_problem, representable, representable_box, INTENSITY_LIMIT,
};
use portray_core::scene::{compile_file, compile_text, CsgNode, Scene};

mod common;
use common::{flat_input, Random};

/// A tiny render of `scene`, which must be finite, and every sample of
/// it finite in the tracer's own 64-bit arithmetic.
fn finite_render(scene: &Scene, what: &str) -> (Vec<f32>, Counters) {
    let settings = RenderSettings {
        width: 6,
        height: 4,
        antialiasing: None,
        threads: 1,
        ..RenderSettings::default()
    };
    let image = render(
        scene,
        &flat_input(scene),
        &settings,
        &RenderControl::default(),
    )
    .unwrap_or_else(|error| panic!("{what}: {error}"));
    assert!(
        image.xyz.iter().all(|value| value.is_finite()),
        "{what}: {:?}",
        image.xyz
    );
    assert_eq!(image.counters.non_finite_samples, 0, "{what}");
    (image.xyz, image.counters)
}

/// Every primitive of an accepted scene is within the limits.
fn assert_within_limits(scene: &Scene, what: &str) {
    fn walk(node: &CsgNode, what: &str) {
        assert!(
            representable_box(&node.bounds()),
            "{what}: {:?}",
            node.bounds()
        );
        match node {
            CsgNode::Leaf(primitive) => assert_eq!(
                placement_problem(
                    &primitive.world_from_object,
                    Some(&primitive.object_from_world),
                    &primitive.bounds
                ),
                None,
                "{what}"
            ),
            CsgNode::Branch { left, right, .. } => {
                walk(left, what);
                walk(right, what);
            }
        }
    }
    for object in &scene.objects {
        walk(object, what);
    }
    let camera = scene.camera.position.to_array().into_iter();
    assert!(
        camera
            .chain(scene.camera.target.to_array())
            .all(representable),
        "{what}"
    );
    for light in &scene.lights {
        assert!(light.intensity <= INTENSITY_LIMIT, "{what}");
        assert!(
            light.position.to_array().into_iter().all(representable),
            "{what}"
        );
    }
}

fn shipped(name: &str) -> (String, PathBuf) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(name);
    let scene = compile_file(&path, name).expect("the shipped scene compiles");
    let directory = std::fs::canonicalize(path.parent().unwrap()).unwrap();
    (write_csd(&scene, Some(&directory)), directory)
}

/// Numbers as a hand edit might leave them, around and beyond the limits.
const HOSTILE: &[&str] = &[
    "1e30",
    "-1e30",
    "1.0000001e30",
    "-2e30",
    "1e31",
    "1e100",
    "1e154",
    "-1e200",
    "1e300",
    "1e308",
    "1.7976931348623157e308",
    "inf",
    "-inf",
    "0",
    "-0",
    "1e-30",
    "1e-31",
    "1e-200",
    "5e-324",
    "3.4e38",
    "3.41e38",
    "1e39",
    "1e-45",
    "12345.678",
    "-7",
];

/// Each field of a line after its type, by position, and whether it is a
/// number.
fn numeric_fields(line: &str) -> Vec<usize> {
    line.split_whitespace()
        .enumerate()
        .skip(1)
        .filter(|(_, field)| field.parse::<f64>().is_ok())
        .map(|(index, _)| index)
        .collect()
}

/// Thousands of `.csd` files, each with one number of a shipped scene
/// replaced by a hostile one: read or refused, never a panic; a file read
/// is within the limits and renders finite.
#[test]
fn csd_files_with_hostile_numbers_are_refused_or_render_finite() {
    let bases: Vec<(String, PathBuf)> = ["spotlit.scn", "glass8.scn", "everything.scn"]
        .into_iter()
        .map(shipped)
        .collect();
    let mut random = Random(0x00c5_d0ff_5e75_eed5);
    let (mut read, mut refused) = (0, 0);
    for round in 0..1500 {
        let (text, directory) = &bases[round % bases.len()];
        let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
        let candidates: Vec<(usize, Vec<usize>)> = lines
            .iter()
            .enumerate()
            .map(|(index, line)| (index, numeric_fields(line)))
            .filter(|(index, fields)| *index > 0 && !fields.is_empty())
            .collect();
        let (line_index, fields) = &candidates[(random.next() % candidates.len() as u64) as usize];
        let field = fields[(random.next() % fields.len() as u64) as usize];
        let value = random.pick(HOSTILE);
        let mut parts: Vec<&str> = lines[*line_index].split_whitespace().collect();
        parts[field] = value;
        lines[*line_index] = parts.join(" ");
        let what = format!(
            "round {round}: line {} field {field} = {value}",
            line_index + 1
        );
        match read_csd(&lines.join("\n"), "x.csd", Some(directory)) {
            Ok(scene) => {
                assert_within_limits(&scene, &what);
                if read % 4 == 0 {
                    finite_render(&scene, &what);
                }
                read += 1;
            }
            Err(error) => {
                // The line changed, or a later one it no longer fits (a
                // parent's box, the O line).
                assert!(error.line > *line_index, "{what}: {error}");
                refused += 1;
            }
        }
    }
    eprintln!("{read} read, {refused} refused");
    assert!(
        read > 200 && refused > 500,
        "{read} read, {refused} refused"
    );
}

/// Moves every bound of every non-empty box in `text` out by `pad`.
fn enlarge_boxes(text: &str, pad: f64) -> String {
    text.lines()
        .map(|line| {
            let kind = line.chars().next().unwrap_or(' ');
            if !matches!(kind, 'P' | '+' | '&' | '-' | 'O') {
                return line.to_string();
            }
            let mut parts: Vec<String> = line.split_whitespace().map(str::to_string).collect();
            let at = parts.len() - 6;
            let bounds: Vec<f64> = parts[at..].iter().map(|f| f.parse().unwrap()).collect();
            if (0..3).any(|axis| bounds[axis] > bounds[axis + 3]) {
                return line.to_string();
            }
            for (offset, value) in bounds.iter().enumerate() {
                let moved = if offset < 3 { value - pad } else { value + pad };
                parts[at + offset] = format!("{moved:e}");
            }
            parts.join(" ")
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// A `.csd` may have its boxes enlarged by hand: up to the limit the
/// picture stays the same, beyond it the first box is refused (the build
/// over boxes whose areas overflow recursed until the stack ran out).
#[test]
fn enlarged_boxes_keep_the_picture_or_are_refused() {
    let mut random = Random(0xb0c5_b0c5_b0c5_b0c5);
    for name in ["spotlit.scn", "glass8.scn", "everything.scn"] {
        let (text, directory) = shipped(name);
        let original = read_csd(&text, "x.csd", Some(&directory)).unwrap();
        let (picture, _) = finite_render(&original, name);
        for round in 0..12 {
            let pad = 10f64.powf(random.range(0.0, 40.0));
            let what = format!("{name} round {round}: boxes enlarged by {pad:e}");
            match read_csd(&enlarge_boxes(&text, pad), "x.csd", Some(&directory)) {
                Ok(scene) => {
                    assert!(pad <= 1e30, "{what}: read");
                    assert_eq!(finite_render(&scene, &what).0, picture, "{what}");
                }
                Err(error) => {
                    assert!(pad > 1e29, "{what}: {error}");
                    assert!(error.message.contains("beyond the 1e30"), "{what}: {error}");
                }
            }
        }
    }
}

/// A number: mostly of everyday size, sometimes from tiny to far beyond
/// the limits, or one of `HOSTILE` (the language has no `inf`).
fn hostile_number(random: &mut Random) -> String {
    let sign = if random.uniform() < 0.3 { "-" } else { "" };
    let hostile = random
        .pick(HOSTILE)
        .trim_start_matches('-')
        .replace("inf", "1e400");
    match random.next() % 100 {
        0..=2 => format!("{sign}1e30"),
        3..=5 => format!("{sign}{hostile}"),
        6..=9 => format!("{sign}{:e}", 10f64.powf(random.range(-40.0, 45.0))),
        _ => format!("{sign}{}", random.range(1.0, 1000.0).round()),
    }
}

fn positive_number(random: &mut Random) -> String {
    hostile_number(random).trim_start_matches('-').to_string()
}

fn hostile_point(random: &mut Random, number: fn(&mut Random) -> String) -> String {
    format!(
        "({}, {}, {})",
        number(random),
        number(random),
        number(random)
    )
}

/// A scene of random objects, lights and camera whose numbers run from
/// tiny to far beyond the limits.
fn hostile_scene(random: &mut Random) -> String {
    let mut text = format!("camera at {}\n", hostile_point(random, hostile_number));
    if random.uniform() < 0.7 {
        text += &format!("target at {}\n", hostile_point(random, hostile_number));
    }
    for _ in 0..1 + random.next() % 3 {
        let intensity = positive_number(random);
        let kind = random.pick(&["point", "beam", "spot(2, 30)"]);
        let toward = if kind == "point" {
            String::new()
        } else {
            format!(" toward {}", hostile_point(random, hostile_number))
        };
        text += &format!(
            "light {kind} intensity {intensity} white at {}{toward}\n",
            hostile_point(random, hostile_number)
        );
    }
    for _ in 0..1 + random.next() % 14 {
        let shape = random.pick(&["sphere", "cylinder", "cone", "block"]);
        text += &format!(
            "object is {shape} at {} scale {} rotate (10, 20, 30)\n",
            hostile_point(random, hostile_number),
            hostile_point(random, positive_number)
        );
    }
    text
}

/// Thousands of scenes with numbers around and beyond the limits: each is
/// compiled or refused with a located error, never a panic; a scene
/// compiled is within the limits and renders finite.
#[test]
fn scenes_with_hostile_numbers_compile_within_the_limits_or_are_refused() {
    let mut random = Random(0x5ce4_e5ca_1e5e_ed00);
    let (mut compiled, mut refused) = (0, 0);
    for round in 0..2000 {
        let text = hostile_scene(&mut random);
        let what = format!("round {round}:\n{text}");
        match compile_text(&text, "hostile.scn", Path::new(".")) {
            Ok(scene) => {
                assert_within_limits(&scene, &what);
                finite_render(&scene, &what);
                compiled += 1;
            }
            Err(error) => {
                assert!(error.location.line >= 1, "{what}{error}");
                refused += 1;
            }
        }
    }
    eprintln!("{compiled} compiled, {refused} refused");
    assert!(
        compiled > 300 && refused > 1000,
        "{compiled} compiled, {refused} refused"
    );
}

/// A magnitude from 1e-30 to 1e30, evenly in its logarithm, or zero.
fn within_limits(random: &mut Random, signed: bool) -> String {
    let magnitude = 10f64.powf(random.range(-30.0, 30.0));
    let sign = if signed && random.uniform() < 0.5 {
        "-"
    } else {
        ""
    };
    match random.next() % 10 {
        0 if signed => "0".to_string(),
        1 => format!("{sign}1e30"),
        2 => "1e-30".to_string(),
        _ => format!("{sign}{magnitude:e}"),
    }
}

fn extreme_point(random: &mut Random, signed: bool) -> String {
    format!(
        "({}, {}, {})",
        within_limits(random, signed),
        within_limits(random, signed),
        within_limits(random, signed)
    )
}

/// A primitive placed anywhere within the limits (if `resolvable`, no
/// farther from the origin than its size allows 64-bit floats to place it
/// to a part in 1e8), where it is, and its largest scale factor.
fn extreme_primitive(random: &mut Random, resolvable: bool) -> (String, [f64; 3], f64) {
    let attributes = random.pick(&["", "shiny rough ", "shiniest smoothest ", "pure dull "]);
    let trans = if random.uniform() < 0.3 {
        format!(
            "trans({}, {}) ",
            within_limits(random, false),
            1.0 + within_limits(random, false).parse::<f64>().unwrap()
        )
    } else {
        String::new()
    };
    // Of one size within a factor of ten on each axis, mostly.
    let size: f64 = within_limits(random, false).parse().unwrap();
    let at: [f64; 3] = std::array::from_fn(|_| {
        let anywhere: f64 = within_limits(random, true).parse().unwrap();
        if resolvable {
            anywhere.signum() * (size * random.log_range(1e-2, 1e8)).min(1e30)
        } else {
            anywhere
        }
    });
    let anisotropic = random.uniform() < 0.3;
    let scale: [f64; 3] = std::array::from_fn(|_| {
        if anisotropic {
            within_limits(random, false).parse().unwrap()
        } else {
            (size * random.log_range(0.1, 10.0)).clamp(1e-30, 1e30)
        }
    });
    let text = format!(
        "{attributes}{trans}light blue {} at ({:e}, {:e}, {:e}) scale ({:e}, {:e}, {:e}) rotate ({}, {}, {})",
        random.pick(&["sphere", "cylinder", "cone", "block"]),
        at[0],
        at[1],
        at[2],
        scale[0],
        scale[1],
        scale[2],
        random.range(-360.0, 360.0),
        random.range(-360.0, 360.0),
        random.range(-360.0, 360.0)
    );
    (text, at, scale.into_iter().fold(0.0, f64::max))
}

/// Scenes whose every number lies anywhere from the smallest to the
/// largest magnitude the limits allow: each compiles or is refused for a
/// box beyond the limit or points too near to give a direction; each
/// compiled one reads back from its `.csd` and renders with every sample
/// finite in 64-bit arithmetic (the limit's reasoning in scene/limits.rs,
/// tested).
#[test]
fn scenes_anywhere_within_the_limits_render_finite() {
    let mut random = Random(0x11a1_75e0_f5ca_1e00);
    let (mut rendered, mut hit) = (0, 0);
    for round in 0..1000 {
        // Aimed at an object from a few times its size mostly, so that rays
        // meet the extremes.
        let mut objects = String::new();
        let mut camera = extreme_point(&mut random, true);
        let mut aim = extreme_point(&mut random, true);
        for index in 0..1 + random.next() % 6 {
            let (first, at, size) = extreme_primitive(&mut random, index == 0);
            if index == 0 && random.uniform() < 0.8 {
                aim = format!("({:e}, {:e}, {:e})", at[0], at[1], at[2]);
                let away = random.direction() * (size * random.log_range(1.5, 8.0));
                let from =
                    [at[0] + away.x, at[1] + away.y, at[2] + away.z].map(|v| v.clamp(-1e30, 1e30));
                camera = format!("({:e}, {:e}, {:e})", from[0], from[1], from[2]);
            }
            objects += &match random.next() % 3 {
                0 => format!(
                    "object is {first} - {}\n",
                    extreme_primitive(&mut random, false).0
                ),
                _ => format!("object is {first}\n"),
            };
        }
        let focal_length = if random.uniform() < 0.2 {
            within_limits(&mut random, false)
        } else {
            format!("{}", random.range(20.0, 200.0))
        };
        let mut text = format!(
            "camera at {camera} target at {aim} focal length {focal_length}\nambient intensity {} white\n{objects}",
            random.log_range(1e-30, 3.4e38)
        );
        for _ in 0..1 + random.next() % 3 {
            let kind = random.pick(&["point", "beam", "spot(3, 40)"]);
            let toward = if kind == "point" {
                String::new()
            } else {
                format!(" toward {}", extreme_point(&mut random, true))
            };
            text += &format!(
                "light {kind} intensity {:e} white at {}{toward}\n",
                random.log_range(1e-30, 3.4e38),
                extreme_point(&mut random, true)
            );
        }
        let what = format!("round {round}:\n{text}");
        match compile_text(&text, "extreme.scn", Path::new(".")) {
            Ok(scene) => {
                assert_within_limits(&scene, &what);
                // The reader holds the compiler's output to the same limits.
                let read = read_csd(&write_csd(&scene, None), "extreme.csd", None);
                assert_eq!(read.as_ref(), Ok(&scene), "{what}");
                let (picture, _) = finite_render(&scene, &what);
                rendered += 1;
                // Some pixel not the background's: a ray met an object.
                let background = finite_render(
                    &Scene {
                        objects: Vec::new(),
                        ..scene
                    },
                    &what,
                )
                .0;
                hit += usize::from(picture != background);
            }
            Err(error) => assert!(
                error.message.contains("gives a primitive a box")
                    || error.message.contains("too little to give")
                    || error.message.contains("too near to give")
                    || error.message.contains("has no direction")
                    || error.message.contains("toward its own position"),
                "{what}{error}"
            ),
        }
    }
    eprintln!("{rendered} of 1000 rendered, {hit} with rays meeting objects");
    assert!(
        rendered > 300 && hit > 100,
        "{rendered} rendered, {hit} hit"
    );
}
