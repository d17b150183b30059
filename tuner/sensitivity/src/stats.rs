//! Small statistics helpers: bootstrap settings, the normal quantile, sample standard
//! deviation, seeded streams.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Bootstrap settings of the confidence half-widths.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bootstrap {
    /// Number of resamples.
    pub resamples: usize,
    /// Confidence level in (0, 1).
    pub confidence: f64,
}

/// The ChaCha8 stream of a plan's design (Morris trajectories).
pub fn design_rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// The ChaCha8 stream of bootstrap resample `b` (0-based): stream b + 1 of the plan's seed, so
/// every resample is independent of the others, of the design, and of the thread that draws it.
pub fn resample_rng(seed: u64, b: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(b as u64 + 1);
    rng
}

/// Standard normal CDF Φ(z) = erfc(−z/√2)/2.
pub fn normal_cdf(z: f64) -> f64 {
    0.5 * libm::erfc(-z / std::f64::consts::SQRT_2)
}

/// Standard normal quantile Φ⁻¹(p) for p ∈ (0, 1), by bisection on [`normal_cdf`] to the last bit
/// (NaN outside (0, 1)).
pub fn normal_quantile(p: f64) -> f64 {
    if !(p > 0.0 && p < 1.0) {
        return f64::NAN;
    }
    let (mut lo, mut hi) = (-40.0_f64, 40.0_f64);
    loop {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            return mid;
        }
        if normal_cdf(mid) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
}

/// The z of a two-sided confidence level, Φ⁻¹(0.5 + level/2) (1.959964 for 0.95).
pub fn z_value(level: f64) -> f64 {
    normal_quantile(0.5 + 0.5 * level)
}

/// Sample standard deviation (divisor n − 1); NaN for fewer than two values.
pub fn std_dev(x: &[f64]) -> f64 {
    if x.len() < 2 {
        return f64::NAN;
    }
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    (x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0)).sqrt()
}

/// Confidence half-width of each component: z × the standard deviation over the bootstrap
/// replicates `reps[b][i]` (as SALib's `*_conf`).
pub fn half_widths(reps: &[Vec<f64>], dims: usize, z: f64) -> Vec<f64> {
    (0..dims)
        .map(|i| {
            let column: Vec<f64> = reps.iter().map(|r| r[i]).collect();
            z * std_dev(&column)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_match_tables() {
        // Published values of Φ⁻¹: 0.975 → 1.959963984540054, 0.995 → 2.5758293035489, 0.5 → 0.
        assert!((normal_quantile(0.975) - 1.959963984540054).abs() < 1e-12);
        assert!((normal_quantile(0.995) - 2.5758293035489004).abs() < 1e-12);
        assert!(normal_quantile(0.5).abs() < 1e-15);
        assert!((z_value(0.90) - 1.6448536269514722).abs() < 1e-12);
        assert!(normal_quantile(1.0).is_nan());
    }

    #[test]
    fn std_dev_is_sample_std() {
        // Values 2, 4, 4, 4, 5, 5, 7, 9: sum of squared deviations 32, n − 1 = 7.
        let s = std_dev(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]);
        assert!((s - (32.0_f64 / 7.0).sqrt()).abs() < 1e-15);
    }
}
