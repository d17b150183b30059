//! How the tuning job's file words its errors (design §18): the value at a field as written,
//! the range of a numeric key, and what a key serde refused may hold, so that every error
//! names the dotted key, the value and what is allowed.

use quadform_model::control::{ControllerKind, KiLaw};
use quadform_model::disturbance::DisturbanceKind;
use quadform_model::error::check_range;
use quadform_model::preset::Preset;
use quadform_model::{keypath, ConfigError, Named};
use toml::{Table, Value};

use crate::job::{Aggregation, Metric, Range, RANGES};
use crate::job_file::{CENTER_KEYS, STRUCTURE_KEYS};
use crate::space::{CenterMode, Param};
use crate::structure;
use crate::uncertainty::RobustAggregate;

/// The value at `field` of the merged table, as written.
pub(crate) fn shown(raw: &Table, field: &str) -> String {
    keypath::get(raw, field).map_or_else(|| "(missing)".into(), Value::to_string)
}

pub(crate) fn check(raw: &Table, key: &str, range: Range) -> Result<(), ConfigError> {
    let Some(v) = keypath::get(raw, key) else {
        return Ok(());
    };
    match (range, v) {
        (Range::Integer(lo, hi), Value::Integer(i))
            if *i >= 0 && (lo..=hi).contains(&(*i as u64)) =>
        {
            Ok(())
        }
        (Range::Integer(..), v) => Err(ConfigError::new(key, v, range.wording())),
        (Range::Real(lo, hi), Value::Float(x)) => check_range(key, *x, lo, hi, ""),
        (Range::Real(lo, hi), Value::Integer(i)) => check_range(key, *i as f64, lo, hi, ""),
        (Range::Real(..), v) => Err(ConfigError::new(key, v, range.wording())),
    }
}

/// `"a", "b" or "c"`: the names of a choice.
pub(crate) fn names<T: Named>() -> String {
    let names: Vec<String> = T::CHOICES
        .iter()
        .map(|c| format!("\"{}\"", c.name))
        .collect();
    match names.split_last() {
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
        None => String::new(),
    }
}

/// `must be "a", "b" or "c"`.
pub(crate) fn one_of<T: Named>() -> String {
    format!("must be {}", names::<T>())
}

pub(crate) const BOUNDS_SHAPE: &str = "must be [lower, upper] (two numbers)";
pub(crate) const TABLES: [&str; 6] = ["base", "cost", "training", "validation", "solver", "params"];
pub(crate) const CONSTRAINT_SHAPE: &str =
    "must be a list of tables: [[constraints]] figure = \"a.b.c\", \
                                max = NUMBER or min = NUMBER, aggregate = \"max\" or \"mean\", \
                                scenarios = [cases]";

/// A value serde refused, named by its path.
pub(crate) fn rejected(
    raw: &Table,
    e: &serde_path_to_error::Error<toml::de::Error>,
) -> ConfigError {
    let path = e.path().to_string();
    let (field, allowed) =
        expected(raw, &path).unwrap_or_else(|| (path.clone(), reworded(e.inner().message())));
    ConfigError::new(&field, shown(raw, &field), allowed)
}

/// serde's message for a key the file form does not have, ``unknown field `k`, expected one
/// of `a`, `b` ``, as `unknown key; allowed: a, b`; any other message as it is.
pub(crate) fn reworded(message: &str) -> String {
    let message = message.trim().replace('\n', " ");
    let expected = message
        .strip_prefix("unknown field `")
        .and_then(|m| m.split_once("`, expected "))
        .map(|(_, e)| e.strip_prefix("one of ").unwrap_or(e));
    match expected {
        Some(keys) => format!("unknown key; allowed: {}", keys.replace('`', "")),
        None => message,
    }
}

