//! Calling the library's exported FMI functions directly, in this process (the rlib the
//! cdylib is made of): the fuzz and call-sequence tests make hundreds of thousands of calls,
//! which dlopen and an unpacked archive per instance would only slow down.
//!
//! [`Host`] is one importer's logger (componentEnvironment): it keeps every message, so a
//! test can assert that the panic guard never caught anything. [`Model`] has the resources
//! directory (a start.toml written from the crate's own tables) and the GUID of each model.
#![allow(dead_code)]

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::path::PathBuf;
use std::sync::{Mutex, OnceLock};

use quadform_fmi_import::file_uri;
use quadform_fmu::ffi::*;
use quadform_fmu::fmi2::*;
use quadform_fmu::models::{controller, formation, plant, wind};
use quadform_fmu::variables::VariableTable;

/// The text the panic guard logs (design §10.1); a test asserts it never appears.
pub const PANIC_MARK: &str = "internal error";

/// One logged message.
#[derive(Debug, Clone)]
pub struct Record {
    pub status: i32,
    pub category: String,
    pub message: String,
}

/// An importer's logger: every message, in order.
#[derive(Default)]
pub struct Host {
    pub records: Mutex<Vec<Record>>,
}

unsafe fn text(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        CStr::from_ptr(p).to_string_lossy().into_owned()
    }
}

/// The logger: called with format "%s" and the message as the one variadic argument, which
/// the x86-64 and AArch64 System V ABIs pass where a fixed sixth argument is read.
unsafe extern "C" fn log(
    env: *mut c_void,
    _name: *const c_char,
    status: c_int,
    category: *const c_char,
    format: *const c_char,
    arg: *const c_char,
) {
    if env.is_null() {
        return;
    }
    let host = &*(env as *const Host);
    let fmt = text(format);
    let message = if fmt == "%s" { text(arg) } else { fmt };
    if let Ok(mut r) = host.records.lock() {
        r.push(Record {
            status,
            category: text(category),
            message,
        });
    }
}

impl Host {
    pub fn new() -> Box<Host> {
        Box::default()
    }

    /// The callbacks of this host (it must outlive every instance made with them).
    pub fn callbacks(&self) -> Fmi2CallbackFunctions {
        // SAFETY: see `log`: one pointer-sized argument after the format, as "%s" passes it.
        let logger = unsafe {
            std::mem::transmute::<
                unsafe extern "C" fn(
                    *mut c_void,
                    *const c_char,
                    c_int,
                    *const c_char,
                    *const c_char,
                    *const c_char,
                ),
                unsafe extern "C" fn(
                    *mut c_void,
                    *const c_char,
                    c_int,
                    *const c_char,
                    *const c_char,
                    ...
                ),
            >(log)
        };
        Fmi2CallbackFunctions {
            logger: Some(logger),
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: self as *const Host as *mut c_void,
        }
    }

    /// Messages the panic guard wrote, if any.
    pub fn panics(&self) -> Vec<String> {
        self.records
            .lock()
            .map(|r| {
                r.iter()
                    .filter(|m| m.message.contains(PANIC_MARK) || m.message.contains("panicked"))
                    .map(|m| m.message.clone())
                    .collect()
            })
            .unwrap_or_default()
    }

    pub fn last(&self) -> String {
        self.records
            .lock()
            .ok()
            .and_then(|r| r.last().map(|m| m.message.clone()))
            .unwrap_or_default()
    }

    pub fn clear(&self) {
        if let Ok(mut r) = self.records.lock() {
            r.clear();
        }
    }
}

/// A model as the tests instantiate it: its table, GUID and a resources directory with its
/// start.toml.
pub struct Model {
    pub table: VariableTable,
    pub guid: CString,
    pub uri: CString,
    pub name: &'static str,
    pub model_exchange: bool,
}

fn resources(name: &str, start: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "quadform-fmu-direct-{}-{name}/resources",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("start.toml"), start).unwrap();
    dir
}

