//! The reduced, exactly discretised string against independent solutions: a fine-step RK4
//! integration of the full FE model (nalgebra), the untruncated model, and the energy balance.

use nalgebra::{DMatrix, DVector};
use tophammer::drill_string::{
    DrillStringModel, DrillStringParams, Family, HeldSteps, ModeSelection, ModesParams,
    SegmentParams, StringInputs, StringState,
};
use tophammer::impact::PulseSpec;

fn pulse(t: f64) -> f64 {
    // 200 kN, 20 us rise, 150 us flat, 20 us fall: a typical top-hammer blow.
    PulseSpec::Trapezoid {
        amplitude_n: 2e5,
        rise_time_s: 20e-6,
        flat_time_s: 150e-6,
        fall_time_s: 20e-6,
    }
    .force(t)
}

fn inputs_at(k: usize, dt: f64) -> StringInputs {
    StringInputs {
        drill_axial_force_n: pulse((k as f64 + 0.5) * dt),
        ..Default::default()
    }
}

fn series(model: &DrillStringModel, n: usize, channel: &str) -> Vec<f64> {
    let s = &model.reduced;
    let i = s.output_index(channel).unwrap();
    let mut st = s.zero_state();
    (0..n)
        .map(|k| {
            let inp = inputs_at(k, s.dt());
            s.step(&mut st, &inp);
            s.output(&st, &inp, i)
        })
        .collect()
}

fn to_na(m: &faer::Mat<f64>) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

#[test]
fn exact_step_matches_fine_rk4_of_the_full_fe_model() {
    // Coarse mesh (20 + 2 elements) with every axial mode kept, so the only difference from the
    // continuous FE model is the time discretisation. Reference: classical RK4 on
    // M u'' + D u' + K u = f with 200 substeps per step (dt/200 = 5 ns, well inside RK4's
    // stability limit for the stiffest mode and the boundary dashpot), input held over each
    // step exactly as the ZOH assumes. RK4's global error at that step is ~1e-12 relative,
    // so the exact discretisation must agree to 1e-7 of the peak (round-off of the modal
    // transformation of a stiff, non-proportionally damped system).
    let p = DrillStringParams {
        rod: SegmentParams {
            n_elements: 20,
            ..SegmentParams::paper_rod()
        },
        bit: SegmentParams {
            n_elements: 2,
            ..SegmentParams::paper_bit()
        },
        modes: ModesParams {
            selection: ModeSelection::PerFamily,
            count: 0,
            axial: 23,
            lateral: 1,
            roll: 1,
            ..Default::default()
        },
        gauge_positions_m: vec![1.55],
        ..Default::default()
    };
    let model = DrillStringModel::new(&p).unwrap();
    let ax = model.assembled.family(Family::Axial);
    let (m, k, d) = (to_na(&ax.m), to_na(&ax.k()), to_na(&ax.d()));
    let minv = m.clone().try_inverse().unwrap();
    let n = ax.n();
    let dt = p.time_step_s;
    let steps = 900;
    let sub = 200;
    let h = dt / sub as f64;
    let mut u = DVector::<f64>::zeros(n);
    let mut v = DVector::<f64>::zeros(n);
    let acc = |u: &DVector<f64>, v: &DVector<f64>, f: &DVector<f64>| &minv * (f - &k * u - &d * v);
    let out = model.reduced.output_index("string.bit.velocity").unwrap();
    let s = &model.reduced;
    let mut st = s.zero_state();
    let mut worst = 0.0f64;
    let mut peak = 0.0f64;
    for step in 0..steps {
        let inp = inputs_at(step, dt);
        let mut f = DVector::<f64>::zeros(n);
        f[0] = inp.drill_axial_force_n;
        for _ in 0..sub {
            let k1u = v.clone();
            let k1v = acc(&u, &v, &f);
            let k2u = &v + &k1v * (h / 2.0);
            let k2v = acc(&(&u + &k1u * (h / 2.0)), &k2u, &f);
            let k3u = &v + &k2v * (h / 2.0);
            let k3v = acc(&(&u + &k2u * (h / 2.0)), &k3u, &f);
            let k4u = &v + &k3v * h;
            let k4v = acc(&(&u + &k3u * h), &k4u, &f);
            u += (&k1u + &k2u * 2.0 + &k3u * 2.0 + &k4u) * (h / 6.0);
            v += (&k1v + &k2v * 2.0 + &k3v * 2.0 + &k4v) * (h / 6.0);
        }
        s.step(&mut st, &inp);
        let y = s.output(&st, &inp, out);
        let y_ref = v[ax.bit_dof()];
        worst = worst.max((y - y_ref).abs());
        peak = peak.max(y_ref.abs());
    }
    assert!(peak > 1e-3, "the pulse must move the bit (peak {peak} m/s)");
    assert!(
        worst <= 1e-7 * peak,
        "bit velocity: exact ZOH vs RK4 max difference {worst:.3e} m/s, peak {peak:.3e} m/s (tolerance 1e-7 of peak)"
    );
}

