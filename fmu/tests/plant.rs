//! QuadPlant.fmu through the importer: CS against ME driven by RK4 on the importer side,
//! against closed forms, ground contact, tunables, FMU states.

mod common;

use common::*;
use quadform_fmi_import::driver::{simulate_cs, simulate_me_rk4, Experiment, StartValue};
use quadform_fmi_import::{Fmu, Instance, Interface, Status};

fn experiment(fmu: &Fmu, stop: f64) -> Experiment {
    let mut e = Experiment::default_for(fmu);
    e.stop = stop;
    e.step = 0.01;
    e.rk4_step = 1e-3;
    e.outputs = STATES.iter().map(|s| s.to_string()).collect();
    e
}

/// A manoeuvre: climb, roll, pitch and yaw commands in turn, with a gust.
fn manoeuvre(e: &mut Experiment) {
    let h = 620.6107621696593;
    e.inputs = vec![
        (
            "motor.w1".into(),
            vec![(0.0, h + 20.0), (0.5, h - 3.0), (1.0, h + 2.0), (1.5, h)],
        ),
        (
            "motor.w2".into(),
            vec![(0.0, h + 20.0), (0.5, h + 3.0), (1.0, h), (1.5, h + 1.0)],
        ),
        (
            "motor.w3".into(),
            vec![(0.0, h + 20.0), (0.5, h - 3.0), (1.0, h - 2.0), (1.5, h)],
        ),
        (
            "motor.w4".into(),
            vec![(0.0, h + 20.0), (0.5, h - 3.0), (1.0, h), (1.5, h + 1.0)],
        ),
        ("wind.y".into(), vec![(0.0, 0.0), (0.8, 3.0), (1.6, -1.0)]),
    ];
}

#[test]
fn cs_equals_me_driven_by_rk4_for_both_equations() {
    let fmu = plant();
    for model in ["paper", "full"] {
        let mut e = experiment(&fmu, 2.0);
        manoeuvre(&mut e);
        e.start_values = vec![("plant.model".into(), StartValue::String(model.into()))];
        let cs = simulate_cs(&fmu, &e).unwrap();
        let me = simulate_me_rk4(&fmu, &e).unwrap();
        assert_eq!(cs.time.len(), 201);
        assert_eq!(cs.time, me.time);
        for (k, (a, b)) in cs.rows.iter().zip(&me.rows).enumerate() {
            // Same RK4 arithmetic on both sides: bit-identical.
            assert_eq!(a, b, "{model}: row {k} at t = {}", cs.time[k]);
        }
        // The manoeuvre moved every state.
        let last = cs.rows.last().unwrap();
        assert!(
            last.iter().filter(|v| v.abs() > 1e-3).count() >= 8,
            "{last:?}"
        );
    }
}

#[test]
fn free_fall_with_idle_motors_matches_the_closed_form() {
    // Idle motors: thrust T = 4 k w_min^2; m v' = T - m g - A_z v.
    let fmu = plant();
    let mut e = experiment(&fmu, 1.0);
    e.start_values = (1..=4)
        .map(|i| (format!("motor.w{i}"), StartValue::Real(100.0)))
        .chain([("initial.z".to_string(), StartValue::Real(10.0))])
        .collect();
    let cs = simulate_cs(&fmu, &e).unwrap();
    let (m, g, k, az) = (0.468, 9.81, 2.980e-6, 0.25);
    let thrust = 4.0 * k * 100.0f64.powi(2);
    let v_inf = (thrust - m * g) / az;
    let tau = m / az;
    let z = cs.column("z").unwrap();
    let vz = cs.column("vz").unwrap();
    for (i, &t) in cs.time.iter().enumerate() {
        let v = v_inf * (1.0 - (-t / tau).exp());
        let zz = 10.0 + v_inf * (t - tau * (1.0 - (-t / tau).exp()));
        assert!((vz[i] - v).abs() < 1e-9, "vz({t}) = {} vs {v}", vz[i]);
        assert!((z[i] - zz).abs() < 1e-9, "z({t}) = {} vs {zz}", z[i]);
    }
}

