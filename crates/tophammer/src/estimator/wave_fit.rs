//! The wave-based fit: the reflection coefficient of the rod end in the frequency domain, from
//! the incident and reflected windows of one gauge, fitted to a spring and damper seen through
//! the bit.
//!
//! ```text
//! E_i(w_j) = sum_n eps[n_d + n] e^(-i w_j n dt),  E_r(w_j) = sum_n eps[n_d + n_W + n] e^(-i w_j n dt)
//! w_j = 2 pi j / (n_W dt),  j = 1 .. J,  w_J <= 2 pi band_hz   (orthogonal bins of the window)
//! kappa = (w/c) sqrt((1 - i alpha/w) / (1 + i w beta))   wave number of the Rayleigh-damped rod
//! Z(w)  = (EA/c) sqrt((1 - i alpha/w)(1 + i w beta))     its impedance (rod Z, bit Z_b alike)
//! Z_L  = d + k / (i w)                                   the boundary's impedance
//! Z_in = Z_b (Z_L + i Z_b tan(kappa_b L_b)) / (Z_b + i Z_L tan(kappa_b L_b))   seen through the bit
//! R    = (Z_in - Z) / (Z_in + Z)                         force (and strain) reflection at the rod end
//! model E_r = R e^(-i kappa 2 (L_rod - x_g)) e^(i w n_W dt) E_i
//! fit  min sum_j |E_r - R~ E_i|^2 / (1 + |R|^2)         (noise in both windows: n_W sigma^2 (1 + |R|^2))
//! ```
//!
//! The damping matters: Table I's `beta` takes a third of the amplitude of a 5 kHz wave over
//! the 3.1 m round trip. The fit needs no string model and only a few thousand complex operations, but it
//! assumes a continuous rod (no mesh dispersion) and that each window holds the whole wave: it fails when the bit rings
//! longer than the window (soft boundaries, `d` near the bit's impedance), at high frequencies
//! on a mesh that disperses, and for `k`, which acts only at the lowest bins.

use std::f64::consts::PI;

use super::lm::{inverse2, levenberg_marquardt, LeastSquares};
use super::{BlowGeometry, FitOutcome};
use crate::error::ModelError;

/// A complex number as (re, im) for the few operations the fit needs.
#[derive(Debug, Clone, Copy, PartialEq)]
struct C(f64, f64);

impl C {
    fn add(self, o: C) -> C {
        C(self.0 + o.0, self.1 + o.1)
    }
    fn sub(self, o: C) -> C {
        C(self.0 - o.0, self.1 - o.1)
    }
    fn mul(self, o: C) -> C {
        C(self.0 * o.0 - self.1 * o.1, self.0 * o.1 + self.1 * o.0)
    }
    fn div(self, o: C) -> C {
        let n = o.0 * o.0 + o.1 * o.1;
        C(
            (self.0 * o.0 + self.1 * o.1) / n,
            (self.1 * o.0 - self.0 * o.1) / n,
        )
    }
    fn norm2(self) -> f64 {
        self.0 * self.0 + self.1 * self.1
    }
    fn cis(phi: f64) -> C {
        C(phi.cos(), phi.sin())
    }
    fn exp(self) -> C {
        C::cis(self.1).scale(self.0.exp())
    }
    fn scale(self, a: f64) -> C {
        C(self.0 * a, self.1 * a)
    }
    fn sqrt(self) -> C {
        let r = self.norm2().sqrt();
        let re = ((r + self.0) / 2.0).max(0.0).sqrt();
        let im = ((r - self.0) / 2.0).max(0.0).sqrt();
        C(re, if self.1 < 0.0 { -im } else { im })
    }
    fn tan(self) -> C {
        let (x, y) = (2.0 * self.0, 2.0 * self.1);
        let den = x.cos() + y.cosh();
        C(x.sin() / den, y.sinh() / den)
    }
}

/// Most frequency bins the fit uses.
pub const MAX_BINS: usize = 64;

/// The wave-based fit of one gauge.
#[derive(Debug, Clone)]
pub struct WaveFit {
    geo: BlowGeometry,
    bins: usize,
    omega: [f64; MAX_BINS],
    inc: [C; MAX_BINS],
    refl: [C; MAX_BINS],
}

impl WaveFit {
    /// The fit over the window's bins up to `band_hz`.
    pub fn new(geo: BlowGeometry, band_hz: f64) -> Result<Self, ModelError> {
        let df = 1.0 / (geo.window_steps as f64 * geo.dt_s);
        let bins = ((band_hz / df).floor() as usize).min(MAX_BINS);
        crate::error::check_param(
            "estimator.band_hz",
            band_hz,
            bins >= 2,
            &format!("must hold at least two bins of {df:.0} Hz (the window's resolution)"),
        )?;
        let mut omega = [0.0; MAX_BINS];
        for (j, w) in omega.iter_mut().enumerate().take(bins) {
            *w = 2.0 * PI * df * (j + 1) as f64;
        }
        Ok(Self {
            geo,
            bins,
            omega,
            inc: [C(0.0, 0.0); MAX_BINS],
            refl: [C(0.0, 0.0); MAX_BINS],
        })
    }

