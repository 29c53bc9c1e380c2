//! Double-acting single-rod feed cylinder 70/50-2700, eq. (12), with friction (eq. 13) and end
//! stops.
//!
//! # Theory
//!
//! ```text
//! V_A = A_A x + V_0A,   V_B = A_B (L − x) + V_0B
//! ṗ_A = B_eff (Q_A − A_A ẋ) / V_A                             eq. (12a)
//! ṗ_B = B_eff (Q_B + A_B ẋ) / V_B                             eq. (12b)
//! m ẍ = p_A A_A − p_B A_B − F_f − F_ext + F_stop
//! F_stop = max(0, k_s (−x) − d_s ẋ)        for x < 0
//!        = −max(0, k_s (x − L) + d_s ẋ)     for x > L
//! ```
//!
//! `x` is the extension from the fully retracted end \[m\] (positive toward the rock), `F_f` the
//! LuGre friction of [`super::friction`] (steady state eq. 13), `F_ext > 0` an external force
//! resisting extension (the rock reaction through the drill). The end stops are one-sided stiff
//! spring-dampers that only push (the `max` keeps the damper from pulling the piston back).
//!
//! Port convention: `Q_A`, `Q_B` > 0 into the chambers from the valve.
//!
//! # Numerical form
//!
//! The chamber volumes are floored at `V_min = 1e-3 V_0` so that a stop penetration larger than
//! `V_0/A` (not reached with the default stiffness) cannot divide by zero; the floor is a guard,
//! not physics.

use serde::{Deserialize, Serialize};

use super::friction::{FrictionParams, LuGreFriction};
use crate::error::{all_of, check_non_negative, check_param, check_positive, ModelError, Problems};

/// Parameters of the feed cylinder, eqs. (12)-(13).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CylinderParams {
    /// Bore (piston) diameter \[m\]; `A_A = π D^2 / 4`, eq. (12a).
    pub bore_diameter_m: f64,
    /// Rod diameter \[m\]; `A_B = π (D^2 − d^2) / 4`, eq. (12b).
    pub rod_diameter_m: f64,
    /// L: stroke \[m\], eq. (12b).
    pub stroke_m: f64,
    /// V_0A: dead volume of side A incl. its line \[m^3\], eq. (12a).
    pub dead_volume_a_m3: f64,
    /// V_0B: dead volume of side B incl. its line \[m^3\], eq. (12b).
    pub dead_volume_b_m3: f64,
    /// B_eff: effective bulk modulus \[Pa\], eq. (12).
    pub bulk_modulus_pa: f64,
    /// m: moving mass (piston, rod, carriage and rock drill) \[kg\].
    pub moving_mass_kg: f64,
    /// Friction, eq. (13).
    pub friction: FrictionParams,
    /// k_s: end-stop stiffness \[N/m\].
    pub end_stop_stiffness_n_per_m: f64,
    /// d_s: end-stop damping \[N s/m\].
    pub end_stop_damping_n_s_per_m: f64,
}

impl Default for CylinderParams {
    fn default() -> Self {
        Self {
            // 70/50-2700, section II.E
            bore_diameter_m: 0.070,
            rod_diameter_m: 0.050,
            stroke_m: 2.7,
            // 0.5 L each: cylinder end caps and about 2 m of 1/2" hose to the valve
            dead_volume_a_m3: 0.5e-3,
            dead_volume_b_m3: 0.5e-3,
            // mineral oil with hoses
            bulk_modulus_pa: 1.0e9,
            // a 200 kg rock drill on a 400 kg cradle/carriage (mid-size rig order of magnitude)
            moving_mass_kg: 600.0,
            friction: FrictionParams::default(),
            // 1e8 N/m: 0.1 mm penetration per 10 kN, stop mode at 65 Hz
            end_stop_stiffness_n_per_m: 1.0e8,
            // about 0.3 of critical damping of the stop mode with 600 kg
            end_stop_damping_n_s_per_m: 1.5e5,
        }
    }
}

/// Rates and forces of the cylinder.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CylinderRates {
    /// dp_A/dt \[Pa/s\], eq. (12a).
    pub dp_a: f64,
    /// dp_B/dt \[Pa/s\], eq. (12b).
    pub dp_b: f64,
    /// dx/dt \[m/s\].
    pub dx: f64,
    /// dv/dt \[m/s^2\].
    pub dv: f64,
    /// dz/dt \[m/s\] (LuGre bristle state).
    pub dz: f64,
    /// F_f: friction force \[N\], opposing motion.
    pub friction_force: f64,
    /// F_stop: end-stop force \[N\], positive toward extension.
    pub stop_force: f64,
    /// p_A A_A − p_B A_B \[N\].
    pub hydraulic_force: f64,
}

