//! The feed circuit and the rotation circuit of Fig. 1, composed from the components.
//!
//! # Topology (both circuits)
//!
//! ```text
//! pump (eqs. 1-3) ──p_S──> compensator (eqs. 4-6) ──p_C──> 4/3 valve (eqs. 7-8) ──p_A/p_B──> actuator
//!   └─ relief Q_H ─> T        ↑ p_LS                              │ A/B→T
//!                             └── LS node <─LS orifice── fed work port (A if s > 0, B if s < 0, T if s = 0)
//!                                   └─ PRV (lookup, eq. 5) ─> T
//! ```
//!
//! The actuator is the feed cylinder (eq. 12-13) or the rotation motor with the rotating inertia
//! (eqs. 9-11). Each circuit has its own pump. The load-sense (LS) pressure `p_LS` of eq. (4) is
//! the pressure of the fed work port, taken through a small damping orifice into a small LS
//! volume which the pressure-reducing valve (PRV) bleeds to tank: the PRV thereby limits `p_LS`,
//! and the compensator then limits the work-port pressure to about `p_LS,max + p_0` (the
//! paper's "load pressure controlled by the PRV", section II.B). The LS orifice draws its flow
//! from the fed work port, so that line's mass balance includes it.
//!
//! # Numerical form
//!
//! Within [`FeedCircuit::advance`] the inputs are constant and the spool moves on linear segments
//! (see [`super::valve::SpoolDynamics`]); each segment is integrated by [`TrBdf2`].
//!
//! State vectors: feed `[p_S, w, p_C, p_LS, p_A, p_B, x, v, z]`, rotation
//! `[p_S, w, p_C, p_LS, p_A, p_B, φ, n_M]` (SI units).

use serde::{Deserialize, Serialize};

use super::compensator::{CompensatorParams, PressureCompensator};
use super::cylinder::{CylinderParams, FeedCylinder};
use super::fluid::{Chambers, Fluid, FluidParams};
use super::integrator::{OdeSystem, SolverParams, TrBdf2};
use super::motor::{MotorParams, RotationMotor};
use super::orifice::{Orifice, OrificeParams};
use super::pressure_valve::{PressureValve, PressureValveParams};
use super::pump::{Pump, PumpParams};
use super::valve::{
    DirectionalValve, DirectionalValveParams, SpoolDynamics, SpoolSegment, SpoolState,
};
use crate::error::{all_of, check_param, check_positive, ModelError, Problems, SimError};
use crate::units::{BAR, LPM};

/// The load-sense line: damping orifice, volume and the pressure-reducing valve (section II.B).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LoadSenseParams {
    /// LS damping orifice from the fed work port to the LS node, eq. (5).
    pub orifice: OrificeParams,
    /// V_LS: volume of the LS node \[m^3\].
    pub volume_m3: f64,
    /// B_eff of the LS node \[Pa\].
    pub bulk_modulus_pa: f64,
    /// PRV from the LS node to tank (opening lookup, flow by eq. 5).
    pub prv: PressureValveParams,
}

impl LoadSenseParams {
    fn with_prv(opening_bar: f64) -> Self {
        Self {
            // 1 L/min at 10 bar: an LS damping orifice of about 0.8 mm
            orifice: OrificeParams {
                nominal_flow_m3_per_s: 1.0 * LPM,
                nominal_pressure_drop_pa: 10.0 * BAR,
                transition_pressure_pa: 0.1 * BAR,
            },
            // 0.05 L: LS drillings and a short pilot hose
            volume_m3: 5.0e-5,
            bulk_modulus_pa: 1.0e9,
            prv: PressureValveParams {
                opening_pressure_pa: opening_bar * BAR,
                // a pilot pressure valve opens fully within 5 bar
                full_opening_pressure_pa: (opening_bar + 5.0) * BAR,
                // 5 L/min at 100 bar fully open: more than the LS orifice can deliver
                orifice: OrificeParams {
                    nominal_flow_m3_per_s: 5.0 * LPM,
                    nominal_pressure_drop_pa: 100.0 * BAR,
                    transition_pressure_pa: 0.1 * BAR,
                },
            },
        }
    }
}

impl Default for LoadSenseParams {
    fn default() -> Self {
        // feed pressure limit: about 130 bar at the cylinder (120 + p_0), 50 kN feed force
        Self::with_prv(120.0)
    }
}

