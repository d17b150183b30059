//! Motor-speed allocation U → ω (design §4).
//!
//! The controller asks for `U = (U1, U2, U3, U4)`: total thrust (N) and roll, pitch, yaw torques
//! (N·m). The mixer `B = params.mixer()` maps squared motor speeds `u = ω²` to `U`. Two methods:
//!
//! - [`AllocMethod::Inverse`]: `u = B⁻¹ U` clipped to `[ω_min², ω_max²]`, `ω = √u`.
//! - [`AllocMethod::Qp`] (default): the same answer whenever the unclipped inverse lies within
//!   the bounds (inclusive), without touching the solver. Otherwise a weighted least-squares QP
//!   in scaled variables `ũ = u / ω_max²`, solved by one reused clarabel instance:
//!
//!   minimise `Σ_i W_i ((B̃ ũ − Ũ)_i)² + λ ‖ũ − ũ_hover‖²` subject to `ω_min²/ω_max² ≤ ũ ≤ 1`,
//!
//!   with `B̃_i = B_i / ‖B_i‖₂`, `Ũ_i = U_i / (‖B_i‖₂ ω_max²)`, `ũ_hover = m g / (4 k ω_max²)`,
//!   `W = [100, 10, 10, 1]` ([`ROW_WEIGHTS`]) and `λ = 1e-6` ([`HOVER_REGULARISATION`]).
//!   In clarabel's form `½ ũᵀ P ũ + qᵀ ũ` this is `P = 2 (B̃ᵀ W B̃ + λ I)` (fixed) and
//!   `q = −2 (B̃ᵀ W Ũ + λ ũ_hover)`, the only data that changes between solves. `Solved` and
//!   `AlmostSolved` are accepted; any other status falls back to the clipped inverse and is
//!   counted.
//!
//! Because the four scaled rows of the '+' mixer are orthonormal, the weights act directly on
//! the row residuals: the QP trades a unit of scaled yaw residual against 1/100 of a unit of
//! thrust residual, so yaw gives way first — but a weighted least-squares is not a strict
//! priority: when yaw is saturated the other rows usually keep a small residual of order
//! `(W_4 / W_i)` times the yaw residual.
//!
//! Both methods report, per row, whether the request was met ([`Allocation::unmet`]) for the
//! controllers' anti-windup (design §15).
//!
//! Non-finite input: a command with a NaN or infinite component, or one so large (|U| ≳ 1e300)
//! that `B⁻¹ U` overflows into a NaN, cannot be allocated meaningfully. The allocator then
//! returns every motor at hover speed (clamped into the bounds), marks the result as a
//! fallback and counts it in [`Allocator::fallbacks`]. This is deterministic for both methods.
//!
//! Heap use: the feasible path and the inverse method allocate nothing. A QP solve makes one
//! small heap allocation (~400 B), inside clarabel's `solve`, for its internal timer map; the
//! problem data, the KKT factorisation workspace and the `q` buffer are built once in
//! [`Allocator::new`]. (Both are checked by a counting allocator in `tests/allocation.rs`.)

use std::fmt;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{Matrix4, Vector4};
use serde::{Deserialize, Serialize};

use crate::error::ConfigError;
use crate::params::PlantParams;

/// QP row weights `W` for (thrust, roll, pitch, yaw) on scaled residuals (design §4).
pub const ROW_WEIGHTS: [f64; 4] = [100.0, 10.0, 10.0, 1.0];

/// QP regularisation `λ` towards the hover point, on scaled variables (design §4).
pub const HOVER_REGULARISATION: f64 = 1e-6;

/// clarabel's absolute and relative duality-gap tolerances (its default is 1e-8).
///
/// The solver sees the objective minus the constant `Σ W_i Ũ_i² + λ‖ũ_hover‖²`, which for a
/// saturating command is large (up to ~10²) while the optimum itself can be ~10⁻⁵, so the
/// default relative gap leaves errors up to ~7e-5 in ũ — far above [`UNMET_TOLERANCE`], which
/// would make the unmet report unreliable. At 1e-13 the worst of 1200 random saturating
/// commands is 3e-9 in ũ and 2e-7 relative in the objective, for about two more iterations.
pub const QP_GAP_TOLERANCE: f64 = 1e-13;

