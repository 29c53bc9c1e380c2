//! The built-in controllers.
//!
//! # Theory
//!
//! Open loop (`kind = "open_loop"`): the `[drilling.commands]` schedules s_i(t), sampled:
//!
//! ```text
//! u_i(t) = s_i(t_k)        for t_k <= t < t_k + T_c
//! ```
//!
//! Feed-pressure control (`kind = "feed_pressure"`): the feed force is the side-A pressure
//! times the piston area (eq. 12). Against rock the cylinder barely moves, so the side-A
//! pressure follows the pump's requested supply pressure p_req (eqs. 4-6) less the valve's
//! drop; the controller sets p_req:
//!
//! ```text
//! p_req = PID(r = p_ref, y = p_A)                  (pid.rs, anti-windup; output in Pa)
//! ```
//!
//! # Numerical form
//!
//! Each controller is evaluated at its samples only (see [`super`]); the PID's difference
//! equations are in [`super::pid`].

use serde::{Deserialize, Serialize};

use super::pid::{Pid, PidParams};
use super::{Commands, Controller, DrillCommands, MeasurementId, Measurements, SetPoint};
use crate::error::{all_of, check_non_negative, check_positive, ModelError};
use crate::units::BAR;

/// The open-loop schedules of [`DrillCommands`], sampled at the controller's period.
#[derive(Debug, Clone)]
pub struct OpenLoop {
    schedule: DrillCommands,
    period: f64,
}

impl OpenLoop {
    /// `schedule` sampled every `sample_period_s` \[s\].
    pub fn new(schedule: DrillCommands, sample_period_s: f64) -> Result<Self, ModelError> {
        check_positive("sample_period_s", sample_period_s)?;
        Ok(Self {
            schedule,
            period: sample_period_s,
        })
    }
}

impl Controller for OpenLoop {
    fn update(&mut self, t: f64, _m: &Measurements) -> Commands {
        self.schedule.sampled(t)
    }
    fn sample_period(&self) -> f64 {
        self.period
    }
}

/// Parameters of [`FeedPressureControl`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FeedPressureParams {
    /// p_ref: feed side-A pressure set-point \[Pa\].
    pub setpoint_pa: f64,
    /// The PID from the pressure error \[Pa\] to the requested feed supply pressure \[Pa\].
    pub pid: PidParams,
}

impl Default for FeedPressureParams {
    fn default() -> Self {
        // Not from the paper: a set-point inside the range the default circuits reach on the
        // default rock, and a PI tuned on the coupled drill (docs/model/control.md).
        Self {
            setpoint_pa: 100.0 * BAR,
            pid: PidParams {
                kp: 0.5,
                ki_per_s: 150.0,
                kd_s: 0.0,
                derivative_filter_s: 1e-3,
                output_min: 0.0,
                output_max: 200.0 * BAR,
                initial_integral: 100.0 * BAR,
            },
        }
    }
}

impl FeedPressureParams {
    /// Checks ranges.
    pub fn validate(&self) -> Result<(), ModelError> {
        all_of([
            check_non_negative("setpoint_pa", self.setpoint_pa),
            self.pid.validate().map_err(|e| e.within("pid")),
        ])
    }
}

/// PID control of the feed pressure on the requested feed supply pressure.
#[derive(Debug, Clone)]
pub struct FeedPressureControl {
    set_point: [SetPoint; 1],
    pid: Pid,
    period: f64,
}

impl FeedPressureControl {
    /// A controller sampled every `sample_period_s` \[s\].
    pub fn new(p: FeedPressureParams, sample_period_s: f64) -> Result<Self, ModelError> {
        p.validate()?;
        check_positive("sample_period_s", sample_period_s)?;
        Ok(Self {
            set_point: [SetPoint {
                measurement: MeasurementId::feed_pressure_a_pa,
                value: p.setpoint_pa,
            }],
            pid: Pid::new(p.pid)?,
            period: sample_period_s,
        })
    }
}

impl Controller for FeedPressureControl {
    fn set_points(&self) -> &[SetPoint] {
        &self.set_point
    }
    fn update(&mut self, _t: f64, m: &Measurements) -> Commands {
        let u = self
            .pid
            .update(self.set_point[0].value, m.feed_pressure_a_pa, self.period);
        Commands {
            feed_supply_pressure_pa: Some(u),
            ..Default::default()
        }
    }
    fn sample_period(&self) -> f64 {
        self.period
    }
}
