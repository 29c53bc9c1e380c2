//! The dense baseline of the reduced string: the same reduced model as [`ReducedString`](super::ReducedString),
//! discretised into real `Phi` and `Gamma` and stepped as a discrete state-space block,
//! eqs. (22)-(26).
//!
//! This is what a general-purpose discrete state-space block (MATLAB/Simulink `ss` + `c2d`)
//! computes. It exists to check the complex-diagonal stepping of [`ReducedString`](super::ReducedString) by an
//! independent method and to measure what the diagonal form saves; simulations should use
//! [`ReducedString`](super::ReducedString).
//!
//! # Theory
//!
//! Per DOF family, with the kept mass-normalised modes `P` (eq. 28), the same reduced system as
//! [`ReducedString`](super::ReducedString):
//!
//! ```text
//! q'' + D_r q' + K_r q = B_r u,   K_r = P^T K P,  D_r = P^T D P,  B_r = P^T [e_drill e_bit]
//! x_s = [q; q'/w_s],   x_s' = A_s x_s + B_s u                                  (eqs. 22-24)
//! A_s = [0 w_s I; -K_r/w_s -D_r],   B_s = [0; B_r/w_s]
//! ```
//!
//! The families are stacked into one block-diagonal system of `2 (r_axial + r_lateral +
//! r_roll)` real states with the four inputs `u = \[F_drill, F_bit, F_lateral, T_roll\]`.
//!
//! # Numerical form
//!
//! Exact zero-order hold (eq. 25) by one augmented matrix exponential per family (Van Loan,
//! [`crate::linalg::zoh_discretize`]; no `A^-1`, eq. 26 is not used):
//!
//! ```text
//! exp([[A_s, B_s], [0, 0]] dt) = [[Phi, Gamma], [0, I]]
//! x[k+1] = Phi x[k] + Gamma u[k]          (dense matrix-vector products, faer, Par::Seq)
//! y = C x + D_feed u                      (the outputs of ReducedString, same coefficients)
//! ```
//!
//! The step costs `O(n^2)` for `n` real states against `O(n)` for the diagonal form; both are
//! exact for an input held over the step, so they agree to round-off.

use std::sync::Arc;

use faer::linalg::matmul::matmul;
use faer::{Accum, ColMut, ColRef, Mat, Par};

use super::assembly::AssembledString;
use super::modal::StringModes;
use super::params::{BoundaryParams, DrillStringParams, Family};
use super::reduced::{
    no_modes_for_output, output_coefficients, standard_outputs, OutputDef, ReducedMatrices,
    StringInputs,
};
use super::DrillStringModel;
use crate::error::ModelError;
use crate::linalg::zoh_discretize;

/// Number of inputs of the stacked system: drill-end axial force, bit-end axial force, bit-end
/// lateral force, bit-end roll torque.
const N_INPUTS: usize = 4;

/// The state of the dense baseline: `Clone` data owned by the caller.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DenseState {
    /// Number of steps taken; the time is `step * dt`.
    pub step: u64,
    /// Scaled reduced states `[q; q'/w_s]` of every family, concatenated.
    pub x: Vec<f64>,
    /// Preallocated buffer for the next state (its content between steps is meaningless).
    next: Vec<f64>,
}

/// One family's slice of the stacked state.
#[derive(Debug, Clone)]
struct DenseFamily {
    family: Family,
    shapes: Mat<f64>,
    w_s: f64,
    residual_flex: Option<[Vec<f64>; 2]>,
    offset: usize,
}

/// A compiled output: `y = c . x[offset..offset + c.len()] + feed . u_family`.
#[derive(Debug, Clone)]
struct DenseOutputRow {
    family: usize,
    c: Vec<f64>,
    feed: [f64; 2],
}

/// The reduced string as a dense discrete state-space block `x <- Phi x + Gamma u`.
#[derive(Debug, Clone)]
pub struct DenseReducedString {
    dt: f64,
    params: DrillStringParams,
    assembled: Arc<AssembledString>,
    families: Vec<DenseFamily>,
    /// Block-diagonal state transition, n x n.
    phi: Mat<f64>,
    /// Input matrix, n x 4 (columns as in [`N_INPUTS`]).
    gamma: Mat<f64>,
    outputs: Vec<OutputDef>,
    rows: Vec<DenseOutputRow>,
}

/// The stacked input vector `[F_drill, F_bit, F_lateral, T_roll]`.
fn input_vector(u: &StringInputs) -> [f64; N_INPUTS] {
    [
        u.drill_axial_force_n,
        u.bit_axial_force_n,
        u.bit_lateral_force_n,
        u.bit_roll_torque_n_m,
    ]
}