/// Partial derivatives of the cylinder's rates ([`FeedCylinder::rhs`]) for the feed circuit's
/// analytic Jacobian; `q_a`, `q_b` are the chamber flows, whose own dependence on the
/// pressures the circuit adds.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CylinderPartials {
    /// ∂ṗ_A/∂Q_A = B/V_A \[Pa/m^3\].
    pub dpa_dqa: f64,
    /// ∂ṗ_A/∂x \[Pa/(s m)\] (the volume's change, 0 on the guard floor).
    pub dpa_dx: f64,
    /// ∂ṗ_A/∂v = −B A_A/V_A \[Pa/m\].
    pub dpa_dv: f64,
    /// ∂ṗ_B/∂Q_B = B/V_B \[Pa/m^3\].
    pub dpb_dqb: f64,
    /// ∂ṗ_B/∂x \[Pa/(s m)\].
    pub dpb_dx: f64,
    /// ∂ṗ_B/∂v = B A_B/V_B \[Pa/m\].
    pub dpb_dv: f64,
    /// ∂v̇/∂p_A = A_A/m \[m^2/kg\].
    pub dv_dpa: f64,
    /// ∂v̇/∂p_B = −A_B/m \[m^2/kg\].
    pub dv_dpb: f64,
    /// ∂v̇/∂x \[1/s^2\] (end stops).
    pub dv_dx: f64,
    /// ∂v̇/∂v \[1/s\] (friction and end stops).
    pub dv_dv: f64,
    /// ∂v̇/∂z \[1/s^2\] (friction).
    pub dv_dz: f64,
    /// ∂ż/∂v \[-\].
    pub dz_dv: f64,
    /// ∂ż/∂z \[1/s\].
    pub dz_dz: f64,
}

/// A validated feed cylinder.
#[derive(Debug, Clone, PartialEq)]
pub struct FeedCylinder {
    /// The parameters it was built from.
    pub params: CylinderParams,
    /// The friction model.
    pub friction: LuGreFriction,
    area_a: f64,
    area_b: f64,
}

impl FeedCylinder {
    /// Validates the parameters (`D > d > 0`, volumes and mass > 0).
    pub fn new(params: CylinderParams) -> Result<Self, ModelError> {
        let mut p = Problems::new();
        p.check(all_of([
            check_positive("bore_diameter_m", params.bore_diameter_m),
            check_positive("rod_diameter_m", params.rod_diameter_m),
            check_param(
                "rod_diameter_m",
                params.rod_diameter_m,
                params.rod_diameter_m < params.bore_diameter_m,
                "must be < bore_diameter_m",
            ),
            check_positive("stroke_m", params.stroke_m),
            check_positive("dead_volume_a_m3", params.dead_volume_a_m3),
            check_positive("dead_volume_b_m3", params.dead_volume_b_m3),
            check_positive("bulk_modulus_pa", params.bulk_modulus_pa),
            check_positive("moving_mass_kg", params.moving_mass_kg),
            check_positive(
                "end_stop_stiffness_n_per_m",
                params.end_stop_stiffness_n_per_m,
            ),
            check_non_negative(
                "end_stop_damping_n_s_per_m",
                params.end_stop_damping_n_s_per_m,
            ),
        ]));
        let friction =
            p.part(LuGreFriction::new(params.friction.clone()).map_err(|e| e.within("friction")));
        let q = std::f64::consts::FRAC_PI_4;
        p.build(|| {
            Some(Self {
                area_a: q * params.bore_diameter_m.powi(2),
                area_b: q * (params.bore_diameter_m.powi(2) - params.rod_diameter_m.powi(2)),
                friction: friction?,
                params,
            })
        })
    }

    /// A_A: piston-side area \[m^2\].
    pub fn area_a(&self) -> f64 {
        self.area_a
    }

    /// A_B: rod-side annulus area \[m^2\].
    pub fn area_b(&self) -> f64 {
        self.area_b
    }

    /// (V_A, V_B) \[m^3\] at position `x` \[m\], with the guard floor.
    #[inline]
    pub fn volumes(&self, x: f64) -> (f64, f64) {
        let p = &self.params;
        let va = (self.area_a * x + p.dead_volume_a_m3).max(1e-3 * p.dead_volume_a_m3);
        let vb =
            (self.area_b * (p.stroke_m - x) + p.dead_volume_b_m3).max(1e-3 * p.dead_volume_b_m3);
        (va, vb)
    }

