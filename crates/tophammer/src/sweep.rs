//! Sweeps: one coupled run per combination of varied scenario keys, and the table of their
//! summaries (`sweep.csv`). The command line (`tophammer sweep`) and the Python bindings
//! (`tophammer.sweep`, in process or on a Dask cluster) both build their combinations and
//! write their table here, so the table is the same whoever ran the runs, and however many
//! at a time.
//!
//! ```text
//! axes:          [(k1, [a, b]), (k2, [x, y])]
//! combinations:  (a, x), (a, y), (b, x), (b, y)        first key slowest
//! run names:     run_0001 ... run_0004                 in combination order
//! sweep.csv:     run,k1 [u1],k2 [u2],<summary fields [unit]...>,error
//!                one row per combination; the varied keys in the order given, then every
//!                field of DrillSummary in its declared order (that of summary.json)
//! ```
//!
//! The unit of a varied key or a summary field is read from its name's suffix ([`unit_of`]:
//! `_m` m, `_s` s, `_pa` Pa, `_n_s_per_m` N s/m, ...), the naming rule of every scenario key
//! and summary field; `-` for a name without one (a count, a fraction, a flag, a valve command).

use std::io::Write;

use serde::de::{Deserialize, Deserializer, IgnoredAny, MapAccess, Visitor};

use crate::simulator::DrillSummary;

pub mod plot;

/// The file name of the table of all summaries.
pub const TABLE: &str = "sweep.csv";

/// Each varied key with its values (as TOML value text, the text of a `--set key=value`), in
/// the order given.
pub type Axes = Vec<(String, Vec<String>)>;

/// The values of `list` split at the commas outside brackets, braces and quotes, so that an
/// array or inline table is one value: `[1, 2],[3, 4]` gives `[1, 2]` and `[3, 4]`.
pub fn split_values(list: &str) -> Vec<String> {
    let (mut out, mut cur, mut depth, mut quote) = (Vec::new(), String::new(), 0i32, None);
    for ch in list.chars() {
        match (quote, ch) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '"' | '\'') => quote = Some(ch),
            (None, '[' | '{') => depth += 1,
            (None, ']' | '}') => depth -= 1,
            (None, ',') if depth == 0 => {
                out.push(cur.trim().to_string());
                cur.clear();
                continue;
            }
            _ => {}
        }
        cur.push(ch);
    }
    out.push(cur.trim().to_string());
    out
}

/// Every combination of the varied values, first key slowest.
pub fn combinations(axes: &Axes) -> Vec<Vec<String>> {
    let mut out = vec![Vec::new()];
    for (_, values) in axes {
        out = out
            .into_iter()
            .flat_map(|c| {
                values.iter().map(move |v| {
                    let mut c = c.clone();
                    c.push(v.clone());
                    c
                })
            })
            .collect();
    }
    out
}

/// The `key=value` overrides of one combination (after the base overrides).
pub fn overrides(axes: &Axes, combination: &[String]) -> Vec<String> {
    axes.iter()
        .zip(combination)
        .map(|((k, _), v)| format!("{k}={v}"))
        .collect()
}

pub use crate::units::unit_of;

/// `name [unit]`, the header of a CSV column.
pub fn with_unit(name: &str) -> String {
    format!("{name} [{}]", unit_of(name))
}

/// The fields of [`DrillSummary`] in their declared order (that of `summary.json`), read from
/// its serialisation, so that the order is declared once, by the struct.
pub fn summary_fields() -> Vec<String> {
    struct Keys(Vec<String>);
    struct KeysVisitor;
    impl<'de> Visitor<'de> for KeysVisitor {
        type Value = Keys;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a JSON object")
        }
        fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Keys, A::Error> {
            let mut keys = Vec::new();
            while let Some((k, IgnoredAny)) = map.next_entry::<String, IgnoredAny>()? {
                keys.push(k);
            }
            Ok(Keys(keys))
        }
    }
    impl<'de> Deserialize<'de> for Keys {
        fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            d.deserialize_map(KeysVisitor)
        }
    }
    let text = serde_json::to_string(&DrillSummary::default())
        .expect("a struct of numbers and a flag always serialises");
    serde_json::from_str::<Keys>(&text)
        .expect("serde_json reads what it wrote")
        .0
}

