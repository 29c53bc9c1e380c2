//! `tophammer.Drill`: the coupled drill driven step by step (`Drill::advance`), and
//! `tophammer.DrillState`, its complete state (picklable: the library's `to_bytes`).
//!
//! ```text
//! reset(seed)                 state = the initial state, sensor noise streams at `seed`
//! step(commands, duration)    commands held for `duration` [s] (whole exchange intervals),
//!                             -> the sensors' readings (delayed, noisy) and the blows
//!                                analysed at gauge 0 during the step
//! get_state() / set_state()   fork or continue a warmed-up drill, bit for bit
//! ```

use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyTuple};

use numpy::PyArray1;

use tophammer::control::{CommandValues, COMMAND_CHANNELS, COMMAND_COUNT, MEASUREMENT_CHANNELS};
use tophammer::record::StopFlag;
use tophammer::simulator::{BlowRow, Drill, DrillState, Observer, Stepper, StopReason};
use tophammer::stress_wave::BlowEnergies;
use tophammer::SimError;

/// Steps longer than this \[s\] of simulated time run interruptibly (Ctrl-C stops them between
/// exchange intervals); shorter ones (a control period) cost no thread.
const LONG_STEP_S: f64 = 0.2;

use crate::errors::{refused, to_py};
use crate::json::json_to_py;
use crate::run::interruptible;
use crate::scenario::PyScenario;

/// The complete state of a drill: its time, circuits, string, sensors, analyses, totals.
#[pyclass(name = "DrillState", module = "tophammer._core")]
#[derive(Clone)]
pub struct PyDrillState {
    state: DrillState,
}

#[pymethods]
impl PyDrillState {
    /// Simulated time \[s\].
    #[getter]
    fn t(&self) -> f64 {
        self.state.t
    }

    /// The state as bytes (the library's `DrillState::to_bytes`: JSON, floats exact).
    fn to_bytes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let b = self.state.to_bytes().map_err(to_py)?;
        Ok(PyBytes::new(py, &b))
    }

    /// A state from the bytes of `to_bytes`.
    #[staticmethod]
    fn from_bytes(data: &[u8]) -> PyResult<Self> {
        let state = DrillState::from_bytes(data).map_err(to_py)?;
        Ok(Self { state })
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.state == other.state
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let make = py.get_type::<Self>().getattr("from_bytes")?;
        (make, (self.to_bytes(py)?,)).into_pyobject(py)
    }
}

/// The blows analysed during one step (the observer of `Drill::advance`; nothing recorded).
#[derive(Default)]
struct BlowLog(Vec<BlowRow>);

impl Observer for BlowLog {
    fn blow(&mut self, _: f64, e: &BlowEnergies) -> Result<(), SimError> {
        self.0.push(BlowRow::from(e));
        Ok(())
    }
}

/// The coupled drill of a scenario, stepped from Python.
#[pyclass(name = "Drill", module = "tophammer._core")]
pub struct PyDrill {
    drill: Drill,
    stepper: Stepper<tophammer::drill_string::ReducedString>,
    state: DrillState,
    /// The commands in force (held until the next `step` changes them).
    commands: CommandValues,
    /// The schedules' commands at t = 0 (what `reset` restores).
    initial_commands: CommandValues,
    seed: u64,
    blows: BlowLog,
    /// Wall time of the last step's Rust work \[s\] (the benchmark of the binding's overhead).
    last_step_rust_s: f64,
}

