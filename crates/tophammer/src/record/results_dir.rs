//! The results folder: creation, `status.json` and its manifest, `summary.json`, finish.

use super::folder::{make_reserve, release_reserve, remove_results, FolderLock};
use super::stream::{self, io_err, RAW_DIR};
use super::{Backend, Recorder};
use crate::error::SimError;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Name of the status file inside a results folder.
pub const STATUS_FILE: &str = "status.json";
/// Name of the summary file inside a results folder.
pub const SUMMARY_FILE: &str = "summary.json";
/// Name of the file inside a results folder holding the resolved scenario that produced it
/// ([`ResultsDir::write_scenario`]).
pub const SCENARIO_FILE: &str = "scenario.toml";
/// Version of the results-folder layout written in `status.json`.
pub const FORMAT_VERSION: u32 = 1;

/// Which files a results folder gets. CSV, NPZ and MAT can each be switched off, e.g. to keep a
/// huge run to one binary format.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputFormats {
    /// One `<group>.csv` per group, written as the run goes.
    // Default on: the format every tool reads.
    pub csv: bool,
    /// One `<group>.npz` per group (NumPy), assembled at finish.
    // Default on: one-line load in Python.
    pub npz: bool,
    /// One `<group>.mat` per group (MATLAB level 5), assembled at finish.
    // Default on: one-line load in MATLAB.
    pub mat: bool,
    /// An SVG beside every PNG plot (the same figure), e.g. for papers.
    // Default off: the PNGs are enough to look at, and SVGs of long runs are large.
    pub svg: bool,
}

impl Default for OutputFormats {
    fn default() -> Self {
        Self {
            csv: true,
            npz: true,
            mat: true,
            svg: false,
        }
    }
}

/// How a run ended, given to [`ResultsDir::finish`].
#[derive(Debug, Clone, PartialEq)]
pub enum RunStatus {
    /// The run reached its end condition.
    Complete,
    /// The run stopped early on purpose (Ctrl-C, a controller's stop request); the data up to
    /// then is valid.
    Partial {
        /// Why, e.g. `interrupted by Ctrl-C at t = 0.31 s`.
        reason: String,
    },
    /// The run failed; the data up to the failure is kept.
    Failed {
        /// The error message.
        error: String,
    },
}

/// The `status` field of `status.json` with its detail (serialized flat:
/// `{"status": "partial", "reason": "..."}`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "lowercase")]
pub enum StatusState {
    /// The run is going on, or the process died before finishing: the files are incomplete.
    Running,
    /// Finished normally.
    Complete,
    /// Stopped early on purpose.
    Partial {
        /// Why.
        reason: String,
    },
    /// Failed.
    Failed {
        /// The error.
        error: String,
    },
}

impl From<RunStatus> for StatusState {
    fn from(s: RunStatus) -> Self {
        match s {
            RunStatus::Complete => StatusState::Complete,
            RunStatus::Partial { reason } => StatusState::Partial { reason },
            RunStatus::Failed { error } => StatusState::Failed { error },
        }
    }
}

/// The content of `status.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StatusFile {
    /// `running`, `complete`, `partial` or `failed`, with its reason or error.
    #[serde(flatten)]
    pub state: StatusState,
    /// Layout version (`FORMAT_VERSION` of the results format, 1 in this version).
    pub format_version: u32,
    /// Version of the tophammer library that wrote the folder.
    pub tophammer_version: String,
    /// Wall-clock time the folder was created \[s since 1970-01-01 UTC\].
    pub started_unix_s: f64,
    /// Wall-clock time the run was finished \[s since 1970-01-01 UTC\]; absent while running.
    pub finished_unix_s: Option<f64>,
    /// What the folder holds.
    pub manifest: Manifest,
}

/// The files, groups and channels of a results folder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Files of the folder (names relative to it), once finished; while running, the files
    /// being written.
    pub files: Vec<String>,
    /// The formats asked for.
    pub formats: OutputFormats,
    /// The channel groups, in creation order.
    pub groups: Vec<GroupManifest>,
}

