//! "No override without effect" (issue 24): a key the chosen command does not read gets one
//! warning line naming the key and the command; `--strict` refuses it before anything is
//! written; `validate` lists, per command, the keys it would ignore.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn paper() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper.toml")
}

fn tophammer(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tophammer"))
        .args(args)
        .output()
        .expect("run tophammer")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tophammer-unread-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The warning lines of stderr.
fn warnings(err: &str) -> Vec<&str> {
    err.lines().filter(|l| l.starts_with("warning:")).collect()
}

#[test]
fn an_unread_key_gets_one_warning_naming_it_and_the_command() {
    let out = tmp("impact");
    let p = paper();
    let res = tophammer(&[
        "impact",
        p.to_str().unwrap(),
        "--set",
        "impact.duration_s=2e-4",
        "--set",
        "drilling.duration_s=0.2",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = text(&res.stderr);
    assert!(res.status.success(), "impact failed: {err}");
    let w = warnings(&err);
    assert_eq!(
        w.len(),
        1,
        "warning lines: measured {}, expected 1: {err}",
        w.len()
    );
    for part in [
        "`tophammer impact` does not read",
        "and --set",
        "drilling.duration_s",
        "rock_profile.transition_m",
        "--strict refuses them",
    ] {
        assert!(
            w[0].contains(part),
            "missing `{part}` in the warning: {}",
            w[0]
        );
    }
    assert!(
        !w[0].contains("impact.duration_s"),
        "impact reads impact.duration_s, yet it is named: {}",
        w[0]
    );
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn strict_refuses_an_unread_key_and_writes_nothing() {
    let p = paper();
    let p = p.to_str().unwrap();
    // [impact] in `run`, and the parameters of a controller law that is not chosen
    let out = tmp("run");
    let res = tophammer(&[
        "run",
        p,
        "--strict",
        "--set",
        "controller.stress_wave.feed_setpoint_max_pa=1.7e7",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = text(&res.stderr);
    assert!(
        !res.status.success(),
        "run --strict accepted unread keys: {err}"
    );
    for part in [
        "error: `tophammer run` does not read",
        "controller.stress_wave.feed_setpoint_max_pa",
        "impact.duration_s",
        "--strict",
    ] {
        assert!(err.contains(part), "missing `{part}` in: {err}");
    }
    assert!(
        !out.exists(),
        "run --strict refused, yet {} exists",
        out.display()
    );
    // a --vary key that the sweep's runs do not read
    let sweep = tmp("sweep");
    let res = tophammer(&[
        "sweep",
        p,
        "--strict",
        "--vary",
        "impact.duration_s=1e-3,2e-3",
        "--out",
        sweep.to_str().unwrap(),
    ]);
    let err = text(&res.stderr);
    assert!(!res.status.success(), "sweep --strict accepted: {err}");
    for part in [
        "`tophammer sweep` does not read",
        "--vary",
        "impact.duration_s",
    ] {
        assert!(err.contains(part), "missing `{part}` in: {err}");
    }
    assert!(
        !sweep.exists(),
        "sweep --strict refused, yet {} exists",
        sweep.display()
    );
}

#[test]
fn a_command_that_reads_every_key_given_is_silent_even_strict() {
    let dir = tmp("only-string");
    std::fs::create_dir_all(&dir).unwrap();
    let s = dir.join("s.toml");
    std::fs::write(&s, "[drill_string.rod]\nlength_m = 3.0\n").unwrap();
    let res = tophammer(&["modes", s.to_str().unwrap(), "--strict", "--show", "1"]);
    let err = text(&res.stderr);
    assert!(res.status.success(), "modes --strict: {err}");
    assert!(warnings(&err).is_empty(), "unexpected warning: {err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn validate_lists_per_command_the_keys_it_would_ignore() {
    let p = paper();
    let law = "controller.stress_wave.feed_setpoint_max_pa=1.7e7";
    let res = tophammer(&["validate", p.to_str().unwrap(), "--set", law]);
    let out = text(&res.stdout);
    assert!(res.status.success(), "validate: {out}{}", text(&res.stderr));
    let line = |cmd: &str| {
        out.lines()
            .find(|l| l.starts_with(&format!("`tophammer {cmd}` would ignore")))
            .unwrap_or_else(|| panic!("no line for {cmd} in: {out}"))
            .to_string()
    };
    assert!(line("run").contains("impact.duration_s"), "{out}");
    assert!(!line("run").contains("drilling.duration_s"), "{out}");
    assert!(line("impact").contains("drilling.duration_s"), "{out}");
    assert!(
        line("circuits").contains("drill_string.rod.length_m"),
        "{out}"
    );
    assert!(line("modes").contains("impact.duration_s"), "{out}");
    // no command reads a law that is not chosen: validate --strict refuses it
    let res = tophammer(&["validate", p.to_str().unwrap(), "--strict", "--set", law]);
    let err = text(&res.stderr);
    assert!(!res.status.success(), "validate --strict accepted: {err}");
    assert!(
        err.contains("no command reads controller.stress_wave.feed_setpoint_max_pa"),
        "{err}"
    );
}
