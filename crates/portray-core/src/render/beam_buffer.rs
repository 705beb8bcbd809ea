//! The light buffer of a beam: its light comes from one direction, so a
//! shadow ray from any point runs parallel to every other, and what can
//! block it is what lies in the point's column along the beam. A grid
//! across the beam lists, cell by cell, the objects whose boxes' shadows
//! (their projections along the beam) touch the cell; a shadow ray tests
//! its point's cell's objects, leaving out those wholly behind the point.
//!
//! The projection is along one direction, so it has no singular place, and
//! its round-off is a fixed fraction of the scene's magnitude, which the
//! footprints are widened by many times over.

use rayon::prelude::*;

use super::cell_grid::{CellGrid, Footprint, Layout};
use super::light_buffer::Candidate;
use crate::geometry::{Bounds3, Vector3};

/// At most this many beams take a buffer (each up to 65,536 cells of 8
/// bytes and 32 entries of 16 bytes a cell: 34 MB at the very most, about
/// 2.5 MB over 10,000 small objects); the others walk the hierarchy.
pub const MOST_BEAMS: usize = 8;
/// A cell listing more objects than this leaves its rays to the hierarchy.
const MOST_CANDIDATES: usize = 24;
/// About this many cells per object, up to `MOST_CELLS`.
const CELLS_PER_OBJECT: usize = 4;
const MOST_CELLS: usize = 1 << 16;
/// Footprints are worked out on the render's threads in runs of this many.
const PARALLEL_OBJECTS: usize = 2048;
/// Footprints are widened, and depths given slack, by this fraction of the
/// scene's magnitude: thousands of times the round-off of a dot product.
const PADDING: f64 = 1e-11;

pub struct BeamBuffer {
    /// The unit direction toward the light, and two across it.
    toward_light: Vector3,
    across: [Vector3; 2],
    grid: CellGrid,
    /// Slack on depths compared with `nearest`.
    pub margin: f64,
}

impl BeamBuffer {
    /// The buffer of a beam whose light comes from the unit direction
    /// `toward_light`, over objects with boxes `bounds`; objects for which
    /// `listable` fails (not wholly opaque) send the rays of their cells
    /// through the hierarchy. `magnitude` bounds every box's coordinates.
    pub fn new(
        toward_light: Vector3,
        bounds: &[Bounds3],
        listable: impl Fn(u32) -> bool,
        magnitude: f64,
    ) -> BeamBuffer {
        let across = perpendiculars(toward_light);
        let padding = PADDING * magnitude;
        // Each box's rectangle across the beam, and (as `nearest`) how far
        // it reaches toward the light, negated: a box that reaches less far
        // than a point lies wholly behind it.
        let (footprints, nearest): (Vec<Footprint>, Vec<f64>) = bounds
            .par_iter()
            .with_min_len(PARALLEL_OBJECTS)
            .map(|box_| {
                if box_.is_empty() {
                    return (Footprint::Nowhere, 0.0);
                }
                let mut low = [f64::INFINITY; 2];
                let mut high = [f64::NEG_INFINITY; 2];
                let mut reach = f64::NEG_INFINITY;
                for corner in box_.corners() {
                    for (axis, direction) in across.iter().enumerate() {
                        let coordinate = corner.dot(*direction);
                        low[axis] = low[axis].min(coordinate - padding);
                        high[axis] = high[axis].max(coordinate + padding);
                    }
                    reach = reach.max(corner.dot(toward_light));
                }
                let finite = low.iter().chain(&high).all(|value| value.is_finite());
                let footprint = if finite {
                    Footprint::Within { low, high }
                } else {
                    Footprint::Everywhere
                };
                (footprint, -reach)
            })
            .unzip();
        let (mut all_low, mut all_high) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for footprint in &footprints {
            if let Footprint::Within { low, high } = footprint {
                for axis in 0..2 {
                    all_low[axis] = all_low[axis].min(low[axis]);
                    all_high[axis] = all_high[axis].max(high[axis]);
                }
            }
        }
        let size = if all_low[0] <= all_high[0] {
            [all_high[0] - all_low[0], all_high[1] - all_low[1]]
        } else {
            all_low = [0.0; 2];
            [0.0; 2]
        };
        let layout = Layout {
            corner: all_low,
            size,
            cells: (bounds.len() * CELLS_PER_OBJECT).min(MOST_CELLS),
            most_candidates: MOST_CANDIDATES,
            nearest_first: false,
        };
        BeamBuffer {
            toward_light,
            across,
            grid: CellGrid::new(&layout, &footprints, &nearest, listable),
            margin: padding,
        }
    }

