//! The `tophammer` command line: runs scenarios of the tophammer rock-drill simulator and writes
//! results folders (CSV, NPZ, MAT, plots, `summary.json`, `status.json`).

mod estimate;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};

use tophammer::drill_string::DrillStringModel;
use tophammer::hydraulics::runner::run_circuits;
use tophammer::impact::{run_impact, IMPACT_GROUP};
use tophammer::plot::{
    line_plot, line_plot_streamed, Figure, Panel, Series, StreamedPanel, StreamedSeries,
};
use tophammer::record::{Columns, ResultsDir, RunStatus, StopFlag};
use tophammer::scenario::Scenario;
use tophammer::simulator::{Drill, DRILL_GROUP, STRAIN_GROUP};
use tophammer::SimError;

#[derive(Parser)]
#[command(
    name = "tophammer",
    version,
    about = "Simulator of hydraulic top-hammer rock drills"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Args, Clone)]
struct ScenarioArgs {
    /// The scenario file (TOML).
    scenario: PathBuf,
    /// Override a scenario key, e.g. `--set drill_string.boundary.k_axial_n_per_m=315e6`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

#[derive(Args, Clone)]
struct OutArgs {
    /// The results folder to create.
    #[arg(long)]
    out: PathBuf,
    /// Replace an existing results folder.
    #[arg(long)]
    overwrite: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Estimate the bit-rock boundary (k, d) blow by blow from a gauge's strain.
    Estimate(estimate::EstimateArgs),
    /// List the natural frequencies of the drill string with the DOF family of each mode.
    Modes {
        #[command(flatten)]
        scenario: ScenarioArgs,
        /// Also write the table as CSV to this file.
        #[arg(long)]
        csv: Option<PathBuf>,
        /// Show only the first N modes.
        #[arg(long, default_value_t = 60)]
        show: usize,
    },
    /// Simulate one percussion pulse on the drill string (paper Fig. 7).
    Impact {
        #[command(flatten)]
        scenario: ScenarioArgs,
        #[command(flatten)]
        out: OutArgs,
    },
    /// Drill: the coupled simulation of hydraulics, percussion, rock and drill string
    /// (paper sections II-V, Figs. 8-10).
    Run {
        #[command(flatten)]
        scenario: ScenarioArgs,
        #[command(flatten)]
        out: OutArgs,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Run the coupled drill once per combination of varied keys, in parallel over the cores;
    /// each run gets its own results folder and `sweep.csv` collects every summary.
    Sweep {
        #[command(flatten)]
        scenario: ScenarioArgs,
        /// The folder of the sweep (one sub-folder per run).
        #[arg(long)]
        out: PathBuf,
        /// Replace an existing sweep folder.
        #[arg(long)]
        overwrite: bool,
        /// A key and its values, e.g. `--vary drill_string.boundary.d_axial_n_s_per_m=4e6,5e6`.
        #[arg(long = "vary", value_name = "KEY=V1,V2,...", required = true)]
        vary: Vec<String>,
        /// Parallel runs (default: the number of cores).
        #[arg(long)]
        jobs: Option<usize>,
    },
    /// Run the hydraulic feed and rotation circuits alone with the scenario's commands.
    Circuits {
        #[command(flatten)]
        scenario: ScenarioArgs,
        #[command(flatten)]
        out: OutArgs,
    },
    /// Print the complete default scenario (every key with its default value) as TOML.
    Defaults,
    /// Check a scenario file and its overrides without running it.
    Validate {
        #[command(flatten)]
        scenario: ScenarioArgs,
    },
}

fn main() {
    if let Err(e) = run() {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

fn run() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Modes {
            scenario,
            csv,
            show,
        } => modes(&scenario, csv.as_deref(), show),
        Command::Estimate(a) => estimate::estimate(&a),
        Command::Impact { scenario, out } => impact(&scenario, &out),
        Command::Circuits { scenario, out } => circuits(&scenario, &out),
        Command::Run {
            scenario,
            out,
            quiet,
        } => drill(&scenario, &out, quiet),
        Command::Sweep {
            scenario,
            out,
            overwrite,
            vary,
            jobs,
        } => sweep(&scenario, &out, overwrite, &vary, jobs),
        Command::Defaults => {
            print!("{}", toml::to_string_pretty(&Scenario::default())?);
            Ok(())
        }
        Command::Validate { scenario } => {
            let sc = load(&scenario)?;
            // Build the models too: mode counts, eigen-decompositions and the coupling's
            // stability limit are checked there.
            build_drill(&scenario, &sc)?;
            println!("{}: ok", scenario.scenario.display());
            Ok(())
        }
    }
}

fn load(a: &ScenarioArgs) -> Result<Scenario> {
    Ok(Scenario::load(&a.scenario, &a.set)?)
}

fn modes(a: &ScenarioArgs, csv: Option<&Path>, show: usize) -> Result<()> {
    let sc = load(a)?;
    let model = DrillStringModel::new(&sc.drill_string)
        .with_context(|| format!("{}: building the drill string", a.scenario.display()))?;
    let counts = model.reduced.kept_counts();
    let mut seen = [0usize; 3];
    // (mode, family, index in family, frequency, kept, bending-mode number or "-")
    let rows: Vec<(usize, &str, usize, f64, bool, String)> = model
        .modes
        .all_sorted()
        .into_iter()
        .enumerate()
        .map(|(i, m)| {
            let f = m.family.index();
            seen[f] += 1;
            (
                i + 1,
                m.family.name(),
                m.index + 1,
                m.frequency_hz,
                seen[f] <= counts[f],
                m.bending_number.map_or("-".into(), |n| n.to_string()),
            )
        })
        .collect();
    println!(
        "{} modes in all; kept: {} axial, {} lateral, {} roll",
        rows.len(),
        counts[0],
        counts[1],
        counts[2]
    );
    print_buckling(&sc.drill_string, model.assembled.buckling_load_n);
    println!(
        "{:>5}  {:<8} {:>6}  {:>14}  kept  {:>7}",
        "mode", "family", "index", "frequency [Hz]", "bending"
    );
    for (i, fam, j, f, kept, bend) in rows.iter().take(show) {
        println!(
            "{i:>5}  {fam:<8} {j:>6}  {f:>14.2}  {:<4}  {bend:>7}",
            if *kept { "yes" } else { "no" }
        );
    }
    if rows.len() > show {
        println!(
            "... ({} more; --show N for more, --csv FILE for all)",
            rows.len() - show
        );
    }
    if let Some(path) = csv {
        let mut w =
            csv::Writer::from_path(path).with_context(|| format!("writing {}", path.display()))?;
        w.write_record([
            "mode",
            "family",
            "family_index",
            "frequency [Hz]",
            "kept",
            "bending_number",
        ])?;
        for (i, fam, j, f, kept, bend) in &rows {
            w.write_record([
                i.to_string(),
                fam.to_string(),
                j.to_string(),
                format!("{f}"),
                kept.to_string(),
                bend.clone(),
            ])?;
        }
        w.flush()?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

/// The lateral element and the static force against the buckling load, with a warning above
/// half of it (the model build refuses a compression at or above it).
fn print_buckling(p: &tophammer::drill_string::DrillStringParams, p_cr: Option<f64>) {
    let element = match p.lateral.element {
        tophammer::drill_string::LateralElement::EulerBernoulli => "Euler-Bernoulli beam",
        tophammer::drill_string::LateralElement::Paper => "the paper's shear-spring chain",
    };
    let n = p.static_axial_force_n;
    match p_cr {
        Some(p_cr) => {
            let share = (-n / p_cr).max(0.0);
            println!(
                "lateral element: {element}; lateral buckling load P_cr = {p_cr:.4e} N; static \
                 axial force {n:.4e} N ({:.1} % of P_cr)",
                100.0 * share
            );
            if share > 0.5 {
                println!(
                    "warning: the static compression is more than half the buckling load: the \
                     lowest lateral frequency is lowered by about {:.0} %",
                    100.0 * (1.0 - (1.0 - share).sqrt())
                );
            }
        }
        None => println!(
            "lateral element: {element}; no buckling load (the lateral stiffness is singular)"
        ),
    }
}

/// Ends a run's results folder: `failed` with the error, or the summary, the plots (drawn by
/// `plot` from the recorded columns, before `status.json` is written) then `partial` (when
/// `stopped` says the run was interrupted, with the time reached) or `complete`.
fn finish_run<S: serde::Serialize>(
    mut dir: ResultsDir,
    result: Result<S, SimError>,
    stopped: impl Fn(&S) -> (bool, f64),
    plot: impl FnOnce(&Columns) -> Result<(), SimError>,
) -> Result<S> {
    let summary = match result {
        Ok(s) => s,
        Err(e) => {
            dir.finish(RunStatus::Failed {
                error: e.to_string(),
            })?;
            return Err(e.into());
        }
    };
    dir.write_summary(&summary)?;
    let (interrupted, t) = stopped(&summary);
    let status = if interrupted {
        RunStatus::Partial {
            reason: format!("interrupted at t = {t} s"),
        }
    } else {
        RunStatus::Complete
    };
    dir.finish_with(status, plot)
        .context("finishing the results (plots)")?;
    Ok(summary)
}

/// A stop flag raised by Ctrl-C.
fn ctrl_c_flag() -> StopFlag {
    let flag = StopFlag::new();
    let f = flag.clone();
    // A second handler cannot be installed in one process; ignoring that error keeps the first.
    let _ = ctrlc::set_handler(move || f.request_stop());
    flag
}

fn impact(a: &ScenarioArgs, o: &OutArgs) -> Result<()> {
    let sc = load(a)?;
    let name = sc.display_name(&a.scenario);
    let model = DrillStringModel::new(&sc.drill_string)
        .with_context(|| format!("{}: building the drill string", a.scenario.display()))?;
    let mut dir = ResultsDir::create_with(&o.out, o.overwrite, sc.output.clone())?;
    let stop = ctrl_c_flag();
    let result = run_impact(&model, &sc.impact, dir.recorder(), Some(&stop));
    let out = o.out.clone();
    let summary = finish_run(
        dir,
        result,
        |s| (s.interrupted, s.simulated_s),
        |c| plot_impact(c, &out, &name),
    )?;
    println!(
        "{name}: {} steps, blow energy {:.1} J, {:.1} % reached the rock, peak gauge stress {:.1} MPa",
        summary.steps,
        summary.blow_energy_j,
        100.0 * summary.rock_energy_fraction,
        summary.peak_gauge_stress_pa / 1e6
    );
    println!("results in {}", out.display());
    Ok(())
}

/// Channel `y` of `group` (scaled by `sy`) against its time (scaled by `sx`), streamed from the
/// recorded columns; only the rows `rows` (indices) when given, with x measured from `x0` \[s\].
fn streamed<'a>(
    cols: &'a Columns,
    group: &'a str,
    label: &str,
    y: &'a str,
    (sx, sy): (f64, f64),
    window: Option<(std::ops::Range<u64>, f64)>,
) -> StreamedSeries<'a> {
    StreamedSeries {
        label: label.to_string(),
        points: Box::new(move |f| {
            let mut i = 0u64;
            cols.for_each_row(group, &["t", y], |r| {
                match &window {
                    None => f(r[0] * sx, r[1] * sy),
                    Some((rows, x0)) if rows.contains(&i) => f((r[0] - x0) * sx, r[1] * sy),
                    Some(_) => {}
                }
                i += 1;
                Ok(())
            })
        }),
    }
}

fn plot_impact(cols: &Columns, out: &Path, name: &str) -> Result<(), SimError> {
    let g = IMPACT_GROUP;
    let stresses: Vec<(String, String)> = (0..)
        .map(|i| (format!("gauge {i}"), format!("string.gauge_{i}.stress")))
        .take_while(|(_, c)| cols.has(g, c))
        .collect();
    let ms = |label: &str, y: &'static str, s: f64| streamed(cols, g, label, y, (1e3, s), None);
    line_plot_streamed(
        out.join("stress_wave.png"),
        &format!("{name}: stress wave of one blow"),
        "t [ms]",
        vec![
            StreamedPanel {
                y_label: "gauge stress [MPa]".into(),
                series: stresses
                    .iter()
                    .map(|(l, c)| streamed(cols, g, l, c, (1e3, 1e-6), None))
                    .collect(),
            },
            StreamedPanel {
                y_label: "force [kN]".into(),
                series: vec![
                    ms("impact force (drill end)", "string.drill_end.force", 1e-3),
                    ms("bit-rock boundary force", "string.bit.boundary_force", 1e-3),
                ],
            },
        ],
    )
}

fn circuits(a: &ScenarioArgs, o: &OutArgs) -> Result<()> {
    let sc = load(a)?;
    let name = sc.display_name(&a.scenario);
    let c = &sc.circuits;
    let mut dir = ResultsDir::create_with(&o.out, o.overwrite, sc.output.clone())?;
    let run = match run_circuits(&c.params, &c.commands, c.t_end_s, c.sample_period_s) {
        Ok(r) => r,
        Err(e) => {
            dir.finish(RunStatus::Failed {
                error: e.to_string(),
            })?;
            return Err(e.into());
        }
    };
    {
        let rec = dir.recorder();
        let g = rec.add_group("circuits", c.sample_period_s)?;
        for (n, u) in &run.channels {
            rec.add_channel(g, n, u)?;
        }
        for (t, row) in run.t.iter().zip(&run.rows) {
            rec.record(g, *t, row)?;
        }
    }
    let out = dir.path().to_path_buf();
    dir.finish(RunStatus::Complete)?;
    let col = |n: &str| run.column(n).unwrap_or_default();
    let bar = |n: &str| col(n).iter().map(|p| p / 1e5).collect::<Vec<f64>>();
    let (ps, pa, pb) = (bar("feed.p_s"), bar("feed.p_a"), bar("feed.p_b"));
    let (rps, rpa, rpb) = (
        bar("rotation.p_s"),
        bar("rotation.p_a"),
        bar("rotation.p_b"),
    );
    let x = col("feed.x");
    let v: Vec<f64> = col("feed.v").iter().map(|v| v * 60.0).collect();
    let rpm: Vec<f64> = col("rotation.speed")
        .iter()
        .map(|w| w * 60.0 / (2.0 * std::f64::consts::PI))
        .collect();
    let t = &run.t;
    let fig = Figure::new(
        &format!("{name}: feed and rotation circuits"),
        "t [s]",
        vec![
            Panel {
                y_label: "feed pressure [bar]".into(),
                series: vec![
                    Series {
                        label: "supply p_S",
                        x: t,
                        y: &ps,
                    },
                    Series {
                        label: "side A",
                        x: t,
                        y: &pa,
                    },
                    Series {
                        label: "side B",
                        x: t,
                        y: &pb,
                    },
                ],
            },
            Panel {
                y_label: "position [m]".into(),
                series: vec![Series {
                    label: "cylinder x",
                    x: t,
                    y: &x,
                }],
            },
            Panel {
                y_label: "feed speed [m/min]".into(),
                series: vec![Series {
                    label: "cylinder v",
                    x: t,
                    y: &v,
                }],
            },
            Panel {
                y_label: "rotation pressure [bar]".into(),
                series: vec![
                    Series {
                        label: "supply p_S",
                        x: t,
                        y: &rps,
                    },
                    Series {
                        label: "port A",
                        x: t,
                        y: &rpa,
                    },
                    Series {
                        label: "port B",
                        x: t,
                        y: &rpb,
                    },
                ],
            },
            Panel {
                y_label: "rotation speed [rpm]".into(),
                series: vec![Series {
                    label: "motor",
                    x: t,
                    y: &rpm,
                }],
            },
        ],
    );
    line_plot(out.join("circuits.png"), &fig).context("plotting")?;
    println!(
        "{name}: {} samples; results in {}",
        run.t.len(),
        out.display()
    );
    Ok(())
}

/// Builds the drill string and the coupled drill of a scenario.
fn build_drill(a: &ScenarioArgs, sc: &Scenario) -> Result<Drill> {
    sc.drill()
        .with_context(|| format!("{}: building the drill", a.scenario.display()))
}

fn drill(a: &ScenarioArgs, o: &OutArgs, quiet: bool) -> Result<()> {
    let sc = load(a)?;
    let name = sc.display_name(&a.scenario);
    let drill = build_drill(a, &sc)?;
    let mut dir = ResultsDir::create_with(&o.out, o.overwrite, sc.output.clone())?;
    let stop = ctrl_c_flag();
    let duration = sc.drilling.duration_s;
    let bar = if quiet {
        indicatif::ProgressBar::hidden()
    } else {
        let b = indicatif::ProgressBar::new(1000);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {percent:>3}% simulated {msg} [{elapsed_precise} < {eta_precise}]",
            )
            .expect("valid template"),
        );
        b
    };
    let mut last = 0u64;
    let result = sc
        .run_on(&drill, dir.recorder(), None, Some(&stop), |t| {
            let pos = (1000.0 * t / duration) as u64;
            if pos > last {
                last = pos;
                bar.set_position(pos);
                bar.set_message(format!("{t:.3} s"));
            }
        })
        .map(|(s, _)| s);
    bar.finish_and_clear();
    let out = o.out.clone();
    let summary = finish_run(
        dir,
        result,
        |s| (s.interrupted, s.simulated_s),
        |c| plot_drill(c, &out, &name),
    )?;
    println!(
        "{name}: {:.3} s drilled to {:.4} m, {:.2} m/min, {:.0} rpm, {} blows of {:.0} J, {:.1} % of the wave energy not delivered to the rock{}",
        summary.simulated_s,
        summary.final_depth_m,
        summary.penetration_rate_m_per_min,
        summary.mean_rotation_speed_rpm,
        summary.blows,
        summary.energy_per_blow_j,
        100.0 * summary.reflected_energy_fraction,
        if summary.interrupted { " (interrupted: results marked partial)" } else { "" }
    );
    println!("results in {}", out.display());
    Ok(())
}

