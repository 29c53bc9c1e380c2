//! Summary figures that must not depend on where a run ends (issue 25).

#[path = "control_support.rs"]
mod support;

use support::{run, scenario};

#[test]
fn energy_per_blow_counts_completed_blows_only() {
    // The paper's blows start every 1/60 s and last about 0.2 ms; runs ending at 0.2, 0.2001
    // and 0.2002 s end before, inside and after the blow that starts at 0.2 s (rounded to a
    // step). The mean over the blows whose force has ended is the same for the three runs up
    // to the rounding of the last completed blow's sum (1e-9 relative), whatever the cut.
    let per_blow: Vec<(f64, u64)> = ["0.2", "0.2001", "0.2002"]
        .iter()
        .map(|d| {
            let sc = scenario(
                "paper.toml",
                &[
                    &format!("drilling.duration_s={d}"),
                    "drilling.strain_period_s=1e-4",
                ],
            );
            let (s, _) = run(&sc);
            (s.energy_per_blow_j, s.blows)
        })
        .collect();
    let (e0, _) = per_blow[0];
    assert!(e0 > 100.0, "energy per blow {e0} J");
    for &(e, blows) in &per_blow[1..] {
        assert!(
            (e - e0).abs() <= 1e-9 * e0,
            "energy per blow {e} J ({blows} blows struck) against {e0} J at 0.2 s"
        );
    }
}
