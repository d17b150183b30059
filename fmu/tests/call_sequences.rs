//! Random FMI 2.0 call sequences against every model and both interfaces (design §10.1):
//! random order, every phase, NaN, infinities and huge numbers, unknown value references,
//! wrong sizes and NULL arrays, freed, foreign and garbage handles and FMU states, states and
//! serialised states of the other model. Every status must be one the standard allows for the
//! state the instance is in; nothing may panic (the guard's log stays clean) or crash.
//!
//! The allowed calls per state are the tables of the FMI 2.0.x standard, copied below row by
//! row (Model Exchange §3.2.3, Co-Simulation §4.2.4), with their numbered conditions on the
//! variables. A call the tables do not allow in the state the instance is in must return
//! fmi2Error. What a call may return is the standard's list for that function (fmi2Discard
//! only where the standard has it, never fmi2Pending: canRunAsynchronuously is false; never
//! fmi2Fatal). The state after a call follows the standard's state chart; after fmi2Error
//! the instance is in the standard's error state, or (design §10.1: a refused call changes
//! nothing) still where it was, so the test tracks the set of states the instance may be in.
//!
//! Two documented extensions of the FMUs are allowed where the tables' conditions are
//! narrower: inputs may be set in Instantiated (condition 1 leaves them out; design §10.2:
//! inputs set before the first step take part in the t = 0 update), and every variable may be
//! read in Initialization Mode (condition 2: outputs and initial unknowns).
//!
//! `QUADFORM_SEQUENCES` sets the number of sequences (default 10^4). A long run:
//!
//! ```text
//! QUADFORM_SEQUENCES=100000 cargo test --release -p quadform-fmu --test call_sequences -- --nocapture
//! ```

#[path = "common/direct.rs"]
mod direct;

use std::ffi::{c_char, c_void, CStr, CString};
use std::time::Instant;

use direct::*;
use quadform_fmu::ffi::*;
use quadform_fmu::fmi2::*;
use quadform_fmu::variables::{Causality, Initial, VarType, Variability};

// ---- the standard's states --------------------------------------------------------------

type States = u16;
const START_END: States = 1 << 0;
const INSTANTIATED: States = 1 << 1;
const INIT: States = 1 << 2;
const EVENT: States = 1 << 3;
const CONTINUOUS: States = 1 << 4;
const STEP_COMPLETE: States = 1 << 5;
const STEP_IN_PROGRESS: States = 1 << 6;
const STEP_FAILED: States = 1 << 7;
const STEP_CANCELED: States = 1 << 8;
const TERMINATED: States = 1 << 9;
const ERROR: States = 1 << 10;
const FATAL: States = 1 << 11;

const STATE_NAMES: [&str; 12] = [
    "start/end",
    "instantiated",
    "initializationMode",
    "eventMode",
    "continuousTimeMode",
    "stepComplete",
    "stepInProgress",
    "stepFailed",
    "stepCanceled",
    "terminated",
    "error",
    "fatal",
];

fn names(s: States) -> String {
    (0..12)
        .filter(|i| s & (1 << i) != 0)
        .map(|i| STATE_NAMES[i])
        .collect::<Vec<_>>()
        .join("|")
}

/// The columns of each table, in the standard's order.
const ME_COLUMNS: [States; 8] = [
    START_END,
    INSTANTIATED,
    INIT,
    EVENT,
    CONTINUOUS,
    TERMINATED,
    ERROR,
    FATAL,
];
const CS_COLUMNS: [States; 10] = [
    START_END,
    INSTANTIATED,
    INIT,
    STEP_COMPLETE,
    STEP_IN_PROGRESS,
    STEP_FAILED,
    STEP_CANCELED,
    TERMINATED,
    ERROR,
    FATAL,
];

/// FMI 2.0.x §3.2.3, "FMI 2.0 for Model Exchange": x allowed, a digit allowed under that
/// condition, . not allowed. Columns: start/end, instantiated, Initialization Mode, Event
/// Mode, Continuous-Time Mode, terminated, error, fatal.
const ME_TABLE: &[(&str, &str)] = &[
    ("fmi2GetTypesPlatform", "x x x x x x x ."),
    ("fmi2GetVersion", "x x x x x x x ."),
    ("fmi2SetDebugLogging", ". x x x x x x ."),
    ("fmi2Instantiate", "x . . . . . . ."),
    ("fmi2FreeInstance", ". x x x x x x ."),
    ("fmi2SetupExperiment", ". x . . . . . ."),
    ("fmi2EnterInitializationMode", ". x . . . . . ."),
    ("fmi2ExitInitializationMode", ". . x . . . . ."),
    ("fmi2Terminate", ". . . x x . . ."),
    ("fmi2Reset", ". x x x x x x ."),
    ("fmi2GetReal", ". . 2 x x x 7 ."),
    ("fmi2GetInteger", ". . 2 x x x 7 ."),
    ("fmi2GetBoolean", ". . 2 x x x 7 ."),
    ("fmi2GetString", ". . 2 x x x 7 ."),
    ("fmi2SetReal", ". 1 3 4 5 . . ."),
    ("fmi2SetInteger", ". 1 3 4 . . . ."),
    ("fmi2SetBoolean", ". 1 3 4 . . . ."),
    ("fmi2SetString", ". 1 3 4 . . . ."),
    ("fmi2GetFMUstate", ". x x x x x 7 ."),
    ("fmi2SetFMUstate", ". x x x x x x ."),
    ("fmi2FreeFMUstate", ". x x x x x x ."),
    ("fmi2SerializedFMUstateSize", ". x x x x x x ."),
    ("fmi2SerializeFMUstate", ". x x x x x x ."),
    ("fmi2DeSerializeFMUstate", ". x x x x x x ."),
    ("fmi2GetDirectionalDerivative", ". . x x x x 7 ."),
    ("fmi2EnterEventMode", ". . . x x . . ."),
    ("fmi2NewDiscreteStates", ". . . x . . . ."),
    ("fmi2EnterContinuousTimeMode", ". . . x . . . ."),
    ("fmi2CompletedIntegratorStep", ". . . . x . . ."),
    ("fmi2SetTime", ". . . 8 x . . ."),
    ("fmi2SetContinuousStates", ". . . . x . . ."),
    ("fmi2GetEventIndicators", ". . x x x x 7 ."),
    ("fmi2GetContinuousStates", ". . x x x x 7 ."),
    ("fmi2GetDerivatives", ". . x x x x 7 ."),
    ("fmi2GetNominalsOfContinuousStates", ". x x x x x 7 ."),
];

