//! The coupled drill (`tophammer run`): hydraulic feed and rotation circuits, percussion, rock
//! model, rock that varies with depth and time, and the FE drill string, stepped together.
//!
//! # Coupling scheme
//!
//! Time advances in exchange intervals `H` (`drilling.exchange_period_s`, default 0.1 ms).
//! At the start of each interval, with everything known at that instant:
//!
//! 1. the rock under the bit is looked up at the current depth and time
//!    (`RockProfile::at`); if its bit-rock boundary differs from the string model's by more than
//!    `drilling.boundary_update_rel`, the string model is re-projected for the new boundary
//!    (`ReducedString::with_boundary`, cached) and its state carried over; the remaining small
//!    difference `(dk, dd)` acts as a bit-end force `-(dk u_b + dd v_b)` from the previous string
//!    step (explicit, one step of lag); with `rock.bit_contact = "unilateral"` that force also
//!    cancels the whole boundary while it would pull the bit (`rock/contact.rs`);
//! 2. the sensors sample the plant, and the interval's commands are taken: the schedules of
//!    `[drilling.commands]`, a controller's held commands, or the caller's
//!    ([`Drill::advance`]);
//! 3. the rock's resisting force on the feed, `F_rock(v)` (eq. 29 solved for the force that
//!    makes its steady penetration rate equal the feed speed `v`), and its load torque on the
//!    motor, `T_load(w)` (eq. 30), are evaluated at the current feed speed and rotation speed
//!    and held over the interval (ZOH);
//! 4. the feed and rotation circuits advance over `H` (TR-BDF2, adaptive inside `H`);
//! 5. the drill string takes `H / dt` exact steps; at each, the drill-end force is the
//!    percussion force plus the feed force `F_rock` transmitted through the string. Quiet
//!    spans (no percussion force, no wave window open, the linear contact law) are evaluated
//!    from tables of held steps ([`HeldSteps`](crate::drill_string::HeldSteps): each step's bit motion and recorded outputs by
//!    dot products, the state advanced once per span), with the same results to rounding
//!    ([`Drill::with_held_steps`]).
//!
//! The hold in step 3 is explicit: the rock's damping on the feed, `dF_rock/dv` (about
//! 6.4e6 N s/m with the defaults), against the feed's moving mass limits `H` for stability to
//! about 0.19 ms (`docs/model/rock.md`, "As a load on the hydraulic circuits"); the default
//! 0.1 ms is inside it. [`Drill::new`] refuses an `H` beyond the limit of the scenario's own
//! feed mass and rock ([`Drill::exchange_stability_limit`], `2 m / c` less 10 %). During a run,
//! a feed speed, rotation speed, gauge strain or bit displacement from the rock surface beyond
//! every physical bound stops the run with
//! [`SimError::Runaway`]; what was recorded is kept and the results are marked failed. The
//! gauge bound and the peak gauge stress are taken at every string step, recorded or not.
//!
//! # Energy balance
//!
//! ```text
//! W_perc + W_feed = W_rock + D_Rayleigh + E_string + L_static
//! ```
//!
//! `W_perc = Σ F_perc Δx_d` and `W_feed = Σ F_rock Δx_d` (exact for the held forces),
//! `W_rock` the trapezoid of `f_c v_b`, `E_string` the string's kinetic and strain energy
//! without the rock's spring, `L_static = Σ Δu^T R Δu / 2` the static correction's numerical
//! loss at input changes; `D_Rayleigh` is the rest. Every 10 exchange intervals (and at the
//! end of [`Drill::run`]) the stepper updates it; a decrease beyond 1e-4 of the work done
//! (energy that no force delivered) stops the run with [`SimError::Runaway`] ("energy
//! balance"). The summary reports every term.
//!
//! A run stops at `drilling.duration_s`: when `H` does not divide it the last interval is cut
//! ([`Stepper::end_at`]). [`Drill::advance`] reaches its `until_s` at the next interval end.
//! The string and percussion do not feed back on the hydraulics (the paper's assumption of
//! constant contact); their coupling to the rock is through the boundary values.
//!
//! The hole depth is the deepest point reached: `initial_depth_m` plus the cylinder's furthest
//! travel since the start (it never decreases). While the feed is retracted above it the bit
//! is off the bottom and the rock neither resists the feed nor loads the rotation.
//!
//! # Penetration from the wave
//!
//! With `rock.penetration = "indentation"` the rock is fixed in the ground
//! (`docs/model/rock.md`, "Penetration from the wave"):
//!
//! ```text
//! r(t) = x_feed(t) − x_feed(0)      the string frame's rigid motion (linear over an interval
//!                                    between the cylinder's positions at its ends)
//! z = u_b + r                       the bit in the ground, what the contact law sees
//! depth = initial_depth_m + h       h the law's hole bottom (the permanent indentations)
//! δ = −x_d                          the damper's compression (x_d the drill end's
//!                                    displacement in the string's frame, the body's)
//! F_d = max(0, k_d δ + c_d δ̇)       while δ > 0: the damper's force on the shank, solved
//!                                    each string step with the piston's contact
//! F_drill_end = F_perc + F_d,       F_feed = mean_H[F_d] + LP[F_perc]
//! ```
//!
//! The rock-drill body is the feed's moving mass (`circuits.params.feed.cylinder`: the rock
//! drill and its cradle): the feed cylinder's force acts on it and its speed is the rod's; the
//! string's frame moves with it. The damper (`percussion.damper`) between the body and the
//! shank carries the feed force to the string; the feed carries the damper's mean force over
//! the last interval and the hammer's mean reaction, `LP` a first-order low-pass of the
//! intervals' mean percussion force with `rock.feed_load_time_constant_s`
//! (docs/model/hammer.md, "Body and damper"). Eq. (29) is not
//! used; eq. (30) loads the rotation while the bit touched the bottom in the last interval.
//! The bit leaves the bottom when the feed retracts; the depth stays.
//!
//! # Controllers
//!
//! With a [`Controller`] (the scenario's `[controller]`, or any user type through
//! [`Drill::run_with_controller`]), step 2 reads it: at each interval start the sensors
//! ([`Sensors`](crate::control::Sensors)) are offered the true measurements of that instant (the
//! circuit outputs, gauge 0's strain, the depth, the percussion flow and pressure of the last
//! interval); when the controller's sample is due it reads the sensors' delayed reading and
//! returns its commands, which replace the schedules of `[drilling.commands]` it sets and are
//! held until its next sample (ZOH). Without a controller the schedules act directly, as
//! before, bit for bit.
//!
//! # Per-blow wave analysis
//!
//! While a blow's incident or reflected window is open at gauge 0 (`crate::stress_wave`), the
//! gauge's strain is evaluated at every string step and fed to a [`BlowAnalyser`]; each
//! finished blow gives a row of the `blows` group, the `wave.*` channels of the `drill` group,
//! the summary's wave figures and the controller's `reflected_*_fraction` measurements (of a
//! second analyser that adds the sensors' strain noise, when they have some).
//!
//! # The step API
//!
//! [`Drill`] holds only what was built; [`DrillState`] everything that changes (serialisable:
//! [`DrillState::to_bytes`]); a [`Stepper`] only scratch. [`Drill::advance`] takes whole
//! exchange intervals with commands the caller gives ([`CommandValues`]) until a time, reports
//! to an [`Observer`] and returns what the sensors read and why it stopped ([`StepReport`]);
//! [`Drill::run`] and [`Drill::run_with_controller`] are short loops over the same stages.

