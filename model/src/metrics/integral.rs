//! Streaming time integrals by the trapezoid rule.

use serde::{Deserialize, Serialize};

use crate::error::ConfigError;

/// Streaming ∫ v dt by the trapezoid rule on the pushed samples (variable spacing allowed).
///
/// Samples must come in non-decreasing time order; a repeated time adds nothing but replaces
/// the latest value. Plain data: no allocation, `Copy`.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Default)]
pub struct TrapezoidIntegral {
    /// (t0, latest t, latest v); `None` before the first sample.
    state: Option<(f64, f64, f64)>,
    integral: f64,
}

impl TrapezoidIntegral {
    /// An empty integral.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds the sample v at time t (s).
    pub fn push(&mut self, t: f64, v: f64) {
        match &mut self.state {
            None => self.state = Some((t, t, v)),
            Some((_, t_prev, v_prev)) => {
                self.integral += 0.5 * (*v_prev + v) * (t - *t_prev);
                *t_prev = t;
                *v_prev = v;
            }
        }
    }

    /// ∫ v dt (unit of v · s) from the first to the latest sample; 0 before two samples.
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// The time span (s) from the first to the latest sample; 0 when empty.
    pub fn span(&self) -> f64 {
        self.state.map_or(0.0, |(t0, t, _)| t - t0)
    }

    /// The latest value pushed, if any.
    pub fn last(&self) -> Option<f64> {
        self.state.map(|(_, _, v)| v)
    }

    /// The time mean (1/(t − t0)) ∫_{t0}^{t} v dt over the pushed samples; while they span no
    /// time (a single sample) the latest value itself; 0 when empty.
    pub fn mean(&self) -> f64 {
        match self.state {
            None => 0.0,
            Some((t0, t, v)) => {
                let span = t - t0;
                if span > 0.0 {
                    self.integral / span
                } else {
                    v
                }
            }
        }
    }
}

impl TrapezoidIntegral {
    /// Checks an integral restored from a snapshot (design §10.4) that was given a sample at
    /// t = 0 and at every sample since, the latest at `t` (s): it spans [0, t] with finite
    /// values (not negative ones when `nonnegative`, for an integral of squares).
    pub fn check_restored(&self, t: f64, nonnegative: bool) -> Result<(), ConfigError> {
        let sign_ok = |v: f64| !nonnegative || v >= 0.0;
        match self.state {
            Some((t0, last, v))
                if t0 == 0.0
                    && last == t
                    && v.is_finite()
                    && self.integral.is_finite()
                    && sign_ok(v)
                    && sign_ok(self.integral) =>
            {
                Ok(())
            }
            other => Err(ConfigError::new(
                "state",
                format!("{other:?}, integral {}", self.integral),
                format!(
                    "must span [0, {t}] s with finite{} values",
                    if nonnegative { ", non-negative" } else { "" }
                ),
            )),
        }
    }
}
