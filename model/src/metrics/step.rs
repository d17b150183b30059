//! Step-response metrics of one axis on one piecewise-constant segment (design §8, §15).
//!
//! The definitions are those of python-control's
//! `step_info(y − y0, t, yfinal = r − y0, SettlingTimeThreshold = 0.02, RiseTimeLimits = (0.1, 0.9))`
//! with y0 the first sample of the segment, evaluated on the samples themselves (no
//! interpolation), plus a steady-state error over the last 10 % of the segment. They are
//! accumulated sample by sample, so no trace has to be kept.

use serde::{Deserialize, Serialize};

use crate::error::ConfigError;
use crate::sim::check;

/// Below this |r − y0| (in the axis' unit, m) a segment is "no move": all metrics are `None`.
pub const NO_MOVE_THRESHOLD: f64 = 1e-6;
/// Settling band: |(y − y0)/(r − y0) − 1| < 2 % is inside.
pub const SETTLING_THRESHOLD: f64 = 0.02;
/// Rise-time levels as fractions of r − y0.
pub const RISE_LIMITS: (f64, f64) = (0.1, 0.9);
/// The steady-state error is taken over the last `1 − SSE_WINDOW_START` of the segment.
pub const SSE_WINDOW_START: f64 = 0.9;
/// Tolerance (s) for deciding whether a sample lies on a segment or window boundary, so that
/// grid times k·dt that land a few ulp beside a boundary are counted as on it.
pub const TIME_TOLERANCE: f64 = 1e-9;

/// Step metrics of one axis on one piecewise-constant segment (design §8).
///
/// Every field is `None` when |r − y0| < 1e-6 (the axis does not move in that segment) or when
/// no sample was pushed.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Default)]
pub struct StepInfo {
    /// Time (s) from the first sample at or past 10 % of r − y0 to the first sample at or past
    /// 90 %; `None` when 90 % is never reached.
    pub rise_time: Option<f64>,
    /// Time (s, from the segment start) of the first sample after the last one outside the 2 %
    /// band; the segment length when the last sample is outside (then `settled` is false).
    pub settling_time: Option<f64>,
    /// Largest excursion beyond r, in % of |r − y0| (0 when r is never passed).
    pub overshoot_pct: Option<f64>,
    /// Mean |r − y| (m) over the samples with t ≥ t_start + 0.9·(segment length).
    pub steady_state_error: Option<f64>,
    /// Whether the response ended inside the 2 % band. For an average over vehicles or runs:
    /// whether every one of them settled.
    pub settled: Option<bool>,
    /// The fraction of responses that settled: 1 or 0 for a single response, the share of
    /// vehicles (or of runs, design §8 last bullet) that settled in an average. In a standard
    /// deviation record, the standard deviation of that fraction.
    pub settled_fraction: Option<f64>,
}

/// Streaming step-metric accumulator for one segment [t_start, t_end] with constant target r.
///
/// Push the samples of the segment in time order (both end points included); samples outside
/// [t_start, t_end] (with a tolerance of [`TIME_TOLERANCE`]) are ignored. The first accepted
/// sample gives y0 and the time origin of `settling_time`. Plain data: no allocation, `Copy`.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct StepAccumulator {
    t_start: f64,
    t_end: f64,
    r: f64,
    /// (time, value) of the first accepted sample.
    first: Option<(f64, f64)>,
    /// First sample time at or past the 10 % level.
    t_lower: Option<f64>,
    /// First sample time at or past the 90 % level.
    t_upper: Option<f64>,
    /// Whether the latest sample was outside the settling band.
    last_outside: bool,
    /// Time of the first sample after the latest outside one (the settling candidate).
    settle_candidate: Option<f64>,
    /// max over samples of sign(r − y0)·(y − y0).
    peak: f64,
    /// Σ|r − y| and the sample count over the steady-state window.
    sse_sum: f64,
    sse_count: u64,
}

impl StepAccumulator {
    /// An accumulator for the segment [t_start, t_end] (s) with target `r`.
    pub fn new(t_start: f64, t_end: f64, r: f64) -> Self {
        Self {
            t_start,
            t_end,
            r,
            first: None,
            t_lower: None,
            t_upper: None,
            last_outside: false,
            settle_candidate: None,
            peak: 0.0,
            sse_sum: 0.0,
            sse_count: 0,
        }
    }

    /// The segment's target value.
    pub fn target(&self) -> f64 {
        self.r
    }

    /// The segment's start and end times (s).
    pub fn span(&self) -> (f64, f64) {
        (self.t_start, self.t_end)
    }

    /// Whether `t` lies on the segment (end points included, within [`TIME_TOLERANCE`]).
    pub fn contains(&self, t: f64) -> bool {
        t >= self.t_start - TIME_TOLERANCE && t <= self.t_end + TIME_TOLERANCE
    }

