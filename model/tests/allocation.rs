//! Motor allocation (SPEC §4) against independent references: closed forms, nalgebra's LU of the
//! mixer, and a brute-force active-set enumeration of the QP.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use nalgebra::{DMatrix, DVector, Matrix4, Vector4};
use quadform_model::allocation::{AllocMethod, Allocation, Allocator};
use quadform_model::PlantParams;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

// ---------------------------------------------------------------------------------------------
// Heap-allocation counter (per thread, so parallel tests do not disturb each other).

struct CountingAlloc;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

fn allocations() -> u64 {
    ALLOCATIONS.with(|c| c.get())
}

// ---------------------------------------------------------------------------------------------
// The QP of SPEC §4, written out here from the SPEC text (not from the allocator's internals).

const W: [f64; 4] = [100.0, 10.0, 10.0, 1.0];
const LAMBDA: f64 = 1e-6;

struct Reference {
    p: PlantParams,
    b: Matrix4<f64>,
    /// B̃: rows of B divided by their norms.
    b_scaled: Matrix4<f64>,
    row_norm: Vector4<f64>,
    lower: f64,
    hover: f64,
}

impl Reference {
    fn new(p: PlantParams) -> Self {
        let b = p.mixer();
        let row_norm = Vector4::from_fn(|i, _| b.row(i).norm());
        let b_scaled = Matrix4::from_fn(|i, j| b[(i, j)] / row_norm[i]);
        let w2 = p.w_max * p.w_max;
        let lower = p.w_min * p.w_min / w2;
        let hover = p.m * p.g / (4.0 * p.k * w2);
        Self {
            p,
            b,
            b_scaled,
            row_norm,
            lower,
            hover,
        }
    }

    /// Ũ.
    fn scaled_command(&self, command: &Vector4<f64>) -> Vector4<f64> {
        let w2 = self.p.w_max * self.p.w_max;
        Vector4::from_fn(|i, _| command[i] / (self.row_norm[i] * w2))
    }

    /// The SPEC objective Σ W_i ((B̃ũ − Ũ)_i)² + λ‖ũ − ũ_hover‖².
    fn objective(&self, x: &Vector4<f64>, command: &Vector4<f64>) -> f64 {
        let r = self.b_scaled * x - self.scaled_command(command);
        (0..4).map(|i| W[i] * r[i] * r[i]).sum::<f64>()
            + LAMBDA * x.iter().map(|v| (v - self.hover).powi(2)).sum::<f64>()
    }

    /// Scaled residuals of rows (thrust, roll, pitch, yaw) at ũ.
    fn residual(&self, x: &Vector4<f64>, command: &Vector4<f64>) -> Vector4<f64> {
        self.b_scaled * x - self.scaled_command(command)
    }

    /// Brute force: every one of the 3⁴ active sets (each ũ_j at its lower bound, its upper
    /// bound, or free); the free ones solve the equality-constrained stationarity system
    /// M_FF ũ_F = c_F − M_FX ũ_X with nalgebra's LU; feasible candidates only; the least
    /// objective wins. The QP is strictly convex (M ⪰ I), so this is the global minimum.
    fn brute_force(&self, command: &Vector4<f64>) -> (Vector4<f64>, f64) {
        let wm = Matrix4::from_diagonal(&Vector4::from(W));
        let m = self.b_scaled.transpose() * wm * self.b_scaled + Matrix4::identity() * LAMBDA;
        let c = self.b_scaled.transpose() * wm * self.scaled_command(command)
            + Vector4::repeat(LAMBDA * self.hover);
        let mut best: Option<(Vector4<f64>, f64)> = None;
        for code in 0..81u32 {
            // state per motor: 0 lower, 1 upper, 2 free
            let state: [u32; 4] = [code % 3, (code / 3) % 3, (code / 9) % 3, (code / 27) % 3];
            let free: Vec<usize> = (0..4).filter(|&j| state[j] == 2).collect();
            let mut x = Vector4::zeros();
            for j in 0..4 {
                x[j] = match state[j] {
                    0 => self.lower,
                    1 => 1.0,
                    _ => 0.0,
                };
            }
            if !free.is_empty() {
                let n = free.len();
                let mut mff = DMatrix::zeros(n, n);
                let mut rhs = DVector::zeros(n);
                for (a, &i) in free.iter().enumerate() {
                    rhs[a] = c[i];
                    for j in 0..4 {
                        if state[j] != 2 {
                            rhs[a] -= m[(i, j)] * x[j];
                        }
                    }
                    for (bcol, &j) in free.iter().enumerate() {
                        mff[(a, bcol)] = m[(i, j)];
                    }
                }
                let Some(sol) = mff.lu().solve(&rhs) else {
                    continue;
                };
                for (a, &i) in free.iter().enumerate() {
                    x[i] = sol[a];
                }
            }
            if x.iter().any(|&v| v < self.lower - 1e-12 || v > 1.0 + 1e-12) {
                continue;
            }
            let f = self.objective(&x, command);
            if best.is_none_or(|(_, fb)| f < fb) {
                best = Some((x, f));
            }
        }
        best.expect("the box is non-empty, so some active set is feasible")
    }

