//! QuadPlant linearised at hover through fmi2GetDirectionalDerivative (Model Exchange): the
//! state matrix A = ∂ẋ/∂x (12 × 12) and the input matrix B = ∂ẋ/∂ω (12 × 4 motor speeds),
//! one directional derivative per column, and A's eigenvalues.
//!
//! ```text
//! cargo run --release -p quadform-fmu --bin build-fmu
//! cargo run --release -p quadform-fmu --example linearise [-- [FMU] [paper|full]]
//! ```
//!
//! FMU defaults to `target/fmu/QuadPlant.fmu`, the equations to `paper` (both give the same
//! linearisation at hover). Hover: level at the start position (z = 1 m), at rest, every motor
//! at ω_h = √(m g / 4k) computed from the FMU's own parameters.

use std::path::{Path, PathBuf};

use nalgebra::{Complex, SMatrix};
use quadform_fmi_import::{Fmu, Instance, Interface, Status};

/// The 12 states in the FMU's order.
pub const STATES: [&str; 12] = quadform_fmu::models::plant::variables::STATE_NAMES;

/// The motor inputs, B's columns.
pub const MOTORS: [&str; 4] = ["motor.w1", "motor.w2", "motor.w3", "motor.w4"];

/// The plant linearised at hover.
pub struct Linearisation {
    /// ∂ẋ/∂x, in the units of the states per second per unit of the state.
    pub a: SMatrix<f64, 12, 12>,
    /// ∂ẋ/∂ω, per rad/s of each motor speed.
    pub b: SMatrix<f64, 12, 4>,
    /// The hover motor speed ω_h, rad/s.
    pub hover: f64,
}

impl Linearisation {
    /// A's eigenvalues (1/s), sorted by real part, then imaginary part.
    pub fn eigenvalues(&self) -> Vec<Complex<f64>> {
        let mut e: Vec<Complex<f64>> = self.a.complex_eigenvalues().iter().copied().collect();
        e.sort_by(|p, q| p.re.total_cmp(&q.re).then(p.im.total_cmp(&q.im)));
        e
    }
}

fn ok(i: &Instance, what: &str, s: Status) -> Result<(), String> {
    if s == Status::Ok {
        Ok(())
    } else {
        let log = i
            .logs()
            .last()
            .map(|l| l.message.clone())
            .unwrap_or_default();
        Err(format!("{what}: {s:?} {log}"))
    }
}

/// Linearises the plant with equations `model` at hover (see the module docs).
pub fn linearise(fmu: &Fmu, model: &str) -> Result<Linearisation, String> {
    let vr = |n: &str| fmu.vr(n).map_err(|e| e.to_string());
    let mut i = fmu
        .instantiate("linearise", Interface::ModelExchange, false)
        .map_err(|e| e.to_string())?;
    let s = i.set_string(&[vr("plant.model")?], &[model]);
    ok(&i, "plant.model", s)?;
    let s = i.setup_experiment(None, 0.0, None);
    ok(&i, "fmi2SetupExperiment", s)?;
    let s = i.enter_initialization_mode();
    ok(&i, "fmi2EnterInitializationMode", s)?;
    let mut p = [0.0; 3];
    let s = i.get_real(&[vr("plant.m")?, vr("plant.g")?, vr("plant.k")?], &mut p);
    ok(&i, "plant.m, plant.g, plant.k", s)?;
    let [m, g, k] = p;
    let hover = (m * g / (4.0 * k)).sqrt();
    let motors: Vec<u32> = MOTORS.iter().map(|n| vr(n)).collect::<Result<_, _>>()?;
    let s = i.set_real(&motors, &[hover; 4]);
    ok(&i, "motor.w1..w4", s)?;
    let s = i.exit_initialization_mode();
    ok(&i, "fmi2ExitInitializationMode", s)?;
    let s = i.new_discrete_states().0;
    ok(&i, "fmi2NewDiscreteStates", s)?;
    let s = i.enter_continuous_time_mode();
    ok(&i, "fmi2EnterContinuousTimeMode", s)?;

    let states: Vec<u32> = STATES.iter().map(|n| vr(n)).collect::<Result<_, _>>()?;
    let derivatives: Vec<u32> = STATES
        .iter()
        .map(|n| vr(&format!("der({n})")))
        .collect::<Result<_, _>>()?;
    let mut column = [0.0; 12];
    let mut a = SMatrix::<f64, 12, 12>::zeros();
    for (j, &known) in states.iter().enumerate() {
        let s = i.get_directional_derivative(&derivatives, &[known], &[1.0], &mut column);
        ok(&i, STATES[j], s)?;
        a.set_column(j, &column.into());
    }
    let mut b = SMatrix::<f64, 12, 4>::zeros();
    for (j, &known) in motors.iter().enumerate() {
        let s = i.get_directional_derivative(&derivatives, &[known], &[1.0], &mut column);
        ok(&i, MOTORS[j], s)?;
        b.set_column(j, &column.into());
    }
    let s = i.terminate();
    ok(&i, "fmi2Terminate", s)?;
    Ok(Linearisation { a, b, hover })
}

/// Prints a matrix with its row and column names.
fn print_matrix<const C: usize>(title: &str, m: &SMatrix<f64, 12, C>, columns: &[&str]) {
    println!("{title}");
    print!("{:>16}", "");
    for c in columns {
        print!("{c:>11}");
    }
    println!();
    for (r, name) in STATES.iter().enumerate() {
        print!("{:>16}", format!("der({name})"));
        for c in 0..C {
            let v = m[(r, c)];
            if v == 0.0 {
                print!("{:>11}", "0");
            } else {
                print!("{v:>11.4}");
            }
        }
        println!();
    }
    println!();
}

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new("target/fmu/QuadPlant.fmu").to_path_buf());
    let model = args.next().unwrap_or_else(|| "paper".into());
    let run = || -> Result<(), String> {
        let fmu = Fmu::open(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let lin = linearise(&fmu, &model)?;
        println!(
            "QuadPlant ({model}) at hover, omega_h = {:.4} rad/s per motor\n",
            lin.hover
        );
        print_matrix("A = d(der x)/dx", &lin.a, &STATES);
        print_matrix("B = d(der x)/d(omega), per rad/s", &lin.b, &MOTORS);
        // The zero eigenvalues are double (position and angle chains), so the Schur
        // decomposition returns them with rounding of order 1e-10.
        println!("eigenvalues of A (1/s; parts below 1e-9 in magnitude shown as 0):");
        let snap = |v: f64| if v.abs() < 1e-9 { 0.0 } else { v };
        for e in lin.eigenvalues() {
            let (re, im) = (snap(e.re), snap(e.im));
            if im == 0.0 {
                println!("  {re:>10.4}");
            } else {
                println!("  {re:>10.4} {im:+.4}i");
            }
        }
        Ok(())
    };
    if let Err(e) = run() {
        eprintln!("linearise: {e}");
        std::process::exit(1);
    }
}
