//! Issue 22's additions to the compiled scene: the lens (`K`), sphere and
//! rectangle lights (`L sphere`, `L rectangle`) and the `GLOSSY` flag.
//! Seeded scenes that use them, in the language and built directly, are
//! written and read back bit for bit; the reader refuses each kind of
//! damage on its line; moved and scaled scenes carry the new fields.

use portray_core::csd::{read_csd, write_csd};
use portray_core::geometry::Vector3;
use portray_core::scene::{compile_text, Lens, LightKind, Scene};

mod common;
use common::Random;

/// A number with few digits, as a scene author writes them.
fn number(random: &mut Random, low: f64, high: f64) -> String {
    let value = random.log_range(low, high);
    format!("{value:.4e}")
}

fn point(random: &mut Random, reach: f64) -> String {
    let mut coordinate = || format!("{:.3}", random.range(-reach, reach));
    format!("({}, {}, {})", coordinate(), coordinate(), coordinate())
}

/// A seeded scene in the language using every new form at random.
fn scene_text(random: &mut Random) -> String {
    let mut text = String::from("camera at (0, 200, 3000)\ntarget at (0, 0, 0)\n");
    if random.next() % 3 != 0 {
        text.push_str(&format!("aperture {}\n", number(random, 0.5, 64.0)));
        if random.next() % 2 == 0 {
            text.push_str(&format!(
                "focus at ({:.2}, {:.2}, {:.2})\n",
                random.range(-500.0, 500.0),
                random.range(-500.0, 500.0),
                random.range(-2000.0, 2500.0)
            ));
        }
    }
    for _ in 0..1 + random.next() % 4 {
        let fill = if random.next() % 3 == 0 { "fill " } else { "" };
        let intensity = number(random, 1.0, 1e8);
        let at = point(random, 5000.0);
        let line = match random.next() % 4 {
            0 => format!(
                "light {fill}sphere({}) intensity {intensity} white at {at}",
                number(random, 1e-3, 1e3)
            ),
            1 => format!(
                "light {fill}rectangle({}, {}) intensity {intensity} light red at {at} toward {}",
                number(random, 1e-3, 1e3),
                number(random, 1e-3, 1e3),
                point(random, 5000.0)
            ),
            2 => format!("light {fill}point intensity {intensity} blue at {at}"),
            _ => format!(
                "light {fill}spot(3, 40) intensity {intensity} white at {at} toward {}",
                point(random, 5000.0)
            ),
        };
        text.push_str(&line);
        text.push('\n');
    }
    for index in 0..1 + random.next() % 6 {
        let glossy = if random.next() % 2 == 0 {
            "glossy "
        } else {
            ""
        };
        let smoothness = random.pick(&[
            "smoothest",
            "smoother",
            "smooth",
            "rough",
            "rougher",
            "roughest",
        ]);
        let trans = if random.next() % 3 == 0 {
            "trans(500, 1.5) "
        } else {
            ""
        };
        let shape = random.pick(&["sphere", "block", "cone", "cylinder"]);
        text.push_str(&format!(
            "object is {glossy}shiny {smoothness} {trans}white {shape} at ({index}00, 0, 0) scale (40, 40, 40)\n"
        ));
    }
    text
}

/// Written, read and written again: the same text and the same scene.
fn assert_round_trip(scene: &Scene) {
    let text = write_csd(scene, None);
    let read = read_csd(&text, "t.csd", None).unwrap_or_else(|error| panic!("{error}\n{text}"));
    assert_eq!(&read, scene, "{text}");
    assert_eq!(write_csd(&read, None), text);
}

#[test]
fn seeded_scenes_in_the_language_round_trip() {
    let mut random = Random(22);
    let (mut lenses, mut spheres, mut rectangles, mut glossy) = (0, 0, 0, 0);
    for _ in 0..300 {
        let text = scene_text(&mut random);
        let scene = compile_text(&text, "t.scn", std::path::Path::new("."))
            .unwrap_or_else(|error| panic!("{error}\n{text}"));
        lenses += usize::from(scene.camera.lens.is_some());
        for light in &scene.lights {
            match light.kind {
                LightKind::Sphere { .. } => spheres += 1,
                LightKind::Rectangle { .. } => rectangles += 1,
                _ => {}
            }
        }
        glossy += scene.materials.iter().filter(|m| m.glossy).count();
        // The compiler clears the flag on the smoothest.
        assert!(scene.materials.iter().all(|m| !(m.glossy && m.is_mirror())));
        assert_round_trip(&scene);
    }
    assert!(lenses > 100 && spheres > 50 && rectangles > 50 && glossy > 100);
}

