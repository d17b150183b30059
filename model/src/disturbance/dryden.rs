//! Mean wind profile and Dryden turbulence, MIL-F-8785C low-altitude model (design §7).
//!
//! Parameters at the leader's altitude h (clamped to the low-altitude range 10 ft ..= 1000 ft;
//! the floor is the design document's, the ceiling is where MIL-F-8785C's low-altitude formulas end and
//! σ_u = σ_w, L_u = L_w = h):
//! σ_w = 0.1 W20, σ_u = σ_v = σ_w/(0.177 + 0.000823 h_ft)^0.4,
//! L_w = h_ft, L_u = L_v = h_ft/(0.177 + 0.000823 h_ft)^1.2 (ft, converted to m),
//! airspeed V = max(W(h), 1 m/s) with W the mean wind profile.
//!
//! Shaping filters, in time constants T = L/V (Taylor's frozen field advected at V):
//! - u: first order, H_u(s) ∝ 1/(1 + T_u s). Autocorrelation σ_u² exp(−|τ|/T_u).
//! - v, w: the standard Dryden second-order forms H(s) ∝ (1 + √3 T s)/(1 + T s)², kept so that
//!   their spectra are MIL-F-8785C's σ² (L/πV)(1 + 3(Lω/V)²)/(1 + (Lω/V)²)². Autocorrelation
//!   σ² (1 − |τ|/(2T)) exp(−|τ|/T).
//!
//! White-noise convention: the MIL spectra are one-sided, Φ(ω) with ∫₀^∞ Φ dω = σ². Rather than
//! feeding sampled "white noise" of some intensity into a discretised filter (the classic
//! source of a √(π/Δt) error in σ), each filter is written in normalised time t/T with unit
//! output variance and propagated by its exact transition: the state x over a step Δ becomes
//! Φ x + L n with Φ = exp(A δ), δ = Δ/T, L Lᵀ = Q(δ) = ∫₀^δ exp(A s) B Bᵀ exp(Aᵀ s) ds and
//! n ~ N(0, I). In normalised time the stationary covariance P∞ does not depend on T, so when
//! the altitude (hence T and σ) changes between steps the state stays exactly stationary and
//! the output σ · y has exactly the requested σ at every step, for any Δ.
//!
//! Normalised second-order filter, Jordan form: z₁' = −z₁ + n, z₂' = −z₂ + z₁,
//! y = √3 z₁ + (1 − √3) z₂ (partial fractions of (1 + √3 p)/(1 + p)²), unit white-noise
//! intensity. P∞ = [[1/2, 1/4], [1/4, 1/4]], so y has variance 1. Φ(δ) = e^{−δ} [[1, 0], [δ, 1]],
//! Q(δ)ᵢⱼ = ∫₀^δ s^{i+j} e^{−2s} ds (i, j ∈ {0, 1}), computed from regularised incomplete gamma
//! functions without cancellation.

use nalgebra::Vector3;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::error::ConfigError;
use crate::sim::check;

use crate::rng::Stream;

/// One foot, m.
pub const FOOT: f64 = 0.3048;
/// The reference height of W20, 20 ft, m.
pub const W20_HEIGHT: f64 = 20.0 * FOOT;
/// The mean wind profile's floor, 10 ft, m.
pub const PROFILE_FLOOR: f64 = 10.0 * FOOT;

/// Mean wind speed at height `h` (m) for the 20 ft wind `w20` (m/s):
/// W(h) = W20 (max(h, 3.048 m)/6.096 m)^(1/7), m/s.
pub fn mean_wind_speed(w20: f64, h: f64) -> f64 {
    w20 * (h.max(PROFILE_FLOOR) / W20_HEIGHT).powf(1.0 / 7.0)
}

