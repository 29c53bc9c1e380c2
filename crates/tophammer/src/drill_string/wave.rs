//! The wave string: the axial motion of the string as travelling waves in uniform segments,
//! stepped by the method of characteristics (docs/model/wave.md).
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
//! ([`LossFilter`], `wave_loss.rs`) where a wave is read: at each segment end over the
//! segment's length, at a gauge over its distance from either end; the cells hold the waves
//! as they entered, each filter its own state. Undamped, the filters are the identity. The
//! torsional family is not modelled (docs/model/wave.md).

use serde::{Deserialize, Serialize};

use super::model::{NoHeld, SpanVisitor, StringModel};
use super::params::{BoundaryParams, DrillStringParams, RayleighParams, SegmentParams};
use super::reduced::StringInputs;
use super::wave_loss::{LossFilter, LossKernel};
use crate::error::ModelError;

/// One uniform segment on the grid: its transit in steps and its wave constants.
#[derive(Debug, Clone, PartialEq)]
pub struct WaveSegment {
    /// n: transit time in steps (the rounded length over `c dt`).
    pub steps: usize,
    /// Z: impedance `E A / c` \[N s/m\].
    pub impedance: f64,
    /// E A \[N\].
    pub axial_stiffness: f64,
    /// A \[m^2\].
    pub area: f64,
    /// The length on the grid, `n c dt` \[m\].
    pub grid_length: f64,
    /// The length given \[m\].
    pub length: f64,
    /// The loss filter over the segment's length (Rayleigh damping; the identity without).
    pub exit: LossFilter,
    /// First slot of the right-going ring in the state (the left-going ring follows).
    offset: usize,
    /// First slots of the exit filter's states for the right-going and left-going wave.
    exit_state: [usize; 2],
}

impl WaveSegment {
    fn new(p: &SegmentParams, r: &RayleighParams, dt: f64) -> Result<Self, ModelError> {
        let c = p.wave_speed();
        let steps = ((p.length_m / (c * dt)).round() as usize).max(1);
        let grid_length = steps as f64 * c * dt;
        let kernel = LossKernel::fit(
            r.alpha_per_s,
            r.beta_s,
            c,
            (grid_length, false),
            dt,
            steps - 1,
        );
        Ok(Self {
            steps,
            impedance: p.impedance(),
            axial_stiffness: p.youngs_modulus_pa * p.area_m2,
            area: p.area_m2,
            grid_length,
            length: p.length_m,
            exit: LossFilter::fit(&kernel, dt)?,
            offset: 0,
            exit_state: [0; 2],
        })
    }
    /// Length of each ring: the transit and one (every age read is below the transit).
    fn ring(&self) -> usize {
        self.steps + 1
    }
    /// Slot of the right-going wave of age `age` (emitted `age` steps before step `k`).
    #[inline]
    fn right(&self, k: u64, age: usize) -> usize {
        self.offset + slot(k, age, self.ring())
    }
    /// Slot of the left-going wave of age `age`.
    #[inline]
    fn left(&self, k: u64, age: usize) -> usize {
        self.offset + self.ring() + slot(k, age, self.ring())
    }
    /// The wave of direction `dir` (0: right-going, 1: left-going) of age `age` at step `k`.
    #[inline]
    fn read(&self, w: &[f64], k: u64, dir: usize, age: usize) -> f64 {
        w[self.offset + dir * self.ring() + slot(k, age, self.ring())]
    }
    /// The wave of direction `dir` arriving at its exit in step `k` (emitted `n - 1` steps
    /// before the step started) through the exit filter, whose state `f` advances.
    #[inline]
    fn arrive(&self, w: &[f64], f: &mut [f64], k: u64, dir: usize) -> f64 {
        let z = self.read(
            w,
            k,
            dir,
            (self.steps as isize - 1 + self.exit.first) as usize,
        );
        let n = self.exit.state_len();
        let s = &mut f[self.exit_state[dir]..self.exit_state[dir] + n];
        let y = self.exit.output(z, s);
        self.exit.advance(z, s);
        y
    }
}

/// `(k - age) mod ring`, `age <= ring`.
#[inline]
fn slot(k: u64, age: usize, ring: usize) -> usize {
    let r = ring as u64;
    ((k % r + r - age as u64 % r) % r) as usize
}

/// The bit end's step coefficients for one boundary `(k, d)`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct BitCoefficients {
    k: f64,
    d: f64,
    /// 1/(Z + d).
    inv_zd: f64,
    /// dt phi1(-lambda dt), dt phi2(-lambda dt).
    step_gain: f64,
    mean_gain: f64,
    /// g1 and g2 - g1 of [`WaveString`]'s `rock_work_step`: the step's mean velocity and
    /// its mean square over those at the step's end.
    mean_v_gain: f64,
    work_v2_gain: f64,
}

