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
        "mode,family,family_index,frequency [Hz],kept"
    );
    // 95 axial + 94 lateral + 94 roll DOF
    assert_eq!(lines.count(), 95 + 94 + 94);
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
