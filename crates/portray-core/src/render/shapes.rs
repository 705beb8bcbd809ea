//! Ray intersection with the four primitive solids in their local
//! coordinates (conventions, "Geometry"), as spans of the whole line.

use smallvec::SmallVec;

use super::csg::{Crossing, Face, Span, Spans};
use crate::geometry::{Affine3, Vector3};
use crate::scene::Shape;

/// The spans of the line `origin + t direction` (LCS; `direction` need not
/// be a unit vector, and `t` is the world ray's parameter) inside `shape`.
pub fn shape_spans(shape: Shape, primitive: u32, origin: Vector3, direction: Vector3) -> Spans {
    let crossing = |t: f64, face: Face| Crossing {
        t,
        primitive,
        face,
        flipped: false,
    };
    let mut spans: Spans = SmallVec::new();
    let mut push = |enter: (f64, Face), exit: (f64, Face)| {
        if enter.0 < exit.0 {
            spans.push(Span {
                enter: crossing(enter.0, enter.1),
                exit: crossing(exit.0, exit.1),
            });
        }
    };
    match shape {
        Shape::Sphere => {
            if let Some((t0, t1)) = round_interval(
                [origin.x, origin.y, origin.z],
                [direction.x, direction.y, direction.z],
            ) {
                push((t0, Face::Quadric), (t1, Face::Quadric));
            }
        }
        Shape::Cylinder => {
            if let Some(span) = cylinder_span(primitive, origin, direction) {
                spans.push(span);
            }
        }
        Shape::Cone => {
            let Some(slab) = slab(origin.x, direction.x, 0.0, 1.0, Face::CapLow, Face::CapHigh)
            else {
                return spans;
            };
            for (t0, t1) in cone_intervals(origin, direction) {
                let enter = max_crossing((t0, Face::Quadric), slab.0);
                let exit = min_crossing((t1, Face::Quadric), slab.1);
                // The solid is the nappe with x >= 0; the other nappe meets
                // the slab only at the apex.
                if enter.0 < exit.0 {
                    let middle = midpoint(enter.0, exit.0);
                    if origin.x + middle * direction.x > 0.0 {
                        push(enter, exit);
                    }
                }
            }
        }
        Shape::Block => {
            if let Some(span) = block_span(primitive, origin, direction) {
                spans.push(span);
            }
        }
    }
    spans
}

/// The span of the line inside the unit cylinder (`0 <= x <= 1`,
/// `y^2 + z^2 <= 1`), if any: `shape_spans` for a cylinder without the list.
#[inline]
pub fn cylinder_span(primitive: u32, origin: Vector3, direction: Vector3) -> Option<Span> {
    let slab = slab(origin.x, direction.x, 0.0, 1.0, Face::CapLow, Face::CapHigh)?;
    let (t0, t1) = if direction.y == 0.0 && direction.z == 0.0 {
        (origin.y * origin.y + origin.z * origin.z <= 1.0)
            .then_some((f64::NEG_INFINITY, f64::INFINITY))?
    } else {
        round_interval([origin.y, origin.z], [direction.y, direction.z])?
    };
    let enter = max_crossing((t0, Face::Quadric), slab.0);
    let exit = min_crossing((t1, Face::Quadric), slab.1);
    single_span(primitive, enter, exit)
}

/// The span from `enter` to `exit` of `primitive`, if it is not empty.
#[inline]
fn single_span(primitive: u32, enter: (f64, Face), exit: (f64, Face)) -> Option<Span> {
    let crossing = |(t, face): (f64, Face)| Crossing {
        t,
        primitive,
        face,
        flipped: false,
    };
    (enter.0 < exit.0).then(|| Span {
        enter: crossing(enter),
        exit: crossing(exit),
    })
}

/// The span of the line inside a primitive (each is a convex solid), found
/// without a list; `None` only for the rare cone that `cone_span` leaves to
/// the list of `shape_spans`.
#[inline]
pub fn convex_span(
    shape: Shape,
    primitive: u32,
    origin: Vector3,
    direction: Vector3,
) -> Option<Option<Span>> {
    match shape {
        Shape::Sphere => Some(sphere_span(primitive, origin, direction)),
        Shape::Block => Some(block_span(primitive, origin, direction)),
        Shape::Cylinder => Some(cylinder_span(primitive, origin, direction)),
        Shape::Cone => cone_span(primitive, origin, direction),
    }
}

