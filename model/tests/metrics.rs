//! Metrics (SPEC §8, §15) against closed forms, hand integrals, hand-made traces and an
//! array-style restatement of python-control's step_info.

use nalgebra::{Vector3, Vector4};
use proptest::prelude::*;
use quadform_model::metrics::{
    mean_std, step_info, Metrics, MetricsError, MetricsRecorder, Sample, StepAccumulator, StepInfo,
    TrapezoidIntegral,
};

const DT: f64 = 1e-3;

/// Times k·dt, k = 0..=round(duration/dt), offset by `t0`.
fn grid(t0: f64, duration: f64, dt: f64) -> Vec<f64> {
    let steps = (duration / dt).round() as usize;
    (0..=steps).map(|k| t0 + k as f64 * dt).collect()
}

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

fn assert_within(measured: f64, expected: f64, tol: f64, what: &str) {
    assert!(
        (measured - expected).abs() <= tol,
        "{what}: measured {measured}, expected {expected} (tolerance {tol})"
    );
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

// ---------------------------------------------------------------- trapezoid

#[test]
fn trapezoid_of_a_ramp_squared_has_the_textbook_error() {
    // ∫₀¹ t² dt = 1/3; the trapezoid rule with step h overestimates by (b − a) h² f''/12 = h²/6.
    for steps in [1usize, 10, 1000] {
        let h = 1.0 / steps as f64;
        let mut acc = TrapezoidIntegral::new();
        for k in 0..=steps {
            let t = k as f64 * h;
            acc.push(t, t * t);
        }
        assert_within(acc.integral(), 1.0 / 3.0 + h * h / 6.0, 1e-13, "∫ t²");
        assert_within(acc.mean(), 1.0 / 3.0 + h * h / 6.0, 1e-13, "mean t²");
    }
    let mut single = TrapezoidIntegral::new();
    assert_eq!(single.mean(), 0.0);
    single.push(2.0, 5.0);
    assert_eq!(single.mean(), 5.0);
    assert_eq!(single.integral(), 0.0);
}

proptest! {
    /// Variable spacing: the rule is exact for lines, and for t² its error is Σ h_k³/6.
    #[test]
    fn trapezoid_on_variable_grids(
        t0 in -5.0f64..5.0,
        gaps in prop::collection::vec(1e-3f64..0.5, 1..60),
        a in -3.0f64..3.0,
        b in -3.0f64..3.0,
    ) {
        let mut times = vec![t0];
        for g in &gaps {
            times.push(times.last().unwrap() + g);
        }
        let (mut line, mut square) = (TrapezoidIntegral::new(), TrapezoidIntegral::new());
        for &t in &times {
            line.push(t, a + b * t);
            square.push(t, t * t);
        }
        let t1 = *times.last().unwrap();
        let exact_line = a * (t1 - t0) + 0.5 * b * (t1 * t1 - t0 * t0);
        prop_assert!((line.integral() - exact_line).abs() <= 1e-10 * (1.0 + exact_line.abs()));
        let exact_square = (t1.powi(3) - t0.powi(3)) / 3.0 + gaps.iter().map(|h| h.powi(3) / 6.0).sum::<f64>();
        prop_assert!((square.integral() - exact_square).abs() <= 1e-10 * (1.0 + exact_square.abs()));
        prop_assert!((square.mean() - square.integral() / (t1 - t0)).abs() <= 1e-12 * (1.0 + square.mean().abs()));
    }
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

// ---------------------------------------------------------------- recorder

/// One recorder sample from owned vectors.
struct Frame {
    t: f64,
    position: Vec<Vector3<f64>>,
    target: Vec<Vector3<f64>>,
    setpoint: Vec<Vector3<f64>>,
    motors: Vec<Vector4<f64>>,
}

impl Frame {
    fn hover(t: f64, position: Vec<Vector3<f64>>, target: Vec<Vector3<f64>>) -> Self {
        let n = position.len();
        let setpoint = target.clone();
        Frame {
            t,
            position,
            target,
            setpoint,
            motors: vec![Vector4::repeat(600.0); n],
        }
    }
    fn push_into(&self, recorder: &mut MetricsRecorder) {
        recorder.push(&Sample {
            t: self.t,
            position: &self.position,
            target: &self.target,
            setpoint: &self.setpoint,
            motors: &self.motors,
        });
    }
}

fn triangle() -> Vec<Vector3<f64>> {
    vec![
        Vector3::zeros(),
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(0.5, -(3f64.sqrt()) / 2.0, 0.0),
    ]
}

#[test]
fn mse_is_the_trapezoid_time_mean_and_running_mse_follows_it() {
    // e = (t, 1 + t, −2t) on [0, 1] with step h: ∫e_x² = 1/3 + h²/6, ∫e_y² = 7/3 + h²/6,
    // ∫e_z² = 4/3 + 4h²/6 (f'' = 2, 2, 8).
    let steps = 100;
    let h = 1.0 / steps as f64;
    let mut recorder = MetricsRecorder::new(1, &[Vector3::zeros()], &[], 1.0, 100.0, 1000.0);
    assert_eq!(recorder.running_mse(), Vector3::zeros());
    assert!(!recorder.is_complete());
    for k in 0..=steps {
        assert!(!recorder.is_complete());
        let t = k as f64 * h;
        let target = Vector3::new(t, 1.0 + t, -2.0 * t);
        Frame::hover(t, vec![Vector3::zeros()], vec![target]).push_into(&mut recorder);
        let running = recorder.running_mse();
        if k == 0 {
            assert_eq!(running, Vector3::new(0.0, 1.0, 0.0)); // e(0)² at t = 0
        } else {
            // (1/t)∫₀ᵗ e_x² = t²/3 + h²/6 for a trapezoid on a uniform grid.
            assert_within(running.x, t * t / 3.0 + h * h / 6.0, 1e-13, "running mse.x");
        }
    }
    assert!(recorder.is_complete());
    let m = recorder.finish();
    let uav = &m.uavs[0];
    assert_eq!(uav.id, 1);
    assert_within(uav.mse.x, 1.0 / 3.0 + h * h / 6.0, 1e-13, "MSE x");
    assert_within(uav.mse.y, 7.0 / 3.0 + h * h / 6.0, 1e-13, "MSE y");
    assert_within(uav.mse.z, 4.0 / 3.0 + 4.0 * h * h / 6.0, 1e-13, "MSE z");
    assert_within(
        uav.rmse.y,
        (7.0f64 / 3.0 + h * h / 6.0).sqrt(),
        1e-13,
        "RMSE y",
    );
    assert_eq!(m.aggregate.mse, uav.mse);
    let running = recorder.running_mse();
    assert_eq!(
        (running.x, running.y, running.z),
        (uav.mse.x, uav.mse.y, uav.mse.z)
    );
    assert!(uav.segments.is_empty());
    assert_eq!(m.aggregate.step, Default::default());
}

#[test]
fn aggregate_rmse_is_the_mean_of_vehicle_rmses() {
    // Constant errors 1 and 3 m in x: MSE 1 and 9; MSE_x = 5, RMSE_x = (1 + 3)/2 = 2, not √5.
    let offsets = [Vector3::zeros(), Vector3::new(1.0, 0.0, 0.0)];
    let mut recorder = MetricsRecorder::new(2, &offsets, &[], 1.0, 100.0, 1000.0);
    for k in 0..=10 {
        let position = vec![Vector3::zeros(), Vector3::new(1.0, 0.0, 0.0)];
        let target = vec![Vector3::new(1.0, 0.0, 0.0), Vector3::new(4.0, 0.0, 0.0)];
        Frame::hover(k as f64 * 0.1, position, target).push_into(&mut recorder);
    }
    let m = recorder.finish();
    assert_within(m.aggregate.mse.x, 5.0, 1e-12, "MSE_x");
    assert_within(m.aggregate.rmse.x, 2.0, 1e-12, "RMSE_x");
    assert_eq!(m.uavs[1].id, 2);
}

#[test]
fn formation_and_effort_on_a_hand_made_trace() {
    let slots = triangle();
    let (w_min, w_max) = (100.0, 1000.0);
    let mut recorder = MetricsRecorder::new(3, &slots, &[], 3.0, w_min, w_max);
    let weird = Vector3::new(9.0, 9.0, 9.0); // the leader's setpoint must not matter
                                             // t = 0: everyone on its slot.
    let mut f0 = Frame::hover(0.0, slots.clone(), slots.clone());
    f0.setpoint[0] = weird;
    // t = 1: vehicle 2 at (0.25, 0, 0); one motor of vehicle 3 within 1e-6·ω_max of ω_min.
    let mut p1 = slots.clone();
    p1[1] = Vector3::new(0.25, 0.0, 0.0);
    let mut f1 = Frame::hover(1.0, p1, slots.clone());
    f1.setpoint[0] = weird;
    f1.motors = vec![Vector4::repeat(500.0); 3];
    f1.motors[2][3] = w_min + 0.5e-3;
    // t = 3: the whole triangle 5 m up (rigid: no pair error), setpoints still on the slots;
    // one motor 2e-3 below ω_max: not within 1e-3, so not saturated.
    let p2: Vec<_> = slots
        .iter()
        .map(|p| p + Vector3::new(0.0, 0.0, 5.0))
        .collect();
    let mut f2 = Frame::hover(3.0, p2, slots.clone());
    f2.motors = vec![Vector4::repeat(900.0); 3];
    f2.motors[0][0] = w_max - 2e-3;
    for f in [&f0, &f1, &f2] {
        f.push_into(&mut recorder);
    }
    recorder.set_qp_fallbacks(2);
    recorder.count_qp_fallbacks(3);
    let m = recorder.finish();

    // Pair errors at t = 1: pair12 0.25 − 1, pair23 √(0.0625 + 0.75) − 1, pair13 0.
    let e12 = -0.75f64;
    let e23 = 0.8125f64.sqrt() - 1.0;
    // Trapezoid over t = 0, 1, 3 of a value that is 0, e², 0: e²·(1/2 + 2/2) = 1.5 e², mean /3.
    let mean12 = 1.5 * e12 * e12 / 3.0;
    let mean23 = 1.5 * e23 * e23 / 3.0;
    let f = &m.formation;
    assert_within(
        f.side_rms_error,
        ((mean12 + mean23) / 3.0).sqrt(),
        1e-14,
        "side_rms_error",
    );
    assert_within(f.side_max_error, 0.75, 1e-14, "side_max_error");
    assert_within(f.min_distance.unwrap(), 0.25, 1e-14, "min_distance");
    // Keeping: vehicle 2 is 0, 0.75, 5 m from its setpoint; vehicle 3 is 0, 0, 5 m.
    assert_eq!(f.keeping_rmse.len(), 2);
    assert_within(
        f.keeping_rmse[0],
        ((0.5625 + 25.0) / 3.0f64).sqrt(),
        1e-14,
        "keeping 2",
    );
    assert_within(
        f.keeping_rmse[1],
        (25.0 / 3.0f64).sqrt(),
        1e-14,
        "keeping 3",
    );

    // Energy: the hold from t = 0 (12 motors at 600) for 1 s, from t = 1 for 2 s; t = 3 unused.
    let energy =
        12.0 * 600.0f64.powi(2) * 1.0 + (11.0 * 500.0f64.powi(2) + (w_min + 0.5e-3).powi(2)) * 2.0;
    assert_within(m.effort.energy, energy, 1e-6, "energy");
    assert_within(
        m.effort.saturation_fraction,
        1.0 / 3.0,
        1e-15,
        "saturation_fraction",
    );
    assert_eq!(m.effort.qp_fallbacks, 5.0);
}

#[test]
fn a_lone_vehicle_has_no_pairs_and_finite_json() {
    let mut recorder =
        MetricsRecorder::new(1, &[Vector3::zeros()], &[(0.0, 1.0)], 1.0, 100.0, 1000.0);
    for k in 0..=10 {
        let t = k as f64 * 0.1;
        let p = Vector3::new(0.0, 0.0, 2.0 * (1.0 - (-5.0 * t).exp()));
        Frame::hover(t, vec![p], vec![Vector3::new(0.0, 0.0, 2.0)]).push_into(&mut recorder);
    }
    let m = recorder.finish();
    assert_eq!(m.formation.side_rms_error, 0.0);
    assert_eq!(m.formation.side_max_error, 0.0);
    assert_eq!(m.formation.min_distance, None);
    assert!(m.formation.keeping_rmse.is_empty());
    let json = serde_json::to_string(&m).unwrap();
    assert!(json.contains("\"min_distance\":null"), "{json}");
    let back: Metrics = serde_json::from_str(&json).unwrap();
    assert_eq!(back.formation, m.formation);
}

/// First-order responses from y0 toward each segment's target.
fn piecewise_first_order(
    segments: &[(f64, f64, f64)],
    y_start: f64,
    tau: f64,
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let (mut t, mut y, mut r) = (Vec::new(), Vec::new(), Vec::new());
    let mut y0 = y_start;
    for (j, &(start, end, target)) in segments.iter().enumerate() {
        let steps = ((end - start) / DT).round() as usize;
        let first = if j == 0 { 0 } else { 1 };
        for k in first..=steps {
            let tk = start + k as f64 * DT;
            t.push(tk);
            y.push(target + (y0 - target) * (-(tk - start) / tau).exp());
            // Right-continuous target: the next segment's value at the boundary sample.
            let next = segments.get(j + 1).map_or(target, |s| s.2);
            r.push(if k == steps { next } else { target });
        }
        y0 = *y.last().unwrap();
    }
    (t, y, r)
}

#[test]
fn recorder_step_metrics_per_segment_match_step_info_on_the_slices() {
    let plan = [(0.0, 2.0, 1.0), (2.0, 4.0, -1.0), (4.0, 6.0, -1.0)];
    let (t, y, r) = piecewise_first_order(&plan, 0.0, 0.1);
    let spans: Vec<(f64, f64)> = plan.iter().map(|s| (s.0, s.1)).collect();
    let mut recorder = MetricsRecorder::new(1, &[Vector3::zeros()], &spans, 6.0, 100.0, 1000.0);
    for k in 0..t.len() {
        let p = Vector3::new(y[k], 0.5, 0.0);
        let target = Vector3::new(r[k], 0.5, 0.0);
        Frame::hover(t[k], vec![p], vec![target]).push_into(&mut recorder);
    }
    let m = recorder.finish();
    let uav = &m.uavs[0];
    assert_eq!(uav.segments.len(), 3);
    for (j, &(start, end, target)) in plan.iter().enumerate() {
        // Both end points belong to the segment.
        let idx: Vec<usize> = (0..t.len())
            .filter(|&k| t[k] >= start - 1e-9 && t[k] <= end + 1e-9)
            .collect();
        let ts: Vec<f64> = idx.iter().map(|&k| t[k]).collect();
        let ys: Vec<f64> = idx.iter().map(|&k| y[k]).collect();
        assert_eq!(
            uav.segments[j].x,
            step_info(&ts, &ys, target),
            "segment {j}"
        );
        assert_eq!(uav.segments[j].y, StepInfo::default(), "y does not move");
        assert_eq!(uav.segments[j].z, StepInfo::default(), "z does not move");
    }
    // The third segment holds the value the second ended at: |r − y0| < 1e-6 → no move.
    assert_eq!(uav.segments[2].x, StepInfo::default());
    assert!(uav.segments[1].x.rise_time.is_some());
    assert_eq!(uav.step, uav.segments[0]);
    assert_eq!(m.aggregate.step, uav.step);
}

#[test]
fn vehicle_average_of_step_metrics() {
    // Vehicle 1 settles (first order), vehicle 2 stops at 80 % (no rise, unsettled).
    let duration = 5.0;
    let offsets = [Vector3::zeros(), Vector3::new(1.0, 0.0, 0.0)];
    let mut recorder =
        MetricsRecorder::new(2, &offsets, &[(0.0, duration)], duration, 100.0, 1000.0);
    let t = grid(0.0, duration, DT);
    let (mut z1, mut z2) = (Vec::new(), Vec::new());
    for &tk in &t {
        z1.push(1.0 - (-tk / 0.4).exp());
        z2.push(0.8 * (1.0 - (-tk / 0.4).exp()));
        let position = vec![
            Vector3::new(0.0, 0.0, z1[z1.len() - 1]),
            Vector3::new(1.0, 0.0, z2[z2.len() - 1]),
        ];
        let target = vec![Vector3::new(0.0, 0.0, 1.0), Vector3::new(1.0, 0.0, 1.0)];
        Frame::hover(tk, position, target).push_into(&mut recorder);
    }
    let m = recorder.finish();
    let (a, b) = (step_info(&t, &z1, 1.0), step_info(&t, &z2, 1.0));
    assert_eq!(m.uavs[0].step.z, a);
    assert_eq!(m.uavs[1].step.z, b);
    let avg = m.aggregate.step.z;
    assert_eq!(avg.rise_time, None, "vehicle 2 never reaches 90 %");
    assert_eq!(avg.settled, Some(false));
    assert_eq!(avg.settled_fraction, Some(0.5));
    assert_within(
        avg.settling_time.unwrap(),
        (a.settling_time.unwrap() + duration) / 2.0,
        1e-12,
        "settling",
    );
    assert_within(
        avg.steady_state_error.unwrap(),
        (a.steady_state_error.unwrap() + b.steady_state_error.unwrap()) / 2.0,
        1e-15,
        "SSE",
    );
    assert_eq!(avg.overshoot_pct, Some(0.0));
    assert_eq!(m.aggregate.step.x, StepInfo::default());
}

/// Compares two JSON trees, numbers to a relative 1e-12.
fn assert_json_close(a: &serde_json::Value, b: &serde_json::Value, path: &str) {
    use serde_json::Value;
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!(
                (x - y).abs() <= 1e-12 * (1.0 + x.abs()),
                "{path}: {x} vs {y}"
            );
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{path}");
            for (k, (u, v)) in x.iter().zip(y).enumerate() {
                assert_json_close(u, v, &format!("{path}[{k}]"));
            }
        }
        (Value::Object(x), Value::Object(y)) => {
            assert_eq!(x.len(), y.len(), "{path}");
            for (key, u) in x {
                assert_json_close(u, &y[key], &format!("{path}.{key}"));
            }
        }
        _ => assert_eq!(a, b, "{path}"),
    }
}

