//! Plant step and closed-loop throughput.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use nalgebra::{Vector3, Vector4};
use quadform_model::control::ControllerKind::{Fuzzy, Pid};
use quadform_model::disturbance::DisturbanceKind::{Nominal, Wind};
use quadform_model::plant::{Plant, PlantInput, PlantState};
use quadform_model::{PlantParams, Scenario, Simulation};
use std::hint::black_box;

fn rk4(c: &mut Criterion) {
    let plant = Plant::new(PlantParams::default());
    let w = plant.params.hover_speeds() + Vector4::new(3.0, -2.0, 1.0, 0.5);
    let input = PlantInput {
        motor_command: w,
        wind: Vector3::new(1.0, 0.5, 0.0),
        ..Default::default()
    };
    let mut s = PlantState::at_rest(Vector3::new(0.0, 0.0, 10.0), 0.1, w);
    s.euler_rates = Vector3::new(0.1, 0.2, 0.3);
    c.bench_function("plant_rk4_step_paper", |b| {
        b.iter(|| black_box(plant.rk4_step(black_box(&s), &input, 1e-3)))
    });
    let full = Plant::new(PlantParams {
        model: quadform_model::plant::PlantModel::Full,
        ..Default::default()
    });
    c.bench_function("plant_rk4_step_full", |b| {
        b.iter(|| black_box(full.rk4_step(black_box(&s), &input, 1e-3)))
    });
}

fn closed_loop(c: &mut Criterion) {
    let mut g = c.benchmark_group("closed_loop");
    for (ctrl, dist) in [(Fuzzy, Nominal), (Pid, Nominal), (Fuzzy, Wind)] {
        let mut s = Scenario {
            controller: ctrl,
            duration: 2.0,
            ..Scenario::default()
        };
        s.disturbance.kind = dist;
        // 3 vehicles × 2000 physics steps per iteration.
        g.throughput(Throughput::Elements(3 * 2000));
        g.sample_size(20);
        g.bench_function(format!("{ctrl}_{dist}_3_vehicles_2s"), |b| {
            b.iter(|| {
                let mut sim = Simulation::new(&s).unwrap();
                black_box(sim.run().unwrap())
            })
        });
    }
    g.finish();
}

/// Large formations: a line of N vehicles (fuzzy PID, nominal, 1 s from take-off). The pair
/// metrics cost O(N²) per physics step; the per-vehicle rate shows what that adds.
fn formation_size(c: &mut Criterion) {
    let mut g = c.benchmark_group("formation_size");
    for n in [3usize, 32, 64] {
        let mut s = Scenario {
            controller: Fuzzy,
            duration: 1.0,
            ..Scenario::default()
        };
        s.formation.shape = quadform_model::formation::Shape::Line;
        s.formation.vehicles = n;
        // n vehicles × 1000 physics steps per iteration.
        g.throughput(Throughput::Elements(n as u64 * 1000));
        g.sample_size(10);
        g.bench_function(format!("fuzzy_nominal_line_{n}_vehicles_1s"), |b| {
            b.iter(|| {
                let mut sim = Simulation::new(&s).unwrap();
                black_box(sim.run().unwrap())
            })
        });
    }
    g.finish();
}

criterion_group!(benches, rk4, closed_loop, formation_size);
criterion_main!(benches);