/// A row is unmet when its scaled residual `|(B u − U)_i| / (‖B_i‖₂ ω_max²)` exceeds this
/// (design §15).
pub const UNMET_TOLERANCE: f64 = 1e-6;

/// How commands become motor speeds (`alloc.method`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AllocMethod {
    /// Clipped inverse: `u = clamp(B⁻¹ U, ω_min², ω_max²)`.
    Inverse,
    /// Clipped-inverse answer when feasible, else the weighted least-squares QP.
    #[default]
    Qp,
}

/// Allocation settings (`[alloc]`, design §4).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AllocConfig {
    /// `qp` (default) or `inverse`.
    pub method: AllocMethod,
}

/// Result of one allocation.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Allocation {
    /// Motor speeds ω1..ω4, rad/s, always finite and within `[w_min, w_max]`.
    pub omega: Vector4<f64>,
    /// `B ω²` = (U1 N, U2, U3, U4 N·m) actually produced by `omega`.
    pub achieved: Vector4<f64>,
    /// Per row (thrust, roll, pitch, yaw): +1 achieved below the request, −1 above, 0 met
    /// (scaled residual `(B u − U)_i / (‖B_i‖₂ ω_max²)` within [`UNMET_TOLERANCE`]). A NaN
    /// request row reports 0.
    pub unmet: [i8; 4],
    /// The inverse was out of bounds and the QP path was taken (method `qp` only).
    pub used_qp: bool,
    /// The method's own answer was not used: the QP failed (clipped inverse used instead), or
    /// the command was not finite (hover speeds used instead). Counted in
    /// [`Allocator::fallbacks`].
    pub fallback: bool,
}

/// Motor allocation for one vehicle. Owns one clarabel solver (method `qp`), built once and
/// reused: only the linear cost term changes between solves.
pub struct Allocator {
    params: PlantParams,
    method: AllocMethod,
    /// The mixer B (rows: thrust, roll, pitch, yaw), acting on u = ω².
    mixer: Matrix4<f64>,
    /// B⁻¹, computed once by nalgebra.
    mixer_inv: Matrix4<f64>,
    /// 1 / (‖B_i‖₂ ω_max²): turns row residuals into scaled residuals.
    residual_scale: Vector4<f64>,
    /// Linear-cost map: `B̃ᵀ W Ũ = cost_map · U`.
    cost_map: Matrix4<f64>,
    /// λ ũ_hover, the regularisation's contribution to the linear cost (same for every motor).
    hover_pull: f64,
    /// Bounds on u = ω², rad²/s².
    u_min: f64,
    u_max: f64,
    /// Bounds on ω, rad/s.
    w_min: f64,
    w_max: f64,
    /// Hover speeds clamped into the bounds: the answer to a non-finite command.
    hover: Vector4<f64>,
    /// Reused buffer for clarabel's `q`.
    q: Vec<f64>,
    solver: Option<DefaultSolver<f64>>,
    fallbacks: u64,
}

impl Allocator {
    /// Builds the allocator for a vehicle.
    ///
    /// # Panics
    /// If `params` fail [`PlantParams::validate`]; use [`Allocator::try_new`] for user input.
    pub fn new(params: &PlantParams, method: AllocMethod) -> Self {
        match Self::try_new(params, method) {
            Ok(a) => a,
            Err(e) => panic!("Allocator::new: invalid plant parameters: {e}"),
        }
    }

