//! What the rig's sensors report, declared once.
//!
//! One declaration (the `measurement_channels!` invocation below) gives the [`Measurements`]
//! struct, [`MEASUREMENT_CHANNELS`] (name, unit, meaning: docs, bindings, FMU outputs) and the
//! noise each channel gets from the sensors ([`super::SensorParams`]: which standard deviation
//! applies to it, drawn in declaration order), and [`MeasurementId`], a channel named by its
//! field (a controller's [`super::SetPoint`] says by it what it regulates).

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

        /// One measurement channel, named as its field of [`Measurements`].
        #[allow(non_camel_case_types)]
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum MeasurementId {
            $( $(#[doc = $doc])+ $field, )+
        }

        impl MeasurementId {
            /// Every channel, in declaration order.
            pub const ALL: &'static [MeasurementId] = &[ $( MeasurementId::$field, )+ ];
        }

        impl Measurements {
            /// The value of channel `id` as `f64`.
            pub fn get(&self, id: MeasurementId) -> f64 {
                match id { $( MeasurementId::$field => self.$field as f64, )+ }
            }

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

impl MeasurementId {
    /// The channel's declaration (name, unit, meaning).
    pub fn channel(self) -> &'static ChannelDef {
        &MEASUREMENT_CHANNELS[self as usize]
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_measurement_id_names_its_own_channel_and_value() {
        // Each id's declaration and value are the ones at its position: a channel table
        // reordered against the struct would give a set point the wrong unit or value.
        let m = Measurements::from_array_for_test();
        assert_eq!(MeasurementId::ALL.len(), MEASUREMENT_COUNT);
        for (i, id) in MeasurementId::ALL.iter().enumerate() {
            assert_eq!(*id as usize, i, "{id:?}");
            assert_eq!(id.channel().name, format!("{id:?}"), "{id:?}");
            assert_eq!(m.get(*id), m.to_array()[i], "{id:?}");
        }
    }

    impl Measurements {
        /// Distinct values 1, 2, ... in declaration order.
        fn from_array_for_test() -> Self {
            Self {
                t: 1.0,
                gauge_strain: 2.0,
                feed_pressure_a_pa: 3.0,
                feed_pressure_b_pa: 4.0,
                feed_supply_pressure_pa: 5.0,
                feed_flow_a_m3_per_s: 6.0,
                feed_position_m: 7.0,
                feed_velocity_m_per_s: 8.0,
                rotation_pressure_a_pa: 9.0,
                rotation_pressure_b_pa: 10.0,
                rotation_supply_pressure_pa: 11.0,
                rotation_flow_a_m3_per_s: 12.0,
                rotation_speed_rad_per_s: 13.0,
                depth_m: 14.0,
                percussion_flow_m3_per_s: 15.0,
                percussion_pressure_pa: 16.0,
                wave_blows: 17,
                reflected_wave_fraction: 18.0,
                reflected_tension_fraction: 19.0,
                incident_wave_energy_j: 20.0,
            }
        }
    }
}
