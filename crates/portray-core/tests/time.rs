//! Time in the scene language: `spline(...)`, `expr(...)` and `sequence`.

use std::path::Path;

use portray_core::scene::time::catmull_rom;
use portray_core::scene::{compile_text, compile_text_at, Sequence};

fn at(text: &str, seconds: f64) -> portray_core::scene::Compiled {
    compile_text_at(text, "t.scn", Path::new("."), seconds).expect("compiles")
}

fn error_at(text: &str, seconds: f64) -> String {
    compile_text_at(text, "t.scn", Path::new("."), seconds)
        .expect_err("fails")
        .to_string()
}

#[test]
fn a_scene_without_time_is_the_same_at_every_time_and_not_animated() {
    let text =
        "camera at (0, 100, 2000)\nobject is red sphere at (0, 0, 0) scale (100, 100, 100)\n";
    let base = compile_text(text, "t.scn", Path::new(".")).expect("compiles");
    for seconds in [0.0, 1.5, 100.0] {
        let compiled = at(text, seconds);
        assert!(!compiled.animated);
        assert_eq!(compiled.sequence, None);
        assert_eq!(format!("{:?}", compiled.scene), format!("{base:?}"));
    }
}

#[test]
fn a_spline_camera_follows_the_keys() {
    let text = "camera at spline(0: (0, 0, 1000), 1: (0, 0, 2000), 2: (500, 0, 2000))\n\
                object is sphere at (0, 0, 0)\n";
    let first = at(text, 0.0);
    assert!(first.animated);
    assert_eq!(first.scene.camera.position.z, 1000.0);
    assert_eq!(at(text, 1.0).scene.camera.position.z, 2000.0);
    let keys = [(0.0, 1000.0), (1.0, 2000.0), (2.0, 2000.0)];
    assert_eq!(
        at(text, 0.25).scene.camera.position.z,
        catmull_rom(&keys, 0.25)
    );
    assert_eq!(at(text, 9.0).scene.camera.position.x, 500.0);
}

#[test]
fn a_number_may_be_an_expression_in_t() {
    let text = "focal length expr(50 + 10 * sin(pi * t / 2))\nobject is sphere at (expr(2^3), 0, spline(0: 1, 1: -1))\n";
    let compiled = at(text, 1.0);
    assert!((compiled.scene.camera.focal_length - 60.0).abs() < 1e-12);
    assert_eq!(at(text, 0.0).scene.camera.focal_length, 50.0);
    assert!(compiled.animated);
    // Precedence: ^ binds tightest, to the right, under a sign.
    let precedence = at("focal length expr(-2^2 + 2^3^2 - 10/5*2)\n", 0.0);
    assert_eq!(precedence.scene.camera.focal_length, -4.0 + 512.0 - 4.0);
    // An expression without t is a constant.
    assert!(!at("focal length expr(max(3, 4) + abs(-1))\n", 0.0).animated);
}

#[test]
fn the_sequence_statement_gives_frames_rate_and_shutter() {
    let compiled = at("sequence frames 48 rate 24 shutter 172.8\n", 0.0);
    assert_eq!(
        compiled.sequence,
        Some(Sequence {
            frames: 48,
            rate: 24.0,
            shutter_degrees: 172.8
        })
    );
    let default = at("SEQUENCE FRAMES 10 RATE 25\n", 0.0);
    assert_eq!(
        default.sequence.map(|sequence| sequence.shutter_degrees),
        Some(180.0)
    );
    let second = error_at(
        "sequence frames 1 rate 24\nsequence frames 2 rate 24\n",
        0.0,
    );
    assert!(
        second.starts_with("t.scn:2:1: found a second sequence statement"),
        "{second}"
    );
}

#[test]
fn errors_in_time_functions_are_located() {
    let cases = [
        (
            "sequence frames 0 rate 24\n",
            "t.scn:1:17: found 0 in a sequence statement, expected a whole number of frames",
        ),
        (
            "sequence frame 2 rate 24\n",
            "t.scn:1:10: found 'frame' in a sequence statement, expected 'frames'",
        ),
        (
            "sequence frames 2 rate 24 shutter 400\n",
            "t.scn:1:35: found 400 in a sequence statement, expected a shutter angle",
        ),
        (
            "fog spline(1: 10, 1: 20)\n",
            "t.scn:1:19: found the key time 1, not later than the key before it",
        ),
        (
            "fog expr(sinh(t))\n",
            "t.scn:1:10: found the function 'sinh', expected one of sin, cos",
        ),
        (
            "fog expr(x + 1)\n",
            "t.scn:1:10: found 'x' in an expression, expected t",
        ),
        (
            "fog expr(1 / (t - 1))\n",
            "t.scn:1:5: found expr(1 / (t - 1)) whose value is not a finite number",
        ),
        (
            "fog expr(t - 1)\n",
            "t.scn:1:5: found expr(t - 1) for the fog distance, expected a number greater than 0",
        ),
    ];
    for (text, expected) in cases {
        let message = error_at(text, if text.contains("(t - 1)") { 1.0 } else { 0.0 });
        assert!(message.starts_with(expected), "{text}: {message}");
    }
}

