//! The feed and rotation circuits against hand calculations, the pump's linear dynamics, mass
//! conservation, end stops, exchange-interval accuracy and determinism.

#[path = "hydraulics_support.rs"]
mod support;

use nalgebra::{Matrix2, Vector2};
use support::{assert_close, bisect};
use tophammer::hydraulics::circuits::FeedModel;
use tophammer::hydraulics::friction::LuGreFriction;
use tophammer::hydraulics::integrator::{OdeSystem, SolverParams, TrBdf2};
use tophammer::hydraulics::*;
use tophammer::units::BAR;

fn feed_inputs(cmd: f64, p_rs: f64, f: f64) -> FeedInputs {
    FeedInputs {
        valve_command: cmd,
        requested_supply_pressure_pa: p_rs,
        external_force_n: f,
    }
}

/// Advances in exchange intervals `dt` to `t_end`, calling `each` after every interval.
fn advance_feed(
    c: &mut FeedCircuit,
    s: &mut FeedState,
    t_end: f64,
    dt: f64,
    inp: &FeedInputs,
    mut each: impl FnMut(&FeedCircuit, &FeedState),
) {
    let n = ((t_end - s.t) / dt).round() as usize;
    let t0 = s.t;
    for k in 1..=n {
        let te = if k == n { t_end } else { t0 + k as f64 * dt };
        c.advance(s, te, inp).unwrap();
        each(c, s);
    }
}

/// Pump and supply line alone with a constant demand `q`: states [p_S, w], eqs. (1)-(3).
struct PumpAlone {
    pump: tophammer::hydraulics::pump::Pump,
    p_rs: f64,
    q: f64,
}

impl OdeSystem for PumpAlone {
    fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
        let r = self.pump.rhs(y[0], y[1], self.p_rs, self.q, 0.0);
        dy[0] = r.dp_s;
        dy[1] = r.dw;
    }
}

#[test]
fn pump_settles_at_requested_pressure_with_the_dynamics_of_eq_2() {
    let pp = tophammer::hydraulics::pump::PumpParams::default();
    let pump = tophammer::hydraulics::pump::Pump::new(pp.clone()).unwrap();
    let nv = pp.speed_rad_per_s * pp.displacement_m3_per_rad;
    let g = nv * pp.angle_gain_per_pa;
    let kb = pp.bulk_modulus_pa / pp.supply_volume_m3;
    let r = pp.lead_time_constant_s / pp.lag_time_constant_s;
    let t2 = pp.lag_time_constant_s;
    // a 40 L/min demand keeps ε near 0.45, inside (0, 1): the loop is linear, x = [p_S, w]
    let q = 40.0 * tophammer::units::LPM;
    let (p_rs0, p_rs) = (150.0 * BAR, 160.0 * BAR);
    let a = Matrix2::new(
        -kb * (g * r + pp.leakage_m3_per_s_per_pa),
        kb * g * (1.0 - r),
        -1.0 / t2,
        -1.0 / t2,
    );
    let ss =
        |p_rs: f64| -a.try_inverse().unwrap() * Vector2::new(kb * (g * r * p_rs - q), p_rs / t2);
    let (x0, x_ss) = (ss(p_rs0), ss(p_rs));
    // steady state: p_S = p_RS − ε/K_P with ε = (Q + C_P p_S)/(n V_P) (the droop of eq. 2's gain)
    let eps = (q + pp.leakage_m3_per_s_per_pa * x_ss[0]) / nv;
    assert_close(
        "p_S steady vs p_RS − ε/K_P",
        x_ss[0],
        p_rs - eps / pp.angle_gain_per_pa,
        1e-3,
        1e-12,
    );
    let sys = PumpAlone { pump, p_rs, q };
    let mut solver = TrBdf2::new(&[1e7, 1e6], SolverParams::default(), "test").unwrap();
    let (mut t, mut y, mut h) = (0.0, [x0[0], x0[1]], 1e-6);
    let mut worst: f64 = 0.0;
    for k in 1..=300 {
        let te = k as f64 * 1e-3;
        solver.integrate(&sys, &mut t, &mut y, &mut h, te).unwrap();
        let angle = sys.pump.angle(y[0], y[1], p_rs);
        assert!(
            angle > 0.0 && angle < 1.0,
            "ε = {angle} left (0, 1) at t = {te}: comparison invalid"
        );
        let x = x_ss + (a * te).exp() * (x0 - x_ss);
        worst = worst.max((y[0] - x[0]).abs());
        // the step is 10 bar; solver rtol 1e-6 of 1.5e7 Pa per step, accumulated over the
        // transient's steps: 200 Pa (2 mbar)
        assert_close(
            &format!("p_S({te:.3} s) vs matrix exponential"),
            y[0],
            x[0],
            200.0,
            0.0,
        );
    }
    eprintln!("pump step: worst |p_S − exact| = {worst:.3e} Pa");
    assert_close("p_S settled after 0.3 s", y[0], x_ss[0], 200.0, 0.0);
}