/// Parameters of the feed circuit (pump, PCPDCV, feed cylinder).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FeedCircuitParams {
    /// p_T: tank pressure \[Pa\] (gauge; all pressures are gauge).
    pub tank_pressure_pa: f64,
    /// Pump, supply line and relief valve, eqs. (1)-(3).
    pub pump: PumpParams,
    /// Pressure compensator, eqs. (4)-(6).
    pub compensator: CompensatorParams,
    /// Load-sense line and PRV, section II.B.
    pub load_sense: LoadSenseParams,
    /// 4/3 directional valve, eqs. (7)-(8).
    pub valve: DirectionalValveParams,
    /// Feed cylinder, eqs. (12)-(13).
    pub cylinder: CylinderParams,
    /// Entrained air and vapour pressure of the oil in every chamber.
    pub fluid: FluidParams,
    /// Integrator settings.
    pub solver: SolverParams,
}

impl Default for FeedCircuitParams {
    fn default() -> Self {
        Self {
            // gauge pressures: the tank is at atmosphere
            tank_pressure_pa: 0.0,
            pump: PumpParams::default(),
            compensator: CompensatorParams::default(),
            load_sense: LoadSenseParams::default(),
            valve: DirectionalValveParams::default(),
            cylinder: CylinderParams::default(),
            fluid: FluidParams::default(),
            solver: SolverParams::default(),
        }
    }
}

/// Parameters of the rotation circuit (pump, PCPDCV, motor and rotating inertia).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RotationCircuitParams {
    /// p_T: tank pressure \[Pa\] (gauge).
    pub tank_pressure_pa: f64,
    /// Pump, supply line and relief valve, eqs. (1)-(3).
    pub pump: PumpParams,
    /// Pressure compensator, eqs. (4)-(6).
    pub compensator: CompensatorParams,
    /// Load-sense line and PRV, section II.B.
    pub load_sense: LoadSenseParams,
    /// 4/3 directional valve, eqs. (7)-(8).
    pub valve: DirectionalValveParams,
    /// Motor and rotating inertia, eqs. (9)-(11).
    pub motor: MotorParams,
    /// Entrained air and vapour pressure of the oil in every chamber.
    pub fluid: FluidParams,
    /// Integrator settings.
    pub solver: SolverParams,
}

impl Default for RotationCircuitParams {
    fn default() -> Self {
        let path = super::valve::FlowPathParams {
            // 100 L/min at 10 bar per path: the rotation section must pass 80 L/min
            // (200 rpm with the 400 cm^3/rev motor) at the compensator's 10 bar
            orifice: OrificeParams {
                nominal_flow_m3_per_s: 100.0 * LPM,
                nominal_pressure_drop_pa: 10.0 * BAR,
                transition_pressure_pa: 0.1 * BAR,
            },
            lap: 0.0,
        };
        Self {
            tank_pressure_pa: 0.0,
            pump: PumpParams::default(),
            compensator: CompensatorParams::default(),
            // rotation pressure limit about 160 bar at the motor: 1 kN m torque limit
            load_sense: LoadSenseParams::with_prv(150.0),
            valve: DirectionalValveParams {
                p_to_a: path.clone(),
                a_to_t: path.clone(),
                p_to_b: path.clone(),
                b_to_t: path,
                ..DirectionalValveParams::default()
            },
            motor: MotorParams::default(),
            fluid: FluidParams::default(),
            solver: SolverParams::default(),
        }
    }
}

/// Inputs of the feed circuit, held constant over one [`FeedCircuit::advance`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct FeedInputs {
    /// Valve command \[-\] in \[−1, 1\] (> 0 extends the cylinder).
    pub valve_command: f64,
    /// p_RS: requested supply pressure of the pump \[Pa\], eq. (2).
    pub requested_supply_pressure_pa: f64,
    /// F_ext: external axial force on the rod \[N\], positive resisting extension.
    pub external_force_n: f64,
}

/// Inputs of the rotation circuit, held constant over one [`RotationCircuit::advance`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct RotationInputs {
    /// Valve command \[-\] in \[−1, 1\] (> 0 rotates forward).
    pub valve_command: f64,
    /// p_RS: requested supply pressure of the pump \[Pa\], eq. (2).
    pub requested_supply_pressure_pa: f64,
    /// T_load: external torque on the motor shaft \[N m\], positive resisting rotation.
    pub load_torque_nm: f64,
}

