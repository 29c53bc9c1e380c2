//! The rock model of paper section IV, eqs. (29)-(30): penetration and rotation of the bit
//! from percussion power, feed pressure and motor torque, and the rock along the hole
//! ([`profile`]).
//!
//! The printed equations and Table II are garbled (docs/sources.md); every term below is an
//! explicit interpretation, each recorded with the printed form and the reason in
//! `docs/model/rock.md`.
//!
//! # Theory
//!
//! ```text
//! P = Q_perc p_perc                                                  percussion power [W]
//! 1/T̂ = clamp(1/|T_M|, 0.005, 0.024)  [1/(N m)]                     (clamp printed under eq. 29)
//! D_x = c1 η g_p1 P + g_f1 Δp_feed + g_t1 T_M + g_ft Δp_feed / T̂     drive force [N]
//! ẍ_c = (c1/m1) (D_x − b1 ẋ_c),   b1 = β d_x(rock)                  eq. (29)
//!
//! R   = a3 + 1/(a5 p̂_perc) + a6 Δp_feed − μ_t A_f max(0, Δp_feed),   p̂ = max(p_perc, p_min)
//! M_r = a2 (a4 T_M + κ R)
//! a1 ω̇ = M_r − (b2/2π) ω                                            eq. (30)
//! ```
//!
//! `x_c` is the penetration (the feed cylinder plunger's advance while drilling), `ω` the
//! rotation speed of the bit, `T_M = Δp V_M` the rotation motor's torque (eq. 10), `Δp_feed`
//! the feed cylinder's port pressure difference, `η`, `κ` and `d_x` the rock under the bit
//! ([`RockProperties`]). Both motions are one-directional: the rock can stop the bit but not
//! pull it forward or turn it backwards, so `ẋ_c ≥ 0` and `ω ≥ 0` (the bit stays at rest while
//! its drive is not positive).
//!
//! Steady state (constant inputs):
//!
//! ```text
//! ẋ_ss = max(0, D_x / b1),      ω_ss = max(0, 2π M_r / b2)
//! ```
//!
//! # Numerical form
//!
//! Both equations are linear in their velocity with inputs held over a step, and are advanced
//! by their exact solution (exponential update), stable and exact for any step:
//!
//! ```text
//! λ = c1 b1 / m1,   v(t+Δt) = v_ss + (v − v_ss) e^(−λΔt)
//! x(t+Δt) = x + v_ss Δt + (v − v_ss) (1 − e^(−λΔt)) / λ
//! ```
//!
//! and the same for `ω` with `λ = b2/(2π a1)`. Where `v_ss < 0` the trajectory reaches 0 at
//! `t* = ln((v − v_ss)/(−v_ss))/λ` and stays there (`x` gains `v_ss t* + v/λ`). With Table II's
//! `m1` the time constant `1/λ` is 3.6 ps, so eq. (29) is quasi-static in effect
//! (`ẋ_c = ẋ_ss` after any step longer than a nanosecond), computed without stiffness.
//!
//! # As a load on the hydraulic circuits
//!
//! [`RockModel::feed_resisting_force_n`] gives the force the rock opposes to the feed at a
//! feed velocity `v`: the `Δp*` that makes eq. (29)'s steady rate equal `v`, times the feed
//! area `A_f`; [`RockModel::rotation_load_torque_n_m`] the motor torque that makes eq. (30)'s
//! steady speed equal `ω`:
//!
//! ```text
//! Δp*(v) = (b1 v − c1 η g_p1 P − g_t1 T_M) / (g_f1 + g_ft / T̂),   F_rock = A_f max(0, Δp*)
//! T_load(ω) = ((b2/2π) ω − a2 κ R tanh(ω/ω_s)) / (a2 a4)
//! ```
//!
//! (`tanh` regularises the rock's speed-independent torque at standstill, so that the load
//! never drives the motor backwards.)

pub mod contact;
pub mod indentation;
pub mod profile;

pub use contact::{BitContact, BitEnd, BitState, ContactForces, ContactLaw, RockContact};
pub use indentation::{Crater, IndentationParams};
pub use profile::{RockLayer, RockProfile, RockProperties};

