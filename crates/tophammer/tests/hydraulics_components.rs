//! Component laws of section II against their closed forms.
#![allow(clippy::field_reassign_with_default)]

#[path = "hydraulics_support.rs"]
mod support;

use support::{assert_close, bisect};
use tophammer::hydraulics::compensator::{CompensatorParams, PressureCompensator};
use tophammer::hydraulics::cylinder::{CylinderParams, FeedCylinder};
use tophammer::hydraulics::motor::{MotorParams, RotationMotor};
use tophammer::hydraulics::orifice::{Orifice, OrificeParams};
use tophammer::hydraulics::pressure_valve::{PressureValve, PressureValveParams};
use tophammer::hydraulics::pump::{Pump, PumpParams};
use tophammer::hydraulics::valve::{DirectionalValve, DirectionalValveParams, FlowPathParams};
use tophammer::units::{BAR, LPM};

fn orifice() -> Orifice {
    Orifice::new(OrificeParams::default()).unwrap()
}

#[test]
fn orifice_is_continuous_with_continuous_slope_at_transition() {
    let o = orifice();
    let p_tr = o.transition_pressure();
    for u in [0.3, 1.0] {
        for sign in [1.0, -1.0] {
            let eps = 1e-9 * p_tr;
            let below = o.flow(sign * (p_tr - eps), u);
            let above = o.flow(sign * (p_tr + eps), u);
            // the two sides differ by the slope times 2 eps (about 1e-9 relative): 1e-8 relative
            assert_close(
                "Q at ±p_TR (laminar vs turbulent side)",
                below,
                above,
                0.0,
                1e-8,
            );
            let s_below = o.conductance(sign * (p_tr - eps), u);
            let s_above = o.conductance(sign * (p_tr + eps), u);
            assert_close("dQ/dΔp at ±p_TR", s_below, s_above, 0.0, 1e-8);
            // slope of the turbulent law C u / (2 √p_TR): exact up to rounding
            assert_close(
                "dQ/dΔp at p_TR vs C u/(2√p_TR)",
                o.conductance(sign * p_tr, u),
                o.coefficient() * u / (2.0 * p_tr.sqrt()),
                0.0,
                1e-12,
            );
        }
    }
    // numerical derivative agrees with conductance inside the laminar band and above it
    for dp in [0.3 * p_tr, 0.99 * p_tr, 5.0 * p_tr] {
        let h = 1e-6 * p_tr;
        let num = (o.flow(dp + h, 1.0) - o.flow(dp - h, 1.0)) / (2.0 * h);
        // central difference error O(h^2 Q''') about 1e-12 relative; 1e-7 allows rounding
        assert_close(
            "dQ/dΔp numerical vs analytic",
            num,
            o.conductance(dp, 1.0),
            0.0,
            1e-7,
        );
    }
}

#[test]
fn orifice_is_odd_and_turbulent_above_transition() {
    let o = orifice();
    let c = 40.0 * LPM / (10.0 * BAR).sqrt();
    for dp in [1.0, 500.0, 0.1 * BAR, 2.0 * BAR, 10.0 * BAR, 200.0 * BAR] {
        for u in [0.0, 0.25, 1.0] {
            assert_eq!(
                o.flow(-dp, u),
                -o.flow(dp, u),
                "Q(−Δp) = −Q(Δp) at Δp {dp}, u {u}"
            );
        }
        if dp >= o.transition_pressure() {
            // the turbulent law with C from the nominal point: exact to rounding
            assert_close(
                "Q turbulent",
                o.flow(dp, 0.5),
                0.5 * c * dp.sqrt(),
                0.0,
                1e-12,
            );
        }
    }
    assert_close(
        "Q at nominal point",
        o.flow(10.0 * BAR, 1.0),
        40.0 * LPM,
        0.0,
        1e-12,
    );
    assert_eq!(o.flow(0.0, 1.0), 0.0);
    assert_eq!(
        o.flow(5.0 * BAR, 1.7),
        o.flow(5.0 * BAR, 1.0),
        "opening clamped to 1"
    );
}

