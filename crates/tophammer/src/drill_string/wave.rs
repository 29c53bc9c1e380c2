//! The wave string: the axial and torsional motion of the string as travelling waves in
//! uniform segments, stepped by the method of characteristics (docs/model/wave.md).
//!
//! # Theory
//!
//! In a uniform segment (area `A`, modulus `E`, density `rho`) the undamped rod equation
//! `rho A u_tt = (E A u_x)_x` has the general solution of two waves travelling at the bar
//! speed `c = sqrt(E/rho)` without change of shape. With the normal force `N` (tension
//! positive) and the particle velocity `v` (along +x, toward the bit):
//!
//! ```text
//! N = N+ + N-,   v = (N- - N+)/Z,   Z = E A / c = A sqrt(E rho)     (impedance)
//! N+(x + c s, t + s) = N+(x, t)      right-going (toward the bit)
//! N-(x - c s, t + s) = N-(x, t)      left-going (toward the drill end)
//! ```
//!
//! Only the ends and the junctions need equations: continuity of `N` and `v` at a junction
//! of impedances `Z1 | Z2`, with `a1` arriving from the left and `b2` from the right,
//!
//! ```text
//! a2 = 2 Z2/(Z1+Z2) a1 + (Z1-Z2)/(Z1+Z2) b2      (transmitted right, reflected right)
//! b1 = (Z2-Z1)/(Z1+Z2) a1 + 2 Z1/(Z1+Z2) b2      (reflected left, transmitted left)
//! ```
//!
//! the drill end under the force `F` (along +x: a push compresses), `N(0) = -F`:
//!
//! ```text
//! a_out = -F - b_in,   v_drill = (F + 2 b_in)/Z
//! ```
//!
//! and the bit end on the rock's spring and damper `(k, d)` with the extra bit force `F_x`
//! (along +x), `N(L) = F_x - k u_b - d v_b`, `v_b = u_b'`:
//!
//! ```text
//! u_b' = (F_x - 2 a_in - k u_b)/(Z + d)                                   (the local equation)
//! b_out = ((d - Z) a_in - Z k u_b + Z F_x)/(Z + d)
//! ```
//!
//! so a dashpot end reflects `R = (d - Z)/(d + Z)` (rigid: `+1`, free: `-1`).
//!
//! # Numerical form
//!
//! The time step `dt` is the string's; each segment is `n = round(L/(c dt))` steps long
//! (at least 1), so its length becomes `n c dt`: at most `c dt / 2` shorter or longer (2.6 mm
//! for steel at 1 us; the paper's rod 3.1 m becomes 3.0981 m, 599 steps, and the bit 0.15 m
//! 0.1500 m, 29 steps). The waves are stored as their values over each step (piecewise
//! constant in time, so in cells of `c dt` along the segment): a ring of `n + 1` values per
//! direction and segment, the value emitted over step `j` in slot `j mod (n + 1)`. Per step,
//! every segment end reads the wave that left the other end `n` steps before and writes the
//! one it emits: the step costs `O(segments)`, independent of the length.
//!
//! - An input held over a step (zero-order hold) is a piecewise-constant wave: drill end and
//!   junctions are algebraic and hence exact, step by step.
//! - The bit end: with the arriving wave and `F_x` constant over the step, the local equation
//!   is solved exactly (`lambda = k/(Z + d)`):
//!   ```text
//!   u_b[k+1] = u_b[k] + dt phi1(-lambda dt) r,        r = (F_x - 2 a_in - k u_b[k])/(Z + d)
//!   mean of u_b over the step = u_b[k] + dt phi2(-lambda dt) r
//!   ```
//!   and the emitted wave is `b_out` with the mean `u_b` (its mean over the step). The
//!   spring's displacement `u_b` is state.
//! - A gauge at `x` reads `N/(E A)` (strain) or `N/A` (stress), `N` the sum of the two waves
//!   interpolated linearly between the two nearest cell centres: a cell holds a wave's mean
//!   over a step, its value at the cell's centre to second order, so the gauge is second-order
//!   accurate in its position like the FE string's (which interpolates between element
//!   centres). Exact where the waves are constant over the two cells.
//!
//! Everything is linear in the state and the inputs, so states superpose
//! ([`WaveString::add_scaled`], aligning the rings by the step counts).
//!
//! Rayleigh damping (eq. 21) is the continuous rod's, applied by a recursive loss filter
//! ([`LossFilter`](super::wave_loss::LossFilter), `wave_loss.rs`) where a wave is read: at
//! each segment end over the segment's length, at a gauge over its distance from either end;
//! the cells hold the waves as they entered, each filter its own state. Undamped, the filters
//! are the identity.
//!
//! # Torsion
//!
//! The roll family (the FE string's) by the same method on its own grid (`wave_line.rs`): the
//! twisting moment `T` for `N`, the angular velocity for `v`, at the shear-wave speed
//! `c_s = sqrt(G/rho)` (3178 m/s for steel: the paper's rod 975 steps) with the impedance
//! `Z_T = G J / c_s = J sqrt(G rho)` (the segments' polar moments `J`), Rayleigh damping as
//! the axial (`rho J (phi_tt + alpha phi_t) = G J (phi_xx + beta phi_xxt)`), the drill end
//! fixed as in the FE string (its roll DOF, in the frame rotating with the drive):
//!
//! ```text
//! a_out = b_in,   T(0) = 2 b_in,   the drive's torque on the string -T(0)   (string.drill_end.torque)
//! ```
//!
//! and the bit end the axial law on the roll spring and damper `(k_R, d_R)` with the bit
//! torque `T_x` (`StringInputs::bit_roll_torque_n_m`). Outputs: `string.bit.roll_angle`,
//! `.roll_velocity`, `.roll_boundary_torque`, `string.drill_end.torque` and
//! `string.gauge_<i>.torque` (the elastic twisting moment). The torsional line is stepped
//! once a torque has loaded it (before, it is at rest: skipping it is exact; the coupled
//! drill never loads it). Lateral motion stays on the FE model.

