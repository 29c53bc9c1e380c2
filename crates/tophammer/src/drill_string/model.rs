//! The string-model seam: what the coupled drill needs of a drill-string model.
//!
//! [`StringModel`] is implemented by the reduced modal model ([`ReducedString`], the default:
//! complex-diagonal steps, SIMD lanes and the held-step tables of quiet spans behind it) and
//! by the dense baseline ([`DenseReducedString`], `x <- Phi x + Gamma u`), so the coupled drill
//! ([`crate::simulator::Drill`]) runs on either with static dispatch. A model is immutable
//! once built; its state (`StringModel::State`) is separate, `Clone` and serialisable.

use serde::de::DeserializeOwned;
use serde::Serialize;

use super::dense::{DenseReducedString, DenseState};
use super::params::BoundaryParams;
use super::reduced::{HeldSteps, ReducedString, StringInputs, StringState};
use crate::error::ModelError;

/// What a quiet span (held inputs, a bit force that may vary per step) reports to the coupled
/// loop, step by step ([`StringModel::quiet_span`]).
pub trait SpanVisitor {
    /// The error that stops the span.
    type Error;
    /// After step `k` (1-based) of the span, which ends at string step `step` (the state's
    /// step count after it), with the bit's displacement and velocity `uv` there: returns the
    /// bit-end force over the next step \[N\] (ignored on the model's own rock) and whether the
    /// recorded rows of this step are wanted (then [`SpanVisitor::row_buffer`] is filled and
    /// [`SpanVisitor::rows_done`] called).
    fn step(&mut self, k: usize, step: u64, uv: (f64, f64)) -> Result<(f64, bool), Self::Error>;
    /// Where the recorded rows go (at least as long as the rows of the held tables).
    fn row_buffer(&mut self) -> &mut [f64];
    /// The recorded rows of step `k` are in the row buffer.
    fn rows_done(&mut self, k: usize) -> Result<(), Self::Error>;
    /// Whether the recorded rows are wanted after every step of the span that starts at
    /// string step `step0` (the default). If not, [`SpanVisitor::step`] says which steps want
    /// them, and after the span's steps [`SpanVisitor::rows_bounded`] is offered bounds of the
    /// rows over the whole span.
    fn rows_every_step(&mut self, _step0: u64) -> bool {
        true
    }
    /// Bounds `(c, rad)` of the first two recorded rows (fewer if there are fewer) over the
    /// span's steps (every value within `rad` of `c`): returns
    /// whether the rows of every step must still be seen (then [`SpanVisitor::rows_checked`]
    /// is called for each). The default: they must.
    fn rows_bounded(&mut self, _bounds: &[(f64, f64)]) -> bool {
        true
    }
    /// The recorded rows of step `k` (ending at string step `step`) are in the row buffer, to
    /// be checked, not recorded (a span whose bounds did not clear it).
    fn rows_checked(&mut self, _k: usize, _step: u64) -> Result<(), Self::Error> {
        Ok(())
    }
}