#[test]
fn relief_valve_caps_the_supply_pressure() {
    let p = FeedCircuitParams::default();
    let mut c = FeedCircuit::new(p.clone()).unwrap();
    let mut s = c.initial_state(0.0, 0.5);
    let p_rs = 320.0 * BAR;
    let inp = feed_inputs(0.0, p_rs, 0.0);
    advance_feed(&mut c, &mut s, 1.0, 1e-3, &inp, |_, _| {});
    let pump = tophammer::hydraulics::pump::Pump::new(p.pump.clone()).unwrap();
    // steady: pump flow at ε = min(1, K_P (p_RS − p)) equals the relief flow
    let p_ss = bisect(250.0 * BAR, 300.0 * BAR, 1e-3, |ps| {
        let eps = (p.pump.angle_gain_per_pa * (p_rs - ps)).clamp(0.0, 1.0);
        pump.flow(eps, ps) - pump.relief_flow(ps, 0.0)
    });
    let o = c.outputs(&s, &inp);
    // relief flow equals pump flow to solver tolerance; 1e-4 bar covers rtol 1e-6 of 270 bar
    assert_close(
        "p_S capped by the relief valve",
        o.section.p_s,
        p_ss,
        10.0,
        1e-6,
    );
    assert!(
        o.section.p_s < p.pump.relief.full_opening_pressure_pa,
        "p_S above full opening: {:e}",
        o.section.p_s
    );
    assert!(
        o.section.q_relief > 0.0,
        "relief closed at {:e} Pa",
        o.section.p_s
    );
}

/// Hand calculation of the feed circuit's steady extension with PRV closed: LS = p_A.
struct FeedSteady {
    v: f64,
    p_s: f64,
    p_c: f64,
    p_a: f64,
    p_b: f64,
}

fn feed_hand_calc(p: &FeedCircuitParams, u: f64, p_rs: f64, f_ext: f64) -> FeedSteady {
    let q = std::f64::consts::FRAC_PI_4;
    let aa = q * p.cylinder.bore_diameter_m.powi(2);
    let ab = q * (p.cylinder.bore_diameter_m.powi(2) - p.cylinder.rod_diameter_m.powi(2));
    let k = |o: &tophammer::hydraulics::orifice::OrificeParams| {
        o.nominal_flow_m3_per_s / o.nominal_pressure_drop_pa.sqrt()
    };
    let (k_pa, k_bt, k_c) = (
        k(&p.valve.p_to_a.orifice),
        k(&p.valve.b_to_t.orifice),
        k(&p.compensator.orifice),
    );
    let fr = LuGreFriction::new(p.cylinder.friction.clone()).unwrap();
    let pp = &p.pump;
    let nv = pp.speed_rad_per_s * pp.displacement_m3_per_rad;
    let (p0, kc) = (
        p.compensator.spring_preload_pa,
        p.compensator.spring_stiffness_pa,
    );
    let state = |v: f64| {
        let qa = aa * v;
        let p_b = (ab * v / (k_bt * u)).powi(2);
        let p_a = (f_ext + fr.steady_state(v) + p_b * ab) / aa;
        let dp = (qa / (k_pa * u)).powi(2);
        let p_c = p_a + dp;
        let u_c = (1.0 - (dp - p0) / kc).clamp(0.0, 1.0);
        let p_s = (p_rs - qa / (nv * pp.angle_gain_per_pa))
            / (1.0 + pp.leakage_m3_per_s_per_pa / (nv * pp.angle_gain_per_pa));
        (
            FeedSteady {
                v,
                p_s,
                p_c,
                p_a,
                p_b,
            },
            k_c * u_c * (p_s - p_c).max(0.0).sqrt() - qa,
        )
    };
    let v = bisect(1e-3, 0.5, 1e-12, |v| state(v).1);
    state(v).0
}

