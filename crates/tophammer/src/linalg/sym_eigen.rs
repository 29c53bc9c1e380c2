//! Generalized symmetric-definite eigenproblem `K phi = w^2 M phi` (eq. 27).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{cholesky_in_place, cholesky_in_place_scratch};
use faer::linalg::evd::{self, ComputeEigenvectors, SelfAdjointEvdParams};
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::{Mat, MatRef, Par, Spec};

use super::dense::{all_finite, exceeds, mul};
use crate::error::ModelError;

/// Largest accepted relative residual `||K Phi - M Phi W^2||_F / (||K||_F ||Phi||_F)` and
/// M-orthogonality error `||Phi^T M Phi - I||_F`. The QR path reaches 1e-15 on the chain test
/// matrices (n = 300); the divide-and-conquer failure this guards against shows 3e-4.
pub const SYM_EIGEN_TOL: f64 = 1e-9;

/// Largest accepted asymmetry `max |X_ij - X_ji| / max |X_ij|` of `K` and `M`: assembled
/// matrices are symmetric to rounding, a larger figure is an assembly error.
pub const SYMMETRY_TOL: f64 = 1e-12;

/// The modes of `K phi = w^2 M phi`.
#[derive(Clone, Debug)]
pub struct SymEigen {
    /// w^2: eigenvalues in ascending order \[units of K / units of M, rad^2/s^2 for FE matrices\].
    /// Rigid-body modes give values near zero, possibly slightly negative (rounding).
    pub eigenvalues: Vec<f64>,
    /// Phi: mode shapes as columns, in the order of `eigenvalues`, M-orthonormal
    /// (`Phi^T M Phi = I`, so `Phi^T K Phi = W^2`).
    pub vectors: Mat<f64>,
    /// `||K Phi - M Phi W^2||_F / (||K||_F ||Phi||_F)` measured on the result \[-\].
    pub residual: f64,
    /// `||Phi^T M Phi - I||_F` measured on the result \[-\].
    pub orthogonality_error: f64,
}

fn numerical(detail: String) -> ModelError {
    ModelError::Numerical {
        what: "generalized symmetric eigendecomposition".to_string(),
        detail,
    }
}

/// `max |X_ij - X_ji| / max |X_ij|` (0 for the zero matrix).
fn asymmetry(x: MatRef<f64>) -> f64 {
    let n = x.nrows();
    let mut diff: f64 = 0.0;
    let mut size: f64 = 0.0;
    for j in 0..n {
        for i in 0..n {
            diff = diff.max((x[(i, j)] - x[(j, i)]).abs());
            size = size.max(x[(i, j)].abs());
        }
    }
    if size > 0.0 {
        diff / size
    } else {
        0.0
    }
}

