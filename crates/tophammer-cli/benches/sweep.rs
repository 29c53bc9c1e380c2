//! Sweep throughput: `tophammer sweep` of four short paper-scenario runs with one job and with
//! two (the two cores of the project's machines), end to end through the release binary.
//!
//! Run: `cargo bench -p tophammer-cli --bench sweep`. The throughput gain from one core to two
//! is `time(jobs = 1) / time(jobs = 2)`; the target is 1.8 or more. Each run drills
//! 0.5 s (30 blows; `paper_sweep_of_4`) or 3 s (`paper_sweep_of_4_long`) at one of four
//! percussion flows, gauge at 100 kHz, NPZ only.

use std::path::PathBuf;
use std::process::Command;

use divan::Bencher;

fn main() {
    divan::main();
}

const JOBS: [usize; 2] = [1, 2];

/// Runs the sweep of four percussion flows with `jobs` jobs, each run `duration_s` long.
fn sweep(bencher: Bencher, jobs: usize, duration_s: f64) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let out = std::env::temp_dir().join(format!(
        "tophammer-bench-sweep-{jobs}-{duration_s}-{}",
        std::process::id()
    ));
    bencher.bench_local(|| {
        let status = Command::new(env!("CARGO_BIN_EXE_tophammer"))
            .arg("sweep")
            .arg(root.join("scenarios/paper.toml"))
            .args(["--out", out.to_str().expect("utf-8 temp path")])
            .arg("--overwrite")
            .args(["--jobs", &jobs.to_string()])
            .args(["--set", &format!("drilling.duration_s={duration_s}")])
            .args(["--set", "drilling.strain_period_s=1e-5"])
            .args(["--set", "output.csv=false", "--set", "output.mat=false"])
            .args([
                "--vary",
                "drilling.commands.percussion_flow_m3_per_s=0.00117,0.00133,0.0015,0.00167",
            ])
            .stdout(std::process::Stdio::null())
            .status()
            .expect("tophammer sweep starts");
        assert!(status.success(), "sweep failed");
    });
    let _ = std::fs::remove_dir_all(&out);
}

/// Four runs of 0.5 s (30 blows each).
#[divan::bench(args = JOBS, sample_count = 3, sample_size = 1)]
fn paper_sweep_of_4(bencher: Bencher, jobs: usize) {
    sweep(bencher, jobs, 0.5);
}

/// Four runs of 3 s (180 blows each): the per-command fixed costs (start, scenario, the
/// parallel model builds, the summary table) weigh less against the runs.
#[divan::bench(args = JOBS, sample_count = 3, sample_size = 1)]
fn paper_sweep_of_4_long(bencher: Bencher, jobs: usize) {
    sweep(bencher, jobs, 3.0);
}
