//! The hierarchy is built only for renders that walk it: a scene whose
//! every ray a buffer answers leaves it unbuilt, and the same image comes
//! out as with every object tested one by one.

use std::path::Path;

use portray_core::render::{render_in, RenderControl, RenderSettings, World};
use portray_core::scene::compile_text;

mod common;
use common::flat_input;

fn scene_text(material: &str) -> String {
    let mut text = String::from(
        "camera at (0, 0, 600)\nambient intensity 0.2 white\n\
         light beam intensity 0.9 white at (1, 2, 3) toward (0, 0, 0)\n",
    );
    for index in 0..60 {
        let (x, y, z) = (
            (index % 5) as f64 * 60.0 - 120.0,
            (index / 5 % 4) as f64 * 60.0 - 90.0,
            (index / 20) as f64 * -80.0,
        );
        text += &format!("object is {material} sphere at ({x}, {y}, {z}) scale (20, 20, 20)\n");
    }
    text
}

fn render(text: &str, settings: &RenderSettings) -> (bool, Vec<f32>) {
    let scene = compile_text(text, "spheres.scn", Path::new(".")).unwrap();
    let world = World::new(&scene);
    let image = render_in(
        || &world,
        &scene,
        &flat_input(&scene),
        settings,
        &RenderControl::default(),
    )
    .unwrap();
    (world.has_hierarchy(), image.xyz)
}

#[test]
fn only_renders_that_walk_the_hierarchy_build_it() {
    let settings = RenderSettings {
        width: 48,
        height: 32,
        ..RenderSettings::default()
    };
    let scan = RenderSettings {
        shortcuts: portray_core::render::Shortcuts::without(&["hierarchy"]).unwrap(),
        ..settings
    };
    let opaque = scene_text("dull smooth light moderate red");
    let (built, image) = render(&opaque, &settings);
    assert!(!built, "every ray answered by the camera and beam buffers");
    assert_eq!(image, render(&opaque, &scan).1);
    // Mirrors send rays no buffer answers.
    let mirrors = scene_text("smoothest shiniest light gray");
    let (built, image) = render(&mirrors, &settings);
    assert!(built);
    assert_eq!(image, render(&mirrors, &scan).1);
    // Without the camera buffer, primary rays walk it.
    let unbuffered = RenderSettings {
        shortcuts: portray_core::render::Shortcuts::without(&["camera-buffer"]).unwrap(),
        ..settings
    };
    assert!(render(&opaque, &unbuffered).0);
}
