//! The rock model, eqs. (29)-(30): every term against hand calculation, the calibrated
//! operating point, harder rock, the exact integrator against closed forms, the load functions
//! against the steady state, determinism and validation.

#[path = "percussion_support.rs"]
mod support;

use std::f64::consts::PI;

use support::assert_close;
use tophammer::rock::{RockInputs, RockModel, RockModelParams, RockProperties, RockState};
use tophammer::units::{BAR, LPM, M_PER_MIN, RPM};

/// The paper scenario's operating point: 80 L/min at 180 bar (24 kW of percussion power),
/// 70 bar feed pressure difference, 530 N m rotation torque (83 bar on the 400 cm^3 motor).
fn operating_point() -> RockInputs {
    RockInputs {
        q_perc_m3_per_s: 80.0 * LPM,
        p_perc_pa: 180.0 * BAR,
        feed_dp_pa: 70.0 * BAR,
        motor_torque_n_m: 530.0,
    }
}

/// A parameter set with every term non-zero and distinct, for the hand calculations.
fn all_terms() -> RockModelParams {
    RockModelParams {
        c1: 1.2,
        m1_kg: 2.0,
        g_p1_s_per_m: 3.0,
        g_f1_m2: 2e-3,
        g_t1_per_m: -4.0,
        g_ft_n_m3: 50.0,
        a1_kg_m2: 1.5,
        a2_m: 0.02,
        a3_n: -10_000.0,
        a4_per_m: 40.0,
        a5_per_pa_n: 1e-9,
        a6_m2: -2e-4,
        b2_n_m_s: 60.0,
        ..Default::default()
    }
}

#[test]
fn eq_29_terms_match_hand_calculation() {
    let m = RockModel::new(all_terms()).unwrap();
    let rock = RockProperties {
        penetration_factor: 0.8,
        ..Default::default()
    };
    let inp = RockInputs {
        q_perc_m3_per_s: 1e-3,
        p_perc_pa: 1.5e7,
        feed_dp_pa: 6e6,
        motor_torque_n_m: 100.0, // 1/T = 0.01, inside the clamp
    };
    // c1 η g_p1 Q p + g_f1 Δp + g_t1 T + g_ft Δp / T
    let d = 1.2 * 0.8 * 3.0 * 1.5e4 + 2e-3 * 6e6 + -4.0 * 100.0 + 50.0 * 6e6 * 0.01;
    assert_close("D_x [N]", m.penetration_drive_n(&inp, &rock), d, 0.0, 1e-14);
    let b1 = 4.63e6; // = d_x of the default rock (Table I)
    let v = 0.01;
    assert_close(
        "eq. (29) acceleration [m/s^2]",
        m.penetration_acceleration(v, &inp, &rock),
        1.2 / 2.0 * (d - b1 * v),
        0.0,
        1e-14,
    );
    assert_close(
        "steady rate [m/s]",
        m.steady_penetration_rate(&inp, &rock),
        d / b1,
        0.0,
        1e-14,
    );
    // the clamp 0.005 ≤ 1/T_M ≤ 0.024
    for (t, inv) in [
        (10.0, 0.024),
        (1000.0, 0.005),
        (0.0, 0.024),
        (-100.0, 0.01),
        (50.0, 0.02),
    ] {
        assert_close(
            &format!("clamped 1/T_M at T_M = {t} N m [1/(N m)]"),
            m.inverse_torque_clamped(t),
            inv,
            0.0,
            1e-15,
        );
    }
}

/// The rock and inputs of the eq. (30) hand calculations.
fn eq_30_case() -> (RockProperties, RockInputs) {
    let rock = RockProperties {
        torque_factor: 1.1,
        ..Default::default()
    };
    let inp = RockInputs {
        q_perc_m3_per_s: 1e-3,
        p_perc_pa: 1.5e7,
        feed_dp_pa: 6e6,
        motor_torque_n_m: 400.0,
    };
    (rock, inp)
}

