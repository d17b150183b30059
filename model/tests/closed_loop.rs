//! The closed loop: reaching and holding the step, determinism, snapshots, the time grid,
//! ground contact.

use quadform_model::control::ControllerKind::{self, Fuzzy, Pid};
use quadform_model::disturbance::DisturbanceKind::{self, Noise, Nominal, Wind};
use quadform_model::reference::ReferenceKind;
use quadform_model::{Scenario, Simulation};

fn scenario(controller: ControllerKind, disturbance: DisturbanceKind, duration: f64) -> Scenario {
    let mut s = Scenario {
        controller,
        duration,
        ..Scenario::default()
    };
    s.disturbance.kind = disturbance;
    s
}

/// Mean |target − position| of every vehicle and axis over the last `window` seconds.
fn final_error(sim: &mut Simulation, window: f64) -> f64 {
    let t_end = sim.scenario().duration;
    sim.step_to(t_end - window).unwrap();
    let n = sim.vehicles();
    let ids: Vec<_> = (1..=n)
        .flat_map(|i| ["x", "y", "z"].map(|a| sim.signal_id(&format!("uav{i}.err.{a}")).unwrap()))
        .collect();
    let (mut sum, mut count) = (0.0, 0usize);
    let steps = (window / 0.01).round() as usize;
    for k in 1..=steps {
        sim.step_to(t_end - window + k as f64 * 0.01).unwrap();
        for &id in &ids {
            sum += sim.signal(id).abs();
            count += 1;
        }
    }
    sum / count as f64
}

#[test]
fn both_controllers_reach_and_hold_the_step_in_every_case() {
    // Nominal must settle tightly. With noise the error is dominated by the sensor noise
    // itself (σ = 2 cm on position) rectified through the controller; with wind by the Dryden
    // turbulence (σ_u ≈ 0.8 m/s at 2 m, correlation time L_u/V ≈ 4 s, far inside the position
    // loop's bandwidth), so the bounds are looser there.
    for (dist, bound) in [(Nominal, 0.01), (Noise, 0.15), (Wind, 0.6)] {
        for ctrl in [Pid, Fuzzy] {
            let s = scenario(ctrl, dist, 40.0);
            let mut sim = Simulation::new(&s).unwrap();
            let err = final_error(&mut sim, 10.0);
            assert!(
                err < bound,
                "{ctrl}/{dist}: mean final error {err} m (bound {bound})"
            );
            for i in 0..sim.vehicles() {
                assert!(
                    !sim.vehicle(i).grounded,
                    "{ctrl}/{dist}: vehicle {} on the ground",
                    i + 1
                );
            }
        }
    }
}

#[test]
fn formation_side_error_is_small_in_nominal() {
    for ctrl in [Pid, Fuzzy] {
        let mut sim = Simulation::new(&scenario(ctrl, Nominal, 30.0)).unwrap();
        let m = sim.run().unwrap();
        assert!(
            m.formation.side_rms_error < 0.1,
            "{ctrl}: side rms {}",
            m.formation.side_rms_error
        );
        assert!(
            m.formation.min_distance.unwrap() > 0.5,
            "{ctrl}: min distance {}",
            m.formation.min_distance.unwrap()
        );
    }
}

#[test]
fn reruns_are_bit_identical() {
    for dist in [Nominal, Wind] {
        let s = scenario(Fuzzy, dist, 5.0);
        let a = {
            let mut sim = Simulation::new(&s).unwrap();
            sim.step_to(5.0).unwrap();
            sim.snapshot()
        };
        let b = {
            let mut sim = Simulation::new(&s).unwrap();
            sim.step_to(5.0).unwrap();
            sim.snapshot()
        };
        assert_eq!(a, b, "{dist}");
    }
}

#[test]
fn seeds_change_noisy_runs() {
    let mut s = scenario(Fuzzy, Noise, 2.0);
    let a = {
        let mut sim = Simulation::new(&s).unwrap();
        sim.run().unwrap()
    };
    s.seed = 2;
    let b = {
        let mut sim = Simulation::new(&s).unwrap();
        sim.run().unwrap()
    };
    assert_ne!(a.aggregate.mse.z, b.aggregate.mse.z);
}

#[test]
fn snapshot_restore_continues_bit_identically() {
    let s = scenario(Fuzzy, Wind, 10.0);
    let mut sim = Simulation::new(&s).unwrap();
    sim.step_to(3.0).unwrap();
    let snap = sim.snapshot();
    sim.step_to(6.0).unwrap();
    let first = sim.snapshot();
    sim.restore(&snap).unwrap();
    assert_eq!(sim.time(), 3.0);
    sim.step_to(6.0).unwrap();
    assert_eq!(sim.snapshot(), first);
}

