//! The unilateral bit-rock contact (`rock.bit_contact = "unilateral"`, `rock/contact.rs`)
//! against 1D wave theory (a free end reflects a pulse fully with the opposite sign), an
//! independent string model built with a free bit end, and the linear law in compression.

#[path = "wave_support.rs"]
mod support;

use support::{mean, trapezoid, uniform_rod};
use tophammer::drill_string::{
    BoundaryParams, DrillStringModel, DrillStringParams, ModesParams, StringInputs,
};
use tophammer::rock::{BitContact, BitEnd, BitState, RockContact};

/// What a run returns: gauge strain, and whether the linear law was ever tensile.
struct Run {
    t: Vec<f64>,
    strain: Vec<f64>,
    tensile_steps: usize,
}

/// `n` steps of `model` with drill-end force `static_n + pulse(t)` from the static state under
/// `static_n`, the bit end under `law` against a rock equal to the model's boundary (the
/// coupling of `Drill::run_inner`: the contact force from the last step, held).
fn run(
    model: &DrillStringModel,
    law: BitContact,
    n: usize,
    static_n: f64,
    pulse: impl Fn(f64) -> f64,
) -> Run {
    let s = &model.reduced;
    let i_g = s.output_index("string.gauge_0.strain").unwrap();
    let i_u = s.output_index("string.bit.displacement").unwrap();
    let i_v = s.output_index("string.bit.velocity").unwrap();
    let b = s.boundary();
    let kd = (b.k_axial_n_per_m, b.d_axial_n_s_per_m);
    let mut inp = StringInputs {
        drill_axial_force_n: static_n,
        ..Default::default()
    };
    let mut st = s.static_state(&inp);
    let bit = BitEnd::new(RockContact::from(law), s);
    let mut bs = BitState::default();
    let mut r = Run {
        t: Vec::with_capacity(n),
        strain: Vec::with_capacity(n),
        tensile_steps: 0,
    };
    for k in 0..n {
        inp.drill_axial_force_n = static_n + pulse((k as f64 + 0.5) * s.dt());
        inp.bit_axial_force_n = bit.input(&bs, kd);
        s.step(&mut st, &inp);
        let uv = (s.output(&st, &inp, i_u), s.output(&st, &inp, i_v));
        if bit
            .after_step(s, &mut st, &mut inp, &mut bs, kd, uv)
            .0
            .tensile
        {
            r.tensile_steps += 1;
        }
        r.t.push((k + 1) as f64 * s.dt());
        r.strain.push(s.output(&st, &inp, i_g));
    }
    r
}

#[test]
fn lifted_off_the_bit_end_is_free_and_reflects_the_pulse_fully_inverted() {
    // A uniform 3.25 m rod (bit = rod section, no area step), no damping, every axial mode,
    // on the paper's stiff boundary (k = 300 MN/m, d = 4.63e6 N s/m = 67 Z). A tensile pulse
    // (-100 kN, 20 us rise, 250 us flat) reaches the bit: the linear law would pull the bit,
    // the unilateral law lets it go, so the end is free and 1D theory gives R = -1: the
    // reflected plateau at the gauge equals minus the incident one. The linear law on the same
    // rock gives R = (d - Z)/(d + Z) = +0.97 (a nearly fixed end). Tolerance 0.02 on R, as in
    // drill_string_waves (the mesh's ripple on a 20 us front, averaged over the plateau).
    let d = 4.63e6;
    let model = uniform_rod(300e6, d);
    let (p, rod) = (&model.params, &model.params.rod);
    let (amp, rise, flat) = (-1e5, 20e-6, 250e-6);
    let c = rod.wave_speed();
    let (x, l) = (1.55, p.total_length());
    let (t_inc, t_ref) = (x / c + rise, (2.0 * l - x) / c + rise);
    let ratio = |law| {
        let r = run(&model, law, 1300, 0.0, |t| trapezoid(t, amp, rise, flat));
        let inc = mean(&r.t, &r.strain, t_inc + 20e-6, t_inc + flat - 20e-6);
        let refl = mean(&r.t, &r.strain, t_ref + 20e-6, t_ref + flat - 20e-6);
        (refl / inc, inc)
    };
    let (r_uni, inc) = ratio(BitContact::Unilateral);
    let ea = rod.youngs_modulus_pa * rod.area_m2;
    assert!(
        (inc - (-amp / ea)).abs() < 0.02 * (amp / ea).abs(),
        "incident plateau {inc:.4e}, expected -F/(EA) = {:.4e} (tensile)",
        -amp / ea
    );
    assert!(
        (r_uni + 1.0).abs() < 0.02,
        "free end: R = {r_uni:.4}, expected -1 (tolerance 0.02)"
    );
    let (r_lin, _) = ratio(BitContact::Linear);
    let z = rod.impedance();
    assert!(
        r_lin > 0.9,
        "linear law: R = {r_lin:.4}, expected about (d - Z)/(d + Z) = {:.3}",
        (d - z) / (d + z)
    );
}

