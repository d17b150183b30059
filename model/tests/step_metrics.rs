//! Step metrics (design §8, §15) against closed forms of first- and second-order responses,
//! hand-made traces and an array-style restatement of python-control's step_info.

use proptest::prelude::*;
use quadform_model::metrics::{step_info, StepAccumulator, StepInfo};

mod common {
    pub mod metrics_fixtures;
}
use common::metrics_fixtures::{assert_within, grid, DT};

/// Bisection for a root of `f` in [lo, hi] with f(lo), f(hi) of opposite signs.
fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let f_lo = f(lo);
    assert!(
        f_lo * f(hi) <= 0.0,
        "bisect: no sign change on [{lo}, {hi}]"
    );
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (f(mid) > 0.0) == (f_lo > 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Mean over samples k = k0..=k1 of q^k, q = exp(−dt/τ): the discrete mean of e^{−t/τ}.
fn geometric_mean(k0: usize, k1: usize, dt: f64, tau: f64) -> f64 {
    let q = (-dt / tau).exp();
    let n = (k1 - k0 + 1) as f64;
    q.powi(k0 as i32) * (1.0 - q.powf(n)) / ((1.0 - q) * n)
}

// ---------------------------------------------------------------- first order

fn check_first_order(y0: f64, amplitude: f64, t0: f64) {
    let tau = 0.5;
    let duration = 5.0;
    let t = grid(t0, duration, DT);
    let y: Vec<f64> = t
        .iter()
        .map(|&tk| y0 + amplitude * (1.0 - (-(tk - t0) / tau).exp()))
        .collect();
    let info = step_info(&t, &y, y0 + amplitude);
    // 10 % at τ ln(10/9), 90 % at τ ln 10; both read on the grid: within one sample.
    assert_within(
        info.rise_time.unwrap(),
        tau * 9f64.ln(),
        DT + 1e-9,
        "first-order rise",
    );
    // |y − r| = |A| e^{−t/τ} = 2 % |A| at t = τ ln 50.
    assert_within(
        info.settling_time.unwrap(),
        tau * 50f64.ln(),
        DT + 1e-9,
        "first-order settling",
    );
    assert_eq!(info.overshoot_pct, Some(0.0));
    assert_eq!(info.settled, Some(true));
    assert_eq!(info.settled_fraction, Some(1.0));
    // |r − y| = |A| e^{−t/τ}: its mean over samples k ≥ 0.9 K is a geometric series.
    let k1 = t.len() - 1;
    let k0 = (0.9 * k1 as f64).round() as usize;
    let sse = amplitude.abs() * geometric_mean(k0, k1, DT, tau);
    let measured = info.steady_state_error.unwrap();
    assert!(
        (measured - sse).abs() <= 1e-9 * sse,
        "first-order SSE {measured} vs {sse}"
    );
}

#[test]
fn first_order_step_matches_closed_forms() {
    check_first_order(0.0, 1.0, 0.0);
}

#[test]
fn first_order_negative_step_with_offset_and_late_start() {
    check_first_order(3.0, -2.0, 20.0);
}

// ---------------------------------------------------------------- second order

/// Unit-gain underdamped second-order step response from y0 by `amplitude`.
struct SecondOrder {
    zeta: f64,
    wn: f64,
    y0: f64,
    amplitude: f64,
}

impl SecondOrder {
    fn wd(&self) -> f64 {
        self.wn * (1.0 - self.zeta * self.zeta).sqrt()
    }
    /// Normalised response (y − y0)/A = 1 − e^{−ζωt}(cos ω_d t + ζ/√(1−ζ²) sin ω_d t).
    fn unit(&self, t: f64) -> f64 {
        let s = (1.0 - self.zeta * self.zeta).sqrt();
        let wd = self.wd();
        1.0 - (-self.zeta * self.wn * t).exp() * ((wd * t).cos() + self.zeta / s * (wd * t).sin())
    }
    fn y(&self, t: f64) -> f64 {
        self.y0 + self.amplitude * self.unit(t)
    }
    /// The exact last time with |unit − 1| = 0.02: extrema of the response are at kπ/ω_d with
    /// |unit − 1| = e^{−ζω kπ/ω_d}; the last crossing lies after the last extremum above 2 %.
    fn settling_crossing(&self) -> f64 {
        let step = std::f64::consts::PI / self.wd();
        let decay = |t: f64| (-self.zeta * self.wn * t).exp();
        let mut k = 1;
        while decay((k + 1) as f64 * step) >= 0.02 {
            k += 1;
        }
        bisect(
            |t| (self.unit(t) - 1.0).abs() - 0.02,
            k as f64 * step,
            (k + 1) as f64 * step,
        )
    }
}

fn check_second_order(system: SecondOrder) {
    let duration = 12.0;
    let t = grid(0.0, duration, DT);
    let y: Vec<f64> = t.iter().map(|&tk| system.y(tk)).collect();
    let info = step_info(&t, &y, system.y0 + system.amplitude);

    let s = (1.0 - system.zeta * system.zeta).sqrt();
    let overshoot = 100.0 * (-system.zeta * std::f64::consts::PI / s).exp();
    let measured = info.overshoot_pct.unwrap();
    // Sampling can only miss the peak, by at most ½ max|y''| dt² (|unit''| ≤ ω_n²/√(1−ζ²)).
    let sampling = 100.0 * 0.5 * system.wn * system.wn / s * DT * DT;
    assert!(
        measured <= overshoot + 1e-9,
        "overshoot {measured} above the peak {overshoot}"
    );
    assert_within(
        measured,
        overshoot,
        sampling + 1e-9,
        "second-order overshoot",
    );

    // The response rises monotonically until the peak at π/ω_d.
    let peak = std::f64::consts::PI / system.wd();
    let t10 = bisect(|t| system.unit(t) - 0.1, 0.0, peak);
    let t90 = bisect(|t| system.unit(t) - 0.9, 0.0, peak);
    assert_within(
        info.rise_time.unwrap(),
        t90 - t10,
        DT + 1e-9,
        "second-order rise",
    );

    let crossing = system.settling_crossing();
    assert_within(
        info.settling_time.unwrap(),
        crossing,
        DT + 1e-9,
        "second-order settling",
    );
    // The envelope bound of textbooks is an upper bound of the exact crossing.
    let envelope = -(0.02 * s).ln() / (system.zeta * system.wn);
    assert!(
        crossing <= envelope,
        "crossing {crossing} beyond the envelope bound {envelope}"
    );
    assert_eq!(info.settled, Some(true));
}

#[test]
fn underdamped_second_order_matches_closed_forms() {
    check_second_order(SecondOrder {
        zeta: 0.3,
        wn: 4.0,
        y0: 0.0,
        amplitude: 1.0,
    });
    check_second_order(SecondOrder {
        zeta: 0.15,
        wn: 2.5,
        y0: 0.0,
        amplitude: 2.0,
    });
}

#[test]
fn underdamped_second_order_negative_step() {
    check_second_order(SecondOrder {
        zeta: 0.5,
        wn: 3.0,
        y0: 1.0,
        amplitude: -2.0,
    });
}

// ---------------------------------------------------------------- special cases

#[test]
fn hand_made_trace_follows_python_control_indexing() {
    // Outside the 2 % band at t = 0, 1, 3; the first sample after the last outside one is t = 4.
    let t = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
    let y = [0.0, 0.5, 1.0, 1.05, 1.0, 0.99];
    let info = step_info(&t, &y, 1.0);
    assert_eq!(info.rise_time, Some(1.0)); // ≥ 10 % first at t = 1, ≥ 90 % first at t = 2
    assert_eq!(info.settling_time, Some(4.0));
    assert_within(info.overshoot_pct.unwrap(), 5.0, 1e-12, "overshoot");
    // SSE window t ≥ 4.5: the one sample at t = 5.
    assert_within(info.steady_state_error.unwrap(), 0.01, 1e-15, "SSE");
    assert_eq!(info.settled, Some(true));
}

#[test]
fn no_move_segment_gives_all_none() {
    let t = grid(0.0, 2.0, DT);
    let y: Vec<f64> = t.iter().map(|&tk| 0.3 + 1e-3 * (7.0 * tk).sin()).collect();
    assert_eq!(step_info(&t, &y, 0.3 + 5e-7), StepInfo::default());
    assert_eq!(step_info(&t, &y, 0.3), StepInfo::default());
    assert_eq!(step_info(&[], &[], 1.0), StepInfo::default());
    assert_eq!(
        StepAccumulator::new(0.0, 1.0, 1.0).finish(),
        StepInfo::default()
    );
}

#[test]
fn never_reaching_ninety_percent_gives_no_rise_and_unsettled() {
    let duration = 10.0;
    let t = grid(0.0, duration, DT);
    let y: Vec<f64> = t.iter().map(|&tk| 0.8 * (1.0 - (-tk).exp())).collect();
    let info = step_info(&t, &y, 1.0);
    assert_eq!(info.rise_time, None);
    assert_eq!(info.settled, Some(false));
    assert_eq!(info.settled_fraction, Some(0.0));
    assert_eq!(info.settling_time, Some(duration));
    assert_eq!(info.overshoot_pct, Some(0.0));
    // |r − y| = 0.2 + 0.8 e^{−t}.
    let k1 = t.len() - 1;
    let sse = 0.2 + 0.8 * geometric_mean(9000, k1, DT, 1.0);
    assert_within(info.steady_state_error.unwrap(), sse, 1e-12, "SSE");
}

#[test]
fn sustained_oscillation_is_unsettled_at_segment_length() {
    // y = 1 − cos 2πt: ≥ 10 % once cos ≤ 0.9, ≥ 90 % once cos ≤ 0.1; peak 2 at t = 0.5.
    let duration = 10.0;
    let t = grid(0.0, duration, DT);
    let w = 2.0 * std::f64::consts::PI;
    let y: Vec<f64> = t.iter().map(|&tk| 1.0 - (w * tk).cos()).collect();
    let info = step_info(&t, &y, 1.0);
    let rise = (0.1f64.acos() - 0.9f64.acos()) / w;
    assert_within(info.rise_time.unwrap(), rise, DT + 1e-9, "rise");
    assert_within(info.overshoot_pct.unwrap(), 100.0, 1e-9, "overshoot");
    assert_eq!(info.settled, Some(false));
    assert_eq!(info.settling_time, Some(duration));
}

#[test]
fn accumulator_ignores_samples_outside_its_segment() {
    let mut acc = StepAccumulator::new(1.0, 3.0, 1.0);
    acc.push(0.5, 100.0); // before the segment: not y0
    for (t, y) in [(1.0, 0.0), (2.0, 0.5), (3.0, 0.99)] {
        acc.push(t, y);
    }
    acc.push(3.5, -100.0); // after the segment
    let info = acc.finish();
    assert_eq!(info.rise_time, Some(1.0)); // ≥ 10 % at t = 2, ≥ 90 % at t = 3
    assert_eq!(info.settling_time, Some(2.0)); // from the segment's first sample at t = 1
    assert_eq!(info.overshoot_pct, Some(0.0));
    assert_eq!(info.settled, Some(true));
    // Window t ≥ 1 + 0.9·2 = 2.8: the sample at t = 3.
    assert_within(info.steady_state_error.unwrap(), 0.01, 1e-15, "SSE");
}

// ---------------------------------------------------------------- streaming vs array style

/// python-control's step_info restated on whole arrays (index searches), plus the SSE window.
fn reference_step_info(t: &[f64], y: &[f64], r: f64) -> StepInfo {
    let y0 = y[0];
    let inf = r - y0;
    if inf.abs() < 1e-6 {
        return StepInfo::default();
    }
    let yout: Vec<f64> = y.iter().map(|v| v - y0).collect();
    let sgn = inf.signum();
    let lower = yout.iter().position(|v| sgn * (v - 0.1 * inf) >= 0.0);
    let upper = yout.iter().position(|v| sgn * (v - 0.9 * inf) >= 0.0);
    let rise_time = match (lower, upper) {
        (Some(lo), Some(hi)) => Some(t[hi] - t[lo]),
        _ => None,
    };
    let settled_index = yout
        .iter()
        .rposition(|v| (v / inf - 1.0).abs() >= 0.02)
        .map_or(0, |last| last + 1);
    let length = t[t.len() - 1] - t[0];
    let (settling_time, settled) = if settled_index < t.len() {
        (t[settled_index] - t[0], true)
    } else {
        (length, false)
    };
    let peak = yout
        .iter()
        .map(|v| sgn * v)
        .fold(f64::NEG_INFINITY, f64::max);
    let excess = peak.abs() - inf.abs();
    let overshoot = if excess > 0.0 {
        (100.0 * excess / inf).abs()
    } else {
        0.0
    };
    let window = t[0] + 0.9 * length;
    let tail: Vec<f64> = t
        .iter()
        .zip(y)
        .filter(|(&tk, _)| tk >= window - 1e-9)
        .map(|(_, &yk)| (r - yk).abs())
        .collect();
    StepInfo {
        rise_time,
        settling_time: Some(settling_time),
        overshoot_pct: Some(overshoot),
        steady_state_error: Some(tail.iter().sum::<f64>() / tail.len() as f64),
        settled: Some(settled),
        settled_fraction: Some(if settled { 1.0 } else { 0.0 }),
    }
}

proptest! {
    #[test]
    fn streaming_step_info_equals_the_array_restatement(
        t0 in -10.0f64..10.0,
        gaps in prop::collection::vec(1e-3f64..1.0, 1..120),
        values in prop::collection::vec(-2.0f64..3.0, 121),
        r in -2.0f64..3.0,
        snap in 0usize..4,
    ) {
        let mut t = vec![t0];
        for g in &gaps {
            t.push(t.last().unwrap() + g);
        }
        // Some values snapped onto the target so that the band edges are exercised.
        let y: Vec<f64> = values[..t.len()]
            .iter()
            .enumerate()
            .map(|(k, &v)| if snap > 0 && k % (snap + 1) == 0 && k > 0 { r } else { v })
            .collect();
        prop_assert_eq!(step_info(&t, &y, r), reference_step_info(&t, &y, r));
    }
}
