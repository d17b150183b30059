//! The discrete PID of design §3 and §15: filtered derivative of the error, clamped integrator
//! with saturation-aware anti-windup, output clamp, no start kick. [`PidState`] is the memory
//! and [`PidTerms::output`] the output of every PID-form law; [`PidLaw`] is the fixed-gain one
//! (`controller = "pid"`, design §3).

use serde::{Deserialize, Serialize};

use super::law::{clamp_dir, wrap, ChannelInput, ChannelLaw, ChannelOutput};
use crate::channel::Channel;
use crate::error::{check_nonnegative, check_positive, ConfigError};

/// Fixed PID gains and the channel's limits, one per channel.
///
/// Gains act on accelerations: m/s² per m for x, y, z; rad/s² per rad for attitude.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidConfig {
    /// Proportional gain (1/s² for both loops).
    pub kp: f64,
    /// Integral gain (1/s³).
    pub ki: f64,
    /// Derivative gain (1/s).
    pub kd: f64,
    /// Lower output clamp (m/s² or rad/s²); −u_max except for z.
    pub u_min: f64,
    /// Upper output clamp (m/s² or rad/s²).
    pub u_max: f64,
    /// Integrator bound: |I| ≤ i_max (m·s or rad·s).
    pub i_max: f64,
    /// Derivative filter time constant, s.
    pub tf: f64,
}

impl PidConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_nonnegative("kp", self.kp, "")?;
        check_nonnegative("ki", self.ki, "")?;
        check_nonnegative("kd", self.kd, "")?;
        if !(self.u_min.is_finite() && self.u_min < 0.0) {
            return Err(ConfigError::new(
                "u_min",
                self.u_min,
                "must be a finite number < 0",
            ));
        }
        check_positive("u_max", self.u_max, "")?;
        check_positive("i_max", self.i_max, "")?;
        check_nonnegative("tf", self.tf, "s")?;
        Ok(())
    }
}

/// The PID's memory: integrator, filtered derivative, previous error.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PidState {
    /// I_k = Σ Ts e (clamped), m·s or rad·s.
    pub integral: f64,
    /// D_k, the filtered error derivative, m/s or rad/s.
    pub derivative: f64,
    /// e_{k−1}.
    pub prev_error: f64,
    /// False before the first update (no start kick).
    pub started: bool,
}

/// What one update computed, before the gains are applied.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PidTerms {
    pub error: f64,
    pub integral: f64,
    pub derivative: f64,
}

impl PidState {
    /// Advances integrator and derivative filter with the input's error at its period.
    ///
    /// `blocked` is the saturation direction reported by the previous update; the whole
    /// increment Ts·e is dropped when sign(e) equals it. `frozen` drops it unconditionally.
    /// A `wrapped` input differences its errors modulo 2π (yaw).
    ///
    /// Always inlined: every PID-form law calls it, and as a call it costs about 20 more
    /// instructions per channel update.
    #[inline(always)]
    pub fn advance(&mut self, input: &ChannelInput, cfg: &PidConfig) -> PidTerms {
        let ChannelInput {
            error: e,
            wrapped,
            period: ts,
            blocked,
            frozen,
        } = *input;
        let (tf, i_max) = (cfg.tf, cfg.i_max);
        if !self.started {
            self.started = true;
            self.prev_error = e;
            self.derivative = 0.0;
            self.integral = if frozen {
                0.0
            } else {
                (ts * e).clamp(-i_max, i_max)
            };
        } else {
            let diff = if wrapped {
                wrap(e - self.prev_error)
            } else {
                e - self.prev_error
            };
            self.derivative = (tf * self.derivative + diff) / (tf + ts);
            let sign = if e > 0.0 {
                1
            } else if e < 0.0 {
                -1
            } else {
                0
            };
            if !(frozen || blocked != 0 && sign == blocked) {
                self.integral = (self.integral + ts * e).clamp(-i_max, i_max);
            }
            self.prev_error = e;
        }
        PidTerms {
            error: e,
            integral: self.integral,
            derivative: self.derivative,
        }
    }
}

impl PidTerms {
    /// u = clamp(Kp e + Ki I + Kd D, u_min, u_max) with the given gains (Eq. 5).
    #[inline]
    pub fn output(&self, kp: f64, ki: f64, kd: f64, cfg: &PidConfig) -> ChannelOutput {
        let raw = kp * self.error + ki * self.integral + kd * self.derivative;
        let (u, dir) = clamp_dir(raw, cfg.u_min, cfg.u_max);
        ChannelOutput { u, dir, kp, ki, kd }
    }
}

