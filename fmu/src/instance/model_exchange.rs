//! The Model Exchange calls: modes, time, continuous states, derivatives, event indicators
//! and event iteration (FMI 2.0 §3.2), each through the model interface.

use super::phase::{mask, Phase};
use super::{Check, ModelInstance};
use crate::ffi::*;
use crate::logging::*;
use crate::runtime::{FmuModel, Interface};

impl ModelInstance {
    /// The live model for a Model Exchange call allowed in `m`.
    fn me_model(
        &mut self,
        func: &str,
        m: u16,
    ) -> Result<&mut (dyn FmuModel + 'static), Fmi2Status> {
        self.require_me(func)?;
        self.allowed(func, m)?;
        self.built(func)
    }

    /// fmi2EnterEventMode.
    pub fn enter_event_mode(&mut self) -> Fmi2Status {
        const F: &str = "fmi2EnterEventMode";
        if let Err(s) = self
            .require_me(F)
            .and_then(|_| self.allowed(F, mask::ENTER_EVENT))
        {
            return s;
        }
        self.logger.call(|| F.to_string());
        self.phase = Phase::EventMode;
        Fmi2Status::Ok
    }

    /// fmi2NewDiscreteStates.
    pub fn new_discrete_states(&mut self, info: &mut Fmi2EventInfo) -> Fmi2Status {
        const F: &str = "fmi2NewDiscreteStates";
        let event = match self.me_model(F, mask::NEW_DISCRETE) {
            Ok(m) => m
                .handle_event()
                .map(|e| e.map(|what| (what, m.time(Interface::ModelExchange)))),
            Err(s) => return s,
        };
        let event = match event {
            Ok(e) => e,
            Err(u) => return self.unsupported(F, u),
        };
        if let Some((what, t)) = event {
            self.logger.log(
                Fmi2Status::Ok,
                CAT_EVENTS,
                &format!("{F}: {what} at t = {t}"),
            );
        }
        *info = Fmi2EventInfo {
            new_discrete_states_needed: FMI2_FALSE,
            terminate_simulation: FMI2_FALSE,
            nominals_of_continuous_states_changed: FMI2_FALSE,
            values_of_continuous_states_changed: Fmi2Boolean::from(event.is_some()),
            next_event_time_defined: FMI2_FALSE,
            next_event_time: 0.0,
        };
        Fmi2Status::Ok
    }

    /// fmi2EnterContinuousTimeMode.
    pub fn enter_continuous_time_mode(&mut self) -> Fmi2Status {
        const F: &str = "fmi2EnterContinuousTimeMode";
        if let Err(s) = self
            .require_me(F)
            .and_then(|_| self.allowed(F, mask::ENTER_CT))
        {
            return s;
        }
        self.logger.call(|| F.to_string());
        self.phase = Phase::ContinuousTimeMode;
        Fmi2Status::Ok
    }

    /// fmi2CompletedIntegratorStep: never asks for an event (crossings are indicated).
    pub fn completed_integrator_step(&mut self) -> Result<(bool, bool), Fmi2Status> {
        const F: &str = "fmi2CompletedIntegratorStep";
        self.require_me(F)?;
        self.allowed(F, mask::COMPLETED_STEP)?;
        Ok((false, false))
    }

    /// fmi2SetTime.
    pub fn set_time(&mut self, t: f64) -> Fmi2Status {
        const F: &str = "fmi2SetTime";
        if !t.is_finite() {
            return self.fail(F, &format!("time = {t}: must be finite"));
        }
        let done = match self.me_model(F, mask::SET_TIME) {
            Ok(m) => m.set_time(t),
            Err(s) => return s,
        };
        match done {
            Ok(()) => Fmi2Status::Ok,
            Err(u) => self.unsupported(F, u),
        }
    }

    /// The number of continuous states the table declares.
    fn state_count(&self) -> usize {
        self.table.states().len()
    }

    /// A model without Model Exchange refuses ME functions before looking at their arguments.
    fn require_me_model(&self, func: &str) -> Check {
        if self.table.info.model_exchange {
            Ok(())
        } else {
            self.require_me(func)
        }
    }

    /// fmi2SetContinuousStates.
    pub fn set_continuous_states(&mut self, x: &[f64]) -> Fmi2Status {
        const F: &str = "fmi2SetContinuousStates";
        if let Err(s) = self.require_me_model(F) {
            return s;
        }
        let nx = self.state_count();
        if x.len() != nx {
            let name = self.table.info.name;
            return self.fail(
                F,
                &format!("nx = {}: {name} has {nx} continuous states", x.len()),
            );
        }
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return self.fail(F, &format!("x[{i}] = {}: states must be finite", x[i]));
        }
        let done = match self.me_model(F, mask::SET_STATES) {
            Ok(m) => m.set_continuous_states(x),
            Err(s) => return s,
        };
        match done {
            Ok(()) => Fmi2Status::Ok,
            Err(u) => self.unsupported(F, u),
        }
    }

    /// fmi2GetDerivatives / GetContinuousStates / GetNominalsOfContinuousStates /
    /// GetEventIndicators, by `what`; `out` must have the length the table declares.
    pub fn get_vector(&mut self, what: MeVector, out: &mut [f64]) -> Fmi2Status {
        let nx = self.state_count();
        let (f, m, n) = match what {
            MeVector::Derivatives => ("fmi2GetDerivatives", mask::GET_ME, nx),
            MeVector::States => ("fmi2GetContinuousStates", mask::GET_ME, nx),
            MeVector::Nominals => ("fmi2GetNominalsOfContinuousStates", mask::NOMINALS, nx),
            MeVector::EventIndicators => (
                "fmi2GetEventIndicators",
                mask::GET_ME,
                self.table.info.number_of_event_indicators,
            ),
        };
        if let Err(s) = self.require_me_model(f) {
            return s;
        }
        if out.len() != n {
            let name = self.table.info.name;
            return self.fail(f, &format!("size {} given, {name} has {n}", out.len()));
        }
        if what == MeVector::Nominals {
            if let Err(s) = self.require_me(f).and_then(|_| self.allowed(f, m)) {
                return s;
            }
            out.iter_mut().for_each(|v| *v = 1.0);
            return Fmi2Status::Ok;
        }
        let done = match self.me_model(f, m) {
            Ok(model) => match what {
                MeVector::Derivatives => model.derivatives(out),
                MeVector::States => model.continuous_states(out),
                _ => model.event_indicators(out),
            },
            Err(s) => return s,
        };
        match done {
            Ok(()) => Fmi2Status::Ok,
            Err(u) => self.unsupported(f, u),
        }
    }
}

/// The vectors of Model Exchange.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeVector {
    Derivatives,
    States,
    Nominals,
    EventIndicators,
}
