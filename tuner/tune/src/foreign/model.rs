//! A foreign Co-Simulation FMU bound to a job: the job's variable names resolved to value
//! references (each checked for type and causality), and one run of a case with a candidate's
//! parameter values.
//!
//! One run: fmi2Instantiate (Co-Simulation), fmi2SetupExperiment (start 0, stop time), the
//! case's start values and the candidate's parameters, initialisation, then fmi2DoStep from
//! communication point to communication point (every `step` s, the last one ending at the stop
//! time), reading the figures' variables at t = 0 and after every step. Integral figures are
//! the trapezoid rule over those points (error O(step²) for smooth signals); `final` is the
//! value at the stop time. Nothing is allocated per step.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use quadform_fmi_import::{Causality, Fmu, Instance, Interface, ScalarVariable, Status, VarType};
use quadform_model::ConfigError;

use super::job::{CaseValue, FigureKind, ForeignJob};
use super::job_tables::key_path;
use crate::error::TuneError;

/// A start value resolved to its variable's type.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Start {
    Real(u32, f64),
    Integer(u32, i32),
    Boolean(u32, bool),
}

/// The figures of one run, in the job's figure order.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFigures {
    pub values: Vec<f64>,
}

/// An FMU opened for a foreign-FMU job, its names resolved.
pub struct ForeignFmu {
    path: PathBuf,
    fmu: Fmu,
    /// Value references of the searched variables (job order).
    params: Vec<u32>,
    /// Value references of the figures' variables and what is taken of each (job order).
    figures: Vec<(u32, FigureKind)>,
    /// Start values per case: the job's cases, then its validation cases (job order).
    cases: Vec<Vec<Start>>,
    stop_time: f64,
    step: f64,
    /// The FMU allows one instance per process: runs are serialised.
    once: Option<Mutex<()>>,
    /// The searched variables' start values in the FMU's description (None: none given).
    pub starts: Vec<Option<f64>>,
}

impl std::fmt::Debug for ForeignFmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ForeignFmu")
            .field("path", &self.path)
            .finish()
    }
}

fn settable(v: &ScalarVariable) -> bool {
    matches!(v.causality, Causality::Parameter | Causality::Input) && v.variability != "constant"
}

/// The FMU's variables that pass `keep`, for an error's allowed list (at most 12 named).
fn listed(fmu: &Fmu, keep: impl Fn(&ScalarVariable) -> bool) -> String {
    let names: Vec<&str> = fmu
        .description
        .variables
        .iter()
        .filter(|v| keep(v))
        .map(|v| v.name.as_str())
        .collect();
    match names.len() {
        0 => "(the FMU has none)".into(),
        n if n > 12 => format!("{}, … ({n} in all)", names[..12].join(", ")),
        _ => names.join(", "),
    }
}

