//! The `fmu:` backend (design §11): through QuadFormation.fmu a candidate costs exactly what it
//! costs natively, and an FMU that cannot run the job's scenario as it is is refused.

#[path = "../../../fmu/tests/common/mod.rs"]
mod fmu_common;

use fmu_common::*;
use quadform_model::metrics::Axes;
use quadform_model::{Named, Scenario};
use quadform_tune::job::{Backend, Job};
use quadform_tune::objective::{Engine, SimObjective};
use quadform_tune::{search_base, TuneError};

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
fn fmu_backend_refuses_what_it_cannot_run() {
    let err = |p: std::path::PathBuf| match Engine::open(&Backend::Fmu(p)) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("opened"),
    };
    assert!(err(plant_path()).contains("not a QuadFormation FMU"));
    assert!(err("no/such.fmu".into()).contains("backend = \"fmu:no/such.fmu\""));
    assert!(matches!(
        Engine::open(&Backend::Fmu("no/such.fmu".into())),
        Err(TuneError::Backend { .. })
    ));
    // A formation of another size is a usage error before any run.
    let fmu = Engine::open(&Backend::Fmu(formation_path())).unwrap();
    let mut five = quadform_model::preset::default_scenario();
    five.formation.shape = quadform_model::formation::Shape::Line;
    five.formation.vehicles = 5;
    let e = fmu.check(&five).unwrap_err();
    assert!(e.to_string().contains("built for 3 vehicles"), "{e}");
    assert!(
        matches!(
            e,
            TuneError::VehicleCount {
                fmu: 3,
                scenario: 5,
                ..
            }
        ),
        "{e}"
    );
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
        &quadform_fmu::models::formation::start_toml_of(&leaky, "a test"),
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
