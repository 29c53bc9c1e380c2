//! The dense baseline `x <- Phi x + Gamma u` (Van Loan exponential of the scaled reduced
//! matrices) against the complex-diagonal modal step of the same reduced model: two exact
//! discretisations computed by different decompositions, so they must agree to round-off.
//!
//! Units: forces in N, torques in N m, strain dimensionless (tension positive), velocity in m/s.

use tophammer::drill_string::dense::DenseReducedString;
use tophammer::drill_string::{
    DrillStringModel, DrillStringParams, Family, ModeSelection, ModesParams, OutputDef,
    StringInputs,
};

/// A trapezoidal blow: 200 kN, 20 us rise, 150 us flat, 20 us fall (a typical top-hammer
/// pulse, as in `drill_string_numerics.rs`).
fn blow(t: f64) -> f64 {
    let (amp, rise, flat) = (2e5, 20e-6, 150e-6);
    if t <= 0.0 {
        0.0
    } else if t < rise {
        amp * t / rise
    } else if t < rise + flat {
        amp
    } else if t < 2.0 * rise + flat {
        amp * (2.0 * rise + flat - t) / rise
    } else {
        0.0
    }
}

/// The inputs of step `k`: the blow at the drill end (sampled at the step midpoint) and, when
/// `all` is set, smaller loads at the bit in every family so that every block is exercised.
fn inputs_at(k: usize, dt: f64, all: bool) -> StringInputs {
    let f = blow((k as f64 + 0.5) * dt);
    StringInputs {
        drill_axial_force_n: f,
        bit_axial_force_n: if all { -0.3 * f } else { 0.0 },
        bit_lateral_force_n: if all { 0.05 * f } else { 0.0 },
        bit_roll_torque_n_m: if all { 0.01 * f } else { 0.0 },
    }
}

/// Runs both models for `n` steps and returns, per output, the largest difference and the
/// largest magnitude of the modal output.
fn compare(
    model: &DrillStringModel,
    dense: &DenseReducedString,
    channels: &[&str],
    n: usize,
    all: bool,
) -> Vec<(f64, f64)> {
    let s = &model.reduced;
    let idx: Vec<(usize, usize)> = channels
        .iter()
        .map(|c| {
            (
                s.output_index(c).unwrap_or_else(|| panic!("modal: no {c}")),
                dense
                    .output_index(c)
                    .unwrap_or_else(|| panic!("dense: no {c}")),
            )
        })
        .collect();
    let mut zs = s.zero_state();
    let mut xs = dense.zero_state();
    let mut out = vec![(0.0f64, 0.0f64); channels.len()];
    for k in 0..n {
        let u = inputs_at(k, s.dt(), all);
        s.step(&mut zs, &u);
        dense.step(&mut xs, &u);
        for (o, &(im, id)) in out.iter_mut().zip(&idx) {
            let (ym, yd) = (s.output(&zs, &u, im), dense.output(&xs, &u, id));
            o.0 = o.0.max((ym - yd).abs());
            o.1 = o.1.max(ym.abs());
        }
    }
    assert_eq!(xs.step, n as u64, "dense step counter");
    out
}