mod observer;
mod state;
mod stepper;

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::control::{CommandValues, Measurements, SensorParams, SensorState};
pub use crate::control::{Controller, DrillCommands};
use crate::drill_string::{DrillStringModel, DrillStringParams, ReducedString, StringModel};
use crate::error::{check_param, check_positive, ModelError, Problems, SimError};
use crate::hammer::{Damper, Piston};
use crate::hydraulics::circuits::{FeedCircuit, RotationCircuit};
use crate::hydraulics::runner::CircuitsParams;
use crate::percussion::{Percussion, PercussionParams};
use crate::record::{Recorder, StopFlag};
use crate::rock::{ContactLaw, RockContact, RockModel, RockModelParams, RockProfile};
use crate::stress_wave::{BlowAnalyser, BlowWindows};

pub use observer::{
    blow_channel, control_channels, describe_gauges, drill_channel, gauge_channel, motion_channel,
    motion_channels, strain_channel, strain_channels, BlowRow, ControlSample, DrillRow,
    IntervalView, MotionRow, Observer, Recording, BLOWS_GROUP, CONTROL_GROUP, DRILL_GROUP,
    STRAIN_GROUP,
};
pub use state::{
    ControllerClock, DrillState, EnergyBalance, FeedLoad, HammerState, Projection, ProjectionKey,
    RunTotals, SteadyTotals,
};

/// The state of a run of a [`Drill`] on string model `S` under contact law `L`.
pub type StateOf<S, L> = DrillState<<S as StringModel>::State, <L as ContactLaw>::Memory>;
pub use stepper::{PlantReading, Stepper};

/// Run settings of the coupled simulation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DrillingParams {
    /// Simulated time \[s\].
    pub duration_s: f64,
    /// H: exchange interval between hydraulics, rock and string \[s\].
    pub exchange_period_s: f64,
    /// Depth of the bit at the start \[m\].
    pub initial_depth_m: f64,
    /// Relative change of the rock's axial k or d (against the string model's) that triggers a
    /// re-projection of the string model \[-\].
    pub boundary_update_rel: f64,
    /// Recording period of the fast group (gauge strain and stress, forces) \[s\].
    pub strain_period_s: f64,
    /// Recording period of the slow group (hydraulics, depth, rock) \[s\].
    pub drill_period_s: f64,
    /// Start of the steady-state window of the summary's `steady_*` figures \[s\].
    pub steady_state_from_s: f64,
    /// The operator's commands.
    pub commands: DrillCommands,
}

impl Default for DrillingParams {
    fn default() -> Self {
        Self {
            duration_s: 1.0,
            exchange_period_s: 1e-4,
            initial_depth_m: 0.0,
            // 5 %: the explicit remainder -(dk u_b + dd v_b) converges with gain |dd / d_m|
            // (tests/drilling.rs: 3e-4 of the gauge stress against re-projecting at 0.1 %),
            // and each re-projection costs milliseconds (a complex eigendecomposition)
            boundary_update_rel: 0.05,
            strain_period_s: 1e-6,
            drill_period_s: 1e-3,
            // twice the rotation's time constant 2 pi a1 / b2 = 0.155 s (eq. 30, Table II):
            // the spin-up is over; the feed settles within tens of milliseconds
            steady_state_from_s: 0.3,
            commands: DrillCommands::default(),
        }
    }
}

impl DrillingParams {
    /// Checks ranges (the string's step is needed to check the periods).
    pub fn validate(&self, string_dt: f64) -> Result<(), ModelError> {
        let mut p = Problems::new();
        p.check(check_param(
            "duration_s",
            self.duration_s,
            self.duration_s > 0.0 && self.duration_s <= 3600.0,
            "must be in (0, 3600] s",
        ));
        let steps = self.duration_s / string_dt;
        let max = crate::drill_string::params::MAX_STRING_STEPS;
        p.check(check_param(
            "duration_s",
            self.duration_s,
            steps <= max || !steps.is_finite(),
            &format!(
                "gives {steps:.3e} string steps (duration_s / drill_string.time_step_s = \
                 {string_dt} s), more than {max:e}: at a few microseconds per step that is more \
                 than half a day of computing; shorten the run or lengthen the step"
            ),
        ));
        let in_range = p.part(check_param(
            "exchange_period_s",
            self.exchange_period_s,
            self.exchange_period_s >= string_dt && self.exchange_period_s <= 1e-3,
            &format!("must be in [drill_string.time_step_s = {string_dt} s, 1e-3 s]"),
        ));
        let n = self.exchange_period_s / string_dt;
        if in_range.is_some() {
            p.check(check_param(
                "exchange_period_s",
                self.exchange_period_s,
                (n - n.round()).abs() < 1e-6,
                &format!("must be a whole multiple of drill_string.time_step_s = {string_dt} s"),
            ));
        }
        p.check(check_param(
            "initial_depth_m",
            self.initial_depth_m,
            self.initial_depth_m >= 0.0,
            "must be >= 0",
        ));
        p.check(check_param(
            "boundary_update_rel",
            self.boundary_update_rel,
            self.boundary_update_rel > 0.0 && self.boundary_update_rel <= 0.1,
            "must be in (0, 0.1]",
        ));
        p.check(check_param(
            "strain_period_s",
            self.strain_period_s,
            self.strain_period_s >= string_dt * (1.0 - 1e-9),
            &format!("must be >= drill_string.time_step_s = {string_dt} s"),
        ));
        p.check(check_positive("drill_period_s", self.drill_period_s));
        p.check(check_param(
            "steady_state_from_s",
            self.steady_state_from_s,
            self.steady_state_from_s >= 0.0,
            "must be >= 0 s",
        ));
        p.check(self.commands.validate());
        p.finish()
    }
}

