//! The controller's sample period, the commands' hold, the sensor delay and the noise seed are
//! honoured (each test fails if its setting were ignored), and no controller means the
//! open-loop run bit for bit.

#[path = "control_support.rs"]
mod support;

use support::drill;
use tophammer::control::{
    Commands, Controller, ControllerConfig, Measurements, OpenLoop, SensorParams,
};
use tophammer::record::Recorder;
use tophammer::scenario::Scenario;
use tophammer::signal::Signal;
use tophammer::simulator::{DrillSummary, DRILL_GROUP, STRAIN_GROUP};

fn paper(duration_s: f64) -> Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper.toml");
    let mut sc = Scenario::load(&path, &[]).unwrap();
    sc.drilling.duration_s = duration_s;
    sc.drilling.strain_period_s = 1e-5;
    sc
}

fn run_with(
    sc: &Scenario,
    c: &mut dyn Controller,
    sensors: &SensorParams,
) -> (DrillSummary, Recorder) {
    let d = drill(sc).with_sensors(sensors.clone()).unwrap();
    let mut st = d.initial_state().unwrap();
    let mut rec = Recorder::in_memory();
    let s = d
        .run_with_controller(&mut st, &sc.drilling, &mut rec, None, |_| {}, c)
        .unwrap();
    (s, rec)
}

/// Sets nothing; logs what it reads.
struct Logger {
    period: f64,
    log: Vec<(f64, Measurements)>,
}

impl Controller for Logger {
    fn update(&mut self, t: f64, m: &Measurements) -> Commands {
        self.log.push((t, *m));
        Commands::default()
    }
    fn sample_period(&self) -> f64 {
        self.period
    }
}

fn logger(period: f64) -> Logger {
    Logger {
        period,
        log: Vec::with_capacity(10_000),
    }
}

fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

#[test]
fn without_a_controller_and_with_open_loop_at_the_exchange_period_the_run_is_the_same() {
    // The default [controller] (kind none) must leave the run bit for bit as without it; the
    // open-loop controller sampling every exchange interval reads each schedule at the same
    // instants the drill does, so it must give the same bits too.
    let sc = paper(0.03);
    let d = drill(&sc);
    let mut st = d.initial_state().unwrap();
    let mut r0 = Recorder::in_memory();
    let s0 = d.run(&mut st, &sc.drilling, &mut r0, None, |_| {}).unwrap();
    assert_eq!(sc.controller, ControllerConfig::default());
    let mut r1 = Recorder::in_memory();
    let (s1, _) = sc.run(&mut r1, None, None, |_| {}).unwrap();
    assert_eq!(s0, s1, "kind = none changed the summary");
    let h = sc.drilling.exchange_period_s;
    let mut ol = OpenLoop::new(sc.drilling.commands.clone(), h).unwrap();
    let (mut s2, r2) = run_with(&sc, &mut ol, &SensorParams::default());
    assert_eq!(
        s2.controller_samples, 300,
        "samples of a 30 ms run at H = 0.1 ms"
    );
    s2.controller_samples = 0;
    assert_eq!(s0, s2, "open loop at T_c = H changed the summary");
    for (g, ch) in [
        (STRAIN_GROUP, "string.gauge_0.strain"),
        (DRILL_GROUP, "feed.p_a"),
        (DRILL_GROUP, "rotation.speed"),
    ] {
        let a = r0.column(g, ch).unwrap();
        assert!(same_bits(a, r1.column(g, ch).unwrap()), "{ch}: kind none");
        assert!(same_bits(a, r2.column(g, ch).unwrap()), "{ch}: open loop");
    }
}

#[test]
fn the_controller_samples_at_its_own_period() {
    // T_c = 2.5 ms (25 exchange intervals) over 50 ms: 20 samples, 2.5 ms apart (to rounding
    // of the interval starts, 1e-12 s). Ignoring T_c would give 500 samples.
    let sc = paper(0.05);
    let mut c = logger(2.5e-3);
    let (s, _) = run_with(&sc, &mut c, &SensorParams::default());
    assert_eq!(c.log.len(), 20, "samples at T_c = 2.5 ms over 50 ms");
    assert_eq!(s.controller_samples, 20, "summary's sample count");
    for (k, (t, _)) in c.log.iter().enumerate() {
        let expect = k as f64 * 2.5e-3;
        assert!(
            (t - expect).abs() < 1e-12,
            "sample {k} at t = {t} s, expected {expect} s +- 1e-12 s"
        );
    }
}

