//! Running the circuits on their own: commands as data, sampled results, CSV output.
//!
//! Each command is a [`Signal`]: a constant, a list of steps `[[t, value], ...]` (the value of
//! the last step with `t_i ≤ t`; the first value before the first step), a time series
//! `[[t, value], ...]` interpolated linearly and held at its ends, or a CSV file with columns
//! `t [s]` and a value column in the key's unit (rules in [`crate::signal`]) loaded by
//! [`CircuitCommands::resolve_files`].
//!
//! [`run_circuits`] advances both circuits by exchange intervals equal to the sample period,
//! also split at every step time so that steps act exactly when given; within an interval the
//! inputs are held at their value at the interval start (zero-order hold, as the coupled
//! simulator will do).

use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::circuits::{
    FeedCircuit, FeedCircuitParams, FeedInputs, FeedOutputs, FeedState, RotationCircuit,
    RotationCircuitParams, RotationInputs, RotationOutputs, RotationState, SectionOutputs,
};
use crate::error::{check_non_negative, ConfigError, SimError};
pub use crate::signal::Signal;
use crate::units::BAR;

/// The commands of a standalone circuit run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CircuitCommands {
    /// Feed valve command \[-\] in \[−1, 1\].
    pub feed_valve: Signal,
    /// Requested supply pressure of the feed pump \[Pa\].
    pub feed_supply_pressure_pa: Signal,
    /// External force on the feed rod \[N\], positive resisting extension.
    pub feed_external_force_n: Signal,
    /// Rotation valve command \[-\] in \[−1, 1\].
    pub rotation_valve: Signal,
    /// Requested supply pressure of the rotation pump \[Pa\].
    pub rotation_supply_pressure_pa: Signal,
    /// Load torque on the motor shaft \[N m\], positive resisting rotation.
    pub rotation_load_torque_nm: Signal,
}

impl Default for CircuitCommands {
    fn default() -> Self {
        Self {
            feed_valve: Signal::Constant(0.0),
            // feed and rotation pumps set 30-40 bar above the PRV-limited working pressures
            feed_supply_pressure_pa: Signal::Constant(160.0 * BAR),
            feed_external_force_n: Signal::Constant(0.0),
            rotation_valve: Signal::Constant(0.0),
            rotation_supply_pressure_pa: Signal::Constant(190.0 * BAR),
            rotation_load_torque_nm: Signal::Constant(0.0),
        }
    }
}

impl CircuitCommands {
    pub(crate) fn all(&self) -> [(&'static str, &Signal); 6] {
        [
            ("feed_valve", &self.feed_valve),
            ("feed_supply_pressure_pa", &self.feed_supply_pressure_pa),
            ("feed_external_force_n", &self.feed_external_force_n),
            ("rotation_valve", &self.rotation_valve),
            (
                "rotation_supply_pressure_pa",
                &self.rotation_supply_pressure_pa,
            ),
            ("rotation_load_torque_nm", &self.rotation_load_torque_nm),
        ]
    }

    /// Loads every `CsvFile` signal (relative paths against `base_dir`) into a `Series`.
    pub fn resolve_files(&mut self, base_dir: &Path) -> Result<(), ConfigError> {
        for (key, s) in [
            ("feed_valve", &mut self.feed_valve),
            ("feed_supply_pressure_pa", &mut self.feed_supply_pressure_pa),
            ("feed_external_force_n", &mut self.feed_external_force_n),
            ("rotation_valve", &mut self.rotation_valve),
            (
                "rotation_supply_pressure_pa",
                &mut self.rotation_supply_pressure_pa,
            ),
            ("rotation_load_torque_nm", &mut self.rotation_load_torque_nm),
        ] {
            s.resolve_file(base_dir, key)?;
        }
        Ok(())
    }
}

/// Parameters of a standalone circuit run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CircuitsParams {
    /// The feed circuit.
    pub feed: FeedCircuitParams,
    /// The rotation circuit.
    pub rotation: RotationCircuitParams,
    /// Initial cylinder extension \[m\].
    pub initial_position_m: f64,
}

impl Default for CircuitsParams {
    fn default() -> Self {
        Self {
            feed: FeedCircuitParams::default(),
            rotation: RotationCircuitParams::default(),
            // start fully retracted
            initial_position_m: 0.0,
        }
    }
}

/// A standalone circuit scenario: parameters, commands, duration and recording period.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CircuitScenario {
    /// End time \[s\].
    pub t_end_s: f64,
    /// Recording (and exchange) period \[s\].
    pub sample_period_s: f64,
    /// The circuits.
    pub params: CircuitsParams,
    /// The commands.
    pub commands: CircuitCommands,
}

impl Default for CircuitScenario {
    fn default() -> Self {
        Self {
            t_end_s: 1.0,
            sample_period_s: 1.0e-3,
            params: CircuitsParams::default(),
            commands: CircuitCommands::default(),
        }
    }
}

