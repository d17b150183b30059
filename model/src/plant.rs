//! One quadcopter's rigid-body dynamics (design §2): the paper's Eq. 2 and the full
//! Newton–Euler body-rate model, driven by four motor speeds, wind and external loads.
//!
//! ## The `full` model
//! Body rates ν = (p, q, r) relate to the Euler rates η̇ = (φ̇, θ̇, ψ̇) (ZYX) through
//! ν = W(η) η̇ with
//! ```text
//! W = | 1     0        −sin θ       |
//!     | 0   cos φ   sin φ cos θ     |
//!     | 0  −sin φ   cos φ cos θ     |
//! ```
//! Euler's equation for the body with spinning rotors is `I ν̇ + ν × (I ν) + ν × h_r = τ − D ν`
//! where `h_r = I_M Σ s_i ω_i e_z` is the rotors' angular momentum in body axes. The spin signs
//! follow from U4 = b(ω1² − ω2² + ω3² − ω4²): the body feels the reaction −s_i b ω_i², so rotors 1
//! and 3 spin about −z (s = −1) and 2, 4 about +z, giving h_r = −I_M ω_δ e_z with
//! ω_δ = ω1 − ω2 + ω3 − ω4. Hence the gyroscopic term −ν × h_r = I_M ω_δ (q, −p, 0). The
//! paper prints the opposite sign on φ̈ and θ̈ (inconsistent with its own U4); `paper` keeps it.
//! Euler accelerations follow from ν̇ = Ẇ η̇ + W η̈, i.e. η̈ = W⁻¹ (ν̇ − Ẇ η̇).
//! Translation is the same in both models: m v̇ = R(η) (0, 0, U1) − m g e_z − A (v − w) + F.

use nalgebra::{Vector3, Vector4};
use serde::{Deserialize, Serialize};

pub use crate::params::PlantModel;
use crate::params::PlantParams;

mod tangent;

/// The 12 rigid-body states plus the four motor speeds (used when τ_m > 0).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PlantState {
    /// World position (x, y, z), m; z up.
    pub position: Vector3<f64>,
    /// Euler angles (roll φ, pitch θ, yaw ψ), rad, ZYX.
    pub euler: Vector3<f64>,
    /// World velocity, m/s.
    pub velocity: Vector3<f64>,
    /// Euler-angle rates (φ̇, θ̇, ψ̇), rad/s.
    pub euler_rates: Vector3<f64>,
    /// Actual motor speeds, rad/s (equal to the command when τ_m = 0).
    pub motors: Vector4<f64>,
}

impl PlantState {
    /// At rest at `position`, level, yaw ψ.
    pub fn at_rest(position: Vector3<f64>, yaw: f64, motors: Vector4<f64>) -> Self {
        Self {
            position,
            euler: Vector3::new(0.0, 0.0, yaw),
            velocity: Vector3::zeros(),
            euler_rates: Vector3::zeros(),
            motors,
        }
    }

    /// `self + h · d`, componentwise (RK4 stages).
    #[inline]
    pub fn add_scaled(&self, d: &PlantState, h: f64) -> PlantState {
        PlantState {
            position: self.position + d.position * h,
            euler: self.euler + d.euler * h,
            velocity: self.velocity + d.velocity * h,
            euler_rates: self.euler_rates + d.euler_rates * h,
            motors: self.motors + d.motors * h,
        }
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.position.iter().all(|v| v.is_finite())
            && self.euler.iter().all(|v| v.is_finite())
            && self.velocity.iter().all(|v| v.is_finite())
            && self.euler_rates.iter().all(|v| v.is_finite())
            && self.motors.iter().all(|v| v.is_finite())
    }
}

/// Everything held constant over one physics step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlantInput {
    /// Commanded motor speeds, rad/s.
    pub motor_command: Vector4<f64>,
    /// Wind velocity at the vehicle, world frame, m/s.
    pub wind: Vector3<f64>,
    /// External force, world frame, N.
    pub force: Vector3<f64>,
    /// External torque, body frame, N·m.
    pub torque: Vector3<f64>,
    /// On the ground: position, velocity, roll, pitch and their rates are held.
    pub grounded: bool,
}

/// The equations of motion of one vehicle with its constants precomputed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plant {
    pub params: PlantParams,
}

impl Plant {
    /// The equations of motion selected by `params.model`.
    pub fn new(params: PlantParams) -> Self {
        Self { params }
    }

    /// Time derivative of the state (design §2). Allocation-free; 3 `sin_cos` calls.
    pub fn derivatives(&self, s: &PlantState, input: &PlantInput) -> PlantState {
        let terms = MotorTerms::new(&self.params, &s.motors, input);
        self.derivatives_with(s, input, &EulerTrig::new(&s.euler), &terms)
    }

