//! Stress waves in the reduced drill string against 1D wave theory, energy conservation and an
//! independent integration (issue 2, "Must show").
//!
//! Units: forces in N, strain dimensionless (tension positive), time in s.

use tophammer::drill_string::{
    BoundaryParams, DrillStringModel, DrillStringParams, SegmentParams, StringInputs,
};
#[path = "wave_support.rs"]
mod support;

use support::{all_axial, mean, no_damping, trapezoid, uniform_rod};

/// Runs `n` steps with the drill-end force `force(t)` (sampled at the step midpoint, held over
/// the step) and returns the time (at the end of each step) and the named output.
fn run(
    model: &DrillStringModel,
    n: usize,
    force: impl Fn(f64) -> f64,
    channel: &str,
) -> (Vec<f64>, Vec<f64>) {
    let s = &model.reduced;
    let idx = s
        .output_index(channel)
        .unwrap_or_else(|| panic!("no output {channel}"));
    let dt = s.dt();
    let mut st = s.zero_state();
    let mut t = Vec::with_capacity(n);
    let mut y = Vec::with_capacity(n);
    for k in 0..n {
        let u = StringInputs {
            drill_axial_force_n: force((k as f64 + 0.5) * dt),
            ..Default::default()
        };
        s.step(&mut st, &u);
        t.push((k + 1) as f64 * dt);
        y.push(s.output(&st, &u, idx));
    }
    (t, y)
}

/// The first time `y` crosses `level` (linear interpolation between samples).
fn crossing(t: &[f64], y: &[f64], level: f64) -> f64 {
    for i in 1..y.len() {
        let (a, b) = (y[i - 1] - level, y[i] - level);
        if a.signum() != b.signum() && b != 0.0 || b == 0.0 {
            return t[i - 1] + (t[i] - t[i - 1]) * a / (a - b);
        }
    }
    panic!("level {level} never crossed");
}

#[test]
fn first_arrival_comes_at_x_over_c_and_incident_strain_is_f_over_ea() {
    // Paper mesh (90 + 4 elements), paper damping, 50 axial modes (the default), gauge at
    // 1.55 m, a 100 kN pulse with a 40 us rise and 300 us flat top. A 40 us rise spans 6
    // elements, where the mesh's dispersion is small; the half-amplitude point of the front
    // travels at c, so it must arrive x/c after the input's half-amplitude point (tolerance 2 us,
    // the figure; the measured lag is in the message). The plateau before the first
    // reflection (from the bit, at (2 L_rod - x)/c) must equal -F/(EA) within 2 %.
    let p = DrillStringParams::default();
    let model = DrillStringModel::new(&p).unwrap();
    let (amp, rise, flat) = (1e5, 40e-6, 300e-6);
    let (t, y) = run(
        &model,
        800,
        |t| trapezoid(t, amp, rise, flat),
        "string.gauge_0.strain",
    );
    let c = p.rod.wave_speed();
    let x = p.gauge_positions_m[0];
    let ea = p.rod.youngs_modulus_pa * p.rod.area_m2;
    let plateau = -amp / ea;
    let arrival = crossing(&t, &y, 0.5 * plateau);
    let expected = 0.5 * rise + x / c;
    assert!(
        (arrival - expected).abs() < 2e-6,
        "half-amplitude arrival at {:.2} us, expected x/c + rise/2 = {:.2} us (tolerance 2 us)",
        arrival * 1e6,
        expected * 1e6
    );
    let t_reflect = (2.0 * p.rod.length_m - x) / c;
    // window: after the front has settled (60 us past its end), before the fall arrives
    let m = mean(
        &t,
        &y,
        x / c + rise + 60e-6,
        (x / c + rise + flat).min(t_reflect) - 10e-6,
    );
    assert!(
        ((m - plateau) / plateau).abs() < 0.02,
        "incident plateau strain {m:.4e}, expected -F/(EA) = {plateau:.4e} (tolerance 2 %)"
    );
}

