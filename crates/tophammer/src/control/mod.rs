//! Controllers in the loop of the coupled drill ([`crate::simulator::Drill`]).
//!
//! A [`Controller`] runs at its own sample period T_c, at the start of an exchange interval
//! when its sample is due and before the plant steps. It reads [`Measurements`] (what a real
//! rig measures) through [`Sensors`] (sample period, delay, seeded noise) and returns
//! [`Commands`] (what a real rig actuates). Its commands are held until its next sample (ZOH);
//! a command it leaves `None` keeps the open-loop schedule of `[drilling.commands]`.
//! The control laws of the built-in controllers are in [`builtin`] and `docs/model/control.md`.
//!
//! # Theory
//!
//! ```text
//! sensor sample j at t_j = j T_s:      y_j = m(t_j) + σ ⊙ n_j,   n_j ~ N(0, 1) (seeded)
//! controller sample k at t_k = k T_c:  reads y_j of the latest t_j <= t_k - τ (τ the delay;
//!                                      the first sample before the delay has passed)
//!                                      u_k = C(t_k, y_j);  u(t) = u_k for t_k <= t < t_{k+1}
//! ```
//!
//! # Numerical form
//!
//! Sensors and controller are evaluated at exchange-interval starts `t = n H` only; a sample is
//! due at the first interval start `>= j T_s` (resp. `k T_c`), so `T_s` and `T_c` must be
//! `>= H`; to sample exactly on time make them whole multiples of `H`. The delay line is a ring
//! buffer sized when the run starts (`ceil(τ / T_s) + 2` entries): nothing is allocated while
//! stepping. The noise is a SplitMix64 stream turned Gaussian by Box-Muller: the same seed gives
//! the same noise bit for bit.

pub mod anti_jamming;
pub mod builtin;
pub mod commands;
pub mod measurements;
pub mod pid;
pub mod stress_wave;

use serde::{Deserialize, Serialize};

use crate::error::{all_of, check_non_negative, check_param, check_positive, ModelError, Problems};
use crate::noise::SplitMix64;

pub use anti_jamming::{AntiJamming, AntiJammingParams};
pub use builtin::{FeedPressureControl, FeedPressureParams, OpenLoop};
pub use commands::{
    ChannelDef, CommandValues, Commands, DrillCommands, COMMAND_CHANNELS, COMMAND_COUNT,
};
pub use measurements::{MeasurementId, Measurements, MEASUREMENT_CHANNELS, MEASUREMENT_COUNT};
pub use pid::{Pid, PidParams};
pub use stress_wave::{StressWaveFeed, StressWaveParams};

/// A controller of the drill. Called by the drill at exchange-interval starts when its sample
/// is due (every [`Controller::sample_period`]), before the plant advances.
pub trait Controller {
    /// One sample at time `t` \[s\] with the sensors' latest (delayed, noisy) reading `m`.
    fn update(&mut self, t: f64, m: &Measurements) -> Commands;
    /// T_c: sample period \[s\]; must be >= the drill's exchange interval.
    fn sample_period(&self) -> f64;
    /// Its set points as of its last sample: which measurement each regulates and the value
    /// it aims at. A run records them with the measurements and commands (the `control`
    /// group, [`crate::simulator::Recording`]) and plots them (`control.png`). Their number
    /// and measurements do not change during a run; none by default.
    fn set_points(&self) -> &[SetPoint] {
        &[]
    }
}

/// A controller's set point: the measurement it regulates and the value it aims at (in the
/// measurement's SI unit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SetPoint {
    /// The regulated measurement.
    pub measurement: MeasurementId,
    /// Its target value.
    pub value: f64,
}

/// Sensor models: sample period, transport delay and Gaussian noise (standard deviations).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorParams {
    /// T_s: sample period of every sensor \[s\].
    pub sample_period_s: f64,
    /// τ: transport delay of every sensor \[s\].
    pub delay_s: f64,
    /// Seed of the noise stream \[-\].
    pub noise_seed: u64,
    /// σ_p: noise on every pressure \[Pa\].
    pub pressure_noise_pa: f64,
    /// σ_q: noise on every flow \[m^3/s\].
    pub flow_noise_m3_per_s: f64,
    /// σ_ε: noise on the gauge strain \[-\].
    pub strain_noise: f64,
    /// σ_x: noise on the feed position and the depth \[m\].
    pub position_noise_m: f64,
    /// σ_v: noise on the feed velocity \[m/s\].
    pub velocity_noise_m_per_s: f64,
    /// σ_ω: noise on the rotation speed \[rad/s\].
    pub speed_noise_rad_per_s: f64,
}