    /// [`Plant::derivatives`] with the sines and cosines of `s.euler` and the motor terms of
    /// `s.motors` given (the angles enter the equations only through them, the motor speeds
    /// only through the terms).
    #[inline(always)]
    fn derivatives_with(
        &self,
        s: &PlantState,
        input: &PlantInput,
        trig: &EulerTrig,
        m: &MotorTerms,
    ) -> PlantState {
        let p = &self.params;
        let (thrust, torque, w_delta) = (m.thrust, m.torque, m.w_delta);

        let motors = if p.tau_m > 0.0 {
            (input.motor_command - s.motors) / p.tau_m
        } else {
            Vector4::zeros()
        };

        let [sphi, sth, spsi] = trig.sin;
        let [cphi, cth, cpsi] = trig.cos;
        let rates = &s.euler_rates;

        let euler_acc = match self.params.model {
            // Eq. 2 term by term, left to right as printed; the rate-free factors come from
            // `m` (the same operations, done once per step).
            PlantModel::Paper => Vector3::new(
                m.coupling.x * rates.y * rates.z - m.gyro.x * rates.y + m.torque_acc.x
                    - p.a_roll * rates.x / p.ixx,
                m.coupling.y * rates.z * rates.x + m.gyro.y * rates.x + m.torque_acc.y
                    - p.a_pitch * rates.y / p.iyy,
                m.coupling.z * rates.y * rates.x + m.torque_acc.z - p.a_yaw * rates.z / p.izz,
            ),
            PlantModel::Full => full_euler_acc(p, sphi, cphi, sth, cth, rates, &torque, w_delta),
        };

        if input.grounded {
            // Held on the ground: only yaw moves (design §15).
            let yaw_acc = match self.params.model {
                PlantModel::Paper => euler_acc.z,
                PlantModel::Full => (torque.z - p.a_yaw * rates.z) / p.izz,
            };
            return PlantState {
                position: Vector3::zeros(),
                euler: Vector3::new(0.0, 0.0, rates.z),
                velocity: Vector3::zeros(),
                euler_rates: Vector3::new(0.0, 0.0, yaw_acc),
                motors,
            };
        }

        let thrust_dir = Vector3::new(
            cpsi * sth * cphi + spsi * sphi,
            spsi * sth * cphi - cpsi * sphi,
            cphi * cth,
        );
        let air = s.velocity - input.wind;
        let drag = Vector3::new(p.ax * air.x, p.ay * air.y, p.az * air.z);
        let acc = (thrust_dir * thrust - drag + input.force) / p.m - Vector3::new(0.0, 0.0, p.g);

        PlantState {
            position: s.velocity,
            euler: *rates,
            velocity: acc,
            euler_rates: euler_acc,
            motors,
        }
    }

    /// One classical RK4 step of length `h` with inputs held (design §2). When τ_m = 0 the motor
    /// speeds are set to the command before the step.
    pub fn rk4_step(&self, s: &PlantState, input: &PlantInput, h: f64) -> PlantState {
        let mut s0 = *s;
        if self.params.tau_m <= 0.0 {
            s0.motors = input.motor_command;
        }
        let half = 0.5 * h;
        let p = &self.params;
        // With τ_m = 0 every stage has the commanded speeds (their derivative is zero), so the
        // motor terms are computed once; with a motor lag each stage has its own.
        let lag = p.tau_m > 0.0;
        let terms = |st: &PlantState, once: &MotorTerms| {
            if lag {
                MotorTerms::new(p, &st.motors, input)
            } else {
                *once
            }
        };
        let m0 = MotorTerms::new(p, &s0.motors, input);
        let t0 = EulerTrig::new(&s0.euler);
        let k1 = self.derivatives_with(&s0, input, &t0, &m0);
        let s1 = s0.add_scaled(&k1, half);
        let t1 = EulerTrig::new(&s1.euler);
        let k2 = self.derivatives_with(&s1, input, &t1, &terms(&s1, &m0));
        let s2 = s0.add_scaled(&k2, half);
        let t2 = EulerTrig::new(&s2.euler);
        let k3 = self.derivatives_with(&s2, input, &t2, &terms(&s2, &m0));
        let s3 = s0.add_scaled(&k3, h);
        let t3 = EulerTrig::new(&s3.euler);
        let k4 = self.derivatives_with(&s3, input, &t3, &terms(&s3, &m0));
        let mut out = s0;
        let h6 = h / 6.0;
        out.position += (k1.position + 2.0 * (k2.position + k3.position) + k4.position) * h6;
        out.euler += (k1.euler + 2.0 * (k2.euler + k3.euler) + k4.euler) * h6;
        out.velocity += (k1.velocity + 2.0 * (k2.velocity + k3.velocity) + k4.velocity) * h6;
        out.euler_rates +=
            (k1.euler_rates + 2.0 * (k2.euler_rates + k3.euler_rates) + k4.euler_rates) * h6;
        out.motors += (k1.motors + 2.0 * (k2.motors + k3.motors) + k4.motors) * h6;
        out
    }
}

