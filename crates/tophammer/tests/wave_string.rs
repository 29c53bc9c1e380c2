//! The wave string (method of characteristics, issue 20) against the closed forms of 1D wave
//! theory: arrival at x/c, the impedance step's reflection and transmission, a dashpot end's
//! and a spring end's reflection, the energy balance, and the superposition the implicit bit
//! law relies on.
//!
//! The model is exact for a drill-end force held over each step (a piecewise-constant wave),
//! so the closed forms hold to round-off: tolerances are 1e-12 of the amplitude (a few hundred
//! additions of rounded values), unless said otherwise.
//!
//! Units: forces in N, strain dimensionless (tension positive), time in s.

use tophammer::drill_string::{
    BoundaryParams, DrillStringParams, SegmentParams, StringInputs, StringModel, WaveString,
};
use tophammer::impact::PulseSpec;
#[path = "wave_support.rs"]
mod support;
use support::no_damping;

/// Round-off tolerance relative to the amplitude (see the module doc).
const ROUND_OFF: f64 = 1e-12;

/// A steel segment of `length` and `area`.
fn steel(length: f64, area: f64) -> SegmentParams {
    SegmentParams {
        length_m: length,
        area_m2: area,
        ..SegmentParams::paper_rod()
    }
}

/// Undamped string: `rod`, `bit`, the bit end on `(k, d)`, gauges at `gauges`.
fn string(rod: SegmentParams, bit: SegmentParams, k: f64, d: f64, gauges: &[f64]) -> WaveString {
    let p = DrillStringParams {
        rod,
        bit,
        boundary: BoundaryParams {
            k_axial_n_per_m: k,
            d_axial_n_s_per_m: d,
            ..BoundaryParams::default()
        },
        rayleigh: no_damping(),
        gauge_positions_m: gauges.to_vec(),
        ..DrillStringParams::default()
    };
    WaveString::new(&p).expect("valid wave string")
}

/// Runs `n` steps with the drill-end force `force(k)` held over step `k`; returns output
/// `channel` after each step.
fn run(s: &WaveString, n: usize, force: impl Fn(usize) -> f64, channel: &str) -> Vec<f64> {
    let i = s
        .output_index(channel)
        .unwrap_or_else(|| panic!("no output {channel}"));
    let mut st = s.zero_state();
    (0..n)
        .map(|k| {
            let u = StringInputs {
                drill_axial_force_n: force(k),
                ..Default::default()
            };
            s.step(&mut st, &u);
            s.output(&st, &u, i)
        })
        .collect()
}

fn assert_close(what: &str, measured: f64, expected: f64, tol: f64) {
    assert!(
        (measured - expected).abs() <= tol,
        "{what}: measured {measured:e}, expected {expected:e}, tolerance {tol:e}"
    );
}

#[test]
fn a_front_arrives_at_x_over_c_within_one_step_with_strain_minus_f_over_ea() {
    let x = 1.55;
    let rod = SegmentParams::paper_rod();
    let s = string(rod.clone(), SegmentParams::paper_bit(), 0.0, 4.63e6, &[x]);
    let f = 1e5;
    let y = run(&s, 600, |_| f, "string.gauge_0.strain");
    let first = y.iter().position(|&e| e != 0.0).expect("the front arrives");
    // the strain after step `first` (time (first + 1) dt) is the first non-zero one: the front
    // crossed the gauge within that step
    let t_arrival = (first + 1) as f64 * s.dt();
    let expected = x / rod.wave_speed();
    assert_close("arrival time [s]", t_arrival, expected, s.dt());
    let ea = rod.youngs_modulus_pa * rod.area_m2;
    assert_close(
        "incident strain [-]",
        y[first + 10],
        -f / ea,
        ROUND_OFF * f / ea,
    );
}

