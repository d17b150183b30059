//! The discrete PID of SPEC §3 and §15: filtered derivative of the error, clamped integrator
//! with saturation-aware anti-windup, output clamp, no start kick.

use serde::{Deserialize, Serialize};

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

/// Which limit a channel hit at its last update: the direction in which its integrator may
/// not grow. `+1` (upper limit: a positive error would push further), `−1`, or `0`.
pub type SaturationDir = i8;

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
    /// Advances integrator and derivative filter with error `e` at period `ts`.
    ///
    /// `blocked` is the saturation direction reported by the previous update; the whole
    /// increment Ts·e is dropped when sign(e) equals it. `frozen` drops it unconditionally.
    /// `de` is e_k − e_{k−1} computed by the caller when it needs wrapping (yaw); `None` uses
    /// the plain difference.
    #[inline]
    pub fn advance(
        &mut self,
        e: f64,
        de: Option<f64>,
        ts: f64,
        cfg: &PidConfig,
        blocked: SaturationDir,
        frozen: bool,
    ) -> PidTerms {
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
            let diff = de.unwrap_or(e - self.prev_error);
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

#[cfg(test)]
mod tests {
    use super::*;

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
        let t = s.advance(2.0, None, 0.01, &cfg(0.05, 10.0), 0, false);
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
            let t = s.advance(c * ts * k as f64, None, ts, &cfg(tf, 1e9), 0, false);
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
        s.advance(1.0, None, 0.1, &cfg(0.0, 10.0), 0, false);
        let before = s.integral;
        s.advance(1.0, None, 0.1, &cfg(0.0, 10.0), 1, false);
        assert_eq!(s.integral, before, "blocked in the saturated direction");
        s.advance(-1.0, None, 0.1, &cfg(0.0, 10.0), 1, false);
        assert!(
            (s.integral - (before - 0.1)).abs() < 1e-15,
            "unwinding allowed"
        );
        s.advance(5.0, None, 0.1, &cfg(0.0, 10.0), 0, true);
        assert!((s.integral - (before - 0.1)).abs() < 1e-15, "frozen");
        for _ in 0..1000 {
            s.advance(5.0, None, 0.1, &cfg(0.0, 10.0), 0, false);
        }
        assert_eq!(s.integral, 10.0, "clamped at i_max");
    }

    #[test]
    fn clamps_are_strict() {
        assert_eq!(clamp_dir(1.0, -1.0, 1.0), (1.0, 0));
        assert_eq!(clamp_dir(1.0 + 1e-15, -1.0, 1.0), (1.0, 1));
        assert_eq!(clamp_dir(-3.0, -1.0, 1.0), (-1.0, -1));
    }
}
