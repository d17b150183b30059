//! Running a simulation while writing its signals as CSV rows (SPEC §14).

use std::io::Write;

use anyhow::Context;
use quadform_model::metrics::Metrics;
use quadform_model::{SimError, Simulation};

use crate::error::{CliError, CliResult};

/// Output interval in physics steps; errors name `--output-interval`.
pub fn interval_steps(interval: f64, dt: f64) -> CliResult<u64> {
    let ratio = interval / dt;
    if !(interval.is_finite() && interval > 0.0)
        || (ratio - ratio.round()).abs() > 1e-6
        || ratio.round() < 1.0
    {
        return Err(CliError::usage(format!(
            "--output-interval = {interval}: must be a positive multiple of sim.dt = {dt} s"
        )));
    }
    Ok(ratio.round() as u64)
}

/// Runs `sim` to its duration, calling `on_sample` at t = 0 and every `every` physics steps
/// (and at the end when the duration is not a multiple). Returns the metrics.
pub fn run_sampled(
    sim: &mut Simulation,
    every: u64,
    mut on_sample: impl FnMut(&Simulation) -> CliResult<()>,
) -> CliResult<Metrics> {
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
        sim.step_to(t).map_err(runtime)?;
    }
    Ok(sim.metrics())
}

/// Runs `sim` to its duration, writing `time` and every signal each `every` physics steps
/// (the t = 0 row included) to `out` when given. Returns the metrics.
pub fn run_with_trace(
    sim: &mut Simulation,
    every: u64,
    out: Option<&mut dyn Write>,
) -> CliResult<Metrics> {
    let Some(out) = out else {
        sim.run().map_err(runtime)?;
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
    ids: Vec<quadform_model::signals::SignalId>,
    row: Vec<String>,
}

impl<'w> CsvTrace<'w> {
    pub fn new(out: &'w mut dyn Write, sim: &Simulation) -> CliResult<Self> {
        let mut w = csv::Writer::from_writer(out);
        let mut header = vec!["time".to_string()];
        header.extend(sim.signal_names());
        w.write_record(&header).context("writing the CSV header")?;
        let ids = sim.signals().ids().to_vec();
        Ok(Self {
            w,
            row: Vec::with_capacity(ids.len() + 1),
            ids,
        })
    }

    /// Writes the current values (floats in shortest round-trip form).
    pub fn row(&mut self, sim: &Simulation) -> CliResult<()> {
        self.row.clear();
        self.row.push(sim.time().to_string());
        self.row
            .extend(self.ids.iter().map(|&id| sim.signal(id).to_string()));
        self.w
            .write_record(&self.row)
            .context("writing a CSV row")?;
        Ok(())
    }

    pub fn finish(mut self) -> CliResult<()> {
        self.w.flush().context("flushing the CSV trace")?;
        Ok(())
    }
}

fn runtime(e: SimError) -> CliError {
    CliError::Runtime(anyhow::anyhow!(e))
}
