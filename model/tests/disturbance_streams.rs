//! The disturbances' random streams (design §7.1): reproducible, independent of the vehicle
//! count and of each other, the configured σ, snapshots that continue the same sequences, and
//! no allocation in the hot paths.

use std::f64::consts::PI;

use nalgebra::Vector3;
use quadform_model::disturbance::{DisturbanceConfig, DisturbanceKind, Disturbances, SensorNoise};

mod common {
    pub mod alloc_counter;
    pub mod disturbance_fixtures;
}
use common::alloc_counter::allocations;
use common::disturbance_fixtures::{correlation, rms, wind_case};

// ---------------------------------------------------------------------------------------------
// Streams.

/// Everything random one run produces for vehicle `v` over `steps` steps, flattened.
fn trace(
    cfg: &DisturbanceConfig,
    n: usize,
    v: usize,
    seed: u64,
    steps: usize,
    sensor: bool,
) -> Vec<f64> {
    let dt = 1e-3;
    let mut d = Disturbances::new(cfg, n, seed, dt);
    let mut out = Vec::new();
    for k in 0..steps {
        d.advance(k as f64 * dt, 2.0 + 0.01 * k as f64, dt);
        out.extend(
            d.force(v)
                .iter()
                .chain(d.torque(v).iter())
                .chain(d.wind(1.5).iter()),
        );
        if sensor && k % 2 == 0 {
            let s = d.sample_sensor(v);
            out.extend(
                s.position
                    .iter()
                    .chain(s.euler.iter())
                    .chain(&s.velocity)
                    .chain(&s.rates),
            );
        }
    }
    out
}

#[test]
fn streams_are_reproducible_and_independent_of_vehicle_count() {
    let cfg = DisturbanceConfig::preset(DisturbanceKind::Wind);
    let a = trace(&cfg, 3, 1, 7, 500, true);
    assert_eq!(
        a,
        trace(&cfg, 3, 1, 7, 500, true),
        "same seed, same sequence"
    );
    assert_eq!(
        a,
        trace(&cfg, 2, 1, 7, 500, true),
        "vehicle 1's streams do not depend on n"
    );
    assert_eq!(a, trace(&cfg, 8, 1, 7, 500, true));
    let b = trace(&cfg, 3, 1, 8, 500, true);
    assert!(
        a.iter().zip(&b).filter(|(x, y)| x != y).count() > a.len() / 2,
        "another seed differs"
    );
    // Sampling sensors never shifts force, torque or wind.
    let quiet = trace(&cfg, 3, 2, 7, 500, false);
    let mut d = Disturbances::new(&cfg, 3, 7, 1e-3);
    let mut noisy: Vec<f64> = Vec::new();
    for k in 0..500 {
        d.advance(k as f64 * 1e-3, 2.0 + 0.01 * k as f64, 1e-3);
        for v in 0..3 {
            d.sample_sensor(v);
        }
        noisy.extend(
            d.force(2)
                .iter()
                .chain(d.torque(2).iter())
                .chain(d.wind(1.5).iter()),
        );
    }
    assert_eq!(quiet, noisy);
}

#[test]
fn pose_samples_equal_the_full_sensor_samples() {
    // The simulation draws only position and angle noise; those values must be the ones the
    // full sample gives, update after update, with force, torque and wind unmoved.
    let cfg = DisturbanceConfig::preset(DisturbanceKind::Wind);
    let (mut full, mut pose) = (
        Disturbances::new(&cfg, 3, 5, 1e-3),
        Disturbances::new(&cfg, 3, 5, 1e-3),
    );
    for k in 0..400 {
        let t = k as f64 * 1e-3;
        full.advance(t, 2.0, 1e-3);
        pose.advance(t, 2.0, 1e-3);
        for v in 0..3 {
            if k % 2 == 0 {
                let (s, p) = (full.sample_sensor(v), pose.sample_pose(v));
                assert_eq!((s.position, s.euler), (p.position, p.euler));
            }
            assert_eq!(full.force(v), pose.force(v));
            assert_eq!(full.torque(v), pose.torque(v));
        }
        assert_eq!(full.wind(2.0), pose.wind(2.0));
    }
    let quiet = DisturbanceConfig::preset(DisturbanceKind::Nominal);
    let mut d = Disturbances::new(&quiet, 1, 5, 1e-3);
    assert_eq!(d.sample_pose(0), Default::default());
}

#[test]
fn sensor_channels_and_vehicles_are_uncorrelated_with_the_configured_sigma() {
    let cfg = DisturbanceConfig::preset(DisturbanceKind::Noise);
    let mut d = Disturbances::new(&cfg, 2, 51, 1e-3);
    let n = 20_000;
    let mut series: Vec<Vec<f64>> = (0..24).map(|_| Vec::with_capacity(n)).collect();
    for _ in 0..n {
        for v in 0..2 {
            let s: SensorNoise = d.sample_sensor(v);
            let all = s
                .position
                .iter()
                .chain(&s.euler)
                .chain(&s.velocity)
                .chain(&s.rates);
            for (c, x) in all.enumerate() {
                series[12 * v + c].push(*x);
            }
        }
    }
    let sigmas = [0.02, 0.01, 0.05, 0.02];
    for (c, xs) in series.iter().enumerate() {
        let sigma = sigmas[(c % 12) / 3];
        assert!(
            (rms(xs) / sigma - 1.0).abs() < 0.03,
            "channel {c}: σ {} vs {sigma}",
            rms(xs)
        );
    }
    // Every pair of the 24 signals: |r| < 4.5/√N.
    let tol = 4.5 / (n as f64).sqrt();
    for i in 0..24 {
        for j in i + 1..24 {
            let r = correlation(&series[i], &series[j]);
            assert!(r.abs() < tol, "signals {i}, {j}: r {r}");
        }
    }
}