/// Solves `K phi = w^2 M phi` for symmetric positive semi-definite `K` and symmetric positive
/// definite `M`.
///
/// Cholesky `M = L L^T`, symmetric eigendecomposition `C = L^-1 K L^-T = U W^2 U^T` by faer's
/// tridiagonal QR algorithm (the divide-and-conquer path is disabled: it returns wrong vectors on
/// the block structure of the drill-string matrices for n >= 128), then `Phi = L^-T U`.
///
/// Errors ([`ModelError::Numerical`]): a non-finite entry; `K` or `M` not symmetric (see
/// [`SYMMETRY_TOL`]); `M` not positive definite; `K` clearly indefinite (an eigenvalue below
/// `-SYM_EIGEN_TOL * max |w^2|`); no convergence; residual or M-orthogonality above
/// [`SYM_EIGEN_TOL`]. Panics if the shapes differ (a programmer error).
pub fn generalized_symmetric_eigen(k: MatRef<f64>, m: MatRef<f64>) -> Result<SymEigen, ModelError> {
    let n = k.nrows();
    assert!(
        k.ncols() == n && m.nrows() == n && m.ncols() == n,
        "generalized_symmetric_eigen: K is {}x{}, M is {}x{}; both must be n x n",
        k.nrows(),
        k.ncols(),
        m.nrows(),
        m.ncols()
    );
    if !all_finite(k) || !all_finite(m) {
        return Err(numerical("K or M has a non-finite entry".to_string()));
    }
    for (name, x) in [("K", k), ("M", m)] {
        let a = asymmetry(x);
        if a > SYMMETRY_TOL {
            return Err(numerical(format!(
                "{name} is not symmetric: max |X_ij - X_ji| / max |X_ij| = {a:.3e} > {SYMMETRY_TOL:.0e}"
            )));
        }
    }
    if n == 0 {
        return Ok(SymEigen {
            eigenvalues: Vec::new(),
            vectors: Mat::zeros(0, 0),
            residual: 0.0,
            orthogonality_error: 0.0,
        });
    }

    // M = L L^T (only the lower triangle of `l` is meaningful afterwards).
    let mut l = m.to_owned();
    {
        let mut buf = MemBuffer::new(cholesky_in_place_scratch::<f64>(
            n,
            Par::Seq,
            Default::default(),
        ));
        cholesky_in_place(
            l.as_mut(),
            Default::default(),
            Par::Seq,
            MemStack::new(&mut buf),
            Default::default(),
        )
        .map_err(|e| numerical(format!("M is not positive definite (Cholesky: {e})")))?;
    }
    let l_lower = Mat::from_fn(n, n, |i, j| if i >= j { l[(i, j)] } else { 0.0 });

    // C = L^-1 K L^-T = L^-1 (L^-1 K)^T, using K = K^T; symmetrised against rounding.
    let mut x = k.to_owned();
    solve_lower_triangular_in_place(l_lower.as_ref(), x.as_mut(), Par::Seq);
    let mut c = x.transpose().to_owned();
    solve_lower_triangular_in_place(l_lower.as_ref(), c.as_mut(), Par::Seq);
    let c = Mat::from_fn(n, n, |i, j| 0.5 * (c[(i, j)] + c[(j, i)]));

    // C = U S U^T with the QR path forced.
    let params: Spec<SelfAdjointEvdParams, f64> = Spec::new(SelfAdjointEvdParams {
        recursion_threshold: usize::MAX,
        ..faer::auto!(f64)
    });
    let mut s = faer::diag::Diag::<f64>::zeros(n);
    let mut u = Mat::<f64>::zeros(n, n);
    {
        let mut buf = MemBuffer::new(evd::self_adjoint_evd_scratch::<f64>(
            n,
            ComputeEigenvectors::Yes,
            Par::Seq,
            params,
        ));
        evd::self_adjoint_evd(
            c.as_ref(),
            s.as_mut(),
            Some(u.as_mut()),
            Par::Seq,
            MemStack::new(&mut buf),
            params,
        )
        .map_err(|e| numerical(format!("symmetric eigensolver did not converge ({e:?})")))?;
    }
    let eigenvalues: Vec<f64> = (0..n).map(|i| s[i]).collect();

    // Phi = L^-T U.
    let mut phi = u;
    solve_upper_triangular_in_place(l_lower.transpose(), phi.as_mut(), Par::Seq);

    // Accuracy checks on the returned modes.
    let kp = mul(k, phi.as_ref());
    let mp = mul(m, phi.as_ref());
    let r = Mat::from_fn(n, n, |i, j| kp[(i, j)] - mp[(i, j)] * eigenvalues[j]);
    let scale = k.norm_l2() * phi.norm_l2();
    let residual = if scale > 0.0 {
        r.norm_l2() / scale
    } else {
        r.norm_l2()
    };
    let ptmp = mul(phi.transpose(), mp.as_ref());
    let orth = Mat::from_fn(n, n, |i, j| ptmp[(i, j)] - if i == j { 1.0 } else { 0.0 });
    let orthogonality_error = orth.norm_l2();
    if exceeds(residual, SYM_EIGEN_TOL) {
        return Err(numerical(format!(
            "relative residual ||K Phi - M Phi W^2|| / (||K|| ||Phi||) = {residual:.3e} > {SYM_EIGEN_TOL:.0e}"
        )));
    }
    if exceeds(orthogonality_error, SYM_EIGEN_TOL) {
        return Err(numerical(format!(
            "M-orthogonality error ||Phi^T M Phi - I|| = {orthogonality_error:.3e} > {SYM_EIGEN_TOL:.0e}"
        )));
    }
    let largest = eigenvalues.iter().fold(0.0f64, |a, &v| a.max(v.abs()));
    if eigenvalues[0] < -SYM_EIGEN_TOL * largest {
        return Err(numerical(format!(
            "K is not positive semi-definite: smallest w^2 = {:.6e} against largest |w^2| = {largest:.6e}",
            eigenvalues[0]
        )));
    }
    Ok(SymEigen {
        eigenvalues,
        vectors: phi,
        residual,
        orthogonality_error,
    })
}
