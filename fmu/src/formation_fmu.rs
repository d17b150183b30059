//! QuadFormation (Co-Simulation): the whole closed loop, N vehicles fixed when the FMU is built
//! (SPEC §10).
//!
//! Parameters: every scalar setting of the scenario (`Scenario::scalar_settings`, array
//! elements as `key[i]`, 0-based as in the configuration), all `fixed`, plus the String
//! parameter `config`: TOML merged over `resources/start.toml` for what is not scalar
//! (waypoints, offset lists, rule tables, per-channel law overrides). Precedence at
//! initialisation: start.toml < `config` < parameters the importer set explicitly.
//! Inputs: the leader reference `ref.{x,y,z,yaw}` (used when `reference.kind = "external"`)
//! and an extra wind `wind.{x,y,z}`. Outputs: every signal of SPEC §1.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use quadform_model::docs::describe;
use quadform_model::formation::Shape;
use quadform_model::keypath::{self, PathError};
use quadform_model::signals::{SignalId, SignalTable};
use quadform_model::sim::{Simulation, Snapshot};
use quadform_model::Scenario;

use crate::package::{self, FmuContents};
use crate::plant_fmu::Diverged;
use crate::variables::{
    Access, Causality, Initial, ModelInfo, ScalarValue, ScalarVariable, VarType, Variability,
    VariableTable,
};

/// Model identifier and model name.
pub const NAME: &str = "QuadFormation";

/// The compiled defaults for `n` vehicles: the default preset (`tuned`, SPEC §13), as a line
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

/// Unit and description of an output signal of SPEC §1.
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

