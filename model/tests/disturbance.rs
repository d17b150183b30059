//! Disturbance processes (SPEC §7) against closed forms: Dryden σ and autocorrelations,
//! AR(1) force statistics, the mean wind profile, the gust shape, stream independence and
//! reproducibility, configuration validation, and no allocation in the hot paths.

use quadform_model::Named;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::f64::consts::PI;

use nalgebra::Vector3;
use quadform_model::disturbance::{
    mean_wind_speed, DisturbanceConfig, DisturbanceKind, Disturbances, DrydenParams, GustConfig,
    SensorNoise,
};

// ---------------------------------------------------------------------------------------------
// Allocation counting (per thread, so parallel tests do not disturb each other).

struct CountingAlloc;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count_allocation() {
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_allocation();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count_allocation();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_allocation();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}

// ---------------------------------------------------------------------------------------------
// Fixtures and statistics helpers.

/// The wind case with the given parts switched on.
fn wind_case(w20: Option<f64>, turbulence: bool, gust: bool) -> DisturbanceConfig {
    let mut cfg = DisturbanceConfig::preset(DisturbanceKind::Wind);
    cfg.wind.w20 = w20;
    cfg.wind.turbulence = turbulence;
    cfg.wind.gust.enabled = gust;
    cfg
}

/// Runs `steps` physics steps of length `dt` with the leader at `altitude(t)`, handing the
/// turbulence components (u, v, w) and the altitude of each step to `f`.
fn run_turbulence(
    d: &mut Disturbances,
    dt: f64,
    steps: usize,
    altitude: impl Fn(f64) -> f64,
    mut f: impl FnMut(Vector3<f64>, &DrydenParams),
) {
    for k in 0..steps {
        let t = k as f64 * dt;
        d.advance(t, altitude(t), dt);
        f(d.turbulence(), &d.dryden());
    }
}

/// Running sums for the zero-mean autocorrelation at a few lags (in samples).
struct AutoCorrelation {
    lags: Vec<usize>,
    ring: Vec<f64>,
    n: usize,
    sum_sq: f64,
    sums: Vec<f64>,
    counts: Vec<usize>,
}

impl AutoCorrelation {
    fn new(lags: &[usize]) -> Self {
        let len = lags.iter().max().copied().unwrap_or(0) + 1;
        Self {
            lags: lags.to_vec(),
            ring: vec![0.0; len],
            n: 0,
            sum_sq: 0.0,
            sums: vec![0.0; lags.len()],
            counts: vec![0; lags.len()],
        }
    }

    fn push(&mut self, x: f64) {
        let len = self.ring.len();
        for (j, &k) in self.lags.iter().enumerate() {
            if self.n >= k {
                self.sums[j] += x * self.ring[(self.n - k) % len];
                self.counts[j] += 1;
            }
        }
        self.ring[self.n % len] = x;
        self.sum_sq += x * x;
        self.n += 1;
    }

    fn rho(&self, j: usize) -> f64 {
        (self.sums[j] / self.counts[j] as f64) / (self.sum_sq / self.n as f64)
    }
}

/// Bartlett's large-sample variance of the sample autocorrelation at lag `k` (samples) of a
/// process with autocorrelation `rho(m)`, from `n` samples.
fn bartlett_variance(rho: impl Fn(i64) -> f64, k: i64, n: usize, m_max: i64) -> f64 {
    let rk = rho(k);
    let mut s = 0.0;
    for m in -m_max..=m_max {
        let (rm, rp, rn) = (rho(m), rho(m + k), rho(m - k));
        s += rm * rm + rp * rn - 4.0 * rk * rm * rn + 2.0 * rk * rk * rm * rm;
    }
    s / n as f64
}

fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    sab / (saa * sbb).sqrt()
}

fn rms(xs: &[f64]) -> f64 {
    (xs.iter().map(|x| x * x).sum::<f64>() / xs.len() as f64).sqrt()
}

/// First-order (u) and second-order Dryden (v, w) normalised autocorrelations at τ/T = x.
fn rho_first_order(x: f64) -> f64 {
    (-x.abs()).exp()
}
fn rho_second_order(x: f64) -> f64 {
    (1.0 - x.abs() / 2.0) * (-x.abs()).exp()
}

// ---------------------------------------------------------------------------------------------
// Dryden turbulence.

#[test]
fn dryden_parameters_match_mil_f_8785c_formulas() {
    // Reference values computed in feet from MIL-F-8785C's low-altitude formulas, W20 = 4 m/s.
    // (h m, V m/s, σ_u m/s, L_u m, L_w m)
    let table = [
        (
            2.0,
            3.622894657055627,
            0.7851912669322068,
            23.05480061160221,
            3.048,
        ),
        (
            50.0,
            5.402822653950639,
            0.6373742299751054,
            202.28958863483254,
            50.0,
        ),
        // Above 1000 ft the low-altitude model is held at its 1000 ft values (σ_u = σ_w).
        (400.0, 6.99471448636056, 0.4, 304.8, 304.8),
    ];
    for (h, v, su, lu, lw) in table {
        let p = DrydenParams::new(4.0, h);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
        assert!(close(p.airspeed, v), "V at {h}: {}", p.airspeed);
        assert!(
            close(p.sigma.x, su) && close(p.sigma.y, su),
            "σ_u,v at {h}: {}",
            p.sigma
        );
        assert!(close(p.sigma.z, 0.4), "σ_w at {h}: {}", p.sigma.z);
        assert!(
            close(p.length.x, lu) && close(p.length.y, lu),
            "L_u,v at {h}: {}",
            p.length
        );
        assert!(close(p.length.z, lw), "L_w at {h}: {}", p.length.z);
    }
    // Below the 10 ft floor nothing changes; σ scales with W20 (wind-strong).
    assert_eq!(DrydenParams::new(4.0, -1.0), DrydenParams::new(4.0, 3.048));
    let strong = DrydenParams::new(7.7, 2.0);
    assert!((strong.sigma.z - 0.77).abs() < 1e-15);
    assert!((strong.sigma.x / 0.7851912669322068 - 7.7 / 4.0).abs() < 1e-12);
    // Airspeed floor of 1 m/s in a calm.
    assert_eq!(DrydenParams::new(0.5, 2.0).airspeed, 1.0);
}

