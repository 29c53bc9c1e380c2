//! `generalized_symmetric_eigen` against the mass-spring chain closed form and nalgebra's
//! `SymmetricEigen`; `complex_eigen` and `pair_conjugates` against the damped-oscillator closed
//! form and against dense `expm` stepping.

#[path = "linalg_support.rs"]
mod support;

use faer::{c64, Mat};
use support::{assert_close, chain, chain_eigenvalues, chain_mode, damped_system, to_na, Rng};
use tophammer::linalg::{
    complex_eigen, expm, generalized_symmetric_eigen, pair_conjugates, phi1, zoh_discretize,
    ModeKind,
};
use tophammer::ModelError;

/// Unit roundoff of f64.
const U: f64 = f64::EPSILON / 2.0;

#[test]
fn chain_closed_form_satisfies_the_eigen_equation() {
    // K v - w^2 M v for the sine modes, checked directly on the matrices this file builds.
    let (n, s, mass) = (12, 3.0e8, 2.5);
    let (k, m) = chain(n, s, mass);
    let w2 = chain_eigenvalues(n, s, mass);
    for j in 1..=n {
        let v = chain_mode(n, j);
        let mut worst: f64 = 0.0;
        for i in 0..n {
            let kv: f64 = (0..n).map(|c| k[(i, c)] * v[c]).sum();
            let mv: f64 = (0..n).map(|c| m[(i, c)] * v[c]).sum();
            worst = worst.max((kv - w2[j - 1] * mv).abs());
        }
        // Rounding of a 3-term sum of entries of size 2 s: a few ulp of 4 s.
        let tol = 1e-14 * 4.0 * s;
        assert!(
            worst <= tol,
            "chain mode {j}: max |K v - w^2 M v| = {worst:.3e} > tol {tol:.3e}"
        );
    }
}

/// `x^T M y` for columns of faer matrices.
fn m_inner(m: &Mat<f64>, x: &Mat<f64>, i: usize, y: &Mat<f64>, j: usize) -> f64 {
    let n = m.nrows();
    let mut s = 0.0;
    for r in 0..n {
        let mut my = 0.0;
        for c in 0..n {
            my += m[(r, c)] * y[(c, j)];
        }
        s += x[(r, i)] * my;
    }
    s
}

/// `min over sign of ||x[:, i] - sign c y[:, j]||_M` (the sign of a mode is arbitrary).
fn m_distance(m: &Mat<f64>, x: &Mat<f64>, i: usize, y: &Mat<f64>, j: usize, c: f64) -> f64 {
    let sign = m_inner(m, x, i, y, j).signum();
    let d = Mat::from_fn(m.nrows(), 1, |r, _| x[(r, i)] - sign * c * y[(r, j)]);
    m_inner(m, &d, 0, &d, 0).max(0.0).sqrt()
}

/// Distance from eigenvalue `j` of the sorted list `w2` to its nearest neighbour.
fn gap(w2: &[f64], j: usize) -> f64 {
    let below = if j > 0 {
        w2[j] - w2[j - 1]
    } else {
        f64::INFINITY
    };
    let above = if j + 1 < w2.len() {
        w2[j + 1] - w2[j]
    } else {
        f64::INFINITY
    };
    below.min(above)
}

/// Reference: nalgebra Cholesky of M, `SymmetricEigen` of `L^-1 K L^-T`, sorted ascending.
fn nalgebra_generalized(k: &Mat<f64>, m: &Mat<f64>) -> (Vec<f64>, Mat<f64>) {
    let l = to_na(m.as_ref())
        .cholesky()
        .expect("reference: M is positive definite")
        .l();
    let linv = l.clone().try_inverse().expect("reference: L is invertible");
    let c = &linv * to_na(k.as_ref()) * linv.transpose();
    let c = (&c + c.transpose()) * 0.5;
    let eig = nalgebra::SymmetricEigen::new(c);
    let mut order: Vec<usize> = (0..eig.eigenvalues.len()).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let values = order.iter().map(|&i| eig.eigenvalues[i]).collect();
    let phi = linv.transpose() * eig.eigenvectors;
    let phi = Mat::from_fn(phi.nrows(), phi.ncols(), |i, j| phi[(i, order[j])]);
    (values, phi)
}