#[test]
fn pressure_valve_lookup_is_zero_linear_then_saturated() {
    let v = PressureValve::new(PressureValveParams::default()).unwrap();
    let (pi, pf) = (250.0 * BAR, 270.0 * BAR);
    assert_eq!(v.opening(pi - 1.0), 0.0);
    assert_eq!(
        v.flow(pi - 1.0, 0.0),
        0.0,
        "closed below the opening pressure"
    );
    assert_close("u at midpoint", v.opening(0.5 * (pi + pf)), 0.5, 0.0, 1e-12);
    assert_eq!(v.opening(pf + 50.0 * BAR), 1.0);
    let c = 100.0 * LPM / (270.0 * BAR).sqrt();
    assert_close(
        "Q_H fully open at 270 bar",
        v.flow(pf, 0.0),
        c * pf.sqrt(),
        0.0,
        1e-12,
    );
}

#[test]
fn pump_flow_and_steady_angle_follow_eqs_1_and_2() {
    let p = PumpParams::default();
    let pump = Pump::new(p.clone()).unwrap();
    // at steady state w = e, so ε = K_P e
    let e = 3.0 * BAR;
    assert_close(
        "ε steady",
        pump.angle(150.0 * BAR, e, 153.0 * BAR),
        p.angle_gain_per_pa * e,
        0.0,
        1e-12,
    );
    assert_eq!(
        pump.angle(150.0 * BAR, 1e9, 200.0 * BAR),
        1.0,
        "ε limited to 1"
    );
    assert_eq!(
        pump.angle(200.0 * BAR, -1e9, 150.0 * BAR),
        0.0,
        "ε limited to 0"
    );
    let q = pump.flow(0.5, 100.0 * BAR);
    let expect = p.speed_rad_per_s * p.displacement_m3_per_rad * 0.5
        - p.leakage_m3_per_s_per_pa * 100.0 * BAR;
    assert_close("Q_P eq. (1)", q, expect, 0.0, 1e-14);
    let r = pump.rhs(100.0 * BAR, 0.0, 100.0 * BAR, 1e-4, 0.0);
    assert_close(
        "dp_S/dt eq. (3)",
        r.dp_s,
        p.bulk_modulus_pa * (r.q_pump - 1e-4 - r.q_relief) / p.supply_volume_m3,
        0.0,
        1e-14,
    );
}

/// Steady compensated flow: the node p_C where the compensator's flow equals the spool's.
fn compensated_flow(
    comp: &PressureCompensator,
    spool: &Orifice,
    u: f64,
    p_s: f64,
    p_l: f64,
) -> f64 {
    let p_c = bisect(p_l, p_s, 1e-6, |p_c| {
        comp.flow(p_s, p_c, p_l) - spool.flow(p_c - p_l, u)
    });
    spool.flow(p_c - p_l, u)
}

#[test]
fn compensated_valve_holds_its_flow_across_load_pressure_and_loses_it_without_margin() {
    let cp = CompensatorParams::default();
    let comp = PressureCompensator::new(cp.clone()).unwrap();
    let spool = orifice();
    let (p_s, u) = (200.0 * BAR, 0.5);
    let q_open = spool.flow(cp.spring_preload_pa, u);
    let q_closed = spool.flow(cp.spring_preload_pa + cp.spring_stiffness_pa, u);
    // eq. (4) holds the spool drop in [p_0, p_0 + K_C], so the flow stays within these bounds:
    // a spread of √(1 + K_C/p_0) − 1 = 2.5 %, the stated tolerance.
    let mut p_l = 0.0;
    while p_l <= p_s - cp.spring_preload_pa - cp.spring_stiffness_pa - 5.0 * BAR {
        let q = compensated_flow(&comp, &spool, u, p_s, p_l);
        assert!(
            q >= q_open * (1.0 - 1e-9) && q <= q_closed * (1.0 + 1e-9),
            "compensated flow at load {:.0} bar: measured {q:e}, expected within [{q_open:e}, {q_closed:e}]",
            p_l / BAR
        );
        p_l += 10.0 * BAR;
    }
    // margin gone: p_S − p_L = 4 bar < p_0 = 10 bar; the flow is at most the spool flow at the
    // whole margin, well below the compensated value
    let p_l = p_s - 4.0 * BAR;
    let q = compensated_flow(&comp, &spool, u, p_s, p_l);
    assert!(
        q <= spool.flow(4.0 * BAR, u) && q < 0.7 * q_open,
        "flow without margin: measured {q:e}, expected below {:e} (spool at the 4 bar margin)",
        spool.flow(4.0 * BAR, u)
    );
}

