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

use quadform_fmi_import::Fmu;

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
pub const STATES: [&str; 12] = [
    "x",
    "y",
    "z",
    "roll",
    "pitch",
    "yaw",
    "vx",
    "vy",
    "vz",
    "roll_rate",
    "pitch_rate",
    "yaw_rate",
];

/// QuadPlant's 13 real inputs: motor speeds, wind, force and torque disturbances.
pub const INPUTS: [&str; 13] = [
    "motor.w1", "motor.w2", "motor.w3", "motor.w4", "wind.x", "wind.y", "wind.z", "force.x",
    "force.y", "force.z", "torque.x", "torque.y", "torque.z",
];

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