    /// Whether some cell sends its rays to the hierarchy.
    pub fn defers(&self) -> bool {
        self.grid.defers
    }

    /// The objects that could block a shadow ray from `point` toward the
    /// light, with the point's depth to compare their `nearest` with (an
    /// object whose `nearest` exceeds it lies behind the point), or `None`
    /// when the ray must walk the hierarchy.
    #[inline]
    pub fn candidates(&self, point: Vector3) -> Option<(&[Candidate], f64)> {
        let listed = self
            .grid
            .candidates_at(point.dot(self.across[0]), point.dot(self.across[1]))?;
        Some((listed, -point.dot(self.toward_light)))
    }
}

/// Two unit directions perpendicular to the unit `axis` and to each other.
fn perpendiculars(axis: Vector3) -> [Vector3; 2] {
    // Crossed with the world axis it is least aligned with, for accuracy.
    let helper = if axis.x.abs() <= axis.y.abs() && axis.x.abs() <= axis.z.abs() {
        Vector3::new(1.0, 0.0, 0.0)
    } else if axis.y.abs() <= axis.z.abs() {
        Vector3::new(0.0, 1.0, 0.0)
    } else {
        Vector3::new(0.0, 0.0, 1.0)
    };
    let first = axis.cross(helper);
    let first = first * (1.0 / first.length());
    [first, axis.cross(first)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::test_random::Random;
    use crate::render::Ray;

    /// Every box a shadow ray toward the beam passes through is among the
    /// candidates of its point's cell, and near enough, for points anywhere
    /// (on boxes' faces and corners often), at several scales and offsets.
    #[test]
    fn every_box_a_shadow_ray_meets_is_listed() {
        let mut random = Random(0x5851_f42d_4c95_7f2d);
        for (scale, offset) in [(1.0, 0.0), (1e-4, 3.0), (1e5, -2e7), (1.0, 1e6)] {
            let offset = Vector3::new(offset, -offset * 0.5, offset * 0.25);
            let toward = Vector3::new(
                random.within(-1.0, 1.0),
                random.within(-1.0, 1.0),
                random.within(-1.0, 1.0),
            );
            let toward = toward * (1.0 / toward.length());
            let boxes = random.boxes(300, scale, offset, 0.8);
            let magnitude = boxes.iter().map(Bounds3::magnitude).fold(0.0, f64::max);
            let buffer = BeamBuffer::new(toward, &boxes, |_| true, magnitude);
            let (mut rays, mut crossed, mut listed) = (0, 0, 0);
            for index in 0..20_000 {
                let point = random.point_of(&boxes[index % boxes.len()]);
                let ray = Ray::new(point, toward);
                let Some((candidates, depth)) = buffer.candidates(point) else {
                    continue;
                };
                rays += 1;
                listed += candidates.len();
                for (object, box_) in boxes.iter().enumerate() {
                    if ray.clip_to_box(box_, 0.0, f64::INFINITY).is_some() {
                        crossed += 1;
                        assert!(
                            candidates
                                .iter()
                                .any(|c| c.object == object as u32
                                    && c.nearest <= depth + buffer.margin),
                            "box {object} missing at scale {scale}"
                        );
                    }
                }
            }
            assert!(rays > 10_000 && crossed > 10_000, "{rays} {crossed}");
            assert!(listed < 8 * rays, "{listed} for {rays}");
        }
    }

    #[test]
    fn transparent_boxes_defer_to_the_hierarchy_and_behind_is_farther() {
        let toward = Vector3::new(0.0, 0.0, 1.0);
        let low = Bounds3::new(Vector3::new(0.0, 0.0, 0.0), Vector3::new(1.0, 1.0, 1.0));
        let high = Bounds3::new(Vector3::new(0.0, 0.0, 5.0), Vector3::new(1.0, 1.0, 6.0));
        let aside = Bounds3::new(Vector3::new(3.0, 0.0, 0.0), Vector3::new(4.0, 1.0, 1.0));
        let buffer = BeamBuffer::new(toward, &[low, high, aside], |object| object != 2, 10.0);
        let (listed, depth) = buffer.candidates(Vector3::new(0.5, 0.5, 3.0)).unwrap();
        let ahead: Vec<u32> = listed
            .iter()
            .filter(|c| c.nearest <= depth + buffer.margin)
            .map(|c| c.object)
            .collect();
        assert_eq!(ahead, [1], "the lower box lies behind the point");
        assert!(buffer.candidates(Vector3::new(3.5, 0.5, 0.5)).is_none());
    }
}
