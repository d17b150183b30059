//! The search space: a point u of the normalised box [0, 1]^n ↔ a scenario (design §11).
//!
//! This module owns the vocabulary of the free set: channel [`Group`]s, the searchable
//! quantities ([`Param`]) of the reparameterised form, how input MF centers are searched
//! ([`CenterMode`]) and one group's free set ([`GroupSpec`]). The job file names them; the
//! [`Space`] maps them.
//!
//! Each free dimension is one quantity of the reparameterised form (`kp_min`, `kp_span`,
//! `alpha_max_frac`, center extents and splits …) with its bounds, mapped linearly from u. The
//! form is ordering-free by construction (spans ≥ 0, fractions of the integral-gain bound < 1,
//! centers built from positive gaps), so every point of the box is a valid configuration.
//! Quantities that are not free keep their base values; a physical value that depends on no
//! free dimension is copied from the base exactly.

use std::collections::BTreeMap;

use quadform_model::control::{ControllerKind, KiLaw};
use quadform_model::names::Choice;
use quadform_model::{Channel, ConfigError, Named, Scenario};
use serde::{Deserialize, Serialize};

use crate::form;

/// A channel group whose channels share one set of values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Group {
    /// x and y.
    Xy,
    /// z.
    Z,
    /// roll, pitch and yaw.
    Attitude,
}

impl Named for Group {
    const WHAT: &'static str = "channel group";
    const CHOICES: &'static [Choice<Self>] = &[
        Choice {
            value: Group::Xy,
            name: "xy",
            help: "x and y",
        },
        Choice {
            value: Group::Z,
            name: "z",
            help: "z",
        },
        Choice {
            value: Group::Attitude,
            name: "attitude",
            help: "roll, pitch and yaw",
        },
    ];
}

impl Group {
    pub const ALL: [Group; 3] = [Group::Xy, Group::Z, Group::Attitude];

    pub fn channels(self) -> &'static [Channel] {
        match self {
            Group::Xy => &[Channel::X, Channel::Y],
            Group::Z => &[Channel::Z],
            Group::Attitude => &[Channel::Roll, Channel::Pitch, Channel::Yaw],
        }
    }
}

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

/// How a group's input membership-function centers are searched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CenterMode {
    /// Not searched.
    Fixed,
    /// c = [−s, −f·s, 0, f·s, s]: extent s, split f (2 dimensions).
    Symmetric,
    /// c1 = −s_l, c5 = s_r, c3 = c1 + f_mid (c5 − c1), c2 = c1 + f_low (c3 − c1),
    /// c4 = c3 + f_high (c5 − c3) (5 dimensions).
    Free,
}

impl Named for CenterMode {
    const WHAT: &'static str = "center mode";
    const CHOICES: &'static [Choice<Self>] = &[
        Choice {
            value: CenterMode::Fixed,
            name: "fixed",
            help: "not searched",
        },
        Choice {
            value: CenterMode::Symmetric,
            name: "symmetric",
            help: "[−s, −f s, 0, f s, s]: an extent and a split",
        },
        Choice {
            value: CenterMode::Free,
            name: "free",
            help: "two extents and three split fractions",
        },
    ];
}

/// One group's free set: a `[params.<group>]` table of the job.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupSpec {
    pub group: Group,
    /// Free parameters with their [lower, upper] bounds, in canonical order.
    pub params: Vec<(Param, [f64; 2])>,
    /// Error-input MF centers.
    pub e_centers: CenterMode,
    /// Error-rate-input MF centers.
    pub de_centers: CenterMode,
    /// Bounds of the center extents (default [1, 2]; within (0, 2]).
    pub center_extent: [f64; 2],
    /// Bounds of the center split fractions (default [0.2, 0.8]; within [0.05, 0.95]).
    pub center_split: [f64; 2],
}

