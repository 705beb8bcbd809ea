//! The pinhole camera of the conventions: aimed at the target, image
//! vertical as near GCS +Y as possible, a 35 mm film whose longer side
//! spans 36 mm behind a lens of the given focal length; with an aperture,
//! a thin lens (depth of field) about the same pinhole.

use super::ray::Ray;
use crate::geometry::Vector3;
use crate::scene::Camera;

pub struct PinholeCamera {
    position: Vector3,
    forward: Vector3,
    right: Vector3,
    up: Vector3,
    /// Film size in millimetres, and the image size in pixels.
    film_width: f64,
    film_height: f64,
    focal_length: f64,
    width: f64,
    height: f64,
    lens: Option<ThinLens>,
}

/// A thin lens: rays from a disk about the pinhole, each aimed at the
/// point where the pinhole ray through its image position meets the plane
/// of sharp focus.
#[derive(Clone, Copy, Debug, PartialEq)]
struct ThinLens {
    /// `focal_length / (2 N)` scene units.
    radius: f64,
    /// How far in front of the camera the plane of focus lies.
    focus_depth: f64,
}

impl PinholeCamera {
    pub fn new(camera: &Camera, width: u32, height: u32) -> Self {
        let forward = normalize(camera.target - camera.position);
        let mut right = forward.cross(Vector3::new(0.0, 1.0, 0.0));
        if right.length() <= 1e-12 {
            // Straight up or down: the image horizontal is GCS +X.
            right = Vector3::new(1.0, 0.0, 0.0);
        }
        let right = normalize(right);
        let up = right.cross(forward);
        let longer = f64::from(width.max(height));
        // The reader makes sure the focus lies in front of the camera.
        let lens = camera.lens.map(|lens| ThinLens {
            radius: lens.radius(camera.focal_length),
            focus_depth: (lens.focus - camera.position).dot(forward),
        });
        PinholeCamera {
            position: camera.position,
            forward,
            right,
            up,
            film_width: 36.0 * f64::from(width) / longer,
            film_height: 36.0 * f64::from(height) / longer,
            focal_length: camera.focal_length,
            width: f64::from(width),
            height: f64::from(height),
            lens,
        }
    }

    /// Whether rays start on a lens rather than at the pinhole.
    pub fn has_lens(&self) -> bool {
        self.lens.is_some()
    }

    /// The ray through image position `(x, y)` (as [`PinholeCamera::ray`])
    /// from the point of the lens that `lens_sample` (in the unit square)
    /// maps to by Shirley and Chiu's concentric mapping; the pinhole ray
    /// without a lens.
    pub fn lens_ray(&self, x: f64, y: f64, lens_sample: [f64; 2]) -> Ray {
        let Some(lens) = self.lens else {
            return self.ray(x, y);
        };
        let film_x = (x / self.width - 0.5) * self.film_width;
        let film_y = (0.5 - y / self.height) * self.film_height;
        // Its component along `forward` is the focal length.
        let direction = self.forward * self.focal_length + self.right * film_x + self.up * film_y;
        let focus = self.position + direction * (lens.focus_depth / self.focal_length);
        let [u, v] = concentric_disk(lens_sample);
        let origin = self.position + self.right * (u * lens.radius) + self.up * (v * lens.radius);
        Ray::new(origin, normalize(focus - origin))
    }

    /// The ray through image position `(x, y)` in pixels, from the top-left
    /// corner of the image (`x` right, `y` down; pixel centres at +0.5).
    pub fn ray(&self, x: f64, y: f64) -> Ray {
        let film_x = (x / self.width - 0.5) * self.film_width;
        let film_y = (0.5 - y / self.height) * self.film_height;
        let direction = self.forward * self.focal_length + self.right * film_x + self.up * film_y;
        Ray::new(self.position, normalize(direction))
    }

    pub fn position(&self) -> Vector3 {
        self.position
    }

    /// `point` in the camera's frame: how far it lies to the right of the
    /// camera, above it and in front of it.
    #[inline]
    pub fn frame_coordinates(&self, point: Vector3) -> [f64; 3] {
        let relative = point - self.position;
        [
            relative.dot(self.right),
            relative.dot(self.up),
            relative.dot(self.forward),
        ]
    }

    /// Where a point whose frame coordinates are `(right, up, depth)` shows
    /// in the image, in pixels as [`PinholeCamera::ray`] takes them, from
    /// its slopes `right / depth` and `up / depth`.
    #[inline]
    pub fn image_position(&self, right_slope: f64, up_slope: f64) -> (f64, f64) {
        (
            (self.focal_length * right_slope / self.film_width + 0.5) * self.width,
            (0.5 - self.focal_length * up_slope / self.film_height) * self.height,
        )
    }
}

fn normalize(vector: Vector3) -> Vector3 {
    vector * (1.0 / vector.length())
}

