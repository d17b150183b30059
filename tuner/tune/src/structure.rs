//! The fuzzy system's structure as free dimensions (design §11): the output term centers and
//! the rule consequents of a group, beside the gains and input centers of [`crate::space`].
//!
//! - Output centers (`out_centers` in a `[params.<group>]` table): each of the three outputs
//!   (kp, kd, alpha) gets its own dimensions in the form of the input centers — `symmetric`
//!   (extent s in `out_extent`, split f in `out_split`: [−s, −f s, 0, f s, s]) or `free` (two
//!   extents, three split fractions) — so the centers stay strictly increasing inside [−3, 3]
//!   at every point of the box.
//! - Rule consequents (`rules = ["kp", …]`): each of the 25 cells of a listed output's table is
//!   one dimension on [−0.5, 4.5], a rounded continuous relaxation: the cell's term is the
//!   nearest label index round(x) (NL = 0 … PL = 4; x = 4.5 counts as PL). The base table's
//!   term k starts at x = k, the middle of its interval, so the search starts from the base
//!   table exactly. The cost is then piecewise constant in these dimensions: the swarm explores
//!   them, while the Nelder–Mead polish mostly moves the continuous ones.

use quadform_model::control::FuzzyConfig;
use quadform_model::fuzzy::{RuleTable, Term};
use quadform_model::names::Choice;
use quadform_model::{ConfigError, Named};
use serde::Serialize;

use crate::space::{center_form, centers_of, CenterMode, Dim, GroupSpec};

/// One output of the fuzzy system.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Output {
    /// y_p → Kp.
    Kp,
    /// y_d → Kd.
    Kd,
    /// y_α → α.
    Alpha,
}

impl Named for Output {
    const WHAT: &'static str = "fuzzy output";
    const CHOICES: &'static [Choice<Self>] = &[
        Choice {
            value: Output::Kp,
            name: "kp",
            help: "y_p, scheduling Kp",
        },
        Choice {
            value: Output::Kd,
            name: "kd",
            help: "y_d, scheduling Kd",
        },
        Choice {
            value: Output::Alpha,
            name: "alpha",
            help: "y_α, scheduling α (and so Ki)",
        },
    ];
}

impl Output {
    pub const ALL: [Output; 3] = [Output::Kp, Output::Kd, Output::Alpha];
}

/// Lower end of a rule cell's dimension (rounds to NL).
pub const RULE_LO: f64 = -0.5;
/// Upper end of a rule cell's dimension (rounds to PL).
pub const RULE_HI: f64 = 4.5;
/// Default bounds of the output center extents (within (0, 3]).
pub const OUT_EXTENT: [f64; 2] = [1.0, 3.0];
/// Default bounds of the output center split fractions (within [0.05, 0.95]).
pub const OUT_SPLIT: [f64; 2] = [0.2, 0.8];

/// What a group's `rules` key holds.
pub const RULES_SHAPE: &str =
    "must be a list of outputs whose rule tables are searched: \"kp\", \"kd\", \"alpha\"";

/// Reads a group's `rules` list (`field` = `params.<group>.rules`): known outputs, each once;
/// returned in canonical order.
pub fn read_rules(field: &str, list: &[String]) -> Result<Vec<Output>, ConfigError> {
    let mut out = Vec::new();
    for (i, name) in list.iter().enumerate() {
        let f = format!("{field}[{i}]");
        let o = Output::from_name(name).ok_or_else(|| {
            ConfigError::new(
                &f,
                format!("{name:?}"),
                "must be one of \"kp\", \"kd\", \"alpha\"",
            )
        })?;
        if out.contains(&o) {
            return Err(ConfigError::new(&f, format!("{name:?}"), "is listed twice"));
        }
        out.push(o);
    }
    out.sort();
    Ok(out)
}

/// The term a relaxed rule cell x stands for: the nearest label index, clamped to NL..PL.
pub fn term_of(x: f64) -> Term {
    let k = (x + 0.5).floor().clamp(0.0, 4.0) as usize;
    Term::ALL[k]
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Item {
    /// (output, index in the output's center form).
    Center(usize, usize),
    /// (output, ė row, e column).
    Rule(usize, usize, usize),
}

/// The structure dimensions of one group and how they write a channel's configuration.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct StructurePlan {
    out_mode: CenterMode,
    out_base: [Vec<f64>; 3],
    rules: Vec<Output>,
    /// (item, index of the dimension in u).
    free: Vec<(Item, usize)>,
}

