//! The live QuadWind: the closed loop's wind process on the sim.dt grid.
//!
//! Timing. Communication points are the physics steps t_k = k·sim.dt (the closed loop's
//! clock). fmi2DoStep from t_k moves the process to the step that starts there, exactly as the
//! closed loop's `Disturbances::advance(t_k, leader z, Δ_k)` with Δ_k = (k+1)·dt − k·dt, from
//! the leader's altitude as set at t_k, and evaluates it at each vehicle's altitude as set at
//! t_k; after the step the outputs are those winds, the ones over [t_k, t_k+1]. No output
//! depends on an input at the same communication point; before the first step they are 0. A
//! communication step other than sim.dt is refused: the process needs the leader's altitude at
//! every physics step.

use nalgebra::Vector3;
use quadform_model::control::config::MIN_PERIOD;
use quadform_model::disturbance::Disturbances;
use serde::{Deserialize, Serialize};

use super::variables::first_input;
use crate::models::formation::config::scenario_over_with;
use crate::runtime::{
    snapshot_as, Built, Diverged, FmuModel, Interface, ModelSnapshot, Parameters, Unsupported,
};

/// Relative tolerance of a communication step against sim.dt.
const STEP_TOLERANCE: f64 = 1e-9;

/// The most physics steps a restored process may have taken: 2^40.
pub const MAX_RESTORED_STEPS: u64 = 1 << 40;

/// What an FMU state of QuadWind holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WindState {
    /// Communication points passed (the physics step k the FMU is at).
    pub k: u64,
    /// The process before its move to step k.
    pub before: Disturbances,
    /// Each vehicle's altitude as set, m.
    pub z: Vec<f64>,
    /// Each vehicle's wind over the last step taken (the outputs), m/s.
    pub wind: Vec<[f64; 3]>,
}

/// The live wind of one instance.
pub struct QuadWind {
    state: WindState,
    dt: f64,
    start_time: f64,
}

impl QuadWind {
    /// Builds the process of the instance's scenario.
    pub fn build(p: &Parameters) -> Result<Self, String> {
        // The wind has no controller and no link: its control period is set to the first
        // multiple of sim.dt in range and its link to the default, so that their checks (a
        // period that is a multiple of sim.dt, a delay that is one of the period) cannot
        // refuse a sim.dt the wind takes.
        let s = scenario_over_with(
            p.table,
            p.values,
            p.set_by_importer,
            p.base_config.unwrap_or(""),
            &[],
            |tree| {
                let dt = tree
                    .get("sim")
                    .and_then(|sim| sim.get("dt"))
                    .and_then(toml::Value::as_float);
                if let (Some(dt), Some(toml::Value::Table(ctrl))) = (dt, tree.get_mut("ctrl")) {
                    let period = dt * (MIN_PERIOD / dt).ceil().max(1.0);
                    ctrl.insert("period".into(), toml::Value::Float(period));
                }
                if let Some(toml::Value::Table(formation)) = tree.get_mut("formation") {
                    formation.remove("link");
                }
            },
        )?;
        let first = first_input(p.table);
        let n = p.table.vars[first..]
            .iter()
            .take_while(|v| v.name.ends_with(".z") && v.name.starts_with("uav"))
            .count();
        let z = (0..n)
            .map(|i| p.values[first + i].as_real().unwrap_or(0.0))
            .collect();
        Ok(Self {
            state: WindState {
                k: 0,
                before: Disturbances::new(&s.disturbance, 0, s.seed, s.sim.dt),
                z,
                wind: vec![[0.0; 3]; n],
            },
            dt: s.sim.dt,
            start_time: p.start_time,
        })
    }
}

/// The registry's constructor.
pub fn build(p: &Parameters) -> Built {
    Ok(Box::new(QuadWind::build(p)?))
}

/// The registry's restore: built from the saved parameters, then the checked state.
pub fn restore(p: &Parameters, snapshot: &dyn ModelSnapshot) -> Built {
    let mut w = QuadWind::build(p)?;
    w.restore(snapshot)?;
    Ok(Box::new(w))
}

impl FmuModel for QuadWind {
    fn time(&self, _: Interface) -> f64 {
        self.start_time + self.state.k as f64 * self.dt
    }

    fn check_step(&self, h: f64) -> Result<(), String> {
        if (h - self.dt).abs() <= STEP_TOLERANCE * self.dt {
            Ok(())
        } else {
            Err(format!(
                "must be sim.dt = {} s: the turbulence moves once per physics step from the leader's altitude at its start, which only a communication point at every physics step gives",
                self.dt
            ))
        }
    }

    fn step_to(&mut self, _target: f64) -> Result<(), Diverged> {
        let st = &mut self.state;
        let t = st.k as f64 * self.dt;
        let h = (st.k + 1) as f64 * self.dt - t;
        st.before.advance(t, st.z[0], h);
        for (w, &z) in st.wind.iter_mut().zip(&st.z) {
            // As the closed loop adds its extra wind (none in a composed formation).
            *w = (st.before.wind(z) + Vector3::zeros()).into();
        }
        st.k += 1;
        Ok(())
    }

    /// 3(i − 1) + c: vehicle i's wind component c (x, y, z), m/s.
    fn get_real(&self, id: u32) -> f64 {
        let (i, c) = (id as usize / 3, id as usize % 3);
        self.state.wind.get(i).map_or(f64::NAN, |w| w[c])
    }

    fn set_real_input(&mut self, id: u32, value: f64) -> Result<(), Unsupported> {
        if let Some(z) = self.state.z.get_mut(id as usize) {
            *z = value;
        }
        Ok(())
    }

    fn snapshot(&self) -> Box<dyn ModelSnapshot> {
        Box::new(self.state.clone())
    }

    fn restore(&mut self, snapshot: &dyn ModelSnapshot) -> Result<(), String> {
        let saved = snapshot_as::<WindState>(snapshot)?;
        let corrupt = |what: String| Err(format!("corrupt wind state: {what}"));
        if saved.k > MAX_RESTORED_STEPS {
            return corrupt(format!("k = {}: at most {MAX_RESTORED_STEPS}", saved.k));
        }
        if saved.z.len() != self.state.z.len() {
            return corrupt(format!(
                "z has {} entries, the FMU {} vehicles",
                saved.z.len(),
                self.state.z.len()
            ));
        }
        if let Some(i) = saved.z.iter().position(|z| !z.is_finite()) {
            return corrupt(format!("z[{i}] = {}: must be finite", saved.z[i]));
        }
        if saved.wind.len() != saved.z.len() {
            return corrupt(format!(
                "wind has {} entries, z {}",
                saved.wind.len(),
                saved.z.len()
            ));
        }
        if let Some(i) = saved
            .wind
            .iter()
            .position(|w| !w.iter().all(|v| v.is_finite()))
        {
            return corrupt(format!("wind[{i}] = {:?}: must be finite", saved.wind[i]));
        }
        saved
            .before
            .check_restored(&self.state.before)
            .map_err(|e| format!("corrupt wind state: before: {e}"))?;
        self.state = saved.clone();
        Ok(())
    }
}
