//! Glossy surfaces: the Beckmann microfacet lobe importance-sampled for
//! reflection and for rough-dielectric transmission (Walter, Marschner, Li
//! and Torrance, "Microfacet Models for Refraction through Rough
//! Surfaces", EGSR 2007), with the Smith shadowing-masking term that
//! matches Beckmann's distribution.
//!
//! The distribution is the highlight's (`optics::beckmann`, Cook and
//! Torrance's form `exp(-tan^2 a / m^2) / (m^2 cos^4 a)`, whose integral
//! against `cos a` over the hemisphere is `pi`), so `D / pi` is the
//! normalised density of microfacet normals that the sampler draws from.
//! A glossy surface's BRDF is Walter's `F D G / (4 pi (N.V)(N.L))`; light
//! from the lights is shaded by the same BRDF (`glossy_highlight`), so
//! that a light and a lit object look alike in the lobe.

use std::f64::consts::PI;

use super::optics::beckmann;
use crate::geometry::Vector3;

/// An orthonormal frame about a unit normal (Duff et al., "Building an
/// Orthonormal Basis, Revisited", JCGT 6(1), 2017: no branch on the
/// normal's direction but its sign, and exact for every unit normal).
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    pub tangent: Vector3,
    pub bitangent: Vector3,
    pub normal: Vector3,
}

impl Frame {
    pub fn new(normal: Vector3) -> Frame {
        let sign = 1.0f64.copysign(normal.z);
        let a = -1.0 / (sign + normal.z);
        let b = normal.x * normal.y * a;
        Frame {
            tangent: Vector3::new(
                1.0 + sign * normal.x * normal.x * a,
                sign * b,
                -sign * normal.x,
            ),
            bitangent: Vector3::new(b, sign + normal.y * normal.y * a, -normal.y),
            normal,
        }
    }

    /// The direction of local coordinates `(x, y, z)` (z along the normal).
    #[inline]
    pub fn to_world(self, x: f64, y: f64, z: f64) -> Vector3 {
        self.tangent * x + self.bitangent * y + self.normal * z
    }
}

/// A microfacet normal drawn from Beckmann's distribution of slope `m`
/// about `frame`'s normal, with density `D(h) cos(h) / pi` per solid angle
/// (`tan^2 = -m^2 ln(1 - u)`, the azimuth `2 pi v`).
#[inline]
pub fn sample_normal(frame: &Frame, m: f64, [u, v]: [f64; 2]) -> Vector3 {
    // ln(1 - u) with u in [0, 1): finite, and exact for small u.
    let tan_squared = -m * m * (-u).ln_1p();
    let cos = 1.0 / (1.0 + tan_squared).sqrt();
    let sin = (tan_squared / (1.0 + tan_squared)).sqrt();
    let (sin_phi, cos_phi) = (2.0 * PI * v).sin_cos();
    frame.to_world(sin * cos_phi, sin * sin_phi, cos)
}

/// Smith's masking for Beckmann's distribution of slope `m`, of a direction
/// at cosine `cos` from the normal, seen on a microfacet at cosine
/// `cos_facet` from the direction (0 where the two disagree in sign):
/// Walter et al.'s rational form of `1 / (1 + Lambda)`, within 0.35%.
#[inline]
pub fn smith_masking(cos: f64, cos_facet: f64, m: f64) -> f64 {
    if cos_facet * cos <= 0.0 {
        return 0.0;
    }
    let cos = cos.abs().min(1.0);
    let sin = (1.0 - cos * cos).max(0.0).sqrt();
    if sin == 0.0 {
        return 1.0;
    }
    // a = 1 / (m tan), written as cos / (m sin).
    let a = cos / (m * sin);
    if a >= 1.6 {
        return 1.0;
    }
    (3.535 * a + 2.181 * a * a) / (1.0 + 2.276 * a + 2.577 * a * a)
}

