//! Observers of a coupled run: recording, or anything a user attaches, through [`Observer`].
//!
//! The stepper calls an observer at each exchange-interval start ([`Observer::interval`], with
//! an [`IntervalView`] of the plant), for each string step whose row it wants
//! ([`Observer::string_row_due`], then [`Observer::string_row`]) and for each blow the wave
//! analysis completes ([`Observer::blow`]) and, with a controller in the loop, for each of its
//! samples ([`Observer::control_sample`]). [`Recording`] writes the `strain`, `drill`, `blows`
//! and `control` groups of a results folder; `()` observes nothing.
//!
//! Each recorded group's channels are declared once, with their units ([`DrillRow`],
//! [`BlowRow`], [`strain_channels`]): the recording, the plots and the docs take them from
//! there.

use crate::control::{CommandValues, Measurements, SetPoint, COMMAND_CHANNELS, COMMAND_COUNT};
use crate::drill_string::DrillStringParams;
use crate::error::SimError;
use crate::hydraulics::circuits::{FeedOutputs, RotationOutputs};
use crate::record::{GroupId, Recorder};
use crate::rock::RockProperties;
use crate::stress_wave::BlowEnergies;

/// Names of the recording groups of a coupled run.
pub const STRAIN_GROUP: &str = "strain";
/// See [`STRAIN_GROUP`].
pub const DRILL_GROUP: &str = "drill";
/// See [`STRAIN_GROUP`]: one row per blow analysed at gauge 0, at the end of its reflected
/// window (`stress_wave.rs`); absent without a gauge on the rod.
pub const BLOWS_GROUP: &str = "blows";
/// See [`STRAIN_GROUP`]: one row per controller sample ([`control_channels`]); present only
/// with a controller in the loop.
pub const CONTROL_GROUP: &str = "control";

/// The `control` group's channels for a controller with `set_points`: for each set point the
/// measurement the controller read (`control.measured.<measurement>`, delayed and noisy as
/// its sensors give it) and the set point (`control.set_point.<measurement>`), then every
/// command the plant got over the interval the sample starts (`control.command.<command>`:
/// the controller's where it gives one, the schedule's elsewhere).
pub fn control_channels(set_points: &[SetPoint]) -> Vec<(String, &'static str)> {
    let mut v = Vec::with_capacity(2 * set_points.len() + COMMAND_COUNT);
    for sp in set_points {
        let m = sp.measurement.channel();
        v.push((format!("control.measured.{}", m.name), m.unit));
        v.push((format!("control.set_point.{}", m.name), m.unit));
    }
    for c in COMMAND_CHANNELS {
        v.push((format!("control.command.{}", c.name), c.unit));
    }
    v
}

/// A controller's sample as observers see it.
#[derive(Debug, Clone, Copy)]
pub struct ControlSample<'a> {
    /// Time of the sample \[s\].
    pub t: f64,
    /// What the controller read (its sensors' delayed, noisy reading).
    pub measured: &'a Measurements,
    /// Its set points after the sample ([`crate::control::Controller::set_points`]).
    pub set_points: &'a [SetPoint],
    /// The commands the plant gets from this sample on.
    pub commands: &'a CommandValues,
}

