//! The FE string converges to the wave string as its mesh is refined (issue 20): every axial
//! mode kept, rod and bit lengths whole numbers of `c dt` (so the wave string rounds
//! nothing), a smooth pulse and the default impact pulse (20 us ramps) on the paper's
//! boundary, undamped and with Table I's damping. The
//! difference at the gauge and at the bit falls at second order in the element length (the
//! FE's dispersion error, `docs/model/dispersion.md`).

use tophammer::drill_string::{
    BoundaryParams, DrillStringModel, DrillStringParams, ModeSelection, ModesParams,
    RayleighParams, SegmentParams, StringInputs, StringModel, WaveString,
};
use tophammer::impact::PulseSpec;
#[path = "wave_support.rs"]
mod support;
use support::no_damping;

/// Transit steps of the rod and the bit at 1 us: the paper's 3.1 m and 0.15 m rounded.
const ROD_STEPS: f64 = 599.0;
const BIT_STEPS: f64 = 29.0;

/// The paper's string with lengths on the wave grid, `n_rod` rod elements (the bit's in
/// proportion, 4 per 90), every axial mode, the paper's boundary, Table I's damping or none.
fn params(n_rod: usize, damped: bool) -> DrillStringParams {
    let rod = SegmentParams::paper_rod();
    let cdt = rod.wave_speed() * 1e-6;
    let (rod, bit) = support::segments_on_grid(n_rod, cdt, (ROD_STEPS, BIT_STEPS));
    let n_bit = bit.n_elements;
    DrillStringParams {
        rod,
        bit,
        boundary: BoundaryParams::default(),
        rayleigh: if damped {
            RayleighParams::default()
        } else {
            no_damping()
        },
        static_axial_force_n: 0.0,
        modes: ModesParams {
            selection: ModeSelection::PerFamily,
            axial: n_rod + n_bit + 1,
            lateral: 1,
            roll: 1,
            ..Default::default()
        },
        gauge_positions_m: vec![1.55],
        ..Default::default()
    }
}

/// A smooth pulse: `A sin^4(pi t / T)`, 200 MPa on the rod, T = 100 us (C3 at its ends, so
/// its spectrum falls as 1/w^5), as a table of 0.25 us points.
fn smooth_pulse() -> PulseSpec {
    let (a, t_end) = (200e6 * 17e-4, 100e-6);
    let points = (0..=400)
        .map(|i| {
            let t = i as f64 * t_end / 400.0;
            [t, a * (std::f64::consts::PI * t / t_end).sin().powi(4)]
        })
        .collect();
    PulseSpec::Table { points }
}

/// The outputs `names` after each of `n` steps of `pulse`.
fn response<S: StringModel>(s: &S, pulse: &PulseSpec, n: usize, names: &[&str]) -> Vec<Vec<f64>> {
    let idx: Vec<usize> = names.iter().map(|c| s.output_index(c).unwrap()).collect();
    let mut st = s.zero_state();
    let mut out = vec![Vec::with_capacity(n); names.len()];
    for k in 0..n {
        let u = StringInputs {
            drill_axial_force_n: pulse.force((k as f64 + 0.5) * s.dt()),
            ..Default::default()
        };
        s.step(&mut st, &u);
        for (o, &i) in out.iter_mut().zip(&idx) {
            o.push(s.output(&st, &u, i));
        }
    }
    out
}

/// Root-mean-square difference of `a` and `b` relative to the largest `|b|`.
fn rms_rel(a: &[f64], b: &[f64]) -> f64 {
    let peak = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let ss: f64 = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum();
    (ss / a.len() as f64).sqrt() / peak
}

const CHANNELS: [&str; 2] = ["string.gauge_0.stress", "string.bit.displacement"];

/// The FE string's difference from the wave string on each channel, for `n_rod` elements.
fn difference(
    n_rod: usize,
    damped: bool,
    pulses: &[(PulseSpec, Vec<Vec<f64>>)],
    n: usize,
) -> Vec<[f64; 2]> {
    let fe = DrillStringModel::new(&params(n_rod, damped)).unwrap();
    pulses
        .iter()
        .map(|(p, wave)| {
            let y = response(&fe.reduced, p, n, &CHANNELS);
            [rms_rel(&y[0], &wave[0]), rms_rel(&y[1], &wave[1])]
        })
        .collect()
}

