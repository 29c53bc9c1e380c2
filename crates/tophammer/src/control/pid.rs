//! A discrete PID controller with output limits and anti-windup by conditional integration.
//!
//! # Theory
//!
//! ```text
//! e(t) = r - y(t)
//! u(t) = sat( kp e(t) + ki ∫ e dt - kd dy_f/dt ),    sat(x) = min(max(x, u_min), u_max)
//! T_f dy_f/dt = y - y_f                               (derivative on a filtered measurement)
//! ```
//!
//! The derivative acts on the measurement, not on the error, so a set-point step gives no kick.
//!
//! # Numerical form
//!
//! At each sample k, T apart:
//!
//! ```text
//! y_f[k] = y_f[k-1] + T / (T_f + T) (y[k] - y_f[k-1])            (backward Euler filter)
//! D[k]   = -kd (y_f[k] - y_f[k-1]) / T                          (0 at the first sample)
//! I'     = I[k-1] + ki e[k] T                                   (forward rectangle)
//! v      = kp e[k] + I' + D[k];   u[k] = sat(v)
//! I[k]   = I'  unless v is outside [u_min, u_max] and e[k] drives it further out,
//!          then I[k] = I[k-1]                                   (conditional integration)
//! ```
//!
//! With conditional integration the integral never grows while the output is saturated in
//! the direction the error pushes, so the output leaves the limit as soon as the error changes
//! sign (no windup).

use serde::{Deserialize, Serialize};

use crate::error::{all_of, check_non_negative, check_param, ModelError};

/// Gains and limits of a [`Pid`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PidParams {
    /// kp: proportional gain \[output unit / measured unit\].
    pub kp: f64,
    /// ki: integral gain \[output unit / (measured unit s)\].
    pub ki_per_s: f64,
    /// kd: derivative gain \[output unit s / measured unit\].
    pub kd_s: f64,
    /// T_f: time constant of the measurement filter of the derivative \[s\].
    pub derivative_filter_s: f64,
    /// u_min: lower output limit \[output unit\].
    pub output_min: f64,
    /// u_max: upper output limit \[output unit\].
    pub output_max: f64,
    /// I\[0\]: initial value of the integral term \[output unit\] (bumpless start at a known
    /// operating point).
    pub initial_integral: f64,
}

impl Default for PidParams {
    fn default() -> Self {
        // Not from the paper: a unit P controller on [0, 1] (a valve command).
        Self {
            kp: 1.0,
            ki_per_s: 0.0,
            kd_s: 0.0,
            derivative_filter_s: 1e-3,
            output_min: 0.0,
            output_max: 1.0,
            initial_integral: 0.0,
        }
    }
}

impl PidParams {
    /// Checks ranges.
    pub fn validate(&self) -> Result<(), ModelError> {
        all_of(
            [
                ("kp", self.kp),
                ("ki_per_s", self.ki_per_s),
                ("kd_s", self.kd_s),
                ("derivative_filter_s", self.derivative_filter_s),
            ]
            .map(|(n, v)| check_non_negative(n, v))
            .into_iter()
            .chain([
                check_param("output_min", self.output_min, true, "must be finite"),
                check_param(
                    "output_max",
                    self.output_max,
                    self.output_max > self.output_min,
                    "must be > output_min",
                ),
                check_param(
                    "initial_integral",
                    self.initial_integral,
                    true,
                    "must be finite",
                ),
            ]),
        )
    }
}

/// The PID of the module doc; the sample period is passed at each update.
#[derive(Debug, Clone)]
pub struct Pid {
    p: PidParams,
    integral: f64,
    y_f: f64,
    started: bool,
}

impl Pid {
    /// A PID at rest (integral at `initial_integral`).
    pub fn new(p: PidParams) -> Result<Self, ModelError> {
        p.validate()?;
        Ok(Self {
            integral: p.initial_integral,
            p,
            y_f: 0.0,
            started: false,
        })
    }

    /// The current integral term \[output unit\].
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// One sample: set-point `r`, measurement `y`, sample period `dt_s` \[s\]; returns u.
    pub fn update(&mut self, r: f64, y: f64, dt_s: f64) -> f64 {
        let p = &self.p;
        let e = r - y;
        let d = if self.started {
            let y_f = self.y_f + dt_s / (p.derivative_filter_s + dt_s) * (y - self.y_f);
            let d = -p.kd_s * (y_f - self.y_f) / dt_s;
            self.y_f = y_f;
            d
        } else {
            self.y_f = y;
            self.started = true;
            0.0
        };
        let i_new = self.integral + p.ki_per_s * e * dt_s;
        let v = p.kp * e + i_new + d;
        let winding_up = (v > p.output_max && e > 0.0) || (v < p.output_min && e < 0.0);
        if !winding_up {
            self.integral = i_new;
        }
        v.clamp(p.output_min, p.output_max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn proportional_integral_and_derivative_terms_follow_their_difference_equations() {
        // Exact arithmetic of the numerical form on a few samples (tolerance: rounding).
        let mut pid = Pid::new(PidParams {
            kp: 2.0,
            ki_per_s: 10.0,
            kd_s: 0.5,
            derivative_filter_s: 0.0,
            output_min: -100.0,
            output_max: 100.0,
            initial_integral: 0.0,
        })
        .unwrap();
        let dt = 0.1;
        let u0 = pid.update(1.0, 0.0, dt);
        let expect0 = 2.0 * 1.0 + 10.0 * 1.0 * dt;
        assert!(
            (u0 - expect0).abs() < 1e-12,
            "u0 = {u0}, expected {expect0}"
        );
        let u1 = pid.update(1.0, 0.5, dt);
        // y_f = y with T_f = 0: D = -0.5 * 0.5 / 0.1 = -2.5
        let expect1 = 2.0 * 0.5 + (1.0 + 10.0 * 0.5 * dt) - 2.5;
        assert!(
            (u1 - expect1).abs() < 1e-12,
            "u1 = {u1}, expected {expect1}"
        );
    }

    #[test]
    fn saturated_output_does_not_wind_up_the_integral() {
        // 100 samples of a large error with the output pinned at 1: the integral must stay at
        // its value from before saturation, and the output must leave the limit at the first
        // sample with a negative error (a wound-up PI would stay pinned for ~100 samples).
        let mut pid = Pid::new(PidParams {
            kp: 0.1,
            ki_per_s: 1.0,
            output_min: 0.0,
            output_max: 1.0,
            ..Default::default()
        })
        .unwrap();
        for _ in 0..100 {
            let u = pid.update(100.0, 0.0, 0.01);
            assert_eq!(u, 1.0, "output must be pinned at its upper limit");
        }
        assert!(
            pid.integral() <= 1.0 + 1e-12,
            "integral {} wound up beyond the limit 1",
            pid.integral()
        );
        let u = pid.update(0.0, 5.0, 0.01);
        assert!(
            u < 1.0,
            "output {u} must leave the limit when the error turns negative"
        );
    }

    #[test]
    fn bad_gains_are_refused() {
        let e = Pid::new(PidParams {
            kp: -1.0,
            ..Default::default()
        })
        .unwrap_err();
        assert!(e.to_string().contains("kp"), "{e}");
        let e = Pid::new(PidParams {
            output_min: 1.0,
            output_max: 0.0,
            ..Default::default()
        })
        .unwrap_err();
        assert!(e.to_string().contains("output_max"), "{e}");
    }
}
