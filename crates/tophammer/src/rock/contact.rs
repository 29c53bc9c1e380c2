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
//! `indentation` (`rock/indentation.rs`) loads along `k_l`, unloads along `k_u`, never pulls,
//! and leaves a permanent indentation after each blow.
//!
//! Under `rock.penetration = "rate_law"` the rock surface is at `u_b = 0` in the string's
//! frame, which advances with the feed: the penetration itself is eq. (29)'s (carried by the
//! feed cylinder), so the string's static
//! position under a feed force `F` is `u_b = F/k` into the rock; a blow's rebound or the ringing
//! of the string between blows lifts the bit off when its tension exceeds that preload, and the
//! feed brings it back. Under `"indentation"` the rock is fixed in the ground: the string's
//! frame is at `r` (the feed's travel, [`BitState::frame_m`]) and the law sees the bit at
//! `u_b + r`, its affine branches shifted by `α r`.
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
//!
//! # Laws as a trait
//!
//! A law is a [`ContactLaw`]: piecewise affine in the bit's motion, `f_c = α u_b + β v_b + γ`
//! on each of its branches (contact and lift-off above; loading, unloading and lift-off for a
//! law with memory), with a test of which branch holds at a motion. The implicit step above
//! solves each branch in turn, `F = (k_m − α) u_b(F) + (d_m − β) v_b(F) − γ`, and keeps the
//! first that holds at the end of the step (the last if none does). What the law remembers
//! between steps (its [`ContactLaw::Memory`], e.g. the deepest indentation of a blow) is part
//! of the bit's state ([`BitState`]) and so of the run's (`DrillState::bit`): a run split,
//! saved and restored continues the law's memory. A law that is always the linear spring and
//! damper ([`ContactLaw::is_linear`]) is held explicitly and lets quiet spans come from
//! tables. [`BitContact`], the scenario's choice, is the built-in law; `Drill::with_contact_law`
//! runs the drill on any other (`tests/contact_law.rs` runs one with memory).

use std::fmt::Debug;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::drill_string::{DrillStringModel, Family, StringInputs, StringModel};
use crate::error::{check_param, ModelError};
use crate::rock::indentation::{Crater, IndentationParams};

/// A bit-rock contact law (see the module docs): the force `f_c` of the rock on the bit
/// (compression positive) from the bit's displacement and velocity `(u_b, v_b)` \[m, m/s\]
/// (positive into the rock), the rock's `(k, d)` under the bit \[N/m, N s/m\] and what the
/// law remembers. Piecewise affine: on branch `i`, `f_c = α u_b + β v_b + γ`.
pub trait ContactLaw: Debug + Clone + Send + Sync + 'static {
    /// What the law remembers between steps: part of the run's state (`()` for none).
    type Memory: Debug + Clone + Default + PartialEq + Serialize + DeserializeOwned + Send + Sync;

    /// Whether `f_c = k u_b + d v_b` always (no memory, no branch): the drill then holds the
    /// bit force explicitly from the last step, and evaluates quiet spans from tables.
    fn is_linear(&self) -> bool;

    /// Branch `i`'s `(α, β, γ)` \[N/m, N s/m, N\] for the rock's `(k, d)`, `None` past the
    /// last; the implicit step tries them in order.
    fn branch(&self, memory: &Self::Memory, i: usize, rock: (f64, f64)) -> Option<[f64; 3]>;

    /// Whether branch `i` holds at the motion `(u, v)` (the last branch may always hold).
    fn holds(&self, memory: &Self::Memory, i: usize, uv: (f64, f64), rock: (f64, f64)) -> bool;

    /// `f_c` at the motion `(u, v)` \[N\], and whether it is poor contact (the rock's
    /// linear spring and damper would pull the bit: `k u + d v < 0`).
    fn force(&self, memory: &Self::Memory, uv: (f64, f64), rock: (f64, f64)) -> (f64, bool);

    /// The law's memory after a step ended at `(u, v)` (nothing, for a law without memory).
    #[inline]
    fn remember(&self, _memory: &mut Self::Memory, _uv: (f64, f64), _rock: (f64, f64)) {}

    /// The hole bottom in the law's coordinates and the craters made, for a law that indents
    /// the rock (`None`: the law keeps no bottom; the rock surface is fixed in its frame).
    #[inline]
    fn crater(&self, _memory: &Self::Memory) -> Option<Crater> {
        None
    }
}

