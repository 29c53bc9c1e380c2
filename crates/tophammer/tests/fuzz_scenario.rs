//! Issue 7: property test over the scenario parser and the drill-string model builder. Random
//! TOML-ish documents (real keys and junk, good and bad values, broken syntax) and random
//! `--set` overrides go into `Scenario::from_toml_str`; when a scenario loads, its drill string
//! is built. Nothing may panic, and a refused input must come with a non-empty message.
//! Deterministic (fixed seed) and bounded (400 cases; meshes of at most 6 elements per segment
//! are built, so that every build is fast). A second property: any set of number keys given
//! values of the wrong type gives one error per key, each with its line and key.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use tophammer::drill_string::DrillStringModel;
use tophammer::scenario::Scenario;

const SECTIONS: &[&str] = &[
    "",
    "[drill_string]",
    "[drill_string.rod]",
    "[drill_string.bit]",
    "[drill_string.modes]",
    "[drill_string.boundary]",
    "[drilling]",
    "[drilling.commands]",
    "[circuits]",
    "[circuits.params.feed.pump]",
    "[circuits.commands]",
    "[percussion]",
    "[rock]",
    "[[rock_profile.layers]]",
    "[impact]",
    "[nonsense]",
    "[drill_string",
];

const KEYS: &[&str] = &[
    "length_m",
    "area_m2",
    "n_elements",
    "time_step_s",
    "axial",
    "lateral",
    "roll",
    "count",
    "selection",
    "k_axial_n_per_m",
    "duration_s",
    "exchange_period_s",
    "strain_period_s",
    "feed_valve",
    "bulk_modulus_pa",
    "t_end_s",
    "sample_period_s",
    "from_m",
    "to_m",
    "m1_kg",
    "gauge_positions_m",
    "unknown_key",
    "rod.length_m",
    "",
];

fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        (-3i64..8).prop_map(|v| v.to_string()),
        prop::sample::select(vec![
            "0.0",
            "-1.0",
            "1e-6",
            "3e-6",
            "1e300",
            "-1e-300",
            "nan",
            "inf",
            "-inf",
            "\"lowest\"",
            "\"per_family\"",
            "\"x\"",
            "true",
            "[]",
            "[1.0, 2.0]",
            "[[0.0, 1.0], [0.0, 2.0]]",
            "{ constant = 0.5 }",
            "{ steps = [[1.0, 0.0], [0.5, 1.0]] }",
            "{ csv_file = \"no.csv\" }",
            "{ constant = 1, series = [] }",
            "{",
            "\"unterminated",
            "1979-05-27",
            "",
        ])
        .prop_map(str::to_string),
        any::<f64>().prop_map(|v| format!("{v:e}")),
    ]
}

fn line() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => (prop::sample::select(KEYS), value()).prop_map(|(k, v)| format!("{k} = {v}")),
        1 => prop::sample::select(SECTIONS).prop_map(str::to_string),
        1 => "[ -~]{0,12}",
    ]
}

fn document() -> impl Strategy<Value = (String, Vec<String>)> {
    let set = (
        prop::sample::select(vec![
            "drill_string.rod.length_m",
            "drill_string.bit.area_moment_m4",
            "drill_string.modes.axial",
            "circuits.commands.feed_valve",
            "drilling.duration_s",
            "drill_string",
            "a..b",
            "",
        ]),
        value(),
    )
        .prop_map(|(k, v)| format!("{k}={v}"));
    (
        prop::collection::vec(line(), 0..12),
        prop::collection::vec(set, 0..3),
    )
        .prop_map(|(lines, sets)| (lines.join("\n"), sets))
}

/// Keeps the built meshes coarse: at most 6 elements per segment.
fn small_mesh(sc: &Scenario) -> bool {
    sc.drill_string.rod.n_elements <= 6 && sc.drill_string.bit.n_elements <= 6
}

