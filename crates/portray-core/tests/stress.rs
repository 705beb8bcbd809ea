//! Numerical stress: over a million seeded random rays against random
//! primitives and CSG trees whose coordinates run from 1e-6 to 1e7, among
//! them grazing and tangent rays, rays along a face, rays starting exactly
//! on a surface, rays spawned from hit points as the integrator spawns them,
//! rays through CSG seams (the circle where two spheres meet) and through
//! coincident faces under each operator. Every span must be finite and in
//! order, inside and outside must agree with an independent point test,
//! and a spawned ray must never find the surface it left.
//!
//! The distributed effects' sampling (a thin lens, points on sphere and
//! rectangle lights, glossy lobes at grazing angles and roughness from 0.05
//! to 0.5) takes a million draws of its own, none of them NaN or infinite,
//! and a scene using all of them renders the same moved by 1e6 or scaled by
//! 1e-3.

use portray_core::geometry::Vector3;
use portray_core::render::{
    glossy_highlight, render, sample_1d, sample_2d, sample_dielectric, sample_reflection,
    sample_sphere, PinholeCamera, Ray, Rectangle, RenderControl, RenderSettings, World,
};
use portray_core::scene::{compile_text, Camera, Lens};

mod common;
use common::{flat_input, Random};

fn unit(v: Vector3) -> Vector3 {
    v * (1.0 / v.length())
}

fn cross(a: Vector3, b: Vector3) -> Vector3 {
    Vector3::new(
        a.y * b.z - a.z * b.y,
        a.z * b.x - a.x * b.z,
        a.x * b.y - a.y * b.x,
    )
}

/// One test object: the scene text and, for two-sphere cases, the spheres
/// (centre, radius) whose meeting circle is a seam.
struct Case {
    text: String,
    spheres: Option<[(Vector3, f64); 2]>,
    size: f64,
}

fn point(v: Vector3) -> String {
    format!("({}, {}, {})", v.x, v.y, v.z)
}

fn primitive(random: &mut Random, centre: Vector3, size: f64) -> String {
    let shape = random.pick(&["sphere", "cylinder", "cone", "block"]);
    let offset = random.direction() * (size * random.range(0.0, 0.6));
    let scale = Vector3::new(
        size * random.log_range(0.3, 1.0),
        size * random.log_range(0.3, 1.0),
        size * random.log_range(0.3, 1.0),
    );
    format!(
        "{shape} at {} scale {} rotate ({}, {}, {})",
        point(centre + offset),
        point(scale),
        random.range(-180.0, 180.0),
        random.range(-180.0, 180.0),
        random.range(-180.0, 180.0)
    )
}

fn case(random: &mut Random, number: usize) -> Case {
    // Coordinates from 1e-6 to 1e7; objects at most 100 times smaller than
    // their distance from the origin (f64 leaves them a billion steps).
    let magnitude = random.log_range(1e-6, 1e7);
    let centre = random.direction() * magnitude;
    let size = (magnitude * random.log_range(0.01, 100.0)).clamp(1e-6, 1e7);
    let operators = ["+", "&", "-"];
    let text = match number % 5 {
        // A lone primitive.
        0 => primitive(random, centre, size),
        // A random tree of two to four primitives.
        1 | 2 => {
            let leaves = 2 + (random.next() % 3) as usize;
            let mut text = primitive(random, centre, size);
            for _ in 1..leaves {
                let operator = random.pick(&operators);
                let next = primitive(random, centre, size);
                text = format!("({text}) {operator} {next}");
            }
            text
        }
        // Coincident faces under each operator: an operand and itself, or
        // an operand and a copy stretched along one of its axes (faces
        // shared in part).
        3 => {
            let operand = primitive(random, centre, size);
            let operator = operators[number / 5 % 3];
            if random.uniform() < 0.5 {
                format!("({operand}) {operator} ({operand})")
            } else {
                let stretched = operand.replacen(" scale (", " scale (2 * ", 1);
                let stretched = match stretched.split_once("scale (2 * ") {
                    Some((head, tail)) => {
                        let (x, rest) = tail.split_once(',').expect("a scale has three parts");
                        let x: f64 = x.trim().parse().expect("a number");
                        format!("{head}scale ({},{rest}", x * 2.0)
                    }
                    None => operand.clone(),
                };
                format!("({operand}) {operator} ({stretched})")
            }
        }
        // Two spheres that overlap: their meeting circle is a seam.
        _ => {
            let r1 = size * random.log_range(0.5, 1.0);
            let r2 = size * random.log_range(0.5, 1.0);
            let gap = (r1 + r2) * random.range(0.2, 0.9);
            let axis = random.direction();
            let c1 = centre;
            let c2 = centre + axis * gap;
            let operator = operators[number / 5 % 3];
            let text = format!(
                "sphere at {} scale ({r1}, {r1}, {r1}) {operator} sphere at {} scale ({r2}, {r2}, {r2})",
                point(c1),
                point(c2)
            );
            return Case {
                text: format!("object is {text}\n"),
                spheres: Some([(c1, r1), (c2, r2)]),
                size,
            };
        }
    };
    Case {
        text: format!("object is {text}\n"),
        spheres: None,
        size,
    }
}

