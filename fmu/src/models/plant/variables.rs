//! QuadPlant's variable table (design §17): parameters, inputs, the 12 states as outputs and
//! their derivatives, and the start.toml that sets their start values.

use quadform_model::keypath::{self, Leaves};
use quadform_model::plant::PlantModel;
use quadform_model::PlantParams;

use crate::runtime::Found;
use crate::variables::{
    fmi_settings, Causality, DependencyKind, ModelInfo, ScalarValue, ScalarVariable, VarType,
    Variability, VariableTable,
};

/// Model identifier and model name.
pub const NAME: &str = "QuadPlant";

/// The physical parameters exposed, with unit and description: (name, unit, description).
const PHYSICAL: [(&str, &str, &str); 17] = [
    ("m", "kg", "Mass"),
    ("l", "m", "Arm length, centre of mass to rotor axis"),
    ("g", "m/s2", "Gravitational acceleration"),
    ("i_m", "kg.m2", "Rotor inertia"),
    ("k", "N.s2", "Thrust coefficient"),
    ("b", "N.m.s2", "Rotor drag-torque coefficient"),
    ("ixx", "kg.m2", "Body inertia about x"),
    ("iyy", "kg.m2", "Body inertia about y"),
    ("izz", "kg.m2", "Body inertia about z"),
    ("ax", "kg/s", "Translational drag along world x"),
    ("ay", "kg/s", "Translational drag along world y"),
    ("az", "kg/s", "Translational drag along world z"),
    ("a_roll", "N.m.s/rad", "Rotational drag on roll"),
    ("a_pitch", "N.m.s/rad", "Rotational drag on pitch"),
    ("a_yaw", "N.m.s/rad", "Rotational drag on yaw"),
    (
        "w_min",
        "rad/s",
        "Lowest motor speed (inputs are clamped to it)",
    ),
    (
        "w_max",
        "rad/s",
        "Highest motor speed (inputs are clamped to it)",
    ),
];

fn physical_field(p: &mut PlantParams, i: usize) -> &mut f64 {
    match i {
        0 => &mut p.m,
        1 => &mut p.l,
        2 => &mut p.g,
        3 => &mut p.i_m,
        4 => &mut p.k,
        5 => &mut p.b,
        6 => &mut p.ixx,
        7 => &mut p.iyy,
        8 => &mut p.izz,
        9 => &mut p.ax,
        10 => &mut p.ay,
        11 => &mut p.az,
        12 => &mut p.a_roll,
        13 => &mut p.a_pitch,
        14 => &mut p.a_yaw,
        15 => &mut p.w_min,
        _ => &mut p.w_max,
    }
}

/// The 12 states: (name, unit, description).
pub const STATES: [(&str, &str, &str); 12] = [
    ("x", "m", "Position x (world)"),
    ("y", "m", "Position y (world)"),
    ("z", "m", "Position z (world, up)"),
    ("roll", "rad", "Roll angle phi (ZYX Euler)"),
    ("pitch", "rad", "Pitch angle theta (ZYX Euler)"),
    ("yaw", "rad", "Yaw angle psi (ZYX Euler)"),
    ("vx", "m/s", "Velocity x (world)"),
    ("vy", "m/s", "Velocity y (world)"),
    ("vz", "m/s", "Velocity z (world)"),
    ("roll_rate", "rad/s", "Roll rate d(phi)/dt"),
    ("pitch_rate", "rad/s", "Pitch rate d(theta)/dt"),
    ("yaw_rate", "rad/s", "Yaw rate d(psi)/dt"),
];

/// Derivative units in state order.
const DER_UNITS: [&str; 12] = [
    "m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s", "m/s2", "m/s2", "m/s2", "rad/s2", "rad/s2",
    "rad/s2",
];