/// Everything observable in the supply part (pump, compensator, LS line, valve).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct SectionOutputs {
    /// p_S: supply pressure \[Pa\].
    pub p_s: f64,
    /// p_C: compensated pressure \[Pa\].
    pub p_c: f64,
    /// p_LS: load-sense pressure \[Pa\].
    pub p_ls: f64,
    /// p_A: work-port pressure A \[Pa\].
    pub p_a: f64,
    /// p_B: work-port pressure B \[Pa\].
    pub p_b: f64,
    /// ε: pump angle \[-\].
    pub pump_angle: f64,
    /// Q_P: pump flow \[m^3/s\].
    pub q_pump: f64,
    /// Q_H: relief flow \[m^3/s\].
    pub q_relief: f64,
    /// u_C: compensator opening \[-\].
    pub compensator_opening: f64,
    /// Q_C: compensator flow \[m^3/s\].
    pub q_compensator: f64,
    /// Q_LS of eq. (6): flow into the valve's P port \[m^3/s\].
    pub q_valve_p: f64,
    /// Flow from the fed work port into the LS line \[m^3/s\].
    pub q_ls_orifice: f64,
    /// Flow through the PRV to tank \[m^3/s\].
    pub q_prv: f64,
    /// s: spool position \[-\].
    pub spool: f64,
    /// Net flow into actuator line A (valve plus LS tap) \[m^3/s\].
    pub q_a: f64,
    /// Net flow into actuator line B (valve plus LS tap) \[m^3/s\].
    pub q_b: f64,
    /// Net flow from the valve to tank \[m^3/s\].
    pub q_tank: f64,
}

/// Outputs of the feed circuit.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct FeedOutputs {
    /// Pump, compensator, LS line and valve.
    pub section: SectionOutputs,
    /// x: cylinder extension \[m\].
    pub position: f64,
    /// v: cylinder velocity \[m/s\].
    pub velocity: f64,
    /// F_f: friction force \[N\].
    pub friction_force: f64,
    /// F_stop: end-stop force \[N\].
    pub stop_force: f64,
    /// p_A A_A − p_B A_B \[N\].
    pub hydraulic_force: f64,
}

/// Outputs of the rotation circuit.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct RotationOutputs {
    /// Pump, compensator, LS line and valve.
    pub section: SectionOutputs,
    /// φ: shaft angle \[rad\].
    pub angle: f64,
    /// n_M: motor speed \[rad/s\].
    pub speed: f64,
    /// T_M: motor torque \[N m\].
    pub torque: f64,
    /// Q_M: flow through the motor A→B \[m^3/s\].
    pub q_motor: f64,
}

/// State of the feed circuit; owned by the caller, `Clone` and serialisable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FeedState {
    /// Simulated time \[s\].
    pub t: f64,
    /// `[p_S, w, p_C, p_LS, p_A, p_B, x, v, z]` \[Pa, Pa, Pa, Pa, Pa, Pa, m, m/s, m\].
    pub y: [f64; 9],
    /// Spool position and its delay line.
    pub spool: SpoolState,
    /// Step size to try next \[s\].
    pub step_s: f64,
}

/// State of the rotation circuit; owned by the caller, `Clone` and serialisable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RotationState {
    /// Simulated time \[s\].
    pub t: f64,
    /// `[p_S, w, p_C, p_LS, p_A, p_B, φ, n_M]` \[Pa, Pa, Pa, Pa, Pa, Pa, rad, rad/s\].
    pub y: [f64; 8],
    /// Spool position and its delay line.
    pub spool: SpoolState,
    /// Step size to try next \[s\].
    pub step_s: f64,
}

/// The supply part shared by both circuits.
#[derive(Debug, Clone)]
struct Section {
    p_t: f64,
    pump: Pump,
    comp: PressureCompensator,
    ls_orifice: Orifice,
    ls_prv: PressureValve,
    ls_stiffness: f64,
    valve: DirectionalValve,
}

/// Rates of the section's own states.
struct SectionRates {
    dp_s: f64,
    dw: f64,
    dp_c: f64,
    dp_ls: f64,
}

impl Section {
    fn new(
        p_t: f64,
        pump: &PumpParams,
        comp: &CompensatorParams,
        ls: &LoadSenseParams,
        valve: &DirectionalValveParams,
    ) -> Result<Self, ModelError> {
        let mut p = Problems::new();
        p.check(all_of([
            check_param("tank_pressure_pa", p_t, true, "must be finite"),
            check_positive("load_sense.volume_m3", ls.volume_m3),
            check_positive("load_sense.bulk_modulus_pa", ls.bulk_modulus_pa),
        ]));
        let pump = p.part(Pump::new(pump.clone()).map_err(|e| e.within("pump")));
        let comp =
            p.part(PressureCompensator::new(comp.clone()).map_err(|e| e.within("compensator")));
        let ls_orifice =
            p.part(Orifice::new(ls.orifice.clone()).map_err(|e| e.within("load_sense.orifice")));
        let ls_prv =
            p.part(PressureValve::new(ls.prv.clone()).map_err(|e| e.within("load_sense.prv")));
        let valve = p.part(DirectionalValve::new(valve.clone()).map_err(|e| e.within("valve")));
        p.build(|| {
            Some(Self {
                p_t,
                pump: pump?,
                comp: comp?,
                ls_orifice: ls_orifice?,
                ls_prv: ls_prv?,
                ls_stiffness: ls.bulk_modulus_pa / ls.volume_m3,
                valve: valve?,
            })
        })
    }

