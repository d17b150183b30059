//! The `fmu:PATH` backend: every run of the tuner simulated by a QuadFormation.fmu through the
//! FMI importer ([`quadform_fmi_import`]), so a job can tune exactly the FMU that will be shipped.
//!
//! One run: instantiate (Co-Simulation), the whole candidate scenario as the `config` parameter
//! (TOML over the FMU's start.toml; a run whose merge would not be the candidate itself, where
//! start.toml sets an optional setting the candidate leaves unset, is refused),
//! initialise, then one doStep per physics step while the tracking errors `uavN.err.{x,y,z}`
//! are integrated by the same sampler the native IAE/ITAE path uses
//! ([`crate::figures::integrate_errors`]). The cost of a run is therefore the native one up to
//! rounding; the tests find it bit-identical.

use std::fmt;
use std::path::{Path, PathBuf};

use quadform_model::metrics::Axes;
use quadform_model::Scenario;

use crate::figures::{figure_of, integrate_errors, ErrorSource};
use crate::job::Metric;
use quadform_fmi_import::{Fmu, Instance, Interface, Status, VarType};

/// A QuadFormation.fmu opened for the tuner (unpacked once, shared by the parallel runs).
pub struct FmuBackend {
    path: PathBuf,
    fmu: Fmu,
    vehicles: usize,
    config: u32,
    /// `uavN.err.{x,y,z}`, vehicle-major.
    errors: Vec<u32>,
    /// What `config` is merged over: resources/start.toml, else the compiled defaults.
    start: Scenario,
}

impl fmt::Debug for FmuBackend {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("FmuBackend")
            .field("path", &self.path)
            .field("vehicles", &self.vehicles)
            .finish()
    }
}

impl FmuBackend {
    /// Opens `path` and checks it is a QuadFormation FMU with Co-Simulation; the error says
    /// what is wrong with it.
    pub fn open(path: &Path) -> Result<FmuBackend, String> {
        let fmu = Fmu::open(path).map_err(|e| e.to_string())?;
        let d = &fmu.description;
        if d.model_identifier(Interface::CoSimulation).is_none() {
            return Err("the FMU has no Co-Simulation interface".into());
        }
        let config = match d.variable("config") {
            Some(v) if v.ty == VarType::String => v.value_reference,
            _ => return Err(
                "not a QuadFormation FMU (no String parameter `config`; build one with build-fmu)"
                    .into(),
            ),
        };
        let mut errors = Vec::new();
        let mut vehicles = 0;
        while let Some(x) = d.variable(&format!("uav{}.err.x", vehicles + 1)) {
            errors.push(x.value_reference);
            for a in ["y", "z"] {
                let name = format!("uav{}.err.{a}", vehicles + 1);
                let v = d
                    .variable(&name)
                    .ok_or_else(|| format!("no output {name}"))?;
                errors.push(v.value_reference);
            }
            vehicles += 1;
        }
        if vehicles == 0 {
            return Err("not a QuadFormation FMU (no output uav1.err.x)".into());
        }
        let start_path = fmu.dir().join("resources").join("start.toml");
        let start = match std::fs::read_to_string(&start_path) {
            Ok(text) => {
                Scenario::from_toml_str(&text).map_err(|e| format!("resources/start.toml: {e}"))?
            }
            Err(_) => quadform_fmu::models::formation::canonical_scenario(vehicles),
        };
        Ok(FmuBackend {
            path: path.to_path_buf(),
            fmu,
            vehicles,
            config,
            errors,
            start,
        })
    }

    /// Checks that the FMU runs `s` itself: its start.toml under `s` merged as `config` gives
    /// `s` back (it would not when start.toml sets an optional setting, a per-channel law or
    /// `wind.w20`, that `s` leaves unset).
    pub fn agrees(&self, s: &Scenario) -> Result<(), String> {
        let seen = Scenario::from_table_over(&self.start, s.to_table())
            .map_err(|e| format!("invalid: {e}"))?;
        if seen == *s {
            return Ok(());
        }
        let mine: std::collections::HashSet<String> =
            s.to_toml().lines().map(String::from).collect();
        let extra: Vec<String> = seen
            .to_toml()
            .lines()
            .filter(|l| !mine.contains(*l))
            .take(3)
            .map(String::from)
            .collect();
        Err(format!(
            "the FMU's resources/start.toml sets what the scenario leaves unset ({}), so the FMU \
             would not run the scenario; use an FMU without those settings",
            extra.join("; ")
        ))
    }

    /// The FMU file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The FMU's own shared library (for writing a tuned FMU with the very binary evaluated).
    pub fn library(&self) -> Result<PathBuf, String> {
        self.fmu
            .binary_path(Interface::CoSimulation)
            .map_err(|e| e.to_string())
    }

    /// Formation size the FMU was built for.
    pub fn vehicles(&self) -> usize {
        self.vehicles
    }

    /// One run of `s` (its seed, disturbance and duration included): per-axis formation RMSE
    /// and the figure of `metric`.
    pub fn run(&self, s: &Scenario, metric: Metric) -> Result<(Axes, f64), String> {
        if s.formation.count() != self.vehicles {
            return Err(format!(
                "the scenario has {} vehicles, the FMU {}",
                s.formation.count(),
                self.vehicles
            ));
        }
        self.agrees(s)?;
        let mut inst = self
            .fmu
            .instantiate("quadform-tune", Interface::CoSimulation, false)
            .map_err(|e| e.to_string())?;
        let config = s.to_toml();
        let invalid = |e: quadform_fmi_import::FmiError| format!("invalid: {e}");
        let st = inst.setup_experiment(None, 0.0, Some(s.duration));
        inst.check("fmi2SetupExperiment", st).map_err(invalid)?;
        let st = inst.set_string(&[self.config], &[config.as_str()]);
        inst.check("fmi2SetString", st).map_err(invalid)?;
        let st = inst.enter_initialization_mode();
        inst.check("fmi2EnterInitializationMode", st)
            .map_err(invalid)?;
        // A bad configuration is reported here, with the FMU's message naming the key.
        let st = inst.exit_initialization_mode();
        inst.check("fmi2ExitInitializationMode", st)
            .map_err(invalid)?;
        let mut run = FmuRun {
            inst,
            time: 0.0,
            vrs: &self.errors,
        };
        let record = integrate_errors(&mut run, self.vehicles, s.duration, s.sim.dt)?;
        let _ = run.inst.terminate();
        Ok((record.rmse, figure_of(&record, metric, s.duration)))
    }
}

/// An initialised instance being stepped.
struct FmuRun<'a> {
    inst: Instance,
    time: f64,
    vrs: &'a [u32],
}

impl ErrorSource for FmuRun<'_> {
    fn step_to(&mut self, t: f64) -> Result<(), String> {
        let s = self.inst.do_step(self.time, t - self.time, true);
        if s == Status::Discard {
            let (_, reached) = self.inst.real_status(2);
            return Err(format!("diverged at t = {reached} s"));
        }
        self.inst
            .check("fmi2DoStep", s)
            .map_err(|e| e.to_string())?;
        self.time = t;
        Ok(())
    }

    fn errors(&mut self, out: &mut [f64]) -> Result<(), String> {
        let s = self.inst.get_real(self.vrs, out);
        self.inst
            .check("fmi2GetReal", s)
            .map(|_| ())
            .map_err(|e| e.to_string())
    }
}
