//! Allocation speed (design §4): the feasible path (no solver) and one QP solve.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector4;
use quadform_model::allocation::{AllocMethod, Allocator};
use quadform_model::PlantParams;

fn allocation(c: &mut Criterion) {
    let p = PlantParams::default();
    let feasible = Vector4::new(p.m * p.g * 1.1, 0.01, -0.02, 0.001);
    // Hover thrust with a yaw torque twice the reachable maximum: the QP path.
    let yaw_max = 2.0 * p.b * (p.w_max * p.w_max - p.w_min * p.w_min);
    let saturating = Vector4::new(p.m * p.g, 0.05, -0.05, 2.0 * yaw_max);
    // Too much thrust and roll at once.
    let corner = Vector4::new(1.4 * 4.0 * p.k * p.w_max * p.w_max, 0.8, 0.0, 0.0);

    let mut qp = Allocator::new(&p, AllocMethod::Qp);
    assert!(!qp.allocate(&feasible).used_qp);
    assert!(qp.allocate(&saturating).used_qp);
    let mut inverse = Allocator::new(&p, AllocMethod::Inverse);

    let mut g = c.benchmark_group("allocation");
    g.bench_function("feasible_path_qp_method", |b| {
        b.iter(|| qp.allocate(black_box(&feasible)))
    });
    g.bench_function("inverse_clipped", |b| {
        b.iter(|| inverse.allocate(black_box(&saturating)))
    });
    g.bench_function("qp_solve_yaw_saturated", |b| {
        b.iter(|| qp.allocate(black_box(&saturating)))
    });
    g.bench_function("qp_solve_thrust_roll_saturated", |b| {
        b.iter(|| qp.allocate(black_box(&corner)))
    });
    g.bench_function("new_qp_allocator", |b| {
        b.iter(|| Allocator::new(black_box(&p), AllocMethod::Qp))
    });
    g.finish();
}

criterion_group!(benches, allocation);
criterion_main!(benches);
