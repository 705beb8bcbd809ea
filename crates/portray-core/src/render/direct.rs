//! The geometry of every light at a shading point, worked out for all the
//! lights at once: directions, distances, cosines and the Cook-Torrance
//! factors, in loops over the lights' coordinates side by side that the
//! compiler turns into four-wide vector arithmetic. The integrator then
//! walks the lights one by one for what needs branches (cones, shadows).
//! On 32 lights this is most of the shading's arithmetic, with its square
//! roots, divisions and `exp`.

use std::f64::consts::PI;

use super::light_buffer::cell_of_direction;
use crate::geometry::Vector3;

/// Below this, `exp` is under 1e-304: nothing a highlight's other factors
/// (at most about 1e4) can bring back to the image's float32 range.
const UNDERFLOW: f64 = -700.0;

/// The lights' positions (beams: the direction toward them) and axes, one
/// array per coordinate.
#[derive(Clone, Debug, Default)]
pub struct LightTable {
    position: [Vec<f64>; 3],
    axis: [Vec<f64>; 3],
    /// Whether the light is a beam (parallel light).
    beam: Vec<bool>,
    /// The cosine of a spot's cone (-2 for other lights): outside it, a
    /// light's highlight is not worked out.
    cos_cutoff: Vec<f64>,
}

impl LightTable {
    /// `lights` as (beam, position or, for beams, the unit direction of
    /// their light, unit axis, cosine of the cone or -2).
    pub fn new(lights: impl IntoIterator<Item = (bool, Vector3, Vector3, f64)>) -> LightTable {
        let mut table = LightTable::default();
        for (beam, position, axis, cos_cutoff) in lights {
            table.cos_cutoff.push(cos_cutoff);
            for (k, value) in position.to_array().into_iter().enumerate() {
                table.position[k].push(value);
            }
            for (k, value) in axis.to_array().into_iter().enumerate() {
                table.axis[k].push(value);
            }
            table.beam.push(beam);
        }
        table
    }

    fn len(&self) -> usize {
        self.beam.len()
    }
}

/// What the surface offers every light: where it is, its normal, the
/// direction toward the eye, and its Cook-Torrance constants.
#[derive(Clone, Copy, Debug)]
pub struct SurfacePoint {
    pub point: Vector3,
    pub normal: Vector3,
    pub view: Vector3,
    pub cos_view: f64,
    /// Whether the surface has highlights at all (K_S > 0).
    pub specular: bool,
    /// Beckmann's slope parameter `m`.
    pub roughness: f64,
    /// The effective index whose Fresnel reflectance is the highlight's
    /// colour for all bands (composite opaque surfaces), else `None`.
    pub fresnel_index: Option<f64>,
}

/// Each light's geometry at one shading point, one array per quantity.
#[derive(Clone, Debug, Default)]
pub struct LightGeometry {
    /// Unit direction toward the light.
    pub direction: [Vec<f64>; 3],
    /// Distance to the light: infinite for beams, 0 for a light at the point.
    pub distance: Vec<f64>,
    /// Inverse-square fall-off (1 for beams).
    pub falloff: Vec<f64>,
    pub cos_light: Vec<f64>,
    /// The cosine of the light's axis with the direction from the light.
    pub cos_axis: Vec<f64>,
    /// The half vector's cosine with the direction toward the eye: the
    /// Fresnel angle of the highlight (where `highlight` > 0).
    pub cos_half: Vec<f64>,
    /// `D G / (pi (N.E))` (0 where the highlight cannot be seen).
    pub highlight: Vec<f64>,
    /// The Fresnel reflectance at `cos_half` for `fresnel_index` (where
    /// `highlight` > 0).
    pub fresnel: Vec<f64>,
    /// The light buffer cell of the direction from the light to the point
    /// (`light_buffer::cell_of_direction`).
    pub cell: Vec<u32>,
}

