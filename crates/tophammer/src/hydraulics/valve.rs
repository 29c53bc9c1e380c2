//! 4/3 proportional directional spool valve, eqs. (7)-(8), with its spool dynamics and lap.
//!
//! # Theory
//!
//! Four flow paths, each an orifice of eq. (7) (corrected as in [`super::orifice`]):
//!
//! ```text
//! Q_A = Q_PA(p_P − p_A, u_PA) − Q_AT(p_A − p_T, u_AT)              eq. (8a)
//! Q_B = Q_PB(p_P − p_B, u_PB) − Q_BT(p_B − p_T, u_BT)              eq. (8b)
//! ```
//!
//! Opening of each path against spool position `s ∈ [−1, 1]` (the lap function, one per path):
//!
//! ```text
//! u(s) = clamp( (σ s − λ) / (1 − λ), 0, 1 )
//! σ = +1 for P→A and B→T,  σ = −1 for P→B and A→T
//! λ = 0: zero lap;  λ > 0: overlap (dead band |s| ≤ λ);  λ < 0: underlap (open −λ/(1−λ) at s = 0)
//! ```
//!
//! Spool dynamics (Simulink "delay then rate limiter"): the commanded position `c ∈ [−1, 1]` is
//! delayed by `T_d`, then the spool moves toward it at most at rate `R` \[1/s\].
//!
//! Anti-cavitation make-up check valves (not in the paper; present on real work sections) feed a
//! work port from tank when its pressure falls below tank pressure, so a decelerating load cannot
//! drive a chamber to unphysical negative pressure.
//!
//! Port relief valves (not in the paper; present on real work sections) from each work port to
//! tank, a [`PressureValve`] each: they limit the pressure that the *load* drives into a line
//! (an overload pushing the cylinder back, a torque driving the motor), which the compensator
//! and the LS relief cannot, since those only limit what the pump delivers. With the valve
//! section's own check valves from tank (above) they form the usual combined port relief and
//! anti-cavitation valve:
//!
//! ```text
//! Q_A = Q_PA − Q_AT + Q_TA,makeup − Q_A,relief      (likewise B)
//! Q_A,relief = Q_eq5(p_A − p_T, u(p_A)),  u(p) = clamp((p − p_i)/(p_f − p_i), 0, 1)
//! ```
//!
//! Port convention: `Q_A`, `Q_B` > 0 from the valve into the actuator lines (as in eq. 11b);
//! `Q_P` > 0 into the valve from the compensator node; `Q_T` > 0 out of the valve to tank.
//!
//! # Numerical form
//!
//! The flows are static functions of `s` and the pressures. The spool trajectory is piecewise
//! linear in time: [`SpoolDynamics`] keeps the command history (a delay line in the state) and
//! gives the segments, so the circuit integrates between breakpoints where the spool is exactly
//! linear in `t` and never differentiates through the rate limiter's corners.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

use super::orifice::{Orifice, OrificeParams};
use super::pressure_valve::{PressureValve, PressureValveParams};
use crate::error::{all_of, check_non_negative, check_param, check_positive, ModelError, Problems};
use crate::units::{BAR, LPM};

/// One flow path: its orifice and lap.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FlowPathParams {
    /// Fully open path, eq. (7).
    pub orifice: OrificeParams,
    /// λ: lap in spool units \[-\], a fraction of the stroke from neutral to fully open
    /// (s from 0 to ±1; > 0 overlap, < 0 underlap), section II.C.
    pub lap: f64,
}

impl Default for FlowPathParams {
    fn default() -> Self {
        Self {
            // 40 L/min at 10 bar per path (NG10 proportional valve)
            orifice: OrificeParams::default(),
            // zero lap: the paper names the three types without choosing
            lap: 0.0,
        }
    }
}

/// Parameters of the 4/3 proportional directional valve, eqs. (7)-(8).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DirectionalValveParams {
    /// T_d: transport delay from command to spool motion \[s\], section II.C.
    pub delay_s: f64,
    /// R: spool rate limit \[1/s\] in spool units (s ∈ \[−1, 1\]) per second: neutral to fully
    /// open takes 1/R, one end to the other 2/R, section II.C.
    pub rate_limit_per_s: f64,
    /// Path P→A, eq. (8a).
    pub p_to_a: FlowPathParams,
    /// Path A→T, eq. (8a).
    pub a_to_t: FlowPathParams,
    /// Path P→B, eq. (8b).
    pub p_to_b: FlowPathParams,
    /// Path B→T, eq. (8b).
    pub b_to_t: FlowPathParams,
    /// Fully open anti-cavitation check valve, tank to each work port (not in the paper).
    pub anticavitation: OrificeParams,
    /// Port relief valve from each work port to tank (not in the paper).
    pub port_relief: PressureValveParams,
}

