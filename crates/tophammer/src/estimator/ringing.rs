//! The predicted ringing of earlier blows, subtracted from each blow's record.
//!
//! The fits assume the string at rest when a blow's record starts; in a run of blows the
//! lightly damped string still rings from the earlier ones (tens of percent of the incident
//! peak after 16 ms on Table I's string and boundary). The estimator keeps its own string
//! model driven by the forces it has reconstructed, and subtracts what that model predicts:
//!
//! ```text
//! state z at stream sample a (the model at the boundary (k_r, d_r))
//! record of a blow at s0:  z jumps freely (zero input) to s0 - n_q  (HeldSteps, O(modes) a jump)
//!                          eps_ring[n], n in [s0 - n_q, s0 + n_rec): the free response
//!                          eps <- eps - eps_ring over the quiet part and the record; new baseline
//! after the fit:           z from s0 stepped n_rec steps with F^ (zero after n_W): a = s0 + n_rec
//! boundary:                (k_r, d_r) follow the tracked boundary, re-projected when either moves by
//!                          more than the rebuild fraction (the state carries over: same mode shapes)
//! ```
//!
//! Where it fails: the model's drill end is free between blows, a real one meets the shank,
//! piston and feed, whose forces after the force window are not reconstructed; the prediction
//! carries the errors of every earlier `F^` and of the tracked boundary, decaying with the
//! string's damping.

use std::sync::Arc;

use crate::drill_string::{BoundaryParams, HeldSteps, ReducedString, StringInputs, StringState};
use crate::error::ModelError;

/// The estimator's model of the ringing string.
#[derive(Debug, Clone)]
pub struct Ringing {
    model: ReducedString,
    held: Arc<HeldSteps>,
    gauge: usize,
    state: StringState,
    saved: StringState,
    /// Stream index the state is at.
    at: u64,
    quiet: usize,
    /// The predicted ringing over the last quiet part and record.
    pub predicted: Vec<f64>,
    rebuild_rel: f64,
}

impl Ringing {
    /// A string at rest: `model` (axial family, the gauge's sampling period), `gauge` its
    /// strain row, `quiet` and `record` the sample counts of [`super::BlowFinder`].
    pub fn new(
        model: &ReducedString,
        gauge: usize,
        quiet: usize,
        record: usize,
        rebuild_rel: f64,
    ) -> Self {
        Self {
            held: Arc::new(model.held_steps(&[gauge], record)),
            model: model.clone(),
            gauge,
            state: model.zero_state(),
            saved: model.zero_state(),
            at: 0,
            quiet,
            predicted: vec![0.0; quiet + record],
            rebuild_rel,
        }
    }

    /// Predicts the ringing over `[s0 - n_q, s0 + n_rec)` into [`Ringing::predicted`].
    /// Allocation-free.
    pub fn predict(&mut self, s0: u64) {
        let zero = StringInputs::default();
        let from = s0.saturating_sub(self.quiet as u64).max(self.at);
        while self.at < from {
            let k = ((from - self.at) as usize).min(self.held.max_steps());
            self.held
                .advance(&self.model, &mut self.state, k, &zero, &[]);
            self.at += k as u64;
        }
        let first = s0 as i64 - self.quiet as i64;
        for (n, p) in self.predicted.iter_mut().enumerate() {
            let t = first + n as i64;
            if t == s0 as i64 {
                self.saved.clone_from(&self.state);
            }
            if t < self.at as i64 {
                *p = 0.0; // before the model's time: at rest (the stream's start)
                continue;
            }
            *p = self.model.output(&self.state, &zero, self.gauge);
            self.model.step(&mut self.state, &zero);
            self.at += 1;
        }
    }

    /// Adds the blow whose record started at `s0` with the reconstructed drill-end force
    /// `force` (over the first `force.len()` steps): the state from `s0` stepped over the
    /// record. Call after [`Ringing::predict`] of the same `s0`. Allocation-free.
    pub fn add_blow(&mut self, s0: u64, force: &[f64]) {
        self.state.clone_from(&self.saved);
        let n = self.predicted.len() - self.quiet;
        let forced = force.len().min(n);
        for &f in &force[..forced] {
            let u = StringInputs {
                drill_axial_force_n: f,
                ..Default::default()
            };
            self.model.step(&mut self.state, &u);
        }
        // the rest of the record without input: one jump
        if n > forced {
            let zero = StringInputs::default();
            self.held
                .advance(&self.model, &mut self.state, n - forced, &zero, &[]);
        }
        self.at = s0 + n as u64;
    }

    /// Follows the boundary `(k, d)`: re-projects the model when `k` or `d` moved by more than
    /// the rebuild fraction from the model's (allocates then). Between [`Ringing::predict`]
    /// and [`Ringing::add_blow`], so the blow itself is stepped on the new model.
    pub fn follow(&mut self, k: f64, d: f64) -> Result<(), ModelError> {
        let b = *self.model.boundary();
        let moved = |a: f64, m: f64| (a / m).ln().abs() > self.rebuild_rel.ln_1p();
        if !(moved(k, b.k_axial_n_per_m) || moved(d, b.d_axial_n_s_per_m)) {
            return Ok(());
        }
        let nb = BoundaryParams {
            k_axial_n_per_m: k,
            d_axial_n_s_per_m: d,
            ..b
        };
        let model = self.model.with_boundary(&nb)?;
        self.state = model.transfer_state(&self.model, &self.state);
        self.saved = model.transfer_state(&self.model, &self.saved);
        self.held = Arc::new(model.held_steps(&[self.gauge], self.held.max_steps()));
        self.model = model;
        Ok(())
    }
}
