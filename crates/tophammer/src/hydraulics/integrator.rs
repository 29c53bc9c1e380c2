//! A small adaptive implicit integrator for the stiff hydraulic circuits: TR-BDF2.
//!
//! # Why not diffsol
//!
//! `/work/shared/stack.md` chose `diffsol` 0.19. Its solvers (`Bdf<'a, ..>`, `Sdirk<'a, ..>`)
//! borrow their `OdeSolverProblem` and own the state vector. A circuit that must own its solver
//! and be advanced on a caller-owned, `Clone` state (checkpointing, co-simulation) would have to
//! be self-referential or leak the problem, and would copy the state in and out and re-initialise
//! the solver at every exchange. A one-step method owns no history, so the caller's state is the
//! whole truth and "re-initialise after a discontinuity" is automatic. For the 8-9 states of one
//! circuit a dense LU on the stack-sized matrix is cheaper than any sparse or generic machinery.
//!
//! # Method
//!
//! TR-BDF2 (Bank et al. 1985; Hosea and Shampine 1996, the method of MATLAB's `ode23tb`), an
//! L-stable, stiffly accurate, second-order ESDIRK with γ = 2 − √2, d = γ/2, w = √2/4:
//!
//! ```text
//! z   = y_n + d h ( f(t_n, y_n) + f(t_n + γh, z) )                 (trapezoid to t_n + γh)
//! y_1 = y_n + w h ( f(t_n, y_n) + f(t_n + γh, z) ) + d h f(t_n + h, y_1)   (BDF2)
//! e   = h [ (w − (1−w)/3) f_n + (w − (3w+1)/3) f_γ + (2d/3) f_1 ]   (embedded 3rd-order estimate)
//! ```
//!
//! Both stages solve with the same Newton matrix `M = I − d h J`, with `J = ∂f/∂y` formed at
//! `(t_n, y_n)` at the start of every step: from [`OdeSystem::jacobian`] if the system gives
//! one (both circuits do, analytically: about 1.5 right-hand-side evaluations' worth of work),
//! else by forward differences (n more evaluations). `J` is never kept from one step to the
//! next: reusing it would make the result depend on the integrator's history, which the
//! caller's state does not hold. Once Newton has converged (update norm ≤ 0.02 in the error
//! weights), the stage derivative is taken from the stage equation, `f_γ = (z − base)/(d h)`
//! and likewise `f_1`, instead of a new evaluation of f at the converged stage: the two differ
//! by the last Newton update's remainder, second order in it. Newton starts stage 1 from
//! `y_n + γ h f_n` and stage 2 from the extrapolation of f through `f_n` and `f_γ`,
//! `y_n + h ((1 − 1/(2γ)) f_n + f_γ/(2γ))`, exact for a quadratic solution (the trapezoid's
//! `base + d h f_γ` cost 0.8 more iterations per feed step). With the circuits' analytic
//! Jacobians a step costs about 4 evaluations (f at `t_n` and one per Newton iteration)
//! instead of 16. The error estimate is filtered by `M^-1`
//! (as in Radau5) so that stiff components do not reject steps needlessly. The weighted RMS
//! norm uses `atol_i + rtol |y_i|`; step control `h ← h · clamp(0.9 err^(-1/3), 0.2, 5)`.
//! A remainder `t_end − t` that exceeds the step to try only by the rounding of the two times
//! (1e-9 relative, or a few ulps of `t_end`) is taken in one step: the coupled drill's 0.1 ms
//! exchange interval equals the max step, and came out an ulp longer in about half the
//! intervals, each of which was then split into two half steps.
//!
//! The integrator owns only scratch memory, allocated in [`TrBdf2::new`]; a step allocates
//! nothing. Same input, same output, bit for bit.

// Dense numerical kernels read best with explicit indices.
#![allow(clippy::needless_range_loop)]

use serde::{Deserialize, Serialize};

use crate::error::{all_of, check_param, check_positive, ModelError, SimError};

/// A first-order ODE system `y' = f(t, y)`.
pub trait OdeSystem {
    /// Writes `f(t, y)` into `dy` (same length as `y`).
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]);

    /// Writes the Jacobian `∂f/∂y` at `(t, y)` into `jac`, row-major
    /// (`jac[i * n + j] = ∂f_i/∂y_j`, every entry overwritten), and returns true. The default
    /// writes nothing and returns false: the integrator then forms the Jacobian by forward
    /// differences (n more evaluations of [`OdeSystem::rhs`]).
    fn jacobian(&self, _t: f64, _y: &[f64], _jac: &mut [f64]) -> bool {
        false
    }
}