use serde::{Deserialize, Serialize};

use crate::error::{all_of, check_non_negative, check_param, check_positive, ModelError};
use crate::units::BAR;

/// Parameters of the rock model, eqs. (29)-(30), Table II (interpreted; see the module doc).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RockModelParams {
    /// c1: bit-size factor \[-\], eq. (29).
    pub c1: f64,
    /// m1: inertia of the penetration equation \[kg\], eq. (29).
    pub m1_kg: f64,
    /// g_p1: percussion-power gain \[N/W = s/m\], eq. (29).
    pub g_p1_s_per_m: f64,
    /// g_f1: feed-pressure gain, an effective area \[m^2\], eq. (29).
    pub g_f1_m2: f64,
    /// g_t1: motor-torque gain \[N/(N m) = 1/m\], eq. (29).
    pub g_t1_per_m: f64,
    /// g_ft: feed-over-torque gain \[N / (Pa/(N m)) = N m^3\], eq. (29).
    pub g_ft_n_m3: f64,
    /// Lower clamp of 1/T_M \[1/(N m)\], eq. (29).
    pub inv_torque_min_per_n_m: f64,
    /// Upper clamp of 1/T_M \[1/(N m)\], eq. (29).
    pub inv_torque_max_per_n_m: f64,
    /// β: b1 of eq. (29) as a multiple of the rock's axial boundary damper d_x \[-\].
    pub b1_per_boundary_damping: f64,
    /// A_f: feed area turning Δp_feed into the feed force \[m^2\] (load coupling only).
    pub feed_force_area_m2: f64,
    /// a1: rotating inertia \[kg m^2\], eq. (30).
    pub a1_kg_m2: f64,
    /// a2: lever arm of the rock's tangential force at the bit \[m\], eq. (30).
    pub a2_m: f64,
    /// a3: rock's tangential force, constant part \[N\] (negative resists), eq. (30).
    pub a3_n: f64,
    /// a4: motor torque to tangential force at the lever arm \[1/m\], eq. (30).
    pub a4_per_m: f64,
    /// a5: percussion-pressure coefficient \[1/(Pa N)\], eq. (30) term `1/(a5 p_perc)`.
    pub a5_per_pa_n: f64,
    /// a6: feed-pressure coefficient \[m^2\] (negative resists), eq. (30).
    pub a6_m2: f64,
    /// b2: rotational damping \[N m s\], eq. (30) term `b2 ω / 2π`.
    pub b2_n_m_s: f64,
    /// p_min: floor of p_perc in `1/(a5 p_perc)` \[Pa\], eq. (30).
    pub percussion_pressure_floor_pa: f64,
    /// ω_s: speed regularising the rock's torque at standstill in the load function \[rad/s\].
    pub rotation_stick_speed_rad_per_s: f64,
    /// μ_t: friction coefficient of the bit's thrust, adding `−μ_t A_f max(0, Δp_feed)` to the
    /// rock's tangential force of eq. (30) \[-\] (not in the paper; 0 keeps Table II's eq. 30).
    pub thrust_friction_coefficient: f64,
    /// The bit-rock contact law of the drill string's bit end (not in the paper).
    pub bit_contact: BitContact,
    /// The indentation law's parameters (`bit_contact = "indentation"`; not in the paper).
    pub indentation: IndentationParams,
    /// Where the penetration comes from (not in the paper: eq. 29's rate by default).
    pub penetration: Penetration,
    /// τ: time constant of the percussion's mean force, the hammer's reaction the feed
    /// carries under `penetration = "indentation"` \[s\].
    pub feed_load_time_constant_s: f64,
    /// The law of the rock's speed-independent torque at standstill (not in the paper).
    pub rotation_friction: RotationFriction,
}

/// Where the penetration comes from (`rock.penetration`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Penetration {
    /// Eq. (29)'s rate: the rock resists the feed with the force that makes eq. (29)'s steady
    /// rate equal the feed speed, and its surface moves with the feed (default: the paper).
    #[default]
    RateLaw,
    /// From the wave: the rock is fixed in the ground, the hole deepens by each blow's
    /// permanent indentation (`bit_contact = "indentation"`), and the feed's load is the bit's
    /// contact force (`docs/model/rock.md`, "Penetration from the wave").
    Indentation,
}

