//! The FMI 2.0 function table of one loaded shared library.
#![allow(non_snake_case)]

use std::ffi::{c_char, c_int, c_uint, c_void};
use std::path::Path;

use super::{FmiError, Interface};

pub type Component = *mut c_void;
pub type Env = *mut c_void;
pub type State = *mut c_void;
pub type Vr = c_uint;
pub type Bool = c_int;
pub type Str = *const c_char;

/// `fmi2CallbackFunctions` (the logger is C-variadic in the standard).
#[repr(C)]
pub struct CallbackFunctions {
    pub logger: Option<unsafe extern "C" fn(Env, Str, c_int, Str, Str, ...)>,
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub step_finished: Option<unsafe extern "C" fn(Env, c_int)>,
    pub component_environment: Env,
}

/// `fmi2EventInfo`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct RawEventInfo {
    pub new_discrete_states_needed: Bool,
    pub terminate_simulation: Bool,
    pub nominals_of_continuous_states_changed: Bool,
    pub values_of_continuous_states_changed: Bool,
    pub next_event_time_defined: Bool,
    pub next_event_time: f64,
}

macro_rules! api {
    (
        common { $($name:ident : fn($($arg:ty),*) $(-> $ret:ty)?;)* }
        model_exchange { $($me:ident : fn($($me_arg:ty),*);)* }
        co_simulation { $($cs:ident : fn($($cs_arg:ty),*);)* }
    ) => {
        /// Every FMI 2.0 function of one library, resolved at load time. The functions of an
        /// interface the library does not provide (a Co-Simulation-only FMU need not export
        /// the Model Exchange functions, and the other way round) are bound to stand-ins that
        /// return fmi2Error and are listed in `missing`.
        pub struct Api {
            $(pub $name: unsafe extern "C" fn($($arg),*) $(-> $ret)?,)*
            $(pub $me: unsafe extern "C" fn($($me_arg),*) -> c_int,)*
            $(pub $cs: unsafe extern "C" fn($($cs_arg),*) -> c_int,)*
            /// The interface functions the library does not export.
            pub missing: Vec<&'static str>,
            // Keeps the library mapped while the pointers above are in use.
            _lib: libloading::Library,
        }

        /// Stand-ins for interface functions a library does not export: fmi2Error.
        mod absent {
            use super::*;
            $(pub unsafe extern "C" fn $me($(_: $me_arg),*) -> c_int { 3 })*
            $(pub unsafe extern "C" fn $cs($(_: $cs_arg),*) -> c_int { 3 })*
        }

        /// The Model Exchange functions.
        const MODEL_EXCHANGE: &[&str] = &[$(stringify!($me)),*];
        /// The Co-Simulation functions.
        const CO_SIMULATION: &[&str] = &[$(stringify!($cs)),*];

        impl Api {
            /// dlopen()s `path` and resolves the common functions (all required) and those of
            /// both interfaces (each present or recorded as missing).
            pub fn load(path: &Path) -> Result<Api, FmiError> {
                let err = |m: String| FmiError::Load { path: path.to_path_buf(), message: m };
                // SAFETY: loading a shared library runs its initialisers; an FMU's must be
                // harmless (FMI requires it).
                let lib = unsafe { libloading::Library::new(path) }.map_err(|e| err(e.to_string()))?;
                $(
                    // SAFETY: the symbol has the FMI 2.0 signature declared above.
                    let $name = unsafe {
                        *lib.get::<unsafe extern "C" fn($($arg),*) $(-> $ret)?>(
                            concat!(stringify!($name), "\0").as_bytes(),
                        )
                        .map_err(|e| err(format!("{}: {e}", stringify!($name))))?
                    };
                )*
                let mut missing = Vec::new();
                $(
                    // SAFETY: the symbol has the FMI 2.0 signature declared above.
                    let $me = match unsafe {
                        lib.get::<unsafe extern "C" fn($($me_arg),*) -> c_int>(
                            concat!(stringify!($me), "\0").as_bytes(),
                        )
                    } {
                        Ok(f) => *f,
                        Err(_) => {
                            missing.push(stringify!($me));
                            absent::$me as unsafe extern "C" fn($($me_arg),*) -> c_int
                        }
                    };
                )*
                $(
                    // SAFETY: the symbol has the FMI 2.0 signature declared above.
                    let $cs = match unsafe {
                        lib.get::<unsafe extern "C" fn($($cs_arg),*) -> c_int>(
                            concat!(stringify!($cs), "\0").as_bytes(),
                        )
                    } {
                        Ok(f) => *f,
                        Err(_) => {
                            missing.push(stringify!($cs));
                            absent::$cs as unsafe extern "C" fn($($cs_arg),*) -> c_int
                        }
                    };
                )*
                Ok(Api { $($name,)* $($me,)* $($cs,)* missing, _lib: lib })
            }

            /// The first function of `interface` the library does not export, if any.
            pub fn lacks(&self, interface: Interface) -> Option<&'static str> {
                let wanted = match interface {
                    Interface::ModelExchange => MODEL_EXCHANGE,
                    Interface::CoSimulation => CO_SIMULATION,
                };
                self.missing.iter().copied().find(|m| wanted.contains(m))
            }
        }
    };
}

