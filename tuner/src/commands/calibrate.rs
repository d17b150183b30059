//! `quadform calibrate`: finds the `noise.scale` of the `noise-paper` and `wind-paper`
//! presets (SPEC §7) by bisection, so that the PID's formation z steady-state error matches
//! the paper (Table 7: 1.0272 m; Table 9: 0.7136 m), mean over seeds 1..5.

use quadform_model::{Scenario, Simulation};
use rayon::prelude::*;

use crate::cli::CalibrateArgs;
use crate::error::{CliError, CliResult};
use crate::presets;

/// Mean PID formation z SSE over `seeds` at `scale`; None when any vehicle is lost or grounded.
fn sse_at(base: &Scenario, kind: &str, scale: f64, seeds: &[u64]) -> CliResult<Option<f64>> {
    let runs: Vec<CliResult<Option<f64>>> = seeds
        .par_iter()
        .map(|&seed| {
            let mut s = base.clone();
            s.set("controller", "\"pid\"")?;
            s.set("disturbance.kind", &format!("\"{kind}\""))?;
            s.set("disturbance.noise_scale", &format!("{scale:?}"))?;
            s.set("seed", &seed.to_string())?;
            let mut sim = Simulation::new(&s)?;
            let Ok(m) = sim.run() else { return Ok(None) };
            if (0..sim.vehicles()).any(|i| sim.vehicle(i).grounded) {
                return Ok(None);
            }
            Ok(m.aggregate.step.z.steady_state_error)
        })
        .collect();
    let mut sum = 0.0;
    for r in runs {
        match r? {
            Some(v) if v.is_finite() => sum += v,
            _ => return Ok(None),
        }
    }
    Ok(Some(sum / seeds.len() as f64))
}

pub fn run(args: &CalibrateArgs) -> CliResult<()> {
    let base = presets::preset(crate::cli::PresetName::Paper)?;
    let seeds: Vec<u64> = (1..=5).collect();
    for (kind, target) in [("noise", 1.0272), ("wind", 0.7136)] {
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        // Grow the bracket until the SSE passes the target or the loop fails.
        let mut hi_sse = sse_at(&base, kind, hi, &seeds)?;
        while matches!(hi_sse, Some(v) if v < target) && hi < args.max_scale {
            lo = hi;
            hi *= 2.0;
            hi_sse = sse_at(&base, kind, hi, &seeds)?;
            eprintln!("{kind}: scale {hi} → SSE {hi_sse:?}");
        }
        for _ in 0..args.iterations {
            let mid = 0.5 * (lo + hi);
            match sse_at(&base, kind, mid, &seeds)? {
                Some(v) if v < target => lo = mid,
                _ => hi = mid,
            }
            eprintln!("{kind}: bracket [{lo}, {hi}]");
        }
        let found = sse_at(&base, kind, lo, &seeds)?
            .ok_or_else(|| CliError::Runtime(anyhow::anyhow!("{kind}: no stable scale found")))?;
        let reached = (found - target).abs() <= 0.01 * target;
        println!(
            "{kind}-paper: noise_scale = {lo:.6} gives PID z SSE {found:.4} m (target {target} m){}",
            if reached { "" } else { " — the largest scale that keeps every vehicle airborne and finite" }
        );
    }
    Ok(())
}
