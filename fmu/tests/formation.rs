//! QuadFormation.fmu through the importer against the `Simulation` it wraps (and the
//! `quadform simulate` CLI): the same configuration must give the same numbers.

mod common;

use common::*;
use nalgebra::Vector3;
use quadform_fmi_import::driver::{simulate_cs, Experiment, StartValue};
use quadform_fmi_import::{Fmu, Instance, Interface, Status};
use quadform_model::{Scenario, Simulation};

/// Output names and value references of the FMU.
fn outputs(fmu: &Fmu) -> (Vec<String>, Vec<u32>) {
    let vars = fmu.description.output_variables();
    (
        vars.iter().map(|v| v.name.clone()).collect(),
        vars.iter().map(|v| v.value_reference).collect(),
    )
}

/// The Simulation's signals at `t` in the FMU's output order.
fn sim_row(sim: &Simulation, names: &[String]) -> Vec<f64> {
    names
        .iter()
        .map(|n| sim.signal(sim.signal_id(n).unwrap_or_else(|| panic!("{n}"))))
        .collect()
}

fn scenario(sets: &[(&str, &str)]) -> Scenario {
    let mut s = quadform_model::preset::default_scenario();
    for (k, v) in sets {
        s.set(k, v).unwrap();
    }
    s
}

#[test]
fn outputs_are_exactly_the_signals_of_spec_1() {
    let fmu = formation();
    let (names, _) = outputs(&fmu);
    let sim = Simulation::new(&quadform_model::preset::default_scenario()).unwrap();
    assert_eq!(names, sim.signal_names());
    assert!(names.contains(&"formation.pair23".to_string()));
    assert!(names.contains(&"uav3.gain.yaw.kd".to_string()));
    // Every scalar setting is a parameter with the scenario's default as start value.
    for (key, v) in quadform_model::preset::default_scenario().scalar_settings() {
        let var = fmu.variable(&key).unwrap();
        if key == "formation.vehicles" {
            assert_eq!(var.variability, "constant");
            continue;
        }
        let start = var.start.clone().unwrap();
        match v {
            toml::Value::Float(x) => assert_eq!(start.parse::<f64>().unwrap(), x, "{key}"),
            toml::Value::Integer(x) => assert_eq!(start.parse::<i64>().unwrap(), x, "{key}"),
            toml::Value::Boolean(x) => assert_eq!(start, x.to_string(), "{key}"),
            toml::Value::String(x) => assert_eq!(start, x, "{key}"),
            other => panic!("{key}: {other}"),
        }
    }
}

#[test]
fn fmpy_sequence_equals_simulation_over_the_default_experiment() {
    let fmu = formation();
    let (names, _) = outputs(&fmu);
    let mut e = Experiment::default_for(&fmu);
    assert_eq!((e.start, e.stop, e.step), (0.0, 60.0, 0.01));
    e.outputs = names.clone();
    let trace = simulate_cs(&fmu, &e).unwrap();
    assert_eq!(trace.time.len(), 6001);
    let mut sim = Simulation::new(&quadform_model::preset::default_scenario()).unwrap();
    for (k, t) in trace.time.iter().enumerate() {
        if k > 0 {
            sim.step_to(*t).unwrap();
        }
        assert_close(
            &trace.rows[k],
            &sim_row(&sim, &names),
            1e-12,
            &format!("t = {t}"),
        );
    }
    // The step reference is reached: leader at (1, 1, 2).
    let z = trace.column("uav1.z").unwrap();
    assert!((z.last().unwrap() - 2.0).abs() < 0.05);
}

