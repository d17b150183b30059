//! The search space: a point u of the normalised box [0, 1]^n ↔ a scenario (SPEC §11).
//!
//! Each free dimension is one quantity of the reparameterised form (`kp_min`, `kp_span`,
//! `alpha_max_frac`, center extents and splits …) with its bounds, mapped linearly from u. The
//! form is ordering-free by construction (spans ≥ 0, fractions of the integral-gain bound < 1,
//! centers built from positive gaps), so every point of the box is a valid configuration.
//! Quantities that are not free keep their base values; a physical value that depends on no
//! free dimension is copied from the base exactly.

use std::collections::BTreeMap;

use quadform_model::control::{ControllerKind, FuzzyConfig, KiLaw};
use quadform_model::{ConfigError, Scenario};

use super::job::{CenterMode, Group, GroupSpec, Job, Param};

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

/// The integral-gain stability bound 0.5·kd_min²/kp_max (SPEC §3).
fn alpha_bound(kd_min: f64, kp_max: f64) -> f64 {
    0.5 * kd_min * kd_min / kp_max
}

fn fuzzy_form(c: &FuzzyConfig, law: KiLaw) -> Vec<f64> {
    let (a_hi, a_lo) = match law {
        KiLaw::Paper => {
            let b = alpha_bound(c.kd_min, c.kp_max);
            let hi = c.alpha_max / b;
            let lo = if c.alpha_max > 0.0 {
                c.alpha_min / c.alpha_max
            } else {
                0.0
            };
            (hi, lo)
        }
        KiLaw::Zti => (c.alpha_min, c.alpha_max - c.alpha_min),
    };
    vec![
        c.kp_min,
        c.kp_max - c.kp_min,
        c.kd_min,
        c.kd_max - c.kd_min,
        a_hi,
        a_lo,
        c.e_max,
        c.de_max,
    ]
}

/// Centers → (extent, split) or (left, right, f_mid, f_low, f_high).
fn center_form(field: &str, c: &[f64; 5], mode: CenterMode) -> Result<Vec<f64>, ConfigError> {
    match mode {
        CenterMode::Fixed => Ok(Vec::new()),
        CenterMode::Symmetric => {
            let sym = c[2] == 0.0 && c[3] == -c[1] && c[4] == -c[0];
            if !sym || c[4] <= 0.0 {
                return Err(ConfigError::new(
                    field,
                    format!("{c:?}"),
                    "\"symmetric\" needs symmetric base centers [-s, -f s, 0, f s, s]; use \"free\"",
                ));
            }
            Ok(vec![c[4], c[3] / c[4]])
        }
        CenterMode::Free => {
            if !(c[0] < 0.0 && c[4] > 0.0) {
                return Err(ConfigError::new(
                    field,
                    format!("{c:?}"),
                    "\"free\" needs base centers with c1 < 0 < c5",
                ));
            }
            Ok(vec![
                -c[0],
                c[4],
                (c[2] - c[0]) / (c[4] - c[0]),
                (c[1] - c[0]) / (c[2] - c[0]),
                (c[3] - c[2]) / (c[4] - c[2]),
            ])
        }
    }
}

/// The inverse of [`center_form`]: strictly increasing centers within [−2, 2] for any form in
/// its bounds.
fn centers_of(form: &[f64], mode: CenterMode, base: [f64; 5]) -> [f64; 5] {
    match mode {
        CenterMode::Fixed => base,
        CenterMode::Symmetric => {
            let (s, f) = (form[0], form[1]);
            [-s, -f * s, 0.0, f * s, s]
        }
        CenterMode::Free => {
            let (c1, c5) = (-form[0], form[1]);
            let c3 = c1 + form[2] * (c5 - c1);
            let c2 = c1 + form[3] * (c3 - c1);
            let c4 = c3 + form[4] * (c5 - c3);
            [c1, c2, c3, c4, c5]
        }
    }
}

const SYM_NAMES: [&str; 2] = ["extent", "split"];
const FREE_NAMES: [&str; 5] = ["left", "right", "split_mid", "split_low", "split_high"];

impl Space {
    /// Builds the space of `job` around `base`; fails when a base value lies outside its
    /// bounds (the search starts from the base) or cannot be written in the requested form.
    pub fn new(job: &Job, base: &Scenario) -> Result<Space, ConfigError> {
        let law = base.ki_law;
        let mut dims = Vec::new();
        let mut groups = Vec::new();
        for spec in &job.params {
            groups.push(plan_group(job.controller, law, spec, base, &mut dims)?);
        }
        Ok(Space {
            controller: job.controller,
            law,
            dims,
            groups,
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
                        write_fuzzy(c, &form, &touched, self.law);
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

/// Writes the physical values that depend on a touched quantity (others stay exactly).
fn write_fuzzy(c: &mut FuzzyConfig, form: &Form, touched: &[bool; 8], law: KiLaw) {
    let f = &form.scalars;
    if touched[0] {
        c.kp_min = f[0];
    }
    if touched[0] || touched[1] {
        c.kp_max = f[0] + f[1];
    }
    if touched[2] {
        c.kd_min = f[2];
    }
    if touched[2] || touched[3] {
        c.kd_max = f[2] + f[3];
    }
    match law {
        KiLaw::Paper => {
            if touched[0] || touched[1] || touched[2] || touched[4] || touched[5] {
                let amax = f[4] * alpha_bound(c.kd_min, c.kp_max);
                c.alpha_max = amax;
                c.alpha_min = f[5] * amax;
            }
        }
        KiLaw::Zti => {
            if touched[4] {
                c.alpha_min = f[4];
            }
            if touched[4] || touched[5] {
                c.alpha_max = f[4] + f[5];
            }
        }
    }
    if touched[6] {
        c.e_max = f[6];
    }
    if touched[7] {
        c.de_max = f[7];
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
            (fuzzy_form(c, law), c.e_mf.centers, c.de_mf.centers)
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
