//! The reduced string, exactly discretised and stepped in complex-diagonal modal form,
//! eqs. (20)-(28) and section III.C.
//!
//! # Theory
//!
//! Per DOF family, with the kept mass-normalised modes `P` (eq. 28):
//!
//! ```text
//! q'' + D_r q' + K_r q = B_r u,   D_r = P^T D P (full: the boundary damper is not proportional),
//!                                 K_r = P^T K P,  B_r = P^T [e_drill e_bit]
//! x = [q; q'],   x' = A x + B u,   A = [0 I; -K_r -D_r],  B = [0; B_r]      (eqs. 22-24)
//! ```
//!
//! Eq. (24) prints `B = [0; -M^-1]`; we take `+M^-1` with forces positive along +x (toward the
//! bit), so a compressive impact at the drill end gives a compressive (negative) strain.
//!
//! # Numerical form
//!
//! Scaling (III.C): the state is scaled `x_s = [q; q'/w_s]` with `w_s` the largest kept natural
//! frequency, so both halves have the same size (`A_s = [0 w_s I; -K_r/w_s -D_r]`).
//! `A_s` is diagonalised once, `A_s = V Lambda V^-1`, and the modal state `z = V^-1 x_s` is
//! stepped exactly for an input held over the step (zero-order hold, eqs. 25-26):
//!
//! ```text
//! z_i[k+1] = e^(lambda_i dt) z_i[k] + dt phi1(lambda_i dt) (V^-1 B_s)_i u[k],
//! phi1(x) = (e^x - 1)/x,  phi1(0) = 1
//! ```
//!
//! This is `Phi = exp(A dt)` and `Gamma = int_0^dt exp(A s) ds B` in diagonal coordinates; it
//! needs no inverse of `A`, so rigid-body modes (`lambda = 0`, a free end) are exact too.
//! `A_s` is real, so its complex eigenvalues come in conjugate pairs whose modal states stay
//! conjugate: only the member with `Im lambda > 0` is stepped and outputs are
//! `y = sum_i w_i Re(h_i z_i)` with `w_i = 2` for a pair and `1` for a real eigenvalue.

use std::sync::Arc;

use faer::{c64, Mat};

mod held;
pub use held::HeldSteps;

use super::assembly::AssembledString;
use super::lanes::{self, Lane, RowLanes, StepLanes};
use super::modal::StringModes;
use super::params::{BoundaryParams, DrillStringParams, Family};
use crate::error::ModelError;
use crate::linalg::{complex_eigen, lu_solve, phi1};

/// External loads on the string, held over a step \[N, N m\]; positive along +x (toward the bit)
/// or in the positive roll sense.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StringInputs {
    /// Axial force at the drill end (impact plus feed) \[N\].
    pub drill_axial_force_n: f64,
    /// Extra axial force at the bit end, e.g. from a nonlinear bit-rock law \[N\].
    pub bit_axial_force_n: f64,
    /// Lateral force at the bit end \[N\].
    pub bit_lateral_force_n: f64,
    /// Roll torque at the bit end \[N m\].
    pub bit_roll_torque_n_m: f64,
}

impl StringInputs {
    /// The two input columns of a family: (drill-end, bit-end).
    fn of(&self, f: Family) -> [f64; 2] {
        match f {
            Family::Axial => [self.drill_axial_force_n, self.bit_axial_force_n],
            Family::Lateral => [0.0, self.bit_lateral_force_n],
            Family::Roll => [0.0, self.bit_roll_torque_n_m],
        }
    }
}

/// The modal state of the reduced string: `Clone` data owned by the caller.
///
/// The complex modal coordinates of each family are stored as real and imaginary parts in
/// chunks of eight (the layout the step kernel vectorises); [`ReducedString::modal_state`]
/// gives them as complex numbers.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StringState {
    /// Number of steps taken; the time is `step * dt`.
    pub step: u64,
    re: Vec<Lane>,
    im: Vec<Lane>,
    /// Per family (in the model's order): whether its state may be non-zero. A family at rest
    /// with zero inputs stays exactly at rest and is not stepped.
    moving: [bool; 3],
}

/// The reduced, discretised data of one family.
#[derive(Debug, Clone)]
struct ReducedFamily {
    family: Family,
    /// Kept mode shapes, n x r.
    shapes: Mat<f64>,
    k_r: Mat<f64>,
    d_r: Mat<f64>,
    /// r x 2: P^T \[e_drill, e_bit\] (the drill column is zero when the drill end is fixed).
    b_r: Mat<f64>,
    w_s: f64,
    /// Representatives: eigenvalue and weight (the step's `e^(lambda dt)` and input gains are
    /// in `lanes`).
    lambda: Vec<c64>,
    weight: Vec<f64>,
    /// Modal input gains per unit input, V^-1 B_s (for static equilibria).
    g_cont: Vec<[c64; 2]>,
    /// Kept right eigenvectors (2r x m) and rows of V^-1 (m x 2r).
    v: Mat<c64>,
    v_inv: Mat<c64>,
    /// First chunk of the family's states in [`StringState`].
    chunk0: usize,
    /// The step coefficients `a`, `g` in lanes.
    lanes: StepLanes,
    /// Residual static flexibility of the truncated modes for the two inputs,
    /// `K^-1 e_j - P K_r^-1 P^T e_j` (n-vectors), or `None` when `K` is singular or no mode is
    /// truncated.
    residual_flex: Option<[Vec<f64>; 2]>,
    /// Diagnostics: residual and condition of the eigendecomposition.
    residual: f64,
    condition: f64,
}