/// Settings of the TR-BDF2 integrator.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolverParams {
    /// rtol: relative tolerance of the local error \[-\].
    pub relative_tolerance: f64,
    /// Scale of the absolute tolerances \[-\]: each state's `atol` is this times its typical
    /// magnitude (set by the circuit: pressures 1e7 Pa, positions 1 m, ...).
    pub absolute_tolerance_scale: f64,
    /// Largest step \[s\].
    pub max_step_s: f64,
    /// Smallest step before the run fails \[s\].
    pub min_step_s: f64,
    /// First step tried \[s\].
    pub initial_step_s: f64,
    /// Most steps (accepted or rejected) in one call to `integrate`.
    pub max_steps_per_call: u64,
}

impl Default for SolverParams {
    fn default() -> Self {
        Self {
            // 1e-6: pressures to about 10 Pa out of 10 MPa, far below any physical uncertainty
            relative_tolerance: 1.0e-6,
            absolute_tolerance_scale: 1.0e-6,
            // 0.1 ms: at steps near 1 ms the M^-1-filtered error estimate underrates the error of
            // the lightly damped 10 Hz compensator/LS mode (measured: feed speed error 5.8e-5 m/s
            // at 1 ms, 2.2e-6 m/s at 0.1 ms against an rtol 1e-10 reference)
            max_step_s: 1.0e-4,
            min_step_s: 1.0e-13,
            initial_step_s: 1.0e-6,
            max_steps_per_call: 1_000_000,
        }
    }
}

/// Work counters (cumulative).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SolverStats {
    /// Accepted steps.
    pub accepted: u64,
    /// Steps rejected by the error test.
    pub rejected: u64,
    /// Steps rejected because Newton failed to converge.
    pub newton_failures: u64,
    /// Evaluations of the right-hand side (including those of forward-difference Jacobians).
    pub rhs_evaluations: u64,
    /// Jacobians given by [`OdeSystem::jacobian`] (one per step tried, when the system has one).
    /// Absent in counters serialised before it existed, hence the default.
    #[serde(default)]
    pub analytic_jacobians: u64,
}

const SQRT2: f64 = std::f64::consts::SQRT_2;
const GAMMA: f64 = 2.0 - SQRT2;
const D: f64 = GAMMA / 2.0;
const W: f64 = SQRT2 / 4.0;
const NEWTON_MAX_ITER: usize = 10;
/// Weights of `f_γ` and `f_n` in the stage-2 predictor `y_n + h (P0 f_n + PG f_γ)`.
const PG: f64 = 1.0 / (2.0 * GAMMA);
const P0: f64 = 1.0 - PG;
const NEWTON_TOL: f64 = 0.02;

enum StepOutcome {
    Accepted(f64),
    Rejected(f64),
    NewtonFailed,
}

/// The TR-BDF2 integrator with its scratch memory.
#[derive(Debug, Clone)]
pub struct TrBdf2 {
    n: usize,
    params: SolverParams,
    atol: Vec<f64>,
    f0: Vec<f64>,
    fg: Vec<f64>,
    f1: Vec<f64>,
    z: Vec<f64>,
    y1: Vec<f64>,
    r: Vec<f64>,
    tmp: Vec<f64>,
    jac: Vec<f64>,
    piv: Vec<usize>,
    /// Work counters.
    pub stats: SolverStats,
    subsystem: &'static str,
}

impl TrBdf2 {
    /// An integrator for `typical.len()` states whose typical magnitudes are `typical`;
    /// `subsystem` names it in errors.
    pub fn new(
        typical: &[f64],
        params: SolverParams,
        subsystem: &'static str,
    ) -> Result<Self, ModelError> {
        all_of(
            [
                check_positive("solver.relative_tolerance", params.relative_tolerance),
                check_positive(
                    "solver.absolute_tolerance_scale",
                    params.absolute_tolerance_scale,
                ),
                check_positive("solver.max_step_s", params.max_step_s),
                check_positive("solver.min_step_s", params.min_step_s),
                check_positive("solver.initial_step_s", params.initial_step_s),
                check_param(
                    "solver.max_steps_per_call",
                    params.max_steps_per_call as f64,
                    params.max_steps_per_call > 0,
                    "must be > 0",
                ),
            ]
            .into_iter()
            .chain(
                typical
                    .iter()
                    .map(|&s| check_positive("typical state magnitude", s)),
            ),
        )?;
        let n = typical.len();
        Ok(Self {
            n,
            atol: typical
                .iter()
                .map(|s| s * params.absolute_tolerance_scale)
                .collect(),
            params,
            f0: vec![0.0; n],
            fg: vec![0.0; n],
            f1: vec![0.0; n],
            z: vec![0.0; n],
            y1: vec![0.0; n],
            r: vec![0.0; n],
            tmp: vec![0.0; n],
            jac: vec![0.0; n * n],
            piv: vec![0; n],
            stats: SolverStats::default(),
            subsystem,
        })
    }

