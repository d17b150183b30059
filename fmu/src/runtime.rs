//! The live model behind an instance: QuadPlant or QuadFormation, with one interface for the
//! FMI layer.

use serde::{Deserialize, Serialize};

use crate::instance::{Interface, ModelId};
use crate::plant_fmu::{self, Diverged, PlantRuntime};
use crate::variables::{Table, Value, VarType};

/// The model of one instance.
#[derive(Debug, Clone)]
pub enum Runtime {
    Plant(Box<PlantRuntime>),
}

/// What an FMUstate holds of the model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum RuntimeSnapshot {
    Plant(PlantRuntime),
}

/// For a GUID that is not QuadPlant's: the QuadFormation table it names (with start values
/// from start.toml) and the base configuration text, or `None` if no formation matches.
pub fn formation_for_guid(
    _guid: &str,
    _start: Option<&str>,
) -> Result<Option<(Table, String)>, String> {
    Ok(None)
}

impl Runtime {
    /// Builds the model from the parameter values, validating them.
    pub fn build(
        model: ModelId,
        _table: &Table,
        values: &[Value],
        _set_by_importer: &[bool],
        start_time: f64,
        _base: Option<&str>,
    ) -> Result<Runtime, String> {
        match model {
            ModelId::Plant => Ok(Runtime::Plant(Box::new(PlantRuntime::build(values, start_time)?))),
            ModelId::Formation => Err("QuadFormation is not available in this build".into()),
        }
    }

    /// Rebuilds the model from a snapshot.
    #[allow(clippy::too_many_arguments)]
    pub fn restore(
        model: ModelId,
        _table: &Table,
        _values: &[Value],
        _set_by_importer: &[bool],
        _start_time: f64,
        _base: Option<&str>,
        snap: &RuntimeSnapshot,
    ) -> Result<Runtime, String> {
        match (model, snap) {
            (ModelId::Plant, RuntimeSnapshot::Plant(p)) => {
                if !(p.dt.is_finite() && p.dt > 0.0) || p.plant.params.validate().is_err() {
                    return Err("corrupt plant state".into());
                }
                Ok(Runtime::Plant(Box::new(p.clone())))
            }
            #[allow(unreachable_patterns)]
            _ => Err("the state belongs to another model".into()),
        }
    }

    pub fn snapshot(&self) -> RuntimeSnapshot {
        match self {
            Runtime::Plant(p) => RuntimeSnapshot::Plant((**p).clone()),
        }
    }

    /// Model time on the importer's clock, s.
    pub fn time(&self, interface: Interface) -> f64 {
        match self {
            Runtime::Plant(p) => match interface {
                Interface::CoSimulation => p.cs_time(),
                Interface::ModelExchange => p.me_time,
            },
        }
    }

    /// A model-computed real.
    #[inline]
    pub fn get_real(&self, id: u32) -> f64 {
        match self {
            Runtime::Plant(p) => p.get_real(id),
        }
    }

    /// A model-computed value of type `ty`.
    pub fn get(&self, id: u32, ty: VarType) -> Value {
        match ty {
            VarType::Real => Value::Real(self.get_real(id)),
            VarType::Integer => Value::Integer(0),
            VarType::Boolean => Value::Boolean(false),
            VarType::String => Value::String(String::new()),
        }
    }

    /// Forwards an input.
    pub fn set_input(&mut self, id: u32, v: &Value) {
        match self {
            Runtime::Plant(p) => p.set_input(id as usize, v.as_real().unwrap_or(0.0)),
        }
    }

    /// Re-applies tunable parameters after validating them; on error nothing changes.
    pub fn apply_tunables(&mut self, values: &[Value]) -> Result<(), String> {
        match self {
            Runtime::Plant(p) => {
                let params = plant_fmu::params_from(values)?;
                p.set_params(params);
                Ok(())
            }
        }
    }

    /// CS: advances to `target`.
    pub fn step_to(&mut self, target: f64) -> Result<(), Diverged> {
        match self {
            Runtime::Plant(p) => p.step_to(target),
        }
    }
}
