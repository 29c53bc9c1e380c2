//! The complete state of a coupled run ([`DrillState`]): everything that changes.
//!
//! A run continued from a state equals the uninterrupted run bit for bit, in this process or
//! in another ([`DrillState::to_bytes`], [`DrillState::from_bytes`]); the stepper that advanced
//! it can be dropped and rebuilt at any time.

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::control::{CommandValues, Commands, SensorState};
use crate::drill_string::{BoundaryParams, StringInputs, StringState};
use crate::error::SimError;
use crate::hammer::PistonState;
use crate::hydraulics::circuits::{FeedInputs, FeedState, RotationInputs, RotationState};
use crate::percussion::PercussionState;
use crate::rock::{BitState, ContactLaw, Crater, RockContact};
use crate::stress_wave::BlowAnalyser;

/// The key of a re-projected string model: its axial `k`, `d` on a logarithmic grid of step
/// `drilling.boundary_update_rel`.
pub type ProjectionKey = (i64, i64);

/// A re-projection of the run: the key and the boundary the model of that key was built for
/// (the first boundary that reached the key; the stepper's cache holds the model itself).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Projection {
    /// The key.
    pub key: ProjectionKey,
    /// The boundary the model was built with.
    pub boundary: BoundaryParams,
}

/// The controller's sampling clock and its held commands.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct ControllerClock {
    /// Index of the next controller sample (due at `next T_c`).
    pub next: u64,
    /// The commands of the last sample, held until the next (ZOH).
    pub held: Commands,
}

/// The accumulators of the run's summary ([`super::Drill::summary`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct RunTotals {
    /// Work of the percussion force on the drill end \[J\].
    pub percussion_work_j: f64,
    /// The part of it done by the blow in progress \[J\].
    pub blow_work_j: f64,
    /// Blows whose force has ended.
    pub completed_blows: u64,
    /// The percussion work of the completed blows \[J\].
    pub completed_blow_work_j: f64,
    /// The blows started and the craters of the indentation law when the last one started:
    /// those of the blows before it, whose cycles are complete (a blow's crater forms after
    /// its force has ended, and the string's landings between blows indent too).
    pub craters_at_blow: (u64, Crater),
    /// Work on the bit-rock boundary, the trapezoid of `f_c v_b` \[J\].
    pub rock_work_j: f64,
    /// `f_c v_b` at the end of the last string step \[W\].
    pub rock_power_last_w: f64,
    /// String steps with a tensile boundary force, times the step \[s\].
    pub poor_contact_time_s: f64,
    /// Rotation-speed samples (one per exchange interval) \[-\].
    pub rotation_samples: u64,
    /// Their sum \[rad/s\].
    pub rotation_speed_sum: f64,
    /// The sum of their squares \[rad^2/s^2\].
    pub rotation_speed_sq_sum: f64,
    /// Most compressive gauge-0 stress over every string step \[Pa\].
    pub peak_gauge_stress_pa: f64,
    /// Highest feed side-A pressure \[Pa\].
    pub peak_feed_pressure_pa: f64,
    /// Highest rotation port-A pressure \[Pa\].
    pub peak_rotation_pressure_pa: f64,
    /// Controller samples taken.
    pub controller_samples: u64,
    /// Re-projections of the string.
    pub boundary_updates: u64,
    /// String steps evaluated in quiet spans.
    pub held_steps: u64,
    /// Work of the feed force on the drill end, `Σ F_rock Δx_d` over the intervals \[J\].
    pub feed_work_j: f64,
    /// Hydraulic energy of the percussion, `Σ p_perc Q_perc H` over the intervals \[J\].
    pub percussion_hydraulic_j: f64,
    /// The drill-end displacement at the end of the last interval \[m\].
    pub drill_end_m: f64,
    /// Energy the truncated modes' static correction takes at each change of the string's
    /// inputs, `Δu^T R Δu / 2` (`R` their static flexibility at the drill and bit ends): a
    /// numerical loss of order `dt` \[J\].
    pub static_correction_loss_j: f64,
    /// The energy balance at its last check ([`super::Drill`]'s module docs, "Energy
    /// balance").
    pub balance: EnergyBalance,
    /// Statistics of the steady-state window (`t >= drilling.steady_state_from_s`).
    pub steady: SteadyTotals,
    /// The rock's force \[N\] and the bit's displacement \[m\] at the end of the last string
    /// step, for the rock work's trapezoid in displacement ([`RunTotals::rock_step_in_u`]).
    #[serde(default)]
    pub rock_last: (f64, f64),
}

/// The string's side of the run's energy balance at one instant (`t_s`):
/// `W_perc + W_feed = W_rock + D_Rayleigh + E_string + L_static` (`L_static`:
/// [`RunTotals::static_correction_loss_j`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct EnergyBalance {
    /// Time of the check \[s\].
    pub t_s: f64,
    /// E_string: kinetic and strain energy of the string without the rock's spring, with the
    /// static energy of the truncated modes \[J\].
    pub string_energy_j: f64,
    /// D_Rayleigh = W_perc + W_feed − W_rock − E_string − L_static \[J\].
    pub rayleigh_dissipation_j: f64,
}

