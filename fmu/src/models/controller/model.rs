//! The live QuadController: one vehicle's controller on the control-instant grid, the model
//! interface the FMI layer calls.
//!
//! Timing. The control instants are t_j = j·ctrl.period after the start (their clock is
//! (j·ratio)·sim.dt, the closed loop's, ratio = ctrl.period/sim.dt). fmi2DoStep from an
//! instant t_j makes its update from the inputs set at t_j; from the end of that step until
//! the step from the next instant, the outputs hold it (zero-order hold), so after
//! fmi2DoStep(t, h) they are the commands applied over [t, t + h]. Inputs set between
//! instants, or at an instant before its step, wait for that step; no output depends on an
//! input at the same communication point. Before the first step no update has been made and
//! every output is 0. A communication step must divide ctrl.period, so that every instant is
//! a communication point.

use nalgebra::{Vector3, Vector4};
use quadform_model::control::cascade::{
    Cascade, CascadeState, ControlOutput, Measurement, Setpoint,
};
use quadform_model::control::law::wrap;
use quadform_model::control::vehicle::{self, Guide, VehicleUpdate};
use quadform_model::disturbance::{Disturbances, PoseNoise};
use quadform_model::formation::Follow;
use quadform_model::link::{LinkConfig, LinkState};
use quadform_model::plant::PlantState;
use quadform_model::reference::{RefPoint, ReferenceConfig};
use quadform_model::Scenario;
use serde::{Deserialize, Serialize};

use super::variables::{out, GROUNDED_INPUT, INPUT_COUNT, LEADER_INPUT, REFERENCE_INPUT, VEHICLE};
use crate::models::formation::config::scenario_over;
use crate::runtime::{
    snapshot_as, Built, Diverged, FmuModel, Interface, ModelSnapshot, Parameters, Unsupported,
};
use crate::variables::{Access, ScalarValue, VarType, VariableTable};

/// The most control instants a restored controller may have passed: 2^40.
pub const MAX_RESTORED_INSTANTS: u64 = 1 << 40;

/// Relative tolerance within which a time counts as a control instant and a step as a
/// divisor of ctrl.period (communication points accumulated in floating point).
const GRID_TOLERANCE: f64 = 1e-9;

/// What an update at an instant left: the memory after it and what it measured, tracked and
/// commanded.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Held {
    pub measurement: Measurement,
    pub setpoint: Setpoint,
    pub output: ControlOutput,
}

impl From<VehicleUpdate> for Held {
    fn from(u: VehicleUpdate) -> Self {
        Self {
            measurement: u.measurement,
            setpoint: u.setpoint,
            output: u.output,
        }
    }
}

/// The controller's dynamic state: what an FMU state holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControllerState {
    /// Importer time reached, s.
    pub time: f64,
    /// The last control instant reached (its index j).
    pub instant: u64,
    /// Whether the FMU is at that instant (its update still to be made by the next step).
    pub at_instant: bool,
    /// The cascade's memory before the update at the current instant (at an instant) or
    /// after the last update (between instants).
    pub memory: CascadeState,
    /// The vehicle's sensor-noise streams.
    pub noise: Disturbances,
    /// The pose noise of the current instant's update (none without sensor noise).
    pub pose_noise: Option<PoseNoise>,
    /// Real inputs by number (the 12 states, an unused slot at `grounded`'s number, the
    /// leader's measured pose, the reference).
    pub inputs: [f64; INPUT_COUNT],
    pub grounded: bool,
    /// The last update made (the outputs; zero before the first step).
    pub held: Held,
    /// A follower of the leader's measurement: the link it receives the measurement through
    /// (the closed loop's, for a formation of `vehicle` vehicles; its own loss stream).
    pub link: Option<LinkState>,
}

/// The live controller of one instance.
pub struct QuadController {
    /// The cascade (its settings and scratch; the memory is in `state`).
    cascade: Cascade,
    state: ControllerState,
    /// 0-based vehicle index (0 = leader).
    vehicle: usize,
    offset: Vector3<f64>,
    follow: Follow,
    link: LinkConfig,
    reference: ReferenceConfig,
    period: f64,
    dt: f64,
    ratio: u64,
    start_time: f64,
}