#[test]
fn dense_and_modal_steps_agree_on_the_paper_model_over_a_blow_and_its_reflections() {
    // Paper model (Table I, 90 + 4 elements, 50 axial + 5 lateral + 5 roll modes, 1 us step),
    // 3 ms: the 200 kN blow and more than two round trips (1.26 ms each) of its reflections.
    // Both discretisations are exact for the held input; they differ only by the round-off of
    // the complex eigendecomposition (residual ~1e-15, condition number of V) against the
    // Pade exponential (~1e-15 relative), accumulated over 3000 steps of a lightly damped
    // system. Measured: 9e-13 of the peak strain, 3e-12 of the peak bit velocity. Bound:
    // |diff| <= 1e-9 * peak + atol (300 times the measured round-off; an error in Phi, Gamma or
    // an output row shows at order 1), atol = 1e-15 strain or 1e-12 m/s, far below any
    // physical signal, so that a zero reference does not make the bound empty.
    let p = DrillStringParams::default();
    let model = DrillStringModel::new(&p).unwrap();
    let dense = DenseReducedString::from_model(&model).unwrap();
    assert_eq!(
        dense.n_states(),
        2 * model.reduced.kept_counts().iter().sum::<usize>(),
        "dense state size: two real states per kept mode"
    );
    let channels = ["string.gauge_0.strain", "string.bit.velocity"];
    let atol = [1e-15, 1e-12];
    let res = compare(&model, &dense, &channels, 3000, false);
    for ((name, (diff, peak)), atol) in channels.iter().zip(&res).zip(atol) {
        let tol = 1e-9 * peak + atol;
        assert!(*peak > 0.0, "{name}: the blow must reach it");
        assert!(
            *diff <= tol,
            "{name}: max |modal - dense| = {diff:.3e}, peak {peak:.3e}, tolerance {tol:.3e} (1e-9 of peak + {atol:e})"
        );
    }
}

/// A displacement output at the bit-end DOF of a lateral or roll family.
fn bit_end_output(model: &DrillStringModel, family: Family, name: &str) -> OutputDef {
    OutputDef {
        name: name.into(),
        unit: if family == Family::Roll { "rad" } else { "m" }.into(),
        family,
        displacement: vec![(model.assembled.family(family).bit_dof(), 1.0)],
        velocity: vec![],
    }
}

#[test]
fn dense_and_modal_steps_agree_in_every_family_with_loads_at_both_ends() {
    // Same comparison with loads at both ends in all three families (the bit-end axial,
    // lateral and roll inputs go through other columns of Gamma and other blocks of Phi), and
    // the static correction of the truncated modes in the displacement outputs. Truncated to
    // 20 axial, 5 lateral and 5 roll modes so that the correction is non-zero. Outputs: gauge
    // strain, bit boundary force, drill-end velocity, and the bit-end lateral displacement and
    // roll angle. Measured: 2e-16 to 3e-13 of each output's peak. Tolerance as above: 1e-9 of
    // each output's peak plus an absolute floor far below any physical signal.
    let p = DrillStringParams {
        modes: ModesParams {
            selection: ModeSelection::PerFamily,
            count: 0,
            axial: 20,
            lateral: 5,
            roll: 5,
            static_correction: true,
        },
        ..Default::default()
    };
    let mut model = DrillStringModel::new(&p).unwrap();
    let mut dense = DenseReducedString::from_model(&model).unwrap();
    for (family, name) in [
        (Family::Lateral, "test.bit.lateral"),
        (Family::Roll, "test.bit.roll"),
    ] {
        let def = bit_end_output(&model, family, name);
        model.reduced.add_output(def.clone()).unwrap();
        dense.add_output(def).unwrap();
    }
    let channels = [
        ("string.gauge_0.strain", 1e-15),
        ("string.bit.boundary_force", 1e-6),
        ("string.drill_end.velocity", 1e-12),
        ("test.bit.lateral", 1e-18),
        ("test.bit.roll", 1e-18),
    ];
    let names: Vec<&str> = channels.iter().map(|c| c.0).collect();
    let res = compare(&model, &dense, &names, 2000, true);
    for ((name, atol), (diff, peak)) in channels.iter().zip(&res) {
        let tol = 1e-9 * peak + atol;
        assert!(*peak > 0.0, "{name}: the loads must reach it");
        assert!(
            *diff <= tol,
            "{name}: max |modal - dense| = {diff:.3e}, peak {peak:.3e}, tolerance {tol:.3e} (1e-9 of peak + {atol:e})"
        );
    }
}

