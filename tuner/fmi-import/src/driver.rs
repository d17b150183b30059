//! Simulation loops over an [`Fmu`]: Co-Simulation with fmpy's call sequence, and Model
//! Exchange with a fixed-step classical RK4 on the importer side.

use super::{description::VarType, FmiError, Fmu, Instance, Interface, Status};

/// A start value for a named variable.
#[derive(Debug, Clone, PartialEq)]
pub enum StartValue {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

/// What to simulate.
#[derive(Debug, Clone)]
pub struct Experiment {
    pub start: f64,
    pub stop: f64,
    /// Communication (CS) or output (ME) interval, s.
    pub step: f64,
    /// ME only: the RK4 step, s (must divide `step`).
    pub rk4_step: f64,
    /// Pass stopTime to fmi2SetupExperiment.
    pub set_stop_time: bool,
    pub start_values: Vec<(String, StartValue)>,
    /// Piecewise-constant input schedules: name → [(from time, value)], applied at
    /// communication / output points.
    pub inputs: Vec<(String, Vec<(f64, f64)>)>,
    /// Outputs to record (empty: every output).
    pub outputs: Vec<String>,
}

impl Experiment {
    /// The FMU's default experiment (0–60 s, 0.01 s when the FMU gives none).
    pub fn default_for(fmu: &Fmu) -> Experiment {
        let d = fmu.description.default_experiment;
        let step = d.step_size.unwrap_or(0.01);
        Experiment {
            start: d.start_time.unwrap_or(0.0),
            stop: d.stop_time.unwrap_or(60.0),
            step,
            rk4_step: 1e-3,
            set_stop_time: true,
            start_values: Vec::new(),
            inputs: Vec::new(),
            outputs: Vec::new(),
        }
    }
}

/// A recorded result: one row per output point.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trace {
    pub names: Vec<String>,
    pub time: Vec<f64>,
    pub rows: Vec<Vec<f64>>,
    /// Set when the FMU returned fmi2Discard (diverged): the time reached.
    pub discarded_at: Option<f64>,
}

impl Trace {
    /// One column by name.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.names.iter().position(|n| n == name)?;
        Some(self.rows.iter().map(|r| r[k]).collect())
    }
}

/// Sets one named start value with the setter of its type.
pub fn set_named(
    fmu: &Fmu,
    inst: &mut Instance,
    name: &str,
    v: &StartValue,
) -> Result<(), FmiError> {
    let var = fmu.variable(name)?;
    let vr = [var.value_reference];
    let s = match (var.ty, v) {
        (VarType::Real, StartValue::Real(x)) => inst.set_real(&vr, &[*x]),
        (VarType::Real, StartValue::Integer(x)) => inst.set_real(&vr, &[f64::from(*x)]),
        (VarType::Integer | VarType::Enumeration, StartValue::Integer(x)) => {
            inst.set_integer(&vr, &[*x])
        }
        (VarType::Boolean, StartValue::Boolean(x)) => inst.set_boolean(&vr, &[*x]),
        (VarType::String, StartValue::String(x)) => inst.set_string(&vr, &[x.as_str()]),
        (ty, v) => {
            return Err(FmiError::Other(format!(
                "{name} is {ty:?}, cannot take {v:?}"
            )));
        }
    };
    inst.check("fmi2Set*", s).map(|_| ())
}

struct Recorder {
    vrs: Vec<u32>,
    buf: Vec<f64>,
    trace: Trace,
}

impl Recorder {
    fn new(fmu: &Fmu, names: &[String]) -> Result<Recorder, FmiError> {
        let names: Vec<String> = if names.is_empty() {
            fmu.description
                .output_variables()
                .iter()
                .filter(|v| v.ty == VarType::Real)
                .map(|v| v.name.clone())
                .collect()
        } else {
            names.to_vec()
        };
        let vrs = names
            .iter()
            .map(|n| fmu.vr(n))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Recorder {
            buf: vec![0.0; vrs.len()],
            vrs,
            trace: Trace {
                names,
                ..Trace::default()
            },
        })
    }

    fn sample(&mut self, inst: &mut Instance, t: f64) -> Result<(), FmiError> {
        let s = inst.get_real(&self.vrs, &mut self.buf);
        inst.check("fmi2GetReal", s)?;
        self.trace.time.push(t);
        self.trace.rows.push(self.buf.clone());
        Ok(())
    }
}

struct Inputs {
    schedules: Vec<(u32, Vec<(f64, f64)>)>,
}

