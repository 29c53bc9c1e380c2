//! The estimator's blow finder on awkward signals (missing blows, a DC offset, clipping, a
//! sampling rate that is not a whole number of microseconds), its errors on bad input, and
//! the tracking filter's change detection.

#[path = "estimator_support.rs"]
mod support;

use support::*;
use tophammer::estimator::{
    estimate_signal, Estimator, EstimatorParams, GaussianNoise, Tracker, TrackingParams,
};
use tophammer::{ModelError, SimError};

fn params() -> EstimatorParams {
    EstimatorParams {
        hold_off_s: 3e-3,
        ..Default::default()
    }
}

#[test]
fn blow_finder_skips_missing_blows_and_removes_a_dc_offset_at_1_3_mhz() {
    // Blows at 60 Hz with the third one missing, a DC offset of 0.3 of the incident peak
    // (a gauge bridge off balance) and 1 % noise, sampled at 1.3 MHz (dt = 0.769... us). The
    // finder must find the four blows at their times (to the record's lead, n_d + n_lead
    // samples before the front) and the fit must still give d.
    let dt = 1.0 / 1.3e6;
    let p = paper_string(dt);
    let r = reference(&p);
    let period = 1.0 / 60.0;
    let times = [
        0.5e-3,
        0.5e-3 + period,
        0.5e-3 + 3.0 * period,
        0.5e-3 + 4.0 * period,
    ];
    let clean = simulate(&r, 300e6, 2e6, &times, 5.0 * period);
    let pk = peak(&clean);
    let x: Vec<f64> = noisy(&clean, 0.01 * pk, 5)
        .iter()
        .map(|v| v + 0.3 * pk)
        .collect();
    let mut e13 = Estimator::new(&p, dt, &params()).expect("estimator at 1.3 MHz");
    let g = *e13.geometry();
    let est = e13.run(&x).expect("estimate");
    assert_eq!(
        est.len(),
        times.len(),
        "blows found {}, expected {}",
        est.len(),
        times.len()
    );
    for (e, tb) in est.iter().zip(times) {
        let front = e.t_s + g.lead_steps as f64 * dt;
        assert!(
            (front - tb).abs() < 20e-6,
            "blow at {tb} s found with its front at {front} s (tolerance 20 us)"
        );
        assert!(
            (e.noise_std / (0.01 * pk) - 1.0).abs() < 0.25,
            "noise measured {:e}, true {:e}, tolerance 25 % (a 260-sample median)",
            e.noise_std,
            0.01 * pk
        );
        // Later blows start while the earlier ones still ring (a third of the peak after
        // 17 ms): the estimator subtracts the ringing its own model predicts from the forces
        // it reconstructed. Tolerance: 4 standard deviations plus 1 % for the prediction's
        // error (the earlier blows' reconstructed forces and tracked boundary).
        let err = e.model.d_n_s_per_m / 2e6 - 1.0;
        assert!(
            err.abs() < 4.0 * e.model.d_std_n_s_per_m / 2e6 + 0.01,
            "blow at {tb} s: d {:e} against 2e6, tolerance 4 std {:e} + 1 %",
            e.model.d_n_s_per_m,
            e.model.d_std_n_s_per_m
        );
    }
    // The test can fail: without the subtraction the later blows are far off.
    let mut plain = Estimator::new(
        &p,
        dt,
        &EstimatorParams {
            subtract_ringing: false,
            ..params()
        },
    )
    .expect("estimator without ringing subtraction");
    let worst = plain.run(&x).expect("estimate")[1..]
        .iter()
        .map(|e| (e.model.d_n_s_per_m / 2e6 - 1.0).abs())
        .fold(0.0, f64::max);
    assert!(
        worst > 0.1,
        "without ringing subtraction the later blows' worst d error is {worst:.3}, expected \
         above 0.1 (the known failure the subtraction fixes)"
    );
}

#[test]
fn a_clipped_blow_is_flagged_and_not_fitted() {
    let p = paper_string(1e-6);
    let clean = simulate(&reference(&p), 300e6, 4.63e6, &[0.5e-3], 3.5e-3);
    let rail = 0.8 * peak(&clean);
    let x: Vec<f64> = clean.iter().map(|v| v.max(-rail)).collect();
    let est = paper_estimator().run(&x).expect("estimate");
    assert_eq!(est.len(), 1, "blows found {}", est.len());
    assert!(
        est[0].clipped,
        "a signal held at -{rail:e} for many samples is not flagged clipped"
    );
    assert_eq!(
        est[0].model.d_n_s_per_m, 0.0,
        "a clipped blow must not be fitted"
    );
}

#[test]
fn bad_input_gives_errors_naming_the_problem() {
    let p = paper_string(1e-6);
    let e = estimate_signal(&p, 1e-6, &[0.0; 100], &params()).unwrap_err();
    assert!(e.to_string().contains("signal length"), "too short: {e}");
    let mut x = vec![0.0; 4000];
    x[1234] = f64::NAN;
    match paper_estimator().run(&x).unwrap_err() {
        SimError::NonFinite { quantity, t, .. } => {
            assert!(
                quantity.contains("strain") && (t - 1.234e-3).abs() < 1e-9,
                "NaN at {t}: {quantity}"
            )
        }
        other => panic!("NaN sample: {other}"),
    }
    let mut off = p.clone();
    off.gauge_positions_m = vec![3.2];
    match Estimator::new(&off, 1e-6, &params()).unwrap_err() {
        ModelError::ParamOutOfRange { name, value, .. } => {
            assert!(
                name.contains("gauge_positions_m[0]") && value == 3.2,
                "gauge off the rod: {name} = {value}"
            )
        }
        other => panic!("gauge off the rod: {other}"),
    }
    let slow = Estimator::new(&paper_string(10e-6), 10e-6, &params()).unwrap_err();
    assert!(
        slow.to_string().contains("200 kHz"),
        "100 kHz sampling: {slow}"
    );
}

/// Per-blow estimates of `ln d` with a relative spread `rel` around `d(b)`.
fn run_tracker(blows: usize, rel: f64, seed: u64, d: impl Fn(usize) -> f64) -> Vec<bool> {
    let mut t = Tracker::new(TrackingParams::default());
    let mut g = GaussianNoise::new(seed);
    // k unidentifiable: its variance is that of a 100 % spread, as the estimator reports
    let cov = [[1.0, 0.0], [0.0, rel * rel]];
    (0..blows)
        .map(|b| {
            t.update(
                [300e6_f64.ln() + g.sample(), d(b).ln() + rel * g.sample()],
                cov,
            )
            .change
        })
        .collect()
}

#[test]
fn a_doubled_d_is_detected_within_three_blows_without_false_alarms_over_1000_blows() {
    // The tracker on per-blow estimates with the 3 % spread of d (the estimator's
    // own per-blow output is tested in estimator_recovery.rs): 1000 blows of constant rock
    // raise no alarm; d doubled at blow 50 raises one within 3 blows.
    let quiet = run_tracker(1000, 0.03, 11, |_| 4.63e6);
    assert_eq!(
        quiet.iter().filter(|c| **c).count(),
        0,
        "false alarms over 1000 blows of constant rock"
    );
    for seed in 0..20 {
        let alarms = run_tracker(100, 0.03, 100 + seed, |b| if b < 50 { 2e6 } else { 4e6 });
        let first = alarms.iter().position(|c| *c);
        assert!(
            first.is_some_and(|b| (50..53).contains(&b)),
            "seed {seed}: first alarm at {first:?}, change at blow 50"
        );
    }
}
