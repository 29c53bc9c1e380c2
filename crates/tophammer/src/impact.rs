//! One percussion pulse on the drill string alone (`tophammer impact`), as in the paper's Fig. 7:
//! the gauge strain and stress, bit motion, boundary force and the energy split of the blow.
//!
//! # Energy split
//!
//! ```text
//! W_blow   = sum_k F_k (x_drill[k+1] - x_drill[k])        work of the impact force (exact for ZOH)
//! W_rock   = integral F_boundary v_bit dt                  work done on the bit-rock boundary
//! E_string = kinetic + strain energy left in the string at the end
//! W_damp   = W_blow - W_rock - E_string                   Rayleigh damping in the string
//! ```
//!
//! `W_rock / W_blow` is the fraction of the blow that reached the rock by the end of the run;
//! the rest was reflected back into the string and is either still there or was damped.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::drill_string::{
    DrillStringModel, DrillStringParams, ReducedString, StringInputs, StringModel, StringState,
    WaveState, WaveString,
};
use crate::error::{all_of, check_param, check_positive, ConfigError, ModelError, SimError};
use crate::files::resolve_path;
use crate::hammer::{contact_step, DrillEnd, Piston, PistonParams, PistonState};
use crate::record::{Recorder, StopFlag};

/// The force pulse at the drill end.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "snake_case", deny_unknown_fields)]
pub enum PulseSpec {
    /// Linear rise, flat top, linear fall.
    Trapezoid {
        /// Peak force \[N\].
        amplitude_n: f64,
        /// Rise time \[s\].
        rise_time_s: f64,
        /// Duration of the flat top \[s\].
        flat_time_s: f64,
        /// Fall time \[s\].
        fall_time_s: f64,
    },
    /// Points `[t [s], F [N]]`, linearly interpolated, zero outside.
    Table {
        /// The points, times increasing.
        points: Vec<[f64; 2]>,
    },
    /// A CSV file with header `t [s],force [N]`; loaded into a `Table` when the scenario is read.
    TableFile {
        /// Path, relative to the scenario file.
        path: PathBuf,
    },
}

impl Default for PulseSpec {
    fn default() -> Self {
        // 200 MPa incident stress on the 17 cm^2 rod (docs/sources.md: 150-300 MPa), 200 us long
        // with 20 us ramps: about 300 J, a large drifter's blow.
        PulseSpec::Trapezoid {
            amplitude_n: 200e6 * 17e-4,
            rise_time_s: 20e-6,
            flat_time_s: 160e-6,
            fall_time_s: 20e-6,
        }
    }
}

impl PulseSpec {
    /// The force at time `t` after the start of the pulse \[N\].
    pub fn force(&self, t: f64) -> f64 {
        match self {
            PulseSpec::Trapezoid {
                amplitude_n,
                rise_time_s,
                flat_time_s,
                fall_time_s,
            } => {
                let (a, r, f, d) = (*amplitude_n, *rise_time_s, *flat_time_s, *fall_time_s);
                if t <= 0.0 || t >= r + f + d {
                    0.0
                } else if t < r {
                    a * t / r
                } else if t <= r + f {
                    a
                } else {
                    a * (r + f + d - t) / d
                }
            }
            PulseSpec::Table { points } => interpolate(points, t),
            PulseSpec::TableFile { .. } => f64::NAN,
        }
    }

    /// Duration of the pulse \[s\].
    pub fn duration(&self) -> f64 {
        match self {
            PulseSpec::Trapezoid {
                rise_time_s,
                flat_time_s,
                fall_time_s,
                ..
            } => rise_time_s + flat_time_s + fall_time_s,
            PulseSpec::Table { points } => points.last().map_or(0.0, |p| p[0]),
            PulseSpec::TableFile { .. } => 0.0,
        }
    }

