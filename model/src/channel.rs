//! The six control channels, named as everywhere else (config keys, CLI, FMU).

use serde::{Deserialize, Serialize};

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

    /// The channel's name as used in config keys and signal names.
    pub fn name(self) -> &'static str {
        match self {
            Channel::X => "x",
            Channel::Y => "y",
            Channel::Z => "z",
            Channel::Roll => "roll",
            Channel::Pitch => "pitch",
            Channel::Yaw => "yaw",
        }
    }

    /// Index 0..6 in [`Channel::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Parses a channel name.
    pub fn from_name(name: &str) -> Option<Channel> {
        Channel::ALL.into_iter().find(|c| c.name() == name)
    }
}

impl std::fmt::Display for Channel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
