//! A variable's type and value, and their text and TOML forms.

use serde::{Deserialize, Serialize};

/// FMI base type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
}

impl VarType {
    pub fn xml_name(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
        }
    }
}

/// A variable's value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ScalarValue {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

impl ScalarValue {
    pub fn var_type(&self) -> VarType {
        match self {
            ScalarValue::Real(_) => VarType::Real,
            ScalarValue::Integer(_) => VarType::Integer,
            ScalarValue::Boolean(_) => VarType::Boolean,
            ScalarValue::String(_) => VarType::String,
        }
    }

    /// The text form used in XML `start` attributes and for `Scenario::set`: reals in shortest
    /// round-trip form.
    pub fn to_text(&self) -> String {
        match self {
            ScalarValue::Real(v) => format_real(*v),
            ScalarValue::Integer(v) => v.to_string(),
            ScalarValue::Boolean(v) => v.to_string(),
            ScalarValue::String(s) => s.clone(),
        }
    }

    pub fn as_real(&self) -> Option<f64> {
        match self {
            ScalarValue::Real(v) => Some(*v),
            _ => None,
        }
    }

    pub fn as_bool(&self) -> Option<bool> {
        match self {
            ScalarValue::Boolean(v) => Some(*v),
            _ => None,
        }
    }

    pub fn as_str(&self) -> Option<&str> {
        match self {
            ScalarValue::String(v) => Some(v),
            _ => None,
        }
    }

    /// Converts a TOML value to this type (`Real` also accepts integers).
    pub fn from_toml(ty: VarType, v: &toml::Value) -> Option<ScalarValue> {
        match (ty, v) {
            (VarType::Real, toml::Value::Float(f)) => Some(ScalarValue::Real(*f)),
            (VarType::Real, toml::Value::Integer(i)) => Some(ScalarValue::Real(*i as f64)),
            (VarType::Integer, toml::Value::Integer(i)) => {
                i32::try_from(*i).ok().map(ScalarValue::Integer)
            }
            (VarType::Boolean, toml::Value::Boolean(b)) => Some(ScalarValue::Boolean(*b)),
            (VarType::String, toml::Value::String(s)) => Some(ScalarValue::String(s.clone())),
            _ => None,
        }
    }

    /// The TOML form of this value.
    pub fn to_toml(&self) -> toml::Value {
        match self {
            ScalarValue::Real(v) => toml::Value::Float(*v),
            ScalarValue::Integer(v) => toml::Value::Integer(i64::from(*v)),
            ScalarValue::Boolean(v) => toml::Value::Boolean(*v),
            ScalarValue::String(v) => toml::Value::String(v.clone()),
        }
    }
}

/// Shortest round-trip text of a real (`1.0`, `0.468`, `1e-6`), as XML and TOML accept.
pub fn format_real(v: f64) -> String {
    format!("{v:?}")
}