#[test]
fn the_paper_string_lifted_off_matches_a_model_built_with_a_free_bit_end() {
    // The paper string (rod + bit with its area step, paper damping, every axial mode: what
    // `Drill::new` requires for this law) under a tensile pulse: the unilateral law on the
    // paper's boundary cancels the boundary built into the modes; an independent model, built
    // and reduced with k = 1 kN/m, d = 0 at the bit (its own eigenproblem and modes), has a
    // free end. The gauge strains must agree within 7 % of the incident peak over 1.5 ms (the
    // incident pulse, its reflection and the second reflection from the drill end): they
    // agree to 4 digits until the reflection returns; the law holds the bit free at the end
    // of each step, while within the step the built-in damper still acts on the bit node
    // (its time constant m/d is about 50 ns, the step 1 us), which shows in the reflection's
    // ringing in the bit (measured 5.1 %; without the area step R = -1 within 2 %, above).
    let d0 = DrillStringParams::default();
    let p = DrillStringParams {
        modes: ModesParams {
            axial: 95,
            ..d0.modes
        },
        ..d0
    };
    let free = DrillStringParams {
        boundary: BoundaryParams {
            // a 1 kN/m spring keeps the rigid-body mode from being defective (k = 0 gives a
            // double zero eigenvalue); its force over the test is below 0.1 N
            k_axial_n_per_m: 1e3,
            d_axial_n_s_per_m: 0.0,
            ..p.boundary
        },
        ..p.clone()
    };
    let pulse = |t| trapezoid(t, -1e5, 20e-6, 200e-6);
    let a = run(
        &DrillStringModel::new(&p).unwrap(),
        BitContact::Unilateral,
        1500,
        0.0,
        pulse,
    );
    let b = run(
        &DrillStringModel::new(&free).unwrap(),
        BitContact::Linear,
        1500,
        0.0,
        pulse,
    );
    let peak = b.strain.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let err = a
        .strain
        .iter()
        .zip(&b.strain)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    assert!(
        err < 0.07 * peak,
        "max |strain difference| {err:.3e} = {:.2} % of the peak {peak:.3e} (tolerance 7 %)",
        100.0 * err / peak
    );
    assert!(a.tensile_steps > 1000, "the bit must stay lifted off");
}

#[test]
fn in_compression_the_unilateral_law_is_the_linear_one_bit_for_bit() {
    // A 200 kN static feed force and a 100 kN compressive blow on the paper string: the linear
    // law never turns tensile, so the unilateral law must give the identical strain record.
    let model = DrillStringModel::new(&DrillStringParams::default()).unwrap();
    let pulse = |t| trapezoid(t, 1e5, 20e-6, 200e-6);
    let lin = run(&model, BitContact::Linear, 2000, 2e5, pulse);
    let uni = run(&model, BitContact::Unilateral, 2000, 2e5, pulse);
    assert_eq!(lin.tensile_steps, 0, "the test must stay in compression");
    assert_eq!(lin.strain, uni.strain);
}