/// Figures of a coupled run, over its whole history from the initial state.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct DrillSummary {
    /// Simulated time \[s\].
    pub simulated_s: f64,
    /// Depth at the end \[m\].
    pub final_depth_m: f64,
    /// Mean penetration rate over the whole run, collaring included \[m/min\].
    pub penetration_rate_m_per_min: f64,
    /// Mean rotation speed over the whole run, spin-up included \[rpm\].
    pub mean_rotation_speed_rpm: f64,
    /// Standard deviation of the rotation speed over the whole run \[rpm\].
    pub rotation_speed_std_rpm: f64,
    /// Start of the steady-state window, `drilling.steady_state_from_s` (the window is
    /// `[steady_from_s, simulated_s]`; the `steady_*` figures are 0 if the run ended before
    /// it) \[s\].
    pub steady_from_s: f64,
    /// Mean penetration rate in the steady-state window \[m/min\].
    pub steady_penetration_rate_m_per_min: f64,
    /// Mean rotation speed in the steady-state window \[rpm\].
    pub steady_mean_rotation_speed_rpm: f64,
    /// Standard deviation of the rotation speed in the steady-state window \[rpm\].
    pub steady_rotation_speed_std_rpm: f64,
    /// Blows struck.
    pub blows: u64,
    /// Mean work of the percussion force per completed blow (one whose force has ended; a blow
    /// still under way at the end of the run does not count) \[J\].
    pub percussion_work_per_blow_j: f64,
    /// W_perc: work of the percussion force on the drill end \[J\].
    pub percussion_energy_j: f64,
    /// `W_perc / Σ p_perc Q_perc H`: the percussion's mechanical work against the hydraulic
    /// energy it was given. Above 1 the prescribed force did more work than its hydraulics
    /// can deliver (a force at a ringing drill end, docs/model/percussion.md): the figures of
    /// such a run are not physical; a piston model is the cure (the hammer issue) \[-\].
    pub percussion_power_ratio: f64,
    /// W_feed: work of the feed force on the drill end (the string's static compression and
    /// its ringing under the feed) \[J\].
    pub feed_work_j: f64,
    /// W_rock: work of the string on the bit-rock boundary (its spring's energy and its
    /// damper's dissipation) \[J\].
    pub rock_energy_j: f64,
    /// D_Rayleigh: energy dissipated by the string's Rayleigh damping,
    /// `W_perc + W_feed − W_rock − E_string − L_static` (checked during the run: it never
    /// decreases) \[J\].
    pub rayleigh_dissipation_j: f64,
    /// E_string: kinetic and strain energy in the string at the end (the rock's spring
    /// excluded) \[J\].
    pub string_energy_j: f64,
    /// L_static: energy the truncated modes' static correction takes at each change of the
    /// string's inputs, `Δu^T R Δu / 2` (numerical, of order `dt`: 5e-4 of the percussion
    /// work at 1 us on the paper scenario, 0 with every axial mode kept) \[J\].
    pub static_correction_loss_j: f64,
    /// `W_rock / (W_perc + W_feed)`: the fraction of the work done on the string that went
    /// into the rock \[-\].
    pub rock_work_fraction: f64,
    /// `D_Rayleigh / (W_perc + W_feed)`: the fraction dissipated in the string \[-\].
    pub rayleigh_dissipation_fraction: f64,
    /// `E_string / (W_perc + W_feed)`: the fraction still in the string at the end \[-\].
    pub string_energy_fraction: f64,
    /// Blows whose incident and reflected waves gauge 0 saw to the end
    /// (`stress_wave.rs`; 0 without a gauge on the rod).
    pub wave_blows_analysed: u64,
    /// Mean energy of the incident wave at gauge 0 per analysed blow, `E A c ∫ ε'² dt` \[J\].
    pub incident_wave_energy_per_blow_j: f64,
    /// `E_r / E_i` of the first blow analysed: struck into the rod at rest, its windows hold
    /// its own incident and reflected waves only, so this is the energy the bit end reflects
    /// \[-\].
    pub first_blow_reflected_fraction: f64,
    /// `E_r,t / E_i` of the first blow analysed: the part reflected as tension \[-\].
    pub first_blow_tension_fraction: f64,
    /// `Σ E_r / Σ E_i` over the analysed blows: the strain energy in the reflected windows
    /// against the incident ones. After the first blow the windows also hold the ringing of
    /// earlier blows, so this is a ringing indicator (1.9 on the paper scenario), not a
    /// reflected fraction \[-\].
    pub window_energy_ratio: f64,
    /// `Σ E_r,t / Σ E_i`: the tensile strain energy in the reflected windows against the
    /// incident ones (ringing included, like [`DrillSummary::window_energy_ratio`]; tension
    /// means a bit off the rock only under `rock.bit_contact = "unilateral"`) \[-\].
    pub window_tension_ratio: f64,
    /// Craters the indentation law completed: loadings that indented the rock and were left
    /// (a blow's, and the string's landings after its rebound; `rock.bit_contact =
    /// "indentation"`; 0 under the other laws).
    pub craters: u64,
    /// The depth drilled (the permanent indentations) per complete blow cycle (a blow's
    /// start to the next's: its crater and the landings after it) \[m\].
    pub indentation_per_blow_m: f64,
    /// The indentation law's loop work per complete blow cycle, the energy the rock took for
    /// good (the craters' loop work, docs/model/rock.md) \[J\].
    pub rock_work_per_blow_j: f64,
    /// `rock_work_per_blow_j / percussion_work_per_blow_j`: the fraction of a blow's percussion work
    /// that the rock took for good \[-\].
    pub blow_efficiency: f64,
    /// Most compressive stress at gauge 0 over every string step \[Pa\].
    pub peak_gauge_stress_pa: f64,
    /// Highest feed side-A pressure \[Pa\].
    pub peak_feed_pressure_pa: f64,
    /// Highest rotation port-A pressure \[Pa\].
    pub peak_rotation_pressure_pa: f64,
    /// Time with poor bit-rock contact: summed string steps in which the bit-rock boundary
    /// force is tensile (the spring and damper pull the bit toward the rock, which a real
    /// contact cannot do) \[s\].
    pub poor_contact_time_s: f64,
    /// Controller samples taken (0 without a controller).
    pub controller_samples: u64,
    /// Re-projections of the string for new boundary values.
    pub boundary_updates: u64,
    /// String steps of quiet spans evaluated from tables of held steps
    /// ([`Drill::with_held_steps`]) instead of stepped one by one.
    pub held_steps: u64,
    /// Whether the run was stopped before its end.
    pub interrupted: bool,
    /// The piston's figures (with `percussion.piston`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hammer: Option<HammerSummary>,
    /// The damper's figures (under `rock.penetration = "indentation"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damper: Option<DamperSummary>,
}