/// One group in the manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroupManifest {
    /// Group name (the stem of its files).
    pub name: String,
    /// Sampling period T \[s\]; rows sit on the slots k·T (see `tophammer::record`).
    pub period_s: f64,
    /// Rows written.
    pub n_samples: u64,
    /// Time of the first row \[s\].
    pub t_first_s: Option<f64>,
    /// Time of the last row \[s\].
    pub t_last_s: Option<f64>,
    /// The CSV file, if written.
    pub csv: Option<String>,
    /// The NPZ file, if written.
    pub npz: Option<String>,
    /// The MAT file, if written.
    pub mat: Option<String>,
    /// Why the MAT file was skipped although asked for.
    pub mat_skipped: Option<String>,
    /// The channels, in column order (after `t`).
    pub channels: Vec<ChannelManifest>,
}

/// One channel in the manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChannelManifest {
    /// Channel name (CSV header and NPZ key), e.g. `string.strain_gauge_0`.
    pub name: String,
    /// Unit, e.g. `Pa`, `m/s`, `-`.
    pub unit: String,
    /// Variable name in the `.mat` file, e.g. `string_strain_gauge_0`.
    pub mat_name: String,
    /// What the channel measures, where the recording says it
    /// ([`Recorder::describe_channel`]): e.g. a gauge's `position_m` from the drill end and
    /// the section there (`youngs_modulus_pa`, `area_m2`, `density_kg_per_m3`,
    /// `bar_wave_speed_m_per_s`). Absent when nothing is said.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub properties: std::collections::BTreeMap<String, f64>,
}

/// A results folder being written. Create it, record through [`ResultsDir::recorder`], then
/// [`ResultsDir::finish`]. Until `finish` has written `status.json` last, the folder says
/// `"running"`: a killed process never leaves a folder that looks complete.
#[derive(Debug)]
pub struct ResultsDir {
    path: PathBuf,
    recorder: Recorder,
    started_unix_s: f64,
    summary: bool,
    /// Files written besides the groups' and the summary: the scenario
    /// ([`ResultsDir::write_scenario`]) and those of the `before` callback of
    /// [`ResultsDir::finish_with`] (plots), listed in the manifest.
    extra: Vec<String>,
}

fn now_unix_s() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

fn invalid(path: &Path, kind: std::io::ErrorKind, message: String) -> SimError {
    io_err(path, std::io::Error::new(kind, message))
}

/// Writes `bytes` to `dir/name` through a temporary file and a rename, so readers see either the
/// old or the new file, never a half-written one. A temporary file that could not be written
/// (disk full) is removed.
fn write_atomic(dir: &Path, name: &str, bytes: &[u8]) -> Result<(), SimError> {
    let tmp = dir.join(format!(".{name}.tmp"));
    let dest = dir.join(name);
    let written = std::fs::File::create(&tmp).and_then(|mut f| {
        f.write_all(bytes)?;
        f.sync_all()
    });
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(io_err(&tmp, e));
    }
    std::fs::rename(&tmp, &dest).map_err(|e| io_err(&dest, e))?;
    // Best effort: make the rename itself durable.
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// The names in folder `dir`, sorted.
fn entries(dir: &Path) -> Result<Vec<String>, SimError> {
    let mut names = Vec::new();
    for e in std::fs::read_dir(dir).map_err(|e| io_err(dir, e))? {
        let e = e.map_err(|e| io_err(dir, e))?;
        names.push(e.file_name().to_string_lossy().into_owned());
    }
    names.sort();
    Ok(names)
}