#[test]
fn eq_30_terms_match_hand_calculation() {
    let m = RockModel::new(all_terms()).unwrap();
    let (rock, mut inp) = eq_30_case();
    // a2 (a4 T + κ (a3 + 1/(a5 p) + a6 Δp))
    let r = -10_000.0 + 1.0 / (1e-9 * 1.5e7) + -2e-4 * 6e6;
    let mr = 0.02 * (40.0 * 400.0 + 1.1 * r);
    assert_close(
        "M_r [N m]",
        m.rotation_drive_n_m(&inp, &rock),
        mr,
        0.0,
        1e-13,
    );
    let w = 10.0;
    assert_close(
        "eq. (30) acceleration [rad/s^2]",
        m.rotation_acceleration(w, &inp, &rock),
        (mr - 60.0 / (2.0 * PI) * w) / 1.5,
        0.0,
        1e-13,
    );
    assert_close(
        "steady speed [rad/s]",
        m.steady_rotation_speed(&inp, &rock),
        2.0 * PI * mr / 60.0,
        0.0,
        1e-13,
    );
    // below the floor (1 bar) the percussion pressure counts as the floor
    inp.p_perc_pa = 0.0;
    let r0 = -10_000.0 + 1.0 / (1e-9 * 1e5) + -2e-4 * 6e6;
    assert_close(
        "M_r with percussion off [N m]",
        m.rotation_drive_n_m(&inp, &rock),
        0.02 * (40.0 * 400.0 + 1.1 * r0),
        0.0,
        1e-13,
    );
}

#[test]
fn default_operating_point_gives_realistic_penetration_and_rotation() {
    let m = RockModel::new(RockModelParams::default()).unwrap();
    let rock = RockProperties::default();
    let inp = operating_point();
    let v = m.steady_penetration_rate(&inp, &rock) / M_PER_MIN;
    let w = m.steady_rotation_speed(&inp, &rock) / RPM;
    // brief and docs/sources.md: 1-2 m/min (MWD median 2.1 m/min), about 200 rpm (100-400)
    assert!(
        (1.0..=2.0).contains(&v),
        "penetration {v} m/min, expected 1-2"
    );
    assert!(
        (150.0..=250.0).contains(&w),
        "rotation {w} rpm, expected 150-250"
    );
    // the calibration figures of docs/model/rock.md, to their printed digits
    assert_close("penetration [m/min]", v, 1.495, 0.001, 0.0);
    assert_close("rotation [rpm]", w, 200.7, 0.1, 0.0);
    // over the feed range 50-90 bar the rate stays within 1-2 m/min
    for dp in [50.0, 90.0] {
        let v = m.steady_penetration_rate(
            &RockInputs {
                feed_dp_pa: dp * BAR,
                ..inp
            },
            &rock,
        );
        assert!(
            (1.0..=2.0).contains(&(v / M_PER_MIN)),
            "{dp} bar: {} m/min",
            v / M_PER_MIN
        );
    }
    // the percussion power dominates: 83 % of the drive force
    let p_term = 4.0 * inp.q_perc_m3_per_s * inp.p_perc_pa;
    let share = p_term / m.penetration_drive_n(&inp, &rock);
    assert!(
        (0.7..0.95).contains(&share),
        "percussion share of the drive {share}"
    );
}

#[test]
fn harder_rock_penetrates_slower() {
    let m = RockModel::new(RockModelParams::default()).unwrap();
    let inp = operating_point();
    let soft = RockProperties::default();
    let mut hard = soft;
    hard.boundary.k_axial_n_per_m *= 1.5;
    hard.boundary.d_axial_n_s_per_m *= 1.5;
    hard.penetration_factor = 0.7;
    let (vs, vh) = (
        m.steady_penetration_rate(&inp, &soft),
        m.steady_penetration_rate(&inp, &hard),
    );
    assert!(vh < vs, "hard rock {vh} m/s not slower than {vs} m/s");
    // each factor alone lowers the rate (Fig. 10: a higher damping lowers the velocity)
    let mut only_d = soft;
    only_d.boundary.d_axial_n_s_per_m *= 1.05;
    let mut only_eta = soft;
    only_eta.penetration_factor = 0.9;
    for (name, r) in [("d x 1.05", only_d), ("η = 0.9", only_eta)] {
        let v = m.steady_penetration_rate(&inp, &r);
        assert!(v < vs, "{name}: {v} m/s not below {vs} m/s");
    }
    // higher rock torque factor lowers the rotation speed
    let mut tough = soft;
    tough.torque_factor = 1.2;
    assert!(m.steady_rotation_speed(&inp, &tough) < m.steady_rotation_speed(&inp, &soft));
}

