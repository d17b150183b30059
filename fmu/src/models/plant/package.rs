//! QuadPlant's archive: the default experiment as the reference result and the documentation
//! notes (design §10.1).

use std::path::PathBuf;

use super::model::QuadPlant;
use super::variables::{default_table, start_toml, NAME, STATES};
use crate::package::{csv_real, write_fmu, write_full_reference, FmuContents, LsRef, PackageError};
use crate::runtime::{FmuModel, PackageTarget};
use crate::variables::{Access, Causality, VarType, VariableTable};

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
    let out = target.out;
    std::fs::create_dir_all(out).map_err(|e| format!("creating {}: {e}", out.display()))?;
    write_full_reference(out, NAME, &reference)?;
    let contents = FmuContents {
        table: &table,
        start_toml: start_toml(&table)?,
        library: target.library,
        reference,
        doc_notes: notes(),
    };
    let path = out.join(format!("{NAME}.fmu"));
    write_fmu(&contents, &path).map_err(|e| e.to_string())?;
    Ok(path)
}

/// QuadPlant's default experiment through the Rust API (CS semantics: the outputs at every
/// communication point), as CSV with a `time` column and every output.
pub fn reference_csv(table: &VariableTable) -> Result<String, PackageError> {
    let values = table.start_values();
    let info = &table.info;
    let mut rt = QuadPlant::build(&values, info.default_start).map_err(PackageError::Model)?;
    let outputs: Vec<(String, u32)> = table
        .vars
        .iter()
        .filter(|v| v.causality == Causality::Output && v.ty == VarType::Real)
        .filter_map(|v| match v.access {
            Access::Model(id) => Some((v.name.clone(), id)),
            _ => None,
        })
        .collect();
    let mut csv = String::from("time");
    for (n, _) in &outputs {
        csv.push(',');
        csv.push_str(n);
    }
    csv.push('\n');
    let n = ((info.default_stop - info.default_start) / info.default_step).round() as u64;
    for k in 0..=n {
        let t = info.default_start + k as f64 * info.default_step;
        if k > 0 {
            rt.step_to(t).map_err(|d| PackageError::Model(d.message))?;
        }
        csv.push_str(&csv_real(t));
        for (_, id) in &outputs {
            csv.push(',');
            csv.push_str(&csv_real(rt.get_real(*id)));
        }
        csv.push('\n');
    }
    Ok(csv)
}

/// Notes on the QuadPlant documentation page.
pub fn notes() -> String {
    format!(
        "<h2>Use</h2><p>Inputs <code>motor.w1..w4</code> (rad/s; start at hover, clamped to [w_min, w_max]) and <code>wind.*</code>, disturbance inputs <code>force.*</code> (N, world frame) and <code>torque.*</code> (N&#183;m, body frame), zero unless set; outputs the 12 states and <code>grounded</code>. Co-Simulation integrates with classical RK4 at the fixed step <code>sim.dt</code> (any communication step; an off-grid point gets one shortened step). Model Exchange exposes the {n} continuous states for a variable-step solver. Ground contact (<code>plant.ground_contact</code>, off by default) makes z an event indicator (k&#931;&#969;&#178; &#8722; m g while grounded).</p>",
        n = STATES.len()
    )
}
