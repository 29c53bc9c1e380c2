//! docs/fmu.md lists every variable of the paper scenario's FMU with its value reference, and
//! names no variable the FMU does not have.

use std::path::Path;

use tophammer::scenario::Scenario;
use tophammer_fmu::variables::variables;

#[test]
fn docs_fmu_lists_every_variable_with_its_value_reference() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let sc = Scenario::load(&root.join("scenarios/paper.toml"), &[]).expect("paper scenario");
    let vars = variables(&sc).expect("variables");
    let doc = std::fs::read_to_string(root.join("docs/fmu.md")).expect("docs/fmu.md");
    for v in &vars {
        let row = format!("| `{}` | {} |", v.name, v.vr);
        assert!(doc.contains(&row), "docs/fmu.md has no row `{row}`");
    }
    let rows = doc
        .lines()
        .filter(|l| {
            l.starts_with("| `")
                && l.split('|')
                    .nth(2)
                    .is_some_and(|c| c.trim().parse::<u32>().is_ok())
        })
        .count();
    assert_eq!(
        rows,
        vars.len(),
        "rows of the variables table against the FMU's variables"
    );
}
