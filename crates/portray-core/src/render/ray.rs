//! Rays and the slab test against axis-aligned boxes.

use crate::geometry::{Bounds3, Vector3};

/// `origin + t direction`; `direction` has unit length, so `t` is distance.
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    pub origin: Vector3,
    pub direction: Vector3,
    /// `1 / direction`, per component, for the slab test.
    pub inverse_direction: Vector3,
}

impl Ray {
    pub fn new(origin: Vector3, direction: Vector3) -> Self {
        let inverse_direction =
            Vector3::new(1.0 / direction.x, 1.0 / direction.y, 1.0 / direction.z);
        Self {
            origin,
            direction,
            inverse_direction,
        }
    }

    pub fn at(&self, t: f64) -> Vector3 {
        self.origin + self.direction * t
    }

    /// The part of `[t_min, t_max]` inside `bounds`, if any. The far end is
    /// widened by a few ulps so that round-off never culls a grazing hit.
    pub fn clip_to_box(&self, bounds: &Bounds3, t_min: f64, t_max: f64) -> Option<(f64, f64)> {
        let mut near = t_min;
        let mut far = t_max;
        for axis in 0..3 {
            let (origin, inverse, low, high) = match axis {
                0 => (
                    self.origin.x,
                    self.inverse_direction.x,
                    bounds.min.x,
                    bounds.max.x,
                ),
                1 => (
                    self.origin.y,
                    self.inverse_direction.y,
                    bounds.min.y,
                    bounds.max.y,
                ),
                _ => (
                    self.origin.z,
                    self.inverse_direction.z,
                    bounds.min.z,
                    bounds.max.z,
                ),
            };
            let mut t0 = (low - origin) * inverse;
            let mut t1 = (high - origin) * inverse;
            if t0 > t1 {
                std::mem::swap(&mut t0, &mut t1);
            }
            // A direction component of 0 gives inf or NaN: NaN compares false
            // below and so leaves the interval unchanged, as it should when
            // the origin lies within the slab; outside, t0 = t1 = +-inf.
            t1 *= 1.0 + 4.0 * f64::EPSILON;
            if t0 > near {
                near = t0;
            }
            if t1 < far {
                far = t1;
            }
            if near > far {
                return None;
            }
        }
        Some((near, far))
    }
}
