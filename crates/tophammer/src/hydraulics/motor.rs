//! Constant-displacement rotation motor with port volumes and rotating inertia, eqs. (9)-(11).
//!
//! # Theory
//!
//! ```text
//! Q_M = V_M n_M + C_M Δp,   Δp = p_A − p_B                    eq. (9)
//! T_M = Δp V_M                                                eq. (10)
//! ṗ_A = B_eff (Q_A − Q_M) / V_a                               eq. (11a)
//! ṗ_B = B_eff (Q_M + Q_B) / V_b                               eq. (11b)
//! J ṅ_M = T_M − T_load − b n_M                                 (rotation, not in the paper)
//! φ̇ = n_M
//! ```
//!
//! `Q_M` is the flow through the motor from port A to port B (the motor has no external
//! leakage, so its internal leakage `C_M Δp` also goes A→B). `J` is the inertia of motor,
//! rotation gear and drill string referred to the motor shaft; `b` a viscous drag of bearings
//! and gear. `T_load > 0` resists rotation in the positive (A-fed) direction.
//!
//! Port convention: `Q_A`, `Q_B` > 0 into the motor's port lines from the valve.
//!
//! Steady state (ṅ_M = 0, ṗ = 0): `n_M = (Q_A − C_M Δp)/V_M`, `Δp V_M = T_load + b n_M`.

use serde::{Deserialize, Serialize};

use crate::error::{all_of, check_non_negative, check_positive, ModelError};
use crate::units::cm3_per_rev_to_m3_per_rad;

/// Parameters of the rotation motor and the rotating inertia, eqs. (9)-(11).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MotorParams {
    /// V_M: displacement \[m^3/rad\], eq. (9).
    pub displacement_m3_per_rad: f64,
    /// C_M: internal leakage coefficient \[m^3/(s·Pa)\], eq. (9).
    pub leakage_m3_per_s_per_pa: f64,
    /// V_a: volume of line and port A \[m^3\], eq. (11a).
    pub port_volume_a_m3: f64,
    /// V_b: volume of line and port B \[m^3\], eq. (11b).
    pub port_volume_b_m3: f64,
    /// B_eff: effective bulk modulus \[Pa\], eq. (11).
    pub bulk_modulus_pa: f64,
    /// J: inertia of motor, rotation gear and drill string at the motor shaft \[kg m^2\].
    pub inertia_kg_m2: f64,
    /// b: viscous drag of bearings and gear \[N m s/rad\].
    pub viscous_friction_n_m_s_per_rad: f64,
}

impl Default for MotorParams {
    fn default() -> Self {
        Self {
            // 400 cm^3/rev: a low-speed high-torque rotation motor; 344 N m at the 54 bar median
            // rotation pressure of production rigs, 200 rpm at 80 L/min
            displacement_m3_per_rad: cm3_per_rev_to_m3_per_rad(400.0),
            // 2 L/min internal leakage at 200 bar
            leakage_m3_per_s_per_pa: 1.7e-12,
            // 1 L each: about 4 m of 3/4" hose between valve and drifter
            port_volume_a_m3: 1.0e-3,
            port_volume_b_m3: 1.0e-3,
            // hoses lower the oil's 1.4 GPa
            bulk_modulus_pa: 1.0e9,
            // 3.25 m rod of 64/44 mm steel tube 0.033 kg m^2, plus shank, gear and motor rotor
            inertia_kg_m2: 0.15,
            // 10 N m of drag at 200 rpm
            viscous_friction_n_m_s_per_rad: 0.5,
        }
    }
}

/// Rates and outputs of the motor.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MotorRates {
    /// dp_A/dt \[Pa/s\], eq. (11a).
    pub dp_a: f64,
    /// dp_B/dt \[Pa/s\], eq. (11b).
    pub dp_b: f64,
    /// dn_M/dt \[rad/s^2\].
    pub domega: f64,
    /// Q_M \[m^3/s\], eq. (9).
    pub q_motor: f64,
    /// T_M \[N m\], eq. (10).
    pub torque: f64,
}