/// Inputs: (name, unit, description).
pub const INPUTS: [(&str, &str, &str); 7] = [
    ("motor.w1", "rad/s", "Speed command of rotor 1 (+x)"),
    ("motor.w2", "rad/s", "Speed command of rotor 2 (-y)"),
    ("motor.w3", "rad/s", "Speed command of rotor 3 (-x)"),
    ("motor.w4", "rad/s", "Speed command of rotor 4 (+y)"),
    ("wind.x", "m/s", "Wind velocity x at the vehicle (world)"),
    ("wind.y", "m/s", "Wind velocity y at the vehicle (world)"),
    ("wind.z", "m/s", "Wind velocity z at the vehicle (world)"),
];

/// Disturbance inputs (zero unless set): (name, unit, description). In the table after
/// `grounded`, so the first seven inputs keep their value references; their numbers follow
/// [`INPUTS`] (7..12).
pub const DISTURBANCE_INPUTS: [(&str, &str, &str); 6] = [
    ("force.x", "N", "External force x on the vehicle (world)"),
    ("force.y", "N", "External force y on the vehicle (world)"),
    ("force.z", "N", "External force z on the vehicle (world)"),
    ("torque.x", "N.m", "External torque about the body x axis"),
    ("torque.y", "N.m", "External torque about the body y axis"),
    ("torque.z", "N.m", "External torque about the body z axis"),
];

/// Every input: [`INPUTS`] then [`DISTURBANCE_INPUTS`].
pub const INPUT_COUNT: usize = INPUTS.len() + DISTURBANCE_INPUTS.len();

/// The names of [`STATES`] (QuadPlant's state outputs, QuadController's state inputs).
pub const STATE_NAMES: [&str; 12] = {
    let mut names = [""; 12];
    let mut i = 0;
    while i < names.len() {
        names[i] = STATES[i].0;
        i += 1;
    }
    names
};

/// The names of every real input, [`INPUTS`] then [`DISTURBANCE_INPUTS`].
pub const INPUT_NAMES: [&str; INPUT_COUNT] = {
    let mut names = [""; INPUT_COUNT];
    let mut i = 0;
    while i < INPUT_COUNT {
        names[i] = if i < INPUTS.len() {
            INPUTS[i].0
        } else {
            DISTURBANCE_INPUTS[i - INPUTS.len()].0
        };
        i += 1;
    }
    names
};

/// What each state derivative depends on, in state order: states (`s:` position in
/// [`STATES`]) and inputs (`i:` input number, [`INPUTS`] then [`DISTURBANCE_INPUTS`]), read off the equations of both plant
/// models airborne (model/src/plant.rs): d(position)/dt = velocity and d(angles)/dt = rates
/// (identities); the accelerations take the attitude, the thrust of all four motors and the
/// drag on the airspeed along their own axis (d(vz)/dt has no yaw); the angular accelerations
/// take the rates, the torques of all four motors (and the gyroscopic term) and, in the `full`
/// model, roll and pitch. Position never enters; wind and force enter only their axis'
/// acceleration; the torque about x only roll's, the torques about y and z all three (the
/// `full` model maps body to Euler rates through roll and pitch).
pub const DERIVATIVE_DEPENDENCIES: [&[Dep]; 12] = [
    &[Dep::S(6)],
    &[Dep::S(7)],
    &[Dep::S(8)],
    &[Dep::S(9)],
    &[Dep::S(10)],
    &[Dep::S(11)],
    &[
        ATT[0],
        ATT[1],
        ATT[2],
        Dep::S(6),
        MOT[0],
        MOT[1],
        MOT[2],
        MOT[3],
        Dep::I(4),
        Dep::I(7),
    ],
    &[
        ATT[0],
        ATT[1],
        ATT[2],
        Dep::S(7),
        MOT[0],
        MOT[1],
        MOT[2],
        MOT[3],
        Dep::I(5),
        Dep::I(8),
    ],
    &[
        ATT[0],
        ATT[1],
        Dep::S(8),
        MOT[0],
        MOT[1],
        MOT[2],
        MOT[3],
        Dep::I(6),
        Dep::I(9),
    ],
    &ROLL_ACC,
    &PITCH_YAW_ACC,
    &PITCH_YAW_ACC,
];

