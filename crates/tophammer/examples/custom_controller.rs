//! A controller written against the public API alone: feed to a target depth, then stop.
//!
//! `DepthStop` is a proportional position controller on the hole depth: the feed valve command
//! is the remaining distance over a 0.5 mm band, `u = (target - depth) / 0.5 mm`, limited to
//! [0, 1] (fully open far from the target, closing as it nears it, closed past it: the hole
//! keeps the deepest point the bit reached, so backing off would not make it shallower). The test
//! `tests/control_example.rs` runs this controller through the library; `cargo test` also
//! builds this file as an example, and `cargo run --example custom_controller` runs it.

use tophammer::control::{Commands, Controller, Measurements};
use tophammer::record::Recorder;
use tophammer::scenario::Scenario;

/// Feeds to the depth `target_m` and holds it there.
pub struct DepthStop {
    /// Depth at which the feed stops [m].
    pub target_m: f64,
    /// Sample period [s].
    pub period_s: f64,
}

impl Controller for DepthStop {
    fn update(&mut self, _t: f64, m: &Measurements) -> Commands {
        let u = ((self.target_m - m.depth_m) / 0.5e-3).clamp(0.0, 1.0);
        Commands {
            feed_valve: Some(u),
            ..Default::default()
        }
    }
    fn sample_period(&self) -> f64 {
        self.period_s
    }
}

/// Runs the paper's scenario for `duration_s` with `DepthStop` at `target_m`; returns the
/// final depth [m].
pub fn drill_to(target_m: f64, duration_s: f64) -> Result<f64, Box<dyn std::error::Error>> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper.toml");
    let mut sc = Scenario::load(&path, &[])?;
    sc.drilling.duration_s = duration_s;
    sc.drilling.strain_period_s = 1e-4;
    let mut rec = Recorder::in_memory();
    let mut ctrl = DepthStop {
        target_m,
        period_s: 1e-3,
    };
    // the scenario's drill, sensors and run, with this controller in place of `[controller]`
    let (sum, _state) = sc.run(&mut rec, Some(&mut ctrl), None, |_| {})?;
    Ok(sum.final_depth_m)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let depth = drill_to(0.005, 0.6)?;
    println!("stopped at {:.2} mm (target 5 mm)", depth * 1e3);
    Ok(())
}
