//! Structure-aware fuzzing of FMU states (design §10.4): a real state is decoded with the
//! crate's own decoder, one or two of its fields are changed through a serde tree (lengths,
//! indices, NaN and infinities, huge numbers, counters, enum variants, private fields of the
//! metrics recorder and the disturbance processes included), re-encoded with the crate's own
//! encoder (so the header and checksum are valid) and fed to fmi2DeSerializeFMUstate and
//! fmi2SetFMUstate; a state the instance accepts is then stepped and read. The library must
//! answer fmi2OK or fmi2Error (fmi2Discard for a step that diverges), and its panic guard
//! must never have caught anything.
//!
//! `QUADFORM_FUZZ_MUTATIONS` sets the number of mutated states (default 10^4, split over the
//! five starting states). A long run, in release:
//!
//! ```text
//! QUADFORM_FUZZ_MUTATIONS=100000 cargo test --release -p quadform-fmu --test state_fuzz -- --nocapture
//! ```

#[path = "common/direct.rs"]
mod direct;
#[path = "common/tree.rs"]
mod tree;

use std::cell::Cell;
use std::ffi::CString;
use std::sync::Once;
use std::time::Instant;

use direct::*;
use quadform_fmu::ffi::*;
use quadform_fmu::fmi2::*;
use quadform_fmu::instance::fmu_state::{SavedInstance, SavedModel};
use quadform_fmu::models::controller::ControllerState;
use quadform_fmu::models::plant::QuadPlant;
use quadform_fmu::models::wind::WindState;
use quadform_fmu::state;
use quadform_fmu::variables::VarType;
use quadform_model::sim::Snapshot;
use serde::de::DeserializeOwned;
use serde::Serialize;
use tree::{Body, Value};

thread_local! {
    static PANICS: Cell<usize> = const { Cell::new(0) };
}

/// Counts panics on this thread (the guard catches them; the count shows it had to).
fn count_panics() {
    static HOOK: Once = Once::new();
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            PANICS.with(|p| p.set(p.get() + 1));
            previous(info);
        }));
    });
}

/// Which model state a starting state holds.
#[derive(Clone, Copy)]
enum Kind {
    Formation,
    Plant,
    Controller,
    Wind,
}

/// One starting point: a live instance, its saved state, decoded.
struct Base {
    label: &'static str,
    kind: Kind,
    model: &'static Model,
    c: Fmi2Component,
    /// The live FMU state the instance returns to after every trial.
    good: Fmi2FmuState,
    saved: SavedInstance,
    /// The model snapshot and the instance fields as trees, with every node's path.
    snapshot: Value,
    snapshot_paths: Vec<(Vec<usize>, String)>,
    fields: Value,
    field_paths: Vec<(Vec<usize>, String)>,
    interface: i32,
}

/// Outcome counts of one fuzz run.
#[derive(Default, Debug)]
struct Tally {
    mutations: usize,
    not_representable: usize,
    refused_on_load: usize,
    refused_on_set: usize,
    accepted: usize,
    stepped_ok: usize,
    stepped_discard: usize,
    stepped_error: usize,
}

fn real_vrs(m: &Model) -> Vec<u32> {
    (0..m.table.vars.len() as u32)
        .filter(|&i| m.table.vars[i as usize].ty == VarType::Real)
        .collect()
}

/// The instance's current state, serialised and decoded with the crate's own decoder.
unsafe fn capture(m: &Model, c: Fmi2Component) -> (Fmi2FmuState, SavedInstance) {
    let mut s: Fmi2FmuState = std::ptr::null_mut();
    assert_eq!(fmi2GetFMUstate(c, &mut s), Fmi2Status::Ok);
    let mut n = 0usize;
    assert_eq!(fmi2SerializedFMUstateSize(c, s, &mut n), Fmi2Status::Ok);
    let mut bytes = vec![0u8; n];
    assert_eq!(
        fmi2SerializeFMUstate(c, s, bytes.as_mut_ptr() as *mut Fmi2Byte, n),
        Fmi2Status::Ok
    );
    let saved = state::deserialize(&bytes, m.guid.to_str().unwrap()).unwrap();
    (s, saved)
}

