//! Streaming formation-geometry and control-effort accumulators (design §8, §15).

use nalgebra::{Vector3, Vector4};
use serde::{Deserialize, Serialize};

use super::integral::TrapezoidIntegral;
use crate::error::ConfigError;
use crate::sim::check;

/// One vehicle pair (i < j, 0-based) with its nominal distance |ΔP_i − ΔP_j| (m) and the
/// trapezoid integral of its squared distance error (m²·s).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
struct Pair {
    i: usize,
    j: usize,
    nominal: f64,
    squared_error: TrapezoidIntegral,
}

/// Pair-distance errors, minimum separation and formation keeping of the followers.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub(crate) struct FormationAccumulator {
    pairs: Vec<Pair>,
    /// Largest |pair error| (m) seen so far (0 before any pair sample).
    max_error: f64,
    /// Smallest inter-vehicle distance (m) seen so far; `None` without pairs or samples.
    min_distance: Option<f64>,
    /// Σ over samples of |p_i − setpoint_i|² (m²), one entry per follower (vehicles 2..N).
    keeping_sum: Vec<f64>,
    samples: u64,
    /// Pair distance below which a sample is a near miss, m.
    near_miss_distance: f64,
    /// (t, whether some pair was closer than `near_miss_distance`) of the latest sample.
    near_miss_held: Option<(f64, bool)>,
    /// Time with some pair closer than `near_miss_distance`, each sample held until the next, s.
    near_miss_time: f64,
    /// Near-miss episodes: samples that are near misses after one that is not (or first).
    near_miss_episodes: u64,
}

impl FormationAccumulator {
    /// Accumulators for the vehicles with slot offsets `offsets` (ΔP_i, m; vehicle 1 = leader).
    pub(crate) fn new(offsets: &[Vector3<f64>]) -> Self {
        let n = offsets.len();
        let mut pairs = Vec::with_capacity(n * n.saturating_sub(1) / 2);
        for i in 0..n {
            for j in i + 1..n {
                let nominal = (offsets[i] - offsets[j]).norm();
                pairs.push(Pair {
                    i,
                    j,
                    nominal,
                    squared_error: TrapezoidIntegral::new(),
                });
            }
        }
        Self {
            pairs,
            max_error: 0.0,
            min_distance: None,
            keeping_sum: vec![0.0; n.saturating_sub(1)],
            samples: 0,
            near_miss_distance: 0.3,
            near_miss_held: None,
            near_miss_time: 0.0,
            near_miss_episodes: 0,
        }
    }

    /// Sets the near-miss distance (m); before any sample.
    pub(crate) fn set_near_miss_distance(&mut self, d: f64) {
        self.near_miss_distance = d;
    }

    pub(crate) fn push(&mut self, t: f64, position: &[Vector3<f64>], setpoint: &[Vector3<f64>]) {
        let mut near = false;
        for pair in &mut self.pairs {
            let distance = (position[pair.i] - position[pair.j]).norm();
            let error = distance - pair.nominal;
            pair.squared_error.push(t, error * error);
            self.max_error = self.max_error.max(error.abs());
            self.min_distance = Some(self.min_distance.map_or(distance, |m| m.min(distance)));
            near |= distance < self.near_miss_distance;
        }
        match self.near_miss_held {
            Some((t_prev, was_near)) => {
                if was_near {
                    self.near_miss_time += t - t_prev;
                }
                self.near_miss_episodes = self
                    .near_miss_episodes
                    .saturating_add(u64::from(near && !was_near));
            }
            None => self.near_miss_episodes = u64::from(near),
        }
        self.near_miss_held = Some((t, near));
        for (k, sum) in self.keeping_sum.iter_mut().enumerate() {
            *sum += (position[k + 1] - setpoint[k + 1]).norm_squared();
        }
        self.samples = self.samples.saturating_add(1);
    }

    /// sqrt(mean over pairs of the trapezoid time-mean of the squared pair error) (m); 0
    /// without pairs.
    pub(crate) fn side_rms_error(&self) -> f64 {
        if self.pairs.is_empty() {
            return 0.0;
        }
        let sum: f64 = self.pairs.iter().map(|p| p.squared_error.mean()).sum();
        (sum / self.pairs.len() as f64).sqrt()
    }

    pub(crate) fn side_max_error(&self) -> f64 {
        self.max_error
    }

    pub(crate) fn min_distance(&self) -> Option<f64> {
        self.min_distance
    }

    /// Time (s) with some pair closer than the near-miss distance, and the episodes.
    pub(crate) fn near_miss(&self) -> (f64, u64) {
        (self.near_miss_time, self.near_miss_episodes)
    }

    /// RMS over samples of each follower's distance to its setpoint (m); 0 before any sample.
    pub(crate) fn keeping_rmse(&self) -> Vec<f64> {
        let count = self.samples.max(1) as f64;
        self.keeping_sum
            .iter()
            .map(|s| (s / count).sqrt())
            .collect()
    }
}