fn model(name: &'static str, table: VariableTable, start: &str) -> Model {
    let dir = resources(name, start);
    Model {
        guid: CString::new(table.guid()).unwrap(),
        uri: CString::new(file_uri(&dir)).unwrap(),
        model_exchange: table.info.model_exchange,
        table,
        name,
    }
}

/// QuadPlant with its compiled defaults.
pub fn plant_model() -> &'static Model {
    static M: OnceLock<Model> = OnceLock::new();
    M.get_or_init(|| {
        let t = plant::default_table();
        let start = plant::variables::start_toml(&t).unwrap();
        model("QuadPlant", t, &start)
    })
}

/// QuadFormation with three vehicles and its compiled defaults.
pub fn formation_model() -> &'static Model {
    static M: OnceLock<Model> = OnceLock::new();
    M.get_or_init(|| {
        let s = formation::canonical_scenario(3);
        let t = formation::table(3, &s).unwrap();
        model(
            "QuadFormation",
            t,
            &formation::start_toml_of(&s, "the fuzz and call-sequence tests"),
        )
    })
}

/// QuadController with its compiled defaults.
pub fn controller_model() -> &'static Model {
    static M: OnceLock<Model> = OnceLock::new();
    M.get_or_init(|| {
        let s = controller::variables::canonical_scenario();
        let t = controller::variables::table(&s).unwrap();
        model("QuadController", t, &controller::package::start_toml(&s))
    })
}

/// QuadWind for three vehicles with its compiled defaults.
pub fn wind_model() -> &'static Model {
    static M: OnceLock<Model> = OnceLock::new();
    M.get_or_init(|| {
        let s = controller::variables::canonical_scenario();
        let t = wind::table(3, &s).unwrap();
        model("QuadWind", t, &controller::package::start_toml(&s))
    })
}

/// Removes the resources directories (call once at the end of a test binary, optional).
pub fn cleanup() {
    for name in ["QuadPlant", "QuadFormation", "QuadController", "QuadWind"] {
        let _ = std::fs::remove_dir_all(
            std::env::temp_dir().join(format!("quadform-fmu-direct-{}-{name}", std::process::id())),
        );
    }
}

/// fmi2Instantiate of `m` for `interface` (0 ME, 1 CS), logging to `host`.
pub fn instantiate(m: &Model, host: &Host, interface: i32) -> Fmi2Component {
    let cb = host.callbacks();
    let name = CString::new(m.name).unwrap();
    // SAFETY: valid strings and callbacks; `host` outlives the instance (the caller's duty).
    unsafe {
        fmi2Instantiate(
            name.as_ptr(),
            interface,
            m.guid.as_ptr(),
            m.uri.as_ptr(),
            &cb,
            FMI2_FALSE,
            FMI2_FALSE,
        )
    }
}

/// An instance set up at t = 0 and initialised (CS: StepComplete, ME: EventMode).
pub fn initialised(m: &Model, host: &Host, interface: i32) -> Fmi2Component {
    let c = instantiate(m, host, interface);
    assert!(!c.is_null(), "instantiate: {}", host.last());
    // SAFETY: c is a live instance.
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), Fmi2Status::Ok);
        assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::Ok);
        assert_eq!(fmi2ExitInitializationMode(c), Fmi2Status::Ok);
    }
    c
}

/// The value reference of a variable by name.
pub fn vr(m: &Model, name: &str) -> u32 {
    m.table
        .position(name)
        .unwrap_or_else(|| panic!("no variable {name}")) as u32
}

/// SplitMix64: a small seeded generator (tests stay reproducible from their seed).
#[derive(Debug, Clone)]
pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in 0..n (n > 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }

    /// True with probability p.
    pub fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// A count from the environment (for long runs), else `default`.
pub fn count_from_env(var: &str, default: usize) -> usize {
    std::env::var(var)
        .ok()
        .and_then(|v| v.replace('_', "").parse().ok())
        .unwrap_or(default)
}
