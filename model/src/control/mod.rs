//! The cascade fuzzy PID controller (SPEC §3): configuration, channels, the cascade.

pub mod cascade;
pub mod channel;
pub mod fuzzy_pid;
pub mod pid;

use serde::{Deserialize, Serialize};

use crate::allocation::AllocMethod;
use crate::channel::Channel;
use crate::error::{check_range, ConfigError};
pub use cascade::{Cascade, ControlOutput, Measurement, Setpoint};
pub use channel::ControllerKind;
pub use fuzzy_pid::{FuzzyConfig, KiLaw};
pub use pid::PidConfig;

/// One value per control channel.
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

/// Timing and limits of the cascade.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CtrlTiming {
    /// Control period, s (default 0.002 = 500 Hz); an integer multiple of `sim.dt`.
    pub period: f64,
    /// Tilt clamp on the desired roll and pitch, degrees (default 35).
    pub max_tilt_deg: f64,
    /// Per-channel law overrides, e.g. `ctrl.channel.z = "pid"`.
    pub channel: ChannelOverrides,
}

impl Default for CtrlTiming {
    fn default() -> Self {
        Self {
            period: 0.002,
            max_tilt_deg: 35.0,
            channel: ChannelOverrides::default(),
        }
    }
}

/// Allocation settings.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AllocConfig {
    /// `qp` (default) or `inverse`.
    pub method: AllocMethod,
}

/// Everything a vehicle's controller is built from (a view of the scenario).
#[derive(Debug, Clone, PartialEq)]
pub struct ControlConfig {
    pub controller: ControllerKind,
    pub ki_law: KiLaw,
    pub period: f64,
    pub max_tilt_deg: f64,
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

    pub fn validate_timing(period: f64, max_tilt_deg: f64) -> Result<(), ConfigError> {
        check_range("ctrl.period", period, 1e-4, 1.0, "s")?;
        check_range("ctrl.max_tilt_deg", max_tilt_deg, 1.0, 80.0, "deg")?;
        Ok(())
    }
}

/// SPEC §3 defaults for the fixed-gain PID of each channel.
pub fn default_pid(ch: Channel, g: f64) -> PidConfig {
    match ch {
        Channel::X | Channel::Y => {
            let u = g * 35f64.to_radians().tan();
            PidConfig {
                kp: 1.0,
                ki: 0.3,
                kd: 1.2,
                u_min: -u,
                u_max: u,
                i_max: 15.0,
                tf: 0.05,
            }
        }
        Channel::Z => PidConfig {
            kp: 1.5,
            ki: 0.3,
            kd: 2.5,
            u_min: -0.8 * g,
            u_max: 1.5 * g,
            i_max: 3.0,
            tf: 0.05,
        },
        Channel::Roll | Channel::Pitch | Channel::Yaw => PidConfig {
            kp: 6.0,
            ki: 0.0,
            kd: 1.75,
            u_min: -100.0,
            u_max: 100.0,
            i_max: 0.5,
            tf: 0.02,
        },
    }
}

/// SPEC §3 defaults for the fuzzy PID of each channel (paper Ki law).
pub fn default_fuzzy(ch: Channel) -> FuzzyConfig {
    let (kp, kd, alpha, e_max, de_max) = match ch {
        Channel::X | Channel::Y => ((0.5, 1.5), (0.8, 1.6), (0.05, 0.20), 1.0, 4.0),
        Channel::Z => ((1.0, 2.0), (2.0, 3.0), (0.2, 0.5), 2.0, 4.0),
        Channel::Roll | Channel::Pitch | Channel::Yaw => {
            ((4.0, 8.0), (1.5, 2.5), (0.0, 0.05), 0.6, 10.0)
        }
    };
    FuzzyConfig {
        kp_min: kp.0,
        kp_max: kp.1,
        kd_min: kd.0,
        kd_max: kd.1,
        alpha_min: alpha.0,
        alpha_max: alpha.1,
        e_max,
        de_max,
        e_mf: Default::default(),
        de_mf: Default::default(),
        rules: Default::default(),
    }
}
