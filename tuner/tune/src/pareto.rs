//! Multi-objective search (design §11): NSGA-II (Deb, Pratap, Agarwal and Meyarivan 2002) as
//! an argmin [`Solver`] on a box, and what a Pareto front needs around it: dominance, the
//! non-dominated subset, and the exact hypervolume of a front of two or three objectives.
//!
//! Why NSGA-II and not an ε-constraint sweep over the single-objective search: one population
//! covers the whole front in one run, its generations are batches evaluated in parallel (by
//! the rayon pool or an external evaluator, bit-identical either way and on any thread count,
//! results in population order), and it needs no
//! prior range of the second objective to place the ε bounds.
//!
//! Every objective is minimised. Constraints enter through each point's violation (Deb's
//! constrained domination): a feasible point dominates an infeasible one, of two infeasible
//! points the smaller violation dominates, feasible points compare by Pareto dominance.
//! Variation: binary tournament on (rank, crowding distance),
//! simulated binary crossover (SBX, distribution index `eta_crossover`) and polynomial
//! mutation (`eta_mutation`, per variable with probability 1/n), both bounded to the box.
//! Survival: the merged parents and offspring sorted into fronts, filled front by front, the
//! last one by decreasing crowding distance. Ties resolve by index, and the generator is a
//! seeded ChaCha8, so a run is reproducible bit for bit.

use argmin::core::{CostFunction, Error, PopulationState, Problem, Solver, SyncAlias, KV};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// What a point scores: its objective values and its constraint violation (0 = feasible).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Objectives {
    pub f: Vec<f64>,
    pub violation: f64,
}

impl Objectives {
    /// Unconstrained objective values.
    pub fn free(f: Vec<f64>) -> Objectives {
        Objectives { f, violation: 0.0 }
    }
}

/// One member of the population: its point, its scores, its front (0 = the non-dominated one)
/// and its crowding distance within that front.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Individual {
    pub x: Vec<f64>,
    pub f: Vec<f64>,
    pub violation: f64,
    pub rank: usize,
    pub crowding: f64,
}

/// NSGA-II on the box [lower, upper].
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Nsga2 {
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    /// Population size (even, ≥ 4).
    pub population: usize,
    /// Probability that a pair is crossed (default 0.9).
    pub crossover_probability: f64,
    /// SBX distribution index (default 15).
    pub eta_crossover: f64,
    /// Polynomial-mutation distribution index (default 20).
    pub eta_mutation: f64,
    rng: ChaCha8Rng,
    /// The members the last `init` or `next_iter` evaluated, in evaluation order.
    #[serde(skip)]
    pub evaluated: Vec<Individual>,
}

impl Nsga2 {
    /// A solver on `[lower, upper]` with `population` members, seeded by `seed`.
    pub fn new(lower: Vec<f64>, upper: Vec<f64>, population: usize, seed: u64) -> Nsga2 {
        Nsga2 {
            lower,
            upper,
            population: population.max(4).next_multiple_of(2),
            crossover_probability: 0.9,
            eta_crossover: 15.0,
            eta_mutation: 20.0,
            rng: ChaCha8Rng::seed_from_u64(seed),
            evaluated: Vec::new(),
        }
    }

    fn dim(&self) -> usize {
        self.lower.len()
    }

