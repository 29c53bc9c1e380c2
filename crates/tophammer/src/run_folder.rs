//! The results folder of a coupled run, as `tophammer run` writes it: the recorded groups
//! (CSV, NPZ, MAT), `summary.json`, the plots of Figs. 8-10 and `status.json` last. The
//! command line and the Python bindings both write it through [`Scenario::run_into_folder`],
//! so their folders hold the same files, bit for bit (the wall-clock times of `status.json`
//! aside).

use serde::Serialize;

use crate::control::{MeasurementId, COMMAND_CHANNELS};
use crate::error::SimError;
use crate::plot::{
    column_series, line_plot_and_svg, line_plot_streamed_and_svg, Figure, Panel, Series,
    StreamedPanel,
};
use crate::record::{Columns, ResultsDir, RunStatus, StopFlag};
use crate::scenario::Scenario;
use crate::scenario_use::ScenarioUse;
use crate::simulator::{
    drill_channel, gauge_channel, motion_channel, motion_channels, strain_channel, Drill,
    DrillSummary, MotionRow, CONTROL_GROUP, DRILL_GROUP, STRAIN_GROUP,
};
use crate::units::display_unit;

/// Ends a run's results folder: `failed` with the error (of the run, or of writing
/// `summary.json`), or the summary (`summary.json` when `write_summary`), the plots (drawn by
/// `plot` from the recorded columns, before `status.json` is written) then `partial` (when
/// `stopped` says the run was interrupted, with the time reached; `interrupted_by` names what
/// stopped it, e.g. `SIGINT`) or `complete`. A folder is never left saying `running`, unless
/// even the failed status cannot be written (the error says so).
pub fn finish_run<S: Serialize>(
    mut dir: ResultsDir,
    result: Result<S, SimError>,
    stopped: impl Fn(&S) -> (bool, f64),
    interrupted_by: &str,
    plot: impl FnOnce(&Columns) -> Result<(), SimError>,
    write_summary: bool,
) -> Result<S, SimError> {
    let result = result.and_then(|s| {
        if write_summary {
            dir.write_summary(&s)?;
        }
        Ok(s)
    });
    let summary = match result {
        Ok(s) => s,
        Err(e) => return Err(fail_folder(dir, e)),
    };
    let (interrupted, t) = stopped(&summary);
    let status = if interrupted {
        RunStatus::Partial {
            reason: format!("interrupted by {interrupted_by} at t = {t} s"),
        }
    } else {
        RunStatus::Complete
    };
    dir.finish_with(status, plot)?;
    Ok(summary)
}

/// Ends the results folder of a run that failed with `e` as `failed`; the error to report (with
/// the finishing error when that failed too, e.g. a full disk, said once when it is the same).
pub fn fail_folder(dir: ResultsDir, e: SimError) -> SimError {
    let error = e.to_string();
    let path = dir.path().to_path_buf();
    match dir.finish(RunStatus::Failed {
        error: error.clone(),
    }) {
        Err(f) if !f.to_string().contains(&error) => SimError::Output {
            path,
            source: std::io::Error::other(format!(
                "{error}; then finishing the results failed: {f}"
            )),
        },
        Err(f) => f,
        Ok(_) => e,
    }
}

/// How many overrides a run's name shows before `+N more`.
const NAMED_OVERRIDES: usize = 3;
/// The longest override a run's name shows whole \[chars\]; a longer one ends in `...`.
const OVERRIDE_CHARS: usize = 40;

