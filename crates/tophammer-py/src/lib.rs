//! `tophammer._core`: the Python extension of the tophammer simulator (PyO3, abi3 for
//! CPython 3.9 and newer). The package `tophammer` (python/tophammer) wraps it; every
//! physical computation is the Rust library's.
//!
//! | Python | Rust |
//! |---|---|
//! | `Scenario` | [`tophammer::scenario::Scenario`] with its text, path and `--set` overrides |
//! | `Drill`, `DrillState` | [`tophammer::simulator::Drill::advance`] on a [`tophammer::simulator::DrillState`] |
//! | `run` | [`tophammer::scenario::Scenario::run_into_folder`] or an in-memory recording |
//! | `sweep_*` | [`tophammer::sweep`]: combinations, runs, the table of `tophammer sweep` |
//! | `ScenarioError` | every [`tophammer::ConfigError`], [`tophammer::ModelError`], [`tophammer::SimError`] |

mod drill;
mod errors;
mod json;
mod run;
mod scenario;

use pyo3::prelude::*;

use tophammer::control::{ChannelDef, COMMAND_CHANNELS, MEASUREMENT_CHANNELS};
use tophammer::simulator::BlowRow;

/// A channel table as tuples `(name, unit, min, max, doc)`.
fn channels(defs: &[ChannelDef]) -> Vec<(&'static str, &'static str, f64, f64, &'static str)> {
    defs.iter()
        .map(|c| (c.name, c.unit, c.min, c.max, c.doc))
        .collect()
}

/// The text of a TOML value for an override: a string as it is, other values as TOML.
#[pyfunction]
fn toml_text(value: &Bound<'_, PyAny>) -> PyResult<String> {
    scenario::toml_text(value)
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ScenarioError", py.get_type::<errors::ScenarioError>())?;
    m.add_class::<scenario::PyScenario>()?;
    m.add_class::<drill::PyDrill>()?;
    m.add_class::<drill::PyDrillState>()?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(run::sweep_task, m)?)?;
    m.add_function(wrap_pyfunction!(run::sweep_local, m)?)?;
    m.add_function(wrap_pyfunction!(run::sweep_combinations, m)?)?;
    m.add_function(wrap_pyfunction!(run::sweep_table, m)?)?;
    m.add_function(wrap_pyfunction!(run::sweep_plot, m)?)?;
    m.add_function(wrap_pyfunction!(toml_text, m)?)?;
    m.add("COMMAND_CHANNELS", channels(COMMAND_CHANNELS))?;
    m.add("MEASUREMENT_CHANNELS", channels(MEASUREMENT_CHANNELS))?;
    m.add("BLOW_CHANNELS", BlowRow::CHANNELS.to_vec())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