/// Shirley and Chiu's concentric map of the unit square onto the unit
/// disk: area-preserving, and squares' neighbours stay neighbours, so the
/// sampler's stratification carries over to the lens.
pub fn concentric_disk([u, v]: [f64; 2]) -> [f64; 2] {
    let (a, b) = (2.0 * u - 1.0, 2.0 * v - 1.0);
    if a == 0.0 && b == 0.0 {
        return [0.0, 0.0];
    }
    let quarter = std::f64::consts::FRAC_PI_4;
    let (radius, angle) = if a.abs() > b.abs() {
        (a, quarter * (b / a))
    } else {
        (b, 2.0 * quarter - quarter * (a / b))
    };
    let (sin, cos) = angle.sin_cos();
    [radius * cos, radius * sin]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The camera of a `width` x `height` image from `position` toward
    /// `target`.
    fn pinhole_camera(
        position: Vector3,
        target: Vector3,
        focal_length: f64,
        width: u32,
        height: u32,
    ) -> PinholeCamera {
        let camera = Camera {
            position,
            target,
            focal_length,
            lens: None,
        };
        PinholeCamera::new(&camera, width, height)
    }

    #[test]
    fn looks_at_the_target_with_y_up() {
        let pinhole = pinhole_camera(Vector3::new(0.0, 0.0, 10.0), Vector3::ZERO, 50.0, 100, 100);
        let centre = pinhole.ray(50.0, 50.0);
        assert!((centre.direction - Vector3::new(0.0, 0.0, -1.0)).length() < 1e-15);
        assert!(
            pinhole.ray(50.0, 0.0).direction.y > 0.0,
            "top of the image is +Y"
        );
        assert!(
            pinhole.ray(100.0, 50.0).direction.x > 0.0,
            "right of the image is +X"
        );
        // Horizontal field of view 2 atan(18 / f).
        let edge = pinhole.ray(100.0, 50.0).direction;
        assert!((edge.x / -edge.z - 18.0 / 50.0).abs() < 1e-12);
    }

    #[test]
    fn lens_rays_meet_on_the_plane_of_focus() {
        let focus = Vector3::new(0.5, 1.0, -40.0);
        let camera = Camera {
            position: Vector3::new(0.0, 2.0, 10.0),
            target: Vector3::new(0.0, 1.0, 0.0),
            focal_length: 50.0,
            lens: Some(crate::scene::Lens {
                f_number: 2.0,
                focus,
            }),
        };
        let lens = PinholeCamera::new(&camera, 64, 48);
        let pinhole = PinholeCamera::new(
            &Camera {
                lens: None,
                ..camera
            },
            64,
            48,
        );
        assert!(lens.has_lens() && !pinhole.has_lens());
        let depth_of = |point: Vector3| pinhole.frame_coordinates(point)[2];
        let focus_depth = depth_of(focus);
        for (x, y) in [(0.0, 0.0), (31.5, 20.25), (64.0, 48.0)] {
            let through = pinhole.ray(x, y);
            let sharp = through.at(focus_depth / through.direction.dot(pinhole.forward));
            for i in 0..64 {
                let sample = crate::render::sampler::sample_2d((3, 5), i, 2, 0);
                let ray = lens.lens_ray(x, y, sample);
                // Within the lens's radius, f / (2N) = 12.5, of the pinhole,
                // in its plane.
                let offset = ray.origin - camera.position;
                assert!(offset.length() <= 12.5 * (1.0 + 1e-12));
                assert!(offset.dot(pinhole.forward).abs() < 1e-12);
                let t = (focus_depth - depth_of(ray.origin)) / ray.direction.dot(pinhole.forward);
                assert!((ray.at(t) - sharp).length() < 1e-9, "{x} {y} {i}");
            }
            let (same, pinhole_ray) = (pinhole.lens_ray(x, y, [0.3, 0.7]), pinhole.ray(x, y));
            assert_eq!(
                (same.origin, same.direction),
                (pinhole_ray.origin, pinhole_ray.direction)
            );
        }
    }

    #[test]
    fn the_concentric_map_fills_the_disk_evenly() {
        let count = 1 << 14;
        let mut second_moment = 0.0;
        for i in 0..count {
            let [u, v] = concentric_disk(crate::render::sampler::sample_2d((0, 0), i, 2, 0));
            let r2 = u * u + v * v;
            assert!(r2 <= 1.0 + 1e-15);
            second_moment += r2;
        }
        // Uniform over the disk: the mean of r^2 is 1/2.
        assert!((second_moment / f64::from(count) - 0.5).abs() < 1e-3);
        assert_eq!(concentric_disk([0.5, 0.5]), [0.0, 0.0]);
        assert!((concentric_disk([1.0, 0.5])[0] - 1.0).abs() < 1e-15);
    }

    #[test]
    fn straight_down_keeps_x_horizontal() {
        let pinhole = pinhole_camera(Vector3::new(0.0, 10.0, 0.0), Vector3::ZERO, 50.0, 64, 64);
        assert!(pinhole.ray(64.0, 32.0).direction.x > 0.0);
    }

    #[test]
    fn a_point_on_a_ray_shows_where_the_ray_was_aimed() {
        let pinhole = pinhole_camera(
            Vector3::new(3.0, -2.0, 7.0),
            Vector3::new(-1.0, 0.5, 0.0),
            35.0,
            320,
            200,
        );
        for (x, y) in [(0.0, 0.0), (320.0, 200.0), (17.25, 150.5), (160.0, 100.0)] {
            let ray = pinhole.ray(x, y);
            let [right, up, depth] = pinhole.frame_coordinates(ray.at(12.5));
            assert!(depth > 0.0);
            let (shown_x, shown_y) = pinhole.image_position(right / depth, up / depth);
            assert!((shown_x - x).abs() < 1e-9 && (shown_y - y).abs() < 1e-9);
        }
    }
}