    /// Builds the allocator, checking `params` first (the error names the field relative to
    /// `plant`).
    pub fn try_new(params: &PlantParams, method: AllocMethod) -> Result<Self, ConfigError> {
        params.validate()?;
        let mixer = params.mixer();
        let mixer_inv = mixer.try_inverse().ok_or_else(|| {
            ConfigError::new(
                "l",
                params.l,
                "the mixer B must be invertible (k, l, b > 0)",
            )
        })?;
        let (w_min, w_max) = (params.w_min, params.w_max);
        let w_max_sq = w_max * w_max;
        let row_norm = Vector4::from_fn(|i, _| mixer.row(i).norm());
        let residual_scale = row_norm.map(|n| 1.0 / (n * w_max_sq));

        // Scaled mixer B̃ (rows of unit norm) and the QP data that depend on it.
        let mut mixer_scaled = mixer;
        for i in 0..4 {
            let n = row_norm[i];
            mixer_scaled.row_mut(i).iter_mut().for_each(|v| *v /= n);
        }
        let weights = Matrix4::from_diagonal(&Vector4::from(ROW_WEIGHTS));
        // P = 2 (B̃ᵀ W B̃ + λ I), so that ½ ũᵀ P ũ + qᵀ ũ is the design objective (§4) minus a constant.
        let hessian = (mixer_scaled.transpose() * weights * mixer_scaled
            + Matrix4::identity() * HOVER_REGULARISATION)
            * 2.0;
        let cost_map = mixer_scaled.transpose() * weights * Matrix4::from_diagonal(&residual_scale);
        let hover_scaled = params.m * params.g / (4.0 * params.k * w_max_sq);
        let hover_pull = HOVER_REGULARISATION * hover_scaled;

        let hover = Vector4::repeat(params.hover_speed().clamp(w_min, w_max));
        let mut allocator = Self {
            params: params.clone(),
            method,
            mixer,
            mixer_inv,
            residual_scale,
            cost_map,
            hover_pull,
            u_min: w_min * w_min,
            u_max: w_max_sq,
            w_min,
            w_max,
            hover,
            q: vec![0.0; 4],
            solver: None,
            fallbacks: 0,
        };
        if method == AllocMethod::Qp {
            let hover_command = Vector4::new(params.m * params.g, 0.0, 0.0, 0.0);
            allocator.fill_q(&hover_command);
            let lower = (w_min * w_min) / w_max_sq;
            allocator.solver = Some(build_solver(&hessian, &allocator.q, lower)?);
        }
        Ok(allocator)
    }

    /// The method this allocator was built with.
    pub fn method(&self) -> AllocMethod {
        self.method
    }

    /// Allocates one command `U = (U1 N, U2, U3, U4 N·m)` to motor speeds.
    pub fn allocate(&mut self, command: &Vector4<f64>) -> Allocation {
        if !command.iter().all(|v| v.is_finite()) {
            return self.hover_fallback(command);
        }
        let u = self.mixer_inv * command;
        if u.iter().any(|v| v.is_nan()) {
            return self.hover_fallback(command);
        }
        let within = u.iter().all(|&v| v >= self.u_min && v <= self.u_max);
        match self.method {
            AllocMethod::Inverse => self.finish(command, self.clip(&u), false, false),
            AllocMethod::Qp if within => self.finish(command, u, false, false),
            AllocMethod::Qp => match self.solve_qp(command) {
                Some(u_qp) => self.finish(command, u_qp, true, false),
                None => {
                    self.fallbacks += 1;
                    self.finish(command, self.clip(&u), true, true)
                }
            },
        }
    }

    /// Fallbacks so far: failed QP solves plus non-finite commands.
    pub fn fallbacks(&self) -> u64 {
        self.fallbacks
    }

    /// Sets the fallback counter to zero.
    pub fn reset_counters(&mut self) {
        self.fallbacks = 0;
    }

    fn clip(&self, u: &Vector4<f64>) -> Vector4<f64> {
        u.map(|v| v.clamp(self.u_min, self.u_max))
    }

    fn hover_fallback(&mut self, command: &Vector4<f64>) -> Allocation {
        self.fallbacks += 1;
        let u = self.hover.component_mul(&self.hover);
        self.finish(command, u, false, true)
    }

    /// Speeds, achieved command and unmet flags from squared speeds `u` within the bounds.
    fn finish(
        &self,
        command: &Vector4<f64>,
        u: Vector4<f64>,
        used_qp: bool,
        fallback: bool,
    ) -> Allocation {
        let omega = u.map(|v| v.sqrt().clamp(self.w_min, self.w_max));
        let achieved = self.mixer * omega.component_mul(&omega);
        let mut unmet = [0i8; 4];
        for (i, flag) in unmet.iter_mut().enumerate() {
            let r = (achieved[i] - command[i]) * self.residual_scale[i];
            *flag = if r < -UNMET_TOLERANCE {
                1
            } else if r > UNMET_TOLERANCE {
                -1
            } else {
                0
            };
        }
        Allocation {
            omega,
            achieved,
            unmet,
            used_qp,
            fallback,
        }
    }

