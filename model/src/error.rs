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
