//! The streaming metrics recorder the simulation feeds at every physics sample.

use nalgebra::{Vector3, Vector4};
use serde::{Deserialize, Serialize};

use super::formation::{EffortAccumulator, FormationAccumulator};
use super::integral::TrapezoidIntegral;
use super::record::{Aggregate, Axes, Effort, FormationMetrics, Metrics, StepAxes, UavMetrics};
use super::step::{self, StepAccumulator, StepInfo, TIME_TOLERANCE};
use crate::error::ConfigError;
use crate::sim::check;

/// What the simulation gives the recorder at every physics sample t_k (k = 0..K, t_0 = 0,
/// t_K = T). Every slice has one entry per vehicle, in vehicle order (vehicle 1 = leader).
#[derive(Clone, Copy, Debug)]
pub struct Sample<'a> {
    /// Time (s).
    pub t: f64,
    /// True positions (m).
    pub position: &'a [Vector3<f64>],
    /// Formation targets r_i = r_L + Rz(ψ_{r,L}) ΔP_i (m), design §8.
    pub target: &'a [Vector3<f64>],
    /// The position setpoints the controllers track, as held (m): Eq. 10 for followers.
    pub setpoint: &'a [Vector3<f64>],
    /// Motor speeds ω1..ω4 (rad/s) held from t onward.
    pub motors: &'a [Vector4<f64>],
}

/// Per-vehicle accumulators.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
struct VehicleAccumulator {
    /// Trapezoid integrals of e_a² = (target − position)_a², a = x, y, z (m²·s).
    squared_error: [TrapezoidIntegral; 3],
    /// Step accumulators per reference segment and axis, started at the segment's first sample.
    steps: Vec<Option<[StepAccumulator; 3]>>,
}

/// Accumulates every metric of design §8 while the simulation runs, so no trace is kept.
///
/// All storage is allocated by [`MetricsRecorder::new`]; [`MetricsRecorder::push`] allocates
/// nothing. Plain data (Clone + serde) so that a simulation snapshot can include it.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct MetricsRecorder {
    segments: Vec<(f64, f64)>,
    /// The run's duration T (s).
    duration: f64,
    /// Time of the latest sample (s).
    last_t: Option<f64>,
    /// Index of the first segment whose end has not been passed.
    open_segment: usize,
    vehicles: Vec<VehicleAccumulator>,
    formation: FormationAccumulator,
    effort: EffortAccumulator,
}

impl MetricsRecorder {
    /// A recorder for `n_vehicles` vehicles with slot offsets `offsets` (ΔP_i, m; ΔP_1 = 0 for
    /// the leader), reference `segments` [(t_start, t_end)] (s) on which the leader's reference
    /// is constant — step metrics are computed on each, with r the target at its first sample;
    /// empty means no step metrics (e.g. a circle) — the run's `duration` T (s) and motor
    /// bounds `w_min`, `w_max` (rad/s).
    ///
    /// The time means (MSE, side_rms_error) are taken over the span of the pushed samples,
    /// which is [0, T] for a complete run ([`MetricsRecorder::is_complete`]); a run stopped
    /// early reports the means over what it flew.
    ///
    /// # Panics
    /// When `offsets.len() != n_vehicles`, or when the segments are not in time order
    /// (t_start ≤ t_end, each starting at or after the previous one's end). These come from a
    /// validated scenario; a mismatch is a bug in the caller.
    pub fn new(
        n_vehicles: usize,
        offsets: &[Vector3<f64>],
        segments: &[(f64, f64)],
        duration: f64,
        w_min: f64,
        w_max: f64,
    ) -> Self {
        assert_eq!(
            offsets.len(),
            n_vehicles,
            "MetricsRecorder::new: {} offsets for {} vehicles",
            offsets.len(),
            n_vehicles
        );
        let mut previous_end = f64::NEG_INFINITY;
        for &(start, end) in segments {
            assert!(
                start <= end && start >= previous_end - TIME_TOLERANCE,
                "MetricsRecorder::new: segment ({start}, {end}) is out of time order"
            );
            previous_end = end;
        }
        let vehicle = VehicleAccumulator {
            squared_error: [TrapezoidIntegral::new(); 3],
            steps: vec![None; segments.len()],
        };
        Self {
            segments: segments.to_vec(),
            open_segment: 0,
            duration,
            last_t: None,
            vehicles: vec![vehicle; n_vehicles],
            formation: FormationAccumulator::new(offsets),
            effort: EffortAccumulator::new(w_min, w_max),
        }
    }