    /// The better of two random members: lower rank, then larger crowding, then index.
    fn tournament<'a>(&mut self, pop: &'a [Individual]) -> &'a Individual {
        let (i, j) = (
            self.rng.random_range(0..pop.len()),
            self.rng.random_range(0..pop.len()),
        );
        let (a, b) = (&pop[i], &pop[j]);
        let a_better = a.rank < b.rank
            || (a.rank == b.rank
                && (a.crowding > b.crowding || (a.crowding == b.crowding && i <= j)));
        if a_better {
            a
        } else {
            b
        }
    }

    /// SBX on one pair, variable by variable (each with probability ½), bounded.
    fn crossover(&mut self, p1: &[f64], p2: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let (mut c1, mut c2) = (p1.to_vec(), p2.to_vec());
        if self.rng.random::<f64>() > self.crossover_probability {
            return (c1, c2);
        }
        for k in 0..self.dim() {
            let (lo, hi) = (self.lower[k], self.upper[k]);
            let (a, b) = (p1[k].min(p2[k]), p1[k].max(p2[k]));
            if self.rng.random::<f64>() > 0.5 || b - a < 1e-14 {
                continue;
            }
            let u: f64 = self.rng.random();
            let eta = self.eta_crossover;
            let child = |beta: f64| {
                let alpha = 2.0 - beta.powf(-(eta + 1.0));
                if u <= 1.0 / alpha {
                    (u * alpha).powf(1.0 / (eta + 1.0))
                } else {
                    (1.0 / (2.0 - u * alpha)).powf(1.0 / (eta + 1.0))
                }
            };
            let bl = child(1.0 + 2.0 * (a - lo) / (b - a));
            let bu = child(1.0 + 2.0 * (hi - b) / (b - a));
            let y1 = (0.5 * ((a + b) - bl * (b - a))).clamp(lo, hi);
            let y2 = (0.5 * ((a + b) + bu * (b - a))).clamp(lo, hi);
            if self.rng.random::<f64>() < 0.5 {
                c1[k] = y2;
                c2[k] = y1;
            } else {
                c1[k] = y1;
                c2[k] = y2;
            }
        }
        (c1, c2)
    }

    /// Polynomial mutation, each variable with probability 1/n, bounded.
    fn mutate(&mut self, x: &mut [f64]) {
        let n = self.dim();
        for (k, xk) in x.iter_mut().enumerate() {
            if self.rng.random::<f64>() >= 1.0 / n as f64 {
                continue;
            }
            let (lo, hi) = (self.lower[k], self.upper[k]);
            let span = hi - lo;
            if span <= 0.0 {
                continue;
            }
            let (d1, d2) = ((*xk - lo) / span, (hi - *xk) / span);
            let u: f64 = self.rng.random();
            let m = 1.0 / (self.eta_mutation + 1.0);
            let dq = if u < 0.5 {
                let v = 2.0 * u + (1.0 - 2.0 * u) * (1.0 - d1).powf(self.eta_mutation + 1.0);
                v.powf(m) - 1.0
            } else {
                let v =
                    2.0 * (1.0 - u) + 2.0 * (u - 0.5) * (1.0 - d2).powf(self.eta_mutation + 1.0);
                1.0 - v.powf(m)
            };
            *xk = (*xk + dq * span).clamp(lo, hi);
        }
    }
}

/// Whether `a` dominates `b` (no worse in every objective, better in one; NaN is worst).
pub fn dominates(a: &[f64], b: &[f64]) -> bool {
    let key = |v: f64| if v.is_nan() { f64::INFINITY } else { v };
    let mut better = false;
    for (&x, &y) in a.iter().zip(b) {
        let (x, y) = (key(x), key(y));
        if x > y {
            return false;
        }
        better |= x < y;
    }
    better
}

/// Deb's constrained domination of `b` by `a`.
pub fn c_dominates(a: &Objectives, b: &Objectives) -> bool {
    match (a.violation > 0.0, b.violation > 0.0) {
        (false, true) => true,
        (true, false) => false,
        (true, true) => a.violation < b.violation,
        (false, false) => dominates(&a.f, &b.f),
    }
}

/// The fronts of unconstrained `points` (indices, front 0 first).
pub fn fronts(points: &[Vec<f64>]) -> Vec<Vec<usize>> {
    let scored: Vec<Objectives> = points.iter().map(|p| Objectives::free(p.clone())).collect();
    constrained_fronts(&scored)
}

/// The fronts of `points` under constrained domination, by fast non-dominated sorting.
pub fn constrained_fronts(points: &[Objectives]) -> Vec<Vec<usize>> {
    let n = points.len();
    let mut dominated_by_count = vec![0usize; n];
    let mut dominates_list: Vec<Vec<usize>> = vec![Vec::new(); n];
    for i in 0..n {
        for j in (i + 1)..n {
            if c_dominates(&points[i], &points[j]) {
                dominates_list[i].push(j);
                dominated_by_count[j] += 1;
            } else if c_dominates(&points[j], &points[i]) {
                dominates_list[j].push(i);
                dominated_by_count[i] += 1;
            }
        }
    }
    let mut out = Vec::new();
    let mut current: Vec<usize> = (0..n).filter(|&i| dominated_by_count[i] == 0).collect();
    while !current.is_empty() {
        let mut next = Vec::new();
        for &i in &current {
            for &j in &dominates_list[i] {
                dominated_by_count[j] -= 1;
                if dominated_by_count[j] == 0 {
                    next.push(j);
                }
            }
        }
        next.sort_unstable();
        out.push(current);
        current = next;
    }
    out
}