/// Steps `n` times by `dt` from rest.
fn run(m: &RockModel, st: &mut RockState, dt: f64, n: usize, inp: &RockInputs) {
    let rock = RockProperties::default();
    for _ in 0..n {
        m.step(st, dt, inp, &rock);
    }
}

#[test]
fn exact_update_matches_the_closed_form_for_steps_from_1_us_to_10_ms() {
    // m1 raised so that eq. (29) has a 20 ms time constant (with Table II's m1 it is 3.6 ps)
    let b1 = 4.63e6;
    let tau = 0.02;
    let m = RockModel::new(RockModelParams {
        m1_kg: tau * b1,
        ..Default::default()
    })
    .unwrap();
    let inp = operating_point();
    let rock = RockProperties::default();
    let v_ss = m.steady_penetration_rate(&inp, &rock);
    let w_ss = m.steady_rotation_speed(&inp, &rock);
    let tau_w = 1.8515 * 2.0 * PI / 75.0; // a1 / (b2 / 2π)
    let t_end = 0.05;
    for dt in [1e-6, 1e-5, 1e-4, 1e-3, 1e-2] {
        let mut st = RockState::default();
        run(&m, &mut st, dt, (t_end / dt).round() as usize, &inp);
        let e = (-t_end / tau).exp();
        let ew = (-t_end / tau_w).exp();
        // the update is the exact solution: only round-off accumulates (≤ 5e4 steps)
        let rt = 1e-10;
        assert_close(
            &format!("v at dt {dt} [m/s]"),
            st.penetration_rate_m_per_s,
            v_ss * (1.0 - e),
            0.0,
            rt,
        );
        assert_close(
            &format!("x at dt {dt} [m]"),
            st.penetration_m,
            v_ss * (t_end - tau * (1.0 - e)),
            0.0,
            rt,
        );
        assert_close(
            &format!("ω at dt {dt} [rad/s]"),
            st.speed_rad_per_s,
            w_ss * (1.0 - ew),
            0.0,
            rt,
        );
        assert_close(
            &format!("φ at dt {dt} [rad]"),
            st.angle_rad,
            w_ss * (t_end - tau_w * (1.0 - ew)),
            0.0,
            rt,
        );
    }
}

#[test]
fn negative_drive_stops_the_bit_without_reversing_it() {
    let tau = 0.02;
    let m = RockModel::new(RockModelParams {
        m1_kg: tau * 4.63e6,
        ..Default::default()
    })
    .unwrap();
    let rock = RockProperties::default();
    // feed retracting, no percussion: D_x < 0
    let inp = RockInputs {
        feed_dp_pa: -50.0 * BAR,
        ..Default::default()
    };
    let v_ss = m.penetration_drive_n(&inp, &rock) / 4.63e6;
    assert!(v_ss < 0.0);
    let v0 = 0.02;
    // closed form: v reaches 0 at t* = τ ln((v0 − v_ss)/(−v_ss)), x(t*) = v_ss t* + v0 τ
    let t_stop = tau * ((v0 - v_ss) / -v_ss).ln();
    let x_stop = v_ss * t_stop + v0 * tau;
    for dt in [1e-6_f64, 1e-3, 1e-1] {
        let mut st = RockState {
            penetration_rate_m_per_s: v0,
            ..Default::default()
        };
        let n = (0.2 / dt).round() as usize; // 0.2 s ≫ t*
        run(&m, &mut st, dt, n, &inp);
        assert_eq!(st.penetration_rate_m_per_s, 0.0, "rate stays at 0, dt {dt}");
        assert_close(
            &format!("x after stop, dt {dt} [m]"),
            st.penetration_m,
            x_stop,
            1e-15,
            1e-10,
        );
    }
    // with Table II's m1 (3.6 ps) a step of any length lands on the steady state
    let m = RockModel::new(RockModelParams::default()).unwrap();
    let inp = operating_point();
    for dt in [1e-6, 1e-3, 1.0] {
        let mut st = RockState::default();
        m.step(&mut st, dt, &inp, &rock);
        let v_ss = m.steady_penetration_rate(&inp, &rock);
        assert_close(
            &format!("v after one step of {dt} s"),
            st.penetration_rate_m_per_s,
            v_ss,
            0.0,
            1e-15,
        );
        // the lag costs v_ss τ = 9e-14 m of penetration
        assert_close(
            &format!("x after one step of {dt} s"),
            st.penetration_m,
            v_ss * dt,
            1e-13,
            1e-15,
        );
    }
}

