//! Conservation laws of the rigid body (design §2.3), integrated with the plant's own RK4 step.
//!
//! Oracles: with no external torque and no rotational drag, the `full` model's body must keep
//! its world-frame angular momentum L = R (I ν + h_r) and its rotational kinetic energy
//! ½ νᵀ I ν (the gyroscopic torque −ν × h_r does no work); with no thrust and no drag, linear
//! momentum m v changes by exactly −m g t e_z. Every quantity is computed here from the Euler
//! angles and rates alone: R = Rz(ψ) Ry(θ) Rx(φ) (design §1), the body rates from
//! [ν]ₓ = Rᵀ Ṙ with Ṙ differentiated term by term — not from the plant's W(η) — and
//! h_r = −I_M ω_δ e_z from the rotor spin directions implied by Eq. 1's U4 (design §2.3).
//!
//! RK4 does not conserve these invariants exactly: its global error is O(h⁴). Each tolerance is
//! stated with the error measured at the step, and the step-halving test shows the drift falls
//! by 2⁴ = 16 per halving, i.e. it is integration error and not a term of the model that breaks
//! the law (which would give a drift independent of h).

use nalgebra::{Matrix3, Vector3, Vector4};
use quadform_model::plant::{Plant, PlantInput, PlantModel, PlantState};
use quadform_model::PlantParams;

fn rx(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}
fn ry(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}
fn rz(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}
/// d/da of the elementary rotations.
fn drx(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(0.0, 0.0, 0.0, 0.0, -s, -c, 0.0, c, -s)
}
fn dry(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(-s, 0.0, c, 0.0, 0.0, 0.0, -c, 0.0, -s)
}
fn drz(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(-s, -c, 0.0, c, -s, 0.0, 0.0, 0.0, 0.0)
}

/// R = Rz(ψ) Ry(θ) Rx(φ).
fn rotation(eta: &Vector3<f64>) -> Matrix3<f64> {
    rz(eta.z) * ry(eta.y) * rx(eta.x)
}

/// ∂R/∂φ, ∂R/∂θ, ∂R/∂ψ.
fn rotation_partials(eta: &Vector3<f64>) -> [Matrix3<f64>; 3] {
    let (x, y, z) = (rx(eta.x), ry(eta.y), rz(eta.z));
    [z * y * drx(eta.x), z * dry(eta.y) * x, drz(eta.z) * y * x]
}

/// The vector of a skew-symmetric matrix (its antisymmetric part, to absorb rounding).
fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    ) * 0.5
}

/// The linear map η̇ ↦ ν of [ν]ₓ = Rᵀ Ṙ, Ṙ = Σ ∂R/∂η_i η̇_i: column i is vee(Rᵀ ∂R/∂η_i).
fn rate_map(eta: &Vector3<f64>) -> Matrix3<f64> {
    let rt = rotation(eta).transpose();
    let d = rotation_partials(eta);
    Matrix3::from_columns(&[vee(&(rt * d[0])), vee(&(rt * d[1])), vee(&(rt * d[2]))])
}

fn body_rates(s: &PlantState) -> Vector3<f64> {
    rate_map(&s.euler) * s.euler_rates
}

/// The Euler rates that give body rates ν at attitude η.
fn euler_rates_for(eta: &Vector3<f64>, nu: &Vector3<f64>) -> Vector3<f64> {
    rate_map(eta).lu().solve(nu).expect("away from θ = ±90°")
}

fn inertia(p: &PlantParams) -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(p.ixx, p.iyy, p.izz))
}

/// Rotor angular momentum in body axes: rotors 1 and 3 spin about −z, 2 and 4 about +z
/// (the body feels −s_i b ω_i² from U4 = b(ω1² − ω2² + ω3² − ω4²)): h_r = −I_M ω_δ e_z.
fn rotor_momentum(p: &PlantParams, w: &Vector4<f64>) -> Vector3<f64> {
    Vector3::new(0.0, 0.0, -p.i_m * (w[0] - w[1] + w[2] - w[3]))
}

fn angular_momentum(p: &PlantParams, s: &PlantState, w: &Vector4<f64>) -> Vector3<f64> {
    rotation(&s.euler) * (inertia(p) * body_rates(s) + rotor_momentum(p, w))
}

fn rotational_energy(p: &PlantParams, s: &PlantState) -> f64 {
    let nu = body_rates(s);
    0.5 * nu.dot(&(inertia(p) * nu))
}

/// The torque-free airframe: asymmetric inertia (Iyy between Ixx and Izz, so all three
/// Euler-equation couplings act), no rotational or translational drag.
fn torque_free(model: PlantModel) -> PlantParams {
    PlantParams {
        model,
        iyy: 6.5e-3,
        a_roll: 0.0,
        a_pitch: 0.0,
        a_yaw: 0.0,
        ax: 0.0,
        ay: 0.0,
        az: 0.0,
        ..Default::default()
    }
}

