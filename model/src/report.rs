//! What one run reports — the JSON of `quadform simulate --json` — and the one accessor that
//! reads a figure from it by dotted path (design §8, §16): the tuner's constraints and
//! objectives and the sensitivity analysis's outputs all name figures this way, for example
//! `aggregate.step.z.overshoot_pct`, `formation.min_distance`, `effort.energy`,
//! `uavs[1].rmse.x`.

use serde::Serialize;
use serde_json::Value;

use crate::control::ControllerKind;
use crate::disturbance::DisturbanceKind;
use crate::keypath;
use crate::metrics::{Aggregate, Effort, FormationMetrics, Metrics, UavMetrics};
use crate::reference::ReferenceKind;
use crate::{ConfigError, Scenario, Simulation};

/// The report of one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunReport {
    pub scenario: DisturbanceKind,
    pub controller: ControllerKind,
    pub reference: ReferenceKind,
    pub seed: u64,
    /// Simulated time, s.
    pub duration: f64,
    pub uavs: Vec<UavMetrics>,
    pub aggregate: Aggregate,
    pub formation: FormationMetrics,
    pub effort: Effort,
}

impl RunReport {
    /// The report of `scenario`'s run with `metrics`.
    pub fn new(scenario: &Scenario, metrics: Metrics) -> Self {
        RunReport {
            scenario: scenario.disturbance.kind,
            controller: scenario.controller,
            reference: scenario.reference.kind,
            seed: scenario.seed,
            duration: scenario.duration,
            uavs: metrics.uavs,
            aggregate: metrics.aggregate,
            formation: metrics.formation,
            effort: metrics.effort,
        }
    }

    /// The report as JSON (object keys sorted), as `quadform simulate --json` prints it.
    pub fn to_json(&self) -> Value {
        match serde_json::to_value(self) {
            Ok(v) => v,
            Err(e) => unreachable!("a run report always serialises: {e}"),
        }
    }

    /// The figure at `path`: `Ok(None)` when the run leaves it undefined (null: a step that
    /// never reached 90 %, no settling, a lone vehicle's distance); an error when no run has
    /// such a figure.
    pub fn figure(&self, path: &str) -> Result<Option<f64>, FigureError> {
        figure(&self.to_json(), path)
    }
}

/// Why a dotted path names no figure.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FigureError {
    #[error("{path}: not a figure of a run report ({why})")]
    Unknown { path: String, why: String },
}

/// The figure at `path` of a run report's JSON: numbers as they are, `true`/`false` as 1/0,
/// null as `Ok(None)`.
pub fn figure(report: &Value, path: &str) -> Result<Option<f64>, FigureError> {
    let unknown = |why: &str| FigureError::Unknown {
        path: path.to_string(),
        why: why.to_string(),
    };
    let segs = keypath::segments(path).map_err(|_| unknown("malformed path"))?;
    let mut v = report;
    for seg in segs {
        v = v
            .get(seg.name)
            .ok_or_else(|| unknown(&format!("no `{}`", seg.name)))?;
        if let Some(i) = seg.index {
            let arr = v
                .as_array()
                .ok_or_else(|| unknown(&format!("`{}` is not a list", seg.name)))?;
            v = arr
                .get(i)
                .ok_or_else(|| unknown(&format!("`{}` has {} entries", seg.name, arr.len())))?;
        }
    }
    match v {
        Value::Null => Ok(None),
        Value::Number(n) => Ok(n.as_f64()),
        Value::Bool(b) => Ok(Some(if *b { 1.0 } else { 0.0 })),
        Value::String(_) => Err(unknown("a name, not a number")),
        Value::Array(_) | Value::Object(_) => Err(unknown("a group of figures; name one")),
    }
}

/// Checks before any run that `path` names a figure of `scenario`'s runs (the report's shape
/// depends only on the scenario: vehicle count, reference segments).
pub fn check_figure(scenario: &Scenario, path: &str) -> Result<(), ConfigError> {
    let sim = Simulation::new(scenario)?;
    let shape = RunReport::new(scenario, sim.metrics());
    shape
        .figure(path)
        .map(|_| ())
        .map_err(|e| ConfigError::new(path, "", e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn figures_are_read_by_dotted_path_and_nulls_are_none() {
        let s = Scenario {
            duration: 0.5,
            ..Default::default()
        };
        let mut sim = Simulation::new(&s).unwrap();
        let m = sim.run().unwrap();
        let r = RunReport::new(&s, m.clone());
        assert_eq!(r.figure("effort.energy").unwrap(), Some(m.effort.energy));
        assert_eq!(r.figure("uavs[2].rmse.y").unwrap(), Some(m.uavs[2].rmse.y));
        assert_eq!(
            r.figure("aggregate.step.z.settled").unwrap(),
            m.aggregate
                .step
                .z
                .settled
                .map(|b| if b { 1.0 } else { 0.0 })
        );
        // Half a second from take-off: the z step has not reached 90 % yet.
        assert_eq!(m.aggregate.step.z.rise_time, None);
        assert_eq!(r.figure("aggregate.step.z.rise_time").unwrap(), None);
        for bad in [
            "effort.power",
            "uavs[3].rmse.x",
            "aggregate.step",
            "scenario",
            "a[",
            "",
        ] {
            assert!(r.figure(bad).is_err(), "{bad}");
        }
        assert!(check_figure(&s, "formation.min_distance").is_ok());
        assert_eq!(
            check_figure(&s, "formation.nothing").unwrap_err().field,
            "formation.nothing"
        );
    }
}
