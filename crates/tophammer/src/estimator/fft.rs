//! A radix-2 complex FFT of a fixed power-of-two length, for the tabulated model fit's
//! convolutions (`X[k] = sum_n x[n] e^(-2 pi i k n / N)`; the inverse carries the `1/N`).
//!
//! Iterative Cooley-Tukey with a bit-reversal table and twiddles computed once; split real and
//! imaginary arrays. Allocation-free after construction, and deterministic (the same
//! operations in the same order on every call).

use std::f64::consts::PI;

/// The transform of one length.
#[derive(Debug, Clone)]
pub struct Fft {
    n: usize,
    rev: Vec<u32>,
    /// The twiddles of each stage, contiguous: for the stage of half-length `h`,
    /// `e^(-pi i j / h)`, `j < h`, at `h - 1 + j` (real and imaginary parts apart).
    tw_re: Vec<f64>,
    tw_im: Vec<f64>,
}

impl Fft {
    /// A transform of length `n`, a power of two of at least 2.
    ///
    /// # Panics
    /// If `n` is not such a power of two (a programmer error: the callers round up).
    pub fn new(n: usize) -> Self {
        assert!(n >= 2 && n.is_power_of_two(), "fft length {n}");
        let bits = n.trailing_zeros();
        let rev = (0..n as u32)
            .map(|i| i.reverse_bits() >> (32 - bits))
            .collect();
        let (mut tw_re, mut tw_im) = (Vec::with_capacity(n), Vec::with_capacity(n));
        let mut half = 1;
        while half < n {
            for j in 0..half {
                // the same angle as the table of the full length: j (n / 2h) steps of 2 pi / n
                let phi = -2.0 * PI * (j * (n / (2 * half))) as f64 / n as f64;
                tw_re.push(phi.cos());
                tw_im.push(phi.sin());
            }
            half *= 2;
        }
        Self {
            n,
            rev,
            tw_re,
            tw_im,
        }
    }

    /// The length.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether the length is zero (never: kept for the `len` convention).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The forward transform in place.
    pub fn forward(&self, re: &mut [f64], im: &mut [f64]) {
        self.run(re, im, false);
    }

    /// The inverse transform in place, scaled by `1/N`.
    pub fn inverse(&self, re: &mut [f64], im: &mut [f64]) {
        self.run(re, im, true);
        let s = 1.0 / self.n as f64;
        re.iter_mut().for_each(|v| *v *= s);
        im.iter_mut().for_each(|v| *v *= s);
    }

    fn run(&self, re: &mut [f64], im: &mut [f64], inverse: bool) {
        let n = self.n;
        assert!(re.len() == n && im.len() == n, "fft buffers of length {n}");
        for i in 0..n {
            let j = self.rev[i] as usize;
            if j > i {
                re.swap(i, j);
                im.swap(i, j);
            }
        }
        let sign = if inverse { -1.0 } else { 1.0 };
        let mut half = 1;
        while half < n {
            let (wr, wi) = (
                &self.tw_re[half - 1..2 * half - 1],
                &self.tw_im[half - 1..2 * half - 1],
            );
            for start in (0..n).step_by(2 * half) {
                let (ra, rb) = re[start..start + 2 * half].split_at_mut(half);
                let (ia, ib) = im[start..start + 2 * half].split_at_mut(half);
                for j in 0..half {
                    let (c, d) = (wr[j], sign * wi[j]);
                    let tr = rb[j] * c - ib[j] * d;
                    let ti = rb[j] * d + ib[j] * c;
                    rb[j] = ra[j] - tr;
                    ib[j] = ia[j] - ti;
                    ra[j] += tr;
                    ia[j] += ti;
                }
            }
            half *= 2;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fft_equals_the_direct_dft_and_inverts() {
        // Against the O(N^2) sum on a length-64 signal: agreement to 1e-12 of the signal's
        // sum of magnitudes (rounding of 6 butterfly levels and of the direct sum).
        let n = 64;
        let x: Vec<f64> = (0..n).map(|i| ((i * 7 % 11) as f64 - 5.0) * 0.3).collect();
        let y: Vec<f64> = (0..n).map(|i| ((i * 3 % 5) as f64 - 2.0) * 0.7).collect();
        let f = Fft::new(n);
        let (mut re, mut im) = (x.clone(), y.clone());
        f.forward(&mut re, &mut im);
        let scale: f64 = x.iter().chain(&y).map(|v| v.abs()).sum();
        for k in 0..n {
            let (mut sr, mut si) = (0.0, 0.0);
            for t in 0..n {
                let phi = -2.0 * PI * (k * t) as f64 / n as f64;
                sr += x[t] * phi.cos() - y[t] * phi.sin();
                si += x[t] * phi.sin() + y[t] * phi.cos();
            }
            assert!(
                (re[k] - sr).abs() < 1e-12 * scale && (im[k] - si).abs() < 1e-12 * scale,
                "bin {k}: fft ({}, {}), direct ({sr}, {si}), tolerance 1e-12 x {scale}",
                re[k],
                im[k]
            );
        }
        f.inverse(&mut re, &mut im);
        for t in 0..n {
            assert!(
                (re[t] - x[t]).abs() < 1e-13 * scale && (im[t] - y[t]).abs() < 1e-13 * scale,
                "inverse at {t}: ({}, {}) against ({}, {})",
                re[t],
                im[t],
                x[t],
                y[t]
            );
        }
    }
}
