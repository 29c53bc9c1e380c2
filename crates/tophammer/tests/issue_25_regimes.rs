//! Regimes of the coupled run that were not physical (issue 25): the exchange period's
//! stability over the whole of a d-multiplier signal and the motor-torque clamp, and the hole
//! depth when the feed retracts.

#[path = "control_support.rs"]
mod support;

use support::{run, scenario};

/// The stability limit `0.9 * 2 m / c` of the explicit hold for the paper's feed (600 kg) on
/// the Table I rock with the d multiplier at `mult` and `1/T̂` at `inv_t` \[1/(N m)\]:
/// `c = A_f d mult / (g_f1 + g_ft inv_t)` (docs/model/rock.md, eq. 29 as a load).
fn limit(mult: f64, g_ft: f64, inv_t: f64) -> f64 {
    let a_f = std::f64::consts::PI * 0.07 * 0.07 / 4.0;
    let c = a_f * 4.63e6 * mult / (277e-5 + g_ft * inv_t);
    0.9 * 2.0 * 600.0 / c
}

#[test]
fn the_exchange_stability_limit_is_the_worst_case_over_a_series_multiplier() {
    // d doubles at 0.5 s in a series: the limit halves (0.9 * 2 m / c at d = 2 d_x), whatever
    // the value at t = 0; H = 1.6e-4 s (inside the limit at t = 0, 1.68e-4 s) is refused.
    let series = "rock_profile.d_multiplier={ series = [[0.0, 1.0], [0.5, 2.0], [1.0, 1.0]] }";
    let sc = scenario("paper.toml", &[series, "drilling.exchange_period_s=5e-5"]);
    let got = sc.drill().unwrap().exchange_stability_limit();
    let want = limit(2.0, 0.0, 0.0);
    assert!(
        (got - want).abs() <= 1e-12 * want,
        "stability limit {got:.6e} s, expected {want:.6e} s (1e-12: rounding)"
    );
    let sc = scenario("paper.toml", &[series, "drilling.exchange_period_s=1.6e-4"]);
    let e = sc.drill().map(|_| ()).unwrap_err().to_string();
    assert!(e.contains("exchange_period_s"), "{e}");
}

#[test]
fn the_exchange_stability_limit_takes_the_torque_clamp_that_gives_the_stiffest_rock() {
    // With g_ft = 0.1 N m^3 the slope is largest at the lower clamp 1/T̂ = 0.005 (eq. 29): the
    // limit is 3.06e-4 s less 10 %; 3e-4 s (accepted at the upper clamp, limit 3.13e-4) is
    // refused.
    let g_ft = "rock.g_ft_n_m3=0.1";
    let sc = scenario(
        "paper.toml",
        &[
            g_ft,
            "rock_profile.d_multiplier=1.0",
            "drilling.exchange_period_s=1e-4",
        ],
    );
    let got = sc.drill().unwrap().exchange_stability_limit();
    let want = limit(1.0, 0.1, 0.005);
    assert!(
        (got - want).abs() <= 1e-12 * want,
        "stability limit {got:.6e} s, expected {want:.6e} s at the lower clamp"
    );
    let sc = scenario(
        "paper.toml",
        &[
            g_ft,
            "rock_profile.d_multiplier=1.0",
            "drilling.exchange_period_s=3e-4",
        ],
    );
    assert!(sc.drill().is_err(), "H = 3e-4 s must be refused");
}

#[test]
fn the_hole_depth_is_the_deepest_point_and_a_retracted_bit_meets_no_rock() {
    // The feed advances for 30 ms, then the valve reverses for 70 ms: the recorded depth never
    // decreases (a hole does not get shallower), the summary's final depth is the deepest
    // point, and while the feed is above the bottom the rock neither resists the feed nor
    // loads the rotation (exactly 0).
    let sc = scenario(
        "paper.toml",
        &[
            "drilling.duration_s=0.1",
            "drilling.strain_period_s=1e-3",
            "drilling.drill_period_s=1e-4",
            "drilling.commands.feed_valve={ steps = [[0.0, 1.0], [0.03, -1.0]] }",
        ],
    );
    let (s, rec) = run(&sc);
    let depth = rec.column("drill", "depth").unwrap();
    let x = rec.column("drill", "feed.x").unwrap();
    let v = rec.column("drill", "feed.v").unwrap();
    let f = rec.column("drill", "feed.rock_force").unwrap();
    let tq = rec.column("drill", "rotation.rock_torque").unwrap();
    for k in 1..depth.len() {
        assert!(
            depth[k] >= depth[k - 1],
            "depth decreased from {} to {} m at row {k}",
            depth[k - 1],
            depth[k]
        );
    }
    let deepest = depth.iter().fold(0.0f64, |m, &d| m.max(d));
    let x_max = x.iter().fold(f64::MIN, |m, &v| m.max(v));
    let x_end = *x.last().unwrap();
    assert!(
        s.final_depth_m >= deepest && x_end < x_max - 1e-4,
        "final depth {} m, deepest recorded {deepest} m; the feed must have retracted by 0.1 \
         mm (end {x_end} m, furthest {x_max} m)",
        s.final_depth_m
    );
    let x0 = x[0];
    let mut off = 0;
    for k in 0..depth.len() {
        if depth[k] - (x[k] - x0) > 1e-9 && v[k] < 0.0 {
            off += 1;
            assert!(
                f[k] == 0.0 && tq[k] == 0.0,
                "row {k}: off the bottom by {:.3e} m, rock force {} N, rock torque {} N m",
                depth[k] - (x[k] - x0),
                f[k],
                tq[k]
            );
        }
    }
    assert!(off > 10, "only {off} rows off the bottom");
}