    fn validate(&self) -> Result<(), ModelError> {
        match self {
            PulseSpec::Trapezoid {
                amplitude_n,
                rise_time_s,
                flat_time_s,
                fall_time_s,
            } => all_of([
                check_param("pulse.amplitude_n", *amplitude_n, true, "must be finite"),
                check_positive("pulse.rise_time_s", *rise_time_s),
                check_param(
                    "pulse.flat_time_s",
                    *flat_time_s,
                    *flat_time_s >= 0.0,
                    "must be >= 0",
                ),
                check_positive("pulse.fall_time_s", *fall_time_s),
            ]),
            PulseSpec::Table { points } => all_of(
                std::iter::once(check_param(
                    "pulse.points",
                    points.len() as f64,
                    points.len() >= 2,
                    "needs at least two [t, F] points",
                ))
                .chain(points.windows(2).enumerate().map(|(i, w)| {
                    check_param(
                        &format!("pulse.points[{}][0]", i + 1),
                        w[1][0],
                        w[1][0] > w[0][0],
                        "times must increase",
                    )
                }))
                .chain(points.iter().enumerate().map(|(i, p)| {
                    check_param(
                        &format!("pulse.points[{i}][1]"),
                        p[1],
                        true,
                        "must be finite",
                    )
                })),
            ),
            PulseSpec::TableFile { .. } => Ok(()),
        }
    }
}

fn interpolate(points: &[[f64; 2]], t: f64) -> f64 {
    let (Some(first), Some(last)) = (points.first(), points.last()) else {
        return 0.0;
    };
    if t < first[0] || t > last[0] {
        return 0.0;
    }
    let i = points
        .partition_point(|p| p[0] <= t)
        .clamp(1, points.len() - 1);
    let (a, b) = (points[i - 1], points[i]);
    a[1] + (b[1] - a[1]) * (t - a[0]) / (b[0] - a[0])
}

/// Settings of the single-pulse experiment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ImpactParams {
    /// The pulse.
    pub pulse: PulseSpec,
    /// Simulated time \[s\].
    pub duration_s: f64,
    /// Recording period \[s\] (at least the string's time step).
    pub sample_period_s: f64,
    /// The piston that strikes the drill end instead of the prescribed `pulse` (none: the
    /// pulse), docs/model/hammer.md.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub piston: Option<PistonParams>,
    /// v0: the piston's impact velocity \[m/s\] (with `impact.piston`).
    pub impact_velocity_m_per_s: f64,
}

impl Default for ImpactParams {
    fn default() -> Self {
        Self {
            pulse: PulseSpec::default(),
            // about 2.4 round trips of the 3.25 m string (2 L / c = 1.26 ms at c = 5172 m/s)
            duration_s: 3e-3,
            sample_period_s: 1e-6,
            piston: None,
            // a hydraulic top hammer's 8-12 m/s (docs/sources.md)
            impact_velocity_m_per_s: 10.0,
        }
    }
}

impl ImpactParams {
    /// Loads a `table_file` pulse into a `table`.
    pub fn resolve_files(&mut self, base: &Path) -> Result<(), ConfigError> {
        if let PulseSpec::TableFile { path } = &self.pulse {
            let full = resolve_path(base, path);
            let points = read_pulse_csv(&full)?;
            self.pulse = PulseSpec::Table { points };
        }
        Ok(())
    }

    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), ModelError> {
        all_of([
            self.pulse.validate(),
            check_param(
                "duration_s",
                self.duration_s,
                self.duration_s > 0.0 && self.duration_s <= 10.0,
                "must be in (0, 10] s",
            ),
            check_positive("sample_period_s", self.sample_period_s),
            check_param(
                "impact_velocity_m_per_s",
                self.impact_velocity_m_per_s,
                (0.0..=100.0).contains(&self.impact_velocity_m_per_s),
                "must be in [0, 100] m/s",
            ),
            self.piston
                .as_ref()
                .map_or(Ok(()), |p| p.validate("impact.piston")),
        ])
    }
}

/// Reads `t [s],force [N]` rows.
fn read_pulse_csv(path: &Path) -> Result<Vec<[f64; 2]>, ConfigError> {
    let err = |message: String| ConfigError::Parse {
        path: path.to_path_buf(),
        message,
    };
    let mut rdr = csv::Reader::from_path(path).map_err(|e| err(e.to_string()))?;
    let headers = rdr.headers().map_err(|e| err(e.to_string()))?.clone();
    let h: Vec<&str> = headers.iter().map(str::trim).collect();
    if h != ["t [s]", "force [N]"] {
        return Err(err(format!(
            "header must be `t [s],force [N]`, found `{}`",
            h.join(",")
        )));
    }
    let mut points = Vec::new();
    for (i, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(|e| err(e.to_string()))?;
        let parse = |j: usize| -> Result<f64, ConfigError> {
            rec.get(j)
                .and_then(|s| s.trim().parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    err(format!(
                        "row {}: column {} is not a finite number",
                        i + 2,
                        j + 1
                    ))
                })
        };
        points.push([parse(0)?, parse(1)?]);
    }
    Ok(points)
}

