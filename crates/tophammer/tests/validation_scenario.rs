//! Issue 7: every class of bad scenario input gives an error that names the file, the place
//! (line or `--set`), the key, the value and what is allowed, and all errors of a file come
//! together. Each test asserts the message text.

use std::path::Path;

use tophammer::drill_string::SegmentParams;
use tophammer::error::ConfigError;
use tophammer::scenario::Scenario;
use tophammer::signal::Signal;

fn load(text: &str, sets: &[&str]) -> Result<Scenario, ConfigError> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scenario::from_toml_str(text, Path::new("bad.toml"), &sets)
}

/// The message of a load that must fail.
fn message(text: &str, sets: &[&str]) -> String {
    match load(text, sets) {
        Ok(_) => panic!("scenario should be refused:\n{text}\n--set {sets:?}"),
        Err(e) => e.to_string(),
    }
}

/// The message of a refused load that reports `n` errors together.
fn messages(text: &str, sets: &[&str], n: usize) -> String {
    let e = match load(text, sets) {
        Ok(_) => panic!("scenario should be refused:\n{text}"),
        Err(e) => e,
    };
    let ConfigError::Many(list) = &e else {
        panic!("expected {n} errors (ConfigError::Many), got {e}");
    };
    assert_eq!(list.len(), n, "number of errors reported:\n{e}");
    e.to_string()
}

fn assert_has(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "message lacks `{p}`:\n{msg}");
    }
}

#[test]
fn unknown_key_names_file_line_and_key() {
    let msg = message("[drilling]\nduration_s = 0.1\nduraton_s = 0.2\n", &[]);
    assert_has(
        &msg,
        &[
            "bad.toml",
            "line 3",
            "duraton_s",
            "unknown key `drilling.duraton_s`",
        ],
    );
}

#[test]
fn wrong_type_names_line_and_expected_type() {
    let msg = message("[drill_string]\ntime_step_s = \"fast\"\n", &[]);
    assert_has(&msg, &["bad.toml", "line 2", "time_step_s", "expected"]);
    let msg = message("[drill_string.rod]\nn_elements = -3\n", &[]);
    assert_has(&msg, &["line 2", "-3", "usize"]);
}

#[test]
fn missing_value_is_a_parse_error_with_the_line() {
    let msg = message("[drilling]\nduration_s =\n", &[]);
    assert_has(&msg, &["bad.toml", "line 2"]);
}

#[test]
fn non_physical_lengths_areas_stiffness_damping_name_line_key_value_range() {
    let cases: [(&str, &[&str]); 4] = [
        (
            "[drill_string.rod]\nlength_m = -3.1\n",
            &["line 2", "drill_string.rod.length_m", "-3.1", "must be > 0"],
        ),
        (
            "[drill_string]\ntime_step_s = 1e-6\n\n[drill_string.bit]\narea_m2 = 0.0\n",
            &["line 5", "drill_string.bit.area_m2", "= 0", "must be > 0"],
        ),
        (
            "[drill_string.boundary]\nk_axial_n_per_m = -1e6\n",
            &[
                "line 2",
                "drill_string.boundary.k_axial_n_per_m",
                "-1000000",
                "must be >= 0",
            ],
        ),
        (
            "[drill_string]\nrayleigh = { alpha_per_s = 0.0, beta_s = -1e-8 }\n",
            &[
                "line 2",
                "drill_string.rayleigh.beta_s",
                "-0.00000001",
                ">= 0",
            ],
        ),
    ];
    for (text, parts) in cases {
        assert_has(&message(text, &[]), parts);
    }
}

