//! Seeded disturbances (design §7): sensor noise, external force and torque, mean wind, Dryden
//! turbulence and a 1 − cos gust.
//!
//! [`DisturbanceConfig`] is the `disturbance` table of a scenario; [`Disturbances`] holds the
//! runtime processes of one simulation (allocated once, plain serialisable data so that FMU
//! snapshots capture it). Every random process draws from its own stream of one seed
//! ([`crate::rng`]), so a vehicle's noise does not depend on how many vehicles fly, and sensor
//! sampling never shifts the force or turbulence sequences.
//!
//! Calling protocol, per physics step starting at time t with length Δ:
//! [`Disturbances::advance`]`(t, leader_z, Δ)` once, then [`Disturbances::wind`],
//! [`Disturbances::force`], [`Disturbances::torque`] as often as needed (their values are held
//! over the step). [`Disturbances::sample_pose`] (what the controllers measure) or
//! [`Disturbances::sample_sensor`] (all four sensor channels) once per vehicle and control update.

mod dryden;
mod gust;
mod noise;

pub use dryden::{mean_wind_speed, DrydenParams, FOOT, PROFILE_FLOOR, W20_HEIGHT};
pub use gust::GustConfig;
pub use noise::{Ar1, PoseNoise, SensorNoise};

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::error::{check_nonnegative, check_range, AngleRange, ConfigError};
use crate::names::{Choice, Named};
use crate::sim::check;
use dryden::Turbulence;
use noise::VehicleNoise;

/// Which disturbance case (design §7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DisturbanceKind {
    /// No disturbance.
    #[default]
    Nominal,
    /// Sensor noise plus external force and torque noise.
    Noise,
    /// `noise` plus mean wind, Dryden turbulence and the gust.
    Wind,
    /// `wind` with W20 = 7.7 m/s (mean wind and turbulence σ both scale).
    WindStrong,
}

impl Named for DisturbanceKind {
    const WHAT: &'static str = "disturbance case";
    const CHOICES: &'static [Choice<Self>] = &[
        Choice {
            value: DisturbanceKind::Nominal,
            name: "nominal",
            help: "no disturbance",
        },
        Choice {
            value: DisturbanceKind::Noise,
            name: "noise",
            help: "sensor noise plus external force and torque noise",
        },
        Choice {
            value: DisturbanceKind::Wind,
            name: "wind",
            help: "noise plus mean wind, Dryden turbulence and the gust",
        },
        Choice {
            value: DisturbanceKind::WindStrong,
            name: "wind-strong",
            help: "wind with W20 = 7.7 m/s",
        },
    ];
}

crate::named_str!(DisturbanceKind);

impl DisturbanceKind {
    /// Whether this case has sensor, force and torque noise.
    pub fn has_noise(self) -> bool {
        self != DisturbanceKind::Nominal
    }

    /// Whether this case has wind.
    pub fn has_wind(self) -> bool {
        matches!(self, DisturbanceKind::Wind | DisturbanceKind::WindStrong)
    }

    /// The 20 ft mean wind of this case when not overridden, m/s: 4 (7.7 for wind-strong).
    pub fn default_w20(self) -> f64 {
        match self {
            DisturbanceKind::WindStrong => 7.7,
            _ => 4.0,
        }
    }
}

/// Standard deviations of the sensor noise, before `noise_scale`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorNoiseConfig {
    /// Position σ, m (default 0.02, ≥ 0).
    pub position: f64,
    /// Euler angle σ, rad (default 0.01, ≥ 0).
    pub angles: f64,
    /// Velocity σ, m/s (default 0.05, ≥ 0).
    pub velocity: f64,
    /// Euler rate σ, rad/s (default 0.02, ≥ 0).
    pub rates: f64,
}

impl Default for SensorNoiseConfig {
    fn default() -> Self {
        Self {
            position: 0.02,
            angles: 0.01,
            velocity: 0.05,
            rates: 0.02,
        }
    }
}