/// The incident, reflected and transmitted strains of a rectangular pulse at the rod-bit
/// step, the bit long and ending on a matched dashpot (no reflection from its end).
#[test]
fn the_impedance_step_reflects_z2_minus_z1_over_sum_and_transmits_2_z2_over_sum() {
    let (rod, bit) = (steel(3.1, 17e-4), steel(1.5, 42e-4));
    let (z1, z2) = (rod.impedance(), bit.impedance());
    let s = string(rod.clone(), bit.clone(), 0.0, z2, &[1.0, 3.1 + 0.5]);
    let f = 1e5;
    let n = 2000;
    let pulse = |k: usize| if k < 100 { f } else { 0.0 };
    let e_rod = run(&s, n, pulse, "string.gauge_0.strain");
    let e_bit = run(&s, n, pulse, "string.gauge_1.strain");
    let c = rod.wave_speed();
    let dt = s.dt();
    let step_at = |t: f64| (t / dt).round() as usize;
    let (ea1, ea2) = (
        rod.youngs_modulus_pa * rod.area_m2,
        bit.youngs_modulus_pa * bit.area_m2,
    );
    let grid_rod = s.segments()[0].grid_length;
    // mid-pulse: incident at 1 m after 1/c + 50 us, reflected after (2 L - 1)/c + 50 us
    let incident = e_rod[step_at(1.0 / c + 50e-6)];
    let reflected = e_rod[step_at((2.0 * grid_rod - 1.0) / c + 50e-6)];
    let transmitted = e_bit[step_at((grid_rod + 0.5) / c + 50e-6)];
    assert_close("incident strain", incident, -f / ea1, ROUND_OFF * f / ea1);
    let r = (z2 - z1) / (z2 + z1);
    let t = 2.0 * z2 / (z1 + z2);
    assert_close(
        "reflection coefficient (force)",
        reflected / incident,
        r,
        ROUND_OFF,
    );
    assert_close(
        "transmission coefficient (force)",
        transmitted * ea2 / (incident * ea1),
        t,
        ROUND_OFF,
    );
}

#[test]
fn a_dashpot_end_reflects_d_minus_z_over_d_plus_z() {
    let rod = steel(3.1, 17e-4);
    let z = rod.impedance();
    let f = 1e5;
    for d in [0.0, 0.3 * z, z, 3.0 * z, 67.0 * z] {
        // bit = rod: no junction reflection; the gauge at 1 m
        let s = string(rod.clone(), steel(0.15, 17e-4), 0.0, d, &[1.0]);
        let e = run(
            &s,
            1800,
            |k| if k < 100 { f } else { 0.0 },
            "string.gauge_0.strain",
        );
        let len: f64 = s.segments().iter().map(|g| g.grid_length).sum();
        let c = rod.wave_speed();
        let at = |t: f64| e[(t / s.dt()).round() as usize];
        let incident = at(1.0 / c + 50e-6);
        let reflected = at((2.0 * len - 1.0) / c + 50e-6);
        assert_close(
            &format!("dashpot reflection, d = {:.2} Z", d / z),
            reflected / incident,
            (d - z) / (d + z),
            ROUND_OFF,
        );
    }
}

