//! One FMU instance: the FMI 2.0 state machine, value-reference dispatch, parameter handling
//! and error reporting. Model code (plant, formation) knows nothing of FMI; this layer checks
//! the state, delegates and logs a specific message on every error.
//!
//! Files (design §10): [`phase`] (the states and which calls each allows), [`lifecycle`]
//! (instantiation, set-up, initialisation, termination, reset), [`values`] (get and set by
//! value reference), [`fmu_state`] (what an FMUstate holds), [`co_simulation`] and
//! [`model_exchange`] (the interface-specific calls), [`resources`] (the resource location
//! and start.toml). This file holds the instance and the checks every call shares.

pub mod co_simulation;
pub mod fmu_state;
pub mod lifecycle;
pub mod model_exchange;
pub mod phase;
pub mod resources;
pub mod values;

use std::ffi::CString;

pub use phase::{mask, Phase};

use phase::phase_list;

use crate::ffi::*;
use crate::logging::*;
use crate::registry::ModelId;
use crate::runtime::{FmuModel, Interface, Parameters, Unsupported};
use crate::variables::{Access, ScalarValue, VarType, VariableTable};

/// Result of an internal check: `Err` carries the status to return.
pub type Check = Result<(), Fmi2Status>;

/// One FMU instance.
pub struct ModelInstance {
    /// The number of this instance's handle (design §10.1), set when it is registered.
    pub handle: u64,
    pub logger: Logger,
    pub interface: Interface,
    pub model: ModelId,
    pub table: VariableTable,
    pub guid: String,
    pub phase: Phase,
    start_values: Vec<ScalarValue>,
    values: Vec<ScalarValue>,
    set_by_importer: Vec<bool>,
    start_time: f64,
    stop_time: Option<f64>,
    /// The model built from the parameter values (none before initialisation).
    live: Option<Box<dyn FmuModel>>,
    /// Parameters changed since the model was built.
    dirty: bool,
    terminated: bool,
    last_successful_time: f64,
    /// Keeps the strings handed out by fmi2GetString alive until the next call.
    strings: Vec<CString>,
    /// Configuration text the model keeps (QuadFormation: start.toml or the defaults).
    base_config: Option<String>,
    /// Table position of `fmu.max_step` (design §10.1).
    max_step_at: Option<usize>,
    /// For each value reference: where a Real is read (`None` for the other types), so that
    /// fmi2GetReal, the hot path of a communication step, touches 8 bytes per value.
    real_access: Vec<Option<Access>>,
}

impl ModelInstance {
    /// Logs an error, moves to the Error state and returns fmi2Error.
    pub fn fail(&mut self, func: &str, msg: &str) -> Fmi2Status {
        self.logger
            .log(Fmi2Status::Error, CAT_ERROR, &format!("{func}: {msg}"));
        self.phase = Phase::Error;
        Fmi2Status::Error
    }

    /// Logs an error without changing state (a call the instance refuses but survives).
    pub fn refuse(&self, func: &str, msg: &str) -> Fmi2Status {
        self.logger
            .log(Fmi2Status::Error, CAT_ERROR, &format!("{func}: {msg}"));
        Fmi2Status::Error
    }

    /// A hook the model lacks: refused, saying what (design §10.1).
    pub(crate) fn unsupported(&self, func: &str, u: Unsupported) -> Fmi2Status {
        self.refuse(func, &format!("not supported: {u}"))
    }

    /// Checks the state machine; logs "fmi2X: Illegal call sequence" with the state.
    pub fn allowed(&self, func: &str, m: u16) -> Check {
        if m & self.phase.bit() != 0 {
            Ok(())
        } else {
            self.logger.log(
                Fmi2Status::Error,
                CAT_ERROR,
                &format!(
                    "{func}: Illegal call sequence: the instance is in state {}; allowed in {}",
                    self.phase.name(),
                    phase_list(m)
                ),
            );
            Err(Fmi2Status::Error)
        }
    }

    /// ME-only functions on a CS instance.
    fn require_me(&self, func: &str) -> Check {
        if self.interface == Interface::ModelExchange {
            Ok(())
        } else {
            Err(self.refuse(
                func,
                &format!(
                    "Illegal call sequence: a Model Exchange function, but {} was instantiated for Co-Simulation",
                    self.table.info.name
                ),
            ))
        }
    }

    fn require_cs(&self, func: &str) -> Check {
        if self.interface == Interface::CoSimulation {
            Ok(())
        } else {
            Err(self.refuse(
                func,
                "Illegal call sequence: a Co-Simulation function, but the instance was instantiated for Model Exchange",
            ))
        }
    }

    /// Current model time (importer's clock), s.
    pub fn time(&self) -> f64 {
        match &self.live {
            Some(m) => m.time(self.interface),
            None => self.start_time,
        }
    }

    /// What the model is built from: the current values and experiment.
    fn parameters(&self) -> Parameters<'_> {
        Parameters {
            table: &self.table,
            values: &self.values,
            set_by_importer: &self.set_by_importer,
            start_time: self.start_time,
            base_config: self.base_config.as_deref(),
        }
    }

    /// Builds the model from the parameter values if they changed; the error is the model's.
    /// On error the model built before (if any) stays.
    fn ensure_built(&mut self) -> Result<(), String> {
        if self.live.is_none() || self.dirty {
            let model = (self.model.entry().build)(&self.parameters())?;
            self.live = Some(model);
            self.dirty = false;
        }
        Ok(())
    }

    /// The live model for a call that reads or drives it: built first in initialization mode,
    /// refused when it never was.
    fn built(&mut self, func: &str) -> Result<&mut (dyn FmuModel + 'static), Fmi2Status> {
        if self.phase == Phase::InitializationMode {
            if let Err(e) = self.ensure_built() {
                return Err(self.fail(func, &format!("invalid parameter: {e}")));
            }
        }
        if self.live.is_none() {
            return Err(self.refuse(
                func,
                "no model values: the model was never initialised successfully",
            ));
        }
        self.live.as_deref_mut().ok_or(Fmi2Status::Error)
    }

    fn var_index(
        &mut self,
        func: &str,
        vr: Fmi2ValueReference,
        ty: VarType,
    ) -> Result<usize, Fmi2Status> {
        let i = vr as usize;
        match self.table.vars.get(i) {
            None => Err(self.fail(
                func,
                &format!(
                    "unknown value reference {vr} ({} has 0..{})",
                    self.table.info.name,
                    self.table.vars.len() - 1
                ),
            )),
            Some(v) if v.ty != ty => Err(self.fail(
                func,
                &format!(
                    "value reference {vr} ({}) is a {}, not a {}",
                    v.name,
                    v.ty.xml_name(),
                    ty.xml_name()
                ),
            )),
            Some(_) => Ok(i),
        }
    }
}
