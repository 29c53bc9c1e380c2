//! The coupled drill against the findings of the paper's section V and the physics of layered
//! rock (issue 4, "Must show").

#[path = "control_support.rs"]
mod support;

use support::drill;
use tophammer::drill_string::{DrillStringModel, DrillStringParams};
use tophammer::impact::{run_impact, ImpactParams, IMPACT_GROUP};
use tophammer::record::Recorder;
use tophammer::rock::{RockLayer, RockProfile};
use tophammer::scenario::Scenario;
use tophammer::simulator::{DrillSummary, DRILL_GROUP, STRAIN_GROUP};

fn paper() -> Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper.toml");
    Scenario::load(&path, &[]).unwrap()
}

fn run(sc: &Scenario) -> (DrillSummary, Recorder) {
    let d = drill(sc);
    let mut st = d.initial_state().unwrap();
    let mut rec = Recorder::in_memory();
    let s = d
        .run(&mut st, &sc.drilling, &mut rec, None, |_| {})
        .unwrap();
    (s, rec)
}

fn mean_after(rec: &Recorder, ch: &str, t0: f64) -> f64 {
    let t = rec.time(DRILL_GROUP).unwrap();
    let y = rec.column(DRILL_GROUP, ch).unwrap();
    let v: Vec<f64> = t
        .iter()
        .zip(y)
        .filter(|(t, _)| **t >= t0)
        .map(|(_, y)| *y)
        .collect();
    v.iter().sum::<f64>() / v.len() as f64
}

fn uniform(k: f64, d: f64, factor: f64) -> RockProfile {
    RockProfile {
        layers: vec![RockLayer {
            from_m: 0.0,
            to_m: 100.0,
            k_axial_n_per_m: Some(k),
            d_axial_n_s_per_m: Some(d),
            penetration_factor: factor,
            ..Default::default()
        }],
        ..Default::default()
    }
}

#[test]
fn more_boundary_damping_lowers_the_plunger_velocity_at_the_same_inputs() {
    // Fig. 10: "increasing the damping value decreases the velocity when the drill control
    // parameters remain the same". 0.4 s runs (the feed settles in about 0.1 s); mean feed
    // speed over the last 0.2 s with d and 1.5 d. Eq. 29's damping b1 is the boundary d, so the
    // steady speed scales about as 1/d: require a drop of more than 20 %.
    let mut sc = paper();
    sc.drilling.duration_s = 0.4;
    sc.drilling.strain_period_s = 1e-4;
    let d0 = 4.63e6;
    sc.rock_profile = uniform(300e6, d0, 1.0);
    let (_, r1) = run(&sc);
    sc.rock_profile = uniform(300e6, 1.5 * d0, 1.0);
    let (_, r2) = run(&sc);
    let (v1, v2) = (
        mean_after(&r1, "feed.v", 0.2),
        mean_after(&r2, "feed.v", 0.2),
    );
    assert!(v1 > 0.0, "the feed must advance ({v1} m/s)");
    assert!(
        v2 < 0.8 * v1,
        "feed speed {:.3} m/min at d, {:.3} m/min at 1.5 d: expected a drop of more than 20 %",
        v1 * 60.0,
        v2 * 60.0
    );
}

