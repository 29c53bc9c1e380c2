//! A results folder describes itself (issue 27): its `scenario.toml`, the resolved scenario
//! with every override, run again through the same command writes the same files, bit for
//! bit; the manifest of `status.json` carries the gauges' positions and sections with their
//! channels.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tophammer"))
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tophammer-repro-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn run_ok(cmd: &mut Command) -> String {
    let out = cmd.output().expect("run tophammer");
    assert!(
        out.status.success(),
        "tophammer failed: {}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Every file of `dir` by name, with `status.json`'s wall-clock times taken out (the only
/// thing two runs of one scenario may differ in).
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        let mut bytes = std::fs::read(&p).unwrap();
        if name == "status.json" {
            let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
            let m = v.as_object_mut().unwrap();
            m.remove("started_unix_s");
            m.remove("finished_unix_s");
            bytes = serde_json::to_vec(&v).unwrap();
        }
        out.insert(name, bytes);
    }
    out
}

/// Runs `command` on `scenario` with `sets` into one folder, then on that folder's
/// `scenario.toml` into another, and checks that the two hold the same files bit for bit.
fn reproduces(command: &str, scenario: &Path, sets: &[&str], name: &str) -> PathBuf {
    let a = tmp(&format!("{name}-a"));
    let b = tmp(&format!("{name}-b"));
    let mut first = bin();
    first.arg(command).arg(scenario).arg("--out").arg(&a);
    for s in sets {
        first.arg("--set").arg(s);
    }
    run_ok(&mut first);
    let written = a.join("scenario.toml");
    assert!(
        written.is_file(),
        "{command}: no scenario.toml in {}",
        a.display()
    );
    run_ok(bin().arg(command).arg(&written).arg("--out").arg(&b));
    let (fa, fb) = (files(&a), files(&b));
    assert_eq!(
        fa.keys().collect::<Vec<_>>(),
        fb.keys().collect::<Vec<_>>(),
        "{command}: the rerun wrote other files"
    );
    for (f, bytes) in &fa {
        assert!(
            bytes == &fb[f],
            "{command}: {f} differs between the run of {} with {sets:?} and the run of its scenario.toml",
            scenario.display()
        );
    }
    std::fs::remove_dir_all(&b).ok();
    a
}

/// The manifest entry of `channel` in group `group` of the results folder `dir`.
fn channel(dir: &Path, group: &str, channel: &str) -> serde_json::Value {
    let status: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("status.json")).unwrap()).unwrap();
    let groups = status["manifest"]["groups"].as_array().unwrap().clone();
    let g = groups.iter().find(|g| g["name"] == group).unwrap();
    let c = g["channels"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == channel);
    c.unwrap_or_else(|| panic!("no channel {channel} in group {group}"))
        .clone()
}

#[test]
fn a_run_folders_scenario_reproduces_the_folder_bit_for_bit() {
    // an override of the boundary (the README's), of the recording and of the duration: the
    // file must carry all three; 20 ms is four blows at the paper's flow
    let a = reproduces(
        "run",
        &repo().join("scenarios/paper.toml"),
        &[
            "drilling.duration_s=0.02",
            "drill_string.boundary.d_axial_n_s_per_m=5e6",
            "drilling.strain_period_s=1e-5",
        ],
        "run",
    );
    let text = std::fs::read_to_string(a.join("scenario.toml")).unwrap();
    assert!(
        text.contains("d_axial_n_s_per_m = 5000000.0"),
        "the override is not in the resolved scenario:\n{text}"
    );
    assert!(
        text.contains("resolved by tophammer"),
        "no version line:\n{text}"
    );
    assert!(
        !text.contains("[impact]"),
        "the run's scenario gives keys run does not read:\n{text}"
    );
    // the manifest lists the scenario and describes gauge 0 (at 1.55 m on the rod, Table I)
    let status: serde_json::Value =
        serde_json::from_slice(&std::fs::read(a.join("status.json")).unwrap()).unwrap();
    let m = &status["manifest"];
    assert!(
        m["files"]
            .as_array()
            .unwrap()
            .iter()
            .any(|f| f == "scenario.toml"),
        "scenario.toml not in the manifest"
    );
    let g0 = channel(&a, "strain", "string.gauge_0.strain");
    let p = &g0["properties"];
    assert_eq!(p["position_m"], 1.55);
    assert_eq!(p["area_m2"], 17e-4);
    assert_eq!(p["youngs_modulus_pa"], 210e9);
    let c = p["bar_wave_speed_m_per_s"].as_f64().unwrap();
    // sqrt(210e9 / 7850) = 5172.2 m/s
    assert!(
        (c - 5172.2).abs() < 0.1,
        "bar-wave speed {c} m/s, expected 5172.2"
    );
    std::fs::remove_dir_all(&a).ok();
}

#[test]
fn an_impact_folders_scenario_reproduces_the_folder_bit_for_bit() {
    let a = reproduces(
        "impact",
        &repo().join("scenarios/paper.toml"),
        &[
            "impact.duration_s=1e-3",
            "drill_string.gauge_positions_m=[0.6,3.2]",
        ],
        "impact",
    );
    let text = std::fs::read_to_string(a.join("scenario.toml")).unwrap();
    assert!(
        !text.contains("[drilling]") && !text.contains("[rock_profile"),
        "the impact's scenario gives keys impact does not read:\n{text}"
    );
    // gauge 1 at 3.2 m is on the bit (3.1 to 3.25 m): its channels carry the bit's section
    let g1 = channel(&a, "string", "string.gauge_1.stress");
    assert_eq!(g1["properties"]["position_m"], 3.2);
    assert_eq!(
        g1["properties"]["area_m2"], 42e-4,
        "the bit's area (Table I)"
    );
    std::fs::remove_dir_all(&a).ok();
}
