//! Cost of the bit-rock boundary estimator per blow on the paper's string (gauge at 1.55 m,
//! 1 MHz, a 3 ms signal holding one blow, 1 % noise): the whole streaming estimator (blow
//! finder, incident deconvolution, model-based fit with its re-projections, covariance, wave
//! fit, tracking), on the paper's boundary and on a soft one.
//!
//! Run: `cargo bench -p tophammer --bench estimator`.

use divan::{black_box, Bencher};
use tophammer::drill_string::{BoundaryParams, DrillStringModel, DrillStringParams, StringInputs};
use tophammer::estimator::{Estimator, EstimatorParams, GaussianNoise};
use tophammer::impact::PulseSpec;

fn main() {
    divan::main();
}

/// One blow at 0.5 ms in 3 ms of gauge-0 strain at boundary `(k, d)`, 1 % noise.
fn signal(p: &DrillStringParams, k: f64, d: f64) -> Vec<f64> {
    let s = DrillStringModel::new(p).unwrap().reduced;
    let b = BoundaryParams {
        k_axial_n_per_m: k,
        d_axial_n_s_per_m: d,
        ..*s.boundary()
    };
    let s = s.with_boundary(&b).unwrap();
    let g = s.output_index("string.gauge_0.strain").unwrap();
    let pulse = PulseSpec::default();
    let mut st = s.zero_state();
    let mut x = vec![0.0; 3000];
    for (i, o) in x.iter_mut().enumerate().skip(1) {
        let u = StringInputs {
            drill_axial_force_n: pulse.force((i as f64 - 0.5) * 1e-6 - 0.5e-3),
            ..Default::default()
        };
        s.step(&mut st, &u);
        *o = s.output(&st, &u, g);
    }
    let pk = x.iter().fold(0.0_f64, |a, v| a.max(-v));
    let mut n = GaussianNoise::new(1);
    x.iter().map(|v| v + 0.01 * pk * n.sample()).collect()
}

#[divan::bench(args = [(300e6, 4.63e6), (150e6, 1e6)])]
fn per_blow(bencher: Bencher, (k, d): (f64, f64)) {
    let p = DrillStringParams::default();
    let x = signal(&p, k, d);
    let est = Estimator::new(&p, 1e-6, &EstimatorParams::default()).unwrap();
    bencher.bench_local(|| {
        let mut e = est.clone();
        let mut out = None;
        for &v in &x {
            if let Some(b) = e.push(v).unwrap() {
                out = Some(b);
            }
        }
        black_box(out)
    });
}