/// The name of run `i` (0-based) of a sweep: its folder and its row, `run_0001` first.
pub fn run_name(i: usize) -> String {
    format!("run_{:04}", i + 1)
}

/// How one run of a sweep ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Its summary as JSON (complete, or partial when interrupted).
    Ran(serde_json::Value),
    /// It failed, with the error's text.
    Failed(String),
    /// An interrupt came before it started.
    NotStarted,
}

/// Runs of a sweep that failed, were interrupted (partial) and were not started.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counts {
    /// Runs that failed.
    pub failed: usize,
    /// Runs interrupted (their summary says `interrupted`).
    pub partial: usize,
    /// Runs not started.
    pub not_started: usize,
}

/// Writes the table of a sweep to `w`: one row per combination, in combination order, with
/// the run's name, its values, every field of the summary ([`summary_fields`], as JSON
/// numbers or booleans; empty for a run without a summary) and the error (empty, the error's
/// text, or `not started (interrupted)`). The header gives each value and field its unit
/// ([`with_unit`]).
pub fn write_table(
    w: impl Write,
    axes: &Axes,
    combos: &[Vec<String>],
    results: &[Outcome],
) -> Result<Counts, csv::Error> {
    let mut w = csv::Writer::from_writer(w);
    let mut header = vec!["run".to_string()];
    header.extend(axes.iter().map(|(k, _)| with_unit(k)));
    let fields = summary_fields();
    header.extend(fields.iter().map(|f| with_unit(f)));
    header.push("error".into());
    w.write_record(&header)?;
    let mut counts = Counts::default();
    for (i, (c, r)) in combos.iter().zip(results).enumerate() {
        let mut row = vec![run_name(i)];
        row.extend(c.iter().cloned());
        let blank = || fields.iter().map(|_| String::new());
        match r {
            Outcome::Ran(v) => {
                counts.partial += usize::from(v["interrupted"] == serde_json::Value::Bool(true));
                row.extend(
                    fields
                        .iter()
                        .map(|f| v.get(f).map_or(String::new(), |x| x.to_string())),
                );
                row.push(String::new());
            }
            Outcome::Failed(e) => {
                counts.failed += 1;
                row.extend(blank());
                row.push(e.clone());
            }
            Outcome::NotStarted => {
                counts.not_started += 1;
                row.extend(blank());
                row.push("not started (interrupted)".into());
            }
        }
        w.write_record(&row)?;
    }
    w.flush()?;
    Ok(counts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vary_values_split_at_top_level_commas_only() {
        assert_eq!(split_values("4e6, 5e6"), ["4e6", "5e6"]);
        assert_eq!(
            split_values("[0.5, 1.0],[2.0]"),
            ["[0.5, 1.0]", "[2.0]"],
            "arrays are whole values"
        );
        assert_eq!(
            split_values("{ steps = [[0, 1], [1, 2]] },\"a,b\""),
            ["{ steps = [[0, 1], [1, 2]] }", "\"a,b\""]
        );
        assert_eq!(
            split_values("1,"),
            ["1", ""],
            "an empty value stays visible"
        );
    }

    #[test]
    fn combinations_run_the_first_key_slowest_and_the_table_keeps_their_order() {
        let axes: Axes = vec![
            ("a".into(), vec!["1".into(), "2".into()]),
            ("b".into(), vec!["x".into(), "y".into(), "z".into()]),
        ];
        let c = combinations(&axes);
        assert_eq!(c.len(), 6, "2 x 3 combinations");
        assert_eq!(c[1], ["1", "y"]);
        assert_eq!(c[3], ["2", "x"]);
        assert_eq!(overrides(&axes, &c[5]), ["a=2", "b=z"]);
        let ran = Outcome::Ran(serde_json::json!({"blows": 3, "interrupted": true}));
        let mut results = vec![Outcome::NotStarted; 6];
        results[0] = Outcome::Failed("bad".into());
        results[4] = ran;
        let mut out = Vec::new();
        let n = write_table(&mut out, &axes, &c, &results).unwrap();
        let text = String::from_utf8(out).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        let header: Vec<&str> = lines[0].split(',').collect();
        let fields = summary_fields();
        assert_eq!(
            header[..3],
            ["run", "a [-]", "b [-]"],
            "run, then the varied keys"
        );
        assert_eq!(
            header.len(),
            3 + fields.len() + 1,
            "every summary field, then error"
        );
        assert_eq!(header.last(), Some(&"error"));
        let blows = header.iter().position(|h| *h == "blows [-]").unwrap();
        let cells = |l: &str| l.split(',').map(String::from).collect::<Vec<_>>();
        let (r1, r5, r6) = (cells(lines[1]), cells(lines[5]), cells(lines[6]));
        assert_eq!(r1[..3], ["run_0001", "1", "x"]);
        assert_eq!(r1.last().unwrap(), "bad", "a failed run's error");
        assert_eq!(r5[..3], ["run_0005", "2", "y"]);
        assert_eq!(r5[blows], "3", "the summary's value under its field");
        assert_eq!(r5[header.len() - 2], "true", "interrupted, the last field");
        assert_eq!(r5[4], "", "a field the summary lacks is empty");
        assert_eq!(r6.last().unwrap(), "not started (interrupted)");
        let want = Counts {
            failed: 1,
            partial: 1,
            not_started: 4,
        };
        assert_eq!(n, want, "counts of failed, partial, not started");
    }

    /// The rows `| \`field\` | unit | meaning |` of the table of `summary.json` in
    /// docs/scenario.md: the fields in the documented order, each with its documented unit.
    fn documented_summary() -> Vec<(String, String)> {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/scenario.md");
        let text = std::fs::read_to_string(path).unwrap();
        let start = text
            .find("`summary.json` (the fields of `DrillSummary`)")
            .expect("the summary table in docs/scenario.md");
        text[start..]
            .lines()
            .skip_while(|l| !l.starts_with("| `"))
            .take_while(|l| l.starts_with("| `"))
            .map(|l| {
                let cells: Vec<&str> = l.split('|').map(str::trim).collect();
                (cells[1].trim_matches('`').to_string(), cells[2].to_string())
            })
            .collect()
    }

    #[test]
    fn the_summary_columns_follow_the_documented_order_and_units() {
        // Two declarations checked against each other: the struct (its fields, their
        // suffixes) and the documented table; any difference is a defect of one.
        let documented = documented_summary();
        let code: Vec<(String, String)> = summary_fields()
            .into_iter()
            .map(|f| {
                let unit = unit_of(&f).to_string();
                (f, unit)
            })
            .collect();
        assert_eq!(
            code, documented,
            "summary fields with units: measured (code) against expected (docs/scenario.md)"
        );
    }

    #[test]
    fn the_unit_of_a_key_is_read_from_its_suffix() {
        for (key, unit) in [
            ("drill_string.boundary.d_axial_n_s_per_m", "N s/m"),
            ("drill_string.boundary.k_axial_n_per_m", "N/m"),
            ("drilling.duration_s", "s"),
            ("rock_profile.transition_m", "m"),
            ("percussion.flow_m3_per_s", "m^3/s"),
            ("drilling.commands.rotation_valve", "-"),
            ("penetration_rate_m_per_min", "m/min"),
        ] {
            assert_eq!(unit_of(key), unit, "unit of {key}");
        }
        assert_eq!(with_unit("drilling.duration_s"), "drilling.duration_s [s]");
    }
}
