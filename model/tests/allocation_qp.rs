//! The allocation QP's optimum (design §4) against a brute-force active-set enumeration on the
//! mixer of the paper's Eq. 1 (motor speeds and objective) and closed forms: yaw gives way
//! first.

use nalgebra::{Matrix4, Vector4};
use quadform_model::allocation::{AllocMethod, Allocator};
use quadform_model::PlantParams;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

mod common {
    pub mod qp_reference;
}
use common::qp_reference::{
    eq1_command, in_bounds, saturating_commands, unmet_expected, Reference, LAMBDA, W,
};

/// Largest motor-speed difference (rad/s) allowed between the QP and the brute force. The QP is
/// accurate to ~3e-9 in ũ = ω²/ω_max² (clarabel at QP_GAP_TOLERANCE, design §4), taken as
/// δ = 1e-8; with ω = ω_max √ũ, |Δω| = ω_max |√ũ − √ũ_ref| ≤ ω_max min(√δ, δ ω_max / (ω + ω_ref)).
fn omega_tolerance(p: &PlantParams, omega: f64, omega_ref: f64) -> f64 {
    const DELTA: f64 = 1e-8;
    p.w_max * DELTA.sqrt().min(DELTA * p.w_max / (omega + omega_ref))
}

/// The QP's motor speeds against the brute-force optimum; returns the worst |Δω| (rad/s).
fn check_against_brute_force(
    p: &PlantParams,
    r: &Reference,
    qp: &mut Allocator,
    command: &Vector4<f64>,
) -> (f64, f64) {
    let a = qp.allocate(command);
    assert!(a.used_qp && !a.fallback, "{command:?}");
    assert!(in_bounds(p, &a));
    let x = r.scaled_u(&a);
    let f = r.objective(&x, command);
    let (x_ref, f_ref) = r.brute_force(command);
    let rel = (f - f_ref) / f_ref;
    assert!(
        rel.abs() <= 1e-6,
        "objective {f} vs brute force {f_ref} (rel {rel:e}) for {command:?}"
    );
    // Motor speeds: ω_ref = ω_max √ũ_ref of the brute-force optimum (unique: the QP is
    // strictly convex).
    let mut worst: f64 = 0.0;
    for j in 0..4 {
        let w_ref = p.w_max * x_ref[j].sqrt();
        let d = (a.omega[j] - w_ref).abs();
        assert!(
            d <= omega_tolerance(p, a.omega[j], w_ref),
            "motor {}: QP {} vs brute force {w_ref} rad/s for {command:?}",
            j + 1,
            a.omega[j]
        );
        worst = worst.max(d);
    }
    // What the allocator reports as achieved is Eq. 1 of its own speeds.
    let eq1 = eq1_command(p, &a.omega);
    for i in 0..4 {
        assert!(
            (a.achieved[i] - eq1[i]).abs() <= 1e-12 * r.row_max()[i],
            "row {i}: achieved {} vs Eq. 1 {}",
            a.achieved[i],
            eq1[i]
        );
    }
    // The flags agree with the residual of the answer.
    assert_eq!(a.unmet, unmet_expected(&r.residual(&x, command)));
    (worst, rel.abs())
}

#[test]
fn qp_motor_speeds_match_brute_force_on_saturating_commands() {
    // Oracle: the brute-force enumeration of every active set of the design §4 QP, built on the
    // mixer of the paper's Eq. 1 (common/qp_reference.rs), not on the allocator's own matrix.
    let p = PlantParams::default();
    let r = Reference::new(p.clone());
    let mut qp = Allocator::new(&p, AllocMethod::Qp);
    let (mut worst_w, mut worst_f): (f64, f64) = (0.0, 0.0);
    for command in saturating_commands(&r, 1200, 2024) {
        let (w, f) = check_against_brute_force(&p, &r, &mut qp, &command);
        worst_w = worst_w.max(w);
        worst_f = worst_f.max(f);
    }
    assert_eq!(qp.fallbacks(), 0);
    eprintln!("worst relative objective error {worst_f:e}, worst |ω − ω_ref| {worst_w:e} rad/s");
}