impl ReducedFamily {
    fn r(&self) -> usize {
        self.shapes.ncols()
    }
    fn m(&self) -> usize {
        self.lambda.len()
    }
    fn chunk_range(&self) -> std::ops::Range<usize> {
        self.chunk0..self.chunk0 + self.lanes.len()
    }
    /// The reduced coordinates `(q, q')`, `x_k = sum_i w_i Re(V_ki z_i)` summed over `i` in
    /// order (column by column of `V`, each sum from -0.0 as `Iterator::sum`).
    fn coordinates(&self, state: &StringState) -> (Vec<f64>, Vec<f64>) {
        let r = self.r();
        let mut x = vec![-0.0; 2 * r];
        for i in 0..self.m() {
            let (z, w) = (self.z(state, i), self.weight[i]);
            for (xk, v) in x.iter_mut().zip(self.v.col(i).iter()) {
                *xk += w * (v * z).re;
            }
        }
        let qd = x[r..].iter().map(|v| v * self.w_s).collect();
        x.truncate(r);
        (x, qd)
    }
    fn z(&self, state: &StringState, i: usize) -> c64 {
        let c = self.chunk_range();
        lanes::get(&state.re[c.clone()], &state.im[c], i)
    }
    fn set_z(&self, state: &mut StringState, i: usize, v: c64) {
        let c = self.chunk_range();
        lanes::set(&mut state.re[c.clone()], &mut state.im[c], i, v)
    }
}

/// What a linear output measures, in the DOF of one family.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputDef {
    /// Channel name, e.g. `string.gauge_0.strain`.
    pub name: String,
    /// Unit, e.g. `-`, `Pa`, `m/s`.
    pub unit: String,
    /// The family whose DOF it reads.
    pub family: Family,
    /// `(dof, coefficient)` on displacements.
    pub displacement: Vec<(usize, f64)>,
    /// `(dof, coefficient)` on velocities.
    pub velocity: Vec<(usize, f64)>,
}

/// A compiled output: `y = Re(sum_i h_i z_i)` over one family's modal states.
#[derive(Debug, Clone)]
struct OutputRow {
    family: usize,
    h: RowLanes,
    /// Static-correction feedthrough on the family's two inputs.
    feed: [f64; 2],
    /// `Some((j, c))`: this output is `c` times the earlier output `j` (a gauge's stress is `E`
    /// times its strain), so a list of outputs that holds both needs one dot product.
    multiple_of: Option<(usize, f64)>,
}

/// `Some(c)` if output `b` is `c` times output `a` (same family, same DOF, coefficients in
/// one ratio to 1e-14): the ratio of their first coefficients.
fn multiple_of(a: &OutputDef, b: &OutputDef) -> Option<f64> {
    let first = a.displacement.first().or(a.velocity.first())?;
    let second = b.displacement.first().or(b.velocity.first())?;
    if a.family != b.family
        || a.displacement.len() != b.displacement.len()
        || a.velocity.len() != b.velocity.len()
        || first.1 == 0.0
    {
        return None;
    }
    let c = second.1 / first.1;
    let pairs = a.displacement.iter().zip(&b.displacement);
    let same = pairs
        .chain(a.velocity.iter().zip(&b.velocity))
        .all(|(x, y)| {
            x.0 == y.0 && (y.1 - c * x.1).abs() <= 1e-14 * y.1.abs().max(c.abs() * x.1.abs())
        });
    same.then_some(c)
}

/// The reduced drill-string model, ready to step.
#[derive(Debug, Clone)]
pub struct ReducedString {
    dt: f64,
    /// What the model was built from, kept so the boundary can be changed cheaply.
    params: DrillStringParams,
    assembled: Arc<AssembledString>,
    families: Vec<ReducedFamily>,
    outputs: Vec<OutputDef>,
    rows: Vec<OutputRow>,
    n_states: usize,
    n_chunks: usize,
    /// The instruction set the step kernel runs with (detected once; every choice gives
    /// bit-identical results).
    arch: pulp::Arch,
}

/// Energy terms of the reduced model at one instant.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EnergyTerms {
    /// Kinetic energy `q'^T q' / 2` \[J\].
    pub kinetic_j: f64,
    /// Strain energy (with the boundary spring) `q^T K_r q / 2` \[J\].
    pub potential_j: f64,
    /// Dissipated power `q'^T D_r q'` (Rayleigh plus boundary damper) \[W\].
    pub dissipation_w: f64,
    /// Power of the inputs `u^T B_r^T q'` \[W\].
    pub input_power_w: f64,
}

impl ReducedString {
    /// The parameters the string was built from.
    pub fn params(&self) -> &DrillStringParams {
        &self.params
    }

