//! Real-time factor of the coupled drill (`tophammer run` without its plots) on the bundled
//! paper scenario, with the gauge strain recorded at 1 MHz and at 100 kHz.
//!
//! Run: `cargo bench -p tophammer --bench coupled`. Each sample builds nothing: the models are
//! built once, then `Drill::run` drills `SIMULATED_S` from rest into a fresh results folder
//! that streams NPZ only (CSV and MAT off: the text formatting of a 1 MHz CSV is measured by
//! the `record` benchmark). RTF = `SIMULATED_S / (time per run)`, printed by divan as the
//! throughput in `Mitem/s` (one item per simulated microsecond); one core.
//!
//! Before divan's samples the benchmark prints a side-by-side table (what
//! docs/performance.md reports): for each gauge period, `paper_run` and
//! `paper_run_every_step` run alternately three times each, their medians of this thread's
//! CPU time (`/proc/thread-self/schedstat`: a shared guest's other processes do not count),
//! the gain, the RTF and the share of string steps taken in quiet spans.

use std::path::PathBuf;

use divan::Bencher;
use tophammer::record::{OutputFormats, ResultsDir};
use tophammer::scenario::Scenario;
use tophammer::simulator::{Drill, DrillSummary, DrillingParams};

fn main() {
    side_by_side();
    divan::main();
}

/// This thread's CPU time \[s\] (Linux `/proc/thread-self/schedstat`, ns on the CPU), or
/// `None` elsewhere.
fn thread_cpu_s() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    Some(s.split_whitespace().next()?.parse::<f64>().ok()? * 1e-9)
}

/// Prints, per gauge period, the medians of three runs each of the quiet-span path and the
/// every-step path, run alternately (see the module docs).
fn side_by_side() {
    println!("gauge period | paper_run CPU s | every_step CPU s | gain | RTF | held steps");
    for &period in &STRAIN_PERIODS {
        let (drill, plan) = paper_drill(period);
        let every = paper_drill(period).0.with_held_steps(false);
        let (mut fast, mut slow, mut held) = (Vec::new(), Vec::new(), 0);
        for _ in 0..3 {
            for (d, times) in [(&drill, &mut fast), (&every, &mut slow)] {
                let t0 = thread_cpu_s().unwrap_or(0.0);
                let sum = one_run(d, &plan);
                times.push(thread_cpu_s().unwrap_or(0.0) - t0);
                held = held.max(sum.held_steps);
            }
        }
        let median = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[1]
        };
        let (a, b) = (median(&mut fast), median(&mut slow));
        let steps = SIMULATED_S / 1e-6;
        println!(
            "{period:e} s | {a:.3} | {b:.3} | {:.2} | {:.2} | {:.1} %",
            b / a,
            SIMULATED_S / a,
            100.0 * held as f64 / steps
        );
    }
    let _ = std::fs::remove_dir_all(out_dir());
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

/// Gauge recording periods [s]: 1 MHz, 100 kHz, and once per run (no strain recorded to
/// speak of: two rows).
const STRAIN_PERIODS: [f64; 3] = [1e-6, 1e-5, SIMULATED_S];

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
    // one item per simulated microsecond (a string step): divan's "Mitem/s" is the RTF
    let steps = (SIMULATED_S / 1e-6).round() as u64;
    bencher
        .counter(divan::counter::ItemsCount::new(steps))
        .bench_local(|| one_run(&drill, &plan));
    let _ = std::fs::remove_dir_all(out_dir());
}

/// The results folder of the runs (removed after each benchmark).
fn out_dir() -> PathBuf {
    std::env::temp_dir().join(format!("tophammer-bench-coupled-{}", std::process::id()))
}

/// One run of `plan` from rest into a fresh results folder streaming NPZ only.
fn one_run(drill: &Drill, plan: &DrillingParams) -> DrillSummary {
    let out = out_dir();
    let formats = OutputFormats {
        csv: false,
        npz: true,
        mat: false,
        svg: false,
    };
    let mut dir = ResultsDir::create_with(&out, true, formats).expect("results");
    let mut state = drill.initial_state().expect("state");
    let sum = drill
        .run(&mut state, plan, dir.recorder(), None, |_| {})
        .expect("run");
    dir.write_summary(&sum).expect("summary");
    dir.finish(tophammer::record::RunStatus::Complete)
        .expect("finish");
    sum
}
