//! Which keys of a scenario each command reads, and so which keys a scenario gives that the
//! chosen command ignores ("no override without effect": the CLI warns of them, `validate`
//! lists them, `--strict` refuses them).
//!
//! A key is read by a command when it lies in a section the command reads
//! ([`ScenarioUse::sections`]); of `[controller]`, only the chosen law's parameters are read
//! (`controller.feed_pressure`, `controller.anti_jamming`, `controller.stress_wave`: the
//! others are not, whatever the command).

use crate::control::ControllerKind;
use crate::error::ConfigError;
use crate::scenario::{apply_override, Scenario};

/// A use of a scenario: a command of the CLI (the Python package's `run` is [`Self::Run`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScenarioUse {
    /// `tophammer run` and `sweep`: the coupled drill.
    Run,
    /// `tophammer impact`: one blow on the string alone.
    Impact,
    /// `tophammer circuits`: the hydraulic circuits alone.
    Circuits,
    /// `tophammer modes`: the string's natural frequencies.
    Modes,
    /// `tophammer estimate`: the boundary estimator on a measured strain (the string's
    /// geometry and material).
    Estimate,
}

impl ScenarioUse {
    /// The command's name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Run => "run",
            Self::Impact => "impact",
            Self::Circuits => "circuits",
            Self::Modes => "modes",
            Self::Estimate => "estimate",
        }
    }

    /// The sections (dotted key prefixes) the command reads.
    pub fn sections(self) -> &'static [&'static str] {
        match self {
            Self::Run => &[
                "scenario",
                "drill_string",
                "circuits.params",
                "percussion",
                "rock",
                "rock_profile",
                "drilling",
                "controller",
                "output",
            ],
            Self::Impact => &["scenario", "drill_string", "impact", "output"],
            Self::Circuits => &["scenario", "circuits", "output"],
            Self::Modes => &["scenario", "drill_string"],
            Self::Estimate => &["scenario", "drill_string", "output"],
        }
    }
}

/// Whether `key` is `section` or lies inside it (`section.x`, `section[i]`).
fn within(key: &str, section: &str) -> bool {
    key.strip_prefix(section)
        .is_some_and(|rest| rest.is_empty() || rest.starts_with('.') || rest.starts_with('['))
}

/// The keys a scenario text and its `--set` overrides give, as dotted paths in sorted order
/// (array elements as `[i]`; a value table such as a signal `{ steps = ... }` is one key).
pub fn given_keys(text: &str, overrides: &[String]) -> Result<Vec<String>, ConfigError> {
    let mut doc: toml::Table = toml::from_str(text).map_err(|e| ConfigError::Parse {
        path: "scenario".into(),
        message: e.to_string(),
    })?;
    for o in overrides {
        apply_override(&mut doc, o)?;
    }
    fn walk(t: &toml::Table, prefix: &str, out: &mut Vec<String>) {
        for (k, v) in t {
            let key = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match v {
                toml::Value::Table(st) if !crate::scenario::is_value_table(st) => {
                    walk(st, &key, out)
                }
                toml::Value::Array(a) if a.iter().all(toml::Value::is_table) && !a.is_empty() => {
                    for (i, e) in a.iter().enumerate() {
                        if let toml::Value::Table(et) = e {
                            walk(et, &format!("{key}[{i}]"), out);
                        }
                    }
                }
                _ => out.push(key),
            }
        }
    }
    let mut out = Vec::new();
    walk(&doc, "", &mut out);
    Ok(out)
}

/// The parameter sections of the controller laws that `sc` does not choose (read by no
/// command).
fn other_laws(sc: &Scenario) -> Vec<&'static str> {
    let chosen = match sc.controller.kind {
        ControllerKind::FeedPressure => Some("controller.feed_pressure"),
        ControllerKind::AntiJamming => Some("controller.anti_jamming"),
        ControllerKind::StressWave => Some("controller.stress_wave"),
        ControllerKind::None | ControllerKind::OpenLoop => None,
    };
    [
        "controller.feed_pressure",
        "controller.anti_jamming",
        "controller.stress_wave",
    ]
    .into_iter()
    .filter(|s| Some(*s) != chosen)
    .collect()
}

/// Of `keys` (given by the scenario `sc`'s file and overrides, [`given_keys`]), those that
/// `command` does not read.
pub fn unread_keys(sc: &Scenario, command: ScenarioUse, keys: &[String]) -> Vec<String> {
    let other = other_laws(sc);
    keys.iter()
        .filter(|k| {
            let read = command.sections().iter().any(|s| within(k, s));
            !read || other.iter().any(|s| within(k, s))
        })
        .cloned()
        .collect()
}

