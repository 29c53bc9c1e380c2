//! Variable-displacement axial piston pump with constant-pressure control, eqs. (1)-(3).
//!
//! # Theory
//!
//! ```text
//! Q_P = n_P V_P ε − C_P p_S                                       eq. (1)
//! ε   = clamp( K_P (τ1 s + 1)/(τ2 s + 1) · (p_RS − p_S), 0, 1 )   eq. (2), with gain K_P
//! ṗ_S = B_H (Q_P − Q_LS − Q_H) / V_H                              eq. (3)
//! ```
//!
//! `Q_LS` is the flow taken by the circuit, `Q_H` the relief-valve flow (a
//! [`PressureValve`] to tank). Deviation from the paper: eq. (2) applies the lead-lag to a
//! pressure error in Pa and yields a dimensionless angle, so a gain `K_P` \[1/Pa\] is missing;
//! we add it and limit ε to \[0, 1\] (docs/sources.md). With a finite gain the control is
//! proportional: at steady state `p_S = p_RS − ε/K_P` (a droop of at most `1/K_P`).
//!
//! # Numerical form
//!
//! The lead-lag is split into a direct part and a first-order lag with state `w` \[Pa\]:
//!
//! ```text
//! K_P (τ1 s + 1)/(τ2 s + 1) = K_P [ r + (1 − r)/(τ2 s + 1) ],   r = τ1/τ2
//! ε_raw = K_P ( r e + (1 − r) w ),   ẇ = (e − w)/τ2,   e = p_RS − p_S
//! ```
//!
//! Anti-windup (deviation from eq. 2, which has none): while ε is clamped at 0 or 1 the lag
//! state `w` keeps following the error `e`, so after a large error (start-up from tank
//! pressure) `w` holds a value far beyond what saturates ε and the angle stays at full stroke
//! after `p_S` has reached `p_RS`: the supply pressure overshoots. Back-calculation (Åström and
//! Hägglund, *Advanced PID control*, 2006, section 3.5) feeds the excess of the raw angle over
//! the clamped one back into the lag:
//!
//! ```text
//! ẇ = (e − w)/τ2 − (ε_raw − ε) / (K_P (1 − r) T_t)
//! ```
//!
//! with tracking time constant `T_t` (`anti_windup_time_constant_s`; 0 turns it off and gives
//! eq. 2 as written; no effect when `r = 1`, where `w` does not reach ε). The term vanishes
//! while ε is inside (0, 1), so the steady states and the small-signal dynamics of eq. (2)
//! are unchanged, and it is continuous where ε meets a limit.
//! Port convention: the pump's outlet port delivers `Q_P − Q_H` to the circuit; `Q_LS > 0` is
//! flow out of the supply line into the circuit.

use serde::{Deserialize, Serialize};

use super::pressure_valve::{PressureValve, PressureValveParams};
use crate::error::{all_of, check_non_negative, check_positive, ModelError, Problems};
use crate::units::{cm3_per_rev_to_m3_per_rad, RPM};

/// Parameters of the pump, its controller, supply line and relief valve, eqs. (1)-(3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PumpParams {
    /// n_P: shaft speed \[rad/s\], eq. (1).
    pub speed_rad_per_s: f64,
    /// V_P: maximum displacement \[m^3/rad\], eq. (1).
    pub displacement_m3_per_rad: f64,
    /// C_P: leakage coefficient \[m^3/(s·Pa)\], eq. (1).
    pub leakage_m3_per_s_per_pa: f64,
    /// K_P: gain from pressure error to pump angle \[1/Pa\], eq. (2) (missing in the paper).
    pub angle_gain_per_pa: f64,
    /// τ1: lead time constant \[s\], eq. (2).
    pub lead_time_constant_s: f64,
    /// τ2: lag time constant \[s\], eq. (2).
    pub lag_time_constant_s: f64,
    /// V_H: volume of the pressure line \[m^3\], eq. (3).
    pub supply_volume_m3: f64,
    /// B_H: bulk modulus of the pressure line \[Pa\], eq. (3).
    pub bulk_modulus_pa: f64,
    /// Relief valve giving `Q_H`, eq. (3).
    pub relief: PressureValveParams,
    /// T_t: tracking time constant of the lag's back-calculation anti-windup \[s\] (not in
    /// eq. 2; 0 turns it off).
    pub anti_windup_time_constant_s: f64,
}

