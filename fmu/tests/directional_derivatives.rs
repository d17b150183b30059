//! fmi2GetDirectionalDerivative of QuadPlant (Model Exchange) through the FMI C API.
//!
//! Oracle: central differences of the FMU's own derivatives and outputs — an independent
//! method of differentiation. Each known (the 12 states through fmi2SetContinuousStates, the
//! 13 inputs through fmi2SetReal) is moved by ±h and fmi2GetDerivatives / fmi2GetReal read
//! again; (f(x + h) − f(x − h)) / 2h must agree with the directional derivative along that
//! known to 1e-6 relative with an absolute floor of 1e-9, for every (unknown, known) pair at
//! 100 seeded random airborne states and inputs per plant model. The step, per known: the
//! Euler angles enter through sines, cosines and tan θ, so h = ε^(1/3) · max(|x|, 1) (ε the
//! f64 machine epsilon: the step that balances the O(h²) truncation error against rounding);
//! along every other known each derivative is a polynomial of degree at most 2 (products of
//! rates, squared motor speeds, linear drag and loads), which central differences
//! differentiate exactly, so h = 1e-3 · max(|x|, 1) keeps rounding small. The motor speeds
//! stay inside [w_min, w_max] by more than any step, so the clamp does not act. Linearity: a
//! random combination of the knowns in one call equals the same combination of the columns.
//!
//! Then the arguments: NULL arrays with nonzero sizes, unknown and unsuitable references,
//! non-finite seeds, states the standard does not allow and a Co-Simulation instance all give
//! fmi2Error with a message naming the problem, and the library survives every one.

mod common;

use common::*;
use quadform_fmi_import::{Fmu, Instance, Interface, Status};

/// Value references: states, their derivatives, inputs.
struct Refs {
    states: Vec<u32>,
    derivatives: Vec<u32>,
    inputs: Vec<u32>,
}

impl Refs {
    fn of(fmu: &Fmu) -> Refs {
        let vr = |n: &str| fmu.vr(n).unwrap();
        Refs {
            states: STATES.iter().map(|n| vr(n)).collect(),
            derivatives: STATES.iter().map(|n| vr(&format!("der({n})"))).collect(),
            inputs: INPUTS.iter().map(|n| vr(n)).collect(),
        }
    }

    /// The unknowns: the 12 derivatives, then the 12 states as outputs.
    fn unknowns(&self) -> Vec<u32> {
        self.derivatives
            .iter()
            .chain(&self.states)
            .copied()
            .collect()
    }

    /// The knowns: the 12 states, then the 13 inputs.
    fn knowns(&self) -> Vec<u32> {
        self.states.iter().chain(&self.inputs).copied().collect()
    }
}

/// The unknowns (derivatives, then state outputs) at states `x` and inputs `u`.
fn unknowns_at(i: &mut Instance, r: &Refs, x: &[f64], u: &[f64]) -> Vec<f64> {
    assert_eq!(i.set_real(&r.inputs, u), Status::Ok);
    assert_eq!(i.set_continuous_states(x), Status::Ok);
    let mut dx = vec![0.0; 12];
    assert_eq!(i.get_derivatives(&mut dx), Status::Ok);
    let mut y = vec![0.0; 12];
    assert_eq!(i.get_real(&r.states, &mut y), Status::Ok);
    dx.extend(y);
    dx
}

fn last_message(i: &Instance) -> String {
    i.logs()
        .last()
        .map(|l| l.message.clone())
        .unwrap_or_default()
}

