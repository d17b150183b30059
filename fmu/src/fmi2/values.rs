//! Getting and setting variable values (FMI 2.0 §2.1.7).

use std::ffi::CStr;

use super::guard::{null_arg, slice, slice_mut, with};
use crate::ffi::*;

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