macro_rules! record_row {
    ($(#[doc = $doc:literal])+ $name:ident, $names:ident { $( $field:ident : $chan:literal [$unit:literal], )+ }) => {
        $(#[doc = $doc])+
        #[derive(Debug, Clone, Copy, Default, PartialEq)]
        pub struct $name {
            $( #[doc = concat!("`", $chan, "` \\[", $unit, "\\]")] pub $field: f64, )+
        }

        impl $name {
            /// The number of channels.
            pub const N: usize = [$( $chan, )+].len();
            /// `(name, unit)` of each channel, in the order of [`Self::values`].
            pub const CHANNELS: [(&'static str, &'static str); Self::N] = [$( ($chan, $unit), )+];
            /// The values in the order of [`Self::CHANNELS`].
            pub fn values(&self) -> [f64; Self::N] {
                [$( self.$field, )+]
            }
        }

        /// The channel names of the group, one constant per field.
        #[allow(non_upper_case_globals)]
        pub mod $names {
            $( #[doc = concat!("`", $chan, "` \\[", $unit, "\\]")] pub const $field: &str = $chan; )+
        }
    };
}

record_row! {
    /// One row of the `drill` group, recorded at exchange-interval starts.
    DrillRow, drill_channel {
        depth: "depth" ["m"],
        feed_x: "feed.x" ["m"],
        feed_v: "feed.v" ["m/s"],
        feed_p_s: "feed.p_s" ["Pa"],
        feed_p_a: "feed.p_a" ["Pa"],
        feed_p_b: "feed.p_b" ["Pa"],
        feed_spool: "feed.spool" ["-"],
        feed_q_pump: "feed.q_pump" ["m^3/s"],
        feed_q_a: "feed.q_a" ["m^3/s"],
        feed_q_b: "feed.q_b" ["m^3/s"],
        feed_rock_force: "feed.rock_force" ["N"],
        rotation_p_s: "rotation.p_s" ["Pa"],
        rotation_p_a: "rotation.p_a" ["Pa"],
        rotation_p_b: "rotation.p_b" ["Pa"],
        rotation_q_pump: "rotation.q_pump" ["m^3/s"],
        rotation_q_a: "rotation.q_a" ["m^3/s"],
        rotation_q_b: "rotation.q_b" ["m^3/s"],
        rotation_speed: "rotation.speed" ["rad/s"],
        rotation_torque: "rotation.torque" ["N m"],
        rotation_rock_torque: "rotation.rock_torque" ["N m"],
        percussion_flow: "percussion.flow" ["m^3/s"],
        percussion_pressure: "percussion.pressure" ["Pa"],
        percussion_blows: "percussion.blows" ["-"],
        rock_k_axial: "rock.k_axial" ["N/m"],
        rock_d_axial: "rock.d_axial" ["N s/m"],
        rock_penetration_factor: "rock.penetration_factor" ["-"],
        wave_incident_energy: "wave.incident_energy" ["J"],
        wave_reflected_fraction: "wave.reflected_fraction" ["-"],
        wave_tension_fraction: "wave.tension_fraction" ["-"],
    }
}

record_row! {
    /// One row of the `blows` group: a blow analysed at gauge 0.
    BlowRow, blow_channel {
        t_blow: "wave.t_blow" ["s"],
        incident_energy: "wave.incident_energy" ["J"],
        reflected_energy: "wave.reflected_energy" ["J"],
        tension_energy: "wave.tension_energy" ["J"],
        reflected_fraction: "wave.reflected_fraction" ["-"],
        tension_fraction: "wave.tension_fraction" ["-"],
    }
}

impl From<&BlowEnergies> for BlowRow {
    fn from(e: &BlowEnergies) -> Self {
        Self {
            t_blow: e.t_blow_s,
            incident_energy: e.incident_j,
            reflected_energy: e.reflected_j,
            tension_energy: e.reflected_tension_j,
            reflected_fraction: e.reflected_fraction(),
            tension_fraction: e.tension_fraction(),
        }
    }
}

record_row! {
    /// The motion of a blow in the `strain` group, after the forces, in runs with the piston
    /// or a law that indents the rock and no quiet spans ([`crate::simulator::Drill::motion_channels`]:
    /// the piston's only with the piston). Positions in the contact law's coordinates
    /// (positive into the rock; the ground, 0 the hole bottom at the start, under
    /// `rock.penetration = "indentation"`; the rock surface's frame, which moves with the
    /// feed, under `"rate_law"`). The string's frame is the rock-drill body's: the body is at
    /// `r` (`BitState::frame_m`), the shank at `r + x_d`, the piston's impact face at
    /// `r + x_p` (where the return stroke took it, once out of play), the bit at `r + u_b`;
    /// the hole bottom `h` is the indentation law's (0 under a law without one).
    MotionRow, motion_channel {
        bit: "bit.position" ["m"],
        hole_bottom: "rock.hole_bottom" ["m"],
        shank: "shank.position" ["m"],
        body: "body.position" ["m"],
        piston: "piston.position" ["m"],
    }
}

/// The channels of the `strain` group other than the gauges'.
#[allow(non_upper_case_globals)]
pub mod strain_channel {
    /// `string.bit.boundary_force` \[N\]: the rock's force on the bit.
    pub const bit_boundary_force: &str = "string.bit.boundary_force";
    /// `percussion.force` \[N\]: the percussion force at the drill end.
    pub const percussion_force: &str = "percussion.force";
}

/// `(name, unit)` of the `strain` group's channels for `n_gauges` gauges: each gauge's strain
/// and stress (the string's outputs of the same names), then the bit's boundary force and the
/// percussion force.
pub fn strain_channels(n_gauges: usize) -> Vec<(String, &'static str)> {
    let mut v = Vec::with_capacity(2 * n_gauges + 2);
    for i in 0..n_gauges {
        v.push((gauge_channel(i, "strain"), "-"));
        v.push((gauge_channel(i, "stress"), "Pa"));
    }
    v.push((strain_channel::bit_boundary_force.to_string(), "N"));
    v.push((strain_channel::percussion_force.to_string(), "N"));
    v
}

/// The first `k` channels of [`MotionRow`] (`k` clamped to their number).
pub fn motion_channels(k: usize) -> &'static [(&'static str, &'static str)] {
    &MotionRow::CHANNELS[..k.min(MotionRow::N)]
}

/// `string.gauge_<i>.<quantity>`: a gauge's output and channel name.
pub fn gauge_channel(i: usize, quantity: &str) -> String {
    format!("string.gauge_{i}.{quantity}")
}

/// The plant at an exchange-interval start, as observers see it.
#[derive(Debug, Clone, Copy)]
pub struct IntervalView<'a> {
    /// Time \[s\].
    pub t: f64,
    /// Hole depth \[m\].
    pub depth_m: f64,
    /// Feed circuit outputs.
    pub feed: &'a FeedOutputs,
    /// Rotation circuit outputs.
    pub rotation: &'a RotationOutputs,
    /// The rock's resisting force on the feed, held over the interval \[N\].
    pub feed_rock_force_n: f64,
    /// The rock's load torque on the motor, held over the interval \[N m\].
    pub rock_torque_n_m: f64,
    /// Percussion flow and pressure over the interval \[m^3/s, Pa\].
    pub percussion: (f64, f64),
    /// Blows struck so far.
    pub blows: u64,
    /// The rock under the bit.
    pub rock: &'a RockProperties,
    /// The last blow analysed at gauge 0 (zeros before the first).
    pub last_wave: BlowEnergies,
}

impl From<&IntervalView<'_>> for DrillRow {
    fn from(v: &IntervalView<'_>) -> Self {
        let (fo, ro) = (v.feed, v.rotation);
        let b = &v.rock.boundary;
        Self {
            depth: v.depth_m,
            feed_x: fo.position,
            feed_v: fo.velocity,
            feed_p_s: fo.section.p_s,
            feed_p_a: fo.section.p_a,
            feed_p_b: fo.section.p_b,
            feed_spool: fo.section.spool,
            feed_q_pump: fo.section.q_pump,
            feed_q_a: fo.section.q_a,
            feed_q_b: fo.section.q_b,
            feed_rock_force: v.feed_rock_force_n,
            rotation_p_s: ro.section.p_s,
            rotation_p_a: ro.section.p_a,
            rotation_p_b: ro.section.p_b,
            rotation_q_pump: ro.section.q_pump,
            rotation_q_a: ro.section.q_a,
            rotation_q_b: ro.section.q_b,
            rotation_speed: ro.speed,
            rotation_torque: ro.torque,
            rotation_rock_torque: v.rock_torque_n_m,
            percussion_flow: v.percussion.0,
            percussion_pressure: v.percussion.1,
            percussion_blows: v.blows as f64,
            rock_k_axial: b.k_axial_n_per_m,
            rock_d_axial: b.d_axial_n_s_per_m,
            rock_penetration_factor: v.rock.penetration_factor,
            wave_incident_energy: v.last_wave.incident_j,
            wave_reflected_fraction: v.last_wave.reflected_fraction(),
            wave_tension_fraction: v.last_wave.tension_fraction(),
        }
    }
}

/// What a coupled run reports as it goes. Every method does nothing by default: an observer
/// implements what it wants (`()` wants nothing).
pub trait Observer {
    /// At each exchange-interval start, once the interval's commands and rock loads are known.
    fn interval(&mut self, _view: &IntervalView<'_>) -> Result<(), SimError> {
        Ok(())
    }
    /// Whether the string row of the state at time `t` \[s\] is wanted.
    fn string_row_due(&self, _t: f64) -> bool {
        false
    }
    /// The string row at `t` \[s\]: [`strain_channels`]' values, then the motion's
    /// ([`MotionRow`], as many as [`crate::simulator::Drill::motion_channels`]).
    fn string_row(&mut self, _t: f64, _row: &[f64]) -> Result<(), SimError> {
        Ok(())
    }
    /// A blow analysed at gauge 0, its reflected window closing at `t` \[s\].
    fn blow(&mut self, _t: f64, _energies: &BlowEnergies) -> Result<(), SimError> {
        Ok(())
    }
    /// A controller's sample, once its commands are known.
    fn control_sample(&mut self, _sample: &ControlSample<'_>) -> Result<(), SimError> {
        Ok(())
    }
}

/// No observer: nothing recorded.
impl Observer for () {}

/// Records a coupled run into a [`Recorder`]: the `strain` group at its period, the `drill`
/// group at its own, and (with a gauge on the rod) the `blows` group.
#[derive(Debug)]
pub struct Recording<'r> {
    rec: &'r mut Recorder,
    strain: GroupId,
    drill: GroupId,
    blows: Option<GroupId>,
    /// The `control` group and its row's scratch (sized when the group is added).
    control: Option<(GroupId, Vec<f64>)>,
}