/// The physical parameters (positions in [`PHYSICAL`]) each state derivative depends on, in
/// state order, besides the motor limits w_min and w_max of every derivative that takes the
/// motors: the kinematic rows none; the accelerations mass, thrust coefficient, their axis'
/// drag (and g on z); the angular accelerations the arm, rotor and body inertias, thrust and
/// drag-torque coefficients and rotational drags (roll's own drag only in roll).
const DERIVATIVE_PARAMETERS: [&[usize]; 12] = [
    &[],
    &[],
    &[],
    &[],
    &[],
    &[],
    &[0, 4, 9],
    &[0, 4, 10],
    &[0, 2, 4, 11],
    &[1, 3, 4, 5, 6, 7, 8, 12, 13, 14],
    &[1, 3, 4, 5, 6, 7, 8, 13, 14],
    &[1, 3, 4, 5, 6, 7, 8, 13, 14],
];

/// The states a start on the ground (initial.z ≤ 0 with plant.ground_contact on) resets:
/// roll, pitch, the velocities and the roll and pitch rates (z is clamped to 0).
const GROUND_RESET: [usize; 7] = [3, 4, 6, 7, 8, 9, 10];

/// What initial unknowns depend on in Initialization Mode (FMI 2.0 §2.2.8): each state is its
/// initial.* parameter, reset when starting grounded (so also initial.z and
/// plant.ground_contact); a derivative takes the initial values of its states, its inputs, its
/// physical parameters, the equations (plant.model) for the angular accelerations, and the
/// grounded start for all but d(yaw)/dt (grounded, the dynamics hold the vehicle).
fn initial_dependencies(unknown: InitialUnknown) -> Vec<(usize, DependencyKind)> {
    let ground = [pos::INITIAL + 2, pos::GROUND];
    let mut deps: Vec<usize> = match unknown {
        InitialUnknown::State(i) => {
            let mut d = vec![pos::INITIAL + i];
            if GROUND_RESET.contains(&i) {
                d.extend(ground);
            }
            d
        }
        InitialUnknown::Derivative(i) => {
            let mut d: Vec<usize> = DERIVATIVE_DEPENDENCIES[i]
                .iter()
                .map(|k| match k {
                    Dep::S(j) => pos::INITIAL + j,
                    Dep::I(_) => k.position(),
                })
                .collect();
            d.extend(DERIVATIVE_PARAMETERS[i].iter().map(|p| pos::PHYSICAL + p));
            if DERIVATIVE_DEPENDENCIES[i].contains(&MOT[0]) {
                d.extend([pos::PHYSICAL + 15, pos::PHYSICAL + 16]);
            }
            if i >= 9 {
                d.push(pos::MODEL);
            }
            if i != 5 {
                d.extend(ground);
            }
            d
        }
        InitialUnknown::Grounded => ground.to_vec(),
    };
    deps.sort_unstable();
    deps.dedup();
    deps.into_iter()
        .map(|d| (d, DependencyKind::Dependent))
        .collect()
}

/// An initial unknown of QuadPlant.
#[derive(Clone, Copy)]
enum InitialUnknown {
    State(usize),
    Derivative(usize),
    Grounded,
}

/// A known a derivative depends on: a state or an input, by position in its list.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dep {
    S(usize),
    I(usize),
}

const ATT: [Dep; 3] = [Dep::S(3), Dep::S(4), Dep::S(5)];
const MOT: [Dep; 4] = [Dep::I(0), Dep::I(1), Dep::I(2), Dep::I(3)];
const ROLL_ACC: [Dep; 12] = [
    Dep::S(3),
    Dep::S(4),
    Dep::S(9),
    Dep::S(10),
    Dep::S(11),
    MOT[0],
    MOT[1],
    MOT[2],
    MOT[3],
    Dep::I(10),
    Dep::I(11),
    Dep::I(12),
];
const PITCH_YAW_ACC: [Dep; 11] = [
    Dep::S(3),
    Dep::S(4),
    Dep::S(9),
    Dep::S(10),
    Dep::S(11),
    MOT[0],
    MOT[1],
    MOT[2],
    MOT[3],
    Dep::I(11),
    Dep::I(12),
];

impl Dep {
    /// The known's table position.
    pub fn position(self) -> usize {
        match self {
            Dep::S(k) => pos::STATES + k,
            Dep::I(k) => input_position(k),
        }
    }
}

