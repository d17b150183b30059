//! The scenario a QuadFormation instance runs (design §10.2): start.toml < `config` < the
//! parameters the importer set.

use quadform_model::alias;
use quadform_model::keypath::{self, PathError};
use quadform_model::Scenario;

use crate::variables::{Access, Causality, ScalarValue, VariableTable};

/// Writes `value` at a dotted key of a full configuration tree (the path must exist), saying
/// which part is missing when it does not.
fn write_path(tree: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), String> {
    keypath::replace(tree, key, value).map_err(|e| match e {
        PathError::Syntax => format!("bad key {key}"),
        PathError::Index { .. } => format!("{key}: no such element"),
        PathError::Missing => missing_part(tree, key),
    })
}

/// Why `key` does not resolve in `tree`: the first segment whose name is absent, whose index
/// is not an element, or which is not a table where the key goes on (design §16).
fn missing_part(tree: &toml::Table, key: &str) -> String {
    let parts: Vec<&str> = key.split('.').collect();
    for n in 0..parts.len() {
        let path = parts[..=n].join(".");
        let named = keypath::join(&parts[..n].join("."), keypath::without_index(parts[n]));
        if keypath::get(tree, &named).is_none() {
            return format!("{key}: not in the configuration");
        }
        let Some(v) = keypath::get(tree, &path) else {
            return format!("{key}: no such element");
        };
        if n + 1 < parts.len() && !v.is_table() {
            return format!("{key}: not a table");
        }
    }
    format!("{key}: not in the configuration")
}

/// The scenario an instance runs: start.toml (base) < `config` < explicitly set parameters.
pub fn scenario_from(
    table: &VariableTable,
    values: &[ScalarValue],
    set_by_importer: &[bool],
    base: &str,
) -> Result<Scenario, String> {
    let s = scenario_over(table, values, set_by_importer, base, &[])?;
    let n = table
        .vars
        .iter()
        .find(|v| v.name == "formation.vehicles")
        .and_then(|v| match v.start {
            Some(ScalarValue::Integer(n)) => Some(n as usize),
            _ => None,
        })
        .unwrap_or(3);
    if s.formation.count() != n {
        return Err(format!(
            "formation has {} vehicles, but this FMU was built for {n} (build-fmu --vehicles N)",
            s.formation.count()
        ));
    }
    Ok(s)
}

/// The scenario of start.toml (`base`) < `config` (the table's first variable) < the
/// parameters the importer set, except those named in `own` (the model's own parameters,
/// not scenario settings).
pub fn scenario_over(
    table: &VariableTable,
    values: &[ScalarValue],
    set_by_importer: &[bool],
    base: &str,
    own: &[&str],
) -> Result<Scenario, String> {
    scenario_over_with(table, values, set_by_importer, base, own, |_| {})
}

/// [`scenario_over`] with `adjust` applied to the merged settings before they are read (an
/// FMU that reads only part of the scenario can neutralise the settings it has no parameter
/// for, so that their checks cannot refuse it).
pub fn scenario_over_with(
    table: &VariableTable,
    values: &[ScalarValue],
    set_by_importer: &[bool],
    base: &str,
    own: &[&str],
    adjust: impl FnOnce(&mut toml::Table),
) -> Result<Scenario, String> {
    let base_scenario = Scenario::from_toml_str(base).map_err(|e| format!("start.toml: {e}"))?;
    let mut tree = base_scenario.to_table();
    let config = values
        .first()
        .and_then(ScalarValue::as_str)
        .unwrap_or_default();
    if !config.trim().is_empty() {
        let mut over: toml::Table = toml::from_str(config)
            .map_err(|e| format!("config = {}: must be valid TOML", e.message().trim()))?;
        // Old key names (in degrees) read as their keys before the merge.
        alias::resolve(&mut over).map_err(|e| e.to_string())?;
        keypath::merge(&mut tree, over);
    }
    for (i, v) in table.vars.iter().enumerate() {
        if v.access == Access::Parameter
            && v.causality == Causality::Parameter
            && i > 0
            && set_by_importer[i]
            && !own.contains(&v.name.as_str())
        {
            write_path(&mut tree, &v.name, values[i].to_toml())?;
        }
    }
    adjust(&mut tree);
    Scenario::from_table_over(&Scenario::default(), tree).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn write_path_says_which_part_is_missing() {
        let mut t: toml::Table = toml::from_str("a = 1\n[b]\nc = [1.0, 2.0]\n").unwrap();
        write_path(&mut t, "b.c[1]", toml::Value::Float(5.0)).unwrap();
        assert_eq!(keypath::get(&t, "b.c[1]"), Some(&toml::Value::Float(5.0)));
        let mut err = |key: &str| write_path(&mut t, key, toml::Value::Integer(0)).unwrap_err();
        assert_eq!(err("x.y"), "x.y: not in the configuration");
        assert_eq!(err("b.z"), "b.z: not in the configuration");
        assert_eq!(err("b.c[2]"), "b.c[2]: no such element");
        assert_eq!(err("a[0]"), "a[0]: no such element");
        assert_eq!(err("a.z"), "a.z: not a table");
        assert_eq!(err("b.c[x]"), "bad key b.c[x]");
    }
}