fn snapshot_tree(kind: Kind, saved: &SavedInstance) -> Value {
    let snap = &saved.model_state.as_ref().expect("a built model").snapshot;
    match kind {
        Kind::Formation => tree::to_value(snap.as_any().downcast_ref::<Snapshot>().unwrap()),
        Kind::Plant => tree::to_value(snap.as_any().downcast_ref::<QuadPlant>().unwrap()),
        Kind::Controller => {
            tree::to_value(snap.as_any().downcast_ref::<ControllerState>().unwrap())
        }
        Kind::Wind => tree::to_value(snap.as_any().downcast_ref::<WindState>().unwrap()),
    }
    .unwrap()
}

unsafe fn base(
    label: &'static str,
    kind: Kind,
    host: &Host,
    interface: i32,
    prepare: impl FnOnce(&Model, Fmi2Component),
) -> Base {
    let model = match kind {
        Kind::Formation => formation_model(),
        Kind::Plant => plant_model(),
        Kind::Controller => controller_model(),
        Kind::Wind => wind_model(),
    };
    let c = instantiate(model, host, interface);
    assert!(!c.is_null(), "{}", host.last());
    prepare(model, c);
    let (good, saved) = capture(model, c);
    let snapshot = snapshot_tree(kind, &saved);
    let fields = tree::to_value(&saved).unwrap();
    Base {
        label,
        kind,
        model,
        c,
        good,
        snapshot_paths: snapshot.paths(),
        snapshot,
        field_paths: fields.paths(),
        fields,
        saved,
        interface,
    }
}

/// Changes the node at `path` in one of the ways a corrupt or crafted state would.
fn mutate(v: &mut Value, rng: &mut Rng) {
    const REALS: [f64; 16] = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        1e300,
        -1e300,
        1e12,
        -1e12,
        0.0,
        -0.0,
        -1.0,
        1.0,
        0.5,
        1e-300,
        f64::MIN_POSITIVE,
        f64::MAX,
        123.0,
    ];
    match v {
        Value::F64(x) => {
            *x = match rng.below(4) {
                0 | 1 => *rng.pick(&REALS),
                2 => *x * (1.0 + (rng.unit() - 0.5) * 1e-3) + (rng.unit() - 0.5),
                _ => -*x * 10f64.powi(rng.below(40) as i32 - 10),
            }
        }
        Value::F32(x) => *x = *rng.pick(&REALS) as f32,
        Value::U64(x) => {
            *x = match rng.below(8) {
                0 => 0,
                1 => x.wrapping_add(1),
                2 => x.wrapping_sub(1),
                3 => 123,
                4 => u64::MAX,
                5 => 1 << 53,
                6 => x.wrapping_mul(1000),
                _ => rng.next() % 1_000_000,
            }
        }
        Value::I64(x) => {
            *x = match rng.below(6) {
                0 => 0,
                1 => x.wrapping_add(1),
                2 => x.wrapping_sub(1),
                3 => i64::MIN,
                4 => i64::MAX,
                _ => (rng.next() % 2000) as i64 - 1000,
            }
        }
        Value::U128(x) => *x = if rng.chance(0.5) { u128::MAX } else { 0 },
        Value::I128(x) => *x = -*x - 1,
        Value::Bool(b) => *b = !*b,
        Value::Str(s) => {
            *s = rng
                .pick(&["", "paper", "full", "x", "\u{1F681}", "nan"])
                .to_string()
        }
        Value::Seq(items) => {
            let n = items.len();
            match rng.below(5) {
                0 if n > 0 => {
                    items.remove(rng.below(n));
                }
                1 if n > 0 => {
                    let e = items[rng.below(n)].clone();
                    items.insert(rng.below(n + 1), e);
                }
                2 => items.clear(),
                3 if n > 1 => items.swap(rng.below(n), rng.below(n)),
                _ if n > 0 => {
                    let e = items[n - 1].clone();
                    for _ in 0..1 + rng.below(200) {
                        items.push(e.clone());
                    }
                }
                _ => {}
            }
        }
        Value::Option(o) if o.is_some() => *o = None,
        Value::Variant { index, body, .. } => {
            *index = match rng.below(3) {
                0 => index.wrapping_add(1),
                1 => index.wrapping_sub(1),
                _ => 7,
            };
            if rng.chance(0.3) {
                *body = Body::Unit;
            }
        }
        _ => {}
    }
}