    /// Builds the reduced model with `counts[f]` modes of each family.
    pub fn new(
        params: &DrillStringParams,
        assembled: &AssembledString,
        modes: &StringModes,
        counts: [usize; 3],
    ) -> Result<Self, ModelError> {
        let dt = params.time_step_s;
        let mut families = Vec::new();
        let mut offset = 0;
        for f in Family::ALL {
            let r = counts[f.index()];
            if r == 0 {
                continue;
            }
            let red = ReducedMatrices::new(params, assembled, modes, f, r);
            let rf = ReducedFamily::build(red, dt, offset)?;
            offset += rf.lanes.len();
            families.push(rf);
        }
        Self::assemble(
            params.clone(),
            Arc::new(assembled.clone()),
            families,
            offset,
        )
    }

    fn assemble(
        params: DrillStringParams,
        assembled: Arc<AssembledString>,
        families: Vec<ReducedFamily>,
        n_chunks: usize,
    ) -> Result<Self, ModelError> {
        let defs = standard_outputs(&params, &assembled);
        let n_states = families.iter().map(|f| f.m()).sum();
        let mut model = Self {
            dt: params.time_step_s,
            params,
            assembled,
            families,
            outputs: Vec::new(),
            rows: Vec::new(),
            n_states,
            n_chunks,
            arch: pulp::Arch::new(),
        };
        for def in defs {
            model.add_output(def)?;
        }
        Ok(model)
    }

    /// The same reduced model with other bit-rock boundary values: the kept mode shapes `P` are
    /// those of the original boundary, `K_r = P^T K P` and `D_r = P^T D P` are projected anew
    /// and only the small reduced first-order matrix of each family is decomposed again (no
    /// finite-element eigenproblem). The state layout is unchanged, so a state carries over with
    /// [`ReducedString::transfer_state`]. Outputs added with [`ReducedString::add_output`] beyond
    /// the standard ones must be added again.
    pub fn with_boundary(&self, boundary: &BoundaryParams) -> Result<Self, ModelError> {
        let mut params = self.params.clone();
        params.boundary = *boundary;
        params.validate()?;
        let assembled = self.assembled.with_boundary(boundary);
        let mut families = Vec::with_capacity(self.families.len());
        let mut offset = 0;
        for f in &self.families {
            let red = ReducedMatrices::from_shapes(&params, &assembled, f.family, f.shapes.clone());
            let rf = ReducedFamily::build(red, self.dt, offset)?;
            offset += rf.lanes.len();
            families.push(rf);
        }
        Self::assemble(params, Arc::new(assembled), families, offset)
    }

    /// The boundary values this model was built with.
    pub fn boundary(&self) -> &BoundaryParams {
        &self.params.boundary
    }

    /// Carries a state of `from` (a model with the same kept mode shapes, e.g. made by
    /// [`ReducedString::with_boundary`]) over to this model: the reduced coordinates `(q, q')`,
    /// hence displacements and velocities, are continuous.
    pub fn transfer_state(&self, from: &ReducedString, state: &StringState) -> StringState {
        let mut out = self.zero_state();
        out.step = state.step;
        for (fi, f) in self.families.iter().enumerate() {
            let moving = from
                .families
                .iter()
                .position(|g| g.family == f.family)
                .is_some_and(|gi| state.moving[gi]);
            if !moving {
                continue;
            }
            if let Some((q, qd)) = from.reduced_coordinates(state, f.family) {
                self.set_reduced_coordinates(&mut out, f.family, &q, &qd);
            }
            out.moving[fi] = true;
        }
        out
    }

    /// The time step \[s\].
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Number of stepped complex modal states.
    pub fn n_states(&self) -> usize {
        self.n_states
    }

    /// Kept modes of each family (axial, lateral, roll).
    pub fn kept_counts(&self) -> [usize; 3] {
        let mut c = [0; 3];
        for f in &self.families {
            c[f.family.index()] = f.r();
        }
        c
    }

    /// Largest eigendecomposition residual `||A V - V Lambda|| / ||A||` and condition number
    /// `||V|| ||V^-1||` over the families.
    pub fn diagnostics(&self) -> (f64, f64) {
        self.families.iter().fold((0.0, 0.0), |(r, c), f| {
            (f64::max(r, f.residual), f64::max(c, f.condition))
        })
    }

    /// The complex modal coordinates of `state`, family after family, in the order of
    /// [`ReducedString::eigenvalues`] (allocates).
    pub fn modal_state(&self, state: &StringState) -> Vec<c64> {
        self.families
            .iter()
            .flat_map(|f| (0..f.m()).map(move |i| f.z(state, i)))
            .collect()
    }

    /// The eigenvalues of the stepped modal states \[1/s\] (one per conjugate pair).
    pub fn eigenvalues(&self) -> Vec<(Family, c64)> {
        self.families
            .iter()
            .flat_map(|f| f.lambda.iter().map(move |&l| (f.family, l)))
            .collect()
    }

    /// A zero state (the string at rest, unloaded) at step 0.
    pub fn zero_state(&self) -> StringState {
        StringState {
            step: 0,
            re: vec![[0.0; lanes::LANES]; self.n_chunks],
            im: vec![[0.0; lanes::LANES]; self.n_chunks],
            moving: [false; 3],
        }
    }