impl SensorNoiseConfig {
    /// Checks every field; the error names the field relative to the sensor table.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_nonnegative("position", self.position, "m")?;
        check_nonnegative("angles", self.angles, "rad")?;
        check_nonnegative("velocity", self.velocity, "m/s")?;
        check_nonnegative("rates", self.rates, "rad/s")?;
        Ok(())
    }
}

/// External force and torque noise: white noise through a first-order low-pass, exactly
/// discretised, stationary σ as given (before `noise_scale`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ForceNoiseConfig {
    /// Force σ per world axis, N (default 0.05, ≥ 0).
    pub sigma_force: f64,
    /// Torque σ per body axis, N·m (default 1e-3, ≥ 0).
    pub sigma_torque: f64,
    /// Low-pass cutoff frequency, Hz (default 10, range (0, 1e6]).
    pub cutoff: f64,
}

impl Default for ForceNoiseConfig {
    fn default() -> Self {
        Self {
            sigma_force: 0.05,
            sigma_torque: 1e-3,
            cutoff: 10.0,
        }
    }
}

impl ForceNoiseConfig {
    /// Checks every field; the error names the field relative to the force table.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_nonnegative("sigma_force", self.sigma_force, "N")?;
        check_nonnegative("sigma_torque", self.sigma_torque, "N*m")?;
        if !(self.cutoff.is_finite() && self.cutoff > 0.0 && self.cutoff <= 1e6) {
            return Err(ConfigError::new(
                "cutoff",
                self.cutoff,
                "must be in (0, 1e6] Hz",
            ));
        }
        Ok(())
    }
}

/// Allowed `disturbance.wind.direction_from`: −360° to 360°.
pub const DIRECTION_FROM_RANGE: AngleRange = AngleRange {
    lo_deg: -360.0,
    hi_deg: 360.0,
};

/// Mean wind, turbulence and gust (used by the wind cases only).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WindConfig {
    /// Mean wind at 20 ft, m/s, range [0, 50]. Absent: the case's value, 4 (wind) or 7.7
    /// (wind-strong). Scales the mean wind and the turbulence σ.
    pub w20: Option<f64>,
    /// Direction the wind blows from, rad of azimuth from +x toward +y (default 45°, range
    /// −360° to 360°). The mean wind velocity is −W(h)(cos, sin, 0) of it. The old key
    /// `direction_from_deg` (degrees) still reads.
    pub direction_from: f64,
    /// Dryden turbulence on (default true).
    pub turbulence: bool,
    /// The 1 − cos gust.
    pub gust: GustConfig,
}

impl Default for WindConfig {
    fn default() -> Self {
        Self {
            w20: None,
            direction_from: 45f64.to_radians(),
            turbulence: true,
            gust: GustConfig::default(),
        }
    }
}

impl WindConfig {
    /// Checks every field; the error names the field relative to the wind table.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if let Some(w20) = self.w20 {
            check_range("w20", w20, 0.0, 50.0, "m/s")?;
        }
        DIRECTION_FROM_RANGE.check("direction_from", self.direction_from)?;
        self.gust.validate().map_err(|e| e.within("gust"))
    }
}

/// The `disturbance` table of a scenario (design §7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DisturbanceConfig {
    /// The case: `nominal` (default), `noise`, `wind`, `wind-strong`.
    pub kind: DisturbanceKind,
    /// Multiplies every noise σ (sensor, force, torque; not the wind), default 1, range [0, 1000].
    pub noise_scale: f64,
    /// Sensor noise σ.
    pub sensor: SensorNoiseConfig,
    /// Force and torque noise.
    pub force: ForceNoiseConfig,
    /// Wind.
    pub wind: WindConfig,
}

impl DisturbanceConfig {
    /// The design document's values (§7) for case `kind`.
    pub fn preset(kind: DisturbanceKind) -> Self {
        Self {
            kind,
            noise_scale: 1.0,
            sensor: SensorNoiseConfig::default(),
            force: ForceNoiseConfig::default(),
            wind: WindConfig::default(),
        }
    }

