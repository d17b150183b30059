//! An FMI 2.0 importer on libloading: unpack an .fmu, read its modelDescription.xml, load the
//! linux64 binary, instantiate, and drive it as Co-Simulation or Model Exchange.
//!
//! - [`Fmu::open`] unpacks to a private temporary directory (removed on drop) and parses the
//!   description; the shared library is loaded once per interface and shared by its instances.
//! - [`Instance`] is a thin safe wrapper: every FMI call returns the FMU's [`Status`] as is, so
//!   callers (and tests) can make illegal calls and see the answer; [`Status::check`] turns it
//!   into a `Result`. Log messages are captured per instance ([`Instance::logs`]).
//! - [`driver`] has the two simulation loops: fmpy's Co-Simulation call sequence and a
//!   fixed-step RK4 Model Exchange driver.
//!
//! The logger handed to FMUs reads the message when the format is exactly "%s" (what the FMI
//! standard recommends and quadform's FMUs do); any other format is recorded verbatim.

mod api;
mod archive;
pub mod description;
pub mod driver;
mod instance;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use thiserror::Error;

pub use api::Api;
pub use archive::Unpacked;
pub use description::{Causality, ModelDescription, ScalarVariable, VarType};
pub use instance::{EventInfo, FmuState, Instance, LogRecord, Status};

/// The two FMI 2.0 interfaces.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Interface {
    ModelExchange,
    CoSimulation,
}

impl Interface {
    /// `fmi2Type` value.
    pub fn raw(self) -> i32 {
        match self {
            Interface::ModelExchange => 0,
            Interface::CoSimulation => 1,
        }
    }
}

/// Importer errors.
#[derive(Debug, Error)]
pub enum FmiError {
    #[error("I/O error on {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path} is not a valid FMU archive: {message}")]
    Archive { path: PathBuf, message: String },
    #[error("modelDescription.xml: {0}")]
    Description(String),
    #[error("cannot load {path}: {message}")]
    Load { path: PathBuf, message: String },
    #[error("the FMU does not provide {0:?}")]
    NoInterface(Interface),
    #[error("fmi2Instantiate returned NULL for {name}{log}")]
    Instantiate { name: String, log: String },
    #[error("{function} returned {status:?}{log}")]
    Call {
        function: &'static str,
        status: Status,
        log: String,
    },
    #[error("no variable named {0}")]
    UnknownVariable(String),
    #[error("{0}")]
    Other(String),
}

/// An unpacked, parsed FMU with its binaries loaded on demand.
pub struct Fmu {
    pub description: ModelDescription,
    libraries: std::sync::Mutex<HashMap<Interface, Arc<Api>>>,
    // Dropped last: the libraries above must be unloaded before their files are removed.
    unpacked: Unpacked,
}

impl Fmu {
    /// Unpacks `path` into a fresh temporary directory and reads its description.
    pub fn open(path: &Path) -> Result<Fmu, FmiError> {
        let unpacked = Unpacked::new(path)?;
        let xml_path = unpacked.dir().join("modelDescription.xml");
        let xml = std::fs::read_to_string(&xml_path).map_err(|source| FmiError::Io {
            path: xml_path.clone(),
            source,
        })?;
        let description = ModelDescription::parse(&xml)?;
        Ok(Fmu {
            description,
            libraries: std::sync::Mutex::new(HashMap::new()),
            unpacked,
        })
    }

    /// Directory the FMU was unpacked to.
    pub fn dir(&self) -> &Path {
        self.unpacked.dir()
    }

    /// `file://` URI of the resources directory (the fmuResourceLocation argument).
    pub fn resource_uri(&self) -> String {
        file_uri(&self.dir().join("resources"))
    }

    /// Path of the linux64 binary of an interface.
    pub fn binary_path(&self, interface: Interface) -> Result<PathBuf, FmiError> {
        let id = self
            .description
            .model_identifier(interface)
            .ok_or(FmiError::NoInterface(interface))?;
        Ok(self
            .dir()
            .join("binaries")
            .join("linux64")
            .join(format!("{id}.so")))
    }

    /// The loaded library of an interface (loaded on first use).
    pub fn api(&self, interface: Interface) -> Result<Arc<Api>, FmiError> {
        let mut libs = self
            .libraries
            .lock()
            .map_err(|_| FmiError::Other("library table poisoned".into()))?;
        if let Some(a) = libs.get(&interface) {
            return Ok(a.clone());
        }
        let path = self.binary_path(interface)?;
        let api = Api::load(&path)?;
        if let Some(f) = api.lacks(interface) {
            return Err(FmiError::Load {
                path,
                message: format!("{f}: not exported, and the {interface:?} interface needs it"),
            });
        }
        let api = Arc::new(api);
        libs.insert(interface, api.clone());
        Ok(api)
    }

    /// Unloads the libraries (after every instance is gone), so the next [`Fmu::api`] loads
    /// them afresh. Returns false when an instance still holds one.
    pub fn unload(&self) -> bool {
        match self.libraries.lock() {
            Ok(mut libs) => {
                let free = libs.values().all(|a| Arc::strong_count(a) == 1);
                if free {
                    libs.clear();
                }
                free
            }
            Err(_) => false,
        }
    }

    /// fmi2Instantiate with this FMU's GUID and resources.
    pub fn instantiate(
        &self,
        name: &str,
        interface: Interface,
        logging_on: bool,
    ) -> Result<Instance, FmiError> {
        let api = self.api(interface)?;
        Instance::new(
            api,
            name,
            interface,
            &self.description.guid,
            Some(&self.resource_uri()),
            logging_on,
        )
    }

    /// A variable by name.
    pub fn variable(&self, name: &str) -> Result<&ScalarVariable, FmiError> {
        self.description
            .variable(name)
            .ok_or_else(|| FmiError::UnknownVariable(name.to_string()))
    }

    /// Value reference of a variable by name.
    pub fn vr(&self, name: &str) -> Result<u32, FmiError> {
        Ok(self.variable(name)?.value_reference)
    }
}

/// `file:///...` URI of a local path, percent-encoding what is not unreserved.
pub fn file_uri(path: &Path) -> String {
    let abs = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir()
            .map(|d| d.join(path))
            .unwrap_or_else(|_| path.to_path_buf())
    };
    let mut out = String::from("file://");
    for b in abs.to_string_lossy().bytes() {
        if b.is_ascii_alphanumeric() || b"/-._~".contains(&b) {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}
