//! One FMU instance in safe Rust: its variables' values, its mode and, once initialised, the
//! drill (built from the embedded scenario with the parameters as `--set` overrides), its
//! stepper and its state. Every instance owns all it uses: two instances in one process share
//! nothing (no globals).
//!
//! A communication step from `t` to `t + h` holds the inputs over `h` and advances the drill
//! by `h / H` exchange intervals ([`Drill::advance`]); `h` must be a whole number of
//! intervals `H` (`drilling.exchange_period_s`). The outputs at `t + h` are then computed
//! from the state ([`crate::outputs`]).
//!
//! An FMU state ([`FmuState`]) is the drill's [`DrillState`] plus the instance's values
//! (inputs, parameters, last outputs); serialised, it is a header and
//! [`DrillState::to_bytes`].

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use tophammer::control::CommandValues;
use tophammer::drill_string::DrillStringModel;
use tophammer::scenario::Scenario;
use tophammer::simulator::{Drill, DrillState, Stepper};

use crate::outputs::{Output, OutputReader};
use crate::variables::{override_text, variables, Causality, Source, Type, Variability, Variable};

/// fmi3Status.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(i32)]
pub enum Status {
    /// fmi3OK.
    Ok = 0,
    /// fmi3Warning.
    Warning = 1,
    /// fmi3Discard.
    Discard = 2,
    /// fmi3Error.
    Error = 3,
    /// fmi3Fatal.
    Fatal = 4,
}

/// Where an instance's messages go: status, category, message (the FMI logger callback).
pub type LogSink = Box<dyn FnMut(Status, &str, &str)>;

/// The log categories of the model description: name and meaning.
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    (
        "logEvents",
        "the drill built or rebuilt, states restored (with debug logging on)",
    ),
    (
        "logStatusError",
        "refused calls and failed steps, with the reason (always sent)",
    ),
];

/// The instance's mode (FMI 3.0 co-simulation state machine, without event mode).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Mode {
    /// After instantiation or reset.
    Instantiated,
    /// Between `fmi3EnterInitializationMode` and `fmi3ExitInitializationMode`.
    Initialization,
    /// Stepping.
    Step,
    /// After `fmi3Terminate`.
    Terminated,
}

/// What must be rebuilt before the next use of the drill.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Rebuild {
    Nothing,
    /// A tunable (rock) parameter changed: a new drill on the same string model, the state
    /// kept.
    Rock,
    /// A fixed parameter changed during initialization: everything, from the initial state.
    All,
}

/// The drill of an initialised instance.
struct Sim {
    scenario: Scenario,
    model: DrillStringModel,
    drill: Drill,
    stepper: Stepper<tophammer::drill_string::ReducedString>,
    state: DrillState,
    reader: OutputReader,
}

/// A saved FMU state (`fmi3GetFMUState`): the drill's state and the instance's values.
#[derive(Debug, Clone, PartialEq)]
pub struct FmuState {
    /// The values of every variable, in [`Instance::variables`]' order.
    pub values: Vec<f64>,
    /// The master's time of the drill's t = 0 \[s\].
    pub start_time: f64,
    /// The drill's state.
    pub drill: DrillState,
}

/// The header of a serialised [`FmuState`].
#[derive(Serialize, Deserialize)]
struct StateHeader {
    format: String,
    token: String,
    start_time: f64,
    values: Vec<f64>,
}

const STATE_FORMAT: &str = "tophammer-fmu-state-1";

/// One FMU instance.
pub struct Instance {
    name: String,
    token: String,
    log: LogSink,
    debug: bool,
    text: String,
    path: PathBuf,
    vars: Vec<Variable>,
    /// The output variables' indices and what each is.
    outputs: Vec<usize>,
    output_kinds: Vec<Output>,
    output_values: Vec<f64>,
    /// The depth output's index (the penetration rate is its change over a step).
    depth: usize,
    values: Vec<f64>,
    starts: Vec<f64>,
    mode: Mode,
    start_time: f64,
    sim: Option<Sim>,
    rebuild: Rebuild,
}

