//! The coupled drill as a stepper (`Drill::advance`, `Stepper`, `DrillState`): a run split into
//! pieces, or saved to bytes and restored in another process, equals the uninterrupted run
//! bit for bit; the drill on the dense string baseline agrees with the drill on the modal
//! string.

#[path = "control_support.rs"]
mod support;

use std::path::PathBuf;

use support::scenario;
use tophammer::drill_string::{DenseReducedString, DrillStringModel, StringState};
use tophammer::record::Recorder;
use tophammer::scenario::Scenario;
use tophammer::simulator::{
    Drill, DrillState, Observer, Recording, Stepper, DRILL_GROUP, STRAIN_GROUP,
};

/// The layered scenario shortened: a soft first layer of 3 mm (crossed at about 0.1 s, the
/// string re-projected for the hard layer's boundary), 0.2 s, the gauge at 10 us.
fn layered() -> Scenario {
    scenario(
        "layered.toml",
        &[
            "drilling.duration_s=0.2",
            "drilling.strain_period_s=1e-5",
            "rock_profile.layers[0].to_m=0.003",
            "rock_profile.layers[1].from_m=0.003",
        ],
    )
}

/// Advances `state` to `until` interval by interval with the scenario's open-loop schedules
/// (what `Drill::run` does without a controller), through the public step API.
fn step_to(
    drill: &Drill,
    sc: &Scenario,
    stepper: &mut Stepper<tophammer::drill_string::ReducedString>,
    state: &mut DrillState,
    until: f64,
    obs: &mut impl Observer,
) {
    let h = drill.coupling().exchange_period_s;
    while state.t < until - 1e-9 {
        let cmds = sc.drilling.commands.values_at(state.t);
        drill
            .advance(stepper, state, &cmds, state.t + h, obs, None)
            .unwrap();
    }
}

/// Asserts that two states are the same bit for bit (their bytes), showing where they differ.
fn assert_same_state(a: &DrillState, b: &DrillState, what: &str) {
    let (a, b) = (a.to_bytes().unwrap(), b.to_bytes().unwrap());
    if a != b {
        let i = a
            .iter()
            .zip(&b)
            .position(|(x, y)| x != y)
            .unwrap_or(a.len().min(b.len()));
        let show = |v: &[u8]| {
            String::from_utf8_lossy(&v[i.saturating_sub(120)..(i + 80).min(v.len())]).into_owned()
        };
        panic!(
            "{what}: the states differ at byte {i}:\n  {}\n  {}",
            show(&a),
            show(&b)
        );
    }
}

fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

#[test]
fn a_run_stepped_interval_by_interval_equals_the_uninterrupted_run_bit_for_bit() {
    let sc = layered();
    let drill = sc.drill().unwrap();
    let mut a = drill.initial_state().unwrap();
    let mut rec_a = Recorder::in_memory();
    let sum_a = drill
        .run(&mut a, &sc.drilling, &mut rec_a, None, |_| {})
        .unwrap();
    assert!(
        sum_a.boundary_updates >= 1,
        "the shortened layered run must re-project the string (layer change at 3 mm)"
    );
    // the same through the step API, a new stepper every 7 ms (a stepper is scratch only)
    let mut b = drill.initial_state().unwrap();
    let mut rec_b = Recorder::in_memory();
    let d = &sc.drilling;
    let dt = sc.drill_string.time_step_s;
    let mut obs = Recording::new(
        &mut rec_b,
        drill.gauge_count(),
        drill.analyses_blows(),
        (d.strain_period_s, d.drill_period_s, dt),
    )
    .unwrap();
    let mut t = 0.0f64;
    while b.t < d.duration_s - 1e-9 {
        t = (t + 7e-3).min(d.duration_s);
        let mut stepper = Stepper::new(&drill).unwrap();
        step_to(&drill, &sc, &mut stepper, &mut b, t, &mut obs);
    }
    assert_same_state(&a, &b, "the stepped run against the run");
    assert_eq!(sum_a, drill.summary(&b).unwrap());
    for (g, ch) in [
        (STRAIN_GROUP, "string.gauge_0.strain"),
        (STRAIN_GROUP, "string.bit.boundary_force"),
        (DRILL_GROUP, "feed.v"),
        (DRILL_GROUP, "rock.d_axial"),
        ("blows", "wave.reflected_energy"),
    ] {
        assert!(
            same_bits(rec_a.column(g, ch).unwrap(), rec_b.column(g, ch).unwrap()),
            "{g}/{ch}: the stepped run's column differs from the run's"
        );
    }
}