/// A drill-string model the coupled drill can step: outputs by index, exact steps with held
/// inputs, re-projection for a new bit-rock boundary, and (optionally) quiet spans evaluated
/// without stepping every step.
pub trait StringModel: Clone + Send + Sync + Sized + 'static {
    /// The model's state.
    type State: Clone + std::fmt::Debug + PartialEq + Serialize + DeserializeOwned + Send;
    /// Tables and buffers for quiet spans (scratch, rebuilt with the model).
    type Held: Send;

    /// The time step \[s\].
    fn dt(&self) -> f64;
    /// The string at rest, unloaded, at step 0.
    fn zero_state(&self) -> Self::State;
    /// Steps taken by `state`; its time is that times [`StringModel::dt`].
    fn steps_taken(state: &Self::State) -> u64;
    /// Index of an output by name (`string.gauge_0.strain`, `string.bit.velocity`, ...).
    fn output_index(&self, name: &str) -> Option<usize>;
    /// Output `i` of `state` with the inputs of its last step.
    fn output(&self, state: &Self::State, inputs: &StringInputs, i: usize) -> f64;
    /// Outputs `rows` into `out`. Allocation-free.
    fn outputs_of(
        &self,
        state: &Self::State,
        inputs: &StringInputs,
        rows: &[usize],
        out: &mut [f64],
    );
    /// One step with `inputs` held over it. Allocation-free.
    fn step(&self, state: &mut Self::State, inputs: &StringInputs);
    /// A step, then outputs `rows` of the new state. Allocation-free.
    fn step_observe(
        &self,
        state: &mut Self::State,
        inputs: &StringInputs,
        rows: &[usize],
        out: &mut [f64],
    ) {
        self.step(state, inputs);
        self.outputs_of(state, inputs, rows, out);
    }
    /// `state += delta * other` (superposition of a linear response). Allocation-free.
    fn add_scaled(&self, state: &mut Self::State, other: &Self::State, delta: f64);
    /// The string's kinetic and strain energy (with the built-in boundary spring) \[J\], or
    /// `None` if the model does not compute it (the run's energy balance is then not checked).
    /// May allocate: for balances at coarse intervals, not the inner step.
    fn stored_energy_j(&self, _state: &Self::State, _inputs: &StringInputs) -> Option<f64> {
        None
    }
    /// Whether the axial waves are the continuous rod's (no mesh dispersion: the wave
    /// string's). The per-blow wave analysis then removes a gauge's drill-end echo
    /// (`stress_wave.rs`); on a mesh the echo is not the inverted copy that assumes. False by
    /// default.
    fn continuous_waves(&self) -> bool {
        false
    }
    /// The rock's work over the last step \[J\] from the rock force `f` \[N\] and the bit
    /// velocity `v` \[m/s\] at its end and the power `p_last` \[W\] at its start, and the
    /// power to pass as `p_last` to the next step. The default is the trapezoid, second order
    /// for a bit velocity continuous in time (the FE string's).
    #[inline]
    fn rock_work_step(&self, f: f64, v: f64, p_last: f64) -> (f64, f64) {
        let p = f * v;
        (0.5 * (p + p_last) * self.dt(), p)
    }
    /// The bit-rock boundary built into the model.
    fn boundary(&self) -> &BoundaryParams;
    /// The same model with another boundary (the kept mode shapes projected anew).
    fn with_boundary(&self, boundary: &BoundaryParams) -> Result<Self, ModelError>;
    /// A state of `from` (the same kept shapes) carried over: displacements and velocities
    /// continuous.
    fn transfer_state(&self, from: &Self, state: &Self::State) -> Self::State;
    /// Tables for quiet spans of up to `n` steps, for outputs `rows` (the bit's displacement
    /// and velocity first, then the recorded rows); `every_step` says whether the recorded
    /// rows are wanted at every step. `None`: the model steps every step.
    fn held_steps(&self, rows: &[usize], n: usize, every_step: bool) -> Option<Self::Held>;
    /// The longest quiet span the tables can take from `state` with `inputs` held (0 if
    /// none).
    fn quiet_span_max(
        &self,
        held: &Self::Held,
        state: &Self::State,
        inputs: &StringInputs,
    ) -> usize;
    /// Advances `state` by `m` quiet steps (`2 <= m <=` [`StringModel::quiet_span_max`]) with
    /// `inputs` held and the bit-end force `bit0` over the first step, then what `visitor`
    /// returns (`None`: no bit force, the model's own rock); returns the bit force of the
    /// last step.
    fn quiet_span<V: SpanVisitor>(
        &self,
        held: &mut Self::Held,
        state: &mut Self::State,
        m: usize,
        inputs: &StringInputs,
        bit0: Option<f64>,
        visitor: &mut V,
    ) -> Result<f64, V::Error>;
}

/// The modal model's quiet-span scratch: the held-step tables and the span's buffers.
#[derive(Debug)]
pub struct ModalHeld {
    tables: HeldSteps,
    /// Rows evaluated in the span's one pass over the states: the bit's motion, and every row
    /// when every step is recorded.
    span_rows: usize,
    dynamic: Vec<f64>,
    bits: Vec<f64>,
    /// The bounds of the first recorded rows over a span.
    bounds: [(f64, f64); 2],
}

impl StringModel for ReducedString {
    type State = StringState;
    type Held = ModalHeld;

