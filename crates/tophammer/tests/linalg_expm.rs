//! `expm` against nalgebra's `exp()` and closed forms; `zoh_discretize` against the double
//! integrator, `A^-1 (Phi - I) B` and analytic step responses.

#[path = "linalg_support.rs"]
mod support;

use faer::Mat;
use support::{assert_close, assert_mat_close, damped_system, diff_fro, fro, from_na, to_na, Rng};
use tophammer::linalg::{expm, zoh_discretize};

/// Unit roundoff of f64.
const U: f64 = f64::EPSILON / 2.0;

fn identity(n: usize) -> Mat<f64> {
    Mat::from_fn(n, n, |i, j| if i == j { 1.0 } else { 0.0 })
}

fn scaled(a: &Mat<f64>, c: f64) -> Mat<f64> {
    Mat::from_fn(a.nrows(), a.ncols(), |i, j| c * a[(i, j)])
}

fn norm_1(a: &Mat<f64>) -> f64 {
    (0..a.ncols())
        .map(|j| (0..a.nrows()).map(|i| a[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

#[test]
fn expm_matches_nalgebra_on_random_matrices_at_every_pade_degree() {
    // 1-norms chosen to land in each branch: m = 3, 5, 7, 9, 13 unscaled, 13 with squaring.
    let mut rng = Rng::new(0x5eed_0001);
    for &target in &[1e-3, 0.2, 0.9, 2.0, 5.0, 40.0] {
        for &n in &[1usize, 4, 12, 30] {
            let a = rng.matrix(n, n);
            let a = scaled(&a, target / norm_1(&a));
            let e = expm(a.as_ref());
            let reference = from_na(&to_na(a.as_ref()).exp());
            // Both methods are backward stable at ~u ||A||; the forward error is bounded by the
            // condition of exp at A, which for these random matrices stays below ~1e2 ||A||
            // (measured worst 2e-14 relative). 1e-12 leaves a 50x margin.
            assert_mat_close(
                &format!("expm(A), n = {n}, ||A||_1 = {target}"),
                e.as_ref(),
                reference.as_ref(),
                1e-14,
                1e-12,
            );
        }
    }
}

#[test]
fn expm_of_a_rotation_generator_is_the_rotation() {
    // A = [[0, -t], [t, 0]] gives [[cos t, -sin t], [sin t, cos t]].
    for &t in &[1e-8, 0.1, 1.0, 3.0, 25.0, 100.0] {
        let a = Mat::from_fn(2, 2, |i, j| match (i, j) {
            (0, 1) => -t,
            (1, 0) => t,
            _ => 0.0,
        });
        let e = expm(a.as_ref());
        let exact = Mat::from_fn(2, 2, |i, j| match (i, j) {
            (0, 0) | (1, 1) => t.cos(),
            (0, 1) => -t.sin(),
            _ => t.sin(),
        });
        // Each of the s ~ log2(t / 5.4) squarings of an orthogonal matrix adds ~u relative;
        // the closed form's own cos/sin of t carries ~u t. 4 u (1 + t) covers both (measured
        // at most 0.04 of it).
        let tol = 4.0 * U * (1.0 + t);
        assert_mat_close(
            &format!("expm of rotation generator, angle {t}"),
            e.as_ref(),
            exact.as_ref(),
            tol,
            0.0,
        );
    }
}

#[test]
fn expm_of_a_nilpotent_matrix_is_its_finite_series() {
    // Strictly upper-triangular N (n = 5): N^5 = 0, exp(N) = I + N + N^2/2 + N^3/6 + N^4/24.
    let mut rng = Rng::new(0x5eed_0002);
    for &size in &[0.5, 3.0, 20.0] {
        let n = 5;
        let r = rng.matrix(n, n);
        let nil = Mat::from_fn(n, n, |i, j| if j > i { size * r[(i, j)] } else { 0.0 });
        let mut series = identity(n);
        let mut term = identity(n);
        for k in 1..n {
            term = scaled(&(&term * &nil), 1.0 / k as f64);
            series = &series + &term;
        }
        let e = expm(nil.as_ref());
        // The series is exact up to rounding of its ~n^2 products; the Padé/squaring route is
        // backward stable. 1e-14 relative is ~50 u (measured 8e-16 relative).
        assert_mat_close(
            &format!("expm(nilpotent), entry size {size}"),
            e.as_ref(),
            series.as_ref(),
            1e-15,
            1e-14,
        );
        for i in 0..n {
            for j in 0..i {
                assert_eq!(
                    e[(i, j)],
                    0.0,
                    "expm(nilpotent) below the diagonal ({i},{j})"
                );
            }
        }
    }
}

#[test]
fn expm_of_a_diagonal_matrix_is_elementwise_exp() {
    let d = [-50.0, -3.0, -1e-9, 0.0, 0.5, 2.0, 10.0];
    let n = d.len();
    let a = Mat::from_fn(n, n, |i, j| if i == j { d[i] } else { 0.0 });
    let e = expm(a.as_ref());
    for i in 0..n {
        for j in 0..n {
            if i != j {
                assert_eq!(e[(i, j)], 0.0, "expm(diagonal) off-diagonal ({i},{j})");
            }
        }
        // Squaring a scalar s times amplifies its relative error ~s-fold (s = 4 here for
        // ||A|| = 50); the Padé value itself is accurate to ~u. 1e-14 relative covers both.
        assert_close(&format!("exp({})", d[i]), e[(i, i)], d[i].exp(), 0.0, 1e-14);
    }
}

#[test]
fn expm_of_a_and_minus_a_multiply_to_identity() {
    let mut rng = Rng::new(0x5eed_0003);
    for &(n, size) in &[(6usize, 1.0), (20, 4.0), (40, 12.0)] {
        let a = rng.matrix(n, n);
        let a = scaled(&a, size / norm_1(&a));
        let ep = expm(a.as_ref());
        let em = expm(scaled(&a, -1.0).as_ref());
        let prod = &ep * &em;
        // First-order bound of the product's error: n u ||e^A|| ||e^-A|| (the rounding of the
        // product itself and each factor's error, carried through the other). Measured at most
        // 2e-2 of it.
        let tol = n as f64 * U * fro(ep.as_ref()) * fro(em.as_ref());
        assert_mat_close(
            &format!("expm(A) expm(-A), n = {n}, ||A||_1 = {size}"),
            prod.as_ref(),
            identity(n).as_ref(),
            tol,
            0.0,
        );
    }
}

#[test]
fn expm_of_zero_is_identity_and_repeats_bit_for_bit() {
    let z = Mat::<f64>::zeros(7, 7);
    let e = expm(z.as_ref());
    assert_eq!(
        diff_fro(e.as_ref(), identity(7).as_ref()),
        0.0,
        "expm(0) != I"
    );

    let mut rng = Rng::new(0x5eed_0004);
    let a = scaled(&rng.matrix(25, 25), 3.0);
    let e1 = expm(a.as_ref());
    let e2 = expm(a.as_ref());
    for j in 0..25 {
        for i in 0..25 {
            assert_eq!(
                e1[(i, j)].to_bits(),
                e2[(i, j)].to_bits(),
                "expm not deterministic at ({i},{j})"
            );
        }
    }
}

#[test]
fn expm_of_a_non_finite_matrix_is_nan_not_a_hang() {
    let mut a = Mat::<f64>::zeros(3, 3);
    a[(1, 2)] = f64::INFINITY;
    let e = expm(a.as_ref());
    assert!(
        e[(0, 0)].is_nan(),
        "expm(inf) should be NaN, got {}",
        e[(0, 0)]
    );
}

#[test]
fn expm_matches_nalgebra_on_a_damped_structural_system() {
    // A dt of 20 modes from 1 to 30 rad/s, dt = 0.05 s: the shape of the drill-string model
    // after prescaling (1-norm of order 10).
    let mut rng = Rng::new(0x5eed_0005);
    let a = damped_system(&mut rng, 20, 1.0, 30.0, 0.05);
    let adt = scaled(&a, 0.05);
    let e = expm(adt.as_ref());
    let reference = from_na(&to_na(adt.as_ref()).exp());
    // Stable system (||e^(A dt)|| ~ 1): both results backward stable at ~u ||A dt||_1 ~ 2e-15;
    // 1e-13 allows for the conditioning of the lightly damped modes.
    assert_mat_close(
        "expm(A dt) of damped system",
        e.as_ref(),
        reference.as_ref(),
        1e-13,
        1e-13,
    );
}

#[test]
fn zoh_of_the_double_integrator_is_exact() {
    // x'' = u: A = [[0, 1], [0, 0]] is singular; Phi = [[1, dt], [0, 1]], Gamma = [dt^2/2; dt].
    for &dt in &[1e-6, 1e-3, 0.1, 1.0, 10.0] {
        let a = Mat::from_fn(2, 2, |i, j| if (i, j) == (0, 1) { 1.0 } else { 0.0 });
        let b = Mat::from_fn(2, 1, |i, _| if i == 1 { 1.0 } else { 0.0 });
        let (phi, gamma) = zoh_discretize(a.as_ref(), b.as_ref(), dt);
        let phi_exact = Mat::from_fn(2, 2, |i, j| match (i, j) {
            (0, 1) => dt,
            (1, 0) => 0.0,
            _ => 1.0,
        });
        let gamma_exact = Mat::from_fn(2, 1, |i, _| if i == 0 { 0.5 * dt * dt } else { dt });
        // The augmented matrix is nilpotent and the Padé approximant of a nilpotent matrix of
        // index 3 is exact up to rounding: a few u relative.
        assert_mat_close(
            &format!("Phi of double integrator, dt = {dt}"),
            phi.as_ref(),
            phi_exact.as_ref(),
            0.0,
            8.0 * U,
        );
        assert_mat_close(
            &format!("Gamma of double integrator, dt = {dt}"),
            gamma.as_ref(),
            gamma_exact.as_ref(),
            0.0,
            8.0 * U,
        );
    }
}

#[test]
fn zoh_gamma_equals_a_inverse_formula_when_a_is_invertible() {
    // Eq. (26) holds for invertible A; compare with nalgebra's LU solve of A X = (Phi - I) B.
    let mut rng = Rng::new(0x5eed_0006);
    let n = 16;
    let a = damped_system(&mut rng, n / 2, 2.0, 40.0, 0.1);
    let b = rng.matrix(n, 3);
    let dt = 0.02;
    let (phi, gamma) = zoh_discretize(a.as_ref(), b.as_ref(), dt);
    let phi_ref = from_na(&(to_na(a.as_ref()) * dt).exp());
    let rhs = (to_na(phi.as_ref()) - nalgebra::DMatrix::identity(n, n)) * to_na(b.as_ref());
    let gamma_ref = from_na(
        &to_na(a.as_ref())
            .lu()
            .solve(&rhs)
            .expect("A of a damped system is invertible"),
    );
    // Phi: see the damped-system expm test. Gamma by eq. (26) loses ~cond(A) u (w spans
    // 2..40 rad/s, cond(A) ~ 1e2..1e3), hence 2e-13 relative (measured 4e-15 absolute on
    // ||Gamma|| ~ 0.2).
    assert_mat_close("Phi", phi.as_ref(), phi_ref.as_ref(), 1e-14, 1e-13);
    assert_mat_close(
        "Gamma against A^-1 (Phi - I) B",
        gamma.as_ref(),
        gamma_ref.as_ref(),
        1e-15,
        2e-13,
    );
}

#[test]
fn zoh_step_response_of_a_damped_oscillator_matches_the_analytic_solution() {
    // m x'' + c x' + k x = F (F = const from t = 0, x(0) = x'(0) = 0):
    // x(t) = F/k [1 - e^(-zeta w t) (cos(w_d t) + zeta / sqrt(1 - zeta^2) sin(w_d t))].
    let (mass, k, zeta, force): (f64, f64, f64, f64) = (2.0, 8.0e4, 0.05, 150.0);
    let w = (k / mass).sqrt();
    let c = 2.0 * zeta * w * mass;
    let wd = w * (1.0 - zeta * zeta).sqrt();
    let a = Mat::from_fn(2, 2, |i, j| match (i, j) {
        (0, 1) => 1.0,
        (1, 0) => -k / mass,
        (1, 1) => -c / mass,
        _ => 0.0,
    });
    let b = Mat::from_fn(2, 1, |i, _| if i == 1 { 1.0 / mass } else { 0.0 });
    let dt = 1e-4;
    let (phi, gamma) = zoh_discretize(a.as_ref(), b.as_ref(), dt);
    let (mut x, mut v) = (0.0f64, 0.0f64);
    let x_static = force / k;
    for step in 1..=3000 {
        let xn = phi[(0, 0)] * x + phi[(0, 1)] * v + gamma[(0, 0)] * force;
        let vn = phi[(1, 0)] * x + phi[(1, 1)] * v + gamma[(1, 0)] * force;
        (x, v) = (xn, vn);
        let t = step as f64 * dt;
        let exact = x_static
            * (1.0
                - (-zeta * w * t).exp()
                    * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin()));
        // ZOH is exact for a constant input: only rounding accumulates, ~u per step relative to
        // the static deflection (3000 steps -> ~7e-13); 1e-11 x_static is a 15x margin.
        assert_close(
            &format!("displacement at t = {t:.4} s"),
            x,
            exact,
            1e-11 * x_static,
            0.0,
        );
    }
}

#[test]
fn zoh_of_a_free_free_chain_moves_the_centre_of_mass_by_newton() {
    // Three masses joined by two springs, free at both ends (A singular twice: rigid
    // translation), a constant force F on mass 0. The centre of mass obeys
    // x_c(t) = F t^2 / (2 m_total), whatever the springs do.
    let masses = [1.0, 2.5, 0.7];
    let (k1, k2) = (4.0e3, 9.0e3);
    let n = 3;
    let mut a = Mat::<f64>::zeros(2 * n, 2 * n);
    for i in 0..n {
        a[(i, n + i)] = 1.0;
    }
    let kmat = [[k1, -k1, 0.0], [-k1, k1 + k2, -k2], [0.0, -k2, k2]];
    for i in 0..n {
        for j in 0..n {
            a[(n + i, j)] = -kmat[i][j] / masses[i];
        }
    }
    let b = Mat::from_fn(2 * n, 1, |i, _| if i == n { 1.0 / masses[0] } else { 0.0 });
    let (dt, force) = (1e-3, 12.0);
    let (phi, gamma) = zoh_discretize(a.as_ref(), b.as_ref(), dt);
    let m_total: f64 = masses.iter().sum();
    let mut x = Mat::<f64>::zeros(2 * n, 1);
    for step in 1..=500 {
        x = &(&phi * &x) + &scaled(&gamma, force);
        let t = step as f64 * dt;
        let xc: f64 = (0..n).map(|i| masses[i] * x[(i, 0)]).sum::<f64>() / m_total;
        let exact = force * t * t / (2.0 * m_total);
        // Exact discretisation: rounding only, ~u per step on the largest displacement
        // (~F t^2 / (2 m_min)); 1e-12 of the final centre-of-mass travel covers 500 steps.
        assert_close(
            &format!("centre of mass at t = {t:.3} s"),
            xc,
            exact,
            1e-12 * force * 0.25 / (2.0 * m_total),
            1e-12,
        );
    }
}

#[test]
fn rng_is_reproducible_and_in_range() {
    let mut a = Rng::new(7);
    let mut b = Rng::new(7);
    for _ in 0..1000 {
        let (x, y) = (a.uniform(), b.uniform());
        assert_eq!(
            x.to_bits(),
            y.to_bits(),
            "same seed must give the same stream"
        );
        assert!((-1.0..1.0).contains(&x), "uniform() = {x} outside [-1, 1)");
    }
}