#[test]
fn hover_start_holds_z0() {
    let fmu = plant();
    let e = experiment(&fmu, 5.0);
    let cs = simulate_cs(&fmu, &e).unwrap();
    let z = cs.column("z").unwrap();
    assert!(
        z.iter().all(|v| (v - 1.0).abs() < 1e-9),
        "z drifts: {}",
        z.last().unwrap()
    );
}

#[test]
fn ground_contact_touch_down_and_lift_off_agree_in_cs_and_me() {
    let fmu = plant();
    let mut e = experiment(&fmu, 3.0);
    e.start_values = vec![
        ("plant.ground_contact".into(), StartValue::Boolean(true)),
        ("initial.z".into(), StartValue::Real(0.5)),
    ];
    // Fall, sit, then lift off with 700 rad/s.
    e.inputs = (1..=4)
        .map(|i| (format!("motor.w{i}"), vec![(0.0, 300.0), (1.5, 700.0)]))
        .collect();
    let cs = simulate_cs(&fmu, &e).unwrap();
    let me = simulate_me_rk4(&fmu, &e).unwrap();
    let z = cs.column("z").unwrap();
    let vz = cs.column("vz").unwrap();
    // Grounded before 1.5 s: z = 0, at rest.
    let k = cs
        .time
        .iter()
        .position(|&t| (t - 1.4).abs() < 1e-9)
        .unwrap();
    assert_eq!((z[k], vz[k]), (0.0, 0.0));
    assert!(z.iter().all(|&v| v >= 0.0));
    assert!(*z.last().unwrap() > 0.5, "lifted off");
    for (a, b) in cs.rows.iter().zip(&me.rows) {
        assert_eq!(a, b);
    }
}

/// The `grounded` output follows the contact (oracle: the trajectory itself, z = 0 and at rest
/// while grounded, read through the same interface), in CS; off by default it stays false.
#[test]
fn the_grounded_output_is_true_exactly_while_the_vehicle_rests_on_the_ground() {
    let fmu = plant();
    let grounded = fmu.vr("grounded").unwrap();
    let z = fmu.vr("z").unwrap();
    let motors: Vec<u32> = (1..=4)
        .map(|i| fmu.vr(&format!("motor.w{i}")).unwrap())
        .collect();
    let mut i = fmu
        .instantiate("g", Interface::CoSimulation, false)
        .unwrap();
    assert_eq!(
        i.set_boolean(&[fmu.vr("plant.ground_contact").unwrap()], &[true]),
        Status::Ok
    );
    assert_eq!(
        i.set_real(&[fmu.vr("initial.z").unwrap()], &[0.2]),
        Status::Ok
    );
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    assert_eq!(i.set_real(&motors, &[300.0; 4]), Status::Ok);
    let mut seen = (false, false);
    let mut t = 0.0;
    for k in 0..300 {
        if k == 150 {
            assert_eq!(i.set_real(&motors, &[700.0; 4]), Status::Ok);
        }
        assert_eq!(i.do_step(t, 0.01, true), Status::Ok);
        t += 0.01;
        let mut g = [false];
        let mut h = [0.0];
        assert_eq!(i.get_boolean(&[grounded], &mut g), Status::Ok);
        assert_eq!(i.get_real(&[z], &mut h), Status::Ok);
        // Grounded means on the ground; airborne means above it (touch-down sets z = 0).
        assert_eq!(
            g[0],
            h[0] == 0.0,
            "t = {t}: grounded {} at z = {}",
            g[0],
            h[0]
        );
        if g[0] {
            seen.0 = true;
        } else if seen.0 {
            seen.1 = true;
        }
    }
    assert!(seen.0 && seen.1, "touched down and lifted off: {seen:?}");
    // Ground contact off (the default): never grounded, even below z = 0.
    let mut j = cs_instance(&fmu);
    assert_eq!(j.set_real(&motors, &[100.0; 4]), Status::Ok);
    run(&mut j, 0.0, 1.0, 0.01);
    let (mut g, mut h) = ([true], [0.0]);
    assert_eq!(j.get_boolean(&[grounded], &mut g), Status::Ok);
    assert_eq!(j.get_real(&[z], &mut h), Status::Ok);
    assert!(!g[0] && h[0] < 0.0, "{g:?} {h:?}");
}