impl Default for SensorParams {
    fn default() -> Self {
        // Not from the paper: ideal sensors sampled at the default exchange interval.
        Self {
            sample_period_s: 1e-4,
            delay_s: 0.0,
            noise_seed: 0,
            pressure_noise_pa: 0.0,
            flow_noise_m3_per_s: 0.0,
            strain_noise: 0.0,
            position_noise_m: 0.0,
            velocity_noise_m_per_s: 0.0,
            speed_noise_rad_per_s: 0.0,
        }
    }
}

impl SensorParams {
    /// Checks ranges.
    pub fn validate(&self) -> Result<(), ModelError> {
        all_of(
            [
                check_positive("sample_period_s", self.sample_period_s),
                check_param(
                    "delay_s",
                    self.delay_s,
                    (0.0..=1.0).contains(&self.delay_s),
                    "must be in [0, 1] s",
                ),
            ]
            .into_iter()
            .chain(
                [
                    ("pressure_noise_pa", self.pressure_noise_pa),
                    ("flow_noise_m3_per_s", self.flow_noise_m3_per_s),
                    ("strain_noise", self.strain_noise),
                    ("position_noise_m", self.position_noise_m),
                    ("velocity_noise_m_per_s", self.velocity_noise_m_per_s),
                    ("speed_noise_rad_per_s", self.speed_noise_rad_per_s),
                ]
                .map(|(n, v)| check_non_negative(n, v)),
            ),
        )
    }
}

/// The changing part of the sensors: the delay line (preallocated), the noise stream and the
/// next sample's index. `Clone` and serialisable: part of a run's state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SensorState {
    rng: SplitMix64,
    buf: Vec<Measurements>,
    head: usize,
    len: usize,
    next_sample: u64,
}

impl SensorState {
    /// The sensors `p` with an empty delay line and their noise stream at its seed.
    pub fn new(p: &SensorParams) -> Self {
        let cap = (p.delay_s / p.sample_period_s).ceil() as usize + 2;
        Self {
            rng: SplitMix64(p.noise_seed),
            buf: vec![Measurements::default(); cap],
            head: 0,
            len: 0,
            next_sample: 0,
        }
    }
}

impl SensorParams {
    /// Offers the true values `m` (with `m.t` the current time) to the sensors in state `st`:
    /// samples them if a sample is due (at `t >= j T_s` less `tol` \[s\]), adding noise.
    /// Allocates nothing.
    pub fn observe(&self, st: &mut SensorState, m: &Measurements, tol: f64) {
        let due = st.next_sample as f64 * self.sample_period_s;
        if m.t < due - tol {
            return;
        }
        while (st.next_sample as f64) * self.sample_period_s <= m.t + tol {
            st.next_sample += 1;
        }
        // per-blow figures of the analysis of the string's strain are delayed with the rest
        let y = m.with_noise(self, &mut st.rng);
        let cap = st.buf.len();
        if st.len == cap {
            st.head = (st.head + 1) % cap;
            st.len -= 1;
        }
        st.buf[(st.head + st.len) % cap] = y;
        st.len += 1;
    }

    /// The reading a controller gets at `t` from the sensors in state `st`: the latest sample
    /// taken at or before `t - τ` (less `tol`), or the oldest one while the delay has not yet
    /// passed. Reading changes nothing (the delay line holds `ceil(τ / T_s) + 2` samples,
    /// more than the delay needs).
    pub fn read(&self, st: &SensorState, t: f64, tol: f64) -> Measurements {
        let cap = st.buf.len();
        let limit = t - self.delay_s + tol;
        (0..st.len)
            .rev()
            .map(|k| &st.buf[(st.head + k) % cap])
            .find(|m| m.t <= limit)
            .copied()
            .unwrap_or(st.buf[st.head])
    }
}

/// Sensors on their own (outside a drill): their parameters and their state.
#[derive(Debug, Clone)]
pub struct Sensors {
    /// What they are.
    pub params: SensorParams,
    /// Where they are.
    pub state: SensorState,
}

impl Sensors {
    /// Validated sensors with an empty delay line.
    pub fn new(p: SensorParams) -> Result<Self, ModelError> {
        p.validate()?;
        Ok(Self {
            state: SensorState::new(&p),
            params: p,
        })
    }

    /// [`SensorParams::observe`].
    pub fn observe(&mut self, m: &Measurements, tol: f64) {
        self.params.observe(&mut self.state, m, tol);
    }

