//! Time signals shared by every subsystem: commands, percussion flow and pressure, rock
//! schedules.
//!
//! A [`Signal`] is a constant, a list of steps `[[t, value], ...]` (the value of the last step
//! with `t_i ≤ t`; the first value before the first step), a time series `[[t, value], ...]`
//! interpolated linearly and held at its ends, or a CSV file that [`Signal::resolve_file`]
//! replaces by a series before use. In TOML:
//!
//! ```toml
//! feed_valve = 0.5                       # a bare number: the same as { constant = 0.5 }
//! feed_valve = { constant = 0.5 }
//! feed_valve = { steps = [[0.0, 0.0], [0.2, 0.5]] }
//! q_perc_m3_per_s = { series = [[0.0, 0.0], [1.0, 1.33e-3]] }
//! p_perc_pa = { csv_file = "measured_pressure.csv" }
//! ```
//!
//! A signal is always written back in the table form (`{ constant = 0.5 }`).
//!
//! # CSV time series
//!
//! The file has a header row and then one row per sample, `t,value`; lines starting with `#`
//! are comments. The rules, each refused with an error naming the file and the line:
//!
//! - the header has exactly two columns: `t [s]`, then a value column whose name ends with the
//!   unit the key expects, in brackets. The unit follows from the key's suffix:
//!
//!   ```text
//!   key suffix     unit       example header
//!   _pa            [Pa]       t [s],p_perc [Pa]
//!   _m3_per_s      [m^3/s]    t [s],q_perc [m^3/s]
//!   _n             [N]        t [s],force [N]
//!   _nm            [N m]      t [s],torque [N m]
//!   anything else  [-]        t [s],value [-]     (valves, multipliers)
//!   ```
//!
//!   A file in other units (`[bar]`, `[l/min]`) is refused: convert it to SI first.
//! - every field is a number; `NaN` and `inf` are refused;
//! - times strictly increase: a repeated or an earlier time stamp is refused (steps are written
//!   as two close samples, not as a repeated time);
//! - at least one row.
//!
//! Gaps (a long interval between two samples) are not errors: the value is interpolated
//! linearly across the gap, held at the first value before the first sample and at the last
//! value after the last one.
//!
//! [`Signal::value_at`] does not allocate: steps are scanned, series are searched by bisection.

use std::path::{Path, PathBuf};

use serde::de::{Deserializer, MapAccess, Visitor};
use serde::{Deserialize, Serialize};

use crate::error::{check_param, ConfigError, ModelError, Problems};

/// A time signal. Read from a bare number (a constant) or a one-key table; written as a
/// one-key table.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Signal {
    /// A constant value.
    Constant(f64),
    /// Steps `[t [s], value]`, times non-decreasing.
    Steps(Vec<[f64; 2]>),
    /// A time series `[t [s], value]`, times increasing, linearly interpolated.
    Series(Vec<[f64; 2]>),
    /// A CSV file with header `t [s],<name> [<unit>]` (module doc); replaced by a `Series` in
    /// [`Signal::resolve_file`].
    CsvFile(PathBuf),
}

/// The table form of a signal as read: exactly one key must be given.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SignalTable {
    constant: Option<f64>,
    #[serde(default, deserialize_with = "some_pairs")]
    steps: Option<Vec<[f64; 2]>>,
    #[serde(default, deserialize_with = "some_pairs")]
    series: Option<Vec<[f64; 2]>>,
    csv_file: Option<PathBuf>,
}

/// Reads rows `[[a, b], ...]`, refusing a row of any other length with its index and values
/// (serde's `[f64; 2]` alone would take the first two values of a longer row and drop the
/// rest without a word). For `#[serde(deserialize_with = ...)]` on signal and table rows.
pub(crate) fn pairs<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<[f64; 2]>, D::Error> {
    Vec::<Vec<f64>>::deserialize(d)?
        .into_iter()
        .enumerate()
        .map(|(i, r)| {
            <[f64; 2]>::try_from(r.as_slice()).map_err(|_| {
                serde::de::Error::custom(format!(
                    "row {i} = {r:?} has {} values; each row is a pair [t, value] (or [x, y])",
                    r.len()
                ))
            })
        })
        .collect()
}

fn some_pairs<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<[f64; 2]>>, D::Error> {
    pairs(d).map(Some)
}

const SIGNAL_FORMS: &str = "a number, or a table with one key: `{ constant = v }`, \
                            `{ steps = [[t, v], ...] }`, `{ series = [[t, v], ...] }` or \
                            `{ csv_file = \"path.csv\" }`";

struct SignalVisitor;

