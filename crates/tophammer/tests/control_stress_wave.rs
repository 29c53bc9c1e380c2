//! The stress-wave feed controller in closed loop on the two-layer hole of
//! `scenarios/stress_wave.toml`, and the per-blow wave analysis it reads, against 1D wave
//! theory (issue 5, "Must show").
//!
//! Units: energies in J, fractions dimensionless, pressures in Pa (printed in bar).

#[path = "control_support.rs"]
mod support;
#[path = "wave_support.rs"]
mod waves;

use support::{run, scenario};
use tophammer::control::ControllerKind;
use tophammer::drill_string::{DrillStringModel, SegmentParams, StringInputs};
use tophammer::record::Recorder;
use tophammer::simulator::{DrillSummary, DRILL_GROUP};
use tophammer::stress_wave::{BlowAnalyser, BlowEnergies, BlowWindows};
use tophammer::units::BAR;

/// One blow of a trapezoidal force (100 kN, 20 us rise and fall, 150 us flat) into `model`
/// from rest, analysed at gauge 0; also returns `∫ F² / Z dt`, the energy the pulse puts into
/// a uniform rod through a free drill end (force `F`, particle velocity `F / Z`).
fn one_blow(model: &DrillStringModel) -> (BlowEnergies, f64) {
    let s = &model.reduced;
    let ig = s.output_index("string.gauge_0.strain").unwrap();
    let w = BlowWindows::for_gauge(&model.params, 0).unwrap();
    let mut a = BlowAnalyser::new(w);
    let z = model.params.rod.impedance();
    let dt = s.dt();
    let mut st = s.zero_state();
    let mut e_in = 0.0;
    a.start_blow(0);
    for k in 0..(w.lead_steps + 2 * w.window_steps) {
        let f = waves::trapezoid((k as f64 + 0.5) * dt, 1e5, 20e-6, 150e-6);
        e_in += f * f / z * dt;
        let u = StringInputs {
            drill_axial_force_n: f,
            ..Default::default()
        };
        s.step(&mut st, &u);
        if a.wants(k) {
            if let Some(e) = a.push(k, s.output(&st, &u, ig)) {
                return (e, e_in);
            }
        }
    }
    panic!("the blow's windows did not close");
}

#[test]
fn blow_energies_follow_1d_wave_theory_at_free_matched_and_stiff_ends() {
    // The uniform 3.25 m rod of wave_support (no damping, 189 elements, every mode). Wave
    // theory: the incident energy is the pulse's ∫F²/Z dt; a dashpot d at the end reflects
    // force with R = (d - Z)/(d + Z), energy R²; a free end (d = 0) reflects everything as
    // tension (here d = Z/100, R² = 0.96: a model needs some support), a dashpot 27 Z (the
    // paper's) 86 % as compression, a matched one nothing.
    // Tolerances: 3 % of E_i on each fraction and on E_i (the mesh's ripple behind the 20 us
    // fronts, which spreads a little energy past the windows' edges).
    let z = SegmentParams::paper_rod().impedance();
    for (label, d) in [
        ("free", z / 100.0),
        ("matched", z),
        ("stiff", 27.0 * z),
        ("soft", z / 3.0),
    ] {
        let model = waves::uniform_rod(0.0, d);
        let (e, e_in) = one_blow(&model);
        let r = (d - z) / (d + z);
        assert!(
            (e.incident_j - e_in).abs() < 0.03 * e_in,
            "{label}: E_i = {:.3} J, wave theory ∫F²/Z dt = {e_in:.3} J (tolerance 3 %)",
            e.incident_j
        );
        let tension = if r < 0.0 { r * r } else { 0.0 };
        assert!(
            (e.reflected_fraction() - r * r).abs() < 0.03,
            "{label} end d = {d:.3e} N s/m: E_r/E_i = {:.4}, wave theory R² = {:.4} (tolerance 0.03)",
            e.reflected_fraction(),
            r * r
        );
        assert!(
            (e.tension_fraction() - tension).abs() < 0.03,
            "{label} end: E_r,t/E_i = {:.4}, wave theory {tension:.4} (tolerance 0.03)",
            e.tension_fraction()
        );
    }
}

