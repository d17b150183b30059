//! Renders modelDescription.xml from a [`VariableTable`].

use std::fmt::Write;

use crate::logging::LOG_CATEGORIES;
use crate::variables::{
    display_unit, format_real, unit, Causality, DependencyKind, Initial, ScalarValue, VarType,
    VariableTable, UNITS,
};

/// ` dependencies="…" dependenciesKind="…"` of an unknown (1-based indices), or nothing when
/// the variable declares none.
fn dependencies(deps: &Option<Vec<(usize, DependencyKind)>>) -> String {
    let Some(deps) = deps else {
        return String::new();
    };
    let indices: Vec<String> = deps.iter().map(|(i, _)| (i + 1).to_string()).collect();
    let kinds: Vec<&str> = deps.iter().map(|(_, k)| k.xml_name()).collect();
    format!(
        r#" dependencies="{}" dependenciesKind="{}""#,
        indices.join(" "),
        kinds.join(" ")
    )
}

/// XML attribute escaping.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\n' => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            '\t' => out.push_str("&#9;"),
            c => out.push(c),
        }
    }
    out
}

fn start_text(v: &ScalarValue) -> String {
    match v {
        ScalarValue::Real(x) => format_real(*x),
        other => other.to_text(),
    }
}

/// The complete modelDescription.xml of `table`.
pub fn render(table: &VariableTable) -> String {
    let info = &table.info;
    let guid = table.guid();
    let version = env!("CARGO_PKG_VERSION");
    let mut x = String::with_capacity(64 * 1024);
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{}" guid="{}" description="{}" version="{version}" generationTool="quadform-fmu {version}" copyright="quadform developers" license="MIT OR Apache-2.0" variableNamingConvention="structured" numberOfEventIndicators="{}">"#,
        info.name,
        guid,
        escape(&info.description),
        info.number_of_event_indicators
    );
    let common = r#"canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" canBeInstantiatedOnlyOncePerProcess="false" needsExecutionTool="false""#;
    if info.model_exchange {
        // fmi2GetDirectionalDerivative: exact, for Model Exchange only (design §10.1).
        let _ = writeln!(
            x,
            r#"  <ModelExchange modelIdentifier="{}" completedIntegratorStepNotNeeded="true" {common} providesDirectionalDerivative="{}"/>"#,
            info.name, info.directional_derivative
        );
    }
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{}" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" {common} providesDirectionalDerivative="false"/>"#,
        info.name
    );

    // Units and types actually used.
    let used: Vec<&str> = UNITS
        .iter()
        .map(|u| u.name)
        .filter(|n| table.vars.iter().any(|v| v.unit == Some(*n)))
        .collect();
    if !used.is_empty() {
        x.push_str("  <UnitDefinitions>\n");
        for name in &used {
            let u = unit(name).expect("unit from UNITS");
            let mut base = String::new();
            for (label, e) in ["kg", "m", "s", "rad"].iter().zip(u.exponents) {
                if e != 0 {
                    let _ = write!(base, r#" {label}="{e}""#);
                }
            }
            let display = display_unit(u.name)
                .map(|(d, factor)| {
                    format!(
                        r#"<DisplayUnit name="{}" factor="{}"/>"#,
                        escape(d),
                        format_real(factor)
                    )
                })
                .unwrap_or_default();
            let _ = writeln!(
                x,
                r#"    <Unit name="{}"><BaseUnit{base}/>{display}</Unit>"#,
                escape(u.name)
            );
        }
        x.push_str("  </UnitDefinitions>\n  <TypeDefinitions>\n");
        for name in &used {
            let u = unit(name).expect("unit from UNITS");
            let display = display_unit(u.name)
                .map(|(d, _)| format!(r#" displayUnit="{}""#, escape(d)))
                .unwrap_or_default();
            let _ = writeln!(
                x,
                r#"    <SimpleType name="{}"><Real quantity="{}" unit="{}"{display}/></SimpleType>"#,
                u.type_name,
                u.quantity,
                escape(u.name)
            );
        }
        x.push_str("  </TypeDefinitions>\n");
    }

    x.push_str("  <LogCategories>\n");
    for (name, desc) in LOG_CATEGORIES {
        let _ = writeln!(
            x,
            r#"    <Category name="{name}" description="{}"/>"#,
            escape(desc)
        );
    }
    x.push_str("  </LogCategories>\n");
    let tol = info
        .default_tolerance
        .map(|t| format!(r#" tolerance="{}""#, format_real(t)))
        .unwrap_or_default();
    let _ = writeln!(
        x,
        r#"  <DefaultExperiment startTime="{}" stopTime="{}"{tol} stepSize="{}"/>"#,
        format_real(info.default_start),
        format_real(info.default_stop),
        format_real(info.default_step)
    );

    x.push_str("  <ModelVariables>\n");
    for (vr, v) in table.vars.iter().enumerate() {
        let _ = write!(
            x,
            r#"    <!-- {} --><ScalarVariable name="{}" valueReference="{vr}""#,
            vr + 1,
            escape(&v.name)
        );
        if !v.description.is_empty() {
            let _ = write!(x, r#" description="{}""#, escape(&v.description));
        }
        let _ = write!(
            x,
            r#" causality="{}" variability="{}""#,
            v.causality.xml_name(),
            v.variability.xml_name()
        );
        if let Some(i) = v.initial {
            // `calculated` is the default for outputs and locals; say it anyway for clarity.
            let _ = write!(x, r#" initial="{}""#, i.xml_name());
        }
        x.push('>');
        let _ = write!(x, "<{}", v.ty.xml_name());
        if v.ty == VarType::Real {
            if let Some(u) = v.unit.and_then(unit) {
                let _ = write!(
                    x,
                    r#" declaredType="{}" unit="{}""#,
                    u.type_name,
                    escape(u.name)
                );
                if let Some((d, _)) = display_unit(u.name) {
                    let _ = write!(x, r#" displayUnit="{}""#, escape(d));
                }
            }
        }
        if let Some(s) = &v.start {
            let _ = write!(x, r#" start="{}""#, escape(&start_text(s)));
        }
        if let Some(d) = v.derivative_of {
            let _ = write!(x, r#" derivative="{}""#, d + 1);
        }
        x.push_str("/></ScalarVariable>\n");
    }
    x.push_str("  </ModelVariables>\n");

    x.push_str("  <ModelStructure>\n");
    let outputs: Vec<usize> = (0..table.vars.len())
        .filter(|&i| table.vars[i].causality == Causality::Output)
        .collect();
    if !outputs.is_empty() {
        x.push_str("    <Outputs>\n");
        for i in &outputs {
            let deps = dependencies(&table.vars[*i].dependencies);
            let _ = writeln!(x, r#"      <Unknown index="{}"{deps}/>"#, i + 1);
        }
        x.push_str("    </Outputs>\n");
    }
    let states = table.states();
    if !states.is_empty() {
        x.push_str("    <Derivatives>\n");
        for (_, d) in &states {
            let deps = dependencies(&table.vars[*d].dependencies);
            let _ = writeln!(x, r#"      <Unknown index="{}"{deps}/>"#, d + 1);
        }
        x.push_str("    </Derivatives>\n");
    }
    // InitialUnknowns (FMI 2.0 §2.2.8): outputs with initial approx/calculated, states and
    // derivatives with initial approx/calculated, calculated parameters; ascending index.
    let mut unknowns: Vec<usize> = Vec::new();
    for (i, v) in table.vars.iter().enumerate() {
        let calc = matches!(
            v.initial,
            Some(Initial::Approx | Initial::Calculated) | None
        );
        let is_state = states.iter().any(|(s, _)| *s == i);
        let is_der = v.derivative_of.is_some();
        if (calc && (v.causality == Causality::Output || is_state || is_der))
            || v.causality == Causality::CalculatedParameter
        {
            unknowns.push(i);
        }
    }
    if !unknowns.is_empty() {
        x.push_str("    <InitialUnknowns>\n");
        for i in unknowns {
            let deps = dependencies(&table.vars[i].initial_dependencies);
            let _ = writeln!(x, r#"      <Unknown index="{}"{deps}/>"#, i + 1);
        }
        x.push_str("    </InitialUnknowns>\n");
    }
    x.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    x
}