/// Partial derivatives of the motor's rates ([`RotationMotor::rhs`], linear) for the rotation
/// circuit's analytic Jacobian; the line flows' own dependence on the pressures the circuit
/// adds.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MotorPartials {
    /// ∂ṗ_A/∂Q_A = B/V_a \[Pa/m^3\].
    pub dpa_dqa: f64,
    /// ∂ṗ_A/∂p_A = −B C_M/V_a \[1/s\]; ∂ṗ_A/∂p_B is its negative.
    pub dpa_dpa: f64,
    /// ∂ṗ_A/∂n_M = −B V_M/V_a \[Pa\].
    pub dpa_domega: f64,
    /// ∂ṗ_B/∂Q_B = B/V_b \[Pa/m^3\].
    pub dpb_dqb: f64,
    /// ∂ṗ_B/∂p_A = B C_M/V_b \[1/s\]; ∂ṗ_B/∂p_B is its negative.
    pub dpb_dpa: f64,
    /// ∂ṗ_B/∂n_M = B V_M/V_b \[Pa\].
    pub dpb_domega: f64,
    /// ∂ṅ_M/∂p_A = V_M/J \[m^3/(kg m^2)\]; ∂ṅ_M/∂p_B is its negative.
    pub domega_dpa: f64,
    /// ∂ṅ_M/∂n_M = −b/J \[1/s\].
    pub domega_domega: f64,
}

/// A validated rotation motor.
#[derive(Debug, Clone, PartialEq)]
pub struct RotationMotor {
    /// The parameters it was built from.
    pub params: MotorParams,
}

impl RotationMotor {
    /// Validates the parameters.
    pub fn new(params: MotorParams) -> Result<Self, ModelError> {
        all_of([
            check_positive("displacement_m3_per_rad", params.displacement_m3_per_rad),
            check_non_negative("leakage_m3_per_s_per_pa", params.leakage_m3_per_s_per_pa),
            check_positive("port_volume_a_m3", params.port_volume_a_m3),
            check_positive("port_volume_b_m3", params.port_volume_b_m3),
            check_positive("bulk_modulus_pa", params.bulk_modulus_pa),
            check_positive("inertia_kg_m2", params.inertia_kg_m2),
            check_non_negative(
                "viscous_friction_n_m_s_per_rad",
                params.viscous_friction_n_m_s_per_rad,
            ),
        ])?;
        Ok(Self { params })
    }

    /// The partial derivatives of [`RotationMotor::rhs`] (constants: the motor is linear).
    pub fn partials(&self) -> MotorPartials {
        let m = &self.params;
        let b = m.bulk_modulus_pa;
        MotorPartials {
            dpa_dqa: b / m.port_volume_a_m3,
            dpa_dpa: -b * m.leakage_m3_per_s_per_pa / m.port_volume_a_m3,
            dpa_domega: -b * m.displacement_m3_per_rad / m.port_volume_a_m3,
            dpb_dqb: b / m.port_volume_b_m3,
            dpb_dpa: b * m.leakage_m3_per_s_per_pa / m.port_volume_b_m3,
            dpb_domega: b * m.displacement_m3_per_rad / m.port_volume_b_m3,
            domega_dpa: m.displacement_m3_per_rad / m.inertia_kg_m2,
            domega_domega: -m.viscous_friction_n_m_s_per_rad / m.inertia_kg_m2,
        }
    }

    /// Rates for port pressures `p_a`, `p_b` \[Pa\], speed `omega` \[rad/s\], line flows `q_a`,
    /// `q_b` \[m^3/s\] and load torque `t_load` \[N m\], eqs. (9)-(11).
    #[inline]
    pub fn rhs(
        &self,
        p_a: f64,
        p_b: f64,
        omega: f64,
        q_a: f64,
        q_b: f64,
        t_load: f64,
    ) -> MotorRates {
        let m = &self.params;
        let dp = p_a - p_b;
        let q_motor = m.displacement_m3_per_rad * omega + m.leakage_m3_per_s_per_pa * dp;
        let torque = dp * m.displacement_m3_per_rad;
        MotorRates {
            dp_a: m.bulk_modulus_pa * (q_a - q_motor) / m.port_volume_a_m3,
            dp_b: m.bulk_modulus_pa * (q_motor + q_b) / m.port_volume_b_m3,
            domega: (torque - t_load - m.viscous_friction_n_m_s_per_rad * omega) / m.inertia_kg_m2,
            q_motor,
            torque,
        }
    }
}