    /// The settings.
    pub fn params(&self) -> &SolverParams {
        &self.params
    }

    /// Integrates `y` from `*t` to `t_end` (exactly), adapting the step; `*h` is the step to try
    /// first and returns the step to try next.
    pub fn integrate<S: OdeSystem>(
        &mut self,
        sys: &S,
        t: &mut f64,
        y: &mut [f64],
        h: &mut f64,
        t_end: f64,
    ) -> Result<(), SimError> {
        assert_eq!(
            y.len(),
            self.n,
            "state length does not match the integrator"
        );
        if !(*h > 0.0 && h.is_finite()) {
            *h = self.params.initial_step_s;
        }
        let mut count = 0u64;
        while *t < t_end {
            count += 1;
            if count > self.params.max_steps_per_call {
                return Err(SimError::Solver {
                    subsystem: self.subsystem.to_string(),
                    t: *t,
                    detail: format!(
                        "more than {} steps in one call (raise solver.max_steps_per_call)",
                        self.params.max_steps_per_call
                    ),
                });
            }
            let remaining = t_end - *t;
            let h_try = h.min(self.params.max_step_s);
            // `t_end − t` carries the rounding of both times: an interval of exactly the max
            // step (the coupled drill's 0.1 ms) comes out an ulp longer about half the time, and
            // would then be split into two half steps. A step longer than `h_try` by that
            // rounding (1e-9 relative, or a few ulps of `t_end`) takes the whole remainder.
            let slack = 1e-9 * h_try + 8.0 * f64::EPSILON * t_end.abs();
            let (hs, last) = if h_try + slack >= remaining {
                (remaining, true)
            } else if h_try > 0.5 * remaining {
                (0.5 * remaining, false)
            } else {
                (h_try, false)
            };
            match self.try_step(sys, *t, y, hs) {
                StepOutcome::Accepted(err) => {
                    self.stats.accepted += 1;
                    y.copy_from_slice(&self.y1);
                    *t = if last { t_end } else { *t + hs };
                    let fac = (0.9 * err.max(1e-10).powf(-1.0 / 3.0)).clamp(0.2, 5.0);
                    let proposed = hs * fac;
                    *h = if hs < h_try && fac >= 1.0 {
                        h_try.max(proposed)
                    } else {
                        proposed
                    };
                }
                StepOutcome::Rejected(err) => {
                    self.stats.rejected += 1;
                    let fac = if err.is_finite() {
                        (0.9 * err.powf(-1.0 / 3.0)).clamp(0.1, 0.9)
                    } else {
                        0.1
                    };
                    *h = hs * fac;
                }
                StepOutcome::NewtonFailed => {
                    self.stats.newton_failures += 1;
                    *h = hs * 0.25;
                }
            }
            if *h < self.params.min_step_s {
                return Err(SimError::Solver {
                    subsystem: self.subsystem.to_string(),
                    t: *t,
                    detail: format!(
                        "step size {:e} s below solver.min_step_s = {:e} s",
                        *h, self.params.min_step_s
                    ),
                });
            }
        }
        Ok(())
    }

    fn eval<S: OdeSystem>(stats: &mut SolverStats, sys: &S, t: f64, y: &[f64], out: &mut [f64]) {
        stats.rhs_evaluations += 1;
        sys.rhs(t, y, out);
    }

