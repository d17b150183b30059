//! The start values of every FMU this library serves live in resources/start.toml (design
//! §10.1): an instance whose resources cannot be read is refused at fmi2Instantiate, with the
//! path in the message, instead of running the compiled defaults. FMI 2.0 defines
//! fmuResourceLocation as a URI of the resources directory and allows no NULL there.

mod common;

use std::path::Path;

use common::*;
use quadform_fmi_import::{file_uri, Fmu, Instance, Interface, Status};
use quadform_model::Scenario;

/// fmi2Instantiate with `uri` as fmuResourceLocation: the instance, or the logged refusal.
fn instantiate(fmu: &Fmu, uri: Option<&str>) -> Result<Instance, String> {
    let api = fmu.api(Interface::CoSimulation).unwrap();
    Instance::new(
        api,
        "res",
        Interface::CoSimulation,
        &fmu.description.guid,
        uri,
        false,
    )
    .map_err(|e| e.to_string())
}

/// A tuned QuadFormation: seed 42 and the pid controller, packaged as the tuner does.
fn tuned(dir: &Path) -> Fmu {
    let mut s: Scenario = quadform_model::preset::default_scenario();
    s.set("seed", "42").unwrap();
    s.set("controller", "pid").unwrap();
    let built = formation();
    let library = built.binary_path(Interface::CoSimulation).unwrap();
    let path = dir.join("Tuned.fmu");
    quadform_fmu::models::formation::package_scenario(&s, "a resources test", &library, &path)
        .unwrap();
    drop(built);
    Fmu::open(&path).unwrap()
}

#[test]
fn a_tuned_fmu_with_a_wrong_resource_location_is_refused_not_run_on_defaults() {
    let tmp = std::env::temp_dir().join(format!("quadform-resources-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    let fmu = tuned(&tmp);
    let seed = fmu.vr("seed").unwrap();
    // With its own resources it runs its tuned values.
    let mut i = instantiate(&fmu, Some(&fmu.resource_uri())).unwrap();
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    let mut out = [0];
    assert_eq!(i.get_integer(&[seed], &mut out), Status::Ok);
    assert_eq!(out[0], 42);
    // A location where nothing is: refused, the message names the path.
    let wrong = tmp.join("no-such-dir").join("resources");
    let e = match instantiate(&fmu, Some(&file_uri(&wrong))) {
        Err(e) => e,
        Ok(mut i) => {
            assert_eq!(i.enter_initialization_mode(), Status::Ok);
            assert_eq!(i.get_integer(&[seed], &mut out), Status::Ok);
            panic!(
                "instantiated without its start values: runs seed = {}",
                out[0]
            );
        }
    };
    assert!(
        e.contains(&wrong.join("start.toml").display().to_string()),
        "{e}"
    );
    // A directory without start.toml (the FMU's parent, say): refused as well.
    let e = instantiate(&fmu, Some(&file_uri(fmu.dir())))
        .err()
        .expect("instantiated");
    assert!(e.contains("start.toml"), "{e}");
    // An unreadable start.toml (a directory of that name).
    let odd = tmp.join("odd");
    std::fs::create_dir_all(odd.join("start.toml")).unwrap();
    let e = instantiate(&fmu, Some(&file_uri(&odd)))
        .err()
        .expect("instantiated");
    assert!(e.contains("cannot read"), "{e}");
    std::fs::remove_dir_all(&tmp).unwrap();
}

#[test]
fn no_resource_location_or_one_that_is_not_a_local_file_is_refused() {
    for fmu in [plant(), formation()] {
        let e = instantiate(&fmu, None)
            .err()
            .expect("instantiated without resources");
        assert!(
            e.contains("fmuResourceLocation is NULL") && e.contains("resources/start.toml"),
            "{e}"
        );
        for uri in [
            "http://example.invalid/resources",
            "file://otherhost/r",
            "relative/dir",
        ] {
            let e = instantiate(&fmu, Some(uri)).err().expect("instantiated");
            assert!(e.contains(uri), "{e}");
        }
        // The archive's own resources: fine, with or without a trailing slash.
        assert!(instantiate(&fmu, Some(&fmu.resource_uri())).is_ok());
        assert!(instantiate(&fmu, Some(&format!("{}/", fmu.resource_uri()))).is_ok());
    }
}

#[test]
fn both_fmus_of_build_fmu_hold_their_start_values_in_resources() {
    for fmu in [plant(), formation()] {
        let start = fmu.dir().join("resources/start.toml");
        let text = std::fs::read_to_string(&start).unwrap();
        assert!(text.contains("start values"), "{}", start.display());
    }
}