impl<'de> Visitor<'de> for SignalVisitor {
    type Value = Signal;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str(SIGNAL_FORMS)
    }

    fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Signal, E> {
        Ok(Signal::Constant(v))
    }

    fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Signal, E> {
        Ok(Signal::Constant(v as f64))
    }

    fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Signal, E> {
        Ok(Signal::Constant(v as f64))
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Signal, A::Error> {
        let t = SignalTable::deserialize(serde::de::value::MapAccessDeserializer::new(map))?;
        let given = [
            t.constant.is_some(),
            t.steps.is_some(),
            t.series.is_some(),
            t.csv_file.is_some(),
        ];
        if given.iter().filter(|&&g| g).count() != 1 {
            return Err(serde::de::Error::custom(format!(
                "a signal table needs exactly one key; expected {SIGNAL_FORMS}"
            )));
        }
        Ok(if let Some(v) = t.constant {
            Signal::Constant(v)
        } else if let Some(s) = t.steps {
            Signal::Steps(s)
        } else if let Some(s) = t.series {
            Signal::Series(s)
        } else {
            Signal::CsvFile(t.csv_file.unwrap_or_default())
        })
    }
}

impl<'de> Deserialize<'de> for Signal {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(SignalVisitor)
    }
}

/// The unit a CSV value column must carry for a signal read into `key` (module doc): from the
/// key's suffix ([`crate::units::unit_of`]), `-` when the suffix names no unit.
pub fn unit_for_key(key: &str) -> &'static str {
    crate::units::unit_of(key)
}

impl Default for Signal {
    fn default() -> Self {
        Signal::Constant(0.0)
    }
}

impl Signal {
    /// The value at time `t` \[s\]. A `CsvFile` not yet loaded gives NaN (rejected by
    /// [`Signal::validate`]).
    pub fn value_at(&self, t: f64) -> f64 {
        match self {
            Signal::Constant(v) => *v,
            Signal::Steps(s) => {
                let mut v = s.first().map_or(0.0, |e| e[1]);
                for e in s {
                    if e[0] <= t {
                        v = e[1];
                    } else {
                        break;
                    }
                }
                v
            }
            Signal::Series(s) => {
                let (Some(first), Some(last)) = (s.first(), s.last()) else {
                    return 0.0;
                };
                if t <= first[0] {
                    return first[1];
                }
                if t >= last[0] {
                    return last[1];
                }
                let k = s.partition_point(|e| e[0] <= t);
                let (a, b) = (s[k - 1], s[k]);
                a[1] + (b[1] - a[1]) * (t - a[0]) / (b[0] - a[0])
            }
            Signal::CsvFile(_) => f64::NAN,
        }
    }

    /// Checks that times are ordered (non-decreasing for steps, increasing for a series), that
    /// every value is finite and that no file is left unloaded. `name` names the signal in the
    /// error.
    pub fn validate(&self, name: &str) -> Result<(), ModelError> {
        let check = |s: &Vec<[f64; 2]>, strict: bool| -> Result<(), ModelError> {
            check_param(
                &format!("{name} (number of points)"),
                0.0,
                !s.is_empty(),
                "needs at least one point [t, value]; for a fixed value write a number",
            )?;
            // Finite first, so that a NaN time is named as such, at its own point.
            for (i, e) in s.iter().enumerate() {
                check_param(
                    &format!("{name} time of point {i}"),
                    e[0],
                    true,
                    "must be finite",
                )?;
                check_param(
                    &format!("{name} value of point {i}"),
                    e[1],
                    true,
                    "must be finite",
                )?;
            }
            for (i, w) in s.windows(2).enumerate() {
                let ok = if strict {
                    w[1][0] > w[0][0]
                } else {
                    w[1][0] >= w[0][0]
                };
                let order = if strict { "increase" } else { "not decrease" };
                check_param(
                    &format!("{name} time of point {}", i + 1),
                    w[1][0],
                    ok,
                    &format!("times must {order}: the previous point is at {} s", w[0][0]),
                )?;
            }
            Ok(())
        };
        match self {
            Signal::Constant(v) => check_param(name, *v, true, "must be finite"),
            Signal::Steps(s) => check(s, false),
            Signal::Series(s) => check(s, true),
            Signal::CsvFile(p) => Err(ModelError::ParamOutOfRange {
                name: format!("{name} ({})", p.display()),
                value: f64::NAN,
                allowed: "time-series file not loaded: call Signal::resolve_file (or the \
                          owner's resolve_files)"
                    .to_string(),
            }),
        }
    }