#[test]
fn more_modes_than_degrees_of_freedom_is_caught_at_load() {
    // 10 + 2 elements: 13 nodes, 13 axial DOF, 24 lateral (displacement and rotation at the
    // 12 nodes past the clamped drill end) and 12 roll.
    let text = "[drill_string.rod]\nn_elements = 10\n[drill_string.bit]\nn_elements = 2\n\
                [drill_string.modes]\naxial = 14\nlateral = 2\nroll = 2\n";
    assert_has(
        &message(text, &[]),
        &["line 6", "drill_string.modes.axial", "= 14", "0..=13"],
    );
    let ok = text.replace("axial = 14", "axial = 13");
    let sc = load(&ok, &[]).expect("13 axial modes on 13 axial DOF are allowed");
    assert_eq!(sc.drill_string.dof_counts(), [13, 24, 12], "DOF counts");
    let msg = message(
        &ok.replace(
            "[drill_string.modes]\n",
            "[drill_string.modes]\nselection = \"lowest\"\ncount = 50\n",
        ),
        &[],
    );
    assert_has(&msg, &["drill_string.modes.count", "= 50", "1..=49"]);
}

#[test]
fn time_steps_and_output_rates_the_model_cannot_honour() {
    assert_has(
        &message("[drill_string]\ntime_step_s = 0.01\n", &[]),
        &["line 2", "drill_string.time_step_s", "0.01", "[1e-9, 1e-3]"],
    );
    // The fast recording period below the string step cannot be honoured.
    assert_has(
        &message("[drilling]\nstrain_period_s = 1e-7\n", &[]),
        &[
            "line 2",
            "drilling.strain_period_s",
            "0.0000001",
            ">= drill_string.time_step_s",
        ],
    );
    // Exchange period not a multiple of the string step; the key takes its default here and
    // the message says so.
    assert_has(
        &message("[drill_string]\ntime_step_s = 3e-6\n", &[]),
        &["drilling.exchange_period_s", "default", "whole multiple"],
    );
    assert_has(
        &message("[circuits]\nt_end_s = 0.1\nsample_period_s = 0.5\n", &[]),
        &[
            "line 3",
            "circuits.sample_period_s",
            "0.5",
            "(0, circuits.t_end_s",
        ],
    );
}

#[test]
fn all_errors_of_a_file_are_reported_together() {
    let text = "[drill_string.rod]\nlength_m = -1.0\n\n[circuits.params.feed.pump]\n\
                bulk_modulus_pa = -5\n\n[rock]\nm1_kg = 0.0\n\n[drilling]\nduration_s = -2\n";
    let msg = messages(text, &[], 4);
    assert_has(
        &msg,
        &[
            "line 2: key `drill_string.rod.length_m` = -1",
            "line 5: key `circuits.params.feed.pump.bulk_modulus_pa` = -5",
            "line 8: key `rock.m1_kg` = 0",
            "line 11: key `drilling.duration_s` = -2",
        ],
    );
}

#[test]
fn circuit_percussion_and_profile_sections_are_checked_at_load() {
    assert_has(
        &message(
            "[circuits.params.rotation.motor]\ninertia_kg_m2 = -1.0\n",
            &[],
        ),
        &[
            "line 2",
            "circuits.params.rotation.motor.inertia_kg_m2",
            "> 0",
        ],
    );
    assert_has(
        &message(
            "[circuits.params.feed.cylinder]\nbore_diameter_m = 0.0\n",
            &[],
        ),
        &["circuits.params.feed.cylinder.bore_diameter_m", "> 0"],
    );
    assert_has(
        &message(
            "[[rock_profile.layers]]\nfrom_m = 0.0\nto_m = -1.0\nk_axial_n_per_m = 3e8\nd_axial_n_s_per_m = 4.6e6\n",
            &[],
        ),
        &["rock_profile.layers[0].to_m", "-1", "greater than from_m"],
    );
}

#[test]
fn set_overrides_are_located_as_set() {
    let msg = message("", &["drill_string.rod.area_m2=-1e-4"]);
    assert_has(
        &msg,
        &[
            "--set: key `drill_string.rod.area_m2` = -0.0001",
            "must be > 0",
        ],
    );
    let msg = message("", &["drill_string.rod.no_such_key=1"]);
    assert_has(&msg, &["--set", "no_such_key"]);
}