#[test]
fn untruncated_modal_model_matches_the_dense_van_loan_discretisation() {
    // Independent check of the modal machinery: with every axial mode kept, the complex-diagonal
    // step must equal the dense x <- Phi x + Gamma u of the full first-order FE model, Phi and
    // Gamma from the augmented (Van Loan) matrix exponential on the scaled state
    // [u; v / w_s]. Agreement to 1e-8 of the peak strain (both exact; round-off of two
    // different decompositions of a stiff matrix).
    let p = DrillStringParams {
        modes: ModesParams {
            selection: ModeSelection::PerFamily,
            count: 0,
            axial: 95,
            lateral: 1,
            roll: 1,
            ..Default::default()
        },
        ..Default::default()
    };
    let model = DrillStringModel::new(&p).unwrap();
    let ax = model.assembled.family(Family::Axial);
    let n = ax.n();
    let (m, k, d) = (to_na(&ax.m), to_na(&ax.k()), to_na(&ax.d()));
    let minv = m.try_inverse().unwrap();
    let mk = &minv * &k;
    let md = &minv * &d;
    let ws = mk.diagonal().iter().cloned().fold(0.0, f64::max).sqrt();
    let a = faer::Mat::<f64>::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, true) => 0.0,
        (true, false) => {
            if j - n == i {
                ws
            } else {
                0.0
            }
        }
        (false, true) => -mk[(i - n, j)] / ws,
        (false, false) => -md[(i - n, j - n)],
    });
    let b = faer::Mat::<f64>::from_fn(
        2 * n,
        1,
        |i, _| if i >= n { minv[(i - n, 0)] / ws } else { 0.0 },
    );
    let (phi, gamma) = tophammer::linalg::zoh_discretize(a.as_ref(), b.as_ref(), p.time_step_s);
    let phi = to_na(&phi);
    let gamma = to_na(&gamma);
    let steps = 1500;
    let y_modal = series(&model, steps, "string.gauge_0.strain");
    // gauge strain row on u
    let gauge =
        &model.reduced.outputs()[model.reduced.output_index("string.gauge_0.strain").unwrap()];
    let mut x = DVector::<f64>::zeros(2 * n);
    let mut worst = 0.0f64;
    let mut peak = 0.0f64;
    for (step, ym) in y_modal.iter().enumerate() {
        let f = inputs_at(step, p.time_step_s).drill_axial_force_n;
        x = &phi * &x + gamma.column(0) * f;
        let y: f64 = gauge.displacement.iter().map(|&(i, c)| c * x[i]).sum();
        worst = worst.max((y - ym).abs());
        peak = peak.max(y.abs());
    }
    assert!(
        worst <= 1e-8 * peak,
        "gauge strain: modal vs dense Van Loan max difference {worst:.3e}, peak {peak:.3e} (tolerance 1e-8 of peak)"
    );
}

