//! `tophammer sweep`: one coupled run per combination of varied keys, in parallel, each in its
//! own results folder, every summary in `sweep.csv`.

use std::path::Path;

use anyhow::{Context, Result};

use tophammer::drill_string::{StringModel, StringModelKind, WaveString};
use tophammer::record::{is_results_folder, remove_results};
use tophammer::run_folder::overridden_name;
use tophammer::scenario::Scenario;
use tophammer::scenario_use::ScenarioUse;
use tophammer::simulator::Drill;
use tophammer::sweep::plot::{is_sweep_plot, plot_sweep};
use tophammer::sweep::{
    combinations, overrides, run_name, split_values, write_table, Axes, Counts, Outcome, TABLE,
};
use tophammer::ConfigError;

use crate::{build_drill, interrupt, load, warnings, ScenarioArgs};

/// The overrides of combination `combo`: the `--set` ones, then its varied values.
fn run_set(a: &ScenarioArgs, axes: &Axes, combo: &[String]) -> Vec<String> {
    let mut set = a.set.clone();
    set.extend(overrides(axes, combo));
    set
}

/// Parses every `--vary KEY=V1,V2,...`; all problems are reported together.
fn parse_axes(vary: &[String]) -> Result<Axes> {
    let mut axes: Axes = Vec::new();
    let mut errors = Vec::new();
    for v in vary {
        let Some((k, vals)) = v.split_once('=') else {
            errors.push(format!("--vary {v}: expected KEY=V1,V2,..."));
            continue;
        };
        let k = k.trim().to_string();
        let vals = split_values(vals);
        if axes.iter().any(|(a, _)| *a == k) {
            errors.push(format!(
                "--vary {v}: `{k}` is varied twice; give all its values in one --vary"
            ));
        } else if vals.iter().any(String::is_empty) {
            errors.push(format!("--vary {v}: an empty value"));
        } else {
            axes.push((k, vals));
        }
    }
    anyhow::ensure!(errors.is_empty(), "{}", errors.join("\n"));
    Ok(axes)
}

/// `e` with the overrides of `--vary` (keys `varied`) named as such instead of `--set`.
fn name_vary(e: ConfigError, varied: &str) -> ConfigError {
    let from_vary = |key: &str| {
        key == varied
            || key
                .strip_prefix(varied)
                .is_some_and(|r| r.starts_with(['.', '[']))
    };
    match e {
        ConfigError::OutOfRange {
            path,
            place,
            key,
            value,
            allowed,
        } if place == "--set" && from_vary(&key) => ConfigError::OutOfRange {
            path,
            place: "--vary".into(),
            key,
            value,
            allowed,
        },
        ConfigError::WrongType {
            path,
            place,
            key,
            value,
            message,
        } if place == "--set" && from_vary(&key) => ConfigError::WrongType {
            path,
            place: "--vary".into(),
            key,
            value,
            message,
        },
        ConfigError::BadOverride { text, reason }
            if text
                .split_once('=')
                .is_some_and(|(k, _)| from_vary(k.trim())) =>
        {
            ConfigError::Parse {
                path: "--vary".into(),
                message: format!("{text}: {reason}"),
            }
        }
        ConfigError::Many(list) => {
            ConfigError::Many(list.into_iter().map(|e| name_vary(e, varied)).collect())
        }
        other => other,
    }
}

/// Loads the scenario with every single varied value (cheap: no model is built), so that every
/// bad value is reported at once, named `--vary`.
fn check_values(a: &ScenarioArgs, axes: &Axes) -> Result<()> {
    let mut errors = Vec::new();
    for (k, vals) in axes {
        for v in vals {
            let mut set = a.set.clone();
            set.push(format!("{k}={v}"));
            if let Err(e) = Scenario::load(&a.scenario, &set) {
                errors.push(name_vary(e, k).to_string());
            }
        }
    }
    anyhow::ensure!(errors.is_empty(), "{}", errors.join("\n"));
    Ok(())
}

/// The number of parallel runs: `jobs` (default: the cores) bounded by the number of runs.
fn job_count(jobs: Option<usize>, runs: usize) -> Result<usize> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let asked = jobs.unwrap_or(cores);
    anyhow::ensure!(asked >= 1, "--jobs 0: at least one run at a time");
    if asked > runs {
        if jobs.is_some() {
            eprintln!("--jobs {asked}: {runs} runs, so {runs} at a time");
        }
        return Ok(runs);
    }
    Ok(asked)
}