#[test]
fn feed_circuit_step_settles_at_the_hand_calculated_steady_state() {
    let p = FeedCircuitParams::default();
    let mut c = FeedCircuit::new(p.clone()).unwrap();
    let mut s = c.initial_state(0.0, 0.2);
    let (u, p_rs, f) = (0.5, 160.0 * BAR, 10.0e3);
    advance_feed(
        &mut c,
        &mut s,
        0.1,
        1e-3,
        &feed_inputs(0.0, p_rs, f),
        |_, _| {},
    );
    let inp = feed_inputs(u, p_rs, f);
    advance_feed(&mut c, &mut s, 4.0, 1e-3, &inp, |_, _| {});
    let o = c.outputs(&s, &inp);
    let h = feed_hand_calc(&p, u, p_rs, f);
    // the lightly damped 10 Hz compensator/LS mode has decayed to about 1e-5 by 4 s; the
    // hand calculation is exact (bisection to 1e-12); 2e-4 relative covers the remainder
    assert_close("feed v", o.velocity, h.v, 1e-7, 2e-4);
    assert_close("feed p_A", o.section.p_a, h.p_a, 1e3, 2e-4);
    assert_close("feed p_B", o.section.p_b, h.p_b, 1e3, 2e-4);
    assert_close("feed p_C", o.section.p_c, h.p_c, 1e3, 2e-4);
    assert_close("feed p_S", o.section.p_s, h.p_s, 1e3, 2e-4);
    // steady extension speed is the A-side flow over the piston area (dp_A/dt = 0)
    let aa = std::f64::consts::FRAC_PI_4 * p.cylinder.bore_diameter_m.powi(2);
    assert_close(
        "feed v vs Q_A/A_A",
        o.velocity,
        o.section.q_a / aa,
        1e-7,
        2e-4,
    );
    assert!(o.section.q_prv == 0.0, "PRV must be closed in this case");
}

#[test]
fn rotation_circuit_step_settles_at_the_hand_calculated_steady_state() {
    let p = RotationCircuitParams::default();
    let mut c = RotationCircuit::new(p.clone()).unwrap();
    let mut s = c.initial_state(0.0);
    let (u, p_rs, tl) = (0.5, 190.0 * BAR, 200.0);
    let inp = RotationInputs {
        valve_command: u,
        requested_supply_pressure_pa: p_rs,
        load_torque_nm: tl,
    };
    for k in 1..=3000 {
        c.advance(&mut s, k as f64 * 1e-3, &inp).unwrap();
    }
    let o = c.outputs(&s, &inp);
    let m = &p.motor;
    let k = |o: &tophammer::hydraulics::orifice::OrificeParams| {
        o.nominal_flow_m3_per_s / o.nominal_pressure_drop_pa.sqrt()
    };
    let (k_pa, k_bt, k_c) = (
        k(&p.valve.p_to_a.orifice),
        k(&p.valve.b_to_t.orifice),
        k(&p.compensator.orifice),
    );
    let pp = &p.pump;
    let nv = pp.speed_rad_per_s * pp.displacement_m3_per_rad;
    let (p0, kc) = (
        p.compensator.spring_preload_pa,
        p.compensator.spring_stiffness_pa,
    );
    let calc = |w: f64| {
        let dpm = (tl + m.viscous_friction_n_m_s_per_rad * w) / m.displacement_m3_per_rad;
        let qm = m.displacement_m3_per_rad * w + m.leakage_m3_per_s_per_pa * dpm;
        let p_b = (qm / (k_bt * u)).powi(2);
        let p_a = p_b + dpm;
        let dp = (qm / (k_pa * u)).powi(2);
        let p_c = p_a + dp;
        let u_c = (1.0 - (dp - p0) / kc).clamp(0.0, 1.0);
        let p_s = (p_rs - qm / (nv * pp.angle_gain_per_pa))
            / (1.0 + pp.leakage_m3_per_s_per_pa / (nv * pp.angle_gain_per_pa));
        (
            [w, p_a, p_b, p_c, p_s],
            k_c * u_c * (p_s - p_c).max(0.0).sqrt() - qm,
        )
    };
    let w = bisect(0.1, 50.0, 1e-12, |w| calc(w).1);
    let h = calc(w).0;
    // 3 s is over 30 time constants of the slowest (speed) mode; 1e-4 relative
    assert_close("rotation speed", o.speed, h[0], 1e-6, 1e-4);
    assert_close("rotation p_A", o.section.p_a, h[1], 1e3, 1e-4);
    assert_close("rotation p_B", o.section.p_b, h[2], 1e3, 1e-4);
    assert_close("rotation p_C", o.section.p_c, h[3], 1e3, 1e-4);
    assert_close("rotation p_S", o.section.p_s, h[4], 1e3, 1e-4);
    // motor laws at the simulated operating point, eqs. (9)-(10)
    let dp = o.section.p_a - o.section.p_b;
    assert_close(
        "n_M = (Q_A − C_M Δp)/V_M",
        o.speed,
        (o.section.q_a - m.leakage_m3_per_s_per_pa * dp) / m.displacement_m3_per_rad,
        1e-6,
        1e-4,
    );
    assert_close(
        "T_M = Δp V_M",
        o.torque,
        dp * m.displacement_m3_per_rad,
        0.0,
        1e-12,
    );
    assert_close(
        "T_M = T_load + b n_M",
        o.torque,
        tl + m.viscous_friction_n_m_s_per_rad * o.speed,
        1e-3,
        1e-4,
    );
}

