//! The light buffer's idea from the camera: a grid of cells over the image,
//! each listing, nearest first, the objects whose boxes could show in it.
//! Every primary ray starts at the camera, so the cell of its image
//! position holds every object it can meet, and the ray tests those alone
//! without walking the hierarchy. This is Weghorst, Hooper and Greenberg's
//! item buffer (1984) made conservative: boxes rather than visible
//! surfaces, so that the answer is the hierarchy's exactly.
//!
//! A box wholly in front of the camera shows within the rectangle of its
//! corners' image positions (perspective keeps straight lines straight in
//! front of the camera); that rectangle is widened by more than the
//! round-off of the projection. A box reaching to within round-off of the
//! camera's plane is listed everywhere, and one wholly behind it nowhere.
//! A cell that would list too many objects sends its rays through the
//! hierarchy.

use rayon::prelude::*;

use super::camera::PinholeCamera;
use super::cell_grid::{CellGrid, Footprint, Layout};
use super::light_buffer::Candidate;
use super::Region;
use crate::geometry::Bounds3;

/// A cell listing more objects than this leaves its rays to the hierarchy.
const MOST_CANDIDATES: usize = 16;
/// About this many cells per object, from `FEWEST_CELLS` to `MOST_CELLS`:
/// a small object covers a few cells, so most cells list few objects. In
/// scenes of few objects, cells of a few pixels leave more of the image to
/// the background or a single object (spotlit: 4% faster with 4,096 cells
/// than with 16; 16,384 gain nothing more).
const CELLS_PER_OBJECT: usize = 4;
const FEWEST_CELLS: usize = 1 << 12;
const MOST_CELLS: usize = 1 << 18;
/// Footprints are worked out on the render's threads in runs of this many.
const PARALLEL_OBJECTS: usize = 2048;
/// How far each box's image slopes are widened: relatively, and at least.
const PADDING: f64 = 1e-6;
/// Boxes that come nearer than this fraction of the scene's magnitude to
/// the camera's plane are listed in every cell.
const NEAR: f64 = 1e-8;

pub struct CameraBuffer {
    /// Cells over the rendered region, in pixels.
    grid: CellGrid,
    /// Slack on distances compared with `nearest`.
    pub margin: f64,
}

impl CameraBuffer {
    /// The buffer of the primary rays of `region` through `camera`, over
    /// objects with boxes `bounds`; `magnitude` bounds the coordinates of
    /// the camera and of every box.
    pub fn new(
        camera: &PinholeCamera,
        region: Region,
        bounds: &[Bounds3],
        magnitude: f64,
    ) -> CameraBuffer {
        let near_limit = NEAR * magnitude;
        let (footprints, nearest): (Vec<Footprint>, Vec<f64>) = bounds
            .par_iter()
            .with_min_len(PARALLEL_OBJECTS)
            .map(|box_| {
                (
                    footprint(camera, region, box_, near_limit),
                    box_.distance_to(camera.position()),
                )
            })
            .unzip();
        let layout = Layout {
            corner: [f64::from(region.x), f64::from(region.y)],
            size: [f64::from(region.width), f64::from(region.height)],
            cells: (bounds.len() * CELLS_PER_OBJECT).clamp(FEWEST_CELLS, MOST_CELLS),
            most_candidates: MOST_CANDIDATES,
            nearest_first: true,
        };
        CameraBuffer {
            grid: CellGrid::new(&layout, &footprints, &nearest, |_| true),
            margin: near_limit,
        }
    }

    /// Whether some cell sends its rays to the hierarchy.
    pub fn defers(&self) -> bool {
        self.grid.defers
    }

    /// The objects, nearest box first, that the primary ray through image
    /// position `(x, y)` could meet, or `None` when it must walk the
    /// hierarchy.
    #[inline]
    pub fn candidates_at(&self, x: f64, y: f64) -> Option<&[Candidate]> {
        self.grid.candidates_at(x, y)
    }
}