    fn dt(&self) -> f64 {
        ReducedString::dt(self)
    }
    fn zero_state(&self) -> StringState {
        ReducedString::zero_state(self)
    }
    fn steps_taken(state: &StringState) -> u64 {
        state.step
    }
    fn output_index(&self, name: &str) -> Option<usize> {
        ReducedString::output_index(self, name)
    }
    #[inline]
    fn output(&self, state: &StringState, inputs: &StringInputs, i: usize) -> f64 {
        ReducedString::output(self, state, inputs, i)
    }
    #[inline]
    fn outputs_of(
        &self,
        state: &StringState,
        inputs: &StringInputs,
        rows: &[usize],
        out: &mut [f64],
    ) {
        ReducedString::outputs_of(self, state, inputs, rows, out)
    }
    #[inline]
    fn step(&self, state: &mut StringState, inputs: &StringInputs) {
        ReducedString::step(self, state, inputs)
    }
    #[inline]
    fn step_observe(
        &self,
        state: &mut StringState,
        inputs: &StringInputs,
        rows: &[usize],
        out: &mut [f64],
    ) {
        ReducedString::step_observe(self, state, inputs, rows, out)
    }
    #[inline]
    fn add_scaled(&self, state: &mut StringState, other: &StringState, delta: f64) {
        ReducedString::add_scaled(self, state, other, delta)
    }
    fn stored_energy_j(&self, state: &StringState, _inputs: &StringInputs) -> Option<f64> {
        Some(ReducedString::stored_energy(self, state))
    }
    fn boundary(&self) -> &BoundaryParams {
        ReducedString::boundary(self)
    }
    fn with_boundary(&self, boundary: &BoundaryParams) -> Result<Self, ModelError> {
        ReducedString::with_boundary(self, boundary)
    }
    fn transfer_state(&self, from: &Self, state: &StringState) -> StringState {
        ReducedString::transfer_state(self, from, state)
    }
    fn held_steps(&self, rows: &[usize], n: usize, every_step: bool) -> Option<ModalHeld> {
        if n < 2 {
            return None;
        }
        let span_rows = if every_step && rows.len() <= 8 {
            rows.len()
        } else {
            2
        };
        Some(ModalHeld {
            tables: ReducedString::held_steps(self, rows, n),
            span_rows,
            dynamic: vec![0.0; n * span_rows],
            bits: vec![0.0; n],
            bounds: [(0.0, 0.0); 2],
        })
    }
    fn quiet_span_max(
        &self,
        held: &ModalHeld,
        state: &StringState,
        inputs: &StringInputs,
    ) -> usize {
        if held.tables.applies(self, state, inputs) {
            held.tables.max_steps()
        } else {
            0
        }
    }
    #[inline]
    fn quiet_span<V: SpanVisitor>(
        &self,
        held: &mut ModalHeld,
        state: &mut StringState,
        m: usize,
        inputs: &StringInputs,
        bit0: Option<f64>,
        visitor: &mut V,
    ) -> Result<f64, V::Error> {
        let h = &held.tables;
        let step0 = state.step;
        let every = visitor.rows_every_step(step0);
        let nr = if every { held.span_rows } else { 2 };
        let model_rock = bit0.is_none();
        let bits = &mut held.bits[..m];
        bits[0] = bit0.unwrap_or(0.0);
        // the bit's motion after each step (and every row, if wanted at every step): modal
        // parts in one pass
        let dynamic = &mut held.dynamic[..m * nr];
        h.span_dynamic(self, state, nr, dynamic);
        let n_rec = h.rows().len() - 2;
        for k in 1..=m {
            let b: &[f64] = if model_rock { &[] } else { &bits[..k] };
            let d = &dynamic[(k - 1) * nr..k * nr];
            let uv = h.complete2(self, k, [d[0], d[1]], inputs, b);
            let (next, wanted) = visitor.step(k, step0 + k as u64, (uv[0], uv[1]))?;
            if wanted {
                let out = &mut visitor.row_buffer()[..n_rec];
                if nr == 2 + n_rec {
                    h.span_complete(self, k, d, inputs, b, out);
                } else {
                    h.outputs_after(self, state, k, inputs, b, 2..2 + n_rec, out);
                }
                visitor.rows_done(k)?;
            }
            // the bit force of the next step: the remainder at this one's end
            if k < m && !model_rock {
                bits[k] = next;
            }
        }
        let b: &[f64] = if model_rock { &[] } else { &bits[..m] };
        if !every && n_rec > 0 {
            let bounds = &mut held.bounds[..n_rec.min(2)];
            check_rows(self, h, bounds, state, m, inputs, b, visitor)?;
        }
        h.advance(self, state, m, inputs, b);
        Ok(if model_rock { 0.0 } else { b[m - 1] })
    }
}