impl Instance {
    /// An instance of the FMU whose resources folder is `resources` (it holds
    /// `scenario.toml`); `token` must be the model description's instantiation token.
    pub fn new(name: &str, token: &str, resources: &Path, log: LogSink) -> Result<Self, String> {
        let path = resources.join(crate::SCENARIO_FILE);
        let text = std::fs::read_to_string(&path)
            .map_err(|e| format!("cannot read the embedded scenario {}: {e}", path.display()))?;
        let expected = crate::instantiation_token(&text);
        if token != expected {
            return Err(format!(
                "instantiation token `{token}` is not this FMU's `{expected}` (the binary and \
                 resources/{} belong to another build)",
                crate::SCENARIO_FILE
            ));
        }
        let sc = Scenario::from_toml_str(&text, &path, &[]).map_err(|e| e.to_string())?;
        let vars = variables(&sc)?;
        let starts: Vec<f64> = vars.iter().map(|v| v.start.unwrap_or(0.0)).collect();
        let outputs: Vec<usize> = (0..vars.len())
            .filter(|&i| vars[i].causality == Causality::Output)
            .collect();
        let output_kinds = outputs
            .iter()
            .map(|&i| match vars[i].source {
                Source::Output(o) => o,
                _ => unreachable!("an output variable stands for an output"),
            })
            .collect();
        let depth = (0..vars.len())
            .find(|&i| vars[i].source == Source::Output(Output::Fixed(crate::outputs::DEPTH)))
            .ok_or("the FMU has no depth output")?;
        Ok(Self {
            depth,
            name: name.to_string(),
            token: token.to_string(),
            log,
            debug: false,
            text,
            path,
            output_values: vec![0.0; outputs.len()],
            outputs,
            output_kinds,
            values: starts.clone(),
            starts,
            vars,
            mode: Mode::Instantiated,
            start_time: 0.0,
            sim: None,
            rebuild: Rebuild::Nothing,
        })
    }

    /// The variables, in value-reference order.
    pub fn variables(&self) -> &[Variable] {
        &self.vars
    }

    /// The master's time of the drill's state \[s\].
    pub fn time(&self) -> f64 {
        self.start_time + self.sim.as_ref().map_or(0.0, |s| s.state.t)
    }

    /// The mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Sends `message` to the logger: errors and warnings always, the rest with debug
    /// logging on.
    pub fn log(&mut self, status: Status, category: &str, message: &str) {
        if self.debug || matches!(status, Status::Error | Status::Fatal | Status::Warning) {
            let text = format!("{}: {message}", self.name);
            (self.log)(status, category, &text);
        }
    }

    /// Debug logging on or off (`fmi3SetDebugLogging`).
    pub fn set_debug_logging(&mut self, on: bool) {
        self.debug = on;
    }

    /// `fmi3EnterInitializationMode`: the drill's t = 0 is the master's `start_time` \[s\].
    pub fn enter_initialization(&mut self, start_time: f64) -> Result<(), String> {
        self.expect_mode(&[Mode::Instantiated], "fmi3EnterInitializationMode")?;
        if !start_time.is_finite() {
            return Err(format!("startTime = {start_time} must be finite"));
        }
        self.start_time = start_time;
        self.mode = Mode::Initialization;
        Ok(())
    }

    /// `fmi3ExitInitializationMode`: the drill is built (or rebuilt for the parameters
    /// set) and the outputs computed at the start.
    pub fn exit_initialization(&mut self) -> Result<(), String> {
        self.expect_mode(&[Mode::Initialization], "fmi3ExitInitializationMode")?;
        self.ensure_sim()?;
        self.mode = Mode::Step;
        Ok(())
    }

    /// `fmi3Terminate`.
    pub fn terminate(&mut self) -> Result<(), String> {
        self.expect_mode(&[Mode::Step, Mode::Initialization], "fmi3Terminate")?;
        self.mode = Mode::Terminated;
        Ok(())
    }

    /// `fmi3Reset`: as just instantiated (start values, no drill).
    pub fn reset(&mut self) {
        self.values.clone_from(&self.starts);
        self.sim = None;
        self.rebuild = Rebuild::Nothing;
        self.mode = Mode::Instantiated;
        self.start_time = 0.0;
    }

    fn expect_mode(&self, allowed: &[Mode], what: &str) -> Result<(), String> {
        if allowed.contains(&self.mode) {
            Ok(())
        } else {
            Err(format!(
                "{what} is not allowed in mode {:?} (allowed in {allowed:?})",
                self.mode
            ))
        }
    }

