//! `sweep.png` (written by `tophammer sweep` and `tophammer.sweep(out=...)`): the main summary values of a sweep against each varied key, one panel per
//! value, one line per combination of the other varied keys (`sweep_<key>.png` per key when
//! more than one key is varied); an SVG beside it with `output.svg`.

use std::path::Path;

use super::{Axes, Outcome};
use crate::error::SimError;
use crate::plot::{line_plot_and_svg, Figure, Panel, Series};

/// The summary values plotted: field of the run's summary, panel label with unit, scale.
const VALUES: [(&str, &str, f64); 4] = [
    (
        "penetration_rate_m_per_min",
        "penetration rate [m/min]",
        1.0,
    ),
    ("mean_rotation_speed_rpm", "rotation speed [rpm]", 1.0),
    (
        "percussion_work_per_blow_j",
        "percussion work per blow [J]",
        1.0,
    ),
    (
        "first_blow_reflected_fraction",
        "reflected at the bit, first blow [%]",
        100.0,
    ),
];

/// Whether `name` is a file [`plot_sweep`] writes (`sweep.png`, `sweep_<key>.svg`, ...).
pub fn is_sweep_plot(name: &str) -> bool {
    (name.starts_with("sweep.") || name.starts_with("sweep_"))
        && (name.ends_with(".png") || name.ends_with(".svg"))
}

/// The x of each value of a varied key: the number itself when every value is one, else its
/// index (then named in the axis label).
fn positions(key: &str, values: &[String]) -> (Vec<f64>, String) {
    let numbers: Option<Vec<f64>> = values.iter().map(|v| v.parse().ok()).collect();
    match numbers {
        Some(x) => (x, super::with_unit(key)),
        None => (
            (0..values.len()).map(|i| i as f64).collect(),
            format!("{key} [index: {}]", values.join(", ")),
        ),
    }
}

/// One curve: its legend and its points (x, value) sorted by x.
type Curve = (String, Vec<(f64, f64)>);

/// One curve ready to draw: its legend, x and y.
type Drawn = (String, Vec<f64>, Vec<f64>);

/// The curves of summary field `field` against axis `a`: one per combination of the other
/// axes' values; runs without a summary (failed, not started) are left out.
fn curves(
    axes: &Axes,
    a: usize,
    combos: &[Vec<String>],
    results: &[Outcome],
    (field, scale): (&str, f64),
) -> Vec<Curve> {
    let (x, _) = positions(&axes[a].0, &axes[a].1);
    let mut out: Vec<Curve> = Vec::new();
    for (c, r) in combos.iter().zip(results) {
        let Outcome::Ran(s) = r else { continue };
        let Some(y) = s[field].as_f64() else {
            continue;
        };
        let others: Vec<String> = (0..axes.len())
            .filter(|&j| j != a)
            .map(|j| format!("{}={}", axes[j].0, c[j]))
            .collect();
        let label = if others.is_empty() {
            field.to_string()
        } else {
            others.join(", ")
        };
        let xi = x[axes[a].1.iter().position(|v| *v == c[a]).unwrap_or(0)];
        match out.iter_mut().find(|(l, _)| *l == label) {
            Some((_, pts)) => pts.push((xi, y * scale)),
            None => out.push((label, vec![(xi, y * scale)])),
        }
    }
    for (_, pts) in &mut out {
        pts.sort_by(|p, q| p.0.total_cmp(&q.0));
    }
    out
}

/// Writes the sweep's figures into `out` (see the module doc), titled with `name` (the
/// scenario's, with the overrides common to every run: [`crate::run_folder::overridden_name`]).
pub fn plot_sweep(
    out: &Path,
    (name, svg): (&str, bool),
    axes: &Axes,
    combos: &[Vec<String>],
    results: &[Outcome],
) -> Result<(), SimError> {
    for (a, (key, values)) in axes.iter().enumerate() {
        let per_value: Vec<Vec<Drawn>> = VALUES
            .iter()
            .map(|&(f, _, s)| {
                curves(axes, a, combos, results, (f, s))
                    .into_iter()
                    .map(|(l, pts)| {
                        let (x, y) = pts.into_iter().unzip();
                        (l, x, y)
                    })
                    .collect()
            })
            .collect();
        let panels = VALUES
            .iter()
            .zip(&per_value)
            .map(|(&(_, label, _), cs)| Panel {
                y_label: label.to_string(),
                series: cs
                    .iter()
                    .map(|(l, x, y)| Series { label: l, x, y })
                    .collect(),
            })
            .collect();
        let x_label = positions(key, values).1;
        let fig = Figure::new(
            &format!("{name} sweep: summary against {key}"),
            &x_label,
            panels,
        );
        let name = if axes.len() == 1 {
            "sweep.png".to_string()
        } else {
            format!("sweep_{key}.png")
        };
        line_plot_and_svg(&out.join(name), svg, &fig)?;
    }
    Ok(())
}