    /// y\[0..6\] = \[p_S, w, p_C, p_LS, p_A, p_B\].
    #[inline]
    fn eval(&self, y: &[f64], s: f64, p_rs: f64) -> (SectionRates, SectionOutputs) {
        let (p_s, w, p_c, p_ls, p_a, p_b) = (y[0], y[1], y[2], y[3], y[4], y[5]);
        let p_t = self.p_t;
        let vf = self.valve.flows(s, p_c, p_a, p_b, p_t);
        let p_src = if s > 0.0 {
            p_a
        } else if s < 0.0 {
            p_b
        } else {
            p_t
        };
        let q_ls_orifice = self.ls_orifice.flow(p_src - p_ls, 1.0);
        let q_prv = self.ls_prv.flow(p_ls, p_t);
        let (tap_a, tap_b) = if s > 0.0 {
            (q_ls_orifice, 0.0)
        } else if s < 0.0 {
            (0.0, q_ls_orifice)
        } else {
            (0.0, 0.0)
        };
        let u_c = self.comp.opening(p_ls, p_c);
        let q_c = self.comp.flow(p_s, p_c, p_ls);
        let pr = self.pump.rhs(p_s, w, p_rs, q_c, p_t);
        let rates = SectionRates {
            dp_s: pr.dp_s,
            dw: pr.dw,
            dp_c: self.comp.pressure_rate(q_c, vf.q_p),
            dp_ls: self.ls_stiffness * (q_ls_orifice - q_prv),
        };
        let out = SectionOutputs {
            p_s,
            p_c,
            p_ls,
            p_a,
            p_b,
            pump_angle: pr.angle,
            q_pump: pr.q_pump,
            q_relief: pr.q_relief,
            compensator_opening: u_c,
            q_compensator: q_c,
            q_valve_p: vf.q_p,
            q_ls_orifice,
            q_prv,
            spool: s,
            q_a: vf.q_a - tap_a,
            q_b: vf.q_b - tap_b,
            q_tank: vf.q_t,
        };
        (rates, out)
    }
}

impl Section {
    /// The Jacobian rows of the section's own states (rows 0-3: `p_S, w, p_C, p_LS`, columns
    /// 0-5 of the row-major `n`-column `jac`, whose other entries it leaves alone) at the
    /// arguments of [`Section::eval`], and the partial derivatives of the net actuator line
    /// flows `(∂Q_A/∂y_j, ∂Q_B/∂y_j)`, j = 0..6, which the actuator's rows need.
    fn jacobian(
        &self,
        y: &[f64],
        s: f64,
        p_rs: f64,
        jac: &mut [f64],
        n: usize,
    ) -> LineFlowPartials {
        let (p_s, w, p_c, p_ls, p_a, p_b) = (y[0], y[1], y[2], y[3], y[4], y[5]);
        let p_t = self.p_t;
        let g = self.valve.conductances(s, p_c, p_a, p_b, p_t);
        // the fed work port (column 4 or 5), or tank (a constant) in neutral
        let (src, p_src) = if s > 0.0 {
            (Some(4), p_a)
        } else if s < 0.0 {
            (Some(5), p_b)
        } else {
            (None, p_t)
        };
        let g_ls = self.ls_orifice.conductance(p_src - p_ls, 1.0);
        let g_prv = self.ls_prv.flow_derivative(p_ls, p_t);
        let (dqc_dps, dqc_dpc, dqc_dpls) = self.comp.flow_partials(p_s, p_c, p_ls);
        let (dnet_dps, dnet_dw) = self.pump.delivery_partials(p_s, w, p_rs, p_t);
        // ṗ_S = B_H/V_H (Q_P − Q_H − Q_C), eq. (3)
        let k_s = self.pump.stiffness();
        jac[0] = k_s * (dnet_dps - dqc_dps);
        jac[1] = k_s * dnet_dw;
        jac[2] = -k_s * dqc_dpc;
        jac[3] = -k_s * dqc_dpls;
        // ẇ = (p_RS − p_S − w)/τ2, eq. (2), with the anti-windup
        (jac[n], jac[n + 1]) = self.pump.lag_partials(p_s, w, p_rs);
        // ṗ_C = B/V_pc (Q_C − Q_P), eq. (6)
        let k_c = self.comp.stiffness();
        jac[2 * n] = k_c * dqc_dps;
        jac[2 * n + 2] = k_c * (dqc_dpc - g.g_pa - g.g_pb);
        jac[2 * n + 3] = k_c * dqc_dpls;
        jac[2 * n + 4] = k_c * g.g_pa;
        jac[2 * n + 5] = k_c * g.g_pb;
        // ṗ_LS = B/V_LS (Q_LS,orifice − Q_PRV)
        jac[3 * n + 3] = -self.ls_stiffness * (g_ls + g_prv);
        if let Some(j) = src {
            jac[3 * n + j] = self.ls_stiffness * g_ls;
        }
        // net line flows: valve (eq. 8) plus make-up, minus the LS tap on the fed port
        let mut d = LineFlowPartials::default();
        d.q_a[2] = g.g_pa;
        d.q_a[4] = -g.g_pa - g.g_at - g.g_makeup_a - g.g_relief_a;
        d.q_b[2] = g.g_pb;
        d.q_b[5] = -g.g_pb - g.g_bt - g.g_makeup_b - g.g_relief_b;
        if let Some(j) = src {
            let q = if j == 4 { &mut d.q_a } else { &mut d.q_b };
            q[j] -= g_ls;
            q[3] += g_ls;
        }
        d
    }
}

