//! The leader–follower communication link (`[formation.link]`): what a follower knows of the
//! leader when it follows the leader's measurement.
//!
//! The leader sends its measurement at the control updates t_j = j·P (P = `period`, a multiple
//! of `ctrl.period`; 0 means every update). Each follower receives each packet or loses it on a
//! stream of its own ([`crate::rng::VehicleChannel::Link`]), independently of the other
//! followers. At the update t_k a follower acts on the leader measurement of the latest update
//! j·P ≤ t_k − d that it received (d = `delay`, a multiple of `ctrl.period`); the packet of
//! t = 0 is always received (the formation starts from a known state), so before any later
//! packet arrives the follower uses the leader measurement of t = 0. All zeros (the default)
//! is the ideal link: the follower uses the measurement of t_k itself.
//!
//! Losses: `loss` is the long-run fraction of packets lost. With `burst = 0` each packet is
//! lost independently with probability `loss` (Bernoulli). With `burst = L ≥ 1` losses come
//! in bursts from a two-state Gilbert chain: a lost packet is followed by another lost one
//! with probability 1 − 1/L (so bursts have mean length L packets), a received one by a lost
//! one with probability loss/(L·(1 − loss)), and the first packet after t = 0 is lost with
//! probability `loss` (the chain starts stationary).

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::control::cascade::Measurement;
use crate::error::ConfigError;
use crate::rng::{Stream, VehicleChannel};

/// Largest transport delay, s.
pub const MAX_DELAY: f64 = 10.0;
/// Largest sending period, s.
pub const MAX_PERIOD: f64 = 10.0;
/// Largest mean burst length, packets.
pub const MAX_BURST: f64 = 1.0e6;
/// Most control periods a delay may span (the history a simulation keeps per formation).
pub const MAX_DELAY_UPDATES: u64 = 100_000;

/// Link settings (`[formation.link]`); all zeros is the ideal link.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LinkConfig {
    /// Transport delay d, s: a multiple of `ctrl.period` in [0, 10] (0 = none).
    pub delay: f64,
    /// Sending period P, s: a multiple of `ctrl.period` in [0, 10] (0 = every control update).
    pub period: f64,
    /// Long-run fraction of packets lost, in [0, 1).
    pub loss: f64,
    /// Mean length of a loss burst, packets: 0 = independent (Bernoulli) losses, else in
    /// [max(1, loss/(1 − loss)), 1e6] (Gilbert chain).
    pub burst: f64,
}

impl LinkConfig {
    /// Whether the link differs from the ideal one.
    pub fn is_active(&self) -> bool {
        *self != LinkConfig::default()
    }

