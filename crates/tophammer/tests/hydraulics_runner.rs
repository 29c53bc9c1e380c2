//! The standalone runner: scenario parsing, signals, CSV output.

#[path = "hydraulics_support.rs"]
mod support;

use std::path::Path;
use support::assert_close;
use tophammer::hydraulics::runner::CircuitsParams;
use tophammer::hydraulics::*;

#[test]
fn signals_give_constants_steps_and_interpolated_series() {
    assert_eq!(Signal::Constant(3.0).value_at(7.0), 3.0);
    let s = Signal::Steps(vec![[0.5, 1.0], [1.0, -1.0]]);
    assert_eq!(
        [
            s.value_at(0.0),
            s.value_at(0.5),
            s.value_at(0.99),
            s.value_at(2.0)
        ],
        [1.0, 1.0, 1.0, -1.0]
    );
    let s = Signal::Series(vec![[0.0, 0.0], [2.0, 4.0]]);
    assert_close("series midpoint", s.value_at(0.5), 1.0, 0.0, 1e-15);
    assert_eq!(
        [s.value_at(-1.0), s.value_at(3.0)],
        [0.0, 4.0],
        "held at the ends"
    );
}

#[test]
fn csv_time_series_is_read_with_its_header() {
    let dir = std::env::temp_dir().join(format!("tophammer_hyd_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("cmd.csv"), "t [s],value [-]\n0,0\n0.1,0.5\n").unwrap();
    let mut c = CircuitCommands {
        feed_valve: Signal::CsvFile("cmd.csv".into()),
        ..Default::default()
    };
    c.resolve_files(&dir).unwrap();
    assert_eq!(c.feed_valve, Signal::Series(vec![[0.0, 0.0], [0.1, 0.5]]));
    std::fs::write(dir.join("bad.csv"), "time,value\n0,0\n").unwrap();
    let mut c = CircuitCommands {
        feed_valve: Signal::CsvFile("bad.csv".into()),
        ..Default::default()
    };
    assert!(
        c.resolve_files(&dir).is_err(),
        "a wrong header must be refused"
    );
    let unresolved = CircuitCommands {
        feed_valve: Signal::CsvFile("x.csv".into()),
        ..Default::default()
    };
    assert!(
        run_circuits(&CircuitsParams::default(), &unresolved, 0.01, 1e-3).is_err(),
        "unloaded file refused"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn example_scenario_runs_and_writes_csv_with_units() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/circuits.toml");
    let mut sc = tophammer::scenario::Scenario::load(&path, &[])
        .unwrap()
        .circuits;
    sc.t_end_s = 0.5; // keep the test short; the scenario's own length is 2 s
    let run = sc.run().unwrap();
    assert_eq!(run.t.len(), 501, "samples at 0, 1 ms, ..., 0.5 s");
    let mut buf = Vec::new();
    write_csv_to(&run, &mut buf).unwrap();
    let text = String::from_utf8(buf).unwrap();
    let header = text.lines().next().unwrap();
    assert!(
        header.starts_with("t [s],feed.p_s [Pa],"),
        "header: {header}"
    );
    for ch in [
        "feed.x [m]",
        "feed.v [m/s]",
        "feed.spool [-]",
        "rotation.speed [rad/s]",
        "rotation.torque [N m]",
        "feed.q_a [m^3/s]",
    ] {
        assert!(header.contains(ch), "header lacks {ch}");
    }
    assert_eq!(text.lines().count(), 502);
    // the rotation valve opened at 0.1 s: the motor turns by 0.5 s; the feed valve at 0.2 s
    let w = run.column("rotation.speed").unwrap();
    let v = run.column("feed.v").unwrap();
    assert!(
        w[500] > 5.0 && v[500] > 0.01,
        "speed {} rad/s and feed {} m/s at 0.5 s",
        w[500],
        v[500]
    );
    // spool waits for the 10 ms delay after the 0.1 s step
    let s = run.column("rotation.spool").unwrap();
    assert_eq!(s[109], 0.0, "spool before the delay has elapsed");
    assert!(s[112] > 0.0, "spool moving after the delay");
}

#[test]
fn unknown_keys_are_refused() {
    let err = CircuitScenario::from_toml_str("t_end_s = 1.0\nbogus_key = 2\n", Path::new("x.toml"));
    assert!(err.is_err(), "an unknown key must be refused");
}
