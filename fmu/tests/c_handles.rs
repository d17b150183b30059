//! tests/c/handles.c under valgrind memcheck: freed, doubly freed and foreign instance
//! handles, garbage, freed and foreign FMU states, many instances at once (design §10.1).
//! The library must refuse them without reading them: memcheck finds no error and no block
//! definitely lost once both libraries are unloaded. tests/c/valgrind.supp names the one
//! block that is not the FMU's (the Rust runtime's stdout buffer, opened by the allocation
//! solver), matched by the call that allocates it. tests/run installs valgrind when it is
//! missing.

mod common;

use std::process::Command;

use common::*;

#[test]
fn foreign_and_freed_handles_are_refused_unread_under_valgrind() {
    let root = workspace_root();
    let plant = plant();
    let formation = formation();
    let exe = plant.dir().join("c-handles");
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let out = Command::new(&cc)
        .args(["-std=c99", "-g", "-Wall", "-Wextra", "-pedantic", "-Werror"])
        .arg(format!("-I{}", root.join("fmi-headers").display()))
        .arg(root.join("tests/c/handles.c"))
        .arg("-o")
        .arg(&exe)
        .arg("-ldl")
        .output()
        .unwrap_or_else(|e| {
            panic!("{cc} not found ({e}): install a C compiler (apt-get install gcc)")
        });
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let run = Command::new("valgrind")
        .args([
            "--error-exitcode=1",
            "--leak-check=full",
            "--errors-for-leak-kinds=definite",
            // Stacks of blocks allocated by a library unloaded since: names, not addresses.
            "--keep-debuginfo=yes",
        ])
        .arg(format!(
            "--suppressions={}",
            root.join("tests/c/valgrind.supp").display()
        ))
        .arg(&exe)
        .arg(plant.dir())
        .arg(formation.dir())
        .output()
        .unwrap_or_else(|e| panic!("valgrind not found ({e}): apt-get install valgrind"));
    let stdout = String::from_utf8_lossy(&run.stdout);
    let stderr = String::from_utf8_lossy(&run.stderr);
    // The summary lines, for the record of a run (cargo test -- --nocapture).
    for line in stderr.lines().filter(|l| {
        l.contains("ERROR SUMMARY")
            || l.contains("definitely lost")
            || l.contains("All heap blocks were freed")
            || l.contains("in use at exit")
            || l.contains("suppressed:")
    }) {
        eprintln!("{line}");
    }
    assert!(
        run.status.success() && stdout.contains("all handles checked"),
        "handles host failed ({}):\n{stdout}\n{stderr}",
        run.status
    );
    assert!(
        stderr.contains("ERROR SUMMARY: 0 errors"),
        "memcheck errors:\n{stderr}"
    );
    assert!(
        stderr.contains("All heap blocks were freed")
            || stderr.contains("definitely lost: 0 bytes"),
        "blocks definitely lost:\n{stderr}"
    );
}
