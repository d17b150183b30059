//! Named outputs of a simulation (design §1): one table shared by the CLI's CSV columns and the
//! FMU's output variables. The simulation reads them ([`crate::Simulation::signal`]).

use std::collections::HashMap;

use crate::channel::Channel;

/// What a vehicle signal measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VehicleQuantity {
    /// True state component 0..12: x, y, z, roll, pitch, yaw, vx, vy, vz, roll_rate, pitch_rate, yaw_rate.
    State(u8),
    /// Motor speed 0..4, rad/s.
    Motor(u8),
    /// Formation target r_i: 0..3 = x, y, z, yaw.
    Reference(u8),
    /// Controller setpoint: 0..3 = x, y, z, yaw.
    Setpoint(u8),
    /// Target minus true position: 0..3 = x, y, z.
    Error(u8),
    /// Gain in effect: channel, 0..3 = kp, ki, kd.
    Gain(Channel, u8),
}

/// A signal's identity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SignalId {
    /// Vehicle index (0-based) and quantity.
    Vehicle(usize, VehicleQuantity),
    /// Distance error of a pair of vehicles (0-based indices, i < j), m.
    Pair(usize, usize),
    /// Running formation MSE of axis 0..3, m².
    Mse(u8),
}

const STATE_NAMES: [&str; 12] = [
    "x",
    "y",
    "z",
    "roll",
    "pitch",
    "yaw",
    "vx",
    "vy",
    "vz",
    "roll_rate",
    "pitch_rate",
    "yaw_rate",
];
const REF_NAMES: [&str; 4] = ["x", "y", "z", "yaw"];
const AXES: [&str; 3] = ["x", "y", "z"];
const GAINS: [&str; 3] = ["kp", "ki", "kd"];

/// Signal names and ids in output order.
#[derive(Debug, Clone)]
pub struct SignalTable {
    names: Vec<String>,
    ids: Vec<SignalId>,
    index: HashMap<String, usize>,
}

impl SignalTable {
    /// The table for a formation of `n` vehicles.
    pub fn new(n: usize) -> Self {
        let mut names = Vec::new();
        let mut ids = Vec::new();
        let mut add = |name: String, id: SignalId| {
            names.push(name);
            ids.push(id);
        };
        for i in 0..n {
            let u = format!("uav{}", i + 1);
            for (q, s) in STATE_NAMES.iter().enumerate() {
                add(
                    format!("{u}.{s}"),
                    SignalId::Vehicle(i, VehicleQuantity::State(q as u8)),
                );
            }
            for m in 0..4u8 {
                add(
                    format!("{u}.motor.w{}", m + 1),
                    SignalId::Vehicle(i, VehicleQuantity::Motor(m)),
                );
            }
            for (q, s) in REF_NAMES.iter().enumerate() {
                add(
                    format!("{u}.ref.{s}"),
                    SignalId::Vehicle(i, VehicleQuantity::Reference(q as u8)),
                );
            }
            for (q, s) in REF_NAMES.iter().enumerate() {
                add(
                    format!("{u}.setpoint.{s}"),
                    SignalId::Vehicle(i, VehicleQuantity::Setpoint(q as u8)),
                );
            }
            for (q, s) in AXES.iter().enumerate() {
                add(
                    format!("{u}.err.{s}"),
                    SignalId::Vehicle(i, VehicleQuantity::Error(q as u8)),
                );
            }
            for ch in Channel::ALL {
                for (q, s) in GAINS.iter().enumerate() {
                    add(
                        format!("{u}.gain.{ch}.{s}"),
                        SignalId::Vehicle(i, VehicleQuantity::Gain(ch, q as u8)),
                    );
                }
            }
        }
        for i in 0..n {
            for j in i + 1..n {
                let name = if n < 10 {
                    format!("formation.pair{}{}", i + 1, j + 1)
                } else {
                    format!("formation.pair{}_{}", i + 1, j + 1)
                };
                add(name, SignalId::Pair(i, j));
            }
        }
        for (q, s) in AXES.iter().enumerate() {
            add(format!("mse.{s}"), SignalId::Mse(q as u8));
        }
        let index = names
            .iter()
            .enumerate()
            .map(|(k, n)| (n.clone(), k))
            .collect();
        Self { names, ids, index }
    }

    pub fn names(&self) -> &[String] {
        &self.names
    }

    pub fn ids(&self) -> &[SignalId] {
        &self.ids
    }

    pub fn len(&self) -> usize {
        self.names.len()
    }

    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    pub fn id(&self, name: &str) -> Option<SignalId> {
        self.index.get(name).map(|&k| self.ids[k])
    }
}
