//! One FMU instance: the FMI 2.0 state machine, value-reference dispatch, parameter handling
//! and error reporting. Model code (plant, formation) knows nothing of FMI; this layer checks
//! the state, delegates and logs a specific message on every error.

use std::ffi::{CStr, CString};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::ffi::*;
use crate::logging::*;
use crate::registry::{self, ModelId};
use crate::runtime::{FmuModel, Interface, ModelSnapshot, Parameters, Unsupported};
use crate::variables::{Access, Causality, ScalarValue, VarType, Variability, VariableTable};

/// States of the FMI 2.0 state machines (ME and CS together; CS steps are synchronous, so
/// stepInProgress and stepCanceled never occur).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Phase {
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
}

impl Phase {
    const fn bit(self) -> u16 {
        1 << (self as u16)
    }

    pub fn name(self) -> &'static str {
        match self {
            Phase::Instantiated => "Instantiated",
            Phase::InitializationMode => "InitializationMode",
            Phase::EventMode => "EventMode",
            Phase::ContinuousTimeMode => "ContinuousTimeMode",
            Phase::StepComplete => "StepComplete",
            Phase::StepFailed => "StepFailed",
            Phase::Terminated => "Terminated",
            Phase::Error => "Error",
        }
    }
}

const ALL_PHASES: [Phase; 8] = [
    Phase::Instantiated,
    Phase::InitializationMode,
    Phase::EventMode,
    Phase::ContinuousTimeMode,
    Phase::StepComplete,
    Phase::StepFailed,
    Phase::Terminated,
    Phase::Error,
];

/// Allowed-state masks, from the state-machine tables of FMI 2.0 (ME §3.2.3, CS §4.2.4).
pub mod mask {
    use super::Phase::*;
    pub const ANY: u16 = Instantiated.bit()
        | InitializationMode.bit()
        | EventMode.bit()
        | ContinuousTimeMode.bit()
        | StepComplete.bit()
        | StepFailed.bit()
        | Terminated.bit()
        | Error.bit();
    pub const SETUP: u16 = Instantiated.bit();
    pub const ENTER_INIT: u16 = Instantiated.bit();
    pub const EXIT_INIT: u16 = InitializationMode.bit();
    pub const TERMINATE: u16 =
        EventMode.bit() | ContinuousTimeMode.bit() | StepComplete.bit() | StepFailed.bit();
    pub const GET: u16 = InitializationMode.bit()
        | EventMode.bit()
        | ContinuousTimeMode.bit()
        | StepComplete.bit()
        | StepFailed.bit()
        | Terminated.bit()
        | Error.bit();
    pub const SET_REAL: u16 = Instantiated.bit()
        | InitializationMode.bit()
        | EventMode.bit()
        | ContinuousTimeMode.bit()
        | StepComplete.bit();
    pub const SET_OTHER: u16 =
        Instantiated.bit() | InitializationMode.bit() | EventMode.bit() | StepComplete.bit();
    pub const ENTER_EVENT: u16 = EventMode.bit() | ContinuousTimeMode.bit();
    pub const NEW_DISCRETE: u16 = EventMode.bit();
    pub const ENTER_CT: u16 = EventMode.bit();
    pub const COMPLETED_STEP: u16 = ContinuousTimeMode.bit();
    pub const SET_TIME: u16 = EventMode.bit() | ContinuousTimeMode.bit();
    pub const SET_STATES: u16 = ContinuousTimeMode.bit();
    pub const GET_ME: u16 = InitializationMode.bit()
        | EventMode.bit()
        | ContinuousTimeMode.bit()
        | Terminated.bit()
        | Error.bit();
    pub const NOMINALS: u16 = Instantiated.bit() | GET_ME;
    pub const DO_STEP: u16 = StepComplete.bit();
    pub const STATUS: u16 = StepComplete.bit() | StepFailed.bit() | Terminated.bit();
}

fn phase_list(m: u16) -> String {
    ALL_PHASES
        .iter()
        .filter(|p| m & p.bit() != 0)
        .map(|p| p.name())
        .collect::<Vec<_>>()
        .join(", ")
}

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