impl BitCoefficients {
    fn new(b: &BoundaryParams, z: f64, dt: f64) -> Self {
        let (k, d) = (b.k_axial_n_per_m, b.d_axial_n_s_per_m);
        let inv_zd = 1.0 / (z + d);
        let x = k * inv_zd * dt;
        let (p1, p2) = phi12(x);
        let g = |y: f64| if y == 0.0 { 1.0 } else { y.exp_m1() / y };
        Self {
            k,
            d,
            inv_zd,
            step_gain: dt * p1,
            mean_gain: dt * p2,
            mean_v_gain: g(x),
            work_v2_gain: g(2.0 * x) - g(x),
        }
    }
}

/// `phi1(-x) = (1 - e^-x)/x` and `phi2(-x) = (e^-x - 1 + x)/x^2` for `x >= 0` (series below
/// 1e-3: the truncation is below x^3/120 relative, 1e-11).
fn phi12(x: f64) -> (f64, f64) {
    if x < 1e-3 {
        (
            1.0 - x / 2.0 + x * x / 6.0 - x * x * x / 24.0,
            0.5 - x / 6.0 + x * x / 24.0 - x * x * x / 120.0,
        )
    } else {
        let em1 = (-x).exp_m1();
        (-em1 / x, (em1 + x) / (x * x))
    }
}

/// The segment, cells and weights a gauge at `x` (from the drill end, on the given
/// lengths) reads: its place in the segment scaled to the grid length, the linear
/// interpolation between the two nearest cell centres (a cell holds its wave's mean over
/// a step: the value at its centre to second order), the nearest cell within half a cell
/// of an end.
fn gauge_cells(segments: &[WaveSegment], x: f64) -> (usize, [usize; 2], [f64; 2]) {
    let mut x0 = 0.0;
    let last = segments.len() - 1;
    for (i, s) in segments.iter().enumerate() {
        if x <= x0 + s.length || i == last {
            let p = ((x - x0) / s.length).clamp(0.0, 1.0) * s.steps as f64;
            let q = (p - 0.5).clamp(0.0, (s.steps - 1) as f64);
            let c0 = (q.floor() as usize).min(s.steps - 1);
            let c1 = (c0 + 1).min(s.steps - 1);
            let t = q - c0 as f64;
            return (i, [c0, c1], [1.0 - t, t]);
        }
        x0 += s.length;
    }
    unreachable!("the last segment takes every x")
}

/// The loss filters from a segment's two ends to a gauge on cells `cells` (weights `w`) of
/// segment `s` (parameters `p`): over the gauge's distance from each end on the grid, ahead of
/// the delay by at most the cells' ages, times `1/(1 + i beta w)`: the gauge reads the elastic
/// strain, the force's part `E A eps` of `N = E A (eps + beta eps_t)` (as the FE string's
/// gauge does).
fn gauge_filters(
    s: &WaveSegment,
    p: &SegmentParams,
    r: &RayleighParams,
    cells: [usize; 2],
    w: [f64; 2],
    dt: f64,
) -> Result<[LossFilter; 2], ModelError> {
    let cdt = p.wave_speed() * dt;
    let centre = (cells[0] as f64 + 0.5) * w[0] + (cells[1] as f64 + 0.5) * w[1];
    let (from_start, from_end) = (centre * cdt, (s.steps as f64 - centre) * cdt);
    let c = p.wave_speed();
    let fit = |l: f64, ahead: usize| {
        let kernel = LossKernel::fit(r.alpha_per_s, r.beta_s, c, (l, true), dt, ahead);
        LossFilter::fit(&kernel, dt)
    };
    Ok([
        fit(from_start, cells[0])?,
        fit(from_end, s.steps - 1 - cells[1])?,
    ])
}

/// A gauge: its segment, cells and weights, its loss filters (right-going, left-going wave)
/// and the first slots of their states.
#[derive(Debug, Clone, PartialEq)]
struct Gauge {
    seg: usize,
    cells: [usize; 2],
    w: [f64; 2],
    filters: [LossFilter; 2],
    state: [usize; 2],
}

/// What an output reads.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Reading {
    /// The force at gauge `gauge`, times `scale`: the waves on its cells through its loss
    /// filters (right-going, left-going).
    Force {
        scale: f64,
        gauge: usize,
    },
    BitDisplacement,
    BitVelocity,
    BoundaryForce,
    DrillDisplacement,
    DrillVelocity,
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

