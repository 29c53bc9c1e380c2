//! The FMU's C API driven in-process as a master drives it: its outputs against `tophammer
//! run`'s recording of the same scenario, refused steps, saved and restored states (also
//! serialised), two instances side by side, reset, parameters, and errors that are returned
//! with a message instead of crashing the host.

#![allow(unsafe_code)]

mod fmu_support;

use fmu_support::*;
use tophammer::record::Recorder;
use tophammer_fmu::ffi::{fmi3GetFloat64, fmi3Reset};

/// The paper's exchange interval H \[s\].
const H: f64 = 1e-4;
/// The communication step of the tests: 10 H \[s\].
const STEP: f64 = 10.0 * H;

/// `got` equals `want` within `tol`, or the assertion names the quantity.
fn assert_close(what: &str, got: f64, want: f64, tol: f64) {
    assert!(
        (got - want).abs() <= tol,
        "{what}: measured {got:e}, expected {want:e}, tolerance {tol:e}"
    );
}

/// The FMU's outputs at each communication point are what `tophammer run` records at that
/// instant with the same commands (the paper's constant ones): the same arithmetic on the same
/// state, so equal to rounding. The hydraulic and rock channels are compared bit for bit; the
/// gauges within 1e-12 of their scale, as the recording evaluates them with the string's
/// batched output kernel and the FMU one row at a time (summation order).
#[test]
fn outputs_equal_the_recorded_run_at_every_communication_point() {
    let sc = lean_paper(&[
        "drilling.duration_s=0.03",
        "drilling.drill_period_s=1e-3",
        "drilling.strain_period_s=1e-3",
    ]);
    let mut rec = Recorder::in_memory();
    let (sum, _) = sc.run(&mut rec, None, None, |_| {}).expect("the run");
    assert!(sum.blows >= 1, "the span holds a blow: {} blows", sum.blows);
    let m = Master::started(&sc, "run-equal");
    let times = rec.time("drill").expect("drill group").to_vec();
    let exact = [
        ("depth_m", "depth"),
        ("feed_position_m", "feed.x"),
        ("feed_velocity_m_per_s", "feed.v"),
        ("feed_pressure_a_pa", "feed.p_a"),
        ("feed_pressure_b_pa", "feed.p_b"),
        ("feed_pump_pressure_pa", "feed.p_s"),
        ("rotation_pump_pressure_pa", "rotation.p_s"),
        ("feed_flow_a_m3_per_s", "feed.q_a"),
        ("rotation_pressure_a_pa", "rotation.p_a"),
        ("rotation_pressure_b_pa", "rotation.p_b"),
        ("rotation_speed_rad_per_s", "rotation.speed"),
        ("rotation_torque_n_m", "rotation.torque"),
        ("rock_k_axial_n_per_m", "rock.k_axial"),
        ("rock_d_axial_n_s_per_m", "rock.d_axial"),
        ("wave_incident_energy_j", "wave.incident_energy"),
        ("wave_reflected_fraction", "wave.reflected_fraction"),
        ("wave_tension_fraction", "wave.tension_fraction"),
    ];
    let gauges = [
        ("gauge_0_strain", "string.gauge_0.strain"),
        ("gauge_0_stress_pa", "string.gauge_0.stress"),
    ];
    let strain_t = rec.time("strain").expect("strain group").to_vec();
    for (k, &t) in times.iter().enumerate() {
        if k > 0 {
            assert_eq!(
                m.step(times[k - 1], STEP),
                OK,
                "step to {t}: {:?}",
                m.messages()
            );
        }
        assert_close("time [s]", m.time(), t, 0.0);
        for (out, chan) in exact {
            let want = rec.column("drill", chan).expect(chan)[k];
            assert_close(&format!("{out} at t = {t} s"), m.get(out), want, 0.0);
        }
        if k > 0 {
            // the mean over the last step: the depths' difference over it, to rounding of one
            // subtraction and division (1e-12 m/s, 1e-9 of a rate of 1 mm/s)
            let d = rec.column("drill", "depth").unwrap();
            let rate = (d[k] - d[k - 1]) / (t - times[k - 1]);
            assert_close(
                "penetration rate [m/s]",
                m.get("penetration_rate_m_per_s"),
                rate,
                1e-12,
            );
        }
        let blows = rec.column("drill", "percussion.blows").unwrap()[k];
        assert_close("blows [-]", m.get_u64("blows") as f64, blows, 0.0);
        let j = strain_t
            .iter()
            .position(|&ts| ts == t)
            .expect("strain row at t");
        for (out, chan) in gauges {
            let col = rec.column("strain", chan).expect(chan);
            let scale = col.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            assert_close(
                &format!("{out} at t = {t} s"),
                m.get(out),
                col[j],
                1e-12 * scale,
            );
        }
    }
    assert!(m.messages().is_empty(), "no message: {:?}", m.messages());
}

