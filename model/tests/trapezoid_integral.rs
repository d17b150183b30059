//! The streaming trapezoid rule behind every time mean of the metrics (design §8).

use proptest::prelude::*;
use quadform_model::metrics::TrapezoidIntegral;

mod common {
    pub mod metrics_fixtures;
}
use common::metrics_fixtures::assert_within;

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
