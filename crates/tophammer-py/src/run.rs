//! Whole runs and sweeps from Python: `run` (the coupled run of `tophammer run`, its results
//! folder written by the library's own writer when asked) and the pieces of `sweep` (one run
//! per combination in process or as a Dask task, the table of `tophammer sweep`). Rust work
//! runs on a thread of its own while the calling thread waits with the GIL released and looks
//! at Python's signals: Ctrl-C raises the run's stop flag, the run ends between exchange
//! intervals, its folder is finished as `partial`, then `KeyboardInterrupt` is raised.

use std::path::{Path, PathBuf};
use std::sync::{Condvar, Mutex};
use std::time::Duration;

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyList;

use numpy::PyArray1;

use tophammer::record::{Columns, GroupLayout, Recorder, StopFlag};
use tophammer::run_folder::overridden_name;
use tophammer::scenario::Scenario;
use tophammer::scenario_use::ScenarioUse;
use tophammer::simulator::DrillSummary;
use tophammer::sweep::plot::plot_sweep;
use tophammer::sweep::{combinations, write_table, Axes, Outcome};
use tophammer::SimError;

use crate::errors::{refused, to_py};
use crate::json::json_to_py;
use crate::scenario::PyScenario;

/// What stops a run from Python, named in `status.json`'s `partial` reason.
const INTERRUPT: &str = "KeyboardInterrupt";

/// Runs `work` on its own thread while this thread waits with the GIL released, looking at
/// Python's signals every 50 ms; on a signal's exception (Ctrl-C) `stop` is raised and the
/// work is waited for. Returns the work's result and the exception to raise after it.
pub fn interruptible<T: Send>(
    py: Python<'_>,
    stop: &StopFlag,
    work: impl FnOnce() -> T + Send,
) -> PyResult<(T, Option<PyErr>)> {
    let done = (Mutex::new(false), Condvar::new());
    std::thread::scope(|s| {
        let h = s.spawn(|| {
            let r = work();
            *done.0.lock().unwrap_or_else(|e| e.into_inner()) = true;
            done.1.notify_all();
            r
        });
        let mut pending = None;
        let finished = || {
            let g = done.0.lock().unwrap_or_else(|e| e.into_inner());
            let wait = done
                .1
                .wait_timeout_while(g, Duration::from_millis(50), |d| !*d);
            wait.map_or(true, |(d, _)| *d)
        };
        while !py.detach(finished) {
            if pending.is_none() {
                if let Err(e) = py.check_signals() {
                    stop.request_stop();
                    pending = Some(e);
                }
            }
        }
        let r = py
            .detach(|| h.join())
            .map_err(|_| PyRuntimeError::new_err("the Rust run panicked"))?;
        Ok((r, pending))
    })
}

/// One recorded group: its name, period \[s\] and columns (name, unit, values), time first.
type GroupData = (String, f64, Vec<(String, String, Vec<f64>)>);

fn with_time(g: &GroupLayout) -> Vec<(String, String)> {
    let mut c = vec![("t".to_string(), "s".to_string())];
    c.extend(g.channels.iter().cloned());
    c
}

/// Every column of the results folder being finished, read from its raw files.
fn folder_columns(c: &Columns) -> Result<Vec<GroupData>, SimError> {
    let mut out = Vec::new();
    for g in c.layout() {
        let chans = with_time(&g);
        let names: Vec<&str> = chans.iter().map(|(n, _)| n.as_str()).collect();
        let mut cols: Vec<Vec<f64>> = vec![Vec::new(); chans.len()];
        c.for_each_row(&g.name, &names, |r| {
            cols.iter_mut().zip(r).for_each(|(col, &v)| col.push(v));
            Ok(())
        })?;
        let data = chans.into_iter().zip(cols).map(|((n, u), v)| (n, u, v));
        out.push((g.name.clone(), g.period_s, data.collect()));
    }
    Ok(out)
}

/// Every column of an in-memory recording.
fn memory_columns(rec: &Recorder) -> Vec<GroupData> {
    rec.layout()
        .iter()
        .map(|g| {
            let data = with_time(g).into_iter().map(|(n, u)| {
                let v = rec.column(&g.name, &n).unwrap_or_default().to_vec();
                (n, u, v)
            });
            (g.name.clone(), g.period_s, data.collect())
        })
        .collect()
}