#[test]
fn directional_derivatives_agree_with_central_differences_for_both_models() {
    let fmu = plant();
    let r = Refs::of(&fmu);
    let (unknowns, knowns) = (r.unknowns(), r.knowns());
    let names: Vec<String> = STATES
        .iter()
        .map(|s| format!("der({s})"))
        .chain(STATES.iter().map(|s| s.to_string()))
        .collect();
    let known_names: Vec<&str> = STATES.iter().chain(INPUTS.iter()).copied().collect();
    let mut rng = Rng(0xD1F_F00D_5EED_0001);
    let h_angle = f64::EPSILON.cbrt();
    let mut worst = 0.0f64;
    let mut nonzero = 0usize;
    for model in ["paper", "full"] {
        let mut i = me_plant(&fmu, model);
        for point in 0..100 {
            let (x, u) = random_airborne_point(&mut rng);
            let mut columns = Vec::with_capacity(knowns.len());
            for (j, &known) in knowns.iter().enumerate() {
                // The directional derivative along known j, at (x, u).
                unknowns_at(&mut i, &r, &x, &u);
                let mut dd = vec![f64::NAN; unknowns.len()];
                let s = i.get_directional_derivative(&unknowns, &[known], &[1.0], &mut dd);
                assert_eq!(s, Status::Ok, "{}", last_message(&i));
                // Central differences.
                let (mut xp, mut up) = (x.clone(), u.clone());
                let (mut xm, mut um) = (x.clone(), u.clone());
                let v = if j < 12 { x[j] } else { u[j - 12] };
                let h = if (3..6).contains(&j) { h_angle } else { 1e-3 } * v.abs().max(1.0);
                if j < 12 {
                    xp[j] += h;
                    xm[j] -= h;
                } else {
                    up[j - 12] += h;
                    um[j - 12] -= h;
                }
                let fp = unknowns_at(&mut i, &r, &xp, &up);
                let fm = unknowns_at(&mut i, &r, &xm, &um);
                for (k, name) in names.iter().enumerate() {
                    let fd = (fp[k] - fm[k]) / (2.0 * h);
                    let tol = (1e-6 * fd.abs()).max(1e-9);
                    let err = (dd[k] - fd).abs();
                    assert!(
                        err <= tol,
                        "{model}, point {point}: d {name} / d {}: {} vs central difference {fd} (error {err:e})",
                        known_names[j],
                        dd[k]
                    );
                    worst = worst.max(err / tol);
                    nonzero += usize::from(fd != 0.0);
                }
                columns.push(dd);
            }
            // Linearity: one call along a combination of all knowns.
            unknowns_at(&mut i, &r, &x, &u);
            let seed: Vec<f64> = (0..knowns.len()).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let mut dd = vec![0.0; unknowns.len()];
            let s = i.get_directional_derivative(&unknowns, &knowns, &seed, &mut dd);
            assert_eq!(s, Status::Ok);
            for k in 0..unknowns.len() {
                let want: f64 = columns.iter().zip(&seed).map(|(c, s)| c[k] * s).sum();
                let scale: f64 = columns
                    .iter()
                    .zip(&seed)
                    .map(|(c, s)| (c[k] * s).abs())
                    .sum();
                assert!(
                    (dd[k] - want).abs() <= 1e-12 * scale.max(1e-300),
                    "{model}, point {point}: {} along the combination: {} vs {want}",
                    names[k],
                    dd[k]
                );
            }
        }
        assert_eq!(i.terminate(), Status::Ok);
    }
    // The Jacobian is not trivially zero: most declared dependencies are active.
    assert!(nonzero > 100 * 140, "only {nonzero} nonzero entries");
    eprintln!("worst error / tolerance: {worst:.3e}; {nonzero} nonzero entries");
}