use serde::{Deserialize, Serialize};

use super::model::{NoHeld, SpanVisitor, StringModel};
use super::params::{BoundaryParams, DrillStringParams};
use super::reduced::StringInputs;
pub use super::wave_line::WaveSegment;
use super::wave_line::{DrillEnd, EndState, Line, WaveFamily};
use crate::error::ModelError;

/// The axial line and the torsional line, in this order.
const AXIAL: usize = 0;
const ROLL: usize = 1;
const FAMILIES: [WaveFamily; 2] = [WaveFamily::Axial, WaveFamily::Torsion];

/// What an output reads, of line `l` (0 axial, 1 torsion).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Reading {
    /// The force (torque) at gauge `gauge`, times `scale`: the waves on its cells through its
    /// loss filters (right-going, left-going).
    Force {
        scale: f64,
        gauge: usize,
        l: usize,
    },
    BitDisplacement(usize),
    BitVelocity(usize),
    BoundaryForce(usize),
    DrillDisplacement,
    DrillVelocity,
    /// The torque the drive applies to the string at the fixed drill end, `-T(0)`.
    DrillTorque,
}

/// An output channel of the wave string.
#[derive(Debug, Clone, PartialEq)]
pub struct WaveOutput {
    /// Channel name (the FE model's standard names).
    pub name: String,
    /// Unit.
    pub unit: String,
    reading: Reading,
}

/// The state of the wave string: the waves in their rings, the filters' states, each line's
/// end values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WaveState {
    /// Number of steps taken; the time is `step * dt`.
    pub step: u64,
    /// Per line and segment: the right-going ring, then the left-going ring, of the wave
    /// forces \[N\] (torques \[N m\]).
    waves: Vec<f64>,
    /// The loss filters' states: per line, per segment its exit filters', then per gauge
    /// its two.
    filters: Vec<f64>,
    /// The axial and the torsional line's end values.
    ends: [EndState; 2],
    /// Whether a torque has loaded the torsional line: before, its waves and filters are
    /// zero and it is not stepped (the coupled drill never loads it).
    roll_loaded: bool,
}

/// The drill string as travelling waves in uniform segments (rod, bit): axial and torsional.
#[derive(Debug, Clone)]
pub struct WaveString {
    dt: f64,
    params: DrillStringParams,
    lines: [Line; 2],
    outputs: Vec<WaveOutput>,
    n_slots: usize,
    n_filter_slots: usize,
}

