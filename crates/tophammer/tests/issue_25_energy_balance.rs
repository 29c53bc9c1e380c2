//! The coupled run's energy balance, its run-time check, and the summary figures that must not
//! depend on where a run ends or what it records (issue 25; the balance check of issue 15).
//!
//! The balance: the work done on the string, by the percussion force and the feed force at the
//! drill end, goes into the rock (the bit-rock boundary's spring and damper), into Rayleigh
//! damping, or stays in the string:
//! `W_perc + W_feed = W_rock + D_Rayleigh + E_string`.

#[path = "control_support.rs"]
mod support;

use support::{run, scenario};
use tophammer::control::CommandValues;
use tophammer::drill_string::Family;
use tophammer::error::SimError;
use tophammer::simulator::Stepper;

#[test]
fn energy_balance_without_damping_dissipates_nothing() {
    // With Rayleigh damping off, nothing in the string dissipates: what the work done on the
    // string leaves after the rock's work and the string's energy must be zero. The work terms
    // are exact for the held (ZOH) inputs; the rock work is the trapezoid of f_c v_b at the
    // 1 us step, whose error is of the order of (w dt)^2 / 12 of the bit's power at its
    // frequencies: 1e-6 of the percussion work (the audit measured 2.5e-7 per blow).
    let sc = scenario(
        "paper.toml",
        &[
            "drilling.duration_s=0.05",
            "drilling.strain_period_s=1e-3",
            "drill_string.rayleigh.alpha_per_s=0",
            "drill_string.rayleigh.beta_s=0",
        ],
    );
    let (s, _) = run(&sc);
    assert!(s.blows >= 3, "{} blows", s.blows);
    let w = s.percussion_energy_j;
    assert!(
        s.rayleigh_dissipation_j.abs() <= 1e-6 * w,
        "Rayleigh dissipation without damping {:.4e} J, expected 0 +- 1e-6 of W_perc = {w:.4} J \
         (W_feed {:.4} J, W_rock {:.4} J, E_string {:.4} J)",
        s.rayleigh_dissipation_j,
        s.feed_work_j,
        s.rock_energy_j,
        s.string_energy_j
    );
    // the whole balance, term by term, closes by the same amount; the static correction's
    // numerical loss (O(dt): 4e-4 to 5e-4 of the work at 1 us) is named, not hidden
    let closing =
        w + s.feed_work_j - s.rock_energy_j - s.string_energy_j - s.static_correction_loss_j;
    assert!(
        closing.abs() <= 1e-6 * w,
        "W_perc + W_feed - W_rock - E_string = {closing:.4e} J, expected 0 +- {:.3e} J",
        1e-6 * w
    );
}

#[test]
fn energy_balance_with_table_i_damping_splits_the_work_into_named_fractions() {
    // Table I's damping: most of the work is dissipated in the string, the rock takes a part,
    // and the three fractions of the work done on the string add up to 1 (to rounding, 1e-12).
    let sc = scenario(
        "paper.toml",
        &["drilling.duration_s=0.05", "drilling.strain_period_s=1e-3"],
    );
    let (s, _) = run(&sc);
    let loss = s.static_correction_loss_j / (s.percussion_energy_j + s.feed_work_j);
    let sum =
        s.rock_work_fraction + s.rayleigh_dissipation_fraction + s.string_energy_fraction + loss;
    assert!(
        (sum - 1.0).abs() < 1e-12,
        "rock {:.4} + Rayleigh {:.4} + string {:.4} = {sum:.15}, expected 1 +- 1e-12",
        s.rock_work_fraction,
        s.rayleigh_dissipation_fraction,
        s.string_energy_fraction
    );
    assert!(
        s.rayleigh_dissipation_fraction > 0.3 && s.rock_work_fraction > 0.05,
        "Rayleigh {:.3}, rock {:.3}: with beta = 1.56e-6 s the string dissipates most",
        s.rayleigh_dissipation_fraction,
        s.rock_work_fraction
    );
}

/// The paper scenario (constant rock) advanced to `t` \[s\] through `Drill::advance`, then the
/// string's axial velocities multiplied by `kick`, then advanced to `t + 2.3 ms`.
fn advance_with_kick(t: f64, kick: f64) -> Result<f64, SimError> {
    let sc = scenario(
        "paper.toml",
        &["drilling.duration_s=0.02", "rock_profile.d_multiplier=1.0"],
    );
    let drill = sc.drill().unwrap();
    let mut stepper = Stepper::new(&drill).unwrap();
    let mut state = drill.initial_state().unwrap();
    let cmds: CommandValues = sc.drilling.commands.values_at(0.0);
    drill.advance(&mut stepper, &mut state, &cmds, t, &mut (), None)?;
    let model = drill.base_string();
    let (q, qd) = model
        .reduced_coordinates(&state.string, Family::Axial)
        .unwrap();
    let kicked: Vec<f64> = qd.iter().map(|v| kick * v).collect();
    model
        .set_reduced_coordinates(&mut state.string, Family::Axial, &q, &kicked)
        .unwrap();
    drill.advance(&mut stepper, &mut state, &cmds, t + 2.3e-3, &mut (), None)?;
    Ok(state.totals.balance.t_s)
}

