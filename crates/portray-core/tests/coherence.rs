//! Frame-to-frame coherence (issue 23, item 3): every frame of a sequence
//! rendered by `SequenceRenderer`, which traces again only the pixels that
//! may have changed, is bit for bit the frame rendered alone.

mod common;

use std::path::Path;

use common::{flat_input, Random};
use portray_core::render::{
    render, AntiAliasing, Frame, RenderControl, RenderSettings, SequenceRenderer,
};
use portray_core::scene::resolve::compile_text_at;

const FRAMES: usize = 5;
const STEP: f64 = 0.25;

/// A number that moves from `value` at `rate` a second until `stop`
/// seconds (held after: frames that change nothing), or stays put.
fn moving(random: &mut Random, value: f64, moves: bool) -> String {
    if !moves {
        return format!("{value:.3}");
    }
    let rate = random.range(-300.0, 300.0);
    let stop = [0.5, 0.75, 2.0][(random.next() % 3) as usize];
    format!("expr({value:.3} + {rate:.3} * min(t, {stop}))")
}

/// A small random animated scene: a floor, spheres, blocks and cylinders
/// of mirror, glass, glossy and dull materials, some of them moving, and
/// sometimes two blocks face to face; point, spot and sphere lights (the
/// last makes it a scene of the distributed sampler), some moving or
/// changing; a camera still or moving.
fn random_scene(random: &mut Random) -> String {
    let mut text = String::new();
    let camera_moves = random.uniform() < 0.15;
    text += &format!(
        "camera at ({}, 600, 2500)\ntarget at (0, 200, 0)\n",
        moving(random, 0.0, camera_moves)
    );
    text += "ambient intensity 0.2 white\nbackground light gray\n";
    let lights = 1 + random.next() % 3;
    for _ in 0..lights {
        let moves = random.uniform() < 0.1;
        let start = random.range(-1500.0, 1500.0);
        let x = moving(random, start, moves);
        let intensity = if random.uniform() < 0.05 {
            "expr(2e6 * (1 + t))".to_string()
        } else {
            "2e6".to_string()
        };
        let kind = random.uniform();
        if kind < 0.1 {
            // A sized light: the distributed sampler renders the scene.
            text +=
                &format!("light sphere(200) intensity {intensity} white at ({x}, 2000, 1500)\n");
        } else if kind < 0.35 {
            text += &format!(
                "light spot(20, 30) intensity {intensity} white at ({x}, 2000, 1500) toward (0, 0, 0)\n"
            );
        } else {
            text += &format!("light point intensity {intensity} white at ({x}, 2000, 1500)\n");
        }
    }
    text += "object is dull white block at (0, -20, 0) scale (2000, 20, 2000)\n";
    let materials = [
        "smoothest shiniest",
        "smoothest shiniest trans(1000, 1.5) white",
        "dull smooth red",
        "shiny smooth light blue",
        "smoothest shiniest trans(500, 1.33) light green",
        "glossy shiny rough light gray",
    ];
    let shapes = ["sphere", "block", "cylinder"];
    let objects = 2 + random.next() % 6;
    if random.uniform() < 0.3 {
        // Coincident surfaces of two objects (glass8's liquid in its glass):
        // a block of glass on a block of another colour, face to face.
        text += "object is smoothest shiniest trans(1000, 1.5) white block at (-300, 100, 0) scale (100, 100, 100)\n";
        text += "object is dull red block at (-300, 300, 0) scale (100, 100, 100)\n";
    }
    for _ in 0..objects {
        let material = materials[(random.next() % materials.len() as u64) as usize];
        let shape = shapes[(random.next() % shapes.len() as u64) as usize];
        let moves = random.uniform() < 0.35;
        let start = random.range(-1200.0, 1200.0);
        let x = moving(random, start, moves);
        let z = random.range(-800.0, 800.0);
        let size = random.range(80.0, 300.0);
        text += &format!(
            "object is {material} {shape} at ({x}, {size:.3}, {z:.3}) scale ({size:.3}, {size:.3}, {size:.3})\n"
        );
    }
    text
}

fn settings(random: &mut Random) -> RenderSettings {
    RenderSettings {
        width: 32,
        height: 24,
        antialiasing: Some(AntiAliasing {
            threshold: 0.02,
            depth: 1 + (random.next() % 2) as u32,
        }),
        threads: 2,
        spp: 8,
        // Tiles of the whole render, and finer ones for frames that keep
        // some pixels (RETRACED_TILE): the same picture either way.
        tile_size: [4, 16, 32][(random.next() % 3) as usize],
        ..RenderSettings::default()
    }
}

fn bits(values: &[f32]) -> Vec<u32> {
    values.iter().map(|value| value.to_bits()).collect()
}

#[test]
fn every_frame_of_random_sequences_is_the_frame_rendered_alone() {
    let mut random = Random(0xc0_4e7e_11ce);
    let control = RenderControl::default();
    let (mut traced, mut pixels) = (0, 0);
    for case in 0..32 {
        let text = random_scene(&mut random);
        let settings = settings(&mut random);
        let frames: Vec<Frame> = (0..FRAMES)
            .map(|index| {
                let scene = compile_text_at(&text, "random", Path::new("."), index as f64 * STEP)
                    .unwrap_or_else(|error| panic!("{error}\n{text}"))
                    .scene;
                Frame {
                    input: flat_input(&scene),
                    scene,
                    settings,
                }
            })
            .collect();
        let mut sequence = SequenceRenderer::new(frames.clone()).expect("a valid sequence");
        for (index, frame) in frames.iter().enumerate() {
            let alone = render(&frame.scene, &frame.input, &frame.settings, &control)
                .expect("the frame renders");
            let (xyz, report) = sequence.render_next(&control).expect("the frame renders");
            assert_eq!(
                bits(xyz),
                bits(&alone.xyz),
                "case {case}, frame {index} ({} pixels traced):\n{text}",
                report.traced_pixels
            );
            traced += report.traced_pixels;
            pixels += (settings.width * settings.height) as usize;
        }
    }
    eprintln!("traced {traced} of {pixels} pixels");
    // Coherence had something to do: not every pixel was traced again.
    assert!(traced < pixels, "{traced} of {pixels}");
}
