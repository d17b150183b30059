//! A safe wrapper around one FMU instance. Calls return the FMU's status unchanged.

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::sync::{Arc, Mutex};

use super::api::{Api, CallbackFunctions, Component, Env, RawEventInfo, State, Str};
use super::{FmiError, Interface};

/// `fmi2Status`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
    Pending,
    /// A value outside the enumeration.
    Invalid(i32),
}

impl Status {
    pub fn from_raw(v: c_int) -> Status {
        match v {
            0 => Status::Ok,
            1 => Status::Warning,
            2 => Status::Discard,
            3 => Status::Error,
            4 => Status::Fatal,
            5 => Status::Pending,
            other => Status::Invalid(other),
        }
    }

    /// OK or Warning.
    pub fn is_ok(self) -> bool {
        matches!(self, Status::Ok | Status::Warning)
    }
}

/// One message from the FMU's logger.
#[derive(Debug, Clone, PartialEq)]
pub struct LogRecord {
    pub instance: String,
    pub status: Status,
    pub category: String,
    /// The format argument as given (quadform's FMUs always pass "%s").
    pub format: String,
    pub message: String,
}

/// What the logger's componentEnvironment points to.
struct Sink {
    records: Mutex<Vec<LogRecord>>,
    echo: bool,
}

unsafe fn text(p: Str) -> String {
    if p.is_null() {
        String::new()
    } else {
        CStr::from_ptr(p).to_string_lossy().into_owned()
    }
}

/// The logger given to FMUs. Declared with a fixed sixth argument: on the x86-64 and AArch64
/// System V ABIs (Linux) a variadic call passes its first variadic pointer where this function
/// reads it. It is only dereferenced when the format is exactly "%s".
unsafe extern "C" fn logger(
    env: Env,
    name: Str,
    status: c_int,
    category: Str,
    format: Str,
    arg: Str,
) {
    if env.is_null() {
        return;
    }
    let sink = &*(env as *const Sink);
    let fmt = text(format);
    let message = if fmt == "%s" { text(arg) } else { fmt.clone() };
    let rec = LogRecord {
        instance: text(name),
        status: Status::from_raw(status),
        category: text(category),
        format: fmt,
        message,
    };
    if sink.echo {
        eprintln!(
            "[{}] {:?} {}: {}",
            rec.instance, rec.status, rec.category, rec.message
        );
    }
    if let Ok(mut r) = sink.records.lock() {
        r.push(rec);
    }
}

unsafe extern "C" fn allocate(n: usize, size: usize) -> *mut c_void {
    libc_calloc(n, size)
}

unsafe extern "C" fn free(p: *mut c_void) {
    libc_free(p)
}

extern "C" {
    #[link_name = "calloc"]
    fn libc_calloc(n: usize, size: usize) -> *mut c_void;
    #[link_name = "free"]
    fn libc_free(p: *mut c_void);
}

/// `fmi2EventInfo`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EventInfo {
    pub new_discrete_states_needed: bool,
    pub terminate_simulation: bool,
    pub nominals_changed: bool,
    pub values_changed: bool,
    pub next_event_time: Option<f64>,
}

/// An FMUstate owned by the FMU; free it with [`Instance::free_state`].
#[derive(Debug)]
pub struct FmuState(State);

impl FmuState {
    pub fn as_ptr(&self) -> State {
        self.0
    }
}

/// One instance; fmi2FreeInstance runs on drop.
pub struct Instance {
    api: Arc<Api>,
    component: Component,
    pub interface: Interface,
    // Boxed so their addresses stay fixed: the FMU keeps pointers to both.
    sink: Box<Sink>,
    _callbacks: Box<CallbackFunctions>,
    strings: Vec<CString>,
}

// SAFETY: an FMI instance may be used from any thread as long as calls are not concurrent,
// which `&mut self` / `&self` on a non-Sync type ensures.
unsafe impl Send for Instance {}

macro_rules! call {
    ($self:ident, $f:ident $(, $a:expr)*) => {
        // SAFETY: the component is live (freed only on drop) and the arguments follow the
        // FMI signature.
        Status::from_raw(unsafe { ($self.api.$f)($self.component $(, $a)*) })
    };
}

