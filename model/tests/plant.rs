//! Plant dynamics against closed forms (SPEC §2).

use nalgebra::{Vector3, Vector4};
use quadform_model::plant::{Plant, PlantInput, PlantModel, PlantState};
use quadform_model::PlantParams;

fn airborne(z: f64, motors: Vector4<f64>) -> PlantState {
    PlantState::at_rest(Vector3::new(0.0, 0.0, z), 0.0, motors)
}

fn input(w: Vector4<f64>) -> PlantInput {
    PlantInput {
        motor_command: w,
        ..Default::default()
    }
}

#[test]
fn hover_is_an_equilibrium_in_both_models() {
    for model in [PlantModel::Paper, PlantModel::Full] {
        let plant = Plant::new(PlantParams {
            model,
            ..Default::default()
        });
        let w = plant.params.hover_speeds();
        let d = plant.derivatives(&airborne(10.0, w), &input(w));
        for v in d
            .position
            .iter()
            .chain(d.euler.iter())
            .chain(d.velocity.iter())
            .chain(d.euler_rates.iter())
        {
            assert!(v.abs() <= 1e-12, "{model:?}: derivative {v}");
        }
    }
}

#[test]
fn falls_at_minimum_speed_as_the_linear_ode_says() {
    // z'' = F/m - g - A z'/m with F = 4 k w_min^2: z(t) = z0 + v_inf (t - tau (1 - e^{-t/tau})).
    let p = PlantParams::default();
    let plant = Plant::new(PlantParams {
        model: PlantModel::Paper,
        ..p.clone()
    });
    let w = Vector4::repeat(p.w_min);
    let f = 4.0 * p.k * p.w_min * p.w_min;
    let tau = p.m / p.az;
    let v_inf = (f / p.m - p.g) * tau;
    let mut s = airborne(100.0, w);
    let h = 1e-3;
    for _ in 0..2000 {
        s = plant.rk4_step(&s, &input(w), h);
    }
    let t = 2.0;
    let z = 100.0 + v_inf * (t - tau * (1.0 - (-t / tau).exp()));
    let vz = v_inf * (1.0 - (-t / tau).exp());
    assert!(
        (s.position.z - z).abs() < 1e-9,
        "z {} vs {}",
        s.position.z,
        z
    );
    assert!((s.velocity.z - vz).abs() < 1e-9);
    assert!(s.position.x.abs() < 1e-15 && s.euler.norm() < 1e-15);
}

#[test]
fn torque_signs_follow_eq1() {
    let p = PlantParams::default();
    let h = p.hover_speed();
    for model in [PlantModel::Paper, PlantModel::Full] {
        let plant = Plant::new(PlantParams { model, ..p.clone() });
        // U2 = l k (w4^2 - w2^2) > 0 -> roll accelerates positive.
        let w = Vector4::new(h, h - 10.0, h, h + 10.0);
        let d = plant.derivatives(&airborne(10.0, w), &input(w));
        assert!(d.euler_rates.x > 0.0 && d.euler_rates.y.abs() < 1e-12);
        // U3 = l k (w3^2 - w1^2) > 0 -> pitch.
        let w = Vector4::new(h - 10.0, h, h + 10.0, h);
        let d = plant.derivatives(&airborne(10.0, w), &input(w));
        assert!(d.euler_rates.y > 0.0 && d.euler_rates.x.abs() < 1e-12);
        // U4 = b (w1^2 - w2^2 + w3^2 - w4^2) > 0 -> yaw.
        let w = Vector4::new(h + 10.0, h - 10.0, h + 10.0, h - 10.0);
        let d = plant.derivatives(&airborne(10.0, w), &input(w));
        assert!(d.euler_rates.z > 0.0);
        let expected = p.b * ((h + 10.0f64).powi(2) * 2.0 - (h - 10.0f64).powi(2) * 2.0) / p.izz;
        assert!((d.euler_rates.z - expected).abs() < 1e-12);
    }
}

/// A smooth, airborne, tumbling test input.
fn excite(plant: &Plant, h: f64, steps: usize) -> PlantState {
    let hv = plant.params.hover_speed();
    let w = Vector4::new(hv + 15.0, hv - 5.0, hv + 3.0, hv - 9.0);
    let mut s = airborne(10.0, w);
    s.euler_rates = Vector3::new(0.3, -0.2, 0.5);
    s.velocity = Vector3::new(0.5, -0.3, 0.2);
    let inp = PlantInput {
        wind: Vector3::new(1.0, -2.0, 0.1),
        ..input(w)
    };
    for _ in 0..steps {
        s = plant.rk4_step(&s, &inp, h);
    }
    s
}

fn state_error(a: &PlantState, b: &PlantState) -> f64 {
    (a.position - b.position)
        .norm()
        .max((a.euler - b.euler).norm())
        .max((a.velocity - b.velocity).norm())
        .max((a.euler_rates - b.euler_rates).norm())
}

#[test]
fn rk4_converges_at_fourth_order() {
    for model in [PlantModel::Paper, PlantModel::Full] {
        let plant = Plant::new(PlantParams {
            model,
            ..Default::default()
        });
        let t = 1.0;
        let reference = excite(&plant, t / 32000.0, 32000);
        let e1 = state_error(&excite(&plant, t / 100.0, 100), &reference);
        let e2 = state_error(&excite(&plant, t / 200.0, 200), &reference);
        let e3 = state_error(&excite(&plant, t / 400.0, 400), &reference);
        let r1 = e1 / e2;
        let r2 = e2 / e3;
        assert!(
            (13.0..19.0).contains(&r1),
            "{model:?}: ratio {r1} (errors {e1:e} {e2:e})"
        );
        assert!(
            (13.0..19.0).contains(&r2),
            "{model:?}: ratio {r2} (errors {e2:e} {e3:e})"
        );
    }
}

