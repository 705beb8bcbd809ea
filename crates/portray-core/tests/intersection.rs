//! Robust intersection: analytic hits, CSG on real primitives, and
//! pbrt-style re-intersection tests over random primitives and transforms
//! with coordinates from 1e-6 to 1e6.

use portray_core::geometry::{Affine3, Vector3};
use portray_core::render::{shape_spans, Ray, World};
use portray_core::scene::{compile_text, Shape};

mod common;
use common::Random;

#[test]
fn unit_sphere_hits_at_known_distances() {
    let spans = shape_spans(
        Shape::Sphere,
        0,
        Vector3::new(0.0, 0.0, 5.0),
        Vector3::new(0.0, 0.0, -1.0),
    );
    assert_eq!(spans.len(), 1);
    assert_eq!((spans[0].enter.t, spans[0].exit.t), (4.0, 6.0));
    let tangent = shape_spans(
        Shape::Sphere,
        0,
        Vector3::new(1.0, 0.0, 5.0),
        Vector3::new(0.0, 0.0, -1.0),
    );
    assert!(
        tangent.is_empty(),
        "a tangent ray touches but does not enter"
    );
}

#[test]
fn cylinder_cone_and_block_spans() {
    // The spans' (enter, exit) distances along a ray `origin + t direction`.
    let along = |shape, origin: [f64; 3], direction: [f64; 3]| {
        shape_spans(
            shape,
            0,
            Vector3::from_array(origin),
            Vector3::from_array(direction),
        )
        .iter()
        .map(|s| (s.enter.t, s.exit.t))
        .collect::<Vec<_>>()
    };
    let (x, z) = ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0]);
    // Along the axis: through both caps.
    assert_eq!(
        along(Shape::Cylinder, [-1.0, 0.0, 0.0], x),
        vec![(1.0, 2.0)]
    );
    // Across: through the side at x = 0.5.
    assert_eq!(
        along(Shape::Cylinder, [0.5, 0.0, -3.0], z),
        vec![(2.0, 4.0)]
    );
    // The cone at x = 0.5 has radius 0.5.
    assert_eq!(along(Shape::Cone, [0.5, 0.0, -3.0], z), vec![(2.5, 3.5)]);
    // Along the cone's axis from behind the apex: apex to base cap.
    assert_eq!(along(Shape::Cone, [-2.0, 0.0, 0.0], x), vec![(2.0, 3.0)]);
    // The other nappe (x < 0) is not part of the solid.
    assert!(along(Shape::Cone, [-0.5, 0.0, -3.0], z).is_empty());
    assert_eq!(along(Shape::Block, [0.5, 0.5, -3.0], z), vec![(2.0, 4.0)]);
}

fn world_of(text: &str) -> World {
    World::new(&compile_text(text, "t.scn", std::path::Path::new(".")).expect("compiles"))
}

fn object_ts(world: &World, origin: Vector3, direction: Vector3) -> Vec<(f64, f64)> {
    let ray = Ray::new(origin, direction);
    world
        .object_spans(0, &ray, 0.0, f64::INFINITY)
        .iter()
        .map(|s| (s.enter.t, s.exit.t))
        .collect()
}

