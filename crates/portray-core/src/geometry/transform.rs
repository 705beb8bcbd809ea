use super::Vector3;

/// An affine map `p -> L p + t`, stored as three rows of `[L | t]`.
///
/// Names follow "destination from source": `world_from_object.apply_point(p)`
/// takes a point in an object's local coordinates (LCS) to global ones (GCS).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Affine3 {
    pub rows: [[f64; 4]; 3],
}

impl Affine3 {
    pub const IDENTITY: Affine3 = Affine3 {
        rows: [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
        ],
    };

    pub fn from_row_major(values: [f64; 12]) -> Self {
        let mut rows = [[0.0; 4]; 3];
        for (index, value) in values.into_iter().enumerate() {
            rows[index / 4][index % 4] = value;
        }
        Self { rows }
    }

    pub fn to_row_major(&self) -> [f64; 12] {
        let mut values = [0.0; 12];
        for (index, value) in values.iter_mut().enumerate() {
            *value = self.rows[index / 4][index % 4];
        }
        values
    }

    /// The map `p -> p + offset`.
    pub fn translation(offset: Vector3) -> Self {
        Self {
            rows: [
                [1.0, 0.0, 0.0, offset.x],
                [0.0, 1.0, 0.0, offset.y],
                [0.0, 0.0, 1.0, offset.z],
            ],
        }
    }

    /// The map that multiplies each coordinate by its factor.
    pub fn scaling(factors: Vector3) -> Self {
        Self {
            rows: [
                [factors.x, 0.0, 0.0, 0.0],
                [0.0, factors.y, 0.0, 0.0],
                [0.0, 0.0, factors.z, 0.0],
            ],
        }
    }

    /// Right-handed rotation about the X axis by `degrees`.
    pub fn rotation_x(degrees: f64) -> Self {
        let (sine, cosine) = sin_cos_degrees(degrees);
        Self {
            rows: [
                [1.0, 0.0, 0.0, 0.0],
                [0.0, cosine, -sine, 0.0],
                [0.0, sine, cosine, 0.0],
            ],
        }
    }

    /// Right-handed rotation about the Y axis by `degrees`.
    pub fn rotation_y(degrees: f64) -> Self {
        let (sine, cosine) = sin_cos_degrees(degrees);
        Self {
            rows: [
                [cosine, 0.0, sine, 0.0],
                [0.0, 1.0, 0.0, 0.0],
                [-sine, 0.0, cosine, 0.0],
            ],
        }
    }

    /// Right-handed rotation about the Z axis by `degrees`.
    pub fn rotation_z(degrees: f64) -> Self {
        let (sine, cosine) = sin_cos_degrees(degrees);
        Self {
            rows: [
                [cosine, -sine, 0.0, 0.0],
                [sine, cosine, 0.0, 0.0],
                [0.0, 0.0, 1.0, 0.0],
            ],
        }
    }

    /// The instance transform of the scene language:
    /// `T(at) . Rz . Ry . Rx . S(scale)`.
    pub fn instance(at: Vector3, scale: Vector3, rotate_degrees: Vector3) -> Self {
        Self::translation(at)
            .then_after(&Self::rotation_z(rotate_degrees.z))
            .then_after(&Self::rotation_y(rotate_degrees.y))
            .then_after(&Self::rotation_x(rotate_degrees.x))
            .then_after(&Self::scaling(scale))
    }

    /// The composition `self . inner`: apply `inner` first, then `self`.
    pub fn then_after(&self, inner: &Affine3) -> Affine3 {
        let mut rows = [[0.0; 4]; 3];
        for (row, out) in rows.iter_mut().enumerate() {
            for (column, entry) in out.iter_mut().enumerate() {
                let mut sum = if column == 3 { self.rows[row][3] } else { 0.0 };
                for k in 0..3 {
                    sum += self.rows[row][k] * inner.rows[k][column];
                }
                *entry = sum;
            }
        }
        Affine3 { rows }
    }

    pub fn apply_point(&self, point: Vector3) -> Vector3 {
        let r = &self.rows;
        Vector3::new(
            r[0][0] * point.x + r[0][1] * point.y + r[0][2] * point.z + r[0][3],
            r[1][0] * point.x + r[1][1] * point.y + r[1][2] * point.z + r[1][3],
            r[2][0] * point.x + r[2][1] * point.y + r[2][2] * point.z + r[2][3],
        )
    }

    pub fn apply_vector(&self, vector: Vector3) -> Vector3 {
        let r = &self.rows;
        Vector3::new(
            r[0][0] * vector.x + r[0][1] * vector.y + r[0][2] * vector.z,
            r[1][0] * vector.x + r[1][1] * vector.y + r[1][2] * vector.z,
            r[2][0] * vector.x + r[2][1] * vector.y + r[2][2] * vector.z,
        )
    }

    /// Column `index` of the linear part: the image of a unit axis vector.
    pub fn axis(&self, index: usize) -> Vector3 {
        Vector3::new(
            self.rows[0][index],
            self.rows[1][index],
            self.rows[2][index],
        )
    }

