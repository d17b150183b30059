//! Leader–follower formation geometry (design §5, the paper's Eq. 10–13).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::error::{check_range, ConfigError};
use crate::link::LinkConfig;

/// The formation's shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Shape {
    /// Equilateral triangle of side d (three vehicles): ΔP = 0, (d, 0, 0), (d/2, −√3/2 d, 0).
    #[default]
    Triangle,
    /// A line behind the leader: ΔP_i = (−(i−1) d, 0, 0).
    Line,
    /// A V: vehicle 2j and 2j+1 at (−j d cos 30°, ±j d sin 30°, 0).
    V,
    /// The explicit `offsets` list.
    Custom,
}

/// Who the followers follow.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Follow {
    /// The leader's measured position and yaw (the paper).
    #[default]
    Measured,
    /// The leader's reference mapped to each slot (a virtual structure).
    Reference,
}

/// Formation settings (`[formation]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FormationConfig {
    pub shape: Shape,
    /// Number of vehicles including the leader (default 3; the triangle needs 3).
    pub vehicles: usize,
    /// Side length / spacing d, m (default 1).
    pub d: f64,
    /// Followers track the leader's measured state or its reference.
    pub follow: Follow,
    /// Offsets ΔP_i in the leader's yaw frame, m, when `shape = "custom"` (first must be 0).
    pub offsets: Vec<[f64; 3]>,
    /// Pair distance below which the vehicles count as a near miss, m (default 0.3; the
    /// `formation.near_miss_*` metrics).
    pub near_miss_distance: f64,
    /// The leader–follower link when followers follow the leader's measurement (default
    /// ideal).
    pub link: LinkConfig,
}

impl Default for FormationConfig {
    fn default() -> Self {
        Self {
            shape: Shape::Triangle,
            vehicles: 3,
            d: 1.0,
            follow: Follow::Measured,
            offsets: Vec::new(),
            near_miss_distance: 0.3,
            link: LinkConfig::default(),
        }
    }
}

impl FormationConfig {
    /// Checks every field (fields named within `formation`); `ctrl_period` (s) is the
    /// control period the link's delay and period must be multiples of.
    pub fn validate(&self, ctrl_period: f64) -> Result<(), ConfigError> {
        check_range("d", self.d, 0.05, 1000.0, "m")?;
        check_range(
            "near_miss_distance",
            self.near_miss_distance,
            0.0,
            1000.0,
            "m",
        )?;
        self.link
            .validate(ctrl_period)
            .map_err(|e| e.within("link"))?;
        if self.follow == Follow::Reference && self.link.is_active() {
            return Err(ConfigError::new(
                "link",
                format!(
                    "{{ delay = {}, period = {}, loss = {}, burst = {} }}",
                    self.link.delay, self.link.period, self.link.loss, self.link.burst
                ),
                "must be all zeros with follow = \"reference\" (the link carries the leader's \
                 measurement, which such followers do not use)",
            ));
        }
        match self.shape {
            Shape::Triangle if self.vehicles != 3 => Err(ConfigError::new(
                "vehicles",
                self.vehicles,
                "must be 3 for shape = \"triangle\"",
            )),
            Shape::Line | Shape::V if !(1..=64).contains(&self.vehicles) => Err(ConfigError::new(
                "vehicles",
                self.vehicles,
                "must be in [1, 64]",
            )),
            Shape::Custom => {
                if self.offsets.is_empty() || self.offsets.len() > 64 {
                    return Err(ConfigError::new(
                        "offsets",
                        format!("{} entries", self.offsets.len()),
                        "must list 1 to 64 offsets for shape = \"custom\"",
                    ));
                }
                if self.offsets.len() != self.vehicles {
                    return Err(ConfigError::new(
                        "vehicles",
                        self.vehicles,
                        format!("must equal the number of offsets ({})", self.offsets.len()),
                    ));
                }
                if self.offsets[0] != [0.0, 0.0, 0.0] {
                    return Err(ConfigError::new(
                        "offsets[0]",
                        format!("{:?}", self.offsets[0]),
                        "must be [0, 0, 0] (the leader)",
                    ));
                }
                for (i, o) in self.offsets.iter().enumerate() {
                    if o.iter().any(|v| !v.is_finite() || v.abs() > 1e4) {
                        return Err(ConfigError::new(
                            format!("offsets[{i}]"),
                            format!("{o:?}"),
                            "must be finite, |v| <= 1e4 m",
                        ));
                    }
                }
                Ok(())
            }
            _ => Ok(()),
        }
    }

