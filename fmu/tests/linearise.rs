//! The linearise example (fmu/examples/linearise.rs, compiled in here) against the closed
//! form of the hover linearisation, for both plant models.
//!
//! Oracle: the equations of design §2 linearised by hand at hover (level, at rest, ψ = 0,
//! every motor at ω_h = √(m g / 4k), so the thrust is m g and the gyroscopic and coupling
//! terms vanish with the rates), with the parameters the FMU declares:
//! - kinematics: d(position)/dt = velocity, d(angles)/dt = rates (ones);
//! - gravity through the tilt: ∂ẍ/∂θ = g, ∂ÿ/∂φ = −g (thrust direction (sin θ, −sin φ, 1)
//!   to first order);
//! - drag: ∂v̇/∂v = −diag(ax, ay, az)/m; rotational drag: −diag(a_roll/Ixx, a_pitch/Iyy,
//!   a_yaw/Izz);
//! - B: ∂z̈/∂ωᵢ = 2kω_h/m for every motor; roll from motors 2 and 4 (∓2lkω_h/Ixx), pitch from
//!   1 and 3 (∓2lkω_h/Iyy), yaw from all four (±2bω_h/Izz, signs of U4);
//! - nothing else (every other entry zero), so A's eigenvalues are 0 (six times: positions and
//!   angles), −ax/m, −ay/m, −az/m, −a_roll/Ixx, −a_pitch/Iyy and −a_yaw/Izz.

mod common;

#[allow(dead_code)]
#[path = "../examples/linearise.rs"]
mod example;

use common::*;
use nalgebra::SMatrix;

#[test]
fn hover_linearisation_has_the_closed_form_and_its_eigenvalues() {
    let fmu = plant();
    let p = |n: &str| start_real(&fmu, &format!("plant.{n}"));
    let (m, g, k, l, b) = (p("m"), p("g"), p("k"), p("l"), p("b"));
    let (ixx, iyy, izz) = (p("ixx"), p("iyy"), p("izz"));
    let drag = [p("ax") / m, p("ay") / m, p("az") / m];
    let rot = [p("a_roll") / ixx, p("a_pitch") / iyy, p("a_yaw") / izz];
    let w = (m * g / (4.0 * k)).sqrt();

    let mut a = SMatrix::<f64, 12, 12>::zeros();
    for i in 0..6 {
        a[(i, i + 6)] = 1.0;
    }
    a[(6, 4)] = g;
    a[(7, 3)] = -g;
    for i in 0..3 {
        a[(6 + i, 6 + i)] = -drag[i];
        a[(9 + i, 9 + i)] = -rot[i];
    }
    let mut bm = SMatrix::<f64, 12, 4>::zeros();
    for j in 0..4 {
        bm[(8, j)] = 2.0 * k * w / m;
    }
    bm[(9, 1)] = -2.0 * l * k * w / ixx;
    bm[(9, 3)] = 2.0 * l * k * w / ixx;
    bm[(10, 0)] = -2.0 * l * k * w / iyy;
    bm[(10, 2)] = 2.0 * l * k * w / iyy;
    for (j, s) in [1.0, -1.0, 1.0, -1.0].iter().enumerate() {
        bm[(11, j)] = s * 2.0 * b * w / izz;
    }
    let mut eig: Vec<f64> = [0.0; 6]
        .iter()
        .chain(&drag)
        .chain(&rot)
        .map(|v| -v)
        .collect();
    eig.sort_by(f64::total_cmp);

    for model in ["paper", "full"] {
        let lin = example::linearise(&fmu, model).unwrap();
        assert!(
            (lin.hover - w).abs() <= 1e-12 * w,
            "{model}: ω_h = {}",
            lin.hover
        );
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-12 * y.abs().max(1.0);
        for r in 0..12 {
            for c in 0..12 {
                assert!(
                    close(lin.a[(r, c)], a[(r, c)]),
                    "{model}: A[der({}), {}] = {} vs {}",
                    example::STATES[r],
                    example::STATES[c],
                    lin.a[(r, c)],
                    a[(r, c)]
                );
            }
            for c in 0..4 {
                assert!(
                    close(lin.b[(r, c)], bm[(r, c)]),
                    "{model}: B[der({}), {}] = {} vs {}",
                    example::STATES[r],
                    example::MOTORS[c],
                    lin.b[(r, c)],
                    bm[(r, c)]
                );
            }
        }
        let got = lin.eigenvalues();
        assert_eq!(got.len(), 12);
        for (e, want) in got.iter().zip(&eig) {
            assert!(
                (e.re - want).abs() <= 1e-9 && e.im.abs() <= 1e-9,
                "{model}: eigenvalues {got:?} vs {eig:?}"
            );
        }
    }
}