/// Figures of one blow.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ImpactSummary {
    /// Most compressive stress at the first gauge \[Pa\] (negative: compression).
    pub peak_gauge_stress_pa: f64,
    /// Work of the impact force \[J\].
    pub blow_energy_j: f64,
    /// Work done on the bit-rock boundary by the end of the run \[J\].
    pub rock_energy_j: f64,
    /// `rock_energy / blow_energy` \[-\].
    pub rock_energy_fraction: f64,
    /// Kinetic plus strain energy left in the string \[J\].
    pub string_energy_end_j: f64,
    /// Energy dissipated by Rayleigh damping in the string \[J\].
    pub rayleigh_dissipated_j: f64,
    /// Simulated time \[s\].
    pub simulated_s: f64,
    /// Steps taken.
    pub steps: u64,
    /// Whether the run was stopped before its end.
    pub interrupted: bool,
    /// The piston's figures (with `impact.piston`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub piston: Option<PistonSummary>,
}

/// The piston's energy split of one blow: `kinetic_in = blow_energy + contact_loss + end`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PistonSummary {
    /// m v0^2 / 2: the piston's kinetic energy at impact \[J\].
    pub kinetic_energy_in_j: f64,
    /// The piston's energy (kinetic plus strain) at the end: returned to it \[J\].
    pub energy_end_j: f64,
    /// The work of closing a gap within a step (docs/model/hammer.md) \[J\].
    pub contact_loss_j: f64,
    /// The piston's mean velocity at the end \[m/s\] (its rebound, if negative).
    pub velocity_end_m_per_s: f64,
    /// The contact force's peak \[N\].
    pub peak_force_n: f64,
}

/// The piston of an impact run: the model, the drill end's response, its state and figures.
struct PistonRun<St> {
    piston: Piston,
    end: DrillEnd<St>,
    state: PistonState,
    force: f64,
    summary: PistonSummary,
}

/// The piston's channels after the string's, name and unit.
const PISTON_CHANNELS: [(&str, &str); 4] = [
    ("piston.face_displacement", "m"),
    ("piston.face_velocity", "m/s"),
    ("piston.velocity", "m/s"),
    ("piston.energy", "J"),
];

impl<St: Clone> PistonRun<St> {
    fn new<S: StringModel<State = St>>(
        p: &PistonParams,
        s: &S,
        v0: f64,
    ) -> Result<Self, ModelError> {
        let piston = Piston::new(p.clone(), s.dt(), "impact.piston")?;
        let mut state = piston.initial_state();
        let e0 = piston.strike(&mut state, v0, 0.0);
        Ok(Self {
            end: DrillEnd::new(s),
            piston,
            state,
            force: 0.0,
            summary: PistonSummary {
                kinetic_energy_in_j: e0,
                ..Default::default()
            },
        })
    }

    /// After the step taken with the last force, from the drill end at `x_prev` \[m\]: the
    /// contact solved, the step corrected (`outputs` refills `y`, the string's outputs, if
    /// it moved), the piston's figures and its channels into `extra`. Returns the force.
    fn after_step<S: StringModel<State = St>>(
        &mut self,
        (s, st, inputs): (&S, &mut St, &mut StringInputs),
        (y, extra): (&mut [f64], &mut [f64]),
        (rows, x_prev): ([usize; 3], f64),
        outputs: impl Fn(&St, &StringInputs, &mut [f64]),
    ) -> f64 {
        let x_u_v = rows.map(|i| y[i]);
        let piston = Some((&self.piston, &mut self.state));
        let h = contact_step(&self.end, piston, None, (s, st, inputs), self.force, x_u_v);
        if h.force_n != self.force {
            outputs(st, inputs, y);
        }
        self.force = h.force_n;
        let sum = &mut self.summary;
        sum.peak_force_n = sum.peak_force_n.max(h.force_n);
        // the piston gives up F v_p dt, the string receives F dx_d
        sum.contact_loss_j += h.piston.work_out_j - h.force_n * (y[rows[0]] - x_prev);
        extra[0] = self.state.face_m;
        extra[1] = h.piston.face_velocity_m_per_s;
        extra[2] = self.piston.mean_velocity(&self.state);
        extra[3] = self.piston.energy_j(&self.state);
        h.force_n
    }

