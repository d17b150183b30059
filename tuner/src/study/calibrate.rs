//! Calibration of the paper-level noise (design §7): the `disturbance.noise_scale` of a noisy
//! case at which the PID's formation z steady-state error, mean over seeds, meets a target
//! (the paper's Table 7: 1.0272 m for the noise case, Table 9: 0.7136 m for the wind case),
//! found by bisection.

use quadform_model::control::ControllerKind;
use quadform_model::disturbance::DisturbanceKind;
use quadform_model::{Named, Scenario, Simulation};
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

/// Finds the scale of `target` on `base` ([`bisect`] over [`sse_at`]).
pub fn calibrate(
    base: &Scenario,
    target: &Target,
    search: Search,
    progress: impl FnMut(&str),
) -> Result<Calibration> {
    let (kind, seeds) = (target.kind, &target.seeds);
    bisect(
        |scale| sse_at(base, kind, scale, seeds),
        target.sse,
        search,
        kind.name(),
        progress,
    )
}

/// The scale at which `error(scale)` (increasing in the scale; `None` = the loop failed) meets
/// `goal`: the bracket grows from [0, 1] by doubling until the error passes the goal (or
/// `max_scale`), then `iterations` bisection steps; of the final bracket's ends the one closer
/// to the goal that still flies is chosen (the error of a noisy closed loop is not continuous
/// in the scale at fine resolution). `progress` sees one line per step, headed by `name`.
pub fn bisect(
    mut error: impl FnMut(f64) -> Result<Option<f64>>,
    goal: f64,
    search: Search,
    name: &str,
    mut progress: impl FnMut(&str),
) -> Result<Calibration> {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    let mut hi_err = error(hi)?;
    while matches!(hi_err, Some(v) if v < goal) && hi < search.max_scale {
        lo = hi;
        hi *= 2.0;
        hi_err = error(hi)?;
        progress(&format!("{name}: scale {hi} → SSE {hi_err:?}"));
    }
    for _ in 0..search.iterations {
        let mid = 0.5 * (lo + hi);
        match error(mid)? {
            Some(v) if v < goal => lo = mid,
            _ => hi = mid,
        }
        progress(&format!("{name}: bracket [{lo}, {hi}]"));
    }
    let at_lo = error(lo)?;
    let at_hi = error(hi)?;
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

#[cfg(test)]
mod tests {
    use super::*;

    const SEARCH: Search = Search {
        iterations: 20,
        max_scale: 512.0,
    };

    #[test]
    fn bisection_finds_the_closed_form_root_of_a_monotone_error() {
        // error(s) = 0.1 s² meets 2.5 at s = 5 exactly (closed form).
        let c = bisect(|s| Ok(Some(0.1 * s * s)), 2.5, SEARCH, "test", |_| {}).unwrap();
        assert!((c.scale - 5.0).abs() < 8.0 / (1 << 20) as f64, "{c:?}");
        let [(lo, _), (hi, _)] = c.bracket;
        assert!(lo < 5.0 && 5.0 <= hi, "{c:?}");
        assert_eq!(
            hi - lo,
            4.0 / (1 << 20) as f64,
            "bracket [4, 8] halved 20 times"
        );
    }

    #[test]
    fn bisection_keeps_the_end_that_flies_and_reports_none_when_neither_does() {
        // Above 3 the loop fails: the bracket closes on 3 from below.
        let f = |s: f64| Ok((s < 3.0).then_some(s));
        let c = bisect(f, 10.0, SEARCH, "test", |_| {}).unwrap();
        assert!(c.scale < 3.0 && 3.0 - c.scale < 1e-5, "{c:?}");
        assert_eq!(c.bracket[1].1, None);
        assert!(bisect(|_| Ok(None), 1.0, SEARCH, "test", |_| {}).is_err());
    }

    #[test]
    fn calibration_on_a_short_case_brackets_its_target() {
        // A small real case: 4 s of the noise case, one seed, 6 steps. The returned bracket
        // must straddle the target, checked by rerunning its ends independently of the search.
        let mut base = quadform_model::Preset::Paper.scenario().unwrap();
        base.duration = 4.0;
        let target = Target {
            kind: DisturbanceKind::Noise,
            sse: 0.5,
            seeds: vec![3],
        };
        let search = Search {
            iterations: 6,
            max_scale: 64.0,
        };
        let mut lines = 0;
        let c = calibrate(&base, &target, search, |_| lines += 1).unwrap();
        assert!(lines >= 6);
        let [(lo, at_lo), (hi, at_hi)] = c.bracket;
        assert_eq!(
            sse_at(&base, target.kind, lo, &target.seeds).unwrap(),
            at_lo
        );
        assert_eq!(
            sse_at(&base, target.kind, hi, &target.seeds).unwrap(),
            at_hi
        );
        assert!(at_lo.is_some_and(|v| v < target.sse), "{c:?}");
        assert!(at_hi.is_none_or(|v| v >= target.sse), "{c:?}");
        assert!(c.scale == lo || c.scale == hi);
    }
}
