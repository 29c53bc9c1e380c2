//! Percussion: the impact force at the drill end of the string, paper section III.E.
//!
//! # Theory
//!
//! The hammer's piston strikes the shank at a frequency and with an amplitude that follow the
//! percussion flow (the paper's Figs. 5 and 6, measured correlations, not reproduced; here
//! tables the user can replace). Each blow applies the same normalised pulse shape `φ(τ)`:
//!
//! ```text
//! f = f_tab(Q_perc)                                  impact frequency [Hz]          (Fig. 5)
//! σ = σ_tab(Q_perc) · (p_perc / p_nom)^n             incident stress amplitude [Pa] (Fig. 6)
//! A_F = σ · A_rod                                    force amplitude [N]
//! F(t) = A_F,j · φ(t − t_j)     for t_j ≤ t < t_j + T_p,   0 between pulses
//! φ: piecewise linear through the profile table, peak 1, zero outside [0, T_p]
//! ```
//!
//! `t_j` is the start of blow `j`; the blow keeps the amplitude `A_F,j` set at its start.
//! `n = 1/2` by default: the fixed-stroke piston (`½ m v² ∝ p`, `σ = ρ c v / 2 ∝ v ∝ √p`), so
//! the blows follow the percussion pressure as eq. (29)'s power `Q_perc p_perc` does (at
//! `p_nom`, the paper scenario's 180 bar, the tables hold as they are). `n = 0` (the default
//! until 2026-12-18) makes the blows independent of the pressure (12.9 kW of percussion at
//! 0 bar). Even so a force prescribed at the drill end can do more work than `p Q` delivers
//! (the ringing string, docs/model/percussion.md): the summary's `percussion_power_ratio`
//! shows it; the physical cure is a piston model (the hammer issue, 21).
//!
//! Incident energy of one blow, for a force applied at the free end of a bar of impedance
//! `Z = E A / c` (all the work goes into the travelling wave, `v = F/Z`):
//!
//! ```text
//! W = ∫ F v dt = ∫ F² dt / Z = A_F² ∫ φ² dτ / Z
//! ```
//!
//! # Numerical form
//!
//! Blow timing is a phase accumulator, `ϕ ← ϕ + f(Q) Δt` with `Q` held over the step; a blow
//! starts when `ϕ` reaches an integer, at the fraction of the step where it does (so blow times
//! do not snap to the string's 1 us grid). [`Percussion::force`] returns the *mean* of `F` over
//! the step (the exact integral of the piecewise-linear profile divided by `Δt`), which the
//! string holds over the step (zero-order hold): the impulse of every blow is exact for any
//! `Δt`, and the energy `Σ F² Δt` converges as `Δt²`. Pulses do not overlap: [`Percussion::new`]
//! refuses a frequency table whose largest value exceeds `1/T_p`.

mod table;

pub use table::Table;

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{
    all_of, check_non_negative, check_param, check_positive, ConfigError, ModelError, Problems,
};
use crate::hammer::{DamperParams, PistonParams};
use crate::units::{BAR, LPM, MPA};
use table::{Interp, TableRules};

/// What [`Percussion::hold`] evaluates once for steps with the flow and pressure held.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PercussionHold {
    /// Phase advance per step, `f(Q) dt` \[-\].
    pub dphi: f64,
    /// Force amplitude of a blow struck now, `A_F` \[N\].
    pub amplitude_n: f64,
}