/// What a known key may hold (with the field to name: a bound's whole pair), or `None` for a
/// key the job file does not have (serde's own message then lists the keys it has).
pub(crate) fn expected(raw: &Table, path: &str) -> Option<(String, String)> {
    // The key without its array indices: `training.seeds[1]` → `training.seeds`.
    let mut key = String::new();
    let mut depth = 0;
    for c in path.chars() {
        match c {
            '[' => depth += 1,
            ']' => depth -= 1,
            c if depth == 0 => key.push(c),
            _ => {}
        }
    }
    let indexed = key != path;
    let parts: Vec<&str> = key.split('.').collect();
    let allowed = match parts.as_slice() {
        [t] if TABLES.contains(t) => "must be a table".to_string(),
        ["controller"] => one_of::<ControllerKind>(),
        ["backend"] => "must be \"native\" or \"fmu:PATH\"".into(),
        ["cost", "metric"] => one_of::<Metric>(),
        ["cost", "aggregate"] => one_of::<Aggregation>(),
        ["training" | "validation", "scenarios"] if indexed => one_of::<DisturbanceKind>(),
        ["training" | "validation", "scenarios"] => {
            format!("must be a list of cases: {}", names::<DisturbanceKind>())
        }
        ["training" | "validation", "seeds"] if indexed => "must be an integer >= 0".into(),
        ["training" | "validation", "seeds"] => "must be a list of integers >= 0".into(),
        ["params", _] => "must be a table".into(),
        // An entry serde refused as a whole (both bounds, neither): its own message.
        ["constraints"] if indexed => return None,
        ["constraints"] => CONSTRAINT_SHAPE.into(),
        ["preset"] => one_of::<Preset>(),
        ["objectives"] if indexed => "must be a string: \"cost\" or a dotted figure path".into(),
        ["objectives"] => "must be a list of two or three objectives".into(),
        ["uncertainty"] => "must be a table".into(),
        ["uncertainty", "aggregate"] => one_of::<RobustAggregate>(),
        ["uncertainty", "samples" | "validation_samples"] => {
            "must be an integer in [1, 1000]".into()
        }
        ["uncertainty", "seed"] => "must be an integer >= 0".into(),
        ["uncertainty", "level"] => "must be a number in (0, 1]".into(),
        ["uncertainty", "parameters"] => {
            "must be a table of spreads: \"plant.m\" = { relative = 0.1 }".into()
        }
        ["uncertainty", "parameters", _] => {
            "must be { relative = r } or { range = [lower, upper] } or { sd_relative = s }".into()
        }
        ["uncertainty", "parameters", _, "range"] => BOUNDS_SHAPE.into(),
        ["uncertainty", "parameters", _, _] => "must be a number".into(),
        ["constraints", "figure"] => "must be a dotted path (a string)".into(),
        ["constraints", "max" | "min"] => "must be a number".into(),
        ["constraints", "aggregate"] => one_of::<Aggregation>(),
        ["constraints", "scenarios"] if indexed => one_of::<DisturbanceKind>(),
        ["constraints", "scenarios"] => {
            format!("must be a list of cases: {}", names::<DisturbanceKind>())
        }
        ["params", group, k] => {
            let field = format!("params.{group}.{k}");
            return Some(
                if Param::from_name(k).is_some()
                    || CENTER_KEYS[2..].contains(k)
                    || STRUCTURE_KEYS[1..3].contains(k)
                {
                    (field, BOUNDS_SHAPE.into())
                } else if CENTER_KEYS[..2].contains(k) || *k == STRUCTURE_KEYS[0] {
                    (field, one_of::<CenterMode>())
                } else if *k == STRUCTURE_KEYS[3] {
                    (field, structure::RULES_SHAPE.into())
                } else {
                    (field, unknown_group_key(group_keys(raw_controller(raw))))
                },
            );
        }
        _ => {
            let (_, range) = RANGES.iter().find(|r| r.0 == key)?;
            range.wording()
        }
    };
    Some((path.to_string(), allowed))
}

/// The controller and Ki law a merged table names (for the wording of an unknown group key).
pub(crate) fn raw_controller(raw: &Table) -> (ControllerKind, KiLaw) {
    let is = |key: &str, v: &str| keypath::get(raw, key).and_then(Value::as_str) == Some(v);
    let controller = if is("controller", "pid") {
        ControllerKind::Pid
    } else {
        ControllerKind::Fuzzy
    };
    let law = if is("base.ki_law", "zti") {
        KiLaw::Zti
    } else {
        KiLaw::Paper
    };
    (controller, law)
}

/// The keys a `[params.<group>]` table may hold for a controller and Ki law.
pub(crate) fn group_keys((controller, law): (ControllerKind, KiLaw)) -> Vec<&'static str> {
    let mut keys: Vec<&str> = Param::free_set(controller, law)
        .iter()
        .map(|p| p.name())
        .collect();
    if controller == ControllerKind::Fuzzy {
        keys.extend(CENTER_KEYS);
        keys.extend(STRUCTURE_KEYS);
    }
    keys
}

pub(crate) fn unknown_group_key(allowed: Vec<&str>) -> String {
    format!("unknown key; allowed: {}", allowed.join(", "))
}
