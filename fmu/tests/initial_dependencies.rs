//! InitialUnknowns tell the truth: the dependencies each QuadPlant initial
//! unknown declares equal the ones measured in Initialization Mode, entry by entry.
//! (QuadFormation's InitialUnknowns still declare none, i.e. every known.)
//!
//! Oracle: measurement through the FMI interface. The knowns of Initialization Mode are the
//! parameters (initial = "exact") and the inputs. From a base point, one known is perturbed
//! on a fresh instance before fmi2EnterInitializationMode and the initial unknowns are read
//! in Initialization Mode; an unknown depends on the known exactly when its value differs bit
//! for bit. The union over several base points is taken (an airborne random state hides no
//! term that hover would, a grounded one exercises the ground contact).

mod common;

use std::collections::{BTreeMap, BTreeSet};

use common::*;
use quadform_fmi_import::{Causality, Fmu, Instance, Interface, Status, VarType};

/// Dependencies per initial unknown, by name.
type Deps = BTreeMap<String, BTreeSet<String>>;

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
    let vars = &fmu.description.variables;
    let mut out = BTreeMap::new();
    for &k in &fmu.description.initial_unknowns {
        let v = &vars[k - 1];
        let vr = [v.value_reference];
        let (status, bits) = match v.ty {
            VarType::Real => {
                let mut x = [0.0];
                (i.get_real(&vr, &mut x), x[0].to_bits())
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
    alternative: impl Fn(&str) -> Option<Value>,
) -> (Deps, BTreeSet<String>) {
    let knowns: Vec<_> = fmu
        .description
        .variables
        .iter()
        .filter(|v| {
            v.causality == Causality::Input
                || (v.causality == Causality::Parameter && v.initial == "exact")
        })
        .collect();
    let mut measured: Deps = Deps::new();
    let mut skipped = BTreeSet::new();
    for base in bases {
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
            // A real moves up by 1e-3 relative (down when up is refused), a Boolean flips,
            // an integer or a string takes another valid value.
            let tries: Vec<Value> = match (known.ty, current) {
                (VarType::Real, _) => {
                    let x = real.unwrap();
                    let d = 1e-3 * x.abs().max(1.0);
                    vec![Value::Real(x + d), Value::Real(x - d)]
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
                skipped.insert(known.name.clone());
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
    }
    (measured, skipped)
}

#[test]
fn quadplant_initial_unknowns_depend_on_what_they_declare() {
    let fmu = plant();
    let mut rng = Rng(0x2545_F491_4F6C_DD1D);
    let ranges = [
        (-5.0, 5.0),
        (-5.0, 5.0),
        (1.0, 5.0),
        (-0.6, 0.6),
        (-0.6, 0.6),
        (-3.0, 3.0),
        (-3.0, 3.0),
        (-3.0, 3.0),
        (-2.0, 2.0),
        (-2.0, 2.0),
        (-2.0, 2.0),
        (-2.0, 2.0),
    ];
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
            for (s, (lo, hi)) in STATES.iter().zip(ranges) {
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
    assert!(skipped.is_empty(), "unmeasured knowns: {skipped:?}");
    let declared = declared(&fmu);
    assert_eq!(measured.len(), declared.len());
    for (unknown, got) in &measured {
        assert_eq!(
            got, &declared[unknown],
            "{unknown}: measured (left) vs declared (right)"
        );
    }
}
