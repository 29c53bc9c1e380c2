//! Rock along the hole: layer values, smooth transitions, multipliers in time, validation.

#[path = "percussion_support.rs"]
mod support;

use support::assert_close;
use tophammer::drill_string::BoundaryParams;
use tophammer::rock::{RockLayer, RockProfile, RockProperties};
use tophammer::signal::Signal;

fn three_layers(transition_m: f64) -> RockProfile {
    RockProfile {
        layers: vec![
            RockLayer {
                from_m: 0.0,
                to_m: 2.0,
                ..Default::default()
            },
            RockLayer {
                from_m: 2.0,
                to_m: 3.0,
                k_axial_n_per_m: Some(450e6),
                d_axial_n_s_per_m: Some(6e6),
                k_lateral_n_per_m: Some(100e6),
                penetration_factor: 0.6,
                torque_factor: 1.3,
                ..Default::default()
            },
            RockLayer {
                from_m: 3.0,
                to_m: 10.0,
                k_axial_n_per_m: Some(200e6),
                d_axial_n_s_per_m: Some(3e6),
                penetration_factor: 1.4,
                torque_factor: 0.8,
                ..Default::default()
            },
        ],
        transition_m,
        ..Default::default()
    }
}

fn values(p: &RockProperties) -> [f64; 5] {
    [
        p.boundary.k_axial_n_per_m,
        p.boundary.d_axial_n_s_per_m,
        p.boundary.k_lateral_n_per_m,
        p.penetration_factor,
        p.torque_factor,
    ]
}

#[test]
fn layers_give_their_values_outside_the_transitions() {
    let prof = three_layers(0.4);
    prof.validate().unwrap();
    let t1 = BoundaryParams::default().k_lateral_n_per_m; // Table I for a lateral not given
    for (depth, expected) in [
        (-1.0, [300e6, 4.63e6, t1, 1.0, 1.0]), // above the first layer: its values
        (1.0, [300e6, 4.63e6, t1, 1.0, 1.0]),
        (1.8, [300e6, 4.63e6, t1, 1.0, 1.0]), // edge of the transition 1.8-2.2
        (2.5, [450e6, 6e6, 100e6, 0.6, 1.3]),
        (2.8, [450e6, 6e6, 100e6, 0.6, 1.3]),
        (3.2, [200e6, 3e6, t1, 1.4, 0.8]),
        (50.0, [200e6, 3e6, t1, 1.4, 0.8]), // below the last layer
    ] {
        assert_eq!(
            values(&prof.at(depth, 0.0)),
            expected,
            "values at {depth} m"
        );
    }
    // centre of a transition: the mean (smoothstep(1/2) = 1/2)
    let mid = values(&prof.at(2.0, 0.0));
    assert_close("k at the 2 m contact [N/m]", mid[0], 375e6, 0.0, 1e-14);
    assert_close("η at the 2 m contact [-]", mid[3], 0.8, 0.0, 1e-14);
}

#[test]
fn transitions_are_continuous_and_monotone() {
    let w = 0.4;
    let prof = three_layers(w);
    let h = 1e-4;
    let n = (4.0 / h) as usize;
    let mut prev = values(&prof.at(1.0, 0.0));
    let mut deltas_sign = [[0i8; 5]; 2];
    for i in 1..=n {
        let depth = 1.0 + i as f64 * h;
        let v = values(&prof.at(depth, 0.0));
        let which = usize::from(depth > 2.5);
        for j in 0..5 {
            let (a, b) = (prof.at(1.0, 0.0), prof.at(2.5, 0.0));
            let (lo, hi) = if which == 0 {
                (values(&a)[j], values(&b)[j])
            } else {
                (values(&b)[j], values(&prof.at(3.5, 0.0))[j])
            };
            // smoothstep's slope is at most 1.5/w: a sample step h moves a value by at most
            // 1.5 h/w of the jump between layers (plus round-off)
            let bound = 1.5 * h / w * (hi - lo).abs() * (1.0 + 1e-9) + 1e-9 * hi.abs();
            assert!(
                (v[j] - prev[j]).abs() <= bound,
                "value {j} jumps by {} at {depth} m, bound {bound}",
                v[j] - prev[j]
            );
            let s = (v[j] - prev[j]).signum() as i8;
            if (v[j] - prev[j]).abs() > 1e-9 * hi.abs() {
                let seen = &mut deltas_sign[which][j];
                assert!(
                    *seen == 0 || *seen == s,
                    "value {j} not monotone at {depth} m"
                );
                *seen = s;
            }
        }
        prev = v;
    }
}