#[test]
fn force_streams_of_different_vehicles_are_uncorrelated() {
    // Two independent AR(1) series with memory a: Var(r) ≈ (1 + a²)/(N(1 − a²)).
    let dt = 1e-2;
    let n = 100_000;
    let cfg = DisturbanceConfig::preset(DisturbanceKind::Noise);
    let mut d = Disturbances::new(&cfg, 2, 61, dt);
    let (mut f0, mut f1, mut t0) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..n {
        d.advance(k as f64 * dt, 2.0, dt);
        f0.push(d.force(0).x);
        f1.push(d.force(1).x);
        t0.push(d.torque(0).x);
    }
    let a = (-2.0 * PI * 10.0 * dt).exp();
    let tol = 5.0 * ((1.0 + a * a) / (n as f64 * (1.0 - a * a))).sqrt();
    for (name, r) in [
        ("force 0 vs 1", correlation(&f0, &f1)),
        ("force vs torque", correlation(&f0, &t0)),
    ] {
        assert!(r.abs() < tol, "{name}: r {r} (tol {tol})");
    }
}

#[test]
fn turbulence_is_shared_by_the_formation() {
    // One field: the turbulent part of the wind is the same at every vehicle, whatever the
    // number of vehicles; only the mean differs with altitude.
    let cfg = wind_case(None, true, false);
    let mut one = Disturbances::new(&cfg, 1, 9, 1e-3);
    let mut many = Disturbances::new(&cfg, 5, 9, 1e-3);
    for k in 0..300 {
        let t = k as f64 * 1e-3;
        one.advance(t, 2.0, 1e-3);
        many.advance(t, 2.0, 1e-3);
        assert_eq!(one.turbulence(), many.turbulence());
        let gap = many.wind(5.0) - many.wind(1.0) - (many.mean_wind(5.0) - many.mean_wind(1.0));
        assert!(gap.norm() < 1e-14);
    }
    assert_ne!(one.turbulence(), Vector3::zeros());
}

#[test]
fn nominal_draws_nothing() {
    let cfg = DisturbanceConfig::preset(DisturbanceKind::Nominal);
    assert!(!cfg.has_sensor_noise() && !cfg.has_force_noise() && !cfg.has_wind());
    let mut d = Disturbances::new(&cfg, 3, 1, 1e-3);
    for k in 0..100 {
        d.advance(k as f64 * 1e-3, 2.0, 1e-3);
        assert_eq!(d.wind(2.0), Vector3::zeros());
        assert_eq!(d.force(2), Vector3::zeros());
        assert_eq!(d.torque(0), Vector3::zeros());
        assert_eq!(d.sample_sensor(1), SensorNoise::default());
    }
    let noise = DisturbanceConfig::preset(DisturbanceKind::Noise);
    assert!(noise.has_sensor_noise() && noise.has_force_noise() && !noise.has_wind());
    let mut silent = noise.clone();
    silent.noise_scale = 0.0;
    assert!(!silent.has_sensor_noise() && !silent.has_force_noise());
    assert!(DisturbanceConfig::preset(DisturbanceKind::WindStrong).has_wind());
}

#[test]
fn snapshot_round_trip_continues_the_same_sequences() {
    let cfg = DisturbanceConfig::preset(DisturbanceKind::Wind);
    let mut d = Disturbances::new(&cfg, 3, 77, 1e-3);
    for k in 0..123 {
        d.advance(k as f64 * 1e-3, 2.0, 1e-3);
        d.sample_sensor(k % 3);
    }
    let json = serde_json::to_string(&d).expect("serialise");
    let mut e: Disturbances = serde_json::from_str(&json).expect("deserialise");
    let mut c = d.clone();
    for k in 123..400 {
        let t = k as f64 * 1e-3;
        for x in [&mut d, &mut e, &mut c] {
            x.advance(t, 2.0 + 1e-3 * k as f64, 1e-3);
        }
        // Clone is exact; JSON floats are within an ulp or so.
        let (sc, sd, se) = (c.sample_sensor(1), d.sample_sensor(1), e.sample_sensor(1));
        assert_eq!(c.wind(2.0), d.wind(2.0));
        assert_eq!(c.force(2), d.force(2));
        assert_eq!(sc, sd);
        assert!((e.wind(2.0) - d.wind(2.0)).norm() < 1e-12);
        assert!((e.force(2) - d.force(2)).norm() < 1e-14);
        assert!((se.position - sd.position).norm() < 1e-15 && (se.rates - sd.rates).norm() < 1e-15);
    }
}

#[test]
fn hot_paths_do_not_allocate() {
    let cfg = DisturbanceConfig::preset(DisturbanceKind::WindStrong);
    let mut d = Disturbances::new(&cfg, 3, 5, 1e-3);
    let before = allocations();
    let mut acc = Vector3::zeros();
    for k in 0..2000 {
        let t = k as f64 * 1e-3;
        // A climbing leader and an odd step length force coefficient recomputation.
        let dt = if k == 1000 { 5e-4 } else { 1e-3 };
        d.advance(t, 0.01 * k as f64, dt);
        for v in 0..3 {
            acc += d.wind(0.01 * k as f64) + d.force(v) + d.torque(v) + d.sample_sensor(v).position;
        }
    }
    assert_eq!(allocations() - before, 0);
    assert!(acc.iter().all(|x| x.is_finite()));
}