/// The bit-rock contact law (`rock.bit_contact`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BitContact {
    /// The paper's linear spring and damper, also in tension (default: the paper's results).
    #[default]
    Linear,
    /// Compression only: the bit end is free while the linear law would pull it.
    Unilateral,
    /// Bilinear loading and unloading with a permanent indentation, no tension
    /// (`rock/indentation.rs`, its parameters `rock.indentation`).
    Indentation,
}

/// The forces of a contact law at one instant.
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

impl ContactForces {
    /// The forces of `law` at `(u, v)` in the string's frame, the frame at `frame` \[m\] in the
    /// law's (the law sees `u + frame`), with `(k_m, d_m)` the string model's built-in
    /// boundary: `F_bit = k_m u + d_m v − f_c`.
    #[inline]
    pub fn of<L: ContactLaw>(
        law: &L,
        memory: &L::Memory,
        ((u, v), frame): ((f64, f64), f64),
        model: (f64, f64),
        rock: (f64, f64),
    ) -> Self {
        let f_model = model.0 * u + model.1 * v;
        let (f_c, tensile) = law.force(memory, (u + frame, v), rock);
        ContactForces {
            bit_input_n: f_model - f_c,
            rock_force_n: f_c,
            tensile,
        }
    }
}

/// The scenario's bit-rock contact law: `rock.bit_contact` with the indentation law's
/// parameters (`rock.indentation`, read by `"indentation"` only). Its memory is the
/// indentation law's ([`Crater`]; at rest under the other laws).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RockContact {
    /// Which law.
    pub kind: BitContact,
    /// The indentation law's parameters.
    pub indentation: IndentationParams,
}

impl From<BitContact> for RockContact {
    fn from(kind: BitContact) -> Self {
        Self {
            kind,
            indentation: IndentationParams::default(),
        }
    }
}

impl ContactLaw for RockContact {
    type Memory = Crater;

    #[inline]
    fn is_linear(&self) -> bool {
        self.kind == BitContact::Linear
    }

    #[inline]
    fn branch(&self, m: &Crater, i: usize, (k, d): (f64, f64)) -> Option<[f64; 3]> {
        match (self.kind, i) {
            (BitContact::Indentation, _) => {
                IndentationParams::branch_of(i).map(|b| self.indentation.coefficients(m, b))
            }
            (_, 0) => Some([k, d, 0.0]),
            (BitContact::Unilateral, 1) => Some([0.0, 0.0, 0.0]),
            _ => None,
        }
    }

    #[inline]
    fn holds(&self, m: &Crater, i: usize, (u, v): (f64, f64), (k, d): (f64, f64)) -> bool {
        match self.kind {
            BitContact::Indentation => {
                IndentationParams::branch_of(i).is_none_or(|b| self.indentation.holds(m, b, (u, v)))
            }
            BitContact::Linear => true,
            BitContact::Unilateral => i > 0 || k * u + d * v >= 0.0,
        }
    }

    #[inline]
    fn force(&self, m: &Crater, (u, v): (f64, f64), (k, d): (f64, f64)) -> (f64, bool) {
        let f_lin = k * u + d * v;
        match self.kind {
            BitContact::Linear => (f_lin, f_lin < 0.0),
            BitContact::Unilateral => (f_lin.max(0.0), f_lin < 0.0),
            BitContact::Indentation => self.indentation.force(m, (u, v)),
        }
    }

    #[inline]
    fn remember(&self, m: &mut Crater, (u, _): (f64, f64), _: (f64, f64)) {
        if self.kind == BitContact::Indentation {
            self.indentation.remember(m, u);
        }
    }

    #[inline]
    fn crater(&self, m: &Crater) -> Option<Crater> {
        (self.kind == BitContact::Indentation).then_some(*m)
    }
}

impl RockContact {
    /// The forces at bit displacement `u` \[m\] and velocity `v` \[m/s\] (positive into the rock),
    /// with `(k_m, d_m)` the string model's built-in boundary and `(k, d)` the rock's
    /// \[N/m, N s/m\], for a law without memory in use.
    #[inline]
    pub fn forces(self, u: f64, v: f64, model: (f64, f64), rock: (f64, f64)) -> ContactForces {
        ContactForces::of(&self, &Crater::default(), ((u, v), 0.0), model, rock)
    }
}