/// FMI 2.0.x §4.2.4, "FMI 2.0 for Co-Simulation". Columns: start/end, instantiated,
/// Initialization Mode, stepComplete, stepInProgress, stepFailed, stepCanceled, terminated,
/// error, fatal.
const CS_TABLE: &[(&str, &str)] = &[
    ("fmi2GetTypesPlatform", "x x x x x x x x x ."),
    ("fmi2GetVersion", "x x x x x x x x x ."),
    ("fmi2SetDebugLogging", ". x x x x x x x x ."),
    ("fmi2Instantiate", "x . . . . . . . . ."),
    ("fmi2FreeInstance", ". x x x . x x x x ."),
    ("fmi2SetupExperiment", ". x . . . . . . . ."),
    ("fmi2EnterInitializationMode", ". x . . . . . . . ."),
    ("fmi2ExitInitializationMode", ". . x . . . . . . ."),
    ("fmi2Terminate", ". . . x . x . . . ."),
    ("fmi2Reset", ". x x x . x x x x ."),
    ("fmi2GetReal", ". . 2 x . 8 7 x 7 ."),
    ("fmi2GetInteger", ". . 2 x . 8 7 x 7 ."),
    ("fmi2GetBoolean", ". . 2 x . 8 7 x 7 ."),
    ("fmi2GetString", ". . 2 x . 8 7 x 7 ."),
    ("fmi2SetReal", ". 1 3 6 . . . . . ."),
    ("fmi2SetInteger", ". 1 3 6 . . . . . ."),
    ("fmi2SetBoolean", ". 1 3 6 . . . . . ."),
    ("fmi2SetString", ". 1 3 6 . . . . . ."),
    ("fmi2GetFMUstate", ". x x x . 8 7 x 7 ."),
    ("fmi2SetFMUstate", ". x x x . x x x x ."),
    ("fmi2FreeFMUstate", ". x x x . x x x x ."),
    ("fmi2SerializedFMUstateSize", ". x x x . x x x x ."),
    ("fmi2SerializeFMUstate", ". x x x . x x x x ."),
    ("fmi2DeSerializeFMUstate", ". x x x . x x x x ."),
    ("fmi2GetDirectionalDerivative", ". . x x . 8 7 x 7 ."),
    ("fmi2SetRealInputDerivatives", ". x x x . . . . . ."),
    ("fmi2GetRealOutputDerivatives", ". . . x . 8 x x 7 ."),
    ("fmi2DoStep", ". . . x . . . . . ."),
    ("fmi2CancelStep", ". . . . x . . . . ."),
    ("fmi2GetStatus", ". . . x x x . x . ."),
    ("fmi2GetRealStatus", ". . . x x x . x . ."),
    ("fmi2GetIntegerStatus", ". . . x x x . x . ."),
    ("fmi2GetBooleanStatus", ". . . x x x . x . ."),
    ("fmi2GetStringStatus", ". . . x x x . x . ."),
];

/// Every FMI 2.0 function, in the order of fmi2Functions.h.
const FUNCTIONS: [&str; 44] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2EnterEventMode",
    "fmi2NewDiscreteStates",
    "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep",
    "fmi2SetTime",
    "fmi2SetContinuousStates",
    "fmi2GetEventIndicators",
    "fmi2GetContinuousStates",
    "fmi2GetDerivatives",
    "fmi2GetNominalsOfContinuousStates",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

/// A cell of a table: where a function may be called.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Cell {
    No,
    Yes,
    /// Allowed under the numbered condition of the table.
    If(u8),
}

/// One table: per function (in [`FUNCTIONS`] order) its cells, none for a function of the
/// other interface.
struct Table {
    rows: Vec<Option<Vec<Cell>>>,
    /// Column of each state (by bit position), if the table has it.
    column: [Option<usize>; 12],
    /// The states of this interface.
    all: States,
}

/// Position of a function in [`FUNCTIONS`].
fn index(f: &str) -> usize {
    FUNCTIONS
        .iter()
        .position(|g| *g == f)
        .unwrap_or_else(|| panic!("{f} is no FMI 2.0 function"))
}

impl Table {
    fn new(columns: &'static [States], rows: &[(&'static str, &'static str)]) -> Table {
        let mut out = vec![None; FUNCTIONS.len()];
        for (f, cells) in rows {
            let cells: Vec<Cell> = cells
                .split(' ')
                .map(|c| match c {
                    "x" => Cell::Yes,
                    "." => Cell::No,
                    d => Cell::If(d.parse().expect("a condition number")),
                })
                .collect();
            assert_eq!(cells.len(), columns.len(), "{f}");
            out[index(f)] = Some(cells);
        }
        let mut column = [None; 12];
        for (i, c) in columns.iter().enumerate() {
            column[c.trailing_zeros() as usize] = Some(i);
        }
        Table {
            rows: out,
            column,
            all: columns.iter().fold(0, |a, c| a | c),
        }
    }

    fn cell(&self, f: usize, state: States) -> Cell {
        // A function of the other interface is allowed nowhere.
        let Some(cells) = &self.rows[f] else {
            return Cell::No;
        };
        match self.column[state.trailing_zeros() as usize] {
            Some(i) => cells[i],
            None => Cell::No,
        }
    }
}

/// What the tables' conditions need to know about a variable.
#[derive(Clone, Copy, Debug)]
struct Var {
    causality: Causality,
    variability: Variability,
    initial: Option<Initial>,
    /// A continuous-time state (its derivative is under <Derivatives>).
    state: bool,
}

/// Condition `n` of the table for interface `me`, for one variable.
fn condition(me: bool, n: u8, v: &Var) -> bool {
    let not_constant = v.variability != Variability::Constant;
    let input = v.causality == Causality::Input;
    let tunable = v.causality == Causality::Parameter && v.variability == Variability::Tunable;
    match (me, n) {
        // Extension: inputs set before initialisation (see the module docs).
        (_, 1) => {
            (not_constant && matches!(v.initial, Some(Initial::Exact | Initial::Approx))) || input
        }
        // Extension: every variable readable in Initialization Mode.
        (_, 2) => true,
        (_, 3) => (not_constant && v.initial == Some(Initial::Exact)) || input,
        (true, 4) | (false, 6) => input || tunable,
        (true, 5) => (input && v.variability == Variability::Continuous) || v.state,
        (_, 7) => true,
        // Co-Simulation 8: always (values for debugging unless terminated).
        (false, 8) => true,
        // Model Exchange 8 (fmi2SetTime in Event Mode): only a pure discrete-time FMU.
        (true, 8) => false,
        _ => panic!("no condition {n}"),
    }
}

fn type_index(ty: VarType) -> usize {
    match ty {
        VarType::Real => 0,
        VarType::Integer => 1,
        VarType::Boolean => 2,
        VarType::String => 3,
    }
}

/// The value references of a model by type.
fn typed(m: &Model) -> [Vec<u32>; 4] {
    let mut out: [Vec<u32>; 4] = Default::default();
    for (i, v) in m.table.vars.iter().enumerate() {
        out[type_index(v.ty)].push(i as u32);
    }
    out
}

/// Which statuses a function may return when it is allowed.
fn may_return(f: &str, s: Fmi2Status) -> bool {
    match s {
        Fmi2Status::Ok | Fmi2Status::Warning | Fmi2Status::Error => true,
        Fmi2Status::Discard => matches!(
            f,
            "fmi2DoStep"
                | "fmi2GetStatus"
                | "fmi2GetRealStatus"
                | "fmi2GetIntegerStatus"
                | "fmi2GetBooleanStatus"
                | "fmi2GetStringStatus"
                | "fmi2NewDiscreteStates"
                | "fmi2CompletedIntegratorStep"
                | "fmi2SetTime"
                | "fmi2SetContinuousStates"
                | "fmi2GetDerivatives"
                | "fmi2GetEventIndicators"
                | "fmi2GetReal"
        ),
        // Never: fmi2DoStep is synchronous, and the FMUs never give up an instance.
        Fmi2Status::Pending | Fmi2Status::Fatal => false,
    }
}

// ---- the pieces a sequence works with ----------------------------------------------------

/// Which model and interface a sequence drives.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Subject {
    PlantCs,
    PlantMe,
    FormationCs,
    ControllerCs,
    WindCs,
}

