//! QuadWind's variable table: `config`, the scenario's wind settings, each vehicle's altitude
//! in and its wind out (no direct feedthrough: the step from a point makes the wind over it).

use quadform_model::Scenario;

use crate::models::controller::variables::canonical_scenario;
use crate::models::formation::variables::{scenario_parameter, MAX_VEHICLES};
use crate::runtime::Found;
use crate::variables::{
    fmi_settings, ModelInfo, ScalarValue, ScalarVariable, VarType, Variability, VariableTable,
};

/// Model identifier and model name.
pub const NAME: &str = "QuadWind";

/// Whether scenario setting `key` is one the wind reads.
pub fn is_wind_setting(key: &str) -> bool {
    ["seed", "sim.dt", "disturbance.kind"].contains(&key) || key.starts_with("disturbance.wind.")
}

/// The table position of the first input `uav1.z` in a table of `t`'s kind.
pub fn first_input(t: &VariableTable) -> usize {
    t.position("uav1.z").expect("uav1.z is in the table")
}

/// The inputs the step computes vehicle `i`'s (1-based) wind component `c` (x, y, z) from, by
/// name. Horizontal: the mean wind at the vehicle's own altitude and the turbulence whose sigma
/// the leader's altitude sets. Vertical: the mean wind is horizontal and sigma_w = 0.1 W20
/// depends on no altitude, so none.
pub fn step_uses(n: usize, i: usize, c: usize) -> Vec<String> {
    match c {
        _ if i == 0 || i > n => Vec::new(),
        2 => Vec::new(),
        _ if i == 1 => vec!["uav1.z".into()],
        _ => vec!["uav1.z".into(), format!("uav{i}.z")],
    }
}

/// The QuadWind table for `n` vehicles with start values from `start`.
pub fn table(n: usize, start: &Scenario) -> Result<VariableTable, String> {
    let canon = canonical_scenario();
    let start_tree = start.to_table();
    let mut vars = vec![ScalarVariable::parameter(
        "config",
        ScalarValue::String(String::new()),
        Variability::Fixed,
    )
    .with_description(
        "TOML merged over resources/start.toml before the scalar parameters (a quadform scenario's keys)",
    )];
    for (key, v) in canon.scalar_settings() {
        if is_wind_setting(&key) {
            vars.push(scenario_parameter(&key, &v, &start_tree)?);
        }
    }
    for i in 1..=n {
        vars.push(
            ScalarVariable::input(format!("uav{i}.z"), 0.0, (i - 1) as u32)
                .with_unit(Some("m"))
                .with_description(format!(
                    "Altitude of vehicle {i} (its QuadPlant's z){}",
                    if i == 1 {
                        ": the leader's sets the turbulence parameters of the step"
                    } else {
                        ""
                    }
                )),
        );
    }
    for i in 1..=n {
        for (c, axis) in ["x", "y", "z"].iter().enumerate() {
            vars.push(
                ScalarVariable::output(
                    format!("uav{i}.wind.{axis}"),
                    VarType::Real,
                    Variability::Discrete,
                    (3 * (i - 1) + c) as u32,
                )
                .with_unit(Some("m/s"))
                .with_description(format!(
                    "Wind velocity {axis} at vehicle {i} over the last step (world; connect to its QuadPlant's wind.{axis}); the step computes it from: {}",
                    match step_uses(n, i, c) {
                        u if u.is_empty() => "no input".to_string(),
                        u => u.join(", "),
                    }
                ))
                // The step from t_k makes the wind over [t_k, t_k+1]: no output depends on an
                // input at the same communication point, and before the first step all are 0.
                .with_dependencies(Vec::new())
                .with_initial_dependencies(Vec::new()),
            );
        }
    }
    vars.extend(fmi_settings());
    let t = VariableTable {
        info: ModelInfo {
            name: NAME,
            description: format!(
                "The shared wind of a formation of {n} quadcopters as in the quadform closed loop: mean wind, Dryden turbulence and gust, one process driven by the leader's altitude, evaluated at each vehicle's altitude"
            ),
            model_exchange: false,
            directional_derivative: false,
            number_of_event_indicators: 0,
            default_start: 0.0,
            default_stop: 10.0,
            default_step: start.sim.dt,
            default_tolerance: None,
        },
        vars,
    };
    t.check()?;
    Ok(t)
}

/// The registry's lookup: the QuadWind table for a GUID of one of the formation sizes, start
/// values from the start.toml text (a scenario), which is kept as the base configuration.
pub fn find(guid: &str, start: Option<&str>) -> Result<Option<Found>, String> {
    let canon = canonical_scenario();
    let mut size = None;
    for n in 1..=MAX_VEHICLES {
        if table(n, &canon)?.guid() == guid {
            size = Some(n);
            break;
        }
    }
    let Some(n) = size else { return Ok(None) };
    let (scenario, text) = match start {
        Some(text) => (
            Scenario::from_toml_str(text).map_err(|e| format!("start.toml: {e}"))?,
            text.to_string(),
        ),
        None => (canon.clone(), canon.to_toml()),
    };
    Ok(Some(Found {
        table: table(n, &scenario)?,
        base_config: Some(text),
    }))
}
