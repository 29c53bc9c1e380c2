//! The rock-drill body and the damper onto the shank (issue 21, docs/model/hammer.md, "Body
//! and damper"): a compressive wave returning to the shank against the dashpot-end
//! reflection of 1-D theory, the body and damper's static equilibrium under the feed force,
//! and the bundled `scenarios/hammer_rock.toml` (piston, body and damper, indentation law,
//! penetration from the wave).

#[path = "control_support.rs"]
mod support;
#[path = "wave_support.rs"]
mod wave;

use support::{run, scenario};
use tophammer::drill_string::{
    BoundaryParams, DrillStringParams, SegmentParams, StringInputs, WaveString,
};
use tophammer::hammer::{contact_step, Damper, DamperParams, DrillEnd};

/// A uniform 3.25 m rod on the wave string (bit of the rod's section), its bit end free, no
/// damping: `Z = E A / c`.
fn free_rod() -> (WaveString, f64) {
    let rod = SegmentParams::paper_rod();
    let bit = SegmentParams {
        length_m: 0.15,
        ..rod.clone()
    };
    let z = rod.youngs_modulus_pa * rod.area_m2
        / (rod.youngs_modulus_pa / rod.density_kg_per_m3).sqrt();
    let p = DrillStringParams {
        rod,
        bit,
        boundary: BoundaryParams {
            k_axial_n_per_m: 0.0,
            d_axial_n_s_per_m: 0.0,
            ..Default::default()
        },
        rayleigh: wave::no_damping(),
        static_axial_force_n: 0.0,
        gauge_positions_m: vec![1.55],
        ..Default::default()
    };
    (WaveString::new(&p).unwrap(), z)
}

/// A compressive pulse `F_i` of length `T`, sent up the rod from its free bit end, meets the
/// damper at the shank (a dashpot `c` only): 1-D theory gives the force at the shank
/// `2 F_i c / (c + Z)` and the reflection `R = (c − Z)/(c + Z)`, so the damper takes
/// `(1 − R²) F_i² T / Z` of the pulse's energy. On the wave string with the damper solved at
/// each step both hold to rounding (tolerance 1e-9 relative: the characteristics are exact for
/// forces held over a step).
#[test]
fn a_compressive_pulse_returning_to_the_shank_is_absorbed_in_the_damper_by_1_minus_r_squared() {
    let (s, z) = free_rod();
    let dt = s.dt();
    let (f_i, n_pulse) = (200e3, 100);
    let e_i = f_i * f_i * n_pulse as f64 * dt / z;
    let ix = s.output_index("string.drill_end.displacement").unwrap();
    let iu = s.output_index("string.bit.displacement").unwrap();
    let iv = s.output_index("string.bit.velocity").unwrap();
    let end = DrillEnd::new(&s);
    // up the rod in 628 us, 100 us of reflection, back down to the bit by 1356 us
    let n = 1300;
    for c in [0.5 * z, z, 3.0 * z] {
        let params = DamperParams {
            stiffness_n_per_m: 0.0,
            damping_n_s_per_m: c,
            free_travel_m: 5e-3,
        };
        let d = Damper::new(params, dt).unwrap();
        let mut st = s.zero_state();
        let (mut x_s, mut f_d, mut absorbed, mut peak) = (0.0, 0.0, 0.0, 0.0f64);
        for k in 0..n {
            let mut inp = StringInputs {
                drill_axial_force_n: f_d,
                // positive into the rock: a compressive pulse pushes the bit end up the rod
                bit_axial_force_n: if k < n_pulse { -f_i } else { 0.0 },
                ..Default::default()
            };
            s.step(&mut st, &inp);
            let x_u_v = [ix, iu, iv].map(|i| s.output(&st, &inp, i));
            let h = contact_step(
                &end,
                None,
                Some((&d, x_s)),
                (&s, &mut st, &mut inp),
                f_d,
                x_u_v,
            );
            absorbed += h.damper_n * (x_s - h.x_u_v[0]);
            (x_s, f_d) = (h.x_u_v[0], h.damper_n);
            peak = peak.max(f_d);
        }
        let r = (c - z) / (c + z);
        let (f_expect, w_expect) = (2.0 * f_i * c / (c + z), (1.0 - r * r) * e_i);
        assert!(
            (peak - f_expect).abs() <= 1e-9 * f_expect,
            "c = {c:.4e} N s/m: damper force {peak:.6e} N, expected 2 F_i c/(c + Z) = \
             {f_expect:.6e} N (tol 1e-9 relative)"
        );
        assert!(
            (absorbed - w_expect).abs() <= 1e-9 * e_i,
            "c = {c:.4e} N s/m: damper work {absorbed:.6e} J, expected (1 - R^2) E_i = \
             {w_expect:.6e} J with R = {r:.4} (tol 1e-9 of E_i = {e_i:.4e} J)"
        );
    }
}

