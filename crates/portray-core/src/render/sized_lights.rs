//! Points drawn on lights with a size, for the direct light's estimate
//! (next-event estimation): a sphere by the cone of directions it fills
//! (uniform in solid angle), a rectangle by its area.
//!
//! Each draw gives the direction toward the point, its distance (where the
//! shadow ray stops) and the factor that makes the light's emission (its
//! intensity times its colour) the light arriving per unit of `N.L`, as
//! `1 / d^2` does for a point light: so a sized light far away is the
//! point light of the same intensity.

use std::f64::consts::PI;

use super::microfacet::Frame;
use crate::geometry::Vector3;

/// Below this `sin^2` of the cone's half-angle (that of 1.5 degrees),
/// `1 - cos` loses its digits to cancellation: Mitsuba's Taylor form takes
/// over.
const SMALL_CONE: f64 = 0.000_685_23;

/// One point drawn on a light, as seen from the shading point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSample {
    /// Unit direction from the shading point toward the drawn point.
    pub direction: Vector3,
    pub distance: f64,
    /// Times the emission: the light arriving per unit of `N.L` (the
    /// estimate's `L cos_light / (d^2 pdf_area)` or `L / pdf_solid_angle`).
    pub falloff: f64,
}

/// A uniformly emitting sphere of radiance `i / (pi r^2)` (intensity `i`
/// the emission): a point drawn uniformly in the cone of directions it
/// fills seen from `point`; `None` from inside it (no light there).
///
/// The cone's half-angle `t` has `sin t = r / d`; its solid angle is
/// `2 pi (1 - cos t)`, so each draw carries `2 (1 - cos t) / r^2`, which is
/// `2 / (d^2 (1 + cos t))` (exact, and `1 / d^2` far away). Each draw of
/// `cos` is turned into the angle at the sphere's centre (Mitsuba's
/// `Sphere::sample_direction`), which places the point without solving for
/// the ray's hit.
#[inline]
pub fn sample_sphere(
    point: Vector3,
    centre: Vector3,
    radius: f64,
    [u, v]: [f64; 2],
) -> Option<LightSample> {
    let offset = centre - point;
    let distance_squared = offset.dot(offset);
    let distance = distance_squared.sqrt();
    // (NaN coordinates fail too.)
    if distance.is_nan() || distance <= radius {
        return None;
    }
    let sin_max = radius / distance;
    let sin_squared_max = sin_max * sin_max;
    let cos_max = (1.0 - sin_squared_max).max(0.0).sqrt();
    let (cos, sin_squared) = if sin_squared_max < SMALL_CONE {
        let sin_squared = sin_squared_max * u;
        ((1.0 - sin_squared).sqrt(), sin_squared)
    } else {
        // 1 - cos uniform in [0, 1 - cos_max].
        let one_minus = u * sin_squared_max / (1.0 + cos_max);
        (1.0 - one_minus, one_minus * (2.0 - one_minus))
    };
    let cos_alpha =
        sin_squared / sin_max + cos * (1.0 - sin_squared / sin_squared_max).max(0.0).sqrt();
    let sin_alpha = (1.0 - cos_alpha * cos_alpha).max(0.0).sqrt();
    let (sin_phi, cos_phi) = (2.0 * PI * v).sin_cos();
    // About the axis from the centre toward the shading point.
    let frame = Frame::new(offset * (-1.0 / distance));
    let on_sphere =
        centre + frame.to_world(sin_alpha * cos_phi, sin_alpha * sin_phi, cos_alpha) * radius;
    let toward = on_sphere - point;
    let length = toward.length();
    (length > 0.0).then(|| LightSample {
        direction: toward * (1.0 / length),
        distance: length,
        falloff: 2.0 / (distance_squared * (1.0 + cos_max)),
    })
}

/// A one-sided Lambertian rectangle (radiance `i / (width height)`,
/// radiant intensity `i cos`), centred at `centre`, facing along `normal`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rectangle {
    pub centre: Vector3,
    pub normal: Vector3,
    /// Unit vectors along its width and its height.
    pub across: Vector3,
    pub up: Vector3,
    pub width: f64,
    pub height: f64,
}

impl Rectangle {
    /// The rectangle at `centre` facing `toward`: its width along the
    /// horizontal (perpendicular to the normal and to GCS +Y; GCS +X when
    /// the normal is vertical), its height along normal x width.
    pub fn new(centre: Vector3, toward: Vector3, width: f64, height: f64) -> Rectangle {
        let facing = toward - centre;
        let normal = facing * (1.0 / facing.length());
        let horizontal = Vector3::new(0.0, 1.0, 0.0).cross(normal);
        let length = horizontal.length();
        let across = if length > 1e-12 {
            horizontal * (1.0 / length)
        } else {
            Vector3::new(1.0, 0.0, 0.0)
        };
        let up = normal.cross(across);
        Rectangle {
            centre,
            normal,
            across,
            up: up * (1.0 / up.length()),
            width,
            height,
        }
    }

