//! Calibration of the paper-level noise (design §7): the `disturbance.noise_scale` of a noisy
//! case at which the PID's formation z steady-state error, mean over seeds, meets a target
//! (the paper's Table 7: 1.0272 m for the noise case, Table 9: 0.7136 m for the wind case),
//! found by bisection.

use quadform_model::control::ControllerKind;
use quadform_model::disturbance::DisturbanceKind;
use quadform_model::{Scenario, Simulation};
use rayon::prelude::*;

use crate::error::{Error, Result};

/// What a calibration is fitted to.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    pub kind: DisturbanceKind,
    /// The PID formation z steady-state error to meet, m.
    pub sse: f64,
    pub seeds: Vec<u64>,
}

/// The paper's two targets, seeds 1..5.
pub fn paper_targets() -> [Target; 2] {
    let seeds: Vec<u64> = (1..=5).collect();
    [
        Target {
            kind: DisturbanceKind::Noise,
            sse: 1.0272,
            seeds: seeds.clone(),
        },
        Target {
            kind: DisturbanceKind::Wind,
            sse: 0.7136,
            seeds,
        },
    ]
}

/// Bisection settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Search {
    /// Bisection steps after the bracket is found.
    pub iterations: u32,
    /// Largest scale the bracket may grow to.
    pub max_scale: f64,
}

/// A calibration's result: the chosen scale and the final bracket with its errors (`None` for a
/// scale at which a vehicle was lost or stayed grounded).
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    pub scale: f64,
    /// The error at `scale`, m.
    pub sse: f64,
    pub bracket: [(f64, Option<f64>); 2],
}

/// Mean PID formation z steady-state error over `seeds` at `scale`; `None` when any vehicle is
/// lost or grounded.
pub fn sse_at(
    base: &Scenario,
    kind: DisturbanceKind,
    scale: f64,
    seeds: &[u64],
) -> Result<Option<f64>> {
    let runs: Vec<Result<Option<f64>>> = seeds
        .par_iter()
        .map(|&seed| {
            let mut s = base.clone();
            s.controller = ControllerKind::Pid;
            s.disturbance.kind = kind;
            s.disturbance.noise_scale = scale;
            s.seed = seed;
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

/// Finds the scale of `target` on `base`: the bracket grows from [0, 1] by doubling until the
/// error passes the target (or `max_scale`), then `iterations` bisection steps; of the final
/// bracket's ends the one closer to the target that still flies is chosen (the error of a
/// noisy closed loop is not continuous in the scale at fine resolution). `progress` sees each
/// step's line.
pub fn calibrate(
    base: &Scenario,
    target: &Target,
    search: Search,
    mut progress: impl FnMut(&str),
) -> Result<Calibration> {
    let (kind, goal, seeds) = (target.kind, target.sse, &target.seeds);
    let name = kind_name(kind);
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    let mut hi_sse = sse_at(base, kind, hi, seeds)?;
    while matches!(hi_sse, Some(v) if v < goal) && hi < search.max_scale {
        lo = hi;
        hi *= 2.0;
        hi_sse = sse_at(base, kind, hi, seeds)?;
        progress(&format!("{name}: scale {hi} → SSE {hi_sse:?}"));
    }
    for _ in 0..search.iterations {
        let mid = 0.5 * (lo + hi);
        match sse_at(base, kind, mid, seeds)? {
            Some(v) if v < goal => lo = mid,
            _ => hi = mid,
        }
        progress(&format!("{name}: bracket [{lo}, {hi}]"));
    }
    let at_lo = sse_at(base, kind, lo, seeds)?;
    let at_hi = sse_at(base, kind, hi, seeds)?;
    let (scale, sse) = match (at_lo, at_hi) {
        (Some(a), Some(b)) if (b - goal).abs() < (a - goal).abs() => (hi, b),
        (Some(a), _) => (lo, a),
        (None, Some(b)) => (hi, b),
        (None, None) => return Err(Error::Runtime(format!("{name}: no stable scale found"))),
    };
    Ok(Calibration {
        scale,
        sse,
        bracket: [(lo, at_lo), (hi, at_hi)],
    })
}

fn kind_name(kind: DisturbanceKind) -> &'static str {
    quadform_model::Named::name(kind)
}
