//! Shared helpers of the hydraulics tests (included by `#[path]`; it has no tests of its own).
#![allow(dead_code)]

/// Asserts `|measured − expected| ≤ atol + rtol |expected|`, naming the quantity.
pub fn assert_close(quantity: &str, measured: f64, expected: f64, atol: f64, rtol: f64) {
    let tol = atol + rtol * expected.abs();
    assert!(
        (measured - expected).abs() <= tol && measured.is_finite(),
        "{quantity}: measured {measured:e}, expected {expected:e}, tolerance {tol:e} \
         (atol {atol:e} + rtol {rtol:e}), difference {:e}",
        measured - expected
    );
}

/// Bisection for a sign change of `f` on [a, b] to absolute width `tol`.
pub fn bisect(mut a: f64, mut b: f64, tol: f64, f: impl Fn(f64) -> f64) -> f64 {
    let mut fa = f(a);
    assert!(fa * f(b) <= 0.0, "bisect: no sign change on [{a}, {b}]");
    while b - a > tol {
        let m = 0.5 * (a + b);
        let fm = f(m);
        if (fm < 0.0) == (fa < 0.0) {
            a = m;
            fa = fm;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}