impl LightGeometry {
    /// Works out the geometry at `surface` of the lights four at a time,
    /// and returns how many it did (a multiple of four): the rest are left
    /// to [`light_at`], as are all of them when there are fewer than four.
    pub fn compute(&mut self, table: &LightTable, surface: &SurfacePoint) -> usize {
        let count = table.len();
        if self.distance.len() != count {
            let [dx, dy, dz] = &mut self.direction;
            for values in [
                dx,
                dy,
                dz,
                &mut self.distance,
                &mut self.falloff,
                &mut self.cos_light,
                &mut self.cos_axis,
                &mut self.cos_half,
                &mut self.highlight,
                &mut self.fresnel,
            ] {
                values.resize(count, 0.0);
            }
            self.cell.resize(count, u32::MAX);
        }
        let [px, py, pz] = surface.point.to_array();
        let [nx, ny, nz] = surface.normal.to_array();
        let [vx, vy, vz] = surface.view.to_array();
        // A surface without highlights is seen by no light's highlight.
        let cos_view = if surface.specular {
            surface.cos_view
        } else {
            0.0
        };
        let inverse_m_squared = 1.0 / (surface.roughness * surface.roughness);
        let inverse_pi_cos_view = 1.0 / (PI * cos_view);
        // Without branches, each slice cut to the same length so that the
        // loop has no bounds checks and is vectorised.
        let count = count - count % 4;
        if count == 0 {
            return 0;
        }
        let [tx, ty, tz] = &table.position;
        let (tx, ty, tz) = (&tx[..count], &ty[..count], &tz[..count]);
        let [ax, ay, az] = &table.axis;
        let (ax, ay, az) = (&ax[..count], &ay[..count], &az[..count]);
        let beams = &table.beam[..count];
        let [dx, dy, dz] = &mut self.direction;
        let (dx, dy, dz) = (&mut dx[..count], &mut dy[..count], &mut dz[..count]);
        let distances = &mut self.distance[..count];
        let falloffs = &mut self.falloff[..count];
        let cos_lights = &mut self.cos_light[..count];
        let cos_axes = &mut self.cos_axis[..count];
        let cos_halves = &mut self.cos_half[..count];
        let highlights = &mut self.highlight[..count];
        let cells = &mut self.cell[..count];
        for i in 0..count {
            // Toward the light, and how far.
            let (ox, oy, oz) = (tx[i] - px, ty[i] - py, tz[i] - pz);
            let length = (ox * ox + oy * oy + oz * oz).sqrt();
            let inverse = 1.0 / length;
            let beam = beams[i];
            let (lx, ly, lz) = if beam {
                (tx[i], ty[i], tz[i])
            } else {
                (ox * inverse, oy * inverse, oz * inverse)
            };
            dx[i] = lx;
            dy[i] = ly;
            dz[i] = lz;
            cells[i] = cell_of_direction(-lx, -ly, -lz);
            distances[i] = if beam { f64::INFINITY } else { length };
            falloffs[i] = if beam { 1.0 } else { inverse * inverse };
            let cos_light = nx * lx + ny * ly + nz * lz;
            cos_lights[i] = cos_light;
            cos_axes[i] = -(lx * ax[i] + ly * ay[i] + lz * az[i]);

            // The half vector and the Cook-Torrance term of `cook_torrance_geometry`.
            let (hx, hy, hz) = (lx + vx, ly + vy, lz + vz);
            let half_length = (hx * hx + hy * hy + hz * hz).sqrt();
            let inverse_half = 1.0 / half_length;
            let n_dot_h = (nx * hx + ny * hy + nz * hz) * inverse_half;
            let e_dot_h = (vx * hx + vy * hy + vz * hz) * inverse_half;
            cos_halves[i] = e_dot_h;
            let seen = (cos_view > 0.0)
                & (cos_light > 0.0)
                & (n_dot_h > 0.0)
                & (e_dot_h > 0.0)
                & (half_length > 0.0);
            let n_dot_h = if seen { n_dot_h } else { 1.0 };
            let e_dot_h_safe = if seen { e_dot_h } else { 1.0 };
            let inverse_cos_squared = 1.0 / (n_dot_h * n_dot_h);
            let exponent = (1.0 - inverse_cos_squared) * inverse_m_squared;
            let distribution =
                exp_lanes(exponent) * inverse_m_squared * inverse_cos_squared * inverse_cos_squared;
            let attenuation =
                (2.0 * n_dot_h * cos_view.min(cos_light) / e_dot_h_safe).clamp(0.0, 1.0);
            let highlight = distribution * attenuation * inverse_pi_cos_view;
            highlights[i] = if seen & (exponent >= UNDERFLOW) {
                highlight
            } else {
                0.0
            };
        }
        if let Some(index) = surface.fresnel_index {
            let fresnels = &mut self.fresnel[..count];
            let cos_halves = &self.cos_half[..count];
            for i in 0..count {
                fresnels[i] = fresnel_above_one(cos_halves[i], index);
            }
        }
        count
    }

    /// Light `i`'s geometry, as [`LightGeometry::compute`] worked it out.
    #[inline(always)]
    pub fn light(&self, i: usize) -> OneLight {
        OneLight {
            direction: Vector3::new(
                self.direction[0][i],
                self.direction[1][i],
                self.direction[2][i],
            ),
            distance: self.distance[i],
            falloff: self.falloff[i],
            cos_light: self.cos_light[i],
            cos_axis: self.cos_axis[i],
            cos_half: self.cos_half[i],
            highlight: self.highlight[i],
            fresnel: self.fresnel[i],
            cell: Some(self.cell[i]),
        }
    }
}

