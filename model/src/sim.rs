//! The closed-loop formation simulation (design §2 time grid, §15 order of operations).
//!
//! Time is `k·dt` from an integer step counter plus, after an off-grid `step_to`, the length
//! of one shortened step. Control updates happen at grid steps with `k ≡ 0 (mod period/dt)`,
//! as soon as the state there is known; outputs at `t` hold the state at `t` and the
//! controller outputs of the update at `t`.

use nalgebra::{Vector3, Vector4};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::control::cascade::{Cascade, CascadeState, Setpoint};
use crate::control::vehicle::{self, Guide};
use crate::disturbance::Disturbances;
use crate::error::ConfigError;
use crate::formation::{slot_sc, Follow};
use crate::link::LinkState;
use crate::metrics::{Metrics, MetricsRecorder, Sample};
use crate::plant::{Plant, PlantInput, PlantState};
use crate::reference::RefPoint;
use crate::scenario::Scenario;
use crate::signals::{SignalId, SignalTable, VehicleQuantity};

/// Why a simulation stopped early.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimError {
    /// A state became non-finite or a vehicle left the plausible envelope.
    #[error("simulation diverged at t = {time} s: vehicle {vehicle} {what}")]
    Diverged {
        time: f64,
        vehicle: usize,
        what: String,
    },
    /// `step_to` was asked to go backwards.
    #[error("cannot step back from t = {now} s to t = {target} s")]
    Backwards { now: f64, target: f64 },
}

/// Distance from the origin beyond which a vehicle counts as lost, m.
const LOST_DISTANCE: f64 = 1.0e4;

/// The largest step counter a restored snapshot may have: 2^40 steps (35 years of simulated
/// time at the default 1 ms), well below where k·dt stops telling grid points apart.
pub const MAX_RESTORED_STEPS: u64 = 1 << 40;

/// One vehicle's dynamic state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VehicleState {
    pub plant: PlantState,
    pub grounded: bool,
    pub control: CascadeState,
    /// What its controller tracked at the last update.
    pub setpoint: Setpoint,
    /// Its formation target r_i at the last sample.
    pub target: RefPoint,
}

/// Everything that changes while the simulation runs: a complete snapshot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    /// Grid steps taken.
    pub k: u64,
    /// Time past grid step k after an off-grid step, s (0 on the grid).
    pub t_off: f64,
    pub vehicles: Vec<VehicleState>,
    pub disturbances: Disturbances,
    pub recorder: MetricsRecorder,
    /// Leader reference when `reference.kind = "external"`.
    pub external: RefPoint,
    /// Extra wind added to every vehicle (FMU input), m/s.
    pub extra_wind: Vector3<f64>,
    /// QP allocations that fell back to the clipped inverse.
    pub qp_fallbacks: u64,
    /// The leader–follower link: the leader's recent measurements and what each follower
    /// holds.
    pub link: LinkState,
}

/// A runnable closed loop built from a validated [`Scenario`].
pub struct Simulation {
    scenario: Scenario,
    plant: Plant,
    cascades: Vec<Cascade>,
    offsets: Vec<Vector3<f64>>,
    dt: f64,
    ratio: u64,
    state: Snapshot,
    /// The state at t = 0 before the first control update, kept so that inputs set at
    /// t = 0 (an FMU's external reference) can still take part in that update.
    initial: Snapshot,
    signals: SignalTable,
    // Scratch for the recorder (no allocation per step).
    positions: Vec<Vector3<f64>>,
    targets: Vec<Vector3<f64>>,
    setpoints: Vec<Vector3<f64>>,
    motors: Vec<Vector4<f64>>,
    /// The last reference yaw's bits and its (sin, cos): a step or waypoint reference holds its
    /// yaw, so the sample at every physics step reuses one `sin_cos`.
    ref_yaw_sc: (u64, (f64, f64)),
}