impl Default for PumpParams {
    fn default() -> Self {
        Self {
            // electric-motor (4-pole) drive of a mid-size rig's power pack
            speed_rad_per_s: 1500.0 * RPM,
            // 60 cm^3/rev: 90 L/min at 1500 rpm, the size of a rotation/feed pump of a
            // one-boom rig (manufacturers' A10VO 45-71 class)
            displacement_m3_per_rad: cm3_per_rev_to_m3_per_rad(60.0),
            // 97 % volumetric efficiency at 250 bar: 2.7 L/min / 250 bar
            leakage_m3_per_s_per_pa: 1.8e-12,
            // full stroke at 10 bar pressure error: the 10 bar droop of a pump pressure controller
            angle_gain_per_pa: 1.0e-6,
            // pump regulators reach full stroke in 30-80 ms; a lead of 5 ms, a lag of 20 ms
            lead_time_constant_s: 0.005,
            lag_time_constant_s: 0.020,
            // 2 L: pump outlet, filter and about 5 m of 3/4" hose to the valve block
            supply_volume_m3: 2.0e-3,
            // effective bulk modulus of mineral oil with hoses and some air (1.0-1.4 GPa)
            bulk_modulus_pa: 1.0e9,
            relief: PressureValveParams::default(),
            // T_t = 2 ms, a tenth of τ2: w tracks the saturation limit within a few ms, so
            // the start-up peaks within 5 % of p_RS (tests/hydraulics_limits.rs)
            anti_windup_time_constant_s: 0.002,
        }
    }
}

/// Rates and flows of the pump and its supply line.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PumpRates {
    /// dp_S/dt \[Pa/s\], eq. (3).
    pub dp_s: f64,
    /// dw/dt \[Pa/s\], lag state of eq. (2).
    pub dw: f64,
    /// ε: pump angle \[-\], eq. (2).
    pub angle: f64,
    /// Q_P: pump flow \[m^3/s\], eq. (1).
    pub q_pump: f64,
    /// Q_H: relief valve flow \[m^3/s\], eq. (3).
    pub q_relief: f64,
}

/// A validated pump with its supply line and relief valve.
#[derive(Debug, Clone, PartialEq)]
pub struct Pump {
    /// The parameters it was built from.
    pub params: PumpParams,
    relief: PressureValve,
    ratio: f64,
    /// 1/(K_P (1 − r) T_t) \[Pa\]: back-calculation gain per unit of excess angle per second,
    /// 0 when the anti-windup is off or `r = 1`.
    tracking: f64,
}

impl Pump {
    /// Validates the parameters.
    pub fn new(params: PumpParams) -> Result<Self, ModelError> {
        let mut p = Problems::new();
        p.check(all_of([
            check_positive("speed_rad_per_s", params.speed_rad_per_s),
            check_positive("displacement_m3_per_rad", params.displacement_m3_per_rad),
            check_non_negative("leakage_m3_per_s_per_pa", params.leakage_m3_per_s_per_pa),
            check_positive("angle_gain_per_pa", params.angle_gain_per_pa),
            check_non_negative("lead_time_constant_s", params.lead_time_constant_s),
            check_positive("lag_time_constant_s", params.lag_time_constant_s),
            check_positive("supply_volume_m3", params.supply_volume_m3),
            check_positive("bulk_modulus_pa", params.bulk_modulus_pa),
            check_non_negative(
                "anti_windup_time_constant_s",
                params.anti_windup_time_constant_s,
            ),
        ]));
        let relief =
            p.part(PressureValve::new(params.relief.clone()).map_err(|e| e.within("relief")));
        p.build(|| {
            let ratio = params.lead_time_constant_s / params.lag_time_constant_s;
            let gain =
                params.angle_gain_per_pa * (1.0 - ratio) * params.anti_windup_time_constant_s;
            Some(Self {
                ratio,
                tracking: if gain != 0.0 { 1.0 / gain } else { 0.0 },
                relief: relief?,
                params,
            })
        })
    }

    /// ε \[-\] for supply pressure `p_s`, lag state `w` and requested pressure `p_rs` \[Pa\], eq. (2).
    #[inline]
    pub fn angle(&self, p_s: f64, w: f64, p_rs: f64) -> f64 {
        self.raw_angle(p_s, w, p_rs).clamp(0.0, 1.0)
    }