#[test]
fn partial_rod_and_bit_tables_keep_the_paper_values() {
    let sc = load("[drill_string.rod]\nlength_m = 4.0\n", &[]).unwrap();
    let rod = SegmentParams {
        length_m: 4.0,
        ..SegmentParams::paper_rod()
    };
    assert_eq!(sc.drill_string.rod, rod, "rod with only length_m changed");
    assert_eq!(
        sc.drill_string.bit,
        SegmentParams::paper_bit(),
        "bit untouched"
    );
    let sc = load("", &["drill_string.bit.area_moment_m4=2e-6"]).unwrap();
    let bit = SegmentParams {
        area_moment_m4: Some(2e-6),
        ..SegmentParams::paper_bit()
    };
    assert_eq!(
        sc.drill_string.bit, bit,
        "--set on a file without a bit table"
    );
    assert_has(
        &message("[drill_string.bit]\nlenght_m = 0.2\n", &[]),
        &[
            "line 2",
            "lenght_m",
            "unknown key `drill_string.bit.lenght_m`",
        ],
    );
}

#[test]
fn a_bare_number_is_a_constant_signal() {
    let sc = load(
        "[drilling.commands]\nfeed_valve = 0.5\nrotation_valve = 1\n",
        &[],
    )
    .unwrap();
    assert_eq!(
        sc.drilling.commands.feed_valve,
        Signal::Constant(0.5),
        "file"
    );
    assert_eq!(
        sc.drilling.commands.rotation_valve,
        Signal::Constant(1.0),
        "integer"
    );
    let sc = load("", &["circuits.commands.feed_valve=0.25"]).unwrap();
    assert_eq!(
        sc.circuits.commands.feed_valve,
        Signal::Constant(0.25),
        "--set"
    );
    // Written back as a table, and that loads again.
    let out = toml::to_string(&sc).unwrap();
    assert!(out.contains("constant = 0.25"), "serialized form:\n{out}");
    let back = Scenario::from_toml_str(&out, Path::new("back.toml"), &[]).unwrap();
    assert_eq!(back, sc, "round trip through the written form");
    // Bad signal forms say what is allowed.
    assert_has(
        &message("[drilling.commands]\nfeed_valve = \"half\"\n", &[]),
        &["line 2", "a number, or a table with one key"],
    );
    assert_has(
        &message(
            "[drilling.commands]\nfeed_valve = { constant = 0.5, steps = [] }\n",
            &[],
        ),
        &["line 2", "exactly one key"],
    );
    assert_has(
        &message("[drilling.commands]\nfeed_valve = { const = 0.5 }\n", &[]),
        &["line 2", "unknown field `const`"],
    );
    assert_has(
        &message("[drilling.commands]\nfeed_valve = 1.5\n", &[]),
        &["line 2", "drilling.commands.feed_valve", "1.5", "[-1, 1]"],
    );
}

#[test]
fn defaults_output_loads_back() {
    let text = toml::to_string_pretty(&Scenario::default()).unwrap();
    let sc = Scenario::from_toml_str(&text, Path::new("defaults.toml"), &[]).unwrap();
    assert_eq!(sc, Scenario::default(), "defaults round trip");
}

#[test]
fn every_range_error_within_one_section_is_reported() {
    let text = "[percussion]\nrod_area_m2 = -1.0\nnominal_pressure_pa = 0.0\n\
                amplitude_pressure_exponent = -2.0\n\n[circuits.params.feed.pump]\n\
                speed_rad_per_s = -1.0\nbulk_modulus_pa = 0.0\n\n\
                [circuits.params.feed.cylinder.friction]\ncoulomb_force_n = -5.0\n\n\
                [rock]\nc1 = -1.0\nm1_kg = 0.0\n";
    let msg = messages(text, &[], 8);
    assert_has(
        &msg,
        &[
            "bad.toml: line 2: key `percussion.rod_area_m2` = -1: must be > 0",
            "bad.toml: line 3: key `percussion.nominal_pressure_pa` = 0: must be > 0",
            "bad.toml: line 4: key `percussion.amplitude_pressure_exponent` = -2: must be >= 0",
            "bad.toml: line 7: key `circuits.params.feed.pump.speed_rad_per_s` = -1: must be > 0",
            "bad.toml: line 8: key `circuits.params.feed.pump.bulk_modulus_pa` = 0: must be > 0",
            "bad.toml: line 11: key `circuits.params.feed.cylinder.friction.coulomb_force_n` = -5: \
             must be > 0",
            "bad.toml: line 14: key `rock.c1` = -1: must be > 0",
            "bad.toml: line 15: key `rock.m1_kg` = 0: must be > 0",
        ],
    );
}

