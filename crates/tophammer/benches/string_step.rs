//! Cost of one 1-us step of the reduced drill string (paper model, Table I), modal against the
//! dense baseline, and of evaluating its outputs.
//!
//! Run: `cargo bench -p tophammer --bench string_step`. Real-time factor of the string alone at
//! the 1 us step: RTF = 1e-6 s / (time per step); `one_ms` runs 1000 steps plus the gauge
//! output, so its time divided into 1 ms is the RTF directly.

use divan::{black_box, Bencher};
use tophammer::drill_string::dense::DenseReducedString;
use tophammer::drill_string::{DrillStringModel, DrillStringParams, StringInputs};

fn main() {
    divan::main();
}

/// The paper model (50 axial + 5 lateral + 5 roll modes), or its axial family alone.
fn paper_model(axial_only: bool) -> DrillStringModel {
    let mut p = DrillStringParams::default();
    if axial_only {
        p.modes.lateral = 0;
        p.modes.roll = 0;
    }
    DrillStringModel::new(&p).expect("paper model")
}

/// A blow-like load on every family, so no state stays at zero.
fn load() -> StringInputs {
    StringInputs {
        drill_axial_force_n: 2e5,
        bit_axial_force_n: -5e4,
        bit_lateral_force_n: 1e3,
        bit_roll_torque_n_m: 5e2,
    }
}

const SHAPES: [&str; 2] = ["paper", "axial_only"];

fn is_axial_only(shape: &str) -> bool {
    shape == "axial_only"
}

/// One complex-diagonal modal step.
#[divan::bench(args = SHAPES, max_time = 2)]
fn modal_step(bencher: Bencher, shape: &str) {
    let m = paper_model(is_axial_only(shape));
    let s = &m.reduced;
    let u = load();
    let mut st = s.zero_state();
    for _ in 0..100 {
        s.step(&mut st, &u);
    }
    bencher.bench_local(|| s.step(black_box(&mut st), black_box(&u)));
}

/// One dense step `x <- Phi x + Gamma u` of the same reduced model.
#[divan::bench(args = SHAPES, max_time = 2)]
fn dense_step(bencher: Bencher, shape: &str) {
    let m = paper_model(is_axial_only(shape));
    let d = DenseReducedString::from_model(&m).expect("dense baseline");
    let u = load();
    let mut st = d.zero_state();
    for _ in 0..100 {
        d.step(&mut st, &u);
    }
    bencher.bench_local(|| d.step(black_box(&mut st), black_box(&u)));
}

/// The gauge strain of the modal model (one output row over the axial modal states).
#[divan::bench(max_time = 2)]
fn gauge_output(bencher: Bencher) {
    let m = paper_model(false);
    let s = &m.reduced;
    let u = load();
    let gauge = s.output_index("string.gauge_0.strain").expect("gauge");
    let mut st = s.zero_state();
    for _ in 0..100 {
        s.step(&mut st, &u);
    }
    bencher.bench_local(|| s.output(black_box(&st), black_box(&u), black_box(gauge)));
}

/// Every standard output of the modal model (gauge strain and stress, bit and drill-end motion,
/// boundary force).
#[divan::bench(max_time = 2)]
fn all_outputs(bencher: Bencher) {
    let m = paper_model(false);
    let s = &m.reduced;
    let u = load();
    let mut st = s.zero_state();
    for _ in 0..100 {
        s.step(&mut st, &u);
    }
    let mut out = vec![0.0; s.outputs().len()];
    bencher.bench_local(|| s.outputs_into(black_box(&st), black_box(&u), black_box(&mut out)));
}

/// One millisecond of simulated time: 1000 modal steps, the gauge read after each.
#[divan::bench(max_time = 2)]
fn one_ms(bencher: Bencher) {
    let m = paper_model(false);
    let s = &m.reduced;
    let u = load();
    let gauge = s.output_index("string.gauge_0.strain").expect("gauge");
    let mut st = s.zero_state();
    bencher.bench_local(|| {
        let mut acc = 0.0;
        for _ in 0..1000 {
            s.step(&mut st, black_box(&u));
            acc += s.output(&st, &u, gauge);
        }
        acc
    });
}

/// The coupled loop's step (`step_observe`): the axial step, then the outputs it needs, with 0,
/// 1, 2 rows (bit displacement and velocity: every step) and 4 rows (and the gauge strain and
/// stress: every recorded step at 1 MHz); lateral and roll at rest (skipped), as in
/// `tophammer run`.
#[divan::bench(args = [0, 1, 2, 4], max_time = 2)]
fn coupled_step_observe(bencher: Bencher, n_rows: usize) {
    let m = paper_model(false);
    let s = &m.reduced;
    let u = StringInputs {
        drill_axial_force_n: 2e5,
        bit_axial_force_n: -5e4,
        ..Default::default()
    };
    let rows: Vec<usize> = [
        "string.bit.displacement",
        "string.bit.velocity",
        "string.gauge_0.strain",
        "string.gauge_0.stress",
    ]
    .iter()
    .take(n_rows)
    .map(|n| s.output_index(n).expect("output"))
    .collect();
    let mut out = vec![0.0; rows.len()];
    let mut st = s.zero_state();
    for _ in 0..100 {
        s.step(&mut st, &u);
    }
    bencher.bench_local(|| {
        s.step_observe(black_box(&mut st), black_box(&u), &rows, &mut out);
        out.first().copied().unwrap_or(0.0)
    });
}

/// A quiet span of the coupled loop, 100 steps with the bit displacement and velocity after
/// each (no bit force: the string on the model's own rock): `stepped` steps and evaluates the
/// two rows (`step_observe`), `held` evaluates them from the tables of held steps
/// (`HeldSteps::span_dynamic`, then `complete2` per step) and advances the state once.
#[divan::bench(args = ["stepped", "held"], max_time = 2)]
fn quiet_span_100(bencher: Bencher, how: &str) {
    let m = paper_model(false);
    let s = &m.reduced;
    let rows = [
        s.output_index("string.bit.displacement").expect("output"),
        s.output_index("string.bit.velocity").expect("output"),
    ];
    let held = s.held_steps(&rows, 100);
    let u = StringInputs {
        drill_axial_force_n: 2e4,
        ..Default::default()
    };
    let mut st = s.zero_state();
    for _ in 0..100 {
        s.step(&mut st, &load());
    }
    let mut out = [0.0; 2];
    bencher.bench_local(|| {
        let mut acc = 0.0;
        if how == "held" {
            let mut span = [0.0; 200];
            held.span_dynamic(s, &st, 2, &mut span);
            for (k, d) in span.chunks_exact(2).enumerate() {
                let [ub, vb] = held.complete2(s, k + 1, [d[0], d[1]], &u, &[]);
                acc += ub * vb;
            }
            held.advance(s, &mut st, 100, &u, &[]);
        } else {
            for _ in 0..100 {
                s.step_observe(&mut st, &u, &rows, &mut out);
                acc += out[0] * out[1];
            }
        }
        black_box(acc)
    });
}
