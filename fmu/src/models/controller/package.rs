//! QuadController's archive: start.toml (the scenario), the default experiment as the
//! reference result and the documentation notes.

use std::path::PathBuf;

use quadform_model::Scenario;

use super::model::QuadController;
use super::variables::{canonical_scenario, table};
use crate::package::{default_experiment_csv, write_into, FmuContents, LsRef};
use crate::runtime::{PackageTarget, Parameters};
use crate::variables::VariableTable;

/// The outputs the shipped reference result holds.
pub const REFERENCE_VARIABLES: [&str; 10] = [
    "motor.w1",
    "motor.w2",
    "motor.w3",
    "motor.w4",
    "error.x",
    "error.z",
    "error.roll",
    "gain.z.kp",
    "gain.z.ki",
    "gain.z.kd",
];

/// Every how many communication points the shipped reference result has a row (0.01 s at
/// the default ctrl.period of 2 ms).
const REFERENCE_STRIDE: usize = 5;

/// start.toml: the scenario the controller's settings come from.
pub fn start_toml(scenario: &Scenario) -> String {
    format!(
        "# QuadController start values: the scenario its settings come from, read at\n# fmi2Instantiate (the same keys as a quadform scenario; `vehicle` is the FMU's own parameter).\n{}",
        quadform_model::scenario::commented_toml(scenario)
    )
}

/// Writes `<out>/QuadController.fmu` with the compiled defaults, and the full reference result
/// beside it (`<out>/QuadController_reference.csv`, a test artefact).
pub fn package(target: &PackageTarget) -> Result<PathBuf, String> {
    let scenario = canonical_scenario();
    let t = table(&scenario)?;
    let start = start_toml(&scenario);
    let reference = LsRef {
        full_csv: reference_csv(&t, &start)?,
        variables: REFERENCE_VARIABLES.iter().map(|s| s.to_string()).collect(),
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

/// The default experiment through the Rust API: the leader's controller with its inputs at
/// their start values (a vehicle resting at the origin, grounded, under the step reference),
/// every output at every communication point (ctrl.period).
pub fn reference_csv(t: &VariableTable, start: &str) -> Result<String, String> {
    let values = t.start_values();
    let set = vec![false; values.len()];
    let info = &t.info;
    let mut c = QuadController::build(&Parameters {
        table: t,
        values: &values,
        set_by_importer: &set,
        start_time: info.default_start,
        base_config: Some(start),
    })?;
    default_experiment_csv(t, &mut c)
}

/// Notes on the QuadController documentation page.
pub fn notes() -> String {
    "<h2>Use</h2>\
<p>One vehicle's controller exactly as inside the quadform closed loop (the same Rust function per control update): connect QuadPlant's 12 state outputs and <code>grounded</code> to the inputs of the same names and <code>motor.w1..w4</code> back to QuadPlant. Set <code>vehicle</code> (1 = leader) and the scenario settings (the keys of a quadform scenario; set the same values on every controller). The leader tracks the reference (<code>reference.*</code>, or the inputs <code>ref.*</code> with <code>reference.kind = external</code>); a follower tracks its slot around the leader's measured pose: connect its <code>leader.x/y/z/yaw</code> to the leader controller's <code>measured.x/y/z/yaw</code>. Its sensor noise (<code>disturbance.kind</code> other than nominal) is the vehicle's own stream of <code>seed</code>, so a composed system draws the same noise as the closed loop. The force and torque noise and the wind act on the plant, not here.</p>\
<h2>Timing</h2>\
<p>Control instants are the multiples of <code>ctrl.period</code> after the start time. At an instant t the update uses the inputs set at t: set them and the outputs at t already show the update (outputs there depend on the inputs as the table below lists; a master evaluates the leader's controller, then the followers', then the plants, before stepping). After <code>fmi2DoStep(t, h)</code> and until the next instant the outputs hold that update (zero-order hold); inputs set between instants take part in the next one. A communication step must divide <code>ctrl.period</code> (<code>ctrl.period/n</code>) and may not pass an instant; any other step is refused with fmi2Error and a message. With QuadPlant at communication step <code>sim.dt</code>, the composed formation reproduces the closed loop (QuadFormation) bit for bit.</p>\
<p>A follower of the leader's measurement receives it through <code>formation.link</code> (delay, sending period, losses on the follower's own stream of <code>seed</code>), as in the closed loop: connect the leader's <code>measured.*</code> at every instant and the link delays and drops inside the follower.</p>"
        .to_string()
}
