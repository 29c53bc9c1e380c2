//! End-to-end tests: run the `tophammer` binary on the bundled scenarios (shortened with
//! `--set`) and check the files it writes.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tophammer"))
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tophammer-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn run_ok(cmd: &mut Command) -> String {
    let out = cmd.output().expect("run tophammer");
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "tophammer failed: {}\n{}",
        text,
        String::from_utf8_lossy(&out.stderr)
    );
    text
}

#[test]
fn modes_lists_frequencies_by_family_and_writes_csv() {
    let csv = tmp("modes.csv");
    let text = run_ok(
        bin()
            .arg("modes")
            .arg(repo().join("scenarios/paper.toml"))
            .arg("--csv")
            .arg(&csv),
    );
    assert!(text.contains("kept: 50 axial, 5 lateral, 5 roll"), "{text}");
    assert!(text.contains("axial") && text.contains("lateral") && text.contains("roll"));
    let table = std::fs::read_to_string(&csv).unwrap();
    let mut lines = table.lines();
    assert_eq!(
        lines.next().unwrap(),
        "mode,family,family_index,frequency [Hz],kept,bending_number"
    );
    // 95 axial + 188 lateral (Euler-Bernoulli: w and theta at 94 nodes) + 94 roll DOF
    assert_eq!(lines.count(), 95 + 188 + 94);
    std::fs::remove_file(&csv).ok();
}

