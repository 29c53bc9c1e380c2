//! The wave string's loss filter: Rayleigh damping of the continuous rod over a length, as a
//! short FIR filter on the stored waves (docs/model/wave.md, "Damping").
//!
//! # Theory
//!
//! The paper's damping `D = alpha M + beta K` (eq. 21) is, in the continuous rod, a drag and a
//! Kelvin-Voigt term: `rho A (u_tt + alpha u_t) = E A (u_xx + beta u_xxt)`. A wave
//! `e^(i (w t - kappa x))` has
//!
//! ```text
//! kappa(w) = (1/c) sqrt((w^2 - i alpha w)/(1 + i beta w))       (Im kappa < 0: it decays)
//! H_l(w) = exp(-i (kappa(w) - w/c) l)                            (over l, less the delay l/c)
//! |H_l| ~ exp(-(alpha + beta w^2) l / (2c))                       (beta w << 1)
//! ```
//!
//! so a pulse spreads and decays as it travels; its high frequencies also travel faster
//! (the phase of `H_l`).
//!
//! # Numerical form
//!
//! `H_l` is sampled at `N = 4096` frequencies of the step's grid and transformed back:
//! `h_j = (1/N) sum_m H_l(w_m) e^(i w_m j dt)`, `j` the delay in steps beyond `l/c` (negative:
//! ahead of it, the Kelvin-Voigt precursor). The taps within ten spreads `sqrt(beta l / c)` of the delay are computed, and those
//! beyond `1e-9` of the sum of their magnitudes at either end dropped. The filtered wave at distance `l` is
//! `sum_j h_j x[age + j]`, `x` the wave as it entered. Its response
//! `sum_j h_j e^(-i w j dt)` equals `H_l` at the sampled frequencies up to the dropped taps and
//! the aliasing of `H_l` beyond the Nyquist frequency (500 kHz at 1 us, where
//! `|H_l|` is below 1e-30 over a metre of the paper's rod).

use faer::c64;

/// Frequencies sampled for the inverse transform.
const N_FREQ: usize = 4096;
/// Taps at either end below this fraction of the sum of magnitudes are dropped.
const TAP_CUT: f64 = 1e-9;

/// An FIR filter on a wave's history: `sum_j taps[j - first] x[age + j]`.
#[derive(Debug, Clone, PartialEq)]
pub struct LossKernel {
    /// Delay of the first tap in steps (negative: ahead of the pure delay).
    pub first: isize,
    /// The taps.
    pub taps: Vec<f64>,
}

/// `kappa(w) - w/c` times `c` for the Rayleigh coefficients (`w >= 0`).
fn excess_wavenumber_c(w: f64, alpha: f64, beta: f64) -> c64 {
    if w == 0.0 {
        return c64::new(0.0, 0.0);
    }
    let num = c64::new(w * w, -alpha * w);
    let den = c64::new(1.0, beta * w);
    (num / den).sqrt() - c64::new(w, 0.0)
}

impl LossKernel {
    /// The identity (no damping).
    pub fn identity() -> Self {
        Self {
            first: 0,
            taps: vec![1.0],
        }
    }

    /// The continuous rod's `H_l(w)` over `length` \[m\] at wave speed `c` \[m/s\]; for a
    /// strain gauge (`strain`) times `1/(1 + i beta w)`, the elastic part of the force.
    pub fn continuous(alpha: f64, beta: f64, c: f64, length: f64, w: f64, strain: bool) -> c64 {
        let e = excess_wavenumber_c(w.abs(), alpha, beta) * (length / c);
        let mut h = (c64::new(0.0, -1.0) * e).exp();
        if strain {
            h /= c64::new(1.0, beta * w.abs());
        }
        if w < 0.0 {
            h.conj()
        } else {
            h
        }
    }

