//! The tuner through QuadFormation.fmu: the `fmu:` backend costs exactly what the native one does
//! for the same parameters, and `--write-fmu` writes an FMU whose start values are the result.

#[path = "../../fmu/tests/common/mod.rs"]
mod fmu_common;

use quadform_model::Named;
use std::process::Command;

use fmu_common::*;
use quadform_fmi_import::driver::{simulate_cs, Experiment};
use quadform_fmi_import::Fmu;
use quadform_model::metrics::Axes;
use quadform_model::{Scenario, Simulation};
use quadform_tune::job::{Backend, Job};
use quadform_tune::objective::{Engine, SimObjective};
use quadform_tune::search_base;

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

/// Bit for bit: both backends step the same model code on the same grid, and the FMU path's
/// error sampler integrates in the recorder's order.
fn close(a: f64, b: f64, what: &str) {
    assert_eq!(
        a.to_bits(),
        b.to_bits(),
        "{what}: native {a} vs FMU {b} (diff {:e})",
        (a - b).abs()
    );
}

fn close_axes(a: &Axes, b: &Axes, what: &str) {
    close(a.x, b.x, &format!("{what}.x"));
    close(a.y, b.y, &format!("{what}.y"));
    close(a.z, b.z, &format!("{what}.z"));
}

#[test]
fn fmu_backend_gives_the_same_cost_as_the_native_one() {
    let fmu = Engine::open(&Backend::Fmu(formation_path())).unwrap();
    for metric in ["rmse", "iae", "ise", "itae"] {
        let job = Job::from_toml_str(&format!("{JOB}[cost]\nmetric = \"{metric}\"\n")).unwrap();
        let base = search_base(&job).unwrap();
        let native = SimObjective::new(&job, &Engine::Native, &base, &job.training).unwrap();
        let through = SimObjective::new(&job, &fmu, &base, &job.training).unwrap();
        for (a, b) in native.baseline.iter().zip(&through.baseline) {
            close(*a, *b, &format!("{metric}: baseline"));
        }
        // The start point, two other points of the search space, and an invalid candidate.
        let space = job.space(&base).unwrap();
        let mut candidates: Vec<Scenario> = [0.15, 0.85]
            .iter()
            .map(|&u| space.apply(&base, &vec![u; space.dim()]))
            .collect();
        candidates.insert(0, base.clone());
        let mut invalid = base.clone();
        invalid.fuzzy.z.kp_max = -1.0;
        candidates.push(invalid);
        for (k, c) in candidates.iter().enumerate() {
            let (sa, ea) = native.assess(c);
            let (sb, eb) = through.assess(c);
            let what = format!("{metric}: candidate {k}");
            close(ea.cost, eb.cost, &what);
            assert_eq!(ea.failures, eb.failures, "{what}");
            for ((n, a), (m, b)) in ea.scenarios.iter().zip(&eb.scenarios) {
                assert_eq!(n, m);
                close(*a, *b, &format!("{what} {n}"));
            }
            for (a, b) in sa.iter().zip(&sb) {
                close_axes(
                    &a.rmse,
                    &b.rmse,
                    &format!("{what} {} rmse", a.scenario.name()),
                );
            }
            if k == 3 {
                let runs = job.training.runs().len();
                assert_eq!(ea.failures, runs, "the invalid candidate fails every run");
            } else {
                assert_eq!(ea.failures, 0, "{what}");
            }
        }
    }
}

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

#[test]
fn fmu_backend_refuses_what_it_cannot_run() {
    let err = |p: std::path::PathBuf| match Engine::open(&Backend::Fmu(p)) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("opened"),
    };
    assert!(err(plant_path()).contains("not a QuadFormation FMU"));
    assert!(err("no/such.fmu".into()).contains("backend = \"fmu:no/such.fmu\""));
    // A formation of another size is a usage error before any run.
    let fmu = Engine::open(&Backend::Fmu(formation_path())).unwrap();
    let mut five = quadform_model::preset::default_scenario();
    five.formation.shape = quadform_model::formation::Shape::Line;
    five.formation.vehicles = 5;
    let e = fmu.check(&five).unwrap_err().to_string();
    assert!(e.contains("built for 3 vehicles"), "{e}");
    fmu.check(&quadform_model::preset::default_scenario())
        .unwrap();
}

/// A copy of QuadFormation.fmu whose resources/start.toml is `start`.
fn with_start_toml(start: &str, out: &std::path::Path) {
    use std::io::{Read, Write};
    let src = std::fs::File::open(formation_path()).unwrap();
    let mut zin = zip::ZipArchive::new(src).unwrap();
    let mut zout = zip::ZipWriter::new(std::fs::File::create(out).unwrap());
    let opts = zip::write::SimpleFileOptions::default();
    for k in 0..zin.len() {
        let mut entry = zin.by_index(k).unwrap();
        let name = entry.name().to_string();
        let mut data = Vec::new();
        entry.read_to_end(&mut data).unwrap();
        zout.start_file(name.as_str(), opts).unwrap();
        if name == "resources/start.toml" {
            zout.write_all(start.as_bytes()).unwrap();
        } else {
            zout.write_all(&data).unwrap();
        }
    }
    zout.finish().unwrap();
}

#[test]
fn fmu_backend_refuses_an_fmu_whose_start_toml_would_leak_into_the_runs() {
    // start.toml sets an optional setting (the mean wind) that the job's scenario leaves unset:
    // merged under the candidate it would survive, so the FMU would not run the candidate.
    let mut leaky = quadform_model::preset::default_scenario();
    leaky.disturbance.wind.w20 = Some(9.0);
    let dir = std::env::temp_dir().join(format!("quadform-leak-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("Leaky.fmu");
    with_start_toml(
        &quadform_fmu::formation_fmu::start_toml_of(&leaky, "a test"),
        &path,
    );
    let engine = Engine::open(&Backend::Fmu(path)).unwrap();
    let base = search_base(&Job::default_job()).unwrap();
    let e = engine.check(&base).unwrap_err().to_string();
    assert!(e.contains("w20 = 9"), "{e}");
    // The scenario that sets it too is run as it is.
    let mut windy = base.clone();
    windy.disturbance.wind.w20 = Some(9.0);
    engine.check(&windy).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
}
