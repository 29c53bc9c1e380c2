//! Stress-wave feed control (`kind = "stress_wave"`): the feed raised when the bit's reflected
//! wave turns tensile.
//!
//! # Theory
//!
//! A blow's incident compressive wave reflects from the bit end. In contact with the rock the
//! reflection is compressive (the rock pushes back) or small (the rock takes the energy); off the
//! rock the bit end is free and the wave comes back as tension, its energy lost to the rock.
//! Gauge 0's per-blow analysis (`stress_wave.rs`) gives the tensile fraction
//! `ρ_t = E_r,t / E_i` of each blow. A PI from `ρ_t` to the requested feed supply pressure
//! `p_req` (the actuator the open-loop schedule sets; the pump's compensator and the feed
//! valve then set the cylinder's pressure as in open loop):
//!
//! ```text
//! e_t   = ρ_t − ρ_t,ref                     (last analysed blow; e_t = 0 before the first)
//! p_req = sat_[p_min, p_max]( kp_t e_t + ki_t ∫ e_t dt ),   I(0) = p_0   (pid.rs, anti-windup)
//! ```
//!
//! While blows reflect tension above `ρ_t,ref` the set-point rises (the feed pushes the string
//! back onto the rock before the next blow); while they do not, it falls at `ki_t ρ_t,ref`, so
//! the feed settles near the lowest force that keeps the bit in contact (less wear and less
//! jamming than full feed). The mean feed force must carry the momentum the rock returns per
//! blow times the blow frequency; below it the string walks back off the rock
//! (`docs/model/control.md`).
//!
//! # Numerical form
//!
//! The PI is [`super::pid::Pid`] at the controller's sample period; the per-blow
//! measurement is held between blows (a blow every 10-20 ms, the controller at 1 ms).

use serde::{Deserialize, Serialize};

use super::pid::{Pid, PidParams};
use super::{Commands, Controller, MeasurementId, Measurements, SetPoint};
use crate::error::{all_of, check_non_negative, check_param, check_positive, ModelError};
use crate::units::BAR;

/// Parameters of [`StressWaveFeed`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StressWaveParams {
    /// ρ_t,ref: tensile reflected fraction `E_r,t / E_i` tolerated \[-\].
    pub tension_fraction_setpoint: f64,
    /// p_0: requested feed supply pressure at the start \[Pa\].
    pub feed_setpoint_initial_pa: f64,
    /// p_min: lowest requested feed supply pressure \[Pa\].
    pub feed_setpoint_min_pa: f64,
    /// p_max: highest requested feed supply pressure \[Pa\].
    pub feed_setpoint_max_pa: f64,
    /// kp_t: proportional gain \[Pa per unit fraction\].
    pub kp_pa: f64,
    /// ki_t: integral gain \[Pa/s per unit fraction\].
    pub ki_pa_per_s: f64,
}

impl Default for StressWaveParams {
    fn default() -> Self {
        // Not from the paper: tuned on scenarios/stress_wave.toml (docs/model/control.md).
        Self {
            tension_fraction_setpoint: 0.15,
            feed_setpoint_initial_pa: 20.0 * BAR,
            feed_setpoint_min_pa: 5.0 * BAR,
            feed_setpoint_max_pa: 160.0 * BAR,
            kp_pa: 20.0 * BAR,
            // 0.1 of tension above the set-point raises the supply by 30 bar/s
            ki_pa_per_s: 300.0 * BAR,
        }
    }
}

impl StressWaveParams {
    /// Checks ranges.
    pub fn validate(&self) -> Result<(), ModelError> {
        let (lo, hi) = (self.feed_setpoint_min_pa, self.feed_setpoint_max_pa);
        all_of([
            check_param(
                "tension_fraction_setpoint",
                self.tension_fraction_setpoint,
                (0.0..1.0).contains(&self.tension_fraction_setpoint),
                "must be in [0, 1)",
            ),
            check_non_negative("feed_setpoint_min_pa", lo),
            check_param(
                "feed_setpoint_max_pa",
                hi,
                hi > lo,
                &format!("must be > feed_setpoint_min_pa = {lo} Pa"),
            ),
            check_param(
                "feed_setpoint_initial_pa",
                self.feed_setpoint_initial_pa,
                (lo..=hi).contains(&self.feed_setpoint_initial_pa),
                &format!(
                    "must be in [feed_setpoint_min_pa, feed_setpoint_max_pa] = [{lo}, {hi}] Pa"
                ),
            ),
            check_non_negative("kp_pa", self.kp_pa),
            check_non_negative("ki_pa_per_s", self.ki_pa_per_s),
        ])
    }

