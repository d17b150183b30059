//! Step metrics of sampled responses, for cross-checks against other tools.
//!
//! Reads a JSON array of `{"t": [s], "y": [..], "r": target}` from standard input and writes a
//! JSON array of the matching `StepInfo` records (design §8) to standard output:
//!
//! ```text
//! echo '[{"t":[0,1,2],"y":[0,0.5,1],"r":1}]' | cargo run -q -p quadform-model --example step_info
//! ```

use std::io::Read;
use std::process::ExitCode;

use quadform_model::metrics::step_info;
use serde::Deserialize;

#[derive(Deserialize)]
struct Case {
    t: Vec<f64>,
    y: Vec<f64>,
    r: f64,
}

fn main() -> ExitCode {
    let mut input = String::new();
    if let Err(e) = std::io::stdin().read_to_string(&mut input) {
        eprintln!("step_info: cannot read standard input: {e}");
        return ExitCode::FAILURE;
    }
    let cases: Vec<Case> = match serde_json::from_str(&input) {
        Ok(cases) => cases,
        Err(e) => {
            eprintln!("step_info: expected a JSON array of {{t, y, r}}: {e}");
            return ExitCode::FAILURE;
        }
    };
    let mut infos = Vec::with_capacity(cases.len());
    for (k, case) in cases.iter().enumerate() {
        if case.t.len() != case.y.len() {
            eprintln!(
                "step_info: case {k}: t has {} samples, y has {}",
                case.t.len(),
                case.y.len()
            );
            return ExitCode::FAILURE;
        }
        infos.push(step_info(&case.t, &case.y, case.r));
    }
    match serde_json::to_string(&infos) {
        Ok(json) => {
            println!("{json}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("step_info: cannot write the result: {e}");
            ExitCode::FAILURE
        }
    }
}
