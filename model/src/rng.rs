//! Random streams: one user seed, one independent ChaCha8 stream per random process.
//!
//! Every generator in the model is `ChaCha8Rng::seed_from_u64(seed)` followed by
//! `set_stream(id)`; the ids are defined here and nowhere else. Streams with the same key and
//! different ids are independent ChaCha keystreams, so a process's draws do not depend on how
//! many other processes exist or in which order they are sampled (design §7).
//!
//! | stream id              | process                                                        |
//! |------------------------|----------------------------------------------------------------|
//! | 0                      | reserved: ChaCha's default stream, never used by the model      |
//! | 1                      | shared Dryden turbulence field (u, v, w, every physics step)     |
//! | 2 ..= 2^32 − 1         | free for future model-wide processes                            |
//! | 2^32 + 16 i + 0        | vehicle i (0-based) sensor noise on position (x, y, z)          |
//! | 2^32 + 16 i + 1        | vehicle i sensor noise on Euler angles (roll, pitch, yaw)       |
//! | 2^32 + 16 i + 2        | vehicle i sensor noise on velocity (vx, vy, vz)                 |
//! | 2^32 + 16 i + 3        | vehicle i sensor noise on Euler rates (roll, pitch, yaw rates)  |
//! | 2^32 + 16 i + 4        | vehicle i external force, world frame (x, y, z)                 |
//! | 2^32 + 16 i + 5        | vehicle i external torque, body frame (x, y, z)                 |
//! | 2^32 + 16 i + 6        | vehicle i packet losses on the leader link (followers only)     |
//! | 2^32 + 16 i + 7 ..= 15 | reserved for further per-vehicle channels                       |

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// First id of the per-vehicle block.
const VEHICLE_BASE: u64 = 1 << 32;
/// Ids reserved per vehicle.
const VEHICLE_STRIDE: u64 = 16;

/// A per-vehicle random channel (the low nibble of its stream id).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VehicleChannel {
    /// Sensor noise on position.
    SensorPosition = 0,
    /// Sensor noise on Euler angles.
    SensorAngles = 1,
    /// Sensor noise on velocity.
    SensorVelocity = 2,
    /// Sensor noise on Euler rates.
    SensorRates = 3,
    /// External force (world frame).
    Force = 4,
    /// External torque (body frame).
    Torque = 5,
    /// Packet losses of the leader's measurements on the way to this follower.
    Link = 6,
}

/// A random process of the model, i.e. one row of the table above.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stream {
    /// The shared turbulence field.
    Turbulence,
    /// One channel of one vehicle (0-based index).
    Vehicle {
        vehicle: usize,
        channel: VehicleChannel,
    },
}

impl Stream {
    /// The ChaCha stream id of this process.
    pub fn id(self) -> u64 {
        match self {
            Stream::Turbulence => 1,
            Stream::Vehicle { vehicle, channel } => {
                VEHICLE_BASE + VEHICLE_STRIDE * vehicle as u64 + channel as u64
            }
        }
    }

    /// The generator of this process for `seed`, positioned at the start of its stream.
    pub fn rng(self, seed: u64) -> ChaCha8Rng {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(self.id());
        rng
    }
}
