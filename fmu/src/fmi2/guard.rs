//! What every shim shares: the `catch_unwind` guard around the instance behind an
//! `fmi2Component` (no panic crosses the FFI: every entry point runs through [`new_handle`],
//! [`with`] or [`free_handle`]) and the checks of array arguments. Handles are looked up in
//! the registry of [`super::handles`] before anything else: one the library did not hand
//! out, or has freed, is refused without being read.

use std::any::Any;
use std::panic::{catch_unwind, AssertUnwindSafe};

use super::handles;
use crate::ffi::*;
use crate::instance::ModelInstance;

fn panic_text(p: &(dyn Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".into()
    }
}

/// Runs `f` on the instance behind `c`. A handle that is no live instance of this library
/// (NULL, freed, foreign) gives fmi2Error, as does an instance another call is using; a
/// panic is caught, logged and leaves the instance in the Error state.
pub fn with(
    c: Fmi2Component,
    func: &str,
    f: impl FnOnce(&mut ModelInstance) -> Fmi2Status,
) -> Fmi2Status {
    let Some(shared) = handles::instance(c) else {
        return Fmi2Status::Error;
    };
    let Some(mut guard) = handles::lock(&shared) else {
        return Fmi2Status::Error;
    };
    let inst: &mut ModelInstance = &mut guard;
    match catch_unwind(AssertUnwindSafe(|| f(inst))) {
        Ok(s) => s,
        Err(p) => {
            let text = panic_text(&*p);
            let _ = catch_unwind(AssertUnwindSafe(|| {
                inst.fail(func, &format!("internal error (please report): {text}"))
            }));
            Fmi2Status::Error
        }
    }
}

/// Reads `n` elements at `p` (NULL allowed only when `n` = 0).
///
/// # Safety
/// `p` is NULL or points to `n` valid elements that outlive `'a`.
pub unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        Some(std::slice::from_raw_parts(p, n))
    }
}

/// Writes `n` elements at `p` (NULL allowed only when `n` = 0).
///
/// # Safety
/// `p` is NULL or points to `n` writable elements that outlive `'a`.
pub unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        Some(std::slice::from_raw_parts_mut(p, n))
    }
}

/// The refusal of a NULL array with a nonzero size.
pub fn null_arg(inst: &mut ModelInstance, func: &str) -> Fmi2Status {
    inst.fail(func, "NULL array argument with a nonzero size")
}

/// fmi2Instantiate: the handle of the instance `make` creates; NULL when it refuses or
/// panics.
pub fn new_handle(make: impl FnOnce() -> Option<Box<ModelInstance>>) -> Fmi2Component {
    match catch_unwind(AssertUnwindSafe(make)) {
        Ok(Some(inst)) => catch_unwind(AssertUnwindSafe(|| handles::add_instance(*inst)))
            .unwrap_or(std::ptr::null_mut()),
        _ => std::ptr::null_mut(),
    }
}

/// fmi2FreeInstance: frees an instance of this library and the FMU states it made; any other
/// handle (NULL, freed, foreign) is ignored.
pub fn free_handle(c: Fmi2Component) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        let Some(shared) = handles::remove_instance(c) else {
            return;
        };
        if let Some(inst) = handles::lock(&shared) {
            inst.logger.call(|| "fmi2FreeInstance".to_string());
        }
        drop(shared);
    }));
}