fn table(c: &mut FuzzyConfig, o: usize) -> &mut RuleTable {
    match o {
        0 => &mut c.rules.kp,
        1 => &mut c.rules.kd,
        _ => &mut c.rules.alpha,
    }
}

fn centers(c: &mut FuzzyConfig, o: usize) -> &mut [f64; 5] {
    match o {
        0 => &mut c.out_mf.kp,
        1 => &mut c.out_mf.kd,
        _ => &mut c.out_mf.alpha,
    }
}

const SYM_NAMES: [&str; 2] = ["extent", "split"];
const FREE_NAMES: [&str; 5] = ["left", "right", "split_mid", "split_low", "split_high"];

impl StructurePlan {
    /// Appends the group's structure dimensions to `dims` (after its gains and input
    /// centers). `base` is the group's first channel; errors are named under `prefix`
    /// (`params.<group>`).
    pub fn new(
        spec: &GroupSpec,
        base: &FuzzyConfig,
        prefix: &str,
        dims: &mut Vec<Dim>,
    ) -> Result<StructurePlan, ConfigError> {
        let g = spec.group.name();
        let mut base_c = base.clone();
        let mut out_base: [Vec<f64>; 3] = Default::default();
        let mut free = Vec::new();
        let names: &[&str] = match spec.out_centers {
            CenterMode::Fixed => &[],
            CenterMode::Symmetric => &SYM_NAMES,
            CenterMode::Free => &FREE_NAMES,
        };
        for (o, out) in Output::ALL.iter().enumerate() {
            let c = *centers(&mut base_c, o);
            let field = format!("{prefix}.out_centers");
            out_base[o] = center_form(&field, &c, spec.out_centers).map_err(|mut e| {
                e.allowed = format!("{} (base fuzzy.<ch>.out_mf.{})", e.allowed, out.name());
                e
            })?;
            for (k, n) in names.iter().enumerate() {
                let split = n.starts_with("split");
                let ([lo, hi], bkey) = if split {
                    (spec.out_split, "out_split")
                } else {
                    (spec.out_extent, "out_extent")
                };
                let start = out_base[o][k];
                if !(start >= lo && start <= hi) {
                    return Err(ConfigError::new(
                        format!("{prefix}.{bkey}"),
                        format!("[{lo}, {hi}]"),
                        format!(
                            "bounds must contain the starting (base) value {start} (the base \
                             out_mf.{} give {n} = {start})",
                            out.name()
                        ),
                    ));
                }
                free.push((Item::Center(o, k), dims.len()));
                dims.push(Dim {
                    name: format!("{g}.out_centers.{}.{n}", out.name()),
                    lo,
                    hi,
                    start,
                    integer: false,
                });
            }
        }
        for &out in &spec.rules {
            let o = out as usize;
            let t = *table(&mut base_c, o);
            for (j, row) in t.iter().enumerate() {
                for (i, term) in row.iter().enumerate() {
                    free.push((Item::Rule(o, j, i), dims.len()));
                    dims.push(Dim {
                        name: format!(
                            "{g}.rules.{}.{}.{}",
                            out.name(),
                            Term::ALL[j].name(),
                            Term::ALL[i].name()
                        ),
                        lo: RULE_LO,
                        hi: RULE_HI,
                        start: term.index() as f64,
                        integer: true,
                    });
                }
            }
        }
        Ok(StructurePlan {
            out_mode: spec.out_centers,
            out_base,
            rules: spec.rules.clone(),
            free,
        })
    }

    /// Writes the structure at the natural values `x` into one channel's configuration.
    pub fn apply(&self, x: &[f64], c: &mut FuzzyConfig) {
        let mut form = self.out_base.clone();
        let mut touched = [false; 3];
        for &(item, d) in &self.free {
            match item {
                Item::Center(o, k) => {
                    form[o][k] = x[d];
                    touched[o] = true;
                }
                Item::Rule(o, j, i) => table(c, o)[j][i] = term_of(x[d]),
            }
        }
        for o in 0..3 {
            if touched[o] {
                let slot = centers(c, o);
                *slot = centers_of(&form[o], self.out_mode, *slot);
            }
        }
    }

    /// The channel-relative keys the plan writes (`out_mf.kp`, `rules.kd`, …).
    pub fn keys(&self) -> Vec<String> {
        let mut keys = Vec::new();
        if self.out_mode != CenterMode::Fixed {
            keys.extend(Output::ALL.iter().map(|o| format!("out_mf.{}", o.name())));
        }
        keys.extend(self.rules.iter().map(|o| format!("rules.{}", o.name())));
        keys
    }
}