/// Result of an internal check: `Err` carries the status to return.
pub type Check = Result<(), Fmi2Status>;

/// One FMU instance.
pub struct ModelInstance {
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
}

/// Parses an FMI resource location (`file:///path`, `file:/path`, `file://localhost/path`).
pub fn resource_path(uri: &str) -> Option<PathBuf> {
    let rest = uri.strip_prefix("file:")?;
    let path = if let Some(r) = rest.strip_prefix("//") {
        // authority: empty or localhost
        let slash = r.find('/')?;
        let host = &r[..slash];
        if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
            return None;
        }
        &r[slash..]
    } else {
        rest
    };
    let bytes = path.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    let s = String::from_utf8(out).ok()?;
    Some(PathBuf::from(s))
}

/// Reads `start.toml` from a resource directory: `Ok(None)` when absent.
pub fn read_start(dir: Option<&Path>) -> Result<Option<String>, String> {
    let Some(dir) = dir else { return Ok(None) };
    let path = dir.join("start.toml");
    match std::fs::read_to_string(&path) {
        Ok(text) => Ok(Some(text)),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(format!("cannot read {}: {e}", path.display())),
    }
}

impl ModelInstance {
    /// fmi2Instantiate: checks the GUID, callbacks and interface, reads start.toml.
    ///
    /// # Safety
    /// The pointers must be NULL or valid NUL-terminated strings / a valid callback struct.
    pub unsafe fn instantiate(
        instance_name: Fmi2String,
        fmu_type: Fmi2TypeRaw,
        guid: Fmi2String,
        resource_location: Fmi2String,
        functions: *const Fmi2CallbackFunctions,
        logging_on: Fmi2Boolean,
    ) -> Option<Box<ModelInstance>> {
        if functions.is_null() {
            return None;
        }
        let f = *functions;
        let name = if instance_name.is_null() {
            None
        } else {
            CStr::from_ptr(instance_name)
                .to_str()
                .ok()
                .map(str::to_owned)
        };
        let logger = Logger::new(
            f.logger,
            f.component_environment,
            name.as_deref().unwrap_or("?"),
            logging_on != FMI2_FALSE,
        );
        let fail = |msg: &str| {
            logger.log(
                Fmi2Status::Error,
                CAT_ERROR,
                &format!("fmi2Instantiate: {msg}"),
            );
            None
        };
        let Some(name) = name else {
            return fail("instanceName is NULL or not UTF-8");
        };
        if name.is_empty() {
            return fail("instanceName is empty");
        }
        // No logger: nothing could be reported, so refuse quietly.
        f.logger?;
        let interface = match fmu_type {
            FMI2_MODEL_EXCHANGE => Interface::ModelExchange,
            FMI2_CO_SIMULATION => Interface::CoSimulation,
            other => {
                return fail(&format!(
                    "fmuType = {other} is neither fmi2ModelExchange (0) nor fmi2CoSimulation (1)"
                ))
            }
        };
        if guid.is_null() {
            return fail("fmuGUID is NULL");
        }
        let Ok(guid) = CStr::from_ptr(guid).to_str() else {
            return fail("fmuGUID is not UTF-8");
        };
        let resource_dir = if resource_location.is_null() {
            None
        } else {
            match CStr::from_ptr(resource_location).to_str() {
                Ok(uri) => {
                    let p = resource_path(uri);
                    if p.is_none() {
                        logger.log(
                            Fmi2Status::Warning,
                            CAT_WARNING,
                            &format!("fmi2Instantiate: fmuResourceLocation '{uri}' is not a local file URI; compiled defaults apply"),
                        );
                    }
                    p
                }
                Err(_) => return fail("fmuResourceLocation is not UTF-8"),
            }
        };
        let start = match read_start(resource_dir.as_deref()) {
            Ok(s) => s,
            Err(e) => return fail(&e),
        };
        let (model, found) = match registry::find(guid, start.as_deref()) {
            Ok(Some(m)) => m,
            Ok(None) => return fail(&registry::unknown_guid(guid)),
            Err(e) => return fail(&e),
        };
        let (table, base_config) = (found.table, found.base_config);
        if !table.info.model_exchange && interface == Interface::ModelExchange {
            return fail(&format!(
                "{} is a Co-Simulation FMU: it has no Model Exchange interface",
                table.info.name
            ));
        }
        let guid = table.guid();
        let start_values = table.start_values();
        let n = start_values.len();
        let inst = ModelInstance {
            logger,
            interface,
            model,
            guid,
            phase: Phase::Instantiated,
            values: start_values.clone(),
            start_values,
            set_by_importer: vec![false; n],
            start_time: 0.0,
            stop_time: None,
            live: None,
            dirty: true,
            terminated: false,
            last_successful_time: 0.0,
            strings: Vec::new(),
            base_config,
            table,
        };
        inst.logger.log(
            Fmi2Status::Ok,
            CAT_EVENTS,
            &format!(
                "fmi2Instantiate: {} as {:?}, {} variables, start values from {}",
                inst.table.info.name,
                interface,
                n,
                if start.is_some() {
                    "resources/start.toml"
                } else {
                    "the compiled defaults"
                }
            ),
        );
        Some(Box::new(inst))
    }