/// How the rock's speed-independent (Coulomb) torque `T_c = −a2 κ R` acts on the rotation at
/// standstill (`rock.rotation_friction`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RotationFriction {
    /// `T_c tanh(ω/ω_s)`: smooth, but a motor torque below `T_c` still creeps the bit at the
    /// speed where `T_c tanh(ω/ω_s)` balances it (default: the paper scenario's results).
    #[default]
    Regularised,
    /// Stiction: at standstill the rock holds the bit with up to `T_c` (the bit stays at
    /// zero speed until the motor's torque exceeds it: the bit can jam), sliding
    /// `T_c sgn(ω)` (see [`RockModel::rotation_load_stick_slip_n_m`]).
    StickSlip,
}

impl Default for RockModelParams {
    fn default() -> Self {
        let a2 = 0.021;
        Self {
            // Table II
            c1: 1.0,
            // Table II (5/3e-5; unit printed garbled): time constant m1/(c1 b1) = 3.6 ps
            m1_kg: 5.0 / 3.0 * 1e-5,
            // calibrated (printed 1.5e-5 gives 0.4 N of 115 kN): 1.5 m/min at 80 L/min,
            // 180 bar, 70 bar feed on the reference rock
            g_p1_s_per_m: 4.0,
            // Table II (first "g_l1" read as g_f1)
            g_f1_m2: 277e-5,
            // Table II (second "g_l1" read as g_t1)
            g_t1_per_m: -180e-5,
            // Table II gives no value
            g_ft_n_m3: 0.0,
            // clamp printed with eq. (29)
            inv_torque_min_per_n_m: 0.005,
            inv_torque_max_per_n_m: 0.024,
            // Table II b1 = 4.63e6 = Table I d_x: b1 is the rock's damper (Fig. 10)
            b1_per_boundary_damping: 1.0,
            // bore of the 70/50 feed cylinder (section II.E), pi 0.07^2 / 4
            feed_force_area_m2: std::f64::consts::PI * 0.07 * 0.07 / 4.0,
            // Table II
            a1_kg_m2: 1.8515,
            // printed 60 m; read as the mean friction radius 2/3 r of a 64 mm bit (the
            // smallest bit for the 64 mm rod of Table I)
            a2_m: a2,
            // Table II magnitude, sign read as resisting: 278 N m at a2
            a3_n: -13220.8691,
            // printed 1e-4; read as 1/a2 so that the motor torque reaches the bit 1:1
            a4_per_m: 1.0 / a2,
            // Table II (unit kg^-2 s^4 = 1/(Pa N)); 0.006 N at 180 bar, kept for structure
            a5_per_pa_n: 1e-5,
            // Table II magnitude, sign read as resisting (feed raises the bit's friction)
            a6_m2: -1e-5,
            // Table II
            b2_n_m_s: 75.0,
            // keeps 1/(a5 p) finite with percussion off: at most 1 N with Table II's a5
            percussion_pressure_floor_pa: 1.0 * BAR,
            // 2 rad/s (19 rpm): tanh reaches 1 - 4e-9 at 200 rpm; slope a2|a3|/ω_s = 139 N m s
            rotation_stick_speed_rad_per_s: 2.0,
            // 0: the paper's eq. (30) and its calibration unchanged; Table II's a6 is already a
            // thrust term, μ = |a6|/A_f = 0.0026 (docs/model/rock.md, "Torque and thrust")
            thrust_friction_coefficient: 0.0,
            // the paper's linear boundary (docs/model/rock.md, "Bit-rock contact")
            bit_contact: BitContact::Linear,
            // a law of Lundberg's kind for hard rock (rock/indentation.rs)
            indentation: IndentationParams::default(),
            // the paper's eq. (29)
            penetration: Penetration::RateLaw,
            // a few blow periods: the feed sees the blows' mean, not each blow
            feed_load_time_constant_s: 0.02,
            // keeps the paper scenario's results; "stick_slip" lets the bit jam
            rotation_friction: RotationFriction::Regularised,
        }
    }
}

