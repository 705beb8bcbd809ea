//! The binary `.csd` reads back exactly (bit for bit, every field) what
//! the text form says, for the shipped scenes and for seeded random
//! scenes; text -> binary -> text is byte-identical; every check of the
//! reader fires on the binary form too; and damaged or hostile files are
//! refused with one error, never a panic or a huge allocation.
//!
//! The offsets and the checksum here are worked out from
//! docs/csd-format.md ("The binary form"), not from the reader's code.

use std::path::{Path, PathBuf};

use portray_core::csd::{
    read_binary_csd, read_csd, read_csd_file, write_binary_csd, write_binary_csd_to, write_csd,
};
use portray_core::geometry::{Affine3, Bounds3, Vector3};
use portray_core::scene::model::{
    Ambient, Camera, Color, CsgNode, CsgOperator, Fog, Lens, Light, LightKind, Material, Primitive,
    Scene, Shape, Transparency,
};
use portray_core::scene::{compile_file, compile_text};

fn scene_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(name)
}

/// Every field of a scene, each double by its shortest round-trip
/// digits (so `-0.0` differs from `0.0`): equal strings, equal bits.
fn bits(scene: &Scene) -> String {
    format!("{scene:?}")
}

/// A small seeded generator (SplitMix64).
struct Random(u64);

impl Random {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn below(&mut self, bound: usize) -> usize {
        (self.next() % bound as u64) as usize
    }

