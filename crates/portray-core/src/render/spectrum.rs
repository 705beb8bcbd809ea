//! Spectra as fixed-size arrays of band values. The renderer is generic
//! over the array size `N`; a scene with fewer bands pads with zeros.

use std::ops::{Add, AddAssign, Mul, MulAssign};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spectrum<const N: usize>(pub [f64; N]);

impl<const N: usize> Spectrum<N> {
    pub const ZERO: Self = Spectrum([0.0; N]);

    pub fn splat(value: f64) -> Self {
        Spectrum([value; N])
    }

    /// Copies `values` into the first bands; the rest stay zero.
    pub fn from_slice(values: &[f64]) -> Self {
        let mut result = [0.0; N];
        for (slot, value) in result.iter_mut().zip(values) {
            *slot = *value;
        }
        Spectrum(result)
    }

    pub fn map(self, function: impl Fn(f64) -> f64) -> Self {
        Spectrum(self.0.map(function))
    }

    pub fn zip(self, other: Self, function: impl Fn(f64, f64) -> f64) -> Self {
        let mut result = self.0;
        for (slot, value) in result.iter_mut().zip(other.0) {
            *slot = function(*slot, value);
        }
        Spectrum(result)
    }

    pub fn max_value(&self) -> f64 {
        self.0.iter().copied().fold(0.0, f64::max)
    }
}

impl<const N: usize> Add for Spectrum<N> {
    type Output = Self;
    fn add(self, other: Self) -> Self {
        self.zip(other, |a, b| a + b)
    }
}

impl<const N: usize> AddAssign for Spectrum<N> {
    fn add_assign(&mut self, other: Self) {
        for (slot, value) in self.0.iter_mut().zip(other.0) {
            *slot += value;
        }
    }
}

impl<const N: usize> Mul for Spectrum<N> {
    type Output = Self;
    fn mul(self, other: Self) -> Self {
        self.zip(other, |a, b| a * b)
    }
}

impl<const N: usize> Mul<f64> for Spectrum<N> {
    type Output = Self;
    fn mul(self, factor: f64) -> Self {
        self.map(|value| value * factor)
    }
}

impl<const N: usize> MulAssign<f64> for Spectrum<N> {
    fn mul_assign(&mut self, factor: f64) {
        for slot in self.0.iter_mut() {
            *slot *= factor;
        }
    }
}
