//! Smooth laminar/turbulent orifice, eqs. (5) and (7) (Ellman and Piché).
//!
//! # Theory
//!
//! ```text
//! Q(Δp, u) = C u sgn(Δp) √|Δp|                                   |Δp| ≥ p_TR
//! Q(Δp, u) = C u Δp / (2 √p_TR) · (3 − |Δp| / p_TR)              |Δp| < p_TR
//! ```
//!
//! `Δp = p_1 − p_2` is the pressure difference across the orifice \[Pa\], `u ∈ [0, 1]` the opening,
//! `C` the flow coefficient \[m^3/(s·Pa^0.5)\], `p_TR` the transition pressure \[Pa\]. Flow is
//! positive from side 1 to side 2.
//!
//! Deviation from the paper: eqs. (5) and (7) print the turbulent branch as `|Δp|·√|Δp|·C·u`,
//! which has the wrong exponent (Pa^1.5), no sign and does not meet the laminar branch at `p_TR`.
//! We use the turbulent law `C u sgn(Δp) √|Δp|` (docs/sources.md). The laminar branch is kept and
//! given the sign of Δp, so the flow is odd in Δp; value and slope are continuous at `|Δp| = p_TR`
//! (both branches give `C u √p_TR` and `C u / (2 √p_TR)` there).
//!
//! # Numerical form
//!
//! The coefficient is given through a datasheet point: `C = Q_nom / √Δp_nom`. The derivative
//! [`Orifice::conductance`] is finite everywhere (`3 C u / (2 √p_TR)` at Δp = 0), which keeps
//! the Newton iterations of the implicit integrator well conditioned.

use serde::{Deserialize, Serialize};

use crate::error::{all_of, check_param, check_positive, ModelError};

/// Parameters of an orifice (one flow path), eqs. (5) and (7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OrificeParams {
    /// Q_nom: flow through the fully open orifice at the nominal pressure drop \[m^3/s\], eq. (5).
    pub nominal_flow_m3_per_s: f64,
    /// Δp_nom: pressure drop at which `Q_nom` is quoted \[Pa\], eq. (5).
    pub nominal_pressure_drop_pa: f64,
    /// p_TR: laminar/turbulent transition pressure \[Pa\], eq. (5).
    pub transition_pressure_pa: f64,
}

impl Default for OrificeParams {
    fn default() -> Self {
        Self {
            // 40 L/min at 10 bar: a typical NG10 proportional spool path (datasheet order of magnitude).
            nominal_flow_m3_per_s: 40.0 * crate::units::LPM,
            nominal_pressure_drop_pa: 10.0 * crate::units::BAR,
            // 0.1 bar: well below working drops (5-20 bar) so the law is turbulent where it matters,
            // large enough to keep the slope at Δp = 0 finite (Ellman and Piché use a small p_TR).
            transition_pressure_pa: 0.1 * crate::units::BAR,
        }
    }
}

/// A validated orifice: the flow law of eqs. (5) and (7).
#[derive(Debug, Clone, PartialEq)]
pub struct Orifice {
    /// The parameters it was built from.
    pub params: OrificeParams,
    coefficient: f64,
    p_tr: f64,
    sqrt_p_tr: f64,
}

impl Orifice {
    /// Validates the parameters (all > 0, `Δp_nom ≥ p_TR`) and precomputes `C`.
    pub fn new(params: OrificeParams) -> Result<Self, ModelError> {
        all_of([
            check_positive("nominal_flow_m3_per_s", params.nominal_flow_m3_per_s),
            check_positive("nominal_pressure_drop_pa", params.nominal_pressure_drop_pa),
            check_positive("transition_pressure_pa", params.transition_pressure_pa),
            check_param(
                "nominal_pressure_drop_pa",
                params.nominal_pressure_drop_pa,
                params.nominal_pressure_drop_pa >= params.transition_pressure_pa,
                "must be >= transition_pressure_pa (the nominal point must be turbulent)",
            ),
        ])?;
        let coefficient = params.nominal_flow_m3_per_s / params.nominal_pressure_drop_pa.sqrt();
        Ok(Self {
            coefficient,
            p_tr: params.transition_pressure_pa,
            sqrt_p_tr: params.transition_pressure_pa.sqrt(),
            params,
        })
    }

    /// C: flow coefficient \[m^3/(s·Pa^0.5)\].
    pub fn coefficient(&self) -> f64 {
        self.coefficient
    }

    /// p_TR: transition pressure \[Pa\].
    pub fn transition_pressure(&self) -> f64 {
        self.p_tr
    }

    /// Q \[m^3/s\] from side 1 to side 2 for `dp = p_1 − p_2` \[Pa\] and opening `u` (clamped to \[0, 1\]).
    #[inline]
    pub fn flow(&self, dp: f64, u: f64) -> f64 {
        let cu = self.coefficient * u.clamp(0.0, 1.0);
        let a = dp.abs();
        if a >= self.p_tr {
            cu * dp.signum() * a.sqrt()
        } else {
            cu * dp / (2.0 * self.sqrt_p_tr) * (3.0 - a / self.p_tr)
        }
    }

    /// `(dQ/dΔp [m^3/(s·Pa)], dQ/du [m^3/s])` at `dp` and opening `u`: the partial derivatives
    /// of [`Orifice::flow`] for the circuits' analytic Jacobians. `dQ/du = C φ(Δp)` (the flow
    /// law per unit opening) for `u` in \[0, 1\], where the callers' openings lie; 0 outside.
    #[inline]
    pub fn partials(&self, dp: f64, u: f64) -> (f64, f64) {
        let a = dp.abs();
        let (per_cu, slope_per_cu) = if a >= self.p_tr {
            let r = a.sqrt();
            (dp.signum() * r, 0.5 / r)
        } else {
            (
                dp / (2.0 * self.sqrt_p_tr) * (3.0 - a / self.p_tr),
                (3.0 - 2.0 * a / self.p_tr) / (2.0 * self.sqrt_p_tr),
            )
        };
        let dq_du = if (0.0..=1.0).contains(&u) {
            self.coefficient * per_cu
        } else {
            0.0
        };
        (self.coefficient * u.clamp(0.0, 1.0) * slope_per_cu, dq_du)
    }

    /// dQ/dΔp \[m^3/(s·Pa)\] at `dp` and opening `u`.
    #[inline]
    pub fn conductance(&self, dp: f64, u: f64) -> f64 {
        let cu = self.coefficient * u.clamp(0.0, 1.0);
        let a = dp.abs();
        if a >= self.p_tr {
            cu / (2.0 * a.sqrt())
        } else {
            cu * (3.0 - 2.0 * a / self.p_tr) / (2.0 * self.sqrt_p_tr)
        }
    }
}
