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
//! 2. the operator commands and the percussion flow and pressure are read from their signals;
//! 3. the rock's resisting force on the feed, `F_rock(v)` (eq. 29 solved for the force that
//!    makes its steady penetration rate equal the feed speed `v`), and its load torque on the
//!    motor, `T_load(w)` (eq. 30), are evaluated at the current feed speed and rotation speed
//!    and held over the interval (ZOH);
//! 4. the feed and rotation circuits advance over `H` (TR-BDF2, adaptive inside `H`);
//! 5. the drill string takes `H / dt` exact steps; at each, the drill-end force is the
//!    percussion force plus the feed force `F_rock` transmitted through the string. Quiet
//!    spans (no percussion force, no wave window open, the linear contact law) are evaluated
//!    from tables of held steps ([`HeldSteps`]: each step's bit motion and recorded outputs by
//!    dot products, the state advanced once per span), with the same results to rounding
//!    ([`Drill::with_held_steps`]).
//!
//! The hold in step 3 is explicit: the rock's damping on the feed, `dF_rock/dv` (about
//! 6.4e6 N s/m with the defaults), against the feed's moving mass limits `H` for stability to
//! about 0.19 ms (`docs/model/rock.md`, "As a load on the hydraulic circuits"); the default
//! 0.1 ms is inside it. [`Drill::new`] refuses an `H` beyond the limit of the scenario's own
//! feed mass and rock ([`Drill::exchange_stability_limit`], `2 m / c` less 10 %). During a run,
//! a feed speed, rotation speed or gauge strain beyond every physical bound stops the run with
//! [`SimError::Runaway`]; what was recorded is kept and the results are marked failed.
//! The string and percussion do not feed back on the hydraulics (the paper's assumption of
//! constant contact); their coupling to the rock is through the boundary values.
//!
//! The depth is `initial_depth_m` plus the cylinder's travel since the start.
//!
//! # Controllers
//!
//! With a [`Controller`] (the scenario's `[controller]`, [`Drill::with_controller`], or any
//! user type through [`Drill::run_with_controller`]), step 2 changes: at each interval start
//! the sensors ([`Sensors`]) are offered the true measurements of that instant (the circuit
//! outputs, gauge 0's strain, the depth, the percussion flow and pressure of the last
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

use std::collections::HashMap;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

pub use crate::control::Controller;
use crate::control::{
    Commands, ControllerConfig, ControllerKind, Measurements, SensorParams, Sensors,
};
use crate::drill_string::{DrillStringModel, HeldSteps, ReducedString, StringInputs, StringState};
use crate::error::{check_param, check_positive, ModelError, Problems, SimError};
use crate::hydraulics::circuits::{
    FeedCircuit, FeedInputs, FeedState, RotationCircuit, RotationInputs, RotationState,
};
use crate::hydraulics::runner::CircuitsParams;
use crate::percussion::{Percussion, PercussionHold, PercussionParams, PercussionState};
use crate::record::{GroupId, Recorder, StopFlag};
use crate::rock::{
    BitContact, BitEnd, ContactForces, RockInputs, RockModel, RockModelParams, RockProfile,
    RockProperties,
};
use crate::signal::Signal;
use crate::stress_wave::{BlowAnalyser, BlowWindows};
use crate::units::{BAR, LPM};

/// What the operator (or a controller) sets, as time signals.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DrillCommands {
    /// Feed valve command \[-\] in \[-1, 1\].
    pub feed_valve: Signal,
    /// Requested supply pressure of the feed pump \[Pa\].
    pub feed_supply_pressure_pa: Signal,
    /// Rotation valve command \[-\] in \[-1, 1\].
    pub rotation_valve: Signal,
    /// Requested supply pressure of the rotation pump \[Pa\].
    pub rotation_supply_pressure_pa: Signal,
    /// Q_perc: percussion flow \[m^3/s\] (a measured record can be replayed as a CSV series).
    pub percussion_flow_m3_per_s: Signal,
    /// p_perc: percussion pressure \[Pa\].
    pub percussion_pressure_pa: Signal,
}

impl Default for DrillCommands {
    fn default() -> Self {
        Self {
            feed_valve: Signal::Constant(1.0),
            feed_supply_pressure_pa: Signal::Constant(160.0 * BAR),
            rotation_valve: Signal::Constant(0.8),
            rotation_supply_pressure_pa: Signal::Constant(190.0 * BAR),
            percussion_flow_m3_per_s: Signal::Constant(80.0 * LPM),
            percussion_pressure_pa: Signal::Constant(180.0 * BAR),
        }
    }
}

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
                "gives {steps:.3e} string steps (duration_s / drill_string.time_step_s = {string_dt} s), more than {max:e}: at a few microseconds per step that is more than half a day of computing; shorten the run or lengthen the step"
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
        for (name, s) in [
            ("commands.feed_valve", &self.commands.feed_valve),
            ("commands.rotation_valve", &self.commands.rotation_valve),
        ] {
            p.check(s.validate_values(name, |v| (-1.0..=1.0).contains(&v), "must be in [-1, 1]"));
        }
        for (name, s) in [
            (
                "commands.feed_supply_pressure_pa",
                &self.commands.feed_supply_pressure_pa,
            ),
            (
                "commands.rotation_supply_pressure_pa",
                &self.commands.rotation_supply_pressure_pa,
            ),
            (
                "commands.percussion_flow_m3_per_s",
                &self.commands.percussion_flow_m3_per_s,
            ),
            (
                "commands.percussion_pressure_pa",
                &self.commands.percussion_pressure_pa,
            ),
        ] {
            p.check(s.validate_values(name, |v| v >= 0.0, "must be >= 0"));
        }
        p.finish()
    }
}

