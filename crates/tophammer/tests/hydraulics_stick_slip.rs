//! Stick-slip of the feed at drilling speeds (issue 22): the linearised stability of steady
//! sliding against the simulation, and both against the closed forms of the mass on the oil
//! column with a falling friction curve.
//!
//! Linearised about steady sliding at `v_0`, the piston is a mass on the oil column's spring
//! with the slope of the friction curve as its damping:
//!
//! ```text
//! m δẍ + (F_ss'(v_0) + c_h) δẋ + k_h δx = 0,   k_h = B_A A_A^2/V_A + B_B A_B^2/V_B
//! F_ss(v) = F_C + (F_S − F_C) e^(−(v/v_s)^2) + σ2 v   (eq. 13)
//! ```
//!
//! so steady sliding is unstable (the oscillation grows into stick-slip) while
//! `F_ss'(v_0) + c_h < 0`, at `ω ≈ √(k_h/m)`; `c_h`, the damping of the meter-out orifice and
//! the compensated inflow seen by the piston, is small. The full circuit's Jacobian gives the
//! same to the accuracy of that reduction; the simulation from a perturbed steady state grows
//! or decays as its eigenvalues say.

#[path = "hydraulics_support.rs"]
mod support;

use nalgebra::{DMatrix, DVector};
use support::{assert_close, bisect};
use tophammer::hydraulics::integrator::SolverParams;
use tophammer::hydraulics::valve::SpoolState;
use tophammer::hydraulics::*;
use tophammer::units::BAR;

const P_RS: f64 = 160.0 * BAR;
const X0: f64 = 0.5;

fn inputs(s: f64) -> FeedInputs {
    FeedInputs {
        valve_command: s,
        requested_supply_pressure_pa: P_RS,
        external_force_n: 0.0,
    }
}

/// The reduced unknowns: every state but the position (index 6), which drifts at `v`.
const FREE: [usize; 8] = [0, 1, 2, 3, 4, 5, 7, 8];

/// Steady sliding at spool `s`: all rates but ẋ zero, at `x = X0`, by Newton on the analytic
/// Jacobian from the state `guess`.
fn steady_sliding(c: &FeedCircuit, s: f64, guess: &[f64; 9]) -> [f64; 9] {
    let mut y = *guess;
    let (mut dy, mut jac) = ([0.0; 9], [0.0; 81]);
    let typical = [1e7, 1e6, 1e7, 1e7, 1e7, 1e7, 1.0, 0.1, 1e-4];
    for _ in 0..100 {
        c.model.eval(&y, s, &inputs(s), &mut dy);
        c.model.jacobian(&y, s, &inputs(s), &mut jac);
        let f = DVector::from_iterator(8, FREE.iter().map(|&i| dy[i]));
        let j = DMatrix::from_fn(8, 8, |r, k| jac[FREE[r] * 9 + FREE[k]]);
        let step = j
            .lu()
            .solve(&(-f))
            .expect("steady-sliding Jacobian is regular");
        let mut size: f64 = 0.0;
        for (k, &i) in FREE.iter().enumerate() {
            y[i] += step[k];
            size = size.max((step[k] / typical[i]).abs());
        }
        if size < 1e-13 {
            return y;
        }
    }
    panic!("Newton for steady sliding at spool {s} did not converge");
}

/// Steady sliding at spool 0.3 (above the critical speed, so stable): simulated from rest for
/// 3 s (the compensator/LS mode settles in about 2.5 s), then polished by Newton.
fn stable_start(c: &FeedCircuit) -> (f64, [f64; 9]) {
    let s = 0.3;
    let mut run = FeedCircuit::new(c.params.clone()).unwrap();
    let mut st = run.initial_state(0.0, X0);
    st.spool = SpoolState::at_rest(0.0, s);
    run.advance(&mut st, 3.0, &inputs(s)).unwrap();
    let mut y: [f64; 9] = st.y;
    y[6] = X0;
    (s, steady_sliding(c, s, &y))
}