/// The manifest of `rec`; `extra` are files written besides the groups' (plots).
fn manifest(rec: &Recorder, finished: bool, summary: bool, extra: &[String]) -> Manifest {
    let formats = match &rec.backend {
        Backend::Stream { formats, .. } => formats.clone(),
        Backend::Memory => OutputFormats::default(),
    };
    let mut files = vec![STATUS_FILE.to_string()];
    files.extend(extra.iter().cloned());
    if summary {
        files.push(SUMMARY_FILE.to_string());
    }
    let mut groups = Vec::new();
    for g in &rec.groups {
        let mat_skipped = (formats.mat && !stream::mat_fits(g.n_samples)).then(|| {
            format!(
                "{} samples exceed what a level-5 .mat variable holds (MATLAB reads variables below 2 GiB, 268 million doubles); load {}.npz instead",
                g.n_samples, g.name
            )
        });
        let file = |on: bool, ext: &str| on.then(|| format!("{}.{ext}", g.name));
        let gm = GroupManifest {
            name: g.name.clone(),
            period_s: g.period_s,
            n_samples: g.n_samples,
            t_first_s: g.t_first_s,
            t_last_s: g.t_last_s,
            csv: file(formats.csv, "csv"),
            npz: file(formats.npz, "npz"),
            mat: file(formats.mat && mat_skipped.is_none(), "mat"),
            mat_skipped,
            channels: g
                .channels
                .iter()
                .map(|c| ChannelManifest {
                    name: c.name.clone(),
                    unit: c.unit.clone(),
                    mat_name: c.mat_name.clone(),
                    properties: c.properties.clone(),
                })
                .collect(),
        };
        if finished {
            files.extend(gm.csv.iter().chain(&gm.npz).chain(&gm.mat).cloned());
        } else {
            files.extend(gm.csv.iter().cloned());
        }
        groups.push(gm);
    }
    files.sort();
    Manifest {
        files,
        formats,
        groups,
    }
}

fn write_status(
    dir: &Path,
    state: StatusState,
    started_unix_s: f64,
    manifest: Manifest,
) -> Result<StatusFile, SimError> {
    let finished_unix_s = (!matches!(state, StatusState::Running)).then(now_unix_s);
    let file = StatusFile {
        state,
        format_version: FORMAT_VERSION,
        tophammer_version: env!("CARGO_PKG_VERSION").to_string(),
        started_unix_s,
        finished_unix_s,
        manifest,
    };
    let mut text = serde_json::to_string_pretty(&file).map_err(|e| {
        invalid(
            &dir.join(STATUS_FILE),
            std::io::ErrorKind::InvalidData,
            e.to_string(),
        )
    })?;
    text.push('\n');
    write_atomic(dir, STATUS_FILE, text.as_bytes())?;
    Ok(file)
}

/// Rewrites `status.json` (still running) with the frozen layout, so a killed run's folder says
/// what was being written.
pub(crate) fn write_running_manifest(rec: &Recorder) -> Result<(), SimError> {
    if let Backend::Stream {
        dir,
        started_unix_s,
        ..
    } = &rec.backend
    {
        write_status(
            dir,
            StatusState::Running,
            *started_unix_s,
            manifest(rec, false, false, &[]),
        )?;
    }
    Ok(())
}

impl ResultsDir {
    /// Creates the results folder `path` with the default [`OutputFormats`] and writes
    /// `status.json` = `running` at once. See [`ResultsDir::create_with`].
    pub fn create(path: impl AsRef<Path>, overwrite: bool) -> Result<Self, SimError> {
        Self::create_with(path, overwrite, OutputFormats::default())
    }

