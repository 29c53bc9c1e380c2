//! The estimator in the closed loop on the coupled drill (scenarios/layered.toml, stepped with
//! `Drill::advance`): the gauge strain of every string step, with 1 % gauge noise, streams
//! into the estimator inside an observer, and the example's controller sets the feed from the
//! tracked damping. Checked: every blow struck is estimated in the loop, the command is the
//! law of the latest estimate, and a rerun gives the same estimates and commands bit for bit.
//! The accuracy of the estimates in the coupled run is not asserted: the coupled strain
//! differs from the estimator's string model (docs/model/estimator.md, "In the loop").

#[path = "../examples/estimator_in_loop.rs"]
#[allow(dead_code)]
mod example;

use std::path::PathBuf;

use tophammer::scenario::Scenario;

fn layered() -> Scenario {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/layered.toml");
    Scenario::load(&p, &[]).expect("layered scenario")
}

#[test]
fn the_estimator_runs_in_the_closed_loop_and_the_feed_follows_its_estimate() {
    // 0.3 s: 18 blows at 60 Hz through the soft layer (CI budget: about 10 s in the test
    // profile, the estimator's grid included).
    let sc = layered();
    let p_open = sc.drilling.commands.values_at(0.0).feed_supply_pressure_pa;
    let run = example::drill_with_estimator(&sc, 0.3, true).expect("closed loop");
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
    let again = example::drill_with_estimator(&sc, 0.3, true).expect("rerun");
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
