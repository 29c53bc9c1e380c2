//! Two-column data tables (`x`, `y`) given inline or as a CSV file, validated into a
//! piecewise-linear interpolant held at its ends.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{check_param, ConfigError, ModelError, Problems};

/// A table of rows `[x, y]`: inline (`{ rows = [[x, y], ...] }`) or a CSV file
/// (`{ csv_file = "path.csv" }`, two columns with a header naming their units, e.g.
/// `q_perc [m^3/s],f [Hz]`), replaced by its rows in [`Table::resolve_file`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Table {
    /// Rows `[x, y]`, x strictly increasing.
    Rows(#[serde(deserialize_with = "crate::signal::pairs")] Vec<[f64; 2]>),
    /// A CSV file; must be loaded before a model is built.
    CsvFile(PathBuf),
}

impl Table {
    /// Reads a two-column CSV table whose header units are `[x_unit]` and `[y_unit]`
    /// (e.g. `q_perc [m^3/s],f [Hz]`), so that a table in other units is refused.
    pub fn load_csv(path: &Path, x_unit: &str, y_unit: &str) -> Result<Table, ConfigError> {
        let parse_err = |message: String| ConfigError::Parse {
            path: path.to_path_buf(),
            message,
        };
        let mut rdr = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .from_path(path)
            .map_err(|e| parse_err(e.to_string()))?;
        let headers = rdr.headers().map_err(|e| parse_err(e.to_string()))?.clone();
        let unit_ok = |h: &str, u: &str| h.trim().ends_with(&format!("[{u}]"));
        if headers.len() != 2 || !unit_ok(&headers[0], x_unit) || !unit_ok(&headers[1], y_unit) {
            return Err(parse_err(format!(
                "expected two columns in [{x_unit}] and [{y_unit}], found the header `{}`",
                headers.iter().collect::<Vec<_>>().join(",")
            )));
        }
        let mut rows = Vec::new();
        for rec in rdr.records() {
            let rec = rec.map_err(|e| parse_err(e.to_string()))?;
            let line = rec.position().map_or(0, |p| p.line());
            let num = |j: usize| -> Result<f64, ConfigError> {
                rec[j]
                    .trim()
                    .parse::<f64>()
                    .map_err(|e| parse_err(format!("line {line}: column {}: {e}", j + 1)))
            };
            rows.push([num(0)?, num(1)?]);
        }
        Ok(Table::Rows(rows))
    }

    /// Replaces a `CsvFile` (relative paths against `base_dir`) by its rows.
    pub fn resolve_file(
        &mut self,
        base_dir: &Path,
        x_unit: &str,
        y_unit: &str,
    ) -> Result<(), ConfigError> {
        if let Table::CsvFile(p) = self {
            *self = Table::load_csv(&base_dir.join(p.as_path()), x_unit, y_unit)?;
        }
        Ok(())
    }
}

/// What a table's columns must satisfy.
pub(crate) struct TableRules<'a> {
    /// Parameter key, e.g. `percussion.frequency_hz_vs_flow_m3_per_s`.
    pub key: &'a str,
    /// Name of the x column in errors, e.g. `flow_m3_per_s`.
    pub x_name: &'a str,
    /// Name of the y column in errors.
    pub y_name: &'a str,
    /// Fewest rows.
    pub min_rows: usize,
}

/// A validated piecewise-linear interpolant, held constant outside its x range.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Interp {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
}

impl Interp {
    /// Validates a table: enough rows, finite, `x ≥ 0` strictly increasing, `y ≥ 0`.
    pub fn new(table: &Table, r: &TableRules) -> Result<Self, ModelError> {
        let rows = match table {
            Table::Rows(rows) => rows,
            Table::CsvFile(p) => {
                return Err(ModelError::ParamOutOfRange {
                    name: format!("{} ({})", r.key, p.display()),
                    value: f64::NAN,
                    allowed: "table file not loaded: call resolve_files first".to_string(),
                })
            }
        };
        let mut p = Problems::new();
        p.check(check_param(
            &format!("{} (number of rows)", r.key),
            rows.len() as f64,
            rows.len() >= r.min_rows,
            &format!("needs at least {} rows", r.min_rows),
        ));
        for (i, row) in rows.iter().enumerate() {
            let xn = format!("{}[{i}].{}", r.key, r.x_name);
            let yn = format!("{}[{i}].{}", r.key, r.y_name);
            p.check(check_param(
                &xn,
                row[0],
                row[0] >= 0.0,
                "must be finite and >= 0",
            ));
            p.check(check_param(
                &yn,
                row[1],
                row[1] >= 0.0,
                "must be finite and >= 0",
            ));
            if i > 0 {
                p.check(check_param(
                    &xn,
                    row[0],
                    row[0] > rows[i - 1][0],
                    &format!("must be greater than the previous row's {}", rows[i - 1][0]),
                ));
            }
        }
        p.finish()?;
        Ok(Self {
            x: rows.iter().map(|r| r[0]).collect(),
            y: rows.iter().map(|r| r[1]).collect(),
        })
    }

    /// Linear interpolation, held at the ends; no allocation.
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        let n = self.x.len();
        if x <= self.x[0] {
            return self.y[0];
        }
        if x >= self.x[n - 1] {
            return self.y[n - 1];
        }
        let k = self.x.partition_point(|&xi| xi <= x);
        let (x0, x1, y0, y1) = (self.x[k - 1], self.x[k], self.y[k - 1], self.y[k]);
        y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    }

    /// The largest y.
    pub fn max_y(&self) -> f64 {
        self.y.iter().copied().fold(0.0, f64::max)
    }
}
