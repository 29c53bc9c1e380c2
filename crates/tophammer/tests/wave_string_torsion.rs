//! The wave string's torsion (issue 20): torsional waves at the shear-wave speed
//! `c_s = sqrt(G/rho)`, impedance `Z_T = J sqrt(G rho)`, the drill end fixed (the FE string's
//! roll DOF there, in the frame rotating with the drive) and the roll spring and damper at
//! the bit. Against the closed forms of 1D wave theory (a torque held at the bit: its front's
//! arrival at `x/c_s` and its doubling at the fixed end, the polar-moment step, a damper
//! end), and against the FE string's roll family as its mesh is refined.
//!
//! The model is exact for a torque held over each step, so the closed forms hold to
//! round-off: 1e-12 of the amplitude.

use tophammer::drill_string::{
    BoundaryParams, DrillStringModel, DrillStringParams, Family, ModeSelection, ModesParams,
    OutputDef, SegmentParams, StringInputs, StringModel, WaveString,
};
#[path = "wave_support.rs"]
mod support;
use support::no_damping;

/// Round-off tolerance relative to the amplitude (see the module doc).
const ROUND_OFF: f64 = 1e-12;
/// The torque held at the bit \[N m\].
const T0: f64 = 1000.0;

/// The paper's rod with polar moment `j_bit` for the bit (0.15 m), the roll boundary
/// `(k, d)`, undamped, a gauge at mid-rod.
fn string(j_bit: f64, k: f64, d: f64) -> WaveString {
    let rod = SegmentParams::paper_rod();
    let p = DrillStringParams {
        bit: SegmentParams {
            length_m: 0.15,
            polar_moment_m4: j_bit,
            ..rod
        },
        rod,
        boundary: BoundaryParams {
            k_roll_n_m_per_rad: k,
            d_roll_n_m_s_per_rad: d,
            ..BoundaryParams::default()
        },
        rayleigh: no_damping(),
        gauge_positions_m: vec![1.55],
        ..DrillStringParams::default()
    };
    WaveString::new(&p).expect("valid wave string")
}

/// The torsional impedance of the paper's rod with polar moment `j` \[N m s/rad\].
fn z_t(j: f64) -> f64 {
    let r = SegmentParams::paper_rod();
    j * (r.shear_modulus_pa * r.density_kg_per_m3).sqrt()
}

/// `n` steps with the torque `T0` held at the bit: `channels` after each step.
fn run(s: &WaveString, n: usize, channels: &[&str]) -> Vec<Vec<f64>> {
    let idx: Vec<usize> = channels
        .iter()
        .map(|c| s.output_index(c).unwrap())
        .collect();
    let u = StringInputs {
        bit_roll_torque_n_m: T0,
        ..Default::default()
    };
    let mut st = s.zero_state();
    (0..n)
        .map(|_| {
            s.step(&mut st, &u);
            idx.iter().map(|&i| s.output(&st, &u, i)).collect()
        })
        .collect()
}

fn assert_close(what: &str, measured: f64, expected: f64, tol: f64) {
    assert!(
        (measured - expected).abs() <= tol,
        "{what}: measured {measured:e}, expected {expected:e}, tolerance {tol:e}"
    );
}

/// The first step after which `y` departs from 0 by more than half of `level`.
fn arrival(y: &[f64], level: f64) -> usize {
    y.iter().position(|v| v.abs() > 0.5 * level.abs()).unwrap() + 1
}

