//! The Co-Simulation functions (FMI 2.0 §4.2).

use super::guard::with;
use crate::ffi::*;
use crate::instance::co_simulation::StatusAnswer;
use crate::logging::CAT_DISCARD;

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
                        CAT_DISCARD,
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