/// One mutated copy of a tree: one or two nodes changed, chosen uniformly among `paths`.
fn mutated(tree: &Value, paths: &[(Vec<usize>, String)], rng: &mut Rng) -> (Value, String) {
    let mut v = tree.clone();
    let mut what = Vec::new();
    for _ in 0..1 + usize::from(rng.chance(0.25)) {
        let (path, name) = &paths[rng.below(paths.len())];
        // The tree may have changed shape under a previous mutation: skip a path gone.
        let reachable = v.get(path).is_some();
        if reachable {
            mutate(v.at_mut(path), rng);
        }
        if reachable {
            what.push(name.clone());
        }
    }
    (v, what.join(" + "))
}

fn rebuild<T: DeserializeOwned + Serialize>(v: Value) -> Option<T> {
    tree::from_value(v).ok()
}

/// Feeds `saved` to the instance as serialised bytes; steps and reads what it accepts.
unsafe fn trial(b: &Base, saved: &SavedInstance, rng: &mut Rng, t: &mut Tally, what: &str) {
    let guid = b.model.guid.to_str().unwrap();
    let Ok(bytes) = state::serialize(saved, guid) else {
        t.not_representable += 1;
        return;
    };
    let c = b.c;
    let mut s: Fmi2FmuState = std::ptr::null_mut();
    let st = fmi2DeSerializeFMUstate(c, bytes.as_ptr() as *const Fmi2Byte, bytes.len(), &mut s);
    assert!(
        matches!(st, Fmi2Status::Ok | Fmi2Status::Error),
        "{}: {what}: fmi2DeSerializeFMUstate returned {st:?}",
        b.label
    );
    if st != Fmi2Status::Ok {
        t.refused_on_load += 1;
        assert!(s.is_null());
        assert_eq!(fmi2SetFMUstate(c, b.good), Fmi2Status::Ok);
        return;
    }
    let st = fmi2SetFMUstate(c, s);
    assert!(
        matches!(st, Fmi2Status::Ok | Fmi2Status::Error),
        "{}: {what}: fmi2SetFMUstate returned {st:?}",
        b.label
    );
    if st == Fmi2Status::Ok {
        t.accepted += 1;
        exercise(b, saved, rng, t, what);
    } else {
        t.refused_on_set += 1;
    }
    assert_eq!(fmi2FreeFMUstate(c, &mut s), Fmi2Status::Ok);
    assert!(s.is_null());
    assert_eq!(
        fmi2SetFMUstate(c, b.good),
        Fmi2Status::Ok,
        "{}: the starting state no longer loads after {what}",
        b.label
    );
}

/// The importer time the accepted state says the instance is at.
fn state_time(b: &Base, saved: &SavedInstance) -> f64 {
    let snap = &saved.model_state.as_ref().unwrap().snapshot;
    match b.kind {
        Kind::Formation => {
            let s = snap.as_any().downcast_ref::<Snapshot>().unwrap();
            saved.start_time + s.k as f64 * 1e-3 + s.t_off
        }
        Kind::Plant => {
            let p = snap.as_any().downcast_ref::<QuadPlant>().unwrap();
            if b.interface == FMI2_CO_SIMULATION {
                p.cs_time()
            } else {
                p.me_time
            }
        }
        Kind::Controller => {
            snap.as_any()
                .downcast_ref::<ControllerState>()
                .unwrap()
                .time
        }
        Kind::Wind => {
            let w = snap.as_any().downcast_ref::<WindState>().unwrap();
            saved.start_time + w.k as f64 * 1e-3
        }
    }
}

