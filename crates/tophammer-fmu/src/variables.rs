//! The FMU's variables, declared once for the model description and the instance: the time,
//! the operator's commands as inputs ([`COMMAND_CHANNELS`]), what the rig's sensors read as
//! outputs ([`crate::outputs::FIXED_OUTPUTS`] and each strain gauge's strain and stress), and
//! the main scenario values as parameters (each one a scenario key, applied as a `--set`
//! override of the embedded scenario).
//!
//! Value references are stable across scenarios: 0 the time, 1.. the commands, 101.. the
//! outputs, 201 + 2 i and 202 + 2 i gauge `i`'s strain and stress, 1001.. the drill's
//! parameters, 2001.. the rock's, 2101 + 10 i.. rock layer `i`'s.

use tophammer::control::COMMAND_CHANNELS;
use tophammer::scenario::Scenario;

use crate::outputs::{Output, FIXED_OUTPUTS};

/// FMI 3.0 causality.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// The time.
    Independent,
    /// Set by the master at communication points.
    Input,
    /// Computed by the FMU.
    Output,
    /// A scenario value, set before initialization (fixed) or between steps (tunable).
    Parameter,
}

/// FMI 3.0 variability.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    /// Set before the drill is built, not after.
    Fixed,
    /// Settable between communication steps: the drill is rebuilt around its state.
    Tunable,
    /// Changes only at communication points (counts).
    Discrete,
    /// Changes continuously.
    Continuous,
}

/// The FMI type of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Type {
    /// `Float64`.
    Float64,
    /// `UInt64` (counts; held as `f64` inside, exact below 2^53).
    UInt64,
}

/// What a variable stands for.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    /// The time.
    Time,
    /// Command channel `i` of [`COMMAND_CHANNELS`].
    Command(usize),
    /// An output.
    Output(Output),
    /// The scenario key (`--set` syntax, e.g. `rock_profile.layers[0].k_axial_n_per_m`).
    Parameter(String),
}

/// One variable of the FMU.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Its name in the model description.
    pub name: String,
    /// Value reference.
    pub vr: u32,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// FMI type.
    pub ty: Type,
    /// The library's unit string (`-`: dimensionless).
    pub unit: &'static str,
    /// Meaning.
    pub description: String,
    /// The start value: the scenario's (inputs at t = 0, parameters); none for outputs.
    pub start: Option<f64>,
    /// What it stands for.
    pub source: Source,
}

/// A parameter of the drill: the scenario key, its unit, type and meaning.
struct ParamDef {
    key: &'static str,
    unit: &'static str,
    ty: Type,
    doc: &'static str,
}

/// The drill's parameters: fixed (they shape the string model, the coupling or the
/// circuits' initial state, built once in `fmi3ExitInitializationMode`).
const DRILL_PARAMETERS: &[ParamDef] = &[
    ParamDef {
        key: "drill_string.time_step_s",
        unit: "s",
        ty: Type::Float64,
        doc: "string time step (eq. 25)",
    },
    ParamDef {
        key: "drill_string.static_axial_force_n",
        unit: "N",
        ty: Type::Float64,
        doc: "static feed force of eq. 15, compression negative",
    },
    ParamDef {
        key: "drill_string.rod.length_m",
        unit: "m",
        ty: Type::Float64,
        doc: "rod length (Table I)",
    },
    ParamDef {
        key: "drill_string.rod.area_m2",
        unit: "m^2",
        ty: Type::Float64,
        doc: "rod cross-section area (Table I)",
    },
    ParamDef {
        key: "drill_string.rod.n_elements",
        unit: "-",
        ty: Type::UInt64,
        doc: "finite elements of the rod",
    },
    ParamDef {
        key: "drill_string.bit.length_m",
        unit: "m",
        ty: Type::Float64,
        doc: "bit length (Table I)",
    },
    ParamDef {
        key: "drill_string.boundary.k_axial_n_per_m",
        unit: "N/m",
        ty: Type::Float64,
        doc: "axial boundary stiffness the string's modes are computed for (Table I)",
    },
    ParamDef {
        key: "drill_string.boundary.d_axial_n_s_per_m",
        unit: "N s/m",
        ty: Type::Float64,
        doc: "axial boundary damping the string's modes are computed for (Table I)",
    },
    ParamDef {
        key: "drill_string.modes.axial",
        unit: "-",
        ty: Type::UInt64,
        doc: "axial modes kept (selection = per_family)",
    },
    ParamDef {
        key: "drill_string.modes.lateral",
        unit: "-",
        ty: Type::UInt64,
        doc: "lateral modes kept (selection = per_family)",
    },
    ParamDef {
        key: "drill_string.modes.roll",
        unit: "-",
        ty: Type::UInt64,
        doc: "roll modes kept (selection = per_family)",
    },
    ParamDef {
        key: "drilling.exchange_period_s",
        unit: "s",
        ty: Type::Float64,
        doc: "H: exchange interval; a communication step is a whole number of them",
    },
    ParamDef {
        key: "drilling.initial_depth_m",
        unit: "m",
        ty: Type::Float64,
        doc: "depth of the bit at the start",
    },
    ParamDef {
        key: "drilling.boundary_update_rel",
        unit: "-",
        ty: Type::Float64,
        doc: "relative boundary change that re-projects the string model",
    },
];

