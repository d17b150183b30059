//! QuadFormation's archive (design §10.1): start.toml from a scenario, the default experiment
//! as the reference result, and tuned FMUs (design §11).

use std::path::{Path, PathBuf};

use quadform_model::sim::Simulation;
use quadform_model::Scenario;

use super::variables::{canonical_scenario, table, MAX_VEHICLES, NAME};
use crate::model_description::escape;
use crate::package::{csv_real, write_fmu, FmuContents};
use crate::runtime::PackageTarget;

/// Where the start values of a `build-fmu` FMU come from.
const BUILT_ORIGIN: &str = "the default preset (design §13), as built by build-fmu";

/// `origin` as one line: control characters become spaces.
fn one_line(origin: &str) -> String {
    origin
        .chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect()
}

/// A start.toml holding `scenario` in full, with a header saying where it came from.
pub fn start_toml_of(scenario: &Scenario, origin: &str) -> String {
    format!(
        "# QuadFormation start values (design §10): the scenario, read at fmi2Instantiate.\n# Origin: {}.\n# The XML start values are generated from this file; edit both with `quadform` (tuned FMUs).\n{}",
        one_line(origin),
        quadform_model::scenario::commented_toml(scenario)
    )
}

/// The default experiment through the Rust API: every signal at every 0.01 s.
pub fn reference_csv(scenario: &Scenario, step: f64) -> Result<String, String> {
    let mut sim = Simulation::new(scenario).map_err(|e| e.to_string())?;
    let ids = sim.signals().ids().to_vec();
    let mut csv = String::from("time");
    for n in sim.signal_names() {
        csv.push(',');
        csv.push_str(&n);
    }
    csv.push('\n');
    let n = (scenario.duration / step).round() as u64;
    for k in 0..=n {
        let t = k as f64 * step;
        if k > 0 {
            sim.step_to(t).map_err(|e| e.to_string())?;
        }
        csv.push_str(&csv_real(t));
        for id in &ids {
            csv.push(',');
            csv.push_str(&csv_real(sim.signal(*id)));
        }
        csv.push('\n');
    }
    Ok(csv)
}

/// Writes `<out>/QuadFormation.fmu` for `target.vehicles` vehicles with the compiled defaults.
pub fn package(target: &PackageTarget) -> Result<PathBuf, String> {
    let out = target.out;
    std::fs::create_dir_all(out).map_err(|e| format!("creating {}: {e}", out.display()))?;
    let path = out.join(format!("{NAME}.fmu"));
    package_scenario(
        &canonical_scenario(target.vehicles),
        BUILT_ORIGIN,
        target.library,
        &path,
    )?;
    Ok(path)
}

/// Writes a QuadFormation.fmu at `path` whose start values (resources/start.toml and the XML)
/// are `scenario`: a tuned FMU (design §11). `origin` says where the values came from (it heads
/// start.toml and the documentation page). The vehicle count is the scenario's; the GUID
/// depends on it alone, so any scenario of that size maps to the binary's table.
pub fn package_scenario(
    scenario: &Scenario,
    origin: &str,
    library: &Path,
    path: &Path,
) -> Result<(), String> {
    let n = scenario.formation.count();
    if !(1..=MAX_VEHICLES).contains(&n) {
        return Err(format!(
            "formation has {n} vehicles: a QuadFormation FMU takes 1 to {}",
            MAX_VEHICLES
        ));
    }
    let t = table(n, scenario)?;
    let csv = reference_csv(scenario, t.info.default_step)?;
    let notes = format!(
        "<h2>Use</h2><p>{n} vehicles (fixed when built). Every scalar scenario setting is a parameter (<code>controller</code>, <code>seed</code>, <code>disturbance.kind</code>, gains, fuzzy bounds, MF centers, <code>sim.dt</code>, <code>ctrl.period</code>, ...); <code>config</code> takes TOML for the rest. Any positive communication step works: the FMU steps its 1 ms RK4 grid and takes one shortened step to an off-grid point. A diverged run returns fmi2Discard; fmi2GetRealStatus(fmi2LastSuccessfulTime) tells how far it got.</p><p>Outputs after a step hold the state at that time and the controller outputs of the update there (design §15).</p><p>Start values: {}.</p>",
        escape(&one_line(origin))
    );
    let contents = FmuContents {
        table: &t,
        start_toml: start_toml_of(scenario, origin),
        library,
        reference_csv: csv,
        doc_notes: notes,
    };
    write_fmu(&contents, path).map_err(|e| e.to_string())
}
