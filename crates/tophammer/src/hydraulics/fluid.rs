//! Oil with entrained air and a vapour-pressure floor: the pressure-dependent effective bulk
//! modulus of every chamber of the circuits.
//!
//! # Theory
//!
//! A homogeneous mixture of liquid and gas bubbles. The bubbles hold entrained air and
//! saturated vapour (Dalton): the air's partial pressure is `P − p_v`, with `P = p + p_atm`
//! the absolute pressure and `p_v` the vapour pressure; the air follows a polytropic law of
//! index `n`. Per unit volume of liquid at atmospheric pressure the mixture occupies
//!
//! ```text
//! v(p) = e^(−p/B_l) + α ((p_atm − p_v) / (P − p_v))^(1/n)
//! ```
//!
//! (`α` the gas volume per liquid volume at atmospheric pressure, `B_l` the liquid's bulk
//! modulus, the chamber's `bulk_modulus_pa`, which includes the hoses' compliance). Its
//! density is `ρ = ρ_0 / v` and its effective bulk modulus
//!
//! ```text
//! B_eff(p) = −v / (dv/dp) = v / ( e^(−p/B_l)/B_l + α ((p_atm − p_v)/(P − p_v))^(1/n) / (n (P − p_v)) )
//! ```
//!
//! Every chamber obeys `ṗ = B_eff(p)/V (ΣQ − V̇)`, which conserves the chamber's mixture mass
//! `ρ(p) V` for any `B_eff(p)` (volumetric flows measured at the chamber's own state), so the
//! pressure follows from the fluid in the chamber and nothing is clipped. As `P → p_v` the air
//! term dominates and `B_eff → n (P − p_v)`: the pressure approaches the vapour pressure
//! exponentially in the volume's growth and never reaches it, while the volume the chamber
//! cannot fill becomes a cavity of gas; the cavity is refilled by the volume that flows in.
//! At high pressure the air is compressed away and `B_eff → B_l`.
//!
//! Formulation: the mixture density of Simscape's isothermal-liquid domain with entrained
//! air (`ρ_mix`, air fraction at atmospheric pressure, polytropic index; MathWorks, *Isothermal
//! Liquid Properties (IL)*), with the gas at the partial pressure `P − p_v` so that the
//! vapour pressure bounds the pressure; the Modelica/MapleSim hydraulics library's chamber
//! uses the same air law (relative gas content 0.005). Hopsan's volumes instead clip the
//! pressure at zero, which creates fluid; this law does not.
//!
//! Not modelled: air release and absorption over time (the air content is fixed), the
//! dissolved air, thermal effects.
//!
//! # Numerical form
//!
//! The circuits compute each chamber's rate with `B_l` and scale it by
//! `φ(p) = B_eff(p)/B_l` ([`Fluid::stiffness_ratio`]); the Jacobian row is scaled by `φ` and
//! gains `f_l φ'(p)` on its diagonal. An iterate of the implicit solver below the floor is
//! evaluated at `P − p_v = 1e-6 (p_atm − p_v)` (a guard, not physics), so it stays finite
//! and is driven back.

use serde::{Deserialize, Serialize};

use crate::error::{all_of, check_param, check_positive, ModelError};

/// Parameters of the oil's gas content and vapour pressure, shared by a circuit's chambers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FluidParams {
    /// α: entrained gas volume per liquid volume at atmospheric pressure \[-\].
    pub entrained_air_fraction: f64,
    /// n: polytropic index of the gas \[-\] (1 isothermal, 1.4 adiabatic).
    pub polytropic_index: f64,
    /// p_atm: absolute pressure of gauge zero \[Pa\].
    pub atmospheric_pressure_pa: f64,
    /// p_v: vapour pressure, absolute \[Pa\]: the floor of every chamber pressure.
    pub vapour_pressure_pa: f64,
}

impl Default for FluidParams {
    fn default() -> Self {
        Self {
            // 0.05 % free air: well-deaerated oil in a closed circuit (0.1-1 % is the range
            // of the literature; Simscape's and the Modelica hydraulics' default is 0.5 %);
            // B_eff/B_l (1 GPa) is 0.17 at gauge zero, 0.88 at 5 bar, 0.99 at 20 bar
            entrained_air_fraction: 5.0e-4,
            // isothermal: bubbles small enough to exchange heat with the oil (Simscape default)
            polytropic_index: 1.0,
            // standard atmosphere
            atmospheric_pressure_pa: 101_325.0,
            // of the order of kPa absolute (docs/sources.md): mineral oil's own vapour and
            // its light fractions at 40-60 °C
            vapour_pressure_pa: 2.0e3,
        }
    }
}

/// A validated fluid: the effective bulk modulus law of the module doc.
#[derive(Debug, Clone, PartialEq)]
pub struct Fluid {
    /// The parameters it was built from.
    pub params: FluidParams,
    /// p_atm − p_v \[Pa\]: the gas's partial pressure at gauge zero.
    gas_reference: f64,
    inv_n: f64,
}