/// What one draw from the lobe gives: the new ray's direction, its weight
/// `f cos / pdf` without Fresnel's factor (which the caller takes at
/// `cos_facet`, the cosine between the view and the microfacet normal),
/// and whether it was refracted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LobeSample {
    pub direction: Vector3,
    pub weight: f64,
    pub cos_facet: f64,
    pub refracted: bool,
}

/// Walter's weight for a sampled microfacet normal `h` (eq. 41, the same
/// for reflection and refraction): `|V.h| G / (|V.N| |h.N|)`.
#[inline]
fn weight(view: Vector3, out: Vector3, h: Vector3, normal: Vector3, m: f64) -> f64 {
    let (cos_view, cos_out, cos_h) = (view.dot(normal), out.dot(normal), h.dot(normal));
    let (view_h, out_h) = (view.dot(h), out.dot(h));
    let g = smith_masking(cos_view, view_h, m) * smith_masking(cos_out, out_h, m);
    if g == 0.0 || cos_h <= 0.0 || cos_view <= 0.0 {
        return 0.0;
    }
    view_h.abs() * g / (cos_view * cos_h)
}

/// A reflected direction drawn from the glossy lobe of slope `m` for the
/// view direction `view` (toward the eye) at a surface of unit `normal`
/// facing it; `None` where the draw leaves the surface's side (the
/// sample's share of light is then lost, as in the lobe itself).
#[inline]
pub fn sample_reflection(
    view: Vector3,
    normal: Vector3,
    m: f64,
    u: [f64; 2],
) -> Option<LobeSample> {
    let h = sample_normal(&Frame::new(normal), m, u);
    let cos_facet = view.dot(h);
    if cos_facet <= 0.0 {
        return None;
    }
    let direction = h * (2.0 * cos_facet) - view;
    if direction.dot(normal) <= 0.0 {
        return None;
    }
    let weight = weight(view, direction, h, normal, m);
    (weight > 0.0).then_some(LobeSample {
        direction,
        weight,
        cos_facet,
        refracted: false,
    })
}

/// A direction drawn from a rough dielectric's lobe of slope `m`:
/// `fresnel(cos_facet)` gives the interface's reflectance at the sampled
/// microfacet and the refracted ray's cosine (`None`: total internal
/// reflection) for the relative index `eta = n_beyond / n_here`;
/// reflection is chosen with that probability (`choice` < F), refraction
/// otherwise, so that the weight carries no Fresnel factor: the caller
/// multiplies a reflection by its reflectance over F and a refraction by
/// its transmission over 1 - F.
#[inline]
pub fn sample_dielectric(
    view: Vector3,
    normal: Vector3,
    m: f64,
    eta: f64,
    u: [f64; 2],
    choice: f64,
    fresnel: impl Fn(f64, f64) -> (f64, Option<f64>),
) -> Option<(LobeSample, f64)> {
    let h = sample_normal(&Frame::new(normal), m, u);
    let cos_facet = view.dot(h);
    if cos_facet <= 0.0 {
        return None;
    }
    let (reflectance, cos_transmitted) = fresnel(cos_facet, eta);
    let refract = cos_transmitted.filter(|_| choice >= reflectance);
    let (direction, refracted) = match refract {
        Some(cos_t) => {
            let ratio = 1.0 / eta;
            let direction = view * -ratio + h * (ratio * cos_facet - cos_t);
            (direction * (1.0 / direction.length()), true)
        }
        None => (h * (2.0 * cos_facet) - view, false),
    };
    // Reflection stays on the viewer's side, refraction crosses.
    let side = direction.dot(normal);
    if (side <= 0.0) != refracted || side == 0.0 {
        return None;
    }
    let weight = weight(view, direction, h, normal, m);
    (weight > 0.0).then_some((
        LobeSample {
            direction,
            weight,
            cos_facet,
            refracted,
        },
        reflectance,
    ))
}

