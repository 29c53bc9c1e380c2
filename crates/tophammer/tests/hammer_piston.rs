//! The percussion piston striking the drill end (docs/model/hammer.md), against 1-D wave
//! theory: the pulse of a piston of the rod's impedance, the stepped pulse and rebound of
//! pistons of other impedances, and the blow's energy balance, on the wave string (exact on
//! its grid) and on the FE modal string (every axial mode, no damping).

#[path = "wave_support.rs"]
mod wave_support;

use tophammer::drill_string::{DrillStringModel, WaveString};
use tophammer::hammer::PistonParams;
use tophammer::impact::{run_impact_on, ImpactParams, ImpactString, ImpactSummary, IMPACT_GROUP};
use tophammer::record::Recorder;
use wave_support::uniform_rod;

const V0: f64 = 10.0;

/// The paper's uniform rod on its boundary, every axial mode, no damping.
fn rod() -> DrillStringModel {
    uniform_rod(300e6, 4.63e6)
}

/// The impact of a piston of `area_ratio` times the rod's area (same steel, 0.5 m) at
/// [`V0`], over `duration_s`, every step recorded: the summary and the contact forces.
fn blow<S: ImpactString>(s: &S, area_ratio: f64, duration_s: f64) -> (ImpactSummary, Vec<f64>) {
    let piston = PistonParams {
        area_m2: 17e-4 * area_ratio,
        ..Default::default()
    };
    let p = ImpactParams {
        piston: Some(piston),
        impact_velocity_m_per_s: V0,
        duration_s,
        sample_period_s: 1e-6,
        ..Default::default()
    };
    let mut rec = Recorder::in_memory();
    let sum = run_impact_on(s, &p, &mut rec, None).unwrap();
    let f = rec.column(IMPACT_GROUP, "string.drill_end.force").unwrap();
    (sum, f.to_vec())
}

/// Z = E A / c of the rod \[N s/m\] and the piston's round trip on the 1 us grid, in steps.
fn rod_z_and_round_trip(m: &DrillStringModel) -> (f64, usize) {
    let c = m.params.rod.wave_speed();
    (
        m.params.rod.impedance(),
        (2.0 * 0.5 / (c * 1e-6)).round() as usize,
    )
}

/// `kinetic_in = E_string + W_rock + contact loss + E_piston,end` (no damping): the string's
/// energy from its own state, the rock's work the trapezoid of its power; the contact loss
/// at most `loss_max` of the energy struck.
fn assert_blow_energy_conserved(sum: &ImpactSummary, what: &str, loss_max: f64) {
    let p = sum.piston.as_ref().unwrap();
    let out = sum.string_energy_end_j + sum.rock_energy_j + p.contact_loss_j + p.energy_end_j;
    // 0.1 %: the rock work's trapezoid at the string's steps, (w dt)^2/12 of it at the pulse's
    // frequencies (below 1e-6), and the FE string's exact ZOH steps; a missing term is 10 %+
    let tol = 1e-3 * p.kinetic_energy_in_j;
    assert!(
        (out - p.kinetic_energy_in_j).abs() <= tol,
        "{what}: string {} + rock {} + contact loss {} + piston {} = {out} J, expected the \
         piston's kinetic energy {} J, tol {tol} J",
        sum.string_energy_end_j,
        sum.rock_energy_j,
        p.contact_loss_j,
        p.energy_end_j,
        p.kinetic_energy_in_j
    );
    assert!(
        p.contact_loss_j.abs() <= loss_max * p.kinetic_energy_in_j,
        "{what}: contact loss {} J, expected at most {loss_max} of the input",
        p.contact_loss_j
    );
}

/// Levels of `f` over whole round trips of `n` steps: `expect[j]` over trip `j`, then 0.
fn assert_stepped_pulse(f: &[f64], n: usize, expect: &[f64], tol: f64, what: &str) {
    // f[0] is the initial row; the force of step k is row k + 1
    for (k, fk) in f[1..].iter().enumerate() {
        let e = expect.get(k / n).copied().unwrap_or(0.0);
        assert!(
            (fk - e).abs() <= tol,
            "{what}: contact force over step {k} {fk} N, expected {e} N, tol {tol} N"
        );
    }
}

