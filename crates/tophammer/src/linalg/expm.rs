//! Matrix exponential (scaling and squaring with Padé approximants) and the exact zero-order-hold
//! discretisation built on it.

use faer::{Mat, MatRef};

use super::dense::{lu_solve, mul, norm_1};

/// theta_m of Higham (2005), Table 2.3: the largest 1-norm of `A` for which the \[m/m\] Padé
/// approximant r_m(A) has relative backward error at most the unit roundoff 2^-53.
const THETA: [(usize, f64); 5] = [
    (3, 1.495585217958292e-2),
    (5, 2.53939833006323e-1),
    (7, 9.504178996162932e-1),
    (9, 2.097847961257068e0),
    (13, 5.371920351148152e0),
];

/// Coefficients b_0..b_m of the \[m/m\] Padé numerator p_m(x) = sum b_j x^j (Higham 2005, eq. 2.5
/// scaled to integers; the denominator is q_m(x) = p_m(-x)).
fn pade_coefficients(m: usize) -> &'static [f64] {
    match m {
        3 => &[120.0, 60.0, 12.0, 1.0],
        5 => &[30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0],
        7 => &[
            17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0,
        ],
        9 => &[
            17643225600.0,
            8821612800.0,
            2075673600.0,
            302702400.0,
            30270240.0,
            2162160.0,
            110880.0,
            3960.0,
            90.0,
            1.0,
        ],
        13 => &[
            64764752532480000.0,
            32382376266240000.0,
            7771770303897600.0,
            1187353796428800.0,
            129060195264000.0,
            10559470521600.0,
            670442572800.0,
            33522128640.0,
            1323241920.0,
            40840800.0,
            960960.0,
            16380.0,
            182.0,
            1.0,
        ],
        _ => unreachable!("Padé degree {m} is not one of 3, 5, 7, 9, 13"),
    }
}

/// `diag * I + sum_k c_k X_k` for square matrices of dimension `n`.
fn combine(n: usize, diag: f64, terms: &[(f64, &Mat<f64>)]) -> Mat<f64> {
    Mat::from_fn(n, n, |i, j| {
        let mut v = if i == j { diag } else { 0.0 };
        for (c, x) in terms {
            v += c * x[(i, j)];
        }
        v
    })
}

/// r_m(A) = q_m(A)^-1 p_m(A) with p_m(A) = V + U, q_m(A) = V - U, U odd and V even in A.
fn pade(a: MatRef<f64>, m: usize) -> Mat<f64> {
    let n = a.nrows();
    let b = pade_coefficients(m);
    let a2 = mul(a, a.as_ref());
    let (u_inner, v) = if m == 13 {
        // Higham (2005), eq. (2.7)/(2.8): 6 products in all for degree 13.
        let a4 = mul(a2.as_ref(), a2.as_ref());
        let a6 = mul(a4.as_ref(), a2.as_ref());
        let u_hi = combine(n, 0.0, &[(b[13], &a6), (b[11], &a4), (b[9], &a2)]);
        let u_lo = combine(n, b[1], &[(b[7], &a6), (b[5], &a4), (b[3], &a2)]);
        let v_hi = combine(n, 0.0, &[(b[12], &a6), (b[10], &a4), (b[8], &a2)]);
        let v_lo = combine(n, b[0], &[(b[6], &a6), (b[4], &a4), (b[2], &a2)]);
        let u_inner = &mul(a6.as_ref(), u_hi.as_ref()) + &u_lo;
        let v = &mul(a6.as_ref(), v_hi.as_ref()) + &v_lo;
        (u_inner, v)
    } else {
        // Even powers A^2, A^4, ..., A^(m-1).
        let mut powers = vec![a2];
        while 2 * powers.len() < m - 1 {
            let next = mul(powers[powers.len() - 1].as_ref(), powers[0].as_ref());
            powers.push(next);
        }
        let u_terms: Vec<(f64, &Mat<f64>)> = powers
            .iter()
            .enumerate()
            .map(|(k, p)| (b[2 * k + 3], p))
            .collect();
        let v_terms: Vec<(f64, &Mat<f64>)> = powers
            .iter()
            .enumerate()
            .map(|(k, p)| (b[2 * k + 2], p))
            .collect();
        (combine(n, b[1], &u_terms), combine(n, b[0], &v_terms))
    };
    let u = mul(a, u_inner.as_ref());
    let num = &v + &u;
    let den = &v - &u;
    lu_solve(den.as_ref(), num.as_ref())
}

