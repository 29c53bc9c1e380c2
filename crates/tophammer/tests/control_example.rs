//! Runs the controller of `examples/custom_controller.rs` (written against the public API
//! alone) through the library.

#[allow(dead_code)]
#[path = "../examples/custom_controller.rs"]
mod example;

#[test]
fn the_example_depth_stop_controller_stops_the_feed_near_its_target() {
    // The paper's rock, 0.6 s. With a target out of reach (1 m) the valve stays fully open:
    // that is the open-loop depth (measured 16.1 mm), which must pass 5 mm by more than 3 mm
    // or the test proves nothing. With a 5 mm target the proportional law closes the valve in
    // the last 0.5 mm; the 1 ms sample, the spool's lag and the closed valve's residual flow
    // let the cylinder run on by a few millimetres, and the hole keeps that deepest point
    // (issue 25: a hole does not get shallower; the law used to reverse the valve and report
    // the depth back at 5.12 mm). The depth must end past the target and within 3.5 mm of it
    // (measured 7.83 mm), half the open loop's.
    let target = 0.005;
    let free = example::drill_to(1.0, 0.6).unwrap();
    let depth = example::drill_to(target, 0.6).unwrap();
    assert!(
        free > target + 3e-3,
        "open-loop depth {:.3} mm (controlled {:.3} mm), expected > 8 mm",
        free * 1e3,
        depth * 1e3
    );
    assert!(
        depth >= target && depth < target + 3.5e-3,
        "final depth {:.3} mm, expected in [5, 8.5] mm",
        depth * 1e3
    );
}