/// Runs both models for 1 s from the same state, excitation amplitude `eps`; returns the largest
/// Euler-angle difference and the largest angle reached.
fn model_gap(eps: f64) -> (f64, f64) {
    let p = PlantParams::default();
    let paper = Plant::new(PlantParams {
        model: PlantModel::Paper,
        ..p.clone()
    });
    let full = Plant::new(PlantParams {
        model: PlantModel::Full,
        ..p.clone()
    });
    let hv = p.hover_speed();
    let w = Vector4::new(
        hv + 5.0 * eps,
        hv - 2.0 * eps,
        hv - 5.0 * eps,
        hv + 3.0 * eps,
    );
    let mut a = airborne(10.0, w);
    a.euler_rates = Vector3::new(0.1, -0.1, 0.2) * eps;
    let mut b = a;
    let mut gap: f64 = 0.0;
    for _ in 0..1000 {
        a = paper.rk4_step(&a, &input(w), 1e-3);
        b = full.rk4_step(&b, &input(w), 1e-3);
        gap = gap.max((a.euler - b.euler).amax());
    }
    (gap, a.euler.amax())
}

#[test]
fn paper_and_full_agree_at_small_angles() {
    // Both models share the same linearisation about hover; what differs (the W(eta) coupling,
    // the gyroscopic sign, the inertia cross terms) is second order in angles and rates. So the
    // gap relative to the motion shrinks linearly with the amplitude, and the absolute gap
    // quadratically.
    let (g1, a1) = model_gap(0.1);
    let (g2, a2) = model_gap(0.05);
    assert!(a1 > 0.05, "the test must excite the attitude: {a1}");
    let ratio = g1 / g2;
    assert!(
        (3.5..4.5).contains(&ratio),
        "gap ratio {ratio} ({g1:e} at {a1}, {g2:e} at {a2})"
    );
    // Stated bound: at 0.1 rad of attitude motion the two models agree to 3 % of it.
    assert!(g1 < 0.03 * a1, "gap {g1} vs motion {a1}");
}

#[test]
fn full_model_gyroscopic_term_matches_its_derivation() {
    // Only rotor momentum: pitch rate with net rotor spin gives roll acceleration
    // +I_M w_delta q / Ixx in the full model, the opposite in the paper's Eq. 2.
    let p = PlantParams {
        a_roll: 0.0,
        a_pitch: 0.0,
        a_yaw: 0.0,
        ..Default::default()
    };
    let hv = p.hover_speed();
    // Equal torques from pairs: w1 = w3 = hv + d, w2 = w4 = hv - d' chosen so U4 cancels is
    // impossible with w_delta != 0, so compare the roll component only (U2 = 0, U3 = 0).
    let w = Vector4::new(hv + 20.0, hv, hv + 20.0, hv);
    let mut s = airborne(10.0, w);
    s.euler_rates = Vector3::new(0.0, 0.4, 0.0);
    let wd = w[0] - w[1] + w[2] - w[3];
    let full = Plant::new(PlantParams {
        model: PlantModel::Full,
        ..p.clone()
    })
    .derivatives(&s, &input(w));
    let paper = Plant::new(PlantParams {
        model: PlantModel::Paper,
        ..p.clone()
    })
    .derivatives(&s, &input(w));
    let expected = p.i_m * wd * 0.4 / p.ixx;
    assert!(
        (full.euler_rates.x - expected).abs() < 1e-12,
        "{} vs {}",
        full.euler_rates.x,
        expected
    );
    assert!((paper.euler_rates.x + expected).abs() < 1e-12);
}

#[test]
fn drag_acts_on_air_relative_velocity() {
    let p = PlantParams::default();
    let plant = Plant::new(PlantParams {
        model: PlantModel::Paper,
        ..p.clone()
    });
    let w = p.hover_speeds();
    let s = airborne(10.0, w);
    let wind = Vector3::new(2.0, -1.0, 0.5);
    let d = plant.derivatives(&s, &PlantInput { wind, ..input(w) });
    assert!((d.velocity.x - p.ax * 2.0 / p.m).abs() < 1e-12);
    assert!((d.velocity.y + p.ay * 1.0 / p.m).abs() < 1e-12);
    assert!((d.velocity.z - p.az * 0.5 / p.m).abs() < 1e-12);
}

#[test]
fn motor_lag_is_first_order() {
    let p = PlantParams {
        tau_m: 0.05,
        ..Default::default()
    };
    let plant = Plant::new(PlantParams {
        model: PlantModel::Paper,
        ..p.clone()
    });
    let hv = p.hover_speed();
    let mut s = airborne(10.0, Vector4::repeat(hv));
    let cmd = Vector4::repeat(hv + 50.0);
    for _ in 0..100 {
        s = plant.rk4_step(&s, &input(cmd), 1e-3);
    }
    let expected = hv + 50.0 * (1.0 - (-0.1f64 / 0.05).exp());
    assert!(
        (s.motors[0] - expected).abs() < 1e-6,
        "{} vs {}",
        s.motors[0],
        expected
    );
}