/// The span of the line inside the unit cone (`0 <= x <= 1`,
/// `y^2 + z^2 <= x^2`): a convex solid, so one span at most, found as
/// `shape_spans` finds it but without the list; `None` where round-off near
/// the apex leaves both nappes a span (then `shape_spans` gives the two).
#[inline]
fn cone_span(primitive: u32, origin: Vector3, direction: Vector3) -> Option<Option<Span>> {
    let Some(slab) = slab(origin.x, direction.x, 0.0, 1.0, Face::CapLow, Face::CapHigh) else {
        return Some(None);
    };
    let mut found = None;
    for (t0, t1) in cone_intervals(origin, direction) {
        let enter = max_crossing((t0, Face::Quadric), slab.0);
        let exit = min_crossing((t1, Face::Quadric), slab.1);
        if enter.0 < exit.0 && origin.x + midpoint(enter.0, exit.0) * direction.x > 0.0 {
            if found.is_some() {
                return None;
            }
            found = single_span(primitive, enter, exit);
        }
    }
    Some(found)
}

/// The span of the line inside the block `[-1, 1]^3`, if any: `shape_spans`
/// for a block without the list (floors and walls are blocks).
#[inline]
pub fn block_span(primitive: u32, origin: Vector3, direction: Vector3) -> Option<Span> {
    let faces = [
        (origin.x, direction.x, Face::BlockLowX, Face::BlockHighX),
        (origin.y, direction.y, Face::BlockLowY, Face::BlockHighY),
        (origin.z, direction.z, Face::BlockLowZ, Face::BlockHighZ),
    ];
    let mut enter = (f64::NEG_INFINITY, Face::Open);
    let mut exit = (f64::INFINITY, Face::Open);
    for (o, d, low, high) in faces {
        let (near, far) = slab(o, d, -1.0, 1.0, low, high)?;
        enter = max_crossing(enter, near);
        exit = min_crossing(exit, far);
    }
    single_span(primitive, enter, exit)
}

/// The span of the line inside the unit sphere, if any: `shape_spans` for
/// a sphere without the list.
#[inline]
pub fn sphere_span(primitive: u32, origin: Vector3, direction: Vector3) -> Option<Span> {
    let (t0, t1) = round_interval(
        [origin.x, origin.y, origin.z],
        [direction.x, direction.y, direction.z],
    )?;
    single_span(primitive, (t0, Face::Quadric), (t1, Face::Quadric))
}

/// A sphere placed by a rotation, a uniform scale and a translation: a ball
/// in world space, met without taking the ray into the sphere's
/// coordinates (two matrix products and two divisions fewer a test).
#[derive(Clone, Copy, Debug)]
pub struct Ball {
    pub centre: Vector3,
    pub radius_squared: f64,
}

impl Ball {
    /// The ball a unit sphere placed by `world_from_object` is, if the
    /// placement is a similarity (its axes orthogonal and of one length, to
    /// within a few ulps), else `None` (an ellipsoid).
    pub fn of_placement(world_from_object: &Affine3) -> Option<Ball> {
        let axes = [0, 1, 2].map(|index| world_from_object.axis(index));
        let length_squared = axes[0].dot(axes[0]);
        let tolerance = 8.0 * f64::EPSILON * length_squared;
        let similar = (axes[1].dot(axes[1]) - length_squared).abs() <= tolerance
            && (axes[2].dot(axes[2]) - length_squared).abs() <= tolerance
            && axes[0].dot(axes[1]).abs() <= tolerance
            && axes[0].dot(axes[2]).abs() <= tolerance
            && axes[1].dot(axes[2]).abs() <= tolerance;
        (similar && length_squared > 0.0 && length_squared.is_finite()).then(|| Ball {
            centre: world_from_object.offset(),
            radius_squared: length_squared,
        })
    }

    /// `sphere_span` in world space, for a ray with a unit `direction`.
    #[inline]
    pub fn span(&self, primitive: u32, origin: Vector3, direction: Vector3) -> Option<Span> {
        let offset = origin - self.centre;
        let t_closest = -offset.dot(direction);
        let foot = offset + direction * t_closest;
        let half_squared = self.radius_squared - foot.dot(foot);
        if half_squared <= 0.0 {
            return None;
        }
        let half = half_squared.sqrt();
        single_span(
            primitive,
            (t_closest - half, Face::Quadric),
            (t_closest + half, Face::Quadric),
        )
    }
}

/// Where the line is within the unit ball (2 or 3 dimensions), found from
/// the point of closest approach so that no `|o|^2 - 1` cancels.
fn round_interval<const D: usize>(origin: [f64; D], direction: [f64; D]) -> Option<(f64, f64)> {
    let dot = |a: &[f64; D], b: &[f64; D]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let a = dot(&direction, &direction);
    if a == 0.0 {
        return None;
    }
    let t_closest = -dot(&origin, &direction) / a;
    let mut foot = origin;
    for (value, step) in foot.iter_mut().zip(direction) {
        *value += t_closest * step;
    }
    let half_squared = (1.0 - dot(&foot, &foot)) / a;
    if half_squared <= 0.0 {
        return None;
    }
    let half = half_squared.sqrt();
    Some((t_closest - half, t_closest + half))
}

