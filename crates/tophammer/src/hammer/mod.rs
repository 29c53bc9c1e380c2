//! The drill end as bodies: the percussion piston striking the shank end of the string
//! (docs/model/hammer.md).
//!
//! # Theory
//!
//! The piston is a free uniform rod (length `L_p`, area `A_p`, `E_p`, `rho_p`; wave speed
//! `c_p = sqrt(E_p/rho_p)`, impedance `Z_p = E_p A_p / c_p`) moving toward the drill end.
//! Along it, with the normal force `N` (compression positive) and the velocity `v` (toward
//! the bit), the down-going and up-going waves `a`, `b` give `N = a + b`, `v = (a - b)/Z_p`.
//! Its far end is free (`N = 0`: `a = -b` there), so the down-going wave arriving at the
//! impact face at `t` is the up-going one that left it a round trip `T_p = 2 L_p / c_p` before,
//! reversed:
//!
//! ```text
//! a(t) = a(t - T_p) - F(t - T_p)           F: the contact force on the face (N at the face)
//! v_p(t) = (2 a(t) - F(t)) / Z_p           the face's velocity
//! struck at v0, unstressed:  a = Z_p v0 / 2 over the first round trip
//! ```
//!
//! Contact with the drill end is unilateral: `F >= 0`, and `F > 0` only while the face and
//! the drill end touch (`x_p = x_d`). On a rod of impedance `Z` at rest (no reflection within
//! the pulse) `F = 2 a Z/(Z + Z_p)`: a piston of the rod's impedance gives the rectangular
//! pulse `F = Z v0 / 2` for `T_p` and stops; one of another impedance gives a stepped pulse,
//! `F_j = Z v0 (Z_p/(Z + Z_p)) r^j` over round trip `j` with `r = (Z_p - Z)/(Z_p + Z)`, as
//! long as `F_j > 0`: a lighter piston (`Z_p < Z`) separates after one round trip and
//! rebounds at `v0 (Z_p - Z)/(Z_p + Z)`, a heavier one pushes on in steps.
//!
//! The piston's energy (kinetic plus strain) is `E_p = ∫ a^2 / Z_p` over a round trip of
//! the waves arriving.
//!
//! # Numerical form
//!
//! On the string's grid `dt`, the round trip is `n = round(T_p / dt)` steps (the length on
//! the grid `n c_p dt / 2`, within `c_p dt / 4` of `L_p`): a ring of the `n` values of `a`
//! over the coming round trip, exact for a force held over each step (zero-order hold, as the
//! string's). Per step `E_p` changes by `((a - F)^2 - a^2) dt / Z_p = -F v_p dt` exactly.
//!
//! The string's state after a step is affine in the drill-end force `F` held over it
//! ([`DrillEnd`]: `x_d(F) = x_d(F_g) + (F - F_g) g_x`, `g_x` the one-step response to a unit
//! force). The step is taken with a guess `F_g` (the last step's force); then
//!
//! ```text
//! gap_free = x_d(0) - x_p - 2 a dt / Z_p          (the face moving freely)
//! F = 0                        if gap_free >= 0
//! F = -gap_free / (g_x + dt/Z_p)  else            (the gap closes exactly at the step's end)
//! ```
//!
//! and the state is corrected by `(F - F_g) z_1`. The string receives `F Δx_d`, the piston
//! gives up `F v_p dt`: they differ by `F (gap_start - gap_end)`, the work of closing a gap
//! within a step (zero once in contact; reported as the contact loss, so the energy balance
//! closes to rounding). The piston is in play for `contact_window_s` after it strikes; the
//! return stroke then takes it and its energy counts as returned.
//!
//! # Body and damper
//!
//! Under `rock.penetration = "indentation"` the feed force reaches the shank through the
//! rock-drill body (the feed's moving mass; the string's frame moves with it) and a damper
//! ([`Damper`]): with `δ = −x_d` its compression,
//!
//! ```text
//! F_d = max(0, k_d δ + c_d δ̇)            δ > 0          (the damper pushes the shank)
//! F_d = 0                                −s_g ≤ δ ≤ 0    (free travel)
//! F_d = min(0, k_d (δ + s_g) + c_d δ̇)    δ < −s_g       (the front stop holds it back)
//! ```
//!
//! solved at each step's end with the piston's contact ([`end_forces`]): on the damper or the
//! stop `F_d = B − K x_e` with `K = k_d + c_d/dt`, so the piston sees a drill end of response
//! `g_x/(1 + g_x K)`. A compressive wave returning to the shank reflects
//! `(c_d − Z)/(c_d + Z)` of its force from the dashpot (docs/model/hammer.md).

mod damper;
mod drill_end;
mod piston;

pub use damper::{end_forces, Damper, DamperParams, EndForces};
pub use drill_end::{DrillEnd, EndCorrection};
pub use piston::{Piston, PistonParams, PistonState, PistonStep};

use crate::drill_string::{StringInputs, StringModel};

/// One string step at the drill end: the piston's and the damper's forces, the corrected
/// outputs, the piston's step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HammerStep {
    /// F_p: the piston's contact force held over the step \[N\].
    pub force_n: f64,
    /// F_d: the damper's force on the shank held over the step \[N\].
    pub damper_n: f64,
    /// The drill-end displacement, the bit's displacement and velocity at the step's end.
    pub x_u_v: [f64; 3],
    /// What the piston did (nothing without one in play).
    pub piston: PistonStep,
}

/// After `string` stepped `state` with the guess `f_g` \[N\] of the piston's and the
/// damper's forces in `inputs.drill_axial_force_n` (with whatever else acts at the drill
/// end), reaching the drill-end displacement and bit motion `x_u_v`: solves the piston's
/// contact (`piston`, if in play) and the damper's force (`damper`, with the drill end's
/// displacement at the step's start) together ([`end_forces`]), corrects the step to them
/// and advances the piston. Allocation-free.
#[inline]
pub fn contact_step<S: StringModel>(
    end: &DrillEnd<S::State>,
    piston: Option<(&Piston, &mut PistonState)>,
    damper: Option<(&Damper, f64)>,
    (string, state, inputs): (&S, &mut S::State, &mut StringInputs),
    f_g: f64,
    x_u_v: [f64; 3],
) -> HammerStep {
    let g_x = end.g_x();
    let x_free = x_u_v[0] - f_g * g_x;
    let f = end_forces(
        piston.as_ref().map(|(p, s)| (*p, &**s)),
        damper,
        x_free,
        g_x,
    );
    let c = end.correct(string, state, inputs, f.piston_n + f.damper_n - f_g, x_u_v);
    HammerStep {
        force_n: f.piston_n,
        damper_n: f.damper_n,
        x_u_v: c.x_u_v,
        piston: piston.map_or_else(PistonStep::default, |(p, s)| p.finish_step(s, f.piston_n)),
    }
}