/// Columns of the stacked input vector that feed a family's (drill-end, bit-end) inputs; the
/// drill-end column of the lateral and roll families is `None` (that end is fixed).
fn input_columns(f: Family) -> [Option<usize>; 2] {
    match f {
        Family::Axial => [Some(0), Some(1)],
        Family::Lateral => [None, Some(2)],
        Family::Roll => [None, Some(3)],
    }
}

/// A family's two inputs `(drill-end, bit-end)` out of the stacked input vector.
fn family_inputs(f: Family, u: &[f64; N_INPUTS]) -> [f64; 2] {
    input_columns(f).map(|c| c.map_or(0.0, |c| u[c]))
}

impl DenseReducedString {
    /// Builds the dense baseline with `counts[f]` modes of each family: the same reduced
    /// matrices as [`ReducedString::new`](super::ReducedString::new) with the same arguments, discretised by the augmented
    /// matrix exponential.
    pub fn new(
        params: &DrillStringParams,
        assembled: &AssembledString,
        modes: &StringModes,
        counts: [usize; 3],
    ) -> Result<Self, ModelError> {
        params.validate()?;
        let mut reductions = Vec::new();
        for f in Family::ALL {
            let r = counts[f.index()];
            if r > 0 {
                reductions.push(ReducedMatrices::new(params, assembled, modes, f, r));
            }
        }
        Self::from_reductions(params.clone(), Arc::new(assembled.clone()), reductions)
    }

    /// The model of the reduced matrices of each family.
    fn from_reductions(
        params: DrillStringParams,
        assembled: Arc<AssembledString>,
        reductions: Vec<ReducedMatrices>,
    ) -> Result<Self, ModelError> {
        let dt = params.time_step_s;
        if reductions.is_empty() {
            return Err(ModelError::ParamOutOfRange {
                name: "modes.axial".into(),
                value: 0.0,
                allowed: "at least one mode must be kept".into(),
            });
        }
        let n: usize = reductions.iter().map(|m| 2 * m.shapes.ncols()).sum();
        let mut phi = Mat::<f64>::zeros(n, n);
        let mut gamma = Mat::<f64>::zeros(n, N_INPUTS);
        let mut families = Vec::with_capacity(reductions.len());
        let mut offset = 0;
        for red in reductions {
            let n_f = 2 * red.shapes.ncols();
            let (a_s, b_s) = red.scaled_first_order();
            let (phi_f, gamma_f) = zoh_discretize(a_s.as_ref(), b_s.as_ref(), dt);
            let all_finite = |m: &Mat<f64>| {
                (0..m.ncols()).all(|j| (0..m.nrows()).all(|i| m[(i, j)].is_finite()))
            };
            let finite = all_finite(&phi_f) && all_finite(&gamma_f);
            if !finite {
                return Err(ModelError::Numerical {
                    what: format!("dense discretisation of the {} family", red.family.name()),
                    detail: "the matrix exponential is not finite".into(),
                });
            }
            for j in 0..n_f {
                for i in 0..n_f {
                    phi[(offset + i, offset + j)] = phi_f[(i, j)];
                }
            }
            for (j, col) in input_columns(red.family).into_iter().enumerate() {
                if let Some(col) = col {
                    for i in 0..n_f {
                        gamma[(offset + i, col)] = gamma_f[(i, j)];
                    }
                }
            }
            families.push(DenseFamily {
                family: red.family,
                shapes: red.shapes,
                w_s: red.w_s,
                residual_flex: red.residual_flex,
                offset,
            });
            offset += n_f;
        }
        let defs = standard_outputs(&params, &assembled);
        let mut model = Self {
            dt,
            params,
            assembled,
            families,
            phi,
            gamma,
            outputs: Vec::new(),
            rows: Vec::new(),
        };
        for def in defs {
            model.add_output(def)?;
        }
        Ok(model)
    }

    /// The dense baseline of a built model (its parameters and kept modes).
    pub fn from_model(model: &DrillStringModel) -> Result<Self, ModelError> {
        Self::new(
            &model.params,
            &model.assembled,
            &model.modes,
            model.reduced.kept_counts(),
        )
    }

    /// The same model with other bit-rock boundary values: the kept mode shapes are those of
    /// the original boundary, projected anew (as [`ReducedString::with_boundary`](super::ReducedString::with_boundary)).
    pub fn with_boundary(&self, boundary: &BoundaryParams) -> Result<Self, ModelError> {
        let mut params = self.params.clone();
        params.boundary = *boundary;
        params.validate()?;
        let assembled = self.assembled.with_boundary(boundary);
        let reductions = self
            .families
            .iter()
            .map(|f| ReducedMatrices::from_shapes(&params, &assembled, f.family, f.shapes.clone()))
            .collect();
        Self::from_reductions(params, Arc::new(assembled), reductions)
    }