/// The coupled run of `sc`, into the results folder `out` when given (created, or replaced
/// with `overwrite` when it is a results folder), else recorded in memory.
fn run_work(
    sc: &PyScenario,
    out: Option<&Path>,
    overwrite: bool,
    stop: &StopFlag,
) -> Result<(DrillSummary, Vec<GroupData>), SimError> {
    let s = &sc.scenario;
    let drill = s.drill()?;
    let Some(out) = out else {
        let mut rec = Recorder::in_memory();
        let (sum, _) = s.run_on(&drill, &mut rec, None, Some(stop), |_| {})?;
        return Ok((sum, memory_columns(&rec)));
    };
    let name = overridden_name(&sc.display_name(), &sc.overrides);
    let dir = s.create_results_dir(out, overwrite, ScenarioUse::Run, &name)?;
    let mut groups = Vec::new();
    let sum = s.run_into_folder(
        &drill,
        dir,
        (&name, true),
        Some(stop),
        || INTERRUPT.to_string(),
        |_| {},
        |c| {
            groups = folder_columns(c)?;
            Ok(())
        },
    )?;
    Ok((sum, groups))
}

/// The coupled run of `scenario` (`tophammer run`): returns the recorded groups, each
/// `(name, period_s, [(channel, unit, array)])` with the time `t [s]` first, and the summary.
/// With `out`, writes the results folder the command line writes (the same files, bit for
/// bit; `status.json`'s wall-clock times aside).
#[pyfunction]
#[pyo3(signature = (scenario, out=None, overwrite=false))]
pub fn run<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    out: Option<PathBuf>,
    overwrite: bool,
) -> PyResult<(Bound<'py, PyList>, Bound<'py, PyAny>)> {
    let stop = StopFlag::new();
    let (result, pending) = interruptible(py, &stop, || {
        run_work(scenario, out.as_deref(), overwrite, &stop)
    })?;
    if let Some(e) = pending {
        return Err(e);
    }
    let (sum, groups) = result.map_err(to_py)?;
    let list = PyList::empty(py);
    for (name, period, cols) in groups {
        let chans = PyList::empty(py);
        for (n, u, v) in cols {
            chans.append((n, u, PyArray1::from_vec(py, v)))?;
        }
        list.append((name, period, chans))?;
    }
    let v = serde_json::to_value(&sum).map_err(|e| refused("summary", "?", &e.to_string()))?;
    Ok((list, json_to_py(py, &v)?))
}

/// An outcome as Python sees it: `("ran", summary JSON)`, `("failed", error)` or
/// `("not_started", None)`.
type PyOutcome = (String, Option<String>);

fn to_py_outcome(o: Outcome) -> PyOutcome {
    match o {
        Outcome::Ran(v) => ("ran".into(), Some(v.to_string())),
        Outcome::Failed(e) => ("failed".into(), Some(e)),
        Outcome::NotStarted => ("not_started".into(), None),
    }
}

fn from_py_outcome((kind, text): PyOutcome) -> PyResult<Outcome> {
    Ok(match (kind.as_str(), text) {
        ("ran", Some(t)) => Outcome::Ran(
            serde_json::from_str(&t).map_err(|e| refused("outcome", &t, &e.to_string()))?,
        ),
        ("failed", Some(e)) => Outcome::Failed(e),
        ("not_started", _) => Outcome::NotStarted,
        (k, _) => return Err(refused("outcome", k, "must be ran, failed or not_started")),
    })
}

/// One run of a sweep: the scenario `text` at `path` with `overrides`, into the results
/// folder `out` (no plots, as `tophammer sweep`) or in memory; not started when `stop` is up.
fn sweep_run(
    (text, path): (&str, &Path),
    overrides: &[String],
    out: Option<&Path>,
    stop: &StopFlag,
) -> Outcome {
    if stop.is_stop_requested() {
        return Outcome::NotStarted;
    }
    let go = || -> Result<serde_json::Value, String> {
        let sc = Scenario::from_toml_str(text, path, overrides).map_err(|e| e.to_string())?;
        let drill = sc.drill().map_err(|e| e.to_string())?;
        let summary = match out {
            Some(out) => {
                let dir = sc
                    .create_results_dir(out, false, ScenarioUse::Run, "")
                    .map_err(|e| e.to_string())?;
                let run = (String::new(), false);
                sc.run_into_folder(
                    &drill,
                    dir,
                    (&run.0, run.1),
                    Some(stop),
                    || INTERRUPT.to_string(),
                    |_| {},
                    |_| Ok(()),
                )
            }
            None => sc
                .run_on(&drill, &mut Recorder::in_memory(), None, Some(stop), |_| {})
                .map(|(s, _)| s),
        }
        .map_err(|e| e.to_string())?;
        serde_json::to_value(&summary).map_err(|e| e.to_string())
    };
    match go() {
        Ok(v) => Outcome::Ran(v),
        Err(e) => Outcome::Failed(e),
    }
}