#[test]
fn yaw_gives_way_first_at_the_yaw_vertex() {
    // Thrust, roll and pitch of the vertex u = (max, min, max, min): the largest yaw of the
    // whole box. Asking for more yaw than that leaves rows 1–3 exactly achievable at the
    // vertex, and no move away from it can increase yaw, so the optimum is the vertex itself:
    // rows 1–3 met (scaled residual < 1e-6), only yaw unmet.
    let p = PlantParams::default();
    let r = Reference::new(p.clone());
    let (lo, hi) = (p.w_min * p.w_min, p.w_max * p.w_max);
    let mut qp = Allocator::new(&p, AllocMethod::Qp);
    for sign in [1.0, -1.0] {
        let vertex = if sign > 0.0 {
            Vector4::new(hi, lo, hi, lo)
        } else {
            Vector4::new(lo, hi, lo, hi)
        };
        let mut command = r.b * vertex;
        command[3] *= 3.0;
        let a = qp.allocate(&command);
        assert!(a.used_qp && !a.fallback);
        let expected_unmet = if sign > 0.0 { 1 } else { -1 };
        assert_eq!(a.unmet, [0, 0, 0, expected_unmet], "{a:?}");
        for j in 0..4 {
            // ũ is accurate to ~1e-9 (see the brute-force test): ω to ~1e-5 rad/s at ω_min.
            assert!(
                (a.omega[j] - vertex[j].sqrt()).abs() < 1e-4,
                "{:?}",
                a.omega
            );
        }
    }
}

#[test]
fn yaw_gives_way_first_closed_form_at_hover_thrust() {
    // Hover thrust, no roll or pitch, yaw beyond the maximum. By the 1↔3 and 2↔4 symmetry the
    // optimum is ũ = (a, lo, a, lo) (roll and pitch exactly met), with the yaw-reducing pair at
    // its lower bound and a from the one-dimensional stationarity condition
    //   a = [W1 (T̃ − lo) + W4 (Ỹ + lo) + 2λh] / (W1 + W4 + 2λ)   (z1 = a + lo, z4 = a − lo).
    // The thrust row then keeps the residual r1 = −(W4 r4 + 2λ(a − h)) / W1: yaw gives way
    // 100× more than thrust.
    let p = PlantParams::default();
    let r = Reference::new(p.clone());
    let mut qp = Allocator::new(&p, AllocMethod::Qp);
    for yaw_factor in [1.2, 2.0, 5.0] {
        for sign in [1.0, -1.0] {
            let command = Vector4::new(p.m * p.g, 0.0, 0.0, sign * yaw_factor * r.row_max()[3]);
            let s = r.scaled_command(&command);
            let (t, y, lo, h) = (s[0], sign * s[3], r.lower, r.hover);
            let a_free = (W[0] * (t - lo) + W[3] * (y + lo) + 2.0 * LAMBDA * h)
                / (W[0] + W[3] + 2.0 * LAMBDA);
            assert!(a_free > lo && a_free < 1.0);
            let x_ref = if sign > 0.0 {
                Vector4::new(a_free, lo, a_free, lo)
            } else {
                Vector4::new(lo, a_free, lo, a_free)
            };
            // KKT sign for the pair at its lower bound: raising it must not lower the cost.
            let res_ref = r.residual(&x_ref, &command);
            let wm = Matrix4::from_diagonal(&Vector4::from(W));
            let grad =
                2.0 * r.b_scaled.transpose() * wm * res_ref + 2.0 * LAMBDA * x_ref.map(|v| v - h);
            let at_lower = if sign > 0.0 { [1, 3] } else { [0, 2] };
            for j in at_lower {
                assert!(grad[j] > 0.0);
            }
            // Cross-check the closed form with the brute force.
            let (x_bf, _) = r.brute_force(&command);
            assert!((x_bf - x_ref).amax() < 1e-12);

            let a = qp.allocate(&command);
            assert!(a.used_qp && !a.fallback);
            let x = r.scaled_u(&a);
            // 1e-6 = the unmet threshold; the QP is accurate to ~1e-9 in ũ.
            assert!((x - x_ref).amax() < 1e-6, "{x:?} vs {x_ref:?}");
            let res = r.residual(&x, &command);
            // Roll and pitch met; yaw unmet in the right direction; thrust only a 1/100 share.
            assert_eq!(a.unmet[1], 0);
            assert_eq!(a.unmet[2], 0);
            assert_eq!(a.unmet[3], if sign > 0.0 { 1 } else { -1 });
            let thrust_share = -(sign * W[3] * res_ref[3] + 2.0 * LAMBDA * (a_free - h)) / W[0];
            assert!((res_ref[0] - thrust_share).abs() < 1e-12);
            assert!((res[0] - thrust_share).abs() < 1e-6);
            assert!(res[0].abs() < 0.011 * res[3].abs());
        }
    }
}