#[test]
fn time_multipliers_scale_springs_and_dampers() {
    let prof = RockProfile {
        // Figs. 7-8: k up 5 %, d down 0.02 %
        k_multiplier: Signal::Series(vec![[0.0, 1.0], [1.0, 1.05]]),
        d_multiplier: Signal::Steps(vec![[0.0, 1.0], [0.5, 0.9998]]),
        ..Default::default()
    };
    prof.validate().unwrap();
    let p = prof.at(1.0, 1.0);
    assert_close(
        "k_x at 1 s [N/m]",
        p.boundary.k_axial_n_per_m,
        300e6 * 1.05,
        0.0,
        1e-15,
    );
    assert_close(
        "k_R at 1 s [N m/rad]",
        p.boundary.k_roll_n_m_per_rad,
        300e6 * 1.05,
        0.0,
        1e-15,
    );
    assert_close(
        "d_x at 1 s [N s/m]",
        p.boundary.d_axial_n_s_per_m,
        4.63e6 * 0.9998,
        0.0,
        1e-15,
    );
    let p0 = prof.at(1.0, 0.25);
    assert_close(
        "k_x at 0.25 s [N/m]",
        p0.boundary.k_axial_n_per_m,
        300e6 * 1.0125,
        0.0,
        1e-15,
    );
    assert_eq!(p0.boundary.d_axial_n_s_per_m, 4.63e6, "d before the step");
    assert_eq!(p0.penetration_factor, 1.0, "factors are not scaled in time");
}

#[test]
fn invalid_profiles_are_refused_naming_the_key_and_value() {
    let mut gap = three_layers(0.4);
    gap.layers[2].from_m = 3.5;
    let e = gap.validate().unwrap_err().to_string();
    assert!(
        e.contains("rock.layers[2].from_m") && e.contains("3.5"),
        "{e}"
    );
    let e = three_layers(1.5).validate().unwrap_err().to_string();
    assert!(e.contains("rock.layers[1] thickness"), "{e}");
    let mut neg = three_layers(0.4);
    neg.layers[1].penetration_factor = -0.1;
    let e = neg.validate().unwrap_err().to_string();
    assert!(
        e.contains("rock.layers[1].penetration_factor") && e.contains("-0.1"),
        "{e}"
    );
    let bad_mult = RockProfile {
        d_multiplier: Signal::Series(vec![[0.0, 1.0], [1.0, 0.0]]),
        ..Default::default()
    };
    let e = bad_mult.validate().unwrap_err().to_string();
    assert!(
        e.contains("rock.d_multiplier value") && e.contains("must be > 0"),
        "{e}"
    );
    let empty = RockProfile {
        layers: vec![],
        ..Default::default()
    };
    assert!(empty.validate().is_err(), "no layer");
}

#[test]
fn profiles_parse_from_toml() {
    let prof: RockProfile = toml::from_str(
        r#"
        transition_m = 0.1
        k_multiplier = { constant = 1.02 }
        [[layers]]
        from_m = 0.0
        to_m = 1.0
        [[layers]]
        from_m = 1.0
        to_m = 5.0
        d_axial_n_s_per_m = 5.0e6
        penetration_factor = 0.8
        "#,
    )
    .unwrap();
    prof.validate().unwrap();
    let p = prof.at(3.0, 0.0);
    assert_eq!(p.boundary.d_axial_n_s_per_m, 5.0e6);
    assert_close(
        "k_x [N/m]",
        p.boundary.k_axial_n_per_m,
        300e6 * 1.02,
        0.0,
        1e-15,
    );
    assert!(toml::from_str::<RockProfile>("[[layers]]\nhardness = 2.0\n").is_err());
}