impl<'r> Recording<'r> {
    /// Adds the groups and channels to `rec`: `n_gauges` gauges, the strain group every
    /// `strain_period_s` and the drill group every `drill_period_s` \[s\], the blows group if
    /// `blows` (the string's step `dt` \[s\] is its slot period).
    pub fn new(
        rec: &'r mut Recorder,
        n_gauges: usize,
        blows: bool,
        (strain_period_s, drill_period_s, dt): (f64, f64, f64),
    ) -> Result<Self, SimError> {
        let strain = rec.add_group(STRAIN_GROUP, strain_period_s)?;
        for (n, u) in strain_channels(n_gauges) {
            rec.add_channel(strain, &n, u)?;
        }
        let drill = rec.add_group(DRILL_GROUP, drill_period_s)?;
        for (n, u) in DrillRow::CHANNELS {
            rec.add_channel(drill, n, u)?;
        }
        let blows = if blows {
            let g = rec.add_group(BLOWS_GROUP, dt)?;
            for (n, u) in BlowRow::CHANNELS {
                rec.add_channel(g, n, u)?;
            }
            Some(g)
        } else {
            None
        };
        Ok(Self {
            rec,
            strain,
            drill,
            blows,
            control: None,
        })
    }

    /// Adds the first `k` channels of [`MotionRow`] to the `strain` group (after the forces;
    /// none for `k = 0`), before the first row.
    pub fn add_motion(&mut self, k: usize) -> Result<(), SimError> {
        for (n, u) in motion_channels(k) {
            self.rec.add_channel(self.strain, n, u)?;
        }
        Ok(())
    }