#[test]
fn load_functions_reproduce_the_steady_state_of_eqs_29_and_30() {
    let m = RockModel::new(RockModelParams::default()).unwrap();
    let p = RockModelParams::default();
    let rock = RockProperties::default();
    let inp = operating_point();
    // feed: F(v) / A_f as Δp_feed in eq. (29) gives back v
    for v in [0.022, 0.025, 0.04] {
        let f = m.feed_resisting_force_n(v, &inp, &rock);
        let dp = f / p.feed_force_area_m2;
        let back = m.steady_penetration_rate(
            &RockInputs {
                feed_dp_pa: dp,
                ..inp
            },
            &rock,
        );
        assert_close(
            &format!("rate from F_rock({v} m/s) [m/s]"),
            back,
            v,
            1e-15,
            1e-12,
        );
    }
    // below the no-feed rate (percussion alone) the rock offers no resistance
    let v_free = m.steady_penetration_rate(
        &RockInputs {
            feed_dp_pa: 0.0,
            ..inp
        },
        &rock,
    );
    assert_eq!(m.feed_resisting_force_n(0.9 * v_free, &inp, &rock), 0.0);
    let slope = m.feed_resisting_force_slope(&inp, &rock);
    let fd = (m.feed_resisting_force_n(0.03, &inp, &rock)
        - m.feed_resisting_force_n(0.025, &inp, &rock))
        / 0.005;
    assert_close("dF/dv [N s/m]", fd, slope, 0.0, 1e-9); // linear branch: round-off only
                                                         // rotation: T_load(ω) as T_M in eq. (30) gives back ω, less the regularisation of the
                                                         // rock's Coulomb torque T_c: δω = (2π/b2) T_c (1 − tanh(ω/ω_s)) (6e-7 relative at 15 rad/s)
    let t_c = 0.021 * (13220.8691 - 1.0 / (1e-5 * 180.0 * BAR) + 1e-5 * 70.0 * BAR);
    for w in [15.0_f64, 21.0, 30.0] {
        let t = m.rotation_load_torque_n_m(w, &inp, &rock);
        let back = m.steady_rotation_speed(
            &RockInputs {
                motor_torque_n_m: t,
                ..inp
            },
            &rock,
        );
        let expected = w - 2.0 * PI / 75.0 * t_c * (1.0 - (w / 2.0).tanh());
        // round-off of a torque balance of ~500 N m
        assert_close(
            &format!("speed from T_load({w} rad/s) [rad/s]"),
            back,
            expected,
            1e-12,
            1e-12,
        );
    }
    assert_eq!(
        m.rotation_load_torque_n_m(0.0, &inp, &rock),
        0.0,
        "no load at standstill"
    );
    let t200 = m.rotation_load_torque_n_m(200.0 * RPM, &inp, &rock);
    assert!(
        (400.0..700.0).contains(&t200),
        "load torque at 200 rpm {t200} N m"
    );
}

