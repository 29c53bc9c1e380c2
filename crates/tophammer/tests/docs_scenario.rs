//! `docs/scenario.md` is kept true to the code by these tests:
//!
//! - every leaf key of the default scenario (and of the optional keys the default leaves out)
//!   appears in the document as `` `dotted.key` ``; a new section or field fails here until it
//!   is documented, and the message lists what is missing;
//! - every row of the document's key tables names a key that exists, and its default column
//!   holds the default the code really has;
//! - every ```` ```toml ```` example in the document is a valid (partial) scenario and every
//!   `--set` example in a ```` ```sh ```` block applies to the default scenario;
//! - every bundled `scenarios/*.toml` loads with `Scenario::load`, and so does the output of
//!   `tophammer defaults`.
//!
//! Leaves: numbers, strings, booleans and arrays of values; a table that is one value of an
//! enum (a command `Signal` such as `{ constant = 0.0 }`, a percussion `Table` such as
//! `{ rows = [[0.0, 0.0]] }`, or the `impact.pulse` shape) counts as one leaf, its key itself.
//! An array of tables (`[[rock_profile.layers]]`) is a section repeated: its keys are written
//! `rock_profile.layers[].from_m`, with the defaults of one element.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use tophammer::hydraulics::runner::Signal;
use tophammer::impact::PulseSpec;
use tophammer::percussion::Table;
use tophammer::scenario::Scenario;

/// The workspace root (the crate is `crates/tophammer`).
fn root() -> PathBuf {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    manifest
        .ancestors()
        .nth(2)
        .expect("the crate lies two levels below the workspace root")
        .to_path_buf()
}

fn doc_path() -> PathBuf {
    root().join("docs/scenario.md")
}

fn doc_text() -> String {
    let p = doc_path();
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("reading {}: {e}", p.display()))
}

fn to_table(sc: &Scenario) -> toml::Table {
    toml::Table::try_from(sc).expect("a Scenario serialises to a TOML table")
}

/// Whether `t` is one value of an enum-typed key rather than a section of keys.
fn is_enum_value(t: &toml::Table) -> bool {
    let v = toml::Value::Table(t.clone());
    v.clone().try_into::<Signal>().is_ok()
        || v.clone().try_into::<Table>().is_ok()
        || v.try_into::<PulseSpec>().is_ok()
}

/// The tables of a non-empty array whose every element is a table (an array of tables).
fn array_of_tables(v: &toml::Value) -> Option<Vec<&toml::Table>> {
    let a = v.as_array()?;
    let tables: Vec<&toml::Table> = a.iter().filter_map(toml::Value::as_table).collect();
    (!a.is_empty() && tables.len() == a.len()).then_some(tables)
}

/// Collects `dotted.path -> value`. With `into_enums` false, enum values are leaves and only
/// leaves are collected; with it true, every table and every key inside enum values is too.
/// The elements of an array of tables are walked under `path[]` (the array itself is collected
/// only with `into_enums`).
fn walk(prefix: &str, t: &toml::Table, into_enums: bool, out: &mut BTreeMap<String, toml::Value>) {
    for (k, v) in t {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(sub) if into_enums => {
                out.insert(path.clone(), v.clone());
                walk(&path, sub, into_enums, out);
            }
            toml::Value::Table(sub) if !is_enum_value(sub) => walk(&path, sub, into_enums, out),
            _ if array_of_tables(v).is_some() => {
                if into_enums {
                    out.insert(path.clone(), v.clone());
                }
                for sub in array_of_tables(v).expect("checked") {
                    walk(&format!("{path}[]"), sub, into_enums, out);
                }
            }
            _ => {
                out.insert(path, v.clone());
            }
        }
    }
}

/// The default scenario with its optional keys (omitted when unset) given values, so that they
/// have to be documented too.
fn default_with_optional_keys() -> Scenario {
    let mut sc = Scenario::default();
    for seg in [&mut sc.drill_string.rod, &mut sc.drill_string.bit] {
        seg.area_moment_m4 = Some(seg.polar_moment_m4 / 2.0);
    }
    let b = sc.drill_string.boundary;
    sc.rock_profile = sc.rock_profile.resolved(&b);
    sc.impact.piston = Some(Default::default());
    sc.percussion.piston = Some(Default::default());
    sc
}

/// Every key that must be documented: the leaves, enum values counted as one.
fn required_keys() -> BTreeMap<String, toml::Value> {
    let mut out = BTreeMap::new();
    walk(
        "",
        &to_table(&default_with_optional_keys()),
        false,
        &mut out,
    );
    out
}

/// Every key a scenario may hold, including sections, the fields of each pulse shape and the
/// optional keys; values are the defaults where the default scenario has the key.
fn known_keys() -> (BTreeMap<String, toml::Value>, BTreeMap<String, toml::Value>) {
    let mut defaults = BTreeMap::new();
    walk("", &to_table(&Scenario::default()), true, &mut defaults);
    let mut known = defaults.clone();
    let mut variants = vec![default_with_optional_keys()];
    for pulse in [
        PulseSpec::Table {
            points: vec![[0.0, 0.0], [1e-4, 1.0]],
        },
        PulseSpec::TableFile {
            path: "pulse.csv".into(),
        },
    ] {
        let mut sc = Scenario::default();
        sc.impact.pulse = pulse;
        variants.push(sc);
    }
    for sc in &variants {
        walk("", &to_table(sc), true, &mut known);
    }
    (known, defaults)
}

