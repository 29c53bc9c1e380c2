//! `tophammer.Scenario`: a scenario file's text, where it came from (relative data files are
//! found beside it) and its overrides (the keys and values of the command line's `--set`),
//! parsed and validated by the library with the command line's messages.

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use tophammer::scenario::Scenario;

use crate::errors::{refused, to_py};

/// A scenario: its TOML text, its path and its overrides (`key=value`, as `--set`).
#[pyclass(name = "Scenario", module = "tophammer._core")]
#[derive(Clone)]
pub struct PyScenario {
    /// The scenario file's text.
    pub text: String,
    /// Its path (names it in errors; relative data files are read beside it).
    pub path: PathBuf,
    /// The overrides, in order.
    pub overrides: Vec<String>,
    /// The parsed, validated scenario.
    pub scenario: Scenario,
}

impl PyScenario {
    /// Parses `text` with `overrides`.
    pub fn parse(text: String, path: PathBuf, overrides: Vec<String>) -> PyResult<Self> {
        let scenario = Scenario::from_toml_str(&text, &path, &overrides).map_err(to_py)?;
        Ok(Self {
            text,
            path,
            overrides,
            scenario,
        })
    }

    /// The name the command line gives the scenario (plot titles).
    pub fn display_name(&self) -> String {
        self.scenario.display_name(&self.path)
    }
}

/// `overrides` (None, a dict `{key: value}` or a list of `"key=value"`) as `key=value` texts.
pub fn override_texts(overrides: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<String>> {
    let Some(o) = overrides else {
        return Ok(Vec::new());
    };
    if let Ok(d) = o.cast::<PyDict>() {
        return d
            .iter()
            .map(|(k, v)| Ok(format!("{}={}", k.extract::<String>()?, toml_text(&v)?)))
            .collect();
    }
    o.try_iter()?
        .map(|item| item?.extract::<String>())
        .collect()
}

/// A Python value as the text of a TOML value: a string as it is (as `--set` reads it: a
/// bare word is a string, `"4e6"` a number), numbers, booleans, lists and dicts as TOML.
pub fn toml_text(v: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(s.to_cow()?.into_owned());
    }
    Ok(to_toml(v)?.to_string())
}

fn to_toml(v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    use toml::Value as T;
    Ok(if v.is_instance_of::<PyBool>() {
        T::Boolean(v.extract()?)
    } else if v.is_instance_of::<PyInt>() {
        T::Integer(v.extract()?)
    } else if v.is_instance_of::<PyFloat>() {
        T::Float(v.extract()?)
    } else if let Ok(s) = v.cast::<PyString>() {
        T::String(s.to_cow()?.into_owned())
    } else if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, x) in d.iter() {
            t.insert(k.extract()?, to_toml(&x)?);
        }
        T::Table(t)
    } else if let Ok(f) = v.extract::<f64>() {
        // numpy scalars and other numbers
        T::Float(f)
    } else {
        T::Array(
            v.try_iter()?
                .map(|x| to_toml(&x?))
                .collect::<PyResult<_>>()?,
        )
    })
}

fn to_python<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    use toml::Value as T;
    Ok(match v {
        T::String(s) => s.into_pyobject(py)?.into_any(),
        T::Integer(i) => i.into_pyobject(py)?.into_any(),
        T::Float(f) => f.into_pyobject(py)?.into_any(),
        T::Boolean(b) => b.into_pyobject(py)?.to_owned().into_any(),
        T::Datetime(d) => d.to_string().into_pyobject(py)?.into_any(),
        T::Array(a) => {
            let items = a
                .iter()
                .map(|x| to_python(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        T::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, to_python(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// The value at dotted `key` (`name[i]` for an element of an array) of `doc`.
fn lookup<'a>(doc: &'a toml::Value, key: &str) -> Option<&'a toml::Value> {
    key.split('.').try_fold(doc, |v, part| {
        match part.strip_suffix(']').and_then(|p| p.split_once('[')) {
            Some((name, i)) => v.get(name)?.get(i.parse::<usize>().ok()?),
            None => v.get(part),
        }
    })
}

#[pymethods]
impl PyScenario {
    /// Reads the scenario file `path` and applies `overrides` (a dict `{key: value}` or a list
    /// of `"key=value"`, the keys of `--set`).
    #[staticmethod]
    #[pyo3(signature = (path, overrides=None))]
    fn load(path: PathBuf, overrides: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let text = std::fs::read_to_string(&path)
            .map_err(|e| refused("path", path.display(), &format!("cannot read: {e}")))?;
        Self::parse(text, path, override_texts(overrides)?)
    }

    /// A scenario from TOML `text`; `path` names it in errors and anchors its relative data
    /// files.
    #[staticmethod]
    #[pyo3(signature = (text, path=PathBuf::from("<text>.toml"), overrides=None))]
    fn from_toml(
        text: String,
        path: PathBuf,
        overrides: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        Self::parse(text, path, override_texts(overrides)?)
    }

    /// This scenario with `overrides` added after its own (a new scenario).
    fn with_overrides(&self, overrides: &Bound<'_, PyAny>) -> PyResult<Self> {
        let mut all = self.overrides.clone();
        all.extend(override_texts(Some(overrides))?);
        Self::parse(self.text.clone(), self.path.clone(), all)
    }

    /// Sets `key` to `value` (an override, checked at once: on error nothing changes).
    fn set(&mut self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let mut all = self.overrides.clone();
        all.push(format!("{key}={}", toml_text(value)?));
        *self = Self::parse(self.text.clone(), self.path.clone(), all)?;
        Ok(())
    }

    /// The value of dotted `key` (e.g. `drilling.duration_s`, `rock_profile.layers[0].to_m`),
    /// defaults included, in SI units as the key names them.
    fn get<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        let doc = toml::Value::try_from(&self.scenario)
            .map_err(|e| refused(key, "?", &format!("cannot serialise the scenario: {e}")))?;
        let v = lookup(&doc, key).ok_or_else(|| {
            refused(
                key,
                "(none)",
                "no such key (docs/scenario.md lists every key)",
            )
        })?;
        to_python(py, v)
    }

    fn __getitem__<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        self.get(py, key)
    }

    fn __setitem__(&mut self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set(key, value)
    }

    /// Builds the drill (string modes, circuits, stability of the coupling) as `tophammer
    /// validate` does; raises `ScenarioError` where it cannot be built.
    fn validate(&self, py: Python<'_>) -> PyResult<()> {
        let sc = &self.scenario;
        py.detach(|| sc.drill().map(|_| ())).map_err(to_py)
    }

    /// The complete scenario, every key with its value, as TOML.
    fn to_toml(&self) -> PyResult<String> {
        toml::to_string_pretty(&self.scenario)
            .map_err(|e| refused("scenario", "?", &format!("cannot serialise: {e}")))
    }

    /// The scenario file's text (without the overrides).
    #[getter]
    fn text(&self) -> &str {
        &self.text
    }

    /// The scenario's path.
    #[getter]
    fn path(&self) -> PathBuf {
        self.path.clone()
    }

    /// The overrides, `key=value`, in order.
    #[getter]
    fn overrides(&self) -> Vec<String> {
        self.overrides.clone()
    }

    /// The scenario's name (`scenario.name`, or the file's stem).
    #[getter]
    fn name(&self) -> String {
        self.display_name()
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let make = py.get_type::<Self>().getattr("from_toml")?;
        let args = (self.text.clone(), self.path.clone(), self.overrides.clone());
        (make, args).into_pyobject(py)
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario({:?}, overrides={:?})",
            self.path.display().to_string(),
            self.overrides
        )
    }
}
