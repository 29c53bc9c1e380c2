//! One family of the wave string's waves (docs/model/wave.md): the axial waves at the bar
//! speed or the torsional waves at the shear-wave speed, in the segments of the string, with
//! their junctions, drill end and bit end (the equations are in `wave.rs`'s module doc; the
//! torsional ones are the axial ones with the twisting moment `T` for `N`, the angular
//! velocity for `v`, `Z_T = G J / c_s = J sqrt(G rho)`, `c_s = sqrt(G/rho)`, and the roll
//! spring and damper at the bit).

use serde::{Deserialize, Serialize};

use super::params::{DrillStringParams, RayleighParams, SegmentParams};
use super::wave_loss::{LossFilter, LossKernel};
use crate::error::ModelError;

/// A family of waves: axial (force `N`, velocity) or torsion (torque `T`, angular velocity).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WaveFamily {
    /// Axial: `c = sqrt(E/rho)`, stiffness `E A`.
    Axial,
    /// Torsion: `c_s = sqrt(G/rho)`, stiffness `G J` (the FE string's roll family).
    Torsion,
}

impl WaveFamily {
    /// The wave speed \[m/s\], stiffness (`E A` \[N\] or `G J` \[N m^2/rad\]) and section
    /// (`A` \[m^2\] or `J` \[m^4\]) of a segment.
    fn constants(self, p: &SegmentParams) -> (f64, f64, f64) {
        match self {
            WaveFamily::Axial => (p.wave_speed(), p.youngs_modulus_pa * p.area_m2, p.area_m2),
            WaveFamily::Torsion => (
                (p.shear_modulus_pa / p.density_kg_per_m3).sqrt(),
                p.shear_modulus_pa * p.polar_moment_m4,
                p.polar_moment_m4,
            ),
        }
    }
}

/// How the drill end acts in a step: a force held over it (axial: the impact and feed), or
/// fixed (torsion: the FE string's roll DOF is fixed there, in the frame rotating with the
/// drive).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum DrillEnd {
    /// The force `F` \[N\] along +x.
    Force(f64),
    /// No motion: the arriving wave reflects unchanged.
    Fixed,
}

/// A line's end values that change: the bit's displacement (the spring's state), the drill
/// end's displacement, the waves that arrived in the last step at the bit end (right-going)
/// and at the drill end (left-going).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct EndState {
    /// u_b: bit displacement \[m\] or roll angle \[rad\].
    pub u_bit: f64,
    /// u_0: drill-end displacement \[m\] (0 at a fixed end).
    pub u_drill: f64,
    /// The waves that arrived in the last step at the bit and at the drill end \[N or N m\].
    pub arrived: [f64; 2],
}

/// One uniform segment on the grid: its transit in steps and its wave constants.
#[derive(Debug, Clone, PartialEq)]
pub struct WaveSegment {
    /// n: transit time in steps (the rounded length over `c dt`).
    pub steps: usize,
    /// Z: impedance, `E A / c` \[N s/m\] (axial) or `G J / c_s` \[N m s/rad\] (torsion).
    pub impedance: f64,
    /// E A \[N\] or G J \[N m^2/rad\].
    pub stiffness: f64,
    /// A \[m^2\] or J \[m^4\].
    pub section: f64,
    /// c = sqrt(E/rho) or c_s = sqrt(G/rho) \[m/s\].
    pub wave_speed: f64,
    /// The length on the grid, `n c dt` \[m\].
    pub grid_length: f64,
    /// The length given \[m\].
    pub length: f64,
    /// The loss filter over the segment's length (Rayleigh damping; the identity without).
    pub exit: LossFilter,
    /// First slot of the right-going ring in the state (the left-going ring follows).
    pub(super) offset: usize,
    /// First slots of the exit filter's states for the right-going and left-going wave.
    pub(super) exit_state: [usize; 2],
}