#[test]
fn fig7_boundary_change_alters_the_wave_only_after_it_has_reached_the_bit() {
    // Fig. 7: k2 = 1.05 k1, d2 = 0.9998 d1. Before the wave reflected at the bit returns to the
    // gauge at (2 L - x)/c (1.0 ms for x = 1.55 m) the two stress waves must be nearly the same
    // (causality). After it they differ
    // by what 1D impedance theory predicts: the boundary impedance Z_b = d + k/(i w) changes by
    // about dk/w + dd, so the reflection coefficient R = (Z_b - Z)/(Z_b + Z) changes by
    // 2 Z dZ_b/(Z_b + Z)^2; at the pulse's main frequency (2.5 kHz for 200 us) that is 1.4e-5.
    // The measured change must lie within a factor of 4 of that estimate. (With the paper's
    // d = 27 Z_bit the dashpot dominates: the Fig. 7 change is invisible, see docs/model.md.)
    let p = DrillStringParams::default();
    let mut p2 = p.clone();
    p2.boundary.k_axial_n_per_m *= 1.05;
    p2.boundary.d_axial_n_s_per_m *= 0.9998;
    let run_one = |p: &DrillStringParams| {
        let m = DrillStringModel::new(p).unwrap();
        let mut rec = Recorder::in_memory();
        run_impact(&m, &ImpactParams::default(), &mut rec, None).unwrap();
        (
            rec.time(IMPACT_GROUP).unwrap().to_vec(),
            rec.column(IMPACT_GROUP, "string.gauge_0.stress")
                .unwrap()
                .to_vec(),
        )
    };
    let (t, a) = run_one(&p);
    let (_, b) = run_one(&p2);
    let peak = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let c = p.rod.wave_speed();
    let t_back = (2.0 * p.total_length() - p.gauge_positions_m[0]) / c;
    let (mut before, mut after) = (0.0f64, 0.0f64);
    for i in 0..t.len() {
        let d = (a[i] - b[i]).abs();
        if t[i] < t_back - 50e-6 {
            before = before.max(d);
        } else if t[i] < t_back + 300e-6 {
            after = after.max(d);
        }
    }
    let z = p.bit.impedance();
    let zb = p.boundary.d_axial_n_s_per_m;
    let w = 2.0 * std::f64::consts::PI * 2.5e3;
    let dzb = 0.05 * p.boundary.k_axial_n_per_m / w + 2e-4 * zb;
    let estimate = 2.0 * z * dzb / (zb + z).powi(2);
    // A truncated modal model is not strictly causal: the boundary shifts every mode a little,
    // so the waves differ by < 1e-5 of the peak before the reflection returns (measured 5.7e-6),
    // a quarter of the change the reflection brings (measured 2.4e-5, estimate 2.8e-5).
    assert!(
        before < 1e-5 * peak && after > 2.0 * before,
        "difference before the reflection returns: {:.3e} of peak, after: {:.3e}",
        before / peak,
        after / peak
    );
    assert!(
        after > estimate / 4.0 * peak && after < 4.0 * estimate * peak,
        "difference after the reflection: {:.3e} of peak, 1D estimate {estimate:.3e}",
        after / peak
    );
}

#[test]
fn harder_rock_drills_slower_and_reflects_more_energy() {
    // Soft rock: a softer, less damped boundary and a higher penetration factor; hard rock the
    // opposite. 0.4 s runs (about 20 blows).
    let mut sc = paper();
    sc.drilling.duration_s = 0.4;
    sc.drilling.strain_period_s = 1e-4;
    sc.rock_profile = uniform(100e6, 1.5e6, 1.3);
    let (soft, _) = run(&sc);
    sc.rock_profile = uniform(600e6, 8e6, 0.7);
    sc.drilling.exchange_period_s = 5e-5; // the hard rock's damping needs H <= 9.7e-5 s
    let (hard, _) = run(&sc);
    assert!(
        hard.penetration_rate_m_per_min < 0.8 * soft.penetration_rate_m_per_min,
        "penetration {:.3} m/min hard vs {:.3} m/min soft",
        hard.penetration_rate_m_per_min,
        soft.penetration_rate_m_per_min
    );
    assert!(
        hard.rock_work_fraction < soft.rock_work_fraction - 0.05,
        "fraction of the work delivered to the rock: hard {:.3}, soft {:.3}",
        hard.rock_work_fraction,
        soft.rock_work_fraction
    );
}