#[test]
fn impact_writes_a_complete_results_folder() {
    let out = tmp("impact");
    let text = run_ok(
        bin()
            .arg("impact")
            .arg(repo().join("scenarios/paper.toml"))
            .args(["--set", "impact.duration_s=1e-3", "--out"])
            .arg(&out),
    );
    assert!(text.contains("blow energy"), "{text}");
    for f in [
        "string.csv",
        "string.npz",
        "string.mat",
        "stress_wave.png",
        "summary.json",
        "status.json",
    ] {
        assert!(out.join(f).exists(), "missing {f}");
    }
    let status = std::fs::read_to_string(out.join("status.json")).unwrap();
    assert!(status.contains("\"complete\""), "{status}");
    let csv = std::fs::read_to_string(out.join("string.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header.starts_with(
            "t [s],string.drill_end.force [N],string.gauge_0.strain [-],string.gauge_0.stress [Pa]"
        ),
        "{header}"
    );
    assert_eq!(
        csv.lines().count(),
        1 + 1001,
        "header + samples at 0, 1 us, ..., 1 ms"
    );
    // a second run into the same folder is refused without --overwrite
    let again = bin()
        .arg("impact")
        .arg(repo().join("scenarios/paper.toml"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(!again.status.success());
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(err.contains("overwrite"), "{err}");
    std::fs::remove_dir_all(&out).ok();
}

/// The height of a PNG image \[px\] (its IHDR chunk).
fn png_height(path: &Path) -> u32 {
    let b = std::fs::read(path).unwrap();
    assert_eq!(&b[1..4], b"PNG", "{} is not a PNG", path.display());
    u32::from_be_bytes([b[20], b[21], b[22], b[23]])
}

#[test]
fn impact_with_the_piston_plots_the_piston_and_drill_end_motion_with_units() {
    let out = tmp("impact-piston");
    let text = run_ok(
        bin()
            .arg("impact")
            .arg(repo().join("scenarios/hammer.toml"))
            .args(["--set", "impact.duration_s=5e-4", "--out"])
            .arg(&out),
    );
    assert!(text.contains("blow energy"), "{text}");
    let csv = std::fs::read_to_string(out.join("string.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    for c in [
        "piston.face_displacement [m]",
        "piston.face_velocity [m/s]",
        "piston.velocity [m/s]",
        "piston.energy [J]",
        "string.drill_end.velocity [m/s]",
    ] {
        assert!(header.contains(c), "channel `{c}` missing from {header}");
    }
    // four panels of 300 px: stress, force, velocities, displacements
    let h = png_height(&out.join("stress_wave.png"));
    assert_eq!(
        h, 1200,
        "stress_wave.png height {h} px, expected 4 panels of 300 px"
    );
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(summary.contains("\"kinetic_energy_in_j\""), "{summary}");
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn plots_are_drawn_from_the_recorded_columns_without_csv() {
    // The same impact with CSV on and off gives the same plot, byte for byte; a run with CSV off
    // gets every plot and no CSV.
    let mut pngs = Vec::new();
    for csv in ["true", "false"] {
        let out = tmp(&format!("impact-csv-{csv}"));
        run_ok(
            bin()
                .arg("impact")
                .arg(repo().join("scenarios/paper.toml"))
                .args(["--set", "impact.duration_s=1e-3"])
                .args(["--set", &format!("output.csv={csv}"), "--out"])
                .arg(&out),
        );
        assert_eq!(out.join("string.csv").exists(), csv == "true");
        pngs.push(std::fs::read(out.join("stress_wave.png")).expect("stress_wave.png"));
        std::fs::remove_dir_all(&out).ok();
    }
    assert!(pngs[0] == pngs[1], "stress_wave.png differs with CSV off");
    let out = tmp("run-csv-off");
    run_ok(
        bin()
            .arg("run")
            .arg(repo().join("scenarios/paper.toml"))
            .args(["--quiet", "--set", "drilling.duration_s=0.1"])
            .args(["--set", "output.csv=false", "--out"])
            .arg(&out),
    );
    for f in [
        "drilling.png",
        "stress_wave_run.png",
        "impact_cycle.png",
        "strain.npz",
    ] {
        assert!(out.join(f).exists(), "missing {f}");
    }
    assert!(!out.join("strain.csv").exists() && !out.join(".raw").exists());
    let status = std::fs::read_to_string(out.join("status.json")).unwrap();
    assert!(status.contains("\"complete\""), "{status}");
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn circuits_run_writes_csv_and_plot() {
    let out = tmp("circuits");
    run_ok(
        bin()
            .arg("circuits")
            .arg(repo().join("scenarios/circuits.toml"))
            .args(["--set", "circuits.t_end_s=0.3", "--out"])
            .arg(&out),
    );
    let csv = std::fs::read_to_string(out.join("circuits.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.contains("feed.p_a [Pa]") && header.contains("rotation.speed [rad/s]"));
    assert!(out.join("circuits.png").exists());
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn bad_input_gives_a_clear_error_and_no_panic() {
    let out = bin()
        .arg("validate")
        .arg(repo().join("scenarios/paper.toml"))
        .args(["--set", "drill_string.rod.area_m2=-1"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("drill_string.rod.area_m2") && err.contains("-1") && err.contains("> 0"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

fn run_scenario(name: &str, duration: &str, tag: &str) -> PathBuf {
    let out = tmp(&format!("run-{name}-{tag}"));
    let text = run_ok(
        bin()
            .arg("run")
            .arg(repo().join(format!("scenarios/{name}.toml")))
            .args([
                "--quiet",
                "--set",
                &format!("drilling.duration_s={duration}"),
                "--out",
            ])
            .arg(&out),
    );
    assert!(text.contains("m/min") && text.contains("blows"), "{text}");
    out
}

#[test]
fn every_bundled_drilling_scenario_runs_and_writes_its_results() {
    // Shortened to 0.1 s (six blows) so the suite stays fast; the full runs are in README.
    for name in ["paper", "layered", "replay"] {
        let out = run_scenario(name, "0.1", "all");
        for f in [
            "strain.csv",
            "strain.npz",
            "strain.mat",
            "drill.csv",
            "drill.npz",
            "drill.mat",
            "summary.json",
            "drilling.png",
            "stress_wave_run.png",
            "impact_cycle.png",
        ] {
            assert!(out.join(f).exists(), "{name}: missing {f}");
        }
        let status = std::fs::read_to_string(out.join("status.json")).unwrap();
        assert!(status.contains("\"complete\""), "{name}: {status}");
        let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
        assert!(summary.contains("penetration_rate_m_per_min"), "{summary}");
        let drill = std::fs::read_to_string(out.join("drill.csv")).unwrap();
        assert!(drill
            .lines()
            .next()
            .unwrap()
            .starts_with("t [s],depth [m],feed.x [m],feed.v [m/s]"));
        assert_eq!(drill.lines().count(), 1 + 100, "{name}: 1 kHz over 0.1 s");
        std::fs::remove_dir_all(&out).ok();
    }
}

#[test]
fn the_same_run_writes_byte_identical_files() {
    let a = run_scenario("layered", "0.05", "a");
    let b_dir = tmp("run-layered-b");
    run_ok(
        bin()
            .arg("run")
            .arg(repo().join("scenarios/layered.toml"))
            .args(["--quiet", "--set", "drilling.duration_s=0.05", "--out"])
            .arg(&b_dir),
    );
    for f in [
        "strain.csv",
        "drill.csv",
        "summary.json",
        "strain.npz",
        "drill.mat",
    ] {
        let (x, y) = (
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b_dir.join(f)).unwrap(),
        );
        assert!(x == y, "{f} differs between two runs of the same scenario");
    }
    std::fs::remove_dir_all(&a).ok();
    std::fs::remove_dir_all(&b_dir).ok();
}

/// Starts a long run, waits until it has recorded for a while, then sends `signal`; returns the
/// folder, the exit code (`None` when killed by the signal) and the run's stderr.
fn interrupt_run(name: &str, signal: &str) -> (PathBuf, Option<i32>, String) {
    let out = tmp(name);
    let child = bin()
        .arg("run")
        .arg(repo().join("scenarios/paper.toml"))
        .args(["--quiet", "--set", "drilling.duration_s=600", "--out"])
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // wait for data to reach the disk (the CSV writer flushes 64 KiB at a time)
    let csv = out.join("strain.csv");
    let t0 = std::time::Instant::now();
    while std::fs::metadata(&csv).map(|m| m.len()).unwrap_or(0) < 200_000 {
        assert!(
            t0.elapsed().as_secs() < 120,
            "the run wrote nothing in 120 s"
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let status = std::fs::read_to_string(out.join("status.json")).unwrap();
    assert!(
        status.contains("\"running\""),
        "a run in progress says running: {status}"
    );
    Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    let res = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&res.stderr).into_owned();
    (out, res.status.code(), err)
}

#[test]
fn an_interrupted_run_leaves_a_valid_result_marked_partial() {
    // SIGINT (Ctrl-C) and SIGTERM stop the run between exchange intervals; the results written
    // so far are finished (CSV, NPZ, MAT, summary) and status.json says partial. The exit
    // status is the conventional 128 + signal (issue 15: it was 0) and stderr says so.
    for (name, sig, code) in [("sigint", "-INT", 130), ("sigterm", "-TERM", 143)] {
        let (out, exit, err) = interrupt_run(name, sig);
        assert_eq!(exit, Some(code), "{name}: exit status; stderr: {err}");
        assert!(err.contains("interrupted by SIG"), "{name}: {err}");
        let status = std::fs::read_to_string(out.join("status.json")).unwrap();
        assert!(
            status.contains("\"partial\"") && status.contains("interrupted by SIG"),
            "{name}: {status}"
        );
        let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
        assert!(
            summary.contains("\"interrupted\": true"),
            "{name}: {summary}"
        );
        let csv = std::fs::read_to_string(out.join("strain.csv")).unwrap();
        let rows = csv.lines().count();
        assert!(rows > 1000, "{name}: {rows} rows kept");
        // every row is complete (the last one too)
        let n_cols = csv.lines().next().unwrap().split(',').count();
        assert!(
            csv.lines().all(|l| l.split(',').count() == n_cols),
            "{name}: a truncated row"
        );
        assert!(out.join("strain.npz").exists() && out.join("drill.mat").exists());
        std::fs::remove_dir_all(&out).ok();
    }
}

#[test]
fn a_killed_run_never_looks_complete() {
    // SIGKILL cannot be caught: status.json stays "running".
    let (out, exit, _) = interrupt_run("sigkill", "-KILL");
    assert_eq!(exit, None, "killed by the signal");
    let status = std::fs::read_to_string(out.join("status.json")).unwrap();
    assert!(
        status.contains("\"running\"") && !status.contains("\"complete\""),
        "{status}"
    );
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn a_run_that_becomes_unstable_stops_with_an_error_and_keeps_its_data_marked_failed() {
    // A percussion stress table of 20 TPa (an input error) drives the gauge strain past every
    // physical bound within the first blow.
    let out = tmp("failed");
    let res = bin()
        .arg("run")
        .arg(repo().join("scenarios/paper.toml"))
        .args([
            "--quiet",
            "--set",
            "percussion.stress_pa_vs_flow_m3_per_s={rows=[[0.0,2e13],[1.0,2e13]]}",
            "--set",
            "drilling.duration_s=0.1",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(res.status.code(), Some(1));
    let err = String::from_utf8_lossy(&res.stderr);
    assert!(
        err.contains("string.gauge_0.strain") && err.contains("unstable"),
        "{err}"
    );
    let status = std::fs::read_to_string(out.join("status.json")).unwrap();
    assert!(
        status.contains("\"failed\"") && status.contains("unstable"),
        "{status}"
    );
    let csv = std::fs::read_to_string(out.join("strain.csv")).unwrap();
    assert!(
        csv.lines().count() > 10,
        "the data up to the failure is kept"
    );
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn an_exchange_interval_beyond_the_stability_limit_is_refused() {
    for name in ["paper", "layered", "replay", "circuits"] {
        let out = bin()
            .arg("validate")
            .arg(repo().join(format!("scenarios/{name}.toml")))
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let dir = tmp("unstable-h");
    for cmd in ["validate", "run"] {
        let mut c = bin();
        c.arg(cmd)
            .arg(repo().join("scenarios/paper.toml"))
            .args(["--set", "drilling.exchange_period_s=1e-3"]);
        if cmd == "run" {
            c.arg("--out").arg(&dir);
        }
        let res = c.output().unwrap();
        assert_eq!(res.status.code(), Some(1), "{cmd}");
        let err = String::from_utf8_lossy(&res.stderr);
        assert!(
            err.contains("drilling.exchange_period_s") && err.contains("stable only while"),
            "{cmd}: {err}"
        );
        assert!(
            !dir.exists(),
            "{cmd}: no results folder for a refused scenario"
        );
    }
}

#[test]
fn a_sweep_runs_every_combination_and_gives_the_same_table_for_any_number_of_jobs() {
    let sweep = |jobs: &str, tag: &str| -> (PathBuf, String) {
        let out = tmp(&format!("sweep-{tag}"));
        run_ok(
            bin()
                .arg("sweep")
                .arg(repo().join("scenarios/paper.toml"))
                .args([
                    "--set",
                    "drilling.duration_s=0.03",
                    "--set",
                    "drilling.strain_period_s=1e-4",
                    "--vary",
                    "drill_string.boundary.d_axial_n_s_per_m=4e6,5e6",
                    "--vary",
                    "drilling.commands.rotation_valve=0.6,0.8",
                    "--jobs",
                    jobs,
                    "--out",
                ])
                .arg(&out),
        );
        let table = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
        (out, table)
    };
    let (a, ta) = sweep("1", "one");
    let (b, tb) = sweep("2", "two");
    assert_eq!(
        ta, tb,
        "the sweep table must not depend on the number of parallel runs"
    );
    let lines: Vec<&str> = ta.lines().collect();
    assert_eq!(lines.len(), 1 + 4, "{ta}");
    assert!(lines[0].starts_with(
        "run,drill_string.boundary.d_axial_n_s_per_m [N s/m],drilling.commands.rotation_valve [-],\
         simulated_s [s],final_depth_m [m],"
    ), "varied keys first, then the summary in its order, each with its unit: {}", lines[0]);
    assert!(lines[3].starts_with("run_0003,5e6,0.6,"), "{}", lines[3]);
    for i in 1..=4 {
        let s = std::fs::read_to_string(a.join(format!("run_{i:04}/status.json"))).unwrap();
        assert!(s.contains("\"complete\""), "run {i}: {s}");
    }
    // a run of the sweep is the same run as on its own
    let single = tmp("sweep-single");
    run_ok(
        bin()
            .arg("run")
            .arg(repo().join("scenarios/paper.toml"))
            .args([
                "--quiet",
                "--set",
                "drilling.duration_s=0.03",
                "--set",
                "drilling.strain_period_s=1e-4",
                "--set",
                "drill_string.boundary.d_axial_n_s_per_m=5e6",
                "--set",
                "drilling.commands.rotation_valve=0.6",
                "--out",
            ])
            .arg(&single),
    );
    let x = std::fs::read(single.join("strain.csv")).unwrap();
    let y = std::fs::read(a.join("run_0003/strain.csv")).unwrap();
    assert!(
        x == y,
        "run_0003 of the sweep differs from the same run alone"
    );
    for d in [a, b, single] {
        std::fs::remove_dir_all(d).ok();
    }
}

/// `drill_string.model` varied in a sweep: each run on its string model, the wave string's
/// strain record byte for byte that of `tophammer run` on the same scenario.
#[test]
fn a_sweep_selects_the_wave_string_per_run_as_run_does() {
    let sets = [
        "--set",
        "drilling.duration_s=0.01",
        "--set",
        "drilling.strain_period_s=1e-4",
    ];
    let out = tmp("sweep-wave");
    run_ok(
        bin()
            .arg("sweep")
            .arg(repo().join("scenarios/paper.toml"))
            .args(sets)
            .args(["--vary", "drill_string.model=fe_modal,wave", "--out"])
            .arg(&out),
    );
    let single = tmp("sweep-wave-single");
    run_ok(
        bin()
            .arg("run")
            .arg(repo().join("scenarios/paper.toml"))
            .arg("--quiet")
            .args(sets)
            .args(["--set", "drill_string.model=\"wave\"", "--out"])
            .arg(&single),
    );
    let x = std::fs::read(single.join("strain.csv")).unwrap();
    let wave = std::fs::read(out.join("run_0002/strain.csv")).unwrap();
    let fe = std::fs::read(out.join("run_0001/strain.csv")).unwrap();
    assert!(
        x == wave,
        "the sweep's wave run differs from `run` on the wave string"
    );
    assert!(
        x != fe,
        "the sweep's two runs are the same: the model key was not applied"
    );
    for d in [out, single] {
        std::fs::remove_dir_all(d).ok();
    }
}

#[test]
fn run_uses_the_scenario_controller() {
    let out = tmp("controller");
    run_ok(
        bin()
            .arg("run")
            .arg(repo().join("scenarios/paper.toml"))
            .args([
                "--quiet",
                "--set",
                "drilling.duration_s=0.02",
                "--set",
                "controller.kind=feed_pressure",
                "--out",
            ])
            .arg(&out),
    );
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(!summary.contains("\"controller_samples\": 0"), "{summary}");
    std::fs::remove_dir_all(&out).ok();
}
