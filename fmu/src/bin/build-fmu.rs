//! Packages the FMUs: `cargo run --release -p quadform-fmu --bin build-fmu [-- --out DIR]
//! [--vehicles N]` writes one .fmu per registered model (QuadPlant.fmu, QuadFormation.fmu,
//! QuadController.fmu, QuadWind.fmu) into target/fmu/ (or DIR), and the formation as a system
//! of those FMUs: QuadFormationSystem.ssp (SSP 1.0) and QuadFormationSystem.json (the FMU
//! Manipulation Toolbox container description, for `fmucontainer`).
//!
//! The shared library is the cdylib next to this binary (`libquadform_fmu.so`). `cargo run`
//! builds only the rlib for a binary, so when started by cargo (the `CARGO` variable is set)
//! this first runs `cargo build -p quadform-fmu --lib` in the same profile and target
//! directory, which is a no-op when the library is up to date and never packages a stale one.
//!
//! The FMUs ship the library without debug information: it is copied through
//! `strip --strip-debug` (binutils) first, so the release profile keeps `debug = 1` for
//! profiling while each FMU stays under 3 MB. Beside each FMU goes its full reference result,
//! `<Model>_reference.csv` (a test artefact; the FMU ships a few of its variables).

use std::path::PathBuf;
use std::process::ExitCode;

use quadform_fmu::models::formation::variables::canonical_scenario;
use quadform_fmu::models::formation::MAX_VEHICLES;
use quadform_fmu::registry::MODELS;
use quadform_fmu::runtime::PackageTarget;
use quadform_fmu::system;

struct BuildPlan {
    out: PathBuf,
    vehicles: usize,
    library: PathBuf,
}

fn usage() -> String {
    let names: Vec<String> = MODELS.iter().map(|m| format!("{}.fmu", m.name)).collect();
    format!(
        "usage: build-fmu [--out DIR] [--vehicles N] [--library PATH]\n  writes {} (default DIR: target/fmu)",
        names.join(" and ")
    )
}

fn plan() -> Result<BuildPlan, String> {
    let exe = std::env::current_exe().map_err(|e| format!("cannot locate build-fmu: {e}"))?;
    let exe_dir = exe.parent().map(PathBuf::from).unwrap_or_default();
    let mut out = None;
    let mut vehicles = 3usize;
    let mut library = exe_dir.join("libquadform_fmu.so");
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--out" => out = Some(PathBuf::from(args.next().ok_or("--out needs a directory")?)),
            "--vehicles" => {
                let v = args.next().ok_or("--vehicles needs a number")?;
                vehicles = v
                    .parse()
                    .ok()
                    .filter(|n| (1..=MAX_VEHICLES).contains(n))
                    .ok_or(format!(
                        "--vehicles {v}: must be an integer in [1, {}]",
                        MAX_VEHICLES
                    ))?;
            }
            "--library" => library = PathBuf::from(args.next().ok_or("--library needs a path")?),
            "-h" | "--help" => return Err(usage()),
            other => return Err(format!("unknown argument {other}\n{}", usage())),
        }
    }
    // Default: <target>/fmu, where this binary lives in <target>/<profile>/.
    let out = out.unwrap_or_else(|| {
        exe_dir
            .parent()
            .map(|t| t.join("fmu"))
            .unwrap_or_else(|| PathBuf::from("target/fmu"))
    });
    if let Some(cargo) = std::env::var_os("CARGO") {
        build_library(&cargo, &exe_dir)?;
    }
    if !library.exists() {
        return Err(format!(
            "{} not found: build it with `cargo build --release -p quadform-fmu` (cargo run --bin build-fmu does this)",
            library.display()
        ));
    }
    Ok(BuildPlan {
        out,
        vehicles,
        library,
    })
}

/// `cargo build -p quadform-fmu --lib` for the profile and target directory of this binary.
fn build_library(cargo: &std::ffi::OsStr, exe_dir: &std::path::Path) -> Result<(), String> {
    let profile = exe_dir
        .file_name()
        .and_then(|s| s.to_str())
        .unwrap_or("release")
        .to_string();
    let target_dir = exe_dir.parent().ok_or("binary has no target directory")?;
    let mut cmd = std::process::Command::new(cargo);
    cmd.args(["build", "--quiet", "-p", "quadform-fmu", "--lib"])
        .arg("--target-dir")
        .arg(target_dir)
        .env_remove("CARGO_TARGET_DIR");
    match profile.as_str() {
        "debug" => {}
        "release" => {
            cmd.arg("--release");
        }
        other => {
            cmd.args(["--profile", other]);
        }
    }
    let status = cmd
        .status()
        .map_err(|e| format!("cannot run cargo to build the library: {e}"))?;
    if !status.success() {
        return Err("cargo build -p quadform-fmu --lib failed".into());
    }
    Ok(())
}

/// A copy of `library` without debug information, at `copy`.
fn strip_debug(library: &std::path::Path, copy: &std::path::Path) -> Result<(), String> {
    let strip = std::env::var_os("STRIP").unwrap_or_else(|| "strip".into());
    let status = std::process::Command::new(&strip)
        .arg("--strip-debug")
        .arg("-o")
        .arg(copy)
        .arg(library)
        .status()
        .map_err(|e| {
            format!(
                "cannot run {} to strip the library's debug information: {e} (install binutils)",
                strip.to_string_lossy()
            )
        })?;
    if !status.success() {
        return Err(format!(
            "{} --strip-debug {} failed",
            strip.to_string_lossy(),
            library.display()
        ));
    }
    Ok(())
}

/// Packages every registered model with the stripped library.
fn run(p: &BuildPlan) -> Result<(), String> {
    std::fs::create_dir_all(&p.out).map_err(|e| format!("creating {}: {e}", p.out.display()))?;
    let stripped = p.out.join(format!(
        ".libquadform_fmu.stripped-{}.so",
        std::process::id()
    ));
    let result = strip_debug(&p.library, &stripped).and_then(|()| {
        let target = PackageTarget {
            out: &p.out,
            library: &stripped,
            vehicles: p.vehicles,
        };
        for model in MODELS {
            let path = (model.package)(&target)?;
            println!("wrote {}", path.display());
        }
        let system = system::formation(&canonical_scenario(p.vehicles));
        for path in system::write(&system, &p.out, &p.out)? {
            println!("wrote {}", path.display());
        }
        Ok(())
    });
    let _ = std::fs::remove_file(&stripped);
    result
}

fn main() -> ExitCode {
    match plan().and_then(|p| run(&p)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("build-fmu: {e}");
            ExitCode::FAILURE
        }
    }
}
