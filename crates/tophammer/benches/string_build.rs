//! Cost of building the drill-string model at the paper's mesh (90 rod elements) and a ten
//! times finer one (900), stage by stage: assembly (eqs. 14-21), the generalized symmetric
//! eigendecomposition of each family (eq. 27), the reduced complex-diagonal model (eq. 28 and
//! its exact discretisation), the whole `DrillStringModel::new`, and the dense baseline's
//! Van Loan discretisation. Modes kept: the default 50 axial + 5 lateral + 5 roll.
//!
//! Run: `cargo bench -p tophammer --bench string_build`.

use divan::{black_box, Bencher};
use tophammer::drill_string::dense::DenseReducedString;
use tophammer::drill_string::{
    AssembledString, DrillStringModel, DrillStringParams, ReducedString, SegmentParams, StringModes,
};

fn main() {
    divan::main();
}

const RODS: [usize; 2] = [90, 900];

fn params(n_rod: usize) -> DrillStringParams {
    DrillStringParams {
        rod: SegmentParams {
            n_elements: n_rod,
            ..SegmentParams::paper_rod()
        },
        ..Default::default()
    }
}

/// Mesh and global family matrices.
#[divan::bench(args = RODS, sample_count = 5, sample_size = 1)]
fn assembly(bencher: Bencher, n_rod: usize) {
    let p = params(n_rod);
    bencher.bench_local(|| AssembledString::new(black_box(&p)).expect("assembly"));
}

/// All modes of the three families.
#[divan::bench(args = RODS, sample_count = 3, sample_size = 1)]
fn eigenmodes(bencher: Bencher, n_rod: usize) {
    let a = AssembledString::new(&params(n_rod)).expect("assembly");
    bencher.bench_local(|| StringModes::new(black_box(&a)).expect("modes"));
}

/// Projection, complex eigendecomposition of `A_s` and the diagonal discretisation.
#[divan::bench(args = RODS, sample_count = 5, sample_size = 1)]
fn reduced(bencher: Bencher, n_rod: usize) {
    let p = params(n_rod);
    let a = AssembledString::new(&p).expect("assembly");
    let m = StringModes::new(&a).expect("modes");
    let counts = m.kept_counts(&p.modes).expect("counts");
    bencher.bench_local(|| ReducedString::new(black_box(&p), &a, &m, counts).expect("reduced"));
}

/// The whole build, `DrillStringModel::new`.
#[divan::bench(args = RODS, sample_count = 3, sample_size = 1)]
fn model_new(bencher: Bencher, n_rod: usize) {
    let p = params(n_rod);
    bencher.bench_local(|| DrillStringModel::new(black_box(&p)).expect("model"));
}

/// The dense baseline: projection plus the augmented matrix exponential of each family.
#[divan::bench(args = RODS, sample_count = 5, sample_size = 1)]
fn dense_discretisation(bencher: Bencher, n_rod: usize) {
    let m = DrillStringModel::new(&params(n_rod)).expect("model");
    bencher.bench_local(|| DenseReducedString::from_model(black_box(&m)).expect("dense"));
}