impl Default for DirectionalValveParams {
    fn default() -> Self {
        Self {
            // 10 ms dead time and 50 ms from neutral to fully open (100 ms end to end): a
            // pilot-operated proportional section (datasheets give 30-100 ms step response)
            delay_s: 0.010,
            rate_limit_per_s: 20.0,
            p_to_a: FlowPathParams::default(),
            a_to_t: FlowPathParams::default(),
            p_to_b: FlowPathParams::default(),
            b_to_t: FlowPathParams::default(),
            // a make-up check valve passes 50 L/min at 2 bar
            anticavitation: OrificeParams {
                nominal_flow_m3_per_s: 50.0 * LPM,
                nominal_pressure_drop_pa: 2.0 * BAR,
                transition_pressure_pa: 0.1 * BAR,
            },
            port_relief: PressureValveParams {
                // 280 bar, above the pump relief (250 bar cracking, 270 bar full), so that it
                // acts only on pressure the load drives; 20 bar override as the pump's
                opening_pressure_pa: 280.0 * BAR,
                full_opening_pressure_pa: 300.0 * BAR,
                orifice: OrificeParams {
                    // 200 L/min at 300 bar: a cartridge port relief of an NG16 section, which
                    // passes the cylinder's piston side pushed back at 0.9 m/s
                    nominal_flow_m3_per_s: 200.0 * LPM,
                    nominal_pressure_drop_pa: 300.0 * BAR,
                    transition_pressure_pa: 0.1 * BAR,
                },
            },
        }
    }
}

/// All flows of the valve at one instant \[m^3/s\].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ValveFlows {
    /// P→A path flow.
    pub q_pa: f64,
    /// A→T path flow.
    pub q_at: f64,
    /// P→B path flow.
    pub q_pb: f64,
    /// B→T path flow.
    pub q_bt: f64,
    /// Make-up flow tank→A.
    pub q_ta_makeup: f64,
    /// Make-up flow tank→B.
    pub q_tb_makeup: f64,
    /// Port relief flow A→tank.
    pub q_relief_a: f64,
    /// Port relief flow B→tank.
    pub q_relief_b: f64,
    /// Q_A: net flow into actuator line A, eq. (8a) plus make-up minus port relief.
    pub q_a: f64,
    /// Q_B: net flow into actuator line B, eq. (8b) plus make-up minus port relief.
    pub q_b: f64,
    /// Q_P: flow into the valve from the pump side (= Q_LS of eq. 6).
    pub q_p: f64,
    /// Q_T: net flow out of the valve to tank.
    pub q_t: f64,
}

/// Conductances of the valve's flow paths \[m^3/(s·Pa)\], for the circuits' analytic Jacobians.
///
/// With them: `∂Q_A/∂p_P = g_pa`, `∂Q_A/∂p_A = −g_pa − g_at − g_makeup_a − g_relief_a`,
/// `∂Q_B/∂p_P = g_pb`, `∂Q_B/∂p_B = −g_pb − g_bt − g_makeup_b − g_relief_b`, `∂Q_P/∂p_P = g_pa + g_pb`,
/// `∂Q_P/∂p_A = −g_pa`, `∂Q_P/∂p_B = −g_pb`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ValveConductances {
    /// dQ_PA/d(p_P − p_A).
    pub g_pa: f64,
    /// dQ_AT/d(p_A − p_T).
    pub g_at: f64,
    /// dQ_PB/d(p_P − p_B).
    pub g_pb: f64,
    /// dQ_BT/d(p_B − p_T).
    pub g_bt: f64,
    /// d(make-up flow T→A)/d(p_T − p_A): the conductance while the check valve passes, else 0.
    pub g_makeup_a: f64,
    /// d(make-up flow T→B)/d(p_T − p_B).
    pub g_makeup_b: f64,
    /// d(port relief flow A→T)/dp_A.
    pub g_relief_a: f64,
    /// d(port relief flow B→T)/dp_B.
    pub g_relief_b: f64,
}

#[derive(Debug, Clone, PartialEq)]
struct Path {
    orifice: Orifice,
    lap: f64,
    sign: f64,
}

impl Path {
    fn new(p: &FlowPathParams, sign: f64, name: &str) -> Result<Self, ModelError> {
        let mut problems = Problems::new();
        problems.check(check_param(
            &format!("{name}.lap"),
            p.lap,
            p.lap > -1.0 && p.lap < 1.0,
            "must be in (-1, 1)",
        ));
        let orifice = problems.part(
            Orifice::new(p.orifice.clone()).map_err(|e| e.within(&format!("{name}.orifice"))),
        );
        problems.build(|| {
            Some(Self {
                orifice: orifice?,
                lap: p.lap,
                sign,
            })
        })
    }