    /// The figures at the end of the run.
    fn finish(mut self) -> PistonSummary {
        self.summary.energy_end_j = self.piston.energy_j(&self.state);
        self.summary.velocity_end_m_per_s = self.piston.mean_velocity(&self.state);
        self.summary
    }
}

/// The name of the recording group of [`run_impact`].
pub const IMPACT_GROUP: &str = "string";

/// What [`run_impact_on`] needs of a string model beyond stepping it: its channels and the
/// energy it stores.
pub trait ImpactString: StringModel {
    /// Name and unit of every output, in index order.
    fn channels(&self) -> Vec<(String, String)>;
    /// Kinetic plus strain energy in the string (with the boundary spring's) \[J\].
    fn stored_energy_j(&self, state: &Self::State, inputs: &StringInputs) -> f64;
    /// The parameters the string was built from (its gauges and sections).
    fn string_params(&self) -> &DrillStringParams;
}

impl ImpactString for ReducedString {
    fn channels(&self) -> Vec<(String, String)> {
        let o = self.outputs().iter();
        o.map(|o| (o.name.clone(), o.unit.clone())).collect()
    }
    fn stored_energy_j(&self, state: &StringState, inputs: &StringInputs) -> f64 {
        // the modal string's energy, as the coupled run's balance takes it
        StringModel::stored_energy_j(self, state, inputs).unwrap_or(f64::NAN)
    }
    fn string_params(&self) -> &DrillStringParams {
        self.params()
    }
}

impl ImpactString for WaveString {
    fn channels(&self) -> Vec<(String, String)> {
        let o = self.outputs().iter();
        o.map(|o| (o.name.clone(), o.unit.clone())).collect()
    }
    fn stored_energy_j(&self, state: &WaveState, _inputs: &StringInputs) -> f64 {
        WaveString::stored_energy_j(self, state)
    }
    fn string_params(&self) -> &DrillStringParams {
        self.params()
    }
}

/// Simulates one pulse on the reduced string of `model` ([`run_impact_on`]).
pub fn run_impact(
    model: &DrillStringModel,
    params: &ImpactParams,
    recorder: &mut Recorder,
    stop: Option<&StopFlag>,
) -> Result<ImpactSummary, SimError> {
    run_impact_on(&model.reduced, params, recorder, stop)
}