/// Steady sliding at spool `s`, by continuation in steps of at most 0.01 from `(s0, y0)`.
fn continued(c: &FeedCircuit, (s0, y0): (f64, [f64; 9]), s: f64) -> [f64; 9] {
    let n = ((s - s0).abs() / 0.01).ceil().max(1.0) as usize;
    (1..=n).fold(y0, |y, k| {
        steady_sliding(c, s0 + (s - s0) * k as f64 / n as f64, &y)
    })
}

/// The oscillatory eigenvalue of the linearisation with the largest real part: `(σ, ω)`.
fn piston_mode(c: &FeedCircuit, s: f64, y: &[f64; 9]) -> (f64, f64) {
    let mut jac = [0.0; 81];
    c.model.jacobian(y, s, &inputs(s), &mut jac);
    let j = DMatrix::from_row_slice(9, 9, &jac);
    j.complex_eigenvalues()
        .iter()
        .filter(|l| l.im > 1.0)
        .map(|l| (l.re, l.im))
        .fold(
            (f64::NEG_INFINITY, 0.0),
            |a, b| if b.0 > a.0 { b } else { a },
        )
}

/// The oil column's stiffness `k_h` \[N/m\] at the state `y` (effective bulk moduli at the
/// chamber pressures).
fn oil_column_stiffness(c: &FeedCircuit, y: &[f64; 9]) -> f64 {
    let cyl = &c.model.cylinder;
    let b = c.params.cylinder.bulk_modulus_pa;
    let fluid = &c.model.chambers.fluid;
    let (va, vb) = cyl.volumes(y[6]);
    let (ba, bb) = (
        b * fluid.stiffness_ratio(y[4], b),
        b * fluid.stiffness_ratio(y[5], b),
    );
    ba * cyl.area_a().powi(2) / va + bb * cyl.area_b().powi(2) / vb
}

/// Simulates from `y0` at spool `s` with tight tolerances for `t_end` and returns the
/// samples of `v − v_0` every 0.1 ms.
fn perturbed_run(s: f64, y0: &[f64; 9], v0: f64, t_end: f64) -> Vec<f64> {
    let p = FeedCircuitParams {
        solver: SolverParams {
            relative_tolerance: 1e-9,
            absolute_tolerance_scale: 1e-9,
            ..SolverParams::default()
        },
        ..FeedCircuitParams::default()
    };
    let mut c = FeedCircuit::new(p).unwrap();
    let mut st = c.initial_state(0.0, X0);
    st.y = *y0;
    st.spool = SpoolState::at_rest(0.0, s);
    let dt = 1e-4;
    let n = (t_end / dt).round() as usize;
    (1..=n)
        .map(|k| {
            c.advance(&mut st, k as f64 * dt, &inputs(s)).unwrap();
            st.y[7] - v0
        })
        .collect()
}

/// Mean period \[s\] from the upward zero crossings (linearly interpolated) of samples every
/// `dt`, and the ratio of the last to the first half-cycle peak and the cycles between them.
fn period_and_growth(x: &[f64], dt: f64) -> (f64, f64, f64) {
    let ups: Vec<f64> = x
        .windows(2)
        .enumerate()
        .filter(|(_, w)| w[0] < 0.0 && w[1] >= 0.0)
        .map(|(k, w)| (k as f64 + w[0] / (w[0] - w[1])) * dt)
        .collect();
    assert!(
        ups.len() >= 4,
        "fewer than 4 cycles: {} crossings",
        ups.len()
    );
    let cycles = (ups.len() - 1) as f64;
    let period = (ups[ups.len() - 1] - ups[0]) / cycles;
    let peak = |t0: f64, t1: f64| {
        let (a, b) = ((t0 / dt) as usize, (t1 / dt) as usize);
        x[a..b].iter().fold(0.0f64, |m, v| m.max(*v))
    };
    let first = peak(ups[0], ups[1]);
    let last = peak(ups[ups.len() - 2], ups[ups.len() - 1]);
    (period, last / first, cycles - 1.0)
}