/// What is in the sweep folder `out` that a new sweep replaces (with `overwrite`), or why it
/// cannot be used. Only a folder holding nothing but `sweep.csv`, the sweep's plots and
/// `run_NNNN` results folders is replaced, and only their files are removed ([`clear_folder`]). Checked before the runs
/// are built, so that a refused folder costs nothing.
fn check_folder(out: &Path, overwrite: bool) -> Result<Vec<std::path::PathBuf>> {
    if out.exists() && !out.is_dir() {
        anyhow::bail!(
            "--out {}: exists and is not a folder; choose another sweep folder",
            out.display()
        );
    }
    let entries: Vec<_> = match std::fs::read_dir(out) {
        Ok(d) => d.collect::<std::io::Result<_>>()?,
        Err(_) => Vec::new(),
    };
    if entries.is_empty() {
        return Ok(Vec::new());
    }
    anyhow::ensure!(
        overwrite,
        "--out {}: the folder exists and is not empty; pass --overwrite to replace an earlier sweep",
        out.display()
    );
    let is_run = |name: &str| {
        name.strip_prefix("run_")
            .is_some_and(|n| n.len() == 4 && n.bytes().all(|b| b.is_ascii_digit()))
    };
    let foreign: Vec<String> = entries
        .iter()
        .map(|e| (e.file_name().to_string_lossy().into_owned(), e.path()))
        .filter(|(n, p)| !(n == TABLE || is_sweep_plot(n) || (is_run(n) && is_results_folder(p))))
        .map(|(n, _)| n)
        .collect();
    anyhow::ensure!(
        foreign.is_empty(),
        "--out {}: not replaced even with --overwrite: it is not a sweep folder (it holds {}, which no sweep wrote there); choose another folder",
        out.display(),
        foreign.join(", ")
    );
    Ok(entries.iter().map(|e| e.path()).collect())
}

