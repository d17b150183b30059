//! The one variable table per FMU: it generates modelDescription.xml, the GUID and the
//! value-reference dispatch, so none of them can drift from the others (SPEC §10).
//!
//! A variable's value reference is its position in the table (0-based); its XML index is that
//! plus one. Model code resolves an [`Access`] to the live quantity.

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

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

/// FMI 2.0 causality.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

impl Causality {
    pub fn xml_name(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Independent => "independent",
        }
    }
}

/// FMI 2.0 variability.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

impl Variability {
    pub fn xml_name(self) -> &'static str {
        match self {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

/// FMI 2.0 `initial` attribute.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

impl Initial {
    pub fn xml_name(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Approx => "approx",
            Initial::Calculated => "calculated",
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

/// How the FMU reaches a variable's value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Access {
    /// A parameter held in the instance's value vector; applied to the model at initialisation
    /// (and at once for tunables).
    Parameter,
    /// An input held in the instance's value vector and read by the model every step; the
    /// number identifies it to the model.
    Input(u32),
    /// Computed by the model; the number identifies the quantity to the model.
    Model(u32),
}

/// A unit with its SI base-unit exponents (kg, m, s, rad).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Unit {
    /// Unit name as it appears in the XML, e.g. `m/s2`.
    pub name: &'static str,
    /// Exponents of kg, m, s, rad.
    pub exponents: [i8; 4],
    /// The declared type (SimpleType) name and quantity using this unit.
    pub type_name: &'static str,
    pub quantity: &'static str,
}

/// Every unit the FMUs use.
pub const UNITS: &[Unit] = &[
    Unit {
        name: "m",
        exponents: [0, 1, 0, 0],
        type_name: "Length",
        quantity: "Length",
    },
    Unit {
        name: "s",
        exponents: [0, 0, 1, 0],
        type_name: "Time",
        quantity: "Time",
    },
    Unit {
        name: "rad",
        exponents: [0, 0, 0, 1],
        type_name: "Angle",
        quantity: "Angle",
    },
    // Degrees: rendered with factor π/180 (see model_description).
    Unit {
        name: "deg",
        exponents: [0, 0, 0, 1],
        type_name: "AngleDegrees",
        quantity: "Angle",
    },
    Unit {
        name: "m/s",
        exponents: [0, 1, -1, 0],
        type_name: "Velocity",
        quantity: "Velocity",
    },
    Unit {
        name: "m/s2",
        exponents: [0, 1, -2, 0],
        type_name: "Acceleration",
        quantity: "Acceleration",
    },
    Unit {
        name: "rad/s",
        exponents: [0, 0, -1, 1],
        type_name: "AngularVelocity",
        quantity: "AngularVelocity",
    },
    Unit {
        name: "rad/s2",
        exponents: [0, 0, -2, 1],
        type_name: "AngularAcceleration",
        quantity: "AngularAcceleration",
    },
    Unit {
        name: "kg",
        exponents: [1, 0, 0, 0],
        type_name: "Mass",
        quantity: "Mass",
    },
    Unit {
        name: "N",
        exponents: [1, 1, -2, 0],
        type_name: "Force",
        quantity: "Force",
    },
    Unit {
        name: "N.m",
        exponents: [1, 2, -2, 0],
        type_name: "Torque",
        quantity: "Torque",
    },
    Unit {
        name: "kg.m2",
        exponents: [1, 2, 0, 0],
        type_name: "Inertia",
        quantity: "MomentOfInertia",
    },
    Unit {
        name: "N.s2",
        exponents: [1, 1, 0, 0],
        type_name: "ThrustCoefficient",
        quantity: "ThrustCoefficient",
    },
    Unit {
        name: "N.m.s2",
        exponents: [1, 2, 0, 0],
        type_name: "DragTorqueCoefficient",
        quantity: "DragTorqueCoefficient",
    },
    Unit {
        name: "kg/s",
        exponents: [1, 0, -1, 0],
        type_name: "LinearDamping",
        quantity: "LinearDamping",
    },
    Unit {
        name: "N.m.s/rad",
        exponents: [1, 2, -1, -1],
        type_name: "RotationalDamping",
        quantity: "RotationalDamping",
    },
    Unit {
        name: "m.s",
        exponents: [0, 1, 1, 0],
        type_name: "LengthTimeIntegral",
        quantity: "LengthTimeIntegral",
    },
    Unit {
        name: "rad.s",
        exponents: [0, 0, 1, 1],
        type_name: "AngleTimeIntegral",
        quantity: "AngleTimeIntegral",
    },
    Unit {
        name: "m2",
        exponents: [0, 2, 0, 0],
        type_name: "SquaredLength",
        quantity: "SquaredLength",
    },
    Unit {
        name: "Hz",
        exponents: [0, 0, -1, 0],
        type_name: "Frequency",
        quantity: "Frequency",
    },
    Unit {
        name: "1/s",
        exponents: [0, 0, -1, 0],
        type_name: "PerSecond",
        quantity: "DerivativeGain",
    },
    Unit {
        name: "1/s2",
        exponents: [0, 0, -2, 0],
        type_name: "PerSecondSquared",
        quantity: "ProportionalGain",
    },
    Unit {
        name: "1/s3",
        exponents: [0, 0, -3, 0],
        type_name: "PerSecondCubed",
        quantity: "IntegralGain",
    },
];

/// Looks a unit up by name.
pub fn unit(name: &str) -> Option<&'static Unit> {
    UNITS.iter().find(|u| u.name == name)
}

/// One scalar variable.
#[derive(Debug, Clone)]
pub struct ScalarVariable {
    /// Structured name, e.g. `uav1.x` or `fuzzy.x.kp_min`.
    pub name: String,
    pub ty: VarType,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    /// Start value (required for parameters and inputs; none for calculated ones).
    pub start: Option<ScalarValue>,
    /// Unit name (one of [`UNITS`]); reals only.
    pub unit: Option<&'static str>,
    pub description: String,
    /// For a state derivative: the table position of its state.
    pub derivative_of: Option<usize>,
    pub access: Access,
}

impl ScalarVariable {
    /// A parameter (initial = exact).
    pub fn parameter(
        name: impl Into<String>,
        start: ScalarValue,
        variability: Variability,
    ) -> Self {
        Self {
            name: name.into(),
            ty: start.var_type(),
            causality: Causality::Parameter,
            variability,
            initial: Some(Initial::Exact),
            start: Some(start),
            unit: None,
            description: String::new(),
            derivative_of: None,
            access: Access::Parameter,
        }
    }

