//! The model interface of the FMI layer (design §10): what the instance state machine and the
//! `extern "C"` shims ask of a model. Each FMU model implements [`FmuModel`] in a file of its
//! own under `models/` and describes itself with one [`ModelEntry`]; the registry
//! (`registry.rs`) lists the entries. The shared FMI code knows no model by name.
//!
//! Values are addressed by the numbers of the variable table's [`Access`]: an input's
//! `Access::Input(id)`, a computed variable's `Access::Model(id)`. Parameters stay in the
//! instance's value vector and reach the model through [`Parameters`] when it is built.
//! Every hook a model may lack has a default that refuses with [`Unsupported`], so a
//! Co-Simulation model implements none of the Model Exchange ones.
//!
//! [`Access`]: crate::variables::Access

use std::any::Any;
use std::fmt;
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::variables::{ScalarValue, VarType, VariableTable};

/// Which interface the importer instantiated (`fmuType` of fmi2Instantiate).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interface {
    ModelExchange,
    CoSimulation,
}

/// What a model is built from: its table, the parameter and input values and the experiment.
pub struct Parameters<'a> {
    pub table: &'a VariableTable,
    /// One value per table variable, in table order (placeholders for computed ones).
    pub values: &'a [ScalarValue],
    /// Which of `values` the importer set (the others are start values).
    pub set_by_importer: &'a [bool],
    /// Importer time at which the model's t = 0 lies, s.
    pub start_time: f64,
    /// The configuration text [`ModelEntry::find`] returned, if the model keeps one.
    pub base_config: Option<&'a str>,
}

/// Why a communication step failed (the step returns fmi2Discard, design §10.1).
#[derive(Debug, Clone, PartialEq)]
pub struct Diverged {
    /// Importer time of the last finite state, s.
    pub last_good_time: f64,
    pub message: String,
}

/// A hook the model does not implement.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unsupported {
    /// Continuous states, derivatives, event indicators, event handling, fmi2SetTime.
    ModelExchange,
    /// Parameters that change while the model runs.
    Tunables,
    /// An input of this type.
    Input(VarType),
    /// A computed variable of this type.
    Output(VarType),
}

impl fmt::Display for Unsupported {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Unsupported::ModelExchange => write!(f, "the model has no Model Exchange interface"),
            Unsupported::Tunables => write!(f, "the model has no tunable parameters"),
            Unsupported::Input(t) => write!(f, "the model takes no {} inputs", t.xml_name()),
            Unsupported::Output(t) => write!(f, "the model computes no {} values", t.xml_name()),
        }
    }
}

/// The live model of one instance.
///
/// Time is the importer's clock: a model built with `start_time` t0 is at t0 until stepped.
/// Slices handed to the Model Exchange hooks have the lengths the table declares
/// (`VariableTable::states`, `ModelInfo::number_of_event_indicators`); the instance checks
/// them, and that values are finite, before calling.
///
/// `Send`: an importer may call an instance from any thread, one call at a time (FMI 2.0).
pub trait FmuModel: Send {
    /// Current model time on the importer's clock, s.
    fn time(&self, interface: Interface) -> f64;

    /// Co-Simulation: advances to importer time `target` (> the current time), s.
    fn step_to(&mut self, target: f64) -> Result<(), Diverged>;

    /// Co-Simulation: refuses a communication step of `h` s from the current time that this
    /// model cannot take (fmi2DoStep then returns fmi2Error with the message); every step by
    /// default.
    fn check_step(&self, _h: f64) -> Result<(), String> {
        Ok(())
    }

    /// The real computed under `Access::Model(id)`.
    fn get_real(&self, id: u32) -> f64;

    /// The integer computed under `Access::Model(id)`.
    fn get_integer(&self, _id: u32) -> Result<i32, Unsupported> {
        Err(Unsupported::Output(VarType::Integer))
    }

    /// The boolean computed under `Access::Model(id)`.
    fn get_boolean(&self, _id: u32) -> Result<bool, Unsupported> {
        Err(Unsupported::Output(VarType::Boolean))
    }

    /// The string computed under `Access::Model(id)`.
    fn get_string(&self, _id: u32) -> Result<String, Unsupported> {
        Err(Unsupported::Output(VarType::String))
    }

    /// Sets the real input `Access::Input(id)` (already checked finite).
    fn set_real_input(&mut self, _id: u32, _value: f64) -> Result<(), Unsupported> {
        Err(Unsupported::Input(VarType::Real))
    }

    /// Sets the integer input `Access::Input(id)`.
    fn set_integer_input(&mut self, _id: u32, _value: i32) -> Result<(), Unsupported> {
        Err(Unsupported::Input(VarType::Integer))
    }

    /// Sets the boolean input `Access::Input(id)`.
    fn set_boolean_input(&mut self, _id: u32, _value: bool) -> Result<(), Unsupported> {
        Err(Unsupported::Input(VarType::Boolean))
    }

    /// Sets the string input `Access::Input(id)`.
    fn set_string_input(&mut self, _id: u32, _value: &str) -> Result<(), Unsupported> {
        Err(Unsupported::Input(VarType::String))
    }