/// Where the child process of the next test reads and writes its states.
const STATE_IN: &str = "TOPHAMMER_TEST_STATE_IN";
const STATE_OUT: &str = "TOPHAMMER_TEST_STATE_OUT";

#[test]
fn a_state_saved_mid_run_and_restored_in_another_process_continues_bit_for_bit() {
    let sc = layered();
    let drill = sc.drill().unwrap();
    let end = sc.drilling.duration_s;
    let mut whole = drill.initial_state().unwrap();
    let mut stepper = Stepper::new(&drill).unwrap();
    step_to(&drill, &sc, &mut stepper, &mut whole, end, &mut ());
    // the split: after the layer change and a re-projection, with a wave window open
    let mut st = drill.initial_state().unwrap();
    let mut stepper = Stepper::new(&drill).unwrap();
    let h = drill.coupling().exchange_period_s;
    loop {
        let next = st.t + h;
        step_to(&drill, &sc, &mut stepper, &mut st, next, &mut ());
        let open = st.waves.as_ref().is_some_and(|w| w.window_open());
        if st.totals.boundary_updates >= 1 && open && st.percussion.blows >= 2 {
            break;
        }
        assert!(st.t < end - 0.05, "no split point found before {} s", st.t);
    }
    let dir = std::env::temp_dir().join(format!("tophammer-stepper-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (input, output) = (dir.join("mid.json"), dir.join("end.json"));
    std::fs::write(&input, st.to_bytes().unwrap()).unwrap();
    let status = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "continues_a_saved_state_in_this_process",
            "--ignored",
        ])
        .env(STATE_IN, &input)
        .env(STATE_OUT, &output)
        .status()
        .unwrap();
    assert!(status.success(), "the child process failed");
    let restored = std::fs::read(&output).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    assert_same_state(
        &DrillState::from_bytes(&restored).unwrap(),
        &whole,
        &format!(
            "restored at t = {} s in another process, against the uninterrupted run",
            st.t
        ),
    );
}

/// The child of the test above: a fresh drill from the scenario, a state from bytes, the rest
/// of the run.
#[test]
#[ignore = "run by a_state_saved_mid_run_and_restored_in_another_process_continues_bit_for_bit"]
fn continues_a_saved_state_in_this_process() {
    let (Some(input), Some(output)) = (std::env::var_os(STATE_IN), std::env::var_os(STATE_OUT))
    else {
        return;
    };
    let sc = layered();
    let drill = sc.drill().unwrap();
    let mut st = DrillState::from_bytes(&std::fs::read(PathBuf::from(input)).unwrap()).unwrap();
    let mut stepper = Stepper::new(&drill).unwrap();
    step_to(
        &drill,
        &sc,
        &mut stepper,
        &mut st,
        sc.drilling.duration_s,
        &mut (),
    );
    std::fs::write(PathBuf::from(output), st.to_bytes().unwrap()).unwrap();
}

#[test]
fn a_state_of_another_format_or_not_a_state_is_refused_with_a_message() {
    let parse = |b: &[u8]| DrillState::<StringState>::from_bytes(b).map(|_| ());
    let e = parse(b"{\"format\":\"x\"}").unwrap_err();
    assert!(e.to_string().contains("not a drill state"), "{e}");
    let e = parse(b"{\"format\":\"tophammer-drill-state-0\",\"state\":{}}").unwrap_err();
    assert!(e.to_string().contains("drill state"), "{e}");
}