    /// The recorder with near misses counted below pair distance `d` (m; default 0.3).
    pub fn with_near_miss_distance(mut self, d: f64) -> Self {
        self.formation.set_near_miss_distance(d);
        self
    }

    /// The number of vehicles.
    pub fn n_vehicles(&self) -> usize {
        self.vehicles.len()
    }

    /// Adds the physics sample `s`. Samples must come in non-decreasing time order.
    ///
    /// # Panics
    /// When a slice of `s` is shorter than the number of vehicles.
    pub fn push(&mut self, s: &Sample) {
        let n = self.vehicles.len();
        assert!(
            s.position.len() >= n
                && s.target.len() >= n
                && s.setpoint.len() >= n
                && s.motors.len() >= n,
            "MetricsRecorder::push: a sample slice is shorter than {n} vehicles"
        );
        while self
            .segments
            .get(self.open_segment)
            .is_some_and(|&(_, end)| s.t > end + TIME_TOLERANCE)
        {
            self.open_segment += 1;
        }
        for (i, vehicle) in self.vehicles.iter_mut().enumerate() {
            let error = s.target[i] - s.position[i];
            for (acc, e) in vehicle.squared_error.iter_mut().zip(error.iter()) {
                acc.push(s.t, e * e);
            }
            for j in self.open_segment..self.segments.len() {
                let (start, end) = self.segments[j];
                if s.t < start - TIME_TOLERANCE {
                    break;
                }
                let target = s.target[i];
                let axes = vehicle.steps[j].get_or_insert_with(|| {
                    [0, 1, 2].map(|a| StepAccumulator::new(start, end, target[a]))
                });
                for (acc, y) in axes.iter_mut().zip(s.position[i].iter()) {
                    acc.push(s.t, *y);
                }
            }
        }
        self.formation.push(s.t, &s.position[..n], &s.setpoint[..n]);
        self.effort.push(s.t, &s.motors[..n]);
        self.last_t = Some(s.t);
    }

    /// Adds `n` allocator QP fallbacks (design §4) to the count.
    pub fn count_qp_fallbacks(&mut self, n: u64) {
        self.effort.count_qp_fallbacks(n);
    }

    /// Sets the QP fallback count to the run's running total `total`.
    pub fn set_qp_fallbacks(&mut self, total: u64) {
        self.effort.set_qp_fallbacks(total);
    }

    /// The time (s) of the latest sample, if any.
    pub fn last_time(&self) -> Option<f64> {
        self.last_t
    }

    /// Whether the samples have reached the run's duration T (within 1e-9 s).
    pub fn is_complete(&self) -> bool {
        self.last_t
            .is_some_and(|t| t >= self.duration - TIME_TOLERANCE)
    }

    /// The running formation MSE `mse.{x,y,z}` (m², design §15) at the last pushed time t: the
    /// mean over vehicles of (1/t)∫₀ᵗ e² dt per axis, e(0)² at t = 0; zero before any sample.
    pub fn running_mse(&self) -> Vector3<f64> {
        if self.vehicles.is_empty() {
            return Vector3::zeros();
        }
        let mut sum = Vector3::zeros();
        for vehicle in &self.vehicles {
            for (s, acc) in sum.iter_mut().zip(&vehicle.squared_error) {
                *s += acc.mean();
            }
        }
        sum / self.vehicles.len() as f64
    }