/// The name of a run in its console line and plot titles: the scenario's `name`, and, when
/// `overrides` (the `key=value` texts of `--set`, and of `--vary` in a sweep) changed it, the
/// overrides too, so that an overridden run is never taken for the scenario's own:
///
/// ```text
/// paper                                                     no override
/// paper (overridden: drilling.duration_s=0.5)               one
/// paper (overridden: a=1, b=2, c=3 +2 more)                 more than three
/// ```
///
/// Overrides of `[output]` (which files are written) change nothing the run computes and are
/// not named: the plots of a run with `output.csv=false` are those of the run with CSV.
pub fn overridden_name(name: &str, overrides: &[String]) -> String {
    let overrides: Vec<&String> = overrides
        .iter()
        .filter(|o| !o.trim_start().starts_with("output."))
        .collect();
    if overrides.is_empty() {
        return name.to_string();
    }
    let shown: Vec<String> = overrides
        .iter()
        .take(NAMED_OVERRIDES)
        .map(|o| {
            let o = o.trim();
            if o.chars().count() > OVERRIDE_CHARS {
                let head: String = o.chars().take(OVERRIDE_CHARS - 3).collect();
                format!("{head}...")
            } else {
                o.to_string()
            }
        })
        .collect();
    let more = match overrides.len().saturating_sub(NAMED_OVERRIDES) {
        0 => String::new(),
        n => format!(" +{n} more"),
    };
    format!("{name} (overridden: {}{more})", shown.join(", "))
}

impl Scenario {
    /// Creates the results folder `path` of `command` ([`ResultsDir::create_with`], with this
    /// scenario's output formats) and writes into it, first, `scenario.toml`: the resolved
    /// scenario named `name` ([`Scenario::resolved_toml_for`]) from which the command writes
    /// the same files again. A folder whose scenario cannot be written is left `failed`.
    pub fn create_results_dir(
        &self,
        path: impl AsRef<std::path::Path>,
        overwrite: bool,
        command: ScenarioUse,
        name: &str,
    ) -> Result<ResultsDir, SimError> {
        let mut dir = ResultsDir::create_with(path, overwrite, self.output.clone())?;
        match dir.write_scenario(&self.resolved_toml_for(command, name)) {
            Ok(()) => Ok(dir),
            Err(e) => Err(fail_folder(dir, e)),
        }
    }

    /// The coupled run of [`Scenario::run_on`] recorded into `dir`, which it finishes
    /// ([`finish_run`]): `summary.json`, the plots titled with `name` (when `plots`; the
    /// sweep's runs have none) and `status.json`. `interrupted_by()` names what raised `stop`
    /// when the run was interrupted; `read` gets the recorded columns before they are closed
    /// (e.g. to copy them into memory).
    #[allow(clippy::too_many_arguments)]
    pub fn run_into_folder<S: crate::drill_string::StringModel>(
        &self,
        drill: &Drill<S>,
        mut dir: ResultsDir,
        (name, plots): (&str, bool),
        stop: Option<&StopFlag>,
        interrupted_by: impl FnOnce() -> String,
        progress: impl FnMut(f64),
        read: impl FnOnce(&Columns) -> Result<(), SimError>,
    ) -> Result<DrillSummary, SimError> {
        let result = self
            .run_on(drill, dir.recorder(), None, stop, progress)
            .map(|(s, _)| s);
        let out = dir.path().to_path_buf();
        let by = if result.as_ref().is_ok_and(|s| s.interrupted) {
            interrupted_by()
        } else {
            String::new()
        };
        finish_run(
            dir,
            result,
            |s| (s.interrupted, s.simulated_s),
            &by,
            |c| {
                read(c)?;
                if plots {
                    plot_drill(c, &out, name, self.output.svg)?;
                }
                Ok(())
            },
            true,
        )
    }
}

