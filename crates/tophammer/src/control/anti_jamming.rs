//! Rotation-pressure-controlled feed (anti-jamming, `kind = "anti_jamming"`).
//!
//! # Theory
//!
//! The bit's torque grows with its thrust (`rock.thrust_friction_coefficient`, eq. 30 in
//! `docs/model/rock.md`), so when the bit enters harder rock the rotation pressure rises and
//! less feed force relieves it. A cascade: an outer PI from the rotation port-A pressure `p_R`
//! to the feed-pressure set-point `p_ref`, an inner PI (the feed-pressure controller's law)
//! from the feed side-A pressure `p_A` to the requested feed supply pressure `p_req`:
//!
//! ```text
//! p_ref = sat_[p_min, p_max]( kp_R (p_R,ref − p_R) + ki_R ∫ (p_R,ref − p_R) dt ),  I(0) = p_max
//! p_req = PID(r = p_ref, y = p_A)                                    (pid.rs, anti-windup)
//! ```
//!
//! While the rotation pressure stays below `p_R,ref` the outer PI sits at `p_max` (its
//! integral held there by the conditional integration: no windup), so the feed is that of a
//! feed-pressure controller at `p_max`; above it the feed backs off as far as `p_min`, and it
//! is restored at the rate `ki_R (p_R,ref − p_R)` once the pressure falls.
//!
//! Why a cascade on the supply pressure and not the feed valve: against rock the cylinder is
//! an integrator with a very high gain from the valve to `p_A` behind the spool's lag, and a
//! valve loop limit-cycled (`docs/model/control.md`); the inner feed-pressure PI is tuned and
//! tested, and the outer loop is made several times slower than it.
//!
//! # Numerical form
//!
//! Both PIs are [`super::pid::Pid`] at the controller's sample period.

use serde::{Deserialize, Serialize};

use super::builtin::FeedPressureParams;
use super::pid::{Pid, PidParams};
use super::{Commands, Controller, MeasurementId, Measurements, SetPoint};
use crate::error::{check_non_negative, check_param, check_positive, ModelError};
use crate::units::BAR;

/// Parameters of [`AntiJamming`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AntiJammingParams {
    /// p_R,ref: rotation port-A pressure above which the feed backs off \[Pa\].
    pub rotation_setpoint_pa: f64,
    /// p_max: feed-pressure set-point while the rotation pressure is below `p_R,ref` \[Pa\].
    pub feed_setpoint_max_pa: f64,
    /// p_min: lowest feed-pressure set-point of the back-off \[Pa\].
    pub feed_setpoint_min_pa: f64,
    /// kp_R: proportional gain of the outer loop \[Pa/Pa\].
    pub kp: f64,
    /// ki_R: integral gain of the outer loop \[1/s\].
    pub ki_per_s: f64,
    /// The inner PI from the feed-pressure error to the requested feed supply pressure.
    pub feed_pid: PidParams,
}

impl Default for AntiJammingParams {
    fn default() -> Self {
        // Not from the paper: tuned on scenarios/anti_jamming.toml (docs/model/control.md).
        Self {
            rotation_setpoint_pa: 115.0 * BAR,
            // below the 131 bar the feed compensator passes (p_LS,max + p_0), so the inner
            // loop can track it
            feed_setpoint_max_pa: 125.0 * BAR,
            feed_setpoint_min_pa: 40.0 * BAR,
            kp: 1.0,
            ki_per_s: 60.0,
            // the feed-pressure PI, its output limited to 15 bar above p_max: a supply far
            // above the side-A pressure must first decompress (at about 250 bar/s, the
            // cylinder's advance) before a back-off reaches the cylinder
            feed_pid: PidParams {
                output_max: 140.0 * BAR,
                initial_integral: 125.0 * BAR,
                ..FeedPressureParams::default().pid
            },
        }
    }
}

impl AntiJammingParams {
    /// Checks ranges.
    pub fn validate(&self) -> Result<(), ModelError> {
        check_positive("rotation_setpoint_pa", self.rotation_setpoint_pa)?;
        check_non_negative("feed_setpoint_min_pa", self.feed_setpoint_min_pa)?;
        check_param(
            "feed_setpoint_max_pa",
            self.feed_setpoint_max_pa,
            self.feed_setpoint_max_pa > self.feed_setpoint_min_pa,
            &format!(
                "must be > feed_setpoint_min_pa = {} Pa",
                self.feed_setpoint_min_pa
            ),
        )?;
        check_non_negative("kp", self.kp)?;
        check_non_negative("ki_per_s", self.ki_per_s)?;
        self.feed_pid.validate().map_err(|e| e.within("feed_pid"))
    }

