//! The magnitudes the tracer can represent, which the compiler and the
//! `.csd` reader refuse to go beyond (docs/scene-language.md, "Limits").
//!
//! The tracer works in 64-bit floats, whose largest value is 1.8e308. Its
//! deepest products are those of a ray taken into a primitive's local
//! coordinates: with every world coordinate and every entry of each
//! primitive's matrix and inverse at most `L`, a local origin is at most
//! about `9 L^2` and a local direction `3 L`, and the cone's quadratic
//! squares their product: about `1e5 L^6`. `L = 1e30` keeps that at 1e185,
//! with room to spare for the sums over millions of objects, the boxes'
//! areas (`L^2`) and the distances squared; `L = 1e50` would not. The same
//! bound from below (nothing placed smaller than 1e-30, no direction given
//! by a difference smaller than that) keeps the normalisations of
//! directions from underflowing to zero.
//!
//! A light's intensity is the image value it gives a white surface facing
//! it at unit distance, so intensities stop at float32's largest value,
//! which the image is written in.

use crate::geometry::{Affine3, Bounds3, Vector3};

/// No coordinate, size, distance or matrix entry may exceed this.
pub const MAGNITUDE_LIMIT: f64 = 1e30;
/// Two points that give a direction (a camera and its target, a light and
/// where it points) differ by at least this along some axis.
pub const SMALLEST_SEPARATION: f64 = 1e-30;
/// The largest intensity of a light or of the ambient light, times its
/// colour's largest component: just under float32's largest value.
pub const INTENSITY_LIMIT: f64 = 3.4e38;

/// `value` in a message: to four significant digits in exponent form
/// (`1e31`, `2.5e-40`) as the limits are written, or as it is when it
/// reads well plainly (from 1e-4 to under 1e6).
pub fn short(value: f64) -> String {
    let text = format!("{value:.3e}");
    let Some((mantissa, exponent)) = text.split_once('e') else {
        return text;
    };
    match exponent.parse::<i32>() {
        Ok(-4..=5) => value.to_string(),
        _ => {
            let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
            format!("{mantissa}e{exponent}")
        }
    }
}

/// Whether `value` is a number the tracer can represent (NaN is not).
pub fn representable(value: f64) -> bool {
    value.abs() <= MAGNITUDE_LIMIT
}

/// Whether `value` is a size (a light's radius, width or height) the
/// tracer can represent: from the smallest separation to the limit.
pub fn representable_size(value: f64) -> bool {
    (SMALLEST_SEPARATION..=MAGNITUDE_LIMIT).contains(&value)
}

/// Whether a lens of f-number `f_number` on a camera of `focal_length`
/// has a radius, `focal_length / (2 f_number)`, the tracer can represent.
pub fn representable_lens(focal_length: f64, f_number: f64) -> bool {
    representable(focal_length / (2.0 * f_number))
}

/// Whether `value` is an intensity whose image values float32 holds.
pub fn representable_intensity(value: f64) -> bool {
    value.abs() <= INTENSITY_LIMIT
}

/// Whether two points are far enough apart to give a direction.
pub fn separated(a: Vector3, b: Vector3) -> bool {
    let gap = a - b;
    gap.x.abs().max(gap.y.abs()).max(gap.z.abs()) >= SMALLEST_SEPARATION
}

/// Whether every corner of a non-empty `bounds` is representable (an
/// empty box is, whatever its corners).
pub fn representable_box(bounds: &Bounds3) -> bool {
    bounds.is_empty() || bounds.to_array().into_iter().all(representable)
}

/// What is beyond the limits in a primitive's placement (its matrix
/// `world_from_object`, the inverse `object_from_world`, its box), as the
/// end of a sentence "the placement ...", or `None` when all is within.
pub fn placement_problem(
    world_from_object: &Affine3,
    object_from_world: Option<&Affine3>,
    bounds: &Bounds3,
) -> Option<String> {
    let largest = |transform: &Affine3, columns: usize| {
        transform
            .rows
            .iter()
            .flat_map(|row| row[..columns].iter())
            .map(|value| value.abs())
            .fold(0.0, |a: f64, b| if b > a || b.is_nan() { b } else { a })
    };
    let stretch = largest(world_from_object, 4);
    if !representable(stretch) {
        return Some(format!(
            "stretches or moves a primitive by {}, beyond the {MAGNITUDE_LIMIT:e} the tracer can represent; expected scale factors (with those of the classes around it multiplied in) and positions of at most {MAGNITUDE_LIMIT:e}",
            short(stretch)
        ));
    }
    let shrink = object_from_world.map_or(f64::INFINITY, |inverse| largest(inverse, 3));
    if !representable(shrink) {
        return Some(format!(
            "shrinks a primitive by a factor of {} (or cannot be inverted), beyond the {MAGNITUDE_LIMIT:e} the tracer can represent; expected scale factors (with those of the classes around it multiplied in) of at least {SMALLEST_SEPARATION:e}",
            short(shrink)
        ));
    }
    if !representable_box(bounds) {
        return Some(format!(
            "gives a primitive a box reaching {} from the origin, beyond the {MAGNITUDE_LIMIT:e} the tracer can represent; expected it within {MAGNITUDE_LIMIT:e} of the origin on every axis",
            short(bounds.magnitude())
        ));
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn placements_at_the_limits() {
        let place = |at: f64, scale: f64| {
            let transform = Affine3::instance(
                Vector3::new(at, 0.0, 0.0),
                Vector3::new(scale, scale, scale),
                Vector3::new(10.0, 20.0, 30.0),
            );
            let bounds = Bounds3::of_transformed_cube(&transform);
            placement_problem(&transform, transform.inverse().as_ref(), &bounds)
        };
        assert_eq!(place(0.0, 1.0), None);
        assert_eq!(place(5e29, 1e29), None);
        assert_eq!(place(1.0, 1.001e-30), None);
        assert!(place(0.0, 1e-31).unwrap().starts_with("shrinks"));
        assert!(place(0.0, 2e30).unwrap().starts_with("stretches"));
        assert!(place(9e29, 1e29)
            .unwrap()
            .starts_with("gives a primitive a box"));
        assert!(place(f64::NAN, 1.0).unwrap().starts_with("stretches"));
        assert!(!separated(Vector3::ZERO, Vector3::new(0.0, 9e-31, 0.0)));
        assert!(separated(Vector3::ZERO, Vector3::new(0.0, 0.0, -1e-30)));
        assert!(!representable(f64::NAN) && representable(-1e30));
        assert!(representable_size(1e-30) && representable_size(1e30));
        assert!(representable_lens(50.0, 2.5e-29) && !representable_lens(50.0, 2.4e-29));
        assert!(!representable_size(9.9e-31) && !representable_size(1.1e30));
        assert!(!representable_size(f64::NAN) && !representable_size(-1.0));
        assert!(representable_intensity(3.4e38) && !representable_intensity(3.41e38));
        assert!(INTENSITY_LIMIT <= f64::from(f32::MAX));
        assert_eq!(short(1.0000000000000001e31), "1e31");
        assert_eq!(short(-2.5e-40), "-2.5e-40");
        assert_eq!(short(123456.5), "123456.5");
        assert_eq!(short(1234567.0), "1.235e6");
        assert_eq!(
            (short(0.0), short(-0.001), short(5.0)),
            ("0".into(), "-0.001".into(), "5".into())
        );
        assert_eq!(short(f64::INFINITY), "inf");
    }
}
