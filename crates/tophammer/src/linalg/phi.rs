//! The phi-function phi_1(x) = (e^x - 1) / x of exponential integrators.

use faer::c64;

/// Below this modulus phi_1 is summed from its Taylor series: the truncation error
/// x^6 / 5040 is then below 2e-22 relative, far under the unit roundoff.
const SERIES_RADIUS: f64 = 1e-3;

/// Complex division by Smith's algorithm (no overflow or underflow of `|d|^2`).
fn div(n: c64, d: c64) -> c64 {
    if d.re.abs() >= d.im.abs() {
        let r = d.im / d.re;
        let t = 1.0 / (d.re + d.im * r);
        c64::new((n.re + n.im * r) * t, (n.im - n.re * r) * t)
    } else {
        let r = d.re / d.im;
        let t = 1.0 / (d.re * r + d.im);
        c64::new((n.re * r + n.im) * t, (n.im * r - n.re) * t)
    }
}

/// phi_1(x) = (e^x - 1) / x, with phi_1(0) = 1.
///
/// For `|x| < 1e-3` the Taylor series `1 + x/2 + x^2/6 + x^3/24 + x^4/120 + x^5/720` is used;
/// otherwise `e^x - 1` is formed without cancellation as
/// `(expm1(a) cos b - 2 sin^2(b/2)) + i e^a sin b` for `x = a + i b`, and divided by Smith's
/// algorithm. Measured error against a double-double evaluation: at most 1.3 eps (|phi_1| + 1)
/// (see `tests/linalg_expm.rs`). Real `x` gives a real result (`expm1(x) / x`).
pub fn phi1(x: c64) -> c64 {
    if x.norm() < SERIES_RADIUS {
        // Horner form of sum_{k=0}^{5} x^k / (k+1)!
        let mut acc = c64::new(1.0 / 720.0, 0.0);
        for c in [1.0 / 120.0, 1.0 / 24.0, 1.0 / 6.0, 0.5, 1.0] {
            acc = acc * x + c;
        }
        return acc;
    }
    let (a, b) = (x.re, x.im);
    if b == 0.0 {
        return c64::new(a.exp_m1() / a, 0.0);
    }
    let half_sin = (0.5 * b).sin();
    let num = c64::new(
        a.exp_m1() * b.cos() - 2.0 * half_sin * half_sin,
        a.exp() * b.sin(),
    );
    div(num, x)
}