    /// Checks every field; the error names the field relative to `disturbance`
    /// (e.g. `noise_scale`, `wind.w20`, `wind.gust.rise`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_range("noise_scale", self.noise_scale, 0.0, 1000.0, "")?;
        self.sensor.validate().map_err(|e| e.within("sensor"))?;
        self.force.validate().map_err(|e| e.within("force"))?;
        self.wind.validate().map_err(|e| e.within("wind"))
    }

    /// The 20 ft mean wind in effect, m/s: `wind.w20`, else the case's default.
    pub fn w20(&self) -> f64 {
        self.wind.w20.unwrap_or(self.kind.default_w20())
    }

    /// Whether [`Disturbances::sample_sensor`] can return non-zero noise.
    pub fn has_sensor_noise(&self) -> bool {
        let s = &self.sensor;
        self.kind.has_noise()
            && self.noise_scale > 0.0
            && (s.position > 0.0 || s.angles > 0.0 || s.velocity > 0.0 || s.rates > 0.0)
    }

    /// Whether [`Disturbances::force`] or [`Disturbances::torque`] can be non-zero.
    pub fn has_force_noise(&self) -> bool {
        self.kind.has_noise()
            && self.noise_scale > 0.0
            && (self.force.sigma_force > 0.0 || self.force.sigma_torque > 0.0)
    }

    /// Whether the case has wind (mean, turbulence, gust).
    pub fn has_wind(&self) -> bool {
        self.kind.has_wind()
    }
}

impl Default for DisturbanceConfig {
    fn default() -> Self {
        Self::preset(DisturbanceKind::Nominal)
    }
}

/// The runtime disturbance processes of one simulation.
///
/// Force and torque (per vehicle) and turbulence (shared) are held over each physics step and
/// move on in [`Disturbances::advance`]; sensor noise is drawn on demand. All processes start
/// from their stationary distributions at construction, so statistics hold from t = 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Disturbances {
    /// Scaled sensor σ (position, angles, velocity, rates); used only when `sensor_on`.
    sensor_sigma: [f64; 4],
    sensor_on: bool,
    /// Scaled force σ (N) and torque σ (N·m).
    sigma_force: f64,
    sigma_torque: f64,
    force_on: bool,
    cutoff: f64,
    /// AR(1) coefficients of the last propagated step length (starts at the nominal dt).
    ar1: Ar1,
    wind_on: bool,
    turbulence_on: bool,
    w20: f64,
    /// Unit vector the mean wind blows toward (the Dryden u axis), world frame.
    downwind: Vector3<f64>,
    /// Horizontal unit vector perpendicular to it, ẑ × downwind (the Dryden v axis).
    crosswind: Vector3<f64>,
    gust: GustConfig,
    gust_direction: Vector3<f64>,
    /// Start time of the current step, s.
    t: f64,
    /// Length of the current step, s.
    step: f64,
    started: bool,
    vehicles: Vec<VehicleNoise>,
    turbulence: Turbulence,
}