#[test]
fn steady_sliding_loses_stability_below_the_critical_speed_of_the_friction_slope() {
    let c = FeedCircuit::new(FeedCircuitParams::default()).unwrap();
    let fr = &c.model.cylinder.friction;
    // closed form: F_ss'(v) = 0 on the falling branch, i.e. σ2 = 2 (F_S − F_C) v/v_s^2 e^(−(v/v_s)^2)
    let fp = &fr.params;
    let slope = |v: f64| {
        let r = v / fp.stribeck_velocity_m_per_s;
        fp.viscous_coefficient_n_s_per_m
            - 2.0 * (fp.static_force_n - fp.coulomb_force_n) * r / fp.stribeck_velocity_m_per_s
                * (-r * r).exp()
    };
    let v_crit_closed = bisect(
        fp.stribeck_velocity_m_per_s,
        10.0 * fp.stribeck_velocity_m_per_s,
        1e-9,
        slope,
    );
    // the full circuit: the spool at which the piston mode's real part crosses zero
    let start = stable_start(&c);
    let growth = |s: f64| piston_mode(&c, s, &continued(&c, start, s)).0;
    let s_crit = bisect(0.05, 0.3, 1e-5, growth);
    let y_crit = continued(&c, start, s_crit);
    let v_crit = y_crit[7];
    // c_h > 0 moves the threshold slightly below the closed form: 5 % bounds it
    assert_close(
        "critical speed [m/s], circuit vs F_ss'(v) = 0",
        v_crit,
        v_crit_closed,
        0.0,
        0.05,
    );
    // at the threshold the mode is the piston on the oil column: ω = √(k_h/m), to the
    // coupling with the chambers' flows (3 %)
    let (_, omega) = piston_mode(&c, s_crit, &y_crit);
    let omega_closed =
        (oil_column_stiffness(&c, &y_crit) / c.params.cylinder.moving_mass_kg).sqrt();
    assert_close(
        "piston-mode frequency at the threshold [rad/s], eigenvalue vs √(k_h/m)",
        omega,
        omega_closed,
        0.0,
        0.03,
    );
    println!(
        "critical speed {:.2} mm/s (closed form {:.2}) at spool {s_crit:.4}, {:.2} Hz",
        v_crit * 1e3,
        v_crit_closed * 1e3,
        omega / std::f64::consts::TAU
    );
}

#[test]
fn perturbed_steady_sliding_grows_and_decays_at_the_linearised_rate_and_frequency() {
    let c = FeedCircuit::new(FeedCircuitParams::default()).unwrap();
    // below the critical speed (spool 0.1, about 18 mm/s) and above it (spool 0.3)
    let start = stable_start(&c);
    for s in [0.1, 0.3] {
        let y = continued(&c, start, s);
        let (sigma, omega) = piston_mode(&c, s, &y);
        let mut y0 = y;
        let dv = 1e-5;
        y0[7] += dv;
        let dt = 1e-4;
        let x = perturbed_run(s, &y0, y[7], 0.5);
        let (period, ratio, cycles) = period_and_growth(&x, dt);
        // frequency: the small oscillation (0.05 % of v_0 at first) is linear; 0.5 %
        // covers the growth's shift of the crossings and the 0.1 ms sampling; a decaying
        // oscillation shares its crossings with the compensator/LS mode (about 10 Hz) that the
        // same perturbation excites, which shifts them by up to 2 %
        let rtol = if sigma > 0.0 { 5e-3 } else { 2e-2 };
        assert_close(
            &format!("period at spool {s} [s], simulation vs 2π/Im λ"),
            period,
            std::f64::consts::TAU / omega,
            0.0,
            rtol,
        );
        // growth per cycle: e^(σ T); the first cycle carries the other modes' transients,
        // so 10 % of the exponent (and the sign) is the check
        let measured = ratio.ln() / (cycles * period);
        assert_close(
            &format!("growth rate at spool {s} [1/s], simulation vs Re λ"),
            measured,
            sigma,
            0.1 * sigma.abs(),
            0.0,
        );
        assert_eq!(
            measured > 0.0,
            s < 0.2,
            "spool {s}: growth {measured:e} 1/s, expected to grow only below the critical speed"
        );
    }
}
