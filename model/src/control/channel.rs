//! One control channel: a fixed-gain PID or a fuzzy-scheduled one over the same PID states.

use serde::{Deserialize, Serialize};

use super::fuzzy_pid::FuzzyScheduler;
use super::pid::{clamp_dir, PidConfig, PidState, SaturationDir};
use super::ControlConfig;
use crate::channel::Channel;
use crate::error::ConfigError;
use crate::names::{Choice, Named};

/// Which law a channel uses.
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

/// Output of one channel update.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ChannelOutput {
    /// Clamped control (desired acceleration), m/s² or rad/s².
    pub u: f64,
    /// Own output clamp direction.
    pub dir: SaturationDir,
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
}

/// A configured channel (immutable; its memory lives in [`PidState`]).
#[derive(Debug, Clone)]
pub struct ChannelController {
    pid: PidConfig,
    fuzzy: Option<FuzzyScheduler>,
}

impl ChannelController {
    pub fn new(cfg: &ControlConfig, ch: Channel) -> Result<Self, ConfigError> {
        let pid = cfg.pid.get(ch).clone();
        pid.validate().map_err(|e| e.within(&format!("pid.{ch}")))?;
        let fuzzy = match cfg.kind(ch) {
            ControllerKind::Pid => None,
            ControllerKind::Fuzzy => Some(
                FuzzyScheduler::new(cfg.fuzzy.get(ch), cfg.ki_law)
                    .map_err(|e| e.within(&format!("fuzzy.{ch}")))?,
            ),
        };
        Ok(Self { pid, fuzzy })
    }

    /// One update with error `e` (and its wrapped difference `de` for yaw).
    #[inline]
    pub fn update(
        &self,
        state: &mut PidState,
        e: f64,
        de: Option<f64>,
        ts: f64,
        blocked: SaturationDir,
        frozen: bool,
    ) -> ChannelOutput {
        let c = &self.pid;
        let t = state.advance(e, de, ts, c, blocked, frozen);
        let (kp, ki, kd) = match &self.fuzzy {
            None => (c.kp, c.ki, c.kd),
            Some(f) => {
                let g = f.gains(t.error, t.derivative);
                (g.kp, g.ki, g.kd)
            }
        };
        let raw = kp * t.error + ki * t.integral + kd * t.derivative;
        let (u, dir) = clamp_dir(raw, c.u_min, c.u_max);
        ChannelOutput { u, dir, kp, ki, kd }
    }
}
