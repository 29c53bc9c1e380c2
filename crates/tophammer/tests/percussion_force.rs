//! Percussion force (section III.E): blow timing and amplitude against the correlation tables,
//! pulse integrals and energy per blow against closed forms, determinism and validation.

#[path = "percussion_support.rs"]
mod support;

use std::path::Path;

use support::assert_close;
use tophammer::drill_string::SegmentParams;
use tophammer::percussion::{
    default_frequency_table, default_pulse_profile, default_stress_table, Percussion,
    PercussionParams, PercussionState, Table,
};
use tophammer::signal::Signal;
use tophammer::units::{BAR, LPM, MPA};

const DT: f64 = 1e-6; // the drill string's step

/// Steps `n` string steps from `st` with flow `q(t)` and pressure `p`; returns Σ F dt and
/// Σ F² dt, and calls `on_blow(blow index, start time)` at each new blow.
#[allow(clippy::too_many_arguments)] // a test driver: every argument is one knob of the run
fn run(
    perc: &Percussion,
    st: &mut PercussionState,
    t0: f64,
    dt: f64,
    n: usize,
    q: &Signal,
    p: f64,
    mut on_blow: impl FnMut(u64, f64),
) -> (f64, f64) {
    let (mut impulse, mut square) = (0.0, 0.0);
    for k in 0..n {
        let t = t0 + k as f64 * dt;
        let before = st.blows;
        let f = perc.force(st, t, dt, q.value_at(t), p);
        if st.blows > before {
            on_blow(st.blows - 1, st.last_blow_time_s.unwrap());
        }
        impulse += f * dt;
        square += f * f * dt;
    }
    (impulse, square)
}

#[test]
fn blows_over_one_second_follow_the_frequency_table() {
    let perc = Percussion::new(PercussionParams::default()).unwrap();
    // 50 and 80 L/min are table rows (45, 60 Hz); 65 L/min lies halfway between them
    for (q_lpm, f_expected) in [(50.0, 45.0), (65.0, 52.5), (80.0, 60.0)] {
        let q = q_lpm * LPM;
        assert_close(
            &format!("f({q_lpm} L/min) [Hz]"),
            perc.frequency_hz(q),
            f_expected,
            0.0,
            1e-14, // interpolation round-off
        );
        // run 1 s plus 0.3 of a period, so that no blow falls near the end of the run
        let t_end = 1.0 + 0.3 / f_expected;
        let n = (t_end / DT) as usize;
        let mut st = perc.initial_state();
        let mut last = 0.0;
        run(
            &perc,
            &mut st,
            0.0,
            DT,
            n,
            &Signal::Constant(q),
            180.0 * BAR,
            |_, t| last = t,
        );
        let expected = (f_expected * t_end).floor() as u64 + 1; // the first blow is at t = 0
        assert_eq!(st.blows, expected, "blows at {q_lpm} L/min over {t_end} s");
        // blow times are interpolated within the step; the phase sum carries 1e6 round-offs of
        // at most 1.1e-16 cycles each
        assert_close(
            &format!("last blow time at {q_lpm} L/min [s]"),
            last,
            (expected - 1) as f64 / f_expected,
            1e-9,
            0.0,
        );
    }
}

#[test]
fn peak_force_is_the_tabulated_stress_times_the_rod_area() {
    let perc = Percussion::new(PercussionParams::default()).unwrap();
    let q = 80.0 * LPM;
    let expected = 210.0 * MPA * 17e-4; // Fig. 6 default at 80 L/min times Table I's A_rod
    assert_close(
        "amplitude [N]",
        perc.amplitude_n(q, 180.0 * BAR),
        expected,
        0.0,
        1e-14,
    );
    let mut st = perc.initial_state();
    let mut peak: f64 = 0.0;
    for k in 0..300 {
        peak = peak.max(perc.force(&mut st, k as f64 * DT, DT, q, 180.0 * BAR));
    }
    // the force is the mean over each 1 us step: near the peak (35 us) the profile slopes by at
    // most 3750 1/s, so a step mean lies within 0.5 us x 3750 1/s = 1.9e-3 of the peak
    assert!(
        peak <= expected * (1.0 + 1e-12),
        "peak {peak} N above the amplitude {expected} N"
    );
    assert_close("peak of the stepped force [N]", peak, expected, 0.0, 1.9e-3);
}

