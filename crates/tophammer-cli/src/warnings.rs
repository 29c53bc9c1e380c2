//! "No override without effect": the keys a scenario file, `--set` and `--vary` give that the
//! chosen command does not read ([`tophammer::scenario_use`]) get one warning line on stderr,
//! or an error with `--strict` (before anything is written); `validate` lists them per command.

use std::path::Path;

use anyhow::Result;

use tophammer::scenario::Scenario;
use tophammer::scenario_use::{given_keys, unread_keys, ScenarioUse};

use crate::ScenarioArgs;

/// Every use a scenario can be put to, in the order `validate` lists them.
const USES: [ScenarioUse; 4] = [
    ScenarioUse::Run,
    ScenarioUse::Impact,
    ScenarioUse::Circuits,
    ScenarioUse::Modes,
];

/// Of the keys given by `path` and each override list of `runs`, those that `use_` reads in
/// none of the runs (a sweep varying `controller.kind` reads a law's parameters in some runs).
fn unread_by_all(path: &Path, runs: &[Vec<String>], use_: ScenarioUse) -> Result<Vec<String>> {
    let text = std::fs::read_to_string(path)?;
    let mut lists = Vec::new();
    for set in runs {
        let sc = Scenario::load(path, set)?;
        lists.push(unread_keys(&sc, use_, &given_keys(&text, set)?));
    }
    Ok(common(lists))
}

/// The keys in every one of `lists` (none for no list), in the order of the first.
fn common(lists: Vec<Vec<String>>) -> Vec<String> {
    lists
        .into_iter()
        .reduce(|c, l| c.into_iter().filter(|k| l.contains(k)).collect())
        .unwrap_or_default()
}

/// Warns (one line on stderr) of the keys given by `path` and the overrides of `runs` that
/// `tophammer <command>` (of use `use_`) reads in none of them, or refuses them with `strict`.
pub fn check_runs(
    path: &Path,
    runs: &[Vec<String>],
    (command, use_): (&str, ScenarioUse),
    strict: bool,
) -> Result<()> {
    let keys = unread_by_all(path, runs, use_)?;
    if keys.is_empty() {
        return Ok(());
    }
    let by = match (command, runs.iter().any(|r| !r.is_empty())) {
        ("sweep", _) => format!("{} and --set/--vary", path.display()),
        (_, true) => format!("{} and --set", path.display()),
        (_, false) => path.display().to_string(),
    };
    let what = format!(
        "`tophammer {command}` does not read {} key{} given by {by}: {}",
        keys.len(),
        if keys.len() == 1 { "" } else { "s" },
        keys.join(", ")
    );
    anyhow::ensure!(
        !strict,
        "{what}; --strict refuses them: remove them, or drop --strict"
    );
    eprintln!("warning: {what}; --strict refuses them");
    Ok(())
}

/// Loads the scenario of `a` for `tophammer <command>` and checks its keys ([`check_runs`]).
pub fn load_for(a: &ScenarioArgs, command: &str, use_: ScenarioUse) -> Result<Scenario> {
    let sc = crate::load(a)?;
    check_runs(
        &a.scenario,
        std::slice::from_ref(&a.set),
        (command, use_),
        a.strict,
    )?;
    Ok(sc)
}

/// `validate`: prints, per command, the given keys it would ignore; with `strict`, refuses
/// keys that no command reads (such as the parameters of a controller law not chosen).
pub fn list_for_validate(a: &ScenarioArgs) -> Result<()> {
    let runs = std::slice::from_ref(&a.set);
    let mut lists = Vec::new();
    for use_ in USES {
        let keys = unread_by_all(&a.scenario, runs, use_)?;
        if keys.is_empty() {
            outln!("`tophammer {}` reads every key given", use_.name());
        } else {
            outln!(
                "`tophammer {}` would ignore {}: {}",
                use_.name(),
                keys.len(),
                keys.join(", ")
            );
        }
        lists.push(keys);
    }
    let by_none = common(lists);
    anyhow::ensure!(
        !a.strict || by_none.is_empty(),
        "no command reads {}; --strict refuses them",
        by_none.join(", ")
    );
    Ok(())
}