/// The inputs of the rock model, held over a step.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RockInputs {
    /// Q_perc: percussion flow \[m^3/s\].
    pub q_perc_m3_per_s: f64,
    /// p_perc: percussion pressure \[Pa\].
    pub p_perc_pa: f64,
    /// Δp_feed = p_A − p_B of the feed cylinder \[Pa\].
    pub feed_dp_pa: f64,
    /// T_M: rotation motor torque \[N m\], eq. (10).
    pub motor_torque_n_m: f64,
}

/// The state of the rock model: `Clone`, serializable, owned by the caller.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RockState {
    /// x_c: penetration \[m\].
    pub penetration_m: f64,
    /// ẋ_c: penetration rate \[m/s\] (≥ 0).
    pub penetration_rate_m_per_s: f64,
    /// φ: rotation angle of the bit \[rad\].
    pub angle_rad: f64,
    /// ω: rotation speed of the bit \[rad/s\] (≥ 0).
    pub speed_rad_per_s: f64,
}

/// A validated rock model.
#[derive(Debug, Clone, PartialEq)]
pub struct RockModel {
    /// The parameters it was built from.
    pub params: RockModelParams,
}

/// Exact solution of `ẏ = λ (y_ss − y)` over `dt`, with `y` not allowed below 0 (it stops
/// there when `y_ss < 0`); returns `(y(dt), ∫_0^dt y)`. Requires `y ≥ 0`, `λ > 0`.
#[inline]
fn relax_non_negative(y: f64, y_ss: f64, lambda: f64, dt: f64) -> (f64, f64) {
    let y = y.max(0.0);
    if y_ss < 0.0 {
        if y == 0.0 {
            return (0.0, 0.0);
        }
        let t_stop = ((y - y_ss) / -y_ss).ln() / lambda;
        if t_stop <= dt {
            return (0.0, y_ss * t_stop + y / lambda);
        }
    }
    let decay = (-lambda * dt).exp();
    // (1 − e^(−λΔt))/λ without cancellation for small λΔt
    let gain = -(-lambda * dt).exp_m1() / lambda;
    (y_ss + (y - y_ss) * decay, y_ss * dt + (y - y_ss) * gain)
}

impl RockModel {
    /// Validates the parameters.
    pub fn new(params: RockModelParams) -> Result<Self, ModelError> {
        let p = &params;
        all_of([
            check_positive("rock_model.c1", p.c1),
            check_positive("rock_model.m1_kg", p.m1_kg),
            check_non_negative("rock_model.g_p1_s_per_m", p.g_p1_s_per_m),
            check_positive("rock_model.g_f1_m2", p.g_f1_m2),
            check_param(
                "rock_model.g_t1_per_m",
                p.g_t1_per_m,
                true,
                "must be finite",
            ),
            check_non_negative("rock_model.g_ft_n_m3", p.g_ft_n_m3),
            check_positive(
                "rock_model.inv_torque_min_per_n_m",
                p.inv_torque_min_per_n_m,
            ),
            check_param(
                "rock_model.inv_torque_max_per_n_m",
                p.inv_torque_max_per_n_m,
                p.inv_torque_max_per_n_m >= p.inv_torque_min_per_n_m,
                &format!(
                    "must be >= inv_torque_min_per_n_m = {}",
                    p.inv_torque_min_per_n_m
                ),
            ),
            check_positive(
                "rock_model.b1_per_boundary_damping",
                p.b1_per_boundary_damping,
            ),
            check_positive("rock_model.feed_force_area_m2", p.feed_force_area_m2),
            check_positive("rock_model.a1_kg_m2", p.a1_kg_m2),
            check_positive("rock_model.a2_m", p.a2_m),
            check_param("rock_model.a3_n", p.a3_n, true, "must be finite"),
            check_param(
                "rock_model.a4_per_m",
                p.a4_per_m,
                p.a4_per_m != 0.0,
                "must be finite and non-zero (the motor must reach the bit)",
            ),
            check_param(
                "rock_model.a5_per_pa_n",
                p.a5_per_pa_n,
                p.a5_per_pa_n != 0.0,
                "must be finite and non-zero",
            ),
            check_param("rock_model.a6_m2", p.a6_m2, true, "must be finite"),
            check_positive("rock_model.b2_n_m_s", p.b2_n_m_s),
            check_positive(
                "rock_model.percussion_pressure_floor_pa",
                p.percussion_pressure_floor_pa,
            ),
            check_positive(
                "rock_model.rotation_stick_speed_rad_per_s",
                p.rotation_stick_speed_rad_per_s,
            ),
            check_param(
                "rock_model.thrust_friction_coefficient",
                p.thrust_friction_coefficient,
                (0.0..=2.0).contains(&p.thrust_friction_coefficient),
                "must be in [0, 2] (a friction coefficient)",
            ),
            p.indentation.validate(),
            check_positive(
                "rock_model.feed_load_time_constant_s",
                p.feed_load_time_constant_s,
            ),
            check_param(
                "rock_model.penetration (1: \"indentation\", 0: \"rate_law\")",
                f64::from(u8::from(p.penetration == Penetration::Indentation)),
                (p.penetration == Penetration::Indentation)
                    == (p.bit_contact == BitContact::Indentation),
                "\"indentation\" (penetration from the wave, the rock fixed in the ground) goes \
                 with rock.bit_contact = \"indentation\" and \"rate_law\" with the other laws: \
                 the hole deepens by the law's permanent indentation, which only that law \
                 leaves, and that law's indentation in the feed's moving frame would add to \
                 eq. (29)'s penetration",
            ),
        ])?;
        Ok(Self { params })
    }

