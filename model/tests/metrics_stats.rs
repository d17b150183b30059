//! Mean and standard deviation of whole metrics records over runs (design §8).

use nalgebra::Vector3;
use quadform_model::metrics::{mean_std, Metrics, MetricsError, MetricsRecorder, StepInfo};

mod common {
    pub mod metrics_fixtures;
}
use common::metrics_fixtures::{assert_within, Frame};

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