#[test]
fn csg_truth_tables_on_real_primitives() {
    // Two unit-radius spheres centred at x = 0 and x = 1, seen along x from x = -5.
    let origin = Vector3::new(-5.0, 0.0, 0.0);
    let x = Vector3::new(1.0, 0.0, 0.0);
    let union = world_of("object is sphere at (0,0,0) + sphere at (1,0,0)");
    assert_eq!(object_ts(&union, origin, x), vec![(4.0, 7.0)]);
    let intersection = world_of("object is sphere at (0,0,0) & sphere at (1,0,0)");
    assert_eq!(object_ts(&intersection, origin, x), vec![(5.0, 6.0)]);
    let difference = world_of("object is sphere at (0,0,0) - sphere at (1,0,0)");
    assert_eq!(object_ts(&difference, origin, x), vec![(4.0, 5.0)]);
    let reversed = world_of("object is sphere at (1,0,0) - sphere at (0,0,0)");
    assert_eq!(object_ts(&reversed, origin, x), vec![(6.0, 7.0)]);
    // A ray that misses one operand.
    let above = Vector3::new(-5.0, 0.0, 0.0) + Vector3::new(0.0, 0.0, 0.0);
    let disjoint = world_of("object is sphere at (0,0,0) & sphere at (0,5,0)");
    assert!(object_ts(&disjoint, above, x).is_empty());
    // Difference flips the normal of the subtracted surface: at t = 5 the
    // exit is the second sphere's surface, whose solid normal points -x.
    let ray = Ray::new(origin, x);
    let spans = difference.object_spans(0, &ray, 0.0, f64::INFINITY);
    let normal = difference.normal(&ray, &spans[0].exit);
    assert!(
        (normal - Vector3::new(1.0, 0.0, 0.0)).length() < 1e-12,
        "{normal:?}"
    );
}

fn random_transform(random: &mut Random) -> Affine3 {
    let magnitude = random.log_range(1e-6, 1e6);
    let at = Vector3::new(
        random.range(-1.0, 1.0),
        random.range(-1.0, 1.0),
        random.range(-1.0, 1.0),
    ) * magnitude;
    let base = random.log_range(1e-6, 1e6);
    let scale = Vector3::new(
        base * random.log_range(0.2, 5.0),
        base * random.log_range(0.2, 5.0),
        base * random.log_range(0.2, 5.0),
    );
    let rotate = Vector3::new(
        random.range(-180.0, 180.0),
        random.range(-180.0, 180.0),
        random.range(-180.0, 180.0),
    );
    Affine3::instance(at, scale, rotate)
}

/// Rays leave a hit point of a random primitive in random directions into
/// the outside: none may hit that surface again at once, across scales
/// from 1e-6 to 1e6.
#[test]
fn spawned_rays_never_re_hit_the_surface_they_left() {
    let mut random = Random(1984);
    let mut checked = 0;
    for case in 0..4000 {
        let shape = Shape::ALL[case % 4];
        let world_from_object = random_transform(&mut random);
        let Some(object_from_world) = world_from_object.inverse() else {
            continue;
        };
        let bounds = shape.bounds(&world_from_object);
        let size = (bounds.max - bounds.min).length();
        let centre = (bounds.min + bounds.max) * 0.5;
        let origin = centre - random.direction() * (size * 3.0);
        let toward = centre
            + Vector3::new(
                random.range(-0.2, 0.2),
                random.range(-0.2, 0.2),
                random.range(-0.2, 0.2),
            ) * size;
        let direction = {
            let d = toward - origin;
            d * (1.0 / d.length())
        };
        let local_origin = object_from_world.apply_point(origin);
        let local_direction = object_from_world.apply_vector(direction);
        let spans = shape_spans(shape, 0, local_origin, local_direction);
        let Some(span) = spans.first() else { continue };
        for (crossing, outside_sign) in [(span.enter, -1.0), (span.exit, 1.0)] {
            let hit = origin + direction * crossing.t;
            let scale_of_numbers = hit.x.abs().max(hit.y.abs()).max(hit.z.abs()).max(size);
            let epsilon = 1e-10 * (scale_of_numbers + size);
            // The outward normal, then a direction into the outside half-space.
            let local_hit = object_from_world.apply_point(hit);
            let n = portray_core::render::outward_normal(
                shape,
                crossing.face,
                local_hit,
                &object_from_world,
            );
            let mut leave = random.direction();
            if leave.dot(n) < 0.0 {
                leave = -leave;
            }
            if leave.dot(n) < 1e-3 {
                continue; // grazing: ill-conditioned by nature
            }
            let _ = outside_sign;
            // The primitives are convex: a ray leaving outward meets the
            // solid only behind its origin, within the epsilon of the hit.
            let spawned = shape_spans(
                shape,
                0,
                object_from_world.apply_point(hit),
                object_from_world.apply_vector(leave),
            );
            for again in &spawned {
                assert!(
                    again.exit.t <= epsilon,
                    "case {case} {shape:?}: the spawned ray is inside until t = {} (epsilon {epsilon})",
                    again.exit.t
                );
            }
            checked += 1;
        }
    }
    assert!(checked > 4000, "only {checked} hit points checked");
}