#[test]
fn the_drill_on_the_dense_string_agrees_with_the_drill_on_the_modal_string() {
    // The paper scenario to 0.4 s (the boundary's d varies from 0.3 s: with re-projections
    // beyond 1 % of change, and the remainder below), gauge at 10 us. The dense baseline steps x <- Phi x + Gamma u with the same modes; both are
    // exact discretisations of one model, so they differ by rounding only: the dense
    // product's error, about 1e-15 relative per step, accumulates over 4e5 damped steps to
    // 1e-9 of the peak at most (measured 5e-12 on both channels).
    let sc = scenario(
        "paper.toml",
        &[
            "drilling.duration_s=0.4",
            "drilling.strain_period_s=1e-5",
            "drilling.boundary_update_rel=0.01",
        ],
    );
    let model = DrillStringModel::new(&sc.drill_string).unwrap();
    let modal = sc.drill().unwrap();
    let dense = sc
        .drill_on(DenseReducedString::from_model(&model).unwrap(), &model)
        .unwrap();
    let (mut ra, mut rb) = (Recorder::in_memory(), Recorder::in_memory());
    let mut st = modal.initial_state().unwrap();
    let sa = modal
        .run(&mut st, &sc.drilling, &mut ra, None, |_| {})
        .unwrap();
    let mut st = dense.initial_state().unwrap();
    let sb = dense
        .run(&mut st, &sc.drilling, &mut rb, None, |_| {})
        .unwrap();
    assert!(
        sa.boundary_updates >= 1 && sa.boundary_updates == sb.boundary_updates,
        "re-projections: modal {}, dense {}",
        sa.boundary_updates,
        sb.boundary_updates
    );
    assert_eq!(sa.blows, sb.blows);
    for ch in ["string.gauge_0.strain", "string.bit.boundary_force"] {
        let (a, b) = (
            ra.column(STRAIN_GROUP, ch).unwrap(),
            rb.column(STRAIN_GROUP, ch).unwrap(),
        );
        let peak = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let worst = a
            .iter()
            .zip(b)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        assert!(
            worst <= 1e-9 * peak,
            "{ch}: dense and modal drills differ by {worst:.3e} (peak {peak:.3e}), tolerance 1e-9 of the peak"
        );
    }
    let rel = |a: f64, b: f64| (a - b).abs() / a.abs().max(1e-30);
    for (name, a, b) in [
        ("rock energy", sa.rock_energy_j, sb.rock_energy_j),
        (
            "percussion energy",
            sa.percussion_energy_j,
            sb.percussion_energy_j,
        ),
        ("final depth", sa.final_depth_m, sb.final_depth_m),
    ] {
        assert!(
            rel(a, b) < 1e-9,
            "{name}: modal {a}, dense {b}, tolerance 1e-9 relative"
        );
    }
}

#[allow(dead_code)]
#[path = "../examples/step_by_step.rs"]
mod step_example;

#[test]
fn the_step_by_step_example_backs_off_the_feed_as_its_law_says() {
    // The anti-jamming scenario's hard band raises the rotation pressure: the example's loop
    // must stay within its law's [60, 160] bar, back off at least once, and give the same
    // bits when run again (determinism of the step API).
    let sc = scenario("anti_jamming.toml", &["drilling.duration_s=0.3"]);
    let (sum, p) = step_example::drill_stepwise(&sc, 0.3).unwrap();
    let bar = tophammer::units::BAR;
    assert_eq!(p.len(), 300, "one command per 1 ms step");
    assert!(p.iter().all(|&x| (60.0 * bar..=160.0 * bar).contains(&x)));
    assert!(
        p.iter().any(|&x| x < 159.0 * bar),
        "the rotation pressure never exceeded 60.5 bar: the law was never exercised"
    );
    assert!(sum.blows > 10 && sum.final_depth_m > 0.0);
    let (again, q) = step_example::drill_stepwise(&sc, 0.3).unwrap();
    assert_eq!(sum, again);
    assert!(same_bits(&p, &q));
}