#[test]
fn end_stops_hold_the_piston() {
    let p = FeedCircuitParams::default();
    let k_s = p.cylinder.end_stop_stiffness_n_per_m;
    let l = p.cylinder.stroke_m;
    let mut c = FeedCircuit::new(p.clone()).unwrap();
    let mut s = c.initial_state(0.0, l - 0.1);
    let inp = feed_inputs(1.0, 160.0 * BAR, 0.0);
    let (mut x_max, mut v_max) = (0.0f64, 0.0f64);
    advance_feed(&mut c, &mut s, 2.0, 1e-3, &inp, |_, s| {
        x_max = x_max.max(s.y[6]);
        v_max = v_max.max(s.y[7].abs());
    });
    let o = c.outputs(&s, &inp);
    // largest force the circuit can push: p_S,max A_A (relief fully open), giving F/k_s, plus the
    // impact of the moving mass: v_max √(m/k_s) (undamped spring, an upper bound)
    let aa = std::f64::consts::FRAC_PI_4 * p.cylinder.bore_diameter_m.powi(2);
    let impact = |v: f64| v * (p.cylinder.moving_mass_kg / k_s).sqrt();
    let pen = p.pump.relief.full_opening_pressure_pa * aa / k_s + impact(v_max);
    assert!(
        x_max <= l + pen,
        "x at the far stop: measured {x_max:e} m, bound L + {pen:e}"
    );
    assert_close("v held at the far stop", o.velocity, 0.0, 1e-7, 0.0);
    // static balance of the stop: F_stop = F_hyd − F_f at rest
    assert_close(
        "stop force balances the hydraulic force",
        -o.stop_force,
        o.hydraulic_force - o.friction_force,
        1.0,
        1e-6,
    );
    assert_close(
        "stop penetration = F/k_s",
        o.position - l,
        -o.stop_force / k_s,
        1e-9,
        1e-6,
    );
    // and back to the near stop
    let inp = feed_inputs(-1.0, 160.0 * BAR, 0.0);
    let (mut x_min, mut v_max) = (f64::INFINITY, 0.0f64);
    advance_feed(&mut c, &mut s, 20.0, 1e-3, &inp, |_, s| {
        x_min = x_min.min(s.y[6]);
        v_max = v_max.max(s.y[7].abs());
    });
    let ab = std::f64::consts::FRAC_PI_4
        * (p.cylinder.bore_diameter_m.powi(2) - p.cylinder.rod_diameter_m.powi(2));
    let pen = p.pump.relief.full_opening_pressure_pa * ab / k_s + impact(v_max);
    assert!(
        x_min >= -pen,
        "x at the near stop: measured {x_min:e} m, bound −{pen:e}"
    );
    assert_close("v held at the near stop", s.y[7], 0.0, 1e-7, 0.0);
}