/// Figures of a coupled run.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct DrillSummary {
    /// Simulated time \[s\].
    pub simulated_s: f64,
    /// Depth at the end \[m\].
    pub final_depth_m: f64,
    /// Mean penetration rate over the run \[m/min\].
    pub penetration_rate_m_per_min: f64,
    /// Mean rotation speed \[rpm\].
    pub mean_rotation_speed_rpm: f64,
    /// Standard deviation of the rotation speed \[rpm\].
    pub rotation_speed_std_rpm: f64,
    /// Blows struck.
    pub blows: u64,
    /// Mean work of the percussion force per blow \[J\].
    pub energy_per_blow_j: f64,
    /// Work of the percussion force \[J\].
    pub percussion_energy_j: f64,
    /// Dynamic work done on the bit-rock boundary \[J\].
    pub rock_energy_j: f64,
    /// `1 - rock / percussion`: the fraction of the incident wave energy not delivered to the
    /// rock (reflected, then damped in the string or still in it) \[-\].
    pub reflected_energy_fraction: f64,
    /// Blows whose incident and reflected waves gauge 0 saw to the end
    /// (`stress_wave.rs`; 0 without a gauge on the rod).
    pub wave_blows_analysed: u64,
    /// Mean energy of the incident wave at gauge 0 per analysed blow, `E A c ∫ ε'² dt` \[J\].
    pub incident_wave_energy_per_blow_j: f64,
    /// `Σ E_r / Σ E_i` over the analysed blows: the wave energy reflected from the bit end, as
    /// gauge 0 measures it \[-\].
    pub reflected_wave_fraction: f64,
    /// `Σ E_r,t / Σ E_i`: the part of it reflected as tension (the bit off the rock) \[-\].
    pub reflected_tension_fraction: f64,
    /// Most compressive gauge stress \[Pa\].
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
}

/// The coupled drill: models built once, then [`Drill::run`].
pub struct Drill {
    string_model: DrillStringModel,
    hydraulics: CircuitsParams,
    percussion: Percussion,
    rock: RockModel,
    profile: RockProfile,
    params: DrillingParams,
    controller: ControllerConfig,
    /// Whether quiet spans of the string are evaluated from tables ([`Drill::with_held_steps`]).
    held_steps: bool,
}

/// A controller in the loop, its sensors and its held commands.
struct InLoop<'a> {
    ctrl: &'a mut dyn Controller,
    sensors: Sensors,
    /// σ_ε and the seed of the sensors: the per-blow wave analysis the controller reads
    /// analyses the gauge strain with this noise
    strain_noise: (f64, u64),
    period: f64,
    next: u64,
    held: Commands,
}

/// The complete state of a coupled run (`Clone`: a run can be forked from a warmed-up state).
#[derive(Debug, Clone)]
pub struct DrillState {
    /// Time \[s\].
    pub t: f64,
    /// Feed circuit.
    pub feed: FeedState,
    /// Rotation circuit.
    pub rotation: RotationState,
    /// Percussion.
    pub percussion: PercussionState,
    /// Drill string (modal state of the model in force).
    pub string: StringState,
    /// Cylinder position at the start \[m\].
    pub x0: f64,
}

/// Bound on the gauge strain: four times the yield strain of drill-rod steel (about 1 GPa).
const MAX_STRAIN: f64 = 0.02;
/// Bound on the feed speed \[m/s\]: 120 m/min, far beyond any feed.
const MAX_FEED_SPEED: f64 = 2.0;
/// Bound on the rotation speed \[rad/s\]: about 4800 rpm.
const MAX_ROTATION_SPEED: f64 = 500.0;

fn check_bounds(v: f64, w: f64, t: f64) -> Result<(), SimError> {
    let hint = "a smaller drilling.exchange_period_s, or check the circuit and rock parameters";
    if v.abs() > MAX_FEED_SPEED {
        return Err(SimError::Runaway {
            subsystem: "feed_circuit".into(),
            quantity: "feed.v".into(),
            value: v,
            limit: format!("+-{MAX_FEED_SPEED} m/s"),
            t,
            hint: hint.into(),
        });
    }
    if w.abs() > MAX_ROTATION_SPEED {
        return Err(SimError::Runaway {
            subsystem: "rotation_circuit".into(),
            quantity: "rotation.speed".into(),
            value: w,
            limit: format!("+-{MAX_ROTATION_SPEED} rad/s"),
            t,
            hint: hint.into(),
        });
    }
    Ok(())
}

/// Checks a row of the fast group (finite, gauge strain within [`MAX_STRAIN`]), keeps the most
/// compressive gauge stress (`fast[1]`) in `peak` and records it at `t`.
fn record_fast(
    rec: &mut Recorder,
    g: GroupId,
    t: f64,
    fast: &[f64],
    peak: &mut f64,
) -> Result<(), SimError> {
    if !fast.iter().all(|v| v.is_finite()) {
        return Err(SimError::NonFinite {
            subsystem: "drill_string".into(),
            quantity: "gauge strain".into(),
            value: f64::NAN,
            t,
        });
    }
    if fast[0].abs() > MAX_STRAIN {
        return Err(SimError::Runaway {
            subsystem: "drill_string".into(),
            quantity: "string.gauge_0.strain".into(),
            value: fast[0],
            limit: format!("+-{MAX_STRAIN} (four times the yield strain of drill steel)"),
            t,
            hint: "check the percussion tables and the boundary values".into(),
        });
    }
    *peak = peak.min(fast.get(1).copied().unwrap_or(0.0));
    rec.record(g, t, fast)
}

/// The longest quiet span evaluated from one table of held steps (`HeldSteps`), in string
/// steps: 128 steps of the paper's model are about 0.4 MB of tables per output row set.
const HELD_STEPS_MAX: u64 = 128;
/// The longest quiet span with a bit force from the boundary's remainder: its outputs at step
/// `k` of the span add `k` products, and the span's end `k` vector updates of the state, so
/// spans of about 32 steps cost least.
const HELD_REMAINDER_MAX: u64 = 32;