    /// The static equilibrium under constant `inputs` (modes with `lambda = 0`, rigid-body
    /// motion, are left at rest).
    pub fn static_state(&self, inputs: &StringInputs) -> StringState {
        let mut s = self.zero_state();
        for (fi, f) in self.families.iter().enumerate() {
            let u = inputs.of(f.family);
            for i in 0..f.m() {
                let l = f.lambda[i];
                if l.norm() > 0.0 {
                    let g = f.g_cont[i];
                    f.set_z(&mut s, i, -(g[0] * u[0] + g[1] * u[1]) / l);
                }
            }
            s.moving[fi] = u != [0.0, 0.0];
        }
        s
    }

    /// Advances `state` by one step with `inputs` held over the step. Allocation-free.
    #[inline]
    pub fn step(&self, state: &mut StringState, inputs: &StringInputs) {
        for fi in 0..self.families.len() {
            self.step_family(state, fi, inputs);
        }
        state.step += 1;
    }

    /// Steps family `fi` (the step counter is the caller's); a family at rest with zero
    /// inputs stays at rest and is skipped.
    #[inline]
    fn step_family(&self, state: &mut StringState, fi: usize, inputs: &StringInputs) {
        let f = &self.families[fi];
        let u = inputs.of(f.family);
        if !state.moving[fi] {
            if u == [0.0, 0.0] {
                return;
            }
            state.moving[fi] = true;
        }
        let c = f.chunk_range();
        lanes::step(
            self.arch,
            &f.lanes,
            &mut state.re[c.clone()],
            &mut state.im[c],
            u,
        );
    }

    /// [`ReducedString::step`], then outputs `rows` of the new state into `out` (as
    /// [`ReducedString::output`] with the same inputs, to rounding: an output that is a
    /// multiple of one earlier in `rows`, a gauge's stress after its strain, is that multiple
    /// of its value). Allocation-free.
    ///
    /// # Panics
    /// If `out` is shorter than `rows` or a row index is out of range (programmer errors).
    #[inline]
    pub fn step_observe(
        &self,
        state: &mut StringState,
        inputs: &StringInputs,
        rows: &[usize],
        out: &mut [f64],
    ) {
        self.step(state, inputs);
        self.outputs_of(state, inputs, rows, out);
    }

    /// Outputs `rows` of `state` into `out`, each as [`ReducedString::output`], but in a list
    /// of up to 8 rows (one dispatch) an output that is a multiple of one earlier in `rows` is
    /// that multiple of its value (one dot product fewer); longer lists are evaluated row by
    /// row. Allocation-free.
    ///
    /// # Panics
    /// If `out` is shorter than `rows` or a row index is out of range (programmer errors).
    #[inline]
    pub fn outputs_of(
        &self,
        state: &StringState,
        inputs: &StringInputs,
        rows: &[usize],
        out: &mut [f64],
    ) {
        assert!(out.len() >= rows.len(), "outputs_of: `out` too short");
        /// Rows evaluated in one dispatch (more go one by one).
        const MAX: usize = 8;
        if rows.len() > MAX {
            for (o, &i) in out.iter_mut().zip(rows) {
                *o = self.output(state, inputs, i);
            }
            return;
        }
        // per row: the position in `rows` and factor of the output it is a multiple of, if
        // that comes earlier; else its coefficients for the dot product
        let mut multiple = [None; MAX];
        let mut refs: [lanes::DotRow<'_>; MAX] = Default::default();
        for (k, &i) in rows.iter().enumerate() {
            let row = &self.rows[i];
            multiple[k] = self.multiple_in(rows, k);
            if multiple[k].is_none() {
                refs[k] = Some((row.h.slices(), self.families[row.family].chunk_range()));
            }
        }
        let n = rows.len();
        lanes::dots(self.arch, &refs[..n], &state.re, &state.im, &mut out[..n]);
        for k in 0..n {
            out[k] = match multiple[k] {
                Some((p, c)) => c * out[p],
                None => self.with_feed(out[k], rows[k], inputs),
            };
        }
    }

    /// `Some((p, c))` if output `rows[k]` is `c` times output `rows[p]`, `p < k` (a gauge's
    /// stress after its strain).
    fn multiple_in(&self, rows: &[usize], k: usize) -> Option<(usize, f64)> {
        let (j, c) = self.rows[rows[k]].multiple_of?;
        rows[..k].iter().position(|&r| r == j).map(|p| (p, c))
    }

    /// `state += delta * other` for a state `other` of this model (the superposition of a
    /// linear response, e.g. a step's response to a unit input). Allocation-free.
    pub fn add_scaled(&self, state: &mut StringState, other: &StringState, delta: f64) {
        for (a, b) in state.re.iter_mut().zip(&other.re) {
            for (x, y) in a.iter_mut().zip(b) {
                *x += y * delta;
            }
        }
        for (a, b) in state.im.iter_mut().zip(&other.im) {
            for (x, y) in a.iter_mut().zip(b) {
                *x += y * delta;
            }
        }
        for (m, o) in state.moving.iter_mut().zip(other.moving) {
            *m |= o;
        }
    }

    /// Simulated time of a state \[s\].
    pub fn time(&self, state: &StringState) -> f64 {
        state.step as f64 * self.dt
    }

    /// The output channels, in the order of [`ReducedString::outputs_into`].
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
        let r = f.r();
        let (cx, feed) = output_coefficients(&f.shapes, f.w_s, f.residual_flex.as_ref(), &def);
        let h: Vec<c64> = (0..f.m())
            .map(|i| {
                let s: c64 = (0..2 * r).map(|k| f.v[(k, i)] * cx[k]).sum();
                s * f.weight[i]
            })
            .collect();
        let multiple = self
            .outputs
            .iter()
            .enumerate()
            .find_map(|(j, o)| multiple_of(o, &def).map(|c| (j, c)));
        self.rows.push(OutputRow {
            family: fi,
            h: RowLanes::new(&h),
            feed,
            multiple_of: multiple,
        });
        self.outputs.push(def);
        Ok(self.outputs.len() - 1)
    }

