//! Cost of the per-physics-step disturbance work for a three-vehicle wind case.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use quadform_model::disturbance::{DisturbanceConfig, DisturbanceKind, Disturbances};

fn advance(c: &mut Criterion) {
    let dt = 1e-3;
    let cfg = DisturbanceConfig::preset(DisturbanceKind::Wind);

    // Leader holding 2 m (below the 10 ft floor): Dryden coefficients stay cached.
    let mut d = Disturbances::new(&cfg, 3, 1, dt);
    let mut k = 0u64;
    c.bench_function("advance, 3 vehicles, wind, leader at 2 m", |b| {
        b.iter(|| {
            k += 1;
            d.advance(black_box(k as f64 * dt), black_box(2.0), dt);
        })
    });

    // Leader climbing: Dryden coefficients recomputed every step.
    let mut d = Disturbances::new(&cfg, 3, 1, dt);
    let mut k = 0u64;
    c.bench_function("advance, 3 vehicles, wind, leader climbing", |b| {
        b.iter(|| {
            k += 1;
            let t = k as f64 * dt;
            d.advance(
                black_box(t),
                black_box(5.0 + 1e-3 * (k % 100_000) as f64),
                dt,
            );
        })
    });

    // One full physics step's worth of queries plus a control update's sensor draws.
    let mut d = Disturbances::new(&cfg, 3, 1, dt);
    let mut k = 0u64;
    c.bench_function("advance + wind/force/torque + sensor, 3 vehicles", |b| {
        b.iter(|| {
            k += 1;
            d.advance(black_box(k as f64 * dt), black_box(2.0), dt);
            let mut s = 0.0;
            for v in 0..3 {
                s += d.wind(2.0).x + d.force(v).y + d.torque(v).z;
                s += d.sample_sensor(v).position.x;
            }
            black_box(s)
        })
    });
}

criterion_group!(benches, advance);
criterion_main!(benches);