#[test]
fn random_documents_never_panic_and_errors_have_messages() {
    const CASES: u32 = 400;
    let config = Config {
        cases: CASES,
        failure_persistence: None,
        ..Config::default()
    };
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &[7; 32]);
    let mut runner = TestRunner::new_with_rng(config, rng);
    let loaded = std::cell::Cell::new(0usize);
    let result = runner.run(&document(), |(text, sets)| {
        let parsed = catch_unwind(AssertUnwindSafe(|| {
            Scenario::from_toml_str(&text, Path::new("fuzz.toml"), &sets)
        }));
        let Ok(parsed) = parsed else {
            return Err(TestCaseError::fail(format!(
                "Scenario::from_toml_str panicked on:\n{text}\n--set {sets:?}"
            )));
        };
        match parsed {
            Err(e) => prop_assert!(
                !e.to_string().trim().is_empty(),
                "empty error message for:\n{}",
                text
            ),
            Ok(sc) => {
                loaded.set(loaded.get() + 1);
                if small_mesh(&sc) {
                    let built = catch_unwind(AssertUnwindSafe(|| {
                        DrillStringModel::new(&sc.drill_string).map(|_| ())
                    }));
                    match built {
                        Err(_) => {
                            return Err(TestCaseError::fail(format!(
                                "DrillStringModel::new panicked on:\n{text}\n--set {sets:?}"
                            )))
                        }
                        Ok(Err(e)) => prop_assert!(
                            !e.to_string().trim().is_empty(),
                            "empty model error for:\n{}",
                            text
                        ),
                        Ok(Ok(())) => {}
                    }
                }
            }
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    // The generator must also reach the model builder, or the second half tests nothing.
    assert!(
        loaded.get() > 0,
        "generated documents that loaded: {} of {CASES}, expected > 0",
        loaded.get()
    );
}

#[test]
fn small_valid_meshes_build_from_the_loader() {
    // A loadable coarse scenario: the builder accepts it, so the fuzz path above is live.
    let text = "[drill_string.rod]\nn_elements = 4\n[drill_string.bit]\nn_elements = 2\n\
                [drill_string.modes]\naxial = 7\nlateral = 6\nroll = 6\n";
    let sc = Scenario::from_toml_str(text, Path::new("small.toml"), &[]).expect("loads");
    DrillStringModel::new(&sc.drill_string).expect("builds with every DOF kept");
}

/// Number keys of different sections, each written as a dotted key at the top of a document.
const NUMBER_KEYS: &[&str] = &[
    "drill_string.time_step_s",
    "drill_string.rod.length_m",
    "drill_string.boundary.k_axial_n_per_m",
    "drilling.duration_s",
    "circuits.t_end_s",
    "circuits.params.feed.pump.bulk_modulus_pa",
    "percussion.rod_area_m2",
    "rock.m1_kg",
    "impact.duration_s",
];

#[test]
fn every_wrong_type_of_a_random_set_is_reported() {
    // Any subset of the keys with values of the wrong type: one error per key, each naming it.
    let config = Config {
        cases: 64,
        failure_persistence: None,
        ..Config::default()
    };
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &[9; 32]);
    let mut runner = TestRunner::new_with_rng(config, rng);
    let bad = prop::sample::select(vec!["\"x\"", "true", "[1.0]", "{ a = 1 }", "1979-05-27"]);
    let case =
        prop::sample::subsequence(NUMBER_KEYS, 1..=NUMBER_KEYS.len()).prop_flat_map(move |keys| {
            let n = keys.len();
            (Just(keys), prop::collection::vec(bad.clone(), n))
        });
    let result = runner.run(&case, |(keys, values)| {
        let text: String = keys
            .iter()
            .zip(&values)
            .map(|(k, v)| format!("{k} = {v}\n"))
            .collect();
        let e = Scenario::from_toml_str(&text, Path::new("types.toml"), &[])
            .expect_err("every value has the wrong type");
        let msg = e.to_string();
        prop_assert_eq!(msg.lines().count(), keys.len(), "{}", msg);
        for (i, k) in keys.iter().enumerate() {
            let want = format!("types.toml: line {}: key `{k}` = ", i + 1);
            prop_assert!(msg.contains(&want), "lacks `{}`:\n{}", want, msg);
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
}