/// Parameters of the percussion force, section III.E.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PercussionParams {
    /// φ(τ): pulse profile, rows `[time since blow [s], normalised force [-]]`, first time 0,
    /// forces ≥ 0 (scaled here so that the peak is 1), section III.E. CSV header units
    /// `[s]`, `[-]`.
    pub pulse_profile: Table,
    /// f(Q): impact frequency, rows `[percussion flow [m^3/s], frequency [Hz]]`, Fig. 5.
    /// CSV header units `[m^3/s]`, `[Hz]`.
    pub frequency_hz_vs_flow_m3_per_s: Table,
    /// σ(Q): incident stress amplitude, rows `[percussion flow [m^3/s], stress [Pa]]`, Fig. 6.
    /// CSV header units `[m^3/s]`, `[Pa]`.
    pub stress_pa_vs_flow_m3_per_s: Table,
    /// A_rod: rod cross-section that turns stress into force \[m^2\], Table I.
    pub rod_area_m2: f64,
    /// p_nom: percussion pressure at which the stress table holds \[Pa\].
    pub nominal_pressure_pa: f64,
    /// n: exponent of the amplitude's pressure scaling `(p_perc/p_nom)^n` \[-\]; 1/2 = the
    /// fixed-stroke piston (default), 0 = the amplitude follows the flow only.
    pub amplitude_pressure_exponent: f64,
    /// The piston that strikes the drill end at each blow instead of the prescribed pulse
    /// (none: the pulse, the paper's default), docs/model/hammer.md: it strikes at
    /// `v0 = 2 σ / (ρ_p c_p)`, the velocity at which a piston of the rod's material gives the
    /// blow's stress amplitude `σ`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub piston: Option<PistonParams>,
    /// The damper between the rock-drill body and the shank, through which the feed force
    /// reaches the string under `rock.penetration = "indentation"` (docs/model/hammer.md,
    /// "Body and damper"; read there only).
    pub damper: DamperParams,
}

/// The default pulse: about 200 us long, rising to 97 % in 27 us, a slowly sagging plateau
/// (piston and shank a little off equal impedance) and a 35 us fall. Rows `[s, -]`.
pub fn default_pulse_profile() -> Vec<[f64; 2]> {
    // shape of measured incident pulses of hydraulic top hammers: 100-300 us long
    // (docs/sources.md), rise 20-30 us; times in us
    [
        [0.0, 0.0],
        [5.0, 0.08],
        [10.0, 0.3],
        [20.0, 0.8],
        [27.0, 0.97],
        [35.0, 1.0],
        [60.0, 0.98],
        [100.0, 0.94],
        [140.0, 0.9],
        [165.0, 0.82],
        [175.0, 0.6],
        [185.0, 0.3],
        [195.0, 0.08],
        [200.0, 0.0],
    ]
    .map(|[t, f]| [t * 1e-6, f])
    .to_vec()
}

/// The default impact-frequency correlation (Fig. 5 not reproduced): rows `[m^3/s, Hz]`,
/// 60 Hz at 80 L/min (22 cm^3 of oil per blow), 75 Hz at 120 L/min, off at no flow.
pub fn default_frequency_table() -> Vec<[f64; 2]> {
    // drifters strike at 33-83 Hz; ~60 Hz for a mid-size drifter at 80 L/min (docs/sources.md)
    [
        [0.0, 0.0],
        [30.0, 35.0],
        [50.0, 45.0],
        [80.0, 60.0],
        [100.0, 68.0],
        [120.0, 75.0],
    ]
    .map(|[q, f]| [q * LPM, f])
    .to_vec()
}

/// The default stress-amplitude correlation (Fig. 6 not reproduced): rows `[m^3/s, Pa]`,
/// 210 MPa at 80 L/min (255 J per blow with the default pulse on the Table I rod).
pub fn default_stress_table() -> Vec<[f64; 2]> {
    // incident stress 150-300 MPa (docs/sources.md); 255 J per blow at 60 Hz = 15 kW, a little
    // below the "300 J at 60 Hz, 18-19 kW" large drill of docs/sources.md (a mid-size drifter)
    [
        [0.0, 0.0],
        [30.0, 100.0],
        [50.0, 150.0],
        [80.0, 210.0],
        [100.0, 240.0],
        [120.0, 265.0],
    ]
    .map(|[q, s]| [q * LPM, s * MPA])
    .to_vec()
}

impl Default for PercussionParams {
    fn default() -> Self {
        Self {
            pulse_profile: Table::Rows(default_pulse_profile()),
            frequency_hz_vs_flow_m3_per_s: Table::Rows(default_frequency_table()),
            stress_pa_vs_flow_m3_per_s: Table::Rows(default_stress_table()),
            // Table I: A_rod = 17 cm^2
            rod_area_m2: 17e-4,
            // mid-size drifter working pressure, 180 bar (MWD median percussion pressure 190 bar)
            nominal_pressure_pa: 180.0 * BAR,
            // the fixed-stroke piston: impact energy ∝ p, so σ ∝ v ∝ √p (issue 25: with 0 the
            // blows did not depend on the pressure, 12.9 kW of percussion at 0 bar)
            amplitude_pressure_exponent: 0.5,
            piston: None,
            // docs/model/hammer.md, "Body and damper"
            damper: DamperParams::default(),
        }
    }
}