impl Inputs {
    fn new(fmu: &Fmu, exp: &Experiment) -> Result<Inputs, FmiError> {
        Ok(Inputs {
            schedules: exp
                .inputs
                .iter()
                .map(|(n, s)| Ok((fmu.vr(n)?, s.clone())))
                .collect::<Result<_, FmiError>>()?,
        })
    }

    fn apply(&self, inst: &mut Instance, t: f64) -> Result<(), FmiError> {
        for (vr, sched) in &self.schedules {
            if let Some(&(_, v)) = sched.iter().rev().find(|(t0, _)| *t0 <= t + 1e-12) {
                let s = inst.set_real(&[*vr], &[v]);
                inst.check("fmi2SetReal", s)?;
            }
        }
        Ok(())
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
}

/// Co-Simulation with fmpy's `simulate_fmu` call sequence: instantiate, setupExperiment,
/// start values, enterInitializationMode, inputs, exitInitializationMode, then doStep at
/// `start + n·step` (the last step shortened to `stop`), terminate, free.
pub fn simulate_cs(fmu: &Fmu, exp: &Experiment) -> Result<Trace, FmiError> {
    let mut inst = fmu.instantiate("quadform-cs", Interface::CoSimulation, false)?;
    let s = inst.setup_experiment(None, exp.start, exp.set_stop_time.then_some(exp.stop));
    inst.check("fmi2SetupExperiment", s)?;
    for (n, v) in &exp.start_values {
        set_named(fmu, &mut inst, n, v)?;
    }
    let s = inst.enter_initialization_mode();
    inst.check("fmi2EnterInitializationMode", s)?;
    let inputs = Inputs::new(fmu, exp)?;
    inputs.apply(&mut inst, exp.start)?;
    let s = inst.exit_initialization_mode();
    inst.check("fmi2ExitInitializationMode", s)?;
    let mut rec = Recorder::new(fmu, &exp.outputs)?;
    rec.sample(&mut inst, exp.start)?;
    let mut t = exp.start;
    let mut n: u64 = 0;
    while !(t > exp.stop || close(t, exp.stop)) {
        let mut next = exp.start + (n + 1) as f64 * exp.step;
        if next > exp.stop && !close(next, exp.stop) {
            next = exp.stop;
        }
        inputs.apply(&mut inst, t)?;
        let s = inst.do_step(t, next - t, true);
        if s == Status::Discard {
            let (_, reached) = inst.real_status(2);
            rec.trace.discarded_at = Some(reached);
            break;
        }
        inst.check("fmi2DoStep", s)?;
        t = next;
        n += 1;
        rec.sample(&mut inst, t)?;
    }
    let s = inst.terminate();
    inst.check("fmi2Terminate", s)?;
    Ok(rec.trace)
}

/// Model Exchange driven by a fixed-step classical RK4 (step `exp.rk4_step`, time from an
/// integer counter k, each step the difference of the grid times (k+1)·h − k·h), with state-event detection on the event indicators at step ends.
/// Stage arithmetic is x + k·(h/2), x + k·h and x + (k1 + 2(k2 + k3) + k4)·(h/6).
pub fn simulate_me_rk4(fmu: &Fmu, exp: &Experiment) -> Result<Trace, FmiError> {
    let mut inst = fmu.instantiate("quadform-me", Interface::ModelExchange, false)?;
    let s = inst.setup_experiment(None, exp.start, exp.set_stop_time.then_some(exp.stop));
    inst.check("fmi2SetupExperiment", s)?;
    for (n, v) in &exp.start_values {
        set_named(fmu, &mut inst, n, v)?;
    }
    let s = inst.enter_initialization_mode();
    inst.check("fmi2EnterInitializationMode", s)?;
    let inputs = Inputs::new(fmu, exp)?;
    inputs.apply(&mut inst, exp.start)?;
    let s = inst.exit_initialization_mode();
    inst.check("fmi2ExitInitializationMode", s)?;
    event_iteration(&mut inst)?;
    let s = inst.enter_continuous_time_mode();
    inst.check("fmi2EnterContinuousTimeMode", s)?;

    let nx = fmu.description.derivatives.len();
    let nz = fmu.description.number_of_event_indicators;
    let mut x = vec![0.0; nx];
    let s = inst.get_continuous_states(&mut x);
    inst.check("fmi2GetContinuousStates", s)?;
    let mut z = vec![0.0; nz];
    let mut z_new = vec![0.0; nz];
    let s = inst.get_event_indicators(&mut z);
    inst.check("fmi2GetEventIndicators", s)?;

    let h = exp.rk4_step;
    let per_output = (exp.step / h).round() as u64;
    if per_output == 0 || !close(per_output as f64 * h, exp.step) {
        return Err(FmiError::Other(format!(
            "rk4_step {h} must divide the output step {}",
            exp.step
        )));
    }
    let total = ((exp.stop - exp.start) / h).round() as u64;
    let mut rec = Recorder::new(fmu, &exp.outputs)?;
    rec.sample(&mut inst, exp.start)?;
    let (mut k1, mut k2, mut k3, mut k4) =
        (vec![0.0; nx], vec![0.0; nx], vec![0.0; nx], vec![0.0; nx]);
    let mut xs = vec![0.0; nx];
    let der = |inst: &mut Instance, t: f64, xs: &[f64], out: &mut [f64]| -> Result<(), FmiError> {
        let s = inst.set_time(t);
        inst.check("fmi2SetTime", s)?;
        let s = inst.set_continuous_states(xs);
        inst.check("fmi2SetContinuousStates", s)?;
        let s = inst.get_derivatives(out);
        inst.check("fmi2GetDerivatives", s).map(|_| ())
    };
    for step in 0..total {
        let t = exp.start + step as f64 * h;
        // The step between consecutive grid times k·h, as QuadPlant and the closed loop take it.
        let h = (step + 1) as f64 * h - step as f64 * h;
        der(&mut inst, t, &x, &mut k1)?;
        for i in 0..nx {
            xs[i] = x[i] + k1[i] * (0.5 * h);
        }
        der(&mut inst, t + 0.5 * h, &xs, &mut k2)?;
        for i in 0..nx {
            xs[i] = x[i] + k2[i] * (0.5 * h);
        }
        der(&mut inst, t + 0.5 * h, &xs, &mut k3)?;
        for i in 0..nx {
            xs[i] = x[i] + k3[i] * h;
        }
        der(&mut inst, t + h, &xs, &mut k4)?;
        let h6 = h / 6.0;
        for i in 0..nx {
            x[i] += (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]) * h6;
        }
        let t1 = exp.start + (step + 1) as f64 * exp.rk4_step;
        let s = inst.set_time(t1);
        inst.check("fmi2SetTime", s)?;
        let s = inst.set_continuous_states(&x);
        inst.check("fmi2SetContinuousStates", s)?;
        let (s, enter_event, terminate) = inst.completed_integrator_step();
        inst.check("fmi2CompletedIntegratorStep", s)?;
        if terminate {
            break;
        }
        let output_point = (step + 1) % per_output == 0;
        let s = inst.get_event_indicators(&mut z_new);
        inst.check("fmi2GetEventIndicators", s)?;
        let crossed = z.iter().zip(&z_new).any(|(a, b)| (*a > 0.0) != (*b > 0.0));
        // Input changes take effect at output points, through event mode.
        let input_change = output_point && !inputs.schedules.is_empty();
        if enter_event || crossed || input_change {
            let s = inst.enter_event_mode();
            inst.check("fmi2EnterEventMode", s)?;
            if input_change {
                inputs.apply(&mut inst, t1)?;
            }
            event_iteration(&mut inst)?;
            let s = inst.enter_continuous_time_mode();
            inst.check("fmi2EnterContinuousTimeMode", s)?;
            let s = inst.get_continuous_states(&mut x);
            inst.check("fmi2GetContinuousStates", s)?;
            let s = inst.get_event_indicators(&mut z_new);
            inst.check("fmi2GetEventIndicators", s)?;
        }
        z.copy_from_slice(&z_new);
        if output_point {
            rec.sample(&mut inst, t1)?;
        }
    }
    let s = inst.terminate();
    inst.check("fmi2Terminate", s)?;
    Ok(rec.trace)
}

fn event_iteration(inst: &mut Instance) -> Result<(), FmiError> {
    for _ in 0..100 {
        let (s, info) = inst.new_discrete_states();
        inst.check("fmi2NewDiscreteStates", s)?;
        if info.terminate_simulation {
            return Err(FmiError::Other("the FMU asked to terminate".into()));
        }
        if !info.new_discrete_states_needed {
            return Ok(());
        }
    }
    Err(FmiError::Other(
        "event iteration did not converge in 100 rounds".into(),
    ))
}