    #[inline]
    fn opening(&self, s: f64) -> f64 {
        ((self.sign * s - self.lap) / (1.0 - self.lap)).clamp(0.0, 1.0)
    }
}

/// A validated 4/3 directional valve (flow paths and lap).
#[derive(Debug, Clone, PartialEq)]
pub struct DirectionalValve {
    /// The parameters it was built from.
    pub params: DirectionalValveParams,
    pa: Path,
    at: Path,
    pb: Path,
    bt: Path,
    makeup: Orifice,
    relief: PressureValve,
    /// The spool dynamics (delay and rate limit).
    pub spool: SpoolDynamics,
}

impl DirectionalValve {
    /// Validates the parameters.
    pub fn new(params: DirectionalValveParams) -> Result<Self, ModelError> {
        let mut p = Problems::new();
        let pa = p.part(Path::new(&params.p_to_a, 1.0, "p_to_a"));
        let at = p.part(Path::new(&params.a_to_t, -1.0, "a_to_t"));
        let pb = p.part(Path::new(&params.p_to_b, -1.0, "p_to_b"));
        let bt = p.part(Path::new(&params.b_to_t, 1.0, "b_to_t"));
        let makeup = p.part(
            Orifice::new(params.anticavitation.clone()).map_err(|e| e.within("anticavitation")),
        );
        let relief = p.part(
            PressureValve::new(params.port_relief.clone()).map_err(|e| e.within("port_relief")),
        );
        let spool = p.part(SpoolDynamics::new(params.delay_s, params.rate_limit_per_s));
        p.build(|| {
            Some(Self {
                pa: pa?,
                at: at?,
                pb: pb?,
                bt: bt?,
                makeup: makeup?,
                relief: relief?,
                spool: spool?,
                params,
            })
        })
    }

    /// Openings `[u_PA, u_AT, u_PB, u_BT]` \[-\] at spool position `s` (the lap functions).
    pub fn openings(&self, s: f64) -> [f64; 4] {
        [
            self.pa.opening(s),
            self.at.opening(s),
            self.pb.opening(s),
            self.bt.opening(s),
        ]
    }

    /// All flows at spool position `s` and port pressures \[Pa\], eqs. (7)-(8).
    #[inline]
    pub fn flows(&self, s: f64, p_p: f64, p_a: f64, p_b: f64, p_t: f64) -> ValveFlows {
        let q_pa = self.pa.orifice.flow(p_p - p_a, self.pa.opening(s));
        let q_at = self.at.orifice.flow(p_a - p_t, self.at.opening(s));
        let q_pb = self.pb.orifice.flow(p_p - p_b, self.pb.opening(s));
        let q_bt = self.bt.orifice.flow(p_b - p_t, self.bt.opening(s));
        let q_ta_makeup = self.makeup.flow((p_t - p_a).max(0.0), 1.0);
        let q_tb_makeup = self.makeup.flow((p_t - p_b).max(0.0), 1.0);
        let q_relief_a = self.relief.flow(p_a, p_t);
        let q_relief_b = self.relief.flow(p_b, p_t);
        ValveFlows {
            q_pa,
            q_at,
            q_pb,
            q_bt,
            q_ta_makeup,
            q_tb_makeup,
            q_relief_a,
            q_relief_b,
            q_a: q_pa - q_at + q_ta_makeup - q_relief_a,
            q_b: q_pb - q_bt + q_tb_makeup - q_relief_b,
            q_p: q_pa + q_pb,
            q_t: q_at + q_bt - q_ta_makeup - q_tb_makeup + q_relief_a + q_relief_b,
        }
    }
}

impl DirectionalValve {
    /// The path conductances of [`DirectionalValve::flows`] at the same arguments.
    #[inline]
    pub fn conductances(
        &self,
        s: f64,
        p_p: f64,
        p_a: f64,
        p_b: f64,
        p_t: f64,
    ) -> ValveConductances {
        let makeup = |dp: f64| {
            if dp > 0.0 {
                self.makeup.conductance(dp, 1.0)
            } else {
                0.0
            }
        };
        ValveConductances {
            g_pa: self.pa.orifice.conductance(p_p - p_a, self.pa.opening(s)),
            g_at: self.at.orifice.conductance(p_a - p_t, self.at.opening(s)),
            g_pb: self.pb.orifice.conductance(p_p - p_b, self.pb.opening(s)),
            g_bt: self.bt.orifice.conductance(p_b - p_t, self.bt.opening(s)),
            g_makeup_a: makeup(p_t - p_a),
            g_makeup_b: makeup(p_t - p_b),
            g_relief_a: self.relief.flow_derivative(p_a, p_t),
            g_relief_b: self.relief.flow_derivative(p_b, p_t),
        }
    }
}