fn cs_instance(fmu: &Fmu) -> Instance {
    let mut i = fmu
        .instantiate("p", Interface::CoSimulation, false)
        .unwrap();
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    i
}

fn states(fmu: &Fmu, inst: &mut Instance) -> Vec<f64> {
    let vrs: Vec<u32> = STATES.iter().map(|s| fmu.vr(s).unwrap()).collect();
    let mut out = vec![0.0; 12];
    assert_eq!(inst.get_real(&vrs, &mut out), Status::Ok);
    out
}

fn run(inst: &mut Instance, from: f64, to: f64, h: f64) {
    let n = ((to - from) / h).round() as usize;
    for k in 0..n {
        let t = from + k as f64 * h;
        assert_eq!(inst.do_step(t, h, false), Status::Ok, "at {t}");
    }
}

#[test]
fn tunable_parameters_change_at_run_time_and_bad_values_are_refused() {
    let fmu = plant();
    let mut a = cs_instance(&fmu);
    run(&mut a, 0.0, 0.5, 0.01);
    // Doubling the mass at the old hover speed: thrust T = m g stays, so
    // m2 v' = T - m2 g - A_z v with the closed form z(t) = 1 + v_inf (t - tau (1 - e^(-t/tau))).
    let m = fmu.vr("plant.m").unwrap();
    assert_eq!(a.set_real(&[m], &[0.936]), Status::Ok);
    run(&mut a, 0.5, 0.6, 0.01);
    let s = states(&fmu, &mut a);
    let (m1, m2, g, az, t) = (0.468, 0.936, 9.81, 0.25, 0.1f64);
    let (v_inf, tau) = ((m1 * g - m2 * g) / az, m2 / az);
    let z = 1.0 + v_inf * (t - tau * (1.0 - (-t / tau).exp()));
    assert!((s[2] - z).abs() < 1e-9, "z = {} vs {z}", s[2]);
    // A bad tunable value: refused with the model's message, instance in error.
    let mut b = cs_instance(&fmu);
    assert_eq!(b.set_real(&[m], &[-1.0]), Status::Error);
    let log = b.logs().last().unwrap().message.clone();
    assert!(
        log.contains("plant.m = -1") && log.contains("[0.001, 100]"),
        "{log}"
    );
    // Fixed parameters cannot change after initialisation.
    let mut c = cs_instance(&fmu);
    let z0 = fmu.vr("initial.z").unwrap();
    assert_eq!(c.set_real(&[z0], &[3.0]), Status::Error);
    assert!(c.logs().last().unwrap().message.contains("fixed parameter"));
}

#[test]
fn fmu_state_round_trips_continue_bit_identically() {
    let fmu = plant();
    let w1 = fmu.vr("motor.w1").unwrap();
    let mut a = cs_instance(&fmu);
    assert_eq!(a.set_real(&[w1], &[640.0]), Status::Ok);
    run(&mut a, 0.0, 1.0, 0.01);
    let (s, state) = a.get_state();
    assert_eq!(s, Status::Ok);
    let state = state.unwrap();
    run(&mut a, 1.0, 2.0, 0.01);
    let first = states(&fmu, &mut a);
    // Set the state back and run again.
    assert_eq!(a.set_state(&state), Status::Ok);
    run(&mut a, 1.0, 2.0, 0.01);
    assert_eq!(states(&fmu, &mut a), first);
    // Serialised, into a fresh instance.
    let (s, bytes) = a.serialize_state(&state);
    assert_eq!(s, Status::Ok);
    let mut b = cs_instance(&fmu);
    let (s, restored) = b.deserialize_state(&bytes);
    assert_eq!(s, Status::Ok);
    let restored = restored.unwrap();
    assert_eq!(b.set_state(&restored), Status::Ok);
    run(&mut b, 1.0, 2.0, 0.01);
    assert_eq!(states(&fmu, &mut b), first);
    // Re-serialising the restored state gives the same bytes.
    let (_, again) = b.serialize_state(&restored);
    assert_eq!(again, bytes);
    assert_eq!(b.free_state(restored), Status::Ok);
    assert_eq!(a.free_state(state), Status::Ok);
}

