//! Mesh dispersion of the FE drill string against the exact 1D wave.
//!
//! A free uniform steel rod (the paper's rod section, 3.1 m plus one element of the same section
//! as the "bit", so the mesh is exactly uniform) ends in a dashpot matched to its impedance
//! `Z = EA/c`, so the incident wave leaves without reflection. No Rayleigh damping, every axial
//! mode kept: the time stepping is exact for the held input, and what remains is the error of the
//! spatial discretisation (the mesh's dispersion). A trapezoidal force (rise `t_r`, 200 us flat,
//! fall `t_r`) at the drill end gives, in 1D theory, the strain at the gauge
//!
//! ```text
//! eps(x, t) = -F(t - x/c) / (E A)
//! ```
//!
//! For each mesh and rise time this program measures, at the gauge 1.55 m from the drill end:
//! the peak overshoot beyond the plateau, the RMS error over the pulse (both in % of the plateau
//! strain F/(EA)) and the lag of the half-amplitude point of the front behind x/c + t_r/2. It
//! prints a Markdown table and the elements per rise length needed for 1 % and 5 % error.
//!
//! Run: `cargo run --release --example dispersion`

use tophammer::drill_string::{
    BoundaryParams, DrillStringModel, DrillStringParams, ModeSelection, ModesParams,
    RayleighParams, SegmentParams, StringInputs,
};

/// Trapezoid: rise `rise`, flat `flat`, fall `rise`, amplitude `amp`.
fn trapezoid(t: f64, amp: f64, rise: f64, flat: f64) -> f64 {
    if t <= 0.0 {
        0.0
    } else if t < rise {
        amp * t / rise
    } else if t < rise + flat {
        amp
    } else if t < 2.0 * rise + flat {
        amp * (2.0 * rise + flat - t) / rise
    } else {
        0.0
    }
}

/// Mean of the trapezoid over `[t0, t0 + dt]` (midpoint rule on 64 sub-intervals: exact on
/// each linear piece, so the only error is at the four kinks, below 1e-4 of the amplitude):
/// the zero-order hold that gives each step the impulse of the true force.
fn step_mean(t0: f64, dt: f64, amp: f64, rise: f64, flat: f64) -> f64 {
    const N: usize = 64;
    (0..N)
        .map(|i| trapezoid(t0 + (i as f64 + 0.5) * dt / N as f64, amp, rise, flat))
        .sum::<f64>()
        / N as f64
}

/// The rod of `n` elements over 3.1 m plus one more element of the same section, ended by a
/// matched dashpot.
fn model(n: usize) -> DrillStringModel {
    let rod = SegmentParams {
        n_elements: n,
        ..SegmentParams::paper_rod()
    };
    let h = rod.length_m / n as f64;
    let bit = SegmentParams {
        length_m: h,
        n_elements: 1,
        ..rod.clone()
    };
    let z = rod.impedance();
    let p = DrillStringParams {
        rod,
        bit,
        boundary: BoundaryParams {
            k_axial_n_per_m: 0.0,
            d_axial_n_s_per_m: z,
            ..Default::default()
        },
        rayleigh: RayleighParams {
            alpha_per_s: 0.0,
            beta_s: 0.0,
        },
        static_axial_force_n: 0.0,
        modes: ModesParams {
            selection: ModeSelection::PerFamily,
            count: 0,
            axial: n + 2,
            lateral: 0,
            roll: 0,
            static_correction: false,
        },
        lateral: Default::default(),
        model: Default::default(),
        time_step_s: 1e-6,
        gauge_positions_m: vec![1.55],
    };
    DrillStringModel::new(&p).expect("the dispersion model is valid")
}

/// One row of the study.
struct Row {
    n: usize,
    rise_us: f64,
    per_rise: f64,
    overshoot_pct: f64,
    rms_pct: f64,
    max_pct: f64,
    lag_us: f64,
}