/// The state of the wave string: the waves in their rings, the two end displacements.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WaveState {
    /// Number of steps taken; the time is `step * dt`.
    pub step: u64,
    /// Per segment: the right-going ring, then the left-going ring, of the wave forces \[N\].
    waves: Vec<f64>,
    /// u_b: bit displacement \[m\] (the spring's state).
    u_bit: f64,
    /// u_0: drill-end displacement \[m\].
    u_drill: f64,
    /// The waves that arrived in the last step at the bit end (right-going) and at the drill
    /// end (left-going) \[N\].
    arrived: [f64; 2],
    /// The loss filters' states: per segment its exit filters', then per gauge its two.
    filters: Vec<f64>,
}

/// The axial drill string as travelling waves in uniform segments (rod, bit).
#[derive(Debug, Clone)]
pub struct WaveString {
    dt: f64,
    params: DrillStringParams,
    segments: Vec<WaveSegment>,
    /// Junction coefficients `[T12, R21, R12, T21]` between segment `i` and `i + 1`.
    junctions: Vec<[f64; 4]>,
    bit: BitCoefficients,
    outputs: Vec<WaveOutput>,
    /// The gauges, with the loss filters from the segment's ends to them.
    gauges: Vec<Gauge>,
    n_slots: usize,
    n_filter_slots: usize,
}

impl WaveString {
    /// The parameters the string was built from.
    pub fn params(&self) -> &DrillStringParams {
        &self.params
    }