/// With the percussion off the feed presses the bit onto the rock through the body and the
/// damper until everything rests: the body (the feed's moving mass) at rest, the damper's
/// force the cylinder's net force `p_A A_A − p_B A_B − F_friction + F_stop` (the body's force
/// balance at rest), its compression that force over `k_d`, and the same force at the bit
/// (the string's statics).
#[test]
fn under_the_feed_force_the_body_rests_on_the_damper_compressed_by_f_over_k() {
    let sc = scenario(
        "hammer_rock.toml",
        &[
            "drilling.duration_s=0.3",
            "drilling.commands.percussion_flow_m3_per_s={ constant = 0.0 }",
            "drilling.strain_period_s=1e-3",
        ],
    );
    let drill = support::drill(&sc);
    let mut stepper = tophammer::simulator::Stepper::new(&drill).unwrap();
    let mut state = drill.initial_state().unwrap();
    let cmds = sc.drilling.commands.values_at(0.0);
    drill
        .advance(&mut stepper, &mut state, &cmds, 0.3, &mut (), None)
        .unwrap();
    let plant = stepper.begin_interval(&drill, &mut state).unwrap();
    let fo = &plant.feed;
    let f_cyl = fo.hydraulic_force - fo.friction_force + fo.stop_force;
    let fl = &state.feed_load;
    let k = sc.percussion.damper.stiffness_n_per_m;
    let delta = -fl.drill_end_m;
    eprintln!(
        "static: v {:.3e} m/s, F_cyl {f_cyl:.6e} N, damper {:.6e} N (mean {:.6e}), k delta \
         {:.6e} N, contact {:.6e} N, blows {}",
        fo.velocity,
        fl.damper_n,
        fl.damper_mean_n,
        k * delta,
        fl.contact_n,
        state.percussion.blows
    );
    assert_eq!(state.percussion.blows, 0, "the percussion is off");
    assert!(
        fo.velocity.abs() < 1e-4,
        "body velocity {} m/s: at rest",
        fo.velocity
    );
    // the body's force balance holds exactly at rest; what is left is the string's ringing
    // in the interval means and the explicit hold of the damper's mean over an interval
    // (measured 2e-7 of the force): 1e-5
    let tol = 1e-5 * f_cyl.abs();
    for (what, f) in [
        ("damper force k delta", k * delta),
        ("damper mean force", fl.damper_mean_n),
        ("bit contact force", fl.contact_n),
    ] {
        assert!(
            (f - f_cyl).abs() <= tol,
            "{what} {f:.6e} N, expected the cylinder's net force {f_cyl:.6e} N (tol {tol:.3e})"
        );
    }
}