    fn pi(&self) -> PidParams {
        PidParams {
            kp: self.kp_pa,
            ki_per_s: self.ki_pa_per_s,
            kd_s: 0.0,
            derivative_filter_s: 0.0,
            output_min: self.feed_setpoint_min_pa,
            output_max: self.feed_setpoint_max_pa,
            initial_integral: self.feed_setpoint_initial_pa,
        }
    }
}

/// Stress-wave feed control: the feed supply pressure raised by the tensile reflection.
#[derive(Debug, Clone)]
pub struct StressWaveFeed {
    /// ρ_t,ref on the reflected tension fraction.
    set_point: [SetPoint; 1],
    pi: Pid,
    feed_setpoint: f64,
    period: f64,
}

impl StressWaveFeed {
    /// A controller sampled every `sample_period_s` \[s\].
    pub fn new(p: StressWaveParams, sample_period_s: f64) -> Result<Self, ModelError> {
        p.validate()?;
        check_positive("sample_period_s", sample_period_s)?;
        Ok(Self {
            set_point: [SetPoint {
                measurement: MeasurementId::reflected_tension_fraction,
                value: p.tension_fraction_setpoint,
            }],
            pi: Pid::new(p.pi())?,
            feed_setpoint: p.feed_setpoint_initial_pa,
            period: sample_period_s,
        })
    }

    /// p_req: the requested feed supply pressure of the last sample \[Pa\].
    pub fn feed_setpoint_pa(&self) -> f64 {
        self.feed_setpoint
    }
}

impl Controller for StressWaveFeed {
    fn update(&mut self, _t: f64, m: &Measurements) -> Commands {
        // the PID's error is r - y: r = ρ_t, y = ρ_t,ref gives e_t
        let rho_ref = self.set_point[0].value;
        let rho = if m.wave_blows > 0 {
            m.reflected_tension_fraction
        } else {
            rho_ref
        };
        let u = self.pi.update(rho, rho_ref, self.period);
        self.feed_setpoint = u;
        Commands {
            feed_supply_pressure_pa: Some(u),
            ..Default::default()
        }
    }
    fn sample_period(&self) -> f64 {
        self.period
    }
    fn set_points(&self) -> &[SetPoint] {
        &self.set_point
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(blows: u64, rho: f64) -> Measurements {
        Measurements {
            wave_blows: blows,
            reflected_tension_fraction: rho,
            feed_pressure_a_pa: 20.0 * BAR,
            ..Default::default()
        }
    }

    #[test]
    fn tension_raises_the_set_point_and_its_absence_lowers_it_to_the_floor() {
        // Plant-free sequence at T = 1 ms. Before any blow: the output stays at p_0.
        // 0.1 s of e_t = 0.1: p_0 + ki 0.1 0.1 s + kp 0.1 = 20 + 3 + 2 bar (forward
        // rectangle, exact to round-off). Then ρ_t = 0 for 10 s: down to p_min.
        let p = StressWaveParams::default();
        let mut c = StressWaveFeed::new(p.clone(), 1e-3).unwrap();
        for _ in 0..20 {
            c.update(0.0, &m(0, 0.0));
        }
        assert_eq!(c.feed_setpoint_pa(), p.feed_setpoint_initial_pa);
        for _ in 0..100 {
            c.update(0.0, &m(3, p.tension_fraction_setpoint + 0.1));
        }
        let expect = p.feed_setpoint_initial_pa + p.ki_pa_per_s * 0.1 * 0.1 + p.kp_pa * 0.1;
        assert!(
            (c.feed_setpoint_pa() - expect).abs() < 1e-6 * BAR,
            "{} vs {expect}",
            c.feed_setpoint_pa()
        );
        for _ in 0..10_000 {
            c.update(0.0, &m(9, 0.0));
        }
        assert_eq!(c.feed_setpoint_pa(), p.feed_setpoint_min_pa);
    }

    #[test]
    fn bad_parameters_name_their_key() {
        let e = StressWaveParams {
            feed_setpoint_initial_pa: 200.0 * BAR,
            tension_fraction_setpoint: 1.5,
            ..Default::default()
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("feed_setpoint_initial_pa") && e.contains("tension_fraction_setpoint"),
            "{e}"
        );
    }
}
