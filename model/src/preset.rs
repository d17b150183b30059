//! Named parameter sets (design §13), one source for the CLI, the tuner and the FMUs.
//!
//! - [`Preset::Paper`]: the specification's values ([`Scenario::default`], untuned).
//! - [`Preset::Tuned`]: the tuner's committed result for the fuzzy controller, a TOML patch over
//!   `paper` (`model/presets/tuned.toml`, whose header names the command that produced it).
//!
//! [`Preset::DEFAULT`] (`tuned`) is what `quadform simulate`, `quadform paper` and the FMUs use
//! when no preset is named.

use crate::names::{Choice, Named};
use crate::{ConfigError, Scenario};

/// The committed `tuned` preset: TOML over `paper`.
pub const TUNED_TOML: &str = include_str!("../presets/tuned.toml");

/// A named parameter set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// The values of the specification (untuned).
    Paper,
    /// The tuner's committed result for the fuzzy controller.
    Tuned,
}

impl Preset {
    /// The preset used when none is named.
    pub const DEFAULT: Preset = Preset::Tuned;

    /// Every preset, in documentation order.
    pub const ALL: [Preset; 2] = [Preset::Paper, Preset::Tuned];

    /// The scenario of this preset.
    pub fn scenario(self) -> Result<Scenario, ConfigError> {
        match self {
            Preset::Paper => Ok(Scenario::default()),
            Preset::Tuned => Scenario::from_toml_str(TUNED_TOML),
        }
    }
}

impl Named for Preset {
    const WHAT: &'static str = "preset";
    const CHOICES: &'static [Choice<Self>] = &[
        Choice {
            value: Preset::Paper,
            name: "paper",
            help: "the values of the design document (untuned)",
        },
        Choice {
            value: Preset::Tuned,
            name: "tuned",
            help: "the tuner's committed result for the fuzzy controller",
        },
    ];
}

crate::named_str!(Preset);

/// The default preset's scenario (`tuned`): what runs when nothing else is said.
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
    fn every_preset_parses_and_tuned_differs_from_paper_only_in_fuzzy() {
        for p in Preset::ALL {
            p.scenario().unwrap();
        }
        let paper = Preset::Paper.scenario().unwrap();
        let tuned = Preset::Tuned.scenario().unwrap();
        assert_ne!(tuned.fuzzy, paper.fuzzy);
        let mut rest = tuned.clone();
        rest.fuzzy = paper.fuzzy.clone();
        assert_eq!(rest, paper);
        assert_eq!(default_scenario(), tuned);
    }
}
