//! The parts of modelDescription.xml an importer needs.

use super::{FmiError, Interface};

/// FMI base type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
    Enumeration,
}

/// FMI causality.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

/// One ScalarVariable.
#[derive(Debug, Clone, PartialEq)]
pub struct ScalarVariable {
    pub name: String,
    pub value_reference: u32,
    pub ty: VarType,
    pub causality: Causality,
    /// `constant`, `fixed`, `tunable`, `discrete` or `continuous`.
    pub variability: String,
    /// `exact`, `approx`, `calculated` or empty.
    pub initial: String,
    /// The start attribute as written.
    pub start: Option<String>,
    pub unit: Option<String>,
    pub description: String,
    /// 1-based index of the state this is the derivative of.
    pub derivative: Option<usize>,
}

/// The DefaultExperiment element.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DefaultExperiment {
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    pub tolerance: Option<f64>,
    pub step_size: Option<f64>,
}

/// A parsed modelDescription.xml.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelDescription {
    pub fmi_version: String,
    pub model_name: String,
    pub guid: String,
    pub number_of_event_indicators: usize,
    pub me_identifier: Option<String>,
    pub cs_identifier: Option<String>,
    pub can_get_and_set_state: bool,
    pub can_serialize_state: bool,
    pub log_categories: Vec<String>,
    pub default_experiment: DefaultExperiment,
    pub variables: Vec<ScalarVariable>,
    /// 1-based indices of ModelStructure/Outputs.
    pub outputs: Vec<usize>,
    /// 1-based indices of ModelStructure/Derivatives (state order).
    pub derivatives: Vec<usize>,
    /// 1-based indices of ModelStructure/InitialUnknowns.
    pub initial_unknowns: Vec<usize>,
}

fn num<T: std::str::FromStr>(node: roxmltree::Node, attr: &str) -> Result<Option<T>, FmiError> {
    match node.attribute(attr) {
        None => Ok(None),
        Some(s) => s
            .trim()
            .parse()
            .map(Some)
            .map_err(|_| FmiError::Description(format!("{attr}=\"{s}\" is not a number"))),
    }
}

fn flag(node: Option<roxmltree::Node>, attr: &str) -> bool {
    node.and_then(|n| n.attribute(attr))
        .map(|v| v == "true")
        .unwrap_or(false)
}

fn unknowns(structure: Option<roxmltree::Node>, tag: &str) -> Result<Vec<usize>, FmiError> {
    let Some(s) = structure else {
        return Ok(Vec::new());
    };
    let Some(list) = s.children().find(|n| n.has_tag_name(tag)) else {
        return Ok(Vec::new());
    };
    list.children()
        .filter(|n| n.has_tag_name("Unknown"))
        .map(|n| {
            num::<usize>(n, "index")?
                .ok_or_else(|| FmiError::Description(format!("{tag}/Unknown without index")))
        })
        .collect()
}

