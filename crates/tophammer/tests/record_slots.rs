//! Log slots of the recorder: a group is sampled at the first step at or after each slot
//! t_k = k·T, whatever the step dt, without drift; and the layout rules refuse bad names.

use tophammer::record::Recorder;
use tophammer::SimError;

/// Runs a fixed-step loop t_n = n·dt up to `t_end` and records a group of period `period` with
/// one channel holding n. Returns (times, step indices) recorded.
fn run(period: f64, dt: f64, t_end: f64) -> (Vec<f64>, Vec<f64>) {
    let mut rec = Recorder::in_memory();
    let g = rec.add_group("g", period).unwrap();
    rec.add_channel(g, "step.n", "-").unwrap();
    let n_steps = (t_end / dt).floor() as u64;
    for n in 0..=n_steps {
        let t = n as f64 * dt;
        rec.record_if_due(g, t, &[n as f64]).unwrap();
    }
    (
        rec.time("g").unwrap().to_vec(),
        rec.column("g", "step.n").unwrap().to_vec(),
    )
}

/// For every recorded sample k: the step is the first one at or after k·T (to within the slot
/// tolerance ε = 1e-6·T + 4·eps·t), so k·T - ε <= t < k·T + dt.
fn check_slots(period: f64, dt: f64, times: &[f64]) {
    for (k, &t) in times.iter().enumerate() {
        let slot = k as f64 * period;
        let eps = 1e-6 * period + 4.0 * f64::EPSILON * t.abs();
        assert!(
            t >= slot - eps && t < slot + dt,
            "sample {k}: t = {t:e} s, expected in [{:e}, {:e}) (slot {slot:e} s, dt {dt:e} s, tolerance {eps:e} s)",
            slot - eps,
            slot + dt
        );
    }
}

#[test]
fn one_second_at_1_khz_with_dt_not_dividing_the_period_gives_one_sample_per_slot() {
    // dt = 0.3 ms does not divide T = 1 ms. Steps run to t = 3333·0.3 ms = 0.9999 s, so slots
    // k = 0..=999 are reached and slot 1000 (t = 1 s) is not: exactly 1000 samples.
    let (period, dt) = (1e-3, 3e-4);
    let (times, steps) = run(period, dt, 1.0);
    assert_eq!(
        times.len(),
        1000,
        "sample count: measured {}, expected 1000 (exact)",
        times.len()
    );
    check_slots(period, dt, &times);
    // The step taken for slot k is ceil(k·T/dt) exactly (integer arithmetic: k·10/3).
    for (k, &n) in steps.iter().enumerate() {
        let expected = (10 * k as u64).div_ceil(3) as f64;
        assert_eq!(
            n, expected,
            "step of slot {k}: measured {n}, expected {expected} (exact)"
        );
    }
}

#[test]
fn slots_landing_on_steps_are_taken_despite_rounding_of_the_clock() {
    // dt = 0.1 ms divides T = 1 ms in exact arithmetic, but n·dt rounds (e.g. 3·1e-4 is
    // 3.0000000000000003e-4 while k·T may round below). Every slot must take the step that
    // lands on it, never the next one: step n = 10·k, and 1001 samples for t in [0, 1] s.
    let (period, dt) = (1e-3, 1e-4);
    let (times, steps) = run(period, dt, 1.0 + 1e-12);
    assert_eq!(
        times.len(),
        1001,
        "sample count: measured {}, expected 1001 (exact)",
        times.len()
    );
    for (k, &n) in steps.iter().enumerate() {
        assert_eq!(
            n,
            10.0 * k as f64,
            "step of slot {k}: measured {n}, expected {} (exact)",
            10 * k
        );
    }
}

#[test]
fn no_drift_over_a_million_steps() {
    // 1e6 steps of 1 us against a 10 us period: the integer slot counter gives exactly one
    // sample per 10 steps over the whole run (1e5 + 1 samples including t = 0 and t = 1 s).
    let (period, dt) = (1e-5, 1e-6);
    let (times, steps) = run(period, dt, 1.0 + 1e-12);
    assert_eq!(
        times.len(),
        100_001,
        "sample count: measured {}, expected 100001 (exact)",
        times.len()
    );
    check_slots(period, dt, &times);
    assert!(
        steps.iter().enumerate().all(|(k, &n)| n == 10.0 * k as f64),
        "every slot k must be taken at step 10·k"
    );
}

#[test]
fn a_step_longer_than_the_period_records_once_and_skips_the_passed_slots() {
    // dt = 2.5 T: each step passes two or three slots; one row per step, none repeated.
    let (period, dt) = (1e-3, 2.5e-3);
    let (times, _) = run(period, dt, 0.1);
    let n_steps = (0.1 / dt).floor() as usize + 1;
    assert_eq!(
        times.len(),
        n_steps,
        "sample count: measured {}, expected one per step = {n_steps} (exact)",
        times.len()
    );
    assert!(
        times.windows(2).all(|w| w[1] > w[0]),
        "time column must be strictly increasing"
    );
}