#[test]
fn a_bit_torque_arrives_at_the_gauge_after_x_over_c_s_and_doubles_at_the_fixed_drill_end() {
    // a free bit end (k = d = 0) with T0 applied emits T0; uniform J: no reflection between
    let j = SegmentParams::paper_rod().polar_moment_m4;
    let s = string(j, 0.0, 0.0);
    let segs = s.torsion_segments();
    let n: usize = segs.iter().map(|g| g.steps).sum();
    let c_s = segs[0].wave_speed;
    let rod = SegmentParams::paper_rod();
    assert_close(
        "shear-wave speed [m/s]",
        c_s,
        (rod.shear_modulus_pa / rod.density_kg_per_m3).sqrt(),
        1e-9,
    );
    let y = run(
        &s,
        n + 20,
        &["string.gauge_0.torque", "string.drill_end.torque"],
    );
    let (gauge, drill): (Vec<f64>, Vec<f64>) = y.iter().map(|v| (v[0], v[1])).unzip();
    // the gauge keeps its place as a fraction of the rod on the grid
    let x = 1.55 / 3.1 * segs[0].grid_length;
    let expected = (segs[0].grid_length + segs[1].grid_length - x) / (c_s * s.dt());
    let measured = arrival(&gauge, T0) as f64;
    assert!(
        (measured - expected).abs() <= 1.0,
        "torque front at the gauge after {measured} steps, expected {expected:.1}, tolerance 1"
    );
    assert_close(
        "gauge torque [N m]",
        gauge[measured as usize + 2],
        T0,
        ROUND_OFF * T0,
    );
    let at_end = arrival(&drill, T0);
    assert!(
        at_end.abs_diff(n) <= 1,
        "front at the drill end after {at_end} steps, expected the transit {n}, tolerance 1"
    );
    // the fixed end reflects +1: the string's torque there doubles, the drive holds -2 T0
    assert_close(
        "drill-end torque [N m]",
        drill[n + 5],
        -2.0 * T0,
        ROUND_OFF * T0,
    );
}

#[test]
fn the_polar_moment_step_transmits_2_z1_over_z1_plus_z2_of_a_torsional_wave() {
    // the bit of 4 J: the wave from it enters the rod with 2 Z1/(Z1 + Z2) (the torque
    // continuous, the angular velocity too); the bit's own end, free, emits T0
    let j = SegmentParams::paper_rod().polar_moment_m4;
    let s = string(4.0 * j, 0.0, 0.0);
    let segs = s.torsion_segments();
    let n: usize = segs.iter().map(|g| g.steps).sum();
    let y: Vec<f64> = run(&s, n, &["string.gauge_0.torque"]).concat();
    let (z1, z2) = (z_t(j), z_t(4.0 * j));
    let t = 2.0 * z1 / (z1 + z2) * T0;
    // at the front's arrival, before the bit's next round trip (94 steps) follows it
    let k = arrival(&y, t);
    assert_close("transmitted torque [N m]", y[k + 2], t, ROUND_OFF * T0);
    assert!((t - 0.4 * T0).abs() < 1e-9, "T = 2/5 for a fourfold J: {t}");
}

#[test]
fn a_torsional_damper_end_reflects_d_minus_z_over_d_plus_z() {
    // T0 on the damper d at the bit: the rod takes Z/(Z + d) of it; back from the fixed end
    // the wave reflects (d - Z)/(d + Z) at the damper, and the drill end, which doubles each
    // arrival, sees (1 + R) times the first
    let j = SegmentParams::paper_rod().polar_moment_m4;
    let z = z_t(j);
    for ratio in [0.0, 0.3, 1.0, 3.0] {
        let s = string(j, 0.0, ratio * z);
        let n: usize = s.torsion_segments().iter().map(|g| g.steps).sum();
        let y = run(&s, 3 * n + 5, &["string.drill_end.torque"]);
        let first = y[n + 2][0];
        let r = (ratio - 1.0) / (ratio + 1.0);
        assert_close(
            &format!("first drill-end torque, d/Z = {ratio} [N m]"),
            first,
            -2.0 * T0 / (1.0 + ratio),
            ROUND_OFF * T0,
        );
        assert_close(
            &format!("drill-end torque after the damper's reflection, d/Z = {ratio} [N m]"),
            y[3 * n + 2][0],
            first * (1.0 + r),
            ROUND_OFF * T0,
        );
    }
}

/// Transit steps of the rod and the bit at the shear-wave speed and 1 us: 3.1 m and 0.15 m
/// rounded.
const ROD_STEPS: f64 = 975.0;
const BIT_STEPS: f64 = 47.0;

