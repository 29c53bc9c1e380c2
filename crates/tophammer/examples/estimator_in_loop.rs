//! The bit-rock boundary estimator inside the control loop, closed: the drill is driven step
//! by step (`Drill::advance`); an observer hands every string step's gauge strain, with gauge
//! noise of 1 % of the paper's incident peak, to the streaming estimator (`Estimator::push`,
//! allocation-free); every 1 ms the controller sets the feed supply pressure from the
//! estimator's tracked rock damping `d`:
//!
//! ```text
//! p_feed = p_open * clamp(sqrt(d^ / d_ref), 0.6, 1.4),   d_ref = 4.63 MN s/m (Table I)
//! ```
//!
//! (more thrust on harder rock, less on soft; `p_open` the scenario's own command, held before
//! the first estimate). Run on scenarios/layered.toml against the open loop; the estimator
//! never reads the rock: the true boundary is logged beside each estimate only to compare.
//!
//! `tests/estimator_loop.rs` runs `drill_with_estimator` through the library; `cargo run
//! --release --example estimator_in_loop` runs both loops on the layered scenario.

use tophammer::control::CommandValues;
use tophammer::error::SimError;
use tophammer::estimator::{BlowEstimate, Estimator, EstimatorParams, GaussianNoise};
use tophammer::scenario::Scenario;
use tophammer::simulator::{DrillSummary, IntervalView, Observer, Stepper, StopReason};

/// Table I's damping, where the law keeps the scenario's feed pressure \[N s/m\].
pub const D_REF: f64 = 4.63e6;

/// The feed supply pressure for the estimated damping `d_hat` \[N s/m\] (module doc) \[Pa\].
pub fn feed_supply_for(p_open: f64, d_hat: f64) -> f64 {
    p_open * (d_hat / D_REF).sqrt().clamp(0.6, 1.4)
}

/// One blow's estimate beside the rock that was under the bit (for comparison only).
#[derive(Debug, Clone, Copy)]
pub struct LoggedBlow {
    /// The estimator's output.
    pub estimate: BlowEstimate,
    /// The rock's `(k, d)` at the interval the record closed in \[N/m, N s/m\].
    pub truth: [f64; 2],
}

/// Feeds the gauge strain of every string step, plus seeded noise, to the estimator.
pub struct EstimatorObserver {
    est: Estimator,
    noise: GaussianNoise,
    sigma: f64,
    truth: [f64; 2],
    rows: u64,
    /// Every blow estimated so far.
    pub log: Vec<LoggedBlow>,
}

impl EstimatorObserver {
    /// An estimator for `scenario`'s string at its time step, gauge noise `sigma` \[-\].
    pub fn new(scenario: &Scenario, sigma: f64) -> Result<Self, Box<dyn std::error::Error>> {
        let s = &scenario.drill_string;
        let est = Estimator::new(s, s.time_step_s, &EstimatorParams::default())?;
        Ok(Self {
            est,
            noise: GaussianNoise::new(7),
            sigma,
            truth: [0.0; 2],
            rows: 0,
            log: Vec::with_capacity(1024),
        })
    }

    /// The last blow's estimate, if any.
    pub fn last(&self) -> Option<&BlowEstimate> {
        self.log.last().map(|b| &b.estimate)
    }
}

impl Observer for EstimatorObserver {
    fn interval(&mut self, view: &IntervalView<'_>) -> Result<(), SimError> {
        let b = &view.rock.boundary;
        self.truth = [b.k_axial_n_per_m, b.d_axial_n_s_per_m];
        Ok(())
    }
    fn string_row_due(&self, _: f64) -> bool {
        true
    }
    fn string_row(&mut self, _: f64, row: &[f64]) -> Result<(), SimError> {
        // row[0]: gauge 0's strain (strain_channels)
        if self.rows == 0 {
            // the first blow comes at once: a quiet lead-in of the first sample before it
            for _ in 0..self.est.pre_samples() {
                let eps = row[0] + self.sigma * self.noise.sample();
                self.est.push(eps)?;
            }
        }
        self.rows += 1;
        let eps = row[0] + self.sigma * self.noise.sample();
        if let Some(mut estimate) = self.est.push(eps)? {
            estimate.t_s -= self.est.pre_samples() as f64 * self.est.geometry().dt_s;
            let truth = self.truth;
            self.log.push(LoggedBlow { estimate, truth });
        }
        Ok(())
    }
}

/// What a run of [`drill_with_estimator`] gives.
pub struct LoopRun {
    /// The run's summary.
    pub summary: DrillSummary,
    /// The blows estimated.
    pub log: Vec<LoggedBlow>,
    /// The feed supply pressure commanded at each 1 ms step \[Pa\].
    pub commanded: Vec<f64>,
}

/// Gauge noise of 1 % of the paper's incident strain (200 MPa / 210 GPa) \[-\].
pub const GAUGE_NOISE: f64 = 0.01 * 0.95e-3;

/// Drills `scenario` for `duration_s` \[s\] in 1 ms steps, closed loop (`closed`) or open,
/// with gauge noise `sigma` \[-\] on the strain the estimator reads.
pub fn drill_with_estimator(
    scenario: &Scenario,
    duration_s: f64,
    closed: bool,
    sigma: f64,
) -> Result<LoopRun, Box<dyn std::error::Error>> {
    let drill = scenario.drill()?;
    let mut stepper = Stepper::new(&drill)?;
    let mut state = drill.initial_state()?;
    let mut cmds: CommandValues = scenario.drilling.commands.values_at(0.0);
    let p_open = cmds.feed_supply_pressure_pa;
    let mut obs = EstimatorObserver::new(scenario, sigma)?;
    let mut commanded = Vec::new();
    let period = 1e-3;
    while state.t < duration_s - 1e-9 {
        let until = (state.t + period).min(duration_s);
        let report = drill.advance(&mut stepper, &mut state, &cmds, until, &mut obs, None)?;
        if report.reason != StopReason::Reached {
            break;
        }
        if let (true, Some(e)) = (closed, obs.last()) {
            cmds.feed_supply_pressure_pa = feed_supply_for(p_open, e.tracked.d_n_s_per_m);
        }
        commanded.push(cmds.feed_supply_pressure_pa);
    }
    Ok(LoopRun {
        summary: drill.summary(&state)?,
        log: obs.log,
        commanded,
    })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/layered.toml");
    let sc = Scenario::load(&path, &[])?;
    let duration = sc.drilling.duration_s;
    for closed in [false, true] {
        let LoopRun {
            summary: sum, log, ..
        } = drill_with_estimator(&sc, duration, closed, GAUGE_NOISE)?;
        println!(
            "{} loop, {duration} s: {:.2} mm deep, {} blows, reflected wave fraction {:.3}",
            if closed { "closed" } else { "open" },
            sum.final_depth_m * 1e3,
            sum.blows,
            sum.window_energy_ratio
        );
        for b in log.iter().step_by(10) {
            let e = &b.estimate;
            println!(
                "  t {:.3} s: d^ {:.2} +- {:.2} MN s/m (rock {:.2}), tracked {:.2}{}",
                e.t_s,
                e.model.d_n_s_per_m / 1e6,
                e.model.d_std_n_s_per_m / 1e6,
                b.truth[1] / 1e6,
                e.tracked.d_n_s_per_m / 1e6,
                if e.change { ", change" } else { "" }
            );
        }
    }
    Ok(())
}