/// The rock's parameters: tunable (the drill is rebuilt around its state; the rock under the
/// bit changes at the next exchange interval, as when the bit enters a new layer).
const ROCK_PARAMETERS: &[ParamDef] = &[ParamDef {
    key: "rock.thrust_friction_coefficient",
    unit: "-",
    ty: Type::Float64,
    doc: "mu_t: the bit's torque grows with its thrust (eq. 30)",
}];

/// Each rock layer's tunable parameters (keys under `rock_profile.layers[i]`).
const LAYER_PARAMETERS: &[ParamDef] = &[
    ParamDef {
        key: "k_axial_n_per_m",
        unit: "N/m",
        ty: Type::Float64,
        doc: "bit-rock boundary stiffness",
    },
    ParamDef {
        key: "d_axial_n_s_per_m",
        unit: "N s/m",
        ty: Type::Float64,
        doc: "bit-rock boundary damping",
    },
    ParamDef {
        key: "penetration_factor",
        unit: "-",
        ty: Type::Float64,
        doc: "eta: penetration factor (eq. 29)",
    },
    ParamDef {
        key: "torque_factor",
        unit: "-",
        ty: Type::Float64,
        doc: "kappa: torque factor (eq. 30)",
    },
];

/// Value reference of the first output.
pub const VR_OUTPUTS: u32 = 101;
/// Value reference of gauge 0's strain.
pub const VR_GAUGES: u32 = 201;
/// Value reference of the first drill parameter.
pub const VR_DRILL_PARAMETERS: u32 = 1001;
/// Value reference of the first rock parameter.
pub const VR_ROCK_PARAMETERS: u32 = 2001;
/// Value reference of rock layer 0's first parameter (layer `i`: `+ 10 i`).
pub const VR_LAYERS: u32 = 2101;

/// The variables of the FMU of `sc` (its start values are `sc`'s), in value-reference order.
pub fn variables(sc: &Scenario) -> Result<Vec<Variable>, String> {
    // the layers' boundary values as the drill takes them (a value a layer leaves out is the
    // string's: `RockProfile::resolved`)
    let mut resolved = sc.clone();
    resolved.rock_profile = sc.rock_profile.resolved(&sc.drill_string.boundary);
    let doc =
        toml::Table::try_from(&resolved).map_err(|e| format!("cannot read the scenario: {e}"))?;
    let mut v = vec![Variable {
        name: "time".into(),
        vr: 0,
        causality: Causality::Independent,
        variability: Variability::Continuous,
        ty: Type::Float64,
        unit: "s",
        description: "simulation time".into(),
        start: None,
        source: Source::Time,
    }];
    let cmds = sc.drilling.commands.values_at(0.0).to_array();
    for (i, ch) in COMMAND_CHANNELS.iter().enumerate() {
        v.push(Variable {
            name: ch.name.into(),
            vr: 1 + i as u32,
            causality: Causality::Input,
            variability: Variability::Continuous,
            ty: Type::Float64,
            unit: ch.unit,
            // the channel's doc without its rustdoc escapes
            description: format!(
                "{} (held over each communication step)",
                ch.doc.trim().replace('\\', "")
            ),
            start: Some(cmds[i]),
            source: Source::Command(i),
        });
    }
    for (i, o) in FIXED_OUTPUTS.iter().enumerate() {
        v.push(output_variable(
            o.name.into(),
            VR_OUTPUTS + i as u32,
            o.unit,
            o.ty,
            o.doc.into(),
            Output::Fixed(i),
        ));
    }
    for (g, x) in sc.drill_string.gauge_positions_m.iter().enumerate() {
        let vr = VR_GAUGES + 2 * g as u32;
        let at = format!("gauge {g}, {x} m from the drill end");
        v.push(output_variable(
            format!("gauge_{g}_strain"),
            vr,
            "-",
            Type::Float64,
            format!("strain at {at} (tension positive)"),
            Output::GaugeStrain(g),
        ));
        v.push(output_variable(
            format!("gauge_{g}_stress_pa"),
            vr + 1,
            "Pa",
            Type::Float64,
            format!("axial stress at {at} (tension positive)"),
            Output::GaugeStress(g),
        ));
    }
    let params = DRILL_PARAMETERS
        .iter()
        .enumerate()
        .map(|(i, p)| {
            (
                p.key.to_string(),
                VR_DRILL_PARAMETERS + i as u32,
                p,
                Variability::Fixed,
            )
        })
        .chain(ROCK_PARAMETERS.iter().enumerate().map(|(i, p)| {
            (
                p.key.to_string(),
                VR_ROCK_PARAMETERS + i as u32,
                p,
                Variability::Tunable,
            )
        }))
        .chain((0..sc.rock_profile.layers.len()).flat_map(|l| {
            LAYER_PARAMETERS.iter().enumerate().map(move |(i, p)| {
                let key = format!("rock_profile.layers[{l}].{}", p.key);
                (
                    key,
                    VR_LAYERS + 10 * l as u32 + i as u32,
                    p,
                    Variability::Tunable,
                )
            })
        }));
    for (key, vr, p, variability) in params {
        let start =
            value_of(&doc, &key).ok_or_else(|| format!("the scenario has no numeric `{key}`"))?;
        v.push(Variable {
            name: parameter_name(&key),
            vr,
            causality: Causality::Parameter,
            variability,
            ty: p.ty,
            unit: p.unit,
            description: format!("scenario key `{key}`: {}", p.doc),
            start: Some(start),
            source: Source::Parameter(key),
        });
    }
    Ok(v)
}