/// One row of a key table: `| `key` | unit | default | allowed | meaning |`.
struct Row {
    line: usize,
    key: String,
    default_cell: String,
}

/// `a.b_c.d`, where a part may end in `[]` (an element of an array of tables).
fn is_dotted_key(s: &str) -> bool {
    s.contains('.')
        && s.split('.').all(|p| {
            let p = p.strip_suffix("[]").unwrap_or(p);
            !p.is_empty()
                && p.chars()
                    .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
        })
}

/// The header of a key table.
const KEY_TABLE_HEADER: [&str; 5] = ["key", "unit", "default", "allowed", "meaning"];

/// The rows of the key tables (tables headed by [`KEY_TABLE_HEADER`]) that name a dotted key;
/// other tables (file names such as `drilling.png`, summary fields) are not key rows.
fn key_rows(doc: &str) -> Vec<Row> {
    let mut rows = Vec::new();
    let mut in_key_table = false;
    let mut previous_was_table = false;
    for (i, line) in doc.lines().enumerate() {
        let l = line.trim();
        if !l.starts_with('|') {
            previous_was_table = false;
            continue;
        }
        let cells: Vec<&str> = l.trim_matches('|').split('|').map(str::trim).collect();
        if !previous_was_table {
            // the first line of a table is its header
            in_key_table = cells == KEY_TABLE_HEADER;
            previous_was_table = true;
            continue;
        }
        if !in_key_table {
            continue;
        }
        let Some(key) = cells
            .first()
            .and_then(|c| c.strip_prefix('`'))
            .and_then(|c| c.strip_suffix('`'))
        else {
            continue;
        };
        if !is_dotted_key(key) {
            continue;
        }
        assert!(
            cells.len() >= 5,
            "docs/scenario.md line {}: key row `{key}` has {} cells, expected 5 \
             (key | unit | default | allowed | meaning)",
            i + 1,
            cells.len()
        );
        rows.push(Row {
            line: i + 1,
            key: key.to_string(),
            default_cell: cells[2].to_string(),
        });
    }
    rows
}

/// The first `` `...` `` token of a cell.
fn first_code(cell: &str) -> Option<&str> {
    let start = cell.find('`')? + 1;
    let len = cell[start..].find('`')?;
    Some(&cell[start..start + len])
}