/// The bundled combined scenario over its first 40 ms (three blows): the summary's efficiency
/// per blow (the rock's loop work over the blow's net work into the string) lies in (0, 1)
/// (Lundberg's single-pulse optimum does not bound it: the piston sitting at the shank and the
/// damper send the returning waves back to the rock); the damper's work is the feed's work
/// on the string, reversed, and its dissipation non-negative.
#[test]
fn the_hammer_rock_scenario_reports_the_efficiency_per_blow_and_closes_its_energy() {
    let sc = scenario(
        "hammer_rock.toml",
        &["drilling.duration_s=0.04", "drilling.strain_period_s=1e-5"],
    );
    let (s, _) = run(&sc);
    let h = s.hammer.clone().unwrap();
    let d = s.damper.clone().unwrap();
    eprintln!("{s:#?}");
    assert!(
        s.blow_efficiency > 0.0 && s.blow_efficiency < 1.0,
        "efficiency per blow {:.4}: expected in (0, 1)",
        s.blow_efficiency
    );
    assert!(h.strikes >= 3, "strikes {}", h.strikes);
    assert!(
        d.dissipated_j >= 0.0 && (d.absorbed_j + s.feed_work_j).abs() <= 1e-9 * d.absorbed_j.abs(),
        "damper: absorbed {} J = -feed work {} J, stored {} J, dissipated {} J >= 0",
        d.absorbed_j,
        s.feed_work_j,
        d.stored_j,
        d.dissipated_j
    );
}

/// Energy over a blow (issue 21): without Rayleigh damping nothing but the rock, the damper,
/// the piston and the numerics may take energy, so
/// `m v0^2/2 = E_string + W_rock + E_d + D_d + returned to the piston + E_p + contact loss + L_static`
/// closes; the remainder (the summary's `rayleigh_dissipation_j`) within 0.1 % of the energy
/// struck.
#[test]
fn energy_is_conserved_over_a_blow_of_the_combined_drill() {
    let sc = scenario(
        "hammer_rock.toml",
        &[
            "drilling.duration_s=0.012",
            "drilling.strain_period_s=1e-5",
            "drill_string.rayleigh.alpha_per_s=0.0",
            "drill_string.rayleigh.beta_s=0.0",
        ],
    );
    let (s, _) = run(&sc);
    let h = s.hammer.clone().unwrap();
    let d = s.damper.clone().unwrap();
    let rest = s.rayleigh_dissipation_j;
    let tol = 1e-3 * h.piston_energy_per_blow_j * h.strikes as f64;
    eprintln!(
        "struck {} J: string {} rock {} damper {} piston back {} contact {} static {} rest {rest}",
        h.piston_energy_per_blow_j * h.strikes as f64,
        s.string_energy_j,
        s.rock_energy_j,
        d.absorbed_j,
        h.returned_to_piston_j,
        h.contact_loss_j,
        s.static_correction_loss_j
    );
    assert!(
        rest.abs() <= tol,
        "energy not accounted for over a blow without Rayleigh damping: {rest:.4e} J, expected \
         0 within {tol:.3e} J (0.1 % of the energy struck)"
    );
}

#[test]
fn figures_per_blow_do_not_depend_on_where_in_a_cycle_the_run_ends() {
    // The craters are counted per complete blow cycle (a blow's start to the next's: its
    // crater forms after its force has ended, and the string lands again after its rebound).
    // Two runs of hammer_rock.toml ending 36 ms and 48 ms in, within the same cycle (the third
    // blow's, from about 33 ms to 50 ms: 60 Hz), give the same per-blow figures to the bit:
    // the cycles before the last blow's start are the same two. Counting every crater so far
    // over the blows whose force had ended gave a figure that moved as the third blow's crater
    // and landings came in (and 1.21 of efficiency at 20 ms).
    let at = |t: f64| {
        let sc = support::scenario("hammer_rock.toml", &[&format!("drilling.duration_s={t}")]);
        support::run(&sc).0
    };
    let (a, b) = (at(0.036), at(0.048));
    assert_eq!(a.blows, b.blows, "both runs end in the same cycle");
    assert!(a.blows >= 3, "{} blows", a.blows);
    for (name, x, y) in [
        (
            "indentation_per_blow_m",
            a.indentation_per_blow_m,
            b.indentation_per_blow_m,
        ),
        (
            "rock_work_per_blow_j",
            a.rock_work_per_blow_j,
            b.rock_work_per_blow_j,
        ),
    ] {
        assert!(x > 0.0, "{name} = {x}");
        assert_eq!(x, y, "{name}: {x} at 36 ms, {y} at 48 ms");
    }
}
