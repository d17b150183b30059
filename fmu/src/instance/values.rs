//! Getting and setting variable values by value reference (FMI 2.0 §2.1.7).

use std::ffi::CString;

use super::phase::{mask, Phase};
use super::{Check, ModelInstance};
use crate::ffi::*;
use crate::logging::c_text;
use crate::runtime::{FmuModel, Unsupported};
use crate::variables::{Access, Causality, ScalarValue, VarType, Variability};

impl ModelInstance {
    fn get_value(&mut self, func: &str, i: usize) -> Result<ScalarValue, Fmi2Status> {
        let access = self.table.vars[i].access;
        match access {
            Access::Parameter | Access::Input(_) | Access::Instance => Ok(self.values[i].clone()),
            Access::Model(id) => {
                let ty = self.table.vars[i].ty;
                let m = self.built(func)?;
                let value = match ty {
                    VarType::Real => Ok(ScalarValue::Real(m.get_real(id))),
                    VarType::Integer => m.get_integer(id).map(ScalarValue::Integer),
                    VarType::Boolean => m.get_boolean(id).map(ScalarValue::Boolean),
                    VarType::String => m.get_string(id).map(ScalarValue::String),
                };
                value.map_err(|u| self.unsupported(func, u))
            }
        }
    }

    /// fmi2GetReal: the hot path of a communication step. Every value reference is checked
    /// before anything is written; the live model is looked up once (built in initialization
    /// mode) when a computed variable is asked for, then read without cloning.
    pub fn get_real(&mut self, vrs: &[Fmi2ValueReference], out: &mut [f64]) -> Fmi2Status {
        const F: &str = "fmi2GetReal";
        if let Err(s) = self.allowed(F, mask::GET) {
            return s;
        }
        let mut computed = false;
        for vr in vrs {
            match self.real_access.get(*vr as usize) {
                Some(Some(access)) => computed |= matches!(access, Access::Model(_)),
                // Unknown, or not a Real: var_index says which.
                _ => {
                    return self
                        .var_index(F, *vr, VarType::Real)
                        .err()
                        .unwrap_or(Fmi2Status::Error)
                }
            }
        }
        if computed {
            if let Err(s) = self.built(F) {
                return s;
            }
        }
        let (live, values) = (self.live.as_deref(), &self.values);
        for (x, vr) in out.iter_mut().zip(vrs) {
            let i = *vr as usize;
            *x = match self.real_access[i] {
                Some(Access::Model(id)) => match live {
                    Some(m) => m.get_real(id),
                    None => return Fmi2Status::Error,
                },
                _ => values[i].as_real().unwrap_or(f64::NAN),
            };
        }
        Fmi2Status::Ok
    }

    /// fmi2GetInteger.
    pub fn get_integer(&mut self, vrs: &[Fmi2ValueReference], out: &mut [i32]) -> Fmi2Status {
        const F: &str = "fmi2GetInteger";
        if let Err(s) = self.allowed(F, mask::GET) {
            return s;
        }
        for (k, vr) in vrs.iter().enumerate() {
            let i = match self.var_index(F, *vr, VarType::Integer) {
                Ok(i) => i,
                Err(s) => return s,
            };
            match self.get_value(F, i) {
                Ok(ScalarValue::Integer(v)) => out[k] = v,
                Ok(_) => out[k] = 0,
                Err(s) => return s,
            }
        }
        Fmi2Status::Ok
    }

    /// fmi2GetBoolean.
    pub fn get_boolean(
        &mut self,
        vrs: &[Fmi2ValueReference],
        out: &mut [Fmi2Boolean],
    ) -> Fmi2Status {
        const F: &str = "fmi2GetBoolean";
        if let Err(s) = self.allowed(F, mask::GET) {
            return s;
        }
        for (k, vr) in vrs.iter().enumerate() {
            let i = match self.var_index(F, *vr, VarType::Boolean) {
                Ok(i) => i,
                Err(s) => return s,
            };
            match self.get_value(F, i) {
                Ok(ScalarValue::Boolean(v)) => out[k] = Fmi2Boolean::from(v),
                Ok(_) => out[k] = FMI2_FALSE,
                Err(s) => return s,
            }
        }
        Fmi2Status::Ok
    }

    /// fmi2GetString: the pointers stay valid until the next fmi2GetString on this instance.
    pub fn get_string(&mut self, vrs: &[Fmi2ValueReference], out: &mut [Fmi2String]) -> Fmi2Status {
        const F: &str = "fmi2GetString";
        if let Err(s) = self.allowed(F, mask::GET) {
            return s;
        }
        self.strings.clear();
        for vr in vrs {
            let i = match self.var_index(F, *vr, VarType::String) {
                Ok(i) => i,
                Err(s) => return s,
            };
            match self.get_value(F, i) {
                Ok(ScalarValue::String(v)) => self.strings.push(c_text(&v)),
                Ok(_) => self.strings.push(CString::default()),
                Err(s) => return s,
            }
        }
        for (k, s) in self.strings.iter().enumerate() {
            out[k] = s.as_ptr();
        }
        Fmi2Status::Ok
    }

    // ---- setters ---------------------------------------------------------------------------