fn output_variable(
    name: String,
    vr: u32,
    unit: &'static str,
    ty: Type,
    description: String,
    o: Output,
) -> Variable {
    Variable {
        name,
        vr,
        causality: Causality::Output,
        variability: if ty == Type::UInt64 {
            Variability::Discrete
        } else {
            Variability::Continuous
        },
        ty,
        unit,
        description,
        start: None,
        source: Source::Output(o),
    }
}

/// A parameter's name in the model description: its key with `layers[i]` as `layer_i`
/// (names without brackets import as plain identifiers in Modelica and Simulink).
pub fn parameter_name(key: &str) -> String {
    key.replace("layers[", "layer_").replace(']', "")
}

/// The number at `key` (`--set` syntax) of the scenario document `doc`.
pub fn value_of(doc: &toml::Table, key: &str) -> Option<f64> {
    let mut table = doc;
    let parts: Vec<&str> = key.split('.').collect();
    for (i, part) in parts.iter().enumerate() {
        let value = match part.strip_suffix(']').and_then(|p| p.split_once('[')) {
            Some((name, idx)) => table
                .get(name)?
                .as_array()?
                .get(idx.parse::<usize>().ok()?)?,
            None => table.get(*part)?,
        };
        if i + 1 == parts.len() {
            return value
                .as_float()
                .or_else(|| value.as_integer().map(|n| n as f64));
        }
        table = value.as_table()?;
    }
    None
}

/// The `--set` override that gives `key` the value `x` of type `ty` (integers as integers).
pub fn override_text(key: &str, x: f64, ty: Type) -> String {
    match ty {
        Type::UInt64 => format!("{key}={}", x as u64),
        Type::Float64 => format!("{key}={x:?}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Value references and names are unique (an input and an output of one name would make
    /// lookups by name ambiguous, and the model description invalid).
    #[test]
    fn variable_names_and_value_references_are_unique() {
        let sc = Scenario::default();
        let v = variables(&sc).expect("variables of the default scenario");
        for (i, a) in v.iter().enumerate() {
            for b in &v[i + 1..] {
                assert_ne!(a.name, b.name, "name used twice");
                assert!(
                    a.vr < b.vr,
                    "value references increase: {} then {}",
                    a.vr,
                    b.vr
                );
            }
        }
        let n_layers = sc.rock_profile.layers.len();
        assert_eq!(
            v.len(),
            1 + COMMAND_CHANNELS.len()
                + FIXED_OUTPUTS.len()
                + 2 * sc.drill_string.gauge_positions_m.len()
                + DRILL_PARAMETERS.len()
                + ROCK_PARAMETERS.len()
                + n_layers * LAYER_PARAMETERS.len(),
            "one variable per declaration"
        );
    }
}