    /// Adds the `control` group ([`control_channels`]) for a controller with `set_points`,
    /// sampled every `period_s` \[s\].
    pub fn add_control(&mut self, set_points: &[SetPoint], period_s: f64) -> Result<(), SimError> {
        let g = self.rec.add_group(CONTROL_GROUP, period_s)?;
        let channels = control_channels(set_points);
        for (n, u) in &channels {
            self.rec.add_channel(g, n, u)?;
        }
        self.control = Some((g, vec![0.0; channels.len()]));
        Ok(())
    }
}

impl Recording<'_> {
    /// Writes with each gauge's channels of the `strain` group what the gauge measures
    /// ([`describe_gauges`]).
    pub fn describe_gauges(&mut self, string: &DrillStringParams) -> Result<(), SimError> {
        describe_gauges(self.rec, STRAIN_GROUP, string)
    }
}

/// Writes with each gauge's channels (strain and stress) in `group` of `rec` what the gauge
/// measures ([`DrillStringParams::gauge_properties`]: position and section), into the manifest
/// of the results folder. Before the first row.
pub fn describe_gauges(
    rec: &mut Recorder,
    group: &str,
    string: &DrillStringParams,
) -> Result<(), SimError> {
    for i in 0..string.gauge_positions_m.len() {
        let Some(props) = string.gauge_properties(i) else {
            continue;
        };
        for q in ["strain", "stress"] {
            if let Some(id) = rec.channel_id(group, &gauge_channel(i, q)) {
                rec.describe_channel(id, &props)?;
            }
        }
    }
    Ok(())
}

impl Observer for Recording<'_> {
    fn interval(&mut self, view: &IntervalView<'_>) -> Result<(), SimError> {
        if self.rec.due(self.drill, view.t) {
            self.rec
                .record(self.drill, view.t, &DrillRow::from(view).values())?;
        }
        Ok(())
    }
    #[inline]
    fn string_row_due(&self, t: f64) -> bool {
        self.rec.due(self.strain, t)
    }
    #[inline]
    fn string_row(&mut self, t: f64, row: &[f64]) -> Result<(), SimError> {
        self.rec.record(self.strain, t, row)
    }
    fn blow(&mut self, t: f64, e: &BlowEnergies) -> Result<(), SimError> {
        match self.blows {
            Some(g) => self.rec.record(g, t, &BlowRow::from(e).values()),
            None => Ok(()),
        }
    }
    fn control_sample(&mut self, s: &ControlSample<'_>) -> Result<(), SimError> {
        let Some((g, row)) = &mut self.control else {
            return Ok(());
        };
        let n = 2 * s.set_points.len();
        if n + COMMAND_COUNT != row.len() {
            return Err(SimError::Solver {
                subsystem: "controller".into(),
                t: s.t,
                detail: format!(
                    "its set points changed in number during the run ({} at the start, {} now): \
                     Controller::set_points must keep their number and measurements",
                    (row.len() - COMMAND_COUNT) / 2,
                    s.set_points.len()
                ),
            });
        }
        for (pair, sp) in row.chunks_exact_mut(2).zip(s.set_points) {
            pair[0] = s.measured.get(sp.measurement);
            pair[1] = sp.value;
        }
        row[n..].copy_from_slice(&s.commands.to_array());
        self.rec.record(*g, s.t, row)
    }
}