    /// Re-applies the tunable parameters of `values` (one per table variable) after
    /// validating them; on error nothing changes and the message names the parameter.
    fn set_tunables(&mut self, _values: &[ScalarValue]) -> Result<(), String> {
        Err(Unsupported::Tunables.to_string())
    }

    /// The complete dynamic state, for an FMUstate (design §10.4).
    fn snapshot(&self) -> Box<dyn ModelSnapshot>;

    /// Restores a snapshot of a model built from the same parameters.
    fn restore(&mut self, snapshot: &dyn ModelSnapshot) -> Result<(), String>;

    /// Model Exchange: sets the time, s.
    fn set_time(&mut self, _time: f64) -> Result<(), Unsupported> {
        Err(Unsupported::ModelExchange)
    }

    /// Model Exchange: the continuous states in Derivatives order.
    fn continuous_states(&self, _x: &mut [f64]) -> Result<(), Unsupported> {
        Err(Unsupported::ModelExchange)
    }

    /// Model Exchange: sets the continuous states.
    fn set_continuous_states(&mut self, _x: &[f64]) -> Result<(), Unsupported> {
        Err(Unsupported::ModelExchange)
    }

    /// Model Exchange: the time derivatives of the continuous states.
    fn derivatives(&self, _dx: &mut [f64]) -> Result<(), Unsupported> {
        Err(Unsupported::ModelExchange)
    }

    /// Model Exchange: the event indicators.
    fn event_indicators(&self, _z: &mut [f64]) -> Result<(), Unsupported> {
        Err(Unsupported::ModelExchange)
    }

    /// Model Exchange, in event mode: applies what the state calls for and names it
    /// (`Some("touch-down")`), or `None` when nothing changed.
    fn handle_event(&mut self) -> Result<Option<&'static str>, Unsupported> {
        Err(Unsupported::ModelExchange)
    }

    /// Model Exchange: the directional derivative of fmi2GetDirectionalDerivative (FMI 2.0
    /// §2.1.9), exact. `seed` yields each known with its seed (the known's change, in its
    /// unit); `unknowns` yields the `Access::Model` number of each unknown (a state, a state
    /// derivative or an output) with where to write its change. The instance has checked the
    /// references, the lengths and that the seeds are finite; a model that cannot
    /// differentiate an unknown stops there and returns its number (the call then fails).
    /// Allocation-free.
    fn directional_derivative(
        &self,
        _seed: &mut dyn Iterator<Item = (Known, f64)>,
        _unknowns: &mut dyn Iterator<Item = (u32, &mut f64)>,
    ) -> Result<(), DerivativeRefused> {
        Err(DerivativeRefused::Unsupported)
    }
}

/// A known of fmi2GetDirectionalDerivative: a continuous state (its `Access::Model` number)
/// or a real input (its `Access::Input` number).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Known {
    State(u32),
    Input(u32),
}

/// Why a model computed no directional derivative.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DerivativeRefused {
    /// The model provides none.
    Unsupported,
    /// The model cannot differentiate the unknown with this `Access::Model` number.
    Unknown(u32),
    /// The known is not one the model's derivatives take.
    Known(Known),
}

/// A model's saved dynamic state: cloned by fmi2GetFMUstate, postcard-encoded when serialised.
/// Implemented for every `Clone + Serialize + Send + Sync` type (plain data).
pub trait ModelSnapshot: Any + fmt::Debug + Send + Sync {
    fn clone_box(&self) -> Box<dyn ModelSnapshot>;
    /// Appends the postcard encoding to `out`.
    fn encode(&self, out: Vec<u8>) -> Result<Vec<u8>, postcard::Error>;
    fn as_any(&self) -> &dyn Any;
}

impl<T: Any + fmt::Debug + Clone + Serialize + Send + Sync> ModelSnapshot for T {
    fn clone_box(&self) -> Box<dyn ModelSnapshot> {
        Box::new(self.clone())
    }

    fn encode(&self, out: Vec<u8>) -> Result<Vec<u8>, postcard::Error> {
        postcard::to_extend(self, out)
    }

    fn as_any(&self) -> &dyn Any {
        self
    }
}

impl Clone for Box<dyn ModelSnapshot> {
    fn clone(&self) -> Self {
        (**self).clone_box()
    }
}

/// The snapshot as the model's own type, or the error for a state of another model.
pub fn snapshot_as<T: Any>(snapshot: &dyn ModelSnapshot) -> Result<&T, String> {
    snapshot
        .as_any()
        .downcast_ref()
        .ok_or_else(|| "the state belongs to another model".to_string())
}

/// Decodes a snapshot of type `T` from the front of `bytes`; returns the rest.
pub fn decode_snapshot<T: ModelSnapshot + DeserializeOwned>(bytes: &[u8]) -> Decoded<'_> {
    let (snapshot, rest) = postcard::take_from_bytes::<T>(bytes)?;
    Ok((Box::new(snapshot), rest))
}

/// A model built by [`ModelEntry::build`] or [`ModelEntry::restore`], or the model's message.
pub type Built = Result<Box<dyn FmuModel>, String>;

