//! Recording: named channels sampled on fixed log slots, kept in memory or streamed to a results
//! folder.
//!
//! ## Model of a recording
//!
//! ```text
//! Recorder
//!  ├─ group "strain"   period 1e-5 s   channels: string.strain_gauge_0 [-], ...
//!  └─ group "feed"     period 1e-3 s   channels: feed.p_a [Pa], feed.x [m], ...
//! ```
//!
//! Channels are grouped by sampling period; every group has its own time column `t [s]`. A group
//! is sampled on the fixed log-slot grid
//!
//! ```text
//! t_k = k · T            k = 0, 1, 2, ...   (T = the group's period)
//! ```
//!
//! which is independent of the simulation step `dt` (Hopsan's log slots). The slot index `k` is an
//! integer counter, so the grid does not drift however long the run: [`Recorder::due`] is true at
//! the first simulation time `t` with `t ≥ t_k - ε`, where `ε = 1e-6·T + 4·eps·|t|` absorbs the
//! rounding of a simulation clock that lands on a slot. The row written carries that actual `t`
//! (the values are those of the state at `t`, not interpolated), so `t - t_k` lies in `[-ε, dt)`.
//! After a row is written the counter moves to the first slot after `t`; when `dt > T` the slots
//! that were skipped over are not filled.
//!
//! ## Backends
//!
//! - [`Recorder::in_memory`]: columns kept as `Vec<f64>`, read back with [`Recorder::column`].
//! - [`ResultsDir::recorder`]: streams every row to disk as it comes (one CSV per group and one raw
//!   little-endian `f64` file per channel, through buffered writers, so memory stays flat on long
//!   runs); [`ResultsDir::finish`] assembles the `.npz` and `.mat` files from the raw columns
//!   (streamed, so memory stays flat at finish too) and writes `status.json` last;
//!   [`ResultsDir::finish_with`] also hands the columns ([`Columns`]) to a callback first, e.g.
//!   to draw plots without reading a CSV back. The folder layout and formats are described in
//!   `docs/scenario.md` (`[output]`).
//!
//! The layout (groups and channels) is frozen at the first [`Recorder::record`]; adding a group or
//! a channel afterwards is an error. Writing a row allocates nothing on the streaming backend.

mod folder;
mod results_dir;
mod stop;
mod stream;

pub use folder::{is_results_folder, remove_results};
pub use results_dir::{
    ChannelManifest, Columns, GroupManifest, Manifest, OutputFormats, ResultsDir, RunStatus,
    StatusFile, StatusState, SCENARIO_FILE, STATUS_FILE, SUMMARY_FILE,
};
pub use stop::StopFlag;

use crate::error::{check_positive, SimError};
use std::path::PathBuf;
use stream::GroupStream;

/// Handle of a channel group (returned by [`Recorder::add_group`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct GroupId(usize);

/// Handle of a channel (returned by [`Recorder::add_channel`]): its group and its position in the
/// `values` slice given to [`Recorder::record`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ChannelId {
    /// The group the channel belongs to.
    pub group: GroupId,
    /// Index of the channel within its group (0-based, in the order of `add_channel`); this is
    /// its position in the `values` slice of [`Recorder::record`].
    pub index: usize,
}

/// One group as laid out ([`Recorder::layout`]).
#[derive(Debug, Clone, PartialEq)]
pub struct GroupLayout {
    /// Group name.
    pub name: String,
    /// Sampling period \[s\].
    pub period_s: f64,
    /// The channels (name, unit), in column order after `t`.
    pub channels: Vec<(String, String)>,
}

/// Name, unit and derived MATLAB variable name of one channel, and the properties of what it
/// measures (e.g. a gauge's position and section: [`Recorder::describe_channel`]).
#[derive(Debug, Clone)]
pub(crate) struct ChannelMeta {
    pub(crate) name: String,
    pub(crate) unit: String,
    pub(crate) mat_name: String,
    pub(crate) properties: std::collections::BTreeMap<String, f64>,
}

/// One group of channels sharing a sampling period.
#[derive(Debug)]
pub(crate) struct Group {
    pub(crate) name: String,
    pub(crate) period_s: f64,
    pub(crate) channels: Vec<ChannelMeta>,
    /// Index k of the next log slot t_k = k·T to fill.
    next_slot: u64,
    pub(crate) n_samples: u64,
    pub(crate) t_first_s: Option<f64>,
    pub(crate) t_last_s: Option<f64>,
    /// In-memory columns, time first (memory backend only).
    memory: Vec<Vec<f64>>,
    /// Open writers (streaming backend, once frozen).
    pub(crate) stream: Option<GroupStream>,
}

/// Where rows go.
#[derive(Debug)]
pub(crate) enum Backend {
    Memory,
    Stream {
        dir: PathBuf,
        formats: OutputFormats,
        started_unix_s: f64,
    },
}