/// One light's geometry at a shading point (the fields of [`LightGeometry`]).
#[derive(Clone, Copy, Debug)]
pub struct OneLight {
    pub direction: Vector3,
    pub distance: f64,
    pub falloff: f64,
    pub cos_light: f64,
    pub cos_axis: f64,
    pub cos_half: f64,
    pub highlight: f64,
    pub fresnel: f64,
    /// The light buffer cell, where it was worked out (four lights at a time).
    pub cell: Option<u32>,
}

/// One light's geometry at `surface` as [`LightGeometry::compute`] works
/// it out, the highlight's arithmetic left out where it is not seen (the
/// point faces away, it lies outside a spot's cone, or the surface has no
/// highlights): for the lights it leaves, given by their kind (beam or not),
/// position (for beams, the direction of their light), axis and cone (-2
/// for none).
#[inline(always)]
pub fn light_at(
    beam: bool,
    position: Vector3,
    axis: Vector3,
    cos_cutoff: f64,
    surface: &SurfacePoint,
) -> OneLight {
    let (direction, distance, falloff) = if beam {
        (position, f64::INFINITY, 1.0)
    } else {
        let offset = position - surface.point;
        let length = offset.length();
        let inverse = 1.0 / length;
        (offset * inverse, length, inverse * inverse)
    };
    let cos_light = surface.normal.dot(direction);
    let cos_axis = -direction.dot(axis);
    let mut light = OneLight {
        direction,
        distance,
        falloff,
        cos_light,
        cos_axis,
        cos_half: 0.0,
        highlight: 0.0,
        fresnel: 0.0,
        cell: None,
    };
    let cos_view = if surface.specular {
        surface.cos_view
    } else {
        0.0
    };
    if !(cos_view > 0.0 && cos_light > 0.0 && cos_axis >= cos_cutoff) {
        return light;
    }
    let half_sum = direction + surface.view;
    let half_length = half_sum.length();
    let inverse_half = 1.0 / half_length;
    let n_dot_h = surface.normal.dot(half_sum) * inverse_half;
    let e_dot_h = surface.view.dot(half_sum) * inverse_half;
    light.cos_half = e_dot_h;
    if !(n_dot_h > 0.0 && e_dot_h > 0.0 && half_length > 0.0) {
        return light;
    }
    let inverse_m_squared = 1.0 / (surface.roughness * surface.roughness);
    let inverse_cos_squared = 1.0 / (n_dot_h * n_dot_h);
    let exponent = (1.0 - inverse_cos_squared) * inverse_m_squared;
    if exponent < UNDERFLOW {
        return light;
    }
    let distribution =
        exponent.exp() * inverse_m_squared * inverse_cos_squared * inverse_cos_squared;
    let attenuation = (2.0 * n_dot_h * cos_view.min(cos_light) / e_dot_h).clamp(0.0, 1.0);
    light.highlight = distribution * attenuation / (PI * cos_view);
    if let Some(index) = surface.fresnel_index {
        light.fresnel = fresnel_above_one(e_dot_h, index);
    }
    light
}

/// `optics::fresnel_dielectric` for an index above 1 (no total internal
/// reflection), without its branches.
#[inline]
fn fresnel_above_one(cos_incident: f64, index: f64) -> f64 {
    let cos_i = cos_incident.clamp(0.0, 1.0);
    let sin_t_squared = (1.0 - cos_i * cos_i) / (index * index);
    let cos_t = (1.0 - sin_t_squared).sqrt();
    let parallel = (index * cos_i - cos_t) / (index * cos_i + cos_t);
    let perpendicular = (cos_i - index * cos_t) / (cos_i + index * cos_t);
    0.5 * (parallel * parallel + perpendicular * perpendicular)
}

