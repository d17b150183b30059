//! Instance life cycle through the importer: the state machine, illegal calls, logging,
//! many instances, threads, unloading.

mod common;

use std::ffi::CString;

use common::*;
use quadform_fmi_import::{Fmu, Instance, Interface, Status};

fn last_message(i: &Instance) -> String {
    i.logs()
        .last()
        .map(|l| l.message.clone())
        .unwrap_or_default()
}

fn assert_illegal(i: &Instance, status: Status, func: &str) {
    assert_eq!(status, Status::Error, "{func} accepted");
    let m = last_message(i);
    assert!(
        m.starts_with(&format!("{func}: Illegal call sequence")),
        "{func}: logged {m:?}"
    );
}

#[test]
fn illegal_call_sequences_return_error_and_say_so() {
    let fmu = plant();
    let z = fmu.vr("z").unwrap();
    let m = fmu.vr("plant.m").unwrap();
    let mut i = fmu
        .instantiate("seq", Interface::CoSimulation, false)
        .unwrap();
    let mut out = [0.0];
    // Instantiated: no outputs, no steps, no exit.
    let s = i.get_real(&[z], &mut out);
    assert_illegal(&i, s, "fmi2GetReal");
    let s = i.do_step(0.0, 0.01, false);
    assert_illegal(&i, s, "fmi2DoStep");
    let s = i.exit_initialization_mode();
    assert_illegal(&i, s, "fmi2ExitInitializationMode");
    let s = i.terminate();
    assert_illegal(&i, s, "fmi2Terminate");
    assert!(last_message(&i).contains("state Instantiated"));
    // The instance survived the refused calls.
    assert_eq!(i.setup_experiment(None, 0.0, Some(1.0)), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    let s = i.setup_experiment(None, 0.0, None);
    assert_illegal(&i, s, "fmi2SetupExperiment");
    let s = i.enter_initialization_mode();
    assert_illegal(&i, s, "fmi2EnterInitializationMode");
    let s = i.do_step(0.0, 0.01, false);
    assert_illegal(&i, s, "fmi2DoStep");
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    // Model Exchange calls on a Co-Simulation instance.
    let mut x = vec![0.0; 12];
    let s = i.get_derivatives(&mut x);
    assert_eq!(s, Status::Error);
    assert!(last_message(&i).contains("Illegal call sequence"));
    let s = i.enter_event_mode();
    assert_eq!(s, Status::Error);
    // Step checks: communication point and step size, stop time.
    assert_eq!(i.do_step(0.0, 0.5, false), Status::Ok);
    let mut j = fmu
        .instantiate("seq2", Interface::CoSimulation, false)
        .unwrap();
    assert_eq!(j.setup_experiment(None, 0.0, Some(1.0)), Status::Ok);
    assert_eq!(j.enter_initialization_mode(), Status::Ok);
    assert_eq!(j.exit_initialization_mode(), Status::Ok);
    assert_eq!(j.do_step(0.25, 0.01, false), Status::Error);
    assert!(last_message(&j).contains("currentCommunicationPoint = 0.25"));
    // After an error only reset/free/get help: the instance is in the Error state.
    let s = j.do_step(0.0, 0.01, false);
    assert_illegal(&j, s, "fmi2DoStep");
    assert_eq!(j.reset(), Status::Ok);
    assert_eq!(j.enter_initialization_mode(), Status::Ok);
    assert_eq!(j.exit_initialization_mode(), Status::Ok);
    assert_eq!(j.do_step(0.0, -0.01, false), Status::Error);
    assert_eq!(
        i.do_step(0.5, 0.6, false),
        Status::Error,
        "passes stopTime = 1"
    );
    assert!(last_message(&i).contains("stopTime"));
    // Terminated: no more steps, but values can be read.
    let mut k = fmu
        .instantiate("seq3", Interface::CoSimulation, false)
        .unwrap();
    assert_eq!(k.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(k.enter_initialization_mode(), Status::Ok);
    assert_eq!(k.exit_initialization_mode(), Status::Ok);
    assert_eq!(k.terminate(), Status::Ok);
    let s = k.do_step(0.0, 0.01, false);
    assert_illegal(&k, s, "fmi2DoStep");
    assert_eq!(k.get_real(&[z, m], &mut [0.0, 0.0]), Status::Ok);
    let s = k.terminate();
    assert_illegal(&k, s, "fmi2Terminate");
}

#[test]
fn model_exchange_state_machine() {
    let fmu = plant();
    let mut i = fmu
        .instantiate("me", Interface::ModelExchange, false)
        .unwrap();
    let s = i.set_time(0.0);
    assert_illegal(&i, s, "fmi2SetTime");
    let s = i.do_step(0.0, 0.1, false);
    assert_eq!(s, Status::Error, "fmi2DoStep on Model Exchange");
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    // Event mode: states may not be set until continuous-time mode.
    let x = vec![0.0; 12];
    let s = i.set_continuous_states(&x);
    assert_illegal(&i, s, "fmi2SetContinuousStates");
    let (s, _, _) = i.completed_integrator_step();
    assert_illegal(&i, s, "fmi2CompletedIntegratorStep");
    assert_eq!(i.new_discrete_states().0, Status::Ok);
    assert_eq!(i.enter_continuous_time_mode(), Status::Ok);
    let (s, _) = i.new_discrete_states();
    assert_illegal(&i, s, "fmi2NewDiscreteStates");
    assert_eq!(i.set_continuous_states(&x), Status::Ok);
    assert_eq!(i.completed_integrator_step(), (Status::Ok, false, false));
    assert_eq!(i.enter_event_mode(), Status::Ok);
    assert_eq!(i.terminate(), Status::Ok);
    // QuadFormation has no Model Exchange interface.
    let f = formation();
    let api = f.api(Interface::CoSimulation).unwrap();
    let r = Instance::new(
        api,
        "f",
        Interface::ModelExchange,
        &f.description.guid,
        Some(&f.resource_uri()),
        false,
    );
    match r {
        Err(e) => assert!(e.to_string().contains("Co-Simulation FMU"), "{e}"),
        Ok(_) => panic!("QuadFormation instantiated as ME"),
    }
}

/// QuadFormation has no Model Exchange: its ME functions are refused as such, whatever size
/// is asked for (they used to be checked against QuadPlant's 12 states first), and the
/// instance goes on.
#[test]
fn co_simulation_fmu_refuses_model_exchange_calls_whatever_the_size() {
    let fmu = formation();
    let mut i = fmu
        .instantiate("cs", Interface::CoSimulation, false)
        .unwrap();
    for n in [0, 1, 12] {
        let mut v = vec![0.0; n];
        let s = i.get_derivatives(&mut v);
        assert_illegal(&i, s, "fmi2GetDerivatives");
        let s = i.get_continuous_states(&mut v);
        assert_illegal(&i, s, "fmi2GetContinuousStates");
        let s = i.get_nominals(&mut v);
        assert_illegal(&i, s, "fmi2GetNominalsOfContinuousStates");
        let s = i.get_event_indicators(&mut v);
        assert_illegal(&i, s, "fmi2GetEventIndicators");
        let s = i.set_continuous_states(&v);
        assert_illegal(&i, s, "fmi2SetContinuousStates");
        assert!(last_message(&i).contains("QuadFormation was instantiated for Co-Simulation"));
    }
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    assert_eq!(i.do_step(0.0, 0.01, false), Status::Ok);
}

#[test]
fn unsupported_functions_return_error_with_a_reason() {
    let fmu = plant();
    let mut i = fmu
        .instantiate("u", Interface::CoSimulation, false)
        .unwrap();
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    let (api, c) = i.raw();
    let vr = [0u32];
    let order = [1i32];
    let v = [0.0f64];
    let mut out = [0.0f64];
    let st =
        unsafe { (api.fmi2SetRealInputDerivatives)(c, vr.as_ptr(), 1, order.as_ptr(), v.as_ptr()) };
    assert_eq!(Status::from_raw(st), Status::Error);
    assert!(last_message(&i).contains("canInterpolateInputs = false"));
    let st = unsafe {
        (api.fmi2GetRealOutputDerivatives)(c, vr.as_ptr(), 1, order.as_ptr(), out.as_mut_ptr())
    };
    assert_eq!(Status::from_raw(st), Status::Error);
    assert!(last_message(&i).contains("maxOutputDerivativeOrder = 0"));
    let st = unsafe {
        (api.fmi2GetDirectionalDerivative)(
            c,
            vr.as_ptr(),
            1,
            vr.as_ptr(),
            1,
            v.as_ptr(),
            out.as_mut_ptr(),
        )
    };
    assert_eq!(Status::from_raw(st), Status::Error);
    assert!(last_message(&i).contains("providesDirectionalDerivative = false"));
    let st = unsafe { (api.fmi2CancelStep)(c) };
    assert_eq!(Status::from_raw(st), Status::Error);
    assert!(last_message(&i).contains("synchronous"));
    // Status kinds that do not apply give fmi2Discard (FMI 2.0 §4.2.3).
    let mut s = 0i32;
    let st = unsafe { (api.fmi2GetStatus)(c, 0, &mut s) };
    assert_eq!(Status::from_raw(st), Status::Discard);
    let (st, t) = i.real_status(2);
    assert_eq!((st, t), (Status::Ok, 0.0));
    let (st, terminated) = i.boolean_status(3);
    assert_eq!((st, terminated), (Status::Ok, false));
    // None of the refused calls broke the instance.
    assert_eq!(i.do_step(0.0, 0.01, false), Status::Ok);
}

#[test]
fn null_arguments_and_free_in_any_state() {
    let fmu = plant();
    let api = fmu.api(Interface::CoSimulation).unwrap();
    unsafe {
        (api.fmi2FreeInstance)(std::ptr::null_mut());
        assert_eq!(
            Status::from_raw((api.fmi2DoStep)(std::ptr::null_mut(), 0.0, 0.1, 0)),
            Status::Error
        );
        assert_eq!(
            Status::from_raw((api.fmi2Reset)(std::ptr::null_mut())),
            Status::Error
        );
        let g = CString::new(fmu.description.guid.clone()).unwrap();
        let n = CString::new("x").unwrap();
        let c = (api.fmi2Instantiate)(
            n.as_ptr(),
            1,
            g.as_ptr(),
            std::ptr::null(),
            std::ptr::null(),
            0,
            0,
        );
        assert!(c.is_null(), "NULL callbacks accepted");
    }
    let mut i = fmu
        .instantiate("n", Interface::CoSimulation, false)
        .unwrap();
    let (a, c) = i.raw();
    let st = unsafe { (a.fmi2GetReal)(c, std::ptr::null(), 3, std::ptr::null_mut()) };
    assert_eq!(Status::from_raw(st), Status::Error);
    assert!(last_message(&i).contains("NULL"));
    // Free in every state: Instantiated, InitializationMode, StepComplete, Error, Terminated.
    drop(
        fmu.instantiate("a", Interface::CoSimulation, false)
            .unwrap(),
    );
    let mut b = fmu
        .instantiate("b", Interface::CoSimulation, false)
        .unwrap();
    assert_eq!(b.enter_initialization_mode(), Status::Ok);
    drop(b);
    let mut s = fmu
        .instantiate("s", Interface::CoSimulation, false)
        .unwrap();
    assert_eq!(s.enter_initialization_mode(), Status::Ok);
    assert_eq!(s.exit_initialization_mode(), Status::Ok);
    assert_eq!(s.do_step(0.0, 0.01, false), Status::Ok);
    drop(s);
    assert_eq!(i.reset(), Status::Ok);
    drop(i);
}

#[test]
fn instantiate_checks_guid_type_and_name() {
    let fmu = plant();
    let api = fmu.api(Interface::CoSimulation).unwrap();
    let uri = fmu.resource_uri();
    let bad = Instance::new(
        api.clone(),
        "g",
        Interface::CoSimulation,
        "{00000000-0000-0000-0000-000000000000}",
        Some(&uri),
        false,
    );
    let e = bad.err().unwrap().to_string();
    assert!(e.contains("matches none of QuadPlant"), "{e}");
    let empty = Instance::new(
        api.clone(),
        "",
        Interface::CoSimulation,
        &fmu.description.guid,
        Some(&uri),
        false,
    );
    assert!(empty.is_err());
    // Without resources it is refused: its start values live there (design §10.1).
    let nores = Instance::new(
        api,
        "nores",
        Interface::CoSimulation,
        &fmu.description.guid,
        None,
        false,
    );
    let e = nores
        .err()
        .expect("instantiated without resources")
        .to_string();
    assert!(e.contains("fmuResourceLocation is NULL"), "{e}");
}

#[test]
fn logger_uses_percent_s_and_respects_categories() {
    let fmu = plant();
    let mut i = fmu
        .instantiate("log", Interface::CoSimulation, false)
        .unwrap();
    assert!(i.logs().is_empty(), "logging off: nothing but errors");
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    assert!(i.logs().is_empty());
    // Unknown categories are refused, declared ones accepted.
    assert_eq!(
        i.set_debug_logging(true, &["logNoSuchThing"]),
        Status::Error
    );
    assert!(last_message(&i).contains("unknown log category"));
    let mut i = fmu
        .instantiate("log2", Interface::CoSimulation, false)
        .unwrap();
    for c in &fmu.description.log_categories {
        assert_eq!(i.set_debug_logging(false, &[c.as_str()]), Status::Ok, "{c}");
    }
    assert_eq!(i.set_debug_logging(true, &["logCalls"]), Status::Ok);
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    let logs = i.logs();
    let rec = logs.last().unwrap();
    assert_eq!(rec.format, "%s");
    assert_eq!(rec.category, "logCalls");
    assert_eq!(rec.instance, "log2");
    assert!(rec.message.starts_with("fmi2SetupExperiment("));
    // Events are still off; errors always come through.
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    assert!(i.logs().iter().all(|l| l.category != "logEvents"));
    assert_eq!(i.set_debug_logging(false, &[]), Status::Ok);
    i.clear_logs();
    assert_eq!(i.do_step(5.0, 0.01, false), Status::Error);
    let logs = i.logs();
    assert_eq!(logs.len(), 1);
    assert_eq!(
        (
            logs[0].status,
            logs[0].category.as_str(),
            logs[0].format.as_str()
        ),
        (Status::Error, "logStatusError", "%s")
    );
}

#[test]
fn a_thousand_instantiate_free_cycles() {
    let plant = plant();
    let formation = formation();
    let z = plant.vr("z").unwrap();
    for k in 0..1000 {
        let fmu = if k % 2 == 0 { &plant } else { &formation };
        let mut i = fmu
            .instantiate(&format!("cycle{k}"), Interface::CoSimulation, false)
            .unwrap();
        if k % 100 == 0 {
            assert_eq!(i.enter_initialization_mode(), Status::Ok);
            assert_eq!(i.exit_initialization_mode(), Status::Ok);
            assert_eq!(i.do_step(0.0, 0.01, true), Status::Ok);
            if k % 2 == 0 {
                let mut out = [0.0];
                assert_eq!(i.get_real(&[z], &mut out), Status::Ok);
                assert!((out[0] - 1.0).abs() < 1e-12);
            }
        }
    }
}

/// Mapped files of this process containing `needle`.
fn mapped(needle: &str) -> bool {
    std::fs::read_to_string("/proc/self/maps")
        .map(|m| m.lines().any(|l| l.contains(needle)))
        .unwrap_or(false)
}

#[test]
fn library_unloads_right_after_free_and_loads_again() {
    // A private unpacked copy: nothing else in this process maps its .so.
    let fmu = Fmu::open(&plant_path()).unwrap();
    let so = fmu.binary_path(Interface::CoSimulation).unwrap();
    let so = so.to_string_lossy().to_string();
    for round in 0..3 {
        {
            let mut i = fmu
                .instantiate("dl", Interface::CoSimulation, true)
                .unwrap();
            assert_eq!(i.enter_initialization_mode(), Status::Ok);
            assert_eq!(i.exit_initialization_mode(), Status::Ok);
            assert_eq!(i.do_step(0.0, 0.1, false), Status::Ok);
            let (_, st) = i.get_state();
            assert_eq!(i.free_state(st.unwrap()), Status::Ok);
            assert!(mapped(&so), "round {round}: loaded");
        }
        assert!(fmu.unload(), "no instance holds the library");
        // dlclose really unmapped it: no thread-local destructors or threads pin it.
        assert!(!mapped(&so), "round {round}: still mapped after dlclose");
    }
}

#[test]
fn four_instances_in_four_threads_give_identical_outputs() {
    let fmu = formation();
    let names = ["uav1.z", "uav2.x", "uav3.y", "mse.z", "uav2.gain.z.kp"];
    let vrs: Vec<u32> = names.iter().map(|n| fmu.vr(n).unwrap()).collect();
    let seed = fmu.vr("seed").unwrap();
    let kind = fmu.vr("disturbance.kind").unwrap();
    let results: Vec<Vec<f64>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..4)
            .map(|k| {
                let fmu = &fmu;
                let vrs = &vrs;
                s.spawn(move || {
                    let mut i = fmu
                        .instantiate(&format!("thread{k}"), Interface::CoSimulation, false)
                        .unwrap();
                    assert_eq!(i.set_integer(&[seed], &[7]), Status::Ok);
                    assert_eq!(i.set_string(&[kind], &["wind"]), Status::Ok);
                    assert_eq!(i.setup_experiment(None, 0.0, Some(5.0)), Status::Ok);
                    assert_eq!(i.enter_initialization_mode(), Status::Ok);
                    assert_eq!(i.exit_initialization_mode(), Status::Ok);
                    let mut all = Vec::new();
                    let mut out = vec![0.0; vrs.len()];
                    for n in 0..500 {
                        assert_eq!(i.do_step(n as f64 * 0.01, 0.01, true), Status::Ok);
                        assert_eq!(i.get_real(vrs, &mut out), Status::Ok);
                        all.extend_from_slice(&out);
                    }
                    all
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for r in &results[1..] {
        assert_eq!(r, &results[0]);
    }
    assert!(results[0].iter().all(|v| v.is_finite()));
}
