//! The FMU's outputs: what the rig's sensors read at a communication point, computed from
//! the drill's state alone (no output depends on the inputs of the same point).
//!
//! Each value is the one `tophammer run` records at that instant: the circuits' outputs, the
//! depth and the rock under the bit as its `drill` group has them at an exchange-interval
//! start, the gauges' strain and stress as its `strain` group has them at that string step.
//! The sensors' model of `[controller.sensors]` (delay, noise) is not applied: these are the
//! true values, and a master adds its own sensor model.
//!
//! ```text
//! depth           = initial_depth + x(t) - x(0)
//! penetration rate = (depth(t) - depth(t - h)) / h          over the last communication step h
//! stress_i        = the string's output string.gauge_<i>.stress
//! ```

use tophammer::drill_string::ReducedString;
use tophammer::hydraulics::circuits::{FeedCircuit, FeedOutputs, RotationCircuit, RotationOutputs};
use tophammer::rock::RockProperties;
use tophammer::simulator::{gauge_channel, Drill, DrillState};
use tophammer::stress_wave::{BlowAnalyser, BlowEnergies};

use crate::variables::Type;

/// Which output a variable is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Output {
    /// Entry `i` of [`FIXED_OUTPUTS`].
    Fixed(usize),
    /// Gauge `i`'s strain \[-\].
    GaugeStrain(usize),
    /// Gauge `i`'s stress \[Pa\].
    GaugeStress(usize),
}

/// The plant at a communication point, as the outputs read it.
pub struct Plant<'a> {
    /// Feed circuit outputs.
    pub feed: &'a FeedOutputs,
    /// Rotation circuit outputs.
    pub rotation: &'a RotationOutputs,
    /// Hole depth \[m\].
    pub depth_m: f64,
    /// Mean penetration rate over the last communication step \[m/s\].
    pub penetration_rate_m_per_s: f64,
    /// The rock under the bit.
    pub rock: &'a RockProperties,
    /// Blows struck.
    pub blows: u64,
    /// Blows analysed at gauge 0.
    pub wave_blows: u64,
    /// The last blow analysed at gauge 0 (zeros before the first).
    pub wave: BlowEnergies,
}

/// An output of every FMU: name (unit in the suffix), unit, type, meaning, value.
pub struct FixedOutput {
    /// Variable name.
    pub name: &'static str,
    /// The library's unit string.
    pub unit: &'static str,
    /// FMI type.
    pub ty: Type,
    /// Meaning.
    pub doc: &'static str,
    /// Its value.
    pub value: fn(&Plant) -> f64,
}

/// The index of the depth in [`FIXED_OUTPUTS`].
pub const DEPTH: usize = 0;

/// The outputs every FMU has, in value-reference order (the gauges' follow).
pub const FIXED_OUTPUTS: &[FixedOutput] = &[
    FixedOutput {
        name: "depth_m",
        unit: "m",
        ty: Type::Float64,
        doc: "hole depth",
        value: |p| p.depth_m,
    },
    FixedOutput {
        name: "penetration_rate_m_per_s",
        unit: "m/s",
        ty: Type::Float64,
        doc: "penetration rate: the depth's change over the last communication step",
        value: |p| p.penetration_rate_m_per_s,
    },
    FixedOutput {
        name: "feed_position_m",
        unit: "m",
        ty: Type::Float64,
        doc: "feed cylinder extension",
        value: |p| p.feed.position,
    },
    FixedOutput {
        name: "feed_velocity_m_per_s",
        unit: "m/s",
        ty: Type::Float64,
        doc: "feed cylinder velocity (> 0 toward the rock)",
        value: |p| p.feed.velocity,
    },
    FixedOutput {
        name: "feed_pressure_a_pa",
        unit: "Pa",
        ty: Type::Float64,
        doc: "feed cylinder side-A (feeding side) pressure",
        value: |p| p.feed.section.p_a,
    },
    FixedOutput {
        name: "feed_pressure_b_pa",
        unit: "Pa",
        ty: Type::Float64,
        doc: "feed cylinder side-B pressure",
        value: |p| p.feed.section.p_b,
    },
    FixedOutput {
        name: "feed_pump_pressure_pa",
        unit: "Pa",
        ty: Type::Float64,
        doc: "feed pump supply pressure p_S (the input feed_supply_pressure_pa requests it)",
        value: |p| p.feed.section.p_s,
    },
    FixedOutput {
        name: "feed_flow_a_m3_per_s",
        unit: "m^3/s",
        ty: Type::Float64,
        doc: "flow into feed side A",
        value: |p| p.feed.section.q_a,
    },
    FixedOutput {
        name: "rotation_pressure_a_pa",
        unit: "Pa",
        ty: Type::Float64,
        doc: "rotation motor port-A pressure",
        value: |p| p.rotation.section.p_a,
    },
    FixedOutput {
        name: "rotation_pressure_b_pa",
        unit: "Pa",
        ty: Type::Float64,
        doc: "rotation motor port-B pressure",
        value: |p| p.rotation.section.p_b,
    },
    FixedOutput {
        name: "rotation_pump_pressure_pa",
        unit: "Pa",
        ty: Type::Float64,
        doc:
            "rotation pump supply pressure p_S (the input rotation_supply_pressure_pa requests it)",
        value: |p| p.rotation.section.p_s,
    },
    FixedOutput {
        name: "rotation_flow_a_m3_per_s",
        unit: "m^3/s",
        ty: Type::Float64,
        doc: "flow into the rotation motor's port A",
        value: |p| p.rotation.section.q_a,
    },
    FixedOutput {
        name: "rotation_speed_rad_per_s",
        unit: "rad/s",
        ty: Type::Float64,
        doc: "rotation speed",
        value: |p| p.rotation.speed,
    },
    FixedOutput {
        name: "rotation_torque_n_m",
        unit: "N m",
        ty: Type::Float64,
        doc: "rotation motor torque",
        value: |p| p.rotation.torque,
    },
    FixedOutput {
        name: "rock_k_axial_n_per_m",
        unit: "N/m",
        ty: Type::Float64,
        doc: "bit-rock boundary stiffness in force under the bit",
        value: |p| p.rock.boundary.k_axial_n_per_m,
    },
    FixedOutput {
        name: "rock_d_axial_n_s_per_m",
        unit: "N s/m",
        ty: Type::Float64,
        doc: "bit-rock boundary damping in force under the bit",
        value: |p| p.rock.boundary.d_axial_n_s_per_m,
    },
    FixedOutput {
        name: "blows",
        unit: "-",
        ty: Type::UInt64,
        doc: "percussion blows struck",
        value: |p| p.blows as f64,
    },
    FixedOutput {
        name: "wave_blows",
        unit: "-",
        ty: Type::UInt64,
        doc: "blows whose waves gauge 0's analysis has completed",
        value: |p| p.wave_blows as f64,
    },
    FixedOutput {
        name: "wave_incident_energy_j",
        unit: "J",
        ty: Type::Float64,
        doc: "E_i: incident wave energy of the last analysed blow at gauge 0",
        value: |p| p.wave.incident_j,
    },
    FixedOutput {
        name: "wave_reflected_energy_j",
        unit: "J",
        ty: Type::Float64,
        doc: "E_r: reflected wave energy of the last analysed blow at gauge 0",
        value: |p| p.wave.reflected_j,
    },
    FixedOutput {
        name: "wave_tension_energy_j",
        unit: "J",
        ty: Type::Float64,
        doc: "E_r,t: the part of E_r reflected as tension",
        value: |p| p.wave.reflected_tension_j,
    },
    FixedOutput {
        name: "wave_reflected_fraction",
        unit: "-",
        ty: Type::Float64,
        doc: "E_r / E_i of the last analysed blow",
        value: |p| p.wave.reflected_fraction(),
    },
    FixedOutput {
        name: "wave_tension_fraction",
        unit: "-",
        ty: Type::Float64,
        doc: "E_r,t / E_i of the last analysed blow",
        value: |p| p.wave.tension_fraction(),
    },
];

