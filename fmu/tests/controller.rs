//! QuadController.fmu through the importer: its declared dependencies against measured ones,
//! the documented timing (the step from a control instant makes its update from the inputs
//! set there, a zero-order hold until the step from the next, steps that do not divide
//! ctrl.period refused), bad arguments, FMU states.
//!
//! Oracles: measurement through the FMI interface, over random airborne states and the three
//! roles (leader on an external reference, follower of the leader's measurement, follower of
//! the reference) under both controllers. Perturb one input at a control instant and read
//! every output without stepping: no bit may change, as modelDescription.xml's Outputs and
//! InitialUnknowns (read with roxmltree) declare no dependency. Perturb it, step from the
//! instant and read: an output depends on the input through the update exactly when a bit
//! changes, and the union must equal what each output's description says the update
//! computes it from. The timing tests check the documented semantics bit for bit; the error
//! tests check the log names the field, the value and the allowed range.

mod common;

use std::collections::{BTreeMap, BTreeSet};

use common::*;
use quadform_fmi_import::{Causality, Fmu, Instance, Interface, Status};

type Deps = BTreeMap<String, BTreeSet<String>>;

const LEADER: [&str; 4] = ["leader.x", "leader.y", "leader.z", "leader.yaw"];
const REFERENCE: [&str; 4] = ["ref.x", "ref.y", "ref.z", "ref.yaw"];

/// The Outputs or InitialUnknowns of modelDescription.xml with their declared dependencies,
/// by name.
fn declared(fmu: &Fmu, section: &str) -> Deps {
    let text = std::fs::read_to_string(fmu.dir().join("modelDescription.xml")).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let vars = &fmu.description.variables;
    let name = |i: &str| vars[i.parse::<usize>().unwrap() - 1].name.clone();
    let node = doc.descendants().find(|n| n.has_tag_name(section)).unwrap();
    node.children()
        .filter(|n| n.has_tag_name("Unknown"))
        .map(|u| {
            let deps = u
                .attribute("dependencies")
                .unwrap_or_else(|| panic!("{u:?}"));
            (
                name(u.attribute("index").unwrap()),
                deps.split_whitespace().map(name).collect(),
            )
        })
        .collect()
}

/// An initialised CS instance with string, real and integer parameters set.
fn instance(fmu: &Fmu, strings: &[(&str, &str)], vehicle: i32) -> Instance {
    instance_with(fmu, strings, &[], vehicle)
}

fn instance_with(
    fmu: &Fmu,
    strings: &[(&str, &str)],
    reals: &[(String, f64)],
    vehicle: i32,
) -> Instance {
    let mut i = fmu
        .instantiate("controller", Interface::CoSimulation, false)
        .unwrap();
    for (name, v) in reals {
        assert_eq!(
            i.set_real(&[fmu.vr(name).unwrap()], &[*v]),
            Status::Ok,
            "{name}"
        );
    }
    for (name, v) in strings {
        assert_eq!(
            i.set_string(&[fmu.vr(name).unwrap()], &[v]),
            Status::Ok,
            "{name}"
        );
    }
    assert_eq!(
        i.set_integer(&[fmu.vr("vehicle").unwrap()], &[vehicle]),
        Status::Ok
    );
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    i
}

fn outputs(fmu: &Fmu) -> (Vec<String>, Vec<u32>) {
    fmu.description
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .map(|v| (v.name.clone(), v.value_reference))
        .unzip()
}

fn read(i: &mut Instance, vrs: &[u32]) -> Vec<f64> {
    let mut out = vec![0.0; vrs.len()];
    assert_eq!(i.get_real(vrs, &mut out), Status::Ok);
    out
}