/// The work done on the rock over the string steps: the trapezoid of the boundary power
/// `f_c v_b`.
#[derive(Debug, Default)]
struct RockWork {
    energy_j: f64,
    /// The power at the end of the last step \[W\].
    p_last: f64,
}

impl RockWork {
    /// Adds a step that ended with the contact forces `cf` and bit velocity `v`, and its time
    /// to the summary's poor-contact time if the boundary force was tensile; returns the
    /// rock's force on the bit.
    #[inline]
    fn step(&mut self, cf: &ContactForces, v: f64, dt: f64, sum: &mut DrillSummary) -> f64 {
        let fb = cf.rock_force_n;
        let p = fb * v;
        if cf.tensile {
            sum.poor_contact_time_s += dt;
        }
        self.energy_j += 0.5 * (p + self.p_last) * dt;
        self.p_last = p;
        fb
    }
}

/// A candidate quiet span of the string inside one exchange interval: no percussion force,
/// no wave window open, the linear contact law (so the bit force is the boundary's remainder,
/// linear in the bit's motion), the drill-end force the held feed force.
struct QuietSpan {
    /// Steps left in the interval (and in the tables).
    max: usize,
    /// The inputs held over the span: the feed force at the drill end.
    inputs: StringInputs,
}

impl QuietSpan {
    /// The number of quiet steps from `state` on, if at least two: the percussion, stepped on
    /// a copy of its state, gives no force and no window of `waves` wants the gauge's
    /// strain; with the percussion's state after those steps (the same as stepping it).
    fn len(
        &self,
        h: &HeldSteps,
        string: &ReducedString,
        state: &DrillState,
        percussion: &Percussion,
        hold: &PercussionHold,
        waves: [Option<&BlowAnalyser>; 2],
    ) -> Option<(usize, PercussionState)> {
        if self.max < 2 || !h.applies(string, &state.string, &self.inputs) {
            return None;
        }
        let dt = string.dt();
        let step0 = state.string.step;
        let mut pc = state.percussion.clone();
        let mut m = 0;
        while m < self.max {
            let step = step0 + m as u64;
            if waves.iter().flatten().any(|w| w.wants(step)) {
                break;
            }
            let mut trial = pc.clone();
            if percussion.force_held(&mut trial, step as f64 * dt, dt, hold) != 0.0 {
                break;
            }
            pc = trial;
            m += 1;
        }
        (m >= 2).then_some((m, pc))
    }
}

/// Names of the recording groups of [`Drill::run`].
pub const STRAIN_GROUP: &str = "strain";
/// See [`STRAIN_GROUP`].
pub const DRILL_GROUP: &str = "drill";
/// See [`STRAIN_GROUP`]: one row per blow analysed at gauge 0, at the end of its reflected
/// window (`stress_wave.rs`); absent without a gauge on the rod.
pub const BLOWS_GROUP: &str = "blows";

impl Drill {
    /// Builds every model; the percussion force acts on the rod's area
    /// (`string_model.params.rod.area_m2` replaces `percussion.rod_area_m2`).
    pub fn new(
        string_model: DrillStringModel,
        hydraulics: CircuitsParams,
        mut percussion: PercussionParams,
        rock: RockModelParams,
        profile: RockProfile,
        params: DrillingParams,
    ) -> Result<Self, ModelError> {
        params.validate(string_model.params.time_step_s)?;
        profile.validate()?;
        crate::rock::contact::check_modes(rock.bit_contact, &string_model)?;
        percussion.rod_area_m2 = string_model.params.rod.area_m2;
        let drill = Self {
            percussion: Percussion::new(percussion)?,
            rock: RockModel::new(rock)?,
            string_model,
            hydraulics,
            profile,
            params,
            controller: ControllerConfig::default(),
            held_steps: true,
        };
        let h_max = drill.exchange_stability_limit();
        check_param(
            "drilling.exchange_period_s",
            drill.params.exchange_period_s,
            drill.params.exchange_period_s <= h_max,
            &format!(
                "must be <= {h_max:.3e} s: the rock's damping on the feed is held explicitly over \
                 an exchange interval, which is stable only while c H / m < 2 (c the rock's \
                 damping, m the feed's moving mass; limit with a 10 % margin)"
            ),
        )?;
        Ok(drill)
    }

    /// The drill of a scenario: its `[drill_string]` model, `[circuits.params]`,
    /// `[percussion]`, `[rock]`, `[rock_profile]`, `[drilling]` and `[controller]`.
    pub fn from_scenario(sc: &crate::scenario::Scenario) -> Result<Self, ModelError> {
        let model = DrillStringModel::new(&sc.drill_string)?;
        Self::new(
            model,
            sc.circuits.params.clone(),
            sc.percussion.clone(),
            sc.rock.clone(),
            sc.rock_profile.clone(),
            sc.drilling.clone(),
        )?
        .with_controller(sc.controller.clone())
    }

    /// The drill with the built-in controller `cfg` (the scenario's `[controller]`) used by
    /// [`Drill::run`]; `ControllerKind::None` keeps the open-loop commands.
    pub fn with_controller(mut self, cfg: ControllerConfig) -> Result<Self, ModelError> {
        cfg.validate().map_err(|e| e.within("controller"))?;
        if cfg.kind != ControllerKind::None {
            self.check_periods(cfg.sample_period_s, &cfg.sensors)?;
        }
        self.controller = cfg;
        Ok(self)
    }

    /// Whether [`Drill::run`] evaluates quiet spans of the string (no blow, no wave window open,
    /// the linear contact law: most of a run) from tables of the step's powers
    /// ([`HeldSteps`]: the outputs of each step by one dot product, the state advanced once per
    /// span) instead of stepping it (`true`, the default, is 2 to 3 times faster). Both give the
    /// same results to rounding (`tests/drilling.rs`); `false` is for checking that.
    pub fn with_held_steps(mut self, on: bool) -> Self {
        self.held_steps = on;
        self
    }

