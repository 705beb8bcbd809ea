//! What the render module's unit tests share: a small seeded generator
//! (xorshift64), so that a failure reproduces from its seed.

pub struct Random(pub u64);

impl Random {
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [low, high).
    pub fn within(&mut self, low: f64, high: f64) -> f64 {
        low + (high - low) * self.uniform()
    }

    /// A point of `bounds` whose every coordinate is its low side, its high
    /// side or uniform between, a third of the time each: often on a face,
    /// an edge or a corner.
    pub fn point_of(&mut self, bounds: &crate::geometry::Bounds3) -> crate::geometry::Vector3 {
        crate::geometry::Vector3::new(
            self.side_or_between(bounds.min.x, bounds.max.x),
            self.side_or_between(bounds.min.y, bounds.max.y),
            self.side_or_between(bounds.min.z, bounds.max.z),
        )
    }

    /// `low`, `high` or uniform between, a third of the time each.
    fn side_or_between(&mut self, low: f64, high: f64) -> f64 {
        match (self.uniform() * 3.0) as u32 {
            0 => low,
            1 => high,
            _ => self.within(low, high),
        }
    }

    /// `count` boxes with centres in the cube of side 20 `scale` about
    /// `offset`, each half side from 0.01 to `largest_half` times `scale`.
    pub fn boxes(
        &mut self,
        count: usize,
        scale: f64,
        offset: crate::geometry::Vector3,
        largest_half: f64,
    ) -> Vec<crate::geometry::Bounds3> {
        use crate::geometry::{Bounds3, Vector3};
        (0..count)
            .map(|_| {
                let centre = Vector3::new(
                    self.within(-10.0, 10.0),
                    self.within(-10.0, 10.0),
                    self.within(-10.0, 10.0),
                ) * scale
                    + offset;
                let half = Vector3::new(
                    self.within(0.01, largest_half),
                    self.within(0.01, largest_half),
                    self.within(0.01, largest_half),
                ) * scale;
                Bounds3::new(centre - half, centre + half)
            })
            .collect()
    }
}
