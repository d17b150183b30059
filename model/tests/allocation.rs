//! Motor allocation (design §4) against independent references: closed forms, nalgebra's LU of
//! the mixer, the unmet-row flags, absurd and non-finite commands, and no allocation on the
//! feasible path. The QP optimum itself is checked in allocation_qp.rs.

use nalgebra::Vector4;
use quadform_model::allocation::{AllocMethod, Allocation, Allocator};
use quadform_model::PlantParams;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

mod common {
    pub mod alloc_counter;
    pub mod qp_reference;
}
use common::alloc_counter::allocations;
use common::qp_reference::{in_bounds, saturating_commands, unmet_expected, Reference};

#[test]
fn hover_command_gives_hover_speeds() {
    let p = PlantParams::default();
    let hover = (p.m * p.g / (4.0 * p.k)).sqrt();
    let u = Vector4::new(p.m * p.g, 0.0, 0.0, 0.0);
    for method in [AllocMethod::Inverse, AllocMethod::Qp] {
        let mut alloc = Allocator::new(&p, method);
        let a = alloc.allocate(&u);
        for j in 0..4 {
            assert!(
                (a.omega[j] - hover).abs() < 1e-9 * hover,
                "{method:?}: {:?}",
                a.omega
            );
        }
        assert!((a.achieved[0] - p.m * p.g).abs() < 1e-12);
        assert_eq!(a.unmet, [0; 4]);
        assert!(!a.used_qp && !a.fallback);
    }
}

#[test]
fn qp_equals_inverse_whenever_inverse_is_feasible() {
    let p = PlantParams::default();
    let r = Reference::new(p.clone());
    let mut qp = Allocator::new(&p, AllocMethod::Qp);
    let mut inv = Allocator::new(&p, AllocMethod::Inverse);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (lo, hi) = (p.w_min * p.w_min, p.w_max * p.w_max);
    let mut checked = 0;
    for _ in 0..2000 {
        // A random point strictly inside the box of u = ω²; its command is feasible.
        let u_true = Vector4::from_fn(|_, _| rng.random_range(lo * 1.001..hi * 0.999));
        let command = r.b * u_true;
        if !r.feasible(&r.inverse(&command)) {
            continue;
        }
        let a = qp.allocate(&command);
        let b = inv.allocate(&command);
        assert_eq!(a, b, "QP must return exactly the inverse answer");
        assert!(!a.used_qp && !a.fallback);
        assert_eq!(a.unmet, [0; 4]);
        for j in 0..4 {
            assert!((a.omega[j] * a.omega[j] - u_true[j]).abs() < 1e-9 * hi);
        }
        checked += 1;
    }
    assert!(checked > 1900);
    assert_eq!(qp.fallbacks(), 0);
}

#[test]
fn inverse_method_is_the_clipped_inverse() {
    let p = PlantParams::default();
    let r = Reference::new(p.clone());
    let mut inv = Allocator::new(&p, AllocMethod::Inverse);
    for command in saturating_commands(&r, 500, 11) {
        let a = inv.allocate(&command);
        let u = r
            .inverse(&command)
            .map(|v| v.clamp(p.w_min * p.w_min, p.w_max * p.w_max));
        for j in 0..4 {
            assert!(
                (a.omega[j] - u[j].sqrt()).abs() < 1e-9,
                "{:?} vs {:?}",
                a.omega,
                u
            );
        }
        assert!(!a.used_qp && !a.fallback);
        let res = r.residual(&r.scaled_u(&a), &command);
        assert_eq!(a.unmet, unmet_expected(&res));
    }
}

