//! Disturbance processes (design §7) against closed forms: AR(1) force statistics, the mean
//! wind profile and the gust shape, and configuration validation. Dryden turbulence is in
//! turbulence.rs, the random streams in disturbance_streams.rs.

use std::f64::consts::PI;

use nalgebra::Vector3;
use quadform_model::disturbance::{
    mean_wind_speed, DisturbanceConfig, DisturbanceKind, Disturbances, GustConfig,
};
use quadform_model::Named;

mod common {
    pub mod disturbance_fixtures;
}
use common::disturbance_fixtures::{correlation, rms, wind_case};

// ---------------------------------------------------------------------------------------------
// Force and torque noise.

#[test]
fn force_noise_is_ar1_with_exact_sigma_and_lag_one_correlation() {
    for (dt, steps) in [(1e-3, 1_000_000usize), (1e-2, 200_000)] {
        let cfg = DisturbanceConfig::preset(DisturbanceKind::Noise);
        let mut d = Disturbances::new(&cfg, 2, 31, dt);
        let a = (-2.0 * PI * 10.0 * dt).exp();
        let mut sum_sq = [0.0; 6];
        let mut sum_lag = [0.0; 6];
        let mut prev = [0.0; 6];
        for k in 0..steps {
            d.advance(k as f64 * dt, 2.0, dt);
            let (f, tq) = (d.force(1), d.torque(1));
            let x = [f.x, f.y, f.z, tq.x, tq.y, tq.z];
            for c in 0..6 {
                sum_sq[c] += x[c] * x[c];
                if k > 0 {
                    sum_lag[c] += x[c] * prev[c];
                }
            }
            prev = x;
        }
        // Standard deviation of the σ estimate: √((1 + a²)/(2N(1 − a²))), under 0.3 %;
        // of the lag-one correlation (Bartlett, AR(1)): √((1 − a²)/N).
        let rho_tol = 5.0 * ((1.0 - a * a) / steps as f64).sqrt();
        for c in 0..6 {
            let sigma = if c < 3 { 0.05 } else { 1e-3 };
            let s = (sum_sq[c] / steps as f64).sqrt();
            assert!(
                (s / sigma - 1.0).abs() < 0.02,
                "dt {dt} channel {c}: σ {s} vs {sigma}"
            );
            let rho = (sum_lag[c] / (steps - 1) as f64) / (sum_sq[c] / steps as f64);
            assert!(
                (rho - a).abs() < rho_tol,
                "dt {dt} channel {c}: ρ₁ {rho} vs {a} ± {rho_tol}"
            );
        }
    }
}

#[test]
fn force_noise_starts_stationary() {
    // Across seeds, the value held over the very first step already has σ_F (4000 seeds × 3
    // axes: the σ estimate has a standard deviation of 0.65 %).
    let cfg = DisturbanceConfig::preset(DisturbanceKind::Noise);
    let mut xs = Vec::new();
    for seed in 0..4000 {
        let mut d = Disturbances::new(&cfg, 1, seed, 1e-3);
        d.advance(0.0, 0.0, 1e-3);
        xs.extend(d.force(0).iter());
    }
    let s = rms(&xs);
    assert!((s / 0.05 - 1.0).abs() < 0.03, "initial σ {s}");
}

#[test]
fn force_noise_moves_by_the_declared_step_length() {
    // A step declared 20 ms long (nominal dt 1 ms) must decorrelate like exp(−2π f_c 0.02) =
    // 0.285, not like the nominal 0.939. Correlation over 20000 seeds: σ ≈ (1 − ρ²)/√N ≈ 0.0065.
    let cfg = DisturbanceConfig::preset(DisturbanceKind::Noise);
    let (mut before, mut after) = (Vec::new(), Vec::new());
    for seed in 0..20_000 {
        let mut d = Disturbances::new(&cfg, 1, seed, 1e-3);
        d.advance(0.0, 0.0, 0.02);
        before.push(d.force(0).x);
        d.advance(0.02, 0.0, 1e-3);
        after.push(d.force(0).x);
    }
    let expected = (-2.0 * PI * 10.0 * 0.02).exp();
    let rho = correlation(&before, &after);
    assert!((rho - expected).abs() < 0.03, "ρ {rho} vs {expected}");
}