impl Subject {
    fn model(self) -> &'static Model {
        match self {
            Subject::PlantCs | Subject::PlantMe => plant_model(),
            Subject::FormationCs => formation_model(),
            Subject::ControllerCs => controller_model(),
            Subject::WindCs => wind_model(),
        }
    }
    /// Which model (the plant's interfaces share one).
    fn kind(self) -> u8 {
        match self {
            Subject::PlantCs | Subject::PlantMe => 0,
            Subject::FormationCs => 1,
            Subject::ControllerCs => 2,
            Subject::WindCs => 3,
        }
    }
    fn me(self) -> bool {
        self == Subject::PlantMe
    }
    fn plant(self) -> bool {
        self.kind() == 0
    }
}

/// An FMU state handle a sequence knows of.
#[derive(Clone, Debug)]
struct StateRef {
    handle: Fmi2FmuState,
    /// Of the model of this sequence (else another model's: must always be refused).
    same_model: bool,
    /// Still a live state of the library.
    live: bool,
    /// The states the instance may have been in when the state was taken.
    taken_in: States,
    time: Option<f64>,
}

/// A serialised state a sequence knows of.
#[derive(Clone, Debug)]
struct Bytes {
    bytes: Vec<u8>,
    /// Loads into an instance of this sequence's model (else it must be refused).
    valid: bool,
    taken_in: States,
    time: Option<f64>,
}

/// Long-lived instances of each model and interface: their states are offered to sequences
/// of the other model (always refused), their serialised states to every sequence.
struct Donors {
    host: Box<Host>,
    instances: Vec<Fmi2Component>,
    /// (subject that made it, handle, serialised, states it was taken in)
    states: Vec<(Subject, Fmi2FmuState, Vec<u8>, States)>,
}

impl Donors {
    unsafe fn new() -> Donors {
        let host = Host::new();
        let mut d = Donors {
            host,
            instances: Vec::new(),
            states: Vec::new(),
        };
        for (subject, interface, phase) in [
            (Subject::PlantCs, 1, STEP_COMPLETE),
            (Subject::PlantMe, 0, EVENT),
            (Subject::FormationCs, 1, STEP_COMPLETE),
            (Subject::ControllerCs, 1, STEP_COMPLETE),
            (Subject::WindCs, 1, STEP_COMPLETE),
        ] {
            let c = initialised(subject.model(), &d.host, interface);
            let mut s: Fmi2FmuState = std::ptr::null_mut();
            assert_eq!(fmi2GetFMUstate(c, &mut s), Fmi2Status::Ok);
            let mut n = 0;
            assert_eq!(fmi2SerializedFMUstateSize(c, s, &mut n), Fmi2Status::Ok);
            let mut b = vec![0u8; n];
            assert_eq!(
                fmi2SerializeFMUstate(c, s, b.as_mut_ptr() as *mut Fmi2Byte, n),
                Fmi2Status::Ok
            );
            d.instances.push(c);
            d.states.push((subject, s, b, phase));
        }
        d
    }

    unsafe fn free(self) {
        for c in &self.instances {
            fmi2FreeInstance(*c);
        }
        assert!(self.host.panics().is_empty(), "{:?}", self.host.panics());
    }
}

/// Tallies over all sequences.
#[derive(Default, Debug)]
struct Tally {
    sequences: usize,
    calls: usize,
    visited: [usize; 12],
    refused_illegal: usize,
    errors: usize,
    discards: usize,
}

/// One sequence: an instance (or none), what it is known to have made, the states it may be in.
struct Sequence<'a> {
    subject: Subject,
    model: &'static Model,
    table: &'a Table,
    vars: &'a [Var],
    /// The value references of each type (Real, Integer, Boolean, String).
    typed: &'a [Vec<u32>; 4],
    host: Box<Host>,
    c: Fmi2Component,
    /// Instances of this sequence already freed (their handles must be refused from then on).
    freed: Vec<Fmi2Component>,
    states: Vec<StateRef>,
    bytes: Vec<Bytes>,
    at: States,
    time: Option<f64>,
    rng: Rng,
    /// This call takes wild arguments now and then (else only valid ones).
    wild: bool,
    /// The calls so far: (function, states before, states allowed, status, must fail).
    log: Vec<(usize, States, States, Fmi2Status, bool)>,
    tally: &'a mut Tally,
    /// Handles of instances freed by earlier sequences.
    graveyard: &'a mut Vec<Fmi2Component>,
}

const GARBAGE: [usize; 4] = [0x10, 0x5A5A_5A5A_5A5A, 0xdead_beef, usize::MAX - 7];

impl<'a> Sequence<'a> {
    fn fail(&self, what: String) -> ! {
        let tail: Vec<String> = self
            .log
            .iter()
            .rev()
            .take(25)
            .map(|(f, at, allowed, st, must)| {
                format!(
                    "{} in {} (allowed in {}) -> {st:?}{}",
                    FUNCTIONS[*f],
                    names(*at),
                    names(*allowed),
                    if *must { " [must fail]" } else { "" }
                )
            })
            .collect();
        panic!(
            "{what}\nsubject {:?}, states {}\nlast calls (newest first):\n  {}\nlast message: {}",
            self.subject,
            names(self.at),
            tail.join("\n  "),
            self.host.last()
        );
    }

    /// Where `f` may be called, given the states the instance may be in and the variables
    /// the call names (None: no variables involved).
    fn allowed_in(&self, f: usize, vrs: Option<&[u32]>) -> States {
        let me = self.subject.me();
        let mut out = 0;
        for i in 0..12 {
            let s = 1 << i;
            if self.at & s == 0 {
                continue;
            }
            let ok = match self.table.cell(f, s) {
                Cell::No => false,
                Cell::Yes => true,
                Cell::If(n) => match vrs {
                    // Conditions on variables, with none named: 7 and 8 are what remains.
                    None => match n {
                        8 => !me,
                        _ => true,
                    },
                    Some(vrs) => vrs.iter().all(|&vr| match self.vars.get(vr as usize) {
                        Some(v) => condition(me, n, v),
                        // An unknown variable is an argument error (checked on its own).
                        None => true,
                    }),
                },
            };
            if ok {
                out |= s;
            }
        }
        out
    }

    /// Checks one status and moves the tracked states. `must_fail`: the arguments are wrong
    /// in a way the FMU must refuse. `next`: where an fmi2OK leads from the allowed states.
    fn judge(
        &mut self,
        f: &str,
        vrs: Option<&[u32]>,
        status: Fmi2Status,
        must_fail: bool,
        next: impl Fn(States) -> States,
    ) {
        self.tally.calls += 1;
        let fi = index(f);
        let allowed = self.allowed_in(fi, vrs);
        self.log.push((fi, self.at, allowed, status, must_fail));
        if allowed == 0 {
            if status != Fmi2Status::Error {
                self.fail(format!(
                    "{f} is not allowed in {} but returned {status:?}",
                    names(self.at)
                ));
            }
            self.tally.refused_illegal += 1;
            self.at |= ERROR;
            return;
        }
        if !may_return(f, status) {
            self.fail(format!("{f} may not return {status:?}"));
        }
        if must_fail && status != Fmi2Status::Error {
            self.fail(format!("{f} accepted invalid arguments: {status:?}"));
        }
        match status {
            Fmi2Status::Ok | Fmi2Status::Warning => {
                let mut to = 0;
                for i in 0..12 {
                    let s = 1 << i;
                    if allowed & s != 0 {
                        to |= next(s);
                    }
                }
                self.at = to;
            }
            Fmi2Status::Error => {
                self.tally.errors += 1;
                self.at |= ERROR;
            }
            Fmi2Status::Discard => {
                self.tally.discards += 1;
                if f == "fmi2DoStep" {
                    self.at = STEP_FAILED;
                    self.time = None;
                }
            }
            _ => unreachable!(),
        }
        for i in 0..12 {
            if self.at & (1 << i) != 0 {
                self.tally.visited[i] += 1;
            }
        }
    }