/// One free dimension.
#[derive(Debug, Clone, PartialEq)]
pub struct Dim {
    /// `<group>.<quantity>`, e.g. `xy.kp_min`, `z.e_centers.split`.
    pub name: String,
    pub lo: f64,
    pub hi: f64,
    /// The base scenario's value of this quantity.
    pub start: f64,
}

/// Index of a quantity inside a group's form vector.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Slot {
    Scalar(usize),
    ECenter(usize),
    DeCenter(usize),
}

/// A group's quantities in the reparameterised form.
#[derive(Debug, Clone, PartialEq)]
struct Form {
    /// Fuzzy: kp_min, kp_span, kd_min, kd_span, a_hi, a_lo, e_max, de_max where (a_hi, a_lo) =
    /// (alpha_max_frac, alpha_min_frac) under the paper law and (alpha_min, alpha_span) under
    /// zti. PID: kp, ki, kd.
    scalars: Vec<f64>,
    e_centers: Vec<f64>,
    de_centers: Vec<f64>,
}

#[derive(Debug, Clone)]
struct GroupPlan {
    group: Group,
    base: Form,
    /// (slot, index of the dimension in u).
    free: Vec<(Slot, usize)>,
    e_mode: CenterMode,
    de_mode: CenterMode,
}

/// Maps normalised points to scenarios.
#[derive(Debug, Clone)]
pub struct Space {
    controller: ControllerKind,
    law: KiLaw,
    dims: Vec<Dim>,
    groups: Vec<GroupPlan>,
}

fn scalar_index(p: Param) -> usize {
    match p {
        Param::KpMin | Param::Kp => 0,
        Param::KpSpan | Param::Ki => 1,
        Param::KdMin | Param::Kd => 2,
        Param::KdSpan => 3,
        Param::AlphaMaxFrac | Param::AlphaMin => 4,
        Param::AlphaMinFrac | Param::AlphaSpan => 5,
        Param::EMax => 6,
        Param::DeMax => 7,
    }
}

/// Centers → (extent, split) or (left, right, f_mid, f_low, f_high).
fn center_form(field: &str, c: &[f64; 5], mode: CenterMode) -> Result<Vec<f64>, ConfigError> {
    match mode {
        CenterMode::Fixed => Ok(Vec::new()),
        CenterMode::Symmetric => form::symmetric_form(c).map(Vec::from).ok_or_else(|| {
            ConfigError::new(
                field,
                format!("{c:?}"),
                "\"symmetric\" needs symmetric base centers [-s, -f s, 0, f s, s]; use \"free\"",
            )
        }),
        CenterMode::Free => form::free_form(c).map(Vec::from).ok_or_else(|| {
            ConfigError::new(
                field,
                format!("{c:?}"),
                "\"free\" needs base centers with c1 < 0 < c5",
            )
        }),
    }
}

/// The inverse of [`center_form`]: strictly increasing centers within [−2, 2] for any form in
/// its bounds.
fn centers_of(values: &[f64], mode: CenterMode, base: [f64; 5]) -> [f64; 5] {
    match mode {
        CenterMode::Fixed => base,
        CenterMode::Symmetric => form::symmetric_centers(values),
        CenterMode::Free => form::free_centers(values),
    }
}

const SYM_NAMES: [&str; 2] = ["extent", "split"];
const FREE_NAMES: [&str; 5] = ["left", "right", "split_mid", "split_low", "split_high"];

impl Space {
    /// Builds the space of the free sets `groups` of `controller` around `base`; fails when a
    /// base value lies outside its bounds (the search starts from the base) or cannot be
    /// written in the requested form. A job's space is [`crate::job::Job::space`].
    pub fn new(
        controller: ControllerKind,
        groups: &[GroupSpec],
        base: &Scenario,
    ) -> Result<Space, ConfigError> {
        let law = base.ki_law;
        let mut dims = Vec::new();
        let mut plans = Vec::new();
        for spec in groups {
            plans.push(plan_group(controller, law, spec, base, &mut dims)?);
        }
        Ok(Space {
            controller,
            law,
            dims,
            groups: plans,
        })
    }