/// Crowding distances of the members `front` of `points` (boundary members infinite).
#[allow(clippy::needless_range_loop)] // k indexes the objectives of every point
fn crowding(points: &[Objectives], front: &[usize]) -> Vec<f64> {
    let mut d = vec![0.0; front.len()];
    let m = points.first().map_or(0, |p| p.f.len());
    for k in 0..m {
        let mut order: Vec<usize> = (0..front.len()).collect();
        order.sort_by(|&a, &b| {
            points[front[a]].f[k]
                .total_cmp(&points[front[b]].f[k])
                .then(a.cmp(&b))
        });
        let (lo, hi) = (
            points[front[order[0]]].f[k],
            points[front[order[order.len() - 1]]].f[k],
        );
        d[order[0]] = f64::INFINITY;
        d[order[order.len() - 1]] = f64::INFINITY;
        if hi > lo {
            for w in 1..order.len().saturating_sub(1) {
                let gap = points[front[order[w + 1]]].f[k] - points[front[order[w - 1]]].f[k];
                d[order[w]] += gap / (hi - lo);
            }
        }
    }
    d
}

/// The `keep` survivors of `pool`, ranked and with their crowding distances.
fn survive(pool: Vec<Individual>, keep: usize) -> Vec<Individual> {
    let scored: Vec<Objectives> = pool
        .iter()
        .map(|p| Objectives {
            f: p.f.clone(),
            violation: p.violation,
        })
        .collect();
    let mut next = Vec::with_capacity(keep);
    for (rank, front) in constrained_fronts(&scored).into_iter().enumerate() {
        if next.len() >= keep {
            break;
        }
        let dist = crowding(&scored, &front);
        let mut members: Vec<(usize, f64)> = front.into_iter().zip(dist).collect();
        if next.len() + members.len() > keep {
            members.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
            members.truncate(keep - next.len());
        }
        for (i, c) in members {
            let mut p = pool[i].clone();
            p.rank = rank;
            p.crowding = c;
            next.push(p);
        }
    }
    next
}

/// The indices of the mutually non-dominated members of `points` (equal points kept once,
/// the first).
pub fn non_dominated(points: &[Vec<f64>]) -> Vec<usize> {
    let mut out: Vec<usize> = Vec::new();
    for (i, p) in points.iter().enumerate() {
        let beaten = points.iter().any(|q| dominates(q, p));
        let repeated = out.iter().any(|&j| points[j] == *p);
        if !beaten && !repeated {
            out.push(i);
        }
    }
    out
}

/// The hypervolume dominated by `front` and bounded by `reference` (every objective
/// minimised; points not strictly better than the reference in every objective add nothing):
/// exact, for two objectives by sorting, for three by slicing along the third.
pub fn hypervolume(front: &[Vec<f64>], reference: &[f64]) -> f64 {
    let inside: Vec<&Vec<f64>> = front
        .iter()
        .filter(|p| p.iter().zip(reference).all(|(a, r)| a < r))
        .collect();
    match reference.len() {
        2 => hv2(
            inside.iter().map(|p| (p[0], p[1])).collect(),
            reference[0],
            reference[1],
        ),
        3 => {
            let mut by_z: Vec<&Vec<f64>> = inside.clone();
            by_z.sort_by(|a, b| a[2].total_cmp(&b[2]));
            let mut total = 0.0;
            for (k, p) in by_z.iter().enumerate() {
                let top = by_z.get(k + 1).map_or(reference[2], |q| q[2]);
                let slice: Vec<(f64, f64)> = by_z[..=k].iter().map(|q| (q[0], q[1])).collect();
                total += hv2(slice, reference[0], reference[1]) * (top - p[2]);
            }
            total
        }
        _ => f64::NAN,
    }
}

fn hv2(mut pts: Vec<(f64, f64)>, r0: f64, r1: f64) -> f64 {
    pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut area = 0.0;
    let mut best1 = r1;
    for (x, y) in pts {
        if y < best1 {
            area += (r0 - x) * (best1 - y);
            best1 = y;
        }
    }
    area
}

/// The argmin state NSGA-II runs on: the population, ranked.
pub type State = PopulationState<Individual, f64>;