    /// The metrics of the samples pushed so far (see [`Metrics`]).
    pub fn finish(&self) -> Metrics {
        let n = self.vehicles.len();
        let uavs: Vec<UavMetrics> = self
            .vehicles
            .iter()
            .enumerate()
            .map(|(i, vehicle)| {
                let [x, y, z] = vehicle.squared_error.map(|acc| acc.mean());
                let mse = Axes { x, y, z };
                let segments: Vec<StepAxes> = vehicle
                    .steps
                    .iter()
                    .map(|axes| match axes {
                        Some([x, y, z]) => StepAxes {
                            x: x.finish(),
                            y: y.finish(),
                            z: z.finish(),
                        },
                        None => StepAxes::default(),
                    })
                    .collect();
                UavMetrics {
                    id: i + 1,
                    mse,
                    rmse: mse.map(f64::sqrt),
                    step: segments.first().copied().unwrap_or_default(),
                    segments,
                }
            })
            .collect();
        let mean_axes = |f: &dyn Fn(&UavMetrics) -> Axes| -> Axes {
            let mut sum = Axes::default();
            for uav in &uavs {
                let a = f(uav);
                sum = Axes {
                    x: sum.x + a.x,
                    y: sum.y + a.y,
                    z: sum.z + a.z,
                };
            }
            sum.map(|v| if n == 0 { 0.0 } else { v / n as f64 })
        };
        let step_average = |f: fn(&StepAxes) -> StepInfo| -> StepInfo {
            let infos: Vec<StepInfo> = uavs.iter().map(|u| f(&u.step)).collect();
            step::average(&infos)
        };
        let aggregate = Aggregate {
            mse: mean_axes(&|u| u.mse),
            rmse: mean_axes(&|u| u.rmse),
            step: if self.segments.is_empty() {
                StepAxes::default()
            } else {
                StepAxes {
                    x: step_average(|s| s.x),
                    y: step_average(|s| s.y),
                    z: step_average(|s| s.z),
                }
            },
        };
        let formation = FormationMetrics {
            side_rms_error: self.formation.side_rms_error(),
            side_max_error: self.formation.side_max_error(),
            min_distance: self.formation.min_distance(),
            keeping_rmse: self.formation.keeping_rmse(),
            near_miss_time: self.formation.near_miss().0,
            near_miss_episodes: self.formation.near_miss().1 as f64,
        };
        let effort = Effort {
            saturation_fraction: self.effort.saturation_fraction(),
            qp_fallbacks: self.effort.qp_fallbacks() as f64,
            energy: self.effort.energy(),
        };
        Metrics {
            uavs,
            aggregate,
            formation,
            effort,
        }
    }
}

impl MetricsRecorder {
    /// Checks a recorder restored from a snapshot (design §10.4) against `fresh`, the
    /// recorder of a new simulation of the same scenario, its last sample at `t` (s): the
    /// scenario's segments, vehicles, pairs and motor bounds, accumulators that end at `t`
    /// with finite values. The error names the field.
    pub fn check_restored(&self, fresh: &Self, t: f64) -> Result<(), ConfigError> {
        check::same("segments", &self.segments, &fresh.segments)?;
        check::same("duration", &self.duration, &fresh.duration)?;
        if self.last_t != Some(t) {
            return Err(ConfigError::new(
                "last_t",
                format!("{:?}", self.last_t),
                format!("must be the snapshot's time, {t} s"),
            ));
        }
        let open = self
            .segments
            .iter()
            .take_while(|&&(_, end)| t > end + TIME_TOLERANCE)
            .count();
        if self.open_segment != open {
            return Err(ConfigError::new(
                "open_segment",
                self.open_segment,
                format!("must be {open}: the segments ended by t = {t} s"),
            ));
        }
        check::count("vehicles", self.vehicles.len(), fresh.vehicles.len())?;
        for (i, v) in self.vehicles.iter().enumerate() {
            let field = |name: String| format!("vehicles[{i}].{name}");
            for (a, acc) in v.squared_error.iter().enumerate() {
                acc.check_restored(t, true)
                    .map_err(|e| e.within(&field(format!("squared_error[{a}]"))))?;
            }
            check::count(&field("steps".into()), v.steps.len(), self.segments.len())?;
            for (j, axes) in v.steps.iter().enumerate() {
                let (start, end) = self.segments[j];
                let Some(axes) = axes else { continue };
                if t < start - TIME_TOLERANCE {
                    return Err(ConfigError::new(
                        field(format!("steps[{j}]")),
                        "started",
                        format!("must be empty: segment {j} starts at {start} s, after t = {t} s"),
                    ));
                }
                for (a, acc) in axes.iter().enumerate() {
                    acc.check_restored(start, end, t)
                        .map_err(|e| e.within(&field(format!("steps[{j}][{a}]"))))?;
                }
            }
        }
        self.formation
            .check_restored(&fresh.formation, t)
            .map_err(|e| e.within("formation"))?;
        self.effort
            .check_restored(&fresh.effort, t)
            .map_err(|e| e.within("effort"))
    }
}
