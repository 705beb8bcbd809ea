//! The inverse of a device described by a 3-D table of the XYZ it shows
//! (film, whose dyes are subtractive and whose layers cross-talk): for each
//! wanted colour, the code values whose trilinearly interpolated XYZ is
//! nearest it in cube-root XYZ, by damped Gauss–Newton steps from a start
//! the caller chose. `portray.display.table` documents the model; this is
//! its per-pixel search, which is too slow in array arithmetic (a 512 x 512
//! frame took some 20 s).

/// Gauss–Newton steps at most (each with up to [`HALVINGS`] tries).
pub const ITERATIONS: usize = 12;
/// How often a step that does not reduce the error is halved and tried again.
pub const HALVINGS: usize = 6;
/// The finite-difference step of the Jacobian, in code values in [0, 1].
pub const STEP: f64 = 1e-3;
/// Levenberg damping, which keeps flat regions (film's toe) from throwing
/// the step far.
pub const DAMPING: f64 = 1e-4;
/// A squared residual (cube-root XYZ) this small is the colour itself, far
/// below what a 16-bit code can tell: the search ends there.
pub const FOUND: f64 = 1e-20;

/// A table of `size`³ XYZ triples, red slowest, over code values in [0, 1].
#[derive(Debug, Clone, Copy)]
pub struct Table<'a> {
    size: usize,
    values: &'a [f64],
}

impl<'a> Table<'a> {
    /// The table, or `None` unless `values` holds `size`³ triples with `size` ≥ 2.
    pub fn new(size: usize, values: &'a [f64]) -> Option<Self> {
        (size >= 2 && values.len() == 3 * size * size * size).then_some(Self { size, values })
    }

    /// XYZ at `codes` (clamped to [0, 1]), trilinear between grid points.
    pub fn forward(&self, codes: [f64; 3]) -> [f64; 3] {
        let last = self.size - 1;
        let mut low = [0usize; 3];
        let mut fraction = [0.0; 3];
        for axis in 0..3 {
            let position = codes[axis].clamp(0.0, 1.0) * last as f64;
            low[axis] = (position.floor() as usize).min(last - 1);
            fraction[axis] = position - low[axis] as f64;
        }
        let mut result = [0.0; 3];
        for corner in 0..8 {
            let mut weight = 1.0;
            let mut index = 0;
            for axis in 0..3 {
                let offset = (corner >> (2 - axis)) & 1;
                weight *= if offset == 1 {
                    fraction[axis]
                } else {
                    1.0 - fraction[axis]
                };
                index = index * self.size + low[axis] + offset;
            }
            for (component, value) in result.iter_mut().enumerate() {
                *value += weight * self.values[3 * index + component];
            }
        }
        result
    }

    /// The cube-root XYZ at `codes` less `target` (itself in cube-root XYZ).
    fn residual(&self, codes: [f64; 3], target: [f64; 3]) -> [f64; 3] {
        let xyz = self.forward(codes);
        std::array::from_fn(|component| xyz[component].max(0.0).cbrt() - target[component])
    }

