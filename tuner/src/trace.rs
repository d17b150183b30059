//! Running a simulation while writing its signals as CSV rows (design §14).

use std::io::Write;

use quadform_model::metrics::Metrics;
use quadform_model::signals::SignalId;
use quadform_model::Simulation;

use crate::error::{Error, Result};

/// The output interval in physics steps, or `None` when `interval` (s) is not a positive
/// multiple of `dt` (s).
pub fn interval_steps(interval: f64, dt: f64) -> Option<u64> {
    let ratio = interval / dt;
    let whole = interval.is_finite()
        && interval > 0.0
        && (ratio - ratio.round()).abs() <= 1e-6
        && ratio.round() >= 1.0;
    whole.then(|| ratio.round() as u64)
}

/// Runs `sim` to its duration, calling `on_sample` at t = 0 and every `every` physics steps
/// (and at the end when the duration is not a multiple). Returns the metrics.
pub fn run_sampled(
    sim: &mut Simulation,
    every: u64,
    mut on_sample: impl FnMut(&Simulation) -> Result<()>,
) -> Result<Metrics> {
    let duration = sim.scenario().duration;
    let dt = sim.dt();
    let total = (duration / dt).round() as u64;
    let mut k = 0u64;
    loop {
        on_sample(sim)?;
        if k >= total {
            break;
        }
        k = (k + every).min(total);
        let t = if k == total { duration } else { k as f64 * dt };
        sim.step_to(t).map_err(|e| Error::Sim(e.to_string()))?;
    }
    Ok(sim.metrics())
}

/// Runs `sim` to its duration, writing `time` and every signal each `every` physics steps
/// (the t = 0 row included) to `out` when given. Returns the metrics.
pub fn run_with_trace(
    sim: &mut Simulation,
    every: u64,
    out: Option<&mut dyn Write>,
) -> Result<Metrics> {
    let Some(out) = out else {
        sim.run().map_err(|e| Error::Sim(e.to_string()))?;
        return Ok(sim.metrics());
    };
    let mut w = CsvTrace::new(out, sim)?;
    let m = run_sampled(sim, every, |s| w.row(s))?;
    w.finish()?;
    Ok(m)
}

/// A CSV writer of `time` and every signal.
pub struct CsvTrace<'w> {
    w: csv::Writer<&'w mut dyn Write>,
    ids: Vec<SignalId>,
    row: Vec<String>,
}

fn csv_error(what: &'static str, e: csv::Error) -> Error {
    match e.into_kind() {
        csv::ErrorKind::Io(cause) => Error::Write { what, cause },
        other => Error::Runtime(format!("{what}: {other:?}")),
    }
}

impl<'w> CsvTrace<'w> {
    pub fn new(out: &'w mut dyn Write, sim: &Simulation) -> Result<Self> {
        let mut w = csv::Writer::from_writer(out);
        let mut header = vec!["time".to_string()];
        header.extend(sim.signal_names());
        w.write_record(&header)
            .map_err(|e| csv_error("writing the CSV header", e))?;
        let ids = sim.signals().ids().to_vec();
        Ok(Self {
            w,
            row: Vec::with_capacity(ids.len() + 1),
            ids,
        })
    }

    /// Writes the current values (floats in shortest round-trip form).
    pub fn row(&mut self, sim: &Simulation) -> Result<()> {
        self.row.clear();
        self.row.push(sim.time().to_string());
        self.row
            .extend(self.ids.iter().map(|&id| sim.signal(id).to_string()));
        self.w
            .write_record(&self.row)
            .map_err(|e| csv_error("writing a CSV row", e))
    }

    pub fn finish(mut self) -> Result<()> {
        self.w.flush().map_err(|cause| Error::Write {
            what: "flushing the CSV trace",
            cause,
        })
    }
}