/// A force step `A` arriving at a spring end `k` (no damper) reflects
/// `b(t) = A (1 - 2 exp(-k t / Z))`: a free end at first, a rigid one later. The model's
/// cells hold the mean of `b` over each step, which the closed form gives exactly.
#[test]
fn a_spring_end_turns_a_step_wave_from_free_to_rigid_reflection() {
    // a rod of whole steps, so that the gauge's place is not rescaled
    let cdt = steel(1.0, 17e-4).wave_speed() * 1e-6;
    let rod = steel(599.0 * cdt, 17e-4);
    let z = rod.impedance();
    let tau = 50e-6;
    let k = z / tau;
    // the gauge at the centre of a cell (cell 193 of the rod): it reads that cell alone
    let x = 193.5 * rod.wave_speed() * 1e-6;
    let s = string(rod.clone(), steel(0.15, 17e-4), k, 0.0, &[x]);
    let f = 1e5;
    let dt = s.dt();
    let n = 1800;
    let e = run(&s, n, |_| f, "string.gauge_0.strain");
    let ea = rod.youngs_modulus_pa * rod.area_m2;
    let a = -f;
    // the reflection's first cell at the gauge: after (2 L - x)/c, within one step
    let plateau = a / ea;
    let first = e
        .iter()
        .position(|&y| (y - plateau).abs() > 1e-6 * plateau.abs() && y != 0.0)
        .expect("the reflection arrives");
    let len: f64 = s.segments().iter().map(|g| g.grid_length).sum();
    let expected = (2.0 * len - x) / rod.wave_speed();
    assert_close(
        "reflection arrival [s]",
        (first + 1) as f64 * dt,
        expected,
        dt,
    );
    let mut worst: f64 = 0.0;
    // until the reflection, reflected again at the drill end, passes the gauge: 2 x/c later
    let window = (2.0 * x / rod.wave_speed() / dt) as usize - 1;
    for j in 0..window {
        let (t0, t1) = (j as f64 * dt, (j + 1) as f64 * dt);
        // mean of A (1 - 2 e^(-t/tau)) over [t0, t1]
        let b_mean = a * (1.0 - 2.0 * tau * ((-t0 / tau).exp() - (-t1 / tau).exp()) / dt);
        let expected = (a + b_mean) / ea;
        worst = worst.max((e[first + j] - expected).abs());
    }
    // round-off of the exponential solution over ~400 steps: 1e-10 of the amplitude
    let tol = 1e-10 * f / ea;
    assert!(
        worst <= tol,
        "spring-end reflection: worst strain error {worst:e}, tolerance {tol:e}"
    );
}

/// The paper's rod, bit and boundary (`k` 300 MN/m, `d` 4.63 MN s/m), with `rayleigh`.
fn paper_string(rayleigh: tophammer::drill_string::RayleighParams) -> WaveString {
    let rod = SegmentParams::paper_rod();
    let mut p = string(rod, SegmentParams::paper_bit(), 300e6, 4.63e6, &[1.55])
        .params()
        .clone();
    p.rayleigh = rayleigh;
    WaveString::new(&p).unwrap()
}

/// The default impact pulse for 3 ms on `s`: after each step, the drill-end force's work and
/// the rock damper's (from the step's mean velocity; the bit's velocity varies by
/// k dt/(Z + d) = 6e-5 of itself over a step) so far \[J\], and the state.
fn blow(s: &WaveString, mut after: impl FnMut(f64, f64, &tophammer::drill_string::WaveState)) {
    let pulse = PulseSpec::default();
    let dt = s.dt();
    let (i_x, i_u) = (
        s.output_index("string.drill_end.displacement").unwrap(),
        s.output_index("string.bit.displacement").unwrap(),
    );
    let mut st = s.zero_state();
    let (mut w_in, mut w_damper, mut x_prev, mut u_prev) = (0.0, 0.0, 0.0, 0.0);
    for k in 0..3000 {
        let u = StringInputs {
            drill_axial_force_n: pulse.force((k as f64 + 0.5) * dt),
            ..Default::default()
        };
        s.step(&mut st, &u);
        let (x, ub) = (s.output(&st, &u, i_x), s.output(&st, &u, i_u));
        w_in += u.drill_axial_force_n * (x - x_prev);
        let v = (ub - u_prev) / dt;
        w_damper += 4.63e6 * v * v * dt;
        (x_prev, u_prev) = (x, ub);
        after(w_in, w_damper, &st);
    }
}