/// Reflected/incident ratio measured at the gauge: the incident plateau passes first, the
/// reflection from the far end arrives after `(2 L - x)/c`.
fn reflection_ratio(model: &DrillStringModel) -> (f64, f64) {
    let p = &model.params;
    let (amp, rise, flat) = (1e5, 20e-6, 250e-6);
    let (t, y) = run(
        model,
        1300,
        |t| trapezoid(t, amp, rise, flat),
        "string.gauge_0.strain",
    );
    let c = p.rod.wave_speed();
    let x = p.gauge_positions_m[0];
    let l = p.total_length();
    let t_inc = x / c + rise;
    let t_ref = (2.0 * l - x) / c + rise;
    let inc = mean(&t, &y, t_inc + 20e-6, t_inc + flat - 20e-6);
    let refl = mean(&t, &y, t_ref + 20e-6, t_ref + flat - 20e-6);
    (inc, refl)
}

#[test]
fn dashpot_end_reflects_as_wave_theory_says() {
    // A pure dashpot d at the end of a rod of impedance Z reflects force with
    // R = (d - Z)/(d + Z): 0 when matched, +0.928 for the paper's stiff d = 27 Z, -0.5 for a
    // soft d = Z/3. Tolerance 0.02 on R: the mesh's ripple on a 20 us front, averaged over the
    // plateau, is below 1 %.
    let z = SegmentParams::paper_rod().impedance();
    for (label, d) in [("matched", z), ("stiff", 27.0 * z), ("soft", z / 3.0)] {
        let model = uniform_rod(0.0, d);
        let (inc, refl) = reflection_ratio(&model);
        let r = refl / inc;
        let expected = (d - z) / (d + z);
        assert!(
            (r - expected).abs() < 0.02,
            "{label} dashpot d = {d:.4e} N s/m: R = {r:.4}, expected {expected:.4} (tolerance 0.02)"
        );
    }
}

#[test]
fn spring_end_reflection_follows_the_exponential_of_wave_theory() {
    // A spring k at the end reflects an incident step F with F_r(t) = F (1 - 2 exp(-k t / Z)).
    // k = 300 MN/m (the paper's) on the uniform rod gives kT/Z = 4.3 over 1 ms: the reflected
    // strain at the gauge must follow the superposition for a long rectangular pulse within
    // 3 % of the incident amplitude (mesh dispersion of the 20 us front).
    let rod = SegmentParams::paper_rod();
    let z = rod.impedance();
    let k = 300e6;
    let model = uniform_rod(k, 0.0);
    let p = &model.params;
    let (amp, rise) = (1e5, 20e-6);
    let n = 1500;
    let (t, y) = run(
        &model,
        n,
        |t| trapezoid(t, amp, rise, 10.0),
        "string.gauge_0.strain",
    );
    let c = rod.wave_speed();
    let x = p.gauge_positions_m[0];
    let l = p.total_length();
    let ea = rod.youngs_modulus_pa * rod.area_m2;
    // 1D theory at the spring: P = F_i + F_r, v = (F_i - F_r)/Z, P' = k v, so
    // P' = k (2 F_i - P)/Z, integrated here for the actual ramped incident force by the
    // exponential-Euler rule on a 10 ns grid (error ~1e-5 of F).
    let tau = z / k;
    let h = 1e-8;
    let incident = |s: f64| trapezoid(s, amp, rise, 10.0);
    let n_fine = (n as f64 * 1e-6 / h) as usize;
    let mut p_end = vec![0.0; n_fine + 1];
    for i in 0..n_fine {
        let f_mid = incident((i as f64 + 0.5) * h);
        let e = (-h / tau).exp();
        p_end[i + 1] = p_end[i] * e + 2.0 * f_mid * (1.0 - e);
    }
    let reflected = |s: f64| {
        if s <= 0.0 {
            return 0.0;
        }
        let i = ((s / h) as usize).min(n_fine);
        p_end[i] - incident(i as f64 * h)
    };
    let mut worst = 0.0f64;
    for (&ti, &yi) in t.iter().zip(&y) {
        let s = ti - (2.0 * l - x) / c;
        // after the reflected front has passed the gauge, and 150 us before the second
        // reflection (from the free drill end) returns at (2 L + x)/c: consistent mass makes
        // high frequencies travel faster than c, so the front has a precursor that far ahead
        if s > 40e-6 && ti < (2.0 * l + x) / c - 150e-6 {
            let expected = -(incident(ti - x / c) + reflected(s)) / ea;
            worst = worst.max((yi - expected).abs() * ea / amp);
        }
    }
    assert!(
        worst < 0.03,
        "reflected strain deviates from F(1 - 2 exp(-kt/Z)) by {:.2} % of F/(EA) (tolerance 3 %)",
        worst * 100.0
    );
}