#[test]
fn chain_of_300_has_the_closed_form_modes() {
    let (n, s, mass) = (300, 2.0e8, 3.0);
    let (k, m) = chain(n, s, mass);
    let eig = generalized_symmetric_eigen(k.as_ref(), m.as_ref()).expect("chain decomposes");
    let exact = chain_eigenvalues(n, s, mass);
    let w2_max = exact[n - 1];
    for (j, (&got, &want)) in eig.eigenvalues.iter().zip(&exact).enumerate() {
        // Backward-stable symmetric EVD: |error| <~ n^0.5 u ||L^-1 K L^-T|| = ~20 u w2_max
        // absolute; 100 u w2_max plus 1e-13 relative for the closed form's own rounding.
        assert_close(
            &format!("w^2 of chain mode {}", j + 1),
            got,
            want,
            100.0 * U * w2_max,
            1e-13,
        );
    }
    // Mode shapes: M-normalised sine modes, compared by the M-norm of the difference (linear
    // in the error, unlike an overlap). Perturbation theory bounds the angle by
    // ~c u w2_max / gap_j (gap_j to the nearest other eigenvalue), c growing like sqrt(n) for
    // the QR sweeps (measured up to 40 at n = 300, i.e. 0.55 of 4 sqrt(n)): 8 sqrt(n) u w2_max / gap_j + 1e-13.
    for j in 1..=n {
        let shape = chain_mode(n, j);
        let v = Mat::from_fn(n, 1, |i, _| shape[i]);
        let norm = m_inner(&m, &v, 0, &v, 0).sqrt();
        let tol = 1e-13 + 8.0 * (n as f64).sqrt() * U * w2_max / gap(&exact, j - 1);
        assert_close(
            &format!("||phi - v / ||v||_M||_M of chain mode {j}"),
            m_distance(&m, &eig.vectors, j - 1, &v, 0, 1.0 / norm),
            0.0,
            tol,
            0.0,
        );
    }
    // The solver's own figures, which it checks against 1e-9: on this matrix the QR path
    // reaches a few u (measured ~1e-15).
    assert!(
        eig.residual <= 1e-13 && eig.orthogonality_error <= 1e-12,
        "chain: residual {:.3e} (tol 1e-13), orthogonality {:.3e} (tol 1e-12)",
        eig.residual,
        eig.orthogonality_error
    );
}

/// Three decoupled chains interleaved DOF by DOF (a0, b0, c0, a1, ...), like the axial,
/// lateral and torsional families of the drill string.
fn interleaved_chains(n_per: usize, params: &[(f64, f64); 3]) -> (Mat<f64>, Mat<f64>) {
    let n = 3 * n_per;
    let mut k = Mat::<f64>::zeros(n, n);
    let mut m = Mat::<f64>::zeros(n, n);
    for (f, &(s, mass)) in params.iter().enumerate() {
        let (kf, mf) = chain(n_per, s, mass);
        for i in 0..n_per {
            for j in 0..n_per {
                k[(3 * i + f, 3 * j + f)] = kf[(i, j)];
                m[(3 * i + f, 3 * j + f)] = mf[(i, j)];
            }
        }
    }
    (k, m)
}