/// A point on the circle where two spheres meet, if they do.
fn seam_point(spheres: &[(Vector3, f64); 2], angle: f64) -> Option<Vector3> {
    let [(c1, r1), (c2, r2)] = *spheres;
    let between = c2 - c1;
    let distance = between.length();
    let along = (distance * distance + r1 * r1 - r2 * r2) / (2.0 * distance);
    let radius = (r1 * r1 - along * along).sqrt();
    if !radius.is_finite() || radius <= 0.0 {
        return None;
    }
    let axis = between * (1.0 / distance);
    let helper = if axis.x.abs() < 0.9 {
        Vector3::new(1.0, 0.0, 0.0)
    } else {
        Vector3::new(0.0, 1.0, 0.0)
    };
    let u = unit(cross(axis, helper));
    let v = cross(axis, u);
    Some(c1 + axis * along + (u * angle.cos() + v * angle.sin()) * radius)
}

struct Checker<'a> {
    world: &'a World,
    scale: f64,
    rays: usize,
    spawned: usize,
    parity_checked: usize,
    label: String,
}

impl Checker<'_> {
    /// Spans finite and in order, and inside/outside as the point test says.
    fn check(&mut self, ray: &Ray, t_min: f64, surface_ray: bool) {
        self.rays += 1;
        let spans = self.world.object_spans(0, ray, t_min, f64::INFINITY);
        let mut previous_exit = t_min;
        for span in spans.iter() {
            let (enter, exit) = (span.enter.t, span.exit.t);
            assert!(
                enter.is_finite() && exit.is_finite(),
                "{}: a non-finite span {enter}..{exit} on {ray:?}",
                self.label
            );
            assert!(
                enter <= exit && enter >= previous_exit - 1e-9 * self.scale,
                "{}: spans out of order ({previous_exit}, then {enter}..{exit}) on {ray:?}",
                self.label
            );
            previous_exit = exit;
        }
        let crossings = self.world.closest_crossings(ray, t_min, f64::INFINITY);
        for hit in &crossings {
            assert!(
                hit.crossing.t.is_finite() && hit.crossing.t >= t_min,
                "{}: a crossing at t = {} on {ray:?} from {t_min}",
                self.label,
                hit.crossing.t
            );
            let normal = self.world.normal(ray, &hit.crossing);
            assert!(
                normal.x.is_finite() && normal.y.is_finite() && normal.z.is_finite(),
                "{}: a non-finite normal on {ray:?}",
                self.label
            );
        }
        if surface_ray {
            return; // along a face, inside and outside are ill-posed
        }
        // Parity: the middle of every long span is inside, of every long
        // gap between them outside (tested along another direction).
        let long = 1e-6 * (self.scale + ray.origin.length());
        let mut previous: Option<f64> = None;
        for span in spans.iter() {
            if span.exit.t - span.enter.t > long && span.enter.t.is_finite() {
                let middle = ray.at(0.5 * (span.enter.t + span.exit.t));
                assert!(
                    self.world.contains(0, middle),
                    "{}: the middle of span {}..{} is not inside, on {ray:?}",
                    self.label,
                    span.enter.t,
                    span.exit.t
                );
                self.parity_checked += 1;
            }
            if let Some(exit) = previous {
                if span.enter.t - exit > long {
                    let middle = ray.at(0.5 * (exit + span.enter.t));
                    assert!(
                        !self.world.contains(0, middle),
                        "{}: the gap {exit}..{} is inside, on {ray:?}",
                        self.label,
                        span.enter.t
                    );
                    self.parity_checked += 1;
                }
            }
            previous = Some(span.exit.t);
        }
    }

    /// A ray spawned from a hit as the integrator spawns one: offset along
    /// its direction by the world's epsilon, searched from the epsilon at
    /// its new origin. Leaving outward it must not find the surface it
    /// left; going inward its first crossing must be a way out.
    fn spawn(&mut self, ray: &Ray, random: &mut Random) {
        let crossings = self.world.closest_crossings(ray, 0.0, f64::INFINITY);
        let Some(hit) = crossings.first() else { return };
        let point = ray.at(hit.crossing.t);
        let normal = self.world.normal(ray, &hit.crossing);
        let extent = self.world.object_extent(0);
        for outward in [true, false] {
            let mut direction = random.direction();
            if (direction.dot(normal) > 0.0) != outward {
                direction = -direction;
            }
            if direction.dot(normal).abs() < 1e-3 {
                continue; // grazing: ill-conditioned by nature
            }
            let offset = self.world.epsilon(point, extent);
            let spawned = Ray::new(point + direction * offset, direction);
            let t_min = self.world.epsilon(spawned.origin, extent);
            self.check(&spawned, t_min, false);
            self.spawned += 1;
            let again = self.world.closest_crossings(&spawned, t_min, f64::INFINITY);
            if let Some(next) = again.first() {
                let same_surface = next.crossing.primitive == hit.crossing.primitive
                    && next.crossing.face == hit.crossing.face;
                assert!(
                    !(same_surface && next.crossing.t < 1e-6 * extent),
                    "{}: a ray spawned {} re-hit its surface at t = {} (extent {extent})",
                    self.label,
                    if outward { "outward" } else { "inward" },
                    next.crossing.t
                );
                if !outward {
                    assert!(
                        !next.entering || next.crossing.t > 1e-6 * extent,
                        "{}: a ray spawned inward entered again at t = {}",
                        self.label,
                        next.crossing.t
                    );
                }
            }
        }
    }
}