#[test]
fn valve_lap_functions_and_flow_paths() {
    let mut p = DirectionalValveParams::default();
    p.p_to_a = FlowPathParams {
        lap: 0.1,
        ..Default::default()
    }; // overlapped
    p.a_to_t = FlowPathParams {
        lap: -0.05,
        ..Default::default()
    }; // underlapped
    let v = DirectionalValve::new(p).unwrap();
    // [u_PA, u_AT, u_PB, u_BT]
    let u0 = v.openings(0.0);
    assert_eq!(u0[0], 0.0, "overlapped P→A closed at centre");
    assert_close(
        "underlapped A→T at centre −λ/(1−λ)",
        u0[1],
        0.05 / 1.05,
        0.0,
        1e-12,
    );
    assert_eq!(u0[2], 0.0, "zero-lapped P→B closed at centre");
    assert_eq!(v.openings(0.1)[0], 0.0, "overlap dead band |s| ≤ λ");
    assert_close(
        "P→A at s = 0.55",
        v.openings(0.55)[0],
        0.45 / 0.9,
        0.0,
        1e-12,
    );
    assert_eq!(v.openings(1.0), [1.0, 0.0, 0.0, 1.0]);
    assert_eq!(v.openings(-1.0), [0.0, 1.0, 1.0, 0.0]);
    // eq. (8): Q_A = Q_PA − Q_AT; Q_P = Q_PA + Q_PB
    let o = orifice();
    let f = v.flows(0.8, 150.0 * BAR, 100.0 * BAR, 20.0 * BAR, 0.0);
    let ua = v.openings(0.8);
    assert_close("Q_PA", f.q_pa, o.flow(50.0 * BAR, ua[0]), 0.0, 1e-12);
    assert_close("Q_BT", f.q_bt, o.flow(20.0 * BAR, ua[3]), 0.0, 1e-12);
    assert_close("Q_A eq. (8a)", f.q_a, f.q_pa - f.q_at, 0.0, 1e-12);
    assert_close("Q_B eq. (8b)", f.q_b, f.q_pb - f.q_bt, 0.0, 1e-12);
    assert_close(
        "valve mass balance",
        f.q_p,
        f.q_a + f.q_b + f.q_t,
        1e-18,
        1e-12,
    );
}

#[test]
fn spool_moves_after_the_delay_at_the_rate_limit() {
    let v = DirectionalValve::new(DirectionalValveParams::default()).unwrap();
    let sd = v.spool;
    let mut st = tophammer::hydraulics::valve::SpoolState::at_rest(0.0, 0.0);
    sd.command(&mut st, 0.0, 0.6);
    let seg = sd.segment(&mut st, 0.0, 1.0);
    assert_eq!(
        (seg.slope, seg.t1),
        (0.0, sd.delay_s),
        "spool waits for the delay"
    );
    st.position = seg.s1;
    let seg = sd.segment(&mut st, seg.t1, 1.0);
    assert_close(
        "time to reach target",
        seg.t1 - sd.delay_s,
        0.6 / sd.rate_limit_per_s,
        0.0,
        1e-12,
    );
    assert_eq!(seg.slope, sd.rate_limit_per_s);
    assert_eq!(seg.s1, 0.6);
}