/// `doc`, a scenario `sc` as a TOML table, cut to the keys `command` reads: the sections it
/// does not read and the parameters of the controller laws not chosen are removed (what
/// [`unread_keys`] would warn of), so that the text gives no key without effect.
pub fn retain_read(doc: &mut toml::Table, sc: &Scenario, command: ScenarioUse) {
    fn prune(t: &mut toml::Table, prefix: &str, sections: &[&str], other: &[&str]) {
        let keys: Vec<String> = t.keys().cloned().collect();
        for k in keys {
            let path = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            let excluded = other.iter().any(|s| within(&path, s));
            let holds_excluded = other.iter().any(|s| within(s, &path));
            let read = sections.iter().any(|s| within(&path, s));
            let holds_read = sections.iter().any(|s| within(s, &path));
            if read && !excluded && !holds_excluded {
                continue;
            }
            match t.get_mut(&k) {
                Some(toml::Value::Table(sub)) if !excluded && (holds_read || read) => {
                    prune(sub, &path, sections, other)
                }
                _ => {
                    t.remove(&k);
                }
            }
        }
    }
    prune(doc, "", command.sections(), &other_laws(sc));
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unread(text: &str, sets: &[&str], command: ScenarioUse) -> Vec<String> {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let sc = Scenario::from_toml_str(text, "s.toml".as_ref(), &sets).unwrap();
        unread_keys(&sc, command, &given_keys(text, &sets).unwrap())
    }

    #[test]
    fn keys_outside_the_commands_sections_are_unread() {
        let text = "[impact]\nduration_s = 1e-3\n[drilling]\nduration_s = 0.5\n\
                    [circuits.commands]\nfeed_valve = { steps = [[0.0, 0.0], [0.1, 1.0]] }\n";
        assert_eq!(
            unread(text, &["drill_string.rod.length_m=3.0"], ScenarioUse::Run),
            ["circuits.commands.feed_valve", "impact.duration_s"]
        );
        assert_eq!(
            unread(text, &[], ScenarioUse::Impact),
            ["circuits.commands.feed_valve", "drilling.duration_s"]
        );
        assert_eq!(
            unread(text, &[], ScenarioUse::Circuits),
            ["drilling.duration_s", "impact.duration_s"]
        );
        // a signal table is one key; array elements are indexed
        let layers = "[[rock_profile.layers]]\nfrom_m = 0.0\nto_m = 1.0\n";
        assert_eq!(
            unread(layers, &[], ScenarioUse::Impact),
            [
                "rock_profile.layers[0].from_m",
                "rock_profile.layers[0].to_m"
            ]
        );
    }

    #[test]
    fn a_folders_scenario_gives_only_keys_its_command_reads() {
        let sets: Vec<String> = [
            "controller.kind=\"anti_jamming\"",
            "controller.stress_wave.feed_setpoint_max_pa=1.7e7",
            "impact.duration_s=1e-3",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let sc = Scenario::from_toml_str("", "s.toml".as_ref(), &sets).unwrap();
        for command in [
            ScenarioUse::Run,
            ScenarioUse::Impact,
            ScenarioUse::Circuits,
            ScenarioUse::Modes,
            ScenarioUse::Estimate,
        ] {
            let text = sc.resolved_toml_for(command, "named");
            let back = Scenario::from_toml_str(&text, "s.toml".as_ref(), &[]).unwrap();
            let keys = given_keys(&text, &[]).unwrap();
            let unread = unread_keys(&back, command, &keys);
            assert!(unread.is_empty(), "{}: {unread:?}", command.name());
            assert_eq!(back.scenario.name, "named", "{}", command.name());
            // what the command reads is all there: the sections it reads are unchanged
            let read = |sc: &Scenario| {
                let mut d = toml::Table::try_from(sc).unwrap();
                retain_read(&mut d, sc, command);
                d.remove("scenario");
                d
            };
            assert_eq!(read(&back), read(&sc), "{}", command.name());
        }
        let run = sc.resolved_toml_for(ScenarioUse::Run, "");
        assert!(run.contains("[controller.anti_jamming]"), "{run}");
        assert!(!run.contains("stress_wave"), "{run}");
        assert!(run.contains("[circuits.params.feed]"), "{run}");
        assert!(!run.contains("[circuits.commands"), "{run}");
        assert!(!run.contains("[impact]"), "{run}");
    }

    #[test]
    fn only_the_chosen_controller_laws_parameters_are_read() {
        let sets = [
            "controller.kind=\"anti_jamming\"",
            "controller.stress_wave.feed_setpoint_max_pa=1.7e7",
        ];
        let u = unread("", &sets, ScenarioUse::Run);
        assert_eq!(u, ["controller.stress_wave.feed_setpoint_max_pa"], "{u:?}");
        let u = unread("", &sets[1..], ScenarioUse::Run);
        assert_eq!(
            u,
            ["controller.stress_wave.feed_setpoint_max_pa"],
            "kind none: {u:?}"
        );
        let u = unread(
            "",
            &["controller.kind=\"stress_wave\"", sets[1]],
            ScenarioUse::Run,
        );
        assert!(u.is_empty(), "{u:?}");
    }
}
