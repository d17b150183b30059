//! The search space: a point u of the normalised box [0, 1]^n ↔ a scenario (design §11).
//!
//! This module owns the vocabulary of the free set: channel [`Group`]s (the searchable
//! quantities, [`Param`], are `param.rs`'s), how input MF centers are searched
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
pub use crate::param::Param;
use crate::structure::{self, Output, StructurePlan};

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
    /// Output MF centers, each of the three outputs in this form ([`crate::structure`]).
    #[serde(skip_serializing_if = "is_fixed")]
    pub out_centers: CenterMode,
    /// Bounds of the output center extents (default [1, 3]; within (0, 3]).
    #[serde(skip_serializing_if = "is_out_extent")]
    pub out_extent: [f64; 2],
    /// Bounds of the output center split fractions (default [0.2, 0.8]; within [0.05, 0.95]).
    #[serde(skip_serializing_if = "is_out_split")]
    pub out_split: [f64; 2],
    /// Outputs whose 25 rule consequents are searched (rounded relaxation), in canonical order.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub rules: Vec<Output>,
}

// The structure settings are left out of a job's serialised form (and so of its hash) while
// at their defaults: a job that does not search the structure keeps the identity it had.
fn is_fixed(m: &CenterMode) -> bool {
    *m == CenterMode::Fixed
}

fn is_out_extent(b: &[f64; 2]) -> bool {
    *b == structure::OUT_EXTENT
}

fn is_out_split(b: &[f64; 2]) -> bool {
    *b == structure::OUT_SPLIT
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
    /// An integer quantity relaxed to a continuous one (a rule cell: the value rounds to a
    /// term index); its bounds are the ends of the label set, not a search box.
    pub integer: bool,
}

/// The share of a dimension's width within which a value counts as pressed against a bound.
pub const NEAR_BOUND: f64 = 0.01;

/// A free quantity whose value lies within [`NEAR_BOUND`] of a bound.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NearBound {
    /// The dimension's name (`z.kp_min`).
    pub name: String,
    pub value: f64,
    pub lower: f64,
    pub upper: f64,
    /// `"lower"` or `"upper"`.
    pub side: &'static str,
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
    /// Output centers and rule consequents (fuzzy only).
    structure: Option<StructurePlan>,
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
pub(crate) fn center_form(
    field: &str,
    c: &[f64; 5],
    mode: CenterMode,
) -> Result<Vec<f64>, ConfigError> {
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
pub(crate) fn centers_of(values: &[f64], mode: CenterMode, base: [f64; 5]) -> [f64; 5] {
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

    /// The continuous free quantities within `NEAR_BOUND` of their box's width from a bound at
    /// u, in dimension order: a winner pressed against its search box (rule cells, whose bounds
    /// are the ends of the label set, are left out).
    pub fn near_bounds(&self, u: &[f64]) -> Vec<NearBound> {
        self.dims
            .iter()
            .zip(self.natural(u))
            .filter(|(d, _)| !d.integer)
            .filter_map(|(d, v)| {
                let tol = NEAR_BOUND * (d.hi - d.lo);
                let side = if v - d.lo <= tol {
                    "lower"
                } else if d.hi - v <= tol {
                    "upper"
                } else {
                    return None;
                };
                Some(NearBound {
                    name: d.name.clone(),
                    value: v,
                    lower: d.lo,
                    upper: d.hi,
                    side,
                })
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
                        if let Some(st) = &g.structure {
                            st.apply(&x, c);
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
            let mut fields: Vec<String> = Vec::new();
            match self.controller {
                ControllerKind::Pid => {
                    for &(slot, _) in &g.free {
                        if let Slot::Scalar(k) = slot {
                            fields.push(["kp", "ki", "kd"][k].to_string());
                        }
                    }
                }
                ControllerKind::Fuzzy => {
                    fields = [
                        "kp_min",
                        "kp_max",
                        "kd_min",
                        "kd_max",
                        "alpha_min",
                        "alpha_max",
                        "e_max",
                        "de_max",
                    ]
                    .map(String::from)
                    .into();
                    if g.e_mode != CenterMode::Fixed {
                        fields.push("e_mf.centers".into());
                    }
                    if g.de_mode != CenterMode::Fixed {
                        fields.push("de_mf.centers".into());
                    }
                    if let Some(st) = &g.structure {
                        fields.extend(st.keys());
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
            integer: false,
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
                integer: false,
            });
        }
    }
    let structure = match controller {
        ControllerKind::Pid => None,
        ControllerKind::Fuzzy => Some(StructurePlan::new(spec, base.fuzzy.get(ch), &prefix, dims)?),
    };
    Ok(GroupPlan {
        group: g,
        base: form,
        free,
        e_mode: spec.e_centers,
        de_mode: spec.de_centers,
        structure,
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