impl ForeignFmu {
    /// Opens the job's FMU and resolves the job's names in it; a name the FMU lacks, or of the
    /// wrong type or causality, is an error naming the job's key.
    pub fn bind(job: &ForeignJob) -> Result<ForeignFmu, TuneError> {
        let backend = |message: String| TuneError::Backend {
            path: job.fmu.clone(),
            message,
        };
        let fmu = Fmu::open(&job.fmu).map_err(|e| backend(e.to_string()))?;
        if fmu
            .description
            .model_identifier(Interface::CoSimulation)
            .is_none()
        {
            return Err(backend("the FMU has no Co-Simulation interface".into()));
        }
        let real_settable = |v: &ScalarVariable| v.ty == VarType::Real && settable(v);
        let mut params = Vec::new();
        let mut starts = Vec::new();
        for p in &job.params {
            let field = key_path("fmu.params", &p.name);
            match fmu.description.variable(&p.name) {
                Some(v) if real_settable(v) => {
                    params.push(v.value_reference);
                    starts.push(v.start.as_deref().and_then(|s| s.trim().parse().ok()));
                }
                _ => {
                    return Err(ConfigError::new(
                        field,
                        format!("{:?}", p.name),
                        format!(
                            "must name a Real parameter or input of the FMU (not constant): {}",
                            listed(&fmu, real_settable)
                        ),
                    )
                    .into())
                }
            }
        }
        let mut figures = Vec::new();
        for g in &job.figures {
            match fmu.description.variable(&g.variable) {
                Some(v) if v.ty == VarType::Real => figures.push((v.value_reference, g.of)),
                _ => {
                    return Err(ConfigError::new(
                        format!("{}.variable", key_path("fmu.figures", &g.name)),
                        format!("{:?}", g.variable),
                        format!(
                            "must name a Real variable of the FMU: {}",
                            listed(&fmu, |v| v.ty == VarType::Real)
                        ),
                    )
                    .into())
                }
            }
        }
        let mut cases = Vec::new();
        let sets = job.cases.iter().map(|c| ("fmu.cases", c));
        for (set, c) in sets.chain(job.validation.iter().map(|c| ("fmu.validation", c))) {
            let mut starts = Vec::new();
            for (name, value) in &c.values {
                let field = key_path(&key_path(set, &c.name), name);
                let v = fmu
                    .description
                    .variable(name)
                    .filter(|v| settable(v))
                    .ok_or_else(|| {
                        ConfigError::new(
                            &field,
                            format!("{name:?}"),
                            format!(
                                "must name a parameter or input of the FMU (not constant): {}",
                                listed(&fmu, settable)
                            ),
                        )
                    })?;
                let vr = v.value_reference;
                let start = match (v.ty, *value) {
                    (VarType::Real, CaseValue::Real(x)) => Start::Real(vr, x),
                    (VarType::Real, CaseValue::Integer(i)) => Start::Real(vr, i as f64),
                    (VarType::Integer | VarType::Enumeration, CaseValue::Integer(i))
                        if i32::try_from(i).is_ok() =>
                    {
                        Start::Integer(vr, i as i32)
                    }
                    (VarType::Boolean, CaseValue::Boolean(b)) => Start::Boolean(vr, b),
                    (ty, _) => {
                        let allowed = match ty {
                            VarType::Real => "must be a number (the variable is Real)",
                            VarType::Integer | VarType::Enumeration => {
                                "must be an integer in [-2147483648, 2147483647] (the variable \
                                 is Integer)"
                            }
                            VarType::Boolean => "must be true or false (the variable is Boolean)",
                            VarType::String => "cannot be set: the variable is a String",
                        };
                        let shown = match value {
                            CaseValue::Real(x) => x.to_string(),
                            CaseValue::Integer(i) => i.to_string(),
                            CaseValue::Boolean(b) => b.to_string(),
                        };
                        return Err(ConfigError::new(&field, shown, allowed).into());
                    }
                };
                starts.push(start);
            }
            cases.push(starts);
        }
        let once = co_simulation_flag(&fmu, "canBeInstantiatedOnlyOncePerProcess")
            .unwrap_or(false)
            .then(|| Mutex::new(()));
        let n = steps(job.stop_time, job.step);
        let uneven = (n as f64 * job.step - job.stop_time).abs() > 1e-9 * job.stop_time;
        let variable = co_simulation_flag(&fmu, "canHandleVariableCommunicationStepSize");
        if uneven && variable != Some(true) {
            return Err(ConfigError::new(
                "fmu.step",
                job.step,
                format!(
                    "must divide fmu.stop_time = {} (the FMU does not declare \
                     canHandleVariableCommunicationStepSize, so the last step may not be shorter)",
                    job.stop_time
                ),
            )
            .into());
        }
        Ok(ForeignFmu {
            path: job.fmu.clone(),
            fmu,
            params,
            figures,
            cases,
            stop_time: job.stop_time,
            step: job.step,
            once,
            starts,
        })
    }

    /// The FMU file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The FMU's model name and GUID.
    pub fn identity(&self) -> (&str, &str) {
        (&self.fmu.description.model_name, &self.fmu.description.guid)
    }

    /// One run of case `case` (the job's cases, then its validation cases, in job order) with
    /// the searched variables at `params`: the figures, or why the run failed.
    pub fn run(&self, case: usize, params: &[f64]) -> Result<RunFigures, String> {
        let _serial = self
            .once
            .as_ref()
            .map(|m| m.lock().unwrap_or_else(|p| p.into_inner()));
        let mut inst = self
            .fmu
            .instantiate("quadform-tune", Interface::CoSimulation, false)
            .map_err(|e| e.to_string())?;
        let out = self.drive(&mut inst, case, params);
        let _ = inst.terminate();
        out
    }