api! {
    common {
        fmi2GetTypesPlatform: fn() -> Str;
        fmi2GetVersion: fn() -> Str;
        fmi2SetDebugLogging: fn(Component, Bool, usize, *const Str) -> c_int;
        fmi2Instantiate: fn(Str, c_int, Str, Str, *const CallbackFunctions, Bool, Bool) -> Component;
        fmi2FreeInstance: fn(Component);
        fmi2SetupExperiment: fn(Component, Bool, f64, f64, Bool, f64) -> c_int;
        fmi2EnterInitializationMode: fn(Component) -> c_int;
        fmi2ExitInitializationMode: fn(Component) -> c_int;
        fmi2Terminate: fn(Component) -> c_int;
        fmi2Reset: fn(Component) -> c_int;
        fmi2GetReal: fn(Component, *const Vr, usize, *mut f64) -> c_int;
        fmi2GetInteger: fn(Component, *const Vr, usize, *mut c_int) -> c_int;
        fmi2GetBoolean: fn(Component, *const Vr, usize, *mut Bool) -> c_int;
        fmi2GetString: fn(Component, *const Vr, usize, *mut Str) -> c_int;
        fmi2SetReal: fn(Component, *const Vr, usize, *const f64) -> c_int;
        fmi2SetInteger: fn(Component, *const Vr, usize, *const c_int) -> c_int;
        fmi2SetBoolean: fn(Component, *const Vr, usize, *const Bool) -> c_int;
        fmi2SetString: fn(Component, *const Vr, usize, *const Str) -> c_int;
        fmi2GetFMUstate: fn(Component, *mut State) -> c_int;
        fmi2SetFMUstate: fn(Component, State) -> c_int;
        fmi2FreeFMUstate: fn(Component, *mut State) -> c_int;
        fmi2SerializedFMUstateSize: fn(Component, State, *mut usize) -> c_int;
        fmi2SerializeFMUstate: fn(Component, State, *mut c_char, usize) -> c_int;
        fmi2DeSerializeFMUstate: fn(Component, *const c_char, usize, *mut State) -> c_int;
        fmi2GetDirectionalDerivative: fn(Component, *const Vr, usize, *const Vr, usize, *const f64, *mut f64) -> c_int;
    }
    model_exchange {
        fmi2EnterEventMode: fn(Component);
        fmi2NewDiscreteStates: fn(Component, *mut RawEventInfo);
        fmi2EnterContinuousTimeMode: fn(Component);
        fmi2CompletedIntegratorStep: fn(Component, Bool, *mut Bool, *mut Bool);
        fmi2SetTime: fn(Component, f64);
        fmi2SetContinuousStates: fn(Component, *const f64, usize);
        fmi2GetDerivatives: fn(Component, *mut f64, usize);
        fmi2GetEventIndicators: fn(Component, *mut f64, usize);
        fmi2GetContinuousStates: fn(Component, *mut f64, usize);
        fmi2GetNominalsOfContinuousStates: fn(Component, *mut f64, usize);
    }
    co_simulation {
        fmi2SetRealInputDerivatives: fn(Component, *const Vr, usize, *const c_int, *const f64);
        fmi2GetRealOutputDerivatives: fn(Component, *const Vr, usize, *const c_int, *mut f64);
        fmi2DoStep: fn(Component, f64, f64, Bool);
        fmi2CancelStep: fn(Component);
        fmi2GetStatus: fn(Component, c_int, *mut c_int);
        fmi2GetRealStatus: fn(Component, c_int, *mut f64);
        fmi2GetIntegerStatus: fn(Component, c_int, *mut c_int);
        fmi2GetBooleanStatus: fn(Component, c_int, *mut Bool);
        fmi2GetStringStatus: fn(Component, c_int, *mut Str);
    }
}
