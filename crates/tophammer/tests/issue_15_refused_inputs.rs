//! Issue 15: inputs within the documented ranges that could not be simulated (a run that could
//! not be stopped, 7e14 J per blow marked complete, a third value silently dropped, a NaN time
//! blamed on the next point, a plausibility failure deep in the eigen-solver) are refused at
//! load, each with the key, the value and what is allowed. Each test asserts the message.

use std::path::Path;

use tophammer::scenario::Scenario;

/// The message of a load of the default scenario with `sets` that must fail.
fn refused(sets: &[&str]) -> String {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    match Scenario::from_toml_str("", Path::new("s.toml"), &sets) {
        Ok(_) => panic!("should be refused: --set {sets:?}"),
        Err(e) => e.to_string(),
    }
}

fn assert_has(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "message lacks `{p}`:\n{msg}");
    }
}

#[test]
fn a_time_step_below_one_nanosecond_is_refused_with_its_key() {
    let m = refused(&["drill_string.time_step_s=1e-300"]);
    assert_has(
        &m,
        &["drill_string.time_step_s", "1e-300", "[1e-9, 1e-3] s"],
    );
}

#[test]
fn a_run_of_more_than_1e10_string_steps_is_refused_with_its_count() {
    // 3600 s at 1e-9 s: 3.6e12 steps (days of computing).
    let m = refused(&["drill_string.time_step_s=1e-9", "drilling.duration_s=3600"]);
    assert_has(
        &m,
        &[
            "drilling.duration_s",
            "3.600e12 string steps",
            "more than 1e10",
        ],
    );
    // The documented extreme that runs: 3600 s at the default 1 us (3.6e9 steps) loads.
    Scenario::from_toml_str(
        "",
        Path::new("s.toml"),
        &["drilling.duration_s=3600".to_string()],
    )
    .expect("3.6e9 steps are allowed");
}

#[test]
fn a_zero_axial_rock_stiffness_is_refused_for_every_layer_of_a_run() {
    // k_x = 0 leaves the axially free string a rigid body (a zero-frequency mode).
    let m = refused(&[
        "rock_profile.layers=[{ from_m = 0.0, to_m = 100.0, k_axial_n_per_m = 0.0, d_axial_n_s_per_m = 4.63e6 }]",
    ]);
    assert_has(
        &m,
        &[
            "rock_profile.layers[0].k_axial_n_per_m",
            "--set",
            ">= 1e3 N/m",
        ],
    );
}

#[test]
fn an_empty_signal_is_refused() {
    for (key, form) in [
        ("rock_profile.k_multiplier", "{ steps = [] }"),
        ("drilling.commands.feed_valve", "{ series = [] }"),
    ] {
        let m = refused(&[&format!("{key}={form}")]);
        assert_has(&m, &[key, "needs at least one point"]);
    }
}

#[test]
fn a_row_of_three_values_is_refused_in_steps_series_and_tables() {
    for (key, form) in [
        (
            "drilling.commands.feed_valve",
            "{ steps = [[0.0, 0.5], [0.1, 0.6, 0.7]] }",
        ),
        (
            "drilling.commands.feed_valve",
            "{ series = [[0.0, 0.5, 9.0]] }",
        ),
        (
            "percussion.stress_pa_vs_flow_m3_per_s",
            "{ rows = [[0.0, 2e8], [1.0, 2e8, 3.0]] }",
        ),
    ] {
        let m = refused(&[&format!("{key}={form}")]);
        assert_has(&m, &[key, "has 3 values", "each row is a pair"]);
    }
}

#[test]
fn a_nan_time_is_named_at_its_own_point() {
    let m = refused(&["drilling.commands.feed_valve={ series = [[nan, 0.5], [1.0, 0.6]] }"]);
    assert_has(
        &m,
        &[
            "drilling.commands.feed_valve time of point 0",
            "NaN",
            "finite",
        ],
    );
    // An unsorted time names the later point and the earlier time.
    let m = refused(&["drilling.commands.feed_valve={ series = [[0.5, 0.5], [0.2, 0.6]] }"]);
    assert_has(
        &m,
        &["time of point 1", "0.2", "previous point is at 0.5 s"],
    );
}