/// The pressure states of either circuit, `[p_S, p_C, p_LS, p_A, p_B]` at indices 0, 2-5, with
/// their liquid bulk moduli (the actuator's for both work ports).
fn section_chambers(
    fluid: Fluid,
    pump: &PumpParams,
    comp: &CompensatorParams,
    ls: &LoadSenseParams,
    actuator_bulk_modulus_pa: f64,
) -> Chambers<5> {
    Chambers {
        fluid,
        chambers: [
            (0, pump.bulk_modulus_pa),
            (2, comp.bulk_modulus_pa),
            (3, ls.bulk_modulus_pa),
            (4, actuator_bulk_modulus_pa),
            (5, actuator_bulk_modulus_pa),
        ],
    }
}

/// `∂Q_A/∂y_j` and `∂Q_B/∂y_j` (j = 0..6: `p_S, w, p_C, p_LS, p_A, p_B`) of the net flows
/// into the actuator lines.
#[derive(Default)]
struct LineFlowPartials {
    q_a: [f64; 6],
    q_b: [f64; 6],
}

#[inline]
fn check_finite(subsystem: &str, quantity: &str, value: f64, t: f64) -> Result<(), SimError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(non_finite(subsystem, quantity, value, t))
    }
}

/// The error of [`check_finite`], kept out of line: the check runs 12 times per `advance`.
#[cold]
#[inline(never)]
fn non_finite(subsystem: &str, quantity: &str, value: f64, t: f64) -> SimError {
    SimError::NonFinite {
        subsystem: subsystem.to_string(),
        quantity: quantity.to_string(),
        value,
        t,
    }
}

const FEED_NAMES: [&str; 9] = ["p_s", "w", "p_c", "p_ls", "p_a", "p_b", "x", "v", "z"];
const ROT_NAMES: [&str; 8] = ["p_s", "w", "p_c", "p_ls", "p_a", "p_b", "phi", "omega"];

/// The composed feed model (no solver): evaluates rates and outputs.
#[derive(Debug, Clone)]
pub struct FeedModel {
    section: Section,
    /// The feed cylinder.
    pub cylinder: FeedCylinder,
    /// The fluid of the pressure states `p_S, p_C, p_LS, p_A, p_B`.
    pub chambers: Chambers<5>,
}

impl FeedModel {
    /// Rates `dy` and outputs at state `y`, spool position `s` and inputs.
    pub fn eval(&self, y: &[f64], s: f64, inp: &FeedInputs, dy: &mut [f64]) -> FeedOutputs {
        let out = self.eval_liquid(y, s, inp, dy);
        self.chambers.scale_rates(y, dy);
        out
    }

    /// [`FeedModel::eval`] with every chamber at its liquid bulk modulus `B_l`.
    fn eval_liquid(&self, y: &[f64], s: f64, inp: &FeedInputs, dy: &mut [f64]) -> FeedOutputs {
        let (r, mut sec) = self.section.eval(y, s, inp.requested_supply_pressure_pa);
        let c = self.cylinder.rhs(
            y[4],
            y[5],
            y[6],
            y[7],
            y[8],
            sec.q_a,
            sec.q_b,
            inp.external_force_n,
        );
        dy[0] = r.dp_s;
        dy[1] = r.dw;
        dy[2] = r.dp_c;
        dy[3] = r.dp_ls;
        dy[4] = c.dp_a;
        dy[5] = c.dp_b;
        dy[6] = c.dx;
        dy[7] = c.dv;
        dy[8] = c.dz;
        sec.spool = s;
        FeedOutputs {
            section: sec,
            position: y[6],
            velocity: y[7],
            friction_force: c.friction_force,
            stop_force: c.stop_force,
            hydraulic_force: c.hydraulic_force,
        }
    }
}