#[test]
fn corrupted_serialized_states_are_rejected() {
    let fmu = plant();
    let mut a = cs_instance(&fmu);
    run(&mut a, 0.0, 0.1, 0.01);
    let (_, st) = a.get_state();
    let st = st.unwrap();
    let (_, bytes) = a.serialize_state(&st);
    let mut cases: Vec<(String, Vec<u8>)> = vec![
        ("empty".into(), vec![]),
        ("truncated".into(), bytes[..bytes.len() - 1].to_vec()),
        ("extended".into(), [bytes.clone(), vec![0]].concat()),
        ("header only".into(), bytes[..66].to_vec()),
    ];
    for i in (0..bytes.len()).step_by(7) {
        let mut b = bytes.clone();
        b[i] ^= 0x5a;
        cases.push((format!("byte {i} flipped"), b));
    }
    for (what, b) in cases {
        let mut fresh = cs_instance(&fmu);
        let (s, out) = fresh.deserialize_state(&b);
        assert_eq!(s, Status::Error, "{what} accepted");
        assert!(out.is_none());
    }
    // A formation state is not a plant state.
    let f = formation();
    let mut fi = f.instantiate("f", Interface::CoSimulation, false).unwrap();
    let (_, fs) = fi.get_state();
    let (_, fbytes) = fi.serialize_state(fs.as_ref().unwrap());
    let (s, _) = a.deserialize_state(&fbytes);
    assert_eq!(s, Status::Error);
    assert!(a.logs().last().unwrap().message.contains("belongs to FMU"));
}

#[test]
fn model_exchange_interface_reports_states_derivatives_and_indicators() {
    let fmu = plant();
    let mut i = fmu
        .instantiate("me", Interface::ModelExchange, false)
        .unwrap();
    let mut nominal = vec![0.0; 12];
    assert_eq!(i.get_nominals(&mut nominal), Status::Ok);
    assert_eq!(nominal, vec![1.0; 12]);
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    let mut x = vec![0.0; 12];
    assert_eq!(i.get_continuous_states(&mut x), Status::Ok);
    assert_eq!(x[2], 1.0);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    assert_eq!(i.new_discrete_states().0, Status::Ok);
    assert_eq!(i.enter_continuous_time_mode(), Status::Ok);
    // A state with velocity: der(x) = vx, and the z acceleration at hover is 0.
    let mut s = x.clone();
    s[6] = 1.5;
    assert_eq!(i.set_continuous_states(&s), Status::Ok);
    let mut dx = vec![0.0; 12];
    assert_eq!(i.get_derivatives(&mut dx), Status::Ok);
    assert_eq!(dx[0], 1.5);
    // Drag: dvx/dt = -A_x vx / m.
    assert!((dx[6] + 0.25 * 1.5 / 0.468).abs() < 1e-12);
    assert!(dx[8].abs() < 1e-9);
    // Ground contact off: the indicator never crosses.
    let mut z = vec![0.0; 1];
    assert_eq!(i.get_event_indicators(&mut z), Status::Ok);
    assert_eq!(z[0], 1.0);
    // Wrong sizes are errors.
    let mut wrong = vec![0.0; 11];
    assert_eq!(i.get_derivatives(&mut wrong), Status::Error);
}