impl Fluid {
    /// Validates `0 < α < 1`, `n ≥ 1`, `0 < p_v < p_atm`.
    pub fn new(params: FluidParams) -> Result<Self, ModelError> {
        let a = params.entrained_air_fraction;
        all_of([
            check_param(
                "entrained_air_fraction",
                a,
                a > 0.0 && a < 1.0,
                "must be in (0, 1): with no gas nothing bounds the pressure below",
            ),
            check_param(
                "polytropic_index",
                params.polytropic_index,
                params.polytropic_index >= 1.0 && params.polytropic_index <= 1.4,
                "must be in [1, 1.4] (isothermal to adiabatic air)",
            ),
            check_positive("vapour_pressure_pa", params.vapour_pressure_pa),
            check_positive(
                "atmospheric_pressure_pa - vapour_pressure_pa",
                params.atmospheric_pressure_pa - params.vapour_pressure_pa,
            ),
        ])?;
        Ok(Self {
            gas_reference: params.atmospheric_pressure_pa - params.vapour_pressure_pa,
            inv_n: 1.0 / params.polytropic_index,
            params,
        })
    }

    /// p_v − p_atm \[Pa\]: the vapour pressure as a gauge pressure, the floor of every chamber.
    pub fn floor_gauge_pa(&self) -> f64 {
        -self.gas_reference
    }

    /// `(p, P − p_v, α (p_ref/(P − p_v))^(1/n), guarded)`: the gauge pressure and the gas's
    /// partial pressure (both on the guard if below it) and the gas volume per unit liquid
    /// volume, at gauge pressure `p`.
    #[inline]
    fn gas(&self, p: f64) -> (f64, f64, f64, bool) {
        let raw = p + self.gas_reference;
        let floor = 1e-6 * self.gas_reference;
        let guarded = raw < floor;
        let (p, pg) = if guarded {
            (floor - self.gas_reference, floor)
        } else {
            (p, raw)
        };
        let ratio = self.gas_reference / pg;
        let r = if self.inv_n == 1.0 {
            ratio
        } else {
            ratio.powf(self.inv_n)
        };
        (p, pg, self.params.entrained_air_fraction * r, guarded)
    }

    /// v(p) \[-\]: mixture volume per unit liquid volume at atmospheric pressure; the density
    /// relative to the liquid's at gauge zero is `1/v`.
    pub fn specific_volume(&self, p: f64, b_l: f64) -> f64 {
        let (p, _, gas, _) = self.gas(p);
        (-p / b_l).exp() + gas
    }

    /// φ = B_eff(p)/B_l \[-\] at gauge pressure `p` \[Pa\] for liquid bulk modulus `b_l` \[Pa\].
    #[inline]
    pub fn stiffness_ratio(&self, p: f64, b_l: f64) -> f64 {
        self.ratio_and_slope(p, b_l).0
    }

    /// `(φ, dφ/dp [1/Pa])`; the slope is 0 on the guard.
    #[inline]
    pub fn ratio_and_slope(&self, p: f64, b_l: f64) -> (f64, f64) {
        let (p, pg, gas, guarded) = self.gas(p);
        let liquid = (-p / b_l).exp();
        let v = liquid + gas;
        // D = −B_l dv/dp = e^(−p/B_l) + B_l α r/(n P_g)
        let d = liquid + b_l * gas * self.inv_n / pg;
        let phi = v / d;
        if guarded {
            return (phi, 0.0);
        }
        // dφ/dp = (v' D − v D')/D^2 with v' = −D/B_l
        let dd = -liquid / b_l - b_l * gas * self.inv_n * (1.0 + self.inv_n) / (pg * pg);
        (phi, -1.0 / b_l - v * dd / (d * d))
    }
}

/// The chambers of a circuit: `(index in the state vector, liquid bulk modulus [Pa])`, with the
/// fluid that scales their rates.
#[derive(Debug, Clone, PartialEq)]
pub struct Chambers<const K: usize> {
    /// The fluid.
    pub fluid: Fluid,
    /// `(state index, B_l [Pa])` of each pressure state.
    pub chambers: [(usize, f64); K],
}

impl<const K: usize> Chambers<K> {
    /// Scales each chamber's rate `dy[i]`, computed with `B_l`, to `B_eff(y[i])`.
    #[inline]
    pub fn scale_rates(&self, y: &[f64], dy: &mut [f64]) {
        for &(i, b) in &self.chambers {
            dy[i] *= self.fluid.stiffness_ratio(y[i], b);
        }
    }

    /// Turns the Jacobian `jac` (row-major, `n` columns) of the rates computed with `B_l`,
    /// `dy_l`, into that of the scaled rates: row `i` times `φ`, plus `dy_l[i] φ'` on the
    /// diagonal.
    #[inline]
    pub fn scale_jacobian(&self, y: &[f64], dy_l: &[f64], jac: &mut [f64], n: usize) {
        for &(i, b) in &self.chambers {
            let (phi, slope) = self.fluid.ratio_and_slope(y[i], b);
            for e in &mut jac[i * n..(i + 1) * n] {
                *e *= phi;
            }
            jac[i * n + i] += dy_l[i] * slope;
        }
    }
}