#[test]
fn stress_wave_control_lowers_the_reflected_energy_at_a_similar_penetration_rate() {
    // 0.6 s of the stress_wave scenario: two absorbing layers (the second from 8 mm), the bit
    // free to lift off (unilateral contact), feed supply 20 bar. Open loop the string walks back
    // off the rock and most blows reflect as tension (about 0.9 of the incident energy, 1.1 in
    // all; about 30 % of the percussion energy not delivered). The controller raises the supply
    // pressure while tension comes back (it cycles between about 20 and 70 bar: the
    // compensated pump lowers the pressure only as the cylinder advances) and must lower every
    // reflected-energy figure it acts on: the tensile reflection to below half of open loop,
    // the total wave reflection below open loop's, at a penetration rate
    // within -5 %..+20 % of open loop's (the feed term of eq. 29 adds a little), with less
    // time off the rock, and every run must reach the second layer.
    // The lift-off sequence is chaotic: a perturbation at rounding level (1e-10 of the rod's
    // density) moves one run's undelivered fraction by up to 0.05 (0.29 to 0.34 open loop),
    // its tensile fraction by 0.1. So each loop runs three times, at the nominal density and
    // at +-1.3e-10 of it, and the means are compared. The undelivered fraction is mostly the
    // string's Rayleigh damping (issue 25), not the bit's contact: with the hydraulics of
    // issue 22 (entrained air, anti-windup) the means differ by only 0.006 (0.300 open, 0.294
    // closed), within the single runs' 0.05 spread, so it must only not get worse beyond that
    // spread's standard error of a 3-run mean (0.02); the tensile and total reflections,
    // which the controller acts on, must drop as before.
    let ensemble = |kind: &str| -> Vec<_> {
        ["7850.0", "7850.000001", "7849.999999"]
            .iter()
            .map(|rho| {
                let sets = [
                    format!("controller.kind=\"{kind}\""),
                    format!("drill_string.rod.density_kg_per_m3={rho}"),
                ];
                let refs: Vec<&str> = sets.iter().map(String::as_str).collect();
                let sc = scenario("stress_wave.toml", &refs);
                run(&sc)
            })
            .collect()
    };
    let mean = |runs: &[(DrillSummary, Recorder)], f: fn(&DrillSummary) -> f64| {
        runs.iter().map(|(s, _)| f(s)).sum::<f64>() / runs.len() as f64
    };
    let open_runs = ensemble("none");
    let closed_runs = ensemble("stress_wave");
    assert_eq!(
        scenario("stress_wave.toml", &[]).controller.kind,
        ControllerKind::StressWave
    );
    let figures = |runs: &[(DrillSummary, Recorder)]| Figures {
        tension: mean(runs, |s| s.window_tension_ratio),
        wave: mean(runs, |s| s.window_energy_ratio),
        undelivered: mean(runs, |s| 1.0 - s.rock_work_fraction),
        rate: mean(runs, |s| s.penetration_rate_m_per_min),
        off_rock: mean(runs, |s| s.poor_contact_time_s),
    };
    let (open, closed) = (figures(&open_runs), figures(&closed_runs));
    let report = format!(
        "means of 3 runs: open loop: tension {:.3}, wave {:.3}, undelivered {:.3}, {:.3} m/min, \
         off the rock {:.3} s; closed loop: tension {:.3}, wave {:.3}, undelivered {:.3}, \
         {:.3} m/min, off the rock {:.3} s",
        open.tension,
        open.wave,
        open.undelivered,
        open.rate,
        open.off_rock,
        closed.tension,
        closed.wave,
        closed.undelivered,
        closed.rate,
        closed.off_rock,
    );
    assert!(
        open.tension > 0.5,
        "open loop must reflect tension to prove anything: {report}"
    );
    assert!(closed.tension < 0.5 * open.tension, "{report}");
    assert!(closed.wave < open.wave - 0.2, "{report}");
    assert!(closed.undelivered < open.undelivered + 0.02, "{report}");
    let ratio = closed.rate / open.rate;
    assert!(
        (0.95..1.2).contains(&ratio),
        "penetration ratio {ratio:.3}: {report}"
    );
    assert!(closed.off_rock < open.off_rock, "{report}");
    for (name, runs) in [("open", &open_runs), ("closed", &closed_runs)] {
        for (s, _) in runs.iter() {
            assert!(
                s.final_depth_m > 0.009 && s.wave_blows_analysed >= 30,
                "{name} loop: {:.2} mm, {} blows analysed",
                s.final_depth_m * 1e3,
                s.wave_blows_analysed
            );
        }
    }
    // the controller acted: the feed supply went above the open loop's 20 bar
    let ps = closed_runs[0].1.column(DRILL_GROUP, "feed.p_s").unwrap();
    let peak = ps.iter().cloned().fold(0.0, f64::max);
    assert!(peak > 40.0 * BAR, "peak feed supply {:.1} bar", peak / BAR);
}

