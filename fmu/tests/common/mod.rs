//! Shared helpers of the FMU tests: where the built FMUs are.
//!
//! `QUADFORM_FMU_DIR` names a directory holding the FMUs build-fmu writes (tests/run
//! builds them once). Without it the FMUs are built here with
//! `cargo run --release -p quadform-fmu --bin build-fmu` into a separate target directory
//! (`target/fmu-tests`), so the nested cargo does not wait on the lock of the running one.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use quadform_fmi_import::{Fmu, Instance, Interface, Status};

pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .find(|d| d.join("Cargo.lock").exists())
        .expect("the crate lies inside the workspace")
        .to_path_buf()
}

/// Directory with both FMUs (built once per test process when not given).
pub fn fmu_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        if let Some(d) = std::env::var_os("QUADFORM_FMU_DIR") {
            return PathBuf::from(d);
        }
        let root = workspace_root();
        let target = root.join("target").join("fmu-tests");
        let out = target.join("fmu");
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let status = Command::new(cargo)
            .current_dir(&root)
            .args([
                "run",
                "--quiet",
                "--release",
                "-p",
                "quadform-fmu",
                "--bin",
                "build-fmu",
                "--",
            ])
            .arg("--out")
            .arg(&out)
            .env("CARGO_TARGET_DIR", &target)
            .status()
            .expect("cargo runs");
        assert!(status.success(), "build-fmu failed");
        out
    })
}

pub fn plant_path() -> PathBuf {
    fmu_dir().join("QuadPlant.fmu")
}

pub fn formation_path() -> PathBuf {
    fmu_dir().join("QuadFormation.fmu")
}

pub fn controller_path() -> PathBuf {
    fmu_dir().join("QuadController.fmu")
}

pub fn controller() -> Fmu {
    Fmu::open(&controller_path()).expect("QuadController.fmu opens")
}

pub fn plant() -> Fmu {
    Fmu::open(&plant_path()).expect("QuadPlant.fmu opens")
}

pub fn wind_fmu() -> Fmu {
    Fmu::open(&fmu_dir().join("QuadWind.fmu")).expect("QuadWind.fmu opens")
}

pub fn formation() -> Fmu {
    Fmu::open(&formation_path()).expect("QuadFormation.fmu opens")
}

/// The XML start value of a Real variable.
pub fn start_real(fmu: &Fmu, name: &str) -> f64 {
    let v = fmu.variable(name).unwrap_or_else(|e| panic!("{e}"));
    let start = v
        .start
        .as_deref()
        .unwrap_or_else(|| panic!("{name}: no start"));
    start
        .parse()
        .unwrap_or_else(|e| panic!("{name} = {start}: {e}"))
}

/// The scenario in the FMU's resources/start.toml.
pub fn start_scenario(fmu: &Fmu) -> quadform_model::Scenario {
    let text = std::fs::read_to_string(fmu.dir().join("resources/start.toml")).unwrap();
    quadform_model::Scenario::from_toml_str(&text).unwrap()
}

/// Asserts two slices are equal to `tol` (absolute, relative to max(1, |a|)).
pub fn assert_close(a: &[f64], b: &[f64], tol: f64, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        let scale = x.abs().max(1.0);
        assert!(
            (x - y).abs() <= tol * scale,
            "{what}[{i}]: {x} vs {y} (diff {:e})",
            (x - y).abs()
        );
    }
}

/// QuadPlant's 12 state names (its outputs; QuadController's state inputs), in state order.
pub const STATES: [&str; 12] = quadform_fmu::models::plant::variables::STATE_NAMES;

/// QuadPlant's 13 real inputs: motor speeds, wind, force and torque disturbances.
pub const INPUTS: [&str; 13] = quadform_fmu::models::plant::variables::INPUT_NAMES;

/// A small deterministic generator (xorshift64*), uniform in [lo, hi).
pub struct Rng(pub u64);

impl Rng {
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let u = (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
}

/// Ranges (lo, hi) of QuadPlant's 12 states at a random airborne point: positions in m (z
/// above the ground), roll and pitch well inside ±π/2, yaw, velocities and rates.
pub const AIRBORNE: [(f64, f64); 12] = [
    (-5.0, 5.0),
    (-5.0, 5.0),
    (1.0, 5.0),
    (-0.6, 0.6),
    (-0.6, 0.6),
    (-3.0, 3.0),
    (-3.0, 3.0),
    (-3.0, 3.0),
    (-2.0, 2.0),
    (-2.0, 2.0),
    (-2.0, 2.0),
    (-2.0, 2.0),
];

/// A random airborne state (in [`AIRBORNE`]) and inputs: motor speeds in [400, 900] rad/s,
/// inside [w_min, w_max] = [100, 1000] by more than any difference step, wind ±3 m/s,
/// force and torque ±0.05.
pub fn random_airborne_point(rng: &mut Rng) -> (Vec<f64>, Vec<f64>) {
    let x = AIRBORNE
        .iter()
        .map(|&(lo, hi)| rng.uniform(lo, hi))
        .collect();
    let u = (0..INPUTS.len())
        .map(|k| match k {
            0..=3 => rng.uniform(400.0, 900.0),
            4..=9 => rng.uniform(-3.0, 3.0),
            _ => rng.uniform(-0.05, 0.05),
        })
        .collect();
    (x, u)
}

/// A QuadPlant Model Exchange instance of `model` in Continuous-Time Mode.
pub fn me_plant(fmu: &Fmu, model: &str) -> Instance {
    let mut i = fmu
        .instantiate("me-plant", Interface::ModelExchange, false)
        .unwrap();
    assert_eq!(
        i.set_string(&[fmu.vr("plant.model").unwrap()], &[model]),
        Status::Ok
    );
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    assert_eq!(i.new_discrete_states().0, Status::Ok);
    assert_eq!(i.enter_continuous_time_mode(), Status::Ok);
    i
}
