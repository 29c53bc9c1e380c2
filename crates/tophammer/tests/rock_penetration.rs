//! Penetration from the wave (`rock.penetration = "indentation"`, `scenarios/indentation.toml`):
//! the rock fixed in the ground, the hole deepened by each blow's permanent indentation, the
//! feed loaded by the bit's contact force (`docs/model/rock.md`, "Penetration from the wave").
//! Issue 21 (the bundled scenario and its per-blow figures) and issue 25's contact items (a
//! retracting feed lifts the bit off the bottom; the depth stays at the deepest point).

#[path = "control_support.rs"]
mod support;

use support::{run, scenario};
use tophammer::simulator::{DrillState, Stepper};

#[test]
fn the_indentation_scenario_drills_by_the_permanent_indentation_of_its_blows() {
    // 0.1 s of scenarios/indentation.toml: 6 blows. Each completed blow leaves at least one
    // crater (the string's landings after a blow's rebound leave more); the depth over the
    // completed blows is the indentation per blow (the law's bottom, exactly); the
    // rock keeps for good a part of each blow's percussion work between 0 and Lundberg's
    // optimum 0.8145 (1 - k_l/k_u) = 0.543 for a rectangular pulse into a rigid bit (the
    // paper's bit is not rigid to the pulse and reflects part of it at its area step, so
    // less: measured below).
    let sc = scenario("indentation.toml", &["drilling.duration_s=0.1"]);
    let (s, _) = run(&sc);
    eprintln!(
        "indentation: {} blows, {} craters, depth {:.4e} m, {:.3e} m per blow, rock work \
         {:.2} J per blow of {:.2} J, efficiency {:.4}, penetration {:.3} m/min",
        s.blows,
        s.craters,
        s.final_depth_m,
        s.indentation_per_blow_m,
        s.rock_work_per_blow_j,
        s.percussion_work_per_blow_j,
        s.blow_efficiency,
        s.penetration_rate_m_per_min
    );
    // the same drill on eq. (29) (scenarios/paper.toml), for docs/model/rock.md's comparison
    let (r, _) = run(&scenario("paper.toml", &["drilling.duration_s=0.1"]));
    eprintln!(
        "rate law: {} blows, depth {:.4e} m, penetration {:.3} m/min, {:.2} J per blow, rock \
         work fraction {:.4}, feed work {:.2} J; indentation: rock work fraction {:.4}, feed \
         work {:.2} J",
        r.blows,
        r.final_depth_m,
        r.penetration_rate_m_per_min,
        r.percussion_work_per_blow_j,
        r.rock_work_fraction,
        r.feed_work_j,
        s.rock_work_fraction,
        s.feed_work_j
    );
    let completed = s.blows.saturating_sub(1);
    assert!(
        s.craters >= completed.max(3),
        "craters {}, blows {}: each completed blow leaves at least one",
        s.craters,
        s.blows
    );
    // the depth is the indentation per completed blow times their number (the blows, or one
    // fewer if the last is under way): within one blow's indentation of blows times it
    let ipb = s.indentation_per_blow_m;
    assert!(
        ipb > 0.0 && (s.final_depth_m - ipb * s.blows as f64).abs() <= ipb * (1.0 + 1e-9),
        "depth {:.6e} m against {} blows of {ipb:.6e} m (tolerance one blow)",
        s.final_depth_m,
        s.blows
    );
    let lundberg = 0.8145 * (1.0 - 1.0 / 3.0);
    assert!(
        s.blow_efficiency > 0.0 && s.blow_efficiency < lundberg,
        "efficiency per blow {:.4}: expected in (0, {lundberg:.4})",
        s.blow_efficiency
    );
}

