//! The circuits at their operating limits (issue 22): start-up without wind-up, an assisting
//! load that cavitates a chamber, overloads held by the port reliefs, and no pressure below
//! the vapour pressure anywhere.

#[path = "hydraulics_support.rs"]
mod support;

use support::{assert_close, bisect};
use tophammer::hydraulics::*;
use tophammer::units::BAR;

/// Extremes of a run: `(min, max)` of each pressure state `[p_S, p_C, p_LS, p_A, p_B]`, and
/// the speed (state 7: the cylinder's m/s or the motor's rad/s) where `p_A` peaked.
#[derive(Debug, Clone, Copy)]
struct Extremes {
    min: [f64; 5],
    max: [f64; 5],
    speed_at_peak_a: f64,
}

impl Extremes {
    fn new() -> Self {
        Self {
            min: [f64::INFINITY; 5],
            max: [f64::NEG_INFINITY; 5],
            speed_at_peak_a: 0.0,
        }
    }

    fn add(&mut self, y: &[f64]) {
        if y[4] > self.max[3] {
            self.speed_at_peak_a = y[7];
        }
        for (k, i) in [0, 2, 3, 4, 5].into_iter().enumerate() {
            self.min[k] = self.min[k].min(y[i]);
            self.max[k] = self.max[k].max(y[i]);
        }
    }
}

/// Exchange and sampling interval \[s\]: fine enough to catch a pressure peak of the load
/// steps (the piston-on-oil-column mode near 100 Hz).
const DT: f64 = 2e-4;

const NAMES: [&str; 5] = ["p_S", "p_C", "p_LS", "p_A", "p_B"];

/// Advances `state` in intervals `DT` over `schedule` (`(t_end, inputs)` pieces) with
/// `advance`; returns the pressures' extremes after `t_watch`. `ty` gives a state's time and
/// vector.
fn run_schedule<S, I>(
    state: &mut S,
    schedule: &[(f64, I)],
    t_watch: f64,
    mut advance: impl FnMut(&mut S, f64, &I),
    ty: impl Fn(&S) -> (f64, &[f64]),
) -> Extremes {
    let mut ext = Extremes::new();
    for (t_end, inp) in schedule {
        while ty(state).0 < t_end - 1e-12 {
            let te = (ty(state).0 + DT).min(*t_end);
            advance(state, te, inp);
            let (t, y) = ty(state);
            if t >= t_watch {
                ext.add(y);
            }
        }
    }
    ext
}

/// The feed circuit from rest at `x0` over `schedule` (see [`run_schedule`]).
fn run_feed(
    p: FeedCircuitParams,
    x0: f64,
    schedule: &[(f64, FeedInputs)],
    t_watch: f64,
) -> (FeedCircuit, FeedState, Extremes) {
    let mut c = FeedCircuit::new(p).unwrap();
    let mut s = c.initial_state(0.0, x0);
    let ext = run_schedule(
        &mut s,
        schedule,
        t_watch,
        |s, te, inp| c.advance(s, te, inp).unwrap(),
        |s| (s.t, &s.y[..]),
    );
    (c, s, ext)
}

/// The rotation circuit from rest over `schedule` (see [`run_schedule`]).
fn run_rotation(
    p: RotationCircuitParams,
    schedule: &[(f64, RotationInputs)],
    t_watch: f64,
) -> (RotationCircuit, RotationState, Extremes) {
    let mut c = RotationCircuit::new(p).unwrap();
    let mut s = c.initial_state(0.0);
    let ext = run_schedule(
        &mut s,
        schedule,
        t_watch,
        |s, te, inp| c.advance(s, te, inp).unwrap(),
        |s| (s.t, &s.y[..]),
    );
    (c, s, ext)
}

fn feed(cmd: f64, p_rs: f64, f: f64) -> FeedInputs {
    FeedInputs {
        valve_command: cmd,
        requested_supply_pressure_pa: p_rs,
        external_force_n: f,
    }
}

