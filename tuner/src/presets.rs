//! Named parameter sets (SPEC §13) on the command line: `--preset paper|tuned` maps onto
//! [`quadform_model::Preset`], which holds the values (one source for the CLI and the FMUs).

use quadform_model::Named;
use quadform_model::{ConfigError, Preset, Scenario};

use crate::cli::PresetName;

/// The committed tuned preset (TOML patch over `paper`): the result of the command in its
/// header comment (`quadform tune`, SPEC §11).
pub const TUNED: &str = quadform_model::preset::TUNED_TOML;

/// The model's preset for a command-line name.
pub fn model_preset(p: PresetName) -> Preset {
    match p {
        PresetName::Paper => Preset::Paper,
        PresetName::Tuned => Preset::Tuned,
    }
}

/// The preset used when none is named (the model's default, `tuned`).
pub fn default_preset() -> PresetName {
    match Preset::DEFAULT {
        Preset::Paper => PresetName::Paper,
        Preset::Tuned => PresetName::Tuned,
    }
}

/// The preset's name as shown in reports.
pub fn preset_name(p: PresetName) -> &'static str {
    model_preset(p).name()
}

/// The scenario a preset starts from.
pub fn preset(p: PresetName) -> Result<Scenario, ConfigError> {
    model_preset(p).scenario()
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
