//! The wave string (issue 20) against the FE modal string: one string step and one gauge read
//! for rods of 3.1 m and 31 m (the wave string's cost must not grow with the length), and the
//! coupled paper scenario on either model in the same run, the gauge at 1 MHz.
//!
//! Run: `cargo bench -p tophammer --bench wave`. Both models with Table I's damping (the wave
//! string's recursive loss filters: order 14 at each rod end). For the coupled runs divan's
//! throughput in `Mitem/s` (one item per simulated microsecond) is the real-time factor; one
//! core. Before divan's table the bench prints, for docs/performance.md, one coupled run of
//! each model in turn (three rounds, the best of each): its wall time, real-time factor, and
//! the wave string's factor over the FE string's (a ratio, fair on a shared machine).

use std::path::PathBuf;

use divan::{black_box, Bencher};
use tophammer::drill_string::{
    DrillStringModel, DrillStringParams, StringInputs, StringModel, WaveString,
};
use tophammer::record::{OutputFormats, ResultsDir};
use tophammer::scenario::Scenario;
use tophammer::simulator::Drill;

fn main() {
    print_real_time_factors();
    divan::main();
}

/// One coupled run of each model per round, three rounds: the best wall time of each, its
/// real-time factor and the ratio, printed.
fn print_real_time_factors() {
    let (wave, fe) = (paper("wave"), paper("fe_modal"));
    let (wave_drill, fe_drill) = (
        wave.wave_drill().expect("wave drill"),
        fe.drill().expect("drill"),
    );
    let (mut t_wave, mut t_fe) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..3 {
        t_wave = t_wave.min(timed_run(&wave, &wave_drill));
        t_fe = t_fe.min(timed_run(&fe, &fe_drill));
    }
    let (rtf_wave, rtf_fe) = (SIMULATED_S / t_wave, SIMULATED_S / t_fe);
    println!(
        "coupled paper scenario, {SIMULATED_S} s simulated, gauge at 1 MHz, NPZ, one core, best \
         of 3:\n  wave string: {t_wave:.3} s wall, {rtf_wave:.3} x real time\n  FE string:   \
         {t_fe:.3} s wall, {rtf_fe:.3} x real time\n  wave / FE:   {:.3}",
        rtf_wave / rtf_fe
    );
}

/// The wall time of one coupled run of `sc` on `drill` \[s\].
fn timed_run<S: StringModel>(sc: &Scenario, drill: &Drill<S>) -> f64 {
    let start = std::time::Instant::now();
    black_box(coupled_run(sc, drill));
    start.elapsed().as_secs_f64()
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

/// The coupled paper scenario on `drill`, NPZ streamed into a fresh folder (removed after).
fn coupled_run<S: StringModel>(
    sc: &Scenario,
    drill: &Drill<S>,
) -> tophammer::simulator::DrillSummary {
    let out = std::env::temp_dir().join(format!("tophammer-bench-wave-{}", std::process::id()));
    let formats = OutputFormats {
        csv: false,
        npz: true,
        mat: false,
        svg: false,
    };
    let mut dir = ResultsDir::create_with(&out, true, formats).expect("results");
    let mut state = drill.initial_state().expect("state");
    let sum = drill
        .run(&mut state, &sc.drilling, dir.recorder(), None, |_| {})
        .expect("run");
    dir.finish(tophammer::record::RunStatus::Complete)
        .expect("finish");
    let _ = std::fs::remove_dir_all(&out);
    sum
}

/// The coupled run under divan, one item per simulated microsecond.
fn run_bench<S: StringModel>(bencher: Bencher, sc: &Scenario, drill: &Drill<S>) {
    let steps = (SIMULATED_S / 1e-6).round() as u64;
    bencher
        .counter(divan::counter::ItemsCount::new(steps))
        .bench_local(|| coupled_run(sc, drill));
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