/// Dryden parameters at one altitude.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DrydenParams {
    /// The altitude used, after clamping to [10, 1000] ft, m.
    pub altitude: f64,
    /// Airspeed V = max(W(altitude), 1 m/s), m/s.
    pub airspeed: f64,
    /// Standard deviations (σ_u, σ_v, σ_w), m/s.
    pub sigma: Vector3<f64>,
    /// Scale lengths (L_u, L_v, L_w), m.
    pub length: Vector3<f64>,
}

impl DrydenParams {
    /// Parameters for the 20 ft wind `w20` (m/s) at the leader's altitude `h` (m). A NaN
    /// altitude is treated as the floor.
    pub fn new(w20: f64, h: f64) -> Self {
        let h_ft = if h.is_nan() {
            10.0
        } else {
            (h / FOOT).clamp(10.0, 1000.0)
        };
        let altitude = h_ft * FOOT;
        let airspeed = mean_wind_speed(w20, altitude).max(1.0);
        let base = 0.177 + 0.000823 * h_ft;
        let sigma_w = 0.1 * w20;
        let sigma_uv = sigma_w / base.powf(0.4);
        let length_uv = h_ft / base.powf(1.2) * FOOT;
        Self {
            altitude,
            airspeed,
            sigma: Vector3::new(sigma_uv, sigma_uv, sigma_w),
            length: Vector3::new(length_uv, length_uv, altitude),
        }
    }

    /// Time constants T = L/V of (u, v, w), s.
    pub fn time_constant(&self) -> Vector3<f64> {
        self.length / self.airspeed
    }
}

/// Exact transition of the normalised second-order filter over δ = Δ/T.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct SecondOrderStep {
    delta: f64,
    /// e^{−δ}.
    decay: f64,
    /// Cholesky factor of Q(δ): [[l11, 0], [l21, l22]].
    l11: f64,
    l21: f64,
    l22: f64,
}

/// Regularised lower incomplete gamma P(k, x) for k = 1, 2, 3, x ≥ 0.
fn lower_gamma_123(x: f64) -> [f64; 3] {
    if x <= 1.0 {
        // e^{−x} Σ_{k ≥ n} x^k/k!: positive terms only, no cancellation.
        let mut term = x * x * x / 6.0;
        let mut tail = 0.0;
        let mut k = 3.0;
        while term > 1e-18 * tail {
            tail += term;
            k += 1.0;
            term *= x / k;
        }
        let p3 = tail;
        let p2 = p3 + x * x / 2.0;
        let p1 = p2 + x;
        let e = (-x).exp();
        [e * p1, e * p2, e * p3]
    } else {
        let e = (-x).exp();
        [
            -(-x).exp_m1(),
            1.0 - e * (1.0 + x),
            1.0 - e * (1.0 + x + x * x / 2.0),
        ]
    }
}

impl SecondOrderStep {
    fn new(delta: f64) -> Self {
        // Q11 = ∫ e^{−2s} = P(1, 2δ)/2, Q12 = ∫ s e^{−2s} = P(2, 2δ)/4, Q22 = ∫ s² e^{−2s} = P(3, 2δ)/4.
        let [p1, p2, p3] = lower_gamma_123(2.0 * delta);
        let (q11, q12, q22) = (p1 / 2.0, p2 / 4.0, p3 / 4.0);
        let l11 = q11.sqrt();
        let l21 = if l11 > 0.0 { q12 / l11 } else { 0.0 };
        let l22 = (q22 - l21 * l21).max(0.0).sqrt();
        Self {
            delta,
            decay: (-delta).exp(),
            l11,
            l21,
            l22,
        }
    }
}

/// The stationary unit-variance first-order state's transition over δ.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct FirstOrderStep {
    delta: f64,
    a: f64,
    b: f64,
}

impl FirstOrderStep {
    fn new(delta: f64) -> Self {
        Self {
            delta,
            a: (-delta).exp(),
            b: (-(-2.0 * delta).exp_m1()).sqrt(),
        }
    }
}

/// Output of the normalised second-order filter.
fn second_order_output(z: [f64; 2]) -> f64 {
    3f64.sqrt() * z[0] + (1.0 - 3f64.sqrt()) * z[1]
}

