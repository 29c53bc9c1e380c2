//! The contact-law seam of the coupled drill (`rock::ContactLaw`, `Drill::with_contact_law`):
//! a law of the user's with memory runs in the coupled loop, its memory is part of the run's
//! state (a run saved to bytes mid-way and restored continues it bit for bit), and the loop
//! applies it at every step (the rock work the loop integrates equals the law's closed-form
//! work of the path it remembers).

#[path = "control_support.rs"]
mod support;

use serde::{Deserialize, Serialize};
use support::scenario;
use tophammer::drill_string::ReducedString;
use tophammer::rock::ContactLaw;
use tophammer::scenario::Scenario;
use tophammer::simulator::{Drill, DrillState, StateOf, Stepper};

/// A bilinear indentation law with memory (Lundberg's kind): loading along `k u` (the rock's
/// `k`) beyond the deepest indentation `u_max` reached so far, unloading and reloading along
/// `r k (u - u_p)` with the permanent indentation `u_p = u_max (1 - 1/r)`, no tension. The
/// rock's damper is not used.
#[derive(Debug, Clone)]
struct Indenting {
    /// r: unloading stiffness over loading stiffness (> 1).
    ratio: f64,
}

/// What [`Indenting`] remembers.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
struct Indentation {
    /// u_max: the deepest indentation reached \[m\].
    u_max: f64,
}

impl Indenting {
    fn u_p(&self, m: &Indentation) -> f64 {
        m.u_max * (1.0 - 1.0 / self.ratio)
    }

    /// The work done on the rock along any path that reached `u_max` and is now at `u`:
    /// `k u_max^2 / 2 (1 - 1/r)` dissipated, plus `r k (u - u_p)_+^2 / 2` stored.
    fn work(&self, m: &Indentation, u: f64, k: f64) -> f64 {
        let stored = (u - self.u_p(m)).max(0.0);
        0.5 * k * m.u_max * m.u_max * (1.0 - 1.0 / self.ratio)
            + 0.5 * self.ratio * k * stored * stored
    }
}

impl ContactLaw for Indenting {
    type Memory = Indentation;

    fn is_linear(&self) -> bool {
        false
    }

    fn branch(&self, m: &Indentation, i: usize, (k, _): (f64, f64)) -> Option<[f64; 3]> {
        let ku = self.ratio * k;
        match i {
            0 => Some([k, 0.0, 0.0]),
            1 => Some([ku, 0.0, -ku * self.u_p(m)]),
            2 => Some([0.0, 0.0, 0.0]),
            _ => None,
        }
    }

    fn holds(&self, m: &Indentation, i: usize, (u, _): (f64, f64), _: (f64, f64)) -> bool {
        match i {
            0 => u >= m.u_max,
            1 => u >= self.u_p(m),
            _ => true,
        }
    }

    fn force(&self, m: &Indentation, (u, v): (f64, f64), (k, d): (f64, f64)) -> (f64, bool) {
        let f = if u >= m.u_max {
            k * u
        } else {
            self.ratio * k * (u - self.u_p(m)).max(0.0)
        };
        (f, k * u + d * v < 0.0)
    }

    fn remember(&self, m: &mut Indentation, (u, _): (f64, f64), _: (f64, f64)) {
        m.u_max = m.u_max.max(u);
    }
}

/// The paper scenario with every axial mode (a law that lets the bit lift off needs them), two
/// blows (0.03 s), on the indentation law with `r = 3`; `extra` overrides.
fn indenting(extra: &[&str]) -> (Scenario, Drill<ReducedString, Indenting>) {
    let mut o = vec![
        "drilling.duration_s=0.03",
        "drilling.strain_period_s=1e-4",
        "drill_string.modes.axial=95",
    ];
    o.extend_from_slice(extra);
    let sc = scenario("paper.toml", &o);
    let drill = support::drill(&sc)
        .with_contact_law(Indenting { ratio: 3.0 })
        .unwrap();
    (sc, drill)
}

/// Advances `state` to `until` with the scenario's open-loop commands.
fn step_to(
    drill: &Drill<ReducedString, Indenting>,
    sc: &Scenario,
    state: &mut StateOf<ReducedString, Indenting>,
    until: f64,
) {
    let mut stepper = Stepper::new(drill).unwrap();
    let h = drill.coupling().exchange_period_s;
    while state.t < until - 1e-9 {
        let cmds = sc.drilling.commands.values_at(state.t);
        drill
            .advance(&mut stepper, state, &cmds, state.t + h, &mut (), None)
            .unwrap();
    }
}

#[test]
fn a_law_with_memory_continues_from_a_saved_state_bit_for_bit() {
    let (sc, drill) = indenting(&[]);
    let mut whole = drill.initial_state().unwrap();
    step_to(&drill, &sc, &mut whole, 0.03);
    // mid-way, after the first blow: the law remembers its indentation
    let mut first = drill.initial_state().unwrap();
    step_to(&drill, &sc, &mut first, 0.02);
    assert!(
        first.bit.memory.u_max > 0.0,
        "the first blow indents the rock: u_max = {:e} m",
        first.bit.memory.u_max
    );
    let bytes = first.to_bytes().unwrap();
    let mut restored = DrillState::from_bytes(&bytes).unwrap();
    assert_eq!(restored, first, "the state's bytes restore it whole");
    step_to(&drill, &sc, &mut restored, 0.03);
    assert!(
        restored.to_bytes().unwrap() == whole.to_bytes().unwrap(),
        "the restored run differs from the uninterrupted one (u_max {:e} against {:e} m)",
        restored.bit.memory.u_max,
        whole.bit.memory.u_max
    );
}

#[test]
fn the_loop_integrates_the_work_of_the_law_it_applies() {
    // The rock work the loop integrates (the trapezoid of f_c v_b over every string step)
    // against the indentation law's closed form, a function of the deepest indentation it
    // remembers and of the bit's last position. The law's kinks at the branch changes make the
    // trapezoid's error first order in the step: measured 1.2 % at 1 us and 0.5 % at 0.5 us.
    // So: within 2 % at 1 us, and the error at least 1.8 times smaller at half the step (1.5
    // would do for first order with margin; 2.4 measured). A step that skipped the law (stale
    // memory, the model's boundary not cancelled) errs by tens of percent and does not converge.
    let error = |dt: &str| {
        let set = format!("drill_string.time_step_s={dt}");
        let (sc, drill) = indenting(&[&set]);
        let mut st = drill.initial_state().unwrap();
        step_to(&drill, &sc, &mut st, 0.03);
        let k = sc.drill_string.boundary.k_axial_n_per_m;
        let law = drill.contact_law();
        let expect = law.work(&st.bit.memory, st.bit.u, k);
        let got = st.totals.rock_work_j;
        let dissipated = 0.5 * k * st.bit.memory.u_max.powi(2) * (1.0 - 1.0 / law.ratio);
        eprintln!(
            "dt {dt} s: rock work {got:.4} J, the law's {expect:.4} J ({dissipated:.4} J \
             dissipated), u_max {:e} m",
            st.bit.memory.u_max
        );
        assert!(
            dissipated > 1.0,
            "the blows must indent the rock: {dissipated} J"
        );
        ((got - expect) / expect).abs()
    };
    let (e1, e2) = (error("1e-6"), error("0.5e-6"));
    assert!(
        e1 < 0.02,
        "rock work at 1 us: relative error {e1:.2e}, tolerance 2 %"
    );
    assert!(
        e1 / e2 > 1.8,
        "rock work: the error must fall with the step: {e1:.2e} at 1 us, {e2:.2e} at 0.5 us"
    );
}