impl Simulation {
    /// Validates the scenario and builds the formation at t = 0 (first control update done).
    pub fn new(scenario: &Scenario) -> Result<Self, ConfigError> {
        scenario.validate()?;
        let s = scenario.clone();
        let plant = Plant::new(s.plant.clone());
        let offsets = s.formation.offsets();
        let n = offsets.len();
        let cfg = s.control_config();
        let cascades = (0..n)
            .map(|_| Cascade::new(&cfg, &s.plant))
            .collect::<Result<Vec<_>, _>>()?;
        let dt = s.sim.dt;
        let idle = Vector4::repeat(s.plant.w_min);
        let vehicles = offsets
            .iter()
            .map(|o| VehicleState {
                plant: PlantState::at_rest(Vector3::new(o.x, o.y, 0.0), 0.0, idle),
                grounded: true,
                control: CascadeState::default(),
                setpoint: Setpoint::default(),
                target: RefPoint::default(),
            })
            .collect();
        let recorder = MetricsRecorder::new(
            n,
            &offsets,
            &s.reference.segments(s.duration),
            s.duration,
            s.plant.w_min,
            s.plant.w_max,
        )
        .with_near_miss_distance(s.formation.near_miss_distance);
        let state = Snapshot {
            k: 0,
            t_off: 0.0,
            vehicles,
            disturbances: Disturbances::new(&s.disturbance, n, s.seed, dt),
            recorder,
            external: RefPoint::default(),
            extra_wind: Vector3::zeros(),
            qp_fallbacks: 0,
            link: LinkState::new(&s.formation.link, s.ctrl.period, n, s.seed),
        };
        let mut sim = Simulation {
            initial: state.clone(),
            signals: SignalTable::new(n),
            ratio: s.control_ratio(),
            plant,
            cascades,
            offsets,
            dt,
            state,
            positions: vec![Vector3::zeros(); n],
            targets: vec![Vector3::zeros(); n],
            setpoints: vec![Vector3::zeros(); n],
            motors: vec![Vector4::zeros(); n],
            ref_yaw_sc: (f64::NAN.to_bits(), (f64::NAN, f64::NAN)),
            scenario: s,
        };
        sim.control_update();
        sim.record();
        Ok(sim)
    }

    /// The scenario this simulation runs.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// Number of vehicles.
    pub fn vehicles(&self) -> usize {
        self.offsets.len()
    }

    /// Current time, s.
    pub fn time(&self) -> f64 {
        self.state.k as f64 * self.dt + self.state.t_off
    }

    /// The physics step, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// One vehicle's state.
    pub fn vehicle(&self, i: usize) -> &VehicleState {
        &self.state.vehicles[i]
    }

    /// Sets the leader reference used when `reference.kind = "external"` (m, rad). At t = 0,
    /// before any step, the t = 0 control update is redone with it (design §15: the update at
    /// t happens once the inputs at t are known).
    pub fn set_external_reference(&mut self, position: Vector3<f64>, yaw: f64) {
        let point = RefPoint { position, yaw };
        if self.state.external == point {
            return;
        }
        self.state.external = point;
        self.redo_initial_update();
    }

    /// Sets an extra wind velocity added at every vehicle, m/s (world frame).
    pub fn set_extra_wind(&mut self, wind: Vector3<f64>) {
        self.state.extra_wind = wind;
    }

    /// At t = 0 before any step, recomputes the first control update from the initial state
    /// with the inputs now set.
    fn redo_initial_update(&mut self) {
        if self.state.k == 0 && self.state.t_off == 0.0 {
            let (external, wind) = (self.state.external, self.state.extra_wind);
            self.state = self.initial.clone();
            self.state.external = external;
            self.state.extra_wind = wind;
            self.control_update();
            self.record();
        }
    }

    /// Advances to time `t` (design §2): whole steps on the grid, then one shortened step when
    /// `t` is off the grid; the next call realigns. Times within 1e-6·dt of a grid point
    /// count as on it.
    pub fn step_to(&mut self, t: f64) -> Result<(), SimError> {
        let tol = 1e-6 * self.dt;
        let now = self.time();
        if t < now - tol {
            return Err(SimError::Backwards { now, target: t });
        }
        loop {
            let now = self.time();
            if now >= t - tol {
                return Ok(());
            }
            let next_grid = (self.state.k + 1) as f64 * self.dt;
            if next_grid <= t + tol {
                self.physics_step(next_grid - now)?;
                self.state.k += 1;
                self.state.t_off = 0.0;
                if self.state.k.is_multiple_of(self.ratio) {
                    self.control_update();
                }
            } else {
                self.physics_step(t - now)?;
                self.state.t_off += t - now;
            }
            self.record();
        }
    }

    /// Runs to `scenario.duration` and returns the metrics.
    pub fn run(&mut self) -> Result<Metrics, SimError> {
        self.step_to(self.scenario.duration)?;
        Ok(self.metrics())
    }

    /// Metrics of the run so far.
    pub fn metrics(&self) -> Metrics {
        self.state.recorder.finish()
    }

    /// Running formation MSE per axis (the `mse.*` signals).
    pub fn running_mse(&self) -> Vector3<f64> {
        self.state.recorder.running_mse()
    }

    /// A complete copy of the dynamic state.
    pub fn snapshot(&self) -> Snapshot {
        self.state.clone()
    }

