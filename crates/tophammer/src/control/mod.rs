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
pub mod pid;
pub mod stress_wave;

use serde::{Deserialize, Serialize};

use crate::error::{all_of, check_non_negative, check_param, check_positive, ModelError, Problems};

pub use anti_jamming::{AntiJamming, AntiJammingParams};
pub use builtin::{FeedPressureControl, FeedPressureParams, OpenLoop};
pub use pid::{Pid, PidParams};
pub use stress_wave::{StressWaveFeed, StressWaveParams};

/// What the rig's sensors report (one sample).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Measurements {
    /// Time the sensors sampled \[s\].
    pub t: f64,
    /// Strain at gauge 0 of the drill string \[-\] (tension positive).
    pub gauge_strain: f64,
    /// Feed cylinder side-A (feeding side) pressure \[Pa\].
    pub feed_pressure_a_pa: f64,
    /// Feed cylinder side-B pressure \[Pa\].
    pub feed_pressure_b_pa: f64,
    /// Feed pump supply pressure \[Pa\].
    pub feed_supply_pressure_pa: f64,
    /// Flow into feed side A \[m^3/s\].
    pub feed_flow_a_m3_per_s: f64,
    /// Feed cylinder position \[m\].
    pub feed_position_m: f64,
    /// Feed cylinder velocity \[m/s\].
    pub feed_velocity_m_per_s: f64,
    /// Rotation motor port-A pressure \[Pa\].
    pub rotation_pressure_a_pa: f64,
    /// Rotation motor port-B pressure \[Pa\].
    pub rotation_pressure_b_pa: f64,
    /// Rotation pump supply pressure \[Pa\].
    pub rotation_supply_pressure_pa: f64,
    /// Flow into the rotation motor's port A \[m^3/s\].
    pub rotation_flow_a_m3_per_s: f64,
    /// Rotation speed \[rad/s\].
    pub rotation_speed_rad_per_s: f64,
    /// Hole depth \[m\].
    pub depth_m: f64,
    /// Percussion flow \[m^3/s\].
    pub percussion_flow_m3_per_s: f64,
    /// Percussion pressure \[Pa\].
    pub percussion_pressure_pa: f64,
    /// Blows whose waves the analysis of gauge 0 has completed (`stress_wave.rs`) \[-\].
    pub wave_blows: u64,
    /// `E_r / E_i` of the last analysed blow: reflected over incident wave energy at gauge 0
    /// \[-\] (0 before the first).
    pub reflected_wave_fraction: f64,
    /// `E_r,t / E_i` of the last analysed blow: the part reflected as tension \[-\].
    pub reflected_tension_fraction: f64,
}

/// What a controller actuates; `None` keeps the open-loop schedule of `[drilling.commands]`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Commands {
    /// Feed valve command \[-\], clamped to \[-1, 1\].
    pub feed_valve: Option<f64>,
    /// Rotation valve command \[-\], clamped to \[-1, 1\].
    pub rotation_valve: Option<f64>,
    /// Requested feed supply pressure \[Pa\], clamped to >= 0.
    pub feed_supply_pressure_pa: Option<f64>,
    /// Requested rotation supply pressure \[Pa\], clamped to >= 0.
    pub rotation_supply_pressure_pa: Option<f64>,
    /// Percussion flow \[m^3/s\], clamped to >= 0.
    pub percussion_flow_m3_per_s: Option<f64>,
    /// Percussion pressure \[Pa\], clamped to >= 0.
    pub percussion_pressure_pa: Option<f64>,
}

/// A controller of the drill. Called by the drill at exchange-interval starts when its sample
/// is due (every [`Controller::sample_period`]), before the plant advances.
pub trait Controller {
    /// One sample at time `t` \[s\] with the sensors' latest (delayed, noisy) reading `m`.
    fn update(&mut self, t: f64, m: &Measurements) -> Commands;
    /// T_c: sample period \[s\]; must be >= the drill's exchange interval.
    fn sample_period(&self) -> f64;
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

/// SplitMix64: a small, fast, seedable generator (Steele, Lea, Flood 2014).
#[derive(Debug, Clone)]
pub(crate) struct SplitMix64(pub(crate) u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in (0, 1].
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    }
    /// Standard normal (Box-Muller, one value per pair of uniforms).
    pub(crate) fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// The sensors of a run: sampling, noise and the delay line (preallocated).
#[derive(Debug, Clone)]
pub struct Sensors {
    p: SensorParams,
    rng: SplitMix64,
    buf: Vec<Measurements>,
    head: usize,
    len: usize,
    next_sample: u64,
}

impl Sensors {
    /// Sensors with an empty delay line.
    pub fn new(p: SensorParams) -> Result<Self, ModelError> {
        p.validate()?;
        let cap = (p.delay_s / p.sample_period_s).ceil() as usize + 2;
        Ok(Self {
            rng: SplitMix64(p.noise_seed),
            buf: vec![Measurements::default(); cap],
            head: 0,
            len: 0,
            next_sample: 0,
            p,
        })
    }

