//! Fuzzy gain scheduling of the PID (design §3.1, the paper's Eq. 6–9; Zhao–Tomizuka–Isaka):
//! [`FuzzyPidLaw`] is the channel law of `controller = "fuzzy"` (design §3.1), the PID of
//! `pid.rs` with scheduled gains.

use serde::{Deserialize, Serialize};

use super::law::{ChannelInput, ChannelLaw, ChannelOutput};
use super::pid::{PidConfig, PidState};
use crate::channel::Channel;
use crate::error::{check_positive, check_range, ConfigError};
use crate::fuzzy::{FuzzySystem, InputMf, OutputMfs, RuleSet};
use crate::names::{Choice, Named};

/// How the integral gain follows from the scheduled α.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum KiLaw {
    /// The paper's Eq. 8: α = α_min + (α_max − α_min) K'α, Ki = α Kp² / Kd.
    #[default]
    Paper,
    /// Zhao–Tomizuka–Isaka's own law: α = α_max − (α_max − α_min) K'α (α ∈ [2, 5]),
    /// Ki = Kp² / (α Kd). A larger y_α means more integral action in both laws.
    Zti,
}

impl Named for KiLaw {
    const WHAT: &'static str = "integral-gain law";
    const CHOICES: &'static [Choice<Self>] = &[
        Choice {
            value: KiLaw::Paper,
            name: "paper",
            help: "the paper's Eq. 8",
        },
        Choice {
            value: KiLaw::Zti,
            name: "zti",
            help: "Zhao-Tomizuka-Isaka's own law",
        },
    ];
}

crate::named_str!(KiLaw);

/// One channel's fuzzy PID: gain bounds, normalisation ranges, membership functions, rules.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FuzzyConfig {
    /// Lower bound of the scheduled Kp (same units as `pid.<ch>.kp`).
    pub kp_min: f64,
    /// Upper bound of the scheduled Kp.
    pub kp_max: f64,
    /// Lower bound of the scheduled Kd.
    pub kd_min: f64,
    /// Upper bound of the scheduled Kd.
    pub kd_max: f64,
    /// Lower bound of α (dimensionless).
    pub alpha_min: f64,
    /// Upper bound of α (dimensionless).
    pub alpha_max: f64,
    /// Error that maps to the edge of the input universe: e_n = clamp(2 e / e_max, −2, 2) (m or rad).
    pub e_max: f64,
    /// Error rate that maps to the edge: ė_n = clamp(2 D / de_max, −2, 2) (m/s or rad/s).
    pub de_max: f64,
    /// Membership functions of the error input.
    #[serde(default)]
    pub e_mf: InputMf,
    /// Membership functions of the error-rate input.
    #[serde(default)]
    pub de_mf: InputMf,
    /// Rule tables (Table 1 for all three outputs by default).
    #[serde(default)]
    pub rules: RuleSet,
    /// Output term centers (the paper's −2..2 by default). Left out of the serialised form
    /// while default, so the paper's configuration text and everything hashed from it are what
    /// they were before the centers could move; [`crate::Scenario::get`] and `set` address it
    /// either way.
    #[serde(default, skip_serializing_if = "OutputMfs::is_default")]
    pub out_mf: OutputMfs,
}

impl FuzzyConfig {
    /// Checks ranges, ordering and the integral-gain stability bound (design §3).
    pub fn validate(&self, law: KiLaw) -> Result<(), ConfigError> {
        check_positive("kp_min", self.kp_min, "")?;
        if !(self.kp_max.is_finite() && self.kp_max >= self.kp_min) {
            return Err(ConfigError::new(
                "kp_max",
                self.kp_max,
                format!("must be >= kp_min = {}", self.kp_min),
            ));
        }
        check_positive("kd_min", self.kd_min, "")?;
        if !(self.kd_max.is_finite() && self.kd_max >= self.kd_min) {
            return Err(ConfigError::new(
                "kd_max",
                self.kd_max,
                format!("must be >= kd_min = {}", self.kd_min),
            ));
        }
        match law {
            KiLaw::Paper => {
                check_range("alpha_min", self.alpha_min, 0.0, f64::MAX, "")?;
                if !(self.alpha_max.is_finite() && self.alpha_max >= self.alpha_min) {
                    return Err(ConfigError::new(
                        "alpha_max",
                        self.alpha_max,
                        format!("must be >= alpha_min = {}", self.alpha_min),
                    ));
                }
                // Double-integrator stability: Ki Kd < Kp ... bound written on the extremes.
                let bound = 0.5 * self.kd_min * self.kd_min / self.kp_max;
                if self.alpha_max >= bound {
                    return Err(ConfigError::new(
                        "alpha_max",
                        self.alpha_max,
                        format!("must be < 0.5 kd_min^2 / kp_max = {bound:.6} (integral-gain stability bound)"),
                    ));
                }
            }
            KiLaw::Zti => {
                check_positive("alpha_min", self.alpha_min, "")?;
                if !(self.alpha_max.is_finite() && self.alpha_max >= self.alpha_min) {
                    return Err(ConfigError::new(
                        "alpha_max",
                        self.alpha_max,
                        format!("must be >= alpha_min = {}", self.alpha_min),
                    ));
                }
            }
        }
        check_positive("e_max", self.e_max, "")?;
        check_positive("de_max", self.de_max, "")?;
        self.e_mf.validate().map_err(|e| e.within("e_mf"))?;
        self.de_mf.validate().map_err(|e| e.within("de_mf"))?;
        self.out_mf.validate().map_err(|e| e.within("out_mf"))?;
        Ok(())
    }
}