/// The QuadFormation table for `n` vehicles with start values from `start`.
pub fn table(n: usize, start: &Scenario) -> Result<VariableTable, String> {
    let canon = canonical_scenario(n);
    let start_tree = start.to_table();
    let mut vars = Vec::new();
    vars.push(
        ScalarVariable::parameter("config", ScalarValue::String(String::new()), Variability::Fixed).with_description(
            "TOML merged over resources/start.toml before the scalar parameters: for settings that are not scalar (reference.waypoints, formation.offsets, rule tables, ctrl.channel overrides)",
        ),
    );
    for (key, v) in canon.scalar_settings() {
        let ty = fmi_type(&v).ok_or_else(|| format!("{key}: not a scalar"))?;
        let doc = describe(&key);
        let unit = doc.map(|d| d.unit).filter(|u| !u.is_empty());
        let unit = match unit {
            Some(u) if ty == VarType::Real => Some(
                crate::variables::unit(u)
                    .map(|u| u.name)
                    .ok_or_else(|| format!("{key}: unit {u} missing from the FMU's unit table"))?,
            ),
            _ => None,
        };
        let sv = keypath::get(&start_tree, &key).unwrap_or(&v);
        let start_value = ScalarValue::from_toml(ty, sv)
            .ok_or_else(|| format!("start.toml: {key} = {sv} is not a {}", ty.xml_name()))?;
        let description = doc.map(|d| d.text).unwrap_or("").to_string();
        if key == "formation.vehicles" {
            let mut var = ScalarVariable::parameter(
                key,
                ScalarValue::Integer(n as i32),
                Variability::Constant,
            )
            .with_description(format!(
                "{description} (fixed when the FMU is built: build-fmu --vehicles N)"
            ));
            var.causality = Causality::Local;
            var.initial = Some(Initial::Exact);
            vars.push(var);
            continue;
        }
        vars.push(
            ScalarVariable::parameter(key, start_value, Variability::Fixed)
                .with_unit(unit)
                .with_description(description),
        );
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
            .with_description(desc),
        );
    }
    let t = VariableTable {
        info: ModelInfo {
            name: NAME,
            description: format!(
                "Leader-follower formation of {n} quadcopters under a cascade fuzzy PID controller (quadform): the whole closed loop as Co-Simulation"
            ),
            model_exchange: false,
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

/// For a GUID: the QuadFormation table it names (start values from start.toml or, when it is
/// absent, the compiled defaults for the vehicle count the GUID names) and the base
/// configuration text; `None` when it is not one of this library's formations.
pub fn for_guid(
    guid: &str,
    start: Option<&str>,
) -> Result<Option<(VariableTable, String)>, String> {
    let scan = || -> Result<Option<usize>, String> {
        for n in 1..=crate::MAX_VEHICLES {
            if table(n, &canonical_scenario(n))?.guid() == guid {
                return Ok(Some(n));
            }
        }
        Ok(None)
    };
    match start {
        Some(text) => match Scenario::from_toml_str(text) {
            Ok(scenario) => {
                let t = table(scenario.formation.count(), &scenario)?;
                Ok((t.guid() == guid).then(|| (t, text.to_string())))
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
    let base_scenario = Scenario::from_toml_str(base).map_err(|e| format!("start.toml: {e}"))?;
    let mut tree = base_scenario.to_table();
    let config = values
        .first()
        .and_then(ScalarValue::as_str)
        .unwrap_or_default();
    if !config.trim().is_empty() {
        let over: toml::Table = toml::from_str(config)
            .map_err(|e| format!("config = {}: must be valid TOML", e.message().trim()))?;
        keypath::merge(&mut tree, over);
    }
    for (i, v) in table.vars.iter().enumerate() {
        if v.access == Access::Parameter
            && v.causality == Causality::Parameter
            && i > 0
            && set_by_importer[i]
        {
            write_path(&mut tree, &v.name, values[i].to_toml())?;
        }
    }
    let s = Scenario::from_table_over(&Scenario::default(), tree).map_err(|e| e.to_string())?;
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

/// The live closed loop of one instance.
pub struct QuadFormation {
    pub sim: Simulation,
    ids: Vec<SignalId>,
    /// Importer time at which the scenario's t = 0 is, s.
    pub start_time: f64,
    inputs: [f64; 7],
}

impl QuadFormation {
    /// Builds the scenario and the Simulation (validating everything).
    pub fn build(
        table: &VariableTable,
        values: &[ScalarValue],
        set_by_importer: &[bool],
        start_time: f64,
        base: &str,
    ) -> Result<Self, String> {
        let s = scenario_from(table, values, set_by_importer, base)?;
        let sim = Simulation::new(&s).map_err(|e| e.to_string())?;
        let ids = sim.signals().ids().to_vec();
        let mut inputs = [0.0; 7];
        for (v, var) in table.vars.iter().enumerate() {
            if let Access::Input(id) = var.access {
                inputs[id as usize] = values[v].as_real().unwrap_or(0.0);
            }
        }
        let mut rt = Self {
            sim,
            ids,
            start_time,
            inputs,
        };
        rt.push_inputs();
        Ok(rt)
    }

    fn push_inputs(&mut self) {
        let u = &self.inputs;
        self.sim
            .set_external_reference(Vector3::new(u[0], u[1], u[2]), u[3]);
        self.sim.set_extra_wind(Vector3::new(u[4], u[5], u[6]));
    }

    pub fn set_input(&mut self, id: usize, v: f64) {
        if let Some(u) = self.inputs.get_mut(id) {
            *u = v;
            self.push_inputs();
        }
    }

    /// Importer time, s.
    pub fn time(&self) -> f64 {
        self.start_time + self.sim.time()
    }

    #[inline]
    pub fn get_real(&self, id: u32) -> f64 {
        match self.ids.get(id as usize) {
            Some(&s) => self.sim.signal(s),
            None => f64::NAN,
        }
    }

    pub fn step_to(&mut self, target: f64) -> Result<(), Diverged> {
        self.sim
            .step_to(target - self.start_time)
            .map_err(|e| Diverged {
                last_good_time: self.start_time + self.sim.time(),
                message: e.to_string(),
            })
    }

    pub fn snapshot(&self) -> Snapshot {
        self.sim.snapshot()
    }

    /// Restores a snapshot onto this runtime (same scenario).
    pub fn restore(&mut self, snap: &Snapshot) -> Result<(), String> {
        self.sim.restore(snap).map_err(|e| e.to_string())?;
        let e = &snap.external;
        let w = &snap.extra_wind;
        self.inputs = [
            e.position.x,
            e.position.y,
            e.position.z,
            e.yaw,
            w.x,
            w.y,
            w.z,
        ];
        Ok(())
    }
}

/// Where the start values of a `build-fmu` FMU come from.
const BUILT_ORIGIN: &str = "the default preset (SPEC §13), as built by build-fmu";

/// `origin` as one line: control characters become spaces.
fn one_line(origin: &str) -> String {
    origin
        .chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect()
}

/// A start.toml holding `scenario` in full, with a header saying where it came from.
pub fn start_toml_of(scenario: &Scenario, origin: &str) -> String {
    format!(
        "# QuadFormation start values (SPEC §10): the scenario, read at fmi2Instantiate.\n# Origin: {}.\n# The XML start values are generated from this file; edit both with `quadform` (tuned FMUs).\n{}",
        one_line(origin),
        quadform_model::scenario::commented_toml(scenario)
    )
}

/// The default experiment through the Rust API: every signal at every 0.01 s.
pub fn reference_csv(scenario: &Scenario, step: f64) -> Result<String, String> {
    let mut sim = Simulation::new(scenario).map_err(|e| e.to_string())?;
    let ids = sim.signals().ids().to_vec();
    let mut csv = String::from("time");
    for n in sim.signal_names() {
        csv.push(',');
        csv.push_str(&n);
    }
    csv.push('\n');
    let n = (scenario.duration / step).round() as u64;
    for k in 0..=n {
        let t = k as f64 * step;
        if k > 0 {
            sim.step_to(t).map_err(|e| e.to_string())?;
        }
        csv.push_str(&package::csv_real(t));
        for id in &ids {
            csv.push(',');
            csv.push_str(&package::csv_real(sim.signal(*id)));
        }
        csv.push('\n');
    }
    Ok(csv)
}

/// Writes `<out>/QuadFormation.fmu` for `n` vehicles with the compiled defaults.
pub fn package(n: usize, library: &Path, out: &Path) -> Result<PathBuf, String> {
    std::fs::create_dir_all(out).map_err(|e| format!("creating {}: {e}", out.display()))?;
    let path = out.join(format!("{NAME}.fmu"));
    package_scenario(&canonical_scenario(n), BUILT_ORIGIN, library, &path)?;
    Ok(path)
}

/// Writes a QuadFormation.fmu at `path` whose start values (resources/start.toml and the XML)
/// are `scenario`: a tuned FMU (SPEC §11). `origin` says where the values came from (it heads
/// start.toml and the documentation page). The vehicle count is the scenario's; the GUID
/// depends on it alone, so any scenario of that size maps to the binary's table.
pub fn package_scenario(
    scenario: &Scenario,
    origin: &str,
    library: &Path,
    path: &Path,
) -> Result<(), String> {
    let n = scenario.formation.count();
    if !(1..=crate::MAX_VEHICLES).contains(&n) {
        return Err(format!(
            "formation has {n} vehicles: a QuadFormation FMU takes 1 to {}",
            crate::MAX_VEHICLES
        ));
    }
    let t = table(n, scenario)?;
    let csv = reference_csv(scenario, t.info.default_step)?;
    let notes = format!(
        "<h2>Use</h2><p>{n} vehicles (fixed when built). Every scalar scenario setting is a parameter (<code>controller</code>, <code>seed</code>, <code>disturbance.kind</code>, gains, fuzzy bounds, MF centers, <code>sim.dt</code>, <code>ctrl.period</code>, ...); <code>config</code> takes TOML for the rest. Any positive communication step works: the FMU steps its 1 ms RK4 grid and takes one shortened step to an off-grid point. A diverged run returns fmi2Discard; fmi2GetRealStatus(fmi2LastSuccessfulTime) tells how far it got.</p><p>Outputs after a step hold the state at that time and the controller outputs of the update there (SPEC 15).</p><p>Start values: {}.</p>",
        crate::model_description::escape(&one_line(origin))
    );
    let contents = FmuContents {
        table: &t,
        start_toml: start_toml_of(scenario, origin),
        library,
        reference_csv: csv,
        doc_notes: notes,
    };
    package::write_fmu(&contents, path).map_err(|e| e.to_string())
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
