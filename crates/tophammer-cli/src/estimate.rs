//! `tophammer estimate SCENARIO --input (RESULTS_DIR|CSV) --out DIR`: the bit-rock boundary
//! estimator on a measured or simulated gauge strain (`docs/model/estimator.md`).
//!
//! Input: a CSV with columns `t [s]` and `strain [-]`, or a results folder of `tophammer run`
//! (`strain.csv`, gauge channel `string.gauge_N.strain [-]`) or `tophammer impact`
//! (`string.csv`). The scenario gives the string's geometry and material and the starting
//! boundary. The signal is padded before its start with copies of its first sample, so a
//! blow at once (an impact run) has its quiet part. Output: `blows.csv`/`.npz` (one row per blow), `waves.csv`/`.npz` (the separated
//! incident and reflected waves and the reconstructed force of every blow), `summary.json` and
//! `estimates.png` (the estimates with their one-sigma bands over time, against the true
//! boundary when the input is a simulated results folder).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::Args;

use tophammer::estimator::{BlowEstimate, BoundaryEstimate, Estimator, EstimatorParams};
use tophammer::plot::{line_plot_and_svg, Figure, Panel, Series};
use tophammer::record::Recorder;
use tophammer::scenario::Scenario;
use tophammer::scenario_use::ScenarioUse;
use tophammer::SimError;

/// Arguments of `tophammer estimate`.
#[derive(Args, Clone)]
pub struct EstimateArgs {
    /// The scenario file (TOML): the drill string's geometry and material.
    scenario: PathBuf,
    /// Override a scenario key.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// A results folder (`tophammer run` or `impact`) or a CSV `t [s],strain [-]`.
    #[arg(long)]
    input: PathBuf,
    /// The results folder to create.
    #[arg(long)]
    out: PathBuf,
    /// Replace an existing results folder.
    #[arg(long)]
    overwrite: bool,
    /// The gauge (index into `drill_string.gauge_positions_m`).
    #[arg(long, default_value_t = 0)]
    gauge: usize,
    /// Hold-off between blows \[s\].
    #[arg(long, default_value_t = 10e-3)]
    hold_off_s: f64,
}

/// The signal and, for a simulated run, the true boundary over time `(t, k, d)`.
struct Input {
    t: Vec<f64>,
    strain: Vec<f64>,
    truth: Vec<[f64; 3]>,
}

/// Columns `names` of a CSV file with a header, as rows.
pub(crate) fn read_columns(path: &Path, names: &[&str]) -> Result<Vec<Vec<f64>>> {
    let mut rdr =
        csv::Reader::from_path(path).with_context(|| format!("reading {}", path.display()))?;
    let headers = rdr.headers()?.clone();
    let mut idx = Vec::new();
    for n in names {
        let Some(i) = headers.iter().position(|h| h.trim() == *n) else {
            bail!(
                "{}: no column `{n}` (found: {})",
                path.display(),
                headers.iter().collect::<Vec<_>>().join(", ")
            );
        };
        idx.push(i);
    }
    let mut rows = Vec::new();
    for (r, rec) in rdr.records().enumerate() {
        let rec = rec?;
        let row = idx
            .iter()
            .map(|&i| {
                rec.get(i)
                    .and_then(|s| s.trim().parse::<f64>().ok())
                    .with_context(|| {
                        format!(
                            "{}: row {}: column {} is not a number",
                            path.display(),
                            r + 2,
                            i + 1
                        )
                    })
            })
            .collect::<Result<Vec<f64>>>()?;
        rows.push(row);
    }
    Ok(rows)
}

fn read_input(path: &Path, gauge: usize, sc: &Scenario) -> Result<Input> {
    let channel = format!("string.gauge_{gauge}.strain [-]");
    let (rows, mut truth) = if path.is_dir() {
        let run = path.join("strain.csv");
        if run.exists() {
            let truth = read_columns(
                &path.join("drill.csv"),
                &["t [s]", "rock.k_axial [N/m]", "rock.d_axial [N s/m]"],
            )
            .map(|r| r.into_iter().map(|v| [v[0], v[1], v[2]]).collect())
            .unwrap_or_default();
            (read_columns(&run, &["t [s]", &channel])?, truth)
        } else {
            (
                read_columns(&path.join("string.csv"), &["t [s]", &channel])?,
                Vec::new(),
            )
        }
    } else {
        (read_columns(path, &["t [s]", "strain [-]"])?, Vec::new())
    };
    let t: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    if path.is_dir() && truth.is_empty() {
        let b = &sc.drill_string.boundary;
        let (t0, t1) = (
            t.first().copied().unwrap_or(0.0),
            t.last().copied().unwrap_or(0.0),
        );
        truth = vec![
            [t0, b.k_axial_n_per_m, b.d_axial_n_s_per_m],
            [t1, b.k_axial_n_per_m, b.d_axial_n_s_per_m],
        ];
    }
    Ok(Input {
        strain: rows.iter().map(|r| r[1]).collect(),
        t,
        truth,
    })
}

