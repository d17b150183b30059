//! The one variable table per FMU: it generates modelDescription.xml, the GUID and the
//! value-reference dispatch, so none of them can drift from the others (design §10).
//!
//! A variable's value reference is its position in the table (0-based); its XML index is that
//! plus one. Model code resolves an [`Access`] to the live quantity.
//!
//! Files: this one (the table and its variables), [`value`] (types and values), [`units`] (the
//! unit table).

pub mod units;
pub mod value;

use sha2::{Digest, Sha256};

pub use units::{display_unit, unit, Unit, DEG_PER_RAD, UNITS};
pub use value::{format_real, ScalarValue, VarType};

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
    /// A setting of the FMI layer itself ([`fmi_settings`]): held in the instance's value
    /// vector and read by the instance; no model sees it.
    Instance,
}

/// The longest communication step one fmi2DoStep may take (design §10.1): simulated time, so
/// the work of a call is bounded and results never depend on the machine.
pub const MAX_STEP: &str = "fmu.max_step";

/// Its default, s.
pub const DEFAULT_MAX_STEP: f64 = 3600.0;

/// The variables of the FMI layer that end every model's table (design §10.1, §17).
pub fn fmi_settings() -> Vec<ScalarVariable> {
    let mut v = ScalarVariable::parameter(
        MAX_STEP,
        ScalarValue::Real(DEFAULT_MAX_STEP),
        Variability::Tunable,
    )
    .with_unit(Some("s"))
    .with_description(
        "Longest communicationStepSize one fmi2DoStep may take, in simulated time; a longer step is refused with fmi2Error. Raise it to take longer steps in one call (the work of a call grows with the step)",
    );
    v.access = Access::Instance;
    vec![v]
}

/// FMI 2.0 `dependenciesKind` (§2.2.8): how an unknown depends on one known.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DependencyKind {
    /// No particular structure (any function of the known).
    Dependent,
    /// Linear with a constant factor (here always the identity).
    Constant,
}

impl DependencyKind {
    pub fn xml_name(self) -> &'static str {
        match self {
            DependencyKind::Dependent => "dependent",
            DependencyKind::Constant => "constant",
        }
    }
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
    /// For an output or a state derivative: the knowns (inputs, continuous states; table
    /// positions, ascending) it depends on at a communication point or in Continuous-Time
    /// Mode, as ModelStructure declares them (FMI 2.0 §2.2.8). `None` declares nothing (an
    /// importer must assume every known).
    pub dependencies: Option<Vec<(usize, DependencyKind)>>,
    /// For an initial unknown: the knowns of Initialization Mode (parameters and inputs;
    /// table positions, ascending) its value there depends on, as InitialUnknowns declare
    /// them. `None` declares nothing (every known).
    pub initial_dependencies: Option<Vec<(usize, DependencyKind)>>,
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
            dependencies: None,
            initial_dependencies: None,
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
            dependencies: None,
            initial_dependencies: None,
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
            dependencies: None,
            initial_dependencies: None,
            access: Access::Model(id),
        }
    }

    pub fn with_unit(mut self, unit: Option<&'static str>) -> Self {
        self.unit = unit;
        self
    }

    /// Declares the knowns this output or derivative depends on (positions in any order).
    pub fn with_dependencies(mut self, mut deps: Vec<(usize, DependencyKind)>) -> Self {
        deps.sort_by_key(|d| d.0);
        self.dependencies = Some(deps);
        self
    }

    /// Declares the knowns this initial unknown depends on in Initialization Mode.
    pub fn with_initial_dependencies(mut self, mut deps: Vec<(usize, DependencyKind)>) -> Self {
        deps.sort_by_key(|d| d.0);
        self.initial_dependencies = Some(deps);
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
    /// Model Exchange provides fmi2GetDirectionalDerivative (exact partial derivatives of the
    /// state derivatives and outputs with respect to the states and inputs); Co-Simulation
    /// never does.
    pub directional_derivative: bool,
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
                directional_derivative: false,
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
