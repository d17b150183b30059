//! `quadform simulate`: one run, a CSV trace and the metrics.

use anyhow::Context;
use quadform_model::{Named, Preset, RunReport, Simulation};

use crate::cli::exit::{CliError, CliResult};
use crate::cli::SimulateArgs;
use quadform_tuner::setup::{self, Overrides};
use quadform_tuner::trace;

/// Splits `--set KEY=VALUE` arguments into (key, value) pairs.
pub fn settings(sets: &[String]) -> CliResult<Vec<(String, String)>> {
    sets.iter()
        .map(|kv| {
            kv.split_once('=')
                .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
                .ok_or_else(|| {
                    CliError::usage(format!(
                        "--set {kv}: expected KEY=VALUE, e.g. --set fuzzy.z.kp_max=2.5"
                    ))
                })
        })
        .collect()
}

pub fn run(args: &SimulateArgs) -> CliResult<()> {
    let overrides = Overrides {
        disturbance: args.scenario,
        controller: args.controller,
        reference: args.reference,
        seed: args.seed,
        duration: args.duration,
    };
    let scenario = setup::scenario(
        args.preset.unwrap_or(Preset::DEFAULT),
        args.config.as_deref(),
        &overrides,
        &settings(&args.set)?,
    )?;
    let every = trace::interval_steps(args.output_interval, scenario.sim.dt).ok_or_else(|| {
        CliError::usage(format!(
            "--output-interval = {}: must be a positive multiple of sim.dt = {} s",
            args.output_interval, scenario.sim.dt
        ))
    })?;
    let mut sim = Simulation::new(&scenario)?;

    let metrics = match args.out.as_deref() {
        None => trace::run_with_trace(&mut sim, every, None)?,
        Some(p) if p.as_os_str() == "-" => {
            let stdout = std::io::stdout();
            let mut lock = stdout.lock();
            trace::run_with_trace(&mut sim, every, Some(&mut lock))?
        }
        Some(p) => {
            let mut metrics = None;
            quadform_output::write_with(p, |w| -> quadform_tuner::error::Result<()> {
                metrics = Some(trace::run_with_trace(&mut sim, every, Some(w))?);
                Ok(())
            })
            .map_err(|e| match e {
                quadform_tuner::error::Error::Write { cause, .. } => {
                    CliError::Runtime(anyhow::anyhow!("writing {}: {cause}", p.display()))
                }
                other => other.into(),
            })?;
            metrics.ok_or_else(|| anyhow::anyhow!("no metrics"))?
        }
    };

    let report = RunReport::new(&scenario, metrics.clone()).to_json();
    if args.json {
        crate::outln!(
            "{}",
            serde_json::to_string_pretty(&report).context("encoding JSON")?
        )?;
    } else {
        let a = &metrics.aggregate;
        crate::outln!(
            "{} / {} / {}: formation RMSE x {:.4} y {:.4} z {:.4} m; MSE x {:.6} y {:.6} z {:.6} m²",
            scenario.disturbance.kind.name(),
            scenario.controller.name(),
            scenario.reference.kind.name(),
            a.rmse.x,
            a.rmse.y,
            a.rmse.z,
            a.mse.x,
            a.mse.y,
            a.mse.z
        )?;
        let z = &a.step.z;
        crate::outln!(
            "z step: rise {} s, settling {} s, overshoot {} %, steady-state error {} m",
            opt(z.rise_time),
            opt(z.settling_time),
            opt(z.overshoot_pct),
            opt(z.steady_state_error)
        )?;
        let f = &metrics.formation;
        crate::outln!(
            "formation: side RMS error {:.4} m, max {:.4} m, min distance {} m, near misses \
             {:.3} s in {} episodes",
            f.side_rms_error,
            f.side_max_error,
            opt(f.min_distance),
            f.near_miss_time,
            f.near_miss_episodes
        )?;
    }
    Ok(())
}

fn opt(v: Option<f64>) -> String {
    v.map_or_else(|| "—".to_string(), |v| format!("{v:.4}"))
}