#[test]
fn messages_of_scenes_without_time_read_as_before() {
    let message = error_at("fog blue\n", 0.0);
    assert_eq!(
        message,
        "t.scn:1:5: found the keyword 'blue', expected a number"
    );
    let message = error_at("camera at 5\n", 0.0);
    assert_eq!(message, "t.scn:1:11: found the number 5, expected '('");
}

#[test]
fn frames_are_compiled_at_their_times_and_errors_name_the_frame() {
    let directory = std::env::temp_dir().join(format!("portray-time-{}", std::process::id()));
    std::fs::create_dir_all(&directory).expect("a directory");
    let path = directory.join("moving.scn");
    std::fs::write(
        &path,
        "sequence frames 5 rate 2\nfog expr(2 - t)\nobject is sphere at (expr(t), 0, 0)\n",
    )
    .expect("written");
    let frame =
        portray_core::scene::compile_file_frame(&path, "moving.scn", 3, None).expect("frame 3");
    assert_eq!(frame.scene.fog.map(|fog| fog.distance), Some(1.0));
    let error = portray_core::scene::check_file_frames(&path, "moving.scn", None)
        .expect_err("frame 5 has no fog distance")
        .to_string();
    assert_eq!(
        error,
        "moving.scn:2:5: found expr(2 - t) for the fog distance, expected a number greater than 0 (at frame 5, t = 2 s)"
    );
    let shorter = Sequence {
        frames: 4,
        rate: 2.0,
        shutter_degrees: 180.0,
    };
    assert!(portray_core::scene::check_file_frames(&path, "moving.scn", Some(shorter)).is_ok());
    let beyond = portray_core::scene::compile_file_frame(&path, "moving.scn", 9, None)
        .expect_err("no frame 9")
        .to_string();
    assert!(
        beyond.contains("found frame 9, expected a frame from 1 to 5"),
        "{beyond}"
    );
    std::fs::remove_dir_all(&directory).expect("removed");
}

/// An included file's time functions are evaluated at the same time, and
/// an error in one is located in it, with the include chain.
#[test]
fn included_files_are_evaluated_at_the_same_time() {
    let directory =
        std::env::temp_dir().join(format!("portray-time-include-{}", std::process::id()));
    std::fs::create_dir_all(&directory).expect("a directory");
    std::fs::write(directory.join("part.inc"), "fog expr(10 - 4 * t)\n").expect("written");
    let text = "include \"part.inc\"\nobject is sphere at (0, 0, 0)\n";
    let compiled = compile_text_at(text, "main.scn", &directory, 2.0).expect("compiles");
    assert!(compiled.animated);
    assert_eq!(compiled.scene.fog.map(|fog| fog.distance), Some(2.0));
    let error = compile_text_at(text, "main.scn", &directory, 3.0)
        .expect_err("no fog at 3 s")
        .to_string();
    assert!(
        error.contains("part.inc:1:5: found expr(10 - 4 * t) for the fog distance"),
        "{error}"
    );
    assert!(
        error.contains("in the file included from main.scn:1:1"),
        "{error}"
    );
    std::fs::remove_dir_all(&directory).expect("removed");
}

/// A large file parses in parts on several threads: a time function in a
/// late part is still evaluated at the time asked and noted.
#[test]
fn a_large_file_parsed_in_parts_notes_its_time_functions() {
    let mut text = String::new();
    while text.len() < 3 * portray_core::scene::parse::PART_BYTES {
        text.push_str("object is sphere at (0, 0, 0)\n");
    }
    let plain = at(&text, 1.0);
    assert!(!plain.animated);
    text.push_str("object is sphere at (expr(100 * t), 0, 0)\n");
    let moving = at(&text, 1.0);
    assert!(moving.animated);
    assert_eq!(moving.scene.objects.len(), plain.scene.objects.len() + 1);
    let last = format!("{:?}", moving.scene.objects.last().expect("an object"));
    assert!(last.contains("100.0"), "{last}");
}
