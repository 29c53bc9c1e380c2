//! The `tophammer` command line: runs scenarios of the tophammer rock-drill simulator and writes
//! results folders (CSV, NPZ, MAT, plots, `summary.json`, `status.json`).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};

use tophammer::drill_string::DrillStringModel;
use tophammer::hydraulics::runner::run_circuits;
use tophammer::impact::{run_impact, IMPACT_GROUP};
use tophammer::plot::{line_plot, Figure, Panel, Series};
use tophammer::record::{ResultsDir, RunStatus, StopFlag};
use tophammer::scenario::Scenario;
use tophammer::simulator::{Drill, DRILL_GROUP, STRAIN_GROUP};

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
    let rows: Vec<(usize, &str, usize, f64, bool)> = model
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
    println!(
        "{:>5}  {:<8} {:>6}  {:>14}  kept",
        "mode", "family", "index", "frequency [Hz]"
    );
    for (i, fam, j, f, kept) in rows.iter().take(show) {
        println!(
            "{i:>5}  {fam:<8} {j:>6}  {f:>14.2}  {}",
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
        w.write_record(["mode", "family", "family_index", "frequency [Hz]", "kept"])?;
        for (i, fam, j, f, kept) in &rows {
            w.write_record([
                i.to_string(),
                fam.to_string(),
                j.to_string(),
                format!("{f}"),
                kept.to_string(),
            ])?;
        }
        w.flush()?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

/// Ends a run's results folder: `failed` with the error, or the summary then `partial` (when
/// `stopped` says the run was interrupted, with the time reached) or `complete`.
fn finish_run<S: serde::Serialize>(
    mut dir: ResultsDir,
    result: Result<S, tophammer::SimError>,
    stopped: impl Fn(&S) -> (bool, f64),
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
    dir.finish(if interrupted {
        RunStatus::Partial {
            reason: format!("interrupted at t = {t} s"),
        }
    } else {
        RunStatus::Complete
    })?;
    Ok(summary)
}

/// Draws a run's plots, which read its CSV files; says so when CSV output is off.
fn plot_from_csv(csv_on: bool, plot: impl FnOnce() -> Result<()>) -> Result<()> {
    if csv_on {
        plot().context("plotting")
    } else {
        println!("plots skipped: they are drawn from the CSV files (output.csv = false)");
        Ok(())
    }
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
    let summary = finish_run(dir, result, |s| (s.interrupted, s.simulated_s))?;
    let out = o.out.clone();
    plot_from_csv(sc.output.csv, || plot_impact(&out, &name))?;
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

/// Reads the columns of a results CSV (header `t [s],name [unit],...`).
fn read_csv(path: &Path) -> Result<(Vec<String>, Vec<Vec<f64>>)> {
    let mut r =
        csv::Reader::from_path(path).with_context(|| format!("reading {}", path.display()))?;
    let header: Vec<String> = r.headers()?.iter().map(str::to_string).collect();
    let mut cols = vec![Vec::new(); header.len()];
    for rec in r.records() {
        let rec = rec?;
        for (c, v) in cols.iter_mut().zip(rec.iter()) {
            c.push(v.parse::<f64>()?);
        }
    }
    Ok((header, cols))
}

fn column<'a>(header: &[String], cols: &'a [Vec<f64>], name: &str) -> Option<&'a [f64]> {
    header
        .iter()
        .position(|h| h.split(" [").next() == Some(name))
        .map(|i| cols[i].as_slice())
}

fn plot_impact(out: &Path, name: &str) -> Result<()> {
    let (h, cols) = read_csv(&out.join(format!("{IMPACT_GROUP}.csv")))?;
    let t_ms: Vec<f64> = cols[0].iter().map(|t| t * 1e3).collect();
    let scaled = |n: &str, s: f64| {
        column(&h, &cols, n).map(|c| c.iter().map(|v| v * s).collect::<Vec<f64>>())
    };
    let mut stresses = Vec::new();
    for i in 0.. {
        match scaled(&format!("string.gauge_{i}.stress"), 1e-6) {
            Some(c) => stresses.push((format!("gauge {i}"), c)),
            None => break,
        }
    }
    let force = scaled("string.drill_end.force", 1e-3).unwrap_or_default();
    let fb = scaled("string.bit.boundary_force", 1e-3).unwrap_or_default();
    let fig = Figure::new(
        &format!("{name}: stress wave of one blow"),
        "t [ms]",
        vec![
            Panel {
                y_label: "gauge stress [MPa]".into(),
                series: stresses
                    .iter()
                    .map(|(l, y)| Series {
                        label: l,
                        x: &t_ms,
                        y,
                    })
                    .collect(),
            },
            Panel {
                y_label: "force [kN]".into(),
                series: vec![
                    Series {
                        label: "impact force (drill end)",
                        x: &t_ms,
                        y: &force,
                    },
                    Series {
                        label: "bit-rock boundary force",
                        x: &t_ms,
                        y: &fb,
                    },
                ],
            },
        ],
    );
    line_plot(out.join("stress_wave.png"), &fig)?;
    Ok(())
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
    Drill::from_scenario(sc)
        .with_context(|| format!("{}: building the drill", a.scenario.display()))
}

fn drill(a: &ScenarioArgs, o: &OutArgs, quiet: bool) -> Result<()> {
    let sc = load(a)?;
    let name = sc.display_name(&a.scenario);
    let drill = build_drill(a, &sc)?;
    let mut state = drill.initial_state()?;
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
    let result = drill.run(&mut state, dir.recorder(), Some(&stop), |t| {
        let pos = (1000.0 * t / duration) as u64;
        if pos > last {
            last = pos;
            bar.set_position(pos);
            bar.set_message(format!("{t:.3} s"));
        }
    });
    bar.finish_and_clear();
    let summary = finish_run(dir, result, |s| (s.interrupted, s.simulated_s))?;
    let out = o.out.clone();
    plot_from_csv(sc.output.csv, || plot_drill(&out, &name))?;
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

fn plot_drill(out: &Path, name: &str) -> Result<()> {
    let (h, cols) = read_csv(&out.join(format!("{DRILL_GROUP}.csv")))?;
    let t = &cols[0];
    let get = |n: &str, s: f64| -> Vec<f64> {
        column(&h, &cols, n)
            .map(|c| c.iter().map(|v| v * s).collect())
            .unwrap_or_default()
    };
    let rpm = 60.0 / (2.0 * std::f64::consts::PI);
    let (x, v, w, d, k) = (
        get("feed.x", 1.0),
        get("feed.v", 60.0),
        get("rotation.speed", rpm),
        get("rock.d_axial", 1e-6),
        get("rock.k_axial", 1e-6),
    );
    let fig10 = Figure::new(
        &format!("{name}: plunger position and velocity, rotation speed (Fig. 10)"),
        "t [s]",
        vec![
            Panel {
                y_label: "position [m]".into(),
                series: vec![Series {
                    label: "feed cylinder x",
                    x: t,
                    y: &x,
                }],
            },
            Panel {
                y_label: "velocity [m/min]".into(),
                series: vec![Series {
                    label: "feed cylinder v",
                    x: t,
                    y: &v,
                }],
            },
            Panel {
                y_label: "rotation [rpm]".into(),
                series: vec![Series {
                    label: "motor speed",
                    x: t,
                    y: &w,
                }],
            },
            Panel {
                y_label: "boundary d [MN s/m]".into(),
                series: vec![Series {
                    label: "d_x",
                    x: t,
                    y: &d,
                }],
            },
        ],
    );
    line_plot(out.join("drilling.png"), &fig10)?;
    let (hs, cs) = read_csv(&out.join(format!("{STRAIN_GROUP}.csv")))?;
    let ts = &cs[0];
    let stress: Vec<f64> = column(&hs, &cs, "string.gauge_0.stress")
        .map(|c| c.iter().map(|v| v * 1e-6).collect())
        .unwrap_or_default();
    let fig8 = Figure::new(
        &format!("{name}: stress wave during drilling and the boundary values (Fig. 8)"),
        "t [s]",
        vec![
            Panel {
                y_label: "gauge stress [MPa]".into(),
                series: vec![Series {
                    label: "gauge 0",
                    x: ts,
                    y: &stress,
                }],
            },
            Panel {
                y_label: "boundary k [MN/m]".into(),
                series: vec![Series {
                    label: "k_x",
                    x: t,
                    y: &k,
                }],
            },
            Panel {
                y_label: "boundary d [MN s/m]".into(),
                series: vec![Series {
                    label: "d_x",
                    x: t,
                    y: &d,
                }],
            },
        ],
    );
    line_plot(out.join("stress_wave_run.png"), &fig8)?;
    // Fig. 9: one impact cycle, from the last blow that fits in the record.
    let force = column(&hs, &cs, "percussion.force").unwrap_or_default();
    let starts: Vec<usize> = (1..force.len())
        .filter(|&i| force[i] > 0.0 && force[i - 1] <= 0.0)
        .collect();
    if starts.len() >= 3 {
        let (i0, i1) = (starts[starts.len() - 3], starts[starts.len() - 2]);
        let tz: Vec<f64> = ts[i0..i1].iter().map(|v| (v - ts[i0]) * 1e3).collect();
        let fig9 = Figure::new(
            &format!("{name}: one impact cycle (Fig. 9)"),
            "time since the blow [ms]",
            vec![Panel {
                y_label: "gauge stress [MPa]".into(),
                series: vec![Series {
                    label: "gauge 0",
                    x: &tz,
                    y: &stress[i0..i1],
                }],
            }],
        );
        line_plot(out.join("impact_cycle.png"), &fig9)?;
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
    // Check every combination before any run starts.
    let mut scenarios = Vec::new();
    for c in &combos {
        let mut sets = a.set.clone();
        sets.extend(axes.iter().zip(c).map(|((k, _), v)| format!("{k}={v}")));
        let sa = ScenarioArgs {
            scenario: a.scenario.clone(),
            set: sets,
        };
        let sc = load(&sa)?;
        build_drill(&sa, &sc)?;
        scenarios.push((sa, sc));
    }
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
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.unwrap_or(0))
        .build()?;
    let results: Vec<Result<serde_json::Value>> = pool.install(|| {
        scenarios
            .par_iter()
            .enumerate()
            .map(|(i, (sa, sc))| -> Result<serde_json::Value> {
                let drill = build_drill(sa, sc)?;
                let mut state = drill.initial_state()?;
                let dir_path = out.join(format!("run_{:04}", i + 1));
                let mut dir = ResultsDir::create_with(&dir_path, false, sc.output.clone())?;
                let result = drill.run(&mut state, dir.recorder(), Some(&stop), |_| {});
                let summary = finish_run(dir, result, |s| (s.interrupted, s.simulated_s))?;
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
