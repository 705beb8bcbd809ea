//! Haines and Greenberg's light buffer (1986): a cube of direction cells
//! around a point or spot light, each cell listing the objects that could
//! lie in its directions. A shadow ray looks up the cell of its direction
//! and tests those objects alone, without walking the hierarchy: on a scene
//! of a few objects under many lights, most cells list none or one.
//!
//! The lists are conservative. A point of an object on the segment from a
//! shading point to the light lies in the same direction from the light as
//! the shading point, so it projects onto the same place of the cube; each
//! object is listed in every cell its box's projection touches, widened by
//! more than the round-off of the projection. An object whose box comes
//! closer to the light than round-off allows for is listed everywhere.
//! A cell that would list a transparent object (whose attenuation the
//! hierarchy's walk multiplies in its own order) or too many objects sends
//! its rays through the hierarchy instead.

use crate::geometry::{Bounds3, Vector3};

/// Cells along each side of a face of the cube.
pub const RESOLUTION: usize = 64;
/// Scenes of more objects than this take no light buffers: their cells
/// would list too many objects to beat the hierarchy, and building them
/// would cost more than it saves.
pub const MOST_OBJECTS: usize = 4096;
/// At most this many lights take a buffer (each holds 6 x 64 x 64 cells of
/// 8 bytes, 196 KB, and its lists): about 50 MB for the most. The rest walk
/// the hierarchy.
pub const MOST_LIGHTS: usize = 256;
/// A cell listing more objects than this leaves its rays to the hierarchy.
const MOST_CANDIDATES: usize = 8;
/// How far each projected box is widened, in face coordinates (-1 to 1):
/// above the projection's round-off for any box farther from the light
/// than `NEAR` of the scene's size.
const PADDING: f64 = 1e-7;
/// Objects whose box lies within this fraction of the scene's size of the
/// light are listed in every cell.
const NEAR: f64 = 1e-8;
/// A cell's range that stands for "walk the hierarchy".
const HIERARCHY: (u32, u32) = (u32::MAX, u32::MAX);

/// An object a cell lists, with the distance from the light to its box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate {
    pub object: u32,
    pub nearest: f64,
}

pub struct LightBuffer {
    /// Each cell's range of `candidates`, faces `+x, -x, +y, -y, +z, -z`
    /// one after another, rows of `RESOLUTION` cells in each.
    cells: Vec<(u32, u32)>,
    candidates: Vec<Candidate>,
    /// Slack on distances compared with `nearest`: the near limit.
    pub margin: f64,
    /// Whether some cell sends its rays to the hierarchy.
    defers: bool,
}

/// Which cell of a face a coordinate from -1 to 1 falls in: monotonic, so a
/// widened range of coordinates covers every cell its coordinates fall in.
#[inline]
fn cell_of(coordinate: f64) -> usize {
    let scaled = (coordinate.clamp(-1.0, 1.0) + 1.0) * (0.5 * RESOLUTION as f64);
    let whole = scaled.floor().min(RESOLUTION as f64 - 1.0);
    // The integer read from the low bits of 2^52 + whole: Rust's saturating
    // float-to-integer conversion is not vectorised, this is.
    ((whole + 4_503_599_627_370_496.0).to_bits() & 0xffff_ffff) as usize
}

/// The cell of the cube (the same in every light's buffer) that the
/// direction `(x, y, z)` from the light passes through, or `u32::MAX` for no
/// direction (zero or not finite). Without branches, so that it is
/// vectorised across lights, and a shading point's lights lie every which
/// way (branches would mispredict).
#[inline(always)]
pub fn cell_of_direction(x: f64, y: f64, z: f64) -> u32 {
    let (size_x, size_y, size_z) = (x.abs(), y.abs(), z.abs());
    let x_largest = (size_x >= size_y) & (size_x >= size_z);
    let y_largest = !x_largest & (size_y >= size_z);
    // The face's depth, and the coordinates across it as `across` orders them.
    let pick = |on_x: f64, on_y: f64, on_z: f64| {
        if x_largest {
            on_x
        } else if y_largest {
            on_y
        } else {
            on_z
        }
    };
    let depth = pick(size_x, size_y, size_z);
    let along = pick(x, y, z);
    let (first, second) = (pick(y, z, x), pick(z, x, y));
    let axis = if x_largest {
        0
    } else if y_largest {
        1
    } else {
        2
    };
    let face = axis * 2 + u32::from(along < 0.0);
    // One division: the padding covers the product's extra rounding.
    let inverse = 1.0 / depth;
    let resolution = RESOLUTION as u32;
    let cell = (face * resolution + cell_of(first * inverse) as u32) * resolution
        + cell_of(second * inverse) as u32;
    if (depth > 0.0) & (depth < f64::INFINITY) {
        cell
    } else {
        u32::MAX
    }
}

