//! Built-in controllers in closed loop on the layered hole of `scenarios/layered.toml`
//! (issue 5, "Must show").

#[path = "control_support.rs"]
mod support;

use support::run;
use tophammer::control::ControllerKind;
use tophammer::record::Recorder;
use tophammer::scenario::Scenario;
use tophammer::simulator::DRILL_GROUP;
use tophammer::units::BAR;

fn layered() -> Scenario {
    let mut sc = support::scenario("layered.toml", &[]);
    sc.drilling.strain_period_s = 1e-4;
    sc
}

/// Mean of `|x - r|` of a `drill`-group channel over `t >= t0`.
fn mean_abs_error(rec: &Recorder, ch: &str, r: f64, t0: f64) -> f64 {
    let t = rec.time(DRILL_GROUP).unwrap();
    let y = rec.column(DRILL_GROUP, ch).unwrap();
    let e: Vec<f64> = t
        .iter()
        .zip(y)
        .filter(|(t, _)| **t >= t0)
        .map(|(_, y)| (y - r).abs())
        .collect();
    e.iter().sum::<f64>() / e.len() as f64
}

#[test]
fn the_feed_pressure_controller_tracks_its_set_point_across_the_layers() {
    // 0.5 s on the layered hole: the bit crosses from soft into hard rock at about 0.18 s.
    // Open loop, the feed side-A pressure sits near 131 bar (the supply less the valve's drop);
    // with the PI at 100 bar it must hold 100 bar within 1 bar (mean absolute error; 1 % of
    // the set-point, against the 31 bar of open loop) over the last 0.1 s, after the layer
    // change has settled, and the run must cross into the hard layer.
    let mut sc = layered();
    sc.drilling.duration_s = 0.5;
    let (open, r_open) = run(&sc);
    sc.controller.kind = ControllerKind::FeedPressure;
    sc.controller.feed_pressure.setpoint_pa = 100.0 * BAR;
    let (closed, r_closed) = run(&sc);
    let r = 100.0 * BAR;
    let e_open = mean_abs_error(&r_open, "feed.p_a", r, 0.4);
    let e_closed = mean_abs_error(&r_closed, "feed.p_a", r, 0.4);
    assert!(
        e_open > 20.0 * BAR,
        "open loop must be away from the set-point to prove anything: |p_A - r| = {:.2} bar",
        e_open / BAR
    );
    assert!(
        e_closed < 1.0 * BAR,
        "feed pressure tracking error {:.3} bar over 0.4-0.5 s, expected < 1 bar",
        e_closed / BAR
    );
    assert!(
        closed.final_depth_m > 0.016 && open.final_depth_m > 0.016,
        "both runs must reach the hard layer (15 mm): {:.2} mm, {:.2} mm",
        open.final_depth_m * 1e3,
        closed.final_depth_m * 1e3
    );
    assert_eq!(closed.controller_samples, 500, "1 ms samples over 0.5 s");
}
