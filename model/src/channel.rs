//! The six control channels, named as everywhere else (config keys, CLI, FMU).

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
