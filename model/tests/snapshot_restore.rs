//! `Simulation::restore` takes only snapshots the scenario could have produced (design §10.4):
//! every length, index and number is checked, and the message names the field. The private
//! parts (the metrics recorder, the disturbance processes) are edited through their serde
//! form, as a crafted FMU state would carry them.

use quadform_model::disturbance::DisturbanceKind;
use quadform_model::reference::ReferenceKind;
use quadform_model::sim::{Snapshot, MAX_RESTORED_STEPS};
use quadform_model::{Scenario, Simulation};
use serde_json::{json, Value};

/// Three vehicles in wind over waypoints (every process and recorder part in use), run off the
/// grid to t = 0.3105 s.
fn running() -> Simulation {
    let mut s = Scenario::default();
    s.disturbance.kind = DisturbanceKind::Wind;
    s.reference.kind = ReferenceKind::Waypoints;
    s.reference.waypoints = vec![
        [0.0, 0.0, 0.0, 1.0, 0.0],
        [0.2, 0.5, 0.0, 1.5, 0.3],
        [0.3, 0.5, 0.5, 1.5, 0.3],
    ];
    let mut sim = Simulation::new(&s).unwrap();
    sim.step_to(0.3105).unwrap();
    sim
}

/// An edit of a snapshot's JSON form (for its private parts).
type JsonEdit = Box<dyn Fn(&mut Value)>;
/// An edit of a snapshot's public fields.
type SnapshotEdit = Box<dyn Fn(&mut Snapshot)>;

/// The snapshot with `edit` applied to its JSON form.
fn edited(sim: &Simulation, edit: impl FnOnce(&mut Value)) -> Snapshot {
    let mut v = serde_json::to_value(sim.snapshot()).unwrap();
    edit(&mut v);
    serde_json::from_value(v).unwrap()
}

/// Restoring `snap` fails, naming `field`; the simulation is left as it was.
fn refused(sim: &mut Simulation, snap: &Snapshot, field: &str) {
    let before = sim.snapshot();
    let e = sim.restore(snap).expect_err(field).to_string();
    assert!(e.starts_with(field), "expected {field}: {e}");
    assert_eq!(
        sim.snapshot(),
        before,
        "{field}: a refused restore changed the state"
    );
}

#[test]
fn a_genuine_snapshot_restores_and_continues_bit_identically() {
    let mut a = running();
    let snap = a.snapshot();
    let mut b = running();
    b.step_to(0.5).unwrap();
    b.restore(&snap).unwrap();
    a.step_to(0.7).unwrap();
    b.step_to(0.7).unwrap();
    assert_eq!(a.snapshot(), b.snapshot());
    // Also at t = 0, before any step, and on a grid point.
    let mut c = Simulation::new(&Scenario::default()).unwrap();
    let zero = c.snapshot();
    c.step_to(0.25).unwrap();
    let grid = c.snapshot();
    c.restore(&zero).unwrap();
    c.restore(&grid).unwrap();
}

#[test]
fn lengths_and_indices_that_do_not_fit_the_scenario_are_refused() {
    let mut sim = running();
    let cases: Vec<(&str, JsonEdit)> = vec![
        (
            "snapshot.vehicles",
            Box::new(|v| {
                v["vehicles"].as_array_mut().unwrap().pop();
            }),
        ),
        (
            "snapshot.recorder.formation.pairs[0].i",
            Box::new(|v| v["recorder"]["formation"]["pairs"][0]["i"] = json!(123)),
        ),
        (
            "snapshot.recorder.formation.pairs[2].j",
            Box::new(|v| v["recorder"]["formation"]["pairs"][2]["j"] = json!(3)),
        ),
        (
            "snapshot.recorder.formation.keeping_sum (length)",
            Box::new(|v| {
                v["recorder"]["formation"]["keeping_sum"]
                    .as_array_mut()
                    .unwrap()
                    .push(json!(0.0))
            }),
        ),
        (
            "snapshot.recorder.vehicles (length)",
            Box::new(|v| {
                let a = v["recorder"]["vehicles"].as_array_mut().unwrap();
                a.push(a[0].clone());
            }),
        ),
        (
            "snapshot.recorder.vehicles[1].steps (length)",
            Box::new(|v| {
                v["recorder"]["vehicles"][1]["steps"]
                    .as_array_mut()
                    .unwrap()
                    .pop();
            }),
        ),
        (
            "snapshot.recorder.open_segment",
            Box::new(|v| v["recorder"]["open_segment"] = json!(7)),
        ),
        (
            "snapshot.recorder.segments",
            Box::new(|v| v["recorder"]["segments"][0][1] = json!(0.1)),
        ),
        (
            "snapshot.disturbances.vehicles (length)",
            Box::new(|v| {
                v["disturbances"]["vehicles"]
                    .as_array_mut()
                    .unwrap()
                    .truncate(1)
            }),
        ),
        (
            "snapshot.vehicles[2].control.report.dir[4]",
            Box::new(|v| v["vehicles"][2]["control"]["report"]["dir"][4] = json!(5)),
        ),
    ];
    for (field, edit) in cases {
        let snap = edited(&sim, edit);
        refused(&mut sim, &snap, field);
    }
}

