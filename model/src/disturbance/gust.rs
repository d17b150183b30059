//! The discrete 1 − cos gust (design §7, case `wind`).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::error::{check_nonnegative, check_range, ConfigError};

/// A 1 − cos gust: speed 0 → A over `rise` as A(1 − cos(π s/rise))/2 (s = t − start), held at
/// A for `hold`, back to 0 over `fall` as A(1 + cos(π s'/fall))/2, then 0. Continuous in value
/// and slope at every joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GustConfig {
    /// Whether the gust blows (default true; only in the wind cases).
    pub enabled: bool,
    /// Peak speed A, m/s (default 2, range [0, 50]).
    pub amplitude: f64,
    /// Direction the gust blows toward, world frame; normalised on use (default +y, non-zero).
    pub direction: [f64; 3],
    /// Onset time, s (default 20, ≥ 0).
    pub start: f64,
    /// Rise duration, s (default 1, ≥ 0; 0 = a step up).
    pub rise: f64,
    /// Hold duration at the peak, s (default 2, ≥ 0).
    pub hold: f64,
    /// Fall duration, s (default 1, ≥ 0; 0 = a step down).
    pub fall: f64,
}

impl Default for GustConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            amplitude: 2.0,
            direction: [0.0, 1.0, 0.0],
            start: 20.0,
            rise: 1.0,
            hold: 2.0,
            fall: 1.0,
        }
    }
}

impl GustConfig {
    /// Checks every field; the error names the field relative to the gust table.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_range("amplitude", self.amplitude, 0.0, 50.0, "m/s")?;
        let d = Vector3::from(self.direction);
        if !d.iter().all(|c| c.is_finite()) || d.norm() == 0.0 {
            return Err(ConfigError::new(
                "direction",
                format!("{:?}", self.direction),
                "must be a finite, non-zero 3-vector",
            ));
        }
        check_nonnegative("start", self.start, "s")?;
        check_nonnegative("rise", self.rise, "s")?;
        check_nonnegative("hold", self.hold, "s")?;
        check_nonnegative("fall", self.fall, "s")?;
        Ok(())
    }

    /// Gust speed at time `t`, m/s (0 when disabled).
    pub fn speed(&self, t: f64) -> f64 {
        if !self.enabled {
            return 0.0;
        }
        let a = self.amplitude;
        let s = t - self.start;
        let fall_start = self.rise + self.hold;
        if s < 0.0 {
            0.0
        } else if s < self.rise {
            0.5 * a * (1.0 - (std::f64::consts::PI * s / self.rise).cos())
        } else if s < fall_start {
            a
        } else if s < fall_start + self.fall {
            0.5 * a * (1.0 + (std::f64::consts::PI * (s - fall_start) / self.fall).cos())
        } else {
            0.0
        }
    }

    /// Unit direction of the gust (+y if the configured vector is unusable).
    pub fn unit_direction(&self) -> Vector3<f64> {
        let d = Vector3::from(self.direction);
        let n = d.norm();
        if n.is_finite() && n > 0.0 {
            d / n
        } else {
            Vector3::y()
        }
    }

    /// Gust velocity at time `t`, world frame, m/s.
    pub fn velocity(&self, t: f64) -> Vector3<f64> {
        self.speed(t) * self.unit_direction()
    }
}
