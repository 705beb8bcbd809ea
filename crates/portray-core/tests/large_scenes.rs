//! Large scene files, which the compiler parses in parts on every thread
//! while it resolves: the messages are those of parsing the whole file
//! first, and the `.csd` written to a file is the text `write_csd` gives.

use std::path::{Path, PathBuf};

use portray_core::csd::{read_csd, write_csd, write_csd_to};
use portray_core::scene::{compile_file, compile_text};

/// A scene of `count` objects, each line numbered from 3 on: far more than
/// the parser's part size.
fn large_scene(count: usize) -> String {
    let mut text =
        String::from("camera at (0, 10, 400)\nclass ball is shiny red sphere at (0, 0, 0)\n");
    for index in 0..count {
        text.push_str(&format!(
            "object is ball at ({}.25, 1, {}) scale (1.5, 1.5, 1.5)\n",
            index % 100,
            index / 100
        ));
    }
    text
}

fn replace_line(text: &str, line: usize, with: &str) -> String {
    text.lines()
        .enumerate()
        .map(|(index, text)| if index + 1 == line { with } else { text })
        .collect::<Vec<_>>()
        .join("\n")
}

fn error_of(text: &str, directory: &Path) -> String {
    compile_text(text, "big.scn", directory)
        .expect_err("must fail")
        .to_string()
}

#[test]
fn a_syntax_error_anywhere_comes_before_an_earlier_statement_s_error() {
    let text = large_scene(40_000);
    let second_camera = replace_line(&text, 5, "camera at (1, 2, 3)");
    let message = error_of(&second_camera, Path::new("."));
    assert!(message.starts_with("big.scn:5:"), "{message}");
    assert!(
        message.contains("found a second camera statement"),
        "{message}"
    );

    let both = replace_line(&second_camera, 39_000, "object is ball at (1, 2");
    let message = error_of(&both, Path::new("."));
    assert!(message.starts_with("big.scn:39001:"), "{message}");
    assert!(message.contains("found the keyword 'object'"), "{message}");
}

#[test]
fn an_included_file_is_read_only_once_the_including_file_has_parsed() {
    let folder = scratch("includes");
    std::fs::write(folder.join("bad.scn"), "camera at (1, 2\n").expect("writes");
    let text = large_scene(30_000);
    let including = replace_line(&text, 4, "include \"bad.scn\"");
    let message = error_of(&including, &folder);
    assert!(message.starts_with("bad.scn:"), "{message}");
    let and_later = replace_line(&including, 29_000, "object is ball at (1, 2");
    let message = error_of(&and_later, &folder);
    assert!(message.starts_with("big.scn:29001:"), "{message}");
}

#[test]
fn the_written_file_is_the_text_and_reads_back_as_the_scene() {
    let folder = scratch("write");
    let path = folder.join("big.scn");
    std::fs::write(&path, large_scene(30_000)).expect("writes");
    let scene = compile_file(&path, "big.scn").expect("compiles");
    assert_eq!(scene.primitive_count(), 30_000);
    let text = write_csd(&scene, Some(&folder));
    let mut file = Vec::new();
    let written = write_csd_to(&scene, Some(&folder), &mut file).expect("writes");
    assert_eq!(written, text.len() as u64);
    assert_eq!(file, text.as_bytes());
    let read = read_csd(&text, "big.csd", Some(&folder)).expect("reads");
    assert_eq!(write_csd(&read, Some(&folder)), text);
}

/// A fresh folder for one test's files.
fn scratch(name: &str) -> PathBuf {
    let folder = std::env::temp_dir().join(format!(
        "portray-large-scenes-{name}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&folder);
    std::fs::create_dir_all(&folder).expect("makes a folder");
    folder
}