#[test]
fn no_output_depends_on_an_input_at_an_instant_and_the_update_uses_what_it_states() {
    let fmu = controller();
    let (names, out_vrs) = outputs(&fmu);
    for section in ["Outputs", "InitialUnknowns"] {
        let d = declared(&fmu, section);
        assert_eq!(d.len(), names.len(), "{section}");
        assert!(d.values().all(BTreeSet::is_empty), "{section}: {d:?}");
    }
    let want: Deps = fmu
        .description
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .map(|v| {
            let (_, list) = v
                .description
                .split_once("the update computes it from: ")
                .unwrap_or_else(|| panic!("{}", v.description));
            (
                v.name.clone(),
                list.split(", ").map(str::to_string).collect(),
            )
        })
        .collect();
    let reals: Vec<&str> = STATES
        .iter()
        .chain(&LEADER)
        .chain(&REFERENCE)
        .copied()
        .collect();
    let real_vrs: Vec<u32> = reals.iter().map(|n| fmu.vr(n).unwrap()).collect();
    let grounded = fmu.vr("grounded").unwrap();
    let mut got: Deps = names.iter().map(|n| (n.clone(), BTreeSet::new())).collect();
    let mut rng = Rng(0x51A7_E0F5);
    let period = start_real(&fmu, "ctrl.period");
    // The tuned preset pins some scheduled gains (kd_min = kd_max): widen every pinned range
    // upwards so that each gain can move and its dependencies show.
    let mut widen = Vec::new();
    for ch in ["x", "y", "z", "roll", "pitch", "yaw"] {
        for g in ["kp", "kd"] {
            let (lo, hi) = (format!("fuzzy.{ch}.{g}_min"), format!("fuzzy.{ch}.{g}_max"));
            let min = start_real(&fmu, &lo);
            if start_real(&fmu, &hi) <= min {
                widen.push((hi, 1.5 * min));
            }
        }
    }
    let roles: [(&[(&str, &str)], i32); 3] = [
        (&[("reference.kind", "external")], 1),
        (&[("formation.follow", "measured")], 2),
        (
            &[
                ("reference.kind", "external"),
                ("formation.follow", "reference"),
            ],
            3,
        ),
    ];
    for controller in ["fuzzy", "pid"] {
        for (strings, vehicle) in roles {
            let mut strings = strings.to_vec();
            strings.push(("controller", controller));
            let mut i = instance_with(&fmu, &strings, &widen, vehicle);
            assert_eq!(
                read(&mut i, &out_vrs),
                vec![0.0; out_vrs.len()],
                "before any step"
            );
            for point in 0..40 {
                let t = f64::from(point) * period;
                // A moderate airborne state near the setpoint: no clamp hides a term.
                let mut u: Vec<f64> = reals
                    .iter()
                    .map(|n| match *n {
                        "x" | "y" | "leader.x" | "leader.y" | "ref.x" | "ref.y" => {
                            rng.uniform(-0.3, 0.3)
                        }
                        "z" | "leader.z" | "ref.z" => rng.uniform(0.8, 1.2),
                        "roll" | "pitch" => rng.uniform(-0.05, 0.05),
                        _ => rng.uniform(-0.3, 0.3),
                    })
                    .collect();
                assert_eq!(i.set_real(&real_vrs, &u), Status::Ok);
                assert_eq!(i.set_boolean(&[grounded], &[false]), Status::Ok);
                let held = read(&mut i, &out_vrs);
                let (s, before) = i.get_state();
                assert_eq!(s, Status::Ok);
                let before = before.unwrap();
                assert_eq!(i.do_step(t, period, true), Status::Ok);
                let base = read(&mut i, &out_vrs);
                for k in 0..=reals.len() {
                    assert_eq!(i.set_state(&before), Status::Ok);
                    if k < reals.len() {
                        let old = u[k];
                        u[k] += 1e-3;
                        assert_eq!(i.set_real(&real_vrs, &u), Status::Ok);
                        u[k] = old;
                    } else {
                        assert_eq!(i.set_boolean(&[grounded], &[true]), Status::Ok);
                    }
                    assert_eq!(
                        read(&mut i, &out_vrs),
                        held,
                        "no output moves before the step"
                    );
                    assert_eq!(i.do_step(t, period, true), Status::Ok);
                    let out = read(&mut i, &out_vrs);
                    let known = if k < reals.len() {
                        reals[k]
                    } else {
                        "grounded"
                    };
                    for (o, name) in names.iter().enumerate() {
                        if out[o].to_bits() != base[o].to_bits() {
                            got.get_mut(name).unwrap().insert(known.to_string());
                        }
                    }
                }
                // On from the unperturbed update (a non-trivial memory for the next point).
                assert_eq!(i.set_state(&before), Status::Ok);
                assert_eq!(i.set_real(&real_vrs, &u), Status::Ok);
                assert_eq!(i.set_boolean(&[grounded], &[false]), Status::Ok);
                assert_eq!(i.do_step(t, period, true), Status::Ok);
                let again = read(&mut i, &out_vrs);
                assert!(
                    again
                        .iter()
                        .zip(&base)
                        .all(|(a, b)| a.to_bits() == b.to_bits()),
                    "{controller} vehicle {vehicle}: the update redone from the same state differs"
                );
                assert_eq!(i.free_state(before), Status::Ok);
            }
        }
    }
    assert_eq!(got.len(), want.len());
    for (name, g) in &got {
        assert_eq!(g, &want[name], "{name}: measured (left) vs stated (right)");
    }
    // The velocity inputs exist for auto-connection only.
    assert!(got
        .values()
        .all(|d| !d.contains("vx") && !d.contains("yaw_rate")));
}