impl QuadController {
    /// Builds the controller of the instance's scenario and vehicle (validating both).
    pub fn build(p: &Parameters) -> Result<Self, String> {
        let s = scenario_over(
            p.table,
            p.values,
            p.set_by_importer,
            p.base_config.unwrap_or(""),
            &[VEHICLE],
        )?;
        let vehicle = vehicle_of(p.table, p.values, &s)?;
        let link = (vehicle > 0 && s.formation.follow == Follow::Measured)
            .then(|| LinkState::new(&s.formation.link, s.ctrl.period, vehicle + 1, s.seed));
        let cascade = Cascade::new(&s.control_config(), &s.plant).map_err(|e| e.to_string())?;
        let mut inputs = [0.0; INPUT_COUNT];
        let mut grounded = true;
        for (v, var) in p.table.vars.iter().enumerate() {
            if let Access::Input(id) = var.access {
                match p.values[v] {
                    ScalarValue::Real(x) => inputs[id as usize] = x,
                    ScalarValue::Boolean(b) if id == GROUNDED_INPUT => grounded = b,
                    _ => {}
                }
            }
        }
        let mut noise = Disturbances::new(&s.disturbance, vehicle + 1, s.seed, s.sim.dt);
        let pose_noise = s
            .disturbance
            .has_sensor_noise()
            .then(|| noise.sample_pose(vehicle));
        Ok(Self {
            cascade,
            state: ControllerState {
                time: p.start_time,
                instant: 0,
                at_instant: true,
                memory: CascadeState::default(),
                noise,
                pose_noise,
                inputs,
                grounded,
                held: Held::default(),
                link,
            },
            vehicle,
            offset: s.formation.offsets()[vehicle],
            follow: s.formation.follow,
            link: s.formation.link.clone(),
            reference: s.reference.clone(),
            period: s.ctrl.period,
            dt: s.sim.dt,
            ratio: s.control_ratio(),
            start_time: p.start_time,
        })
    }

    /// The scenario time of instant j, s: (j·ratio)·sim.dt, the closed loop's clock.
    fn instant_time(&self, j: u64) -> f64 {
        (j * self.ratio) as f64 * self.dt
    }

    /// The update at the current instant from the memory before it and the inputs as set.
    fn compute(&mut self) -> (CascadeState, VehicleUpdate) {
        let st = &self.state;
        let u = &st.inputs;
        let plant = PlantState {
            position: Vector3::new(u[0], u[1], u[2]),
            euler: Vector3::new(u[3], u[4], u[5]),
            velocity: Vector3::new(u[6], u[7], u[8]),
            euler_rates: Vector3::new(u[9], u[10], u[11]),
            motors: Vector4::zeros(),
        };
        let r0 = REFERENCE_INPUT as usize;
        let external = RefPoint {
            position: Vector3::new(u[r0], u[r0 + 1], u[r0 + 2]),
            yaw: u[r0 + 3],
        };
        let r = self.reference.at(self.instant_time(st.instant), &external);
        let leader = match &st.link {
            Some(link) => link.peek(&self.leader_input(), self.vehicle),
            None => self.leader_input(),
        };
        let guide = match (self.vehicle, self.follow) {
            (0, _) => Guide::Reference(&r),
            (_, Follow::Measured) => Guide::LeaderMeasurement(&leader),
            (_, Follow::Reference) => Guide::ReferenceSlot(&r, r.yaw.sin_cos()),
        };
        let mut memory = st.memory.clone();
        let up = vehicle::update(
            &mut self.cascade,
            &mut memory,
            &plant,
            st.grounded,
            st.pose_noise.as_ref(),
            &guide,
            &self.offset,
        );
        (memory, up)
    }

    /// The leader's measured pose as the inputs give it (position m, yaw rad).
    fn leader_input(&self) -> Measurement {
        let (u, l0) = (&self.state.inputs, LEADER_INPUT as usize);
        Measurement {
            position: Vector3::new(u[l0], u[l0 + 1], u[l0 + 2]),
            euler: Vector3::new(0.0, 0.0, u[l0 + 3]),
        }
    }