#[test]
fn off_grid_steps_land_exactly_and_realign() {
    let s = scenario(Fuzzy, Nominal, 1.0);
    let mut sim = Simulation::new(&s).unwrap();
    sim.step_to(0.0105).unwrap();
    assert_eq!(sim.time(), 0.0105);
    sim.step_to(0.012).unwrap();
    assert_eq!(sim.time(), 0.012, "realigned to the grid");
    // Whole-step communication points equal one long call exactly.
    let mut a = Simulation::new(&s).unwrap();
    let mut b = Simulation::new(&s).unwrap();
    for k in 1..=100 {
        a.step_to(k as f64 * 0.01).unwrap();
    }
    b.step_to(1.0).unwrap();
    assert_eq!(a.snapshot(), b.snapshot());
    assert!(a.step_to(0.5).is_err(), "no stepping back");
}

#[test]
fn vehicles_start_grounded_and_lift_off() {
    let s = scenario(Pid, Nominal, 5.0);
    let mut sim = Simulation::new(&s).unwrap();
    for i in 0..3 {
        assert!(sim.vehicle(i).grounded);
        assert_eq!(sim.vehicle(i).plant.position.z, 0.0);
    }
    sim.step_to(3.0).unwrap();
    for i in 0..3 {
        assert!(!sim.vehicle(i).grounded);
        assert!(sim.vehicle(i).plant.position.z > 0.5);
    }
}

#[test]
fn a_reference_on_the_ground_keeps_vehicles_down() {
    // Commanding z = 0 from the ground: thrust never exceeds the weight, nothing moves.
    let mut s = scenario(Pid, Nominal, 3.0);
    s.reference.step = [0.0; 4];
    let mut sim = Simulation::new(&s).unwrap();
    sim.step_to(3.0).unwrap();
    for i in 0..3 {
        let v = sim.vehicle(i);
        assert!(v.grounded, "vehicle {}", i + 1);
        assert_eq!(v.plant.position.z, 0.0);
        assert_eq!(v.plant.velocity.norm(), 0.0);
    }
}

#[test]
fn followers_keep_their_slots_around_the_leader() {
    let mut sim = Simulation::new(&scenario(Fuzzy, Nominal, 40.0)).unwrap();
    sim.step_to(40.0).unwrap();
    let p1 = sim.vehicle(0).plant.position;
    let p2 = sim.vehicle(1).plant.position;
    let p3 = sim.vehicle(2).plant.position;
    assert!(((p2 - p1) - nalgebra::Vector3::new(1.0, 0.0, 0.0)).norm() < 0.01);
    assert!(((p3 - p1) - nalgebra::Vector3::new(0.5, -(3f64.sqrt()) / 2.0, 0.0)).norm() < 0.01);
    assert!((p1 - nalgebra::Vector3::new(1.0, 1.0, 2.0)).norm() < 0.01);
}

#[test]
fn an_external_reference_set_at_t0_drives_the_first_update() {
    // Setting the external reference before the first step equals having it from the start.
    let mut s = scenario(Fuzzy, Noise, 2.0);
    s.reference.kind = ReferenceKind::External;
    let mut a = Simulation::new(&s).unwrap();
    a.set_external_reference(nalgebra::Vector3::new(1.0, 1.0, 2.0), 0.0);
    a.step_to(2.0).unwrap();
    // The step reference with the same target is the same closed loop.
    s.reference.kind = ReferenceKind::Step;
    let mut b = Simulation::new(&s).unwrap();
    b.step_to(2.0).unwrap();
    let (va, vb) = (a.vehicle(0), b.vehicle(0));
    assert_eq!(va.plant, vb.plant);
    assert_eq!(va.control, vb.control);
}

#[test]
fn the_trace_recorder_keeps_what_the_signals_said() {
    use quadform_model::trace::SignalTrace;
    let mut sim = Simulation::new(&scenario(Pid, Nominal, 1.0)).unwrap();
    let mut tr = SignalTrace::of(&sim, &["uav1.z", "uav2.err.x"]).unwrap();
    assert!(SignalTrace::of(&sim, &["uav9.z"]).is_err());
    for k in 0..=10 {
        sim.step_to(k as f64 * 0.1).unwrap();
        tr.record(&sim);
    }
    assert_eq!(tr.time.len(), 11);
    let z = tr.column("uav1.z").unwrap();
    assert_eq!(z[10], sim.vehicle(0).plant.position.z);
    assert_eq!(SignalTrace::all(&sim).names.len(), sim.signal_names().len());
}
