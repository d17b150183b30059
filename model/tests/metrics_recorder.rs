//! The per-run metrics recorder (design §8, §15) on hand-made traces: tracking MSE, formation
//! geometry, effort, per-segment step metrics, vehicle averages and snapshot resumption.

use nalgebra::{Vector3, Vector4};
use quadform_model::metrics::{step_info, Metrics, MetricsRecorder, StepInfo};

mod common {
    pub mod metrics_fixtures;
}
use common::metrics_fixtures::{assert_within, grid, Frame, DT};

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

/// Oracle: brute force over the hand-made trace. Vehicle 2 passes vehicle 1 twice: its
/// distance is |1 − t| on [0, 2], then |3 − t| on [2, 4] (samples every 0.01 s). Below 0.305 m
/// (a threshold between sample distances) the near samples are t = 0.70 … 1.30 and
/// 2.70 … 3.30: each held 0.01 s until the next, 2 × 61 × 0.01 = 1.22 s in 2 episodes. The
/// default threshold, 0.3 m, is checked by counting the samples directly.
#[test]
fn near_misses_are_the_time_and_episodes_below_the_threshold() {
    let offsets = [Vector3::zeros(), Vector3::new(1.0, 0.0, 0.0)];
    let times: Vec<f64> = (0..=400).map(|k| k as f64 * 0.01).collect();
    let x = |t: f64| if t <= 2.0 { 1.0 - t } else { 3.0 - t };
    let run = |recorder: &mut MetricsRecorder| {
        for &t in &times {
            let position = vec![Vector3::zeros(), Vector3::new(x(t), 0.0, 0.0)];
            Frame::hover(t, position.clone(), position).push_into(recorder);
        }
        recorder.finish().formation
    };
    let mut r =
        MetricsRecorder::new(2, &offsets, &[], 4.0, 100.0, 1000.0).with_near_miss_distance(0.305);
    let f = run(&mut r);
    assert_within(f.near_miss_time, 1.22, 1e-9, "near-miss time");
    assert_eq!(f.near_miss_episodes, 2.0);
    // Default 0.3 m: the brute-force count of held near samples and of their starts.
    let mut r = MetricsRecorder::new(2, &offsets, &[], 4.0, 100.0, 1000.0);
    let f = run(&mut r);
    let near: Vec<bool> = times.iter().map(|&t| x(t).abs() < 0.3).collect();
    let held: f64 = (0..times.len() - 1)
        .filter(|&k| near[k])
        .map(|k| times[k + 1] - times[k])
        .sum();
    let starts = (0..times.len())
        .filter(|&k| near[k] && (k == 0 || !near[k - 1]))
        .count();
    assert_within(f.near_miss_time, held, 1e-12, "near-miss time at 0.3 m");
    assert_eq!(f.near_miss_episodes, starts as f64);
    assert!(held > 1.0 && starts == 2);
    // A threshold of 0: no distance is below it.
    let mut r =
        MetricsRecorder::new(2, &offsets, &[], 4.0, 100.0, 1000.0).with_near_miss_distance(0.0);
    let f = run(&mut r);
    assert_eq!((f.near_miss_time, f.near_miss_episodes), (0.0, 0.0));
}
