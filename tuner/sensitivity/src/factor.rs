//! The uncertain inputs of a study.

use quadform_model::ConfigError;
use serde::{Deserialize, Serialize};

/// An uncertain input with its range; designs are drawn in the unit cube and mapped linearly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Factor {
    /// Name, unique within a job (used in reports).
    pub name: String,
    /// Lower end of the range, in the factor's own unit.
    pub lo: f64,
    /// Upper end of the range (> lo).
    pub hi: f64,
}

impl Factor {
    /// The factor value at unit-cube coordinate `u` ∈ [0, 1]: lo + u (hi − lo).
    pub fn value(&self, u: f64) -> f64 {
        self.lo + u * (self.hi - self.lo)
    }

    /// Checks name and range; `field` is the factor's key, e.g. `factors[2]`.
    pub fn check(&self, field: &str) -> Result<(), ConfigError> {
        if self.name.trim().is_empty() {
            return Err(ConfigError::new(
                format!("{field}.name"),
                "\"\"",
                "must be a non-empty name",
            ));
        }
        if !self.lo.is_finite() {
            return Err(ConfigError::new(
                format!("{field}.lo"),
                self.lo,
                format!("must be a finite number below hi = {}", self.hi),
            ));
        }
        if !(self.hi.is_finite() && self.hi > self.lo) {
            return Err(ConfigError::new(
                format!("{field}.hi"),
                self.hi,
                format!("must be a finite number above lo = {}", self.lo),
            ));
        }
        Ok(())
    }
}
