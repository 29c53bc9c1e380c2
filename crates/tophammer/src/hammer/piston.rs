//! The percussion piston as a travelling-wave line (method of characteristics, exact on the
//! string's time grid). See the module docs of [`crate::hammer`] for the equations.

use serde::{Deserialize, Serialize};

use crate::error::{all_of, check_param, check_positive, ModelError};

/// Parameters of the percussion piston (`percussion.piston`, `impact.piston`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PistonParams {
    /// L_p: piston length \[m\] (on the grid: `n c_p dt / 2`, `n` whole steps of round trip).
    pub length_m: f64,
    /// A_p: piston cross-section \[m^2\].
    pub area_m2: f64,
    /// E_p: Young's modulus of the piston \[Pa\].
    pub youngs_modulus_pa: f64,
    /// rho_p: density of the piston \[kg/m^3\].
    pub density_kg_per_m3: f64,
    /// How long after it strikes the piston stays in play \[s\]: it can be hit back by the
    /// waves returning from the bit until then; afterwards the return stroke takes it (its
    /// energy then counts as returned to the piston).
    pub contact_window_s: f64,
}

impl Default for PistonParams {
    fn default() -> Self {
        Self {
            // 2 L_p / c = 193 us: the default table pulse's 200 us (docs/model/hammer.md)
            length_m: 0.5,
            // the Table I rod's 17 cm^2: a piston of the rod's impedance (6.7 kg of steel)
            area_m2: 17e-4,
            // steel, as Table I's rod
            youngs_modulus_pa: 210e9,
            density_kg_per_m3: 7850.0,
            // four round trips of the paper's 3.25 m string (1.26 ms each)
            contact_window_s: 5e-3,
        }
    }
}

impl PistonParams {
    /// c_p = sqrt(E_p / rho_p) \[m/s\].
    pub fn wave_speed(&self) -> f64 {
        (self.youngs_modulus_pa / self.density_kg_per_m3).sqrt()
    }

    /// Z_p = E_p A_p / c_p \[N s/m\].
    pub fn impedance(&self) -> f64 {
        self.youngs_modulus_pa * self.area_m2 / self.wave_speed()
    }

    /// Checks the ranges; `key` is the section (`percussion.piston`, `impact.piston`).
    pub fn validate(&self, key: &str) -> Result<(), ModelError> {
        all_of([
            check_positive(&format!("{key}.length_m"), self.length_m),
            check_positive(&format!("{key}.area_m2"), self.area_m2),
            check_positive(&format!("{key}.youngs_modulus_pa"), self.youngs_modulus_pa),
            check_positive(&format!("{key}.density_kg_per_m3"), self.density_kg_per_m3),
            check_param(
                &format!("{key}.contact_window_s"),
                self.contact_window_s,
                self.contact_window_s > 0.0 && self.contact_window_s <= 10.0,
                "must be in (0, 10] s",
            ),
        ])
    }
}

/// The piston's changing part: the down-going wave arriving at its impact face over the
/// coming round trip, its impact face's displacement, its momentum and whether it is in play.
/// `Clone` and serialisable: part of a run's state.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PistonState {
    /// a: the down-going force wave (compression positive) arriving at the impact face over
    /// the next `n` steps, a ring \[N\].
    pub waves: Vec<f64>,
    /// The ring's slot of the coming step.
    pub head: usize,
    /// x_p: impact-face displacement in the string's frame (positive toward the bit) \[m\].
    pub face_m: f64,
    /// The piston's momentum, `m v_mean` \[N s\].
    pub momentum_n_s: f64,
    /// String steps left in play (0: taken by the return stroke, no contact).
    pub steps_left: u64,
}

/// A validated piston on a time grid of step `dt` (see [`crate::hammer`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Piston {
    /// The parameters it was built from.
    pub params: PistonParams,
    dt: f64,
    /// n: round trip `2 L_p / c_p` in steps.
    steps: usize,
    impedance: f64,
    mass: f64,
    window_steps: u64,
}

/// What one step of the piston did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PistonStep {
    /// F v_p dt: the energy the piston gave up over the step \[J\].
    pub work_out_j: f64,
    /// v_p: the impact face's velocity over the step \[m/s\].
    pub face_velocity_m_per_s: f64,
}

impl Piston {
    /// The piston of `params` on steps of `dt` \[s\]; `key` names the section in errors.
    pub fn new(params: PistonParams, dt: f64, key: &str) -> Result<Self, ModelError> {
        params.validate(key)?;
        let c = params.wave_speed();
        let steps = ((2.0 * params.length_m / (c * dt)).round() as usize).max(1);
        Ok(Self {
            impedance: params.impedance(),
            mass: params.density_kg_per_m3 * params.area_m2 * params.length_m,
            window_steps: (params.contact_window_s / dt).round() as u64,
            params,
            dt,
            steps,
        })
    }

    /// n: the round trip `2 L_p / c_p` in string steps (the pulse of an equal-impedance
    /// impact lasts `n dt`).
    pub fn round_trip_steps(&self) -> usize {
        self.steps
    }

    /// Z_p \[N s/m\].
    pub fn impedance(&self) -> f64 {
        self.impedance
    }

    /// m_p = rho_p A_p L_p \[kg\] (the length given; on the grid `n c_p dt / 2`).
    pub fn mass_kg(&self) -> f64 {
        self.mass
    }

    /// A piston at rest out of play, its ring allocated.
    pub fn initial_state(&self) -> PistonState {
        PistonState {
            waves: vec![0.0; self.steps],
            ..Default::default()
        }
    }

