//! Old key names that still read (design §16.2). A key renamed when its value moved to rad
//! keeps its old, degree-named spelling as an alias wherever a scenario is read by key: TOML
//! files and tables ([`crate::Scenario::from_table_over`]), `--set`
//! ([`crate::Scenario::set_value`], [`crate::Scenario::with_settings`]) and
//! [`crate::Scenario::get`]. A value given under an alias is checked against the range in
//! degrees and converted once with `to_radians` (the conversion the model used to do itself,
//! so the stored f64 is the one it used before). A scenario is always written under the key.

use toml::{Table, Value};

use crate::control::config::MAX_TILT_RANGE;
use crate::disturbance::DIRECTION_FROM_RANGE;
use crate::error::{AngleRange, ConfigError};
use crate::keypath;

/// A degree-valued old name of a rad-valued key.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DegAlias {
    /// The old key, in degrees, e.g. `ctrl.max_tilt_deg`.
    pub name: &'static str,
    /// The key it stands for, in rad, e.g. `ctrl.max_tilt`.
    pub key: &'static str,
    /// The key's allowed range.
    pub range: AngleRange,
}

/// Every alias.
pub const ALIASES: &[DegAlias] = &[
    DegAlias {
        name: "ctrl.max_tilt_deg",
        key: "ctrl.max_tilt",
        range: MAX_TILT_RANGE,
    },
    DegAlias {
        name: "disturbance.wind.direction_from_deg",
        key: "disturbance.wind.direction_from",
        range: DIRECTION_FROM_RANGE,
    },
];

/// The alias spelled `name`, if it is one.
pub fn alias(name: &str) -> Option<&'static DegAlias> {
    ALIASES.iter().find(|a| a.name == name)
}

/// The alias of key `key`, if it has one.
pub fn alias_of(key: &str) -> Option<&'static DegAlias> {
    ALIASES.iter().find(|a| a.key == key)
}

impl DegAlias {
    /// The key's value (rad) of a value given under the alias (degrees). Errors name the alias,
    /// the value and the range in degrees.
    pub fn to_key(&self, v: &Value) -> Result<Value, ConfigError> {
        let deg = match v {
            Value::Float(x) => *x,
            Value::Integer(i) => *i as f64,
            other => {
                return Err(ConfigError::new(
                    self.name,
                    other,
                    format!(
                        "must be a number of degrees in [{}, {}]",
                        self.range.lo_deg, self.range.hi_deg
                    ),
                ))
            }
        };
        self.range.check_deg(self.name, deg)?;
        Ok(Value::Float(deg.to_radians()))
    }

    /// The alias's value (degrees) of the key's value (rad).
    pub fn from_key(&self, v: &Value) -> Option<Value> {
        v.as_float().map(|rad| Value::Float(rad.to_degrees()))
    }

    /// The error of the alias and its key given together.
    fn both(&self, v: &Value) -> ConfigError {
        ConfigError::new(
            self.name,
            v,
            format!(
                "is given together with {}, the same setting in rad; give only one",
                self.key
            ),
        )
    }
}

/// Rewrites every alias in a (partial) scenario table to its key, converting the value.
/// Errors: an alias and its key both present; a value that is not a number or out of range.
pub fn resolve(table: &mut Table) -> Result<(), ConfigError> {
    for a in ALIASES {
        let Some(v) = keypath::remove(table, a.name) else {
            continue;
        };
        if keypath::get(table, a.key).is_some() {
            return Err(a.both(&v));
        }
        let converted = a.to_key(&v)?;
        // The alias's table held it, so the key's table exists: the write cannot fail.
        keypath::set_with(table, a.key, converted, |_, v| Ok(v), |_| a.both(&v))?;
    }
    Ok(())
}

/// The settings with every alias rewritten to its key, converting the value. Errors: an alias
/// and its key both given; a value that is not a number or out of range.
pub fn resolve_settings(settings: &[(String, Value)]) -> Result<Vec<(String, Value)>, ConfigError> {
    let mut out = Vec::with_capacity(settings.len());
    for (key, value) in settings {
        match alias(key) {
            Some(a) => {
                if settings.iter().any(|(k, _)| k == a.key) {
                    return Err(a.both(value));
                }
                out.push((a.key.to_string(), a.to_key(value)?));
            }
            None => out.push((key.clone(), value.clone())),
        }
    }
    Ok(out)
}