    fn uniform(&mut self, low: f64, high: f64) -> f64 {
        low + (high - low) * (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A number of any length: whole, short decimals, or full doubles.
    fn number(&mut self, low: f64, high: f64) -> f64 {
        let value = self.uniform(low, high);
        match self.below(3) {
            0 => value.round(),
            1 => (value * 100.0).round() / 100.0,
            _ => value,
        }
    }

    fn point(&mut self) -> Vector3 {
        Vector3::new(
            self.number(-1e4, 1e4),
            self.number(-1e4, 1e4),
            self.number(-1e4, 1e4),
        )
    }

    fn color(&mut self) -> Color {
        Color {
            red: self.number(0.0, 1.0),
            green: self.number(0.0, 1.0),
            blue: self.number(0.0, 1.0),
        }
    }
}

fn random_leaf(random: &mut Random, materials: usize) -> CsgNode {
    let rotation = if random.below(2) == 0 {
        Vector3::new(
            90.0 * random.below(4) as f64,
            90.0 * random.below(4) as f64,
            0.0,
        )
    } else {
        Vector3::new(
            random.number(-180.0, 180.0),
            random.number(-180.0, 180.0),
            random.number(-180.0, 180.0),
        )
    };
    let scale = Vector3::new(
        random.number(0.5, 500.0).max(0.5),
        random.number(0.5, 500.0).max(0.5),
        random.number(0.5, 500.0).max(0.5),
    );
    let world_from_object = Affine3::instance(random.point(), scale, rotation);
    let object_from_world = world_from_object.inverse().expect("invertible");
    let shape = Shape::ALL[random.below(4)];
    let mut bounds = shape.bounds(&world_from_object);
    if random.below(4) == 0 {
        // Enlarged by hand, as the format allows.
        let pad = random.number(0.0, 50.0);
        bounds = Bounds3::new(
            bounds.min - Vector3::new(pad, pad, pad),
            bounds.max + Vector3::new(pad, pad, pad),
        );
    }
    CsgNode::Leaf(Primitive {
        shape,
        material: random.below(materials),
        world_from_object,
        object_from_world,
        bounds,
    })
}

fn random_tree(random: &mut Random, materials: usize, depth: usize) -> CsgNode {
    if depth == 0 || random.below(3) == 0 {
        return random_leaf(random, materials);
    }
    let left = random_tree(random, materials, depth - 1);
    let right = random_tree(random, materials, depth - 1);
    let operator = [
        CsgOperator::Union,
        CsgOperator::Intersection,
        CsgOperator::Difference,
    ][random.below(3)];
    let bounds = operator.combine_bounds(&left.bounds(), &right.bounds());
    CsgNode::Branch {
        operator,
        left: Box::new(left),
        right: Box::new(right),
        bounds,
    }
}

/// A scene of every kind of record, from `seed`.
fn random_scene(seed: u64) -> Scene {
    let mut random = Random(seed);
    let lights = (0..random.below(5))
        .map(|_| {
            let position = random.point();
            let toward = position + Vector3::new(random.number(1.0, 100.0), -50.0, 3.0);
            let kind = match random.below(5) {
                0 => LightKind::Point,
                1 => LightKind::Beam { toward },
                2 => LightKind::Sphere {
                    radius: random.number(1.0, 300.0).max(1.0),
                },
                3 => LightKind::Rectangle {
                    toward,
                    width: random.number(1.0, 2000.0).max(1.0),
                    height: random.number(1.0, 2000.0).max(1.0),
                },
                _ => LightKind::Spot {
                    toward,
                    concentration: random.number(0.0, 40.0),
                    angle_degrees: random.number(1.0, 89.0),
                },
            };
            Light {
                kind,
                fill: random.below(2) == 0,
                intensity: random.number(0.0, 1e7),
                color: random.color(),
                position,
            }
        })
        .collect();
    let materials: Vec<Material> = (0..1 + random.below(5))
        .map(|_| {
            let specular = random.number(0.0, 1.0);
            Material {
                specular,
                diffuse: 1.0 - specular,
                roughness: random.number(0.01, 1.0).max(0.01),
                pure: random.below(2) == 0,
                color: random.color(),
                transparency: (random.below(2) == 0).then(|| Transparency {
                    half_distance: random.number(1.0, 5000.0).max(1.0),
                    refractive_index: random.number(1.0, 2.5).max(1.0),
                }),
                glossy: random.below(2) == 0,
            }
        })
        .collect();
    let objects = (0..1 + random.below(30))
        .map(|_| random_tree(&mut random, materials.len(), 4))
        .collect();
    let position = random.point();
    let target = position + Vector3::new(10.0, random.number(-100.0, 100.0), -500.0);
    let lens = (random.below(2) == 0).then(|| Lens {
        f_number: random.number(0.5, 22.0).max(0.5),
        focus: position + Vector3::new(random.number(-50.0, 50.0), 7.0, -random.number(1.0, 1e4)),
    });
    Scene {
        camera: Camera {
            position,
            target,
            focal_length: random.number(10.0, 200.0),
            lens,
        },
        ambient: Ambient {
            intensity: random.number(0.0, 1.0),
            color: random.color(),
        },
        background: random.color(),
        fog: (random.below(2) == 0).then(|| Fog {
            distance: random.number(100.0, 1e5),
        }),
        lights,
        materials,
        objects,
        source: (random.below(2) == 0).then(|| PathBuf::from("/scenes/random scene.scn")),
        includes: (0..random.below(3))
            .map(|index| PathBuf::from(format!("/scenes/lib/part {index}.inc")))
            .collect(),
    }
}

/// The scene the text of `scene` reads as, and that text; then checks that
/// its binary form reads as the same bits and writes the same text.
fn check_forms_agree(scene: &Scene, directory: Option<&Path>, name: &str) {
    let text = write_csd(scene, directory);
    let from_text = read_csd(&text, "x.csd", directory).expect("the text reads");
    let binary = write_binary_csd(scene, directory);
    let from_binary = read_binary_csd(&binary, "x.csd", directory).expect("the binary reads");
    assert_eq!(
        bits(&from_binary),
        bits(&from_text),
        "{name}: the binary form reads as the text says"
    );
    assert_eq!(
        write_csd(&from_binary, directory),
        text,
        "{name}: binary -> text is the text"
    );
    let again = write_binary_csd(&from_text, directory);
    assert_eq!(again, binary, "{name}: text -> binary is the binary");
    let mut streamed = Vec::new();
    let written = write_binary_csd_to(scene, directory, &mut streamed).expect("writes");
    assert_eq!(written, binary.len() as u64);
    assert_eq!(streamed, binary);
}

#[test]
fn shipped_scenes_read_the_same_in_both_forms() {
    let folder = scratch("shipped");
    for name in [
        "glass8",
        "everything",
        "spotlit",
        "dof",
        "soft-shadows",
        "glossy",
        "distributed",
    ] {
        let path = scene_path(&format!("{name}.scn"));
        let scene = compile_file(&path, name).expect("compiles");
        let directory = std::fs::canonicalize(path.parent().unwrap()).unwrap();
        check_forms_agree(&scene, Some(&directory), name);
        // And as files, which the reader tells apart by their first bytes.
        let text = folder.join(format!("{name}.csd"));
        let binary = folder.join(format!("{name}-binary.csd"));
        std::fs::write(&text, write_csd(&scene, Some(&folder))).unwrap();
        std::fs::write(&binary, write_binary_csd(&scene, Some(&folder))).unwrap();
        let from_text = read_csd_file(&text, "t.csd", Some(&folder)).expect("reads");
        let from_binary = read_csd_file(&binary, "b.csd", Some(&folder)).expect("reads");
        assert_eq!(bits(&from_binary), bits(&from_text), "{name}");
        assert_eq!(
            from_text.source.as_deref(),
            Some(path.canonicalize().unwrap().as_path())
        );
    }
}

#[test]
fn seeded_random_scenes_read_the_same_in_both_forms() {
    for seed in 0..300 {
        let scene = random_scene(seed);
        check_forms_agree(&scene, None, &format!("seed {seed}"));
        check_forms_agree(&scene, Some(Path::new("/scenes")), &format!("seed {seed}"));
    }
}

#[test]
fn large_scenes_read_the_same_in_both_forms() {
    // More primitives than one round of the reader holds.
    let mut text = String::from("camera at (0, 10, 400)\n");
    for index in 0..40_000 {
        text.push_str(&format!(
            "object is shiny red sphere at ({}.25, 1, {}) scale (1.5, 1.5, {}.75)\n",
            index % 100,
            index / 100,
            index % 7 + 1
        ));
    }
    text.push_str(
        "class thing is (sphere at (0, 0, 0) + block at (1, 2, 3)) - cone at (0, 1, 0)\n\
         object is red thing at (5, 5, 5)\n",
    );
    let scene = compile_text(&text, "big.scn", Path::new(".")).expect("compiles");
    check_forms_agree(&scene, None, "40,001 primitives");
}

/// The offsets of the binary form's sections (docs/csd-format.md).
struct Offsets {
    globals: usize,
    lights: usize,
    materials: usize,
    nodes: usize,
    primitives: usize,
    boxes: usize,
}

fn u64_at(bytes: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap())
}

fn u32_at(bytes: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap())
}

