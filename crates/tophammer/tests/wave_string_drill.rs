//! The coupled drill on the wave string (issue 20): `drill_string.model` selects the builder,
//! and a run on the wave string, re-projected for a new rock layer and split by a state saved
//! to bytes, continues bit for bit.

#[path = "control_support.rs"]
mod support;

use support::scenario;
use tophammer::drill_string::WaveString;
use tophammer::scenario::Scenario;
use tophammer::simulator::{Drill, DrillState, Stepper};

/// The layered scenario shortened: a soft first layer of 3 mm crossed at about 0.1 s, so the
/// string is re-projected. Undamped: the loss filters (about 600 taps per rod end) make a
/// damped run 15 times slower in the test profile (6 s), and they are part of the model, not
/// of the state that is split.
fn layered(model: &str) -> Scenario {
    scenario(
        "layered.toml",
        &[
            &format!("drill_string.model=\"{model}\""),
            "drill_string.rayleigh.alpha_per_s=0",
            "drill_string.rayleigh.beta_s=0",
            "drilling.duration_s=0.2",
            "drilling.strain_period_s=1e-5",
            "rock_profile.layers[0].to_m=0.003",
            "rock_profile.layers[1].from_m=0.003",
        ],
    )
}

#[test]
fn the_model_key_selects_the_builder_and_each_refuses_the_other() {
    let wave = layered("wave");
    let e = wave.drill().map(|_| ()).unwrap_err().to_string();
    assert!(
        e.contains("drill_string.model") && e.contains("wave_drill"),
        "the FE builder on model = wave: {e}"
    );
    assert!(
        wave.wave_drill().is_ok(),
        "the wave builder on model = wave"
    );
    let fe = layered("fe_modal");
    let e = fe.wave_drill().map(|_| ()).unwrap_err().to_string();
    assert!(
        e.contains("drill_string.model") && e.contains("Scenario::drill"),
        "the wave builder on model = fe_modal: {e}"
    );
}

/// Advances `state` to `until` with the scenario's open-loop schedules.
fn step_to(
    drill: &Drill<WaveString>,
    sc: &Scenario,
    stepper: &mut Stepper<WaveString>,
    state: &mut DrillState<tophammer::drill_string::WaveState>,
    until: f64,
) {
    let h = drill.coupling().exchange_period_s;
    while state.t < until - 1e-9 {
        let cmds = sc.drilling.commands.values_at(state.t);
        drill
            .advance(stepper, state, &cmds, state.t + h, &mut (), None)
            .unwrap();
    }
}

#[test]
fn a_wave_drill_run_split_by_a_saved_state_equals_the_whole_run_bit_for_bit() {
    let sc = layered("wave");
    let drill = sc.wave_drill().unwrap();
    let end = sc.drilling.duration_s;
    let mut whole = drill.initial_state().unwrap();
    let mut stepper = Stepper::new(&drill).unwrap();
    step_to(&drill, &sc, &mut stepper, &mut whole, end);
    // split after the layer change, restored from bytes into a new stepper
    let mut first = drill.initial_state().unwrap();
    step_to(&drill, &sc, &mut stepper, &mut first, 0.13);
    let bytes = first.to_bytes().unwrap();
    let mut second = DrillState::from_bytes(&bytes).unwrap();
    let mut stepper = Stepper::new(&drill).unwrap();
    step_to(&drill, &sc, &mut stepper, &mut second, end);
    let s = drill.summary(&whole).unwrap();
    assert!(
        s.boundary_updates >= 1 && s.blows >= 5,
        "the run must cross the layer ({} boundary updates) and strike ({} blows)",
        s.boundary_updates,
        s.blows
    );
    assert!(
        whole.to_bytes().unwrap() == second.to_bytes().unwrap(),
        "the split run's state differs from the whole run's"
    );
}