/// The sampling period of `t`, checked uniform to 1e-6 of a period.
fn sample_period(t: &[f64]) -> Result<f64> {
    if t.len() < 2 {
        bail!("the signal has {} samples: too short", t.len());
    }
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    if let Some(i) = (1..t.len()).find(|&i| ((t[i] - t[i - 1]) - dt).abs() > 1e-3 * dt) {
        bail!(
            "the samples are not uniformly spaced: t[{i}] - t[{}] = {} s against the mean {dt} s",
            i - 1,
            t[i] - t[i - 1]
        );
    }
    Ok(dt)
}

const BLOW_CHANNELS: [(&str, &str); 19] = [
    ("model.k", "N/m"),
    ("model.k_std", "N/m"),
    ("model.d", "N s/m"),
    ("model.d_std", "N s/m"),
    ("model.k_identifiable", "-"),
    ("model.residual_rms", "-"),
    ("wave.k", "N/m"),
    ("wave.k_std", "N/m"),
    ("wave.d", "N s/m"),
    ("wave.d_std", "N s/m"),
    ("tracked.k", "N/m"),
    ("tracked.k_std", "N/m"),
    ("tracked.d", "N s/m"),
    ("tracked.d_std", "N s/m"),
    ("change", "-"),
    ("noise_std", "-"),
    ("incident_peak", "-"),
    ("clipped", "-"),
    ("blow", "-"),
];

fn blow_row(e: &BlowEstimate) -> [f64; 19] {
    let b = |x: &BoundaryEstimate| {
        [
            x.k_n_per_m,
            x.k_std_n_per_m,
            x.d_n_s_per_m,
            x.d_std_n_s_per_m,
        ]
    };
    let f = |v: bool| if v { 1.0 } else { 0.0 };
    let (m, w, t) = (b(&e.model), b(&e.wave), b(&e.tracked));
    [
        m[0],
        m[1],
        m[2],
        m[3],
        f(e.model.k_identifiable),
        e.model_residual_rms,
        w[0],
        w[1],
        w[2],
        w[3],
        t[0],
        t[1],
        t[2],
        t[3],
        f(e.change),
        e.noise_std,
        e.incident_peak,
        f(e.clipped),
        e.blow as f64,
    ]
}

/// What `summary.json` holds.
#[derive(Debug, serde::Serialize)]
struct EstimateSummary {
    input: String,
    sample_period_s: f64,
    samples: usize,
    blows: usize,
    clipped_blows: usize,
    change_alarms: Vec<f64>,
    k_identifiable_blows: usize,
    last: Option<BlowEstimate>,
    compute_s_per_blow: f64,
}

/// Runs `tophammer estimate`.
pub fn estimate(a: &EstimateArgs) -> Result<()> {
    let sc = Scenario::load(&a.scenario, &a.set)?;
    let input = read_input(&a.input, a.gauge, &sc)?;
    let dt = sample_period(&input.t)?;
    let p = EstimatorParams {
        gauge: a.gauge,
        hold_off_s: a.hold_off_s,
        ..Default::default()
    };
    let mut est = Estimator::new(&sc.drill_string, dt, &p)
        .with_context(|| format!("{}: building the estimator", a.scenario.display()))?;
    let name = sc.display_name(&a.scenario);
    let mut dir = sc.create_results_dir(&a.out, a.overwrite, ScenarioUse::Estimate, &name)?;
    let clock = std::time::Instant::now();
    let blows = match record_estimates(&mut est, &input, dt, dir.recorder()) {
        Ok(blows) => blows,
        Err(e) => return Err(crate::fail_folder(dir, e)),
    };
    let compute = clock.elapsed().as_secs_f64();
    let summary = EstimateSummary {
        input: a.input.display().to_string(),
        sample_period_s: dt,
        samples: input.strain.len(),
        blows: blows.len(),
        clipped_blows: blows.iter().filter(|b| b.clipped).count(),
        change_alarms: blows.iter().filter(|b| b.change).map(|b| b.t_s).collect(),
        k_identifiable_blows: blows.iter().filter(|b| b.model.k_identifiable).count(),
        last: blows.last().copied(),
        compute_s_per_blow: compute / blows.len().max(1) as f64,
    };
    let out = a.out.clone();
    let summary = crate::finish_run(
        dir,
        Ok(summary),
        |_| (false, 0.0),
        |_| plot((&out, sc.output.svg), &blows, &input.truth),
        true,
    )?;
    outln!(
        "{} blows, {} with k identifiable, {} change alarms; {:.2} ms per blow; results in {}",
        summary.blows,
        summary.k_identifiable_blows,
        summary.change_alarms.len(),
        1e3 * summary.compute_s_per_blow,
        out.display()
    );
    Ok(())
}

