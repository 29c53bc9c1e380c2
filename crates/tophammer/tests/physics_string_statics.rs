//! The truncated string must still give the exact static answer (issue 26): under a constant
//! drill-end force `F` the settled gauge strain is `-F/(EA)` and the bit's boundary force is
//! `F`, whatever the number of kept axial modes. The static correction of the truncated modes
//! (`modes.static_correction`, the mode-acceleration term `K^-1 e - P K_r^-1 P^T e`) is what
//! makes this true; without it the truncated modes' static flexibility is missing (measured in
//! issue 26: 10.2 %, 1.03 % and 0.13 % of the strain at 5, 20 and 50 axial modes).

use tophammer::drill_string::{
    BoundaryParams, DrillStringModel, DrillStringParams, Family, RayleighParams, StringInputs,
};

/// The drill-end force \[N\]: a typical feed thrust.
const FORCE_N: f64 = 20e3;

/// The paper's string with `axial` kept modes, made to settle fast: heavy mass-proportional
/// damping (alpha = 2e3 1/s damps every elastic mode at >= 1e3 1/s) and a bit damper below
/// the critical damping of the string (46 kg) on the rock spring, 2 sqrt(k m) = 2.3e5 N s/m,
/// so that mode decays at (d + alpha m)/(2 m) = 2e3 1/s instead of an overdamped slow pole
/// (the Table I damper gives one at k/d = 65 1/s). Neither changes the static answer. No geometric stiffness (`static_axial_force_n = 0`): with it the
/// axial element stiffness is `(EA + N)/L` and the strain `-F/(EA + N)` (4.2e-5 from -F/(EA) at
/// the default -15 kN).
fn heavily_damped(axial: usize) -> DrillStringParams {
    let mut p = DrillStringParams {
        boundary: BoundaryParams {
            d_axial_n_s_per_m: 1e5,
            ..Default::default()
        },
        rayleigh: RayleighParams {
            alpha_per_s: 2e3,
            beta_s: 0.0,
        },
        static_axial_force_n: 0.0,
        ..Default::default()
    };
    p.modes.axial = axial;
    p
}

/// Steps the string from rest under the constant drill-end force until every mode has decayed
/// by e^-36 (1e-16 of its start), and returns the settled (gauge strain, bit boundary force).
fn settled(p: &DrillStringParams) -> (f64, f64) {
    let m = DrillStringModel::new(p).unwrap();
    let s = &m.reduced;
    let slowest = s
        .eigenvalues()
        .iter()
        .filter(|(f, _)| *f == Family::Axial)
        .map(|(_, l)| -l.re)
        .fold(f64::INFINITY, f64::min);
    // the run length follows from the slowest decay; bound it so the test stays short
    assert!(
        slowest > 500.0,
        "slowest axial decay rate {slowest:.1} 1/s: expected > 500 1/s with this damping"
    );
    let n = (36.0 / slowest / s.dt()).ceil() as usize;
    let inputs = StringInputs {
        drill_axial_force_n: FORCE_N,
        ..Default::default()
    };
    let (ig, ib) = (
        s.output_index("string.gauge_0.strain").unwrap(),
        s.output_index("string.bit.boundary_force").unwrap(),
    );
    let mut st = s.zero_state();
    for _ in 0..n {
        s.step(&mut st, &inputs);
    }
    (s.output(&st, &inputs, ig), s.output(&st, &inputs, ib))
}

#[test]
fn truncated_string_settles_at_the_exact_static_strain_and_bit_force() {
    let p = heavily_damped(50);
    let ea = p.rod.youngs_modulus_pa * p.rod.area_m2;
    let strain_exact = -FORCE_N / ea;
    for axial in [5, 20, 50] {
        let (strain, bit) = settled(&heavily_damped(axial));
        // Linear elements give the exact static solution of a bar under end loads, and the
        // gauge interpolates two element strains of the same value: the only errors are the
        // transient's remainder (e^-36) and rounding (measured 1e-13): 1e-9 relative, far
        // below the 0.13 % the missing correction leaves at 50 modes.
        let tol = 1e-9;
        let e_strain = (strain - strain_exact).abs() / strain_exact.abs();
        assert!(
            e_strain < tol,
            "{axial} axial modes: settled gauge strain {strain:.9e}, expected -F/(EA) = \
             {strain_exact:.9e} (relative error {e_strain:.2e}, tolerance {tol:e})"
        );
        // Equilibrium of the whole string: the rock spring carries the drill-end force.
        let e_bit = (bit - FORCE_N).abs() / FORCE_N;
        eprintln!("{axial} axial modes: strain error {e_strain:.2e}, bit force error {e_bit:.2e}");
        assert!(
            e_bit < tol,
            "{axial} axial modes: settled bit boundary force {bit:.6} N, expected F = \
             {FORCE_N} N (relative error {e_bit:.2e}, tolerance {tol:e})"
        );
    }
}