/// The other two axes of a face whose axis is `axis`.
#[inline]
fn across(axis: usize) -> (usize, usize) {
    ((axis + 1) % 3, (axis + 2) % 3)
}

impl LightBuffer {
    /// The light buffer of a light at `position` over objects with boxes
    /// `bounds`; objects for which `listable` fails (not wholly opaque)
    /// send the rays of their cells through the hierarchy. `scene_size`
    /// bounds the distance between any two points of the scene.
    pub fn new(
        position: Vector3,
        bounds: &[Bounds3],
        listable: impl Fn(u32) -> bool,
        scene_size: f64,
    ) -> LightBuffer {
        let faces = 6 * RESOLUTION * RESOLUTION;
        let near_limit = NEAR * scene_size;
        let light = position.to_array();
        // Each object's rectangles of cells, face by face.
        let mut rectangles: Vec<(u32, usize, [usize; 4])> = Vec::new();
        let mut nearest = vec![0.0; bounds.len()];
        for (object, box_) in bounds.iter().enumerate() {
            if box_.is_empty() {
                continue;
            }
            let (low, high) = (box_.min.to_array(), box_.max.to_array());
            let mut low_relative = [0.0; 3];
            let mut high_relative = [0.0; 3];
            for axis in 0..3 {
                low_relative[axis] = low[axis] - light[axis];
                high_relative[axis] = high[axis] - light[axis];
            }
            let distance = box_.distance_to(position);
            nearest[object] = distance;
            if distance <= near_limit {
                for face in 0..6 {
                    rectangles.push((object as u32, face, [0, RESOLUTION - 1, 0, RESOLUTION - 1]));
                }
                continue;
            }
            for face in 0..6 {
                let axis = face / 2;
                let (depth_low, depth_high) = if face % 2 == 0 {
                    (low_relative[axis], high_relative[axis])
                } else {
                    (-high_relative[axis], -low_relative[axis])
                };
                if depth_high <= 0.0 {
                    continue;
                }
                let depth_low = depth_low.max(0.0);
                // Over a box in front of the light, a coordinate divided by
                // the depth is extreme at the box's corners; a box reaching
                // the light's plane stretches to infinity on the sides its
                // coordinates reach.
                let project = |across_axis: usize| -> (f64, f64) {
                    let (a, b) = (low_relative[across_axis], high_relative[across_axis]);
                    if depth_low > 0.0 {
                        (
                            (a / depth_low).min(a / depth_high),
                            (b / depth_low).max(b / depth_high),
                        )
                    } else {
                        (
                            if a < 0.0 {
                                f64::NEG_INFINITY
                            } else {
                                a / depth_high
                            },
                            if b > 0.0 {
                                f64::INFINITY
                            } else {
                                b / depth_high
                            },
                        )
                    }
                };
                let (first, second) = across(axis);
                let (u_low, u_high) = project(first);
                let (v_low, v_high) = project(second);
                let outside = |low: f64, high: f64| high < -1.0 - PADDING || low > 1.0 + PADDING;
                if outside(u_low, u_high) || outside(v_low, v_high) {
                    continue;
                }
                rectangles.push((
                    object as u32,
                    face,
                    [
                        cell_of(u_low - PADDING),
                        cell_of(u_high + PADDING),
                        cell_of(v_low - PADDING),
                        cell_of(v_high + PADDING),
                    ],
                ));
            }
        }

        // Count each cell's objects, then lay the lists out one after another.
        let mut counts = vec![0usize; faces];
        let mut through_hierarchy = vec![false; faces];
        let each_cell =
            |face: usize, [u0, u1, v0, v1]: [usize; 4], visit: &mut dyn FnMut(usize)| {
                for u in u0..=u1 {
                    for v in v0..=v1 {
                        visit((face * RESOLUTION + u) * RESOLUTION + v);
                    }
                }
            };
        for &(object, face, rectangle) in &rectangles {
            let opaque = listable(object);
            each_cell(face, rectangle, &mut |cell| {
                counts[cell] += 1;
                through_hierarchy[cell] |= !opaque;
            });
        }
        let mut cells = vec![HIERARCHY; faces];
        let mut next = 0u32;
        for cell in 0..faces {
            through_hierarchy[cell] |= counts[cell] > MOST_CANDIDATES;
            if !through_hierarchy[cell] {
                cells[cell] = (next, next);
                next += counts[cell] as u32;
            }
        }
        let mut candidates = vec![
            Candidate {
                object: 0,
                nearest: 0.0
            };
            next as usize
        ];
        for &(object, face, rectangle) in &rectangles {
            each_cell(face, rectangle, &mut |cell| {
                let range = &mut cells[cell];
                if *range != HIERARCHY {
                    candidates[range.1 as usize] = Candidate {
                        object,
                        nearest: nearest[object as usize],
                    };
                    range.1 += 1;
                }
            });
        }
        LightBuffer {
            defers: cells.contains(&HIERARCHY),
            cells,
            candidates,
            margin: near_limit,
        }
    }

