//! The estimator in the closed loop on the coupled drill (scenarios/layered.toml, stepped with
//! `Drill::advance`): the gauge strain of every string step, with 1 % gauge noise, streams
//! into the estimator inside an observer, and the example's controller sets the feed from the
//! tracked damping. Checked: every blow struck is estimated in the loop, the command is the
//! law of the latest estimate, and a rerun gives the same estimates and commands bit for bit.
//! The first blow's `d` in the coupled paper and layered runs is checked against the rock
//! under the bit (the noise-free bias target), and the observer's stream against the
//! string's steps (one sample per step: a repeated sample stretched the signal and biased the
//! estimates). The later blows' accuracy is not asserted (docs/model/estimator.md).

#[path = "../examples/estimator_in_loop.rs"]
#[allow(dead_code)]
mod example;

use std::path::PathBuf;

use tophammer::scenario::Scenario;

fn bundled(name: &str) -> Scenario {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    Scenario::load(&p, &[]).expect("bundled scenario")
}

fn layered() -> Scenario {
    bundled("layered.toml")
}

#[test]
fn the_estimator_runs_in_the_closed_loop_and_the_feed_follows_its_estimate() {
    // 0.3 s: 18 blows at 60 Hz through the soft layer (CI budget: about 10 s in the test
    // profile, the estimator's grid included).
    let sc = layered();
    let p_open = sc.drilling.commands.values_at(0.0).feed_supply_pressure_pa;
    let run =
        example::drill_with_estimator(&sc, 0.3, true, example::GAUGE_NOISE).expect("closed loop");
    let (blows, log) = (run.summary.blows, &run.log);
    // the last blow's record may still be open at the end of the run
    assert!(
        log.len() as u64 + 1 >= blows && log.len() as u64 <= blows,
        "blows struck {blows}, estimated {}",
        log.len()
    );
    for b in log {
        let e = &b.estimate;
        assert!(
            e.model.d_n_s_per_m.is_finite() && e.model.d_std_n_s_per_m > 0.0,
            "blow at {} s: d {:e}, std {:e}",
            e.t_s,
            e.model.d_n_s_per_m,
            e.model.d_std_n_s_per_m
        );
    }
    let last = log.last().expect("estimates").estimate.tracked.d_n_s_per_m;
    let want = example::feed_supply_for(p_open, last);
    let got = *run.commanded.last().expect("commands");
    assert_eq!(
        got, want,
        "the last command {got:e} Pa is not the law of the last tracked d {last:e} ({want:e} Pa)"
    );
    assert!(
        run.commanded.iter().any(|&p| p != p_open),
        "the closed loop never moved the feed from {p_open:e} Pa"
    );
    let again = example::drill_with_estimator(&sc, 0.3, true, example::GAUGE_NOISE).expect("rerun");
    let same = again.log.len() == log.len()
        && again
            .log
            .iter()
            .zip(log)
            .all(|(a, b)| a.estimate == b.estimate);
    assert!(same, "a rerun gave other estimates");
    assert_eq!(
        again.commanded, run.commanded,
        "a rerun gave other commands"
    );
}

#[test]
fn the_first_coupled_blow_gives_d_without_bias_on_noise_free_strain() {
    // The target, no bias above 1 % on noise-free data, on the coupled drill's own
    // gauge strain for a blow into a string at rest (the first: no feed force yet, no earlier
    // ringing): the paper scenario (Table I's boundary) and the layered one (its soft layer).
    // Measured +0.07 % and +0.10 %; the later blows are not yet within it (docs/model/
    // estimator.md, "In the coupled run").
    for (name, truth) in [("paper.toml", 4.63e6), ("layered.toml", 1.5e6)] {
        let run =
            example::drill_with_estimator(&bundled(name), 3e-3, false, 0.0).expect("open loop");
        let b = run.log.first().expect("the first blow estimated");
        let d = b.estimate.model.d_n_s_per_m;
        assert_eq!(b.truth[1], truth, "{name}: the rock under the bit");
        assert!(
            (d / truth - 1.0).abs() < 0.01,
            "{name}: first blow's d {d:.5e} N s/m against the rock's {truth:.5e} (tolerance 1 %)"
        );
    }
}

#[test]
fn an_observer_receives_each_string_step_once() {
    // Sampling: an observer that wants every row gets one per string step, at (n + 1) dt
    // after the state at 0, across exchange intervals and advance calls (the estimator
    // counts samples for its time base). 2 ms of the paper scenario in 0.5 ms calls.
    struct Times(Vec<f64>);
    impl tophammer::simulator::Observer for Times {
        fn string_row_due(&self, _: f64) -> bool {
            true
        }
        fn string_row(&mut self, t: f64, _: &[f64]) -> Result<(), tophammer::error::SimError> {
            self.0.push(t);
            Ok(())
        }
    }
    let sc = bundled("paper.toml");
    let drill = sc.drill().expect("drill");
    let mut stepper = tophammer::simulator::Stepper::new(&drill).expect("stepper");
    let mut state = drill.initial_state().expect("state");
    let cmds = sc.drilling.commands.values_at(0.0);
    let mut obs = Times(Vec::new());
    for i in 1..=4 {
        drill
            .advance(
                &mut stepper,
                &mut state,
                &cmds,
                0.5e-3 * i as f64,
                &mut obs,
                None,
            )
            .expect("advance");
    }
    let dt = sc.drill_string.time_step_s;
    let steps = (2e-3 / dt).round() as usize;
    assert_eq!(
        obs.0.len(),
        steps + 1,
        "rows for {steps} steps and the initial state"
    );
    for (n, t) in obs.0.iter().enumerate() {
        // the row times are step counts times dt: rounding only
        assert!(
            (t - n as f64 * dt).abs() < 1e-9 * dt.max(*t),
            "row {n} at {t:e} s, expected {:e} s",
            n as f64 * dt
        );
    }
}
