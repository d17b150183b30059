//! QuadFormation's variable table (design §17): `config`, every scalar setting of the scenario
//! as a parameter, the reference and wind inputs, every signal as an output; and which table a
//! GUID names.

use quadform_model::docs::describe;
use quadform_model::formation::Shape;
use quadform_model::keypath;
use quadform_model::signals::SignalTable;
use quadform_model::Scenario;

use crate::runtime::Found;
use crate::variables::{
    fmi_settings, Causality, DependencyKind, Initial, ModelInfo, ScalarValue, ScalarVariable,
    VarType, Variability, VariableTable,
};

/// Largest formation a QuadFormation FMU is built for (`build-fmu --vehicles`).
pub const MAX_VEHICLES: usize = 32;

/// Model identifier and model name.
pub const NAME: &str = "QuadFormation";

/// The compiled defaults for `n` vehicles: the default preset (`paper`, design §13), as a line
/// when n ≠ 3. Its scalar settings define the parameter list (the structure never depends on
/// start values).
pub fn canonical_scenario(n: usize) -> Scenario {
    let mut s = quadform_model::preset::default_scenario();
    if n != 3 {
        s.formation.shape = Shape::Line;
        s.formation.vehicles = n;
    }
    s
}

/// Inputs: (name, unit, description).
pub const INPUTS: [(&str, &str, &str); 7] = [
    (
        "ref.x",
        "m",
        "Leader reference x (used when reference.kind = external)",
    ),
    (
        "ref.y",
        "m",
        "Leader reference y (used when reference.kind = external)",
    ),
    (
        "ref.z",
        "m",
        "Leader reference z (used when reference.kind = external)",
    ),
    (
        "ref.yaw",
        "rad",
        "Leader reference yaw (used when reference.kind = external)",
    ),
    (
        "wind.x",
        "m/s",
        "Extra wind x added at every vehicle (world)",
    ),
    (
        "wind.y",
        "m/s",
        "Extra wind y added at every vehicle (world)",
    ),
    (
        "wind.z",
        "m/s",
        "Extra wind z added at every vehicle (world)",
    ),
];

/// Unit and description of an output signal of design §1.
fn signal_doc(name: &str) -> (Option<&'static str>, String) {
    let segs: Vec<&str> = name.split('.').collect();
    let unit_of_state = |s: &str| match s {
        "x" | "y" | "z" => "m",
        "roll" | "pitch" | "yaw" => "rad",
        "vx" | "vy" | "vz" => "m/s",
        _ => "rad/s",
    };
    match segs.as_slice() {
        ["mse", a] => (
            Some("m2"),
            format!("Running formation MSE of {a}: mean over vehicles of (1/t) integral of e^2"),
        ),
        ["formation", p] => (
            Some("m"),
            format!("Distance error of {p}: |p_i - p_j| - |dP_i - dP_j|"),
        ),
        [u, "motor", w] => (
            Some("rad/s"),
            format!("{u}: commanded speed of motor {w} (last control update)"),
        ),
        [u, "ref", c] => (
            Some(if *c == "yaw" { "rad" } else { "m" }),
            format!("{u}: formation target r_i, {c}"),
        ),
        [u, "setpoint", c] => (
            Some(if *c == "yaw" { "rad" } else { "m" }),
            format!("{u}: setpoint its controller tracked, {c}"),
        ),
        [u, "err", c] => (Some("m"), format!("{u}: target minus true position, {c}")),
        [u, "gain", ch, g] => (
            Some(match *g {
                "kp" => "1/s2",
                "ki" => "1/s3",
                _ => "1/s",
            }),
            format!("{u}: {g} of channel {ch} in effect at the last control update"),
        ),
        [u, s] => (Some(unit_of_state(s)), format!("{u}: true state {s}")),
        _ => (None, String::new()),
    }
}

fn fmi_type(v: &toml::Value) -> Option<VarType> {
    match v {
        toml::Value::Float(_) => Some(VarType::Real),
        toml::Value::Integer(_) => Some(VarType::Integer),
        toml::Value::Boolean(_) => Some(VarType::Boolean),
        toml::Value::String(_) => Some(VarType::String),
        _ => None,
    }
}