    /// The filter for `length` \[m\] of a rod of wave speed `c` with Rayleigh `(alpha, beta)`,
    /// on steps of `dt` \[s\]; at most `max_ahead` taps ahead of the pure delay (the ages
    /// available); `strain`: as [`LossKernel::continuous`]. The identity when undamped.
    pub fn fit(
        alpha: f64,
        beta: f64,
        c: f64,
        (length, strain): (f64, bool),
        dt: f64,
        max_ahead: usize,
    ) -> Self {
        if alpha == 0.0 && beta == 0.0 || length == 0.0 && !strain {
            return Self::identity();
        }
        let n = N_FREQ;
        let dw = 2.0 * std::f64::consts::PI / (n as f64 * dt);
        let spectrum: Vec<c64> = (0..=n / 2)
            .map(|m| Self::continuous(alpha, beta, c, length, m as f64 * dw, strain))
            .collect();
        // h_j for j in -n/2..n/2 (real: the spectrum is Hermitian)
        let tap = |j: isize| {
            let mut s = spectrum[0].re + spectrum[n / 2].re * if j % 2 == 0 { 1.0 } else { -1.0 };
            for (m, h) in spectrum.iter().enumerate().take(n / 2).skip(1) {
                let phase = dw * m as f64 * j as f64 * dt;
                s += 2.0 * (h.re * phase.cos() - h.im * phase.sin());
            }
            s / n as f64
        };
        // the kernel's spread: sigma^2 = (alpha/w^2 + beta) l / c at leading order; ten of
        // them either side (and 20 steps) hold every tap above the cut
        let sigma = (beta * length / c).sqrt() / dt;
        let half = ((10.0 * sigma).ceil() as isize + 20).min((n / 4) as isize);
        let all: Vec<f64> = (-half..=half).map(tap).collect();
        let total: f64 = all.iter().map(|x| x.abs()).sum();
        let keep = |x: &f64| x.abs() > TAP_CUT * total;
        let lo = all.iter().position(keep).unwrap_or(half as usize);
        let hi = all.iter().rposition(keep).unwrap_or(half as usize);
        let lo = lo.max(half as usize - max_ahead.min(half as usize));
        Self {
            first: lo as isize - half,
            taps: all[lo..=hi].to_vec(),
        }
    }

    /// The filter's response at `w` \[rad/s\], less the pure delay.
    pub fn response(&self, w: f64, dt: f64) -> c64 {
        self.taps
            .iter()
            .enumerate()
            .fold(c64::new(0.0, 0.0), |s, (i, h)| {
                let j = (self.first + i as isize) as f64;
                s + c64::new(0.0, -w * j * dt).exp() * *h
            })
    }

    /// Taps behind the pure delay (the history the ring must keep beyond it).
    pub fn behind(&self) -> usize {
        (self.first + self.taps.len() as isize - 1).max(0) as usize
    }

    /// `sum_j h_j x(age + j)` on a ring whose value of age `age + first` is at `s0` and whose
    /// older values precede it (wrapping at the start): two contiguous runs, no index
    /// arithmetic per tap.
    #[inline]
    pub fn apply_ring(&self, ring: &[f64], s0: usize) -> f64 {
        let n1 = (s0 + 1).min(self.taps.len());
        let (a, b) = self.taps.split_at(n1);
        let mut s = 0.0;
        for (h, x) in a.iter().zip(ring[..=s0].iter().rev()) {
            s += h * x;
        }
        for (h, x) in b.iter().zip(ring.iter().rev()) {
            s += h * x;
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_filter_matches_the_continuous_rod_to_50_khz() {
        // Table I's Rayleigh damping over the paper's rod (3.1 m), the bit (0.15 m) and 5 cm,
        // as a wave and as a gauge's strain: the filter's response within 1e-6 of H_l up to
        // 50 kHz (dropped taps of 1e-9 of the sum; aliasing: |H_l| at 500 kHz is below 1e-30
        // over 5 cm, but 0.2 over 1 mm: a gauge within 1 cm of a segment end reads a filter
        // of larger error)
        let (alpha, beta, c, dt) = (76.28e-8, 156.06e-8, 5172.19, 1e-6);
        for (l, strain) in [(3.1, false), (0.15, false), (0.05, false), (1.55, true)] {
            let k = LossKernel::fit(alpha, beta, c, (l, strain), dt, 10_000);
            let mut worst: f64 = 0.0;
            for i in 0..=100 {
                let w = 2.0 * std::f64::consts::PI * 500.0 * i as f64;
                let exact = LossKernel::continuous(alpha, beta, c, l, w, strain);
                let e = (k.response(w, dt) - exact).norm();
                worst = worst.max(e);
            }
            assert!(
                worst < 1e-6,
                "loss filter over {l} m: worst |H_fir - H| to 50 kHz {worst:e}, tolerance 1e-6 ({} taps)",
                k.taps.len()
            );
        }
    }
}