    /// Evaluates output `i` for the state and the inputs last applied (the inputs enter through
    /// the static correction of the truncated modes).
    #[inline]
    pub fn output(&self, state: &StringState, inputs: &StringInputs, i: usize) -> f64 {
        let row = &self.rows[i];
        let f = &self.families[row.family];
        let c = f.chunk_range();
        let dynamic = lanes::dot(
            self.arch,
            row.h.slices(),
            &state.re[c.clone()],
            &state.im[c],
        );
        self.with_feed(dynamic, i, inputs)
    }

    /// Output `i` from its modal part `dynamic`: plus the static correction's feedthrough of
    /// the inputs.
    #[inline(always)]
    fn with_feed(&self, dynamic: f64, i: usize, inputs: &StringInputs) -> f64 {
        let row = &self.rows[i];
        if row.feed == [0.0, 0.0] {
            // a velocity has no static correction
            return dynamic;
        }
        let [u0, u1] = inputs.of(self.families[row.family].family);
        dynamic + row.feed[0] * u0 + row.feed[1] * u1
    }

    /// Evaluates every output into `out` (length = number of outputs). Allocation-free.
    pub fn outputs_into(&self, state: &StringState, inputs: &StringInputs, out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate().take(self.rows.len()) {
            *o = self.output(state, inputs, i);
        }
    }

    /// The reduced coordinates `(q, q')` of one family, reconstructed from the modal state.
    pub fn reduced_coordinates(
        &self,
        state: &StringState,
        family: Family,
    ) -> Option<(Vec<f64>, Vec<f64>)> {
        let f = self.families.iter().find(|f| f.family == family)?;
        Some(f.coordinates(state))
    }

    /// Sets one family's modal state from reduced coordinates `(q, q')` (the inverse of
    /// [`ReducedString::reduced_coordinates`]); used to start from a given deflection or to carry
    /// a state across a change of model.
    pub fn set_reduced_coordinates(
        &self,
        state: &mut StringState,
        family: Family,
        q: &[f64],
        qd: &[f64],
    ) -> Option<()> {
        let fi = self.families.iter().position(|f| f.family == family)?;
        let f = &self.families[fi];
        let r = f.r();
        assert_eq!(
            (q.len(), qd.len()),
            (r, r),
            "reduced coordinates of the wrong length"
        );
        for i in 0..f.m() {
            let zq: c64 = (0..r).map(|k| f.v_inv[(i, k)] * q[k]).sum();
            let zv: c64 = (0..r).map(|k| f.v_inv[(i, r + k)] * (qd[k] / f.w_s)).sum();
            f.set_z(state, i, zq + zv);
        }
        state.moving[fi] = true;
        Some(())
    }

    /// Displacement and velocity of every DOF of a family (`P q`, `P q'`), for plots and tests.
    pub fn dof_motion(&self, state: &StringState, family: Family) -> Option<(Vec<f64>, Vec<f64>)> {
        let f = self.families.iter().find(|f| f.family == family)?;
        let (q, qd) = self.reduced_coordinates(state, family)?;
        let n = f.shapes.nrows();
        let u = (0..n)
            .map(|i| (0..f.r()).map(|j| f.shapes[(i, j)] * q[j]).sum())
            .collect();
        let v = (0..n)
            .map(|i| (0..f.r()).map(|j| f.shapes[(i, j)] * qd[j]).sum())
            .collect();
        Some((u, v))
    }

    /// The stored energy `q'^T q' / 2 + q^T K_r q / 2` summed over the families \[J\]: the
    /// `kinetic_j + potential_j` of [`ReducedString::energy`], to the bit (the same products
    /// summed in the same order), for the run's energy balance. A family at rest
    /// (`moving` false: its state is exactly zero) adds only zeros there and is skipped here,
    /// and neither the dissipation nor the input power is formed. Allocates (the reduced
    /// coordinates).
    pub fn stored_energy(&self, state: &StringState) -> f64 {
        let (mut kinetic, mut potential) = (0.0, 0.0);
        for (fi, f) in self.families.iter().enumerate() {
            if !state.moving[fi] {
                continue;
            }
            let (q, qd) = f.coordinates(state);
            for i in 0..f.r() {
                kinetic += 0.5 * qd[i] * qd[i];
                let k_row = f.k_r.row(i);
                for j in 0..f.r() {
                    potential += 0.5 * q[i] * k_row[j] * q[j];
                }
            }
        }
        kinetic + potential
    }

