//! General real eigendecomposition `A = V Lambda V^-1` for the complex-diagonal modal form.

use faer::diag::Diag;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self, ComputeEigenvectors, EvdParams};
use faer::{c64, Mat, MatRef, Par, Spec};

use super::dense::{all_finite, exceeds, lu_solve, mul};
use crate::error::ModelError;

/// Largest accepted relative residual `||A V - V Lambda||_F / ||A||_F` (unit eigenvector
/// columns). faer's real Schur path gives about 1e-15 on the damped test systems (n = 100).
pub const EIGEN_RESIDUAL_TOL: f64 = 1e-8;

/// Largest accepted `||V V^-1 - I||_F`. Above it the modal basis is too ill-conditioned
/// (near-defective `A`, e.g. critically damped modes) for `x = V z` to keep even six digits.
pub const EIGEN_INVERSE_TOL: f64 = 1e-6;

/// Largest accepted condition estimate `||V||_F ||V^-1||_F`. Modal stepping `x = V z`,
/// `z = V^-1 x` loses about `cond(V) u` relative accuracy, so 1e8 keeps eight digits; a defective
/// matrix (a Jordan block, or critically damped modes) gives 1e15 and more.
pub const EIGEN_CONDITION_MAX: f64 = 1e8;

/// `A = V Lambda V^-1` of a real square matrix.
///
/// Complex eigenvalues of the real matrix come in adjacent pairs `(j, j + 1)` with
/// `Im lambda_j > 0`, `lambda_{j+1} = conj(lambda_j)` and `V[:, j+1] = conj(V[:, j])` exactly
/// (bit for bit), so one of each pair can be stepped and the other recovered by conjugation.
#[derive(Clone, Debug)]
pub struct ComplexEigen {
    /// lambda: eigenvalues, in faer's Schur order with conjugate pairs adjacent [1/s for a
    /// continuous-time system matrix].
    pub eigenvalues: Vec<c64>,
    /// V: right eigenvectors as columns, each of unit Euclidean norm.
    pub vectors: Mat<c64>,
    /// V^-1, from an LU solve `V X = I` (partial pivoting).
    pub inverse: Mat<c64>,
    /// `||A V - V Lambda||_F / ||A||_F` measured on the result \[-\] (0 for `A = 0`).
    pub residual: f64,
    /// `||V V^-1 - I||_F` measured on the result \[-\].
    pub inverse_error: f64,
    /// `||V||_F ||V^-1||_F`, an upper estimate of the 2-norm condition number of V \[-\].
    pub condition: f64,
}

/// How one eigenvalue of a real matrix relates to the others (see [`pair_conjugates`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModeKind {
    /// A real eigenvalue with a real eigenvector direction: step it on its own.
    Real,
    /// `Im lambda > 0`: the representative of a conjugate pair; step it and take twice its
    /// real part for the pair's contribution to a real output.
    Representative {
        /// Index of the conjugate partner.
        partner: usize,
    },
    /// `Im lambda < 0`: the conjugate of `representative`; do not step it.
    Partner {
        /// Index of the representative.
        representative: usize,
    },
}

fn numerical(detail: String) -> ModelError {
    ModelError::Numerical {
        what: "general eigendecomposition".to_string(),
        detail,
    }
}