fn offsets(bytes: &[u8]) -> Offsets {
    let path_bytes = u64_at(bytes, 24) as usize;
    let (lights, materials) = (u32_at(bytes, 32) as usize, u32_at(bytes, 36) as usize);
    let (nodes, primitives) = (u64_at(bytes, 40) as usize, u64_at(bytes, 48) as usize);
    let globals = 64 + path_bytes.div_ceil(8) * 8;
    let lights_at = globals + 168;
    let materials_at = lights_at + 104 * lights;
    let nodes_at = materials_at + 72 * materials;
    let primitives_at = nodes_at + nodes.div_ceil(8) * 8;
    Offsets {
        globals,
        lights: lights_at,
        materials: materials_at,
        nodes: nodes_at,
        primitives: primitives_at,
        boxes: primitives_at + 248 * primitives,
    }
}

/// Writes the checksum again after an edit, as the format defines it.
fn reseal(bytes: &mut [u8]) {
    let end = bytes.len() - 8;
    let mut sum = 0u64;
    for (index, word) in bytes[..end].chunks_exact(8).enumerate() {
        let word = u64::from_le_bytes(word.try_into().unwrap());
        let index = index as u64;
        sum = sum.wrapping_add(
            (word ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15)).wrapping_mul(0xD6E8_FEB8_6659_FD93),
        );
    }
    bytes[end..].copy_from_slice(&sum.to_le_bytes());
}

fn set_f64(bytes: &mut [u8], at: usize, value: f64) {
    bytes[at..at + 8].copy_from_slice(&value.to_le_bytes());
}

fn glass8() -> (Scene, Vec<u8>) {
    let scene = compile_file(&scene_path("glass8.scn"), "glass8.scn").expect("compiles");
    let bytes = write_binary_csd(&scene, None);
    (scene, bytes)
}

/// The error reading `bytes`, edited by `edit` and sealed again.
fn refusal(edit: impl FnOnce(&mut Vec<u8>, &Offsets)) -> String {
    let (_, mut bytes) = glass8();
    let at = offsets(&bytes);
    edit(&mut bytes, &at);
    reseal(&mut bytes);
    read_binary_csd(&bytes, "x.csd", None)
        .expect_err("must be refused")
        .to_string()
}

fn assert_refused(message: &str, start: &str, words: &str) {
    assert!(message.starts_with(start), "{message}");
    assert!(message.contains(words), "{message}");
}

