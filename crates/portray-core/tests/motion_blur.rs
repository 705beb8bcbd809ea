//! Motion blur (issue 23): a frame's time slices (`frame_slices`) and their
//! render (`render_slices`). One slice is the sharp render itself; slices
//! that are all the same scene give the picture of that scene; a blurred
//! frame is the same for any thread count, tile and region, and finite.

use std::path::PathBuf;

use portray_core::render::{
    frame_slices, render, render_slices, Blur, RenderControl, RenderSettings, Stillness, TimeSlice,
};
use portray_core::scene::{compile_file_frame, compile_text_at, Scene, Sequence};

mod common;
use common::{flat_input, Random};

/// A ball moving across the view fast (its x from -300 to 300 while frame
/// 1's 180° shutter at 24 fps is open), a still one behind, and a sized light
/// (so that the scene takes the distributed sampler even when sharp).
const MOVING: &str = "sequence frames 4 rate 24 shutter 180
camera at (0, 0, 1200)
ambient intensity 0.2 white
light sphere(40) intensity 4e5 white at (300, 500, 600)
object is white sphere at (expr(-300 + 28800 * t), 40, 0) scale (80, 80, 80)
object is gray sphere at (0, -60, -400) scale (120, 120, 120)
";

fn scene_file(name: &str, text: &str) -> PathBuf {
    let folder = std::env::temp_dir().join(format!("portray-motion-{}", std::process::id()));
    std::fs::create_dir_all(&folder).unwrap();
    let path = folder.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn settings() -> RenderSettings {
    RenderSettings {
        width: 48,
        height: 32,
        spp: 16,
        tile_size: 8,
        ..RenderSettings::default()
    }
}

fn rendered(scenes: &[Scene], settings: &RenderSettings) -> portray_core::render::Image {
    let inputs: Vec<_> = scenes.iter().map(flat_input).collect();
    let slices: Vec<TimeSlice<'_>> = scenes
        .iter()
        .zip(&inputs)
        .map(|(scene, input)| TimeSlice { scene, input })
        .collect();
    render_slices(&slices, settings, &RenderControl::default()).unwrap()
}

#[test]
fn a_moving_frame_is_cut_into_slices_at_the_middles_of_its_shutter() {
    let path = scene_file("moving.scn", MOVING);
    let slices = frame_slices(&path, "moving.scn", 2, None, 8).unwrap();
    assert_eq!(slices.blur, Blur::On);
    assert_eq!(slices.scenes.len(), 8);
    assert_eq!(slices.opening, 1.0 / 24.0);
    assert_eq!(slices.exposure, 1.0 / 48.0);
    for (slice, time) in slices.times.iter().enumerate() {
        let expected = 1.0 / 24.0 + (slice as f64 + 0.5) / 8.0 / 48.0;
        assert!((time - expected).abs() < 1e-15, "{slice}: {time}");
        let at = compile_text_at(MOVING, "moving.scn", path.parent().unwrap(), *time).unwrap();
        assert_eq!(at.scene.objects, slices.scenes[slice].objects);
    }
}

#[test]
fn a_frame_that_would_not_blur_is_its_sharp_frame() {
    let path = scene_file("still.scn", MOVING);
    let sharp = compile_file_frame(&path, "still.scn", 2, None)
        .unwrap()
        .scene;
    let closed = Sequence {
        frames: 4,
        rate: 24.0,
        shutter_degrees: 0.0,
    };
    let shut = frame_slices(&path, "still.scn", 2, Some(closed), 8).unwrap();
    assert_eq!(shut.blur, Blur::Off(Stillness::ClosedShutter));
    assert_eq!(shut.scenes, std::slice::from_ref(&sharp));
    let one = frame_slices(&path, "still.scn", 2, None, 1).unwrap();
    assert_eq!(one.blur, Blur::Off(Stillness::OneSample));
    assert_eq!(one.scenes, [sharp]);
    // Motion that has stopped before the frame: every slice is its model.
    let stopping = scene_file(
        "stopping.scn",
        "sequence frames 4 rate 24\nobject is sphere at spline(0: (0, 0, 0), 0.05: (9, 0, 0))",
    );
    let stopped = frame_slices(&stopping, "stopping.scn", 3, None, 8).unwrap();
    assert_eq!(stopped.blur, Blur::Off(Stillness::Still));
    assert_eq!(stopped.times, [2.0 / 24.0]);
    let moving = frame_slices(&stopping, "stopping.scn", 1, None, 8).unwrap();
    assert_eq!(moving.blur, Blur::On);
    let plain = scene_file("plain.scn", "object is sphere at (0, 0, 0)");
    let static_frame = frame_slices(&plain, "plain.scn", 1, None, 8).unwrap();
    assert_eq!(static_frame.blur, Blur::Off(Stillness::Static));
}

#[test]
fn an_error_while_the_shutter_is_open_names_the_time() {
    // The fog distance reaches 0 at t = 0.01 s, inside frame 1's shutter.
    let path = scene_file(
        "fading.scn",
        "sequence frames 2 rate 24\nfog expr(0.01 - t)",
    );
    let error = frame_slices(&path, "fading.scn", 1, None, 4).unwrap_err();
    assert!(
        error.message.ends_with("s, while its shutter is open)"),
        "{}",
        error.message
    );
    assert!(
        error.message.contains("(at frame 1, t = 0.0130208"),
        "{}",
        error.message
    );
}

#[test]
fn one_slice_is_the_sharp_render() {
    let path = scene_file("one.scn", MOVING);
    let sharp = compile_file_frame(&path, "one.scn", 2, None).unwrap().scene;
    let settings = settings();
    let alone = render(
        &sharp,
        &flat_input(&sharp),
        &settings,
        &RenderControl::default(),
    )
    .unwrap();
    assert_eq!(rendered(std::slice::from_ref(&sharp), &settings), alone);
}

#[test]
fn slices_that_are_all_one_scene_give_its_picture() {
    // Each sample is traced in some slice; when every slice is the same
    // scene, the picture is that scene's, bit for bit.
    let path = scene_file("same.scn", MOVING);
    let sharp = compile_file_frame(&path, "same.scn", 2, None)
        .unwrap()
        .scene;
    let settings = settings();
    let alone = render(
        &sharp,
        &flat_input(&sharp),
        &settings,
        &RenderControl::default(),
    )
    .unwrap();
    let copies = rendered(&vec![sharp; 5], &settings);
    assert_eq!(copies.xyz, alone.xyz);
    assert_eq!(copies.counters.primary_rays, alone.counters.primary_rays);
}

#[test]
fn a_blurred_frame_is_the_same_for_any_split_and_finite() {
    let path = scene_file("split.scn", MOVING);
    let slices = frame_slices(&path, "split.scn", 1, None, 16).unwrap();
    assert_eq!(slices.blur, Blur::On);
    let base = RenderSettings {
        threads: 1,
        ..settings()
    };
    let reference = rendered(&slices.scenes, &base);
    assert!(reference.xyz.iter().all(|value| value.is_finite()));
    assert_eq!(reference.counters.non_finite_samples, 0);
    assert_eq!(reference.counters.distributed_pixels, 48 * 32);
    assert_eq!(reference.counters.primary_rays, 48 * 32 * 16);
    for (threads, tile_size) in [(2, 8), (3, 5), (2, 1), (1, 64)] {
        let other = rendered(
            &slices.scenes,
            &RenderSettings {
                threads,
                tile_size,
                ..base
            },
        );
        assert_eq!(other.xyz, reference.xyz, "{threads} {tile_size}");
    }
    let region = portray_core::render::Region {
        x: 13,
        y: 5,
        width: 20,
        height: 17,
    };
    let corner = rendered(
        &slices.scenes,
        &RenderSettings {
            region: Some(region),
            ..base
        },
    );
    for row in 0..17 {
        let whole = ((5 + row) * 48 + 13) * 3;
        assert_eq!(
            corner.xyz[row * 20 * 3..(row + 1) * 20 * 3],
            reference.xyz[whole..whole + 20 * 3]
        );
    }
    // The blur shows: the moving ball's picture differs from any slice's.
    let first = rendered(&slices.scenes[..1], &base);
    assert_ne!(first.xyz, reference.xyz);
}

#[test]
fn slices_of_other_band_counts_are_refused() {
    let path = scene_file("bands.scn", MOVING);
    let slices = frame_slices(&path, "bands.scn", 1, None, 2).unwrap();
    let mut inputs: Vec<_> = slices.scenes.iter().map(flat_input).collect();
    inputs[1].xyz_weights = [vec![0.9, 0.9], vec![1.0, 1.0], vec![1.1, 1.1]];
    inputs[1].materials = vec![vec![0.7, 0.7]; slices.scenes[1].materials.len()];
    inputs[1].lights = vec![vec![1.0, 1.0]; slices.scenes[1].lights.len()];
    inputs[1].ambient = vec![1.0, 1.0];
    inputs[1].background = vec![0.1, 0.1];
    let time_slices: Vec<TimeSlice<'_>> = slices
        .scenes
        .iter()
        .zip(&inputs)
        .map(|(scene, input)| TimeSlice { scene, input })
        .collect();
    let error = render_slices(&time_slices, &settings(), &RenderControl::default()).unwrap_err();
    assert_eq!(
        error.to_string(),
        "every time slice must have the same band count"
    );
    assert_eq!(
        render_slices(&[], &settings(), &RenderControl::default())
            .unwrap_err()
            .to_string(),
        "a frame needs at least one time slice"
    );
}

/// A seeded scene whose camera, objects, lights and fog move at random
/// speeds (some far faster than anything sensible).
fn random_moving_scene(random: &mut Random) -> String {
    let speed = |random: &mut Random| {
        let magnitude = random.log_range(1.0, 1e7);
        if random.next() % 2 == 0 {
            magnitude
        } else {
            -magnitude
        }
    };
    let mut text = format!(
        "camera at (expr({:.3} * t), 200, 3000)\ntarget at (0, 0, 0)\n",
        speed(random) * 1e-3
    );
    if random.next() % 2 == 0 {
        text.push_str("aperture 2\n");
    }
    if random.next() % 3 == 0 {
        text.push_str(&format!(
            "fog expr(5000 + {:.3} * t)\n",
            speed(random).abs()
        ));
    }
    let light = random.pick(&["point", "sphere(50)", "fill point", "rectangle(80, 40)"]);
    text.push_str(&format!(
        "light {light} intensity expr(4e6 + {:.1} * t) white at (expr(400 + {:.3} * t), 900, 900){}\n",
        speed(random).abs(),
        speed(random),
        if light.starts_with("rectangle") {
            " toward (0, 0, 0)"
        } else {
            ""
        }
    ));
    for _ in 0..1 + random.next() % 4 {
        let shape = random.pick(&["sphere", "block", "cylinder", "cone"]);
        let finish = random.pick(&[
            "shiny smooth",
            "dull",
            "glossy shiny rough",
            "smoothest shiny",
        ]);
        text.push_str(&format!(
            "object is {finish} white {shape} at (expr({:.2} + {:.3} * t), expr({:.3} * t), {:.2}) \
             scale (100, 100, 100)\n",
            random.range(-500.0, 500.0),
            speed(random),
            speed(random) * 1e-2,
            random.range(-500.0, 500.0),
        ));
    }
    text
}

#[test]
fn random_moving_scenes_blur_to_finite_pictures() {
    let mut random = Random(0x0b1e_7713);
    let directory = std::env::temp_dir();
    for case in 0..40 {
        let text = random_moving_scene(&mut random);
        let exposure = random.log_range(1e-4, 0.5);
        let count = 1 + (random.next() % 16) as u32;
        let scenes: Vec<Scene> = (0..count)
            .map(|slice| {
                let seconds = exposure * (f64::from(slice) + 0.5) / f64::from(count);
                compile_text_at(&text, "random.scn", &directory, seconds)
                    .unwrap_or_else(|error| panic!("{case}: {error}\n{text}"))
                    .scene
            })
            .collect();
        let settings = RenderSettings {
            width: 24,
            height: 16,
            spp: 16,
            ..RenderSettings::default()
        };
        let image = rendered(&scenes, &settings);
        assert!(
            image
                .xyz
                .iter()
                .all(|value| value.is_finite() && *value >= 0.0),
            "{case}\n{text}"
        );
        assert_eq!(image.counters.non_finite_samples, 0, "{case}\n{text}");
    }
}