    fn dft(x: &[f64], w: f64, dt: f64) -> C {
        let (mut re, mut im) = (0.0, 0.0);
        for (n, v) in x.iter().enumerate() {
            let phi = w * n as f64 * dt;
            re += v * phi.cos();
            im -= v * phi.sin();
        }
        C(re, im)
    }

    /// `R e^(-i kappa 2 (L - x_g)) e^(i w n_W dt)` at bin `j`.
    fn model(&self, j: usize, k: f64, d: f64) -> C {
        let g = &self.geo;
        let w = self.omega[j];
        let [a, b] = g.rayleigh;
        // the damped rod: kappa = (w/c) sqrt((1 - i a/w) / (1 + i w b)),
        // Z = (EA/c) sqrt((1 - i a/w)(1 + i w b))
        let (loss, stiff) = (C(1.0, -a / w), C(1.0, w * b));
        let kc = loss.div(stiff).sqrt();
        let zc = loss.mul(stiff).sqrt();
        let zl = C(d, -k / w);
        let zb = zc.scale(g.bit_impedance);
        let it = C(0.0, 1.0).mul(kc.scale(w * g.bit_length_m / g.bit_wave_speed).tan());
        let zin = zb.mul(zl.add(zb.mul(it))).div(zb.add(zl.mul(it)));
        let z = zc.scale(g.rod_impedance);
        let r = zin.sub(z).div(zin.add(z));
        let path = g.round_trip_s * g.rod_wave_speed;
        let prop = C(0.0, -1.0)
            .mul(kc.scale(w * path / g.rod_wave_speed))
            .exp();
        r.mul(prop).mul(C::cis(w * g.window_steps as f64 * g.dt_s))
    }

    /// Weighted residuals' sum of squares at `(ln k, ln d)`.
    fn cost(&self, theta: [f64; 2]) -> f64 {
        let (k, d) = (theta[0].exp(), theta[1].exp());
        (0..self.bins)
            .map(|j| {
                let m = self.model(j, k, d);
                self.refl[j].sub(m.mul(self.inc[j])).norm2() / (1.0 + m.norm2())
            })
            .sum()
    }

    /// The weighted residual of bin `j` as two reals.
    fn residual(&self, j: usize, theta: [f64; 2]) -> [f64; 2] {
        let (k, d) = (theta[0].exp(), theta[1].exp());
        let m = self.model(j, k, d);
        let e = self.refl[j].sub(m.mul(self.inc[j]));
        let s = (1.0 + m.norm2()).sqrt();
        [e.0 / s, e.1 / s]
    }

    /// Fits `(k, d)` from `start` to the record (strain minus baseline).
    pub fn fit(
        &mut self,
        record: &[f64],
        start: [f64; 2],
        bounds: [[f64; 2]; 2],
        noise_std: f64,
        max_iterations: usize,
    ) -> Result<FitOutcome, ModelError> {
        let g = self.geo;
        let inc = &record[g.incident_range()];
        let refl = &record[g.reflected_range()];
        for j in 0..self.bins {
            self.inc[j] = Self::dft(inc, self.omega[j], g.dt_s);
            self.refl[j] = Self::dft(refl, self.omega[j], g.dt_s);
        }
        let lo = [bounds[0][0].ln(), bounds[1][0].ln()];
        let hi = [bounds[0][1].ln(), bounds[1][1].ln()];
        let r = levenberg_marquardt(self, start.map(f64::ln), lo, hi, max_iterations)?;
        let (jtj, _) = self.normal(r.theta)?;
        // each real component of a bin carries noise n_W sigma^2 / 2 (after the weighting)
        let var = g.window_steps as f64 * noise_std * noise_std / 2.0;
        let inv = inverse2(jtj);
        let cov = inv.map(|row| row.map(|v| v * var));
        Ok(FitOutcome::new(&r, cov, 2 * self.bins))
    }
}

impl LeastSquares for WaveFit {
    fn rss(&mut self, theta: [f64; 2]) -> Result<f64, ModelError> {
        Ok(self.cost(theta))
    }

    fn normal(&mut self, theta: [f64; 2]) -> Result<([[f64; 2]; 2], [f64; 2]), ModelError> {
        let h = 1e-6;
        let mut jtj = [[0.0; 2]; 2];
        let mut g = [0.0; 2];
        for j in 0..self.bins {
            let r0 = self.residual(j, theta);
            let mut jac = [[0.0; 2]; 2]; // [component][parameter]
            for p in 0..2 {
                let mut tp = theta;
                let mut tm = theta;
                tp[p] += h;
                tm[p] -= h;
                let (rp, rm) = (self.residual(j, tp), self.residual(j, tm));
                for c in 0..2 {
                    // d(model)/d(theta) = -d(residual)/d(theta)
                    jac[c][p] = -(rp[c] - rm[c]) / (2.0 * h);
                }
            }
            for c in 0..2 {
                for a in 0..2 {
                    g[a] += jac[c][a] * r0[c];
                    for b in 0..2 {
                        jtj[a][b] += jac[c][a] * jac[c][b];
                    }
                }
            }
        }
        Ok((jtj, g))
    }
}
