//! QuadPlant's internal force and torque noise (off by default): the closed loop's AR(1)
//! processes of one vehicle (design §7), its settings under the scenario's keys, so one set of
//! settings serves a composed formation.

use quadform_model::disturbance::{DisturbanceConfig, DisturbanceKind, Disturbances};

use super::variables::pos;
use crate::variables::{ScalarValue, ScalarVariable, Variability};

/// The force and torque noise of the closed loop, inside the plant (off by default): the
/// scenario's keys, so one set of settings serves a composed formation. In the table after the
/// disturbance inputs, before `fmu.max_step`.
pub const PARAMETERS: [&str; 7] = [
    "vehicle",
    "seed",
    "disturbance.kind",
    "disturbance.noise_scale",
    "disturbance.force.sigma_force",
    "disturbance.force.sigma_torque",
    "disturbance.force.cutoff",
];

/// The parameters of [`PARAMETERS`] with the scenario's defaults.
pub fn parameters() -> Vec<ScalarVariable> {
    let d = quadform_model::disturbance::ForceNoiseConfig::default();
    let fixed = Variability::Fixed;
    vec![
        ScalarVariable::parameter("vehicle", ScalarValue::Integer(1), fixed).with_description(
            "Which vehicle of a formation this plant is, 1 = the leader: its force and torque noise is that vehicle's stream of seed",
        ),
        ScalarVariable::parameter("seed", ScalarValue::Integer(1), fixed)
            .with_description("Seed of the force and torque noise (the scenario's seed), >= 0"),
        ScalarVariable::parameter("disturbance.kind", ScalarValue::String("nominal".into()), fixed)
            .with_description(
                "nominal (default): no internal noise; noise, wind or wind-strong: the closed loop's low-pass filtered force and torque noise acts on the plant in Co-Simulation, added to the force and torque inputs (advanced once per internal step; Model Exchange has none; the wind comes from the wind inputs)",
            ),
        ScalarVariable::parameter("disturbance.noise_scale", ScalarValue::Real(1.0), fixed)
            .with_description("Multiplies the force and torque noise sigma, range [0, 1000]"),
        ScalarVariable::parameter(
            "disturbance.force.sigma_force",
            ScalarValue::Real(d.sigma_force),
            fixed,
        )
        .with_unit(Some("N"))
        .with_description("Force noise sigma per world axis, >= 0"),
        ScalarVariable::parameter(
            "disturbance.force.sigma_torque",
            ScalarValue::Real(d.sigma_torque),
            fixed,
        )
        .with_unit(Some("N.m"))
        .with_description("Torque noise sigma per body axis, >= 0"),
        ScalarVariable::parameter("disturbance.force.cutoff", ScalarValue::Real(d.cutoff), fixed)
            .with_unit(Some("Hz"))
            .with_description("Cutoff frequency of the force and torque low-pass, (0, 1e6]"),
    ]
}

/// The internal force and torque noise the parameters ask for: `None` when off. The error
/// names the parameter, its value and the allowed range.
pub fn from_values(
    values: &[ScalarValue],
    dt: f64,
) -> Result<Option<(usize, Disturbances)>, String> {
    let at = |k: usize| &values[pos::NOISE + k];
    let int = |k: usize| match at(k) {
        ScalarValue::Integer(v) => *v,
        _ => 0,
    };
    let (vehicle, seed) = (int(0), int(1));
    if vehicle < 1 {
        return Err(format!(
            "vehicle = {vehicle}: must be >= 1 (1 = the leader)"
        ));
    }
    if seed < 0 {
        return Err(format!("seed = {seed}: must be >= 0"));
    }
    let name = at(2).as_str().unwrap_or_default();
    let kind: DisturbanceKind = name.parse().map_err(|e| format!("disturbance.kind: {e}"))?;
    let real = |k: usize| at(k).as_real().unwrap_or(f64::NAN);
    let mut cfg = DisturbanceConfig::preset(if kind.has_noise() {
        DisturbanceKind::Noise
    } else {
        DisturbanceKind::Nominal
    });
    cfg.noise_scale = real(3);
    cfg.force.sigma_force = real(4);
    cfg.force.sigma_torque = real(5);
    cfg.force.cutoff = real(6);
    cfg.validate()
        .map_err(|e| e.within("disturbance").to_string())?;
    let v = vehicle as usize;
    Ok(cfg
        .has_force_noise()
        .then(|| (v - 1, Disturbances::new(&cfg, v, seed as u64, dt))))
}