#[test]
fn state_outputs_are_identities_and_clamped_motors_have_no_effect() {
    let fmu = plant();
    let r = Refs::of(&fmu);
    let mut i = me_plant(&fmu, "full");
    let (x, mut u) = random_airborne_point(&mut Rng(42));
    // Motor 1 above w_max = 1000 rad/s: the clamp holds it, so it moves nothing.
    u[0] = 1200.0;
    unknowns_at(&mut i, &r, &x, &u);
    let unknowns = r.unknowns();
    let mut dd = vec![f64::NAN; 24];
    let s = i.get_directional_derivative(&unknowns, &[r.inputs[0]], &[1.0], &mut dd);
    assert_eq!(s, Status::Ok);
    assert!(dd.iter().all(|&v| v == 0.0), "{dd:?}");
    // Motor 2 inside the range moves the vertical acceleration.
    let s = i.get_directional_derivative(&unknowns, &[r.inputs[1]], &[1.0], &mut dd);
    assert_eq!(s, Status::Ok);
    assert!(dd[8] > 0.0, "d der(vz) / d motor.w2 = {}", dd[8]);
    for (j, &known) in r.states.iter().enumerate() {
        let s = i.get_directional_derivative(&r.states, &[known], &[2.5], &mut dd[..12]);
        assert_eq!(s, Status::Ok);
        for (k, &v) in dd[..12].iter().enumerate() {
            assert_eq!(
                v,
                if k == j { 2.5 } else { 0.0 },
                "d {} / d {}",
                STATES[k],
                STATES[j]
            );
        }
    }
    // der(x) = vx: d der(x) / d vx = 1.
    let s = i.get_directional_derivative(&[r.derivatives[0]], &[r.states[6]], &[1.0], &mut dd[..1]);
    assert_eq!((s, dd[0]), (Status::Ok, 1.0));
}

#[test]
fn initialization_and_terminated_modes_give_the_hover_closed_form() {
    // Default start: level hover at z = 1 m, every motor at ω_h = √(m g / 4k). Then
    // d der(vz) / d ω_i = 2 k ω_h / m and d der(vx) / d pitch = g.
    let fmu = plant();
    let r = Refs::of(&fmu);
    let (m, g, k): (f64, f64, f64) = (0.468, 9.81, 2.980e-6);
    let w_h = (m * g / (4.0 * k)).sqrt();
    let mut i = fmu
        .instantiate("dd-init", Interface::ModelExchange, false)
        .unwrap();
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    let check = |i: &mut Instance| {
        let mut dd = [0.0; 2];
        let s = i.get_directional_derivative(
            &[r.derivatives[8], r.derivatives[6]],
            &[r.inputs[2], r.states[4]],
            &[1.0, 0.0],
            &mut dd,
        );
        assert_eq!(s, Status::Ok, "{}", last_message(i));
        assert!((dd[0] - 2.0 * k * w_h / m).abs() <= 1e-12, "{}", dd[0]);
        assert_eq!(dd[1], 0.0);
        let s =
            i.get_directional_derivative(&[r.derivatives[6]], &[r.states[4]], &[1.0], &mut dd[..1]);
        assert_eq!(s, Status::Ok);
        assert!((dd[0] - g).abs() <= 1e-12, "{}", dd[0]);
    };
    check(&mut i);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    check(&mut i);
    assert_eq!(i.terminate(), Status::Ok);
    check(&mut i);
}

