//! The shipped scenes compile, keep their structure, and round-trip
//! through the `.csd` exactly.

use std::path::{Path, PathBuf};

use portray_core::csd::{read_csd, write_csd};
use portray_core::scene::{compile_file, compile_text, CsgNode, CsgOperator, Scene, Shape};

fn scene_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(name)
}

/// The scene `text` compiles to, as a file `t.scn` in this folder.
fn compiled(text: &str) -> Scene {
    compile_text(text, "t.scn", Path::new(".")).unwrap()
}

/// Each object's box, as `[min x, min y, min z, max x, max y, max z]`.
fn object_bounds(scene: &Scene) -> Vec<[f64; 6]> {
    scene
        .objects
        .iter()
        .map(|object| object.bounds().to_array())
        .collect()
}

fn round_trip(name: &str) {
    let path = scene_path(name);
    let scene = compile_file(&path, name).expect("compiles");
    let directory = std::fs::canonicalize(path.parent().unwrap()).unwrap();
    let text = write_csd(&scene, Some(&directory));
    let read = read_csd(&text, "x.csd", Some(&directory)).expect("reads back");
    assert_eq!(
        read, scene,
        "{name}: reading the .csd gives the compiled scene"
    );
    assert_eq!(
        write_csd(&read, Some(&directory)),
        text,
        "{name}: compile -> read -> write is identical"
    );
}

#[test]
fn shipped_scenes_round_trip() {
    for name in ["glass8.scn", "everything.scn", "spotlit.scn"] {
        round_trip(name);
    }
}

#[test]
fn glass8_is_one_tree_of_five_leaves() {
    let scene = compile_file(&scene_path("glass8.scn"), "glass8.scn").unwrap();
    assert_eq!(scene.objects.len(), 4);
    let glass = &scene.objects[0];
    assert_eq!(
        glass.structure(),
        "((cone + cylinder) + (cylinder + (cone - cone)))"
    );
    assert_eq!(glass.leaf_count(), 5);
    // The liquid's cone and the glass's inner cone share apex and slope.
    let CsgNode::Leaf(liquid) = &scene.objects[1] else {
        panic!("liquid is one cone")
    };
    assert_eq!(liquid.shape, Shape::Cone);
    let material = &scene.materials[liquid.material];
    assert_eq!(material.transparency.unwrap().refractive_index, 1.36);
    assert_eq!(
        liquid.world_from_object.offset().to_array(),
        [0.0, 320.0, 0.0]
    );
}

#[test]
fn bounds_follow_the_operators() {
    let scene = compiled(
        "object is block at (0,0,0) & block at (3,0,0)\n\
         object is block at (0,0,0) & block at (1,0,0)\n\
         object is block at (0,0,0) scale (2,2,2) - sphere at (5,0,0) scale (4,4,4)\n\
         object is sphere at (10,0,0) + sphere at (-10,0,0)",
    );
    let bounds = object_bounds(&scene);
    assert!(
        scene.objects[0].bounds().is_empty(),
        "disjoint intersection is empty"
    );
    assert_eq!(bounds[1], [0.0, -1.0, -1.0, 1.0, 1.0, 1.0]);
    assert_eq!(
        bounds[2],
        [-2.0, -2.0, -2.0, 2.0, 2.0, 2.0],
        "difference keeps the left box"
    );
    assert_eq!(bounds[3], [-11.0, -1.0, -1.0, 11.0, 1.0, 1.0]);
    let CsgNode::Branch { operator, .. } = &scene.objects[2] else {
        panic!()
    };
    assert_eq!(*operator, CsgOperator::Difference);
}

#[test]
fn primitive_bounds_are_tight_under_rotation() {
    let scene = compiled(
        "object is cylinder at (0,0,0) scale (10,2,2) rotate (0,0,90)\n\
         object is cone at (0,0,0) scale (10,2,2) rotate (0,90,0)\n\
         object is sphere at (1,2,3) scale (1,2,3) rotate (0,0,90)",
    );
    let bounds = object_bounds(&scene);
    assert_eq!(bounds[0], [-2.0, 0.0, -2.0, 2.0, 10.0, 2.0]);
    // Ry(90) takes +X to -Z: apex at the origin, base disc at z = -10.
    assert_eq!(bounds[1], [-2.0, -2.0, -10.0, 2.0, 2.0, 0.0]);
    assert_eq!(bounds[2], [-1.0, 1.0, 0.0, 3.0, 3.0, 6.0]);
}

#[test]
fn class_instances_compose_transforms_and_override_attributes() {
    let scene = compiled(
        "class thing is shiny red sphere at (1, 0, 0) scale (2, 1, 1)\n\
         object is blue thing at (0, 10, 0) rotate (0, 0, 90)\n\
         object is thing at (0, 0, 0)",
    );
    let CsgNode::Leaf(first) = &scene.objects[0] else {
        panic!()
    };
    // Leaf: x -> 2x + 1; then the instance rotates +X to +Y and lifts by 10.
    let point = first
        .world_from_object
        .apply_point(portray_core::geometry::Vector3::new(1.0, 0.0, 0.0));
    assert!(
        (point.x - 0.0).abs() < 1e-12 && (point.y - 13.0).abs() < 1e-12,
        "{point:?}"
    );
    let first_material = scene.materials[first.material];
    assert_eq!(
        first_material.color.to_array(),
        [0.0, 0.0, 0.6],
        "instance colour overrides"
    );
    assert_eq!(first_material.specular, 0.6, "class shininess stays");
    let CsgNode::Leaf(second) = &scene.objects[1] else {
        panic!()
    };
    assert_eq!(
        scene.materials[second.material].color.to_array(),
        [0.6, 0.0, 0.0]
    );
}
