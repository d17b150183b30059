//! The searchable gain quantities of a channel group in the reparameterised form (design §11),
//! their allowed bounds and the free set each controller and Ki law admits.

use quadform_model::control::{ControllerKind, KiLaw};
use quadform_model::names::Choice;
use quadform_model::Named;
use serde::Serialize;

/// One searchable quantity of a group (in the reparameterised form of design §11).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Param {
    KpMin,
    KpSpan,
    KdMin,
    KdSpan,
    /// α_max as a fraction of 0.5·kd_min²/kp_max (paper Ki law).
    AlphaMaxFrac,
    /// α_min as a fraction of α_max (paper Ki law).
    AlphaMinFrac,
    /// α_min (zti Ki law).
    AlphaMin,
    /// α_max − α_min (zti Ki law).
    AlphaSpan,
    EMax,
    DeMax,
    /// Fixed-gain PID.
    Kp,
    Ki,
    Kd,
}

macro_rules! param_choices {
    ($($v:ident $name:literal $help:literal),* $(,)?) => {
        &[$(Choice { value: Param::$v, name: $name, help: $help }),*]
    };
}

impl Named for Param {
    const WHAT: &'static str = "free parameter";
    const CHOICES: &'static [Choice<Self>] = param_choices![
        KpMin "kp_min" "lower proportional gain",
        KpSpan "kp_span" "kp_max − kp_min (≥ 0)",
        KdMin "kd_min" "lower derivative gain",
        KdSpan "kd_span" "kd_max − kd_min (≥ 0)",
        AlphaMaxFrac "alpha_max_frac" "α_max over the integral-gain bound 0.5·kd_min²/kp_max (paper law)",
        AlphaMinFrac "alpha_min_frac" "α_min over α_max (paper law)",
        AlphaMin "alpha_min" "α_min (zti law)",
        AlphaSpan "alpha_span" "α_max − α_min (zti law)",
        EMax "e_max" "error normalisation range, m or rad",
        DeMax "de_max" "error-rate normalisation range, m/s or rad/s",
        Kp "kp" "PID proportional gain",
        Ki "ki" "PID integral gain",
        Kd "kd" "PID derivative gain",
    ];
}

impl Param {
    /// The range every bound of this parameter must lie in, with its wording.
    pub fn limits(self) -> (f64, f64, &'static str) {
        match self {
            Param::KpMin | Param::KdMin | Param::EMax | Param::DeMax => {
                (f64::MIN_POSITIVE, 1e6, "must be within (0, 1e6]")
            }
            Param::AlphaMin => (f64::MIN_POSITIVE, 1e6, "must be within (0, 1e6]"),
            Param::KpSpan
            | Param::KdSpan
            | Param::AlphaSpan
            | Param::Kp
            | Param::Ki
            | Param::Kd => (0.0, 1e6, "must be within [0, 1e6]"),
            Param::AlphaMaxFrac => (
                0.0,
                0.99,
                "must be within [0, 0.99] (the bound itself is excluded)",
            ),
            Param::AlphaMinFrac => (0.0, 1.0, "must be within [0, 1]"),
        }
    }

    /// The quantities a group may free for `controller` under Ki law `law`, in canonical order.
    pub fn free_set(controller: ControllerKind, law: KiLaw) -> &'static [Param] {
        match (controller, law) {
            (ControllerKind::Pid, _) => &PID,
            (ControllerKind::Fuzzy, KiLaw::Paper) => &FUZZY_PAPER,
            (ControllerKind::Fuzzy, KiLaw::Zti) => &FUZZY_ZTI,
        }
    }
}

const FUZZY_PAPER: [Param; 8] = [
    Param::KpMin,
    Param::KpSpan,
    Param::KdMin,
    Param::KdSpan,
    Param::AlphaMaxFrac,
    Param::AlphaMinFrac,
    Param::EMax,
    Param::DeMax,
];
const FUZZY_ZTI: [Param; 8] = [
    Param::KpMin,
    Param::KpSpan,
    Param::KdMin,
    Param::KdSpan,
    Param::AlphaMin,
    Param::AlphaSpan,
    Param::EMax,
    Param::DeMax,
];
const PID: [Param; 3] = [Param::Kp, Param::Ki, Param::Kd];