#[test]
fn a_flow_ramp_gives_the_interpolated_frequency() {
    let perc = Percussion::new(PercussionParams::default()).unwrap();
    // 50 → 80 L/min over 2 s stays within one table segment: f(t) = 45 + 7.5 t Hz,
    // phase(t) = 45 t + 3.75 t², so blow n starts at t_n = (−45 + √(2025 + 15 n)) / 7.5
    let q = Signal::Series(vec![[0.0, 50.0 * LPM], [2.0, 80.0 * LPM]]);
    let n = (2.0 / DT) as usize;
    let mut st = perc.initial_state();
    let mut worst: f64 = 0.0;
    run(&perc, &mut st, 0.0, DT, n, &q, 180.0 * BAR, |j, t| {
        let t_exact = (-45.0 + (2025.0 + 15.0 * j as f64).sqrt()) / 7.5;
        worst = worst.max((t - t_exact).abs());
    });
    // phase(2 s) = 105 exactly, so blow 105 falls on the end of the run: hold 60 Hz for half
    // a period more to count it without a rounding race
    let extra = (0.5 / 60.0 / DT) as usize;
    run(
        &perc,
        &mut st,
        2.0,
        DT,
        extra,
        &Signal::Constant(80.0 * LPM),
        180.0 * BAR,
        |_, _| {},
    );
    assert_eq!(
        st.blows, 106,
        "blows over the ramp (phase 105.5 → blows 0..=105)"
    );
    // flow taken at each step's start: the phase lags by (df/dt) dt t / 2 ≤ 7.5e-6 cycles at
    // 2 s, i.e. 1.25e-7 s at 60 Hz
    assert_close(
        "worst blow-time error on the ramp [s]",
        worst,
        0.0,
        2e-7,
        0.0,
    );
}

fn trapezoid(peak: f64) -> Vec<[f64; 2]> {
    // rise 20 us, flat 150 us, fall 30 us
    vec![[0.0, 0.0], [20e-6, peak], [170e-6, peak], [200e-6, 0.0]]
}

#[test]
fn trapezoid_integrals_and_energy_per_blow_match_closed_forms() {
    let params = PercussionParams {
        // a peak of 0.5 checks that the profile is normalised to a peak of 1
        pulse_profile: Table::Rows(trapezoid(0.5)),
        ..Default::default()
    };
    let perc = Percussion::new(params).unwrap();
    let (tr, tp, tf) = (20e-6, 150e-6, 30e-6);
    // ∫φ = tr/2 + tp + tf/2, ∫φ² = tr/3 + tp + tf/3 for a unit trapezoid
    let i1 = tr / 2.0 + tp + tf / 2.0;
    let i2 = tr / 3.0 + tp + tf / 3.0;
    assert_close("∫φ dτ [s]", perc.profile_integral_s(), i1, 0.0, 1e-14);
    assert_close(
        "∫φ² dτ [s]",
        perc.profile_square_integral_s(),
        i2,
        0.0,
        1e-14,
    );
    let z = SegmentParams::paper_rod().impedance();
    assert_close("rod impedance [N s/m]", z, 69.0e3, 0.0, 2e-3); // docs/sources.md: 69.0 kN s/m
    let (q, p) = (80.0 * LPM, 180.0 * BAR);
    let a = perc.amplitude_n(q, p);
    assert_close(
        "energy per blow [J]",
        perc.incident_energy_j(q, p, z),
        a * a * i2 / z,
        0.0,
        1e-14,
    );
    // the stepped force: impulse exact (step means of the profile) for an aligned and a
    // non-aligned step; energy Σ F² dt short by the in-step variance, (slope dt)²/12 per step
    // on the ramps: 50 steps x (1/20)²/12 x 1 us ≈ 1e-8 s of 1.7e-4 s, i.e. 6e-5 relative
    for dt in [1e-6, 7.3e-6] {
        let mut st = perc.initial_state();
        let n = (300e-6 / dt) as usize; // one whole pulse, then nothing
        let (imp, sq) = run(
            &perc,
            &mut st,
            0.0,
            dt,
            n,
            &Signal::Constant(q),
            p,
            |_, _| {},
        );
        assert_eq!(st.blows, 1, "one blow in 300 us at 60 Hz");
        assert_close(
            &format!("impulse of one blow, dt {dt} [N s]"),
            imp,
            a * i1,
            0.0,
            1e-12,
        );
        if dt == 1e-6 {
            assert_close(
                "stepped energy of one blow [J]",
                sq / z,
                a * a * i2 / z,
                0.0,
                1e-4,
            );
        }
    }
}

