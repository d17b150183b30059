//! The registered channel laws (design §3): one [`Law`] variant per law, each delegating to its
//! own file, so the cascade runs any of them without knowing which.
//!
//! Adding a law: its file in this module (its configuration and a [`ChannelLaw`]), its name in
//! [`ControllerKind`] (`config.rs`), and here a variant with its arms in [`Law::new`],
//! [`Law::validate`] and [`Law::update`].

use super::config::{ControlConfig, ControllerKind};
use super::fuzzy_pid::{FuzzyPidLaw, FuzzyScheduler};
use super::law::{ChannelInput, ChannelLaw, ChannelOutput};
use super::pid::{PidConfig, PidLaw, PidState};
use crate::channel::Channel;
use crate::error::ConfigError;

/// A channel's memory in a snapshot. Every registered law keeps the discrete PID states
/// (design §3: PID and fuzzy channels share them), so a snapshot holds one [`PidState`] per
/// channel; a law with memory of another shape makes this an enum of shapes, which changes the
/// FMU state format (its version in fmu/src/state.rs).
pub type ChannelMemory = PidState;

/// One channel's law, built from the configuration.
///
/// Variants are held inline (six per vehicle, built once), so an update reads its law without
/// an indirection.
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)]
pub enum Law {
    /// `pid`: fixed gains (pid.rs).
    Pid(PidLaw),
    /// `fuzzy`: scheduled gains (fuzzy_pid.rs).
    Fuzzy(FuzzyPidLaw),
}

impl Law {
    /// The law in force on channel `ch`, validated; errors name the full key.
    pub fn new(cfg: &ControlConfig, ch: Channel) -> Result<Self, ConfigError> {
        let pid = || validated_pid(cfg, ch).cloned();
        Ok(match cfg.kind(ch) {
            ControllerKind::Pid => Law::Pid(PidLaw::new(pid()?)),
            ControllerKind::Fuzzy => {
                let pid = pid()?;
                let scheduler = FuzzyScheduler::new(cfg.fuzzy.get(ch), cfg.ki_law)
                    .map_err(|e| e.within(&format!("fuzzy.{ch}")))?;
                Law::Fuzzy(FuzzyPidLaw::new(pid, scheduler))
            }
        })
    }

    /// Checks the settings the law in force on `ch` reads (scenario validation); errors name
    /// the full key.
    pub fn validate(cfg: &ControlConfig, ch: Channel) -> Result<(), ConfigError> {
        match cfg.kind(ch) {
            ControllerKind::Pid => validated_pid(cfg, ch).map(drop),
            ControllerKind::Fuzzy => {
                validated_pid(cfg, ch)?;
                cfg.fuzzy
                    .get(ch)
                    .validate(cfg.ki_law)
                    .map_err(|e| e.within(&format!("fuzzy.{ch}")))
            }
        }
    }

    /// One update of the channel.
    #[inline]
    pub fn update(&self, memory: &mut ChannelMemory, input: &ChannelInput) -> ChannelOutput {
        match self {
            Law::Pid(law) => law.update(memory, input),
            Law::Fuzzy(law) => law.update(memory, input),
        }
    }
}

/// `pid.<ch>`, which every PID-form law reads (gains or only its limits and filter), validated.
fn validated_pid(cfg: &ControlConfig, ch: Channel) -> Result<&PidConfig, ConfigError> {
    let pid = cfg.pid.get(ch);
    pid.validate().map_err(|e| e.within(&format!("pid.{ch}")))?;
    Ok(pid)
}