    /// [`SensorParams::read`].
    pub fn read(&self, t: f64, tol: f64) -> Measurements {
        self.params.read(&self.state, t, tol)
    }
}

/// Which built-in controller `[controller]` selects.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// No controller: the commands of `[drilling.commands]` act directly (default).
    #[default]
    None,
    /// [`OpenLoop`]: the `[drilling.commands]` schedules sampled at the controller period.
    OpenLoop,
    /// [`FeedPressureControl`]: PID of the feed pressure on the requested feed supply
    /// pressure.
    FeedPressure,
    /// [`AntiJamming`]: rotation-pressure-controlled feed (the feed-pressure set-point backed
    /// off when the rotation pressure rises).
    AntiJamming,
    /// [`StressWaveFeed`]: the feed-pressure set-point raised while the blows' reflected waves
    /// at gauge 0 are tensile (the bit off the rock).
    StressWave,
}

/// The `[controller]` section of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerConfig {
    /// Which built-in controller runs.
    pub kind: ControllerKind,
    /// T_c: the controller's sample period \[s\]; default 1 ms.
    pub sample_period_s: f64,
    /// The sensors the controller reads through.
    pub sensors: SensorParams,
    /// Parameters of the feed-pressure controller.
    pub feed_pressure: FeedPressureParams,
    /// Parameters of the anti-jamming controller.
    pub anti_jamming: AntiJammingParams,
    /// Parameters of the stress-wave feed controller.
    pub stress_wave: StressWaveParams,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self {
            kind: ControllerKind::None,
            // Not from the paper: 1 kHz, a common rig PLC cycle.
            sample_period_s: 1e-3,
            sensors: SensorParams::default(),
            feed_pressure: FeedPressureParams::default(),
            anti_jamming: AntiJammingParams::default(),
            stress_wave: StressWaveParams::default(),
        }
    }
}

impl ControllerConfig {
    /// Checks the ranges of the sample period, the sensors and the selected law's parameters
    /// (the sections of the laws not selected are not read, and not checked).
    pub fn validate(&self) -> Result<(), ModelError> {
        let law = match self.law() {
            ControllerLaw::FeedPressure(p) => p.validate().map_err(|e| e.within("feed_pressure")),
            ControllerLaw::AntiJamming(p) => p.validate().map_err(|e| e.within("anti_jamming")),
            ControllerLaw::StressWave(p) => p.validate().map_err(|e| e.within("stress_wave")),
            ControllerLaw::None | ControllerLaw::OpenLoop => Ok(()),
        };
        all_of([
            check_positive("sample_period_s", self.sample_period_s),
            self.sensors.validate().map_err(|e| e.within("sensors")),
            law,
        ])
    }

    /// The selected law with its parameters (one variant per built-in law).
    pub fn law(&self) -> ControllerLaw<'_> {
        match self.kind {
            ControllerKind::None => ControllerLaw::None,
            ControllerKind::OpenLoop => ControllerLaw::OpenLoop,
            ControllerKind::FeedPressure => ControllerLaw::FeedPressure(&self.feed_pressure),
            ControllerKind::AntiJamming => ControllerLaw::AntiJamming(&self.anti_jamming),
            ControllerKind::StressWave => ControllerLaw::StressWave(&self.stress_wave),
        }
    }

    /// [`ControllerConfig::validate`], and, when a controller is selected, both sample
    /// periods `>= h`, the drill's exchange interval \[s\] (controller and sensors are evaluated
    /// at exchange-interval starts).
    pub fn validate_for_exchange(&self, h: f64) -> Result<(), ModelError> {
        let mut p = Problems::new();
        p.check(self.validate());
        if self.kind == ControllerKind::None {
            return p.finish();
        }
        let msg = format!(
            "must be >= drilling.exchange_period_s = {h} s (controller and sensors are \
             evaluated at exchange-interval starts)"
        );
        p.check(check_param(
            "sample_period_s",
            self.sample_period_s,
            self.sample_period_s >= h * (1.0 - 1e-9),
            &msg,
        ));
        p.check(check_param(
            "sensors.sample_period_s",
            self.sensors.sample_period_s,
            self.sensors.sample_period_s >= h * (1.0 - 1e-9),
            &msg,
        ));
        p.finish()
    }

    /// The selected controller, or `None` for [`ControllerKind::None`]. `open_loop` is the
    /// `[drilling.commands]` schedule the open-loop controller samples.
    pub fn build(
        &self,
        open_loop: &DrillCommands,
    ) -> Result<Option<Box<dyn Controller + Send>>, ModelError> {
        self.validate()?;
        let t = self.sample_period_s;
        Ok(match self.law() {
            ControllerLaw::None => None,
            ControllerLaw::OpenLoop => Some(Box::new(OpenLoop::new(open_loop.clone(), t)?)),
            ControllerLaw::FeedPressure(p) => {
                Some(Box::new(FeedPressureControl::new(p.clone(), t)?))
            }
            ControllerLaw::AntiJamming(p) => Some(Box::new(AntiJamming::new(p.clone(), t)?)),
            ControllerLaw::StressWave(p) => Some(Box::new(StressWaveFeed::new(p.clone(), t)?)),
        })
    }
}

