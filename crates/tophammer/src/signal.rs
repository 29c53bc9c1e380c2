//! Time signals shared by every subsystem: commands, percussion flow and pressure, rock
//! schedules.
//!
//! A [`Signal`] is a constant, a list of steps `[[t, value], ...]` (the value of the last step
//! with `t_i ≤ t`; the first value before the first step), a time series `[[t, value], ...]`
//! interpolated linearly and held at its ends, or a CSV file with columns `t [s]`, `value [-]`
//! that [`Signal::resolve_file`] replaces by a series before use. In TOML:
//!
//! ```toml
//! feed_valve = { constant = 0.5 }
//! feed_valve = { steps = [[0.0, 0.0], [0.2, 0.5]] }
//! q_perc_m3_per_s = { series = [[0.0, 0.0], [1.0, 1.33e-3]] }
//! p_perc_pa = { csv_file = "measured_pressure.csv" }
//! ```
//!
//! [`Signal::value_at`] does not allocate: steps are scanned, series are searched by bisection.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{check_param, ConfigError, ModelError};

/// A time signal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Signal {
    /// A constant value.
    Constant(f64),
    /// Steps `[t [s], value]`, times non-decreasing.
    Steps(Vec<[f64; 2]>),
    /// A time series `[t [s], value]`, times increasing, linearly interpolated.
    Series(Vec<[f64; 2]>),
    /// A CSV file with header `t [s],value [-]`; replaced by a `Series` in
    /// [`Signal::resolve_file`].
    CsvFile(PathBuf),
}

impl Default for Signal {
    fn default() -> Self {
        Signal::Constant(0.0)
    }
}

impl Signal {
    /// The value at time `t` [s]. A `CsvFile` not yet loaded gives NaN (rejected by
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
            for w in s.windows(2) {
                let ok = if strict {
                    w[1][0] > w[0][0]
                } else {
                    w[1][0] >= w[0][0]
                };
                check_param(&format!("{name} time"), w[1][0], ok, "times must increase")?;
            }
            for e in s {
                check_param(&format!("{name} value"), e[1], true, "must be finite")?;
                check_param(&format!("{name} time"), e[0], true, "must be finite")?;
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
        for e in values {
            check_param(&format!("{name} value"), e[1], ok(e[1]), allowed)?;
        }
        Ok(())
    }

    /// Reads a CSV time series with columns `t [s]`, `value [-]`.
    pub fn load_csv(path: &Path) -> Result<Signal, ConfigError> {
        let parse_err = |message: String| ConfigError::Parse {
            path: path.to_path_buf(),
            message,
        };
        let mut rdr = csv::Reader::from_path(path).map_err(|e| parse_err(e.to_string()))?;
        let headers = rdr.headers().map_err(|e| parse_err(e.to_string()))?.clone();
        if headers.len() != 2 || headers[0].trim() != "t [s]" {
            return Err(parse_err(format!(
                "expected the header `t [s],value [-]`, found `{}`",
                headers.iter().collect::<Vec<_>>().join(",")
            )));
        }
        let mut s = Vec::new();
        for (i, rec) in rdr.records().enumerate() {
            let rec = rec.map_err(|e| parse_err(e.to_string()))?;
            let num = |j: usize| -> Result<f64, ConfigError> {
                rec[j]
                    .trim()
                    .parse::<f64>()
                    .map_err(|e| parse_err(format!("line {}: column {}: {e}", i + 2, j + 1)))
            };
            s.push([num(0)?, num(1)?]);
        }
        Ok(Signal::Series(s))
    }

    /// Replaces a `CsvFile` (a relative path is taken against `base_dir`) by the `Series` it
    /// holds; other variants are left as they are.
    pub fn resolve_file(&mut self, base_dir: &Path) -> Result<(), ConfigError> {
        if let Signal::CsvFile(p) = self {
            let full = base_dir.join(p.as_path());
            *self = Signal::load_csv(&full)?;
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
        assert!(Signal::CsvFile("a.csv".into()).validate("x").is_err());
    }

    #[test]
    fn csv_file_resolves_to_a_series() {
        let dir = std::env::temp_dir().join(format!("tophammer_signal_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("s.csv"), "t [s],value [-]\n0,1\n0.5,3\n").unwrap();
        let mut s = Signal::CsvFile("s.csv".into());
        s.resolve_file(&dir).unwrap();
        assert_eq!(s, Signal::Series(vec![[0.0, 1.0], [0.5, 3.0]]));
        std::fs::write(dir.join("bad.csv"), "t [s],value [-]\n0,x\n").unwrap();
        let e = Signal::CsvFile("bad.csv".into())
            .resolve_file(&dir)
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2: column 2"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