    fn check_periods(&self, controller_s: f64, sensors: &SensorParams) -> Result<(), ModelError> {
        let h = self.params.exchange_period_s;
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
            sensors.sample_period_s,
            sensors.sample_period_s >= h * (1.0 - 1e-9),
            &msg,
        )
    }

    /// The largest exchange interval for which the explicit hold of the rock's resisting force
    /// on the feed is stable: `H < 2 m / c` with `c = dF_rock/dv` (its largest value over the
    /// layers and the d multiplier's breakpoints) and `m` the feed's moving mass, less 10 %.
    pub fn exchange_stability_limit(&self) -> f64 {
        let c = &self.params.commands;
        let inp = RockInputs {
            q_perc_m3_per_s: c.percussion_flow_m3_per_s.value_at(0.0),
            p_perc_pa: c.percussion_pressure_pa.value_at(0.0),
            feed_dp_pa: 0.0,
            motor_torque_n_m: 0.0,
        };
        let mut times = vec![0.0];
        self.profile.d_multiplier.step_times(&mut times);
        let mut slope = 0.0f64;
        for layer in &self.profile.layers {
            for &t in &times {
                let mid = 0.5 * (layer.from_m + layer.to_m.min(layer.from_m + 1.0));
                let props = self.profile.at(mid, t);
                slope = slope.max(self.rock.feed_resisting_force_slope(&inp, &props));
            }
        }
        let m = self.hydraulics.feed.cylinder.moving_mass_kg;
        if slope > 0.0 {
            0.9 * 2.0 * m / slope
        } else {
            f64::INFINITY
        }
    }

    /// The state at t = 0: circuits at rest, the string statically loaded by nothing.
    pub fn initial_state(&self) -> Result<DrillState, SimError> {
        let feed = FeedCircuit::new(self.hydraulics.feed.clone())?;
        let rot = RotationCircuit::new(self.hydraulics.rotation.clone())?;
        Ok(DrillState {
            t: 0.0,
            feed: feed.initial_state(0.0, self.hydraulics.initial_position_m),
            rotation: rot.initial_state(0.0),
            percussion: self.percussion.initial_state(),
            string: self.string_model.reduced.zero_state(),
            x0: self.hydraulics.initial_position_m,
        })
    }

    /// Runs from `state` to `params.duration_s`, recording into `rec`, with the controller of
    /// [`Drill::with_controller`] if one was set.
    pub fn run(
        &self,
        state: &mut DrillState,
        rec: &mut Recorder,
        stop: Option<&StopFlag>,
        progress: impl FnMut(f64),
    ) -> Result<DrillSummary, SimError> {
        match self.controller.build(&self.params.commands)? {
            Some(mut c) => {
                let sensors = self.controller.sensors.clone();
                self.run_with_controller(state, rec, stop, progress, c.as_mut(), &sensors)
            }
            None => self.run_inner(state, rec, stop, progress, None),
        }
    }

    /// Runs like [`Drill::run`] with `ctrl` in the loop, reading through sensors `sensors`
    /// (any [`Controller`], e.g. a user's own). Its sample period and the sensors' must be
    /// `>= drilling.exchange_period_s`.
    pub fn run_with_controller(
        &self,
        state: &mut DrillState,
        rec: &mut Recorder,
        stop: Option<&StopFlag>,
        progress: impl FnMut(f64),
        ctrl: &mut dyn Controller,
        sensors: &SensorParams,
    ) -> Result<DrillSummary, SimError> {
        let period = ctrl.sample_period();
        self.check_periods(period, sensors)?;
        let lp = InLoop {
            ctrl,
            sensors: Sensors::new(sensors.clone()).map_err(|e| e.within("controller.sensors"))?,
            strain_noise: (sensors.strain_noise, sensors.noise_seed),
            period,
            next: 0,
            held: Commands::default(),
        };
        self.run_inner(state, rec, stop, progress, Some(lp))
    }

    fn run_inner(
        &self,
        state: &mut DrillState,
        rec: &mut Recorder,
        stop: Option<&StopFlag>,
        mut progress: impl FnMut(f64),
        mut ctl: Option<InLoop<'_>>,
    ) -> Result<DrillSummary, SimError> {
        let p = &self.params;
        let mut feed = FeedCircuit::new(self.hydraulics.feed.clone())?;
        let mut rot = RotationCircuit::new(self.hydraulics.rotation.clone())?;
        let base = Arc::new(self.string_model.reduced.clone());
        let mut string: Arc<ReducedString> = base.clone();
        let mut cache: HashMap<(i64, i64), Arc<ReducedString>> = HashMap::new();
        let dt = string.dt();
        let n_sub = (p.exchange_period_s / dt).round() as u64;

        // Recording layout.
        let g_fast = rec.add_group(STRAIN_GROUP, p.strain_period_s)?;
        let n_gauges = self.string_model.params.gauge_positions_m.len();
        let mut fast_idx = Vec::new();
        for i in 0..n_gauges {
            for q in ["strain", "stress"] {
                let name = format!("string.gauge_{i}.{q}");
                fast_idx.push(string.output_index(&name).expect("gauge output"));
                rec.add_channel(g_fast, &name, if q == "strain" { "-" } else { "Pa" })?;
            }
        }
        rec.add_channel(g_fast, "string.bit.boundary_force", "N")?;
        rec.add_channel(g_fast, "percussion.force", "N")?;
        let i_ub = string
            .output_index("string.bit.displacement")
            .expect("output");
        let i_vb = string.output_index("string.bit.velocity").expect("output");
        let i_xd = string
            .output_index("string.drill_end.displacement")
            .expect("output");
        let slow: [(&str, &str); 29] = [
            ("depth", "m"),
            ("feed.x", "m"),
            ("feed.v", "m/s"),
            ("feed.p_s", "Pa"),
            ("feed.p_a", "Pa"),
            ("feed.p_b", "Pa"),
            ("feed.spool", "-"),
            ("feed.q_pump", "m^3/s"),
            ("feed.q_a", "m^3/s"),
            ("feed.q_b", "m^3/s"),
            ("feed.rock_force", "N"),
            ("rotation.p_s", "Pa"),
            ("rotation.p_a", "Pa"),
            ("rotation.p_b", "Pa"),
            ("rotation.q_pump", "m^3/s"),
            ("rotation.q_a", "m^3/s"),
            ("rotation.q_b", "m^3/s"),
            ("rotation.speed", "rad/s"),
            ("rotation.torque", "N m"),
            ("rotation.rock_torque", "N m"),
            ("percussion.flow", "m^3/s"),
            ("percussion.pressure", "Pa"),
            ("percussion.blows", "-"),
            ("rock.k_axial", "N/m"),
            ("rock.d_axial", "N s/m"),
            ("rock.penetration_factor", "-"),
            ("wave.incident_energy", "J"),
            ("wave.reflected_fraction", "-"),
            ("wave.tension_fraction", "-"),
        ];
        let g_slow: GroupId = rec.add_group(DRILL_GROUP, p.drill_period_s)?;
        for (n, u) in slow {
            rec.add_channel(g_slow, n, u)?;
        }
        let mut fast = vec![0.0; fast_idx.len() + 2];

        let mut sum = DrillSummary::default();
        let mut w_perc = 0.0;
        let mut rock_work = RockWork::default();
        let mut x_prev = 0.0;
        // whether x_prev holds the drill-end displacement of the current state
        let mut x_valid = false;
        // rows evaluated with each step: ub, vb, [xd], [recorded channels]
        let mut obs_rows = vec![i_ub, i_vb, i_xd];
        obs_rows.extend_from_slice(&fast_idx);
        obs_rows.push(fast_idx.first().copied().unwrap_or(i_ub));
        let mut obs = vec![0.0; obs_rows.len()];
        // per-blow wave energies at gauge 0 (stress_wave.rs), a row each in the blows group
        let mut waves = BlowWindows::for_gauge(&self.string_model.params, 0).map(BlowAnalyser::new);
        let g_blows = match waves {
            Some(_) => {
                let g = rec.add_group(BLOWS_GROUP, dt)?;
                for (n, u) in [
                    ("wave.t_blow", "s"),
                    ("wave.incident_energy", "J"),
                    ("wave.reflected_energy", "J"),
                    ("wave.tension_energy", "J"),
                    ("wave.reflected_fraction", "-"),
                    ("wave.tension_fraction", "-"),
                ] {
                    rec.add_channel(g, n, u)?;
                }
                Some(g)
            }
            None => None,
        };
        // the analysis the controller reads, of the noisy gauge (none without noise: it would
        // equal `waves`); its stream is the sensors' seed's, mixed so it differs from theirs
        let mut sensed = match (ctl.as_ref(), waves.as_ref()) {
            (Some(lp), Some(w)) if lp.strain_noise.0 > 0.0 => {
                let seed = lp.strain_noise.1 ^ 0xA5A5_5A5A_C3C3_3C3C;
                Some(BlowAnalyser::new(*w.windows()).with_strain_noise(lp.strain_noise.0, seed))
            }
            _ => None,
        };
        let (mut n_rot, mut s_rot, mut s2_rot) = (0u64, 0.0, 0.0);
        let depth0 = p.initial_depth_m;
        let blows0 = state.percussion.blows;
        let t0 = state.t;
        let t_end = p.duration_s;
        let mut sinputs = StringInputs::default();
        // the bit end under the contact law (rock/contact.rs)
        let mut bit = BitEnd::new(self.rock.params.bit_contact, &string);
        // quiet spans (no blow, no wave window, the linear law): the steps' outputs from
        // tables of the step's powers, the state advanced once (`HeldSteps`)
        let mut held_rows = vec![i_ub, i_vb];
        held_rows.extend_from_slice(&fast_idx);
        let n_held = n_sub.min(HELD_STEPS_MAX) as usize;
        let linear = self.held_steps && bit.law() == BitContact::Linear;
        let held_for =
            |m: &ReducedString| (linear && n_held >= 2).then(|| m.held_steps(&held_rows, n_held));
        let mut held: Option<HeldSteps> = held_for(&string);
        // the bit forces of a quiet span's steps (the remainder of the boundary)
        let mut held_bit = vec![0.0; n_held];
        // the modal parts of the rows a span evaluates at every step: the bit's motion, and
        // the recorded rows too when every step is recorded (the gauge at 1 MHz)
        let every_step = p.strain_period_s <= dt * (1.0 + 1e-9);
        let span_rows = if every_step && held_rows.len() <= 8 {
            held_rows.len()
        } else {
            2
        };
        let mut held_dyn = vec![0.0; n_held * span_rows];
        let mut k_ex = 0u64;
        // inputs of the last interval (the circuits' outputs depend on them)
        let mut fin_last = FeedInputs::default();
        let mut rin_last = RotationInputs::default();
        // percussion flow and pressure of the last interval (what its sensors see)
        let mut perc_last = (
            p.commands.percussion_flow_m3_per_s.value_at(t0),
            p.commands.percussion_pressure_pa.value_at(t0),
        );
        let tol = 0.5 * dt;
        // the percussion force of the last string step
        let mut f_perc_last = 0.0;
        while state.t < t_end - 0.5 * dt {
            if stop.is_some_and(StopFlag::is_stop_requested) {
                sum.interrupted = true;
                break;
            }
            let t = state.t;
            let fo = feed.outputs(&state.feed, &fin_last);
            let ro = rot.outputs(&state.rotation, &rin_last);
            let depth = depth0 + (fo.position - state.x0);
            check_bounds(fo.velocity, ro.speed, t)?;
            let props: RockProperties = self.profile.at(depth, t);

            // 1. boundary of the string model
            let (k_now, d_now) = (
                props.boundary.k_axial_n_per_m,
                props.boundary.d_axial_n_s_per_m,
            );
            let model_b = string.boundary();
            let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1.0);
            if rel(k_now, model_b.k_axial_n_per_m) > p.boundary_update_rel
                || rel(d_now, model_b.d_axial_n_s_per_m) > p.boundary_update_rel
            {
                let q = |v: f64| (v.max(1.0).ln() / p.boundary_update_rel).round() as i64;
                let key = (q(k_now), q(d_now));
                let next = match cache.get(&key) {
                    Some(m) => m.clone(),
                    None => {
                        let m = Arc::new(base.with_boundary(&props.boundary)?);
                        if cache.len() >= 256 {
                            cache.clear();
                        }
                        cache.insert(key, m.clone());
                        m
                    }
                };
                state.string = next.transfer_state(&string, &state.string);
                string = next;
                bit.set_model(&string);
                held = held_for(&string);
                sum.boundary_updates += 1;
            }

            // 2. commands: the schedules, or a controller's held commands
            // the last blow's wave energies at gauge 0 (sensed, recorded)
            let last_wave = waves
                .as_ref()
                .and_then(BlowAnalyser::last)
                .copied()
                .unwrap_or_default();
            let c = &p.commands;
            let mut q_perc = c.percussion_flow_m3_per_s.value_at(t);
            let mut p_perc = c.percussion_pressure_pa.value_at(t);
            let mut u_feed = c.feed_valve.value_at(t);
            let mut p_feed_s = c.feed_supply_pressure_pa.value_at(t);
            let mut u_rot = c.rotation_valve.value_at(t);
            let mut p_rot_s = c.rotation_supply_pressure_pa.value_at(t);
            if let Some(lp) = ctl.as_mut() {
                let strain = match fast_idx.first() {
                    Some(&i) => string.output(&state.string, &sinputs, i),
                    None => 0.0,
                };
                // the wave figures of the noisy gauge, if the sensors have noise
                let sensed_wave = sensed
                    .as_ref()
                    .and_then(BlowAnalyser::last)
                    .copied()
                    .unwrap_or(last_wave);
                let meas = Measurements {
                    t,
                    gauge_strain: strain,
                    feed_pressure_a_pa: fo.section.p_a,
                    feed_pressure_b_pa: fo.section.p_b,
                    feed_supply_pressure_pa: fo.section.p_s,
                    feed_flow_a_m3_per_s: fo.section.q_a,
                    feed_position_m: fo.position,
                    feed_velocity_m_per_s: fo.velocity,
                    rotation_pressure_a_pa: ro.section.p_a,
                    rotation_pressure_b_pa: ro.section.p_b,
                    rotation_supply_pressure_pa: ro.section.p_s,
                    rotation_flow_a_m3_per_s: ro.section.q_a,
                    rotation_speed_rad_per_s: ro.speed,
                    depth_m: depth,
                    percussion_flow_m3_per_s: perc_last.0,
                    percussion_pressure_pa: perc_last.1,
                    wave_blows: waves.as_ref().map_or(0, BlowAnalyser::completed),
                    reflected_wave_fraction: sensed_wave.reflected_fraction(),
                    reflected_tension_fraction: sensed_wave.tension_fraction(),
                };
                lp.sensors.observe(&meas, tol);
                if t >= lp.next as f64 * lp.period - tol {
                    let y = lp.sensors.read(t, tol);
                    lp.held = lp.ctrl.update(t, &y);
                    sum.controller_samples += 1;
                    while lp.next as f64 * lp.period <= t + tol {
                        lp.next += 1;
                    }
                }
                let h = &lp.held;
                let pick = |v: Option<f64>, base: f64, lo: f64, hi: f64, name: &str| match v {
                    Some(x) if x.is_finite() => Ok(x.clamp(lo, hi)),
                    Some(x) => Err(SimError::NonFinite {
                        subsystem: "controller".into(),
                        quantity: name.into(),
                        value: x,
                        t,
                    }),
                    None => Ok(base),
                };
                let inf = f64::INFINITY;
                u_feed = pick(h.feed_valve, u_feed, -1.0, 1.0, "feed_valve")?;
                u_rot = pick(h.rotation_valve, u_rot, -1.0, 1.0, "rotation_valve")?;
                p_feed_s = pick(h.feed_supply_pressure_pa, p_feed_s, 0.0, inf, "feed_supply")?;
                p_rot_s = pick(
                    h.rotation_supply_pressure_pa,
                    p_rot_s,
                    0.0,
                    inf,
                    "rot_supply",
                )?;
                q_perc = pick(h.percussion_flow_m3_per_s, q_perc, 0.0, inf, "perc_flow")?;
                p_perc = pick(h.percussion_pressure_pa, p_perc, 0.0, inf, "perc_pressure")?;
            }
            perc_last = (q_perc, p_perc);
            // 3. rock loads, held over the interval
            let rin = RockInputs {
                q_perc_m3_per_s: q_perc,
                p_perc_pa: p_perc,
                feed_dp_pa: fo.section.p_a - fo.section.p_b,
                motor_torque_n_m: ro.torque,
            };
            let f_rock = self
                .rock
                .feed_resisting_force_n(fo.velocity.max(0.0), &rin, &props);
            let t_rock = self.rock.rotation_load_torque_n_m(ro.speed, &rin, &props);
            let fin = FeedInputs {
                valve_command: u_feed,
                requested_supply_pressure_pa: p_feed_s,
                external_force_n: f_rock,
            };
            let rin_h = RotationInputs {
                valve_command: u_rot,
                requested_supply_pressure_pa: p_rot_s,
                load_torque_nm: t_rock,
            };

            // record the slow group at the start of the interval
            if rec.due(g_slow, t) {
                let slow_v = [
                    depth,
                    fo.position,
                    fo.velocity,
                    fo.section.p_s,
                    fo.section.p_a,
                    fo.section.p_b,
                    fo.section.spool,
                    fo.section.q_pump,
                    fo.section.q_a,
                    fo.section.q_b,
                    f_rock,
                    ro.section.p_s,
                    ro.section.p_a,
                    ro.section.p_b,
                    ro.section.q_pump,
                    ro.section.q_a,
                    ro.section.q_b,
                    ro.speed,
                    ro.torque,
                    t_rock,
                    q_perc,
                    p_perc,
                    (state.percussion.blows - blows0) as f64,
                    k_now,
                    d_now,
                    props.penetration_factor,
                    last_wave.incident_j,
                    last_wave.reflected_fraction(),
                    last_wave.tension_fraction(),
                ];
                rec.record(g_slow, t, &slow_v)?;
            }
            sum.peak_feed_pressure_pa = sum.peak_feed_pressure_pa.max(fo.section.p_a);
            sum.peak_rotation_pressure_pa = sum.peak_rotation_pressure_pa.max(ro.section.p_a);
            n_rot += 1;
            s_rot += ro.speed;
            s2_rot += ro.speed * ro.speed;

            fin_last = fin;
            rin_last = rin_h;
            // 4. hydraulics
            let t_next = t0 + (k_ex + 1) as f64 * n_sub as f64 * dt;
            feed.advance(&mut state.feed, t_next, &fin)?;
            rot.advance(&mut state.rotation, t_next, &rin_h)?;

            // 5. string and percussion. Each step evaluates the bit motion and boundary force
            // (energy accounting), the drill-end displacement while the percussion force acts,
            // and the recorded channels when a row is due; quiet spans from the held steps.
            let hold = self.percussion.hold(q_perc, p_perc, dt);
            let ts = string.time(&state.string);
            if rec.due(g_fast, ts) {
                // the row of the current state (the start of the run): the steps below record
                // the states they reach
                let n = fast_idx.len();
                string.outputs_of(&state.string, &sinputs, &fast_idx, &mut fast[..n]);
                let u = string.output(&state.string, &sinputs, i_ub);
                let v = string.output(&state.string, &sinputs, i_vb);
                fast[n] = bit.forces_at((u, v), (k_now, d_now)).rock_force_n;
                fast[n + 1] = f_perc_last;
                record_fast(rec, g_fast, ts, &fast, &mut sum.peak_gauge_stress_pa)?;
            }
            let mut j = 0;
            while j < n_sub {
                if let Some(h) = held.as_ref() {
                    // on the model's own rock the bit force is zero (BitEnd::input)
                    let model_rock = bit.on_model_rock((k_now, d_now));
                    // a span with the boundary's remainder costs a product per earlier step of
                    // the span at each step: shorter spans
                    let longest = if model_rock {
                        HELD_STEPS_MAX
                    } else {
                        HELD_REMAINDER_MAX
                    };
                    let quiet = QuietSpan {
                        max: (n_sub - j).min(h.max_steps() as u64).min(longest) as usize,
                        // as the stepped path's `f_perc + f_rock` with no percussion force
                        inputs: StringInputs {
                            drill_axial_force_n: 0.0 + f_rock,
                            ..Default::default()
                        },
                    };
                    let span = quiet.len(
                        h,
                        &string,
                        state,
                        &self.percussion,
                        &hold,
                        [waves.as_ref(), sensed.as_ref()],
                    );
                    if let Some((m, pc)) = span {
                        state.percussion = pc;
                        let bits = &mut held_bit[..m];
                        bits[0] = bit.input((k_now, d_now));
                        let held_in = quiet.inputs;
                        let step0 = state.string.step;
                        // the bit's motion after each step: modal parts in one pass
                        let nr = span_rows;
                        let dynamic = &mut held_dyn[..m * nr];
                        h.span_dynamic(&string, &state.string, nr, dynamic);
                        for k in 1..=m {
                            let ts = (step0 + k as u64) as f64 * dt;
                            let b: &[f64] = if model_rock { &[] } else { &bits[..k] };
                            let d = &dynamic[(k - 1) * nr..k * nr];
                            let uv = h.complete2(&string, k, [d[0], d[1]], &held_in, b);
                            let cf = bit.observe((uv[0], uv[1]), (k_now, d_now));
                            let fb = rock_work.step(&cf, bit.velocity(), dt, &mut sum);
                            if rec.due(g_fast, ts) {
                                let n = fast_idx.len();
                                if nr == 2 + n {
                                    h.span_complete(&string, k, d, &held_in, b, &mut fast[..n]);
                                } else {
                                    let rows = 2..2 + n;
                                    let st = &state.string;
                                    let out = &mut fast[..n];
                                    h.outputs_after(&string, st, k, &held_in, b, rows, out);
                                }
                                fast[n] = fb;
                                fast[n + 1] = 0.0;
                                record_fast(rec, g_fast, ts, &fast, &mut sum.peak_gauge_stress_pa)?;
                            }
                            // the bit force of the next step: the remainder at this one's end
                            if k < m && !model_rock {
                                bits[k] = cf.bit_input_n;
                            }
                        }
                        let b: &[f64] = if model_rock { &[] } else { &bits[..m] };
                        h.advance(&string, &mut state.string, m, &held_in, b);
                        sinputs = StringInputs {
                            bit_axial_force_n: if model_rock { 0.0 } else { bits[m - 1] },
                            ..held_in
                        };
                        f_perc_last = 0.0;
                        x_valid = false;
                        j += m as u64;
                        sum.held_steps += m as u64;
                        continue;
                    }
                }
                j += 1;
                let ts = string.time(&state.string);
                let f_perc = self
                    .percussion
                    .force_held(&mut state.percussion, ts, dt, &hold);
                let blow = f_perc != 0.0;
                f_perc_last = f_perc;
                let step = state.string.step;
                if blow && !x_valid {
                    // drill-end displacement at the start of the blow's first step (the
                    // inputs of the last step still in `sinputs`)
                    x_prev = string.output(&state.string, &sinputs, i_xd);
                    x_valid = true;
                    for w in waves.iter_mut().chain(sensed.iter_mut()) {
                        w.start_blow(step);
                    }
                }
                sinputs.drill_axial_force_n = f_perc + f_rock;
                sinputs.bit_axial_force_n = bit.input((k_now, d_now));
                let ts = (state.string.step + 1) as f64 * dt;
                let due = rec.due(g_fast, ts);
                let mut n_obs = 2;
                if blow {
                    obs_rows[n_obs] = i_xd;
                    n_obs += 1;
                }
                let i_rec = n_obs;
                if due {
                    obs_rows[n_obs..n_obs + fast_idx.len()].copy_from_slice(&fast_idx);
                    n_obs += fast_idx.len();
                }
                // gauge 0's strain for the wave analysis: the recorded row, or one more
                let i_wave = match waves.as_ref() {
                    Some(w) if w.wants(step) => {
                        if due {
                            Some(i_rec)
                        } else {
                            obs_rows[n_obs] = fast_idx[0];
                            n_obs += 1;
                            Some(n_obs - 1)
                        }
                    }
                    _ => None,
                };
                string.step_observe(
                    &mut state.string,
                    &sinputs,
                    &obs_rows[..n_obs],
                    &mut obs[..n_obs],
                );
                let (cf, corrected) = bit.after_step(
                    &string,
                    &mut state.string,
                    &mut sinputs,
                    (k_now, d_now),
                    (obs[0], obs[1]),
                );
                if corrected {
                    // the contact law moved the state: the other outputs anew
                    let rows = &obs_rows[2..n_obs];
                    string.outputs_of(&state.string, &sinputs, rows, &mut obs[2..n_obs]);
                }
                if let Some(i) = i_wave {
                    if let (Some(w), Some(g)) = (waves.as_mut(), g_blows) {
                        if let Some(e) = w.push(step, obs[i]) {
                            let row = [
                                e.t_blow_s,
                                e.incident_j,
                                e.reflected_j,
                                e.reflected_tension_j,
                                e.reflected_fraction(),
                                e.tension_fraction(),
                            ];
                            rec.record(g, ts, &row)?;
                        }
                    }
                    if let Some(w) = sensed.as_mut() {
                        w.push(step, obs[i]);
                    }
                }
                if blow {
                    let xd = obs[2];
                    w_perc += f_perc * (xd - x_prev);
                    x_prev = xd;
                } else {
                    x_valid = false;
                }
                let fb = rock_work.step(&cf, bit.velocity(), dt, &mut sum);
                if due {
                    let n = fast_idx.len();
                    fast[..n].copy_from_slice(&obs[i_rec..i_rec + n]);
                    fast[n] = fb;
                    fast[n + 1] = f_perc;
                    record_fast(rec, g_fast, ts, &fast, &mut sum.peak_gauge_stress_pa)?;
                }
            }
            k_ex += 1;
            state.t = t_next;
            progress(state.t);
        }
        let fo = feed.outputs(&state.feed, &fin_last);
        let elapsed = state.t - t0;
        sum.simulated_s = state.t;
        sum.final_depth_m = depth0 + fo.position - state.x0;
        sum.penetration_rate_m_per_min = if elapsed > 0.0 {
            (sum.final_depth_m - depth0) / elapsed * 60.0
        } else {
            0.0
        };
        let rpm = 60.0 / (2.0 * std::f64::consts::PI);
        if n_rot > 0 {
            let m = s_rot / n_rot as f64;
            sum.mean_rotation_speed_rpm = m * rpm;
            sum.rotation_speed_std_rpm = ((s2_rot / n_rot as f64 - m * m).max(0.0)).sqrt() * rpm;
        }
        sum.blows = state.percussion.blows - blows0;
        sum.percussion_energy_j = w_perc;
        let w_rock = rock_work.energy_j;
        sum.rock_energy_j = w_rock;
        sum.energy_per_blow_j = if sum.blows > 0 {
            w_perc / sum.blows as f64
        } else {
            0.0
        };
        if let Some(w) = waves.as_ref() {
            let tot = w.total();
            sum.wave_blows_analysed = w.completed();
            if w.completed() > 0 && tot.incident_j > 0.0 {
                sum.incident_wave_energy_per_blow_j = tot.incident_j / w.completed() as f64;
                sum.reflected_wave_fraction = tot.reflected_j / tot.incident_j;
                sum.reflected_tension_fraction = tot.reflected_tension_j / tot.incident_j;
            }
        }
        sum.reflected_energy_fraction = if w_perc > 0.0 {
            1.0 - w_rock / w_perc
        } else {
            0.0
        };
        Ok(sum)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runaway_bounds_name_the_quantity_and_what_to_change() {
        assert!(check_bounds(0.03, 20.0, 0.1).is_ok());
        let e = check_bounds(-3.0, 20.0, 0.25).unwrap_err().to_string();
        assert!(
            e.contains("feed.v")
                && e.contains("-3")
                && e.contains("0.25 s")
                && e.contains("exchange_period_s"),
            "{e}"
        );
        let e = check_bounds(0.0, 900.0, 1.0).unwrap_err().to_string();
        assert!(e.contains("rotation.speed") && e.contains("900"), "{e}");
    }
}