/// The feed model with quadratures of ρ(p) Q for each chamber (ρ relative, `1/v(p)` of the
/// fluid law): states [y(9), M_S, M_C, M_LS, M_A, M_B].
struct Metered<'a> {
    m: &'a FeedModel,
    p: &'a FeedCircuitParams,
    inp: FeedInputs,
    spool: f64,
}

impl OdeSystem for Metered<'_> {
    fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
        let o = self.m.eval(&y[..9], self.spool, &self.inp, &mut dy[..9]);
        let s = &o.section;
        let e = |p: f64, b: f64| 1.0 / self.m.chambers.fluid.specific_volume(p, b);
        dy[9] = e(s.p_s, self.p.pump.bulk_modulus_pa) * (s.q_pump - s.q_relief - s.q_compensator);
        dy[10] = e(s.p_c, self.p.compensator.bulk_modulus_pa) * (s.q_compensator - s.q_valve_p);
        dy[11] = e(s.p_ls, self.p.load_sense.bulk_modulus_pa) * (s.q_ls_orifice - s.q_prv);
        dy[12] = e(s.p_a, self.p.cylinder.bulk_modulus_pa) * s.q_a;
        dy[13] = e(s.p_b, self.p.cylinder.bulk_modulus_pa) * s.q_b;
    }
}

#[test]
fn mass_is_conserved_in_every_chamber() {
    let p = FeedCircuitParams::default();
    let c = FeedCircuit::new(p.clone()).unwrap();
    let cyl = &c.model.cylinder;
    let mass = |y: &[f64]| -> [f64; 5] {
        let (va, vb) = cyl.volumes(y[6]);
        let e = |p: f64, b: f64| 1.0 / c.model.chambers.fluid.specific_volume(p, b);
        [
            e(y[0], p.pump.bulk_modulus_pa) * p.pump.supply_volume_m3,
            e(y[2], p.compensator.bulk_modulus_pa) * p.compensator.volume_m3,
            e(y[3], p.load_sense.bulk_modulus_pa) * p.load_sense.volume_m3,
            e(y[4], p.cylinder.bulk_modulus_pa) * va,
            e(y[5], p.cylinder.bulk_modulus_pa) * vb,
        ]
    };
    let mut typical = vec![1e7, 1e6, 1e7, 1e7, 1e7, 1e7, 1.0, 0.1, 1e-4];
    typical.extend([1e-3; 5]);
    let mut solver = TrBdf2::new(
        &typical,
        SolverParams {
            relative_tolerance: 1e-8,
            absolute_tolerance_scale: 1e-8,
            ..Default::default()
        },
        "test",
    )
    .unwrap();
    let mut y = vec![0.0; 14];
    y[6] = 1.0;
    let m0 = mass(&y);
    let (mut t, mut h) = (0.0, 1e-6);
    // extend against a force, retract (the B side pressurised), then with the PRV limiting,
    // then pulled out by an assisting load that cavitates chamber A (its density falls)
    for (spool, f, t_end) in [
        (0.6, 5e3, 0.4),
        (-0.4, -2e3, 0.8),
        (1.0, 6e4, 1.2),
        (1.0, -2e4, 1.5),
    ] {
        let sys = Metered {
            m: &c.model,
            p: &p,
            inp: feed_inputs(spool, 170.0 * BAR, f),
            spool,
        };
        solver
            .integrate(&sys, &mut t, &mut y, &mut h, t_end)
            .unwrap();
        let m1 = mass(&y);
        for (i, name) in [
            "supply line",
            "compensator node",
            "LS node",
            "chamber A",
            "chamber B",
        ]
        .iter()
        .enumerate()
        {
            // the quadrature and the state are integrated to rtol 1e-8 over about 1e3 steps:
            // 1e-6 relative of the chamber's fluid volume, plus the mass that 1 Pa of
            // pressure (ten times the pressures' absolute tolerance) carries: near the vapour
            // pressure a cavitating chamber's density is steep in p
            let mut y_up = y.clone();
            y_up[[0, 2, 3, 4, 5][i]] += 1.0;
            let per_pa = (mass(&y_up)[i] - m1[i]).abs();
            assert_close(
                &format!("{name}: ∫ρQ dt vs Δ(ρV) at t = {t_end} s"),
                y[9 + i],
                m1[i] - m0[i],
                1e-6 * m1[i] + per_pa,
                0.0,
            );
        }
    }
}

