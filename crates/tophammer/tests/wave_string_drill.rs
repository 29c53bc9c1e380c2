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

/// The paper scenario on the wave string for 50 ms (two blows), with `extra` overrides.
fn paper_wave(extra: &[&str]) -> Scenario {
    let mut o = vec![
        "drill_string.model=\"wave\"",
        "drilling.duration_s=0.05",
        "drilling.strain_period_s=1e-3",
    ];
    o.extend_from_slice(extra);
    scenario("paper.toml", &o)
}

/// Runs `sc` on the wave string, recording in memory.
fn run_wave(sc: &Scenario) -> tophammer::simulator::DrillSummary {
    let mut rec = tophammer::record::Recorder::in_memory();
    let drill = sc.wave_drill().unwrap();
    sc.run_on(&drill, &mut rec, None, None, |_| {}).unwrap().0
}

#[test]
fn energy_balance_on_the_undamped_wave_string_dissipates_nothing() {
    // W_perc + W_feed = W_rock + E_string with nothing dissipated: the drill end and the
    // junctions pass the held waves on exactly, the bit end loses the variance of its wave
    // within a step ((k dt/(Z + d))^2 / 12 = 3e-10 of the damper's work) and the rock's
    // work per step is exact for the wave string (StringModel::rock_work_step); measured
    // 7e-9 J of 747 J: 1e-9 of the work
    let s = run_wave(&paper_wave(&[
        "drill_string.rayleigh.alpha_per_s=0",
        "drill_string.rayleigh.beta_s=0",
    ]));
    let w = s.percussion_energy_j + s.feed_work_j;
    eprintln!(
        "undamped wave string: dissipation {:e} J of the work {w} J",
        s.rayleigh_dissipation_j
    );
    assert!(s.blows >= 2 && s.string_energy_j > 0.0, "{} blows", s.blows);
    assert!(
        s.rayleigh_dissipation_j.abs() <= 1e-9 * w,
        "dissipation on the undamped wave string {:e} J, expected 0 +- 1e-9 of the work \
         {w:.4} J (W_rock {:.4} J, E_string {:.4} J)",
        s.rayleigh_dissipation_j,
        s.rock_energy_j,
        s.string_energy_j
    );
}

#[test]
fn energy_balance_on_the_damped_wave_string_is_checked_and_matches_the_fe_string() {
    // Table I's damping: the run's balance check applies on the wave string (it passed: the
    // dissipation never fell) and the split of the work agrees with the FE string's (the
    // default 90 elements and 50 axial modes: their gauge stress differs by some 1e-2,
    // docs/model/wave.md; the fractions within 0.01, measured 0.004)
    let sc = paper_wave(&[]);
    let wave = run_wave(&sc);
    let mut fe_sc = sc.clone();
    fe_sc.drill_string.model = tophammer::drill_string::StringModelKind::FeModal;
    let mut rec = tophammer::record::Recorder::in_memory();
    let (fe, _) = fe_sc.run(&mut rec, None, None, |_| {}).unwrap();
    eprintln!(
        "fractions, wave vs FE: Rayleigh {} / {}, rock {} / {}, string {} / {}",
        wave.rayleigh_dissipation_fraction,
        fe.rayleigh_dissipation_fraction,
        wave.rock_work_fraction,
        fe.rock_work_fraction,
        wave.string_energy_fraction,
        fe.string_energy_fraction
    );
    for (what, w, f) in [
        (
            "Rayleigh dissipation fraction",
            wave.rayleigh_dissipation_fraction,
            fe.rayleigh_dissipation_fraction,
        ),
        (
            "rock work fraction",
            wave.rock_work_fraction,
            fe.rock_work_fraction,
        ),
        (
            "string energy fraction",
            wave.string_energy_fraction,
            fe.string_energy_fraction,
        ),
    ] {
        assert!(
            (w - f).abs() <= 0.01,
            "{what}: wave string {w:.4}, FE string {f:.4}, tolerance 0.01"
        );
    }
    assert!(
        wave.rayleigh_dissipation_fraction > 0.3,
        "wave string's Rayleigh fraction {:.4}: with beta = 1.56e-6 s most is dissipated",
        wave.rayleigh_dissipation_fraction
    );
}

#[test]
fn energy_created_from_nothing_on_the_wave_string_stops_the_run() {
    // fault injection: at 10.2 ms the string's waves and filter states are multiplied by 30
    // (900 times the energy, out of nothing); the balance check, live on the wave string,
    // stops the run within its 1 ms period
    let sc = paper_wave(&["drilling.duration_s=0.02"]);
    let drill = sc.wave_drill().unwrap();
    let mut stepper = Stepper::new(&drill).unwrap();
    let mut state = drill.initial_state().unwrap();
    let cmds = sc.drilling.commands.values_at(0.0);
    drill
        .advance(&mut stepper, &mut state, &cmds, 0.0102, &mut (), None)
        .unwrap();
    let copy = state.string.clone();
    let model = drill.base_string();
    tophammer::drill_string::StringModel::add_scaled(&**model, &mut state.string, &copy, 29.0);
    let e = drill
        .advance(&mut stepper, &mut state, &cmds, 0.0125, &mut (), None)
        .unwrap_err();
    assert!(
        matches!(&e, tophammer::error::SimError::Runaway { quantity, t, .. }
            if quantity.contains("energy balance") && *t <= 0.0111),
        "expected the energy balance to stop the run by 11.1 ms: {e}"
    );
}
