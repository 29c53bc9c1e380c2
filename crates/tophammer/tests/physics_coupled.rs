//! The coupled drill tied to the laws of its parts (issue 26): checks on the paper scenario's
//! own run at its operating point, each against a balance or a closed form written from the
//! documented parameters (docs/model/hydraulics.md, "Parameters"), not from the model's
//! constants.
//!
//! - The string: the drill-end force is the feed thrust plus the percussion. Between blows (the
//!   percussion off) the gauge reads `-F_feed/(EA)`; over whole blow periods the momentum of the
//!   string is bounded, so the mean bit force and the mean gauge force `-EA ε` both equal the
//!   mean drill-end force `F_feed + J f` (`J` the impulse of a blow, `f` the blow rate).
//! - The feed cylinder (eq. 12, 70/50 mm): `m ẍ = p_A A_A − p_B A_B − F_f(v) − F_rock` and
//!   `Q_A = A_A ẋ + V_A ṗ_A / B`; the return flow `−Q_B` through the valve's B→T path by the
//!   orifice law (eq. 5, 40 L/min at 10 bar, `p_TR` = 0.1 bar).
//! - The rotation (eqs. 9-10, 400 cm^3/rev): `T_M = Δp V_M`, `J ω̇ = T_M − T_load − b ω`, the
//!   B→T return by the orifice law (100 L/min at 10 bar); the rock's load is eq. (30)'s steady
//!   law at the run's speed and its feed force eq. (29)'s at the run's feed speed.
//! - The wave windows at the mid-rod gauge: in an undamped string the first blow's incident
//!   wave energy is the pulse's `∫F² dt / Z`, and incident minus reflected energy is the work
//!   done on the rock.

#[path = "control_support.rs"]
mod support;

use std::f64::consts::PI;
use std::sync::OnceLock;

use support::scenario;
use tophammer::percussion::Percussion;
use tophammer::record::Recorder;
use tophammer::rock::{RockInputs, RockModel};
use tophammer::scenario::Scenario;
use tophammer::simulator::{DrillSummary, DRILL_GROUP, STRAIN_GROUP};

/// A recorded coupled run: its summary and the columns of its groups.
struct Run {
    summary: DrillSummary,
    rec: Recorder,
}

impl Run {
    /// Runs `sc` through the one helper of the coupled tests (`control_support::run`, the
    /// single place that calls the coupled drill's API).
    fn of(sc: &Scenario) -> Self {
        let (summary, rec) = support::run(sc);
        Self { summary, rec }
    }
    fn time(&self, group: &str) -> &[f64] {
        self.rec.time(group).unwrap()
    }
    fn column(&self, group: &str, channel: &str) -> &[f64] {
        self.rec
            .column(group, channel)
            .unwrap_or_else(|| panic!("no channel {group}/{channel}"))
    }
}

/// Start times of the blows in a recorded percussion force (rising edges from zero).
fn blow_starts(t: &[f64], force: &[f64]) -> Vec<f64> {
    (1..force.len())
        .filter(|&i| force[i] > 0.0 && force[i - 1] <= 0.0)
        .map(|i| t[i])
        .collect()
}

/// Mean of `y` over the samples with `t` in `[t0, t1)`.
fn mean_over(t: &[f64], y: &[f64], t0: f64, t1: f64) -> f64 {
    let (s, n) = t
        .iter()
        .zip(y)
        .filter(|(t, _)| (t0..t1).contains(*t))
        .fold((0.0, 0usize), |(s, n), (_, y)| (s + y, n + 1));
    assert!(n > 0, "no samples in [{t0}, {t1})");
    s / n as f64
}

const BAR: f64 = 1e5;
const LPM: f64 = 1e-3 / 60.0;
/// The feed cylinder 70/50-2700 (section II.E): piston and annulus areas \[m^2\].
const A_A: f64 = PI * 0.070 * 0.070 / 4.0;
const A_B: f64 = PI * (0.070 * 0.070 - 0.050 * 0.050) / 4.0;
/// The rotation motor: 400 cm^3/rev \[m^3/rad\].
const V_M: f64 = 400e-6 / (2.0 * PI);
/// Where the paper scenario drills steadily: the feed and rotation have settled (spin-up and
/// feed start take under 0.1 s), the rock's damping is constant until 0.3 s.
const STEADY: (f64, f64) = (0.15, 0.3);

