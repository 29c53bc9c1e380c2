//! The damper between the rock-drill body and the shank (the drill end), and the drill end's
//! step with the damper and the piston solved together. See the module docs of
//! [`crate::hammer`], "Body and damper", for the equations.

use serde::{Deserialize, Serialize};

use super::piston::{Piston, PistonState};
use crate::error::{all_of, check_non_negative, ModelError};

/// Parameters of the damper between the rock-drill body and the shank (`percussion.damper`,
/// read under `rock.penetration = "indentation"`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DamperParams {
    /// k_d: the damper's stiffness \[N/m\].
    pub stiffness_n_per_m: f64,
    /// c_d: the damper's dashpot \[N s/m\].
    pub damping_n_s_per_m: f64,
    /// s_g: the shank's free travel toward the bit from the damper to the front stop of the
    /// rock drill's front head, which holds it back (and lifts the string when the feed
    /// retracts) with the damper's stiffness and dashpot \[m\].
    pub free_travel_m: f64,
}

impl Default for DamperParams {
    fn default() -> Self {
        Self {
            // 1 mm of compression under 50 kN of feed: the order of a hydraulic damper's
            // stroke under its feed force (docs/model/hammer.md, "Body and damper")
            stiffness_n_per_m: 5.0e7,
            // 0.72 of the Table I rod's impedance (69.0 kN s/m): a compressive wave returning
            // to the shank reflects (c - Z)/(c + Z) = -0.16 of its force, 97 % of its energy
            // goes into the damper
            damping_n_s_per_m: 5.0e4,
            // ten times a blow's shank travel (F T / Z = 0.5 mm at 175 kN, 200 us): the stop
            // engages when the feed retracts, not in drilling
            free_travel_m: 5.0e-3,
        }
    }
}

impl DamperParams {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), ModelError> {
        all_of([
            check_non_negative(
                "percussion.damper.stiffness_n_per_m",
                self.stiffness_n_per_m,
            ),
            check_non_negative(
                "percussion.damper.damping_n_s_per_m",
                self.damping_n_s_per_m,
            ),
            check_non_negative("percussion.damper.free_travel_m", self.free_travel_m),
        ])
    }
}

/// The damper on the string's grid `dt`: `δ = −x_d` its compression (the drill end's
/// displacement `x_d` in the body's frame, positive toward the bit), the force on the shank
/// (positive toward the bit) over a step ending at `x_e` from `x_s`:
///
/// ```text
/// F_d = max(0, k_d δ_e + c_d (δ_e − δ_s)/dt)           damper:     δ_e > 0
/// F_d = 0                                               free:       −s_g ≤ δ_e ≤ 0
/// F_d = min(0, k_d (δ_e + s_g) + c_d (δ_e − δ_s)/dt)    front stop: δ_e < −s_g
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Damper {
    /// The parameters it was built from.
    pub params: DamperParams,
    dt: f64,
}

/// What the drill end's step solved: the piston's and the damper's forces held over it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EndForces {
    /// F_p: the piston's contact force \[N\].
    pub piston_n: f64,
    /// F_d: the damper's force on the shank \[N\].
    pub damper_n: f64,
}

impl Damper {
    /// The damper of `params` on steps of `dt` \[s\].
    pub fn new(params: DamperParams, dt: f64) -> Result<Self, ModelError> {
        params.validate()?;
        Ok(Self { params, dt })
    }

    /// `(K, B)` of `F_d = B − K x_e` on the damper (`stop` false) or the front stop, from
    /// the drill end at `x_s` at the step's start: `K = k_d + c_d/dt`, `B = c_d x_s / dt`
    /// (`+ k_d s_g` on the stop).
    #[inline]
    fn affine(&self, x_s: f64, stop: bool) -> (f64, f64) {
        let c = self.params.damping_n_s_per_m / self.dt;
        let k = self.params.stiffness_n_per_m;
        let b = c * x_s
            + if stop {
                k * self.params.free_travel_m
            } else {
                0.0
            };
        (k + c, b)
    }

    /// Whether the force `f` \[N\] with the drill end at `x_e` \[m\] holds on the damper or
    /// the stop: in its range of `x_e`, pushing (damper) or pulling (stop).
    #[inline]
    fn holds(&self, stop: bool, x_e: f64, f: f64) -> bool {
        if stop {
            x_e > self.params.free_travel_m && f < 0.0
        } else {
            x_e < 0.0 && f > 0.0
        }
    }

