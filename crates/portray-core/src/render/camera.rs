//! The pinhole camera of the conventions: aimed at the target, image
//! vertical as near GCS +Y as possible, a 35 mm film whose longer side
//! spans 36 mm behind a lens of the given focal length.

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
        }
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
