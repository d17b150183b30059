//! ModelStructure tells the truth: the dependencies each FMU declares on its
//! Outputs and Derivatives equal the ones measured, entry by entry.
//!
//! Oracle: measurement through the FMI interface. A known (input or continuous state) is
//! perturbed and the unknowns are read again without stepping; an unknown depends on the
//! known exactly when its value changes (bit for bit: a value the model does not compute
//! from the known comes out identical). Derivatives are measured at 100 random airborne
//! states and inputs per plant model (hover hides terms: at zero rates the gyroscopic and
//! cross-coupling terms vanish), and the declared set must be the union of what both models
//! use. The declarations come from modelDescription.xml, read with roxmltree.

mod common;

use std::collections::{BTreeMap, BTreeSet};

use common::*;
use quadform_fmi_import::{Fmu, Instance, Interface, Status};

/// Declared dependencies per unknown, by name: (Outputs, Derivatives).
type Declared = BTreeMap<String, BTreeSet<String>>;

fn declared(fmu: &Fmu) -> (Declared, Declared) {
    let text = std::fs::read_to_string(fmu.dir().join("modelDescription.xml")).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let names: Vec<String> = fmu
        .description
        .variables
        .iter()
        .map(|v| v.name.clone())
        .collect();
    let name = |i: &str| names[i.parse::<usize>().unwrap() - 1].clone();
    let list = |tag: &str| -> Declared {
        let mut out = Declared::new();
        let node = doc.descendants().find(|n| n.has_tag_name(tag)).unwrap();
        for u in node.children().filter(|n| n.has_tag_name("Unknown")) {
            let deps = u
                .attribute("dependencies")
                .unwrap_or_else(|| panic!("{tag}: {:?} declares no dependencies", u));
            let kinds = u.attribute("dependenciesKind").unwrap();
            assert_eq!(
                deps.split_whitespace().count(),
                kinds.split_whitespace().count()
            );
            out.insert(
                name(u.attribute("index").unwrap()),
                deps.split_whitespace().map(name).collect(),
            );
        }
        out
    };
    let derivatives = if doc.descendants().any(|n| n.has_tag_name("Derivatives")) {
        list("Derivatives")
    } else {
        Declared::new()
    };
    (list("Outputs"), derivatives)
}

/// The derivatives at states `x` and inputs `u`.
fn derivatives(i: &mut Instance, input_vrs: &[u32], x: &[f64], u: &[f64]) -> Vec<f64> {
    assert_eq!(i.set_real(input_vrs, u), Status::Ok);
    assert_eq!(i.set_continuous_states(x), Status::Ok);
    let mut dx = vec![0.0; 12];
    assert_eq!(i.get_derivatives(&mut dx), Status::Ok);
    dx
}

#[test]
fn quadplant_derivatives_depend_on_what_it_declares_at_random_airborne_states() {
    let fmu = plant();
    let (_, declared_derivatives) = declared(&fmu);
    let input_vrs: Vec<u32> = INPUTS.iter().map(|n| fmu.vr(n).unwrap()).collect();
    let mut measured: Declared = STATES
        .iter()
        .map(|s| (format!("der({s})"), BTreeSet::new()))
        .collect();
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    for model in ["paper", "full"] {
        let mut i = me_plant(&fmu, model);
        for _ in 0..100 {
            let (x, u) = random_airborne_point(&mut rng);
            let base = derivatives(&mut i, &input_vrs, &x, &u);
            for (j, known) in STATES.iter().chain(INPUTS.iter()).enumerate() {
                let (mut xp, mut up) = (x.clone(), u.clone());
                let v = if j < 12 { &mut xp[j] } else { &mut up[j - 12] };
                *v += 1e-3 * v.abs().max(1.0);
                let d = derivatives(&mut i, &input_vrs, &xp, &up);
                for (k, s) in STATES.iter().enumerate() {
                    if d[k] != base[k] {
                        measured
                            .get_mut(&format!("der({s})"))
                            .unwrap()
                            .insert(known.to_string());
                    }
                }
            }
        }
    }
    assert_eq!(declared_derivatives.len(), 12);
    for (unknown, got) in &measured {
        let want = &declared_derivatives[unknown];
        assert_eq!(got, want, "{unknown}: measured (left) vs declared (right)");
    }
}

