//! The leader's reference trajectories (design §6).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::names::{Choice, Named};

use crate::error::{check_range, ConfigError};

/// Which trajectory the leader follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ReferenceKind {
    /// A jump at t = 0 to `step` (default (1, 1, 2, 0)).
    #[default]
    Step,
    /// Piecewise-constant `waypoints` [t, x, y, z, ψ].
    Waypoints,
    /// Smooth climb, then a circle of radius R with period P.
    Circle,
    /// Whatever the FMU's reference inputs say.
    External,
}

impl Named for ReferenceKind {
    const WHAT: &'static str = "reference";
    const CHOICES: &'static [Choice<Self>] = &[
        Choice {
            value: ReferenceKind::Step,
            name: "step",
            help: "a step at t = 0 to reference.step",
        },
        Choice {
            value: ReferenceKind::Waypoints,
            name: "waypoints",
            help: "piecewise-constant reference.waypoints",
        },
        Choice {
            value: ReferenceKind::Circle,
            name: "circle",
            help: "a climb, then a circle",
        },
        Choice {
            value: ReferenceKind::External,
            name: "external",
            help: "the FMU's reference inputs",
        },
    ];
}

crate::named_str!(ReferenceKind);

/// `[reference]` settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReferenceConfig {
    pub kind: ReferenceKind,
    /// Step target (x, y, z, ψ): m, m, m, rad.
    pub step: [f64; 4],
    /// Rows [t, x, y, z, ψ] (s, m, m, m, rad), times strictly increasing from 0.
    pub waypoints: Vec<[f64; 5]>,
    /// Circle radius R, m (default 2).
    pub radius: f64,
    /// Circle period, s (default 20).
    pub period: f64,
    /// Circle altitude, m (default 2).
    pub altitude: f64,
    /// Duration of the smooth climb before the circle, s (default 5).
    pub climb_time: f64,
}

impl Default for ReferenceConfig {
    fn default() -> Self {
        Self {
            kind: ReferenceKind::Step,
            step: [1.0, 1.0, 2.0, 0.0],
            waypoints: vec![
                [0.0, 0.0, 0.0, 1.0, 0.0],
                [10.0, 1.0, 1.0, 2.0, 0.0],
                [30.0, -1.0, 1.0, 2.0, 1.0],
            ],
            radius: 2.0,
            period: 20.0,
            altitude: 2.0,
            climb_time: 5.0,
        }
    }
}

/// A reference sample: position (m) and yaw (rad).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct RefPoint {
    pub position: Vector3<f64>,
    pub yaw: f64,
}

impl ReferenceConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (i, v) in self.step.iter().enumerate() {
            check_range(&format!("step[{i}]"), *v, -1e4, 1e4, "")?;
        }
        if self.kind == ReferenceKind::Waypoints {
            if self.waypoints.is_empty() {
                return Err(ConfigError::new(
                    "waypoints",
                    "[]",
                    "must list at least one [t, x, y, z, yaw] row",
                ));
            }
            if self.waypoints[0][0] != 0.0 {
                return Err(ConfigError::new(
                    "waypoints[0][0]",
                    self.waypoints[0][0],
                    "the first waypoint must be at t = 0",
                ));
            }
            for (i, w) in self.waypoints.iter().enumerate() {
                if w.iter().any(|v| !v.is_finite() || v.abs() > 1e6) {
                    return Err(ConfigError::new(
                        format!("waypoints[{i}]"),
                        format!("{w:?}"),
                        "every value must be finite and within [-1e6, 1e6]",
                    ));
                }
                if i > 0 && w[0] <= self.waypoints[i - 1][0] {
                    return Err(ConfigError::new(
                        format!("waypoints[{i}][0]"),
                        w[0],
                        format!(
                            "times must increase strictly (previous {})",
                            self.waypoints[i - 1][0]
                        ),
                    ));
                }
            }
        }
        check_range("radius", self.radius, 0.0, 1e4, "m")?;
        check_range("period", self.period, 0.1, 1e6, "s")?;
        check_range("altitude", self.altitude, 0.0, 1e4, "m")?;
        check_range("climb_time", self.climb_time, 0.0, 1e6, "s")?;
        Ok(())
    }

    /// The reference at time t. `external` is what the FMU's inputs hold.
    pub fn at(&self, t: f64, external: &RefPoint) -> RefPoint {
        match self.kind {
            ReferenceKind::Step => RefPoint {
                position: Vector3::new(self.step[0], self.step[1], self.step[2]),
                yaw: self.step[3],
            },
            ReferenceKind::Waypoints => {
                let i = self.waypoints.partition_point(|w| w[0] <= t).max(1) - 1;
                let w = &self.waypoints[i];
                RefPoint {
                    position: Vector3::new(w[1], w[2], w[3]),
                    yaw: w[4],
                }
            }
            ReferenceKind::Circle => {
                if t < self.climb_time {
                    let s = 0.5 * (1.0 - (std::f64::consts::PI * t / self.climb_time).cos());
                    RefPoint {
                        position: Vector3::new(0.0, 0.0, self.altitude * s),
                        yaw: 0.0,
                    }
                } else {
                    let w = std::f64::consts::TAU / self.period;
                    let a = w * (t - self.climb_time);
                    let (s, c) = a.sin_cos();
                    RefPoint {
                        position: Vector3::new(
                            self.radius * s,
                            self.radius * (1.0 - c),
                            self.altitude,
                        ),
                        yaw: a,
                    }
                }
            }
            ReferenceKind::External => *external,
        }
    }

    /// Piecewise-constant segments within [0, duration] for step metrics (empty when the
    /// reference is not piecewise constant).
    pub fn segments(&self, duration: f64) -> Vec<(f64, f64)> {
        match self.kind {
            ReferenceKind::Step => vec![(0.0, duration)],
            ReferenceKind::Waypoints => {
                let starts: Vec<f64> = self
                    .waypoints
                    .iter()
                    .map(|w| w[0])
                    .filter(|&t| t < duration)
                    .collect();
                starts
                    .iter()
                    .enumerate()
                    .map(|(i, &t0)| (t0, starts.get(i + 1).copied().unwrap_or(duration)))
                    .collect()
            }
            ReferenceKind::Circle | ReferenceKind::External => Vec::new(),
        }
    }
}
