//! Cost of the hydraulic circuits alone: the feed and rotation circuits advanced over 1 s of
//! simulated time in 0.1 ms exchange intervals, the way `Drill::run` calls
//! `feed.advance` / `rot.advance` (inputs held over each interval).
//!
//! Run: `cargo bench -p tophammer --bench hydraulics`. Commands are the paper scenario's
//! (`scenarios/paper.toml`: feed valve 1.0 at 160 bar, rotation valve 0.8 at 190 bar), from
//! rest, with two loads: `free` (no rock: the feed runs out at full speed, the motor spins up
//! against its drag) and `drilling` (30 kN against the feed, so it creeps, and 400 N m on
//! the motor). The time per sample is the cost of 1 s of simulated time; the real-time factor
//! of the circuits alone is its inverse.

use divan::{black_box, Bencher};
use tophammer::hydraulics::{
    FeedCircuit, FeedCircuitParams, FeedInputs, RotationCircuit, RotationCircuitParams,
    RotationInputs,
};
use tophammer::units::BAR;

fn main() {
    divan::main();
}

/// Exchange interval H of the coupled drill (`drilling.exchange_period_s`) [s].
const EXCHANGE_S: f64 = 1.0e-4;
/// Simulated time of one sample [s].
const SIMULATED_S: f64 = 1.0;

const LOADS: [&str; 2] = ["free", "drilling"];

/// (F_ext [N], T_load [N m]) of a load case.
fn load(name: &str) -> (f64, f64) {
    match name {
        "drilling" => (30.0e3, 400.0),
        _ => (0.0, 0.0),
    }
}

/// Both circuits over `SIMULATED_S` from rest.
#[divan::bench(args = LOADS, sample_count = 20, sample_size = 1)]
fn circuits_one_second(bencher: Bencher, load_case: &str) {
    let (f_ext, t_load) = load(load_case);
    let fin = FeedInputs {
        valve_command: 1.0,
        requested_supply_pressure_pa: 160.0 * BAR,
        external_force_n: f_ext,
    };
    let rin = RotationInputs {
        valve_command: 0.8,
        requested_supply_pressure_pa: 190.0 * BAR,
        load_torque_nm: t_load,
    };
    let mut feed = FeedCircuit::new(FeedCircuitParams::default()).expect("feed circuit");
    let mut rot = RotationCircuit::new(RotationCircuitParams::default()).expect("rotation");
    let n = (SIMULATED_S / EXCHANGE_S).round() as usize;
    bencher.bench_local(|| {
        let mut fs = feed.initial_state(0.0, 0.1);
        let mut rs = rot.initial_state(0.0);
        for k in 0..n {
            let t_next = (k + 1) as f64 * EXCHANGE_S;
            feed.advance(&mut fs, t_next, &fin).expect("feed advance");
            rot.advance(&mut rs, t_next, &rin)
                .expect("rotation advance");
        }
        black_box((fs.y, rs.y))
    });
}
