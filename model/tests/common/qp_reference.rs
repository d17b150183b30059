//! The allocation QP of design §4 written out from the design text, not from the allocator's
//! internals: the mixer of the paper's Eq. 1, objective, residuals and a brute-force active-set
//! enumeration, plus the command generators the allocation tests share.
#![allow(dead_code)] // each test binary uses a part

use nalgebra::{DMatrix, DVector, Matrix4, Vector4};
use quadform_model::allocation::Allocation;
use quadform_model::PlantParams;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Row weights W of (thrust, roll, pitch, yaw) on scaled residuals.
pub const W: [f64; 4] = [100.0, 10.0, 10.0, 1.0];
/// Regularisation λ towards the hover point.
pub const LAMBDA: f64 = 1e-6;

/// The QP of one vehicle's parameters, in the scaled variables ũ = u / ω_max².
pub struct Reference {
    pub p: PlantParams,
    pub b: Matrix4<f64>,
    /// B̃: rows of B divided by their norms.
    pub b_scaled: Matrix4<f64>,
    pub row_norm: Vector4<f64>,
    pub lower: f64,
    pub hover: f64,
}

impl Reference {
    pub fn new(p: PlantParams) -> Self {
        let b = eq1_mixer(&p);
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
    pub fn scaled_command(&self, command: &Vector4<f64>) -> Vector4<f64> {
        let w2 = self.p.w_max * self.p.w_max;
        Vector4::from_fn(|i, _| command[i] / (self.row_norm[i] * w2))
    }

    /// The design objective (§4) Σ W_i ((B̃ũ − Ũ)_i)² + λ‖ũ − ũ_hover‖².
    pub fn objective(&self, x: &Vector4<f64>, command: &Vector4<f64>) -> f64 {
        let r = self.b_scaled * x - self.scaled_command(command);
        (0..4).map(|i| W[i] * r[i] * r[i]).sum::<f64>()
            + LAMBDA * x.iter().map(|v| (v - self.hover).powi(2)).sum::<f64>()
    }

    /// Scaled residuals of rows (thrust, roll, pitch, yaw) at ũ.
    pub fn residual(&self, x: &Vector4<f64>, command: &Vector4<f64>) -> Vector4<f64> {
        self.b_scaled * x - self.scaled_command(command)
    }

    /// Brute force: every one of the 3⁴ active sets (each ũ_j at its lower bound, its upper
    /// bound, or free); the free ones solve the equality-constrained stationarity system
    /// M_FF ũ_F = c_F − M_FX ũ_X with nalgebra's LU; feasible candidates only; the least
    /// objective wins. The QP is strictly convex (M ⪰ I), so this is the global minimum.
    pub fn brute_force(&self, command: &Vector4<f64>) -> (Vector4<f64>, f64) {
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
    pub fn scaled_u(&self, a: &Allocation) -> Vector4<f64> {
        let w2 = self.p.w_max * self.p.w_max;
        a.omega.map(|w| w * w / w2)
    }

    /// Unclipped inverse via nalgebra's LU (independent of the allocator's stored inverse).
    pub fn inverse(&self, command: &Vector4<f64>) -> Vector4<f64> {
        self.b.lu().solve(command).expect("B is invertible")
    }

    pub fn feasible(&self, u: &Vector4<f64>) -> bool {
        let (lo, hi) = (self.p.w_min * self.p.w_min, self.p.w_max * self.p.w_max);
        u.iter().all(|&v| v >= lo && v <= hi)
    }

    /// Largest |U_i| achievable per row: thrust 4 k ω_max², roll/pitch l k Δ, yaw 2 b Δ with
    /// Δ = ω_max² − ω_min².
    pub fn row_max(&self) -> Vector4<f64> {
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

/// The mixer B written out from the paper's Eq. 1 with the '+' rotor layout (rotor 1 on +x,
/// 2 on −y, 3 on −x, 4 on +y), acting on u = ω²:
///
/// ```text
/// U1 = k (ω1² + ω2² + ω3² + ω4²)
/// U2 = l k (ω4² − ω2²)
/// U3 = l k (ω3² − ω1²)
/// U4 = b (ω1² − ω2² + ω3² − ω4²)
/// ```
///
/// Deliberately not `PlantParams::mixer()`: the tests check the allocator against the paper,
/// not against the matrix the allocator itself inverts.
pub fn eq1_mixer(p: &PlantParams) -> Matrix4<f64> {
    let (k, l, b) = (p.k, p.l, p.b);
    let mut m = Matrix4::zeros();
    // Row U1: every rotor's thrust.
    for j in 0..4 {
        m[(0, j)] = k;
    }
    // Row U2 (roll): rotor 4 (+y) minus rotor 2 (−y).
    m[(1, 3)] = l * k;
    m[(1, 1)] = -l * k;
    // Row U3 (pitch): rotor 3 (−x) minus rotor 1 (+x).
    m[(2, 2)] = l * k;
    m[(2, 0)] = -l * k;
    // Row U4 (yaw): rotors 1 and 3 minus rotors 2 and 4.
    m[(3, 0)] = b;
    m[(3, 1)] = -b;
    m[(3, 2)] = b;
    m[(3, 3)] = -b;
    m
}

/// U = (U1, U2, U3, U4) of motor speeds ω by Eq. 1, term by term.
pub fn eq1_command(p: &PlantParams, w: &Vector4<f64>) -> Vector4<f64> {
    let [w1, w2, w3, w4] = [w[0] * w[0], w[1] * w[1], w[2] * w[2], w[3] * w[3]];
    Vector4::new(
        p.k * (w1 + w2 + w3 + w4),
        p.l * p.k * (w4 - w2),
        p.l * p.k * (w3 - w1),
        p.b * (w1 - w2 + w3 - w4),
    )
}

pub fn unmet_expected(r: &Vector4<f64>) -> [i8; 4] {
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

pub fn in_bounds(p: &PlantParams, a: &Allocation) -> bool {
    a.omega
        .iter()
        .all(|&w| w.is_finite() && w >= p.w_min && w <= p.w_max)
        && a.achieved.iter().all(|v| v.is_finite())
}

/// Random saturating commands: each row drawn over 1.5× its achievable range, kept only when
/// the unclipped inverse is out of bounds.
pub fn saturating_commands(r: &Reference, n: usize, seed: u64) -> Vec<Vector4<f64>> {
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