    /// Creates the results folder `path` (and its parents) and writes `status.json` =
    /// `running` at once.
    ///
    /// An existing non-empty folder is refused unless `overwrite`; with `overwrite` the files of
    /// the earlier run are removed first, but only if the folder is provably a results folder
    /// (see [`remove_results`]): a folder of other files is never touched. Two processes
    /// creating one folder at once are kept apart by a lock file beside it (see
    /// `FolderLock` in `record/folder.rs`): the second waits, then finds the folder taken.
    pub fn create_with(
        path: impl AsRef<Path>,
        overwrite: bool,
        formats: OutputFormats,
    ) -> Result<Self, SimError> {
        use std::io::ErrorKind;
        let path = path.as_ref().to_path_buf();
        if !(formats.csv || formats.npz || formats.mat) {
            return Err(invalid(
                &path,
                ErrorKind::InvalidInput,
                "no output format is enabled: turn on at least one of csv, npz, mat".to_string(),
            ));
        }
        let _lock = FolderLock::take(&path)?;
        if path.exists() {
            if !path.is_dir() {
                return Err(invalid(
                    &path,
                    ErrorKind::AlreadyExists,
                    "exists and is not a folder; choose another results path".to_string(),
                ));
            }
            let non_empty = std::fs::read_dir(&path)
                .map_err(|e| io_err(&path, e))?
                .next()
                .is_some();
            if non_empty {
                if !overwrite {
                    return Err(invalid(
                        &path,
                        ErrorKind::AlreadyExists,
                        "the results folder exists and is not empty; choose another folder, or allow overwriting it (overwrite = true; the CLI's overwrite option)".to_string(),
                    ));
                }
                remove_results(&path)?;
            }
        }
        std::fs::create_dir_all(&path).map_err(|e| io_err(&path, e))?;
        make_reserve(&path)?;
        let started_unix_s = now_unix_s();
        let recorder = Recorder::streaming(path.clone(), formats, started_unix_s);
        write_status(
            &path,
            StatusState::Running,
            started_unix_s,
            manifest(&recorder, false, false, &[]),
        )?;
        Ok(Self {
            path,
            recorder,
            started_unix_s,
            summary: false,
            extra: Vec::new(),
        })
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The streaming recorder writing into this folder.
    pub fn recorder(&mut self) -> &mut Recorder {
        &mut self.recorder
    }

    /// Writes `text`, the scenario that produced the folder, to `scenario.toml` (atomically),
    /// and lists it in the manifest at once, so that even a folder whose run fails or is killed
    /// says what produced it.
    pub fn write_scenario(&mut self, text: &str) -> Result<(), SimError> {
        write_atomic(&self.path, SCENARIO_FILE, text.as_bytes())?;
        if !self.extra.iter().any(|f| f == SCENARIO_FILE) {
            self.extra.push(SCENARIO_FILE.to_string());
        }
        write_status(
            &self.path,
            StatusState::Running,
            self.started_unix_s,
            manifest(&self.recorder, false, self.summary, &self.extra),
        )?;
        Ok(())
    }

    /// Writes `summary` as pretty JSON to `summary.json` (atomically; a later call replaces it).
    pub fn write_summary(&mut self, summary: &impl Serialize) -> Result<(), SimError> {
        let mut text = serde_json::to_string_pretty(summary).map_err(|e| {
            invalid(
                &self.path.join(SUMMARY_FILE),
                std::io::ErrorKind::InvalidData,
                e.to_string(),
            )
        })?;
        text.push('\n');
        write_atomic(&self.path, SUMMARY_FILE, text.as_bytes())?;
        self.summary = true;
        Ok(())
    }

    /// Flushes and closes the CSVs, assembles the `.npz` and `.mat` files, removes the raw
    /// columns, and writes `status.json` last (atomically) with `status` and the manifest.
    ///
    /// If finishing itself fails (disk full, ...), the half-written file is removed and
    /// `status.json` is written as `failed` with both the given status and the error, and the
    /// error is returned. The folder's space reserve (256 KiB taken at creation) is given back
    /// first, so the status can be written on a full disk.
    pub fn finish(self, status: RunStatus) -> Result<StatusFile, SimError> {
        self.finish_with(status, |_| Ok(()))
    }

    /// [`ResultsDir::finish`], calling `before` with the recorded columns once the files are
    /// closed and assembled but before the raw columns are removed and `status.json` is written:
    /// the place to draw plots from the data without reading a CSV back (and with
    /// `output.csv = false`). An error of `before` fails the finish like any other, so a folder
    /// whose plots are missing never says `complete`; the files `before` wrote are then
    /// removed (a plot cut short by a full disk is not left behind).
    pub fn finish_with(
        mut self,
        status: RunStatus,
        before: impl FnOnce(&Columns) -> Result<(), SimError>,
    ) -> Result<StatusFile, SimError> {
        let files = self.finish_files(before);
        release_reserve(&self.path);
        let Err(e) = files else {
            return write_status(
                &self.path,
                status.into(),
                self.started_unix_s,
                manifest(&self.recorder, true, self.summary, &self.extra),
            );
        };
        let described = match status {
            RunStatus::Complete => "complete".to_string(),
            RunStatus::Partial { reason } => format!("partial ({reason})"),
            RunStatus::Failed { error } => format!("failed ({error})"),
        };
        let state = StatusState::Failed {
            error: format!("run {described}, then finishing the results failed: {e}"),
        };
        let written = write_status(
            &self.path,
            state,
            self.started_unix_s,
            manifest(&self.recorder, false, self.summary, &self.extra),
        );
        match written {
            Ok(_) => Err(e),
            Err(w) => Err(invalid(
                &self.path,
                std::io::ErrorKind::Other,
                format!("{e}; then {STATUS_FILE} could not be rewritten as failed either ({w}): it still says running"),
            )),
        }
    }

    fn finish_files(
        &mut self,
        before: impl FnOnce(&Columns) -> Result<(), SimError>,
    ) -> Result<(), SimError> {
        let rec = &mut self.recorder;
        rec.freeze()?;
        for g in &mut rec.groups {
            if let Some(s) = g.stream.take() {
                s.close()?;
            }
        }
        let m = manifest(rec, true, false, &[]);
        for (g, gm) in rec.groups.iter().zip(&m.groups) {
            if gm.npz.is_some() {
                stream::write_npz(&self.path, g)?;
            }
            if gm.mat.is_some() {
                stream::write_mat(&self.path, g)?;
            }
        }
        let listed = entries(&self.path)?;
        let drawn = before(&Columns {
            dir: &self.path,
            rec,
        });
        if let Err(e) = drawn {
            for name in entries(&self.path).unwrap_or_default() {
                if !listed.contains(&name) {
                    let _ = std::fs::remove_file(self.path.join(name));
                }
            }
            return Err(e);
        }
        let drawn = entries(&self.path)?
            .into_iter()
            .filter(|e| !listed.contains(e));
        self.extra.extend(drawn);
        let raw = self.path.join(RAW_DIR);
        if raw.exists() {
            std::fs::remove_dir_all(&raw).map_err(|e| io_err(&raw, e))?;
        }
        Ok(())
    }
}

/// Read access to the recorded columns of a results folder being finished (see
/// [`ResultsDir::finish_with`]). Columns are streamed row by row from the raw files, so reading
/// a long group takes no memory beyond a few buffers.
#[derive(Debug)]
pub struct Columns<'a> {
    dir: &'a Path,
    rec: &'a Recorder,
}

