//! The Co-Simulation calls: a communication step and the status queries (FMI 2.0 §4.2).

use super::phase::{mask, Phase};
use super::ModelInstance;
use crate::ffi::*;
use crate::logging::*;
use crate::variables::{DEFAULT_MAX_STEP, MAX_STEP};

impl ModelInstance {
    /// fmi2DoStep.
    pub fn do_step(&mut self, cp: f64, h: f64) -> Fmi2Status {
        const F: &str = "fmi2DoStep";
        if let Err(s) = self
            .require_cs(F)
            .and_then(|_| self.allowed(F, mask::DO_STEP))
        {
            return s;
        }
        self.logger
            .call(|| format!("{F}(currentCommunicationPoint={cp}, communicationStepSize={h})"));
        if !(h.is_finite() && h > 0.0) {
            return self.fail(F, &format!("communicationStepSize = {h}: must be > 0"));
        }
        // Bounded work per call (design §10.1): a step covers at most fmu.max_step seconds.
        let limit = self.max_step();
        if h > limit {
            return self.fail(
                F,
                &format!(
                    "communicationStepSize = {h} s is longer than one fmi2DoStep may cover: {limit} s (parameter {MAX_STEP}; raise it for longer steps)"
                ),
            );
        }
        let t = self.time();
        let tol = 1e-9 * t.abs().max(1.0);
        if !(cp.is_finite() && (cp - t).abs() <= tol) {
            return self.fail(
                F,
                &format!("currentCommunicationPoint = {cp} but the FMU is at t = {t} (tolerance {tol:e})"),
            );
        }
        let target = cp + h;
        if let Some(stop) = self.stop_time {
            if target > stop + 1e-9 * stop.abs().max(1.0) {
                return self.fail(
                    F,
                    &format!("the step to t = {target} passes stopTime = {stop}"),
                );
            }
        }
        if let Some(Err(e)) = self.live.as_deref().map(|m| m.check_step(h)) {
            return self.fail(F, &format!("communicationStepSize = {h} s: {e}"));
        }
        let Some(m) = self.live.as_deref_mut() else {
            return self.fail(F, "no model: not initialised");
        };
        match m.step_to(target) {
            Ok(()) => {
                self.last_successful_time = m.time(self.interface);
                Fmi2Status::Ok
            }
            Err(d) => {
                self.last_successful_time = d.last_good_time;
                self.terminated = true;
                self.phase = Phase::StepFailed;
                self.logger.log(
                    Fmi2Status::Discard,
                    CAT_DISCARD,
                    &format!(
                        "{F}: step from t = {cp} to {target} discarded at t = {}: {}",
                        d.last_good_time, d.message
                    ),
                );
                Fmi2Status::Discard
            }
        }
    }

    /// The longest step one fmi2DoStep may take, s (`fmu.max_step`, design §10.1).
    pub fn max_step(&self) -> f64 {
        self.max_step_at
            .and_then(|i| self.values[i].as_real())
            .unwrap_or(DEFAULT_MAX_STEP)
    }

    /// Status queries: `kind` and the requested type decide; unsupported kinds give fmi2Discard
    /// as the standard says.
    pub fn status_query(
        &mut self,
        func: &str,
        kind: Fmi2StatusKindRaw,
    ) -> Result<StatusAnswer, Fmi2Status> {
        self.require_cs(func)?;
        self.allowed(func, mask::STATUS)?;
        Ok(match kind {
            FMI2_LAST_SUCCESSFUL_TIME => StatusAnswer::Real(self.last_successful_time),
            FMI2_TERMINATED => StatusAnswer::Boolean(self.terminated),
            FMI2_DO_STEP_STATUS | FMI2_PENDING_STATUS => StatusAnswer::None(
                "fmi2DoStep is synchronous (canRunAsynchronuously = false): there is no pending step",
            ),
            _ => StatusAnswer::None("unknown fmi2StatusKind"),
        })
    }
}

/// Answer of a status query.
pub enum StatusAnswer {
    Real(f64),
    Boolean(bool),
    /// Not available, with the reason.
    None(&'static str),
}