/// The disturbance inputs act as Newton's and Euler's laws say (oracle: a = F/m and
/// dp/dt = τ/Ixx at a level hover at rest, where drag and gyroscopic terms vanish), in Model
/// Exchange for both plant models, and in Co-Simulation (z after 0.5 s of a constant vertical
/// force from hover: z0 + F t²/(2m) minus the drag's share, checked against the closed form
/// with drag).
#[test]
fn force_and_torque_inputs_accelerate_the_vehicle_as_newton_and_euler_say() {
    let fmu = plant();
    let m = start_real(&fmu, "plant.m");
    let ixx = start_real(&fmu, "plant.ixx");
    let az = start_real(&fmu, "plant.az");
    for model in ["paper", "full"] {
        let mut i = me_plant(&fmu, model);
        let f = fmu.vr("force.x").unwrap();
        let tau = fmu.vr("torque.x").unwrap();
        assert_eq!(i.set_real(&[f, tau], &[0.3, 0.01]), Status::Ok);
        let mut dx = vec![0.0; 12];
        assert_eq!(i.get_derivatives(&mut dx), Status::Ok);
        assert!((dx[6] - 0.3 / m).abs() < 1e-12, "{model}: {}", dx[6]);
        assert!((dx[9] - 0.01 / ixx).abs() < 1e-12, "{model}: {}", dx[9]);
    }
    // CS: a constant upward force F from hover: m v' = F − A_z v, so
    // z(t) = z0 + (F/A_z)(t − τ(1 − e^(−t/τ))) with τ = m/A_z (RK4 at 1 ms: 1e-9).
    let mut c = cs_instance(&fmu);
    let fz = fmu.vr("force.z").unwrap();
    assert_eq!(c.set_real(&[fz], &[0.2]), Status::Ok);
    run(&mut c, 0.0, 0.5, 0.01);
    let s = states(&fmu, &mut c);
    let (t, tau) = (0.5f64, m / az);
    let z = 1.0 + 0.2 / az * (t - tau * (1.0 - (-t / tau).exp()));
    assert!((s[2] - z).abs() < 1e-9, "z = {} vs {z}", s[2]);
}

/// The internal force and torque noise (disturbance.kind other than nominal): off by default,
/// deterministic per (seed, vehicle), a different stream per vehicle, and its settings
/// refused with the field, value and range. That it is the closed loop's noise to the bit is
/// tests/python/test_composition.py's (three plants against QuadFormation's noise case).
#[test]
fn internal_force_noise_is_seeded_per_vehicle_and_its_settings_are_checked() {
    let fmu = plant();
    let run_with = |settings: &[(&str, StartValue)]| {
        let mut e = experiment(&fmu, 0.5);
        e.start_values = settings
            .iter()
            .map(|(n, v)| (n.to_string(), v.clone()))
            .collect();
        simulate_cs(&fmu, &e)
    };
    let kind = |k: &str| ("disturbance.kind", StartValue::String(k.into()));
    let vehicle = |v: i32| ("vehicle", StartValue::Integer(v));
    let nominal = run_with(&[]).unwrap();
    let noise1 = run_with(&[kind("noise"), vehicle(1)]).unwrap();
    let again = run_with(&[kind("noise"), vehicle(1)]).unwrap();
    let noise2 = run_with(&[kind("noise"), vehicle(2)]).unwrap();
    let silent = run_with(&[
        kind("noise"),
        ("disturbance.noise_scale", StartValue::Real(0.0)),
    ])
    .unwrap();
    assert_eq!(noise1.rows, again.rows, "same seed and vehicle");
    assert_ne!(noise1.rows, nominal.rows, "the noise moves the vehicle");
    assert_ne!(noise1.rows, noise2.rows, "each vehicle has its own stream");
    assert_eq!(silent.rows, nominal.rows, "a zero scale is no noise");
    for (setting, message) in [
        (
            ("disturbance.noise_scale", StartValue::Real(-1.0)),
            "disturbance.noise_scale = -1: must be in [0, 1000]",
        ),
        (
            ("disturbance.force.cutoff", StartValue::Real(0.0)),
            "disturbance.force.cutoff = 0: must be in (0, 1e6] Hz",
        ),
        (
            ("vehicle", StartValue::Integer(0)),
            "vehicle = 0: must be >= 1",
        ),
        (
            ("disturbance.kind", StartValue::String("gale".into())),
            "disturbance.kind",
        ),
    ] {
        let err = run_with(&[kind("noise"), setting]).unwrap_err().to_string();
        assert!(err.contains(message), "{message}: {err}");
    }
}