/// Realised σ of (u, v, w) over 2000 L_u/V of simulated time.
fn check_realised_sigma(dt: f64, altitude: f64, seed: u64) {
    let cfg = wind_case(None, true, false);
    let mut d = Disturbances::new(&cfg, 0, seed, dt);
    let p = DrydenParams::new(4.0, altitude);
    let t_u = p.length.x / p.airspeed;
    let steps = (2000.0 * t_u / dt).ceil() as usize;
    let mut sum_sq = Vector3::zeros();
    run_turbulence(
        &mut d,
        dt,
        steps,
        |_| altitude,
        |c, _| sum_sq += c.component_mul(&c),
    );
    let sigma = (sum_sq / steps as f64).map(f64::sqrt);
    for axis in 0..3 {
        let ratio = sigma[axis] / p.sigma[axis];
        assert!(
            (ratio - 1.0).abs() < 0.05,
            "dt {dt}, h {altitude}: axis {axis} σ {} vs {} (ratio {ratio})",
            sigma[axis],
            p.sigma[axis]
        );
    }
}

#[test]
fn dryden_realised_sigma_at_1ms() {
    check_realised_sigma(1e-3, 2.0, 11);
}

#[test]
fn dryden_realised_sigma_at_10ms() {
    check_realised_sigma(1e-2, 2.0, 12);
    check_realised_sigma(1e-2, 50.0, 13);
}

#[test]
fn dryden_sigma_tracks_a_moving_leader() {
    // The leader climbs and descends between 5 m and 55 m; normalised by σ(h) of each step, each
    // component keeps unit variance (the filters stay stationary while their coefficients
    // change). Averaging time 2000 T_u at the highest T_u reached, so 3σ of the variance
    // estimate is about 0.1.
    let dt = 1e-2;
    let cfg = wind_case(None, true, false);
    let mut d = Disturbances::new(&cfg, 1, 14, dt);
    let t_max = DrydenParams::new(4.0, 55.0).time_constant().x;
    let steps = (2000.0 * t_max / dt) as usize;
    let mut sum = Vector3::zeros();
    run_turbulence(
        &mut d,
        dt,
        steps,
        |t| 30.0 + 25.0 * (2.0 * PI * t / 600.0).sin(),
        |c, p| {
            let z = c.component_div(&p.sigma);
            sum += z.component_mul(&z);
        },
    );
    let var = sum / steps as f64;
    for axis in 0..3 {
        assert!(
            (var[axis] - 1.0).abs() < 0.1,
            "axis {axis}: normalised variance {}",
            var[axis]
        );
    }
}

#[test]
fn dryden_autocorrelations_follow_closed_forms() {
    // u: exp(−Vτ/L_u); v, w: (1 − Vτ/2L)exp(−Vτ/L). Tolerance 5 standard deviations of the
    // sample autocorrelation from Bartlett's formula with the closed-form autocorrelation.
    let dt = 1e-2;
    let h = 2.0;
    let p = DrydenParams::new(4.0, h);
    let tc = p.time_constant();
    let run_time = 20_000.0 * tc.x;
    let steps = (run_time / dt) as usize;
    let fractions = [0.25, 0.5, 1.0, 2.0];
    let lags: Vec<Vec<usize>> = (0..3)
        .map(|a| {
            fractions
                .iter()
                .map(|x| (x * tc[a] / dt).round() as usize)
                .collect()
        })
        .collect();
    let mut acs: Vec<AutoCorrelation> = lags.iter().map(|l| AutoCorrelation::new(l)).collect();
    let cfg = wind_case(None, true, false);
    let mut d = Disturbances::new(&cfg, 3, 21, dt);
    run_turbulence(
        &mut d,
        dt,
        steps,
        |_| h,
        |c, _| {
            for a in 0..3 {
                acs[a].push(c[a]);
            }
        },
    );
    for a in 0..3 {
        let shape: fn(f64) -> f64 = if a == 0 {
            rho_first_order
        } else {
            rho_second_order
        };
        let rho_m = |m: i64| shape(m as f64 * dt / tc[a]);
        let m_max = (40.0 * tc[a] / dt) as i64;
        for (j, &k) in lags[a].iter().enumerate() {
            let expected = rho_m(k as i64);
            let tol = 5.0 * bartlett_variance(rho_m, k as i64, steps, m_max).sqrt();
            let got = acs[a].rho(j);
            assert!(
                (got - expected).abs() < tol,
                "axis {a} lag {k} ({}·T): ρ {got} vs {expected} ± {tol}",
                fractions[j]
            );
        }
    }
}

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
    strong.wind.direction_from_deg = 90.0;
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
        (
            |c| c.wind.direction_from_deg = 400.0,
            "wind.direction_from_deg",
        ),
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
