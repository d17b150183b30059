//! The FMI 2.0 function table of one loaded shared library.
#![allow(non_snake_case)]

use std::ffi::{c_char, c_int, c_uint, c_void};
use std::path::Path;

use super::FmiError;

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
    ($($name:ident : fn($($arg:ty),*) $(-> $ret:ty)?;)*) => {
        /// Every FMI 2.0 function of one library, resolved at load time.
        pub struct Api {
            $(pub $name: unsafe extern "C" fn($($arg),*) $(-> $ret)?,)*
            // Keeps the library mapped while the pointers above are in use.
            _lib: libloading::Library,
        }

        impl Api {
            /// dlopen()s `path` and resolves all 44 functions.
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
                Ok(Api { $($name,)* _lib: lib })
            }
        }
    };
}

api! {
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
    fmi2EnterEventMode: fn(Component) -> c_int;
    fmi2NewDiscreteStates: fn(Component, *mut RawEventInfo) -> c_int;
    fmi2EnterContinuousTimeMode: fn(Component) -> c_int;
    fmi2CompletedIntegratorStep: fn(Component, Bool, *mut Bool, *mut Bool) -> c_int;
    fmi2SetTime: fn(Component, f64) -> c_int;
    fmi2SetContinuousStates: fn(Component, *const f64, usize) -> c_int;
    fmi2GetDerivatives: fn(Component, *mut f64, usize) -> c_int;
    fmi2GetEventIndicators: fn(Component, *mut f64, usize) -> c_int;
    fmi2GetContinuousStates: fn(Component, *mut f64, usize) -> c_int;
    fmi2GetNominalsOfContinuousStates: fn(Component, *mut f64, usize) -> c_int;
    fmi2SetRealInputDerivatives: fn(Component, *const Vr, usize, *const c_int, *const f64) -> c_int;
    fmi2GetRealOutputDerivatives: fn(Component, *const Vr, usize, *const c_int, *mut f64) -> c_int;
    fmi2DoStep: fn(Component, f64, f64, Bool) -> c_int;
    fmi2CancelStep: fn(Component) -> c_int;
    fmi2GetStatus: fn(Component, c_int, *mut c_int) -> c_int;
    fmi2GetRealStatus: fn(Component, c_int, *mut f64) -> c_int;
    fmi2GetIntegerStatus: fn(Component, c_int, *mut c_int) -> c_int;
    fmi2GetBooleanStatus: fn(Component, c_int, *mut Bool) -> c_int;
    fmi2GetStringStatus: fn(Component, c_int, *mut Str) -> c_int;
}
