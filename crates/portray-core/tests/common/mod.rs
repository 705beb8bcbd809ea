//! What the integration tests share: a small deterministic generator
//! (SplitMix64), so that a failure reproduces from its seed, and the flat
//! spectral input of a render without colours.
// Each test file compiles this module on its own and uses part of it.
#![allow(dead_code)]

use portray_core::geometry::Vector3;
use portray_core::render::SpectralInput;
use portray_core::scene::Scene;

/// One band: a grey world, the same for every material and light.
pub fn flat_input(scene: &Scene) -> SpectralInput {
    SpectralInput {
        xyz_weights: [vec![0.9], vec![1.0], vec![1.1]],
        materials: vec![vec![0.7]; scene.materials.len()],
        lights: vec![vec![1.0]; scene.lights.len()],
        ambient: vec![1.0],
        background: vec![0.1],
    }
}

pub struct Random(pub u64);

impl Random {
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    pub fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    pub fn range(&mut self, low: f64, high: f64) -> f64 {
        low + (high - low) * self.uniform()
    }

    pub fn log_range(&mut self, low: f64, high: f64) -> f64 {
        self.range(low.ln(), high.ln()).exp()
    }

    pub fn pick<'a>(&mut self, choices: &[&'a str]) -> &'a str {
        choices[(self.next() % choices.len() as u64) as usize]
    }

    /// A uniformly random unit vector.
    pub fn direction(&mut self) -> Vector3 {
        loop {
            let v = Vector3::new(
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
            );
            let length = v.length();
            if length > 1e-3 && length <= 1.0 {
                return v * (1.0 / length);
            }
        }
    }
}