/// The parts of the line where `y^2 + z^2 <= x^2` (both nappes).
fn cone_intervals(origin: Vector3, direction: Vector3) -> SmallVec<[(f64, f64); 2]> {
    let mut result = SmallVec::new();
    let a = direction.y * direction.y + direction.z * direction.z - direction.x * direction.x;
    let b = origin.y * direction.y + origin.z * direction.z - origin.x * direction.x;
    let c = origin.y * origin.y + origin.z * origin.z - origin.x * origin.x;
    let scale = direction.dot(direction);
    if a.abs() <= 1e-12 * scale {
        // Parallel to a generating line: 2 b t + c <= 0 is a half-line.
        if b > 0.0 {
            result.push((f64::NEG_INFINITY, -c / (2.0 * b)));
        } else if b < 0.0 {
            result.push((-c / (2.0 * b), f64::INFINITY));
        } else if c <= 0.0 {
            result.push((f64::NEG_INFINITY, f64::INFINITY));
        }
        return result;
    }
    let discriminant = b * b - a * c;
    if discriminant < 0.0 {
        if a < 0.0 {
            result.push((f64::NEG_INFINITY, f64::INFINITY));
        }
        return result;
    }
    // Stable roots of a t^2 + 2 b t + c.
    let root = discriminant.sqrt();
    let q = -(b + root.copysign(b));
    let (mut t0, mut t1) = if q == 0.0 { (0.0, 0.0) } else { (q / a, c / q) };
    if t0 > t1 {
        std::mem::swap(&mut t0, &mut t1);
    }
    if a > 0.0 {
        result.push((t0, t1));
    } else {
        result.push((f64::NEG_INFINITY, t0));
        result.push((t1, f64::INFINITY));
    }
    result
}

/// Where `low <= origin + t direction <= high`, with the face at each end.
fn slab(
    origin: f64,
    direction: f64,
    low: f64,
    high: f64,
    low_face: Face,
    high_face: Face,
) -> Option<((f64, Face), (f64, Face))> {
    if direction == 0.0 {
        return (low <= origin && origin <= high)
            .then_some(((f64::NEG_INFINITY, Face::Open), (f64::INFINITY, Face::Open)));
    }
    let t_low = (low - origin) / direction;
    let t_high = (high - origin) / direction;
    Some(if direction > 0.0 {
        ((t_low, low_face), (t_high, high_face))
    } else {
        ((t_high, high_face), (t_low, low_face))
    })
}

fn max_crossing(a: (f64, Face), b: (f64, Face)) -> (f64, Face) {
    if b.0 > a.0 {
        b
    } else {
        a
    }
}

fn min_crossing(a: (f64, Face), b: (f64, Face)) -> (f64, Face) {
    if b.0 < a.0 {
        b
    } else {
        a
    }
}

fn midpoint(a: f64, b: f64) -> f64 {
    match (a.is_finite(), b.is_finite()) {
        (true, true) => 0.5 * a + 0.5 * b,
        (true, false) => a + 1.0,
        (false, true) => b - 1.0,
        (false, false) => 0.0,
    }
}

/// The outward normal of `face` of `shape` at the local point `point`.
pub fn local_normal(shape: Shape, face: Face, point: Vector3) -> Vector3 {
    match face {
        Face::Quadric => match shape {
            Shape::Sphere => point,
            Shape::Cylinder => Vector3::new(0.0, point.y, point.z),
            Shape::Cone => Vector3::new(-point.x, point.y, point.z),
            Shape::Block => Vector3::new(1.0, 0.0, 0.0),
        },
        Face::CapLow | Face::BlockLowX => Vector3::new(-1.0, 0.0, 0.0),
        Face::CapHigh | Face::BlockHighX => Vector3::new(1.0, 0.0, 0.0),
        Face::BlockLowY => Vector3::new(0.0, -1.0, 0.0),
        Face::BlockHighY => Vector3::new(0.0, 1.0, 0.0),
        Face::BlockLowZ => Vector3::new(0.0, 0.0, -1.0),
        Face::BlockHighZ => Vector3::new(0.0, 0.0, 1.0),
        Face::Open => Vector3::new(1.0, 0.0, 0.0),
    }
}