    /// Forms `M = I − d h J` at (t, y), with the system's own Jacobian if it has one and by
    /// forward differences otherwise, and LU-factorises it in place. Returns false if M is
    /// singular or not finite.
    fn form_newton_matrix<S: OdeSystem>(&mut self, sys: &S, t: f64, y: &[f64], h: f64) -> bool {
        let n = self.n;
        if sys.jacobian(t, y, &mut self.jac) {
            self.stats.analytic_jacobians += 1;
        } else {
            let rtol = self.params.relative_tolerance;
            self.tmp.copy_from_slice(y);
            for j in 0..n {
                let yj = y[j];
                let del = f64::EPSILON.sqrt() * yj.abs().max(self.atol[j] / rtol);
                self.tmp[j] = yj + del;
                let del = self.tmp[j] - yj;
                Self::eval(&mut self.stats, sys, t, &self.tmp, &mut self.r);
                self.tmp[j] = yj;
                for i in 0..n {
                    self.jac[i * n + j] = (self.r[i] - self.f0[i]) / del;
                }
            }
        }
        let c = -D * h;
        for v in self.jac.iter_mut() {
            *v *= c;
        }
        for j in 0..n {
            self.jac[j * n + j] += 1.0;
        }
        lu_factor(&mut self.jac, &mut self.piv, n)
    }

    /// Newton iteration for `x = base + d h f(tn, x)`; `x` holds the predictor on entry.
    /// `fx` receives the stage derivative `(x − base)/(d h)` at the converged x.
    fn newton<S: OdeSystem>(
        &mut self,
        sys: &S,
        tn: f64,
        h: f64,
        which_z: bool,
        base_y: &[f64],
    ) -> bool {
        let n = self.n;
        let mut prev = f64::INFINITY;
        for it in 0..NEWTON_MAX_ITER {
            let (x, fx) = if which_z {
                (&self.z, &mut self.fg)
            } else {
                (&self.y1, &mut self.f1)
            };
            self.stats.rhs_evaluations += 1;
            sys.rhs(tn, x, fx);
            // residual r = x − base − d h f(x); base is in self.tmp
            for i in 0..n {
                self.r[i] = -(x[i] - self.tmp[i] - D * h * fx[i]);
            }
            lu_solve(&self.jac, &self.piv, n, &mut self.r);
            let x = if which_z { &mut self.z } else { &mut self.y1 };
            for i in 0..n {
                x[i] += self.r[i];
            }
            let nrm = {
                let rtol = self.params.relative_tolerance;
                let mut s = 0.0;
                for i in 0..n {
                    let sc = self.atol[i] + rtol * base_y[i].abs().max(x[i].abs());
                    let q = self.r[i] / sc;
                    s += q * q;
                }
                (s / n as f64).sqrt()
            };
            if !nrm.is_finite() {
                return false;
            }
            if nrm <= NEWTON_TOL {
                // the stage derivative from the stage equation x = base + d h f(x), not from a
                // new evaluation of f
                let (x, fx) = if which_z {
                    (&self.z, &mut self.fg)
                } else {
                    (&self.y1, &mut self.f1)
                };
                let inv = 1.0 / (D * h);
                for i in 0..n {
                    fx[i] = (x[i] - self.tmp[i]) * inv;
                }
                return fx.iter().all(|v| v.is_finite());
            }
            if it >= 2 && nrm > 0.9 * prev {
                return false;
            }
            prev = nrm;
        }
        false
    }

    fn try_step<S: OdeSystem>(&mut self, sys: &S, t: f64, y: &[f64], h: f64) -> StepOutcome {
        let n = self.n;
        Self::eval(&mut self.stats, sys, t, y, &mut self.f0);
        if !self.f0.iter().all(|v| v.is_finite()) {
            return StepOutcome::Rejected(f64::NAN);
        }
        if !self.form_newton_matrix(sys, t, y, h) {
            return StepOutcome::NewtonFailed;
        }
        // Stage 1: trapezoid to t + γh. base = y + d h f0, predictor y + γ h f0.
        for i in 0..n {
            self.tmp[i] = y[i] + D * h * self.f0[i];
            self.z[i] = y[i] + GAMMA * h * self.f0[i];
        }
        if !self.newton(sys, t + GAMMA * h, h, true, y) {
            return StepOutcome::NewtonFailed;
        }
        // Stage 2: BDF2 to t + h. base = y + w h (f0 + fg); predictor: f extrapolated
        // linearly through f0 (at t) and fg (at t + γh), integrated over the step.
        for i in 0..n {
            self.tmp[i] = y[i] + W * h * (self.f0[i] + self.fg[i]);
            self.y1[i] = y[i] + h * (P0 * self.f0[i] + PG * self.fg[i]);
        }
        if !self.newton(sys, t + h, h, false, y) {
            return StepOutcome::NewtonFailed;
        }
        // Embedded error estimate, filtered by M^-1.
        let c0 = W - (1.0 - W) / 3.0;
        let cg = W - (3.0 * W + 1.0) / 3.0;
        let c1 = D - D / 3.0;
        for i in 0..n {
            self.r[i] = h * (c0 * self.f0[i] + cg * self.fg[i] + c1 * self.f1[i]);
        }
        lu_solve(&self.jac, &self.piv, n, &mut self.r);
        let rtol = self.params.relative_tolerance;
        let mut s = 0.0;
        for i in 0..n {
            let sc = self.atol[i] + rtol * y[i].abs().max(self.y1[i].abs());
            let q = self.r[i] / sc;
            s += q * q;
        }
        let err = (s / n as f64).sqrt();
        if err.is_finite() && err <= 1.0 {
            StepOutcome::Accepted(err)
        } else {
            StepOutcome::Rejected(err)
        }
    }
}

