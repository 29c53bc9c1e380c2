//! The estimator's blow finder on awkward signals (missing blows, a DC offset, clipping, a
//! sampling rate that is not a whole number of microseconds), its errors on bad input, and
//! the tracking filter's change detection.

#[path = "estimator_support.rs"]
mod support;

use support::*;
use tophammer::estimator::blows::robust_noise;
use tophammer::estimator::{
    estimate_signal, BlowEstimate, Estimator, EstimatorParams, GaussianNoise, Tracker,
    TrackingParams,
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

/// The estimates of `n` blows at 60 Hz on boundary `(k, d)` with white noise of `noise_rel`
/// of the signal's peak, that noise's standard deviation and the signal.
fn blows_at_60_hz(k: f64, d: f64, n: usize, noise_rel: f64) -> (Vec<BlowEstimate>, f64, Vec<f64>) {
    let p = paper_string(1e-6);
    let period = 1.0 / 60.0;
    let times: Vec<f64> = (0..n).map(|i| 0.5e-3 + i as f64 * period).collect();
    let clean = simulate(&reference(&p), k, d, &times, n as f64 * period);
    let sigma = noise_rel * peak(&clean);
    let x = noisy(&clean, sigma, 21);
    let est = paper_estimator().run(&x).expect("estimate");
    assert_eq!(est.len(), n, "blows found {}, struck {n}", est.len());
    (est, sigma, x)
}

#[test]
fn later_noise_free_blows_give_d_without_bias_where_the_ringing_model_holds() {
    // The target (no bias above 1 % on noise-free data) on blows 1..4 at 60 Hz, each
    // meeting the earlier blows' ringing (a quarter of the peak on Table I's boundary),
    // which the estimator predicts and subtracts. Before the noise was measured on the quiet
    // part minus the predicted ringing, and floored, the second blow onwards read a noise of
    // the ringing's slope, held a k fitted without noise, and drifted (Table I: -7 % by the
    // sixth blow). Boundaries where the ringing model's k is the rock's or k is identifiable
    // per blow; where k is neither (d = 10 MN s/m with k off the starting guess) the later
    // blows are still biased (docs/model/estimator.md).
    for (k, d) in [(300e6, 4.63e6), (100e6, 0.5e6), (1000e6, 0.5e6)] {
        for e in blows_at_60_hz(k, d, 4, 0.0).0 {
            let err = e.model.d_n_s_per_m / d - 1.0;
            assert!(
                err.abs() < 0.01,
                "boundary ({k:e}, {d:e}), blow {}: d {:.5e} N s/m, error {:+.3} % (tolerance 1 %)",
                e.blow,
                e.model.d_n_s_per_m,
                100.0 * err
            );
        }
    }
}

#[test]
fn the_noise_is_measured_on_the_quiet_part_without_the_earlier_blows_ringing() {
    // Noise of 1e-5 of the peak on five blows at 60 Hz of Table I's boundary: the later
    // blows' quiet parts hold the earlier blows' ringing (27 % of the peak), whose slope
    // per sample is above this noise (at 1 % noise it is not: 1.04 of the true either way).
    // Measured on the quiet part minus the predicted ringing, the noise of blows 1..4 is the
    // true one: mean within 12 % (the median of 199 differences scatters by about 8 % per
    // blow, 4 % over four: 3 sd). A noise read from the ringing made k look identifiable or
    // not at random on noise-free and low-noise signals.
    let (est, sigma, x) = blows_at_60_hz(300e6, 4.63e6, 5, 1e-5);
    let mean = est[1..].iter().map(|e| e.noise_std).sum::<f64>() / 4.0 / sigma;
    assert!(
        (mean - 1.0).abs() < 0.12,
        "noise measured on blows 1..4: {mean:.3} of the true (tolerance 12 %); per blow {:?}",
        est.iter().map(|e| e.noise_std / sigma).collect::<Vec<_>>()
    );
    // The test can fail: the same measure on the raw quiet parts reads the ringing's slope.
    let n_q = 200; // EstimatorParams::quiet_s at 1 MHz
    let mut scratch = vec![0.0; n_q];
    let raw = est[1..]
        .iter()
        .map(|e| {
            let s0 = (e.t_s / 1e-6).round() as usize;
            robust_noise(&x[s0 - n_q..s0], &mut scratch)
        })
        .sum::<f64>()
        / 4.0
        / sigma;
    assert!(
        raw > 1.12,
        "the raw quiet parts' noise {raw:.3} of the true, expected above 1.12 (the ringing); without {mean:.3}"
    );
}