impl FeedModel {
    /// The Jacobian `jac[i * 9 + j] = ∂f_i/∂y_j` of the rates of [`FeedModel::eval`] at the same
    /// arguments, analytically (every entry overwritten). At a kink of the model (a clamp or
    /// `max` reaching its limit, `v = 0` in the friction) it gives one of the one-sided slopes.
    pub fn jacobian(&self, y: &[f64], s: f64, inp: &FeedInputs, jac: &mut [f64]) {
        const N: usize = 9;
        assert_eq!(jac.len(), N * N, "feed Jacobian is 9 x 9");
        jac.fill(0.0);
        let d = self
            .section
            .jacobian(y, s, inp.requested_supply_pressure_pa, jac, N);
        let (x, v, z) = (y[6], y[7], y[8]);
        // the rates and chamber flows at y, for the volume terms ∂ṗ/∂x and the fluid
        let mut dy_l = [0.0; N];
        let sec = self.eval_liquid(y, s, inp, &mut dy_l).section;
        let c = self.cylinder.partials(x, v, z, sec.q_a, sec.q_b);
        for j in 0..6 {
            jac[4 * N + j] = c.dpa_dqa * d.q_a[j];
            jac[5 * N + j] = c.dpb_dqb * d.q_b[j];
        }
        jac[4 * N + 6] = c.dpa_dx;
        jac[4 * N + 7] = c.dpa_dv;
        jac[5 * N + 6] = c.dpb_dx;
        jac[5 * N + 7] = c.dpb_dv;
        jac[6 * N + 7] = 1.0;
        jac[7 * N + 4] = c.dv_dpa;
        jac[7 * N + 5] = c.dv_dpb;
        jac[7 * N + 6] = c.dv_dx;
        jac[7 * N + 7] = c.dv_dv;
        jac[7 * N + 8] = c.dv_dz;
        jac[8 * N + 7] = c.dz_dv;
        jac[8 * N + 8] = c.dz_dz;
        self.chambers.scale_jacobian(y, &dy_l, jac, N);
    }
}

struct FeedOde<'a> {
    model: &'a FeedModel,
    seg: SpoolSegment,
    inp: &'a FeedInputs,
}

impl OdeSystem for FeedOde<'_> {
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.model.eval(y, self.seg.position(t), self.inp, dy);
    }

    fn jacobian(&self, t: f64, y: &[f64], jac: &mut [f64]) -> bool {
        self.model.jacobian(y, self.seg.position(t), self.inp, jac);
        true
    }
}

/// The feed circuit with its integrator.
#[derive(Debug, Clone)]
pub struct FeedCircuit {
    /// The parameters it was built from.
    pub params: FeedCircuitParams,
    /// The composed model.
    pub model: FeedModel,
    solver: TrBdf2,
}

impl FeedCircuit {
    /// Builds and validates all components.
    pub fn new(params: FeedCircuitParams) -> Result<Self, ModelError> {
        let mut p = Problems::new();
        let section = p.part(Section::new(
            params.tank_pressure_pa,
            &params.pump,
            &params.compensator,
            &params.load_sense,
            &params.valve,
        ));
        let cylinder =
            p.part(FeedCylinder::new(params.cylinder.clone()).map_err(|e| e.within("cylinder")));
        let chambers = p
            .part(Fluid::new(params.fluid.clone()).map_err(|e| e.within("fluid")))
            .map(|f| {
                let (pu, co, ls) = (&params.pump, &params.compensator, &params.load_sense);
                section_chambers(f, pu, co, ls, params.cylinder.bulk_modulus_pa)
            });
        let typical = [1e7, 1e6, 1e7, 1e7, 1e7, 1e7, 1.0, 0.1, 1e-4];
        let solver = p.part(TrBdf2::new(&typical, params.solver.clone(), "feed_circuit"));
        p.build(|| {
            Some(Self {
                params,
                model: FeedModel {
                    chambers: chambers?,
                    section: section?,
                    cylinder: cylinder?,
                },
                solver: solver?,
            })
        })
    }

    /// A state at time `t` \[s\]: all pressures at tank, lag state zero, spool centred, the
    /// cylinder at rest at `position_m` \[m\].
    pub fn initial_state(&self, t: f64, position_m: f64) -> FeedState {
        let p_t = self.params.tank_pressure_pa;
        FeedState {
            t,
            y: [p_t, 0.0, p_t, p_t, p_t, p_t, position_m, 0.0, 0.0],
            spool: SpoolState::at_rest(t, 0.0),
            step_s: self.params.solver.initial_step_s,
        }
    }

    /// The outputs at `state` for `inputs`.
    pub fn outputs(&self, state: &FeedState, inputs: &FeedInputs) -> FeedOutputs {
        let mut dy = [0.0; 9];
        self.model
            .eval(&state.y, state.spool.position, inputs, &mut dy)
    }

    /// Work counters of the integrator.
    pub fn solver_stats(&self) -> super::integrator::SolverStats {
        self.solver.stats
    }

