//! Getting, setting and serialising the complete FMU state (FMI 2.0 §2.1.8). FMU states live
//! in the registry of [`super::handles`]: a state argument is looked up there, with the model
//! it must belong to, before it is used (design §10.1, §10.4).

use super::guard::{null_arg, slice, with};
use super::handles::{self, StateProblem};
use crate::ffi::*;
use crate::instance::{mask, ModelInstance};
use crate::state;

/// The refusal of a state argument that is no live state of this instance's model.
fn bad_state(inst: &mut ModelInstance, func: &str, what: &str, p: StateProblem) -> Fmi2Status {
    inst.fail(func, &format!("{what} is {p}"))
}

/// Stores `saved` in the state `*s` names: a new state when `*s` is NULL, else the live state
/// of this model it names (FMI 2.0: a non-NULL `*FMUstate` is one to reuse).
unsafe fn store(
    inst: &mut ModelInstance,
    func: &str,
    s: *mut Fmi2FmuState,
    saved: crate::instance::fmu_state::SavedInstance,
) -> Fmi2Status {
    if (*s).is_null() {
        let h = handles::add_state(inst.handle, inst.model, saved);
        if h.is_null() {
            return inst.fail(func, handles::EXHAUSTED);
        }
        *s = h;
        return Fmi2Status::Ok;
    }
    match handles::replace_state(*s, inst.model, saved) {
        Ok(()) => Fmi2Status::Ok,
        Err(p) => bad_state(inst, func, "*FMUstate (the state to reuse)", p),
    }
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
        store(inst, F, s, saved)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: Fmi2Component, s: Fmi2FmuState) -> Fmi2Status {
    const F: &str = "fmi2SetFMUstate";
    with(c, F, |inst| {
        if let Err(st) = inst.allowed(F, mask::ANY) {
            return st;
        }
        if s.is_null() {
            return inst.fail(F, "FMUstate is NULL");
        }
        match handles::state(s, inst.model) {
            Ok(saved) => inst.restore(F, &saved),
            Err(p) => bad_state(inst, F, "FMUstate", p),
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
        // FMI 2.0: a null pointer is ignored.
        if s.is_null() || (*s).is_null() {
            return Fmi2Status::Ok;
        }
        match handles::remove_state(*s, inst.model) {
            Ok(()) => {
                *s = std::ptr::null_mut();
                Fmi2Status::Ok
            }
            Err(p) => bad_state(inst, F, "FMUstate", p),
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
        let saved = match handles::state(s, inst.model) {
            Ok(saved) => saved,
            Err(p) => return bad_state(inst, F, "FMUstate", p),
        };
        if size.is_null() {
            return inst.fail(F, "size pointer is NULL");
        }
        match state::serialize(&saved, &inst.guid) {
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
        let saved = match handles::state(s, inst.model) {
            Ok(saved) => saved,
            Err(p) => return bad_state(inst, F, "FMUstate", p),
        };
        let bytes = match state::serialize(&saved, &inst.guid) {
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
                store(inst, F, s, st)
            }
            Err(e) => inst.fail(F, &e.to_string()),
        }
    })
}
