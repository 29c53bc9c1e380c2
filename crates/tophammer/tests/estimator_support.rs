//! Shared helpers of the estimator tests (included by `#[path]`; no tests of its own): blows
//! simulated on the paper's string with a known boundary, and seeded gauge noise.
#![allow(dead_code)]

use tophammer::drill_string::{
    BoundaryParams, DrillStringModel, DrillStringParams, ReducedString, StringInputs,
};
use tophammer::estimator::GaussianNoise;
use tophammer::impact::PulseSpec;

/// The paper's string (Table I, gauge at 1.55 m) sampled every `dt` s.
pub fn paper_string(dt: f64) -> DrillStringParams {
    DrillStringParams {
        time_step_s: dt,
        ..Default::default()
    }
}

/// The reduced model of `p` (its boundary: the estimator's starting guess).
pub fn reference(p: &DrillStringParams) -> ReducedString {
    DrillStringModel::new(p).expect("paper string").reduced
}

/// The paper's 200 MPa, 200 us blow.
pub fn pulse() -> PulseSpec {
    PulseSpec::default()
}

/// Gauge-0 strain of `reference` re-projected to `(k, d)`, with blows starting at
/// `blow_times` \[s\], sampled every step for `duration` s.
pub fn simulate(
    reference: &ReducedString,
    k: f64,
    d: f64,
    blow_times: &[f64],
    duration: f64,
) -> Vec<f64> {
    let b = BoundaryParams {
        k_axial_n_per_m: k,
        d_axial_n_s_per_m: d,
        ..*reference.boundary()
    };
    let s = reference.with_boundary(&b).expect("boundary");
    let gauge = s.output_index("string.gauge_0.strain").unwrap();
    let dt = s.dt();
    let pulse = pulse();
    let n = (duration / dt).round() as usize;
    let mut st = s.zero_state();
    let mut out = vec![0.0; n];
    for (i, o) in out.iter_mut().enumerate().skip(1) {
        let tm = (i as f64 - 0.5) * dt;
        let f: f64 = blow_times.iter().map(|&tb| pulse.force(tm - tb)).sum();
        let u = StringInputs {
            drill_axial_force_n: f,
            ..Default::default()
        };
        s.step(&mut st, &u);
        *o = s.output(&st, &u, gauge);
    }
    out
}

/// Peak compressive strain of `x` (positive).
pub fn peak(x: &[f64]) -> f64 {
    x.iter().fold(0.0_f64, |a, v| a.max(-v))
}

/// `x` plus white noise of standard deviation `sigma` from seed `seed`.
pub fn noisy(x: &[f64], sigma: f64, seed: u64) -> Vec<f64> {
    let mut g = GaussianNoise::new(seed);
    x.iter().map(|v| v + sigma * g.sample()).collect()
}

/// The estimator of the paper's string at 1 MHz with the default settings, built once per
/// test binary (its grid costs a few seconds in the test profile) and cloned by each use.
pub fn paper_estimator() -> tophammer::estimator::Estimator {
    static E: std::sync::OnceLock<tophammer::estimator::Estimator> = std::sync::OnceLock::new();
    E.get_or_init(|| {
        tophammer::estimator::Estimator::new(&paper_string(1e-6), 1e-6, &Default::default())
            .expect("paper estimator")
    })
    .clone()
}