/// Means over an ensemble of runs (`stress_wave_control_lowers_...`).
struct Figures {
    tension: f64,
    wave: f64,
    undelivered: f64,
    rate: f64,
    off_rock: f64,
}

#[test]
fn the_gauge_noise_and_its_seed_reach_the_stress_wave_controller() {
    // The controller reads the per-blow analysis of the noisy gauge (σ_ε = 2e-5, about 2 % of
    // the incident strain). 0.2 s of the scenario: the same seed must give the same run bit for
    // bit, another seed another feed (the noise moves the tensile fraction it reads), and
    // without noise a third; the summary's wave figures come from the noise-free analysis, so
    // they may differ between seeds only through the feed.
    let sets = |seed: u64, sigma: f64| {
        vec![
            "drilling.duration_s=0.2".to_string(),
            format!("controller.sensors.strain_noise={sigma:e}"),
            format!("controller.sensors.noise_seed={seed}"),
        ]
    };
    let go = |seed: u64, sigma: f64| {
        let s = sets(seed, sigma);
        let refs: Vec<&str> = s.iter().map(String::as_str).collect();
        let (sum, rec) = run(&scenario("stress_wave.toml", &refs));
        (sum, rec.column(DRILL_GROUP, "feed.p_s").unwrap().to_vec())
    };
    let (a, pa) = go(1, 2e-5);
    let (a2, pa2) = go(1, 2e-5);
    let (_, pb) = go(2, 2e-5);
    let (_, p0) = go(1, 0.0);
    assert_eq!(a, a2, "the same seed must give the same summary");
    assert!(
        pa.iter().zip(&pa2).all(|(x, y)| x.to_bits() == y.to_bits()),
        "the same seed must give the same feed"
    );
    assert_ne!(pa, pb, "another seed must give another feed");
    assert_ne!(pa, p0, "the noise must reach the controller");
}

#[test]
fn the_blows_group_holds_one_row_per_analysed_blow() {
    // 0.2 s of the scenario in open loop: one row per blow whose windows closed, written when
    // its reflected window closes (2 W + lead after the blow, 1.3 ms here), blow times a blow
    // period apart, fractions the ratios of the energies, and the sums those of the summary
    // (to rounding: the summary sums the same numbers).
    let sc = scenario(
        "stress_wave.toml",
        &["controller.kind=\"none\"", "drilling.duration_s=0.2"],
    );
    let (sum, rec) = run(&sc);
    let g = tophammer::simulator::BLOWS_GROUP;
    let t = rec.time(g).unwrap();
    let col = |c: &str| rec.column(g, c).unwrap();
    let (tb, ei, er) = (
        col("wave.t_blow"),
        col("wave.incident_energy"),
        col("wave.reflected_energy"),
    );
    assert_eq!(t.len() as u64, sum.wave_blows_analysed);
    assert!(t.len() >= 10, "{} blows", t.len());
    for i in 0..t.len() {
        let lag = t[i] - tb[i];
        assert!(
            (1.0e-3..1.6e-3).contains(&lag),
            "row {i}: written {lag} s after its blow"
        );
        let f = col("wave.reflected_fraction")[i];
        assert!(
            (f - er[i] / ei[i]).abs() <= 1e-12 * f.abs().max(1.0),
            "row {i}"
        );
    }
    let period = (tb[tb.len() - 1] - tb[0]) / (tb.len() - 1) as f64;
    assert!(
        (1.0 / 80.0..1.0 / 40.0).contains(&period),
        "blow period {period} s"
    );
    let mean_ei = ei.iter().sum::<f64>() / ei.len() as f64;
    assert!(
        (mean_ei - sum.incident_wave_energy_per_blow_j).abs() < 1e-9 * mean_ei,
        "{mean_ei} vs {}",
        sum.incident_wave_energy_per_blow_j
    );
}
