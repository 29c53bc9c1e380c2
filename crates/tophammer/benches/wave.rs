//! The wave string (issue 20) against the FE modal string: one string step and one gauge read
//! for rods of 3.1 m and 31 m (the wave string's cost must not grow with the length), and the
//! coupled paper scenario on either model in the same run, the gauge at 1 MHz.
//!
//! Run: `cargo bench -p tophammer --bench wave`. Both models with Table I's damping (the wave
//! string's recursive loss filters: order 14 at each rod end). For the coupled runs divan's
//! throughput in `Mitem/s` (one item per simulated microsecond) is the real-time factor; one
//! core.

use std::path::PathBuf;

use divan::{black_box, Bencher};
use tophammer::drill_string::{
    DrillStringModel, DrillStringParams, StringInputs, StringModel, WaveString,
};
use tophammer::record::{OutputFormats, ResultsDir};
use tophammer::scenario::Scenario;
use tophammer::simulator::Drill;

fn main() {
    divan::main();
}

/// Rod lengths of the per-step benchmarks [m].
const RODS: [f64; 2] = [3.1, 31.0];

/// The paper's string with a rod of `rod_m` (elements in proportion for the FE string: 90 per
/// 3.1 m), Table I's damping.
fn params(rod_m: f64) -> DrillStringParams {
    let mut p = DrillStringParams::default();
    p.rod.length_m = rod_m;
    p.rod.n_elements = (90.0 * rod_m / 3.1).round() as usize;
    p
}

fn load() -> StringInputs {
    StringInputs {
        drill_axial_force_n: 2e5,
        bit_axial_force_n: -5e4,
        ..Default::default()
    }
}

/// One step of `s` after 2000 loaded ones.
fn bench_step<S: StringModel>(bencher: Bencher, s: &S) {
    let u = load();
    let mut st = s.zero_state();
    for _ in 0..2000 {
        s.step(&mut st, &u);
    }
    bencher.bench_local(|| s.step(black_box(&mut st), black_box(&u)));
}

/// One read of gauge 0's strain.
fn bench_gauge<S: StringModel>(bencher: Bencher, s: &S) {
    let u = load();
    let mut st = s.zero_state();
    for _ in 0..2000 {
        s.step(&mut st, &u);
    }
    let i = s.output_index("string.gauge_0.strain").expect("gauge");
    bencher.bench_local(|| s.output(black_box(&st), black_box(&u), i));
}

#[divan::bench(args = RODS, max_time = 2)]
fn wave_step(bencher: Bencher, rod_m: f64) {
    bench_step(bencher, &WaveString::new(&params(rod_m)).expect("wave"));
}

#[divan::bench(args = RODS, max_time = 2)]
fn wave_gauge(bencher: Bencher, rod_m: f64) {
    bench_gauge(bencher, &WaveString::new(&params(rod_m)).expect("wave"));
}

/// The FE string keeps its default 50 axial, 5 lateral and 5 roll modes at either length.
#[divan::bench(args = RODS, max_time = 2)]
fn fe_modal_step(bencher: Bencher, rod_m: f64) {
    bench_step(
        bencher,
        &DrillStringModel::new(&params(rod_m)).unwrap().reduced,
    );
}

#[divan::bench(args = RODS, max_time = 2)]
fn fe_modal_gauge(bencher: Bencher, rod_m: f64) {
    bench_gauge(
        bencher,
        &DrillStringModel::new(&params(rod_m)).unwrap().reduced,
    );
}

/// Simulated time of a coupled run [s] (12 blows).
const SIMULATED_S: f64 = 0.2;

fn paper(model: &str) -> Scenario {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper.toml");
    let sets = [
        format!("drill_string.model=\"{model}\""),
        "drilling.strain_period_s=1e-6".into(),
        format!("drilling.duration_s={SIMULATED_S}"),
    ];
    Scenario::load(&path, &sets).expect("paper scenario")
}

/// The coupled paper scenario on `drill`, NPZ streamed into a fresh folder.
fn run_bench<S: StringModel>(bencher: Bencher, sc: &Scenario, drill: &Drill<S>) {
    let out = std::env::temp_dir().join(format!("tophammer-bench-wave-{}", std::process::id()));
    let formats = OutputFormats {
        csv: false,
        npz: true,
        mat: false,
        svg: false,
    };
    let steps = (SIMULATED_S / 1e-6).round() as u64;
    bencher
        .counter(divan::counter::ItemsCount::new(steps))
        .bench_local(|| {
            let mut dir = ResultsDir::create_with(&out, true, formats.clone()).expect("results");
            let mut state = drill.initial_state().expect("state");
            let sum = drill
                .run(&mut state, &sc.drilling, dir.recorder(), None, |_| {})
                .expect("run");
            dir.finish(tophammer::record::RunStatus::Complete)
                .expect("finish");
            sum
        });
    let _ = std::fs::remove_dir_all(&out);
}

#[divan::bench(sample_count = 5, sample_size = 1)]
fn coupled_wave(bencher: Bencher) {
    let sc = paper("wave");
    run_bench(bencher, &sc, &sc.wave_drill().expect("wave drill"));
}

#[divan::bench(sample_count = 5, sample_size = 1)]
fn coupled_fe_modal(bencher: Bencher) {
    let sc = paper("fe_modal");
    run_bench(bencher, &sc, &sc.drill().expect("drill"));
}