/// What the motor speeds (and the held external torque) contribute to the derivatives: the
/// rate- and angle-free parts of Eq. 1 and Eq. 2.
#[derive(Debug, Clone, Copy, PartialEq)]
struct MotorTerms {
    /// U1 = k Σ ω², N.
    thrust: f64,
    /// (U2, U3, U4) + τ_ext, N·m.
    torque: Vector3<f64>,
    /// ω_δ = ω1 − ω2 + ω3 − ω4, rad/s.
    w_delta: f64,
    /// `paper` (zero for `full`): ((Iyy − Izz)/Ixx, (Izz − Ixx)/Iyy, (Ixx − Iyy)/Izz).
    coupling: Vector3<f64>,
    /// `paper`: (I_M ω_δ / Ixx, I_M ω_δ / Iyy, 0), 1/s.
    gyro: Vector3<f64>,
    /// `paper`: (τ_φ / Ixx, τ_θ / Iyy, τ_ψ / Izz), rad/s².
    torque_acc: Vector3<f64>,
}

impl MotorTerms {
    #[inline]
    fn new(p: &PlantParams, w: &Vector4<f64>, input: &PlantInput) -> Self {
        let w2 = w.component_mul(w);
        let torque = Vector3::new(
            p.l * p.k * (w2[3] - w2[1]) + input.torque.x,
            p.l * p.k * (w2[2] - w2[0]) + input.torque.y,
            p.b * (w2[0] - w2[1] + w2[2] - w2[3]) + input.torque.z,
        );
        let w_delta = w[0] - w[1] + w[2] - w[3];
        let thrust = p.k * (w2[0] + w2[1] + w2[2] + w2[3]);
        if p.model == PlantModel::Full {
            // The full model's equations use none of the `paper` factors.
            return Self {
                thrust,
                torque,
                w_delta,
                coupling: Vector3::zeros(),
                gyro: Vector3::zeros(),
                torque_acc: Vector3::zeros(),
            };
        }
        Self {
            thrust,
            torque,
            w_delta,
            coupling: Vector3::new(
                (p.iyy - p.izz) / p.ixx,
                (p.izz - p.ixx) / p.iyy,
                (p.ixx - p.iyy) / p.izz,
            ),
            gyro: Vector3::new(p.i_m * w_delta / p.ixx, p.i_m * w_delta / p.iyy, 0.0),
            torque_acc: Vector3::new(torque.x / p.ixx, torque.y / p.iyy, torque.z / p.izz),
        }
    }
}

/// Sines and cosines of the Euler angles (φ, θ, ψ) of one RK4 stage.
#[derive(Debug, Clone, Copy, PartialEq)]
struct EulerTrig {
    sin: [f64; 3],
    cos: [f64; 3],
}

impl EulerTrig {
    /// From the angles (rad): three `sin_cos` calls.
    #[inline]
    fn new(euler: &Vector3<f64>) -> Self {
        let (s0, c0) = euler.x.sin_cos();
        let (s1, c1) = euler.y.sin_cos();
        let (s2, c2) = euler.z.sin_cos();
        Self {
            sin: [s0, s1, s2],
            cos: [c0, c1, c2],
        }
    }
}

/// Euler-angle accelerations of the full model (see the module docs).
#[allow(clippy::too_many_arguments)]
#[inline]
fn full_euler_acc(
    p: &PlantParams,
    sphi: f64,
    cphi: f64,
    sth: f64,
    cth: f64,
    rates: &Vector3<f64>,
    torque: &Vector3<f64>,
    w_delta: f64,
) -> Vector3<f64> {
    let (dphi, dth, dpsi) = (rates.x, rates.y, rates.z);
    // Body rates ν = W η̇.
    let bp = dphi - sth * dpsi;
    let bq = cphi * dth + sphi * cth * dpsi;
    let br = -sphi * dth + cphi * cth * dpsi;
    let inertia = Vector3::new(p.ixx, p.iyy, p.izz);
    let nu = Vector3::new(bp, bq, br);
    let i_nu = inertia.component_mul(&nu);
    let gyro = Vector3::new(bq, -bp, 0.0) * (p.i_m * w_delta);
    let damping = Vector3::new(p.a_roll * bp, p.a_pitch * bq, p.a_yaw * br);
    let nu_dot = (torque - nu.cross(&i_nu) + gyro - damping).component_div(&inertia);
    // Ẇ η̇.
    let wdot = Vector3::new(
        -cth * dth * dpsi,
        -sphi * dphi * dth + cphi * cth * dphi * dpsi - sphi * sth * dth * dpsi,
        -cphi * dphi * dth - sphi * cth * dphi * dpsi - cphi * sth * dth * dpsi,
    );
    let v = nu_dot - wdot;
    // W⁻¹ applied to v.
    let tth = sth / cth;
    Vector3::new(
        v.x + sphi * tth * v.y + cphi * tth * v.z,
        cphi * v.y - sphi * v.z,
        (sphi * v.y + cphi * v.z) / cth,
    )
}
