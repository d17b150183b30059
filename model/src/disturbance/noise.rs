//! Sensor noise and the low-pass filtered external force and torque (design §7, case `noise`).
//!
//! Force and torque: each axis is a first-order low-pass (cutoff f_c) of white noise, i.e. an
//! Ornstein–Uhlenbeck process with time constant 1/(2π f_c). It is sampled exactly over a step
//! of length Δ as the AR(1) recursion ξ ← a ξ + √(1 − a²) n, a = exp(−2π f_c Δ), n ~ N(0, 1),
//! on a unit-variance state ξ; the output is σ ξ. The state starts from the stationary
//! distribution N(0, 1), so the output has standard deviation exactly σ at every step and for
//! any Δ (including the shortened steps of `step_to`), and lag-one correlation a.

use nalgebra::Vector3;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::error::ConfigError;
use crate::rng::{Stream, VehicleChannel};
use crate::sim::check;

/// Sensor noise added to one vehicle's measured state at one control update.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SensorNoise {
    /// Position noise (x, y, z), m.
    pub position: Vector3<f64>,
    /// Euler angle noise (roll, pitch, yaw), rad.
    pub euler: Vector3<f64>,
    /// Velocity noise (vx, vy, vz), m/s.
    pub velocity: Vector3<f64>,
    /// Euler rate noise (roll, pitch, yaw rates), rad/s.
    pub rates: Vector3<f64>,
}

/// Three independent standard normal draws.
pub(crate) fn normal3(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    let x: f64 = rng.sample(StandardNormal);
    let y: f64 = rng.sample(StandardNormal);
    let z: f64 = rng.sample(StandardNormal);
    Vector3::new(x, y, z)
}

/// Exact AR(1) coefficients of a unit-variance first-order low-pass over one step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Ar1 {
    /// Step length the coefficients were computed for, s.
    pub step: f64,
    /// Memory a = exp(−2π f_c Δ).
    pub a: f64,
    /// Innovation gain √(1 − a²).
    pub b: f64,
}

impl Ar1 {
    /// Coefficients for cutoff `cutoff` (Hz) and step `step` (s).
    pub fn new(cutoff: f64, step: f64) -> Self {
        let rate = 2.0 * std::f64::consts::PI * cutoff * step;
        // 1 − a² = −expm1(−2·rate): accurate even when rate is tiny.
        Self {
            step,
            a: (-rate).exp(),
            b: (-(-2.0 * rate).exp_m1()).sqrt(),
        }
    }
}

/// The random state of one vehicle: its four sensor streams and its force and torque processes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct VehicleNoise {
    position: ChaCha8Rng,
    angles: ChaCha8Rng,
    velocity: ChaCha8Rng,
    rates: ChaCha8Rng,
    force_rng: ChaCha8Rng,
    torque_rng: ChaCha8Rng,
    /// Unit-variance force state (world x, y, z).
    force: Vector3<f64>,
    /// Unit-variance torque state (body x, y, z).
    torque: Vector3<f64>,
}

impl VehicleNoise {
    /// The streams of vehicle `vehicle` for `seed`, with force and torque drawn from their
    /// stationary distribution.
    pub(crate) fn new(seed: u64, vehicle: usize) -> Self {
        let rng = |channel| Stream::Vehicle { vehicle, channel }.rng(seed);
        let mut force_rng = rng(VehicleChannel::Force);
        let mut torque_rng = rng(VehicleChannel::Torque);
        let force = normal3(&mut force_rng);
        let torque = normal3(&mut torque_rng);
        Self {
            position: rng(VehicleChannel::SensorPosition),
            angles: rng(VehicleChannel::SensorAngles),
            velocity: rng(VehicleChannel::SensorVelocity),
            rates: rng(VehicleChannel::SensorRates),
            force_rng,
            torque_rng,
            force,
            torque,
        }
    }

    /// Advances force and torque by one AR(1) step.
    pub(crate) fn step(&mut self, c: &Ar1) {
        self.force = c.a * self.force + c.b * normal3(&mut self.force_rng);
        self.torque = c.a * self.torque + c.b * normal3(&mut self.torque_rng);
    }

    /// Unit-variance force state.
    pub(crate) fn force(&self) -> Vector3<f64> {
        self.force
    }

    /// Unit-variance torque state.
    pub(crate) fn torque(&self) -> Vector3<f64> {
        self.torque
    }

    /// One sensor sample with standard deviations `sigma` = (position, angles, velocity, rates).
    /// Every stream advances by three draws whatever the σ, so later samples do not depend on
    /// which signals a controller uses.
    pub(crate) fn sample(&mut self, sigma: [f64; 4]) -> SensorNoise {
        SensorNoise {
            position: sigma[0] * normal3(&mut self.position),
            euler: sigma[1] * normal3(&mut self.angles),
            velocity: sigma[2] * normal3(&mut self.velocity),
            rates: sigma[3] * normal3(&mut self.rates),
        }
    }
}

impl VehicleNoise {
    /// Checks a vehicle's processes restored from a snapshot (design §10.4): finite states.
    pub(crate) fn check_restored(&self) -> Result<(), ConfigError> {
        check::finite_all("force", &self.force)?;
        check::finite_all("torque", &self.torque)
    }
}
