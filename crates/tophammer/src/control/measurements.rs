//! What the rig's sensors report, declared once.
//!
//! One declaration (the `measurement_channels!` invocation below) gives the [`Measurements`]
//! struct, [`MEASUREMENT_CHANNELS`] (name, unit, meaning: docs, bindings, FMU outputs) and the
//! noise each channel gets from the sensors ([`super::SensorParams`]: which standard deviation
//! applies to it, drawn in declaration order).

use serde::{Deserialize, Serialize};

use super::commands::ChannelDef;
use super::SensorParams;
use crate::noise::SplitMix64;

macro_rules! noisy {
    ($v:expr, $draw:ident, $p:ident, none) => {
        $v
    };
    ($v:expr, $draw:ident, $p:ident, $sigma:ident) => {
        $v + $draw($p.$sigma)
    };
}

macro_rules! measurement_channels {
    ($( $(#[doc = $doc:literal])+ $field:ident : $ty:ty [$unit:literal], noise $noise:ident; )+) => {
        /// What the rig's sensors report (one sample).
        #[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
        pub struct Measurements {
            $( $(#[doc = $doc])+ pub $field: $ty, )+
        }

        /// Every measurement channel, in declaration order.
        pub const MEASUREMENT_CHANNELS: &[ChannelDef] = &[
            $( ChannelDef {
                name: stringify!($field),
                unit: $unit,
                min: f64::NEG_INFINITY,
                max: f64::INFINITY,
                doc: concat!($($doc),+),
            }, )+
        ];

        impl Measurements {
            /// The values in declaration order ([`MEASUREMENT_CHANNELS`]), as `f64`.
            pub fn to_array(&self) -> [f64; MEASUREMENT_COUNT] {
                [ $( self.$field as f64, )+ ]
            }

            /// These values as the sensors `p` report them: each noisy channel plus its
            /// standard deviation times a normal draw of `rng` (no draw where it is 0).
            pub(crate) fn with_noise(&self, p: &SensorParams, rng: &mut SplitMix64) -> Self {
                let mut draw = |s: f64| if s > 0.0 { s * rng.normal() } else { 0.0 };
                Self { $( $field: noisy!(self.$field, draw, p, $noise), )+ }
            }
        }
    };
}

/// The number of measurement channels.
pub const MEASUREMENT_COUNT: usize = 20;

measurement_channels! {
    /// Time the sensors sampled \[s\].
    t: f64 ["s"], noise none;
    /// Strain at gauge 0 of the drill string \[-\] (tension positive).
    gauge_strain: f64 ["-"], noise strain_noise;
    /// Feed cylinder side-A (feeding side) pressure \[Pa\].
    feed_pressure_a_pa: f64 ["Pa"], noise pressure_noise_pa;
    /// Feed cylinder side-B pressure \[Pa\].
    feed_pressure_b_pa: f64 ["Pa"], noise pressure_noise_pa;
    /// Feed pump supply pressure \[Pa\].
    feed_supply_pressure_pa: f64 ["Pa"], noise pressure_noise_pa;
    /// Flow into feed side A \[m^3/s\].
    feed_flow_a_m3_per_s: f64 ["m^3/s"], noise flow_noise_m3_per_s;
    /// Feed cylinder position \[m\].
    feed_position_m: f64 ["m"], noise position_noise_m;
    /// Feed cylinder velocity \[m/s\].
    feed_velocity_m_per_s: f64 ["m/s"], noise velocity_noise_m_per_s;
    /// Rotation motor port-A pressure \[Pa\].
    rotation_pressure_a_pa: f64 ["Pa"], noise pressure_noise_pa;
    /// Rotation motor port-B pressure \[Pa\].
    rotation_pressure_b_pa: f64 ["Pa"], noise pressure_noise_pa;
    /// Rotation pump supply pressure \[Pa\].
    rotation_supply_pressure_pa: f64 ["Pa"], noise pressure_noise_pa;
    /// Flow into the rotation motor's port A \[m^3/s\].
    rotation_flow_a_m3_per_s: f64 ["m^3/s"], noise flow_noise_m3_per_s;
    /// Rotation speed \[rad/s\].
    rotation_speed_rad_per_s: f64 ["rad/s"], noise speed_noise_rad_per_s;
    /// Hole depth \[m\].
    depth_m: f64 ["m"], noise position_noise_m;
    /// Percussion flow \[m^3/s\].
    percussion_flow_m3_per_s: f64 ["m^3/s"], noise flow_noise_m3_per_s;
    /// Percussion pressure \[Pa\].
    percussion_pressure_pa: f64 ["Pa"], noise pressure_noise_pa;
    /// Blows whose waves the analysis of gauge 0 has completed (`stress_wave.rs`) \[-\].
    wave_blows: u64 ["-"], noise none;
    /// `E_r / E_i` of the last analysed blow: reflected over incident wave energy at gauge 0
    /// \[-\] (0 before the first).
    reflected_wave_fraction: f64 ["-"], noise none;
    /// `E_r,t / E_i` of the last analysed blow: the part reflected as tension \[-\].
    reflected_tension_fraction: f64 ["-"], noise none;
    /// Incident wave energy `E_i` of the last analysed blow at gauge 0 \[J\] (0 before the
    /// first).
    incident_wave_energy_j: f64 ["J"], noise none;
}