#[test]
fn recorder_snapshot_resumes_to_the_same_metrics() {
    let slots = triangle();
    let make = || MetricsRecorder::new(3, &slots, &[(0.0, 2.0), (2.0, 4.0)], 4.0, 100.0, 1000.0);
    let frame = |k: usize| {
        let t = k as f64 * 0.01;
        let target: Vec<_> = slots
            .iter()
            .map(|p| p + Vector3::new(1.0, 1.0, 2.0))
            .collect();
        let position: Vec<_> = slots
            .iter()
            .enumerate()
            .map(|(i, p)| {
                p + Vector3::new(1.0, 1.0, 2.0) * (1.0 - (-t / (0.3 + 0.1 * i as f64)).exp())
            })
            .collect();
        let mut f = Frame::hover(t, position, target);
        f.motors[1][2] = 600.0 + 50.0 * (3.0 * t).sin();
        f
    };
    let mut straight = make();
    let mut first_half = make();
    for k in 0..=400 {
        frame(k).push_into(&mut straight);
        if k <= 150 {
            frame(k).push_into(&mut first_half);
        }
    }
    let snapshot = serde_json::to_string(&first_half).unwrap();
    let mut resumed: MetricsRecorder = serde_json::from_str(&snapshot).unwrap();
    let clone = resumed.clone();
    assert_eq!(clone, resumed);
    for k in 151..=400 {
        frame(k).push_into(&mut resumed);
    }
    let a = serde_json::to_value(straight.finish()).unwrap();
    let b = serde_json::to_value(resumed.finish()).unwrap();
    assert_json_close(&a, &b, "metrics");
}