/// Channels grouped by sampling period, written on fixed log slots.
///
/// ```
/// use tophammer::record::Recorder;
/// let mut rec = Recorder::in_memory();
/// let g = rec.add_group("strain", 1e-3).unwrap();
/// rec.add_channel(g, "string.strain_gauge_0", "-").unwrap();
/// let dt = 3e-4;
/// for n in 0..10 {
///     let t = n as f64 * dt;
///     if rec.due(g, t) {
///         rec.record(g, t, &[1e-6 * t]).unwrap();
///     }
/// }
/// assert_eq!(rec.time("strain").unwrap().len(), 3); // slots 0, 1 ms and 2 ms
/// ```
#[derive(Debug)]
pub struct Recorder {
    pub(crate) groups: Vec<Group>,
    pub(crate) backend: Backend,
    /// Layout frozen (first row written or results finished).
    pub(crate) frozen: bool,
    /// A streaming write failed earlier; the error is repeated on further writes.
    failed: bool,
}

/// Channel and group names that cannot be used, with the reason.
const RESERVED_CHANNEL: &str = "t";

impl Recorder {
    /// A recorder that keeps every column in memory (tests, library users).
    pub fn in_memory() -> Self {
        Self {
            groups: Vec::new(),
            backend: Backend::Memory,
            frozen: false,
            failed: false,
        }
    }

    pub(crate) fn streaming(dir: PathBuf, formats: OutputFormats, started_unix_s: f64) -> Self {
        Self {
            groups: Vec::new(),
            backend: Backend::Stream {
                dir,
                formats,
                started_unix_s,
            },
            frozen: false,
            failed: false,
        }
    }

    fn where_(&self) -> PathBuf {
        match &self.backend {
            Backend::Memory => PathBuf::from("<in-memory recorder>"),
            Backend::Stream { dir, .. } => dir.clone(),
        }
    }

    fn layout_error(&self, message: String) -> SimError {
        SimError::Output {
            path: self.where_(),
            source: std::io::Error::new(std::io::ErrorKind::InvalidInput, message),
        }
    }

    /// Adds a group of channels sampled every `period_s` \[s\].
    ///
    /// `name` names the group's files (`<name>.csv`, `<name>.npz`, `<name>.mat`): it must start
    /// with an ASCII letter, use only ASCII letters, digits, `_` and `-`, and be unique.
    pub fn add_group(&mut self, name: &str, period_s: f64) -> Result<GroupId, SimError> {
        check_positive(&format!("record.{name}.period_s"), period_s)?;
        if self.frozen {
            return Err(self.layout_error(format!(
                "group `{name}` added after recording started; add every group and channel before the first record()"
            )));
        }
        let ok = name.len() <= 64
            && name.starts_with(|c: char| c.is_ascii_alphabetic())
            && name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
        if !ok {
            return Err(self.layout_error(format!(
                "group name `{name}`: must start with an ASCII letter and use only letters, digits, `_` and `-` (at most 64 characters)"
            )));
        }
        if self.groups.iter().any(|g| g.name == name) {
            return Err(self.layout_error(format!("group `{name}` is already defined")));
        }
        self.groups.push(Group {
            name: name.to_string(),
            period_s,
            channels: Vec::new(),
            next_slot: 0,
            n_samples: 0,
            t_first_s: None,
            t_last_s: None,
            memory: vec![Vec::new()],
            stream: None,
        });
        Ok(GroupId(self.groups.len() - 1))
    }