/// The fixed parameter of scenario setting `key` (canonical value `v`, giving its type), its
/// start value from `start_tree` where that has the key, its unit and description from the
/// settings' documentation. QuadFormation and QuadController share it.
pub(crate) fn scenario_parameter(
    key: &str,
    v: &toml::Value,
    start_tree: &toml::Table,
) -> Result<ScalarVariable, String> {
    let ty = fmi_type(v).ok_or_else(|| format!("{key}: not a scalar"))?;
    let doc = describe(key);
    let unit = doc.map(|d| d.unit).filter(|u| !u.is_empty());
    let unit = match unit {
        Some(u) if ty == VarType::Real => Some(
            crate::variables::unit(u)
                .map(|u| u.name)
                .ok_or_else(|| format!("{key}: unit {u} missing from the FMU's unit table"))?,
        ),
        _ => None,
    };
    let sv = keypath::get(start_tree, key).unwrap_or(v);
    let start_value = ScalarValue::from_toml(ty, sv)
        .ok_or_else(|| format!("start.toml: {key} = {sv} is not a {}", ty.xml_name()))?;
    let description = doc.map(|d| d.text).unwrap_or("").to_string();
    Ok(
        ScalarVariable::parameter(key, start_value, Variability::Fixed)
            .with_unit(unit)
            .with_description(description),
    )
}

/// The QuadFormation table for `n` vehicles with start values from `start`, its
/// InitialUnknowns dependencies declared.
pub fn table(n: usize, start: &Scenario) -> Result<VariableTable, String> {
    let mut t = structure(n, start)?;
    declare_initial_dependencies(&mut t.vars)?;
    Ok(t)
}

/// [`table`] without the InitialUnknowns dependencies (which the GUID does not cover): what a
/// GUID lookup compares.
fn structure(n: usize, start: &Scenario) -> Result<VariableTable, String> {
    let canon = canonical_scenario(n);
    let start_tree = start.to_table();
    let mut vars = Vec::new();
    vars.push(
        ScalarVariable::parameter("config", ScalarValue::String(String::new()), Variability::Fixed).with_description(
            "TOML merged over resources/start.toml before the scalar parameters: for settings that are not scalar (reference.waypoints, formation.offsets, rule tables, ctrl.channel overrides)",
        ),
    );
    for (key, v) in canon.scalar_settings() {
        let var = scenario_parameter(&key, &v, &start_tree)?;
        if key == "formation.vehicles" {
            let mut var = ScalarVariable::parameter(
                key,
                ScalarValue::Integer(n as i32),
                Variability::Constant,
            )
            .with_description(format!(
                "{} (fixed when the FMU is built: build-fmu --vehicles N)",
                var.description
            ));
            var.causality = Causality::Local;
            var.initial = Some(Initial::Exact);
            vars.push(var);
            continue;
        }
        vars.push(var);
    }
    let step = start.reference.step;
    for (i, (name, unit, desc)) in INPUTS.iter().enumerate() {
        let s = if i < 4 { step[i] } else { 0.0 };
        vars.push(
            ScalarVariable::input(*name, s, i as u32)
                .with_unit(Some(unit))
                .with_description(*desc),
        );
    }
    for (k, name) in SignalTable::new(n).names().iter().enumerate() {
        let (unit, desc) = signal_doc(name);
        vars.push(
            ScalarVariable::output(
                name.clone(),
                VarType::Real,
                Variability::Continuous,
                k as u32,
            )
            .with_unit(unit)
            .with_description(desc)
            // Inputs set at a communication point take part in the next control update, so
            // no output depends on them there; the one exception, the t = 0 update (design
            // §10.2), is an initial-unknown dependency, declared by InitialUnknowns.
            .with_dependencies(Vec::new()),
        );
    }
    vars.extend(fmi_settings());
    let t = VariableTable {
        info: ModelInfo {
            name: NAME,
            description: format!(
                "Leader-follower formation of {n} quadcopters under a cascade fuzzy PID controller (quadform): the whole closed loop as Co-Simulation"
            ),
            model_exchange: false,
            directional_derivative: false,
            number_of_event_indicators: 0,
            default_start: 0.0,
            default_stop: start.duration,
            default_step: 0.01,
            default_tolerance: None,
        },
        vars,
    };
    t.check()?;
    Ok(t)
}

/// The reference inputs the t = 0 value of a vehicle's component `c` (x, y, z, yaw of its
/// target, setpoint or error) follows when `reference.kind = "external"`: the leader's own
/// component; a follower's slot `r + Rz(yaw) · offset` (followers that follow the reference;
/// followers of the measurement do not read the inputs at all) also turns with the yaw.
fn reference_inputs(leader: bool, c: &str) -> &'static [&'static str] {
    match (c, leader) {
        ("x", true) => &["ref.x"],
        ("y", true) => &["ref.y"],
        ("x", false) => &["ref.x", "ref.yaw"],
        ("y", false) => &["ref.y", "ref.yaw"],
        ("z", _) => &["ref.z"],
        _ => &["ref.yaw"],
    }
}