/// The shared turbulence field: one stream, normalised filter states, cached transitions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct Turbulence {
    rng: ChaCha8Rng,
    /// Unit-variance u state.
    u: f64,
    /// Normalised v and w filter states (z₁, z₂).
    v: [f64; 2],
    w: [f64; 2],
    u_step: FirstOrderStep,
    v_step: SecondOrderStep,
    w_step: SecondOrderStep,
    /// Parameters in effect for the current step.
    params: DrydenParams,
}

/// A draw from the normalised second-order filter's stationary distribution N(0, P∞).
fn stationary_second_order(rng: &mut ChaCha8Rng) -> [f64; 2] {
    // Cholesky of P∞ = [[1/2, 1/4], [1/4, 1/4]]: [[1/√2, 0], [√2/4, 1/√8]].
    let n1: f64 = rng.sample(StandardNormal);
    let n2: f64 = rng.sample(StandardNormal);
    [n1 / 2f64.sqrt(), n1 * 2f64.sqrt() / 4.0 + n2 / 8f64.sqrt()]
}

impl Turbulence {
    /// The field for `seed`, started from its stationary distribution, parameters at `h`.
    pub(crate) fn new(seed: u64, w20: f64, h: f64) -> Self {
        let mut rng = Stream::Turbulence.rng(seed);
        let u: f64 = rng.sample(StandardNormal);
        let v = stationary_second_order(&mut rng);
        let w = stationary_second_order(&mut rng);
        Self {
            rng,
            u,
            v,
            w,
            u_step: FirstOrderStep::new(0.0),
            v_step: SecondOrderStep::new(0.0),
            w_step: SecondOrderStep::new(0.0),
            params: DrydenParams::new(w20, h),
        }
    }

    /// Propagates the field over `step` seconds with the parameters in effect during the step.
    pub(crate) fn propagate(&mut self, step: f64) {
        let inv_t = self.params.airspeed * self.params.length.map(|l| 1.0 / l);
        let (du, dv, dw) = (step * inv_t.x, step * inv_t.y, step * inv_t.z);
        // Parameters are constant while the leader stays below 10 ft or holds its altitude, so
        // the transitions are recomputed only when δ changes.
        if self.u_step.delta != du {
            self.u_step = FirstOrderStep::new(du);
        }
        if self.v_step.delta != dv {
            self.v_step = SecondOrderStep::new(dv);
        }
        if self.w_step.delta != dw {
            self.w_step = SecondOrderStep::new(dw);
        }
        let n: f64 = self.rng.sample(StandardNormal);
        self.u = self.u_step.a * self.u + self.u_step.b * n;
        self.v = Self::step2(&self.v_step, self.v, &mut self.rng);
        self.w = Self::step2(&self.w_step, self.w, &mut self.rng);
    }

    fn step2(c: &SecondOrderStep, z: [f64; 2], rng: &mut ChaCha8Rng) -> [f64; 2] {
        let n1: f64 = rng.sample(StandardNormal);
        let n2: f64 = rng.sample(StandardNormal);
        [
            c.decay * z[0] + c.l11 * n1,
            c.decay * (c.delta * z[0] + z[1]) + c.l21 * n1 + c.l22 * n2,
        ]
    }

    /// Sets the parameters for the coming step (leader altitude `h`, m).
    pub(crate) fn set_altitude(&mut self, w20: f64, h: f64) {
        self.params = DrydenParams::new(w20, h);
    }

    /// The parameters in effect.
    pub(crate) fn params(&self) -> &DrydenParams {
        &self.params
    }

    /// Turbulence components (u, v, w), m/s.
    pub(crate) fn components(&self) -> Vector3<f64> {
        let y = Vector3::new(
            self.u,
            second_order_output(self.v),
            second_order_output(self.w),
        );
        self.params.sigma.component_mul(&y)
    }
}