/// Simulates one pulse (or the piston's blow, `impact.piston`) on the string model `s` and
/// records every string output plus the drill-end force in group [`IMPACT_GROUP`] (and the
/// piston's channels after them). Stops early (and says so in the summary) when `stop` is
/// raised.
pub fn run_impact_on<S: ImpactString>(
    s: &S,
    params: &ImpactParams,
    recorder: &mut Recorder,
    stop: Option<&StopFlag>,
) -> Result<ImpactSummary, SimError> {
    let dt = s.dt();
    let mut hammer = params
        .piston
        .as_ref()
        .map(|p| PistonRun::new(p, s, params.impact_velocity_m_per_s))
        .transpose()?;
    let group = recorder.add_group(IMPACT_GROUP, params.sample_period_s)?;
    recorder.add_channel(group, "string.drill_end.force", "N")?;
    let mut channels = s.channels();
    let n_out = channels.len();
    if hammer.is_some() {
        channels.extend(PISTON_CHANNELS.map(|(n, u)| (n.to_string(), u.to_string())));
    }
    for (name, unit) in &channels {
        recorder.add_channel(group, name, unit)?;
    }
    crate::simulator::describe_gauges(recorder, IMPACT_GROUP, s.string_params())?;
    let mut values = vec![0.0; channels.len() + 1];
    let idx = |name: &str| {
        s.output_index(name)
            .unwrap_or_else(|| panic!("standard output {name} missing"))
    };
    let (i_x, i_u, i_v, i_fb) = (
        idx("string.drill_end.displacement"),
        idx("string.bit.displacement"),
        idx("string.bit.velocity"),
        idx("string.bit.boundary_force"),
    );
    let i_stress = s.output_index("string.gauge_0.stress");
    let outputs_into = |st: &S::State, inputs: &StringInputs, out: &mut [f64]| {
        for (i, o) in out.iter_mut().enumerate() {
            *o = s.output(st, inputs, i);
        }
    };
    let time = |st: &S::State| S::steps_taken(st) as f64 * dt;
    let mut st = s.zero_state();
    let n_steps = (params.duration_s / dt).round() as u64;
    let mut sum = ImpactSummary::default();
    let mut x_prev = 0.0;
    let mut p_rock_prev = 0.0;
    let mut inputs = StringInputs::default();
    // record the initial state
    outputs_into(&st, &inputs, &mut values[1..=n_out]);
    if let Some(h) = &hammer {
        let (v0, e0) = (
            h.piston.mean_velocity(&h.state),
            h.summary.kinetic_energy_in_j,
        );
        values[n_out + 1..].copy_from_slice(&[0.0, 0.0, v0, e0]);
    }
    recorder.record_if_due(group, 0.0, &values)?;
    for k in 0..n_steps {
        if stop.is_some_and(StopFlag::is_stop_requested) {
            sum.interrupted = true;
            break;
        }
        let mut f = match &hammer {
            Some(h) => h.force,
            None => params.pulse.force((k as f64 + 0.5) * dt),
        };
        inputs.drill_axial_force_n = f;
        s.step(&mut st, &inputs);
        let t = time(&st);
        let (y, extra) = values[1..].split_at_mut(n_out);
        outputs_into(&st, &inputs, y);
        if let Some(h) = hammer.as_mut() {
            let at = ([i_x, i_u, i_v], x_prev);
            f = h.after_step((s, &mut st, &mut inputs), (y, extra), at, outputs_into);
        }
        values[0] = f;
        let y = &values[1..=n_out];
        if let Some((i, v)) = y.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(SimError::NonFinite {
                subsystem: "drill_string".into(),
                quantity: channels[i].0.clone(),
                value: *v,
                t,
            });
        }
        sum.blow_energy_j += f * (y[i_x] - x_prev);
        x_prev = y[i_x];
        let p_rock = y[i_fb] * y[i_v];
        sum.rock_energy_j += 0.5 * (p_rock + p_rock_prev) * dt;
        p_rock_prev = p_rock;
        if let Some(i) = i_stress {
            sum.peak_gauge_stress_pa = sum.peak_gauge_stress_pa.min(y[i]);
        }
        recorder.record_if_due(group, t, &values)?;
        sum.steps = k + 1;
    }
    sum.string_energy_end_j = ImpactString::stored_energy_j(s, &st, &inputs);
    sum.rayleigh_dissipated_j = sum.blow_energy_j - sum.rock_energy_j - sum.string_energy_end_j;
    sum.rock_energy_fraction = if sum.blow_energy_j != 0.0 {
        sum.rock_energy_j / sum.blow_energy_j
    } else {
        0.0
    };
    sum.simulated_s = time(&st);
    sum.piston = hammer.map(PistonRun::finish);
    Ok(sum)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trapezoid_and_table_agree() {
        let tr = PulseSpec::default();
        let PulseSpec::Trapezoid {
            amplitude_n: a,
            rise_time_s: r,
            flat_time_s: f,
            fall_time_s: d,
        } = tr
        else {
            unreachable!()
        };
        let table = PulseSpec::Table {
            points: vec![[0.0, 0.0], [r, a], [r + f, a], [r + f + d, 0.0]],
        };
        for i in 0..300 {
            let t = i as f64 * 1e-6;
            let (x, y) = (tr.force(t), table.force(t));
            assert!((x - y).abs() <= 1e-9 * a, "t = {t}: {x} vs {y}");
        }
        assert_eq!(tr.duration(), table.duration());
    }
}
