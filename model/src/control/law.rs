//! The seam between the cascade and a channel's control law (design §3, order of operations
//! design §15): what a law gets at one update of one channel and what it gives back.
//!
//! A law lives in a file of its own and implements [`ChannelLaw`]; `registry.rs` lists the laws
//! and `config.rs` names them ([`super::config::ControllerKind`]). The cascade computes the
//! errors, the clamps around the channels and the saturation report; a law sees one error.

use serde::de::DeserializeOwned;
use serde::Serialize;

/// Which limit a channel hit at its last update: the direction in which its integrator may
/// not grow. `+1` (upper limit: a positive error would push further), `−1`, or `0`.
pub type SaturationDir = i8;

/// What a law gets at one update.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ChannelInput {
    /// e_k = setpoint − measured, m or rad (already wrapped to (−π, π] for yaw).
    pub error: f64,
    /// The error is an angle: e_k − e_{k−1} is wrapped to (−π, π] as well (yaw, design §15).
    pub wrapped: bool,
    /// Control period Ts, s.
    pub period: f64,
    /// Saturation direction the previous update reported (design §15): an integrator does not
    /// grow this way.
    pub blocked: SaturationDir,
    /// Integrator frozen: the vehicle is grounded and the channel is x, y, roll or pitch
    /// (design §2.5).
    pub frozen: bool,
}

/// What a law gives back from one update.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ChannelOutput {
    /// Clamped control (desired acceleration), m/s² or rad/s².
    pub u: f64,
    /// Own output clamp direction.
    pub dir: SaturationDir,
    /// Gains in effect (the `uavN.gain.<ch>.*` signals): Kp 1/s², Ki 1/s³, Kd 1/s.
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
}

/// A control law of one channel: immutable once built, its memory kept apart so that a
/// snapshot holds it.
pub trait ChannelLaw {
    /// What the law remembers between updates (part of every [`crate::Snapshot`]).
    type Memory: Copy + Default + PartialEq + Serialize + DeserializeOwned;

    /// One update at the control period.
    fn update(&self, memory: &mut Self::Memory, input: &ChannelInput) -> ChannelOutput;
}

/// Clamps `u` to [lo, hi]; the direction is ±1 only when strictly beyond a limit.
#[inline]
pub fn clamp_dir(u: f64, lo: f64, hi: f64) -> (f64, SaturationDir) {
    if u > hi {
        (hi, 1)
    } else if u < lo {
        (lo, -1)
    } else {
        (u, 0)
    }
}

/// Wraps an angle or an angle difference to (−π, π], rad.
#[inline]
pub fn wrap(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut r = a % two_pi;
    if r <= -std::f64::consts::PI {
        r += two_pi;
    } else if r > std::f64::consts::PI {
        r -= two_pi;
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clamps_are_strict() {
        assert_eq!(clamp_dir(1.0, -1.0, 1.0), (1.0, 0));
        assert_eq!(clamp_dir(1.0 + 1e-15, -1.0, 1.0), (1.0, 1));
        assert_eq!(clamp_dir(-3.0, -1.0, 1.0), (-1.0, -1));
    }

    #[test]
    fn wrap_lands_in_the_half_open_interval() {
        use std::f64::consts::PI;
        assert_eq!(wrap(PI), PI);
        assert_eq!(wrap(-PI), PI);
        assert!((wrap(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
        assert!((wrap(-7.0) - (-7.0 + 2.0 * PI)).abs() < 1e-15);
    }
}
