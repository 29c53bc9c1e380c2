//! Scenario files: one TOML document that names every parameter of a run, with `--set`
//! overrides from the command line. Every key and its unit are listed in `docs/scenario.md`.
//!
//! Loading goes in passes, so that errors point at the place to fix; each pass reports all its
//! errors together ([`ConfigError::Many`]) and the load stops after the first pass with any:
//! 1. every TOML syntax error of the file, with line and column;
//! 2. `--set key=value` overrides are applied to the parsed document (the value is read as a
//!    TOML value, e.g. `1e-6`, `"lowest"`, `[1.0, 2.0]`; a bare word is taken as a string);
//!    every malformed override and every unknown key of the result;
//! 3. every wrong type of the result: after each serde error the key is taken out and the rest
//!    deserialized again ([`ConfigError::WrongType`]: key, line or `--set`, value as written,
//!    what is expected);
//! 4. time-series files are read and every range of every section is checked (string, impact,
//!    circuits, percussion, rock, rock profile, drilling, controller; within a section too,
//!    through [`crate::error::Problems`]), including the mode counts against the degrees of
//!    freedom of the mesh (computed without building it). Each error names the file, where the
//!    key is (`line N` of the file, `--set` for an override, or that the value is a default),
//!    the dotted key, the value and what is allowed.
//!
//! Malformed input never panics: every problem is a [`ConfigError`].

use std::ops::Range;
use std::path::Path;

use serde::{Deserialize, Serialize};
use toml::de::{DeTable, DeValue};

use crate::control::Controller;
use crate::drill_string::DrillStringParams;
use crate::drill_string::{DrillStringModel, StringModel, StringModelKind, WaveString};
use crate::error::SimError;
use crate::error::{ConfigError, ModelError};
use crate::hydraulics::runner::CircuitScenario;
use crate::hydraulics::{FeedCircuit, RotationCircuit};
use crate::impact::ImpactParams;
use crate::percussion::Percussion;
use crate::percussion::PercussionParams;
use crate::record::OutputFormats;
use crate::record::{Recorder, StopFlag};
use crate::rock::RockModel;
use crate::rock::{RockModelParams, RockProfile};
use crate::scenario_use::ScenarioUse;
use crate::simulator::{Drill, DrillState, DrillSummary, DrillingParams, StateOf};

/// Name and description of a scenario.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScenarioMeta {
    /// Short name, used in plot titles.
    pub name: String,
    /// Free text.
    pub description: String,
}

/// A whole scenario.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    /// Name and description.
    pub scenario: ScenarioMeta,
    /// The drill string, section III (Table I defaults).
    pub drill_string: DrillStringParams,
    /// One percussion pulse on the string alone (`tophammer impact`).
    pub impact: ImpactParams,
    /// The hydraulic circuits and their commands (`tophammer circuits`); `circuits.params`
    /// are also the circuits of the coupled drill.
    pub circuits: CircuitScenario,
    /// Percussion, section III.E.
    pub percussion: PercussionParams,
    /// Rock model, section IV, eqs. (29)-(30).
    pub rock: RockModelParams,
    /// The rock along the hole and its variation in time.
    pub rock_profile: RockProfile,
    /// The coupled drill (`tophammer run`): duration, exchange and recording periods, commands.
    pub drilling: DrillingParams,
    /// Which result files are written.
    pub output: OutputFormats,
    /// The controller in the loop of `run` (default: none, the open-loop commands).
    pub controller: crate::control::ControllerConfig,
}