    /// Restores a snapshot taken from a simulation of the same scenario, once
    /// [`Simulation::check_snapshot`] has found it to be one.
    pub fn restore(&mut self, snap: &Snapshot) -> Result<(), ConfigError> {
        self.check_snapshot(snap)?;
        self.state = snap.clone();
        Ok(())
    }

    /// Checks that `snap` is a state this simulation could have reached (design §10.4): a
    /// snapshot read from an FMU state may be corrupt or crafted, and a length or index that
    /// does not fit the scenario would end in a panic, a NaN would spread through every
    /// output. Checked: the vehicle count and every length against the scenario, the time (on
    /// the grid: `t_off` within one step, `k` at most [`MAX_RESTORED_STEPS`]), every number
    /// the state keeps finite (a state saved after a diverged step is not restorable), the
    /// disturbance processes and the metrics recorder against fresh ones of the scenario, and
    /// the recorder's last sample at the snapshot's time. The error names the field.
    pub fn check_snapshot(&self, snap: &Snapshot) -> Result<(), ConfigError> {
        let n = self.vehicles();
        if snap.vehicles.len() != n {
            return Err(ConfigError::new(
                "snapshot.vehicles",
                snap.vehicles.len(),
                format!("must be {n} (the formation's size)"),
            ));
        }
        if snap.k > MAX_RESTORED_STEPS {
            return Err(ConfigError::new(
                "snapshot.k",
                snap.k,
                format!("must be at most {MAX_RESTORED_STEPS} steps"),
            ));
        }
        if !(snap.t_off.is_finite() && snap.t_off >= 0.0 && snap.t_off < self.dt) {
            return Err(ConfigError::new(
                "snapshot.t_off",
                snap.t_off,
                format!(
                    "must be in [0, {}) s: the time past the last grid step (sim.dt)",
                    self.dt
                ),
            ));
        }
        for (i, v) in snap.vehicles.iter().enumerate() {
            check_vehicle(v).map_err(|e| e.within(&format!("snapshot.vehicles[{i}]")))?;
        }
        check::finite_all("snapshot.external.position", &snap.external.position)?;
        check::finite("snapshot.external.yaw", snap.external.yaw)?;
        check::finite_all("snapshot.extra_wind", &snap.extra_wind)?;
        snap.disturbances
            .check_restored(&self.initial.disturbances)
            .map_err(|e| e.within("snapshot.disturbances"))?;
        let t = snap.k as f64 * self.dt + snap.t_off;
        snap.recorder
            .check_restored(&self.initial.recorder, t)
            .map_err(|e| e.within("snapshot.recorder"))?;
        let s = &self.scenario;
        snap.link.check(&s.formation.link, s.ctrl.period, n)?;
        Ok(())
    }

    /// The signal table (names of design §1).
    pub fn signals(&self) -> &SignalTable {
        &self.signals
    }

    /// All signal names in order.
    pub fn signal_names(&self) -> Vec<String> {
        self.signals.names().to_vec()
    }

    /// Looks a signal up by name.
    pub fn signal_id(&self, name: &str) -> Option<SignalId> {
        self.signals.id(name)
    }

    /// The current value of a signal (design §16.1) in SI units: m, rad, m/s, rad/s for states,
    /// rad/s for motors, 1/s², 1/s³, 1/s for gains, m² for `mse.*`.
    pub fn signal(&self, id: SignalId) -> f64 {
        let st = &self.state;
        match id {
            SignalId::Vehicle(i, q) => {
                let v = &st.vehicles[i];
                let p = &v.plant;
                match q {
                    VehicleQuantity::State(c) => {
                        let c = c as usize;
                        match c / 3 {
                            0 => p.position[c % 3],
                            1 => p.euler[c % 3],
                            2 => p.velocity[c % 3],
                            _ => p.euler_rates[c % 3],
                        }
                    }
                    VehicleQuantity::Motor(m) => v.control.output.motors[m as usize],
                    VehicleQuantity::Reference(c) => {
                        if c < 3 {
                            v.target.position[c as usize]
                        } else {
                            v.target.yaw
                        }
                    }
                    VehicleQuantity::Setpoint(c) => {
                        if c < 3 {
                            v.setpoint.position[c as usize]
                        } else {
                            v.setpoint.yaw
                        }
                    }
                    VehicleQuantity::Error(c) => {
                        v.target.position[c as usize] - p.position[c as usize]
                    }
                    VehicleQuantity::Gain(ch, g) => v.control.output.gains[ch.index()][g as usize],
                }
            }
            SignalId::Pair(i, j) => {
                let o = &self.offsets;
                let d = (st.vehicles[i].plant.position - st.vehicles[j].plant.position).norm();
                d - (o[i] - o[j]).norm()
            }
            SignalId::Mse(a) => self.running_mse()[a as usize],
        }
    }

