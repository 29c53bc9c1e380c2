//! Seeded Gaussian gauge noise for tests, benches and the CLI: the same generator as the
//! controller's sensors (SplitMix64 and Box-Muller), so a seed gives the same noise bit for bit.

use crate::noise::SplitMix64;

/// A seeded stream of standard normal numbers.
#[derive(Debug, Clone)]
pub struct GaussianNoise(SplitMix64);

impl GaussianNoise {
    /// The stream of `seed`.
    pub fn new(seed: u64) -> Self {
        Self(SplitMix64(seed))
    }

    /// The next standard normal value.
    pub fn sample(&mut self) -> f64 {
        self.0.normal()
    }
}
