//! The bit-rock contact law at the bit end of the drill string.
//!
//! # Theory
//!
//! The string model carries the bit-rock boundary as a linear spring and damper `(k_m, d_m)`
//! built into its modal matrices (`ReducedString::with_boundary`). The rock under the bit has
//! `(k, d)` (`RockProfile::at`), and the force of the rock on the bit, compression positive
//! (`u_b`, `v_b` the bit's displacement and velocity, positive into the rock), is
//!
//! ```text
//! f_lin = k u_b + d v_b
//! linear:      f_c = f_lin                  (the rock can pull the bit: the paper's boundary)
//! unilateral:  f_c = max(0, f_lin)          (the rock only pushes; when f_lin < 0 the bit end
//!                                            is free: it has lifted off the rock)
//! ```
//!
//! The rock surface is at `u_b = 0` in the string's frame, which advances with the feed: the
//! penetration itself is eq. (29)'s (carried by the feed cylinder), so the string's static
//! position under a feed force `F` is `u_b = F/k` into the rock; a blow's rebound or the ringing
//! of the string between blows lifts the bit off when its tension exceeds that preload, and the
//! feed brings it back.
//!
//! # Numerical form
//!
//! The string model keeps its built-in boundary; the difference is an extra bit-end force
//! `F_bit` held over each step, `F_bit = (k_m u_b + d_m v_b) − f_c`.
//!
//! - linear: `F_bit = −(dk u_b + dd v_b)` from the bit's motion at the start of the step
//!   (explicit, one step of lag; `dk = k − k_m`, `dd = d − d_m` are small, below
//!   `drilling.boundary_update_rel`);
//! - unilateral: implicit. An explicit cancellation is inaccurate here: the bit node's time
//!   constant on the built-in damper, `m/d_m` (about 50 ns on the paper's mesh), is far below
//!   the step (1 us), so within a step the damper holds the node to `F_bit/d_m` and a force
//!   from the last step reflects only part of the wave as from a free end (R = −0.6 instead of
//!   −1 in the test). The state after a step is linear in `F_bit`:
//!   `z(F) = z(F_g) + (F − F_g) z_1`, `u_b(F) = u_b(F_g) + (F − F_g) g_u` (same for `v_b`),
//!   with `z_1` the response of one step to a unit bit force from rest (computed once per
//!   string model, allocation-free afterwards). The step is taken with the last step's force
//!   `F_g`; then `F` is solved so that the law holds at the end of the step, first in contact
//!   (`F = dk' u_b(F) + dd' v_b(F)`, `dk' = k_m − k`; kept if `f_lin(F) ≥ 0`), else lifted off
//!   (`F = k_m u_b(F) + d_m v_b(F)`, the built-in boundary cancelled), and the state is
//!   corrected by `(F − F_g) z_1`.
//!
//! In contact with the rock of the model (`k = k_m`, `d = d_m`) `F_bit = 0` under both laws, so
//! they agree bit for bit in compression. Tested against 1D theory (a free end reflects
//! with R = −1), a string model built with a free bit end, and the linear law.

use serde::{Deserialize, Serialize};

use crate::drill_string::{DrillStringModel, Family, StringInputs, StringModel};
use crate::error::{check_param, ModelError};

/// The bit-rock contact law (`rock.bit_contact`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BitContact {
    /// The paper's linear spring and damper, also in tension (default: the paper's results).
    #[default]
    Linear,
    /// Compression only: the bit end is free while the linear law would pull it.
    Unilateral,
}

/// The forces of [`BitContact::forces`] at one instant.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ContactForces {
    /// F_bit: extra axial force on the bit end of the string model \[N\] (positive into the
    /// rock; `StringInputs::bit_axial_force_n`).
    pub bit_input_n: f64,
    /// f_c: force of the rock on the bit \[N\] (compression positive).
    pub rock_force_n: f64,
    /// Whether the linear law is tensile (`f_lin < 0`): poor contact.
    pub tensile: bool,
}