    /// Whether some cell sends its rays to the hierarchy.
    pub fn defers(&self) -> bool {
        self.defers
    }

    /// The objects that could block a shadow ray between the light and a
    /// point in `direction` from it (the point less the light's position,
    /// at any length), or `None` when the ray must walk the hierarchy.
    #[inline]
    pub fn candidates(&self, direction: Vector3) -> Option<&[Candidate]> {
        self.candidates_in(cell_of_direction(direction.x, direction.y, direction.z))
    }

    /// [`LightBuffer::candidates`] for the cell [`cell_of_direction`] gives.
    #[inline]
    pub fn candidates_in(&self, cell: u32) -> Option<&[Candidate]> {
        let (start, end) = *self.cells.get(cell as usize)?;
        (start != u32::MAX).then(|| &self.candidates[start as usize..end as usize])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::test_random::Random;
    use crate::render::Ray;

    /// Every box the segment from a point to the light passes through is
    /// among its cell's candidates, for boxes and points anywhere around
    /// the light (near it, far, straddling its planes), at several scales
    /// and offsets.
    #[test]
    fn every_box_a_shadow_segment_meets_is_listed() {
        let mut random = Random(0x2545_f491_4f6c_dd1d);
        for (scale, offset) in [(1.0, 0.0), (1e-4, 3.0), (1e5, -2e7), (1.0, 1e6)] {
            let light =
                Vector3::new(offset, offset * 0.5, -offset) + Vector3::new(0.3, 0.1, -0.2) * scale;
            let boxes = random.boxes(14, scale, Vector3::new(offset, offset * 0.5, -offset), 1.5);
            let size = 100.0 * scale + 4.0 * offset.abs();
            let buffer = LightBuffer::new(light, &boxes, |_| true, size);
            let (mut listed_somewhere, mut crossed, mut listed) = (0, 0, 0);
            for index in 0..40_000 {
                let point = if index % 2 == 0 {
                    Vector3::new(
                        random.within(-12.0, 12.0),
                        random.within(-12.0, 12.0),
                        random.within(-12.0, 12.0),
                    ) * scale
                        + Vector3::new(offset, offset * 0.5, -offset)
                } else {
                    // Beyond a point of a box's boundary (its edges and
                    // corners often): the segment grazes the box.
                    let on = random.point_of(&boxes[index / 2 % boxes.len()]);
                    light + (on - light) * random.within(1.000_001, 3.0)
                };
                let offset_to_light = light - point;
                let distance = offset_to_light.length();
                let ray = Ray::new(point, offset_to_light * (1.0 / distance));
                let Some(candidates) = buffer.candidates(point - light) else {
                    continue;
                };
                listed_somewhere += 1;
                listed += candidates.len();
                for (object, box_) in boxes.iter().enumerate() {
                    if ray.clip_to_box(box_, 0.0, distance).is_some() {
                        crossed += 1;
                        assert!(
                            candidates.iter().any(|c| c.object == object as u32
                                && c.nearest <= distance + buffer.margin),
                            "box {object} missing at scale {scale}, offset {offset}"
                        );
                    }
                }
            }
            assert!(
                listed_somewhere > 1000 && crossed > 1000,
                "{listed_somewhere} {crossed}"
            );
            // And the lists are short: under one object a ray on average.
            assert!(listed < listed_somewhere, "{listed} for {listed_somewhere}");
        }
    }

    #[test]
    fn a_box_around_the_light_is_everywhere_and_transparent_ones_defer() {
        let light = Vector3::new(1.0, 2.0, 3.0);
        let around = Bounds3::new(
            light - Vector3::new(1.0, 1.0, 1.0),
            light + Vector3::new(1.0, 1.0, 1.0),
        );
        let aside = Bounds3::new(Vector3::new(10.0, 0.0, 0.0), Vector3::new(11.0, 1.0, 1.0));
        let buffer = LightBuffer::new(light, &[around, aside], |object| object == 0, 100.0);
        for direction in [
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(0.0, -1.0, 0.0),
            Vector3::new(-0.3, 0.2, 0.9),
        ] {
            let listed = buffer.candidates(direction).unwrap();
            assert_eq!(listed.iter().map(|c| c.object).collect::<Vec<_>>(), [0]);
        }
        // Toward the transparent box: through the hierarchy.
        assert!(buffer.candidates(Vector3::new(9.5, -1.5, -2.5)).is_none());
        assert!(buffer.candidates(Vector3::new(0.0, 0.0, 0.0)).is_none());
    }
}