#[test]
fn the_step_from_an_instant_makes_its_update_and_the_outputs_hold_it_until_the_next() {
    let fmu = controller();
    let (_, out_vrs) = outputs(&fmu);
    let x = fmu.vr("x").unwrap();
    let z = fmu.vr("z").unwrap();
    let period = start_real(&fmu, "ctrl.period");
    let mut i = instance(&fmu, &[("disturbance.kind", "noise")], 1);
    assert_eq!(i.set_real(&[z], &[0.5]), Status::Ok);
    let zero = vec![0.0; out_vrs.len()];
    assert_eq!(
        read(&mut i, &out_vrs),
        zero,
        "no update before the first step"
    );
    // Steps of ctrl.period/4: the first three end between instants.
    let h = period / 4.0;
    assert_eq!(i.do_step(0.0, h, true), Status::Ok);
    let at_0 = read(&mut i, &out_vrs);
    assert_ne!(at_0, zero, "the step from t = 0 made the update at 0");
    assert_eq!(i.set_real(&[x], &[0.4]), Status::Ok);
    assert_eq!(
        read(&mut i, &out_vrs),
        at_0,
        "an input between instants waits"
    );
    for k in 1..4 {
        assert_eq!(i.do_step(k as f64 * h, h, true), Status::Ok);
    }
    assert_eq!(
        read(&mut i, &out_vrs),
        at_0,
        "at the instant t = ctrl.period the update there is not made before its step"
    );
    let (s, state) = i.get_state();
    assert_eq!(s, Status::Ok);
    let state = state.unwrap();
    assert_eq!(i.do_step(period, h, true), Status::Ok);
    let at_1 = read(&mut i, &out_vrs);
    assert_ne!(
        at_1, at_0,
        "the step from t = ctrl.period takes the new input"
    );
    assert_eq!(i.set_state(&state), Status::Ok);
    assert_eq!(i.set_real(&[x], &[0.0]), Status::Ok);
    assert_eq!(i.do_step(period, h, true), Status::Ok);
    assert_ne!(
        read(&mut i, &out_vrs),
        at_1,
        "an input set at an instant takes part in its update"
    );
    assert_eq!(i.set_state(&state), Status::Ok);
    assert_eq!(i.do_step(period, h, true), Status::Ok);
    assert_eq!(read(&mut i, &out_vrs), at_1, "redone with the same noise");
}

