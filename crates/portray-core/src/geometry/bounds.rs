use super::{Affine3, Vector3};

/// An axis-aligned box; `min > max` on any axis means empty.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds3 {
    pub min: Vector3,
    pub max: Vector3,
}

impl Bounds3 {
    pub const EMPTY: Bounds3 = Bounds3 {
        min: Vector3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY),
        max: Vector3::new(f64::NEG_INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY),
    };

    pub fn new(min: Vector3, max: Vector3) -> Self {
        Self { min, max }
    }

    pub fn from_point(point: Vector3) -> Self {
        Self {
            min: point,
            max: point,
        }
    }

    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x || self.min.y > self.max.y || self.min.z > self.max.z
    }

    pub fn union(&self, other: &Bounds3) -> Bounds3 {
        if self.is_empty() {
            return *other;
        }
        if other.is_empty() {
            return *self;
        }
        Bounds3::new(self.min.min(other.min), self.max.max(other.max))
    }

    pub fn intersection(&self, other: &Bounds3) -> Bounds3 {
        let result = Bounds3::new(self.min.max(other.min), self.max.min(other.max));
        if result.is_empty() {
            Bounds3::EMPTY
        } else {
            result
        }
    }

    /// Whether `self` contains `other`, allowing `tolerance` on every side.
    pub fn contains(&self, other: &Bounds3, tolerance: f64) -> bool {
        if other.is_empty() {
            return true;
        }
        if self.is_empty() {
            return false;
        }
        self.min.x <= other.min.x + tolerance
            && self.min.y <= other.min.y + tolerance
            && self.min.z <= other.min.z + tolerance
            && self.max.x + tolerance >= other.max.x
            && self.max.y + tolerance >= other.max.y
            && self.max.z + tolerance >= other.max.z
    }

    /// The largest absolute coordinate: the scale of the numbers involved.
    pub fn magnitude(&self) -> f64 {
        if self.is_empty() {
            return 0.0;
        }
        let corner = self.min.to_array().into_iter().chain(self.max.to_array());
        corner.map(f64::abs).fold(0.0, f64::max)
    }

    /// The eight corners, `min` first and `max` last.
    pub fn corners(&self) -> [Vector3; 8] {
        std::array::from_fn(|corner| {
            Vector3::new(
                if corner & 1 == 0 {
                    self.min.x
                } else {
                    self.max.x
                },
                if corner & 2 == 0 {
                    self.min.y
                } else {
                    self.max.y
                },
                if corner & 4 == 0 {
                    self.min.z
                } else {
                    self.max.z
                },
            )
        })
    }

    /// The distance from `point` to the nearest point of the box (0 inside).
    pub fn distance_to(&self, point: Vector3) -> f64 {
        let gap = |low: f64, high: f64, at: f64| (low - at).max(at - high).max(0.0);
        let (x, y, z) = (
            gap(self.min.x, self.max.x, point.x),
            gap(self.min.y, self.max.y, point.y),
            gap(self.min.z, self.max.z, point.z),
        );
        (x * x + y * y + z * z).sqrt()
    }

    pub fn to_array(&self) -> [f64; 6] {
        [
            self.min.x, self.min.y, self.min.z, self.max.x, self.max.y, self.max.z,
        ]
    }

    pub fn from_array(values: [f64; 6]) -> Self {
        Self::new(
            Vector3::new(values[0], values[1], values[2]),
            Vector3::new(values[3], values[4], values[5]),
        )
    }

    /// The box of an ellipse-shaped disc `centre + cos(a) u + sin(a) v`.
    pub fn of_disc(centre: Vector3, u: Vector3, v: Vector3) -> Bounds3 {
        let half = Vector3::new(u.x.hypot(v.x), u.y.hypot(v.y), u.z.hypot(v.z));
        Bounds3::new(centre - half, centre + half)
    }

    /// The tight box of the image of the cube `[-1, 1]^3` under `transform`.
    pub fn of_transformed_cube(transform: &Affine3) -> Bounds3 {
        let mut result = Bounds3::EMPTY;
        for corner in 0..8 {
            let sign = |bit: usize| if corner & bit == 0 { -1.0 } else { 1.0 };
            let point = Vector3::new(sign(1), sign(2), sign(4));
            result = result.union(&Bounds3::from_point(transform.apply_point(point)));
        }
        result
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intersection_of_disjoint_boxes_is_empty() {
        let a = Bounds3::new(Vector3::ZERO, Vector3::new(1.0, 1.0, 1.0));
        let b = Bounds3::new(Vector3::new(2.0, 0.0, 0.0), Vector3::new(3.0, 1.0, 1.0));
        assert!(a.intersection(&b).is_empty());
        assert_eq!(a.union(&Bounds3::EMPTY), a);
        assert!(a.contains(&Bounds3::EMPTY, 0.0));
    }

    #[test]
    fn disc_box_is_tight() {
        let bounds = Bounds3::of_disc(
            Vector3::ZERO,
            Vector3::new(0.0, 3.0, 0.0),
            Vector3::new(0.0, 0.0, 4.0),
        );
        assert_eq!(bounds.to_array(), [0.0, -3.0, -4.0, 0.0, 3.0, 4.0]);
    }

    #[test]
    fn corners_and_distances() {
        let a = Bounds3::new(Vector3::ZERO, Vector3::new(1.0, 2.0, 3.0));
        let corners = a.corners();
        assert_eq!((corners[0], corners[7]), (a.min, a.max));
        assert_eq!(corners[5], Vector3::new(1.0, 0.0, 3.0));
        assert_eq!(a.distance_to(Vector3::new(0.5, 1.0, 1.0)), 0.0);
        assert_eq!(a.distance_to(Vector3::new(4.0, 6.0, 1.0)), 5.0);
    }
}
