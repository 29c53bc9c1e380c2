//! `tophammer compare` (issue 24): the same channels of two results folders in one figure,
//! the summaries' differences as a table; folders without a common channel are refused.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn tophammer(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tophammer"))
        .args(args)
        .output()
        .expect("run tophammer")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tophammer-compare-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn scenario(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenarios/{name}"))
}

/// Runs `tophammer <command> <scenario> --set ... --out <tmp tag>`; returns the folder.
fn results(command: &str, name: &str, sets: &[&str], tag: &str) -> PathBuf {
    let out = tmp(tag);
    let mut args: Vec<&std::ffi::OsStr> = vec![command.as_ref()];
    let sc = scenario(name);
    args.push(sc.as_os_str());
    for s in sets {
        args.extend([std::ffi::OsStr::new("--set"), s.as_ref()]);
    }
    args.extend(["--out".as_ref(), out.as_os_str()]);
    let res = tophammer(&args);
    assert!(
        res.status.success(),
        "{command} {name}: {}",
        String::from_utf8_lossy(&res.stderr)
    );
    out
}

#[test]
fn compare_draws_the_common_channels_and_tables_the_summary_differences() {
    let short = ["drilling.duration_s=0.02", "drilling.strain_period_s=1e-4"];
    let a = results("run", "paper.toml", &short, "a");
    let b = results(
        "run",
        "paper.toml",
        &[
            short[0],
            short[1],
            "drill_string.boundary.d_axial_n_s_per_m=6e6",
        ],
        "b",
    );
    let out = tmp("out");
    let res = tophammer(&[
        "compare".as_ref(),
        a.as_os_str(),
        b.as_os_str(),
        "--svg".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    let stdout = String::from_utf8_lossy(&res.stdout);
    assert!(
        res.status.success(),
        "compare: {stdout}{}",
        String::from_utf8_lossy(&res.stderr)
    );
    assert!(out.join("compare.png").exists(), "missing compare.png");
    let svg = std::fs::read_to_string(out.join("compare.svg")).expect("compare.svg");
    let (na, nb) = (
        a.file_name().unwrap().to_string_lossy().into_owned(),
        b.file_name().unwrap().to_string_lossy().into_owned(),
    );
    for text in [
        "gauge 0 strain [1e-6]",
        "feed speed [m/min]",
        "depth [m]",
        "rotation speed [rpm]",
        "t [s]",
        &format!("compare: {na} vs {nb}") as &str,
    ] {
        assert!(svg.contains(text), "compare.svg lacks `{text}`");
    }
    // the table: each value and the difference to the first folder, to the last digit
    let csv = std::fs::read_to_string(out.join("compare.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert_eq!(header, format!("quantity,{na},{nb},{nb} - {na}"));
    let row = csv
        .lines()
        .find(|l| l.starts_with("rock_work_fraction,"))
        .unwrap_or_else(|| panic!("no rock_work_fraction row: {csv}"));
    let v: Vec<f64> = row.split(',').skip(1).map(|x| x.parse().unwrap()).collect();
    assert_eq!(
        v[2],
        v[1] - v[0],
        "difference column: measured {}, expected {}",
        v[2],
        v[1] - v[0]
    );
    assert!(
        v[2] != 0.0,
        "a different boundary damping must change the energy split: {row}"
    );
    assert!(
        stdout.contains("rock_work_fraction"),
        "table not printed: {stdout}"
    );
    for d in [a, b, out] {
        std::fs::remove_dir_all(d).ok();
    }
}

#[test]
fn compare_refuses_folders_without_a_common_channel_naming_them() {
    let imp = results(
        "impact",
        "paper.toml",
        &["impact.duration_s=2e-4"],
        "impact",
    );
    let circ = results(
        "circuits",
        "circuits.toml",
        &["circuits.t_end_s=0.01"],
        "circuits",
    );
    let out = tmp("refused");
    let res = tophammer(&[
        "compare".as_ref(),
        imp.as_os_str(),
        circ.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    let err = String::from_utf8_lossy(&res.stderr);
    assert!(
        !res.status.success(),
        "compare accepted folders without a common channel"
    );
    for part in [
        "no compared channel in common",
        &imp.display().to_string() as &str,
        &circ.display().to_string(),
        "string.gauge_0.strain [-]",
    ] {
        assert!(err.contains(part), "missing `{part}` in: {err}");
    }
    assert!(!out.exists(), "refused, yet {} was created", out.display());
    for d in [imp, circ] {
        std::fs::remove_dir_all(d).ok();
    }
}
