//! Per-run figures of merit (design §8, §11): the native backend's run, and the time integrals
//! of the tracking error that both backends compute on the physics grid, the native one from
//! the `Simulation`, the `fmu:` one from the FMU's `uavN.err.*` outputs
//! ([`crate::fmu_backend`]), with one sampler so that their figures agree bit for bit.

use quadform_model::metrics::Axes;
use quadform_model::metrics::TrapezoidIntegral;
use quadform_model::report::{self, RunReport};
use quadform_model::signals::SignalId;
use quadform_model::{Scenario, Simulation};
use serde::Serialize;

use crate::job::Metric;

/// What one run measured: the formation RMSE per axis, the figure of merit and the figures
/// a job's constraints name.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFigures {
    pub rmse: Axes,
    /// The figure of the job's [`Metric`].
    pub figure: f64,
    /// The run-report figure at each requested path (`None` = undefined for this run).
    pub named: Vec<Option<f64>>,
}

/// One native run of `s` (its seed, disturbance and duration included): per-axis formation
/// RMSE, the figure of `metric` and the run-report figures at `paths`.
pub fn run_figure(s: &Scenario, metric: Metric, paths: &[String]) -> Result<RunFigures, String> {
    let mut sim = Simulation::new(s).map_err(|e| format!("invalid: {e}"))?;
    let (m, figure) = match metric {
        Metric::Rmse | Metric::Ise => {
            let m = sim.run().map_err(|e| e.to_string())?;
            let a = &m.aggregate;
            let fig = match metric {
                Metric::Rmse => a.rmse.mean(),
                _ => a.mse.mean() * s.duration,
            };
            (m, fig)
        }
        Metric::Iae | Metric::Itae => {
            let ints = error_integrals(&mut sim)?;
            let fig = match metric {
                Metric::Iae => ints.iae,
                _ => ints.itae,
            };
            (sim.metrics(), fig)
        }
    };
    let rmse = m.aggregate.rmse;
    let named = if paths.is_empty() {
        Vec::new()
    } else {
        let report = RunReport::new(s, m).to_json();
        paths
            .iter()
            .map(|p| report::figure(&report, p).map_err(|e| e.to_string()))
            .collect::<Result<_, _>>()?
    };
    Ok(RunFigures {
        rmse,
        figure,
        named,
    })
}

/// Time integrals of the tracking error e = r_i − p_i (design §8's error), trapezoid rule on the
/// physics samples, averaged over vehicles and axes x, y, z.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ErrorIntegrals {
    /// ∫|e| dt, m·s.
    pub iae: f64,
    /// ∫e² dt, m²·s.
    pub ise: f64,
    /// ∫t|e| dt, m·s².
    pub itae: f64,
}

/// What [`integrate_errors`] measures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErrorRecord {
    pub integrals: ErrorIntegrals,
    /// Formation MSE per axis (mean over vehicles), m².
    pub mse: Axes,
    /// Formation RMSE per axis (mean over vehicles of the per-vehicle RMSE, design §8), m.
    pub rmse: Axes,
}

/// A closed loop that can be advanced and read at the physics steps: the native `Simulation`
/// or a QuadFormation FMU instance.
pub trait ErrorSource {
    /// Advances to `t`, s.
    fn step_to(&mut self, t: f64) -> Result<(), String>;
    /// The tracking errors e = r_i − p_i now, vehicle-major (x, y, z of each vehicle), m.
    fn errors(&mut self, out: &mut [f64]) -> Result<(), String>;
}

impl ErrorSource for (&mut Simulation, &[SignalId]) {
    fn step_to(&mut self, t: f64) -> Result<(), String> {
        self.0.step_to(t).map_err(|e| e.to_string())
    }

    fn errors(&mut self, out: &mut [f64]) -> Result<(), String> {
        for (o, &id) in out.iter_mut().zip(self.1) {
            *o = self.0.signal(id);
        }
        Ok(())
    }
}

/// Steps `src` from t = 0 to `duration` on the physics grid k·`dt` (the last step shortened)
/// and integrates its errors by the trapezoid rule: the per-vehicle MSE of design §8 and the
/// IAE/ISE/ITAE integrals.
pub fn integrate_errors(
    src: &mut impl ErrorSource,
    vehicles: usize,
    duration: f64,
    dt: f64,
) -> Result<ErrorRecord, String> {
    let m = 3 * vehicles;
    let mut e = vec![0.0; m];
    let mut squared = vec![TrapezoidIntegral::new(); m];
    let (mut iae, mut itae) = (TrapezoidIntegral::new(), TrapezoidIntegral::new());
    let mut push = |t: f64, e: &[f64]| {
        let mut abs = 0.0;
        for (acc, v) in squared.iter_mut().zip(e) {
            acc.push(t, v * v);
            abs += v.abs();
        }
        iae.push(t, abs);
        itae.push(t, t * abs);
    };
    src.errors(&mut e)?;
    push(0.0, &e);
    let tol = 1e-9 * dt;
    let mut t = 0.0;
    let mut k: u64 = 0;
    while t < duration - tol {
        k += 1;
        t = (k as f64 * dt).min(duration);
        src.step_to(t)?;
        src.errors(&mut e)?;
        push(t, &e);
    }
    let per_vehicle = |f: &dyn Fn(f64) -> f64| -> Axes {
        let mut sum = [0.0; 3];
        for (j, acc) in squared.iter().enumerate() {
            sum[j % 3] += f(acc.mean());
        }
        let n = vehicles.max(1) as f64;
        Axes {
            x: sum[0] / n,
            y: sum[1] / n,
            z: sum[2] / n,
        }
    };
    let mf = m.max(1) as f64;
    Ok(ErrorRecord {
        integrals: ErrorIntegrals {
            iae: iae.integral() / mf,
            ise: squared.iter().map(TrapezoidIntegral::integral).sum::<f64>() / mf,
            itae: itae.integral() / mf,
        },
        mse: per_vehicle(&|v| v),
        rmse: per_vehicle(&f64::sqrt),
    })
}

/// The figure of `metric` from a record of a run of `duration` s.
pub fn figure_of(r: &ErrorRecord, metric: Metric, duration: f64) -> f64 {
    match metric {
        Metric::Rmse => r.rmse.mean(),
        Metric::Ise => r.mse.mean() * duration,
        Metric::Iae => r.integrals.iae,
        Metric::Itae => r.integrals.itae,
    }
}

/// Runs `sim` to its duration one physics step at a time, integrating the error signals.
pub fn error_integrals(sim: &mut Simulation) -> Result<ErrorIntegrals, String> {
    let n = sim.vehicles();
    let mut ids: Vec<SignalId> = Vec::with_capacity(3 * n);
    for i in 1..=n {
        for a in ["x", "y", "z"] {
            let name = format!("uav{i}.err.{a}");
            ids.push(
                sim.signal_id(&name)
                    .ok_or_else(|| format!("no signal {name}"))?,
            );
        }
    }
    let duration = sim.scenario().duration;
    let dt = sim.dt();
    let record = integrate_errors(&mut (sim, ids.as_slice()), n, duration, dt)?;
    Ok(record.integrals)
}