#[test]
fn every_check_fires_on_the_binary_form() {
    let (scene, _) = glass8();
    let text = write_csd(&scene, None);
    // The same damage in the text names the same problem, by its line.
    let text_refusal = |line: &str, replacement: &str| {
        let edited = text.replacen(line, replacement, 1);
        assert_ne!(edited, text);
        read_csd(&edited, "x.csd", None)
            .expect_err("refused")
            .message
    };

    let message = refusal(|bytes, at| {
        let position: Vec<u8> = bytes[at.globals..at.globals + 24].to_vec();
        bytes[at.globals + 24..at.globals + 48].copy_from_slice(&position);
    });
    assert_refused(
        &message,
        "x.csd: camera 0: ",
        "the camera and the target are the same point",
    );
    assert!(message.ends_with(&text_refusal(
        "C 0 1500 4000 0 400 0",
        "C 0 1500 4000 0 1500 4000"
    )));

    let message = refusal(|bytes, at| set_f64(bytes, at.globals + 48, -1.0));
    assert_refused(
        &message,
        "x.csd: camera 0: ",
        "found -1 for the focal length, expected a number greater than 0",
    );
    let message = refusal(|bytes, at| set_f64(bytes, at.globals + 96, f64::NAN));
    assert_refused(
        &message,
        "x.csd: ambient 0: ",
        "found NaN, expected a finite number",
    );
    let message = refusal(|bytes, at| set_f64(bytes, at.globals + 128, 2e30));
    assert_refused(
        &message,
        "x.csd: background 0: ",
        "beyond the 1e30 that the tracer can represent",
    );
    let message = refusal(|bytes, at| bytes[at.globals + 152] = 2);
    assert_refused(&message, "x.csd: fog 0: ", "found the fog flag 2");
    let message = refusal(|bytes, at| bytes[at.globals + 56] = 1);
    assert_refused(&message, "x.csd: lens 0: ", "found 0 for the f-number");

    // Light 0 is a beam: kind, fill, then I r g b x y z tx ty tz.
    let message = refusal(|bytes, at| {
        let position: Vec<u8> = bytes[at.lights + 40..at.lights + 64].to_vec();
        bytes[at.lights + 64..at.lights + 88].copy_from_slice(&position);
    });
    assert_refused(
        &message,
        "x.csd: light 0: ",
        "the light points toward its own position",
    );
    let message = refusal(|bytes, at| bytes[at.lights] = 9);
    assert_refused(&message, "x.csd: light 0: ", "found the light type 9");
    let message = refusal(|bytes, at| bytes[at.lights + 4] = 3);
    assert_refused(
        &message,
        "x.csd: light 0: ",
        "found the flag 3, expected 0 or 1",
    );
    let message = refusal(|bytes, at| set_f64(bytes, at.lights + 8, -0.5));
    assert_refused(
        &message,
        "x.csd: light 0: ",
        "found -0.5 for the light intensity",
    );
    let message = refusal(|bytes, at| set_f64(bytes, at.lights + 96, 1.0));
    assert_refused(
        &message,
        "x.csd: light 0: ",
        "a beam light uses 10 numbers; expected the rest zero",
    );

    // Material 0 is glass: kind, flags, KS KD m r g b h n.
    let message = refusal(|bytes, at| set_f64(bytes, at.materials + 24, 0.0));
    assert_refused(
        &message,
        "x.csd: material 0: ",
        "found 0 for the roughness, expected a number greater than 0",
    );
    let message = refusal(|bytes, at| set_f64(bytes, at.materials + 64, 0.5));
    assert_refused(
        &message,
        "x.csd: material 0: ",
        "found the refractive index 0.5, expected at least 1",
    );
    let message = refusal(|bytes, at| set_f64(bytes, at.materials + 56, -3.0));
    assert_refused(
        &message,
        "x.csd: material 0: ",
        "found -3 for the half-distance",
    );
    let message = refusal(|bytes, at| bytes[at.materials] = 4);
    assert_refused(&message, "x.csd: material 0: ", "found the material type 4");
    let message = refusal(|bytes, at| set_f64(bytes, at.materials + 2 * 72 + 56, 1.5));
    assert_refused(
        &message,
        "x.csd: material 2: ",
        "an opaque material has no half-distance",
    );

    // Primitive 0: shape, material, 12 + 12 matrix entries, box.
    let p = |at: &Offsets, field: usize| at.primitives + 8 + 8 * field;
    let message = refusal(|bytes, at| bytes[at.primitives] = 7);
    assert_refused(&message, "x.csd: primitive 0: ", "found the shape code 7");
    let message = refusal(|bytes, at| bytes[at.primitives + 4] = 99);
    assert_refused(
        &message,
        "x.csd: primitive 0: ",
        "the primitive uses material 99, but only 3 M line(s) come before it",
    );
    let message = refusal(|bytes, at| {
        let value = f64::from_le_bytes(bytes[p(at, 13)..p(at, 13) + 8].try_into().unwrap());
        set_f64(bytes, p(at, 13), value * 1.01);
    });
    assert_refused(
        &message,
        "x.csd: primitive 0: ",
        "the second matrix is not the inverse of the first",
    );
    let message = refusal(|bytes, at| set_f64(bytes, p(at, 24), -100.0));
    assert_refused(
        &message,
        "x.csd: primitive 0: ",
        "does not contain its geometry",
    );
    let message = refusal(|bytes, at| set_f64(bytes, p(at, 3), 2e30));
    assert_refused(
        &message,
        "x.csd: primitive 0: ",
        "the primitive's matrices: the placement stretches or moves",
    );
    let message = refusal(|bytes, at| set_f64(bytes, p(at, 5), f64::INFINITY));
    assert_refused(
        &message,
        "x.csd: primitive 0: ",
        "found inf, expected a finite number",
    );
    let message = refusal(|bytes, at| set_f64(bytes, p(at, 27), f64::INFINITY));
    assert_refused(
        &message,
        "x.csd: primitive 0: ",
        "a non-empty box must have finite bounds",
    );

    // The glass's nodes: P P + P P P - + + O, then three P O.
    let message = refusal(|bytes, at| bytes[at.nodes + 2] = b'X');
    assert_refused(&message, "x.csd: node 2: ", "found the node code 0x58");
    let message = refusal(|bytes, at| bytes.swap(at.nodes + 1, at.nodes + 2));
    assert_refused(
        &message,
        "x.csd: node 1: ",
        "the operator '+' needs two operands before it",
    );
    let message = refusal(|bytes, at| bytes.swap(at.nodes + 9, at.nodes + 10));
    assert_refused(
        &message,
        "x.csd: node 10: ",
        "an object needs exactly one finished CSG tree before it, found 2",
    );
    let message = refusal(|bytes, at| set_f64(bytes, at.boxes + 24, 10.0));
    assert_refused(&message, "x.csd: node 2: ", "does not contain its geometry");
    let message = refusal(|bytes, at| set_f64(bytes, at.boxes + 4 * 48 + 24, 1e4));
    assert_refused(
        &message,
        "x.csd: node 9: ",
        "the object's box differs from the box of its root node",
    );
    let message = refusal(|bytes, at| bytes[at.nodes + 15] = b'P');
    assert_refused(
        &message,
        "x.csd: node 16: ",
        "the table ends with 2 CSG node(s) not closed by an O code",
    );

    // The header.
    let message = refusal(|bytes, _| bytes[16] = 2);
    assert_refused(
        &message,
        "x.csd: header 0: ",
        "format version 2, but this portray reads version 1",
    );
    let message = refusal(|bytes, _| bytes[20] = 1);
    assert_refused(
        &message,
        "x.csd: header 0: ",
        "found the flags 1, expected 0",
    );
}