    /// A continuous real input.
    pub fn input(name: impl Into<String>, start: f64, id: u32) -> Self {
        Self {
            name: name.into(),
            ty: VarType::Real,
            causality: Causality::Input,
            variability: Variability::Continuous,
            initial: None,
            start: Some(ScalarValue::Real(start)),
            unit: None,
            description: String::new(),
            derivative_of: None,
            access: Access::Input(id),
        }
    }

    /// A calculated output of type `ty`.
    pub fn output(name: impl Into<String>, ty: VarType, variability: Variability, id: u32) -> Self {
        Self {
            name: name.into(),
            ty,
            causality: Causality::Output,
            variability,
            initial: Some(Initial::Calculated),
            start: None,
            unit: None,
            description: String::new(),
            derivative_of: None,
            access: Access::Model(id),
        }
    }

    pub fn with_unit(mut self, unit: Option<&'static str>) -> Self {
        self.unit = unit;
        self
    }

    pub fn with_description(mut self, d: impl Into<String>) -> Self {
        self.description = d.into();
        self
    }

    /// True when the importer may give this variable a value before initialisation.
    pub fn settable_before_init(&self) -> bool {
        self.variability != Variability::Constant
            && (self.causality == Causality::Input
                || matches!(self.initial, Some(Initial::Exact | Initial::Approx)))
    }
}

/// Fixed FMU-level facts that go into the XML.
#[derive(Debug, Clone)]
pub struct ModelInfo {
    /// modelName and modelIdentifier.
    pub name: &'static str,
    pub description: String,
    /// Offer Model Exchange as well as Co-Simulation.
    pub model_exchange: bool,
    pub number_of_event_indicators: usize,
    pub default_start: f64,
    pub default_stop: f64,
    pub default_step: f64,
    /// Relative tolerance for variable-step ME solvers, if any.
    pub default_tolerance: Option<f64>,
}

/// An FMU's variable table.
#[derive(Debug, Clone)]
pub struct VariableTable {
    pub info: ModelInfo,
    pub vars: Vec<ScalarVariable>,
}

impl VariableTable {
    /// Variables whose state derivatives are in the table, in Derivatives order: (state position,
    /// derivative position).
    pub fn states(&self) -> Vec<(usize, usize)> {
        self.vars
            .iter()
            .enumerate()
            .filter_map(|(i, v)| v.derivative_of.map(|s| (s, i)))
            .collect()
    }