/// The highlight factor of a glossy surface for a light in direction
/// `light` (its irradiance-free intensity times this times Fresnel is the
/// light's highlight): the tracer's `pi f (N.L)` of Walter's BRDF,
/// `D G / (4 (N.V))` with `D` the highlight's Beckmann and `G` Smith's.
/// (The tracer's lights are `pi` times their radiant intensity: its
/// diffuse term `K_D C E (N.L)` is the Lambertian `K_D C / pi` of them.)
/// Returns the factor and the Fresnel cosine `V.H`.
#[inline]
pub fn glossy_highlight(view: Vector3, light: Vector3, normal: Vector3, m: f64) -> (f64, f64) {
    let (cos_view, cos_light) = (view.dot(normal), light.dot(normal));
    let sum = view + light;
    let length = sum.length();
    if cos_view <= 0.0 || cos_light <= 0.0 || length == 0.0 {
        return (0.0, 0.0);
    }
    let h = sum * (1.0 / length);
    let cos_half = view.dot(h);
    let g = smith_masking(cos_view, cos_half, m) * smith_masking(cos_light, light.dot(h), m);
    (beckmann(h.dot(normal), m) * g / (4.0 * cos_view), cos_half)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::optics::fresnel_dielectric;
    use crate::render::sampler::{sample_1d, sample_2d};

    fn unit(x: f64, y: f64, z: f64) -> Vector3 {
        let v = Vector3::new(x, y, z);
        v * (1.0 / v.length())
    }

    /// The view at `degrees` from the normal (0, 0, 1).
    fn view_at(degrees: f64) -> Vector3 {
        let (sin, cos) = degrees.to_radians().sin_cos();
        Vector3::new(sin, 0.0, cos)
    }

    /// The lobe's directional albedo for F = 1 by quadrature over the
    /// microfacet normals: `int D/pi (h) G (V.h) / (V.N) dw_h` with `D`
    /// evaluated (`optics::beckmann`), over the normals whose mirror
    /// direction stays above the surface (or, with `eta`, the reflected or
    /// refracted share `fresnel` gives each).
    fn albedo_by_quadrature(view: Vector3, m: f64, eta: Option<f64>) -> f64 {
        let normal = Vector3::new(0.0, 0.0, 1.0);
        // Beyond tan = 7 m the distribution is below e^-49 of its peak.
        let theta_most = (7.0 * m).atan().min(PI / 2.0);
        let (steps_theta, steps_phi) = (600, 360);
        let (d_theta, d_phi) = (theta_most / steps_theta as f64, 2.0 * PI / steps_phi as f64);
        let mut sum = 0.0;
        for i in 0..steps_theta {
            let theta = (i as f64 + 0.5) * d_theta;
            let (sin, cos) = theta.sin_cos();
            for j in 0..steps_phi {
                let phi = (j as f64 + 0.5) * d_phi;
                let h = Vector3::new(sin * phi.cos(), sin * phi.sin(), cos);
                let density = beckmann(cos, m) / PI * cos * sin * d_theta * d_phi;
                let cos_facet = view.dot(h);
                if cos_facet <= 0.0 {
                    continue;
                }
                let reflected = h * (2.0 * cos_facet) - view;
                let mut value = 0.0;
                let reflectance = match eta {
                    None => 1.0,
                    Some(eta) => {
                        let (f, cos_t) = fresnel_dielectric(cos_facet, eta);
                        if let Some(cos_t) = cos_t {
                            let ratio = 1.0 / eta;
                            let t = view * -ratio + h * (ratio * cos_facet - cos_t);
                            if t.dot(normal) < 0.0 {
                                value +=
                                    (1.0 - f) * weight(view, unit(t.x, t.y, t.z), h, normal, m);
                            }
                        }
                        f
                    }
                };
                if reflected.dot(normal) > 0.0 {
                    value += reflectance * weight(view, reflected, h, normal, m);
                }
                sum += density * value;
            }
        }
        sum
    }

    #[test]
    fn the_distribution_integrates_to_pi() {
        // int D cos dw = pi, so D / pi is the density the sampler draws from.
        for m in [0.05, 0.2, 0.5] {
            let steps = 200_000;
            let d = (PI / 2.0) / f64::from(steps);
            let integral: f64 = (0..steps)
                .map(|i| {
                    let theta = (f64::from(i) + 0.5) * d;
                    beckmann(theta.cos(), m) * theta.cos() * theta.sin() * d * 2.0 * PI
                })
                .sum();
            assert!((integral / PI - 1.0).abs() < 1e-6, "{m}: {integral}");
        }
    }

    #[test]
    fn sampled_normals_follow_the_distribution() {
        // The fraction of draws within angle t of the normal against the
        // distribution's: 1 - exp(-tan^2 t / m^2).
        let frame = Frame::new(unit(0.3, -0.2, 0.9));
        for m in [0.05, 0.3] {
            let count = 1 << 14;
            for t in [0.5 * m, m, 2.0 * m] {
                let within = (0..count)
                    .filter(|&i| {
                        let h = sample_normal(&frame, m, sample_2d((0, 0), i, 0, 0));
                        (h.length() - 1.0).abs() < 1e-12 && h.dot(frame.normal) > t.cos()
                    })
                    .count();
                let expected = 1.0 - (-(t.tan() / m).powi(2)).exp();
                let found = within as f64 / f64::from(count);
                assert!(
                    (found - expected).abs() < 2e-3,
                    "{m} {t}: {found} {expected}"
                );
            }
        }
    }

    #[test]
    fn white_furnace_reflection_within_one_percent() {
        // For F = 1: the mean weight of the sampled lobe (what the tracer
        // adds up) against the lobe's albedo by quadrature of the evaluated
        // distribution, for roughness from near-mirror to very rough and
        // views from normal to grazing.
        let normal = Vector3::new(0.0, 0.0, 1.0);
        for m in [0.05, 0.1, 0.3, 0.5] {
            for degrees in [0.0, 30.0, 60.0, 80.0, 88.0] {
                let view = view_at(degrees);
                let count = 1u32 << 16;
                let sampled = (0..count)
                    .filter_map(|i| sample_reflection(view, normal, m, sample_2d((1, 1), i, 4, 0)))
                    .map(|sample| sample.weight)
                    .sum::<f64>()
                    / f64::from(count);
                let expected = albedo_by_quadrature(view, m, None);
                assert!(
                    (sampled / expected - 1.0).abs() < 0.01,
                    "m {m}, {degrees} degrees: sampled {sampled}, quadrature {expected}"
                );
                // Energy is kept: none is made, and single scattering loses
                // little (6-10% at m = 0.5 near the normal, more at grazing).
                assert!(
                    expected <= 1.0 + 1e-3 && expected > 0.5,
                    "{m} {degrees}: {expected}"
                );
                if degrees <= 30.0 {
                    let least = if m <= 0.1 { 0.98 } else { 0.88 };
                    assert!(expected > least, "{m} {degrees}: {expected}");
                }
            }
        }
    }

    #[test]
    fn white_furnace_rough_dielectric_within_one_percent() {
        // A rough interface with K_S = 1: reflected and refracted weights
        // (by Fresnel's choice) against the quadrature, entering glass and
        // leaving it (total internal reflection included).
        let normal = Vector3::new(0.0, 0.0, 1.0);
        for eta in [1.5, 1.0 / 1.5] {
            for m in [0.05, 0.3, 0.5] {
                for degrees in [0.0, 40.0, 70.0, 85.0] {
                    let view = view_at(degrees);
                    let count = 1u32 << 16;
                    let sampled = (0..count)
                        .filter_map(|i| {
                            let u = sample_2d((2, 3), i, 4, 0);
                            let choice = sample_1d((2, 3), i, 6, 0);
                            sample_dielectric(view, normal, m, eta, u, choice, fresnel_dielectric)
                        })
                        .map(|(sample, _)| sample.weight)
                        .sum::<f64>()
                        / f64::from(count);
                    let expected = albedo_by_quadrature(view, m, Some(eta));
                    assert!(
                        (sampled / expected - 1.0).abs() < 0.01,
                        "eta {eta}, m {m}, {degrees} degrees: {sampled} against {expected}"
                    );
                    assert!(expected <= 1.0 + 1e-3, "{eta} {m} {degrees}: {expected}");
                }
            }
        }
    }

    #[test]
    fn smooth_limits_are_the_mirror_and_snell() {
        let normal = Vector3::new(0.0, 0.0, 1.0);
        let view = view_at(35.0);
        let m = 1e-4;
        let sample = sample_reflection(view, normal, m, [0.5, 0.25]).unwrap();
        let mirror = normal * (2.0 * view.dot(normal)) - view;
        assert!((sample.direction - mirror).length() < 1e-3);
        assert!((sample.weight - 1.0).abs() < 1e-3);
        let (refracted, _) =
            sample_dielectric(view, normal, m, 1.5, [0.5, 0.25], 0.99, fresnel_dielectric).unwrap();
        assert!(refracted.refracted);
        let sin_t = (35f64.to_radians().sin()) / 1.5;
        assert!((refracted.direction.z + (1.0 - sin_t * sin_t).sqrt()).abs() < 1e-3);
        assert!((refracted.weight - 1.0).abs() < 1e-3);
    }

    #[test]
    fn the_glossy_highlight_is_the_lobe_seen_from_the_light() {
        // Reciprocity of the BRDF behind both: f(V, L) = f(L, V), so
        // highlight(V, L) cos_V = highlight(L, V) cos_L.
        let normal = Vector3::new(0.0, 0.0, 1.0);
        let (v, l) = (unit(0.3, 0.1, 0.8), unit(-0.5, 0.2, 0.6));
        for m in [0.05, 0.2, 0.5] {
            let (a, cos_a) = glossy_highlight(v, l, normal, m);
            let (b, cos_b) = glossy_highlight(l, v, normal, m);
            assert!((a * v.z - b * l.z).abs() < 1e-12 * a.max(1e-300));
            assert!((cos_a - cos_b).abs() < 1e-15);
        }
        // Integrated over the light's directions, pi f cos is the albedo:
        // the highlight of a uniform sky of lights is the lobe's reflection
        // of it.
        let view = view_at(45.0);
        let m = 0.3;
        let (steps_theta, steps_phi) = (800, 400);
        let mut sum = 0.0;
        for i in 0..steps_theta {
            let theta = (f64::from(i) + 0.5) * (PI / 2.0) / f64::from(steps_theta);
            for j in 0..steps_phi {
                let phi = (f64::from(j) + 0.5) * 2.0 * PI / f64::from(steps_phi);
                let l = Vector3::new(
                    theta.sin() * phi.cos(),
                    theta.sin() * phi.sin(),
                    theta.cos(),
                );
                let solid = theta.sin()
                    * (PI / 2.0 / f64::from(steps_theta))
                    * (2.0 * PI / f64::from(steps_phi));
                // The light's E (N.L) dw with E = L / pi per unit radiance.
                sum += glossy_highlight(view, l, normal, m).0 * solid / PI;
            }
        }
        let albedo = albedo_by_quadrature(view, m, None);
        assert!((sum / albedo - 1.0).abs() < 0.005, "{sum} {albedo}");
    }

    #[test]
    fn frames_are_orthonormal() {
        for normal in [
            unit(0.0, 0.0, 1.0),
            unit(0.0, 0.0, -1.0),
            unit(1.0, 2.0, -3.0),
            unit(1e-9, -1e-9, -1.0),
        ] {
            let f = Frame::new(normal);
            for (a, b) in [
                (f.tangent, f.bitangent),
                (f.tangent, f.normal),
                (f.bitangent, f.normal),
            ] {
                assert!(a.dot(b).abs() < 1e-12);
            }
            for v in [f.tangent, f.bitangent] {
                assert!((v.length() - 1.0).abs() < 1e-12);
            }
        }
    }
}