    fn unchanged(s: States) -> States {
        s
    }

    // ---- arguments ----

    fn real_value(&mut self, vr: u32) -> f64 {
        const WILD: [f64; 9] = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e308,
            -1e308,
            0.0,
            -1.0,
            1e-300,
            f64::MAX,
        ];
        let var = self.model.table.vars.get(vr as usize);
        if var.is_some_and(|v| v.name == "fmu.max_step") {
            // Never a large limit: the sequences must stay fast (design §10.1).
            return *self
                .rng
                .pick(&[0.02, 0.5, 3600.0, f64::NAN, 0.0, -1.0, f64::INFINITY]);
        }
        let start = var
            .and_then(|v| v.start.as_ref())
            .and_then(|s| s.as_real())
            .unwrap_or(1.0);
        match if self.wild { self.rng.below(10) } else { 0 } {
            0..=5 => start,
            6 | 7 => start * (1.0 + 0.2 * (self.rng.unit() - 0.5)),
            _ => *self.rng.pick(&WILD),
        }
    }

    /// Value references for a call on type `ty`: mostly of that type, sometimes anything.
    fn vrs(&mut self, ty: VarType) -> (Vec<u32>, bool) {
        let n_vars = self.model.table.vars.len() as u32;
        let typed = &self.typed[type_index(ty)];
        let count = *self.rng.pick(&[0usize, 1, 1, 1, 2, 3, 8]);
        let mut out = Vec::new();
        let mut bad = false;
        for _ in 0..count {
            let vr = match if self.wild { self.rng.below(20) } else { 2 } {
                0 => {
                    bad = true;
                    *self.rng.pick(&[n_vars, n_vars + 3, u32::MAX])
                }
                1 => {
                    let vr = self.rng.below(n_vars as usize) as u32;
                    bad |= self.model.table.vars[vr as usize].ty != ty;
                    vr
                }
                _ if !typed.is_empty() => *self.rng.pick(typed),
                _ => {
                    bad = true;
                    n_vars
                }
            };
            out.push(vr);
        }
        (out, bad)
    }

    /// A state handle to pass, and its entry in `states` (None: NULL or garbage).
    fn state_arg(&mut self, donors: &Donors, allow_null: bool) -> (Fmi2FmuState, Option<usize>) {
        let r = self.rng.below(10);
        if r < 6 && !self.states.is_empty() {
            let i = self.rng.below(self.states.len());
            return (self.states[i].handle, Some(i));
        }
        if r < 8 {
            // A live state of the other model (a donor's): always refused.
            let foreign: Vec<Fmi2FmuState> = donors
                .states
                .iter()
                .filter(|d| d.0.kind() != self.subject.kind())
                .map(|d| d.1)
                .collect();
            let h = *self.rng.pick(&foreign);
            if let Some(i) = self.states.iter().position(|s| s.handle == h) {
                return (h, Some(i));
            }
            self.states.push(StateRef {
                handle: h,
                same_model: false,
                live: true,
                taken_in: STEP_COMPLETE,
                time: Some(0.0),
            });
            return (h, Some(self.states.len() - 1));
        }
        if r < 9 && allow_null {
            return (std::ptr::null_mut(), None);
        }
        (*self.rng.pick(&GARBAGE) as Fmi2FmuState, None)
    }

    // ---- the calls ----

    unsafe fn instantiate(&mut self) {
        let m = self.model;
        let host_cb = self.host.callbacks();
        let interface = if self.subject.me() { 0 } else { 1 };
        let name = CString::new("seq").unwrap();
        let empty = CString::new("").unwrap();
        let wrong_guid = CString::new("{00000000-0000-0000-0000-000000000000}").unwrap();
        let missing = CString::new("file:///nonexistent/quadform/resources").unwrap();
        let http = CString::new("http://example.invalid/resources").unwrap();
        let mut no_logger = host_cb;
        no_logger.logger = None;
        let (mut n, mut ty, mut g, mut uri, mut cb): (
            *const c_char,
            i32,
            *const c_char,
            *const c_char,
            *const Fmi2CallbackFunctions,
        ) = (
            name.as_ptr(),
            interface,
            m.guid.as_ptr(),
            m.uri.as_ptr(),
            &host_cb,
        );
        let valid = !self.wild || self.rng.chance(0.8);
        if !valid {
            match self.rng.below(10) {
                0 => n = std::ptr::null(),
                1 => n = empty.as_ptr(),
                2 => g = wrong_guid.as_ptr(),
                3 => g = std::ptr::null(),
                4 => ty = 7,
                5 => ty = if self.subject.plant() { 3 } else { 0 },
                6 => cb = std::ptr::null(),
                7 => cb = &no_logger,
                8 => {
                    uri = if self.rng.chance(0.5) {
                        missing.as_ptr()
                    } else {
                        http.as_ptr()
                    }
                }
                _ => uri = std::ptr::null(),
            }
        }
        let c = fmi2Instantiate(n, ty, g, uri, cb, FMI2_FALSE, FMI2_FALSE);
        self.tally.calls += 1;
        let st = if c.is_null() {
            Fmi2Status::Error
        } else {
            Fmi2Status::Ok
        };
        self.log
            .push((index("fmi2Instantiate"), self.at, START_END, st, !valid));
        if valid == c.is_null() {
            self.fail(format!(
                "fmi2Instantiate with {} arguments returned {}: {}",
                if valid { "valid" } else { "invalid" },
                if c.is_null() { "NULL" } else { "an instance" },
                self.host.last()
            ));
        }
        if !c.is_null() {
            for old in self.freed.iter().chain(self.graveyard.iter()) {
                if *old == c {
                    self.fail("a new instance has the handle of a freed one".into());
                }
            }
            self.c = c;
            self.at = INSTANTIATED;
            self.time = None;
        }
    }

    unsafe fn free_instance(&mut self) {
        fmi2FreeInstance(self.c);
        self.judge("fmi2FreeInstance", None, Fmi2Status::Ok, false, |_| {
            START_END
        });
        // The states it made went with it (FMI 2.0: fmi2FreeInstance frees all it allocated).
        for s in &mut self.states {
            if s.same_model {
                s.live = false;
            }
        }
        self.freed.push(self.c);
    }

    /// True, with probability p, when this call takes wild arguments.
    fn bad(&mut self, p: f64) -> bool {
        self.wild && self.rng.chance(p)
    }

    /// The call that moves an instance on from where it most likely is (valid arguments).
    fn progress(&mut self) -> &'static str {
        let at = self.at;
        let has = |s: States| at & s != 0;
        let options: &[&'static str] = if has(CONTINUOUS) {
            &[
                "fmi2SetTime",
                "fmi2SetContinuousStates",
                "fmi2GetDerivatives",
                "fmi2GetEventIndicators",
                "fmi2CompletedIntegratorStep",
                "fmi2EnterEventMode",
            ]
        } else if has(EVENT) {
            &["fmi2NewDiscreteStates", "fmi2EnterContinuousTimeMode"]
        } else if has(STEP_COMPLETE) {
            &["fmi2DoStep", "fmi2DoStep", "fmi2DoStep", "fmi2GetReal"]
        } else if has(INIT) {
            &["fmi2ExitInitializationMode"]
        } else if has(INSTANTIATED) {
            &["fmi2EnterInitializationMode", "fmi2SetupExperiment"]
        } else if has(STEP_FAILED) || has(TERMINATED) || has(ERROR) {
            &["fmi2Reset", "fmi2GetReal", "fmi2Terminate"]
        } else {
            &["fmi2Instantiate"]
        };
        match options {
            [only] => only,
            _ => options[self.rng.below(options.len())],
        }
    }

    /// One random call.
    unsafe fn call(&mut self, donors: &Donors) {
        if self.at == START_END && self.rng.chance(0.7) {
            self.wild = self.rng.chance(0.5);
            return self.instantiate();
        }
        // A third each: moving on with valid arguments, a call allowed where the instance may
        // be, any call; the last two with wild arguments now and then.
        let r = self.rng.below(3);
        self.wild = r > 0;
        let f = if r == 0 {
            self.progress()
        } else if r == 1 {
            let candidates: Vec<&str> = (0..FUNCTIONS.len())
                .filter(|&f| {
                    self.allowed_in(f, Some(&[])) != 0 && FUNCTIONS[f] != "fmi2Instantiate"
                })
                .map(|f| FUNCTIONS[f])
                .collect();
            if candidates.is_empty() {
                *self.rng.pick(&FUNCTIONS)
            } else {
                *self.rng.pick(&candidates)
            }
        } else {
            *self.rng.pick(&FUNCTIONS)
        };
        let c = if self.at == START_END && !self.freed.is_empty() {
            *self.rng.pick(&self.freed)
        } else if self.rng.chance(0.02) && !self.graveyard.is_empty() {
            // A handle of an earlier sequence's freed instance.
            let old = *self.rng.pick(self.graveyard);
            let st = fmi2DoStep(old, 0.0, 0.01, FMI2_TRUE);
            self.tally.calls += 1;
            if st != Fmi2Status::Error {
                self.fail(format!("a freed instance took a step: {st:?}"));
            }
            return;
        } else if self.rng.chance(0.01) {
            let g = *self.rng.pick(&GARBAGE) as Fmi2Component;
            let st = fmi2Terminate(g);
            self.tally.calls += 1;
            if st != Fmi2Status::Error {
                self.fail(format!("a garbage handle was terminated: {st:?}"));
            }
            return;
        } else {
            self.c
        };
        let me = self.subject.me();
        if self.subject.plant() && self.at & (INSTANTIATED | INIT) != 0 && self.rng.chance(0.05) {
            // A start that overflows in the first RK4 step: the step is discarded.
            let vr = [vr(self.model, "initial.vz")];
            let st = fmi2SetReal(c, vr.as_ptr(), 1, [1e308].as_ptr());
            self.judge("fmi2SetReal", Some(&vr), st, false, Self::unchanged);
            return;
        }
        match f {
            "fmi2GetTypesPlatform" => {
                assert_eq!(
                    CStr::from_ptr(fmi2GetTypesPlatform()).to_str(),
                    Ok("default")
                );
            }
            "fmi2GetVersion" => {
                assert_eq!(CStr::from_ptr(fmi2GetVersion()).to_str(), Ok("2.0"));
            }
            "fmi2Instantiate" => {
                if self.at == START_END {
                    self.instantiate();
                } else {
                    // A second instance: valid, used for nothing, freed at once.
                    let other = instantiate(self.model, &self.host, if me { 0 } else { 1 });
                    if other.is_null() || other == self.c {
                        self.fail("a second instance could not be made".into());
                    }
                    fmi2FreeInstance(other);
                    self.graveyard.push(other);
                }
            }
            "fmi2FreeInstance" if self.at == START_END => {
                // A freed (or never made) instance: ignored, whatever it was.
                fmi2FreeInstance(c);
            }
            "fmi2FreeInstance" => self.free_instance(),
            "fmi2SetDebugLogging" => {
                let known = CString::new(*self.rng.pick(&[
                    "logStatusError",
                    "logEvents",
                    "logCalls",
                    "logStatusWarning",
                ]))
                .unwrap();
                let unknown = CString::new("logNothingKnown").unwrap();
                let (cats, bad): (Vec<*const c_char>, bool) =
                    match if self.wild { self.rng.below(5) } else { 1 } {
                        0 => (vec![], false),
                        1 => (vec![known.as_ptr()], false),
                        2 => (vec![known.as_ptr(), unknown.as_ptr()], true),
                        3 => (vec![std::ptr::null()], true),
                        _ => (vec![known.as_ptr(); 3], false),
                    };
                let null_array = !cats.is_empty() && self.bad(0.1);
                let p = if null_array {
                    std::ptr::null()
                } else {
                    cats.as_ptr()
                };
                // Logging stays off: the tests read only errors.
                let st = fmi2SetDebugLogging(c, FMI2_FALSE, cats.len(), p);
                self.judge(f, None, st, bad || null_array, Self::unchanged);
            }
            "fmi2SetupExperiment" => {
                let start = if self.wild {
                    *self.rng.pick(&[0.0, 0.0, 0.0, 0.5, -1.0, f64::NAN, 1e9])
                } else {
                    0.0
                };
                let stop_defined = self.bad(0.3);
                let stop = *self
                    .rng
                    .pick(&[start + 1.0, start + 100.0, start - 1.0, f64::NAN]);
                let tol = self.bad(0.3);
                let st = fmi2SetupExperiment(
                    c,
                    i32::from(tol),
                    *self.rng.pick(&[1e-6, 0.0, f64::NAN]),
                    start,
                    i32::from(stop_defined),
                    stop,
                );
                let bad = !start.is_finite() || (stop_defined && (stop.is_nan() || stop < start));
                self.judge(f, None, st, bad, Self::unchanged);
                if st == Fmi2Status::Ok {
                    self.time = Some(start);
                }
            }
            "fmi2EnterInitializationMode" => {
                let st = fmi2EnterInitializationMode(c);
                self.judge(f, None, st, false, |_| INIT);
            }
            "fmi2ExitInitializationMode" => {
                let st = fmi2ExitInitializationMode(c);
                self.judge(
                    f,
                    None,
                    st,
                    false,
                    move |_| if me { EVENT } else { STEP_COMPLETE },
                );
                if st == Fmi2Status::Ok && self.time.is_none() {
                    self.time = Some(0.0);
                }
            }
            "fmi2Terminate" => {
                let st = fmi2Terminate(c);
                self.judge(f, None, st, false, |_| TERMINATED);
            }
            "fmi2Reset" => {
                let st = fmi2Reset(c);
                self.judge(f, None, st, false, |_| INSTANTIATED);
                if st == Fmi2Status::Ok {
                    self.time = Some(0.0);
                }
            }
            "fmi2GetReal" | "fmi2GetInteger" | "fmi2GetBoolean" | "fmi2GetString" => {
                let ty = match f {
                    "fmi2GetReal" => VarType::Real,
                    "fmi2GetInteger" => VarType::Integer,
                    "fmi2GetBoolean" => VarType::Boolean,
                    _ => VarType::String,
                };
                let (vrs, bad) = self.vrs(ty);
                let null = !vrs.is_empty() && self.bad(0.05);
                let n = vrs.len();
                let vp = if null { std::ptr::null() } else { vrs.as_ptr() };
                let st = match ty {
                    VarType::Real => {
                        let mut out = vec![0.0; n];
                        fmi2GetReal(c, vp, n, out.as_mut_ptr())
                    }
                    VarType::Integer => {
                        let mut out = vec![0; n];
                        fmi2GetInteger(c, vp, n, out.as_mut_ptr())
                    }
                    VarType::Boolean => {
                        let mut out = vec![0; n];
                        fmi2GetBoolean(c, vp, n, out.as_mut_ptr())
                    }
                    VarType::String => {
                        let mut out: Vec<*const c_char> = vec![std::ptr::null(); n];
                        let st = fmi2GetString(c, vp, n, out.as_mut_ptr());
                        if st == Fmi2Status::Ok && out.iter().any(|p| p.is_null()) {
                            self.fail("fmi2GetString returned a NULL string".into());
                        }
                        st
                    }
                };
                self.judge(f, Some(&vrs), st, bad || null, Self::unchanged);
            }
            "fmi2SetReal" | "fmi2SetInteger" | "fmi2SetBoolean" | "fmi2SetString" => {
                let ty = match f {
                    "fmi2SetReal" => VarType::Real,
                    "fmi2SetInteger" => VarType::Integer,
                    "fmi2SetBoolean" => VarType::Boolean,
                    _ => VarType::String,
                };
                let (vrs, bad) = self.vrs(ty);
                let null = !vrs.is_empty() && self.bad(0.05);
                let n = vrs.len();
                let vp = if null { std::ptr::null() } else { vrs.as_ptr() };
                let st = match ty {
                    VarType::Real => {
                        let v: Vec<f64> = vrs.iter().map(|&vr| self.real_value(vr)).collect();
                        fmi2SetReal(c, vp, n, v.as_ptr())
                    }
                    VarType::Integer => {
                        let v: Vec<i32> = (0..n)
                            .map(|_| *self.rng.pick(&[0, 1, 2, 3, 7, -1, i32::MAX]))
                            .collect();
                        fmi2SetInteger(c, vp, n, v.as_ptr())
                    }
                    VarType::Boolean => {
                        let v: Vec<i32> =
                            (0..n).map(|_| *self.rng.pick(&[0, 1, 1, 2, -1])).collect();
                        fmi2SetBoolean(c, vp, n, v.as_ptr())
                    }
                    VarType::String => {
                        let texts: Vec<CString> = (0..n)
                            .map(|_| {
                                CString::new(*self.rng.pick(&[
                                    "",
                                    "paper",
                                    "full",
                                    "nominal",
                                    "noise",
                                    "wind",
                                    "pid",
                                    "fuzzy",
                                    "garbage",
                                    "[reference\nkind =",
                                    "seed = 3",
                                    "[formation]\nvehicles = 7",
                                ]))
                                .unwrap()
                            })
                            .collect();
                        let mut ptrs: Vec<*const c_char> =
                            texts.iter().map(|t| t.as_ptr()).collect();
                        if !ptrs.is_empty() && self.bad(0.1) {
                            let k = self.rng.below(ptrs.len());
                            ptrs[k] = std::ptr::null();
                        }
                        fmi2SetString(c, vp, n, ptrs.as_ptr())
                    }
                };
                self.judge(f, Some(&vrs), st, bad || null, Self::unchanged);
            }
            "fmi2GetFMUstate" => {
                let (mut h, which) = self.state_arg(donors, true);
                let before = h;
                let null_ptr = self.bad(0.03);
                let st = if null_ptr {
                    fmi2GetFMUstate(c, std::ptr::null_mut())
                } else {
                    fmi2GetFMUstate(c, &mut h)
                };
                let valid_target = match which {
                    None => before.is_null(),
                    Some(i) => self.states[i].live && self.states[i].same_model,
                };
                let taken = self.at;
                self.judge(f, None, st, null_ptr || !valid_target, Self::unchanged);
                if st == Fmi2Status::Ok {
                    match which {
                        Some(i) => {
                            if h != before {
                                self.fail(
                                    "fmi2GetFMUstate replaced a state it should update".into(),
                                );
                            }
                            self.states[i].taken_in = taken;
                            self.states[i].time = self.time;
                        }
                        None => self.states.push(StateRef {
                            handle: h,
                            same_model: true,
                            live: true,
                            taken_in: taken,
                            time: self.time,
                        }),
                    }
                } else if !null_ptr && h != before {
                    self.fail("a refused fmi2GetFMUstate changed the state argument".into());
                }
            }
            "fmi2SetFMUstate" => {
                let (h, which) = self.state_arg(donors, true);
                let st = fmi2SetFMUstate(c, h);
                let (valid, to, time) = match which {
                    Some(i) => {
                        let s = &self.states[i];
                        let to = s.taken_in & self.table.all;
                        (s.live && s.same_model && to != 0, to, s.time)
                    }
                    None => (false, 0, None),
                };
                self.judge(f, None, st, !valid, move |_| to);
                if st == Fmi2Status::Ok {
                    self.time = time;
                }
            }
            "fmi2FreeFMUstate" => {
                let (mut h, which) = self.state_arg(donors, true);
                let before = h;
                let st = fmi2FreeFMUstate(c, &mut h);
                let valid = match which {
                    None => before.is_null(),
                    Some(i) => self.states[i].live && self.states[i].same_model,
                };
                self.judge(f, None, st, !valid, Self::unchanged);
                if st == Fmi2Status::Ok {
                    if !h.is_null() {
                        self.fail("fmi2FreeFMUstate left the state argument set".into());
                    }
                    if let Some(i) = which {
                        self.states[i].live = false;
                    }
                } else if h != before {
                    self.fail("a refused fmi2FreeFMUstate changed the state argument".into());
                }
            }
            "fmi2SerializedFMUstateSize" | "fmi2SerializeFMUstate" => {
                let (h, which) = self.state_arg(donors, true);
                let valid = which.is_some_and(|i| self.states[i].live && self.states[i].same_model);
                let mut size = 0usize;
                let st = fmi2SerializedFMUstateSize(c, h, &mut size);
                self.judge(
                    "fmi2SerializedFMUstateSize",
                    None,
                    st,
                    !valid,
                    Self::unchanged,
                );
                if f == "fmi2SerializeFMUstate" && st == Fmi2Status::Ok {
                    let short = self.bad(0.1);
                    let n = if short { size / 2 } else { size };
                    let mut buf = vec![0u8; n];
                    let st = fmi2SerializeFMUstate(c, h, buf.as_mut_ptr() as *mut Fmi2Byte, n);
                    self.judge(f, None, st, short, Self::unchanged);
                    if st == Fmi2Status::Ok {
                        let s = &self.states[which.unwrap()];
                        self.bytes.push(Bytes {
                            bytes: buf,
                            valid: true,
                            taken_in: s.taken_in,
                            time: s.time,
                        });
                    }
                }
            }
            "fmi2DeSerializeFMUstate" => {
                let mut b = if !self.bytes.is_empty() && self.rng.chance(0.6) {
                    self.bytes[self.rng.below(self.bytes.len())].clone()
                } else {
                    let (subject, _, bytes, phase) =
                        &donors.states[self.rng.below(donors.states.len())];
                    Bytes {
                        bytes: bytes.clone(),
                        valid: subject.kind() == self.subject.kind(),
                        taken_in: *phase,
                        time: Some(0.0),
                    }
                };
                match self.rng.below(8) {
                    0 if !b.bytes.is_empty() => {
                        let k = self.rng.below(b.bytes.len());
                        b.bytes[k] ^= 1 << self.rng.below(8);
                        b.valid = false;
                    }
                    // Cut short (a cut at the full length would leave valid bytes).
                    1 if !b.bytes.is_empty() => {
                        let k = self.rng.below(b.bytes.len());
                        b.bytes.truncate(k);
                        b.valid = false;
                    }
                    _ => {}
                }
                let (mut h, which) = if self.rng.chance(0.7) {
                    (std::ptr::null_mut(), None)
                } else {
                    self.state_arg(donors, false)
                };
                let before = h;
                let target_ok = match which {
                    None => before.is_null(),
                    Some(i) => self.states[i].live && self.states[i].same_model,
                };
                let st = fmi2DeSerializeFMUstate(
                    c,
                    b.bytes.as_ptr() as *const Fmi2Byte,
                    b.bytes.len(),
                    &mut h,
                );
                self.judge(f, None, st, !b.valid || !target_ok, Self::unchanged);
                if st == Fmi2Status::Ok {
                    match which {
                        Some(i) => {
                            self.states[i].taken_in = b.taken_in;
                            self.states[i].time = b.time;
                        }
                        None => self.states.push(StateRef {
                            handle: h,
                            same_model: true,
                            live: true,
                            taken_in: b.taken_in,
                            time: b.time,
                        }),
                    }
                } else if h != before {
                    self.fail(
                        "a refused fmi2DeSerializeFMUstate changed the state argument".into(),
                    );
                }
            }
            "fmi2GetDirectionalDerivative" => {
                // QuadPlant in Model Exchange provides it: d der(vx) / d pitch, or a
                // parameter as the unknown and the known (refused). Every other subject
                // declares providesDirectionalDerivative = false: always refused.
                let valid = self.subject.me() && self.rng.below(2) == 0;
                let t = &self.model.table;
                let (unknown, known) = if valid {
                    let at = |name: &str| t.position(name).expect("QuadPlant variable") as u32;
                    ([at("der(vx)")], [at("pitch")])
                } else {
                    ([0u32], [0u32])
                };
                let dv = [1.0];
                let mut out = [0.0];
                let st = fmi2GetDirectionalDerivative(
                    c,
                    unknown.as_ptr(),
                    1,
                    known.as_ptr(),
                    1,
                    dv.as_ptr(),
                    out.as_mut_ptr(),
                );
                self.judge(f, None, st, !valid, Self::unchanged);
            }
            "fmi2SetRealInputDerivatives" | "fmi2GetRealOutputDerivatives" => {
                let vr = [0u32];
                let order = [1];
                let mut v = [0.0];
                let st = if f == "fmi2SetRealInputDerivatives" {
                    fmi2SetRealInputDerivatives(c, vr.as_ptr(), 1, order.as_ptr(), v.as_ptr())
                } else {
                    fmi2GetRealOutputDerivatives(c, vr.as_ptr(), 1, order.as_ptr(), v.as_mut_ptr())
                };
                self.judge(f, None, st, true, Self::unchanged);
            }
            "fmi2CancelStep" => {
                let st = fmi2CancelStep(c);
                self.judge(f, None, st, true, Self::unchanged);
            }
            "fmi2DoStep" => {
                let h = if !self.wild || self.rng.chance(0.75) {
                    if self.subject == Subject::ControllerCs {
                        // Divisors of its ctrl.period (2 ms) and two steps it refuses.
                        *self.rng.pick(&[0.002, 0.001, 0.0105, 0.0005, 0.003])
                    } else if self.subject == Subject::WindCs {
                        // Its sim.dt (1 ms) and two steps it refuses.
                        *self.rng.pick(&[0.001, 0.001, 0.0105, 0.001, 0.002])
                    } else {
                        *self.rng.pick(&[0.01, 0.01, 0.0105, 0.001, 0.05])
                    }
                } else {
                    *self
                        .rng
                        .pick(&[0.0, -0.01, f64::NAN, f64::INFINITY, 3600.5, 1e6, 1e12, 0.2])
                };
                let now = self.time.unwrap_or(0.0);
                let cp = if !self.bad(0.1) {
                    now
                } else {
                    *self.rng.pick(&[now + 0.5, f64::NAN, -1.0])
                };
                let st = fmi2DoStep(c, cp, h, FMI2_TRUE);
                let bad = !(h > 0.0 && h.is_finite()) || h > 3600.0 || !cp.is_finite();
                self.judge(f, None, st, bad, |_| STEP_COMPLETE);
                if st == Fmi2Status::Ok {
                    self.time = Some(cp + h);
                }
            }
            "fmi2GetStatus"
            | "fmi2GetRealStatus"
            | "fmi2GetIntegerStatus"
            | "fmi2GetBooleanStatus"
            | "fmi2GetStringStatus" => {
                let kind = *self.rng.pick(&[0, 1, 2, 3, 2, 3, 9, -1]);
                let null = self.bad(0.05);
                let mut value = [0u8; 16];
                let p = if null {
                    std::ptr::null_mut()
                } else {
                    value.as_mut_ptr() as *mut c_void
                };
                let st = match f {
                    "fmi2GetStatus" => fmi2GetStatus(c, kind, p as *mut Fmi2Status),
                    "fmi2GetRealStatus" => fmi2GetRealStatus(c, kind, p as *mut f64),
                    "fmi2GetIntegerStatus" => fmi2GetIntegerStatus(c, kind, p as *mut i32),
                    "fmi2GetBooleanStatus" => fmi2GetBooleanStatus(c, kind, p as *mut i32),
                    _ => fmi2GetStringStatus(c, kind, p as *mut *const c_char),
                };
                self.judge(f, None, st, null, Self::unchanged);
                if st == Fmi2Status::Ok && f == "fmi2GetRealStatus" && kind == 2 {
                    self.time = Some(f64::from_ne_bytes(value[..8].try_into().unwrap()));
                }
            }
            "fmi2EnterEventMode" => {
                let st = fmi2EnterEventMode(c);
                self.judge(f, None, st, false, |_| EVENT);
            }
            "fmi2NewDiscreteStates" => {
                let null = self.bad(0.05);
                let mut info = std::mem::zeroed::<Fmi2EventInfo>();
                let st = fmi2NewDiscreteStates(
                    c,
                    if null {
                        std::ptr::null_mut()
                    } else {
                        &mut info
                    },
                );
                self.judge(f, None, st, null, Self::unchanged);
            }
            "fmi2EnterContinuousTimeMode" => {
                let st = fmi2EnterContinuousTimeMode(c);
                self.judge(f, None, st, false, |_| CONTINUOUS);
            }
            "fmi2CompletedIntegratorStep" => {
                let null = self.bad(0.05);
                let (mut e, mut t) = (0, 0);
                let st = if null {
                    fmi2CompletedIntegratorStep(c, FMI2_TRUE, std::ptr::null_mut(), &mut t)
                } else {
                    fmi2CompletedIntegratorStep(c, FMI2_TRUE, &mut e, &mut t)
                };
                self.judge(f, None, st, null, Self::unchanged);
            }
            "fmi2SetTime" => {
                let now = self.time.unwrap_or(0.0);
                let t = if self.wild {
                    *self
                        .rng
                        .pick(&[now, now + 0.01, now + 0.001, f64::NAN, f64::INFINITY])
                } else {
                    now + 0.001
                };
                let st = fmi2SetTime(c, t);
                self.judge(f, None, st, !t.is_finite(), Self::unchanged);
                if st == Fmi2Status::Ok {
                    self.time = Some(t);
                }
            }
            "fmi2SetContinuousStates"
            | "fmi2GetEventIndicators"
            | "fmi2GetContinuousStates"
            | "fmi2GetDerivatives"
            | "fmi2GetNominalsOfContinuousStates" => {
                let declared = if f == "fmi2GetEventIndicators" {
                    self.model.table.info.number_of_event_indicators
                } else {
                    self.model.table.states().len()
                };
                let n = if !self.bad(0.2) {
                    declared
                } else {
                    *self.rng.pick(&[0usize, 1, 11, 13, 1000])
                };
                let null = n > 0 && self.bad(0.05);
                let mut v = vec![0.0f64; n];
                if f == "fmi2SetContinuousStates" {
                    for x in &mut v {
                        *x = if !self.bad(0.1) {
                            self.rng.unit() * 2.0
                        } else {
                            *self.rng.pick(&[f64::NAN, f64::INFINITY, 1e300])
                        };
                    }
                }
                let p = if null {
                    std::ptr::null_mut()
                } else {
                    v.as_mut_ptr()
                };
                let st = match f {
                    "fmi2SetContinuousStates" => fmi2SetContinuousStates(c, p, n),
                    "fmi2GetEventIndicators" => fmi2GetEventIndicators(c, p, n),
                    "fmi2GetContinuousStates" => fmi2GetContinuousStates(c, p, n),
                    "fmi2GetDerivatives" => fmi2GetDerivatives(c, p, n),
                    _ => fmi2GetNominalsOfContinuousStates(c, p, n),
                };
                let bad_values = f == "fmi2SetContinuousStates" && v.iter().any(|x| !x.is_finite());
                self.judge(
                    f,
                    None,
                    st,
                    null || n != declared || bad_values,
                    Self::unchanged,
                );
            }
            other => panic!("no generator for {other}"),
        }
    }

    /// Frees what the sequence holds and checks the log.
    unsafe fn finish(&mut self) {
        if self.at != START_END {
            if self.rng.chance(0.5) {
                for i in 0..self.states.len() {
                    let s = &self.states[i];
                    if s.live && s.same_model {
                        let mut h = s.handle;
                        // Allowed in every state an instance can be in (start/end excepted).
                        let st = fmi2FreeFMUstate(self.c, &mut h);
                        if st != Fmi2Status::Ok {
                            self.fail(format!("freeing a live state at the end: {st:?}"));
                        }
                        self.states[i].live = false;
                    }
                }
            }
            fmi2FreeInstance(self.c);
            self.freed.push(self.c);
        }
        let caught = self.host.panics();
        if !caught.is_empty() {
            self.fail(format!("the panic guard caught: {caught:?}"));
        }
        self.graveyard.extend(self.freed.iter().copied());
        let keep = self.graveyard.len().saturating_sub(64);
        self.graveyard.drain(..keep);
    }
}