/// A law other than the linear one needs every axial mode of `model`: the kept modes of a
/// stiff boundary cannot represent a free bit end (a 50-of-95-mode basis puts a spurious wave
/// of half the incident amplitude at the gauge, `tests/rock_contact.rs`).
/// `(kept, all)` are the string model's kept and available axial modes ([`axial_modes`]).
pub fn check_modes<L: ContactLaw>(law: &L, (kept, all): (usize, usize)) -> Result<(), ModelError> {
    check_param(
        "drill_string.modes.axial",
        kept as f64,
        law.is_linear() || kept == all,
        &format!(
            "must be {all} (every axial mode) with a bit-rock law that lets the bit lift off \
             (rock.bit_contact = \"unilateral\" or \"indentation\"): the kept modes of the \
             stiff rock boundary cannot represent a free bit end"
        ),
    )
}

/// The axial modes `model`'s reduced string keeps, and all it has.
pub fn axial_modes(model: &DrillStringModel) -> (usize, usize) {
    let all = model.modes.family(Family::Axial).shapes.ncols();
    (model.reduced.kept_counts()[0], all)
}

/// The bit end's changing part: its motion at the end of the last step, the force held over
/// the next (an implicit law) and the law's memory `M`. `Clone` and serialisable: part of a
/// run's state.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(bound(
    serialize = "M: Serialize",
    deserialize = "M: DeserializeOwned + Default"
))]
pub struct BitState<M = ()> {
    /// u_b: bit displacement \[m\] (positive into the rock).
    pub u: f64,
    /// v_b: bit velocity \[m/s\].
    pub v: f64,
    /// F_bit held over the next step under an implicit law \[N\].
    pub force: f64,
    /// r: where the string's frame is in the law's (ground) coordinates at the end of the last
    /// step \[m\]: the feed's travel under `rock.penetration = "indentation"` (the rock is
    /// fixed in the ground), 0 under `"rate_law"` (the rock surface moves with the feed). The
    /// law sees the bit at `u + r`.
    #[serde(default)]
    pub frame_m: f64,
    /// What the law remembers.
    #[serde(default)]
    pub memory: M,
}

/// The bit end of a running string under a [`ContactLaw`]: the law, the string model's
/// boundary and (an implicit law) the unit response of the string model in force. It holds
/// no state: the bit's ([`BitState`]) is passed in, as a run keeps it in its state.
#[derive(Debug, Clone)]
pub struct BitEnd<St, L: ContactLaw = RockContact> {
    law: L,
    i_u: usize,
    i_v: usize,
    model_kd: (f64, f64),
    /// z_1 and its (g_u, g_v) (an implicit law only).
    unit: Option<(St, f64, f64)>,
}