impl Columns<'_> {
    /// The groups and their channels ([`Recorder::layout`]).
    pub fn layout(&self) -> Vec<super::GroupLayout> {
        self.rec.layout()
    }

    /// Rows of group `group` (`None` for an unknown group).
    pub fn sample_count(&self, group: &str) -> Option<u64> {
        let id = self.rec.group_id(group)?;
        Some(self.rec.sample_count(id))
    }

    /// True when group `group` has channel `channel` (`t` is the time column of every group).
    pub fn has(&self, group: &str, channel: &str) -> bool {
        self.column_index(group, channel).is_some()
    }

    fn column_index(&self, group: &str, channel: &str) -> Option<usize> {
        if channel == super::RESERVED_CHANNEL {
            return self.rec.group_id(group).map(|_| 0);
        }
        self.rec.channel_id(group, channel).map(|c| c.index + 1)
    }

    /// Calls `row` with the values of `channels` (names; `t` for time) of every row of `group`,
    /// in order; stops at the first error of `row`. An unknown group or channel is an error
    /// naming it.
    pub fn for_each_row(
        &self,
        group: &str,
        channels: &[&str],
        row: impl FnMut(&[f64]) -> Result<(), SimError>,
    ) -> Result<(), SimError> {
        let mut columns = Vec::with_capacity(channels.len());
        for c in channels {
            let Some(k) = self.column_index(group, c) else {
                return Err(invalid(
                    self.dir,
                    std::io::ErrorKind::NotFound,
                    format!("no channel `{c}` in group `{group}` of this results folder"),
                ));
            };
            columns.push(k);
        }
        let n = self.sample_count(group).unwrap_or(0);
        stream::read_raw_rows(self.dir, group, &columns, n, row)
    }
}