/// What the outputs need besides the state: the circuits (their outputs are functions of
/// their state and last inputs) and the string's output rows of the gauges.
pub struct OutputReader {
    feed: FeedCircuit,
    rotation: RotationCircuit,
    /// Each gauge's strain and stress rows of the string's outputs.
    gauges: Vec<(usize, usize)>,
}

impl OutputReader {
    /// The reader of `drill`'s outputs, its circuits those of `sc`.
    pub fn new(sc: &tophammer::scenario::Scenario, drill: &Drill) -> Result<Self, String> {
        let p = &sc.circuits.params;
        let feed = FeedCircuit::new(p.feed.clone()).map_err(|e| e.to_string())?;
        let rotation = RotationCircuit::new(p.rotation.clone()).map_err(|e| e.to_string())?;
        let base = drill.base_string();
        let row = |i: usize, q: &str| {
            base.output_index(&gauge_channel(i, q))
                .ok_or_else(|| format!("the string has no output {}", gauge_channel(i, q)))
        };
        let gauges = (0..drill.gauge_count())
            .map(|i| Ok((row(i, "strain")?, row(i, "stress")?)))
            .collect::<Result<_, String>>()?;
        Ok(Self {
            feed,
            rotation,
            gauges,
        })
    }

    /// Writes every output of `outputs` into `values` (in that order): the plant in `state`
    /// with `string` the string model in force; `previous_depth` and `h` \[m, s\] give the
    /// penetration rate (0 for `h = 0`).
    #[allow(clippy::too_many_arguments)]
    pub fn read(
        &self,
        sc: &tophammer::scenario::Scenario,
        drill: &Drill,
        string: &ReducedString,
        state: &DrillState,
        previous_depth: f64,
        h: f64,
        outputs: &[Output],
        values: &mut [f64],
    ) {
        let (fin, rin) = &state.circuit_inputs;
        let feed = self.feed.outputs(&state.feed, fin);
        let rotation = self.rotation.outputs(&state.rotation, rin);
        let depth_m = drill.coupling().initial_depth_m + (feed.position - state.x0);
        let rock = sc.rock_profile.at(depth_m, state.t);
        let plant = Plant {
            feed: &feed,
            rotation: &rotation,
            depth_m,
            penetration_rate_m_per_s: if h > 0.0 {
                (depth_m - previous_depth) / h
            } else {
                0.0
            },
            rock: &rock,
            blows: state.percussion.blows,
            wave_blows: state.waves.as_ref().map_or(0, BlowAnalyser::completed),
            wave: state
                .waves
                .as_ref()
                .and_then(BlowAnalyser::last)
                .copied()
                .unwrap_or_default(),
        };
        let row = |i| string.output(&state.string, &state.string_inputs, i);
        for (o, v) in outputs.iter().zip(values.iter_mut()) {
            *v = match *o {
                Output::Fixed(i) => (FIXED_OUTPUTS[i].value)(&plant),
                Output::GaugeStrain(g) => row(self.gauges[g].0),
                Output::GaugeStress(g) => row(self.gauges[g].1),
            };
        }
    }
}
