//! QuadController's variable table (design §17): `config`, `vehicle`, the scenario settings a
//! vehicle's controller reads, the plant-state, contact, leader and reference inputs, and the
//! controller's outputs with the dependencies they have at a control instant.

use quadform_model::Scenario;

use crate::models::formation::variables::scenario_parameter;
use crate::runtime::Found;
use crate::variables::{
    fmi_settings, ModelInfo, ScalarValue, ScalarVariable, VarType, Variability, VariableTable,
};

/// Model identifier and model name.
pub const NAME: &str = "QuadController";

/// The model's own parameter: which vehicle of the formation this controller flies.
pub const VEHICLE: &str = "vehicle";

/// Whether scenario setting `key` is one a vehicle's controller reads: the law and its gains,
/// the control timing, the allocation, the controller's plant model, the formation (the slot,
/// who followers follow, the link), the reference, the sensor noise and its seed, and sim.dt
/// (the control instants are multiples of it, as in the closed loop).
pub fn is_controller_setting(key: &str) -> bool {
    const EXACT: [&str; 9] = [
        "seed",
        "controller",
        "ki_law",
        "sim.dt",
        "disturbance.kind",
        "disturbance.noise_scale",
        "formation.shape",
        "formation.vehicles",
        "formation.d",
    ];
    const PREFIXES: [&str; 10] = [
        "ctrl.",
        "pid.",
        "fuzzy.",
        "alloc.",
        "plant.",
        "reference.",
        "disturbance.sensor.",
        "formation.follow",
        "formation.offsets",
        "formation.link.",
    ];
    EXACT.contains(&key) || PREFIXES.iter().any(|p| key.starts_with(p))
}

/// The 12 plant-state inputs (QuadPlant's output names) and the controller's use of them:
/// (name, unit, description).
pub const STATE_INPUTS: [(&str, &str, &str); 12] = [
    ("x", "m", "True position x of this vehicle (world)"),
    ("y", "m", "True position y of this vehicle (world)"),
    ("z", "m", "True position z of this vehicle (world, up)"),
    ("roll", "rad", "True roll angle of this vehicle"),
    ("pitch", "rad", "True pitch angle of this vehicle"),
    ("yaw", "rad", "True yaw angle of this vehicle"),
    (
        "vx",
        "m/s",
        "Velocity x (not used: the controller measures the pose only)",
    ),
    (
        "vy",
        "m/s",
        "Velocity y (not used: the controller measures the pose only)",
    ),
    (
        "vz",
        "m/s",
        "Velocity z (not used: the controller measures the pose only)",
    ),
    (
        "roll_rate",
        "rad/s",
        "Roll rate (not used: the controller measures the pose only)",
    ),
    (
        "pitch_rate",
        "rad/s",
        "Pitch rate (not used: the controller measures the pose only)",
    ),
    (
        "yaw_rate",
        "rad/s",
        "Yaw rate (not used: the controller measures the pose only)",
    ),
];

/// The input number of `grounded` (after the 12 states).
pub const GROUNDED_INPUT: u32 = 12;

/// The leader's measured pose a follower tracks its slot around (connect the leader
/// controller's `measured.*`): (name, unit, description). Input numbers 13..16.
pub const LEADER_INPUTS: [(&str, &str, &str); 4] = [
    (
        "leader.x",
        "m",
        "Leader's measured position x (followers; from the leader controller's measured.x)",
    ),
    (
        "leader.y",
        "m",
        "Leader's measured position y (followers; from the leader controller's measured.y)",
    ),
    (
        "leader.z",
        "m",
        "Leader's measured position z (followers; from the leader controller's measured.z)",
    ),
    (
        "leader.yaw",
        "rad",
        "Leader's measured yaw (followers; from the leader controller's measured.yaw)",
    ),
];

