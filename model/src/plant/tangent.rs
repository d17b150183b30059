//! Exact directional derivatives of [`Plant::derivatives`]: the forward-mode chain rule
//! written out by hand, each quantity of the equations next to its tangent (the value's
//! derivative along one direction of the state and input). Linear in the direction, so one
//! call per Jacobian column, or one call for any Jacobian–vector product.
//!
//! A separate function: the f64 path of [`Plant::derivatives`] and [`Plant::rk4_step`] is
//! untouched (its results are bit-pinned). The oracle is central differences of
//! [`Plant::derivatives`] (the tests below and the FMU's `directional_derivatives` test).

use nalgebra::{Vector3, Vector4};

use super::{EulerTrig, MotorTerms, Plant, PlantInput, PlantModel, PlantState};

/// The tangent of a product Π vᵢ along the tangents tᵢ of its factors (product rule):
/// Σᵢ tᵢ Πⱼ≠ᵢ vⱼ, for `(value, tangent)` pairs.
#[inline]
fn d_prod(f: &[(f64, f64)]) -> f64 {
    let mut sum = 0.0;
    for i in 0..f.len() {
        let mut term = f[i].1;
        for (j, fj) in f.iter().enumerate() {
            if j != i {
                term *= fj.0;
            }
        }
        sum += term;
    }
    sum
}

impl Plant {
    /// The directional derivative of [`Plant::derivatives`] at `(s, input)` along `ds`
    /// (a tangent of the state, in the state's units per unit of the direction) and `dinput`
    /// (a tangent of the motor command, wind, force and torque; its `grounded` is ignored:
    /// contact is a discrete state). Exact up to rounding; allocation-free.
    ///
    /// As in [`Plant::derivatives`] the motor terms are those of `s.motors`, so with τ_m = 0 a
    /// change of the motor speeds is `ds.motors` (the caller maps its command onto it).
    pub fn derivatives_tangent(
        &self,
        s: &PlantState,
        input: &PlantInput,
        ds: &PlantState,
        dinput: &PlantInput,
    ) -> PlantState {
        let p = &self.params;
        let m = MotorTerms::new(p, &s.motors, input);
        let trig = EulerTrig::new(&s.euler);
        let w = &s.motors;
        let dw = &ds.motors;

        // Motor terms (MotorTerms::new).
        let dw2 = Vector4::from_fn(|i, _| 2.0 * w[i] * dw[i]);
        let d_thrust = p.k * (dw2[0] + dw2[1] + dw2[2] + dw2[3]);
        let d_torque = Vector3::new(
            p.l * p.k * (dw2[3] - dw2[1]) + dinput.torque.x,
            p.l * p.k * (dw2[2] - dw2[0]) + dinput.torque.y,
            p.b * (dw2[0] - dw2[1] + dw2[2] - dw2[3]) + dinput.torque.z,
        );
        let d_w_delta = dw[0] - dw[1] + dw[2] - dw[3];

        let motors = if p.tau_m > 0.0 {
            (dinput.motor_command - ds.motors) / p.tau_m
        } else {
            Vector4::zeros()
        };

        let [sphi, sth, spsi] = trig.sin;
        let [cphi, cth, cpsi] = trig.cos;
        let (dphi, dth, dpsi) = (ds.euler.x, ds.euler.y, ds.euler.z);
        // Tangents of the sines and cosines.
        let (t_sphi, t_cphi) = (cphi * dphi, -sphi * dphi);
        let (t_sth, t_cth) = (cth * dth, -sth * dth);
        let (t_spsi, t_cpsi) = (cpsi * dpsi, -spsi * dpsi);
        let trig_t = TrigTangent {
            sphi: (sphi, t_sphi),
            cphi: (cphi, t_cphi),
            sth: (sth, t_sth),
            cth: (cth, t_cth),
        };
        let rates = &s.euler_rates;
        let d_rates = &ds.euler_rates;

        let d_euler_acc = match p.model {
            PlantModel::Paper => {
                let (r, dr) = (rates, d_rates);
                let d_gyro_x = p.i_m * d_w_delta / p.ixx;
                let d_gyro_y = p.i_m * d_w_delta / p.iyy;
                Vector3::new(
                    m.coupling.x * (dr.y * r.z + r.y * dr.z) - (d_gyro_x * r.y + m.gyro.x * dr.y)
                        + d_torque.x / p.ixx
                        - p.a_roll * dr.x / p.ixx,
                    m.coupling.y * (dr.z * r.x + r.z * dr.x)
                        + (d_gyro_y * r.x + m.gyro.y * dr.x)
                        + d_torque.y / p.iyy
                        - p.a_pitch * dr.y / p.iyy,
                    m.coupling.z * (dr.y * r.x + r.y * dr.x) + d_torque.z / p.izz
                        - p.a_yaw * dr.z / p.izz,
                )
            }
            PlantModel::Full => full_euler_acc_tangent(
                self, &trig_t, rates, d_rates, &m.torque, &d_torque, m.w_delta, d_w_delta,
            ),
        };

        if input.grounded {
            let d_yaw_acc = match p.model {
                PlantModel::Paper => d_euler_acc.z,
                PlantModel::Full => (d_torque.z - p.a_yaw * d_rates.z) / p.izz,
            };
            return PlantState {
                position: Vector3::zeros(),
                euler: Vector3::new(0.0, 0.0, d_rates.z),
                velocity: Vector3::zeros(),
                euler_rates: Vector3::new(0.0, 0.0, d_yaw_acc),
                motors,
            };
        }

        let thrust_dir = Vector3::new(
            cpsi * sth * cphi + spsi * sphi,
            spsi * sth * cphi - cpsi * sphi,
            cphi * cth,
        );
        let d_thrust_dir = Vector3::new(
            d_prod(&[(cpsi, t_cpsi), (sth, t_sth), (cphi, t_cphi)])
                + d_prod(&[(spsi, t_spsi), (sphi, t_sphi)]),
            d_prod(&[(spsi, t_spsi), (sth, t_sth), (cphi, t_cphi)])
                - d_prod(&[(cpsi, t_cpsi), (sphi, t_sphi)]),
            d_prod(&[(cphi, t_cphi), (cth, t_cth)]),
        );
        let d_air = ds.velocity - dinput.wind;
        let d_drag = Vector3::new(p.ax * d_air.x, p.ay * d_air.y, p.az * d_air.z);
        let d_acc = (d_thrust_dir * m.thrust + thrust_dir * d_thrust - d_drag + dinput.force) / p.m;

        PlantState {
            position: ds.velocity,
            euler: *d_rates,
            velocity: d_acc,
            euler_rates: d_euler_acc,
            motors,
        }
    }
}