#[test]
fn interleaved_chains_match_closed_form_and_nalgebra() {
    // Axial-, lateral- and torsion-like families with very different scales.
    let n_per = 100;
    let params = [(2.0e8, 3.0), (7.3e5, 1.1), (4.1e3, 2.9e-3)];
    let (k, m) = interleaved_chains(n_per, &params);
    let n = 3 * n_per;
    let eig = generalized_symmetric_eigen(k.as_ref(), m.as_ref()).expect("chains decompose");
    let mut exact: Vec<f64> = params
        .iter()
        .flat_map(|&(s, mass)| chain_eigenvalues(n_per, s, mass))
        .collect();
    exact.sort_by(f64::total_cmp);
    let w2_max = exact[n - 1];
    let (na_values, na_phi) = nalgebra_generalized(&k, &m);
    for j in 0..n {
        // As for the single chain: 100 u w2_max absolute + 1e-13 relative.
        assert_close(
            &format!("w^2 of interleaved mode {j} against closed form"),
            eig.eigenvalues[j],
            exact[j],
            100.0 * U * w2_max,
            1e-13,
        );
        assert_close(
            &format!("w^2 of interleaved mode {j} against nalgebra"),
            eig.eigenvalues[j],
            na_values[j],
            100.0 * U * w2_max,
            1e-13,
        );
    }
    // Vectors against nalgebra, by M-norm distance: each side is within ~c u w2_max / gap_j of
    // the true mode (c up to 8 sqrt(n), see the single chain), so 16 sqrt(n) u w2_max / gap_j + 1e-13
    // (large where two families nearly share an eigenvalue and the direction is not defined).
    for j in 0..n {
        let tol = 1e-13 + 16.0 * (n as f64).sqrt() * U * w2_max / gap(&exact, j);
        assert_close(
            &format!("||phi - phi_nalgebra||_M of interleaved mode {j}"),
            m_distance(&m, &eig.vectors, j, &na_phi, j, 1.0),
            0.0,
            tol,
            0.0,
        );
    }
    assert!(
        eig.residual <= 1e-13 && eig.orthogonality_error <= 1e-12,
        "interleaved: residual {:.3e} (tol 1e-13), orthogonality {:.3e} (tol 1e-12)",
        eig.residual,
        eig.orthogonality_error
    );
}

#[test]
fn free_free_chain_has_a_rigid_body_mode() {
    // Free ends: element matrices s [1 -1; -1 1], (mass/6) [2 1; 1 2] on n nodes. Closed form
    // w_j^2 = (6 s / mass) (1 - cos t_j) / (2 + cos t_j), t_j = j pi / (n - 1), j = 0..n-1.
    let (n, s, mass) = (40, 5.0e6, 0.4);
    let (mut k, mut m) = chain(n, s, mass);
    k[(0, 0)] = s;
    k[(n - 1, n - 1)] = s;
    m[(0, 0)] = 2.0 * mass / 6.0;
    m[(n - 1, n - 1)] = 2.0 * mass / 6.0;
    let eig = generalized_symmetric_eigen(k.as_ref(), m.as_ref()).expect("singular K is fine");
    let w2_max = 6.0 * s / mass * 2.0;
    for j in 0..n {
        let t = j as f64 * std::f64::consts::PI / (n as f64 - 1.0);
        let want = 6.0 * s / mass * (1.0 - t.cos()) / (2.0 + t.cos());
        // Absolute error ~u w2_max matters for the zero eigenvalue: 100 u w2_max.
        assert_close(
            &format!("w^2 of free-free mode {j}"),
            eig.eigenvalues[j],
            want,
            100.0 * U * w2_max,
            1e-13,
        );
    }
    // The rigid mode is uniform translation: all entries equal, M-normalised to 1/sqrt(n mass / ... ).
    let total_mass: f64 = (0..n).map(|i| (0..n).map(|j| m[(i, j)]).sum::<f64>()).sum();
    let expected = 1.0 / total_mass.sqrt();
    for i in 0..n {
        // Mixing with mode 1 is ~u w2_max / w2_1 ~ 1e-13.
        assert_close(
            &format!("rigid mode entry {i}"),
            eig.vectors[(i, 0)].abs(),
            expected,
            1e-10 * expected,
            0.0,
        );
    }
}