/// The gains in effect at one update.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Gains {
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
}

/// A built fuzzy scheduler: the inference system plus the bounds it maps into.
#[derive(Debug, Clone)]
pub struct FuzzyScheduler {
    system: FuzzySystem,
    cfg: FuzzyConfig,
    law: KiLaw,
}

impl FuzzyScheduler {
    pub fn new(cfg: &FuzzyConfig, law: KiLaw) -> Result<Self, ConfigError> {
        cfg.validate(law)?;
        let system =
            FuzzySystem::new(&cfg.e_mf, &cfg.de_mf, &cfg.rules)?.with_outputs(&cfg.out_mf)?;
        Ok(Self {
            system,
            cfg: cfg.clone(),
            law,
        })
    }

    /// The inference system (for export and inspection).
    pub fn system(&self) -> &FuzzySystem {
        &self.system
    }

    /// Schedules Kp, Ki, Kd from the error `e` and its filtered derivative `d` (Eq. 7–9).
    #[inline]
    pub fn gains(&self, e: f64, d: f64) -> Gains {
        let c = &self.cfg;
        let e_n = (2.0 * e / c.e_max).clamp(-2.0, 2.0);
        let de_n = (2.0 * d / c.de_max).clamp(-2.0, 2.0);
        let [yp, yd, ya] = self.system.eval(e_n, de_n);
        let kp_n = ((yp + 2.0) / 4.0).clamp(0.0, 1.0);
        let kd_n = ((yd + 2.0) / 4.0).clamp(0.0, 1.0);
        let ka_n = ((ya + 2.0) / 4.0).clamp(0.0, 1.0);
        let kp = (c.kp_max - c.kp_min) * kp_n + c.kp_min;
        let kd = (c.kd_max - c.kd_min) * kd_n + c.kd_min;
        let ki = match self.law {
            KiLaw::Paper => {
                let alpha = c.alpha_min + (c.alpha_max - c.alpha_min) * ka_n;
                alpha * kp * kp / kd
            }
            KiLaw::Zti => {
                let alpha = c.alpha_max - (c.alpha_max - c.alpha_min) * ka_n;
                kp * kp / (alpha * kd)
            }
        };
        Gains { kp, ki, kd }
    }
}

/// The fuzzy PID law: the PID states, clamp, integrator bound and filter of `pid.<ch>`, with
/// Kp, Ki, Kd scheduled at every update from this update's e_k and D_k (design §3.1, §15).
#[derive(Debug, Clone)]
pub struct FuzzyPidLaw {
    pid: PidConfig,
    scheduler: FuzzyScheduler,
}

impl FuzzyPidLaw {
    /// A law of a validated PID configuration and a built scheduler.
    pub fn new(pid: PidConfig, scheduler: FuzzyScheduler) -> Self {
        Self { pid, scheduler }
    }
}

impl ChannelLaw for FuzzyPidLaw {
    type Memory = PidState;

    #[inline]
    fn update(&self, memory: &mut PidState, input: &ChannelInput) -> ChannelOutput {
        let t = memory.advance(input, &self.pid);
        let g = self.scheduler.gains(t.error, t.derivative);
        t.output(g.kp, g.ki, g.kd, &self.pid)
    }
}

/// design §3 defaults for the fuzzy PID of each channel (paper Ki law).
pub fn default_fuzzy(ch: Channel) -> FuzzyConfig {
    let (kp, kd, alpha, e_max, de_max) = match ch {
        Channel::X | Channel::Y => ((0.5, 1.5), (0.8, 1.6), (0.05, 0.20), 1.0, 4.0),
        Channel::Z => ((1.0, 2.0), (2.0, 3.0), (0.2, 0.5), 2.0, 4.0),
        Channel::Roll | Channel::Pitch | Channel::Yaw => {
            ((4.0, 8.0), (1.5, 2.5), (0.0, 0.05), 0.6, 10.0)
        }
    };
    FuzzyConfig {
        kp_min: kp.0,
        kp_max: kp.1,
        kd_min: kd.0,
        kd_max: kd.1,
        alpha_min: alpha.0,
        alpha_max: alpha.1,
        e_max,
        de_max,
        e_mf: Default::default(),
        de_mf: Default::default(),
        rules: Default::default(),
        out_mf: Default::default(),
    }
}
