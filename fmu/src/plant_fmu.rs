//! QuadPlant: one vehicle's plant (SPEC §2, §10) as Co-Simulation and Model Exchange.
//!
//! Inputs ω1..ω4 (start at hover) and wind; outputs the 12 states; parameters the physical ones,
//! the equations (`paper` | `full`), ground contact, the CS internal step and the initial state
//! (default z0 = 1 m). The motor lag τ_m is 0, so there are exactly 12 continuous states.
//! Motor commands are clamped to [w_min, w_max] (the motors' range), in CS and ME alike.
//!
//! Ground contact (off by default) follows SPEC §15: lift-off when k Σω² > m g strictly, at the
//! start of a step; touch-down when an airborne step ends with z < 0. In Model Exchange the one
//! event indicator is z while airborne and k Σω² − m g while grounded (a constant 1 when ground
//! contact is off).

use nalgebra::{Vector3, Vector4};
use quadform_model::plant::{Plant, PlantInput, PlantModel, PlantState};
use quadform_model::PlantParams;
use serde::{Deserialize, Serialize};

use quadform_model::keypath::{self, Leaves};

use crate::variables::{
    ModelInfo, ScalarValue, ScalarVariable, VarType, Variability, VariableTable,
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
    pub const COUNT: usize = 63;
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
        .with_description("Equations of motion: paper (Eq. 2 as printed) or full (Newton-Euler)"),
    );
    vars.push(
        ScalarVariable::parameter(
            "plant.ground_contact",
            ScalarValue::Boolean(false),
            Variability::Fixed,
        )
        .with_description("Ground contact at z = 0 (touch-down and lift-off, SPEC 15)"),
    );
    vars.push(
        ScalarVariable::parameter("sim.dt", ScalarValue::Real(1e-3), Variability::Fixed)
            .with_unit(Some("s"))
            .with_description("Internal fixed RK4 step of Co-Simulation"),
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
    for (i, (name, unit, desc)) in STATES.iter().enumerate() {
        vars.push(
            ScalarVariable::output(*name, VarType::Real, Variability::Continuous, i as u32)
                .with_unit(Some(unit))
                .with_description(*desc),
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
        .with_description(format!("Time derivative of {name}"));
        v.causality = crate::variables::Causality::Local;
        v.derivative_of = Some(pos::STATES + i);
        vars.push(v);
    }
    debug_assert_eq!(vars.len(), pos::COUNT);
    VariableTable {
        info: ModelInfo {
            name: NAME,
            description: "One quadcopter's 6-DOF plant (quadform SPEC 2): motor speeds and wind in, 12 states out; Co-Simulation (fixed-step RK4) and Model Exchange".into(),
            model_exchange: true,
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
    for v in &table.vars[..pos::INPUTS] {
        let Some(s) = &v.start else { continue };
        keypath::set_with(
            &mut root,
            &v.name,
            s.to_toml(),
            |_, new| Ok(new),
            |e| format!("start.toml: {}: {e:?}", v.name),
        )?;
    }
    let text = toml::to_string(&root).map_err(|e| format!("start.toml: {e}"))?;
    Ok(format!(
        "# QuadPlant start values (SPEC §10): read at fmi2Instantiate; keys are the FMU's\n# parameter names. The motor inputs start at hover unless motor.w1..w4 are given.\n{text}"
    ))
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

/// The live plant of one QuadPlant instance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QuadPlant {
    pub plant: Plant,
    /// Rigid-body state; `motors` holds the clamped command.
    pub state: PlantState,
    pub grounded: bool,
    pub ground_contact: bool,
    /// CS internal step, s.
    pub dt: f64,
    /// Importer time at which the model starts, s.
    pub start_time: f64,
    /// CS: whole internal steps taken since the start.
    pub steps: u64,
    /// CS: time past the grid point `steps·dt`, s (0 on the grid).
    pub frac: f64,
    /// ME: time set by fmi2SetTime, s.
    pub me_time: f64,
    /// Inputs ω1..ω4 (rad/s, as given) and wind (m/s).
    pub inputs: [f64; 7],
}

/// Why a step failed.
#[derive(Debug, Clone, PartialEq)]
pub struct Diverged {
    /// Time of the last finite state, s.
    pub last_good_time: f64,
    pub message: String,
}

impl QuadPlant {
    /// Builds the plant from the value vector (validating every parameter).
    pub fn build(values: &[ScalarValue], start_time: f64) -> Result<Self, String> {
        let params = params_from(values)?;
        let ground_contact = values[pos::GROUND].as_bool().unwrap_or(false);
        let dt = values[pos::DT].as_real().unwrap_or(f64::NAN);
        if !(dt.is_finite() && dt > 0.0 && dt <= 1.0) {
            return Err(format!("sim.dt = {dt}: must be in (0, 1] s"));
        }
        let mut x = [0.0; 12];
        for (i, xi) in x.iter_mut().enumerate() {
            let v = values[pos::INITIAL + i].as_real().unwrap_or(f64::NAN);
            if !v.is_finite() {
                return Err(format!("initial.{} = {v}: must be finite", STATES[i].0));
            }
            *xi = v;
        }
        if ground_contact && x[2] < 0.0 {
            return Err(format!(
                "initial.z = {}: must be >= 0 m with ground contact on",
                x[2]
            ));
        }
        let mut inputs = [0.0; 7];
        for (i, u) in inputs.iter_mut().enumerate() {
            *u = values[pos::INPUTS + i].as_real().unwrap_or(0.0);
        }
        let mut rt = Self {
            plant: Plant::new(params),
            state: PlantState::default(),
            grounded: false,
            ground_contact,
            dt,
            start_time,
            steps: 0,
            frac: 0.0,
            me_time: start_time,
            inputs,
        };
        rt.set_continuous_states(&x);
        rt.state.motors = rt.motor_command();
        // Starting on the ground (z0 = 0 with contact on) means starting grounded, at rest.
        if ground_contact && x[2] <= 0.0 {
            rt.touch_down();
        }
        Ok(rt)
    }

    /// Replaces the physical parameters (tunables), validated by the caller.
    pub fn set_params(&mut self, p: PlantParams) {
        self.plant.params = p;
        self.state.motors = self.motor_command();
    }

    /// Sets input `id` (0..3 motor speeds, 4..6 wind).
    pub fn set_input(&mut self, id: usize, v: f64) {
        if let Some(u) = self.inputs.get_mut(id) {
            *u = v;
        }
        self.state.motors = self.motor_command();
    }

    /// The motor commands clamped to [w_min, w_max].
    pub fn motor_command(&self) -> Vector4<f64> {
        let p = &self.plant.params;
        Vector4::from_fn(|i, _| self.inputs[i].clamp(p.w_min, p.w_max))
    }

    fn plant_input(&self) -> PlantInput {
        PlantInput {
            motor_command: self.motor_command(),
            wind: Vector3::new(self.inputs[4], self.inputs[5], self.inputs[6]),
            force: Vector3::zeros(),
            torque: Vector3::zeros(),
            grounded: self.grounded,
        }
    }

    /// Current CS time, s.
    pub fn cs_time(&self) -> f64 {
        self.start_time + self.steps as f64 * self.dt + self.frac
    }

    /// The 12 continuous states in table order.
    pub fn continuous_states(&self) -> [f64; 12] {
        let s = &self.state;
        [
            s.position.x,
            s.position.y,
            s.position.z,
            s.euler.x,
            s.euler.y,
            s.euler.z,
            s.velocity.x,
            s.velocity.y,
            s.velocity.z,
            s.euler_rates.x,
            s.euler_rates.y,
            s.euler_rates.z,
        ]
    }

    /// Sets the 12 continuous states.
    pub fn set_continuous_states(&mut self, x: &[f64; 12]) {
        self.state.position = Vector3::new(x[0], x[1], x[2]);
        self.state.euler = Vector3::new(x[3], x[4], x[5]);
        self.state.velocity = Vector3::new(x[6], x[7], x[8]);
        self.state.euler_rates = Vector3::new(x[9], x[10], x[11]);
    }

    /// Time derivatives of the 12 states with the inputs held.
    pub fn derivatives(&self) -> [f64; 12] {
        let mut s = self.state;
        s.motors = self.motor_command();
        let d = self.plant.derivatives(&s, &self.plant_input());
        [
            d.position.x,
            d.position.y,
            d.position.z,
            d.euler.x,
            d.euler.y,
            d.euler.z,
            d.velocity.x,
            d.velocity.y,
            d.velocity.z,
            d.euler_rates.x,
            d.euler_rates.y,
            d.euler_rates.z,
        ]
    }

    fn lift_off_thrust_margin(&self) -> f64 {
        let p = &self.plant.params;
        let w = self.motor_command();
        p.k * w.dot(&w) - p.m * p.g
    }

    /// The event indicator (see the module docs).
    pub fn event_indicator(&self) -> f64 {
        if !self.ground_contact {
            1.0
        } else if self.grounded {
            self.lift_off_thrust_margin()
        } else {
            self.state.position.z
        }
    }

    fn touch_down(&mut self) {
        let s = &mut self.state;
        s.position.z = 0.0;
        s.velocity = Vector3::zeros();
        s.euler.x = 0.0;
        s.euler.y = 0.0;
        s.euler_rates.x = 0.0;
        s.euler_rates.y = 0.0;
        self.grounded = true;
    }

    /// ME event iteration: applies touch-down or lift-off; returns (changed, message).
    pub fn handle_event(&mut self) -> Option<&'static str> {
        if !self.ground_contact {
            return None;
        }
        if self.grounded {
            if self.lift_off_thrust_margin() > 0.0 {
                self.grounded = false;
                return Some("lift-off");
            }
        } else if self.state.position.z < 0.0
            || (self.state.position.z <= 1e-9 && self.state.velocity.z <= 0.0)
        {
            self.touch_down();
            return Some("touch-down");
        }
        None
    }

    /// One internal RK4 step of length h with ground handling (SPEC §15).
    fn physics_step(&mut self, h: f64) -> Result<(), String> {
        if self.ground_contact && self.grounded && self.lift_off_thrust_margin() > 0.0 {
            self.grounded = false;
        }
        let input = self.plant_input();
        let next = self.plant.rk4_step(&self.state, &input, h);
        if !next.is_finite() {
            return Err("the plant state became non-finite".into());
        }
        self.state = next;
        if self.ground_contact && !self.grounded && self.state.position.z < 0.0 {
            self.touch_down();
        }
        Ok(())
    }

    /// Advances the CS time grid to `target` (importer time): whole steps of dt, and when the
    /// target is off the grid one shortened step; the next call realigns (SPEC §2).
    pub fn step_to(&mut self, target: f64) -> Result<(), Diverged> {
        let tau = target - self.start_time;
        let (n, rest) = grid_split(tau, self.dt);
        let fail = |rt: &Self, message: String| Diverged {
            last_good_time: rt.cs_time(),
            message,
        };
        if n == self.steps {
            // Inside the current cell.
            let h = rest - self.frac;
            if h > 0.0 {
                self.physics_step(h).map_err(|m| fail(self, m))?;
                self.frac = rest;
            }
            return Ok(());
        }
        if self.frac > 0.0 {
            let h = self.dt - self.frac;
            self.physics_step(h).map_err(|m| fail(self, m))?;
            self.steps += 1;
            self.frac = 0.0;
        }
        while self.steps < n {
            self.physics_step(self.dt).map_err(|m| fail(self, m))?;
            self.steps += 1;
        }
        if rest > 0.0 {
            self.physics_step(rest).map_err(|m| fail(self, m))?;
            self.frac = rest;
        }
        Ok(())
    }

    /// A model-computed quantity: 0..11 states, 12..23 derivatives.
    pub fn get_real(&self, id: u32) -> f64 {
        let id = id as usize;
        if id < 12 {
            self.continuous_states()[id]
        } else {
            self.derivatives()[(id - 12).min(11)]
        }
    }
}

/// Splits a time τ ≥ 0 into whole steps n and a remainder in [0, dt): points within 1e-9·dt
/// of a grid point are snapped onto it (communication points accumulated in floating point).
pub fn grid_split(tau: f64, dt: f64) -> (u64, f64) {
    let q = tau / dt;
    let r = q.round();
    if (q - r).abs() <= 1e-9 * r.max(1.0) {
        return (r.max(0.0) as u64, 0.0);
    }
    let n = q.floor().max(0.0);
    let rest = tau - n * dt;
    (n as u64, rest.max(0.0))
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

    #[test]
    fn grid_split_snaps_and_splits() {
        assert_eq!(grid_split(0.11000000000000001, 1e-3), (110, 0.0));
        let (n, r) = grid_split(0.0105, 1e-3);
        assert_eq!(n, 10);
        assert!((r - 0.0005).abs() < 1e-15);
        assert_eq!(grid_split(0.0, 1e-3), (0, 0.0));
    }

    #[test]
    fn hover_holds_position() {
        let t = default_table();
        let mut rt = QuadPlant::build(&t.start_values(), 0.0).unwrap();
        rt.step_to(1.0).unwrap();
        let x = rt.continuous_states();
        assert!((x[2] - 1.0).abs() < 1e-9, "z = {}", x[2]);
        assert_eq!(rt.steps, 1000);
    }

    #[test]
    fn off_grid_target_takes_a_short_step_then_realigns() {
        let t = default_table();
        let mut values = t.start_values();
        values[pos::INPUTS] = ScalarValue::Real(700.0);
        let mut a = QuadPlant::build(&values, 0.0).unwrap();
        let mut b = a.clone();
        a.step_to(0.0105).unwrap();
        assert_eq!((a.steps, a.frac > 0.0), (10, true));
        a.step_to(0.02).unwrap();
        assert_eq!((a.steps, a.frac), (20, 0.0));
        // b goes straight to 0.02 on the grid; the split path differs only in rounding.
        b.step_to(0.02).unwrap();
        for (x, y) in a.continuous_states().iter().zip(b.continuous_states()) {
            assert!((x - y).abs() < 1e-9);
        }
    }

    #[test]
    fn free_fall_lands_and_lifts_off() {
        let t = default_table();
        let mut values = t.start_values();
        values[pos::GROUND] = ScalarValue::Boolean(true);
        for i in 0..4 {
            values[pos::INPUTS + i] = ScalarValue::Real(100.0);
        }
        let mut rt = QuadPlant::build(&values, 0.0).unwrap();
        rt.step_to(2.0).unwrap();
        assert!(rt.grounded);
        assert_eq!(rt.continuous_states()[2], 0.0);
        for i in 0..4 {
            rt.set_input(i, 800.0);
        }
        rt.step_to(2.5).unwrap();
        assert!(!rt.grounded && rt.continuous_states()[2] > 0.0);
    }
}
