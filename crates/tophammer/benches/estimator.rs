//! Cost of the bit-rock boundary estimator per blow on the paper's string (gauge at 1.55 m,
//! 1 MHz, a 3 ms signal holding one blow, 1 % noise): the whole streaming estimator (blow
//! finder, incident deconvolution, model-based fit, covariance, wave fit, tracking), on the
//! paper's boundary and on a soft one, with the tabulated fit (the default) and the
//! re-projecting one (the old path) side by side; and the tabulated fit's construction.
//!
//! Run: `cargo bench -p tophammer --bench estimator`.

use divan::{black_box, Bencher};
use tophammer::drill_string::{BoundaryParams, DrillStringModel, DrillStringParams, StringInputs};
use tophammer::estimator::{Estimator, EstimatorParams, GaussianNoise, ModelMethod};
use tophammer::impact::PulseSpec;

fn main() {
    cpu_time_per_blow();
    cpu_time_per_blow_at_60_hz();
    divan::main();
}

/// Prints the CPU time per blow of the default estimator (ringing predicted and subtracted)
/// over 20 blows at 60 Hz of Table I's rock, the first included: the steady state of a rig.
fn cpu_time_per_blow_at_60_hz() {
    let x = blows_signal(&DrillStringParams::default(), 300e6, 4.63e6, 20, 1.0 / 60.0);
    let mut est = estimator(&EstimatorParams::default());
    let (Some(t0), w0) = (thread_cpu_s(), std::time::Instant::now()) else {
        return;
    };
    let mut blows = 0;
    for &v in &x {
        blows += usize::from(black_box(est.push(v).unwrap()).is_some());
    }
    let cpu = (thread_cpu_s().unwrap_or(t0) - t0) / blows as f64;
    let wall = w0.elapsed().as_secs_f64() / blows as f64;
    println!(
        "per blow at 60 Hz, default (ringing subtracted), {blows} blows: {:.0} ns cpu time \
         ({:.0} ns wall)",
        cpu * 1e9,
        wall * 1e9
    );
}

/// This thread's CPU time \[s\] (Linux `/proc/thread-self/schedstat`, ns on the CPU), or
/// `None` elsewhere: the wall-clock figures of a shared guest include other processes' time.
fn thread_cpu_s() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    Some(s.split_whitespace().next()?.parse::<f64>().ok()? * 1e-9)
}

/// Prints the CPU time per blow of the warm tabulated estimator (as `per_blow_tabulated`)
/// over 50 blows of each rock.
fn cpu_time_per_blow() {
    for (k, d) in [(300e6, 4.63e6), (150e6, 1e6)] {
        let x = signal(&DrillStringParams::default(), k, d);
        let mut est = estimator(&EstimatorParams {
            subtract_ringing: false,
            hold_off_s: 2e-3,
            ..Default::default()
        });
        for &v in &x {
            est.push(v).unwrap();
        }
        let n = 50;
        let runs: Vec<Estimator> = (0..n).map(|_| est.clone()).collect();
        let (Some(t0), w0) = (thread_cpu_s(), std::time::Instant::now()) else {
            return;
        };
        for mut e in runs {
            for &v in &x {
                black_box(e.push(v).unwrap());
            }
        }
        let cpu = (thread_cpu_s().unwrap_or(t0) - t0) / n as f64;
        let wall = w0.elapsed().as_secs_f64() / n as f64;
        println!(
            "per blow at ({k:e}, {d:e}), tabulated, no ringing: {:.0} ns cpu time ({:.0} ns \
             wall)",
            cpu * 1e9,
            wall * 1e9
        );
    }
}

/// One blow at 0.5 ms in 3 ms of gauge-0 strain at boundary `(k, d)`, 1 % noise.
fn signal(p: &DrillStringParams, k: f64, d: f64) -> Vec<f64> {
    blows_signal(p, k, d, 1, 0.0)
}

/// `blows` blows every `period` s from 0.5 ms, and 2.5 ms after the last, of gauge-0 strain at
/// boundary `(k, d)`, 1 % noise of the peak.
fn blows_signal(p: &DrillStringParams, k: f64, d: f64, blows: usize, period: f64) -> Vec<f64> {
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
    let n = 3000 + ((blows - 1) as f64 * period / 1e-6).round() as usize;
    let mut x = vec![0.0; n];
    for (i, o) in x.iter_mut().enumerate().skip(1) {
        let t = (i as f64 - 0.5) * 1e-6 - 0.5e-3;
        let u = StringInputs {
            drill_axial_force_n: (0..blows).map(|j| pulse.force(t - j as f64 * period)).sum(),
            ..Default::default()
        };
        s.step(&mut st, &u);
        *o = s.output(&st, &u, g);
    }
    let pk = x.iter().fold(0.0_f64, |a, v| a.max(-v));
    let mut n = GaussianNoise::new(1);
    x.iter().map(|v| v + 0.01 * pk * n.sample()).collect()
}

/// The estimator with `p` on the paper's string at 1 MHz.
fn estimator(p: &EstimatorParams) -> Estimator {
    Estimator::new(&DrillStringParams::default(), 1e-6, p).unwrap()
}

/// One blow's signal through a fresh clone of `est` (the clone is not timed).
fn bench_blow(bencher: Bencher, est: &Estimator, x: &[f64]) {
    bencher
        .with_inputs(|| est.clone())
        .bench_local_values(|mut e| {
            let mut out = None;
            for &v in x {
                if let Some(b) = e.push(v).unwrap() {
                    out = Some(b);
                }
            }
            black_box(out)
        });
}

/// The tabulated fit in steady state: the estimator has seen one blow of this rock (its
/// tracker starts there), no ringing subtraction (the fits, the finder and the tracker).
#[divan::bench(args = [(300e6, 4.63e6), (150e6, 1e6)])]
fn per_blow_tabulated(bencher: Bencher, (k, d): (f64, f64)) {
    let x = signal(&DrillStringParams::default(), k, d);
    let mut est = estimator(&EstimatorParams {
        subtract_ringing: false,
        hold_off_s: 2e-3,
        ..Default::default()
    });
    for &v in &x {
        est.push(v).unwrap();
    }
    bench_blow(bencher, &est, &x);
}

/// The default estimator on a first blow of Table I's rock (ringing prediction included; no
/// re-projection of the ringing model: the rock is the scenario's).
#[divan::bench]
fn per_blow_default_first(bencher: Bencher) {
    let x = signal(&DrillStringParams::default(), 300e6, 4.63e6);
    bench_blow(bencher, &estimator(&EstimatorParams::default()), &x);
}

/// The re-projecting fit (the old path), on a first blow, no ringing subtraction.
#[divan::bench(args = [(300e6, 4.63e6), (150e6, 1e6)], sample_count = 5, sample_size = 1)]
fn per_blow_reprojected(bencher: Bencher, (k, d): (f64, f64)) {
    let x = signal(&DrillStringParams::default(), k, d);
    let p = EstimatorParams {
        method: ModelMethod::Reprojected,
        subtract_ringing: false,
        ..Default::default()
    };
    bench_blow(bencher, &estimator(&p), &x);
}

#[divan::bench(sample_count = 3, sample_size = 1)]
fn build_tabulated() -> Estimator {
    estimator(&EstimatorParams::default())
}
