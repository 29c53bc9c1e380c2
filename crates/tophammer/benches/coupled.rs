//! Real-time factor of the coupled drill (`tophammer run` without its plots) on the bundled
//! paper scenario, with the gauge strain recorded at 1 MHz and at 100 kHz.
//!
//! Run: `cargo bench -p tophammer --bench coupled`. Each sample builds nothing: the models are
//! built once, then `Drill::run` drills `SIMULATED_S` from rest into a fresh results folder
//! that streams NPZ only (CSV and MAT off: the text formatting of a 1 MHz CSV is measured by
//! the `record` benchmark). RTF = `SIMULATED_S / (time per run)`, printed by divan as the
//! throughput in `Mitem/s` (one item per simulated microsecond); one core.

use std::path::PathBuf;

use divan::Bencher;
use tophammer::record::{OutputFormats, ResultsDir};
use tophammer::scenario::Scenario;
use tophammer::simulator::{Drill, DrillingParams};

fn main() {
    divan::main();
}

/// Simulated time of one sample [s]: the bundled scenario's whole second, with its
/// bit-boundary damping varying from 0.3 s on (re-projections of the string included).
const SIMULATED_S: f64 = 1.0;

fn paper_drill(strain_period_s: f64) -> (Drill, DrillingParams) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper.toml");
    let sets = [
        format!("drilling.strain_period_s={strain_period_s:e}"),
        format!("drilling.duration_s={SIMULATED_S}"),
    ];
    let sc = Scenario::load(&path, &sets).expect("paper scenario");
    (sc.drill().expect("drill"), sc.drilling)
}

/// Gauge recording periods: 1 MHz and 100 kHz [s].
const STRAIN_PERIODS: [f64; 2] = [1e-6, 1e-5];

/// One run of `SIMULATED_S` (1 s: 60 blows) of the paper scenario; the RTF is
/// `1 s / time`.
#[divan::bench(args = STRAIN_PERIODS, sample_count = 5, sample_size = 1)]
fn paper_run(bencher: Bencher, strain_period_s: f64) {
    run_bench(bencher, paper_drill(strain_period_s));
}

/// The same runs with every string step stepped (`Drill::with_held_steps(false)`: no tables
/// for the quiet spans), side by side with `paper_run`.
#[divan::bench(args = STRAIN_PERIODS, sample_count = 5, sample_size = 1)]
fn paper_run_every_step(bencher: Bencher, strain_period_s: f64) {
    let (drill, plan) = paper_drill(strain_period_s);
    run_bench(bencher, (drill.with_held_steps(false), plan));
}

fn run_bench(bencher: Bencher, (drill, plan): (Drill, DrillingParams)) {
    let out = std::env::temp_dir().join(format!("tophammer-bench-coupled-{}", std::process::id()));
    let formats = OutputFormats {
        csv: false,
        npz: true,
        mat: false,
        svg: false,
    };
    // one item per simulated microsecond (a string step): divan's "Mitem/s" is the RTF
    let steps = (SIMULATED_S / 1e-6).round() as u64;
    bencher
        .counter(divan::counter::ItemsCount::new(steps))
        .bench_local(|| {
            let mut dir = ResultsDir::create_with(&out, true, formats.clone()).expect("results");
            let mut state = drill.initial_state().expect("state");
            let sum = drill
                .run(&mut state, &plan, dir.recorder(), None, |_| {})
                .expect("run");
            dir.write_summary(&sum).expect("summary");
            dir.finish(tophammer::record::RunStatus::Complete)
                .expect("finish");
            sum
        });
    let _ = std::fs::remove_dir_all(&out);
}