#[test]
fn every_type_error_of_a_file_is_reported_together() {
    let text = "[drill_string.rod]\nlength_m = \"abc\"\nn_elements = -3.5\n\n[drilling]\n\
                duration_s = true\n\n[drill_string.modes]\nselection = \"highest\"\n\n\
                [[rock_profile.layers]]\nfrom_m = \"zero\"\nto_m = 1.0\n\n\
                [drilling.commands]\nfeed_valve = { const = 0.5 }\n";
    let msg = messages(text, &[], 6);
    assert_has(
        &msg,
        &[
            "bad.toml: line 2: key `drill_string.rod.length_m` = \"abc\": invalid type: string \
             \"abc\", expected f64",
            "bad.toml: line 3: key `drill_string.rod.n_elements` = -3.5: invalid type: \
             floating point `-3.5`, expected usize",
            "bad.toml: line 6: key `drilling.duration_s` = true: invalid type: boolean `true`, \
             expected f64",
            "bad.toml: line 9: key `drill_string.modes.selection` = \"highest\": unknown variant \
             `highest`, expected",
            "bad.toml: line 12: key `rock_profile.layers[0].from_m` = \"zero\": invalid type: \
             string \"zero\", expected f64",
            "line 16",
            "drilling.commands.feed_valve",
            "unknown field `const`",
        ],
    );
}

#[test]
fn type_errors_of_overrides_and_of_the_file_come_together() {
    let e = load(
        "[drilling]\nduration_s = \"long\"\n",
        &["drill_string.time_step_s=fast", "no_equals_sign"],
    )
    .unwrap_err();
    let msg = e.to_string();
    // A malformed override is reported first, alone; with it fixed, both type errors come.
    assert_has(&msg, &["--set no_equals_sign: expected key=value"]);
    let e = load(
        "[drilling]\nduration_s = \"long\"\n",
        &["drill_string.time_step_s=fast"],
    )
    .unwrap_err();
    assert_has(
        &e.to_string(),
        &[
            "bad.toml: line 2: key `drilling.duration_s` = \"long\": invalid type: string",
            "bad.toml: --set: key `drill_string.time_step_s` = \"fast\": invalid type: string \
             \"fast\", expected f64",
        ],
    );
}

#[test]
fn every_syntax_error_of_a_file_is_reported_together() {
    let msg = message(
        "[drilling]\nduration_s =\ninitial_depth_m = 0.0\nstrain_period_s =\n",
        &[],
    );
    assert_has(&msg, &["bad.toml", "line 2", "line 4"]);
}

#[test]
fn missing_required_value_names_the_table_and_the_field() {
    let msg = messages(
        "[impact]\npulse = { shape = \"trapezoid\", amplitude_n = 1e5 }\n\n[drilling]\n\
         duration_s = \"long\"\n",
        &[],
        2,
    );
    assert_has(
        &msg,
        &[
            "bad.toml: line 2: key `impact.pulse` = { shape = \"trapezoid\", amplitude_n = 1e5 }: \
             missing field `rise_time_s`",
            "bad.toml: line 5: key `drilling.duration_s` = \"long\"",
        ],
    );
    // A wrong value in an array of tables is one error, named with the element index.
    let e = load(
        "[[rock_profile.layers]]\nfrom_m = \"top\"\nto_m = 1.0\n",
        &[],
    )
    .unwrap_err();
    assert!(
        !matches!(e, ConfigError::Many(_)),
        "one error expected:\n{e}"
    );
    assert_has(
        &e.to_string(),
        &["line 2", "rock_profile.layers[0].from_m", "\"top\""],
    );
}