/// Where `box_` shows in the image, widened by more than round-off.
fn footprint(camera: &PinholeCamera, region: Region, box_: &Bounds3, near_limit: f64) -> Footprint {
    if box_.is_empty() {
        return Footprint::Nowhere;
    }
    let corners = box_
        .corners()
        .map(|corner| camera.frame_coordinates(corner));
    if !corners.iter().flatten().all(|value| value.is_finite()) {
        return Footprint::Everywhere;
    }
    let depths = corners.map(|[_, _, depth]| depth);
    let nearest_depth = depths.iter().copied().fold(f64::INFINITY, f64::min);
    let farthest_depth = depths.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    // A primary ray's points lie in front of the camera's plane.
    if farthest_depth < -near_limit {
        return Footprint::Nowhere;
    }
    if nearest_depth <= near_limit {
        return Footprint::Everywhere;
    }
    let mut low = [f64::INFINITY; 2];
    let mut high = [f64::NEG_INFINITY; 2];
    for [across, upward, depth] in corners {
        let widen = |slope: f64| PADDING * (1.0 + slope.abs());
        let (right_slope, up_slope) = (across / depth, upward / depth);
        // Image x grows with the right slope, image y with the downward one.
        let (x_low, y_high) =
            camera.image_position(right_slope - widen(right_slope), up_slope - widen(up_slope));
        let (x_high, y_low) =
            camera.image_position(right_slope + widen(right_slope), up_slope + widen(up_slope));
        low = [low[0].min(x_low), low[1].min(y_low)];
        high = [high[0].max(x_high), high[1].max(y_high)];
    }
    // Primary rays pass through the region's pixels, their corners included.
    let (left, top) = (f64::from(region.x), f64::from(region.y));
    let (right, bottom) = (
        left + f64::from(region.width),
        top + f64::from(region.height),
    );
    if high[0] < left || low[0] > right || high[1] < top || low[1] > bottom {
        return Footprint::Nowhere;
    }
    Footprint::Within { low, high }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Vector3;
    use crate::render::test_random::Random;
    use crate::scene::Camera;

    /// Every box a primary ray meets is among its cell's candidates, for
    /// cameras inside the crowd of boxes and outside it, at several scales
    /// and offsets, with rays through pixel corners, cell borders and the
    /// image's edges.
    #[test]
    fn every_box_a_primary_ray_meets_is_listed() {
        let mut random = Random(0x9e37_79b9_7f4a_7c15);
        let mut all_crossed = 0;
        for (scale, offset) in [(1.0, 0.0), (1e-4, 3.0), (1e5, -2e7), (1.0, 1e6)] {
            let offset = Vector3::new(offset, offset * 0.5, -offset);
            for position in [Vector3::new(0.5, 1.0, 30.0), Vector3::new(0.2, -0.3, 0.1)] {
                let camera = PinholeCamera::new(
                    &Camera {
                        position: position * scale + offset,
                        target: Vector3::new(0.0, 0.0, -1.0) * scale + offset,
                        focal_length: 35.0,
                        lens: None,
                    },
                    96,
                    64,
                );
                let region = Region {
                    x: 0,
                    y: 0,
                    width: 96,
                    height: 64,
                };
                let bounds = random.boxes(60, scale, offset, 1.0);
                let magnitude = bounds
                    .iter()
                    .map(Bounds3::magnitude)
                    .fold(camera.position().to_array().map(f64::abs)[0], f64::max)
                    .max(camera.position().y.abs())
                    .max(camera.position().z.abs());
                let buffer = CameraBuffer::new(&camera, region, &bounds, magnitude);
                let (mut listed, mut crossed, mut rays) = (0, 0, 0);
                for index in 0..20_000 {
                    let (x, y) = match index % 3 {
                        0 => (random.within(0.0, 96.0), random.within(0.0, 64.0)),
                        1 => (
                            (random.within(0.0, 96.0) * 4.0).round() / 4.0,
                            (random.within(0.0, 64.0) * 4.0).round() / 4.0,
                        ),
                        _ => (
                            [0.0, 96.0][index % 2],
                            (random.within(0.0, 64.0) * 2.0).round() / 2.0,
                        ),
                    };
                    let ray = camera.ray(x, y);
                    let Some(candidates) = buffer.candidates_at(x, y) else {
                        continue;
                    };
                    rays += 1;
                    listed += candidates.len();
                    assert!(candidates
                        .windows(2)
                        .all(|pair| pair[0].nearest <= pair[1].nearest));
                    for (object, box_) in bounds.iter().enumerate() {
                        if let Some((entry, _)) = ray.clip_to_box(box_, 0.0, f64::INFINITY) {
                            crossed += 1;
                            assert!(
                                candidates.iter().any(|c| c.object == object as u32
                                    && c.nearest <= entry + buffer.margin),
                                "box {object} missing at ({x}, {y}), scale {scale}"
                            );
                        }
                    }
                }
                assert!(rays > 5000, "{rays}");
                assert!(listed < 8 * rays, "{listed} for {rays}");
                all_crossed += crossed;
            }
        }
        assert!(all_crossed > 10_000, "{all_crossed}");
    }

    #[test]
    fn boxes_behind_the_camera_are_nowhere_and_around_it_everywhere() {
        let camera = PinholeCamera::new(
            &Camera {
                position: Vector3::ZERO,
                target: Vector3::new(0.0, 0.0, -1.0),
                focal_length: 50.0,
                lens: None,
            },
            64,
            64,
        );
        let region = Region {
            x: 0,
            y: 0,
            width: 64,
            height: 64,
        };
        let behind = Bounds3::new(Vector3::new(-1.0, -1.0, 1.0), Vector3::new(1.0, 1.0, 2.0));
        let around = Bounds3::new(Vector3::new(-5.0, -5.0, -5.0), Vector3::new(5.0, -4.0, 5.0));
        let ahead = Bounds3::new(Vector3::new(-0.1, -0.1, -3.0), Vector3::new(0.1, 0.1, -2.0));
        let buffer = CameraBuffer::new(&camera, region, &[behind, around, ahead], 10.0);
        let objects = |x, y| {
            buffer
                .candidates_at(x, y)
                .unwrap()
                .iter()
                .map(|c| c.object)
                .collect::<Vec<_>>()
        };
        assert_eq!(objects(32.0, 32.0), [2, 1], "nearest box first");
        assert_eq!(objects(0.0, 0.0), [1]);
        assert_eq!(objects(64.0, 64.0), [1]);
    }
}