/// Feeds the strain of `input` (sampled every `dt` \[s\]) to `est`, recording every blow's
/// estimate (group `blows`) and its wave windows (group `waves`) into `rec`.
fn record_estimates(
    est: &mut Estimator,
    input: &Input,
    dt: f64,
    rec: &mut Recorder,
) -> Result<Vec<BlowEstimate>, SimError> {
    let gb = rec.add_group("blows", dt)?;
    for (n, u) in BLOW_CHANNELS {
        rec.add_channel(gb, n, u)?;
    }
    let gw = rec.add_group("waves", dt)?;
    for (n, u) in [("incident", "-"), ("reflected", "-"), ("force", "N")] {
        rec.add_channel(gw, n, u)?;
    }
    let geo = *est.geometry();
    let t0 = input.t[0];
    let mut blows = Vec::new();
    // pad before the start so that a blow at t = 0 (an impact run) has its quiet part
    let pad = est.pre_samples();
    let first = input.strain[0];
    let samples = std::iter::repeat_n(first, pad).chain(input.strain.iter().copied());
    for s in samples {
        let Some(mut e) = est.push(s)? else { continue };
        e.t_s += t0 - pad as f64 * dt;
        rec.record(gb, e.t_s, &blow_row(&e))?;
        let r = est.last_record();
        for n in 0..geo.window_steps {
            let t = e.t_s + (geo.delay_steps + n) as f64 * dt;
            let v = [
                r[geo.delay_steps + n],
                r[geo.delay_steps + geo.window_steps + n],
                est.incident_force()[n],
            ];
            rec.record(gw, t, &v)?;
        }
        blows.push(e);
    }
    Ok(blows)
}

type Curve = (Vec<f64>, Vec<f64>);

/// The curves of one quantity: the model fit, its one-sigma band, tracked, wave fit, truth.
fn curves(
    blows: &[&BlowEstimate],
    truth: &[[f64; 3]],
    get: fn(&BoundaryEstimate) -> [f64; 2],
    col: usize,
) -> [Curve; 6] {
    let of = |f: &dyn Fn(&BlowEstimate) -> f64| -> Curve {
        (
            blows.iter().map(|b| b.t_s).collect(),
            blows.iter().map(|b| f(b) / 1e6).collect(),
        )
    };
    [
        of(&|b| get(&b.model)[0]),
        of(&|b| get(&b.model)[0] + get(&b.model)[1]),
        of(&|b| get(&b.model)[0] - get(&b.model)[1]),
        of(&|b| get(&b.tracked)[0]),
        of(&|b| get(&b.wave)[0]),
        (
            truth.iter().map(|r| r[0]).collect(),
            truth.iter().map(|r| r[col] / 1e6).collect(),
        ),
    ]
}

/// A panel of the six curves of [`curves`] (empty ones left out).
fn panel<'a>(label: &str, c: &'a [Curve; 6]) -> Panel<'a> {
    let names = [
        "model fit",
        "+1 sigma",
        "-1 sigma",
        "tracked",
        "wave fit",
        "true",
    ];
    Panel {
        y_label: label.to_string(),
        series: c
            .iter()
            .zip(names)
            .filter(|(v, _)| !v.0.is_empty())
            .map(|(v, n)| Series {
                label: n,
                x: &v.0,
                y: &v.1,
            })
            .collect(),
    }
}

/// `estimates.png`: per-blow `d` and `k` of the model fit with one-sigma bands, the tracked
/// value, the wave fit, and the truth when known.
fn plot(
    (out, svg): (&Path, bool),
    blows: &[BlowEstimate],
    truth: &[[f64; 3]],
) -> Result<(), tophammer::SimError> {
    let ok: Vec<&BlowEstimate> = blows.iter().filter(|b| !b.clipped).collect();
    let d = curves(&ok, truth, |e| [e.d_n_s_per_m, e.d_std_n_s_per_m], 2);
    let k = curves(&ok, truth, |e| [e.k_n_per_m, e.k_std_n_per_m], 1);
    let fig = Figure::new(
        "bit-rock boundary estimates per blow",
        "t [s]",
        vec![panel("d [MN s/m]", &d), panel("k [MN/m]", &k)],
    );
    line_plot_and_svg(&out.join("estimates.png"), svg, &fig)
}