/// Accumulators of the steady-state window of the summary.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct SteadyTotals {
    /// Time and hole depth at the window's start (`None` before it) \[s, m\].
    pub start: Option<(f64, f64)>,
    /// Rotation-speed samples in the window.
    pub rotation_samples: u64,
    /// Their sum \[rad/s\].
    pub rotation_speed_sum: f64,
    /// The sum of their squares \[rad^2/s^2\].
    pub rotation_speed_sq_sum: f64,
}

impl RunTotals {
    /// Adds the percussion work `w` \[J\] of a step of the blow in progress.
    #[inline]
    pub fn blow_step(&mut self, w: f64) {
        self.percussion_work_j += w;
        self.blow_work_j += w;
    }

    /// The blow in progress has ended: it counts among the completed ones.
    #[inline]
    pub fn end_blow(&mut self) {
        self.completed_blows += 1;
        self.completed_blow_work_j += self.blow_work_j;
        self.blow_work_j = 0.0;
    }

    /// Adds a string step that ended with the boundary power `p` \[W\] and a tensile boundary
    /// force or not: the trapezoid of the rock work and the poor-contact time.
    #[inline]
    pub fn rock_step(&mut self, p: f64, tensile: bool, dt: f64) {
        if tensile {
            self.poor_contact_time_s += dt;
        }
        self.rock_work_j += 0.5 * (p + self.rock_power_last_w) * dt;
        self.rock_power_last_w = p;
    }

    /// As [`RunTotals::rock_step`] with the rock work the trapezoid of the force `f` \[N\]
    /// in the bit's displacement `u` \[m\], `(f_n + f_{n+1}) (u_{n+1} − u_n) / 2`: exact on
    /// each affine branch of a law whose force depends on the displacement only (the
    /// indentation law without damping), where the bit's velocity at a step's end, relaxed
    /// within the step on the string model's stiff built-in damper, gives the trapezoid in
    /// time an error at each landing and lift-off (0.7 % of a blow against 0.04 %,
    /// `tests/hammer_body.rs`).
    #[inline]
    pub fn rock_step_in_u(&mut self, (f, u): (f64, f64), tensile: bool, dt: f64) {
        if tensile {
            self.poor_contact_time_s += dt;
        }
        let (f0, u0) = self.rock_last;
        self.rock_work_j += 0.5 * (f + f0) * (u - u0);
        self.rock_last = (f, u);
    }

    /// [`RunTotals::rock_step`] with the step's rock work `w` \[J\] and the power at its end
    /// `p` \[W\] given (`StringModel::rock_work_step`: the wave string's rule).
    #[inline]
    pub fn rock_step_with(&mut self, (w, p): (f64, f64), tensile: bool, dt: f64) {
        if tensile {
            self.poor_contact_time_s += dt;
        }
        self.rock_work_j += w;
        self.rock_power_last_w = p;
    }
}

/// The complete state of a coupled run: `Clone` (a run can be forked from a warmed-up state)
/// and serialisable. `St` is the string model's state ([`crate::drill_string::StringModel`]),
/// `M` what the bit-rock contact law remembers ([`ContactLaw::Memory`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(bound(
    serialize = "St: Serialize, M: Serialize",
    deserialize = "St: DeserializeOwned, M: DeserializeOwned + Default"
))]
pub struct DrillState<St = StringState, M = <RockContact as ContactLaw>::Memory> {
    /// Time \[s\].
    pub t: f64,
    /// Exchange intervals taken since t = 0 (the time of the next interval's end is
    /// `(interval + 1) H`).
    pub interval: u64,
    /// Feed circuit.
    pub feed: FeedState,
    /// Rotation circuit.
    pub rotation: RotationState,
    /// The circuits' inputs over the last interval (their outputs depend on them).
    pub circuit_inputs: (FeedInputs, RotationInputs),
    /// Percussion.
    pub percussion: PercussionState,
    /// Drill string: the state of the model in force.
    pub string: St,
    /// The string's inputs over its last step (its outputs depend on them).
    pub string_inputs: StringInputs,
    /// The string model in force: the base model (`None`) or a re-projection's key.
    pub projection: Option<ProjectionKey>,
    /// The re-projections made so far, in the order they were made.
    pub projections: Vec<Projection>,
    /// The bit end's motion, held force and the contact law's memory.
    pub bit: BitState<M>,
    /// The percussion force of the last string step \[N\].
    pub percussion_force_n: f64,
    /// The drill-end displacement at the end of the last step of the blow in progress \[m\]
    /// (`None` between blows).
    pub blow_drill_end_m: Option<f64>,
    /// Cylinder position at the start \[m\].
    pub x0: f64,
    /// The commands of the last interval (`None` before the first).
    pub last_commands: Option<CommandValues>,
    /// The per-blow wave analysis at gauge 0 (`None` without a gauge on the rod).
    pub waves: Option<BlowAnalyser>,
    /// The same analysis of the sensors' noisy gauge (when they have strain noise).
    pub sensed_waves: Option<BlowAnalyser>,
    /// The sensors' delay line and noise stream.
    pub sensors: SensorState,
    /// The controller's clock and held commands.
    pub controller: ControllerClock,
    /// The summary's accumulators.
    pub totals: RunTotals,
    /// The piston and its energy accounts (with `percussion.piston`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub piston: Option<HammerState>,
    /// The hole depth: the deepest point the bit has reached \[m\] (it never decreases; the
    /// bit is off the hole bottom while the feed is above it). Under
    /// `rock.penetration = "indentation"`: the contact law's hole bottom.
    pub hole_depth_m: f64,
    /// The bit's contact force as the feed's load (`rock.penetration = "indentation"`).
    #[serde(default)]
    pub feed_load: FeedLoad,
}

