//! Calls the importer's logger: always with format "%s" and the text as its argument, with the
//! instance's componentEnvironment and name, only for enabled categories (errors always).

use std::ffi::{c_int, CString};

use crate::ffi::{Fmi2CallbackLogger, Fmi2ComponentEnvironment, Fmi2Status};

/// Log categories declared in the XML; `fmi2SetDebugLogging` accepts exactly these. The first
/// ten are the standard's (FMI 2.0 §2.2.4), `logCalls` is the library's own. Categories for
/// what this library never does (singular and nonlinear systems, dynamic state selection,
/// pending and fatal statuses) are declared so that an importer's standard settings work;
/// nothing is logged under them.
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    (
        "logStatusError",
        "Errors: always reported, whatever the logging settings",
    ),
    (
        "logStatusDiscard",
        "A step was discarded (the simulation diverged)",
    ),
    ("logStatusWarning", "Warnings"),
    (
        "logEvents",
        "Mode changes and events: initialisation, touch-down, lift-off, termination",
    ),
    ("logCalls", "Every FMI function call with its arguments"),
    (
        "logSingularLinearSystems",
        "Singular linear systems (none: the models solve no implicit system)",
    ),
    (
        "logNonlinearSystems",
        "Nonlinear systems (none: the models solve no implicit system)",
    ),
    (
        "logDynamicStateSelection",
        "Dynamic state selection (none: the states are fixed)",
    ),
    (
        "logStatusPending",
        "Pending asynchronous steps (none: canRunAsynchronuously is false)",
    ),
    (
        "logStatusFatal",
        "Fatal errors (none: an error leaves other instances usable)",
    ),
    ("logAll", "Every category above"),
];

/// Index of a category in [`LOG_CATEGORIES`].
pub fn log_category(name: &str) -> Option<usize> {
    LOG_CATEGORIES.iter().position(|(n, _)| *n == name)
}

/// Category positions in [`LOG_CATEGORIES`].
pub const CAT_ERROR: usize = 0;
pub const CAT_DISCARD: usize = 1;
pub const CAT_WARNING: usize = 2;
pub const CAT_EVENTS: usize = 3;
pub const CAT_CALLS: usize = 4;
/// `logAll`: fmi2SetDebugLogging with it switches every category.
pub const CAT_ALL: usize = 10;

const N: usize = LOG_CATEGORIES.len();

/// One instance's logger.
pub struct Logger {
    callback: Fmi2CallbackLogger,
    env: Fmi2ComponentEnvironment,
    name: CString,
    enabled: [bool; N],
}

// SAFETY: `env` is the importer's componentEnvironment: the library never reads it, it only
// hands it back to the importer's own logger, from the thread the importer called on. FMI 2.0
// lets an importer call an instance from any thread (one call at a time, which the instance's
// lock in fmi2/handles.rs enforces).
unsafe impl Send for Logger {}

/// Text with interior NULs replaced, as a C string.
pub fn c_text(s: &str) -> CString {
    CString::new(s.replace('\0', "\\0")).unwrap_or_default()
}

impl Logger {
    pub fn new(
        callback: Fmi2CallbackLogger,
        env: Fmi2ComponentEnvironment,
        name: &str,
        logging_on: bool,
    ) -> Self {
        Self {
            callback,
            env,
            name: c_text(name),
            enabled: [logging_on; N],
        }
    }

    /// Instance name as a C string.
    pub fn name(&self) -> &CString {
        &self.name
    }

    /// True when messages of `category` reach the importer.
    pub fn enabled(&self, category: usize) -> bool {
        category == CAT_ERROR || self.enabled.get(category).copied().unwrap_or(false)
    }

    /// Switches one category (or all when `None`).
    pub fn set(&mut self, category: Option<usize>, on: bool) {
        match category {
            Some(c) if c < N && c != CAT_ALL => self.enabled[c] = on,
            _ => self.enabled = [on; N],
        }
    }

    /// Logs `message` under `category` with `status`, if enabled.
    pub fn log(&self, status: Fmi2Status, category: usize, message: &str) {
        if !self.enabled(category) {
            return;
        }
        let Some(cb) = self.callback else { return };
        let cat = c_text(LOG_CATEGORIES[category.min(N - 1)].0);
        let msg = c_text(message);
        // SAFETY: the importer supplied `cb` as an fmi2CallbackLogger; it is called with a
        // "%s" format and one NUL-terminated string argument, as the standard requires.
        unsafe {
            cb(
                self.env,
                self.name.as_ptr(),
                status as c_int,
                cat.as_ptr(),
                c"%s".as_ptr(),
                msg.as_ptr(),
            );
        }
    }

    /// Logs a call trace if `logCalls` is on; `f` builds the text only then.
    pub fn call(&self, f: impl FnOnce() -> String) {
        if self.enabled(CAT_CALLS) {
            self.log(Fmi2Status::Ok, CAT_CALLS, &f());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: the list of standard log categories in FMI 2.0.4 §2.2.4 (copied from the
    /// standard's text, not from this file).
    #[test]
    fn every_standard_category_is_declared() {
        for name in [
            "logEvents",
            "logSingularLinearSystems",
            "logNonlinearSystems",
            "logDynamicStateSelection",
            "logStatusWarning",
            "logStatusDiscard",
            "logStatusError",
            "logStatusFatal",
            "logStatusPending",
            "logAll",
        ] {
            assert!(log_category(name).is_some(), "{name} missing");
        }
        assert_eq!(LOG_CATEGORIES[CAT_ALL].0, "logAll");
        assert_eq!(LOG_CATEGORIES[CAT_CALLS].0, "logCalls");
        assert_eq!(LOG_CATEGORIES[CAT_EVENTS].0, "logEvents");
    }

    #[test]
    fn log_all_switches_every_category_and_others_only_themselves() {
        let mut l = Logger::new(None, std::ptr::null_mut(), "t", false);
        l.set(Some(CAT_CALLS), true);
        assert!(l.enabled(CAT_CALLS) && !l.enabled(CAT_EVENTS));
        l.set(Some(CAT_ALL), true);
        assert!((0..N).all(|c| l.enabled(c)));
        l.set(Some(CAT_ALL), false);
        assert!((1..N).all(|c| !l.enabled(c)));
        // Errors are reported whatever the settings.
        assert!(l.enabled(CAT_ERROR));
    }
}
