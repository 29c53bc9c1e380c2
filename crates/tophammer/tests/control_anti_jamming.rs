//! The anti-jamming controller (rotation-pressure-controlled feed) in closed loop on the hole of
//! `scenarios/anti_jamming.toml`: soft rock, then a hard band (issue 5, "Must show").

#[path = "control_support.rs"]
mod support;

use support::{run, scenario};
use tophammer::control::ControllerKind;
use tophammer::record::Recorder;
use tophammer::simulator::DRILL_GROUP;
use tophammer::units::BAR;

/// The last value of a `drill`-group channel.
fn last(rec: &Recorder, ch: &str) -> f64 {
    *rec.column(DRILL_GROUP, ch).unwrap().last().unwrap()
}

#[test]
fn anti_jamming_keeps_the_rotation_pressure_under_its_limit_in_hard_rock() {
    // 0.45 s from 8 mm depth: soft rock, then the hard band (15-30 mm, 5 mm of mixed face),
    // with the bit's thrust friction mu_t = 0.2. Open loop (the default commands: feed side-A
    // pressure 131 bar) the rotation pressure climbs to about 144 bar in the hard band; the
    // rig's jamming limit here is 135 bar. With the controller (set-point 115 bar, feed
    // set-point 125 bar backed off down to 40 bar) it must stay below 135 bar over the whole
    // run (it peaks near 129 bar while the feed decompresses at a few hundred bar/s), the
    // feed must have backed off (below 80 bar at the end), and both runs must be in the hard
    // band at the end (> 17 mm), so the comparison is made where the rock is hard.
    let limit = 135.0 * BAR;
    let (open, r_open) = run(&scenario(
        "anti_jamming.toml",
        &["controller.kind=\"none\""],
    ));
    let sc = scenario("anti_jamming.toml", &[]);
    assert_eq!(sc.controller.kind, ControllerKind::AntiJamming);
    let (closed, r_closed) = run(&sc);
    assert!(
        open.peak_rotation_pressure_pa > limit,
        "open loop must exceed the limit to prove anything: {:.1} bar",
        open.peak_rotation_pressure_pa / BAR
    );
    assert!(
        closed.peak_rotation_pressure_pa < limit,
        "anti-jamming: peak rotation pressure {:.1} bar, limit {:.0} bar (open loop {:.1} bar)",
        closed.peak_rotation_pressure_pa / BAR,
        limit / BAR,
        open.peak_rotation_pressure_pa / BAR
    );
    let p_feed = last(&r_closed, "feed.p_a");
    assert!(
        p_feed < 80.0 * BAR && last(&r_open, "feed.p_a") > 120.0 * BAR,
        "the feed must have backed off: {:.1} bar (open loop {:.1} bar)",
        p_feed / BAR,
        last(&r_open, "feed.p_a") / BAR
    );
    for (name, s) in [("open", &open), ("closed", &closed)] {
        assert!(
            s.final_depth_m > 0.017,
            "{name} loop must end in the hard band: {:.2} mm",
            s.final_depth_m * 1e3
        );
    }
}