/// The paper scenario over 0.3 s, the drill group at every exchange (0.1 ms), the strain
/// group every 2 us: shared by the tests of this file.
fn paper_scenario() -> Scenario {
    scenario(
        "paper.toml",
        &[
            "drilling.duration_s=0.3",
            "drilling.drill_period_s=1e-4",
            "drilling.strain_period_s=2e-6",
        ],
    )
}

fn paper_run() -> &'static Run {
    static RUN: OnceLock<Run> = OnceLock::new();
    RUN.get_or_init(|| Run::of(&paper_scenario()))
}

fn assert_close(what: &str, measured: f64, expected: f64, tol: f64, why: &str) {
    assert!(
        (measured - expected).abs() <= tol,
        "{what}: measured {measured:.6e}, expected {expected:.6e}, tolerance {tol:.3e} ({why})"
    );
}

/// Samples `i` of the drill group inside the steady window with both neighbours (for central
/// differences).
fn steady_rows(run: &Run) -> Vec<usize> {
    let t = run.time(DRILL_GROUP);
    (1..t.len() - 1)
        .filter(|&i| (STEADY.0..STEADY.1).contains(&t[i]))
        .collect()
}

fn central_difference(run: &Run, ch: &str, i: usize) -> f64 {
    let (t, y) = (run.time(DRILL_GROUP), run.column(DRILL_GROUP, ch));
    (y[i + 1] - y[i - 1]) / (t[i + 1] - t[i - 1])
}

/// Eq. (5): the orifice law of a path with `Q_nom` at `dp_nom`, transition `p_tr`, opening `u`.
fn orifice_flow(q_nom: f64, dp_nom: f64, p_tr: f64, u: f64, dp: f64) -> f64 {
    let c = q_nom / dp_nom.sqrt();
    if dp.abs() >= p_tr {
        c * u * dp.signum() * dp.abs().sqrt()
    } else {
        c * u * dp / (2.0 * p_tr.sqrt()) * (3.0 - dp.abs() / p_tr)
    }
}

#[test]
fn mean_bit_and_gauge_forces_equal_feed_thrust_plus_blow_impulse_times_rate() {
    let sc = paper_scenario();
    let run = paper_run();
    let ts = run.time(STRAIN_GROUP);
    let starts = blow_starts(ts, run.column(STRAIN_GROUP, "percussion.force"));
    // whole blow periods, from the second blow (the feed is still starting at the first)
    let (first, last) = (2, starts.len() - 1);
    assert!(last > first + 4, "{} blows in 0.3 s", starts.len());
    let (t0, t1) = (starts[first], starts[last]);
    let n_blows = (last - first) as f64;
    let mut pp = sc.percussion.clone();
    pp.rod_area_m2 = sc.drill_string.rod.area_m2;
    let perc = Percussion::new(pp).unwrap();
    let c = &sc.drilling.commands;
    let (q, p) = (
        c.percussion_flow_m3_per_s.value_at(t0),
        c.percussion_pressure_pa.value_at(t0),
    );
    let impulse = perc.amplitude_n(q, p) * perc.profile_integral_s();
    // the blow rate over the window, against the percussion's frequency (0.1 %: the
    // window's ends are blow starts, quantised to the recording period)
    let rate = n_blows / (t1 - t0);
    assert_close(
        "blow rate [Hz]",
        rate,
        perc.frequency_hz(q),
        1e-3 * rate,
        "window ends quantised to 2 us",
    );
    let f_feed = mean_over(
        run.time(DRILL_GROUP),
        run.column(DRILL_GROUP, "feed.rock_force"),
        t0,
        t1,
    );
    let f_drill = f_feed + impulse * rate;
    let f_bit = mean_over(
        ts,
        run.column(STRAIN_GROUP, "string.bit.boundary_force"),
        t0,
        t1,
    );
    let ea = sc.drill_string.rod.youngs_modulus_pa * sc.drill_string.rod.area_m2;
    let f_gauge = -ea
        * mean_over(
            ts,
            run.column(STRAIN_GROUP, "string.gauge_0.strain"),
            t0,
            t1,
        );
    // The momentum of the string (or of its part up to the gauge) at the window's ends, over
    // the window: at the start of a blow the string moves at the feed speed plus the ringing
    // of the last blow (of the order of 0.05 m/s on 46 kg: 2 N s over 0.27 s, 10 N); the
    // 2 us rectangle rule of pulses with 20 us fronts adds about 0.1 % (measured: 0.06 % at
    // the bit, 0.01 % at the gauge). Tolerance 0.5 % of the mean drill-end force; with the
    // feed force's sign reversed the means differ by 2 F_feed (190 %).
    let tol = 5e-3 * f_drill;
    eprintln!(
        "feed {f_feed:.1} N + impulse {impulse:.3} N s x {rate:.3} Hz = {f_drill:.1} N; \
         mean bit force {f_bit:.1} N, gauge force {f_gauge:.1} N"
    );
    let why = "momentum at the window's ends, rectangle rule";
    assert_close("mean bit force [N]", f_bit, f_drill, tol, why);
    assert_close("mean gauge force -EA eps [N]", f_gauge, f_drill, tol, why);
    // the feed thrust matters: it is a good part of the balance
    assert!(
        f_feed > 0.5 * impulse * rate,
        "feed thrust {f_feed:.0} N against percussion {:.0} N: the test would not see its sign",
        impulse * rate
    );
}