impl CircuitScenario {
    /// Parses a scenario from TOML text; `path` names it in errors and anchors relative CSV paths.
    pub fn from_toml_str(text: &str, path: &Path) -> Result<Self, ConfigError> {
        let mut sc: CircuitScenario = toml::from_str(text).map_err(|e| ConfigError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let base = path.parent().unwrap_or(Path::new("."));
        sc.commands.resolve_files(base)?;
        Ok(sc)
    }

    /// Reads and parses a scenario file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml_str(&text, path)
    }

    /// Runs the scenario.
    pub fn run(&self) -> Result<CircuitRun, SimError> {
        run_circuits(
            &self.params,
            &self.commands,
            self.t_end_s,
            self.sample_period_s,
        )
    }
}

/// Sampled results: channel names and units, times and one row of values per time.
#[derive(Debug, Clone, PartialEq)]
pub struct CircuitRun {
    /// `(name, unit)` of each channel, e.g. `("feed.p_a", "Pa")`.
    pub channels: Vec<(String, String)>,
    /// Sample times \[s\].
    pub t: Vec<f64>,
    /// One row per sample, values in channel order.
    pub rows: Vec<Vec<f64>>,
}

impl CircuitRun {
    /// The column of channel `name`, if present.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let j = self.channels.iter().position(|c| c.0 == name)?;
        Some(self.rows.iter().map(|r| r[j]).collect())
    }
}

const SECTION_CHANNELS: [(&str, &str); 17] = [
    ("p_s", "Pa"),
    ("p_c", "Pa"),
    ("p_ls", "Pa"),
    ("p_a", "Pa"),
    ("p_b", "Pa"),
    ("pump_angle", "-"),
    ("q_pump", "m^3/s"),
    ("q_relief", "m^3/s"),
    ("compensator_opening", "-"),
    ("q_compensator", "m^3/s"),
    ("q_valve_p", "m^3/s"),
    ("q_ls_orifice", "m^3/s"),
    ("q_prv", "m^3/s"),
    ("spool", "-"),
    ("q_a", "m^3/s"),
    ("q_b", "m^3/s"),
    ("q_tank", "m^3/s"),
];

fn section_values(s: &SectionOutputs) -> [f64; 17] {
    [
        s.p_s,
        s.p_c,
        s.p_ls,
        s.p_a,
        s.p_b,
        s.pump_angle,
        s.q_pump,
        s.q_relief,
        s.compensator_opening,
        s.q_compensator,
        s.q_valve_p,
        s.q_ls_orifice,
        s.q_prv,
        s.spool,
        s.q_a,
        s.q_b,
        s.q_tank,
    ]
}

const FEED_EXTRA: [(&str, &str); 7] = [
    ("command", "-"),
    ("x", "m"),
    ("v", "m/s"),
    ("friction_force", "N"),
    ("stop_force", "N"),
    ("hydraulic_force", "N"),
    ("external_force", "N"),
];

const ROT_EXTRA: [(&str, &str); 6] = [
    ("command", "-"),
    ("angle", "rad"),
    ("speed", "rad/s"),
    ("torque", "N m"),
    ("q_motor", "m^3/s"),
    ("load_torque", "N m"),
];

fn channel_list() -> Vec<(String, String)> {
    let mut ch = Vec::new();
    for (prefix, extra) in [("feed", &FEED_EXTRA[..]), ("rotation", &ROT_EXTRA[..])] {
        for (n, u) in SECTION_CHANNELS.iter().chain(extra.iter()) {
            ch.push((format!("{prefix}.{n}"), u.to_string()));
        }
    }
    ch
}

fn push_row(
    row: &mut Vec<f64>,
    f: &FeedOutputs,
    fi: &FeedInputs,
    r: &RotationOutputs,
    ri: &RotationInputs,
) {
    row.extend(section_values(&f.section));
    row.extend([
        fi.valve_command,
        f.position,
        f.velocity,
        f.friction_force,
        f.stop_force,
        f.hydraulic_force,
        fi.external_force_n,
    ]);
    row.extend(section_values(&r.section));
    row.extend([
        ri.valve_command,
        r.angle,
        r.speed,
        r.torque,
        r.q_motor,
        ri.load_torque_nm,
    ]);
}

/// Runs the feed and rotation circuits alone from rest (pressures at tank) for `t_end` \[s\],
/// recording every `sample_period` \[s\] (and at t = 0), all samples in memory. See
/// [`run_circuits_into`] for a run of any length in flat memory.
pub fn run_circuits(
    params: &CircuitsParams,
    commands: &CircuitCommands,
    t_end: f64,
    sample_period: f64,
) -> Result<CircuitRun, SimError> {
    let mut run = CircuitRun {
        channels: channel_list(),
        t: Vec::new(),
        rows: Vec::new(),
    };
    run_circuits_into(params, commands, (t_end, sample_period), None, |t, row| {
        run.t.push(t);
        run.rows.push(row.to_vec());
        Ok(())
    })?;
    Ok(run)
}