/// (value, tangent) of the roll and pitch sines and cosines.
struct TrigTangent {
    sphi: (f64, f64),
    cphi: (f64, f64),
    sth: (f64, f64),
    cth: (f64, f64),
}

/// The tangent of [`super::full_euler_acc`], term by term.
#[allow(clippy::too_many_arguments)]
fn full_euler_acc_tangent(
    plant: &Plant,
    t: &TrigTangent,
    rates: &Vector3<f64>,
    d_rates: &Vector3<f64>,
    torque: &Vector3<f64>,
    d_torque: &Vector3<f64>,
    w_delta: f64,
    d_w_delta: f64,
) -> Vector3<f64> {
    let p = &plant.params;
    let (sphi, cphi, sth, cth) = (t.sphi.0, t.cphi.0, t.sth.0, t.cth.0);
    let (dphi, dth, dpsi) = (rates.x, rates.y, rates.z);
    let ephi = (dphi, d_rates.x);
    let eth = (dth, d_rates.y);
    let epsi = (dpsi, d_rates.z);

    // Body rates ν = W η̇ and their tangents.
    let bp = dphi - sth * dpsi;
    let bq = cphi * dth + sphi * cth * dpsi;
    let br = -sphi * dth + cphi * cth * dpsi;
    let t_bp = d_rates.x - d_prod(&[t.sth, epsi]);
    let t_bq = d_prod(&[t.cphi, eth]) + d_prod(&[t.sphi, t.cth, epsi]);
    let t_br = -d_prod(&[t.sphi, eth]) + d_prod(&[t.cphi, t.cth, epsi]);

    let inertia = Vector3::new(p.ixx, p.iyy, p.izz);
    let nu = Vector3::new(bp, bq, br);
    let t_nu = Vector3::new(t_bp, t_bq, t_br);
    let i_nu = inertia.component_mul(&nu);
    let t_i_nu = inertia.component_mul(&t_nu);
    let t_cross = t_nu.cross(&i_nu) + nu.cross(&t_i_nu);
    let t_gyro = Vector3::new(t_bq, -t_bp, 0.0) * (p.i_m * w_delta)
        + Vector3::new(bq, -bp, 0.0) * (p.i_m * d_w_delta);
    let t_damping = Vector3::new(p.a_roll * t_bp, p.a_pitch * t_bq, p.a_yaw * t_br);
    let gyro = Vector3::new(bq, -bp, 0.0) * (p.i_m * w_delta);
    let damping = Vector3::new(p.a_roll * bp, p.a_pitch * bq, p.a_yaw * br);
    let nu_dot = (torque - nu.cross(&i_nu) + gyro - damping).component_div(&inertia);
    let t_nu_dot = (d_torque - t_cross + t_gyro - t_damping).component_div(&inertia);

    // Ẇ η̇ and its tangent.
    let wdot = Vector3::new(
        -cth * dth * dpsi,
        -sphi * dphi * dth + cphi * cth * dphi * dpsi - sphi * sth * dth * dpsi,
        -cphi * dphi * dth - sphi * cth * dphi * dpsi - cphi * sth * dth * dpsi,
    );
    let t_wdot = Vector3::new(
        -d_prod(&[t.cth, eth, epsi]),
        -d_prod(&[t.sphi, ephi, eth]) + d_prod(&[t.cphi, t.cth, ephi, epsi])
            - d_prod(&[t.sphi, t.sth, eth, epsi]),
        -d_prod(&[t.cphi, ephi, eth])
            - d_prod(&[t.sphi, t.cth, ephi, epsi])
            - d_prod(&[t.cphi, t.sth, eth, epsi]),
    );
    let v = nu_dot - wdot;
    let t_v = t_nu_dot - t_wdot;

    // W⁻¹ applied to v: tan θ = sin θ / cos θ by the quotient rule.
    let tth = sth / cth;
    let t_tth = (t.sth.1 - tth * t.cth.1) / cth;
    let etth = (tth, t_tth);
    let vy = (v.y, t_v.y);
    let vz = (v.z, t_v.z);
    let num = sphi * v.y + cphi * v.z;
    let t_num = d_prod(&[t.sphi, vy]) + d_prod(&[t.cphi, vz]);
    let z = num / cth;
    Vector3::new(
        t_v.x + d_prod(&[t.sphi, etth, vy]) + d_prod(&[t.cphi, etth, vz]),
        d_prod(&[t.cphi, vy]) - d_prod(&[t.sphi, vz]),
        (t_num - z * t.cth.1) / cth,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::PlantParams;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The state and input as one vector: 16 states then 13 inputs.
    fn pack(s: &PlantState, u: &PlantInput) -> [f64; 29] {
        let mut x = [0.0; 29];
        x[0..3].copy_from_slice(s.position.as_slice());
        x[3..6].copy_from_slice(s.euler.as_slice());
        x[6..9].copy_from_slice(s.velocity.as_slice());
        x[9..12].copy_from_slice(s.euler_rates.as_slice());
        x[12..16].copy_from_slice(s.motors.as_slice());
        x[16..20].copy_from_slice(u.motor_command.as_slice());
        x[20..23].copy_from_slice(u.wind.as_slice());
        x[23..26].copy_from_slice(u.force.as_slice());
        x[26..29].copy_from_slice(u.torque.as_slice());
        x
    }

    fn unpack(x: &[f64; 29], grounded: bool) -> (PlantState, PlantInput) {
        let v3 = |i: usize| Vector3::new(x[i], x[i + 1], x[i + 2]);
        let v4 = |i: usize| Vector4::new(x[i], x[i + 1], x[i + 2], x[i + 3]);
        (
            PlantState {
                position: v3(0),
                euler: v3(3),
                velocity: v3(6),
                euler_rates: v3(9),
                motors: v4(12),
            },
            PlantInput {
                motor_command: v4(16),
                wind: v3(20),
                force: v3(23),
                torque: v3(26),
                grounded,
            },
        )
    }

    fn state_vec(d: &PlantState) -> [f64; 16] {
        let x = pack(d, &PlantInput::default());
        std::array::from_fn(|i| x[i])
    }

    /// Every column of the Jacobian against central differences of `derivatives`, for both
    /// models, with and without motor lag, airborne and grounded.
    #[test]
    fn tangent_matches_central_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for model in [PlantModel::Paper, PlantModel::Full] {
            for tau_m in [0.0, 0.03] {
                for grounded in [false, true] {
                    let plant = Plant::new(PlantParams {
                        model,
                        tau_m,
                        ..PlantParams::default()
                    });
                    for _ in 0..20 {
                        let mut x = [0.0; 29];
                        for (i, xi) in x.iter_mut().enumerate() {
                            let r: f64 = rng.random_range(-1.0..1.0);
                            *xi = match i {
                                3..=5 => 0.7 * r,
                                12..=19 => 600.0 + 150.0 * r,
                                _ => 2.0 * r,
                            };
                        }
                        let (s, u) = unpack(&x, grounded);
                        for j in 0..29 {
                            let mut e = [0.0; 29];
                            e[j] = 1.0;
                            let (ds, du) = unpack(&e, grounded);
                            let got = state_vec(&plant.derivatives_tangent(&s, &u, &ds, &du));
                            let h = 1e-6 * x[j].abs().max(1.0);
                            let (mut xp, mut xm) = (x, x);
                            xp[j] += h;
                            xm[j] -= h;
                            let (sp, up) = unpack(&xp, grounded);
                            let (sm, um) = unpack(&xm, grounded);
                            let fp = state_vec(&plant.derivatives(&sp, &up));
                            let fm = state_vec(&plant.derivatives(&sm, &um));
                            for i in 0..16 {
                                let fd = (fp[i] - fm[i]) / (2.0 * h);
                                let tol = 1e-6 * fd.abs().max(got[i].abs()) + 1e-6;
                                assert!(
                                    (fd - got[i]).abs() <= tol,
                                    "{model:?} tau_m {tau_m} grounded {grounded}: d f{i} / d x{j}: {} vs {fd}",
                                    got[i]
                                );
                            }
                        }
                    }
                }
            }
        }
    }
}