    /// Checks every value the signal can take against `ok` (e.g. `|v| v > 0.0` for a
    /// multiplier), after [`Signal::validate`]; `allowed` says what is allowed.
    pub fn validate_values(
        &self,
        name: &str,
        ok: impl Fn(f64) -> bool,
        allowed: &str,
    ) -> Result<(), ModelError> {
        self.validate(name)?;
        let values: &[[f64; 2]] = match self {
            Signal::Constant(v) => return check_param(name, *v, ok(*v), allowed),
            Signal::Steps(s) | Signal::Series(s) => s,
            Signal::CsvFile(_) => &[],
        };
        // every bad point, each with its time
        let mut p = Problems::new();
        for (i, e) in values.iter().enumerate() {
            if !ok(e[1]) {
                let key = format!("{name} value of point {i} (t = {} s)", e[0]);
                p.check(check_param(&key, e[1], false, allowed));
            }
        }
        p.finish()
    }

    /// Reads a CSV time series for the key `key`: header `t [s]` and one value column in the
    /// unit [`unit_for_key`] gives, finite numbers, strictly increasing times (module doc).
    pub fn load_csv(path: &Path, key: &str) -> Result<Signal, ConfigError> {
        let parse_err = |message: String| ConfigError::Parse {
            path: path.to_path_buf(),
            message: format!("time series for `{key}`: {message}"),
        };
        let unit = unit_for_key(key);
        let mut rdr = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .from_path(path)
            .map_err(|e| parse_err(e.to_string()))?;
        let headers = rdr.headers().map_err(|e| parse_err(e.to_string()))?.clone();
        let unit_tag = format!("[{unit}]");
        if headers.len() != 2
            || headers[0].trim() != "t [s]"
            || !headers[1].trim().ends_with(&unit_tag)
        {
            return Err(parse_err(format!(
                "line 1: expected the header `t [s],<name> {unit_tag}` (two columns, the value \
                 in {unit_tag} as the key's suffix asks), found `{}`",
                headers.iter().collect::<Vec<_>>().join(",")
            )));
        }
        // every bad line is reported (up to MAX_REPORTED), not only the first
        const MAX_REPORTED: usize = 20;
        let mut s: Vec<[f64; 2]> = Vec::new();
        let mut bad: Vec<String> = Vec::new();
        let mut n_bad = 0usize;
        for rec in rdr.records() {
            let rec = match rec {
                Ok(r) => r,
                Err(e) => {
                    n_bad += 1;
                    bad.push(e.to_string());
                    continue;
                }
            };
            let line = rec.position().map_or(0, |p| p.line());
            let num = |j: usize| -> Result<f64, String> {
                let text = rec[j].trim();
                let v = text
                    .parse::<f64>()
                    .map_err(|e| format!("line {line}: column {}: `{text}`: {e}", j + 1))?;
                if v.is_finite() {
                    Ok(v)
                } else {
                    Err(format!(
                        "line {line}: column {}: `{text}` is not finite (NaN and inf are \
                         refused)",
                        j + 1
                    ))
                }
            };
            let row = match (num(0), num(1)) {
                (Ok(t), Ok(v)) => [t, v],
                (a, b) => {
                    n_bad += 1;
                    bad.extend([a.err(), b.err()].into_iter().flatten());
                    continue;
                }
            };
            if let Some(prev) = s.last() {
                if row[0] <= prev[0] {
                    n_bad += 1;
                    bad.push(format!(
                        "line {line}: t = {} s is not after the previous row's t = {} s \
                         (times must strictly increase: no repeated or unsorted time stamps)",
                        row[0], prev[0]
                    ));
                    continue;
                }
            }
            s.push(row);
        }
        if !bad.is_empty() {
            let more = bad.len().saturating_sub(MAX_REPORTED);
            bad.truncate(MAX_REPORTED);
            let mut msg = format!("{n_bad} bad row(s): {}", bad.join("; "));
            if more > 0 {
                msg.push_str(&format!("; and {more} more"));
            }
            return Err(parse_err(msg));
        }
        if s.is_empty() {
            return Err(parse_err("no data rows: at least one row is needed".into()));
        }
        Ok(Signal::Series(s))
    }

    /// Replaces a `CsvFile` (a relative path is taken against `base_dir`) by the `Series` it
    /// holds, checked for the key `key` (its unit, see [`unit_for_key`]); other variants are
    /// left as they are.
    pub fn resolve_file(&mut self, base_dir: &Path, key: &str) -> Result<(), ConfigError> {
        if let Signal::CsvFile(p) = self {
            let full = base_dir.join(p.as_path());
            *self = Signal::load_csv(&full, key)?;
        }
        Ok(())
    }

