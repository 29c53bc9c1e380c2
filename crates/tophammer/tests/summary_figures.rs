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
            (s.percussion_work_per_blow_j, s.blows)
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

#[test]
fn a_run_with_a_longer_string_step_is_not_refused_for_an_impact_key() {
    // issue 25: `run` with drill_string.time_step_s = 2 us was refused because
    // impact.sample_period_s (1 us, a key `run` does not read) was below the step. A recording
    // period below the step records every step, for `impact` too.
    let sc = scenario(
        "paper.toml",
        &[
            "drill_string.time_step_s=2e-6",
            "drilling.strain_period_s=2e-6",
            "drilling.duration_s=0.01",
        ],
    );
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper.toml");
    sc.validate(&path).unwrap();
    let (s, rec) = run(&sc);
    assert!(s.blows >= 1);
    let t = rec.time("strain").unwrap();
    assert_eq!(t.len(), 5001, "every 2 us step of 10 ms and t = 0");
    let model = tophammer::drill_string::DrillStringModel::new(&sc.drill_string).unwrap();
    let mut rec = tophammer::record::Recorder::in_memory();
    let imp = tophammer::impact::run_impact(&model, &sc.impact, &mut rec, None).unwrap();
    let n = rec.time(tophammer::impact::IMPACT_GROUP).unwrap().len() as u64;
    assert_eq!(
        n,
        imp.steps + 1,
        "impact at a 1 us period on 2 us steps records every step"
    );
}
