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

    /// `1 / direction` with infinities replaced by the largest finite
    /// value of the same sign: slab products are then never NaN (0 times
    /// infinity), and a zero component still leaves its axis unconstrained
    /// for the `t >= 0` that traversal asks about.
    #[inline]
    pub fn finite_inverse_direction(&self) -> [f64; 3] {
        let finite = |value: f64| value.clamp(-f64::MAX, f64::MAX);
        [
            finite(self.inverse_direction.x),
            finite(self.inverse_direction.y),
            finite(self.inverse_direction.z),
        ]
    }

    pub fn at(&self, t: f64) -> Vector3 {
        self.origin + self.direction * t
    }

    /// The part of `[t_min, t_max]` inside `bounds`, if any. The far ends
    /// are widened by a few ulps so that round-off never culls a grazing hit.
    #[inline]
    pub fn clip_to_box(&self, bounds: &Bounds3, t_min: f64, t_max: f64) -> Option<(f64, f64)> {
        let (near_x, far_x) = slab(
            self.origin.x,
            self.inverse_direction.x,
            bounds.min.x,
            bounds.max.x,
        );
        let (near_y, far_y) = slab(
            self.origin.y,
            self.inverse_direction.y,
            bounds.min.y,
            bounds.max.y,
        );
        let (near_z, far_z) = slab(
            self.origin.z,
            self.inverse_direction.z,
            bounds.min.z,
            bounds.max.z,
        );
        // `max`/`min` ignore a NaN operand (a zero direction component with
        // the origin on a slab plane), which leaves that axis unconstrained.
        let near = t_min.max(near_x).max(near_y).max(near_z);
        let far = t_max.min(far_x).min(far_y).min(far_z);
        (near <= far).then_some((near, far))
    }
}

#[inline]
fn slab(origin: f64, inverse: f64, low: f64, high: f64) -> (f64, f64) {
    let t0 = (low - origin) * inverse;
    let t1 = (high - origin) * inverse;
    let (near, far) = if t0 <= t1 { (t0, t1) } else { (t1, t0) };
    (near, far * (1.0 + 4.0 * f64::EPSILON))
}