/// `commands` (None, a dict `{channel: value}` or a sequence of the six values in
/// `COMMAND_CHANNELS` order) over `held`, each checked: finite and within its channel's range.
fn parse_commands(
    held: &CommandValues,
    commands: Option<&Bound<'_, PyAny>>,
) -> PyResult<CommandValues> {
    let Some(c) = commands else {
        return Ok(*held);
    };
    let mut a = held.to_array();
    if let Ok(d) = c.cast::<PyDict>() {
        for (k, v) in d.iter() {
            let name: String = k.extract()?;
            let Some(i) = COMMAND_CHANNELS.iter().position(|ch| ch.name == name) else {
                let names: Vec<&str> = COMMAND_CHANNELS.iter().map(|ch| ch.name).collect();
                return Err(refused(
                    &name,
                    "?",
                    &format!("unknown command; one of {}", names.join(", ")),
                ));
            };
            a[i] = v
                .extract::<f64>()
                .map_err(|_| refused(&name, v.to_string(), "must be a number"))?;
        }
    } else {
        let v: Vec<f64> = c.extract().map_err(|_| {
            refused(
                "commands",
                c.to_string(),
                &format!("must be a dict or a flat sequence of {COMMAND_COUNT} numbers"),
            )
        })?;
        if v.len() != COMMAND_COUNT {
            return Err(refused(
                "commands",
                format!("{} values", v.len()),
                &format!("must have shape ({COMMAND_COUNT},), in COMMAND_CHANNELS order"),
            ));
        }
        a.copy_from_slice(&v);
    }
    for (ch, x) in COMMAND_CHANNELS.iter().zip(a) {
        if !(x.is_finite() && x >= ch.min && x <= ch.max) {
            return Err(refused(ch.name, x, &ch.range_text()));
        }
    }
    Ok(CommandValues::from_array(a))
}

fn commands_dict<'py>(py: Python<'py>, c: &CommandValues) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (ch, v) in COMMAND_CHANNELS.iter().zip(c.to_array()) {
        d.set_item(ch.name, v)?;
    }
    Ok(d)
}

impl PyDrill {
    /// The sensors' reading at the current time, with the blows of the last step under
    /// `blows` (one array per channel of the `blows` group).
    fn readings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let tol = 0.5 * self.drill.base_string().dt();
        let m = self
            .drill
            .sensors()
            .read(&self.state.sensors, self.state.t, tol);
        let d = PyDict::new(py);
        for (ch, v) in MEASUREMENT_CHANNELS.iter().zip(m.to_array()) {
            d.set_item(ch.name, v)?;
        }
        d.set_item("wave_blows", m.wave_blows)?;
        let blows = PyDict::new(py);
        for (j, (name, _)) in BlowRow::CHANNELS.iter().enumerate() {
            let col: Vec<f64> = self.blows.0.iter().map(|r| r.values()[j]).collect();
            blows.set_item(*name, PyArray1::from_vec(py, col))?;
        }
        d.set_item("blows", blows)?;
        Ok(d)
    }
}

#[pymethods]
impl PyDrill {
    /// Builds the drill of `scenario` (the GIL released) at its initial state; `seed`
    /// replaces the sensors' `controller.sensors.noise_seed`.
    #[new]
    #[pyo3(signature = (scenario, seed=None))]
    fn new(py: Python<'_>, scenario: &PyScenario, seed: Option<u64>) -> PyResult<Self> {
        let sc = &scenario.scenario;
        let seed = seed.unwrap_or(sc.controller.sensors.noise_seed);
        let (drill, stepper, state) = py
            .detach(|| -> Result<_, SimError> {
                let drill = sc.drill()?;
                let stepper = Stepper::new(&drill)?;
                let state = drill.initial_state_seeded(seed)?;
                Ok((drill, stepper, state))
            })
            .map_err(to_py)?;
        let initial_commands = sc.drilling.commands.values_at(0.0);
        Ok(Self {
            drill,
            stepper,
            state,
            commands: initial_commands,
            initial_commands,
            seed,
            blows: BlowLog::default(),
            last_step_rust_s: 0.0,
        })
    }