impl ModelDescription {
    /// Parses the XML text.
    pub fn parse(xml: &str) -> Result<Self, FmiError> {
        let doc =
            roxmltree::Document::parse(xml).map_err(|e| FmiError::Description(e.to_string()))?;
        let root = doc.root_element();
        if !root.has_tag_name("fmiModelDescription") {
            return Err(FmiError::Description(
                "root element is not fmiModelDescription".into(),
            ));
        }
        let attr = |n: &str| root.attribute(n).unwrap_or("").to_string();
        let child = |tag: &str| root.children().find(|n| n.has_tag_name(tag));
        let me = child("ModelExchange");
        let cs = child("CoSimulation");
        let mut variables = Vec::new();
        if let Some(mv) = child("ModelVariables") {
            for sv in mv.children().filter(|n| n.has_tag_name("ScalarVariable")) {
                let name = sv
                    .attribute("name")
                    .ok_or_else(|| FmiError::Description("ScalarVariable without name".into()))?
                    .to_string();
                let value_reference = num::<u32>(sv, "valueReference")?
                    .ok_or_else(|| FmiError::Description(format!("{name}: no valueReference")))?;
                let tnode = sv
                    .children()
                    .find(|n| n.is_element())
                    .ok_or_else(|| FmiError::Description(format!("{name}: no type element")))?;
                let ty = match tnode.tag_name().name() {
                    "Real" => VarType::Real,
                    "Integer" => VarType::Integer,
                    "Boolean" => VarType::Boolean,
                    "String" => VarType::String,
                    "Enumeration" => VarType::Enumeration,
                    other => {
                        return Err(FmiError::Description(format!(
                            "{name}: unknown type {other}"
                        )))
                    }
                };
                let causality = match sv.attribute("causality").unwrap_or("local") {
                    "parameter" => Causality::Parameter,
                    "calculatedParameter" => Causality::CalculatedParameter,
                    "input" => Causality::Input,
                    "output" => Causality::Output,
                    "local" => Causality::Local,
                    "independent" => Causality::Independent,
                    other => {
                        return Err(FmiError::Description(format!("{name}: causality {other}")))
                    }
                };
                variables.push(ScalarVariable {
                    value_reference,
                    ty,
                    causality,
                    variability: sv
                        .attribute("variability")
                        .unwrap_or("continuous")
                        .to_string(),
                    initial: sv.attribute("initial").unwrap_or("").to_string(),
                    start: tnode.attribute("start").map(str::to_string),
                    unit: tnode.attribute("unit").map(str::to_string),
                    description: sv.attribute("description").unwrap_or("").to_string(),
                    derivative: num::<usize>(tnode, "derivative")?,
                    name,
                });
            }
        }
        let de = child("DefaultExperiment");
        let default_experiment = match de {
            Some(n) => DefaultExperiment {
                start_time: num(n, "startTime")?,
                stop_time: num(n, "stopTime")?,
                tolerance: num(n, "tolerance")?,
                step_size: num(n, "stepSize")?,
            },
            None => DefaultExperiment::default(),
        };
        let log_categories = child("LogCategories")
            .map(|lc| {
                lc.children()
                    .filter(|n| n.has_tag_name("Category"))
                    .filter_map(|n| n.attribute("name").map(str::to_string))
                    .collect()
            })
            .unwrap_or_default();
        let structure = child("ModelStructure");
        let iface = me.or(cs);
        Ok(ModelDescription {
            fmi_version: attr("fmiVersion"),
            model_name: attr("modelName"),
            guid: attr("guid"),
            number_of_event_indicators: num(root, "numberOfEventIndicators")?.unwrap_or(0),
            me_identifier: me
                .and_then(|n| n.attribute("modelIdentifier"))
                .map(str::to_string),
            cs_identifier: cs
                .and_then(|n| n.attribute("modelIdentifier"))
                .map(str::to_string),
            can_get_and_set_state: flag(iface, "canGetAndSetFMUstate"),
            can_serialize_state: flag(iface, "canSerializeFMUstate"),
            log_categories,
            default_experiment,
            variables,
            outputs: unknowns(structure, "Outputs")?,
            derivatives: unknowns(structure, "Derivatives")?,
            initial_unknowns: unknowns(structure, "InitialUnknowns")?,
        })
    }

    /// modelIdentifier of an interface.
    pub fn model_identifier(&self, i: Interface) -> Option<&str> {
        match i {
            Interface::ModelExchange => self.me_identifier.as_deref(),
            Interface::CoSimulation => self.cs_identifier.as_deref(),
        }
    }

    /// A variable by name.
    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// Output variables in ModelStructure order.
    pub fn output_variables(&self) -> Vec<&ScalarVariable> {
        self.outputs
            .iter()
            .filter_map(|&i| self.variables.get(i.wrapping_sub(1)))
            .collect()
    }

    /// Continuous states (the variables the Derivatives point at), in state order.
    pub fn states(&self) -> Vec<&ScalarVariable> {
        self.derivatives
            .iter()
            .filter_map(|&i| self.variables.get(i.wrapping_sub(1)))
            .filter_map(|d| {
                d.derivative
                    .and_then(|s| self.variables.get(s.wrapping_sub(1)))
            })
            .collect()
    }
}