    /// The piston strikes: uniform velocity `v0` \[m/s\], unstressed, its impact face at the
    /// drill end `x_drill` \[m\]; in play for `contact_window_s`. Returns its kinetic energy
    /// `m v0^2 / 2` on the grid (`Σ a^2 dt / Z_p`) \[J\]. Allocation-free.
    pub fn strike(&self, st: &mut PistonState, v0: f64, x_drill: f64) -> f64 {
        // N = a + b = 0 and v = (a - b)/Z = v0 everywhere: a = Z v0 / 2, b = -Z v0 / 2
        let a = 0.5 * self.impedance * v0;
        st.waves.iter_mut().for_each(|w| *w = a);
        st.head = 0;
        st.face_m = x_drill;
        st.momentum_n_s = self.impedance * v0 * self.steps as f64 * self.dt / 2.0;
        st.steps_left = self.window_steps.max(1);
        self.energy_j(st)
    }

    /// Whether the piston is in play (it can touch the drill end).
    #[inline]
    pub fn in_play(st: &PistonState) -> bool {
        st.steps_left > 0
    }

    /// The contact force \[N\] (compression, `>= 0`) to hold over the coming step, given the
    /// drill end's displacement at the step's end `x_free + F g_x` \[m\] as affine in `F`
    /// (`g_x` \[m/N\]): zero if the face, moving freely, stays behind the drill end; else the
    /// force that closes the gap exactly at the step's end.
    #[inline]
    pub fn contact_force(&self, st: &PistonState, x_free: f64, g_x: f64) -> f64 {
        if !Self::in_play(st) {
            return 0.0;
        }
        let a = st.waves[st.head];
        let h = self.dt / self.impedance;
        let gap_free = x_free - st.face_m - 2.0 * a * h;
        if gap_free >= 0.0 {
            0.0
        } else {
            -gap_free / (g_x + h)
        }
    }

    /// After a step with contact force `f` \[N\] held over it: the wave reflected at the face
    /// returns after a round trip as `a - f` (free far end), the face moves by `v_p dt`. Ends
    /// the play after its window. Allocation-free.
    #[inline]
    pub fn finish_step(&self, st: &mut PistonState, f: f64) -> PistonStep {
        if !Self::in_play(st) {
            return PistonStep::default();
        }
        let a = st.waves[st.head];
        let v = (2.0 * a - f) / self.impedance;
        st.waves[st.head] = a - f;
        st.head = (st.head + 1) % self.steps;
        st.face_m += v * self.dt;
        st.momentum_n_s -= f * self.dt;
        st.steps_left -= 1;
        PistonStep {
            work_out_j: f * v * self.dt,
            face_velocity_m_per_s: v,
        }
    }

    /// The piston's energy, kinetic plus strain, `Σ a^2 dt / Z_p` \[J\] (each value of the
    /// ring carries the wave's energy flux `a^2 / Z_p` for one step). O(n).
    pub fn energy_j(&self, st: &PistonState) -> f64 {
        st.waves.iter().map(|a| a * a).sum::<f64>() * self.dt / self.impedance
    }

    /// v_mean: the velocity of the piston's centre of mass \[m/s\].
    pub fn mean_velocity(&self, st: &PistonState) -> f64 {
        st.momentum_n_s / self.grid_mass_kg()
    }

    /// The mass on the grid, `Z_p n dt / 2` \[kg\] (`rho_p A_p` times the grid length).
    fn grid_mass_kg(&self) -> f64 {
        self.impedance * self.steps as f64 * self.dt / 2.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A piston on a rigid anvil (`g_x = 0`, drill end fixed): the force is `Z v0` over one
    /// round trip (the wave of half the velocity doubles at a fixed end), then the piston
    /// leaves at `-v0` with all its energy: the free-fixed rod's elastic rebound.
    #[test]
    fn a_piston_on_a_rigid_anvil_rebounds_elastically_with_force_z_v() {
        let p = Piston::new(PistonParams::default(), 1e-6, "piston").unwrap();
        let mut st = p.initial_state();
        let v0 = 10.0;
        let e0 = p.strike(&mut st, v0, 0.0);
        let z = p.impedance();
        let n = p.round_trip_steps();
        let mut forces = Vec::new();
        for _ in 0..3 * n {
            let f = p.contact_force(&st, 0.0, 0.0);
            forces.push(f);
            p.finish_step(&mut st, f);
        }
        // exact arithmetic on the characteristics: the only error is rounding
        let tol = 1e-9 * z * v0;
        for (k, f) in forces.iter().enumerate() {
            let expect = if k < n { z * v0 } else { 0.0 };
            assert!(
                (f - expect).abs() <= tol,
                "contact force at step {k}: {f} N, expected {expect} N, tol {tol}"
            );
        }
        let v = p.mean_velocity(&st);
        assert!(
            (v + v0).abs() <= 1e-9 * v0,
            "rebound velocity {v} m/s, expected {} m/s, tol 1e-9 relative",
            -v0
        );
        let e = p.energy_j(&st);
        assert!(
            (e - e0).abs() <= 1e-9 * e0,
            "piston energy after rebound {e} J, expected {e0} J (no loss on a rigid anvil)"
        );
    }

    #[test]
    fn piston_parameters_out_of_range_are_refused_naming_the_key() {
        let bad = PistonParams {
            length_m: -1.0,
            ..Default::default()
        };
        let e = Piston::new(bad, 1e-6, "percussion.piston")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("percussion.piston.length_m") && e.contains("-1"),
            "{e}"
        );
    }
}