#[test]
fn energy_created_from_nothing_stops_the_run_as_failed() {
    // Fault injection: at 10.2 ms, between two exchange intervals, the string's velocities are
    // multiplied by 30 (energy appears that no force did work for). The balance check must
    // stop the run with an error that names the energy balance within its check period
    // (1 ms): by 11.1 ms.
    let e = advance_with_kick(0.0102, 30.0).unwrap_err();
    assert!(
        matches!(&e, SimError::Runaway { quantity, t, .. }
            if quantity.contains("energy balance") && *t <= 0.0111),
        "expected the energy balance to stop the run by 11.1 ms: {e}"
    );
}

#[test]
fn an_undisturbed_run_passes_the_balance_check_at_every_millisecond() {
    // The same run with a kick of 1 (nothing injected) goes on: the checks to 12 ms find
    // nothing (paper scenario, Table I damping, a blow at 0 and at 16.7 ms).
    let t = advance_with_kick(0.0102, 1.0).unwrap();
    assert!(t > 0.0119, "balance last checked at {t} s, expected 12 ms");
}

#[test]
fn a_run_stops_at_its_duration_when_the_exchange_period_does_not_divide_it() {
    // 10.05 ms with H = 0.1 ms: the last interval is cut to 50 us; the run ends at 10.05 ms,
    // to the string's step (1 us), not at 10.1 ms.
    let sc = scenario(
        "paper.toml",
        &[
            "drilling.duration_s=0.01005",
            "drilling.strain_period_s=1e-4",
        ],
    );
    let (s, rec) = run(&sc);
    assert!(
        (s.simulated_s - 0.01005).abs() < 0.5e-6,
        "simulated {} s, expected 0.01005 s +- 0.5 us",
        s.simulated_s
    );
    let t = rec.time("strain").unwrap();
    let last = *t.last().unwrap();
    assert!(last <= 0.01005 + 0.5e-6, "last strain row at {last} s");
}

#[test]
fn peak_gauge_stress_is_the_same_whatever_the_recording_period() {
    // Peaks come from every string step: recording at 2 us or at 1 ms gives the same peak,
    // bit for bit (it used to be -236.2 against -232.0 MPa).
    let peak = |period: &str| {
        let sc = scenario(
            "paper.toml",
            &[
                "drilling.duration_s=0.02",
                &format!("drilling.strain_period_s={period}"),
            ],
        );
        run(&sc).0.peak_gauge_stress_pa
    };
    let (fine, coarse) = (peak("2e-6"), peak("1e-3"));
    assert!(fine < -1e8, "peak {fine} Pa");
    assert_eq!(
        fine.to_bits(),
        coarse.to_bits(),
        "peak gauge stress {fine} Pa at 2 us against {coarse} Pa at 1 ms"
    );
}

#[test]
fn steady_state_figures_leave_out_the_spin_up_and_cover_their_window() {
    // The rotation spins up over about 0.3 s (time constant 0.155 s): the whole-run standard
    // deviation of the speed is that spin-up (39 rpm over 1 s in the audit); in the window
    // from drilling.steady_state_from_s = 0.3 s to the end it is a small fraction of it. The
    // window's penetration rate is the depth gained in it over its length: checked against
    // the drill group's depth record (1 ms rows at the window's ends, 1e-9 relative).
    let sc = scenario(
        "paper.toml",
        &[
            "drilling.duration_s=0.4",
            "drilling.strain_period_s=1e-3",
            "drilling.steady_state_from_s=0.3",
        ],
    );
    let (s, rec) = run(&sc);
    assert_eq!(s.steady_from_s, 0.3);
    assert!(
        s.steady_rotation_speed_std_rpm < 0.1 * s.rotation_speed_std_rpm,
        "speed std {:.4} rpm in [0.3, 0.4] s against {:.3} rpm over the run",
        s.steady_rotation_speed_std_rpm,
        s.rotation_speed_std_rpm
    );
    let t = rec.time("drill").unwrap();
    let depth = rec.column("drill", "depth").unwrap();
    let k0 = t.iter().position(|&x| x >= 0.3 - 1e-9).unwrap();
    // the last row is at 0.399 s; the end's depth is the summary's final depth
    let rate = (s.final_depth_m - depth[k0]) / (s.simulated_s - t[k0]) * 60.0;
    assert!(
        (s.steady_penetration_rate_m_per_min - rate).abs() <= 1e-9 * rate,
        "steady penetration rate {} m/min against {rate} m/min from the depth record",
        s.steady_penetration_rate_m_per_min
    );
    assert!(
        s.steady_mean_rotation_speed_rpm > s.mean_rotation_speed_rpm,
        "steady mean speed {:.2} rpm, whole run {:.2} rpm (spin-up included)",
        s.steady_mean_rotation_speed_rpm,
        s.mean_rotation_speed_rpm
    );
}