/// Applies one `key=value` override to a TOML document.
pub fn apply_override(doc: &mut toml::Table, text: &str) -> Result<(), ConfigError> {
    let bad = |reason: String| ConfigError::BadOverride {
        text: text.to_string(),
        reason,
    };
    let (key, value) = text
        .split_once('=')
        .ok_or_else(|| bad("expected key=value, e.g. drill_string.time_step_s=5e-7".into()))?;
    let key = key.trim();
    let value = value.trim();
    if key.is_empty() || key.split('.').any(str::is_empty) {
        return Err(bad("the key is empty or has an empty part".into()));
    }
    let parsed: toml::Value = match toml::from_str::<toml::Table>(&format!("v = {value}")) {
        Ok(mut t) => t.remove("v").expect("parsed table has the key"),
        Err(_) => toml::Value::String(value.to_string()),
    };
    let parts: Vec<&str> = key.split('.').collect();
    let mut table = doc;
    for (i, part) in parts.iter().enumerate() {
        if i + 1 == parts.len() {
            table.insert((*part).to_string(), parsed);
            return Ok(());
        }
        // `name[i]`: element i of an array of tables, e.g. `rock_profile.layers[0].to_m`.
        if let Some((name, idx)) = part.strip_suffix(']').and_then(|p| p.split_once('[')) {
            let i_el: usize = idx
                .parse()
                .map_err(|_| bad(format!("`{part}`: the index must be a whole number")))?;
            let arr = match table.get_mut(name) {
                Some(toml::Value::Array(a)) => a,
                _ => {
                    return Err(bad(format!(
                        "`{}` is not an array of tables in the file",
                        parts[..i]
                            .iter()
                            .chain([&name])
                            .cloned()
                            .collect::<Vec<_>>()
                            .join(".")
                    )))
                }
            };
            let n = arr.len();
            table = match arr.get_mut(i_el) {
                Some(toml::Value::Table(t)) => t,
                _ => {
                    return Err(bad(format!(
                        "`{part}`: the file has {n} element(s), indices 0..{n}"
                    )))
                }
            };
            continue;
        }
        let entry = table
            .entry((*part).to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        table = match entry {
            toml::Value::Table(t) => t,
            other => {
                return Err(bad(format!(
                    "`{}` is a {}, not a table",
                    parts[..=i].join("."),
                    other.type_str()
                )))
            }
        };
    }
    unreachable!("the loop returns at the last part")
}

/// Where the keys of a scenario were given: the file's text (for line numbers) and the
/// `--set` overrides. Built by [`Scenario::from_toml_str`]; [`KeyLocator::none`] knows nothing.
#[derive(Debug, Default)]
pub struct KeyLocator {
    /// Dotted key paths found in the file, with the 1-based line of each.
    lines: Vec<(String, usize)>,
    /// Keys set by `--set`.
    overridden: Vec<String>,
}

impl KeyLocator {
    /// A locator without text: errors carry no place.
    pub fn none() -> Self {
        Self::default()
    }

    /// Indexes every key of `text` (a parse failure leaves the index empty) and the keys of
    /// `overrides` (`key=value`).
    pub fn new(text: &str, overrides: &[String]) -> Self {
        let mut lines = Vec::new();
        if let Ok(doc) = toml::de::DeTable::parse(text) {
            let starts: Vec<usize> = std::iter::once(0)
                .chain(text.match_indices('\n').map(|(i, _)| i + 1))
                .collect();
            let line_of = |offset: usize| starts.partition_point(|&s| s <= offset);
            lines = key_spans(doc.get_ref())
                .into_iter()
                .map(|k| (k.path, line_of(k.key.unwrap_or(k.value).start)))
                .collect();
        }
        let overridden = overrides
            .iter()
            .filter_map(|o| o.split_once('=').map(|(k, _)| k.trim().to_string()))
            .collect();
        Self { lines, overridden }
    }

    /// Where `key` (dotted, possibly with `[i]` indices and a trailing note after a space,
    /// e.g. `rock_profile.layers[1].to_m` or `drilling.commands.feed_valve value`) was given:
    /// `--set`, `line N`, or `default` when neither the file nor an override sets it. Empty
    /// when the locator knows nothing.
    pub fn place(&self, key: &str) -> String {
        if self.lines.is_empty() && self.overridden.is_empty() {
            return String::new();
        }
        let key = key.split(' ').next().unwrap_or(key);
        // An override of the key or of any value enclosing it (`--set gauge_positions_m=[..]`
        // for `gauge_positions_m[1]`) replaced what the file had there: the place is `--set`,
        // even where the file has a line for it.
        let mut k = key;
        loop {
            if self.overridden.iter().any(|o| o == k) {
                return "--set".to_string();
            }
            match k.rfind(['.', '[']) {
                Some(i) => k = &k[..i],
                None => break,
            }
        }
        // The key itself or its nearest enclosing table that the text or an override names.
        let mut k = key;
        loop {
            if self
                .overridden
                .iter()
                .any(|o| o == k || o.strip_prefix(k).is_some_and(|r| r.starts_with('.')))
            {
                return "--set".to_string();
            }
            if let Some((_, line)) = self.lines.iter().find(|(p, _)| p == k) {
                return if k == key {
                    format!("line {line}")
                } else {
                    format!("line {line} (in `{k}`; the key itself takes its default)")
                };
            }
            match k.rfind(['.', '[']) {
                Some(i) => k = &k[..i],
                None => return "default (not set in the file)".to_string(),
            }
        }
    }
}

/// A key of a TOML text (or an element of an array, which has no key span) and the byte
/// ranges of its key and value.
struct KeySpan {
    /// Dotted path, array elements as `[i]`.
    path: String,
    key: Option<Range<usize>>,
    value: Range<usize>,
}

/// Every key and array element below `t`, depth first.
fn key_spans(t: &DeTable<'_>) -> Vec<KeySpan> {
    fn table(t: &DeTable<'_>, prefix: &str, out: &mut Vec<KeySpan>) {
        for (k, v) in t.iter() {
            let path = if prefix.is_empty() {
                k.get_ref().to_string()
            } else {
                format!("{prefix}.{}", k.get_ref())
            };
            out.push(KeySpan {
                path: path.clone(),
                key: Some(k.span()),
                value: v.span(),
            });
            value(v.get_ref(), &path, out);
        }
    }
    fn value(v: &DeValue<'_>, path: &str, out: &mut Vec<KeySpan>) {
        match v {
            DeValue::Table(t) => table(t, path, out),
            DeValue::Array(a) => {
                for (i, e) in a.iter().enumerate() {
                    let p = format!("{path}[{i}]");
                    out.push(KeySpan {
                        path: p.clone(),
                        key: None,
                        value: e.span(),
                    });
                    value(e.get_ref(), &p, out);
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    table(t, "", &mut out);
    out
}

/// What [`remove_span`] found.
enum Removal {
    /// Nothing with the span.
    None,
    /// The entry was removed.
    Done,
    /// The value (or an element of the array it is in) has the span: its entry is to go.
    Here,
}

/// Removes the entry of `t` (at any depth) whose key or value spans `span`; an array element
/// with that span removes its whole array.
fn remove_span(t: &mut DeTable<'_>, span: &Range<usize>) -> Removal {
    fn in_value(v: &mut toml::Spanned<DeValue<'_>>, span: &Range<usize>) -> Removal {
        if v.span() == *span {
            return Removal::Here;
        }
        match v.get_mut() {
            DeValue::Table(t) => remove_span(t, span),
            DeValue::Array(a) => a
                .iter_mut()
                .map(|e| in_value(e, span))
                .find(|r| !matches!(r, Removal::None))
                .unwrap_or(Removal::None),
            _ => Removal::None,
        }
    }
    let mut hit = None;
    for (k, v) in t.iter_mut() {
        let found = if k.span() == *span {
            Removal::Here
        } else {
            in_value(v, span)
        };
        match found {
            Removal::None => {}
            Removal::Done => return Removal::Done,
            Removal::Here => {
                hit = Some(k.get_ref().to_string());
                break;
            }
        }
    }
    match hit {
        Some(k) => {
            t.remove(k.as_str());
            Removal::Done
        }
        None => Removal::None,
    }
}

/// Deserializes `text` reporting every type error (wrong type, bad enum name, missing value of
/// a required key), not only the first one serde meets: after each error the offending key is
/// taken out of the document and the rest is deserialized again. Each error names the key,
/// its place from `loc`, the value found and what was expected.
fn deserialize_all<T: serde::de::DeserializeOwned>(
    text: &str,
    path: &Path,
    loc: &KeyLocator,
) -> Result<T, ConfigError> {
    let parse_err = |mut e: toml::de::Error| {
        e.set_input(Some(text));
        ConfigError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        }
    };
    let mut doc = DeTable::parse(text).map_err(parse_err)?;
    let keys = key_spans(doc.get_ref());
    let mut errors = Vec::new();
    let mut removed: Vec<&str> = Vec::new();
    let within = |outer: &Range<usize>, inner: &Range<usize>| {
        outer.start <= inner.start && inner.end <= outer.end
    };
    // Each pass removes one key, so this ends.
    for _ in 0..=keys.len() {
        let e = match T::deserialize(toml::de::Deserializer::from(doc.clone())) {
            Ok(v) if errors.is_empty() => return Ok(v),
            Ok(_) => break,
            Err(e) => e,
        };
        // The key whose key or value is the smallest range around the error.
        let hit = e.span().and_then(|s| {
            keys.iter()
                .filter_map(|k| {
                    let r = [k.key.clone(), Some(k.value.clone())]
                        .into_iter()
                        .flatten()
                        .filter(|r| within(r, &s))
                        .min_by_key(|r| r.len())?;
                    Some((r.len(), k))
                })
                .min_by_key(|(len, _)| *len)
                .map(|(_, k)| k)
        });
        let Some(k) = hit else {
            errors.push((usize::MAX, parse_err(e)));
            break;
        };
        // A required key missing because an earlier pass removed a wrong one is no new error.
        let below = |r: &&str| {
            r.strip_prefix(k.path.as_str())
                .is_some_and(|rest| rest.starts_with(['.', '[']))
        };
        if !removed.iter().any(below) {
            errors.push((
                k.value.start,
                ConfigError::WrongType {
                    path: path.to_path_buf(),
                    place: loc.place(&k.path),
                    key: k.path.clone(),
                    value: excerpt(&text[k.value.clone()]),
                    message: e.message().into(),
                },
            ));
        }
        if !matches!(remove_span(doc.get_mut(), &k.value), Removal::Done) {
            break;
        }
        removed.push(&k.path);
    }
    // In the order of the text (serde meets the keys in sorted order).
    errors.sort_by_key(|(at, _)| *at);
    Err(many(errors.into_iter().map(|(_, e)| e).collect()))
}

/// `text` on one line, at most 60 characters.
fn excerpt(text: &str) -> String {
    let line = text.trim().lines().next().unwrap_or("");
    if line.chars().count() > 60 || line.len() < text.trim().len() {
        format!("{}...", line.chars().take(60).collect::<String>())
    } else {
        line.to_string()
    }
}

/// The one error of `errors`, or [`ConfigError::Many`].
fn many(mut errors: Vec<ConfigError>) -> ConfigError {
    if errors.len() == 1 {
        errors.pop().expect("one error")
    } else {
        ConfigError::Many(errors)
    }
}

/// Maps a model-parameter error to a configuration error that names the file and section.
/// A name that already starts with `section.` is kept as it is.
pub fn locate_model_error(path: &Path, section: &str, e: ModelError) -> ConfigError {
    locate_in(path, section, &KeyLocator::none(), e)
}

/// [`locate_model_error`] with the place of the key from `loc`.
fn locate_in(path: &Path, section: &str, loc: &KeyLocator, e: ModelError) -> ConfigError {
    match e {
        ModelError::ParamOutOfRange {
            name,
            value,
            allowed,
        } => {
            let key = if name.starts_with(&format!("{section}.")) {
                name
            } else {
                format!("{section}.{name}")
            };
            ConfigError::OutOfRange {
                path: path.to_path_buf(),
                place: loc.place(&key),
                key,
                value: value_text(value),
                allowed,
            }
        }
        ModelError::Many(list) => ConfigError::Many(
            list.into_iter()
                .map(|e| locate_in(path, section, loc, e))
                .collect(),
        ),
        other => ConfigError::Parse {
            path: path.to_path_buf(),
            message: format!("{section}: {other}"),
        },
    }
}

/// `v` as written in a message: plain decimals for ordinary magnitudes, the exponent form
/// for very large or small ones (`1e-300`, not three hundred zeros).
fn value_text(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-12..1e16).contains(&v.abs()) {
        v.to_string()
    } else {
        format!("{v:e}")
    }
}

/// Renames a leading `from.` of a parameter name to nothing (so that `rock_model.c1` from the
/// rock model becomes `c1`, then `rock.c1` under its scenario section).
fn strip_name(e: ModelError, from: &str) -> ModelError {
    match e {
        ModelError::ParamOutOfRange {
            name,
            value,
            allowed,
        } => ModelError::ParamOutOfRange {
            name: name
                .strip_prefix(&format!("{from}."))
                .map_or(name.clone(), str::to_string),
            value,
            allowed,
        },
        ModelError::Many(list) => {
            ModelError::Many(list.into_iter().map(|e| strip_name(e, from)).collect())
        }
        other => other,
    }
}

impl Scenario {
    /// Parses scenario text; `path` names it in errors and anchors relative file paths.
    pub fn from_toml_str(
        text: &str,
        path: &Path,
        overrides: &[String],
    ) -> Result<Self, ConfigError> {
        // Pass 1: every syntax error of the file (a key without a value, a missing quote).
        let (_, syntax) = DeTable::parse_recoverable(text);
        if !syntax.is_empty() {
            return Err(many(
                syntax
                    .into_iter()
                    .map(|mut e| {
                        e.set_input(Some(text));
                        ConfigError::Parse {
                            path: path.to_path_buf(),
                            message: e.to_string(),
                        }
                    })
                    .collect(),
            ));
        }
        let mut doc: toml::Table = toml::from_str(text).map_err(|e| ConfigError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        // Pass 2: overrides on the document, then every unknown key (serde stops at the first).
        let mut errors: Vec<ConfigError> = overrides
            .iter()
            .filter_map(|o| apply_override(&mut doc, o).err())
            .collect();
        let loc = KeyLocator::new(text, overrides);
        errors.extend(unknown_keys(&doc).iter().map(|k| ConfigError::Parse {
            path: path.to_path_buf(),
            message: format!(
                "{}: unknown key `{k}` (docs/scenario.md lists every key; `tophammer defaults` \
                 prints them)",
                loc.place(k)
            ),
        }));
        errors.extend(
            boundary_declared_twice(&doc)
                .into_iter()
                .map(|(layer_key, string_key)| ConfigError::Parse {
                    path: path.to_path_buf(),
                    message: format!(
                        "{}: `{layer_key}` and `{string_key}` ({}) both give the bit-rock \
                         boundary: give it once (a layer that leaves it out takes \
                         drill_string.boundary's value)",
                        loc.place(&layer_key),
                        loc.place(&string_key)
                    ),
                }),
        );
        if !errors.is_empty() {
            return Err(many(errors));
        }
        // Pass 3: types, every wrong one; with overrides, of the document they make.
        let merged;
        let text = if overrides.is_empty() {
            text
        } else {
            merged = toml::to_string(&doc).map_err(|e| ConfigError::BadOverride {
                text: overrides.join(" "),
                reason: e.to_string(),
            })?;
            &merged
        };
        let mut sc: Scenario = deserialize_all(text, path, &loc)?;
        // Pass 4: files, then ranges.
        let base = path.parent().unwrap_or(Path::new("."));
        sc.resolve_files(base)?;
        sc.validate_located(path, &loc)?;
        Ok(sc)
    }

    /// Reads a scenario file and applies `overrides` (`key=value`).
    pub fn load(path: &Path, overrides: &[String]) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml_str(&text, path, overrides)
    }

    fn resolve_files(&mut self, base: &Path) -> Result<(), ConfigError> {
        self.circuits.commands.resolve_files(base)?;
        self.impact.resolve_files(base)?;
        self.percussion.resolve_files(base)?;
        self.rock_profile.resolve_files(base)?;
        let c = &mut self.drilling.commands;
        for (key, s) in [
            ("feed_valve", &mut c.feed_valve),
            ("feed_supply_pressure_pa", &mut c.feed_supply_pressure_pa),
            ("rotation_valve", &mut c.rotation_valve),
            (
                "rotation_supply_pressure_pa",
                &mut c.rotation_supply_pressure_pa,
            ),
            ("percussion_flow_m3_per_s", &mut c.percussion_flow_m3_per_s),
            ("percussion_pressure_pa", &mut c.percussion_pressure_pa),
        ] {
            s.resolve_file(base, key)?;
        }
        Ok(())
    }

    /// Checks every range of every section; all problems are reported together. The errors
    /// carry no line (use [`Scenario::from_toml_str`], which locates them).
    pub fn validate(&self, path: &Path) -> Result<(), ConfigError> {
        self.validate_located(path, &KeyLocator::none())
    }

    /// [`Scenario::validate`] with each key's place (line or `--set`) from `loc`.
    pub fn validate_located(&self, path: &Path, loc: &KeyLocator) -> Result<(), ConfigError> {
        let mut errors = Vec::new();
        let mut push = |section: &str, r: Result<(), ModelError>| {
            if let Err(e) = r {
                errors.extend(
                    e.into_list()
                        .into_iter()
                        .map(|e| locate_in(path, section, loc, e)),
                );
            }
        };
        push(
            "drill_string",
            crate::error::all_of(self.drill_string.validate_all().into_iter().map(Err)),
        );
        push("impact", self.impact.validate());
        let ds_dt = self.drill_string.time_step_s;
        // `impact.sample_period_s` below the string's step records every step: not refused,
        // so a `run` with a longer step is not stopped by a key it does not read
        let c = &self.circuits;
        push(
            "circuits",
            crate::error::check_param(
                "t_end_s",
                c.t_end_s,
                c.t_end_s > 0.0 && c.t_end_s <= 3600.0,
                "must be in (0, 3600] s",
            ),
        );
        push(
            "circuits",
            crate::error::check_param(
                "sample_period_s",
                c.sample_period_s,
                c.sample_period_s > 0.0 && c.sample_period_s <= c.t_end_s.max(0.0),
                &format!("must be in (0, circuits.t_end_s = {} s]", c.t_end_s),
            ),
        );
        for (name, sig) in c.commands.all() {
            // A file is checked when it is read (`resolve_files`), before this.
            if !matches!(sig, crate::signal::Signal::CsvFile(_)) {
                push("circuits.commands", sig.validate(name));
            }
        }
        push(
            "circuits.params",
            crate::error::check_param(
                "initial_position_m",
                c.params.initial_position_m,
                c.params.initial_position_m >= 0.0
                    && c.params.initial_position_m <= c.params.feed.cylinder.stroke_m,
                &format!(
                    "must be in [0, circuits.params.feed.cylinder.stroke_m = {} m]",
                    c.params.feed.cylinder.stroke_m
                ),
            ),
        );
        push(
            "circuits.params.feed",
            FeedCircuit::new(c.params.feed.clone()).map(|_| ()),
        );
        push(
            "circuits.params.rotation",
            RotationCircuit::new(c.params.rotation.clone()).map(|_| ()),
        );
        push(
            "percussion",
            Percussion::new(self.percussion.clone()).map(|_| ()),
        );
        push(
            "rock",
            RockModel::new(self.rock.clone())
                .map(|_| ())
                .map_err(|e| strip_name(e, "rock_model")),
        );
        push(
            "rock_profile",
            self.rock_profile
                .validate()
                .map_err(|e| strip_name(e, "rock")),
        );
        push("drilling", self.drilling.validate(ds_dt));
        push(
            "controller",
            self.controller
                .validate_for_exchange(self.drilling.exchange_period_s),
        );
        match errors.len() {
            0 => Ok(()),
            1 => Err(errors.pop().expect("one error")),
            _ => Err(ConfigError::Many(errors)),
        }
    }

    /// The coupled drill of the scenario: its `[drill_string]` model, `[circuits.params]`,
    /// `[percussion]`, `[rock]`, `[rock_profile]`, `[drilling]` (checked; the drill keeps its
    /// coupling) and the sensors of `[controller.sensors]`.
    /// Refused with `drill_string.model = "wave"` (use [`Scenario::wave_drill`]).
    pub fn drill(&self) -> Result<Drill, ModelError> {
        self.refuse_model(StringModelKind::FeModal, "Scenario::wave_drill")?;
        let model = DrillStringModel::new(&self.drill_string)?;
        self.drill_on(model.reduced.clone(), &model)
    }

    /// [`Scenario::drill`] on the wave string ([`WaveString`]); refused unless
    /// `drill_string.model = "wave"`.
    pub fn wave_drill(&self) -> Result<Drill<WaveString>, ModelError> {
        self.refuse_model(StringModelKind::Wave, "Scenario::drill")?;
        let model = DrillStringModel::new(&self.drill_string)?;
        self.drill_on(WaveString::new(&self.drill_string)?, &model)
    }

    /// An error unless `drill_string.model` is `kind`, naming the function `other` to call.
    fn refuse_model(&self, kind: StringModelKind, other: &str) -> Result<(), ModelError> {
        let m = self.drill_string.model;
        crate::error::check_param(
            "drill_string.model",
            (m == StringModelKind::Wave) as u8 as f64,
            m == kind,
            &format!(
                "0 = \"fe_modal\", 1 = \"wave\"; this builds the drill on {kind:?}: call {other} for {m:?}"
            ),
        )
    }

    /// [`Scenario::drill`] on the string model `string` built from `model` (e.g. the dense
    /// baseline `DenseReducedString::from_model(&model)`).
    pub fn drill_on<S: StringModel>(
        &self,
        string: S,
        model: &DrillStringModel,
    ) -> Result<Drill<S>, ModelError> {
        self.controller
            .validate()
            .map_err(|e| e.within("controller"))?;
        Drill::on_string(
            string,
            model,
            self.circuits.params.clone(),
            self.percussion.clone(),
            self.rock.clone(),
            self.rock_profile.clone(),
            &self.drilling,
        )?
        .with_sensors(self.controller.sensors.clone())
    }

    /// The built-in controller of `[controller]` (`None` for `kind = "none"`), sampling the
    /// `[drilling.commands]` schedules where it is open loop.
    pub fn controller(&self) -> Result<Option<Box<dyn Controller + Send>>, ModelError> {
        self.controller
            .build(&self.drilling.commands)
            .map_err(|e| e.within("controller"))
    }

    /// The coupled run of the scenario from its initial state, with its built-in controller
    /// (or `user`'s controller in its place), recording into `rec`: the one call behind
    /// `tophammer run`. Returns the summary and the final state.
    pub fn run(
        &self,
        rec: &mut Recorder,
        user: Option<&mut dyn Controller>,
        stop: Option<&StopFlag>,
        progress: impl FnMut(f64),
    ) -> Result<(DrillSummary, DrillState), SimError> {
        self.run_on(&self.drill()?, rec, user, stop, progress)
    }

    /// [`Scenario::run`] on `drill`, built from this scenario ([`Scenario::drill`]).
    pub fn run_on<S: StringModel>(
        &self,
        drill: &Drill<S>,
        rec: &mut Recorder,
        user: Option<&mut dyn Controller>,
        stop: Option<&StopFlag>,
        progress: impl FnMut(f64),
    ) -> Result<(DrillSummary, StateOf<S, crate::rock::RockContact>), SimError> {
        let mut state = drill.initial_state()?;
        let mut builtin = self.controller()?;
        let ctrl: Option<&mut dyn Controller> = match user {
            Some(c) => Some(c),
            None => builtin.as_deref_mut().map(|c| c as &mut dyn Controller),
        };
        let plan = &self.drilling;
        let sum = match ctrl {
            Some(c) => drill.run_with_controller(&mut state, plan, rec, stop, progress, c)?,
            None => drill.run(&mut state, plan, rec, stop, progress)?,
        };
        Ok((sum, state))
    }

    /// The fully resolved scenario as TOML: every key (defaults included), after the `--set`
    /// overrides, with CSV inputs inlined, so that it reads back as this scenario from
    /// anywhere (`tests/scenario_resolved.rs`) and a results folder carrying it can be
    /// reproduced from it alone.
    pub fn resolved_toml(&self) -> String {
        toml::to_string_pretty(&self.resolved_doc()).expect("a TOML table serialises")
    }

    /// The resolved scenario that a results folder of `command` carries (`scenario.toml`):
    /// [`Scenario::resolved_toml`] cut to the keys the command reads
    /// ([`crate::scenario_use::retain_read`]), with `scenario.name` set to `name`, the name its
    /// console line and plot titles show (so that a run of the file titles its plots the
    /// same), under a comment that says which version wrote it and how to rerun it.
    pub fn resolved_toml_for(&self, command: ScenarioUse, name: &str) -> String {
        let mut doc = self.resolved_doc();
        crate::scenario_use::retain_read(&mut doc, self, command);
        if let Some(t) = doc.get_mut("scenario").and_then(toml::Value::as_table_mut) {
            if !name.is_empty() {
                t.insert("name".into(), toml::Value::String(name.to_string()));
            }
        }
        let cmd = command.name();
        format!(
            "# The scenario of this results folder, resolved by tophammer {}: every key that\n\
             # `tophammer {cmd}` reads, defaults and overrides included, CSV inputs inlined.\n\
             # `tophammer {cmd} scenario.toml --out OTHER_FOLDER` (with the command's other\n\
             # arguments as before) writes the same files again.\n\n{}",
            env!("CARGO_PKG_VERSION"),
            toml::to_string_pretty(&doc).expect("a TOML table serialises")
        )
    }

    /// Every key of the scenario as a TOML table (see [`Scenario::resolved_toml`]).
    fn resolved_doc(&self) -> toml::Table {
        let mut doc = toml::Table::try_from(self).expect("a scenario serialises to TOML");
        // a boundary value a layer gives is not also written for the string: the scenario
        // could not give both (it would be refused), so the string's is its default
        for (_, key) in boundary_declared_twice(&doc) {
            let leaf = key.rsplit('.').next().unwrap_or(&key).to_string();
            if let Some(b) = doc
                .get_mut("drill_string")
                .and_then(|d| d.get_mut("boundary"))
                .and_then(toml::Value::as_table_mut)
            {
                b.remove(&leaf);
            }
        }
        doc
    }

    /// The scenario's name, or the file stem.
    pub fn display_name(&self, path: &Path) -> String {
        if self.scenario.name.is_empty() {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default()
        } else {
            self.scenario.name.clone()
        }
    }
}

/// The keys of the bit-rock boundary that `doc` gives both in a rock layer and in
/// `[drill_string.boundary]` (a layer's value would silently override the string's):
/// `(rock_profile.layers[i].KEY, drill_string.boundary.KEY)` pairs.
fn boundary_declared_twice(doc: &toml::Table) -> Vec<(String, String)> {
    let table = |t: &toml::Table, k: &str| t.get(k).and_then(toml::Value::as_table).cloned();
    let Some(string) = table(doc, "drill_string").and_then(|d| table(&d, "boundary")) else {
        return Vec::new();
    };
    let layers = table(doc, "rock_profile")
        .and_then(|r| r.get("layers").and_then(toml::Value::as_array).cloned())
        .unwrap_or_default();
    let mut out = Vec::new();
    for (i, layer) in layers.iter().enumerate() {
        let Some(layer) = layer.as_table() else {
            continue;
        };
        for k in string.keys().filter(|k| layer.contains_key(k.as_str())) {
            out.push((
                format!("rock_profile.layers[{i}].{k}"),
                format!("drill_string.boundary.{k}"),
            ));
        }
    }
    out
}

/// Keys whose default is `None` (absent from the serialized defaults) but which are valid.
const OPTIONAL_KEYS: [&str; 7] = [
    "k_axial_n_per_m",
    "d_axial_n_s_per_m",
    "area_moment_m4",
    "k_lateral_n_per_m",
    "d_lateral_n_s_per_m",
    "k_roll_n_m_per_rad",
    "d_roll_n_m_s_per_rad",
];

/// A table that is one value (a `Signal`, a percussion `Table`, a pulse shape), not a section.
pub(crate) fn is_value_table(t: &toml::Table) -> bool {
    t.contains_key("shape")
        || (!t.is_empty()
            && t.keys().all(|k| {
                matches!(
                    k.as_str(),
                    "constant" | "steps" | "series" | "csv_file" | "rows"
                )
            }))
}

/// Every key of `doc` that the scenario does not have, as dotted paths (array elements as
/// `[i]`), found by walking `doc` against the serialized default scenario.
pub fn unknown_keys(doc: &toml::Table) -> Vec<String> {
    fn walk(doc: &toml::Table, schema: &toml::Table, prefix: &str, out: &mut Vec<String>) {
        for (k, v) in doc {
            let key = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match schema.get(k) {
                None if !OPTIONAL_KEYS.contains(&k.as_str()) => out.push(key),
                Some(toml::Value::Table(st)) if !is_value_table(st) => {
                    if let toml::Value::Table(dt) = v {
                        walk(dt, st, &key, out);
                    }
                }
                Some(toml::Value::Array(sa)) => {
                    if let (toml::Value::Array(da), Some(toml::Value::Table(s0))) = (v, sa.first())
                    {
                        for (i, e) in da.iter().enumerate() {
                            if let toml::Value::Table(et) = e {
                                walk(et, s0, &format!("{key}[{i}]"), out);
                            }
                        }
                    }
                }
                _ => {}
            }
        }
    }
    // the optional sections whose default is none, with their keys
    let mut with_optional = Scenario::default();
    with_optional.impact.piston = Some(Default::default());
    with_optional.percussion.piston = Some(Default::default());
    let schema = match toml::Value::try_from(with_optional) {
        Ok(toml::Value::Table(t)) => t,
        _ => return Vec::new(),
    };
    let mut out = Vec::new();
    walk(doc, &schema, "", &mut out);
    out
}

pub use crate::files::resolve_path;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_set_nested_keys_with_typed_values() {
        let mut doc: toml::Table = toml::from_str("[drill_string]\ntime_step_s = 1e-6\n").unwrap();
        apply_override(&mut doc, "drill_string.time_step_s=5e-7").unwrap();
        apply_override(&mut doc, "drill_string.modes.selection=lowest").unwrap();
        apply_override(&mut doc, "drill_string.gauge_positions_m=[1.0, 2.0]").unwrap();
        let sc: Scenario = toml::Value::Table(doc).try_into().unwrap();
        assert_eq!(sc.drill_string.time_step_s, 5e-7);
        assert_eq!(
            sc.drill_string.modes.selection,
            crate::drill_string::ModeSelection::Lowest
        );
        assert_eq!(sc.drill_string.gauge_positions_m, vec![1.0, 2.0]);
        let mut doc: toml::Table =
            toml::from_str("[[rock_profile.layers]]\nfrom_m = 0.0\nto_m = 1.0\nk_axial_n_per_m = 3e8\nd_axial_n_s_per_m = 4.6e6\n").unwrap();
        apply_override(&mut doc, "rock_profile.layers[0].d_axial_n_s_per_m=5e6").unwrap();
        let sc: Scenario = toml::Value::Table(doc.clone()).try_into().unwrap();
        assert_eq!(sc.rock_profile.layers[0].d_axial_n_s_per_m, Some(5e6));
        let e = apply_override(&mut doc, "rock_profile.layers[3].to_m=2").unwrap_err();
        assert!(e.to_string().contains("indices 0..1"), "{e}");
    }

    #[test]
    fn every_unknown_key_of_a_file_is_reported_at_once() {
        let text = "[drill_string]\nrod_lenght_m = 3.0\n[drill_string.rod]\nlength_m = 3.1\nare_m2 = 1e-3\n[[rock_profile.layers]]\nfrom_m = 0.0\nto_m = 1.0\nk_axial_n_per_m = 3e8\nd_axial_n_s_per_m = 4.6e6\nhardness = 2\n[bogus]\nx = 1\n";
        let e = Scenario::from_toml_str(text, Path::new("s.toml"), &[]).unwrap_err();
        let msg = e.to_string();
        for (key, line) in [
            ("drill_string.rod_lenght_m", "line 2"),
            ("drill_string.rod.are_m2", "line 5"),
            ("rock_profile.layers[0].hardness", "line 11"),
            ("bogus", "line 12"),
        ] {
            assert!(
                msg.contains(&format!("unknown key `{key}`")),
                "{key} missing from: {msg}"
            );
            assert!(msg.contains(line), "{key}: {line} missing from: {msg}");
        }
        // valid files, with optional keys, signals in every form and a pulse, pass this check
        let ok = "[drill_string.rod]\narea_moment_m4 = 6e-7\n[drilling.commands]\nfeed_valve = { steps = [[0.0, 0.0], [0.1, 1.0]] }\n[impact]\npulse = { shape = \"table\", points = [[0.0, 0.0], [1e-4, 1e5], [2e-4, 0.0]] }\n";
        let doc: toml::Table = toml::from_str(ok).unwrap();
        assert!(unknown_keys(&doc).is_empty(), "{:?}", unknown_keys(&doc));
    }

    #[test]
    fn a_required_key_removed_for_its_type_is_not_also_missing() {
        #[derive(Debug, Deserialize)]
        #[allow(dead_code)]
        struct Inner {
            x: f64,
            y: f64,
        }
        #[derive(Debug, Deserialize)]
        #[allow(dead_code)]
        struct Doc {
            a: Inner,
            b: Inner,
        }
        let text = "[a]\nx = \"s\"\ny = 1.0\n[b]\nx = 1.0\ny = [2.0]\n";
        let loc = KeyLocator::new(text, &[]);
        let e = deserialize_all::<Doc>(text, Path::new("r.toml"), &loc).unwrap_err();
        let ConfigError::Many(list) = &e else {
            panic!("expected two errors, got {e}");
        };
        assert_eq!(list.len(), 2, "{e}");
        let msg = e.to_string();
        assert!(msg.contains("line 2: key `a.x` = \"s\""), "{msg}");
        assert!(msg.contains("line 6: key `b.y` = [2.0]"), "{msg}");
        assert!(!msg.contains("missing field"), "{msg}");
    }

    #[test]
    fn bad_overrides_are_refused_with_the_reason() {
        let mut doc = toml::Table::new();
        let e = apply_override(&mut doc, "no_equals_sign").unwrap_err();
        assert!(e.to_string().contains("expected key=value"), "{e}");
        let e = Scenario::from_toml_str(
            "",
            Path::new("x.toml"),
            &["drill_string.no_such_key=1".to_string()],
        )
        .unwrap_err();
        assert!(e.to_string().contains("no_such_key"), "{e}");
    }

    #[test]
    fn unknown_keys_in_the_file_name_the_line() {
        let e = Scenario::from_toml_str(
            "[drill_string]\nrod_lenght_m = 3.0\n",
            Path::new("s.toml"),
            &[],
        )
        .unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("s.toml") && msg.contains("rod_lenght_m") && msg.contains("line 2"),
            "{msg}"
        );
    }

    #[test]
    fn out_of_range_values_name_key_value_and_range() {
        let e = Scenario::from_toml_str(
            "[drill_string.rod]\nlength_m = -3.1\narea_m2 = 17e-4\nn_elements = 90\nyoungs_modulus_pa = 210e9\nshear_modulus_pa = 79.3e9\npolar_moment_m4 = 1.2791e-6\ndensity_kg_per_m3 = 7850\n",
            Path::new("s.toml"),
            &[],
        )
        .unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("drill_string.rod.length_m")
                && msg.contains("-3.1")
                && msg.contains("> 0"),
            "{msg}"
        );
    }
}
