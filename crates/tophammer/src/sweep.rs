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
//! sweep.csv:     run,k1,k2,<summary fields...>,error   one row per combination
//! ```

use std::io::Write;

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
/// the run's name, its values, every field of the summary (the fields of the first summary,
/// as JSON numbers or booleans) and the error (empty, the error's text, or
/// `not started (interrupted)`).
pub fn write_table(
    w: impl Write,
    axes: &Axes,
    combos: &[Vec<String>],
    results: &[Outcome],
) -> Result<Counts, csv::Error> {
    let mut w = csv::Writer::from_writer(w);
    let mut header = vec!["run".to_string()];
    header.extend(axes.iter().map(|(k, _)| k.clone()));
    let fields: Vec<String> = results
        .iter()
        .find_map(|r| match r {
            Outcome::Ran(serde_json::Value::Object(o)) => Some(o.keys().cloned().collect()),
            _ => None,
        })
        .unwrap_or_default();
    header.extend(fields.iter().cloned());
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
                row.extend(fields.iter().map(|f| v[f].to_string()));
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
        assert_eq!(lines[0], "run,a,b,blows,interrupted,error");
        assert_eq!(lines[1], "run_0001,1,x,,,bad");
        assert_eq!(lines[5], "run_0005,2,y,3,true,");
        assert_eq!(lines[6], "run_0006,2,z,,,not started (interrupted)");
        let want = Counts {
            failed: 1,
            partial: 1,
            not_started: 4,
        };
        assert_eq!(n, want, "counts of failed, partial, not started");
    }
}
