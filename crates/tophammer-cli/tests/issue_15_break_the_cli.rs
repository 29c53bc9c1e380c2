//! Issue 15: the command line tried as a new user would, with bad input and faults. Found:
//! `--overwrite` deleted a folder holding a foreign `status.json` (and a thesis beside it);
//! interrupted runs and sweeps exited 0 and a sweep kept starting runs; `circuits` ignored
//! SIGTERM and wrote `complete` before its plot; `--vary` took one key twice and blamed its
//! values on `--set`; `--jobs 100000` sat silent; `sweep --out FILE` gave an error without
//! the path. Each test here checks one of those through the binary: exit status, console,
//! and what is left on disk.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tophammer"))
}

fn scenario(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenarios/{name}.toml"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tophammer-i15-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    let _ = std::fs::remove_file(&d);
    d
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// Waits (at most 120 s) until `file` holds more than `bytes`.
fn wait_for(file: &Path, bytes: u64) {
    let t0 = Instant::now();
    while std::fs::metadata(file).map(|m| m.len()).unwrap_or(0) <= bytes {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "{} was not written in 120 s",
            file.display()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Starts `tophammer <command> scenarios/<name>.toml <args> --out <out>` with its output piped.
fn spawn(command: &str, name: &str, args: &[&str], out: &Path) -> std::process::Child {
    bin()
        .arg(command)
        .arg(scenario(name))
        .args(args)
        .arg("--out")
        .arg(out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn kill(child: &std::process::Child, signal: &str) {
    Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
}

#[test]
fn overwrite_refuses_a_folder_that_is_not_provably_a_results_folder_and_touches_nothing() {
    let out = tmp("thesis");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("status.json"), r#"{"build":"ok"}"#).unwrap();
    std::fs::write(out.join("thesis.tex"), "chapter 1").unwrap();
    let res = bin()
        .arg("circuits")
        .arg(scenario("circuits"))
        .args(["--set", "circuits.t_end_s=0.01", "--overwrite", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(res.status.code(), Some(1));
    let err = text(&res.stderr);
    assert!(
        err.contains("not provably a tophammer results folder")
            && err.contains("not a tophammer status file"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("thesis.tex")).unwrap(),
        "chapter 1"
    );
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn circuits_stops_on_sigterm_with_status_143_marked_partial_and_its_plot_listed() {
    // An hour of circuits: far longer than the test; SIGTERM must stop it (it was ignored).
    let out = tmp("circuits-term");
    let child = spawn(
        "circuits",
        "circuits",
        &["--set", "circuits.t_end_s=3600"],
        &out,
    );
    wait_for(&out.join("circuits.csv"), 100_000);
    kill(&child, "-TERM");
    let res = child.wait_with_output().unwrap();
    assert_eq!(res.status.code(), Some(143), "{}", text(&res.stderr));
    assert!(
        text(&res.stdout).contains("interrupted"),
        "{}",
        text(&res.stdout)
    );
    let status = std::fs::read_to_string(out.join("status.json")).unwrap();
    assert!(
        status.contains("\"partial\"") && status.contains("SIGTERM"),
        "{status}"
    );
    // The plot is drawn before status.json is written, so the manifest lists it.
    assert!(out.join("circuits.png").exists());
    assert!(status.contains("\"circuits.png\""), "{status}");
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn an_interrupted_sweep_exits_130_says_so_and_starts_no_new_run() {
    let out = tmp("sweep-int");
    let child = spawn(
        "sweep",
        "paper",
        &[
            "--set",
            "drilling.duration_s=600",
            "--vary",
            "drilling.commands.rotation_valve=0.6,0.7,0.8",
            "--jobs",
            "1",
        ],
        &out,
    );
    wait_for(&out.join("run_0001/strain.csv"), 100_000);
    kill(&child, "-INT");
    let res = child.wait_with_output().unwrap();
    let (stdout, stderr) = (text(&res.stdout), text(&res.stderr));
    assert_eq!(res.status.code(), Some(130), "{stdout}\n{stderr}");
    assert!(
        stdout.contains("interrupted by SIGINT") && stdout.contains("2 not started"),
        "{stdout}"
    );
    let status = std::fs::read_to_string(out.join("run_0001/status.json")).unwrap();
    assert!(status.contains("\"partial\""), "{status}");
    for run in ["run_0002", "run_0003"] {
        assert!(
            !out.join(run).exists(),
            "{run} was created after the interrupt"
        );
    }
    let table = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    assert_eq!(
        table.matches("not started (interrupted)").count(),
        2,
        "{table}"
    );
    std::fs::remove_dir_all(&out).ok();
}

fn sweep(args: &[&str], out: &Path) -> Output {
    bin()
        .arg("sweep")
        .arg(scenario("paper"))
        .args(["--set", "drilling.duration_s=0.005"])
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

#[test]
fn vary_refuses_a_key_twice_and_reports_every_bad_value_named_vary() {
    let out = tmp("vary-bad");
    let res = sweep(
        &[
            "--vary",
            "drilling.commands.rotation_valve=0.6",
            "--vary",
            "drilling.commands.rotation_valve=0.7",
        ],
        &out,
    );
    assert_eq!(res.status.code(), Some(1));
    let err = text(&res.stderr);
    assert!(err.contains("is varied twice"), "{err}");
    let res = sweep(&["--vary", "drill_string.rod.area_m2=-1,1e-3,-2"], &out);
    assert_eq!(res.status.code(), Some(1));
    let err = text(&res.stderr);
    for v in ["-1", "-2"] {
        assert!(
            err.contains(&format!("--vary: key `drill_string.rod.area_m2` = {v}:")),
            "value {v} not reported as --vary: {err}"
        );
    }
    assert!(!err.contains("--set"), "{err}");
    assert!(!out.exists(), "no folder for a refused sweep");
}

#[test]
fn sweep_folder_errors_name_the_path_and_the_reason() {
    let file = tmp("sweep-file");
    std::fs::write(&file, "x").unwrap();
    let res = sweep(&["--vary", "drilling.commands.rotation_valve=0.6"], &file);
    let err = text(&res.stderr);
    assert!(
        res.status.code() == Some(1)
            && err.contains(&file.display().to_string())
            && err.contains("not a folder"),
        "{err}"
    );
    std::fs::remove_file(&file).ok();
    let dir = tmp("sweep-foreign");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("data.txt"), "mine").unwrap();
    let res = sweep(
        &[
            "--vary",
            "drilling.commands.rotation_valve=0.6",
            "--overwrite",
        ],
        &dir,
    );
    let err = text(&res.stderr);
    assert!(
        res.status.code() == Some(1)
            && err.contains("not a sweep folder")
            && err.contains("data.txt")
            && !err.contains("pass --overwrite"),
        "{err}"
    );
    assert!(dir.join("data.txt").exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn jobs_beyond_the_number_of_runs_are_bounded_and_said() {
    let out = tmp("jobs");
    let t0 = Instant::now();
    let res = sweep(
        &[
            "--vary",
            "drilling.commands.rotation_valve=0.6,0.7",
            "--jobs",
            "100000",
        ],
        &out,
    );
    let err = text(&res.stderr);
    assert!(res.status.success(), "{err}");
    assert!(
        err.contains("--jobs 100000: 2 runs, so 2 at a time"),
        "{err}"
    );
    // It took over 50 s before (100000 threads); two 5 ms runs take a few seconds.
    assert!(t0.elapsed() < Duration::from_secs(60), "{:?}", t0.elapsed());
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn an_interrupted_impact_exits_143_marked_partial() {
    // 10 s of a single pulse (1e7 string steps): far longer than the test. It exited 0.
    let out = tmp("impact-term");
    let child = spawn(
        "impact",
        "paper",
        &[
            "--set",
            "impact.duration_s=10",
            "--set",
            "impact.sample_period_s=1e-4",
        ],
        &out,
    );
    wait_for(&out.join("string.csv"), 100_000);
    kill(&child, "-TERM");
    let res = child.wait_with_output().unwrap();
    let err = text(&res.stderr);
    assert_eq!(res.status.code(), Some(143), "{err}");
    assert!(err.contains("interrupted by SIGTERM"), "{err}");
    let status = std::fs::read_to_string(out.join("status.json")).unwrap();
    assert!(
        status.contains("\"partial\"") && status.contains("interrupted by SIGTERM at t = "),
        "{status}"
    );
    std::fs::remove_dir_all(&out).ok();
}

/// Peak resident memory \[bytes\] of `circuits` run for `t_end_s`, read from the child's
/// `/proc/<pid>/status` (`VmHWM`, the high-water mark) until it exits.
#[cfg(target_os = "linux")]
fn circuits_peak_memory(t_end_s: f64, tag: &str) -> u64 {
    let out = tmp(tag);
    let mut child = bin()
        .arg("circuits")
        .arg(scenario("circuits"))
        .args(["--set", &format!("circuits.t_end_s={t_end_s}")])
        .args([
            "--set",
            "output.csv=false",
            "--set",
            "output.mat=false",
            "--out",
        ])
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let proc_status = format!("/proc/{}/status", child.id());
    let mut peak_kb = 0u64;
    while child.try_wait().unwrap().is_none() {
        let hwm = std::fs::read_to_string(&proc_status).ok().and_then(|s| {
            let line = s.lines().find(|l| l.starts_with("VmHWM:"))?.to_string();
            line.split_whitespace().nth(1)?.parse::<u64>().ok()
        });
        peak_kb = peak_kb.max(hwm.unwrap_or(0));
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(
        child.wait().unwrap().success(),
        "circuits of {t_end_s} s failed"
    );
    std::fs::remove_dir_all(&out).ok();
    1024 * peak_kb
}

#[cfg(target_os = "linux")]
#[test]
fn circuits_memory_stays_flat_however_long_the_run() {
    // It kept every sample in memory: 306 MB over 600 s, 0.5 MB per simulated second. Streamed
    // to disk, 30 s take what 2 s take; 4 MB of slack covers the allocator's noise (0.4 MB
    // between 30 s and 300 s measured) and is well below the 14 MB that 28 s more cost before.
    let short = circuits_peak_memory(2.0, "circuits-mem-short");
    let long = circuits_peak_memory(30.0, "circuits-mem-long");
    assert!(short > 0, "no VmHWM read");
    assert!(
        long < short + 4_000_000,
        "peak memory of circuits: {long} bytes over 30 s against {short} bytes over 2 s (tolerance 4 MB)"
    );
}

#[test]
fn two_runs_started_into_one_folder_at_once_give_one_result_and_one_clear_refusal() {
    // Both passed the existence check; the loser then failed with "No such file or directory".
    // The creation lock lets one in; the other finds the folder taken and says so.
    for round in 0..3 {
        let out = tmp(&format!("race-{round}"));
        let args = ["--set", "circuits.t_end_s=0.01"];
        let children = [0, 1].map(|_| spawn("circuits", "circuits", &args, &out));
        let results = children.map(|c| c.wait_with_output().unwrap());
        let won = results.iter().filter(|r| r.status.success()).count();
        let errors: Vec<String> = results.iter().map(|r| text(&r.stderr)).collect();
        assert_eq!(won, 1, "round {round}: one run gets the folder: {errors:?}");
        let loser = results.iter().find(|r| !r.status.success()).unwrap();
        let err = text(&loser.stderr);
        assert!(
            loser.status.code() == Some(1)
                && err.contains("exists and is not empty")
                && !err.contains("No such file"),
            "round {round}: {err}"
        );
        std::fs::remove_dir_all(&out).ok();
    }
}

#[test]
fn a_reader_that_closes_standard_output_does_not_break_the_run() {
    // `tophammer run ... | head -0`: the pipe's reader is gone before the run prints its
    // console line (the read end is closed before the run can have finished). Rust ignores
    // SIGPIPE, so that line's write fails with a broken pipe; `println!` panicked there
    // (exit 101). The run must finish its results folder and exit 0, without a panic.
    let out = tmp("closed-stdout");
    let mut child = bin()
        .args(["run", scenario("paper").to_str().unwrap(), "--out"])
        .arg(&out)
        .args(["--set", "drilling.duration_s=0.02"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn tophammer");
    drop(child.stdout.take());
    let o = child.wait_with_output().expect("wait for tophammer");
    assert!(
        o.status.success() && !text(&o.stderr).contains("panicked"),
        "status {:?}, stderr `{}`",
        o.status,
        text(&o.stderr)
    );
    let status = std::fs::read_to_string(out.join("status.json")).expect("status.json");
    assert!(status.contains("\"complete\""), "status.json: {status}");
    let _ = std::fs::remove_dir_all(&out);
}