#[test]
fn unmet_signs_follow_the_request() {
    let p = PlantParams::default();
    let r = Reference::new(p.clone());
    let max = r.row_max();
    let hover_thrust = p.m * p.g;
    for method in [AllocMethod::Inverse, AllocMethod::Qp] {
        let mut alloc = Allocator::new(&p, method);
        // Too much thrust: every motor at ω_max, achieved below the request → +1.
        let a = alloc.allocate(&Vector4::new(1.5 * max[0], 0.0, 0.0, 0.0));
        assert_eq!(a.unmet, [1, 0, 0, 0], "{method:?}");
        assert!(a
            .omega
            .iter()
            .all(|&w| (w - p.w_max).abs() < 1e-6 * p.w_max));
        // Too little thrust: every motor at ω_min, achieved above → −1.
        let a = alloc.allocate(&Vector4::new(0.0, 0.0, 0.0, 0.0));
        assert_eq!(a.unmet, [-1, 0, 0, 0], "{method:?}");
        assert!(a
            .omega
            .iter()
            .all(|&w| (w - p.w_min).abs() < 1e-6 * p.w_max));
        // Torques beyond reach in either direction, at hover thrust.
        for row in 1..4 {
            for sign in [1.0, -1.0] {
                let mut command = Vector4::new(hover_thrust, 0.0, 0.0, 0.0);
                command[row] = sign * 2.0 * max[row];
                let a = alloc.allocate(&command);
                let expected = if sign > 0.0 { 1 } else { -1 };
                assert_eq!(
                    a.unmet[row], expected,
                    "{method:?} row {row} sign {sign}: {a:?}"
                );
                // Independent: the sign of the achieved-minus-requested row.
                let diff = a.achieved[row] - command[row];
                assert_eq!(diff < 0.0, sign > 0.0);
            }
        }
    }
}

#[test]
fn absurd_and_non_finite_commands_stay_in_bounds_and_deterministic() {
    let p = PlantParams::default();
    let hover = (p.m * p.g / (4.0 * p.k)).sqrt();
    let big = [1e9, -1e9, 1e15, -1e15, 1e300, f64::MAX, -f64::MAX];
    let mut commands = Vec::new();
    for &v in &big {
        for row in 0..4 {
            let mut c = Vector4::new(p.m * p.g, 0.0, 0.0, 0.0);
            c[row] = v;
            commands.push(c);
        }
        commands.push(Vector4::repeat(v));
        commands.push(Vector4::new(v, -v, v, -v));
    }
    let non_finite = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
    for &v in &non_finite {
        for row in 0..4 {
            let mut c = Vector4::new(p.m * p.g, 0.0, 0.0, 0.0);
            c[row] = v;
            commands.push(c);
        }
    }
    let r = Reference::new(p.clone());
    let (lo, hi) = (p.w_min * p.w_min, p.w_max * p.w_max);
    let mut qp_failures = 0;
    for method in [AllocMethod::Inverse, AllocMethod::Qp] {
        let mut first = Allocator::new(&p, method);
        let mut second = Allocator::new(&p, method);
        let mut flagged = 0;
        for c in &commands {
            let a = first.allocate(c);
            assert!(in_bounds(&p, &a), "{method:?} {c:?}: {a:?}");
            let b = second.allocate(c);
            assert_eq!(
                format!("{a:?}"),
                format!("{b:?}"),
                "deterministic for {c:?}"
            );
            flagged += u64::from(a.fallback);
            if c.iter().any(|v| !v.is_finite()) {
                // Documented: non-finite commands give hover speeds and count as a fallback.
                assert!(a.fallback && !a.used_qp);
                assert!(a.omega.iter().all(|&w| (w - hover).abs() < 1e-9));
            } else if a.fallback && a.used_qp && c.amax() <= 1e15 {
                // A failed QP falls back to the clipped inverse (nalgebra LU reference).
                qp_failures += 1;
                // Rounding in B⁻¹U scales with its largest (clipped-away) entry.
                let raw = r.inverse(c);
                let tol = 1e-14 * raw.amax() + 1e-9 * hi;
                let u = raw.map(|v| v.clamp(lo, hi));
                for j in 0..4 {
                    let got = a.omega[j] * a.omega[j];
                    assert!((got - u[j]).abs() < tol, "{c:?}: {a:?} vs {u:?}");
                }
            }
        }
        assert_eq!(first.fallbacks(), flagged);
        assert!(flagged >= (non_finite.len() * 4) as u64);
        first.reset_counters();
        assert_eq!(first.fallbacks(), 0);
    }
    // Roll or pitch torques of 1e9 N·m (~1e9 times the reachable range) defeat clarabel at
    // QP_GAP_TOLERANCE, which exercises the fallback path.
    assert!(qp_failures > 0);
    // A NaN row reports 0; an infinite thrust request is reported as not reached.
    let mut alloc = Allocator::new(&p, AllocMethod::Qp);
    let a = alloc.allocate(&Vector4::new(f64::NAN, 0.0, 0.0, 0.0));
    assert_eq!(a.unmet, [0, 0, 0, 0]);
    let a = alloc.allocate(&Vector4::new(f64::INFINITY, 0.0, 0.0, 0.0));
    assert_eq!(a.unmet, [1, 0, 0, 0]);
}