impl WaveString {
    /// The parameters the string was built from.
    pub fn params(&self) -> &DrillStringParams {
        &self.params
    }

    /// The wave string of `params`: its rod and bit (lengths rounded to whole steps of each
    /// family's wave speed), their Rayleigh damping as loss filters, its bit-rock boundary
    /// and gauges.
    pub fn new(params: &DrillStringParams) -> Result<Self, ModelError> {
        params.validate()?;
        let mut slots = (0, 0);
        let axial = Line::new(params, WaveFamily::Axial, &mut slots)?;
        let roll = Line::new(params, WaveFamily::Torsion, &mut slots)?;
        let mut model = Self {
            dt: params.time_step_s,
            params: params.clone(),
            lines: [axial, roll],
            outputs: Vec::new(),
            n_slots: slots.0,
            n_filter_slots: slots.1,
        };
        model.outputs = model.standard_outputs();
        Ok(model)
    }

    /// The axial segments on the grid, from the drill end.
    pub fn segments(&self) -> &[WaveSegment] {
        &self.lines[AXIAL].segments
    }

    /// The torsional segments on the grid (at the shear-wave speed), from the drill end.
    pub fn torsion_segments(&self) -> &[WaveSegment] {
        &self.lines[ROLL].segments
    }

    /// The output channels.
    pub fn outputs(&self) -> &[WaveOutput] {
        &self.outputs
    }

    /// The gauges' strain, stress and torque, bit and drill-end motion, the boundary force
    /// (the FE model's standard outputs, by the same names), and the torsional ends.
    fn standard_outputs(&self) -> Vec<WaveOutput> {
        let one = |name: String, unit: &str, reading| WaveOutput {
            name,
            unit: unit.into(),
            reading,
        };
        let mut out = Vec::new();
        for (gi, g) in self.lines[AXIAL].gauges.iter().enumerate() {
            let s = &self.lines[AXIAL].segments[g.segment()];
            for (q, unit, scale) in [
                ("strain", "-", 1.0 / s.stiffness),
                ("stress", "Pa", 1.0 / s.section),
            ] {
                let reading = Reading::Force {
                    scale,
                    gauge: gi,
                    l: AXIAL,
                };
                out.push(one(format!("string.gauge_{gi}.{q}"), unit, reading));
            }
        }
        let fixed = [
            (
                "string.bit.displacement",
                "m",
                Reading::BitDisplacement(AXIAL),
            ),
            ("string.bit.velocity", "m/s", Reading::BitVelocity(AXIAL)),
            (
                "string.bit.boundary_force",
                "N",
                Reading::BoundaryForce(AXIAL),
            ),
            (
                "string.drill_end.displacement",
                "m",
                Reading::DrillDisplacement,
            ),
            ("string.drill_end.velocity", "m/s", Reading::DrillVelocity),
            (
                "string.bit.roll_angle",
                "rad",
                Reading::BitDisplacement(ROLL),
            ),
            (
                "string.bit.roll_velocity",
                "rad/s",
                Reading::BitVelocity(ROLL),
            ),
            (
                "string.bit.roll_boundary_torque",
                "N m",
                Reading::BoundaryForce(ROLL),
            ),
            ("string.drill_end.torque", "N m", Reading::DrillTorque),
        ];
        out.extend(fixed.map(|(n, u, r)| one(n.into(), u, r)));
        for gi in 0..self.lines[ROLL].gauges.len() {
            let reading = Reading::Force {
                scale: 1.0,
                gauge: gi,
                l: ROLL,
            };
            out.push(one(format!("string.gauge_{gi}.torque"), "N m", reading));
        }
        out
    }

    /// The time step \[s\].
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The string at rest at step 0.
    pub fn zero_state(&self) -> WaveState {
        WaveState {
            step: 0,
            waves: vec![0.0; self.n_slots],
            filters: vec![0.0; self.n_filter_slots],
            ends: [EndState::default(); 2],
            roll_loaded: false,
        }
    }

    /// Simulated time of a state \[s\].
    pub fn time(&self, state: &WaveState) -> f64 {
        state.step as f64 * self.dt
    }

    /// Index of an output by name.
    pub fn output_index(&self, name: &str) -> Option<usize> {
        self.outputs.iter().position(|o| o.name == name)
    }