fn rotation(cmd: f64, p_rs: f64, torque: f64) -> RotationInputs {
    RotationInputs {
        valve_command: cmd,
        requested_supply_pressure_pa: p_rs,
        load_torque_nm: torque,
    }
}

/// Eq. (2) with a lag but no anti-windup: the pump's own parameters with `T_t = 0`.
fn without_anti_windup(mut pump: pump::PumpParams) -> pump::PumpParams {
    pump.anti_windup_time_constant_s = 0.0;
    pump
}

#[test]
fn start_up_supply_pressure_peaks_within_five_percent_of_the_command() {
    // from tank pressure, valve closed and valve half open (the circuits scenario's commands)
    for (p_rs_bar, cmd) in [(160.0, 0.0), (160.0, 0.5), (200.0, 0.0)] {
        let p_rs = p_rs_bar * BAR;
        let sched = [(0.4, feed(cmd, p_rs, 0.0))];
        let (_, s, ext) = run_feed(FeedCircuitParams::default(), 0.5, &sched, 0.0);
        // the 5 %: the lead-lag's own overshoot is what remains
        let peak = ext.max[0];
        assert!(
            peak <= 1.05 * p_rs,
            "feed p_S peak at start-up, command {p_rs_bar} bar, valve {cmd}: measured {:.2} bar, \
             bound 1.05 x command = {:.2} bar",
            peak / BAR,
            1.05 * p_rs / BAR
        );
        // and it settles at the command less the droop ε/K_P ≤ 1/K_P = 10 bar
        assert!(
            s.y[0] <= p_rs && s.y[0] >= p_rs - 10.0 * BAR,
            "feed p_S settled, command {p_rs_bar} bar: measured {:.2} bar, expected in \
             [command − 10 bar, command]",
            s.y[0] / BAR
        );
        // the same start-up as eq. (2) without anti-windup overshoots: the bound discriminates
        let mut p = FeedCircuitParams::default();
        p.pump = without_anti_windup(p.pump);
        let (_, _, wound) = run_feed(p, 0.5, &sched, 0.0);
        assert!(
            wound.max[0] > 1.1 * p_rs,
            "feed p_S peak without anti-windup, command {p_rs_bar} bar: measured {:.2} bar, \
             expected above 1.1 x command (the wind-up of the issue)",
            wound.max[0] / BAR
        );
    }
    let p_rs = 190.0 * BAR;
    let sched = [(0.4, rotation(0.6, p_rs, 0.0))];
    let (_, _, ext) = run_rotation(RotationCircuitParams::default(), &sched, 0.0);
    assert!(
        ext.max[0] <= 1.05 * p_rs,
        "rotation p_S peak at start-up, command 190 bar: measured {:.2} bar, bound {:.2} bar",
        ext.max[0] / BAR,
        1.05 * p_rs / BAR
    );
}

#[test]
fn assisting_load_cavitates_chamber_a_and_runs_at_the_meter_out_speed() {
    // the case: valve open, a 20 kN load pulling the cylinder out
    let p = FeedCircuitParams::default();
    let f_ext = -20.0e3;
    let sched = [(0.6, feed(1.0, 160.0 * BAR, f_ext))];
    let (c, s, ext) = run_feed(p.clone(), 0.3, &sched, 0.0);
    let floor = c.model.chambers.fluid.floor_gauge_pa();
    let cyl = &c.model.cylinder;
    let (p_a, v) = (s.y[4], s.y[7]);
    // chamber A holds a cavity: its pressure is within 0.05 bar of the vapour pressure (the air
    // of 0.5 L of oil spread over the grown cavity keeps it a few hundred Pa above)
    assert_close("p_A in the cavity [Pa]", p_a, floor, 0.05 * BAR, 0.0);
    // the speed is the meter-out's: A_B v = C_BT sqrt(p_B) with p_B from the force balance
    // p_A A_A − p_B A_B − F_f(v) − F_ext = 0 (steady sliding, eq. 13), the valve's B→T path
    // fully open (eq. 7, turbulent: p_B ≫ p_TR)
    let o = &p.valve.b_to_t.orifice;
    let c_bt = o.nominal_flow_m3_per_s / o.nominal_pressure_drop_pa.sqrt();
    let (a_a, a_b) = (cyl.area_a(), cyl.area_b());
    let residual = |v: f64| {
        let p_b = (p_a * a_a - cyl.friction.steady_state(v) - f_ext) / a_b;
        c_bt * p_b.max(0.0).sqrt() - a_b * v
    };
    let v_expected = bisect(0.1, 3.0, 1e-9, residual);
    // 2e-3 relative: the remainder of the oil-column transient after 0.3 s and the p_B rate
    // term B/V_B dV_B/dt of the shrinking chamber (|v| A_B p_B / B ~ 1e-6 relative)
    assert_close("runaway speed [m/s]", v, v_expected, 0.0, 2e-3);
    for k in 0..5 {
        assert!(
            ext.min[k] > floor,
            "{}: minimum {:.6e} Pa gauge below the vapour pressure's {:.6e} Pa",
            NAMES[k],
            ext.min[k],
            floor
        );
    }
}