#[test]
fn a_layer_boundary_shows_in_penetration_rate_and_strain_at_its_depth() {
    // Soft rock down to 8 mm, hard below, 1 mm transition. The depth is recorded at 1 kHz; the
    // penetration rate (finite difference over 20 ms) must drop by more than 20 % within 3 mm of
    // the boundary, and the per-blow tensile peak of the gauge stress (the reflection from the
    // boundary) must change by more than 10 % between the blows before and after.
    let mut sc = paper();
    sc.drilling.duration_s = 0.8;
    sc.drilling.strain_period_s = 2e-6;
    let depth_b = 0.008;
    sc.rock_profile = RockProfile {
        layers: vec![
            RockLayer {
                from_m: 0.0,
                to_m: depth_b,
                k_axial_n_per_m: Some(100e6),
                d_axial_n_s_per_m: Some(1.5e6),
                penetration_factor: 1.3,
                ..Default::default()
            },
            RockLayer {
                from_m: depth_b,
                to_m: 10.0,
                k_axial_n_per_m: Some(600e6),
                d_axial_n_s_per_m: Some(8e6),
                penetration_factor: 0.7,
                ..Default::default()
            },
        ],
        transition_m: 0.001,
        ..Default::default()
    };
    sc.drilling.exchange_period_s = 5e-5; // the hard layer's damping needs H <= 9.7e-5 s
    let (sum, rec) = run(&sc);
    assert!(
        sum.final_depth_m > depth_b + 0.003,
        "the run must cross the boundary (depth {})",
        sum.final_depth_m
    );
    assert!(
        sum.boundary_updates >= 1,
        "the string must follow the new rock"
    );
    let t = rec.time(DRILL_GROUP).unwrap();
    let z = rec.column(DRILL_GROUP, "depth").unwrap();
    let rate = |i: usize| (z[i + 20] - z[i]) / (t[i + 20] - t[i]);
    let i_b = z.iter().position(|&d| d >= depth_b).unwrap();
    let i_before = z.iter().position(|&d| d >= depth_b - 0.003).unwrap();
    let i_after = z.iter().position(|&d| d >= depth_b + 0.002).unwrap();
    let (r0, r1) = (rate(i_before.saturating_sub(20)), rate(i_after));
    assert!(
        r1 < 0.8 * r0,
        "penetration rate {:.3} m/min before, {:.3} m/min after the boundary at {depth_b} m",
        r0 * 60.0,
        r1 * 60.0
    );
    // The reflection from the bit returns to the gauge (2 L - x)/c = 1.0 ms after each blow's
    // incident wave: its compressive peak follows the boundary, R = (d - Z)/(d + Z) = 0.80 soft,
    // 0.96 hard. Mean over the blows 0.1 s either side of the crossing; expect > 8 % change.
    let t_b = t[i_b];
    let ts = rec.time(STRAIN_GROUP).unwrap();
    let s = rec.column(STRAIN_GROUP, "string.gauge_0.stress").unwrap();
    let f = rec.column(STRAIN_GROUP, "percussion.force").unwrap();
    let starts: Vec<f64> = (1..f.len())
        .filter(|&i| f[i] > 0.0 && f[i - 1] <= 0.0)
        .map(|i| ts[i])
        .collect();
    let reflection = |tb: f64| {
        ts.iter()
            .zip(s)
            .filter(|(t, _)| (tb + 0.8e-3..tb + 1.4e-3).contains(*t))
            .fold(0.0f64, |m, (_, v)| m.min(*v))
    };
    let mean_refl = |t0: f64, t1: f64| {
        let v: Vec<f64> = starts
            .iter()
            .filter(|t| (t0..t1).contains(*t))
            .map(|&t| reflection(t))
            .collect();
        assert!(!v.is_empty(), "no blows in [{t0}, {t1}]");
        v.iter().sum::<f64>() / v.len() as f64
    };
    let before = mean_refl(t_b - 0.12, t_b - 0.01);
    let after = mean_refl(t_b + 0.03, t_b + 0.15);
    assert!(
        (after - before).abs() > 0.08 * before.abs(),
        "compressive peak of the bit reflection {:.1} MPa before vs {:.1} MPa after the boundary",
        before / 1e6,
        after / 1e6
    );
}

#[test]
fn the_same_scenario_gives_bit_identical_results() {
    let mut sc = paper();
    sc.drilling.duration_s = 0.05;
    let (s1, r1) = run(&sc);
    let (s2, r2) = run(&sc);
    assert_eq!(s1, s2, "summaries differ");
    for (g, ch) in [
        (STRAIN_GROUP, "string.gauge_0.strain"),
        (DRILL_GROUP, "feed.p_a"),
        (DRILL_GROUP, "rotation.speed"),
    ] {
        let (a, b) = (r1.column(g, ch).unwrap(), r2.column(g, ch).unwrap());
        assert_eq!(a.len(), b.len());
        assert!(
            a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()),
            "{ch} differs between runs"
        );
    }
}

