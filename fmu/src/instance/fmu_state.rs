//! What an FMUstate holds, and saving and restoring it (FMI 2.0 §2.1.8, design §10.4).

use serde::{Deserialize, Serialize};

use super::phase::Phase;
use super::ModelInstance;
use crate::ffi::Fmi2Status;
use crate::registry::ModelId;
use crate::runtime::{Interface, ModelSnapshot, Parameters};
use crate::variables::ScalarValue;

/// Everything an FMUstate holds: the complete mutable state of an instance (design §10.4).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SavedInstance {
    pub model: ModelId,
    pub phase: Phase,
    pub values: Vec<ScalarValue>,
    pub set_by_importer: Vec<bool>,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub terminated: bool,
    pub last_successful_time: f64,
    pub dirty: bool,
    /// The live model's state, none before the model was first built. `state.rs` encodes it
    /// after the fields above, as the model's own data.
    #[serde(skip)]
    pub model_state: Option<SavedModel>,
}

/// A model's snapshot and the model it belongs to.
#[derive(Debug, Clone)]
pub struct SavedModel {
    pub model: ModelId,
    pub snapshot: Box<dyn ModelSnapshot>,
}

/// The instance fields of a saved state an importer may have crafted (design §10.4): finite
/// times, a stop time not before the start, and a model wherever the phase needs one.
fn check_times(s: &SavedInstance) -> Result<(), String> {
    if !s.start_time.is_finite() {
        return Err(format!("start_time = {}: must be finite", s.start_time));
    }
    if let Some(stop) = s.stop_time {
        if !(stop.is_finite() && stop >= s.start_time) {
            return Err(format!(
                "stop_time = {stop}: must be finite and >= start_time = {}",
                s.start_time
            ));
        }
    }
    if !s.last_successful_time.is_finite() {
        return Err(format!(
            "last_successful_time = {}: must be finite",
            s.last_successful_time
        ));
    }
    let needs_model = !matches!(
        s.phase,
        Phase::Instantiated | Phase::InitializationMode | Phase::Error
    );
    if needs_model && s.model_state.is_none() {
        return Err(format!(
            "phase {} without a model: the model is built at initialisation",
            s.phase.name()
        ));
    }
    Ok(())
}

impl ModelInstance {
    /// Copies the complete instance state.
    pub fn save(&self) -> SavedInstance {
        SavedInstance {
            model: self.model,
            phase: self.phase,
            values: self.values.clone(),
            set_by_importer: self.set_by_importer.clone(),
            start_time: self.start_time,
            stop_time: self.stop_time,
            terminated: self.terminated,
            last_successful_time: self.last_successful_time,
            dirty: self.dirty,
            model_state: self.live.as_ref().map(|m| SavedModel {
                model: self.model,
                snapshot: m.snapshot(),
            }),
        }
    }

    /// Restores a saved state after checking it belongs to this model and table.
    pub fn restore(&mut self, func: &str, s: &SavedInstance) -> Fmi2Status {
        if s.model != self.model
            || s.values.len() != self.table.vars.len()
            || s.set_by_importer.len() != self.table.vars.len()
            || s.values
                .iter()
                .zip(&self.table.vars)
                .any(|(v, var)| v.var_type() != var.ty)
        {
            return self.fail(func, "the FMU state does not belong to this model");
        }
        if matches!(s.phase, Phase::EventMode | Phase::ContinuousTimeMode)
            != (self.interface == Interface::ModelExchange)
            && !matches!(
                s.phase,
                Phase::Instantiated | Phase::InitializationMode | Phase::Terminated | Phase::Error
            )
        {
            return self.fail(
                func,
                "the FMU state was saved by an instance of the other interface (ME vs CS)",
            );
        }
        if let Err(e) = check_times(s) {
            return self.fail(func, &format!("the FMU state cannot be restored: {e}"));
        }
        // Same parameters as the live model: restore in place (no rebuild).
        let same = self.live.is_some()
            && !self.dirty
            && !s.dirty
            && self.values == s.values
            && self.set_by_importer == s.set_by_importer
            && self.start_time == s.start_time;
        if same {
            if let (Some(m), Some(saved)) = (self.live.as_deref_mut(), s.model_state.as_ref()) {
                if let Err(e) = m.restore(&*saved.snapshot) {
                    return self.fail(func, &format!("the FMU state cannot be restored: {e}"));
                }
                self.phase = s.phase;
                self.stop_time = s.stop_time;
                self.terminated = s.terminated;
                self.last_successful_time = s.last_successful_time;
                return Fmi2Status::Ok;
            }
        }
        let live = match &s.model_state {
            None => None,
            Some(saved) => {
                let p = Parameters {
                    table: &self.table,
                    values: &s.values,
                    set_by_importer: &s.set_by_importer,
                    start_time: s.start_time,
                    base_config: self.base_config.as_deref(),
                };
                match (self.model.entry().restore)(&p, &*saved.snapshot) {
                    Ok(m) => Some(m),
                    Err(e) => {
                        return self.fail(func, &format!("the FMU state cannot be restored: {e}"))
                    }
                }
            }
        };
        self.phase = s.phase;
        self.values = s.values.clone();
        self.set_by_importer = s.set_by_importer.clone();
        self.start_time = s.start_time;
        self.stop_time = s.stop_time;
        self.terminated = s.terminated;
        self.last_successful_time = s.last_successful_time;
        self.dirty = s.dirty;
        self.live = live;
        Fmi2Status::Ok
    }
}
