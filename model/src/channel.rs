//! The six control channels, named as everywhere else (config keys, CLI, FMU), and one value
//! per channel ([`PerChannel`]).

use serde::{Deserialize, Serialize};

use crate::names::{Choice, Named};

/// A control channel of the cascade.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Channel {
    X,
    Y,
    Z,
    Roll,
    Pitch,
    Yaw,
}

impl Channel {
    /// All channels, outer loop first.
    pub const ALL: [Channel; 6] = [
        Channel::X,
        Channel::Y,
        Channel::Z,
        Channel::Roll,
        Channel::Pitch,
        Channel::Yaw,
    ];

    /// Index 0..6 in [`Channel::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }
}

impl Named for Channel {
    const WHAT: &'static str = "channel";
    const CHOICES: &'static [Choice<Self>] = &[
        Choice {
            value: Channel::X,
            name: "x",
            help: "position along world x",
        },
        Choice {
            value: Channel::Y,
            name: "y",
            help: "position along world y",
        },
        Choice {
            value: Channel::Z,
            name: "z",
            help: "altitude",
        },
        Choice {
            value: Channel::Roll,
            name: "roll",
            help: "roll angle",
        },
        Choice {
            value: Channel::Pitch,
            name: "pitch",
            help: "pitch angle",
        },
        Choice {
            value: Channel::Yaw,
            name: "yaw",
            help: "yaw angle",
        },
    ];
}

crate::named_str!(Channel);

/// One value per control channel (the `pid.<ch>`, `fuzzy.<ch>` tables of design §3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PerChannel<T> {
    pub x: T,
    pub y: T,
    pub z: T,
    pub roll: T,
    pub pitch: T,
    pub yaw: T,
}

impl<T> PerChannel<T> {
    pub fn get(&self, ch: Channel) -> &T {
        match ch {
            Channel::X => &self.x,
            Channel::Y => &self.y,
            Channel::Z => &self.z,
            Channel::Roll => &self.roll,
            Channel::Pitch => &self.pitch,
            Channel::Yaw => &self.yaw,
        }
    }

    pub fn get_mut(&mut self, ch: Channel) -> &mut T {
        match ch {
            Channel::X => &mut self.x,
            Channel::Y => &mut self.y,
            Channel::Z => &mut self.z,
            Channel::Roll => &mut self.roll,
            Channel::Pitch => &mut self.pitch,
            Channel::Yaw => &mut self.yaw,
        }
    }

    /// Builds each channel's value from a function of the channel.
    pub fn from_fn(mut f: impl FnMut(Channel) -> T) -> Self {
        Self {
            x: f(Channel::X),
            y: f(Channel::Y),
            z: f(Channel::Z),
            roll: f(Channel::Roll),
            pitch: f(Channel::Pitch),
            yaw: f(Channel::Yaw),
        }
    }
}
