//! `quadform tune --write-fmu` with the `fmu:` backend: the written FMU holds the tuned start
//! values, carries the backend's very binary and runs the tuned behaviour when told nothing.

#[path = "../../fmu/tests/common/mod.rs"]
mod fmu_common;

use std::process::Command;

use fmu_common::*;
use quadform_fmi_import::driver::{simulate_cs, Experiment};
use quadform_fmi_import::Fmu;
use quadform_model::{Scenario, Simulation};

const JOB: &str = r#"
[training]
scenarios = ["nominal", "noise", "wind"]
seeds = [11, 12]
duration = 2.5
[validation]
seeds = [21]
duration = 1.0
[params.xy]
kp_min = [0.3, 3.0]
[params.z]
kp_min = [0.3, 4.0]
kd_min = [0.5, 5.0]
de_max = [0.5, 12.0]
"#;

#[test]
fn write_fmu_holds_the_tuned_start_values_and_runs_the_tuned_behaviour() {
    let dir = std::env::temp_dir().join(format!("quadform-write-fmu-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let job = dir.join("job.toml");
    let backend = formation_path();
    std::fs::write(
        &job,
        format!(
            "backend = \"fmu:{}\"\nmax_evals = 8\n[solver]\nparticles = 4\npso_fraction = 0.8\n{}",
            backend.display(),
            JOB.replace("duration = 2.5", "duration = 1.0")
        ),
    )
    .unwrap();
    let out = dir.join("out");
    let fmu_path = dir.join("fmu").join("Tuned.fmu");
    let r = Command::new(env!("CARGO_BIN_EXE_quadform"))
        .args(["tune", "--json", "--job"])
        .arg(&job)
        .arg("--out")
        .arg(&out)
        .arg("--write-fmu")
        .arg(&fmu_path)
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let v: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    let tuned_text = std::fs::read_to_string(out.join("tuned.toml")).unwrap();
    let tuned = Scenario::from_toml_str(&tuned_text).unwrap();

    let fmu = Fmu::open(&fmu_path).unwrap();
    // The XML's start values are the best parameters...
    for key in ["fuzzy.z.kp_min", "fuzzy.z.de_max", "fuzzy.x.kp_min"] {
        let want = v["best"]["params"][key].as_f64().unwrap();
        assert_eq!(start_real(&fmu, key), want, "{key}");
    }
    // ... start.toml is the tuned scenario, headed by where it came from ...
    let start = std::fs::read_to_string(fmu.dir().join("resources/start.toml")).unwrap();
    assert!(start.contains(v["job_hash"].as_str().unwrap()));
    assert_eq!(start_scenario(&fmu), tuned);
    // ... the binary is the backend's, the one evaluated ...
    let default = Fmu::open(&backend).unwrap();
    let so = |f: &Fmu| std::fs::read(f.dir().join("binaries/linux64/QuadFormation.so")).unwrap();
    assert_eq!(so(&fmu), so(&default));
    // ... and the FMU runs the tuned scenario when told nothing.
    let mut e = Experiment::default_for(&fmu);
    e.stop = 3.0;
    e.outputs = vec!["uav1.z".into(), "uav2.x".into(), "mse.z".into()];
    let got = simulate_cs(&fmu, &e).unwrap();
    let mut sim = Simulation::new(&tuned).unwrap();
    for (k, t) in got.time.iter().enumerate() {
        if k > 0 {
            sim.step_to(*t).unwrap();
        }
        let want: Vec<f64> = e
            .outputs
            .iter()
            .map(|n| sim.signal(sim.signal_id(n).unwrap()))
            .collect();
        assert_close(&got.rows[k], &want, 1e-12, &format!("t = {t}"));
    }
    // Not the default FMU's behaviour.
    let plain = simulate_cs(&default, &e).unwrap();
    assert_ne!(plain.rows.last(), got.rows.last());
    let _ = std::fs::remove_dir_all(&dir);
}