impl Instance {
    /// fmi2Instantiate.
    pub fn new(
        api: Arc<Api>,
        name: &str,
        interface: Interface,
        guid: &str,
        resource_uri: Option<&str>,
        logging_on: bool,
    ) -> Result<Instance, FmiError> {
        let sink = Box::new(Sink {
            records: Mutex::new(Vec::new()),
            echo: std::env::var_os("QUADFORM_FMI_LOG").is_some(),
        });
        // SAFETY: see `logger`: the function reads one pointer-sized argument after the
        // format, which a "%s" call passes in the same register.
        let logger_ptr: unsafe extern "C" fn(Env, Str, c_int, Str, Str, ...) = unsafe {
            std::mem::transmute(logger as unsafe extern "C" fn(Env, Str, c_int, Str, Str, Str))
        };
        let callbacks = Box::new(CallbackFunctions {
            logger: Some(logger_ptr),
            allocate_memory: Some(allocate),
            free_memory: Some(free),
            step_finished: None,
            component_environment: &*sink as *const Sink as Env,
        });
        let cname = CString::new(name).map_err(|_| FmiError::Other("name contains NUL".into()))?;
        let cguid = CString::new(guid).map_err(|_| FmiError::Other("GUID contains NUL".into()))?;
        let curi = resource_uri
            .map(CString::new)
            .transpose()
            .map_err(|_| FmiError::Other("URI contains NUL".into()))?;
        // SAFETY: valid strings and callbacks that outlive the instance.
        let component = unsafe {
            (api.fmi2Instantiate)(
                cname.as_ptr(),
                interface.raw(),
                cguid.as_ptr(),
                curi.as_ref().map_or(std::ptr::null(), |c| c.as_ptr()),
                &*callbacks,
                0,
                c_int::from(logging_on),
            )
        };
        if component.is_null() {
            let log = sink
                .records
                .lock()
                .map(|r| {
                    r.iter()
                        .map(|l| format!(": {}", l.message))
                        .collect::<String>()
                })
                .unwrap_or_default();
            return Err(FmiError::Instantiate {
                name: name.to_string(),
                log,
            });
        }
        Ok(Instance {
            api,
            component,
            interface,
            sink,
            _callbacks: callbacks,
            strings: Vec::new(),
        })
    }

    /// The raw function table and component, for calls this wrapper does not offer.
    pub fn raw(&self) -> (&Api, Component) {
        (&self.api, self.component)
    }

    /// Messages logged so far.
    pub fn logs(&self) -> Vec<LogRecord> {
        self.sink
            .records
            .lock()
            .map(|r| r.clone())
            .unwrap_or_default()
    }

    /// Forgets the messages logged so far.
    pub fn clear_logs(&self) {
        if let Ok(mut r) = self.sink.records.lock() {
            r.clear();
        }
    }