/// Removes the `entries` of an earlier sweep found by [`check_folder`] and creates `out`.
fn clear_folder(out: &Path, entries: &[std::path::PathBuf]) -> Result<()> {
    for e in entries {
        if e.is_dir() {
            remove_results(e)?;
            std::fs::remove_dir(e).with_context(|| format!("removing {}", e.display()))?;
        } else {
            std::fs::remove_file(e).with_context(|| format!("removing {}", e.display()))?;
        }
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    Ok(())
}

/// A combination's drill on the string model its `drill_string.model` selects.
enum AnyDrill {
    FeModal(Drill),
    Wave(Drill<WaveString>),
}

/// The drill of `sc` on its string model.
fn any_drill(a: &ScenarioArgs, sc: &Scenario) -> Result<AnyDrill> {
    Ok(match sc.drill_string.model {
        StringModelKind::FeModal => AnyDrill::FeModal(build_drill(a, sc)?),
        StringModelKind::Wave => AnyDrill::Wave(
            sc.wave_drill()
                .with_context(|| format!("{}: building the drill", a.scenario.display()))?,
        ),
    })
}

/// Runs combination `i` into `out/run_NNNN` (no plots) on its string model.
fn run_any(out: &Path, i: usize, sc: &Scenario, drill: &AnyDrill) -> Outcome {
    match drill {
        AnyDrill::FeModal(d) => run_one(out, i, sc, d),
        AnyDrill::Wave(d) => run_one(out, i, sc, d),
    }
}

/// Runs combination `i` into `out/run_NNNN` (no plots), unless an interrupt came first.
fn run_one<S: StringModel>(out: &Path, i: usize, sc: &Scenario, drill: &Drill<S>) -> Outcome {
    if interrupt::stop_flag().is_stop_requested() {
        return Outcome::NotStarted;
    }
    let go = || -> Result<serde_json::Value> {
        let dir = sc.create_results_dir(out.join(run_name(i)), false, ScenarioUse::Run, "")?;
        let summary = sc.run_into_folder(
            drill,
            dir,
            ("", false),
            Some(interrupt::stop_flag()),
            || crate::interrupted_by().to_string(),
            |_| {},
            |_| Ok(()),
        )?;
        Ok(serde_json::to_value(&summary)?)
    };
    match go() {
        Ok(v) => Outcome::Ran(v),
        Err(e) => Outcome::Failed(crate::error_text(&e)),
    }
}

/// Loads and builds every combination (in parallel: the eigen-decompositions are a large part
/// of a short run); all failures are reported together, each with its combination.
fn build_all(
    a: &ScenarioArgs,
    axes: &Axes,
    combos: &[Vec<String>],
    pool: &rayon::ThreadPool,
) -> Result<Vec<(Scenario, AnyDrill)>> {
    use rayon::prelude::*;
    let built: Vec<Result<(Scenario, AnyDrill)>> = pool.install(|| {
        combos
            .par_iter()
            .map(|c| {
                let sa = ScenarioArgs {
                    set: run_set(a, axes, c),
                    ..a.clone()
                };
                let sc = load(&sa)?;
                let drill = any_drill(&sa, &sc)?;
                Ok((sc, drill))
            })
            .collect()
    });
    let mut errors = Vec::new();
    let mut ok = Vec::new();
    for (i, (c, r)) in combos.iter().zip(built).enumerate() {
        match r {
            Ok(x) => ok.push(x),
            Err(e) => {
                errors.push(format!(
                    "{} (--vary {}): {e:#}",
                    run_name(i),
                    overrides(axes, c).join(" ")
                ));
            }
        }
    }
    anyhow::ensure!(errors.is_empty(), "{}", errors.join("\n"));
    Ok(ok)
}

/// `tophammer sweep`.
pub fn sweep(
    a: &ScenarioArgs,
    out: &Path,
    overwrite: bool,
    vary: &[String],
    jobs: Option<usize>,
) -> Result<()> {
    use rayon::prelude::*;
    let axes = parse_axes(vary)?;
    let earlier = check_folder(out, overwrite)?;
    check_values(a, &axes)?;
    let combos = combinations(&axes);
    let sets: Vec<Vec<String>> = combos.iter().map(|c| run_set(a, &axes, c)).collect();
    warnings::check_runs(&a.scenario, &sets, ("sweep", ScenarioUse::Run), a.strict)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(job_count(jobs, combos.len())?)
        .build()?;
    let scenarios = build_all(a, &axes, &combos, &pool)?;
    interrupt::stoppable();
    clear_folder(out, &earlier)?;
    let results: Vec<Outcome> = pool.install(|| {
        scenarios
            .par_iter()
            .enumerate()
            .map(|(i, (sc, drill))| run_any(out, i, sc, drill))
            .collect()
    });
    let counts = write_sweep_table(out, &axes, &combos, &results)
        .with_context(|| format!("writing {}", out.join(TABLE).display()))?;
    let svg = scenarios.first().is_some_and(|(sc, _)| sc.output.svg);
    let name = scenarios.first().map_or(String::new(), |(sc, _)| {
        overridden_name(&sc.display_name(&a.scenario), &a.set)
    });
    plot_sweep(out, (&name, svg), &axes, &combos, &results).context("drawing the sweep's plot")?;
    report(out, combos.len(), counts)
}

/// Writes `sweep.csv` ([`write_table`]: the same table for any number of jobs).
fn write_sweep_table(
    out: &Path,
    axes: &Axes,
    combos: &[Vec<String>],
    results: &[Outcome],
) -> Result<Counts> {
    let file = std::fs::File::create(out.join(TABLE))?;
    Ok(write_table(
        std::io::BufWriter::new(file),
        axes,
        combos,
        results,
    )?)
}

/// The console line of a finished sweep, and its error when a run failed.
fn report(out: &Path, n: usize, counts: Counts) -> Result<()> {
    let Counts {
        failed,
        partial,
        not_started,
    } = counts;
    let table = out.join(TABLE);
    if let Some((_, name)) = interrupt::received() {
        outln!(
            "interrupted by {name}: {} of {n} runs complete, {partial} partial, {failed} failed, {not_started} not started; summaries in {}",
            n - partial - failed - not_started,
            table.display()
        );
        return Ok(());
    }
    outln!(
        "{n} runs ({failed} failed); summaries in {}",
        table.display()
    );
    anyhow::ensure!(failed == 0, "{failed} of {n} runs failed (see {TABLE})");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_key_varied_twice_and_every_bad_option_are_reported_together() {
        let e = parse_axes(&["a=1,2".into(), "b".into(), "a=3".into(), "c=1,,2".into()])
            .unwrap_err()
            .to_string();
        for part in [
            "--vary b: expected",
            "`a` is varied twice",
            "--vary c=1,,2: an empty",
        ] {
            assert!(e.contains(part), "missing `{part}` in: {e}");
        }
    }

    #[test]
    fn jobs_are_bounded_by_the_number_of_runs() {
        assert_eq!(job_count(Some(100_000), 3).unwrap(), 3);
        assert_eq!(job_count(Some(2), 3).unwrap(), 2);
        assert!(job_count(Some(0), 3).is_err());
    }
}