fn plot_drill(cols: &Columns, out: &Path, name: &str) -> Result<(), SimError> {
    let rpm = 60.0 / (2.0 * std::f64::consts::PI);
    // A panel of one drill-group channel (scaled by `s`) against time.
    let drill = |y_label: &str, label: &str, y: &'static str, s: f64| StreamedPanel {
        y_label: y_label.to_string(),
        series: vec![streamed(cols, DRILL_GROUP, label, y, (1.0, s), None)],
    };
    line_plot_streamed(
        out.join("drilling.png"),
        &format!("{name}: plunger position and velocity, rotation speed (Fig. 10)"),
        "t [s]",
        vec![
            drill("position [m]", "feed cylinder x", "feed.x", 1.0),
            drill("velocity [m/min]", "feed cylinder v", "feed.v", 60.0),
            drill("rotation [rpm]", "motor speed", "rotation.speed", rpm),
            drill("boundary d [MN s/m]", "d_x", "rock.d_axial", 1e-6),
        ],
    )?;
    let gauge = "string.gauge_0.stress";
    line_plot_streamed(
        out.join("stress_wave_run.png"),
        &format!("{name}: stress wave during drilling and the boundary values (Fig. 8)"),
        "t [s]",
        vec![
            StreamedPanel {
                y_label: "gauge stress [MPa]".into(),
                series: vec![streamed(
                    cols,
                    STRAIN_GROUP,
                    "gauge 0",
                    gauge,
                    (1.0, 1e-6),
                    None,
                )],
            },
            drill("boundary k [MN/m]", "k_x", "rock.k_axial", 1e-6),
            drill("boundary d [MN s/m]", "d_x", "rock.d_axial", 1e-6),
        ],
    )?;
    // Fig. 9: one impact cycle, from the third-last to the second-last blow start (the last
    // three starts, row index and time, are kept while streaming the force).
    let mut starts: Vec<(u64, f64)> = Vec::new();
    let (mut i, mut before) = (0u64, None::<f64>);
    cols.for_each_row(STRAIN_GROUP, &["t", "percussion.force"], |r| {
        if before.is_some_and(|b| b <= 0.0) && r[1] > 0.0 {
            if starts.len() == 3 {
                starts.remove(0);
            }
            starts.push((i, r[0]));
        }
        (i, before) = (i + 1, Some(r[1]));
        Ok(())
    })?;
    if let [(i0, t0), (i1, _), _] = starts[..] {
        line_plot_streamed(
            out.join("impact_cycle.png"),
            &format!("{name}: one impact cycle (Fig. 9)"),
            "time since the blow [ms]",
            vec![StreamedPanel {
                y_label: "gauge stress [MPa]".into(),
                series: vec![streamed(
                    cols,
                    STRAIN_GROUP,
                    "gauge 0",
                    gauge,
                    (1e3, 1e-6),
                    Some((i0..i1, t0)),
                )],
            }],
        )?;
    }
    Ok(())
}