#[test]
fn results_independent_of_history_and_clone() {
    // The reused solver keeps no state that changes answers: a command gives the same result
    // first, after many other solves, and from a clone.
    let p = PlantParams::default();
    let r = Reference::new(p.clone());
    let commands = saturating_commands(&r, 50, 5);
    let mut fresh = Allocator::new(&p, AllocMethod::Qp);
    let first: Vec<Allocation> = commands.iter().map(|c| fresh.allocate(c)).collect();
    let mut cloned = fresh.clone();
    let mut used = Allocator::new(&p, AllocMethod::Qp);
    for c in commands.iter().rev() {
        used.allocate(c);
    }
    for (c, a) in commands.iter().zip(&first) {
        assert_eq!(used.allocate(c), *a);
        assert_eq!(cloned.allocate(c), *a);
    }
}

#[test]
fn invalid_parameters_are_rejected() {
    let p = PlantParams {
        w_max: 50.0,
        ..Default::default()
    };
    let e = Allocator::try_new(&p, AllocMethod::Qp).unwrap_err();
    assert_eq!(e.field, "w_max");
}

#[test]
fn feasible_path_does_not_allocate() {
    let p = PlantParams::default();
    let r = Reference::new(p.clone());
    let feasible = Vector4::new(p.m * p.g * 1.1, 0.01, -0.02, 0.001);
    assert!(r.feasible(&r.inverse(&feasible)));
    let saturating = saturating_commands(&r, 20, 3);
    for method in [AllocMethod::Inverse, AllocMethod::Qp] {
        let mut alloc = Allocator::new(&p, method);
        let before = allocations();
        let mut sink = 0.0;
        for _ in 0..100 {
            sink += alloc.allocate(&feasible).omega[0];
        }
        if method == AllocMethod::Inverse {
            for c in &saturating {
                sink += alloc.allocate(c).omega[0];
            }
        }
        assert_eq!(allocations() - before, 0, "{method:?}");
        assert!(sink > 0.0);
    }
    // The QP path: design §4 documents one allocation per solve inside clarabel (its timer
    // map). A fresh allocator's first solve makes two, so count after one. If this ever drops
    // to 0, tighten it here and in step_allocations.rs.
    let mut alloc = Allocator::new(&p, AllocMethod::Qp);
    alloc.allocate(&saturating[0]);
    let before = allocations();
    for c in &saturating {
        assert!(alloc.allocate(c).used_qp);
    }
    let made = allocations() - before;
    eprintln!(
        "QP path: {} heap allocations per solve",
        made as f64 / saturating.len() as f64
    );
    assert_eq!(made, saturating.len() as u64);
}

#[test]
fn allocator_is_send() {
    fn assert_send<T: Send>() {}
    assert_send::<Allocator>();
}

#[test]
fn method_names_in_config() {
    assert_eq!(serde_json::to_string(&AllocMethod::Qp).unwrap(), "\"qp\"");
    assert_eq!(
        serde_json::from_str::<AllocMethod>("\"inverse\"").unwrap(),
        AllocMethod::Inverse
    );
    assert_eq!(AllocMethod::default(), AllocMethod::Qp);
}