    /// Adds a channel `name` with unit `unit` to `group`; its values are the `index`-th entry of
    /// the slice given to [`Recorder::record`].
    ///
    /// Names look like `string.strain_gauge_0`: an ASCII letter first, then letters, digits, `_`,
    /// `.` or `-`; `t` is reserved for the time column. In the `.mat` file `.` and `-` become
    /// `_` (`string_strain_gauge_0`), so names must stay distinct after that change and be at most
    /// 63 characters. Units are short texts such as `-`, `Pa`, `m/s` without `,`, `[`, `]`,
    /// quotes or line breaks.
    pub fn add_channel(
        &mut self,
        group: GroupId,
        name: &str,
        unit: &str,
    ) -> Result<ChannelId, SimError> {
        if self.frozen {
            return Err(self.layout_error(format!(
                "channel `{name}` added after recording started; add every group and channel before the first record()"
            )));
        }
        let Some(g) = self.groups.get(group.0) else {
            return Err(
                self.layout_error(format!("channel `{name}`: unknown group id {}", group.0))
            );
        };
        let ok_name = name.len() <= 63
            && name.starts_with(|c: char| c.is_ascii_alphabetic())
            && name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '-'));
        if !ok_name {
            return Err(self.layout_error(format!(
                "channel name `{name}` in group `{}`: must start with an ASCII letter and use only letters, digits, `_`, `.` and `-` (at most 63 characters)",
                g.name
            )));
        }
        if name == RESERVED_CHANNEL {
            return Err(self.layout_error(format!(
                "channel name `t` in group `{}` is reserved for the time column",
                g.name
            )));
        }
        let ok_unit = !unit.is_empty()
            && unit.len() <= 32
            && unit
                .chars()
                .all(|c| !c.is_control() && !matches!(c, ',' | '[' | ']' | '"' | '\''));
        if !ok_unit {
            return Err(self.layout_error(format!(
                "unit `{unit}` of channel `{name}`: must be 1 to 32 characters without `,`, `[`, `]`, quotes or control characters (use `-` for dimensionless)"
            )));
        }
        let mat_name: String = name
            .chars()
            .map(|c| if c == '.' || c == '-' { '_' } else { c })
            .collect();
        if MATLAB_KEYWORDS.contains(&mat_name.as_str()) {
            return Err(self.layout_error(format!(
                "channel name `{name}` is a MATLAB keyword; choose another name"
            )));
        }
        if let Some(other) = g
            .channels
            .iter()
            .find(|c| c.name == name || c.mat_name == mat_name)
        {
            return Err(self.layout_error(format!(
                "channel `{name}` in group `{}` clashes with channel `{}` (same name, or same MATLAB name `{mat_name}`)",
                g.name, other.name
            )));
        }
        let g = &mut self.groups[group.0];
        g.channels.push(ChannelMeta {
            name: name.to_string(),
            unit: unit.to_string(),
            mat_name,
            properties: Default::default(),
        });
        g.memory.push(Vec::new());
        Ok(ChannelId {
            group,
            index: g.channels.len() - 1,
        })
    }

    /// Records `properties` of what channel `id` measures, as `(name, value)` pairs whose
    /// names end in their unit (`position_m`, `area_m2`): they are written with the channel in
    /// the manifest of `status.json`, so that a user analysing the channel does not have to
    /// look them up. Before the first row, as [`Recorder::add_channel`].
    pub fn describe_channel(
        &mut self,
        id: ChannelId,
        properties: &[(&str, f64)],
    ) -> Result<(), SimError> {
        if self.frozen {
            return Err(self.layout_error(
                "channel properties given after recording started; describe every channel before the first record()".to_string(),
            ));
        }
        let Some(c) = self
            .groups
            .get_mut(id.group.0)
            .and_then(|g| g.channels.get_mut(id.index))
        else {
            return Err(self.layout_error(format!("unknown channel id {id:?}")));
        };
        for &(k, v) in properties {
            c.properties.insert(k.to_string(), v);
        }
        Ok(())
    }

    /// Every group's name, period and channels (name, unit), in creation order: what a
    /// binding needs to hand the columns over with their names and units.
    pub fn layout(&self) -> Vec<GroupLayout> {
        self.groups
            .iter()
            .map(|g| GroupLayout {
                name: g.name.clone(),
                period_s: g.period_s,
                channels: g
                    .channels
                    .iter()
                    .map(|c| (c.name.clone(), c.unit.clone()))
                    .collect(),
            })
            .collect()
    }

    /// The id of the group called `name`.
    pub fn group_id(&self, name: &str) -> Option<GroupId> {
        self.groups.iter().position(|g| g.name == name).map(GroupId)
    }

    /// The id of channel `channel` in group `group`.
    pub fn channel_id(&self, group: &str, channel: &str) -> Option<ChannelId> {
        let gid = self.group_id(group)?;
        let index = self.groups[gid.0]
            .channels
            .iter()
            .position(|c| c.name == channel)?;
        Some(ChannelId { group: gid, index })
    }

    /// Number of channels (not counting time) in `group`.
    ///
    /// # Panics
    /// If `group` does not come from this recorder (a programmer error).
    pub fn channel_count(&self, group: GroupId) -> usize {
        self.groups[group.0].channels.len()
    }

    /// Number of rows written to `group` so far.
    ///
    /// # Panics
    /// If `group` does not come from this recorder (a programmer error).
    pub fn sample_count(&self, group: GroupId) -> u64 {
        self.groups[group.0].n_samples
    }

    /// True when simulation time `t` \[s\] has reached the group's next log slot `k·T` (see the
    /// module doc for the tolerance). Call it every step; when true, compute the values and call
    /// [`Recorder::record`].
    ///
    /// # Panics
    /// If `group` does not come from this recorder (a programmer error).
    #[inline]
    pub fn due(&self, group: GroupId, t: f64) -> bool {
        let g = &self.groups[group.0];
        t + slot_tolerance(g.period_s, t) >= g.next_slot as f64 * g.period_s
    }

    /// Writes one row `(t, values)` to `group` and moves its slot counter past `t`.
    ///
    /// `values` holds one value per channel, in the order of `add_channel`. A non-finite time or
    /// value is refused with [`SimError::NonFinite`] (nothing is written), so a diverging run
    /// stops at its first bad sample. Writing never allocates on the streaming backend; the
    /// in-memory backend grows its vectors.
    ///
    /// # Panics
    /// If `group` does not come from this recorder or `values.len()` differs from the group's
    /// channel count (programmer errors).
    pub fn record(&mut self, group: GroupId, t: f64, values: &[f64]) -> Result<(), SimError> {
        if !self.frozen {
            self.freeze()?;
        }
        if self.failed {
            return Err(self.layout_error(
                "an earlier write to the results failed; the recording was stopped".to_string(),
            ));
        }
        let g = &mut self.groups[group.0];
        assert_eq!(
            values.len(),
            g.channels.len(),
            "record(): group `{}` has {} channels but {} values were given",
            g.name,
            g.channels.len(),
            values.len()
        );
        if !t.is_finite() {
            return Err(non_finite(g, "t", t, t));
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            let name = g.channels[i].name.clone();
            return Err(non_finite(g, &name, values[i], t));
        }
        match &mut g.stream {
            Some(stream) => {
                if let Err(e) = stream.write_row(t, values) {
                    self.failed = true;
                    return Err(e);
                }
            }
            None => {
                g.memory[0].push(t);
                for (col, &v) in g.memory[1..].iter_mut().zip(values) {
                    col.push(v);
                }
            }
        }
        g.n_samples += 1;
        g.t_first_s.get_or_insert(t);
        g.t_last_s = Some(t);
        // Slot index of t (rounded onto a slot within the tolerance), then the next one.
        // (for x >= 0 the truncating cast is floor(x), without the library call `floor` is on
        // the x86-64 baseline; a slot before the first is none)
        let x = (t + slot_tolerance(g.period_s, t)) / g.period_s;
        let after = if x >= 0.0 { x as u64 + 1 } else { 0 };
        g.next_slot = g.next_slot.max(after);
        Ok(())
    }

    /// [`Recorder::due`] then [`Recorder::record`]; returns whether a row was written.
    pub fn record_if_due(
        &mut self,
        group: GroupId,
        t: f64,
        values: &[f64],
    ) -> Result<bool, SimError> {
        if self.due(group, t) {
            self.record(group, t, values)?;
            Ok(true)
        } else {
            Ok(false)
        }
    }

    /// The time column \[s\] of group `group` (in-memory backend; `None` when streaming or unknown).
    pub fn time(&self, group: &str) -> Option<&[f64]> {
        self.memory_column(group, 0)
    }

    /// The column of channel `channel` in group `group` (in-memory backend; `None` when streaming
    /// or unknown). `channel = "t"` gives the time column.
    pub fn column(&self, group: &str, channel: &str) -> Option<&[f64]> {
        if channel == RESERVED_CHANNEL {
            return self.time(group);
        }
        let id = self.channel_id(group, channel)?;
        self.memory_column(group, id.index + 1)
    }

    fn memory_column(&self, group: &str, col: usize) -> Option<&[f64]> {
        if !matches!(self.backend, Backend::Memory) {
            return None;
        }
        let g = &self.groups[self.group_id(group)?.0];
        g.memory.get(col).map(|c| c.as_slice())
    }

    /// Freezes the layout; on the streaming backend, opens every group's files.
    pub(crate) fn freeze(&mut self) -> Result<(), SimError> {
        if self.frozen {
            return Ok(());
        }
        self.frozen = true;
        if let Backend::Stream { dir, formats, .. } = &self.backend {
            for g in &mut self.groups {
                g.stream = Some(GroupStream::open(dir, formats, g)?);
            }
            results_dir::write_running_manifest(self)?;
        }
        Ok(())
    }
}

fn non_finite(g: &Group, quantity: &str, value: f64, t: f64) -> SimError {
    SimError::NonFinite {
        subsystem: format!("record.{}", g.name),
        quantity: quantity.to_string(),
        value,
        t,
    }
}

/// ε of the log-slot test: one millionth of a period (far below any useful step) plus a few ulps
/// of `t` (the rounding of a clock computed as `n·dt`).
#[inline]
fn slot_tolerance(period_s: f64, t: f64) -> f64 {
    1e-6 * period_s + 4.0 * f64::EPSILON * t.abs()
}

/// MATLAB keywords (not valid variable names).
const MATLAB_KEYWORDS: [&str; 20] = [
    "break",
    "case",
    "catch",
    "classdef",
    "continue",
    "else",
    "elseif",
    "end",
    "for",
    "function",
    "global",
    "if",
    "otherwise",
    "parfor",
    "persistent",
    "return",
    "spmd",
    "switch",
    "try",
    "while",
];
