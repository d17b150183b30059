//! What the cascade is configured with (design §3): the names of the channel laws
//! ([`ControllerKind`]), the per-channel choice, the `[ctrl]` timing and the view of the scenario
//! a vehicle's controller is built from ([`ControlConfig`]).

use serde::{Deserialize, Serialize};

use super::fuzzy_pid::{FuzzyConfig, KiLaw};
use super::pid::PidConfig;
use crate::allocation::AllocConfig;
use crate::channel::{Channel, PerChannel};
use crate::error::{check_range, AngleRange, ConfigError};
use crate::names::{Choice, Named};

/// The shortest control period, s (`ctrl.period`'s lower bound).
pub const MIN_PERIOD: f64 = 1e-4;

/// Which law a channel uses (`controller`, `ctrl.channel.<ch>`); each is a file of this module
/// registered in `registry.rs`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ControllerKind {
    /// Classical PID with fixed gains (Eq. 5).
    Pid,
    /// Mamdani fuzzy gain-scheduled PID (Section 3.2).
    #[default]
    Fuzzy,
}

impl Named for ControllerKind {
    const WHAT: &'static str = "controller";
    const CHOICES: &'static [Choice<Self>] = &[
        Choice {
            value: ControllerKind::Pid,
            name: "pid",
            help: "classical PID with fixed gains",
        },
        Choice {
            value: ControllerKind::Fuzzy,
            name: "fuzzy",
            help: "Mamdani fuzzy gain-scheduled PID",
        },
    ];
}

crate::named_str!(ControllerKind);

/// Per-channel choice of law; an absent entry uses the top-level `controller`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ChannelOverrides {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub x: Option<ControllerKind>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub y: Option<ControllerKind>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub z: Option<ControllerKind>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub roll: Option<ControllerKind>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pitch: Option<ControllerKind>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub yaw: Option<ControllerKind>,
}

/// Allowed `ctrl.max_tilt`: 1° to 80°.
pub const MAX_TILT_RANGE: AngleRange = AngleRange {
    lo_deg: 1.0,
    hi_deg: 80.0,
};

/// Timing and limits of the cascade.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CtrlTiming {
    /// Control period, s (default 0.002 = 500 Hz); an integer multiple of `sim.dt`.
    pub period: f64,
    /// Tilt clamp on the desired roll and pitch, rad (default 35° = 0.6108652381980153,
    /// range 1° to 80°). The old key `ctrl.max_tilt_deg` (degrees) still reads.
    pub max_tilt: f64,
    /// Per-channel law overrides, e.g. `ctrl.channel.z = "pid"`.
    pub channel: ChannelOverrides,
}

impl Default for CtrlTiming {
    fn default() -> Self {
        Self {
            period: 0.002,
            max_tilt: 35f64.to_radians(),
            channel: ChannelOverrides::default(),
        }
    }
}

/// Everything a vehicle's controller is built from (a view of the scenario).
#[derive(Debug, Clone, PartialEq)]
pub struct ControlConfig {
    pub controller: ControllerKind,
    pub ki_law: KiLaw,
    pub period: f64,
    /// Tilt clamp, rad.
    pub max_tilt: f64,
    pub overrides: ChannelOverrides,
    pub pid: PerChannel<PidConfig>,
    pub fuzzy: PerChannel<FuzzyConfig>,
    pub alloc: AllocConfig,
}

impl ControlConfig {
    /// The law in force on channel `ch`.
    pub fn kind(&self, ch: Channel) -> ControllerKind {
        let o = &self.overrides;
        let v = match ch {
            Channel::X => o.x,
            Channel::Y => o.y,
            Channel::Z => o.z,
            Channel::Roll => o.roll,
            Channel::Pitch => o.pitch,
            Channel::Yaw => o.yaw,
        };
        v.unwrap_or(self.controller)
    }

    pub fn validate_timing(period: f64, max_tilt: f64) -> Result<(), ConfigError> {
        check_range("ctrl.period", period, MIN_PERIOD, 1.0, "s")?;
        MAX_TILT_RANGE.check("ctrl.max_tilt", max_tilt)?;
        Ok(())
    }
}
