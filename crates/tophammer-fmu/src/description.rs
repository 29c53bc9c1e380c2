//! `modelDescription.xml` (FMI 3.0) of the FMU of a scenario: co-simulation with FMU state
//! get/set and serialisation, the unit definitions, the log categories, the default
//! experiment (the scenario's duration, its recording period of the `drill` group as the
//! communication step, rounded to whole exchange intervals), `fixedInternalStepSize` = the
//! exchange interval H (the period at which the drill samples its inputs; masters such as
//! fmpy take it as their default communication step), the variables and the model
//! structure (every output and initial unknown; outputs do not depend on the inputs of the
//! same communication point).

use std::fmt::Write;

use tophammer::scenario::Scenario;

use crate::instance::LOG_CATEGORIES;
use crate::units::{unit_for, UNITS};
use crate::variables::{Causality, Type, Variability, Variable};
use crate::MODEL_IDENTIFIER;

/// `s` with the five XML special characters escaped.
fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

/// The model description of the FMU of `sc` (named `name`, `token` its instantiation token).
pub fn model_description(sc: &Scenario, name: &str, token: &str, vars: &[Variable]) -> String {
    let mut x = String::new();
    let d = &sc.drilling;
    let h = d.exchange_period_s;
    let step = (d.drill_period_s / h).round().max(1.0) * h;
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="3.0" modelName="{}" instantiationToken="{}" description="{}" generationTool="tophammer-fmu {}" variableNamingConvention="flat">"#,
        esc(name),
        esc(token),
        esc(&format!(
            "tophammer coupled top-hammer drill: {}",
            sc.scenario.description
        )),
        env!("CARGO_PKG_VERSION"),
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER}" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="true" canSerializeFMUState="true" fixedInternalStepSize="{h:?}" hasEventMode="false" providesIntermediateUpdate="false" canReturnEarlyAfterIntermediateUpdate="false"/>"#
    );
    write_units(&mut x);
    x.push_str("  <LogCategories>\n");
    for (c, doc) in LOG_CATEGORIES {
        let _ = writeln!(
            x,
            r#"    <Category name="{c}" description="{}"/>"#,
            esc(doc)
        );
    }
    x.push_str("  </LogCategories>\n");
    let _ = writeln!(
        x,
        r#"  <DefaultExperiment startTime="0.0" stopTime="{:?}" stepSize="{step:?}"/>"#,
        d.duration_s
    );
    x.push_str("  <ModelVariables>\n");
    for v in vars {
        write_variable(&mut x, v);
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    for v in vars.iter().filter(|v| v.causality == Causality::Output) {
        let _ = writeln!(
            x,
            r#"    <Output valueReference="{}" dependencies=""/>"#,
            v.vr
        );
    }
    for v in vars.iter().filter(|v| v.causality == Causality::Output) {
        let _ = writeln!(x, r#"    <InitialUnknown valueReference="{}"/>"#, v.vr);
    }
    x.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    x
}

fn write_units(x: &mut String) {
    x.push_str("  <UnitDefinitions>\n");
    for u in UNITS {
        let _ = write!(x, r#"    <Unit name="{}"><BaseUnit"#, esc(u.name));
        for (e, sym) in u.base.iter().zip(["kg", "m", "s", "rad"]) {
            if *e != 0 {
                let _ = write!(x, r#" {sym}="{e}""#);
            }
        }
        x.push_str("/>");
        for (n, f) in u.display {
            let _ = write!(x, r#"<DisplayUnit name="{}" factor="{f:?}"/>"#, esc(n));
        }
        x.push_str("</Unit>\n");
    }
    x.push_str("  </UnitDefinitions>\n");
}

fn write_variable(x: &mut String, v: &Variable) {
    let elem = match v.ty {
        Type::Float64 => "Float64",
        Type::UInt64 => "UInt64",
    };
    let causality = match v.causality {
        Causality::Independent => "independent",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Parameter => "parameter",
    };
    let variability = match v.variability {
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    };
    let _ = write!(
        x,
        r#"    <{elem} name="{}" valueReference="{}" description="{}" causality="{causality}" variability="{variability}""#,
        esc(&v.name),
        v.vr,
        esc(&v.description),
    );
    if let (Type::Float64, Some(u)) = (v.ty, unit_for(v.unit)) {
        let _ = write!(x, r#" unit="{}""#, esc(u.name));
    }
    if let Some(s) = v.start {
        match v.ty {
            Type::Float64 => {
                let _ = write!(x, r#" start="{s:?}""#);
            }
            Type::UInt64 => {
                let _ = write!(x, r#" start="{}""#, s as u64);
            }
        }
    }
    x.push_str("/>\n");
}