    /// Integrates from `state.t` to `t_end` with `inputs` held constant.
    pub fn advance(
        &mut self,
        state: &mut FeedState,
        t_end: f64,
        inputs: &FeedInputs,
    ) -> Result<(), SimError> {
        advance_in_segments(
            "feed_circuit",
            &[
                ("valve_command", inputs.valve_command),
                (
                    "requested_supply_pressure_pa",
                    inputs.requested_supply_pressure_pa,
                ),
                ("external_force_n", inputs.external_force_n),
            ],
            &mut self.solver,
            &self.model.section.valve.spool,
            SegmentState {
                t: &mut state.t,
                y: &mut state.y,
                step_s: &mut state.step_s,
                spool: &mut state.spool,
            },
            t_end,
            inputs.valve_command,
            &FEED_NAMES,
            |seg| FeedOde {
                model: &self.model,
                seg,
                inp: inputs,
            },
        )
    }
}

/// The parts of a circuit state that [`advance_in_segments`] moves forward.
struct SegmentState<'a> {
    t: &'a mut f64,
    y: &'a mut [f64],
    step_s: &'a mut f64,
    spool: &'a mut SpoolState,
}

/// Shared by both circuits: checks the inputs, applies the valve command to the spool, then
/// integrates from `t` to `t_end` in segments over which the spool moves linearly (delay and
/// rate limit), and checks the state at the end.
#[allow(clippy::too_many_arguments)]
fn advance_in_segments<O: OdeSystem>(
    circuit: &str,
    inputs: &[(&str, f64)],
    solver: &mut TrBdf2,
    spool: &SpoolDynamics,
    st: SegmentState<'_>,
    t_end: f64,
    command: f64,
    names: &[&str],
    make_ode: impl Fn(SpoolSegment) -> O,
) -> Result<(), SimError> {
    for (name, v) in inputs {
        check_finite(circuit, name, *v, *st.t)?;
    }
    spool.command(st.spool, *st.t, command);
    while *st.t < t_end {
        let seg = spool.segment(st.spool, *st.t, t_end);
        let ode = make_ode(seg);
        let mut t = *st.t;
        solver.integrate(&ode, &mut t, st.y, st.step_s, seg.t1)?;
        *st.t = seg.t1;
        st.spool.position = seg.s1;
    }
    for (v, name) in st.y.iter().zip(names) {
        check_finite(circuit, name, *v, *st.t)?;
    }
    Ok(())
}

/// The composed rotation model (no solver): evaluates rates and outputs.
#[derive(Debug, Clone)]
pub struct RotationModel {
    section: Section,
    /// The rotation motor and rotating inertia.
    pub motor: RotationMotor,
    /// The fluid of the pressure states `p_S, p_C, p_LS, p_A, p_B`.
    pub chambers: Chambers<5>,
}

impl RotationModel {
    /// Rates `dy` and outputs at state `y`, spool position `s` and inputs.
    pub fn eval(&self, y: &[f64], s: f64, inp: &RotationInputs, dy: &mut [f64]) -> RotationOutputs {
        let out = self.eval_liquid(y, s, inp, dy);
        self.chambers.scale_rates(y, dy);
        out
    }

    /// [`RotationModel::eval`] with every chamber at its liquid bulk modulus `B_l`.
    fn eval_liquid(
        &self,
        y: &[f64],
        s: f64,
        inp: &RotationInputs,
        dy: &mut [f64],
    ) -> RotationOutputs {
        let (r, sec) = self.section.eval(y, s, inp.requested_supply_pressure_pa);
        let m = self
            .motor
            .rhs(y[4], y[5], y[7], sec.q_a, sec.q_b, inp.load_torque_nm);
        dy[0] = r.dp_s;
        dy[1] = r.dw;
        dy[2] = r.dp_c;
        dy[3] = r.dp_ls;
        dy[4] = m.dp_a;
        dy[5] = m.dp_b;
        dy[6] = y[7];
        dy[7] = m.domega;
        RotationOutputs {
            section: sec,
            angle: y[6],
            speed: y[7],
            torque: m.torque,
            q_motor: m.q_motor,
        }
    }
}