/// The recorded rows of a span of `m` steps from `state` that were not evaluated at every
/// step: the bounds of the first ones over the span offered to `visitor`, and the rows of
/// every step evaluated and checked if it wants them ([`SpanVisitor::rows_bounded`]).
// the tables and their scratch, the span and the visitor: each is needed
#[allow(clippy::too_many_arguments)]
fn check_rows<V: SpanVisitor>(
    string: &ReducedString,
    h: &HeldSteps,
    bounds: &mut [(f64, f64)],
    state: &StringState,
    m: usize,
    inputs: &StringInputs,
    bit: &[f64],
    visitor: &mut V,
) -> Result<(), V::Error> {
    let recorded = 2..h.rows().len();
    let first = 2..2 + bounds.len();
    let bounded = h.span_bounds(string, state, m, inputs, bit, first, bounds);
    if bounded && !visitor.rows_bounded(bounds) {
        return Ok(());
    }
    for k in 1..=m {
        let bk = if bit.is_empty() { bit } else { &bit[..k] };
        let out = &mut visitor.row_buffer()[..recorded.len()];
        h.outputs_after(string, state, k, inputs, bk, recorded.clone(), out);
        visitor.rows_checked(k, state.step + k as u64)?;
    }
    Ok(())
}

/// The dense baseline steps every step (no quiet-span tables).
#[derive(Debug)]
pub enum NoHeld {}

impl StringModel for DenseReducedString {
    type State = DenseState;
    type Held = NoHeld;

    fn dt(&self) -> f64 {
        DenseReducedString::dt(self)
    }
    fn zero_state(&self) -> DenseState {
        DenseReducedString::zero_state(self)
    }
    fn steps_taken(state: &DenseState) -> u64 {
        state.step
    }
    fn output_index(&self, name: &str) -> Option<usize> {
        DenseReducedString::output_index(self, name)
    }
    fn output(&self, state: &DenseState, inputs: &StringInputs, i: usize) -> f64 {
        DenseReducedString::output(self, state, inputs, i)
    }
    fn outputs_of(
        &self,
        state: &DenseState,
        inputs: &StringInputs,
        rows: &[usize],
        out: &mut [f64],
    ) {
        for (o, &i) in out.iter_mut().zip(rows) {
            *o = DenseReducedString::output(self, state, inputs, i);
        }
    }
    fn step(&self, state: &mut DenseState, inputs: &StringInputs) {
        DenseReducedString::step(self, state, inputs)
    }
    fn add_scaled(&self, state: &mut DenseState, other: &DenseState, delta: f64) {
        for (x, y) in state.x.iter_mut().zip(&other.x) {
            *x += y * delta;
        }
    }
    fn boundary(&self) -> &BoundaryParams {
        DenseReducedString::boundary(self)
    }
    fn with_boundary(&self, boundary: &BoundaryParams) -> Result<Self, ModelError> {
        DenseReducedString::with_boundary(self, boundary)
    }
    fn transfer_state(&self, from: &Self, state: &DenseState) -> DenseState {
        DenseReducedString::transfer_state(self, from, state)
    }
    fn held_steps(&self, _rows: &[usize], _n: usize, _every_step: bool) -> Option<NoHeld> {
        None
    }
    fn quiet_span_max(&self, held: &NoHeld, _: &DenseState, _: &StringInputs) -> usize {
        match *held {}
    }
    fn quiet_span<V: SpanVisitor>(
        &self,
        held: &mut NoHeld,
        _: &mut DenseState,
        _: usize,
        _: &StringInputs,
        _: Option<f64>,
        _: &mut V,
    ) -> Result<f64, V::Error> {
        match *held {}
    }
}
