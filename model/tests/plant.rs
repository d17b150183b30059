//! Plant dynamics against closed forms (design §2).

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

/// The paper's Table 2, typed in from the paper (not read from `PlantParams`).
mod table2 {
    pub const M: f64 = 0.468;
    pub const L: f64 = 0.225;
    pub const G: f64 = 9.81;
    pub const K: f64 = 2.980e-6;
    pub const B: f64 = 1.140e-7;
    pub const IXX: f64 = 4.856e-3;
    pub const IYY: f64 = 4.856e-3;
    pub const IZZ: f64 = 8.801e-3;
}

#[test]
fn defaults_are_table_2() {
    let p = PlantParams::default();
    use table2::*;
    assert_eq!((p.m, p.l, p.g, p.k, p.b), (M, L, G, K, B));
    assert_eq!((p.ixx, p.iyy, p.izz), (IXX, IYY, IZZ));
    assert_eq!(p.i_m, 3.357e-5);
    assert_eq!((p.ax, p.ay, p.az), (0.25, 0.25, 0.25));
}

#[test]
fn torques_follow_eq1_in_value() {
    // Oracle: Eq. 1 with Table 2's constants, evaluated by hand for each speed set. At rest,
    // level (η = 0, η̇ = 0) both models reduce to η̈ = τ / I (no rate terms; W = I for the full
    // model) and v̇ = (0, 0, U1/m − g): U2 = l k (ω4² − ω2²), U3 = l k (ω3² − ω1²),
    // U4 = b (ω1² − ω2² + ω3² − ω4²), U1 = k Σω².
    use table2::*;
    let h = 620.0;
    // (ω, U1, U2, U3, U4) with the differences of squares written out:
    // (h+10)² − (h−10)² = 40 h = 24800; (h+10)² + (h−10)² − 2h² = 200.
    let cases = [
        // Roll: ω4 = h + 10, ω2 = h − 10. U2 = l k · 24800; U4 = b (2h² − (h−10)² − (h+10)²)
        // = −200 b; U1 = k (4h² + 200).
        (
            Vector4::new(h, h - 10.0, h, h + 10.0),
            K * (4.0 * h * h + 200.0),
            L * K * 24800.0,
            0.0,
            -200.0 * B,
        ),
        // Pitch: ω3 = h + 10, ω1 = h − 10. U3 = l k · 24800; U4 = +200 b.
        (
            Vector4::new(h - 10.0, h, h + 10.0, h),
            K * (4.0 * h * h + 200.0),
            0.0,
            L * K * 24800.0,
            200.0 * B,
        ),
        // Yaw: ω1 = ω3 = h + 10, ω2 = ω4 = h − 10. U4 = b · 2 · 24800; no roll, pitch.
        (
            Vector4::new(h + 10.0, h - 10.0, h + 10.0, h - 10.0),
            K * (4.0 * h * h + 400.0),
            0.0,
            0.0,
            2.0 * 24800.0 * B,
        ),
        // Negative roll and pitch at once, unequal: ω = (h + 30, h + 20, h − 5, h − 15).
        // U2 = l k ((h−15)² − (h+20)²) = l k (−35 · (2h + 5)) = −l k · 43575;
        // U3 = l k ((h−5)² − (h+30)²) = l k (−35 · (2h + 25)) = −l k · 44275;
        // U4 = b ((h+30)² − (h+20)² + (h−5)² − (h−15)²) = b (10 (2h + 50) + 10 (2h − 20))
        //    = b · 25100; U1 = k (4h² + 2h (30 + 20 − 5 − 15) + 900 + 400 + 25 + 225)
        //    = k (4h² + 60 h + 1550).
        (
            Vector4::new(h + 30.0, h + 20.0, h - 5.0, h - 15.0),
            K * (4.0 * h * h + 60.0 * h + 1550.0),
            -L * K * 43575.0,
            -L * K * 44275.0,
            25100.0 * B,
        ),
    ];
    for model in [PlantModel::Paper, PlantModel::Full] {
        let plant = Plant::new(PlantParams {
            model,
            ..Default::default()
        });
        for (w, u1, u2, u3, u4) in cases {
            let d = plant.derivatives(&airborne(10.0, w), &input(w));
            let want = Vector3::new(u2 / IXX, u3 / IYY, u4 / IZZ);
            for i in 0..3 {
                assert!(
                    (d.euler_rates[i] - want[i]).abs() <= 1e-9 * want.amax(),
                    "{model:?} {w:?}: η̈[{i}] = {} vs Eq. 1 {}",
                    d.euler_rates[i],
                    want[i]
                );
            }
            assert!(
                (d.velocity.z - (u1 / M - G)).abs() < 1e-12,
                "{model:?} {w:?}"
            );
            assert!(d.velocity.x.abs() < 1e-15 && d.velocity.y.abs() < 1e-15);
        }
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
