//! Cylinder friction: the LuGre model, whose steady state is eq. (13).
//!
//! # Theory
//!
//! Eq. (13) (Canudas de Wit et al. 1995) is the steady-state friction-velocity curve:
//!
//! ```text
//! F_ss(v) = F_C sgn(v) + (F_S − F_C) e^(−(v/v_s)^2) sgn(v) + σ2 v     eq. (13)
//! ```
//!
//! As a static map it is undefined at `v = 0` (any force in \[−F_S, F_S\] is possible there). We
//! use the dynamic LuGre model of the same paper, whose steady state is exactly eq. (13):
//!
//! ```text
//! g(v) = F_C + (F_S − F_C) e^(−(v/v_s)^2)
//! ż    = v − σ0 |v| z / g(v)
//! F    = σ0 z + σ1 ż + σ2 v
//! ```
//!
//! `z` \[m\] is the mean bristle deflection. In steady sliding ż = 0, so `σ0 z = g(v) sgn(v)` and
//! `F = F_ss(v)`. Below the break-away force the bristles deflect elastically by `|z| ≤ F_S/σ0`
//! (micrometres) and there is no gross sliding: stick. The model is continuous in `v`, so there
//! is no switching and no chatter at zero velocity. `F` opposes motion (it is subtracted in the
//! force balance).
//!
//! # Numerical form
//!
//! `z` is one more state of the stiff system; its relaxation rate `σ0 |v| / g(v)` is handled by
//! the implicit integrator. `σ0` and `σ1` set the pre-sliding stiffness and damping.

use serde::{Deserialize, Serialize};

use crate::error::{all_of, check_non_negative, check_param, check_positive, ModelError};

/// Parameters of the friction model, eq. (13) and its LuGre dynamics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FrictionParams {
    /// F_C: Coulomb friction level \[N\], eq. (13).
    pub coulomb_force_n: f64,
    /// F_S: stiction (break-away) force level \[N\], eq. (13).
    pub static_force_n: f64,
    /// v_s: Stribeck velocity \[m/s\], eq. (13).
    pub stribeck_velocity_m_per_s: f64,
    /// σ2: viscous friction coefficient \[N s/m\], eq. (13).
    pub viscous_coefficient_n_s_per_m: f64,
    /// σ0: bristle (pre-sliding) stiffness \[N/m\], LuGre.
    pub bristle_stiffness_n_per_m: f64,
    /// σ1: bristle damping \[N s/m\], LuGre.
    pub bristle_damping_n_s_per_m: f64,
}

impl Default for FrictionParams {
    fn default() -> Self {
        Self {
            // seal friction of a 70 mm cylinder plus the feed beam slides: about 1.5 kN sliding,
            // 2.5 kN break-away (seal makers quote 1-3 % of full-pressure force per seal set)
            coulomb_force_n: 1500.0,
            static_force_n: 2500.0,
            // 10 mm/s: typical Stribeck velocity of hydraulic cylinders (1-20 mm/s in the literature)
            stribeck_velocity_m_per_s: 0.01,
            // 2 kN per m/s of viscous drag
            viscous_coefficient_n_s_per_m: 2000.0,
            // pre-sliding displacement F_S/σ0 = 0.25 mm, seal deflection order of magnitude
            bristle_stiffness_n_per_m: 1.0e7,
            // damping ratio about 0.3 of the pre-sliding mode with the 600 kg carriage
            bristle_damping_n_s_per_m: 5.0e4,
        }
    }
}

/// The validated LuGre friction model.
#[derive(Debug, Clone, PartialEq)]
pub struct LuGreFriction {
    /// The parameters it was built from.
    pub params: FrictionParams,
}