    /// Energy terms summed over the families (allocates: for recording, not the inner loop).
    pub fn energy(&self, state: &StringState, inputs: &StringInputs) -> EnergyTerms {
        let mut e = EnergyTerms::default();
        for f in &self.families {
            let (q, qd) = self
                .reduced_coordinates(state, f.family)
                .unwrap_or_default();
            let r = f.r();
            let u = inputs.of(f.family);
            for i in 0..r {
                e.kinetic_j += 0.5 * qd[i] * qd[i];
                for j in 0..r {
                    e.potential_j += 0.5 * q[i] * f.k_r[(i, j)] * q[j];
                    e.dissipation_w += qd[i] * f.d_r[(i, j)] * qd[j];
                }
                e.input_power_w += (f.b_r[(i, 0)] * u[0] + f.b_r[(i, 1)] * u[1]) * qd[i];
            }
        }
        e
    }
}

/// The reduced second-order matrices of one family, eq. (28), shared by the modal
/// [`ReducedString`] and the dense baseline [`super::dense::DenseReducedString`], so that both
/// step exactly the same system.
#[derive(Debug, Clone)]
pub(crate) struct ReducedMatrices {
    pub(crate) family: Family,
    /// Kept mode shapes `P`, n x r.
    pub(crate) shapes: Mat<f64>,
    /// `K_r = P^T K P` (boundary spring included).
    pub(crate) k_r: Mat<f64>,
    /// `D_r = P^T D P` (full: Rayleigh plus the boundary damper).
    pub(crate) d_r: Mat<f64>,
    /// r x 2: `P^T [e_drill, e_bit]` (the drill column is zero when the drill end is fixed).
    pub(crate) b_r: Mat<f64>,
    /// Velocity scale `w_s`: the largest `sqrt(K_r,ii)` (at least 1) \[rad/s\].
    pub(crate) w_s: f64,
    /// Residual static flexibility of the truncated modes (see [`residual_flexibility`]).
    pub(crate) residual_flex: Option<[Vec<f64>; 2]>,
}

impl ReducedMatrices {
    /// Projects family `family` of the assembled string on its `r` lowest modes.
    pub(crate) fn new(
        params: &DrillStringParams,
        assembled: &AssembledString,
        modes: &StringModes,
        family: Family,
        r: usize,
    ) -> Self {
        let md = modes.family(family);
        let n = assembled.family(family).n();
        let shapes = Mat::<f64>::from_fn(n, r, |i, j| md.shapes[(i, j)]);
        Self::from_shapes(params, assembled, family, shapes)
    }

    /// Projects family `family` of the assembled string on the given mode shapes (n x r).
    pub(crate) fn from_shapes(
        params: &DrillStringParams,
        assembled: &AssembledString,
        family: Family,
        shapes: Mat<f64>,
    ) -> Self {
        let fm = assembled.family(family);
        let n = fm.n();
        let r = shapes.ncols();
        let k_r = project(&shapes, &fm.k());
        let d_r = project(&shapes, &fm.d());
        let bit = fm.bit_dof();
        let drill = fm.dof_of_node(0);
        let b_r = Mat::<f64>::from_fn(r, 2, |i, j| match (j, drill) {
            (0, Some(d0)) => shapes[(d0, i)],
            (0, None) => 0.0,
            _ => shapes[(bit, i)],
        });
        let residual_flex = if params.modes.static_correction && r < n {
            residual_flexibility(&fm.k(), &shapes, &k_r, drill, bit)
        } else {
            None
        };
        let w_s = (0..r)
            .map(|i| k_r[(i, i)].max(0.0).sqrt())
            .fold(1.0, f64::max);
        Self {
            family,
            shapes,
            k_r,
            d_r,
            b_r,
            w_s,
            residual_flex,
        }
    }

    /// The scaled first-order matrices `A_s = [0 w_s I; -K_r/w_s -D_r]` (2r x 2r) and
    /// `B_s = [0; B_r/w_s]` (2r x 2) of the state `x_s = [q; q'/w_s]`.
    pub(crate) fn scaled_first_order(&self) -> (Mat<f64>, Mat<f64>) {
        let r = self.shapes.ncols();
        let w_s = self.w_s;
        let a_s = Mat::<f64>::from_fn(2 * r, 2 * r, |i, j| match (i < r, j < r) {
            (true, true) => 0.0,
            (true, false) => {
                if j - r == i {
                    w_s
                } else {
                    0.0
                }
            }
            (false, true) => -self.k_r[(i - r, j)] / w_s,
            (false, false) => -self.d_r[(i - r, j - r)],
        });
        let b_s = Mat::<f64>::from_fn(2 * r, 2, |i, j| {
            if i < r {
                0.0
            } else {
                self.b_r[(i - r, j)] / w_s
            }
        });
        (a_s, b_s)
    }
}

/// The error for an output on a family that keeps no mode.
pub(crate) fn no_modes_for_output(def: &OutputDef) -> ModelError {
    ModelError::ParamOutOfRange {
        name: format!("modes.{}", def.family.name()),
        value: 0.0,
        allowed: format!(
            "output `{}` needs at least one {} mode",
            def.name,
            def.family.name()
        ),
    }
}