/// Motor-saturation share, QP fallbacks and ∫Σω² dt of the whole formation.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub(crate) struct EffortAccumulator {
    w_min: f64,
    w_max: f64,
    /// (t, Σ over vehicles and motors of ω²) of the latest sample: the hold from t onward.
    held: Option<(f64, f64)>,
    /// Σ over steps of Σω²·(t_{k+1} − t_k) (rad²/s).
    energy: f64,
    saturated_samples: u64,
    samples: u64,
    qp_fallbacks: u64,
}

impl EffortAccumulator {
    /// Motor bounds `w_min`, `w_max` (rad/s).
    pub(crate) fn new(w_min: f64, w_max: f64) -> Self {
        Self {
            w_min,
            w_max,
            held: None,
            energy: 0.0,
            saturated_samples: 0,
            samples: 0,
            qp_fallbacks: 0,
        }
    }

    pub(crate) fn push(&mut self, t: f64, motors: &[Vector4<f64>]) {
        let tolerance = 1e-6 * self.w_max;
        let mut squares = 0.0;
        let mut saturated = false;
        for w in motors.iter().flat_map(|m| m.iter()) {
            squares += w * w;
            saturated |= *w <= self.w_min + tolerance || *w >= self.w_max - tolerance;
        }
        if let Some((t_prev, held)) = self.held {
            self.energy += held * (t - t_prev);
        }
        self.held = Some((t, squares));
        self.saturated_samples = self.saturated_samples.saturating_add(u64::from(saturated));
        self.samples = self.samples.saturating_add(1);
    }

    pub(crate) fn count_qp_fallbacks(&mut self, n: u64) {
        self.qp_fallbacks = self.qp_fallbacks.saturating_add(n);
    }

    pub(crate) fn set_qp_fallbacks(&mut self, total: u64) {
        self.qp_fallbacks = total;
    }

    pub(crate) fn saturation_fraction(&self) -> f64 {
        if self.samples == 0 {
            0.0
        } else {
            self.saturated_samples as f64 / self.samples as f64
        }
    }

    pub(crate) fn qp_fallbacks(&self) -> u64 {
        self.qp_fallbacks
    }

    pub(crate) fn energy(&self) -> f64 {
        self.energy
    }
}

impl FormationAccumulator {
    /// Checks an accumulator restored from a snapshot (design §10.4) against a fresh one of
    /// the same formation, its last sample at `t` (s): the formation's pairs, finite sums.
    pub(crate) fn check_restored(&self, fresh: &Self, t: f64) -> Result<(), ConfigError> {
        check::count("pairs", self.pairs.len(), fresh.pairs.len())?;
        for (k, (p, f)) in self.pairs.iter().zip(&fresh.pairs).enumerate() {
            let field = |name: &str| format!("pairs[{k}].{name}");
            check::same(&field("i"), &p.i, &f.i)?;
            check::same(&field("j"), &p.j, &f.j)?;
            check::same(&field("nominal"), &p.nominal, &f.nominal)?;
            p.squared_error
                .check_restored(t, true)
                .map_err(|e| e.within(&field("squared_error")))?;
        }
        check::nonnegative("max_error", self.max_error)?;
        match (self.min_distance, self.pairs.is_empty()) {
            (None, true) => {}
            (Some(d), false) => check::nonnegative("min_distance", d)?,
            (d, _) => {
                return Err(ConfigError::new(
                    "min_distance",
                    format!("{d:?}"),
                    "must be set exactly when there are pairs",
                ))
            }
        }
        check::count(
            "keeping_sum",
            self.keeping_sum.len(),
            fresh.keeping_sum.len(),
        )?;
        for (k, s) in self.keeping_sum.iter().enumerate() {
            check::nonnegative(&format!("keeping_sum[{k}]"), *s)?;
        }
        if self.samples == 0 {
            return Err(ConfigError::new("samples", 0, "must be at least 1"));
        }
        check::same(
            "near_miss_distance",
            &self.near_miss_distance,
            &fresh.near_miss_distance,
        )?;
        check::nonnegative("near_miss_time", self.near_miss_time)?;
        match self.near_miss_held {
            Some((th, _)) if th == t => Ok(()),
            other => Err(ConfigError::new(
                "near_miss_held",
                format!("{other:?}"),
                format!("must be the sample at t = {t} s"),
            )),
        }
    }
}

impl EffortAccumulator {
    /// Checks an accumulator restored from a snapshot (design §10.4) against a fresh one of
    /// the same scenario, its last sample at `t` (s).
    pub(crate) fn check_restored(&self, fresh: &Self, t: f64) -> Result<(), ConfigError> {
        check::same("w_min", &self.w_min, &fresh.w_min)?;
        check::same("w_max", &self.w_max, &fresh.w_max)?;
        match self.held {
            Some((th, squares)) if th == t && squares.is_finite() && squares >= 0.0 => {}
            other => {
                return Err(ConfigError::new(
                    "held",
                    format!("{other:?}"),
                    format!("must be the sample at t = {t} s, finite and >= 0"),
                ))
            }
        }
        check::nonnegative("energy", self.energy)?;
        if self.samples == 0 || self.saturated_samples > self.samples {
            return Err(ConfigError::new(
                "saturated_samples",
                format!("{} of {}", self.saturated_samples, self.samples),
                "must be at most the samples, of which there is at least one",
            ));
        }
        Ok(())
    }
}