#[test]
fn bad_arguments_and_states_give_error_with_a_reason() {
    let fmu = plant();
    let r = Refs::of(&fmu);
    let unknown = [r.derivatives[6]];
    let known = [r.states[4]];
    let seed = [1.0];
    let fresh = || me_plant(&fmu, "paper");

    // NULL arrays with a nonzero size, each argument in turn.
    for which in 0..4 {
        let i = fresh();
        let (api, c) = i.raw();
        let mut out = [0.0];
        let null_u = std::ptr::null::<u32>();
        let st = unsafe {
            (api.fmi2GetDirectionalDerivative)(
                c,
                if which == 0 { null_u } else { unknown.as_ptr() },
                1,
                if which == 1 { null_u } else { known.as_ptr() },
                1,
                if which == 2 {
                    std::ptr::null()
                } else {
                    seed.as_ptr()
                },
                if which == 3 {
                    std::ptr::null_mut()
                } else {
                    out.as_mut_ptr()
                },
            )
        };
        assert_eq!(Status::from_raw(st), Status::Error, "NULL argument {which}");
        assert!(
            last_message(&i).contains("NULL array"),
            "{}",
            last_message(&i)
        );
    }
    // NULL arrays with size 0: nothing to compute, nothing read.
    {
        let i = fresh();
        let (api, c) = i.raw();
        let st = unsafe {
            (api.fmi2GetDirectionalDerivative)(
                c,
                std::ptr::null(),
                0,
                std::ptr::null(),
                0,
                std::ptr::null(),
                std::ptr::null_mut(),
            )
        };
        assert_eq!(Status::from_raw(st), Status::Ok);
    }

    // References: (unknowns, knowns, what the message must name).
    let vr = |n: &str| fmu.vr(n).unwrap();
    let cases: Vec<(Vec<u32>, Vec<u32>, String)> = vec![
        (vec![9999], known.to_vec(), "9999".into()),
        (unknown.to_vec(), vec![9999], "9999".into()),
        (vec![vr("plant.m")], known.to_vec(), "plant.m".into()),
        (vec![vr("motor.w1")], known.to_vec(), "motor.w1".into()),
        (unknown.to_vec(), vec![vr("plant.m")], "plant.m".into()),
        (unknown.to_vec(), vec![vr("der(vx)")], "der(vx)".into()),
        (unknown.to_vec(), vec![vr("initial.z")], "initial.z".into()),
        // A Boolean output is no Real.
        (vec![vr("grounded")], known.to_vec(), "grounded".into()),
        // The second of two is bad.
        (vec![unknown[0], 7777], known.to_vec(), "7777".into()),
    ];
    for (u, k, name) in cases {
        let mut i = fresh();
        let mut out = vec![0.0; u.len()];
        let seeds = vec![1.0; k.len()];
        let s = i.get_directional_derivative(&u, &k, &seeds, &mut out);
        assert_eq!(s, Status::Error, "{u:?} / {k:?} accepted");
        let msg = last_message(&i);
        assert!(
            msg.contains("fmi2GetDirectionalDerivative") && msg.contains(&name),
            "{msg}"
        );
    }
    // Non-finite seeds.
    for bad in [f64::NAN, f64::INFINITY] {
        let mut i = fresh();
        let mut out = [0.0];
        let s = i.get_directional_derivative(&unknown, &known, &[bad], &mut out);
        assert_eq!(s, Status::Error);
        assert!(
            last_message(&i).contains("must be finite"),
            "{}",
            last_message(&i)
        );
    }

    // States the standard does not allow: Instantiated (before initialisation).
    let mut i = fmu
        .instantiate("dd-early", Interface::ModelExchange, false)
        .unwrap();
    let mut out = [0.0];
    let s = i.get_directional_derivative(&unknown, &known, &seed, &mut out);
    assert_eq!(s, Status::Error);
    assert!(
        last_message(&i).contains("Illegal call sequence"),
        "{}",
        last_message(&i)
    );

    // Co-Simulation declares providesDirectionalDerivative = false.
    let mut cs = fmu
        .instantiate("dd-cs", Interface::CoSimulation, false)
        .unwrap();
    assert_eq!(cs.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(cs.enter_initialization_mode(), Status::Ok);
    assert_eq!(cs.exit_initialization_mode(), Status::Ok);
    let s = cs.get_directional_derivative(&[r.states[0]], &[r.inputs[0]], &seed, &mut out);
    assert_eq!(s, Status::Error);
    assert!(
        last_message(&cs).contains("Co-Simulation"),
        "{}",
        last_message(&cs)
    );
    // Refused without harm: the instance still steps.
    assert_eq!(cs.do_step(0.0, 0.01, true), Status::Ok);

    // After all that, a good call on a fresh instance still works.
    let mut i = fresh();
    let s = i.get_directional_derivative(&unknown, &known, &seed, &mut out);
    assert_eq!(s, Status::Ok);
    assert!(
        (out[0] - 9.81).abs() <= 1e-12,
        "d der(vx) / d pitch = {}",
        out[0]
    );
}