/// Which knowns of Initialization Mode (parameters, inputs) an output's t = 0 value depends
/// on, as names, or `None` for every parameter and the inputs returned.
///
/// - A vehicle starts at rest on the ground at its offset (design §5): z, attitude and rates
///   depend on nothing, a follower's x and y on the offsets (`formation.d`,
///   `formation.shape`, custom offsets in `config`); the leader sits at the origin.
/// - The pair distance errors |p_i − p_j| − |dP_i − dP_j| vanish unless custom offsets
///   (`config`, `formation.shape`) lift a vehicle off the ground plane.
/// - Everything the t = 0 control update computes (targets, setpoints, errors, scheduled
///   gains, motor commands, the running MSE) depends on the reference inputs through the
///   channels of the cascade (design §15: the outer x, y, z channels each on their own
///   component, roll and pitch on all three through the thrust-vector inversion, yaw on the
///   yaw) and, conservatively, on every parameter: where the fuzzy partition, a saturation
///   or a limit enters depends on the values themselves.
fn initial_knowns(name: &str, followers: bool) -> (Vec<&'static str>, bool) {
    // Names may repeat (roll and pitch take a follower's yaw twice): the caller dedups.
    let segs: Vec<&str> = name.split('.').collect();
    match segs.as_slice() {
        ["formation", _] => (vec!["config", "formation.shape"], false),
        ["mse", c] => (reference_inputs(!followers, c).to_vec(), true),
        [_, "motor", _] => (vec!["ref.x", "ref.y", "ref.z", "ref.yaw"], true),
        [u, "ref" | "setpoint" | "err", c] => (reference_inputs(*u == "uav1", c).to_vec(), true),
        [u, "gain", ch, _] => {
            let r = |c| reference_inputs(*u == "uav1", c);
            let v = match *ch {
                "roll" | "pitch" => [r("x"), r("y"), r("z")].concat(),
                c => r(c).to_vec(),
            };
            (v, true)
        }
        [u, "x" | "y"] if *u != "uav1" => (vec!["config", "formation.d", "formation.shape"], false),
        _ => (Vec::new(), false),
    }
}

/// Sets the InitialUnknowns dependencies of every output from [`initial_knowns`].
fn declare_initial_dependencies(vars: &mut [ScalarVariable]) -> Result<(), String> {
    let positions: std::collections::HashMap<String, usize> = vars
        .iter()
        .enumerate()
        .map(|(i, v)| (v.name.clone(), i))
        .collect();
    let parameters: Vec<usize> = (0..vars.len())
        .filter(|&i| {
            vars[i].causality == Causality::Parameter && vars[i].initial == Some(Initial::Exact)
        })
        .collect();
    let followers = positions.contains_key("uav2.x");
    for var in vars.iter_mut() {
        if var.causality != Causality::Output {
            continue;
        }
        let (names, every_parameter) = initial_knowns(&var.name, followers);
        let mut deps = names
            .iter()
            .map(|n| {
                positions
                    .get(*n)
                    .copied()
                    .ok_or_else(|| format!("{n}: not in the QuadFormation table"))
            })
            .collect::<Result<Vec<usize>, String>>()?;
        if every_parameter {
            deps.extend(&parameters);
        }
        deps.sort_unstable();
        deps.dedup();
        let deps = deps
            .into_iter()
            .map(|d| (d, DependencyKind::Dependent))
            .collect();
        var.initial_dependencies = Some(deps);
    }
    Ok(())
}

