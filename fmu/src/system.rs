//! The formation as a system of FMUs: N × QuadPlant, N × QuadController and one QuadWind,
//! wired as the closed loop is. One table ([`formation`]) gives the components in dependency
//! order (leader controller, follower controllers, wind, plants), their per-vehicle parameters
//! and every connection; both shapes of the system are written from it, so they cannot
//! disagree: `QuadFormationSystem.ssp` (SSP 1.0, [`ssd`]) and the FMU Manipulation Toolbox
//! container description `QuadFormationSystem.json` ([`container_json`]).

use std::io::Write;
use std::path::{Path, PathBuf};

use quadform_model::scenario::Scenario;
use zip::write::SimpleFileOptions;

use crate::model_description::escape;
use crate::models::{controller, plant, wind};

/// The system's name: `<NAME>.ssp` and `<NAME>.json`.
pub const NAME: &str = "QuadFormationSystem";

/// The 12 state outputs of QuadPlant, the same names as QuadController's state inputs.
pub const STATES: [&str; 12] = plant::variables::STATE_NAMES;

/// The leader pose a follower's controller takes from the leader controller's `measured.*`.
pub const LEADER_POSE: [&str; 4] = ["x", "y", "z", "yaw"];

/// The motor commands (QuadController outputs, QuadPlant inputs).
pub const MOTORS: [&str; 4] = ["motor.w1", "motor.w2", "motor.w3", "motor.w4"];

/// A parameter value bound on a component.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Integer(i64),
    Boolean(bool),
    Real(f64),
}

/// The type of a connected signal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Signal {
    Real,
    Boolean,
}

impl Signal {
    fn ssc(self) -> &'static str {
        match self {
            Signal::Real => "ssc:Real",
            Signal::Boolean => "ssc:Boolean",
        }
    }
}

/// One FMU instance of the system.
#[derive(Debug, Clone)]
pub struct Component {
    /// Instance name (`controller1`, `wind`, `plant2`, ...).
    pub name: String,
    /// The model it instantiates (`QuadPlant`, ...): the FMU `<model>.fmu`.
    pub model: &'static str,
    /// Parameters set before initialisation (the rest keep the FMU's start values).
    pub parameters: Vec<(String, Value)>,
}

/// An output of one component feeding an input of another.
#[derive(Debug, Clone, PartialEq)]
pub struct Connection {
    pub from: (String, String),
    pub to: (String, String),
    pub signal: Signal,
}

/// Components in the order their dependencies need at a communication point, and the wiring.
#[derive(Debug, Clone)]
pub struct System {
    pub components: Vec<Component>,
    pub connections: Vec<Connection>,
    /// The communication step that reproduces the closed loop (`sim.dt`), s.
    pub step: f64,
}

fn controller_name(i: usize) -> String {
    format!("controller{}", i + 1)
}

fn plant_name(i: usize) -> String {
    format!("plant{}", i + 1)
}

const WIND: &str = "wind";