#[test]
fn implausible_segment_properties_are_refused_up_front_with_their_key() {
    for (key, value, range) in [
        ("drill_string.rod.length_m", "1e300", "> 0 and <= 1e3 m"),
        (
            "drill_string.rod.youngs_modulus_pa",
            "1e300",
            "> 1e8 and <= 1.2e12 Pa",
        ),
        (
            "drill_string.bit.density_kg_per_m3",
            "1",
            "> 100 and <= 2.5e4 kg/m^3",
        ),
    ] {
        let m = refused(&[&format!("{key}={value}")]);
        assert_has(&m, &[key, range, "--set"]);
    }
}

#[test]
fn a_string_without_gauges_is_refused() {
    let m = refused(&["drill_string.gauge_positions_m=[]"]);
    assert_has(
        &m,
        &["drill_string.gauge_positions_m", "at least one gauge"],
    );
}

#[test]
fn more_elements_than_the_build_can_hold_are_refused_with_the_memory_needed() {
    // 20000 + 4 elements: 600 n^2 bytes = 240 GB (2000 measured at 2.4 GB).
    let m = refused(&["drill_string.rod.n_elements=20000"]);
    assert_has(
        &m,
        &[
            "drill_string.rod.n_elements + bit.n_elements",
            "at most 2000",
            "240.1 GB",
        ],
    );
}

#[test]
fn an_out_of_range_array_override_is_blamed_on_set_not_on_the_file() {
    let text = "[drill_string]\ngauge_positions_m = [0.5, 1.0]\n";
    let e = Scenario::from_toml_str(
        text,
        Path::new("s.toml"),
        &["drill_string.gauge_positions_m=[0.5, 99.0]".to_string()],
    )
    .unwrap_err()
    .to_string();
    assert_has(
        &e,
        &["--set: key `drill_string.gauge_positions_m[1]`", "99"],
    );
    assert!(!e.contains("line 2"), "blamed on the file: {e}");
    let text = "[[rock_profile.layers]]\nfrom_m = 0.0\nto_m = 1.0\n";
    let e = Scenario::from_toml_str(
        text,
        Path::new("s.toml"),
        &["rock_profile.layers=[{ from_m = 0.0, to_m = -1.0 }]".to_string()],
    )
    .unwrap_err()
    .to_string();
    assert_has(&e, &["--set: key `rock_profile.layers[0].to_m`"]);
}

#[test]
fn a_percussion_csv_row_of_three_values_is_refused_with_its_file_and_line() {
    // The inline rows refuse a third value (above); a CSV file must too, not drop it.
    let dir = std::env::temp_dir().join(format!("tophammer-i15-csv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("frequency.csv");
    std::fs::write(&csv, "q_perc [m^3/s],f [Hz]\n0.0,0.0\n0.001,50.0,7\n").unwrap();
    let m = refused(&[&format!(
        "percussion.frequency_hz_vs_flow_m3_per_s={{ csv_file = \"{}\" }}",
        csv.display()
    )]);
    assert_has(&m, &[&csv.display().to_string(), "line: 3", "3 fields"]);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_circuits_run_of_zero_length_is_refused_as_documented() {
    // docs/scenario.md said `circuits.t_end_s >= 0` while the code refused 0: now both (0, 3600].
    let m = refused(&["circuits.t_end_s=0"]);
    assert_has(
        &m,
        &[
            "--set: key `circuits.t_end_s` = 0",
            "must be in (0, 3600] s",
        ],
    );
    let docs = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/scenario.md"),
    )
    .unwrap();
    assert!(
        docs.contains("| `circuits.t_end_s` | s | `1.0` | in (0, 3600] |"),
        "docs/scenario.md gives another range for circuits.t_end_s"
    );
}
