//! The C host of tests/c/host.c, compiled against fmi-headers/ with the system C compiler
//! (`cc`), loads QuadFormation with dlopen and runs it for 1 s; its numbers must equal the
//! Simulation's.

mod common;

use std::process::Command;

use common::*;
use quadform_model::Simulation;

#[test]
fn c_host_runs_quadformation_for_one_second() {
    let root = workspace_root();
    let fmu = formation();
    let exe = fmu.dir().join("c-host");
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let out = Command::new(&cc)
        .args(["-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror"])
        .arg(format!("-I{}", root.join("fmi-headers").display()))
        .arg(root.join("tests/c/host.c"))
        .arg("-o")
        .arg(&exe)
        .arg("-ldl")
        .output()
        .unwrap_or_else(|e| {
            panic!("{cc} not found ({e}): install a C compiler (apt-get install gcc)")
        });
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let run = Command::new(&exe).arg(fmu.dir()).output().unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "host failed: {stdout}{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let value = |name: &str| -> f64 {
        stdout
            .lines()
            .find_map(|l| l.strip_prefix(&format!("{name} ")))
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("no {name} in {stdout}"))
    };
    let mut sim = Simulation::new(&quadform_model::preset::default_scenario()).unwrap();
    for n in 1..=100 {
        sim.step_to(n as f64 * 0.01).unwrap();
    }
    for name in ["uav1.z", "mse.z"] {
        let expect = sim.signal(sim.signal_id(name).unwrap());
        assert!(
            (value(name) - expect).abs() <= 1e-12 * expect.abs().max(1.0),
            "{name}: {} vs {expect}",
            value(name)
        );
    }
}