/// One run of a sweep, as a Dask task runs it on a worker (the GIL released, Ctrl-C
/// honoured): the outcome `("ran", summary JSON)` or `("failed", error)`.
#[pyfunction]
#[pyo3(signature = (text, path, overrides, out=None))]
pub fn sweep_task(
    py: Python<'_>,
    text: String,
    path: PathBuf,
    overrides: Vec<String>,
    out: Option<PathBuf>,
) -> PyResult<PyOutcome> {
    let stop = StopFlag::new();
    let (o, pending) = interruptible(py, &stop, || {
        sweep_run((&text, &path), &overrides, out.as_deref(), &stop)
    })?;
    match pending {
        Some(e) => Err(e),
        None => Ok(to_py_outcome(o)),
    }
}

/// The runs of a sweep in process, `jobs` at a time (a thread pool): one per entry of
/// `runs`, each its overrides and its results folder (or None), outcomes in order. After
/// Ctrl-C the runs under way end as partial, the rest are not started, and the outcomes are
/// returned with `True` (interrupted) as the second element.
#[pyfunction]
pub fn sweep_local(
    py: Python<'_>,
    text: String,
    path: PathBuf,
    runs: Vec<(Vec<String>, Option<PathBuf>)>,
    jobs: usize,
) -> PyResult<(Vec<PyOutcome>, bool)> {
    use rayon::prelude::*;
    if jobs == 0 {
        return Err(refused("jobs", 0, "must be >= 1"));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.min(runs.len().max(1)))
        .build()
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    let stop = StopFlag::new();
    let (outcomes, pending) = interruptible(py, &stop, || {
        pool.install(|| {
            runs.par_iter()
                .map(|(o, out)| sweep_run((&text, &path), o, out.as_deref(), &stop))
                .collect::<Vec<_>>()
        })
    })?;
    let outcomes = outcomes.into_iter().map(to_py_outcome).collect();
    Ok((outcomes, pending.is_some()))
}

/// Every combination of the varied values (`axes`: each key with its values as TOML text),
/// first key slowest: the order of `tophammer sweep`'s runs.
#[pyfunction]
pub fn sweep_combinations(axes: Axes) -> Vec<Vec<String>> {
    combinations(&axes)
}

/// The table `tophammer sweep` writes (`sweep.csv`) for `axes` and the runs' `outcomes`, in
/// combination order.
#[pyfunction]
pub fn sweep_table(axes: Axes, outcomes: Vec<PyOutcome>) -> PyResult<String> {
    let combos = combinations(&axes);
    if outcomes.len() != combos.len() {
        return Err(refused(
            "outcomes",
            outcomes.len(),
            &format!("must be one per combination ({})", combos.len()),
        ));
    }
    let results = outcomes
        .into_iter()
        .map(from_py_outcome)
        .collect::<PyResult<Vec<_>>>()?;
    let mut buf = Vec::new();
    write_table(&mut buf, &axes, &combos, &results)
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    String::from_utf8(buf).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// The plot `tophammer sweep` draws (`sweep.png`, or `sweep_<key>.png` per key; SVG beside
/// with `output.svg`) into `out` for `axes` and the runs' `outcomes` of `scenario` (its name
/// and overrides in the titles): [`tophammer::sweep::plot::plot_sweep`].
#[pyfunction]
pub fn sweep_plot(
    out: PathBuf,
    axes: Axes,
    outcomes: Vec<PyOutcome>,
    scenario: &PyScenario,
) -> PyResult<()> {
    let combos = combinations(&axes);
    let results = outcomes
        .into_iter()
        .map(from_py_outcome)
        .collect::<PyResult<Vec<_>>>()?;
    let name = overridden_name(&scenario.display_name(), &scenario.overrides);
    plot_sweep(
        &out,
        (&name, scenario.scenario.output.svg),
        &axes,
        &combos,
        &results,
    )
    .map_err(to_py)
}
