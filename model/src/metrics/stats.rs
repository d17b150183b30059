//! Mean and standard deviation of whole [`Metrics`] records over runs (seeds), design §8 last
//! bullet.
//!
//! Figure by figure: the mean, and the population standard deviation (divisor n, so a single
//! run has standard deviation 0). An optional figure is `None` in both results when any run's
//! is `None`. `settled` (bool) becomes "every run settled" in the mean and `None` in the
//! standard deviation; `settled_fraction` is averaged like any figure, so in the mean it is the
//! fraction of runs (and vehicles, for an aggregate) that settled. An unsettled run enters
//! `settling_time` at the segment length, which is what the recorder reports for it.

use thiserror::Error;

use super::record::{Aggregate, Axes, Effort, FormationMetrics, Metrics, StepAxes, UavMetrics};
use super::step::StepInfo;

/// Why a set of runs cannot be summarised.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum MetricsError {
    #[error("mean_std needs at least one run")]
    NoRuns,
    #[error("run {run}: {field} has {found} entries where run 0 has {expected}")]
    ShapeMismatch {
        run: usize,
        field: String,
        expected: usize,
        found: usize,
    },
    #[error("run {run}: {field} is {found} where run 0 has {expected}")]
    IdMismatch {
        run: usize,
        field: String,
        expected: usize,
        found: usize,
    },
}

/// The figure-by-figure mean and standard deviation of `runs` (see the module docs).
///
/// Errors when `runs` is empty or the runs differ in shape (vehicle count, segment count) or
/// vehicle numbering.
pub fn mean_std(runs: &[Metrics]) -> Result<(Metrics, Metrics), MetricsError> {
    if runs.is_empty() {
        return Err(MetricsError::NoRuns);
    }
    let items: Vec<&Metrics> = runs.iter().collect();
    Summary::summarize(&items, "metrics")
}

/// Element-wise mean and standard deviation over a non-empty set of like-shaped records.
trait Summary: Sized {
    fn summarize(items: &[&Self], path: &str) -> Result<(Self, Self), MetricsError>;
}

impl Summary for f64 {
    fn summarize(items: &[&Self], _path: &str) -> Result<(Self, Self), MetricsError> {
        let n = items.len() as f64;
        let mean = items.iter().map(|&&v| v).sum::<f64>() / n;
        let var = items.iter().map(|&&v| (v - mean) * (v - mean)).sum::<f64>() / n;
        Ok((mean, var.sqrt()))
    }
}

impl Summary for Option<f64> {
    fn summarize(items: &[&Self], path: &str) -> Result<(Self, Self), MetricsError> {
        let values: Option<Vec<&f64>> = items.iter().map(|v| v.as_ref()).collect();
        match values {
            Some(values) => {
                let (mean, std) = f64::summarize(&values, path)?;
                Ok((Some(mean), Some(std)))
            }
            None => Ok((None, None)),
        }
    }
}

impl Summary for Option<bool> {
    fn summarize(items: &[&Self], _path: &str) -> Result<(Self, Self), MetricsError> {
        let all = items.iter().try_fold(true, |all, v| v.map(|s| all && s));
        Ok((all, None))
    }
}

impl Summary for usize {
    fn summarize(items: &[&Self], path: &str) -> Result<(Self, Self), MetricsError> {
        let expected = *items[0];
        match items.iter().position(|&&v| v != expected) {
            Some(run) => Err(MetricsError::IdMismatch {
                run,
                field: path.to_string(),
                expected,
                found: *items[run],
            }),
            None => Ok((expected, expected)),
        }
    }
}

impl<T: Summary> Summary for Vec<T> {
    fn summarize(items: &[&Self], path: &str) -> Result<(Self, Self), MetricsError> {
        let expected = items[0].len();
        if let Some(run) = items.iter().position(|v| v.len() != expected) {
            return Err(MetricsError::ShapeMismatch {
                run,
                field: path.to_string(),
                expected,
                found: items[run].len(),
            });
        }
        let mut means = Vec::with_capacity(expected);
        let mut stds = Vec::with_capacity(expected);
        for k in 0..expected {
            let column: Vec<&T> = items.iter().map(|v| &v[k]).collect();
            let (mean, std) = T::summarize(&column, &format!("{path}[{k}]"))?;
            means.push(mean);
            stds.push(std);
        }
        Ok((means, stds))
    }
}

/// Implements [`Summary`] for a struct field by field.
macro_rules! summary_struct {
    ($ty:ident { $($field:ident),* $(,)? }) => {
        impl Summary for $ty {
            fn summarize(items: &[&Self], path: &str) -> Result<(Self, Self), MetricsError> {
                $(
                    let column: Vec<_> = items.iter().map(|item| &item.$field).collect();
                    let $field = Summary::summarize(
                        &column,
                        &format!("{path}.{}", stringify!($field)),
                    )?;
                )*
                Ok(($ty { $($field: $field.0),* }, $ty { $($field: $field.1),* }))
            }
        }
    };
}

summary_struct!(Axes { x, y, z });
summary_struct!(StepInfo {
    rise_time,
    settling_time,
    overshoot_pct,
    steady_state_error,
    settled,
    settled_fraction
});
summary_struct!(StepAxes { x, y, z });
summary_struct!(UavMetrics {
    id,
    mse,
    rmse,
    step,
    segments
});
summary_struct!(FormationMetrics {
    side_rms_error,
    side_max_error,
    min_distance,
    keeping_rmse,
    near_miss_time,
    near_miss_episodes
});
summary_struct!(Effort {
    saturation_fraction,
    qp_fallbacks,
    energy
});
summary_struct!(Aggregate { mse, rmse, step });
summary_struct!(Metrics {
    uavs,
    aggregate,
    formation,
    effort
});