#[test]
fn generalized_eigen_reports_bad_input() {
    let (k, m) = chain(6, 1.0e3, 1.0);
    let expect_numerical = |r: Result<_, ModelError>, what: &str, needle: &str| match r {
        Err(ModelError::Numerical { detail, .. }) => assert!(
            detail.contains(needle),
            "{what}: error detail `{detail}` should mention `{needle}`"
        ),
        Err(e) => panic!("{what}: wrong error kind {e}"),
        Ok(_) => panic!("{what}: accepted"),
    };
    let neg_m = Mat::from_fn(6, 6, |i, j| -m[(i, j)]);
    expect_numerical(
        generalized_symmetric_eigen(k.as_ref(), neg_m.as_ref()),
        "M negative definite",
        "positive definite",
    );
    let neg_k = Mat::from_fn(6, 6, |i, j| -k[(i, j)]);
    expect_numerical(
        generalized_symmetric_eigen(neg_k.as_ref(), m.as_ref()),
        "K negative definite",
        "semi-definite",
    );
    let mut nan_k = k.clone();
    nan_k[(2, 3)] = f64::NAN;
    expect_numerical(
        generalized_symmetric_eigen(nan_k.as_ref(), m.as_ref()),
        "K with NaN",
        "non-finite",
    );
    let mut asym = k.clone();
    asym[(0, 1)] *= 1.0 + 1e-6;
    expect_numerical(
        generalized_symmetric_eigen(asym.as_ref(), m.as_ref()),
        "asymmetric K",
        "not symmetric",
    );
}

#[test]
fn damped_oscillator_has_the_closed_form_conjugate_pair() {
    // x'' + 2 zeta w x' + w^2 x = 0: lambda = -zeta w +- i w sqrt(1 - zeta^2) (zeta < 1),
    // -zeta w +- w sqrt(zeta^2 - 1) (zeta > 1, two real roots).
    for &(w, zeta) in &[(1.0, 0.01), (2.0e4, 0.05), (300.0, 0.7), (50.0, 2.0)] {
        let a = Mat::from_fn(2, 2, |i, j| match (i, j) {
            (0, 1) => 1.0,
            (1, 0) => -w * w,
            (1, 1) => -2.0 * zeta * w,
            _ => 0.0,
        });
        let eig = complex_eigen(a.as_ref()).expect("oscillator decomposes");
        let kinds = pair_conjugates(&eig, 1e-12).expect("pairs");
        // Eigenvalues are accurate to ~u ||A|| ~ u w^2 absolute for the companion form.
        let atol = 16.0 * U * (w * w + 2.0 * zeta * w);
        if zeta < 1.0 {
            let want = c64::new(-zeta * w, w * (1.0 - zeta * zeta).sqrt());
            assert_eq!(
                kinds,
                vec![
                    ModeKind::Representative { partner: 1 },
                    ModeKind::Partner { representative: 0 }
                ],
                "kinds for w = {w}, zeta = {zeta}"
            );
            assert_close(
                &format!("Re lambda, w = {w}, zeta = {zeta}"),
                eig.eigenvalues[0].re,
                want.re,
                atol,
                1e-14,
            );
            assert_close(
                &format!("Im lambda, w = {w}, zeta = {zeta}"),
                eig.eigenvalues[0].im,
                want.im,
                atol,
                1e-14,
            );
            assert_eq!(
                eig.eigenvalues[1],
                eig.eigenvalues[0].conj(),
                "partner is the exact conjugate"
            );
        } else {
            let root = w * (zeta * zeta - 1.0).sqrt();
            let mut got: Vec<f64> = eig.eigenvalues.iter().map(|l| l.re).collect();
            got.sort_by(f64::total_cmp);
            assert_eq!(
                kinds,
                vec![ModeKind::Real, ModeKind::Real],
                "overdamped kinds"
            );
            assert_close(
                "overdamped fast root",
                got[0],
                -zeta * w - root,
                atol,
                1e-14,
            );
            assert_close(
                "overdamped slow root",
                got[1],
                -zeta * w + root,
                atol,
                1e-13,
            );
        }
        assert!(
            eig.residual <= 1e-14,
            "oscillator residual {:.3e} > 1e-14",
            eig.residual
        );
    }
}

