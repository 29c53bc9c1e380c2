//! `tophammer compare DIR_A DIR_B [...] --out DIR`: the same channels of two or more results
//! folders in one figure (Fig. 7 style: the gauge strain; the drill group's feed speed, depth,
//! rotation speed), one curve per folder, and the differences of their summaries as a table
//! (printed, and written as `compare.csv`). The channels are read from the folders' CSV files.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;

use tophammer::impact::IMPACT_GROUP;
use tophammer::plot::{line_plot_and_svg, Figure, Panel, Series};
use tophammer::simulator::{drill_channel, gauge_channel, DrillRow, DRILL_GROUP, STRAIN_GROUP};
use tophammer::units::{M_PER_MIN, RPM};

use crate::estimate::read_columns;

/// One curve ready to draw: its legend, x and y.
type Drawn = (String, Vec<f64>, Vec<f64>);

/// `tophammer compare`.
#[derive(Args)]
pub struct CompareArgs {
    /// The results folders (of `run` or `impact`), two or more; the first is the reference.
    #[arg(required = true, num_args = 2..)]
    dirs: Vec<PathBuf>,
    /// The folder for `compare.png` and `compare.csv`.
    #[arg(long)]
    out: PathBuf,
    /// Replace an earlier comparison in `--out`.
    #[arg(long)]
    overwrite: bool,
    /// Also write `compare.svg`.
    #[arg(long)]
    svg: bool,
}

/// One compared channel: the groups whose CSV file may hold it (the first found), its column
/// header (`name [unit]`, from the library's channel declarations), the panel label with unit,
/// and the scale from SI to that unit.
struct Compared {
    groups: &'static [&'static str],
    column: String,
    label: &'static str,
    scale: f64,
}

/// The channels compared: the gauge strain (of a run or an impact), the drill group's feed
/// speed, depth and rotation speed.
fn compared() -> [Compared; 4] {
    let drill = |name: &str, label, scale| {
        let (_, unit) = DrillRow::CHANNELS
            .iter()
            .find(|(n, _)| *n == name)
            .expect("a drill-group channel");
        Compared {
            groups: &[DRILL_GROUP],
            column: format!("{name} [{unit}]"),
            label,
            scale,
        }
    };
    [
        Compared {
            groups: &[STRAIN_GROUP, IMPACT_GROUP],
            column: format!("{} [-]", gauge_channel(0, "strain")),
            label: "gauge 0 strain [1e-6]",
            scale: 1e6,
        },
        drill(drill_channel::feed_v, "feed speed [m/min]", 1.0 / M_PER_MIN),
        drill(drill_channel::depth, "depth [m]", 1.0),
        drill(
            drill_channel::rotation_speed,
            "rotation speed [rpm]",
            1.0 / RPM,
        ),
    ]
}

/// The CSV file of `dir` holding `column` among those of `groups`, if any.
fn file_with(dir: &Path, groups: &[&str], column: &str) -> Option<PathBuf> {
    groups
        .iter()
        .map(|g| dir.join(format!("{g}.csv")))
        .find(|p| {
            csv::Reader::from_path(p)
                .and_then(|mut r| r.headers().cloned())
                .is_ok_and(|h| h.iter().any(|c| c.trim() == column))
        })
}

/// The numeric fields of a folder's `summary.json`, in its order.
fn summary(dir: &Path) -> Result<Vec<(String, f64)>> {
    // the library names it record::results_dir::SUMMARY_FILE, not exported
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("{}: no summary", path.display()))?;
    let v: serde_json::Value = serde_json::from_str(&text)?;
    let fields = v.as_object().context("summary.json is not an object")?;
    Ok(fields
        .iter()
        .filter_map(|(k, x)| x.as_f64().map(|x| (k.clone(), x)))
        .collect())
}

/// The name of a folder in legends and table headers.
fn label(dir: &Path) -> String {
    dir.file_name()
        .map_or_else(|| dir.display().to_string(), |n| n.to_string_lossy().into())
}