    /// Turns a status into a `Result` naming the function and the last log messages.
    pub fn check(&self, function: &'static str, status: Status) -> Result<Status, FmiError> {
        if status.is_ok() {
            Ok(status)
        } else {
            let log = self
                .logs()
                .iter()
                .rev()
                .take(3)
                .map(|l| format!(": {}", l.message))
                .collect();
            Err(FmiError::Call {
                function,
                status,
                log,
            })
        }
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Status {
        let cs: Vec<CString> = categories
            .iter()
            .map(|c| CString::new(*c).unwrap_or_default())
            .collect();
        let ptrs: Vec<Str> = cs.iter().map(|c| c.as_ptr()).collect();
        call!(
            self,
            fmi2SetDebugLogging,
            c_int::from(on),
            ptrs.len(),
            ptrs.as_ptr()
        )
    }

    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Status {
        call!(
            self,
            fmi2SetupExperiment,
            c_int::from(tolerance.is_some()),
            tolerance.unwrap_or(0.0),
            start,
            c_int::from(stop.is_some()),
            stop.unwrap_or(0.0)
        )
    }

    pub fn enter_initialization_mode(&mut self) -> Status {
        call!(self, fmi2EnterInitializationMode)
    }

    pub fn exit_initialization_mode(&mut self) -> Status {
        call!(self, fmi2ExitInitializationMode)
    }

    pub fn terminate(&mut self) -> Status {
        call!(self, fmi2Terminate)
    }

    pub fn reset(&mut self) -> Status {
        call!(self, fmi2Reset)
    }

    pub fn get_real(&mut self, vr: &[u32], out: &mut [f64]) -> Status {
        assert_eq!(vr.len(), out.len());
        call!(self, fmi2GetReal, vr.as_ptr(), vr.len(), out.as_mut_ptr())
    }

    /// fmi2GetDirectionalDerivative: `dv_unknown` = ∂unknown/∂known · `dv_known`.
    pub fn get_directional_derivative(
        &mut self,
        unknown: &[u32],
        known: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Status {
        assert_eq!(known.len(), dv_known.len());
        assert_eq!(unknown.len(), dv_unknown.len());
        call!(
            self,
            fmi2GetDirectionalDerivative,
            unknown.as_ptr(),
            unknown.len(),
            known.as_ptr(),
            known.len(),
            dv_known.as_ptr(),
            dv_unknown.as_mut_ptr()
        )
    }

    pub fn get_integer(&mut self, vr: &[u32], out: &mut [i32]) -> Status {
        assert_eq!(vr.len(), out.len());
        call!(
            self,
            fmi2GetInteger,
            vr.as_ptr(),
            vr.len(),
            out.as_mut_ptr()
        )
    }

    pub fn get_boolean(&mut self, vr: &[u32], out: &mut [bool]) -> Status {
        assert_eq!(vr.len(), out.len());
        let mut raw = vec![0 as c_int; vr.len()];
        let s = call!(
            self,
            fmi2GetBoolean,
            vr.as_ptr(),
            vr.len(),
            raw.as_mut_ptr()
        );
        for (o, r) in out.iter_mut().zip(raw) {
            *o = r != 0;
        }
        s
    }

    pub fn get_string(&mut self, vr: &[u32]) -> (Status, Vec<String>) {
        let mut raw: Vec<Str> = vec![std::ptr::null(); vr.len()];
        let s = call!(self, fmi2GetString, vr.as_ptr(), vr.len(), raw.as_mut_ptr());
        // SAFETY: on success the FMU returned valid strings, copied at once.
        let out = raw.iter().map(|&p| unsafe { text(p) }).collect();
        (s, out)
    }

    pub fn set_real(&mut self, vr: &[u32], v: &[f64]) -> Status {
        assert_eq!(vr.len(), v.len());
        call!(self, fmi2SetReal, vr.as_ptr(), vr.len(), v.as_ptr())
    }

    pub fn set_integer(&mut self, vr: &[u32], v: &[i32]) -> Status {
        assert_eq!(vr.len(), v.len());
        call!(self, fmi2SetInteger, vr.as_ptr(), vr.len(), v.as_ptr())
    }

    pub fn set_boolean(&mut self, vr: &[u32], v: &[bool]) -> Status {
        assert_eq!(vr.len(), v.len());
        let raw: Vec<c_int> = v.iter().map(|&b| c_int::from(b)).collect();
        call!(self, fmi2SetBoolean, vr.as_ptr(), vr.len(), raw.as_ptr())
    }

    pub fn set_string(&mut self, vr: &[u32], v: &[&str]) -> Status {
        assert_eq!(vr.len(), v.len());
        self.strings = v
            .iter()
            .map(|s| CString::new(*s).unwrap_or_default())
            .collect();
        let ptrs: Vec<*const c_char> = self.strings.iter().map(|c| c.as_ptr()).collect();
        call!(self, fmi2SetString, vr.as_ptr(), vr.len(), ptrs.as_ptr())
    }

    // ---- FMU state ----

    /// fmi2GetFMUstate into a new state.
    pub fn get_state(&mut self) -> (Status, Option<FmuState>) {
        let mut p: State = std::ptr::null_mut();
        let s = call!(self, fmi2GetFMUstate, &mut p);
        (s, (!p.is_null()).then_some(FmuState(p)))
    }

    /// fmi2GetFMUstate reusing an existing state.
    pub fn update_state(&mut self, state: &mut FmuState) -> Status {
        call!(self, fmi2GetFMUstate, &mut state.0)
    }

    pub fn set_state(&mut self, state: &FmuState) -> Status {
        call!(self, fmi2SetFMUstate, state.0)
    }

    pub fn free_state(&mut self, mut state: FmuState) -> Status {
        call!(self, fmi2FreeFMUstate, &mut state.0)
    }

    /// fmi2SerializedFMUstateSize + fmi2SerializeFMUstate.
    pub fn serialize_state(&mut self, state: &FmuState) -> (Status, Vec<u8>) {
        let mut size = 0usize;
        let s = call!(self, fmi2SerializedFMUstateSize, state.0, &mut size);
        if !s.is_ok() {
            return (s, Vec::new());
        }
        let mut buf = vec![0u8; size];
        let s = call!(
            self,
            fmi2SerializeFMUstate,
            state.0,
            buf.as_mut_ptr() as *mut c_char,
            size
        );
        (s, buf)
    }

    pub fn deserialize_state(&mut self, bytes: &[u8]) -> (Status, Option<FmuState>) {
        let mut p: State = std::ptr::null_mut();
        let s = call!(
            self,
            fmi2DeSerializeFMUstate,
            bytes.as_ptr() as *const c_char,
            bytes.len(),
            &mut p
        );
        (s, (!p.is_null()).then_some(FmuState(p)))
    }

    // ---- Co-Simulation ----

    pub fn do_step(&mut self, t: f64, h: f64, no_set_prior: bool) -> Status {
        call!(self, fmi2DoStep, t, h, c_int::from(no_set_prior))
    }

    /// fmi2GetRealStatus.
    pub fn real_status(&mut self, kind: i32) -> (Status, f64) {
        let mut v = f64::NAN;
        let s = call!(self, fmi2GetRealStatus, kind, &mut v);
        (s, v)
    }

    /// fmi2GetBooleanStatus.
    pub fn boolean_status(&mut self, kind: i32) -> (Status, bool) {
        let mut v: c_int = 0;
        let s = call!(self, fmi2GetBooleanStatus, kind, &mut v);
        (s, v != 0)
    }

    // ---- Model Exchange ----

    pub fn enter_event_mode(&mut self) -> Status {
        call!(self, fmi2EnterEventMode)
    }

    pub fn new_discrete_states(&mut self) -> (Status, EventInfo) {
        let mut raw = RawEventInfo::default();
        let s = call!(self, fmi2NewDiscreteStates, &mut raw);
        (
            s,
            EventInfo {
                new_discrete_states_needed: raw.new_discrete_states_needed != 0,
                terminate_simulation: raw.terminate_simulation != 0,
                nominals_changed: raw.nominals_of_continuous_states_changed != 0,
                values_changed: raw.values_of_continuous_states_changed != 0,
                next_event_time: (raw.next_event_time_defined != 0).then_some(raw.next_event_time),
            },
        )
    }

    pub fn enter_continuous_time_mode(&mut self) -> Status {
        call!(self, fmi2EnterContinuousTimeMode)
    }

    /// fmi2CompletedIntegratorStep: (status, enterEventMode, terminateSimulation).
    pub fn completed_integrator_step(&mut self) -> (Status, bool, bool) {
        let (mut e, mut t): (c_int, c_int) = (0, 0);
        let s = call!(self, fmi2CompletedIntegratorStep, 1, &mut e, &mut t);
        (s, e != 0, t != 0)
    }

    pub fn set_time(&mut self, t: f64) -> Status {
        call!(self, fmi2SetTime, t)
    }

    pub fn set_continuous_states(&mut self, x: &[f64]) -> Status {
        call!(self, fmi2SetContinuousStates, x.as_ptr(), x.len())
    }

    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> Status {
        call!(self, fmi2GetDerivatives, dx.as_mut_ptr(), dx.len())
    }

    pub fn get_event_indicators(&mut self, z: &mut [f64]) -> Status {
        call!(self, fmi2GetEventIndicators, z.as_mut_ptr(), z.len())
    }

    pub fn get_continuous_states(&mut self, x: &mut [f64]) -> Status {
        call!(self, fmi2GetContinuousStates, x.as_mut_ptr(), x.len())
    }

    pub fn get_nominals(&mut self, x: &mut [f64]) -> Status {
        call!(
            self,
            fmi2GetNominalsOfContinuousStates,
            x.as_mut_ptr(),
            x.len()
        )
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: the component is live and freed exactly once.
        unsafe { (self.api.fmi2FreeInstance)(self.component) };
    }
}