/// The fixed-gain PID law (Eq. 5): gains, clamp, integrator bound and filter of `pid.<ch>`.
#[derive(Debug, Clone)]
pub struct PidLaw {
    cfg: PidConfig,
}

impl PidLaw {
    /// A law of a validated configuration.
    pub fn new(cfg: PidConfig) -> Self {
        Self { cfg }
    }
}

impl ChannelLaw for PidLaw {
    type Memory = PidState;

    #[inline]
    fn update(&self, memory: &mut PidState, input: &ChannelInput) -> ChannelOutput {
        let c = &self.cfg;
        memory.advance(input, c).output(c.kp, c.ki, c.kd, c)
    }
}

/// design §3 defaults for the fixed-gain PID of each channel.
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

#[cfg(test)]
mod tests {
    use super::*;

    fn input(error: f64, period: f64, blocked: i8, frozen: bool) -> ChannelInput {
        ChannelInput {
            error,
            wrapped: false,
            period,
            blocked,
            frozen,
        }
    }

    fn cfg(tf: f64, i_max: f64) -> PidConfig {
        PidConfig {
            kp: 1.0,
            ki: 1.0,
            kd: 1.0,
            u_min: -1.0,
            u_max: 1.0,
            i_max,
            tf,
        }
    }

    #[test]
    fn first_update_has_no_kick_and_starts_the_integral() {
        let mut s = PidState::default();
        let t = s.advance(&input(2.0, 0.01, 0, false), &cfg(0.05, 10.0));
        assert_eq!(t.derivative, 0.0);
        assert_eq!(t.integral, 0.02);
    }

    #[test]
    fn derivative_filter_matches_its_recursion_and_tends_to_the_slope() {
        // e = c t: the filtered derivative converges to c with time constant tf.
        let (ts, tf, c) = (0.002, 0.05, 3.0);
        let mut s = PidState::default();
        let mut d = 0.0;
        for k in 0..2000 {
            let t = s.advance(&input(c * ts * k as f64, ts, 0, false), &cfg(tf, 1e9));
            if k > 0 {
                d = (tf * d + c * ts) / (tf + ts);
            }
            assert!((t.derivative - d).abs() < 1e-12);
        }
        assert!((d - c).abs() < 1e-9);
    }

    #[test]
    fn anti_windup_drops_increments_towards_the_saturated_side_only() {
        let mut s = PidState::default();
        s.advance(&input(1.0, 0.1, 0, false), &cfg(0.0, 10.0));
        let before = s.integral;
        s.advance(&input(1.0, 0.1, 1, false), &cfg(0.0, 10.0));
        assert_eq!(s.integral, before, "blocked in the saturated direction");
        s.advance(&input(-1.0, 0.1, 1, false), &cfg(0.0, 10.0));
        assert!(
            (s.integral - (before - 0.1)).abs() < 1e-15,
            "unwinding allowed"
        );
        s.advance(&input(5.0, 0.1, 0, true), &cfg(0.0, 10.0));
        assert!((s.integral - (before - 0.1)).abs() < 1e-15, "frozen");
        for _ in 0..1000 {
            s.advance(&input(5.0, 0.1, 0, false), &cfg(0.0, 10.0));
        }
        assert_eq!(s.integral, 10.0, "clamped at i_max");
    }

    #[test]
    fn wrapped_errors_difference_modulo_two_pi() {
        // Yaw error from just below +π to just above −π is a small step, not a 2π jump.
        let c = cfg(0.0, 10.0);
        let mut s = PidState::default();
        let first = ChannelInput {
            wrapped: true,
            ..input(3.1, 0.1, 0, false)
        };
        s.advance(&first, &c);
        let t = s.advance(
            &ChannelInput {
                error: -3.1,
                ..first
            },
            &c,
        );
        let step = std::f64::consts::TAU - 6.2;
        assert!((t.derivative - step / 0.1).abs() < 1e-9, "{}", t.derivative);
        let mut plain = PidState::default();
        plain.advance(&input(3.1, 0.1, 0, false), &c);
        let t = plain.advance(&input(-3.1, 0.1, 0, false), &c);
        assert!((t.derivative + 62.0).abs() < 1e-9, "{}", t.derivative);
    }
}