/// In-place LU factorisation with partial pivoting of the row-major `n × n` matrix `a`.
///
/// One body on row slices (no bounds checks in the inner loops), inlined with `n` a constant
/// for the circuits' sizes 8 and 9 so that the compiler specialises it. Separate const-generic
/// copies were 5 % faster on the circuits alone (0.4 % of a coupled run) and were not kept.
/// The operations and their order are those of the textbook index loops.
fn lu_factor(a: &mut [f64], piv: &mut [usize], n: usize) -> bool {
    match n {
        8 => lu_factor_n(a, piv, 8),
        9 => lu_factor_n(a, piv, 9),
        _ => lu_factor_n(a, piv, n),
    }
}

/// The body of [`lu_factor`].
#[inline(always)]
fn lu_factor_n(a: &mut [f64], piv: &mut [usize], n: usize) -> bool {
    debug_assert_eq!(a.len(), n * n);
    for k in 0..n {
        let mut p = k;
        let mut best = a[k * n + k].abs();
        for i in k + 1..n {
            let v = a[i * n + k].abs();
            if v > best {
                best = v;
                p = i;
            }
        }
        if !(best > 0.0 && best.is_finite()) {
            return false;
        }
        piv[k] = p;
        if p != k {
            let (upper, lower) = a.split_at_mut(p * n);
            upper[k * n..(k + 1) * n].swap_with_slice(&mut lower[..n]);
        }
        let (upper, lower) = a.split_at_mut((k + 1) * n);
        let row_k = &upper[k * n + k + 1..];
        let inv = 1.0 / upper[k * n + k];
        for row_i in lower.chunks_exact_mut(n) {
            let l = row_i[k] * inv;
            row_i[k] = l;
            if l != 0.0 {
                for (x, &u) in row_i[k + 1..].iter_mut().zip(row_k) {
                    *x -= l * u;
                }
            }
        }
    }
    true
}

/// Solves `LU x = P b` in place.
///
/// As [`lu_factor`]: one body on row slices, inlined with `n` a constant for the sizes 8 and
/// 9 (Newton solves 4-5 times per step). The operations and their order are those of the
/// textbook index loops.
fn lu_solve(a: &[f64], piv: &[usize], n: usize, b: &mut [f64]) {
    match n {
        8 => lu_solve_n(a, piv, 8, b),
        9 => lu_solve_n(a, piv, 9, b),
        _ => lu_solve_n(a, piv, n, b),
    }
}

/// The body of [`lu_solve`].
#[inline(always)]
fn lu_solve_n(a: &[f64], piv: &[usize], n: usize, b: &mut [f64]) {
    debug_assert_eq!(a.len(), n * n);
    let b = &mut b[..n];
    for k in 0..n {
        b.swap(k, piv[k]);
    }
    for (i, row) in a.chunks_exact(n).enumerate() {
        let (done, rest) = b.split_at_mut(i);
        let mut s = rest[0];
        for (&l, &x) in row[..i].iter().zip(done.iter()) {
            s -= l * x;
        }
        rest[0] = s;
    }
    for (i, row) in a.chunks_exact(n).enumerate().rev() {
        let (head, done) = b.split_at_mut(i + 1);
        let mut s = head[i];
        for (&u, &x) in row[i + 1..].iter().zip(done.iter()) {
            s -= u * x;
        }
        head[i] = s / row[i];
    }
}
