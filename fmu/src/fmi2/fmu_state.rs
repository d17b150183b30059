//! Getting, setting and serialising the complete FMU state (FMI 2.0 §2.1.8).

use super::guard::{null_arg, slice, with};
use crate::ffi::*;
use crate::instance::mask;
use crate::state::{self, StateBox, LIVE_MAGIC};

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