    /// The index of the control instant at importer time `t` and whether `t` is on it (within
    /// the grid tolerance); otherwise the last instant before `t`.
    fn locate(&self, t: f64) -> (u64, bool) {
        let q = (t - self.start_time) / self.period;
        let r = q.round();
        if (q - r).abs() <= GRID_TOLERANCE * r.abs().max(1.0) {
            (r.max(0.0) as u64, true)
        } else {
            (q.floor().max(0.0) as u64, false)
        }
    }

    /// Checks a controller restored from an FMU state against `self` (built from the same
    /// parameters): finite time, inputs and memory, a time that is where `instant` says, the
    /// noise streams of this scenario. The error names the field.
    fn check_restored(&self, saved: &ControllerState) -> Result<(), String> {
        let corrupt = |what: String| Err(format!("corrupt controller state: {what}"));
        if !saved.time.is_finite() || saved.time < self.start_time {
            return corrupt(format!(
                "time = {}: must be finite and >= the start time {}",
                saved.time, self.start_time
            ));
        }
        if saved.instant > MAX_RESTORED_INSTANTS {
            return corrupt(format!(
                "instant = {}: at most {MAX_RESTORED_INSTANTS}",
                saved.instant
            ));
        }
        if self.locate(saved.time) != (saved.instant, saved.at_instant) {
            return corrupt(format!(
                "instant = {}, at_instant = {}: not where time = {} s lies on the ctrl.period grid",
                saved.instant, saved.at_instant, saved.time
            ));
        }
        if let Some(i) = saved.inputs.iter().position(|u| !u.is_finite()) {
            return corrupt(format!("inputs[{i}] = {}: must be finite", saved.inputs[i]));
        }
        quadform_model::sim::check_control(&saved.memory)
            .and_then(|()| {
                quadform_model::sim::check_control(&CascadeState {
                    output: saved.held.output,
                    ..CascadeState::default()
                })
            })
            .map_err(|e| format!("corrupt controller state: {e}"))?;
        saved
            .noise
            .check_restored(&self.state.noise)
            .map_err(|e| format!("corrupt controller state: noise: {e}"))?;
        let h = &saved.held;
        let finite = h
            .measurement
            .position
            .iter()
            .chain(h.measurement.euler.iter())
            .chain(h.setpoint.position.iter())
            .all(|v| v.is_finite())
            && h.setpoint.yaw.is_finite();
        if !finite {
            return corrupt("held: the measurement and setpoint must be finite".into());
        }
        match (&saved.link, &self.state.link) {
            (None, None) => {}
            (Some(l), Some(_)) => l
                .check(&self.link, self.period, self.vehicle + 1)
                .map_err(|e| format!("corrupt controller state: {e}"))?,
            _ => return corrupt("link: not this controller's".into()),
        }
        if let Some(n) = &saved.pose_noise {
            if !n
                .position
                .iter()
                .chain(n.euler.iter())
                .all(|v| v.is_finite())
            {
                return corrupt("pose_noise: must be finite".into());
            }
        }
        Ok(())
    }
}

/// The 0-based vehicle the `vehicle` parameter names, checked against the formation.
fn vehicle_of(
    table: &VariableTable,
    values: &[ScalarValue],
    s: &Scenario,
) -> Result<usize, String> {
    let n = s.formation.count();
    let v = table
        .position(VEHICLE)
        .and_then(|i| match values[i] {
            ScalarValue::Integer(v) => Some(v),
            _ => None,
        })
        .unwrap_or(1);
    if !(1..=n as i64).contains(&(v as i64)) {
        return Err(format!(
            "{VEHICLE} = {v}: must be in [1, {n}] (1 is the leader; formation.vehicles = {n})"
        ));
    }
    Ok(v as usize - 1)
}

/// The registry's constructor.
pub fn build(p: &Parameters) -> Built {
    Ok(Box::new(QuadController::build(p)?))
}