/// Every combination of the varied values, first key slowest.
fn combinations(vary: &[(String, Vec<String>)]) -> Vec<Vec<String>> {
    let mut out = vec![Vec::new()];
    for (_, values) in vary {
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

fn sweep(
    a: &ScenarioArgs,
    out: &Path,
    overwrite: bool,
    vary: &[String],
    jobs: Option<usize>,
) -> Result<()> {
    use rayon::prelude::*;
    let mut axes = Vec::new();
    for v in vary {
        let (k, vals) = v
            .split_once('=')
            .with_context(|| format!("--vary {v}: expected KEY=V1,V2,..."))?;
        let vals: Vec<String> = vals.split(',').map(|s| s.trim().to_string()).collect();
        anyhow::ensure!(
            vals.iter().all(|s| !s.is_empty()),
            "--vary {v}: an empty value"
        );
        axes.push((k.trim().to_string(), vals));
    }
    let combos = combinations(&axes);
    // Check (and build) every combination before any run starts, in parallel: the builds
    // (eigen-decompositions) are a large part of a short run.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.unwrap_or(0))
        .build()?;
    let scenarios: Vec<(Scenario, Drill)> = pool.install(|| {
        combos
            .par_iter()
            .map(|c| -> Result<(Scenario, Drill)> {
                let mut sets = a.set.clone();
                sets.extend(axes.iter().zip(c).map(|((k, _), v)| format!("{k}={v}")));
                let sa = ScenarioArgs {
                    scenario: a.scenario.clone(),
                    set: sets,
                };
                let sc = load(&sa)?;
                let drill = build_drill(&sa, &sc)?;
                Ok((sc, drill))
            })
            .collect::<Result<_>>()
    })?;
    if out.exists() && std::fs::read_dir(out)?.next().is_some() {
        anyhow::ensure!(
            overwrite && out.join("sweep.csv").exists(),
            "{}: the folder exists and is not empty; pass --overwrite to replace an earlier sweep",
            out.display()
        );
        std::fs::remove_dir_all(out)?;
    }
    std::fs::create_dir_all(out)?;
    let stop = ctrl_c_flag();
    let results: Vec<Result<serde_json::Value>> = pool.install(|| {
        scenarios
            .par_iter()
            .enumerate()
            .map(|(i, (sc, drill))| -> Result<serde_json::Value> {
                let dir_path = out.join(format!("run_{:04}", i + 1));
                let mut dir = ResultsDir::create_with(&dir_path, false, sc.output.clone())?;
                let result = sc
                    .run_on(drill, dir.recorder(), None, Some(&stop), |_| {})
                    .map(|(s, _)| s);
                let summary =
                    finish_run(dir, result, |s| (s.interrupted, s.simulated_s), |_| Ok(()))?;
                Ok(serde_json::to_value(&summary)?)
            })
            .collect()
    });
    // One table of all summaries, in combination order (the same for any number of jobs).
    let mut w = csv::Writer::from_path(out.join("sweep.csv"))?;
    let mut header = vec!["run".to_string()];
    header.extend(axes.iter().map(|(k, _)| k.clone()));
    let mut fields: Vec<String> = Vec::new();
    for r in results.iter().flatten() {
        if let Some(o) = r.as_object() {
            fields = o.keys().cloned().collect();
            break;
        }
    }
    header.extend(fields.iter().cloned());
    header.push("error".into());
    w.write_record(&header)?;
    let mut failed = 0;
    for (i, (c, r)) in combos.iter().zip(&results).enumerate() {
        let mut row = vec![format!("run_{:04}", i + 1)];
        row.extend(c.iter().cloned());
        match r {
            Ok(v) => {
                row.extend(fields.iter().map(|f| v[f].to_string()));
                row.push(String::new());
            }
            Err(e) => {
                failed += 1;
                row.extend(fields.iter().map(|_| String::new()));
                row.push(format!("{e:#}"));
            }
        }
        w.write_record(&row)?;
    }
    w.flush()?;
    println!(
        "{} runs ({failed} failed); summaries in {}",
        combos.len(),
        out.join("sweep.csv").display()
    );
    anyhow::ensure!(
        failed == 0,
        "{failed} of {} runs failed (see sweep.csv)",
        combos.len()
    );
    Ok(())
}