impl PercussionParams {
    /// Loads every table given as a CSV file (relative paths against `base_dir`).
    pub fn resolve_files(&mut self, base_dir: &Path) -> Result<(), ConfigError> {
        self.pulse_profile.resolve_file(base_dir, "s", "-")?;
        self.frequency_hz_vs_flow_m3_per_s
            .resolve_file(base_dir, "m^3/s", "Hz")?;
        self.stress_pa_vs_flow_m3_per_s
            .resolve_file(base_dir, "m^3/s", "Pa")
    }
}

/// The state of the percussion: `Clone`, serializable, owned by the caller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PercussionState {
    /// ϕ: fractional phase of the blow cycle in [0, 1) \[-\]; a blow starts when it reaches 1.
    pub phase: f64,
    /// Number of blows started.
    pub blows: u64,
    /// Time since the start of the latest blow at the end of the last step \[s\]; `None`
    /// before the first blow.
    pub time_since_blow_s: Option<f64>,
    /// Start time of the latest blow \[s\].
    pub last_blow_time_s: Option<f64>,
    /// A_F of the latest blow \[N\].
    pub blow_amplitude_n: f64,
}

impl PercussionState {
    /// A state whose phase is `phase` in [0, 1): 0 strikes at the first step.
    pub fn with_phase(phase: f64) -> Self {
        Self {
            phase,
            blows: 0,
            time_since_blow_s: None,
            last_blow_time_s: None,
            blow_amplitude_n: 0.0,
        }
    }
}

/// A validated percussion model.
#[derive(Debug, Clone, PartialEq)]
pub struct Percussion {
    /// The parameters it was built from.
    pub params: PercussionParams,
    /// φ: profile times \[s\] and normalised forces \[-\], peak 1.
    profile: Interp,
    /// ∫_0^{t_k} φ dτ at each profile node \[s\].
    cumulative: Vec<f64>,
    integral: f64,
    square_integral: f64,
    frequency: Interp,
    stress: Interp,
}

impl Percussion {
    /// Validates the tables (finite, non-negative, strictly increasing abscissae; the profile
    /// starts at 0 and has a positive peak; pulses cannot overlap at the highest tabulated
    /// frequency) and the scalars.
    pub fn new(params: PercussionParams) -> Result<Self, ModelError> {
        let mut p = Problems::new();
        let profile = p.part(Interp::new(
            &params.pulse_profile,
            &TableRules {
                key: "percussion.pulse_profile",
                x_name: "time_s",
                y_name: "force",
                min_rows: 2,
            },
        ));
        if let Some(profile) = &profile {
            p.check(check_param(
                "percussion.pulse_profile[0].time_s",
                profile.x[0],
                profile.x[0] == 0.0,
                "the profile must start at 0 s (the impact)",
            ));
            p.check(check_positive(
                "percussion.pulse_profile peak force",
                profile.max_y(),
            ));
        }
        let frequency = p.part(Interp::new(
            &params.frequency_hz_vs_flow_m3_per_s,
            &TableRules {
                key: "percussion.frequency_hz_vs_flow_m3_per_s",
                x_name: "flow_m3_per_s",
                y_name: "frequency_hz",
                min_rows: 1,
            },
        ));
        let stress = p.part(Interp::new(
            &params.stress_pa_vs_flow_m3_per_s,
            &TableRules {
                key: "percussion.stress_pa_vs_flow_m3_per_s",
                x_name: "flow_m3_per_s",
                y_name: "stress_pa",
                min_rows: 1,
            },
        ));
        if let (Some(profile), Some(frequency)) = (&profile, &frequency) {
            let duration = *profile.x.last().expect("at least two rows");
            let f_max = frequency.max_y();
            p.check(check_param(
                "percussion.frequency_hz_vs_flow_m3_per_s (largest frequency)",
                f_max,
                f_max * duration <= 1.0,
                &format!(
                    "must be <= 1/T_p = {} Hz so that pulses of length {duration} s do not overlap",
                    1.0 / duration
                ),
            ));
        }
        p.check(all_of([
            check_positive("percussion.rod_area_m2", params.rod_area_m2),
            check_positive("percussion.nominal_pressure_pa", params.nominal_pressure_pa),
            check_non_negative(
                "percussion.amplitude_pressure_exponent",
                params.amplitude_pressure_exponent,
            ),
            params
                .piston
                .as_ref()
                .map_or(Ok(()), |pp| pp.validate("percussion.piston")),
            params.damper.validate(),
        ]));
        let (mut profile, frequency, stress) = p.build(|| Some((profile?, frequency?, stress?)))?;
        let peak = profile.max_y();
        profile.y.iter_mut().for_each(|y| *y /= peak);
        let mut cumulative = vec![0.0; profile.x.len()];
        let mut square_integral = 0.0;
        for k in 1..profile.x.len() {
            let h = profile.x[k] - profile.x[k - 1];
            let (a, b) = (profile.y[k - 1], profile.y[k]);
            cumulative[k] = cumulative[k - 1] + h * (a + b) / 2.0;
            // ∫ of a linear function squared over the segment
            square_integral += h * (a * a + a * b + b * b) / 3.0;
        }
        let integral = *cumulative.last().expect("at least two rows");
        Ok(Self {
            params,
            profile,
            cumulative,
            integral,
            square_integral,
            frequency,
            stress,
        })
    }