/// Work of the drill-end force = energy in the string (kinetic, strain, rock spring) + work
/// of the rock's damper, for the default impact pulse on the paper's rod, bit and boundary.
#[test]
fn energy_balance_of_a_blow_closes_to_a_thousandth() {
    let s = paper_string(no_damping());
    let (mut w_in, mut out) = (0.0, 0.0);
    blow(&s, |w, damper, st| {
        (w_in, out) = (w, s.stored_energy_j(st) + damper);
    });
    // the 0.1 %: the damper's work from mean velocities and the cells' means of the
    // reflection are second order in k dt/(Z + d) = 6e-5
    assert_close("energy balance [J]", out, w_in, 1e-3 * w_in);
    assert!(w_in > 100.0, "blow energy {w_in} J, expected about 300 J");
}

/// The damped string (Table I's Rayleigh damping as loss filters) under the default impact
/// pulse: what the work done leaves after the rock's damper and the stored energy (the cells
/// not yet fed to a filter, and the filters' storage) is the dissipation, which may never
/// fall: the filters are passive and their storage satisfies the dissipation inequality
/// (`wave_loss.rs`).
#[test]
fn the_damped_string_dissipation_never_falls_step_by_step() {
    let s = paper_string(tophammer::drill_string::RayleighParams::default());
    let (mut w_in, mut peak, mut worst_fall) = (0.0, 0.0_f64, 0.0_f64);
    blow(&s, |w, damper, st| {
        let d = w - damper - s.stored_energy_j(st);
        worst_fall = worst_fall.max(peak - d);
        peak = peak.max(d);
        w_in = w;
    });
    eprintln!("dissipated {peak:.6e} J of {w_in:.6e} J; worst fall {worst_fall:e} J");
    // round-off of sums over 1300 cells and the filters' storage (measured 4e-13 J of
    // 290 J); the damper's work from the step's mean velocity errs by its variance within
    // the step, (k dt/(Z + d))^2/12 = 3e-10 of it, and only upward: 1e-11 of the work
    assert!(
        worst_fall <= 1e-11 * w_in,
        "dissipation fell by {worst_fall:e} J in a step, expected none (tolerance {:e} J)",
        1e-11 * w_in
    );
    assert!(
        peak > 0.05 * w_in,
        "dissipated {peak:e} J of {w_in:e} J: Table I's damping must take a part"
    );
}

/// The implicit bit law corrects a step by `delta z_1`, `z_1` the one-step response to a unit
/// bit force from rest: the state after a step must be linear in the bit force, whatever the
/// step count.
#[test]
fn a_step_is_linear_in_the_bit_force_at_any_step_count() {
    let s = string(
        SegmentParams::paper_rod(),
        SegmentParams::paper_bit(),
        300e6,
        4.63e6,
        &[1.55, 3.2],
    );
    let mut st = s.zero_state();
    let pulse = PulseSpec::default();
    for k in 0..1000 {
        let u = StringInputs {
            drill_axial_force_n: pulse.force(k as f64 * 1e-6),
            ..Default::default()
        };
        StringModel::step(&s, &mut st, &u);
    }
    let mut z1 = s.zero_state();
    let unit = StringInputs {
        bit_axial_force_n: 1.0,
        ..Default::default()
    };
    StringModel::step(&s, &mut z1, &unit);
    let held = StringInputs {
        drill_axial_force_n: 2e5,
        bit_axial_force_n: 0.0,
        ..Default::default()
    };
    let delta = 3e4;
    let mut direct = st.clone();
    StringModel::step(
        &s,
        &mut direct,
        &StringInputs {
            bit_axial_force_n: delta,
            ..held
        },
    );
    let mut corrected = st.clone();
    StringModel::step(&s, &mut corrected, &held);
    StringModel::add_scaled(&s, &mut corrected, &z1, delta);
    let with = StringInputs {
        bit_axial_force_n: delta,
        ..held
    };
    for (i, o) in s.outputs().iter().enumerate() {
        let (a, b) = (s.output(&direct, &with, i), s.output(&corrected, &with, i));
        assert_close(
            &format!("{} after a corrected step", o.name),
            b,
            a,
            1e-12 * a.abs().max(1e-12),
        );
    }
}
