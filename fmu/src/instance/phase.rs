//! The FMI 2.0 state machine's states and, per call, the states it is allowed in.

use serde::{Deserialize, Serialize};

/// States of the FMI 2.0 state machines (ME and CS together; CS steps are synchronous, so
/// stepInProgress and stepCanceled never occur).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Phase {
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
}

impl Phase {
    /// The state's bit in a [`mask`].
    pub const fn bit(self) -> u16 {
        1 << (self as u16)
    }

    pub fn name(self) -> &'static str {
        match self {
            Phase::Instantiated => "Instantiated",
            Phase::InitializationMode => "InitializationMode",
            Phase::EventMode => "EventMode",
            Phase::ContinuousTimeMode => "ContinuousTimeMode",
            Phase::StepComplete => "StepComplete",
            Phase::StepFailed => "StepFailed",
            Phase::Terminated => "Terminated",
            Phase::Error => "Error",
        }
    }
}

const ALL_PHASES: [Phase; 8] = [
    Phase::Instantiated,
    Phase::InitializationMode,
    Phase::EventMode,
    Phase::ContinuousTimeMode,
    Phase::StepComplete,
    Phase::StepFailed,
    Phase::Terminated,
    Phase::Error,
];

/// Allowed-state masks, from the state-machine tables of FMI 2.0 (ME §3.2.3, CS §4.2.4).
pub mod mask {
    use super::Phase::*;
    pub const ANY: u16 = Instantiated.bit()
        | InitializationMode.bit()
        | EventMode.bit()
        | ContinuousTimeMode.bit()
        | StepComplete.bit()
        | StepFailed.bit()
        | Terminated.bit()
        | Error.bit();
    pub const SETUP: u16 = Instantiated.bit();
    pub const ENTER_INIT: u16 = Instantiated.bit();
    pub const EXIT_INIT: u16 = InitializationMode.bit();
    pub const TERMINATE: u16 =
        EventMode.bit() | ContinuousTimeMode.bit() | StepComplete.bit() | StepFailed.bit();
    pub const GET: u16 = InitializationMode.bit()
        | EventMode.bit()
        | ContinuousTimeMode.bit()
        | StepComplete.bit()
        | StepFailed.bit()
        | Terminated.bit()
        | Error.bit();
    pub const SET_REAL: u16 = Instantiated.bit()
        | InitializationMode.bit()
        | EventMode.bit()
        | ContinuousTimeMode.bit()
        | StepComplete.bit();
    pub const SET_OTHER: u16 =
        Instantiated.bit() | InitializationMode.bit() | EventMode.bit() | StepComplete.bit();
    pub const ENTER_EVENT: u16 = EventMode.bit() | ContinuousTimeMode.bit();
    pub const NEW_DISCRETE: u16 = EventMode.bit();
    pub const ENTER_CT: u16 = EventMode.bit();
    pub const COMPLETED_STEP: u16 = ContinuousTimeMode.bit();
    /// Continuous-Time Mode only: in Event Mode only for a pure discrete-time FMU (FMI 2.0
    /// §3.2.3, condition 8), which QuadPlant is not.
    pub const SET_TIME: u16 = ContinuousTimeMode.bit();
    pub const SET_STATES: u16 = ContinuousTimeMode.bit();
    pub const GET_ME: u16 = InitializationMode.bit()
        | EventMode.bit()
        | ContinuousTimeMode.bit()
        | Terminated.bit()
        | Error.bit();
    pub const NOMINALS: u16 = Instantiated.bit() | GET_ME;
    pub const DO_STEP: u16 = StepComplete.bit();
    pub const STATUS: u16 = StepComplete.bit() | StepFailed.bit() | Terminated.bit();
}

/// The states of a mask, named, for messages.
pub fn phase_list(m: u16) -> String {
    ALL_PHASES
        .iter()
        .filter(|p| m & p.bit() != 0)
        .map(|p| p.name())
        .collect::<Vec<_>>()
        .join(", ")
}
