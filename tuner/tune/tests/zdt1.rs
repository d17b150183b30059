//! NSGA-II ([`quadform_tune::pareto::Nsga2`]) on ZDT1 (Zitzler, Deb and Thiele 2000): 30
//! variables in [0, 1], f1 = x1, f2 = g (1 − √(f1/g)), g = 1 + 9 Σ_{i≥2} x_i / 29. Oracle: the
//! closed form of its Pareto front, f2 = 1 − √f1 (g = 1), whose hypervolume under the reference
//! point (1, 1) is ∫₀¹ √f1 df1 = 2/3. Budget: a population of 100 for 250 generations (25 100
//! evaluations, the initial population included), run through argmin's executor.

use argmin::core::{CostFunction, Error, Executor};
use quadform_tune::pareto::{dominates, hypervolume, non_dominated, Nsga2, Objectives};

struct Zdt1;

impl CostFunction for Zdt1 {
    type Param = Vec<f64>;
    type Output = Objectives;

    fn cost(&self, x: &Vec<f64>) -> Result<Objectives, Error> {
        let f1 = x[0];
        let g = 1.0 + 9.0 * x[1..].iter().sum::<f64>() / (x.len() - 1) as f64;
        Ok(Objectives::free(vec![f1, g * (1.0 - (f1 / g).sqrt())]))
    }
}

fn front(seed: u64) -> Vec<Vec<f64>> {
    let solver = Nsga2::new(vec![0.0; 30], vec![1.0; 30], 100, seed);
    let result = Executor::new(Zdt1, solver)
        .configure(|s| s.max_iters(250))
        .run()
        .unwrap();
    let pop = result.state.population.clone().unwrap();
    assert_eq!(result.state.iter, 250);
    pop.into_iter().map(|i| i.f).collect()
}

#[test]
fn zdt1_front_reaches_the_true_hypervolume() {
    let points = front(1);
    let nd: Vec<Vec<f64>> = non_dominated(&points)
        .into_iter()
        .map(|i| points[i].clone())
        .collect();
    for (i, a) in nd.iter().enumerate() {
        for b in &nd[i + 1..] {
            assert!(!dominates(a, b) && !dominates(b, a), "{a:?} and {b:?}");
        }
    }
    let hv = hypervolume(&nd, &[1.0, 1.0]);
    let truth = 2.0 / 3.0;
    eprintln!(
        "ZDT1: {} non-dominated points, hypervolume {hv:.6} (true {truth:.6})",
        nd.len()
    );
    assert!(
        (truth - hv) / truth <= 0.02,
        "hypervolume {hv}, true {truth}"
    );
    assert!(hv <= truth + 1e-12, "no front beats the true one: {hv}");
    // Spread along the front: both ends reached within 5 % of f1's range.
    let (lo, hi) = nd
        .iter()
        .fold((1.0f64, 0.0f64), |(l, h), p| (l.min(p[0]), h.max(p[0])));
    assert!(lo < 0.05 && hi > 0.95, "f1 spans [{lo}, {hi}]");
    // Same seed, same front, bit for bit.
    assert_eq!(front(1), points);
}
