//! Dryden turbulence (design §7) against MIL-F-8785C: the parameters' formulas, the realised
//! σ at two step lengths and under a moving leader, and the autocorrelations' closed forms.

use std::f64::consts::PI;

use nalgebra::Vector3;
use quadform_model::disturbance::{Disturbances, DrydenParams};

mod common {
    pub mod disturbance_fixtures;
}
use common::disturbance_fixtures::wind_case;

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

/// First-order (u) and second-order Dryden (v, w) normalised autocorrelations at τ/T = x.
fn rho_first_order(x: f64) -> f64 {
    (-x.abs()).exp()
}
fn rho_second_order(x: f64) -> f64 {
    (1.0 - x.abs() / 2.0) * (-x.abs()).exp()
}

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