    /// The wave string of `params`: its rod and bit (lengths rounded to whole steps), their
    /// Rayleigh damping as loss filters, its bit-rock boundary and gauges.
    pub fn new(params: &DrillStringParams) -> Result<Self, ModelError> {
        params.validate()?;
        let dt = params.time_step_s;
        let mut segments = [&params.rod, &params.bit]
            .into_iter()
            .map(|p| WaveSegment::new(p, &params.rayleigh, dt))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| e.within("drill_string"))?;
        let junctions = segments
            .windows(2)
            .map(|w| {
                let (z1, z2) = (w[0].impedance, w[1].impedance);
                let s = z1 + z2;
                [2.0 * z2 / s, (z1 - z2) / s, (z2 - z1) / s, 2.0 * z1 / s]
            })
            .collect();
        let last = segments.last().expect("rod and bit");
        let bit = BitCoefficients::new(&params.boundary, last.impedance, dt);
        let gauges: Vec<_> = params
            .gauge_positions_m
            .iter()
            .map(|&x| gauge_cells(&segments, x))
            .collect();
        let segs = [&params.rod, &params.bit];
        let mut f_offset = 0;
        let mut take = |f: &LossFilter| {
            f_offset += f.state_len();
            f_offset - f.state_len()
        };
        let mut offset = 0;
        for s in &mut segments {
            s.offset = offset;
            offset += 2 * s.ring();
            s.exit_state = [take(&s.exit), take(&s.exit)];
        }
        let mut gauge_list = Vec::with_capacity(gauges.len());
        for &(seg, cells, w) in &gauges {
            let s = &segments[seg];
            let filters = gauge_filters(s, segs[seg], &params.rayleigh, cells, w, dt)
                .map_err(|e| e.within("drill_string"))?;
            let state = [take(&filters[0]), take(&filters[1])];
            gauge_list.push(Gauge {
                seg,
                cells,
                w,
                filters,
                state,
            });
        }
        let mut model = Self {
            dt,
            params: params.clone(),
            segments,
            junctions,
            bit,
            outputs: Vec::new(),
            gauges: gauge_list,
            n_slots: offset,
            n_filter_slots: f_offset,
        };
        model.outputs = model.standard_outputs();
        Ok(model)
    }

    /// The segments on the grid, from the drill end.
    pub fn segments(&self) -> &[WaveSegment] {
        &self.segments
    }

    /// The output channels.
    pub fn outputs(&self) -> &[WaveOutput] {
        &self.outputs
    }

    /// The gauges' strain and stress, bit and drill-end motion, the boundary force: the FE
    /// model's standard outputs, by the same names.
    fn standard_outputs(&self) -> Vec<WaveOutput> {
        let mut out = Vec::new();
        for (gi, g) in self.gauges.iter().enumerate() {
            let s = &self.segments[g.seg];
            for (q, unit, scale) in [
                ("strain", "-", 1.0 / s.axial_stiffness),
                ("stress", "Pa", 1.0 / s.area),
            ] {
                out.push(WaveOutput {
                    name: format!("string.gauge_{gi}.{q}"),
                    unit: unit.into(),
                    reading: Reading::Force { scale, gauge: gi },
                });
            }
        }
        let one = |name: &str, unit: &str, reading| WaveOutput {
            name: name.into(),
            unit: unit.into(),
            reading,
        };
        out.extend([
            one("string.bit.displacement", "m", Reading::BitDisplacement),
            one("string.bit.velocity", "m/s", Reading::BitVelocity),
            one("string.bit.boundary_force", "N", Reading::BoundaryForce),
            one(
                "string.drill_end.displacement",
                "m",
                Reading::DrillDisplacement,
            ),
            one("string.drill_end.velocity", "m/s", Reading::DrillVelocity),
        ]);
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
            u_bit: 0.0,
            u_drill: 0.0,
            arrived: [0.0; 2],
            filters: vec![0.0; self.n_filter_slots],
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
        let b = &self.bit;
        let bit_velocity =
            |a: f64| (inputs.bit_axial_force_n - 2.0 * a - b.k * state.u_bit) * b.inv_zd;
        match self.outputs[i].reading {
            Reading::Force { scale, gauge } => {
                let g = &self.gauges[gauge];
                let z = self.gauge_inputs(state, g);
                let y = |d: usize| {
                    let f = &g.filters[d];
                    f.output(z[d], &state.filters[g.state[d]..g.state[d] + f.state_len()])
                };
                scale * (y(0) + y(1))
            }
            Reading::BitDisplacement => state.u_bit,
            Reading::BitVelocity => bit_velocity(state.arrived[0]),
            Reading::BoundaryForce => b.k * state.u_bit + b.d * bit_velocity(state.arrived[0]),
            Reading::DrillDisplacement => state.u_drill,
            Reading::DrillVelocity => {
                let z = self.segments[0].impedance;
                (inputs.drill_axial_force_n + 2.0 * state.arrived[1]) / z
            }
        }
    }

    /// The inputs of a gauge's filters (right-going, left-going) at the state's step: the
    /// waves on its two cells, weighted, read ahead of their ages by the filters' precursors.
    #[inline]
    fn gauge_inputs(&self, state: &WaveState, g: &Gauge) -> [f64; 2] {
        let (s, cells, w) = (&self.segments[g.seg], g.cells, g.w);
        let (k, n, x) = (state.step, s.steps - 1, &state.waves);
        let at =
            |d: usize, age: usize| s.read(x, k, d, (age as isize + g.filters[d].first) as usize);
        [
            w[0] * at(0, cells[0]) + w[1] * at(0, cells[1]),
            w[0] * at(1, n - cells[0]) + w[1] * at(1, n - cells[1]),
        ]
    }

    /// Every output into `out`. Allocation-free.
    pub fn outputs_into(&self, state: &WaveState, inputs: &StringInputs, out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate().take(self.outputs.len()) {
            *o = self.output(state, inputs, i);
        }
    }

    /// One step with `inputs` held over it: every segment end reads the wave arriving there
    /// and writes the wave it emits. Allocation-free; `O(segments)`.
    #[inline]
    pub fn step(&self, state: &mut WaveState, inputs: &StringInputs) {
        // the gauges' filters take this step's input (before the waves move)
        for g in &self.gauges {
            let z = self.gauge_inputs(state, g);
            for (d, f) in g.filters.iter().enumerate() {
                let n = f.state_len();
                f.advance(z[d], &mut state.filters[g.state[d]..g.state[d] + n]);
            }
        }
        let k = state.step;
        let next = k + 1;
        let (w, fs) = (&mut state.waves, &mut state.filters);
        let segs = &self.segments;
        // arrivals in this step: emitted n - 1 steps before the step started
        let arrive_right = |w: &[f64], fs: &mut [f64], s: &WaveSegment| s.arrive(w, fs, k, 0);
        let arrive_left = |w: &[f64], fs: &mut [f64], s: &WaveSegment| s.arrive(w, fs, k, 1);
        // drill end
        let s0 = &segs[0];
        let b_in = arrive_left(w, fs, s0);
        state.arrived[1] = b_in;
        let f = inputs.drill_axial_force_n;
        w[s0.right(next, 0)] = -f - b_in;
        state.u_drill += self.dt * (f + 2.0 * b_in) / s0.impedance;
        // junctions (each ring's read slot differs from its write slot: the ring has n + 1)
        for (i, j) in self.junctions.iter().enumerate() {
            let (s1, s2) = (&segs[i], &segs[i + 1]);
            let a1 = arrive_right(w, fs, s1);
            let b2 = arrive_left(w, fs, s2);
            w[s2.right(next, 0)] = j[0] * a1 + j[1] * b2;
            w[s1.left(next, 0)] = j[2] * a1 + j[3] * b2;
        }
        // bit end: the local equation solved exactly over the step
        let sb = &segs[segs.len() - 1];
        let a_in = arrive_right(w, fs, sb);
        state.arrived[0] = a_in;
        let b = &self.bit;
        let (z, fx) = (sb.impedance, inputs.bit_axial_force_n);
        let r = (fx - 2.0 * a_in - b.k * state.u_bit) * b.inv_zd;
        let u_mean = state.u_bit + b.mean_gain * r;
        state.u_bit += b.step_gain * r;
        w[sb.left(next, 0)] = ((b.d - z) * a_in - z * b.k * u_mean + z * fx) * b.inv_zd;
        state.step = next;
    }

    /// `state += delta * other`, `other` aligned by its age (the system is time-invariant:
    /// the response `other` started `other.step` steps ago). `O(cells)`.
    pub fn add_scaled(&self, state: &mut WaveState, other: &WaveState, delta: f64) {
        for s in &self.segments {
            for age in 0..s.ring() {
                let (to, from) = (s.right(state.step, age), s.right(other.step, age));
                state.waves[to] += delta * other.waves[from];
                let (to, from) = (s.left(state.step, age), s.left(other.step, age));
                state.waves[to] += delta * other.waves[from];
            }
        }
        state.u_bit += delta * other.u_bit;
        state.u_drill += delta * other.u_drill;
        for (a, b) in state.arrived.iter_mut().zip(other.arrived) {
            *a += delta * b;
        }
        for (a, b) in state.filters.iter_mut().zip(&other.filters) {
            *a += delta * b;
        }
    }

    /// The energy the string holds \[J\], the rock spring's included: per direction and
    /// segment the waves in the cells not yet fed to the exit filter, `x^2 dt/Z` each (a
    /// cell's kinetic plus strain energy is `(a^2 + b^2) dt/Z`), and what the filter holds,
    /// `s^T P s dt/Z` (docs/model/wave.md, "Energy"). Undamped, the waves in every cell.
    /// `O(cells)`: for balances at coarse intervals.
    pub fn stored_energy_j(&self, state: &WaveState) -> f64 {
        let mut e = 0.5 * self.bit.k * state.u_bit * state.u_bit;
        for s in &self.segments {
            let fed = s.exit.first.min(0).unsigned_abs();
            let n = s.exit.state_len();
            for dir in 0..2 {
                let cells: f64 = (0..s.steps - fed)
                    .map(|age| s.read(&state.waves, state.step, dir, age).powi(2))
                    .sum();
                let f = &state.filters[s.exit_state[dir]..s.exit_state[dir] + n];
                e += (cells + s.exit.stored(f)) * self.dt / s.impedance;
            }
        }
        e
    }

    /// The boundary values this model was built with.
    pub fn boundary(&self) -> &BoundaryParams {
        &self.params.boundary
    }

    /// The same string on another boundary (only the bit end's coefficients change).
    pub fn with_boundary(&self, boundary: &BoundaryParams) -> Result<Self, ModelError> {
        let mut params = self.params.clone();
        params.boundary = *boundary;
        params.validate()?;
        let mut out = self.clone();
        let z = self.segments[self.segments.len() - 1].impedance;
        out.bit = BitCoefficients::new(boundary, z, self.dt);
        out.params = params;
        Ok(out)
    }
}

impl StringModel for WaveString {
    type State = WaveState;
    type Held = NoHeld;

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
        let b = &self.bit;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phi_series_and_closed_form_agree_at_the_switch() {
        // the two branches of phi12 meet at 1e-3 to the series' truncation (x^4/120 ~ 1e-14)
        let (a1, a2) = phi12(1e-3 * (1.0 - 1e-12));
        let (b1, b2) = phi12(1e-3);
        assert!((a1 - b1).abs() < 1e-12, "phi1: {a1} vs {b1}, tol 1e-12");
        assert!((a2 - b2).abs() < 1e-10, "phi2: {a2} vs {b2}, tol 1e-10");
    }

    #[test]
    fn ring_slots_follow_the_step_count() {
        // the slot of (k, age) equals that of (k + 1, age + 1): a wave ages one step per step
        for k in 0..20u64 {
            for age in 0..6 {
                assert_eq!(slot(k, age, 7), slot(k + 1, age + 1, 7), "k {k}, age {age}");
            }
        }
    }
}