#[test]
fn no_pressure_falls_below_the_vapour_pressure_under_load_steps() {
    // the 80 kN step on the open feed and 1200 N m step on the rotation, and the
    // retraction of the feed stopped by the valve closing (a decelerating load on chamber B)
    let p = FeedCircuitParams::default();
    let cases = [
        vec![
            (0.3, feed(1.0, 160.0 * BAR, 0.0)),
            (0.6, feed(1.0, 160.0 * BAR, 80.0e3)),
        ],
        vec![
            (0.3, feed(-1.0, 160.0 * BAR, 0.0)),
            (0.5, feed(0.0, 160.0 * BAR, 0.0)),
        ],
    ];
    let floor = tophammer::hydraulics::fluid::Fluid::new(p.fluid.clone())
        .unwrap()
        .floor_gauge_pa();
    let check = |what: &str, ext: &Extremes| {
        for k in 0..5 {
            assert!(
                ext.min[k] > floor,
                "{what}: {} minimum {:.6e} Pa gauge below the vapour pressure's {:.6e} Pa",
                NAMES[k],
                ext.min[k],
                floor
            );
        }
    };
    for (i, sched) in cases.iter().enumerate() {
        let (_, _, ext) = run_feed(p.clone(), 1.0, sched, 0.0);
        check(&format!("feed case {i}"), &ext);
    }
    let sched = [
        (0.3, rotation(0.6, 190.0 * BAR, 0.0)),
        (0.6, rotation(0.6, 190.0 * BAR, 1200.0)),
    ];
    let (_, _, ext) = run_rotation(RotationCircuitParams::default(), &sched, 0.0);
    check("rotation torque step", &ext);
}

/// The pressure \[Pa\] at which the port relief passes `q` \[m^3/s\] to tank at 0 Pa: the
/// inverse of its characteristic (opening lookup, eq. 5), by bisection.
fn relief_pressure_for(relief: &pressure_valve::PressureValve, q: f64) -> f64 {
    bisect(0.0, 2000.0 * BAR, 1.0, |p| relief.flow(p, 0.0) - q)
}