/// The formation of `scenario` as a system: vehicle `i` (leader first) is `controller<i+1>`
/// and `plant<i+1>`, the plant on the ground at its formation offset with ground contact on.
pub fn formation(scenario: &Scenario) -> System {
    let offsets = scenario.formation.offsets();
    let n = offsets.len();
    let mut components: Vec<Component> = (0..n)
        .map(|i| Component {
            name: controller_name(i),
            model: controller::variables::NAME,
            parameters: vec![("vehicle".into(), Value::Integer(i as i64 + 1))],
        })
        .collect();
    components.push(Component {
        name: WIND.into(),
        model: wind::variables::NAME,
        parameters: Vec::new(),
    });
    components.extend(offsets.iter().enumerate().map(|(i, o)| Component {
        name: plant_name(i),
        model: plant::variables::NAME,
        parameters: vec![
            ("vehicle".into(), Value::Integer(i as i64 + 1)),
            ("plant.ground_contact".into(), Value::Boolean(true)),
            ("initial.x".into(), Value::Real(o.x)),
            ("initial.y".into(), Value::Real(o.y)),
            ("initial.z".into(), Value::Real(0.0)),
        ],
    }));
    let link = |from: (&str, &str), to: (&str, &str), signal| Connection {
        from: (from.0.into(), from.1.into()),
        to: (to.0.into(), to.1.into()),
        signal,
    };
    let mut connections = Vec::new();
    for i in 0..n {
        let (c, p) = (controller_name(i), plant_name(i));
        for s in STATES {
            connections.push(link((&p, s), (&c, s), Signal::Real));
        }
        connections.push(link((&p, "grounded"), (&c, "grounded"), Signal::Boolean));
        if i > 0 {
            let leader = controller_name(0);
            for a in LEADER_POSE {
                connections.push(link(
                    (&leader, &format!("measured.{a}")),
                    (&c, &format!("leader.{a}")),
                    Signal::Real,
                ));
            }
        }
        for m in MOTORS {
            connections.push(link((&c, m), (&p, m), Signal::Real));
        }
        connections.push(link(
            (&p, "z"),
            (WIND, &format!("uav{}.z", i + 1)),
            Signal::Real,
        ));
        for a in ["x", "y", "z"] {
            connections.push(link(
                (WIND, &format!("uav{}.wind.{a}", i + 1)),
                (&p, &format!("wind.{a}")),
                Signal::Real,
            ));
        }
    }
    System {
        components,
        connections,
        step: scenario.sim.dt,
    }
}

fn real(v: f64) -> String {
    // Rust's shortest round-trip form: the binding reads back as the same f64.
    format!("{v:?}")
}

/// SystemStructure.ssd (SSP 1.0): every component with the connectors the wiring uses and
/// its parameter bindings inline, and every connection.
pub fn ssd(s: &System) -> String {
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    x.push_str(&format!(
        "<ssd:SystemStructureDescription xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\" xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" version=\"1.0\" name=\"{NAME}\">\n"
    ));
    x.push_str(&format!(
        "  <ssd:System name=\"{NAME}\">\n    <ssd:Elements>\n"
    ));
    for c in &s.components {
        x.push_str(&format!(
            "      <ssd:Component name=\"{}\" type=\"application/x-fmu-sharedlibrary\" source=\"resources/{}.fmu\">\n        <ssd:Connectors>\n",
            escape(&c.name),
            c.model
        ));
        let ends = s
            .connections
            .iter()
            .flat_map(|k| [(&k.from, "output", k.signal), (&k.to, "input", k.signal)]);
        let mut seen: Vec<&str> = Vec::new();
        for ((elem, var), kind, signal) in ends {
            if elem != &c.name || seen.contains(&var.as_str()) {
                continue;
            }
            seen.push(var);
            x.push_str(&format!(
                "          <ssd:Connector name=\"{}\" kind=\"{kind}\"><{}/></ssd:Connector>\n",
                escape(var),
                signal.ssc()
            ));
        }
        x.push_str("        </ssd:Connectors>\n");
        if !c.parameters.is_empty() {
            x.push_str(&format!(
                "        <ssd:ParameterBindings>\n          <ssd:ParameterBinding>\n            <ssd:ParameterValues>\n              <ssv:ParameterSet version=\"1.0\" name=\"{}\">\n                <ssv:Parameters>\n",
                escape(&c.name)
            ));
            for (name, v) in &c.parameters {
                let value = match v {
                    Value::Integer(i) => format!("<ssv:Integer value=\"{i}\"/>"),
                    Value::Boolean(b) => format!("<ssv:Boolean value=\"{b}\"/>"),
                    Value::Real(r) => format!("<ssv:Real value=\"{}\"/>", real(*r)),
                };
                x.push_str(&format!(
                    "                  <ssv:Parameter name=\"{}\">{value}</ssv:Parameter>\n",
                    escape(name)
                ));
            }
            x.push_str("                </ssv:Parameters>\n              </ssv:ParameterSet>\n            </ssd:ParameterValues>\n          </ssd:ParameterBinding>\n        </ssd:ParameterBindings>\n");
        }
        x.push_str("      </ssd:Component>\n");
    }
    x.push_str("    </ssd:Elements>\n    <ssd:Connections>\n");
    for k in &s.connections {
        x.push_str(&format!(
            "      <ssd:Connection startElement=\"{}\" startConnector=\"{}\" endElement=\"{}\" endConnector=\"{}\"/>\n",
            escape(&k.from.0),
            escape(&k.from.1),
            escape(&k.to.0),
            escape(&k.to.1)
        ));
    }
    x.push_str("    </ssd:Connections>\n  </ssd:System>\n");
    x.push_str("  <ssd:DefaultExperiment startTime=\"0.0\"/>\n");
    x.push_str("</ssd:SystemStructureDescription>\n");
    x
}