    /// Common part of every setter: state machine, which variables may be set now, storage,
    /// tunable validation and forwarding inputs to the model.
    fn set_value(&mut self, func: &str, vr: Fmi2ValueReference, value: ScalarValue) -> Check {
        let i = self.var_index(func, vr, value.var_type())?;
        let v = &self.table.vars[i];
        let ok = match self.phase {
            Phase::Instantiated | Phase::InitializationMode => v.settable_before_init(),
            Phase::EventMode | Phase::StepComplete => {
                v.causality == Causality::Input
                    || (v.causality == Causality::Parameter
                        && v.variability == Variability::Tunable)
            }
            Phase::ContinuousTimeMode => {
                v.causality == Causality::Input && v.variability == Variability::Continuous
            }
            _ => false,
        };
        if !ok {
            let what = format!("{} {}", v.variability.xml_name(), v.causality.xml_name());
            let msg = format!(
                "{} (vr {vr}) is a {what} and cannot be set in state {}",
                v.name,
                self.phase.name()
            );
            return Err(self.fail(func, &msg));
        }
        if let ScalarValue::Real(x) = value {
            if v.causality == Causality::Input && !x.is_finite() {
                let msg = format!("{} = {x}: an input must be finite", v.name);
                return Err(self.fail(func, &msg));
            }
            if v.access == Access::Instance && !(x.is_finite() && x > 0.0) {
                let msg = format!(
                    "{} = {x}: must be a positive, finite number of seconds",
                    v.name
                );
                return Err(self.fail(func, &msg));
            }
        }
        let causality = v.causality;
        let access = v.access;
        let old = std::mem::replace(&mut self.values[i], value);
        self.set_by_importer[i] = true;
        let initialised = !matches!(self.phase, Phase::Instantiated | Phase::InitializationMode);
        match access {
            Access::Input(id) => {
                if let Some(m) = self.live.as_deref_mut() {
                    if let Err(u) = set_input(m, id, &self.values[i]) {
                        self.values[i] = old;
                        return Err(self.fail(func, &format!("not supported: {u}")));
                    }
                }
            }
            Access::Parameter if causality == Causality::Parameter => {
                if initialised {
                    // A tunable, changed while running: validate and apply now.
                    let values = &self.values;
                    let res = match self.live.as_deref_mut() {
                        Some(m) => m.set_tunables(values),
                        None => Ok(()),
                    };
                    if let Err(e) = res {
                        self.values[i] = old;
                        return Err(self.fail(func, &format!("invalid parameter: {e}")));
                    }
                } else {
                    self.dirty = true;
                }
            }
            _ => {}
        }
        Ok(())
    }

    /// One fmi2Set* call: check the state for `mask`, then set each value in order (the first
    /// refusal ends the call).
    fn set_all<T: Copy>(
        &mut self,
        function: &'static str,
        mask: u16,
        vrs: &[Fmi2ValueReference],
        vals: &[T],
        value: impl Fn(T) -> ScalarValue,
    ) -> Fmi2Status {
        if let Err(s) = self.allowed(function, mask) {
            return s;
        }
        for (vr, v) in vrs.iter().zip(vals) {
            if let Err(s) = self.set_value(function, *vr, value(*v)) {
                return s;
            }
        }
        Fmi2Status::Ok
    }

    /// fmi2SetReal.
    pub fn set_real(&mut self, vrs: &[Fmi2ValueReference], vals: &[f64]) -> Fmi2Status {
        self.set_all("fmi2SetReal", mask::SET_REAL, vrs, vals, ScalarValue::Real)
    }

    /// fmi2SetInteger.
    pub fn set_integer(&mut self, vrs: &[Fmi2ValueReference], vals: &[i32]) -> Fmi2Status {
        self.set_all(
            "fmi2SetInteger",
            mask::SET_OTHER,
            vrs,
            vals,
            ScalarValue::Integer,
        )
    }

    /// fmi2SetBoolean.
    pub fn set_boolean(&mut self, vrs: &[Fmi2ValueReference], vals: &[Fmi2Boolean]) -> Fmi2Status {
        self.set_all("fmi2SetBoolean", mask::SET_OTHER, vrs, vals, |v| {
            ScalarValue::Boolean(v != FMI2_FALSE)
        })
    }

    /// fmi2SetString (already converted; `None` marks a NULL or non-UTF-8 entry).
    pub fn set_string(
        &mut self,
        vrs: &[Fmi2ValueReference],
        vals: &[Option<String>],
    ) -> Fmi2Status {
        const F: &str = "fmi2SetString";
        if let Err(s) = self.allowed(F, mask::SET_OTHER) {
            return s;
        }
        for (vr, v) in vrs.iter().zip(vals) {
            let Some(v) = v else {
                return self.fail(F, &format!("value for vr {vr} is NULL or not UTF-8"));
            };
            if let Err(s) = self.set_value(F, *vr, ScalarValue::String(v.clone())) {
                return s;
            }
        }
        Fmi2Status::Ok
    }
}

/// Sets an input of the value's type.
fn set_input(m: &mut dyn FmuModel, id: u32, v: &ScalarValue) -> Result<(), Unsupported> {
    match v {
        ScalarValue::Real(x) => m.set_real_input(id, *x),
        ScalarValue::Integer(x) => m.set_integer_input(id, *x),
        ScalarValue::Boolean(x) => m.set_boolean_input(id, *x),
        ScalarValue::String(x) => m.set_string_input(id, x),
    }
}
