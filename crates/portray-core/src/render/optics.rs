//! The optical formulas of report section 4 with the standard published
//! forms that the conventions file names.

use std::f64::consts::PI;

/// Unpolarised Fresnel reflectance of a dielectric interface, with
/// `cos_incident` > 0 on the incident side and `eta = n_transmitted /
/// n_incident`. Returns the reflectance and the cosine of the refracted
/// ray, or `None` for it under total internal reflection.
pub fn fresnel_dielectric(cos_incident: f64, eta: f64) -> (f64, Option<f64>) {
    let cos_i = cos_incident.clamp(0.0, 1.0);
    let sin_t_squared = (1.0 - cos_i * cos_i) / (eta * eta);
    if sin_t_squared >= 1.0 {
        return (1.0, None);
    }
    let cos_t = (1.0 - sin_t_squared).sqrt();
    let parallel = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let perpendicular = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    (
        0.5 * (parallel * parallel + perpendicular * perpendicular),
        Some(cos_t),
    )
}

/// Cook and Torrance's effective refractive index of a surface whose
/// reflectance at normal incidence is `normal_reflectance`.
pub fn effective_index(normal_reflectance: f64) -> f64 {
    let root = normal_reflectance.clamp(0.0, 1.0).sqrt();
    (1.0 + root) / (1.0 - root)
}

/// Fresnel reflectance at incidence cosine `cos_incident` of a surface with
/// the given reflectance at normal incidence (the effective-index method).
pub fn fresnel_from_normal_reflectance(cos_incident: f64, normal_reflectance: f64) -> f64 {
    if normal_reflectance >= 1.0 - 1e-12 {
        return 1.0;
    }
    if normal_reflectance <= 0.0 {
        return 0.0;
    }
    fresnel_dielectric(cos_incident, effective_index(normal_reflectance)).0
}

/// Fresnel reflectance at incidence cosine `cos_incident` of a surface of
/// effective index `index` (from [`index_of_normal_reflectance`]): the
/// effective-index method with the index worked out once per material.
#[inline]
pub fn fresnel_of_index(cos_incident: f64, index: f64) -> f64 {
    if index == f64::INFINITY {
        return 1.0;
    }
    if index == 1.0 {
        return 0.0;
    }
    fresnel_dielectric(cos_incident, index).0
}

/// The effective index [`fresnel_of_index`] takes for a surface whose
/// reflectance at normal incidence is `normal_reflectance`: infinite for a
/// perfect mirror, 1 for none (as [`fresnel_from_normal_reflectance`]).
pub fn index_of_normal_reflectance(normal_reflectance: f64) -> f64 {
    if normal_reflectance >= 1.0 - 1e-12 {
        f64::INFINITY
    } else if normal_reflectance <= 0.0 {
        1.0
    } else {
        effective_index(normal_reflectance)
    }
}

/// Beckmann's distribution of microfacet slopes with slope parameter `m`:
/// `exp(-(tan a / m)^2) / (m^2 cos^4 a)`, `a` the angle between N and H.
pub fn beckmann(cos_alpha: f64, m: f64) -> f64 {
    if cos_alpha <= 0.0 {
        return 0.0;
    }
    let cos_squared = cos_alpha * cos_alpha;
    let tan_squared = (1.0 - cos_squared) / cos_squared;
    (-tan_squared / (m * m)).exp() / (m * m * cos_squared * cos_squared)
}

/// Blinn's geometric attenuation `min(1, 2 (N.H)(N.E)/(E.H), 2 (N.H)(N.L)/(E.H))`.
pub fn geometric_attenuation(n_dot_h: f64, n_dot_e: f64, n_dot_l: f64, e_dot_h: f64) -> f64 {
    if e_dot_h <= 0.0 {
        return 0.0;
    }
    let masking = 2.0 * n_dot_h * n_dot_e / e_dot_h;
    let shadowing = 2.0 * n_dot_h * n_dot_l / e_dot_h;
    masking.min(shadowing).clamp(0.0, 1.0)
}

/// The Cook-Torrance specular term without Fresnel: `D G / (pi (N.E))`, the
/// factor that multiplies `F` and the light's irradiance-free intensity.
/// (The `N.L` of the irradiance cancels the one in the denominator.)
pub fn cook_torrance_geometry(
    n_dot_h: f64,
    n_dot_e: f64,
    n_dot_l: f64,
    e_dot_h: f64,
    m: f64,
) -> f64 {
    if n_dot_e <= 0.0 || n_dot_l <= 0.0 {
        return 0.0;
    }
    beckmann(n_dot_h, m) * geometric_attenuation(n_dot_h, n_dot_e, n_dot_l, e_dot_h)
        / (PI * n_dot_e)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::test_random::Random;

    #[test]
    fn normal_incidence_reflectance() {
        for n in [1.33f64, 1.5, 1.65, 2.42] {
            let expected = ((n - 1.0) / (n + 1.0)).powi(2);
            assert!((fresnel_dielectric(1.0, n).0 - expected).abs() < 1e-15);
            assert!((fresnel_dielectric(1.0, 1.0 / n).0 - expected).abs() < 1e-15);
            assert!((effective_index(expected) - n).abs() < 1e-12);
            assert!(
                (fresnel_from_normal_reflectance(0.3, expected) - fresnel_dielectric(0.3, n).0)
                    .abs()
                    < 1e-12
            );
        }
    }

    #[test]
    fn total_internal_reflection_beyond_the_critical_angle() {
        let eta = 1.0 / 1.5;
        let critical = (1.0f64 / 1.5).asin();
        let just_inside = (critical - 1e-6).cos();
        let just_beyond = (critical + 1e-6).cos();
        assert!(fresnel_dielectric(just_inside, eta).1.is_some());
        assert_eq!(fresnel_dielectric(just_beyond, eta), (1.0, None));
    }

    #[test]
    fn grazing_incidence_reflects_everything() {
        assert!((fresnel_dielectric(1e-9, 1.5).0 - 1.0).abs() < 1e-6);
        assert_eq!(fresnel_from_normal_reflectance(0.5, 1.0), 1.0);
    }

    #[test]
    fn the_precomputed_forms_agree_with_the_formulas() {
        let mut random = Random(0x9e37_79b9_7f4a_7c15);
        let mut uniform = || random.uniform();
        for _ in 0..100_000 {
            let reflectance = uniform();
            let cos = uniform();
            assert_eq!(
                fresnel_of_index(cos, index_of_normal_reflectance(reflectance)),
                fresnel_from_normal_reflectance(cos, reflectance)
            );
        }
        for reflectance in [0.0, -1.0, 1.0, 1.0 - 1e-13] {
            assert_eq!(
                fresnel_of_index(0.3, index_of_normal_reflectance(reflectance)),
                fresnel_from_normal_reflectance(0.3, reflectance)
            );
        }
    }

    #[test]
    fn beckmann_peak_and_blinn_limits() {
        assert!((beckmann(1.0, 0.2) - 25.0).abs() < 1e-12);
        assert_eq!(geometric_attenuation(1.0, 1.0, 1.0, 1.0), 1.0);
        assert!(geometric_attenuation(0.5, 0.1, 1.0, 0.9) < 1.0);
    }
}