    /// 1/T̂ = clamp(1/|T_M|, min, max) \[1/(N m)\] (|T_M| = 0 gives the upper clamp).
    pub fn inverse_torque_clamped(&self, motor_torque_n_m: f64) -> f64 {
        let p = &self.params;
        (1.0 / motor_torque_n_m.abs()).clamp(p.inv_torque_min_per_n_m, p.inv_torque_max_per_n_m)
    }

    /// b1 = β d_x \[N s/m\] of the rock under the bit.
    pub fn b1_n_s_per_m(&self, rock: &RockProperties) -> f64 {
        self.params.b1_per_boundary_damping * rock.boundary.d_axial_n_s_per_m
    }

    /// D_x: the bracket of eq. (29) without the damping, the drive force \[N\].
    pub fn penetration_drive_n(&self, inp: &RockInputs, rock: &RockProperties) -> f64 {
        let p = &self.params;
        let power = inp.q_perc_m3_per_s * inp.p_perc_pa;
        p.c1 * rock.penetration_factor * p.g_p1_s_per_m * power
            + p.g_f1_m2 * inp.feed_dp_pa
            + p.g_t1_per_m * inp.motor_torque_n_m
            + p.g_ft_n_m3 * inp.feed_dp_pa * self.inverse_torque_clamped(inp.motor_torque_n_m)
    }

    /// ẍ_c \[m/s^2\] of eq. (29) at penetration rate `v` \[m/s\] (unclamped).
    pub fn penetration_acceleration(&self, v: f64, inp: &RockInputs, rock: &RockProperties) -> f64 {
        let p = &self.params;
        p.c1 / p.m1_kg * (self.penetration_drive_n(inp, rock) - self.b1_n_s_per_m(rock) * v)
    }

    /// R = a3 + 1/(a5 p̂) + a6 Δp_feed − μ_t A_f max(0, Δp_feed): the rock's tangential force
    /// before κ \[N\], eq. (30) with the thrust friction.
    fn rock_tangential_force_n(&self, inp: &RockInputs) -> f64 {
        let p = &self.params;
        let p_hat = inp.p_perc_pa.max(p.percussion_pressure_floor_pa);
        p.a3_n + 1.0 / (p.a5_per_pa_n * p_hat) + p.a6_m2 * inp.feed_dp_pa
            - p.thrust_friction_coefficient * p.feed_force_area_m2 * inp.feed_dp_pa.max(0.0)
    }

