//! Small helpers shared by the tests: scratch directories, jobs and plans from TOML, the
//! evaluator of a built-in function, bit patterns of results.

use std::path::PathBuf;

use quadform_sensitivity::{analyze, evaluate, plan, Analysis, Job, Plan, Target};

/// A fresh, empty scratch directory for one test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("quadform-sens-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

pub fn job(toml: &str) -> Job {
    Job::from_toml(toml).unwrap_or_else(|e| panic!("job should parse: {e}\n{toml}"))
}

pub fn plan_of(toml: &str) -> Plan {
    plan(&job(toml)).expect("plan")
}

pub fn sobol_job(function: &str, samples: usize, seed: u64) -> String {
    format!("method = \"sobol\"\nsamples = {samples}\nseed = {seed}\n[target]\nfunction = \"{function}\"\n")
}

pub fn morris_job(function: &str, trajectories: usize, levels: usize, seed: u64) -> String {
    format!(
        "method = \"morris\"\ntrajectories = {trajectories}\nlevels = {levels}\nseed = {seed}\n[target]\nfunction = \"{function}\"\n"
    )
}

/// The built-in function of a plan as the closure the runners take.
pub fn builtin(plan: &Plan) -> impl Fn(&[f64]) -> Vec<f64> + Sync + Send {
    let Target::Function(f) = plan.target else {
        panic!("a built-in function target")
    };
    move |x: &[f64]| vec![f.eval(x)]
}

/// Evaluates a built-in target in memory and analyses it.
pub fn run_builtin(plan: &Plan) -> Analysis {
    analyze(plan, &evaluate(plan, builtin(plan)).expect("evaluate")).expect("analyze")
}

pub fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

pub fn bits2(v: &[Vec<f64>]) -> Vec<Vec<u64>> {
    v.iter().map(|r| bits(r)).collect()
}

/// Bit patterns of every number in an analysis (its JSON holds them all; NaN → null).
pub fn analysis_bits(a: &Analysis) -> String {
    serde_json::to_string(&a.to_json()).expect("json")
}

/// A Sobol job of Ishigami with a normal, a triangular and a discrete factor.
pub fn distributions_job(samples: usize, seed: u64) -> String {
    format!(
        "{}[[factors]]\nname = \"n\"\ndistribution = \"normal\"\nmean = 0.5\nsd = 1.0\n\
         [[factors]]\nname = \"t\"\ndistribution = \"triangular\"\nlo = -3.0\nmode = 1.0\nhi = 3.0\n\
         [[factors]]\nname = \"d\"\ndistribution = \"discrete\"\nvalues = [-2.0, -0.5, 1.0, 2.5]\n",
        sobol_job("ishigami", samples, seed)
    )
}