/// The plots of `tophammer run` in `out`: `drilling.png` (Fig. 10), `stress_wave_run.png`
/// (Fig. 8) and `impact_cycle.png` (Fig. 9, one impact cycle: from the third-last to the
/// second-last blow start; drawn when three blows started), titled with `name`; with `svg`
/// (`output.svg`), an SVG beside each.
pub fn plot_drill(
    cols: &Columns,
    out: &std::path::Path,
    name: &str,
    svg: bool,
) -> Result<(), SimError> {
    let rpm = 60.0 / (2.0 * std::f64::consts::PI);
    // A panel of one drill-group channel (scaled by `s`) against time.
    let drill = |y_label: &str, label: &str, y: &'static str, s: f64| StreamedPanel {
        y_label: y_label.to_string(),
        series: vec![column_series(cols, DRILL_GROUP, label, y, (1.0, s), None)],
    };
    let (k, d) = (drill_channel::rock_k_axial, drill_channel::rock_d_axial);
    line_plot_streamed_and_svg(
        &out.join("drilling.png"),
        svg,
        &format!("{name}: plunger position and velocity, rotation speed (Fig. 10)"),
        "t [s]",
        vec![
            drill(
                "position [m]",
                "feed cylinder x",
                drill_channel::feed_x,
                1.0,
            ),
            drill(
                "velocity [m/min]",
                "feed cylinder v",
                drill_channel::feed_v,
                60.0,
            ),
            drill(
                "rotation [rpm]",
                "motor speed",
                drill_channel::rotation_speed,
                rpm,
            ),
            drill("boundary d [MN s/m]", "d_x", d, 1e-6),
        ],
    )?;
    let gauge = &gauge_channel(0, "stress");
    let stress = |scale_x: f64, window| StreamedPanel {
        y_label: "gauge stress [MPa]".into(),
        series: vec![column_series(
            cols,
            STRAIN_GROUP,
            "gauge 0",
            gauge,
            (scale_x, 1e-6),
            window,
        )],
    };
    line_plot_streamed_and_svg(
        &out.join("stress_wave_run.png"),
        svg,
        &format!("{name}: stress wave during drilling and the boundary values (Fig. 8)"),
        "t [s]",
        vec![
            stress(1.0, None),
            drill("boundary k [MN/m]", "k_x", k, 1e-6),
            drill("boundary d [MN s/m]", "d_x", d, 1e-6),
        ],
    )?;
    let starts = last_blow_starts(cols)?;
    let has_motion = cols.has(STRAIN_GROUP, motion_channel::bit);
    if let [(i0, t0), (i1, _), _] = starts[..] {
        line_plot_streamed_and_svg(
            &out.join("impact_cycle.png"),
            svg,
            &format!("{name}: one impact cycle (Fig. 9)"),
            "time since the blow [ms]",
            vec![stress(1e3, Some((i0..i1, t0)))],
        )?;
    }
    if has_motion {
        if let [i0, i1] = last_strikes(cols)?[..] {
            plot_blow(cols, out, (name, svg), i0..i1)?;
        }
    }
    if cols.sample_count(CONTROL_GROUP).is_some() {
        plot_control(cols, out, name, svg)?;
    }
    Ok(())
}

/// The rows of the `strain` group where the last two blows struck: the first row whose
/// percussion force turns positive after the `drill` group's blow count (sampled at interval
/// starts) last rose twice, from the sample before each rise on (a piston's contact flickers
/// within its blow: the force's own turns are not blows). Fewer than two: fewer struck.
fn last_strikes(cols: &Columns) -> Result<Vec<u64>, SimError> {
    let (mut rises, mut before) = (Vec::new(), None::<(f64, f64)>);
    cols.for_each_row(DRILL_GROUP, &["t", drill_channel::percussion_blows], |r| {
        if let Some((t, _)) = before.filter(|b| r[1] > b.1) {
            rises.push(t);
        }
        before = Some((r[0], r[1]));
        Ok(())
    })?;
    let from = &rises[rises.len().saturating_sub(2)..];
    let (mut rows, mut i, mut f_before) = (Vec::new(), 0u64, None::<f64>);
    cols.for_each_row(
        STRAIN_GROUP,
        &["t", strain_channel::percussion_force],
        |r| {
            let next = from.get(rows.len());
            if next.is_some_and(|&t| r[0] >= t) && f_before.is_some_and(|b| b <= 0.0) && r[1] > 0.0
            {
                rows.push(i);
            }
            (i, f_before) = (i + 1, Some(r[1]));
            Ok(())
        },
    )?;
    Ok(rows)
}