impl LuGreFriction {
    /// Validates `0 < F_C ≤ F_S`, `v_s > 0`, `σ0 > 0`, `σ1, σ2 ≥ 0`.
    pub fn new(params: FrictionParams) -> Result<Self, ModelError> {
        all_of([
            check_positive("coulomb_force_n", params.coulomb_force_n),
            check_param(
                "static_force_n",
                params.static_force_n,
                params.static_force_n >= params.coulomb_force_n,
                "must be >= coulomb_force_n",
            ),
            check_positive(
                "stribeck_velocity_m_per_s",
                params.stribeck_velocity_m_per_s,
            ),
            check_non_negative(
                "viscous_coefficient_n_s_per_m",
                params.viscous_coefficient_n_s_per_m,
            ),
            check_positive(
                "bristle_stiffness_n_per_m",
                params.bristle_stiffness_n_per_m,
            ),
            check_non_negative(
                "bristle_damping_n_s_per_m",
                params.bristle_damping_n_s_per_m,
            ),
        ])?;
        Ok(Self { params })
    }

    /// g(v) \[N\]: the Stribeck level.
    #[inline]
    pub fn stribeck_level(&self, v: f64) -> f64 {
        let p = &self.params;
        let r = v / p.stribeck_velocity_m_per_s;
        p.coulomb_force_n + (p.static_force_n - p.coulomb_force_n) * (-r * r).exp()
    }

    /// F_ss(v) \[N\]: the steady-state curve of eq. (13) (0 at v = 0).
    pub fn steady_state(&self, v: f64) -> f64 {
        let sgn = if v > 0.0 {
            1.0
        } else if v < 0.0 {
            -1.0
        } else {
            0.0
        };
        self.stribeck_level(v) * sgn + self.params.viscous_coefficient_n_s_per_m * v
    }

    /// `(∂ż/∂v, ∂ż/∂z, ∂F/∂v, ∂F/∂z)` of [`LuGreFriction::rhs`] \[-, 1/s, N s/m, N/m\], for the
    /// feed circuit's analytic Jacobian:
    ///
    /// ```text
    /// ∂ż/∂v = 1 − σ0 z (sgn(v) g − |v| g') / g^2,   g' = −2 (F_S − F_C) (v/v_s^2) e^(−(v/v_s)^2)
    /// ∂ż/∂z = −σ0 |v| / g
    /// ∂F/∂v = σ1 ∂ż/∂v + σ2,   ∂F/∂z = σ0 + σ1 ∂ż/∂z
    /// ```
    ///
    /// (sgn(0) = 0: the one-sided slopes at v = 0 differ by 2 σ0 z / F_S.)
    #[inline]
    pub fn partials(&self, v: f64, z: f64) -> (f64, f64, f64, f64) {
        let p = &self.params;
        let vs = p.stribeck_velocity_m_per_s;
        let r = v / vs;
        let e = (-r * r).exp();
        let g = p.coulomb_force_n + (p.static_force_n - p.coulomb_force_n) * e;
        let dg = -2.0 * (p.static_force_n - p.coulomb_force_n) * e * r / vs;
        let sgn = if v > 0.0 {
            1.0
        } else if v < 0.0 {
            -1.0
        } else {
            0.0
        };
        let s0 = p.bristle_stiffness_n_per_m;
        let dz_dv = 1.0 - s0 * z * (sgn * g - v.abs() * dg) / (g * g);
        let dz_dz = -s0 * v.abs() / g;
        (
            dz_dv,
            dz_dz,
            p.bristle_damping_n_s_per_m * dz_dv + p.viscous_coefficient_n_s_per_m,
            s0 + p.bristle_damping_n_s_per_m * dz_dz,
        )
    }

    /// Returns `(ż [m/s], F [N])` at velocity `v` \[m/s\] and bristle deflection `z` \[m\].
    #[inline]
    pub fn rhs(&self, v: f64, z: f64) -> (f64, f64) {
        let p = &self.params;
        let dz = v - p.bristle_stiffness_n_per_m * v.abs() * z / self.stribeck_level(v);
        let f = p.bristle_stiffness_n_per_m * z
            + p.bristle_damping_n_s_per_m * dz
            + p.viscous_coefficient_n_s_per_m * v;
        (dz, f)
    }
}