    fn reference(&self, t: f64) -> RefPoint {
        self.scenario.reference.at(t, &self.state.external)
    }

    /// `yaw.sin_cos()` of the reference yaw (rad), computed again only when its bits change.
    fn ref_yaw_sin_cos(&mut self, yaw: f64) -> (f64, f64) {
        if yaw.to_bits() != self.ref_yaw_sc.0 {
            self.ref_yaw_sc = (yaw.to_bits(), yaw.sin_cos());
        }
        self.ref_yaw_sc.1
    }

    /// A control update at the current (grid) time, every vehicle from the same instant.
    fn control_update(&mut self) {
        let t = self.time();
        let r = self.reference(t);
        let n = self.vehicles();
        let noisy = self.scenario.disturbance.has_sensor_noise();
        let ref_sc = self.ref_yaw_sin_cos(r.yaw);
        // The leader's measurement is what the followers receive, through the link.
        for i in 0..n {
            let noise = noisy.then(|| self.state.disturbances.sample_pose(i));
            let follow = self.scenario.formation.follow;
            let guide = match (i, follow) {
                (0, _) => Guide::Reference(&r),
                (_, Follow::Measured) => Guide::LeaderMeasurement(self.state.link.held(i)),
                (_, Follow::Reference) => Guide::ReferenceSlot(&r, ref_sc),
            };
            let v = &mut self.state.vehicles[i];
            let up = vehicle::update(
                &mut self.cascades[i],
                &mut v.control,
                &v.plant,
                v.grounded,
                noise.as_ref(),
                &guide,
                &self.offsets[i],
            );
            v.setpoint = up.setpoint;
            if up.output.allocation.fallback {
                self.state.qp_fallbacks += 1;
            }
            if i == 0 {
                self.state.link.update(up.measurement);
            }
        }
    }

    /// Integrates every vehicle over `h` with inputs held.
    fn physics_step(&mut self, h: f64) -> Result<(), SimError> {
        let t = self.time();
        let leader_z = self.state.vehicles[0].plant.position.z;
        self.state.disturbances.advance(t, leader_z, h);
        let p = &self.plant.params;
        let weight = p.m * p.g;
        for i in 0..self.vehicles() {
            let v = &mut self.state.vehicles[i];
            let command = v.control.output.motors;
            if v.grounded {
                let w = if p.tau_m > 0.0 {
                    v.plant.motors
                } else {
                    command
                };
                if p.k * w.component_mul(&w).sum() > weight {
                    v.grounded = false;
                }
            }
            let wind = self.state.disturbances.wind(v.plant.position.z) + self.state.extra_wind;
            let input = PlantInput {
                motor_command: command,
                wind,
                force: self.state.disturbances.force(i),
                torque: self.state.disturbances.torque(i),
                grounded: v.grounded,
            };
            v.plant = self.plant.rk4_step(&v.plant, &input, h);
            if !v.grounded && v.plant.position.z < 0.0 {
                touch_down(&mut v.plant);
                v.grounded = true;
            }
            if !v.plant.is_finite() {
                return Err(SimError::Diverged {
                    time: t + h,
                    vehicle: i + 1,
                    what: "state is not finite".into(),
                });
            }
            if v.plant.position.norm() > LOST_DISTANCE {
                return Err(SimError::Diverged {
                    time: t + h,
                    vehicle: i + 1,
                    what: format!("is {:.0} m away (lost)", v.plant.position.norm()),
                });
            }
        }
        Ok(())
    }

    /// Feeds the current physics sample to the metric accumulators.
    fn record(&mut self) {
        let t = self.time();
        let r = self.reference(t);
        let sc = self.ref_yaw_sin_cos(r.yaw);
        for i in 0..self.vehicles() {
            let target = RefPoint {
                position: slot_sc(&r.position, sc, &self.offsets[i]),
                yaw: r.yaw,
            };
            let v = &mut self.state.vehicles[i];
            v.target = target;
            self.positions[i] = v.plant.position;
            self.targets[i] = target.position;
            self.setpoints[i] = v.setpoint.position;
            self.motors[i] = v.control.output.motors;
        }
        let sample = Sample {
            t,
            position: &self.positions,
            target: &self.targets,
            setpoint: &self.setpoints,
            motors: &self.motors,
        };
        self.state.recorder.push(&sample);
        self.state
            .recorder
            .set_qp_fallbacks(self.state.qp_fallbacks);
    }
}

