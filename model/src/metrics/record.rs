//! The metrics record of one run (design §8): what [`super::MetricsRecorder::finish`] returns
//! and reports serialise; [`super::stats`] averages whole records over runs.

use serde::{Deserialize, Serialize};

use super::step::StepInfo;

/// One figure per position axis.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Default)]
pub struct Axes {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

impl Axes {
    /// Applies `f` to each axis.
    pub fn map(self, f: impl Fn(f64) -> f64) -> Axes {
        Axes {
            x: f(self.x),
            y: f(self.y),
            z: f(self.z),
        }
    }

    /// The mean of the three axes.
    pub fn mean(&self) -> f64 {
        (self.x + self.y + self.z) / 3.0
    }
}

/// Step metrics per position axis.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Default)]
pub struct StepAxes {
    pub x: StepInfo,
    pub y: StepInfo,
    pub z: StepInfo,
}

/// The metrics of one vehicle against its formation target r_i (design §8).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct UavMetrics {
    /// Vehicle number, 1-based (1 = leader).
    pub id: usize,
    /// MSE_i,a = (1/T) ∫₀ᵀ e_a² dt by the trapezoid rule on the physics samples (m²).
    pub mse: Axes,
    /// RMSE_i,a = √MSE_i,a (m).
    pub rmse: Axes,
    /// Step metrics of the first reference segment (all `None` without segments).
    pub step: StepAxes,
    /// Step metrics of every reference segment, in order.
    pub segments: Vec<StepAxes>,
}

/// Formation geometry (design §8, §15), on true states.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct FormationMetrics {
    /// sqrt(mean over pairs of the trapezoid time-mean of (|p_i − p_j| − |ΔP_i − ΔP_j|)²) (m);
    /// 0 with one vehicle (no pairs).
    pub side_rms_error: f64,
    /// Largest |pair error| over all pairs and physics samples (m); 0 with one vehicle.
    pub side_max_error: f64,
    /// Smallest inter-vehicle distance over all physics samples (m); `None` (JSON null) with
    /// one vehicle.
    pub min_distance: Option<f64>,
    /// One value per follower (vehicles 2..N, in order): the RMS over physics samples of its
    /// 3-D distance to its setpoint as held (m).
    pub keeping_rmse: Vec<f64>,
    /// Time with some pair closer than `formation.near_miss_distance`, each physics sample
    /// held until the next (s).
    pub near_miss_time: f64,
    /// Near-miss episodes: maximal runs of physics samples with some pair closer than
    /// `formation.near_miss_distance` (a count; real so that the mean over runs is one).
    pub near_miss_episodes: f64,
}

/// Control effort of the whole formation (design §8, §15).
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct Effort {
    /// Share of physics samples on which any motor of any vehicle is within 1e-6·ω_max of
    /// ω_min or ω_max (0..1).
    pub saturation_fraction: f64,
    /// Allocator QP fallbacks to the clipped inverse (a count; a real number so that the mean
    /// over runs is representable).
    pub qp_fallbacks: f64,
    /// Σ over steps k < K, vehicles and motors of ω_k² (t_{k+1} − t_k): the exact integral of
    /// the held speeds (rad²/s).
    pub energy: f64,
}

/// Formation aggregates, as in the paper's tables (design §8).
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct Aggregate {
    /// MSE_a = mean over vehicles of MSE_i,a (m²).
    pub mse: Axes,
    /// RMSE_a = mean over vehicles of RMSE_i,a (m): the mean of the RMSEs, not √MSE_a.
    pub rmse: Axes,
    /// First-segment step metrics averaged over vehicles ([`super::step::average`]).
    pub step: StepAxes,
}

/// Every metric of one run (or, from [`mean_std`], their mean or standard deviation over runs).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct Metrics {
    pub uavs: Vec<UavMetrics>,
    pub aggregate: Aggregate,
    pub formation: FormationMetrics,
    pub effort: Effort,
}