/// The model's number for the `grounded` output (0..11 are the states, 12..23 the
/// derivatives).
pub const GROUNDED_ID: u32 = 24;

/// The table position of input number `k` (0..[`INPUT_COUNT`]).
pub fn input_position(k: usize) -> usize {
    if k < INPUTS.len() {
        pos::INPUTS + k
    } else {
        pos::DISTURBANCE + k - INPUTS.len()
    }
}

/// Number of event indicators declared (ground contact).
pub const EVENT_INDICATORS: usize = 1;

/// Table positions of the fixed blocks.
pub mod pos {
    pub const PHYSICAL: usize = 0;
    pub const MODEL: usize = 17;
    pub const GROUND: usize = 18;
    pub const DT: usize = 19;
    pub const INITIAL: usize = 20;
    pub const INPUTS: usize = 32;
    pub const STATES: usize = 39;
    pub const DERIVATIVES: usize = 51;
    /// The Boolean output `grounded`.
    pub const GROUNDED: usize = 63;
    /// The disturbance inputs `force.*`, `torque.*`.
    pub const DISTURBANCE: usize = 64;
    /// The force and torque noise settings ([`super::super::noise::PARAMETERS`]).
    pub const NOISE: usize = 70;
    /// `fmu.max_step` (design §10.1).
    pub const MAX_STEP: usize = 77;
    pub const COUNT: usize = 78;
}

/// The QuadPlant table with compiled defaults.
pub fn default_table() -> VariableTable {
    let p = PlantParams::default();
    let mut vars = Vec::with_capacity(pos::COUNT);
    let mut pp = p.clone();
    for (i, (name, unit, desc)) in PHYSICAL.iter().enumerate() {
        let v = *physical_field(&mut pp, i);
        vars.push(
            ScalarVariable::parameter(
                format!("plant.{name}"),
                ScalarValue::Real(v),
                Variability::Tunable,
            )
            .with_unit(Some(unit))
            .with_description(*desc),
        );
    }
    vars.push(
        ScalarVariable::parameter(
            "plant.model",
            ScalarValue::String("paper".into()),
            Variability::Fixed,
        )
        .with_description("Equations of motion: paper (the published equations, Euler rates standing in for body rates) or full (Newton-Euler)"),
    );
    vars.push(
        ScalarVariable::parameter(
            "plant.ground_contact",
            ScalarValue::Boolean(false),
            Variability::Fixed,
        )
        .with_description("Ground contact at z = 0: touch-down holds the vehicle level at rest, lift-off when the thrust exceeds the weight"),
    );
    vars.push(
        ScalarVariable::parameter("sim.dt", ScalarValue::Real(1e-3), Variability::Fixed)
            .with_unit(Some("s"))
            .with_description("Internal fixed RK4 step of Co-Simulation, 1e-5 to 1 s"),
    );
    for (name, unit, desc) in STATES.iter() {
        let start = if *name == "z" { 1.0 } else { 0.0 };
        vars.push(
            ScalarVariable::parameter(
                format!("initial.{name}"),
                ScalarValue::Real(start),
                Variability::Fixed,
            )
            .with_unit(Some(unit))
            .with_description(format!("Initial value: {desc}")),
        );
    }
    let hover = p.hover_speed();
    for (i, (name, unit, desc)) in INPUTS.iter().enumerate() {
        let start = if i < 4 { hover } else { 0.0 };
        vars.push(
            ScalarVariable::input(*name, start, i as u32)
                .with_unit(Some(unit))
                .with_description(*desc),
        );
    }
    // An output is its own state: it depends on no input, and on itself as a state (ME).
    for (i, (name, unit, desc)) in STATES.iter().enumerate() {
        vars.push(
            ScalarVariable::output(*name, VarType::Real, Variability::Continuous, i as u32)
                .with_unit(Some(unit))
                .with_description(*desc)
                .with_dependencies(vec![(pos::STATES + i, DependencyKind::Constant)])
                .with_initial_dependencies(initial_dependencies(InitialUnknown::State(i))),
        );
    }
    for (i, (name, _, _)) in STATES.iter().enumerate() {
        let mut v = ScalarVariable::output(
            format!("der({name})"),
            VarType::Real,
            Variability::Continuous,
            (12 + i) as u32,
        )
        .with_unit(Some(DER_UNITS[i]))
        .with_description(format!("Time derivative of {name}"))
        .with_dependencies(
            DERIVATIVE_DEPENDENCIES[i]
                .iter()
                .map(|d| {
                    let kind = if i < 6 {
                        DependencyKind::Constant
                    } else {
                        DependencyKind::Dependent
                    };
                    (d.position(), kind)
                })
                .collect(),
        )
        .with_initial_dependencies(initial_dependencies(InitialUnknown::Derivative(i)));
        v.causality = Causality::Local;
        v.derivative_of = Some(pos::STATES + i);
        vars.push(v);
    }
    // Changes only at the touch-down and lift-off events; between them it depends on nothing.
    vars.push(
        ScalarVariable::output("grounded", VarType::Boolean, Variability::Discrete, GROUNDED_ID)
            .with_description(
                "True while the vehicle rests on the ground (plant.ground_contact on: from touch-down until the thrust exceeds the weight); always false with ground contact off",
            )
            .with_dependencies(Vec::new())
            .with_initial_dependencies(initial_dependencies(InitialUnknown::Grounded)),
    );
    for (i, (name, unit, desc)) in DISTURBANCE_INPUTS.iter().enumerate() {
        vars.push(
            ScalarVariable::input(*name, 0.0, (INPUTS.len() + i) as u32)
                .with_unit(Some(unit))
                .with_description(*desc),
        );
    }
    vars.extend(super::noise::parameters());
    vars.extend(fmi_settings());
    debug_assert_eq!(vars.len(), pos::COUNT);
    VariableTable {
        info: ModelInfo {
            name: NAME,
            description: "One quadcopter's 6-DOF plant: motor speeds and wind in, 12 states and the ground contact out; Co-Simulation (fixed-step RK4) and Model Exchange".into(),
            model_exchange: true,
            directional_derivative: true,
            number_of_event_indicators: EVENT_INDICATORS,
            default_start: 0.0,
            default_stop: 10.0,
            default_step: 0.01,
            default_tolerance: Some(1e-8),
        },
        vars,
    }
}