#[test]
fn one_ms_exchange_intervals_are_stable_and_accurate() {
    let p = FeedCircuitParams::default();
    let run = |dt: f64, rtol: f64| -> Vec<[f64; 3]> {
        let mut pp = p.clone();
        pp.solver.relative_tolerance = rtol;
        pp.solver.absolute_tolerance_scale = rtol;
        let mut c = FeedCircuit::new(pp).unwrap();
        let mut s = c.initial_state(0.0, 0.5);
        let mut out = Vec::new();
        let steps = [(0.0, 0.2), (0.8, 0.5), (-0.5, 0.8)];
        for (cmd, t_end) in steps {
            let inp = feed_inputs(cmd, 160.0 * BAR, 8e3);
            let per = (1e-3 / dt).round() as usize;
            let mut k = 0;
            advance_feed(&mut c, &mut s, t_end, dt, &inp, |_, s| {
                k += 1;
                if k % per == 0 {
                    out.push([s.y[4], s.y[7], s.y[0]]);
                }
            });
        }
        out
    };
    let reference = run(1e-3, 1e-10);
    let coarse = run(1e-3, 1e-6);
    let fine = run(1e-5, 1e-6);
    assert_eq!(reference.len(), coarse.len());
    let mut err = [[0.0f64; 3]; 2];
    for ((r, a), b) in reference.iter().zip(&coarse).zip(&fine) {
        for j in 0..3 {
            err[0][j] = err[0][j].max((a[j] - r[j]).abs());
            err[1][j] = err[1][j].max((b[j] - r[j]).abs());
        }
    }
    eprintln!("max error vs rtol 1e-10 reference, [p_A Pa, v m/s, p_S Pa]: 1 ms exchange {:?}, 10 us exchange {:?}", err[0], err[1]);
    for (e, label) in err.iter().zip(["1 ms", "10 us"]) {
        // measured with the defaults (rtol 1e-6, max step 0.1 ms): 1 ms exchange 34 Pa, 2.4e-6 m/s,
        // 176 Pa; 10 us exchange 3.4 Pa, 2.5e-7 m/s, 2.5 Pa. Bounds 3x the measured 1 ms figures:
        // 5e-5 of the working pressure, 5e-5 of the feed speed
        assert!(
            e[0] <= 500.0 && e[2] <= 500.0 && e[1] <= 5e-6,
            "{label} exchange: max errors [p_A, v, p_S] = {e:?}, bounds [500 Pa, 5e-6 m/s, 500 Pa]"
        );
    }
}

#[test]
fn runs_are_bitwise_deterministic_and_checkpoints_restore_exactly() {
    let p = FeedCircuitParams::default();
    let inp = feed_inputs(0.7, 160.0 * BAR, 5e3);
    let go = |s: &mut FeedState, t_end: f64| {
        let mut c = FeedCircuit::new(p.clone()).unwrap();
        advance_feed(&mut c, s, t_end, 1e-3, &inp, |_, _| {});
    };
    let c = FeedCircuit::new(p.clone()).unwrap();
    let mut a = c.initial_state(0.0, 0.3);
    go(&mut a, 0.3);
    let text = toml::to_string(&a).unwrap();
    let mut restored: FeedState = toml::from_str(&text).unwrap();
    assert_eq!(restored, a, "serialised state round-trips exactly");
    go(&mut a, 0.6);
    go(&mut restored, 0.6);
    assert_eq!(
        a, restored,
        "continuing from a restored checkpoint equals the uninterrupted run"
    );
    // the same schedule of exchanges again, in a fresh circuit
    let mut b = c.initial_state(0.0, 0.3);
    go(&mut b, 0.3);
    go(&mut b, 0.6);
    assert_eq!(
        a.y.map(f64::to_bits),
        b.y.map(f64::to_bits),
        "two runs give the same bits"
    );
}
