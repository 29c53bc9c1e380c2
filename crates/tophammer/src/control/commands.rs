//! The command channels of the drill, declared once: what the operator or a controller sets.
//!
//! One declaration (the `command_channels!` invocation below) gives
//! - [`DrillCommands`]: the open-loop schedules of `[drilling.commands]`, one [`Signal`] each;
//! - [`Commands`]: what a controller returns, `None` keeping the schedule;
//! - [`CommandValues`]: the values the plant gets over one exchange interval (the step API's
//!   input, [`crate::simulator::Drill::advance`]);
//! - [`COMMAND_CHANNELS`]: name, unit, range and meaning of each channel (docs, bindings, FMU).
//!
//! A value from a controller or a user is clamped to its channel's range; a non-finite one is
//! refused with [`SimError::NonFinite`] naming the channel.

use serde::{Deserialize, Serialize};

use crate::error::{ModelError, Problems, SimError};
use crate::signal::Signal;
use crate::units::{BAR, LPM};

/// One channel of a declared list: its name (the struct field and the scenario key), unit and
/// meaning.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelDef {
    /// Field, key and column name.
    pub name: &'static str,
    /// SI unit (`-` for none).
    pub unit: &'static str,
    /// Smallest allowed value.
    pub min: f64,
    /// Largest allowed value.
    pub max: f64,
    /// Meaning.
    pub doc: &'static str,
}

impl ChannelDef {
    /// The allowed range as the validation messages state it.
    pub fn range_text(&self) -> String {
        if self.max.is_finite() {
            format!("must be in [{}, {}]", self.min, self.max)
        } else {
            format!("must be >= {}", self.min)
        }
    }

    /// `channels` as a Markdown table (name, unit, range, meaning): the tables of
    /// `docs/model/control.md`, "Channels", which a test keeps equal to the declarations.
    pub fn markdown_table(channels: &[ChannelDef]) -> String {
        let mut s = String::from("| name | unit | range | meaning |\n|---|---|---|---|\n");
        for c in channels {
            let range = match (c.min.is_finite(), c.max.is_finite()) {
                (true, true) => format!("[{}, {}]", c.min, c.max),
                (true, false) => format!(">= {}", c.min),
                _ => "-".to_string(),
            };
            // the doc comments' escaped brackets (rustdoc) read as plain brackets here
            let doc = c.doc.trim().replace("\\[", "[").replace("\\]", "]");
            s.push_str(&format!(
                "| `{}` | {} | {range} | {doc} |\n",
                c.name, c.unit
            ));
        }
        s
    }
}