    /// Back to the initial state (t = 0, the schedules' commands at t = 0), the sensors' noise
    /// streams started from `seed` (default: the last seed); returns the readings (all zero:
    /// nothing sampled yet).
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<u64>) -> PyResult<Bound<'py, PyDict>> {
        self.seed = seed.unwrap_or(self.seed);
        self.state = self.drill.initial_state_seeded(self.seed).map_err(to_py)?;
        self.commands = self.initial_commands;
        self.blows.0.clear();
        self.readings(py)
    }

    /// Holds `commands` (a dict of some channels, the others kept, or all six values in
    /// `COMMAND_CHANNELS` order; None keeps them all) for `duration` \[s\] (whole exchange
    /// intervals: it ends at the first interval end at or after `t + duration`), the GIL
    /// released (Ctrl-C stops a step longer than 0.2 s and raises `KeyboardInterrupt`);
    /// returns the sensors' readings at the end and the step's analysed blows.
    /// A non-finite or out-of-range command or duration raises `ScenarioError`, nothing done.
    #[pyo3(signature = (commands, duration))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        commands: Option<&Bound<'py, PyAny>>,
        duration: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let cmds = parse_commands(&self.commands, commands)?;
        if !(duration.is_finite() && duration > 0.0 && duration <= 3600.0) {
            return Err(refused("duration", duration, "must be in (0, 3600] s"));
        }
        self.commands = cmds;
        self.blows.0.clear();
        let until = self.state.t + duration;
        let Self {
            drill,
            stepper,
            state,
            blows,
            ..
        } = self;
        let t0 = std::time::Instant::now();
        let report = if duration > LONG_STEP_S {
            // long enough to want Ctrl-C: on a thread of its own, the stop flag raised on
            // a signal (the state is then where the drill stopped)
            let stop = StopFlag::new();
            let work = || drill.advance(stepper, state, &cmds, until, blows, Some(&stop));
            let (report, pending) = interruptible(py, &stop, work)?;
            if let Some(e) = pending {
                return Err(e);
            }
            report
        } else {
            py.detach(|| drill.advance(stepper, state, &cmds, until, blows, None))
        }
        .map_err(to_py)?;
        self.last_step_rust_s = t0.elapsed().as_secs_f64();
        debug_assert_eq!(report.reason, StopReason::Reached);
        self.readings(py)
    }

    /// Simulated time \[s\].
    #[getter]
    fn t(&self) -> f64 {
        self.state.t
    }

    /// The commands in force, by channel (SI units).
    #[getter]
    fn commands<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        commands_dict(py, &self.commands)
    }

    /// The exchange interval H \[s\]: a step lasts a whole number of them.
    #[getter]
    fn exchange_period_s(&self) -> f64 {
        self.drill.coupling().exchange_period_s
    }

    /// The seed of the sensors' noise streams of the current run.
    #[getter]
    fn seed(&self) -> u64 {
        self.seed
    }

    /// Wall time of the last step's Rust work \[s\] (for the overhead benchmark).
    #[getter]
    fn last_step_rust_s(&self) -> f64 {
        self.last_step_rust_s
    }

    /// The run's accumulated totals (true values, not sensed): work, poor contact time...
    fn totals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = serde_json::to_value(self.state.totals)
            .map_err(|e| refused("totals", "?", &e.to_string()))?;
        json_to_py(py, &v)
    }

    /// The summary of the run so far (the figures of `summary.json`).
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let s = self.drill.summary(&self.state).map_err(to_py)?;
        let v = serde_json::to_value(&s).map_err(|e| refused("summary", "?", &e.to_string()))?;
        json_to_py(py, &v)
    }

    /// A copy of the complete state.
    fn get_state(&self) -> PyDrillState {
        PyDrillState {
            state: self.state.clone(),
        }
    }

    /// Continues from `state` (of a drill of the same scenario), with its last commands.
    fn set_state(&mut self, state: &PyDrillState) {
        self.state = state.state.clone();
        self.commands = self.state.last_commands.unwrap_or(self.initial_commands);
        self.blows.0.clear();
    }
}