/// The damper's figures of a coupled run (`percussion.damper`, docs/model/hammer.md, "Body
/// and damper"): `W_d = E_d + D_d`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct DamperSummary {
    /// δ = −x_d: the damper's compression at the end \[m\].
    pub compression_m: f64,
    /// F_d: the damper's force over the last string step \[N\].
    pub force_n: f64,
    /// W_d: the work the shank did on the damper, `Σ F_d (δ_e − δ_s)` (the feed's work on the
    /// string, `feed_work_j`, is `−W_d`) \[J\].
    pub absorbed_j: f64,
    /// E_d = k_d δ² / 2: the spring's energy at the end \[J\].
    pub stored_j: f64,
    /// D_d = W_d − E_d: dissipated in the dashpot (and the spring's energy lost when the
    /// damper leaves the shank) \[J\].
    pub dissipated_j: f64,
}

/// The piston's figures of a coupled run (`percussion.piston`, docs/model/hammer.md).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct HammerSummary {
    /// Blows the piston struck.
    pub strikes: u64,
    /// Mean kinetic energy of the piston at impact, `m v0^2 / 2` per blow \[J\].
    pub piston_energy_per_blow_j: f64,
    /// `W_rock / Σ m v0^2 / 2`: the transfer efficiency from the piston to the rock per
    /// blow \[-\].
    pub rock_transfer_efficiency: f64,
    /// The piston's energy when the return stroke took it, summed \[J\].
    pub returned_to_piston_j: f64,
    /// The work of closing gaps within a step, summed (docs/model/hammer.md) \[J\].
    pub contact_loss_j: f64,
}

/// What the coupled drill keeps of [`DrillingParams`]: how its parts are coupled.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Coupling {
    /// H: exchange interval between hydraulics, rock and string \[s\].
    pub exchange_period_s: f64,
    /// Depth of the bit at the start \[m\].
    pub initial_depth_m: f64,
    /// Relative boundary change that triggers a re-projection of the string model \[-\].
    pub boundary_update_rel: f64,
    /// Start of the summary's steady-state window \[s\].
    pub steady_state_from_s: f64,
}

impl DrillingParams {
    /// The coupling part.
    pub fn coupling(&self) -> Coupling {
        Coupling {
            exchange_period_s: self.exchange_period_s,
            initial_depth_m: self.initial_depth_m,
            boundary_update_rel: self.boundary_update_rel,
            steady_state_from_s: self.steady_state_from_s,
        }
    }
}

/// Why [`Drill::advance`] returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The requested time was reached.
    Reached,
    /// The stop flag was raised (Ctrl-C, SIGTERM, a user): between intervals, or inside a
    /// very long one (then the state is at its last whole string step, not at an interval's
    /// end, and should only be summarised).
    Interrupted,
}

/// What [`Drill::advance`] returns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepReport {
    /// Why it returned.
    pub reason: StopReason,
    /// The time reached \[s\].
    pub t: f64,
    /// The sensors' reading at that time (delayed and noisy as the sensors are).
    pub readings: Measurements,
}

/// The coupled drill: every model built once, immutable; `S` is the string model
/// ([`ReducedString`] by default, or the dense baseline), `L` the bit-rock contact law
/// ([`RockContact`], the scenario's `rock.bit_contact`, by default; any [`ContactLaw`] with
/// [`Drill::with_contact_law`]).
pub struct Drill<S: StringModel = ReducedString, L: ContactLaw = RockContact> {
    string: Arc<S>,
    string_params: DrillStringParams,
    hydraulics: CircuitsParams,
    percussion: Percussion,
    rock: RockModel,
    profile: RockProfile,
    coupling: Coupling,
    sensors: SensorParams,
    /// The bit-rock contact law.
    contact: L,
    /// The axial modes the string model keeps, and all it has (a law that lets the bit lift
    /// off needs them all: `rock::contact::check_modes`).
    axial_modes: (usize, usize),
    /// Whether quiet spans of the string are evaluated from tables ([`Drill::with_held_steps`]).
    held_steps: bool,
    /// The piston striking the drill end (`percussion.piston`; none: the prescribed pulse).
    piston: Option<Piston>,
    /// The damper between the rock-drill body and the shank (`percussion.damper`, under
    /// `rock.penetration = "indentation"`; none: the feed force acts at the drill end).
    damper: Option<Damper>,
}

