//! The live QuadFormation (design §10.2): one `Simulation`, its inputs, and the model
//! interface the FMI layer calls.

use nalgebra::Vector3;
use quadform_model::signals::SignalId;
use quadform_model::sim::{Simulation, Snapshot};

use super::config::scenario_from;
use crate::runtime::{
    snapshot_as, Built, Diverged, FmuModel, Interface, ModelSnapshot, Parameters, Unsupported,
};
use crate::variables::{Access, ScalarValue, VariableTable};

/// The live closed loop of one instance.
pub struct QuadFormation {
    pub sim: Simulation,
    ids: Vec<SignalId>,
    /// Importer time at which the scenario's t = 0 is, s.
    pub start_time: f64,
    inputs: [f64; 7],
}

impl QuadFormation {
    /// Builds the scenario and the Simulation (validating everything).
    pub fn build(
        table: &VariableTable,
        values: &[ScalarValue],
        set_by_importer: &[bool],
        start_time: f64,
        base: &str,
    ) -> Result<Self, String> {
        let s = scenario_from(table, values, set_by_importer, base)?;
        let sim = Simulation::new(&s).map_err(|e| e.to_string())?;
        let ids = sim.signals().ids().to_vec();
        let mut inputs = [0.0; 7];
        for (v, var) in table.vars.iter().enumerate() {
            if let Access::Input(id) = var.access {
                inputs[id as usize] = values[v].as_real().unwrap_or(0.0);
            }
        }
        let mut rt = Self {
            sim,
            ids,
            start_time,
            inputs,
        };
        rt.push_inputs();
        Ok(rt)
    }

    fn push_inputs(&mut self) {
        let u = &self.inputs;
        self.sim
            .set_external_reference(Vector3::new(u[0], u[1], u[2]), u[3]);
        self.sim.set_extra_wind(Vector3::new(u[4], u[5], u[6]));
    }

    /// Restores a snapshot of the same scenario, inputs included.
    pub fn restore_snapshot(&mut self, snap: &Snapshot) -> Result<(), String> {
        self.sim.restore(snap).map_err(|e| e.to_string())?;
        let e = &snap.external;
        let w = &snap.extra_wind;
        self.inputs = [
            e.position.x,
            e.position.y,
            e.position.z,
            e.yaw,
            w.x,
            w.y,
            w.z,
        ];
        Ok(())
    }
}

/// The registry's constructor: the scenario from the parameters, and its Simulation.
pub fn build(p: &Parameters) -> Built {
    Ok(Box::new(QuadFormation::build(
        p.table,
        p.values,
        p.set_by_importer,
        p.start_time,
        p.base_config.unwrap_or(""),
    )?))
}

/// The registry's restore: built from the saved parameters, then the snapshot.
pub fn restore(p: &Parameters, snapshot: &dyn ModelSnapshot) -> Built {
    let snap = snapshot_as::<Snapshot>(snapshot)?;
    let mut f = QuadFormation::build(
        p.table,
        p.values,
        p.set_by_importer,
        p.start_time,
        p.base_config.unwrap_or(""),
    )?;
    f.restore_snapshot(snap)?;
    Ok(Box::new(f))
}

impl FmuModel for QuadFormation {
    fn time(&self, _: Interface) -> f64 {
        self.start_time + self.sim.time()
    }

    fn step_to(&mut self, target: f64) -> Result<(), Diverged> {
        self.sim
            .step_to(target - self.start_time)
            .map_err(|e| Diverged {
                last_good_time: self.start_time + self.sim.time(),
                message: e.to_string(),
            })
    }

    /// The signal at position `id` of the signal table (design §16.1).
    #[inline]
    fn get_real(&self, id: u32) -> f64 {
        match self.ids.get(id as usize) {
            Some(&s) => self.sim.signal(s),
            None => f64::NAN,
        }
    }

    /// 0..3 the leader reference (m, rad), 4..6 the extra wind (m/s).
    fn set_real_input(&mut self, id: u32, value: f64) -> Result<(), Unsupported> {
        if let Some(u) = self.inputs.get_mut(id as usize) {
            *u = value;
            self.push_inputs();
        }
        Ok(())
    }

    fn snapshot(&self) -> Box<dyn ModelSnapshot> {
        Box::new(self.sim.snapshot())
    }

    fn restore(&mut self, snapshot: &dyn ModelSnapshot) -> Result<(), String> {
        self.restore_snapshot(snapshot_as::<Snapshot>(snapshot)?)
    }
}