    /// M_r: the torque bracket of eq. (30) \[N m\].
    pub fn rotation_drive_n_m(&self, inp: &RockInputs, rock: &RockProperties) -> f64 {
        let p = &self.params;
        p.a2_m
            * (p.a4_per_m * inp.motor_torque_n_m
                + rock.torque_factor * self.rock_tangential_force_n(inp))
    }

    /// ω̇ \[rad/s^2\] of eq. (30) at speed `omega` \[rad/s\] (unclamped).
    pub fn rotation_acceleration(
        &self,
        omega: f64,
        inp: &RockInputs,
        rock: &RockProperties,
    ) -> f64 {
        let p = &self.params;
        (self.rotation_drive_n_m(inp, rock) - p.b2_n_m_s / (2.0 * std::f64::consts::PI) * omega)
            / p.a1_kg_m2
    }

    /// ẋ_ss = max(0, D_x/b1): steady penetration rate \[m/s\] at constant inputs.
    pub fn steady_penetration_rate(&self, inp: &RockInputs, rock: &RockProperties) -> f64 {
        (self.penetration_drive_n(inp, rock) / self.b1_n_s_per_m(rock)).max(0.0)
    }

    /// ω_ss = max(0, 2π M_r/b2): steady rotation speed \[rad/s\] at constant inputs.
    pub fn steady_rotation_speed(&self, inp: &RockInputs, rock: &RockProperties) -> f64 {
        (2.0 * std::f64::consts::PI * self.rotation_drive_n_m(inp, rock) / self.params.b2_n_m_s)
            .max(0.0)
    }

    /// Advances `st` by `dt` \[s\] with `inp` and `rock` held (exact solution, any `dt`);
    /// allocates nothing.
    pub fn step(&self, st: &mut RockState, dt: f64, inp: &RockInputs, rock: &RockProperties) {
        let p = &self.params;
        let b1 = self.b1_n_s_per_m(rock);
        let v_ss = self.penetration_drive_n(inp, rock) / b1;
        let (v, dx) =
            relax_non_negative(st.penetration_rate_m_per_s, v_ss, p.c1 * b1 / p.m1_kg, dt);
        let c2 = p.b2_n_m_s / (2.0 * std::f64::consts::PI);
        let w_ss = self.rotation_drive_n_m(inp, rock) / c2;
        let (w, dphi) = relax_non_negative(st.speed_rad_per_s, w_ss, c2 / p.a1_kg_m2, dt);
        st.penetration_m += dx;
        st.penetration_rate_m_per_s = v;
        st.angle_rad += dphi;
        st.speed_rad_per_s = w;
    }

    /// F_rock = A_f max(0, Δp*(v)): the force \[N\] the rock opposes to a feed advancing at
    /// `v` \[m/s\], positive resisting extension (the sign of the hydraulics' external force).
    /// `inp.feed_dp_pa` is not used (it is what this solves for).
    pub fn feed_resisting_force_n(&self, v: f64, inp: &RockInputs, rock: &RockProperties) -> f64 {
        let p = &self.params;
        let others = RockInputs {
            feed_dp_pa: 0.0,
            ..*inp
        };
        let per_pa = p.g_f1_m2 + p.g_ft_n_m3 * self.inverse_torque_clamped(inp.motor_torque_n_m);
        let dp = (self.b1_n_s_per_m(rock) * v - self.penetration_drive_n(&others, rock)) / per_pa;
        p.feed_force_area_m2 * dp.max(0.0)
    }

    /// dF_rock/dv \[N s/m\] where the rock resists (the damping the feed sees, for choosing an
    /// exchange step or an implicit coupling).
    pub fn feed_resisting_force_slope(&self, inp: &RockInputs, rock: &RockProperties) -> f64 {
        self.slope_at(self.inverse_torque_clamped(inp.motor_torque_n_m), rock)
    }

    /// The largest dF_rock/dv \[N s/m\] over every motor torque: at the lower clamp of
    /// `1/T̂` (`g_ft ≥ 0`, so the smallest denominator), the worst case of an explicit hold.
    pub fn feed_resisting_force_slope_max(&self, rock: &RockProperties) -> f64 {
        self.slope_at(self.params.inv_torque_min_per_n_m, rock)
    }

