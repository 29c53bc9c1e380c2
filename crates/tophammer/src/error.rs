//! Typed errors of the library.
//!
//! Every variant carries the context a user needs to fix the problem: the file, the key, the
//! offending value and the allowed range (configuration), or the subsystem, quantity and simulated
//! time (numerical trouble). Programmer errors (dimension mismatches inside the library) are
//! `assert!`s, not errors.

use std::path::PathBuf;

/// A problem with user input: a scenario file, a `--set` override or a time-series file.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// A file could not be read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The TOML text could not be parsed (e.g. a key without a value) or has a key the
    /// scenario does not know. The message carries the line.
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// What the parser said, with line and column.
        message: String,
    },
    /// A value is outside its physical or numerical range.
    #[error("{path}: {}key `{key}` = {value}: {allowed}", place_prefix(.place))]
    OutOfRange {
        /// The file.
        path: PathBuf,
        /// Where the key is: `line N`, `--set` for a command-line override, `default (...)`
        /// when neither sets it, or empty when unknown.
        place: String,
        /// The dotted key, e.g. `drill_string.rod.area_m2`.
        key: String,
        /// The value given, as text.
        value: String,
        /// What is allowed, e.g. `must be > 0`.
        allowed: String,
    },
    /// A value of the wrong type or form for its key (a string for a number, a negative or
    /// fractional count, an unknown name); `message` says what was found and what is expected.
    #[error("{path}: {}key `{key}` = {value}: {message}", place_prefix(.place))]
    WrongType {
        /// The file.
        path: PathBuf,
        /// Where the key is, as for [`ConfigError::OutOfRange`].
        place: String,
        /// The dotted key.
        key: String,
        /// The value as written (its first line, shortened).
        value: String,
        /// What was found and what is expected, e.g. `invalid type: string "abc", expected f64`
        /// (boxed to keep the error as small as [`ConfigError::OutOfRange`]).
        message: Box<str>,
    },
    /// A `--set key=value` override is malformed or names no key of the scenario.
    #[error("--set {text}: {reason}")]
    BadOverride {
        /// The override as given.
        text: String,
        /// Why it was refused.
        reason: String,
    },
    /// Several problems in one file, all reported together.
    #[error("{}", .0.iter().map(|e| e.to_string()).collect::<Vec<_>>().join("\n"))]
    Many(Vec<ConfigError>),
}

fn place_prefix(place: &str) -> String {
    if place.is_empty() {
        String::new()
    } else {
        format!("{place}: ")
    }
}

/// A parameter set that cannot make a model (checked when the model is built).
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// A parameter is outside its allowed range.
    #[error("parameter `{name}` = {value}: {allowed}")]
    ParamOutOfRange {
        /// Dotted parameter name.
        name: String,
        /// The value.
        value: f64,
        /// What is allowed.
        allowed: String,
    },
    /// A numerical decomposition failed its accuracy check.
    #[error("{what}: {detail}")]
    Numerical {
        /// Which computation (e.g. `generalized eigendecomposition, axial family`).
        what: String,
        /// What went wrong, with the measured figure.
        detail: String,
    },
    /// Several problems of one parameter set, all reported together (see [`Problems`]).
    #[error("{}", .0.iter().map(|e| e.to_string()).collect::<Vec<_>>().join("\n"))]
    Many(Vec<ModelError>),
}

impl ModelError {
    /// The same error with its parameter name prefixed by `section` (e.g. `pump` turns
    /// `bulk_modulus_pa` into `pump.bulk_modulus_pa`), so that a component's error names the
    /// dotted key of the scenario. Numerical errors get the section in front of `what`.
    pub fn within(self, section: &str) -> ModelError {
        match self {
            ModelError::ParamOutOfRange {
                name,
                value,
                allowed,
            } => ModelError::ParamOutOfRange {
                name: format!("{section}.{name}"),
                value,
                allowed,
            },
            ModelError::Numerical { what, detail } => ModelError::Numerical {
                what: format!("{section}: {what}"),
                detail,
            },
            ModelError::Many(list) => {
                ModelError::Many(list.into_iter().map(|e| e.within(section)).collect())
            }
        }
    }