/// For a GUID: the QuadFormation table it names (start values from start.toml or, when it is
/// absent, the compiled defaults for the vehicle count the GUID names) and the base
/// configuration text; `None` when it is not one of this library's formations.
pub fn for_guid(
    guid: &str,
    start: Option<&str>,
) -> Result<Option<(VariableTable, String)>, String> {
    let scan = || -> Result<Option<usize>, String> {
        for n in 1..=MAX_VEHICLES {
            if structure(n, &canonical_scenario(n))?.guid() == guid {
                return Ok(Some(n));
            }
        }
        Ok(None)
    };
    match start {
        Some(text) => match Scenario::from_toml_str(text) {
            Ok(scenario) => {
                let mut t = structure(scenario.formation.count(), &scenario)?;
                if t.guid() != guid {
                    return Ok(None);
                }
                declare_initial_dependencies(&mut t.vars)?;
                Ok(Some((t, text.to_string())))
            }
            // Only an error if the GUID is a formation's: then start.toml is at fault.
            Err(e) => match scan()? {
                Some(_) => Err(format!("start.toml: {e}")),
                None => Ok(None),
            },
        },
        None => match scan()? {
            Some(n) => {
                let s = canonical_scenario(n);
                Ok(Some((table(n, &s)?, s.to_toml())))
            }
            None => Ok(None),
        },
    }
}

/// The registry's lookup: [`for_guid`] as the table and its base configuration.
pub fn find(guid: &str, start: Option<&str>) -> Result<Option<Found>, String> {
    Ok(for_guid(guid, start)?.map(|(table, base)| Found {
        table,
        base_config: Some(base),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn tables_build_for_every_size_and_differ_in_guid() {
        let mut guids = std::collections::HashSet::new();
        for n in [1, 2, 3, 5, 12] {
            let t = table(n, &canonical_scenario(n)).unwrap();
            assert!(guids.insert(t.guid()));
            let outputs = t
                .vars
                .iter()
                .filter(|v| v.causality == Causality::Output)
                .count();
            assert_eq!(outputs, SignalTable::new(n).len());
        }
    }

    /// The InitialUnknowns rules measured on the 3-vehicle FMU (tests/initial_dependencies.rs)
    /// applied to other sizes: a lone leader's running MSE follows only its own component; a
    /// fifth vehicle's slot turns with the reference yaw; the GUID lookup finds the same table
    /// with the dependencies declared.
    #[test]
    fn initial_dependencies_follow_the_same_rules_for_any_size() {
        let inputs_of = |t: &VariableTable, name: &str| -> Vec<String> {
            let v = &t.vars[t.position(name).unwrap()];
            v.initial_dependencies
                .as_ref()
                .unwrap()
                .iter()
                .map(|(i, _)| t.vars[*i].name.clone())
                .filter(|n| n.starts_with("ref.") || n.starts_with("wind."))
                .collect()
        };
        let one = table(1, &canonical_scenario(1)).unwrap();
        assert_eq!(inputs_of(&one, "mse.x"), ["ref.x"]);
        assert_eq!(inputs_of(&one, "uav1.err.x"), ["ref.x"]);
        let five = table(5, &canonical_scenario(5)).unwrap();
        assert_eq!(inputs_of(&five, "mse.x"), ["ref.x", "ref.yaw"]);
        assert_eq!(inputs_of(&five, "uav5.ref.y"), ["ref.y", "ref.yaw"]);
        assert_eq!(
            inputs_of(&five, "uav5.gain.pitch.kp"),
            ["ref.x", "ref.y", "ref.z", "ref.yaw"]
        );
        assert!(inputs_of(&five, "uav5.z").is_empty());
        let (found, _) = for_guid(&five.guid(), None).unwrap().unwrap();
        for (a, b) in found.vars.iter().zip(&five.vars) {
            assert_eq!(a.initial_dependencies, b.initial_dependencies, "{}", a.name);
        }
    }

    #[test]
    fn guid_found_without_start_toml_for_any_size() {
        let t = table(5, &canonical_scenario(5)).unwrap();
        let (found, _) = for_guid(&t.guid(), None).unwrap().unwrap();
        assert_eq!(found.guid(), t.guid());
        assert!(for_guid("{nope}", None).unwrap().is_none());
        // A plant start.toml with a formation GUID is reported; with another GUID ignored.
        assert!(for_guid(&t.guid(), Some("[initial]\nz = 1.0")).is_err());
        assert!(for_guid("{nope}", Some("[initial]\nz = 1.0"))
            .unwrap()
            .is_none());
    }

    #[test]
    fn start_values_do_not_change_the_guid() {
        let a = table(3, &Scenario::default()).unwrap();
        let mut s = Scenario::default();
        s.set("seed", "9").unwrap();
        s.set("controller", "pid").unwrap();
        let b = table(3, &s).unwrap();
        assert_eq!(a.guid(), b.guid());
        let seed = b.position("seed").unwrap();
        assert_eq!(b.vars[seed].start, Some(ScalarValue::Integer(9)));
    }
}