impl Drill {
    /// Builds every model on the reduced modal string of `string_model`; the percussion force
    /// acts on the rod's area (`string_model.params.rod.area_m2` replaces
    /// `percussion.rod_area_m2`). `params` is checked (its commands too, and the exchange
    /// interval's stability against them); the drill keeps its [`Coupling`].
    pub fn new(
        string_model: DrillStringModel,
        hydraulics: CircuitsParams,
        percussion: PercussionParams,
        rock: RockModelParams,
        profile: RockProfile,
        params: DrillingParams,
    ) -> Result<Self, ModelError> {
        let string = string_model.reduced.clone();
        Self::on_string(
            string,
            &string_model,
            hydraulics,
            percussion,
            rock,
            profile,
            &params,
        )
    }
}

impl<S: StringModel> Drill<S, RockContact> {
    /// [`Drill::new`] on the string model `string` (built from `string_model`, e.g. its dense
    /// baseline).
    pub fn on_string(
        string: S,
        string_model: &DrillStringModel,
        hydraulics: CircuitsParams,
        mut percussion: PercussionParams,
        rock: RockModelParams,
        profile: RockProfile,
        params: &DrillingParams,
    ) -> Result<Self, ModelError> {
        params.validate(string_model.params.time_step_s)?;
        // a layer's boundary values not given are the string's own (declared once)
        let profile = profile.resolved(&string_model.params.boundary);
        profile.validate()?;
        let axial_modes = crate::rock::contact::axial_modes(string_model);
        let contact = RockContact {
            kind: rock.bit_contact,
            indentation: rock.indentation,
        };
        crate::rock::contact::check_modes(&contact, axial_modes)?;
        percussion.rod_area_m2 = string_model.params.rod.area_m2;
        let piston = percussion
            .piston
            .clone()
            .map(|p| Piston::new(p, string.dt(), "percussion.piston"))
            .transpose()?;
        let damper = (rock.penetration == crate::rock::Penetration::Indentation)
            .then(|| Damper::new(percussion.damper, string.dt()))
            .transpose()?;
        let drill = Self {
            piston,
            damper,
            contact,
            axial_modes,
            string: Arc::new(string),
            string_params: string_model.params.clone(),
            percussion: Percussion::new(percussion)?,
            rock: RockModel::new(rock)?,
            hydraulics,
            profile,
            coupling: params.coupling(),
            sensors: SensorParams::default(),
            held_steps: true,
        };
        drill.check_wave_windows()?;
        let h_max = drill.exchange_stability_limit();
        check_param(
            "drilling.exchange_period_s",
            params.exchange_period_s,
            params.exchange_period_s <= h_max,
            &format!(
                "must be <= {h_max:.3e} s: the rock's damping on the feed is held explicitly over \
                 an exchange interval, which is stable only while c H / m < 2 (c the rock's \
                 damping, m the feed's moving mass; limit with a 10 % margin)"
            ),
        )?;
        Ok(drill)
    }
}

impl<S: StringModel, L: ContactLaw> Drill<S, L> {
    /// The drill with the bit-rock contact law `law` in place of the scenario's (a law of the
    /// user's, with or without memory: its memory is part of the run's state). A law other
    /// than the linear one needs every axial mode of the string model.
    pub fn with_contact_law<L2: ContactLaw>(self, law: L2) -> Result<Drill<S, L2>, ModelError> {
        crate::rock::contact::check_modes(&law, self.axial_modes)?;
        Ok(Drill {
            string: self.string,
            string_params: self.string_params,
            hydraulics: self.hydraulics,
            percussion: self.percussion,
            rock: self.rock,
            profile: self.profile,
            coupling: self.coupling,
            sensors: self.sensors,
            contact: law,
            axial_modes: self.axial_modes,
            held_steps: self.held_steps,
            piston: self.piston,
            damper: self.damper,
        })
    }

    /// The bit-rock contact law.
    pub fn contact_law(&self) -> &L {
        &self.contact
    }

    /// Whether the rock is fixed in the ground and the penetration comes from the contact
    /// law's indentation (`rock.penetration = "indentation"`).
    pub fn ground_fixed(&self) -> bool {
        self.rock.params.penetration == crate::rock::Penetration::Indentation
    }

    /// Whether quiet spans of the string come from tables ([`Drill::with_held_steps`]): on,
    /// with the linear contact law and no damper (the damper is solved at every step).
    pub fn quiet_spans(&self) -> bool {
        self.held_steps && self.contact.is_linear() && self.damper.is_none()
    }

    /// How many of [`MotionRow`]'s channels the `strain` group records after the forces: all
    /// with the piston, all but the piston's with a law that indents the rock, none otherwise
    /// and none in a run with quiet spans ([`Drill::quiet_spans`]: they evaluate only the bit
    /// and the gauges; the channels would be wrong there).
    pub fn motion_channels(&self) -> usize {
        let indents = self.contact.crater(&L::Memory::default()).is_some();
        match (self.piston.is_some(), indents) {
            _ if self.quiet_spans() => 0,
            (true, _) => MotionRow::N,
            (false, true) => MotionRow::N - 1,
            (false, false) => 0,
        }
    }

    /// The drill with the sensors `sensors` (sample period, delay, noise): what
    /// [`Drill::advance`] reports and a controller reads.
    pub fn with_sensors(mut self, sensors: SensorParams) -> Result<Self, ModelError> {
        sensors
            .validate()
            .map_err(|e| e.within("controller.sensors"))?;
        self.sensors = sensors;
        Ok(self)
    }

    /// Whether quiet spans of the string (no blow, no wave window open, the linear contact
    /// law: most of a run) are evaluated from tables of the step's powers (the outputs of each
    /// step by one dot product, the state advanced once per span) instead of stepping it
    /// (`true`, the default, is 2 to 3 times faster). Both give the same results to rounding
    /// (`tests/drilling.rs`); `false` is for checking that.
    pub fn with_held_steps(mut self, on: bool) -> Self {
        self.held_steps = on;
        self
    }

    /// The coupling parameters.
    pub fn coupling(&self) -> &Coupling {
        &self.coupling
    }

    /// The sensors.
    pub fn sensors(&self) -> &SensorParams {
        &self.sensors
    }

    /// The drill string's parameters.
    pub fn string_params(&self) -> &DrillStringParams {
        &self.string_params
    }