/// The FMU Manipulation Toolbox container description (its JSON format): the components in
/// dependency order as instances of their FMUs, sequential scheduling at the system's step,
/// explicit links, the parameter bindings as start values, and each vehicle's states and
/// motor commands exposed as `uav<i>.<name>` (QuadFormation's output names).
pub fn container_json(s: &System) -> String {
    use serde_json::{json, Value as J};
    let fmu = |c: &Component| format!("{}.fmu", c.name);
    let by_name = |name: &str| {
        s.components
            .iter()
            .find(|c| c.name == name)
            .map(fmu)
            .unwrap_or_default()
    };
    let mut outputs = Vec::new();
    for c in s
        .components
        .iter()
        .filter(|c| c.model == plant::variables::NAME)
    {
        let i = c.name.trim_start_matches("plant");
        for v in STATES {
            outputs.push(json!([fmu(c), v, format!("uav{i}.{v}")]));
        }
    }
    for c in s
        .components
        .iter()
        .filter(|c| c.model == controller::variables::NAME)
    {
        let i = c.name.trim_start_matches("controller");
        for v in MOTORS {
            outputs.push(json!([fmu(c), v, format!("uav{i}.{v}")]));
        }
    }
    let start: Vec<J> = s
        .components
        .iter()
        .flat_map(|c| {
            c.parameters.iter().map(move |(name, v)| {
                let value = match v {
                    Value::Integer(i) => i.to_string(),
                    Value::Boolean(b) => b.to_string(),
                    Value::Real(r) => real(*r),
                };
                json!([fmu(c), name, value])
            })
        })
        .collect();
    let doc = json!({
        "name": format!("{NAME}.fmu"),
        "step_size": s.step,
        "sequential": true,
        "mt": false,
        "auto_link": false,
        "auto_input": false,
        "auto_output": false,
        "fmu": s.components.iter().map(fmu).collect::<Vec<_>>(),
        "path": s.components.iter().map(|c| (fmu(c), J::from(format!("{}.fmu", c.model)))).collect::<serde_json::Map<_, _>>(),
        "link": s.connections.iter().map(|k| json!([by_name(&k.from.0), k.from.1, by_name(&k.to.0), k.to.1])).collect::<Vec<_>>(),
        "start": start,
        "output": outputs,
    });
    let mut text = serde_json::to_string_pretty(&doc).unwrap_or_default();
    text.push('\n');
    text
}