#[test]
fn re_projecting_the_string_only_past_5_percent_of_boundary_change_changes_the_results_little() {
    // The paper scenario's bit-boundary damping rises by 5 % from 0.3 s to 0.5 s. Re-projected
    // at every 0.1 % of change (as before 2026-12-12) against the default 5 %, the difference
    // acting as the bit-end force -(dk u_b + dd v_b). The explicit force is a fixed-point
    // iteration with gain |dd / d_m| <= 0.05 on the damper-dominated bit node, so the two must
    // agree closely: gauge stress to 1e-3 of its peak, rock energy to 1e-4, depth to 1e-6.
    let mut sc = paper();
    sc.drilling.duration_s = 0.5;
    sc.drilling.strain_period_s = 1e-5;
    let (a, ra) = run(&sc);
    assert_eq!(sc.drilling.boundary_update_rel, 0.05, "the default");
    sc.drilling.boundary_update_rel = 1e-3;
    let (b, rb) = run(&sc);
    assert!(
        b.boundary_updates > 20 * a.boundary_updates.max(1),
        "fine re-projection must re-project much more often: {} vs {}",
        b.boundary_updates,
        a.boundary_updates
    );
    let (sa, sb) = (
        ra.column(STRAIN_GROUP, "string.gauge_0.stress").unwrap(),
        rb.column(STRAIN_GROUP, "string.gauge_0.stress").unwrap(),
    );
    let peak = sb.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let diff = sa
        .iter()
        .zip(sb)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    assert!(
        diff < 1e-3 * peak,
        "gauge stress differs by {diff:.3e} Pa (peak {peak:.3e} Pa)"
    );
    let rel = |x: f64, y: f64| (x - y).abs() / y.abs();
    assert!(
        rel(a.rock_energy_j, b.rock_energy_j) < 1e-4,
        "rock energy {} vs {} J",
        a.rock_energy_j,
        b.rock_energy_j
    );
    assert!(
        rel(a.final_depth_m, b.final_depth_m) < 1e-6,
        "depth {} vs {} m",
        a.final_depth_m,
        b.final_depth_m
    );
}

#[test]
fn halving_the_exchange_interval_changes_the_results_little() {
    // Coupling error: the explicit hold of the rock loads over H. From H = 0.1 ms to 0.05 ms the
    // mean penetration rate and rotation speed must agree to 1 % (first-order hold error at a
    // steady operating point is small against the 6 ms feed time constant).
    let mut sc = paper();
    sc.drilling.duration_s = 0.3;
    sc.drilling.strain_period_s = 1e-4;
    let (a, _) = run(&sc);
    sc.drilling.exchange_period_s = 5e-5;
    let (b, _) = run(&sc);
    let rel = |x: f64, y: f64| (x - y).abs() / y.abs();
    assert!(
        rel(a.penetration_rate_m_per_min, b.penetration_rate_m_per_min) < 0.01,
        "penetration {:.4} vs {:.4} m/min",
        a.penetration_rate_m_per_min,
        b.penetration_rate_m_per_min
    );
    assert!(
        rel(a.mean_rotation_speed_rpm, b.mean_rotation_speed_rpm) < 0.01,
        "rotation {:.2} vs {:.2} rpm",
        a.mean_rotation_speed_rpm,
        b.mean_rotation_speed_rpm
    );
}

#[test]
fn a_blow_on_the_string_at_rest_does_the_work_of_its_incident_energy() {
    // A force F(t) on the free end of a bar of impedance Z does the work integral F^2 dt / Z
    // while no reflection has come back. The default 200 us pulse ends long before the
    // reflection from the bit returns to the drill end (1.26 ms), so the work on the FE string
    // must equal the closed form to 0.5 % (mesh dispersion of the 20 us ramps).
    let p = DrillStringParams::default();
    let m = DrillStringModel::new(&p).unwrap();
    let imp = ImpactParams::default();
    let mut rec = Recorder::in_memory();
    let s = run_impact(&m, &imp, &mut rec, None).unwrap();
    let n = 100_000;
    let h = imp.pulse.duration() / n as f64;
    let e: f64 = (0..n)
        .map(|i| imp.pulse.force((i as f64 + 0.5) * h).powi(2) * h)
        .sum::<f64>()
        / p.rod.impedance();
    assert!(
        ((s.blow_energy_j - e) / e).abs() < 0.005,
        "work {:.2} J, incident energy {e:.2} J",
        s.blow_energy_j
    );
}