/// What an importer does next with an accepted state: step (or integrate), read everything,
/// save it again.
unsafe fn exercise(b: &Base, saved: &SavedInstance, rng: &mut Rng, t: &mut Tally, what: &str) {
    let c = b.c;
    let ok_or_error = |f: &str, st: Fmi2Status| {
        assert!(
            matches!(st, Fmi2Status::Ok | Fmi2Status::Error),
            "{}: {what}: {f} returned {st:?}",
            b.label
        )
    };
    let now = state_time(b, saved);
    if b.interface == FMI2_CO_SIMULATION {
        let h = match b.kind {
            // Divisors of the controller's ctrl.period (2 ms) and the wind's sim.dt (1 ms),
            // and a step each refuses.
            Kind::Controller => *rng.pick(&[0.002, 0.001, 0.0105]),
            Kind::Wind => *rng.pick(&[0.001, 0.001, 0.002]),
            _ => *rng.pick(&[0.01, 0.0105, 0.2]),
        };
        let st = fmi2DoStep(c, now, h, FMI2_TRUE);
        match st {
            Fmi2Status::Ok => t.stepped_ok += 1,
            Fmi2Status::Discard => t.stepped_discard += 1,
            Fmi2Status::Error => t.stepped_error += 1,
            other => panic!("{}: {what}: fmi2DoStep returned {other:?}", b.label),
        }
    } else {
        let mut x = [0.0; 12];
        let mut dx = [0.0; 12];
        let mut z = [0.0; 1];
        let mut info = std::mem::zeroed::<Fmi2EventInfo>();
        ok_or_error("fmi2NewDiscreteStates", fmi2NewDiscreteStates(c, &mut info));
        ok_or_error(
            "fmi2EnterContinuousTimeMode",
            fmi2EnterContinuousTimeMode(c),
        );
        ok_or_error("fmi2SetTime", fmi2SetTime(c, now + 0.01));
        ok_or_error(
            "fmi2GetContinuousStates",
            fmi2GetContinuousStates(c, x.as_mut_ptr(), 12),
        );
        ok_or_error(
            "fmi2GetDerivatives",
            fmi2GetDerivatives(c, dx.as_mut_ptr(), 12),
        );
        ok_or_error(
            "fmi2GetEventIndicators",
            fmi2GetEventIndicators(c, z.as_mut_ptr(), 1),
        );
        for (xi, di) in x.iter_mut().zip(&dx) {
            *xi += 0.01 * di;
        }
        ok_or_error(
            "fmi2SetContinuousStates",
            fmi2SetContinuousStates(c, x.as_ptr(), 12),
        );
        let (mut e, mut term) = (0, 0);
        ok_or_error(
            "fmi2CompletedIntegratorStep",
            fmi2CompletedIntegratorStep(c, FMI2_TRUE, &mut e, &mut term),
        );
        ok_or_error("fmi2EnterEventMode", fmi2EnterEventMode(c));
        ok_or_error("fmi2NewDiscreteStates", fmi2NewDiscreteStates(c, &mut info));
    }
    let vrs = real_vrs(b.model);
    let mut out = vec![0.0; vrs.len()];
    ok_or_error(
        "fmi2GetReal",
        fmi2GetReal(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()),
    );
    // An accepted state can be saved and serialised again.
    let mut again: Fmi2FmuState = std::ptr::null_mut();
    assert_eq!(fmi2GetFMUstate(c, &mut again), Fmi2Status::Ok, "{what}");
    let mut n = 0usize;
    assert_eq!(fmi2SerializedFMUstateSize(c, again, &mut n), Fmi2Status::Ok);
    let mut bytes = vec![0u8; n];
    assert_eq!(
        fmi2SerializeFMUstate(c, again, bytes.as_mut_ptr() as *mut Fmi2Byte, n),
        Fmi2Status::Ok
    );
    assert_eq!(fmi2FreeFMUstate(c, &mut again), Fmi2Status::Ok);
}

/// Runs `n` mutations on a starting state.
unsafe fn fuzz(b: &Base, n: usize, seed: u64, t: &mut Tally) {
    let mut rng = Rng(seed);
    for _ in 0..n {
        t.mutations += 1;
        let mut saved = b.saved.clone();
        let what;
        if rng.chance(0.8) {
            // The model snapshot: the recorder, the processes, the vehicles, the counters.
            let (v, w) = mutated(&b.snapshot, &b.snapshot_paths, &mut rng);
            what = format!("snapshot {w}");
            let snapshot: Option<Box<dyn quadform_fmu::runtime::ModelSnapshot>> = match b.kind {
                Kind::Formation => rebuild::<Snapshot>(v).map(|s| Box::new(s) as _),
                Kind::Plant => rebuild::<QuadPlant>(v).map(|s| Box::new(s) as _),
                Kind::Controller => rebuild::<ControllerState>(v).map(|s| Box::new(s) as _),
                Kind::Wind => rebuild::<WindState>(v).map(|s| Box::new(s) as _),
            };
            let Some(snapshot) = snapshot else {
                t.not_representable += 1;
                continue;
            };
            let model = saved.model_state.as_ref().unwrap().model;
            saved.model_state = Some(SavedModel { model, snapshot });
        } else {
            // The instance fields: phase, values, which were set, times, flags.
            let (v, w) = mutated(&b.fields, &b.field_paths, &mut rng);
            what = format!("instance {w}");
            let Some(mut fields) = rebuild::<SavedInstance>(v) else {
                t.not_representable += 1;
                continue;
            };
            fields.model_state = saved.model_state.take();
            saved = fields;
        }
        trial(b, &saved, &mut rng, t, &what);
    }
}