/// The feed's side under `rock.penetration = "indentation"` (the simulator's module docs,
/// "Penetration from the wave"): the damper between the rock-drill body (the feed's moving
/// mass) and the shank, the percussion's mean force (the hammer's reaction on the body), the
/// bit's mean contact force.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FeedLoad {
    /// The mean contact force of the last whole interval \[N\].
    pub contact_n: f64,
    /// The percussion force low-passed with `rock.feed_load_time_constant_s` \[N\].
    pub percussion_n: f64,
    /// The damper's mean force on the shank over the last whole interval \[N\]: with the
    /// percussion's mean, the feed's load over the next.
    pub damper_mean_n: f64,
    /// The damper's force over the last string step \[N\] (the next step's guess).
    pub damper_n: f64,
    /// x_d: the drill end's displacement in the body's frame at the end of the last string
    /// step \[m\] (the damper's compression is `−x_d`).
    pub drill_end_m: f64,
    /// Σ F_d (δ_e − δ_s): the work the shank did on the damper \[J\].
    pub damper_work_j: f64,
    /// The sums of the contact, percussion and damper forces over the string steps of the
    /// interval under way \[N\].
    pub sums_n: [f64; 3],
}

impl FeedLoad {
    /// Adds a string step's contact, percussion and damper forces \[N\].
    #[inline]
    pub fn step(&mut self, contact_n: f64, percussion_n: f64, damper_n: f64) {
        self.sums_n[0] += contact_n;
        self.sums_n[1] += percussion_n;
        self.sums_n[2] += damper_n;
    }

    /// Ends an interval of `n` string steps: the contact and damper forces' means, and the
    /// percussion's low-pass moved toward its mean by `1 − e^(−H/τ)` (`h_over_tau` = `H/τ`).
    pub fn end_interval(&mut self, n: u64, h_over_tau: f64) {
        let a = -(-h_over_tau).exp_m1();
        let n = n as f64;
        self.contact_n = self.sums_n[0] / n;
        self.percussion_n += a * (self.sums_n[1] / n - self.percussion_n);
        self.damper_mean_n = self.sums_n[2] / n;
        self.sums_n = [0.0; 3];
    }

    /// The feed's load over the next interval \[N\] (resisting): the damper's mean force
    /// and the hammer's mean reaction.
    #[inline]
    pub fn feed_force_n(&self) -> f64 {
        self.damper_mean_n + self.percussion_n
    }
}

/// The piston of a run (`percussion.piston`) and its energy accounts.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct HammerState {
    /// The piston.
    pub piston: PistonState,
    /// Blows the piston struck.
    pub strikes: u64,
    /// Σ m v0^2 / 2: the piston's kinetic energy at its impacts \[J\].
    pub kinetic_in_j: f64,
    /// The piston's energy when the return stroke took it (or the next blow came) \[J\].
    pub returned_j: f64,
    /// Σ (F v_p dt - F Δx_d): the work of closing gaps within a step \[J\].
    pub contact_loss_j: f64,
}

/// Identifies [`DrillState::to_bytes`]' format.
const FORMAT: &str = "tophammer-drill-state-3";

#[derive(Serialize, Deserialize)]
struct Envelope<T> {
    format: String,
    state: T,
}

impl<St: Serialize + DeserializeOwned, M: Serialize + DeserializeOwned + Default>
    DrillState<St, M>
{
    /// The state as bytes (JSON, every float round-tripping exactly).
    pub fn to_bytes(&self) -> Result<Vec<u8>, SimError> {
        serde_json::to_vec(&Envelope {
            format: FORMAT.to_string(),
            state: self,
        })
        .map_err(|e| SimError::State(format!("cannot serialise the drill state: {e}")))
    }

    /// A state from [`DrillState::to_bytes`]' bytes.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, SimError> {
        let e: Envelope<Self> = serde_json::from_slice(bytes)
            .map_err(|e| SimError::State(format!("not a drill state: {e}")))?;
        if e.format != FORMAT {
            return Err(SimError::State(format!(
                "drill state of format `{}`; this build reads `{FORMAT}`",
                e.format
            )));
        }
        Ok(e.state)
    }
}