#[test]
fn random_real_matrix_gives_exact_conjugate_pairs() {
    let mut rng = Rng::new(0x5eed_0101);
    let a = rng.matrix(30, 30);
    let eig = complex_eigen(a.as_ref()).expect("random matrix decomposes");
    let kinds = pair_conjugates(&eig, 1e-12).expect("pairs");
    let pairs = kinds
        .iter()
        .filter(|k| matches!(k, ModeKind::Representative { .. }))
        .count();
    assert!(
        pairs >= 5,
        "a 30x30 random matrix should have several complex pairs, found {pairs}"
    );
    for (r, kind) in kinds.iter().enumerate() {
        match *kind {
            ModeKind::Representative { partner } => {
                assert!(
                    eig.eigenvalues[r].im > 0.0,
                    "representative {r} has Im <= 0"
                );
                assert_eq!(
                    eig.eigenvalues[partner],
                    eig.eigenvalues[r].conj(),
                    "eigenvalue {partner} vs conj({r})"
                );
                for i in 0..30 {
                    assert_eq!(
                        eig.vectors[(i, partner)],
                        eig.vectors[(i, r)].conj(),
                        "vector {partner} vs conj({r}) at row {i}"
                    );
                }
            }
            ModeKind::Partner { representative } => {
                assert_eq!(
                    kinds[representative],
                    ModeKind::Representative { partner: r },
                    "partner link {r}"
                );
            }
            ModeKind::Real => assert_eq!(
                eig.eigenvalues[r].im, 0.0,
                "real eigenvalue {r} has Im != 0"
            ),
        }
    }
    // Rows of V^-1 of a conjugate pair are conjugates up to the LU rounding: ~cond(V) u.
    assert!(
        eig.residual <= 1e-14,
        "random residual {:.3e} > 1e-14",
        eig.residual
    );
    assert!(
        eig.inverse_error <= 1e3 * U * eig.condition,
        "||V V^-1 - I|| = {:.3e} exceeds 1e3 u cond = {:.3e}",
        eig.inverse_error,
        1e3 * U * eig.condition
    );
}

/// `V diag(d) V^-1` as a real matrix (its imaginary part is rounding, checked).
fn modal_matrix(v: &Mat<c64>, d: &[c64], v_inv: &Mat<c64>) -> Mat<f64> {
    let n = v.nrows();
    let vd = Mat::from_fn(n, n, |i, j| v[(i, j)] * d[j]);
    let prod = &vd * v_inv;
    let imag = (0..n)
        .flat_map(|j| (0..n).map(move |i| (i, j)))
        .fold(0.0f64, |acc, (i, j)| acc.max(prod[(i, j)].im.abs()));
    assert!(
        imag <= 1e-12,
        "V diag V^-1 should be real: max |Im| = {imag:.3e} (tol 1e-12)"
    );
    Mat::from_fn(n, n, |i, j| prod[(i, j)].re)
}

