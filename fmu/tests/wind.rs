//! QuadWind.fmu through the importer: the mean wind against its closed form, the declared
//! dependencies against measured ones, steps other than sim.dt refused.
//!
//! Oracles: the power-law profile W(h) = W20·(max(h, 10 ft)/20 ft)^(1/7) blowing from
//! `direction_from` (re-derived here from the profile's definition, design §7) for the mean
//! wind; measurement through the FMI interface for the dependencies, at random altitudes above
//! the 10 ft floor (below it nothing depends on altitude): perturb one altitude at a
//! communication point (or in Initialization Mode) and read every output without stepping —
//! no bit may change, as the Outputs and InitialUnknowns (read with roxmltree) declare no
//! dependency; and perturb it, step and read — the outputs that change must be those the
//! variable's description says the step computes them from.

mod common;

use std::collections::{BTreeMap, BTreeSet};

use common::*;
use quadform_fmi_import::{Causality, Fmu, Instance, Interface, Status};

fn wind() -> Fmu {
    Fmu::open(&fmu_dir().join("QuadWind.fmu")).expect("QuadWind.fmu opens")
}

fn instance(fmu: &Fmu, strings: &[(&str, &str)], bools: &[(&str, bool)]) -> Instance {
    let mut i = fmu
        .instantiate("wind", Interface::CoSimulation, false)
        .unwrap();
    for (name, v) in strings {
        assert_eq!(i.set_string(&[fmu.vr(name).unwrap()], &[v]), Status::Ok);
    }
    for (name, v) in bools {
        assert_eq!(i.set_boolean(&[fmu.vr(name).unwrap()], &[*v]), Status::Ok);
    }
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    i
}

fn read(i: &mut Instance, vrs: &[u32]) -> Vec<f64> {
    let mut out = vec![0.0; vrs.len()];
    assert_eq!(i.get_real(vrs, &mut out), Status::Ok);
    out
}

#[test]
fn the_mean_wind_follows_the_power_law_profile_at_each_vehicle() {
    let fmu = wind();
    let mut i = instance(
        &fmu,
        &[("disturbance.kind", "wind")],
        &[
            ("disturbance.wind.turbulence", false),
            ("disturbance.wind.gust.enabled", false),
        ],
    );
    let w20 = 4.0;
    let from = start_real(&fmu, "disturbance.wind.direction_from");
    let foot = 0.3048;
    let (zs, out) = ([0.5, 6.0, 40.0], [1, 2, 3]);
    for (k, z) in zs.iter().enumerate() {
        let vr = fmu.vr(&format!("uav{}.z", k + 1)).unwrap();
        assert_eq!(i.set_real(&[vr], &[*z]), Status::Ok);
    }
    let h = start_real(&fmu, "sim.dt");
    let all: Vec<u32> = (0..9)
        .map(|k| {
            fmu.vr(&format!("uav{}.wind.{}", k / 3 + 1, ["x", "y", "z"][k % 3]))
                .unwrap()
        })
        .collect();
    assert_eq!(
        read(&mut i, &all),
        vec![0.0; 9],
        "no wind before the first step"
    );
    for step in 0..3 {
        // The step from t_k makes the wind over [t_k, t_k+1].
        assert_eq!(i.do_step(step as f64 * h, h, true), Status::Ok);
        for (z, v) in zs.iter().zip(out) {
            let vrs: Vec<u32> = ["x", "y", "z"]
                .iter()
                .map(|a| fmu.vr(&format!("uav{v}.wind.{a}")).unwrap())
                .collect();
            let got = read(&mut i, &vrs);
            let speed = w20 * (z.max(10.0 * foot) / (20.0 * foot)).powf(1.0 / 7.0);
            let want = [-speed * from.cos(), -speed * from.sin(), 0.0];
            assert_close(
                &got,
                &want,
                1e-12,
                &format!("uav{v} at z = {z}, step {step}"),
            );
        }
    }
}

/// The Outputs' or InitialUnknowns' declared dependencies, by output name.
fn declared(fmu: &Fmu, section: &str) -> BTreeMap<String, BTreeSet<String>> {
    let text = std::fs::read_to_string(fmu.dir().join("modelDescription.xml")).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let vars = &fmu.description.variables;
    let name = |i: &str| vars[i.parse::<usize>().unwrap() - 1].name.clone();
    let node = doc.descendants().find(|n| n.has_tag_name(section)).unwrap();
    node.children()
        .filter(|n| n.has_tag_name("Unknown"))
        .map(|u| {
            let deps = u.attribute("dependencies").unwrap();
            (
                name(u.attribute("index").unwrap()),
                deps.split_whitespace().map(name).collect(),
            )
        })
        .collect()
}

/// The inputs an output's description says the step computes it from.
fn step_uses(description: &str) -> BTreeSet<String> {
    let (_, list) = description
        .split_once("the step computes it from: ")
        .unwrap_or_else(|| panic!("{description}"));
    if list == "no input" {
        return BTreeSet::new();
    }
    list.split(", ").map(str::to_string).collect()
}

