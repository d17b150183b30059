//! QuadWind's archive: start.toml (the scenario), the default experiment as the reference
//! result and the documentation notes.

use std::path::PathBuf;

use super::model::QuadWind;
use super::variables::table;
use crate::models::controller::package::start_toml;
use crate::models::controller::variables::canonical_scenario;
use crate::package::{default_experiment_csv, write_into, FmuContents, LsRef};
use crate::runtime::{PackageTarget, Parameters};
use crate::variables::{Causality, VariableTable};

/// Every how many communication points (sim.dt) the shipped reference result has a row.
const REFERENCE_STRIDE: usize = 10;

/// Writes `<out>/QuadWind.fmu` for `target.vehicles` vehicles with the compiled defaults, and
/// the full reference result beside it (`<out>/QuadWind_reference.csv`, a test artefact).
pub fn package(target: &PackageTarget) -> Result<PathBuf, String> {
    let scenario = canonical_scenario();
    let t = table(target.vehicles, &scenario)?;
    let start = start_toml(&scenario);
    let full_csv = reference_csv(&t, &start)?;
    let variables: Vec<String> = t
        .vars
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .take(9)
        .map(|v| v.name.clone())
        .collect();
    let reference = LsRef {
        full_csv,
        variables,
        stride: REFERENCE_STRIDE,
    };
    write_into(
        target.out,
        &FmuContents {
            table: &t,
            start_toml: start,
            library: target.library,
            reference,
            doc_notes: notes(),
        },
    )
}

/// The default experiment through the Rust API, every output at every communication point.
pub fn reference_csv(t: &VariableTable, start: &str) -> Result<String, String> {
    let values = t.start_values();
    let set = vec![false; values.len()];
    let info = &t.info;
    let mut w = QuadWind::build(&Parameters {
        table: t,
        values: &values,
        set_by_importer: &set,
        start_time: info.default_start,
        base_config: Some(start),
    })?;
    default_experiment_csv(t, &mut w)
}

/// Notes on the QuadWind documentation page.
pub fn notes() -> String {
    "<h2>Use</h2>\
<p>The wind of a formation exactly as the quadform closed loop makes it: one mean wind profile, one Dryden turbulence field and one gust, the turbulence parameters of each physics step taken from the leader's altitude at its start, the wind of each vehicle evaluated at its own altitude. Connect each QuadPlant's <code>z</code> to <code>uav&lt;i&gt;.z</code> and <code>uav&lt;i&gt;.wind.*</code> to its <code>wind.*</code>; set <code>disturbance.kind</code> (wind or wind-strong; nominal and noise give no wind), <code>disturbance.wind.*</code> and <code>seed</code> as in the scenario.</p>\
<h2>Timing</h2>\
<p>The communication step must be <code>sim.dt</code> (others are refused with fmi2Error): at each point t the process moves to the step starting at t with the leader's altitude set at t, and the outputs are the wind over that step at the altitudes set at t. A master evaluates it after the controllers and before the plants.</p>"
        .to_string()
}