#[test]
fn between_blows_the_gauge_reads_minus_the_feed_force_over_ea() {
    // No percussion: the drill-end force is the feed thrust alone, slowly varying (the feed
    // settles in about 0.1 s), so the string follows quasi-statically.
    let sc = scenario(
        "paper.toml",
        &[
            "drilling.duration_s=0.2",
            "drilling.drill_period_s=1e-4",
            "drilling.strain_period_s=1e-4",
            "drilling.commands.percussion_flow_m3_per_s={constant=0.0}",
        ],
    );
    let run = Run::of(&sc);
    assert_eq!(run.summary.blows, 0, "no blow without percussion flow");
    let rod = &sc.drill_string.rod;
    let ea = rod.youngs_modulus_pa * rod.area_m2;
    let (td, f) = (
        run.time(DRILL_GROUP),
        run.column(DRILL_GROUP, "feed.rock_force"),
    );
    let (ts, eps) = (
        run.time(STRAIN_GROUP),
        run.column(STRAIN_GROUP, "string.gauge_0.strain"),
    );
    let mut worst = 0.0f64;
    let mut f_max = 0.0f64;
    for (i, &t) in ts.iter().enumerate() {
        if t < 0.1 {
            continue;
        }
        // the feed force held over the exchange interval in which this sample was taken
        let j = td.partition_point(|&x| x < t - 1e-9).saturating_sub(1);
        let f_now = f[j];
        f_max = f_max.max(f_now);
        worst = worst.max((-ea * eps[i] - f_now).abs());
    }
    assert!(f_max > 1e3, "the feed must push: {f_max} N");
    eprintln!("gauge force against feed force: largest difference {worst:.2} N of {f_max:.0} N");
    // Static: -EA eps = F exactly, but for the geometric stiffness (N/EA = 4e-5) and the
    // string's quasi-static lag behind a force that changes by < 0.1 % per ms (its first mode
    // is at 400 Hz): 0.5 % of the force.
    let tol = 5e-3 * f_max;
    assert!(
        worst <= tol,
        "gauge force -EA eps against the feed force: largest difference {worst:.1} N after \
         0.1 s, tolerance {tol:.1} N (0.5 % of {f_max:.0} N)"
    );
}

