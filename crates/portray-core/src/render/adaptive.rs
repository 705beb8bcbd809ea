//! The adaptive sampler's colour rule: a pixel's running mean and
//! covariance of XYZ (Welford's), and the standard error of its mean's
//! CIELAB colour against the scene white, so that a pixel stops once its
//! colour is known to within a perceptual tolerance (`spp_lab_error`).
//!
//! Lab is linearised at the mean: with `f` CIELAB's cube-root function and
//! `t_k = mean_k / white_k`, `L* = 116 f(t_Y) - 16`, `a* = 500 (f(t_X) -
//! f(t_Y))`, `b* = 200 (f(t_Y) - f(t_Z))`, each a gradient `g` over XYZ,
//! and the mean's variance in it `g^T C g / n` (`C` the samples'
//! covariance). The three add to the variance of ΔE*ab. A relative rule
//! (`spp_error`) asks as much of a dark pixel as of a bright one, where the
//! display (and the eye) shows the dark one's error a cube root smaller,
//! and sees no colour noise at all where luminance stays put; this rule
//! asks what the picture shows.

/// CIELAB's threshold between its cube root and its linear toe, `(6/29)^3`.
const TOE: f64 = 216.0 / 24_389.0;

/// A pixel's samples so far: their count, mean and the sums of products of
/// deviations (the covariance times `count - 1`).
#[derive(Clone, Copy, Debug, Default)]
pub struct ColourMoments {
    count: u32,
    mean: [f64; 3],
    products: [[f64; 3]; 3],
}

impl ColourMoments {
    /// Takes one sample's XYZ.
    #[inline]
    pub fn add(&mut self, xyz: [f64; 3]) {
        self.count += 1;
        let before = self.mean;
        for k in 0..3 {
            self.mean[k] += (xyz[k] - before[k]) / f64::from(self.count);
        }
        for i in 0..3 {
            for j in 0..3 {
                self.products[i][j] += (xyz[i] - before[i]) * (xyz[j] - self.mean[j]);
            }
        }
    }

    /// Whether the standard error of the mean's luminance (Y) is within
    /// `relative` of the mean (`spp_error`'s rule, in its form `s² / n <=
    /// (relative Ȳ)²`, so that a pixel black in every sample meets it);
    /// never below two samples.
    pub fn luminance_within(&self, relative: f64) -> bool {
        if self.count < 2 {
            return false;
        }
        let variance = self.products[1][1] / f64::from(self.count - 1);
        variance / f64::from(self.count) <= (relative * self.mean[1]) * (relative * self.mean[1])
    }

    /// The variance of ΔE*ab of the samples' mean against the true colour
    /// (the estimated covariance over `count`), with `white` the XYZ that
    /// the display shows as white; infinite below two samples.
    pub fn lab_error_squared(&self, white: [f64; 3]) -> f64 {
        if self.count < 2 {
            return f64::INFINITY;
        }
        // d f(t_k) / d xyz_k: the cube root's slope, its toe's at the dark
        // end (where CIELAB turns linear), and no steeper than at white
        // above it (the display clips what is brighter).
        let slope = |k: usize| {
            let t = (self.mean[k] / white[k]).clamp(TOE, 1.0);
            t.powf(-2.0 / 3.0) / (3.0 * white[k])
        };
        let [x, y, z] = [slope(0), slope(1), slope(2)];
        let scale = f64::from(self.count) * f64::from(self.count - 1);
        let variance = |gradient: [f64; 3]| {
            let mut sum = 0.0;
            for i in 0..3 {
                for j in 0..3 {
                    sum += gradient[i] * self.products[i][j] * gradient[j];
                }
            }
            sum / scale
        };
        variance([0.0, 116.0 * y, 0.0])
            + variance([500.0 * x, -500.0 * y, 0.0])
            + variance([0.0, 200.0 * y, -200.0 * z])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const WHITE: [f64; 3] = [0.9505, 1.0, 1.089];

    #[test]
    fn black_pixels_meet_both_rules() {
        let mut moments = ColourMoments::default();
        for _ in 0..16 {
            moments.add([0.0; 3]);
        }
        assert!(moments.luminance_within(0.01));
        assert!(moments.lab_error_squared(WHITE) <= 1e-20);
    }

    #[test]
    fn luminance_rule_is_relative() {
        let mut moments = ColourMoments::default();
        for y in [0.9, 1.1, 0.95, 1.05] {
            moments.add([y, y, y]);
        }
        // s = 0.0913, s / sqrt(4) = 0.0456 against a mean of 1.
        assert!(moments.luminance_within(0.05));
        assert!(!moments.luminance_within(0.04));
    }

    #[test]
    fn identical_samples_have_no_error() {
        let mut moments = ColourMoments::default();
        for _ in 0..16 {
            moments.add([0.3, 0.4, 0.5]);
        }
        assert!(moments.lab_error_squared(WHITE).abs() < 1e-20);
    }

    #[test]
    fn one_sample_has_unbounded_error() {
        let mut moments = ColourMoments::default();
        assert!(moments.lab_error_squared(WHITE).is_infinite());
        moments.add([0.3, 0.4, 0.5]);
        assert!(moments.lab_error_squared(WHITE).is_infinite());
    }

    /// Grey samples (a multiple of white) vary in L* alone: the error is
    /// 116 f'(t) sigma / sqrt(n), with sigma the sample standard deviation
    /// of t.
    #[test]
    fn grey_noise_is_lightness_noise() {
        let mut moments = ColourMoments::default();
        let levels = [0.2, 0.3, 0.25, 0.35];
        for level in levels {
            moments.add(WHITE.map(|w| w * level));
        }
        let mean: f64 = levels.iter().sum::<f64>() / 4.0;
        let variance: f64 = levels.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / 3.0;
        let slope = mean.powf(-2.0 / 3.0) / 3.0;
        let expected = (116.0 * slope).powi(2) * variance / 4.0;
        let got = moments.lab_error_squared(WHITE);
        assert!(
            (got - expected).abs() < 1e-9 * expected,
            "{got} against {expected}"
        );
    }

    /// The same relative noise is a cube root smaller in a dark pixel than
    /// in a bright one: a relative rule would ask the dark one for more.
    #[test]
    fn dark_pixels_show_relative_noise_less() {
        let error = |level: f64| {
            let mut moments = ColourMoments::default();
            for factor in [0.9, 1.1, 0.95, 1.05] {
                moments.add(WHITE.map(|w| w * level * factor));
            }
            moments.lab_error_squared(WHITE).sqrt()
        };
        let ratio = error(0.8) / error(0.1);
        assert!((ratio - 8.0f64.powf(1.0 / 3.0)).abs() < 1e-9, "{ratio}");
    }

    /// Noise in chromaticity at steady luminance counts (a relative rule
    /// on luminance sees none).
    #[test]
    fn colour_noise_at_steady_luminance_counts() {
        let mut moments = ColourMoments::default();
        for sign in [1.0, -1.0, 1.0, -1.0] {
            moments.add([0.4 + 0.05 * sign, 0.4, 0.4 - 0.05 * sign]);
        }
        assert!(moments.lab_error_squared(WHITE) > 1.0);
    }
}
