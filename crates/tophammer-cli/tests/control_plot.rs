//! The plots of `tophammer run` besides Figs. 8-10. The controller's record and plot (issue
//! 24): with a controller in the loop a run writes the `control` group (what the controller
//! measured, its set points, the commands) and `control.png`; without one, neither. A blow's
//! plots (issue 21): `blow_loop.png` (the force-penetration loop) and `hammer_motion.png`
//! (the piston, shank, bit and body) for a run with the piston and the indentation law,
//! checked through their SVGs' text (titles, panels, axis units, legends); none for the paper
//! scenario, whose strain group has no motion channels.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Runs `tophammer run` on the bundled anti-jamming scenario with `sets`; its folder.
fn run(tag: &str, sets: &[&str]) -> PathBuf {
    run_scenario("anti_jamming.toml", tag, sets)
}

/// Runs `tophammer run` on the bundled `name` with `sets` (`tag` names its folder); its
/// folder.
fn run_scenario(name: &str, tag: &str, sets: &[&str]) -> PathBuf {
    let out = std::env::temp_dir().join(format!("tophammer-ctlplot-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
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

#[test]
fn a_hammer_rock_run_plots_its_last_blows_loop_and_motion() {
    // two strikes (0 and 16.7 ms): the first blow is the last complete one
    let sets = [
        "drilling.duration_s=0.02",
        "drilling.strain_period_s=1e-5",
        "output.svg=true",
        "output.csv=false",
    ];
    let out = run_scenario("hammer_rock.toml", "blow", &sets);
    let expect = [
        (
            "blow_loop",
            &[
                "force-penetration loop of one blow",
                "force [kN]",
                "penetration below the hole bottom [mm]",
                "bit-rock force (permanent indentation ",
            ][..],
        ),
        (
            "hammer_motion",
            &[
                "piston, shank and body motion over one blow",
                "position [mm]",
                "body position [mm]",
                "time since the blow [ms]",
                "piston (impact face)",
                "shank (drill end)",
                "rock-drill body",
            ][..],
        ),
    ];
    for (file, texts) in expect {
        assert!(
            out.join(format!("{file}.png")).exists(),
            "missing {file}.png"
        );
        let svg = std::fs::read_to_string(out.join(format!("{file}.svg")))
            .unwrap_or_else(|e| panic!("{file}.svg: {e}"));
        for text in texts {
            assert!(svg.contains(text), "{file}.svg lacks the text `{text}`");
        }
    }
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn the_paper_run_has_no_blow_plots() {
    let sets = ["drilling.duration_s=0.04", "output.csv=false"];
    let out = run_scenario("paper.toml", "blow-paper", &sets);
    assert!(
        out.join("drilling.png").exists(),
        "the paper run wrote no drilling.png"
    );
    for file in ["blow_loop.png", "hammer_motion.png"] {
        assert!(!out.join(file).exists(), "the paper run wrote {file}");
    }
    std::fs::remove_dir_all(&out).ok();
}