#[test]
fn seeded_model_scenes_with_extreme_values_round_trip() {
    let base = compile_text(
        "camera at (0, 0, 10)\nobject is glossy rough sphere at (0, 0, 0)\n",
        "t.scn",
        std::path::Path::new("."),
    )
    .expect("compiles");
    let mut random = Random(7);
    for _ in 0..200 {
        let mut scene = base.clone();
        let size = |random: &mut Random| random.log_range(1e-30, 1e30);
        scene.camera.lens = Some(Lens {
            f_number: random.log_range(1e-2, 1e30),
            focus: Vector3::new(
                random.range(-1e30, 1e30),
                random.range(-1e30, 1e30),
                -random.log_range(1e-20, 1e30),
            ),
        });
        let mut light = scene
            .lights
            .first()
            .copied()
            .unwrap_or(portray_core::scene::Light {
                kind: LightKind::Point,
                fill: false,
                intensity: 1.0,
                color: portray_core::scene::Color::WHITE,
                position: Vector3::new(0.0, 5.0, 0.0),
            });
        light.kind = LightKind::Sphere {
            radius: size(&mut random),
        };
        scene.lights = vec![light];
        light.kind = LightKind::Rectangle {
            toward: Vector3::new(random.range(-1e30, 1e30), -1e30, 0.0),
            width: size(&mut random),
            height: size(&mut random),
        };
        scene.lights.push(light);
        scene.materials[0].glossy = random.next() % 2 == 0;
        assert_round_trip(&scene);
    }
}

/// A small valid file to damage, with every new line.
const FILE: &str = "V portray-csd 1
C 0 0 10 0 0 0 50
K 2 0 0 -5
A 0.3 1 1 1
B 0 0 0
L sphere 0 100 1 1 1 0 5 0 2
L rectangle 1 100 1 1 1 0 5 0 0 0 0 3 4
M opaque 0.6 0.4 0.3 0 1 1 1 1
P sphere 0 1 0 0 0 0 1 0 0 0 0 1 0 1 0 0 0 0 1 0 0 0 0 1 0 -1 -1 -1 1 1 1
O -1 -1 -1 1 1 1
";

fn damaged(line: usize, replacement: &str) -> String {
    let mut lines: Vec<&str> = FILE.lines().collect();
    lines[line - 1] = replacement;
    lines.join("\n") + "\n"
}

#[test]
fn the_reader_refuses_damage_on_its_line() {
    let scene = read_csd(FILE, "t.csd", None).expect("reads");
    assert_eq!(
        scene.camera.lens,
        Some(Lens {
            f_number: 2.0,
            focus: Vector3::new(0.0, 0.0, -5.0)
        })
    );
    assert!(scene.materials[0].glossy);
    assert_eq!(
        write_csd(&scene, None).lines().skip(2).collect::<Vec<_>>(),
        { FILE.lines().skip(1).collect::<Vec<_>>() }
    );
    let cases: [(usize, &str, &str); 19] = [
        (
            3,
            "K 0 0 0 -5",
            "found 0 for the f-number, expected a number greater than 0",
        ),
        (3, "K 2e30 0 0 -5", "beyond the 1e30"),
        (3, "K 1e-30 0 0 -5", "gives a lens of radius 2.5e31"),
        (
            3,
            "K 2 0 0 10",
            "the focus point must lie in front of the camera",
        ),
        (
            3,
            "K 2 0 0 20",
            "the focus point must lie in front of the camera",
        ),
        (
            3,
            "K 2 5 5 10",
            "the focus point must lie in front of the camera",
        ),
        (
            3,
            "K 2 0 0",
            "found 3 fields, expected 4 (f-number, focus x y z)",
        ),
        (3, "K 2 0 0 -2e30", "beyond the 1e30"),
        (2, "K 2 0 0 -5", "a 'K' line before the 'C' line"),
        (4, "K 3 0 0 -5", "a second 'K' line, expected at most one"),
        (
            6,
            "L sphere 0 100 1 1 1 0 5 0",
            "a sphere light has 10 fields after 'L', found 9",
        ),
        (
            6,
            "L sphere 0 100 1 1 1 0 5 0 0",
            "found 0 for the sphere light's radius",
        ),
        (6, "L sphere 0 100 1 1 1 0 5 0 1e-31", "below the 1e-30"),
        (6, "L sphere 0 100 1 1 1 0 5 0 2e30", "beyond the 1e30"),
        (
            7,
            "L rectangle 1 100 1 1 1 0 5 0 0 5 0 3 4",
            "points toward its own position",
        ),
        (
            7,
            "L rectangle 1 100 1 1 1 0 5 0 0 0 0 3 -4",
            "rectangle light's height",
        ),
        (
            7,
            "L disc 1 100 1 1 1 0 5 0 0 0 0 3 4",
            "expected point, beam or spot, or a light with a size: sphere or rectangle",
        ),
        (
            8,
            "M opaque 0.6 0.4 0.3 0 1 1 1 2",
            "found '2', expected 0 or 1",
        ),
        (
            8,
            "M opaque 0.6 0.4 0.3 0 1 1 1 1 1",
            "an opaque material has 8 fields after 'M' (9 with the GLOSSY flag), found 10",
        ),
    ];
    for (line, replacement, words) in cases {
        // A replacement of line 2 with K leaves no C at all: the K is first.
        let text = if line == 2 {
            FILE.replacen(
                "C 0 0 10 0 0 0 50\nK 2 0 0 -5",
                "K 2 0 0 -5\nC 0 0 10 0 0 0 50",
                1,
            )
        } else if line == 4 {
            FILE.replacen("A 0.3", "K 3 0 0 -5\nA 0.3", 1)
        } else {
            damaged(line, replacement)
        };
        let error = read_csd(&text, "t.csd", None).expect_err(replacement);
        let expected_line = if line == 2 { 2 } else { line };
        assert_eq!(error.line, expected_line, "{replacement}: {error}");
        assert!(error.message.contains(words), "{replacement}: {error}");
    }
}

