//! The one exception of the package, `tophammer.ScenarioError(ValueError)`, with attributes
//! `key`, `value` and `allowed` (each `None` where the error has none) and `errors` (every
//! problem as a `(key, value, allowed)` tuple, several when the library reports them
//! together). The message is the library's, the same text the command line prints.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use tophammer::{ConfigError, ModelError, SimError};

pyo3::create_exception!(
    _core,
    ScenarioError,
    PyValueError,
    "A scenario, a command or a state the simulator refuses: `key`, `value`, `allowed`."
);

/// One problem: the key (dotted scenario key, command channel or quantity), the value given
/// and what is allowed, each absent where the error has none.
pub type Problem = (Option<String>, Option<String>, Option<String>);

/// The library's errors as the problems they list.
pub trait Problems: std::fmt::Display {
    /// Every single problem.
    fn problems(&self) -> Vec<Problem>;
}

fn some(s: impl ToString) -> Option<String> {
    Some(s.to_string())
}

impl Problems for ConfigError {
    fn problems(&self) -> Vec<Problem> {
        match self {
            ConfigError::OutOfRange {
                key,
                value,
                allowed,
                ..
            } => vec![(some(key), some(value), some(allowed))],
            ConfigError::WrongType {
                key,
                value,
                message,
                ..
            } => vec![(some(key), some(value), some(message))],
            ConfigError::BadOverride { text, reason } => {
                let (k, v) = text.split_once('=').unwrap_or((text, ""));
                vec![(some(k.trim()), some(v.trim()), some(reason))]
            }
            ConfigError::Many(list) => list.iter().flat_map(Problems::problems).collect(),
            ConfigError::Io { path, .. } => vec![(None, some(path.display()), None)],
            ConfigError::Parse { message, .. } => vec![(None, None, some(message))],
        }
    }
}

impl Problems for ModelError {
    fn problems(&self) -> Vec<Problem> {
        match self {
            ModelError::ParamOutOfRange {
                name,
                value,
                allowed,
            } => vec![(some(name), some(value), some(allowed))],
            ModelError::Numerical { what, detail } => vec![(some(what), None, some(detail))],
            ModelError::Many(list) => list.iter().flat_map(Problems::problems).collect(),
        }
    }
}

impl Problems for SimError {
    fn problems(&self) -> Vec<Problem> {
        match self {
            SimError::NonFinite {
                subsystem,
                quantity,
                value,
                ..
            } => vec![(
                some(format!("{subsystem}.{quantity}")),
                some(value),
                some("must be finite"),
            )],
            SimError::Runaway {
                subsystem,
                quantity,
                value,
                limit,
                ..
            } => vec![(
                some(format!("{subsystem}.{quantity}")),
                some(value),
                some(format!("within {limit}")),
            )],
            SimError::Model(e) => e.problems(),
            SimError::Output { path, .. } => vec![(None, some(path.display()), None)],
            SimError::Solver { subsystem, .. } => vec![(some(subsystem), None, None)],
            SimError::State(_) => vec![(some("state"), None, None)],
        }
    }
}

/// `ScenarioError` with the message `message` and the problems `list` (the first one's
/// `key`, `value`, `allowed` as attributes).
pub fn scenario_error(message: &str, list: Vec<Problem>) -> PyErr {
    Python::attach(|py| {
        let err = ScenarioError::new_err(message.to_string());
        let first = list.first().cloned().unwrap_or((None, None, None));
        let v = err.value(py);
        let set = || -> PyResult<()> {
            v.setattr("key", first.0)?;
            v.setattr("value", first.1)?;
            v.setattr("allowed", first.2)?;
            v.setattr("errors", list)?;
            Ok(())
        };
        match set() {
            Ok(()) => err,
            Err(e) => e,
        }
    })
}

/// The library error `e` as `ScenarioError`.
pub fn to_py(e: impl Problems) -> PyErr {
    scenario_error(&e.to_string(), e.problems())
}

/// `ScenarioError` for one refused value of `key`.
pub fn refused(key: &str, value: impl ToString, allowed: &str) -> PyErr {
    let value = value.to_string();
    scenario_error(
        &format!("`{key}` = {value}: {allowed}"),
        vec![(some(key), Some(value), some(allowed))],
    )
}