/// An output in the scaled reduced state `x_s = [q; q'/w_s]` of its family: the 2r
/// coefficients `c` and the static-correction feedthrough on the family's two inputs, so that
/// `y = c . x_s + feed . u`.
pub(crate) fn output_coefficients(
    shapes: &Mat<f64>,
    w_s: f64,
    residual_flex: Option<&[Vec<f64>; 2]>,
    def: &OutputDef,
) -> (Vec<f64>, [f64; 2]) {
    let r = shapes.ncols();
    let mut cx = vec![0.0; 2 * r];
    for &(dof, c) in &def.displacement {
        for (j, cj) in cx.iter_mut().take(r).enumerate() {
            *cj += c * shapes[(dof, j)];
        }
    }
    for &(dof, c) in &def.velocity {
        for j in 0..r {
            cx[r + j] += c * shapes[(dof, j)] * w_s;
        }
    }
    let feed = match residual_flex {
        Some(flex) => std::array::from_fn(|j| {
            def.displacement
                .iter()
                .map(|&(dof, c)| c * flex[j][dof])
                .sum()
        }),
        None => [0.0; 2],
    };
    (cx, feed)
}

/// Static flexibility of the truncated modes for unit loads at the drill-end and bit-end DOF:
/// `K^-1 e_j - P K_r^-1 P^T e_j` (the "static correction" or mode-acceleration term). `None`
/// when `K` is singular (a rigid-body mode: no static response exists).
fn residual_flexibility(
    k: &Mat<f64>,
    p: &Mat<f64>,
    k_r: &Mat<f64>,
    drill: Option<usize>,
    bit: usize,
) -> Option<[Vec<f64>; 2]> {
    let n = k.nrows();
    let r = p.ncols();
    let e = Mat::<f64>::from_fn(n, 2, |i, j| match j {
        0 => f64::from(Some(i) == drill),
        _ => f64::from(i == bit),
    });
    let full = lu_solve(k.as_ref(), e.as_ref());
    let pte = p.transpose() * &e;
    let qr = lu_solve(k_r.as_ref(), pte.as_ref());
    let kept = p * &qr;
    let out: [Vec<f64>; 2] =
        std::array::from_fn(|j| (0..n).map(|i| full[(i, j)] - kept[(i, j)]).collect());
    let scale = (0..n).map(|i| full[(i, 1)].abs()).fold(0.0, f64::max);
    let finite = out.iter().flatten().all(|v| v.is_finite());
    let _ = r;
    (finite && scale > 0.0 && scale.is_finite()).then_some(out)
}

/// `P^T X P`.
fn project(p: &Mat<f64>, x: &Mat<f64>) -> Mat<f64> {
    let xp = x * p;
    p.transpose() * &xp
}

impl ReducedFamily {
    fn build(red: ReducedMatrices, dt: f64, chunk0: usize) -> Result<Self, ModelError> {
        let (a_s, b_s) = red.scaled_first_order();
        let ReducedMatrices {
            family,
            shapes,
            k_r,
            d_r,
            b_r,
            w_s,
            residual_flex,
        } = red;
        let r = shapes.ncols();
        let eig = complex_eigen(a_s.as_ref()).map_err(|e| ModelError::Numerical {
            what: format!("modal form of the {} family", family.name()),
            detail: e.to_string(),
        })?;
        let n2 = 2 * r;
        let scale = eig
            .eigenvalues
            .iter()
            .map(|l| l.norm())
            .fold(0.0, f64::max)
            .max(1.0);
        let tol = 1e-10 * scale;
        let mut keep = Vec::new();
        let (mut n_pos, mut n_neg) = (0, 0);
        for (i, l) in eig.eigenvalues.iter().enumerate() {
            if l.im > tol {
                n_pos += 1;
                keep.push((i, 2.0));
            } else if l.im < -tol {
                n_neg += 1;
            } else {
                keep.push((i, 1.0));
            }
        }
        if n_pos != n_neg {
            return Err(ModelError::Numerical {
                what: format!("modal form of the {} family", family.name()),
                detail: format!("{n_pos} eigenvalues above the real axis but {n_neg} below: not conjugate pairs"),
            });
        }
        let m = keep.len();
        let v = Mat::<c64>::from_fn(n2, m, |k, i| eig.vectors[(k, keep[i].0)]);
        let v_inv = Mat::<c64>::from_fn(m, n2, |i, k| eig.inverse[(keep[i].0, k)]);
        let mut lambda = Vec::with_capacity(m);
        let mut weight = Vec::with_capacity(m);
        let mut a = Vec::with_capacity(m);
        let mut g = Vec::with_capacity(m);
        let mut g_cont = Vec::with_capacity(m);
        for (i, &(idx, w)) in keep.iter().enumerate() {
            let mut l = eig.eigenvalues[idx];
            if w == 1.0 {
                l.im = 0.0;
            }
            // (V^-1 B_s)_i for both inputs: only rows r..2r of B_s (B_r / w_s) are non-zero.
            let gi: [c64; 2] = std::array::from_fn(|col| {
                (0..r).map(|j| v_inv[(i, r + j)] * b_s[(r + j, col)]).sum()
            });
            let ldt = l * dt;
            let p1 = phi1(ldt) * dt;
            lambda.push(l);
            weight.push(w);
            a.push(ldt.exp());
            g.push([gi[0] * p1, gi[1] * p1]);
            g_cont.push(gi);
        }
        let lanes = StepLanes::new(&a, &g);
        Ok(Self {
            family,
            shapes,
            k_r,
            d_r,
            b_r,
            w_s,
            lambda,
            weight,
            g_cont,
            lanes,
            v,
            v_inv,
            chunk0,
            residual_flex,
            residual: eig.residual,
            condition: eig.condition,
        })
    }
}