    /// Appends the times of a `Steps` signal to `out` (where a runner must split its
    /// exchange intervals so that steps act exactly when given).
    pub fn step_times(&self, out: &mut Vec<f64>) {
        if let Signal::Steps(s) = self {
            out.extend(s.iter().map(|e| e[0]));
        }
    }

    /// Appends the times of a `Steps` or `Series` signal's points to `out`: between them the
    /// signal is constant or linear, so its extremes over any span are at these times or the
    /// span's ends (a `CsvFile` is a `Series` once resolved).
    pub fn breakpoint_times(&self, out: &mut Vec<f64>) {
        if let Signal::Steps(s) | Signal::Series(s) = self {
            out.extend(s.iter().map(|e| e[0]));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_hold_the_last_value_and_series_interpolate() {
        let s = Signal::Steps(vec![[0.5, 1.0], [1.0, -1.0]]);
        let got = [0.0, 0.5, 0.99, 1.0, 2.0].map(|t| s.value_at(t));
        assert_eq!(
            got,
            [1.0, 1.0, 1.0, -1.0, -1.0],
            "steps at 0, 0.5, 0.99, 1, 2 s"
        );
        let s = Signal::Series(vec![[0.0, 0.0], [2.0, 4.0], [3.0, 0.0]]);
        // 0.25 * 4 = 1 and 2.5 → 2 are exact in binary floating point
        assert_eq!(s.value_at(0.5), 1.0, "series at 0.5 s");
        assert_eq!(s.value_at(2.5), 2.0, "series at 2.5 s");
        assert_eq!(
            [s.value_at(-1.0), s.value_at(9.0)],
            [0.0, 0.0],
            "held at ends"
        );
    }

    #[test]
    fn validation_names_the_signal_and_the_bad_value() {
        let e = Signal::Series(vec![[1.0, 0.0], [0.5, 1.0]])
            .validate("rock.k_multiplier")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("rock.k_multiplier time") && e.contains("0.5"),
            "{e}"
        );
        let e = Signal::Steps(vec![[0.0, f64::NAN]])
            .validate("q")
            .unwrap_err()
            .to_string();
        assert!(e.contains("q value") && e.contains("NaN"), "{e}");
        let e = Signal::Series(vec![[0.0, 1.0], [1.0, -0.2]])
            .validate_values("m", |v| v > 0.0, "must be > 0")
            .unwrap_err()
            .to_string();
        assert!(e.contains("-0.2") && e.contains("must be > 0"), "{e}");
        // every bad point is reported, each with its index and time
        let e = Signal::Steps(vec![[0.0, 2.0], [0.1, 0.5], [0.2, 3.0], [0.3, -1.5]])
            .validate_values("v", |v| (-1.0..=1.0).contains(&v), "must be in [-1, 1]")
            .unwrap_err()
            .to_string();
        for part in [
            "point 0 (t = 0 s)",
            "point 2 (t = 0.2 s)",
            "point 3 (t = 0.3 s)",
        ] {
            assert!(e.contains(part), "{part} missing: {e}");
        }
        assert!(!e.contains("point 1"), "{e}");
        assert!(Signal::CsvFile("a.csv".into()).validate("x").is_err());
    }

    #[test]
    fn csv_file_resolves_to_a_series() {
        let dir = std::env::temp_dir().join(format!("tophammer_signal_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("s.csv"), "t [s],value [-]\n0,1\n0.5,3\n").unwrap();
        let mut s = Signal::CsvFile("s.csv".into());
        s.resolve_file(&dir, "feed_valve").unwrap();
        assert_eq!(s, Signal::Series(vec![[0.0, 1.0], [0.5, 3.0]]));
        std::fs::write(dir.join("bad.csv"), "t [s],value [-]\n0,x\n").unwrap();
        let e = Signal::CsvFile("bad.csv".into())
            .resolve_file(&dir, "feed_valve")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2: column 2"), "{e}");
        // every bad line, not only the first
        std::fs::write(
            dir.join("bad3.csv"),
            "t [s],value [-]\n0,1\n0.1,x\n0.2,NaN\n0.3,2\n0.25,1\n0.4,1\n",
        )
        .unwrap();
        let e = Signal::CsvFile("bad3.csv".into())
            .resolve_file(&dir, "feed_valve")
            .unwrap_err()
            .to_string();
        for part in [
            "3 bad row(s)",
            "line 3: column 2",
            "line 4: column 2",
            "line 6: t = 0.25",
        ] {
            assert!(e.contains(part), "{part} missing: {e}");
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}