/// The four-wide BVH and the single-primitive fast path find the same
/// nearest surface as testing every object's full span list, on a scene
/// of mixed primitives and CSG objects at random places and sizes.
#[test]
fn nearest_crossing_matches_testing_every_object() {
    let mut random = Random(2026);
    let mut text = String::new();
    for index in 0..400 {
        let at = (
            random.range(-50.0, 50.0),
            random.range(-50.0, 50.0),
            random.range(-50.0, 50.0),
        );
        let size = random.log_range(0.3, 6.0);
        let shape = ["sphere", "cylinder", "cone", "block"][index % 4];
        let rotate = random.range(-180.0, 180.0);
        if index % 5 == 0 {
            text += &format!(
                "object is block at ({}, {}, {}) scale ({size}, {size}, {size}) - sphere at ({}, {}, {}) scale ({s}, {s}, {s})\n",
                at.0, at.1, at.2, at.0 + size, at.1, at.2, s = size * 0.9
            );
        } else {
            text += &format!(
                "object is {shape} at ({}, {}, {}) scale ({size}, {}, {size}) rotate ({rotate}, 0, 30)\n",
                at.0, at.1, at.2, size * 0.5
            );
        }
    }
    let world = world_of(&text);
    let mut hits = 0;
    for _ in 0..3000 {
        let origin = random.direction() * 120.0;
        let toward = Vector3::new(
            random.range(-40.0, 40.0),
            random.range(-40.0, 40.0),
            random.range(-40.0, 40.0),
        );
        let direction = (toward - origin) * (1.0 / (toward - origin).length());
        let ray = Ray::new(origin, direction);
        let t_min = random.range(0.0, 100.0);
        let mut expected: Option<(f64, u32)> = None;
        for object in 0..world.object_count() as u32 {
            let spans = world.object_spans(object, &ray, t_min, f64::INFINITY);
            let Some(span) = spans.first() else { continue };
            let t = if span.enter.is_surface() {
                span.enter.t
            } else {
                span.exit.t
            };
            if (span.enter.is_surface() || span.exit.is_surface())
                && expected.is_none_or(|(best, _)| t < best)
            {
                expected = Some((t, object));
            }
        }
        let found = world.closest_crossings(&ray, t_min, f64::INFINITY);
        let found = found.first().map(|hit| (hit.crossing.t, hit.object));
        assert_eq!(found, expected, "ray {ray:?} from t = {t_min}");
        hits += usize::from(expected.is_some());
    }
    assert!(hits > 500, "only {hits} rays hit anything");
}

/// The shadow rays' any-hit test counts surfaces crossed within the range,
/// as the clipped span lists do: a range wholly inside the solid crosses
/// none.
#[test]
fn any_hit_counts_surfaces_within_the_range() {
    let world = world_of("object is sphere at (0,0,0)");
    let primitive = world.single_primitive(0).expect("one primitive");
    let x = Vector3::new(1.0, 0.0, 0.0);
    let inside = Ray::new(Vector3::new(0.0, 0.0, 0.0), x);
    assert!(!world.primitive_meets(primitive, &inside, 0.1, 0.5));
    assert!(world.primitive_meets(primitive, &inside, 0.1, 2.0));
    let outside = Ray::new(Vector3::new(-5.0, 0.0, 0.0), x);
    assert!(!world.primitive_meets(primitive, &outside, 0.0, 3.9));
    assert!(world.primitive_meets(primitive, &outside, 0.0, 4.1));
    assert!(!world.primitive_meets(primitive, &outside, 6.1, f64::INFINITY));
    assert!(world.primitive_meets(primitive, &outside, 5.9, f64::INFINITY));
}
