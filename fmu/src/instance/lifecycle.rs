//! Creation, set-up, initialisation, termination and reset (FMI 2.0 §2.1.5, §2.1.6).

use std::ffi::CStr;

use super::phase::{mask, Phase};
use super::resources::{read_start, resource_path};
use super::ModelInstance;
use crate::ffi::*;
use crate::logging::*;
use crate::registry;
use crate::runtime::Interface;
use crate::variables::{VarType, MAX_STEP};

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
        // Every FMU of this library keeps its start values in resources/start.toml (design
        // §10.1): without them an instance would run other values than the ones it declares.
        if resource_location.is_null() {
            return fail(
                "fmuResourceLocation is NULL: this FMU's start values live in resources/start.toml, so it needs the URI of the unpacked FMU's resources directory (FMI 2.0: a file:// URI)",
            );
        }
        let Ok(uri) = CStr::from_ptr(resource_location).to_str() else {
            return fail("fmuResourceLocation is not UTF-8");
        };
        let Some(resource_dir) = resource_path(uri) else {
            return fail(&format!(
                "fmuResourceLocation '{uri}' is not a local file URI (file:///path/to/resources): the start values in resources/start.toml cannot be read"
            ));
        };
        let (start, start_path) = match read_start(&resource_dir) {
            Ok(s) => s,
            Err(e) => return fail(&e),
        };
        let (model, found) = match registry::find(guid, Some(&start)) {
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
        let max_step_at = table.position(MAX_STEP);
        if let Some(i) = max_step_at {
            let limit = table.vars[i].start.as_ref().and_then(|v| v.as_real());
            if !limit.is_some_and(|x| x.is_finite() && x > 0.0) {
                return fail(&format!(
                    "start.toml: {MAX_STEP} must be a positive, finite number of seconds"
                ));
            }
        }
        let guid = table.guid();
        let start_values = table.start_values();
        let n = start_values.len();
        let inst = ModelInstance {
            handle: 0,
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
            max_step_at,
            real_access: table
                .vars
                .iter()
                .map(|v| (v.ty == VarType::Real).then_some(v.access))
                .collect(),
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
                start_path.display()
            ),
        );
        Some(Box::new(inst))
    }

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
}