    /// A point drawn uniformly on the rectangle, seen from `point`: each
    /// carries `cos_light / d^2` (the area's density `1 / (w h)` cancels
    /// the radiance's); `None` behind it, or on its plane.
    #[inline]
    pub fn sample(&self, point: Vector3, [u, v]: [f64; 2]) -> Option<LightSample> {
        let on_light = self.centre
            + self.across * ((u - 0.5) * self.width)
            + self.up * ((v - 0.5) * self.height);
        let toward = on_light - point;
        let distance_squared = toward.dot(toward);
        let distance = distance_squared.sqrt();
        if distance.is_nan() || distance <= 0.0 {
            return None;
        }
        let direction = toward * (1.0 / distance);
        let cos_light = -direction.dot(self.normal);
        (cos_light > 0.0).then(|| LightSample {
            direction,
            distance,
            falloff: cos_light / distance_squared,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::sampler::sample_2d;

    /// The mean over `count` draws of `falloff * max(N.L, 0)`: the
    /// irradiance per unit emission.
    fn irradiance(
        normal: Vector3,
        count: u32,
        draw: impl Fn([f64; 2]) -> Option<LightSample>,
    ) -> f64 {
        (0..count)
            .filter_map(|i| draw(sample_2d((7, 7), i, 4, 0)))
            .map(|s| s.falloff * s.direction.dot(normal).max(0.0))
            .sum::<f64>()
            / f64::from(count)
    }

    #[test]
    fn a_sphere_lights_as_a_point_at_its_centre() {
        // Fully above the horizon, a uniform sphere's irradiance is exactly
        // the point light's: cos(angle to the centre) / d^2.
        let point = Vector3::new(0.5, -1.0, 2.0);
        let normal = Vector3::new(0.0, 0.6, 0.8);
        for (radius, distance) in [(1.0, 1.5), (0.3, 3.0), (0.01, 10.0), (1.0, 1e6)] {
            let direction = Vector3::new(0.0, 0.8, 0.6);
            let centre = point + direction * distance;
            let expected = normal.dot(direction) / (distance * distance);
            let found = irradiance(normal, 4096, |u| sample_sphere(point, centre, radius, u));
            assert!(
                (found / expected - 1.0).abs() < 2e-3,
                "{radius} {distance}: {found} {expected}"
            );
        }
    }

    #[test]
    fn sphere_points_lie_on_the_visible_cap() {
        let point = Vector3::new(1.0, 2.0, 3.0);
        for (radius, distance) in [(1.0, 1.0001), (1.0, 2.0), (0.01, 10.0)] {
            let centre = point + Vector3::new(0.0, 0.0, distance);
            let d = distance;
            for i in 0..1024 {
                let s = sample_sphere(point, centre, radius, sample_2d((0, 1), i, 2, 0)).unwrap();
                let on = point + s.direction * s.distance;
                assert!(((on - centre).length() - radius).abs() < 1e-9 * d);
                // Seen from the point: the sphere's normal there faces it.
                assert!((on - centre).dot(point - on) >= -1e-9 * d);
                let cos_max = (1.0 - (radius / d).powi(2)).sqrt();
                assert!(s.direction.z >= cos_max - 1e-9);
            }
        }
        assert!(sample_sphere(point, point, 1.0, [0.5, 0.5]).is_none());
        assert!(
            sample_sphere(point, point + Vector3::new(0.5, 0.0, 0.0), 1.0, [0.5, 0.5]).is_none()
        );
    }

    #[test]
    fn a_rectangle_gives_its_form_factor() {
        // Facing a w x h rectangle at height z along its normal: the
        // irradiance per unit emission is (pi / (w h)) times four corner
        // form factors of (w/2) x (h/2).
        let corner = |x: f64, y: f64| {
            let (a, b) = ((1.0 + x * x).sqrt(), (1.0 + y * y).sqrt());
            (x / a * (y / a).atan() + y / b * (x / b).atan()) / (2.0 * PI)
        };
        let centre = Vector3::new(1.0, 5.0, -2.0);
        for (width, height, z) in [(2.0, 1.0, 1.0), (0.5, 0.5, 3.0), (4.0, 2.0, 0.5)] {
            let rectangle =
                Rectangle::new(centre, centre + Vector3::new(0.0, -1.0, 0.0), width, height);
            let point = centre + rectangle.normal * z;
            let expected =
                PI / (width * height) * 4.0 * corner(width / (2.0 * z), height / (2.0 * z));
            let found = irradiance(-rectangle.normal, 1 << 14, |u| rectangle.sample(point, u));
            assert!(
                (found / expected - 1.0).abs() < 2e-3,
                "{width} {height} {z}: {found} {expected}"
            );
        }
    }

    #[test]
    fn a_rectangle_far_along_its_normal_is_a_point_light() {
        let centre = Vector3::new(0.0, 10.0, 0.0);
        let rectangle = Rectangle::new(centre, Vector3::new(3.0, 0.0, 4.0), 2.0, 1.0);
        let distance = 1e4;
        let point = centre + rectangle.normal * distance;
        let found = irradiance(-rectangle.normal, 256, |u| rectangle.sample(point, u));
        assert!((found * distance * distance - 1.0).abs() < 1e-6);
        // Behind it and in its plane: no light.
        assert!(rectangle
            .sample(centre - rectangle.normal, [0.3, 0.3])
            .is_none());
        assert!(rectangle
            .sample(centre + rectangle.across * 5.0, [0.3, 0.3])
            .is_none());
    }

    #[test]
    fn rectangle_axes_follow_the_design() {
        let r = Rectangle::new(Vector3::ZERO, Vector3::new(0.0, 0.0, -5.0), 2.0, 1.0);
        // Horizontal width, height along normal x width.
        assert!(r.across.y.abs() < 1e-15 && (r.across.length() - 1.0).abs() < 1e-15);
        assert!((r.up - r.normal.cross(r.across)).length() < 1e-15);
        let down = Rectangle::new(Vector3::ZERO, Vector3::new(0.0, -3.0, 0.0), 2.0, 1.0);
        assert_eq!(down.across, Vector3::new(1.0, 0.0, 0.0));
        assert!((down.up.length() - 1.0).abs() < 1e-15 && down.up.dot(down.normal).abs() < 1e-15);
    }
}