    /// Offers the true values `m` (with `m.t` the current time): samples them if a sample is
    /// due (at `t >= j T_s` less `tol` \[s\]), adding noise. Allocates nothing.
    pub fn observe(&mut self, m: &Measurements, tol: f64) {
        let due = self.next_sample as f64 * self.p.sample_period_s;
        if m.t < due - tol {
            return;
        }
        while (self.next_sample as f64) * self.p.sample_period_s <= m.t + tol {
            self.next_sample += 1;
        }
        let p = &self.p;
        let r = &mut self.rng;
        let mut n = |s: f64| if s > 0.0 { s * r.normal() } else { 0.0 };
        let y = Measurements {
            t: m.t,
            gauge_strain: m.gauge_strain + n(p.strain_noise),
            feed_pressure_a_pa: m.feed_pressure_a_pa + n(p.pressure_noise_pa),
            feed_pressure_b_pa: m.feed_pressure_b_pa + n(p.pressure_noise_pa),
            feed_supply_pressure_pa: m.feed_supply_pressure_pa + n(p.pressure_noise_pa),
            feed_flow_a_m3_per_s: m.feed_flow_a_m3_per_s + n(p.flow_noise_m3_per_s),
            feed_position_m: m.feed_position_m + n(p.position_noise_m),
            feed_velocity_m_per_s: m.feed_velocity_m_per_s + n(p.velocity_noise_m_per_s),
            rotation_pressure_a_pa: m.rotation_pressure_a_pa + n(p.pressure_noise_pa),
            rotation_pressure_b_pa: m.rotation_pressure_b_pa + n(p.pressure_noise_pa),
            rotation_supply_pressure_pa: m.rotation_supply_pressure_pa + n(p.pressure_noise_pa),
            rotation_flow_a_m3_per_s: m.rotation_flow_a_m3_per_s + n(p.flow_noise_m3_per_s),
            rotation_speed_rad_per_s: m.rotation_speed_rad_per_s + n(p.speed_noise_rad_per_s),
            depth_m: m.depth_m + n(p.position_noise_m),
            percussion_flow_m3_per_s: m.percussion_flow_m3_per_s + n(p.flow_noise_m3_per_s),
            percussion_pressure_pa: m.percussion_pressure_pa + n(p.pressure_noise_pa),
            // per-blow figures of the analysis of the string's strain, delayed with the rest
            wave_blows: m.wave_blows,
            reflected_wave_fraction: m.reflected_wave_fraction,
            reflected_tension_fraction: m.reflected_tension_fraction,
        };
        let cap = self.buf.len();
        if self.len == cap {
            self.head = (self.head + 1) % cap;
            self.len -= 1;
        }
        self.buf[(self.head + self.len) % cap] = y;
        self.len += 1;
    }

    /// The reading a controller gets at `t`: the latest sample taken at or before `t - τ`
    /// (less `tol`), or the oldest one while the delay has not yet passed. Samples older than
    /// the one returned are dropped.
    pub fn read(&mut self, t: f64, tol: f64) -> Measurements {
        let cap = self.buf.len();
        let limit = t - self.p.delay_s + tol;
        while self.len > 1 && self.buf[(self.head + 1) % cap].t <= limit {
            self.head = (self.head + 1) % cap;
            self.len -= 1;
        }
        self.buf[self.head]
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
    /// Checks every range (also of the parameters of the controllers not selected).
    pub fn validate(&self) -> Result<(), ModelError> {
        all_of([
            check_positive("sample_period_s", self.sample_period_s),
            self.sensors.validate().map_err(|e| e.within("sensors")),
            self.feed_pressure
                .validate()
                .map_err(|e| e.within("feed_pressure")),
            self.anti_jamming
                .validate()
                .map_err(|e| e.within("anti_jamming")),
            self.stress_wave
                .validate()
                .map_err(|e| e.within("stress_wave")),
        ])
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
        open_loop: &crate::simulator::DrillCommands,
    ) -> Result<Option<Box<dyn Controller + Send>>, ModelError> {
        self.validate()?;
        let t = self.sample_period_s;
        Ok(match self.kind {
            ControllerKind::None => None,
            ControllerKind::OpenLoop => Some(Box::new(OpenLoop::new(open_loop.clone(), t)?)),
            ControllerKind::FeedPressure => Some(Box::new(FeedPressureControl::new(
                self.feed_pressure.clone(),
                t,
            )?)),
            ControllerKind::AntiJamming => {
                Some(Box::new(AntiJamming::new(self.anti_jamming.clone(), t)?))
            }
            ControllerKind::StressWave => {
                Some(Box::new(StressWaveFeed::new(self.stress_wave.clone(), t)?))
            }
        })
    }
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