/// The unit outward normal in world space at `local_point` on `face`:
/// the local gradient taken to world space by the transpose of the
/// world-to-object matrix (exact under non-uniform scale).
pub fn outward_normal(
    shape: Shape,
    face: Face,
    local_point: Vector3,
    object_from_world: &crate::geometry::Affine3,
) -> Vector3 {
    let n = local_normal(shape, face, local_point);
    let r = &object_from_world.rows;
    let world = Vector3::new(
        r[0][0] * n.x + r[1][0] * n.y + r[2][0] * n.z,
        r[0][1] * n.x + r[1][1] * n.y + r[2][1] * n.z,
        r[0][2] * n.x + r[1][2] * n.y + r[2][2] * n.z,
    );
    world * (1.0 / world.length())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::test_random::Random;

    /// A cone's single span is the span list's one span, over rays from
    /// everywhere around it, through its apex, along its side and its axis.
    #[test]
    fn a_cone_gives_its_span_list_as_one_span() {
        let mut random = Random(0xc0_5eed);
        let mut met = 0;
        for trial in 0..200_000 {
            let point = |random: &mut Random, spread: f64| {
                Vector3::new(
                    random.within(-spread, spread),
                    random.within(-spread, spread),
                    random.within(-spread, spread),
                )
            };
            let origin = point(&mut random, 3.0);
            let toward = match trial % 4 {
                0 => Vector3::ZERO,
                1 => Vector3::new(random.within(0.0, 1.0), 0.0, 0.0),
                2 => {
                    let x = random.within(0.0, 1.0);
                    Vector3::new(x, x, 0.0)
                }
                _ => point(&mut random, 1.2),
            };
            let direction = (toward - origin) * random.within(0.1, 10.0);
            let list = shape_spans(Shape::Cone, 3, origin, direction);
            match cone_span(3, origin, direction) {
                Some(span) => {
                    assert_eq!(span.as_slice(), list.as_slice(), "{origin:?} {direction:?}");
                    met += usize::from(span.is_some());
                }
                None => assert_eq!(list.len(), 2),
            }
        }
        assert!(met > 50_000, "{met}");
    }

    #[test]
    fn a_ball_is_found_only_for_undistorted_spheres() {
        let placement = |scale: Vector3| {
            Affine3::instance(
                Vector3::new(3.0, -2.0, 1e6),
                scale,
                Vector3::new(31.0, 47.0, 112.0),
            )
        };
        let ball = Ball::of_placement(&placement(Vector3::new(2.5, 2.5, 2.5))).unwrap();
        assert!((ball.radius_squared - 6.25).abs() < 1e-12);
        assert_eq!(ball.centre, Vector3::new(3.0, -2.0, 1e6));
        assert!(Ball::of_placement(&placement(Vector3::new(2.5, 2.5, 2.6))).is_none());
        assert!(Ball::of_placement(&placement(Vector3::new(2.5, -2.5, 2.5))).is_some());
    }

    /// A ball's world-space span is its sphere's span in the sphere's own
    /// coordinates, over random placements from 1e-6 to 1e6 and rays that
    /// pass through, graze and miss.
    #[test]
    fn a_ball_meets_rays_as_its_sphere_does() {
        let mut random = Random(0x5eed_ba11);
        let mut compared = 0;
        let point = |random: &mut Random, spread: f64| {
            Vector3::new(
                random.within(-spread, spread),
                random.within(-spread, spread),
                random.within(-spread, spread),
            )
        };
        for _ in 0..20_000 {
            let scale = 10f64.powf(random.within(-6.0, 6.0));
            let at = point(&mut random, 1.0) * (scale * 10f64.powf(random.within(0.0, 3.0)));
            let rotation = point(&mut random, 360.0);
            let world_from_object =
                Affine3::instance(at, Vector3::new(scale, scale, scale), rotation);
            let object_from_world = world_from_object.inverse().unwrap();
            let ball = Ball::of_placement(&world_from_object).unwrap();
            let origin = at + point(&mut random, 5.0) * scale;
            let toward = at + point(&mut random, 1.2) * scale;
            let direction = (toward - origin) * (1.0 / (toward - origin).length());
            let world = ball.span(7, origin, direction);
            let local = sphere_span(
                7,
                object_from_world.apply_point(origin),
                object_from_world.apply_vector(direction),
            );
            match (world, local) {
                (Some(world), Some(local)) => {
                    compared += 1;
                    // The ends agree to a small multiple of the numbers' ulps,
                    // but where the ray only grazes (the roots are then
                    // ill-conditioned in any coordinates).
                    let size = (origin - at).length() + scale;
                    let half = 0.5 * (local.exit.t - local.enter.t);
                    if half > 1e-3 * scale {
                        let tolerance = 1e-12 * size * (scale / half).max(1.0);
                        assert!((world.enter.t - local.enter.t).abs() <= tolerance);
                        assert!((world.exit.t - local.exit.t).abs() <= tolerance);
                    }
                    assert_eq!(world.enter.primitive, 7);
                    assert!(world.enter.face == Face::Quadric && !world.exit.flipped);
                }
                (None, None) => {}
                (world, local) => {
                    // Only a grazing ray may meet the one and miss the other.
                    let span = world.or(local).unwrap();
                    assert!(
                        span.exit.t - span.enter.t <= 1e-5 * scale,
                        "{world:?} {local:?}"
                    );
                }
            }
        }
        assert!(compared > 5_000, "{compared}");
    }
}