    /// The string model of the scenario's boundary (re-projections are built from it).
    pub fn base_string(&self) -> &Arc<S> {
        &self.string
    }

    /// The number of strain gauges.
    pub fn gauge_count(&self) -> usize {
        self.string_params.gauge_positions_m.len()
    }

    /// Whether a blows group is recorded: gauge 0 is on the rod with windows long enough.
    pub fn analyses_blows(&self) -> bool {
        self.blow_windows().is_some()
    }

    /// Gauge 0's per-blow wave windows (`stress_wave.rs`), with the drill-end echo removed
    /// where the drill end is free after the pulse (the prescribed percussion force: no
    /// piston, no damper) and the string's waves are the continuous rod's.
    pub fn blow_windows(&self) -> Option<BlowWindows> {
        let w = BlowWindows::for_gauge(&self.string_params, 0)?;
        let free_end = self.piston.is_none() && self.damper.is_none();
        let echo_free = free_end && self.string.continuous_waves();
        Some(if echo_free { w.with_echo_removal() } else { w })
    }

    /// Gauge 0's wave windows hold a whole pulse: shorter windows would cut the incident and
    /// the reflected waves into each other and give nonsense energies.
    fn check_wave_windows(&self) -> Result<(), ModelError> {
        let Some(w) = self.blow_windows() else {
            return Ok(());
        };
        let pulse = self.percussion.pulse_duration_s();
        let x = self.string_params.gauge_positions_m[0];
        check_param(
            "drill_string.gauge_positions_m",
            x,
            w.window_s() >= pulse,
            &format!(
                "puts gauge 0 where its wave windows, W = min(2 (L_rod - x)/c, 2 x/c) = {:.3e} s, \
                 are shorter than the percussion pulse ({pulse:.3e} s): the incident and reflected \
                 waves overlap there; move gauge 0 toward mid-rod",
                w.window_s()
            ),
        )
    }

    fn check_periods(&self, controller_s: f64) -> Result<(), ModelError> {
        let h = self.coupling.exchange_period_s;
        let msg = format!(
            "must be >= drilling.exchange_period_s = {h} s (controller and sensors are \
             evaluated at exchange-interval starts)"
        );
        check_param(
            "controller.sample_period_s",
            controller_s,
            controller_s >= h * (1.0 - 1e-9),
            &msg,
        )?;
        check_param(
            "controller.sensors.sample_period_s",
            self.sensors.sample_period_s,
            self.sensors.sample_period_s >= h * (1.0 - 1e-9),
            &msg,
        )
    }

    /// The largest exchange interval for which the explicit hold of the rock's resisting force
    /// on the feed is stable: `H < 2 m / c` with `c = dF_rock/dv` at its worst case (the
    /// largest over the layers, over every breakpoint of the d multiplier's steps, series or
    /// CSV record, and over the motor torque's clamp of eq. 29) and `m` the feed's moving
    /// mass, less 10 %.
    pub fn exchange_stability_limit(&self) -> f64 {
        let mut times = vec![0.0];
        self.profile.d_multiplier.breakpoint_times(&mut times);
        let mut slope = 0.0f64;
        for layer in &self.profile.layers {
            for &t in &times {
                let mid = 0.5 * (layer.from_m + layer.to_m.min(layer.from_m + 1.0));
                let props = self.profile.at(mid, t);
                slope = slope.max(self.rock.feed_resisting_force_slope_max(&props));
            }
        }
        let m = self.hydraulics.feed.cylinder.moving_mass_kg;
        if slope > 0.0 {
            0.9 * 2.0 * m / slope
        } else {
            f64::INFINITY
        }
    }

    /// The state at t = 0: circuits at rest, the string at rest and unloaded, no blow yet;
    /// the sensors' noise streams at their seed, `controller.sensors.noise_seed`.
    pub fn initial_state(&self) -> Result<StateOf<S, L>, SimError> {
        self.initial_state_seeded(self.sensors.noise_seed)
    }

    /// [`Drill::initial_state`] with the sensors' noise streams (the readings' and the noisy
    /// gauge's wave analysis) started from `seed` instead of the scenario's: the same drill,
    /// other draws of its sensor noise (`reset(seed)` of the bindings).
    pub fn initial_state_seeded(&self, seed: u64) -> Result<StateOf<S, L>, SimError> {
        let feed = FeedCircuit::new(self.hydraulics.feed.clone())?;
        let rot = RotationCircuit::new(self.hydraulics.rotation.clone())?;
        let waves = self.blow_windows().map(BlowAnalyser::new);
        // the analysis of the noisy gauge (none without noise: it would equal `waves`); its
        // stream is the sensors' seed's, mixed so it differs from theirs
        let s = &SensorParams {
            noise_seed: seed,
            ..self.sensors.clone()
        };
        let sensed = waves.as_ref().filter(|_| s.strain_noise > 0.0).map(|w| {
            let seed = s.noise_seed ^ 0xA5A5_5A5A_C3C3_3C3C;
            BlowAnalyser::new(*w.windows()).with_strain_noise(s.strain_noise, seed)
        });
        let x0 = self.hydraulics.initial_position_m;
        Ok(DrillState {
            t: 0.0,
            interval: 0,
            feed: feed.initial_state(0.0, x0),
            rotation: rot.initial_state(0.0),
            circuit_inputs: Default::default(),
            percussion: self.percussion.initial_state(),
            string: self.string.zero_state(),
            string_inputs: Default::default(),
            projection: None,
            projections: Vec::new(),
            bit: Default::default(),
            percussion_force_n: 0.0,
            blow_drill_end_m: None,
            x0,
            last_commands: None,
            waves,
            sensed_waves: sensed,
            sensors: SensorState::new(s),
            controller: ControllerClock::default(),
            totals: RunTotals::default(),
            piston: self.piston.as_ref().map(|p| HammerState {
                piston: p.initial_state(),
                ..Default::default()
            }),
            hole_depth_m: self.coupling.initial_depth_m,
            feed_load: Default::default(),
        })
    }

