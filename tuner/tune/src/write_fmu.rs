//! A tuned QuadFormation.fmu (design §10, §11): its resources/start.toml and XML start values
//! are the tuned scenario.
//!
//! The shared library is the `fmu:` backend's (exactly what was evaluated), else
//! `$QUADFORM_FMU_LIBRARY`, else the `libquadform_fmu.so` cargo built together with this
//! `quadform`. Every archive is checked before it takes its name: opened with the importer, run
//! for 1 s and compared with its own `extra/` reference result (computed by this process's
//! model), so a stale or foreign library is reported here, not in the user's FMI tool. The
//! same write is tried once on the search base before the search starts.
//!
//! The archives are staged beside the target under [`quadform_output::TEMP_PREFIX`] names, so
//! that what a killed run left there is removed when the next run takes the directory's lock
//! (see [`crate::run`]).

use std::path::{Path, PathBuf};

use quadform_model::Scenario;

use crate::error::{LibraryProblem, TuneError};
use crate::objective::Engine;
use quadform_fmi_import::driver::{simulate_cs, Experiment};
use quadform_fmi_import::Fmu;

/// Seconds of the default experiment the check runs.
const CHECK_SECONDS: f64 = 1.0;

/// Where the tuned FMU goes and what it is built from.
#[derive(Debug, Clone)]
pub struct FmuTarget {
    pub path: PathBuf,
    pub library: PathBuf,
}

impl FmuTarget {
    /// Finds the library and writes a trial FMU of `base` (then removes it), so that a missing
    /// library, an unwritable directory, a formation the FMU cannot hold or a library that does
    /// not reproduce the model fail before the search.
    pub fn prepare(path: &Path, engine: &Engine, base: &Scenario) -> Result<FmuTarget, TuneError> {
        let target = FmuTarget {
            path: path.to_path_buf(),
            library: library(path, engine)?,
        };
        let trial = target.sibling("trial");
        let result = target.write_to(base, "a trial write before the search", &trial);
        let _ = std::fs::remove_file(&trial);
        result.map(|()| target)
    }

    /// Writes the FMU of `tuned`, whole or not at all; `origin` (one line) heads its
    /// start.toml.
    pub fn write(&self, tuned: &Scenario, origin: &str) -> Result<(), TuneError> {
        let staged = self.sibling("staged");
        let result = self.write_to(tuned, origin, &staged).and_then(|()| {
            let on_disk = std::fs::File::open(&staged).and_then(|f| f.sync_all());
            on_disk
                .and_then(|()| std::fs::rename(&staged, &self.path))
                .map_err(|e| self.fail(e.to_string()))
        });
        if result.is_err() {
            let _ = std::fs::remove_file(&staged);
        }
        result
    }

    fn write_to(&self, s: &Scenario, origin: &str, file: &Path) -> Result<(), TuneError> {
        if let Some(dir) = self.path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| self.fail(e.to_string()))?;
        }
        quadform_fmu::models::formation::package_scenario(s, origin, &self.library, file)
            .map_err(|m| self.fail(m))?;
        check(file).map_err(|m| self.fail(format!("{m} (library {})", self.library.display())))
    }

    /// `<TEMP_PREFIX><OUT.fmu>.<what>-<pid>` beside the target.
    fn sibling(&self, what: &str) -> PathBuf {
        let mut name = std::ffi::OsString::from(quadform_output::TEMP_PREFIX);
        name.push(self.path.file_name().unwrap_or_default());
        name.push(format!(".{what}-{}", std::process::id()));
        self.path.with_file_name(name)
    }

    fn fail(&self, message: String) -> TuneError {
        TuneError::Fmu {
            path: self.path.clone(),
            message,
        }
    }
}

/// The shared library to package (see the module documentation).
fn library(out: &Path, engine: &Engine) -> Result<PathBuf, TuneError> {
    let missing = |problem: LibraryProblem| TuneError::FmuLibrary {
        target: out.to_path_buf(),
        problem,
    };
    if let Engine::Fmu(f) = engine {
        return f.library().map_err(|m| missing(LibraryProblem::Backend(m)));
    }
    if let Some(p) = std::env::var_os("QUADFORM_FMU_LIBRARY") {
        let p = PathBuf::from(p);
        return if p.is_file() {
            Ok(p)
        } else {
            Err(missing(LibraryProblem::NotAFile(p)))
        };
    }
    let exe = std::env::current_exe().ok();
    let searched = exe
        .as_deref()
        .and_then(Path::parent)
        .map(|d| {
            vec![
                d.join("deps").join("libquadform_fmu.so"),
                d.join("libquadform_fmu.so"),
            ]
        })
        .unwrap_or_default();
    match searched.iter().find(|p| p.is_file()) {
        Some(p) => Ok(p.clone()),
        None => Err(missing(LibraryProblem::NotFound { searched })),
    }
}

/// Opens `file`, runs the first [`CHECK_SECONDS`] of its default experiment with no start
/// value set and compares every output with its extra/ reference result.
fn check(file: &Path) -> Result<(), String> {
    let fmu = Fmu::open(file).map_err(|e| e.to_string())?;
    let name = fmu.description.model_name.clone();
    let text = std::fs::read_to_string(fmu.dir().join(format!("extra/{name}_reference.csv")))
        .map_err(|e| format!("no reference result: {e}"))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let mut e = Experiment::default_for(&fmu);
    e.stop = CHECK_SECONDS.min(e.stop);
    e.outputs = header.iter().skip(1).map(|s| s.to_string()).collect();
    let got = simulate_cs(&fmu, &e).map_err(|e| format!("the written FMU does not run: {e}"))?;
    for (k, line) in lines.take(got.time.len()).enumerate() {
        let want: Vec<f64> = line.split(',').filter_map(|v| v.parse().ok()).collect();
        let row = &got.rows[k];
        if want.len() != row.len() + 1 {
            return Err(format!("reference row {k} has {} columns", want.len()));
        }
        for (j, (a, b)) in row.iter().zip(&want[1..]).enumerate() {
            if (a - b).abs() > 1e-12 * b.abs().max(1.0) {
                return Err(format!(
                    "the library does not reproduce this quadform's model ({} at t = {}: {a} \
                     vs {b}); build both from the same source",
                    header[j + 1],
                    want[0]
                ));
            }
        }
    }
    Ok(())
}
