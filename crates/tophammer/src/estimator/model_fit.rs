//! The re-projecting model-based fit, the reference of [`super::tabulated`]: the string
//! model's response to the reconstructed incident force, fitted to the measured strain over
//! the reflected window by Levenberg-Marquardt on `theta = (ln k, ln d)`, the model
//! re-projected for each trial boundary (exact, and about a thousand times slower than the
//! tabulated fit).
//!
//! ```text
//! incident force   F^ = argmin |T F - eps_inc|^2 + lambda |F|^2 = P eps_inc,
//!                  T[i][j] = h[n_d + i - j]  (h: the gauge's response to a one-step unit force,
//!                  boundary-independent over the incident window), P precomputed
//! prediction       y(theta)[n] = gauge strain of the model at (k, d) driven by F^, n in the
//!                  reflected window
//! sensitivities    dy/dk: response of the same model to a bit-end force -u_b(t),
//!                  dy/dd: to -v_b(t)   (differentiate M u'' + D u' + K u = f in k and d)
//! step             (J^T J + mu diag(J^T J)) delta = J^T r,  J = [k dy/dk, d dy/dd], r = eps - y
//! covariance       C = s^2 (J^T J)^-1 (J^T J + B^T B) (J^T J)^-1,  B = A^T J,  A = H_theta P
//!                  (the noise of the incident window reaches the prediction through F^)
//! ```
//!
//! The bit-end force of the sensitivity runs is held over each step at the mean of the bit
//! motion at the step's two ends; the Jacobian is then approximate to O(dt^2), which changes
//! the iteration's path but not its fixed point (`J^T r = 0` with `r = 0` on noise-free data).

use super::deconvolution::Deconvolution;
use super::lm::{levenberg_marquardt, LeastSquares};
use super::{BlowGeometry, FitOutcome};
use crate::drill_string::{BoundaryParams, ReducedString, StringInputs};
use crate::error::ModelError;

/// Output rows read by the fit: gauge strain, bit displacement, bit velocity.
#[derive(Debug, Clone, Copy)]
struct Rows {
    gauge: usize,
    bit_u: usize,
    bit_v: usize,
}

/// Precomputed incident reconstruction and the scratch of the fit.
#[derive(Debug, Clone)]
pub struct ModelFit {
    reference: ReducedString,
    current: ReducedString,
    geo: BlowGeometry,
    rows: Rows,
    /// `F^ = P eps_inc`.
    pub deconvolution: Deconvolution,
    y: Vec<f64>,
    bit_u: Vec<f64>,
    bit_v: Vec<f64>,
    jac: [Vec<f64>; 2],
    impulse: Vec<f64>,
    hj: [Vec<f64>; 2],
    record: Vec<f64>,
    simulated_at: Option<[f64; 2]>,
    /// Iteration limit.
    pub max_iterations: usize,
}

/// The gauge's response to a one-step unit force at the drill end, samples `0..n`.
pub(super) fn impulse_response(s: &ReducedString, gauge: usize, n: usize, out: &mut [f64]) {
    let mut st = s.zero_state();
    out[0] = 0.0;
    for k in 1..n {
        let f = if k == 1 { 1.0 } else { 0.0 };
        let u = StringInputs {
            drill_axial_force_n: f,
            ..Default::default()
        };
        s.step(&mut st, &u);
        out[k] = s.output(&st, &u, gauge);
    }
}

impl ModelFit {
    /// Precomputes the deconvolution of `reference` (built at the gauge's sampling period).
    pub fn new(
        reference: &ReducedString,
        geo: BlowGeometry,
        ridge: f64,
    ) -> Result<Self, ModelError> {
        let idx = |name: &str| {
            reference
                .output_index(name)
                .ok_or_else(|| ModelError::ParamOutOfRange {
                    name: format!("estimator output `{name}`"),
                    value: geo.gauge as f64,
                    allowed: "the string model must have this output".into(),
                })
        };
        let rows = Rows {
            gauge: idx(&format!("string.gauge_{}.strain", geo.gauge))?,
            bit_u: idx("string.bit.displacement")?,
            bit_v: idx("string.bit.velocity")?,
        };
        let (nd, nw, n) = (geo.delay_steps, geo.window_steps, geo.record_steps);
        let mut h = vec![0.0; n];
        impulse_response(reference, rows.gauge, n, &mut h);
        let deconvolution = Deconvolution::new(&h, nd, nw, ridge)?;
        Ok(Self {
            reference: reference.clone(),
            current: reference.clone(),
            geo,
            rows,
            deconvolution,
            y: vec![0.0; n],
            bit_u: vec![0.0; n],
            bit_v: vec![0.0; n],
            jac: [vec![0.0; n], vec![0.0; n]],
            impulse: h,
            hj: [vec![0.0; nw], vec![0.0; nw]],
            record: vec![0.0; n],
            simulated_at: None,
            max_iterations: 20,
        })
    }

    fn set_boundary(&mut self, k: f64, d: f64) -> Result<(), ModelError> {
        let b = self.current.boundary();
        if b.k_axial_n_per_m == k && b.d_axial_n_s_per_m == d {
            return Ok(());
        }
        let boundary = BoundaryParams {
            k_axial_n_per_m: k,
            d_axial_n_s_per_m: d,
            ..*self.reference.boundary()
        };
        self.current = self.reference.with_boundary(&boundary)?;
        Ok(())
    }

