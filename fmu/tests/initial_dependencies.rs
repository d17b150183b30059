//! InitialUnknowns tell the truth: the dependencies each QuadPlant initial unknown declares
//! equal the ones measured in Initialization Mode, entry by entry; QuadFormation's equal the
//! measured ones on the inputs (the reference the t = 0 control update takes) and, for the
//! states and pair errors, on the parameters too, and include every measured one.
//!
//! Oracle: measurement through the FMI interface. The knowns of Initialization Mode are the
//! parameters (initial = "exact") and the inputs. From a base point, one known is perturbed
//! on a fresh instance before fmi2EnterInitializationMode and the initial unknowns are read
//! in Initialization Mode; an unknown depends on the known exactly when its value changes
//! (bit for bit, -0.0 counting as 0.0). The union over several base points is taken (an
//! airborne random state hides no term that hover would, a grounded one exercises the ground
//! contact; for the formation, targets that put the t = 0 errors where the fuzzy gains move).

mod common;

use std::collections::{BTreeMap, BTreeSet};

use common::*;
use quadform_fmi_import::{Causality, Fmu, Instance, Interface, Status, VarType};

/// Dependencies per initial unknown, by name.
type Deps = BTreeMap<String, BTreeSet<String>>;

/// Knowns no perturbation of which a base point accepted, with how many such base points.
type Skipped = BTreeMap<String, usize>;

