//! One vehicle's control update as the closed loop runs it (design §15): measure the pose (true
//! position and angles plus the vehicle's sensor noise), choose the setpoint (the leader tracks
//! the reference; a follower its slot around the leader's measurement or around the
//! reference), run the cascade. The closed loop ([`crate::sim::Simulation`]) and the
//! QuadController FMU both call [`update`], so one vehicle's controller is the same code in
//! either shape.

use nalgebra::Vector3;

use super::cascade::{Cascade, CascadeState, ControlOutput, Measurement, Setpoint};
use crate::disturbance::PoseNoise;
use crate::formation::slot_sc;
use crate::plant::PlantState;
use crate::reference::RefPoint;

/// What a vehicle's setpoint comes from at an update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Guide<'a> {
    /// The leader: the reference itself (position m, yaw rad).
    Reference(&'a RefPoint),
    /// A follower of the leader's measurement (m, rad) as its link delivers it: its slot
    /// around that position, in that yaw's frame, and that yaw.
    LeaderMeasurement(&'a Measurement),
    /// A follower of the reference (virtual structure): its slot around the reference, with
    /// `(sin, cos)` of the reference yaw already computed, and the reference yaw.
    ReferenceSlot(&'a RefPoint, (f64, f64)),
}

/// What one update measured, tracked and commanded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleUpdate {
    /// The measured pose the controller used (m, rad).
    pub measurement: Measurement,
    /// The setpoint it tracked (m, rad).
    pub setpoint: Setpoint,
    /// The cascade's output (motor commands rad/s, gains, allocation).
    pub output: ControlOutput,
}

/// The measured pose: the true position and Euler angles plus the sensor noise, when there is
/// any (without noise the true values pass unchanged, signed zeros included).
#[inline]
pub fn measure(plant: &PlantState, noise: Option<&PoseNoise>) -> Measurement {
    let mut m = Measurement {
        position: plant.position,
        euler: plant.euler,
    };
    if let Some(noise) = noise {
        m.position += noise.position;
        m.euler += noise.euler;
    }
    m
}

/// The setpoint `guide` gives a vehicle whose formation offset is `offset` (m, leader's yaw
/// frame).
#[inline]
pub fn setpoint(guide: &Guide, offset: &Vector3<f64>) -> Setpoint {
    match *guide {
        Guide::Reference(r) => Setpoint {
            position: r.position,
            yaw: r.yaw,
        },
        Guide::LeaderMeasurement(leader) => Setpoint {
            position: slot_sc(&leader.position, leader.euler.z.sin_cos(), offset),
            yaw: leader.euler.z,
        },
        Guide::ReferenceSlot(r, sc) => Setpoint {
            position: slot_sc(&r.position, sc, offset),
            yaw: r.yaw,
        },
    }
}

/// One control update of one vehicle: measures `plant` (its true state) with `noise`, takes
/// the setpoint of `guide` for formation offset `offset` (m) and runs the cascade on `memory`;
/// `grounded` freezes the x, y, roll and pitch integrators.
pub fn update(
    cascade: &mut Cascade,
    memory: &mut CascadeState,
    plant: &PlantState,
    grounded: bool,
    noise: Option<&PoseNoise>,
    guide: &Guide,
    offset: &Vector3<f64>,
) -> VehicleUpdate {
    let measurement = measure(plant, noise);
    let setpoint = setpoint(guide, offset);
    let output = cascade.update(memory, &measurement, &setpoint, grounded);
    VehicleUpdate {
        measurement,
        setpoint,
        output,
    }
}