#[test]
fn a_piston_of_the_rods_impedance_gives_a_rectangular_pulse_z_v_over_2_of_length_2l_over_c() {
    let m = rod();
    let s = WaveString::new(&m.params).unwrap();
    let (z, n) = rod_z_and_round_trip(&m);
    let (sum, f) = blow(&s, 1.0, 0.8e-3);
    // the method of characteristics is exact on its grid: rounding only
    assert_stepped_pulse(&f, n, &[z * V0 / 2.0], 1e-9 * z * V0, "equal impedance");
    let v_end = sum.piston.as_ref().unwrap().velocity_end_m_per_s;
    assert!(
        v_end.abs() <= 1e-9 * V0,
        "equal impedance: the piston's velocity after the blow {v_end} m/s, expected 0, tol 1e-8"
    );
    // the first contact starts with no gap and the contact closes each step exactly
    assert_blow_energy_conserved(&sum, "wave string, equal impedance", 1e-9);
}

#[test]
fn pistons_of_other_impedances_give_the_stepped_pulse_and_rebound_of_1d_theory() {
    let m = rod();
    let s = WaveString::new(&m.params).unwrap();
    let (z, n) = rod_z_and_round_trip(&m);
    for ratio in [0.5, 2.0] {
        let zp = ratio * z;
        let r = (zp - z) / (zp + z);
        let f0 = z * zp * V0 / (z + zp);
        // a lighter piston separates after one round trip (r < 0), a heavier pushes on
        let levels: Vec<f64> = if r < 0.0 {
            vec![f0]
        } else {
            (0..4).map(|j| f0 * r.powi(j)).collect()
        };
        let (sum, f) = blow(&s, ratio, levels.len() as f64 * n as f64 * 1e-6 + 0.2e-3);
        let what = format!("Z_p/Z = {ratio}");
        let f_cut: Vec<f64> = f.iter().take(levels.len() * n + 1).copied().collect();
        assert_stepped_pulse(&f_cut, n, &levels, 1e-9 * z * V0, &what);
        if r < 0.0 {
            let v = sum.piston.as_ref().unwrap().velocity_end_m_per_s;
            let expect = V0 * r;
            assert!(
                (v - expect).abs() <= 1e-9 * V0,
                "{what}: rebound velocity {v} m/s, expected v0 (Z_p - Z)/(Z_p + Z) = {expect} \
                 m/s, tol 1e-8 m/s"
            );
        }
        assert_blow_energy_conserved(&sum, &what, 1e-9);
    }
}

#[test]
fn on_the_fe_string_the_piston_pulse_and_rebound_approach_1d_theory() {
    let m = rod();
    let (z, n) = rod_z_and_round_trip(&m);
    for (ratio, rebound) in [(1.0, 0.0), (0.5, -1.0 / 3.0)] {
        let (sum, f) = blow(&m.reduced, ratio, 0.8e-3);
        let what = format!("FE string, Z_p/Z = {ratio}");
        let zp = ratio * z;
        let f0 = z * zp * V0 / (z + zp);
        let mean = f[1..=n].iter().sum::<f64>() / n as f64;
        // the mesh (h = 1.7 cm) rings at the sharp fronts (docs/model/dispersion.md); the
        // mean over the pulse is within 1 % of the continuous rod's
        assert!(
            (mean - f0).abs() <= 1e-2 * f0,
            "{what}: mean contact force over 2 L_p/c {mean} N, expected {f0} N, tol 1 %"
        );
        let v = sum.piston.as_ref().unwrap().velocity_end_m_per_s;
        assert!(
            (v - rebound * V0).abs() <= 2e-2 * V0,
            "{what}: piston velocity after the blow {v} m/s, expected {} m/s, tol 2 % of v0",
            rebound * V0
        );
        // the mesh's ringing may touch the piston again across a gap: 1 % at most
        assert_blow_energy_conserved(&sum, &what, 1e-2);
    }
}