#[test]
fn a_million_rays_keep_every_invariant() {
    let mut random = Random(1984);
    let mut totals = (0usize, 0usize, 0usize);
    let mut number = 0;
    while totals.0 < 1_000_000 {
        let case = case(&mut random, number);
        let scene = compile_text(&case.text, "stress.scn", std::path::Path::new("."))
            .unwrap_or_else(|error| panic!("case {number}: {error}\n{}", case.text));
        let world = World::new(&scene);
        let scale = case.size;
        let mut checker = Checker {
            world: &world,
            scale,
            rays: 0,
            spawned: 0,
            parity_checked: 0,
            label: format!("case {number}: {}", case.text.trim()),
        };
        let centre = {
            let bounds = scene.objects[0].bounds();
            (bounds.min + bounds.max) * 0.5
        };
        for index in 0..24 {
            // Random rays through the object's neighbourhood.
            let origin = centre + random.direction() * (scale * 4.0);
            let toward = centre + random.direction() * (scale * random.range(0.0, 1.0));
            let ray = Ray::new(origin, unit(toward - origin));
            checker.check(&ray, 0.0, false);
            let crossings = world.closest_crossings(&ray, 0.0, f64::INFINITY);
            let Some(hit) = crossings.first() else {
                continue;
            };
            let point = ray.at(hit.crossing.t);
            let normal = world.normal(&ray, &hit.crossing);
            // Tangent to the surface there (along it, for a flat face).
            let along = unit(cross(normal, random.direction()));
            let tangent = Ray::new(point - along * (scale * 3.0), along);
            checker.check(&tangent, 0.0, true);
            // Grazing: a hair off tangent, each way.
            for tilt in [1e-9, -1e-9, 1e-6, -1e-6] {
                let direction = unit(along + normal * tilt);
                checker.check(
                    &Ray::new(point - direction * (scale * 3.0), direction),
                    0.0,
                    true,
                );
            }
            // From exactly on the surface, in any direction.
            checker.check(&Ray::new(point, random.direction()), 0.0, true);
            // Spawned from the hit, as the integrator does.
            checker.spawn(&ray, &mut random);
            // Through the seam where two spheres meet.
            if let Some(spheres) = &case.spheres {
                if let Some(seam) = seam_point(spheres, f64::from(index) * 0.7) {
                    let from = seam + random.direction() * (scale * 3.0);
                    checker.check(&Ray::new(from, unit(seam - from)), 0.0, true);
                }
            }
        }
        totals.0 += checker.rays;
        totals.1 += checker.spawned;
        totals.2 += checker.parity_checked;
        number += 1;
    }
    assert!(
        totals.1 > 100_000 && totals.2 > 200_000,
        "only {} spawned rays and {} parity checks",
        totals.1,
        totals.2
    );
    println!(
        "{} rays over {number} objects: {} spawned from hits, {} inside/outside checks",
        totals.0, totals.1, totals.2
    );
}

