//! The per-blow wave analysis of the coupled run against 1-D wave theory at gauges along the
//! rod, near the drill end as well as past mid-rod (issue 25: the reflected window used to
//! start one window after the incident one, before the echo of a gauge nearer the drill end
//! had arrived).

#[path = "control_support.rs"]
mod support;

use support::{run, scenario};
use tophammer::scenario::Scenario;

/// The paper's first blow into a quiet, undamped rod (4 ms), gauge 0 at `x` \[m\], with
/// `sets` added.
fn first_blow(x: f64, sets: &[&str]) -> Scenario {
    let gauge = format!("drill_string.gauge_positions_m=[{x}]");
    let base = [
        "drilling.duration_s=0.004",
        "drilling.strain_period_s=1e-4",
        "drill_string.rayleigh.alpha_per_s=0",
        "drill_string.rayleigh.beta_s=0",
        gauge.as_str(),
    ];
    scenario("paper.toml", &[&base[..], sets].concat())
}

#[test]
fn first_blow_reflection_at_gauges_along_the_rod_matches_the_transmission_line_value() {
    // The paper's first blow into a quiet rod (no feed force yet, t < 4 ms), Rayleigh damping
    // off so that nothing but the bit end and the rock take energy from the wave. 1-D
    // transmission-line theory for the paper's pulse through the rod-bit junction onto the
    // Table I boundary reflects 0.927 of the incident energy (docs/model/rock.md); the FE
    // string's dispersion and the windows' rounding to steps leave 0.01 (measured 0.929,
    // 0.930, 0.931 at 1.0, 1.55, 2.0 m). At 0.6 m the window, W = 2 x/c = 232 us (the
    // reflected wave's own echo from the free drill end comes back then), is shorter than the
    // reflected wave (the 200 us pulse spread by the bit's reverberations). Transmission-line
    // theory with this run's pulse (200 steps, the rod, bit and Table I boundary) keeps 0.868
    // in that window (0.920 at 0.8 m, 0.926 at 1.0 m, 0.927 at 1.55 m); the FE string reads
    // 0.907: more of its reflection falls in the window than of the continuous rod's (+0.039:
    // the mesh's, since the wave string reads the theory there, the test below), so 0.025
    // there. Removing the echo (u = e + u(t - 2x/c), windows up to 4x/c; done on the wave
    // string, the test below) was tried and read 0.942 at 0.6 m and 0.938 at 0.8 m: not within 0.01 either
    // (the echo's 1.2 m round trip on the mesh is not the inverted copy it assumes); two
    // gauges separate the waves (issue 16).
    for (x, tol) in [(1.0, 0.01), (1.55, 0.01), (2.0, 0.01), (0.6, 0.025)] {
        let sc = first_blow(x, &[]);
        let (sum, rec) = run(&sc);
        let r = rec.column("blows", "wave.reflected_fraction").unwrap();
        assert!(!r.is_empty(), "gauge at {x} m: no blow analysed");
        assert!(
            (r[0] - 0.927).abs() < tol,
            "gauge at {x} m: E_r/E_i of the first blow {:.4}, expected 0.927 +- {tol}",
            r[0]
        );
        assert!(sum.wave_blows_analysed >= 1);
    }
}

#[test]
fn on_the_wave_string_the_analysis_removes_the_drill_end_echo_and_reads_the_theory() {
    // The same first blow on the wave string (drill_string.model = "wave": the continuous rod,
    // no mesh dispersion), whose drill end is free after the pulse. A gauge nearer the drill
    // end than mid-rod has its drill-end echo removed (stress_wave.rs), so its reflected window
    // is no longer cut at 2 x/c: every gauge reads the transmission-line value 0.927 (measured
    // 0.9268, 0.9268, 0.9269, 0.9268, 0.9266 at 0.6, 0.8, 1.0, 1.55, 2.0 m). 0.002: the wave
    // string's grid rounds the rod's and bit's transit times and the windows to whole steps.
    // Without the echo removal the window at 0.6 m keeps 0.871 (theory in that window: 0.868),
    // so the FE string's 0.907 there (the test above) is its mesh's.
    for x in [0.6, 0.8, 1.0, 1.55, 2.0] {
        let sc = first_blow(x, &["drill_string.model=\"wave\""]);
        let mut rec = tophammer::record::Recorder::in_memory();
        let drill = sc.wave_drill().unwrap();
        sc.run_on(&drill, &mut rec, None, None, |_| {}).unwrap();
        let r = rec.column("blows", "wave.reflected_fraction").unwrap();
        assert!(!r.is_empty(), "gauge at {x} m: no blow analysed");
        assert!(
            (r[0] - 0.927).abs() < 0.002,
            "wave string, gauge at {x} m: E_r/E_i of the first blow {:.4}, expected 0.927 +- 0.002",
            r[0]
        );
    }
}

#[test]
fn a_gauge_whose_windows_are_shorter_than_the_pulse_is_refused() {
    // At 2.9 m of the 3.1 m rod the windows are 2 (L - x)/c = 77 us, the pulse about 200 us.
    let sc = scenario("paper.toml", &["drill_string.gauge_positions_m=[2.9]"]);
    let e = sc.drill().map(|_| ()).unwrap_err().to_string();
    assert!(
        e.contains("gauge_positions_m") && e.contains("shorter than the percussion pulse"),
        "{e}"
    );
}

#[test]
fn the_echo_is_removed_only_where_the_drill_end_is_free_and_the_waves_are_the_rods() {
    // Echo removal assumes the reflected wave comes back from the drill end inverted and
    // undistorted: true on the wave string under the prescribed percussion force; not on the FE
    // mesh (dispersion) nor with the piston at the drill end (it strikes and is struck back).
    let gauge = "drill_string.gauge_positions_m=[0.6]";
    let wave = "drill_string.model=\"wave\"";
    let echo = |file: &str, sets: &[&str], wave_model: bool| {
        let sc = scenario(file, sets);
        let w = if wave_model {
            sc.wave_drill().unwrap().blow_windows()
        } else {
            sc.drill().unwrap().blow_windows()
        };
        w.expect("gauge 0 analysed").echo_steps
    };
    // 2 x / c = 1.2 m / 5172 m/s = 232 us: 232 steps of 1 us
    assert_eq!(
        echo("paper.toml", &[gauge, wave], true),
        232,
        "wave string, free end"
    );
    assert_eq!(echo("paper.toml", &[gauge], false), 0, "FE string");
    assert_eq!(
        echo("hammer.toml", &[gauge, wave], true),
        0,
        "the piston at the drill end"
    );
    // past mid-rod the window is not cut: nothing to remove
    let far = "drill_string.gauge_positions_m=[2.0]";
    assert_eq!(
        echo("paper.toml", &[far, wave], true),
        0,
        "gauge past mid-rod"
    );
}