/// One blow's rows of the `strain` group (`rows`: its indices): time, the bit-rock force and
/// the motion channels ([`MotionRow`]; the piston's when recorded), column by column.
fn blow_rows(cols: &Columns, rows: std::ops::Range<u64>) -> Result<Vec<Vec<f64>>, SimError> {
    let mut names = vec!["t", strain_channel::bit_boundary_force];
    names.extend(motion_channels(MotionRow::N).iter().map(|(n, _)| *n));
    names.retain(|n| cols.has(STRAIN_GROUP, n));
    let mut data = vec![Vec::new(); names.len()];
    let mut i = 0u64;
    cols.for_each_row(STRAIN_GROUP, &names, |r| {
        if rows.contains(&i) {
            data.iter_mut().zip(r).for_each(|(c, v)| c.push(*v));
        }
        i += 1;
        Ok(())
    })?;
    Ok(data)
}

/// `blow_loop.png` (the bit-rock force against the bit's penetration below the hole bottom
/// at the blow's start, with the permanent indentation the blow left) and `hammer_motion.png`
/// (the piston's, the shank's, the bit's and the body's positions from the body's at the
/// blow's start, against the time since the blow) of the blow in `rows` of the `strain`
/// group, titled with `name`; with `svg` an SVG beside each.
fn plot_blow(
    cols: &Columns,
    out: &std::path::Path,
    (name, svg): (&str, bool),
    rows: std::ops::Range<u64>,
) -> Result<(), SimError> {
    let d = blow_rows(cols, rows)?;
    let [t, force, bit, bottom, shank, body, ..] = &d[..] else {
        return Ok(());
    };
    let (Some(&t0), Some(&h0), Some(&h1), Some(&r0)) =
        (t.first(), bottom.first(), bottom.last(), body.first())
    else {
        return Ok(());
    };
    let mm = |v: &[f64], from: f64| v.iter().map(|x| (x - from) * 1e3).collect::<Vec<_>>();
    let (u, f_kn) = (
        mm(bit, h0),
        force.iter().map(|f| f * 1e-3).collect::<Vec<_>>(),
    );
    let label = format!(
        "bit-rock force (permanent indentation {:.4} mm)",
        (h1 - h0) * 1e3
    );
    let fig = Figure::new(
        &format!("{name}: force-penetration loop of one blow"),
        "penetration below the hole bottom [mm]",
        vec![Panel {
            y_label: "force [kN]".into(),
            series: vec![Series {
                label: &label,
                x: &u,
                y: &f_kn,
            }],
        }],
    );
    line_plot_and_svg(&out.join("blow_loop.png"), svg, &fig)?;
    let ms: Vec<f64> = t.iter().map(|x| (x - t0) * 1e3).collect();
    let (shank, bit, body) = (mm(shank, r0), mm(bit, r0), mm(body, r0));
    let piston = d.get(6).map(|p| mm(p, r0));
    let mut top = vec![
        Series {
            label: "shank (drill end)",
            x: &ms,
            y: &shank,
        },
        Series {
            label: "bit",
            x: &ms,
            y: &bit,
        },
    ];
    if let Some(p) = piston.as_ref() {
        top.insert(
            0,
            Series {
                label: "piston (impact face)",
                x: &ms,
                y: p,
            },
        );
    }
    let fig = Figure::new(
        &format!("{name}: piston, shank and body motion over one blow"),
        "time since the blow [ms]",
        vec![
            Panel {
                y_label: "position [mm]".into(),
                series: top,
            },
            Panel {
                y_label: "body position [mm]".into(),
                series: vec![Series {
                    label: "rock-drill body",
                    x: &ms,
                    y: &body,
                }],
            },
        ],
    );
    line_plot_and_svg(&out.join("hammer_motion.png"), svg, &fig)
}