impl BitContact {
    /// The forces at bit displacement `u` \[m\] and velocity `v` \[m/s\] (positive into the rock),
    /// with `(k_m, d_m)` the string model's built-in boundary and `(k, d)` the rock's
    /// \[N/m, N s/m\].
    #[inline]
    pub fn forces(self, u: f64, v: f64, model: (f64, f64), rock: (f64, f64)) -> ContactForces {
        let f_model = model.0 * u + model.1 * v;
        let f_lin = rock.0 * u + rock.1 * v;
        let f_c = match self {
            BitContact::Linear => f_lin,
            BitContact::Unilateral => f_lin.max(0.0),
        };
        ContactForces {
            bit_input_n: f_model - f_c,
            rock_force_n: f_c,
            tensile: f_lin < 0.0,
        }
    }
}

/// The unilateral law needs every axial mode of `model`: the kept modes of a stiff boundary
/// cannot represent a free bit end (a 50-of-95-mode basis puts a spurious wave of half the
/// incident amplitude at the gauge, `tests/rock_contact.rs`).
pub fn check_modes(law: BitContact, model: &DrillStringModel) -> Result<(), ModelError> {
    let all = model.modes.family(Family::Axial).shapes.ncols();
    let kept = model.reduced.kept_counts()[0];
    check_param(
        "drill_string.modes.axial",
        kept as f64,
        law == BitContact::Linear || kept == all,
        &format!(
            "must be {all} (every axial mode) with rock.bit_contact = \"unilateral\": the kept \
             modes of the stiff rock boundary cannot represent a free bit end"
        ),
    )
}

/// The bit end's changing part: its motion at the end of the last step and the force held
/// over the next (unilateral). `Clone` and serialisable: part of a run's state.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct BitMotion {
    /// u_b: bit displacement \[m\] (positive into the rock).
    pub u: f64,
    /// v_b: bit velocity \[m/s\].
    pub v: f64,
    /// F_bit held over the next step under the unilateral law \[N\].
    pub force: f64,
}

/// The bit end of a running string under a [`BitContact`] law: the string model's boundary,
/// (unilateral) the unit response of the string model in force, and the bit's motion
/// ([`BitMotion`], which a run keeps in its state between calls).
#[derive(Debug, Clone)]
pub struct BitEnd<St> {
    law: BitContact,
    i_u: usize,
    i_v: usize,
    model_kd: (f64, f64),
    /// z_1 and its (g_u, g_v) (unilateral only).
    unit: Option<(St, f64, f64)>,
    /// The bit's motion and held force.
    pub motion: BitMotion,
}

impl<St: Clone> BitEnd<St> {
    /// The bit end of `string` at rest (`u_b = v_b = 0`).
    pub fn new<S: StringModel<State = St>>(law: BitContact, string: &S) -> Self {
        let out = |n: &str| {
            string
                .output_index(n)
                .expect("standard output of the string")
        };
        let mut b = Self {
            law,
            i_u: out("string.bit.displacement"),
            i_v: out("string.bit.velocity"),
            model_kd: (0.0, 0.0),
            unit: None,
            motion: BitMotion::default(),
        };
        b.set_model(string);
        b
    }

    /// After the string model was replaced (re-projected for a new boundary): its boundary and
    /// (unilateral) its unit response; allocates (once per model).
    pub fn set_model<S: StringModel<State = St>>(&mut self, string: &S) {
        let b = string.boundary();
        self.model_kd = (b.k_axial_n_per_m, b.d_axial_n_s_per_m);
        if self.law == BitContact::Unilateral {
            let mut z1 = string.zero_state();
            let unit = StringInputs {
                bit_axial_force_n: 1.0,
                ..Default::default()
            };
            string.step(&mut z1, &unit);
            let g_u = string.output(&z1, &unit, self.i_u);
            let g_v = string.output(&z1, &unit, self.i_v);
            self.unit = Some((z1, g_u, g_v));
        }
    }

    /// F_bit: the extra bit-end force to hold over the next step \[N\], for the rock's `(k, d)`.
    #[inline]
    pub fn input(&self, rock: (f64, f64)) -> f64 {
        match self.law {
            // on the model's own rock the law's force is the model's: nothing to add (the
            // same 0 as the subtraction below gives, without its arithmetic at every step)
            BitContact::Linear if self.on_model_rock(rock) => 0.0,
            BitContact::Linear => {
                let m = &self.motion;
                self.law.forces(m.u, m.v, self.model_kd, rock).bit_input_n
            }
            BitContact::Unilateral => self.motion.force,
        }
    }