    pub fn offset(&self) -> Vector3 {
        self.axis(3)
    }

    pub fn determinant(&self) -> f64 {
        let r = &self.rows;
        r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1])
            - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
            + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0])
    }

    /// The inverse map, or `None` when the linear part is singular or the
    /// result does not fit in f64.
    pub fn inverse(&self) -> Option<Affine3> {
        let r = &self.rows;
        let determinant = self.determinant();
        if determinant == 0.0 || !determinant.is_finite() {
            return None;
        }
        let cofactor =
            |a: usize, b: usize, c: usize, d: usize| r[a][b] * r[c][d] - r[a][d] * r[c][b];
        let linear = [
            [
                cofactor(1, 1, 2, 2),
                -cofactor(0, 1, 2, 2),
                cofactor(0, 1, 1, 2),
            ],
            [
                -cofactor(1, 0, 2, 2),
                cofactor(0, 0, 2, 2),
                -cofactor(0, 0, 1, 2),
            ],
            [
                cofactor(1, 0, 2, 1),
                -cofactor(0, 0, 2, 1),
                cofactor(0, 0, 1, 1),
            ],
        ];
        let mut rows = [[0.0; 4]; 3];
        for row in 0..3 {
            for column in 0..3 {
                rows[row][column] = linear[row][column] / determinant;
            }
        }
        let offset = self.offset();
        for row in rows.iter_mut() {
            row[3] = -(row[0] * offset.x + row[1] * offset.y + row[2] * offset.z);
        }
        let inverse = Affine3 { rows };
        inverse.is_finite().then_some(inverse)
    }

    pub fn is_finite(&self) -> bool {
        self.rows.iter().flatten().all(|value| value.is_finite())
    }
}

/// Sine and cosine of an angle in degrees, exact at multiples of 90 degrees
/// so that axis-aligned instances stay exactly axis-aligned.
fn sin_cos_degrees(degrees: f64) -> (f64, f64) {
    let reduced = degrees.rem_euclid(360.0);
    if reduced == 0.0 {
        (0.0, 1.0)
    } else if reduced == 90.0 {
        (1.0, 0.0)
    } else if reduced == 180.0 {
        (0.0, -1.0)
    } else if reduced == 270.0 {
        (-1.0, 0.0)
    } else {
        reduced.to_radians().sin_cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_close(a: Vector3, b: Vector3) {
        assert!(
            (a - b).length() <= 1e-12 * (1.0 + b.length()),
            "{a:?} != {b:?}"
        );
    }

    #[test]
    fn rotations_are_right_handed() {
        let x = Vector3::new(1.0, 0.0, 0.0);
        let y = Vector3::new(0.0, 1.0, 0.0);
        let z = Vector3::new(0.0, 0.0, 1.0);
        assert_eq!(Affine3::rotation_z(90.0).apply_vector(x), y);
        assert_eq!(Affine3::rotation_x(90.0).apply_vector(y), z);
        assert_eq!(Affine3::rotation_y(90.0).apply_vector(z), x);
        assert_eq!(Affine3::rotation_z(-90.0).apply_vector(x), -y);
    }

    #[test]
    fn instance_order_is_translate_rotate_z_y_x_scale() {
        let transform = Affine3::instance(
            Vector3::new(10.0, 20.0, 30.0),
            Vector3::new(2.0, 3.0, 4.0),
            Vector3::new(90.0, 0.0, 90.0),
        );
        // (1,0,0) -> scale (2,0,0) -> Rx keeps it -> Rz gives (0,2,0) -> translate.
        assert_close(
            transform.apply_point(Vector3::new(1.0, 0.0, 0.0)),
            Vector3::new(10.0, 22.0, 30.0),
        );
        // (0,1,0) -> (0,3,0) -> Rx (0,0,3) -> Rz keeps it -> translate.
        assert_close(
            transform.apply_point(Vector3::new(0.0, 1.0, 0.0)),
            Vector3::new(10.0, 20.0, 33.0),
        );
    }

    #[test]
    fn inverse_undoes_the_map() {
        let transform = Affine3::instance(
            Vector3::new(-3.0, 1e6, 7.5),
            Vector3::new(0.5, 2.0, 1e-3),
            Vector3::new(12.0, -40.0, 77.0),
        );
        let inverse = transform.inverse().expect("invertible");
        // Round-off in world space (~1e6 * eps) grows by the condition
        // number (1/1e-3) on the way back to object space.
        let point = Vector3::new(0.25, -4.0, 9.0);
        let back = inverse.apply_point(transform.apply_point(point));
        assert!(
            (back - point).length() <= 1e6 / 1e-3 * f64::EPSILON * 4.0,
            "{back:?}"
        );
        let world = Vector3::new(3.0, 1e6 + 2.0, -8.0);
        assert_close(transform.apply_point(inverse.apply_point(world)), world);
    }

    #[test]
    fn singular_maps_have_no_inverse() {
        assert!(Affine3::scaling(Vector3::new(1.0, 0.0, 1.0))
            .inverse()
            .is_none());
    }
}