#[test]
fn port_reliefs_hold_overloads_at_their_setting_plus_override() {
    let params = FeedCircuitParams::default().valve.port_relief;
    let relief = pressure_valve::PressureValve::new(params.clone()).unwrap();
    let p_i = params.opening_pressure_pa;
    // the 80 kN load step on the open feed at x = 1 m: the piston, thrown back, is
    // stopped by the oil in A; at the pressure peak ṗ_A = 0, so the relief passes what the
    // retracting piston displaces, A_A |v|, less the LS tap's few L/min: the peak is at most
    // the relief's pressure at that flow (its setting plus its override)
    let sched = [
        (0.3, feed(1.0, 160.0 * BAR, 0.0)),
        (0.6, feed(1.0, 160.0 * BAR, 80.0e3)),
    ];
    let (c, _, ext) = run_feed(FeedCircuitParams::default(), 1.0, &sched, 0.0);
    let a_a = c.model.cylinder.area_a();
    let bound = relief_pressure_for(&relief, a_a * (-ext.speed_at_peak_a).max(0.0));
    // 1 %: the speed changes by about 0.3 % within a sampling interval at the peak
    assert!(
        ext.max[3] <= 1.01 * bound && ext.max[3] > p_i,
        "feed p_A peak after an 80 kN step: measured {:.1} bar, expected in (p_i = {:.1}, \
         1.01 x the relief's pressure at A_A |v| = {:.1} bar]",
        ext.max[3] / BAR,
        p_i / BAR,
        bound / BAR
    );
    // without port reliefs the same step overshoots them (the 380 bar)
    let mut p = FeedCircuitParams::default();
    p.valve.port_relief.opening_pressure_pa = 1e4 * BAR;
    p.valve.port_relief.full_opening_pressure_pa = 1.1e4 * BAR;
    let (_, _, free) = run_feed(p, 1.0, &sched, 0.0);
    assert!(
        free.max[3] > 1.1 * bound,
        "feed p_A peak without port reliefs: measured {:.1} bar, expected above 1.1 x {:.1} bar",
        free.max[3] / BAR,
        bound / BAR
    );
    // an overload beyond the setting: 120 kN needs 312 bar in A; the cylinder is pushed back
    // at the speed at which the relief (and the LS tap) pass A_A |v| at the pressure that
    // balances the force: p_A A_A = F_ext + F_f(v) + p_B A_B (steady, v < 0)
    let f_ext = 120.0e3;
    let sched = [
        (0.3, feed(1.0, 160.0 * BAR, 0.0)),
        (0.8, feed(1.0, 160.0 * BAR, f_ext)),
    ];
    let (c, s, held) = run_feed(FeedCircuitParams::default(), 1.0, &sched, 0.6);
    let cyl = &c.model.cylinder;
    let (p_b, p_ls) = (s.y[5], s.y[3]);
    let ls = orifice::Orifice::new(c.params.load_sense.orifice.clone()).unwrap();
    let p_a_of = |v: f64| (f_ext + cyl.friction.steady_state(v) + p_b * cyl.area_b()) / a_a;
    let v_expected = bisect(-3.0, -1e-3, 1e-9, |v| {
        let p_a = p_a_of(v);
        relief.flow(p_a, 0.0) + ls.flow(p_a - p_ls, 1.0) + a_a * v
    });
    // 1e-3: the p_A rate term V_A/B ṗ_A of the slowly changing chamber after 0.5 s
    assert_close(
        "push-back speed under 120 kN [m/s]",
        s.y[7],
        v_expected,
        0.0,
        1e-3,
    );
    // p_A on the relief's characteristic beyond its full opening (its setting plus override);
    // 1e-3 (0.3 bar, 120 N on the piston): the piston's remaining m v̇ after 0.5 s
    assert_close(
        "p_A under 120 kN [Pa], vs the force balance at the push-back speed",
        s.y[4],
        p_a_of(v_expected),
        0.0,
        1e-3,
    );
    assert!(
        held.min[3] >= p_i,
        "feed p_A under a 120 kN overload after 0.3 s: minimum {:.2} bar, expected at least \
         the relief's cracking pressure {:.1} bar",
        held.min[3] / BAR,
        p_i / BAR
    );
    // the 1200 N m torque step on the rotation: the reversed motor displaces
    // V_M |n_M| into line A
    let sched = [
        (0.3, rotation(0.6, 190.0 * BAR, 0.0)),
        (0.6, rotation(0.6, 190.0 * BAR, 1200.0)),
    ];
    let rp = RotationCircuitParams::default();
    let v_m = rp.motor.displacement_m3_per_rad;
    let (_, _, ext) = run_rotation(rp, &sched, 0.0);
    let bound = relief_pressure_for(&relief, v_m * (-ext.speed_at_peak_a).max(0.0));
    assert!(
        ext.max[3] <= 1.01 * bound.max(p_i),
        "rotation p_A peak after a 1200 N m step: measured {:.1} bar, bound {:.1} bar",
        ext.max[3] / BAR,
        bound.max(p_i) / BAR
    );
}