    /// `q = −2 (B̃ᵀ W Ũ + λ ũ_hover)` into the reused buffer.
    fn fill_q(&mut self, command: &Vector4<f64>) {
        let c = self.cost_map * command;
        for (q, c) in self.q.iter_mut().zip(c.iter()) {
            *q = -2.0 * (c + self.hover_pull);
        }
    }

    /// Solves the QP for `command`; `None` when the solver does not report (almost) solved.
    fn solve_qp(&mut self, command: &Vector4<f64>) -> Option<Vector4<f64>> {
        self.fill_q(command);
        if !self.q.iter().all(|v| v.is_finite()) {
            return None;
        }
        let solver = self.solver.as_mut()?;
        solver.update_q(&self.q).ok()?;
        solver.solve();
        match solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {}
            _ => return None,
        }
        let x = &solver.solution.x;
        if x.len() != 4 || !x.iter().all(|v| v.is_finite()) {
            return None;
        }
        // Interior-point answers may sit a hair outside the box: clamp before the square root.
        let lower = self.u_min / self.u_max;
        Some(Vector4::from_fn(|j, _| {
            (x[j].clamp(lower, 1.0) * self.u_max).clamp(self.u_min, self.u_max)
        }))
    }
}

/// Builds the clarabel solver for the box-constrained QP with cost matrix `hessian` = P (4×4, dense
/// upper triangle kept with explicit zeros so the sparsity pattern never changes) and the box
/// `lower ≤ ũ ≤ 1`, written as `[I; −I] ũ + s = [1; −lower]`, `s ≥ 0`.
fn build_solver(
    hessian: &Matrix4<f64>,
    q: &[f64],
    lower: f64,
) -> Result<DefaultSolver<f64>, ConfigError> {
    let mut colptr = vec![0usize];
    let mut rowval = Vec::with_capacity(10);
    let mut nzval = Vec::with_capacity(10);
    for j in 0..4 {
        for i in 0..=j {
            rowval.push(i);
            nzval.push(hessian[(i, j)]);
        }
        colptr.push(rowval.len());
    }
    let p = CscMatrix::new(4, 4, colptr, rowval, nzval);
    let a = CscMatrix::new(
        8,
        4,
        vec![0, 2, 4, 6, 8],
        vec![0, 4, 1, 5, 2, 6, 3, 7],
        vec![1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0],
    );
    let b = [1.0, 1.0, 1.0, 1.0, -lower, -lower, -lower, -lower];
    let cones = [SupportedConeT::NonnegativeConeT(8)];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .input_sparse_dropzeros(false)
        .tol_gap_abs(QP_GAP_TOLERANCE)
        .tol_gap_rel(QP_GAP_TOLERANCE)
        .build()
        .map_err(|e| ConfigError::new("alloc.method", "qp", format!("solver settings: {e}")))?;
    let solver = DefaultSolver::new(&p, q, &a, &b, &cones, settings)
        .map_err(|e| ConfigError::new("alloc.method", "qp", format!("solver setup: {e}")))?;
    if !solver.is_data_update_allowed() {
        return Err(ConfigError::new(
            "alloc.method",
            "qp",
            "solver does not allow data updates",
        ));
    }
    Ok(solver)
}

impl Clone for Allocator {
    /// A fresh allocator with the same parameters, method and counter (the solver is rebuilt;
    /// it keeps no state between solves that affects answers).
    fn clone(&self) -> Self {
        let mut copy = Self::new(&self.params, self.method);
        copy.fallbacks = self.fallbacks;
        copy
    }
}

impl fmt::Debug for Allocator {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Allocator")
            .field("method", &self.method)
            .field("w_min", &self.w_min)
            .field("w_max", &self.w_max)
            .field("fallbacks", &self.fallbacks)
            .finish_non_exhaustive()
    }
}