    /// The force on the shank over a step from `x_s` to `x_e` \[m\] (drill-end displacements).
    #[inline]
    pub fn force(&self, x_s: f64, x_e: f64) -> f64 {
        [false, true]
            .into_iter()
            .map(|stop| {
                let (k, b) = self.affine(x_s, stop);
                (stop, b - k * x_e)
            })
            .find(|&(stop, f)| self.holds(stop, x_e, f))
            .map_or(0.0, |(_, f)| f)
    }

    /// E_d: the springs' energy with the drill end at `x` \[J\]: `k_d δ² / 2` on the damper,
    /// `k_d (δ + s_g)² / 2` on the stop.
    #[inline]
    pub fn stored_j(&self, x: f64) -> f64 {
        let d = (-x).max(0.0) + (x - self.params.free_travel_m).max(0.0);
        0.5 * self.params.stiffness_n_per_m * d * d
    }
}

/// The drill end's forces over a step: the drill end ends at `x_free + (F_p + F_d) g_x`
/// (`x_free` \[m\] with no force at the drill end, `g_x` \[m/N\] its response, [`super::DrillEnd`]);
/// the damper (from `x_s`, if any) and the piston (if in play) hold each their law at the
/// step's end. With the damper (or the front stop) in contact the drill end is
/// `x_e = (x_free + g B + g F_p) / (1 + g K)`: the piston sees a drill end of response
/// `g/(1 + g K)`; the damper is out when that gives no compression or no force, the stop when
/// it gives no travel beyond `s_g` or no pull. Allocation-free.
#[inline]
pub fn end_forces(
    piston: Option<(&Piston, &PistonState)>,
    damper: Option<(&Damper, f64)>,
    x_free: f64,
    g: f64,
) -> EndForces {
    let piston_force = |x: f64, g: f64| piston.map_or(0.0, |(p, st)| p.contact_force(st, x, g));
    for stop in [false, true] {
        let Some((d, x_s)) = damper else { break };
        let (k, b) = d.affine(x_s, stop);
        let s = 1.0 + g * k;
        let (x_on, g_on) = ((x_free + g * b) / s, g / s);
        let f_p = piston_force(x_on, g_on);
        let x_e = x_on + g_on * f_p;
        let f_d = b - k * x_e;
        if d.holds(stop, x_e, f_d) {
            return EndForces {
                piston_n: f_p,
                damper_n: f_d,
            };
        }
    }
    EndForces {
        piston_n: piston_force(x_free, g),
        damper_n: 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On a drill end of response `g` (a rod of impedance `Z = dt / g` at rest), a drill end
    /// moving toward the body at `v` with no force would end at `x_s − v dt`; with the damper
    /// (a dashpot `c` only) the force is `c v_e` with `v_e = v − F g / dt`, so
    /// `F = c v Z / (c + Z)`: the closed form, to rounding.
    #[test]
    fn a_dashpot_damper_on_a_rod_end_takes_the_force_of_the_impedances_in_series() {
        let dt = 1e-6;
        let z = 69.0e3;
        let c = 5.0e4;
        let d = Damper::new(
            DamperParams {
                stiffness_n_per_m: 0.0,
                damping_n_s_per_m: c,
                free_travel_m: 5e-3,
            },
            dt,
        )
        .unwrap();
        let (x_s, v) = (-1e-4, 2.0);
        let f = end_forces(None, Some((&d, x_s)), x_s - v * dt, dt / z);
        let expect = c * v * z / (c + z);
        assert!(
            (f.damper_n - expect).abs() <= 1e-9 * expect,
            "damper force {} N, expected {expect} N (tol 1e-9 relative, rounding)",
            f.damper_n
        );
        // moving away from the body: no force (compression only)
        let f = end_forces(None, Some((&d, x_s)), x_s + v * dt, dt / z);
        assert_eq!(f.damper_n, 0.0, "a damper pulling on the shank");
        // beyond the free travel the front stop pulls it back: the same series impedances
        let x_s = 6e-3;
        let f = end_forces(None, Some((&d, x_s)), x_s + v * dt, dt / z);
        assert!(
            (f.damper_n + expect).abs() <= 1e-9 * expect,
            "front-stop force {} N, expected {} N (tol 1e-9 relative)",
            f.damper_n,
            -expect
        );
        // the drill end where the step ends under that force
        let x_e = x_s + v * dt + f.damper_n * dt / z;
        let again = d.force(x_s, x_e);
        assert!(
            (again - f.damper_n).abs() <= 1e-9 * expect,
            "Damper::force at the step's end {again} N, the solved force {} N",
            f.damper_n
        );
    }

    #[test]
    fn damper_parameters_out_of_range_are_refused_naming_the_key() {
        let e = DamperParams {
            damping_n_s_per_m: -1.0,
            ..Default::default()
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("percussion.damper.damping_n_s_per_m") && e.contains("-1"),
            "{e}"
        );
    }
}