    /// Number of free dimensions.
    pub fn dim(&self) -> usize {
        self.dims.len()
    }

    pub fn dims(&self) -> &[Dim] {
        &self.dims
    }

    /// The base scenario's point (where the search starts).
    pub fn start(&self) -> Vec<f64> {
        self.dims
            .iter()
            .map(|d| ((d.start - d.lo) / (d.hi - d.lo)).clamp(0.0, 1.0))
            .collect()
    }

    /// Natural values of the free quantities at u (clamped into the box).
    pub fn natural(&self, u: &[f64]) -> Vec<f64> {
        self.dims
            .iter()
            .zip(u)
            .map(|(d, &x)| {
                let x = if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) };
                d.lo + x * (d.hi - d.lo)
            })
            .collect()
    }

    /// Free quantities by name at u.
    pub fn named(&self, u: &[f64]) -> BTreeMap<String, f64> {
        self.dims
            .iter()
            .zip(self.natural(u))
            .map(|(d, v)| (d.name.clone(), v))
            .collect()
    }

    /// `base` with the free quantities of u applied (u is clamped into the box).
    pub fn apply(&self, base: &Scenario, u: &[f64]) -> Scenario {
        let x = self.natural(u);
        let mut s = base.clone();
        for g in &self.groups {
            let mut form = g.base.clone();
            let mut touched = [false; 8];
            let (mut e_touched, mut de_touched) = (false, false);
            for &(slot, i) in &g.free {
                match slot {
                    Slot::Scalar(k) => {
                        form.scalars[k] = x[i];
                        touched[k] = true;
                    }
                    Slot::ECenter(k) => {
                        form.e_centers[k] = x[i];
                        e_touched = true;
                    }
                    Slot::DeCenter(k) => {
                        form.de_centers[k] = x[i];
                        de_touched = true;
                    }
                }
            }
            for &ch in g.group.channels() {
                match self.controller {
                    ControllerKind::Pid => {
                        let p = s.pid.get_mut(ch);
                        let f = &form.scalars;
                        if touched[0] {
                            p.kp = f[0];
                        }
                        if touched[1] {
                            p.ki = f[1];
                        }
                        if touched[2] {
                            p.kd = f[2];
                        }
                    }
                    ControllerKind::Fuzzy => {
                        let c = s.fuzzy.get_mut(ch);
                        form::write_fuzzy(c, &form.scalars, &touched, self.law);
                        if e_touched {
                            c.e_mf.centers = centers_of(&form.e_centers, g.e_mode, c.e_mf.centers);
                        }
                        if de_touched {
                            c.de_mf.centers =
                                centers_of(&form.de_centers, g.de_mode, c.de_mf.centers);
                        }
                    }
                }
            }
        }
        s
    }

    /// The scenario keys the search changes and their values at u (all channels of each
    /// group), e.g. `fuzzy.x.kp_max`, `fuzzy.z.e_mf.centers`.
    pub fn scenario_values(&self, base: &Scenario, u: &[f64]) -> BTreeMap<String, toml::Value> {
        let s = self.apply(base, u);
        let mut out = BTreeMap::new();
        for key in self.scenario_keys() {
            if let Some(v) = s.get(&key) {
                out.insert(key, v);
            }
        }
        out
    }

    /// The scenario keys written by [`Space::apply`].
    pub fn scenario_keys(&self) -> Vec<String> {
        let mut keys = Vec::new();
        for g in &self.groups {
            let mut fields: Vec<&str> = Vec::new();
            match self.controller {
                ControllerKind::Pid => {
                    for &(slot, _) in &g.free {
                        if let Slot::Scalar(k) = slot {
                            fields.push(["kp", "ki", "kd"][k]);
                        }
                    }
                }
                ControllerKind::Fuzzy => {
                    fields = vec![
                        "kp_min",
                        "kp_max",
                        "kd_min",
                        "kd_max",
                        "alpha_min",
                        "alpha_max",
                        "e_max",
                        "de_max",
                    ];
                    if g.e_mode != CenterMode::Fixed {
                        fields.push("e_mf.centers");
                    }
                    if g.de_mode != CenterMode::Fixed {
                        fields.push("de_mf.centers");
                    }
                }
            }
            let prefix = match self.controller {
                ControllerKind::Pid => "pid",
                ControllerKind::Fuzzy => "fuzzy",
            };
            for &ch in g.group.channels() {
                for f in &fields {
                    keys.push(format!("{prefix}.{ch}.{f}"));
                }
            }
        }
        keys
    }
}