#[test]
fn percussion_work_per_blow_in_the_drill_is_near_the_incident_energy() {
    // In the drill the drill end is not free when a blow comes: the feed force holds it and the
    // waves of earlier blows still ring in the lightly damped string (0.4 % at the first axial
    // mode), so the work per blow differs from the free-end integral F^2 dt / Z. It must stay
    // within [0.7, 1.1] of it, and the first blow (string at rest but for the feed force) within
    // 2 %.
    let mut sc = paper();
    sc.drilling.duration_s = 0.2;
    let mut perc_params = sc.percussion.clone();
    perc_params.rod_area_m2 = sc.drill_string.rod.area_m2;
    let perc = tophammer::percussion::Percussion::new(perc_params).unwrap();
    let q = sc.drilling.commands.percussion_flow_m3_per_s.value_at(0.1);
    let pp = sc.drilling.commands.percussion_pressure_pa.value_at(0.1);
    let e = perc.incident_energy_j(q, pp, sc.drill_string.rod.impedance());
    let (s, _) = run(&sc);
    assert!(s.blows >= 5, "blows {}", s.blows);
    let ratio = s.percussion_work_per_blow_j / e;
    assert!(
        (0.7..=1.1).contains(&ratio),
        "work per blow {:.1} J, incident energy of the pulse {e:.1} J (ratio {ratio:.3})",
        s.percussion_work_per_blow_j
    );
    sc.drilling.duration_s = 1.0 / perc.frequency_hz(q) * 0.9;
    let (first, _) = run(&sc);
    assert_eq!(first.blows, 1);
    assert!(
        ((first.percussion_work_per_blow_j - e) / e).abs() < 0.02,
        "first blow {:.1} J vs {e:.1} J",
        first.percussion_work_per_blow_j
    );
}

/// The contact law in the coupled loop (`rock.bit_contact`, rock/contact.rs), on the paper
/// scenario with every axial mode (which the unilateral law needs) for 0.03 s (two blows):
/// - until the linear law first pulls on the bit, both laws record the same gauge strain and
///   boundary force bit for bit (in compression they are the same law);
/// - under the unilateral law the recorded rock force never pulls (>= 0, exactly: the law is a
///   max(0, .)), while under the linear law it does (the paper's boundary pulls after the
///   blow's reflection), and both count the time of poor contact.
#[test]
fn the_coupled_loop_applies_the_contact_law_at_every_step() {
    let base = [
        "drilling.duration_s=0.03",
        "drilling.strain_period_s=1e-6",
        "drill_string.modes.axial=95",
    ];
    let law = |name: &str| {
        let mut o = base.to_vec();
        let set = format!("rock.bit_contact=\"{name}\"");
        o.push(&set);
        support::run(&support::scenario("paper.toml", &o))
    };
    let (s_lin, r_lin) = law("linear");
    let (s_uni, r_uni) = law("unilateral");
    let f_lin = r_lin
        .column(STRAIN_GROUP, "string.bit.boundary_force")
        .unwrap();
    let f_uni = r_uni
        .column(STRAIN_GROUP, "string.bit.boundary_force")
        .unwrap();
    let g_lin = r_lin.column(STRAIN_GROUP, "string.gauge_0.strain").unwrap();
    let g_uni = r_uni.column(STRAIN_GROUP, "string.gauge_0.strain").unwrap();
    assert_eq!(f_lin.len(), f_uni.len());
    // The FE string's dispersion sends a small precursor ahead of the wave, and round-off puts
    // the bit at -1e-11 N from the first step, where the unilateral law already acts; until the
    // linear law pulls by more than 1 N the two records must agree to 1 N of force (2.5e-6 of
    // the blow's force at the bit, about 4e5 N) and 1e-9 of strain (about 1e-6 of the blow's
    // 1e-3 peak strain).
    let first_pull = f_lin
        .iter()
        .position(|&f| f < -1.0)
        .expect("linear law pulls");
    let f_peak = f_lin.iter().fold(0.0f64, |m, f| m.max(*f));
    assert!(f_peak > 1e5, "the blow compresses the rock: {f_peak}");
    let (mut df, mut dg) = (0.0f64, 0.0f64);
    for i in 0..first_pull {
        df = df.max((f_lin[i] - f_uni[i]).abs());
        dg = dg.max((g_lin[i] - g_uni[i]).abs());
    }
    eprintln!("first pull at row {first_pull}; before it |df| <= {df:e} N, |dg| <= {dg:e}");
    assert!(
        first_pull > 100 && df < 1.0 && dg < 1e-9,
        "{first_pull} {df} {dg}"
    );
    assert!(
        f_uni.iter().all(|&f| f >= 0.0),
        "the unilateral rock never pulls"
    );
    assert!(
        f_lin.iter().any(|&f| f < -1e3),
        "the linear boundary pulls by kN"
    );
    assert!(s_lin.poor_contact_time_s > 0.0 && s_uni.poor_contact_time_s > 0.0);
    assert_eq!(s_lin.blows, s_uni.blows);
}