    fn drive(
        &self,
        inst: &mut Instance,
        case: usize,
        params: &[f64],
    ) -> Result<RunFigures, String> {
        let err = |e: quadform_fmi_import::FmiError| e.to_string();
        let st = inst.setup_experiment(None, 0.0, Some(self.stop_time));
        inst.check("fmi2SetupExperiment", st).map_err(err)?;
        for s in &self.cases[case] {
            let st = match *s {
                Start::Real(vr, x) => inst.set_real(&[vr], &[x]),
                Start::Integer(vr, i) => inst.set_integer(&[vr], &[i]),
                Start::Boolean(vr, b) => inst.set_boolean(&[vr], &[b]),
            };
            inst.check("fmi2Set (case start value)", st).map_err(err)?;
        }
        let st = inst.set_real(&self.params, params);
        inst.check("fmi2SetReal (searched variables)", st)
            .map_err(err)?;
        let st = inst.enter_initialization_mode();
        inst.check("fmi2EnterInitializationMode", st).map_err(err)?;
        let st = inst.exit_initialization_mode();
        inst.check("fmi2ExitInitializationMode", st).map_err(err)?;
        let n = self.figures.len();
        let vrs: Vec<u32> = self.figures.iter().map(|f| f.0).collect();
        // prev, now and the running sums: allocated once per run.
        let mut prev = vec![0.0; n];
        let mut now = vec![0.0; n];
        let mut sums = vec![0.0; n];
        let st = inst.get_real(&vrs, &mut prev);
        inst.check("fmi2GetReal", st).map_err(err)?;
        let steps = steps(self.stop_time, self.step);
        let mut t = 0.0;
        for k in 1..=steps {
            let next = if k == steps {
                self.stop_time
            } else {
                k as f64 * self.step
            };
            let h = next - t;
            let st = inst.do_step(t, h, true);
            if st == Status::Discard {
                return Err(format!("the FMU discarded the step at t = {t} s"));
            }
            inst.check("fmi2DoStep", st).map_err(err)?;
            let st = inst.get_real(&vrs, &mut now);
            inst.check("fmi2GetReal", st).map_err(err)?;
            for (i, &(_, kind)) in self.figures.iter().enumerate() {
                let (a, b) = (prev[i], now[i]);
                sums[i] += match kind {
                    FigureKind::Integral => 0.5 * h * (a + b),
                    FigureKind::IntegralAbs => 0.5 * h * (a.abs() + b.abs()),
                    FigureKind::IntegralSquare => 0.5 * h * (a * a + b * b),
                    FigureKind::Final => 0.0,
                };
            }
            std::mem::swap(&mut prev, &mut now);
            t = next;
        }
        let values: Vec<f64> = self
            .figures
            .iter()
            .enumerate()
            .map(|(i, &(_, kind))| match kind {
                FigureKind::Final => prev[i],
                _ => sums[i],
            })
            .collect();
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(format!("figure {i} is not finite ({})", values[i]));
        }
        Ok(RunFigures { values })
    }
}

/// Communication steps of a run: `stop / step` rounded up (a remainder under 1e-9 steps is
/// rounding, not a step).
pub fn steps(stop: f64, step: f64) -> u64 {
    let n = stop / step;
    let whole = n.round();
    if (n - whole).abs() <= 1e-9 * n.max(1.0) {
        (whole as u64).max(1)
    } else {
        n.ceil() as u64
    }
}

/// A boolean attribute of the FMU's `<CoSimulation>` element (`None`: not written).
fn co_simulation_flag(fmu: &Fmu, attribute: &str) -> Option<bool> {
    let xml = std::fs::read_to_string(fmu.dir().join("modelDescription.xml")).ok()?;
    let attrs = xml
        .split("<CoSimulation")
        .nth(1)?
        .split('>')
        .next()?
        .to_string();
    let prefix = format!("{attribute}=");
    attrs.split_whitespace().find_map(|a| {
        let v = a.strip_prefix(&prefix)?.trim_end_matches('/');
        match v.trim_matches(|c| c == '"' || c == '\'') {
            "true" => Some(true),
            "false" => Some(false),
            _ => None,
        }
    })
}