#[test]
fn runs_are_deterministic_and_resume_from_a_serialised_state() {
    let m = RockModel::new(RockModelParams {
        m1_kg: 1e5,
        ..Default::default()
    })
    .unwrap();
    let rock = RockProperties::default();
    let inp_at = |k: usize| RockInputs {
        feed_dp_pa: (50.0 + (k % 7) as f64) * BAR,
        ..operating_point()
    };
    let mut a = RockState::default();
    for k in 0..2000 {
        m.step(&mut a, 1e-4, &inp_at(k), &rock);
    }
    let mut b = RockState::default();
    for k in 0..700 {
        m.step(&mut b, 1e-4, &inp_at(k), &rock);
    }
    let mut b: RockState = serde_json::from_str(&serde_json::to_string(&b).unwrap()).unwrap();
    for k in 700..2000 {
        m.step(&mut b, 1e-4, &inp_at(k), &rock);
    }
    assert_eq!(a, b, "resumed run differs");
}

#[test]
fn invalid_parameters_are_refused_with_their_name_and_value() {
    for (params, key) in [
        (
            RockModelParams {
                m1_kg: 0.0,
                ..Default::default()
            },
            "rock_model.m1_kg",
        ),
        (
            RockModelParams {
                b2_n_m_s: -1.0,
                ..Default::default()
            },
            "rock_model.b2_n_m_s",
        ),
        (
            RockModelParams {
                a4_per_m: f64::NAN,
                ..Default::default()
            },
            "rock_model.a4_per_m",
        ),
        (
            RockModelParams {
                inv_torque_max_per_n_m: 0.001,
                ..Default::default()
            },
            "rock_model.inv_torque_max_per_n_m",
        ),
    ] {
        let e = RockModel::new(params).unwrap_err().to_string();
        assert!(e.contains(key), "{e} should name {key}");
    }
    assert!(
        toml::from_str::<RockModelParams>("b1_n_s_per_m = 1.0").is_err(),
        "unknown key"
    );
}

#[test]
fn thrust_friction_adds_mu_times_the_feed_force_to_the_tangential_force() {
    // R gains −μ_t A_f max(0, Δp_feed) (docs/model/rock.md, "Torque and thrust"): hand
    // calculation of M_r, and the load torque rises by a2 κ μ_t A_f Δp/(a2 a4) per Δp
    // (round-off tolerance: the terms are a few thousand N).
    let mu = 0.3;
    let p = RockModelParams {
        thrust_friction_coefficient: mu,
        ..all_terms()
    };
    let a_f = p.feed_force_area_m2;
    let m = RockModel::new(p).unwrap();
    let (rock, mut inp) = eq_30_case();
    let r = -10_000.0 + 1.0 / (1e-9 * 1.5e7) + -2e-4 * 6e6 - mu * a_f * 6e6;
    let got = m.rotation_drive_n_m(&inp, &rock);
    assert_close(
        "M_r [N m]",
        got,
        0.02 * (40.0 * 400.0 + 1.1 * r),
        0.0,
        1e-13,
    );
    let t1 = m.rotation_load_torque_n_m(20.0, &inp, &rock);
    inp.feed_dp_pa = 3e6;
    let t2 = m.rotation_load_torque_n_m(20.0, &inp, &rock);
    let slope = 1.1 * (2e-4 + mu * a_f) * 0.02 / (0.02 * 40.0) * (20.0f64 / 2.0).tanh();
    assert_close("dT_load/dΔp [N m/Pa]", (t1 - t2) / 3e6, slope, 0.0, 1e-9);
    // a retracting cylinder (Δp < 0) presses nothing: only a6 acts
    inp.feed_dp_pa = -1e6;
    let r_neg = -10_000.0 + 1.0 / (1e-9 * 1.5e7) + -2e-4 * -1e6;
    assert_close(
        "M_r retracting [N m]",
        m.rotation_drive_n_m(&inp, &rock),
        0.02 * (40.0 * 400.0 + 1.1 * r_neg),
        0.0,
        1e-13,
    );
    // out of range is refused with the key
    let e = RockModel::new(RockModelParams {
        thrust_friction_coefficient: -0.1,
        ..Default::default()
    })
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("thrust_friction_coefficient") && e.contains("-0.1"),
        "{e}"
    );
}
