//! The packaged .fmu files: contents, dependencies, GUID agreement, start.toml and the
//! reference results in extra/.

mod common;

use std::process::Command;

use common::*;
use quadform_fmi_import::driver::{simulate_cs, Experiment};
use quadform_fmi_import::{Fmu, Interface, Status};

fn entries(path: &std::path::Path) -> Vec<String> {
    let f = std::fs::File::open(path).unwrap();
    let z = zip::ZipArchive::new(f).unwrap();
    z.file_names().map(str::to_string).collect()
}

#[test]
fn archives_hold_what_spec_10_lists() {
    for (path, id) in [
        (plant_path(), "QuadPlant"),
        (formation_path(), "QuadFormation"),
    ] {
        let e = entries(&path);
        for want in [
            "modelDescription.xml".to_string(),
            format!("binaries/linux64/{id}.so"),
            "resources/start.toml".into(),
            "documentation/index.html".into(),
            format!("extra/{id}_reference.csv"),
        ] {
            assert!(e.contains(&want), "{id}: {want} missing from {e:?}");
        }
        let fmu = Fmu::open(&path).unwrap();
        let d = &fmu.description;
        assert_eq!(d.fmi_version, "2.0");
        assert_eq!(d.cs_identifier.as_deref(), Some(id));
        assert_eq!(d.me_identifier.is_some(), id == "QuadPlant");
        assert!(d.can_get_and_set_state && d.can_serialize_state);
        assert_eq!(d.log_categories.len(), 11);
        let doc = std::fs::read_to_string(fmu.dir().join("documentation/index.html")).unwrap();
        assert!(doc.contains(&d.guid));
    }
}

#[test]
fn the_shared_library_needs_only_glibc_and_libgcc() {
    let fmu = plant();
    let so = fmu.binary_path(Interface::CoSimulation).unwrap();
    let out = Command::new("readelf")
        .arg("-d")
        .arg(&so)
        .output()
        .expect("readelf (binutils) is installed");
    let text = String::from_utf8_lossy(&out.stdout);
    let needed: Vec<&str> = text
        .lines()
        .filter(|l| l.contains("(NEEDED)"))
        .filter_map(|l| l.split('[').nth(1)?.split(']').next())
        .collect();
    assert!(!needed.is_empty(), "{text}");
    for lib in &needed {
        let ok = ["libc.so", "libm.so", "libgcc_s.so", "ld-linux"]
            .iter()
            .any(|p| lib.starts_with(p));
        assert!(ok, "unexpected dependency {lib}");
    }
    // Both FMUs carry the same library.
    let f = formation();
    let a = std::fs::read(&so).unwrap();
    let b = std::fs::read(f.binary_path(Interface::CoSimulation).unwrap()).unwrap();
    assert_eq!(a, b);
}

#[test]
fn xml_guid_is_the_one_the_binary_accepts_and_start_values_move_with_start_toml() {
    let fmu = formation();
    let seed = fmu.vr("seed").unwrap();
    // Edit resources/start.toml: new start values, same GUID.
    let start = fmu.dir().join("resources/start.toml");
    let text = std::fs::read_to_string(&start).unwrap();
    assert!(text.contains("seed = 1"));
    std::fs::write(&start, text.replace("seed = 1", "seed = 42")).unwrap();
    let mut i = fmu
        .instantiate("edited", Interface::CoSimulation, false)
        .unwrap();
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    let mut out = [0];
    assert_eq!(i.get_integer(&[seed], &mut out), Status::Ok);
    assert_eq!(out[0], 42);
    // No start.toml: refused, naming the file (the compiled defaults would be other values
    // than the ones the FMU declares).
    std::fs::remove_file(&start).unwrap();
    let e = fmu
        .instantiate("defaults", Interface::CoSimulation, false)
        .err()
        .expect("instantiated without start.toml");
    assert!(e.to_string().contains(&start.display().to_string()), "{e}");
    // A broken start.toml is reported at instantiation.
    std::fs::write(&start, "seed = \"many\"").unwrap();
    let e = fmu
        .instantiate("broken", Interface::CoSimulation, false)
        .err()
        .unwrap();
    assert!(e.to_string().contains("start.toml"), "{e}");
}

fn reference(fmu: &Fmu, id: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let text =
        std::fs::read_to_string(fmu.dir().join(format!("extra/{id}_reference.csv"))).unwrap();
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

#[test]
fn extra_reference_results_equal_a_run_of_the_fmu() {
    for (fmu, id) in [(plant(), "QuadPlant"), (formation(), "QuadFormation")] {
        let (header, rows) = reference(&fmu, id);
        let mut e = Experiment::default_for(&fmu);
        e.outputs = header[1..].to_vec();
        let trace = simulate_cs(&fmu, &e).unwrap();
        assert_eq!(rows.len(), trace.time.len(), "{id}");
        for (k, r) in rows.iter().enumerate() {
            assert_eq!(r[0], trace.time[k]);
            assert_close(&trace.rows[k], &r[1..], 1e-12, &format!("{id} row {k}"));
        }
    }
}
