//! Shared helpers of the percussion and rock tests (included by `#[path]`; no tests of its own).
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
