//! The exported FMI 2.0 functions: thin `extern "C"` shims. Every entry point checks its
//! pointers, runs inside `catch_unwind` (no panic crosses the FFI) and delegates to
//! [`ModelInstance`].
#![allow(non_snake_case, clippy::missing_safety_doc)]

use std::any::Any;
use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::ffi::*;
use crate::instance::{mask, MeVector, ModelInstance, StatusAnswer};
use crate::state::{self, StateBox, LIVE_MAGIC};

/// Magic of a live instance handle.
const INSTANCE_MAGIC: u64 = 0x5146_4d55_494e_5354;

/// What `fmi2Component` points to.
#[repr(C)]
struct Handle {
    magic: u64,
    inst: ModelInstance,
}

fn panic_text(p: &(dyn Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".into()
    }
}

/// Runs `f` on the instance behind `c`; NULL or foreign handles give fmi2Error, a panic is
/// caught, logged and leaves the instance in the Error state.
unsafe fn with(
    c: Fmi2Component,
    func: &str,
    f: impl FnOnce(&mut ModelInstance) -> Fmi2Status,
) -> Fmi2Status {
    if c.is_null() {
        return Fmi2Status::Error;
    }
    let h = c as *mut Handle;
    if (*h).magic != INSTANCE_MAGIC {
        return Fmi2Status::Error;
    }
    let inst: *mut ModelInstance = &mut (*h).inst;
    match catch_unwind(AssertUnwindSafe(|| f(&mut *inst))) {
        Ok(s) => s,
        Err(p) => {
            let text = panic_text(&*p);
            let _ = catch_unwind(AssertUnwindSafe(|| {
                (*inst).fail(func, &format!("internal error (please report): {text}"))
            }));
            Fmi2Status::Error
        }
    }
}

/// Reads `n` elements at `p` (NULL allowed only when `n` = 0).
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        Some(std::slice::from_raw_parts(p, n))
    }
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        Some(std::slice::from_raw_parts_mut(p, n))
    }
}

fn null_arg(inst: &mut ModelInstance, func: &str) -> Fmi2Status {
    inst.fail(func, "NULL array argument with a nonzero size")
}