/// Two numbers for a draw: the sampler's for an index, and a third of the
/// time the unit square's edges (0 and the largest below 1).
fn draw(random: &mut Random, index: u32) -> [f64; 2] {
    let top = 1.0 - 1.0 / 4_294_967_296.0;
    match random.next() % 6 {
        0 => [0.0, 0.0],
        1 => [top, top],
        2 => [random.uniform(), top],
        3 => [0.0, random.uniform()],
        _ => sample_2d((index, index ^ 7), index, 4, 0),
    }
}

fn unit_and_finite(direction: Vector3) -> bool {
    direction.is_finite() && (direction.length() - 1.0).abs() < 1e-9
}

#[test]
fn a_million_draws_of_the_distributed_effects_stay_finite() {
    let mut random = Random(2026);
    let mut draws = 0u32;
    while draws < 1_000_000 {
        let index = draws;
        let scale = random.log_range(1e-6, 1e7);
        let centre = random.direction() * (scale * random.log_range(1e-3, 1e3));
        // A thin lens anywhere, focused anywhere in front.
        let position = centre + random.direction() * scale;
        let target = position + random.direction() * (scale * random.log_range(1e-3, 1e3));
        let forward = unit(target - position);
        let camera = Camera {
            position,
            target,
            focal_length: random.log_range(1.0, 2000.0),
            lens: Some(Lens {
                f_number: random.log_range(1e-3, 1e3),
                focus: position + forward * (scale * random.log_range(1e-6, 1e6)),
            }),
        };
        let lens = PinholeCamera::new(&camera, 64, 48);
        for _ in 0..4 {
            let (x, y) = (random.range(0.0, 64.0), random.range(0.0, 48.0));
            let ray = lens.lens_ray(x, y, draw(&mut random, index));
            assert!(
                ray.origin.is_finite() && unit_and_finite(ray.direction),
                "{camera:?}"
            );
            draws += 1;
        }
        // A sphere light from far away to a hair outside it.
        let radius = scale * random.log_range(1e-6, 1e2);
        let point = centre + random.direction() * (radius * (1.0 + random.log_range(1e-12, 1e8)));
        for _ in 0..4 {
            if let Some(light) = sample_sphere(point, centre, radius, draw(&mut random, index)) {
                assert!(
                    unit_and_finite(light.direction),
                    "{point:?} {centre:?} {radius}"
                );
                assert!(light.distance.is_finite() && light.distance > 0.0);
                assert!(light.falloff.is_finite() && light.falloff >= 0.0);
            }
            draws += 1;
        }
        // A rectangle, seen from anywhere, its plane included.
        let rectangle = Rectangle::new(
            centre,
            centre + random.direction() * scale,
            scale * random.log_range(1e-6, 1e3),
            scale * random.log_range(1e-6, 1e3),
        );
        let from = if random.uniform() < 0.2 {
            centre + rectangle.across * (scale * random.range(-2.0, 2.0))
        } else {
            centre + random.direction() * (scale * random.log_range(1e-6, 1e6))
        };
        for _ in 0..4 {
            if let Some(light) = rectangle.sample(from, draw(&mut random, index)) {
                assert!(unit_and_finite(light.direction));
                assert!(light.distance.is_finite() && light.falloff.is_finite());
            }
            draws += 1;
        }
        // Glossy lobes, grazing views included, m from 0.05 to 0.5.
        let normal = random.direction();
        let along = unit(cross(normal, random.direction()));
        let cos = match random.next() % 4 {
            0 => random.log_range(1e-12, 1e-3),
            1 => 1.0 - random.log_range(1e-16, 1e-3),
            _ => random.uniform(),
        };
        let view = unit(normal * cos + along * (1.0 - cos * cos).max(0.0).sqrt());
        let m = match random.next() % 4 {
            0 => 0.05,
            1 => 0.5,
            _ => random.range(0.05, 0.5),
        };
        let eta = random.log_range(0.4, 2.5);
        for _ in 0..4 {
            let u = draw(&mut random, index);
            if let Some(lobe) = sample_reflection(view, normal, m, u) {
                assert!(unit_and_finite(lobe.direction) && lobe.weight.is_finite());
                assert!(lobe.weight > 0.0 && lobe.cos_facet.is_finite());
            }
            let choice = sample_1d((index, 0), index, 6, 0);
            let fresnel = portray_core::render::fresnel_dielectric;
            if let Some((lobe, f)) = sample_dielectric(view, normal, m, eta, u, choice, fresnel) {
                assert!(unit_and_finite(lobe.direction) && lobe.weight.is_finite());
                assert!(lobe.weight > 0.0 && (0.0..=1.0).contains(&f));
            }
            let (highlight, cos_half) = glossy_highlight(view, random.direction(), normal, m);
            assert!(highlight.is_finite() && highlight >= 0.0 && cos_half.is_finite());
            draws += 1;
        }
    }
}