fn measure(m: &DrillStringModel, n: usize, rise: f64) -> Row {
    let p = &m.params;
    let s = &m.reduced;
    let gauge = s.output_index("string.gauge_0.strain").expect("gauge");
    let (amp, flat) = (1e5, 200e-6);
    let c = p.rod.wave_speed();
    let ea = p.rod.youngs_modulus_pa * p.rod.area_m2;
    let x = p.gauge_positions_m[0];
    let plateau = amp / ea;
    let dt = s.dt();
    // Window: from the start to 150 us after the exact tail has passed, well before the first
    // (ideally zero) reflection from the dashpot returns at (2 L - x)/c ~ 0.9 ms.
    let t_end = x / c + 2.0 * rise + flat + 150e-6;
    let n_steps = (t_end / dt).ceil() as usize;
    let mut st = s.zero_state();
    let (mut sum2, mut max_err, mut peak) = (0.0f64, 0.0f64, 0.0f64);
    let mut prev = (0.0, 0.0);
    let mut t_half = f64::NAN;
    for k in 0..n_steps {
        let u = StringInputs {
            drill_axial_force_n: step_mean(k as f64 * dt, dt, amp, rise, flat),
            ..Default::default()
        };
        s.step(&mut st, &u);
        let t = (k + 1) as f64 * dt;
        let y = -s.output(&st, &u, gauge) / plateau; // compression positive, 1 = plateau
        let y_ref = trapezoid(t - x / c, amp, rise, flat) / amp;
        let e = y - y_ref;
        sum2 += e * e;
        max_err = max_err.max(e.abs());
        peak = peak.max(y);
        if t_half.is_nan() && y >= 0.5 {
            let (t0, y0) = prev;
            t_half = t0 + (t - t0) * (0.5 - y0) / (y - y0);
        }
        prev = (t, y);
    }
    // RMS over the pulse duration as it passes the gauge (not over the quiet lead-in).
    let pulse_steps = (2.0 * rise + flat) / dt;
    let h = p.rod.length_m / n as f64;
    Row {
        n,
        rise_us: rise * 1e6,
        per_rise: c * rise / h,
        overshoot_pct: 100.0 * (peak - 1.0),
        rms_pct: 100.0 * (sum2 / pulse_steps).sqrt(),
        max_pct: 100.0 * max_err,
        lag_us: 1e6 * (t_half - (x / c + 0.5 * rise)),
    }
}

/// Smallest elements-per-rise-length above which every measured case has `err <= limit`
/// (linear interpolation in log-log between the last failing and the first passing case,
/// taken over the cases sorted by elements per rise length).
fn threshold(rows: &[Row], err: impl Fn(&Row) -> f64, limit: f64) -> Option<f64> {
    let mut pts: Vec<(f64, f64)> = rows.iter().map(|r| (r.per_rise, err(r))).collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let last_fail = pts.iter().rposition(|&(_, e)| e > limit);
    match last_fail {
        None => Some(pts[0].0),
        Some(i) if i + 1 == pts.len() => None,
        Some(i) => {
            let (x0, e0) = pts[i];
            let (x1, e1) = pts[i + 1];
            let f = (limit.ln() - e0.ln()) / (e1.ln() - e0.ln());
            Some((x0.ln() + f * (x1.ln() - x0.ln())).exp())
        }
    }
}

fn main() {
    let meshes = [45, 90, 180, 360];
    let rises = [5e-6, 10e-6, 20e-6, 40e-6];
    let mut rows = Vec::new();
    for n in meshes {
        let m = model(n);
        for rise in rises {
            rows.push(measure(&m, n, rise));
        }
    }
    println!("| rod elements | h [cm] | rise [us] | elements per rise length c t_r / h | peak overshoot [%] | RMS error [%] | max error [%] | half-amplitude lag [us] |");
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|");
    for r in &rows {
        println!(
            "| {} | {:.2} | {:.0} | {:.2} | {:.2} | {:.2} | {:.1} | {:+.2} |",
            r.n,
            100.0 * 3.1 / r.n as f64,
            r.rise_us,
            r.per_rise,
            r.overshoot_pct,
            r.rms_pct,
            r.max_pct,
            r.lag_us
        );
    }
    println!();
    for (label, f) in [
        ("RMS error", (|r: &Row| r.rms_pct) as fn(&Row) -> f64),
        ("peak overshoot", |r: &Row| r.overshoot_pct.max(0.0)),
        ("max error", |r: &Row| r.max_pct),
    ] {
        for limit in [1.0, 5.0] {
            match threshold(&rows, f, limit) {
                Some(v) => {
                    println!("- {label} <= {limit} %: at least {v:.1} elements per rise length")
                }
                None => println!("- {label} <= {limit} %: not reached by the finest case"),
            }
        }
    }
}
