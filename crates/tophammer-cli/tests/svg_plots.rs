//! `output.svg = true` (issue 24): an SVG of the same figure beside every PNG, with the
//! figure's title, panels and axis units as text; none by default.

use std::path::{Path, PathBuf};
use std::process::Command;

fn impact(tag: &str, sets: &[&str]) -> PathBuf {
    let out = std::env::temp_dir().join(format!("tophammer-svg-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper.toml");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_tophammer"));
    cmd.arg("impact").arg(scenario).arg("--out").arg(&out);
    for s in ["impact.duration_s=2e-4"].iter().chain(sets) {
        cmd.args(["--set", s]);
    }
    let res = cmd.output().expect("run tophammer");
    assert!(
        res.status.success(),
        "impact failed: {}",
        String::from_utf8_lossy(&res.stderr)
    );
    out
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