    // ---- helpers ---------------------------------------------------------------------------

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

    // ---- common functions ------------------------------------------------------------------

    /// fmi2SetDebugLogging.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Fmi2Status {
        const F: &str = "fmi2SetDebugLogging";
        if let Err(s) = self.allowed(F, mask::ANY) {
            return s;
        }
        if categories.is_empty() {
            self.logger.set(None, on);
            return Fmi2Status::Ok;
        }
        for c in categories {
            match log_category(c) {
                Some(i) => self.logger.set(Some(i), on),
                None => {
                    let known: Vec<&str> = LOG_CATEGORIES.iter().map(|c| c.0).collect();
                    return self.fail(
                        F,
                        &format!(
                            "unknown log category '{c}' (declared: {})",
                            known.join(", ")
                        ),
                    );
                }
            }
        }
        Fmi2Status::Ok
    }

    /// fmi2SetupExperiment.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Fmi2Status {
        const F: &str = "fmi2SetupExperiment";
        if let Err(s) = self.allowed(F, mask::SETUP) {
            return s;
        }
        self.logger
            .call(|| format!("{F}(tolerance={tolerance:?}, startTime={start}, stopTime={stop:?})"));
        if !start.is_finite() {
            return self.fail(F, &format!("startTime = {start}: must be finite"));
        }
        if let Some(t) = stop {
            if !(t.is_finite() && t >= start) {
                return self.fail(
                    F,
                    &format!("stopTime = {t}: must be finite and >= startTime = {start}"),
                );
            }
        }
        if let Some(t) = tolerance {
            if !(t.is_finite() && t > 0.0) {
                return self.fail(F, &format!("tolerance = {t}: must be > 0"));
            }
        }
        self.start_time = start;
        self.stop_time = stop;
        self.dirty = true;
        Fmi2Status::Ok
    }

    /// fmi2EnterInitializationMode.
    pub fn enter_initialization_mode(&mut self) -> Fmi2Status {
        const F: &str = "fmi2EnterInitializationMode";
        if let Err(s) = self.allowed(F, mask::ENTER_INIT) {
            return s;
        }
        self.logger.call(|| F.to_string());
        self.phase = Phase::InitializationMode;
        self.dirty = true;
        Fmi2Status::Ok
    }

    /// fmi2ExitInitializationMode: validates every parameter (the model's message on error).
    pub fn exit_initialization_mode(&mut self) -> Fmi2Status {
        const F: &str = "fmi2ExitInitializationMode";
        if let Err(s) = self.allowed(F, mask::EXIT_INIT) {
            return s;
        }
        self.logger.call(|| F.to_string());
        if let Err(e) = self.ensure_built() {
            return self.fail(F, &format!("invalid parameter: {e}"));
        }
        self.last_successful_time = self.time();
        self.phase = match self.interface {
            Interface::ModelExchange => Phase::EventMode,
            Interface::CoSimulation => Phase::StepComplete,
        };
        self.logger.log(
            Fmi2Status::Ok,
            CAT_EVENTS,
            &format!("{F}: initialised at t = {}", self.time()),
        );
        Fmi2Status::Ok
    }

    /// fmi2Terminate.
    pub fn terminate(&mut self) -> Fmi2Status {
        const F: &str = "fmi2Terminate";
        if let Err(s) = self.allowed(F, mask::TERMINATE) {
            return s;
        }
        self.logger.call(|| F.to_string());
        self.phase = Phase::Terminated;
        Fmi2Status::Ok
    }

    /// fmi2Reset: back to the state right after fmi2Instantiate.
    pub fn reset(&mut self) -> Fmi2Status {
        const F: &str = "fmi2Reset";
        if let Err(s) = self.allowed(F, mask::ANY) {
            return s;
        }
        self.logger.call(|| F.to_string());
        self.values = self.start_values.clone();
        self.set_by_importer.iter_mut().for_each(|b| *b = false);
        self.start_time = 0.0;
        self.stop_time = None;
        self.live = None;
        self.dirty = true;
        self.terminated = false;
        self.last_successful_time = 0.0;
        self.phase = Phase::Instantiated;
        Fmi2Status::Ok
    }

    // ---- getters ---------------------------------------------------------------------------

    fn get_value(&mut self, func: &str, i: usize) -> Result<ScalarValue, Fmi2Status> {
        let access = self.table.vars[i].access;
        match access {
            Access::Parameter | Access::Input(_) => Ok(self.values[i].clone()),
            Access::Model(id) => {
                let ty = self.table.vars[i].ty;
                let m = self.built(func)?;
                let value = match ty {
                    VarType::Real => Ok(ScalarValue::Real(m.get_real(id))),
                    VarType::Integer => m.get_integer(id).map(ScalarValue::Integer),
                    VarType::Boolean => m.get_boolean(id).map(ScalarValue::Boolean),
                    VarType::String => m.get_string(id).map(ScalarValue::String),
                };
                value.map_err(|u| self.unsupported(func, u))
            }
        }
    }

    /// fmi2GetReal.
    pub fn get_real(&mut self, vrs: &[Fmi2ValueReference], out: &mut [f64]) -> Fmi2Status {
        const F: &str = "fmi2GetReal";
        if let Err(s) = self.allowed(F, mask::GET) {
            return s;
        }
        for (k, vr) in vrs.iter().enumerate() {
            let i = match self.var_index(F, *vr, VarType::Real) {
                Ok(i) => i,
                Err(s) => return s,
            };
            // Fast path without cloning for model quantities.
            out[k] = match self.table.vars[i].access {
                Access::Model(id) => match self.built(F) {
                    Ok(m) => m.get_real(id),
                    Err(s) => return s,
                },
                _ => self.values[i].as_real().unwrap_or(f64::NAN),
            };
        }
        Fmi2Status::Ok
    }

    /// fmi2GetInteger.
    pub fn get_integer(&mut self, vrs: &[Fmi2ValueReference], out: &mut [i32]) -> Fmi2Status {
        const F: &str = "fmi2GetInteger";
        if let Err(s) = self.allowed(F, mask::GET) {
            return s;
        }
        for (k, vr) in vrs.iter().enumerate() {
            let i = match self.var_index(F, *vr, VarType::Integer) {
                Ok(i) => i,
                Err(s) => return s,
            };
            match self.get_value(F, i) {
                Ok(ScalarValue::Integer(v)) => out[k] = v,
                Ok(_) => out[k] = 0,
                Err(s) => return s,
            }
        }
        Fmi2Status::Ok
    }

    /// fmi2GetBoolean.
    pub fn get_boolean(
        &mut self,
        vrs: &[Fmi2ValueReference],
        out: &mut [Fmi2Boolean],
    ) -> Fmi2Status {
        const F: &str = "fmi2GetBoolean";
        if let Err(s) = self.allowed(F, mask::GET) {
            return s;
        }
        for (k, vr) in vrs.iter().enumerate() {
            let i = match self.var_index(F, *vr, VarType::Boolean) {
                Ok(i) => i,
                Err(s) => return s,
            };
            match self.get_value(F, i) {
                Ok(ScalarValue::Boolean(v)) => out[k] = Fmi2Boolean::from(v),
                Ok(_) => out[k] = FMI2_FALSE,
                Err(s) => return s,
            }
        }
        Fmi2Status::Ok
    }

    /// fmi2GetString: the pointers stay valid until the next fmi2GetString on this instance.
    pub fn get_string(&mut self, vrs: &[Fmi2ValueReference], out: &mut [Fmi2String]) -> Fmi2Status {
        const F: &str = "fmi2GetString";
        if let Err(s) = self.allowed(F, mask::GET) {
            return s;
        }
        self.strings.clear();
        for vr in vrs {
            let i = match self.var_index(F, *vr, VarType::String) {
                Ok(i) => i,
                Err(s) => return s,
            };
            match self.get_value(F, i) {
                Ok(ScalarValue::String(v)) => self.strings.push(c_text(&v)),
                Ok(_) => self.strings.push(CString::default()),
                Err(s) => return s,
            }
        }
        for (k, s) in self.strings.iter().enumerate() {
            out[k] = s.as_ptr();
        }
        Fmi2Status::Ok
    }

    // ---- setters ---------------------------------------------------------------------------

    /// Common part of every setter: state machine, which variables may be set now, storage,
    /// tunable validation and forwarding inputs to the model.
    fn set_value(&mut self, func: &str, vr: Fmi2ValueReference, value: ScalarValue) -> Check {
        let i = self.var_index(func, vr, value.var_type())?;
        let v = &self.table.vars[i];
        let ok = match self.phase {
            Phase::Instantiated | Phase::InitializationMode => v.settable_before_init(),
            Phase::EventMode | Phase::StepComplete => {
                v.causality == Causality::Input
                    || (v.causality == Causality::Parameter
                        && v.variability == Variability::Tunable)
            }
            Phase::ContinuousTimeMode => {
                v.causality == Causality::Input && v.variability == Variability::Continuous
            }
            _ => false,
        };
        if !ok {
            let what = format!("{} {}", v.variability.xml_name(), v.causality.xml_name());
            let msg = format!(
                "{} (vr {vr}) is a {what} and cannot be set in state {}",
                v.name,
                self.phase.name()
            );
            return Err(self.fail(func, &msg));
        }
        if let ScalarValue::Real(x) = value {
            if v.causality == Causality::Input && !x.is_finite() {
                let msg = format!("{} = {x}: an input must be finite", v.name);
                return Err(self.fail(func, &msg));
            }
        }
        let causality = v.causality;
        let access = v.access;
        let old = std::mem::replace(&mut self.values[i], value);
        self.set_by_importer[i] = true;
        let initialised = !matches!(self.phase, Phase::Instantiated | Phase::InitializationMode);
        match access {
            Access::Input(id) => {
                if let Some(m) = self.live.as_deref_mut() {
                    if let Err(u) = set_input(m, id, &self.values[i]) {
                        self.values[i] = old;
                        return Err(self.fail(func, &format!("not supported: {u}")));
                    }
                }
            }
            Access::Parameter if causality == Causality::Parameter => {
                if initialised {
                    // A tunable, changed while running: validate and apply now.
                    let values = &self.values;
                    let res = match self.live.as_deref_mut() {
                        Some(m) => m.set_tunables(values),
                        None => Ok(()),
                    };
                    if let Err(e) = res {
                        self.values[i] = old;
                        return Err(self.fail(func, &format!("invalid parameter: {e}")));
                    }
                } else {
                    self.dirty = true;
                }
            }
            _ => {}
        }
        Ok(())
    }

    /// One fmi2Set* call: check the state for `mask`, then set each value in order (the first
    /// refusal ends the call).
    fn set_all<T: Copy>(
        &mut self,
        function: &'static str,
        mask: u16,
        vrs: &[Fmi2ValueReference],
        vals: &[T],
        value: impl Fn(T) -> ScalarValue,
    ) -> Fmi2Status {
        if let Err(s) = self.allowed(function, mask) {
            return s;
        }
        for (vr, v) in vrs.iter().zip(vals) {
            if let Err(s) = self.set_value(function, *vr, value(*v)) {
                return s;
            }
        }
        Fmi2Status::Ok
    }

    /// fmi2SetReal.
    pub fn set_real(&mut self, vrs: &[Fmi2ValueReference], vals: &[f64]) -> Fmi2Status {
        self.set_all("fmi2SetReal", mask::SET_REAL, vrs, vals, ScalarValue::Real)
    }

    /// fmi2SetInteger.
    pub fn set_integer(&mut self, vrs: &[Fmi2ValueReference], vals: &[i32]) -> Fmi2Status {
        self.set_all(
            "fmi2SetInteger",
            mask::SET_OTHER,
            vrs,
            vals,
            ScalarValue::Integer,
        )
    }

    /// fmi2SetBoolean.
    pub fn set_boolean(&mut self, vrs: &[Fmi2ValueReference], vals: &[Fmi2Boolean]) -> Fmi2Status {
        self.set_all("fmi2SetBoolean", mask::SET_OTHER, vrs, vals, |v| {
            ScalarValue::Boolean(v != FMI2_FALSE)
        })
    }

    /// fmi2SetString (already converted; `None` marks a NULL or non-UTF-8 entry).
    pub fn set_string(
        &mut self,
        vrs: &[Fmi2ValueReference],
        vals: &[Option<String>],
    ) -> Fmi2Status {
        const F: &str = "fmi2SetString";
        if let Err(s) = self.allowed(F, mask::SET_OTHER) {
            return s;
        }
        for (vr, v) in vrs.iter().zip(vals) {
            let Some(v) = v else {
                return self.fail(F, &format!("value for vr {vr} is NULL or not UTF-8"));
            };
            if let Err(s) = self.set_value(F, *vr, ScalarValue::String(v.clone())) {
                return s;
            }
        }
        Fmi2Status::Ok
    }

    // ---- FMU state ---------------------------------------------------------------------------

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

    // ---- Co-Simulation -------------------------------------------------------------------------

    /// fmi2DoStep.
    pub fn do_step(&mut self, cp: f64, h: f64) -> Fmi2Status {
        const F: &str = "fmi2DoStep";
        if let Err(s) = self
            .require_cs(F)
            .and_then(|_| self.allowed(F, mask::DO_STEP))
        {
            return s;
        }
        self.logger
            .call(|| format!("{F}(currentCommunicationPoint={cp}, communicationStepSize={h})"));
        if !(h.is_finite() && h > 0.0) {
            return self.fail(F, &format!("communicationStepSize = {h}: must be > 0"));
        }
        let t = self.time();
        let tol = 1e-9 * t.abs().max(1.0);
        if !cp.is_finite() || (cp - t).abs() > tol {
            return self.fail(
                F,
                &format!("currentCommunicationPoint = {cp} but the FMU is at t = {t} (tolerance {tol:e})"),
            );
        }
        let target = cp + h;
        if let Some(stop) = self.stop_time {
            if target > stop + 1e-9 * stop.abs().max(1.0) {
                return self.fail(
                    F,
                    &format!("the step to t = {target} passes stopTime = {stop}"),
                );
            }
        }
        let Some(m) = self.live.as_deref_mut() else {
            return self.fail(F, "no model: not initialised");
        };
        match m.step_to(target) {
            Ok(()) => {
                self.last_successful_time = m.time(self.interface);
                Fmi2Status::Ok
            }
            Err(d) => {
                self.last_successful_time = d.last_good_time;
                self.terminated = true;
                self.phase = Phase::StepFailed;
                self.logger.log(
                    Fmi2Status::Discard,
                    CAT_DISCARD,
                    &format!(
                        "{F}: step from t = {cp} to {target} discarded at t = {}: {}",
                        d.last_good_time, d.message
                    ),
                );
                Fmi2Status::Discard
            }
        }
    }

    /// Status queries: `kind` and the requested type decide; unsupported kinds give fmi2Discard
    /// as the standard says.
    pub fn status_query(
        &mut self,
        func: &str,
        kind: Fmi2StatusKindRaw,
    ) -> Result<StatusAnswer, Fmi2Status> {
        self.require_cs(func)?;
        self.allowed(func, mask::STATUS)?;
        Ok(match kind {
            FMI2_LAST_SUCCESSFUL_TIME => StatusAnswer::Real(self.last_successful_time),
            FMI2_TERMINATED => StatusAnswer::Boolean(self.terminated),
            FMI2_DO_STEP_STATUS | FMI2_PENDING_STATUS => StatusAnswer::None(
                "fmi2DoStep is synchronous (canRunAsynchronuously = false): there is no pending step",
            ),
            _ => StatusAnswer::None("unknown fmi2StatusKind"),
        })
    }

    // ---- Model Exchange ------------------------------------------------------------------------

    /// The live model for a Model Exchange call allowed in `m`.
    fn me_model(
        &mut self,
        func: &str,
        m: u16,
    ) -> Result<&mut (dyn FmuModel + 'static), Fmi2Status> {
        self.require_me(func)?;
        self.allowed(func, m)?;
        self.built(func)
    }

    /// A hook the model lacks: refused, saying what (design §10.1).
    fn unsupported(&self, func: &str, u: Unsupported) -> Fmi2Status {
        self.refuse(func, &format!("not supported: {u}"))
    }

    /// fmi2EnterEventMode.
    pub fn enter_event_mode(&mut self) -> Fmi2Status {
        const F: &str = "fmi2EnterEventMode";
        if let Err(s) = self
            .require_me(F)
            .and_then(|_| self.allowed(F, mask::ENTER_EVENT))
        {
            return s;
        }
        self.logger.call(|| F.to_string());
        self.phase = Phase::EventMode;
        Fmi2Status::Ok
    }

    /// fmi2NewDiscreteStates.
    pub fn new_discrete_states(&mut self, info: &mut Fmi2EventInfo) -> Fmi2Status {
        const F: &str = "fmi2NewDiscreteStates";
        let event = match self.me_model(F, mask::NEW_DISCRETE) {
            Ok(m) => m
                .handle_event()
                .map(|e| e.map(|what| (what, m.time(Interface::ModelExchange)))),
            Err(s) => return s,
        };
        let event = match event {
            Ok(e) => e,
            Err(u) => return self.unsupported(F, u),
        };
        if let Some((what, t)) = event {
            self.logger.log(
                Fmi2Status::Ok,
                CAT_EVENTS,
                &format!("{F}: {what} at t = {t}"),
            );
        }
        *info = Fmi2EventInfo {
            new_discrete_states_needed: FMI2_FALSE,
            terminate_simulation: FMI2_FALSE,
            nominals_of_continuous_states_changed: FMI2_FALSE,
            values_of_continuous_states_changed: Fmi2Boolean::from(event.is_some()),
            next_event_time_defined: FMI2_FALSE,
            next_event_time: 0.0,
        };
        Fmi2Status::Ok
    }

    /// fmi2EnterContinuousTimeMode.
    pub fn enter_continuous_time_mode(&mut self) -> Fmi2Status {
        const F: &str = "fmi2EnterContinuousTimeMode";
        if let Err(s) = self
            .require_me(F)
            .and_then(|_| self.allowed(F, mask::ENTER_CT))
        {
            return s;
        }
        self.logger.call(|| F.to_string());
        self.phase = Phase::ContinuousTimeMode;
        Fmi2Status::Ok
    }

    /// fmi2CompletedIntegratorStep: never asks for an event (crossings are indicated).
    pub fn completed_integrator_step(&mut self) -> Result<(bool, bool), Fmi2Status> {
        const F: &str = "fmi2CompletedIntegratorStep";
        self.require_me(F)?;
        self.allowed(F, mask::COMPLETED_STEP)?;
        Ok((false, false))
    }

    /// fmi2SetTime.
    pub fn set_time(&mut self, t: f64) -> Fmi2Status {
        const F: &str = "fmi2SetTime";
        if !t.is_finite() {
            return self.fail(F, &format!("time = {t}: must be finite"));
        }
        let done = match self.me_model(F, mask::SET_TIME) {
            Ok(m) => m.set_time(t),
            Err(s) => return s,
        };
        match done {
            Ok(()) => Fmi2Status::Ok,
            Err(u) => self.unsupported(F, u),
        }
    }

    /// The number of continuous states the table declares.
    fn state_count(&self) -> usize {
        self.table.states().len()
    }

    /// A model without Model Exchange refuses ME functions before looking at their arguments.
    fn require_me_model(&self, func: &str) -> Check {
        if self.table.info.model_exchange {
            Ok(())
        } else {
            self.require_me(func)
        }
    }

    /// fmi2SetContinuousStates.
    pub fn set_continuous_states(&mut self, x: &[f64]) -> Fmi2Status {
        const F: &str = "fmi2SetContinuousStates";
        if let Err(s) = self.require_me_model(F) {
            return s;
        }
        let nx = self.state_count();
        if x.len() != nx {
            let name = self.table.info.name;
            return self.fail(
                F,
                &format!("nx = {}: {name} has {nx} continuous states", x.len()),
            );
        }
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return self.fail(F, &format!("x[{i}] = {}: states must be finite", x[i]));
        }
        let done = match self.me_model(F, mask::SET_STATES) {
            Ok(m) => m.set_continuous_states(x),
            Err(s) => return s,
        };
        match done {
            Ok(()) => Fmi2Status::Ok,
            Err(u) => self.unsupported(F, u),
        }
    }

    /// fmi2GetDerivatives / GetContinuousStates / GetNominalsOfContinuousStates /
    /// GetEventIndicators, by `what`; `out` must have the length the table declares.
    pub fn get_vector(&mut self, what: MeVector, out: &mut [f64]) -> Fmi2Status {
        let nx = self.state_count();
        let (f, m, n) = match what {
            MeVector::Derivatives => ("fmi2GetDerivatives", mask::GET_ME, nx),
            MeVector::States => ("fmi2GetContinuousStates", mask::GET_ME, nx),
            MeVector::Nominals => ("fmi2GetNominalsOfContinuousStates", mask::NOMINALS, nx),
            MeVector::EventIndicators => (
                "fmi2GetEventIndicators",
                mask::GET_ME,
                self.table.info.number_of_event_indicators,
            ),
        };
        if let Err(s) = self.require_me_model(f) {
            return s;
        }
        if out.len() != n {
            let name = self.table.info.name;
            return self.fail(f, &format!("size {} given, {name} has {n}", out.len()));
        }
        if what == MeVector::Nominals {
            if let Err(s) = self.require_me(f).and_then(|_| self.allowed(f, m)) {
                return s;
            }
            out.iter_mut().for_each(|v| *v = 1.0);
            return Fmi2Status::Ok;
        }
        let done = match self.me_model(f, m) {
            Ok(model) => match what {
                MeVector::Derivatives => model.derivatives(out),
                MeVector::States => model.continuous_states(out),
                _ => model.event_indicators(out),
            },
            Err(s) => return s,
        };
        match done {
            Ok(()) => Fmi2Status::Ok,
            Err(u) => self.unsupported(f, u),
        }
    }
}