/// Gauge strain and stress, bit motion and boundary force, drill-end motion.
pub(crate) fn standard_outputs(params: &DrillStringParams, s: &AssembledString) -> Vec<OutputDef> {
    let mesh = &s.mesh;
    let ax = s.family(Family::Axial);
    let mut out = Vec::new();
    // Element strain (u_{e+1} - u_e)/L_e sits at the element centre; a gauge reads the linear
    // interpolation between the two nearest element centres (second-order accurate in x).
    let centres: Vec<f64> = (0..mesh.elements.len())
        .map(|e| 0.5 * (mesh.node_x[e] + mesh.node_x[e + 1]))
        .collect();
    let strain_coeffs = |e: usize, w: f64, v: &mut Vec<(usize, f64)>| {
        let l = mesh.elements[e].length;
        v.push((e + 1, w / l));
        v.push((e, -w / l));
    };
    for (gi, &x) in params.gauge_positions_m.iter().enumerate() {
        let j = centres.partition_point(|&c| c <= x);
        let mut strain = Vec::new();
        let mut stress = Vec::new();
        let weights: Vec<(usize, f64)> = if j == 0 {
            vec![(0, 1.0)]
        } else if j == centres.len() {
            vec![(centres.len() - 1, 1.0)]
        } else {
            let t = (x - centres[j - 1]) / (centres[j] - centres[j - 1]);
            vec![(j - 1, 1.0 - t), (j, t)]
        };
        for (e, w) in weights {
            strain_coeffs(e, w, &mut strain);
            strain_coeffs(e, w * mesh.elements[e].youngs_modulus, &mut stress);
        }
        out.push(OutputDef {
            name: format!("string.gauge_{gi}.strain"),
            unit: "-".into(),
            family: Family::Axial,
            displacement: strain,
            velocity: vec![],
        });
        out.push(OutputDef {
            name: format!("string.gauge_{gi}.stress"),
            unit: "Pa".into(),
            family: Family::Axial,
            displacement: stress,
            velocity: vec![],
        });
    }
    let bit = ax.bit_dof();
    let one = |name: &str, unit: &str, d: Vec<(usize, f64)>, v: Vec<(usize, f64)>| OutputDef {
        name: name.into(),
        unit: unit.into(),
        family: Family::Axial,
        displacement: d,
        velocity: v,
    };
    out.push(one(
        "string.bit.displacement",
        "m",
        vec![(bit, 1.0)],
        vec![],
    ));
    out.push(one("string.bit.velocity", "m/s", vec![], vec![(bit, 1.0)]));
    out.push(one(
        "string.bit.boundary_force",
        "N",
        vec![(bit, ax.k_boundary)],
        vec![(bit, ax.d_boundary)],
    ));
    out.push(one(
        "string.drill_end.displacement",
        "m",
        vec![(0, 1.0)],
        vec![],
    ));
    out.push(one(
        "string.drill_end.velocity",
        "m/s",
        vec![],
        vec![(0, 1.0)],
    ));
    out
}

#[cfg(test)]
mod tests {
    use super::super::{DrillStringModel, DrillStringParams};
    use super::*;

    /// The balance's stored energy is the energy terms' `kinetic + potential` to the bit, and
    /// the reduced coordinates summed column by column are the row-by-row sums
    /// `x_k = sum_i w_i Re(V_ki z_i)` to the bit (the same terms added in the same order), on
    /// a ringing string with the axial and lateral families moving and the roll family at
    /// rest (skipped).
    #[test]
    fn stored_energy_is_kinetic_plus_strain_energy_to_the_bit() {
        let model = DrillStringModel::new(&DrillStringParams::default()).unwrap();
        let s = &model.reduced;
        let mut st = s.zero_state();
        let inp = StringInputs {
            drill_axial_force_n: 2.0e5,
            bit_lateral_force_n: 1.0e3,
            ..Default::default()
        };
        for _ in 0..150 {
            s.step(&mut st, &inp);
        }
        assert!(!st.moving[2], "the roll family is at rest");
        for f in &s.families {
            let (q, qd) = f.coordinates(&st);
            let r = f.r();
            for k in 0..2 * r {
                let x: f64 = (0..f.m())
                    .map(|i| f.weight[i] * (f.v[(k, i)] * f.z(&st, i)).re)
                    .sum();
                let (got, x) = if k < r {
                    (q[k], x)
                } else {
                    (qd[k - r], x * f.w_s)
                };
                assert_eq!(
                    got.to_bits(),
                    x.to_bits(),
                    "reduced coordinate {k} of {:?}: {got:e} against the row sum {x:e} \
                     (tolerance: bit for bit)",
                    f.family
                );
            }
        }
        let e = s.energy(&st, &inp);
        let want = e.kinetic_j + e.potential_j;
        let got = s.stored_energy(&st);
        assert!(want > 1.0, "the blow stores energy ({want} J)");
        assert_eq!(
            got.to_bits(),
            want.to_bits(),
            "stored energy {got:e} J against kinetic + potential {want:e} J (bit for bit)"
        );
    }
}