/// The table with start values taken from a start.toml (keys = parameter and input names).
/// Unknown keys and values of the wrong type are errors. Motor inputs not given start at the
/// hover speed of the resulting parameters.
pub fn table_with_start(start: Option<&toml::Table>) -> Result<VariableTable, String> {
    let mut t = default_table();
    let Some(doc) = start else { return Ok(t) };
    for (key, _) in keypath::flatten(doc, Leaves::All) {
        let Some(i) = t.position(&key) else {
            return Err(format!("start.toml: unknown key {key}"));
        };
        if t.vars[i].start.is_none() {
            return Err(format!("start.toml: {key} is not a parameter or input"));
        }
    }
    let mut motors_given = false;
    for (i, v) in t.vars.iter_mut().enumerate() {
        if v.start.is_none() {
            continue;
        }
        if let Some(tv) = keypath::get(doc, &v.name) {
            let val = ScalarValue::from_toml(v.ty, tv).ok_or_else(|| {
                format!("start.toml: {} = {tv} is not a {}", v.name, v.ty.xml_name())
            })?;
            if (pos::INPUTS..pos::INPUTS + 4).contains(&i) {
                motors_given = true;
            }
            v.start = Some(val);
        }
    }
    if !motors_given {
        let values = t.start_values();
        let params = params_from(&values).map_err(|e| format!("start.toml: {e}"))?;
        let hover = params.hover_speed();
        for v in &mut t.vars[pos::INPUTS..pos::INPUTS + 4] {
            v.start = Some(ScalarValue::Real(hover));
        }
    }
    Ok(t)
}

