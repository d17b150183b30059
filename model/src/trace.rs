//! An optional full-trace recorder: the values of chosen signals at every recorded instant,
//! kept in memory (the metrics never need it; plots and comparisons do).

use crate::signals::SignalId;
use crate::sim::Simulation;

/// The values of chosen signals at every recorded time: rows of `time` plus one column each.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SignalTrace {
    /// Column names: the chosen signals (time is separate).
    pub names: Vec<String>,
    /// Recorded times, s.
    pub time: Vec<f64>,
    /// One row per recorded time, in `names` order.
    pub rows: Vec<Vec<f64>>,
    ids: Vec<SignalId>,
}

impl SignalTrace {
    /// A recorder of every signal of `sim`.
    pub fn all(sim: &Simulation) -> Self {
        Self {
            names: sim.signal_names(),
            ids: sim.signals().ids().to_vec(),
            ..Default::default()
        }
    }

    /// A recorder of the named signals; the error is the first unknown name.
    pub fn of(sim: &Simulation, names: &[&str]) -> Result<Self, String> {
        let ids = names
            .iter()
            .map(|n| sim.signal_id(n).ok_or_else(|| n.to_string()))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            names: names.iter().map(|n| n.to_string()).collect(),
            ids,
            ..Default::default()
        })
    }

    /// Appends the current values.
    pub fn record(&mut self, sim: &Simulation) {
        self.time.push(sim.time());
        self.rows
            .push(self.ids.iter().map(|&id| sim.signal(id)).collect());
    }

    /// The column of one signal.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.names.iter().position(|n| n == name)?;
        Some(self.rows.iter().map(|r| r[k]).collect())
    }
}