/// A decoded snapshot and the bytes after it.
pub type Decoded<'a> = Result<(Box<dyn ModelSnapshot>, &'a [u8]), postcard::Error>;

/// What [`ModelEntry::find`] returns for a GUID of the model.
pub struct Found {
    /// The variable table, start values from resources/start.toml (or compiled defaults).
    pub table: VariableTable,
    /// Configuration text kept for building (QuadFormation: the start scenario).
    pub base_config: Option<String>,
}

/// Where [`ModelEntry::package`] writes.
pub struct PackageTarget<'a> {
    /// Directory the `<Model>.fmu` goes into (created if needed).
    pub out: &'a Path,
    /// The shared library serving every model (the cdylib).
    pub library: &'a Path,
    /// Vehicle count of models built per formation size (1 to `MAX_VEHICLES`).
    pub vehicles: usize,
}

/// One FMU model as the registry knows it: a row of the model table.
pub struct ModelEntry {
    /// modelName and modelIdentifier.
    pub name: &'static str,
    /// The model's GUID when one build serves every use (for messages), else `None`.
    pub fixed_guid: Option<fn() -> String>,
    /// The table for `guid` with start values from the start.toml text, `Ok(None)` when the
    /// GUID is not this model's; an error when it is and start.toml is wrong.
    pub find: fn(guid: &str, start: Option<&str>) -> Result<Option<Found>, String>,
    /// Builds the model, validating every parameter (the error is the model's message).
    pub build: fn(&Parameters) -> Built,
    /// Rebuilds the model from saved parameters and a snapshot (fmi2SetFMUstate).
    pub restore: fn(&Parameters, &dyn ModelSnapshot) -> Built,
    /// Decodes a serialised snapshot (usually [`decode_snapshot`]).
    pub decode_snapshot: fn(&[u8]) -> Decoded<'_>,
    /// Writes `<out>/<name>.fmu` with the compiled defaults; returns its path.
    pub package: fn(&PackageTarget) -> Result<PathBuf, String>,
}

#[cfg(test)]
mod tests {
    use serde::Deserialize;

    use super::*;

    /// The shape of a Co-Simulation-only model (a controller, a wind source): a real input, a
    /// real output, its own state, and none of the optional hooks.
    #[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
    struct Lag {
        /// Time, s; input u and output y (first-order lag, time constant 1 s).
        t: f64,
        u: f64,
        y: f64,
    }

    impl FmuModel for Lag {
        fn time(&self, _: Interface) -> f64 {
            self.t
        }
        fn step_to(&mut self, target: f64) -> Result<(), Diverged> {
            self.y += (self.u - self.y) * (1.0 - (self.t - target).exp());
            self.t = target;
            Ok(())
        }
        fn get_real(&self, _: u32) -> f64 {
            self.y
        }
        fn set_real_input(&mut self, _: u32, value: f64) -> Result<(), Unsupported> {
            self.u = value;
            Ok(())
        }
        fn snapshot(&self) -> Box<dyn ModelSnapshot> {
            Box::new(self.clone())
        }
        fn restore(&mut self, s: &dyn ModelSnapshot) -> Result<(), String> {
            *self = snapshot_as::<Lag>(s)?.clone();
            Ok(())
        }
    }

    fn lag() -> Lag {
        Lag {
            t: 0.0,
            u: 0.0,
            y: 0.0,
        }
    }

    #[test]
    fn a_cs_model_needs_no_optional_hook_and_the_defaults_say_why() {
        let mut m = lag();
        m.set_real_input(0, 2.0).unwrap();
        m.step_to(1.0).unwrap();
        assert!((m.get_real(0) - 2.0 * (1.0 - (-1f64).exp())).abs() < 1e-15);
        let mut x = [0.0; 1];
        assert_eq!(m.derivatives(&mut x), Err(Unsupported::ModelExchange));
        assert_eq!(m.handle_event(), Err(Unsupported::ModelExchange));
        assert_eq!(
            m.set_boolean_input(0, true),
            Err(Unsupported::Input(VarType::Boolean))
        );
        assert_eq!(
            m.get_integer(0).unwrap_err().to_string(),
            "the model computes no Integer values"
        );
        assert_eq!(
            m.set_tunables(&[]).unwrap_err(),
            "the model has no tunable parameters"
        );
    }

    #[test]
    fn snapshots_round_trip_and_refuse_other_models() {
        let mut m = lag();
        m.set_real_input(0, 1.0).unwrap();
        m.step_to(0.5).unwrap();
        let saved = m.clone();
        let bytes = m.snapshot().encode(Vec::new()).unwrap();
        let (back, rest) = decode_snapshot::<Lag>(&bytes).unwrap();
        assert!(rest.is_empty());
        m.step_to(3.0).unwrap();
        m.restore(&*back).unwrap();
        assert_eq!(m, saved);
        let other: Box<dyn ModelSnapshot> = Box::new(7u32);
        assert_eq!(
            m.restore(&*other).unwrap_err(),
            "the state belongs to another model"
        );
    }
}
