//! Shared helpers of the stress-wave tests `drill_string_waves.rs` and `rock_contact.rs`
//! (included by `#[path]`; no tests of its own).
#![allow(dead_code)]

use tophammer::drill_string::{
    BoundaryParams, DrillStringModel, DrillStringParams, ModeSelection, ModesParams,
    RayleighParams, SegmentParams,
};
use tophammer::impact::PulseSpec;

/// A trapezoidal force pulse: linear rise over `rise`, flat `flat`, linear fall over `rise`.
pub fn trapezoid(t: f64, amp: f64, rise: f64, flat: f64) -> f64 {
    PulseSpec::Trapezoid {
        amplitude_n: amp,
        rise_time_s: rise,
        flat_time_s: flat,
        fall_time_s: rise,
    }
    .force(t)
}

/// Mean of `y` over `t0 <= t < t1`.
pub fn mean(t: &[f64], y: &[f64], t0: f64, t1: f64) -> f64 {
    let v: Vec<f64> = t
        .iter()
        .zip(y)
        .filter(|(t, _)| (t0..t1).contains(*t))
        .map(|(_, y)| *y)
        .collect();
    v.iter().sum::<f64>() / v.len() as f64
}

/// Rayleigh damping off.
pub fn no_damping() -> RayleighParams {
    RayleighParams {
        alpha_per_s: 0.0,
        beta_s: 0.0,
    }
}

/// All axial modes (no truncation), one lateral and one roll mode (not used here).
pub fn all_axial(n: usize) -> ModesParams {
    ModesParams {
        selection: ModeSelection::PerFamily,
        count: 0,
        axial: n,
        lateral: 1,
        roll: 1,
        ..Default::default()
    }
}

/// A uniform 3.25 m rod (bit = rod section) with the given axial boundary, no Rayleigh damping,
/// 180 + 9 elements (h = 1.7 cm) and every axial mode: a sharp wave front, so that
/// wave-theory timing and levels can be read off to about a percent.
pub fn uniform_rod(k: f64, d: f64) -> DrillStringModel {
    let rod = SegmentParams {
        n_elements: 180,
        ..SegmentParams::paper_rod()
    };
    let bit = SegmentParams {
        length_m: 0.15,
        n_elements: 9,
        ..rod.clone()
    };
    let p = DrillStringParams {
        rod,
        bit,
        boundary: BoundaryParams {
            k_axial_n_per_m: k,
            d_axial_n_s_per_m: d,
            ..Default::default()
        },
        rayleigh: no_damping(),
        static_axial_force_n: 0.0,
        modes: all_axial(190),
        gauge_positions_m: vec![1.55],
        ..Default::default()
    };
    DrillStringModel::new(&p).unwrap()
}

/// The paper's rod and bit with lengths of `steps` (rod, bit) cells of `cdt` \[m\] (a wave
/// grid's: nothing rounded), `n_rod` rod elements and the bit's in proportion (4 per 90).
pub fn segments_on_grid(
    n_rod: usize,
    cdt: f64,
    steps: (f64, f64),
) -> (SegmentParams, SegmentParams) {
    let n_bit = n_rod * 4 / 90;
    let rod = SegmentParams {
        length_m: steps.0 * cdt,
        n_elements: n_rod,
        ..SegmentParams::paper_rod()
    };
    let bit = SegmentParams {
        length_m: steps.1 * cdt,
        n_elements: n_bit,
        ..SegmentParams::paper_bit()
    };
    (rod, bit)
}
