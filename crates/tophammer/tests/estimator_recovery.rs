//! The estimator on simulated blows of the paper's string (Table I geometry, gauge at 1.55 m,
//! 1 MHz) with a known boundary: noise-free recovery over the range, the tabulated fit
//! against the re-projecting one, the reported standard deviations against the scatter of 100
//! noisy repetitions, and the identifiability of `k`. The blows are simulated by the same
//! reduced model re-projected to the true boundary (`ReducedString::with_boundary`), so the
//! model-based fit has no model error here other than the grid's interpolation; the estimator
//! sees only the strain.

#[path = "estimator_support.rs"]
mod support;

use support::*;
use tophammer::estimator::{BlowEstimate, Estimator, EstimatorParams, ModelMethod};

/// One blow at 0.5 ms in 3.5 ms of signal, estimated by `est`.
fn blow_by(mut est: Estimator, k: f64, d: f64, noise_rel: f64, seed: u64) -> BlowEstimate {
    let x = simulate(&reference(&paper_string(1e-6)), k, d, &[0.5e-3], 3.5e-3);
    let x = noisy(&x, noise_rel * peak(&x), seed);
    let est = est.run(&x).expect("estimate");
    assert_eq!(est.len(), 1, "blows found: {}, expected 1", est.len());
    est[0]
}

/// One blow estimated with the default settings.
fn one_blow(k: f64, d: f64, noise_rel: f64, seed: u64) -> BlowEstimate {
    blow_by(paper_estimator(), k, d, noise_rel, seed)
}

#[test]
fn tabulated_fit_equals_the_reprojected_fit_between_grid_nodes() {
    // The tabulated fit interpolates exact responses (Catmull-Rom, O(h^3)); the re-projecting
    // fit is exact for the model at every trial boundary. Off the nodes (370 MN/m and
    // 3.1 MN s/m lie inside cells), noise-free and with 1 % noise, they must agree on d to
    // 0.3 % (measured 0.05 to 0.15 %: the interpolation error at the default spacing) and on
    // the reported standard deviation of d to 5 %.
    let old = Estimator::new(
        &paper_string(1e-6),
        1e-6,
        &EstimatorParams {
            method: ModelMethod::Reprojected,
            ..Default::default()
        },
    )
    .expect("reprojecting estimator");
    for noise in [0.0, 0.01] {
        let (k, d) = (370e6, 3.1e6);
        let a = one_blow(k, d, noise, 21).model;
        let b = blow_by(old.clone(), k, d, noise, 21).model;
        let rel = a.d_n_s_per_m / b.d_n_s_per_m - 1.0;
        assert!(
            rel.abs() < 3e-3,
            "d at noise {noise}: tabulated {:e}, re-projected {:e}, difference {rel:.5}, \
             tolerance 0.003",
            a.d_n_s_per_m,
            b.d_n_s_per_m
        );
        if noise > 0.0 {
            let rs = a.d_std_n_s_per_m / b.d_std_n_s_per_m - 1.0;
            assert!(
                rs.abs() < 0.05,
                "std of d: tabulated {:e}, re-projected {:e}, tolerance 5 %",
                a.d_std_n_s_per_m,
                b.d_std_n_s_per_m
            );
        }
    }
}

#[test]
fn noise_free_blows_give_the_true_boundary_over_the_range() {
    // d within 1 % (the bias target); k within 10 % where the boundary is soft enough
    // for k to show (d <= 2 MN s/m); the residual is the deconvolution's ridge error only.
    for (k, d) in [
        (100e6, 0.5e6),
        (1000e6, 0.5e6),
        (300e6, 2e6),
        (300e6, 4.63e6),
        (1000e6, 10e6),
    ] {
        let e = one_blow(k, d, 0.0, 0);
        let err_d = e.model.d_n_s_per_m / d - 1.0;
        assert!(
            err_d.abs() < 0.01,
            "model fit d at k = {k:e}, d = {d:e}: {:e}, error {err_d:.4}, tolerance 0.01",
            e.model.d_n_s_per_m
        );
        if d <= 2e6 {
            let err_k = e.model.k_n_per_m / k - 1.0;
            assert!(
                err_k.abs() < 0.10,
                "model fit k at k = {k:e}, d = {d:e}: {:e}, error {err_k:.4}, tolerance 0.10",
                e.model.k_n_per_m
            );
        }
        eprintln!(
            "k {k:e} d {d:e}: model k {:e} d {:e}; wave k {:e} d {:e}",
            e.model.k_n_per_m, e.model.d_n_s_per_m, e.wave.k_n_per_m, e.wave.d_n_s_per_m
        );
    }
}

