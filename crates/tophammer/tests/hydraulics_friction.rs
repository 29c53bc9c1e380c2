//! Friction (eq. 13 through LuGre) and the TR-BDF2 integrator, on systems with known answers.

#[path = "hydraulics_support.rs"]
mod support;

use support::{assert_close, bisect};
use tophammer::hydraulics::friction::{FrictionParams, LuGreFriction};
use tophammer::hydraulics::integrator::{OdeSystem, SolverParams, TrBdf2};

/// A mass `m` on the LuGre contact under an applied force `f(t)`: states [x, v, z].
struct Slider<F: Fn(f64) -> f64> {
    fr: LuGreFriction,
    m: f64,
    force: F,
}

impl<F: Fn(f64) -> f64> OdeSystem for Slider<F> {
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        let (dz, ff) = self.fr.rhs(y[1], y[2]);
        dy[0] = y[1];
        dy[1] = ((self.force)(t) - ff) / self.m;
        dy[2] = dz;
    }
}

fn solver() -> TrBdf2 {
    TrBdf2::new(&[1.0, 0.1, 1e-4], SolverParams::default(), "test").unwrap()
}

/// Integrates to each time in `ts`, returning the states there.
fn run<S: OdeSystem>(sys: &S, ts: &[f64]) -> Vec<[f64; 3]> {
    let mut s = solver();
    let (mut t, mut y, mut h) = (0.0, [0.0; 3], 1e-6);
    ts.iter()
        .map(|&te| {
            s.integrate(sys, &mut t, &mut y, &mut h, te).unwrap();
            y
        })
        .collect()
}

const M: f64 = 600.0;

#[test]
fn sticks_below_break_away_force_without_chatter() {
    let p = FrictionParams::default();
    let f_app = 0.8 * p.static_force_n;
    let ramp = 1.0;
    let sys = Slider {
        fr: LuGreFriction::new(p.clone()).unwrap(),
        m: M,
        // ramp over 1 s to 80 % of the break-away force, then hold
        force: move |t: f64| f_app * (t / ramp).min(1.0),
    };
    let ts: Vec<f64> = (1..=2500).map(|k| k as f64 * 1e-3).collect();
    let ys = run(&sys, &ts);
    // pre-sliding: quasi-statically dx = dz / (1 − σ0 z / g), so x = (F_S/σ0) ln(1/(1 − F/F_S))
    // = 0.40 mm at 80 % of F_S; 2x margin for the overshoot of the lightly damped pre-sliding
    // mode when the ramp stops
    let r = f_app / p.static_force_n;
    let x_max = 2.0 * p.static_force_n / p.bristle_stiffness_n_per_m * (1.0 / (1.0 - r)).ln();
    // pre-sliding velocity = ramp rate / softened stiffness σ0 (1 − F/F_S): 1 mm/s at the end
    // of the ramp; 2x margin for the overshoot when the ramp stops
    let v_max = 2.0 * (f_app / ramp) / (p.bristle_stiffness_n_per_m * (1.0 - r));
    let mut sign_changes = 0;
    for w in ys.windows(2) {
        if w[0][1] * w[1][1] < 0.0 && w[1][1].abs() > 1e-5 {
            sign_changes += 1;
        }
    }
    for (t, y) in ts.iter().zip(&ys) {
        assert!(
            y[0].abs() <= x_max,
            "stick: x at t = {t} s: measured {:e} m, bound {x_max:e} m",
            y[0]
        );
        assert!(
            y[1].abs() <= v_max,
            "stick: v at t = {t} s: measured {:e} m/s, bound {v_max:e}",
            y[1]
        );
        if *t > 1.3 {
            // 0.3 s into the hold the pre-sliding mode (20 Hz, ζ ≈ 0.3) has decayed by e^-11
            assert!(
                y[1].abs() <= 1e-6,
                "stick in hold: v at t = {t} s: measured {:e} m/s, bound 1e-6",
                y[1]
            );
        }
    }
    // no chatter: only the decaying ring of the pre-sliding mode when the ramp stops (a few
    // half periods above 10 um/s), and nothing in the hold (checked above)
    assert!(
        sign_changes <= 10,
        "velocity sign changes above 1e-5 m/s: measured {sign_changes}, expected at most 10"
    );
    let last = ys.last().unwrap();
    // no creep while the force is held: x at 2.5 s equals x at 1.5 s to 1 nm
    assert_close(
        "x(2.5 s) − x(1.5 s) in hold",
        last[0] - ys[1499][0],
        0.0,
        1e-9,
        0.0,
    );
    // after 1.5 s of hold the pre-sliding mode (ζ ≈ 0.3 at 20 Hz) has decayed completely
    assert_close("v at end of hold", last[1], 0.0, 1e-8, 0.0);
}

