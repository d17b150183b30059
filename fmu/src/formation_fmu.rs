//! QuadFormation (placeholder until the closed-loop Simulation is merged).
use std::path::{Path, PathBuf};
pub fn package(_n: usize, _lib: &Path, _out: &Path) -> Result<PathBuf, String> {
    Err("QuadFormation not yet available".into())
}
