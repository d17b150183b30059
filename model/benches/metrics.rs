//! Cost of the streaming metrics: one physics sample of a 3-vehicle formation, and a whole
//! 60 s run at 1 ms (60 001 samples) ending in `finish`.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use nalgebra::{Vector3, Vector4};
use quadform_model::metrics::{MetricsRecorder, Sample};

fn offsets() -> Vec<Vector3<f64>> {
    vec![
        Vector3::zeros(),
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(0.5, -(3f64.sqrt()) / 2.0, 0.0),
    ]
}

struct Frame {
    position: Vec<Vector3<f64>>,
    target: Vec<Vector3<f64>>,
    setpoint: Vec<Vector3<f64>>,
    motors: Vec<Vector4<f64>>,
}

impl Frame {
    fn new(slots: &[Vector3<f64>]) -> Self {
        Frame {
            position: slots.to_vec(),
            target: slots
                .iter()
                .map(|p| p + Vector3::new(1.0, 1.0, 2.0))
                .collect(),
            setpoint: slots.to_vec(),
            motors: vec![Vector4::repeat(620.0); slots.len()],
        }
    }
    /// First-order approach to the target, so the step accumulators do real work.
    fn at(&mut self, slots: &[Vector3<f64>], t: f64) {
        let s = 1.0 - (-t / 0.8).exp();
        for (i, p) in self.position.iter_mut().enumerate() {
            *p = slots[i] + Vector3::new(1.0, 1.0, 2.0) * s;
        }
    }
    fn sample(&self, t: f64) -> Sample<'_> {
        Sample {
            t,
            position: &self.position,
            target: &self.target,
            setpoint: &self.setpoint,
            motors: &self.motors,
        }
    }
}

fn bench(c: &mut Criterion) {
    let slots = offsets();
    let duration = 60.0;
    let mut frame = Frame::new(&slots);

    // A segment longer than any benchmark, so every push does the full per-sample work.
    let horizon = 1e9;
    let mut recorder = MetricsRecorder::new(3, &slots, &[(0.0, horizon)], horizon, 100.0, 1000.0);
    let mut k = 0u64;
    c.bench_function("metrics push, 3 vehicles", |b| {
        b.iter(|| {
            let t = k as f64 * 1e-3;
            k += 1;
            frame.at(&slots, t);
            recorder.push(black_box(&frame.sample(t)));
        })
    });

    c.bench_function("metrics running_mse, 3 vehicles", |b| {
        b.iter(|| black_box(recorder.running_mse()))
    });

    c.bench_function("metrics 60 s run at 1 ms + finish, 3 vehicles", |b| {
        b.iter(|| {
            let mut recorder =
                MetricsRecorder::new(3, &slots, &[(0.0, duration)], duration, 100.0, 1000.0);
            for k in 0..=60_000u32 {
                let t = f64::from(k) * 1e-3;
                frame.at(&slots, t);
                recorder.push(&frame.sample(t));
            }
            black_box(recorder.finish())
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