#[test]
fn blows_follow_the_percussion_pressure_and_the_summary_flags_work_beyond_p_q() {
    // The fixed-stroke piston's default, sigma ∝ sqrt(p / p_nom): at 0 bar the blows carry no
    // force and do no work (with the former exponent 0 they did 12.9 kW). The summary's
    // percussion_power_ratio W_perc / Σ p Q H is below 1 at the paper's 80 L/min (216 J at
    // 60 Hz against 24 kW) and above 1 at 100 L/min, where the force at the ringing drill end
    // does more work than p Q delivers (1.6 in the audit).
    let base = ["drilling.duration_s=0.12", "drilling.strain_period_s=1e-3"];
    let with = |extra: &str| {
        let mut o = base.to_vec();
        o.push(extra);
        run(&scenario("paper.toml", &o)).0
    };
    let off = with("drilling.commands.percussion_pressure_pa=0.0");
    assert!(
        off.blows > 0 && off.percussion_energy_j.abs() < 1e-9,
        "{} blows at 0 bar did {} J",
        off.blows,
        off.percussion_energy_j
    );
    let paper = with("drilling.commands.percussion_pressure_pa=180e5");
    assert!(
        paper.percussion_power_ratio > 0.3 && paper.percussion_power_ratio < 1.0,
        "percussion power ratio {:.3} at 80 L/min, expected in (0.3, 1)",
        paper.percussion_power_ratio
    );
    let fast = with("drilling.commands.percussion_flow_m3_per_s=1.6667e-3");
    assert!(
        fast.percussion_power_ratio > 1.0,
        "percussion power ratio {:.3} at 100 L/min, expected above 1 (the audit: 1.6)",
        fast.percussion_power_ratio
    );
}

#[test]
fn stick_slip_rotation_stalls_where_eq_30_says_the_motor_torque_is_below_the_rock_torque() {
    // Eq. 30 with the layer's torque factor κ: the rock's speed-independent torque is
    // a2 κ |R| = 277.6 κ N m; the rotation motor stalls at its relief, 1024 N m. κ = 4 gives
    // 1110 N m > 1024: the bit must jam and stay at zero speed; κ = 3.5 gives 972 N m < 1024:
    // it breaks free. The regularised law (the default) lets κ = 4 creep (26 rpm in the
    // audit). Speeds at 0.3 s; "stalled" is below 1e-3 rpm (the hold is exact for a torque
    // held over an interval, rounding aside).
    let speed = |kappa: f64, law: &str| {
        let sc = scenario(
            "paper.toml",
            &[
                "drilling.duration_s=0.3",
                "drilling.strain_period_s=1e-3",
                "drilling.drill_period_s=1e-2",
                &format!("rock_profile.layers[0].torque_factor={kappa}"),
                &format!("rock.rotation_friction=\"{law}\""),
            ],
        );
        let (_, rec) = run(&sc);
        let w = rec.column("drill", "rotation.speed").unwrap();
        w.last().copied().unwrap() * 60.0 / (2.0 * std::f64::consts::PI)
    };
    let jammed = speed(4.0, "stick_slip");
    assert!(
        jammed.abs() < 1e-3,
        "κ = 4, stick-slip: {jammed:.3e} rpm, expected 0 +- 1e-3 (1110 N m against 1024)"
    );
    let free = speed(3.5, "stick_slip");
    assert!(
        free > 5.0,
        "κ = 3.5, stick-slip: {free:.3} rpm, expected turning"
    );
    let creep = speed(4.0, "regularised");
    assert!(creep > 1.0, "κ = 4, regularised: {creep:.3} rpm (creeps)");
}