    /// Number of vehicles this formation has.
    pub fn count(&self) -> usize {
        match self.shape {
            Shape::Custom => self.offsets.len(),
            _ => self.vehicles,
        }
    }

    /// The offsets ΔP_i (leader first), m.
    pub fn offsets(&self) -> Vec<Vector3<f64>> {
        let d = self.d;
        match self.shape {
            Shape::Triangle => vec![
                Vector3::zeros(),
                Vector3::new(d, 0.0, 0.0),
                Vector3::new(d / 2.0, -(3f64.sqrt()) / 2.0 * d, 0.0),
            ],
            Shape::Line => (0..self.vehicles)
                .map(|i| Vector3::new(-(i as f64) * d, 0.0, 0.0))
                .collect(),
            Shape::V => (0..self.vehicles)
                .map(|i| {
                    if i == 0 {
                        return Vector3::zeros();
                    }
                    let j = i.div_ceil(2) as f64;
                    let side = if i % 2 == 1 { 1.0 } else { -1.0 };
                    let (s, c) = 30f64.to_radians().sin_cos();
                    Vector3::new(-j * d * c, side * j * d * s, 0.0)
                })
                .collect(),
            Shape::Custom => self
                .offsets
                .iter()
                .map(|o| Vector3::new(o[0], o[1], o[2]))
                .collect(),
        }
    }
}

/// Slot of a vehicle with offset `offset` around a leader at `leader` with yaw `yaw` (Eq. 10):
/// `leader + Rz(yaw) · offset`.
#[inline]
pub fn slot(leader: &Vector3<f64>, yaw: f64, offset: &Vector3<f64>) -> Vector3<f64> {
    slot_sc(leader, yaw.sin_cos(), offset)
}

/// [`slot`] with `(sin yaw, cos yaw)` already computed (one `sin_cos` for many vehicles).
#[inline]
pub fn slot_sc(leader: &Vector3<f64>, (s, c): (f64, f64), offset: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(
        leader.x + c * offset.x - s * offset.y,
        leader.y + s * offset.x + c * offset.y,
        leader.z + offset.z,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triangle_is_equilateral() {
        let f = FormationConfig::default();
        let o = f.offsets();
        for (i, j) in [(0, 1), (0, 2), (1, 2)] {
            assert!(((o[i] - o[j]).norm() - 1.0).abs() < 1e-15);
        }
    }

    #[test]
    fn slot_equals_the_rotation_matrix() {
        use nalgebra::Rotation3;
        for &yaw in &[0.0, 0.3, -2.0, 3.1] {
            let (l, o) = (Vector3::new(0.5, -1.0, 2.0), Vector3::new(0.7, -0.4, 0.2));
            let r = l + Rotation3::from_axis_angle(&Vector3::z_axis(), yaw) * o;
            assert!((slot(&l, yaw, &o) - r).norm() < 1e-15);
        }
    }

    #[test]
    fn slot_rotates_with_the_leader_yaw() {
        let s = slot(
            &Vector3::new(1.0, 2.0, 3.0),
            std::f64::consts::FRAC_PI_2,
            &Vector3::new(1.0, 0.0, 0.0),
        );
        assert!((s - Vector3::new(1.0, 3.0, 3.0)).norm() < 1e-15);
    }

    #[test]
    fn v_alternates_sides() {
        let f = FormationConfig {
            shape: Shape::V,
            vehicles: 5,
            ..Default::default()
        };
        let o = f.offsets();
        assert!(o[1].y > 0.0 && o[2].y < 0.0 && (o[1].x - o[2].x).abs() < 1e-15);
        assert!((o[3].norm() - 2.0).abs() < 1e-12);
    }
}