#[test]
fn dense_step_is_deterministic() {
    // Same model, same inputs: the same state bit for bit (no threading, no uninitialised
    // scratch: the buffer is overwritten before it is read).
    let model = DrillStringModel::new(&DrillStringParams::default()).unwrap();
    let dense = DenseReducedString::from_model(&model).unwrap();
    let run = || {
        let mut st = dense.zero_state();
        for k in 0..500 {
            dense.step(&mut st, &inputs_at(k, dense.dt(), true));
        }
        st
    };
    let (a, b) = (run(), run());
    let same =
        a.x.iter()
            .zip(&b.x)
            .all(|(x, y)| x.to_bits() == y.to_bits());
    assert!(same, "two identical runs of the dense step differ");
    assert!(
        a.x.iter().any(|&v| v != 0.0),
        "the loads must move the state"
    );
}

#[test]
fn dense_model_refuses_bad_input_with_errors() {
    // No mode kept, or an output on a family without modes: an error naming the parameter,
    // not a panic.
    let p = DrillStringParams::default();
    let model = DrillStringModel::new(&p).unwrap();
    let err = DenseReducedString::new(&p, &model.assembled, &model.modes, [0, 0, 0])
        .expect_err("no mode kept must be refused");
    assert!(err.to_string().contains("modes"), "error: {err}");
    let mut dense =
        DenseReducedString::new(&p, &model.assembled, &model.modes, [10, 0, 0]).unwrap();
    let err = dense
        .add_output(bit_end_output(&model, Family::Lateral, "x"))
        .expect_err("an output without modes must be refused");
    assert!(err.to_string().contains("modes.lateral"), "error: {err}");
    let mut bad = p.clone();
    bad.time_step_s = -1.0;
    let err = DenseReducedString::new(&bad, &model.assembled, &model.modes, [10, 0, 0])
        .expect_err("a negative step must be refused");
    assert!(err.to_string().contains("time_step_s"), "error: {err}");
}

/// `step_observe` (the fused step + outputs the coupled loop uses) against `step` followed by
/// `output`: the same operations in the same order, so they must agree bit for bit, for every
/// standard output (but a gauge's stress, `E` times the strain before it in the list), with
/// the lateral and roll families at rest (skipped) or loaded.
#[test]
fn fused_step_and_outputs_equal_step_then_output_bitwise() {
    let model = DrillStringModel::new(&DrillStringParams::default()).expect("paper model");
    let s = &model.reduced;
    let n_out = s.outputs().len();
    for all in [false, true] {
        let mut a = s.zero_state();
        let mut b = s.zero_state();
        // every standard output, plus a selection longer than the fused limit of 8
        let rows: Vec<usize> = (0..n_out).chain(0..n_out).collect();
        let mut fused = vec![0.0; rows.len()];
        for k in 0..400 {
            let u = inputs_at(k, s.dt(), all);
            s.step(&mut a, &u);
            s.step_observe(&mut b, &u, &rows, &mut fused);
            for (j, &i) in rows.iter().enumerate() {
                let y = s.output(&a, &u, i);
                let name = &s.outputs()[i].name;
                if name.ends_with(".stress") {
                    // E times the strain computed before it: equal to rounding, 1e-12 of the
                    // blow's stress 2e5 N / 17e-4 m^2 = 1.2e8 Pa (the dot products' sums run
                    // over terms of that size; `a_gauge_stress_from_its_strain_equals_...`)
                    assert!(
                        (fused[j] - y).abs() <= 1e-12 * 1.2e8,
                        "step {k}, output {name} ({all}): {} against {y}",
                        fused[j]
                    );
                } else {
                    assert_eq!(
                        fused[j].to_bits(),
                        y.to_bits(),
                        "step {k}, output {name} ({all})"
                    );
                }
            }
        }
        assert_eq!(a, b);
        // a family that was never loaded stays exactly at rest
        let lateral_moves = s
            .modal_state(&a)
            .iter()
            .zip(s.eigenvalues())
            .any(|(z, (f, _))| f == Family::Lateral && z.norm() > 0.0);
        assert_eq!(
            lateral_moves, all,
            "lateral family at rest only when unloaded"
        );
    }
}