    /// Advances `state` by whole exchange intervals with the commands `cmds` (clamped to
    /// their channels' ranges; non-finite ones refused) until its time reaches `until_s`
    /// \[s\] (less half a string step; an `until_s` between interval ends is reached at the
    /// next one), reporting to `obs`; stops early, between intervals, when `stop` is raised.
    /// `stepper` may be new or have advanced any state of this drill before: the result is
    /// the same.
    pub fn advance(
        &self,
        stepper: &mut Stepper<S, L>,
        state: &mut StateOf<S, L>,
        cmds: &CommandValues,
        until_s: f64,
        obs: &mut impl Observer,
        stop: Option<&StopFlag>,
    ) -> Result<StepReport, SimError> {
        let cmds = cmds.checked(state.t)?;
        stepper.sync(self, state)?;
        let half = 0.5 * self.string.dt();
        let mut reason = StopReason::Reached;
        while state.t < until_s - half {
            if stop.is_some_and(StopFlag::is_stop_requested) {
                reason = StopReason::Interrupted;
                break;
            }
            let plant = stepper.begin_interval(self, state)?;
            if !stepper.finish_interval(self, state, &plant, &cmds, obs, stop)? {
                reason = StopReason::Interrupted;
                break;
            }
        }
        Ok(StepReport {
            reason,
            t: state.t,
            readings: self.sensors.read(&state.sensors, state.t, half),
        })
    }

    /// Runs from `state` to `plan.duration_s` with the open-loop commands of `plan`,
    /// recording into `rec` at `plan`'s periods.
    pub fn run(
        &self,
        state: &mut StateOf<S, L>,
        plan: &DrillingParams,
        rec: &mut Recorder,
        stop: Option<&StopFlag>,
        progress: impl FnMut(f64),
    ) -> Result<DrillSummary, SimError> {
        self.run_loop(state, plan, None, rec, stop, progress)
    }

    /// Runs like [`Drill::run`] with `ctrl` in the loop (any [`Controller`], a built-in one or
    /// a user's), reading the drill's sensors ([`Drill::with_sensors`]). Its sample period
    /// and the sensors' must be `>= drilling.exchange_period_s`.
    pub fn run_with_controller(
        &self,
        state: &mut StateOf<S, L>,
        plan: &DrillingParams,
        rec: &mut Recorder,
        stop: Option<&StopFlag>,
        progress: impl FnMut(f64),
        ctrl: &mut dyn Controller,
    ) -> Result<DrillSummary, SimError> {
        self.check_periods(ctrl.sample_period())?;
        self.run_loop(state, plan, Some(ctrl), rec, stop, progress)
    }

    /// The loop of [`Drill::run`]: at each interval start the plant is read, the commands are
    /// the schedules' or the controller's (sampled when due, held between samples), then the
    /// interval is finished.
    fn run_loop(
        &self,
        state: &mut StateOf<S, L>,
        plan: &DrillingParams,
        mut ctrl: Option<&mut dyn Controller>,
        rec: &mut Recorder,
        stop: Option<&StopFlag>,
        mut progress: impl FnMut(f64),
    ) -> Result<DrillSummary, SimError> {
        let dt = self.string.dt();
        let periods = (plan.strain_period_s, plan.drill_period_s, dt);
        let mut obs = Recording::new(rec, self.gauge_count(), self.analyses_blows(), periods)?;
        obs.add_motion(self.motion_channels())?;
        obs.describe_gauges(self.string_params())?;
        if let Some(c) = ctrl.as_deref() {
            obs.add_control(c.set_points(), c.sample_period())?;
        }
        let mut stepper = Stepper::new(self)?;
        stepper.sync(self, state)?;
        stepper.end_at(plan.duration_s);
        let tol = 0.5 * dt;
        let mut interrupted = false;
        while state.t < plan.duration_s - tol {
            if stop.is_some_and(StopFlag::is_stop_requested) {
                interrupted = true;
                break;
            }
            let plant = stepper.begin_interval(self, state)?;
            let t = state.t;
            let mut cmds = plan.commands.values_at(t);
            if let Some(c) = ctrl.as_deref_mut() {
                let sampled = self.sample_controller(c, state, tol);
                cmds = cmds.with(&state.controller.held, t)?;
                if let Some(measured) = &sampled {
                    obs.control_sample(&ControlSample {
                        t,
                        measured,
                        set_points: c.set_points(),
                        commands: &cmds,
                    })?;
                }
            }
            if !stepper.finish_interval(self, state, &plant, &cmds, &mut obs, stop)? {
                interrupted = true;
                break;
            }
            progress(state.t);
        }
        if !interrupted {
            stepper.check_energy_balance(state)?;
        }
        let mut sum = self.summary(state)?;
        sum.interrupted = interrupted;
        Ok(sum)
    }

    /// The controller's sample at an interval start, if due: it reads the sensors and its
    /// commands are held until its next sample. Returns what it read when it sampled.
    fn sample_controller(
        &self,
        ctrl: &mut dyn Controller,
        state: &mut StateOf<S, L>,
        tol: f64,
    ) -> Option<Measurements> {
        let t = state.t;
        let period = ctrl.sample_period();
        let clock = &mut state.controller;
        if t < clock.next as f64 * period - tol {
            return None;
        }
        let y = self.sensors.read(&state.sensors, t, tol);
        clock.held = ctrl.update(t, &y);
        state.totals.controller_samples += 1;
        while clock.next as f64 * period <= t + tol {
            clock.next += 1;
        }
        Some(y)
    }