impl RotationModel {
    /// The Jacobian `jac[i * 8 + j] = ∂f_i/∂y_j` of the rates of [`RotationModel::eval`] at the
    /// same arguments, analytically (every entry overwritten; one-sided slopes at kinks).
    pub fn jacobian(&self, y: &[f64], s: f64, inp: &RotationInputs, jac: &mut [f64]) {
        const N: usize = 8;
        assert_eq!(jac.len(), N * N, "rotation Jacobian is 8 x 8");
        jac.fill(0.0);
        let d = self
            .section
            .jacobian(y, s, inp.requested_supply_pressure_pa, jac, N);
        let m = self.motor.partials();
        for j in 0..6 {
            jac[4 * N + j] = m.dpa_dqa * d.q_a[j];
            jac[5 * N + j] = m.dpb_dqb * d.q_b[j];
        }
        jac[4 * N + 4] += m.dpa_dpa;
        jac[4 * N + 5] -= m.dpa_dpa;
        jac[4 * N + 7] = m.dpa_domega;
        jac[5 * N + 4] += m.dpb_dpa;
        jac[5 * N + 5] -= m.dpb_dpa;
        jac[5 * N + 7] = m.dpb_domega;
        jac[6 * N + 7] = 1.0;
        jac[7 * N + 4] = m.domega_dpa;
        jac[7 * N + 5] = -m.domega_dpa;
        jac[7 * N + 7] = m.domega_domega;
        let mut dy_l = [0.0; N];
        self.eval_liquid(y, s, inp, &mut dy_l);
        self.chambers.scale_jacobian(y, &dy_l, jac, N);
    }
}

struct RotationOde<'a> {
    model: &'a RotationModel,
    seg: SpoolSegment,
    inp: &'a RotationInputs,
}

impl OdeSystem for RotationOde<'_> {
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.model.eval(y, self.seg.position(t), self.inp, dy);
    }

    fn jacobian(&self, t: f64, y: &[f64], jac: &mut [f64]) -> bool {
        self.model.jacobian(y, self.seg.position(t), self.inp, jac);
        true
    }
}

/// The rotation circuit with its integrator.
#[derive(Debug, Clone)]
pub struct RotationCircuit {
    /// The parameters it was built from.
    pub params: RotationCircuitParams,
    /// The composed model.
    pub model: RotationModel,
    solver: TrBdf2,
}

impl RotationCircuit {
    /// Builds and validates all components.
    pub fn new(params: RotationCircuitParams) -> Result<Self, ModelError> {
        let mut p = Problems::new();
        let section = p.part(Section::new(
            params.tank_pressure_pa,
            &params.pump,
            &params.compensator,
            &params.load_sense,
            &params.valve,
        ));
        let motor = p.part(RotationMotor::new(params.motor.clone()).map_err(|e| e.within("motor")));
        let chambers = p
            .part(Fluid::new(params.fluid.clone()).map_err(|e| e.within("fluid")))
            .map(|f| {
                let (pu, co, ls) = (&params.pump, &params.compensator, &params.load_sense);
                section_chambers(f, pu, co, ls, params.motor.bulk_modulus_pa)
            });
        let typical = [1e7, 1e6, 1e7, 1e7, 1e7, 1e7, 1.0, 10.0];
        let solver = p.part(TrBdf2::new(
            &typical,
            params.solver.clone(),
            "rotation_circuit",
        ));
        p.build(|| {
            Some(Self {
                params,
                model: RotationModel {
                    chambers: chambers?,
                    section: section?,
                    motor: motor?,
                },
                solver: solver?,
            })
        })
    }

    /// A state at time `t` \[s\]: all pressures at tank, spool centred, shaft at rest.
    pub fn initial_state(&self, t: f64) -> RotationState {
        let p_t = self.params.tank_pressure_pa;
        RotationState {
            t,
            y: [p_t, 0.0, p_t, p_t, p_t, p_t, 0.0, 0.0],
            spool: SpoolState::at_rest(t, 0.0),
            step_s: self.params.solver.initial_step_s,
        }
    }

    /// The outputs at `state` for `inputs`.
    pub fn outputs(&self, state: &RotationState, inputs: &RotationInputs) -> RotationOutputs {
        let mut dy = [0.0; 8];
        self.model
            .eval(&state.y, state.spool.position, inputs, &mut dy)
    }

    /// Work counters of the integrator.
    pub fn solver_stats(&self) -> super::integrator::SolverStats {
        self.solver.stats
    }

    /// Integrates from `state.t` to `t_end` with `inputs` held constant.
    pub fn advance(
        &mut self,
        state: &mut RotationState,
        t_end: f64,
        inputs: &RotationInputs,
    ) -> Result<(), SimError> {
        advance_in_segments(
            "rotation_circuit",
            &[
                ("valve_command", inputs.valve_command),
                (
                    "requested_supply_pressure_pa",
                    inputs.requested_supply_pressure_pa,
                ),
                ("load_torque_nm", inputs.load_torque_nm),
            ],
            &mut self.solver,
            &self.model.section.valve.spool,
            SegmentState {
                t: &mut state.t,
                y: &mut state.y,
                step_s: &mut state.step_s,
                spool: &mut state.spool,
            },
            t_end,
            inputs.valve_command,
            &ROT_NAMES,
            |seg| RotationOde {
                model: &self.model,
                seg,
                inp: inputs,
            },
        )
    }
}