#[test]
fn area_step_reflects_and_transmits_with_the_impedance_ratio() {
    // Rod (17 cm^2) into a long bit (42 cm^2, 3 m) ended by a dashpot matched to the bit, so
    // only the area step reflects: R = (Z2 - Z1)/(Z2 + Z1) = 0.424 (same sign: compression
    // returns as compression), transmitted force ratio 2 Z2/(Z1 + Z2) = 1.424 measured as strain
    // in the bit. Tolerance 0.02 (mesh ripple averaged over the plateau).
    let rod = SegmentParams {
        n_elements: 180,
        ..SegmentParams::paper_rod()
    };
    let bit = SegmentParams {
        length_m: 3.0,
        n_elements: 174,
        area_m2: 42e-4,
        polar_moment_m4: SegmentParams::paper_bit().polar_moment_m4,
        ..rod.clone()
    };
    let (z1, z2) = (rod.impedance(), bit.impedance());
    let p = DrillStringParams {
        rod: rod.clone(),
        bit: bit.clone(),
        boundary: BoundaryParams {
            k_axial_n_per_m: 0.0,
            d_axial_n_s_per_m: z2,
            ..Default::default()
        },
        rayleigh: no_damping(),
        static_axial_force_n: 0.0,
        modes: all_axial(355),
        gauge_positions_m: vec![1.55, 4.6],
        ..Default::default()
    };
    let model = DrillStringModel::new(&p).unwrap();
    let (amp, rise, flat) = (1e5, 20e-6, 250e-6);
    let c = rod.wave_speed();
    let (t, y0) = run(
        &model,
        1100,
        |t| trapezoid(t, amp, rise, flat),
        "string.gauge_0.strain",
    );
    let (_, y1) = run(
        &model,
        1100,
        |t| trapezoid(t, amp, rise, flat),
        "string.gauge_1.strain",
    );
    let x0 = 1.55;
    let inc = mean(&t, &y0, x0 / c + rise + 20e-6, x0 / c + flat - 10e-6);
    let t_ref = (2.0 * rod.length_m - x0) / c + rise;
    let refl = mean(&t, &y0, t_ref + 20e-6, t_ref + flat - 20e-6);
    let r = refl / inc;
    let r_exp = (z2 - z1) / (z2 + z1);
    assert!(
        (r - r_exp).abs() < 0.02,
        "area-step R = {r:.4}, expected {r_exp:.4}"
    );
    let x1 = 4.6;
    let t_tr = x1 / c + rise;
    let tr_strain = mean(&t, &y1, t_tr + 20e-6, t_tr + flat - 20e-6);
    let tr_force_ratio = tr_strain * bit.youngs_modulus_pa * bit.area_m2
        / (inc * rod.youngs_modulus_pa * rod.area_m2);
    let t_exp = 2.0 * z2 / (z1 + z2);
    assert!(
        (tr_force_ratio - t_exp).abs() < 0.02,
        "transmitted force ratio {tr_force_ratio:.4}, expected {t_exp:.4}"
    );
}
