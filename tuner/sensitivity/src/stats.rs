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

/// Standard normal quantile Φ⁻¹(p) in closed form: Wichura's algorithm AS 241 (PPND16, Applied
/// Statistics 37, 1988), relative error about 1e-16 over (0, 1); ±∞ at 0 and 1, NaN outside.
/// Used to map design points through normal and lognormal distributions, where the bisection
/// of [`normal_quantile`] would cost a hundred erfc calls per value.
// The coefficients are AS 241's as published (more digits than an f64 holds).
#[allow(clippy::excessive_precision)]
pub fn inverse_normal_cdf(p: f64) -> f64 {
    if p.is_nan() || !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    if p == 0.0 {
        return f64::NEG_INFINITY;
    }
    if p == 1.0 {
        return f64::INFINITY;
    }
    let q = p - 0.5;
    if q.abs() <= 0.425 {
        let r = 0.180625 - q * q;
        return q
            * (((((((2509.0809287301226727 * r + 33430.575583588128105) * r
                + 67265.770927008700853)
                * r
                + 45921.953931549871457)
                * r
                + 13731.693765509461125)
                * r
                + 1971.5909503065514427)
                * r
                + 133.14166789178437745)
                * r
                + 3.387132872796366608)
            / (((((((5226.495278852545925 * r + 28729.085735721942674) * r
                + 39307.89580009271061)
                * r
                + 21213.794301586595867)
                * r
                + 5394.1960214247511077)
                * r
                + 687.1870074920579083)
                * r
                + 42.313330701600911252)
                * r
                + 1.0);
    }
    let tail = if q < 0.0 { p } else { 1.0 - p };
    let r = (-tail.ln()).sqrt();
    let x = if r <= 5.0 {
        let r = r - 1.6;
        (((((((7.7454501427834140764e-4 * r + 0.0227238449892691845833) * r
            + 0.24178072517745061177)
            * r
            + 1.27045825245236838258)
            * r
            + 3.64784832476320460504)
            * r
            + 5.7694972214606914055)
            * r
            + 4.6303378461565452959)
            * r
            + 1.42343711074968357734)
            / (((((((1.05075007164441684324e-9 * r + 5.475938084995344946e-4) * r
                + 0.0151986665636164571966)
                * r
                + 0.14810397642748007459)
                * r
                + 0.68976733498510000455)
                * r
                + 1.6763848301838038494)
                * r
                + 2.05319162663775882187)
                * r
                + 1.0)
    } else {
        let r = r - 5.0;
        (((((((2.01033439929228813265e-7 * r + 2.71155556874348757815e-5) * r
            + 0.0012426609473880784386)
            * r
            + 0.026532189526576123093)
            * r
            + 0.29656057182850489123)
            * r
            + 1.7848265399172913358)
            * r
            + 5.4637849111641143699)
            * r
            + 6.6579046435011037772)
            / (((((((2.04426310338993978564e-15 * r + 1.4215117583164458887e-7) * r
                + 1.8463183175100546818e-5)
                * r
                + 7.868691311456132591e-4)
                * r
                + 0.0148753612908506148525)
                * r
                + 0.13692988092273580531)
                * r
                + 0.59983220655588793769)
                * r
                + 1.0)
    };
    if q < 0.0 {
        -x
    } else {
        x
    }
}

/// Standard normal upper tail 1 − Φ(z) = erfc(z/√2)/2, accurate far into the tail.
pub fn normal_sf(z: f64) -> f64 {
    0.5 * libm::erfc(z / std::f64::consts::SQRT_2)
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
    fn closed_form_quantile_agrees_with_the_bisection_on_erfc() {
        // AS 241 against the bisection on libm's erfc, from the far tails to the centre.
        for k in 1..2000 {
            let p = k as f64 / 2000.0;
            for p in [p, p * 1e-10] {
                let (a, b) = (inverse_normal_cdf(p), normal_quantile(p));
                assert!(
                    (a - b).abs() <= 1e-14 * b.abs().max(1.0),
                    "p = {p}: {a} vs {b}"
                );
            }
            // The upper half mirrors the lower (up to the rounding of 1 - p).
            assert!((inverse_normal_cdf(1.0 - p) + inverse_normal_cdf(p)).abs() < 1e-12);
        }
        assert_eq!(inverse_normal_cdf(0.0), f64::NEG_INFINITY);
        assert_eq!(inverse_normal_cdf(1.0), f64::INFINITY);
        assert!(inverse_normal_cdf(1.5).is_nan());
        assert!((normal_sf(3.0) - (1.0 - normal_cdf(3.0))).abs() < 1e-15);
    }

    #[test]
    fn std_dev_is_sample_std() {
        // Values 2, 4, 4, 4, 5, 5, 7, 9: sum of squared deviations 32, n − 1 = 7.
        let s = std_dev(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]);
        assert!((s - (32.0_f64 / 7.0).sqrt()).abs() < 1e-15);
    }
}
