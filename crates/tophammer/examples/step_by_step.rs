//! The drill driven step by step from outside, as a Python or FMI master drives it: the
//! example owns the loop (no `Controller` trait). Every 1 ms it reads what the sensors
//! measured and chooses the next commands: the feed supply pressure backed off in proportion
//! to the rotation pressure above 60 bar (a simple anti-jamming law), then it advances the
//! drill by that 1 ms with `Drill::advance`.
//!
//! `tests/drill_stepper.rs` runs `drill_stepwise` through the library; `cargo run --example
//! step_by_step` runs it on the paper scenario.

use tophammer::control::CommandValues;
use tophammer::scenario::Scenario;
use tophammer::simulator::{DrillSummary, Stepper, StopReason};
use tophammer::units::BAR;

/// The feed supply pressure the law requests at rotation pressure `p_rot` \[Pa\]: 160 bar,
/// less 2 bar per bar of rotation pressure above 60 bar, at least 60 bar.
pub fn feed_supply_for(p_rot: f64) -> f64 {
    (160.0 * BAR - 2.0 * (p_rot - 60.0 * BAR).max(0.0)).max(60.0 * BAR)
}

/// Drills `scenario` for `duration_s` \[s\] in steps of 1 ms with the law above; returns the
/// summary and the feed supply pressures commanded, one per step \[Pa\].
pub fn drill_stepwise(
    scenario: &Scenario,
    duration_s: f64,
) -> Result<(DrillSummary, Vec<f64>), Box<dyn std::error::Error>> {
    let drill = scenario.drill()?;
    let mut stepper = Stepper::new(&drill)?;
    let mut state = drill.initial_state()?;
    let mut cmds: CommandValues = scenario.drilling.commands.values_at(0.0);
    let mut commanded = Vec::new();
    let period = 1e-3;
    while state.t < duration_s - 1e-9 {
        let until = (state.t + period).min(duration_s);
        let report = drill.advance(&mut stepper, &mut state, &cmds, until, &mut (), None)?;
        if report.reason != StopReason::Reached {
            break;
        }
        // the sensors' reading at the end of the step decides the next step's commands
        cmds.feed_supply_pressure_pa = feed_supply_for(report.readings.rotation_pressure_a_pa);
        commanded.push(cmds.feed_supply_pressure_pa);
    }
    Ok((drill.summary(&state)?, commanded))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper.toml");
    let sc = Scenario::load(&path, &[])?;
    let (sum, p) = drill_stepwise(&sc, 0.3)?;
    println!(
        "0.3 s: {:.2} mm deep, {} blows; feed supply {:.0} to {:.0} bar",
        sum.final_depth_m * 1e3,
        sum.blows,
        p.iter().cloned().fold(f64::INFINITY, f64::min) / BAR,
        p.iter().cloned().fold(0.0, f64::max) / BAR
    );
    Ok(())
}