    /// Whether the rock's `(k, d)` are the string model's own boundary, so that the linear law
    /// adds no bit force.
    #[inline]
    pub fn on_model_rock(&self, rock: (f64, f64)) -> bool {
        rock == self.model_kd
    }

    /// After `string` stepped `state` with `inputs` (whose `bit_axial_force_n` was
    /// [`BitEnd::input`]), with `(u, v)` the bit's displacement and velocity it reached (the
    /// outputs `string.bit.displacement` and `string.bit.velocity`): unilateral, corrects the
    /// step so that the law holds at its end (updating `state` and
    /// `inputs.bit_axial_force_n`). Returns the forces at the end of the step and whether
    /// `state` was corrected. Allocation-free.
    #[inline]
    pub fn after_step<S: StringModel<State = St>>(
        &mut self,
        string: &S,
        state: &mut St,
        inputs: &mut StringInputs,
        rock: (f64, f64),
        (u, v): (f64, f64),
    ) -> (ContactForces, bool) {
        let mut corrected = false;
        let (u, v) = match &self.unit {
            Some((z1, g_u, g_v)) => {
                let f_g = inputs.bit_axial_force_n;
                let (km, dm) = self.model_kd;
                // δ such that F_g + δ = a (u + δ g_u) + b (v + δ g_v), for the spring and
                // damper (a, b) the force must cancel
                let solve = |a: f64, b: f64| (a * u + b * v - f_g) / (1.0 - a * g_u - b * g_v);
                let f_lin = |d: f64| rock.0 * (u + d * g_u) + rock.1 * (v + d * g_v);
                let d_contact = solve(km - rock.0, dm - rock.1);
                let delta = if f_lin(d_contact) >= 0.0 {
                    d_contact
                } else {
                    solve(km, dm)
                };
                if delta != 0.0 {
                    string.add_scaled(state, z1, delta);
                    inputs.bit_axial_force_n = f_g + delta;
                    corrected = true;
                }
                self.motion.force = inputs.bit_axial_force_n;
                (u + delta * g_u, v + delta * g_v)
            }
            None => (u, v),
        };
        (self.observe((u, v), rock), corrected)
    }

    /// Takes `(u, v)` as the bit's motion at the end of a step that needed no correction (any
    /// step of the linear law; [`BitEnd::after_step`] calls it) and returns the forces there.
    #[inline]
    pub fn observe(&mut self, (u, v): (f64, f64), rock: (f64, f64)) -> ContactForces {
        self.motion.u = u;
        self.motion.v = v;
        self.forces_at((u, v), rock)
    }

    /// The contact law.
    pub fn law(&self) -> BitContact {
        self.law
    }

    /// The forces at bit displacement and velocity `(u, v)` under the law, with the string
    /// model in force (e.g. for a state not reached by a step).
    #[inline]
    pub fn forces_at(&self, (u, v): (f64, f64), rock: (f64, f64)) -> ContactForces {
        self.law.forces(u, v, self.model_kd, rock)
    }

    /// v_b: the bit's velocity at the end of the last step \[m/s\] (positive into the rock).
    #[inline]
    pub fn velocity(&self) -> f64 {
        self.motion.v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_laws_agree_in_compression_and_differ_only_in_tension() {
        let (m, r) = ((300e6, 4.63e6), (310e6, 4.6e6));
        // compression: identical, and the correction is the small difference -(dk u + dd v)
        for c in [BitContact::Linear, BitContact::Unilateral] {
            let f = c.forces(1e-4, 0.5, m, r);
            assert_eq!(f.rock_force_n, 310e6 * 1e-4 + 4.6e6 * 0.5);
            let expect = -(10e6 * 1e-4 + (-0.03e6) * 0.5);
            assert!((f.bit_input_n - expect).abs() < 1e-6 * expect.abs());
            assert!(!f.tensile);
        }
        // tension: linear pulls, unilateral cancels the model's boundary exactly
        let lin = BitContact::Linear.forces(-1e-4, -0.5, m, r);
        let uni = BitContact::Unilateral.forces(-1e-4, -0.5, m, r);
        assert!(lin.tensile && uni.tensile && lin.rock_force_n < 0.0);
        assert_eq!(uni.rock_force_n, 0.0);
        assert_eq!(uni.bit_input_n, 300e6 * -1e-4 + 4.63e6 * -0.5);
    }
}
