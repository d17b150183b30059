//! The solvers' phases (design §11): the initial population and argmin's particle swarm, then
//! Nelder–Mead from the best points at least `separation` apart, each start with an equal share
//! of the budget left. Each swarm generation is one batch of evaluations, so is each start
//! simplex; the Nelder–Mead steps after it are one point each (each depends on the last). One step is one iteration (or one phase change); the phase, solver
//! states included, is what a checkpoint holds.
//!
//! The initial population is the start point plus uniform random points (ChaCha8, stream 1),
//! with SPSO 2011 velocities toward a random point of the box; the swarm's own generator is
//! ChaCha8 stream 2 of the same seed.

use std::sync::Mutex;

use argmin::core::{
    Error as ArgminError, IterState, PopulationState, Problem, Solver, State, TerminationStatus,
};
use argmin::solver::neldermead::NelderMead;
use argmin::solver::particleswarm::{Particle, ParticleSwarm};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::book::{lock, Book, BudgetExhausted, Cost};
use crate::checkpoint::Row;
use crate::error::TuneError;
use crate::job::SolverSettings;
use crate::observe::Stage;

type Pso = ParticleSwarm<Vec<f64>, f64, ChaCha8Rng>;
type PsoState = PopulationState<Particle<Vec<f64>, f64>, f64>;
type Nm = NelderMead<Vec<f64>, f64>;
type NmState = IterState<Vec<f64>, (), (), (), (), f64>;

/// Where the loop stands; checkpointed with the solver states (postcard, exact floats).
#[derive(Serialize, Deserialize)]
pub(crate) enum Phase {
    Init,
    Swarm {
        solver: Box<Pso>,
        state: Box<PsoState>,
        iter: u64,
        iters: u64,
    },
    Polish {
        /// Which start runs now.
        k: usize,
        starts: Vec<Vec<f64>>,
        /// Evaluation count at which this start stops.
        cap: u64,
        run: Option<Box<(Nm, NmState)>>,
    },
    Done,
}

/// Which phase (and polish start) a step is in: a change is always checkpointed.
pub(crate) fn phase_tag(p: &Phase) -> (u8, usize, bool) {
    match p {
        Phase::Init => (0, 0, false),
        Phase::Swarm { .. } => (1, 0, false),
        Phase::Polish { k, run, .. } => (2, *k, run.is_some()),
        Phase::Done => (3, 0, false),
    }
}

/// Greedy pick of up to `k` best rows at least `sep` apart (max-norm), cost then index order.
fn pick_starts(rows: &[Row], k: usize, sep: f64) -> Vec<Vec<f64>> {
    let mut order: Vec<usize> = (0..rows.len()).collect();
    order.sort_by(|&a, &b| rows[a].cost.total_cmp(&rows[b].cost).then(a.cmp(&b)));
    let mut out: Vec<Vec<f64>> = Vec::new();
    for i in order {
        if out.len() >= k {
            break;
        }
        let u = &rows[i].u;
        let far = out.iter().all(|v| {
            let d = v
                .iter()
                .zip(u)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            d >= sep && d > 0.0
        });
        if far {
            out.push(u.clone());
        }
    }
    out
}

/// The initial simplex: x0 and x0 ± h e_i (inward when x0 + h leaves the box).
fn simplex(x0: &[f64], h: f64) -> Vec<Vec<f64>> {
    let mut s = vec![x0.to_vec()];
    for i in 0..x0.len() {
        let mut v = x0.to_vec();
        v[i] = if x0[i] + h <= 1.0 {
            x0[i] + h
        } else {
            x0[i] - h
        };
        s.push(v);
    }
    s
}

/// A solver's error as the tuner's: an evaluator's failure passed through the solver as it
/// was, anything else as the solver's.
pub(crate) fn argmin_err(e: ArgminError) -> TuneError {
    match e.downcast::<TuneError>() {
        Ok(e) => e,
        Err(e) => TuneError::Runtime(format!("solver: {e}")),
    }
}

/// The two solvers of one search, advanced one iteration at a time.
pub(crate) struct Stepper<'a> {
    /// Dimension of the box.
    pub(crate) dim: usize,
    /// The swarm's first particle (the base configuration).
    pub(crate) start: &'a [f64],
    pub(crate) solver: &'a SolverSettings,
    /// Seed of the swarm's generators.
    pub(crate) seed: u64,
    pub(crate) max_evals: u64,
    pub(crate) book: &'a Mutex<Book>,
    pub(crate) problem: Problem<Cost<'a>>,
    /// Swarm iterations after the initial population.
    pub(crate) swarm_iters: u64,
    /// Evaluations of the swarm, once it has ended (else 0).
    pub(crate) swarm_evaluations: u64,
}

