//! The motion of a blow recorded in the `strain` group (`MotionRow`: the bit, the hole
//! bottom, the shank, the body and the piston, issue 21), on the bundled
//! `scenarios/hammer_rock.toml` shortened to two blows and recorded at every string step: the
//! recorded points against the indentation law (`rock/indentation.rs`, docs/model/rock.md)
//!
//! ```text
//! loading (z >= z_m):   f_c = k_l (z − h)
//! crater done:          h ← z_p = z_m − k_l (z_m − h) / k_u
//! ```
//!
//! and the hole bottom the record ends at against the depth the summary reports. The paper's
//! scenario keeps its channels (none of these: its files stay bit-identical).

#[path = "control_support.rs"]
mod support;

use support::{run, scenario};
use tophammer::simulator::{motion_channel, strain_channel, STRAIN_GROUP};

#[test]
fn the_recorded_blow_loads_along_k_l_and_leaves_the_laws_permanent_indentation() {
    // 20 ms: the strikes at 0 and 16.7 ms; every step recorded, so the deepest point of a
    // blow z_m is the deepest recorded point
    let sc = scenario(
        "hammer_rock.toml",
        &["drilling.duration_s=0.02", "drilling.strain_period_s=1e-6"],
    );
    let (sum, rec) = run(&sc);
    let col = |c: &str| {
        rec.column(STRAIN_GROUP, c)
            .unwrap_or_else(|| panic!("strain group lacks `{c}`"))
    };
    let (z, h, f) = (
        col(motion_channel::bit),
        col(motion_channel::hole_bottom),
        col(strain_channel::bit_boundary_force),
    );
    for c in [
        motion_channel::shank,
        motion_channel::body,
        motion_channel::piston,
    ] {
        col(c);
    }
    let p = sc.rock.indentation;
    let (kl, ku) = (p.loading_stiffness_n_per_m, p.unloading_stiffness_n_per_m);
    let (mut zm, mut loading, mut craters) = (h[0], 0, 0);
    for j in 1..z.len() {
        if h[j] != h[j - 1] {
            // a crater done at row j: the bottom is the permanent one of the loop. Rounding
            // of z_m − k_l (z_m − h)/k_u against the law's own: 1e-12 of z_m
            let zp = zm - kl * (zm - h[j - 1]) / ku;
            let tol = 1e-12 * zm.abs().max(1e-6);
            assert!(
                (h[j] - zp).abs() <= tol,
                "hole bottom after crater {craters}: measured {} m, expected z_p = {zp} m \
                 (z_m {zm} m), tol {tol} m",
                h[j]
            );
            (zm, craters) = (h[j], craters + 1);
            continue;
        }
        if z[j] >= zm && f[j] > 0.0 {
            // on loading: k_l (z − h) against the law's k_l z − k_l h, rounding of k_l |z|
            let expected = kl * (z[j] - h[j]);
            let tol = 1e-12 * kl * (z[j].abs() + h[j].abs());
            assert!(
                (f[j] - expected).abs() <= tol,
                "bit-rock force on loading at row {j}: measured {} N, expected k_l (z − h) = \
                 {expected} N, tol {tol} N",
                f[j]
            );
            loading += 1;
        }
        zm = zm.max(z[j]);
    }
    assert!(
        loading > 50 && craters >= 2,
        "the record saw {loading} loading points and {craters} craters: expected a blow's \
         loading (over 50 points at 1 us) and at least two craters"
    );
    let h_end = *h.last().unwrap();
    let drilled = sum.final_depth_m - sc.drilling.initial_depth_m;
    // the same sum of permanent indentations: exact to rounding
    assert!(
        (h_end - drilled).abs() <= 1e-12 * drilled,
        "hole bottom at the record's end: measured {h_end} m, expected the summary's depth \
         drilled {drilled} m, tol 1e-12 relative"
    );
}

#[test]
fn the_paper_scenario_records_no_blow_motion() {
    let sc = scenario("paper.toml", &["drilling.duration_s=1e-3"]);
    let (_, rec) = run(&sc);
    for (c, _) in tophammer::simulator::motion_channels(5) {
        assert!(
            rec.column(STRAIN_GROUP, c).is_none(),
            "paper.toml's strain group has `{c}`: its files would change"
        );
    }
}