    /// A state that strikes at the first step (phase 0).
    pub fn initial_state(&self) -> PercussionState {
        PercussionState::with_phase(0.0)
    }

    /// T_p: the pulse length, the last profile time \[s\].
    pub fn pulse_duration_s(&self) -> f64 {
        *self.profile.x.last().expect("validated")
    }

    /// φ(τ): the normalised profile at `tau` \[s\] since the blow (0 outside \[0, T_p\]).
    pub fn profile_at(&self, tau: f64) -> f64 {
        if !(0.0..=self.pulse_duration_s()).contains(&tau) {
            return 0.0;
        }
        self.profile.eval(tau)
    }

    /// ∫_0^{T_p} φ dτ \[s\].
    pub fn profile_integral_s(&self) -> f64 {
        self.integral
    }

    /// ∫_0^{T_p} φ² dτ \[s\].
    pub fn profile_square_integral_s(&self) -> f64 {
        self.square_integral
    }

    /// f(Q): impact frequency \[Hz\] at percussion flow `q_perc` \[m^3/s\] (Fig. 5 table).
    pub fn frequency_hz(&self, q_perc: f64) -> f64 {
        self.frequency.eval(q_perc)
    }

    /// σ(Q) (p/p_nom)^n: incident stress amplitude \[Pa\] (Fig. 6 table); negative pressure
    /// counts as zero.
    pub fn stress_pa(&self, q_perc: f64, p_perc: f64) -> f64 {
        let n = self.params.amplitude_pressure_exponent;
        let scale = if n == 0.0 {
            1.0
        } else {
            (p_perc.max(0.0) / self.params.nominal_pressure_pa).powf(n)
        };
        self.stress.eval(q_perc) * scale
    }

    /// v0 = 2 σ / (ρ_p c_p): the impact velocity \[m/s\] of a piston of density `rho_p`
    /// \[kg/m^3\] and wave speed `c_p` \[m/s\] for a blow of force amplitude `amplitude_n`
    /// \[N\] (`σ A_rod`): an equal-impedance piston's pulse `ρ_p c_p v0 / 2` is then `σ`.
    pub fn impact_velocity_m_per_s(&self, amplitude_n: f64, rho_p: f64, c_p: f64) -> f64 {
        2.0 * amplitude_n / (self.params.rod_area_m2 * rho_p * c_p)
    }

    /// A_F = σ A_rod: force amplitude \[N\] of a blow struck at `q_perc`, `p_perc`.
    pub fn amplitude_n(&self, q_perc: f64, p_perc: f64) -> f64 {
        self.stress_pa(q_perc, p_perc) * self.params.rod_area_m2
    }