#[test]
fn random_call_sequences_get_the_statuses_the_standard_allows() {
    let sequences = count_from_env("QUADFORM_SEQUENCES", 10_000);
    let me_table = Table::new(&ME_COLUMNS, ME_TABLE);
    let cs_table = Table::new(&CS_COLUMNS, CS_TABLE);
    let vars = |m: &Model| -> Vec<Var> {
        let states: Vec<usize> = m.table.states().iter().map(|&(s, _)| s).collect();
        m.table
            .vars
            .iter()
            .enumerate()
            .map(|(i, v)| Var {
                causality: v.causality,
                variability: v.variability,
                initial: v.initial,
                state: states.contains(&i),
            })
            .collect()
    };
    let plant_vars = vars(plant_model());
    let formation_vars = vars(formation_model());
    let plant_typed = typed(plant_model());
    let formation_typed = typed(formation_model());
    let controller_vars = vars(controller_model());
    let controller_typed = typed(controller_model());
    let wind_vars = vars(wind_model());
    let wind_typed = typed(wind_model());
    let start = Instant::now();
    let mut tally = Tally::default();
    let mut graveyard = Vec::new();
    // SAFETY: every call below is one an importer may make; handles the library must refuse
    // are refused without being read (design §10.1).
    unsafe {
        let donors = Donors::new();
        let mut rng = Rng(0x0C0F_FEE0);
        for k in 0..sequences {
            let subject = match rng.below(20) {
                0..=8 => Subject::PlantCs,
                9..=14 => Subject::PlantMe,
                15..=16 => Subject::FormationCs,
                17..=18 => Subject::ControllerCs,
                _ => Subject::WindCs,
            };
            let mut seq = Sequence {
                subject,
                model: subject.model(),
                table: if subject.me() { &me_table } else { &cs_table },
                vars: match subject.kind() {
                    0 => &plant_vars,
                    1 => &formation_vars,
                    2 => &controller_vars,
                    _ => &wind_vars,
                },
                typed: match subject.kind() {
                    0 => &plant_typed,
                    1 => &formation_typed,
                    2 => &controller_typed,
                    _ => &wind_typed,
                },
                host: Host::new(),
                c: std::ptr::null_mut(),
                freed: Vec::new(),
                states: Vec::new(),
                bytes: Vec::new(),
                at: START_END,
                time: None,
                rng: Rng(0x5EC0_0000 + k as u64),
                wild: true,
                log: Vec::new(),
                tally: &mut tally,
                graveyard: &mut graveyard,
            };
            let calls = 10 + seq.rng.below(45);
            for _ in 0..calls {
                seq.call(&donors);
            }
            seq.finish();
            tally.sequences += 1;
        }
        donors.free();
    }
    let elapsed = start.elapsed().as_secs_f64();
    eprintln!(
        "{} sequences, {} calls in {elapsed:.1} s; {} illegal calls refused, {} errors, {} discards",
        tally.sequences, tally.calls, tally.refused_illegal, tally.errors, tally.discards
    );
    for (i, n) in tally.visited.iter().enumerate() {
        eprintln!("  {:>20}: reached {n} times", STATE_NAMES[i]);
    }
    // Every state of both interfaces was reached (stepInProgress and stepCanceled cannot be:
    // fmi2DoStep is synchronous; fatal never is).
    let _ = (STEP_IN_PROGRESS, STEP_CANCELED, FATAL);
    if sequences >= 1000 {
        for s in [
            INSTANTIATED,
            INIT,
            EVENT,
            CONTINUOUS,
            STEP_COMPLETE,
            STEP_FAILED,
            TERMINATED,
            ERROR,
        ] {
            let i = s.trailing_zeros() as usize;
            assert!(
                tally.visited[i] > 0,
                "no sequence reached {}",
                STATE_NAMES[i]
            );
        }
    }
    // Nothing is left behind: every instance and FMU state was freed.
    assert_eq!(quadform_fmu::fmi2::live_handles(), (0, 0));
    cleanup();
}