#[test]
fn steps_that_do_not_divide_the_control_period_or_pass_an_instant_are_refused() {
    let fmu = controller();
    let p = start_real(&fmu, "ctrl.period");
    let divide = format!("must divide ctrl.period = {p} s");
    let pass = format!("passes the control instant t = {p} s");
    for (steps, message) in [
        (vec![0.3 * p], &divide),
        (vec![2.0 * p], &divide),
        (vec![p / 2.0, p / 4.0, p / 2.0], &pass),
    ] {
        let mut i = instance(&fmu, &[], 1);
        let mut t = 0.0;
        let last = steps.len() - 1;
        for (k, h) in steps.iter().enumerate() {
            let s = i.do_step(t, *h, true);
            if k < last {
                assert_eq!(s, Status::Ok);
                t += h;
            } else {
                assert_eq!(s, Status::Error, "h = {h} after t = {t}");
            }
        }
        let logs = i.logs();
        assert!(
            logs.iter().any(|l| l.message.contains(message.as_str())),
            "{message}: {:?}",
            logs.iter().map(|l| &l.message).collect::<Vec<_>>()
        );
    }
}

#[test]
fn bad_parameters_are_refused_with_the_field_value_and_range() {
    let fmu = controller();
    for (vehicle, strings, message) in [
        (0, vec![], "vehicle = 0: must be in [1, 3]"),
        (4, vec![], "vehicle = 4: must be in [1, 3]"),
        (
            2,
            vec![("config", "[formation.link]\ndelay = 0.003")],
            "formation.link.delay = 0.003: must be a multiple of ctrl.period = 0.002 s",
        ),
        (1, vec![("controller", "lqr")], "controller"),
    ] {
        let mut i = fmu
            .instantiate("bad", Interface::CoSimulation, true)
            .unwrap();
        for (name, v) in &strings {
            assert_eq!(i.set_string(&[fmu.vr(name).unwrap()], &[v]), Status::Ok);
        }
        assert_eq!(
            i.set_integer(&[fmu.vr("vehicle").unwrap()], &[vehicle]),
            Status::Ok
        );
        assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
        assert_eq!(i.enter_initialization_mode(), Status::Ok);
        assert_eq!(i.exit_initialization_mode(), Status::Error, "{message}");
        let logs = i.logs();
        assert!(
            logs.iter().any(|l| l.message.contains(message)),
            "{message}: {:?}",
            logs.iter().map(|l| &l.message).collect::<Vec<_>>()
        );
    }
}

#[test]
fn an_fmu_state_taken_at_an_instant_restores_its_update_and_noise() {
    let fmu = controller();
    let (_, out_vrs) = outputs(&fmu);
    let z = fmu.vr("z").unwrap();
    let p = start_real(&fmu, "ctrl.period");
    let mut i = instance(&fmu, &[("disturbance.kind", "noise")], 2);
    assert_eq!(i.set_real(&[z], &[0.3]), Status::Ok);
    assert_eq!(i.do_step(0.0, p, true), Status::Ok);
    let (s, state) = i.get_state();
    assert_eq!(s, Status::Ok);
    let state = state.unwrap();
    let (s, bytes) = i.serialize_state(&state);
    assert_eq!(s, Status::Ok);
    let run = |i: &mut Instance| {
        let mut rows = Vec::new();
        for k in 1..20 {
            rows.push(read(i, &out_vrs));
            assert_eq!(i.do_step(k as f64 * p, p, true), Status::Ok);
        }
        rows
    };
    let first = run(&mut i);
    assert_eq!(i.set_state(&state), Status::Ok);
    assert_eq!(run(&mut i), first, "restored from the state");
    let (s, back) = i.deserialize_state(&bytes);
    assert_eq!(s, Status::Ok);
    assert_eq!(i.set_state(&back.unwrap()), Status::Ok);
    assert_eq!(run(&mut i), first, "restored from the serialised state");
    // The noise moved the measurement between instants (the streams advance).
    assert_ne!(first[0], first[1]);
}