    /// Output `i` of `state` with the inputs of its last step.
    #[inline]
    pub fn output(&self, state: &WaveState, inputs: &StringInputs, i: usize) -> f64 {
        let fx = [inputs.bit_axial_force_n, inputs.bit_roll_torque_n_m];
        let v = |l: usize| self.lines[l].bit_velocity(&state.ends[l], fx[l]);
        match self.outputs[i].reading {
            Reading::Force { scale, gauge, l } => {
                let (k, w, f) = (state.step, &state.waves, &state.filters);
                scale * self.lines[l].gauge_force(gauge, k, w, f)
            }
            Reading::BitDisplacement(l) => state.ends[l].u_bit,
            Reading::BitVelocity(l) => v(l),
            Reading::BoundaryForce(l) => {
                let b = &self.lines[l].bit;
                b.k * state.ends[l].u_bit + b.d * v(l)
            }
            Reading::DrillDisplacement => state.ends[AXIAL].u_drill,
            Reading::DrillVelocity => {
                let z = self.lines[AXIAL].segments[0].impedance;
                (inputs.drill_axial_force_n + 2.0 * state.ends[AXIAL].arrived[1]) / z
            }
            Reading::DrillTorque => -2.0 * state.ends[ROLL].arrived[1],
        }
    }

    /// Every output into `out`. Allocation-free.
    pub fn outputs_into(&self, state: &WaveState, inputs: &StringInputs, out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate().take(self.outputs.len()) {
            *o = self.output(state, inputs, i);
        }
    }

    /// One step with `inputs` held over it: every segment end of each line reads the wave
    /// arriving there and writes the wave it emits (the torsional line once a torque has
    /// loaded it). Allocation-free; `O(segments)`.
    #[inline]
    pub fn step(&self, state: &mut WaveState, inputs: &StringInputs) {
        let at = (state.step, self.dt);
        let bufs = (&mut state.waves[..], &mut state.filters[..]);
        let [axial, roll] = &mut state.ends;
        let f = inputs.drill_axial_force_n;
        self.lines[AXIAL].step(
            at,
            bufs,
            axial,
            DrillEnd::Force(f),
            inputs.bit_axial_force_n,
        );
        let t = inputs.bit_roll_torque_n_m;
        if state.roll_loaded || t != 0.0 {
            state.roll_loaded = true;
            let bufs = (&mut state.waves[..], &mut state.filters[..]);
            self.lines[ROLL].step(at, bufs, roll, DrillEnd::Fixed, t);
        }
        state.step += 1;
    }

    /// `state += delta * other`, `other` aligned by its age (the system is time-invariant:
    /// the response `other` started `other.step` steps ago). `O(cells)`.
    pub fn add_scaled(&self, state: &mut WaveState, other: &WaveState, delta: f64) {
        for line in &self.lines {
            let k = (state.step, other.step);
            line.add_scaled(&mut state.waves, k, &other.waves, delta);
        }
        for (a, b) in state.ends.iter_mut().zip(&other.ends) {
            a.u_bit += delta * b.u_bit;
            a.u_drill += delta * b.u_drill;
            for (x, y) in a.arrived.iter_mut().zip(b.arrived) {
                *x += delta * y;
            }
        }
        for (a, b) in state.filters.iter_mut().zip(&other.filters) {
            *a += delta * b;
        }
        state.roll_loaded |= other.roll_loaded;
    }

    /// The energy the string holds \[J\], the rock springs' (axial and roll) included: per
    /// line, direction and segment the waves in the cells not yet fed to the exit filter,
    /// `x^2 dt/Z` each (a cell's kinetic plus strain energy is `(a^2 + b^2) dt/Z`), and what
    /// the filter holds, `s^T P s dt/Z` (docs/model/wave.md, "Energy"). Undamped, the waves
    /// in every cell. `O(cells)`: for balances at coarse intervals.
    pub fn stored_energy_j(&self, state: &WaveState) -> f64 {
        let bufs = (&state.waves[..], &state.filters[..]);
        (0..2)
            .map(|l| self.lines[l].stored_energy_j(state.step, bufs, &state.ends[l], self.dt))
            .sum()
    }

    /// The boundary values this model was built with.
    pub fn boundary(&self) -> &BoundaryParams {
        &self.params.boundary
    }

