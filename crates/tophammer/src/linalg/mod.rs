//! Dense linear-algebra kernels of the drill-string model (paper section III, eqs. 22-28).
//!
//! These run when a model is built, not in the step loop. Everything is single-threaded
//! (`faer::Par::Seq`) and deterministic: the same input gives the same output bit for bit.
//!
//! # Theory
//!
//! ```text
//! Modes (eq. 27):     K phi = w^2 M phi,   Phi^T M Phi = I,   Phi^T K Phi = W^2
//! First-order form:   x' = A x + B u                                     (eqs. 22-24)
//! Exact ZOH (eq. 25): x[k+1] = Phi x[k] + Gamma u[k]
//!                     Phi   = e^(A dt)
//!                     Gamma = int_0^dt e^(A s) ds B     (= A^-1 (Phi - I) B, eq. 26,
//!                                                        only when A is invertible)
//! Modal form:         A = V Lambda V^-1,  z = V^-1 x
//!                     z[k+1] = e^(Lambda dt) z[k] + dt phi_1(Lambda dt) V^-1 B u[k]
//!                     phi_1(x) = (e^x - 1) / x
//! ```
//!
//! # Numerical form
//!
//! | function | algorithm | reference | accuracy measured in the tests |
//! |---|---|---|---|
//! | [`expm`] | scaling and squaring, Padé degree 3/5/7/9/13 chosen by the theta_m bounds | Higham, SIAM J. Matrix Anal. Appl. 26 (2005) 1179-1193, Alg. 2.3 | 4e-14 relative (Frobenius) against nalgebra `exp()` on random matrices up to 1-norm 40; a few u against rotation, nilpotent and diagonal closed forms; 200x200 in ~13 ms on a loaded 2-core machine (nalgebra: 32 ms) |
//! | [`zoh_discretize`] | one exponential of `[[A, B], [0, 0]] dt` | Van Loan, IEEE TAC 23 (1978) 395-404 | a few u on the double integrator (singular A); 3e-14 relative against `A^-1 (Phi - I) B`; 5e-15 of the static deflection over 3000 steps of a step response |
//! | [`generalized_symmetric_eigen`] | Cholesky `M = L L^T`, tridiagonal QR on `L^-1 K L^-T` (divide and conquer disabled), `Phi = L^-T U` | Golub & Van Loan, Matrix Computations, 4th ed., sec. 8.7 | residual 3e-17, M-orthogonality ~1e-14, eigenvalues within 20 u max w^2 of the chain closed form and of nalgebra, n = 300 (single and three interleaved chains); vectors within ~40 u max w^2 / gap |
//! | [`complex_eigen`] | real Hessenberg-Schur QR, eigenvectors from the Schur form, `V^-1` by LU | faer `linalg::evd::evd_real` | residual 2e-15; 200 diagonal steps (one state per conjugate pair) equal dense `expm` stepping to 5e-12 of the state on a 100-state system with full damping |
//! | [`phi1`] | Taylor series for `|x| < 1e-3`, expm1 form elsewhere | Higham, Functions of Matrices (2008), sec. 10.7.4 | <= 1.3 eps against a double-double series (tolerance 4 eps) |
//!
//! Each decomposition checks its own result (residual, orthogonality, inverse error) and returns
//! [`crate::ModelError::Numerical`] with the measured figure when it fails.
//!
//! Scaling: `expm` has backward error at the unit roundoff relative to `||A||_1`. For the
//! drill string, whose `A dt` mixes displacements and velocities with a 1-norm near 1e6, prescale
//! the state (`x = [u; v / w_s]`, `w_s` the largest kept frequency) before calling it.

mod complex_eigen;
mod dense;
mod expm;
mod phi;
mod sym_eigen;

pub use complex_eigen::{
    complex_eigen, pair_conjugates, ComplexEigen, ModeKind, EIGEN_CONDITION_MAX, EIGEN_INVERSE_TOL,
    EIGEN_RESIDUAL_TOL,
};
pub(crate) use dense::lu_solve;
pub use expm::{expm, zoh_discretize};
pub use phi::phi1;
pub use sym_eigen::{generalized_symmetric_eigen, SymEigen, SYMMETRY_TOL, SYM_EIGEN_TOL};
