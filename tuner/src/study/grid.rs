//! The paper study's grid of simulations, run in parallel, deterministically.

use std::path::Path;

use indicatif::{ProgressBar, ProgressStyle};
use quadform_model::control::ControllerKind;
use quadform_model::disturbance::DisturbanceKind;
use quadform_model::metrics::Metrics;
use quadform_model::reference::ReferenceKind;
use quadform_model::signals::{SignalId, VehicleQuantity};
use quadform_model::{Named, Scenario, Simulation};
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::trace::{self, CsvTrace};

/// The three disturbance cases of the paper, in its order.
pub const SCENARIOS: [DisturbanceKind; 3] = [
    DisturbanceKind::Nominal,
    DisturbanceKind::Noise,
    DisturbanceKind::Wind,
];
/// The two controllers compared.
pub const CONTROLLERS: [ControllerKind; 2] = [ControllerKind::Pid, ControllerKind::Fuzzy];

/// One simulation of the grid.
#[derive(Debug, Clone)]
pub struct RunSpec {
    /// The disturbance case's name.
    pub scenario: &'static str,
    /// The controller's name.
    pub controller: &'static str,
    pub seed: u64,
    pub config: Scenario,
}

/// Time series kept for the plots (at the output interval).
#[derive(Debug, Clone, Default)]
pub struct PlotSeries {
    pub t: Vec<f64>,
    /// [vehicle][sample] = (x, y, z).
    pub position: Vec<Vec<[f64; 3]>>,
    /// Formation target r_i.
    pub target: Vec<Vec<[f64; 3]>>,
    /// Pair distances |p_i − p_j| in pair order (12, 13, 23, …).
    pub pairs: Vec<Vec<f64>>,
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct RunResult {
    pub spec: RunSpec,
    pub metrics: Metrics,
    pub series: PlotSeries,
}

/// Builds the grid: nominal once, the noisy cases for every seed, both controllers, the step
/// reference. `noise_scale` = (noise case, wind case) scales of the paper-level noise.
pub fn grid(
    base: &Scenario,
    seeds: &[u64],
    noise_scale: Option<(f64, f64)>,
) -> Result<Vec<RunSpec>> {
    let mut specs = Vec::new();
    for kind in SCENARIOS {
        let seeds_here: &[u64] = if kind == DisturbanceKind::Nominal {
            &seeds[..1]
        } else {
            seeds
        };
        for &seed in seeds_here {
            for controller in CONTROLLERS {
                let mut s = base.clone();
                s.disturbance.kind = kind;
                s.controller = controller;
                s.reference.kind = ReferenceKind::Step;
                s.seed = seed;
                if let Some((noise, wind)) = noise_scale {
                    match kind {
                        DisturbanceKind::Noise => s.disturbance.noise_scale = noise,
                        DisturbanceKind::Wind => s.disturbance.noise_scale = wind,
                        _ => {}
                    }
                }
                s.validate()?;
                specs.push(RunSpec {
                    scenario: kind.name(),
                    controller: controller.name(),
                    seed,
                    config: s,
                });
            }
        }
    }
    Ok(specs)
}

/// Runs every spec in parallel (results in spec order), writing one CSV per run into
/// `traces_dir` when given.
pub fn run_all(
    specs: &[RunSpec],
    every: u64,
    traces_dir: Option<&Path>,
    quiet: bool,
) -> Result<Vec<RunResult>> {
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(specs.len() as u64)
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} runs {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let results: Vec<Result<RunResult>> = specs
        .par_iter()
        .map(|spec| {
            let r = run_one(spec, every, traces_dir);
            bar.inc(1);
            bar.set_message(format!(
                "{}/{} seed {}",
                spec.scenario, spec.controller, spec.seed
            ));
            r
        })
        .collect();
    bar.finish_and_clear();
    results.into_iter().collect()
}

fn run_one(spec: &RunSpec, every: u64, traces_dir: Option<&Path>) -> Result<RunResult> {
    let mut sim = Simulation::new(&spec.config)?;
    let n = sim.vehicles();
    let mut tr = PlotSeries {
        position: vec![Vec::new(); n],
        target: vec![Vec::new(); n],
        pairs: vec![Vec::new(); n * (n - 1) / 2],
        ..Default::default()
    };
    let axes = [0u8, 1, 2];
    let pos_ids: Vec<_> = (0..n)
        .map(|i| axes.map(|a| SignalId::Vehicle(i, VehicleQuantity::State(a))))
        .collect();
    let ref_ids: Vec<_> = (0..n)
        .map(|i| axes.map(|a| SignalId::Vehicle(i, VehicleQuantity::Reference(a))))
        .collect();
    let mut collect = |s: &Simulation| {
        tr.t.push(s.time());
        for i in 0..n {
            tr.position[i].push(pos_ids[i].map(|id| s.signal(id)));
            tr.target[i].push(ref_ids[i].map(|id| s.signal(id)));
        }
        let mut k = 0;
        for i in 0..n {
            for j in i + 1..n {
                let (a, b) = (
                    tr.position[i].last().copied().unwrap_or_default(),
                    tr.position[j].last().copied().unwrap_or_default(),
                );
                tr.pairs[k].push(
                    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt(),
                );
                k += 1;
            }
        }
    };
    let label = format!("{} {} seed {}", spec.scenario, spec.controller, spec.seed);
    let metrics = match traces_dir {
        Some(dir) => {
            let path = dir.join(format!(
                "{}_{}_seed{}.csv",
                spec.scenario, spec.controller, spec.seed
            ));
            let mut metrics = None;
            quadform_output::write_with(&path, |w| -> Result<()> {
                let mut csv = CsvTrace::new(w, &sim)?;
                let m = trace::run_sampled(&mut sim, every, |s| {
                    collect(s);
                    csv.row(s)
                })
                .map_err(|e| with_label(e, &label))?;
                csv.finish()?;
                metrics = Some(m);
                Ok(())
            })?;
            metrics.ok_or_else(|| Error::Runtime(format!("run {label}: no metrics")))?
        }
        None => trace::run_sampled(&mut sim, every, |s| {
            collect(s);
            Ok(())
        })
        .map_err(|e| with_label(e, &label))?,
    };
    Ok(RunResult {
        spec: spec.clone(),
        metrics,
        series: tr,
    })
}

fn with_label(e: Error, label: &str) -> Error {
    match e {
        Error::Sim(m) => Error::Sim(format!("run {label}: {m}")),
        other => other,
    }
}