    /// The prediction `y` and the bit motion for `F^` with the current model.
    fn simulate(&mut self) {
        let s = &self.current;
        let mut st = s.zero_state();
        let n = self.geo.record_steps;
        for k in 1..n {
            let u = StringInputs {
                drill_axial_force_n: self.deconvolution.force.get(k - 1).copied().unwrap_or(0.0),
                ..Default::default()
            };
            s.step(&mut st, &u);
            self.y[k] = s.output(&st, &u, self.rows.gauge);
            self.bit_u[k] = s.output(&st, &u, self.rows.bit_u);
            self.bit_v[k] = s.output(&st, &u, self.rows.bit_v);
        }
    }

    /// The gauge's response to a bit-end force `-scale * (x[k-1] + x[k]) / 2` held over step k.
    fn sensitivity(s: &ReducedString, gauge: usize, x: &[f64], scale: f64, out: &mut [f64]) {
        let mut st = s.zero_state();
        out[0] = 0.0;
        for k in 1..out.len() {
            let u = StringInputs {
                bit_axial_force_n: -scale * 0.5 * (x[k - 1] + x[k]),
                ..Default::default()
            };
            s.step(&mut st, &u);
            out[k] = s.output(&st, &u, gauge);
        }
    }

    /// Residual sum of squares over the reflected window.
    fn window_rss(&self) -> f64 {
        let record = &self.record;
        self.geo
            .reflected_range()
            .map(|n| (record[n] - self.y[n]).powi(2))
            .sum()
    }

    /// Fits `(k, d)` from `start` to the record (strain minus baseline) within `bounds`;
    /// `noise_std` is the noise measured on the quiet part.
    pub fn fit(
        &mut self,
        record: &[f64],
        start: [f64; 2],
        bounds: [[f64; 2]; 2],
        noise_std: f64,
    ) -> Result<FitOutcome, ModelError> {
        self.deconvolution.reconstruct(record);
        self.record.copy_from_slice(record);
        let ln = |v: [f64; 2]| v.map(f64::ln);
        let lo = [bounds[0][0].ln(), bounds[1][0].ln()];
        let hi = [bounds[0][1].ln(), bounds[1][1].ln()];
        let r = levenberg_marquardt(self, ln(start), lo, hi, self.max_iterations)?;
        let (jtj, _) = self.normal(r.theta)?;
        let cov = self.covariance(jtj, noise_std);
        Ok(FitOutcome::new(&r, cov, self.geo.reflected_range().len()))
    }

    /// Sets the model to `theta` and simulates it, unless it is there already.
    fn simulate_at(&mut self, theta: [f64; 2]) -> Result<(), ModelError> {
        if self.simulated_at != Some(theta) {
            self.set_boundary(theta[0].exp(), theta[1].exp())?;
            self.simulate();
            self.simulated_at = Some(theta);
        }
        Ok(())
    }
    /// `J^T J` and `J^T r` at `theta` (the model already set and simulated there); fills `jac`.
    fn normal_equations(&mut self, theta: [f64; 2]) -> ([[f64; 2]; 2], [f64; 2]) {
        let record = &self.record;
        let scale = [theta[0].exp(), theta[1].exp()];
        let s = &self.current;
        let [jk, jd] = &mut self.jac;
        Self::sensitivity(s, self.rows.gauge, &self.bit_u, scale[0], jk);
        Self::sensitivity(s, self.rows.gauge, &self.bit_v, scale[1], jd);
        let mut jtj = [[0.0; 2]; 2];
        let mut g = [0.0; 2];
        for n in self.geo.reflected_range() {
            let j = [self.jac[0][n], self.jac[1][n]];
            let r = record[n] - self.y[n];
            for a in 0..2 {
                g[a] += j[a] * r;
                for b in 0..2 {
                    jtj[a][b] += j[a] * j[b];
                }
            }
        }
        (jtj, g)
    }

    /// The covariance (module doc): `H^T J` from the fitted model's impulse response.
    fn covariance(&mut self, jtj: [[f64; 2]; 2], noise_std: f64) -> [[f64; 2]; 2] {
        let nw = self.geo.window_steps;
        impulse_response(
            &self.current,
            self.rows.gauge,
            self.geo.record_steps,
            &mut self.impulse,
        );
        for c in 0..2 {
            for m in 0..nw {
                self.hj[c][m] = self
                    .geo
                    .reflected_range()
                    .map(|t| self.impulse[t - m] * self.jac[c][t])
                    .sum();
            }
        }
        let [h0, h1] = &self.hj;
        self.deconvolution.covariance(jtj, [h0, h1], noise_std)
    }
}

impl LeastSquares for ModelFit {
    fn rss(&mut self, theta: [f64; 2]) -> Result<f64, ModelError> {
        self.simulate_at(theta)?;
        Ok(self.window_rss())
    }

    fn normal(&mut self, theta: [f64; 2]) -> Result<([[f64; 2]; 2], [f64; 2]), ModelError> {
        self.simulate_at(theta)?;
        Ok(self.normal_equations(theta))
    }
}
