//! Test support shared by the integration tests of this crate.

// each test binary uses only some of these
#![allow(dead_code)]

use nalgebra::{SVector, Vector3, Vector6};

/// Deterministic pseudo-random numbers in [-1, 1] (SplitMix64), so every run tests the same
/// points.
pub struct Rng(pub u64);

impl Rng {
    /// The next number, uniform in [-1, 1).
    pub fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        0.5 * (self.next() + 1.0)
    }

    /// A vector with entries in [-1, 1).
    pub fn vec<const N: usize>(&mut self) -> SVector<f64, N> {
        SVector::from_fn(|_, _| self.next())
    }

    /// `vec::<3>()`.
    pub fn vec3(&mut self) -> Vector3<f64> {
        self.vec::<3>()
    }

    /// `vec::<6>()`.
    pub fn vec6(&mut self) -> Vector6<f64> {
        self.vec::<6>()
    }
}
