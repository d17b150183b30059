//! The sub-tables of a foreign-FMU job file (`[fmu.params]`, `[fmu.figures.*]`,
//! `[fmu.cases.*]`, `[fmu.validation.*]`) read into their typed forms, and the small readers
//! they share with [`super::job`]; every error names the dotted key, the value and what is
//! allowed.

use std::collections::BTreeMap;

use quadform_model::{keypath, ConfigError, Named};
use toml::{Table, Value};

use super::job::{Case, CaseValue, FigureKind, FigureSpec, FreeVariable};
use crate::job_wording::{names, shown};

/// The keys of one `[fmu.figures.<name>]` table.
const FIGURE_KEYS: [&str; 3] = ["variable", "of", "weight"];
/// Largest figure weight.
const MAX_WEIGHT: f64 = 1e12;

pub(super) fn table<'a>(raw: &'a Table, key: &str) -> Result<&'a Table, ConfigError> {
    match keypath::get(raw, key) {
        Some(Value::Table(t)) => Ok(t),
        Some(v) => Err(ConfigError::new(key, v, "must be a table")),
        None => Err(ConfigError::new(key, "(missing)", "must be a table")),
    }
}

pub(super) fn real(raw: &Table, key: &str) -> Result<f64, ConfigError> {
    match keypath::get(raw, key) {
        Some(Value::Float(x)) => Ok(*x),
        Some(Value::Integer(i)) => Ok(*i as f64),
        Some(v) => Err(ConfigError::new(key, v, "must be a number")),
        None => Err(ConfigError::new(key, "(missing)", "must be a number")),
    }
}

pub(super) fn unknown(field: &str, value: &Value, allowed: &[&str]) -> ConfigError {
    ConfigError::new(
        field,
        value,
        format!("unknown key; allowed: {}", allowed.join(", ")),
    )
}

/// `[lower, upper]` of two finite numbers with lower < upper (`v` is the value at `field`).
fn bounds(field: &str, v: &Value) -> Result<[f64; 2], ConfigError> {
    let shape = || {
        ConfigError::new(
            field,
            v,
            "must be [lower, upper]: two finite numbers with lower < upper",
        )
    };
    let Value::Array(a) = v else {
        return Err(shape());
    };
    let num = |v: &Value| match v {
        Value::Float(x) => Some(*x),
        Value::Integer(i) => Some(*i as f64),
        _ => None,
    };
    match a.as_slice() {
        [lo, hi] => match (num(lo), num(hi)) {
            (Some(lo), Some(hi)) if lo.is_finite() && hi.is_finite() && lo < hi => Ok([lo, hi]),
            _ => Err(shape()),
        },
        _ => Err(shape()),
    }
}

/// A key of a table written by name (`fmu.params.kp`): quoted when it is not a bare key.
pub(crate) fn key_path(prefix: &str, name: &str) -> String {
    let bare = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if bare {
        format!("{prefix}.{name}")
    } else {
        format!(
            "{prefix}.\"{}\"",
            name.replace('\\', "\\\\").replace('"', "\\\"")
        )
    }
}

/// Cases in the job-file layout.
pub(super) fn case_table(cases: &[Case]) -> Table {
    cases
        .iter()
        .map(|c| {
            let values: Table = c
                .values
                .iter()
                .map(|(n, v)| {
                    let v = match *v {
                        CaseValue::Real(x) => Value::Float(x),
                        CaseValue::Integer(i) => Value::Integer(i),
                        CaseValue::Boolean(b) => Value::Boolean(b),
                    };
                    (n.clone(), v)
                })
                .collect();
            (c.name.clone(), Value::Table(values))
        })
        .collect()
}

/// `[fmu.params]`: variable = [lower, upper], at least one.
pub(super) fn read_params(raw: &Table) -> Result<Vec<FreeVariable>, ConfigError> {
    let t = table(raw, "fmu.params")?;
    if t.is_empty() {
        return Err(ConfigError::new(
            "fmu.params",
            "{}",
            "must name at least one FMU variable to search: name = [lower, upper]",
        ));
    }
    let sorted: BTreeMap<&String, &Value> = t.iter().collect();
    sorted
        .into_iter()
        .map(|(name, v)| {
            Ok(FreeVariable {
                name: name.clone(),
                bounds: bounds(&key_path("fmu.params", name), v)?,
            })
        })
        .collect()
}