/// The external reference (reference.kind = external): (name, unit, description). Input
/// numbers 17..20, the names of QuadFormation's reference inputs.
pub const REFERENCE_INPUTS: [(&str, &str, &str); 4] = [
    (
        "ref.x",
        "m",
        "Leader reference x (used when reference.kind = external)",
    ),
    (
        "ref.y",
        "m",
        "Leader reference y (used when reference.kind = external)",
    ),
    (
        "ref.z",
        "m",
        "Leader reference z (used when reference.kind = external)",
    ),
    (
        "ref.yaw",
        "rad",
        "Leader reference yaw (used when reference.kind = external)",
    ),
];

/// First input number of [`LEADER_INPUTS`] and of [`REFERENCE_INPUTS`].
pub const LEADER_INPUT: u32 = 13;
pub const REFERENCE_INPUT: u32 = 17;
/// Number of real inputs (the Boolean `grounded` has its own number in between).
pub const INPUT_COUNT: usize = 21;

/// The six channels' names (x, y, z, roll, pitch, yaw).
pub const CHANNELS: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];

/// The outputs' model numbers: motors 0..3, measured pose 4..9, setpoint 10..13, channel
/// errors 14..19, gains 20..37 (channel-major, kp ki kd).
pub mod out {
    pub const MOTORS: u32 = 0;
    pub const MEASURED: u32 = 4;
    pub const SETPOINT: u32 = 10;
    pub const ERROR: u32 = 14;
    pub const GAINS: u32 = 20;
    pub const COUNT: u32 = 38;
}

/// Inputs an output's update at a control instant is computed from, by name.
type Knowns = Vec<&'static str>;