fn parse_value(text: &str) -> Option<toml::Value> {
    toml::from_str::<toml::Table>(&format!("v = {text}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
}

/// Whether a documented value matches the code's, numbers to the digits the document writes.
fn same_value(doc: &toml::Value, code: &toml::Value) -> bool {
    use toml::Value as V;
    let num = |v: &V| match v {
        V::Float(x) => Some(*x),
        V::Integer(i) => Some(*i as f64),
        _ => None,
    };
    match (doc, code) {
        (V::Array(a), V::Array(b)) => {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| same_value(x, y))
        }
        (V::Table(a), V::Table(b)) => {
            a.len() == b.len()
                && a.iter()
                    .all(|(k, x)| b.get(k).is_some_and(|y| same_value(x, y)))
        }
        _ => match (num(doc), num(code)) {
            (Some(x), Some(y)) => {
                // rtol: the document writes defaults to 6 significant digits (rounding error at
                // most 5e-6 relative). atol: below the smallest nonzero default (1e-13 s), so a
                // zero default must be written as zero and others are judged relatively.
                let (rtol, atol) = (1e-5, 1e-20);
                (x - y).abs() <= atol + rtol * x.abs().max(y.abs())
            }
            _ => doc == code,
        },
    }
}

#[test]
fn every_scenario_key_is_documented() {
    let doc = doc_text();
    let keys = required_keys();
    assert!(
        keys.len() > 100,
        "the walk found only {} keys in the default scenario: the walk is broken",
        keys.len()
    );
    let missing: Vec<&str> = keys
        .keys()
        .filter(|k| !doc.contains(&format!("`{k}`")))
        .map(String::as_str)
        .collect();
    assert!(
        missing.is_empty(),
        "{} of {} scenario keys are not documented in {} (add a row `| `key` | unit | default | \
         allowed | meaning |` to the section's table):\n  {}",
        missing.len(),
        keys.len(),
        doc_path().display(),
        missing.join("\n  ")
    );
}

#[test]
fn documented_keys_exist_and_their_defaults_match_the_code() {
    let doc = doc_text();
    let rows = key_rows(&doc);
    let (known, defaults) = known_keys();
    let mut problems = Vec::new();
    for r in &rows {
        if !known.contains_key(&r.key) {
            problems.push(format!(
                "line {}: `{}` is not a scenario key (renamed or removed?)",
                r.line, r.key
            ));
            continue;
        }
        let documented = first_code(&r.default_cell);
        match (defaults.get(&r.key), documented) {
            (Some(code), Some(text)) => match parse_value(text) {
                Some(v) if same_value(&v, code) => {}
                Some(_) => problems.push(format!(
                    "line {}: `{}` default documented as `{text}`, the code has `{code}`",
                    r.line, r.key
                )),
                None => problems.push(format!(
                    "line {}: `{}` default `{text}` is not a TOML value",
                    r.line, r.key
                )),
            },
            (Some(code), None) => problems.push(format!(
                "line {}: `{}` has default `{code}` in the code; write it in backticks in the \
                 default column",
                r.line, r.key
            )),
            (None, Some(text)) => problems.push(format!(
                "line {}: `{}` has no default in the code (optional key or another pulse \
                 shape) but the document gives `{text}`",
                r.line, r.key
            )),
            (None, None) => {}
        }
    }
    assert!(
        rows.len() > 100,
        "found only {} key rows in {}: the table format changed?",
        rows.len(),
        doc_path().display()
    );
    assert!(
        problems.is_empty(),
        "{} problems in {}:\n  {}",
        problems.len(),
        doc_path().display(),
        problems.join("\n  ")
    );
}

/// The bodies of the fenced blocks of one language.
fn fenced_blocks(doc: &str, lang: &str) -> Vec<(usize, String)> {
    let mut blocks = Vec::new();
    let mut current: Option<(usize, String)> = None;
    for (i, line) in doc.lines().enumerate() {
        let l = line.trim_start();
        match &mut current {
            None if l.strip_prefix("```") == Some(lang) => current = Some((i + 1, String::new())),
            Some(_) if l.starts_with("```") => blocks.extend(current.take()),
            Some((_, body)) => {
                body.push_str(line);
                body.push('\n');
            }
            None => {}
        }
    }
    blocks
}

/// The `--set` arguments of a shell block, with `'...'` and `"..."` quoting removed.
fn set_arguments(block: &str) -> Vec<String> {
    let mut words = Vec::new();
    let mut word = String::new();
    let mut in_word = false;
    let mut quote: Option<char> = None;
    for c in block.chars() {
        match quote {
            Some(q) if c == q => quote = None,
            Some(_) => word.push(c),
            None if c == '\'' || c == '"' => {
                quote = Some(c);
                in_word = true;
            }
            None if c.is_whitespace() || c == '\\' => {
                if in_word {
                    words.push(std::mem::take(&mut word));
                    in_word = false;
                }
            }
            None => {
                word.push(c);
                in_word = true;
            }
        }
    }
    if in_word {
        words.push(word);
    }
    words
        .windows(2)
        .filter(|w| w[0] == "--set")
        .map(|w| w[1].clone())
        .collect()
}

#[test]
fn examples_in_the_document_are_valid() {
    let doc = doc_text();
    let path = doc_path();
    let toml_blocks = fenced_blocks(&doc, "toml");
    assert!(
        !toml_blocks.is_empty(),
        "no ```toml examples found in the document"
    );
    for (line, body) in &toml_blocks {
        // Loaded as a scenario file in docs/: structure, files (relative to docs/) and ranges.
        if let Err(e) = Scenario::from_toml_str(body, &path, &[]) {
            panic!("docs/scenario.md: the toml example at line {line} does not load: {e}");
        }
    }
    let defaults =
        toml::to_string_pretty(&Scenario::default()).expect("the default scenario serialises");
    let mut n_sets = 0;
    for (line, body) in fenced_blocks(&doc, "sh") {
        for set in set_arguments(&body) {
            n_sets += 1;
            if let Err(e) = Scenario::from_toml_str(&defaults, &path, std::slice::from_ref(&set)) {
                panic!(
                    "docs/scenario.md: `--set {set}` (sh block at line {line}) does not apply \
                     to the default scenario: {e}"
                );
            }
        }
    }
    assert!(
        n_sets >= 4,
        "expected --set examples of numbers, strings, arrays and inline tables; found {n_sets}"
    );
}

#[test]
fn bundled_scenarios_and_the_defaults_output_load() {
    let dir = root().join("scenarios");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("reading {}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no scenarios in {}", dir.display());
    let failures: Vec<String> = files
        .iter()
        .filter_map(|p| Scenario::load(p, &[]).err().map(|e| e.to_string()))
        .collect();
    assert!(
        failures.is_empty(),
        "{} of {} bundled scenarios do not load:\n  {}",
        failures.len(),
        files.len(),
        failures.join("\n  ")
    );
    // What `tophammer defaults` prints must be a scenario that loads back to the defaults.
    let text =
        toml::to_string_pretty(&Scenario::default()).expect("the default scenario serialises");
    let back = Scenario::from_toml_str(&text, &dir.join("defaults.toml"), &[])
        .unwrap_or_else(|e| panic!("the defaults output does not load: {e}"));
    assert!(
        back == Scenario::default(),
        "the defaults output loads to a different scenario than Scenario::default()"
    );
}