    /// The single problems: the list of a [`ModelError::Many`], or this one alone.
    pub fn into_list(self) -> Vec<ModelError> {
        match self {
            ModelError::Many(list) => list.into_iter().flat_map(ModelError::into_list).collect(),
            e => vec![e],
        }
    }
}

/// Collects every problem of a parameter set instead of stopping at the first (`?`), so that
/// validation reports them all together. `finish` gives `Ok`, the single error, or
/// [`ModelError::Many`].
#[derive(Debug, Default)]
pub struct Problems(Vec<ModelError>);

impl Problems {
    /// No problem yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Records the error of a check, if any.
    pub fn check(&mut self, r: Result<(), ModelError>) -> &mut Self {
        self.part(r);
        self
    }

    /// Records the error of a part's constructor, if any; the part when it was built.
    pub fn part<T>(&mut self, r: Result<T, ModelError>) -> Option<T> {
        match r {
            Ok(v) => Some(v),
            Err(e) => {
                self.0.extend(e.into_list());
                None
            }
        }
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The recorded problems, one by one.
    pub fn into_vec(self) -> Vec<ModelError> {
        self.0
    }

    /// `Ok` when nothing was recorded, else the single error or [`ModelError::Many`].
    pub fn finish(mut self) -> Result<(), ModelError> {
        match self.0.len() {
            0 => Ok(()),
            1 => Err(self.0.remove(0)),
            _ => Err(ModelError::Many(self.0)),
        }
    }

    /// [`Problems::finish`], then `make()` (which unwraps the parts kept by [`Problems::part`];
    /// they are all there when nothing was recorded).
    pub fn build<T>(self, make: impl FnOnce() -> Option<T>) -> Result<T, ModelError> {
        self.finish()?;
        make().ok_or_else(|| ModelError::Numerical {
            what: "parameter check".into(),
            detail: "a part was not built although no problem was recorded".into(),
        })
    }
}

/// Every error of `checks` together ([`Problems::finish`]).
pub fn all_of(checks: impl IntoIterator<Item = Result<(), ModelError>>) -> Result<(), ModelError> {
    let mut p = Problems::new();
    for c in checks {
        p.check(c);
    }
    p.finish()
}

/// A failure during a run. The run stops; what was recorded up to then is kept, marked failed.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A state or output became NaN or infinite.
    #[error("{subsystem}: `{quantity}` is not finite ({value}) at t = {t} s")]
    NonFinite {
        /// Subsystem, e.g. `drill_string`, `feed_circuit`.
        subsystem: String,
        /// The quantity.
        quantity: String,
        /// Its value.
        value: f64,
        /// Simulated time \[s\].
        t: f64,
    },
    /// A quantity left every physical bound: the run has become unstable.
    #[error("{subsystem}: `{quantity}` = {value} is beyond {limit} at t = {t} s: the run has become unstable ({hint})")]
    Runaway {
        /// Subsystem.
        subsystem: String,
        /// The quantity.
        quantity: String,
        /// Its value.
        value: f64,
        /// The bound it crossed, with unit.
        limit: String,
        /// Simulated time \[s\].
        t: f64,
        /// What to change.
        hint: String,
    },
    /// A solver failed.
    #[error("{subsystem}: solver failed at t = {t} s: {detail}")]
    Solver {
        /// Subsystem.
        subsystem: String,
        /// Simulated time \[s\].
        t: f64,
        /// Detail.
        detail: String,
    },
    /// Writing results failed.
    #[error("writing results to {path}: {source}")]
    Output {
        /// File.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },
    /// A model could not be built.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A saved run state could not be written or read, or does not fit the drill.
    #[error("{0}")]
    State(String),
}

/// Checks `value` against an inclusive-exclusive style predicate and produces a
/// [`ModelError::ParamOutOfRange`] naming the parameter.
pub fn check_param(name: &str, value: f64, ok: bool, allowed: &str) -> Result<(), ModelError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(ModelError::ParamOutOfRange {
            name: name.to_string(),
            value,
            allowed: allowed.to_string(),
        })
    }
}

/// `value > 0` and finite.
pub fn check_positive(name: &str, value: f64) -> Result<(), ModelError> {
    check_param(name, value, value > 0.0, "must be > 0")
}

/// `value >= 0` and finite.
pub fn check_non_negative(name: &str, value: f64) -> Result<(), ModelError> {
    check_param(name, value, value >= 0.0, "must be >= 0")
}