/// The quiet spans evaluated from tables of held steps (`HeldSteps`, the default) against
/// stepping the string at every step, over the paper scenario's first 0.45 s: 27 blows, the
/// boundary damping first that of the string model (no bit force) and from 0.3 s varying
/// (the boundary's remainder as a bit force that changes at every step). Twice: one gauge at
/// 1 MHz (every row from the span's pass over the states), and five gauges at 500 kHz (the
/// recorded rows evaluated when due, more than one dispatch holds).
/// The two differ only by rounding (the tables' powers against repeated steps: about 1e-14
/// per span, growing slowly over 4500 spans), so every recorded value must agree to 1e-9 of
/// its channel's peak and the summaries to 1e-9; the poor-contact time counts steps with a
/// tensile boundary force, which rounding can flip only at a zero crossing: a few steps.
#[test]
fn held_steps_in_quiet_spans_agree_with_stepping_the_string() {
    for (period, gauges) in [(1e-6, vec![1.55]), (2e-6, vec![1.55, 0.5, 1.0, 2.0, 2.5])] {
        let mut sc = paper();
        sc.drilling.duration_s = 0.45;
        sc.drilling.strain_period_s = period;
        sc.drill_string.gauge_positions_m = gauges.clone();
        let go = |held: bool| {
            let d = drill(&sc).with_held_steps(held);
            let mut st = d.initial_state().unwrap();
            let mut rec = Recorder::in_memory();
            let s = d
                .run(&mut st, &sc.drilling, &mut rec, None, |_| {})
                .unwrap();
            (s, rec)
        };
        let (a, ra) = go(true);
        let (b, rb) = go(false);
        assert_eq!(a.blows, b.blows);
        assert!(a.blows >= 25, "{} blows", a.blows);
        // most steps are quiet: between blows, outside the gauge's wave windows
        assert_eq!(b.held_steps, 0);
        assert!(
            a.held_steps > 350_000,
            "{} of 450 000 steps held",
            a.held_steps
        );
        let mut channels = vec![
            "string.bit.boundary_force".to_string(),
            "percussion.force".to_string(),
        ];
        for i in 0..gauges.len() {
            channels.push(format!("string.gauge_{i}.strain"));
            channels.push(format!("string.gauge_{i}.stress"));
        }
        let rows = (0.45 / period).round() as usize + 1;
        for ch in &channels {
            let (x, y) = (
                ra.column(STRAIN_GROUP, ch).unwrap(),
                rb.column(STRAIN_GROUP, ch).unwrap(),
            );
            assert_eq!(x.len(), y.len(), "{ch}: rows");
            assert_eq!(x.len(), rows, "{ch}: one row per {period} s");
            let peak = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let diff = x
                .iter()
                .zip(y)
                .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
            assert!(
                peak > 0.0 && diff <= 1e-9 * peak,
                "{ch}: {diff:e} of {peak:e}"
            );
        }
        assert_eq!(
            ra.time(STRAIN_GROUP).unwrap(),
            rb.time(STRAIN_GROUP).unwrap()
        );
        let rel = |x: f64, y: f64| (x - y).abs() <= 1e-9 * y.abs().max(1e-300);
        for (name, x, y) in [
            ("rock energy", a.rock_energy_j, b.rock_energy_j),
            (
                "percussion energy",
                a.percussion_energy_j,
                b.percussion_energy_j,
            ),
            ("depth", a.final_depth_m, b.final_depth_m),
            (
                "peak stress",
                a.peak_gauge_stress_pa,
                b.peak_gauge_stress_pa,
            ),
            (
                "window energy ratio",
                a.window_energy_ratio,
                b.window_energy_ratio,
            ),
        ] {
            assert!(rel(x, y), "{name}: {x} with held steps, {y} stepped");
        }
        assert!(
            b.poor_contact_time_s > 1e-3,
            "the bit force is tensile at times"
        );
        assert!(
            (a.poor_contact_time_s - b.poor_contact_time_s).abs() <= 5e-6,
            "poor contact {} vs {} s",
            a.poor_contact_time_s,
            b.poor_contact_time_s
        );
        // the drill group (hydraulics) does not see the string: identical
        let (x, y) = (
            ra.column(DRILL_GROUP, "feed.p_a").unwrap(),
            rb.column(DRILL_GROUP, "feed.p_a").unwrap(),
        );
        assert_eq!(x, y);
    }
}