#[test]
fn default_blow_is_a_realistic_top_hammer_blow() {
    let perc = Percussion::new(PercussionParams::default()).unwrap();
    let z = SegmentParams::paper_rod().impedance();
    let (q, p) = (80.0 * LPM, 180.0 * BAR);
    let e = perc.incident_energy_j(q, p, z);
    let power = e * perc.frequency_hz(q);
    // docs/sources.md: ~300 J per blow at ~60 Hz, 18-19 kW impact power for a large drill
    assert!(
        (250.0..=350.0).contains(&e),
        "energy per blow {e} J, expected 250-350 J"
    );
    assert!(
        (15e3..=20e3).contains(&power),
        "impact power {power} W at 80 L/min, expected 15-20 kW"
    );
    let dur = perc.pulse_duration_s();
    assert!((100e-6..=300e-6).contains(&dur), "pulse length {dur} s");
    let stress = perc.stress_pa(q, p);
    assert!(
        (150e6..=300e6).contains(&stress),
        "stress amplitude {stress} Pa"
    );
}

#[test]
fn large_steps_keep_every_blow_and_its_impulse() {
    // 50 ms steps hold 3-4 blows each at 75 Hz: all must be counted with their full impulse
    let perc = Percussion::new(PercussionParams::default()).unwrap();
    let (q, p) = (120.0 * LPM, 180.0 * BAR);
    let f = perc.frequency_hz(q);
    let dt = 50e-3;
    let n = 20; // 1 s; the last blow at 74/75 s has ended by 1 s
    let mut st = perc.initial_state();
    let (imp, _) = run(
        &perc,
        &mut st,
        0.0,
        dt,
        n,
        &Signal::Constant(q),
        p,
        |_, _| {},
    );
    assert_eq!(st.blows, 75, "blows in 1 s at {f} Hz with 50 ms steps");
    let expected = 75.0 * perc.amplitude_n(q, p) * perc.profile_integral_s();
    // 20 phase additions: round-off only
    assert_close("impulse of 75 blows [N s]", imp, expected, 0.0, 1e-12);
}

#[test]
fn each_blow_keeps_the_amplitude_set_at_its_start() {
    let perc = Percussion::new(PercussionParams::default()).unwrap();
    let p = 180.0 * BAR;
    // the flow drops between steps (at 100.5 us), so steps 0..=100 see 80 L/min
    let q = Signal::Steps(vec![[0.0, 80.0 * LPM], [100.5e-6, 50.0 * LPM]]);
    let mut st = perc.initial_state();
    let mut forces = Vec::new();
    let n = (0.03 / DT) as usize;
    for k in 0..n {
        let t = k as f64 * DT;
        forces.push(perc.force(&mut st, t, DT, q.value_at(t), p));
    }
    // step [150, 151] us of blow 0: the flow changed at 100 us, the amplitude must not
    let a80 = perc.amplitude_n(80.0 * LPM, p);
    let mean_phi = (perc.profile_at(150e-6) + perc.profile_at(151e-6)) / 2.0; // linear there
    assert_close(
        "force at 150 us [N]",
        forces[150],
        a80 * mean_phi,
        0.0,
        1e-12,
    );
    // blow 1: 101 us at 60 Hz, then the rest of the cycle at 45 Hz
    let t1 = st.last_blow_time_s.unwrap();
    assert_eq!(st.blows, 2, "two blows in 30 ms");
    let t1_expected = 101e-6 + (1.0 - 101e-6 * 60.0) / 45.0;
    // round-off of 2.2e4 phase additions
    assert_close("second blow time [s]", t1, t1_expected, 1e-12, 0.0);
    let a50 = perc.amplitude_n(50.0 * LPM, p);
    assert_close(
        "second blow amplitude [N]",
        st.blow_amplitude_n,
        a50,
        0.0,
        1e-14,
    );
}