#[test]
fn files_without_the_new_lines_read_as_before() {
    let old = FILE
        .replace("K 2 0 0 -5\n", "")
        .replace("L sphere 0 100 1 1 1 0 5 0 2\n", "")
        .replace(
            "L rectangle 1 100 1 1 1 0 5 0 0 0 0 3 4\n",
            "L point 0 100 1 1 1 0 5 0\n",
        )
        .replace("0 1 1 1 1\n", "0 1 1 1\n");
    let scene = read_csd(&old, "t.csd", None).expect("reads");
    assert_eq!(scene.camera.lens, None);
    assert!(!scene.materials[0].glossy);
    assert_eq!(
        write_csd(&scene, None).lines().skip(2).collect::<Vec<_>>(),
        { old.lines().skip(1).collect::<Vec<_>>() }
    );
}

#[test]
fn moved_and_scaled_scenes_carry_the_new_fields() {
    let scene = read_csd(FILE, "t.csd", None).expect("reads");
    for (scale, translation) in [
        (1.0, Vector3::new(1e6, -1e6, 1e6)),
        (1e-3, Vector3::ZERO),
        (1e-3, Vector3::new(-1e6, 1e6, 1e6)),
        (1e4, Vector3::new(3.0, 0.0, 0.0)),
    ] {
        let moved = scene
            .transformed(scale, Vector3::ZERO, translation)
            .expect("invertible");
        let map = |p: Vector3| p * scale + translation;
        let close = |a: Vector3, b: Vector3| (a - b).length() <= 1e-9 * (1.0 + b.length());
        let lens = moved.camera.lens.expect("a lens");
        assert!(close(lens.focus, map(Vector3::new(0.0, 0.0, -5.0))));
        assert_eq!(lens.f_number, 2.0 / scale);
        // The lens's radius scales as a length.
        let radius = lens.radius(moved.camera.focal_length);
        assert!((radius - 12.5 * scale).abs() <= 1e-12 * radius);
        match moved.lights[0].kind {
            LightKind::Sphere { radius } => assert_eq!(radius, 2.0 * scale),
            other => panic!("{other:?}"),
        }
        assert!(close(
            moved.lights[0].position,
            map(Vector3::new(0.0, 5.0, 0.0))
        ));
        assert_eq!(moved.lights[0].intensity, 100.0 * scale * scale);
        match moved.lights[1].kind {
            LightKind::Rectangle {
                toward,
                width,
                height,
            } => {
                assert!(close(toward, map(Vector3::ZERO)));
                assert_eq!((width, height), (3.0 * scale, 4.0 * scale));
            }
            other => panic!("{other:?}"),
        }
        assert!(moved.materials[0].glossy);
        assert_round_trip(&moved);
    }
}
