//! Named parameter sets (SPEC §13): `paper` (the specification's values) and `tuned` (the
//! tuner's committed result for the fuzzy controller, once it exists).

use quadform_model::{ConfigError, Scenario};

use crate::cli::PresetName;

/// The committed tuned preset (TOML patch over `paper`), if the tuner has produced one: the
/// result of the command in its header comment (`quadform tune`, SPEC §11).
pub const TUNED: Option<&str> = Some(include_str!("../presets/tuned.toml"));

/// The preset used when none is named: `tuned` once committed, else `paper`.
pub fn default_preset() -> PresetName {
    if TUNED.is_some() {
        PresetName::Tuned
    } else {
        PresetName::Paper
    }
}

/// The preset's name as shown in reports.
pub fn preset_name(p: PresetName) -> &'static str {
    match p {
        PresetName::Paper => "paper",
        PresetName::Tuned => "tuned",
    }
}

/// The scenario a preset starts from.
pub fn preset(p: PresetName) -> Result<Scenario, ConfigError> {
    match p {
        PresetName::Paper => Ok(Scenario::default()),
        PresetName::Tuned => match TUNED {
            Some(text) => Scenario::from_toml_str(text),
            None => Err(ConfigError::new(
                "preset",
                "tuned",
                "no tuned preset has been committed yet; use --preset paper",
            )),
        },
    }
}

/// `noise.scale` of the `noise-paper` and `wind-paper` presets (SPEC §7), found by
/// `quadform calibrate`; see the README for how they were obtained.
/// `noise-paper`: PID formation z SSE 1.0225 m over seeds 1..5 (paper, Table 7: 1.0272 m).
/// Found by `quadform calibrate --iterations 10` (final bracket [10.0, 10.0078]: 1.0225 m,
/// 1.1871 m; the SSE of the noisy loop jumps between neighbouring scales).
pub const NOISE_PAPER_SCALE: f64 = 10.0;
/// `wind-paper`: PID formation z SSE 0.6993 m over seeds 1..5 (paper, Table 9: 0.7136 m).
/// Found by the same command (final bracket [5.98046875, 5.984375]: 0.6993 m, 0.7506 m).
pub const WIND_PAPER_SCALE: f64 = 5.98046875;
pub fn paper_noise_scales() -> (f64, f64) {
    (NOISE_PAPER_SCALE, WIND_PAPER_SCALE)
}
