//! The string's modal damping against Table I (issue 26): Rayleigh damping `D = alpha M +
//! beta K` with `alpha = 76.28e-8 1/s`, `beta = 156.06e-8 s`. On a string whose boundary adds
//! neither spring nor damper, `D` is proportional, each mass-normalised mode of
//! `K phi = w^2 M phi` decouples and obeys `q'' + (alpha + beta w^2) q' + w^2 q = 0`:
//!
//! ```text
//! lambda = -sigma +- i w_d,   sigma = (alpha + beta w^2)/2,   w_d = sqrt(w^2 - sigma^2)
//! q(t) = q0 e^(-sigma t) (cos w_d t + sigma/w_d sin w_d t)     (released from rest)
//! ```
//!
//! Table I's values are written here, not taken from the defaults, so a swap of `alpha` and
//! `beta` anywhere (defaults, assembly) shows.

use tophammer::drill_string::{
    BoundaryParams, DrillStringModel, DrillStringParams, Family, StringInputs,
};

/// Table I: alpha \[1/s\] and beta \[s\].
const ALPHA: f64 = 76.28e-8;
const BETA: f64 = 156.06e-8;

/// Clamping spring \[N/m, N m/rad\]: the boundary spring is not in Rayleigh's `K`, so a
/// finite one would make `D` non-proportional by `beta k phi_b^2` per mode; a clamp's mode
/// shapes have `phi_b ~ EA eps / k`, so that term is `(EA eps)^2 / k`, about 1e-8 of `w^2`.
/// (A free bit end cannot be used: the rigid mode's eigenvalues 0 and -alpha = -7.6e-7 1/s
/// make the first-order matrix nearly defective.)
const CLAMP: f64 = 1e16;

/// The paper's string (default Rayleigh damping) clamped at the bit without a damper, every
/// family fixed at the drill end but the axial one (free there, loaded by the drill force).
fn undamped_boundary(axial: usize) -> DrillStringModel {
    let mut p = DrillStringParams {
        boundary: BoundaryParams {
            k_axial_n_per_m: CLAMP,
            d_axial_n_s_per_m: 0.0,
            k_lateral_n_per_m: CLAMP,
            d_lateral_n_s_per_m: 0.0,
            k_roll_n_m_per_rad: CLAMP,
            d_roll_n_m_s_per_rad: 0.0,
        },
        ..Default::default()
    };
    p.modes.axial = axial;
    DrillStringModel::new(&p).unwrap()
}

fn sigma(w2: f64) -> f64 {
    (ALPHA + BETA * w2) / 2.0
}

#[test]
fn modal_decay_rates_are_rayleigh_alpha_plus_beta_w2_over_two() {
    let m = undamped_boundary(50);
    for fam in [Family::Axial, Family::Lateral, Family::Roll] {
        let w2: Vec<f64> = m.modes.family(fam).omega2.clone();
        let mut lambdas: Vec<_> = m
            .reduced
            .eigenvalues()
            .into_iter()
            .filter(|(f, l)| *f == fam && l.im > 0.0)
            .map(|(_, l)| l)
            .collect();
        lambdas.sort_by(|a, b| a.im.total_cmp(&b.im));
        let kept = m.reduced.kept_counts()[fam.index()];
        assert_eq!(lambdas.len(), kept, "{fam:?}: every kept mode oscillates");
        for (k, l) in lambdas.iter().enumerate() {
            let w2k = w2[k];
            let (s, wd) = (sigma(w2k), (w2k - sigma(w2k).powi(2)).sqrt());
            // Both come from eigendecompositions with residuals ~1e-15 of |lambda| (up to
            // 3e5 1/s), the clamp's non-proportional part is 1e-8 of beta w^2: 1e-9 |lambda|
            // plus 1e-6 sigma. A swap of alpha and beta changes sigma by half at every mode.
            // w from the generalized symmetric EVD and w_d from the complex one agree to
            // 5e-9 relative (measured): 2e-8 |lambda|.
            let tol = 1e-9 * l.norm() + 1e-6 * s;
            let tol_im = 2e-8 * l.norm();
            assert!(
                (-l.re - s).abs() < tol && (l.im - wd).abs() < tol_im,
                "{fam:?} mode {k}: lambda = {:.6} + {:.6} i, expected -(alpha + beta w^2)/2 = \
                 {:.6} and w_d = {wd:.6} (w = {:.3} rad/s, tolerances {tol:.2e}, {tol_im:.2e})",
                l.re,
                l.im,
                -s,
                w2k.sqrt()
            );
        }
    }
}

#[test]
fn a_released_mode_decays_freely_at_its_rayleigh_rate() {
    // Mode 0 (the first axial mode, about 400 Hz clamped-free, sigma = 4.9 1/s) and mode 20
    // (about 16 kHz, sigma = 8e3 1/s), each released from rest over 3 ms (3000 exact steps,
    // 25 e-folds of mode 20, 0.015 of mode 0): the mode keeps its shape (proportional
    // damping couples no other mode) and follows the closed form above.
    let m = undamped_boundary(50);
    let s = &m.reduced;
    let r = s.kept_counts()[Family::Axial.index()];
    let w2 = &m.modes.family(Family::Axial).omega2;
    let q0 = 1e-5;
    for mode in [0, 20] {
        let mut q = vec![0.0; r];
        q[mode] = q0;
        let mut st = s.zero_state();
        s.set_reduced_coordinates(&mut st, Family::Axial, &q, &vec![0.0; r])
            .unwrap();
        let (sg, wd) = (sigma(w2[mode]), (w2[mode] - sigma(w2[mode]).powi(2)).sqrt());
        let zero = StringInputs::default();
        for k in 1..=3000 {
            s.step(&mut st, &zero);
            if k % 100 != 0 {
                continue;
            }
            let t = k as f64 * s.dt();
            let exact = q0 * (-sg * t).exp() * ((wd * t).cos() + sg / wd * (wd * t).sin());
            let (qs, _) = s.reduced_coordinates(&st, Family::Axial).unwrap();
            // The exact step in diagonal form reproduces e^(lambda t) to rounding; the
            // frequencies of the two eigen-solutions agree to 1e-8 relative, a phase error of
            // 1e-7 rad over w t <= 8 rad (mode 0; mode 20 has decayed by e^-25): 1e-6 of the
            // amplitude. Swapping alpha and beta moves mode 0 by 0.7 % of it at 3 ms.
            let tol = 1e-6 * q0;
            let other = (0..r)
                .filter(|&j| j != mode)
                .fold(0.0f64, |a, j| a.max(qs[j].abs()));
            assert!(
                (qs[mode] - exact).abs() < tol && other < tol,
                "mode {mode} at t = {t:.4} s: q = {:.6e}, closed form {exact:.6e}, largest other \
                 mode {other:.2e} (tolerance {tol:.1e})",
                qs[mode]
            );
        }
    }
}
