//! Hand-made traces shared by the metrics tests: the sample grid, a tolerance check and one
//! recorder sample from owned vectors.
#![allow(dead_code)] // each test binary uses a part

use nalgebra::{Vector3, Vector4};
use quadform_model::metrics::{MetricsRecorder, Sample};

/// Sample spacing of the hand-made traces, s.
pub const DT: f64 = 1e-3;

/// Times k·dt, k = 0..=round(duration/dt), offset by `t0`.
pub fn grid(t0: f64, duration: f64, dt: f64) -> Vec<f64> {
    let steps = (duration / dt).round() as usize;
    (0..=steps).map(|k| t0 + k as f64 * dt).collect()
}

pub fn assert_within(measured: f64, expected: f64, tol: f64, what: &str) {
    assert!(
        (measured - expected).abs() <= tol,
        "{what}: measured {measured}, expected {expected} (tolerance {tol})"
    );
}

/// One recorder sample from owned vectors.
pub struct Frame {
    pub t: f64,
    pub position: Vec<Vector3<f64>>,
    pub target: Vec<Vector3<f64>>,
    pub setpoint: Vec<Vector3<f64>>,
    pub motors: Vec<Vector4<f64>>,
}

impl Frame {
    pub fn hover(t: f64, position: Vec<Vector3<f64>>, target: Vec<Vector3<f64>>) -> Self {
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
    pub fn push_into(&self, recorder: &mut MetricsRecorder) {
        recorder.push(&Sample {
            t: self.t,
            position: &self.position,
            target: &self.target,
            setpoint: &self.setpoint,
            motors: &self.motors,
        });
    }
}
