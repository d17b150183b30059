//! Cost of one 10 ms communication step through the exported FMI functions (the same code the
//! .so runs): fmi2DoStep plus fmi2GetReal of every output, as fmpy does per step.
//! QuadFormation in the default configuration (3 vehicles, fuzzy, nominal), QuadPlant CS,
//! and the bare `Simulation::step_to` for comparison.

use std::ffi::{c_char, c_int, c_void, CString};

use criterion::{criterion_group, criterion_main, Criterion};
use quadform_fmu::ffi::{Fmi2CallbackFunctions, Fmi2Component, Fmi2Status};
use quadform_fmu::fmi2::*;
use quadform_fmu::models::{formation, plant};
use quadform_fmu::variables::{Causality, VariableTable};
use quadform_model::{Scenario, Simulation};

unsafe extern "C" fn quiet_logger(
    _env: *mut c_void,
    _name: *const c_char,
    _status: c_int,
    _category: *const c_char,
    _format: *const c_char,
    _arg: *const c_char,
) {
}

/// A resources directory holding `start` as start.toml (every FMU of the library has one,
/// design §10.1); returns its file URI.
fn resources(name: &str, start: &str) -> CString {
    let dir = std::env::temp_dir().join(format!(
        "quadform-fmu-bench-{}-{name}/resources",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("start.toml"), start).unwrap();
    CString::new(quadform_fmi_import::file_uri(&dir)).unwrap()
}

fn instantiate(table: &VariableTable, start: &str) -> Fmi2Component {
    let guid = CString::new(table.guid()).unwrap();
    let uri = resources(table.info.name, start);
    let name = CString::new("bench").unwrap();
    // SAFETY: the logger ignores its arguments, so the fixed signature is harmless.
    let logger = unsafe {
        std::mem::transmute::<
            unsafe extern "C" fn(
                *mut c_void,
                *const c_char,
                c_int,
                *const c_char,
                *const c_char,
                *const c_char,
            ),
            unsafe extern "C" fn(
                *mut c_void,
                *const c_char,
                c_int,
                *const c_char,
                *const c_char,
                ...
            ),
        >(quiet_logger)
    };
    let cb = Fmi2CallbackFunctions {
        logger: Some(logger),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    };
    unsafe {
        let c = fmi2Instantiate(name.as_ptr(), 1, guid.as_ptr(), uri.as_ptr(), &cb, 0, 0);
        assert!(!c.is_null());
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), Fmi2Status::Ok);
        assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::Ok);
        assert_eq!(fmi2ExitInitializationMode(c), Fmi2Status::Ok);
        c
    }
}

fn outputs(table: &VariableTable) -> Vec<u32> {
    (0..table.vars.len() as u32)
        .filter(|&i| table.vars[i as usize].causality == Causality::Output)
        .collect()
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("fmu_10ms_step");
    let canonical = formation::canonical_scenario(3);
    let plant_table = plant::default_table();
    for (label, table, start) in [
        (
            "QuadFormation_default",
            formation::table(3, &Scenario::default()).unwrap(),
            formation::start_toml_of(&canonical, "the benchmark"),
        ),
        (
            "QuadPlant_cs",
            plant_table.clone(),
            plant::variables::start_toml(&plant_table).unwrap(),
        ),
    ] {
        let comp = instantiate(&table, &start);
        let vrs = outputs(&table);
        let mut out = vec![0.0; vrs.len()];
        let mut t = 0.0;
        let mut n: u64 = 0;
        g.bench_function(label, |b| {
            b.iter(|| unsafe {
                let s = fmi2DoStep(comp, t, 0.01, 1);
                debug_assert_eq!(s, Fmi2Status::Ok);
                n += 1;
                t = n as f64 * 0.01;
                fmi2GetReal(comp, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
            })
        });
        g.bench_function(format!("{label}_GetReal_all_outputs"), |b| {
            b.iter(|| unsafe { fmi2GetReal(comp, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) })
        });
        unsafe { fmi2FreeInstance(comp) };
    }
    // The FMU's own start values (the default preset), so the two rows compare like for like.
    let mut sim = Simulation::new(&canonical).unwrap();
    let mut n: u64 = 0;
    g.bench_function("Simulation_step_to_baseline", |b| {
        b.iter(|| {
            n += 1;
            sim.step_to(n as f64 * 0.01).unwrap();
        })
    });
    g.finish();
    let _ = std::fs::remove_dir_all(std::env::temp_dir().join(format!(
        "quadform-fmu-bench-{}-QuadFormation",
        std::process::id()
    )));
    let _ = std::fs::remove_dir_all(std::env::temp_dir().join(format!(
        "quadform-fmu-bench-{}-QuadPlant",
        std::process::id()
    )));
}

criterion_group!(benches, bench);
criterion_main!(benches);