/// Sets an input of the value's type.
fn set_input(m: &mut dyn FmuModel, id: u32, v: &ScalarValue) -> Result<(), Unsupported> {
    match v {
        ScalarValue::Real(x) => m.set_real_input(id, *x),
        ScalarValue::Integer(x) => m.set_integer_input(id, *x),
        ScalarValue::Boolean(x) => m.set_boolean_input(id, *x),
        ScalarValue::String(x) => m.set_string_input(id, x),
    }
}

/// The vectors of Model Exchange.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeVector {
    Derivatives,
    States,
    Nominals,
    EventIndicators,
}

/// Answer of a status query.
pub enum StatusAnswer {
    Real(f64),
    Boolean(bool),
    /// Not available, with the reason.
    None(&'static str),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resource_uris() {
        assert_eq!(
            resource_path("file:///tmp/a%20b/resources"),
            Some(PathBuf::from("/tmp/a b/resources"))
        );
        assert_eq!(resource_path("file:/tmp/x"), Some(PathBuf::from("/tmp/x")));
        assert_eq!(
            resource_path("file://localhost/tmp/x"),
            Some(PathBuf::from("/tmp/x"))
        );
        assert_eq!(resource_path("http://host/x"), None);
        assert_eq!(resource_path("file://otherhost/x"), None);
        assert_eq!(resource_path("file:///bad%2"), None);
    }
}
