//! Seeded pseudo-random numbers for the sensors' noise and the noisy per-blow wave analysis.
//!
//! SplitMix64 (Steele, Lea and Flood 2014) gives the uniform stream; Box-Muller turns pairs of
//! uniforms into one standard normal value. The generator's whole state is one `u64`, so it is
//! part of a run's serialisable state and the same seed gives the same noise bit for bit.

use serde::{Deserialize, Serialize};

/// SplitMix64: a small, fast, seedable generator; its state is the `u64` it holds.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in (0, 1].
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    }

    /// Standard normal (Box-Muller, one value per pair of uniforms).
    pub fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_values_have_zero_mean_and_unit_variance() {
        // 100 000 samples: the standard error of the mean is 0.003 and of the variance 0.0045,
        // so 0.02 is more than four standard errors for both.
        let mut r = SplitMix64(42);
        let n = 100_000;
        let x: Vec<f64> = (0..n).map(|_| r.normal()).collect();
        let mean = x.iter().sum::<f64>() / n as f64;
        let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.02, "mean {mean}, expected 0 +- 0.02");
        assert!(
            (var - 1.0).abs() < 0.02,
            "variance {var}, expected 1 +- 0.02"
        );
    }
}