/// `exp(x)` for `x` from -708 to 709 (clamped to that range), within 2 ulps,
/// in arithmetic the compiler can vectorise: Cody and Waite's reduction to
/// `r` in `[-ln 2 / 2, ln 2 / 2]`, its Taylor series to degree 13 (summed by
/// Estrin's scheme), and the power of two put straight into the exponent
/// bits.
#[inline]
pub fn exp_lanes(x: f64) -> f64 {
    // 1 / n!, from n = 13 down to 0.
    const TAYLOR: [f64; 14] = [
        1.0 / 6_227_020_800.0,
        1.0 / 479_001_600.0,
        1.0 / 39_916_800.0,
        1.0 / 3_628_800.0,
        1.0 / 362_880.0,
        1.0 / 40_320.0,
        1.0 / 5_040.0,
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
        1.0 / 2.0,
        1.0,
        1.0,
    ];
    const LOG2_E: f64 = std::f64::consts::LOG2_E;
    // ln 2 split so that k ln2_high is exact for |k| < 2^11.
    const LN2_HIGH: f64 = 0.693_147_180_369_123_8;
    const LN2_LOW: f64 = 1.908_214_929_270_587_7e-10;
    // 1.5 * 2^52: adding it rounds to an integer held in the low bits.
    const SHIFTER: f64 = 6_755_399_441_055_744.0;
    let x = x.clamp(-708.0, 709.0);
    let shifted = x * LOG2_E + SHIFTER;
    let k = shifted - SHIFTER;
    let r = (x - k * LN2_HIGH) - k * LN2_LOW;
    // Estrin's scheme: pairs of terms, pairs of pairs, and so on, so that
    // the sum is four short dependency chains rather than Horner's thirteen
    // multiplications and additions one after another (32 lights: 5-9%
    // less CPU, to the same float32 image).
    let c = |n: usize| TAYLOR[13 - n];
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    let pair = |n: usize| c(n) + c(n + 1) * r;
    let low = (pair(0) + pair(2) * r2) + (pair(4) + pair(6) * r2) * r4;
    let high = (pair(8) + pair(10) * r2) + pair(12) * r4;
    let sum = low + high * r8;
    let power = shifted
        .to_bits()
        .wrapping_sub(SHIFTER.to_bits())
        .wrapping_add(1023)
        .wrapping_shl(52);
    sum * f64::from_bits(power)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::test_random::Random;

    /// The reference `D G / (pi (N.E))` for a light in direction `to_light`.
    fn reference_highlight(surface: &SurfacePoint, to_light: Vector3) -> f64 {
        let half = (to_light + surface.view) * (1.0 / (to_light + surface.view).length());
        cook_torrance_geometry(
            surface.normal.dot(half),
            surface.cos_view,
            surface.normal.dot(to_light),
            surface.view.dot(half),
            surface.roughness,
        )
    }

    /// Light `i` of `table` through [`light_at`].
    fn one_light(table: &LightTable, i: usize, surface: &SurfacePoint) -> OneLight {
        let at = |k: usize| {
            Vector3::new(
                table.position[0][k],
                table.position[1][k],
                table.position[2][k],
            )
        };
        let axis = Vector3::new(table.axis[0][i], table.axis[1][i], table.axis[2][i]);
        light_at(table.beam[i], at(i), axis, table.cos_cutoff[i], surface)
    }
    use crate::render::optics::{cook_torrance_geometry, fresnel_of_index};

    #[test]
    fn exp_lanes_is_within_two_ulps_of_libm() {
        let mut x: f64 = -708.0;
        let mut worst: f64 = 0.0;
        while x < 709.0 {
            for value in [x, x * 1.000_123, -x.abs().sqrt(), x * 1e-9] {
                let value = value.clamp(-708.0, 709.0);
                let expected = value.exp();
                let error = (exp_lanes(value) - expected).abs() / expected;
                worst = worst.max(error);
            }
            x += 0.013_7;
        }
        assert!(worst <= 2.0 * f64::EPSILON, "{worst:e}");
        assert_eq!(exp_lanes(0.0), 1.0);
    }

    #[test]
    fn the_lights_geometry_matches_the_scalar_formulas() {
        let table = LightTable::new([
            (
                false,
                Vector3::new(3.0, 4.0, 5.0),
                Vector3::new(0.0, -1.0, 0.0),
                -2.0,
            ),
            (
                true,
                Vector3::new(0.0, 0.6, 0.8),
                Vector3::new(0.0, -0.6, -0.8),
                -2.0,
            ),
            (
                false,
                Vector3::new(-2.0, -1.0, 0.5),
                Vector3::new(1.0, 0.0, 0.0),
                -2.0,
            ),
            (
                false,
                Vector3::new(0.1, 0.2, 0.3),
                Vector3::new(1.0, 0.0, 0.0),
                -2.0,
            ),
            (
                false,
                Vector3::new(0.4, 9.0, -0.3),
                Vector3::new(0.0, -1.0, 0.0),
                -2.0,
            ),
        ]);
        let point = Vector3::new(0.1, 0.2, 0.3);
        let normal = Vector3::new(0.0, 1.0, 0.0);
        let view = Vector3::new(0.6, 0.8, 0.0);
        let surface = SurfacePoint {
            point,
            normal,
            view,
            cos_view: normal.dot(view),
            specular: true,
            roughness: 0.3,
            fresnel_index: Some(1.9),
        };
        let mut geometry = LightGeometry::default();
        let whole = geometry.compute(&table, &surface);
        let at = |i: usize| {
            if i < whole {
                geometry.light(i)
            } else {
                one_light(&table, i, &surface)
            }
        };
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-13 * b.abs().max(1e-300);
        for i in 0..table.len() {
            if at(i).distance == 0.0 {
                continue; // the light at the point (index 3) is skipped
            }
            let to_light = at(i).direction;
            let half = (to_light + view) * (1.0 / (to_light + view).length());
            let expected = reference_highlight(&surface, to_light);
            assert!(close(at(i).highlight, expected), "{i}");
            if expected > 0.0 {
                let fresnel = fresnel_of_index(view.dot(half), 1.9);
                assert!(close(at(i).fresnel, fresnel));
            }
        }
        assert_eq!(at(1).distance, f64::INFINITY);
        assert_eq!(at(1).falloff, 1.0);
        assert!(close(
            at(0).distance,
            (2.9f64 * 2.9 + 3.8 * 3.8 + 4.7 * 4.7).sqrt()
        ));
        assert_eq!(at(3).distance, 0.0);
        // Light 2 is below the surface: no highlight.
        assert!(at(2).cos_light < 0.0 && at(2).highlight == 0.0);
    }

    #[test]
    fn random_lights_and_surfaces_match_the_reference_formulas() {
        let mut random = Random(0x9e37_79b9_7f4a_7c15);
        let mut uniform = || random.uniform();
        let mut geometry = LightGeometry::default();
        let mut compared = 0;
        for _ in 0..2_000 {
            let unit = |uniform: &mut dyn FnMut() -> f64| {
                let v = Vector3::new(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5);
                v * (1.0 / v.length())
            };
            let normal = unit(&mut uniform);
            let view = unit(&mut uniform);
            let roughness = 0.02 + uniform();
            let index = 1.0 + 3.0 * uniform();
            let point = Vector3::new(uniform(), uniform(), uniform()) * 100.0;
            let lights: Vec<(bool, Vector3, Vector3)> = (0..9)
                .map(|k| {
                    let position = Vector3::new(uniform(), uniform(), uniform()) * 300.0;
                    (
                        k % 4 == 0,
                        if k % 4 == 0 {
                            unit(&mut uniform)
                        } else {
                            position
                        },
                        unit(&mut uniform),
                    )
                })
                .collect();
            let table = LightTable::new(
                lights
                    .iter()
                    .map(|&(beam, position, axis)| (beam, position, axis, -2.0)),
            );
            let surface = SurfacePoint {
                point,
                normal,
                view,
                cos_view: normal.dot(view).clamp(0.0, 1.0),
                specular: true,
                roughness,
                fresnel_index: Some(index),
            };
            let whole = geometry.compute(&table, &surface);
            assert_eq!(whole, 8);
            let at = |i: usize| {
                if i < whole {
                    geometry.light(i)
                } else {
                    one_light(&table, i, &surface)
                }
            };
            for (i, (beam, position, axis)) in lights.iter().enumerate() {
                let (to_light, distance) = if *beam {
                    (*position, f64::INFINITY)
                } else {
                    let offset = *position - point;
                    (offset * (1.0 / offset.length()), offset.length())
                };
                let found = at(i).direction;
                assert!((found - to_light).length() < 1e-14);
                assert!(distance.is_infinite() == at(i).distance.is_infinite());
                assert!(*beam || (at(i).distance - distance).abs() < 1e-12 * distance);
                assert!((at(i).cos_axis + to_light.dot(*axis)).abs() < 1e-14);
                let half = (to_light + view) * (1.0 / (to_light + view).length());
                let expected = reference_highlight(&surface, to_light);
                let highlight = at(i).highlight;
                // The exponent -tan^2 / m^2 magnifies the cosines' rounding
                // (by 2 / (m^2 cos^3)): within 1e-10 for m >= 0.02.
                assert!(
                    (highlight - expected).abs() <= 1e-10 * expected + 1e-290,
                    "{highlight:e} against {expected:e}"
                );
                compared += usize::from(expected > 1e-3);
                if highlight > 0.0 {
                    let fresnel = fresnel_of_index(view.dot(half), index);
                    assert!((at(i).fresnel - fresnel).abs() <= 1e-14);
                }
            }
        }
        assert!(compared > 1_000, "{compared}");
    }
}