impl Turbulence {
    /// Checks a turbulence process restored from a snapshot (design §10.4): finite filter
    /// states, step coefficients that are the ones of their step, usable parameters.
    pub(crate) fn check_restored(&self) -> Result<(), ConfigError> {
        check::finite("u", self.u)?;
        check::finite_all("v", &self.v)?;
        check::finite_all("w", &self.w)?;
        let coefficients = |name: &str, delta: f64, ok: bool| {
            if delta.is_finite() && delta >= 0.0 && ok {
                Ok(())
            } else {
                Err(ConfigError::new(
                    name,
                    delta,
                    "must be the step coefficients of a finite step >= 0",
                ))
            }
        };
        let u = self.u_step.delta;
        coefficients("u_step", u, self.u_step == FirstOrderStep::new(u))?;
        let v = self.v_step.delta;
        coefficients("v_step", v, self.v_step == SecondOrderStep::new(v))?;
        let w = self.w_step.delta;
        coefficients("w_step", w, self.w_step == SecondOrderStep::new(w))?;
        let p = &self.params;
        let usable = p.altitude.is_finite()
            && p.altitude > 0.0
            && p.airspeed.is_finite()
            && p.airspeed >= 1.0
            && p.sigma.iter().all(|s| s.is_finite() && *s >= 0.0)
            && p.length.iter().all(|l| l.is_finite() && *l > 0.0);
        if !usable {
            return Err(ConfigError::new(
                "params",
                format!("{p:?}"),
                "must be Dryden parameters: finite, airspeed >= 1 m/s, lengths > 0",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Q(δ) by composite Simpson quadrature of its defining integral.
    fn q_quadrature(delta: f64) -> [f64; 3] {
        let n = 20_000;
        let h = delta / n as f64;
        let mut q = [0.0; 3];
        for i in 0..=n {
            let s = i as f64 * h;
            let w = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            let e = (-2.0 * s).exp();
            q[0] += w * e;
            q[1] += w * s * e;
            q[2] += w * s * s * e;
        }
        q.map(|x| x * h / 3.0)
    }

    #[test]
    fn innovation_covariance_matches_quadrature() {
        for delta in [1e-4, 1e-2, 0.3, 0.5, 0.9, 2.0, 7.0] {
            let c = SecondOrderStep::new(delta);
            let q = q_quadrature(delta);
            let got = [c.l11 * c.l11, c.l11 * c.l21, c.l21 * c.l21 + c.l22 * c.l22];
            for k in 0..3 {
                assert!(
                    (got[k] - q[k]).abs() <= 1e-9 * q[k],
                    "δ {delta} entry {k}: {got:?} vs {q:?}"
                );
            }
        }
    }

    #[test]
    fn transition_preserves_stationary_covariance() {
        // Φ P∞ Φᵀ + Q = P∞ for any δ: the discretisation is exactly stationary.
        for delta in [1e-5, 1e-3, 0.1, 1.0, 10.0] {
            let c = SecondOrderStep::new(delta);
            let e = c.decay;
            let (p11, p12, p22) = (0.5, 0.25, 0.25);
            let f = [[e, 0.0], [e * delta, e]];
            let fp = [
                [f[0][0] * p11 + f[0][1] * p12, f[0][0] * p12 + f[0][1] * p22],
                [f[1][0] * p11 + f[1][1] * p12, f[1][0] * p12 + f[1][1] * p22],
            ];
            let m11 = fp[0][0] * f[0][0] + fp[0][1] * f[0][1] + c.l11 * c.l11;
            let m12 = fp[0][0] * f[1][0] + fp[0][1] * f[1][1] + c.l11 * c.l21;
            let m22 = fp[1][0] * f[1][0] + fp[1][1] * f[1][1] + c.l21 * c.l21 + c.l22 * c.l22;
            assert!(
                (m11 - p11).abs() < 4e-15 && (m12 - p12).abs() < 4e-15 && (m22 - p22).abs() < 4e-15
            );
        }
    }
}