    /// ε_raw \[-\]: the angle of eq. (2) before its clamp to \[0, 1\].
    #[inline]
    fn raw_angle(&self, p_s: f64, w: f64, p_rs: f64) -> f64 {
        let e = p_rs - p_s;
        self.params.angle_gain_per_pa * (self.ratio * e + (1.0 - self.ratio) * w)
    }

    /// dw/dt \[Pa/s\]: the lag of eq. (2) with the back-calculation anti-windup.
    #[inline]
    pub fn lag_rate(&self, p_s: f64, w: f64, p_rs: f64) -> f64 {
        let raw = self.raw_angle(p_s, w, p_rs);
        let excess = raw - raw.clamp(0.0, 1.0);
        ((p_rs - p_s) - w) / self.params.lag_time_constant_s - self.tracking * excess
    }

    /// `(∂ẇ/∂p_S, ∂ẇ/∂w)` \[1/s\] of [`Pump::lag_rate`]: `−1/τ2` each, plus the
    /// back-calculation's `r/((1 − r) T_t)` and `−1/T_t` while ε is clamped.
    #[inline]
    pub fn lag_partials(&self, p_s: f64, w: f64, p_rs: f64) -> (f64, f64) {
        let inv_tau = 1.0 / self.params.lag_time_constant_s;
        let raw = self.raw_angle(p_s, w, p_rs);
        if raw > 0.0 && raw < 1.0 {
            (-inv_tau, -inv_tau)
        } else {
            let k = self.tracking * self.params.angle_gain_per_pa;
            (-inv_tau + k * self.ratio, -inv_tau - k * (1.0 - self.ratio))
        }
    }

    /// Q_P \[m^3/s\] at angle ε and supply pressure `p_s`, eq. (1).
    #[inline]
    pub fn flow(&self, angle: f64, p_s: f64) -> f64 {
        let p = &self.params;
        p.speed_rad_per_s * p.displacement_m3_per_rad * angle - p.leakage_m3_per_s_per_pa * p_s
    }

    /// Q_H \[m^3/s\] through the relief valve at `p_s`, tank at `p_t`.
    #[inline]
    pub fn relief_flow(&self, p_s: f64, p_t: f64) -> f64 {
        self.relief.flow(p_s, p_t)
    }

    /// `(∂Q_net/∂p_S, ∂Q_net/∂w)` \[m^3/(s·Pa)\] of the net delivery `Q_net = Q_P − Q_H` into the
    /// supply line (eqs. 1-3), for the circuits' analytic Jacobians: the angle's gains
    /// `−K_P r` and `K_P (1 − r)` while ε is inside (0, 1), the leakage and the relief valve.
    /// `ṗ_S = B_H/V_H (Q_net − Q_LS)`; the lag's partials are [`Pump::lag_partials`].
    #[inline]
    pub fn delivery_partials(&self, p_s: f64, w: f64, p_rs: f64, p_t: f64) -> (f64, f64) {
        let p = &self.params;
        let raw = self.raw_angle(p_s, w, p_rs);
        let nv = p.speed_rad_per_s * p.displacement_m3_per_rad;
        let (de_dps, de_dw) = if raw > 0.0 && raw < 1.0 {
            (
                -p.angle_gain_per_pa * self.ratio,
                p.angle_gain_per_pa * (1.0 - self.ratio),
            )
        } else {
            (0.0, 0.0)
        };
        (
            nv * de_dps - p.leakage_m3_per_s_per_pa - self.relief.flow_derivative(p_s, p_t),
            nv * de_dw,
        )
    }

    /// B_H / V_H \[Pa/m^3\]: the stiffness of the supply line, `∂ṗ_S/∂Q`, eq. (3).
    #[inline]
    pub fn stiffness(&self) -> f64 {
        self.params.bulk_modulus_pa / self.params.supply_volume_m3
    }

    /// Rates of `p_S` and `w` for the circuit's demand `q_ls` \[m^3/s\] (out of the supply line),
    /// eqs. (1)-(3).
    #[inline]
    pub fn rhs(&self, p_s: f64, w: f64, p_rs: f64, q_ls: f64, p_t: f64) -> PumpRates {
        let p = &self.params;
        let angle = self.angle(p_s, w, p_rs);
        let q_pump = self.flow(angle, p_s);
        let q_relief = self.relief_flow(p_s, p_t);
        PumpRates {
            dp_s: p.bulk_modulus_pa * (q_pump - q_ls - q_relief) / p.supply_volume_m3,
            dw: self.lag_rate(p_s, w, p_rs),
            angle,
            q_pump,
            q_relief,
        }
    }
}