/// Body rates of the tumble, rad/s. With Ixx < Iyy < Izz, |L|² = 2.79e-4 just above
/// 2 E Iyy = 2.66e-4: the polhode circles the z axis close to the separatrix, so p and q swing
/// through large ranges and change sign (a tumble, not a steady spin).
const NU0: Vector3<f64> = Vector3::new(2.0, 0.5, 1.5);

/// An attitude that puts L along world z (its body components are the third row of R,
/// (−sin θ, cos θ sin φ, cos θ cos φ)): then sin θ = −Ixx p / |L| stays within ±0.6 on this
/// polhode and the Euler angles stay far from their singularity at θ = ±90°.
fn tumble_start(p: &PlantParams, w: &Vector4<f64>) -> PlantState {
    let l_body = inertia(p) * NU0 + rotor_momentum(p, w);
    let n = l_body.normalize();
    let eta = Vector3::new(n.y.atan2(n.z), (-n.x).asin(), 0.3);
    PlantState {
        position: Vector3::new(0.0, 0.0, 100.0),
        euler: eta,
        velocity: Vector3::new(1.5, -0.7, 4.0),
        euler_rates: euler_rates_for(&eta, &NU0),
        motors: *w,
    }
}

/// Largest relative drifts over a run, |L − L0| / |L0| and |E − E0| / E0, with the largest
/// |θ| and the range of the body roll rate p.
struct Drift {
    momentum: f64,
    energy: f64,
    max_pitch: f64,
    p_range: (f64, f64),
}

fn tumble(params: &PlantParams, w: Vector4<f64>, h: f64, duration: f64) -> Drift {
    let plant = Plant::new(params.clone());
    let inp = PlantInput {
        motor_command: w,
        ..Default::default()
    };
    let mut s = tumble_start(params, &w);
    let (l0, e0) = (
        angular_momentum(params, &s, &w),
        rotational_energy(params, &s),
    );
    let mut d = Drift {
        momentum: 0.0,
        energy: 0.0,
        max_pitch: 0.0,
        p_range: (f64::MAX, f64::MIN),
    };
    let steps = (duration / h).round() as usize;
    for _ in 0..steps {
        s = plant.rk4_step(&s, &inp, h);
        let l = angular_momentum(params, &s, &w);
        d.momentum = d.momentum.max((l - l0).norm() / l0.norm());
        d.energy = d
            .energy
            .max((rotational_energy(params, &s) - e0).abs() / e0);
        d.max_pitch = d.max_pitch.max(s.euler.y.abs());
        let p = body_rates(&s).x;
        d.p_range = (d.p_range.0.min(p), d.p_range.1.max(p));
    }
    d
}

/// Length of every tumble, s: about 15 periods of the polhode.
const DURATION: f64 = 40.0;

#[test]
fn torque_free_full_body_conserves_angular_momentum_and_energy() {
    // No thrust (motors at 0, so ω_δ = 0 and U = 0): a free tumble. RK4's error at h = 1 ms:
    // the momentum drift over 40 s is 1.2e-10 at 8 ms and falls as h⁴ (next test), so
    // 1.2e-10 / 8⁴ = 2.9e-14 at 1 ms — measured 3.0e-14; the energy drift is at rounding level
    // (2e-14). Bound 1e-12 for both: 30× the error, 10¹⁰ below what a wrong coupling term
    // gives (the paper model below loses half of |L|).
    let p = torque_free(PlantModel::Full);
    let d = tumble(&p, Vector4::zeros(), 1e-3, DURATION);
    eprintln!(
        "torque-free tumble, h = 1 ms, {DURATION} s: |ΔL|/|L| {:e}, |ΔE|/E {:e}, max |θ| {:.3} rad, p in [{:.3}, {:.3}]",
        d.momentum, d.energy, d.max_pitch, d.p_range.0, d.p_range.1
    );
    assert!(d.p_range.0 < -1.0 && d.p_range.1 > 1.0, "the body tumbles");
    assert!(d.max_pitch < 1.0, "the Euler angles stay regular");
    assert!(
        d.momentum < 1e-12,
        "angular momentum drift {:e}",
        d.momentum
    );
    assert!(d.energy < 1e-12, "energy drift {:e}", d.energy);
}