// ---------------------------------------------------------------- mean and std over runs

fn base_metrics() -> Metrics {
    let offsets = [Vector3::zeros(), Vector3::new(1.0, 0.0, 0.0)];
    let mut recorder = MetricsRecorder::new(2, &offsets, &[(0.0, 1.0)], 1.0, 100.0, 1000.0);
    for k in 0..=10 {
        let t = k as f64 * 0.1;
        let position = vec![Vector3::zeros(), Vector3::new(1.0, 0.0, 0.0)];
        Frame::hover(t, position.clone(), position).push_into(&mut recorder);
    }
    recorder.finish()
}

fn step(rise: Option<f64>, settling: f64, settled: bool) -> StepInfo {
    StepInfo {
        rise_time: rise,
        settling_time: Some(settling),
        overshoot_pct: Some(10.0 * settling),
        steady_state_error: Some(0.01 * settling),
        settled: Some(settled),
        settled_fraction: Some(if settled { 1.0 } else { 0.0 }),
    }
}

#[test]
fn mean_std_on_known_inputs() {
    let mut a = base_metrics();
    let mut b = a.clone();
    let mut c = a.clone();
    // Values 1, 2, 6: mean 3, population std √(14/3).
    for (m, v) in [(&mut a, 1.0), (&mut b, 2.0), (&mut c, 6.0)] {
        m.uavs[1].mse.z = v;
        m.formation.keeping_rmse[0] = 2.0 * v;
        m.effort.qp_fallbacks = v;
        m.formation.min_distance = Some(v);
    }
    a.uavs[0].step.z = step(Some(1.0), 2.0, true);
    b.uavs[0].step.z = step(Some(3.0), 4.0, false);
    c.uavs[0].step.z = step(None, 4.0, false);

    let (mean, std) = mean_std(&[a.clone(), b.clone(), c.clone()]).unwrap();
    let sd = (14.0f64 / 3.0).sqrt();
    assert_within(mean.uavs[1].mse.z, 3.0, 1e-15, "mean");
    assert_within(std.uavs[1].mse.z, sd, 1e-15, "std");
    assert_within(mean.formation.keeping_rmse[0], 6.0, 1e-15, "mean keeping");
    assert_within(
        std.formation.keeping_rmse[0],
        2.0 * sd,
        1e-14,
        "std keeping",
    );
    assert_within(mean.effort.qp_fallbacks, 3.0, 1e-15, "mean fallbacks");
    assert_within(
        mean.formation.min_distance.unwrap(),
        3.0,
        1e-15,
        "mean min_distance",
    );
    assert_eq!(
        mean.uavs[0].step.z.rise_time, None,
        "one run has no rise time"
    );
    // Settling 2, 4, 4 (the unsettled runs at the segment length): mean 10/3, std √(8/9).
    assert_within(
        mean.uavs[0].step.z.settling_time.unwrap(),
        10.0 / 3.0,
        1e-15,
        "settling",
    );
    assert_within(
        std.uavs[0].step.z.settling_time.unwrap(),
        (8.0f64 / 9.0).sqrt(),
        1e-15,
        "settling std",
    );
    assert_within(
        mean.uavs[0].step.z.settled_fraction.unwrap(),
        1.0 / 3.0,
        1e-15,
        "settled fraction",
    );
    assert_eq!(mean.uavs[0].step.z.settled, Some(false));
    assert_eq!(std.uavs[0].step.z.settled, None);
    assert_eq!(mean.uavs[1].id, 2);
    assert_eq!(std.uavs[1].id, 2);

    let (mean2, std2) = mean_std(&[a.clone(), b.clone()]).unwrap();
    assert_within(
        mean2.uavs[0].step.z.rise_time.unwrap(),
        2.0,
        1e-15,
        "rise mean",
    );
    assert_within(
        std2.uavs[0].step.z.rise_time.unwrap(),
        1.0,
        1e-15,
        "rise std",
    );

    // One run: itself, with zero spread.
    let (mean1, std1) = mean_std(std::slice::from_ref(&a)).unwrap();
    assert_eq!(mean1, a);
    assert_eq!(std1.uavs[1].mse.z, 0.0);
    assert_eq!(std1.effort.energy, 0.0);
}

#[test]
fn mean_std_rejects_empty_and_mismatched_runs() {
    assert_eq!(mean_std(&[]), Err(MetricsError::NoRuns));
    let a = base_metrics();
    let mut b = a.clone();
    b.uavs.pop();
    match mean_std(&[a.clone(), b]) {
        Err(MetricsError::ShapeMismatch {
            run: 1,
            field,
            expected: 2,
            found: 1,
        }) => {
            assert_eq!(field, "metrics.uavs");
        }
        other => panic!("expected a shape mismatch, got {other:?}"),
    }
    let mut c = a.clone();
    c.uavs[0].id = 7;
    assert!(matches!(
        mean_std(&[a, c]),
        Err(MetricsError::IdMismatch { run: 1, .. })
    ));
}
