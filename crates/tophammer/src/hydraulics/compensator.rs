//! Pressure compensator of the PCPDCV, eqs. (4)-(6).
//!
//! # Theory
//!
//! ```text
//! u_C = clamp( (p_LS + p_0 + K_C − p_C) / K_C, 0, 1 )             eq. (4)
//! Q_C = Q_orifice(p_S − p_C, u_C)                                 eq. (5), corrected
//! ṗ_C = B_eff (Q_C − Q_LS) / V_pc                                 eq. (6)
//! ```
//!
//! The compensator throttles the supply so that `p_C` stays between `p_LS + p_0` (fully open)
//! and `p_LS + p_0 + K_C` (closed): the spool downstream sees a pressure drop `p_C − p_LS` in
//! `[p_0, p_0 + K_C]` whatever the load pressure, so its flow is held to within a factor
//! `√(1 + K_C/p_0)`, as long as the supply margin `p_S − p_LS` exceeds `p_0`.
//!
//! Ports: inlet from the supply line (`Q_C > 0` into the compensator), outlet node `p_C` feeding
//! the directional valve with `Q_LS > 0` out of the node.
//!
//! # Numerical form
//!
//! `p_C` is a state of the circuit; the clamp in eq. (4) makes `u_C` continuous with a slope
//! jump at its limits.

use serde::{Deserialize, Serialize};

use super::orifice::{Orifice, OrificeParams};
use crate::error::{all_of, check_positive, ModelError, Problems};
use crate::units::{BAR, LPM};

/// Parameters of the pressure compensator, eqs. (4)-(6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CompensatorParams {
    /// p_0: spring pre-compression pressure \[Pa\], eq. (4).
    pub spring_preload_pa: f64,
    /// K_C: normalised spring stiffness \[Pa\], eq. (4).
    pub spring_stiffness_pa: f64,
    /// Fully open compensator orifice, eq. (5).
    pub orifice: OrificeParams,
    /// V_pc: volume between compensator and directional valve \[m^3\], eq. (6).
    pub volume_m3: f64,
    /// B_eff: bulk modulus \[Pa\], eq. (6).
    pub bulk_modulus_pa: f64,
}

impl Default for CompensatorParams {
    fn default() -> Self {
        Self {
            // 10 bar: the usual pressure drop a sectional LS valve's compensator holds (8-14 bar)
            spring_preload_pa: 10.0 * BAR,
            // 0.5 bar from open to closed: a soft compensator spring gives about 2.5 % flow droop
            spring_stiffness_pa: 0.5 * BAR,
            // 120 L/min at 5 bar: the compensator must not limit the section's full flow
            orifice: OrificeParams {
                nominal_flow_m3_per_s: 120.0 * LPM,
                nominal_pressure_drop_pa: 5.0 * BAR,
                transition_pressure_pa: 0.1 * BAR,
            },
            // 0.1 L of drillings in the valve section between compensator and spool
            volume_m3: 1.0e-4,
            // mineral oil in steel bores, no hose
            bulk_modulus_pa: 1.4e9,
        }
    }
}

/// A validated pressure compensator.
#[derive(Debug, Clone, PartialEq)]
pub struct PressureCompensator {
    /// The parameters it was built from.
    pub params: CompensatorParams,
    orifice: Orifice,
}

impl PressureCompensator {
    /// Validates the parameters.
    pub fn new(params: CompensatorParams) -> Result<Self, ModelError> {
        let mut p = Problems::new();
        p.check(all_of([
            check_positive("spring_preload_pa", params.spring_preload_pa),
            check_positive("spring_stiffness_pa", params.spring_stiffness_pa),
            check_positive("volume_m3", params.volume_m3),
            check_positive("bulk_modulus_pa", params.bulk_modulus_pa),
        ]));
        let orifice = p.part(Orifice::new(params.orifice.clone()).map_err(|e| e.within("orifice")));
        p.build(|| {
            Some(Self {
                params,
                orifice: orifice?,
            })
        })
    }

    /// u_C \[-\] for load pressure `p_ls` and compensated pressure `p_c` \[Pa\], eq. (4).
    #[inline]
    pub fn opening(&self, p_ls: f64, p_c: f64) -> f64 {
        let p = &self.params;
        ((p_ls + p.spring_preload_pa + p.spring_stiffness_pa - p_c) / p.spring_stiffness_pa)
            .clamp(0.0, 1.0)
    }

    /// Q_C \[m^3/s\] from supply `p_s` to node `p_c`, eq. (5).
    #[inline]
    pub fn flow(&self, p_s: f64, p_c: f64, p_ls: f64) -> f64 {
        self.orifice.flow(p_s - p_c, self.opening(p_ls, p_c))
    }

    /// `(∂Q_C/∂p_S, ∂Q_C/∂p_C, ∂Q_C/∂p_LS)` \[m^3/(s·Pa)\] of [`PressureCompensator::flow`]:
    /// the orifice's conductance and, while `u_C` is inside (0, 1), its opening's change
    /// `∂u_C/∂p_LS = −∂u_C/∂p_C = 1/K_C`.
    #[inline]
    pub fn flow_partials(&self, p_s: f64, p_c: f64, p_ls: f64) -> (f64, f64, f64) {
        let p = &self.params;
        let raw =
            (p_ls + p.spring_preload_pa + p.spring_stiffness_pa - p_c) / p.spring_stiffness_pa;
        let (g, dq_du) = self.orifice.partials(p_s - p_c, raw.clamp(0.0, 1.0));
        let du = if raw > 0.0 && raw < 1.0 {
            dq_du / p.spring_stiffness_pa
        } else {
            0.0
        };
        (g, -g - du, du)
    }

    /// B_eff / V_pc \[Pa/m^3\]: the stiffness of the node, `∂ṗ_C/∂Q`, eq. (6).
    #[inline]
    pub fn stiffness(&self) -> f64 {
        self.params.bulk_modulus_pa / self.params.volume_m3
    }

    /// dp_C/dt \[Pa/s\] for compensator flow `q_c` and valve demand `q_ls` \[m^3/s\], eq. (6).
    #[inline]
    pub fn pressure_rate(&self, q_c: f64, q_ls: f64) -> f64 {
        self.params.bulk_modulus_pa * (q_c - q_ls) / self.params.volume_m3
    }
}
