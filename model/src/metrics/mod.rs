//! Metrics of a formation run (design §8 and the metric parts of §15), accumulated while the
//! simulation runs: the simulation pushes a [`Sample`] at every physics step into a
//! [`MetricsRecorder`] and asks it for [`Metrics`] at the end. Nothing keeps a whole trace.
//!
//! - [`record`]: the [`Metrics`] record of one run, plain serde data.
//! - [`step`]: python-control-compatible step metrics of one axis on one segment.
//! - [`integral`]: the streaming trapezoid rule behind every time mean.
//! - [`recorder`]: the per-run recorder (tracking MSE, step metrics, formation, effort).
//! - [`stats`]: mean and standard deviation of whole [`Metrics`] records over seeds.
//!
//! Everything here is plain serde data. JSON stays finite: the one figure without a finite
//! value for some runs (the minimum inter-vehicle distance of a lone vehicle) is an `Option`.

mod formation;
pub mod integral;
pub mod record;
pub mod recorder;
pub mod stats;
pub mod step;

pub use integral::TrapezoidIntegral;
pub use record::{Aggregate, Axes, Effort, FormationMetrics, Metrics, StepAxes, UavMetrics};
pub use recorder::{MetricsRecorder, Sample};
pub use stats::{mean_std, MetricsError};
pub use step::{step_info, StepAccumulator, StepInfo};