/// Matrix exponential `exp(A)` of a square real matrix.
///
/// Scaling and squaring with Padé approximants, Higham (2005), Algorithm 2.3: the lowest degree
/// m in {3, 5, 7, 9} whose threshold theta_m bounds `||A||_1` is used directly; otherwise
/// `A / 2^s` with `s = max(0, ceil(log2(||A||_1 / theta_13)))` goes through the degree-13
/// approximant and the result is squared `s` times. All products are single-threaded.
///
/// The backward error is at the unit roundoff relative to `||A||_1`. The forward error of the
/// entries that are small compared with `||A||_1` can be much larger when `A` is badly scaled:
/// prescale the state (a diagonal similarity) so that the blocks of `A` are of similar size.
///
/// A non-finite entry gives a matrix of NaN. Panics if `a` is not square (a programmer error).
pub fn expm(a: MatRef<f64>) -> Mat<f64> {
    let n = a.nrows();
    assert_eq!(
        a.ncols(),
        n,
        "expm: matrix must be square, got {n}x{}",
        a.ncols()
    );
    let norm = norm_1(a);
    if !norm.is_finite() {
        return Mat::from_fn(n, n, |_, _| f64::NAN);
    }
    for &(m, theta) in &THETA[..4] {
        if norm <= theta {
            return pade(a, m);
        }
    }
    let theta_13 = THETA[4].1;
    // ceil(log2(x)) for x > 1 is at most 1025 for finite f64, so `s` fits in i32.
    let s = (norm / theta_13).log2().ceil().max(0.0) as i32;
    // 2^-s is exact (a power of two, s <= 1075), so the scaling adds no rounding error.
    let scale = 0.5f64.powi(s);
    let scaled = Mat::from_fn(n, n, |i, j| a[(i, j)] * scale);
    let mut r = pade(scaled.as_ref(), 13);
    for _ in 0..s {
        r = mul(r.as_ref(), r.as_ref());
    }
    r
}

/// Exact zero-order-hold discretisation of `x' = A x + B u` over a step `dt`:
/// `Phi = exp(A dt)` and `Gamma = (int_0^dt exp(A s) ds) B`, from one exponential of the
/// augmented matrix (Van Loan 1978)
///
/// ```text
///     exp( [ A  B ] dt )  =  [ Phi  Gamma ]
///          [ 0  0 ]          [ 0    I     ]
/// ```
///
/// so `A` may be singular (rigid-body modes); `A^-1` is never formed.
///
/// Panics if the shapes do not agree (`A` square n x n, `B` n x m) or if `dt` is not finite
/// (programmer errors: the step is validated where it is configured).
pub fn zoh_discretize(a: MatRef<f64>, b: MatRef<f64>, dt: f64) -> (Mat<f64>, Mat<f64>) {
    let n = a.nrows();
    assert_eq!(
        a.ncols(),
        n,
        "zoh_discretize: A must be square, got {n}x{}",
        a.ncols()
    );
    assert_eq!(
        b.nrows(),
        n,
        "zoh_discretize: B has {} rows, A has {n}",
        b.nrows()
    );
    assert!(dt.is_finite(), "zoh_discretize: dt = {dt} is not finite");
    let m = b.ncols();
    let aug = Mat::from_fn(n + m, n + m, |i, j| match (i < n, j < n) {
        (true, true) => a[(i, j)] * dt,
        (true, false) => b[(i, j - n)] * dt,
        _ => 0.0,
    });
    let e = expm(aug.as_ref());
    let phi = e.as_ref().submatrix(0, 0, n, n).to_owned();
    let gamma = e.as_ref().submatrix(0, n, n, m).to_owned();
    (phi, gamma)
}