/// Spool dynamics: transport delay, then rate limiter (section II.C).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpoolDynamics {
    /// T_d \[s\].
    pub delay_s: f64,
    /// R \[1/s\], in spool units per second.
    pub rate_limit_per_s: f64,
}

/// State of the spool: its position and the commands still inside the delay line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpoolState {
    /// s: spool position \[-\], in \[−1, 1\].
    pub position: f64,
    /// Commands `(time issued [s], value [-])`, oldest first; the first entry is in force.
    pub history: VecDeque<(f64, f64)>,
}

impl SpoolState {
    /// A spool at rest at `position`, that command having been issued long before (its time is
    /// recorded as `f64::MIN`); `_t` is the current time, kept for symmetry with other states.
    pub fn at_rest(_t: f64, position: f64) -> Self {
        let position = position.clamp(-1.0, 1.0);
        let mut history = VecDeque::with_capacity(SpoolDynamics::HISTORY_CAPACITY);
        history.push_back((f64::MIN, position));
        Self { position, history }
    }
}

/// One segment of spool motion: `s(t) = s0 + slope (t − t0)` for `t ∈ [t0, t1]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpoolSegment {
    /// Segment start \[s\].
    pub t0: f64,
    /// Segment end \[s\].
    pub t1: f64,
    /// Position at `t0` \[-\].
    pub s0: f64,
    /// ds/dt on the segment \[1/s\].
    pub slope: f64,
    /// Position at `t1` \[-\] (exact, e.g. the target when reached).
    pub s1: f64,
}

impl SpoolSegment {
    /// s(t) \[-\] on the segment.
    #[inline]
    pub fn position(&self, t: f64) -> f64 {
        if t >= self.t1 {
            self.s1
        } else {
            self.s0 + self.slope * (t - self.t0)
        }
    }
}

impl SpoolDynamics {
    /// Preallocated length of the delay line; it grows (allocating) only if more distinct
    /// commands than this are issued within one delay time.
    pub const HISTORY_CAPACITY: usize = 256;

    /// Validates `T_d ≥ 0` and `R > 0`.
    pub fn new(delay_s: f64, rate_limit_per_s: f64) -> Result<Self, ModelError> {
        all_of([
            check_non_negative("delay_s", delay_s),
            check_positive("rate_limit_per_s", rate_limit_per_s),
        ])?;
        Ok(Self {
            delay_s,
            rate_limit_per_s,
        })
    }

    /// Records command `c` (clamped to \[−1, 1\]) issued at time `t` (non-decreasing).
    pub fn command(&self, st: &mut SpoolState, t: f64, c: f64) {
        let c = if c.is_finite() {
            c.clamp(-1.0, 1.0)
        } else {
            0.0
        };
        match st.history.back_mut() {
            Some(last) if last.1 == c => {}
            Some(last) if last.0 >= t => last.1 = c,
            _ => st.history.push_back((t, c)),
        }
    }

    /// Drops commands superseded before `t − T_d`.
    fn prune(&self, st: &mut SpoolState, t: f64) {
        while st.history.len() > 1 && st.history[1].0 + self.delay_s <= t {
            st.history.pop_front();
        }
    }

    /// The next spool segment starting at `t`, ending no later than `t_max`.
    pub fn segment(&self, st: &mut SpoolState, t: f64, t_max: f64) -> SpoolSegment {
        self.prune(st, t);
        let target = st.history.front().map_or(st.position, |e| e.1);
        let mut t1 = t_max;
        if let Some(next) = st.history.get(1) {
            t1 = t1.min(next.0 + self.delay_s);
        }
        let s0 = st.position;
        let gap = target - s0;
        if gap == 0.0 {
            return SpoolSegment {
                t0: t,
                t1,
                s0,
                slope: 0.0,
                s1: s0,
            };
        }
        let slope = self.rate_limit_per_s * gap.signum();
        let t_reach = t + gap.abs() / self.rate_limit_per_s;
        if t_reach <= t1 {
            SpoolSegment {
                t0: t,
                t1: t_reach,
                s0,
                slope,
                s1: target,
            }
        } else {
            SpoolSegment {
                t0: t,
                t1,
                s0,
                slope,
                s1: s0 + slope * (t1 - t),
            }
        }
    }
}