    /// The boundary values this model was built with.
    pub fn boundary(&self) -> &BoundaryParams {
        &self.params.boundary
    }

    /// Carries a state of `from` (the same kept shapes, e.g. made by
    /// [`DenseReducedString::with_boundary`]) over: the reduced coordinates `(q, q')` are
    /// continuous (each family's state is `[q; q'/w_s]`, `w_s` the model's own).
    pub fn transfer_state(&self, from: &DenseReducedString, state: &DenseState) -> DenseState {
        let mut out = self.zero_state();
        out.step = state.step;
        for (f, g) in self.families.iter().zip(&from.families) {
            let r = f.shapes.ncols();
            for i in 0..r {
                out.x[f.offset + i] = state.x[g.offset + i];
                out.x[f.offset + r + i] = state.x[g.offset + r + i] * g.w_s / f.w_s;
            }
        }
        out
    }

    /// The time step \[s\].
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Number of real states `n` (the size of `Phi`).
    pub fn n_states(&self) -> usize {
        self.phi.nrows()
    }

    /// The state transition matrix `Phi = exp(A_s dt)`, block-diagonal over the families.
    pub fn phi(&self) -> &Mat<f64> {
        &self.phi
    }

    /// The input matrix `Gamma` (n x 4: drill-end force, bit-end force, bit lateral force, bit
    /// roll torque).
    pub fn gamma(&self) -> &Mat<f64> {
        &self.gamma
    }

    /// A zero state (the string at rest, unloaded) at step 0.
    pub fn zero_state(&self) -> DenseState {
        let n = self.n_states();
        DenseState {
            step: 0,
            x: vec![0.0; n],
            next: vec![0.0; n],
        }
    }

    /// Advances `state` by one step, `x <- Phi x + Gamma u`, with `inputs` held over the step.
    /// Allocation-free: the product goes into the state's preallocated buffer.
    ///
    /// Panics if the state was not made by this model's [`DenseReducedString::zero_state`]
    /// (a programmer error: wrong length).
    pub fn step(&self, state: &mut DenseState, inputs: &StringInputs) {
        let n = self.n_states();
        assert!(
            state.x.len() == n && state.next.len() == n,
            "dense state of length {} for a model of {n} states",
            state.x.len()
        );
        let u = input_vector(inputs);
        let mut next = ColMut::from_slice_mut(&mut state.next);
        matmul(
            next.as_mut(),
            Accum::Replace,
            self.phi.as_ref(),
            ColRef::from_slice(&state.x),
            1.0,
            Par::Seq,
        );
        matmul(
            next,
            Accum::Add,
            self.gamma.as_ref(),
            ColRef::from_slice(&u),
            1.0,
            Par::Seq,
        );
        std::mem::swap(&mut state.x, &mut state.next);
        state.step += 1;
    }

    /// Simulated time of a state \[s\].
    pub fn time(&self, state: &DenseState) -> f64 {
        state.step as f64 * self.dt
    }

    /// The output channels, the same as [`ReducedString::outputs`](super::ReducedString::outputs).
    pub fn outputs(&self) -> &[OutputDef] {
        &self.outputs
    }

    /// Index of an output by name.
    pub fn output_index(&self, name: &str) -> Option<usize> {
        self.outputs.iter().position(|o| o.name == name)
    }

    /// Adds an output channel; returns its index.
    pub fn add_output(&mut self, def: OutputDef) -> Result<usize, ModelError> {
        let Some(fi) = self.families.iter().position(|f| f.family == def.family) else {
            return Err(no_modes_for_output(&def));
        };
        let f = &self.families[fi];
        let (c, feed) = output_coefficients(&f.shapes, f.w_s, f.residual_flex.as_ref(), &def);
        self.rows.push(DenseOutputRow {
            family: fi,
            c,
            feed,
        });
        self.outputs.push(def);
        Ok(self.outputs.len() - 1)
    }

    /// Evaluates output `i` for the state and the inputs last applied (the inputs enter through
    /// the static correction of the truncated modes, as in [`ReducedString::output`](super::ReducedString::output)).
    pub fn output(&self, state: &DenseState, inputs: &StringInputs, i: usize) -> f64 {
        let row = &self.rows[i];
        let f = &self.families[row.family];
        let x = &state.x[f.offset..f.offset + row.c.len()];
        let [u0, u1] = family_inputs(f.family, &input_vector(inputs));
        let dynamic: f64 = row.c.iter().zip(x).map(|(c, x)| c * x).sum();
        dynamic + row.feed[0] * u0 + row.feed[1] * u1
    }

    /// Evaluates every output into `out` (length = number of outputs). Allocation-free.
    pub fn outputs_into(&self, state: &DenseState, inputs: &StringInputs, out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate().take(self.rows.len()) {
            *o = self.output(state, inputs, i);
        }
    }
}