/// The channels `(name, unit)` of a circuits run, in the order of the rows that
/// [`run_circuits_into`] hands out.
pub fn circuit_channels() -> Vec<(String, String)> {
    channel_list()
}

/// [`run_circuits`] handing each sample `(t, row)` to `sample` as it comes (rows in the order of
/// [`circuit_channels`]; one row buffer reused), over `(t_end, sample_period)` \[s\]. Polls
/// `stop` between samples: a raised flag ends the run early. Returns the time reached \[s\]
/// (`t_end` unless stopped).
pub fn run_circuits_into(
    params: &CircuitsParams,
    commands: &CircuitCommands,
    (t_end, sample_period): (f64, f64),
    stop: Option<&crate::record::StopFlag>,
    mut sample: impl FnMut(f64, &[f64]) -> Result<(), SimError>,
) -> Result<f64, SimError> {
    check_non_negative("t_end", t_end)?;
    crate::error::check_positive("sample_period", sample_period)?;
    for (name, s) in commands.all() {
        s.validate(name)?;
    }
    let mut feed = FeedCircuit::new(params.feed.clone())?;
    let mut rot = RotationCircuit::new(params.rotation.clone())?;
    let mut fs = feed.initial_state(0.0, params.initial_position_m);
    let mut rs = rot.initial_state(0.0);

    let mut breaks = Vec::new();
    for (_, s) in commands.all() {
        s.step_times(&mut breaks);
    }
    breaks.retain(|&b| b > 0.0 && b < t_end);
    breaks.sort_by(f64::total_cmp);
    breaks.dedup();

    let inputs = |t: f64| {
        (
            FeedInputs {
                valve_command: commands.feed_valve.value_at(t),
                requested_supply_pressure_pa: commands.feed_supply_pressure_pa.value_at(t),
                external_force_n: commands.feed_external_force_n.value_at(t),
            },
            RotationInputs {
                valve_command: commands.rotation_valve.value_at(t),
                requested_supply_pressure_pa: commands.rotation_supply_pressure_pa.value_at(t),
                load_torque_nm: commands.rotation_load_torque_nm.value_at(t),
            },
        )
    };

    let n_samples = (t_end / sample_period + 1e-9).floor() as usize;
    let mut row = Vec::with_capacity(channel_list().len());
    let mut record =
        |t: f64, fs: &FeedState, rs: &RotationState, feed: &FeedCircuit, rot: &RotationCircuit| {
            let (fi, ri) = inputs(t);
            row.clear();
            push_row(
                &mut row,
                &feed.outputs(fs, &fi),
                &fi,
                &rot.outputs(rs, &ri),
                &ri,
            );
            sample(t, &row)
        };
    record(0.0, &fs, &rs, &feed, &rot)?;
    let mut bi = 0;
    for k in 1..=n_samples {
        if stop.is_some_and(|s| s.is_stop_requested()) {
            return Ok(fs.t);
        }
        let t_sample = (k as f64 * sample_period).min(t_end);
        loop {
            while bi < breaks.len() && breaks[bi] <= fs.t {
                bi += 1;
            }
            let t_next = if bi < breaks.len() && breaks[bi] < t_sample {
                breaks[bi]
            } else {
                t_sample
            };
            let (fi, ri) = inputs(fs.t);
            feed.advance(&mut fs, t_next, &fi)?;
            rot.advance(&mut rs, t_next, &ri)?;
            if t_next >= t_sample {
                break;
            }
        }
        record(t_sample, &fs, &rs, &feed, &rot)?;
    }
    Ok(t_end)
}

/// Writes `run` as CSV with header `t [s],feed.p_s [Pa],...`.
pub fn write_csv_to<W: Write>(run: &CircuitRun, mut w: W) -> std::io::Result<()> {
    write!(w, "t [s]")?;
    for (n, u) in &run.channels {
        write!(w, ",{n} [{u}]")?;
    }
    writeln!(w)?;
    for (t, row) in run.t.iter().zip(&run.rows) {
        write!(w, "{t:e}")?;
        for v in row {
            write!(w, ",{v:e}")?;
        }
        writeln!(w)?;
    }
    w.flush()
}

/// Writes `run` to the CSV file `path`.
pub fn write_csv(run: &CircuitRun, path: &Path) -> Result<(), SimError> {
    let io = |source| SimError::Output {
        path: path.to_path_buf(),
        source,
    };
    let f = std::fs::File::create(path).map_err(io)?;
    write_csv_to(run, std::io::BufWriter::new(f)).map_err(io)
}