/// The registry's restore: built from the saved parameters, then the checked state.
pub fn restore(p: &Parameters, snapshot: &dyn ModelSnapshot) -> Built {
    let mut c = QuadController::build(p)?;
    c.restore(snapshot)?;
    Ok(Box::new(c))
}

impl FmuModel for QuadController {
    fn time(&self, _: Interface) -> f64 {
        self.state.time
    }

    fn check_step(&self, h: f64) -> Result<(), String> {
        let m = self.period / h;
        let whole = m.round();
        if whole < 1.0 || (m - whole).abs() > GRID_TOLERANCE * whole {
            return Err(format!(
                "must divide ctrl.period = {} s (ctrl.period/n for a whole n >= 1): the controller updates at every multiple of ctrl.period, and each must be a communication point",
                self.period
            ));
        }
        let next = self.start_time + (self.state.instant + 1) as f64 * self.period;
        let target = self.state.time + h;
        if target > next + GRID_TOLERANCE * next.abs().max(1.0) {
            return Err(format!(
                "the step from t = {} to {target} s passes the control instant t = {next} s (each instant must be a communication point)",
                self.state.time
            ));
        }
        Ok(())
    }

    fn step_to(&mut self, target: f64) -> Result<(), Diverged> {
        if self.state.at_instant {
            let (memory, up) = self.compute();
            if !up.output.motors.iter().all(|w| w.is_finite()) {
                return Err(Diverged {
                    last_good_time: self.state.time,
                    message: "the motor commands of the update became non-finite".into(),
                });
            }
            self.state.memory = memory;
            self.state.held = Held::from(up);
            self.state.at_instant = false;
            let leader = self.leader_input();
            if let Some(link) = &mut self.state.link {
                link.update(leader);
            }
        }
        self.state.time = target;
        let (j, on) = self.locate(target);
        if on && j > self.state.instant {
            self.state.instant = j;
            self.state.at_instant = true;
            self.state.pose_noise = self
                .state
                .pose_noise
                .map(|_| self.state.noise.sample_pose(self.vehicle));
        }
        Ok(())
    }

    fn get_real(&self, id: u32) -> f64 {
        let o = &self.state.held;
        let k = id as usize;
        match id {
            _ if id < out::MEASURED => o.output.motors[k],
            _ if id < out::SETPOINT => {
                let c = k - out::MEASURED as usize;
                if c < 3 {
                    o.measurement.position[c]
                } else {
                    o.measurement.euler[c - 3]
                }
            }
            _ if id < out::ERROR => {
                let c = k - out::SETPOINT as usize;
                if c < 3 {
                    o.setpoint.position[c]
                } else {
                    o.setpoint.yaw
                }
            }
            _ if id < out::GAINS => {
                let m = &o.measurement;
                match k - out::ERROR as usize {
                    c @ 0..=2 => o.setpoint.position[c] - m.position[c],
                    3 => o.output.roll_d - m.euler.x,
                    4 => o.output.pitch_d - m.euler.y,
                    _ => wrap(o.setpoint.yaw - m.euler.z),
                }
            }
            _ if id < out::COUNT => {
                let g = k - out::GAINS as usize;
                o.output.gains[g / 3][g % 3]
            }
            _ => f64::NAN,
        }
    }

    fn set_real_input(&mut self, id: u32, value: f64) -> Result<(), Unsupported> {
        if let Some(u) = self.state.inputs.get_mut(id as usize) {
            *u = value;
        }
        Ok(())
    }

    fn set_boolean_input(&mut self, id: u32, value: bool) -> Result<(), Unsupported> {
        if id != GROUNDED_INPUT {
            return Err(Unsupported::Input(VarType::Boolean));
        }
        self.state.grounded = value;
        Ok(())
    }

    fn snapshot(&self) -> Box<dyn ModelSnapshot> {
        Box::new(self.state.clone())
    }

    fn restore(&mut self, snapshot: &dyn ModelSnapshot) -> Result<(), String> {
        let saved = snapshot_as::<ControllerState>(snapshot)?;
        self.check_restored(saved)?;
        self.state = saved.clone();
        Ok(())
    }
}
