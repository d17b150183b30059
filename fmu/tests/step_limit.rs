//! One fmi2DoStep covers at most `fmu.max_step` seconds of simulated time (design §10.1):
//! 3600 s unless the importer raises it; a longer step is refused at once, naming the limit
//! and the parameter, so no call can run for hours (fmi2DoStep(0, 1e6) took 35 minutes).

mod common;

use std::time::{Duration, Instant};

use common::*;
use quadform_fmi_import::{Fmu, Instance, Interface, Status};

fn last_message(i: &Instance) -> String {
    i.logs()
        .last()
        .map(|l| l.message.clone())
        .unwrap_or_default()
}

fn running(fmu: &Fmu, name: &str, set: &[(&str, f64)]) -> Instance {
    let mut i = fmu
        .instantiate(name, Interface::CoSimulation, false)
        .unwrap();
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    for (n, v) in set {
        let vr = fmu.vr(n).unwrap();
        assert_eq!(i.set_real(&[vr], &[*v]), Status::Ok, "{n}");
    }
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    i
}

#[test]
fn a_step_past_the_limit_is_refused_at_once_in_both_fmus() {
    for fmu in [plant(), formation()] {
        let name = fmu.description.model_name.clone();
        for h in [3600.5, 1e6, 1e12] {
            let mut i = running(&fmu, "long", &[]);
            let t0 = Instant::now();
            let st = i.do_step(0.0, h, false);
            let took = t0.elapsed();
            assert_eq!(st, Status::Error, "{name}: fmi2DoStep(0, {h})");
            assert!(
                took < Duration::from_secs(1),
                "{name}: refusing took {took:?}"
            );
            let m = last_message(&i);
            assert!(
                m.contains("fmu.max_step") && m.contains("3600"),
                "{name}: {m}"
            );
        }
        // Up to the limit the step is taken (a short one here: the limit lowered).
        let mut i = running(&fmu, "short", &[("fmu.max_step", 0.05)]);
        assert_eq!(i.do_step(0.0, 0.05, false), Status::Ok, "{name}");
        assert_eq!(i.do_step(0.05, 0.0500001, false), Status::Error, "{name}");
        assert!(last_message(&i).contains("0.05"), "{}", last_message(&i));
    }
}

#[test]
fn the_limit_is_a_tunable_parameter_that_raises_it() {
    let fmu = plant();
    let v = fmu.variable("fmu.max_step").unwrap();
    assert_eq!(v.variability, "tunable");
    assert_eq!(v.unit.as_deref(), Some("s"));
    assert_eq!(start_real(&fmu, "fmu.max_step"), 3600.0);
    assert!(v.description.contains("fmi2DoStep"), "{}", v.description);
    let f = formation();
    assert_eq!(start_real(&f, "fmu.max_step"), 3600.0);
    // Raised before initialisation: a 4000 s step is one call (a coarse plant step keeps it
    // quick).
    let mut i = running(&fmu, "raised", &[("fmu.max_step", 5000.0), ("sim.dt", 0.5)]);
    assert_eq!(
        i.do_step(0.0, 4000.0, false),
        Status::Ok,
        "{}",
        last_message(&i)
    );
    // Tuned while running: lowered, then refused past it.
    let limit = fmu.vr("fmu.max_step").unwrap();
    assert_eq!(i.set_real(&[limit], &[1.0]), Status::Ok);
    assert_eq!(i.do_step(4000.0, 1.0, false), Status::Ok);
    assert_eq!(i.do_step(4001.0, 1.5, false), Status::Error);
    // The formation takes it while running too (it has no other tunable parameter).
    let mut j = running(&f, "tuned", &[]);
    let limit = f.vr("fmu.max_step").unwrap();
    assert_eq!(
        j.set_real(&[limit], &[0.02]),
        Status::Ok,
        "{}",
        last_message(&j)
    );
    assert_eq!(j.do_step(0.0, 0.03, false), Status::Error);
    // A limit must be a positive finite number of seconds.
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let mut k = fmu
            .instantiate("bad", Interface::CoSimulation, false)
            .unwrap();
        assert_eq!(
            k.set_real(&[limit_of(&fmu)], &[bad]),
            Status::Error,
            "{bad}"
        );
        assert!(
            last_message(&k).contains("fmu.max_step"),
            "{}",
            last_message(&k)
        );
    }
}

/// The work of a step is its length over the plant's internal step: that step has a floor
/// (1e-5 s, as the formation's sim.dt), so the limit bounds the work as well.
#[test]
fn the_plant_refuses_an_internal_step_too_small_to_bound_the_work() {
    let fmu = plant();
    for (dt, ok) in [
        (1e-9, false),
        (0.0, false),
        (9.9e-6, false),
        (1e-5, true),
        (1.0, true),
    ] {
        let mut i = fmu
            .instantiate("dt", Interface::CoSimulation, false)
            .unwrap();
        let vr = fmu.vr("sim.dt").unwrap();
        assert_eq!(i.set_real(&[vr], &[dt]), Status::Ok);
        assert_eq!(i.enter_initialization_mode(), Status::Ok);
        let st = i.exit_initialization_mode();
        assert_eq!(
            st == Status::Ok,
            ok,
            "sim.dt = {dt}: {st:?} {}",
            last_message(&i)
        );
        if !ok {
            assert!(last_message(&i).contains("sim.dt"), "{}", last_message(&i));
        }
    }
}

fn limit_of(fmu: &Fmu) -> u32 {
    fmu.vr("fmu.max_step").unwrap()
}