#[test]
fn fifty_mode_model_against_the_full_model() {
    // The default reduction (50 of the 95 axial modes, up to 43 kHz) against every axial mode,
    // gauge strain over 3 ms (several round trips). Truncation removes the content of the 20 us
    // fronts above 43 kHz; the paper's boundary reflects most of each wave, so the full model
    // keeps that high-frequency content ringing for the whole run and the difference is
    // spread over it rather than concentrated at the fronts (measured: 2.2 % of peak at worst,
    // 2.1 % RMS; the static correction of the truncated modes changes it by < 0.1 %). Bounds:
    // 3 % of the peak strain at any instant and 3 % of the RMS strain in RMS.
    let p = DrillStringParams::default();
    let reduced = DrillStringModel::new(&p).unwrap();
    let mut pf = p.clone();
    pf.modes.axial = 95;
    let full = DrillStringModel::new(&pf).unwrap();
    let n = 3000;
    let a = series(&reduced, n, "string.gauge_0.strain");
    let b = series(&full, n, "string.gauge_0.strain");
    let peak = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let worst = a
        .iter()
        .zip(&b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    let rms_d = (a.iter().zip(&b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / n as f64).sqrt();
    let rms = (b.iter().map(|y| y * y).sum::<f64>() / n as f64).sqrt();
    assert!(
        worst < 0.03 * peak,
        "max |reduced - full| = {worst:.3e}, peak {peak:.3e}: {:.2} % (tolerance 3 %)",
        100.0 * worst / peak
    );
    assert!(
        rms_d < 0.03 * rms,
        "RMS difference {:.2} % of RMS strain (tolerance 3 %)",
        100.0 * rms_d / rms
    );
}

#[test]
fn energy_balance_over_a_blow() {
    // Work of the impact force = kinetic + strain energy + energy dissipated by Rayleigh damping
    // and the boundary damper, within 1 % of the work. The input work over a ZOH step is exact
    // (u_k times the drill-end displacement increment); dissipation is integrated by the
    // trapezoidal rule at the 1 us step (its O(dt^2) error is far below 1 %).
    let p = DrillStringParams::default();
    let model = DrillStringModel::new(&p).unwrap();
    let s = &model.reduced;
    let di = s.output_index("string.drill_end.displacement").unwrap();
    let mut st = s.zero_state();
    let mut work = 0.0;
    let mut dissipated = 0.0;
    let mut prev = s.energy(&st, &StringInputs::default());
    let mut x_prev = 0.0;
    let mut max_work = 0.0f64;
    for k in 0..3000 {
        let inp = inputs_at(k, s.dt());
        s.step(&mut st, &inp);
        let x = s.output(&st, &inp, di);
        work += inp.drill_axial_force_n * (x - x_prev);
        x_prev = x;
        let e = s.energy(&st, &inp);
        dissipated += 0.5 * (prev.dissipation_w + e.dissipation_w) * s.dt();
        prev = e;
        max_work = max_work.max(work.abs());
    }
    let stored = prev.kinetic_j + prev.potential_j;
    let balance = work - stored - dissipated;
    assert!(work > 1.0, "the blow must do work ({work} J)");
    assert!(
        balance.abs() < 0.01 * work,
        "work {work:.4} J vs stored {stored:.4} J + dissipated {dissipated:.4} J: imbalance {:.3} % (tolerance 1 %)",
        100.0 * balance / work
    );
    // With the paper's boundary (d = 27 Z_bit) most of the blow is dissipated in the rock
    // boundary after 3 ms; nothing may be created.
    assert!(stored >= 0.0 && dissipated > 0.0);
}

#[test]
fn reduced_coordinates_round_trip_through_the_modal_state() {
    // set_reduced_coordinates is the inverse of reduced_coordinates: a state made from (q, q')
    // must give back (q, q') to round-off (1e-12 of the largest entry).
    let p = DrillStringParams::default();
    let model = DrillStringModel::new(&p).unwrap();
    let s = &model.reduced;
    let mut st = s.zero_state();
    for k in 0..300 {
        s.step(&mut st, &inputs_at(k, s.dt()));
    }
    let (q, qd) = s.reduced_coordinates(&st, Family::Axial).unwrap();
    let mut st2 = s.zero_state();
    s.set_reduced_coordinates(&mut st2, Family::Axial, &q, &qd)
        .unwrap();
    let (q2, qd2) = s.reduced_coordinates(&st2, Family::Axial).unwrap();
    let scale_q = q.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let scale_v = qd.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for i in 0..q.len() {
        assert!(
            (q[i] - q2[i]).abs() <= 1e-12 * scale_q,
            "q[{i}]: {} vs {}",
            q[i],
            q2[i]
        );
        assert!(
            (qd[i] - qd2[i]).abs() <= 1e-12 * scale_v,
            "q'[{i}]: {} vs {}",
            qd[i],
            qd2[i]
        );
    }
}

#[test]
fn boundary_change_on_kept_modes_matches_a_full_rebuild() {
    // Fig. 7's change (k + 5 %, d - 0.02 %) and a soft layer (k / 3, d / 10) applied with
    // with_boundary (old mode shapes, re-projected K and D, no FE eigenproblem) against a model
    // rebuilt from scratch with the new boundary. The Galerkin basis differs only near the bit;
    // the gauge strain must agree to 1 % of its peak (Fig. 7) and 3 % (soft layer) over 3 ms.
    let p = DrillStringParams::default();
    let base = DrillStringModel::new(&p).unwrap();
    let same = base.reduced.with_boundary(&p.boundary).unwrap();
    let gauge = "string.gauge_0.strain";
    let run = |s: &tophammer::drill_string::ReducedString, n: usize| -> Vec<f64> {
        let i = s.output_index(gauge).unwrap();
        let mut st = s.zero_state();
        (0..n)
            .map(|k| {
                let inp = inputs_at(k, s.dt());
                s.step(&mut st, &inp);
                s.output(&st, &inp, i)
            })
            .collect()
    };
    let a = run(&base.reduced, 500);
    let b = run(&same, 500);
    for (x, y) in a.iter().zip(&b) {
        assert!(
            (x - y).abs() <= 1e-9 * 1e-3,
            "same boundary must give the same model: {x} vs {y}"
        );
    }
    for (label, kf, df, tol) in [
        ("Fig. 7", 1.05, 0.9998, 0.01),
        ("soft layer", 1.0 / 3.0, 0.1, 0.03),
    ] {
        let mut b2 = p.boundary;
        b2.k_axial_n_per_m *= kf;
        b2.d_axial_n_s_per_m *= df;
        let quick = base.reduced.with_boundary(&b2).unwrap();
        let mut p2 = p.clone();
        p2.boundary = b2;
        let full = DrillStringModel::new(&p2).unwrap();
        let y_q = run(&quick, 3000);
        let y_f = run(&full.reduced, 3000);
        let peak = y_f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let worst = y_q
            .iter()
            .zip(&y_f)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        assert!(
            worst <= tol * peak,
            "{label}: with_boundary vs rebuild differ by {:.3} % of peak (tolerance {} %)",
            100.0 * worst / peak,
            100.0 * tol
        );
    }
}

/// `outputs_of` computes a gauge's stress as `E` times its strain when both are asked for (one
/// dot product fewer): the same value as the stress row's own dot product to rounding (1e-12
/// of the peak: the two sums of ~100 terms differ in their last bits), `E` times the strain it
/// returns (to the ulp of `E` as a ratio of two coefficients), and the stress row's own value when the strain is not in the list; a
/// gauge in the bit agrees too.
#[test]
fn a_gauge_stress_from_its_strain_equals_its_own_row() {
    let mut p = DrillStringParams::default();
    p.gauge_positions_m = vec![1.55, p.rod.length_m + 0.1 * p.bit.length_m];
    let model = DrillStringModel::new(&p).unwrap();
    let s = &model.reduced;
    let idx = |n: &str| s.output_index(n).unwrap();
    let (strain, stress) = (idx("string.gauge_0.strain"), idx("string.gauge_0.stress"));
    let mut st = s.zero_state();
    let dt = s.dt();
    let e = p.rod.youngs_modulus_pa;
    let mut peak = 0.0f64;
    let mut worst = 0.0f64;
    for k in 0..400 {
        let u = inputs_at(k, dt);
        let mut out = [0.0; 2];
        s.step_observe(&mut st, &u, &[strain, stress], &mut out);
        // E times strain, with E as the ratio of the two rows' coefficients (to an ulp)
        assert!(
            (out[1] - e * out[0]).abs() <= 4.0 * f64::EPSILON * out[1].abs(),
            "step {k}: stress {} is not E times strain {}",
            out[1],
            out[0]
        );
        let own = s.output(&st, &u, stress);
        peak = peak.max(own.abs());
        worst = worst.max((own - out[1]).abs());
        let mut alone = [0.0];
        s.outputs_of(&st, &u, &[stress], &mut alone);
        assert_eq!(alone[0], own, "stress alone is its own row");
    }
    assert!(peak > 1e7, "the blow reached the gauge: {peak} Pa");
    assert!(
        worst <= 1e-12 * peak,
        "{worst} Pa against a peak of {peak} Pa"
    );
    let (s1, t1) = (idx("string.gauge_1.strain"), idx("string.gauge_1.stress"));
    let mut out = [0.0; 2];
    s.outputs_of(&st, &StringInputs::default(), &[s1, t1], &mut out);
    let own = s.output(&st, &StringInputs::default(), t1);
    assert!(
        (own - out[1]).abs() <= 1e-12 * peak,
        "bit gauge: {own} Pa from its row, {} Pa from its strain",
        out[1]
    );
}

/// The paper's model, the rows the coupled loop's quiet spans use (bit displacement and
/// velocity, gauge 0's strain and stress, the drill end's displacement), their held-step
/// tables for `n` steps, and a state ringing 300 us into a blow.
fn ringing_with_held_steps(n: usize) -> (DrillStringModel, [usize; 5], HeldSteps, StringState) {
    let model = DrillStringModel::new(&DrillStringParams::default()).unwrap();
    let s = &model.reduced;
    let idx = |n: &str| s.output_index(n).unwrap();
    let rows = [
        idx("string.bit.displacement"),
        idx("string.bit.velocity"),
        idx("string.gauge_0.strain"),
        idx("string.gauge_0.stress"),
        idx("string.drill_end.displacement"),
    ];
    let held = s.held_steps(&rows, n);
    let mut z0 = s.zero_state();
    for k in 0..300 {
        s.step(&mut z0, &inputs_at(k, s.dt()));
    }
    (model, rows, held, z0)
}

/// `HeldSteps` (outputs and state after `k` steps from tables of the step's powers) against
/// `k` sequential steps, on the paper's model in the middle of a blow's ringing: held drill
/// and bit forces, and a bit force that varies from step to step (as the coupled loop's
/// boundary remainder does). Tolerance: the tables' powers `a^k` and sums are formed by `k`
/// products where stepping rounds `k` times too, so the two differ by rounding only, a few
/// ulps per step: 1e-12 of the largest magnitude of the row (or state) over the run (about
/// 100 steps of 1e-16 each, with margin for cancellation in the sums of ~100 terms).
#[test]
fn held_steps_agree_with_sequential_steps() {
    let n = 100;
    let (model, rows, held, z0) = ringing_with_held_steps(n);
    let s = &model.reduced;
    assert_eq!(held.max_steps(), n);
    let held_in = StringInputs {
        drill_axial_force_n: 2.0e4,
        bit_axial_force_n: -3.0e3,
        ..Default::default()
    };
    assert!(held.applies(s, &z0, &held_in));
    assert!(!held.applies(
        s,
        &z0,
        &StringInputs {
            bit_lateral_force_n: 1.0,
            ..held_in
        }
    ));
    let varying: Vec<f64> = (0..n).map(|j| 5.0e3 * (0.37 * j as f64).sin()).collect();
    for bit in [&[][..], &varying[..]] {
        let mut st = z0.clone();
        let mut peak = vec![0.0f64; rows.len()];
        let mut worst = vec![0.0f64; rows.len()];
        let mut out = vec![0.0; rows.len()];
        for k in 1..=n {
            let mut u = held_in;
            if !bit.is_empty() {
                u.bit_axial_force_n += bit[k - 1];
            }
            s.step(&mut st, &u);
            let b = if bit.is_empty() { bit } else { &bit[..k] };
            held.outputs_after(s, &z0, k, &held_in, b, 0..rows.len(), &mut out);
            // the rows through the span's modal parts: the same values
            let nr = rows.len();
            let mut span = vec![0.0; k * nr];
            held.span_dynamic(s, &z0, nr, &mut span);
            let d = &span[(k - 1) * nr..];
            for r in 0..2 {
                let y = held.complete(s, r, k, d[r], &held_in, b);
                assert_eq!(y, out[r], "row {r} after {k} steps through the span");
            }
            let both = held.complete2(s, k, [d[0], d[1]], &held_in, b);
            assert_eq!(both, [out[0], out[1]], "both rows after {k} steps");
            let mut rest = [0.0; 3];
            held.span_complete(s, k, d, &held_in, b, &mut rest);
            assert_eq!(rest, [out[2], out[3], out[4]], "rows 2.. after {k} steps");
            // a later range alone: the stress still E times the strain
            let mut tail = [0.0; 2];
            held.outputs_after(s, &z0, k, &held_in, b, 2..4, &mut tail);
            assert_eq!(tail, [out[2], out[3]], "rows 2..4 alone after {k} steps");
            for (r, &i) in rows.iter().enumerate() {
                let y = s.output(&st, &u, i);
                peak[r] = peak[r].max(y.abs());
                worst[r] = worst[r].max((y - out[r]).abs());
            }
            // the state after k steps
            let mut jumped = z0.clone();
            held.advance(s, &mut jumped, k, &held_in, b);
            assert_eq!(jumped.step, st.step);
            let (zs, zj) = (s.modal_state(&st), s.modal_state(&jumped));
            let big = zs.iter().map(|z| z.norm()).fold(0.0, f64::max);
            let err = zs
                .iter()
                .zip(&zj)
                .map(|(a, b)| (a - b).norm())
                .fold(0.0, f64::max);
            assert!(err <= 1e-12 * big, "state after {k} steps: {err} of {big}");
        }
        for r in 0..rows.len() {
            assert!(peak[r] > 0.0);
            assert!(
                worst[r] <= 1e-12 * peak[r],
                "row {r} (varying bit force: {}): {} against a peak of {}",
                !bit.is_empty(),
                worst[r],
                peak[r]
            );
        }
    }
}

/// `HeldSteps::span_bounds` (`|y[k] - c| <= sum |h_i| |w_i| + max |b| (sum |M_i| + |f_1|)`
/// about the held inputs' fixed point) contains every output of a span, as the tables compute
/// it and as stepping does, on the paper's model ringing after a blow, with and without a
/// varying bit force, for spans of 2 to 100 steps; and at the fixed point itself (the static
/// equilibrium under the held inputs: `w = 0`) the bound collapses to its rounding margin and
/// the outputs stay at its centre, the static deflection (`static_state`), to 1e-9 of the
/// row's magnitude (the margin).
#[test]
fn span_bounds_contain_every_output_and_collapse_at_the_equilibrium() {
    let n = 100;
    let (model, rows, held, z0) = ringing_with_held_steps(n);
    let s = &model.reduced;
    let held_in = StringInputs {
        drill_axial_force_n: 2.0e4,
        ..Default::default()
    };
    let varying: Vec<f64> = (0..n).map(|j| 5.0e3 * (0.37 * j as f64).sin()).collect();
    let nr = rows.len();
    for bit in [&[][..], &varying[..]] {
        for m in [2, 17, n] {
            let b = if bit.is_empty() { bit } else { &bit[..m] };
            let mut bounds = vec![(0.0, 0.0); nr];
            assert!(held.span_bounds(s, &z0, m, &held_in, b, 0..nr, &mut bounds));
            let mut st = z0.clone();
            let mut out = vec![0.0; nr];
            for k in 1..=m {
                let mut u = held_in;
                if !b.is_empty() {
                    u.bit_axial_force_n += b[k - 1];
                }
                s.step(&mut st, &u);
                let bk = if b.is_empty() { b } else { &b[..k] };
                held.outputs_after(s, &z0, k, &held_in, bk, 0..nr, &mut out);
                for r in 0..nr {
                    let (c, rad) = bounds[r];
                    assert!(rad.is_finite() && rad > 0.0, "row {r}: radius {rad}");
                    for (how, y) in [("tables", out[r]), ("stepped", s.output(&st, &u, rows[r]))] {
                        assert!(
                            (y - c).abs() <= rad,
                            "row {r} after {k} of {m} steps ({how}, varying bit force: {}): \
                             {y:e} outside {c:e} +- {rad:e}",
                            !b.is_empty()
                        );
                    }
                }
            }
        }
    }
    // at the equilibrium under the held inputs the free part is zero
    let eq = s.static_state(&held_in);
    let mut bounds = vec![(0.0, 0.0); nr];
    assert!(held.span_bounds(s, &eq, n, &held_in, &[], 0..nr, &mut bounds));
    let mut out = vec![0.0; nr];
    held.outputs_after(s, &eq, n, &held_in, &[], 0..nr, &mut out);
    for r in [0, 2, 3, 4] {
        let (c, rad) = bounds[r];
        let y_static = s.output(&eq, &held_in, rows[r]);
        let scale = y_static.abs();
        assert!(scale > 0.0, "row {r}: a static deflection under 20 kN");
        assert!(
            rad <= 1e-8 * scale && (c - y_static).abs() <= 1e-9 * scale,
            "row {r} at the equilibrium: centre {c:e} +- {rad:e} against the static {y_static:e} \
             (tolerance 1e-9 of it, the margin; radius at most 1e-8)"
        );
        assert!(
            (out[r] - y_static).abs() <= 1e-9 * scale,
            "row {r} after {n} steps from the equilibrium: {:e} against {y_static:e}",
            out[r]
        );
    }
}
