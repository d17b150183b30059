//! Physical parameters of one quadcopter (design §2, the paper's Table 2) and the mixer matrix B.

use nalgebra::{Matrix4, Vector4};
use serde::{Deserialize, Serialize};

use crate::error::{check_nonnegative, check_positive, check_range, ConfigError};

/// Which equations of motion to integrate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PlantModel {
    /// The paper's Eq. 2 exactly as printed (drag on air-relative velocity).
    #[default]
    Paper,
    /// Newton–Euler with body rates, consistent gyroscopic term.
    Full,
}

/// Physical parameters of one vehicle. Defaults are the paper's Table 2 plus design §2.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlantParams {
    /// Equations of motion: `paper` (Eq. 2 as printed, default) or `full` (Newton–Euler).
    pub model: PlantModel,
    /// Mass, kg (default 0.468).
    pub m: f64,
    /// Arm length, centre of mass to rotor axis, m (default 0.225).
    pub l: f64,
    /// Gravitational acceleration, m/s² (default 9.81).
    pub g: f64,
    /// Rotor inertia, kg·m² (default 3.357e-5).
    pub i_m: f64,
    /// Thrust coefficient, N·s² (default 2.980e-6).
    pub k: f64,
    /// Rotor drag-torque coefficient, N·m·s² (default 1.140e-7).
    pub b: f64,
    /// Body inertia about x, kg·m² (default 4.856e-3).
    pub ixx: f64,
    /// Body inertia about y, kg·m² (default 4.856e-3).
    pub iyy: f64,
    /// Body inertia about z, kg·m² (default 8.801e-3).
    pub izz: f64,
    /// Translational drag along world x, kg/s (default 0.25).
    pub ax: f64,
    /// Translational drag along world y, kg/s (default 0.25).
    pub ay: f64,
    /// Translational drag along world z, kg/s (default 0.25).
    pub az: f64,
    /// Rotational drag on roll, N·m·s/rad (default 5.567e-4; 0 allowed).
    pub a_roll: f64,
    /// Rotational drag on pitch, N·m·s/rad (default 5.567e-4; 0 allowed).
    pub a_pitch: f64,
    /// Rotational drag on yaw, N·m·s/rad (default 6.354e-4; 0 allowed).
    pub a_yaw: f64,
    /// Lowest motor speed, rad/s (default 100).
    pub w_min: f64,
    /// Highest motor speed, rad/s (default 1000).
    pub w_max: f64,
    /// First-order motor time constant, s (default 0: speeds follow the command at once).
    pub tau_m: f64,
}

impl Default for PlantParams {
    fn default() -> Self {
        Self {
            model: PlantModel::Paper,
            m: 0.468,
            l: 0.225,
            g: 9.81,
            i_m: 3.357e-5,
            k: 2.980e-6,
            b: 1.140e-7,
            ixx: 4.856e-3,
            iyy: 4.856e-3,
            izz: 8.801e-3,
            ax: 0.25,
            ay: 0.25,
            az: 0.25,
            a_roll: 5.567e-4,
            a_pitch: 5.567e-4,
            a_yaw: 6.354e-4,
            w_min: 100.0,
            w_max: 1000.0,
            tau_m: 0.0,
        }
    }
}

impl PlantParams {
    /// Checks every field; the error names the field (relative to `plant`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_range("m", self.m, 1e-3, 100.0, "kg")?;
        check_range("l", self.l, 1e-3, 10.0, "m")?;
        check_range("g", self.g, 0.1, 100.0, "m/s^2")?;
        check_nonnegative("i_m", self.i_m, "kg m^2")?;
        check_positive("k", self.k, "N s^2")?;
        check_positive("b", self.b, "N m s^2")?;
        check_positive("ixx", self.ixx, "kg m^2")?;
        check_positive("iyy", self.iyy, "kg m^2")?;
        check_positive("izz", self.izz, "kg m^2")?;
        check_nonnegative("ax", self.ax, "kg/s")?;
        check_nonnegative("ay", self.ay, "kg/s")?;
        check_nonnegative("az", self.az, "kg/s")?;
        check_nonnegative("a_roll", self.a_roll, "N m s/rad")?;
        check_nonnegative("a_pitch", self.a_pitch, "N m s/rad")?;
        check_nonnegative("a_yaw", self.a_yaw, "N m s/rad")?;
        check_range("w_min", self.w_min, 0.0, 1e5, "rad/s")?;
        if !(self.w_max.is_finite() && self.w_max > self.w_min && self.w_max <= 1e5) {
            return Err(ConfigError::new(
                "w_max",
                self.w_max,
                format!("must be in ({}, 100000] rad/s (above w_min)", self.w_min),
            ));
        }
        check_range("tau_m", self.tau_m, 0.0, 10.0, "s")?;
        let max_thrust = 4.0 * self.k * self.w_max * self.w_max;
        if max_thrust <= self.m * self.g {
            return Err(ConfigError::new(
                "w_max",
                self.w_max,
                format!(
                    "4 k w_max^2 = {max_thrust:.4} N must exceed the weight m g = {:.4} N",
                    self.m * self.g
                ),
            ));
        }
        Ok(())
    }

    /// The mixer B (design §1): `U = B u` with `u = ω²` and `U = (U1, U2, U3, U4)`.
    /// Rotor 1 on +x, 2 on −y, 3 on −x, 4 on +y ('+' layout of the paper's Eq. 1).
    pub fn mixer(&self) -> Matrix4<f64> {
        let (k, lk, b) = (self.k, self.l * self.k, self.b);
        Matrix4::new(
            k, k, k, k, //
            0.0, -lk, 0.0, lk, //
            -lk, 0.0, lk, 0.0, //
            b, -b, b, -b,
        )
    }

    /// Hover motor speed √(m g / 4k), rad/s.
    pub fn hover_speed(&self) -> f64 {
        (self.m * self.g / (4.0 * self.k)).sqrt()
    }

    /// All four motors at hover speed.
    pub fn hover_speeds(&self) -> Vector4<f64> {
        Vector4::repeat(self.hover_speed())
    }

    /// Total thrust bounds [4 k ω_min², 4 k ω_max²], N.
    pub fn thrust_bounds(&self) -> (f64, f64) {
        (
            4.0 * self.k * self.w_min * self.w_min,
            4.0 * self.k * self.w_max * self.w_max,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mixer_matches_eq1() {
        let p = PlantParams::default();
        let w = Vector4::new(610.0, 620.0, 630.0, 640.0);
        let u = w.component_mul(&w);
        let got = p.mixer() * u;
        let [w1, w2, w3, w4] = [u[0], u[1], u[2], u[3]];
        assert!((got[0] - p.k * (w1 + w2 + w3 + w4)).abs() < 1e-12);
        assert!((got[1] - p.l * p.k * (w4 - w2)).abs() < 1e-15);
        assert!((got[2] - p.l * p.k * (w3 - w1)).abs() < 1e-15);
        assert!((got[3] - p.b * (w1 - w2 + w3 - w4)).abs() < 1e-15);
    }

    #[test]
    fn hover_speed_closed_form() {
        let p = PlantParams::default();
        assert!((p.hover_speed() - 620.6).abs() < 0.1);
        assert!(p.validate().is_ok());
    }

    #[test]
    fn bad_values_name_the_field() {
        let p = PlantParams {
            w_max: 50.0,
            ..Default::default()
        };
        let e = p.validate().unwrap_err();
        assert_eq!(e.field, "w_max");
        let p = PlantParams {
            ixx: -1.0,
            ..Default::default()
        };
        assert_eq!(p.validate().unwrap_err().field, "ixx");
    }
}