#[test]
fn the_checks_of_lenses_sized_lights_and_glossy_fire_on_the_binary_form() {
    let path = scene_path("distributed.scn");
    let scene = compile_file(&path, "distributed.scn").expect("compiles");
    assert!(scene.camera.lens.is_some());
    assert!(scene.materials.iter().any(|material| material.glossy));
    let bytes = write_binary_csd(&scene, None);
    let at = offsets(&bytes);
    let read = |edit: &dyn Fn(&mut Vec<u8>)| {
        let mut edited = bytes.clone();
        edit(&mut edited);
        reseal(&mut edited);
        read_binary_csd(&edited, "x.csd", None)
            .expect_err("refused")
            .to_string()
    };
    // The lens: f-number, focus.
    let message = read(&|bytes| set_f64(bytes, at.globals + 64, 0.0));
    assert_refused(
        &message,
        "x.csd: lens 0: ",
        "found 0 for the f-number, expected a number greater than 0",
    );
    let message = read(&|bytes| {
        let position: Vec<u8> = bytes[at.globals..at.globals + 24].to_vec();
        bytes[at.globals + 72..at.globals + 96].copy_from_slice(&position);
    });
    assert_refused(
        &message,
        "x.csd: lens 0: ",
        "the focus point must lie in front of the camera",
    );
    let message = read(&|bytes| bytes[at.globals + 56] = 2);
    assert_refused(&message, "x.csd: lens 0: ", "found the lens flag 2");
    // Each sized light's size.
    let lights = u32_at(&bytes, 32) as usize;
    let mut sized = 0;
    for index in 0..lights {
        let record = at.lights + 104 * index;
        let (field, words) = match u32_at(&bytes, record) {
            3 => (7, "sphere light's radius"),
            4 => (11, "rectangle light's height"),
            _ => continue,
        };
        sized += 1;
        let message = read(&|bytes| set_f64(bytes, record + 8 + 8 * field, 1e-31));
        assert_refused(
            &message,
            &format!("x.csd: light {index}: "),
            &format!("found 1e-31 for the {words}, below the 1e-30"),
        );
    }
    assert!(sized >= 2, "the scene has a sphere and a rectangle light");
    let message = read(&|bytes| bytes[at.materials + 4] = 4);
    assert_refused(
        &message,
        "x.csd: material 0: ",
        "found the material flags 4",
    );
}