impl<St: Clone, L: ContactLaw> BitEnd<St, L> {
    /// The bit end of `string` under `law`.
    pub fn new<S: StringModel<State = St>>(law: L, string: &S) -> Self {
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
        };
        b.set_model(string);
        b
    }

    /// After the string model was replaced (re-projected for a new boundary): its boundary and
    /// (an implicit law) its unit response; allocates (once per model).
    pub fn set_model<S: StringModel<State = St>>(&mut self, string: &S) {
        let b = string.boundary();
        self.model_kd = (b.k_axial_n_per_m, b.d_axial_n_s_per_m);
        if !self.law.is_linear() {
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

    /// F_bit: the extra bit-end force to hold over the next step \[N\], for the rock's
    /// `(k, d)`, from the bit's state.
    #[inline]
    pub fn input(&self, bit: &BitState<L::Memory>, rock: (f64, f64)) -> f64 {
        if !self.law.is_linear() {
            return bit.force;
        }
        if self.on_model_rock(rock) {
            // on the model's own rock the law's force is the model's: nothing to add (the
            // same 0 as the subtraction below gives, without its arithmetic at every step)
            return 0.0;
        }
        self.forces_at(bit, (bit.u, bit.v), rock).bit_input_n
    }

    /// Whether the rock's `(k, d)` are the string model's own boundary, so that the linear law
    /// adds no bit force.
    #[inline]
    pub fn on_model_rock(&self, rock: (f64, f64)) -> bool {
        rock == self.model_kd
    }

    /// After `string` stepped `state` with `inputs` (whose `bit_axial_force_n` was
    /// [`BitEnd::input`]), with `(u, v)` the bit's displacement and velocity it reached (the
    /// outputs `string.bit.displacement` and `string.bit.velocity`): an implicit law corrects
    /// the step so that the law holds at its end (updating `state` and
    /// `inputs.bit_axial_force_n`). Updates `bit` and returns the forces at the end of the
    /// step and whether `state` was corrected. Allocation-free.
    #[inline]
    pub fn after_step<S: StringModel<State = St>>(
        &self,
        string: &S,
        state: &mut St,
        inputs: &mut StringInputs,
        bit: &mut BitState<L::Memory>,
        rock: (f64, f64),
        (u, v): (f64, f64),
    ) -> (ContactForces, bool) {
        let mut corrected = false;
        let (u, v) = match &self.unit {
            Some((z1, g_u, g_v)) => {
                let f_g = inputs.bit_axial_force_n;
                let delta = self.implicit_delta(bit, f_g, (u, v), (*g_u, *g_v), rock);
                if delta != 0.0 {
                    string.add_scaled(state, z1, delta);
                    inputs.bit_axial_force_n = f_g + delta;
                    corrected = true;
                }
                bit.force = inputs.bit_axial_force_n;
                (u + delta * g_u, v + delta * g_v)
            }
            None => (u, v),
        };
        (self.observe(bit, (u, v), rock), corrected)
    }

    /// The correction δ of the held force `F_g` such that the law holds at the end of the
    /// step: the first branch `(α, β, γ)` that holds at `(u + δ g_u + r, v + δ g_v)` (`r` the
    /// frame, [`BitState::frame_m`]), with `F_g + δ = a (u + δ g_u) + b (v + δ g_v) − γ'` for
    /// `(a, b) = (k_m − α, d_m − β)` and `γ' = γ + α r`.
    #[inline]
    fn implicit_delta(
        &self,
        bit: &BitState<L::Memory>,
        f_g: f64,
        (u, v): (f64, f64),
        (g_u, g_v): (f64, f64),
        rock: (f64, f64),
    ) -> f64 {
        let (km, dm) = self.model_kd;
        let (memory, r) = (&bit.memory, bit.frame_m);
        let mut delta = 0.0;
        let mut i = 0;
        while let Some([alpha, beta, gamma]) = self.law.branch(memory, i, rock) {
            let (a, b) = (km - alpha, dm - beta);
            let gamma = gamma + alpha * r;
            delta = (a * u + b * v - f_g - gamma) / (1.0 - a * g_u - b * g_v);
            let end = (u + delta * g_u + r, v + delta * g_v);
            if self.law.holds(memory, i, end, rock) {
                break;
            }
            i += 1;
        }
        delta
    }

    /// Takes `(u, v)` as the bit's motion at the end of a step that needed no correction (any
    /// step of the linear law; [`BitEnd::after_step`] calls it): updates `bit` (the law's
    /// memory too) and returns the forces there.
    #[inline]
    pub fn observe(
        &self,
        bit: &mut BitState<L::Memory>,
        (u, v): (f64, f64),
        rock: (f64, f64),
    ) -> ContactForces {
        bit.u = u;
        bit.v = v;
        let f = self.forces_at(bit, (u, v), rock);
        self.law
            .remember(&mut bit.memory, (u + bit.frame_m, v), rock);
        f
    }

    /// The contact law.
    pub fn law(&self) -> &L {
        &self.law
    }

    /// The forces at bit displacement and velocity `(u, v)` under the law with the memory and
    /// frame of `bit`, with the string model in force (e.g. for a state not reached by a
    /// step).
    #[inline]
    pub fn forces_at(
        &self,
        bit: &BitState<L::Memory>,
        (u, v): (f64, f64),
        rock: (f64, f64),
    ) -> ContactForces {
        let at = ((u, v), bit.frame_m);
        ContactForces::of(&self.law, &bit.memory, at, self.model_kd, rock)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_laws_agree_in_compression_and_differ_only_in_tension() {
        let (m, r) = ((300e6, 4.63e6), (310e6, 4.6e6));
        // compression: identical, and the correction is the small difference -(dk u + dd v)
        for c in [BitContact::Linear, BitContact::Unilateral].map(RockContact::from) {
            let f = c.forces(1e-4, 0.5, m, r);
            assert_eq!(f.rock_force_n, 310e6 * 1e-4 + 4.6e6 * 0.5);
            let expect = -(10e6 * 1e-4 + (-0.03e6) * 0.5);
            assert!((f.bit_input_n - expect).abs() < 1e-6 * expect.abs());
            assert!(!f.tensile);
        }
        // tension: linear pulls, unilateral cancels the model's boundary exactly
        let lin = RockContact::from(BitContact::Linear).forces(-1e-4, -0.5, m, r);
        let uni = RockContact::from(BitContact::Unilateral).forces(-1e-4, -0.5, m, r);
        assert!(lin.tensile && uni.tensile && lin.rock_force_n < 0.0);
        assert_eq!(uni.rock_force_n, 0.0);
        assert_eq!(uni.bit_input_n, 300e6 * -1e-4 + 4.63e6 * -0.5);
    }
}