    fn outer(&self) -> PidParams {
        PidParams {
            kp: self.kp,
            ki_per_s: self.ki_per_s,
            kd_s: 0.0,
            derivative_filter_s: 0.0,
            output_min: self.feed_setpoint_min_pa,
            output_max: self.feed_setpoint_max_pa,
            initial_integral: self.feed_setpoint_max_pa,
        }
    }
}

/// Anti-jamming: the feed-pressure set-point backed off by the rotation pressure (cascade).
#[derive(Debug, Clone)]
pub struct AntiJamming {
    /// The outer loop's p_R,ref on the rotation pressure and the inner loop's p_ref on the
    /// feed pressure (the outer loop's output).
    set_points: [SetPoint; 2],
    outer: Pid,
    inner: Pid,
    period: f64,
}

impl AntiJamming {
    /// A controller sampled every `sample_period_s` \[s\].
    pub fn new(p: AntiJammingParams, sample_period_s: f64) -> Result<Self, ModelError> {
        p.validate()?;
        check_positive("sample_period_s", sample_period_s)?;
        Ok(Self {
            set_points: [
                SetPoint {
                    measurement: MeasurementId::rotation_pressure_a_pa,
                    value: p.rotation_setpoint_pa,
                },
                SetPoint {
                    measurement: MeasurementId::feed_pressure_a_pa,
                    value: p.feed_setpoint_max_pa,
                },
            ],
            outer: Pid::new(p.outer())?,
            inner: Pid::new(p.feed_pid)?,
            period: sample_period_s,
        })
    }

    /// p_ref: the feed-pressure set-point of the last sample \[Pa\].
    pub fn feed_setpoint_pa(&self) -> f64 {
        self.set_points[1].value
    }
}

impl Controller for AntiJamming {
    fn update(&mut self, _t: f64, m: &Measurements) -> Commands {
        let r = self.outer.update(
            self.set_points[0].value,
            m.rotation_pressure_a_pa,
            self.period,
        );
        self.set_points[1].value = r;
        let u = self.inner.update(r, m.feed_pressure_a_pa, self.period);
        Commands {
            feed_supply_pressure_pa: Some(u),
            ..Default::default()
        }
    }
    fn sample_period(&self) -> f64 {
        self.period
    }
    fn set_points(&self) -> &[SetPoint] {
        &self.set_points
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn below_the_rotation_set_point_the_feed_set_point_stays_at_its_maximum() {
        // Static check of the law on a plant-free sequence: 50 samples below p_R,ref keep the
        // outer output at p_max (no windup above it); 0.1 s at 10 bar above lowers it by
        // ki 10 bar 0.1 s + kp 10 bar = 70 bar (to within the forward-rectangle rule: exact);
        // back below, it returns to p_max.
        let p = AntiJammingParams::default();
        let mut c = AntiJamming::new(p.clone(), 1e-3).unwrap();
        let m = |pr: f64| Measurements {
            rotation_pressure_a_pa: pr,
            feed_pressure_a_pa: 100.0 * BAR,
            ..Default::default()
        };
        for _ in 0..50 {
            c.update(0.0, &m(100.0 * BAR));
        }
        assert_eq!(c.feed_setpoint_pa(), p.feed_setpoint_max_pa);
        let mut r = 0.0;
        for _ in 0..100 {
            r = c.outer.update(
                p.rotation_setpoint_pa,
                p.rotation_setpoint_pa + 10.0 * BAR,
                1e-3,
            );
        }
        let expect = p.feed_setpoint_max_pa - 60.0 * 10.0 * BAR * 0.1 - 1.0 * 10.0 * BAR;
        assert!((r - expect).abs() < 1e-6 * BAR, "{r} vs {expect}");
        for _ in 0..1000 {
            r = c.outer.update(p.rotation_setpoint_pa, 100.0 * BAR, 1e-3);
        }
        assert_eq!(r, p.feed_setpoint_max_pa);
    }

    #[test]
    fn bad_parameters_name_their_key() {
        let e = AntiJammingParams {
            feed_setpoint_max_pa: 30.0 * BAR,
            ..Default::default()
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("feed_setpoint_max_pa") && e.contains("feed_setpoint_min_pa"),
            "{e}"
        );
        let e = AntiJammingParams {
            ki_per_s: -1.0,
            ..Default::default()
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(e.contains("ki_per_s") && e.contains("-1"), "{e}");
    }
}
