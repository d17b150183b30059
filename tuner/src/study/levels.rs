//! Noise levels of the paper study's noisy cases (design §7, §9).

use quadform_model::names::{Choice, Named};

/// Which noise levels the noisy cases run at.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Levels {
    /// The realistic sensor and force noise of design §7.
    #[default]
    Realistic,
    /// The noise scaled so that the PID's formation z steady-state error matches the paper
    /// ([`NOISE_PAPER_SCALE`], [`WIND_PAPER_SCALE`]).
    Paper,
}

impl Named for Levels {
    const WHAT: &'static str = "noise levels";
    const CHOICES: &'static [Choice<Self>] = &[
        Choice {
            value: Levels::Realistic,
            name: "realistic",
            help: "the realistic sensor and force noise of design §7",
        },
        Choice {
            value: Levels::Paper,
            name: "paper",
            help: "noise scaled to the paper's PID z steady-state error (quadform calibrate)",
        },
    ];
}

quadform_model::named_str!(Levels);

/// `disturbance.noise_scale` of the noise case at paper levels, found by `quadform calibrate`
/// (design §7): PID formation z steady-state error 1.0225 m over seeds 1..5 (the paper's
/// Table 7: 1.0272 m). The bisection's final bracket [10.0, 10.0078] gave 1.0225 m and
/// 1.1871 m: the error of the noisy loop jumps between neighbouring scales. A calibration
/// result, not an independent figure: a test that compares with Table 7 at this scale is a
/// calibration regression.
pub const NOISE_PAPER_SCALE: f64 = 10.0;
/// The same for the wind case: 0.6993 m over seeds 1..5 (the paper's Table 9: 0.7136 m);
/// final bracket [5.98046875, 5.984375]: 0.6993 m, 0.7506 m.
pub const WIND_PAPER_SCALE: f64 = 5.98046875;

impl Levels {
    /// (noise case, wind case) scales, `None` for the realistic levels.
    pub fn noise_scales(self) -> Option<(f64, f64)> {
        match self {
            Levels::Realistic => None,
            Levels::Paper => Some((NOISE_PAPER_SCALE, WIND_PAPER_SCALE)),
        }
    }
}
