//! Work of the TR-BDF2 integrator on the circuits: steps and right-hand-side evaluations per
//! step in the coupled drill's use (0.1 ms exchange intervals, the paper scenario's commands),
//! the analytic Jacobian against the forward-difference one in the integrator, and the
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
        // with the analytic Jacobians: f at the start and 1.5 Newton iterations per stage, the
        // stage derivatives from the stage equations (measured 4.1-4.3 feed, 3.9-4.0
        // rotation); with the forward-difference Jacobian (n = 9 and 8 more), f evaluated at
        // each converged stage and the trapezoid's predictor a step took 16.0 and 14.4
        for (circuit, s) in [("feed", f), ("rotation", r)] {
            let steps = s.accepted + s.rejected + s.newton_failures;
            assert_eq!(
                s.analytic_jacobians, steps,
                "{label} {circuit}: one analytic Jacobian per step tried"
            );
            assert!(
                per_step(&s) <= 5.0,
                "{label} {circuit}: {:.2} right-hand-side evaluations per step, bound 5",
                per_step(&s)
            );
        }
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

/// The feed model with the spool held, with or without its analytic Jacobian.
struct HeldSpoolFeed<'a> {
    model: &'a circuits::FeedModel,
    s: f64,
    inp: FeedInputs,
    analytic: bool,
}

impl integrator::OdeSystem for HeldSpoolFeed<'_> {
    fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
        self.model.eval(y, self.s, &self.inp, dy);
    }
    fn jacobian(&self, _t: f64, y: &[f64], jac: &mut [f64]) -> bool {
        if self.analytic {
            self.model.jacobian(y, self.s, &self.inp, jac);
        }
        self.analytic
    }
}

#[test]
fn analytic_and_forward_difference_jacobians_give_the_same_trajectory_within_tolerance() {
    // the Newton matrix changes only how fast Newton converges, not what it converges to: the
    // two runs may differ by the Newton tolerance (0.02 of the error weights per stage), and
    // by more if that changes an accept/reject decision
    let c = FeedCircuit::new(FeedCircuitParams::default()).unwrap();
    let (fin, _) = paper_inputs(30.0e3, 0.0);
    let typical = [1e7, 1e6, 1e7, 1e7, 1e7, 1e7, 1.0, 0.1, 1e-4];
    let run = |analytic: bool| {
        let sys = HeldSpoolFeed {
            model: &c.model,
            s: 1.0,
            inp: fin,
            analytic,
        };
        let mut solver =
            integrator::TrBdf2::new(&typical, integrator::SolverParams::default(), "feed").unwrap();
        let mut y = c.initial_state(0.0, 0.1).y;
        let (mut t, mut h) = (0.0, 1e-6);
        let mut rows = Vec::new();
        for k in 1..=2000 {
            solver
                .integrate(&sys, &mut t, &mut y, &mut h, k as f64 * EXCHANGE_S)
                .unwrap();
            rows.push(y);
        }
        (rows, solver.stats)
    };
    let (a, sa) = run(true);
    let (f, sf) = run(false);
    eprintln!("analytic {sa:?}\nforward differences {sf:?}");
    assert_eq!(
        sa.analytic_jacobians,
        sa.accepted + sa.rejected + sa.newton_failures
    );
    assert_eq!(sf.analytic_jacobians, 0);
    let mut worst = [0.0f64; 9];
    for (ra, rf) in a.iter().zip(&f) {
        for j in 0..9 {
            worst[j] = worst[j].max((ra[j] - rf[j]).abs() / typical[j]);
        }
    }
    eprintln!("largest difference / typical magnitude per state: {worst:?}");
    for (j, w) in worst.iter().enumerate() {
        // measured 1.6e-12 (the same 2123 steps; Newton converges to within rounding of the
        // same point with either matrix); 1e-9 of the typical magnitude (0.01 Pa out of 10 MPa)
        // is 100 times below the integrator's own global error (1e-7 to 1e-5 of it)
        assert!(
            *w <= 1e-9,
            "state {j}: analytic and forward-difference runs differ by {w:e} of the typical magnitude, bound 1e-9"
        );
    }
}
