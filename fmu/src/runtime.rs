//! The live model behind an instance: QuadPlant or QuadFormation, with one interface for the
//! FMI layer.

use serde::{Deserialize, Serialize};

use crate::formation_fmu::{self, QuadFormation};
use crate::instance::{Interface, ModelId};
use crate::plant_fmu::{self, Diverged, QuadPlant};
use crate::variables::{ScalarValue, VarType, VariableTable};

/// The model of one instance.
pub enum Runtime {
    Plant(Box<QuadPlant>),
    Formation(Box<QuadFormation>),
}

/// What an FMUstate holds of the model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum RuntimeSnapshot {
    Plant(Box<QuadPlant>),
    Formation(Box<quadform_model::sim::Snapshot>),
}

/// For a GUID that is not QuadPlant's: the QuadFormation table it names (with start values
/// from start.toml) and the base configuration text, or `None` if no formation matches.
pub fn formation_for_guid(
    guid: &str,
    start: Option<&str>,
) -> Result<Option<(VariableTable, String)>, String> {
    formation_fmu::for_guid(guid, start)
}

impl Runtime {
    /// Builds the model from the parameter values, validating them.
    pub fn build(
        model: ModelId,
        table: &VariableTable,
        values: &[ScalarValue],
        set_by_importer: &[bool],
        start_time: f64,
        base: Option<&str>,
    ) -> Result<Runtime, String> {
        match model {
            ModelId::Plant => Ok(Runtime::Plant(Box::new(QuadPlant::build(
                values, start_time,
            )?))),
            ModelId::Formation => Ok(Runtime::Formation(Box::new(QuadFormation::build(
                table,
                values,
                set_by_importer,
                start_time,
                base.unwrap_or(""),
            )?))),
        }
    }

    /// Rebuilds the model from parameter values and a snapshot.
    #[allow(clippy::too_many_arguments)]
    pub fn restore(
        model: ModelId,
        table: &VariableTable,
        values: &[ScalarValue],
        set_by_importer: &[bool],
        start_time: f64,
        base: Option<&str>,
        snap: &RuntimeSnapshot,
    ) -> Result<Runtime, String> {
        match (model, snap) {
            (ModelId::Plant, RuntimeSnapshot::Plant(p)) => {
                check_plant(p)?;
                Ok(Runtime::Plant(p.clone()))
            }
            (ModelId::Formation, RuntimeSnapshot::Formation(_)) => {
                let mut rt = Self::build(model, table, values, set_by_importer, start_time, base)?;
                rt.restore_in_place(snap)?;
                Ok(rt)
            }
            _ => Err("the state belongs to another model".into()),
        }
    }

    /// Restores a snapshot onto a runtime built from the same parameters.
    pub fn restore_in_place(&mut self, snap: &RuntimeSnapshot) -> Result<(), String> {
        match (self, snap) {
            (Runtime::Plant(p), RuntimeSnapshot::Plant(s)) => {
                check_plant(s)?;
                **p = (**s).clone();
                Ok(())
            }
            (Runtime::Formation(f), RuntimeSnapshot::Formation(s)) => f.restore(s),
            _ => Err("the state belongs to another model".into()),
        }
    }

    pub fn snapshot(&self) -> RuntimeSnapshot {
        match self {
            Runtime::Plant(p) => RuntimeSnapshot::Plant(p.clone()),
            Runtime::Formation(f) => RuntimeSnapshot::Formation(Box::new(f.snapshot())),
        }
    }

    /// Model time on the importer's clock, s.
    pub fn time(&self, interface: Interface) -> f64 {
        match self {
            Runtime::Plant(p) => match interface {
                Interface::CoSimulation => p.cs_time(),
                Interface::ModelExchange => p.me_time,
            },
            Runtime::Formation(f) => f.time(),
        }
    }

    /// A model-computed real.
    #[inline]
    pub fn get_real(&self, id: u32) -> f64 {
        match self {
            Runtime::Plant(p) => p.get_real(id),
            Runtime::Formation(f) => f.get_real(id),
        }
    }

    /// A model-computed value of type `ty` (both models compute reals only).
    pub fn get(&self, id: u32, ty: VarType) -> ScalarValue {
        match ty {
            VarType::Real => ScalarValue::Real(self.get_real(id)),
            VarType::Integer => ScalarValue::Integer(0),
            VarType::Boolean => ScalarValue::Boolean(false),
            VarType::String => ScalarValue::String(String::new()),
        }
    }

    /// Forwards an input.
    pub fn set_input(&mut self, id: u32, v: &ScalarValue) {
        let x = v.as_real().unwrap_or(0.0);
        match self {
            Runtime::Plant(p) => p.set_input(id as usize, x),
            Runtime::Formation(f) => f.set_input(id as usize, x),
        }
    }

    /// Re-applies tunable parameters after validating them; on error nothing changes.
    pub fn apply_tunables(&mut self, values: &[ScalarValue]) -> Result<(), String> {
        match self {
            Runtime::Plant(p) => {
                let params = plant_fmu::params_from(values)?;
                p.set_params(params);
                Ok(())
            }
            Runtime::Formation(_) => Err("QuadFormation has no tunable parameters".into()),
        }
    }

    /// CS: advances to `target`.
    pub fn step_to(&mut self, target: f64) -> Result<(), Diverged> {
        match self {
            Runtime::Plant(p) => p.step_to(target),
            Runtime::Formation(f) => f.step_to(target),
        }
    }
}

fn check_plant(p: &QuadPlant) -> Result<(), String> {
    if !(p.dt.is_finite() && p.dt > 0.0) || p.plant.params.validate().is_err() {
        return Err("corrupt plant state".into());
    }
    Ok(())
}