#[test]
fn slides_above_break_away_at_the_eq_13_velocity() {
    let p = FrictionParams::default();
    let fr = LuGreFriction::new(p.clone()).unwrap();
    for factor in [1.1, 1.5, 3.0] {
        let f_app = factor * p.static_force_n;
        let sys = Slider {
            fr: fr.clone(),
            m: M,
            force: move |_t: f64| f_app,
        };
        // steady state solves F_app = F_ss(v) on the rising branch
        let v_ss = bisect(
            3.0 * p.stribeck_velocity_m_per_s,
            f_app / p.viscous_coefficient_n_s_per_m,
            1e-12,
            |v| fr.steady_state(v) - f_app,
        );
        // linearised time constant m / σ2 = 0.3 s; 6 s is 20 time constants
        let y = run(&sys, &[6.0])[0];
        // solver rtol 1e-6 plus the e^-20 transient remainder
        assert_close(
            &format!("sliding speed at F = {factor} F_S"),
            y[1],
            v_ss,
            1e-7,
            1e-5,
        );
    }
}

#[test]
fn prescribed_velocity_gives_the_stribeck_curve_of_eq_13() {
    let p = FrictionParams::default();
    let fr = LuGreFriction::new(p.clone()).unwrap();
    struct Bristle(LuGreFriction, f64);
    impl OdeSystem for Bristle {
        fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
            dy[0] = self.0.rhs(self.1, y[0]).0;
        }
    }
    for vr in [-2.0, -0.3, 0.2, 0.5, 1.0, 2.0, 5.0, 30.0] {
        let v = vr * p.stribeck_velocity_m_per_s;
        let sys = Bristle(fr.clone(), v);
        let mut s = TrBdf2::new(&[1e-4], SolverParams::default(), "test").unwrap();
        let (mut t, mut y, mut h) = (0.0, [0.0], 1e-6);
        // relaxation length g/σ0 ≤ 0.25 mm; 1 s covers at least 8 lengths at |v| ≥ 2 mm/s... run
        // to 40 relaxation lengths
        let t_end = 40.0 * p.static_force_n / p.bristle_stiffness_n_per_m / v.abs();
        s.integrate(&sys, &mut t, &mut y, &mut h, t_end).unwrap();
        let (_, f) = fr.rhs(v, y[0]);
        let expect = fr.steady_state(v);
        // e^-40 transient remainder is nil; solver rtol 1e-6 on z
        assert_close(
            &format!("F at v = {v} m/s vs F_ss (eq. 13)"),
            f,
            expect,
            1e-3,
            1e-5,
        );
    }
    // and eq. (13) itself at a few points
    let e = (-1.0f64).exp();
    assert_close(
        "F_ss(v_s)",
        fr.steady_state(p.stribeck_velocity_m_per_s),
        p.coulomb_force_n
            + (p.static_force_n - p.coulomb_force_n) * e
            + p.viscous_coefficient_n_s_per_m * p.stribeck_velocity_m_per_s,
        0.0,
        1e-14,
    );
    assert_eq!(fr.steady_state(-0.3), -fr.steady_state(0.3), "F_ss is odd");
}

/// Prothero-Robinson: y' = λ (y − φ) + φ', exact y = φ = sin(t) + 2, λ = −1e6 (stiff).
struct Prothero;
impl OdeSystem for Prothero {
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = -1.0e6 * (y[0] - (t.sin() + 2.0)) + t.cos();
        // and a stiff linear pair with eigenvalues −1 and −1e5
        dy[1] = -y[1];
        dy[2] = -1.0e5 * (y[2] - y[1]) - y[1];
    }
}

#[test]
fn tr_bdf2_is_accurate_on_stiff_problems_with_closed_forms() {
    // no step cap: the steps are limited by accuracy alone
    let params = SolverParams {
        max_step_s: 1.0,
        ..Default::default()
    };
    let mut s = TrBdf2::new(&[1.0, 1.0, 1.0], params, "test").unwrap();
    let (mut t, mut y, mut h) = (0.0, [2.0, 1.0, 1.0], 1e-6);
    for k in 1..=20 {
        let te = 0.25 * k as f64;
        s.integrate(&Prothero, &mut t, &mut y, &mut h, te).unwrap();
        assert_eq!(t, te, "integrate ends exactly at t_end");
        // local tolerance 1e-6 (rtol) accumulates over a few hundred steps: 2e-5 global
        assert_close(
            &format!("Prothero-Robinson y({te})"),
            y[0],
            te.sin() + 2.0,
            2e-5,
            2e-5,
        );
        // exact: y1 = e^-t, y2 = e^-t (the slow manifold y2 = y1 is exact for this pair)
        assert_close(
            &format!("stiff pair y1({te})"),
            y[1],
            (-te).exp(),
            2e-5,
            2e-5,
        );
        assert_close(
            &format!("stiff pair y2({te})"),
            y[2],
            (-te).exp(),
            2e-5,
            2e-5,
        );
    }
    // L-stability: the steps are not bounded by 1/|λ| = 1 us; 5 s take far fewer than 5e6 steps
    assert!(
        s.stats.accepted < 20_000,
        "accepted steps: measured {}, expected < 20000",
        s.stats.accepted
    );
}
