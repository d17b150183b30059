//! One vehicle's cascade controller (design §3, order of operations design §15): position loop →
//! exact thrust-vector inversion → attitude loop → torques → allocation.

use nalgebra::{Vector3, Vector4};
use serde::{Deserialize, Serialize};

use super::config::ControlConfig;
use super::law::{clamp_dir, wrap, ChannelInput, ChannelOutput};
use super::registry::{ChannelMemory, Law};
use crate::allocation::{Allocation, Allocator};
use crate::channel::Channel;
use crate::error::ConfigError;
use crate::params::PlantParams;

/// What the controller sees at an update (measured signals).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Measurement {
    /// Position, m.
    pub position: Vector3<f64>,
    /// Euler angles (roll, pitch, yaw), rad.
    pub euler: Vector3<f64>,
}

/// The setpoint the controller tracks: position (m) and yaw (rad).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Setpoint {
    pub position: Vector3<f64>,
    pub yaw: f64,
}

/// What an update produced (held until the next update).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ControlOutput {
    /// Motor speed commands, rad/s.
    pub motors: Vector4<f64>,
    /// Requested (U1, U2, U3, U4) after the thrust clamp.
    pub command: Vector4<f64>,
    /// Desired roll and pitch after the tilt clamp, rad.
    pub roll_d: f64,
    pub pitch_d: f64,
    /// Gains in effect per channel (x, y, z, roll, pitch, yaw).
    pub gains: [[f64; 3]; 6],
    /// The allocation result.
    pub allocation: Allocation,
}

/// Saturation directions reported by one update for the next one (per channel).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SaturationReport {
    pub dir: [i8; 6],
}

/// The controller's memory: everything a snapshot must hold.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CascadeState {
    /// Each channel's law memory (x, y, z, roll, pitch, yaw).
    pub channels: [ChannelMemory; 6],
    pub report: SaturationReport,
    pub output: ControlOutput,
}

/// A vehicle's controller with its allocator.
pub struct Cascade {
    /// Each channel's law (x, y, z, roll, pitch, yaw).
    laws: [Law; 6],
    allocator: Allocator,
    params: PlantParams,
    ts: f64,
    max_tilt: f64,
}

impl Cascade {
    pub fn new(cfg: &ControlConfig, params: &PlantParams) -> Result<Self, ConfigError> {
        let mut laws = Vec::with_capacity(6);
        for ch in Channel::ALL {
            laws.push(Law::new(cfg, ch)?);
        }
        let laws: [Law; 6] = match laws.try_into() {
            Ok(l) => l,
            Err(_) => unreachable!("six channels"),
        };
        Ok(Self {
            laws,
            allocator: Allocator::new(params, cfg.alloc.method),
            params: params.clone(),
            ts: cfg.period,
            max_tilt: cfg.max_tilt,
        })
    }

    /// One control update (design §15 order). `grounded` freezes the x, y, roll, pitch integrators.
    pub fn update(
        &mut self,
        state: &mut CascadeState,
        meas: &Measurement,
        sp: &Setpoint,
        grounded: bool,
    ) -> ControlOutput {
        let p = &self.params;
        let g = p.g;
        let ts = self.ts;
        let blocked = state.report.dir;
        let st = &mut state.channels;
        let input = |error, blocked, frozen| ChannelInput {
            error,
            wrapped: false,
            period: ts,
            blocked,
            frozen,
        };
        let psi = meas.euler.z;
        let (spsi, cpsi) = psi.sin_cos();

        // Outer loop.
        let ex = sp.position.x - meas.position.x;
        let ey = sp.position.y - meas.position.y;
        let ez = sp.position.z - meas.position.z;
        let ox = self.laws[0].update(&mut st[0], &input(ex, blocked[0], grounded));
        let oy = self.laws[1].update(&mut st[1], &input(ey, blocked[1], grounded));
        let oz = self.laws[2].update(&mut st[2], &input(ez, blocked[2], false));
        let (ax, ay, az) = (ox.u, oy.u, oz.u);

        // Exact thrust-vector inversion, roll and pitch clamped independently.
        let gz = g + az;
        let norm = (ax * ax + ay * ay + gz * gz).sqrt();
        let pitch_raw = (ax * cpsi + ay * spsi).atan2(gz);
        let roll_raw = ((ax * spsi - ay * cpsi) / norm).clamp(-1.0, 1.0).asin();
        let (pitch_d, s_pitch) = clamp_dir(pitch_raw, -self.max_tilt, self.max_tilt);
        let (roll_d, s_roll) = clamp_dir(roll_raw, -self.max_tilt, self.max_tilt);

        // Thrust with the measured angles.
        let cphi = meas.euler.x.cos();
        let cth = meas.euler.y.cos();
        let u1_raw = p.m * gz / (cphi * cth);
        let (t_lo, t_hi) = p.thrust_bounds();
        let (u1, s_thrust) = clamp_dir(u1_raw, t_lo, t_hi);

        // Inner loop.
        let e_roll = roll_d - meas.euler.x;
        let e_pitch = pitch_d - meas.euler.y;
        let e_yaw = wrap(sp.yaw - psi);
        let oroll = self.laws[3].update(&mut st[3], &input(e_roll, blocked[3], grounded));
        let opitch = self.laws[4].update(&mut st[4], &input(e_pitch, blocked[4], grounded));
        let yaw = ChannelInput {
            wrapped: true,
            ..input(e_yaw, blocked[5], false)
        };
        let oyaw = self.laws[5].update(&mut st[5], &yaw);

        let command = Vector4::new(u1, p.ixx * oroll.u, p.iyy * opitch.u, p.izz * oyaw.u);
        let allocation = self.allocator.allocate(&command);

        // Saturation report for the next update (design §15).
        let sgn_c = if cpsi >= 0.0 { 1 } else { -1 };
        let or = |own: i8, other: i8| if own != 0 { own } else { other };
        let unmet = allocation.unmet;
        state.report.dir = [
            or(ox.dir, s_pitch * sgn_c),
            or(oy.dir, -s_roll * sgn_c),
            or(oz.dir, if s_thrust != 0 { s_thrust } else { unmet[0] }),
            or(oroll.dir, unmet[1]),
            or(opitch.dir, unmet[2]),
            or(oyaw.dir, unmet[3]),
        ];

        let gains = [ox, oy, oz, oroll, opitch, oyaw].map(|o: ChannelOutput| [o.kp, o.ki, o.kd]);
        let out = ControlOutput {
            motors: allocation.omega,
            command,
            roll_d,
            pitch_d,
            gains,
            allocation,
        };
        state.output = out;
        out
    }
}