// ---- common ----------------------------------------------------------------------------------

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: Fmi2String,
    fmu_type: Fmi2TypeRaw,
    guid: Fmi2String,
    resource_location: Fmi2String,
    functions: *const Fmi2CallbackFunctions,
    _visible: Fmi2Boolean,
    logging_on: Fmi2Boolean,
) -> Fmi2Component {
    let r = catch_unwind(|| {
        ModelInstance::instantiate(
            instance_name,
            fmu_type,
            guid,
            resource_location,
            functions,
            logging_on,
        )
    });
    match r {
        Ok(Some(inst)) => Box::into_raw(Box::new(Handle {
            magic: INSTANCE_MAGIC,
            inst: *inst,
        })) as Fmi2Component,
        _ => std::ptr::null_mut(),
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: Fmi2Component) {
    if c.is_null() {
        return;
    }
    let h = c as *mut Handle;
    if (*h).magic != INSTANCE_MAGIC {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        (*h).inst.logger.call(|| "fmi2FreeInstance".to_string());
        (*h).magic = 0;
        drop(Box::from_raw(h));
    }));
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: Fmi2Component,
    logging_on: Fmi2Boolean,
    n: usize,
    categories: *const Fmi2String,
) -> Fmi2Status {
    with(c, "fmi2SetDebugLogging", |inst| {
        let Some(cats) = slice(categories, n) else {
            return null_arg(inst, "fmi2SetDebugLogging");
        };
        let mut names = Vec::with_capacity(n);
        for &p in cats {
            if p.is_null() {
                return inst.fail("fmi2SetDebugLogging", "a category is NULL");
            }
            names.push(CStr::from_ptr(p).to_string_lossy().into_owned());
        }
        inst.set_debug_logging(logging_on != FMI2_FALSE, &names)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: Fmi2Component,
    tolerance_defined: Fmi2Boolean,
    tolerance: Fmi2Real,
    start_time: Fmi2Real,
    stop_time_defined: Fmi2Boolean,
    stop_time: Fmi2Real,
) -> Fmi2Status {
    with(c, "fmi2SetupExperiment", |inst| {
        inst.setup_experiment(
            (tolerance_defined != FMI2_FALSE).then_some(tolerance),
            start_time,
            (stop_time_defined != FMI2_FALSE).then_some(stop_time),
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: Fmi2Component) -> Fmi2Status {
    with(c, "fmi2EnterInitializationMode", |i| {
        i.enter_initialization_mode()
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: Fmi2Component) -> Fmi2Status {
    with(c, "fmi2ExitInitializationMode", |i| {
        i.exit_initialization_mode()
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: Fmi2Component) -> Fmi2Status {
    with(c, "fmi2Terminate", |i| i.terminate())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: Fmi2Component) -> Fmi2Status {
    with(c, "fmi2Reset", |i| i.reset())
}

// ---- getters and setters -----------------------------------------------------------------------

macro_rules! getter {
    ($name:ident, $t:ty, $method:ident) => {
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: Fmi2Component,
            vr: *const Fmi2ValueReference,
            nvr: usize,
            value: *mut $t,
        ) -> Fmi2Status {
            with(c, stringify!($name), |inst| {
                match (slice(vr, nvr), slice_mut(value, nvr)) {
                    (Some(vr), Some(out)) => inst.$method(vr, out),
                    _ => null_arg(inst, stringify!($name)),
                }
            })
        }
    };
}

getter!(fmi2GetReal, Fmi2Real, get_real);
getter!(fmi2GetInteger, Fmi2Integer, get_integer);
getter!(fmi2GetBoolean, Fmi2Boolean, get_boolean);
getter!(fmi2GetString, Fmi2String, get_string);

macro_rules! setter {
    ($name:ident, $t:ty, $method:ident) => {
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: Fmi2Component,
            vr: *const Fmi2ValueReference,
            nvr: usize,
            value: *const $t,
        ) -> Fmi2Status {
            with(c, stringify!($name), |inst| {
                match (slice(vr, nvr), slice(value, nvr)) {
                    (Some(vr), Some(v)) => inst.$method(vr, v),
                    _ => null_arg(inst, stringify!($name)),
                }
            })
        }
    };
}

setter!(fmi2SetReal, Fmi2Real, set_real);
setter!(fmi2SetInteger, Fmi2Integer, set_integer);
setter!(fmi2SetBoolean, Fmi2Boolean, set_boolean);

#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const Fmi2String,
) -> Fmi2Status {
    with(c, "fmi2SetString", |inst| {
        match (slice(vr, nvr), slice(value, nvr)) {
            (Some(vr), Some(v)) => {
                let strings: Vec<Option<String>> = v
                    .iter()
                    .map(|&p| {
                        if p.is_null() {
                            None
                        } else {
                            CStr::from_ptr(p).to_str().ok().map(str::to_owned)
                        }
                    })
                    .collect();
                inst.set_string(vr, &strings)
            }
            _ => null_arg(inst, "fmi2SetString"),
        }
    })
}

// ---- FMU state ---------------------------------------------------------------------------------

/// The live state behind an FMUstate pointer, if it is one of ours.
unsafe fn live_state<'a>(p: Fmi2FmuState) -> Option<&'a mut StateBox> {
    if p.is_null() {
        return None;
    }
    let b = p as *mut StateBox;
    ((*b).magic == LIVE_MAGIC).then(|| &mut *b)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: Fmi2Component, s: *mut Fmi2FmuState) -> Fmi2Status {
    const F: &str = "fmi2GetFMUstate";
    with(c, F, |inst| {
        if let Err(st) = inst.allowed(F, mask::ANY) {
            return st;
        }
        if s.is_null() {
            return inst.fail(F, "FMUstate pointer is NULL");
        }
        let saved = inst.save();
        match live_state(*s) {
            Some(b) => b.state = saved,
            None => {
                *s = Box::into_raw(Box::new(StateBox {
                    magic: LIVE_MAGIC,
                    state: saved,
                })) as Fmi2FmuState
            }
        }
        Fmi2Status::Ok
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: Fmi2Component, s: Fmi2FmuState) -> Fmi2Status {
    const F: &str = "fmi2SetFMUstate";
    with(c, F, |inst| {
        if let Err(st) = inst.allowed(F, mask::ANY) {
            return st;
        }
        match live_state(s) {
            Some(b) => {
                let saved = b.state.clone();
                inst.restore(F, &saved)
            }
            None => inst.fail(F, "FMUstate is NULL or was not made by this FMU"),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: Fmi2Component, s: *mut Fmi2FmuState) -> Fmi2Status {
    const F: &str = "fmi2FreeFMUstate";
    with(c, F, |inst| {
        if let Err(st) = inst.allowed(F, mask::ANY) {
            return st;
        }
        if s.is_null() || (*s).is_null() {
            return Fmi2Status::Ok;
        }
        match live_state(*s) {
            Some(b) => {
                b.magic = 0;
                drop(Box::from_raw(b as *mut StateBox));
                *s = std::ptr::null_mut();
                Fmi2Status::Ok
            }
            None => inst.fail(F, "FMUstate was not made by this FMU"),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: Fmi2Component,
    s: Fmi2FmuState,
    size: *mut usize,
) -> Fmi2Status {
    const F: &str = "fmi2SerializedFMUstateSize";
    with(c, F, |inst| {
        if let Err(st) = inst.allowed(F, mask::ANY) {
            return st;
        }
        let Some(b) = live_state(s) else {
            return inst.fail(F, "FMUstate is NULL or was not made by this FMU");
        };
        if size.is_null() {
            return inst.fail(F, "size pointer is NULL");
        }
        match state::serialize(&b.state, &inst.guid) {
            Ok(bytes) => {
                *size = bytes.len();
                Fmi2Status::Ok
            }
            Err(e) => inst.fail(F, &e.to_string()),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: Fmi2Component,
    s: Fmi2FmuState,
    out: *mut Fmi2Byte,
    size: usize,
) -> Fmi2Status {
    const F: &str = "fmi2SerializeFMUstate";
    with(c, F, |inst| {
        if let Err(st) = inst.allowed(F, mask::ANY) {
            return st;
        }
        let Some(b) = live_state(s) else {
            return inst.fail(F, "FMUstate is NULL or was not made by this FMU");
        };
        let bytes = match state::serialize(&b.state, &inst.guid) {
            Ok(v) => v,
            Err(e) => return inst.fail(F, &e.to_string()),
        };
        if size < bytes.len() || out.is_null() {
            return inst.fail(
                F,
                &format!(
                    "buffer of {size} bytes given, {} needed (fmi2SerializedFMUstateSize)",
                    bytes.len()
                ),
            );
        }
        std::ptr::copy_nonoverlapping(bytes.as_ptr(), out as *mut u8, bytes.len());
        Fmi2Status::Ok
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: Fmi2Component,
    bytes: *const Fmi2Byte,
    size: usize,
    s: *mut Fmi2FmuState,
) -> Fmi2Status {
    const F: &str = "fmi2DeSerializeFMUstate";
    with(c, F, |inst| {
        if let Err(st) = inst.allowed(F, mask::ANY) {
            return st;
        }
        if s.is_null() {
            return inst.fail(F, "FMUstate pointer is NULL");
        }
        let Some(data) = slice(bytes as *const u8, size) else {
            return null_arg(inst, F);
        };
        match state::deserialize(data, &inst.guid) {
            Ok(st) => {
                if st.model != inst.model || st.values.len() != inst.table.vars.len() {
                    return inst.fail(F, "the serialized state does not belong to this model");
                }
                match live_state(*s) {
                    Some(b) => b.state = st,
                    None => {
                        *s = Box::into_raw(Box::new(StateBox {
                            magic: LIVE_MAGIC,
                            state: st,
                        })) as Fmi2FmuState
                    }
                }
                Fmi2Status::Ok
            }
            Err(e) => inst.fail(F, &e.to_string()),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: Fmi2Component,
    _unknown: *const Fmi2ValueReference,
    _n_unknown: usize,
    _known: *const Fmi2ValueReference,
    _n_known: usize,
    _dv_known: *const Fmi2Real,
    _dv_unknown: *mut Fmi2Real,
) -> Fmi2Status {
    const F: &str = "fmi2GetDirectionalDerivative";
    with(c, F, |inst| {
        inst.refuse(
            F,
            "not supported: this FMU declares providesDirectionalDerivative = false",
        )
    })
}

// ---- Model Exchange ----------------------------------------------------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterEventMode(c: Fmi2Component) -> Fmi2Status {
    with(c, "fmi2EnterEventMode", |i| i.enter_event_mode())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2NewDiscreteStates(
    c: Fmi2Component,
    info: *mut Fmi2EventInfo,
) -> Fmi2Status {
    with(c, "fmi2NewDiscreteStates", |inst| {
        if info.is_null() {
            return inst.fail("fmi2NewDiscreteStates", "eventInfo is NULL");
        }
        inst.new_discrete_states(&mut *info)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: Fmi2Component) -> Fmi2Status {
    with(c, "fmi2EnterContinuousTimeMode", |i| {
        i.enter_continuous_time_mode()
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
    c: Fmi2Component,
    _no_set_prior: Fmi2Boolean,
    enter_event_mode: *mut Fmi2Boolean,
    terminate: *mut Fmi2Boolean,
) -> Fmi2Status {
    const F: &str = "fmi2CompletedIntegratorStep";
    with(c, F, |inst| {
        if enter_event_mode.is_null() || terminate.is_null() {
            return inst.fail(F, "an output pointer is NULL");
        }
        match inst.completed_integrator_step() {
            Ok((e, t)) => {
                *enter_event_mode = Fmi2Boolean::from(e);
                *terminate = Fmi2Boolean::from(t);
                Fmi2Status::Ok
            }
            Err(s) => s,
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetTime(c: Fmi2Component, t: Fmi2Real) -> Fmi2Status {
    with(c, "fmi2SetTime", |i| i.set_time(t))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetContinuousStates(
    c: Fmi2Component,
    x: *const Fmi2Real,
    nx: usize,
) -> Fmi2Status {
    with(c, "fmi2SetContinuousStates", |inst| match slice(x, nx) {
        Some(x) => inst.set_continuous_states(x),
        None => null_arg(inst, "fmi2SetContinuousStates"),
    })
}

macro_rules! me_vector {
    ($name:ident, $what:expr) => {
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: Fmi2Component,
            out: *mut Fmi2Real,
            n: usize,
        ) -> Fmi2Status {
            with(c, stringify!($name), |inst| match slice_mut(out, n) {
                Some(out) => inst.get_vector($what, out),
                None => null_arg(inst, stringify!($name)),
            })
        }
    };
}

me_vector!(fmi2GetDerivatives, MeVector::Derivatives);
me_vector!(fmi2GetEventIndicators, MeVector::EventIndicators);
me_vector!(fmi2GetContinuousStates, MeVector::States);
me_vector!(fmi2GetNominalsOfContinuousStates, MeVector::Nominals);

// ---- Co-Simulation -----------------------------------------------------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: Fmi2Component,
    _vr: *const Fmi2ValueReference,
    _nvr: usize,
    _order: *const Fmi2Integer,
    _value: *const Fmi2Real,
) -> Fmi2Status {
    const F: &str = "fmi2SetRealInputDerivatives";
    with(c, F, |inst| {
        inst.refuse(F, "not supported: this FMU declares canInterpolateInputs = false (inputs are held over a step)")
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: Fmi2Component,
    _vr: *const Fmi2ValueReference,
    _nvr: usize,
    _order: *const Fmi2Integer,
    _value: *mut Fmi2Real,
) -> Fmi2Status {
    const F: &str = "fmi2GetRealOutputDerivatives";
    with(c, F, |inst| {
        inst.refuse(
            F,
            "not supported: this FMU declares maxOutputDerivativeOrder = 0",
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: Fmi2Component,
    current_communication_point: Fmi2Real,
    communication_step_size: Fmi2Real,
    _no_set_prior: Fmi2Boolean,
) -> Fmi2Status {
    with(c, "fmi2DoStep", |i| {
        i.do_step(current_communication_point, communication_step_size)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: Fmi2Component) -> Fmi2Status {
    const F: &str = "fmi2CancelStep";
    with(c, F, |inst| {
        inst.refuse(F, "not supported: fmi2DoStep is synchronous (canRunAsynchronuously = false), there is never a step to cancel")
    })
}

/// Shared body of the five status queries.
unsafe fn status<T>(
    c: Fmi2Component,
    func: &'static str,
    kind: Fmi2StatusKindRaw,
    out: *mut T,
    pick: impl FnOnce(StatusAnswer) -> Result<T, &'static str>,
) -> Fmi2Status {
    with(c, func, |inst| {
        if out.is_null() {
            return inst.fail(func, "value pointer is NULL");
        }
        match inst.status_query(func, kind) {
            Err(s) => s,
            Ok(ans) => match pick(ans) {
                Ok(v) => {
                    *out = v;
                    Fmi2Status::Ok
                }
                Err(why) => {
                    inst.logger.log(
                        Fmi2Status::Discard,
                        crate::logging::CAT_DISCARD,
                        &format!("{func}: status kind {kind} not available: {why}"),
                    );
                    Fmi2Status::Discard
                }
            },
        }
    })
}

const WRONG_TYPE: &str = "this status kind is not of this type (fmi2LastSuccessfulTime is Real, fmi2Terminated is Boolean)";

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: Fmi2Component,
    kind: Fmi2StatusKindRaw,
    value: *mut Fmi2Status,
) -> Fmi2Status {
    status(c, "fmi2GetStatus", kind, value, |a| match a {
        StatusAnswer::None(why) => Err(why),
        _ => Err(WRONG_TYPE),
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: Fmi2Component,
    kind: Fmi2StatusKindRaw,
    value: *mut Fmi2Real,
) -> Fmi2Status {
    status(c, "fmi2GetRealStatus", kind, value, |a| match a {
        StatusAnswer::Real(v) => Ok(v),
        StatusAnswer::None(why) => Err(why),
        _ => Err(WRONG_TYPE),
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: Fmi2Component,
    kind: Fmi2StatusKindRaw,
    value: *mut Fmi2Integer,
) -> Fmi2Status {
    status(c, "fmi2GetIntegerStatus", kind, value, |a| match a {
        StatusAnswer::None(why) => Err(why),
        _ => Err(WRONG_TYPE),
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: Fmi2Component,
    kind: Fmi2StatusKindRaw,
    value: *mut Fmi2Boolean,
) -> Fmi2Status {
    status(c, "fmi2GetBooleanStatus", kind, value, |a| match a {
        StatusAnswer::Boolean(v) => Ok(Fmi2Boolean::from(v)),
        StatusAnswer::None(why) => Err(why),
        _ => Err(WRONG_TYPE),
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: Fmi2Component,
    kind: Fmi2StatusKindRaw,
    value: *mut Fmi2String,
) -> Fmi2Status {
    status(c, "fmi2GetStringStatus", kind, value, |a| match a {
        StatusAnswer::None(why) => Err(why),
        _ => Err(WRONG_TYPE),
    })
}
