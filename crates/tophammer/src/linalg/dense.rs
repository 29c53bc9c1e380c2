//! Small dense helpers shared by the kernels: products, norms and LU solves, all single-threaded
//! (`Par::Seq`) so that results do not depend on a thread pool.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::lu::partial_pivoting::{factor, solve};
use faer::linalg::matmul::matmul;
use faer::traits::ComplexField;
use faer::{Accum, Mat, MatRef, Par};

/// `a * b`, single-threaded.
pub(crate) fn mul<T: ComplexField>(a: MatRef<T>, b: MatRef<T>) -> Mat<T> {
    let mut out = Mat::zeros(a.nrows(), b.ncols());
    matmul(out.as_mut(), Accum::Replace, a, b, T::one_impl(), Par::Seq);
    out
}

/// Operator 1-norm (largest absolute column sum) of a real matrix.
pub(crate) fn norm_1(a: MatRef<f64>) -> f64 {
    (0..a.ncols())
        .map(|j| (0..a.nrows()).map(|i| a[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// `true` when every entry is finite.
pub(crate) fn all_finite<T: ComplexField>(a: MatRef<T>) -> bool {
    (0..a.ncols()).all(|j| (0..a.nrows()).all(|i| T::is_finite_impl(&a[(i, j)])))
}

/// Solves `lhs x = rhs` by LU with partial pivoting; `lhs` must be square.
/// Returns `x` (non-finite entries if `lhs` is exactly singular; callers check).
pub(crate) fn lu_solve<T: ComplexField>(lhs: MatRef<T>, rhs: MatRef<T>) -> Mat<T> {
    let n = lhs.nrows();
    assert_eq!(lhs.ncols(), n, "lu_solve: matrix must be square");
    assert_eq!(
        rhs.nrows(),
        n,
        "lu_solve: right-hand side has the wrong row count"
    );
    let mut lu = lhs.to_owned();
    let mut perm = vec![0usize; n];
    let mut perm_inv = vec![0usize; n];
    let mut x = rhs.to_owned();
    let req = factor::lu_in_place_scratch::<usize, T>(n, n, Par::Seq, Default::default()).or(
        solve::solve_in_place_scratch::<usize, T>(n, x.ncols(), Par::Seq),
    );
    let mut buf = MemBuffer::new(req);
    let stack = MemStack::new(&mut buf);
    let (_, p) = factor::lu_in_place(
        lu.as_mut(),
        &mut perm,
        &mut perm_inv,
        Par::Seq,
        stack,
        Default::default(),
    );
    solve::solve_in_place(lu.as_ref(), lu.as_ref(), p, x.as_mut(), Par::Seq, stack);
    x
}

/// `true` when the accuracy figure `x` is above `tol` or is not a number.
pub(crate) fn exceeds(x: f64, tol: f64) -> bool {
    x.is_nan() || x > tol
}