fn plan_group(
    controller: ControllerKind,
    law: KiLaw,
    spec: &GroupSpec,
    base: &Scenario,
    dims: &mut Vec<Dim>,
) -> Result<GroupPlan, ConfigError> {
    let g = spec.group;
    let ch = g.channels()[0];
    let prefix = format!("params.{}", g.name());
    let (scalars, e_base, de_base) = match controller {
        ControllerKind::Pid => {
            let p = base.pid.get(ch);
            (vec![p.kp, p.ki, p.kd], [0.0; 5], [0.0; 5])
        }
        ControllerKind::Fuzzy => {
            let c = base.fuzzy.get(ch);
            (form::gain_form(c, law), c.e_mf.centers, c.de_mf.centers)
        }
    };
    let (e_centers, de_centers) = match controller {
        ControllerKind::Pid => (Vec::new(), Vec::new()),
        ControllerKind::Fuzzy => (
            center_form(&format!("{prefix}.e_centers"), &e_base, spec.e_centers)?,
            center_form(&format!("{prefix}.de_centers"), &de_base, spec.de_centers)?,
        ),
    };
    let form = Form {
        scalars,
        e_centers,
        de_centers,
    };
    let mut free = Vec::new();
    for &(p, [lo, hi]) in &spec.params {
        let k = scalar_index(p);
        let start = form.scalars[k];
        check_start(&format!("{prefix}.{}", p.name()), start, lo, hi)?;
        free.push((Slot::Scalar(k), dims.len()));
        dims.push(Dim {
            name: format!("{}.{}", g.name(), p.name()),
            lo,
            hi,
            start,
        });
    }
    for (key, mode, values, is_e) in [
        ("e_centers", spec.e_centers, &form.e_centers, true),
        ("de_centers", spec.de_centers, &form.de_centers, false),
    ] {
        let names: &[&str] = match mode {
            CenterMode::Fixed => &[],
            CenterMode::Symmetric => &SYM_NAMES,
            CenterMode::Free => &FREE_NAMES,
        };
        for (k, n) in names.iter().enumerate() {
            let [lo, hi] = if n.starts_with("split") {
                spec.center_split
            } else {
                spec.center_extent
            };
            let bkey = if n.starts_with("split") {
                "center_split"
            } else {
                "center_extent"
            };
            check_start(&format!("{prefix}.{bkey}"), values[k], lo, hi).map_err(|mut e| {
                e.allowed = format!("{} (the base {key} give {n} = {})", e.allowed, values[k]);
                e
            })?;
            free.push((
                if is_e {
                    Slot::ECenter(k)
                } else {
                    Slot::DeCenter(k)
                },
                dims.len(),
            ));
            dims.push(Dim {
                name: format!("{}.{key}.{n}", g.name()),
                lo,
                hi,
                start: values[k],
            });
        }
    }
    Ok(GroupPlan {
        group: g,
        base: form,
        free,
        e_mode: spec.e_centers,
        de_mode: spec.de_centers,
    })
}

fn check_start(field: &str, start: f64, lo: f64, hi: f64) -> Result<(), ConfigError> {
    if start.is_finite() && start >= lo && start <= hi {
        Ok(())
    } else {
        Err(ConfigError::new(
            field,
            format!("[{lo}, {hi}]"),
            format!("bounds must contain the starting (base) value {start}"),
        ))
    }
}