    /// The codes nearest `target` (cube-root XYZ) reached from `start`:
    /// each step solves the damped normal equations of a one-sided
    /// finite-difference Jacobian and is taken only where it reduces the
    /// squared residual (halved up to [`HALVINGS`] times otherwise). A
    /// step that finds no reduction ends the search: the next would repeat
    /// it exactly, as does a residual of [`FOUND`] or less. Colours outside
    /// the table's gamut end on its boundary.
    pub fn inverse(&self, target: [f64; 3], start: [f64; 3]) -> [f64; 3] {
        let mut codes = start.map(|code| code.clamp(0.0, 1.0));
        let mut residual = self.residual(codes, target);
        let mut error = squared(residual);
        for _ in 0..ITERATIONS {
            if error <= FOUND {
                break;
            }
            // The Jacobian, by one-sided steps away from the end of the range.
            let mut jacobian = [[0.0; 3]; 3];
            for axis in 0..3 {
                let step = if codes[axis] > 1.0 - STEP {
                    -STEP
                } else {
                    STEP
                };
                let mut moved = codes;
                moved[axis] += step;
                let changed = self.residual(moved, target);
                for row in 0..3 {
                    jacobian[row][axis] = (changed[row] - residual[row]) / step;
                }
            }
            let mut normal = [[0.0; 3]; 3];
            let mut gradient = [0.0; 3];
            for i in 0..3 {
                for j in 0..3 {
                    normal[i][j] = (0..3).map(|k| jacobian[k][i] * jacobian[k][j]).sum();
                }
                normal[i][i] += DAMPING;
                gradient[i] = (0..3).map(|k| jacobian[k][i] * residual[k]).sum();
            }
            let Some(delta) = solve(normal, gradient) else {
                break;
            };
            // Backtracking: a step is taken only where it reduces the error.
            let mut size = 1.0;
            let mut improved = false;
            for _ in 0..HALVINGS {
                let trial =
                    std::array::from_fn(|axis| (codes[axis] - size * delta[axis]).clamp(0.0, 1.0));
                let trial_residual = self.residual(trial, target);
                let trial_error = squared(trial_residual);
                if trial_error < error {
                    (codes, residual, error) = (trial, trial_residual, trial_error);
                    improved = true;
                    break;
                }
                size /= 2.0;
            }
            if !improved {
                break;
            }
        }
        codes
    }
}

fn squared(vector: [f64; 3]) -> f64 {
    vector.iter().map(|value| value * value).sum()
}

/// `matrix`⁻¹ `right` by Cramer's rule, or `None` for a singular matrix
/// (the damping makes the normal matrix positive definite, so only NaN
/// input gives one).
fn solve(matrix: [[f64; 3]; 3], right: [f64; 3]) -> Option<[f64; 3]> {
    let determinant = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let whole = determinant(matrix);
    if !whole.is_finite() || whole == 0.0 {
        return None;
    }
    let result: [f64; 3] = std::array::from_fn(|column| {
        let mut replaced = matrix;
        for row in 0..3 {
            replaced[row][column] = right[row];
        }
        determinant(replaced) / whole
    });
    result
        .iter()
        .all(|value| value.is_finite())
        .then_some(result)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A device whose XYZ is its codes squared, channel by channel, on a
    /// 9-point grid (trilinear, so only near that).
    fn square_table() -> Vec<f64> {
        let size = 9;
        let mut values = Vec::new();
        for red in 0..size {
            for green in 0..size {
                for blue in 0..size {
                    for code in [red, green, blue] {
                        let code = code as f64 / (size - 1) as f64;
                        values.push(code * code);
                    }
                }
            }
        }
        values
    }

    #[test]
    fn the_forward_map_hits_the_grid() {
        let values = square_table();
        let table = Table::new(9, &values).expect("a table");
        assert_eq!(table.forward([0.5, 0.25, 1.0]), [0.25, 0.0625, 1.0]);
        assert_eq!(table.forward([0.0; 3]), [0.0; 3]);
        assert!(Table::new(9, &values[3..]).is_none());
        assert!(Table::new(1, &values[..3]).is_none());
    }

    #[test]
    fn colours_inside_the_table_are_found() {
        let values = square_table();
        let table = Table::new(9, &values).expect("a table");
        for wanted in [[0.3, 0.6, 0.9], [0.05, 0.5, 0.95], [0.7, 0.2, 0.4]] {
            let xyz = table.forward(wanted);
            let codes = table.inverse(xyz.map(f64::cbrt), [0.5; 3]);
            let found = table.forward(codes);
            for component in 0..3 {
                assert!(
                    (found[component].cbrt() - xyz[component].cbrt()).abs() < 1e-6,
                    "{wanted:?}: {codes:?}"
                );
            }
        }
    }

    #[test]
    fn colours_outside_end_on_the_boundary_without_nan() {
        let values = square_table();
        let table = Table::new(9, &values).expect("a table");
        let codes = table.inverse([2.0, -1.0, f64::NAN], [0.5; 3]);
        assert!(
            codes.iter().all(|code| (0.0..=1.0).contains(code)),
            "{codes:?}"
        );
        let codes = table.inverse([2.0, 0.5, 0.5], [0.5; 3]);
        assert_eq!(codes[0], 1.0);
    }
}