#[test]
fn compliance_checker_sequence_with_inputs_before_setup() {
    // FMU Compliance Checker order: instantiate, start values and inputs, setup experiment
    // without a stop time, initialise, step.
    let fmu = formation();
    let (names, vrs) = outputs(&fmu);
    let mut i = fmu
        .instantiate("fmucheck", Interface::CoSimulation, false)
        .unwrap();
    let seed = fmu.vr("seed").unwrap();
    let kind = fmu.vr("disturbance.kind").unwrap();
    let ctrl = fmu.vr("controller").unwrap();
    let wind = [fmu.vr("wind.x").unwrap(), fmu.vr("wind.y").unwrap()];
    assert_eq!(i.set_integer(&[seed], &[3]), Status::Ok);
    assert_eq!(i.set_string(&[kind, ctrl], &["noise", "pid"]), Status::Ok);
    assert_eq!(i.set_real(&wind, &[0.5, -0.25]), Status::Ok);
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    let s = scenario(&[
        ("seed", "3"),
        ("disturbance.kind", "noise"),
        ("controller", "pid"),
    ]);
    let mut sim = Simulation::new(&s).unwrap();
    sim.set_extra_wind(Vector3::new(0.5, -0.25, 0.0));
    let mut out = vec![0.0; vrs.len()];
    for n in 0..1000 {
        let t = n as f64 * 0.01;
        assert_eq!(i.do_step(t, 0.01, true), Status::Ok);
        sim.step_to(t + 0.01).unwrap();
        assert_eq!(i.get_real(&vrs, &mut out), Status::Ok);
        assert_close(
            &out,
            &sim_row(&sim, &names),
            1e-12,
            &format!("t = {}", t + 0.01),
        );
    }
    assert_eq!(i.terminate(), Status::Ok);
}

