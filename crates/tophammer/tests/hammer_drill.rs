//! The coupled drill struck by a piston (`percussion.piston`, docs/model/hammer.md), on the
//! bundled `scenarios/hammer.toml`: its summary's energy per blow (the piston's kinetic energy
//! at impact, against `m v0^2 / 2` with `v0 = 2 sigma / (rho c)`), its energy balance over the
//! blows, a run saved and restored mid-blow, and the same drill on the wave string.

#[path = "control_support.rs"]
mod support;

use support::scenario;
use tophammer::drill_string::{ReducedString, StringModel, WaveString};
use tophammer::hammer::PistonParams;
use tophammer::record::Recorder;
use tophammer::scenario::Scenario;
use tophammer::simulator::{Drill, DrillState, DrillSummary, HammerState, StateOf, Stepper};

/// hammer.toml shortened to three blows (at 0, 16.7 and 33.3 ms), the gauge at 10 us.
fn short(extra: &[&str]) -> Scenario {
    let mut o = vec!["drilling.duration_s=0.04", "drilling.strain_period_s=1e-5"];
    o.extend_from_slice(extra);
    scenario("hammer.toml", &o)
}

/// The piston's energy `Σ a^2 dt / Z_p` of `h` \[J\].
fn piston_energy(h: &HammerState, p: &PistonParams, dt: f64) -> f64 {
    h.piston.waves.iter().map(|a| a * a).sum::<f64>() * dt / p.impedance()
}

/// `Σ m v0^2 / 2 = W_perc + contact loss + returned + E_p` to 0.1 %, and the contact loss
/// small: the piston's energy goes into the string or back to the piston.
fn assert_piston_energy_conserved<S: StringModel>(
    sc: &Scenario,
    state: &StateOf<S, tophammer::rock::RockContact>,
    sum: &DrillSummary,
    what: &str,
) {
    let p = sc.percussion.piston.as_ref().unwrap();
    let h = state.piston.as_ref().unwrap();
    // the piston's energy while in play (out of play it is counted as returned)
    let e_p = if h.piston.steps_left > 0 {
        piston_energy(h, p, sc.drill_string.time_step_s)
    } else {
        0.0
    };
    let out = state.totals.percussion_work_j + h.contact_loss_j + h.returned_j + e_p;
    // 0.1 %: the bound; each term is exact to rounding (docs/model/hammer.md), so
    // a missing term (a blow's energy, a returned piston) shows as percents
    let tol = 1e-3 * h.kinetic_in_j;
    assert!(
        (out - h.kinetic_in_j).abs() <= tol,
        "{what}: W_perc {} + contact loss {} + returned {} + in the piston {e_p} = {out} J, \
         expected the piston's kinetic energy {} J, tol {tol} J",
        state.totals.percussion_work_j,
        h.contact_loss_j,
        h.returned_j,
        h.kinetic_in_j
    );
    // gaps close within a step only when the string comes back to a piston at rest: small
    assert!(
        h.contact_loss_j.abs() <= 1e-2 * h.kinetic_in_j,
        "{what}: contact loss {} J, expected below 1 % of the {} J struck",
        h.contact_loss_j,
        h.kinetic_in_j
    );
    // the string's own balance: its Rayleigh dissipation is what is left, never negative
    assert!(
        sum.rayleigh_dissipation_j >= -1e-4 * state.totals.percussion_work_j,
        "{what}: Rayleigh dissipation {} J, expected >= 0 (1e-4 of the work)",
        sum.rayleigh_dissipation_j
    );
}

#[test]
fn the_hammer_scenario_reports_the_pistons_energy_per_blow_and_its_transfer_to_the_rock() {
    let sc = short(&[]);
    let mut rec = Recorder::in_memory();
    let (sum, state) = sc.run(&mut rec, None, None, |_| {}).unwrap();
    let h = sum
        .hammer
        .as_ref()
        .expect("the hammer's figures in the summary");
    assert_eq!(h.strikes, 3, "strikes in 40 ms at 60 Hz");
    assert_eq!(
        h.strikes, sum.blows,
        "the piston strikes every blow of the percussion"
    );
    // m v0^2 / 2 with v0 = 2 sigma / (rho c), sigma = 210 MPa at 80 L/min and 180 bar; the
    // piston's length on the 1 us grid is 193 steps of c dt / 2 for 193.3: 0.2 % short
    let p = sc.percussion.piston.as_ref().unwrap();
    let (rho, c) = (p.density_kg_per_m3, p.wave_speed());
    let sigma = 210e6;
    let v0 = 2.0 * sigma / (rho * c);
    let expect = 0.5 * rho * p.area_m2 * p.length_m * v0 * v0;
    assert!(
        (h.piston_energy_per_blow_j - expect).abs() <= 5e-3 * expect,
        "piston energy per blow {} J, expected m v0^2 / 2 = {expect} J, tol 0.5 %",
        h.piston_energy_per_blow_j
    );
    assert!(
        h.rock_transfer_efficiency > 0.0 && h.rock_transfer_efficiency < 1.0,
        "transfer efficiency to the rock {} outside (0, 1)",
        h.rock_transfer_efficiency
    );
    assert_piston_energy_conserved::<ReducedString>(&sc, &state, &sum, "FE string");
}

#[test]
fn a_hammer_run_saved_and_restored_mid_blow_continues_bit_for_bit() {
    let sc = short(&["drilling.duration_s=0.02"]);
    let drill: Drill = sc.drill().unwrap();
    let h = drill.coupling().exchange_period_s;
    let step_to = |stepper: &mut Stepper<ReducedString>, st: &mut DrillState, until: f64| {
        while st.t < until - 1e-9 {
            let cmds = sc.drilling.commands.values_at(st.t);
            drill
                .advance(stepper, st, &cmds, st.t + h, &mut (), None)
                .unwrap();
        }
    };
    let mut whole = drill.initial_state().unwrap();
    step_to(&mut Stepper::new(&drill).unwrap(), &mut whole, 0.02);
    // 2 ms: the first blow's piston is in play (its window is 5 ms)
    let mut first = drill.initial_state().unwrap();
    step_to(&mut Stepper::new(&drill).unwrap(), &mut first, 2e-3);
    let in_play = first.piston.as_ref().unwrap().piston.steps_left > 0;
    assert!(in_play, "the piston should still be in play at 2 ms");
    let bytes = first.to_bytes().unwrap();
    let mut restored = DrillState::from_bytes(&bytes).unwrap();
    step_to(&mut Stepper::new(&drill).unwrap(), &mut restored, 0.02);
    assert!(
        whole.to_bytes().unwrap() == restored.to_bytes().unwrap(),
        "the restored run's state at 20 ms differs from the uninterrupted run's"
    );
}

#[test]
fn the_hammer_drill_runs_on_the_wave_string_and_conserves_the_pistons_energy() {
    let sc = short(&["drill_string.model=\"wave\"", "drilling.duration_s=0.02"]);
    let drill = sc.wave_drill().unwrap();
    let mut rec = Recorder::in_memory();
    let (sum, state) = sc.run_on(&drill, &mut rec, None, None, |_| {}).unwrap();
    assert_eq!(
        sum.hammer.as_ref().unwrap().strikes,
        2,
        "strikes in 20 ms at 60 Hz"
    );
    assert_piston_energy_conserved::<WaveString>(&sc, &state, &sum, "wave string");
}