impl Nsga2 {
    fn evaluate<O>(problem: &mut Problem<O>, xs: Vec<Vec<f64>>) -> Result<Vec<Individual>, Error>
    where
        O: CostFunction<Param = Vec<f64>, Output = Objectives> + SyncAlias,
    {
        let fs = problem.bulk_cost(&xs)?;
        Ok(xs
            .into_iter()
            .zip(fs)
            .map(|(x, o)| Individual {
                x,
                f: o.f,
                violation: o.violation,
                rank: 0,
                crowding: 0.0,
            })
            .collect())
    }
}

impl<O> Solver<O, State> for Nsga2
where
    O: CostFunction<Param = Vec<f64>, Output = Objectives> + SyncAlias,
{
    fn name(&self) -> &str {
        "NSGA-II"
    }

    fn init(
        &mut self,
        problem: &mut Problem<O>,
        state: State,
    ) -> Result<(State, Option<KV>), Error> {
        let xs: Vec<Vec<f64>> = (0..self.population)
            .map(|_| {
                (0..self.dim())
                    .map(|k| {
                        self.lower[k] + (self.upper[k] - self.lower[k]) * self.rng.random::<f64>()
                    })
                    .collect()
            })
            .collect();
        self.evaluated = Self::evaluate(problem, xs)?;
        let pop = survive(self.evaluated.clone(), self.population);
        Ok((state.population(pop).cost(0.0), None))
    }

    fn next_iter(
        &mut self,
        problem: &mut Problem<O>,
        mut state: State,
    ) -> Result<(State, Option<KV>), Error> {
        let pop = state.take_population().unwrap_or_default();
        let mut xs = Vec::with_capacity(self.population);
        while xs.len() < self.population {
            let a = self.tournament(&pop).x.clone();
            let b = self.tournament(&pop).x.clone();
            let (mut c1, mut c2) = self.crossover(&a, &b);
            self.mutate(&mut c1);
            self.mutate(&mut c2);
            xs.push(c1);
            xs.push(c2);
        }
        self.evaluated = Self::evaluate(problem, xs)?;
        let mut pool = pop;
        pool.extend(self.evaluated.iter().cloned());
        let next = survive(pool, self.population);
        Ok((state.population(next).cost(0.0), None))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hand-computed: the staircase (0.2, 0.8), (0.5, 0.4), (0.9, 0.1) under (1, 1) covers
    /// 0.8·0.2 + 0.5·0.4 + 0.1·0.3 = 0.39; a dominated point adds nothing.
    #[test]
    fn hypervolume_of_a_staircase() {
        let front = vec![
            vec![0.2, 0.8],
            vec![0.5, 0.4],
            vec![0.9, 0.1],
            vec![0.6, 0.6],
        ];
        assert!((hypervolume(&front, &[1.0, 1.0]) - 0.39).abs() < 1e-15);
        // Three objectives: a box from one point, (1−0.5)³.
        assert!((hypervolume(&[vec![0.5, 0.5, 0.5]], &[1.0; 3]) - 0.125).abs() < 1e-15);
        // Two boxes in 3-D: 0.5·0.5·1 + 1·1·0.5 − overlap 0.5·0.5·0.5 = 0.625.
        let two = [vec![0.5, 0.5, 0.0], vec![0.0, 0.0, 0.5]];
        assert!((hypervolume(&two, &[1.0; 3]) - 0.625).abs() < 1e-15);
    }

    #[test]
    fn constrained_domination_puts_feasibility_first() {
        let feasible = Objectives::free(vec![9.0, 9.0]);
        let slightly = Objectives {
            f: vec![0.0, 0.0],
            violation: 0.1,
        };
        let badly = Objectives {
            f: vec![0.0, 0.0],
            violation: 0.2,
        };
        assert!(c_dominates(&feasible, &slightly));
        assert!(c_dominates(&slightly, &badly));
        assert!(!c_dominates(&badly, &slightly));
        assert_eq!(
            constrained_fronts(&[badly, feasible, slightly]),
            vec![vec![1], vec![2], vec![0]]
        );
    }

    #[test]
    fn fronts_and_non_domination() {
        let pts = vec![
            vec![1.0, 1.0],
            vec![0.0, 2.0],
            vec![2.0, 2.0],
            vec![1.0, 1.0],
        ];
        assert_eq!(fronts(&pts), vec![vec![0, 1, 3], vec![2]]);
        assert_eq!(non_dominated(&pts), vec![0, 1]);
        assert!(dominates(&[0.0, 1.0], &[0.0, 2.0]));
        assert!(!dominates(&[0.0, 2.0], &[0.0, 2.0]));
    }
}