/// The differences of the FE string from the wave string at `levels` (rod elements), for
/// `pulses` (damped or not): `[pulse][level][channel]`, printed.
fn convergence(levels: &[usize], damped: bool, pulses: &[(&str, PulseSpec)]) -> Vec<Vec<[f64; 2]>> {
    // one round trip and a half (the reflection from the bit back at the gauge)
    let n = 1000;
    let wave = WaveString::new(&params(90, damped)).unwrap();
    let names: Vec<&str> = pulses.iter().map(|p| p.0).collect();
    let pulses: Vec<(PulseSpec, Vec<Vec<f64>>)> = pulses
        .iter()
        .map(|p| p.1.clone())
        .map(|p| {
            let w = response(&wave, &p, n, &CHANNELS);
            (p, w)
        })
        .collect();
    let by_level: Vec<Vec<[f64; 2]>> = levels
        .iter()
        .map(|&m| difference(m, damped, &pulses, n))
        .collect();
    let d: Vec<Vec<[f64; 2]>> = (0..pulses.len())
        .map(|p| by_level.iter().map(|l| l[p]).collect())
        .collect();
    for (pulse, dp) in names.iter().zip(&d) {
        for (c, name) in CHANNELS.iter().enumerate() {
            let row: Vec<String> = levels
                .iter()
                .zip(dp)
                .map(|(m, e)| format!("{m}: {:.3e}", e[c]))
                .collect();
            println!("{pulse} (damped: {damped}) {name}: {}", row.join(", "));
        }
    }
    d
}

/// log2 of the ratio of successive differences on channel `c`.
fn rate(d: &[[f64; 2]], i: usize, c: usize) -> f64 {
    (d[i - 1][c] / d[i][c]).log2()
}

#[test]
fn the_fe_string_converges_to_the_wave_string_at_second_order() {
    let pulses = [
        ("smooth", smooth_pulse()),
        ("trapezoid", PulseSpec::default()),
    ];
    let d = convergence(&[90, 180, 360], false, &pulses);
    let (smooth, trapezoid) = (&d[0], &d[1]);
    for (c, name) in CHANNELS.iter().enumerate() {
        // a smooth pulse: the FE's dispersion error is second order in h (measured 1.99 and
        // 1.98 from 180 to 360 elements); 1.8 leaves room for the pre-asymptotic part
        let r = rate(smooth, 2, c);
        assert!(
            r >= 1.8,
            "smooth pulse, {name}: rate 180 -> 360 elements {r:.2}, expected 2 (at least 1.8)"
        );
        // the trapezoid's corners: its spectrum falls as 1/w^2, and the FE's phase error
        // (w h)^2 w t reaches every frequency above (h^2 t)^(-1/3), so the RMS difference of
        // the stress falls only at first order (measured 1.03, 1.23), the displacement's
        // (one more 1/w) faster (1.31, 1.78): it must fall at least at first order
        let r = rate(trapezoid, 2, c);
        assert!(
            r >= 0.9,
            "trapezoid, {name}: rate 180 -> 360 elements {r:.2}, expected at least 1 (0.9)"
        );
    }
    // at 360 elements the smooth pulse's stress is within 1 % (RMS of the peak) of the wave
    // string's (measured 0.58 %)
    assert!(
        smooth[2][0] < 1e-2,
        "smooth pulse, gauge stress at 360 elements: RMS difference {:.3e} of the peak, expected below 1e-2",
        smooth[2][0]
    );
}

/// The finest level (720 + 32 elements, 753 axial modes): about 40 s, so not in CI; its
/// figures are in docs/model/wave.md.
#[test]
#[ignore]
fn the_finest_mesh_continues_the_second_order() {
    let d = convergence(&[360, 720], false, &[("smooth", smooth_pulse())]);
    for (c, name) in CHANNELS.iter().enumerate() {
        let r = rate(&d[0], 1, c);
        assert!(
            r >= 1.8,
            "smooth pulse, {name}: rate 360 -> 720 elements {r:.2}, expected 2 (at least 1.8)"
        );
    }
}

/// With Table I's Rayleigh damping (the wave string's loss filters against the FE string's
/// `alpha M + beta K`), the smooth pulse: the difference falls at second order too.
#[test]
fn the_damped_fe_string_converges_to_the_damped_wave_string() {
    let d = convergence(&[90, 180, 360], true, &[("smooth", smooth_pulse())]);
    for (c, name) in CHANNELS.iter().enumerate() {
        let r = rate(&d[0], 2, c);
        assert!(
            r >= 1.8,
            "damped, smooth pulse, {name}: rate 180 -> 360 elements {r:.2}, expected 2 (at least 1.8)"
        );
    }
}
