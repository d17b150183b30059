//! The live QuadPlant (design §10.3): rigid-body state, the CS time grid, ground contact, and
//! the model interface the FMI layer calls.

use nalgebra::{Vector3, Vector4};
use quadform_model::disturbance::Disturbances;
use quadform_model::plant::{Plant, PlantInput, PlantState};
use quadform_model::PlantParams;
use serde::{Deserialize, Serialize};

use super::variables::{input_position, params_from, pos, INPUT_COUNT, STATES};
use crate::runtime::{
    snapshot_as, Built, DerivativeRefused, Diverged, FmuModel, Interface, Known, ModelSnapshot,
    Parameters, Unsupported,
};
use crate::variables::ScalarValue;

/// The shortest internal step, s: with `fmu.max_step` it bounds the work of one fmi2DoStep
/// (design §10.1); the formation's sim.dt has the same floor.
pub const MIN_DT: f64 = 1e-5;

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
    /// Inputs ω1..ω4 (rad/s, as given), wind (m/s), force (N, world) and torque (N·m, body).
    pub inputs: [f64; INPUT_COUNT],
    /// The internal force and torque noise (CS only) and the 0-based vehicle whose streams it
    /// draws, when `disturbance.kind` has noise.
    pub noise: Option<(usize, Disturbances)>,
}