#[test]
fn quadplant_outputs_depend_on_no_input_and_each_state_output_on_its_own_state() {
    let fmu = plant();
    let (outputs, _) = declared(&fmu);
    let out_vrs: Vec<u32> = STATES.iter().map(|n| fmu.vr(n).unwrap()).collect();
    let input_vrs: Vec<u32> = INPUTS.iter().map(|n| fmu.vr(n).unwrap()).collect();
    // Co-Simulation, at a communication point: no input moves an output.
    let mut cs = fmu
        .instantiate("deps-cs", Interface::CoSimulation, false)
        .unwrap();
    assert_eq!(cs.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(cs.enter_initialization_mode(), Status::Ok);
    assert_eq!(cs.exit_initialization_mode(), Status::Ok);
    assert_eq!(
        cs.set_real(
            &input_vrs,
            &[700.0, 650.0, 690.0, 640.0, 1.0, -2.0, 0.5, 0.3, -0.2, 0.1, 0.01, -0.02, 0.03]
        ),
        Status::Ok
    );
    assert_eq!(cs.do_step(0.0, 0.25, true), Status::Ok);
    let mut base = vec![0.0; 12];
    assert_eq!(cs.get_real(&out_vrs, &mut base), Status::Ok);
    let mut measured: Declared = STATES
        .iter()
        .chain(["grounded"].iter())
        .map(|s| (s.to_string(), BTreeSet::new()))
        .collect();
    let grounded = fmu.vr("grounded").unwrap();
    let read_grounded = |i: &mut Instance| {
        let mut g = [false];
        assert_eq!(i.get_boolean(&[grounded], &mut g), Status::Ok);
        g[0]
    };
    let g0 = read_grounded(&mut cs);
    for (j, vr) in input_vrs.iter().enumerate() {
        let v = [
            600.0, 600.0, 600.0, 600.0, 3.0, 3.0, 3.0, 1.0, 1.0, 1.0, 0.1, 0.1, 0.1,
        ][j];
        assert_eq!(cs.set_real(&[*vr], &[v]), Status::Ok);
        let mut out = vec![0.0; 12];
        assert_eq!(cs.get_real(&out_vrs, &mut out), Status::Ok);
        for (k, s) in STATES.iter().enumerate() {
            if out[k] != base[k] {
                measured.get_mut(*s).unwrap().insert(INPUTS[j].to_string());
            }
        }
        if read_grounded(&mut cs) != g0 {
            measured
                .get_mut("grounded")
                .unwrap()
                .insert(INPUTS[j].to_string());
        }
    }
    // Model Exchange: setting the states moves exactly the output of each state.
    let mut me = me_plant(&fmu, "paper");
    let x0: Vec<f64> = (0..12).map(|k| 0.1 * k as f64 + 1.0).collect();
    assert_eq!(me.set_continuous_states(&x0), Status::Ok);
    assert_eq!(me.get_real(&out_vrs, &mut base), Status::Ok);
    let g0 = read_grounded(&mut me);
    for j in 0..12 {
        let mut x = x0.clone();
        x[j] += 0.5;
        assert_eq!(me.set_continuous_states(&x), Status::Ok);
        let mut out = vec![0.0; 12];
        assert_eq!(me.get_real(&out_vrs, &mut out), Status::Ok);
        for (k, s) in STATES.iter().enumerate() {
            if out[k] != base[k] {
                measured.get_mut(*s).unwrap().insert(STATES[j].to_string());
            }
        }
        if read_grounded(&mut me) != g0 {
            measured
                .get_mut("grounded")
                .unwrap()
                .insert(STATES[j].to_string());
        }
    }
    assert_eq!(outputs.len(), 13);
    for (unknown, got) in &measured {
        assert_eq!(got, &outputs[unknown], "{unknown}: measured vs declared");
    }
}

#[test]
fn quadformation_outputs_depend_on_no_input_at_a_communication_point() {
    let fmu = formation();
    let (outputs, _) = declared(&fmu);
    let out_vrs: Vec<u32> = fmu
        .description
        .variables
        .iter()
        .filter(|v| v.causality == quadform_fmi_import::Causality::Output)
        .map(|v| v.value_reference)
        .collect();
    assert_eq!(outputs.len(), out_vrs.len());
    assert!(outputs.values().all(BTreeSet::is_empty), "{outputs:?}");
    let inputs = [
        ("ref.x", 2.0),
        ("ref.y", -1.0),
        ("ref.z", 3.0),
        ("ref.yaw", 0.5),
        ("wind.x", 4.0),
        ("wind.y", -3.0),
        ("wind.z", 1.0),
    ];
    let mut i = fmu
        .instantiate("deps", Interface::CoSimulation, false)
        .unwrap();
    assert_eq!(
        i.set_string(&[fmu.vr("reference.kind").unwrap()], &["external"]),
        Status::Ok
    );
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    let read = |i: &mut Instance| {
        let mut out = vec![0.0; out_vrs.len()];
        assert_eq!(i.get_real(&out_vrs, &mut out), Status::Ok);
        out
    };
    // At t = 0 the first update waits for the inputs (design §10.2): the reference moves the
    // outputs there, which InitialUnknowns declare (tests/initial_dependencies.rs).
    let before = read(&mut i);
    assert_eq!(i.set_real(&[fmu.vr("ref.x").unwrap()], &[1.5]), Status::Ok);
    assert_ne!(read(&mut i), before, "ref.x takes part in the t = 0 update");
    // At later communication points (control instants among them) no input moves an output.
    for (now, h) in [(0.0, 0.25), (0.25, 0.25), (0.5, 0.005)] {
        let t = now + h;
        assert_eq!(i.do_step(now, h, true), Status::Ok);
        let base = read(&mut i);
        for (name, v) in inputs {
            assert_eq!(i.set_real(&[fmu.vr(name).unwrap()], &[v]), Status::Ok);
            assert_eq!(read(&mut i), base, "{name} moved an output at t = {t}");
        }
    }
}