#[test]
fn noise_scale_multiplies_noise_but_not_wind() {
    let base = wind_case(None, true, true);
    let mut scaled = base.clone();
    scaled.noise_scale = 2.5;
    let mut a = Disturbances::new(&base, 2, 41, 1e-3);
    let mut b = Disturbances::new(&scaled, 2, 41, 1e-3);
    for k in 0..2000 {
        let t = k as f64 * 1e-3;
        a.advance(t, 2.0, 1e-3);
        b.advance(t, 2.0, 1e-3);
        let close = |x: Vector3<f64>, y: Vector3<f64>| (x - y).norm() <= 1e-15 * (1.0 + y.norm());
        assert!(close(b.force(1), 2.5 * a.force(1)));
        assert!(close(b.torque(0), 2.5 * a.torque(0)));
        assert_eq!(b.wind(2.0), a.wind(2.0));
        if k % 2 == 0 {
            let (sa, sb) = (a.sample_sensor(0), b.sample_sensor(0));
            assert!(close(sb.position, 2.5 * sa.position) && close(sb.rates, 2.5 * sa.rates));
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Mean wind and gust.

#[test]
fn mean_wind_profile_closed_form() {
    // W(h) = W20 (max(h, 3.048)/6.096)^(1/7), toward azimuth 225°.
    let floor_factor = 0.5f64.powf(1.0 / 7.0);
    let cases = [
        (-2.0, 4.0 * floor_factor),
        (0.0, 4.0 * floor_factor),
        (1.0, 4.0 * floor_factor),
        (3.048, 4.0 * floor_factor),
        (6.096, 4.0),
        (12.192, 4.0 * 2f64.powf(1.0 / 7.0)),
        (100.0, 4.0 * (100.0f64 / 6.096).powf(1.0 / 7.0)),
    ];
    let cfg = wind_case(None, false, false);
    let mut d = Disturbances::new(&cfg, 1, 1, 1e-3);
    d.advance(0.0, 2.0, 1e-3);
    for (h, speed) in cases {
        let expected = -speed * Vector3::new(0.5f64.sqrt(), 0.5f64.sqrt(), 0.0);
        assert!(
            (d.wind(h) - expected).norm() < 1e-14,
            "h {h}: {} vs {expected}",
            d.wind(h)
        );
        assert!((mean_wind_speed(4.0, h) - speed).abs() < 1e-14);
    }
    // wind-strong scales the mean with W20 = 7.7; a wind from 90° blows toward −y.
    let mut strong = DisturbanceConfig::preset(DisturbanceKind::WindStrong);
    strong.wind.turbulence = false;
    strong.wind.gust.enabled = false;
    strong.wind.direction_from = 90f64.to_radians();
    let mut d = Disturbances::new(&strong, 1, 1, 1e-3);
    d.advance(0.0, 2.0, 1e-3);
    let w = d.wind(6.096);
    assert!((w - Vector3::new(0.0, -7.7, 0.0)).norm() < 1e-14, "{w}");
    // No wind outside the wind cases.
    let mut noise = Disturbances::new(
        &DisturbanceConfig::preset(DisturbanceKind::Noise),
        1,
        1,
        1e-3,
    );
    noise.advance(0.0, 2.0, 1e-3);
    assert_eq!(noise.wind(2.0), Vector3::zeros());
}

#[test]
fn gust_shape_closed_form() {
    let g = GustConfig::default();
    let one_minus_cos = |s: f64, d: f64| 2.0 * (1.0 - (PI * s / d).cos()) / 2.0;
    let cases = [
        (0.0, 0.0),
        (19.999, 0.0),
        (20.0, 0.0),
        (20.25, one_minus_cos(0.25, 1.0)),
        (20.5, 1.0),
        (21.0, 2.0),
        (22.0, 2.0),
        (23.0, 2.0),
        (23.25, 2.0 - one_minus_cos(0.25, 1.0)),
        (23.5, 1.0),
        (24.0, 0.0),
        (30.0, 0.0),
    ];
    for (t, v) in cases {
        assert!(
            (g.speed(t) - v).abs() < 1e-12,
            "t {t}: {} vs {v}",
            g.speed(t)
        );
    }
    // Continuity at every joint: a jump of ε in time moves the speed by at most the largest
    // slope (π A/(2 rise) = π m/s²) times ε.
    let eps = 1e-7;
    for joint in [20.0, 21.0, 23.0, 24.0] {
        let jump = (g.speed(joint + eps) - g.speed(joint - eps)).abs();
        assert!(jump <= PI * 2.0 * eps, "joint {joint}: jump {jump}");
    }
    // Through the runtime: with no mean wind or turbulence the wind is the gust along +y.
    let cfg = wind_case(Some(0.0), false, true);
    let mut d = Disturbances::new(&cfg, 1, 1, 1e-3);
    for (t, v) in cases {
        d.advance(t, 2.0, 1e-3);
        assert!(
            (d.wind(2.0) - Vector3::new(0.0, v, 0.0)).norm() < 1e-12,
            "t {t}"
        );
    }
    // Disabled: nothing.
    let cfg = wind_case(Some(0.0), false, false);
    let mut d = Disturbances::new(&cfg, 1, 1, 1e-3);
    d.advance(21.0, 2.0, 1e-3);
    assert_eq!(d.wind(2.0), Vector3::zeros());
}

// ---------------------------------------------------------------------------------------------
// Configuration.

#[test]
fn validation_names_the_field() {
    for kind in [
        DisturbanceKind::Nominal,
        DisturbanceKind::Noise,
        DisturbanceKind::Wind,
        DisturbanceKind::WindStrong,
    ] {
        assert_eq!(DisturbanceConfig::preset(kind).validate(), Ok(()));
    }
    type Edit = fn(&mut DisturbanceConfig);
    let cases: [(Edit, &str); 10] = [
        (|c| c.noise_scale = -1.0, "noise_scale"),
        (|c| c.sensor.position = f64::NAN, "sensor.position"),
        (|c| c.sensor.rates = -0.1, "sensor.rates"),
        (|c| c.force.sigma_torque = -1.0, "force.sigma_torque"),
        (|c| c.force.cutoff = 0.0, "force.cutoff"),
        (|c| c.wind.w20 = Some(-4.0), "wind.w20"),
        (|c| c.wind.direction_from = 7.0, "wind.direction_from"),
        (
            |c| c.wind.gust.amplitude = f64::INFINITY,
            "wind.gust.amplitude",
        ),
        (|c| c.wind.gust.direction = [0.0; 3], "wind.gust.direction"),
        (|c| c.wind.gust.rise = -1.0, "wind.gust.rise"),
    ];
    for (edit, field) in cases {
        let mut cfg = DisturbanceConfig::preset(DisturbanceKind::Wind);
        edit(&mut cfg);
        let err = cfg.validate().expect_err(field);
        assert_eq!(err.field, field, "{err}");
    }
}

#[test]
fn toml_config_names_and_case_defaults() {
    for (name, kind) in [
        ("nominal", DisturbanceKind::Nominal),
        ("noise", DisturbanceKind::Noise),
        ("wind", DisturbanceKind::Wind),
        ("wind-strong", DisturbanceKind::WindStrong),
    ] {
        let cfg: DisturbanceConfig = toml::from_str(&format!("kind = \"{name}\"")).expect(name);
        assert_eq!(cfg, DisturbanceConfig::preset(kind));
        assert_eq!(kind.name(), name);
    }
    let strong: DisturbanceConfig = toml::from_str("kind = \"wind-strong\"").unwrap();
    assert_eq!(strong.w20(), 7.7);
    let wind: DisturbanceConfig = toml::from_str("kind = \"wind\"").unwrap();
    assert_eq!(wind.w20(), 4.0);
    let custom: DisturbanceConfig =
        toml::from_str("kind = \"wind-strong\"\n[wind]\nw20 = 5.5\n[wind.gust]\nstart = 10.0\n")
            .unwrap();
    assert_eq!(custom.w20(), 5.5);
    assert_eq!(custom.wind.gust.start, 10.0);
    assert_eq!(custom.wind.gust.hold, 2.0);
    assert!(toml::from_str::<DisturbanceConfig>("kind = \"gale\"").is_err());
    assert!(toml::from_str::<DisturbanceConfig>("noise_scal = 2.0").is_err());
    assert!(toml::from_str::<DisturbanceConfig>("[wind]\nw21 = 2.0").is_err());
    // Round trip through TOML, with and without an explicit W20.
    for cfg in [
        DisturbanceConfig::preset(DisturbanceKind::WindStrong),
        custom,
    ] {
        let text = toml::to_string(&cfg).expect("serialise");
        assert_eq!(
            toml::from_str::<DisturbanceConfig>(&text).expect("parse"),
            cfg,
            "{text}"
        );
    }
}