#[test]
fn yaw_gives_way_first_for_random_achievable_thrust_roll_pitch() {
    // Thrust, roll and pitch from a random point of the box (jointly achievable), yaw far
    // beyond the maximum. Justified tolerance: with z = B̃ũ (B̃ is orthogonal for the '+'
    // mixer) and ỹ(z1..3) the largest feasible yaw, which is concave and √3-Lipschitz
    // (each bounding plane has slope ‖B̃_{1:3,j}‖ / |B̃_{4j}| = (√3/2)/(1/2)), optimality of
    // the QP against the point that meets rows 1–3 exactly gives
    //   Σ_{i≤3} W_i r_i² ≤ √3 W4 |r4| ‖r_{1:3}‖ + 8λ,
    // i.e. ‖r_{1:3}‖ ≤ √3 |r4| W4 / min(W1..3) (+ the λ term): rows 1–3 are met up to the
    // weight ratio while yaw absorbs the shortfall.
    let p = PlantParams::default();
    let r = Reference::new(p.clone());
    let (lo, hi) = (p.w_min * p.w_min, p.w_max * p.w_max);
    let mut qp = Allocator::new(&p, AllocMethod::Qp);
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    for _ in 0..300 {
        let u = Vector4::from_fn(|_, _| rng.random_range(lo..hi));
        let sign = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let mut command = r.b * u;
        command[3] = sign * rng.random_range(1.5..4.0) * r.row_max()[3];
        let a = qp.allocate(&command);
        assert!(a.used_qp && !a.fallback);
        let res = r.residual(&r.scaled_u(&a), &command);
        assert_eq!(a.unmet[3], if sign > 0.0 { 1 } else { -1 });
        let r13 = (res[0].powi(2) + res[1].powi(2) + res[2].powi(2)).sqrt();
        let lhs: f64 = (0..3).map(|i| W[i] * res[i] * res[i]).sum();
        let rhs = 3f64.sqrt() * W[3] * res[3].abs() * r13 + 8.0 * LAMBDA;
        assert!(
            lhs <= rhs * (1.0 + 1e-6) + 1e-9,
            "{lhs} > {rhs} for {command:?}"
        );
        assert!(r13 <= 3f64.sqrt() * res[3].abs() * W[3] / W[1] + 1e-3);
    }
}

#[test]
fn other_parameters_still_match_brute_force() {
    // A heavier vehicle with a wider speed range, w_min = 0 and stronger yaw.
    let p = PlantParams {
        m: 0.9,
        w_min: 0.0,
        w_max: 1400.0,
        b: 3e-7,
        l: 0.3,
        ..Default::default()
    };
    assert!(p.validate().is_ok());
    let r = Reference::new(p.clone());
    let mut qp = Allocator::new(&p, AllocMethod::Qp);
    for command in saturating_commands(&r, 200, 31) {
        check_against_brute_force(&p, &r, &mut qp, &command);
    }
}