impl Disturbances {
    /// The processes of case `cfg` for `n_vehicles` vehicles, seeded by `seed`, for a nominal
    /// physics step `dt` (s). `cfg` should have passed [`DisturbanceConfig::validate`].
    pub fn new(cfg: &DisturbanceConfig, n_vehicles: usize, seed: u64, dt: f64) -> Self {
        let scale = cfg.noise_scale;
        let s = &cfg.sensor;
        let from = cfg.wind.direction_from;
        let downwind = -Vector3::new(from.cos(), from.sin(), 0.0);
        let w20 = cfg.w20();
        Self {
            sensor_sigma: [s.position, s.angles, s.velocity, s.rates].map(|x| x * scale),
            sensor_on: cfg.has_sensor_noise(),
            sigma_force: cfg.force.sigma_force * scale,
            sigma_torque: cfg.force.sigma_torque * scale,
            force_on: cfg.has_force_noise(),
            cutoff: cfg.force.cutoff,
            ar1: Ar1::new(cfg.force.cutoff, dt),
            wind_on: cfg.has_wind(),
            turbulence_on: cfg.has_wind() && cfg.wind.turbulence,
            w20,
            downwind,
            crosswind: Vector3::new(-downwind.y, downwind.x, 0.0),
            gust: cfg.wind.gust.clone(),
            gust_direction: cfg.wind.gust.unit_direction(),
            t: 0.0,
            step: dt,
            started: false,
            vehicles: (0..n_vehicles)
                .map(|i| VehicleNoise::new(seed, i))
                .collect(),
            turbulence: Turbulence::new(seed, w20, 0.0),
        }
    }

    /// Moves the per-physics-step processes (force and torque AR(1), Dryden turbulence) to the
    /// step that starts at time `t` (s) and lasts `dt` (s); `leader_altitude` is the leader's
    /// true z at `t` (m) and sets the turbulence parameters for this step. Call once per
    /// physics step. The processes move by the length of the previous step (as declared by
    /// the previous call), exactly, so shortened steps are handled; the first call and a
    /// repeated call with the same `t` do not move them.
    pub fn advance(&mut self, t: f64, leader_altitude: f64, dt: f64) {
        if self.started && t != self.t && self.step.is_finite() && self.step > 0.0 {
            let step = self.step;
            if self.force_on {
                if self.ar1.step != step {
                    self.ar1 = Ar1::new(self.cutoff, step);
                }
                for v in &mut self.vehicles {
                    v.step(&self.ar1);
                }
            }
            if self.turbulence_on {
                self.turbulence.propagate(step);
            }
        }
        self.started = true;
        self.t = t;
        self.step = dt;
        if self.turbulence_on {
            self.turbulence.set_altitude(self.w20, leader_altitude);
        }
    }

    /// Wind velocity (world frame, m/s) at altitude `h` (m) for the current step: mean wind
    /// W(h) + the shared turbulence + the gust at the step's start time. Zero outside the wind
    /// cases.
    pub fn wind(&self, h: f64) -> Vector3<f64> {
        if !self.wind_on {
            return Vector3::zeros();
        }
        let mut w = mean_wind_speed(self.w20, h) * self.downwind;
        if self.turbulence_on {
            w += self.turbulence_world();
        }
        w + self.gust.speed(self.t) * self.gust_direction
    }

    /// The mean wind velocity alone at altitude `h` (m), world frame, m/s (zero outside the
    /// wind cases).
    pub fn mean_wind(&self, h: f64) -> Vector3<f64> {
        if self.wind_on {
            mean_wind_speed(self.w20, h) * self.downwind
        } else {
            Vector3::zeros()
        }
    }

    /// Turbulence components (u along the mean wind, v horizontal to its left, w up) for the
    /// current step, m/s (zero when turbulence is off).
    pub fn turbulence(&self) -> Vector3<f64> {
        if self.turbulence_on {
            self.turbulence.components()
        } else {
            Vector3::zeros()
        }
    }

    fn turbulence_world(&self) -> Vector3<f64> {
        let c = self.turbulence.components();
        c.x * self.downwind + c.y * self.crosswind + Vector3::new(0.0, 0.0, c.z)
    }

    /// The Dryden parameters of the current step.
    pub fn dryden(&self) -> DrydenParams {
        *self.turbulence.params()
    }

    /// External force on `vehicle` (0-based) for the current step, world frame, N.
    /// Panics if `vehicle` is out of range.
    pub fn force(&self, vehicle: usize) -> Vector3<f64> {
        let v = &self.vehicles[vehicle];
        if self.force_on {
            self.sigma_force * v.force()
        } else {
            Vector3::zeros()
        }
    }