fn run(bases: &[Base], total: usize, host: &Host) {
    count_panics();
    let start = Instant::now();
    let mut t = Tally::default();
    let per = total.div_ceil(bases.len()).max(1);
    for (k, b) in bases.iter().enumerate() {
        // SAFETY: the instance and its good state are live.
        unsafe { fuzz(b, per, 0x5EED_0000 + k as u64, &mut t) };
    }
    let elapsed = start.elapsed();
    eprintln!(
        "{} mutated states in {:.2} s: {t:?}",
        t.mutations,
        elapsed.as_secs_f64()
    );
    let caught = host.panics();
    assert!(
        caught.is_empty(),
        "the panic guard caught {}: {:?}",
        caught.len(),
        &caught[..caught.len().min(5)]
    );
    assert_eq!(PANICS.with(|p| p.get()), 0, "panics on the fuzzing thread");
    // Crafted states are refused, and some reach the model and run.
    assert!(
        t.refused_on_load + t.refused_on_set > 0 && t.accepted > 0,
        "{t:?}"
    );
    for b in bases {
        // SAFETY: live instances, freed once.
        unsafe { fmi2FreeInstance(b.c) };
    }
}

#[test]
fn crafted_formation_states_are_refused_or_run_never_panic() {
    let host = Host::new();
    let total = count_from_env("QUADFORM_FUZZ_MUTATIONS", 10_000) * 3 / 5;
    // SAFETY: every call gets a live instance and valid arguments.
    let bases = unsafe {
        [
            base("nominal, t = 0.5 s", Kind::Formation, &host, 1, |_, c| {
                assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), Fmi2Status::Ok);
                assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::Ok);
                assert_eq!(fmi2ExitInitializationMode(c), Fmi2Status::Ok);
                assert_eq!(fmi2DoStep(c, 0.0, 0.5, 1), Fmi2Status::Ok);
            }),
            base(
                "wind, waypoints, off the grid at t = 0.3105 s",
                Kind::Formation,
                &host,
                1,
                |m, c| {
                    assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), Fmi2Status::Ok);
                    let kind = CString::new("wind").unwrap();
                    let config = CString::new(
                        "[reference]\nkind = \"waypoints\"\nwaypoints = [[0.0, 0.0, 0.0, 1.0, 0.0], [0.2, 0.5, 0.0, 1.5, 0.3], [0.3, 0.5, 0.5, 1.5, 0.3]]\n",
                    )
                    .unwrap();
                    let vrs = [vr(m, "disturbance.kind"), vr(m, "config")];
                    let vals = [kind.as_ptr(), config.as_ptr()];
                    assert_eq!(
                        fmi2SetString(c, vrs.as_ptr(), 2, vals.as_ptr()),
                        Fmi2Status::Ok
                    );
                    assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::Ok);
                    assert_eq!(fmi2ExitInitializationMode(c), Fmi2Status::Ok);
                    assert_eq!(fmi2DoStep(c, 0.0, 0.3105, 1), Fmi2Status::Ok);
                },
            ),
            base("just initialised", Kind::Formation, &host, 1, |_, c| {
                assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), Fmi2Status::Ok);
                assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::Ok);
                assert_eq!(fmi2ExitInitializationMode(c), Fmi2Status::Ok);
            }),
        ]
    };
    run(&bases, total, &host);
}