/// Eigendecomposition `A = V Lambda V^-1` of a real square matrix by faer's real
/// Hessenberg-Schur algorithm (single-threaded), eigenvectors from the quasi-triangular Schur
/// form, columns normalised to unit length, and `V^-1` by LU.
///
/// Errors ([`ModelError::Numerical`]): a non-finite entry; no convergence; residual above
/// [`EIGEN_RESIDUAL_TOL`]; `V` singular, `||V V^-1 - I||_F` above [`EIGEN_INVERSE_TOL`] or
/// `||V|| ||V^-1||` above [`EIGEN_CONDITION_MAX`] (a defective or nearly defective matrix). Panics if `a` is not square (a programmer error).
pub fn complex_eigen(a: MatRef<f64>) -> Result<ComplexEigen, ModelError> {
    let n = a.nrows();
    assert_eq!(
        a.ncols(),
        n,
        "complex_eigen: matrix must be square, got {n}x{}",
        a.ncols()
    );
    if !all_finite(a) {
        return Err(numerical("A has a non-finite entry".to_string()));
    }
    let mut s_re = Diag::<f64>::zeros(n);
    let mut s_im = Diag::<f64>::zeros(n);
    let mut u = Mat::<f64>::zeros(n, n);
    let params: Spec<EvdParams, f64> = Default::default();
    {
        let mut buf = MemBuffer::new(evd::evd_scratch::<f64>(
            n,
            ComputeEigenvectors::No,
            ComputeEigenvectors::Yes,
            Par::Seq,
            params,
        ));
        evd::evd_real(
            a,
            s_re.as_mut(),
            s_im.as_mut(),
            None,
            Some(u.as_mut()),
            Par::Seq,
            MemStack::new(&mut buf),
            params,
        )
        .map_err(|e| numerical(format!("eigensolver did not converge ({e:?})")))?;
    }

    // Real storage to complex: a pair (j, j+1) holds Re v in column j and Im v in column j+1,
    // for lambda = s_re[j] + i s_im[j] (LAPACK convention). Build the Im > 0 member and define
    // the partner as its exact conjugate.
    let mut eigenvalues = vec![c64::new(0.0, 0.0); n];
    let mut v = Mat::<c64>::zeros(n, n);
    let mut j = 0;
    while j < n {
        if s_im[j] == 0.0 || j + 1 == n {
            let norm = u.col(j).norm_l2();
            let inv = if norm > 0.0 { 1.0 / norm } else { 1.0 };
            eigenvalues[j] = c64::new(s_re[j], 0.0);
            for i in 0..n {
                v[(i, j)] = c64::new(u[(i, j)] * inv, 0.0);
            }
            j += 1;
        } else {
            let sign = s_im[j].signum();
            let norm = (u.col(j).squared_norm_l2() + u.col(j + 1).squared_norm_l2()).sqrt();
            let inv = if norm > 0.0 { 1.0 / norm } else { 1.0 };
            let lambda = c64::new(s_re[j], s_im[j].abs());
            eigenvalues[j] = lambda;
            eigenvalues[j + 1] = lambda.conj();
            for i in 0..n {
                let x = c64::new(u[(i, j)] * inv, sign * u[(i, j + 1)] * inv);
                v[(i, j)] = x;
                v[(i, j + 1)] = x.conj();
            }
            j += 2;
        }
    }

    let a_c = Mat::from_fn(n, n, |i, j| c64::new(a[(i, j)], 0.0));
    let av = mul(a_c.as_ref(), v.as_ref());
    let r = Mat::from_fn(n, n, |i, j| av[(i, j)] - v[(i, j)] * eigenvalues[j]);
    let a_norm = a.norm_l2();
    let residual = if a_norm > 0.0 {
        r.norm_l2() / a_norm
    } else {
        r.norm_l2()
    };
    if exceeds(residual, EIGEN_RESIDUAL_TOL) {
        return Err(numerical(format!(
            "relative residual ||A V - V Lambda|| / ||A|| = {residual:.3e} > {EIGEN_RESIDUAL_TOL:.0e}"
        )));
    }

    let identity = Mat::from_fn(n, n, |i, j| c64::new(if i == j { 1.0 } else { 0.0 }, 0.0));
    let inverse = lu_solve(v.as_ref(), identity.as_ref());
    let vvi = mul(v.as_ref(), inverse.as_ref());
    let inverse_error = (&vvi - &identity).norm_l2();
    let condition = v.norm_l2() * inverse.norm_l2();
    if !all_finite(inverse.as_ref())
        || exceeds(inverse_error, EIGEN_INVERSE_TOL)
        || exceeds(condition, EIGEN_CONDITION_MAX)
    {
        return Err(numerical(format!(
            "eigenvector matrix is (nearly) singular, A is (nearly) defective: \
             ||V V^-1 - I|| = {inverse_error:.3e} (limit {EIGEN_INVERSE_TOL:.0e}), \
             ||V|| ||V^-1|| = {condition:.3e} (limit {EIGEN_CONDITION_MAX:.0e})"
        )));
    }
    Ok(ComplexEigen {
        eigenvalues,
        vectors: v,
        inverse,
        residual,
        inverse_error,
        condition,
    })
}

/// Classifies each eigenvalue of `eig` as [`ModeKind::Real`], the representative
/// (`Im lambda > 0`) or the dropped partner (`Im lambda < 0`) of a conjugate pair.
///
/// An eigenvalue is real when `|Im lambda| <= tol |lambda|`. Partners must satisfy
/// `|lambda_p - conj(lambda_r)| <= tol |lambda_r|` and
/// `||v_p - conj(v_r)|| <= tol ||v_r||`; the output of [`complex_eigen`] meets both exactly.
///
/// Errors ([`ModelError::Numerical`]) when a complex eigenvalue has no conjugate partner (the
/// decomposition is not that of a real matrix).
pub fn pair_conjugates(eig: &ComplexEigen, tol: f64) -> Result<Vec<ModeKind>, ModelError> {
    let lambda = &eig.eigenvalues;
    let n = lambda.len();
    let is_real = |i: usize| lambda[i].im.abs() <= tol * lambda[i].norm();
    let mut kinds: Vec<Option<ModeKind>> = (0..n)
        .map(|i| {
            if is_real(i) {
                Some(ModeKind::Real)
            } else {
                None
            }
        })
        .collect();
    for r in 0..n {
        if kinds[r].is_some() || lambda[r].im < 0.0 {
            continue;
        }
        let target = lambda[r].conj();
        let vr = eig.vectors.col(r);
        let vr_norm = vr.norm_l2();
        let partner = (0..n)
            .filter(|&p| kinds[p].is_none() && lambda[p].im < 0.0)
            .filter(|&p| (lambda[p] - target).norm() <= tol * lambda[r].norm())
            .filter(|&p| {
                let vp = eig.vectors.col(p);
                let d: f64 = (0..vp.nrows())
                    .map(|i| (vp[i] - vr[i].conj()).norm_sqr())
                    .sum();
                d.sqrt() <= tol * vr_norm
            })
            .min_by(|&p, &q| {
                let dp = (lambda[p] - target).norm();
                let dq = (lambda[q] - target).norm();
                dp.total_cmp(&dq).then(p.cmp(&q))
            });
        match partner {
            Some(p) => {
                kinds[r] = Some(ModeKind::Representative { partner: p });
                kinds[p] = Some(ModeKind::Partner { representative: r });
            }
            None => {
                return Err(numerical(format!(
                    "eigenvalue {r} = {} has no conjugate partner within tol = {tol:.1e}",
                    lambda[r]
                )))
            }
        }
    }
    kinds
        .into_iter()
        .enumerate()
        .map(|(i, k)| {
            k.ok_or_else(|| {
                numerical(format!(
                    "eigenvalue {i} = {} (Im < 0) has no conjugate partner within tol = {tol:.1e}",
                    lambda[i]
                ))
            })
        })
        .collect()
}