impl WaveSegment {
    fn new(
        p: &SegmentParams,
        family: WaveFamily,
        r: &RayleighParams,
        dt: f64,
    ) -> Result<Self, ModelError> {
        let (c, stiffness, section) = family.constants(p);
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
            impedance: stiffness / c,
            stiffness,
            section,
            wave_speed: c,
            grid_length,
            length: p.length_m,
            exit: LossFilter::fit(&kernel, dt)?,
            offset: 0,
            exit_state: [0; 2],
        })
    }
    /// Length of each ring: the transit and one (every age read is below the transit).
    pub(super) fn ring(&self) -> usize {
        self.steps + 1
    }
    /// The ring position of step `k`, `k mod ring` (one division; every age's slot follows
    /// from it by a subtraction).
    #[inline]
    pub(super) fn pos(&self, k: u64) -> usize {
        (k % self.ring() as u64) as usize
    }
    /// Slot of the wave of direction `dir` (0: right-going, 1: left-going) of age `age`
    /// (emitted `age` steps before) at ring position `pos`: `(pos - age) mod ring`,
    /// `age <= ring`.
    #[inline]
    pub(super) fn slot_at(&self, pos: usize, dir: usize, age: usize) -> usize {
        let r = self.ring();
        let s = pos + r - age;
        self.offset + dir * r + if s >= r { s - r } else { s }
    }
    /// Slot of the right-going wave of age `age` at step `k`.
    #[inline]
    pub(super) fn right(&self, k: u64, age: usize) -> usize {
        self.slot_at(self.pos(k), 0, age)
    }
    /// Slot of the left-going wave of age `age` at step `k`.
    #[inline]
    pub(super) fn left(&self, k: u64, age: usize) -> usize {
        self.slot_at(self.pos(k), 1, age)
    }
    /// The wave of direction `dir` of age `age` at step `k`.
    #[inline]
    pub(super) fn read(&self, w: &[f64], k: u64, dir: usize, age: usize) -> f64 {
        w[self.slot_at(self.pos(k), dir, age)]
    }
    /// The wave of direction `dir` arriving at its exit in the step at ring position `pos`
    /// (emitted `n - 1` steps before the step started) through the exit filter, whose state
    /// `f` advances.
    #[inline]
    fn arrive(&self, w: &[f64], f: &mut [f64], pos: usize, dir: usize) -> f64 {
        let age = (self.steps as isize - 1 + self.exit.first) as usize;
        let z = w[self.slot_at(pos, dir, age)];
        let n = self.exit.state_len();
        let s = &mut f[self.exit_state[dir]..self.exit_state[dir] + n];
        let y = self.exit.output(z, s);
        self.exit.advance(z, s);
        y
    }
    /// The slot the wave of direction `dir` emitted in the step at ring position `pos` goes
    /// to (age 0 after the step).
    #[inline]
    fn emit(&self, pos: usize, dir: usize) -> usize {
        let next = if pos + 1 == self.ring() { 0 } else { pos + 1 };
        self.slot_at(next, dir, 0)
    }
}

/// The bit end's step coefficients for one boundary `(k, d)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct BitCoefficients {
    pub(super) k: f64,
    pub(super) d: f64,
    /// 1/(Z + d).
    pub(super) inv_zd: f64,
    /// dt phi1(-lambda dt), dt phi2(-lambda dt).
    pub(super) step_gain: f64,
    pub(super) mean_gain: f64,
    /// g1 and g2 - g1 of the wave string's `rock_work_step`: the step's mean velocity and
    /// its mean square over those at the step's end.
    pub(super) mean_v_gain: f64,
    pub(super) work_v2_gain: f64,
}