#[test]
fn no_output_depends_on_an_input_at_a_point_and_the_step_uses_what_it_states() {
    let fmu = wind();
    let vars = &fmu.description.variables;
    let (names, out_vrs): (Vec<String>, Vec<u32>) = vars
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .map(|v| (v.name.clone(), v.value_reference))
        .unzip();
    for section in ["Outputs", "InitialUnknowns"] {
        let d = declared(&fmu, section);
        assert_eq!(d.len(), names.len(), "{section}");
        assert!(d.values().all(BTreeSet::is_empty), "{section}: {d:?}");
    }
    let stated: BTreeMap<String, BTreeSet<String>> = vars
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .map(|v| (v.name.clone(), step_uses(&v.description)))
        .collect();
    let inputs: Vec<String> = vars
        .iter()
        .filter(|v| v.causality == Causality::Input)
        .map(|v| v.name.clone())
        .collect();
    let in_vrs: Vec<u32> = inputs.iter().map(|n| fmu.vr(n).unwrap()).collect();
    let mut got: BTreeMap<String, BTreeSet<String>> =
        names.iter().map(|n| (n.clone(), BTreeSet::new())).collect();
    let h = start_real(&fmu, "sim.dt");
    let mut seed = 0x1234_5678_9ABC_DEF1u64;
    let mut altitudes = |n: usize| -> Vec<f64> {
        (0..n)
            .map(|_| {
                seed ^= seed << 13;
                seed ^= seed >> 7;
                seed ^= seed << 17;
                4.0 + 36.0 * (seed >> 11) as f64 / (1u64 << 53) as f64
            })
            .collect()
    };
    // Initialization Mode: the outputs are 0 whatever the inputs.
    let mut i = fmu
        .instantiate("wind", Interface::CoSimulation, false)
        .unwrap();
    assert_eq!(
        i.set_string(&[fmu.vr("disturbance.kind").unwrap()], &["wind"]),
        Status::Ok
    );
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    for _ in 0..3 {
        assert_eq!(i.set_real(&in_vrs, &altitudes(in_vrs.len())), Status::Ok);
        assert_eq!(read(&mut i, &out_vrs), vec![0.0; out_vrs.len()]);
    }
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    for point in 0..30 {
        let t = point as f64 * h;
        let mut z = altitudes(in_vrs.len());
        assert_eq!(i.set_real(&in_vrs, &z), Status::Ok);
        let held = read(&mut i, &out_vrs);
        let (s, before) = i.get_state();
        assert_eq!(s, Status::Ok);
        let before = before.unwrap();
        assert_eq!(i.do_step(t, h, true), Status::Ok);
        let base = read(&mut i, &out_vrs);
        for k in 0..z.len() {
            assert_eq!(i.set_state(&before), Status::Ok);
            z[k] += 0.5;
            assert_eq!(i.set_real(&in_vrs, &z), Status::Ok);
            assert_eq!(
                read(&mut i, &out_vrs),
                held,
                "no output moves before the step"
            );
            assert_eq!(i.do_step(t, h, true), Status::Ok);
            let out = read(&mut i, &out_vrs);
            for (o, n) in names.iter().enumerate() {
                if out[o].to_bits() != base[o].to_bits() {
                    got.get_mut(n).unwrap().insert(inputs[k].clone());
                }
            }
            z[k] -= 0.5;
        }
        // On from the unperturbed step.
        assert_eq!(i.set_state(&before), Status::Ok);
        assert_eq!(i.set_real(&in_vrs, &z), Status::Ok);
        assert_eq!(i.do_step(t, h, true), Status::Ok);
        assert_eq!(
            read(&mut i, &out_vrs),
            base,
            "the step is redone from the same state"
        );
        assert_eq!(i.free_state(before), Status::Ok);
    }
    assert_eq!(got, stated, "measured (left) vs stated (right)");
}

#[test]
fn steps_other_than_the_physics_step_are_refused() {
    let fmu = wind();
    let h = start_real(&fmu, "sim.dt");
    let mut i = instance(&fmu, &[], &[]);
    assert_eq!(i.do_step(0.0, 2.0 * h, true), Status::Error);
    let message = format!("must be sim.dt = {h} s");
    assert!(
        i.logs().iter().any(|l| l.message.contains(&message)),
        "{:?}",
        i.logs()
    );
}

#[test]
fn any_sim_dt_in_range_is_taken_whatever_the_control_period() {
    // The wind has no ctrl.period: a sim.dt the scenario's period (default 2 ms) is no multiple
    // of, or one below the period's range, must initialise and step.
    let fmu = wind();
    let period = start_real(&fmu, "sim.dt");
    for dt in [0.005, 0.0015, 1e-5] {
        let mut i = fmu
            .instantiate("wind", Interface::CoSimulation, false)
            .unwrap();
        assert_eq!(i.set_real(&[fmu.vr("sim.dt").unwrap()], &[dt]), Status::Ok);
        assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
        assert_eq!(i.enter_initialization_mode(), Status::Ok);
        assert_eq!(
            i.exit_initialization_mode(),
            Status::Ok,
            "sim.dt = {dt} (default {period}): {:?}",
            i.logs()
        );
        assert_eq!(i.do_step(0.0, dt, true), Status::Ok, "sim.dt = {dt}");
    }
}
