//! The bit-rock boundary is declared once (issue 24): a rock layer that leaves out a spring or
//! damper takes `drill_string.boundary`'s, so the README's override
//! `--set drill_string.boundary.d_axial_n_s_per_m=5e6` changes the run of the paper scenario;
//! a scenario that gives a value both in a layer and in `[drill_string.boundary]` is refused,
//! naming both keys.

#[path = "control_support.rs"]
mod support;

use std::path::Path;

use support::{run, scenario};
use tophammer::scenario::Scenario;
use tophammer::simulator::DRILL_GROUP;

/// 0.05 s of the paper scenario (three blows), the hydraulics recorded at 1 kHz.
const SHORT: &str = "drilling.duration_s=0.05";

#[test]
fn the_readme_override_of_the_string_boundary_changes_the_run() {
    let (base, rec_base) = run(&scenario("paper.toml", &[SHORT]));
    let (more, rec_more) = run(&scenario(
        "paper.toml",
        &[SHORT, "drill_string.boundary.d_axial_n_s_per_m=5e6"],
    ));
    // the rock under the bit is the string's boundary, with the paper's d multiplier (1 until
    // 0.3 s): exactly the value set
    let d = |rec: &tophammer::record::Recorder| rec.column(DRILL_GROUP, "rock.d_axial").unwrap()[1];
    assert_eq!(d(&rec_base), 4.63e6, "the paper's d in the run");
    assert_eq!(d(&rec_more), 5e6, "the overridden d in the run");
    // more rock damping resists the feed (eq. 29's b1 is d): a slower feed and a shallower hole
    assert!(
        more.final_depth_m < base.final_depth_m,
        "depth with d = 5e6: {} m, with 4.63e6: {} m: the override must slow the feed",
        more.final_depth_m,
        base.final_depth_m
    );
}

fn load_text(text: &str, overrides: &[&str]) -> Result<Scenario, String> {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scenario::from_toml_str(text, Path::new("twice.toml"), &o).map_err(|e| e.to_string())
}

#[test]
fn a_boundary_given_in_a_layer_and_in_the_string_is_refused_naming_both_keys() {
    let text = "[drill_string.boundary]\nd_axial_n_s_per_m = 4.63e6\n\
                [[rock_profile.layers]]\nfrom_m = 0.0\nto_m = 10.0\nd_axial_n_s_per_m = 5e6\n";
    let e = load_text(text, &[]).unwrap_err();
    for want in [
        "rock_profile.layers[0].d_axial_n_s_per_m",
        "drill_string.boundary.d_axial_n_s_per_m",
        "line 6",
        "(line 2)",
        "give it once",
    ] {
        assert!(e.contains(want), "the message must name `{want}`: {e}");
    }
    // a --set on either side is the same double declaration, located at --set
    let e = load_text(
        "[[rock_profile.layers]]\nfrom_m = 0.0\nto_m = 10.0\nk_axial_n_per_m = 2e8\n",
        &["drill_string.boundary.k_axial_n_per_m=3e8"],
    )
    .unwrap_err();
    assert!(e.contains("rock_profile.layers[0].k_axial_n_per_m") && e.contains("--set"));
    // the same key once on each side of different families is not a double declaration
    assert!(load_text(
        "[drill_string.boundary]\nd_axial_n_s_per_m = 4.63e6\n\
         [[rock_profile.layers]]\nfrom_m = 0.0\nto_m = 10.0\nk_axial_n_per_m = 2e8\n",
        &[],
    )
    .is_ok());
}

#[test]
fn a_layer_that_leaves_the_boundary_out_takes_the_strings() {
    // two layers: the first gives its own k (the string's d), the second neither
    let text = "[drill_string.boundary]\nd_axial_n_s_per_m = 3.0e6\n\
                [rock_profile]\ntransition_m = 0.0\n\
                [[rock_profile.layers]]\nfrom_m = 0.0\nto_m = 1.0\nk_axial_n_per_m = 2e8\n\
                [[rock_profile.layers]]\nfrom_m = 1.0\nto_m = 10.0\n";
    let sc = load_text(text, &[]).unwrap();
    let b = &sc.drill_string.boundary;
    let p = sc.rock_profile.resolved(b);
    let (top, deep) = (p.at(0.5, 0.0).boundary, p.at(5.0, 0.0).boundary);
    assert_eq!((top.k_axial_n_per_m, top.d_axial_n_s_per_m), (2e8, 3.0e6));
    assert_eq!(
        deep, *b,
        "the second layer is the string's boundary in every family"
    );
}