#[test]
fn feed_cylinder_obeys_its_force_and_flow_balance_at_the_operating_point() {
    let sc = paper_scenario();
    let run = paper_run();
    let cyl = &sc.circuits.params.feed.cylinder;
    let fr = &cyl.friction;
    let col = |ch: &str| run.column(DRILL_GROUP, ch);
    let (pa, pb, v, x) = (
        col("feed.p_a"),
        col("feed.p_b"),
        col("feed.v"),
        col("feed.x"),
    );
    let (f_rock, qa, qb, spool) = (
        col("feed.rock_force"),
        col("feed.q_a"),
        col("feed.q_b"),
        col("feed.spool"),
    );
    let rows = steady_rows(run);
    for &i in &rows {
        assert!(
            v[i] > 0.0,
            "the feed advances at t = {}",
            run.time(DRILL_GROUP)[i]
        );
        // eq. 13 in steady sliding (the bristles settled): Stribeck curve plus viscous
        let g = fr.coulomb_force_n
            + (fr.static_force_n - fr.coulomb_force_n)
                * (-(v[i] / fr.stribeck_velocity_m_per_s).powi(2)).exp();
        let friction = g + fr.viscous_coefficient_n_s_per_m * v[i];
        let hydraulic = pa[i] * A_A - pb[i] * A_B;
        let inertia = cyl.moving_mass_kg * central_difference(run, "feed.v", i);
        // m a from a central difference over 0.2 ms of a speed that varies on the 10 Hz
        // compensator mode: 1e-4 of the mode's inertia force; the tolerance is 0.5 % of the
        // hydraulic force (friction's bristle dynamics and the ZOH of the rock force).
        assert_close(
            "feed: p_A A_A - p_B A_B - F_f - F_rock - m a [N]",
            hydraulic - friction - f_rock[i] - inertia,
            0.0,
            5e-3 * hydraulic.abs(),
            "eq. 12-13 with bore 70 mm, rod 50 mm",
        );
        // eq. 12a: the inflow fills the swept volume and compresses the chamber
        let v_a = A_A * x[i] + cyl.dead_volume_a_m3;
        let q_expected =
            A_A * v[i] + v_a / cyl.bulk_modulus_pa * central_difference(run, "feed.p_a", i);
        assert_close(
            "feed: Q_A [m^3/s]",
            qa[i],
            q_expected,
            5e-3 * qa[i].abs(),
            "eq. 12a, rates by central differences",
        );
        // B -> T through the valve (zero lap: opening = spool), tank at 0 Pa; the annulus
        // drop is a few kPa, inside the laminar branch (p_TR = 0.1 bar)
        let q_bt = orifice_flow(40.0 * LPM, 10.0 * BAR, 0.1 * BAR, spool[i], pb[i]);
        assert_close(
            "feed: return flow -Q_B [m^3/s]",
            -qb[i],
            q_bt,
            1e-6 * q_bt.abs() + 1e-12,
            "eq. 5 and 7: the state's own algebraic flow",
        );
    }
    assert!(rows.len() > 1000, "{} steady rows", rows.len());
}

#[test]
fn rotation_obeys_its_torque_balance_and_the_rock_law_at_the_operating_point() {
    let sc = paper_scenario();
    let run = paper_run();
    let motor = &sc.circuits.params.rotation.motor;
    let rock = RockModel::new(sc.rock.clone()).unwrap();
    let col = |ch: &str| run.column(DRILL_GROUP, ch);
    let t = run.time(DRILL_GROUP);
    let (pa, pb, w, torque, load) = (
        col("rotation.p_a"),
        col("rotation.p_b"),
        col("rotation.speed"),
        col("rotation.torque"),
        col("rotation.rock_torque"),
    );
    let (qb, fpa, fpb, v, f_rock, depth) = (
        col("rotation.q_b"),
        col("feed.p_a"),
        col("feed.p_b"),
        col("feed.v"),
        col("feed.rock_force"),
        col("depth"),
    );
    let u_rot = sc.drilling.commands.rotation_valve.value_at(0.1);
    for i in steady_rows(run) {
        // eq. 10 with the documented displacement
        let t_m = (pa[i] - pb[i]) * V_M;
        assert_close(
            "rotation: T_M [N m]",
            torque[i],
            t_m,
            1e-9 * t_m.abs(),
            "eq. 10",
        );
        // J w' = T_M - T_load - b w (documented J = 0.15 kg m^2, b = 0.5 N m s/rad)
        let jw = 0.15 * central_difference(run, "rotation.speed", i);
        assert_close(
            "rotation: T_M - T_load - b w - J w' [N m]",
            t_m - load[i] - 0.5 * w[i] - jw,
            0.0,
            2e-3 * t_m.abs(),
            "central difference over 0.2 ms, ZOH of the load torque",
        );
        assert!(
            (motor.inertia_kg_m2, motor.viscous_friction_n_m_s_per_rad) == (0.15, 0.5),
            "the documented J and b"
        );
        // the rock is passive: its load resists the rotation (power T_load w > 0)
        assert!(
            load[i] * w[i] > 0.0,
            "rock load torque {:.1} N m at {:.2} rad/s: the rock must resist the rotation",
            load[i],
            w[i]
        );
        // B -> T of the rotation valve (zero lap, spool at the command): turbulent at ~10 bar
        let q_bt = orifice_flow(100.0 * LPM, 10.0 * BAR, 0.1 * BAR, u_rot, pb[i]);
        assert_close(
            "rotation: return flow -Q_B [m^3/s]",
            -qb[i],
            q_bt,
            1e-6 * q_bt.abs(),
            "eq. 5 and 7",
        );
        // the rock: the load torque and feed force are the values at which eqs. (30) and
        // (29) in steady state give the run's rotation and feed speeds
        let props = sc.rock_profile.at(depth[i], t[i]);
        let inp = RockInputs {
            q_perc_m3_per_s: col("percussion.flow")[i],
            p_perc_pa: col("percussion.pressure")[i],
            feed_dp_pa: fpa[i] - fpb[i],
            motor_torque_n_m: load[i],
        };
        let thrust = RockInputs {
            feed_dp_pa: f_rock[i] / sc.rock.feed_force_area_m2,
            motor_torque_n_m: torque[i],
            ..inp
        };
        // tanh(w / 2 rad/s) regularises the standstill torque: 1 - 1e-8 at 20 rad/s; both
        // inverses are closed forms: 1e-6 relative
        for (what, law, run_value, why) in [
            (
                "eq. 30 steady speed at the load torque [rad/s]",
                rock.steady_rotation_speed(&inp, &props),
                w[i],
                "the load is eq. 30 solved for the torque",
            ),
            (
                "eq. 29 steady rate at the rock's feed force [m/s]",
                rock.steady_penetration_rate(&thrust, &props),
                v[i],
                "the rock force is eq. 29 solved for the feed pressure",
            ),
        ] {
            assert_close(what, law, run_value, 1e-6 * run_value.abs(), why);
        }
    }
}

