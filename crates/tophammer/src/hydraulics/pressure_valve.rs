//! Pressure-operated valve to tank: the pressure-reducing valve (PRV) of section II.B and the
//! pump's relief valve (flow `Q_H` of eq. 3).
//!
//! # Theory
//!
//! The opening is the paper's "dynamic lookup" of opening area against pressure: zero below the
//! initial opening pressure `p_i`, linear to full opening at the full opening pressure `p_f`, and
//! saturated (constant, full) above it. The flow to tank is eq. (5):
//!
//! ```text
//! u(p) = clamp((p − p_i) / (p_f − p_i), 0, 1)
//! Q    = Q_orifice(p − p_T, u(p))                       eq. (5)
//! ```
//!
//! Port convention: `Q > 0` is flow into the valve from the controlled node (and out to tank).
//!
//! Interpretation: the paper names three lookup inputs (initial, full and saturation opening
//! pressures) but describes only two segments; as described, the area is flat from the full
//! opening pressure on, so the saturation breakpoint carries no information and is not a
//! parameter.
//!
//! # Numerical form
//!
//! A static function of the node pressure, continuous in `p` (its slope jumps at `p_i` and `p_f`,
//! which the adaptive integrator resolves).

use serde::{Deserialize, Serialize};

use super::orifice::{Orifice, OrificeParams};
use crate::error::{check_param, check_positive, ModelError, Problems};
use crate::units::{BAR, LPM};

/// Parameters of a pressure valve to tank (PRV or relief valve).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PressureValveParams {
    /// p_i: initial opening (cracking) pressure \[Pa\], section II.B lookup.
    pub opening_pressure_pa: f64,
    /// p_f: full opening pressure \[Pa\], section II.B lookup.
    pub full_opening_pressure_pa: f64,
    /// Orifice of the fully open valve, eq. (5).
    pub orifice: OrificeParams,
}

impl Default for PressureValveParams {
    fn default() -> Self {
        Self {
            // A pump relief valve for a 250 bar system: cracks at 250 bar, fully open 20 bar
            // higher (typical override of direct-acting relief valves).
            opening_pressure_pa: 250.0 * BAR,
            full_opening_pressure_pa: 270.0 * BAR,
            orifice: OrificeParams {
                // sized to pass the whole pump flow (about 90 L/min) at a 270 bar drop
                nominal_flow_m3_per_s: 100.0 * LPM,
                nominal_pressure_drop_pa: 270.0 * BAR,
                transition_pressure_pa: 0.1 * BAR,
            },
        }
    }
}

/// A validated pressure valve to tank.
#[derive(Debug, Clone, PartialEq)]
pub struct PressureValve {
    /// The parameters it was built from.
    pub params: PressureValveParams,
    orifice: Orifice,
    inv_span: f64,
}

impl PressureValve {
    /// Validates `p_f > p_i` and the orifice.
    pub fn new(params: PressureValveParams) -> Result<Self, ModelError> {
        let mut p = Problems::new();
        p.check(check_param(
            "opening_pressure_pa",
            params.opening_pressure_pa,
            true,
            "must be finite",
        ));
        p.check(check_positive(
            "full_opening_pressure_pa - opening_pressure_pa",
            params.full_opening_pressure_pa - params.opening_pressure_pa,
        ));
        let orifice = p.part(Orifice::new(params.orifice.clone()).map_err(|e| e.within("orifice")));
        p.build(|| {
            Some(Self {
                inv_span: 1.0 / (params.full_opening_pressure_pa - params.opening_pressure_pa),
                orifice: orifice?,
                params,
            })
        })
    }

    /// u(p): opening \[-\] at node pressure `p` \[Pa\] (the dynamic lookup).
    #[inline]
    pub fn opening(&self, p: f64) -> f64 {
        ((p - self.params.opening_pressure_pa) * self.inv_span).clamp(0.0, 1.0)
    }

    /// Q \[m^3/s\] from the node at `p` to the tank at `p_t` \[Pa\], eq. (5).
    #[inline]
    pub fn flow(&self, p: f64, p_t: f64) -> f64 {
        self.orifice.flow(p - p_t, self.opening(p))
    }

    /// dQ/dp \[m^3/(s·Pa)\] of [`PressureValve::flow`]: the orifice's conductance plus its
    /// opening's change, `du/dp = 1/(p_f − p_i)` between the breakpoints, 0 outside.
    #[inline]
    pub fn flow_derivative(&self, p: f64, p_t: f64) -> f64 {
        let raw = (p - self.params.opening_pressure_pa) * self.inv_span;
        let (g, dq_du) = self.orifice.partials(p - p_t, raw.clamp(0.0, 1.0));
        if raw > 0.0 && raw < 1.0 {
            g + dq_du * self.inv_span
        } else {
            g
        }
    }
}
