//! The fully resolved scenario (`Scenario::resolved_toml`: every key, after `--set`, CSV
//! inputs inlined) reads back as the same scenario, for every bundled scenario: so a results
//! folder that carries it can be reproduced from it alone.

use std::path::{Path, PathBuf};

use tophammer::scenario::Scenario;

fn scenarios() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    v.sort();
    v
}

#[test]
fn the_resolved_scenario_reads_back_as_the_same_scenario() {
    let sets = vec!["drilling.duration_s=0.25".to_string()];
    for p in scenarios() {
        let sc = Scenario::load(&p, &sets).unwrap();
        let text = sc.resolved_toml();
        // read elsewhere: no file it names may be needed
        let back = Scenario::from_toml_str(&text, Path::new("/nonexistent/scenario.toml"), &[])
            .unwrap_or_else(|e| panic!("{}: the resolved text does not load: {e}", p.display()));
        assert!(
            back == sc,
            "{}: the resolved scenario reads back differently",
            p.display()
        );
        assert_eq!(
            back.resolved_toml(),
            text,
            "{}: not a fixed point",
            p.display()
        );
    }
}