impl QuadPlant {
    /// Builds the plant from the value vector (validating every parameter).
    pub fn build(values: &[ScalarValue], start_time: f64) -> Result<Self, String> {
        let params = params_from(values)?;
        let ground_contact = values[pos::GROUND].as_bool().unwrap_or(false);
        let dt = values[pos::DT].as_real().unwrap_or(f64::NAN);
        if !(MIN_DT..=1.0).contains(&dt) {
            return Err(format!(
                "sim.dt = {dt}: must be in [{MIN_DT:e}, 1] s (the work of a step is its length over sim.dt)"
            ));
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
        let mut inputs = [0.0; INPUT_COUNT];
        for (i, u) in inputs.iter_mut().enumerate() {
            *u = values[input_position(i)].as_real().unwrap_or(0.0);
        }
        let noise = super::noise::from_values(values, dt)?;
        let mut rt = Self {
            noise,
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
        rt.set_states(&x);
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

    /// Sets input `id` (0..3 motor speeds, 4..6 wind, 7..9 force, 10..12 torque).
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
            force: Vector3::new(self.inputs[7], self.inputs[8], self.inputs[9]),
            torque: Vector3::new(self.inputs[10], self.inputs[11], self.inputs[12]),
            grounded: self.grounded,
        }
    }

    /// Time of grid point k after the start, k·dt (s): a whole step is the difference of two
    /// of them, exactly as the closed loop steps (design §2), so a composed formation
    /// reproduces it.
    fn grid_time(&self, k: u64) -> f64 {
        k as f64 * self.dt
    }

    /// Current CS time, s.
    pub fn cs_time(&self) -> f64 {
        self.start_time + self.steps as f64 * self.dt + self.frac
    }

    /// Continuous state `i` in table order: position, Euler angles, velocity, Euler rates.
    pub fn state(&self, i: usize) -> f64 {
        let s = &self.state;
        match i {
            0 => s.position.x,
            1 => s.position.y,
            2 => s.position.z,
            3 => s.euler.x,
            4 => s.euler.y,
            5 => s.euler.z,
            6 => s.velocity.x,
            7 => s.velocity.y,
            8 => s.velocity.z,
            9 => s.euler_rates.x,
            10 => s.euler_rates.y,
            _ => s.euler_rates.z,
        }
    }

    /// The 12 continuous states in table order.
    pub fn states(&self) -> [f64; 12] {
        std::array::from_fn(|i| self.state(i))
    }

    /// Sets the 12 continuous states.
    pub fn set_states(&mut self, x: &[f64; 12]) {
        self.state.position = Vector3::new(x[0], x[1], x[2]);
        self.state.euler = Vector3::new(x[3], x[4], x[5]);
        self.state.velocity = Vector3::new(x[6], x[7], x[8]);
        self.state.euler_rates = Vector3::new(x[9], x[10], x[11]);
    }

    /// Time derivatives of the 12 states with the inputs held.
    pub fn state_derivatives(&self) -> [f64; 12] {
        let mut s = self.state;
        s.motors = self.motor_command();
        table_order(&self.plant.derivatives(&s, &self.plant_input()))
    }

    /// The directional derivative of the states and their derivatives (ids 0..23) along
    /// `seed` (see [`FmuModel::directional_derivative`]), exact: [`Plant::derivatives_tangent`]
    /// at the current state and inputs. A state's change is its own seed (an identity); a
    /// motor input moves its motor speed where it lies in [w_min, w_max] and nothing where
    /// the clamp holds it (the one-sided derivative at a limit is taken from inside).
    pub fn directional_derivative(
        &self,
        seed: &mut dyn Iterator<Item = (Known, f64)>,
        unknowns: &mut dyn Iterator<Item = (u32, &mut f64)>,
    ) -> Result<(), DerivativeRefused> {
        let p = &self.plant.params;
        let mut ds = PlantState::default();
        let mut du = PlantInput::default();
        for (known, dv) in seed {
            match known {
                Known::State(i) if i < 12 => *state_mut(&mut ds, i as usize) += dv,
                Known::Input(k @ 0..=3) => {
                    let k = k as usize;
                    if (p.w_min..=p.w_max).contains(&self.inputs[k]) {
                        ds.motors[k] += dv;
                        du.motor_command[k] += dv;
                    }
                }
                Known::Input(k @ 4..=6) => du.wind[k as usize - 4] += dv,
                Known::Input(k @ 7..=9) => du.force[k as usize - 7] += dv,
                Known::Input(k @ 10..=12) => du.torque[k as usize - 10] += dv,
                other => return Err(DerivativeRefused::Known(other)),
            }
        }
        let mut s = self.state;
        s.motors = self.motor_command();
        let states = table_order(&ds);
        let derivatives = table_order(&self.plant.derivatives_tangent(
            &s,
            &self.plant_input(),
            &ds,
            &du,
        ));
        for (id, out) in unknowns {
            *out = match id {
                0..=11 => states[id as usize],
                12..=23 => derivatives[id as usize - 12],
                _ => return Err(DerivativeRefused::Unknown(id)),
            };
        }
        Ok(())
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

    /// ME event iteration: applies touch-down or lift-off and names it, `None` when nothing
    /// changed.
    pub fn ground_event(&mut self) -> Option<&'static str> {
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

    /// One internal RK4 step of length h with ground handling (design §15).
    fn physics_step(&mut self, h: f64) -> Result<(), String> {
        if self.ground_contact && self.grounded && self.lift_off_thrust_margin() > 0.0 {
            self.grounded = false;
        }
        let mut input = self.plant_input();
        if let Some((v, noise)) = &mut self.noise {
            // As the closed loop: the processes move to the step starting now (k·dt + the
            // time past the grid point), then hold over it.
            noise.advance(self.steps as f64 * self.dt + self.frac, 0.0, h);
            input.force += noise.force(*v);
            input.torque += noise.torque(*v);
        }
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
}

/// The registry's constructor: the plant from the parameter values.
pub fn build(p: &Parameters) -> Built {
    Ok(Box::new(QuadPlant::build(p.values, p.start_time)?))
}

/// The registry's restore: the saved plant, once checked against the plant its saved
/// parameters build.
pub fn restore(p: &Parameters, snapshot: &dyn ModelSnapshot) -> Built {
    let saved = snapshot_as::<QuadPlant>(snapshot)?;
    let fresh = QuadPlant::build(p.values, p.start_time)?;
    saved.check_restored(&fresh)?;
    Ok(Box::new(saved.clone()))
}

/// The most internal steps a restored plant may have taken: 2^40 (35 years of simulated time
/// at the default 1 ms), well below where steps·dt stops telling grid points apart.
pub const MAX_RESTORED_STEPS: u64 = 1 << 40;

impl QuadPlant {
    /// Checks a plant restored from an FMU state (design §10.4) against `fresh`, the plant
    /// the instance's parameters build: the same parameters, equations, contact switch,
    /// internal step and start; a finite state and inputs; a time on the grid (`frac` within
    /// one step); grounded only with ground contact on. The error names the field.
    pub fn check_restored(&self, fresh: &QuadPlant) -> Result<(), String> {
        let corrupt = |what: String| Err(format!("corrupt plant state: {what}"));
        if self.plant != fresh.plant {
            return corrupt("plant: its parameters are not the instance's plant.* values".into());
        }
        for (name, ok) in [
            (
                "ground_contact",
                self.ground_contact == fresh.ground_contact,
            ),
            ("dt", self.dt == fresh.dt),
            ("start_time", self.start_time == fresh.start_time),
        ] {
            if !ok {
                return corrupt(format!("{name} is not the instance's"));
            }
        }
        if !self.state.is_finite() {
            return corrupt("state: not finite (a diverged plant is not restorable)".into());
        }
        if let Some(i) = self.inputs.iter().position(|u| !u.is_finite()) {
            return corrupt(format!("inputs[{i}] = {}: must be finite", self.inputs[i]));
        }
        if self.steps > MAX_RESTORED_STEPS {
            return corrupt(format!(
                "steps = {}: at most {MAX_RESTORED_STEPS}",
                self.steps
            ));
        }
        if !(self.frac.is_finite() && self.frac >= 0.0 && self.frac < self.dt) {
            return corrupt(format!(
                "frac = {}: must be in [0, {}) s (sim.dt)",
                self.frac, self.dt
            ));
        }
        if !self.me_time.is_finite() {
            return corrupt(format!("me_time = {}: must be finite", self.me_time));
        }
        if self.grounded && !self.ground_contact {
            return corrupt("grounded with ground contact off".into());
        }
        match (&self.noise, &fresh.noise) {
            (None, None) => {}
            (Some((v, n)), Some((fv, fresh))) if v == fv => n
                .check_restored(fresh)
                .map_err(|e| format!("corrupt plant state: noise: {e}"))?,
            _ => return corrupt("noise: not the instance's force and torque noise".into()),
        }
        Ok(())
    }
}

impl FmuModel for QuadPlant {
    fn time(&self, interface: Interface) -> f64 {
        match interface {
            Interface::CoSimulation => self.cs_time(),
            Interface::ModelExchange => self.me_time,
        }
    }

    /// Advances the CS time grid to `target` (importer time): whole steps of dt, and when the
    /// target is off the grid one shortened step; the next call realigns (design §2).
    fn step_to(&mut self, target: f64) -> Result<(), Diverged> {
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
            let h = self.grid_time(self.steps + 1) - (self.grid_time(self.steps) + self.frac);
            self.physics_step(h).map_err(|m| fail(self, m))?;
            self.steps += 1;
            self.frac = 0.0;
        }
        while self.steps < n {
            let h = self.grid_time(self.steps + 1) - self.grid_time(self.steps);
            self.physics_step(h).map_err(|m| fail(self, m))?;
            self.steps += 1;
        }
        if rest > 0.0 {
            self.physics_step(rest).map_err(|m| fail(self, m))?;
            self.frac = rest;
        }
        Ok(())
    }

    /// 0..11 the states, 12..23 their derivatives.
    fn get_real(&self, id: u32) -> f64 {
        let id = id as usize;
        if id < 12 {
            self.state(id)
        } else {
            self.state_derivatives()[(id - 12).min(11)]
        }
    }

    fn set_real_input(&mut self, id: u32, value: f64) -> Result<(), Unsupported> {
        self.set_input(id as usize, value);
        Ok(())
    }

    /// `grounded` ([`super::variables::GROUNDED_ID`]).
    fn get_boolean(&self, id: u32) -> Result<bool, Unsupported> {
        match id {
            super::variables::GROUNDED_ID => Ok(self.grounded),
            _ => Err(Unsupported::Output(crate::variables::VarType::Boolean)),
        }
    }

    fn set_tunables(&mut self, values: &[ScalarValue]) -> Result<(), String> {
        self.set_params(params_from(values)?);
        Ok(())
    }

    fn snapshot(&self) -> Box<dyn ModelSnapshot> {
        Box::new(self.clone())
    }

    fn restore(&mut self, snapshot: &dyn ModelSnapshot) -> Result<(), String> {
        let saved = snapshot_as::<QuadPlant>(snapshot)?;
        saved.check_restored(self)?;
        *self = saved.clone();
        Ok(())
    }

    fn set_time(&mut self, time: f64) -> Result<(), Unsupported> {
        self.me_time = time;
        Ok(())
    }

    fn continuous_states(&self, x: &mut [f64]) -> Result<(), Unsupported> {
        x.copy_from_slice(&self.states());
        Ok(())
    }

    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), Unsupported> {
        let mut a = [0.0; 12];
        a.copy_from_slice(x);
        self.set_states(&a);
        Ok(())
    }

    fn derivatives(&self, dx: &mut [f64]) -> Result<(), Unsupported> {
        dx.copy_from_slice(&self.state_derivatives());
        Ok(())
    }

    fn event_indicators(&self, z: &mut [f64]) -> Result<(), Unsupported> {
        z[0] = self.event_indicator();
        Ok(())
    }

    fn handle_event(&mut self) -> Result<Option<&'static str>, Unsupported> {
        Ok(self.ground_event())
    }

    fn directional_derivative(
        &self,
        seed: &mut dyn Iterator<Item = (Known, f64)>,
        unknowns: &mut dyn Iterator<Item = (u32, &mut f64)>,
    ) -> Result<(), DerivativeRefused> {
        QuadPlant::directional_derivative(self, seed, unknowns)
    }
}

/// The 12 states of `d` (or their derivatives, or tangents) in table order: position, Euler
/// angles, velocity, Euler rates.
fn table_order(d: &PlantState) -> [f64; 12] {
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

/// State `i` (table order, 0..11) of `s`.
fn state_mut(s: &mut PlantState, i: usize) -> &mut f64 {
    match i {
        0..=2 => &mut s.position[i],
        3..=5 => &mut s.euler[i - 3],
        6..=8 => &mut s.velocity[i - 6],
        _ => &mut s.euler_rates[i - 9],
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
    use crate::models::plant::variables::default_table;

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
        let x = rt.states();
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
        for (x, y) in a.states().iter().zip(b.states()) {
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
        assert_eq!(rt.states()[2], 0.0);
        for i in 0..4 {
            rt.set_input(i, 800.0);
        }
        rt.step_to(2.5).unwrap();
        assert!(!rt.grounded && rt.states()[2] > 0.0);
    }
}
