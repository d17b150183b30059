//! QuadPlant's archive: the default experiment as the reference result and the documentation
//! notes (design §10.1).

use std::path::PathBuf;

use super::model::QuadPlant;
use super::variables::{default_table, start_toml, STATES};
use crate::package::{default_experiment_csv, write_into, FmuContents, LsRef, PackageError};
use crate::runtime::PackageTarget;
use crate::variables::VariableTable;

/// The outputs the shipped reference result holds: position, attitude, velocity, yaw rate.
pub const REFERENCE_VARIABLES: [&str; 10] = [
    "x", "y", "z", "roll", "pitch", "yaw", "vx", "vy", "vz", "yaw_rate",
];

/// Writes `<out>/QuadPlant.fmu` with the compiled defaults, and the full reference result
/// beside it (`<out>/QuadPlant_reference.csv`, a test artefact).
pub fn package(target: &PackageTarget) -> Result<PathBuf, String> {
    let table = default_table();
    let reference = LsRef {
        full_csv: reference_csv(&table).map_err(|e| e.to_string())?,
        variables: REFERENCE_VARIABLES.iter().map(|s| s.to_string()).collect(),
        stride: 1,
    };
    write_into(
        target.out,
        &FmuContents {
            table: &table,
            start_toml: start_toml(&table)?,
            library: target.library,
            reference,
            doc_notes: notes(),
        },
    )
}

/// QuadPlant's default experiment through the Rust API (CS semantics: the outputs at every
/// communication point), as CSV with a `time` column and every output.
pub fn reference_csv(table: &VariableTable) -> Result<String, PackageError> {
    let values = table.start_values();
    let info = &table.info;
    let mut rt = QuadPlant::build(&values, info.default_start).map_err(PackageError::Model)?;
    default_experiment_csv(table, &mut rt).map_err(PackageError::Model)
}

/// Notes on the QuadPlant documentation page.
pub fn notes() -> String {
    format!(
        "<h2>Use</h2><p>Inputs <code>motor.w1..w4</code> (rad/s; start at hover, clamped to [w_min, w_max]) and <code>wind.*</code>, disturbance inputs <code>force.*</code> (N, world frame) and <code>torque.*</code> (N&#183;m, body frame), zero unless set; outputs the 12 states and <code>grounded</code>. Co-Simulation integrates with classical RK4 at the fixed step <code>sim.dt</code> (any communication step; an off-grid point gets one shortened step). Model Exchange exposes the {n} continuous states for a variable-step solver and provides <code>fmi2GetDirectionalDerivative</code> (<code>providesDirectionalDerivative=\"true\"</code>): exact partial derivatives, not finite differences, of the state derivatives and the state outputs with respect to the states and the inputs, for a Jacobian or a linearisation (Co-Simulation does not provide it). Ground contact (<code>plant.ground_contact</code>, off by default) makes z an event indicator (k&#931;&#969;&#178; &#8722; m g while grounded).</p>",
        n = STATES.len()
    )
}