/// Writes the summaries' table (each folder's value, then its difference to the first) to
/// `out/compare.csv` and prints it.
fn table(dirs: &[PathBuf], out: &Path) -> Result<()> {
    let sums: Vec<Vec<(String, f64)>> = dirs.iter().map(|d| summary(d)).collect::<Result<_>>()?;
    let names: Vec<String> = dirs.iter().map(|d| label(d)).collect();
    let mut header = vec!["quantity".to_string()];
    header.extend(names.iter().cloned());
    header.extend(names[1..].iter().map(|n| format!("{n} - {}", names[0])));
    let mut w = csv::Writer::from_path(out.join("compare.csv"))?;
    w.write_record(&header)?;
    outln!("{}", header.join("  "));
    for (key, a) in &sums[0] {
        let values: Option<Vec<f64>> = sums
            .iter()
            .map(|s| s.iter().find(|(k, _)| k == key).map(|(_, x)| *x))
            .collect();
        let Some(values) = values else { continue };
        let mut row = vec![key.clone()];
        row.extend(values.iter().map(|x| format!("{x}")));
        row.extend(values[1..].iter().map(|x| format!("{}", x - a)));
        outln!("{}", row.join("  "));
        w.write_record(&row)?;
    }
    w.flush()?;
    Ok(())
}

/// `tophammer compare`.
pub fn compare(a: &CompareArgs) -> Result<()> {
    // per channel, the file of each folder that holds it, when every folder does
    let channels = compared();
    let common: Vec<(usize, Vec<PathBuf>)> = channels
        .iter()
        .enumerate()
        .filter_map(|(i, c)| {
            let f: Option<Vec<PathBuf>> = a
                .dirs
                .iter()
                .map(|d| file_with(d, c.groups, &c.column))
                .collect();
            f.map(|f| (i, f))
        })
        .collect();
    if common.is_empty() {
        let has: Vec<String> = a
            .dirs
            .iter()
            .map(|d| {
                let cs: Vec<&str> = channels
                    .iter()
                    .filter(|c| file_with(d, c.groups, &c.column).is_some())
                    .map(|c| c.column.as_str())
                    .collect();
                format!("{} has [{}]", d.display(), cs.join(", "))
            })
            .collect();
        anyhow::bail!(
            "the folders have no compared channel in common (gauge strain, feed speed, depth, \
             rotation speed; from their CSV files): {}",
            has.join("; ")
        );
    }
    let done = a.out.join("compare.csv");
    anyhow::ensure!(
        a.overwrite || !done.exists(),
        "--out {}: holds an earlier comparison; pass --overwrite to replace it",
        a.out.display()
    );
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let mut data: Vec<Vec<Drawn>> = Vec::new();
    for (i, files) in &common {
        let c = &channels[*i];
        let mut curves = Vec::new();
        for (d, f) in a.dirs.iter().zip(files) {
            let rows = read_columns(f, &["t [s]", &c.column])?;
            let (t, y) = rows.iter().map(|r| (r[0], r[1] * c.scale)).unzip();
            curves.push((label(d), t, y));
        }
        data.push(curves);
    }
    let panels = common
        .iter()
        .zip(&data)
        .map(|((i, _), curves)| Panel {
            y_label: channels[*i].label.to_string(),
            series: curves
                .iter()
                .map(|(l, x, y)| Series { label: l, x, y })
                .collect(),
        })
        .collect();
    let names: Vec<String> = a.dirs.iter().map(|d| label(d)).collect();
    let fig = Figure::new(&format!("compare: {}", names.join(" vs ")), "t [s]", panels);
    line_plot_and_svg(&a.out.join("compare.png"), a.svg, &fig)?;
    table(&a.dirs, &a.out)?;
    outln!("comparison in {}", a.out.display());
    Ok(())
}