/// Renders `scene` (moved or scaled) with one flat band, 16 rays a pixel.
fn render_distributed(scene: &portray_core::scene::Scene) -> Vec<f32> {
    let settings = RenderSettings {
        width: 40,
        height: 30,
        spp: 16,
        ..RenderSettings::default()
    };
    let image = render(
        scene,
        &flat_input(scene),
        &settings,
        &RenderControl::default(),
    )
    .unwrap();
    image.xyz
}

#[test]
fn a_distributed_scene_renders_the_same_moved_or_scaled() {
    let text = "camera at (0, 150, 900)\ntarget at (0, 60, 0)\naperture 1.4\n\
                focus at (0, 60, 100)\nambient intensity 0.05 white\n\
                light sphere(60) intensity 6e5 white at (300, 700, 300)\n\
                light rectangle(200, 100) intensity 2e5 white at (-400, 300, 200) \
                toward (0, 0, 0)\n\
                object is glossy shiny rough white sphere at (-120, 60, 0) scale (60, 60, 60)\n\
                object is glossy smoother shiniest trans(500, 1.5) white sphere at (120, 60, 100) scale (60, 60, 60)\n\
                object is glossy roughest dull white block at (0, -10, 0) scale (800, 10, 800)\n";
    let scene = compile_text(text, "distributed.scn", std::path::Path::new("."))
        .unwrap_or_else(|error| panic!("{error}"));
    let original = render_distributed(&scene);
    let mean = original
        .iter()
        .skip(1)
        .step_by(3)
        .map(|y| f64::from(*y))
        .sum::<f64>()
        / (original.len() / 3) as f64;
    assert!(mean > 0.01, "the scene is lit: mean Y {mean}");
    for (scale, translation) in [(1.0, Vector3::new(1e6, -1e6, 1e6)), (1e-3, Vector3::ZERO)] {
        let moved = scene
            .transformed(scale, Vector3::ZERO, translation)
            .expect("within the limits");
        let image = render_distributed(&moved);
        // The same rays in the scene's own terms, so the same samples: what
        // round-off can change is a sample's hit or shadow on an edge.
        let differences: Vec<f64> = original
            .iter()
            .zip(&image)
            .skip(1)
            .step_by(3)
            .map(|(a, b)| f64::from((a - b).abs()))
            .collect();
        let mean_difference = differences.iter().sum::<f64>() / differences.len() as f64;
        let changed = differences
            .iter()
            .filter(|d| **d > 0.02 * mean.max(1e-3))
            .count();
        println!(
            "scale {scale}, moved {translation:?}: mean |dY| {mean_difference:.3e} of mean Y \
             {mean:.3e}, {changed} of {} pixels changed",
            differences.len()
        );
        assert!(
            mean_difference < 1e-3 * mean && changed * 100 <= differences.len(),
            "scale {scale}, moved {translation:?}: mean |dY| {mean_difference} (mean Y {mean}), \
             {changed} pixels changed"
        );
    }
}