/// One vehicle's state: every number finite, every saturation direction −1, 0 or +1.
fn check_vehicle(v: &VehicleState) -> Result<(), ConfigError> {
    let p = &v.plant;
    check::finite_all("plant.position", &p.position)?;
    check::finite_all("plant.euler", &p.euler)?;
    check::finite_all("plant.velocity", &p.velocity)?;
    check::finite_all("plant.euler_rates", &p.euler_rates)?;
    check::finite_all("plant.motors", &p.motors)?;
    check_control(&v.control).map_err(|e| e.within("control"))?;
    check::finite_all("setpoint.position", &v.setpoint.position)?;
    check::finite("setpoint.yaw", v.setpoint.yaw)?;
    check::finite_all("target.position", &v.target.position)?;
    check::finite("target.yaw", v.target.yaw)?;
    Ok(())
}

/// A controller's memory restored from a snapshot: every number finite, every saturation
/// direction −1, 0 or +1. Fields are named within the memory (`channels[k].integral`).
pub fn check_control(c: &CascadeState) -> Result<(), ConfigError> {
    for (k, m) in c.channels.iter().enumerate() {
        let f = |name: &str| format!("channels[{k}].{name}");
        check::finite(&f("integral"), m.integral)?;
        check::finite(&f("derivative"), m.derivative)?;
        check::finite(&f("prev_error"), m.prev_error)?;
    }
    for (k, d) in c.report.dir.iter().enumerate() {
        check::direction(&format!("report.dir[{k}]"), *d)?;
    }
    let o = &c.output;
    check::finite_all("output.motors", &o.motors)?;
    check::finite_all("output.command", &o.command)?;
    check::finite("output.roll_d", o.roll_d)?;
    check::finite("output.pitch_d", o.pitch_d)?;
    check::finite_all("output.gains", o.gains.iter().flatten())?;
    check::finite_all("output.allocation.omega", &o.allocation.omega)?;
    check::finite_all("output.allocation.achieved", &o.allocation.achieved)?;
    for (k, d) in o.allocation.unmet.iter().enumerate() {
        check::direction(&format!("output.allocation.unmet[{k}]"), *d)?;
    }
    Ok(())
}

/// The checks of a restored snapshot ([`Simulation::check_snapshot`]), shared with the
/// metrics recorder and the disturbance processes, whose fields are their own.
pub(crate) mod check {
    use std::fmt::Debug;

    use crate::error::ConfigError;

    pub(crate) fn finite(field: &str, v: f64) -> Result<(), ConfigError> {
        if v.is_finite() {
            Ok(())
        } else {
            Err(ConfigError::new(field, v, "must be finite"))
        }
    }

    pub(crate) fn finite_all<'a>(
        field: &str,
        values: impl IntoIterator<Item = &'a f64>,
    ) -> Result<(), ConfigError> {
        for (i, v) in values.into_iter().enumerate() {
            finite(&format!("{field}[{i}]"), *v)?;
        }
        Ok(())
    }

    pub(crate) fn nonnegative(field: &str, v: f64) -> Result<(), ConfigError> {
        if v.is_finite() && v >= 0.0 {
            Ok(())
        } else {
            Err(ConfigError::new(field, v, "must be finite and >= 0"))
        }
    }

    /// A value fixed by the scenario: it must be what a fresh simulation has.
    pub(crate) fn same<T: PartialEq + Debug>(
        field: &str,
        got: &T,
        fresh: &T,
    ) -> Result<(), ConfigError> {
        if got == fresh {
            Ok(())
        } else {
            Err(ConfigError::new(
                field,
                format!("{got:?}"),
                format!("must be {fresh:?} (the scenario's)"),
            ))
        }
    }

    pub(crate) fn direction(field: &str, d: i8) -> Result<(), ConfigError> {
        if (-1..=1).contains(&d) {
            Ok(())
        } else {
            Err(ConfigError::new(field, d, "must be -1, 0 or 1"))
        }
    }

    pub(crate) fn count(field: &str, got: usize, fresh: usize) -> Result<(), ConfigError> {
        if got == fresh {
            Ok(())
        } else {
            Err(ConfigError::new(
                format!("{field} (length)"),
                got,
                format!("must be {fresh} (the scenario's)"),
            ))
        }
    }
}

/// Touch-down (design §15): z = 0, velocity 0, level and not rotating in roll and pitch.
fn touch_down(s: &mut PlantState) {
    s.position.z = 0.0;
    s.velocity = Vector3::zeros();
    s.euler.x = 0.0;
    s.euler.y = 0.0;
    s.euler_rates.x = 0.0;
    s.euler_rates.y = 0.0;
}