    /// The summary of the run that led from the initial state to `state`.
    pub fn summary(&self, state: &StateOf<S, L>) -> Result<DrillSummary, SimError> {
        let feed = FeedCircuit::new(self.hydraulics.feed.clone())?;
        let fo = feed.outputs(&state.feed, &state.circuit_inputs.0);
        let tot = &state.totals;
        let depth0 = self.coupling.initial_depth_m;
        let elapsed = state.t - 0.0;
        let mut sum = DrillSummary {
            simulated_s: state.t,
            final_depth_m: if self.ground_fixed() {
                state.hole_depth_m
            } else {
                state.hole_depth_m.max(depth0 + fo.position - state.x0)
            },
            blows: state.percussion.blows,
            percussion_energy_j: tot.percussion_work_j,
            rock_energy_j: tot.rock_work_j,
            peak_gauge_stress_pa: tot.peak_gauge_stress_pa,
            peak_feed_pressure_pa: tot.peak_feed_pressure_pa,
            peak_rotation_pressure_pa: tot.peak_rotation_pressure_pa,
            poor_contact_time_s: tot.poor_contact_time_s,
            controller_samples: tot.controller_samples,
            boundary_updates: tot.boundary_updates,
            held_steps: tot.held_steps,
            ..Default::default()
        };
        sum.penetration_rate_m_per_min = if elapsed > 0.0 {
            (sum.final_depth_m - depth0) / elapsed * 60.0
        } else {
            0.0
        };
        if tot.rotation_samples > 0 {
            let (m, sd) = mean_std(
                tot.rotation_samples,
                tot.rotation_speed_sum,
                tot.rotation_speed_sq_sum,
            );
            sum.mean_rotation_speed_rpm = m * RPM;
            sum.rotation_speed_std_rpm = sd * RPM;
        }
        // over the blows whose force has ended: a blow just begun does not count
        sum.percussion_work_per_blow_j = if tot.completed_blows > 0 {
            tot.completed_blow_work_j / tot.completed_blows as f64
        } else {
            0.0
        };
        if let Some(w) = state.waves.as_ref() {
            let total = w.total();
            sum.wave_blows_analysed = w.completed();
            if w.completed() > 0 && total.incident_j > 0.0 {
                sum.incident_wave_energy_per_blow_j = total.incident_j / w.completed() as f64;
                sum.window_energy_ratio = total.reflected_j / total.incident_j;
                sum.window_tension_ratio = total.reflected_tension_j / total.incident_j;
            }
            if let Some(first) = w.first() {
                sum.first_blow_reflected_fraction = first.reflected_fraction();
                sum.first_blow_tension_fraction = first.tension_fraction();
            }
        }
        sum.energy_balance(tot);
        if let Some(c) = self.contact.crater(&state.bit.memory) {
            sum.craters(&c, tot.craters_at_blow);
        }
        sum.steady_state(tot, state.t, self.coupling.steady_state_from_s);
        sum.hammer = state.piston.as_ref().map(|h| HammerSummary {
            strikes: h.strikes,
            piston_energy_per_blow_j: h.kinetic_in_j / (h.strikes.max(1) as f64),
            rock_transfer_efficiency: if h.kinetic_in_j > 0.0 {
                tot.rock_work_j / h.kinetic_in_j
            } else {
                0.0
            },
            returned_to_piston_j: h.returned_j,
            contact_loss_j: h.contact_loss_j,
        });
        sum.damper = self.damper.as_ref().map(|d| {
            let fl = &state.feed_load;
            let stored_j = d.stored_j(fl.drill_end_m);
            DamperSummary {
                compression_m: -fl.drill_end_m,
                force_n: fl.damper_n,
                absorbed_j: fl.damper_work_j,
                stored_j,
                dissipated_j: fl.damper_work_j - stored_j,
            }
        });
        Ok(sum)
    }
}

impl DrillSummary {
    /// The energy balance's terms and fractions, from the run's last check.
    fn energy_balance(&mut self, tot: &RunTotals) {
        self.feed_work_j = tot.feed_work_j;
        if tot.percussion_hydraulic_j > 0.0 {
            self.percussion_power_ratio = tot.percussion_work_j / tot.percussion_hydraulic_j;
        }
        self.rayleigh_dissipation_j = tot.balance.rayleigh_dissipation_j;
        self.string_energy_j = tot.balance.string_energy_j;
        self.static_correction_loss_j = tot.static_correction_loss_j;
        let work_in = tot.percussion_work_j + tot.feed_work_j;
        if work_in > 0.0 {
            self.rock_work_fraction = tot.rock_work_j / work_in;
            self.rayleigh_dissipation_fraction = self.rayleigh_dissipation_j / work_in;
            self.string_energy_fraction = self.string_energy_j / work_in;
        }
    }

    /// The indentation law's figures: the craters `c` made so far, and per complete blow
    /// cycle (from a blow's start to the next's: its crater and the landings after it) from
    /// `(b, at)`, the blows started and the craters when the last one started
    /// ([`RunTotals::craters_at_blow`]: those of the `b - 1` cycles before it).
    /// `percussion_work_per_blow_j` is already in `self`.
    fn craters(&mut self, c: &crate::rock::Crater, (b, at): (u64, crate::rock::Crater)) {
        self.craters = c.craters;
        if b < 2 {
            return;
        }
        let n = (b - 1) as f64;
        self.indentation_per_blow_m = at.bottom_m / n;
        self.rock_work_per_blow_j = at.crater_work_j / n;
        if self.percussion_work_per_blow_j > 0.0 {
            self.blow_efficiency = self.rock_work_per_blow_j / self.percussion_work_per_blow_j;
        }
    }

    /// The steady-state window's figures (from `from_s` to the end at `t` \[s\], the final
    /// depth already in `self`).
    fn steady_state(&mut self, tot: &RunTotals, t: f64, from_s: f64) {
        self.steady_from_s = from_s;
        let st = &tot.steady;
        let Some((t0, depth0)) = st.start else {
            return;
        };
        if t > t0 {
            self.steady_penetration_rate_m_per_min =
                (self.final_depth_m - depth0) / (t - t0) * 60.0;
        }
        if st.rotation_samples > 0 {
            let (m, sd) = mean_std(
                st.rotation_samples,
                st.rotation_speed_sum,
                st.rotation_speed_sq_sum,
            );
            self.steady_mean_rotation_speed_rpm = m * RPM;
            self.steady_rotation_speed_std_rpm = sd * RPM;
        }
    }
}

/// rad/s to rpm.
const RPM: f64 = 60.0 / (2.0 * std::f64::consts::PI);

/// Mean and standard deviation of `n` samples from their sum and sum of squares.
fn mean_std(n: u64, sum: f64, sq_sum: f64) -> (f64, f64) {
    let n = n as f64;
    let m = sum / n;
    (m, (sq_sum / n - m * m).max(0.0).sqrt())
}