/// start.toml text for a table's parameter start values (inputs are left to their hover
/// default).
pub fn start_toml(table: &VariableTable) -> Result<String, String> {
    let mut root = toml::Table::new();
    let parameters = table.vars[..pos::INPUTS]
        .iter()
        .chain(&table.vars[pos::NOISE..pos::MAX_STEP]);
    for v in parameters {
        let Some(s) = &v.start else { continue };
        keypath::set_with(
            &mut root,
            &v.name,
            s.to_toml(),
            |_, new| Ok(new),
            |_| format!("start.toml: {} is not a dotted key", v.name),
        )?;
    }
    let text = toml::to_string(&root).map_err(|e| format!("start.toml: {e}"))?;
    Ok(format!(
        "# QuadPlant start values (design §10): read at fmi2Instantiate; keys are the FMU's\n# parameter names. The motor inputs start at hover unless motor.w1..w4 are given.\n{text}"
    ))
}

/// The registry's lookup: QuadPlant's table for its GUID, start values from the start.toml
/// text; `Ok(None)` for any other GUID.
pub fn find(guid: &str, start: Option<&str>) -> Result<Option<Found>, String> {
    if guid != self::guid() {
        return Ok(None);
    }
    let doc = start
        .map(toml::from_str::<toml::Table>)
        .transpose()
        .map_err(|e| format!("start.toml: {e}"))?;
    Ok(Some(Found {
        table: table_with_start(doc.as_ref())?,
        base_config: None,
    }))
}

/// The GUID of every QuadPlant build (start values do not enter it).
pub fn guid() -> String {
    default_table().guid()
}

/// The plant parameters (physical ones and the equations) from the value vector, validated.
pub fn params_from(values: &[ScalarValue]) -> Result<PlantParams, String> {
    let mut p = PlantParams::default();
    for i in 0..PHYSICAL.len() {
        *physical_field(&mut p, i) = values[pos::PHYSICAL + i].as_real().unwrap_or(f64::NAN);
    }
    p.tau_m = 0.0;
    p.model = match values[pos::MODEL].as_str() {
        Some("paper") => PlantModel::Paper,
        Some("full") => PlantModel::Full,
        other => {
            return Err(format!(
                "plant.model = {}: must be \"paper\" or \"full\"",
                other.unwrap_or("?")
            ))
        }
    };
    p.validate().map_err(|e| format!("plant.{e}"))?;
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn table_is_consistent() {
        let t = default_table();
        t.check().unwrap();
        assert_eq!(t.vars.len(), pos::COUNT);
        assert_eq!(t.vars[pos::STATES + 2].name, "z");
        assert_eq!(t.vars[pos::INITIAL + 2].start, Some(ScalarValue::Real(1.0)));
        assert_eq!(t.states().len(), 12);
        let hover = PlantParams::default().hover_speed();
        assert_eq!(t.vars[pos::INPUTS].start, Some(ScalarValue::Real(hover)));
    }

    #[test]
    fn start_toml_round_trips_and_moves_hover() {
        let t = default_table();
        let text = start_toml(&t).unwrap();
        let doc: toml::Table = toml::from_str(&text).unwrap();
        let t2 = table_with_start(Some(&doc)).unwrap();
        for (a, b) in t.vars.iter().zip(&t2.vars) {
            assert_eq!(a.start, b.start, "{}", a.name);
        }
        let doc: toml::Table = toml::from_str("[plant]\nm = 0.936").unwrap();
        let t3 = table_with_start(Some(&doc)).unwrap();
        let hover = t3.vars[pos::INPUTS]
            .start
            .as_ref()
            .unwrap()
            .as_real()
            .unwrap();
        // Hover √(m g / 4k) scales with √m.
        let h0 = PlantParams::default().hover_speed();
        assert!((hover / h0 - 2f64.sqrt()).abs() < 1e-12);
        assert_eq!(t.guid(), t3.guid());
        let doc: toml::Table = toml::from_str("[plant]\nmass = 1.0").unwrap();
        assert!(table_with_start(Some(&doc)).is_err());
        let doc: toml::Table = toml::from_str("[plant]\nm = \"heavy\"").unwrap();
        assert!(table_with_start(Some(&doc)).is_err());
    }
}
