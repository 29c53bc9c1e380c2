//! Work of the TR-BDF2 integrator on the circuits: right-hand-side evaluations per step in the
//! coupled drill's use (0.1 ms exchange intervals, the paper scenario's commands), and the
//! history-free contract (a circuit that has already run, continued from a cloned state, gives
//! the same bits as a fresh one).

use tophammer::hydraulics::integrator::SolverStats;
use tophammer::hydraulics::*;
use tophammer::units::BAR;

const EXCHANGE_S: f64 = 1.0e-4;

fn paper_inputs(f_ext: f64, t_load: f64) -> (FeedInputs, RotationInputs) {
    (
        FeedInputs {
            valve_command: 1.0,
            requested_supply_pressure_pa: 160.0 * BAR,
            external_force_n: f_ext,
        },
        RotationInputs {
            valve_command: 0.8,
            requested_supply_pressure_pa: 190.0 * BAR,
            load_torque_nm: t_load,
        },
    )
}

/// Both circuits from rest over `t_end` in 0.1 ms intervals; the work counters of each.
fn run(
    t_end: f64,
    f_ext: f64,
    t_load: f64,
) -> (SolverStats, SolverStats, FeedState, RotationState) {
    let (fin, rin) = paper_inputs(f_ext, t_load);
    let mut feed = FeedCircuit::new(FeedCircuitParams::default()).unwrap();
    let mut rot = RotationCircuit::new(RotationCircuitParams::default()).unwrap();
    let mut fs = feed.initial_state(0.0, 0.1);
    let mut rs = rot.initial_state(0.0);
    let n = (t_end / EXCHANGE_S).round() as usize;
    for k in 0..n {
        let t_next = (k + 1) as f64 * EXCHANGE_S;
        feed.advance(&mut fs, t_next, &fin).unwrap();
        rot.advance(&mut rs, t_next, &rin).unwrap();
    }
    (feed.solver_stats(), rot.solver_stats(), fs, rs)
}

fn per_step(s: &SolverStats) -> f64 {
    s.rhs_evaluations as f64 / (s.accepted + s.rejected + s.newton_failures) as f64
}

#[test]
fn an_exchange_interval_of_the_max_step_takes_one_step() {
    // 0.3 s in 0.1 ms intervals is 3000 intervals of exactly the max step (0.1 ms); before the
    // rounding slack in `integrate`, t_end − t came out an ulp above the max step in 46 % of
    // them, each then split into two half steps (4400 steps). Allowed: 200 more for the
    // start-up from rest (the first step is 1 us), the spool's breakpoints, rejections and
    // Newton failures (measured: 3032 to 3154)
    for (label, f_ext, t_load) in [("free", 0.0, 0.0), ("drilling", 30.0e3, 400.0)] {
        let (f, r, _, _) = run(0.3, f_ext, t_load);
        for (circuit, s) in [("feed", f), ("rotation", r)] {
            let steps = s.accepted + s.rejected + s.newton_failures;
            assert!(
                steps <= 3200,
                "{label} {circuit}: {steps} steps for 3000 intervals of the max step, bound 3200 ({s:?})"
            );
        }
    }
}

#[test]
fn right_hand_side_evaluations_per_step_in_the_coupled_use() {
    for (label, f_ext, t_load) in [("free", 0.0, 0.0), ("drilling", 30.0e3, 400.0)] {
        let (f, r, _, _) = run(0.3, f_ext, t_load);
        eprintln!(
            "{label}: feed {f:?} ({:.2} evaluations per step), rotation {r:?} ({:.2} per step)",
            per_step(&f),
            per_step(&r)
        );
    }
}

#[test]
fn a_circuit_that_has_run_continues_a_cloned_state_like_a_fresh_one() {
    // the integrator carries no history between `advance` calls: the caller's state is the
    // whole truth, so a used circuit and a fresh one continue a cloned state to the same bits
    let (fin, rin) = paper_inputs(30.0e3, 400.0);
    let mut feed = FeedCircuit::new(FeedCircuitParams::default()).unwrap();
    let mut rot = RotationCircuit::new(RotationCircuitParams::default()).unwrap();
    let mut fs = feed.initial_state(0.0, 0.1);
    let mut rs = rot.initial_state(0.0);
    let mut t = 0.0;
    let mut k = 0usize;
    while t < 0.15 {
        k += 1;
        t = k as f64 * EXCHANGE_S;
        feed.advance(&mut fs, t, &fin).unwrap();
        rot.advance(&mut rs, t, &rin).unwrap();
    }
    let (mut fs2, mut rs2) = (fs.clone(), rs.clone());
    let mut feed2 = FeedCircuit::new(FeedCircuitParams::default()).unwrap();
    let mut rot2 = RotationCircuit::new(RotationCircuitParams::default()).unwrap();
    for j in 1..=200 {
        let te = (k + j) as f64 * EXCHANGE_S;
        feed.advance(&mut fs, te, &fin).unwrap();
        rot.advance(&mut rs, te, &rin).unwrap();
        feed2.advance(&mut fs2, te, &fin).unwrap();
        rot2.advance(&mut rs2, te, &rin).unwrap();
        assert_eq!(
            fs.y.map(f64::to_bits),
            fs2.y.map(f64::to_bits),
            "feed state after interval {j}: used and fresh circuit differ"
        );
        assert_eq!(
            rs.y.map(f64::to_bits),
            rs2.y.map(f64::to_bits),
            "rotation state after interval {j}: used and fresh circuit differ"
        );
    }
    assert_eq!(
        fs, fs2,
        "feed state (time, spool, next step) after 200 intervals"
    );
    assert_eq!(rs, rs2, "rotation state after 200 intervals");
}