/// Mean and standard deviation.
fn mean_std(v: &[f64]) -> (f64, f64) {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    let s = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt();
    (m, s)
}

#[test]
fn reported_standard_deviations_match_the_scatter_of_noisy_repetitions() {
    // 100 repetitions, gauge noise 1 % of the incident peak. With 100 samples the sample
    // standard deviation itself scatters by 1/sqrt(2 * 99) = 7 %: the 20 % is about
    // three of those.
    let r = reference(&paper_string(1e-6));
    let params = EstimatorParams {
        hold_off_s: 3e-3,
        subtract_ringing: false,
        ..Default::default()
    };
    let plain = Estimator::new(&paper_string(1e-6), 1e-6, &params).expect("estimator");
    let mut failures: Vec<String> = Vec::new();
    for (k, d) in [(300e6, 4.63e6), (150e6, 1e6)] {
        let clean = simulate(&r, k, d, &[0.5e-3], 3.5e-3);
        let sigma = 0.01 * peak(&clean);
        let reps = 100;
        let mut x = Vec::with_capacity(reps * clean.len());
        for i in 0..reps {
            x.extend(noisy(&clean, sigma, 1000 + i as u64));
        }
        // the repetitions in one signal, the tracker giving each blow its start (as on a
        // rig); they are not a continuous run, so no ringing is subtracted
        let est = plain.clone().run(&x).expect("estimate");
        assert_eq!(
            est.len(),
            reps,
            "blows found: {}, expected {reps}",
            est.len()
        );
        let d_hat: Vec<f64> = est.iter().map(|e| e.model.d_n_s_per_m).collect();
        let d_std: Vec<f64> = est.iter().map(|e| e.model.d_std_n_s_per_m).collect();
        let (m, s) = mean_std(&d_hat);
        let (reported, _) = mean_std(&d_std);
        eprintln!(
            "k {k:e} d {d:e}: d mean {m:e} scatter {s:e} reported {reported:e}; k ident {}",
            est.iter().filter(|e| e.model.k_identifiable).count()
        );
        if (s / reported - 1.0).abs() > 0.2 {
            failures.push(format!(
                "d at {d:e}: scatter {s:e} against reported std {reported:e}, tolerance 20 %"
            ));
        }
        // The 3 % per blow is a target, not a law: on Table I's boundary the scatter
        // is 3.5 % (docs/model/estimator.md, not met), 0.84 % on the soft one. What is
        // asserted is that the reported standard deviation is honest (above) and the mean
        // unbiased: within 3 standard errors, plus 0.5 % for the ridge (1e-4) that keeps the
        // normal equations regular where k is barely seen.
        let se = s / (reps as f64).sqrt();
        if (m - d).abs() > 3.0 * se + 0.005 * d {
            failures.push(format!(
                "d mean {m:e} against {d:e}, tolerance 3 standard errors {:e} + 0.5 %",
                3.0 * se
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn k_is_reported_unidentifiable_on_the_paper_boundary_and_identifiable_on_a_soft_one() {
    // Model notes: on Table I's boundary a 15 % change of k moves the strain by 0.2 noise
    // standard deviations (unidentifiable), on (150 MN/m, 1 MN s/m) by 1.9: a 1 % noise blow
    // bounds k there to well under 30 %.
    let hard = one_blow(300e6, 4.63e6, 0.01, 3);
    assert!(
        !hard.model.k_identifiable,
        "paper boundary: k reported identifiable, std {:e}",
        hard.model.k_std_n_per_m
    );
    assert!(
        hard.model.k_std_n_per_m / 300e6 > 0.3,
        "paper boundary: the bound on k {:e} should exceed 30 %",
        hard.model.k_std_n_per_m
    );
    let soft = one_blow(1000e6, 0.5e6, 0.01, 4);
    assert!(
        soft.model.k_identifiable,
        "soft boundary: k not identifiable, std {:e}",
        soft.model.k_std_n_per_m
    );
    let err = soft.model.k_n_per_m / 1000e6 - 1.0;
    assert!(
        err.abs() < 3.0 * soft.model.k_std_n_per_m / 1000e6,
        "soft boundary: k {:e}, error {err:.3}, 3 std",
        soft.model.k_n_per_m
    );
}
