//! Shared helpers of the coupled-drill tests `control_*.rs` and `drilling.rs` (included by `#[path]`; no tests of
//! its own).
#![allow(dead_code)]

use tophammer::record::Recorder;
use tophammer::scenario::Scenario;
use tophammer::simulator::{Drill, DrillSummary};

/// The bundled scenario `scenarios/<name>` with `--set`-style overrides.
pub fn scenario(name: &str, overrides: &[&str]) -> Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scenario::load(&path, &o).unwrap()
}

/// The coupled drill of `sc`.
pub fn drill(sc: &Scenario) -> Drill {
    sc.drill().unwrap()
}

/// Runs `sc` with its `[controller]`, recording in memory.
pub fn run(sc: &Scenario) -> (DrillSummary, Recorder) {
    let mut rec = Recorder::in_memory();
    let (s, _) = sc.run(&mut rec, None, None, |_| {}).unwrap();
    (s, rec)
}
