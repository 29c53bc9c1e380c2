//! `phi1(x) = (e^x - 1) / x` against its Taylor series summed in double-double arithmetic
//! (about 32 significant digits), and at points with exact values.

use faer::c64;
use tophammer::linalg::phi1;

/// A double-double number hi + lo with |lo| <= ulp(hi) / 2 (Dekker 1971, Knuth TAOCP 4.2.2).
#[derive(Clone, Copy)]
struct Dd(f64, f64);

fn two_sum(a: f64, b: f64) -> Dd {
    let s = a + b;
    let bb = s - a;
    Dd(s, (a - (s - bb)) + (b - bb))
}

impl Dd {
    fn add(self, o: Dd) -> Dd {
        let s = two_sum(self.0, o.0);
        let lo = s.1 + self.1 + o.1;
        two_sum(s.0, lo)
    }
    fn neg(self) -> Dd {
        Dd(-self.0, -self.1)
    }
    fn mul(self, o: Dd) -> Dd {
        let p = self.0 * o.0;
        let e = self.0.mul_add(o.0, -p);
        two_sum(p, e + self.0 * o.1 + self.1 * o.0)
    }
    fn div_f64(self, d: f64) -> Dd {
        let q = self.0 / d;
        // remainder self - q d, exactly via fma
        let r = Dd(self.0, self.1).add(Dd(-q * d, -q.mul_add(d, -(q * d))));
        two_sum(q, r.0 / d)
    }
}

/// phi_1(x) = sum_{k >= 0} x^k / (k + 1)! in complex double-double, for |x| <= 30.
fn phi1_reference(x: c64) -> c64 {
    let (xr, xi) = (Dd(x.re, 0.0), Dd(x.im, 0.0));
    let (mut tr, mut ti) = (Dd(1.0, 0.0), Dd(0.0, 0.0)); // term x^k / (k+1)!
    let (mut sr, mut si) = (tr, ti);
    for k in 1..400 {
        let nr = tr.mul(xr).add(ti.mul(xi).neg());
        let ni = tr.mul(xi).add(ti.mul(xr));
        tr = nr.div_f64((k + 1) as f64);
        ti = ni.div_f64((k + 1) as f64);
        sr = sr.add(tr);
        si = si.add(ti);
        if tr.0.abs() + ti.0.abs() < 1e-40 * (sr.0.abs() + si.0.abs()) {
            break;
        }
    }
    c64::new(sr.0 + sr.1, si.0 + si.1)
}

#[test]
fn phi1_matches_a_double_double_series() {
    // Moduli from 1e-12 to 25 (across the 1e-3 switch between series and expm1 form), in 16
    // directions including the real and imaginary axes.
    let mut r = 1e-12;
    while r < 25.0 {
        for k in 0..16 {
            let angle = k as f64 * std::f64::consts::PI / 8.0;
            let x = c64::new(r * angle.cos(), r * angle.sin());
            let x = if k % 4 == 0 { c64::new(x.re, 0.0) } else { x };
            let x = if k % 4 == 2 { c64::new(0.0, x.im) } else { x };
            let got = phi1(x);
            let want = phi1_reference(x);
            let err = (got - want).norm();
            // Combined tolerance: 4 eps relative to |phi_1| plus 4 eps absolute (phi_1 has zeros at
            // 2 pi i k; near them the relative error of e^x - 1 is not meaningful). The
            // reference series is good to ~1e-20 for |x| <= 25 even with cancellation
            // (e^25 ~ 7e10 against 32 digits).
            // Measured worst: 1.3 eps. A naive (exp(x) - 1) / x fails it by 1e4 at |x| = 1e-12.
            let tol = 4.0 * f64::EPSILON * (want.norm() + 1.0);
            assert!(
                err <= tol,
                "phi1({x}): measured {got}, expected {want}, |error| {err:.3e} > tol {tol:.3e} \
                 (4 eps (|phi1| + 1))"
            );
        }
        r *= 1.37;
    }
}

#[test]
fn phi1_exact_values() {
    assert_eq!(
        phi1(c64::new(0.0, 0.0)),
        c64::new(1.0, 0.0),
        "phi1(0) must be exactly 1"
    );
    // e^(2 pi i) = 1, so phi1(2 pi i) = 0: absolute error ~ u.
    let z = phi1(c64::new(0.0, 2.0 * std::f64::consts::PI));
    assert!(
        z.norm() <= 4.0 * f64::EPSILON,
        "phi1(2 pi i) = {z}, expected 0 within 4 eps"
    );
    // Large negative real part: e^x underflows, phi1(x) = -1 / x.
    let x = c64::new(-1000.0, 3.0);
    let want = -(c64::new(1.0, 0.0) / x);
    let got = phi1(x);
    let tol = 4.0 * f64::EPSILON * want.norm();
    assert!(
        (got - want).norm() <= tol,
        "phi1({x}) = {got}, expected {want} within {tol:.3e}"
    );
    // Tiny and subnormal arguments: phi1 -> 1 + x/2 without overflow in the division.
    for x in [
        c64::new(1e-300, -1e-300),
        c64::new(5e-324, 0.0),
        c64::new(0.0, -1e-200),
    ] {
        let got = phi1(x);
        assert!(
            (got - c64::new(1.0, 0.0)).norm() <= f64::EPSILON,
            "phi1({x}) = {got}, expected 1 within eps"
        );
    }
    // Real input gives a real result equal to expm1(x) / x.
    for &a in &[-30.0, -1.0, 0.3, 5.0] {
        let got = phi1(c64::new(a, 0.0));
        assert_eq!(got.im, 0.0, "phi1({a}) must be real");
        let want: f64 = a.exp_m1() / a;
        assert!(
            (got.re - want).abs() <= 2.0 * f64::EPSILON * want.abs(),
            "phi1({a}) = {}, expected {want} within 2 eps relative",
            got.re
        );
    }
}