    /// F_stop \[N\] at position `x` \[m\] and velocity `v` \[m/s\].
    #[inline]
    pub fn stop_force(&self, x: f64, v: f64) -> f64 {
        let p = &self.params;
        if x < 0.0 {
            (-p.end_stop_stiffness_n_per_m * x - p.end_stop_damping_n_s_per_m * v).max(0.0)
        } else if x > p.stroke_m {
            -(p.end_stop_stiffness_n_per_m * (x - p.stroke_m) + p.end_stop_damping_n_s_per_m * v)
                .max(0.0)
        } else {
            0.0
        }
    }

    /// (∂F_stop/∂x \[N/m\], ∂F_stop/∂v \[N s/m\]) of [`FeedCylinder::stop_force`]: `−k_s`, `−d_s`
    /// while a stop pushes, else 0.
    #[inline]
    pub fn stop_force_partials(&self, x: f64, v: f64) -> (f64, f64) {
        let p = &self.params;
        let pushing = if x < 0.0 {
            -p.end_stop_stiffness_n_per_m * x - p.end_stop_damping_n_s_per_m * v > 0.0
        } else if x > p.stroke_m {
            p.end_stop_stiffness_n_per_m * (x - p.stroke_m) + p.end_stop_damping_n_s_per_m * v > 0.0
        } else {
            false
        };
        if pushing {
            (-p.end_stop_stiffness_n_per_m, -p.end_stop_damping_n_s_per_m)
        } else {
            (0.0, 0.0)
        }
    }

    /// The partial derivatives of [`FeedCylinder::rhs`] at the same state and chamber flows.
    #[inline]
    pub fn partials(&self, x: f64, v: f64, z: f64, q_a: f64, q_b: f64) -> CylinderPartials {
        let p = &self.params;
        let b = p.bulk_modulus_pa;
        let raw_a = self.area_a * x + p.dead_volume_a_m3;
        let raw_b = self.area_b * (p.stroke_m - x) + p.dead_volume_b_m3;
        let (va, vb) = self.volumes(x);
        let dva_dx = if raw_a > 1e-3 * p.dead_volume_a_m3 {
            self.area_a
        } else {
            0.0
        };
        let dvb_dx = if raw_b > 1e-3 * p.dead_volume_b_m3 {
            -self.area_b
        } else {
            0.0
        };
        let dp_a = b * (q_a - self.area_a * v) / va;
        let dp_b = b * (q_b + self.area_b * v) / vb;
        let (dz_dv, dz_dz, df_dv, df_dz) = self.friction.partials(v, z);
        let (ds_dx, ds_dv) = self.stop_force_partials(x, v);
        let m = p.moving_mass_kg;
        CylinderPartials {
            dpa_dqa: b / va,
            dpa_dx: -dp_a * dva_dx / va,
            dpa_dv: -b * self.area_a / va,
            dpb_dqb: b / vb,
            dpb_dx: -dp_b * dvb_dx / vb,
            dpb_dv: b * self.area_b / vb,
            dv_dpa: self.area_a / m,
            dv_dpb: -self.area_b / m,
            dv_dx: ds_dx / m,
            dv_dv: (ds_dv - df_dv) / m,
            dv_dz: -df_dz / m,
            dz_dv,
            dz_dz,
        }
    }

    /// Rates for chamber pressures `p_a`, `p_b` \[Pa\], position `x` \[m\], velocity `v` \[m/s\],
    /// bristle state `z` \[m\], chamber flows `q_a`, `q_b` \[m^3/s\] and external force `f_ext` \[N\],
    /// eqs. (12)-(13).
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn rhs(
        &self,
        p_a: f64,
        p_b: f64,
        x: f64,
        v: f64,
        z: f64,
        q_a: f64,
        q_b: f64,
        f_ext: f64,
    ) -> CylinderRates {
        let p = &self.params;
        let (va, vb) = self.volumes(x);
        let (dz, friction_force) = self.friction.rhs(v, z);
        let stop_force = self.stop_force(x, v);
        let hydraulic_force = p_a * self.area_a - p_b * self.area_b;
        CylinderRates {
            dp_a: p.bulk_modulus_pa * (q_a - self.area_a * v) / va,
            dp_b: p.bulk_modulus_pa * (q_b + self.area_b * v) / vb,
            dx: v,
            dv: (hydraulic_force - friction_force - f_ext + stop_force) / p.moving_mass_kg,
            dz,
            friction_force,
            stop_force,
            hydraulic_force,
        }
    }
}