    /// The same string on another boundary (only the bit ends' coefficients change).
    pub fn with_boundary(&self, boundary: &BoundaryParams) -> Result<Self, ModelError> {
        let mut params = self.params.clone();
        params.boundary = *boundary;
        params.validate()?;
        let mut out = self.clone();
        for (l, family) in FAMILIES.into_iter().enumerate() {
            out.lines[l] = self.lines[l].with_boundary(&params, family);
        }
        out.params = params;
        Ok(out)
    }
}

impl StringModel for WaveString {
    type State = WaveState;
    type Held = NoHeld;

    fn continuous_waves(&self) -> bool {
        true
    }

    fn dt(&self) -> f64 {
        self.dt
    }
    fn zero_state(&self) -> WaveState {
        WaveString::zero_state(self)
    }
    fn steps_taken(state: &WaveState) -> u64 {
        state.step
    }
    fn output_index(&self, name: &str) -> Option<usize> {
        WaveString::output_index(self, name)
    }
    #[inline]
    fn output(&self, state: &WaveState, inputs: &StringInputs, i: usize) -> f64 {
        WaveString::output(self, state, inputs, i)
    }
    #[inline]
    fn outputs_of(
        &self,
        state: &WaveState,
        inputs: &StringInputs,
        rows: &[usize],
        out: &mut [f64],
    ) {
        for (o, &i) in out.iter_mut().zip(rows) {
            *o = WaveString::output(self, state, inputs, i);
        }
    }
    #[inline]
    fn step(&self, state: &mut WaveState, inputs: &StringInputs) {
        WaveString::step(self, state, inputs)
    }
    fn add_scaled(&self, state: &mut WaveState, other: &WaveState, delta: f64) {
        WaveString::add_scaled(self, state, other, delta)
    }
    /// The rock's work over the step, exact for the wave string: the bit velocity jumps at
    /// each step's start (the arriving wave is held over a step), then decays as
    /// `e^(-lambda t)` (`lambda = k/(Z + d)`) while `u_b` follows, so with `v` its value at
    /// the step's end, the force `f` there and the model's `k`, `d` within the step (the rest
    /// of the rock force is the bit force held over the step):
    /// ```text
    /// du = v dt g1,  int v^2 = v^2 dt g2,   g1 = (e^(lambda dt) - 1)/(lambda dt),  g2 = (e^(2 lambda dt) - 1)/(2 lambda dt)
    /// W = f du - k du^2/2 + d v^2 dt (g2 - g1)         (= k (u1^2 - u0^2)/2 + d int v^2 on the linear law)
    /// ```
    /// The trapezoid would lag half a step (`P dt/2`, 0.02 J at a blow's peak) and add
    /// `k dt/(2 d)` of the damper's work (3e-5 on Table I's boundary).
    #[inline]
    fn rock_work_step(&self, f: f64, v: f64, _p_last: f64) -> (f64, f64) {
        let b = &self.lines[AXIAL].bit;
        let du = v * self.dt * b.mean_v_gain;
        let w = f * du - 0.5 * b.k * du * du + b.d * v * v * self.dt * b.work_v2_gain;
        (w, f * v)
    }
    fn stored_energy_j(&self, state: &WaveState, _inputs: &StringInputs) -> Option<f64> {
        Some(WaveString::stored_energy_j(self, state))
    }
    fn boundary(&self) -> &BoundaryParams {
        WaveString::boundary(self)
    }
    fn with_boundary(&self, boundary: &BoundaryParams) -> Result<Self, ModelError> {
        WaveString::with_boundary(self, boundary)
    }
    fn transfer_state(&self, _from: &Self, state: &WaveState) -> WaveState {
        // the same grid: the waves and the end displacements carry over as they are
        state.clone()
    }
    fn held_steps(&self, _rows: &[usize], _n: usize, _every_step: bool) -> Option<NoHeld> {
        None
    }
    fn quiet_span_max(&self, held: &NoHeld, _: &WaveState, _: &StringInputs) -> usize {
        match *held {}
    }
    fn quiet_span<V: SpanVisitor>(
        &self,
        held: &mut NoHeld,
        _: &mut WaveState,
        _: usize,
        _: &StringInputs,
        _: Option<f64>,
        _: &mut V,
    ) -> Result<f64, V::Error> {
        match *held {}
    }
}