/// A communication step that is not a whole number of exchange intervals, or that does not
/// start where the drill is, is refused with fmi3Error and a logged reason; the instance
/// stays usable.
#[test]
fn a_step_that_is_not_a_whole_number_of_exchange_intervals_is_refused_with_a_message() {
    let sc = lean_paper(&[]);
    let m = Master::started(&sc, "refused-step");
    assert_eq!(m.step(0.0, 1.5 * H), ERROR);
    let msg = m.last_message();
    assert!(
        msg.contains("whole number of exchange intervals") && msg.contains("0.00015"),
        "the message names the step and the rule: {msg}"
    );
    assert_eq!(m.step(0.5, H), ERROR);
    let msg = m.last_message();
    assert!(msg.contains("currentCommunicationPoint = 0.5"), "{msg}");
    m.log.borrow_mut().clear();
    assert_eq!(m.step(0.0, 2.0 * H), OK, "{:?}", m.messages());
    assert_close("time after 2 H [s]", m.time(), 2.0 * H, 1e-15);
}

/// Saved, stepped, restored and stepped again gives the same outputs bit for bit, also
/// through a serialised state; the inputs set after saving are part of what is repeated.
#[test]
fn a_restored_state_repeats_the_same_outputs_bit_for_bit() {
    let sc = lean_paper(&[]);
    let m = Master::started(&sc, "restore");
    for k in 0..3 {
        assert_eq!(m.step(k as f64 * STEP, STEP), OK, "{:?}", m.messages());
    }
    let s = m.save();
    let bytes = m.serialize(s);
    let t0 = m.time();
    let run = |m: &Master| {
        assert_eq!(m.set("feed_valve", 0.6), OK);
        for k in 0..4 {
            assert_eq!(m.step(t0 + k as f64 * STEP, STEP), OK, "{:?}", m.messages());
        }
        m.outputs()
    };
    let first = run(&m);
    m.restore(s);
    assert_eq!(
        m.get("feed_valve"),
        1.0,
        "the input as it was saved (the paper's)"
    );
    assert_close("time restored [s]", m.time(), t0, 0.0);
    let again = run(&m);
    assert_eq!(first, again, "outputs after a restore");
    let (r, s2) = m.deserialize(&bytes);
    assert_eq!(r, OK, "{:?}", m.messages());
    m.restore(s2);
    let from_bytes = run(&m);
    assert_eq!(first, from_bytes, "outputs after a serialised restore");
    m.free_state(s);
    m.free_state(s2);
    let (r, _) = m.deserialize(b"{\"format\":\"other\"}\nxx");
    assert_eq!(r, ERROR, "foreign bytes are refused");
}

/// Two instances stepped in turn, with different inputs, each give what it gives alone.
#[test]
fn two_instances_in_one_process_do_not_interfere() {
    let sc = lean_paper(&[]);
    let (a, b) = (
        Master::started(&sc, "pair-a"),
        Master::started(&sc, "pair-b"),
    );
    assert_eq!(b.set("feed_supply_pressure_pa", 120e5), OK);
    for k in 0..4 {
        let t = k as f64 * STEP;
        assert_eq!(a.step(t, STEP), OK, "{:?}", a.messages());
        assert_eq!(b.step(t, STEP), OK, "{:?}", b.messages());
    }
    let lone = Master::started(&sc, "pair-lone");
    for k in 0..4 {
        assert_eq!(lone.step(k as f64 * STEP, STEP), OK);
    }
    assert_eq!(
        a.outputs(),
        lone.outputs(),
        "instance a against a lone instance"
    );
    assert_ne!(
        a.get("feed_pump_pressure_pa"),
        b.get("feed_pump_pressure_pa"),
        "b has its own inputs"
    );
}

/// fmi3Reset returns to the start values: time 0, inputs at their start, and after
/// initialization the outputs of a fresh instance.
#[test]
fn reset_returns_to_the_start_values_and_time() {
    let sc = lean_paper(&[]);
    let m = Master::started(&sc, "reset");
    let start = m.outputs();
    assert_eq!(m.set("rotation_valve", 0.3), OK);
    assert_eq!(m.step(0.0, STEP), OK);
    assert_ne!(m.outputs(), start, "the step changed the outputs");
    assert_eq!(unsafe { fmi3Reset(m.inst) }, OK);
    assert_eq!(m.get("rotation_valve"), 0.8, "input back to its start");
    m.init();
    assert_close("time after reset [s]", m.time(), 0.0, 0.0);
    assert_eq!(m.outputs(), start, "outputs after reset and initialization");
}