#[test]
fn pressure_scales_the_amplitude_as_a_fixed_stroke_piston_by_default() {
    // Default n = 1/2 (issue 25): sigma ∝ sqrt(p / p_nom); n = 0 keeps the flow-only reading.
    let q = 80.0 * LPM;
    let flow_only = Percussion::new(PercussionParams {
        amplitude_pressure_exponent: 0.0,
        ..Default::default()
    })
    .unwrap();
    let a = flow_only.amplitude_n(q, 180.0 * BAR);
    assert_eq!(
        flow_only.amplitude_n(q, 90.0 * BAR),
        a,
        "n = 0: pressure does not enter"
    );
    let sqrt_p = Percussion::new(PercussionParams::default()).unwrap();
    assert_eq!(
        sqrt_p.amplitude_n(q, 180.0 * BAR),
        a,
        "default at p_nom: the table's amplitude"
    );
    // (45/180)^(1/2) = 1/2
    assert_close(
        "amplitude at p_nom/4, n = 1/2 [N]",
        sqrt_p.amplitude_n(q, 45.0 * BAR),
        a / 2.0,
        0.0,
        1e-14,
    );
    assert_eq!(
        sqrt_p.amplitude_n(q, -1.0),
        0.0,
        "negative pressure counts as zero"
    );
}

#[test]
fn runs_are_deterministic_and_resume_from_a_serialised_state() {
    let perc = Percussion::new(PercussionParams::default()).unwrap();
    let q = Signal::Series(vec![[0.0, 40.0 * LPM], [0.05, 110.0 * LPM]]);
    let go = |st: &mut PercussionState, k0: usize, n: usize| -> Vec<f64> {
        (k0..k0 + n)
            .map(|k| {
                let t = k as f64 * DT;
                perc.force(st, t, DT, q.value_at(t), 170.0 * BAR)
            })
            .collect()
    };
    let mut a = perc.initial_state();
    let run_a = go(&mut a, 0, 50_000);
    let mut b = perc.initial_state();
    let mut run_b = go(&mut b, 0, 20_000);
    let text = serde_json::to_string(&b).unwrap();
    let mut b2: PercussionState = serde_json::from_str(&text).unwrap();
    run_b.extend(go(&mut b2, 20_000, 30_000));
    assert!(
        run_a
            .iter()
            .zip(&run_b)
            .all(|(x, y)| x.to_bits() == y.to_bits()),
        "the resumed run differs from the uninterrupted one"
    );
    assert_eq!(a, b2, "final states");
}

fn err_of(params: PercussionParams) -> String {
    Percussion::new(params).unwrap_err().to_string()
}

#[test]
fn table_validation_names_the_key_and_the_value() {
    let mut f = default_frequency_table();
    f.swap(2, 3);
    let e = err_of(PercussionParams {
        frequency_hz_vs_flow_m3_per_s: Table::Rows(f.clone()),
        ..Default::default()
    });
    assert!(
        e.contains("percussion.frequency_hz_vs_flow_m3_per_s[3].flow_m3_per_s")
            && e.contains(&f[3][0].to_string()),
        "unsorted: {e}"
    );
    let mut s = default_stress_table();
    s[4][1] = -5.0;
    let e = err_of(PercussionParams {
        stress_pa_vs_flow_m3_per_s: Table::Rows(s),
        ..Default::default()
    });
    assert!(
        e.contains("stress_pa_vs_flow_m3_per_s[4].stress_pa") && e.contains("-5"),
        "negative: {e}"
    );
    let mut pr = default_pulse_profile();
    pr[6][1] = f64::NAN;
    let e = err_of(PercussionParams {
        pulse_profile: Table::Rows(pr),
        ..Default::default()
    });
    assert!(
        e.contains("pulse_profile[6].force") && e.contains("NaN"),
        "NaN: {e}"
    );
    let e = err_of(PercussionParams {
        pulse_profile: Table::Rows(vec![[1e-6, 0.0], [2e-4, 1.0]]),
        ..Default::default()
    });
    assert!(e.contains("pulse_profile[0].time_s"), "profile start: {e}");
    // 6000 Hz with a 200 us pulse would overlap pulses
    let e = err_of(PercussionParams {
        frequency_hz_vs_flow_m3_per_s: Table::Rows(vec![[0.0, 0.0], [1e-3, 6000.0]]),
        ..Default::default()
    });
    assert!(
        e.contains("largest frequency") && e.contains("6000"),
        "overlap: {e}"
    );
    let e = err_of(PercussionParams {
        rod_area_m2: 0.0,
        ..Default::default()
    });
    assert!(e.contains("percussion.rod_area_m2"), "area: {e}");
    let e = err_of(PercussionParams {
        stress_pa_vs_flow_m3_per_s: Table::CsvFile("s.csv".into()),
        ..Default::default()
    });
    assert!(e.contains("not loaded"), "unloaded file: {e}");
}