#[test]
fn times_off_the_grid_or_out_of_reach_are_refused() {
    let mut sim = running();
    let dt = sim.dt();
    let mut snap = sim.snapshot();
    snap.t_off = dt;
    refused(&mut sim, &snap, "snapshot.t_off");
    snap.t_off = -1e-9;
    refused(&mut sim, &snap, "snapshot.t_off");
    snap.t_off = f64::NAN;
    refused(&mut sim, &snap, "snapshot.t_off");
    let mut snap = sim.snapshot();
    snap.k = MAX_RESTORED_STEPS + 1;
    refused(&mut sim, &snap, "snapshot.k");
    snap.k = u64::MAX;
    refused(&mut sim, &snap, "snapshot.k");
    // A time the recorder did not reach: the recorder's last sample says so.
    let mut snap = sim.snapshot();
    snap.k += 1;
    refused(&mut sim, &snap, "snapshot.recorder.last_t");
}

#[test]
fn numbers_that_must_be_finite_are_refused_when_not() {
    let mut sim = running();
    let edits: Vec<(&str, SnapshotEdit)> = vec![
        (
            "snapshot.vehicles[0].plant.position[2]",
            Box::new(|s| s.vehicles[0].plant.position.z = f64::NAN),
        ),
        (
            "snapshot.vehicles[1].plant.motors[3]",
            Box::new(|s| s.vehicles[1].plant.motors[3] = f64::INFINITY),
        ),
        (
            "snapshot.vehicles[2].control.channels[5].integral",
            Box::new(|s| s.vehicles[2].control.channels[5].integral = f64::NEG_INFINITY),
        ),
        (
            "snapshot.vehicles[0].setpoint.yaw",
            Box::new(|s| s.vehicles[0].setpoint.yaw = f64::NAN),
        ),
        (
            "snapshot.external.position[0]",
            Box::new(|s| s.external.position.x = f64::NAN),
        ),
        (
            "snapshot.extra_wind[1]",
            Box::new(|s| s.extra_wind.y = f64::INFINITY),
        ),
    ];
    for (field, edit) in edits {
        let mut snap = sim.snapshot();
        edit(&mut snap);
        refused(&mut sim, &snap, field);
    }
    // Private numbers, through the serde form (JSON has no NaN: huge and negative values).
    let cases: Vec<(&str, JsonEdit)> = vec![
        (
            "snapshot.recorder.formation.max_error",
            Box::new(|v| v["recorder"]["formation"]["max_error"] = json!(-1.0)),
        ),
        (
            "snapshot.recorder.effort.energy",
            Box::new(|v| v["recorder"]["effort"]["energy"] = json!(-5.0)),
        ),
        (
            "snapshot.disturbances.ar1",
            Box::new(|v| v["disturbances"]["ar1"]["a"] = json!(1e300)),
        ),
        (
            "snapshot.disturbances.turbulence.params",
            Box::new(|v| v["disturbances"]["turbulence"]["params"]["airspeed"] = json!(0.0)),
        ),
        (
            "snapshot.disturbances.sigma_force",
            Box::new(|v| v["disturbances"]["sigma_force"] = json!(1e6)),
        ),
    ];
    for (field, edit) in cases {
        let snap = edited(&sim, edit);
        refused(&mut sim, &snap, field);
    }
}