impl Stepper<'_> {
    fn rows_now(&self) -> u64 {
        lock(self.book).rows.len() as u64
    }

    /// Advances by one iteration (or one phase change).
    pub(crate) fn step(&mut self, phase: Phase) -> Result<Phase, TuneError> {
        match phase {
            Phase::Init => self.start_swarm(),
            Phase::Swarm {
                solver,
                state,
                iter,
                iters,
            } if iter < iters => self.swarm(solver, *state, iter, iters),
            Phase::Swarm { .. } => {
                self.swarm_evaluations = self.rows_now();
                let rows = lock(self.book).rows.clone();
                let so = self.solver;
                Ok(Phase::Polish {
                    k: 0,
                    starts: pick_starts(&rows, so.starts, so.separation),
                    cap: 0,
                    run: None,
                })
            }
            Phase::Polish { k, starts, .. } if k >= starts.len() => Ok(Phase::Done),
            Phase::Polish {
                k,
                starts,
                run: None,
                ..
            } => self.start_polish(k, starts),
            Phase::Polish {
                k,
                starts,
                cap,
                run: Some(run),
            } => self.polish(k, starts, cap, *run),
            Phase::Done => Ok(Phase::Done),
        }
    }

    /// The initial population (start point, uniform points, SPSO velocities) and the swarm.
    fn start_swarm(&mut self) -> Result<Phase, TuneError> {
        let (n, np, so) = (self.dim, self.solver.particles, self.solver);
        lock(self.book).stage = Stage::Swarm;
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(1);
        let mut positions = vec![self.start.to_vec()];
        for _ in 1..np {
            positions.push((0..n).map(|_| rng.random::<f64>()).collect());
        }
        let velocities: Vec<Vec<f64>> = positions
            .iter()
            .map(|x| x.iter().map(|&xi| rng.random::<f64>() - xi).collect())
            .collect();
        let costs = self.problem.bulk_cost(&positions).map_err(argmin_err)?;
        let particles = positions
            .into_iter()
            .zip(velocities)
            .zip(costs)
            .map(|((p, v), c)| Particle::new(p, c, v))
            .collect();
        let mut gen = ChaCha8Rng::seed_from_u64(self.seed);
        gen.set_stream(2);
        let mut solver: Pso = ParticleSwarm::new((vec![0.0; n], vec![1.0; n]), np)
            .with_rng_generator(gen)
            .with_inertia_factor(so.inertia)
            .and_then(|s| s.with_cognitive_factor(so.cognitive))
            .and_then(|s| s.with_social_factor(so.social))
            .map_err(argmin_err)?;
        let state = PsoState::new().population(particles);
        let (mut state, _) = solver.init(&mut self.problem, state).map_err(argmin_err)?;
        state.update();
        Ok(Phase::Swarm {
            solver: Box::new(solver),
            state: Box::new(state),
            iter: 0,
            iters: self.swarm_iters,
        })
    }

    fn swarm(
        &mut self,
        mut solver: Box<Pso>,
        state: PsoState,
        iter: u64,
        iters: u64,
    ) -> Result<Phase, TuneError> {
        lock(self.book).stage = Stage::Swarm;
        let (mut next, _) = solver
            .next_iter(&mut self.problem, state)
            .map_err(argmin_err)?;
        next.update();
        next.increment_iter();
        Ok(Phase::Swarm {
            solver,
            state: Box::new(next),
            iter: iter + 1,
            iters,
        })
    }

    /// Start `k` gets an equal share of what is left, if that holds a simplex and one step.
    fn start_polish(&mut self, k: usize, starts: Vec<Vec<f64>>) -> Result<Phase, TuneError> {
        let done = self.rows_now();
        let left = self.max_evals.saturating_sub(done);
        let cap = done + left / (starts.len() - k) as u64;
        if cap - done < self.dim as u64 + 2 {
            return Ok(next_start(k, starts));
        }
        self.polish_stage(cap);
        let so = self.solver;
        // The start simplex is known before argmin asks for its vertices one by one: one batch.
        let vertices = simplex(&starts[k], so.nm_step);
        if let Some(cost) = self.problem.problem.as_ref() {
            cost.evaluate_ahead(&vertices)?;
        }
        let mut nm: Nm = NelderMead::new(vertices)
            .with_sd_tolerance(so.nm_tolerance)
            .map_err(argmin_err)?;
        let (mut st, _) = nm
            .init(&mut self.problem, NmState::new())
            .map_err(argmin_err)?;
        st.update();
        Ok(Phase::Polish {
            k,
            starts,
            cap,
            run: Some(Box::new((nm, st))),
        })
    }

    fn polish(
        &mut self,
        k: usize,
        starts: Vec<Vec<f64>>,
        cap: u64,
        (mut nm, st): (Nm, NmState),
    ) -> Result<Phase, TuneError> {
        self.polish_stage(cap);
        let converged = matches!(
            Solver::<Cost, NmState>::terminate(&mut nm, &st),
            TerminationStatus::Terminated(_)
        );
        if converged || self.rows_now() >= cap {
            return Ok(next_start(k, starts));
        }
        match nm.next_iter(&mut self.problem, st) {
            Ok((mut st, _)) => {
                st.update();
                st.increment_iter();
                Ok(Phase::Polish {
                    k,
                    starts,
                    cap,
                    run: Some(Box::new((nm, st))),
                })
            }
            Err(e) if e.downcast_ref::<BudgetExhausted>().is_some() => Ok(next_start(k, starts)),
            Err(e) => Err(argmin_err(e)),
        }
    }

    fn polish_stage(&self, cap: u64) {
        let mut b = lock(self.book);
        b.stage = Stage::Polish;
        b.cap = cap;
    }
}

fn next_start(k: usize, starts: Vec<Vec<f64>>) -> Phase {
    Phase::Polish {
        k: k + 1,
        starts,
        cap: 0,
        run: None,
    }
}