#[test]
fn crafted_plant_states_are_refused_or_run_never_panic() {
    let host = Host::new();
    let total = count_from_env("QUADFORM_FUZZ_MUTATIONS", 10_000) * 2 / 5;
    // SAFETY: every call gets a live instance and valid arguments.
    let bases = unsafe {
        [
            base("CS, off the grid", Kind::Plant, &host, 1, |m, c| {
                assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.5, 0, 0.0), Fmi2Status::Ok);
                let vrs = [vr(m, "plant.ground_contact")];
                assert_eq!(
                    fmi2SetBoolean(c, vrs.as_ptr(), 1, [1].as_ptr()),
                    Fmi2Status::Ok
                );
                assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::Ok);
                assert_eq!(fmi2ExitInitializationMode(c), Fmi2Status::Ok);
                let w = [vr(m, "motor.w1")];
                assert_eq!(
                    fmi2SetReal(c, w.as_ptr(), 1, [700.0].as_ptr()),
                    Fmi2Status::Ok
                );
                assert_eq!(fmi2DoStep(c, 0.5, 0.0105, 1), Fmi2Status::Ok);
            }),
            base("ME, continuous-time mode", Kind::Plant, &host, 0, |_, c| {
                assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), Fmi2Status::Ok);
                assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::Ok);
                assert_eq!(fmi2ExitInitializationMode(c), Fmi2Status::Ok);
                let mut info = std::mem::zeroed::<Fmi2EventInfo>();
                assert_eq!(fmi2NewDiscreteStates(c, &mut info), Fmi2Status::Ok);
                assert_eq!(fmi2EnterContinuousTimeMode(c), Fmi2Status::Ok);
                assert_eq!(fmi2SetTime(c, 0.25), Fmi2Status::Ok);
            }),
        ]
    };
    run(&bases, total, &host);
}

#[test]
fn crafted_controller_and_wind_states_are_refused_or_run_never_panic() {
    let host = Host::new();
    let total = count_from_env("QUADFORM_FUZZ_MUTATIONS", 10_000) / 5;
    let noise = CString::new("noise").unwrap();
    let wind = CString::new("wind").unwrap();
    // SAFETY: every call gets a live instance and valid arguments.
    let bases = unsafe {
        [
            base(
                "leader, noise, at an instant",
                Kind::Controller,
                &host,
                1,
                |m, c| {
                    assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), Fmi2Status::Ok);
                    let vrs = [vr(m, "disturbance.kind")];
                    let vals = [noise.as_ptr()];
                    assert_eq!(
                        fmi2SetString(c, vrs.as_ptr(), 1, vals.as_ptr()),
                        Fmi2Status::Ok
                    );
                    assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::Ok);
                    assert_eq!(fmi2ExitInitializationMode(c), Fmi2Status::Ok);
                    let z = [vr(m, "z")];
                    assert_eq!(
                        fmi2SetReal(c, z.as_ptr(), 1, [0.4].as_ptr()),
                        Fmi2Status::Ok
                    );
                    for k in 0..5 {
                        assert_eq!(fmi2DoStep(c, k as f64 * 0.002, 0.002, 1), Fmi2Status::Ok);
                    }
                },
            ),
            base(
                "follower, between instants",
                Kind::Controller,
                &host,
                1,
                |m, c| {
                    assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), Fmi2Status::Ok);
                    let v = [vr(m, "vehicle")];
                    assert_eq!(
                        fmi2SetInteger(c, v.as_ptr(), 1, [2].as_ptr()),
                        Fmi2Status::Ok
                    );
                    assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::Ok);
                    assert_eq!(fmi2ExitInitializationMode(c), Fmi2Status::Ok);
                    assert_eq!(fmi2DoStep(c, 0.0, 0.001, 1), Fmi2Status::Ok);
                },
            ),
            base("wind, t = 0.01 s", Kind::Wind, &host, 1, |m, c| {
                assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), Fmi2Status::Ok);
                let vrs = [vr(m, "disturbance.kind")];
                let vals = [wind.as_ptr()];
                assert_eq!(
                    fmi2SetString(c, vrs.as_ptr(), 1, vals.as_ptr()),
                    Fmi2Status::Ok
                );
                assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::Ok);
                assert_eq!(fmi2ExitInitializationMode(c), Fmi2Status::Ok);
                for k in 0..10 {
                    assert_eq!(fmi2DoStep(c, k as f64 * 0.001, 0.001, 1), Fmi2Status::Ok);
                }
            }),
        ]
    };
    run(&bases, total, &host);
}
