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
    // the last 0.5 mm and reverses it a little after an overshoot (the 1 ms sample and the
    // spool's lag let the cylinder run on about a millimetre first), so by 0.6 s the depth
    // must be back within 0.5 mm of the target (measured 5.12 mm).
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
        (depth - target).abs() < 0.5e-3,
        "final depth {:.3} mm, expected 5 mm +- 0.5 mm",
        depth * 1e3
    );
}