    /// Position of a variable by name.
    pub fn position(&self, name: &str) -> Option<usize> {
        self.vars.iter().position(|v| v.name == name)
    }

    /// Checks the table's invariants: unique names, starts where FMI requires them and matching
    /// the type, units known.
    pub fn check(&self) -> Result<(), String> {
        let mut names = std::collections::HashSet::new();
        for v in &self.vars {
            if !names.insert(v.name.as_str()) {
                return Err(format!("duplicate variable name {}", v.name));
            }
            let needs_start = matches!(v.causality, Causality::Parameter | Causality::Input)
                || matches!(v.initial, Some(Initial::Exact | Initial::Approx));
            match (&v.start, needs_start) {
                (None, true) => return Err(format!("{} needs a start value", v.name)),
                (Some(_), false) => return Err(format!("{} must not have a start value", v.name)),
                (Some(s), true) if s.var_type() != v.ty => {
                    return Err(format!(
                        "{}: start value type differs from variable type",
                        v.name
                    ))
                }
                _ => {}
            }
            if let Some(u) = v.unit {
                if unit(u).is_none() || v.ty != VarType::Real {
                    return Err(format!("{}: unit {u} unknown or on a non-real", v.name));
                }
            }
        }
        Ok(())
    }

    /// The GUID: SHA-256 over the model name, the crate version and, for every variable, its
    /// name, value reference, type, causality and variability (never start values), shown as
    /// a braced 8-4-4-4-12 hex string.
    pub fn guid(&self) -> String {
        let mut h = Sha256::new();
        h.update(b"quadform-fmu\0");
        h.update(env!("CARGO_PKG_VERSION").as_bytes());
        h.update(b"\0");
        h.update(self.info.name.as_bytes());
        h.update(b"\0");
        h.update(if self.info.model_exchange {
            b"ME+CS\0"
        } else {
            b"CS\0\0\0\0"
        });
        for (vr, v) in self.vars.iter().enumerate() {
            h.update(v.name.as_bytes());
            h.update(b"\0");
            h.update((vr as u32).to_le_bytes());
            h.update(v.ty.xml_name().as_bytes());
            h.update(v.causality.xml_name().as_bytes());
            h.update(v.variability.xml_name().as_bytes());
            h.update(b"\0");
        }
        let d = h.finalize();
        let hex: String = d[..16].iter().map(|b| format!("{b:02x}")).collect();
        format!(
            "{{{}-{}-{}-{}-{}}}",
            &hex[0..8],
            &hex[8..12],
            &hex[12..16],
            &hex[16..20],
            &hex[20..32]
        )
    }

    /// Start values of the settable variables as a vector parallel to `vars` (outputs get a
    /// placeholder of their type that is never read).
    pub fn start_values(&self) -> Vec<ScalarValue> {
        self.vars
            .iter()
            .map(|v| match &v.start {
                Some(s) => s.clone(),
                None => match v.ty {
                    VarType::Real => ScalarValue::Real(0.0),
                    VarType::Integer => ScalarValue::Integer(0),
                    VarType::Boolean => ScalarValue::Boolean(false),
                    VarType::String => ScalarValue::String(String::new()),
                },
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny(name: &str, start: f64) -> VariableTable {
        VariableTable {
            info: ModelInfo {
                name: "T",
                description: String::new(),
                model_exchange: false,
                number_of_event_indicators: 0,
                default_start: 0.0,
                default_stop: 1.0,
                default_step: 0.1,
                default_tolerance: None,
            },
            vars: vec![
                ScalarVariable::parameter(name, ScalarValue::Real(start), Variability::Fixed),
                ScalarVariable::output("y", VarType::Real, Variability::Continuous, 0),
            ],
        }
    }

    #[test]
    fn guid_ignores_start_values_but_not_structure() {
        assert_eq!(tiny("a", 1.0).guid(), tiny("a", 2.0).guid());
        assert_ne!(tiny("a", 1.0).guid(), tiny("b", 1.0).guid());
        let g = tiny("a", 1.0).guid();
        assert_eq!(g.len(), 38);
        assert!(g.starts_with('{') && g.ends_with('}'));
    }

    #[test]
    fn check_rejects_missing_start() {
        let mut t = tiny("a", 1.0);
        t.vars[0].start = None;
        assert!(t.check().is_err());
        assert!(tiny("a", 1.0).check().is_ok());
    }
}