macro_rules! command_channels {
    ($( $(#[doc = $doc:literal])+ $field:ident [$unit:literal] in [$lo:expr, $hi:expr], default $def:expr; )+) => {
        /// What the operator (or a controller) sets, as time signals (`[drilling.commands]`).
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct DrillCommands {
            $( $(#[doc = $doc])+ pub $field: Signal, )+
        }

        impl Default for DrillCommands {
            fn default() -> Self {
                Self { $( $field: Signal::Constant($def), )+ }
            }
        }

        /// What a controller actuates; `None` keeps the open-loop schedule of
        /// `[drilling.commands]`. Values are clamped to [`COMMAND_CHANNELS`]' ranges.
        #[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
        pub struct Commands {
            $( $(#[doc = $doc])+ pub $field: Option<f64>, )+
        }

        /// The commands in force over one exchange interval, every channel set (SI units).
        #[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
        pub struct CommandValues {
            $( $(#[doc = $doc])+ pub $field: f64, )+
        }

        /// Every command channel, in declaration order.
        pub const COMMAND_CHANNELS: &[ChannelDef] = &[
            $( ChannelDef {
                name: stringify!($field),
                unit: $unit,
                min: $lo,
                max: $hi,
                doc: concat!($($doc),+),
            }, )+
        ];

        impl DrillCommands {
            /// The schedules' values at `t` \[s\].
            pub fn values_at(&self, t: f64) -> CommandValues {
                CommandValues { $( $field: self.$field.value_at(t), )+ }
            }

            /// Every schedule sampled at `t`, as a controller's commands.
            pub fn sampled(&self, t: f64) -> Commands {
                Commands { $( $field: Some(self.$field.value_at(t)), )+ }
            }

            /// Checks every schedule's values against its channel's range (keys
            /// `commands.<channel>`).
            pub fn validate(&self) -> Result<(), ModelError> {
                let mut p = Problems::new();
                let mut i = 0;
                $(
                    let ch = &COMMAND_CHANNELS[i];
                    p.check(self.$field.validate_values(
                        &format!("commands.{}", ch.name),
                        |v| v >= ch.min && v <= ch.max,
                        &ch.range_text(),
                    ));
                    i += 1;
                )+
                let _ = i;
                p.finish()
            }
        }

        impl CommandValues {
            /// These values with those `c` sets (clamped to each channel's range) in their
            /// place; a non-finite value of `c` is refused, naming its channel, at time `t`.
            pub fn with(mut self, c: &Commands, t: f64) -> Result<Self, SimError> {
                let mut i = 0;
                $(
                    if let Some(x) = c.$field {
                        self.$field = clamp_channel(&COMMAND_CHANNELS[i], x, t)?;
                    }
                    i += 1;
                )+
                let _ = i;
                Ok(self)
            }

            /// These values clamped to their ranges; non-finite ones refused.
            pub fn checked(self, t: f64) -> Result<Self, SimError> {
                let all = Commands { $( $field: Some(self.$field), )+ };
                self.with(&all, t)
            }

            /// The values in declaration order ([`COMMAND_CHANNELS`]).
            pub fn to_array(&self) -> [f64; COMMAND_COUNT] {
                [ $( self.$field, )+ ]
            }

            /// Values in declaration order ([`COMMAND_CHANNELS`]).
            pub fn from_array(a: [f64; COMMAND_COUNT]) -> Self {
                let [ $( $field, )+ ] = a;
                Self { $( $field, )+ }
            }
        }
    };
}

/// The number of command channels.
pub const COMMAND_COUNT: usize = 6;

fn clamp_channel(ch: &ChannelDef, x: f64, t: f64) -> Result<f64, SimError> {
    if x.is_finite() {
        Ok(x.clamp(ch.min, ch.max))
    } else {
        Err(SimError::NonFinite {
            subsystem: "commands".into(),
            quantity: ch.name.into(),
            value: x,
            t,
        })
    }
}

command_channels! {
    /// Feed valve command \[-\] in \[-1, 1\] (> 0 feeds toward the rock).
    feed_valve ["-"] in [-1.0, 1.0], default 1.0;
    /// Requested supply pressure of the feed pump \[Pa\].
    feed_supply_pressure_pa ["Pa"] in [0.0, f64::INFINITY], default 160.0 * BAR;
    /// Rotation valve command \[-\] in \[-1, 1\] (> 0 rotates forward).
    rotation_valve ["-"] in [-1.0, 1.0], default 0.8;
    /// Requested supply pressure of the rotation pump \[Pa\].
    rotation_supply_pressure_pa ["Pa"] in [0.0, f64::INFINITY], default 190.0 * BAR;
    /// Q_perc: percussion flow \[m^3/s\] (a measured record can be replayed as a CSV series).
    percussion_flow_m3_per_s ["m^3/s"] in [0.0, f64::INFINITY], default 80.0 * LPM;
    /// p_perc: percussion pressure \[Pa\].
    percussion_pressure_pa ["Pa"] in [0.0, f64::INFINITY], default 180.0 * BAR;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn controller_values_are_clamped_to_their_channel_and_nan_is_refused() {
        let base = DrillCommands::default().values_at(0.0);
        let c = Commands {
            feed_valve: Some(3.0),
            percussion_flow_m3_per_s: Some(-1.0),
            ..Default::default()
        };
        let v = base.with(&c, 0.5).unwrap();
        assert_eq!(v.feed_valve, 1.0);
        assert_eq!(v.percussion_flow_m3_per_s, 0.0);
        assert_eq!(v.rotation_valve, base.rotation_valve);
        let bad = Commands {
            rotation_valve: Some(f64::NAN),
            ..Default::default()
        };
        let e = base.with(&bad, 0.5).unwrap_err().to_string();
        assert!(e.contains("rotation_valve") && e.contains("0.5"), "{e}");
        assert_eq!(CommandValues::from_array(base.to_array()), base);
        assert_eq!(COMMAND_CHANNELS.len(), COMMAND_COUNT);
    }
}
