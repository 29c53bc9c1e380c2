//! A run with a tiny time step can still be stopped (issue 15): the coupled loop looks at the
//! stop flag every 65 536 string steps inside an exchange interval, not only between them.

#[path = "control_support.rs"]
mod support;

use support::scenario;
use tophammer::drill_string::StringModel;
use tophammer::record::StopFlag;
use tophammer::simulator::Stepper;

#[test]
fn a_stop_raised_inside_a_long_interval_ends_it_at_the_next_look() {
    // 1 ns steps and a 0.1 ms interval: 100 000 string steps in one interval. With the flag
    // raised before the interval, its string steps stop at the first look, after 65 536
    // steps (a quiet span may carry them up to 128 steps past it; here the first blow's
    // 200 us pulse covers the whole interval, so every step is stepped), and the interval is
    // not counted (time and interval index unchanged).
    let sc = scenario(
        "paper.toml",
        &[
            "drill_string.time_step_s=1e-9",
            "drilling.duration_s=1e-4",
            "drill_string.modes.axial=10",
        ],
    );
    let drill = sc.drill().unwrap();
    let mut state = drill.initial_state().unwrap();
    let mut stepper = Stepper::new(&drill).unwrap();
    let stop = StopFlag::new();
    let plant = stepper.begin_interval(&drill, &mut state).unwrap();
    stop.request_stop();
    let cmds = sc.drilling.commands.values_at(0.0);
    let whole = stepper
        .finish_interval(&drill, &mut state, &plant, &cmds, &mut (), Some(&stop))
        .unwrap();
    assert!(!whole, "the interval must end early");
    let steps = <tophammer::drill_string::ReducedString as StringModel>::steps_taken(&state.string);
    assert!(
        (65_536..65_536 + 128).contains(&steps),
        "{steps} string steps taken before the look at the flag, expected 65 536"
    );
    assert_eq!((state.t, state.interval), (0.0, 0));
    // and the run loop reports it as interrupted, not failed
    let mut st = drill.initial_state().unwrap();
    let stop = StopFlag::new();
    stop.request_stop();
    let sum = drill
        .run(
            &mut st,
            &sc.drilling,
            &mut tophammer::record::Recorder::in_memory(),
            Some(&stop),
            |_| {},
        )
        .unwrap();
    assert!(sum.interrupted);
}