/// The paper's string with its lengths on the torsional grid, `n_rod` rod elements (the bit's
/// in proportion, 4 per 90), every roll mode, undamped, on a soft roll boundary: `d` near the
/// bit's `Z_T` (121 N m s/rad), so the waves, not the damper, move the bit (Table I's
/// 4.63e6 N m s/rad holds it nearly still).
fn fe_params(n_rod: usize) -> DrillStringParams {
    let rod = SegmentParams::paper_rod();
    let cdt = (rod.shear_modulus_pa / rod.density_kg_per_m3).sqrt() * 1e-6;
    let (rod, bit) = support::segments_on_grid(n_rod, cdt, (ROD_STEPS, BIT_STEPS));
    let n_bit = bit.n_elements;
    DrillStringParams {
        rod,
        bit,
        boundary: BoundaryParams {
            k_roll_n_m_per_rad: 1e4,
            d_roll_n_m_s_per_rad: 100.0,
            ..BoundaryParams::default()
        },
        rayleigh: no_damping(),
        static_axial_force_n: 0.0,
        modes: ModesParams {
            selection: ModeSelection::PerFamily,
            axial: 1,
            lateral: 1,
            roll: n_rod + n_bit,
            ..Default::default()
        },
        ..Default::default()
    }
}

/// A smooth torque pulse at the bit, `T0 sin^4(pi t/T)`, T = 100 us, at the step's middle.
fn pulse(k: usize) -> f64 {
    let t = (k as f64 + 0.5) * 1e-6;
    if t < 100e-6 {
        T0 * (std::f64::consts::PI * t / 100e-6).sin().powi(4)
    } else {
        0.0
    }
}

/// The bit's roll angle over 1 ms under [`pulse`] on a string model.
fn roll_angle<S: StringModel>(s: &S, i: usize) -> Vec<f64> {
    let mut st = s.zero_state();
    (0..1000)
        .map(|k| {
            let u = StringInputs {
                bit_roll_torque_n_m: pulse(k),
                ..Default::default()
            };
            s.step(&mut st, &u);
            s.output(&st, &u, i)
        })
        .collect()
}

#[test]
fn the_fe_roll_family_converges_to_the_torsional_waves_at_second_order() {
    // the same physics computed independently: the FE's dispersion error falls as h^2 for a
    // smooth pulse (docs/model/wave.md); the RMS difference of the bit's roll angle,
    // relative to its peak, over 1 ms (the pulse, its reflection at the fixed end and back)
    let wave = WaveString::new(&fe_params(90)).unwrap();
    let ref_angle = roll_angle(&wave, wave.output_index("string.bit.roll_angle").unwrap());
    let peak = ref_angle.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let diffs: Vec<f64> = [90, 180, 360]
        .into_iter()
        .map(|n| {
            let m = DrillStringModel::new(&fe_params(n)).unwrap();
            let mut fe = m.reduced.clone();
            let bit = m.assembled.family(Family::Roll).bit_dof();
            let i = fe
                .add_output(OutputDef {
                    name: "roll_angle".into(),
                    unit: "rad".into(),
                    family: Family::Roll,
                    displacement: vec![(bit, 1.0)],
                    velocity: vec![],
                })
                .unwrap();
            let y = roll_angle(&fe, i);
            let sq: f64 = y.iter().zip(&ref_angle).map(|(a, b)| (a - b).powi(2)).sum();
            (sq / y.len() as f64).sqrt() / peak
        })
        .collect();
    let shown: Vec<String> = diffs.iter().map(|d| format!("{d:.3e}")).collect();
    eprintln!("bit roll angle, RMS difference / peak at 90, 180, 360 elements: {shown:?}");
    for w in diffs.windows(2) {
        let rate = (w[0] / w[1]).log2();
        // second order: 1.8 allows the bit's coarser mesh (4 elements per 90) its share
        assert!(
            rate > 1.8,
            "convergence rate of the FE roll angle to the wave string's {rate:.2}, expected \
             about 2 (> 1.8): {shown:?}"
        );
    }
    assert!(
        diffs[2] < 1e-2,
        "finest difference {:.3e}, expected < 1e-2",
        diffs[2]
    );
}
