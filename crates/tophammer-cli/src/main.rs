//! The `tophammer` command line: runs scenarios of the tophammer rock-drill simulator and writes
//! results folders (CSV, NPZ, MAT, plots, `summary.json`, `status.json`).

#[macro_use]
mod console;

mod compare;
mod estimate;
mod fmu;
mod interrupt;
mod sweep;
mod warnings;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};

use tophammer::drill_string::{DrillStringModel, StringModel, StringModelKind, WaveString};
use tophammer::hydraulics::runner::{circuit_channels, run_circuits_into, CircuitScenario};
use tophammer::impact::{run_impact_on, ImpactString, ImpactSummary, IMPACT_GROUP};
use tophammer::plot::{column_series, line_plot_streamed_and_svg, StreamedPanel};
use tophammer::record::{Columns, Recorder, ResultsDir};
use tophammer::run_folder::overridden_name;
use tophammer::scenario::Scenario;
use tophammer::scenario_use::ScenarioUse;
use tophammer::simulator::Drill;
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
    /// Refuse keys the command does not read (by default a warning); for `validate`, keys no
    /// command reads.
    #[arg(long)]
    strict: bool,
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
    /// The same channels of two or more results folders in one figure, and the differences of
    /// their summaries (`compare.png`, `compare.csv`).
    Compare(compare::CompareArgs),
    /// Estimate the bit-rock boundary (k, d) blow by blow from a gauge's strain.
    Estimate(estimate::EstimateArgs),
    /// Write an FMI 3.0 co-simulation FMU of the coupled drill of a scenario (docs/fmu.md).
    Fmu(fmu::FmuArgs),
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
    // First, before any thread exists (see `interrupt`).
    interrupt::install();
    let result = run();
    if let Err(e) = &result {
        eprintln!("error: {}", error_text(e));
    }
    if let Some((n, name)) = interrupt::received() {
        let status = interrupt::exit_status(n);
        eprintln!("tophammer: interrupted by {name} (exit status {status})");
        std::process::exit(status);
    }
    if result.is_err() {
        std::process::exit(1);
    }
}

/// The error and its causes, each once: a library error whose message already quotes its cause
/// (`writing results to F: No space left on device`) is not followed by that cause again.
fn error_text(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain().map(|c| c.to_string()) {
        if !text.contains(&cause) {
            if !text.is_empty() {
                text.push_str(": ");
            }
            text.push_str(&cause);
        }
    }
    text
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
        Command::Fmu(a) => fmu::fmu(&a),
        Command::Compare(a) => compare::compare(&a),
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
        } => sweep::sweep(&scenario, &out, overwrite, &vary, jobs),
        Command::Defaults => {
            out!("{}", toml::to_string_pretty(&Scenario::default())?);
            Ok(())
        }
        Command::Validate { scenario } => {
            let sc = load(&scenario)?;
            // Build the models too: mode counts, eigen-decompositions and the coupling's
            // stability limit are checked there.
            build_drill(&scenario, &sc)?;
            warnings::list_for_validate(&scenario)?;
            outln!("{}: ok", scenario.scenario.display());
            Ok(())
        }
    }
}

fn load(a: &ScenarioArgs) -> Result<Scenario> {
    Ok(Scenario::load(&a.scenario, &a.set)?)
}

fn modes(a: &ScenarioArgs, csv: Option<&Path>, show: usize) -> Result<()> {
    let sc = warnings::load_for(a, "modes", ScenarioUse::Modes)?;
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
    outln!(
        "{} modes in all; kept: {} axial, {} lateral, {} roll",
        rows.len(),
        counts[0],
        counts[1],
        counts[2]
    );
    print_buckling(&sc.drill_string, model.assembled.buckling_load_n);
    outln!(
        "{:>5}  {:<8} {:>6}  {:>14}  kept  {:>7}",
        "mode",
        "family",
        "index",
        "frequency [Hz]",
        "bending"
    );
    for (i, fam, j, f, kept, bend) in rows.iter().take(show) {
        outln!(
            "{i:>5}  {fam:<8} {j:>6}  {f:>14.2}  {:<4}  {bend:>7}",
            if *kept { "yes" } else { "no" }
        );
    }
    if rows.len() > show {
        outln!(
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
        outln!("wrote {}", path.display());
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
            outln!(
                "lateral element: {element}; lateral buckling load P_cr = {p_cr:.4e} N; static \
                 axial force {n:.4e} N ({:.1} % of P_cr)",
                100.0 * share
            );
            if share > 0.5 {
                outln!(
                    "warning: the static compression is more than half the buckling load: the \
                     lowest lateral frequency is lowered by about {:.0} %",
                    100.0 * (1.0 - (1.0 - share).sqrt())
                );
            }
        }
        None => outln!(
            "lateral element: {element}; no buckling load (the lateral stiffness is singular)"
        ),
    }
}