#[test]
fn a_retracting_feed_lifts_the_bit_and_the_hole_keeps_its_deepest_bottom() {
    // The feed drills for 40 ms, then the valve reverses (-1 from 50 ms): the cylinder
    // retracts (after about 70 ms of the circuit's own dynamics), the string's frame with it;
    // the bit leaves the bottom (no contact force, the bit more than 1 mm above the hole
    // bottom at 0.25 s) and the depth stays where it was when the bit left, exactly; it never
    // decreases (a hole does not get shallower). Percussion off from 40 ms.
    let sc = scenario(
        "indentation.toml",
        &[
            "drilling.duration_s=0.25",
            "drilling.commands.feed_valve={ series = [[0.0, 1.0], [0.045, 1.0], [0.05, -1.0]] }",
            "drilling.commands.percussion_flow_m3_per_s={ series = [[0.0, 1.3333e-3], \
             [0.04, 1.3333e-3], [0.0401, 0.0]] }",
        ],
    );
    let drill = sc.drill().unwrap();
    let mut stepper = Stepper::new(&drill).unwrap();
    let mut st = drill.initial_state().unwrap();
    let h = drill.coupling().exchange_period_s;
    let mut deepest = 0.0f64;
    let (mut at_lift, mut was_off) = (None, false);
    while st.t < 0.25 - 1e-9 {
        let cmds = sc.drilling.commands.values_at(st.t);
        let until = st.t + h;
        drill
            .advance(&mut stepper, &mut st, &cmds, until, &mut (), None)
            .unwrap();
        assert!(
            st.hole_depth_m >= deepest,
            "the depth decreased at t = {:.4} s: {:.6e} m after {deepest:.6e} m",
            st.t,
            st.hole_depth_m
        );
        deepest = st.hole_depth_m;
        // the bit has left the bottom: the last crater closes as it leaves (the feed's
        // static indentation becomes permanent), then the depth stays; the string may land
        // again after its rebound on the damper (a new crater) before the retraction lifts it
        // for good: the last lift-off counts
        let off = st.feed_load.contact_n == 0.0;
        if st.t >= 0.05 && off && !was_off {
            at_lift = Some((st.t, st.hole_depth_m));
        }
        was_off = off;
    }
    let (t_lift, at_lift) = at_lift.unzip();
    assert!(
        t_lift.is_some_and(|t| t < 0.2),
        "the bit must leave the bottom for good before 0.2 s (left at {t_lift:?} s)"
    );
    let bottom = st.bit.memory.bottom_m;
    let z = st.bit.u + st.bit.frame_m;
    assert!(
        deepest > 1e-4,
        "the blows must deepen the hole before the retraction: {deepest:e} m"
    );
    assert_eq!(
        Some(st.hole_depth_m),
        at_lift,
        "the depth must stay where it was when the bit left the bottom"
    );
    assert!(
        z < bottom - 1e-3 && st.feed_load.contact_n.abs() < 1.0,
        "the retracted bit must be off the bottom: bit at {z:.4e} m, bottom {bottom:.4e} m \
         (expected at least 1 mm above it), feed load {:.3e} N",
        st.feed_load.contact_n
    );
}

#[test]
fn a_ground_fixed_run_continues_from_a_saved_state_bit_for_bit() {
    // The ground frame's state (the frame's position, the feed's low-passed load, the law's
    // crater) is in DrillState: saved to bytes after the first blow and restored, the run
    // ends where the uninterrupted one does, bit for bit.
    let sc = scenario("indentation.toml", &["drilling.duration_s=0.04"]);
    let drill = sc.drill().unwrap();
    let h = drill.coupling().exchange_period_s;
    let step_to = |st: &mut DrillState, until: f64| {
        let mut stepper = Stepper::new(&drill).unwrap();
        while st.t < until - 1e-9 {
            let cmds = sc.drilling.commands.values_at(st.t);
            let until = st.t + h;
            drill
                .advance(&mut stepper, st, &cmds, until, &mut (), None)
                .unwrap();
        }
    };
    let mut whole = drill.initial_state().unwrap();
    step_to(&mut whole, 0.04);
    let mut first = drill.initial_state().unwrap();
    step_to(&mut first, 0.025);
    assert!(first.bit.memory.craters >= 1, "a crater by 25 ms");
    let mut restored = DrillState::from_bytes(&first.to_bytes().unwrap()).unwrap();
    step_to(&mut restored, 0.04);
    assert!(
        restored.to_bytes().unwrap() == whole.to_bytes().unwrap(),
        "the restored run differs: depth {:e} against {:e} m",
        restored.hole_depth_m,
        whole.hole_depth_m
    );
}
