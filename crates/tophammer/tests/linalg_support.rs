//! Shared helpers of the `linalg_*` tests: a seeded generator, conversions to nalgebra (the
//! independent reference), combined-tolerance comparisons and the mass-spring chain matrices.
//!
//! Set `LINALG_REPORT=1` (and `--test-threads=1 --nocapture`) to print each comparison's
//! error and its share of the tolerance; the accuracy figures in the `linalg` module docs come
//! from there.
//!
//! Included by the other `linalg_*` test files with `#[path = "linalg_support.rs"] mod support;`.
//! As a test target of its own it holds no tests; its closed forms are checked in
//! `linalg_sym_eigen.rs`.
#![allow(dead_code)]

use faer::{Mat, MatRef};
use nalgebra::DMatrix;

/// A fixed-seed generator: the library's SplitMix64 (`tophammer::noise`).
pub struct Rng(tophammer::noise::SplitMix64);

impl Rng {
    /// A generator with the given seed.
    pub fn new(seed: u64) -> Self {
        Rng(tophammer::noise::SplitMix64(seed))
    }
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }
    /// Uniform in [-1, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
    /// An n x m matrix of uniform entries in [-1, 1).
    pub fn matrix(&mut self, n: usize, m: usize) -> Mat<f64> {
        let mut a = Mat::zeros(n, m);
        for j in 0..m {
            for i in 0..n {
                a[(i, j)] = self.uniform();
            }
        }
        a
    }
}

/// faer to nalgebra, entry by entry.
pub fn to_na(a: MatRef<f64>) -> DMatrix<f64> {
    DMatrix::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)])
}

/// nalgebra to faer, entry by entry.
pub fn from_na(a: &DMatrix<f64>) -> Mat<f64> {
    Mat::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)])
}

/// Frobenius norm.
pub fn fro(a: MatRef<f64>) -> f64 {
    a.norm_l2()
}

/// `||a - b||_F`.
pub fn diff_fro(a: MatRef<f64>, b: MatRef<f64>) -> f64 {
    assert_eq!(
        (a.nrows(), a.ncols()),
        (b.nrows(), b.ncols()),
        "shape mismatch"
    );
    let mut s = 0.0;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            s += (a[(i, j)] - b[(i, j)]).powi(2);
        }
    }
    s.sqrt()
}

/// Prints `err` and its share of `tol` when `LINALG_REPORT` is set.
fn report(what: &str, err: f64, tol: f64) {
    if std::env::var_os("LINALG_REPORT").is_some() {
        eprintln!(
            "REPORT {what}: err {err:.2e} tol {tol:.2e} ratio {:.2e}",
            err / tol
        );
    }
}

/// Asserts `||measured - expected||_F <= atol + rtol ||expected||_F`, naming the quantity,
/// both norms, the error and the tolerance.
pub fn assert_mat_close(
    what: &str,
    measured: MatRef<f64>,
    expected: MatRef<f64>,
    atol: f64,
    rtol: f64,
) {
    let err = diff_fro(measured, expected);
    let scale = fro(expected);
    let tol = atol + rtol * scale;
    report(what, err, tol);
    assert!(
        err <= tol,
        "{what}: ||measured - expected||_F = {err:.3e} > tol = {tol:.3e} \
         (atol {atol:.1e} + rtol {rtol:.1e} * ||expected||_F {scale:.3e}); ||measured||_F = {:.3e}",
        fro(measured)
    );
}

/// Asserts `|measured - expected| <= atol + rtol |expected|`.
pub fn assert_close(what: &str, measured: f64, expected: f64, atol: f64, rtol: f64) {
    let tol = atol + rtol * expected.abs();
    let err = (measured - expected).abs();
    report(what, err, tol);
    assert!(
        err <= tol,
        "{what}: measured {measured:.17e}, expected {expected:.17e}, |error| {err:.3e} > tol {tol:.3e} \
         (atol {atol:.1e} + rtol {rtol:.1e} * |expected|)"
    );
}

/// Fixed-fixed mass-spring chain with `n` interior nodes: `K = s tridiag(-1, 2, -1)` [N/m],
/// consistent mass `M = (mass / 6) tridiag(1, 4, 1)` [kg].
pub fn chain(n: usize, s: f64, mass: f64) -> (Mat<f64>, Mat<f64>) {
    let k = Mat::from_fn(n, n, |i, j| match i.abs_diff(j) {
        0 => 2.0 * s,
        1 => -s,
        _ => 0.0,
    });
    let m = Mat::from_fn(n, n, |i, j| match i.abs_diff(j) {
        0 => 4.0 * mass / 6.0,
        1 => mass / 6.0,
        _ => 0.0,
    });
    (k, m)
}

/// Closed-form eigenvalues of [`chain`], ascending: with `theta_j = j pi / (n + 1)`,
/// `w_j^2 = (6 s / mass) (1 - cos theta_j) / (2 + cos theta_j)`, j = 1..n.
pub fn chain_eigenvalues(n: usize, s: f64, mass: f64) -> Vec<f64> {
    (1..=n)
        .map(|j| {
            let theta = j as f64 * std::f64::consts::PI / (n as f64 + 1.0);
            6.0 * s / mass * (1.0 - theta.cos()) / (2.0 + theta.cos())
        })
        .collect()
}

/// Closed-form mode shape j (1-based) of [`chain`], not normalised: `sin(i theta_j)`, i = 1..n.
pub fn chain_mode(n: usize, j: usize) -> Vec<f64> {
    let theta = j as f64 * std::f64::consts::PI / (n as f64 + 1.0);
    (1..=n).map(|i| (i as f64 * theta).sin()).collect()
}

/// First-order form `[[0, I], [-W^2, -D]]` of `n` modes, frequencies log-spaced in
/// [w_lo, w_hi] [rad/s], with a full symmetric positive definite damping matrix `D` [1/s].
pub fn damped_system(rng: &mut Rng, n: usize, w_lo: f64, w_hi: f64, zeta: f64) -> Mat<f64> {
    let w: Vec<f64> = (0..n)
        .map(|i| w_lo * (w_hi / w_lo).powf(i as f64 / (n - 1) as f64))
        .collect();
    let r = rng.matrix(n, n);
    let s = &r * r.transpose();
    Mat::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, true) => 0.0,
        (true, false) => f64::from(u8::from(j - n == i)),
        (false, true) => -f64::from(u8::from(i - n == j)) * w[j] * w[j],
        (false, false) => {
            let (a, b) = (i - n, j - n);
            let diag = if a == b { 2.0 * zeta * w[a] } else { 0.0 };
            -(diag + 0.3 * zeta * s[(a, b)] / n as f64 * (w[a] * w[b]).sqrt())
        }
    })
}