#[test]
fn variable_and_off_grid_steps_follow_simulation_step_to() {
    let fmu = formation();
    let (names, vrs) = outputs(&fmu);
    let mut i = fmu
        .instantiate("vs", Interface::CoSimulation, false)
        .unwrap();
    assert_eq!(i.setup_experiment(None, 0.0, Some(3.0)), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    let mut sim = Simulation::new(&quadform_model::preset::default_scenario()).unwrap();
    let steps = [0.0105, 0.0095, 0.001, 0.0333, 0.25, 0.0002, 0.1, 0.00049];
    let mut t = 0.0;
    let mut out = vec![0.0; vrs.len()];
    for k in 0..60 {
        let h = steps[k % steps.len()];
        assert_eq!(i.do_step(t, h, false), Status::Ok);
        t += h;
        sim.step_to(t).unwrap();
        assert_eq!(i.get_real(&vrs, &mut out), Status::Ok);
        assert_close(&out, &sim_row(&sim, &names), 1e-12, &format!("t = {t}"));
    }
    let (s, last) = i.real_status(2);
    assert_eq!(s, Status::Ok);
    assert!((last - t).abs() < 1e-12);
}

fn run_with(fmu: &Fmu, starts: Vec<(String, StartValue)>, stop: f64) -> Vec<f64> {
    let mut e = Experiment::default_for(fmu);
    e.stop = stop;
    e.start_values = starts;
    e.outputs = vec!["uav1.z".into(), "uav2.x".into(), "uav3.y".into()];
    let t = simulate_cs(fmu, &e).unwrap();
    t.rows.concat()
}

#[test]
fn start_values_change_the_result_and_match_the_scenario() {
    let fmu = formation();
    let fuzzy = run_with(&fmu, vec![], 5.0);
    let pid = run_with(
        &fmu,
        vec![("controller".into(), StartValue::String("pid".into()))],
        5.0,
    );
    assert_ne!(fuzzy, pid);
    let noise = |seed| {
        run_with(
            &fmu,
            vec![
                (
                    "disturbance.kind".into(),
                    StartValue::String("noise".into()),
                ),
                ("seed".into(), StartValue::Integer(seed)),
            ],
            5.0,
        )
    };
    assert_ne!(noise(1), noise(2));
    assert_eq!(noise(2), noise(2), "deterministic given the seed");
    // pid equals the Simulation with controller = pid.
    let mut sim = Simulation::new(&scenario(&[("controller", "pid")])).unwrap();
    sim.step_to(5.0).unwrap();
    let z = sim.signal(sim.signal_id("uav1.z").unwrap());
    assert!((pid[pid.len() - 3] - z).abs() < 1e-12);
    // Array elements and reals: the step target.
    let moved = run_with(
        &fmu,
        vec![("reference.step[2]".into(), StartValue::Real(3.0))],
        10.0,
    );
    let mut sim = Simulation::new(&scenario(&[("reference.step[2]", "3.0")])).unwrap();
    sim.step_to(10.0).unwrap();
    let z = sim.signal(sim.signal_id("uav1.z").unwrap());
    assert!((moved[moved.len() - 3] - z).abs() < 1e-12);
    assert!(z > 2.5, "the leader climbs toward 3 m: {z}");
}

#[test]
fn config_string_sets_what_is_not_scalar() {
    let fmu = formation();
    let toml_text = "[reference]\nkind = \"waypoints\"\nwaypoints = [[0.0, 0.0, 0.0, 1.0, 0.0], [2.0, 0.5, 0.0, 1.5, 0.3]]\n";
    let got = run_with(
        &fmu,
        vec![("config".into(), StartValue::String(toml_text.into()))],
        4.0,
    );
    let s = Scenario::from_table_over(
        &quadform_model::preset::default_scenario(),
        toml::from_str(toml_text).unwrap(),
    )
    .unwrap();
    let mut sim = Simulation::new(&s).unwrap();
    sim.step_to(4.0).unwrap();
    let z = sim.signal(sim.signal_id("uav1.z").unwrap());
    assert!((got[got.len() - 3] - z).abs() < 1e-12);
    // An explicitly set parameter wins over config.
    let both = run_with(
        &fmu,
        vec![
            (
                "config".into(),
                StartValue::String("controller = \"pid\"".into()),
            ),
            ("controller".into(), StartValue::String("fuzzy".into())),
        ],
        2.0,
    );
    assert_eq!(both, run_with(&fmu, vec![], 2.0));
    // An old, degree-named key reads in config as its rad key (oracle: deg · π/180, the
    // literal computed outside Rust); a 2° tilt clamp binds, so the run differs from the default.
    let old_name = run_with(
        &fmu,
        vec![(
            "config".into(),
            StartValue::String("[ctrl]\nmax_tilt_deg = 2".into()),
        )],
        2.0,
    );
    let key = run_with(
        &fmu,
        vec![(
            "ctrl.max_tilt".into(),
            StartValue::Real(0.03490658503988659),
        )],
        2.0,
    );
    assert_eq!(old_name, key);
    assert_ne!(old_name, run_with(&fmu, vec![], 2.0));
    // Bad TOML and bad values are errors at initialisation, not crashes.
    let mut i = fmu
        .instantiate("bad", Interface::CoSimulation, false)
        .unwrap();
    let c = fmu.vr("config").unwrap();
    assert_eq!(i.set_string(&[c], &["[reference\nkind ="]), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Error);
    assert!(i.logs().last().unwrap().message.contains("config"));
}

#[test]
fn bad_parameters_give_the_model_message() {
    let fmu = formation();
    let cases: [(&str, StartValue, &str); 4] = [
        ("plant.m", StartValue::Real(-1.0), "plant.m = -1"),
        ("sim.dt", StartValue::Real(0.0015), "ctrl.period"),
        (
            "controller",
            StartValue::String("bangbang".into()),
            "controller",
        ),
        ("formation.shape", StartValue::String("line".into()), ""),
    ];
    for (name, v, msg) in cases {
        let mut i = fmu
            .instantiate("bad", Interface::CoSimulation, false)
            .unwrap();
        quadform_fmi_import::driver::set_named(&fmu, &mut i, name, &v).unwrap();
        assert_eq!(i.enter_initialization_mode(), Status::Ok);
        let s = i.exit_initialization_mode();
        if name == "formation.shape" {
            // A line of the same three vehicles is fine.
            assert_eq!(s, Status::Ok);
            continue;
        }
        assert_eq!(s, Status::Error, "{name}");
        let m = i.logs().last().unwrap().message.clone();
        assert!(
            m.starts_with("fmi2ExitInitializationMode: invalid parameter") && m.contains(msg),
            "{name}: {m}"
        );
    }
}

#[test]
fn fmu_state_and_serialisation_continue_bit_identically() {
    let fmu = formation();
    let (_, vrs) = outputs(&fmu);
    let setup = |name: &str| -> Instance {
        let mut i = fmu
            .instantiate(name, Interface::CoSimulation, false)
            .unwrap();
        let kind = fmu.vr("disturbance.kind").unwrap();
        assert_eq!(i.set_string(&[kind], &["wind"]), Status::Ok);
        assert_eq!(i.enter_initialization_mode(), Status::Ok);
        assert_eq!(i.exit_initialization_mode(), Status::Ok);
        i
    };
    let run = |i: &mut Instance, from: usize, to: usize| -> Vec<f64> {
        let mut out = vec![0.0; vrs.len()];
        let mut all = Vec::new();
        for n in from..to {
            assert_eq!(i.do_step(n as f64 * 0.01, 0.01, false), Status::Ok);
            assert_eq!(i.get_real(&vrs, &mut out), Status::Ok);
            all.extend_from_slice(&out);
        }
        all
    };
    let mut a = setup("a");
    run(&mut a, 0, 100);
    let (_, st) = a.get_state();
    let st = st.unwrap();
    let first = run(&mut a, 100, 200);
    assert_eq!(a.set_state(&st), Status::Ok);
    assert_eq!(run(&mut a, 100, 200), first, "set state, same instance");
    let (s, bytes) = a.serialize_state(&st);
    assert_eq!(s, Status::Ok);
    let mut b = setup("b");
    let (s, st2) = b.deserialize_state(&bytes);
    assert_eq!(s, Status::Ok);
    assert_eq!(b.set_state(&st2.unwrap()), Status::Ok);
    assert_eq!(
        run(&mut b, 100, 200),
        first,
        "deserialised into another instance"
    );
    // Into an instance with other parameters: the state's parameters come with it.
    let mut c = fmu
        .instantiate("c", Interface::CoSimulation, false)
        .unwrap();
    let (_, st3) = c.deserialize_state(&bytes);
    assert_eq!(c.set_state(&st3.unwrap()), Status::Ok);
    assert_eq!(
        run(&mut c, 100, 200),
        first,
        "restored into a fresh instance"
    );
    // Corruption anywhere is rejected.
    for i in (0..bytes.len()).step_by(bytes.len() / 50 + 1) {
        let mut bad = bytes.clone();
        bad[i] = bad[i].wrapping_add(1);
        assert_eq!(b.deserialize_state(&bad).0, Status::Error, "byte {i}");
    }
    assert_eq!(
        b.deserialize_state(&bytes[..bytes.len() / 2]).0,
        Status::Error
    );
}

#[test]
fn divergence_returns_discard_and_the_status_says_how_far() {
    let fmu = formation();
    let mut i = fmu
        .instantiate("div", Interface::CoSimulation, false)
        .unwrap();
    assert_eq!(i.set_debug_logging(true, &["logStatusDiscard"]), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    assert_eq!(i.do_step(0.0, 0.5, false), Status::Ok);
    let w = fmu.vr("wind.x").unwrap();
    assert_eq!(i.set_real(&[w], &[1.7e308]), Status::Ok);
    assert_eq!(i.do_step(0.5, 0.5, false), Status::Discard);
    let (s, t) = i.real_status(2);
    assert_eq!(s, Status::Ok);
    assert!((0.5..1.0).contains(&t), "last successful time {t}");
    assert_eq!(i.boolean_status(3), (Status::Ok, true));
    assert!(i.logs().iter().any(|l| l.message.contains("diverged")));
    let s = i.do_step(t, 0.01, false);
    assert_eq!(s, Status::Error, "no step after a discard");
    assert_eq!(i.terminate(), Status::Ok);
}

#[test]
fn start_values_are_the_paper_preset_not_tuned() {
    use quadform_model::Preset;
    let fmu = formation();
    let tuned = Preset::Tuned.scenario().unwrap();
    let paper = Preset::Paper.scenario().unwrap();
    assert_ne!(tuned.fuzzy.z.kp_max, paper.fuzzy.z.kp_max);
    assert_eq!(start_real(&fmu, "fuzzy.z.kp_max"), paper.fuzzy.z.kp_max);
    assert_eq!(start_real(&fmu, "pid.z.kp"), paper.pid.z.kp);
    assert_eq!(start_scenario(&fmu), paper);
}
