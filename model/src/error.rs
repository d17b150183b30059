//! Configuration errors: every one names the field, the offending value and what is allowed.

use thiserror::Error;

/// A rejected configuration value.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{field} = {value}: {allowed}")]
pub struct ConfigError {
    /// Dotted configuration key, e.g. `fuzzy.x.kp_min`.
    pub field: String,
    /// The offending value, as text.
    pub value: String,
    /// What is allowed, e.g. `must be in [100, 1000] rad/s`.
    pub allowed: String,
}

impl ConfigError {
    pub fn new(field: impl Into<String>, value: impl ToString, allowed: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }

    /// The same error with `prefix.` put before the field name.
    pub fn within(mut self, prefix: &str) -> Self {
        if !prefix.is_empty() {
            self.field = format!("{prefix}.{}", self.field);
        }
        self
    }
}

/// Checks that `value` is finite and in `[lo, hi]`.
pub fn check_range(
    field: &str,
    value: f64,
    lo: f64,
    hi: f64,
    unit: &str,
) -> Result<(), ConfigError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        let unit = if unit.is_empty() {
            String::new()
        } else {
            format!(" {unit}")
        };
        Err(ConfigError::new(
            field,
            value,
            format!("must be in [{lo}, {hi}]{unit}"),
        ))
    }
}

/// The allowed range of an angle setting, given in degrees (its display unit) and checked in
/// rad, the setting's unit: the ends are converted once with `to_radians`, as a value given in
/// degrees is, so a degree value inside the range is never refused once converted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AngleRange {
    pub lo_deg: f64,
    pub hi_deg: f64,
}

impl AngleRange {
    /// The ends in rad.
    pub fn rad(&self) -> (f64, f64) {
        (self.lo_deg.to_radians(), self.hi_deg.to_radians())
    }

    /// Checks an angle in rad; the error gives the range in rad and in degrees.
    pub fn check(&self, field: &str, rad: f64) -> Result<(), ConfigError> {
        let (lo, hi) = self.rad();
        if rad.is_finite() && rad >= lo && rad <= hi {
            Ok(())
        } else {
            Err(ConfigError::new(
                field,
                rad,
                format!(
                    "must be in [{lo}, {hi}] rad ({} to {} deg)",
                    self.lo_deg, self.hi_deg
                ),
            ))
        }
    }

    /// Checks an angle given in degrees (under a degree-named key); the error is in degrees.
    pub fn check_deg(&self, field: &str, deg: f64) -> Result<(), ConfigError> {
        check_range(field, deg, self.lo_deg, self.hi_deg, "deg")
    }
}

/// Checks that `value` is finite and strictly positive.
pub fn check_positive(field: &str, value: f64, unit: &str) -> Result<(), ConfigError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        let unit = if unit.is_empty() {
            String::new()
        } else {
            format!(" {unit}")
        };
        Err(ConfigError::new(
            field,
            value,
            format!("must be a finite number > 0{unit}"),
        ))
    }
}

/// Checks that `value` is finite and not negative.
pub fn check_nonnegative(field: &str, value: f64, unit: &str) -> Result<(), ConfigError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        let unit = if unit.is_empty() {
            String::new()
        } else {
            format!(" {unit}")
        };
        Err(ConfigError::new(
            field,
            value,
            format!("must be a finite number >= 0{unit}"),
        ))
    }
}