fn union(parts: &[&[&'static str]]) -> Knowns {
    let mut v: Knowns = parts.iter().flat_map(|p| p.iter().copied()).collect();
    v.sort_unstable();
    v.dedup();
    v
}

/// What setpoint component `c` (x, y, z, yaw) depends on: the leader's measurement for a
/// follower (its slot turns with the leader's yaw), the reference for the leader or a follower
/// of the reference (external only; its slot turns with the reference yaw). Read off
/// `slot_sc`: x = p.x + cos ψ·Δx − sin ψ·Δy, y = p.y + sin ψ·Δx + cos ψ·Δy, z = p.z + Δz.
fn setpoint_knowns(c: &str) -> Knowns {
    match c {
        "x" => vec!["leader.x", "leader.yaw", "ref.x", "ref.yaw"],
        "y" => vec!["leader.y", "leader.yaw", "ref.y", "ref.yaw"],
        "z" => vec!["leader.z", "ref.z"],
        _ => vec!["leader.yaw", "ref.yaw"],
    }
}

/// The knowns of the error of outer channel `c` (x, y, z, yaw): setpoint minus measured.
fn outer_error_knowns(c: &'static str) -> Knowns {
    union(&[&[c], &setpoint_knowns(c)])
}

/// The knowns of the desired roll and pitch (the thrust-vector inversion of the x, y, z
/// channel outputs in the measured yaw's frame; x and y integrate only when airborne, so
/// `grounded` enters).
fn tilt_knowns() -> Knowns {
    union(&[
        &outer_error_knowns("x"),
        &outer_error_knowns("y"),
        &outer_error_knowns("z"),
        &["yaw", "grounded"],
    ])
}

/// The knowns of channel `ch`'s error (x, y, z, yaw: setpoint minus measured; roll, pitch:
/// desired minus measured angle).
fn channel_error_knowns(ch: &'static str) -> Knowns {
    match ch {
        "roll" | "pitch" => union(&[&tilt_knowns(), &[ch]]),
        _ => outer_error_knowns(ch),
    }
}

/// The knowns of the motor commands: the allocation of thrust (z channel, tilt through the
/// measured roll and pitch) and the three torques (the roll, pitch and yaw channels).
fn motor_knowns() -> Knowns {
    union(&[
        &channel_error_knowns("roll"),
        &channel_error_knowns("pitch"),
        &channel_error_knowns("yaw"),
        &["roll", "pitch"],
    ])
}

/// The inputs the update at a control instant computes output `name` from (for an output of
/// this table; none for any other name). The step from the instant reads them (the outputs
/// depend on no input at the same communication point).
pub fn update_uses(name: &str) -> Knowns {
    let Some((group, c)) = name.split_once('.') else {
        return Vec::new();
    };
    let channel = |c: &str| CHANNELS.iter().copied().find(|ch| *ch == c);
    match group {
        "motor" => motor_knowns(),
        "measured" => channel(c).map(|c| vec![c]).unwrap_or_default(),
        "setpoint" => setpoint_knowns(c),
        "error" => channel(c).map(channel_error_knowns).unwrap_or_default(),
        "gain" => c
            .split_once('.')
            .and_then(|(ch, _)| channel(ch))
            .map(channel_error_knowns)
            .unwrap_or_default(),
        _ => Vec::new(),
    }
}

/// The compiled defaults: the default preset (`tuned`, design §13).
pub fn canonical_scenario() -> Scenario {
    quadform_model::preset::default_scenario()
}

/// The QuadController table with start values from `start` (its parameter list is the
/// canonical scenario's controller settings whatever `start` holds, so the GUID is fixed).
pub fn table(start: &Scenario) -> Result<VariableTable, String> {
    let canon = canonical_scenario();
    let start_tree = start.to_table();
    let mut vars = vec![
        ScalarVariable::parameter("config", ScalarValue::String(String::new()), Variability::Fixed).with_description(
            "TOML merged over resources/start.toml before the scalar parameters: for settings that are not scalar (reference.waypoints, formation.offsets, rule tables, ctrl.channel overrides)",
        ),
        ScalarVariable::parameter(VEHICLE, ScalarValue::Integer(1), Variability::Fixed)
            .with_description("Which vehicle of the formation this controller flies, 1 to formation.vehicles: 1 is the leader (tracks the reference), the others follow their slot; its sensor noise is that vehicle's stream of seed"),
    ];
    for (key, v) in canon.scalar_settings() {
        if is_controller_setting(&key) {
            vars.push(scenario_parameter(&key, &v, &start_tree)?);
        }
    }
    for (i, (name, unit, desc)) in STATE_INPUTS.iter().enumerate() {
        vars.push(
            ScalarVariable::input(*name, 0.0, i as u32)
                .with_unit(Some(unit))
                .with_description(*desc),
        );
    }
    let mut grounded = ScalarVariable::input("grounded", 0.0, GROUNDED_INPUT).with_description(
        "This vehicle rests on the ground (QuadPlant's grounded): freezes the x, y, roll and pitch integrators",
    );
    grounded.ty = VarType::Boolean;
    grounded.variability = Variability::Discrete;
    grounded.start = Some(ScalarValue::Boolean(true));
    vars.push(grounded);
    for (k, (name, unit, desc)) in LEADER_INPUTS.iter().enumerate() {
        vars.push(
            ScalarVariable::input(*name, 0.0, LEADER_INPUT + k as u32)
                .with_unit(Some(unit))
                .with_description(*desc),
        );
    }
    let step = start.reference.step;
    for (k, (name, unit, desc)) in REFERENCE_INPUTS.iter().enumerate() {
        vars.push(
            ScalarVariable::input(*name, step[k], REFERENCE_INPUT + k as u32)
                .with_unit(Some(unit))
                .with_description(*desc),
        );
    }
    // No output depends on an input at the same communication point (the update of an
    // instant is made by the step from it), and before the first step every output is 0.
    let output = |name: String, id: u32, unit: &'static str, desc: String| {
        let uses = update_uses(&name).join(", ");
        ScalarVariable::output(name, VarType::Real, Variability::Discrete, id)
            .with_unit(Some(unit))
            .with_description(format!("{desc}; the update computes it from: {uses}"))
            .with_dependencies(Vec::new())
            .with_initial_dependencies(Vec::new())
    };
    for w in 0..4 {
        vars.push(output(
            format!("motor.w{}", w + 1),
            out::MOTORS + w,
            "rad/s",
            format!(
                "Speed command of rotor {} (connect to QuadPlant's motor.w{})",
                w + 1,
                w + 1
            ),
        ));
    }
    for (k, c) in CHANNELS.iter().enumerate() {
        let unit = if k < 3 { "m" } else { "rad" };
        vars.push(output(
            format!("measured.{c}"),
            out::MEASURED + k as u32,
            unit,
            format!("Measured {c} at the last control update: true value plus this vehicle's sensor noise (connect a follower's leader.* to the leader's)"),
        ));
    }
    for (k, c) in ["x", "y", "z", "yaw"].iter().enumerate() {
        let unit = if k < 3 { "m" } else { "rad" };
        vars.push(output(
            format!("setpoint.{c}"),
            out::SETPOINT + k as u32,
            unit,
            format!("Setpoint {c} tracked at the last control update (leader: the reference; follower: its slot)"),
        ));
    }
    for (k, ch) in CHANNELS.iter().enumerate() {
        let unit = if k < 3 { "m" } else { "rad" };
        let what = if k == 3 || k == 4 {
            "desired minus measured angle"
        } else {
            "setpoint minus measured"
        };
        vars.push(output(
            format!("error.{ch}"),
            out::ERROR + k as u32,
            unit,
            format!("Error of channel {ch} at the last control update: {what}"),
        ));
    }
    for (k, ch) in CHANNELS.iter().enumerate() {
        for (g, (gain, unit)) in [("kp", "1/s2"), ("ki", "1/s3"), ("kd", "1/s")]
            .iter()
            .enumerate()
        {
            vars.push(output(
                format!("gain.{ch}.{gain}"),
                out::GAINS + (3 * k + g) as u32,
                unit,
                format!("{gain} of channel {ch} in effect at the last control update (scheduled by the fuzzy law, constant under PID)"),
            ));
        }
    }
    vars.extend(fmi_settings());
    let t = VariableTable {
        info: ModelInfo {
            name: NAME,
            description: "One quadcopter's cascade (fuzzy) PID controller exactly as in the quadform closed loop: plant state in, motor speed commands out; the leader tracks the reference, a follower its slot around the leader's measurement".into(),
            model_exchange: false,
            directional_derivative: false,
            number_of_event_indicators: 0,
            default_start: 0.0,
            default_stop: 10.0,
            default_step: start.ctrl.period,
            default_tolerance: None,
        },
        vars,
    };
    t.check()?;
    Ok(t)
}

/// The table with the compiled defaults.
pub fn default_table() -> VariableTable {
    table(&canonical_scenario()).expect("the canonical scenario makes a table")
}

/// The GUID (one build serves every use).
pub fn guid() -> String {
    default_table().guid()
}

/// The registry's lookup: the table for QuadController's GUID with start values from the
/// start.toml text (a scenario) and that text as the base configuration; `Ok(None)` for any
/// other GUID.
pub fn find(guid: &str, start: Option<&str>) -> Result<Option<Found>, String> {
    if guid != self::guid() {
        return Ok(None);
    }
    let (scenario, text) = match start {
        Some(text) => (
            Scenario::from_toml_str(text).map_err(|e| format!("start.toml: {e}"))?,
            text.to_string(),
        ),
        None => {
            let s = canonical_scenario();
            let text = s.to_toml();
            (s, text)
        }
    };
    Ok(Some(Found {
        table: table(&scenario)?,
        base_config: Some(text),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::variables::{Access, Causality};

    #[test]
    fn every_output_has_a_number_and_the_guid_ignores_start_values() {
        let t = default_table();
        let mut ids: Vec<u32> = t
            .vars
            .iter()
            .filter(|v| v.causality == Causality::Output)
            .filter_map(|v| match v.access {
                Access::Model(id) => Some(id),
                _ => None,
            })
            .collect();
        ids.sort_unstable();
        assert_eq!(ids, (0..out::COUNT).collect::<Vec<_>>());
        let mut s = canonical_scenario();
        s.set("seed", "9").unwrap();
        assert_eq!(table(&s).unwrap().guid(), t.guid());
    }
}