    fn find(&self, vr: u32) -> Result<usize, String> {
        self.vars
            .binary_search_by_key(&vr, |v| v.vr)
            .map_err(|_| format!("no variable has value reference {vr}"))
    }

    /// The index of the variable of value reference `vr`, which must be of type `ty`.
    fn find_typed(&self, vr: u32, ty: Type) -> Result<usize, String> {
        let i = self.find(vr)?;
        let v = &self.vars[i];
        if v.ty != ty {
            return Err(format!(
                "`{}` (value reference {vr}) is a {:?}, not a {ty:?}",
                v.name, v.ty
            ));
        }
        Ok(i)
    }

    /// The values of the variables `vrs` of type `ty` into `out` (`fmi3GetFloat64`,
    /// `fmi3GetUInt64`).
    pub fn get(&mut self, ty: Type, vrs: &[u32], out: &mut [f64]) -> Result<(), String> {
        if vrs.len() != out.len() {
            return Err(format!(
                "{} value references for {} values",
                vrs.len(),
                out.len()
            ));
        }
        if self.mode == Mode::Initialization && self.outputs_wanted(vrs) {
            self.ensure_sim()?;
        }
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            let i = self.find_typed(*vr, ty)?;
            let v = &self.vars[i];
            *o = match v.source {
                Source::Time => self.time(),
                _ => self.values[i],
            };
        }
        Ok(())
    }

    fn outputs_wanted(&self, vrs: &[u32]) -> bool {
        vrs.iter().any(|vr| {
            self.find(*vr)
                .is_ok_and(|i| self.vars[i].causality == Causality::Output)
        })
    }

    /// Sets the variables `vrs` of type `ty` to `x` (`fmi3SetFloat64`, `fmi3SetUInt64`):
    /// inputs at any time before termination, fixed parameters before the drill is built
    /// (until `fmi3ExitInitializationMode`), tunable ones at any time.
    pub fn set(&mut self, ty: Type, vrs: &[u32], x: &[f64]) -> Result<(), String> {
        if vrs.len() != x.len() {
            return Err(format!(
                "{} value references for {} values",
                vrs.len(),
                x.len()
            ));
        }
        if self.mode == Mode::Terminated {
            return Err("the instance is terminated: reset it first".into());
        }
        for (vr, &value) in vrs.iter().zip(x) {
            let i = self.find_typed(*vr, ty)?;
            let v = &self.vars[i];
            if !value.is_finite() {
                return Err(format!("`{}` = {value}: must be finite", v.name));
            }
            let need = match (v.causality, v.variability) {
                (Causality::Input, _) => Rebuild::Nothing,
                (Causality::Parameter, Variability::Tunable) => Rebuild::Rock,
                (Causality::Parameter, _) if self.mode != Mode::Step => Rebuild::All,
                (Causality::Parameter, _) => {
                    return Err(format!(
                        "`{}` is a fixed parameter: set it before fmi3ExitInitializationMode (the \
                         drill is built from it)",
                        v.name
                    ))
                }
                _ => {
                    return Err(format!(
                        "`{}` is an {:?}: it cannot be set",
                        v.name, v.causality
                    ))
                }
            };
            if self.values[i] != value && self.sim.is_some() {
                self.rebuild = self.rebuild.max(need);
            }
            self.values[i] = value;
        }
        Ok(())
    }

    /// The scenario overrides of the parameters the master changed from their start values.
    fn overrides(&self) -> Vec<String> {
        self.vars
            .iter()
            .zip(self.values.iter().zip(&self.starts))
            .filter_map(|(v, (&x, &x0))| match &v.source {
                Source::Parameter(key) if x.to_bits() != x0.to_bits() => {
                    Some(override_text(key, x, v.ty))
                }
                _ => None,
            })
            .collect()
    }

    /// Builds the drill if it is missing or its parameters changed.
    fn ensure_sim(&mut self) -> Result<(), String> {
        let sim = self.sim.take();
        let sim = match (sim, self.rebuild) {
            (Some(s), Rebuild::Nothing) => s,
            (Some(s), Rebuild::Rock) => {
                let (scenario, drill) = self.build_drill(&s.model)?;
                self.log(
                    Status::Ok,
                    "logEvents",
                    "the rock's parameters changed: drill rebuilt",
                );
                let stepper = Stepper::new(&drill).map_err(|e| e.to_string())?;
                let reader = OutputReader::new(&scenario, &drill)?;
                Sim {
                    scenario,
                    drill,
                    stepper,
                    reader,
                    ..s
                }
            }
            _ => {
                let sc = self.scenario()?;
                let model = DrillStringModel::new(&sc.drill_string).map_err(|e| e.to_string())?;
                let (scenario, drill) = self.build_drill(&model)?;
                let stepper = Stepper::new(&drill).map_err(|e| e.to_string())?;
                let state = drill.initial_state().map_err(|e| e.to_string())?;
                let reader = OutputReader::new(&scenario, &drill)?;
                self.log(
                    Status::Ok,
                    "logEvents",
                    "drill built from the embedded scenario",
                );
                Sim {
                    scenario,
                    model,
                    drill,
                    stepper,
                    state,
                    reader,
                }
            }
        };
        self.rebuild = Rebuild::Nothing;
        self.sim = Some(sim);
        self.read_outputs(0.0, 0.0);
        Ok(())
    }

    /// The embedded scenario with the changed parameters. A rock layer's parameter is the
    /// rock under the bit, which the drill takes in place of the string's boundary value: it
    /// is set on the layers resolved against the string's boundary (as text, a layer's value
    /// beside `[drill_string.boundary]`'s would be refused as declared twice).
    fn scenario(&self) -> Result<Scenario, String> {
        let (layers, others): (Vec<String>, Vec<String>) = self
            .overrides()
            .into_iter()
            .partition(|o| o.starts_with("rock_profile.layers["));
        let sc =
            Scenario::from_toml_str(&self.text, &self.path, &others).map_err(|e| e.to_string())?;
        if layers.is_empty() {
            return Ok(sc);
        }
        let mut resolved = sc.clone();
        resolved.rock_profile = sc.rock_profile.resolved(&sc.drill_string.boundary);
        let mut doc = toml::Table::try_from(&resolved).map_err(|e| e.to_string())?;
        for o in &layers {
            tophammer::scenario::apply_override(&mut doc, o).map_err(|e| e.to_string())?;
        }
        let out: Scenario = doc.try_into().map_err(|e| e.to_string())?;
        out.validate(&self.path).map_err(|e| e.to_string())?;
        Ok(out)
    }

    fn build_drill(&self, model: &DrillStringModel) -> Result<(Scenario, Drill), String> {
        let sc = self.scenario()?;
        let drill = sc
            .drill_on(model.reduced.clone(), model)
            .map_err(|e| e.to_string())?;
        Ok((sc, drill))
    }

    /// The outputs from the state, into the values; `previous_depth` and `h` give the
    /// penetration rate.
    fn read_outputs(&mut self, previous_depth: f64, h: f64) {
        let Some(s) = self.sim.as_ref() else { return };
        s.reader.read(
            &s.scenario,
            &s.drill,
            s.stepper.string(),
            &s.state,
            previous_depth,
            h,
            &self.output_kinds,
            &mut self.output_values,
        );
        for (&i, &v) in self.outputs.iter().zip(&self.output_values) {
            self.values[i] = v;
        }
    }

    /// `fmi3DoStep` from the master's time `t` over `h` \[s\]: `h` a whole number of exchange
    /// intervals; the inputs held over it.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        self.expect_mode(&[Mode::Step], "fmi3DoStep")?;
        self.ensure_sim()?;
        let cmds = self.commands();
        let previous_depth = self.values[self.depth];
        let start_time = self.start_time;
        let s = self.sim.as_mut().expect("built above");
        let dt = s.drill.string_params().time_step_s;
        let now = start_time + s.state.t;
        if !t.is_finite() || (t - now).abs() > 0.5 * dt {
            return Err(format!(
                "currentCommunicationPoint = {t} s, but the drill is at {now} s (steps follow \
                 each other, or a state is restored with fmi3SetFMUState)"
            ));
        }
        let big_h = s.drill.coupling().exchange_period_s;
        let n = (h / big_h).round();
        if !h.is_finite() || n < 1.0 || (h - n * big_h).abs() > 0.5 * dt {
            return Err(format!(
                "communicationStepSize = {h} s is not a whole number of exchange intervals H = \
                 {big_h} s (drilling.exchange_period_s): use k H, e.g. {} s",
                n.max(1.0) * big_h
            ));
        }
        let t0 = s.state.t;
        let until = t0 + n * big_h;
        s.drill
            .advance(&mut s.stepper, &mut s.state, &cmds, until, &mut (), None)
            .map_err(|e| format!("the step from {t} s over {h} s failed: {e}"))?;
        let elapsed = s.state.t - t0;
        self.read_outputs(previous_depth, elapsed);
        Ok(())
    }

    /// The inputs' values as the drill's commands.
    fn commands(&self) -> CommandValues {
        let mut a = [0.0; tophammer::control::COMMAND_COUNT];
        for (v, &x) in self.vars.iter().zip(&self.values) {
            if let Source::Command(i) = v.source {
                a[i] = x;
            }
        }
        CommandValues::from_array(a)
    }

    /// `fmi3GetFMUState`: a copy of everything that changes.
    pub fn get_state(&mut self) -> Result<FmuState, String> {
        self.expect_mode(&[Mode::Initialization, Mode::Step], "fmi3GetFMUState")?;
        self.ensure_sim()?;
        let s = self.sim.as_ref().expect("built above");
        Ok(FmuState {
            values: self.values.clone(),
            start_time: self.start_time,
            drill: s.state.clone(),
        })
    }

    /// `fmi3SetFMUState`: back to `st` (its fixed parameters must be this instance's).
    pub fn set_state(&mut self, st: &FmuState) -> Result<(), String> {
        self.expect_mode(&[Mode::Initialization, Mode::Step], "fmi3SetFMUState")?;
        if st.values.len() != self.values.len() {
            return Err("the state belongs to another FMU (its variables differ)".into());
        }
        for (i, v) in self.vars.iter().enumerate() {
            let fixed = v.causality == Causality::Parameter && v.variability == Variability::Fixed;
            if fixed && st.values[i] != self.values[i] {
                return Err(format!(
                    "the state was taken with the fixed parameter `{}` = {}, this instance has {}",
                    v.name, st.values[i], self.values[i]
                ));
            }
            let tunable = v.variability == Variability::Tunable;
            if tunable && st.values[i] != self.values[i] && self.sim.is_some() {
                self.rebuild = self.rebuild.max(Rebuild::Rock);
            }
        }
        // the drill for the state's parameters, then its state and its values (the outputs
        // are the state's, as they were when it was taken)
        self.values.clone_from(&st.values);
        self.ensure_sim()?;
        self.start_time = st.start_time;
        let s = self.sim.as_mut().expect("built above");
        s.state.clone_from(&st.drill);
        self.values.clone_from(&st.values);
        self.log(
            Status::Ok,
            "logEvents",
            &format!("state at t = {} s restored", st.drill.t),
        );
        Ok(())
    }

    /// `fmi3SerializeFMUState`'s bytes of `st`: a header line (JSON: format, token, values),
    /// then [`DrillState::to_bytes`].
    pub fn serialize(&self, st: &FmuState) -> Result<Vec<u8>, String> {
        let header = StateHeader {
            format: STATE_FORMAT.into(),
            token: self.token.clone(),
            start_time: st.start_time,
            values: st.values.clone(),
        };
        let mut out = serde_json::to_vec(&header).map_err(|e| e.to_string())?;
        out.push(b'\n');
        out.extend(st.drill.to_bytes().map_err(|e| e.to_string())?);
        Ok(out)
    }

    /// The state of [`Instance::serialize`]' bytes (`fmi3DeserializeFMUState`).
    pub fn deserialize(&self, bytes: &[u8]) -> Result<FmuState, String> {
        let nl = bytes
            .iter()
            .position(|&b| b == b'\n')
            .ok_or("not a serialised tophammer FMU state (no header)")?;
        let h: StateHeader = serde_json::from_slice(&bytes[..nl])
            .map_err(|e| format!("not a serialised tophammer FMU state: {e}"))?;
        if h.format != STATE_FORMAT || h.token != self.token {
            return Err(format!(
                "the serialised state is of `{}` / `{}`, this FMU reads `{STATE_FORMAT}` / `{}`",
                h.format, h.token, self.token
            ));
        }
        let drill = DrillState::from_bytes(&bytes[nl + 1..]).map_err(|e| e.to_string())?;
        Ok(FmuState {
            values: h.values,
            start_time: h.start_time,
            drill,
        })
    }
}
