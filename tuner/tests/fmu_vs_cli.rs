//! QuadFormation.fmu (driven by the importer) against the `quadform simulate` CSV of the same
//! scenario: the FMU and the command line run one simulation.

#[path = "../../fmu/tests/common/mod.rs"]
mod fmu_common;

use fmu_common::*;
use quadform_fmi_import::driver::{simulate_cs, Experiment, StartValue};

/// Oracle: the command line's own run of the scenario (two front ends of one model). Returns
/// the CSV rows; `link` are extra real parameters, given as `--set` and as FMU start values.
fn compare(name: &str, link: &[(&str, f64)]) -> Vec<Vec<f64>> {
    let dir = std::env::temp_dir().join(format!("quadform-fmu-cli-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("sim.csv");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_quadform"))
        .args([
            "simulate",
            "--duration",
            "5",
            "--seed",
            "4",
            "--scenario",
            "noise",
            "--out",
        ])
        .arg(&csv)
        .args(
            link.iter()
                .flat_map(|(k, v)| ["--set".to_string(), format!("{k}={v}")]),
        )
        .status()
        .unwrap();
    assert!(status.success());
    let text = std::fs::read_to_string(&csv).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let fmu = formation();
    let mut e = Experiment::default_for(&fmu);
    e.stop = 5.0;
    e.start_values = vec![
        ("seed".into(), StartValue::Integer(4)),
        (
            "disturbance.kind".into(),
            StartValue::String("noise".into()),
        ),
        ("duration".into(), StartValue::Real(5.0)),
    ];
    e.start_values.extend(
        link.iter()
            .map(|(k, v)| (k.to_string(), StartValue::Real(*v))),
    );
    e.outputs = header[1..].iter().map(|s| s.to_string()).collect();
    let trace = simulate_cs(&fmu, &e).unwrap();
    assert_eq!(trace.time.len(), rows.len());
    for (k, r) in rows.iter().enumerate() {
        assert!((r[0] - trace.time[k]).abs() < 1e-12);
        assert_close(&trace.rows[k], &r[1..], 1e-12, &format!("{name}: row {k}"));
    }
    rows
}

#[test]
fn outputs_equal_the_quadform_simulate_csv() {
    let ideal = compare("ideal", &[]);
    // The link's keys are FMU parameters and reach the model as they do from --set.
    let link = compare(
        "link",
        &[
            ("formation.link.delay", 0.1),
            ("formation.link.period", 0.01),
            ("formation.link.loss", 0.2),
            ("formation.link.burst", 2.0),
        ],
    );
    assert_ne!(ideal, link, "the link changed the run");
}
