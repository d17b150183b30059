//! The Model Exchange functions (FMI 2.0 §3.2) and fmi2GetDirectionalDerivative (§2.1.9,
//! provided for Model Exchange only).

use super::guard::{null_arg, slice, slice_mut, with};
use crate::ffi::*;
use crate::instance::model_exchange::MeVector;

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

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: Fmi2Component,
    unknown: *const Fmi2ValueReference,
    n_unknown: usize,
    known: *const Fmi2ValueReference,
    n_known: usize,
    dv_known: *const Fmi2Real,
    dv_unknown: *mut Fmi2Real,
) -> Fmi2Status {
    const F: &str = "fmi2GetDirectionalDerivative";
    with(c, F, |inst| {
        match (
            slice(unknown, n_unknown),
            slice(known, n_known),
            slice(dv_known, n_known),
            slice_mut(dv_unknown, n_unknown),
        ) {
            (Some(u), Some(k), Some(dk), Some(du)) => inst.directional_derivative(u, k, dk, du),
            _ => null_arg(inst, F),
        }
    })
}