#[test]
fn csv_tables_in_parameter_sets_are_the_defaults() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../parameter_sets");
    let mut params = PercussionParams {
        pulse_profile: Table::CsvFile("percussion_default_pulse.csv".into()),
        frequency_hz_vs_flow_m3_per_s: Table::CsvFile("percussion_default_frequency.csv".into()),
        stress_pa_vs_flow_m3_per_s: Table::CsvFile("percussion_default_stress.csv".into()),
        ..Default::default()
    };
    params.resolve_files(&dir).unwrap();
    assert_eq!(
        params,
        PercussionParams::default(),
        "CSV tables equal the built-in defaults"
    );
    // a table in other units is refused
    let tmp = std::env::temp_dir().join(format!("tophammer_perc_{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    std::fs::write(tmp.join("f.csv"), "q [L/min],f [Hz]\n0,0\n80,60\n").unwrap();
    let mut params = PercussionParams {
        frequency_hz_vs_flow_m3_per_s: Table::CsvFile("f.csv".into()),
        ..Default::default()
    };
    let e = params.resolve_files(&tmp).unwrap_err().to_string();
    assert!(e.contains("[m^3/s]") && e.contains("q [L/min]"), "{e}");
    std::fs::remove_dir_all(&tmp).ok();
}

#[test]
fn parameters_parse_from_toml_and_refuse_unknown_keys() {
    let p: PercussionParams = toml::from_str(
        "rod_area_m2 = 1.7e-3\nfrequency_hz_vs_flow_m3_per_s = { rows = [[0.0, 0.0], [1.0e-3, 50.0]] }\n",
    )
    .unwrap();
    let perc = Percussion::new(p).unwrap();
    assert_close(
        "f at 0.5e-3 m^3/s [Hz]",
        perc.frequency_hz(0.5e-3),
        25.0,
        0.0,
        1e-14,
    );
    assert!(toml::from_str::<PercussionParams>("rod_area = 1.0").is_err());
}

/// The blow times against the phase accumulator's closed form: from phase `ϕ0` at `t = 0`
/// with rate `f`, blow `n` starts where `ϕ0 + f t` reaches the `n`-th integer above or at
/// `ϕ0` (so `ϕ0 = 0` strikes at once). Start phases in [0, 1), rates from 1 Hz to a blow per
/// step, steps of 1 us; a state set outside [0, 1) (its field is public) is folded back.
/// Tolerance: 1e-9 s on each start (the accumulator's round-off over 2e5 additions of
/// `f dt`, about 1e-11 each, relative to the 1 us step).
#[test]
fn blow_starts_follow_the_phase_accumulator_closed_form() {
    let perc = Percussion::new(PercussionParams::default()).unwrap();
    let (q, p) = (80.0 * LPM, 180.0 * BAR);
    for (phi0, dphi) in [
        (0.0, 60.0 * DT),
        (0.25, 60.0 * DT),
        (0.999_999, 1e-6),
        (0.5, 0.37),
        (0.0, 1.0),
        (1.75, 60.0 * DT),
        (-0.25, 60.0 * DT),
    ] {
        let mut st = PercussionState::with_phase(phi0);
        let hold = tophammer::percussion::PercussionHold {
            dphi,
            amplitude_n: perc.amplitude_n(q, p),
        };
        let mut starts = Vec::new();
        for k in 0..200_000 {
            let before = st.blows;
            perc.force_held(&mut st, k as f64 * DT, DT, &hold);
            if st.blows > before {
                starts.push(st.last_blow_time_s.unwrap());
            }
            assert!(
                (0.0..1.0).contains(&st.phase),
                "phase {} ({phi0}, {dphi})",
                st.phase
            );
        }
        let first = phi0.ceil() - phi0; // phase to the first integer at or above ϕ0
        let expected: Vec<f64> = (0..)
            .map(|n| (first + n as f64) / dphi * DT)
            .take_while(|&t| t < 200_000.0 * DT * (1.0 - 1e-12))
            .collect();
        assert_eq!(
            starts.len(),
            expected.len(),
            "blows from ϕ0 = {phi0}, f dt = {dphi}"
        );
        for (i, (a, b)) in starts.iter().zip(&expected).enumerate() {
            assert!(
                (a - b).abs() < 1e-9,
                "blow {i} from ϕ0 = {phi0}: {a} s, {b} s"
            );
        }
    }
}