#[test]
fn commands_hold_until_the_next_sample() {
    // The percussion flow schedule steps from 80 to 60 l/min at t = 12.3 ms; the open-loop
    // controller samples every 5 ms, so the drill must apply the old flow until 15 ms and the
    // new one from then on (the `drill` group records the applied flow every 1 ms).
    let mut sc = paper(0.02);
    let (q0, q1) = (80.0 / 60_000.0, 60.0 / 60_000.0);
    sc.drilling.commands.percussion_flow_m3_per_s = Signal::Steps(vec![[0.0, q0], [0.0123, q1]]);
    let mut ol = OpenLoop::new(sc.drilling.commands.clone(), 5e-3).unwrap();
    let (_, rec) = run_with(&sc, &mut ol, &SensorParams::default());
    let t = rec.time(DRILL_GROUP).unwrap();
    let q = rec.column(DRILL_GROUP, "percussion.flow").unwrap();
    for (ti, qi) in t.iter().zip(q) {
        let expect = if *ti < 0.015 - 1e-9 { q0 } else { q1 };
        assert_eq!(
            *qi, expect,
            "applied percussion flow at t = {ti} s: {qi} m^3/s, expected {expect} m^3/s"
        );
    }
}

#[test]
fn the_sensor_delay_shifts_the_readings_by_its_length() {
    // A controller that sets nothing leaves the plant alone, so with a 3 ms delay each reading
    // must be, bit for bit, the undelayed reading of 3 ms before (the first one until 3 ms).
    let sc = paper(0.03);
    let sensors = SensorParams::default();
    let mut a = logger(1e-4);
    run_with(&sc, &mut a, &sensors);
    let mut b = logger(1e-4);
    run_with(
        &sc,
        &mut b,
        &SensorParams {
            delay_s: 3e-3,
            ..sensors
        },
    );
    assert_eq!(a.log.len(), b.log.len());
    let lag = 30; // 3 ms / 0.1 ms
    let mut moved = false;
    for (i, (t, m)) in b.log.iter().enumerate() {
        let src = &a.log[i.saturating_sub(lag)].1;
        assert!(
            m.feed_position_m.to_bits() == src.feed_position_m.to_bits()
                && m.rotation_pressure_a_pa.to_bits() == src.rotation_pressure_a_pa.to_bits(),
            "reading at t = {t} s: x = {} m, p_rot = {} Pa; expected the undelayed {} m, {} Pa",
            m.feed_position_m,
            m.rotation_pressure_a_pa,
            src.feed_position_m,
            src.rotation_pressure_a_pa
        );
        moved |= m.feed_position_m != a.log[i].1.feed_position_m;
    }
    assert!(
        moved,
        "the feed must move, or the delay test proves nothing"
    );
}

#[test]
fn the_noise_seed_is_honoured() {
    // σ = 1 bar on every pressure, 300 samples: the same seed gives the same readings bit for
    // bit, another seed other readings; the reading minus the noiseless one has a standard
    // deviation within 15 % of σ (standard error 1/sqrt(2 * 300) = 4 %).
    let sc = paper(0.03);
    let noisy = |seed: u64| {
        let mut c = logger(1e-4);
        run_with(
            &sc,
            &mut c,
            &SensorParams {
                pressure_noise_pa: 1e5,
                noise_seed: seed,
                ..Default::default()
            },
        );
        c.log
            .iter()
            .map(|(_, m)| m.feed_pressure_a_pa)
            .collect::<Vec<_>>()
    };
    let mut clean = logger(1e-4);
    run_with(&sc, &mut clean, &SensorParams::default());
    let a = noisy(1);
    assert!(
        same_bits(&a, &noisy(1)),
        "the same seed must repeat the noise"
    );
    assert_ne!(a, noisy(2), "another seed must give other noise");
    let n = a.len() as f64;
    let d: Vec<f64> = a
        .iter()
        .zip(&clean.log)
        .map(|(x, (_, m))| x - m.feed_pressure_a_pa)
        .collect();
    let sd = (d.iter().map(|v| v * v).sum::<f64>() / n).sqrt();
    assert!(
        (sd - 1e5).abs() < 0.15e5,
        "noise std {sd:.4e} Pa, expected 1e5 Pa +- 15 %"
    );
}

#[test]
fn sample_periods_shorter_than_the_exchange_interval_are_refused_when_a_controller_runs() {
    // Controller and sensors act at exchange-interval starts only: a shorter period would be
    // silently stretched to H. With kind = none the periods are not used and not checked.
    let mut sc = paper(0.01);
    sc.drilling.exchange_period_s = 1.5e-4;
    assert!(sc
        .run(&mut Recorder::in_memory(), None, None, |_| {})
        .is_ok());
    sc.controller.kind = tophammer::control::ControllerKind::OpenLoop;
    let e = sc
        .run(&mut Recorder::in_memory(), None, None, |_| {})
        .map(|_| ())
        .expect_err("T_s = 1e-4 s < H");
    assert!(
        e.to_string().contains("controller.sensors.sample_period_s"),
        "{e}"
    );
    let d = drill(&sc)
        .with_sensors(SensorParams {
            sample_period_s: 2e-4,
            ..Default::default()
        })
        .unwrap();
    let mut st = d.initial_state().unwrap();
    let mut c = logger(1e-4);
    let e = d
        .run_with_controller(
            &mut st,
            &sc.drilling,
            &mut Recorder::in_memory(),
            None,
            |_| {},
            &mut c,
        )
        .unwrap_err();
    assert!(e.to_string().contains("controller.sample_period_s"), "{e}");
}
