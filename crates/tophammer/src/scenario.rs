//! Scenario files: one TOML document that names every parameter of a run, with `--set`
//! overrides from the command line. Every key and its unit are listed in `docs/scenario.md`.
//!
//! Loading goes in three passes, so that errors point at the place to fix:
//! 1. the file is parsed and checked against the scenario's structure (unknown keys, wrong types:
//!    the message carries the line and column);
//! 2. `--set key=value` overrides are applied to the parsed document (the value is read as a
//!    TOML value, e.g. `1e-6`, `"lowest"`, `[1.0, 2.0]`; a bare word is taken as a string);
//! 3. physical ranges are checked, and the error names the file, the key, the value and what is
//!    allowed.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::drill_string::DrillStringParams;
use crate::error::{ConfigError, ModelError};
use crate::hydraulics::runner::CircuitScenario;
use crate::impact::ImpactParams;
use crate::percussion::PercussionParams;
use crate::record::OutputFormats;
use crate::rock::{RockModelParams, RockProfile};
use crate::simulator::DrillingParams;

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

/// Maps a model-parameter error to a configuration error that names the file and section.
pub fn locate_model_error(path: &Path, section: &str, e: ModelError) -> ConfigError {
    match e {
        ModelError::ParamOutOfRange {
            name,
            value,
            allowed,
        } => ConfigError::OutOfRange {
            path: path.to_path_buf(),
            key: format!("{section}.{name}"),
            value: value.to_string(),
            allowed,
        },
        other => ConfigError::Parse {
            path: path.to_path_buf(),
            message: other.to_string(),
        },
    }
}

impl Scenario {
    /// Parses scenario text; `path` names it in errors and anchors relative file paths.
    pub fn from_toml_str(
        text: &str,
        path: &Path,
        overrides: &[String],
    ) -> Result<Self, ConfigError> {
        let parse_err = |e: toml::de::Error| ConfigError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        };
        // Pass 1: structure, with line numbers.
        let mut sc: Scenario = toml::from_str(text).map_err(parse_err)?;
        // Pass 2: overrides on the document.
        if !overrides.is_empty() {
            let mut doc: toml::Table = toml::from_str(text).map_err(parse_err)?;
            for o in overrides {
                apply_override(&mut doc, o)?;
            }
            sc = toml::Value::Table(doc)
                .try_into()
                .map_err(|e: toml::de::Error| ConfigError::BadOverride {
                    text: overrides.join(" "),
                    reason: e.message().to_string(),
                })?;
        }
        // Pass 3: ranges and files.
        let base = path.parent().unwrap_or(Path::new("."));
        sc.resolve_files(base)?;
        sc.validate(path)?;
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
        for s in [
            &mut self.drilling.commands.feed_valve,
            &mut self.drilling.commands.feed_supply_pressure_pa,
            &mut self.drilling.commands.rotation_valve,
            &mut self.drilling.commands.rotation_supply_pressure_pa,
            &mut self.drilling.commands.percussion_flow_m3_per_s,
            &mut self.drilling.commands.percussion_pressure_pa,
        ] {
            s.resolve_file(base)?;
        }
        Ok(())
    }

    /// Checks every range; all problems are reported together.
    pub fn validate(&self, path: &Path) -> Result<(), ConfigError> {
        let mut errors = Vec::new();
        if let Err(e) = self.drill_string.validate() {
            errors.push(locate_model_error(path, "drill_string", e));
        }
        if let Err(e) = self.impact.validate() {
            errors.push(locate_model_error(path, "impact", e));
        }
        if let Err(e) = self.rock_profile.validate() {
            errors.push(locate_model_error(path, "rock_profile", e));
        }
        if let Err(e) = self.drilling.validate(self.drill_string.time_step_s) {
            errors.push(locate_model_error(path, "drilling", e));
        }
        if self.impact.sample_period_s < self.drill_string.time_step_s * (1.0 - 1e-9) {
            errors.push(ConfigError::OutOfRange {
                path: path.to_path_buf(),
                key: "impact.sample_period_s".into(),
                value: self.impact.sample_period_s.to_string(),
                allowed: format!(
                    "must be >= drill_string.time_step_s = {} s (nothing happens between steps)",
                    self.drill_string.time_step_s
                ),
            });
        }
        match errors.len() {
            0 => Ok(()),
            1 => Err(errors.pop().expect("one error")),
            _ => Err(ConfigError::Many(errors)),
        }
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

/// Resolves `p` against `base` unless it is absolute.
pub fn resolve_path(base: &Path, p: &Path) -> PathBuf {
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        base.join(p)
    }
}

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