/// A value of one known.
#[derive(Clone, Debug)]
enum Value {
    Real(f64),
    Boolean(bool),
    Integer(i32),
    String(&'static str),
}

/// The InitialUnknowns and their declared dependencies, from modelDescription.xml.
fn declared(fmu: &Fmu) -> Deps {
    let text = std::fs::read_to_string(fmu.dir().join("modelDescription.xml")).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let vars = &fmu.description.variables;
    let name = |i: &str| vars[i.parse::<usize>().unwrap() - 1].name.clone();
    let node = doc
        .descendants()
        .find(|n| n.has_tag_name("InitialUnknowns"))
        .unwrap();
    node.children()
        .filter(|n| n.has_tag_name("Unknown"))
        .map(|u| {
            let deps = u
                .attribute("dependencies")
                .unwrap_or_else(|| panic!("InitialUnknowns: {u:?} declares no dependencies"));
            let kinds = u.attribute("dependenciesKind").unwrap();
            assert_eq!(
                deps.split_whitespace().count(),
                kinds.split_whitespace().count()
            );
            (
                name(u.attribute("index").unwrap()),
                deps.split_whitespace().map(name).collect(),
            )
        })
        .collect()
}

fn set(i: &mut Instance, vr: u32, v: &Value) {
    let s = match v {
        Value::Real(x) => i.set_real(&[vr], &[*x]),
        Value::Boolean(b) => i.set_boolean(&[vr], &[*b]),
        Value::Integer(n) => i.set_integer(&[vr], &[*n]),
        Value::String(s) => i.set_string(&[vr], &[s]),
    };
    assert_eq!(s, Status::Ok, "setting {vr} to {v:?}");
}

/// The initial unknowns (by name, as bits) in Initialization Mode after setting `knowns`, or
/// `None` when the FMU refuses the values (out of range, unordered membership functions).
fn initial_values(fmu: &Fmu, knowns: &[(String, Value)]) -> Option<BTreeMap<String, u64>> {
    initial_values_with(fmu, knowns, &[])
}

/// [`initial_values`] with `late` set in Initialization Mode (FMI 2.0 allows inputs and
/// parameters there too).
fn initial_values_with(
    fmu: &Fmu,
    knowns: &[(String, Value)],
    late: &[(String, Value)],
) -> Option<BTreeMap<String, u64>> {
    let interface = if fmu.description.me_identifier.is_some() {
        Interface::ModelExchange
    } else {
        Interface::CoSimulation
    };
    let mut i = fmu.instantiate("init-deps", interface, false).unwrap();
    for (name, v) in knowns {
        set(&mut i, fmu.vr(name).unwrap(), v);
    }
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    if i.enter_initialization_mode() != Status::Ok {
        return None;
    }
    for (name, v) in late {
        set(&mut i, fmu.vr(name).unwrap(), v);
    }
    let vars = &fmu.description.variables;
    let mut out = BTreeMap::new();
    for &k in &fmu.description.initial_unknowns {
        let v = &vars[k - 1];
        let vr = [v.value_reference];
        let (status, bits) = match v.ty {
            VarType::Real => {
                let mut x = [0.0];
                let status = i.get_real(&vr, &mut x);
                // Compared as values: -0.0 is 0.0.
                let v = if x[0] == 0.0 { 0.0 } else { x[0] };
                (status, v.to_bits())
            }
            VarType::Boolean => {
                let mut b = [false];
                (i.get_boolean(&vr, &mut b), b[0] as u64)
            }
            t => panic!("{}: initial unknown of type {t:?}", v.name),
        };
        if status != Status::Ok {
            return None;
        }
        out.insert(v.name.clone(), bits);
    }
    Some(out)
}

/// The measured dependencies of the initial unknowns: union over `bases` of the knowns whose
/// perturbation moves them. A base gives some knowns; the others keep their start values.
fn measure(
    fmu: &Fmu,
    bases: &[Vec<(String, Value)>],
    alternative: impl Fn(&str) -> Option<Value> + Sync,
) -> (Deps, Skipped) {
    let knowns: Vec<_> = fmu
        .description
        .variables
        .iter()
        .filter(|v| {
            v.causality == Causality::Input
                || (v.causality == Causality::Parameter && v.initial == "exact")
        })
        .collect();
    // One base point per thread at a time (every instance is independent).
    let one = |base: &Vec<(String, Value)>| {
        let mut measured: Deps = Deps::new();
        let mut skipped = BTreeMap::new();
        let before = initial_values(fmu, base).expect("the base point is valid");
        for k in &before {
            measured.entry(k.0.clone()).or_default();
        }
        for known in &knowns {
            let current = base.iter().find(|(n, _)| *n == known.name).map(|b| &b.1);
            let start = known.start.clone().unwrap_or_default();
            let real = match current {
                Some(Value::Real(x)) => Some(*x),
                _ => start.parse::<f64>().ok(),
            };
            // A real moves up by 1e-3 relative (down, or to its alternative, when that is
            // refused), a Boolean flips, an integer or a string takes another valid value.
            let tries: Vec<Value> = match (known.ty, current) {
                (VarType::Real, _) => {
                    let x = real.unwrap();
                    let d = 1e-3 * x.abs().max(1.0);
                    let mut v = vec![Value::Real(x + d), Value::Real(x - d)];
                    v.extend(alternative(&known.name));
                    v
                }
                (VarType::Boolean, Some(Value::Boolean(b))) => vec![Value::Boolean(!b)],
                (VarType::Boolean, _) => vec![Value::Boolean(start != "true")],
                _ => alternative(&known.name).into_iter().collect(),
            };
            let Some(after) = tries.into_iter().find_map(|p| {
                let mut knowns = base.clone();
                knowns.push((known.name.clone(), p));
                initial_values(fmu, &knowns)
            }) else {
                skipped.insert(known.name.clone(), 1);
                continue;
            };
            for (unknown, bits) in &after {
                if before[unknown] != *bits {
                    measured
                        .get_mut(unknown)
                        .unwrap()
                        .insert(known.name.clone());
                }
            }
        }
        (measured, skipped)
    };
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let results: Vec<(Deps, Skipped)> = std::thread::scope(|scope| {
        let chunks: Vec<_> = bases
            .chunks(bases.len().div_ceil(threads))
            .map(|chunk| scope.spawn(|| chunk.iter().map(&one).collect::<Vec<_>>()))
            .collect();
        chunks
            .into_iter()
            .flat_map(|h| h.join().expect("a measuring thread panicked"))
            .collect()
    });
    let mut measured: Deps = Deps::new();
    let mut skipped = Skipped::new();
    for (m, k) in results {
        for (unknown, deps) in m {
            measured.entry(unknown).or_default().extend(deps);
        }
        for (known, n) in k {
            *skipped.entry(known).or_default() += n;
        }
    }
    (measured, skipped)
}

#[test]
fn quadplant_initial_unknowns_depend_on_what_they_declare() {
    let fmu = plant();
    let mut rng = Rng(0x2545_F491_4F6C_DD1D);
    let mut bases = Vec::new();
    // Airborne random points, with the motors inside their limits, below w_min (100 rad/s),
    // above w_max (1000 rad/s) and on either side so that the clamping shows; then at z = 0 with ground
    // contact on (starting grounded), below and above the lift-off thrust.
    for model in ["paper", "full"] {
        for (motors, ground) in [
            ((400.0, 900.0), false),
            ((400.0, 900.0), false),
            ((20.0, 90.0), false),
            ((1010.0, 1100.0), false),
            ((20.0, 1100.0), false),
            ((20.0, 1100.0), false),
            ((200.0, 300.0), true),
            ((800.0, 900.0), true),
        ] {
            let mut b = vec![("plant.model".to_string(), Value::String(model))];
            for (s, (lo, hi)) in STATES.iter().zip(AIRBORNE) {
                let v = if ground && *s == "z" {
                    0.0
                } else {
                    rng.uniform(lo, hi)
                };
                b.push((format!("initial.{s}"), Value::Real(v)));
            }
            for (k, u) in INPUTS.iter().enumerate() {
                let v = match k {
                    0..=3 => rng.uniform(motors.0, motors.1),
                    4..=9 => rng.uniform(-3.0, 3.0),
                    _ => rng.uniform(-0.05, 0.05),
                };
                b.push((u.to_string(), Value::Real(v)));
            }
            if ground {
                b.push(("plant.ground_contact".to_string(), Value::Boolean(true)));
            }
            bases.push(b);
        }
    }
    let (measured, skipped) = measure(&fmu, &bases, |name| match name {
        "plant.model" => Some(Value::String("full")),
        // The internal force and torque noise acts in Co-Simulation steps only.
        "disturbance.kind" => Some(Value::String("noise")),
        "vehicle" => Some(Value::Integer(2)),
        "seed" => Some(Value::Integer(7)),
        _ => None,
    });
    assert!(skipped.is_empty(), "unperturbed knowns: {skipped:?}");
    let declared = declared(&fmu);
    assert_eq!(measured.len(), declared.len());
    for (unknown, got) in &measured {
        assert_eq!(
            got, &declared[unknown],
            "{unknown}: measured (left) vs declared (right)"
        );
    }
}

/// Custom offsets that lift the followers off the ground plane (so the pair errors at t = 0
/// are not zero), and another such set.
const CUSTOM_A: &str = "formation.shape = \"custom\"\nformation.offsets = [[0.0, 0.0, 0.0], [-1.0, 0.6, 0.4], [-1.2, -0.7, -0.3]]";
const CUSTOM_B: &str = "formation.shape = \"custom\"\nformation.offsets = [[0.0, 0.0, 0.0], [-0.8, 0.9, 0.2], [-1.5, -0.4, 0.5]]";

#[test]
fn quadformation_initial_unknowns_depend_on_what_they_declare() {
    let fmu = formation();
    let s = |k: &str, v: &'static str| (k.to_string(), Value::String(v));
    let r = |k: &str, v: f64| (k.to_string(), Value::Real(v));
    // The placement: the default triangle, a V (its first follower is off the x axis) and
    // custom offsets out of the ground plane.
    let mut bases = vec![
        vec![],
        vec![s("formation.shape", "v")],
        vec![s("config", CUSTOM_A)],
    ];
    // Positive α_min in every channel, where Zhao–Tomizuka–Isaka's Ki law is valid too.
    bases.push(
        ["x", "y", "z", "roll", "pitch", "yaw"]
            .iter()
            .map(|c| r(&format!("fuzzy.{c}.alpha_min"), 0.01))
            .collect(),
    );
    // The t = 0 control update against an external reference. Its derivative terms start at
    // zero, and with the default partition the fuzzy gains at zero error rate are flat for
    // |e| below about half of e_max, so the targets put the errors on the slopes: x, y and z
    // at 0.7–0.8 of their e_max, a small yaw so that the followers' slots stay there too
    // (they turn with the reference yaw), a yaw at 0.75 of its e_max for the yaw channel,
    // targets far enough for the tilt to reach the roll and pitch slopes; both controllers,
    // followers of the reference and of the leader's measurement, and sensor noise (the
    // measured yaw is then not zero, which couples x and y into pitch and roll).
    for (controller, follow, kind, target) in [
        ("fuzzy", "reference", "nominal", [0.75, 0.7, 1.5, 0.05]),
        ("fuzzy", "reference", "nominal", [-0.7, -0.8, 1.4, -0.45]),
        ("fuzzy", "reference", "nominal", [3.0, 2.5, 1.5, 0.03]),
        ("fuzzy", "reference", "nominal", [-2.5, -3.0, 1.6, -0.03]),
        ("fuzzy", "reference", "nominal", [4.0, 3.5, 0.3, 0.03]),
        ("fuzzy", "reference", "noise", [4.0, 3.5, 0.3, 0.03]),
        ("fuzzy", "reference", "noise", [0.75, 0.7, 1.5, 0.05]),
        ("fuzzy", "measured", "noise", [-0.8, 0.75, 1.5, 0.45]),
        ("pid", "reference", "nominal", [0.5, 0.5, 1.0, 0.2]),
    ] {
        let mut b = vec![
            s("controller", controller),
            s("formation.follow", follow),
            s("disturbance.kind", kind),
            s("reference.kind", "external"),
        ];
        if kind == "noise" {
            // Attitude noise of 0.01 rad (1 sigma): the measured yaw at t = 0 is not zero.
            b.push(r("disturbance.sensor.angles", 0.01));
        }
        for (input, v) in ["ref.x", "ref.y", "ref.z", "ref.yaw"].iter().zip(target) {
            b.push(r(input, v));
        }
        bases.push(b);
    }
    let (measured, skipped) = measure(&fmu, &bases, |name| match name {
        "config" => Some(Value::String(CUSTOM_B)),
        "formation.shape" => Some(Value::String("line")),
        "controller" => Some(Value::String("pid")),
        "disturbance.kind" => Some(Value::String("wind")),
        "plant.model" => Some(Value::String("full")),
        "reference.kind" => Some(Value::String("circle")),
        "formation.follow" => Some(Value::String("reference")),
        "alloc.method" => Some(Value::String("inverse")),
        "ki_law" => Some(Value::String("zti")),
        "seed" => Some(Value::Integer(7)),
        // The link's settings are multiples of the control period; a burst length is >= 1.
        "formation.link.delay" | "formation.link.period" => Some(Value::Real(0.01)),
        "formation.link.loss" => Some(Value::Real(0.1)),
        "formation.link.burst" => Some(Value::Real(2.0)),
        _ => None,
    });
    let never: Vec<_> = skipped.iter().filter(|(_, n)| **n == bases.len()).collect();
    assert!(
        never.is_empty(),
        "knowns no base point could perturb: {never:?}"
    );
    let declared = declared(&fmu);
    let inputs: BTreeSet<String> = fmu
        .description
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Input)
        .map(|v| v.name.clone())
        .collect();
    let on_inputs =
        |d: &BTreeSet<String>| -> BTreeSet<String> { d.intersection(&inputs).cloned().collect() };
    assert_eq!(measured.len(), declared.len());
    let mut placement = 0;
    let mut wrong = Vec::new();
    for (unknown, got) in &measured {
        let want = &declared[unknown];
        // Every measured dependency is declared.
        let undeclared: Vec<_> = got.difference(want).collect();
        if !undeclared.is_empty() {
            wrong.push(format!("{unknown}: undeclared {undeclared:?}"));
        }
        // The inputs exactly: each declared one moves the value at some base point.
        if on_inputs(got) != on_inputs(want) {
            wrong.push(format!(
                "{unknown}: reference inputs measured {:?}, declared {:?}",
                on_inputs(got),
                on_inputs(want)
            ));
        }
        // States and pair errors declare their parameters exactly too.
        let is_placement = unknown.starts_with("formation.")
            || !["motor", "ref", "setpoint", "err", "gain"]
                .iter()
                .any(|g| unknown.contains(&format!(".{g}.")))
                && !unknown.starts_with("mse.");
        if is_placement {
            placement += 1;
            if got != want {
                wrong.push(format!("{unknown}: measured {got:?}, declared {want:?}"));
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    // 3 × 12 states and 3 pair errors.
    assert_eq!(placement, 39);
}

/// Knowns set in Initialization Mode count as those set before it: QuadFormation's initial
/// unknowns after setting the reference inputs and a parameter there are those of setting
/// them first, bit for bit, and differ from the start values' (so the late values arrive).
#[test]
fn quadformation_knowns_set_in_initialization_mode_count_as_set_before() {
    let fmu = formation();
    let early = vec![
        ("reference.kind".to_string(), Value::String("external")),
        ("formation.follow".to_string(), Value::String("reference")),
    ];
    let late = vec![
        ("ref.x".to_string(), Value::Real(0.75)),
        ("ref.y".to_string(), Value::Real(0.7)),
        ("ref.z".to_string(), Value::Real(1.5)),
        ("ref.yaw".to_string(), Value::Real(0.45)),
        ("fuzzy.x.kd_max".to_string(), Value::Real(1.7)),
    ];
    let all: Vec<_> = early.iter().chain(&late).cloned().collect();
    let before = initial_values(&fmu, &all).unwrap();
    let during = initial_values_with(&fmu, &early, &late).unwrap();
    assert_eq!(before, during);
    assert_ne!(before, initial_values(&fmu, &early).unwrap());
    // The late parameter took effect too.
    let without: Vec<_> = all[..all.len() - 1].to_vec();
    assert_ne!(during, initial_values(&fmu, &without).unwrap());
}
