//! The controller's record and plot (issue 24): with a controller in the loop a run writes the
//! `control` group (what the controller measured, its set points, the commands) and
//! `control.png`; without one, neither.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Runs `tophammer run` on the bundled anti-jamming scenario with `sets`; its folder.
fn run(tag: &str, sets: &[&str]) -> PathBuf {
    let out = std::env::temp_dir().join(format!("tophammer-ctlplot-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/anti_jamming.toml");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_tophammer"));
    cmd.arg("run").arg(scenario).arg("--out").arg(&out);
    for s in sets {
        cmd.args(["--set", s]);
    }
    let res = cmd.output().expect("run tophammer");
    assert!(
        res.status.success(),
        "run failed: {}",
        String::from_utf8_lossy(&res.stderr)
    );
    out
}

/// A CSV's header and rows.
fn csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

fn column(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column `{name}` in {header:?}"))
}

#[test]
fn a_controlled_run_records_and_plots_what_its_controller_measured_aimed_at_and_commanded() {
    // 0.1 s of the anti-jamming scenario: the rotation pressure crosses its 115 bar set point
    // at about 0.09 s, so the outer loop starts lowering the feed set point and the command
    // moves (docs/scenario.md, the `control` group).
    let out = run("on", &["drilling.duration_s=0.1", "output.svg=true"]);
    let (h, rows) = csv(&out.join("control.csv"));
    let (hd, drill) = csv(&out.join("drill.csv"));
    let meas_r = column(&h, "control.measured.rotation_pressure_a_pa [Pa]");
    let sp_r = column(&h, "control.set_point.rotation_pressure_a_pa [Pa]");
    let meas_f = column(&h, "control.measured.feed_pressure_a_pa [Pa]");
    let sp_f = column(&h, "control.set_point.feed_pressure_a_pa [Pa]");
    let cmd = column(&h, "control.command.feed_supply_pressure_pa [Pa]");
    let (d_r, d_f) = (
        column(&hd, "rotation.p_a [Pa]"),
        column(&hd, "feed.p_a [Pa]"),
    );
    // one row per 1 ms sample (controller.sample_period_s's default)
    assert_eq!(rows.len(), 100, "control rows over 0.1 s at 1 ms");
    let mut crossed = false;
    let mut matched = 0;
    for r in &rows {
        // ideal sensors (no delay, no noise) sampled at the controller's instants read the plant
        // itself: the drill group's values at the same time, exactly (the same numbers)
        if let Some(d) = drill.iter().find(|d| d[0] == r[0]) {
            assert_eq!(
                r[meas_r], d[d_r],
                "measured rotation pressure at t = {}",
                r[0]
            );
            assert_eq!(r[meas_f], d[d_f], "measured feed pressure at t = {}", r[0]);
            matched += 1;
        }
        assert_eq!(
            r[sp_r], 115.0e5,
            "the outer set point is the scenario's, at t = {}",
            r[0]
        );
        // the cascade: until the rotation pressure first exceeds its set point, the outer PI
        // sits at its upper limit (anti-windup), so the feed set point is its maximum
        crossed |= r[meas_r] > r[sp_r];
        if !crossed {
            assert_eq!(
                r[sp_f], 125.0e5,
                "feed set point before the crossing, t = {}",
                r[0]
            );
        }
        assert!(
            (40.0e5..=125.0e5).contains(&r[sp_f]),
            "feed set point {} Pa outside [40, 125] bar at t = {}",
            r[sp_f],
            r[0]
        );
    }
    assert!(
        matched >= 10,
        "only {matched} control rows at drill-row times"
    );
    assert!(
        crossed,
        "the rotation pressure never crossed its set point in 0.1 s"
    );
    let last = rows.last().unwrap();
    assert!(
        last[sp_f] < 125.0e5 && last[cmd] < rows[0][cmd],
        "after the crossing the feed set point ({} Pa) and the command ({} Pa, from {} Pa) fall",
        last[sp_f],
        last[cmd],
        rows[0][cmd]
    );
    assert!(out.join("control.png").exists(), "missing control.png");
    let svg = std::fs::read_to_string(out.join("control.svg")).expect("control.svg");
    for text in [
        "anti_jamming (overridden: drilling.duration_s=0.1): what the controller measured, its set points and its commands",
        "rotation_pressure_a_pa [bar]",
        "feed_pressure_a_pa [bar]",
        "feed_supply_pressure_pa [bar]",
        "measured",
        "set point",
        "commanded",
        "t [s]",
    ] {
        assert!(svg.contains(text), "control.svg lacks the text `{text}`");
    }
    // the commands the run did not change (valves, percussion) get no panel
    assert!(
        !svg.contains("feed_valve ["),
        "control.svg has a panel for the unchanged feed valve"
    );
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn an_open_loop_run_writes_no_control_record_or_plot() {
    let out = run(
        "off",
        &["drilling.duration_s=0.005", "controller.kind=\"none\""],
    );
    for f in ["control.csv", "control.png"] {
        assert!(!out.join(f).exists(), "open loop wrote {f}");
    }
    assert!(out.join("drill.csv").exists(), "missing drill.csv");
    std::fs::remove_dir_all(&out).ok();
}