#[test]
fn first_blow_wave_energies_close_with_the_pulse_and_the_rock_work() {
    // An undamped string (Rayleigh off), one blow struck at t = 0, its incident and reflected
    // windows at the mid-rod gauge (1.55 m: W = 2 x / c = 0.6 ms, the echo from the bit
    // arrives one W after the incident wave; both closed at x/c - W/8 + 2 W = 1.43 ms). The
    // run ends at 1.8 ms, before the echo, reflected again at the drill end, returns to the
    // bit (3 L/c = 1.89 ms): the rock work is that of the first arrival alone.
    let sc = scenario(
        "paper.toml",
        &[
            "drilling.duration_s=0.0018",
            "drilling.strain_period_s=1e-5",
            "drill_string.rayleigh.alpha_per_s=0.0",
            "drill_string.rayleigh.beta_s=0.0",
        ],
    );
    let run = Run::of(&sc);
    let s = &run.summary;
    assert_eq!(
        (s.blows, s.wave_blows_analysed),
        (1, 1),
        "one blow analysed"
    );
    let mut pp = sc.percussion.clone();
    pp.rod_area_m2 = sc.drill_string.rod.area_m2;
    let perc = Percussion::new(pp).unwrap();
    let c = &sc.drilling.commands;
    let e_pulse = perc.incident_energy_j(
        c.percussion_flow_m3_per_s.value_at(0.0),
        c.percussion_pressure_pa.value_at(0.0),
        sc.drill_string.rod.impedance(),
    );
    let e_i = s.incident_wave_energy_per_blow_j;
    let e_r = s.window_energy_ratio * e_i;
    eprintln!(
        "pulse {e_pulse:.2} J, E_i {e_i:.2} J, E_r {e_r:.2} J, rock work {:.2} J",
        s.rock_energy_j
    );
    // energy flux E A c eps^2 of a one-directional wave: the incident window holds the whole
    // pulse (200 us in 600 us); mesh dispersion of the 20 us fronts: 2 %
    assert_close(
        "incident wave energy [J]",
        e_i,
        e_pulse,
        0.02 * e_pulse,
        "1D energy flux, mesh dispersion",
    );
    // No damping: what the reflected window misses of the incident energy went into the rock
    // (the boundary's work, the feed's share of it is < 0.1 J) or still rings between the
    // gauge and the bit (the bit's echoes decay by 0.424 per 58 us round trip): 1 % of E_i
    // (measured 0.2 %).
    assert_close(
        "E_i - E_r against the rock work [J]",
        e_i - e_r,
        s.rock_energy_j,
        0.01 * e_i,
        "energy conservation in the undamped rod",
    );
}
