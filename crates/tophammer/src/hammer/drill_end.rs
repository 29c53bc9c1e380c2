//! The drill end's one-step response to its force: the string's state after a step is affine
//! in the drill-end force held over it, so a contact at the drill end (the piston's) is solved
//! exactly each step and the step corrected (as the bit end's implicit law, `rock/contact.rs`).

use crate::drill_string::{StringInputs, StringModel};

/// The unit response of the string model in force to the drill-end force: `z_1`, the state
/// one step after a unit drill-end force from rest, and its drill-end displacement and bit
/// displacement and velocity `(g_x, g_u, g_v)` \[m/N, m/N, m/(s N)\].
#[derive(Debug, Clone)]
pub struct DrillEnd<St> {
    i_x: usize,
    i_u: usize,
    i_v: usize,
    unit: St,
    g: [f64; 3],
}

/// A correction of a step by `δ` \[N\] of drill-end force: how the outputs moved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EndCorrection {
    /// δ \[N\].
    pub delta_n: f64,
    /// The drill-end displacement, the bit displacement and velocity after the correction.
    pub x_u_v: [f64; 3],
}

impl<St: Clone> DrillEnd<St> {
    /// The drill end of `string` (allocates: once per string model).
    pub fn new<S: StringModel<State = St>>(string: &S) -> Self {
        let out = |n: &str| {
            string
                .output_index(n)
                .expect("standard output of the string")
        };
        let mut e = Self {
            i_x: out("string.drill_end.displacement"),
            i_u: out("string.bit.displacement"),
            i_v: out("string.bit.velocity"),
            unit: string.zero_state(),
            g: [0.0; 3],
        };
        e.set_model(string);
        e
    }

    /// After the string model was replaced: its unit response anew.
    pub fn set_model<S: StringModel<State = St>>(&mut self, string: &S) {
        let mut z1 = string.zero_state();
        let unit = StringInputs {
            drill_axial_force_n: 1.0,
            ..Default::default()
        };
        string.step(&mut z1, &unit);
        let g = |i| string.output(&z1, &unit, i);
        self.g = [g(self.i_x), g(self.i_u), g(self.i_v)];
        self.unit = z1;
    }

    /// g_x: the drill end's displacement at the end of a step per unit drill-end force held
    /// over it \[m/N\].
    #[inline]
    pub fn g_x(&self) -> f64 {
        self.g[0]
    }

    /// Moves a step taken with drill-end force `inputs.drill_axial_force_n` to the one taken
    /// with `delta` more: `state += δ z_1`, the inputs and the outputs `x_u_v` (drill-end
    /// displacement, bit displacement and velocity at the step's end) with it.
    /// Allocation-free.
    #[inline]
    pub fn correct<S: StringModel<State = St>>(
        &self,
        string: &S,
        state: &mut St,
        inputs: &mut StringInputs,
        delta: f64,
        x_u_v: [f64; 3],
    ) -> EndCorrection {
        if delta != 0.0 {
            string.add_scaled(state, &self.unit, delta);
            inputs.drill_axial_force_n += delta;
        }
        EndCorrection {
            delta_n: delta,
            x_u_v: [
                x_u_v[0] + delta * self.g[0],
                x_u_v[1] + delta * self.g[1],
                x_u_v[2] + delta * self.g[2],
            ],
        }
    }
}