/// `control.png` of a run with a controller in the loop (the `control` group,
/// [`crate::simulator::control_channels`]): a panel per set point with what the controller
/// measured against it, then a panel per command that changed during the run. Pressures in
/// bar, flows in L/min ([`display_unit`]).
fn plot_control(
    cols: &Columns,
    out: &std::path::Path,
    name: &str,
    svg: bool,
) -> Result<(), SimError> {
    let layout = cols.layout();
    let Some(group) = layout.iter().find(|g| g.name == CONTROL_GROUP) else {
        return Ok(());
    };
    let chans: Vec<&str> = group.channels.iter().map(|(n, _)| n.as_str()).collect();
    // (measured channel, its set point's channel, the measurement), as control_channels pairs
    let loops: Vec<(&str, String, MeasurementId)> = chans
        .iter()
        .filter_map(|c| {
            let m = c.strip_prefix("control.measured.")?;
            let id = *MeasurementId::ALL
                .iter()
                .find(|id| id.channel().name == m)?;
            Some((*c, format!("control.set_point.{m}"), id))
        })
        .collect();
    let mut panels = Vec::new();
    for (measured, set_point, id) in &loops {
        let ch = id.channel();
        let (unit, scale) = display_unit(ch.unit);
        let series = |label, y| column_series(cols, CONTROL_GROUP, label, y, (1.0, scale), None);
        panels.push(StreamedPanel {
            y_label: format!("{} [{unit}]", ch.name),
            series: vec![series("measured", measured), series("set point", set_point)],
        });
    }
    for c in COMMAND_CHANNELS {
        let Some(chan) = chans
            .iter()
            .find(|n| n.strip_prefix("control.command.") == Some(c.name))
        else {
            continue;
        };
        if !changes(cols, chan)? {
            continue;
        }
        let (unit, scale) = display_unit(c.unit);
        panels.push(StreamedPanel {
            y_label: format!("{} [{unit}]", c.name),
            series: vec![column_series(
                cols,
                CONTROL_GROUP,
                "commanded",
                chan,
                (1.0, scale),
                None,
            )],
        });
    }
    if panels.is_empty() {
        return Ok(());
    }
    line_plot_streamed_and_svg(
        &out.join("control.png"),
        svg,
        &format!("{name}: what the controller measured, its set points and its commands"),
        "t [s]",
        panels,
    )
}

/// Whether channel `chan` of the `control` group takes more than one value.
fn changes(cols: &Columns, chan: &str) -> Result<bool, SimError> {
    let mut first = None;
    let mut changed = false;
    cols.for_each_row(CONTROL_GROUP, &[chan], |r| {
        changed |= *first.get_or_insert(r[0]) != r[0];
        Ok(())
    })?;
    Ok(changed)
}

/// The last three blow starts (row index and time of the `strain` group where the percussion
/// force turns positive), kept while streaming the force.
fn last_blow_starts(cols: &Columns) -> Result<Vec<(u64, f64)>, SimError> {
    let mut starts: Vec<(u64, f64)> = Vec::new();
    let (mut i, mut before) = (0u64, None::<f64>);
    cols.for_each_row(
        STRAIN_GROUP,
        &["t", strain_channel::percussion_force],
        |r| {
            if before.is_some_and(|b| b <= 0.0) && r[1] > 0.0 {
                if starts.len() == 3 {
                    starts.remove(0);
                }
                starts.push((i, r[0]));
            }
            (i, before) = (i + 1, Some(r[1]));
            Ok(())
        },
    )?;
    Ok(starts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_with_overrides_is_named_with_them_and_a_long_list_is_cut() {
        let o = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        assert_eq!(
            overridden_name("paper", &[]),
            "paper",
            "no override: the name"
        );
        assert_eq!(
            overridden_name("paper", &o(&["drilling.duration_s=0.5"])),
            "paper (overridden: drilling.duration_s=0.5)"
        );
        assert_eq!(
            overridden_name(
                "paper",
                &o(&["output.csv=false", "drilling.duration_s=0.5"])
            ),
            "paper (overridden: drilling.duration_s=0.5)",
            "which files are written is not an override of the run"
        );
        assert_eq!(
            overridden_name("paper", &o(&["a=1", "b=2", "c=3", "d=4", "e=5"])),
            "paper (overridden: a=1, b=2, c=3 +2 more)",
            "three shown, the rest counted"
        );
        let long = format!("rock_profile.layers=[{}]", "{ depth_m = 0.1 }, ".repeat(9));
        let name = overridden_name("paper", &[long]);
        assert!(
            name.ends_with("...)") && name.chars().count() == "paper (overridden: )".len() + 40,
            "a long override cut to {OVERRIDE_CHARS} characters: {name}"
        );
    }
}
