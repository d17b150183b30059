//! QuadFormation.fmu (driven by the importer) against the `quadform simulate` CSV of the same
//! scenario: the FMU and the command line run one simulation.

#[path = "../../fmu/tests/common/mod.rs"]
mod fmu_common;

use fmu_common::*;
use quadform_fmi_import::driver::{simulate_cs, Experiment, StartValue};

#[test]
fn outputs_equal_the_quadform_simulate_csv() {
    let dir = std::env::temp_dir().join(format!("quadform-fmu-cli-{}", std::process::id()));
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
    e.outputs = header[1..].iter().map(|s| s.to_string()).collect();
    let trace = simulate_cs(&fmu, &e).unwrap();
    assert_eq!(trace.time.len(), rows.len());
    for (k, r) in rows.iter().enumerate() {
        assert!((r[0] - trace.time[k]).abs() < 1e-12);
        assert_close(&trace.rows[k], &r[1..], 1e-12, &format!("row {k}"));
    }
}