/// `[fmu.figures.<name>]`: variable, of, weight; at least one with weight > 0.
pub(super) fn read_figures(raw: &Table) -> Result<Vec<FigureSpec>, ConfigError> {
    let t = table(raw, "fmu.figures")?;
    let mut out = Vec::new();
    let sorted: BTreeMap<&String, &Value> = t.iter().collect();
    for (name, v) in sorted {
        let field = key_path("fmu.figures", name);
        let Value::Table(g) = v else {
            return Err(ConfigError::new(
                &field,
                v,
                "must be a table: { variable = \"NAME\", of = \"integral_square\", weight = 1.0 }",
            ));
        };
        for (k, v) in g {
            if !FIGURE_KEYS.contains(&k.as_str()) {
                return Err(unknown(&format!("{field}.{k}"), v, &FIGURE_KEYS));
            }
        }
        let variable = match g.get("variable") {
            Some(Value::String(s)) if !s.is_empty() => s.clone(),
            v => {
                return Err(ConfigError::new(
                    format!("{field}.variable"),
                    v.map_or("(missing)".into(), Value::to_string),
                    "must be the name of a Real variable of the FMU",
                ))
            }
        };
        let of = match g.get("of") {
            Some(Value::String(s)) => FigureKind::from_name(s),
            _ => None,
        }
        .ok_or_else(|| {
            ConfigError::new(
                format!("{field}.of"),
                g.get("of").map_or("(missing)".into(), Value::to_string),
                format!("must be {}", names::<FigureKind>()),
            )
        })?;
        let weight = match g.get("weight") {
            None => 1.0,
            Some(Value::Float(x)) => *x,
            Some(Value::Integer(i)) => *i as f64,
            Some(v) => {
                return Err(ConfigError::new(
                    format!("{field}.weight"),
                    v,
                    format!("must be a number in [0, {MAX_WEIGHT:e}]"),
                ))
            }
        };
        if !(weight.is_finite() && (0.0..=MAX_WEIGHT).contains(&weight)) {
            return Err(ConfigError::new(
                format!("{field}.weight"),
                weight,
                format!("must be a number in [0, {MAX_WEIGHT:e}]"),
            ));
        }
        out.push(FigureSpec {
            name: name.clone(),
            variable,
            of,
            weight,
        });
    }
    if !out.iter().any(|g| g.weight > 0.0) {
        return Err(ConfigError::new(
            "fmu.figures",
            shown(raw, "fmu.figures"),
            "must hold at least one figure with weight > 0 (the cost is the weighted sum): \
             [fmu.figures.NAME] variable = \"V\", of = \"integral_square\", weight = 1.0",
        ));
    }
    Ok(out)
}

/// `[fmu.cases.<name>]` (or `[fmu.validation.<name>]`, `key`): variable = start value; at
/// least one case; no searched variable.
pub(super) fn read_cases(
    raw: &Table,
    key: &str,
    params: &[FreeVariable],
) -> Result<Vec<Case>, ConfigError> {
    let t = table(raw, key)?;
    if t.is_empty() {
        return Err(ConfigError::new(
            key,
            "{}",
            format!(
                "must hold at least one case: [{key}.NAME] with start values variable = value \
                 (an empty table runs the FMU's own start values)"
            ),
        ));
    }
    let mut out = Vec::new();
    let sorted: BTreeMap<&String, &Value> = t.iter().collect();
    for (name, v) in sorted {
        let field = key_path(key, name);
        let Value::Table(c) = v else {
            return Err(ConfigError::new(
                &field,
                v,
                "must be a table of start values: variable = number or boolean",
            ));
        };
        let mut values = Vec::new();
        let sorted: BTreeMap<&String, &Value> = c.iter().collect();
        for (var, v) in sorted {
            let vfield = key_path(&field, var);
            let value = match v {
                Value::Float(x) if x.is_finite() => CaseValue::Real(*x),
                Value::Integer(i) => CaseValue::Integer(*i),
                Value::Boolean(b) => CaseValue::Boolean(*b),
                v => {
                    return Err(ConfigError::new(
                        &vfield,
                        v,
                        "must be a finite number or a boolean (the start value of the FMU \
                         variable)",
                    ))
                }
            };
            if params.iter().any(|p| &p.name == var) {
                return Err(ConfigError::new(
                    &vfield,
                    v,
                    format!("is searched (fmu.params.{var}): a case may not set it"),
                ));
            }
            values.push((var.clone(), value));
        }
        out.push(Case {
            name: name.clone(),
            values,
        });
    }
    Ok(out)
}
