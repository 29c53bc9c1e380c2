//! The energy of one blow, as each figure of a run states it (docs/model.md, "Energy per
//! blow"): the pulse's free-end energy `A_F^2 ∫φ² dτ / Z` (255 J at the paper's 80 L/min and
//! 180 bar) arrives at a gauge attenuated by the rod's Rayleigh damping (227.9 J at 1.55 m).

#[path = "control_support.rs"]
mod support;

use support::{run, scenario};
use tophammer::percussion::default_pulse_profile;

/// The paper's rod (Table I): E, rho, A, and the Rayleigh coefficients alpha, beta.
const E: f64 = 210e9;
const RHO: f64 = 7850.0;
const AREA: f64 = 17e-4;
const ALPHA: f64 = 76.28e-8;
const BETA: f64 = 156.06e-8;
/// The incident force amplitude at 80 L/min: 210 MPa on the rod (docs/model/percussion.md).
const A_F: f64 = 210e6 * AREA;

/// The default pulse `A_F φ(t)` sampled every `dt` over its 200 us.
fn pulse(dt: f64) -> Vec<f64> {
    let rows = default_pulse_profile();
    let end = rows.last().unwrap()[0];
    let n = (end / dt).round() as usize;
    (0..=n)
        .map(|i| {
            let t = i as f64 * dt;
            let j = rows.partition_point(|r| r[0] <= t).clamp(1, rows.len() - 1);
            let ([t0, f0], [t1, f1]) = (rows[j - 1], rows[j]);
            A_F * (f0 + (f1 - f0) * ((t - t0) / (t1 - t0)).clamp(0.0, 1.0))
        })
        .collect()
}

/// The energy a gauge at `x` reads of the pulse, `E A c ∫ε² dt`, by the continuous rod with
/// Rayleigh damping (a mass-proportional drag `alpha` and a Kelvin-Voigt term `beta`): the
/// axial force `N(ω, x) = F(ω) e^{-i k x}`, `k = (ω/c) sqrt((1 - i alpha/ω) / (1 + i beta ω))`,
/// the strain `N / (E A (1 + i beta ω))`; Parseval over 0 to 200 kHz (the pulse's spectrum is
/// 1e-6 of its peak there). An independent method: no finite elements, no modes. With
/// `gauge = false`, the force's energy `∫N²/Z dt` instead (at `x = 0`: the pulse's own).
fn energy_in_the_continuous_rod(x: f64, gauge: bool) -> f64 {
    let dt = 0.1e-6;
    let f = pulse(dt);
    let c = (E / RHO).sqrt();
    let z = AREA * (E * RHO).sqrt();
    let dw = 2.0 * std::f64::consts::PI * 50.0;
    let mut sum = 0.0;
    for m in 0..4000 {
        let w = m as f64 * dw;
        // the trapezoid rule from w = 0: half the first bin, where nothing decays
        let weight = if m == 0 { 0.5 } else { 1.0 };
        let (mut re, mut im) = (0.0, 0.0);
        for (i, fi) in f.iter().enumerate() {
            let p = w * i as f64 * dt;
            re += fi * p.cos() * dt;
            im -= fi * p.sin() * dt;
        }
        // k = (w/c) sqrt(q), q = (1 - i a/w) / (1 + i b w): its decay -Im k
        let (qa, qb) = (if m == 0 { 0.0 } else { -ALPHA / w }, BETA * w);
        let den = 1.0 + qb * qb;
        let (qr, qi) = ((1.0 - qa * qb) / den, (qa - qb) / den);
        let mag = (qr * qr + qi * qi).sqrt();
        let sqrt_im = -((mag - qr) / 2.0).sqrt(); // principal root, Im < 0 as qi < 0
        let decay = -(w / c) * sqrt_im;
        let strain = if gauge { 1.0 / (1.0 + qb * qb) } else { 1.0 };
        sum += weight * (re * re + im * im) * (-2.0 * decay * x).exp() * strain * dw;
    }
    sum / (std::f64::consts::PI * z)
}

#[test]
fn the_pulses_free_end_energy_is_a_f_squared_times_the_profiles_square_integral_over_z() {
    // ∫φ² = 138.04 us for the default profile (docs/model/percussion.md), Z = 69.02 kN s/m
    let z = AREA * (E * RHO).sqrt();
    let expected = A_F * A_F * 138.037e-6 / z;
    let e0 = energy_in_the_continuous_rod(0.0, false);
    assert!(
        (e0 - expected).abs() < 1e-4 * expected,
        "free-end pulse energy {e0:.2} J by Parseval, expected {expected:.2} J (1e-4: Parseval on a 50 Hz grid is exact to 1e-6 for this 200 us pulse)"
    );
    assert!((expected - 254.9).abs() < 0.1, "{expected}");
}

#[test]
fn the_first_blow_at_the_gauge_carries_the_pulse_energy_attenuated_by_rayleigh_damping() {
    // The paper's first blow into the quiet rod (t < 4 ms, before the feed force builds up),
    // with Table I's damping: the incident window at the gauge holds this blow's wave alone.
    for x in [1.0, 1.55] {
        let sc = scenario(
            "paper.toml",
            &[
                "drilling.duration_s=0.004",
                "drilling.strain_period_s=1e-4",
                &format!("drill_string.gauge_positions_m=[{x}]"),
            ],
        );
        let (_, rec) = run(&sc);
        let measured = rec.column("blows", "wave.incident_energy").unwrap()[0];
        let expected = energy_in_the_continuous_rod(x, true);
        // 0.5 %: the 90-element rod's dispersion and the window's rounding to whole steps
        // (measured 234.4 J at 1.0 m and 227.4 J at 1.55 m against 235.0 and 227.9: 0.2 to 0.3 %
        // below)
        assert!(
            (measured - expected).abs() < 0.005 * expected,
            "first blow's incident energy at {x} m: {measured:.1} J, the continuous rod gives {expected:.1} J (+-0.5 %)"
        );
    }
}