/// A fixed parameter set before initialization shapes the drill (the initial depth is the
/// depth output at t = 0); after initialization it is refused with a message; a tunable rock
/// parameter takes effect at the next step (the boundary stiffness in force is the new one).
#[test]
fn parameters_fixed_before_initialization_and_tunable_between_steps() {
    let sc = lean_paper(&[]);
    let m = Master::instantiate(&sc, "params");
    assert_eq!(
        m.set("drilling.initial_depth_m", 0.5),
        OK,
        "{:?}",
        m.messages()
    );
    m.init();
    assert_close("depth at t = 0 [m]", m.get("depth_m"), 0.5, 0.0);
    assert_eq!(m.set("drill_string.rod.length_m", 3.0), ERROR);
    let msg = m.last_message();
    assert!(msg.contains("fixed parameter"), "{msg}");
    let k = "rock_profile.layer_0.k_axial_n_per_m";
    assert_close("layer 0 k start [N/m]", m.get(k), 300e6, 0.0);
    assert_eq!(m.set(k, 450e6), OK, "{:?}", m.messages());
    assert_eq!(m.step(0.0, STEP), OK, "{:?}", m.messages());
    // one layer over the whole hole and no multiplier on k: the layer's value itself
    assert_close(
        "k in force after the change [N/m]",
        m.get("rock_k_axial_n_per_m"),
        450e6,
        0.0,
    );
}

/// Wrong calls return fmi3Error with a message: an unknown value reference, a non-finite
/// input, an output set by the master, a null values pointer; a wrong token gives no
/// instance and a logged reason.
#[test]
fn errors_are_returned_with_a_message_not_crashes() {
    let sc = lean_paper(&[]);
    let m = Master::started(&sc, "errors");
    let mut x = [0.0];
    assert_eq!(
        unsafe { fmi3GetFloat64(m.inst, [9999u32].as_ptr(), 1, x.as_mut_ptr(), 1) },
        ERROR
    );
    assert_eq!(m.set("feed_valve", f64::NAN), ERROR);
    assert_eq!(m.set("depth_m", 1.0), ERROR);
    assert_eq!(
        unsafe { fmi3GetFloat64(m.inst, [1u32].as_ptr(), 1, std::ptr::null_mut(), 1) },
        ERROR
    );
    let text = m.messages().join("\n");
    for want in [
        "value reference 9999",
        "feed_valve",
        "depth_m",
        "null pointer",
    ] {
        assert!(text.contains(want), "the log names `{want}`: {text}");
    }
    let (dir, _) = resources(&sc, "errors-token");
    let bad = Master::instantiate_with(&dir, "{not-the-token}", "bad-token", m.vars.clone());
    assert!(bad.inst.is_null(), "a wrong token gives no instance");
    assert!(
        bad.messages()
            .iter()
            .any(|l| l.contains("instantiation token")),
        "{:?}",
        bad.messages()
    );
}

/// A master that closes the loop with the library's own anti-jamming controller (the feed
/// backed off when the rotation pressure rises), reading the FMU's outputs at its 1 ms
/// samples and setting the feed supply it commands, drills as `tophammer run` does with that
/// controller built in: ideal sensors read the true values at the sample instants, which are
/// the FMU's outputs there, and both hold the command until the next sample. Equal bit for
/// bit; and the back-off happened (the command fell below its top).
#[test]
fn closed_loop_master_with_the_anti_jamming_controller_equals_the_built_in_run() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/anti_jamming.toml");
    // the hard band at 15 mm entered from 13 mm
    let set = [
        "drilling.initial_depth_m=0.013",
        "drilling.duration_s=0.12",
        "drilling.drill_period_s=1e-3",
    ]
    .map(String::from);
    let sc = tophammer::scenario::Scenario::load(&path, &set).expect("anti-jamming scenario");
    let mut rec = Recorder::in_memory();
    sc.run(&mut rec, None, None, |_| {})
        .expect("the built-in run");
    let period = sc.controller.sample_period_s;
    let mut ctrl = sc.controller().expect("controller").expect("anti-jamming");
    let m = Master::started(&sc, "closed-loop");
    let times = rec.time("drill").unwrap().to_vec();
    let mut lowest = f64::INFINITY;
    for (k, &t) in times.iter().enumerate() {
        if k > 0 {
            assert_eq!(m.step(times[k - 1], period), OK, "{:?}", m.messages());
        }
        for (out, chan) in [
            ("rotation_pressure_a_pa", "rotation.p_a"),
            ("feed_pressure_a_pa", "feed.p_a"),
            ("depth_m", "depth"),
        ] {
            let want = rec.column("drill", chan).unwrap()[k];
            assert_close(&format!("{out} at t = {t} s"), m.get(out), want, 0.0);
        }
        let y = tophammer::control::Measurements {
            t,
            feed_pressure_a_pa: m.get("feed_pressure_a_pa"),
            rotation_pressure_a_pa: m.get("rotation_pressure_a_pa"),
            ..Default::default()
        };
        let u = ctrl
            .update(t, &y)
            .feed_supply_pressure_pa
            .expect("a feed supply");
        lowest = lowest.min(u);
        assert_eq!(m.set("feed_supply_pressure_pa", u), OK);
    }
    let top = sc.controller.anti_jamming.feed_pid.output_max;
    assert!(
        lowest < top - 10e5,
        "the feed backed off: lowest command {lowest:e} Pa, top {top:e} Pa"
    );
}