#[test]
fn diagonal_stepping_of_a_100_state_damped_system_matches_dense_expm() {
    // 50 modes, 1 to 60 rad/s (ratio like the kept axial modes once prescaled), full damping.
    let mut rng = Rng::new(0x5eed_0102);
    let n_modes = 50;
    let a = damped_system(&mut rng, n_modes, 1.0, 60.0, 0.04);
    let n = 2 * n_modes;
    let dt = 0.01;
    let eig = complex_eigen(a.as_ref()).expect("damped system decomposes");
    let kinds = pair_conjugates(&eig, 1e-12).expect("pairs");
    assert!(
        eig.residual <= 1e-13,
        "residual {:.3e} > 1e-13",
        eig.residual
    );

    // Dense reference: Phi = expm(A dt), Gamma from the augmented exponential.
    let b = rng.matrix(n, 2);
    let phi = expm(Mat::from_fn(n, n, |i, j| a[(i, j)] * dt).as_ref());
    let (_, gamma) = zoh_discretize(a.as_ref(), b.as_ref(), dt);

    // Modal: e^(lambda dt) and dt phi_1(lambda dt).
    let e: Vec<c64> = eig.eigenvalues.iter().map(|&l| (l * dt).exp()).collect();
    let g: Vec<c64> = eig.eigenvalues.iter().map(|&l| phi1(l * dt) * dt).collect();
    let phi_modal = modal_matrix(&eig.vectors, &e, &eig.inverse);
    // Both sides are accurate to ~cond(V) u ||Phi||; cond(V) is measured (~1e2 here).
    let tol = 1e-10;
    assert!(
        eig.condition * U < tol,
        "cond(V) = {:.3e} makes the comparison meaningless",
        eig.condition
    );
    support::assert_mat_close(
        "V e^(Lambda dt) V^-1 vs expm(A dt)",
        phi_modal.as_ref(),
        phi.as_ref(),
        0.0,
        tol,
    );
    let vib = &eig.inverse * Mat::from_fn(n, 2, |i, j| c64::new(b[(i, j)], 0.0));
    let gamma_modal = {
        let scaled = Mat::from_fn(n, 2, |i, j| vib[(i, j)] * g[i]);
        let full = &eig.vectors * scaled;
        Mat::from_fn(n, 2, |i, j| full[(i, j)].re)
    };
    support::assert_mat_close(
        "V dt phi_1(Lambda dt) V^-1 B vs augmented Gamma",
        gamma_modal.as_ref(),
        gamma.as_ref(),
        0.0,
        tol,
    );

    // Step 200 times with one state per conjugate pair: z_r <- e^(lambda_r dt) z_r + g_r (V^-1 B u)_r,
    // x = sum_real v z + sum_rep 2 Re(v z). The dense recursion is the reference.
    let x0 = rng.matrix(n, 1);
    let u = [0.7, -1.3];
    let z0 = &eig.inverse * Mat::from_fn(n, 1, |i, _| c64::new(x0[(i, 0)], 0.0));
    let stepped: Vec<usize> = (0..n)
        .filter(|&i| !matches!(kinds[i], ModeKind::Partner { .. }))
        .collect();
    assert_eq!(
        stepped.len(),
        n / 2 + kinds.iter().filter(|k| **k == ModeKind::Real).count() / 2,
        "one state per pair plus the real modes"
    );
    let mut z: Vec<c64> = stepped.iter().map(|&i| z0[(i, 0)]).collect();
    let forcing: Vec<c64> = stepped
        .iter()
        .map(|&i| g[i] * (vib[(i, 0)] * u[0] + vib[(i, 1)] * u[1]))
        .collect();
    let mut x = x0.clone();
    let bu = Mat::from_fn(n, 1, |i, _| gamma[(i, 0)] * u[0] + gamma[(i, 1)] * u[1]);
    for step in 1..=200 {
        x = &(&phi * &x) + &bu;
        for (k, &i) in stepped.iter().enumerate() {
            z[k] = e[i] * z[k] + forcing[k];
        }
        if step % 50 != 0 {
            continue;
        }
        let x_modal = Mat::from_fn(n, 1, |r, _| {
            stepped
                .iter()
                .enumerate()
                .map(|(k, &i)| {
                    let c = eig.vectors[(r, i)] * z[k];
                    if kinds[i] == ModeKind::Real {
                        c.re
                    } else {
                        2.0 * c.re
                    }
                })
                .sum()
        });
        // Per step both recursions add ~cond(V) u relative; 200 steps of a stable system keep
        // the difference far below 1e-10 of the state size.
        let scale = x.norm_l2().max(x0.norm_l2());
        support::assert_mat_close(
            &format!("modal state at step {step}"),
            x_modal.as_ref(),
            x.as_ref(),
            tol * scale,
            0.0,
        );
    }
}

#[test]
fn complex_eigen_refuses_defective_and_non_finite_matrices() {
    // Jordan block: one eigenvector only, V is singular.
    let jordan = Mat::from_fn(
        2,
        2,
        |i, j| if i == j || (i, j) == (0, 1) { 1.0 } else { 0.0 },
    );
    match complex_eigen(jordan.as_ref()) {
        Err(ModelError::Numerical { detail, .. }) => assert!(
            detail.contains("singular"),
            "Jordan block: detail `{detail}`"
        ),
        Err(e) => panic!("Jordan block: wrong error {e}"),
        Ok(eig) => panic!(
            "Jordan block accepted: inverse_error {:.3e}, condition {:.3e}",
            eig.inverse_error, eig.condition
        ),
    }
    let mut bad = Mat::<f64>::zeros(3, 3);
    bad[(0, 2)] = f64::NAN;
    assert!(
        matches!(
            complex_eigen(bad.as_ref()),
            Err(ModelError::Numerical { .. })
        ),
        "NaN matrix must be refused"
    );
}