impl BitCoefficients {
    fn new((k, d): (f64, f64), z: f64, dt: f64) -> Self {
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
/// segment `s`: over the gauge's distance from each end on the grid, ahead of
/// the delay by at most the cells' ages, times `1/(1 + i beta w)`: the gauge reads the elastic
/// strain, the force's part `E A eps` of `N = E A (eps + beta eps_t)` (as the FE string's
/// gauge does).
fn gauge_filters(
    s: &WaveSegment,
    r: &RayleighParams,
    cells: [usize; 2],
    w: [f64; 2],
    dt: f64,
) -> Result<[LossFilter; 2], ModelError> {
    let c = s.wave_speed;
    let cdt = c * dt;
    let centre = (cells[0] as f64 + 0.5) * w[0] + (cells[1] as f64 + 0.5) * w[1];
    let (from_start, from_end) = (centre * cdt, (s.steps as f64 - centre) * cdt);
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
pub(super) struct Gauge {
    seg: usize,
    cells: [usize; 2],
    w: [f64; 2],
    filters: [LossFilter; 2],
    state: [usize; 2],
}

impl Gauge {
    /// The segment the gauge is on.
    pub(super) fn segment(&self) -> usize {
        self.seg
    }
}

/// One family's waves in the string's segments: the segments on the grid, the junctions, the
/// bit end and the gauges.
#[derive(Debug, Clone)]
pub(super) struct Line {
    pub(super) segments: Vec<WaveSegment>,
    /// Junction coefficients `[T12, R21, R12, T21]` between segment `i` and `i + 1`.
    junctions: Vec<[f64; 4]>,
    pub(super) bit: BitCoefficients,
    pub(super) gauges: Vec<Gauge>,
}

impl Line {
    /// The line of `family` for `params`, its rings from slot `slots.0` and its filter states
    /// from `slots.1` on (both advanced past it).
    pub(super) fn new(
        params: &DrillStringParams,
        family: WaveFamily,
        slots: &mut (usize, usize),
    ) -> Result<Self, ModelError> {
        let dt = params.time_step_s;
        let r = &params.rayleigh;
        let mut segments = [&params.rod, &params.bit]
            .into_iter()
            .map(|p| WaveSegment::new(p, family, r, dt))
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
        let mut take = |f: &LossFilter| {
            slots.1 += f.state_len();
            slots.1 - f.state_len()
        };
        for s in &mut segments {
            s.offset = slots.0;
            slots.0 += 2 * s.ring();
            s.exit_state = [take(&s.exit), take(&s.exit)];
        }
        let mut gauges = Vec::with_capacity(params.gauge_positions_m.len());
        for &x in &params.gauge_positions_m {
            let (seg, cells, w) = gauge_cells(&segments, x);
            let filters = gauge_filters(&segments[seg], r, cells, w, dt)
                .map_err(|e| e.within("drill_string"))?;
            let state = [take(&filters[0]), take(&filters[1])];
            gauges.push(Gauge {
                seg,
                cells,
                w,
                filters,
                state,
            });
        }
        let bit = BitCoefficients::new(Self::boundary(params, family), Self::z_bit(&segments), dt);
        Ok(Self {
            segments,
            junctions,
            bit,
            gauges,
        })
    }

    /// The bit end's spring and damper of `family` (axial or roll).
    fn boundary(params: &DrillStringParams, family: WaveFamily) -> (f64, f64) {
        let b = &params.boundary;
        match family {
            WaveFamily::Axial => (b.k_axial_n_per_m, b.d_axial_n_s_per_m),
            WaveFamily::Torsion => (b.k_roll_n_m_per_rad, b.d_roll_n_m_s_per_rad),
        }
    }

    fn z_bit(segments: &[WaveSegment]) -> f64 {
        segments[segments.len() - 1].impedance
    }

    /// The same line on the boundary of `params` (only the bit end's coefficients change).
    pub(super) fn with_boundary(&self, params: &DrillStringParams, family: WaveFamily) -> Self {
        let mut out = self.clone();
        let dt = params.time_step_s;
        out.bit = BitCoefficients::new(
            Self::boundary(params, family),
            Self::z_bit(&self.segments),
            dt,
        );
        out
    }

    /// The force (torque) at gauge `g` of the state: the waves on its cells through its
    /// filters.
    #[inline]
    pub(super) fn gauge_force(&self, g: usize, k: u64, waves: &[f64], filters: &[f64]) -> f64 {
        let g = &self.gauges[g];
        let z = self.gauge_inputs(g, k, waves);
        let y = |d: usize| {
            let f = &g.filters[d];
            f.output(z[d], &filters[g.state[d]..g.state[d] + f.state_len()])
        };
        y(0) + y(1)
    }

    /// The inputs of a gauge's filters (right-going, left-going) at step `k`: the waves on its
    /// two cells, weighted, read ahead of their ages by the filters' precursors.
    #[inline]
    fn gauge_inputs(&self, g: &Gauge, k: u64, x: &[f64]) -> [f64; 2] {
        let (s, cells, w) = (&self.segments[g.seg], g.cells, g.w);
        let (n, p) = (s.steps - 1, s.pos(k));
        let at =
            |d: usize, age: usize| x[s.slot_at(p, d, (age as isize + g.filters[d].first) as usize)];
        [
            w[0] * at(0, cells[0]) + w[1] * at(0, cells[1]),
            w[0] * at(1, n - cells[0]) + w[1] * at(1, n - cells[1]),
        ]
    }

    /// The bit's velocity with the wave `a` arriving and the bit force `fx` \[m/s or rad/s\].
    #[inline]
    pub(super) fn bit_velocity(&self, end: &EndState, fx: f64) -> f64 {
        let b = &self.bit;
        (fx - 2.0 * end.arrived[0] - b.k * end.u_bit) * b.inv_zd
    }

    /// One step of the line from step `k` with the drill end `drill` and the bit force `fx`
    /// held: the gauges' filters take the step's input, then every segment end reads the wave
    /// arriving there and writes the one it emits. Allocation-free; `O(segments)`.
    #[inline]
    pub(super) fn step(
        &self,
        (k, dt): (u64, f64),
        (w, fs): (&mut [f64], &mut [f64]),
        end: &mut EndState,
        drill: DrillEnd,
        fx: f64,
    ) {
        // the gauges' filters take this step's input (before the waves move)
        for g in &self.gauges {
            let z = self.gauge_inputs(g, k, w);
            for (d, f) in g.filters.iter().enumerate() {
                let n = f.state_len();
                f.advance(z[d], &mut fs[g.state[d]..g.state[d] + n]);
            }
        }
        let segs = &self.segments;
        // drill end: arrivals in this step were emitted n - 1 steps before it started
        let s0 = &segs[0];
        let p0 = s0.pos(k);
        let b_in = s0.arrive(w, fs, p0, 1);
        end.arrived[1] = b_in;
        w[s0.emit(p0, 0)] = match drill {
            DrillEnd::Force(f) => {
                end.u_drill += dt * (f + 2.0 * b_in) / s0.impedance;
                -f - b_in
            }
            DrillEnd::Fixed => b_in,
        };
        // junctions (each ring's read slot differs from its write slot: the ring has n + 1)
        for (i, j) in self.junctions.iter().enumerate() {
            let (s1, s2) = (&segs[i], &segs[i + 1]);
            let (p1, p2) = (s1.pos(k), s2.pos(k));
            let a1 = s1.arrive(w, fs, p1, 0);
            let b2 = s2.arrive(w, fs, p2, 1);
            w[s2.emit(p2, 0)] = j[0] * a1 + j[1] * b2;
            w[s1.emit(p1, 1)] = j[2] * a1 + j[3] * b2;
        }
        // bit end: the local equation solved exactly over the step
        let sb = &segs[segs.len() - 1];
        let pb = sb.pos(k);
        let a_in = sb.arrive(w, fs, pb, 0);
        end.arrived[0] = a_in;
        let b = &self.bit;
        let z = sb.impedance;
        let r = (fx - 2.0 * a_in - b.k * end.u_bit) * b.inv_zd;
        let u_mean = end.u_bit + b.mean_gain * r;
        end.u_bit += b.step_gain * r;
        w[sb.emit(pb, 1)] = ((b.d - z) * a_in - z * b.k * u_mean + z * fx) * b.inv_zd;
    }

    /// `state += delta * other` on this line's rings (aligned by the step counts `k`,
    /// `k_other`). `O(cells)`.
    pub(super) fn add_scaled(
        &self,
        w: &mut [f64],
        (k, k_other): (u64, u64),
        other: &[f64],
        delta: f64,
    ) {
        for s in &self.segments {
            for age in 0..s.ring() {
                let (to, from) = (s.right(k, age), s.right(k_other, age));
                w[to] += delta * other[from];
                let (to, from) = (s.left(k, age), s.left(k_other, age));
                w[to] += delta * other[from];
            }
        }
    }

    /// The energy the line holds at step `k` \[J\], its bit spring's included: per direction
    /// and segment the waves in the cells not yet fed to the exit filter, `x^2 dt/Z` each, and
    /// what the filter holds, `s^T P s dt/Z` (docs/model/wave.md, "Energy").
    pub(super) fn stored_energy_j(
        &self,
        k: u64,
        (w, fs): (&[f64], &[f64]),
        end: &EndState,
        dt: f64,
    ) -> f64 {
        let mut e = 0.5 * self.bit.k * end.u_bit * end.u_bit;
        for s in &self.segments {
            let fed = s.exit.first.min(0).unsigned_abs();
            let n = s.exit.state_len();
            for dir in 0..2 {
                let cells: f64 = (0..s.steps - fed)
                    .map(|age| s.read(w, k, dir, age).powi(2))
                    .sum();
                let f = &fs[s.exit_state[dir]..s.exit_state[dir] + n];
                e += (cells + s.exit.stored(f)) * dt / s.impedance;
            }
        }
        e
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
        // the slot of (k, age) is (k - age) mod ring, and equals that of (k + 1, age + 1): a
        // wave ages one step per step; the emitted one is age 0 of the next step
        let p = crate::drill_string::DrillStringParams::default();
        let s = WaveSegment::new(&p.bit, WaveFamily::Axial, &p.rayleigh, 1e-6).unwrap();
        let r = s.ring() as u64;
        for k in 0..3 * r {
            for age in 0..=s.ring() {
                let expected = ((k + r * 2 - age as u64) % r) as usize;
                assert_eq!(s.right(k, age), expected, "k {k}, age {age}");
                if age < s.ring() {
                    assert_eq!(s.right(k, age), s.right(k + 1, age + 1), "k {k}, age {age}");
                }
            }
            assert_eq!(s.emit(s.pos(k), 1), s.left(k + 1, 0), "k {k}");
        }
    }
}