    /// Adds the sample y at time t (s). Samples must come in non-decreasing time order.
    pub fn push(&mut self, t: f64, y: f64) {
        if !self.contains(t) {
            return;
        }
        let (_, y0) = *self.first.get_or_insert((t, y));
        // The same expressions as python-control on yout = y − y0, InfValue = r − y0.
        let d = y - y0;
        let inf = self.r - y0;
        let sgn = sign(inf);
        if self.t_lower.is_none() && sgn * (d - RISE_LIMITS.0 * inf) >= 0.0 {
            self.t_lower = Some(t);
        }
        if self.t_upper.is_none() && sgn * (d - RISE_LIMITS.1 * inf) >= 0.0 {
            self.t_upper = Some(t);
        }
        let outside = (d / inf - 1.0).abs() >= SETTLING_THRESHOLD;
        if outside {
            self.settle_candidate = None;
        } else if self.last_outside || self.settle_candidate.is_none() {
            self.settle_candidate = Some(t);
        }
        self.last_outside = outside;
        self.peak = self.peak.max(sgn * d);
        let window = self.t_start + SSE_WINDOW_START * (self.t_end - self.t_start);
        if t >= window - TIME_TOLERANCE {
            self.sse_sum += (self.r - y).abs();
            self.sse_count += 1;
        }
    }

    /// The metrics of the samples pushed so far (see [`StepInfo`]).
    pub fn finish(&self) -> StepInfo {
        let Some((t0, y0)) = self.first else {
            return StepInfo::default();
        };
        let inf = self.r - y0;
        // A NaN y0 also counts as no move.
        if inf.abs() < NO_MOVE_THRESHOLD || inf.is_nan() {
            return StepInfo::default();
        }
        let rise_time = match (self.t_lower, self.t_upper) {
            (Some(lo), Some(hi)) => Some(hi - lo),
            _ => None,
        };
        let settled = !self.last_outside;
        let settling_time = match self.settle_candidate {
            Some(t) if settled => t - t0,
            _ => self.t_end - self.t_start,
        };
        let excess = self.peak.abs() - inf.abs();
        let overshoot_pct = if excess > 0.0 {
            (100.0 * excess / inf).abs()
        } else {
            0.0
        };
        let steady_state_error = (self.sse_count > 0).then(|| self.sse_sum / self.sse_count as f64);
        StepInfo {
            rise_time,
            settling_time: Some(settling_time),
            overshoot_pct: Some(overshoot_pct),
            steady_state_error,
            settled: Some(settled),
            settled_fraction: Some(if settled { 1.0 } else { 0.0 }),
        }
    }
}

/// numpy's sign: −1, 0 or +1.
fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Step metrics of a whole sampled response y(t) toward r, over the segment [t[0], t[last]]
/// (batch convenience over [`StepAccumulator`]). Empty input gives all `None`.
///
/// # Panics
/// When `t` and `y` differ in length.
pub fn step_info(t: &[f64], y: &[f64], r: f64) -> StepInfo {
    assert_eq!(
        t.len(),
        y.len(),
        "step_info: t has {} samples, y has {}",
        t.len(),
        y.len()
    );
    let (Some(&t_start), Some(&t_end)) = (t.first(), t.last()) else {
        return StepInfo::default();
    };
    let mut acc = StepAccumulator::new(t_start, t_end, r);
    for (&tk, &yk) in t.iter().zip(y) {
        acc.push(tk, yk);
    }
    acc.finish()
}

/// The vehicle average of step metrics (design §15): each figure the mean, `None` if any
/// vehicle's is `None`; `settled` true when every vehicle settled, `settled_fraction` the mean
/// of the vehicles' fractions. An empty list gives all `None`.
pub fn average(infos: &[StepInfo]) -> StepInfo {
    if infos.is_empty() {
        return StepInfo::default();
    }
    let mean = |f: fn(&StepInfo) -> Option<f64>| -> Option<f64> {
        let mut sum = 0.0;
        for info in infos {
            sum += f(info)?;
        }
        Some(sum / infos.len() as f64)
    };
    let settled = infos
        .iter()
        .try_fold(true, |all, i| i.settled.map(|s| all && s));
    StepInfo {
        rise_time: mean(|i| i.rise_time),
        settling_time: mean(|i| i.settling_time),
        overshoot_pct: mean(|i| i.overshoot_pct),
        steady_state_error: mean(|i| i.steady_state_error),
        settled,
        settled_fraction: mean(|i| i.settled_fraction),
    }
}

impl StepAccumulator {
    /// Checks an accumulator restored from a snapshot (design §10.4): it is the one of the
    /// segment [start, end] (s), its first sample lies in the segment at or before the last
    /// one, `t` (s), and every number it keeps is finite.
    pub fn check_restored(&self, start: f64, end: f64, t: f64) -> Result<(), ConfigError> {
        check::same("t_start", &self.t_start, &start)?;
        check::same("t_end", &self.t_end, &end)?;
        check::finite("r", self.r)?;
        let Some((t0, y0)) = self.first else {
            return Err(ConfigError::new(
                "first",
                "None",
                "must be the segment's first sample",
            ));
        };
        if !(self.contains(t0) && t0 <= t && y0.is_finite()) {
            return Err(ConfigError::new(
                "first",
                format!("({t0}, {y0})"),
                format!("must be a finite sample in [{start}, {t}] s"),
            ));
        }
        for (name, v) in [
            ("t_lower", self.t_lower),
            ("t_upper", self.t_upper),
            ("settle_candidate", self.settle_candidate),
        ] {
            if let Some(v) = v {
                if !(v >= t0 && v <= t) {
                    return Err(ConfigError::new(
                        name,
                        v,
                        format!("must be a sample time in [{t0}, {t}] s"),
                    ));
                }
            }
        }
        check::finite("peak", self.peak)?;
        check::nonnegative("sse_sum", self.sse_sum)
    }
}