    /// `A_f b1 / (g_f1 + g_ft / T̂)` at `1/T̂ = inv_torque`.
    fn slope_at(&self, inv_torque: f64, rock: &RockProperties) -> f64 {
        let p = &self.params;
        let per_pa = p.g_f1_m2 + p.g_ft_n_m3 * inv_torque;
        p.feed_force_area_m2 * self.b1_n_s_per_m(rock) / per_pa
    }

    /// T_load(ω): the torque \[N m\] the rock opposes to the rotation motor at bit speed
    /// `omega` \[rad/s\], positive resisting (the sign of the hydraulics' load torque).
    /// `inp.motor_torque_n_m` is not used (it is what this solves for).
    pub fn rotation_load_torque_n_m(
        &self,
        omega: f64,
        inp: &RockInputs,
        rock: &RockProperties,
    ) -> f64 {
        let p = &self.params;
        let c2 = p.b2_n_m_s / (2.0 * std::f64::consts::PI);
        let coulomb = -p.a2_m * rock.torque_factor * self.rock_tangential_force_n(inp);
        let s = (omega / p.rotation_stick_speed_rad_per_s).tanh();
        (c2 * omega + coulomb * s) / (p.a2_m * p.a4_per_m)
    }

    /// The rock's load torque on the motor \[N m\] under `rock.rotation_friction`, held over
    /// an exchange interval: [`RockModel::rotation_load_torque_n_m`] or
    /// [`RockModel::rotation_load_stick_slip_n_m`] (`motor_torque_n_m` and `hold_gain` are
    /// read by the latter only).
    pub fn rotation_load_n_m(
        &self,
        omega: f64,
        (motor_torque_n_m, hold_gain): (f64, f64),
        inp: &RockInputs,
        rock: &RockProperties,
    ) -> f64 {
        match self.params.rotation_friction {
            RotationFriction::Regularised => self.rotation_load_torque_n_m(omega, inp, rock),
            RotationFriction::StickSlip => {
                self.rotation_load_stick_slip_n_m(omega, motor_torque_n_m, hold_gain, inp, rock)
            }
        }
    }

    /// T_load under stiction (Karnopp's law for a load held over an interval `H`): with `J`
    /// the rotating inertia at the motor and `T_s = max(0, T_c) / (a2 a4)` the static torque,
    ///
    /// ```text
    /// T_hold = T_M + (J/H) ω                  the torque that stops the motor within H
    /// stick  (|T_hold| <= T_s and (J/H)|ω| <= T_s):  T_load = T_hold
    /// slip   (otherwise):   T_load = ((b2/2π) ω + T_c sgn(ω)) / (a2 a4)   (sgn of T_hold at ω = 0)
    /// ```
    ///
    /// `hold_gain` is `J/H` \[N m s/rad\]. A motor torque below `T_s` keeps the bit at rest
    /// (the stall eq. 30 predicts, `a2 a4 T_M < a2 κ |R|`); above it the bit breaks free and
    /// slides as eq. 30 says.
    pub fn rotation_load_stick_slip_n_m(
        &self,
        omega: f64,
        motor_torque_n_m: f64,
        hold_gain: f64,
        inp: &RockInputs,
        rock: &RockProperties,
    ) -> f64 {
        let p = &self.params;
        let scale = p.a2_m * p.a4_per_m;
        let coulomb = -p.a2_m * rock.torque_factor * self.rock_tangential_force_n(inp);
        let t_s = coulomb.max(0.0) / scale.abs();
        let hold = motor_torque_n_m + hold_gain * omega;
        if hold.abs() <= t_s && (hold_gain * omega).abs() <= t_s {
            return hold;
        }
        let dir = if omega != 0.0 {
            omega.signum()
        } else {
            hold.signum()
        };
        let c2 = p.b2_n_m_s / (2.0 * std::f64::consts::PI);
        (c2 * omega + coulomb * dir) / scale
    }
}