#[test]
fn motor_torque_speed_and_port_rates_follow_eqs_9_to_11() {
    let p = MotorParams::default();
    let m = RotationMotor::new(p.clone()).unwrap();
    let (p_a, p_b, q) = (80.0 * BAR, 10.0 * BAR, 60.0 * LPM);
    let dp = p_a - p_b;
    // steady speed (Q − C_M Δp)/V_M makes both port rates vanish (outflow Q_B = −Q)
    let n_ss = (q - p.leakage_m3_per_s_per_pa * dp) / p.displacement_m3_per_rad;
    let r = m.rhs(p_a, p_b, n_ss, q, -q, 0.0);
    // both terms are 1e-3 m^3/s scaled by B/V = 1e12: rounding leaves about 1e-4 Pa/s
    assert_close("dp_A/dt at steady speed", r.dp_a, 0.0, 1e-3, 0.0);
    assert_close("dp_B/dt at steady speed", r.dp_b, 0.0, 1e-3, 0.0);
    assert_close(
        "T_M = Δp V_M",
        r.torque,
        dp * p.displacement_m3_per_rad,
        0.0,
        1e-14,
    );
    let r = m.rhs(p_a, p_b, 5.0, 0.0, 0.0, 100.0);
    let expect = (dp * p.displacement_m3_per_rad - 100.0 - p.viscous_friction_n_m_s_per_rad * 5.0)
        / p.inertia_kg_m2;
    assert_close("dn/dt", r.domega, expect, 0.0, 1e-12);
}

#[test]
fn cylinder_blocked_chamber_builds_pressure_at_bq_over_v() {
    let p = CylinderParams::default();
    let c = FeedCylinder::new(p.clone()).unwrap();
    let x = 1.2;
    let q = 5.0 * LPM;
    let r = c.rhs(50.0 * BAR, 20.0 * BAR, x, 0.0, 0.0, q, q, 0.0);
    let va = c.area_a() * x + p.dead_volume_a_m3;
    let vb = c.area_b() * (p.stroke_m - x) + p.dead_volume_b_m3;
    assert_close(
        "dp_A/dt = B Q / V_A",
        r.dp_a,
        p.bulk_modulus_pa * q / va,
        0.0,
        1e-13,
    );
    assert_close(
        "dp_B/dt = B Q / V_B",
        r.dp_b,
        p.bulk_modulus_pa * q / vb,
        0.0,
        1e-13,
    );
    // moving at v = Q_A/A_A with the outflow Q_B = −A_B v leaves both pressures constant
    let v = q / c.area_a();
    let r = c.rhs(50.0 * BAR, 20.0 * BAR, x, v, 0.0, q, -c.area_b() * v, 0.0);
    assert_close("dp_A/dt at v = Q_A/A_A", r.dp_a, 0.0, 1e-6, 0.0);
    assert_close("dp_B/dt at v = Q_A/A_A", r.dp_b, 0.0, 1e-6, 0.0);
    assert_close("A_A of 70 mm bore", c.area_a(), 3.848451e-3, 1e-9, 0.0);
    assert_close("A_B of 70/50", c.area_b(), 1.884956e-3, 1e-9, 0.0);
}

#[test]
fn invalid_parameters_are_refused_not_panicking() {
    let mut p = CylinderParams::default();
    p.rod_diameter_m = 0.08;
    assert!(
        FeedCylinder::new(p).is_err(),
        "rod wider than bore must be refused"
    );
    let mut o = OrificeParams::default();
    o.nominal_flow_m3_per_s = -1.0;
    assert!(Orifice::new(o).is_err(), "negative flow must be refused");
    let mut v = DirectionalValveParams::default();
    v.b_to_t.lap = 1.0;
    assert!(DirectionalValve::new(v).is_err(), "lap 1 must be refused");
    let mut c = CompensatorParams::default();
    c.spring_stiffness_pa = f64::NAN;
    assert!(PressureCompensator::new(c).is_err(), "NaN must be refused");
}