/// [`tophammer::run_folder::finish_run`] with what stopped the run named by the signal
/// received (or `a stop request`).
fn finish_run<S: serde::Serialize>(
    dir: ResultsDir,
    result: Result<S, SimError>,
    stopped: impl Fn(&S) -> (bool, f64),
    plot: impl FnOnce(&Columns) -> Result<(), SimError>,
    write_summary: bool,
) -> Result<S> {
    Ok(tophammer::run_folder::finish_run(
        dir,
        result,
        stopped,
        interrupted_by(),
        plot,
        write_summary,
    )?)
}

/// What stopped a run: the signal received, or `a stop request`.
fn interrupted_by() -> &'static str {
    interrupt::received().map_or("a stop request", |(_, name)| name)
}

/// Ends the results folder of a run that failed with `e` as `failed`; the error to report (with
/// the finishing error when that failed too, e.g. a full disk).
fn fail_folder(dir: ResultsDir, e: SimError) -> anyhow::Error {
    tophammer::run_folder::fail_folder(dir, e).into()
}

/// The results folder of `impact` and the blow on the string model `s`.
fn impact_on<S: ImpactString>(
    s: &S,
    (sc, name): (&Scenario, &str),
    o: &OutArgs,
) -> Result<(ResultsDir, Result<ImpactSummary, SimError>)> {
    interrupt::stoppable();
    let mut dir = sc.create_results_dir(&o.out, o.overwrite, ScenarioUse::Impact, name)?;
    let stop = interrupt::stop_flag();
    let result = run_impact_on(s, &sc.impact, dir.recorder(), Some(stop));
    Ok((dir, result))
}

fn impact(a: &ScenarioArgs, o: &OutArgs) -> Result<()> {
    let sc = warnings::load_for(a, "impact", ScenarioUse::Impact)?;
    let name = overridden_name(&sc.display_name(&a.scenario), &a.set);
    let building = || format!("{}: building the drill string", a.scenario.display());
    let result = match sc.drill_string.model {
        StringModelKind::FeModal => {
            let model = DrillStringModel::new(&sc.drill_string).with_context(building)?;
            impact_on(&model.reduced, (&sc, &name), o)?
        }
        StringModelKind::Wave => {
            let model = WaveString::new(&sc.drill_string).with_context(building)?;
            impact_on(&model, (&sc, &name), o)?
        }
    };
    let (dir, result) = result;
    let out = o.out.clone();
    let summary = finish_run(
        dir,
        result,
        |s| (s.interrupted, s.simulated_s),
        |c| plot_impact(c, &out, &name, sc.output.svg),
        true,
    )?;
    outln!(
        "{name}: {} steps, blow energy {:.1} J, {:.1} % reached the rock, peak gauge stress {:.1} MPa",
        summary.steps,
        summary.blow_energy_j,
        100.0 * summary.rock_energy_fraction,
        summary.peak_gauge_stress_pa / 1e6
    );
    outln!("results in {}", out.display());
    Ok(())
}

fn plot_impact(cols: &Columns, out: &Path, name: &str, svg: bool) -> Result<(), SimError> {
    let g = IMPACT_GROUP;
    let stresses: Vec<(String, String)> = (0..)
        .map(|i| (format!("gauge {i}"), format!("string.gauge_{i}.stress")))
        .take_while(|(_, c)| cols.has(g, c))
        .collect();
    let ms =
        |label: &str, y: &'static str, s: f64| column_series(cols, g, label, y, (1e3, s), None);
    let mut panels = vec![
        StreamedPanel {
            y_label: "gauge stress [MPa]".into(),
            series: stresses
                .iter()
                .map(|(l, c)| column_series(cols, g, l, c, (1e3, 1e-6), None))
                .collect(),
        },
        StreamedPanel {
            y_label: "force [kN]".into(),
            series: vec![
                ms("impact force (drill end)", "string.drill_end.force", 1e-3),
                ms("bit-rock boundary force", "string.bit.boundary_force", 1e-3),
            ],
        },
    ];
    if cols.has(g, "piston.velocity") {
        // the piston's blow (impact.piston): its motion against the drill end's
        panels.push(StreamedPanel {
            y_label: "velocity [m/s]".into(),
            series: vec![
                ms("piston (centre of mass)", "piston.velocity", 1.0),
                ms("piston impact face", "piston.face_velocity", 1.0),
                ms("drill end (shank)", "string.drill_end.velocity", 1.0),
            ],
        });
        panels.push(StreamedPanel {
            y_label: "displacement [mm]".into(),
            series: vec![
                ms("piston impact face", "piston.face_displacement", 1e3),
                ms("drill end (shank)", "string.drill_end.displacement", 1e3),
            ],
        });
    }
    line_plot_streamed_and_svg(
        &out.join("stress_wave.png"),
        svg,
        &format!("{name}: stress wave of one blow"),
        "t [ms]",
        panels,
    )
}

fn circuits(a: &ScenarioArgs, o: &OutArgs) -> Result<()> {
    let sc = warnings::load_for(a, "circuits", ScenarioUse::Circuits)?;
    let name = overridden_name(&sc.display_name(&a.scenario), &a.set);
    let c = &sc.circuits;
    interrupt::stoppable();
    let mut dir = sc.create_results_dir(&o.out, o.overwrite, ScenarioUse::Circuits, &name)?;
    let result = record_circuits(c, dir.recorder());
    let out = o.out.clone();
    let t = finish_run(
        dir,
        result,
        |t| (*t < c.t_end_s, *t),
        |cols| plot_circuits(cols, &out, &name, sc.output.svg),
        false,
    )?;
    let note = if t < c.t_end_s {
        " (interrupted: results marked partial)"
    } else {
        ""
    };
    outln!(
        "{name}: {t} s of {} s simulated{note}; results in {}",
        c.t_end_s,
        out.display()
    );
    Ok(())
}

