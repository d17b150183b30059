//! Named parameter sets (design §13), one source for the CLI, the tuner and the FMUs.
//!
//! - [`Preset::Paper`]: the system as the paper describes it ([`Scenario::default`]), both
//!   controllers untuned.
//! - [`Preset::Tuned`]: the tuner's committed results for both controllers, a TOML patch over
//!   `paper` (`model/presets/tuned.toml`): the fuzzy PID from `model/presets/jobs/fuzzy.toml`,
//!   the PID from `model/presets/jobs/pid.toml`, each tuned with the same budget and seeds.
//!
//! [`Preset::DEFAULT`] (`paper`) is what `quadform simulate`, `quadform paper`, `config show` and
//! the FMUs use when no preset is named, so a default study compares like with like.

use crate::names::{Choice, Named};
use crate::{ConfigError, Scenario};

/// The committed `tuned` preset: TOML over `paper`.
pub const TUNED_TOML: &str = include_str!("../presets/tuned.toml");

/// A named parameter set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// The system as the paper describes it, both controllers untuned.
    Paper,
    /// The tuner's committed results for both controllers.
    Tuned,
}

impl Preset {
    /// The preset used when none is named.
    pub const DEFAULT: Preset = Preset::Paper;

    /// Every preset, in documentation order.
    pub const ALL: [Preset; 2] = [Preset::Paper, Preset::Tuned];

    /// The scenario of this preset.
    pub fn scenario(self) -> Result<Scenario, ConfigError> {
        match self {
            Preset::Paper => Ok(Scenario::default()),
            Preset::Tuned => Scenario::from_toml_str(TUNED_TOML),
        }
    }

    /// Where this preset's controllers come from, `(fuzzy, pid)`: one line each for report
    /// headers, so a comparison says exactly what it compares.
    pub fn provenance(self) -> (&'static str, &'static str) {
        match self {
            Preset::Paper => (
                "the paper's, untuned (design §3 values)",
                "the paper's, untuned (design §3 gains)",
            ),
            Preset::Tuned => (
                "tuned by `quadform tune --job model/presets/jobs/fuzzy.toml` (600 evaluations)",
                "tuned by `quadform tune --job model/presets/jobs/pid.toml` (600 evaluations)",
            ),
        }
    }
}

impl Named for Preset {
    const WHAT: &'static str = "preset";
    const CHOICES: &'static [Choice<Self>] = &[
        Choice {
            value: Preset::Paper,
            name: "paper",
            help: "the system as the paper describes it, both controllers untuned",
        },
        Choice {
            value: Preset::Tuned,
            name: "tuned",
            help: "the tuner's committed results for both controllers (fuzzy PID and PID)",
        },
    ];
}

crate::named_str!(Preset);

/// The default preset's scenario (`paper`): what runs when nothing else is said.
///
/// # Panics
/// Never for the committed preset: a unit test parses it.
pub fn default_scenario() -> Scenario {
    Preset::DEFAULT
        .scenario()
        .expect("the committed default preset parses")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_parses_and_tuned_differs_from_paper_only_in_the_controllers() {
        for p in Preset::ALL {
            p.scenario().unwrap();
        }
        let paper = Preset::Paper.scenario().unwrap();
        let tuned = Preset::Tuned.scenario().unwrap();
        assert_ne!(tuned.fuzzy, paper.fuzzy);
        assert_ne!(tuned.pid, paper.pid);
        let mut rest = tuned.clone();
        rest.fuzzy = paper.fuzzy.clone();
        rest.pid = paper.pid.clone();
        assert_eq!(rest, paper);
        assert_eq!(default_scenario(), paper);
    }
}
