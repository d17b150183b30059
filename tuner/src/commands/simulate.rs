//! `quadform simulate`: one run, a CSV trace and the metrics.

use quadform_model::Named;
use std::fs::File;
use std::io::{BufWriter, Write};

use anyhow::Context;
use quadform_model::Simulation;
use serde_json::json;

use crate::cli::{ControllerName, ReferenceName, SimulateArgs};
use crate::error::CliResult;
use crate::plan;
use crate::trace;

pub fn run(args: &SimulateArgs) -> CliResult<()> {
    let mut flags: Vec<(&str, String)> = Vec::new();
    if let Some(s) = args.scenario {
        flags.push(("disturbance.kind", format!("\"{}\"", s.key())));
    }
    if let Some(c) = args.controller {
        flags.push(("controller", format!("\"{}\"", controller_key(c))));
    }
    if let Some(r) = args.reference {
        flags.push(("reference.kind", format!("\"{}\"", reference_key(r))));
    }
    if let Some(seed) = args.seed {
        flags.push(("seed", seed.to_string()));
    }
    if let Some(d) = args.duration {
        flags.push(("duration", format!("{d:?}")));
    }
    let scenario = plan::scenario(args.config.as_deref(), args.preset, &flags, &args.set)?;
    let every = trace::interval_steps(args.output_interval, scenario.sim.dt)?;
    let mut sim = Simulation::new(&scenario)?;

    let metrics = match args.out.as_deref() {
        None => trace::run_with_trace(&mut sim, every, None)?,
        Some(p) if p.as_os_str() == "-" => {
            let stdout = std::io::stdout();
            let mut lock = stdout.lock();
            trace::run_with_trace(&mut sim, every, Some(&mut lock))?
        }
        Some(p) => {
            let f = File::create(p).with_context(|| format!("creating {}", p.display()))?;
            let mut w = BufWriter::new(f);
            let m = trace::run_with_trace(&mut sim, every, Some(&mut w))?;
            w.flush()
                .with_context(|| format!("writing {}", p.display()))?;
            m
        }
    };

    let report = json!({
        "scenario": scenario.disturbance.kind,
        "controller": scenario.controller,
        "reference": scenario.reference.kind,
        "seed": scenario.seed,
        "duration": scenario.duration,
        "uavs": metrics.uavs,
        "aggregate": metrics.aggregate,
        "formation": metrics.formation,
        "effort": metrics.effort,
    });
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&report).context("encoding JSON")?
        );
    } else {
        let a = &metrics.aggregate;
        println!(
            "{} / {} / {}: formation RMSE x {:.4} y {:.4} z {:.4} m; MSE x {:.6} y {:.6} z {:.6} m²",
            scenario.disturbance.kind.name(),
            scenario.controller.name(),
            reference_name(&scenario),
            a.rmse.x,
            a.rmse.y,
            a.rmse.z,
            a.mse.x,
            a.mse.y,
            a.mse.z
        );
        let z = &a.step.z;
        println!(
            "z step: rise {} s, settling {} s, overshoot {} %, steady-state error {} m",
            opt(z.rise_time),
            opt(z.settling_time),
            opt(z.overshoot_pct),
            opt(z.steady_state_error)
        );
        let f = &metrics.formation;
        println!(
            "formation: side RMS error {:.4} m, max {:.4} m, min distance {} m",
            f.side_rms_error,
            f.side_max_error,
            opt(f.min_distance)
        );
    }
    Ok(())
}

fn opt(v: Option<f64>) -> String {
    v.map_or_else(|| "—".to_string(), |v| format!("{v:.4}"))
}

fn controller_key(c: ControllerName) -> &'static str {
    match c {
        ControllerName::Pid => "pid",
        ControllerName::Fuzzy => "fuzzy",
    }
}

fn reference_key(r: ReferenceName) -> &'static str {
    match r {
        ReferenceName::Step => "step",
        ReferenceName::Waypoints => "waypoints",
        ReferenceName::Circle => "circle",
    }
}

fn reference_name(s: &quadform_model::Scenario) -> String {
    serde_json::to_value(s.reference.kind)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}
