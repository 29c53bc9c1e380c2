//! `output.svg = true` (issue 24): an SVG of the same figure beside every PNG, with the
//! figure's title, panels and axis units as text; none by default.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Runs `tophammer impact` on the paper scenario with `sets`; its folder and its stdout.
fn impact_run(tag: &str, sets: &[&str]) -> (PathBuf, String) {
    let out = std::env::temp_dir().join(format!("tophammer-svg-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper.toml");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_tophammer"));
    cmd.arg("impact").arg(scenario).arg("--out").arg(&out);
    for s in sets {
        cmd.args(["--set", s]);
    }
    let res = cmd.output().expect("run tophammer");
    assert!(
        res.status.success(),
        "impact failed: {}",
        String::from_utf8_lossy(&res.stderr)
    );
    (out, String::from_utf8_lossy(&res.stdout).into_owned())
}

fn impact(tag: &str, sets: &[&str]) -> PathBuf {
    let short = ["impact.duration_s=2e-4"];
    impact_run(tag, &[&short[..], sets].concat()).0
}

#[test]
fn a_run_with_overrides_says_so_in_its_console_line_and_plot_titles() {
    let sets = ["impact.duration_s=2e-4", "output.svg=true"];
    let (out, stdout) = impact_run("named", &sets);
    // output.* chooses files only and is not named
    let name = "paper (overridden: impact.duration_s=2e-4)";
    assert!(
        stdout.starts_with(&format!("{name}: ")),
        "console line: measured `{stdout}`, expected to start with `{name}: `"
    );
    let svg = std::fs::read_to_string(out.join("stress_wave.svg")).expect("stress_wave.svg");
    assert!(
        svg.contains(&format!("{name}: stress wave of one blow")),
        "stress_wave.svg's title lacks the overrides `{name}`"
    );
    std::fs::remove_dir_all(&out).ok();
    // without an override, the scenario's name alone
    let (out, stdout) = impact_run("plain", &[]);
    assert!(
        stdout.starts_with("paper: "),
        "console line without overrides: measured `{stdout}`, expected `paper: ...`"
    );
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn output_svg_writes_the_same_figure_beside_the_png() {
    let out = impact("on", &["output.svg=true"]);
    assert!(
        out.join("stress_wave.png").exists(),
        "missing stress_wave.png"
    );
    let svg = std::fs::read_to_string(out.join("stress_wave.svg")).expect("stress_wave.svg");
    assert!(
        svg.starts_with("<svg"),
        "not an SVG: {}",
        &svg[..svg.len().min(80)]
    );
    for text in [
        "stress wave of one blow",
        "gauge stress [MPa]",
        "force [kN]",
        "t [ms]",
        "bit-rock boundary force",
    ] {
        assert!(
            svg.contains(text),
            "stress_wave.svg lacks the text `{text}`"
        );
    }
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn no_svg_unless_asked() {
    let out = impact("off", &[]);
    let svgs: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.path().extension().is_some_and(|x| x == "svg"))
        .map(|e| e.file_name())
        .collect();
    assert!(svgs.is_empty(), "SVGs written without output.svg: {svgs:?}");
    assert!(
        out.join("stress_wave.png").exists(),
        "missing stress_wave.png"
    );
    std::fs::remove_dir_all(&out).ok();
}