#[test]
fn a_tree_deeper_than_the_compiler_allows_is_refused() {
    let (scene, _) = glass8();
    let CsgNode::Leaf(leaf) = scene.objects[1].clone() else {
        panic!("the liquid is one cone");
    };
    let mut tree = CsgNode::Leaf(leaf.clone());
    for _ in 0..256 {
        tree = CsgNode::Branch {
            operator: CsgOperator::Union,
            left: Box::new(tree),
            right: Box::new(CsgNode::Leaf(leaf.clone())),
            bounds: leaf.bounds,
        };
    }
    let deep = Scene {
        objects: vec![tree],
        ..scene
    };
    let message = read_binary_csd(&write_binary_csd(&deep, None), "x.csd", None)
        .expect_err("too deep")
        .to_string();
    assert_refused(
        &message,
        "x.csd: node 512: ",
        "this operator makes a CSG tree 257 levels deep; expected at most 256",
    );
}

#[test]
fn damaged_and_hostile_files_are_refused_with_one_error() {
    let mut random = Random(2026);
    let bases = [glass8().1, write_binary_csd(&random_scene(7), None)];
    for base in &bases {
        assert!(read_binary_csd(base, "x.csd", None).is_ok());
        for _ in 0..400 {
            let length = random.below(base.len());
            let message = read_binary_csd(&base[..length], "x.csd", None)
                .expect_err("a truncated file")
                .to_string();
            assert!(
                message.contains("truncated") || message.contains("first 16 bytes"),
                "{length}: {message}"
            );
        }
        for round in 0..1500 {
            let mut bytes = base.clone();
            for _ in 0..1 + round % 3 {
                let at = random.below(bytes.len());
                bytes[at] ^= 1 + random.below(255) as u8;
            }
            let error = read_binary_csd(&bytes, "x.csd", None).expect_err("a changed byte");
            assert!(
                error.record.is_some() || error.message.contains("first 16 bytes"),
                "{error}"
            );
        }
        // Changed and sealed again: never a panic, and whatever loads
        // writes itself back the same.
        for _ in 0..1500 {
            let mut bytes = base.clone();
            let at = random.below(bytes.len() - 8);
            bytes[at] ^= 1 + random.below(255) as u8;
            reseal(&mut bytes);
            if let Ok(scene) = read_binary_csd(&bytes, "x.csd", None) {
                let again = write_binary_csd(&scene, None);
                let reread = read_binary_csd(&again, "x.csd", None).expect("reads");
                assert_eq!(bits(&reread), bits(&scene));
            }
        }
    }
    // Counts far beyond the file: refused from the header, before any
    // allocation they would ask for.
    for (at, value) in [
        (48, 1u64 << 60),
        (40, u64::MAX),
        (24, 1 << 40),
        (32, u64::MAX),
    ] {
        let mut bytes = bases[0].clone();
        bytes[at..at + 8].copy_from_slice(&value.to_le_bytes());
        reseal(&mut bytes);
        let message = read_binary_csd(&bytes, "x.csd", None)
            .expect_err("hostile counts")
            .to_string();
        assert!(message.contains("truncated or damaged"), "{message}");
    }
}

/// A fresh folder for one test's files.
fn scratch(name: &str) -> PathBuf {
    let folder =
        std::env::temp_dir().join(format!("portray-csd-binary-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&folder);
    std::fs::create_dir_all(&folder).expect("makes a folder");
    folder.canonicalize().unwrap()
}