    /// W = A_F² ∫φ² dτ / Z: incident energy \[J\] of a blow of amplitude `amplitude_n` \[N\]
    /// applied at the free end of a bar of impedance `impedance_n_s_per_m` (`E A / c`).
    pub fn free_end_energy_j(&self, amplitude_n: f64, impedance_n_s_per_m: f64) -> f64 {
        amplitude_n * amplitude_n * self.square_integral / impedance_n_s_per_m
    }

    /// Incident energy \[J\] of a blow struck at `q_perc`, `p_perc` into a bar of impedance
    /// `impedance_n_s_per_m`.
    pub fn incident_energy_j(&self, q_perc: f64, p_perc: f64, impedance_n_s_per_m: f64) -> f64 {
        self.free_end_energy_j(self.amplitude_n(q_perc, p_perc), impedance_n_s_per_m)
    }

    /// ∫_0^τ φ, for τ clamped to \[0, T_p\] \[s\].
    #[inline]
    fn cumulative_at(&self, tau: f64) -> f64 {
        let x = &self.profile.x;
        let n = x.len();
        if tau <= 0.0 {
            return 0.0;
        }
        if tau >= x[n - 1] {
            return self.integral;
        }
        let k = x.partition_point(|&xi| xi <= tau) - 1;
        let h = tau - x[k];
        let y_tau = self.profile.eval(tau);
        self.cumulative[k] + h * (self.profile.y[k] + y_tau) / 2.0
    }

    /// The blow rate and amplitude at flow `q_perc` \[m^3/s\] and pressure `p_perc` \[Pa\], for
    /// [`Percussion::force_held`] over steps of `dt` with both held (evaluate once per hold).
    pub fn hold(&self, q_perc: f64, p_perc: f64, dt: f64) -> PercussionHold {
        PercussionHold {
            dphi: self.frequency_hz(q_perc) * dt,
            amplitude_n: self.amplitude_n(q_perc, p_perc),
        }
    }

    /// Advances the percussion over one string step `[t, t + dt]` with flow `q_perc`
    /// \[m^3/s\] and pressure `p_perc` \[Pa\] held over it; returns the force \[N\] to hold over the
    /// step (the mean of the pulse over it). Allocates nothing.
    pub fn force(
        &self,
        st: &mut PercussionState,
        t: f64,
        dt: f64,
        q_perc: f64,
        p_perc: f64,
    ) -> f64 {
        self.force_held(st, t, dt, &self.hold(q_perc, p_perc, dt))
    }

    /// [`Percussion::force`] with the rate and amplitude of [`Percussion::hold`] (the same
    /// result, bit for bit, without the table look-ups of every step).
    pub fn force_held(&self, st: &mut PercussionState, t: f64, dt: f64, h: &PercussionHold) -> f64 {
        // impulse of the running blow over the step
        let mut impulse = 0.0;
        if let Some(tau0) = st.time_since_blow_s {
            // after the pulse both cumulative values are the whole integral: nothing to add
            if tau0 < self.pulse_duration_s() {
                impulse += st.blow_amplitude_n
                    * (self.cumulative_at(tau0 + dt) - self.cumulative_at(tau0));
            }
            st.time_since_blow_s = Some(tau0 + dt);
        }
        // blows starting in the step: the integers n with ϕ0 ≤ n < ϕ0 + f dt
        let dphi = h.dphi;
        let phi1 = st.phase + dphi;
        // with ϕ0 in (0, 1) no blow starts unless ϕ0 + f dt reaches 1 (the test saves the
        // rounding calls of the steps between blows; the same values)
        if dphi > 0.0 && !(st.phase > 0.0 && phi1 < 1.0) {
            let mut n = st.phase.ceil();
            while n < phi1 {
                let s = (n - st.phase) / dphi; // fraction of the step before the blow
                let rest = (1.0 - s) * dt;
                let a = h.amplitude_n;
                impulse += a * self.cumulative_at(rest);
                st.blows += 1;
                st.blow_amplitude_n = a;
                st.time_since_blow_s = Some(rest);
                st.last_blow_time_s = Some(t + s * dt);
                n += 1.0;
            }
        }
        st.phase = if (0.0..1.0).contains(&phi1) {
            phi1
        } else {
            phi1 - phi1.floor()
        };
        impulse / dt
    }
}