    /// ũ of an allocation.
    fn scaled_u(&self, a: &Allocation) -> Vector4<f64> {
        let w2 = self.p.w_max * self.p.w_max;
        a.omega.map(|w| w * w / w2)
    }

    /// Unclipped inverse via nalgebra's LU (independent of the allocator's stored inverse).
    fn inverse(&self, command: &Vector4<f64>) -> Vector4<f64> {
        self.b.lu().solve(command).expect("B is invertible")
    }

    fn feasible(&self, u: &Vector4<f64>) -> bool {
        let (lo, hi) = (self.p.w_min * self.p.w_min, self.p.w_max * self.p.w_max);
        u.iter().all(|&v| v >= lo && v <= hi)
    }

    /// Largest |U_i| achievable per row: thrust 4 k ω_max², roll/pitch l k Δ, yaw 2 b Δ with
    /// Δ = ω_max² − ω_min².
    fn row_max(&self) -> Vector4<f64> {
        let p = &self.p;
        let d = p.w_max * p.w_max - p.w_min * p.w_min;
        Vector4::new(
            4.0 * p.k * p.w_max * p.w_max,
            p.l * p.k * d,
            p.l * p.k * d,
            2.0 * p.b * d,
        )
    }
}

fn unmet_expected(r: &Vector4<f64>) -> [i8; 4] {
    let mut out = [0i8; 4];
    for i in 0..4 {
        out[i] = if r[i] < -1e-6 {
            1
        } else if r[i] > 1e-6 {
            -1
        } else {
            0
        };
    }
    out
}

fn in_bounds(p: &PlantParams, a: &Allocation) -> bool {
    a.omega
        .iter()
        .all(|&w| w.is_finite() && w >= p.w_min && w <= p.w_max)
        && a.achieved.iter().all(|v| v.is_finite())
}

/// Random saturating commands: each row drawn over 1.5× its achievable range, kept only when
/// the unclipped inverse is out of bounds.
fn saturating_commands(r: &Reference, n: usize, seed: u64) -> Vec<Vector4<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let max = r.row_max();
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let u = Vector4::new(
            rng.random_range(-0.2..1.5) * max[0],
            rng.random_range(-1.5..1.5) * max[1],
            rng.random_range(-1.5..1.5) * max[2],
            rng.random_range(-1.5..1.5) * max[3],
        );
        if !r.feasible(&r.inverse(&u)) {
            out.push(u);
        }
    }
    out
}

// ---------------------------------------------------------------------------------------------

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
fn qp_objective_matches_brute_force_on_saturating_commands() {
    let p = PlantParams::default();
    let r = Reference::new(p.clone());
    let mut qp = Allocator::new(&p, AllocMethod::Qp);
    let mut worst: f64 = 0.0;
    let mut worst_x: f64 = 0.0;
    for command in saturating_commands(&r, 1200, 2024) {
        let a = qp.allocate(&command);
        assert!(a.used_qp && !a.fallback, "{command:?}");
        assert!(in_bounds(&p, &a));
        let x = r.scaled_u(&a);
        let f = r.objective(&x, &command);
        let (x_ref, f_ref) = r.brute_force(&command);
        let rel = (f - f_ref) / f_ref;
        assert!(
            rel.abs() <= 1e-6,
            "objective {f} vs brute force {f_ref} (rel {rel:e}) for {command:?}"
        );
        worst = worst.max(rel.abs());
        worst_x = worst_x.max((x - x_ref).amax());
        // The flags agree with the residual of the answer.
        assert_eq!(a.unmet, unmet_expected(&r.residual(&x, &command)));
    }
    assert_eq!(qp.fallbacks(), 0);
    eprintln!("worst relative objective error {worst:e}, worst |ũ − ũ_ref| {worst_x:e}");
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
        let a = qp.allocate(&command);
        assert!(in_bounds(&p, &a));
        let f = r.objective(&r.scaled_u(&a), &command);
        let (_, f_ref) = r.brute_force(&command);
        assert!(((f - f_ref) / f_ref).abs() <= 1e-6, "{f} vs {f_ref}");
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
    // The QP path: report what clarabel allocates per solve (not asserted; informational).
    let mut alloc = Allocator::new(&p, AllocMethod::Qp);
    alloc.allocate(&saturating[0]);
    let before = allocations();
    for c in &saturating {
        alloc.allocate(c);
    }
    eprintln!(
        "QP path: {} heap allocations per solve",
        (allocations() - before) as f64 / saturating.len() as f64
    );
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