#[test]
fn memory_backend_returns_columns_by_name() {
    let mut rec = Recorder::in_memory();
    let fast = rec.add_group("fast", 0.5).unwrap();
    let slow = rec.add_group("slow", 1.0).unwrap();
    let a = rec.add_channel(fast, "feed.p_a", "Pa").unwrap();
    let b = rec.add_channel(fast, "feed.v", "m/s").unwrap();
    rec.add_channel(slow, "rot.omega", "rad/s").unwrap();
    assert_eq!(
        (a.index, b.index),
        (0, 1),
        "channel indices follow add order"
    );
    assert_eq!(rec.channel_id("fast", "feed.v"), Some(b));
    for n in 0..=4 {
        let t = n as f64 * 0.5;
        rec.record_if_due(fast, t, &[1e5 * t, -t]).unwrap();
        rec.record_if_due(slow, t, &[2.0 * t]).unwrap();
    }
    assert_eq!(rec.time("fast").unwrap(), &[0.0, 0.5, 1.0, 1.5, 2.0]);
    assert_eq!(
        rec.column("fast", "feed.p_a").unwrap(),
        &[0.0, 5e4, 1e5, 1.5e5, 2e5]
    );
    assert_eq!(
        rec.column("fast", "feed.v").unwrap(),
        &[-0.0, -0.5, -1.0, -1.5, -2.0]
    );
    assert_eq!(rec.column("slow", "t").unwrap(), &[0.0, 1.0, 2.0]);
    assert_eq!(rec.column("slow", "rot.omega").unwrap(), &[0.0, 2.0, 4.0]);
    assert_eq!(rec.sample_count(slow), 3);
    assert!(rec.column("slow", "nope").is_none() && rec.column("nope", "t").is_none());
}

fn assert_refused<T: std::fmt::Debug>(r: Result<T, SimError>, needle: &str) {
    match r {
        Ok(v) => panic!("expected an error mentioning `{needle}`, got Ok({v:?})"),
        Err(e) => {
            let msg = e.to_string();
            assert!(
                msg.contains(needle),
                "error `{msg}` should mention `{needle}`"
            );
        }
    }
}

#[test]
fn bad_layouts_are_refused_with_a_message() {
    let mut rec = Recorder::in_memory();
    assert_refused(rec.add_group("g", 0.0), "must be > 0");
    assert_refused(rec.add_group("g", f64::NAN), "must be > 0");
    assert_refused(rec.add_group("has space", 1.0), "group name");
    let g = rec.add_group("g", 1.0).unwrap();
    assert_refused(rec.add_group("g", 1.0), "already defined");
    assert_refused(rec.add_channel(g, "t", "s"), "reserved");
    assert_refused(rec.add_channel(g, "a,b", "-"), "channel name");
    assert_refused(rec.add_channel(g, "end", "-"), "MATLAB keyword");
    assert_refused(rec.add_channel(g, "x", "m[m]"), "unit");
    assert_refused(rec.add_channel(g, "x", ""), "unit");
    rec.add_channel(g, "feed.x", "m").unwrap();
    assert_refused(rec.add_channel(g, "feed.x", "m"), "clashes");
    assert_refused(rec.add_channel(g, "feed_x", "m"), "MATLAB name `feed_x`");
    rec.record(g, 0.0, &[1.0]).unwrap();
    assert_refused(rec.add_channel(g, "late", "m"), "after recording started");
    assert_refused(rec.add_group("late", 1.0), "after recording started");
}

#[test]
fn non_finite_values_are_refused_and_not_written() {
    let mut rec = Recorder::in_memory();
    let g = rec.add_group("g", 1.0).unwrap();
    rec.add_channel(g, "a", "-").unwrap();
    rec.add_channel(g, "b", "-").unwrap();
    match rec.record(g, 2.0, &[1.0, f64::NAN]) {
        Err(SimError::NonFinite { quantity, t, .. }) => {
            assert_eq!(quantity, "b", "the bad channel is named");
            assert_eq!(t, 2.0, "the time is given");
        }
        other => panic!("expected NonFinite, got {other:?}"),
    }
    assert!(matches!(
        rec.record(g, f64::INFINITY, &[1.0, 1.0]),
        Err(SimError::NonFinite { .. })
    ));
    assert_eq!(rec.sample_count(g), 0, "nothing written");
    assert!(rec.due(g, 0.0), "slot 0 still due");
}