/// Writes `<NAME>.ssp` (SystemStructure.ssd and resources/<model>.fmu, the FMUs read from
/// `fmu_dir`) and `<NAME>.json` into `out`, each whole (temp + rename). Returns both paths.
pub fn write(s: &System, fmu_dir: &Path, out: &Path) -> Result<Vec<PathBuf>, String> {
    let mut models: Vec<&str> = s.components.iter().map(|c| c.model).collect();
    models.dedup();
    models.sort();
    models.dedup();
    let mut resources = Vec::new();
    for m in models {
        let p = fmu_dir.join(format!("{m}.fmu"));
        let bytes = std::fs::read(&p).map_err(|e| format!("reading {}: {e}", p.display()))?;
        resources.push((format!("resources/{m}.fmu"), bytes));
    }
    let ssp = out.join(format!("{NAME}.ssp"));
    whole(&ssp, |file| {
        let mut z = zip::ZipWriter::new(file);
        let opts =
            SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
        z.start_file("SystemStructure.ssd", opts)
            .map_err(|e| e.to_string())?;
        z.write_all(ssd(s).as_bytes()).map_err(|e| e.to_string())?;
        for (name, bytes) in &resources {
            // The FMUs are zips already: stored, not compressed twice.
            let stored =
                SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
            z.start_file(name.as_str(), stored)
                .map_err(|e| e.to_string())?;
            z.write_all(bytes).map_err(|e| e.to_string())?;
        }
        z.finish().map_err(|e| e.to_string())?;
        Ok(())
    })?;
    let json = out.join(format!("{NAME}.json"));
    whole(&json, |mut file| {
        file.write_all(container_json(s).as_bytes())
            .map_err(|e| e.to_string())
    })?;
    Ok(vec![ssp, json])
}

/// Writes `path` through a temporary file in the same directory, renamed over it when done.
fn whole(
    path: &Path,
    fill: impl FnOnce(std::fs::File) -> Result<(), String>,
) -> Result<(), String> {
    let tmp = path.with_extension(format!("tmp-{}", std::process::id()));
    let result = std::fs::File::create(&tmp)
        .map_err(|e| format!("creating {}: {e}", tmp.display()))
        .and_then(fill)
        .and_then(|()| {
            std::fs::rename(&tmp, path).map_err(|e| format!("writing {}: {e}", path.display()))
        });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::formation::variables::canonical_scenario;

    #[test]
    fn every_input_is_fed_once_and_both_descriptions_carry_every_connection() {
        let s = formation(&canonical_scenario(3));
        assert_eq!(s.components.len(), 7);
        // Per vehicle 12 states, contact, 4 motors, z, 3 wind; 4 leader links per follower.
        assert_eq!(s.connections.len(), 3 * 21 + 2 * 4);
        let mut ends: Vec<_> = s.connections.iter().map(|k| &k.to).collect();
        ends.sort();
        ends.dedup();
        assert_eq!(ends.len(), s.connections.len());
        let ssd = ssd(&s);
        let json: serde_json::Value = serde_json::from_str(&container_json(&s)).unwrap();
        let links = json["link"].as_array().unwrap();
        assert_eq!(links.len(), s.connections.len());
        for (k, l) in s.connections.iter().zip(links) {
            assert!(ssd.contains(&format!(
                "startElement=\"{}\" startConnector=\"{}\" endElement=\"{}\" endConnector=\"{}\"",
                k.from.0, k.from.1, k.to.0, k.to.1
            )));
            assert_eq!(l[0], format!("{}.fmu", k.from.0));
            assert_eq!(l[1], k.from.1.as_str());
            assert_eq!(l[2], format!("{}.fmu", k.to.0));
            assert_eq!(l[3], k.to.1.as_str());
        }
    }

    #[test]
    fn real_bindings_read_back_as_the_same_number() {
        let s = formation(&canonical_scenario(3));
        let y = s.components[6]
            .parameters
            .iter()
            .find(|(n, _)| n == "initial.y")
            .map(|(_, v)| v.clone());
        let Some(Value::Real(y)) = y else {
            panic!("plant3 has no initial.y")
        };
        assert!(y < 0.0);
        assert_eq!(real(y).parse::<f64>().unwrap().to_bits(), y.to_bits());
        assert!(ssd(&s).contains(&format!("<ssv:Real value=\"{}\"/>", real(y))));
    }
}