/// Runs the circuits of `c`, streaming every sample into group `circuits` of `rec` (flat
/// memory); returns the time reached \[s\] (short of `t_end_s` when interrupted).
fn record_circuits(c: &CircuitScenario, rec: &mut Recorder) -> Result<f64, SimError> {
    let g = rec.add_group("circuits", c.sample_period_s)?;
    for (n, u) in circuit_channels() {
        rec.add_channel(g, &n, &u)?;
    }
    run_circuits_into(
        &c.params,
        &c.commands,
        (c.t_end_s, c.sample_period_s),
        Some(interrupt::stop_flag()),
        |t, row| rec.record(g, t, row),
    )
}

fn plot_circuits(cols: &Columns, out: &Path, name: &str, svg: bool) -> Result<(), SimError> {
    let g = "circuits";
    let rpm = 60.0 / (2.0 * std::f64::consts::PI);
    let panel = |y_label: &str, s: f64, series: &[(&str, &'static str)]| StreamedPanel {
        y_label: y_label.to_string(),
        series: series
            .iter()
            .map(|(label, y)| column_series(cols, g, label, y, (1.0, s), None))
            .collect(),
    };
    line_plot_streamed_and_svg(
        &out.join("circuits.png"),
        svg,
        &format!("{name}: feed and rotation circuits"),
        "t [s]",
        vec![
            panel(
                "feed pressure [bar]",
                1e-5,
                &[
                    ("supply p_S", "feed.p_s"),
                    ("side A", "feed.p_a"),
                    ("side B", "feed.p_b"),
                ],
            ),
            panel("position [m]", 1.0, &[("cylinder x", "feed.x")]),
            panel("feed speed [m/min]", 60.0, &[("cylinder v", "feed.v")]),
            panel(
                "rotation pressure [bar]",
                1e-5,
                &[
                    ("supply p_S", "rotation.p_s"),
                    ("port A", "rotation.p_a"),
                    ("port B", "rotation.p_b"),
                ],
            ),
            panel("rotation speed [rpm]", rpm, &[("motor", "rotation.speed")]),
        ],
    )
}

/// Builds the drill string and the coupled drill of a scenario.
fn build_drill(a: &ScenarioArgs, sc: &Scenario) -> Result<Drill> {
    sc.drill()
        .with_context(|| format!("{}: building the drill", a.scenario.display()))
}

fn drill(a: &ScenarioArgs, o: &OutArgs, quiet: bool) -> Result<()> {
    let sc = warnings::load_for(a, "run", ScenarioUse::Run)?;
    match sc.drill_string.model {
        StringModelKind::FeModal => drill_on(a, o, quiet, &sc, build_drill(a, &sc)?),
        StringModelKind::Wave => {
            let drill = sc
                .wave_drill()
                .with_context(|| format!("{}: building the drill", a.scenario.display()))?;
            drill_on(a, o, quiet, &sc, drill)
        }
    }
}

/// `tophammer run` on the drill `drill` of `sc`, whichever its string model.
fn drill_on<S: StringModel>(
    a: &ScenarioArgs,
    o: &OutArgs,
    quiet: bool,
    sc: &Scenario,
    drill: Drill<S>,
) -> Result<()> {
    let name = overridden_name(&sc.display_name(&a.scenario), &a.set);
    interrupt::stoppable();
    let dir = sc.create_results_dir(&o.out, o.overwrite, ScenarioUse::Run, &name)?;
    let stop = interrupt::stop_flag();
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
    let summary = sc.run_into_folder(
        &drill,
        dir,
        (&name, true),
        Some(stop),
        || interrupted_by().to_string(),
        |t| {
            let pos = (1000.0 * t / duration) as u64;
            if pos > last {
                last = pos;
                bar.set_position(pos);
                bar.set_message(format!("{t:.3} s"));
            }
        },
        |_| Ok(()),
    );
    bar.finish_and_clear();
    let summary = summary?;
    outln!(
        "{name}: {:.3} s drilled to {:.4} m, {:.2} m/min, {:.0} rpm, {} blows, {:.0} J of percussion work per blow, {:.1} % of the work on the string into the rock, {:.1} % dissipated in the string{}",
        summary.simulated_s,
        summary.final_depth_m,
        summary.penetration_rate_m_per_min,
        summary.mean_rotation_speed_rpm,
        summary.blows,
        summary.percussion_work_per_blow_j,
        100.0 * summary.rock_work_fraction,
        100.0 * summary.rayleigh_dissipation_fraction,
        if summary.interrupted { " (interrupted: results marked partial)" } else { "" }
    );
    outln!("results in {}", o.out.display());
    Ok(())
}