    /// Checks the ranges and that delay and period are multiples of the control period
    /// `ctrl_period` (s). Fields are named within `link`.
    pub fn validate(&self, ctrl_period: f64) -> Result<(), ConfigError> {
        let multiple = |field: &str, v: f64, max: f64| -> Result<u64, ConfigError> {
            if !(v.is_finite() && (0.0..=max).contains(&v)) {
                return Err(ConfigError::new(
                    field,
                    v,
                    format!("must be in [0, {max}] s, a multiple of ctrl.period = {ctrl_period} s"),
                ));
            }
            let n = v / ctrl_period;
            if (n - n.round()).abs() > 1e-9 * n.max(1.0) {
                return Err(ConfigError::new(
                    field,
                    v,
                    format!("must be a multiple of ctrl.period = {ctrl_period} s"),
                ));
            }
            Ok(n.round() as u64)
        };
        let updates = multiple("delay", self.delay, MAX_DELAY)?;
        if updates > MAX_DELAY_UPDATES {
            return Err(ConfigError::new(
                "delay",
                self.delay,
                format!(
                    "must span at most {MAX_DELAY_UPDATES} control periods (at most {} s with \
                     ctrl.period = {ctrl_period} s)",
                    MAX_DELAY_UPDATES as f64 * ctrl_period
                ),
            ));
        }
        multiple("period", self.period, MAX_PERIOD)?;
        if !(self.loss.is_finite() && (0.0..1.0).contains(&self.loss)) {
            return Err(ConfigError::new("loss", self.loss, "must be in [0, 1)"));
        }
        if self.burst != 0.0 {
            let min = (self.loss / (1.0 - self.loss)).max(1.0);
            if !(self.burst.is_finite() && self.burst >= min && self.burst <= MAX_BURST) {
                return Err(ConfigError::new(
                    "burst",
                    self.burst,
                    format!(
                        "must be 0 (independent losses) or in [{min}, {MAX_BURST}] packets \
                         (at least 1 and at least loss/(1 - loss) for loss = {})",
                        self.loss
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The delay in control periods of `ctrl_period` s.
    pub fn delay_updates(&self, ctrl_period: f64) -> u64 {
        (self.delay / ctrl_period).round() as u64
    }

    /// The sending period in control periods (1 when `period` is 0).
    pub fn period_updates(&self, ctrl_period: f64) -> u64 {
        ((self.period / ctrl_period).round() as u64).max(1)
    }
}

/// One follower's packet-loss process: which of the leader's packets it receives.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LossProcess {
    loss: f64,
    burst: f64,
    /// Gilbert chain: whether the last packet was lost (`None` before the first draw).
    lost: Option<bool>,
    rng: ChaCha8Rng,
}

impl LossProcess {
    /// The loss process of follower `vehicle` (0-based) for `seed`.
    pub fn new(cfg: &LinkConfig, seed: u64, vehicle: usize) -> Self {
        Self {
            loss: cfg.loss,
            burst: cfg.burst,
            lost: None,
            rng: Stream::Vehicle {
                vehicle,
                channel: VehicleChannel::Link,
            }
            .rng(seed),
        }
    }

    /// Whether the next packet (after the one of t = 0) is received. Draws one uniform number
    /// per packet from the follower's own stream, none when `loss` is 0.
    pub fn receive(&mut self) -> bool {
        if self.loss == 0.0 {
            return true;
        }
        let u: f64 = self.rng.random();
        let lost = if self.burst == 0.0 {
            u < self.loss
        } else {
            let to_lost = match self.lost {
                None => self.loss,
                Some(true) => 1.0 - 1.0 / self.burst,
                Some(false) => self.loss / (self.burst * (1.0 - self.loss)),
            };
            u < to_lost
        };
        self.lost = Some(lost);
        !lost
    }
}

/// What reaches the followers at an update.
enum Arrival {
    /// The first update (t = 0): every follower holds the leader's measurement.
    First,
    /// A packet, received by each follower unless its loss process drops it.
    Packet(Measurement),
    /// No packet is due.
    Nothing,
}

/// The link of a formation: the leader's recent measurements and what each follower holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinkState {
    /// Control updates so far (the index of the next one).
    update: u64,
    /// The leader measurements of the last `delay + 1` updates, update j at j mod len.
    history: Vec<Measurement>,
    /// Per vehicle (the leader's entry unused): the leader measurement it acts on.
    held: Vec<Measurement>,
    /// Per vehicle (the leader's entry unused): its loss process.
    losses: Vec<LossProcess>,
    delay: u64,
    period: u64,
}

impl LinkState {
    /// The link of `n` vehicles under `cfg` with control period `ctrl_period` (s) and `seed`.
    pub fn new(cfg: &LinkConfig, ctrl_period: f64, n: usize, seed: u64) -> Self {
        let delay = cfg.delay_updates(ctrl_period);
        Self {
            update: 0,
            history: vec![Measurement::default(); delay as usize + 1],
            held: vec![Measurement::default(); n],
            losses: (0..n).map(|i| LossProcess::new(cfg, seed, i)).collect(),
            delay,
            period: cfg.period_updates(ctrl_period),
        }
    }

    /// Checks that a restored state fits a formation of `n` vehicles under `cfg`: its lengths,
    /// delay, period and loss settings, and finite measurements.
    pub fn check(&self, cfg: &LinkConfig, ctrl_period: f64, n: usize) -> Result<(), ConfigError> {
        let finite = |m: &Measurement| {
            m.position
                .iter()
                .chain(m.euler.iter())
                .all(|v| v.is_finite())
        };
        if let Some(i) = self.history.iter().position(|m| !finite(m)) {
            return Err(ConfigError::new(
                format!("snapshot.link.history[{i}]"),
                format!("{:?}", self.history[i]),
                "must be finite",
            ));
        }
        if let Some(i) = self.held.iter().position(|m| !finite(m)) {
            return Err(ConfigError::new(
                format!("snapshot.link.held[{i}]"),
                format!("{:?}", self.held[i]),
                "must be finite",
            ));
        }
        let fresh = LinkState::new(cfg, ctrl_period, n, 0);
        let fits = self.history.len() == fresh.history.len()
            && self.held.len() == n
            && self.losses.len() == n
            && self.delay == fresh.delay
            && self.period == fresh.period
            && self
                .losses
                .iter()
                .all(|l| l.loss == cfg.loss && l.burst == cfg.burst);
        if fits {
            Ok(())
        } else {
            Err(ConfigError::new(
                "snapshot.link",
                format!("{} history entries", self.history.len()),
                format!(
                    "must be the link of this scenario ({} history entries, {n} vehicles)",
                    fresh.history.len()
                ),
            ))
        }
    }

    /// Starts control update k with the leader's measurement `leader`: stores it and delivers
    /// to every follower the packet that arrives now (the one sent `delay` updates ago, if it
    /// was sent and is received). Call once per update, before [`Self::held`].
    pub fn update(&mut self, leader: Measurement) {
        match self.arriving(&leader) {
            Arrival::First => self.held.fill(leader),
            Arrival::Packet(packet) => {
                for (held, loss) in self.held.iter_mut().zip(&mut self.losses).skip(1) {
                    if loss.receive() {
                        *held = packet;
                    }
                }
            }
            Arrival::Nothing => {}
        }
        let k = self.update;
        let len = self.history.len() as u64;
        self.history[(k % len) as usize] = leader;
        self.update = k + 1;
    }

    /// What follower `i` acts on at the coming update if the leader measures `leader` there:
    /// [`Self::update`] followed by [`Self::held`], with the link left as it is (the loss
    /// draw is made on a copy of the follower's stream). A controller on its own (the
    /// QuadController FMU) asks this while the inputs of an update may still change.
    pub fn peek(&self, leader: &Measurement, i: usize) -> Measurement {
        match self.arriving(leader) {
            Arrival::First => *leader,
            Arrival::Packet(packet) if self.losses[i].clone().receive() => packet,
            _ => self.held[i],
        }
    }

    /// The packet that reaches the followers at the coming update (the one sent `delay`
    /// updates ago, if one was sent then), with the leader measuring `leader` now.
    fn arriving(&self, leader: &Measurement) -> Arrival {
        let k = self.update;
        if k == 0 {
            return Arrival::First;
        }
        if k > self.delay && (k - self.delay).is_multiple_of(self.period) {
            let len = self.history.len() as u64;
            // Without delay the packet is this update's measurement (the history's one slot).
            let packet = if self.delay == 0 {
                *leader
            } else {
                self.history[((k - self.delay) % len) as usize]
            };
            return Arrival::Packet(packet);
        }
        Arrival::Nothing
    }

    /// The leader measurement follower `i` acts on at the current update.
    pub fn held(&self, i: usize) -> &Measurement {
        &self.held[i]
    }
}
