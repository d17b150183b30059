//! The Model Exchange calls: modes, time, continuous states, derivatives, event indicators
//! and event iteration (FMI 2.0 §3.2), each through the model interface.

use super::phase::{mask, Phase};
use super::{Check, ModelInstance};
use crate::ffi::*;
use crate::logging::*;
use crate::runtime::{DerivativeRefused, FmuModel, Interface, Known};
use crate::variables::{Access, Causality, VarType, VariableTable};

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

impl ModelInstance {
    /// fmi2GetDirectionalDerivative (FMI 2.0 §2.1.9): `dv_unknown = J dv_known` with J the
    /// exact partial derivatives of the unknowns (continuous states, state derivatives,
    /// outputs) with respect to the knowns (continuous states, real inputs) at the current
    /// state, inputs and time. Provided for Model Exchange by the models that declare it, in
    /// the states that allow fmi2GetDerivatives; a Co-Simulation instance is refused (its
    /// element declares providesDirectionalDerivative = false). Every reference and seed is
    /// checked before anything is written; nothing is allocated.
    pub fn directional_derivative(
        &mut self,
        unknown: &[Fmi2ValueReference],
        known: &[Fmi2ValueReference],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Fmi2Status {
        const F: &str = "fmi2GetDirectionalDerivative";
        if !self.table.info.directional_derivative {
            return self.refuse(
                F,
                "not supported: this FMU declares providesDirectionalDerivative = false",
            );
        }
        if self.interface == Interface::CoSimulation {
            return self.refuse(
                F,
                "not supported in Co-Simulation (its CoSimulation element declares providesDirectionalDerivative = false): instantiate for Model Exchange",
            );
        }
        if let Err(s) = self.allowed(F, mask::GET_ME) {
            return s;
        }
        for &vr in unknown {
            let i = match self.var_index(F, vr, VarType::Real) {
                Ok(i) => i,
                Err(s) => return s,
            };
            if unknown_id(&self.table, i).is_none() {
                let msg = format!(
                    "unknown vr {vr} ({}) is not a continuous state, state derivative or output",
                    self.table.vars[i].name
                );
                return self.fail(F, &msg);
            }
        }
        for (k, &vr) in known.iter().enumerate() {
            let i = match self.var_index(F, vr, VarType::Real) {
                Ok(i) => i,
                Err(s) => return s,
            };
            if known_of(&self.table, i).is_none() {
                let msg = format!(
                    "known vr {vr} ({}) is not a continuous state or an input",
                    self.table.vars[i].name
                );
                return self.fail(F, &msg);
            }
            if !dv_known[k].is_finite() {
                let msg = format!("dvKnown[{k}] = {}: must be finite", dv_known[k]);
                return self.fail(F, &msg);
            }
        }
        if let Err(s) = self.built(F) {
            return s;
        }
        let Some(model) = self.live.as_deref() else {
            return Fmi2Status::Error;
        };
        let table = &self.table;
        // Checked above: every reference maps; the placeholders are never reached.
        let mut seed = known.iter().zip(dv_known).map(|(&vr, &dv)| {
            (
                known_of(table, vr as usize).unwrap_or(Known::State(u32::MAX)),
                dv,
            )
        });
        let mut unknowns = unknown
            .iter()
            .zip(dv_unknown.iter_mut())
            .map(|(&vr, out)| (unknown_id(table, vr as usize).unwrap_or(u32::MAX), out));
        let refused = match model.directional_derivative(&mut seed, &mut unknowns) {
            Ok(()) => return Fmi2Status::Ok,
            Err(r) => r,
        };
        let named = |access: Access| {
            table
                .vars
                .iter()
                .position(|v| v.access == access)
                .map_or_else(|| format!("{access:?}"), |i| table.vars[i].name.clone())
        };
        match refused {
            DerivativeRefused::Unsupported => self.refuse(
                F,
                "not supported: the model computes no directional derivatives",
            ),
            DerivativeRefused::Unknown(id) => {
                let msg = format!(
                    "{}: the model cannot differentiate it",
                    named(Access::Model(id))
                );
                self.fail(F, &msg)
            }
            DerivativeRefused::Known(k) => {
                let access = match k {
                    Known::State(id) => Access::Model(id),
                    Known::Input(id) => Access::Input(id),
                };
                let msg = format!("{}: the model's derivatives do not take it", named(access));
                self.fail(F, &msg)
            }
        }
    }
}

/// The model's number of the unknown at table position `i`: a real computed by the model that
/// is an output, a state derivative or a continuous state.
fn unknown_id(table: &VariableTable, i: usize) -> Option<u32> {
    let v = table.vars.get(i)?;
    let Access::Model(id) = v.access else {
        return None;
    };
    let wanted =
        v.causality == Causality::Output || v.derivative_of.is_some() || is_state(table, i);
    (v.ty == VarType::Real && wanted).then_some(id)
}

/// The known at table position `i`: a real input, or a continuous state.
fn known_of(table: &VariableTable, i: usize) -> Option<Known> {
    let v = table.vars.get(i)?;
    if v.ty != VarType::Real {
        return None;
    }
    match v.access {
        Access::Input(id) if v.causality == Causality::Input => Some(Known::Input(id)),
        Access::Model(id) if is_state(table, i) => Some(Known::State(id)),
        _ => None,
    }
}

/// Whether table position `i` is a continuous state (some derivative names it).
fn is_state(table: &VariableTable, i: usize) -> bool {
    table.vars.iter().any(|v| v.derivative_of == Some(i))
}

/// The vectors of Model Exchange.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeVector {
    Derivatives,
    States,
    Nominals,
    EventIndicators,
}
