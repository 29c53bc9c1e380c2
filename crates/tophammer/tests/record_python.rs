//! Independent check of a results folder by the tools control engineers use: NumPy's
//! `loadtxt` and `load` and SciPy's `loadmat` (through `tools/check_results.py`) must read the
//! same bits from the CSV, NPZ and MAT files. Skipped, with a message, where python3 with numpy
//! and scipy is not installed.

use std::path::PathBuf;
use std::process::Command;
use tophammer::record::{ResultsDir, RunStatus};

fn python_with_numpy_scipy() -> bool {
    Command::new("python3")
        .args(["-c", "import numpy, scipy.io"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false)
}

#[test]
fn numpy_and_scipy_read_the_same_values_as_the_csv() {
    if !python_with_numpy_scipy() {
        println!("SKIPPED numpy_and_scipy_read_the_same_values_as_the_csv: python3 with numpy and scipy not found");
        return;
    }
    let path = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("record_python");
    let _ = std::fs::remove_dir_all(&path);
    let mut dir = ResultsDir::create(&path, false).unwrap();
    let rec = dir.recorder();
    let g = rec.add_group("strain", 1e-4).unwrap();
    rec.add_channel(g, "string.strain_gauge_0", "-").unwrap();
    rec.add_channel(g, "string.stress-bit", "Pa").unwrap();
    let slow = rec.add_group("rotation", 1e-3).unwrap();
    rec.add_channel(slow, "rot.omega", "rad/s").unwrap();
    for n in 0..3000 {
        let t = n as f64 * 3e-5;
        let w = (2.0e4 * t).sin();
        rec.record_if_due(g, t, &[1e-4 * w / 3.0, -2.1e11 * w * 1e-4])
            .unwrap();
        rec.record_if_due(slow, t, &[5e-324 + t / 7.0]).unwrap();
    }
    dir.finish(RunStatus::Complete).unwrap();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tools/check_results.py");
    let out = Command::new("python3")
        .arg(script)
        .arg(&path)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    print!("{stdout}");
    assert!(
        out.status.success() && stdout.contains("check_results: OK"),
        "check_results.py failed (exit {:?}):\n{stdout}\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
}
