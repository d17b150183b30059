//! What every shim shares: the instance handle behind `fmi2Component`, the `catch_unwind`
//! guard (no panic crosses the FFI: every entry point runs through [`new_handle`], [`with`]
//! or [`free_handle`]) and the checks of array arguments.

use std::any::Any;
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::ffi::*;
use crate::instance::ModelInstance;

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
///
/// # Safety
/// `c` is NULL or a pointer the importer got from fmi2Instantiate and has not freed.
pub unsafe fn with(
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

/// fmi2Instantiate: a new handle owning the instance `make` creates; NULL when it refuses or
/// panics.
pub fn new_handle(make: impl FnOnce() -> Option<Box<ModelInstance>>) -> Fmi2Component {
    match catch_unwind(AssertUnwindSafe(make)) {
        Ok(Some(inst)) => Box::into_raw(Box::new(Handle {
            magic: INSTANCE_MAGIC,
            inst: *inst,
        })) as Fmi2Component,
        _ => std::ptr::null_mut(),
    }
}

/// fmi2FreeInstance: frees a handle of ours (NULL and foreign pointers are ignored).
///
/// # Safety
/// `c` is NULL or a pointer the importer got from fmi2Instantiate.
pub unsafe fn free_handle(c: Fmi2Component) {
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