/// The law `[controller]` selects, with its parameters: one variant per built-in controller
/// ([`ControllerConfig::law`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ControllerLaw<'a> {
    /// No controller: the open-loop commands act directly.
    None,
    /// [`OpenLoop`]: the schedules sampled at the controller period.
    OpenLoop,
    /// [`FeedPressureControl`] and its parameters.
    FeedPressure(&'a FeedPressureParams),
    /// [`AntiJamming`] and its parameters.
    AntiJamming(&'a AntiJammingParams),
    /// [`StressWaveFeed`] and its parameters.
    StressWave(&'a StressWaveParams),
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(t: f64, x: f64) -> Measurements {
        Measurements {
            t,
            feed_position_m: x,
            ..Default::default()
        }
    }

    #[test]
    fn only_the_selected_laws_parameters_are_checked() {
        let mut cfg = ControllerConfig::default();
        cfg.anti_jamming.rotation_setpoint_pa = -1.0;
        assert!(
            cfg.validate().is_ok(),
            "kind none must not read [controller.anti_jamming]"
        );
        cfg.kind = ControllerKind::AntiJamming;
        let e = cfg.validate().unwrap_err().to_string();
        assert!(e.contains("anti_jamming.rotation_setpoint_pa"), "{e}");
        assert!(matches!(cfg.law(), ControllerLaw::AntiJamming(_)));
    }

    #[test]
    fn the_delay_line_returns_the_sample_taken_one_delay_earlier() {
        // T_s = 1 ms, τ = 3 ms, values x = t: the reading at t must be the sample at t - 3 ms
        // (exact: times are multiples of T_s; tol covers their rounding).
        let mut s = Sensors::new(SensorParams {
            sample_period_s: 1e-3,
            delay_s: 3e-3,
            ..Default::default()
        })
        .unwrap();
        for i in 0..50 {
            let t = i as f64 * 1e-4;
            s.observe(&m(t, t), 1e-9);
            let y = s.read(t, 1e-9);
            let expect = ((t - 3e-3) / 1e-3 + 1e-6).floor().max(0.0) * 1e-3;
            assert!(
                (y.feed_position_m - expect).abs() < 1e-12,
                "reading at t = {t}: {} (expected the sample of t = {expect})",
                y.feed_position_m
            );
        }
    }

    #[test]
    fn noise_has_its_standard_deviation_and_follows_its_seed() {
        // 20 000 samples: the sample std of N(0, σ) is within 3 % of σ with probability
        // far above 1 - 1e-6 (its relative standard error is 1/sqrt(2 n) = 0.5 %).
        let p = SensorParams {
            sample_period_s: 1.0,
            pressure_noise_pa: 2.0e5,
            noise_seed: 7,
            ..Default::default()
        };
        let draw = |p: &SensorParams| {
            let mut s = Sensors::new(p.clone()).unwrap();
            (0..20_000)
                .map(|i| {
                    s.observe(&m(i as f64, 0.0), 1e-9);
                    s.read(i as f64, 1e-9).feed_pressure_a_pa
                })
                .collect::<Vec<_>>()
        };
        let a = draw(&p);
        let mean = a.iter().sum::<f64>() / a.len() as f64;
        let sd = (a.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / a.len() as f64).sqrt();
        assert!(
            (sd - 2.0e5).abs() < 0.03 * 2.0e5,
            "noise std {sd:.4e} Pa, expected 2e5 Pa +- 3 %"
        );
        assert!(
            mean.abs() < 0.05 * 2.0e5,
            "noise mean {mean:.3e} Pa, expected 0"
        );
        assert_eq!(a, draw(&p), "the same seed must give the same noise");
        let b = draw(&SensorParams {
            noise_seed: 8,
            ..p.clone()
        });
        assert_ne!(a, b, "another seed must give other noise");
    }
}