#[test]
fn spinning_rotors_keep_total_angular_momentum() {
    // k = b = 0: the rotors spin (ω_δ = −330 rad/s, h_r = +0.011 N·m·s along body z, 40 % of
    // the body's |Iν|) but produce neither thrust nor torque, so only the gyroscopic term
    // couples them to the body. Total angular momentum R (I ν + h_r) and ½ νᵀ I ν are
    // conserved; with the opposite gyroscopic sign (the paper's printed one) the conserved
    // quantity would be R (I ν − h_r) instead. Measured at h = 1 ms over 40 s: 3.3e-13
    // (momentum), 3.8e-13 (energy); bound 1e-11.
    let p = PlantParams {
        k: 0.0,
        b: 0.0,
        ..torque_free(PlantModel::Full)
    };
    let w = Vector4::new(500.0, 700.0, 520.0, 650.0);
    let d = tumble(&p, w, 1e-3, DURATION);
    eprintln!(
        "with spinning rotors, h = 1 ms: |ΔL|/|L| {:e}, |ΔE|/E {:e}, max |θ| {:.3} rad, p in [{:.3}, {:.3}]",
        d.momentum, d.energy, d.max_pitch, d.p_range.0, d.p_range.1
    );
    assert!(d.p_range.1 - d.p_range.0 > 1.0, "the body tumbles");
    assert!(d.max_pitch < 1.0, "the Euler angles stay regular");
    assert!(
        d.momentum < 1e-11,
        "angular momentum drift {:e}",
        d.momentum
    );
    assert!(d.energy < 1e-11, "energy drift {:e}", d.energy);
}

#[test]
fn the_drift_is_rk4_truncation_error() {
    // Halving the step divides the drift by ~2⁴ (here 8 ms → 4 ms → 2 ms, where truncation
    // dominates rounding): the invariants are those of the equations, broken only by RK4.
    let p = torque_free(PlantModel::Full);
    let drifts: Vec<Drift> = [8e-3, 4e-3, 2e-3]
        .iter()
        .map(|&h| tumble(&p, Vector4::zeros(), h, DURATION))
        .collect();
    for pair in drifts.windows(2) {
        let (a, b) = (&pair[0], &pair[1]);
        let rl = a.momentum / b.momentum;
        let re = a.energy / b.energy;
        eprintln!(
            "step halving: drifts {:e} → {:e} (momentum), {:e} → {:e} (energy); ratios {rl:.2}, {re:.2}",
            a.momentum, b.momentum, a.energy, b.energy
        );
        assert!((12.0..20.0).contains(&rl), "momentum ratio {rl}");
        assert!((12.0..20.0).contains(&re), "energy ratio {re}");
    }
}

#[test]
fn the_paper_model_does_not_conserve_angular_momentum() {
    // The contrast that shows the check can fail: Eq. 2 as printed puts Euler rates where body
    // rates belong (design §2.2), which is no rigid body, so the same tumble loses the law by
    // far more than any integration error.
    let p = torque_free(PlantModel::Paper);
    let d = tumble(&p, Vector4::zeros(), 1e-3, DURATION);
    eprintln!("paper model: |ΔL|/|L| {:e}", d.momentum);
    assert!(d.momentum > 1e-2, "paper model drift {:e}", d.momentum);
}

#[test]
fn free_flight_changes_linear_momentum_by_exactly_m_g_t() {
    // No thrust (motors at 0), no drag, no external force: m v(t) = m v0 − m g t e_z, while the
    // body tumbles. Every RK4 stage sees the same acceleration −g e_z, so each step adds
    // (h/6)(−g − 2g − 2g − g) = −g h up to rounding: the only error is ~1 ulp of v per step,
    // ≤ 20 000 · 2.8e-14 m/s = 6e-10 m/s over 20 s (|v| ≤ 200 m/s), measured 3e-11 kg·m/s;
    // bound 1e-9 kg·m/s.
    // With g = 0 nothing is ever added: momentum is constant to the bit.
    for g in [9.81, 0.0] {
        let p = PlantParams {
            g,
            ..torque_free(PlantModel::Full)
        };
        let plant = Plant::new(p.clone());
        let inp = PlantInput::default();
        let mut s = tumble_start(&p, &Vector4::zeros());
        let momentum0 = s.velocity * p.m;
        let h = 1e-3;
        let mut worst: f64 = 0.0;
        for k in 1..=20_000 {
            s = plant.rk4_step(&s, &inp, h);
            let t = k as f64 * h;
            let expected = momentum0 - Vector3::new(0.0, 0.0, p.m * g * t);
            worst = worst.max((s.velocity * p.m - expected).amax());
            if g == 0.0 {
                assert_eq!(
                    s.velocity * p.m,
                    momentum0,
                    "g = 0: momentum moved at step {k}"
                );
            }
        }
        eprintln!("free flight g = {g}: worst |m v − (m v0 − m g t)| {worst:e} kg·m/s");
        assert!(worst < 1e-9, "g = {g}: linear momentum error {worst:e}");
        // The body did tumble meanwhile (the rotation does not leak into the translation).
        assert!(s.euler_rates.norm() > 0.5);
    }
}