    /// External torque on `vehicle` (0-based) for the current step, body frame, N·m.
    /// Panics if `vehicle` is out of range.
    pub fn torque(&self, vehicle: usize) -> Vector3<f64> {
        let v = &self.vehicles[vehicle];
        if self.force_on {
            self.sigma_torque * v.torque()
        } else {
            Vector3::zeros()
        }
    }

    /// Sensor noise for `vehicle` (0-based) at one control update; zero (and no draw) in the
    /// nominal case. Panics if `vehicle` is out of range.
    pub fn sample_sensor(&mut self, vehicle: usize) -> SensorNoise {
        let v = &mut self.vehicles[vehicle];
        if self.sensor_on {
            v.sample(self.sensor_sigma)
        } else {
            SensorNoise::default()
        }
    }

    /// Position and angle noise for `vehicle` (0-based) at one control update: the part of
    /// [`Disturbances::sample_sensor`] the controllers use, with the same values, without the
    /// velocity and rate draws (their streams are separate, so skipping them changes nothing
    /// else). Zero (and no draw) in the nominal case. Panics if `vehicle` is out of range.
    pub fn sample_pose(&mut self, vehicle: usize) -> PoseNoise {
        let v = &mut self.vehicles[vehicle];
        if self.sensor_on {
            v.sample_pose(self.sensor_sigma)
        } else {
            PoseNoise::default()
        }
    }

    /// Number of vehicles.
    pub fn n_vehicles(&self) -> usize {
        self.vehicles.len()
    }

    /// Start time of the current step, s.
    pub fn time(&self) -> f64 {
        self.t
    }
}

impl Disturbances {
    /// Checks processes restored from a snapshot (design §10.4) against `fresh`, those of a
    /// new simulation of the same scenario: the same case (every σ, switch, wind and gust
    /// setting), one process set per vehicle, step coefficients that are the ones of their
    /// step, finite states. The error names the field.
    pub fn check_restored(&self, fresh: &Self) -> Result<(), ConfigError> {
        check::same("sensor_sigma", &self.sensor_sigma, &fresh.sensor_sigma)?;
        check::same("sensor_on", &self.sensor_on, &fresh.sensor_on)?;
        check::same("sigma_force", &self.sigma_force, &fresh.sigma_force)?;
        check::same("sigma_torque", &self.sigma_torque, &fresh.sigma_torque)?;
        check::same("force_on", &self.force_on, &fresh.force_on)?;
        check::same("cutoff", &self.cutoff, &fresh.cutoff)?;
        check::same("wind_on", &self.wind_on, &fresh.wind_on)?;
        check::same("turbulence_on", &self.turbulence_on, &fresh.turbulence_on)?;
        check::same("w20", &self.w20, &fresh.w20)?;
        check::same("downwind", &self.downwind, &fresh.downwind)?;
        check::same("crosswind", &self.crosswind, &fresh.crosswind)?;
        check::same("gust", &self.gust, &fresh.gust)?;
        check::same(
            "gust_direction",
            &self.gust_direction,
            &fresh.gust_direction,
        )?;
        let step = self.ar1.step;
        if !(step.is_finite() && step > 0.0) || self.ar1 != Ar1::new(self.cutoff, step) {
            return Err(ConfigError::new(
                "ar1",
                format!("{:?}", self.ar1),
                "must be the AR(1) coefficients of its step for the force cutoff",
            ));
        }
        check::nonnegative("t", self.t)?;
        if !(self.step.is_finite() && self.step > 0.0) {
            return Err(ConfigError::new(
                "step",
                self.step,
                "must be finite and > 0",
            ));
        }
        check::count("vehicles", self.vehicles.len(), fresh.vehicles.len())?;
        for (i, v) in self.vehicles.iter().enumerate() {
            v.check_restored()
                .map_err(|e| e.within(&format!("vehicles[{i}]")))?;
        }
        self.turbulence
            .check_restored(self.w20)
            .map_err(|e| e.within("turbulence"))
    }
}
